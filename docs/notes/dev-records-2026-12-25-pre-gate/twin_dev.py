"""Stage 3's rate-trained twin (R-STDP mean field or rate-outstar) on a dev seed, tested on the
rate twin: per-action success restricted / full (the pipeline of causative_actions.rate_twin).
usage: twin_dev.py SEED RULE"""
import sys, time, json
sys.path.insert(0, "studies")
import causative_actions as ca
from neurocausal.worlds.worldfile import world_from_dict
from neurocausal.seeding import SeedTree

def main(seed, rule):
    t0 = time.perf_counter()
    cfg = ca._config(False)
    fixed = world_from_dict({})
    worlds = ca._worlds(config=fixed)
    seeds = SeedTree(seed)
    rng = seeds.rng("test_placements")
    tests = {r: {k: [worlds[k].sample_placement(rng, r, k) for _ in range(cfg["test_trials"])] for k in ca.KINDS}
             for r in ("restricted", "full")}
    from neurocausal.worlds import World
    probe_world = World(objects=("tube",), config=fixed)
    probe_rng = seeds.rng("grasp_probe")
    probe_pl = [probe_world.sample_placement(probe_rng, "restricted", "tube") for _ in range(cfg["grasp_probe_trials"])]
    probe = ca._grasp_probe(probe_world, probe_pl)
    out = ca.rate_twin(seed, cfg, None, fixed, worlds, tests, probe, rule, "rate", "cython")
    summ = {k: sum(v) / len(v) for k, v in out.items()}
    print(json.dumps({"seed": seed, "rule": rule, "s": round(time.perf_counter() - t0), **{k: round(v, 3) for k, v in summ.items()}}), flush=True)

if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2])
