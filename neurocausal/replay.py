"""Replay of a sliding window of recent experiences between trials (thesis §4.1.1).

The thesis trains its networks, before each new trial, for one epoch on the last N logged
experiences: as the agent improves, old, low-quality data leave the window. `ReplayLearner`
combines that window with reward-weighted learning rates (§4.2.3) and a rate-form
three-factor rule; replay is an option (``buffer=None`` learns each experience once).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Hashable, Iterator

import numpy as np

from .errors import ParameterError, check_int
from .plasticity import ThreeFactorRule
from .reward import Critic, RewardWeighting

__all__ = ["Experience", "ReplayBuffer", "ReplayLearner"]


@dataclass(frozen=True)
class Experience:
    """One logged experience: pre activity, target post activity, score, context.

    For the reach map (thesis §4.2.3): ``pre`` = retinal code of the object, ``post`` =
    code of the arm's actual joint angles at the touch, ``score`` = touch score.
    """

    pre: np.ndarray
    post: np.ndarray
    score: float
    context: Hashable = None
    info: dict = field(default_factory=dict, compare=False)


class ReplayBuffer:
    """Sliding window of the last ``capacity`` experiences (oldest dropped first).

    Parameters
    ----------
    capacity : int >= 1
    """

    def __init__(self, capacity: int):
        self.capacity = check_int("ReplayBuffer.capacity", capacity, low=1)
        self._items: deque = deque(maxlen=self.capacity)
        self.n_added = 0

    def add(self, item) -> None:
        """Append an experience; the oldest drops out once the window is full."""
        self._items.append(item)
        self.n_added += 1

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator:
        """Oldest to newest."""
        return iter(list(self._items))

    @property
    def full(self) -> bool:
        """Whether the window holds ``capacity`` experiences."""
        return len(self._items) == self.capacity

    def sample(self, k: int, rng: np.random.Generator) -> list:
        """Experiences drawn without replacement.

        Parameters
        ----------
        k : int
            How many, ``0 <= k <= len(self)``.
        rng : numpy.random.Generator

        Returns
        -------
        list
        """
        k = check_int("ReplayBuffer.sample.k", k, low=0, high=len(self._items))
        if not isinstance(rng, np.random.Generator):
            raise ParameterError("ReplayBuffer.sample.rng", rng, "a numpy.random.Generator")
        idx = rng.choice(len(self._items), size=k, replace=False)
        items = list(self._items)
        return [items[i] for i in idx]

    def clear(self) -> None:
        """Forget every experience (``n_added`` is kept)."""
        self._items.clear()


class ReplayLearner:
    """Reward-weighted, dopamine-gated learning of a weight matrix, with optional replay.

    On each new experience: the critic's expectation for its context is updated with the
    score; then (with a buffer) the whole window is replayed for one epoch, oldest first,
    each experience learned by ``rule`` with dopamine ``weighting(score, V(context))`` —
    so experiences that now score below the expectation are no longer learned.

    Parameters
    ----------
    rule : ThreeFactorRule
    weighting : RewardWeighting
    critic : Critic, optional
        The expectation; default a single-context critic with learning rate 0.05.
    buffer : ReplayBuffer or None
        ``None``: no replay, each experience learned once when it arrives.
    """

    def __init__(self, rule: ThreeFactorRule, weighting: RewardWeighting | None = None,
                 critic: Critic | None = None, buffer: ReplayBuffer | None = None):
        if not isinstance(rule, ThreeFactorRule):
            raise ParameterError("ReplayLearner.rule", rule, "a ThreeFactorRule")
        self.rule = rule
        self.weighting = weighting or RewardWeighting()
        self.critic = critic or Critic(learning_rate=0.05)
        self.buffer = buffer

    def observe(self, W: np.ndarray, exp: Experience) -> int:
        """Take one experience and learn.

        The critic learns the score first; then the experience is learned alone (no
        buffer), or added to the window and the whole window replayed once (thesis §4.1.1),
        each at the rate `RewardWeighting` gives its score against the critic.

        Parameters
        ----------
        W : ndarray, shape (n_post, n_pre)
            Modified in place.
        exp : Experience

        Returns
        -------
        int
            How many experiences were learned (a rate > 0).
        """
        self.critic.update(exp.context, exp.score)
        if self.buffer is None:
            return self._learn(W, [exp])
        self.buffer.add(exp)
        return self.train_epoch(W)

    def train_epoch(self, W: np.ndarray) -> int:
        """One epoch over the replay window, oldest first."""
        if self.buffer is None:
            raise ParameterError("ReplayLearner.buffer", None, "a ReplayBuffer to replay")
        return self._learn(W, list(self.buffer))

    def _learn(self, W, exps) -> int:
        n = 0
        for e in exps:
            lr = self.weighting(e.score, self.critic.value(e.context))
            if lr > 0:
                self.rule.update(W, e.pre, e.post, dopamine=lr)
                n += 1
        return n
