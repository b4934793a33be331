"""Stage 2: learning reach-to-grasp by perturbing the reach (thesis §3.4, §4.3, table 4.2).

A `GraspLearner` composes a trained stage-1 `Agent` (V1 -> F2/F4 -> F1) with the F5
perturbation map (`neurocausal.circuits.premotor.PerturbationMap`). One attempt:

1. V1 sees the tube, F2/F4 proposes the goal motor state (the learned reach);
2. F5 proposes a perturbation of that goal (or, exploring, a random one around it), in an
   object-centred frame (`PerturbationMapParams.frame`: the hand's axes by default; the
   grasp study uses the thesis's cartesian frame);
3. F1 applies it at movement onset and removes it once the hand is within
   ``removal_distance`` of its target (§4.3.2): by default the via point the perturbation
   sends the hand to (``removal="via"``), or the object (``"object"``, the thesis's rule),
   so the hand comes in on a curved path;
4. an inner-surface touch closes the fingers by reflex; the grasp is graded by the lift test
   (§4.3.4): stable 1, unstable 0.5, a touch 0.25, nothing 0;
5. every attempt teaches a critic of the grasp reward per goal (mPFC); a grasp logs
   (goal, perturbation) with its dopamine ``max(0, r - V(goal))`` and F5 learns it: as the
   expectation rises above 0.5, unstable grasps stop teaching (the learning rate of
   non-stable grasps goes to zero over training, §4.3.4 likening it to the reward
   prediction of §4.1.1), stable ones teach until they are reliable;
6. a stable grasp also refines the reach map (thesis §3.3: grasping feeds back into
   reaching): V1 is associated, at the same dopamine, with the executed goal that grasped
   (``refine_target="goal"``), the posture when the reflex closed (``"posture"``), or the
   power-grasp posture (``"palm"``, the default): the posture that puts the object, where
   the eye saw it when the hand first touched it, where the agent has learned a held object
   sits in its hand (`GraspLearner.grip`: the mean of what the eye saw of object and palm in
   the stable grasps the palm felt), found through the learned body schema.

Two training regimes (table 4.2): `train_random` (trial 1: objects at random placements)
and `train_grid` (trial 2: a grid of placements presented at random, up to 30 attempts
each, until a stable grasp).

This module is core: it knows no pymunk. The learner reads the world only through the
trial's `neurocausal.senses.Senses`: F1's removal measures the hand's distance through the
learned body schema (proprioception) or the eye, the refinement through proprioception,
the palm's contact sensor and the retina.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .episode import Episode
from .errors import ParameterError, check_int, check_positive, check_range
from .loop import MoveParams

PERTURB_MODES = ("map", "none", "random")
REFINE_TARGETS = ("goal", "posture", "palm")
STABLE, UNSTABLE, TOUCH = 3, 2, 1  # Outcome levels of the world (NONE < TOUCH < UNSTABLE < STABLE)
from .trial import GRASP_REWARD as REWARD  # noqa: E402  (the ladder lives with the trial)


@dataclass(frozen=True)
class GraspParams:
    """How stage 2 acts and learns (thesis §4.3.2-4.3.4).

    removal_distance : retinal units (0.043: about 2 cm in this world), F1 removes the
        perturbation when the hand is this close to its target (§4.3.2; §7.3.1 calls it
        arbitrary: the study sweeps it).
    removal : "object" | "via", that target (`MotorParams.removal`): the object (thesis
        §4.3.2; the distance between the palm and the object's centroid as the eye sees
        them) or the via point the perturbation sends the hand to (the body schema's
        estimate of the hand from proprioception against the via point).
    p_random_max, p_random_min : probability of a uniformly random perturbation (rather
        than F5's proposal plus noise) where the grasp critic expects nothing / everything.
    sigma_component : std of the noise added to F5's proposal, component units.

    Defaults: the settings of `studies/reach_to_grasp.py` (reflected noise, the failure dip,
    the palm refinement) but F5's 12 cm range (`PerturbationMapParams.scale`; the studies use
    16 cm).
    component_bound : "reflect" | "clip", how that noise is kept in [-1, 1]. Clipping piles
        every overshoot onto the edge value, so grasps learned there build a mode at the
        edge of the code that F5's WTA then proposes; reflecting keeps the noise's density
        smooth up to the edge.
    sigma_goal_max, sigma_goal_min : rad, exploratory noise on the reach goal, annealed by
        the grasp critic's expectation (the goal of a touch is not that of a grasp).
    critic_rate : learning rate of the grasp critic (expected grasp reward per goal).
    failure_dip : gain of the negative dopamine dip ``-(V - r)`` with which a grasp that
        fails where the critic expected more than it got depresses F5's association of the
        goal with the perturbation tried (the signed error of `VTAParams`; 0: positive-only
        dopamine, the thesis's blocking variant, §4.1.2).
    refine_reach : a stable grasp teaches F2/F4 the posture at the grasp (§3.3).
    refine_floor : the least dopamine of that teaching (the grasp critic's error otherwise).
    refine_gain : scales that dopamine: below 1 the reach map averages the goals of many
        stable grasps instead of following the last few (F5 and the critic are indexed by
        the goal, so a reach goal that wanders leaves what they learned behind).
    refine_target : "goal" (the executed goal, exploration included, that led to the stable
        grasp: commanding it again reproduces the grasp), "posture" (the joint angles when
        the reflex closed, as stage 1 learns the posture at a touch) or "palm" (the posture
        that puts the object, as the eye saw it at the first touch, at the learned grip
        offset in front of the palm: `GraspLearner.grip`, through the body schema).
    hold : s after the touch to let the reflex close and the grasp settle.
    lift_height, lift_duration : the lift test (m, s).
    move : MoveParams of the reach.
    """

    removal_distance: float = 0.043
    removal: str = "via"
    p_random_max: float = 1.0
    p_random_min: float = 0.2
    sigma_component: float = 0.2
    component_bound: str = "reflect"
    sigma_goal_max: float = 0.06
    sigma_goal_min: float = 0.02
    critic_rate: float = 0.2
    failure_dip: float = 1.0
    refine_reach: bool = True
    refine_floor: float = 0.0
    refine_gain: float = 1.0
    refine_target: str = "palm"

    _retired_fields = ("grasp_offset",)   # the given object size of files before 2026-12-17
    hold: float = 0.6
    lift_height: float = 0.06
    lift_duration: float = 0.6
    move: MoveParams = field(default_factory=MoveParams)

    def __post_init__(self):
        check_positive("GraspParams.removal_distance", self.removal_distance)
        if self.removal not in ("object", "via"):
            raise ParameterError("GraspParams.removal", self.removal, "'object' or 'via'")
        check_range("GraspParams.p_random_max", self.p_random_max, 0.0, 1.0)
        check_range("GraspParams.p_random_min", self.p_random_min, 0.0, self.p_random_max)
        check_positive("GraspParams.sigma_component", self.sigma_component, allow_zero=True)
        if self.component_bound not in ("reflect", "clip"):
            raise ParameterError("GraspParams.component_bound", self.component_bound, "'reflect' or 'clip'")
        check_positive("GraspParams.sigma_goal_max", self.sigma_goal_max, allow_zero=True)
        check_range("GraspParams.sigma_goal_min", self.sigma_goal_min, 0.0, self.sigma_goal_max)
        check_range("GraspParams.critic_rate", self.critic_rate, 0.0, 1.0)
        check_range("GraspParams.failure_dip", self.failure_dip, 0.0, 10.0)
        check_range("GraspParams.refine_floor", self.refine_floor, 0.0, 1.0)
        check_range("GraspParams.refine_gain", self.refine_gain, 0.0, 1.0)
        if self.refine_target not in REFINE_TARGETS:
            raise ParameterError("GraspParams.refine_target", self.refine_target, f"one of {REFINE_TARGETS}")
        check_positive("GraspParams.hold", self.hold)
        check_positive("GraspParams.lift_height", self.lift_height)
        check_positive("GraspParams.lift_duration", self.lift_duration)
        if not isinstance(self.move, MoveParams):
            raise ParameterError("GraspParams.move", self.move, "a MoveParams")


class GraspLearner:
    """Stage 2 on top of a stage-1 agent: F5 perturbations of the learned reach.

    Parameters
    ----------
    agent : neurocausal.agent.Agent
        Trained (or not) on reach-to-touch; its brain gets the F5 area (`Brain.add_f5`).
    params : GraspParams
    f5_params : PerturbationMapParams, optional

    Attributes
    ----------
    f5 : PerturbationMap
    critic : VTA
        The grasp critic over F5's goal code (mPFC's expectation of the grasp reward).
    log : list of dict
        The training data: goal, perturbation components, outcome, dopamine per grasp
        (figs 4.10-4.11 plot it).
    grip, grip_n : (2,) retinal units and a count: where a held object sits relative to the
        palm, in the hand's axes (along the forearm, across it), the mean over the stable
        grasps in which the palm's contact sensor felt the object (what the eye saw of the
        object and of the palm then): the agent's own measure of its power grasp.
    """
    _state = ("critic", "rng", "log", "attempts", "stable_grasps", "grasps", "physics_errors", "grip", "grip_n",
              "history")
    # persisted by neurocausal.agentfile; history is set by training; grip: files before 2026-12-17 have none
    _state_optional = ("history", "grip", "grip_n")
    _state_retired = ("_felt",)      # saved by files before 2026-12-17 (the last touch's position); dropped

    def __init__(self, agent, params: GraspParams | None = None, f5_params=None):
        from neurocausal.circuits.dopamine import VTA, VTAParams
        from neurocausal.circuits.motor import MotorCortex, MotorParams

        self.agent = agent
        self.params = p = params or GraspParams()
        brain = agent.brain
        self.f5 = brain.add_f5(f5_params)
        brain.f1 = MotorCortex(MotorParams(removal_distance=p.removal_distance, removal=p.removal))
        self.critic = VTA(self.f5.goal_code.n, VTAParams(mode="positive", critic_rate=p.critic_rate))
        self.rng = agent.seeds.rng("grasp_exploration")
        self.log: list = []
        self.attempts = 0
        self.stable_grasps = 0
        self.grasps = 0
        self.physics_errors = 0
        self.grip = np.zeros(2)
        self.grip_n = 0

    @property
    def brain(self):
        return self.agent.brain

    def set_removal_distance(self, d: float, removal: str | None = None) -> None:
        """F1's removal distance, and optionally its rule (the study's sweep)."""
        from neurocausal.circuits.motor import MotorCortex, MotorParams

        self.brain.f1 = MotorCortex(MotorParams(removal_distance=d, removal=removal or self.brain.f1.params.removal))

    # -- one attempt ------------------------------------------------------------------------
    def expectation(self, goal) -> float:
        return self.critic.expectation(self.f5.goal_input(goal))

    stage = "grasp"

    def attempt_grasp(self, world, target: str, *, learn: bool = True, explore: bool = True,
                      perturb: str = "map", readout: str = "serial", stage: str = "grasp",
                      components=None) -> Episode:
        """One reach-to-grasp attempt on a freshly reset world (`neurocausal.trial.run_trial`).

        Parameters
        ----------
        perturb : "map" (F5's proposal; plus exploration when ``explore``), "none" (the
            touch-only reach), "random" (uniform random components)
        readout : "serial" | "averaging" (F5's readout, fig 4.8 vs 4.7)
        components : (2,) in [-1, 1], optional
            Apply exactly this perturbation (overrides ``perturb``): the exhaustive sampling
            of the diagnosis, and scripted probes.
        """
        from .trial import run_trial

        return run_trial(world, self, target, learn=learn, explore=explore, stage=stage, perturb=perturb,
                         readout=readout, components=components)

    # -- the trial's hooks ------------------------------------------------------------------
    def plan(self, senses, ep: Episode, *, explore: bool = True, learn: bool = True, perturb: str = "map",
             readout: str = "serial", components=None):
        """Perceive the tube, F2/F4's reach goal (with exploratory noise), F5's perturbation
        of it; the plan is a `neurocausal.movement.ReachGraspLift` (None: F2/F4 is silent)."""
        from .trial import Plan

        if perturb not in PERTURB_MODES:
            raise ParameterError("attempt_grasp.perturb", perturb, f"one of {PERTURB_MODES}")
        agent, brain, p = self.agent, self.brain, self.params
        t_plan = -brain.realisation["F2/F4"].window if brain.backend == "spiking" else 0.0
        ep.attempt, ep.plan = self.attempts, "grasp"
        centroid, v1, feats = agent.perceive(senses, ep.object_name)
        ep.percept = feats
        ep.add_phase("perceive", "V1", t_plan, t_plan, centroid=feats["centroid"])
        prop = agent.plan_reach(v1)
        ep.goal = prop.goal
        ep.add_phase("plan_reach", "F2/F4", t_plan, 0.0, goal=np.nan_to_num(prop.goal).tolist(),
                     silent=bool(np.isnan(prop.goal).any()))
        self.attempts += learn
        if np.isnan(prop.goal).any():
            return Plan(None)   # nothing learned here: stay put (outcome NONE)
        u = (1.0 - float(np.clip(self.expectation(prop.goal), 0.0, 1.0))) ** 2
        goal = prop.goal.copy()
        if explore:
            sg = p.sigma_goal_min + (p.sigma_goal_max - p.sigma_goal_min) * u
            goal = goal + sg * self.rng.standard_normal(2)
            lim = brain.joint_limits
            goal = np.clip(goal, lim[:, 0], lim[:, 1])
        ep.exploration = goal - prop.goal
        comps = self._perturbation(ep, goal, u, t_plan, explore, perturb, readout, components)
        delta = self.f5.delta(goal, comps)
        ep.perturbations = [{"components": comps.tolist(), "delta": delta.tolist(),
                             "displacement": self.f5.displacement(goal, comps).tolist()}]
        ep.executed_goal = goal
        movement = self._movement(ep.object_name, goal, delta)
        return Plan(movement, {"v1": v1, "goal": goal, "comps": comps})

    def _perturbation(self, ep, goal, u, t_plan, explore, perturb, readout, components) -> np.ndarray:
        """F5's perturbation, in series (fig 4.8), with exploration around it; or a random
        one, none, or exactly ``components``."""
        p = self.params
        comps = np.zeros(2)
        if perturb == "map":
            f5p = self.f5.propose(goal, self.f5_realisations(), readout=readout, rng=self.rng)
            silent = np.isnan(f5p.components).any()
            comps = np.zeros(2) if silent else f5p.components.copy()
            if explore:
                pr = p.p_random_min + (p.p_random_max - p.p_random_min) * u
                if silent or self.rng.random() < pr:
                    comps = self.rng.uniform(-1.0, 1.0, 2)
                else:
                    comps = comps + p.sigma_component * self.rng.standard_normal(2)
                    comps = _reflect(comps) if p.component_bound == "reflect" else np.clip(comps, -1.0, 1.0)
            ep.add_phase("plan_perturbation", "F5", t_plan, 0.0, components=comps.tolist(), silent=bool(silent),
                         readout=readout, drive=f5p.drive)
        elif perturb == "random":
            comps = self.rng.uniform(-1.0, 1.0, 2)
        if components is not None:
            comps = np.clip(np.asarray(components, dtype=float).reshape(2), -1.0, 1.0)
        return comps

    def _movement(self, target, goal, delta):
        """F1 with the perturbation, removed at its target (§4.3.2), then grasp and lift."""
        from .movement import ReachGraspLift

        p, f1 = self.params, self.brain.f1
        setpoint = f1.start(goal, [delta] if np.any(delta != 0) else [])
        body = self.brain.body_schema
        if f1.params.removal == "via":
            via = body.forward(goal + delta)   # where the body schema puts the hand at the via goal
            dist = (lambda s: float(np.hypot(*(body.forward(s.joint_angles()) - via))))
        else:
            # the thesis's rule: the hand near the object, as the eye sees both
            dist = (lambda s: float(np.hypot(*(s.hand_percept() - np.asarray(s.percept(target).centroid)))))
        return ReachGraspLift(f1, setpoint, target, p.move, dist, p.hold, p.lift_height, p.lift_duration, _held)

    def assess(self, ep: Episode, plan, result, senses) -> None:
        """The lift test grades the grasp (§4.3.4): stable 1, unstable 0.5, a touch 0.25."""
        level = result.level
        ep.success = level == STABLE
        ep.reward = REWARD[level]
        if level >= UNSTABLE and plan.learning:
            self.grasps += 1
            self.stable_grasps += level == STABLE

    def learn(self, ep: Episode, plan, result, senses) -> None:
        """Stage 2's learning from one attempt (`_learn`); nothing without a movement."""
        if result is not None:
            m = plan.memo
            self._elapse_plastic(senses.time)
            self._learn(senses, ep, m["v1"], m["goal"], m["comps"], result.level, result.extra.get("felt"))

    def _elapse_plastic(self, seconds: float) -> None:
        # R-STDP in spikes (`PerturbationMapParams.learning_rule` "r-stdp"): the plan windows'
        # eligibility decays over the movement, in which the maps are not run
        for k in ("F2/F4", "F5.0", "F5.1"):
            real = self.brain.realisation.get(k)
            if getattr(real, "plasticity", None) is not None:
                real.elapse(float(seconds))

    def finish(self, ep: Episode, plan) -> None:
        """Nothing is added to a grasp episode."""

    def f5_realisations(self):
        return [self.brain.realisation["F5.0"], self.brain.realisation["F5.1"]]

    def _learn(self, senses, ep, v1, goal, comps, level: int, felt=None) -> None:
        """Thesis §4.3.4: a grasp is logged with its perturbation and learned at a rate set by
        its stability against the critic's expectation.

        The grasp critic learns from *every* attempt (reward 0 for a miss, 0.25 for a
        touch), so its expectation is the expected grasp reward at this goal: exploration
        stays wide where grasps still fail, and the dopamine of a stable grasp, ``1 - V``,
        stays positive until stable grasps there are reliable.
Unstable grasps (0.5) teach F5 only while ``V < 0.5``.
        """
        r = REWARD[level]
        ctx = self.f5.goal_input(goal)
        da, expected = self.critic.respond(r, ctx)
        ep.dopamine, ep.expectation = da, expected
        t = senses.time
        ep.add_phase("dopamine", "VTA", t, t, dopamine=da, expectation=expected)
        if level < STABLE and expected > r and self.params.failure_dip > 0:
            dip = -self.params.failure_dip * (expected - r)
            self.f5.learn(goal, comps, dip, self.f5_realisations())
            ep.add_phase("learn", "F5", t, t, dopamine=dip)
        if level < UNSTABLE:
            return
        self.log.append({"goal": goal.tolist(), "components": comps.tolist(),
                         "displacement": self.f5.displacement(goal, comps).tolist(),
                         "placement": list(ep.placement), "outcome": ep.outcome, "dopamine": da})
        if da > 0:
            self.f5.learn(goal, comps, da, self.f5_realisations())
            ep.learned = True
            ep.add_phase("learn", "F5", t, t, dopamine=da)
        if level == STABLE:
            self._learn_grip(felt)
        d_reach = self.params.refine_gain * max(da, self.params.refine_floor)
        if level == STABLE and self.params.refine_reach and d_reach > 0:
            taught = self._refine_posture(senses, ep, goal, felt)
            if taught is not None:
                # V1 as seen at planning (the lift has moved the tube since), unless the
                # target names another, taught the posture with the grasp's dopamine (§3.3)
                q, v1_held = taught
                self.brain.f2f4.learn(v1 if v1_held is None else v1_held, q, d_reach,
                                      self.brain.realisation.get("F2/F4"))
                ep.add_phase("learn", "F2/F4", t, t, dopamine=d_reach)

    def _learn_grip(self, felt) -> None:
        """A stable grasp the palm felt: where the eye saw the object relative to the palm, in
        the hand's axes, joins the running mean `grip`."""
        if felt is None or not felt["palm"]:
            return
        off = felt["seen"] - felt["hand"]
        if not np.all(np.isfinite(off)):
            return
        u = self.brain.body_schema.hand_axis(felt["q"])
        local = np.array([off @ u, off @ np.array([-u[1], u[0]])])
        self.grip_n += 1
        self.grip = self.grip + (local - self.grip) / self.grip_n

    def _refine_posture(self, senses, ep, goal, felt=None):
        """The posture a stable grasp teaches F2/F4 (`GraspParams.refine_target`), with the V1
        activity to pair it with (None: V1 at planning); ``felt`` is what the hand and the
        eye sensed (`_held`; None: no grasp). None: nothing to teach."""
        tgt = self.params.refine_target
        if tgt == "goal":
            return goal, None
        if tgt == "posture":
            q = _grasp_posture(senses, ep.object_name)
            return None if q is None else (q, None)
        if felt is None or self.grip_n == 0 or not np.all(np.isfinite(felt["touched_at"])):
            return None
        # the palm where the learned grip puts it for the object as seen at the first touch;
        # the hand's axes depend on the posture sought: two passes settle them
        body, q = self.brain.body_schema, np.asarray(goal, dtype=float)
        for _ in range(2):
            u = body.hand_axis(q)
            palm = felt["touched_at"] - self.grip[0] * u - self.grip[1] * np.array([-u[1], u[0]])
            q = body.inverse(palm, goal)
            if q is None:
                return None
        return np.clip(q, self.brain.joint_limits[:, 0], self.brain.joint_limits[:, 1]), None


def _reflect(x, low: float = -1.0, high: float = 1.0) -> np.ndarray:
    """Fold ``x`` back into [low, high] at its bounds (a mirror at each edge)."""
    span = high - low
    y = np.mod(np.asarray(x, dtype=float) - low, 2.0 * span)
    return low + np.where(y > span, 2.0 * span - y, y)


def _held(senses, target, touched_at) -> dict:
    """What the agent senses once the reflex has closed, before the lift: the posture
    (proprioception), whether the palm's contact sensor feels ``target``, where the eye sees
    it and the palm (retinal), with ``touched_at``, where the eye saw it at the first touch."""
    palm = any(obj == target and part == "palm" for obj, part in senses.contacts())
    return {"q": senses.joint_angles().copy(), "palm": bool(palm),
            "seen": np.asarray(senses.percept(target).centroid, dtype=float), "hand": senses.hand_percept(),
            "touched_at": np.asarray(touched_at, dtype=float)}


def _grasp_posture(senses, name):
    """The posture (proprioception) when the reflex closed on ``name``, or None."""
    for e in senses.hand_reports():
        if e.kind == "grasp" and e.object == name and e.q is not None:
            return np.asarray(e.q, dtype=float)
    return None


# -- training regimes (table 4.2) -----------------------------------------------------------
def train_random(learner: GraspLearner, world, seeds, attempts: int, target: str = "tube", progress=None) -> dict:
    """Trial 1 of table 4.2: ``attempts`` attempts at random placements over the full
    workspace. ``seeds`` is a `SeedTree` for the world resets."""
    check_int("train_random.attempts", attempts, low=1)
    for k in range(attempts):
        world.reset(seed=int(seeds.int_seed(str(k))))
        learner.attempt_grasp(world, target)
        if progress is not None:
            progress(k)
    return {"attempts": attempts, "grasps": learner.grasps, "stable_grasps": learner.stable_grasps}


def train_grid(learner: GraspLearner, world, seeds, placements, max_attempts: int = 30, target: str = "tube",
               rounds: int = 1, progress=None) -> dict:
    """Trial 2 of table 4.2: a grid of placements presented in random order, each attempted
    until a stable grasp or ``max_attempts`` attempts (thesis: 30); ``rounds`` passes.

    Returns the attempts spent and the placements grasped in each round.
    """
    check_int("train_grid.max_attempts", max_attempts, low=1)
    rng = seeds.rng("grid_order")
    total, solved = 0, []
    k = 0
    for _ in range(rounds):
        ok = 0
        for i in rng.permutation(len(placements)):
            for _ in range(max_attempts):
                world.reset(seed=int(seeds.int_seed(str(k))), options={"placements": {target: tuple(placements[i])}})
                k += 1
                total += 1
                ep = learner.attempt_grasp(world, target)
                if ep.success:
                    ok += 1
                    break
            if progress is not None:
                progress(i)
        solved.append(ok)
    return {"attempts": total, "solved_per_round": solved, "grasps": learner.grasps,
            "stable_grasps": learner.stable_grasps}


def evaluate(learner: GraspLearner, world, placements, seed_base: int, perturb: str = "map",
             readout: str = "serial", target: str = "tube", components=None) -> list:
    """Test trials (no exploration, no learning) at the given placements (``(x, y)`` m):
    `neurocausal.evaluation.evaluate` in ``world``; ``components`` imposes one perturbation
    on every trial (a constant plan)."""
    from .evaluation import evaluate as _evaluate

    rows = _evaluate(learner, [{"object": target, "x": pl[0], "y": pl[1]} for pl in placements],
                     seed_base=seed_base, worlds={target: world}, perturb=perturb, readout=readout,
                     components=components)
    return [{k: v for k, v in r.items() if k != "object"} for r in rows]


# -- one compiled spiking network per map structure, shared by learners -----------------------
# (moved to `neurocausal.backends.shared`; kept importable from here)
from .backends.shared import SharedSpikingMap, share_spiking  # noqa: E402,F401
