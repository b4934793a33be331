"""F5: the perturbation map (thesis §3.4, §4.3) and the causative map (§5.1.3, §7.3.1).

Both maps compute a plan component by component, in series (thesis fig 4.8): each component
is a population of ``n`` neurons (40 in the thesis) over [-1, 1], read out by
winner-take-all with local refinement (fig 4.9); a later stage sees the conjunctive
(gain-field) code of the goal and of its parent stage's *decoded* output, so a stage never
combines the components of two different solutions. `SerialStages` is that chain, written
once; `PerturbationMap` (goal -> grasp perturbation) and `CausativeMap` (goal context and
action -> posture and two waypoints) are its users.

Learning, in every stage, is the three-factor outstar rule (`OutstarRule`),

.. math:: \\Delta W_{ji} = \\eta\\, D\\, a_i\\,(p_j - W_{ji}),

with ``a`` the stage's input, ``p`` the code of the component that led to the outcome and
``D`` the outcome's dopamine (thesis §4.3.4, §5.1.6).

F5's object-centred frames are in retinal units; a plan's hand displacement becomes a change
of the goal motor state through the inverse of the body schema the agent learned from
watching its hand (`neurocausal.circuits.body_schema`), on the goal's arm branch
(`pulled_back_delta`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_int, check_positive, check_range
from neurocausal.plasticity import LEARNING_RULES, TEACHING_RULE, OutstarRule, RewardModulatedSTDP
from neurocausal.population import GridCode, PopulationCode
from neurocausal.projection import PopulationMap, WTAParams

__all__ = [
    "FRAMES", "READOUTS", "CAUSATIVE_ACTIONS", "POSTURE", "STAGE_OUTPUTS", "STAGE_PARENTS", "WAYPOINT_ORDER",
    "WAYPOINT_PARENTS", "PULL_BACK", "elbow_sign", "g_clip", "check_joint_limits",
    "pulled_back_delta", "BodyFrame", "ConjunctiveCode", "SerialStages", "PerturbationMapParams", "PerturbationProposal",
    "PerturbationMap",
]

FRAMES = ("cartesian", "joint", "hand")
READOUTS = ("serial", "averaging")
CAUSATIVE_ACTIONS = ("squash", "bend")
# The causative map's stages: first the posture (the arm branch the plan runs on), then the
# waypoint components in the order (w1y, w1x, w2y, w2x); each later stage sees the goal
# context and the decoded output of its parent (the recurrent copy of the SRN, unfolded): w1y
# that of the posture, w1x and w2y that of w1y (above or below the object: the direction of
# the push), w2x that of w1x.
POSTURE = "posture"
STAGE_OUTPUTS = (POSTURE, (0, 1), (0, 0), (1, 1), (1, 0))   # posture, then (waypoint, axis)
STAGE_PARENTS = (None, 0, 1, 1, 2)
# Without the posture stage (``CausativeMapParams.posture=False``: every plan on the reach
# goal's branch, as in the thesis), the four waypoint stages.
WAYPOINT_ORDER = ((0, 1), (0, 0), (1, 1), (1, 0))
WAYPOINT_PARENTS = (None, 0, 0, 1)
# Fractions of a displacement tried, in order, until the body schema can reach it.
PULL_BACK = (1.0, 0.8, 0.6, 0.4, 0.2)


# -- the body schema ---------------------------------------------------------------------------
# F5's object-centred frames go through the agent's learned body schema
# (`neurocausal.circuits.body_schema.BodySchema`: joint angles -> the palm on the retina).
def elbow_sign(posture: float) -> float:
    """The arm branch a posture component codes: its sign is that of the elbow angle
    (+1 elbow down, the reach's branch; -1 elbow up, the forearm reaching down over the
    object)."""
    return 1.0 if posture >= 0 else -1.0


def g_clip(g, code) -> np.ndarray:
    """``g`` clipped to the span of ``code`` (a goal outside the grid codes as its edge)."""
    return np.clip(np.asarray(g, dtype=float), code.low, code.high)


def check_joint_limits(joint_limits, where: str) -> np.ndarray:
    """``joint_limits`` as a (2, 2) float array of finite (low, high) rows, rad.

    Raises
    ------
    ParameterError
        Any other shape, a non-finite value or a low not below its high.
    """
    lim = np.asarray(joint_limits, dtype=float)
    if lim.shape != (2, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
        raise ParameterError(where, joint_limits, "a (2, 2) array of (low, high) rows")
    return lim


def pulled_back_delta(body, g, h, scale: float, c, limits) -> np.ndarray:
    """The change of goal motor state ``g`` (rad) that moves the hand from ``h`` by
    ``scale * c`` (retinal units), on the goal's arm branch, through the learned body
    schema ``body`` (`BodySchema.inverse` from ``g``).

    .. math:: \\Delta q = \\mathrm{clip}(\\hat h^{-1}(h + s\\, \\mathrm{scale}\\, c)) - g

    with ``s`` the first of `PULL_BACK` for which the point is in reach (a point out of reach
    is pulled back toward the hand; none in reach: no change); the joint limits clip.
    """
    dq = np.zeros(2)
    for s in PULL_BACK:
        q = body.inverse(h + s * scale * np.asarray(c, dtype=float), g)
        if q is not None:
            dq = q - g
            break
    q = np.clip(g + dq, limits[:, 0], limits[:, 1])
    return q - g


class BodyFrame:
    """What an F5 map with object-centred frames shares: the learned body schema it was given
    (``self.body``), checked on use; a subclass names itself and what it needs it for."""

    _body_needed = "a BodySchema"

    def _body(self):
        if self.body is None:
            raise ParameterError(f"{type(self).__name__}.body", None, self._body_needed)
        return self.body

    def forward(self, q) -> np.ndarray:
        """Body schema: where the palm appears for joint angles ``q`` (retinal units)."""
        return self._body().forward(q)


# -- the serial stages ---------------------------------------------------------------------------
class ConjunctiveCode:
    """The product (gain-field) code of several population codes: neuron ``(i, k)`` fires at
    ``r_i(x) * s_k(y)``, so a stage that reads it learns the next component conditional on
    both (an additive input would learn the component's marginal over all goals).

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


class ExtendedCode:
    """A stage's input code with an extra block of ``extra`` units appended (the cIPS axis
    units of the causative map's context, `neurocausal.circuits.parietal.AxisCode`): the
    input layer of a stage that hears both the goal context and what the eye sees of the
    object."""

    _state = ("n", "base")   # persisted by neurocausal.agentfile (its codes are its owner's)

    def __init__(self, base, extra: int, extra_mass: float = 0.0):
        self.base, self.extra = base, int(extra)
        self.n = int(base.n) + self.extra
        # the summed activity the extra block adds to a stimulus's bump (the spiking map's
        # fixed input jump is scaled by the bump's mass, `backends.spiking.bump_mass`)
        self.extra_mass = float(extra_mass)

    def encode(self, values) -> np.ndarray:   # the base part only; the block is appended by the chain
        return self.base.encode(values)


def _run(realisation, a, rng, drive=None):
    # drive: the map's (u, peak) for ``a`` when the caller computed it already (rate only)
    if realisation.realisation == "rate":
        return np.asarray(realisation.run(a, rng=rng, drive=drive), dtype=float)
    return np.asarray(realisation.run(a), dtype=float)


class SerialStages:
    """A chain of population-coded stages computed in series (thesis fig 4.8, the unfolded
    SRN of §5.1.3).

    Stage ``k`` outputs one component ``c_k`` in [-1, 1] on ``component_code`` (``n``
    neurons). Its input is the goal code ``g`` when it has no parent, else the conjunctive
    code ``g x c(c_parent)`` of the goal and its parent's decoded output on the coarse
    ``condition_code``. Each stage is read out by WTA with local refinement (fig 4.9).

    Parameters
    ----------
    joint_limits : (2, 2) array, rad
        Span of the goal code (`check_joint_limits`).
    input_shape : (int, int)
        Neurons of the goal code (shoulder, elbow); tuning width one grid spacing.
    n, n_condition : int
        Neurons of a component and of a parent's code in a conjunctive input.
    parents : sequence of (int or None)
        ``parents[k]``: the stage whose output stage ``k`` reads (None: the goal only).
    radius : int
        Neighbourhood of the winner in the WTA-local readout.

    Attributes
    ----------
    goal_code, component_code, condition_code : the codes
    stage_input : list, the input code of each stage (the goal code or one shared
        `ConjunctiveCode`)

    The stages' weights live in `PopulationMap` s that the users hold (`maps`); the chain
    runs and teaches any list of them with these inputs.
    """

    def __init__(self, joint_limits, input_shape, n: int, n_condition: int, parents, radius: int = 2,
                 extra_n: int = 0, extra_mass: float = 0.0):
        lim = np.asarray(joint_limits, dtype=float)
        spacing = (lim[:, 1] - lim[:, 0]) / (np.array(input_shape) - 1)
        self.goal_code = GridCode(input_shape, lim[:, 0], lim[:, 1], sigma=spacing)
        self.component_code = PopulationCode(n, -1.0, 1.0)
        self.condition_code = PopulationCode(n_condition, -1.0, 1.0)
        self.parents = tuple(parents)
        self.radius = int(radius)
        conj = ConjunctiveCode([self.goal_code, self.condition_code])
        self.stage_input = [self.goal_code if par is None else conj for par in self.parents]
        # every stage also hears ``extra_n`` context units (0: the goal context only)
        self.extra_n = int(extra_n)
        if self.extra_n:
            self.stage_input = [ExtendedCode(c, self.extra_n, extra_mass) for c in self.stage_input]

    def __len__(self) -> int:
        return len(self.parents)

    def maps(self, names, wta: WTAParams) -> list:
        """Fresh (zero-weight) `PopulationMap` s of the stages, named ``names[k]``."""
        return [PopulationMap(self.stage_input[k], self.component_code, wta=wta, name=names[k])
                for k in range(len(self))]

    def stage_input_of(self, g, decoded, k: int, extra=None) -> np.ndarray:
        """The input activity of stage ``k`` for goal ``g`` (clipped) and the components
        ``decoded`` so far; ``extra`` the activity of the extra context units (None: silent)."""
        par = self.parents[k]
        a = self.goal_code.encode(g) if par is None else self.stage_input[k].encode([g, decoded[par]])
        if not self.extra_n:
            return a
        e = np.zeros(self.extra_n) if extra is None else np.asarray(extra, dtype=float)
        if e.shape != (self.extra_n,):
            raise ParameterError("SerialStages.extra", f"shape {e.shape}", f"shape ({self.extra_n},)")
        return np.concatenate([a, e])

    def decode(self, act) -> float:
        """WTA-local readout of a stage's activity (0 when silent)."""
        if act.sum() > 0:
            return self.component_code.decode(act, method="wta_local", radius=self.radius)
        return 0.0

    def run(self, maps, realisations, g, rng=None, first=None, extra=None) -> tuple[list, list]:
        """Run the stages in series on goal ``g`` (clipped to the goal code).

        Parameters
        ----------
        maps : list of PopulationMap, one per stage
        realisations : list of `RateMap` / `SpikingMap` of ``maps``
        rng : Generator for the rate realisation's noise
        first : (u, peak), optional, ``maps[0].drive`` of stage 0's input, if known
        extra : (extra_n,) activity of the extra context units, optional

        Returns
        -------
        (decoded, activities) : the components (floats) and each stage's activity
        """
        decoded, acts = [], []
        n = self.component_code.n
        for k, m in enumerate(maps):
            a = self.stage_input_of(g, decoded, k, extra)
            u, d = first if k == 0 and first is not None and self.parents[0] is None else m.drive(a)
            act = _run(realisations[k], a, rng, (u, d)) if d > 0 else np.zeros(n)
            decoded.append(float(self.decode(act)))
            acts.append(act)
        return decoded, acts

    def learn(self, maps, rule, g, components, dopamine: float, extra=None, realisations=None,
              delay: float | None = None, pre_threshold: float = 0.0) -> float:
        """Teach every stage its component of a successful plan (thesis §4.3.4): stage ``k``
        associates its input with ``component_code.encode(c_k)``.

        ``rule`` an `OutstarRule` (on the weights), or a `RewardModulatedSTDP`: a reward
        window per stage in which the stage's input and a population coding the executed
        component fire, in ``realisations[k]``'s spiking network when it is plastic, else as
        the rule's mean field (`RewardModulatedSTDP.reward_window`; ``delay``: a distal
        reward, released that long after the window; ``pre_threshold``: the stages' learn
        threshold, for `RewardModulatedSTDP.pre_gate`). Returns sum |dW|."""
        n = 0.0
        for k, m in enumerate(maps):
            a = self.stage_input_of(g, components, k, extra)
            p = self.component_code.encode(components[k])
            if isinstance(rule, RewardModulatedSTDP):
                n += rule.reward_window(m, a, p, dopamine, None if realisations is None else realisations[k],
                                        delay=delay, pre_threshold=pre_threshold)
            else:
                n += rule.update(m.weights, a, p, dopamine)
        return n



# -- the perturbation map (thesis §4.3) -------------------------------------------------------
@dataclass(frozen=True)
class PerturbationMapParams:
    """F5 perturbation map parameters (thesis §4.3.3-4.3.4).

    input_shape : (int, int)
        Neurons of the goal-motor-state code (shoulder, elbow) over the joint limits.
    n : int
        Neurons per perturbation component, preferred values evenly over [-1, 1] (thesis: 40).
    n_condition : int
        Neurons of the coarse code of an earlier component in the conjunctive input of a
        later stage.
    frame : "hand" | "cartesian" | "joint"
        ``"cartesian"``: a component pair is an object-centred displacement (dx, dy) of the
        perceived target, ``scale`` retinal units per unit (thesis §4.3.1: "a small change to the
        location that the model perceives the object to be in"; §7.3.1: object centred),
        turned into a change of the goal through the body schema's inverse on the goal's arm
        branch. ``"joint"``: (dq1, dq2), ``scale`` rad per unit (the joint-space delta of
        §4.3.2). ``"hand"``: object-centred too, in the axes of the hand at the goal
        (§7.3.1): component 0 along the goal posture's forearm (negative: back from the
        object, the approach axis), component 1 across it, so the same displacement means
        the same approach everywhere in the workspace.
    scale : float
        retinal units (hand, cartesian; the visual field spans [-1, 1], about 0.94 m of
        this world) or rad (joint) per unit of a component. 0.25 (about 12 cm) is the scale
        the causative stage was measured with; `studies/reach_to_grasp.py` uses 0.34 (about
        16 cm, its ``F5_PARAMS``).
    learning_rate : float
        eta of the outstar three-factor rule, per unit dopamine.
    learn_threshold : float
        Inputs less active than this do not learn (bounds the reach of one experience).
    wta_threshold : float
        Lateral inhibition in each component population.
    radius : int
        Neighbourhood of the winner in the WTA-local readout (fig 4.9).
    learning_rule : {"rate-outstar", "r-stdp"}
        "rate-outstar" (default): the outstar rule on the weights after the lift. "r-stdp"
        (issue 19, item 5): reward-modulated STDP in each stage's spiking network — the plan
        window leaves eligibility, which decays over the movement; at the lift a reward
        window in which the stage's input and a population coding the executed component
        fire, the VTA releasing the grasp's dopamine (`SerialStages.learn`); in the rate
        realisation the rule's mean field.
    rstdp : RewardModulatedSTDP
        The rule for "r-stdp": `neurocausal.plasticity.TEACHING_RULE`, stage 1's (teacher
        forcing, no eligibility from reading a plan: stage 2 in spikes, dev seeds 0 / 1,
        91.7 / 98.3 % of spiking tests, 88.3 / 91.7 % with teacher forcing alone).
    Notes
    -----
    The measurements behind these defaults are in
    ``docs/notes/2026-12-17-f5-and-backends.md``.
    """

    input_shape: tuple = (32, 32)
    n: int = 40
    n_condition: int = 8
    frame: str = "hand"
    scale: float = 0.25
    learning_rate: float = 0.3
    learn_threshold: float = 0.1
    wta_threshold: float = 0.5
    radius: int = 2
    learning_rule: str = "rate-outstar"
    rstdp: RewardModulatedSTDP = TEACHING_RULE

    _retired_fields = ("upper_length", "fore_length")   # the given link lengths of files before 2026-12-17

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
        if self.learning_rule not in LEARNING_RULES:
            raise ParameterError("PerturbationMapParams.learning_rule", self.learning_rule, f"one of {LEARNING_RULES}")
        if not isinstance(self.rstdp, RewardModulatedSTDP):
            raise ParameterError("PerturbationMapParams.rstdp", self.rstdp, "a RewardModulatedSTDP")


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


class PerturbationMap(BodyFrame):
    """F5: goal motor state -> a perturbation of the goal (thesis §4.3.3, fig 4.8).

    Parameters
    ----------
    joint_limits : array_like (2, 2), rad
        Span of the goal code.
    params : PerturbationMapParams
    body : BodySchema, optional
        The learned body schema of the object-centred frames (the brain's); needed by the
        hand and cartesian frames only.

    Notes
    -----
    Two components computed in series by `SerialStages` (fig 4.8): stage 0 maps the goal
    code ``g`` to the first component; stage 1 maps the conjunctive code ``g x c(x_0)`` of
    the goal and the *decoded* first component to the second. Stage 1 sees which mode stage
    0 chose, so the components of two different solutions are never combined.

    For the comparison of fig 4.7 the map also holds the *parallel* network the thesis
    started with: one map per component from the goal alone, trained on the same data, read
    out by the average over the whole population (``readout="averaging"``), the mean field
    of a network without lateral inhibition.

    Learning: the outstar rule, :math:`\\Delta W_{ji} = \\eta D a_i (p_j - W_{ji})`, ``p`` the
    code of the component that led to the grasp, ``D`` the grasp's dopamine (thesis §4.3.4:
    stable grasps weighted highest; see `neurocausal.grasp`).
    """

    _state = ("maps", "parallel")   # persisted by neurocausal.agentfile

    area = "F5"
    probeable = ("activities", "components", "delta", "drive")

    def __init__(self, joint_limits, params: PerturbationMapParams | None = None, body=None):
        self.params = p = params or PerturbationMapParams()
        self.body = body
        self.joint_limits = check_joint_limits(joint_limits, "PerturbationMap.joint_limits")
        chain = SerialStages(self.joint_limits, p.input_shape, p.n, p.n_condition, (None, 0), p.radius)
        self.goal_code, self.component_code = chain.goal_code, chain.component_code
        self.condition_code, self.stage_input = chain.condition_code, chain.stage_input
        wta = WTAParams(threshold=p.wta_threshold)
        self.maps = chain.maps(("F5_0", "F5_1"), wta)
        # fig 4.7: the parallel network (component 1 from the goal alone), same data
        self.parallel = PopulationMap(self.goal_code, self.component_code, wta=wta, name="F5_1par")
        self.rule = OutstarRule(learning_rate=p.learning_rate, pre_threshold=p.learn_threshold)
        # the spiking realisation's plastic synapses (None: the rate outstar rule)
        self.plasticity = p.rstdp if p.learning_rule == "r-stdp" else None
        self._chain = chain

    # -- frame ------------------------------------------------------------------------------
    _body_needed = "a BodySchema for the hand and cartesian frames"

    def delta(self, goal, components) -> np.ndarray:
        """The change of the goal motor state (rad) for perturbation ``components``.

        Joint frame: ``scale * c``. Cartesian and hand frames: ``h^-1(h(goal) + scale * c) -
        goal`` with ``h`` the learned body schema, on the goal's branch, ``c`` first turned
        into the hand's axes (hand frame: `BodySchema.hand_axis`); a
        target out of reach is pulled back toward the goal (`pulled_back_delta`). Joint
        limits clip.
        """
        p = self.params
        g = np.asarray(goal, dtype=float)
        c = np.clip(np.asarray(components, dtype=float), -1.0, 1.0)
        if p.frame == "joint":
            q = np.clip(g + p.scale * c, self.joint_limits[:, 0], self.joint_limits[:, 1])
            return q - g
        body = self._body()
        h = body.forward(g)
        if p.frame == "hand":
            u = body.hand_axis(g)
            c = c[0] * u + c[1] * np.array([-u[1], u[0]])
        return pulled_back_delta(body, g, h, p.scale, c, self.joint_limits)

    def displacement(self, goal, components) -> np.ndarray:
        """The perturbation as a hand displacement, retinal units (for figs 4.10-4.11)."""
        g = np.asarray(goal, dtype=float)
        return self.forward(g + self.delta(g, components)) - self.forward(g)

    # -- running ----------------------------------------------------------------------------
    def goal_input(self, goal) -> np.ndarray:
        """The goal code's activity for ``goal`` (clipped to the code's span)."""
        return self.goal_code.encode(g_clip(goal, self.goal_code))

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
        rng : Generator of the rate realisation's noise
        """
        if readout not in READOUTS:
            raise ParameterError("PerturbationMap.readout", readout, f"one of {READOUTS}")
        g = np.asarray(goal, dtype=float)
        a0 = self.goal_input(g)
        u0, drive = self.maps[0].drive(a0)
        if drive <= 0.0:
            return PerturbationProposal(np.full(2, np.nan), np.zeros(2), [np.zeros(self.params.n)] * 2, 0.0)
        if readout == "averaging":
            code = self.component_code
            u1, d1 = self.parallel.drive(a0)
            acts = [u0, u1]
            comps = np.array([code.decode(u0, method="mean"), code.decode(u1, method="mean") if d1 > 0 else 0.0])
        else:
            decoded, acts = self._chain.run(self.maps, realisations, g_clip(g, self.goal_code), rng, (u0, drive))
            comps = np.array(decoded, dtype=float)
        return PerturbationProposal(comps, self.delta(g, comps), acts, float(drive))

    def learn(self, goal, components, dopamine: float, realisations=None) -> float:
        """Associate goal with the perturbation components that led to a grasp (thesis
        §4.3.4), in every stage (serial and parallel alike: the same data). Returns sum |dW|.

        ``realisations``: the stages' realisations; with ``learning_rule="r-stdp"`` a plastic
        spiking one learns in its network (`SerialStages.learn`). The parallel network of
        fig 4.7 has no spiking realisation: it learns by the rule's mean field."""
        g = g_clip(goal, self.goal_code)
        c = np.clip(np.asarray(components, dtype=float), -1.0, 1.0)
        rule = self.rule if self.plasticity is None else self.plasticity
        n = self._chain.learn(self.maps, rule, g, [c[0], c[1]], dopamine, realisations=realisations,
                              pre_threshold=self.rule.pre_threshold)
        a0, p1 = self.goal_code.encode(g), self.component_code.encode(c[1])
        if self.plasticity is None:
            n += self.rule.update(self.parallel.weights, a0, p1, dopamine)
        else:
            n += self.plasticity.reward_window(self.parallel, a0, p1, dopamine, pre_threshold=self.rule.pre_threshold)
        return n


_CAUSATIVE_NAMES = ("CausativeMap", "CausativeMapParams", "CausativeProposal")


def __getattr__(name):
    # the causative map lives in `neurocausal.circuits.f5_causative` (it imports this module)
    if name in _CAUSATIVE_NAMES:
        from . import f5_causative

        return getattr(f5_causative, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
