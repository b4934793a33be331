"""Who performs an action while the agent's circuits observe it (issue 7; thesis ch. 6, §7.4).

The syntax and predictions studies need episodes of every kind (touch, grasp, squash, bend,
a failed squash, an effect seen without acting) with the activity of the areas that realise
them. Two executors:

- the trained causative agent (`neurocausal.causative.CausativeLearner`, stage 3:
  `train_causative_agent`, `execute_trained`): dlPFC selects the plan, F2/F4, F5 and the
  causative map drive F1, its recognition pathway observes;
- the *scripted* executor of `neurocausal.worlds.plans` (analytic IK plus waypoints,
  `execute`), which gives every kind of episode on demand (a failed squash, bend up and
  down); the agent's own circuits run on what happens:

- V1 encodes the attended object's retinal centroid; F2/F4 (the stage-1 reach map the agent
  learned by babbling) runs its planning window on it, through the spiking realisation when
  asked (its spikes are recorded) -- the agent's own goal for that object;
- F1's setpoint is what the executor sent to the spinal PID, step by step (a rate-level
  signal of the world's controller: the scripted executor, not a learned circuit, chose it);
- the recognition pathway (`neurocausal.circuits.recognition`: STS -> PF -> F5 mirror)
  observes the world's events with attention on the acted-on object, and its attention gate
  and the VTA's prediction error give the reward the causative stage would learn from.

Every rate here is produced by a circuit; the executor is recorded in each `Trial`.
``touch`` can also be performed by the agent itself (`agent_touch`: its learned reach).
"""
from __future__ import annotations

import importlib.util
from dataclasses import dataclass, field

import numpy as np

from neurocausal.episode import Episode
from neurocausal.errors import ParameterError
from neurocausal.reward import RewardPredictionError
from neurocausal.seeding import SeedTree
from neurocausal.worlds import World
from neurocausal.worlds import plans as _plans

OBJECTS = ("tube", "squashable", "lever")
# scripted plan -> (verb held as the plan, object acted on)
ACTIONS = {"touch": ("touch", "tube"), "grasp": ("grasp", "tube"), "squash": ("squash", "squashable"),
           "bend_down": ("bend", "lever"), "bend_up": ("bend", "lever"),
           # a squash plan carried out with too little force: the hand presses the top plate
           # (the touch plan's light press) and the plates stay apart -- a failed squash
           "failed_squash": ("squash", "squashable")}
PLANNING_WINDOW = 0.2   # s before movement onset (the F2/F4 window, SpikingMap.window)


def add_agent_option(ap, help: str) -> None:
    """The ``--agent {auto,scripted,trained}`` option of the studies that run these
    executors (``studies/syntax_mapping.py``, ``studies/predictions.py``)."""
    ap.add_argument("--agent", choices=("auto", "scripted", "trained"), default="auto", help=help)


def resolve_executor(choice: str) -> str:
    """The executor ``--agent choice`` asks for: ``"trained"`` (refused when
    `neurocausal.causative` is not available) or ``"scripted"``; ``"auto"`` is the trained
    agent when it is available."""
    if choice == "trained":
        if not trained_supported():
            raise ParameterError("--agent", choice, "'scripted' (neurocausal.causative is not installed yet)")
        return "trained"
    if choice == "auto" and trained_supported():
        return "trained"
    return "scripted"


def recognition_available() -> bool:
    return importlib.util.find_spec("neurocausal.circuits.recognition") is not None


def causative_available() -> bool:
    return importlib.util.find_spec("neurocausal.causative") is not None


def make_world() -> World:
    return World(objects=OBJECTS)


def train_observer(seed: int, touches: int, codegen: str = "cython"):
    """A stage-1 agent (reach-to-touch by babbling on the tube, rate twin, thesis §4.2): the
    F2/F4 map whose goal for each object is probed. Returned on the rate backend."""
    from neurocausal.training import make_touch_agent, touch_world, train_touch

    world = touch_world("tube")
    agent = make_touch_agent(seed, "rate", codegen, joint_limits=world.geometry.limits)
    train_touch(agent, touch_events=touches, seed=seed, world=world)
    return agent


def make_recognition(seeds: SeedTree, backend: str, codegen: str = "cython"):
    """The STS -> PF -> F5m pathway (helper 6a's `ActionRecognition`) and its attention gate."""
    from neurocausal.circuits.recognition import ActionRecognition, AttentionGate, RecognitionParams

    kw = {}
    try:
        rec = ActionRecognition(object_names=OBJECTS, params=RecognitionParams(), backend=backend,
                                seeds=seeds.child("recognition"), **({"codegen": codegen} if backend == "spiking" else {}))
    except TypeError:
        rec = ActionRecognition(object_names=OBJECTS, params=RecognitionParams(), backend=backend,
                                seeds=seeds.child("recognition"), **kw)
    return rec, AttentionGate(enabled=True)


@dataclass
class Trial:
    """One executed (or observed) episode and the activity recorded while it ran.

    episode : Episode (phases of V1, F2/F4, F1, hand, STS/PF/F5m, VTA; the world's events)
    recognition : the `Recognition` of the pathway (rates, spikes, reports)
    f2f4 : the recorded F2/F4 planning run (``{"inp", "out", "inh", "duration"}``) or None
    setpoint : {"t", "q"}: F1's setpoint per control step (rad), the hand path ``"hand"``
    executor : "scripted", "agent" (its learned reach) or "trained" (the causative agent)
    """

    plan: str
    verb: str
    target: str
    episode: Episode
    recognition: object = None
    f2f4: dict | None = None
    f2f4_goal: np.ndarray | None = None
    f2f4_activity: np.ndarray | None = None   # spike counts (spiking) or rates (rate) of the window
    setpoint: dict = field(default_factory=dict)
    executor: str = "scripted"
    effect: bool = False
    reward: float = 0.0
    dopamine: float = 0.0

    def summary(self) -> dict:
        ep = self.episode
        return {"plan": self.plan, "verb": self.verb, "target": self.target, "executor": self.executor,
                "outcome": ep.outcome, "success": bool(ep.success), "effect": bool(self.effect),
                "reward": float(self.reward), "dopamine": float(self.dopamine),
                "placement": [float(v) for v in ep.placement],
                "events": [{k: (round(float(v), 4) if isinstance(v, (float, np.floating)) else v)
                            for k, v in e.items() if k != "q"} for e in ep.events]}


class _Recorder:
    """Logs F1's setpoint (the world's goal), the joint angles and the hand after every control
    step while a plan runs: the world's ``step`` is wrapped on the instance for the duration
    (so the steps of `World.run` and `World.lift_test` are logged too), then restored."""

    def __init__(self, world):
        self.world = world
        self.log = {"t": [], "q": [], "setpoint": [], "hand": []}

    def __enter__(self):
        w, lg = self.world, self.log
        cls_step = type(w).step

        def step():
            obs = cls_step(w)
            lg["t"].append(w.time)
            lg["setpoint"].append(np.array(w.goal, dtype=float))
            lg["q"].append(w.joint_angles())
            lg["hand"].append(np.asarray(w.hand_pose(), dtype=float)[:2])
            return obs

        w.step = step
        return self

    def __exit__(self, *exc):
        del self.world.step
        return False

    def arrays(self) -> dict:
        lg = self.log
        return {"t": np.asarray(lg["t"], float), "q": np.asarray(lg["q"], float).reshape(-1, 2),
                "setpoint": np.asarray(lg["setpoint"], float).reshape(-1, 2),
                "hand": np.asarray(lg["hand"], float).reshape(-1, 2)}


def _perceive_and_plan(agent, world, target: str, ep: Episode, spiking: bool) -> tuple:
    """V1 and the F2/F4 planning window on the attended object (the agent's own goal)."""
    centroid, v1, feats = agent.perceive(world, target)
    ep.percept = feats
    ep.add_phase("perceive", "V1", -PLANNING_WINDOW, -PLANNING_WINDOW, centroid=feats["centroid"])
    brain = agent.brain
    conf = agent.confidence(v1)
    rec = None
    goal = np.full(2, np.nan)
    activity = np.zeros(brain.f2f4.code.n)
    if conf >= agent.exploration.silent_confidence:
        real = brain.realisation["F2/F4"]
        if spiking:
            with getattr(real, "shared", real).recording() as recs:
                prop = agent.plan_reach(v1, realisation=real)
            rec = recs[-1] if recs else None
        else:
            prop = agent.plan_reach(v1, realisation=brain.rate_twin("F2/F4"))
        goal, activity = prop.goal, np.asarray(prop.activity, dtype=float)
    ep.goal = goal
    ep.add_phase("plan_reach", "F2/F4", -PLANNING_WINDOW, 0.0, goal=np.nan_to_num(goal).tolist(), confidence=conf,
                 silent=bool(np.isnan(goal).any()), used_by_executor=False)
    return rec, goal, activity


def _observe(trial: Trial, rec, gate, rpe: RewardPredictionError, t_end: float, dopamine_phase: bool = True) -> None:
    """Run the recognition pathway on the episode's events, attention on the target; add its
    phases, and the gated reward's dopamine at the first attended report."""
    ep = trial.episode
    r = rec.observe(ep.events, attended=trial.target, t_end=t_end, gate=True, attend_at=ep.percept.get("centroid"))
    trial.recognition = r
    for name, area, t0, t1, detail in r.phases():
        ep.add_phase(name, area, t0, t1, **(detail or {}))
    effect = trial.verb if trial.verb in ("squash", "bend") else None
    reward = float(gate.reward(r, effect=effect))
    trial.reward = reward
    trial.dopamine = float(rpe(reward, 0.0))
    att = r.recognised(object=trial.target, attended_only=True)
    if reward > 0 and att and dopamine_phase:
        t = min(float(x["onset"]) for x in att if effect is None or x["kind"] == effect) if effect else \
            min(float(x["onset"]) for x in att)
        ep.add_phase("dopamine", "VTA", t, t, dopamine=trial.dopamine, expectation=0.0, reward=reward)


def _events_since(world, n0: int) -> list:
    out = []
    for e in world.events[n0:]:
        d = dict(e.__dict__)
        d["q"] = None if d.get("q") is None else [float(v) for v in d["q"]]
        out.append(d)
    return out


def _hand_outcome(trial: Trial, log: dict, plan_outcome: str | None) -> None:
    """The hand's phases (touch, grasp, lift on the target), the outcome and the effect of
    a recorded episode."""
    ep = trial.episode
    trial.setpoint = log
    on = [e for e in ep.events if e["object"] == trial.target]
    hand = [e for e in on if e["kind"] == "touch" and e["part"] != "arm"]
    if hand:
        ep.add_phase("touch", "hand", hand[0]["time"], hand[0]["time"], part=hand[0]["part"], score=hand[0]["value"])
    for e in on:
        if e["kind"] in ("grasp", "lift"):
            ep.add_phase(e["kind"], "hand", e["time"], e["time"], value=e["value"])
    kinds = {e["kind"] for e in on}
    if trial.verb in ("squash", "bend"):
        trial.effect = trial.verb in kinds
        ep.outcome = trial.verb.upper() if trial.effect else ("TOUCH" if hand else "NONE")
    elif trial.verb == "grasp":
        trial.effect = "grasp" in kinds
        ep.outcome = plan_outcome or ("UNSTABLE_GRASP" if trial.effect else "NONE")
    else:
        trial.effect = bool(hand)
        ep.outcome = "TOUCH" if hand else "NONE"
    ep.success = trial.effect


@dataclass
class ScriptedMovement:
    """The scripted controller of `neurocausal.worlds.plans` (analytic IK and waypoints)
    carrying out ``plan``, its setpoint, joint angles and hand logged every control step."""

    plan: str
    target: str

    def run(self, world, external=None):
        from neurocausal.movement import MovementResult

        n0 = len(world.events)
        with _Recorder(world) as w:
            if self.plan == "failed_squash":
                res = _plans.touch(world, self.target, hold=0.6)
            else:
                res = _plans.run_plan(world, self.plan, self.target)
        log = w.arrays()
        t_end = float(log["t"][-1]) if len(log["t"]) else 0.0
        return MovementResult(0, t_end, {"executor": "scripted", "plan": self.plan}, _events_since(world, n0),
                              trajectory={"t": log["t"], "q": log["q"], "hand": log["hand"]},
                              extra={"log": log, "outcome": res.outcome.name})


class ScriptedExecutor:
    """The trial's learner for a scripted execution (`neurocausal.trial.run_trial`): the
    plan is the scripted controller's (`ScriptedMovement`); the agent's V1 and F2/F4 plan
    on the attended object (its own goal, not used), and its recognition pathway observes
    what happened. Nothing is learned."""

    stage = "scripted"

    def __init__(self, plan: str, agent, rec, gate, *, attempt: int, spiking: bool, rpe, tail: float):
        self.plan_name, (self.verb, self.target) = plan, ACTIONS[plan]
        self.agent, self.brain, self.rec, self.gate = agent, agent.brain, rec, gate
        self.attempts, self.physics_errors = attempt, 0
        self.spiking, self.rpe, self.tail = spiking, rpe, tail
        self.trial = None

    def plan(self, senses, ep, *, explore=False, learn=False):
        from neurocausal.trial import Plan

        ep.plan, ep.backend = self.verb, "spiking" if self.spiking else "rate"
        self.trial = trial = Trial(self.plan_name, self.verb, self.target, ep, executor="scripted")
        trial.f2f4, trial.f2f4_goal, trial.f2f4_activity = _perceive_and_plan(self.agent, senses, self.target, ep,
                                                                              self.spiking)
        return Plan(ScriptedMovement(self.plan_name, self.target))

    def assess(self, ep, plan, result, senses) -> None:
        # the hand's phases are listed before the movement's, as the study records have them
        move = ep.timeline.pop()
        _hand_outcome(self.trial, result.extra["log"], result.extra["outcome"])
        ep.timeline.append(move)
        _observe(self.trial, self.rec, self.gate, self.rpe, result.t_end + self.tail)

    def learn(self, ep, plan, result, senses) -> None:
        """A scripted execution teaches nothing."""

    def finish(self, ep, plan) -> None:
        """Nothing is added."""


def execute(plan: str, world, agent, rec, gate, *, seed: int, attempt: int = 0, spiking: bool = False,
            rpe: RewardPredictionError | None = None, region: str = "full", tail: float = 0.3) -> Trial:
    """One scripted execution of ``plan`` (an `ACTIONS` key) on a world reset with ``seed``,
    observed by the agent's V1, F2/F4, F1 and recognition pathway (see the module notes).

    Movement onset is ``t = 0`` (the world's clock after the reset); the F2/F4 planning window
    lies before it (``-0.2 .. 0``), as in `Agent.attempt_touch`.
    """
    from neurocausal.trial import run_trial

    if plan not in ACTIONS:
        raise ParameterError("plan", plan, f"one of {tuple(ACTIONS)}")
    executor = ScriptedExecutor(plan, agent, rec, gate, attempt=attempt, spiking=spiking,
                                rpe=rpe or RewardPredictionError(), tail=tail)
    world.reset(seed=int(seed), options={"region": region})
    run_trial(world, executor, executor.target, learn=False, explore=False)
    return executor.trial


def agent_touch(world, agent, rec, gate, *, seed: int, attempt: int = 0, spiking: bool = False,
                rpe: RewardPredictionError | None = None, tail: float = 0.3) -> Trial:
    """The agent's own learned reach to the tube (stage 1, no exploration, no learning),
    observed by the recognition pathway: a touch -- or a miss -- performed by the model."""
    world.reset(seed=int(seed))
    brain = agent.brain
    real = brain.realisation["F2/F4"]
    real = getattr(real, "shared", real)            # a learner's view of a shared network (grasp.py)
    rec_f2 = None
    if spiking and brain.backend == "spiking":
        with real.recording() as recs:
            ep = agent.attempt_touch(world, "tube", learn=False, explore=False, stage="agent")
        rec_f2 = recs[-1] if recs else None
    else:
        ep = agent.attempt_touch(world, "tube", learn=False, explore=False, stage="agent")
    trial = Trial("touch", "touch", "tube", ep, f2f4=rec_f2, f2f4_goal=ep.goal, executor="agent")
    tr = ep.trajectory or {}
    if len(tr.get("t", [])):
        sp = np.tile(np.asarray(ep.executed_goal, float), (len(tr["t"]), 1))
        trial.setpoint = {"t": np.asarray(tr["t"]), "q": np.asarray(tr["q"]), "setpoint": sp,
                          "hand": np.asarray(tr["hand"])[:, :2]}
    trial.effect = bool(ep.success)
    t_end = max([p.t_end for p in ep.timeline] + [0.0])
    if ep.outcome != "PHYSICS_ERROR":
        _observe(trial, rec, gate, rpe or RewardPredictionError(), t_end + tail)
    return trial


def observe_only(world, agent, rec, gate, *, seed: int, target: str = "lever", impulse: float = 0.2,
                 at: float = 0.3, duration: float = 1.0, attempt: int = 0,
                 rpe: RewardPredictionError | None = None) -> Trial:
    """An effect seen without acting (thesis §2.3, §6.1.5): the agent attends to the lever and
    does not move; an external push (an impulse on the rod's end, N s) bends it. The agent's
    V1 perceives the lever; no reach, no F1 movement: the LF is the intransitive
    "the lever bent"."""
    world.reset(seed=int(seed))
    ep = Episode("observed", attempt, target, world.objects[target].kind, tuple(world.placements[target]),
                 plan="bend", backend="observed")
    centroid, v1, feats = agent.perceive(world, target)
    ep.percept = feats
    ep.add_phase("perceive", "V1", 0.0, 0.0, centroid=feats["centroid"])
    trial = Trial("observed", "bend", target, ep, executor="none (external push)")
    n0 = len(world.events)
    with _Recorder(world) as w:
        world.run(at)
        lev = world.objects[target]
        lev.rod.apply_impulse_at_local_point((0.0, -float(impulse)), (-lev.cfg.length, 0.0))
        world.run(duration)
    log = w.arrays()
    ep.events = _events_since(world, n0)
    trial.setpoint = log
    ep.trajectory = {"t": log["t"], "q": log["q"], "hand": log["hand"]}
    trial.effect = any(e["kind"] == "bend" and e["object"] == target for e in ep.events)
    ep.outcome = "BEND" if trial.effect else "NONE"
    ep.success = trial.effect
    t_end = float(log["t"][-1])
    _observe(trial, rec, gate, rpe or RewardPredictionError(), t_end)
    return trial


def trained_supported() -> bool:
    """Whether the trained causative agent (`neurocausal.causative`, stage 3) can drive the
    studies: its `CausativeLearner` and `train_causative` are importable."""
    if not causative_available():
        return False
    import neurocausal.causative as C

    return all(hasattr(C, n) for n in ("CausativeLearner", "train_causative", "CausativeParams"))


AFFORDED = {"tube": "grasp", "squashable": "squash", "lever": "bend"}


def train_causative_agent(seed: int, quick: bool = False, region: str = "restricted") -> tuple:
    """The trained agent of stage 3 (thesis ch. 5), built as ``studies/causative_actions.py``
    builds its main learner, on the rate realisation: reach-to-touch (200 touch events),
    reach-to-grasp on the tube (600 attempts in ``region``), then causative learning over
    tube, squashable and lever (1500 attempts in ``region``, positive-only dopamine, attention
    gate on). ``quick``: 40 / 60 / 90. Returns (learner, a record of its training)."""
    import time

    from neurocausal.causative import CausativeLearner, CausativeParams, train_causative
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import make_touch_agent, train_touch

    n1, n2, n3 = (40, 60, 90) if quick else (200, 600, 1500)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    agent = make_touch_agent(seed, "rate", "cython")
    train_touch(agent, touch_events=n1)
    gl = GraspLearner(agent)
    tube = World(objects=("tube",))
    s2 = seeds.child(f"grasp_{region}")
    for k in range(n2):
        _reset_in(tube, "tube", int(s2.int_seed(str(k))), region)
        gl.attempt_grasp(tube, "tube")
    learner = CausativeLearner(gl, OBJECTS, CausativeParams())
    worlds = {k: World(objects=(k,)) for k in OBJECTS}
    hist = train_causative(learner, worlds, seeds.child(f"stage3_{region}"), n3, region)
    tail = hist[-max(1, n3 // 5):]
    return learner, {"touch_events": agent.touch_events, "grasp_attempts": n2, "causative_attempts": n3,
                     "region": region, "final_afforded_success": float(np.mean([h["afforded"] for h in tail])),
                     "train_s": round(time.perf_counter() - t0, 1)}


def _reset_in(world, name: str, seed: int, region: str) -> None:
    """Reset with ``name`` sampled in ``region`` (the others anywhere, apart from it)."""
    rng = np.random.default_rng(seed)
    p = world.sample_placement(rng, region, world.objects[name].kind)
    world.reset(seed=seed, options={"placements": {name: tuple(p)}})


def execute_trained(learner, world, target: str, *, seed: int, attempt: int = 0, spiking: bool = False,
                    region: str = "restricted", plan: str | None = None, tail: float = 0.3) -> Trial:
    """One test attempt of the trained causative agent on ``target`` (no exploration, no
    learning): dlPFC selects the plan from the object's shape (``plan`` forces one), F2/F4,
    F5 and the causative map drive F1, and the learner's own recognition pathway observes the
    world's events with attention on the target. The pathway's phases are recorded once
    (its observation is redone here so that its rates and spikes are kept), F1's setpoint
    per control step, the F2/F4 planning window (spikes when ``spiking``)."""
    _reset_in(world, target, int(seed), region)
    brain = learner.brain
    rec_f2 = None
    with _Recorder(world) as w:
        if spiking and brain.backend == "spiking":
            real = brain.realisation["F2/F4"]
            real = getattr(real, "shared", real)        # a learner's view of a shared network (grasp.py)
            with real.recording() as recs:
                ep = learner.attempt(world, target, learn=False, explore=False, plan=plan, stage="test")
            rec_f2 = recs[0] if recs else None
        else:
            ep = learner.attempt(world, target, learn=False, explore=False, plan=plan, stage="test")
    log = w.arrays()
    verb = ep.plan
    trial = Trial(f"trained:{verb}", verb, target, ep, f2f4=rec_f2, f2f4_goal=ep.goal, setpoint=log,
                  executor="trained")
    if rec_f2 is not None:
        trial.f2f4_activity = np.bincount(np.asarray(rec_f2["out"]["i"], np.int64), minlength=brain.f2f4.code.n)
    elif ep.percept.get("centroid") is not None:
        v1 = brain.v1.encode(ep.percept["centroid"])
        trial.f2f4_activity = np.asarray(brain.rate_twin("F2/F4").run(v1), dtype=float)
    if ep.outcome == "PHYSICS_ERROR":
        return trial
    ep.events = [dict(e, q=None if e.get("q") is None else [float(v) for v in e["q"]]) for e in ep.events]
    # the learner's own recognition phases (causative plans) are replaced by this observation's
    ep.timeline = [p for p in ep.timeline if p.name not in ("recognise", "attention_gate")]
    on = [e for e in ep.events if e["object"] == target]
    kinds = {e["kind"] for e in on}
    hand = [e for e in on if e["kind"] == "touch" and e["part"] != "arm"]
    if hand and not ep.phases(name="touch"):
        ep.add_phase("touch", "hand", hand[0]["time"], hand[0]["time"], part=hand[0]["part"], score=hand[0]["value"])
    trial.effect = (verb in kinds) if verb in ("squash", "bend", "grasp") else bool(hand)
    t_end = max([p.t_end for p in ep.timeline] + [float(log["t"][-1]) if len(log["t"]) else 0.0])
    _observe(trial, learner.recognition, learner.gate, RewardPredictionError(), t_end + tail,
             dopamine_phase=not ep.phases(area="VTA"))
    return trial


def source_state() -> dict:
    """The git commit of the source tree that made a result and the files modified in it
    (the working tree is shared while studies run); empty when git is not available."""
    import pathlib
    import subprocess

    root = pathlib.Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.splitlines()
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"commit": commit, "modified": [line[3:] for line in dirty if line.strip()]}
