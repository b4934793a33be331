"""Premotor cortex: the F2/F4 reach map (thesis §4.2). The F5 perturbation and causative
maps (§4.3, §5.1.3) are in `neurocausal.circuits.f5` and `neurocausal.circuits.f5_causative`;
their names are re-exported here for older imports.

F2/F4 maps the retinal location of the attended object (V1 activity) onto a goal motor state
(shoulder, elbow), population coded over joint space. The readout is winner-take-all with
local refinement (thesis fig 4.9), so where the map has learned both arm solutions for one
location (elbow up and elbow down) it returns one of them, never their average.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_int, check_positive, check_range
from neurocausal.plasticity import (  # noqa: F401  (the window constants: older imports)
    AFTER_REWARD_S, LEARNING_RULES, REWARD_WINDOW_S, TEACHING_RULE, OutstarRule, RewardModulatedSTDP)
from neurocausal.population import GridCode
from neurocausal.projection import PopulationMap, WTAParams

from .f5 import (  # noqa: F401  (F5, re-exported: older code imports it from here)
    CAUSATIVE_ACTIONS,
    FRAMES,
    POSTURE,
    READOUTS,
    STAGE_OUTPUTS,
    STAGE_PARENTS,
    WAYPOINT_ORDER,
    WAYPOINT_PARENTS,
    ConjunctiveCode,
    PerturbationMap,
    PerturbationMapParams,
    PerturbationProposal,
    SerialStages,
    _run,
    elbow_sign,
    g_clip,
)
from .f5_causative import CausativeMap, CausativeMapParams, CausativeProposal  # noqa: F401




@dataclass(frozen=True)
class ReachMapParams:
    """F2/F4 parameters (thesis §4.2.2-4.2.3).

    shape : (int, int)
        Neurons along the shoulder and elbow axes; the grid spans the joint limits.
    sigma_spacings : float
        Tuning width of a joint-space neuron, in grid spacings.
    learning_rate : float
        eta of the outstar three-factor rule, per unit dopamine.
    wta_threshold : float
        Lateral inhibition: fraction of the peak drive removed (`WTAParams.threshold`).
    radius : int
        Neighbourhood (in neurons) of the winner used by the local readout.
    learn_threshold : float
        V1 neurons less active than this (of a peak of 1) do not learn: it bounds how far
        from a touch the association reaches (with RF width sigma, a radius of
        sigma * sqrt(-2 ln threshold): 1.55 sigma, 4.4 cm in the world, at 0.3; the
        measurements behind it: ``docs/notes/2026-12-17-f5-and-backends.md``).
    learning_rule : {"rate-outstar", "r-stdp"}
        How V1 -> F2/F4 learns. "rate-outstar" (default): the outstar rule on the weights
        between trials. "r-stdp" (issue 19, item 1): reward-modulated STDP inside the
        spiking network during the attempt — the plan window and a touch window in which a
        proprioceptive population fires the touch posture make eligibility, the VTA releases
        the dopamine at the touch (`neurocausal.backends.spiking.SpikingMap.reward_window`);
        in the rate realisation the same rule's mean field (`RewardModulatedSTDP.expected_dw`).
    rstdp : RewardModulatedSTDP
        The rule for "r-stdp": a potentiating window (a_minus 0.5, so co-activity under
        dopamine strengthens, as the outstar's association does; Izhikevich's 1.5 would make
        independent firing depress), c_max 100 (a 100 ms touch window at 200 Hz reaches
        c ~ 30), eta 0.075 /s (a first touch at full dopamine adds ~0.25 at the bump's peak,
        as the outstar's first step of about half the pattern), hard bounds (in spikes the
        weights run away to w_max, which the independent-firing mean field does not; soft
        bounds stopped that but trained worse on dev seed 0: docs/notes/2026-12-17-rstdp.md);
        teacher forcing on and no eligibility from the plan window (`recall_eligibility`
        False): the touch's dopamine credits the taught posture only. Without the latter the
        plan's eligibility made the weights run away (dev seeds 0 / 1, 100 touches, spiking
        tests: 38 / 35 of 60 with teacher forcing alone, 50 / 57 with both; the outstar 56 / 57:
        docs/notes/2026-12-18-stage-1-in-spikes.md).
    """

    shape: tuple = (40, 40)
    sigma_spacings: float = 1.0
    learning_rate: float = 0.5
    wta_threshold: float = 0.5
    radius: int = 2
    learn_threshold: float = 0.3
    learning_rule: str = "rate-outstar"
    rstdp: RewardModulatedSTDP = TEACHING_RULE

    def __post_init__(self):
        if len(tuple(self.shape)) != 2:
            raise ParameterError("ReachMapParams.shape", self.shape, "a pair of integers")
        for d, s in enumerate(self.shape):
            check_int(f"ReachMapParams.shape[{d}]", s, low=3)
        check_positive("ReachMapParams.sigma_spacings", self.sigma_spacings)
        check_range("ReachMapParams.learning_rate", self.learning_rate, 1e-6, 1.0)
        check_range("ReachMapParams.wta_threshold", self.wta_threshold, 0.0, 0.99)
        check_int("ReachMapParams.radius", self.radius, low=1)
        check_range("ReachMapParams.learn_threshold", self.learn_threshold, 0.0, 0.99)
        if self.learning_rule not in LEARNING_RULES:
            raise ParameterError("ReachMapParams.learning_rule", self.learning_rule, f"one of {LEARNING_RULES}")
        if not isinstance(self.rstdp, RewardModulatedSTDP):
            raise ParameterError("ReachMapParams.rstdp", self.rstdp, "a RewardModulatedSTDP")


@dataclass
class ReachProposal:
    """What F2/F4 proposes for one percept.

    goal : (2,) goal motor state, rad (NaN when the map is silent: nothing learned here yet)
    activity : (n,) output activity (rates, or spike counts in the spiking realisation)
    drive : float, the peak raw drive ``max_j (W a)_j`` (how much the map knows here)
    """

    goal: np.ndarray
    activity: np.ndarray
    drive: float


class ReachMap:
    """F2/F4: retina -> goal motor state (thesis §4.2, fig 4.2 recast as a population map).

    Parameters
    ----------
    retina_code : GridCode
        V1's code (the pre population).
    joint_limits : array_like (2, 2)
        Rows (shoulder, elbow), columns (low, high), rad: the span of the output grid.
    params : ReachMapParams

    Notes
    -----
    Learning (thesis §4.2.3): after a touch, the V1 activity ``a`` is associated with the
    pattern ``p = code.encode(q_touch)`` of the arm's *actual* joint angles at the touch,
    through the three-factor outstar rule (`OutstarRule`),

    .. math:: \\Delta W_{ji} = \\eta\\, D\\, a_i\\,(p_j - W_{ji}),

    where the dopamine ``D`` (VTA) carries the touch score's prediction error. Each V1
    neuron's outgoing weights track the dopamine-weighted mean of the joint-space *patterns*
    seen with it: a mixture of bumps, so two arm solutions stay two bumps for the WTA.
    """

    _state = ("map",)   # persisted by neurocausal.agentfile

    area = "F2/F4"
    probeable = ("activity", "goal", "drive")

    def __init__(self, retina_code: GridCode, joint_limits, params: ReachMapParams | None = None):
        self.params = p = params or ReachMapParams()
        lim = np.asarray(joint_limits, dtype=float)
        if lim.shape != (2, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
            raise ParameterError("ReachMap.joint_limits", joint_limits, "a (2, 2) array of (low, high) rows")
        spacing = (lim[:, 1] - lim[:, 0]) / (np.array(p.shape) - 1)
        self.code = GridCode(p.shape, lim[:, 0], lim[:, 1], sigma=p.sigma_spacings * spacing)
        self.map = PopulationMap(retina_code, self.code, wta=WTAParams(threshold=p.wta_threshold), name="F2F4")
        self.rule = OutstarRule(learning_rate=p.learning_rate, pre_threshold=p.learn_threshold)
        # the spiking realisation's plastic synapses (None: the rate outstar rule)
        self.plasticity = p.rstdp if p.learning_rule == "r-stdp" else None

    @property
    def weights(self) -> np.ndarray:
        return self.map.weights

    def propose(self, v1_activity, realisation, rng=None) -> ReachProposal:
        """Run the map (either realisation) on V1 activity and read out the goal."""
        u, drive = self.map.drive(v1_activity)
        if drive <= 0.0:
            return ReachProposal(np.full(2, np.nan), np.zeros(self.code.n), 0.0)
        if realisation.realisation == "rate":
            act = realisation.run(v1_activity, rng=rng, drive=(u, drive))
        else:
            act = realisation.run(v1_activity)
        goal = self.code.decode(act, method="wta_local", radius=self.params.radius)
        return ReachProposal(np.asarray(goal, dtype=float), act, float(drive))

    def target_pattern(self, q) -> np.ndarray:
        """Proprioceptive teaching pattern: the code of joint angles ``q`` (clipped to the grid)."""
        q = np.clip(np.asarray(q, dtype=float), self.code.low, self.code.high)
        return self.code.encode(q)

    def learn(self, v1_activity, q, dopamine: float, realisation=None) -> float:
        """Associate V1 activity with joint angles ``q`` at dopamine ``dopamine``.

        Returns the size of the change (sum of |dW|).
        """
        return self.learn_pattern(v1_activity, self.target_pattern(q), dopamine, realisation)

    def learn_pattern(self, v1_activity, pattern, dopamine: float, realisation=None) -> float:
        """Associate V1 activity with a joint-space activity pattern (replay stores patterns).

        With ``learning_rule="r-stdp"``: in ``realisation``'s spiking network when it has the
        plastic synapses (`SpikingMap.reward_window`: V1 and the proprioceptive pattern fire,
        the dopamine is released at the window's start), else the rule's mean field on the
        weights: :math:`\\Delta W = E[\\Delta w](r_{max} p_j, r_{max} a_i)` for the same
        100 ms window and 2 s after it, clipped to ``[0, w_max]``.
        """
        if self.plasticity is None:
            return self.rule.update(self.map.weights, v1_activity, pattern, dopamine)
        return self.plasticity.reward_window(self.map, v1_activity, pattern, dopamine, realisation,
                                             pre_threshold=self.rule.pre_threshold)
