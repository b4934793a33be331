"""Stage 3: learning causative actions from their observed effects (thesis ch. 5, §5.1.6, §7.3).

A `CausativeLearner` composes a stage-2 `GraspLearner` (a trained reach and the F5
perturbation map) with the F5 causative map (`neurocausal.circuits.premotor.CausativeMap`),
the action-recognition pathway and its attention gate (`neurocausal.circuits.recognition`),
action selection (AIP affordances from cIPS shape features biasing a dlPFC
winner-take-all over the plans touch, grasp, squash, bend) and the VTA error against the
mPFC expectation. One attempt (§5.1.6):

1. the object appears; the agent attends to itself, then to the object (the deictic
   routine of ch. 6: phases ``attend_self``, ``attend_object``);
2. V1 and cIPS see it; AIP's affordances bias dlPFC, which selects a plan (exploring: a
   random plan, less often as AIP's expectation of the best plan rises); the plan stays
   active through the movement (phase ``select_plan``, read by `neurocausal.syntax`);
3. F2/F4 proposes the reach goal; F5's perturbation map proposes the grasp perturbation for
   it: the grasp plan of the object, which is the *goal context* of the causative map;
4. touch and grasp plans run as in stages 1-2; a squash or bend plan runs two waypoints
   from the causative map (exploring: random two-perturbation plans, annealed by the
   critic's expectation), each removed by F1 when the hand reaches it (§7.3.1);
5. the recognition pathway observes the episode; the attention gate passes only the
   events on the attended object (gate off: every object's, the ablation); the reward is
   the strength of the recognised effect, and VTA's error against mPFC's expectation for
   that effect in that context (positive-only as the thesis, §4.1.2; signed as an option)
   is the dopamine;
6. the plan is *labelled with the effect it caused* and stored in the causative map under
   that effect (whatever plan was selected); AIP learns which plan is rewarded on which
   shape. No action is ever defined by its movement.

Core module: it knows no pymunk, only the `World` protocol plus ``objects``, ``placements``,
``hand_distance`` and the event list of the world it is given.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .episode import Episode
from .errors import ParameterError, PhysicsError, check_int, check_positive, check_range
from .reward import RPE_MODES

__all__ = ["PLANS", "AFFORDED", "CausativeParams", "CausativeLearner", "train_causative",
           "evaluate_causative"]

PLANS = ("touch", "grasp", "squash", "bend")
EFFECTS = ("squash", "bend")
# What each object kind affords (only to score the agent's choice; the agent never reads it).
AFFORDED = {"tube": "grasp", "squashable": "squash", "lever": "bend"}
# The progression of intrinsic rewards (thesis §4.1.2, §5.1.4): touch < unstable grasp < stable
# grasp < an effect caused on the object. The recognised effect rewards up to 1; a grasp plan's
# graded outcome (stage 2: touch 0.25, unstable 0.5, stable 1) is scaled by ``grasp_value``.
TOUCH_REWARD = 0.125
GRASP_REWARD = {0: 0.0, 1: 0.25, 2: 0.5, 3: 1.0}


@dataclass(frozen=True)
class CausativeParams:
    """How stage 3 acts and learns (thesis §5.1.4-5.1.6, §7.3.1).

    rpe : "positive" | "signed"
        VTA error of the effect reward against mPFC's expectation (positive-only: the
        thesis's blocking, §4.1.2; signed: a predicted effect that fails dips, and the plan
        that failed is depressed in the causative map).
    gate : bool
        The attention gate on the recognition reward (False: the ablation).
    p_random_max, p_random_min : probability of uniformly random waypoints (rather than the
        causative map's plan plus noise) where mPFC expects no effect / the effect.
    sigma_waypoint : std of the noise added to the map's waypoints, component units.
    p_explore_max, p_explore_min : probability that dlPFC picks a random plan where AIP
        expects no reward / a sure reward from its best plan.
    sigma_goal : rad, exploratory noise on the reach goal of a causative attempt.
    critic_rate : learning rate of mPFC's expectation (per effect, over the goal context).
    aip_rate : learning rate of the AIP affordances (`AffordanceParams.learning_rate`).
    waypoint_timeout : s, F1 gives a waypoint up if the hand has not reached it by then.
    timeout : s, the longest causative movement.
    after_effect : s the movement goes on after the attended effect (then it ends).
    learn_grasp : a grasp plan still teaches F5's perturbation map and the reach (stage 2
        goes on). Off by default: stage 2 is consolidated when causative learning starts.
        With it on, grasps of the squashable and the lever (which the hand can also grasp)
        teach F5 and F2/F4 for their places, which neither sees the shape of, and the
        tube's grasps drop (rate, restricted, 30 forced tube grasps, seeds 1 / 3: 80 / 83 %
        at the end of stage 2, 63-70 / 57-73 % over 1500 stage-3 attempts; off: 80 / 83 %
        throughout); the transition of §7.3.2, measured in ``studies/causative_actions.py``.
    grasp_value : the reward of a grasp plan for AIP is its stage-2 reward times this
        (§4.1.2: a grasp rewards less than an effect caused on the object). Measured (rate,
        seed 0, restricted area): at 1.0 the squashable, which the hand can also grasp (mean
        grasp-plan reward 0.51 against 0.5 for an early squash plan), was chosen for a grasp
        in 12 to 23 of 30 tests.
    """

    rpe: str = "positive"
    gate: bool = True
    p_random_max: float = 1.0
    p_random_min: float = 0.1
    sigma_waypoint: float = 0.1
    p_explore_max: float = 1.0
    p_explore_min: float = 0.05
    sigma_goal: float = 0.02
    critic_rate: float = 0.2
    aip_rate: float = 0.1
    waypoint_timeout: float = 1.2
    timeout: float = 3.2
    after_effect: float = 0.2
    learn_grasp: bool = False
    grasp_value: float = 0.5

    def __post_init__(self):
        if self.rpe not in RPE_MODES:
            raise ParameterError("CausativeParams.rpe", self.rpe, f"one of {RPE_MODES}")
        if not isinstance(self.gate, (bool, np.bool_)):
            raise ParameterError("CausativeParams.gate", self.gate, "True or False")
        check_range("CausativeParams.p_random_max", self.p_random_max, 0.0, 1.0)
        check_range("CausativeParams.p_random_min", self.p_random_min, 0.0, self.p_random_max)
        check_positive("CausativeParams.sigma_waypoint", self.sigma_waypoint, allow_zero=True)
        check_range("CausativeParams.p_explore_max", self.p_explore_max, 0.0, 1.0)
        check_range("CausativeParams.p_explore_min", self.p_explore_min, 0.0, self.p_explore_max)
        check_positive("CausativeParams.sigma_goal", self.sigma_goal, allow_zero=True)
        check_range("CausativeParams.critic_rate", self.critic_rate, 0.0, 1.0)
        check_range("CausativeParams.aip_rate", self.aip_rate, 1e-6, 1.0)
        check_positive("CausativeParams.waypoint_timeout", self.waypoint_timeout)
        check_positive("CausativeParams.timeout", self.timeout)
        check_positive("CausativeParams.after_effect", self.after_effect, allow_zero=True)
        check_range("CausativeParams.grasp_value", self.grasp_value, 0.0, 1.0)


class CausativeLearner:
    """Stage 3 on top of a stage-2 learner: actions defined by the effects they cause.

    Parameters
    ----------
    grasp : neurocausal.grasp.GraspLearner
        The stage-2 learner (its agent's reach map and its F5 perturbation map).
    object_names : sequence of str
        Every object the recognition pathway is bound to (targets and distractors).
    params : CausativeParams
    map_params : CausativeMapParams, optional
    recognition_params : RecognitionParams, optional

    Attributes
    ----------
    cmap : CausativeMap (F5)
    critic : dict effect -> VTA over the causative map's goal-context code (mPFC's expected
        effect; VTA's error)
    aip : neurocausal.circuits.parietal.Affordances (cIPS shape features -> AIP)
    dlpfc : neurocausal.circuits.prefrontal.ActionSelection (WTA over the plans, held)
    recognition : ActionRecognition; gate : AttentionGate
    log : list of dict, one per learned plan (context, waypoints, effect, dopamine, the
        object the effect happened to, whether it was the attended one)
    """

    def __init__(self, grasp, object_names=("tube", "squashable", "lever"), params: CausativeParams | None = None,
                 map_params=None, recognition_params=None):
        from neurocausal.circuits.dopamine import VTA, VTAParams
        from neurocausal.circuits.parietal import AffordanceParams, Affordances
        from neurocausal.circuits.prefrontal import ActionSelection
        from neurocausal.circuits.premotor import CausativeMap
        from neurocausal.circuits.recognition import ActionRecognition, AttentionGate

        self.grasp = grasp
        self.agent = grasp.agent
        self.params = p = params or CausativeParams()
        brain = self.agent.brain
        self.cmap = CausativeMap(brain.joint_limits, map_params)
        self.critic = {e: VTA(self.cmap.goal_code.n, VTAParams(mode=p.rpe, critic_rate=p.critic_rate))
                       for e in self.cmap.actions}
        self.aip = Affordances(AffordanceParams(learning_rate=p.aip_rate), PLANS)
        self.dlpfc = ActionSelection(PLANS, rng=self.agent.seeds.rng("dlpfc"))
        self.object_names = tuple(object_names)
        self.recognition = ActionRecognition(self.object_names, recognition_params, backend="rate",
                                             seeds=self.agent.seeds.child("stage3"))
        self.gate = AttentionGate(enabled=p.gate)
        self.rng = self.agent.seeds.rng("causative_exploration")
        self.log: list = []
        self.attempts = 0
        self.physics_errors = 0
        self.set_backend(brain.backend)

    @property
    def brain(self):
        return self.agent.brain

    def set_backend(self, backend: str, codegen: str | None = None) -> None:
        """One realisation for every area: the brain's maps, the causative map and the
        recognition pathway (weights are shared; learning carries over)."""
        from neurocausal.circuits.recognition import ActionRecognition

        codegen = codegen or self.brain.config.codegen
        if backend == "spiking":
            from .backends.shared import share_spiking

            share_spiking(self.brain, codegen)   # one compiled network per map structure (`Simulator`)
        elif self.brain.backend != backend:
            self.brain.set_backend(backend, codegen)
        self.cmap.set_backend(backend, codegen, self.agent.seeds.child("causative_map"))
        if self.recognition.backend != backend:
            self.recognition = ActionRecognition(self.object_names, self.recognition.params, backend=backend,
                                                 seeds=self.agent.seeds.child("stage3"), codegen=codegen)

    # -- one attempt ------------------------------------------------------------------------
    def attempt(self, world, target: str, *, learn: bool = True, explore: bool = True, plan: str | None = None,
                stage: str = "causative", external=None) -> Episode:
        """One stage-3 attempt on a freshly reset world.

        Parameters
        ----------
        plan : str, optional
            Force this plan (the execution test); default: dlPFC selects it from the shape.
        external : callable, optional
            ``external(world, step)`` after every control step of a causative movement: the
            environment's own causes (the distractor of the attention ablation).
        """
        if plan is not None and plan not in PLANS:
            raise ParameterError("CausativeLearner.plan", plan, f"one of {PLANS}")
        agent, p = self.agent, self.params
        obj = world.objects[target]
        centroid, v1, feats = agent.perceive(world, target)
        values = self.aip.bias(feats)
        if plan is None:
            # dlPFC: the plan units compete (WTA) under AIP's bias; exploring, only one
            # random plan is let into the competition, less often as AIP's best rises
            u = (1.0 - float(np.clip(values.max(), 0.0, 1.0))) ** 2
            pe = (p.p_explore_min + (p.p_explore_max - p.p_explore_min) * u) if explore else 0.0
            mask = None
            if pe > 0 and self.rng.random() < pe:
                mask = np.arange(len(PLANS)) == int(self.rng.integers(len(PLANS)))
            plan = self.dlpfc.select(values, explore=0.0, mask=mask).plan
            chosen_by = "dlPFC"
        else:
            chosen_by = "forced"
        self.attempts += 1
        if plan == "grasp":
            ep = self.grasp.attempt_grasp(world, target, learn=learn and p.learn_grasp, explore=explore, stage=stage)
            level = {"NONE": 0, "TOUCH": 1, "UNSTABLE_GRASP": 2, "STABLE_GRASP": 3}.get(ep.outcome, 0)
            reward = p.grasp_value * GRASP_REWARD[level]
        elif plan == "touch":
            ep = agent.attempt_touch(world, target, learn=False, explore=explore, stage=stage)
            ep.plan = "touch"
            reward = TOUCH_REWARD if ep.success else 0.0
        else:
            ep = self._causative(world, target, plan, v1, feats, learn=learn, explore=explore, stage=stage,
                                 external=external)
            reward = ep.reward
        self._deictic(ep, plan, values, chosen_by)
        ep.object_kind = obj.kind
        if learn and ep.outcome != "PHYSICS_ERROR":
            # AIP: the plan that brought the reward, on this shape. A causative plan is
            # labelled with the effect it caused (a squash plan that bent the lever teaches
            # "bend" on the lever's shape); with the gate off, any object's effect counts.
            label = getattr(ep, "_effect_label", None) or plan
            self.aip.learn(feats, label, self.aip.error(feats, label, reward))
            if label != plan:
                self.aip.learn(feats, plan, self.aip.error(feats, plan, 0.0))
        return ep

    def _deictic(self, ep: Episode, plan: str, values, chosen_by: str) -> None:
        """The deictic routine and the plan (ch. 6) ahead of what the stage recorded."""
        t0 = min([ph.t_start for ph in ep.timeline] + [0.0])
        pre = [("attend_self", "SPL", t0 - 0.3, t0 - 0.2, {}),
               ("attend_object", "SPL", t0 - 0.2, t0 - 0.1, {"object": ep.object_name}),
               ("select_plan", "dlPFC", t0 - 0.1, t0, {"plan": plan, "by": chosen_by,
                                                      "aip_values": [round(float(v), 4) for v in values]})]
        from .episode import Phase

        ep.timeline[:0] = [Phase(n, a, float(s), float(e), d) for n, a, s, e, d in pre]
        ep.plan = plan

    def goal_context(self, goal) -> tuple[np.ndarray, np.ndarray]:
        """F5's grasp plan for this goal: (context = goal + grasp perturbation, components)."""
        f5 = self.grasp.f5
        prop = f5.propose(goal, self.grasp.f5_realisations(), rng=self.rng)
        comps = np.zeros(2) if np.isnan(prop.components).any() else prop.components
        return np.asarray(goal, dtype=float) + f5.delta(goal, comps), comps

    def _causative(self, world, target, plan, v1, feats, *, learn, explore, stage, external) -> Episode:
        from neurocausal.circuits.motor import MotorCortex, MotorParams
        from neurocausal.circuits.premotor import elbow_sign

        agent, brain, p, cmap = self.agent, self.brain, self.params, self.cmap
        spiking = brain.backend == "spiking"
        t_plan = -brain.realisation["F2/F4"].window if spiking else 0.0
        obj = world.objects[target]
        ep = Episode(stage, self.attempts - 1, target, obj.kind, tuple(world.placements[target]), plan=plan,
                     backend=brain.backend)
        ep.percept = feats
        ep.add_phase("perceive", "V1", t_plan, t_plan, centroid=feats["centroid"])
        prop = agent.plan_reach(v1)
        ep.add_phase("plan_reach", "F2/F4", t_plan, 0.0, goal=np.nan_to_num(prop.goal).tolist(),
                     silent=bool(np.isnan(prop.goal).any()))
        if np.isnan(prop.goal).any():
            ep.outcome, ep.success = "NONE", False
            return ep
        goal = prop.goal.copy()
        if explore and p.sigma_goal > 0:
            lim = brain.joint_limits
            goal = np.clip(goal + p.sigma_goal * self.rng.standard_normal(2), lim[:, 0], lim[:, 1])
        ep.goal, ep.executed_goal, ep.exploration = prop.goal, goal, goal - prop.goal
        ctx, grasp_comps = self.goal_context(goal)
        ep.add_phase("plan_perturbation", "F5", t_plan, 0.0, components=grasp_comps.tolist(), role="goal context")
        ctx_in = cmap.context_input(ctx)
        cp = cmap.propose(ctx, plan, rng=self.rng)
        expected = self.critic[plan].expectation(ctx_in)
        w = np.zeros((2, 2)) if cp.silent else cp.waypoints.copy()
        # the plan's posture (arm branch); without a posture stage, the goal context's own
        posture = cp.posture if np.isfinite(cp.posture) else cmap.default_posture(ctx)
        choose = cmap.params.posture
        source = "map"
        if explore:
            u = (1.0 - float(np.clip(expected, 0.0, 1.0))) ** 2
            pr = p.p_random_min + (p.p_random_max - p.p_random_min) * u
            if cp.silent or self.rng.random() < pr:
                w, source = self.rng.uniform(-1.0, 1.0, (2, 2)), "random"
                if choose:
                    posture = float(self.rng.uniform(-1.0, 1.0))
            else:
                w = np.clip(w + p.sigma_waypoint * self.rng.standard_normal((2, 2)), -1.0, 1.0)
                if choose:
                    posture = float(np.clip(posture + p.sigma_waypoint * self.rng.standard_normal(), -1.0, 1.0))
                source = "map+noise"
        elif cp.silent:
            source = "silent"
        home = cmap.branch_goal(goal, posture)
        deltas = cmap.deltas(goal, w, posture)
        ep.perturbations = [{"waypoint": k, "components": w[k].tolist(), "delta": deltas[k].tolist(),
                             "point": cmap.points(goal, w)[k].tolist(), "posture": posture} for k in range(2)]
        ep.add_phase("plan_causative", "F5", t_plan, 0.0, action=plan, waypoints=w.tolist(), source=source,
                     drive=cp.drive, expectation=expected, posture=posture,
                     elbow="up" if elbow_sign(posture) < 0 else "down")
        f1 = MotorCortex(MotorParams(removal_distance=cmap.params.reach_distance))
        setpoint = f1.start(home, deltas)
        removed_at = []
        try:
            t_end = self._move(world, target, f1, setpoint, removed_at, external)
        except PhysicsError as err:
            self.physics_errors += 1
            ep.outcome, ep.success = "PHYSICS_ERROR", False
            ep.add_phase("physics_error", "world", world.time, world.time, message=str(err))
            return ep
        ep.add_phase("move", "F1", 0.0, t_end, setpoint=setpoint.tolist(), waypoints_removed=removed_at)
        ep.events = [dict(e.__dict__) for e in world.events]
        ep.q_final = world.joint_angles()
        # recognition of what happened, gated by attention
        rec = self.recognition.observe(world.events, attended=target, t_end=max(world.time, 0.1) + 0.3,
                                       gate=self.gate.enabled)
        for name, area, a, b, d in rec.phases():
            ep.add_phase(name, area, a, b, **d)
        strengths = {e: self.gate.reward(rec, attended=target, effect=e) for e in EFFECTS}
        effect = max(strengths, key=strengths.get) if max(strengths.values()) > 0 else None
        own = {r["kind"] for r in rec.recognised(object=target) if r["kind"] in EFFECTS}
        reward = strengths[effect] if effect else 0.0
        ep.reward = reward
        ep.outcome = effect.upper() if effect and effect in own else (
            "TOUCH" if any(e.kind == "touch" and e.object == target and e.part != "arm" for e in world.events) else "NONE")
        ep.success = plan in own
        ep._effect_label = effect
        if learn:
            self._learn(ep, world, target, ctx, ctx_in, plan, effect, reward, w, rec, posture)
        return ep

    def _move(self, world, target, f1, setpoint, removed_at, external) -> float:
        """F1 runs the waypoints (§7.3.1), after its posture change when the plan is on the
        other arm branch (`posture_route`): each is removed when the hand reaches it (body
        schema distance under ``reach_distance``) or after ``waypoint_timeout``; the
        movement ends ``after_effect`` s after an effect on the attended object, or at
        ``timeout`` after the posture change."""
        from neurocausal.circuits.motor import posture_route

        p, cmap = self.params, self.cmap
        dt = getattr(getattr(world, "config", None), "control_dt", 0.02)
        n0 = len(world.events)
        k = 0
        # a plan on the other arm branch: F1's posture change first (ramped via postures)
        for via, duration in posture_route(world.joint_angles(), setpoint):
            g0 = world.goal.copy()
            n = max(1, int(round(duration / dt)))
            for i in range(1, n + 1):
                world.set_goal(g0 + (via - g0) * i / n)
                world.step()
                if external is not None:
                    external(world, k)
                k += 1
        world.set_goal(setpoint)
        t0 = world.time
        t_wp = t0
        t_effect = None
        for _ in range(max(1, int(round(p.timeout / dt)))):
            world.step()
            if external is not None:
                external(world, k)
            k += 1
            if t_effect is None and any(e.kind in EFFECTS and e.object == target for e in world.events[n0:]):
                t_effect = world.time
            if t_effect is not None and world.time - t_effect >= p.after_effect:
                break
            if f1.active < len(f1.perturbations):
                d = cmap.distance(world.joint_angles(), f1.setpoint())
                if f1.update(d) or world.time - t_wp >= p.waypoint_timeout:
                    if f1.active < len(f1.perturbations) and d > f1.params.removal_distance:
                        f1.active += 1   # given up: not reached in time
                    removed_at.append(round(world.time, 3))
                    t_wp = world.time
                    world.set_goal(f1.setpoint())
        return world.time

    def _learn(self, ep, world, target, ctx, ctx_in, plan, effect, reward, w, rec, posture=None) -> None:
        """Thesis §5.1.6: a recognised effect labels the plan that caused it, and the plan is
        learned under that effect at the rate of VTA's error against mPFC's expectation."""
        if effect is not None:
            da, expected = self.critic[effect].respond(reward, ctx_in)
            victim = next((r["object"] for r in rec.reports if r["kind"] == effect), target)
            ep.dopamine, ep.expectation = da, expected
            ep.add_phase("dopamine", "VTA", world.time, world.time, dopamine=da, expectation=expected, effect=effect)
            self.log.append({"context": np.asarray(ctx).tolist(), "waypoints": w.tolist(), "posture": posture,
                             "plan": plan, "effect": effect, "object": victim, "attended": victim == target,
                             "target_kind": ep.object_kind, "dopamine": da})
            if da > 0:
                self.cmap.learn(ctx, effect, w, da, posture)
                ep.learned = True
                ep.add_phase("learn", "F5", world.time, world.time, dopamine=da, effect=effect)
        if effect != plan:
            # the selected plan's effect did not come: mPFC's expectation of it falls; with
            # the signed error that dip depresses the plan that was tried
            da, expected = self.critic[plan].respond(0.0, ctx_in)
            if effect is None:
                ep.dopamine, ep.expectation = da, expected
                ep.add_phase("dopamine", "VTA", world.time, world.time, dopamine=da, expectation=expected,
                             effect=None)
            if da < 0:
                self.cmap.learn(ctx, plan, w, da, posture)
                ep.add_phase("learn", "F5", world.time, world.time, dopamine=da, effect=plan)


# -- training and testing ---------------------------------------------------------------------
def train_causative(learner: CausativeLearner, worlds: dict, seeds, attempts: int, region: str = "restricted",
                    external=None, progress=None) -> list:
    """``attempts`` stage-3 attempts, each on an object kind drawn uniformly from ``worlds``
    (kind -> World holding that object as its target, named after its kind), reset with
    seed ``seeds.int_seed(str(k))`` in ``region``. ``external(kind)`` may return the
    environment's own cause for that attempt (`CausativeLearner.attempt`).

    Returns the history: per attempt ``kind``, ``plan``, ``outcome``, ``success`` (the
    selected plan's own effect / a stable grasp / a touch), ``afforded`` (success of the
    object's afforded action, the thesis's measure), ``reward``.
    """
    check_int("train_causative.attempts", attempts, low=1)
    kinds = sorted(worlds)
    rng = seeds.rng("kinds")
    hist = []
    for k in range(attempts):
        kind = kinds[int(rng.integers(len(kinds)))]
        world = worlds[kind]
        _reset(world, kind, int(seeds.int_seed(str(k))), region)
        ext = external(kind) if external is not None else None
        ep = learner.attempt(world, kind, external=ext)
        hist.append({"kind": kind, "plan": ep.plan, "outcome": ep.outcome, "success": bool(ep.success),
                     "afforded": bool(ep.success and ep.plan == AFFORDED[kind]), "reward": float(ep.reward)})
        if progress is not None:
            progress(k)
    return hist


def _reset(world, kind, seed, region, placement=None):
    """Reset with the target sampled in ``region`` (other objects anywhere in the full
    workspace, apart from it), or at ``placement``."""
    if placement is None:
        rng = np.random.default_rng(seed)
        placement = world.sample_placement(rng, region, world.objects[kind].kind)
    world.reset(seed=seed, options={"placements": {kind: tuple(placement)}})


def evaluate_causative(learner: CausativeLearner, worlds: dict, placements: dict, seed_base: int,
                       forced: bool = False) -> dict:
    """Test trials (no exploration, no learning; thesis table 5.1): for each kind, the
    placements given; the agent chooses the plan from the shape (``forced``: the object's
    afforded plan is imposed, the execution test).

    Returns {kind: list of {"x", "y", "plan", "chosen_ok", "success", "outcome"}} where
    ``success`` is the afforded effect achieved (grasp: stable grasp).
    """
    out = {}
    for kind, pls in placements.items():
        world, rows = worlds[kind], []
        for i, pl in enumerate(pls):
            _reset(world, kind, seed_base + i, "full", placement=pl)
            ep = learner.attempt(world, kind, learn=False, explore=False,
                                 plan=AFFORDED[world.objects[kind].kind] if forced else None, stage="test")
            ok_plan = ep.plan == AFFORDED[world.objects[kind].kind]
            rows.append({"x": float(pl[0]), "y": float(pl[1]), "plan": ep.plan, "chosen_ok": bool(ok_plan),
                         "success": bool(ok_plan and ep.success), "outcome": ep.outcome})
        out[kind] = rows
    return out
