"""What the scripted plans (analytic IK from the true object, `neurocausal.worlds.plans`) achieve
in the causative study's worlds: default arm, links +15 % (the default workspace, and the
workspace scaled with the body), fixed and varied objects, both
regions. A physical ceiling for plans of this kind, not a learner. Bend: either scripted
direction (an upper bound of the pair). Also whether an arm link touched the object before
the effect, and the object's nearest key point from the shoulder (m).
usage: scripted_ceiling.py [N] > out.jsonl   (run from the repository root; placement stream 424242)"""
import json, sys, types
import numpy as np
sys.path.insert(0, "studies")
import causative_actions as ca
import _common
from neurocausal.worlds.worldfile import world_from_dict
from neurocausal.worlds.objects import OBJECT_CLASSES
from neurocausal.worlds import plans

N = int(sys.argv[1]) if len(sys.argv) > 1 else 60
ARMS = {"default": None, "links15": "docs/results/reach_to_touch/report_links15/long_arm.json",
        "links15_workspace": "docs/results/reach_to_touch/report_links15_workspace/long_arm.json"}
PLAN = {"tube": ("grasp",), "squashable": ("squash",), "lever": ("bend_down", "bend_up")}
EFFECT = {"tube": "grasp", "squashable": "squash", "lever": "bend"}
for arm, path in ARMS.items():
    fixed, varied = _common.study_worlds(types.SimpleNamespace(world=path))
    for objects, wd in (("fixed", fixed), ("varied", varied)):
        worlds = ca._worlds(config=world_from_dict(wd))
        for region in ("restricted", "full"):
            for kind, names in PLAN.items():
                w = worlds[kind]
                rng = np.random.default_rng(424242)
                for i in range(N):
                    pl = w.sample_placement(rng, region, kind)
                    ok, arm_hit, near = False, False, None
                    for plan in names:
                        _, info = w.reset(seed=424242 + i, options={"placements": {kind: tuple(pl)}})
                        obj = w.objects[kind]
                        kp = OBJECT_CLASSES[kind].key_points(obj.cfg, pl)
                        near = float(np.hypot(kp[:, 0], kp[:, 1]).min())
                        r = plans.run_plan(w, plan, kind)
                        if kind == "tube":
                            good = r.outcome.name == "STABLE_GRASP"
                        else:
                            good = EFFECT[kind] in r.kinds(kind)
                        first = next((e.time for e in r.events if e.kind == EFFECT[kind]), np.inf)
                        arm_hit |= any(e.part == "arm" and e.time < first for e in r.events)
                        if good:
                            ok = True
                            break
                    print(json.dumps({"arm": arm, "objects": objects, "region": region, "kind": kind, "i": i,
                                      "x": round(pl[0], 3), "y": round(pl[1], 3), "near": round(near, 3),
                                      "ok": ok, "arm_touch": arm_hit,
                                      "obj": {k: (round(v, 3) if isinstance(v, float) else v)
                                              for k, v in info["objects"][kind].items()}}), flush=True)
