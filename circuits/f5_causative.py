"""F5 causative map: goal context and action -> the posture and two waypoints of a plan
(thesis §5.1.3, fig 5.1, an unfolded simple recurrent network; waypoints §7.3.1).

One `SerialStages` chain per action (`neurocausal.circuits.f5`); the stage outputs and their
parents are `STAGE_OUTPUTS` / `STAGE_PARENTS` (or `WAYPOINT_ORDER` / `WAYPOINT_PARENTS`
without the posture stage).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_int, check_positive, check_range
from neurocausal.population import GridCode
from neurocausal.plasticity import LEARNING_RULES, TEACHING_RULE, OutstarRule, RewardModulatedSTDP
from neurocausal.projection import WTAParams

from .parietal import AxisCode
from .f5 import (
    CAUSATIVE_ACTIONS,
    POSTURE,
    STAGE_OUTPUTS,
    STAGE_PARENTS,
    WAYPOINT_ORDER,
    WAYPOINT_PARENTS,
    BodyFrame,
    SerialStages,
    check_joint_limits,
    elbow_sign,
    g_clip,
    pulled_back_delta,
)

__all__ = ["CausativeMapParams", "CausativeProposal", "CausativeMap"]

@dataclass(frozen=True)
class CausativeMapParams:
    """F5 causative map parameters (thesis §5.1.3-5.1.4, §7.3.1).

    input_shape : (int, int)
        Neurons of the goal-context code (shoulder, elbow) over the joint limits. The goal
        context is the grasp plan of the object: the reach goal plus the F5 grasp
        perturbation (§5.1.6: "this perturbation is used as input to the new networks").
    n : int
        Neurons per waypoint component, preferred values evenly over [-1, 1] (thesis: 40,
        as the perturbation map's).
    n_condition : int
        Neurons of the coarse code of a parent stage's output in a later stage's
        conjunctive input.
    scale : float
        retinal units per unit of a component (0.43: about 20 cm in this world). A waypoint
        ``c`` (two components) is the point ``h(goal) + scale * c``, ``h`` the learned body
        schema: object-centred, the displacement from where the reach goal puts the hand,
        i.e. from the perceived object (§7.3.1: "all calculated in an object centered
        reference frame"); it becomes a change of the goal motor state through the body
        schema's inverse on the goal's arm branch.
    learning_rate, learn_threshold, wta_threshold, radius : as `PerturbationMapParams`.
    reach_distance : retinal units (0.064: about 3 cm), F1 removes a waypoint when the hand
        (the body schema's estimate from the actual joint angles) is this close to it (§7.3.1: removed "when the arm reached the
        perturbed goal arm state"), then applies the next.
    posture : bool
        The map's first stage chooses the arm branch the plan runs on (a component whose
        sign is the elbow's, `elbow_sign`), and the waypoint stages are conditioned on it.
        Not in the thesis, whose plans all stay on the reach goal's branch (a squash from
        above needs the elbow up, as the scripted squash does). False: the four waypoint
        stages on the goal's branch (the first version of the map).
    actions : the causative actions (effects) the map has outputs for.
    axis_units : int
        cIPS axis-orientation units (`neurocausal.circuits.parietal.AxisCode`) that every
        stage hears beside the goal context (issue 18: the plan for a tilted squashable or
        lever depends on its axis, which the goal posture does not tell). 0: the goal
        context only (the thesis's map; files saved before the field existed).
    axis_kappa : float
        Their tuning sharpness (`AxisCode.kappa`).
    axis_direction : bool
        As many units again coding where the axis points (the thin end, from the percept's
        skew: which way a lever is mounted), `AxisCode.direction`.
    axis_across : bool
        As many units again coding on which side of the axis a thin part sticks out (from
        the percept's ``skew_across``: where a lever's stop stands, so which way it bends),
        `AxisCode.across`.
    axis_place : (int, int)
        (0, 0): the axis block is heard beside the goal context, the same for every place
        (additive). (rows, cols): a basis-function block instead, units tuned jointly to a
        coarse place (a rows x cols grid over the joint limits) and to the object's axis and
        direction (`AxisCode` with ``exclusive``), so that each place and pose can hold its
        own plan (``docs/notes/2026-12-18-flipped-lever.md``: an additive block cannot
        outweigh the goal block's mixture of two mountings).
    axis_gain : float in (0, 1]
        The axis units' peak rate relative to the goal code's (`AxisCode.gain`): how much of
        a stage's input the object's axis is beside the goal context. The two blocks add, so
        the axis weights (the mean plan of each pose) pull every plan toward a constant: at 1
        a fixed lever's bends fell to 80 % on dev seed 0. The rule learns only inputs above
        ``learn_threshold`` (0.4), so the gain also says how many axis units learn: at 0.5
        only each ring's peak (enough for two tilts at one place, not for two mountings of a
        lever), at 0.25 none (``docs/notes/2026-12-18-axis-gain.md``).
    learning_rule : {"rate-outstar", "r-stdp"}
        "rate-outstar" (default): the outstar rule on the weights. "r-stdp" (issue 19):
        reward-modulated STDP — with the spiking backend in each stage's own plastic network,
        with the rate one as its mean field (`neurocausal.plasticity.RewardModulatedSTDP.reward_window`).
    rstdp : RewardModulatedSTDP
        The rule for "r-stdp": `neurocausal.plasticity.TEACHING_RULE`, stage 1's (teacher
        forcing, no eligibility from reading a plan; measured in stages 1 and 2, not yet in
        stage 3: the distal window is a reward window, so ``reward_delay`` is unaffected).
    reward_delay : float or None, s
        With "r-stdp": None, the recognised effect's dopamine is released while the plan's
        components drive the stages (a teaching window at the recognition); a number, the plan
        is held for the window at planning and the dopamine comes ``reward_delay`` s after it,
        so only the eligibility trace credits the plan (the distal reward, issue 19 item 2).

    Notes
    -----
    The measurements behind these defaults are in
    ``docs/notes/2026-12-17-f5-and-backends.md``.
    """

    input_shape: tuple = (32, 32)
    n: int = 40
    n_condition: int = 8
    scale: float = 0.43
    learning_rate: float = 0.3
    learn_threshold: float = 0.4
    wta_threshold: float = 0.5
    radius: int = 2
    reach_distance: float = 0.064
    posture: bool = True
    actions: tuple = CAUSATIVE_ACTIONS
    axis_units: int = 16
    axis_kappa: float = 2.0
    axis_direction: bool = True
    axis_gain: float = 0.5
    axis_place: tuple = (0, 0)
    axis_across: bool = False
    learning_rule: str = "rate-outstar"
    rstdp: RewardModulatedSTDP = TEACHING_RULE
    reward_delay: float | None = None

    _retired_fields = ("upper_length", "fore_length")   # the given link lengths of files before 2026-12-17
    _absent_fields = {"axis_units": 0, "axis_direction": False, "axis_gain": 1.0, "axis_across": False}   # what a file saved before a field existed had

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
        if self.axis_units != 0:
            check_int("CausativeMapParams.axis_units", self.axis_units, low=4, high=1000)
        check_positive("CausativeMapParams.axis_kappa", self.axis_kappa)
        if not isinstance(self.axis_direction, bool):
            raise ParameterError("CausativeMapParams.axis_direction", self.axis_direction, "True or False")
        if not isinstance(self.axis_across, bool):
            raise ParameterError("CausativeMapParams.axis_across", self.axis_across, "True or False")
        check_range("CausativeMapParams.axis_gain", self.axis_gain, 1e-6, 1.0)
        place = tuple(self.axis_place)
        if len(place) != 2 or not all(isinstance(v, (int, np.integer)) for v in place) or (
                tuple(place) != (0, 0) and min(place) < 2):
            raise ParameterError("CausativeMapParams.axis_place", self.axis_place,
                                 "(0, 0) or a pair of integers >= 2 (rows, cols of the coarse place grid)")
        object.__setattr__(self, "axis_place", tuple(int(v) for v in place))
        if self.learning_rule not in LEARNING_RULES:
            raise ParameterError("CausativeMapParams.learning_rule", self.learning_rule, f"one of {LEARNING_RULES}")
        if not isinstance(self.rstdp, RewardModulatedSTDP):
            raise ParameterError("CausativeMapParams.rstdp", self.rstdp, "a RewardModulatedSTDP")
        if self.reward_delay is not None:
            check_range("CausativeMapParams.reward_delay", self.reward_delay, 0.0, 60.0)
        acts = tuple(self.actions)
        if not acts or len(set(acts)) != len(acts) or not all(isinstance(a, str) and a for a in acts):
            raise ParameterError("CausativeMapParams.actions", self.actions, "distinct non-empty action names")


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


class CausativeMap(BodyFrame):
    """F5 causative map: goal context and action -> two waypoint perturbations (thesis §5.1.3,
    fig 5.1, an unfolded simple recurrent network).

    Parameters
    ----------
    joint_limits : array_like (2, 2), rad
        Span of the goal-context code.
    params : CausativeMapParams
    body : BodySchema
        The agent's learned body schema (the brain's): the waypoints' frame.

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

    def __init__(self, joint_limits, params: CausativeMapParams | None = None, body=None):
        self.params = p = params or CausativeMapParams()
        self.body = body
        self.joint_limits = check_joint_limits(joint_limits, "CausativeMap.joint_limits")
        stages, parents = (STAGE_OUTPUTS, STAGE_PARENTS) if p.posture else (WAYPOINT_ORDER, WAYPOINT_PARENTS)
        # the object's axis as cIPS sees it (None: the goal context only)
        conj = bool(p.axis_units) and p.axis_place != (0, 0)
        self.axis = AxisCode(p.axis_units, p.axis_kappa, direction=p.axis_direction, gain=p.axis_gain,
                             exclusive=conj, across=p.axis_across) if p.axis_units else None
        # the basis-function block's coarse place code (None: the additive block)
        self.place_code = GridCode(p.axis_place, self.joint_limits[:, 0], self.joint_limits[:, 1]) if conj else None
        extra_n, extra_mass = (0, 0.0) if self.axis is None else (self.axis.n, self.axis.mass)
        if conj:
            centre = self.joint_limits.mean(axis=1)
            extra_n, extra_mass = extra_n * self.place_code.n, extra_mass * float(self.place_code.encode(centre).sum())
        chain = SerialStages(self.joint_limits, p.input_shape, p.n, p.n_condition, parents, p.radius,
                             extra_n=extra_n, extra_mass=extra_mass)
        self.goal_code, self.component_code = chain.goal_code, chain.component_code
        self.condition_code = chain.condition_code
        self.stages, self.parents = stages, parents
        self.stage_input = chain.stage_input
        wta = WTAParams(threshold=p.wta_threshold)
        self.actions = tuple(p.actions)
        self.maps = {a: chain.maps([f"F5c_{a}_{k}" for k in range(len(stages))], wta) for a in self.actions}
        self.rule = OutstarRule(learning_rate=p.learning_rate, pre_threshold=p.learn_threshold)
        # the spiking realisation's plastic synapses (None: the rate outstar rule)
        self.plasticity = p.rstdp if p.learning_rule == "r-stdp" else None
        self.realisation: dict = {}
        self.backend = None
        self._chain = chain
        self.set_backend("rate")

    # -- realisations -----------------------------------------------------------------------
    def set_backend(self, backend: str, codegen: str = "cython", seeds=None, plastic: bool = True) -> None:
        """Run the stages as rates (`RateMap`) or spiking networks (`SpikingMap`); both read
        the same weight arrays (as `Brain.set_backend`). ``seeds``: a `SeedTree` for the
        spiking networks (one stream per stage). ``plastic`` (with ``learning_rule="r-stdp"``):
        each stage its own plastic network, to learn in spikes; False: the shared,
        non-plastic networks (tests: no new compile per stage, no eligibility left behind)."""
        from neurocausal.backends.simulator import simulator

        if backend not in ("rate", "spiking"):
            raise ParameterError("CausativeMap.backend", backend, "'rate' or 'spiking'")
        if backend == "rate":
            sim = simulator()
            self.realisation = {k: sim.build("population_map", m, realisation="rate")
                                for k, m in self._named_maps().items()}
        elif self.plasticity is not None and plastic:
            # learning in spikes: each stage of each action its own plastic network (its
            # eligibility traces are its own; a shared network would mix them)
            from neurocausal.backends.spiking import SpikingMap
            from neurocausal.seeding import SeedTree

            seeds = seeds or SeedTree(0)
            self.realisation = {k: SpikingMap(m, seed=seeds.int_seed(k), codegen=codegen, plasticity=self.plasticity)
                                for k, m in self._named_maps().items()}
        else:
            # one spiking network per stage structure in this process (two: the first stage
            # and the conjunctive ones), shared by every stage, action and learner through
            # views that write their own weights before each run (`SharedSpikingMap`):
            # brian2 compiles per network, about a minute each on a loaded core
            from neurocausal.backends.shared import SharedSpikingMap, shared_network
            from neurocausal.seeding import SeedTree

            seeds = seeds or SeedTree(0)
            self.realisation = {}
            for k, m in self._named_maps().items():
                net = shared_network("causative_map", (m.n_pre, m.n_post, codegen), m, seeds.int_seed(f"F5c_{m.n_pre}"),
                                     codegen)
                self.realisation[k] = SharedSpikingMap(net, m)
        self.backend = backend

    def _named_maps(self) -> dict:
        return {m.name: m for a in self.actions for m in self.maps[a]}

    def _check_action(self, action) -> str:
        if action not in self.actions:
            raise ParameterError("CausativeMap.action", action, f"one of {self.actions}")
        return action

    # -- frame ------------------------------------------------------------------------------
    _body_needed = "a BodySchema (the waypoints' frame)"

    def points(self, goal, waypoints) -> np.ndarray:
        """The waypoints as hand positions, (2, 2) retinal units: ``h(goal) + scale * c``
        (object-centred)."""
        w = np.clip(np.asarray(waypoints, dtype=float).reshape(2, 2), -1.0, 1.0)
        return self.forward(np.asarray(goal, dtype=float)) + self.params.scale * w

    def branch_goal(self, goal, posture=None) -> np.ndarray:
        """The reach goal on the plan's arm branch (rad): ``goal`` itself when ``posture`` is
        None or NaN or codes the goal's own branch, else the joint angles that put the hand
        at the same place with the elbow the other way (the learned body schema's inverse,
        `BodySchema.other_branch`; joint limits clip)."""
        g = np.asarray(goal, dtype=float)
        if posture is None or not np.isfinite(posture) or elbow_sign(posture) == elbow_sign(g[1]):
            return g.copy()
        q = self._body().other_branch(g)
        if q is None:   # the learned schema found no posture there on the other branch
            return g.copy()
        return np.clip(q, self.joint_limits[:, 0], self.joint_limits[:, 1])

    def deltas(self, goal, waypoints, posture=None, branch_goal=None) -> list:
        """The waypoints as changes (rad), one (2,) per waypoint, of the goal motor state on
        the plan's branch (`branch_goal`: with ``posture`` None, the goal's own branch); a
        point out of reach is pulled back toward the object until it is reachable
        (`pulled_back_delta`), and joint limits clip. ``branch_goal``: that goal when the
        caller has it already (its inverse search is most of a plan's cost)."""
        p = self.params
        g = self.branch_goal(goal, posture) if branch_goal is None else np.asarray(branch_goal, dtype=float)
        body = self._body()
        h = body.forward(g)
        w = np.clip(np.asarray(waypoints, dtype=float).reshape(2, 2), -1.0, 1.0)
        return [pulled_back_delta(body, g, h, p.scale, c, self.joint_limits) for c in w]

    def distance(self, q, setpoint) -> float:
        """Body-schema distance of the hand at joint angles ``q`` from where ``setpoint`` puts
        it, retinal units: what F1 compares with `reach_distance` to remove a waypoint."""
        body = self._body()
        return float(np.linalg.norm(body.forward(np.asarray(q, dtype=float)) - body.forward(np.asarray(setpoint, dtype=float))))

    # -- running ----------------------------------------------------------------------------
    def context_input(self, context) -> np.ndarray:
        """The goal-context code's activity for ``context`` (clipped to the code's span)."""
        return self.goal_code.encode(g_clip(context, self.goal_code))

    def shape_input(self, shape, context=None) -> np.ndarray | None:
        """The cIPS axis units' activity for the object's percept ``shape`` (a dict with
        ``elongation`` and ``orientation``, `Agent.perceive`); None without axis units. With
        a basis-function block (``axis_place``), their conjunction with the coarse place code
        of the goal ``context``."""
        if self.axis is None:
            return None
        a = self.axis.encode(shape)
        if self.place_code is None:
            return a
        if context is None:
            raise ParameterError("CausativeMap.shape_input.context", None, "the goal context (a basis-function block)")
        return np.outer(self.place_code.encode(g_clip(context, self.place_code)), a).ravel()

    def confidence(self, context, action, shape=None) -> float:
        """Peak drive of the first stage per unit input, in [0, 1]."""
        a = self._chain.stage_input_of(g_clip(context, self.goal_code), [], 0, self.shape_input(shape, context))
        _, drive = self.maps[self._check_action(action)][0].drive(a)
        s = float(a.sum())
        return float(np.clip(drive / s, 0.0, 1.0)) if s > 0 else 0.0

    def propose(self, context, action, rng=None, shape=None) -> CausativeProposal:
        """Run the stages of ``action`` in series on the goal context (and the object's axis,
        ``shape``: its percept) and read the posture and the two waypoints out (WTA-local
        readout of each stage's realisation)."""
        self._check_action(action)
        g = g_clip(context, self.goal_code)
        maps = self.maps[action]
        extra = self.shape_input(shape, context)
        first = maps[0].drive(self._chain.stage_input_of(g, [], 0, extra))
        drive = first[1]
        if drive <= 0.0:
            return CausativeProposal(action, np.full((2, 2), np.nan), [np.zeros(self.params.n)] * len(maps), 0.0)
        decoded, acts = self._chain.run(maps, [self.realisation[m.name] for m in maps], g, rng, first, extra)
        w, posture = np.zeros((2, 2)), float("nan")
        for st, c in zip(self.stages, decoded):
            if st == POSTURE:
                posture = c
            else:
                w[st[0], st[1]] = c
        return CausativeProposal(action, w, acts, float(drive), posture)

    def default_posture(self, context) -> float:
        """The posture component of the context's own branch (+-0.5), what a plan without a
        posture choice runs on."""
        return 0.5 * elbow_sign(float(np.asarray(context, dtype=float)[1]))

    def learn(self, context, action, waypoints, dopamine: float, posture=None, shape=None) -> float:
        """Store the plan (posture and two waypoints) that caused the effect ``action`` at
        this goal context (and object axis, ``shape``), at rate ``dopamine`` (thesis §5.1.6);
        ``posture`` None or NaN: the context's own branch (`default_posture`). Returns sum |dW|."""
        self._check_action(action)
        g = g_clip(context, self.goal_code)
        w = np.clip(np.asarray(waypoints, dtype=float).reshape(2, 2), -1.0, 1.0)
        if posture is None or not np.isfinite(posture):
            posture = self.default_posture(context)
        comps = [float(np.clip(posture, -1.0, 1.0)) if st == POSTURE else float(w[st[0], st[1]])
                 for st in self.stages]
        extra = self.shape_input(shape, context)
        if self.plasticity is None:
            return self._chain.learn(self.maps[action], self.rule, g, comps, dopamine, extra)
        return self._chain.learn(self.maps[action], self.plasticity, g, comps, dopamine, extra,
                                 realisations=[self.realisation.get(m.name) for m in self.maps[action]],
                                 delay=self.params.reward_delay, pre_threshold=self.rule.pre_threshold)

    def elapse(self, seconds: float) -> None:
        """``seconds`` pass for every plastic stage (the movement, in which the map is not
        run): their eligibility decays (`SpikingMap.elapse`); nothing for the rate rule."""
        for r in self.realisation.values():
            if getattr(r, "plasticity", None) is not None:
                r.elapse(float(seconds))
