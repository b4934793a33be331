"""Training and testing loops of reach-to-touch (thesis §4.2) and reach-to-grasp (§4.3),
with checkpoints that resume after an interruption.

`train_touch` is the loop of ``studies/reach_to_touch.py`` (``run``): attempt ``k`` of an
agent (``k = agent.attempts``) runs on a world reset with the seed
``SeedTree(seed).child("train_world").int_seed(str(k))``, until the agent has counted
``touch_events`` touches. The world seed depends only on the attempt index, so a run that
continues from a saved agent or a checkpoint sees the same worlds as one that never stopped.
`train_grasp` does the same for stage 2 (the random regime of table 4.2), attempt ``k`` of a
`neurocausal.grasp.GraspLearner` on ``SeedTree(seed).child("train_random").int_seed(str(k))``.
A checkpoint is a saved agent or learner (`neurocausal.agentfile`), generators and counters
included, so a resumed run ends with the weights of an uninterrupted one, bit for bit.

The core knows no pymunk: a world is passed in, or the stage-1 world (a tube) is built
lazily from `neurocausal.worlds` when none is given.
"""
from __future__ import annotations

import pathlib
import time

from .errors import ParameterError, check_int
from .progress import progress_bar  # noqa: F401  (the loops' display)
from .evaluation import evaluate_effects, evaluate_grasp, evaluate_touch, sample_placements  # noqa: F401
from .seeding import SeedTree

__all__ = ["make_touch_agent", "touch_world", "train_touch", "evaluate_touch", "sample_placements",
           "train_grasp", "evaluate_grasp", "train_causative_stage", "evaluate_effects", "progress_bar",
           "OBJECT_KINDS", "EFFECT_OBJECTS"]

OBJECT_KINDS = ("tube", "squashable", "lever")
HISTORY_KEYS = ("attempt", "touched", "score", "touch_events", "outcome")
GRASP_HISTORY_KEYS = ("attempt", "outcome", "reward", "stable_grasps")
CAUSATIVE_HISTORY_KEYS = ("attempt", "kind", "plan", "outcome", "success", "afforded", "reward")
# the object of each effect task (thesis table 5.1)
EFFECT_OBJECTS = {"squash": "squashable", "bend": "lever", "grasp": "tube"}


def touch_world(kind: str = "tube", config=None):
    """A world with one object of ``kind`` (imports the physics on first use).

    ``config`` is a `WorldConfig`, or the world-file dict an agent records
    (``agent.world_config``, `neurocausal.worlds.worldfile`); default the default world."""
    from neurocausal.worlds import World

    return World(objects=(kind,), config=world_config(config))


def world_config(config=None):
    """A `WorldConfig` from a `WorldConfig`, a world-file dict or None (the default)."""
    from neurocausal.worlds import WorldConfig
    from neurocausal.worlds.worldfile import world_from_dict

    if config is None or isinstance(config, WorldConfig):
        return config if config is not None else WorldConfig()
    return world_from_dict(config, where="agent.world_config")


def world_of(learner) -> dict | None:
    """The world-file dict a learner (or agent) was trained in (None: the default world)."""
    return getattr(getattr(learner, "agent", learner), "world_config", None)


def make_touch_agent(seed: int = 0, backend: str = "spiking", codegen: str = "cython", *, joint_limits=None,
                     training: str = "online", window: int = 50, rpe: str = "positive",
                     annealing: str = "confidence", world=None, learning_rule: str = "rate-outstar"):
    """A fresh stage-1 agent with the options of ``studies/reach_to_touch.py``.

    Parameters
    ----------
    seed : int
        Root of the agent's seed tree.
    backend : "spiking" | "rate"
    codegen : "cython" | "numpy"
    joint_limits : (2, 2) rad, optional
        Default: the stage-1 world's arm.
    training : "online" | "replay"
        Learn once from each touch (default) or replay the sliding window (thesis §4.1.1).
    window : int
        Replay window, experiences.
    rpe : "positive" | "signed"
        Dopamine error (positive-only is the thesis's blocking, §4.1.2).
    annealing : "confidence" | "global"
        How exploration noise shrinks (`neurocausal.agent.ExplorationParams`).
    world : WorldConfig or world-file dict, optional
        The world it lives in (recorded as ``agent.world_config``; its arm's joint limits
        are the default ``joint_limits``). Default the default world.
    learning_rule : "rate-outstar" | "r-stdp"
        How V1 -> F2/F4 learns (`neurocausal.circuits.premotor.ReachMapParams`): R-STDP runs
        in the spiking network with the spiking backend, as its mean field with the rate one.
    """
    from dataclasses import replace

    from .agent import Agent, ExplorationParams, TouchTraining
    from neurocausal.circuits.brain import BrainConfig
    from neurocausal.circuits.dopamine import VTAParams

    if training not in ("online", "replay"):
        raise ParameterError("training", training, "'online' or 'replay'")
    cfg = world_config(world)
    if joint_limits is None:
        joint_limits = cfg.arm.geometry.limits
    bc = BrainConfig()
    bc = replace(bc, vta=VTAParams(mode=rpe), reach=replace(bc.reach, learning_rule=learning_rule))
    agent = Agent(joint_limits, seed=seed, backend=backend, codegen=codegen, brain_config=bc,
                  exploration=ExplorationParams(annealing=annealing),
                  training=TouchTraining(replay=(training == "replay"), window=check_int("window", window, low=1)))
    if world is not None:
        from neurocausal.worlds.worldfile import world_to_dict

        agent.world_config = world_to_dict(cfg)
    return agent


def _begin_stage(learner, *, checkpoint, restore, history_keys, stage: str, earlier: tuple) -> int | None:
    """The preamble the training stages share: restore ``checkpoint`` into ``learner`` when it
    exists, make sure ``learner.history`` holds a list per key of ``history_keys``, and add
    ``stage`` to the agent's ``stages`` (``earlier`` when it had none). The agent is
    ``learner.agent`` for a stage-2/3 learner, ``learner`` itself for a stage-1 agent.

    Returns
    -------
    int or None
        The attempt the checkpoint resumed from, or None.
    """
    resumed_at = None
    if checkpoint is not None and pathlib.Path(checkpoint).exists():
        restore(learner, checkpoint)
        resumed_at = learner.attempts
    history = getattr(learner, "history", None)
    if not isinstance(history, dict) or set(history) != set(history_keys):
        history = {k: [] for k in history_keys}
    learner.history = history
    agent = getattr(learner, "agent", learner)
    stages = list(getattr(agent, "stages", None) or list(earlier))
    if stage not in stages:
        stages.append(stage)
    agent.stages = stages
    return resumed_at


def _run_stage(learner, step, done, *, bar, checkpoint, every: int, resumed_at) -> None:
    """The loop the training stages share: ``step(k)`` (``k = learner.attempts``) until
    ``done()``, the checkpoint rewritten every ``every`` attempts and at the end (unless it
    was just written or restored), the progress bar closed."""
    from .agentfile import save_agent

    last_saved = learner.attempts if resumed_at is not None else None
    while not done():
        step(learner.attempts)
        if checkpoint is not None and learner.attempts % every == 0:
            save_agent(learner, checkpoint)
            last_saved = learner.attempts
    bar.close()
    if checkpoint is not None and last_saved != learner.attempts:
        save_agent(learner, checkpoint)


def train_touch(agent, *, touch_events: int, seed: int | None = None, world=None, target: str = "tube",
                max_attempts: int | None = None, checkpoint=None, every: int = 100,
                progress: bool = False, on_touch=None) -> dict:
    """Motor babbling until the agent has ``touch_events`` touches (thesis §4.2.3).

    Parameters
    ----------
    agent : neurocausal.agent.Agent
        Trained in place. Its ``history`` (a dict of per-attempt lists: ``attempt``,
        ``touched``, ``score``, ``touch_events``, ``outcome``) is extended.
    touch_events : int
        The *total* number of touch events to reach (an agent that has them already does
        nothing), as in the study.
    seed : int, optional
        Root of the world seeds; default the agent's own seed (the study's choice).
    world : World, optional
        Default: a fresh world with one tube.
    target : str
        The object to touch.
    max_attempts : int, optional
        Stop after this many attempts in total; default ``max(20 * touch_events, 1000)``
        (the study: 4000 for 200; the first touches are rare, about 1 in 40 attempts).
    checkpoint : path, optional
        A checkpoint file. If it exists it must come from an agent with this configuration:
        its state is loaded into ``agent`` and training resumes from it. During training it
        is rewritten (atomically) every ``every`` attempts and at the end, so an
        interrupted run loses at most ``every`` attempts.
    every : int
        Checkpoint interval, attempts.
    progress : bool
        Show a progress bar (only when stderr is a terminal).
    on_touch : callable, optional
        ``on_touch(agent)`` after every attempt that added a touch event (the study records
        its learning curves there).

    Returns
    -------
    dict
        ``touch_events``, ``attempts``, ``physics_errors``, ``resumed_at`` (the attempt a
        checkpoint resumed from, or None), ``stopped`` ("touch_events" or "max_attempts"),
        ``elapsed_s``.
    """
    from .agentfile import restore_agent

    touch_events = check_int("touch_events", touch_events, low=1)
    every = check_int("every", every, low=1)
    max_attempts = max(20 * touch_events, 1000) if max_attempts is None else check_int("max_attempts", max_attempts, low=1)
    t0 = time.perf_counter()
    resumed_at = _begin_stage(agent, checkpoint=checkpoint, restore=restore_agent, history_keys=HISTORY_KEYS,
                              stage="touch", earlier=())
    history = agent.history
    if world is None:
        world = touch_world(config=world_of(agent))
    worlds = SeedTree(agent.seeds.seed if seed is None else seed).child("train_world")
    bar = progress_bar(touch_events, f"touch events (seed {agent.seeds.seed})", progress)
    bar.update(min(agent.touch_events, touch_events))

    def step(k):
        world.reset(seed=int(worlds.int_seed(str(k))))
        before = agent.touch_events
        ep = agent.attempt_touch(world, target)
        for key, value in (("attempt", k), ("touched", bool(ep.success)), ("score", float(ep.reward or 0.0)),
                           ("touch_events", agent.touch_events), ("outcome", ep.outcome)):
            history[key].append(value)
        bar.set_postfix_str(f"{agent.attempts} attempts")
        bar.update(agent.touch_events - before)
        if on_touch is not None and agent.touch_events > before:
            on_touch(agent)

    _run_stage(agent, step, lambda: agent.touch_events >= touch_events or agent.attempts >= max_attempts,
               bar=bar, checkpoint=checkpoint, every=every, resumed_at=resumed_at)
    return {"touch_events": agent.touch_events, "attempts": agent.attempts, "physics_errors": agent.physics_errors,
            "resumed_at": resumed_at,
            "stopped": "touch_events" if agent.touch_events >= touch_events else "max_attempts",
            "elapsed_s": round(time.perf_counter() - t0, 3)}


def train_grasp(learner, *, attempts: int, seed: int | None = None, world=None, target: str = "tube",
                checkpoint=None, every: int = 100, progress: bool = False) -> dict:
    """Stage 2, the random regime of table 4.2 (thesis §4.3.4, trial 1): grasp attempts at
    random placements until the learner has made ``attempts`` in total, with checkpoints.

    Attempt ``k`` (``k = learner.attempts``) runs on a world reset with the seed
    ``SeedTree(seed).child("train_random").int_seed(str(k))``: the worlds of
    `neurocausal.grasp.train_random` with that seed tree, so a fresh learner trained here
    learns what ``train_random`` teaches it, and a resumed run sees the worlds an
    uninterrupted one sees.

    Parameters
    ----------
    learner : neurocausal.grasp.GraspLearner
        Trained in place; its ``history`` (per-attempt lists ``attempt``, ``outcome``,
        ``reward``, ``stable_grasps``) is extended.
    attempts : int
        The total number of grasp attempts to reach.
    seed : int, optional
        Root of the world seeds; default the agent's own seed.
    world : World, optional
        Default: a fresh world with one tube.
    target : str
    checkpoint : path, optional
        A checkpoint file (`neurocausal.agentfile`, a saved learner). If it exists, it is
        restored into ``learner`` (same configuration required) and training resumes from
        it; it is rewritten atomically every ``every`` attempts and at the end.
    every : int
        Checkpoint interval, attempts.
    progress : bool
        A progress bar (only when stderr is a terminal).

    Returns
    -------
    dict
        ``attempts``, ``grasps``, ``stable_grasps``, ``physics_errors``, ``resumed_at``,
        ``elapsed_s``.
    """
    from .agentfile import restore_learner

    attempts = check_int("attempts", attempts, low=1)
    every = check_int("every", every, low=1)
    t0 = time.perf_counter()
    resumed_at = _begin_stage(learner, checkpoint=checkpoint, restore=restore_learner,
                              history_keys=GRASP_HISTORY_KEYS, stage="grasp", earlier=("touch",))
    history = learner.history
    agent = learner.agent
    if world is None:
        world = touch_world(target if target in OBJECT_KINDS else "tube", world_of(learner))
    worlds = SeedTree(agent.seeds.seed if seed is None else seed).child("train_random")
    bar = progress_bar(attempts, f"grasp attempts (seed {agent.seeds.seed})", progress)
    bar.update(min(learner.attempts, attempts))

    def step(k):
        world.reset(seed=int(worlds.int_seed(str(k))))
        ep = learner.attempt_grasp(world, target)
        for key, value in (("attempt", k), ("outcome", ep.outcome), ("reward", float(ep.reward or 0.0)),
                           ("stable_grasps", int(learner.stable_grasps))):
            history[key].append(value)
        bar.set_postfix_str(f"{learner.stable_grasps} stable grasps")
        bar.update(1)

    _run_stage(learner, step, lambda: learner.attempts >= attempts,
               bar=bar, checkpoint=checkpoint, every=every, resumed_at=resumed_at)
    return {"attempts": learner.attempts, "grasps": learner.grasps, "stable_grasps": learner.stable_grasps,
            "physics_errors": learner.physics_errors, "resumed_at": resumed_at,
            "elapsed_s": round(time.perf_counter() - t0, 3)}


def _causative_worlds(kinds, config=None):
    return {k: touch_world(k, config) for k in kinds}


def _reset_in_region(world, kind, seed: int, region: str, placement=None) -> None:
    """`neurocausal.causative`'s reset: the target sampled in ``region`` from
    ``default_rng(seed)`` (or at ``placement``), the world reset with ``seed``."""
    from .causative import _reset

    _reset(world, kind, seed, region, placement)


def train_causative_stage(learner, *, attempts: int, seed: int | None = None, region: str = "restricted",
                          worlds=None, checkpoint=None, every: int = 100, progress: bool = False) -> dict:
    """Stage 3 (thesis ch. 5, §5.1.6): attempts on objects of every kind until the learner
    has made ``attempts`` in total, with checkpoints.

    The loop of `neurocausal.causative.train_causative` with ``seeds =
    SeedTree(seed).child("train_causative")``: attempt ``k`` is on the kind drawn ``k``-th
    from ``seeds.rng("kinds")`` (uniform over the sorted kinds), in a world reset with
    ``seeds.int_seed(str(k))``, the target sampled in ``region``. A resumed run draws the
    kinds again up to its attempt, so it continues the stream an uninterrupted run sees.

    Parameters
    ----------
    learner : neurocausal.causative.CausativeLearner
        Trained in place; its ``history`` (per-attempt lists of `CAUSATIVE_HISTORY_KEYS`) is
        extended.
    attempts : int
        The total number of stage-3 attempts to reach.
    seed : int, optional
        Root of the world seeds; default the agent's own seed.
    region : {"restricted", "full"}
        Where targets are placed (the thesis trained in the restricted area, §5.1.6).
    worlds : dict, optional
        kind -> World holding that object (named after its kind); default one per kind of
        ``learner.object_names``.
    checkpoint : path, optional
        A checkpoint file (a saved causative learner), restored when it exists and
        rewritten atomically every ``every`` attempts and at the end.
    every : int
        Checkpoint interval, attempts.
    progress : bool

    Returns
    -------
    dict
        ``attempts``, ``afforded`` (successes of the object's afforded action in this
        run's history), ``physics_errors``, ``resumed_at``, ``elapsed_s``.
    """
    from .agentfile import restore_causative

    attempts = check_int("attempts", attempts, low=1)
    every = check_int("every", every, low=1)
    if region not in ("restricted", "full"):
        raise ParameterError("region", region, "'restricted' or 'full'")
    from .causative import AFFORDED

    t0 = time.perf_counter()
    resumed_at = _begin_stage(learner, checkpoint=checkpoint, restore=restore_causative,
                              history_keys=CAUSATIVE_HISTORY_KEYS, stage="causative", earlier=("touch", "grasp"))
    history = learner.history
    agent = learner.agent
    if worlds is None:
        worlds = _causative_worlds(getattr(learner, "object_names", OBJECT_KINDS), world_of(learner))
    kinds = sorted(worlds)
    seeds = SeedTree(agent.seeds.seed if seed is None else seed).child("train_causative")
    kind_rng = seeds.rng("kinds")
    for _ in range(learner.attempts):          # fast-forward the kind stream to this attempt
        kind_rng.integers(len(kinds))
    bar = progress_bar(attempts, f"causative attempts (seed {agent.seeds.seed})", progress)
    bar.update(min(learner.attempts, attempts))

    def step(k):
        kind = kinds[int(kind_rng.integers(len(kinds)))]
        world = worlds[kind]
        _reset_in_region(world, kind, int(seeds.int_seed(str(k))), region)
        ep = learner.attempt(world, kind)
        afforded = AFFORDED.get(world.objects[kind].kind)
        for key, value in (("attempt", k), ("kind", kind), ("plan", ep.plan), ("outcome", ep.outcome),
                           ("success", bool(ep.success)), ("afforded", bool(ep.success and ep.plan == afforded)),
                           ("reward", float(ep.reward or 0.0))):
            history[key].append(value)
        bar.set_postfix_str(f"{sum(history['afforded'])} afforded actions achieved")
        bar.update(1)

    _run_stage(learner, step, lambda: learner.attempts >= attempts,
               bar=bar, checkpoint=checkpoint, every=every, resumed_at=resumed_at)
    return {"attempts": learner.attempts, "afforded": int(sum(history["afforded"])),
            "physics_errors": learner.physics_errors, "resumed_at": resumed_at,
            "elapsed_s": round(time.perf_counter() - t0, 3)}
