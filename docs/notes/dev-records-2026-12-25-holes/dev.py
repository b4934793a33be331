"""Long-arm stage 1 on a dev seed: per elevation sector, training touches/knocks/learned by
elbow branch, mirror tries, and the trained map's grid by the proposal's branch (rate).
usage: dev.py SEED MIRROR"""
import dataclasses, json, sys
import numpy as np
sys.path.insert(0, "studies")
import reach_to_touch as rt
from neurocausal.training import train_touch
WORLD = "docs/results/reach_to_touch/report_links15_workspace/long_arm.json"
SECT = ((-90, -30), (-30, 0), (0, 32), (32, 90))

def main(seed, mirror, world_file=WORLD, dip=0.0):
    world = rt.make_world(json.load(open(world_file)) if world_file else None)
    agent = rt.make_agent(world, seed, "rate", "cython")
    if mirror:   # the options of mirror_and_knock_dip.diff (not on main)
        agent.exploration = dataclasses.replace(agent.exploration, mirror=mirror)
    if dip:
        agent.training = dataclasses.replace(agent.training, knock_dip=dip)
    eps = []
    attempt = agent.attempt_touch
    def recorded(*a, **k):
        ep = attempt(*a, **k); eps.append(ep); return ep
    agent.attempt_touch = recorded
    train_touch(agent, touch_events=200, seed=seed, world=world, max_attempts=4000, progress=False)
    agent.attempt_touch = attempt
    pl = np.array([ep.placement for ep in eps]); el = np.degrees(np.arctan2(pl[:, 1], pl[:, 0]))
    sg = lambda q: 0 if q is None or not np.all(np.isfinite(q)) else (1 if q[1] >= 0 else -1)
    print(f"seed {seed} mirror {mirror} dip {dip}: {len(eps)} attempts")
    for lo, hi in SECT:
        idx = [i for i in range(len(eps)) if lo <= el[i] < hi]
        mir = [i for i in idx if sg(eps[i].goal) and sg(eps[i].executed_goal) != sg(eps[i].goal)]
        def stats(ii):
            t = [i for i in ii if eps[i].success]
            k = [i for i in t if eps[i].phases(name="knock")]
            l = [i for i in t if eps[i].learned]
            return f"{len(ii)} att {len(t)} touch {len(k)} knock {len(l)} learned"
        by = {s: [i for i in idx if sg(eps[i].q_final) == s] for s in (1, -1)}
        print(f"  train {lo:+d}..{hi:+d}: all {stats(idx)}; elbow+1 {stats(by[1])}; elbow-1 {stats(by[-1])}; mirror tries {stats(mir)}")
    grid = rt.grid_placements(world, 0.025)
    ok, signs = [], []
    for i, p in enumerate(grid):
        world.reset(seed=20_000 + i, options={"placements": {"tube": tuple(p)}})
        ep = agent.attempt_touch(world, "tube", learn=False, explore=False, stage="test")
        ok.append(bool(ep.success)); signs.append(sg(ep.goal))
    ok, signs = np.array(ok), np.array(signs); gel = np.degrees(np.arctan2(grid[:, 1], grid[:, 0]))
    for lo, hi in SECT:
        m = (gel >= lo) & (gel < hi)
        print(f"  grid {lo:+d}..{hi:+d}: {ok[m].sum()}/{m.sum()}; +1 {ok[m & (signs > 0)].sum()}/{(m & (signs > 0)).sum()}, -1 {ok[m & (signs < 0)].sum()}/{(m & (signs < 0)).sum()}")
    print(f"  GRID seed {seed} mirror {mirror} dip {dip}: {ok.sum()}/{len(ok)} = {100 * ok.mean():.1f} %")

if __name__ == "__main__":
    main(int(sys.argv[1]), float(sys.argv[2]), (sys.argv[3] or None) if len(sys.argv) > 3 else WORLD, float(sys.argv[4]) if len(sys.argv) > 4 else 0.0)
