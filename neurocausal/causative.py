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
5. the recognition pathway observes the episode, attention a spatial gain field on its
   STS -> PF drive around where the agent saw the object (its percept's retinal centroid
   at the plan); events elsewhere reach PF at the unattended gain (0: not at all; the gate
   off, 1: the ablation). The reward is read from PF alone, the strength of its strongest
   report of an effect (more for a more complete effect), and VTA's error against mPFC's
   expectation for that effect in that context (positive-only as the thesis, §4.1.2;
   signed as an option) is the dopamine;
6. the plan is *labelled with the effect it caused* and stored in the causative map under
   that effect (whatever plan was selected); AIP learns which plan is rewarded on which
   shape. No action is ever defined by its movement.

Core module: it knows no pymunk; the learner reads the world only through the trial's
`neurocausal.senses.Senses`. A causative movement ends on the agent's own recognition: the
pathway of step 5 watches the event reports as they come (`_effect_watch`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .episode import Episode
from .errors import ParameterError, check_int, check_positive, check_range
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
from .trial import GRASP_REWARD, TOUCH_PLAN_REWARD as TOUCH_REWARD  # noqa: E402,F401  (one ladder)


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
    critic_sees_shape : mPFC's expectation reads the cIPS axis units (`CausativeMap.axis`) beside
        the goal context: what it expects of a plan depends on the object's seen axis as well
        as on where it is, so that a place where levers turned one way bend does not stop the
        exploration of levers turned the other way (issue 18; off by default: on the
        development seeds it helped the full workspace's bend and not the restricted region,
        docs/notes/2026-12-22-cips-dispersion.md).
    aip_rate : learning rate of the AIP affordances (`AffordanceParams.learning_rate`).
    waypoint_timeout : s, F1 gives a waypoint up if the hand has not reached it by then.
    hand_speed : retinal units/s (1: about 0.47 m/s). F1 moves from one setpoint to the next
        (a waypoint removed, the return to the goal) along a straight line of the hand, as the
        learned body schema predicts it (`neurocausal.circuits.motor.hand_line`); 0: the
        setpoint jumps (the thesis's F1; agent files saved before the field).
    timeout : s, the longest causative movement.
    after_effect : s the movement goes on after the attended effect (then it ends).
    learn_grasp : a grasp plan still teaches F5's perturbation map and the reach (stage 2
        goes on). Off by default: stage 2 is consolidated when causative learning starts.
        With it on, grasps of the squashable and the lever (which the hand can also grasp)
        teach F5 and F2/F4 for their places, which neither sees the shape of (the transition
        of §7.3.2, measured in ``studies/causative_actions.py``).
    grasp_value : the reward of a grasp plan for AIP is its stage-2 reward times this
        (§4.1.2: a grasp rewards less than an effect caused on the object).
    shape_dispersion : cIPS codes the shape's dispersion too (`CIPSParams`: four axes), so
        that AIP tells varied tubes from varied squashables; False: the three-axis code
        (`CIPS_WITHOUT_DISPERSION`, agent files saved before it).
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
    hand_speed: float = 0.0
    timeout: float = 3.2
    after_effect: float = 0.2
    learn_grasp: bool = False
    grasp_value: float = 0.5
    shape_dispersion: bool = True
    critic_sees_shape: bool = False

    _absent_fields = {"shape_dispersion": False, "hand_speed": 0.0}   # what a file saved before a field had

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
        check_positive("CausativeParams.hand_speed", self.hand_speed, allow_zero=True)
        check_positive("CausativeParams.timeout", self.timeout)
        check_positive("CausativeParams.after_effect", self.after_effect, allow_zero=True)
        check_range("CausativeParams.grasp_value", self.grasp_value, 0.0, 1.0)
        for name in ("shape_dispersion", "critic_sees_shape"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(f"CausativeParams.{name}", getattr(self, name), "True or False")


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
        effect; VTA's error), and the cIPS axis units with ``critic_sees_shape``
    aip : neurocausal.circuits.parietal.Affordances (cIPS shape features -> AIP)
    dlpfc : neurocausal.circuits.prefrontal.ActionSelection (WTA over the plans, held)
    recognition : ActionRecognition; gate : AttentionGate
    log : list of dict, one per learned plan (context, waypoints, effect, dopamine, the
        object the effect happened to, whether it was the attended one)
    """
    _state = ("cmap", "critic", "aip", "dlpfc", "recognition", "rng", "log", "attempts", "physics_errors", "history")
    _state_optional = ("history",)   # persisted by neurocausal.agentfile; history is set by training

    def __init__(self, grasp, object_names=("tube", "squashable", "lever"), params: CausativeParams | None = None,
                 map_params=None, recognition_params=None):
        from neurocausal.circuits.dopamine import VTA, VTAParams
        from neurocausal.circuits.parietal import CIPS_WITHOUT_DISPERSION, AffordanceParams, Affordances, CIPSParams
        from neurocausal.circuits.prefrontal import ActionSelection
        from neurocausal.circuits.premotor import CausativeMap
        from neurocausal.circuits.recognition import ActionRecognition, AttentionGate

        self.grasp = grasp
        self.agent = grasp.agent
        self.params = p = params or CausativeParams()
        brain = self.agent.brain
        self.cmap = CausativeMap(brain.joint_limits, map_params, body=brain.body_schema)
        n_critic = self.cmap.goal_code.n
        if p.critic_sees_shape:
            if self.cmap.axis is None:
                raise ParameterError("CausativeParams.critic_sees_shape", True,
                                     "False for a causative map without cIPS axis units (axis_units 0)")
            n_critic += self.cmap.axis.n
        self.critic = {e: VTA(n_critic, VTAParams(mode=p.rpe, critic_rate=p.critic_rate))
                       for e in self.cmap.actions}
        cips = CIPSParams() if p.shape_dispersion else CIPS_WITHOUT_DISPERSION
        self.aip = Affordances(AffordanceParams(learning_rate=p.aip_rate, cips=cips), PLANS)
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
        recognition pathway (weights are shared; learning carries over). Spiking maps are the
        shared, non-plastic networks (as `share_spiking`): to learn in spikes, build the
        causative map's plastic networks with `learn_in_spikes`."""
        from neurocausal.circuits.recognition import ActionRecognition

        codegen = codegen or self.brain.config.codegen
        if backend == "spiking":
            from .backends.shared import share_spiking

            share_spiking(self.brain, codegen)   # one compiled network per map structure (`Simulator`)
        elif self.brain.backend != backend:
            self.brain.set_backend(backend, codegen)
        self.cmap.set_backend(backend, codegen, self.agent.seeds.child("causative_map"), plastic=False)
        if self.recognition.backend != backend:
            self.recognition = ActionRecognition(self.object_names, self.recognition.params, backend=backend,
                                                 seeds=self.agent.seeds.child("stage3"), codegen=codegen)

    def learn_in_spikes(self, codegen: str | None = None) -> bool:
        """With the map's rule R-STDP (``CausativeMapParams.learning_rule="r-stdp"``): each
        stage of the causative map its own plastic brian2 network, so that stage 3 learns in
        spikes (issue 19); the rest of the brain stays where it is. Returns whether it did
        (False for the rate outstar rule, which has no spiking form)."""
        if self.cmap.plasticity is None:
            return False
        self.cmap.set_backend("spiking", codegen or self.brain.config.codegen, self.agent.seeds.child("causative_map"))
        return True

    # -- one attempt (the trial's hooks, `neurocausal.trial.run_trial`) ----------------------
    stage = "causative"

    def attempt(self, world, target: str, *, learn: bool = True, explore: bool = True, plan: str | None = None,
                stage: str = "causative", external=None, **options) -> Episode:
        """One stage-3 attempt on a freshly reset world.

        Parameters
        ----------
        plan : str, optional
            Force this plan (the execution test); default: dlPFC selects it from the shape.
        external : callable, optional
            ``external(world, step)`` after every control step of a causative movement: the
            environment's own causes (the distractor of the attention ablation).
        **options
            Imposed plans (`plan`'s ``waypoints``, ``posture``, ``perturb``, ``components``).
        """
        from .trial import run_trial

        if plan is not None and plan not in PLANS:
            raise ParameterError("CausativeLearner.plan", plan, f"one of {PLANS}")
        return run_trial(world, self, target, learn=learn, explore=explore, stage=stage, external=external,
                         plan=plan, **options)

    def plan(self, senses, ep: Episode, *, explore: bool = True, learn: bool = True, plan: str | None = None,
             waypoints=None, posture=None, perturb: str = "map", components=None):
        """Perceive the object; dlPFC selects a plan under AIP's bias (or ``plan`` is
        forced); touch and grasp plans are the earlier stages' own, a squash or bend plan
        is the causative map's (`_plan_causative`).

        ``waypoints`` ((2, 2) components, or ``"random"``) and ``posture`` replace the
        causative map's plan, and ``perturb`` / ``components`` F5's grasp perturbation (as in
        `GraspLearner.attempt_grasp`): the baselines of the studies (a constant, a random
        or no plan on the same placements)."""
        from .trial import Plan

        agent, p = self.agent, self.params
        target = ep.object_name
        centroid, v1, feats = agent.perceive(senses, target)
        values = self.aip.bias(feats)
        chosen_by = "forced"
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
        self.attempts += learn
        # where attention goes: the agent's own percept of the object (retinal centroid),
        # followed as it moves (the path grows at each look of the movement, `_effect_watch`)
        memo = {"plan": plan, "values": values, "chosen_by": chosen_by, "feats": feats,
                "attend_at": [[0.0, *np.asarray(centroid, dtype=float).tolist()]]}
        if plan == "grasp":
            # stage 2 counts (and learns from) a grasp plan only while it goes on learning
            inner = self.grasp.plan(senses, ep, explore=explore, learn=learn and p.learn_grasp, perturb=perturb,
                                    components=components)
            inner.learning = learn and p.learn_grasp
        elif plan == "touch":
            inner = agent.plan(senses, ep, explore=explore, learn=False)
            inner.learning = False
        else:
            inner = self._plan_causative(senses, ep, plan, v1, feats, explore, waypoints, posture, memo["attend_at"])
        memo["inner"] = inner
        return Plan(inner.movement, memo)

    def assess(self, ep: Episode, plan, result, senses) -> None:
        """Touch and grasp plans are graded as in their own stages (AIP's reward: a touch
        `TOUCH_PLAN_REWARD`, a grasp ``grasp_value`` times its stage-2 reward); a causative
        plan by the recognised effect on the attended object (`_recognise`)."""
        m = plan.memo
        if m["plan"] == "grasp":
            self.grasp.assess(ep, m["inner"], result, senses)
            m["aip_reward"] = self.params.grasp_value * GRASP_REWARD[result.level]
        elif m["plan"] == "touch":
            self.agent.assess(ep, m["inner"], result, senses)
            m["aip_reward"] = TOUCH_REWARD if ep.success else 0.0
        else:
            self._recognise(ep, m, senses)
            m["aip_reward"] = ep.reward

    def learn(self, ep: Episode, plan, result, senses) -> None:
        """The plan's own learning (a causative plan: the map and mPFC, `_learn`; a grasp
        plan: stage 2's when ``learn_grasp``), then AIP: the plan that brought the reward, on
        this shape."""
        m = plan.memo
        if m["plan"] == "grasp":
            if self.params.learn_grasp:
                self.grasp.learn(ep, m["inner"], result, senses)
        elif m["plan"] != "touch" and result is not None:
            c = m["inner"].memo
            self.cmap.elapse(senses.time)   # R-STDP in spikes: the plan's eligibility decays over the movement
            self._learn(ep, senses, ep.object_name, c["ctx"], c["ctx_in"], m["plan"], m["effect"], ep.reward,
                        c["w"], m["rec"], c["posture"], c.get("shape"))
        # A causative plan is labelled with the effect it caused (a squash plan that bent
        # the lever teaches "bend" on the lever's shape); with the gate off, any object's
        # effect counts.
        feats, label, reward = m["feats"], m.get("effect") or m["plan"], m.get("aip_reward", 0.0)
        self.aip.learn(feats, label, self.aip.error(feats, label, reward))
        if label != m["plan"]:
            self.aip.learn(feats, m["plan"], self.aip.error(feats, m["plan"], 0.0))

    def finish(self, ep: Episode, plan) -> None:
        """The deictic routine and the selected plan, ahead of what the stage recorded."""
        m = plan.memo
        self._deictic(ep, m["plan"], m["values"], m["chosen_by"])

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

    def _plan_causative(self, senses, ep, plan, v1, feats, explore, given_w=None, given_posture=None,
                        attend_at=None):
        """A squash or bend plan: the reach goal, F5's grasp plan as the goal context, the
        causative map's posture and two waypoints (exploring: random plans, annealed by
        mPFC's expectation); run by a `neurocausal.movement.CausativeMovement`."""
        from neurocausal.circuits.premotor import elbow_sign as _elbow_sign

        from .trial import Plan

        agent, brain, p, cmap = self.agent, self.brain, self.params, self.cmap
        t_plan = -brain.realisation["F2/F4"].window if brain.backend == "spiking" else 0.0
        ep.plan = plan
        ep.percept = feats
        ep.add_phase("perceive", "V1", t_plan, t_plan, centroid=feats["centroid"])
        prop = agent.plan_reach(v1)
        ep.add_phase("plan_reach", "F2/F4", t_plan, 0.0, goal=np.nan_to_num(prop.goal).tolist(),
                     silent=bool(np.isnan(prop.goal).any()))
        if np.isnan(prop.goal).any():
            return Plan(None)
        goal = prop.goal.copy()
        if explore and p.sigma_goal > 0:
            lim = brain.joint_limits
            goal = np.clip(goal + p.sigma_goal * self.rng.standard_normal(2), lim[:, 0], lim[:, 1])
        ep.goal, ep.executed_goal, ep.exploration = prop.goal, goal, goal - prop.goal
        ctx, grasp_comps = self.goal_context(goal)
        ep.add_phase("plan_perturbation", "F5", t_plan, 0.0, components=grasp_comps.tolist(), role="goal context")
        ctx_in = cmap.context_input(ctx)
        if p.critic_sees_shape:   # mPFC's context: where, and the object's seen axis
            ctx_in = np.concatenate([ctx_in, cmap.axis.encode(feats)])
        w, posture, source, expected, drive = self._waypoints(ctx, ctx_in, plan, explore, feats)
        if given_w is not None:
            w, posture, source = self._given(given_w, given_posture, posture)
        on_branch = cmap.branch_goal(goal, posture)
        deltas = cmap.deltas(goal, w, posture, branch_goal=on_branch)
        ep.perturbations = [{"waypoint": k, "components": w[k].tolist(), "delta": deltas[k].tolist(),
                             "point": cmap.points(goal, w)[k].tolist(), "posture": posture} for k in range(2)]
        ep.add_phase("plan_causative", "F5", t_plan, 0.0, action=plan, waypoints=w.tolist(), source=source,
                     drive=drive, expectation=expected, posture=posture,
                     elbow="up" if _elbow_sign(posture) < 0 else "down")
        if attend_at is None:
            attend_at = [[0.0, *np.asarray(feats["centroid"], dtype=float).tolist()]]
        return Plan(self._movement(ep.object_name, on_branch, deltas, attend_at),
                    {"ctx": ctx, "ctx_in": ctx_in, "w": w, "posture": posture, "shape": feats})

    def _waypoints(self, ctx, ctx_in, plan, explore, shape=None):
        """The causative map's plan for ``plan`` in this context (and the object's seen
        ``shape``), with exploration: the waypoints (2, 2), the posture, where they came
        from, mPFC's expectation, F5's drive."""
        p, cmap = self.params, self.cmap
        cp = cmap.propose(ctx, plan, rng=self.rng, shape=shape)
        expected = self.critic[plan].expectation(ctx_in)
        w = np.zeros((2, 2)) if cp.silent else cp.waypoints.copy()
        # the plan's posture (arm branch); without a posture stage, the goal context's own
        posture = cp.posture if np.isfinite(cp.posture) else cmap.default_posture(ctx)
        choose = cmap.params.posture
        source = "silent" if cp.silent and not explore else "map"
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
        return w, posture, source, expected, cp.drive

    def _given(self, w, posture, map_posture):
        """Waypoints (and posture) imposed on the plan: ``"random"`` draws them uniformly."""
        if isinstance(w, str):
            if w != "random":
                raise ParameterError("CausativeLearner.plan.waypoints", w, "(2, 2) components or 'random'")
            w = self.rng.uniform(-1.0, 1.0, (2, 2))
            if posture is None and self.cmap.params.posture:
                posture = float(self.rng.uniform(-1.0, 1.0))
            return w, map_posture if posture is None else float(posture), "random"
        w = np.clip(np.asarray(w, dtype=float).reshape(2, 2), -1.0, 1.0)
        return w, map_posture if posture is None else float(np.clip(posture, -1.0, 1.0)), "given"

    def _movement(self, target, home, deltas, attend_at=None):
        """F1 runs the waypoints from the plan's branch goal ``home`` (§7.3.1); the movement
        ends on the recognition pathway's report of an effect (`_effect_watch`), attention
        on the path ``attend_at`` of the object's percept (rows t, u, v)."""
        from neurocausal.circuits.motor import MotorCortex, MotorParams, hand_line

        from .movement import CausativeMovement

        p, cmap = self.params, self.cmap
        f1 = MotorCortex(MotorParams(removal_distance=cmap.params.reach_distance))
        setpoint = f1.start(home, deltas)
        lim = self.brain.joint_limits
        body = cmap._body()

        def line(q_from, q_to, dt):   # F1's virtual trajectory between setpoints
            return hand_line(body, q_from, q_to, p.hand_speed, dt, lim)
        path = line if p.hand_speed > 0 else None
        return CausativeMovement(f1, setpoint, target, cmap.distance, p.timeout, p.waypoint_timeout,
                                 p.after_effect, recognised=self._effect_watch(attend_at, target),
                                 joint_limits=lim, path=path)

    def _effect_watch(self, attend_at, target=None):
        """What tells a causative movement that its effect came: ``recognised(senses)`` ->
        the time (s) at which the recognition pathway reports an effect (squash or bend) in
        PF, or None. Attention follows the attended object ``target``: ``attend_at`` is the
        path of its percept (rows t, u, v; a list, grown at each look by the percept then:
        the agent keeps its eyes on the object), or one retinal place (u, v).

        The decision is `_recognise`'s (a PF report of an effect, `AttentionGate.passed`:
        with the gate on, only what happened near the attended place reaches PF), made on
        the event reports so far. The pathway runs only when a new report has come (most
        control steps cost nothing); it is run 0.3 s past the present, as `_recognise` runs
        past the episode's end, so that PF's response to the reports already received
        (latency about 0.1 s) is known, and the report's onset is the time returned: the
        movement acts on it only when its clock reaches that onset. The look draws the STS
        spikes of the episode's own observation (``advance=False``): the spiking
        realisation's seeds are the ones the attempt's recognition has anyway.
        """
        seen = {"n": -1, "t": None}

        def recognised(senses):
            n = senses.n_events()
            if n == seen["n"] or seen["t"] is not None:
                return seen["t"]
            seen["n"] = n
            if isinstance(attend_at, list) and target is not None:
                attend_at.append([senses.time, *np.asarray(senses.percept(target).centroid, dtype=float).tolist()])
            rec = self.recognition.observe(senses.event_reports(), attended=target, attend_at=attend_at,
                                           t_end=max(senses.time, 0.1) + 0.3, gate=self.gate.enabled,
                                           advance=False)
            onsets = [r["onset"] for r in self.gate.passed(rec) if r["kind"] in EFFECTS]
            seen["t"] = min(onsets) if onsets else None
            return seen["t"]
        return recognised

    def _recognise(self, ep: Episode, memo: dict, senses) -> None:
        """STS -> PF observes the episode's events, attention on where the agent saw the
        object; the strongest effect PF reports is the reward (its strength: more for a more
        complete effect), and success is the selected plan's own effect recognised at the
        attended place (thesis §5.1.2, §5.1.6)."""
        target, plan = ep.object_name, memo["plan"]
        path = memo["attend_at"]
        path.append([senses.time, *np.asarray(senses.percept(target).centroid, dtype=float).tolist()])
        rec = self.recognition.observe(senses.event_reports(), attended=target, attend_at=path,
                                       t_end=max(senses.time, 0.1) + 0.3, gate=self.gate.enabled)
        for name, area, a, b, d in rec.phases():
            ep.add_phase(name, area, a, b, **d)
        strengths = {e: self.gate.reward(rec, effect=e) for e in EFFECTS}
        effect = max(strengths, key=strengths.get) if max(strengths.values()) > 0 else None
        own = {r["kind"] for r in rec.recognised() if r["kind"] in EFFECTS}   # in the spotlight
        ep.reward = strengths[effect] if effect else 0.0
        if effect and effect in own:
            ep.outcome = effect.upper()
        ep.success = plan in own
        ep._effect_label = effect
        memo.update(rec=rec, effect=effect)

    def _learn(self, ep, senses, target, ctx, ctx_in, plan, effect, reward, w, rec, posture=None, shape=None) -> None:
        """Thesis §5.1.6: a recognised effect labels the plan that caused it, and the plan is
        learned under that effect at the rate of VTA's error against mPFC's expectation."""
        if effect is not None:
            da, expected = self.critic[effect].respond(reward, ctx_in)
            # for the study's records: the report that rewarded, whether it was in the
            # spotlight, and the world's label of what was seen there (never read to learn)
            rep = max((r for r in rec.reports if r["kind"] == effect), key=lambda r: r["strength"])
            ep.dopamine, ep.expectation = da, expected
            ep.add_phase("dopamine", "VTA", senses.time, senses.time, dopamine=da, expectation=expected, effect=effect)
            self.log.append({"context": np.asarray(ctx).tolist(), "waypoints": w.tolist(), "posture": posture,
                             "plan": plan, "effect": effect, "object": rep["object"], "attended": rep["attended"],
                             "target_kind": ep.object_kind, "dopamine": da})
            if da > 0:
                self.cmap.learn(ctx, effect, w, da, posture, shape)
                ep.learned = True
                ep.add_phase("learn", "F5", senses.time, senses.time, dopamine=da, effect=effect)
        if effect != plan:
            # the selected plan's effect did not come: mPFC's expectation of it falls; with
            # the signed error that dip depresses the plan that was tried
            da, expected = self.critic[plan].respond(0.0, ctx_in)
            if effect is None:
                ep.dopamine, ep.expectation = da, expected
                ep.add_phase("dopamine", "VTA", senses.time, senses.time, dopamine=da, expectation=expected,
                             effect=None)
            if da < 0:
                self.cmap.learn(ctx, plan, w, da, posture, shape)
                ep.add_phase("learn", "F5", senses.time, senses.time, dopamine=da, effect=plan)


# -- training and testing ---------------------------------------------------------------------
def train_causative(learner: CausativeLearner, worlds: dict, seeds, attempts: int, region: str = "restricted",
                    external=None, progress=None, reset=None) -> list:
    """``attempts`` stage-3 attempts, each on an object kind drawn uniformly from ``worlds``
    (kind -> World holding that object as its target, named after its kind), reset with
    seed ``seeds.int_seed(str(k))`` in ``region``. ``external(kind)`` may return the
    environment's own cause for that attempt (`CausativeLearner.attempt`); ``reset(world,
    kind, seed, region)`` replaces the reset (the experimenter's placement of the scene: a
    distractor beside the target, in the attention ablation).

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
        (reset or _reset)(world, kind, int(seeds.int_seed(str(k))), region)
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
                       forced: bool = False, per_kind: dict | None = None, **options) -> dict:
    """Test trials (no exploration, no learning; thesis table 5.1): for each kind, the
    placements given (trial ``i`` of a kind reset with ``seed_base + i``); the agent chooses
    the plan from the shape (``forced``: the object's afforded plan is imposed, the execution
    test). `neurocausal.evaluation.evaluate` per kind; ``options`` (and ``per_kind[kind]``,
    for one kind) go to the plan (`CausativeLearner.plan`: imposed waypoints, posture, grasp
    perturbation).

    Returns {kind: list of {"x", "y", "plan", "chosen_ok", "success", "outcome"}} where
    ``success`` is the afforded effect achieved (grasp: stable grasp).
    """
    from .evaluation import evaluate

    out = {}
    for kind, pls in placements.items():
        opts = {**options, **(per_kind or {}).get(kind, {})}
        rows = evaluate(learner, [{"object": kind, "x": pl[0], "y": pl[1]} for pl in pls], seed_base=seed_base,
                        worlds={kind: worlds[kind]}, forced=forced, **opts)
        out[kind] = [{k: v for k, v in r.items() if k != "object"} for r in rows]
    return out
