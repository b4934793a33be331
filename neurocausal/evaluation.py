"""Test trials: no exploration, no learning, at given placements (thesis tables 4.1, 4.2, 5.1).

One loop (`evaluate`) for every stage: trial ``i`` resets its object's world with seed
``seed_base + i`` and the placement, and runs `neurocausal.trial.run_trial` with
``learn=False, explore=False``; a row per trial records what the study and the CLI report.
The stage wrappers (`evaluate_touch`, `evaluate_grasp`, `evaluate_effects`) take the
placements-file format (``{"object", "x", "y"}``, metres from the shoulder).
"""
from __future__ import annotations

import numpy as np

from .errors import check_int
from .seeding import SeedTree

__all__ = ["evaluate", "evaluate_touch", "evaluate_grasp", "evaluate_effects", "sample_placements"]


def _touch_row(ep, world, kind) -> dict:
    md = float(ep.miss_distance) if ep.miss_distance is not None else float("nan")
    return {"success": bool(ep.success), "miss_distance_m": md if np.isfinite(md) else None, "outcome": ep.outcome}


def _grasp_row(ep, world, kind) -> dict:
    return {"success": bool(ep.success), "outcome": ep.outcome,
            "components": ep.perturbations[0]["components"] if ep.perturbations else None}


def _effect_row(ep, world, kind) -> dict:
    from .causative import AFFORDED

    ok_plan = ep.plan == AFFORDED[world.objects[kind].kind]
    row = {"plan": ep.plan, "chosen_ok": bool(ok_plan), "success": bool(ok_plan and ep.success),
           "outcome": ep.outcome}
    if ep.perturbations:   # the plan run: F5's grasp components, or the causative waypoints and posture
        if "waypoint" in ep.perturbations[0]:
            row["waypoints"] = [q["components"] for q in ep.perturbations]
            row["posture"] = ep.perturbations[0]["posture"]
        else:
            row["components"] = ep.perturbations[0]["components"]
    return row


ROWS = {"touch": _touch_row, "grasp": _grasp_row, "causative": _effect_row}


def evaluate(learner, placements, *, seed_base: int = 10_000, worlds=None, forced: bool = False,
             progress: bool = False, desc: str = "test trials", **options) -> list:
    """Test trials of ``learner`` (an `Agent`, `GraspLearner` or `CausativeLearner`).

    Parameters
    ----------
    learner : Agent, GraspLearner or CausativeLearner
    placements : sequence of dict
        ``{"object", "x", "y"}``; the object is the target (and names its world).
    seed_base : int
        Trial ``i`` resets its world with seed ``seed_base + i``.
    worlds : dict, optional
        object -> World holding it (built per object kind when absent).
    forced : bool
        Stage 3: impose the object's afforded plan (the execution test) instead of letting
        dlPFC choose it from the shape.
    progress : bool
    **options
        Passed to the learner's plan (stage 2: ``perturb``, ``readout``).

    Returns
    -------
    list of dict
        Per placement: ``object``, ``x``, ``y`` and the stage's row: touch ``success``,
        ``miss_distance_m``, ``outcome``; grasp ``success`` (a stable grasp), ``outcome``,
        ``components``; causative ``plan``, ``chosen_ok``, ``success`` (the afforded
        effect with the afforded plan), ``outcome``.
    """
    from .trial import run_trial
    from .training import progress_bar, touch_world, world_of

    worlds = {} if worlds is None else worlds
    row = ROWS[learner.stage]
    out = []
    bar = progress_bar(len(placements), desc, progress)
    for i, p in enumerate(placements):
        kind, xy = p["object"], (float(p["x"]), float(p["y"]))
        if kind not in worlds:
            worlds[kind] = touch_world(kind, world_of(learner))   # the world it was trained in
        world = worlds[kind]
        world.reset(seed=seed_base + i, options={"placements": {kind: xy}})
        if forced:
            from .causative import AFFORDED

            options["plan"] = AFFORDED[world.objects[kind].kind]
        ep = run_trial(world, learner, kind, learn=False, explore=False, stage="test", **options)
        out.append({"object": kind, "x": xy[0], "y": xy[1], **row(ep, world, kind)})
        bar.update(1)
    bar.close()
    return out


def evaluate_touch(agent, placements, *, seed_base: int = 10_000, progress: bool = False) -> list:
    """Reach-to-touch test trials (thesis table 4.1): `evaluate` of a stage-1 `Agent`."""
    return evaluate(agent, placements, seed_base=seed_base, progress=progress)


def evaluate_grasp(learner, placements, *, seed_base: int = 10_000, progress: bool = False) -> list:
    """Stable-grasp test trials (thesis table 4.2): `evaluate` of a `GraspLearner`."""
    return evaluate(learner, placements, seed_base=seed_base, progress=progress, desc="grasp test trials")


def evaluate_effects(learner, placements, *, seed_base: int = 10_000, forced: bool = False,
                     progress: bool = False) -> list:
    """Stage-3 test trials (thesis table 5.1): `evaluate` of a `CausativeLearner`."""
    return evaluate(learner, placements, seed_base=seed_base, forced=forced, progress=progress)


def sample_placements(n: int, seed: int, region: str = "full", kind: str = "tube", world_config=None) -> list:
    """Random placements of an object: the study's test set for a seed.

    Parameters
    ----------
    n : int
        How many.
    seed : int
        Draws from ``SeedTree(seed).rng("test_placements")``: the test placements of
        ``studies/reach_to_touch.py`` for that seed.
    region : {"full", "restricted"}
        The workspace, or the restricted area of thesis §5.1.6.
    kind : {"tube", "squashable", "lever"}
    world_config : WorldConfig or world-file dict, optional
        Default the default world.

    Returns
    -------
    list of dict
        ``{"object", "x", "y"}``, metres from the shoulder (the placements-file format).
    """
    from .training import touch_world

    n = check_int("trials", n, low=1)
    world = touch_world(kind, world_config)
    rng = SeedTree(seed).rng("test_placements")
    return [{"object": kind, "x": float(p[0]), "y": float(p[1])}
            for p in (world.sample_placement(rng, region, kind) for _ in range(n))]
