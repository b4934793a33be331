"""Prototype (dev seeds): a critic per elbow branch chooses which half of F2/F4 reads out.
usage: branch.py SEED EXPLORE MARGIN [WORLD|default]
EXPLORE: probability scale of trying the other branch, EXPLORE (1 - V_map / r_ref);
MARGIN: the other branch is taken (also at test) when V_other > V_map + MARGIN."""
import json, sys
import numpy as np
sys.path.insert(0, "studies")
import reach_to_touch as rt
from neurocausal.training import train_touch
from neurocausal.circuits.dopamine import VTA, VTAParams
WORLD = "docs/results/reach_to_touch/report_links15_workspace/long_arm.json"
SECT = ((-90, -30), (-30, 0), (0, 32), (32, 90))
seed, EXPLORE, MARGIN = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
import os
NMIN = float(os.environ.get("NMIN", "0"))      # tries of the other branch here before a greedy switch
BELOW = float(os.environ.get("BELOW", "1"))    # explore the other branch only where V_map < BELOW r_ref
wf = sys.argv[4] if len(sys.argv) > 4 else WORLD
world = rt.make_world(json.load(open(wf)) if wf != "default" else None)
agent = rt.make_agent(world, seed, "rate", "cython")
n = agent.brain.vta.v.size
bv = VTA(2 * n, VTAParams(mode="positive", critic_rate=agent.brain.vta.params.critic_rate))
tries = np.zeros(2 * n)
count = lambda c: float(tries @ c) / float(c.sum()) if c.sum() > 0 else 0.0
code = agent.brain.f2f4.code
half = {1: code.preferred[:, 1] >= 0, -1: code.preferred[:, 1] < 0}
ctx = lambda v1, b: np.concatenate([v1, np.zeros(n)]) if b > 0 else np.concatenate([np.zeros(n), v1])
sg = lambda q: 0 if q is None or not np.all(np.isfinite(q)) else (1 if q[1] >= 0 else -1)
ref = agent.exploration.reward_ref
orig_explore = agent._explore
stats = {"switch": 0, "greedy_switch": 0}

def explore(senses, prop, v1, centroid, conf, explore_):
    b = sg(prop.goal)
    if b:
        vm, vo = bv.expectation(ctx(v1, b)), bv.expectation(ctx(v1, -b))
        other = vo > vm + MARGIN and count(ctx(v1, -b)) >= NMIN
        stats["greedy_switch"] += other
        if not other and explore_ and EXPLORE > 0 and vm < BELOW * ref:
            other = agent.rng.random() < EXPLORE * (1 - min(1.0, vm / ref))
        if other:
            act = np.where(half[-b], prop.activity, 0.0)
            if act.sum() > 0:
                g = code.decode(act, method="wta_local", radius=agent.brain.f2f4.params.radius)
            else:
                g = agent.brain.body_schema.other_branch(prop.goal) if agent.brain.body_schema.trained else None
            if g is not None and np.all(np.isfinite(g)):
                stats["switch"] += 1
                prop = type(prop)(np.asarray(g, dtype=float), prop.activity, prop.drive)
    return orig_explore(senses, prop, v1, centroid, conf, explore_)
agent._explore = explore

orig_learn = agent.learn
def learn(ep, plan, result, senses):
    orig_learn(ep, plan, result, senses)
    if result is None or plan.memo.get("babble") or ep.executed_goal is None:
        return
    clean = bool(ep.success) and not ep.phases(name="knock")
    c = ctx(plan.memo["v1"], sg(ep.executed_goal))
    bv.respond(float(result.movement.touch_score) if clean else 0.0, c)
    tries[...] += c / c.max() if c.max() > 0 else 0.0
agent.learn = learn

eps = []
attempt = agent.attempt_touch
def recorded(*a, **k):
    ep = attempt(*a, **k); eps.append(ep); return ep
agent.attempt_touch = recorded
train_touch(agent, touch_events=200, seed=seed, world=world, max_attempts=4000, progress=False)
agent.attempt_touch = attempt
print(f"seed {seed} explore {EXPLORE} margin {MARGIN} nmin {NMIN} below {BELOW}: {len(eps)} attempts, switches {stats}")
pl = np.array([ep.placement for ep in eps]); el = np.degrees(np.arctan2(pl[:, 1], pl[:, 0]))
for lo, hi in SECT:
    idx = [i for i in range(len(eps)) if lo <= el[i] < hi]
    def st(ii):
        t = [i for i in ii if eps[i].success]
        return f"{len(t)} touch {sum(1 for i in t if eps[i].phases(name='knock'))} knock {sum(1 for i in t if eps[i].learned)} learned"
    print(f"  train {lo:+d}..{hi:+d}: +1 {st([i for i in idx if sg(eps[i].q_final) == 1])}; -1 {st([i for i in idx if sg(eps[i].q_final) == -1])}")
grid = rt.grid_placements(world, 0.025)
stats["greedy_switch"] = 0
ok, signs = [], []
for i, p in enumerate(grid):
    world.reset(seed=20_000 + i, options={"placements": {"tube": tuple(p)}})
    ep = agent.attempt_touch(world, "tube", learn=False, explore=False, stage="test")
    ok.append(bool(ep.success)); signs.append(sg(ep.executed_goal))
ok, signs = np.array(ok), np.array(signs); gel = np.degrees(np.arctan2(grid[:, 1], grid[:, 0]))
for lo, hi in SECT:
    m = (gel >= lo) & (gel < hi)
    print(f"  grid {lo:+d}..{hi:+d}: {ok[m].sum()}/{m.sum()}; +1 {ok[m & (signs > 0)].sum()}/{(m & (signs > 0)).sum()}, -1 {ok[m & (signs < 0)].sum()}/{(m & (signs < 0)).sum()}")
# the study's 30 test placements too
rng = __import__("neurocausal.seeding", fromlist=["SeedTree"]).SeedTree(seed).rng("test_placements")
test_p = [world.sample_placement(rng, "full", "tube") for _ in range(30)]
tests = rt.evaluate(agent, world, test_p, seed_base=10_000)
print(f"  GRID seed {seed} explore {EXPLORE} margin {MARGIN} nmin {NMIN} below {BELOW}: {ok.sum()}/{len(ok)} = {100 * ok.mean():.1f} %; tests {sum(t['success'] for t in tests)}/30; test switches {stats['greedy_switch']}")
