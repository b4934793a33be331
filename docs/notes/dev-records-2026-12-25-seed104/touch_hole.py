"""Diagnosis of one committed report record, not a design run (2026-12-25 note, section 1).

Report seed 104's long-arm reach map (links and workspace x1.15) has a block of grid points it
never touches. This script retrains that seed's stage 1 on the rate realisation (as the touch
study's rate twin, which misses the same tests), then asks where its training placements and
touches fell and how its reach does on the hole's grid points. The experimenter reads the
tube's placements here (the world's info): an analysis, no learner sees them.

    python docs/notes/dev-records-2026-12-25-seed104/touch_hole.py [SEED]
"""
import json
import sys

import numpy as np

from neurocausal.seeding import SeedTree
from neurocausal.training import make_touch_agent, touch_world, train_touch
from neurocausal.worlds.worldfile import world_from_dict

WORLD = "docs/results/reach_to_touch/report_links15_workspace/long_arm.json"


def in_hole(x, y):
    return (0.21 <= x <= 0.38) and (0.30 <= y <= 0.45)


def main(seed=104):
    cfg = world_from_dict(json.load(open(WORLD)))
    agent = make_touch_agent(seed, "rate", "cython", world=cfg)
    world = touch_world("tube", cfg)
    eps = []
    attempt = agent.attempt_touch

    def recorded(*a, **k):   # the training loop's own attempts, kept for the analysis
        ep = attempt(*a, **k)
        eps.append(ep)
        return ep
    agent.attempt_touch = recorded
    train_touch(agent, touch_events=200, world=world)
    agent.attempt_touch = attempt
    pl = np.array([ep.placement for ep in eps])
    touched = np.array([bool(ep.success) for ep in eps])
    learned = np.array([bool(ep.learned) for ep in eps])
    elbow = np.array([np.sign(ep.q_final[1]) if ep.q_final is not None else 0.0 for ep in eps])
    hole = np.array([in_hole(x, y) for x, y in pl])
    elev = np.degrees(np.arctan2(pl[:, 1], pl[:, 0]))
    print(f"seed {seed}: {len(pl)} attempts, {touched.sum()} touches")
    print(f"  attempts in the hole box: {hole.sum()} ({100 * hole.mean():.1f} %), touches there: {touched[hole].sum()}"
          f" ({100 * touched[hole].mean():.1f} % of those attempts; elsewhere {100 * touched[~hole].mean():.1f} %)")
    for lo, hi in ((-60, -30), (-30, 0), (0, 30), (30, 65)):
        m = (elev >= lo) & (elev < hi)
        print(f"  elevation {lo:+d}..{hi:+d} deg: {m.sum()} attempts, {touched[m].sum()} touches "
              f"({100 * touched[m].mean():.1f} %)")
    # where in training the hole's touches came (attempt index)
    idx = np.nonzero(touched & hole)[0]
    print("  hole touches at attempts:", idx.tolist())
    for name, m in (("hole", hole), ("elsewhere", ~hole)):
        t = touched & m
        print(f"  {name}: touches learned from {int((t & learned).sum())}/{int(t.sum())}; elbow sign at the touch "
              f"+1: {int((t & (elbow > 0)).sum())}, -1: {int((t & (elbow < 0)).sum())}")
    # the trained map on the hole's grid points (2.5 cm grid inside the box and the workspace)
    ok = n = 0
    ws = cfg.workspace
    for x in np.arange(0.22, 0.38, 0.025):
        for y in np.arange(0.31, 0.45, 0.025):
            r = np.hypot(x, y)
            if not (ws.r_min <= r <= ws.r_max):
                continue
            try:
                world.reset(seed=0, options={"placements": {"tube": (float(x), float(y))}})
            except Exception:   # outside the workspace's polygon
                continue
            ep = agent.attempt_touch(world, "tube", learn=False, explore=False)
            ok += bool(ep.success)
            n += 1
            print(f"    ({x:.3f}, {y:.3f}) {ep.outcome:6s} goal elbow {np.sign(ep.goal[1]):+.0f} "
                  f"final elbow {np.sign(ep.q_final[1]) if ep.q_final is not None else 0:+.0f} "
                  f"miss {100 * ep.miss_distance:.1f} cm")
    print(f"  hole box grid after training: {ok}/{n} touched")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 104)
