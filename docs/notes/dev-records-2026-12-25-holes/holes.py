"""Where a long-arm reach map fails, and on which elbow branch (dev seeds; rate).
usage: holes.py SEED [MIRROR]   (MIRROR: ExplorationParams.mirror, if the option exists)"""
import json, sys, dataclasses
import numpy as np
sys.path.insert(0, "studies")
import reach_to_touch as rt
from neurocausal.training import train_touch
from neurocausal.worlds.worldfile import world_from_dict

WORLD = "docs/results/reach_to_touch/report_links15_workspace/long_arm.json"

def main(seed, mirror=None):
    world = rt.make_world(json.load(open(WORLD)))
    agent = rt.make_agent(world, seed, "rate", "cython")
    if mirror is not None:
        agent.exploration = dataclasses.replace(agent.exploration, mirror=mirror)
    eps = []
    attempt = agent.attempt_touch
    def recorded(*a, **k):
        ep = attempt(*a, **k); eps.append(ep); return ep
    agent.attempt_touch = recorded
    train_touch(agent, touch_events=200, seed=seed, world=world, max_attempts=4000, progress=False)
    agent.attempt_touch = attempt
    pl = np.array([ep.placement for ep in eps])
    el = np.degrees(np.arctan2(pl[:, 1], pl[:, 0]))
    touched = np.array([bool(ep.success) for ep in eps]); learned = np.array([bool(ep.learned) for ep in eps])
    elbow = np.array([np.sign(ep.q_final[1]) if ep.q_final is not None else 0.0 for ep in eps])
    print(f"seed {seed} mirror {mirror}: {len(eps)} attempts, {agent.touch_events} touch events")
    for lo, hi in ((-90, -30), (-30, 0), (0, 32), (32, 90)):
        m = (el >= lo) & (el < hi); t = m & touched
        print(f"  train elev {lo:+d}..{hi:+d}: {m.sum()} att, {t.sum()} touched, learned {int((t & learned).sum())},"
              f" elbow +1 {int((t & (elbow > 0)).sum())} / -1 {int((t & (elbow < 0)).sum())}")
    grid = rt.grid_placements(world, 0.025)
    res = rt.evaluate(agent, world, grid, seed_base=20_000)
    # the proposal's elbow at each grid point (a second, identical no-learn attempt is not needed:
    # the map's proposal is deterministic in the rate twin)
    ok = np.array([r["success"] for r in res]); gel = np.degrees(np.arctan2(grid[:, 1], grid[:, 0]))
    signs = []
    for i, p in enumerate(grid):
        world.reset(seed=20_000 + i, options={"placements": {"tube": tuple(p)}})
        ep = agent.attempt_touch(world, "tube", learn=False, explore=False, stage="test")
        signs.append(np.sign(ep.goal[1]) if ep.goal is not None and np.all(np.isfinite(ep.goal)) else 0)
    signs = np.array(signs)
    for lo, hi in ((-90, -30), (-30, 0), (0, 32), (32, 90)):
        m = (gel >= lo) & (gel < hi)
        print(f"  grid elev {lo:+d}..{hi:+d}: {ok[m].sum()}/{m.sum()} touched; goal elbow +1: {ok[m & (signs > 0)].sum()}/{(m & (signs > 0)).sum()},"
              f" -1: {ok[m & (signs < 0)].sum()}/{(m & (signs < 0)).sum()}")
    print(f"  grid {ok.sum()}/{len(ok)} = {100 * ok.mean():.1f} %")

if __name__ == "__main__":
    main(int(sys.argv[1]), float(sys.argv[2]) if len(sys.argv) > 2 else None)
