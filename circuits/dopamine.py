"""VTA / SNc: dopamine as a reward prediction error (thesis §4.1.2; Schultz 2002).

The expectation is a critic (mPFC / ventral striatum in the biology) that predicts the reward
*per context* — here a linear read of the context population (V1 activity), as Frémaux et
al. (2010) showed a per-stimulus expectation is needed when some stimuli are harder than
others. Two modes:

- ``"positive"`` (the thesis's blocking scheme, §4.1.2): dopamine = max(0, r - V); once a
  reward is fully predicted it teaches nothing, so only better-than-expected data is learned.
- ``"signed"``: dopamine = r - V, with dips below zero when a predicted reward fails.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_range
from neurocausal.reward import RPE_MODES, RewardPredictionError


@dataclass(frozen=True)
class VTAParams:
    """mode : "positive" | "signed"; critic_rate : learning rate of the expectation;
    gain : scale of dopamine per unit prediction error."""

    mode: str = "positive"
    critic_rate: float = 0.1
    gain: float = 1.0

    def __post_init__(self):
        if self.mode not in RPE_MODES:
            raise ParameterError("VTAParams.mode", self.mode, f"one of {RPE_MODES}")
        check_range("VTAParams.critic_rate", self.critic_rate, 0.0, 1.0)
        check_range("VTAParams.gain", self.gain, 1e-9, 100.0)


class VTA:
    """Dopamine from reward minus a per-context expectation.

    Parameters
    ----------
    n_context : int
        Size of the context population the critic reads.
    params : VTAParams

    Notes
    -----
    The critic is linear in the context population, :math:`V(a) = v \\cdot a / \\sum a`,
    taught by the delta rule; the prediction error itself is the core's
    `neurocausal.reward.RewardPredictionError` (``"positive"`` or ``"signed"``). The core's
    tabular `Critic` serves discrete contexts (an object, a plan); V1 activity is continuous.
    """
    _state = ("v",)   # persisted by neurocausal.agentfile

    area = "VTA"
    probeable = ("dopamine", "expectation")

    def __init__(self, n_context: int, params: VTAParams | None = None):
        self.params = params or VTAParams()
        self.v = np.zeros(int(n_context))
        self.rpe = RewardPredictionError(mode=self.params.mode, gain=self.params.gain)

    def expectation(self, context) -> float:
        """Predicted reward V(context) = v . a / sum(a)."""
        a = np.asarray(context, dtype=float)
        s = float(a.sum())
        return float(self.v @ a) / s if s > 0 else 0.0

    def error(self, reward: float, context) -> float:
        """The dopamine for ``reward`` in ``context``, without learning."""
        return self.rpe(reward, self.expectation(context))

    def respond(self, reward: float, context, learn: bool = True) -> tuple[float, float]:
        """Dopamine for a reward, then update the critic. Returns (dopamine, expectation)."""
        r = float(reward)
        if not np.isfinite(r):
            raise ParameterError("VTA.reward", reward, "a finite number")
        a = np.asarray(context, dtype=float)
        expected = self.expectation(a)
        da = self.error(r, a)
        if learn and self.params.critic_rate > 0:
            s = float(a.sum())
            if s > 0:
                # delta rule on the normalised context: V moves toward r where a is active
                self.v += self.params.critic_rate * (r - expected) * (a / a.max())
        return da, expected
