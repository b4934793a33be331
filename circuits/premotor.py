"""Premotor cortex: the F2/F4 reach map (thesis §4.2) — and, in later stages, the F5
perturbation and causative maps (§4.3, §5.1.3).

F2/F4 maps the retinal location of the attended object (V1 activity) onto a goal motor state
(shoulder, elbow), population coded over joint space. The readout is winner-take-all with
local refinement (thesis fig 4.9), so where the map has learned both arm solutions for one
location (elbow up and elbow down) it returns one of them, never their average.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_int, check_positive, check_range
from neurocausal.plasticity import OutstarRule
from neurocausal.population import GridCode
from neurocausal.projection import PopulationMap, WTAParams


def body_forward(l1: float, l2: float, q) -> np.ndarray:
    """The body schema of F5's frames: palm position (m, shoulder frame) of a two-link arm
    with link lengths ``l1``, ``l2`` at joint angles ``q`` (rad)."""
    return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])


def body_inverse(l1: float, l2: float, xy, elbow_sign: float):
    """The body schema's inverse on one arm branch (the sign of q2 is ``elbow_sign``):
    joint angles (rad, q1 wrapped to [-pi, pi)) that put the palm at ``xy``; None out of reach."""
    x, y = float(xy[0]), float(xy[1])
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        return None
    q2 = np.arccos(c2) * (1.0 if elbow_sign >= 0 else -1.0)
    q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return np.array([(q1 + np.pi) % (2 * np.pi) - np.pi, q2])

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
        sigma * sqrt(-2 ln threshold): 1.55 sigma, 4.4 cm in the world, at 0.3). Measured
        (rate twin, 4 seeds, 200 touches): 0.3 gave 99.2 % test / 95.5 % grid success, 0.01
        gave 97.5 % / 94.9 %.
    """

    shape: tuple = (40, 40)
    sigma_spacings: float = 1.0
    learning_rate: float = 0.5
    wta_threshold: float = 0.5
    radius: int = 2
    learn_threshold: float = 0.3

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

    def learn(self, v1_activity, q, dopamine: float) -> float:
        """Associate V1 activity with joint angles ``q`` at dopamine ``dopamine``.

        Returns the size of the change (sum of |dW|).
        """
        return self.learn_pattern(v1_activity, self.target_pattern(q), dopamine)

    def learn_pattern(self, v1_activity, pattern, dopamine: float) -> float:
        """Associate V1 activity with a joint-space activity pattern (replay stores patterns)."""
        return self.rule.update(self.map.weights, v1_activity, pattern, dopamine)


# ---------------------------------------------------------------------------------------------
# F5: the perturbation map (thesis §3.4, §4.3)
# ---------------------------------------------------------------------------------------------

FRAMES = ("cartesian", "joint", "hand")
READOUTS = ("serial", "averaging")


class ConjunctiveCode:
    """The product (gain-field) code of several population codes: neuron ``(i, k)`` fires at
    ``r_i(x) * s_k(y)``. The serial stages of F5 see the goal *and* the components already
    decoded through such a code, so a stage learns the next component conditional on both
    (a purely additive input would learn the next component's marginal over all goals).

    Parameters
    ----------
    codes : sequence of PopulationCode / GridCode
    """
    _state = ("n",)   # persisted by neurocausal.agentfile (its codes are its owner's)

    def __init__(self, codes):
        self.codes = list(codes)
        if len(self.codes) < 1:
            raise ParameterError("ConjunctiveCode.codes", codes, "at least one code")
        self.n = int(np.prod([c.n for c in self.codes]))

    def encode(self, values) -> np.ndarray:
        """``values[k]`` for ``codes[k]``; returns the flattened outer product, (n,)."""
        out = np.ones(1)
        for c, v in zip(self.codes, values):
            out = np.multiply.outer(out, c.encode(v)).ravel()
        return out


@dataclass(frozen=True)
class PerturbationMapParams:
    """F5 perturbation map parameters (thesis §4.3.3-4.3.4).

    input_shape : (int, int)
        Neurons of the goal-motor-state code (shoulder, elbow) over the joint limits.
        Measured (rate, seed 0, 1500 random-regime attempts, 60 test placements): 16 x 16
        37 % stable grasps, 32 x 32 43 %, 32 x 32 with learn_threshold 0.4 and goal noise
        0.06 rad 57 % (a coarse goal code averages the perturbations of places 15 cm apart).
    n : int
        Neurons per perturbation component, preferred values evenly over [-1, 1] (thesis: 40).
    n_condition : int
        Neurons of the coarse code of an earlier component in the conjunctive input of a
        later stage.
    frame : "hand" | "cartesian" | "joint"
        ``"cartesian"``: a component pair is an object-centred displacement
        (dx, dy) of the perceived target, ``scale`` m per unit (thesis §4.3.1: "a small
        change to the location that the model perceives the object to be in"; §7.3.1: object
        centred), turned into a change of the goal through the body schema's inverse
        kinematics on the goal's arm branch. ``"joint"``: (dq1, dq2), ``scale`` rad per unit
        (the thesis's joint-space delta of §4.3.2). ``"hand"``: object-centred too, but in
        the axes of the hand at the goal (§7.3.1): component 0 along the goal posture's
        forearm (negative: back from the object, the approach axis), component 1 across it;
        the same displacement then means the same approach everywhere in the workspace.
        Default ``"hand"``: measured (rate, exhaustive 9 x 9 components at 12 placements,
        via-point removal, goal = the grasp posture), the stable grasps lie in one patch,
        about (-0.9, +0.25): 9-12 cm back along the forearm and slightly across, at every
        placement; one constant perturbation grasped 30 of 30 test placements from the
        grasp posture. In the cartesian frame the same patch turns with the forearm.
    scale : float
        m (hand, cartesian) or rad (joint) per unit of a component. Measured (rate, seeds
        0-4, 1500 random-regime attempts, 60 test placements): 0.12 m 82 % serial / 83 %
        averaging readout, 0.16 m 84 % / 91 %: at 0.12 the stable via points below the
        shoulder lie at the edge of the range (c0 near -1, 12 cm back). The default stays
        0.12, the scale the causative stage (`neurocausal.causative`, which trains grasps
        and reads F5's plan as its context) was measured with: there 0.16 dropped
        tests/test_causative.py's learned squash from 65 % to 25 %. The reach_to_grasp
        study uses 0.16 (`studies/reach_to_grasp.py`, ``F5_PARAMS``).
    learning_rate : float
        eta of the outstar three-factor rule, per unit dopamine.
    learn_threshold : float
        Inputs less active than this do not learn (bounds the reach of one experience).
        Measured (rate, seed 0, 1500 random-regime attempts, 60 test placements, hand
        frame): 0.4 77 %, 0.1 82 % stable grasps (87 % with ``sigma_component`` 0.2): in
        the hand frame the successful perturbation varies slowly over the workspace, so
        one experience may teach a wider neighbourhood of goals.
    wta_threshold : float
        Lateral inhibition in each component population.
    radius : int
        Neighbourhood of the winner in the WTA-local readout (fig 4.9).
    upper_length, fore_length : float
        m, the body schema (shoulder-elbow, elbow-palm) used by the cartesian frame.
    """

    input_shape: tuple = (32, 32)
    n: int = 40
    n_condition: int = 8
    frame: str = "hand"
    scale: float = 0.12
    learning_rate: float = 0.3
    learn_threshold: float = 0.1
    wta_threshold: float = 0.5
    radius: int = 2
    upper_length: float = 0.30
    fore_length: float = 0.25

    def __post_init__(self):
        if len(tuple(self.input_shape)) != 2:
            raise ParameterError("PerturbationMapParams.input_shape", self.input_shape, "a pair of integers")
        for d, s in enumerate(self.input_shape):
            check_int(f"PerturbationMapParams.input_shape[{d}]", s, low=3)
        check_int("PerturbationMapParams.n", self.n, low=5)
        check_int("PerturbationMapParams.n_condition", self.n_condition, low=2)
        if self.frame not in FRAMES:
            raise ParameterError("PerturbationMapParams.frame", self.frame, f"one of {FRAMES}")
        check_positive("PerturbationMapParams.scale", self.scale)
        check_range("PerturbationMapParams.learning_rate", self.learning_rate, 1e-6, 1.0)
        check_range("PerturbationMapParams.learn_threshold", self.learn_threshold, 0.0, 0.99)
        check_range("PerturbationMapParams.wta_threshold", self.wta_threshold, 0.0, 0.99)
        check_int("PerturbationMapParams.radius", self.radius, low=1)
        check_positive("PerturbationMapParams.upper_length", self.upper_length)
        check_positive("PerturbationMapParams.fore_length", self.fore_length)


@dataclass
class PerturbationProposal:
    """What F5 proposes for one goal.

    components : (2,) in [-1, 1] (NaN when the map is silent: nothing learned here)
    delta : (2,) the change of the goal motor state, rad (zeros when silent)
    activities : list of (n,) activity of each component population
    drive : float, peak raw drive of the first stage (how much the map knows here)
    """

    components: np.ndarray
    delta: np.ndarray
    activities: list
    drive: float


class PerturbationMap:
    """F5: goal motor state -> a perturbation of the goal (thesis §4.3.3, fig 4.8).

    Parameters
    ----------
    joint_limits : array_like (2, 2), rad
        Span of the goal code.
    params : PerturbationMapParams

    Notes
    -----
    Two components, computed in series (fig 4.8): stage 0 maps the goal code ``g`` to the
    first component's population; stage 1 maps the conjunctive code ``g x c(x_0)`` of the
    goal and the *decoded* first component to the second's. Each population has 40 neurons
    over [-1, 1] and is read out by WTA with local refinement (fig 4.9), so a stage never
    returns the mean of two modes, and stage 1 sees which mode stage 0 chose: the two
    components of two different solutions are never combined.

    For the comparison of fig 4.7 the map also holds the *parallel* network the thesis
    started with: one map per component from the goal alone, trained on the same data, read
    out by the average over the whole population (`readout="averaging"`). It is the
    mean-field of a network without lateral inhibition: the average of the successful
    perturbations seen at a goal, which the thesis found grasps nothing where they are
    multimodal.

    Learning: the three-factor outstar rule, :math:`\\Delta W_{ji} = \\eta D a_i (p_j - W_{ji})`,
    ``p`` the code of the component that led to the grasp, ``D`` the grasp's dopamine
    (thesis §4.3.4: stable grasps weighted highest; see `neurocausal.grasp`).
    """
    _state = ("maps", "parallel")   # persisted by neurocausal.agentfile

    area = "F5"
    probeable = ("activities", "components", "delta", "drive")

    def __init__(self, joint_limits, params: PerturbationMapParams | None = None):
        from neurocausal.population import PopulationCode

        self.params = p = params or PerturbationMapParams()
        lim = np.asarray(joint_limits, dtype=float)
        if lim.shape != (2, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
            raise ParameterError("PerturbationMap.joint_limits", joint_limits, "a (2, 2) array of (low, high) rows")
        self.joint_limits = lim
        spacing = (lim[:, 1] - lim[:, 0]) / (np.array(p.input_shape) - 1)
        self.goal_code = GridCode(p.input_shape, lim[:, 0], lim[:, 1], sigma=spacing)
        self.component_code = PopulationCode(p.n, -1.0, 1.0)
        self.condition_code = PopulationCode(p.n_condition, -1.0, 1.0)
        self.stage_input = [self.goal_code, ConjunctiveCode([self.goal_code, self.condition_code])]
        wta = WTAParams(threshold=p.wta_threshold)
        self.maps = [PopulationMap(self.stage_input[0], self.component_code, wta=wta, name="F5_0"),
                     PopulationMap(self.stage_input[1], self.component_code, wta=wta, name="F5_1")]
        # fig 4.7: the parallel network (component 1 from the goal alone), same data
        self.parallel = PopulationMap(self.goal_code, self.component_code, wta=wta, name="F5_1par")
        self.rule = OutstarRule(learning_rate=p.learning_rate, pre_threshold=p.learn_threshold)

    # -- frame ------------------------------------------------------------------------------
    def forward(self, q) -> np.ndarray:
        """Body schema: palm position for joint angles ``q`` (m, shoulder frame)."""
        return body_forward(self.params.upper_length, self.params.fore_length, q)

    def inverse(self, xy, elbow_sign: float):
        """Body schema IK on one branch (``elbow_sign`` of q2); None when out of reach."""
        return body_inverse(self.params.upper_length, self.params.fore_length, xy, elbow_sign)

    def delta(self, goal, components) -> np.ndarray:
        """The change of the goal motor state (rad) for perturbation ``components``.

        Cartesian frame: ``IK(FK(goal) + scale * c) - goal`` on the goal's branch; a target
        out of reach is pulled back toward the goal until it is reachable.
        """
        g = np.asarray(goal, dtype=float)
        c = np.clip(np.asarray(components, dtype=float), -1.0, 1.0)
        if self.params.frame == "joint":
            dq = self.params.scale * c
        else:
            h = self.forward(g)
            if self.params.frame == "hand":
                th = g[0] + g[1]
                c = np.array([c[0] * np.cos(th) - c[1] * np.sin(th), c[0] * np.sin(th) + c[1] * np.cos(th)])
            dq = np.zeros(2)
            for s in (1.0, 0.8, 0.6, 0.4, 0.2):
                q = self.inverse(h + s * self.params.scale * c, g[1])
                if q is not None:
                    dq = q - g
                    break
        q = np.clip(g + dq, self.joint_limits[:, 0], self.joint_limits[:, 1])
        return q - g

    def displacement(self, goal, components) -> np.ndarray:
        """The perturbation as a hand displacement, m (for figs 4.10-4.11)."""
        g = np.asarray(goal, dtype=float)
        return self.forward(g + self.delta(g, components)) - self.forward(g)

    # -- running ----------------------------------------------------------------------------
    def goal_input(self, goal) -> np.ndarray:
        g = np.clip(np.asarray(goal, dtype=float), self.goal_code.low, self.goal_code.high)
        return self.goal_code.encode(g)

    def confidence(self, goal) -> float:
        """Peak drive of stage 0 per unit input, in [0, 1]: how much F5 knows at this goal."""
        a = self.goal_input(goal)
        _, drive = self.maps[0].drive(a)
        s = float(a.sum())
        return float(np.clip(drive / s, 0.0, 1.0)) if s > 0 else 0.0

    def propose(self, goal, realisations, readout: str = "serial", rng=None) -> PerturbationProposal:
        """Run the stages in series and read the perturbation out.

        Parameters
        ----------
        goal : (2,) rad, the reach map's goal motor state
        realisations : sequence of two realisations (`RateMap` / `SpikingMap`) of ``maps``
        readout : "serial" (fig 4.8, WTA-local) or "averaging" (fig 4.7: parallel maps, the
            population average of the drive)
        """
        if readout not in READOUTS:
            raise ParameterError("PerturbationMap.readout", readout, f"one of {READOUTS}")
        g = np.asarray(goal, dtype=float)
        a0 = self.goal_input(g)
        u0, drive = self.maps[0].drive(a0)
        if drive <= 0.0:
            return PerturbationProposal(np.full(2, np.nan), np.zeros(2), [np.zeros(self.params.n)] * 2, 0.0)
        code = self.component_code
        if readout == "averaging":
            u1, d1 = self.parallel.drive(a0)
            acts = [u0, u1]
            comps = np.array([code.decode(u0, method="mean"), code.decode(u1, method="mean") if d1 > 0 else 0.0])
        else:
            acts = []
            act0 = _run(realisations[0], a0, rng, (u0, drive))
            c0 = code.decode(act0, method="wta_local", radius=self.params.radius) if act0.sum() > 0 else 0.0
            a1 = self.stage_input[1].encode([g_clip(g, self.goal_code), c0])
            u1, d1 = self.maps[1].drive(a1)
            act1 = _run(realisations[1], a1, rng, (u1, d1)) if d1 > 0 else np.zeros(self.params.n)
            c1 = code.decode(act1, method="wta_local", radius=self.params.radius) if act1.sum() > 0 else 0.0
            acts = [act0, act1]
            comps = np.array([c0, c1], dtype=float)
        return PerturbationProposal(comps, self.delta(g, comps), acts, float(drive))

    def learn(self, goal, components, dopamine: float) -> float:
        """Associate goal with the perturbation components that led to a grasp (thesis
        §4.3.4), in every stage (serial and parallel alike: the same data). Returns sum |dW|."""
        g = g_clip(np.asarray(goal, dtype=float), self.goal_code)
        c = np.clip(np.asarray(components, dtype=float), -1.0, 1.0)
        a0 = self.goal_code.encode(g)
        a1 = self.stage_input[1].encode([g, c[0]])
        p0, p1 = self.component_code.encode(c[0]), self.component_code.encode(c[1])
        n = self.rule.update(self.maps[0].weights, a0, p0, dopamine)
        n += self.rule.update(self.maps[1].weights, a1, p1, dopamine)
        n += self.rule.update(self.parallel.weights, a0, p1, dopamine)
        return n


def g_clip(g, code) -> np.ndarray:
    return np.clip(np.asarray(g, dtype=float), code.low, code.high)


def _run(realisation, a, rng, drive=None):
    # drive: the map's (u, peak) for ``a`` when the caller computed it already (rate only)
    if realisation.realisation == "rate":
        return np.asarray(realisation.run(a, rng=rng, drive=drive), dtype=float)
    return np.asarray(realisation.run(a), dtype=float)


# ---------------------------------------------------------------------------------------------
# F5: the causative map (thesis §5.1.3, fig 5.1; waypoints §7.3.1)
# ---------------------------------------------------------------------------------------------

CAUSATIVE_ACTIONS = ("squash", "bend")
_SHARED_SPIKING: dict = {}   # (n_pre, n_post, codegen) -> SpikingMap shared by the causative stages
# The unfolded simple recurrent network computes the plan's components in series: first the
# posture (the arm branch the plan runs on), then the waypoints in the order (w1y, w1x, w2y,
# w2x); each later stage sees the goal context and the decoded output of its parent stage (the
# recurrent copy of the SRN, unfolded): w1y that of the posture (the same object is approached
# differently with the elbow up), w1x and w2y that of w1y (above or below the object: it
# decides the direction of the push), w2x that of w1x.
POSTURE = "posture"
STAGE_OUTPUTS = (POSTURE, (0, 1), (0, 0), (1, 1), (1, 0))   # posture, then (waypoint, axis)
STAGE_PARENTS = (None, 0, 1, 1, 2)
# Without the posture stage (``CausativeMapParams.posture=False``, the thesis's map: every plan
# on the reach goal's branch), the four waypoint stages of the first version of the map.
WAYPOINT_ORDER = ((0, 1), (0, 0), (1, 1), (1, 0))
WAYPOINT_PARENTS = (None, 0, 0, 1)


def elbow_sign(posture: float) -> float:
    """The arm branch a posture component codes: its sign is that of the elbow angle
    (+1 elbow down, the reach's branch; -1 elbow up, the forearm reaching down over the object)."""
    return 1.0 if posture >= 0 else -1.0


@dataclass(frozen=True)
class CausativeMapParams:
    """F5 causative map parameters (thesis §5.1.3-5.1.4, §7.3.1).

    input_shape : (int, int)
        Neurons of the goal-context code (shoulder, elbow) over the joint limits. The goal
        context is the grasp plan of the object: the reach goal plus the F5 grasp
        perturbation (§5.1.6: "this perturbation is used as input to the new networks").
        32 x 32, as the perturbation map's goal code: the restricted area spans only about
        three spacings of a 24 x 24 code, so one plan served the whole area, and where the
        reach goal falls 5-6 cm short of a high lever the plan missed it (rate, 1500
        stage-3 attempts, 30 restricted tests, seeds 0-2: bend 73 / 97 / 97 % at 24 x 24,
        97 / 93 / 97 % at 32 x 32; squash 100 / 70 / 100 vs 100 / 90 / 100 %).
    n : int
        Neurons per waypoint component, preferred values evenly over [-1, 1] (thesis: 40,
        as the perturbation map's).
    n_condition : int
        Neurons of the coarse code of a parent stage's output in a later stage's
        conjunctive input.
    scale : float
        m per unit of a component. A waypoint ``c`` (two components) is the point
        ``FK(goal) + scale * c``: object-centred, the displacement from where the reach
        goal puts the hand, i.e. from the perceived object (§7.3.1: "all calculated in an
        object centered reference frame"); it becomes a change of the goal motor state
        through the body schema's inverse kinematics on the goal's arm branch. Measured
        (rate, restricted area, 2000 stage-3 attempts, 30 forced tests each): 0.12 m squash
        77-80 % / bend 63 %, 0.16 m 23-63 % / 80-83 %, 0.2 m 43-67 % / 70-97 % (seeds 0-1);
        with the parietal/prefrontal selection, 0.12 m: squash 43 % / 73 %, bend 67 % / 100 %
        (seeds 0 / 1). Run-to-run spread is large at 30 tests. Why 0.12 m caps squash: the
        reach goal puts the palm at the squashable's lower left on the elbow-down branch
        (forearm pointing up, about 60 deg), so every route comes from below; at 0.12 m no
        via point clears the object: forced squash with the learned plans 53 / 63 / 50 %
        (seeds 0-2, rate, 30 restricted tests), and in all 40 failures the object was
        knocked off its shelf before any squash; fixed hand-set plans reach at most 70 % at
        0.12 m, 90 % at 0.2 m (up-left, then down through the plate; 20 tests, seeds 0-1).
        At 0.2 m (rate, restricted, 1500 stage-3 attempts, the agent choosing): squash 87 /
        67 / 87 %, bend 100 / 63 / 100 %, grasp 83 / 53 / 67 % (seeds 0-2).
    learning_rate, learn_threshold, wta_threshold, radius : as `PerturbationMapParams`.
    reach_distance : m, F1 removes a waypoint when the hand (body schema: FK of the actual
        joint angles) is this close to it (§7.3.1: removed "when the arm reached the
        perturbed goal arm state"), then applies the next.
    posture : bool
        The map's first stage chooses the arm branch the plan runs on (a component whose
        sign is the elbow's, `elbow_sign`), and the waypoint stages are conditioned on it.
        Not in the thesis, whose plans all stay on the reach goal's branch: there the
        learned reach puts the palm below the squashable with the elbow down, so every
        squash route came from below and knocked the object off its shelf (every one of 40
        failures, rate, seeds 0-2); a squash from above needs the elbow up, as the scripted
        squash does. False: the four waypoint stages on the goal's branch (the first
        version of the map).
    actions : the causative actions (effects) the map has outputs for.
    upper_length, fore_length : m, the body schema.
    """

    input_shape: tuple = (32, 32)
    n: int = 40
    n_condition: int = 8
    scale: float = 0.2
    learning_rate: float = 0.3
    learn_threshold: float = 0.4
    wta_threshold: float = 0.5
    radius: int = 2
    reach_distance: float = 0.03
    posture: bool = True
    actions: tuple = CAUSATIVE_ACTIONS
    upper_length: float = 0.30
    fore_length: float = 0.25

    def __post_init__(self):
        if len(tuple(self.input_shape)) != 2:
            raise ParameterError("CausativeMapParams.input_shape", self.input_shape, "a pair of integers")
        for d, s in enumerate(self.input_shape):
            check_int(f"CausativeMapParams.input_shape[{d}]", s, low=3)
        check_int("CausativeMapParams.n", self.n, low=5)
        check_int("CausativeMapParams.n_condition", self.n_condition, low=2)
        check_positive("CausativeMapParams.scale", self.scale)
        check_range("CausativeMapParams.learning_rate", self.learning_rate, 1e-6, 1.0)
        check_range("CausativeMapParams.learn_threshold", self.learn_threshold, 0.0, 0.99)
        check_range("CausativeMapParams.wta_threshold", self.wta_threshold, 0.0, 0.99)
        check_int("CausativeMapParams.radius", self.radius, low=1)
        check_positive("CausativeMapParams.reach_distance", self.reach_distance)
        if not isinstance(self.posture, bool):
            raise ParameterError("CausativeMapParams.posture", self.posture, "True or False")
        acts = tuple(self.actions)
        if not acts or len(set(acts)) != len(acts) or not all(isinstance(a, str) and a for a in acts):
            raise ParameterError("CausativeMapParams.actions", self.actions, "distinct non-empty action names")
        check_positive("CausativeMapParams.upper_length", self.upper_length)
        check_positive("CausativeMapParams.fore_length", self.fore_length)


@dataclass
class CausativeProposal:
    """What the causative map proposes for one goal context and action.

    action : str
    waypoints : (2, 2) components in [-1, 1], rows (first, second) waypoint, columns (x, y);
        NaN when the map is silent (nothing learned for this action here)
    activities : list of (n,) activity of each stage, in stage order (`CausativeMap.stages`)
    drive : float, peak raw drive of the first stage
    posture : float, the posture component in [-1, 1] (its sign is the elbow's); NaN when
        the map is silent or has no posture stage (the plan runs on the goal's branch)
    """

    action: str
    waypoints: np.ndarray
    activities: list
    drive: float
    posture: float = float("nan")

    @property
    def silent(self) -> bool:
        return bool(np.isnan(self.waypoints).any())


class CausativeMap:
    """F5 causative map: goal context and action -> two waypoint perturbations (thesis §5.1.3,
    fig 5.1, an unfolded simple recurrent network).

    Parameters
    ----------
    joint_limits : array_like (2, 2), rad
        Span of the goal-context code.
    params : CausativeMapParams

    Notes
    -----
    For each action (the effect the plan is to cause: squash, bend) five serial stages,
    each a population of ``n`` neurons over [-1, 1] read out by WTA with local refinement
    (fig 4.9), compute the plan's posture (the arm branch, `elbow_sign`) and the components
    of two waypoints in the order of `STAGE_OUTPUTS`; a later stage sees the conjunctive code
    of the goal context and its parent stage's decoded output (`STAGE_PARENTS`): the
    unfolded recurrence, which keeps the two modes of a bend (from above with the elbow up,
    then down; from below, then up) from being averaged. With ``params.posture=False`` the
    four waypoint stages only (`WAYPOINT_ORDER`, `WAYPOINT_PARENTS`), on the goal's branch.

    The selected action gates which set of stages runs (the dlPFC plan, held through the
    movement): a conjunction of the plan units with the goal context, written as one weight
    block per action.

    Learning is the three-factor outstar rule of the perturbation map,
    :math:`\\Delta W_{ji} = \\eta D a_i (p_j - W_{ji})`, with ``p`` the code of the component
    of a plan that *caused* the effect and ``D`` the dopamine of the recognised effect
    (thesis §5.1.4, §5.1.6): the plan is stored under the effect it caused, whatever action
    was selected when it was tried. No action is defined by its movement.

    Execution (§7.3.1): F1 applies waypoint 1, removes it when the hand reaches it
    (`reach_distance`), then waypoint 2, then returns to the reach goal's hand position
    (`branch_goal`). On the other branch F1 first changes posture
    (`neurocausal.circuits.motor.posture_route`).
    """
    _state = ("joint_limits", "goal_code", "component_code", "condition_code", "stage_input", "maps", "realisation")
    _state_optional = ("realisation",)   # persisted by neurocausal.agentfile; realisation: per backend

    area = "F5"
    probeable = ("activities", "waypoints", "drive")

    def __init__(self, joint_limits, params: CausativeMapParams | None = None):
        from neurocausal.population import PopulationCode

        self.params = p = params or CausativeMapParams()
        lim = np.asarray(joint_limits, dtype=float)
        if lim.shape != (2, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
            raise ParameterError("CausativeMap.joint_limits", joint_limits, "a (2, 2) array of (low, high) rows")
        self.joint_limits = lim
        spacing = (lim[:, 1] - lim[:, 0]) / (np.array(p.input_shape) - 1)
        self.goal_code = GridCode(p.input_shape, lim[:, 0], lim[:, 1], sigma=spacing)
        self.component_code = PopulationCode(p.n, -1.0, 1.0)
        self.condition_code = PopulationCode(p.n_condition, -1.0, 1.0)
        conj = ConjunctiveCode([self.goal_code, self.condition_code])
        if p.posture:
            self.stages, self.parents = STAGE_OUTPUTS, STAGE_PARENTS
        else:
            self.stages, self.parents = WAYPOINT_ORDER, WAYPOINT_PARENTS
        self.stage_input = [self.goal_code if par is None else conj for par in self.parents]
        wta = WTAParams(threshold=p.wta_threshold)
        self.actions = tuple(p.actions)
        self.maps = {a: [PopulationMap(self.stage_input[k], self.component_code, wta=wta, name=f"F5c_{a}_{k}")
                         for k in range(len(self.stages))] for a in self.actions}
        self.rule = OutstarRule(learning_rate=p.learning_rate, pre_threshold=p.learn_threshold)
        self.realisation: dict = {}
        self.backend = None
        self.set_backend("rate")

    # -- realisations -----------------------------------------------------------------------
    def set_backend(self, backend: str, codegen: str = "cython", seeds=None) -> None:
        """Run the stages as rates (`RateMap`) or spiking networks (`SpikingMap`); both read
        the same weight arrays (as `Brain.set_backend`). ``seeds``: a `SeedTree` for the
        spiking networks (one stream per stage)."""
        from neurocausal.backends.rate import RateMap

        if backend not in ("rate", "spiking"):
            raise ParameterError("CausativeMap.backend", backend, "'rate' or 'spiking'")
        if backend == "rate":
            self.realisation = {k: RateMap(m) for k, m in self._named_maps().items()}
        else:
            # one spiking network per stage structure in this process (two: the first stage
            # and the conjunctive ones), shared by every stage, action and learner through
            # views that write their own weights before each run (`SharedSpikingMap`):
            # brian2 compiles per network, about a minute each on a loaded core
            from neurocausal.backends.spiking import SpikingMap
            from neurocausal.grasp import SharedSpikingMap
            from neurocausal.seeding import SeedTree

            seeds = seeds or SeedTree(0)
            self.realisation = {}
            for k, m in self._named_maps().items():
                key = (m.n_pre, m.n_post, codegen)
                net = _SHARED_SPIKING.get(key)
                if net is None:
                    net = _SHARED_SPIKING[key] = SpikingMap(m, seed=seeds.int_seed(f"F5c_{m.n_pre}"), codegen=codegen)
                self.realisation[k] = SharedSpikingMap(net, m)
        self.backend = backend

    def _named_maps(self) -> dict:
        return {m.name: m for a in self.actions for m in self.maps[a]}

    def _check_action(self, action) -> str:
        if action not in self.actions:
            raise ParameterError("CausativeMap.action", action, f"one of {self.actions}")
        return action

    # -- frame ------------------------------------------------------------------------------
    def forward(self, q) -> np.ndarray:
        """Body schema: palm position for joint angles ``q`` (m, shoulder frame)."""
        return body_forward(self.params.upper_length, self.params.fore_length, q)

    def _inverse(self, xy, elbow_sign: float):
        return body_inverse(self.params.upper_length, self.params.fore_length, xy, elbow_sign)

    def points(self, goal, waypoints) -> np.ndarray:
        """The waypoints as hand positions, (2, 2) m: ``FK(goal) + scale * c`` (object-centred)."""
        w = np.clip(np.asarray(waypoints, dtype=float).reshape(2, 2), -1.0, 1.0)
        return self.forward(np.asarray(goal, dtype=float)) + self.params.scale * w

    def branch_goal(self, goal, posture=None) -> np.ndarray:
        """The reach goal on the plan's arm branch (rad): ``goal`` itself when ``posture`` is
        None or NaN or codes the goal's own branch, else the joint angles that put the hand
        at the same place with the elbow the other way (body-schema inverse, joint limits
        clip)."""
        g = np.asarray(goal, dtype=float)
        if posture is None or not np.isfinite(posture) or elbow_sign(posture) == elbow_sign(g[1]):
            return g.copy()
        q = self._inverse(self.forward(g), elbow_sign(posture))
        if q is None:   # the schema's own FK is always reachable; kept for safety
            return g.copy()
        return np.clip(q, self.joint_limits[:, 0], self.joint_limits[:, 1])

    def deltas(self, goal, waypoints, posture=None) -> list:
        """The waypoints as changes (rad), one (2,) per waypoint, of the goal motor state on
        the plan's branch (`branch_goal`: with ``posture`` None, the goal's own branch); a
        point out of reach is pulled back toward the object until it is reachable, and
        joint limits clip."""
        g = self.branch_goal(goal, posture)
        h = self.forward(g)
        w = np.clip(np.asarray(waypoints, dtype=float).reshape(2, 2), -1.0, 1.0)
        out = []
        for c in w:
            dq = np.zeros(2)
            for s in (1.0, 0.8, 0.6, 0.4, 0.2):
                q = self._inverse(h + s * self.params.scale * c, g[1])
                if q is not None:
                    dq = q - g
                    break
            q = np.clip(g + dq, self.joint_limits[:, 0], self.joint_limits[:, 1])
            out.append(q - g)
        return out

    def distance(self, q, setpoint) -> float:
        """Body-schema distance of the hand at joint angles ``q`` from where ``setpoint`` puts
        it, m: what F1 compares with `reach_distance` to remove a waypoint."""
        return float(np.linalg.norm(self.forward(np.asarray(q, dtype=float)) - self.forward(np.asarray(setpoint, dtype=float))))

    # -- running ----------------------------------------------------------------------------
    def context_input(self, context) -> np.ndarray:
        return self.goal_code.encode(g_clip(context, self.goal_code))

    def confidence(self, context, action) -> float:
        """Peak drive of the first stage per unit input, in [0, 1]."""
        a = self.context_input(context)
        _, drive = self.maps[self._check_action(action)][0].drive(a)
        s = float(a.sum())
        return float(np.clip(drive / s, 0.0, 1.0)) if s > 0 else 0.0

    def _stage_inputs(self, g, decoded, k):
        par = self.parents[k]
        if par is None:
            return self.goal_code.encode(g)
        return self.stage_input[k].encode([g, decoded[par]])

    def propose(self, context, action, rng=None) -> CausativeProposal:
        """Run the stages of ``action`` in series on the goal context and read the posture
        and the two waypoints out (WTA-local readout of each stage's realisation)."""
        self._check_action(action)
        g = g_clip(context, self.goal_code)
        maps = self.maps[action]
        first = maps[0].drive(self.goal_code.encode(g))
        drive = first[1]
        if drive <= 0.0:
            return CausativeProposal(action, np.full((2, 2), np.nan), [np.zeros(self.params.n)] * len(maps), 0.0)
        decoded, acts = [], []
        w, posture = np.zeros((2, 2)), float("nan")
        for k, m in enumerate(maps):
            a = self._stage_inputs(g, decoded, k)
            # stage 0 (no parent) sees the goal code whose drive was read above
            u, d = first if k == 0 and self.parents[0] is None else m.drive(a)
            act = _run(self.realisation[m.name], a, rng, (u, d)) if d > 0 else np.zeros(self.params.n)
            c = self.component_code.decode(act, method="wta_local", radius=self.params.radius) if act.sum() > 0 else 0.0
            decoded.append(float(c))
            acts.append(act)
            if self.stages[k] == POSTURE:
                posture = float(c)
            else:
                i, j = self.stages[k]
                w[i, j] = c
        return CausativeProposal(action, w, acts, float(drive), posture)

    def default_posture(self, context) -> float:
        """The posture component of the context's own branch (+-0.5), what a plan without a
        posture choice runs on."""
        return 0.5 * elbow_sign(float(np.asarray(context, dtype=float)[1]))

    def learn(self, context, action, waypoints, dopamine: float, posture=None) -> float:
        """Store the plan (posture and two waypoints) that caused the effect ``action`` at
        this goal context, at rate ``dopamine`` (thesis §5.1.6); ``posture`` None or NaN:
        the context's own branch (`default_posture`). Returns sum |dW|."""
        self._check_action(action)
        g = g_clip(context, self.goal_code)
        w = np.clip(np.asarray(waypoints, dtype=float).reshape(2, 2), -1.0, 1.0)
        if posture is None or not np.isfinite(posture):
            posture = self.default_posture(context)
        comps = [float(np.clip(posture, -1.0, 1.0)) if st == POSTURE else float(w[st[0], st[1]])
                 for st in self.stages]
        n = 0.0
        for k, m in enumerate(self.maps[action]):
            a = self._stage_inputs(g, comps, k)
            n += self.rule.update(m.weights, a, self.component_code.encode(comps[k]), dopamine)
        return n
