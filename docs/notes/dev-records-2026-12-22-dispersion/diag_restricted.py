"""Dev seed only: which varied squashables/levers the restricted learner fails on (rate twin tests).
usage: diag_restricted.py seed [world.json]   (the study's --world; default the default world)"""
import json, sys, types
import numpy as np
sys.path.insert(0, "studies")   # run from the repository root
import causative_actions as ca
import _common
from neurocausal.causative import evaluate_causative, train_causative
from neurocausal.seeding import SeedTree
from neurocausal.worlds.worldfile import world_from_dict

s = int(sys.argv[1]); assert s < 100
fixed, varied = _common.study_worlds(types.SimpleNamespace(world=sys.argv[2] if len(sys.argv) > 2 else None))
cfg = ca._config(False)
st1 = ca._stage1(s, cfg, None, world_from_dict(fixed))
wcfg = world_from_dict(varied)
worlds = ca._worlds(config=wcfg)
seeds = SeedTree(s)
gl = ca._stage2(st1, s, "restricted", cfg["grasp_attempts"], config=wcfg, stream="varied_grasp")
L = ca._causative(gl)
hist = train_causative(L, worlds, seeds.child("varied_stage3_restricted"), cfg["causative_attempts"], "restricted")
rng = np.random.default_rng(12345 + s)
n = 60
tests = {k: [worlds[k].sample_placement(rng, "restricted", k) for _ in range(n)] for k in ("squashable", "lever")}
res = evaluate_causative(L, worlds, tests, 50_000)
forced = evaluate_causative(L, worlds, tests, 50_000, forced=True)
for k in tests:
    for i, (r, f) in enumerate(zip(res[k], forced[k])):
        _, info = worlds[k].reset(seed=50_000 + i, options={"placements": {k: tuple(tests[k][i])}})
        o = info["objects"][k]
        print(json.dumps({"kind": k, "i": i, "x": round(r["x"], 3), "y": round(r["y"], 3), "ok": r["success"],
                          "choice": r["chosen_ok"], "forced_ok": f["success"], "outcome": str(r.get("outcome")),
                          "obj": {a: (round(v, 3) if isinstance(v, float) else v) for a, v in o.items()}}), flush=True)
