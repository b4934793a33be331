"""Weight saturation of the R-STDP mean field vs the outstar (dev seed): after stage 1, 2, 3 the
share of learned weights (> 0.01) at the bound (>= 0.99 w_max), per map; and the tests (rate).
usage: sat.py SEED RULE"""
import sys, time, json
import numpy as np
sys.path.insert(0, "studies")
import causative_actions as ca
from neurocausal.causative import evaluate_causative
from neurocausal.worlds.worldfile import world_from_dict
from neurocausal.seeding import SeedTree
from neurocausal.worlds import World

def share(W):
    W = np.asarray(W); on = W > 0.01
    return {"learned": int(on.sum()), "at_bound": round(float((W >= 0.99).sum() / max(on.sum(), 1)), 3),
            "col_max_mean": round(float(W.max(axis=0)[W.max(axis=0) > 0.01].mean()) if on.any() else 0, 3),
            "bump_width": round(float(((W > 0.5 * W.max(axis=0, keepdims=True)) & on).sum(axis=0)[W.max(axis=0) > 0.01].mean()) if on.any() else 0, 2)}

def main(seed, rule):
    t0 = time.perf_counter()
    cfg = ca._config(False); fixed = world_from_dict({}); worlds = ca._worlds(config=fixed)
    seeds = SeedTree(seed); rng = seeds.rng("test_placements")
    tests = {r: {k: [worlds[k].sample_placement(rng, r, k) for _ in range(cfg["test_trials"])] for k in ca.KINDS}
             for r in ("restricted", "full")}
    pw = World(objects=("tube",), config=fixed); prng = seeds.rng("grasp_probe")
    probe = ca._grasp_probe(pw, [pw.sample_placement(prng, "restricted", "tube") for _ in range(cfg["grasp_probe_trials"])])
    train = ("rate", rule, "cython")
    s1 = ca._stage1(seed, cfg, None, fixed, train)
    print("stage1", share(s1.brain.f2f4.map.weights), flush=True)
    gl = ca._stage2(s1, seed, "restricted", cfg["grasp_attempts"], ca._probe_every(cfg, probe, []), config=fixed, train=train)
    print("stage2", [share(m.weights) for m in gl.f5.maps] if hasattr(gl, "f5") and hasattr(gl.f5, "maps") else "-", flush=True)
    main_ = ca._causative(gl, train)
    ca._stage3_restricted(((main_, [], []),), worlds, SeedTree(seed), cfg, probe)
    for a, maps in main_.cmap.maps.items():
        print("stage3", a, [share(m.weights) for m in maps], flush=True)
    out = ca._outcomes("restricted", evaluate_causative(main_, worlds, tests["restricted"], 10_000))
    print(json.dumps({"seed": seed, "rule": rule, "s": round(time.perf_counter() - t0),
                      **{k: round(sum(v) / len(v), 3) for k, v in out.items()}}), flush=True)

if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2])
