"""Diagnosis (dev seeds): do varied tubes fail for want of a size-dependent reach?
Trains stage 1 and the varied random regime as the study does (rate), then tests the
study's varied placements with the reach goal's palm shifted along the forearm by
K * (r - r_mean) (the experimenter's kinematics and the drawn radius: diagnosis only)."""
import sys, argparse
import numpy as np
sys.path.insert(0, "studies")
import _common
import reach_to_grasp as rg
from neurocausal.seeding import SeedTree
from neurocausal.grasp import train_random, evaluate
from neurocausal.worlds.kinematics import forward, inverse

seed = int(sys.argv[1]); Ks = [float(k) for k in sys.argv[2].split(",")]
args = argparse.Namespace(world=None, varied=True)
fixed_world, varied_world = _common.study_worlds(args)
cfg = rg._config(False)
world = rg._world(varied_world)
stage1 = rg.train_stage1(world, seed, cfg["touch_events"])
rand = rg._learner(world, stage1, seed, rg.GRASP_PARAMS)
train_random(rand, world, SeedTree(seed).child("varied_train_random"), cfg["random_attempts"])
test_p = rg._test_placements(world, seed, cfg, "varied_")
radii = []
for i, p in enumerate(test_p):
    _, info = world.reset(seed=30_000 + i, options={"placements": {"tube": p}})
    radii.append(info["objects"]["tube"]["radius"])
radii = np.array(radii); r0 = 0.02
geo = world.geometry
agent = rand.agent
plan_reach = agent.plan_reach
for K in Ks:
    state = {"i": 0}
    def shifted(v1, realisation=None):
        prop = plan_reach(v1, realisation)
        g = prop.goal
        if not np.all(np.isfinite(g)) or K == 0:
            return prop
        r = state["r"]
        p = forward(g, geo); ang = g[0] + g[1]
        u = np.array([np.cos(ang), np.sin(ang)])
        cands = [q for q in (inverse(p - K * (r - r0) * u, e, geo) for e in ("up", "down")) if q is not None]
        q = min(cands, key=lambda q: np.abs(np.asarray(q) - g).sum()) if cands else None
        if q is not None:
            prop.goal[...] = q
        return prop
    agent.plan_reach = shifted
    ok = []
    for i, p in enumerate(test_p):
        state["r"] = radii[i]
        t = evaluate(rand, world, [p], 30_000 + i)[0]
        ok.append(t["success"])
    ok = np.array(ok)
    big = radii > 0.0214; small = radii < 0.0179
    print(f"seed {seed} K {K}: {ok.sum()}/60; small {ok[small].sum()}/{small.sum()} mid {ok[~big & ~small].sum()}/{(~big & ~small).sum()} big {ok[big].sum()}/{big.sum()}", flush=True)
agent.plan_reach = plan_reach
