"""Development seeds only: the causative study's varied table (both regions, spiking tests) with
stage 3's parameters changed, and the forced constant plan of the full workspace.

usage (from the repository root):
    python docs/notes/dev-records-2026-12-22-dispersion/varied_ab.py [--critic-sees-shape]
        [--axis-kappa K] [--axis-place R,C] [--axis-gain G] [--hand-speed V] [--rpe {positive,signed}] [--all-baselines]
        SEED [SEED ...]
"""
import argparse, functools, json, sys, time, types

sys.path.insert(0, "studies")   # run from the repository root
import _common  # noqa: E402
import causative_actions as ca  # noqa: E402
from neurocausal.causative import CausativeParams  # noqa: E402
from neurocausal.circuits.premotor import CausativeMapParams  # noqa: E402
from neurocausal.worlds.worldfile import world_from_dict  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--critic-sees-shape", action="store_true")
ap.add_argument("--axis-kappa", type=float, default=CausativeMapParams().axis_kappa)
ap.add_argument("--axis-place", default="0,0",
                help="CausativeMapParams.axis_place as rows,cols (0,0: the additive axis block)")
ap.add_argument("--axis-gain", type=float, default=CausativeMapParams().axis_gain)
ap.add_argument("--hand-speed", type=float, default=0.0,
                help="CausativeParams.hand_speed (0: jumped setpoints, what the runs of 2026-12-22's morning had)")
ap.add_argument("--rpe", choices=("positive", "signed"), default="positive", help="CausativeParams.rpe")
ap.add_argument("--all-baselines", action="store_true",
                help="also print the forced learned and constant plans of both regions")
ap.add_argument("seeds", type=int, nargs="+")
args = ap.parse_args()
if any(s >= 100 for s in args.seeds):
    sys.exit("varied_ab.py: development seeds only (0-99); report seeds are 100-104")
ca.CausativeParams = functools.partial(CausativeParams, critic_sees_shape=args.critic_sees_shape,
                                       hand_speed=args.hand_speed, rpe=args.rpe)
place = tuple(int(v) for v in args.axis_place.split(","))
ca.CausativeMapParams = functools.partial(CausativeMapParams, axis_kappa=args.axis_kappa, axis_place=place,
                                          axis_gain=args.axis_gain)
fixed, varied = _common.study_worlds(types.SimpleNamespace(world=None))
cfg = ca._config(False)
for s in args.seeds:
    t = time.time()
    stage1 = ca._stage1(s, cfg, None, world_from_dict(fixed))
    r = ca.run_varied(stage1, s, cfg, varied, "spiking", "cython")
    out = {reg: {a: round(100 * r["table"][reg][a], 1) for a in ("grasp", "squash", "bend", "choice_accuracy")}
           for reg in ("restricted", "full")}
    out["baselines_full_constant"] = {a: round(100 * r["baselines"]["full"]["constant_plan"][a], 1)
                                      for a in ("grasp", "squash", "bend")}
    if args.all_baselines:   # forced on the rate twin, both regions
        out["baselines"] = {reg: {k: {a: round(100 * r["baselines"][reg][k][a], 1) for a in ("grasp", "squash", "bend")}
                                  for k in ("learned_forced", "constant_plan") if k in r["baselines"][reg]}
                            for reg in ("restricted", "full")}
    print(json.dumps({"seed": s, "critic_sees_shape": args.critic_sees_shape, "axis_kappa": args.axis_kappa,
                      "axis_place": list(place), "axis_gain": args.axis_gain,
                      "hand_speed": args.hand_speed, "rpe": args.rpe, **out,
                      "s": round(time.time() - t)}), flush=True)
