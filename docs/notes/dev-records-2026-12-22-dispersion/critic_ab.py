"""Dev seeds only: the varied table with CausativeParams(critic_sees_shape=X), both regions.
usage: critic_ab.py {on,off} seed [seed ...]"""
import functools, json, sys, time, types
sys.path.insert(0, "studies")   # run from the repository root
import causative_actions as ca
import _common
from neurocausal.causative import CausativeParams
from neurocausal.worlds.worldfile import world_from_dict

flag = sys.argv[1] == "on"
ca.CausativeParams = functools.partial(CausativeParams, critic_sees_shape=flag)
args = types.SimpleNamespace(world=None)
fixed, varied = _common.study_worlds(args)
cfg = ca._config(False)
for s in map(int, sys.argv[2:]):
    assert s < 100, "development seeds only"
    t = time.time()
    st1 = ca._stage1(s, cfg, None, world_from_dict(fixed))
    r = ca.run_varied(st1, s, cfg, varied, "spiking", "cython")
    out = {reg: {a: round(100 * r["table"][reg][a], 1) for a in ("grasp", "squash", "bend", "choice_accuracy")}
           for reg in ("restricted", "full")}
    out["baselines_full_constant"] = {a: round(100 * r["baselines"]["full"]["constant_plan"][a], 1) for a in ("grasp", "squash", "bend")}
    print(json.dumps({"seed": s, "critic_sees_shape": flag, **out, "s": round(time.time() - t)}), flush=True)
