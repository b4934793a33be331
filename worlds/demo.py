"""The demo (the README's main job until the learning stages land): run the scripted plans
(touch, grasp and lift, squash, bend down, bend up) at sampled placements across the full
workspace (thesis §4.2, §4.3.4, §5.1.5), report their events and outcomes, and write a GIF of
each trial.
"""
from __future__ import annotations

import json
import os
import tempfile
import time

from neurocausal.seeding import SeedTree

from .plans import EXPECTED, KIND_OF_PLAN, PLANS, run_plan
from .scene import World


def run_demo(out_dir: str, seed: int, animate: bool = True, trials_per_plan: int = 2) -> dict:
    """Run each scripted plan ``trials_per_plan`` times; write GIFs and summary.json.

    Returns a JSON-able summary: per plan the placements, events, outcome and whether the
    expected event happened.
    """
    from .render import write_gif

    t0 = time.perf_counter()
    tree = SeedTree(seed)
    os.makedirs(out_dir, exist_ok=True)
    summary = {"seed": seed, "trials": [], "gifs": []}
    worlds = {}
    for plan in PLANS:
        kind = KIND_OF_PLAN[plan]
        world = worlds.setdefault(kind, World(objects=(kind,)))
        for k in range(trials_per_plan):
            world.record_every = 3 if animate else 0
            _, info = world.reset(seed=tree.child(plan).int_seed(str(k)))
            res = run_plan(world, plan, kind)
            d = res.as_dict()
            d["placement"] = [round(v, 4) for v in info["placements"][kind]]
            exp = EXPECTED[plan]
            d["expected_event"] = exp or "touch"
            d["success"] = (exp or "touch") in res.kinds(kind) and (plan != "grasp" or res.outcome.name == "STABLE_GRASP")
            summary["trials"].append(d)
            if animate:
                path = os.path.join(out_dir, f"{plan}_{k}.gif")
                write_gif(world.snapshots, path, fps=16, title=plan)
                summary["gifs"].append(path)
    summary["success_rate"] = sum(t["success"] for t in summary["trials"]) / len(summary["trials"])
    summary["elapsed_s"] = round(time.perf_counter() - t0, 2)
    fd, tmp = tempfile.mkstemp(suffix=".json", dir=out_dir)
    with os.fdopen(fd, "w") as f:
        json.dump(summary, f, indent=2)
    os.replace(tmp, os.path.join(out_dir, "summary.json"))
    return summary
