"""Stage 2: learning reach-to-grasp by perturbing the reach (thesis §3.4, §4.3, table 4.2).

A `GraspLearner` composes a trained stage-1 `Agent` (V1 -> F2/F4 -> F1) with the F5
perturbation map (`neurocausal.circuits.premotor.PerturbationMap`). One attempt:

1. V1 sees the tube, F2/F4 proposes the goal motor state (the learned reach);
2. F5 proposes a perturbation of that goal (or, exploring, a random one around it), in the
   hand's object-centred frame (`PerturbationMapParams.frame`);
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
   (``refine_target="goal"``) or with the power-grasp posture, the object where the hand
   first felt it held against the palm (``"palm"``, the default since it was measured, below).

What limited stage 2 (measured, rate, seed 0 unless stated, 1500 random-regime attempts, 60 test
placements): with the thesis's removal near the object and a cartesian perturbation, 30 %
stable grasps; below the shoulder the fingers (5.5 cm ahead of the palm) come within the
removal distance while the hand still sweeps sideways and knock or brush the tube, so
0-3 of 81 sampled perturbations grasp there. The physics allows a stable grasp at every
placement tested (a via point 6-12 cm back along the forearm, then the grasp posture). The
fixes, each measured on that set: via-point removal and the hand frame (48-57 %), a critic
taught by every attempt and the reach refined with the executed goal (77 %, seeds 0-1), F5 learning
over a wider goal neighbourhood and exploring more around its proposal (82-87 %), a
perturbation range of 16 cm rather than 12 (seeds 0-4: 84 % serial, 91 % averaging; the
study's ``F5_PARAMS``, the package default stays 0.12 for the causative stage). The
spiking study (5 seeds, 30 test placements each): 85 % random regime, 77 % grid regime.
What still fails lies below the shoulder: from the learned reach goal there, 0-7 of 81
sampled perturbations grasp (5-10 from the grasp posture), in a small patch far back along
the forearm (`studies/grasp_diagnosis.py`), so exploration rarely finds it and F5's
estimate there rests on few grasps.

Why a trained seed plateaus (`studies/grasp_diagnosis.py --trained`, rate, seed 0, 1500
attempts, 60 test placements, 8-11 failures): most failures are a TOUCH (the fingers reach
the tube, no grasp closes), 7 of them below the shoulder, from a learned goal where 1-24 of
81 sampled perturbations do grasp stably (none at 1-2 places) and where the training had
found 4-38 stable grasps within 4 cm; what F5 proposes there lies next to that patch (median
0.3-0.6 component units from its nearest stable cell), not in it. Three causes, measured: (1) clipping the exploration
noise at the code's edge piled overshoots on c0 = -1, so F5 learned a mode at the edge and
proposed c0 = -0.97 over the whole region below the shoulder, where the training grasps
centred on -0.7 (`GraspParams.component_bound`); (2) with positive-only dopamine a wrong
proposal is never unlearned, only outvoted by later stable grasps, which exploitation draws
from around the proposal itself (`GraspParams.failure_dip`: the signed error of a failure the
critic expected to succeed depresses that goal-perturbation association); (3) F5 generalises
over about 0.3 rad of goal, so one proposal serves places 10 cm apart whose patches differ
(above the shoulder c1 about +0.6, below it -0.6; proposals near the boundary fall between),
and the reach-goal refinement moves the goal (up to 0.2 rad below the shoulder) to where
F5 and the critic learned less, at two of the failing places to a goal from which no
sampled perturbation grasps. Narrower generalisation, a finer goal code, a slower
refinement or none, more training and other exploration settings did not change the rate
beyond the spread between training draws (about 80-87 %, see `studies/reach_to_grasp.py`).

What the plateau was, in the end (`studies/grasp_diagnosis.py --goal-ablation`, rate, seeds
0-4, 1500 attempts, 60 tests each): the reach goal, not F5. With the body schema's power-grasp
posture as the goal (the palm 2.5 cm behind the tube's centre, elbow down) the same F5 and
learning reached 98.7 %: from there one perturbation patch serves the whole workspace. The
goals F2/F4 learned (stage 1's touch postures, refined with the executed goals of stable
grasps) put the palm 1-9 cm from that posture, and F5's patch moves with the goal. Teaching
F2/F4, at each stable grasp, the posture that puts the object where the hand first felt it
``grasp_offset`` in front of the palm (``refine_target="palm"``) gave 98.0 % against 86.7 %;
the posture at the grasp itself 78.0 %, the in-hand distance measured at the hold instead of
the palm's 2.5 cm 82.7 % (the tube is often held between the fingertips, 3-5 cm out).

Two training regimes (table 4.2): `train_random` (trial 1: objects at random placements)
and `train_grid` (trial 2: a grid of placements presented at random, up to 30 attempts
each, until a stable grasp).

This module is core: it knows no pymunk, only the `World` protocol plus ``lift_test``,
``outcome``, ``grasped_object`` and ``hand_distance`` of the world it is given.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .episode import Episode
from .errors import ParameterError, PhysicsError, check_int, check_positive, check_range
from .loop import MoveParams, move_until_touch

PERTURB_MODES = ("map", "none", "random")
REFINE_TARGETS = ("goal", "posture", "palm")
STABLE, UNSTABLE, TOUCH = 3, 2, 1  # Outcome levels of the world (NONE < TOUCH < UNSTABLE < STABLE)
REWARD = {0: 0.0, 1: 0.25, 2: 0.5, 3: 1.0}


@dataclass(frozen=True)
class GraspParams:
    """How stage 2 acts and learns (thesis §4.3.2-4.3.4).

    removal_distance : m, F1 removes the perturbation when the hand is this close to its
        target (§4.3.2; §7.3.1 calls it arbitrary: the study sweeps it).
    removal : "object" | "via", that target (`MotorParams.removal`): the object's surface
        (thesis §4.3.2) or the via point the perturbation sends the hand to.
    p_random_max, p_random_min : probability of a uniformly random perturbation (rather
        than F5's proposal plus noise) where the grasp critic expects nothing / everything.
    sigma_component : std of the noise added to F5's proposal, component units.

    Defaults: the settings of `studies/reach_to_grasp.py` (reflected noise, the failure dip,
    the palm refinement) but F5's 12 cm range (`PerturbationMapParams.scale`; the studies use
    16 cm). Measured (rate, random regime, 1500 attempts, 60 tests, seeds 0-2): 93 / 90 /
    93 % with these defaults and the 12 cm range (97 / 95 / 100 % with 16 cm), against 82 %
    (seeds 0-4) with the previous ones (clipped noise, no dip, the executed goal as the
    refinement) and 12 cm.
    component_bound : "reflect" | "clip", how that noise is kept in [-1, 1]. Clipping piles
        every overshoot onto the edge value, so the grasps learned there build a mode at the
        edge of the code that F5's WTA then proposes (measured, rate, seed 0: below the
        shoulder F5 proposed c0 = -0.97, 16 cm back, where the training grasps centred on
        -0.7); reflecting keeps the noise's density smooth up to the edge.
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
        grasp: commanding it again reproduces the grasp), "posture" (the joint angles at
        the grasp, as stage 1 learns the posture at a touch) or "palm" (the posture that
        puts the object, where the hand first felt it, ``grasp_offset`` in front of the palm
        centre along the forearm: the power-grasp posture, found with F5's body schema on
        the goal's arm branch).
    grasp_offset : m, for ``refine_target="palm"``: where a held object's centre sits in
        front of the palm centre (the tube: its 2 cm radius plus about the palm plate's
        0.8 cm half-thickness; the study's value 2.5 cm).
    hold : s after the touch to let the reflex close and the grasp settle.
    lift_height, lift_duration : the lift test (m, s).
    move : MoveParams of the reach.
    """

    removal_distance: float = 0.02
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
    grasp_offset: float = 0.025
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
        check_range("GraspParams.grasp_offset", self.grasp_offset, 0.0, 0.1)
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
    """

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
        self._felt = None   # where the hand first felt the object in the last attempt (m)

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

    def attempt_grasp(self, world, target: str, *, learn: bool = True, explore: bool = True,
                      perturb: str = "map", readout: str = "serial", stage: str = "grasp",
                      components=None) -> Episode:
        """One reach-to-grasp attempt on a freshly reset world.

        Parameters
        ----------
        perturb : "map" (F5's proposal; plus exploration when ``explore``), "none" (the
            touch-only reach), "random" (uniform random components)
        readout : "serial" | "averaging" (F5's readout, fig 4.8 vs 4.7)
        components : (2,) in [-1, 1], optional
            Apply exactly this perturbation (overrides ``perturb``): the exhaustive sampling
            of the diagnosis, and scripted probes.
        """
        if perturb not in PERTURB_MODES:
            raise ParameterError("attempt_grasp.perturb", perturb, f"one of {PERTURB_MODES}")
        agent, brain, p = self.agent, self.brain, self.params
        spiking = brain.backend == "spiking"
        t_plan = -brain.realisation["F2/F4"].window if spiking else 0.0
        obj = world.objects[target]
        ep = Episode(stage, self.attempts, target, obj.kind, tuple(world.placements[target]), plan="grasp",
                     backend=brain.backend)
        centroid, v1, feats = agent.perceive(world, target)
        ep.percept = feats
        ep.add_phase("perceive", "V1", t_plan, t_plan, centroid=feats["centroid"])
        prop = agent.plan_reach(v1)
        ep.goal = prop.goal
        ep.add_phase("plan_reach", "F2/F4", t_plan, 0.0, goal=np.nan_to_num(prop.goal).tolist(),
                     silent=bool(np.isnan(prop.goal).any()))
        self.attempts += 1
        if np.isnan(prop.goal).any():
            ep.outcome, ep.success = "NONE", False   # nothing learned here: stay put
            return ep
        expected = self.expectation(prop.goal)
        u = (1.0 - float(np.clip(expected, 0.0, 1.0))) ** 2
        goal = prop.goal.copy()
        if explore:
            sg = p.sigma_goal_min + (p.sigma_goal_max - p.sigma_goal_min) * u
            goal = goal + sg * self.rng.standard_normal(2)
            lim = brain.joint_limits
            goal = np.clip(goal, lim[:, 0], lim[:, 1])
        ep.exploration = goal - prop.goal
        # F5: the perturbation, in series (fig 4.8)
        comps, f5p = np.zeros(2), None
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
        delta = self.f5.delta(goal, comps)
        ep.perturbations = [{"components": comps.tolist(), "delta": delta.tolist(),
                             "displacement": self.f5.displacement(goal, comps).tolist()}]
        f1 = brain.f1
        setpoint = f1.start(goal, [delta] if np.any(delta != 0) else [])
        ep.executed_goal = goal
        if f1.params.removal == "via":
            via = self.f5.forward(goal + delta)   # the hand position the perturbation aims at
            dist = (lambda w: float(np.hypot(*(w.hand_pose()[:2] - via))))
        else:
            dist = (lambda w: float(w.hand_distance(target)))
        try:
            mv = move_until_touch(world, setpoint, target, p.move, motor=f1, distance=dist)
            t_touch = world.time
            # the object where the hand first touched it (touch and proprioception localise
            # it there; the grasp may push it on): the "palm" refinement's target
            self._felt = np.asarray(obj.position(), dtype=float) if mv.touched else None
            if mv.touched:
                # the touch ends the approach: drop what is left of the perturbation, let the
                # reflex close and the grasp settle, then lift (§4.3.4)
                f1.active = len(f1.perturbations)
                world.set_goal(f1.setpoint())
                n = max(1, int(round(p.hold / getattr(world.config, "control_dt", 0.02))))
                for _ in range(n):
                    world.step()
                    if world.grasped_object() == target:
                        break
                if world.grasped_object() == target:
                    world.lift_test(height=p.lift_height, duration=p.lift_duration)
            level = int(world.outcome(target))
        except PhysicsError as err:
            self.physics_errors += 1
            ep.outcome, ep.success = "PHYSICS_ERROR", False
            ep.add_phase("physics_error", "world", world.time, world.time, message=str(err))
            return ep
        ep.add_phase("move", "F1", 0.0, t_touch, setpoint=setpoint.tolist(), removed=f1.active >= 1)
        ep.trajectory = mv.trajectory
        ep.events = [dict(e.__dict__) for e in world.events]
        ep.q_final = world.joint_angles()
        ep.outcome = ("NONE", "TOUCH", "UNSTABLE_GRASP", "STABLE_GRASP")[level]
        ep.success = level == STABLE
        ep.reward = REWARD[level]
        if level >= UNSTABLE:
            self.grasps += 1
            self.stable_grasps += level == STABLE
        if learn:
            self._learn(world, ep, v1, goal, comps, level)
        return ep

    def f5_realisations(self):
        return [self.brain.realisation["F5.0"], self.brain.realisation["F5.1"]]

    def _learn(self, world, ep, v1, goal, comps, level: int) -> None:
        """Thesis §4.3.4: a grasp is logged with its perturbation and learned at a rate set by
        its stability against the critic's expectation.

        The grasp critic learns from *every* attempt (reward 0 for a miss, 0.25 for a
        touch), so its expectation is the expected grasp reward at this goal: exploration
        stays wide where grasps still fail, and the dopamine of a stable grasp, ``1 - V``,
        stays positive until stable grasps there are reliable. (A critic taught by grasps
        only expects 1 wherever one stable grasp happened: measured, rate, seed 0, its
        expectation exceeded 0.9 at test goals that grasped in 48 % of trials, so exploration
        and learning had stopped.) Unstable grasps (0.5) teach F5 only while ``V < 0.5``.
        """
        r = REWARD[level]
        ctx = self.f5.goal_input(goal)
        da, expected = self.critic.respond(r, ctx)
        ep.dopamine, ep.expectation = da, expected
        ep.add_phase("dopamine", "VTA", world.time, world.time, dopamine=da, expectation=expected)
        if level < STABLE and expected > r and self.params.failure_dip > 0:
            dip = -self.params.failure_dip * (expected - r)
            self.f5.learn(goal, comps, dip)
            ep.add_phase("learn", "F5", world.time, world.time, dopamine=dip)
        if level < UNSTABLE:
            return
        self.log.append({"goal": goal.tolist(), "components": comps.tolist(),
                         "displacement": self.f5.displacement(goal, comps).tolist(),
                         "placement": list(ep.placement), "outcome": ep.outcome, "dopamine": da})
        if da > 0:
            self.f5.learn(goal, comps, da)
            ep.learned = True
            ep.add_phase("learn", "F5", world.time, world.time, dopamine=da)
        d_reach = self.params.refine_gain * max(da, self.params.refine_floor)
        if level == STABLE and self.params.refine_reach and d_reach > 0:
            q = self._refine_posture(world, ep, goal)
            if q is not None:
                # V1 as seen at planning (the lift has moved the tube since), taught the
                # posture at the grasp with the grasp's dopamine (§3.3)
                self.brain.f2f4.learn(v1, q, d_reach)
                ep.add_phase("learn", "F2/F4", world.time, world.time, dopamine=d_reach)

    def _refine_posture(self, world, ep, goal):
        """The posture a stable grasp teaches F2/F4 (`GraspParams.refine_target`)."""
        tgt = self.params.refine_target
        if tgt == "goal":
            return goal
        if tgt == "posture":
            return _grasp_posture(world, ep.object_name)
        if self._felt is None:
            return None
        from neurocausal.circuits.premotor import body_inverse

        f = self.f5.params
        return body_inverse(f.upper_length, f.fore_length + self.params.grasp_offset, self._felt, goal[1])


def _reflect(x, low: float = -1.0, high: float = 1.0) -> np.ndarray:
    """Fold ``x`` back into [low, high] at its bounds (a mirror at each edge)."""
    span = high - low
    y = np.mod(np.asarray(x, dtype=float) - low, 2.0 * span)
    return low + np.where(y > span, 2.0 * span - y, y)


def _grasp_posture(world, name):
    for e in world.events:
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
             readout: str = "serial", target: str = "tube") -> list:
    """Test trials (no exploration, no learning) at the given placements."""
    out = []
    for i, pl in enumerate(placements):
        world.reset(seed=seed_base + i, options={"placements": {target: tuple(pl)}})
        ep = learner.attempt_grasp(world, target, learn=False, explore=False, perturb=perturb, readout=readout,
                                   stage="test")
        out.append({"x": float(pl[0]), "y": float(pl[1]), "success": bool(ep.success), "outcome": ep.outcome,
                    "components": ep.perturbations[0]["components"] if ep.perturbations else None})
    return out


# -- one compiled spiking network per map structure, shared by learners -----------------------
# (moved to `neurocausal.backends.shared`; kept importable from here)
from .backends.shared import SharedSpikingMap, share_spiking  # noqa: E402,F401
