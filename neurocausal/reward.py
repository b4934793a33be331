"""Dopamine: a critic, the reward prediction error, reward-weighted learning rates.

The core of the VTA/SNc area (``circuits/dopamine.py`` wraps it):

* `Critic` — the expectation :math:`V(s)` per context s (a stimulus, an object, a plan),
  learned by the delta rule :math:`V \\leftarrow V + \\alpha (r - V)`. A per-context
  expectation is needed: with one global expectation, reward-modulated learning drifts
  towards whatever is rewarded most often (Frémaux, Sprekeler & Gerstner 2010).
* `RewardPredictionError` — dopamine :math:`D = g\\,(r - V(s))` (``"signed"``: dips below 0
  when a predicted reward fails) or :math:`D = g\\,[r - V(s)]_+` (``"positive"``: the thesis's
  blocking scheme, §4.1.2 — a fully predicted reward teaches nothing, a worse-than-predicted
  one is not punished).
* `RewardWeighting` — the thesis's training rule (§4.2.3, §4.3.4): the learning rate of an
  experience scales with its score, and experiences scoring below the expectation stop being
  learned.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Hashable

import numpy as np

from .errors import ParameterError, check_finite, check_int, check_positive, check_range

__all__ = ["Critic", "RewardPredictionError", "RewardWeighting", "RPE_MODES"]

RPE_MODES = ("positive", "signed")


_finite = check_finite  # one finite-number check for the core (errors.check_finite)


class Critic:
    """Expected reward per context, learned by the delta rule.

    .. math:: \\delta = r - V(s), \\qquad V(s) \\leftarrow V(s) + \\alpha\\,\\delta

    Parameters
    ----------
    n_contexts : int or None
        ``int``: contexts are the integers ``0 .. n_contexts-1`` (array storage).
        ``None``: contexts are any hashable keys (``None`` included), created on first use.
    learning_rate : float in (0, 1]
        alpha.
    initial : float
        V of a context never seen.
    """

    def __init__(self, n_contexts: int | None = None, learning_rate: float = 0.1, initial: float = 0.0):
        self.learning_rate = check_range("Critic.learning_rate", learning_rate, 0.0, 1.0)
        if self.learning_rate == 0.0:
            raise ParameterError("Critic.learning_rate", learning_rate, "in (0, 1]")
        self.initial = _finite("Critic.initial", initial)
        self.n_contexts = None if n_contexts is None else check_int("Critic.n_contexts", n_contexts, low=1)
        self._values: dict | np.ndarray
        self.reset()

    def reset(self) -> None:
        """Forget every expectation."""
        self._values = {} if self.n_contexts is None else np.full(self.n_contexts, self.initial)

    def _key(self, context):
        if self.n_contexts is None:
            if not isinstance(context, Hashable):
                raise ParameterError("Critic.context", context, "a hashable key")
            return context
        return check_int("Critic.context", context, low=0, high=self.n_contexts - 1)

    def value(self, context: Hashable = None) -> float:
        """V(context)."""
        k = self._key(0 if (context is None and self.n_contexts is not None) else context)
        if self.n_contexts is None:
            return float(self._values.get(k, self.initial))
        return float(self._values[k])

    def update(self, context: Hashable, reward: float) -> float:
        """Learn from one reward (delta rule, :math:`V \\leftarrow V + \\alpha (r - V)`).

        Parameters
        ----------
        context : hashable or int
            The context's key (an int index with ``n_contexts``).
        reward : float

        Returns
        -------
        float
            The signed prediction error :math:`r - V` before the update.
        """
        r = _finite("Critic.reward", reward)
        k = self._key(context)
        delta = r - self.value(k)
        self._values[k] = self.value(k) + self.learning_rate * delta
        return delta

    def values(self) -> dict:
        """All learned expectations, ``{context: V}``."""
        if self.n_contexts is None:
            return dict(self._values)
        return {i: float(v) for i, v in enumerate(self._values)}


@dataclass(frozen=True)
class RewardPredictionError:
    """Dopamine from a reward and its prediction (thesis §4.1.2).

    Parameters
    ----------
    mode : {"positive", "signed"}
        ``"positive"``: :math:`D = g [r - V]_+` (blocking; the thesis's variant).
        ``"signed"``: :math:`D = g (r - V)` (Schultz 1997: a dip when a predicted reward
        fails or is worse than predicted).
    gain : float > 0
        g.
    """

    mode: str = "positive"
    gain: float = 1.0

    def __post_init__(self):
        if self.mode not in RPE_MODES:
            raise ParameterError("RewardPredictionError.mode", self.mode, f"one of {RPE_MODES}")
        check_positive("RewardPredictionError.gain", self.gain)

    def __call__(self, reward: float, expected: float) -> float:
        """Dopamine for a reward against an expectation.

        Parameters
        ----------
        reward, expected : float

        Returns
        -------
        float
            :math:`g [r - V]_+` (positive) or :math:`g (r - V)` (signed).
        """
        delta = _finite("RewardPredictionError.reward", reward) - _finite("RewardPredictionError.expected", expected)
        if self.mode == "positive":
            delta = max(delta, 0.0)
        return self.gain * delta

    def step(self, critic: Critic, context: Hashable, reward: float) -> float:
        """Dopamine for ``reward`` in ``context`` against ``critic``, then teach the critic.

        Parameters
        ----------
        critic : Critic
        context : hashable
        reward : float

        Returns
        -------
        float
            The dopamine (computed before the critic learns).
        """
        d = self(reward, critic.value(context))
        critic.update(context, reward)
        return d


@dataclass(frozen=True)
class RewardWeighting:
    """Learning-rate factor of an experience from its score (thesis §4.2.3, §4.3.4).

    ``"gated"`` (the thesis): :math:`\\lambda = \\lambda_0\\, s` if :math:`s \\ge V + m`,
    else 0 — the rate scales with the score, and data scoring below the expectation V
    (which rises as the agent improves) stop being learned.
    ``"excess"``: :math:`\\lambda = \\lambda_0 [s - V]_+`, the positive-only reward
    prediction error used as the rate (smooth version of the same idea).

    Parameters
    ----------
    base : float > 0
        lambda_0.
    mode : {"gated", "excess"}
    margin : float >= 0
        m, how far above the expectation a score must be to be learned (gated mode).
    """

    base: float = 1.0
    mode: str = "gated"
    margin: float = 0.0

    def __post_init__(self):
        check_positive("RewardWeighting.base", self.base)
        if self.mode not in ("gated", "excess"):
            raise ParameterError("RewardWeighting.mode", self.mode, "'gated' or 'excess'")
        check_positive("RewardWeighting.margin", self.margin, allow_zero=True)

    def __call__(self, score: float, expected: float = 0.0) -> float:
        """The learning-rate factor of an experience.

        Parameters
        ----------
        score : float >= 0
            The experience's score (a touch score, a grasp reward).
        expected : float
            V, the critic's expectation.

        Returns
        -------
        float
        """
        s = _finite("RewardWeighting.score", score)
        v = _finite("RewardWeighting.expected", expected)
        if s < 0:
            raise ParameterError("RewardWeighting.score", score, ">= 0")
        if self.mode == "gated":
            return self.base * s if s >= v + self.margin else 0.0
        return self.base * max(s - v, 0.0)
