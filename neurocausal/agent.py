"""The agent: a brain, its exploration, its memory of experiences, and the attempts it makes
(thesis §4.1.1, §4.2.3).

Stage 1, reach-to-touch: motor babbling around what the reach map proposes; on a touch, the
retinal location is associated with the arm's *actual* joint angles at the touch, at a rate
set by the touch score's dopamine; between attempts a sliding window of the last experiences
is replayed (thesis §4.1.1). The brain is built from `neurocausal.circuits` (imported when an
agent is made, so that ``import neurocausal`` stays light).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .episode import Episode
from .errors import ParameterError, check_int, check_positive, check_range
from .loop import MoveParams, uniform_goal
from .replay import Experience, ReplayBuffer
from .seeding import SeedTree

ANNEALING = ("confidence", "global")


@dataclass(frozen=True)
class ExplorationParams:
    """Exploratory noise on the proposed goal (thesis §4.1.1: "the amount of noise is reduced
    during training").

    sigma_max, sigma_min : rad, the noise std at no and at full confidence.
    annealing : "confidence" (default): the noise shrinks where the reach map is confident
        (its drive per unit V1 input) *and* the VTA's critic expects a touch there (its
        expected reward over ``reward_ref``), so regions the map has not learned, or where
        its reaches keep failing, keep being explored — the thesis's global schedule left
        hard regions unexplored (§4.2.4). "global": the thesis's schedule, sigma falling
        with the number of touch events (``anneal_touches``).
    silent_confidence : below this confidence F2/F4 has nothing to say about a location
        (V1 barely drives any learned synapse; the spiking map emits no spike). The agent
        then babbles around the posture of the nearest location it has touched before (its
        motor repertoire), or uniformly over the joint range before any touch.
    """

    sigma_max: float = 0.5
    sigma_min: float = 0.02
    annealing: str = "confidence"
    anneal_touches: float = 60.0
    confidence_power: float = 2.0
    reward_ref: float = 0.25
    silent_confidence: float = 0.02

    def __post_init__(self):
        check_positive("ExplorationParams.sigma_max", self.sigma_max)
        check_range("ExplorationParams.sigma_min", self.sigma_min, 0.0, self.sigma_max)
        if self.annealing not in ANNEALING:
            raise ParameterError("ExplorationParams.annealing", self.annealing, f"one of {ANNEALING}")
        check_positive("ExplorationParams.anneal_touches", self.anneal_touches)
        check_positive("ExplorationParams.confidence_power", self.confidence_power)
        check_positive("ExplorationParams.reward_ref", self.reward_ref)
        check_range("ExplorationParams.silent_confidence", self.silent_confidence, 0.0, 1.0)

    def sigma(self, confidence: float, n_touches: int, expected_reward: float = np.inf) -> float:
        """Noise std (rad) for a map confidence and the critic's expected reward.

        Parameters
        ----------
        confidence : float
            F2/F4's peak drive per unit V1 input, in [0, 1] (`Agent.confidence`).
        n_touches : int
            Touch events so far (the "global" schedule).
        expected_reward : float
            The VTA critic's expectation here (the "confidence" schedule).

        Returns
        -------
        float
            :math:`\\sigma_{min} + (\\sigma_{max} - \\sigma_{min}) u`, with
            :math:`u = e^{-n/n_0}` (global) or :math:`u = (1 - c \\min(1, V / r_{ref}))^p`
            (confidence).
        """
        if self.annealing == "global":
            u = float(np.exp(-n_touches / self.anneal_touches))
        else:
            c = float(np.clip(confidence, 0.0, 1.0)) * float(np.clip(expected_reward / self.reward_ref, 0.0, 1.0))
            u = (1.0 - c) ** self.confidence_power
        return self.sigma_min + (self.sigma_max - self.sigma_min) * u


@dataclass(frozen=True)
class TouchTraining:
    """How stage 1 learns (thesis §4.1.1, §4.2.3).

    replay : bool
        Replay the sliding window of the last ``window`` experiences after each new touch
        (the thesis's scheme, §4.1.1) or learn online from each touch once (default). The
        thesis needed replay for back-propagation; for the outstar rule, replay pulls each
        V1 neuron's weights toward the mean of every pattern in the window, blurring the map.
    window : int
    min_score : float
        Touches scoring at or below this are not experiences (the outer side of a finger).
    watch_hand : int
        During a learning reach the eye looks at the hand every this many control steps:
        the body schema's data (`neurocausal.circuits.body_schema`; 0: never).
    babble : int
        The first this many exploring attempts are body babbling: goals drawn uniformly over
        the joint range, watched by the eye to learn the body schema only (F2/F4 learns
        nothing from them and a touch is not counted), so the eye sees the hand in postures
        of both arm branches.
    max_displacement : float or None
        Retinal units (0.1: about 5 cm). A touch after which the eye sees the object farther
        than this from where it saw it when planning, or no longer sees it, is a knock, not a
        touch: the hand scooped or carried the object away, and its posture belongs to a
        place where no object lies at the start of a reach. A knock teaches F2/F4 nothing and
        counts no touch event; the critic learns it as a miss. Without this a longer arm can
        settle into a reach that scoops the tube upward and learn touches only where the
        tube was carried to (docs/notes/2026-12-22-stage-1-knocks.md). None: no check
        (agent files written before it).
    """

    replay: bool = False
    window: int = 50
    min_score: float = 0.0
    move: MoveParams = field(default_factory=MoveParams)
    watch_hand: int = 2
    babble: int = 0
    max_displacement: float | None = 0.1

    _absent_fields = {"max_displacement": None}   # files written before it: no check

    def __post_init__(self):
        check_int("TouchTraining.babble", self.babble, low=0)
        if self.max_displacement is not None:
            check_positive("TouchTraining.max_displacement", self.max_displacement)
        check_int("TouchTraining.window", self.window, low=1)
        check_int("TouchTraining.watch_hand", self.watch_hand, low=0)
        check_range("TouchTraining.min_score", self.min_score, 0.0, 1.0)


class Agent:
    """A brain plus how it explores and learns: the learner of stage 1, reach-to-touch
    (thesis §4.1.1, §4.2.3).

    Each attempt (`attempt_touch`) perceives the target (V1), plans a reach (F2/F4 proposes
    a goal motor state), adds exploratory noise (annealed, `ExplorationParams`), moves the
    arm through F1 and the spinal PID, and, on a touch, learns: the VTA's dopamine for the
    touch score gates the three-factor outstar update of V1 -> F2/F4 toward the posture
    *at the touch*,

    .. math:: \\Delta W_{ji} = \\min(1, \\eta D a_i)\\,(p_j - W_{ji})

    (`neurocausal.plasticity.OutstarRule`), with :math:`D > 0` the dopamine, :math:`a_i`
    the V1 activity and :math:`p` the proprioceptive teaching pattern of the posture.

    Parameters
    ----------
    joint_limits : array_like, shape (2, 2)
        (shoulder, elbow) x (low, high), rad: the range the reach map spans.
    seed : int
        Root of the seed tree (`neurocausal.seeding.SeedTree`): the brain's realisation
        (``child("brain")``) and exploration (``rng("exploration")``).
    backend : {"spiking", "rate"}
        The realisation of the circuits: brian2 networks (the model) or the numpy rate twin
        sharing the same weights (the fast path).
    codegen : {"cython", "numpy"}
        brian2's code-generation target of the spiking realisation.
    brain_config : neurocausal.circuits.brain.BrainConfig, optional
        The areas' parameters; ``backend`` and ``codegen`` override its own.
    exploration : ExplorationParams, optional
    training : TouchTraining, optional

    Attributes
    ----------
    brain : neurocausal.circuits.brain.Brain
        V1, F2/F4, F1, VTA (and F5 once stage 2 adds it) with their realisations.
    seeds : SeedTree
    rng : numpy.random.Generator
        Exploration noise; its state is saved with the agent (`neurocausal.agentfile`).
    memory : ReplayBuffer
        The sliding window of the last touch experiences (thesis §4.1.1).
    touch_events, attempts, physics_errors : int
        Counters over the agent's life (a loaded agent continues them).
    reaches : list of (ndarray, ndarray)
        (retinal centroid, posture) of every learned touch: the motor repertoire that
        babbling starts from where F2/F4 is silent.
    history : dict or None
        Per-attempt training history (`neurocausal.training.train_touch`), saved with it.
    stages : list of str
        Stages trained so far ("touch", "grasp", ...).

    See Also
    --------
    neurocausal.training.train_touch : the training loop, with checkpoints.
    neurocausal.agentfile.save_agent, neurocausal.agentfile.load_agent : one-file agents.

    Examples
    --------
    >>> from neurocausal.worlds import World                    # doctest: +SKIP
    >>> world = World(objects=("tube",))                        # doctest: +SKIP
    >>> agent = Agent(world.geometry.limits, seed=0, backend="rate")  # doctest: +SKIP
    >>> world.reset(seed=0); ep = agent.attempt_touch(world, "tube")   # doctest: +SKIP
    >>> ep.outcome                                              # doctest: +SKIP
    'NONE'
    """
    _state = ("brain", "rng", "touch_events", "attempts", "physics_errors", "memory", "reaches", "history", "world_config",
              "stages")   # persisted by neurocausal.agentfile (format 1 names)

    def __init__(self, joint_limits, seed: int = 0, backend: str = "spiking", codegen: str = "cython",
                 brain_config=None, exploration: ExplorationParams | None = None,
                 training: TouchTraining | None = None):
        from neurocausal.circuits.brain import Brain, BrainConfig

        self.seeds = SeedTree(seed)
        cfg = brain_config or BrainConfig()
        if brain_config is None or backend != cfg.backend or codegen != cfg.codegen:
            from dataclasses import replace

            cfg = replace(cfg, backend=backend, codegen=codegen)
        self.brain = Brain(joint_limits, cfg, self.seeds.child("brain"))
        self.exploration = exploration or ExplorationParams()
        self.training = training or TouchTraining()
        self.rng = self.seeds.rng("exploration")
        self.memory = ReplayBuffer(self.training.window)
        self.touch_events = 0
        self.attempts = 0
        self.physics_errors = 0
        self.reaches: list = []  # (retinal centroid, posture) of every learned touch
        self.history = None   # training history kept with a saved agent (neurocausal.agentfile)
        self.stages: list = []  # stages trained so far ("touch", "grasp", ...)
        # The world-file dict of the world it is trained in (None: the default world); a
        # record for files and for building its training and test worlds, never a sense.
        self.world_config: dict | None = None

    # -- perception and planning -------------------------------------------------------------
    def perceive(self, senses, target: str) -> tuple[np.ndarray, np.ndarray, dict]:
        """Look at ``target``: the visual routine's percept and its V1 code (thesis §4.2.2).

        Parameters
        ----------
        senses : neurocausal.senses.Senses
            Anything with ``percept(target)`` (centroid in retinal coordinates in [-1, 1],
            area, elongation, orientation): the agent's senses, or a world.
        target : str
            The object's name in the world.

        Returns
        -------
        centroid : ndarray, shape (2,)
            Retinal centroid (NaN when out of view).
        v1 : ndarray
            V1's population activity for it (Gaussian receptive fields on a grid).
        features : dict
            ``centroid``, ``area``, ``elongation``, ``orientation``, ``skew``, ``skew_across``,
            ``dispersion`` (JSON-able; cIPS's
            input).
        """
        p = senses.percept(target)
        feats = {"centroid": np.asarray(p.centroid).tolist(), "area": p.area,
                 "elongation": p.elongation, "orientation": p.orientation, "skew": getattr(p, "skew", 0.0),
                 "skew_across": getattr(p, "skew_across", 0.0), "dispersion": getattr(p, "dispersion", 0.0)}
        return np.asarray(p.centroid, dtype=float), self.brain.v1.encode(p.centroid), feats

    def confidence(self, v1) -> float:
        """How much F2/F4 knows here: its peak drive per unit of V1 input, in [0, 1]
        (outstar weights are at most 1)."""
        _, drive = self.brain.f2f4.map.drive(v1)
        s = float(np.sum(v1))
        return float(np.clip(drive / s, 0.0, 1.0)) if s > 0 else 0.0

    def plan_reach(self, v1, realisation=None):
        """F2/F4's proposal for a V1 activity: the goal motor state (WTA-local readout).

        Parameters
        ----------
        v1 : ndarray
            V1 activity (`perceive`).
        realisation : optional
            A realisation of F2/F4 to run (default the brain's own: spiking or rate).

        Returns
        -------
        neurocausal.circuits.premotor.ReachProposal
            ``goal`` (rad, (2,), NaN when the map is silent), the F2/F4 activity and its
            peak drive.
        """
        real = realisation or self.brain.realisation["F2/F4"]
        return self.brain.f2f4.propose(v1, real, rng=self.rng)

    # -- one attempt (the trial's hooks, `neurocausal.trial.run_trial`) ----------------------
    stage = "touch"

    def attempt_touch(self, world, target: str, *, learn: bool = True, explore: bool = True,
                      stage: str = "touch") -> Episode:
        """One reach-to-touch attempt on a freshly reset world (thesis §4.2.3).

        Parameters
        ----------
        world : World
            Reset by the caller (its seed fixes the placement).
        target : str
            The object to touch.
        learn : bool
            Learn from a touch (dopamine-gated outstar update, critic, replay window).
        explore : bool
            Add exploratory noise to the goal (test trials: False).
        stage : str
            Label of the episode ("touch", "test", ...).

        Returns
        -------
        neurocausal.episode.Episode
            Phases (perceive, plan_reach, move, touch, dopamine, learn), the goal, the
            executed setpoint, trajectory, events, ``outcome`` ("TOUCH", "NONE",
            "PHYSICS_ERROR"), ``success``, ``reward`` (the touch score) and
            ``miss_distance`` (m, the hand's closest approach in a miss).
        """
        from .trial import run_trial

        return run_trial(world, self, target, learn=learn, explore=explore, stage=stage)

    def plan(self, senses, ep: Episode, *, explore: bool = True, learn: bool = True):
        """Perceive the target, let F2/F4 propose a goal, add exploratory noise; the plan is a
        `neurocausal.movement.Reach` through F1."""
        from .movement import Reach
        from .trial import Plan

        t_plan = -self.brain.realisation["F2/F4"].window if self.brain.backend == "spiking" else 0.0
        ep.attempt, ep.plan = self.attempts, "touch"
        centroid, v1, feats = self.perceive(senses, ep.object_name)
        ep.percept = feats
        ep.add_phase("perceive", "V1", t_plan, t_plan, centroid=feats["centroid"])
        conf = self.confidence(v1)
        babble = explore and self.attempts < self.training.babble
        if conf >= self.exploration.silent_confidence and not babble:
            prop = self.plan_reach(v1)
        else:
            # Too little learned drive for F2/F4 to respond (the spiking map emits no spike
            # there): skip its planning window.
            from neurocausal.circuits.premotor import ReachProposal

            prop = ReachProposal(np.full(2, np.nan), np.zeros(self.brain.f2f4.code.n), 0.0)
        ep.goal = prop.goal
        ep.add_phase("plan_reach", "F2/F4", t_plan, 0.0, goal=np.nan_to_num(prop.goal).tolist(),
                     confidence=conf, silent=bool(np.isnan(prop.goal).any()))
        if babble:
            goal, noise = uniform_goal(self.brain.joint_limits, self.rng), np.zeros(2)   # body babbling
        else:
            goal, noise = self._explore(senses, prop, v1, centroid, conf, explore)
        ep.exploration = noise
        setpoint = self.brain.f1.start(goal)
        ep.executed_goal = setpoint
        self.attempts += learn
        return Plan(Reach(setpoint, ep.object_name, self.training.move, track_closest=not learn,
                          watch_hand=self.training.watch_hand if learn else 0),
                    {"v1": v1, "centroid": centroid, "babble": babble})

    def _explore(self, senses, prop, v1, centroid, conf: float, explore: bool):
        """The goal to execute and the exploratory noise added to F2/F4's proposal."""
        if bool(np.isnan(prop.goal).any()):
            if not explore:
                return senses.joint_angles(), np.zeros(2)   # nothing to reach with: stay put
            # Babble around the posture that touched the nearest place seen so far (a rate
            # map would hallucinate that bump out of its receptive fields' far tails; a
            # spiking map is silent), or uniformly before any touch.
            if self.reaches:
                cs = np.array([c for c, _ in self.reaches])
                base = self.reaches[int(np.argmin(np.linalg.norm(cs - centroid, axis=1)))][1]
                noise = self.exploration.sigma_max * self.rng.standard_normal(2)
                return base + noise, noise
            return uniform_goal(self.brain.joint_limits, self.rng), np.zeros(2)
        expected = self.brain.vta.expectation(v1)
        sigma = self.exploration.sigma(conf, self.touch_events, expected) if explore else 0.0
        noise = sigma * self.rng.standard_normal(2)
        return prop.goal + noise, noise

    def assess(self, ep: Episode, plan, result, senses) -> None:
        """A touch is the success; its reward is the touch score (thesis §4.2.3). A miss
        records the hand's closest approach (table 4.1)."""
        mv = result.movement
        ep.success = mv.touched
        ep.miss_distance = 0.0 if mv.touched else result.extra.get("miss_distance", float("nan"))
        if mv.touched:
            ep.add_phase("touch", "hand", mv.touch_time, mv.touch_time, score=mv.touch_score, part=mv.touch_part)
        ep.reward = mv.touch_score if mv.touched else 0.0

    def learn(self, ep: Episode, plan, result, senses) -> None:
        """Stage 1's learning from one attempt (`_learn_touch`); nothing without a movement."""
        if result is None:
            return
        mv = result.movement
        if "seen_q" in mv.trajectory:
            # every reach, touch or not, shows the eye where the hand goes (the body schema)
            self.brain.body_schema.observe(mv.trajectory["seen_q"], mv.trajectory["seen_hand"])
        if not plan.memo.get("babble"):
            self._learn_touch(senses, ep, plan.memo["v1"], plan.memo["centroid"], mv, result.t_end)

    def finish(self, ep: Episode, plan) -> None:
        """Nothing is added to a touch episode."""

    def _learn_touch(self, senses, ep: Episode, v1, centroid, mv, t_end: float) -> None:
        brain, tr = self.brain, self.training
        # R-STDP in the spiking network (ReachMapParams.learning_rule "r-stdp"): the plan
        # window's eligibility decays over the movement (the map is not run meanwhile); a
        # touch opens a reward window at the touch (`ReachMap.learn_pattern`)
        real = brain.realisation.get("F2/F4")
        in_spikes = getattr(real, "plasticity", None) is not None
        if in_spikes:
            real.elapse(float(np.nan_to_num(mv.touch_time)) if mv.touched else t_end)
        seen = np.asarray(senses.percept(ep.object_name).centroid, dtype=float) if mv.touched else None
        # a knock: the object seen when planning is now far from there, or out of view (carried
        # out of the eye's field: it cannot be where it was, or the eye would see it)
        shift = float(np.linalg.norm(seen - centroid)) if mv.touched else 0.0
        knock = (mv.touched and tr.max_displacement is not None and np.all(np.isfinite(centroid))
                 and not shift <= tr.max_displacement)
        if knock:
            ep.add_phase("knock", "V1", mv.touch_time, t_end, displacement=shift if np.isfinite(shift) else None)
        if mv.touched and mv.touch_score > tr.min_score and not knock:
            self.touch_events += 1
            # Associate what the eye sees *at the touch*: a sweeping arm may have pushed the
            # object a little since the plan was made, and the posture belongs to where it is now.
            if np.all(np.isfinite(seen)):      # (out of view, with no check: the planning percept)
                centroid, v1 = seen, brain.v1.encode(seen)
            da, expected = brain.vta.respond(mv.touch_score, v1)
            ep.dopamine, ep.expectation = da, expected
            ep.add_phase("dopamine", "VTA", mv.touch_time, mv.touch_time, dopamine=da, expectation=expected)
            if da > 0 or brain.vta.params.mode == "signed":
                brain.f2f4.learn(v1, mv.q_touch, da, real)
                ep.learned = da != 0
            # pre = V1 context, post = the proprioceptive teaching pattern of the touch posture
            self.reaches.append((np.asarray(centroid, dtype=float), mv.q_touch.copy()))
            self.memory.add(Experience(v1, brain.f2f4.target_pattern(mv.q_touch), mv.touch_score,
                                       info={"q": mv.q_touch.copy(), "centroid": centroid}))
            ep.add_phase("learn", "F2/F4", t_end, t_end, dopamine=da)
            if tr.replay:
                # New data: one epoch over the window before the next attempt (§4.2.3).
                self.replay()
        elif brain.vta.params.mode == "positive":
            # No reward: no dopamine (blocking), but the critic learns that reaches here
            # fail, which keeps exploration up where the map's reaches do not work.
            brain.vta.respond(0.0, v1)
        elif brain.vta.params.mode == "signed":
            # A predicted touch that failed: a dip, weakening the association with the goal tried.
            da, expected = brain.vta.respond(0.0, v1)
            ep.dopamine, ep.expectation = da, expected
            ep.add_phase("dopamine", "VTA", t_end, t_end, dopamine=da, expectation=expected)
            if da < 0 and ep.executed_goal is not None:
                brain.f2f4.learn(v1, ep.executed_goal, da, real)
                ep.learned = True

    def replay(self) -> None:
        """One epoch over the sliding window (thesis §4.1.1), each experience's dopamine
        recomputed against the current expectation: data below expectation stops being
        learned (the blocking of §4.1.2)."""
        vta, f2f4 = self.brain.vta, self.brain.f2f4
        for exp in self.memory:
            da = vta.error(exp.score, exp.pre)
            if da > 0:
                f2f4.learn_pattern(exp.pre, exp.post, da, self.brain.realisation.get("F2/F4"))

