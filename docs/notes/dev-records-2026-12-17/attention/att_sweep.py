import sys, json, importlib.util, pathlib, time
from concurrent.futures import ProcessPoolExecutor
path = pathlib.Path("/work/wt-att/studies/causative_actions.py")
spec = importlib.util.spec_from_file_location("causative_actions", path)
mod = importlib.util.module_from_spec(spec); sys.modules["causative_actions"] = mod; spec.loader.exec_module(mod)
def one(a):
    seed, quick = a
    return mod.run_attention(seed, quick)
if __name__ == "__main__":
    seeds = [int(x) for x in sys.argv[1].split(",")]; quick = sys.argv[2] == "quick"; jobs = int(sys.argv[3]); out = sys.argv[4]
    t0 = time.time()
    with ProcessPoolExecutor(jobs) as ex:
        per = list(ex.map(one, [(s, quick) for s in seeds]))
    sw = mod._gain_sweep(per)
    json.dump({"per_seed": per, "gain_sweep": sw, "seeds": seeds, "quick": quick, "wall_s": time.time() - t0}, open(out, "w"), indent=1, default=float)
    for d in sw:
        st = d["stats"]
        print(f"gain {d['unattended_gain']:.2f}: squash {mod._common.fmt_rate(st['squash'])} | bend {mod._common.fmt_rate(st['bend'])} | effects {mod._common.fmt_rate(st['effects'])} | grasp {100*d['grasp']:.1f}% choice {100*d['choice_accuracy']:.1f}% unatt-learned {100*d['fraction_learned_from_unattended']:.1f}%")
    print("wall", round(time.time() - t0), "s; per seed", [r["elapsed_s"] for r in per])
