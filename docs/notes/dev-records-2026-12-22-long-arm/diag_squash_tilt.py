"""Dev seed only: the restricted varied learner's squash attempts, per squashable tilt.
Training: every squash attempt's tilt, plan source, posture, waypoints, outcome, dopamine.
Tests: 60 fresh squashables, the squash plan imposed (forced), the plan and where the hand went.
usage: diag_squash_tilt.py seed [world.json] > out.jsonl   (run from the repository root)"""
import json, sys, types
import numpy as np
sys.path.insert(0, "studies")
import causative_actions as ca
import _common
from neurocausal.seeding import SeedTree
from neurocausal.worlds.worldfile import world_from_dict

s = int(sys.argv[1]); assert s < 100, "development seeds only"
fixed, varied = _common.study_worlds(types.SimpleNamespace(world=sys.argv[2] if len(sys.argv) > 2 else None))
cfg = ca._config(False)
st1 = ca._stage1(s, cfg, None, world_from_dict(fixed))
wcfg = world_from_dict(varied)
worlds = ca._worlds(config=wcfg)
seeds = SeedTree(s)
gl = ca._stage2(st1, s, "restricted", cfg["grasp_attempts"], config=wcfg, stream="varied_grasp")
L = ca._causative(gl)


def row(ep, info, kind, phase="train", k=None):
    o = info["objects"][kind]
    pc = ep.phases(name="plan_causative")
    d = pc[0].detail if pc else {}
    traj = ep.trajectory
    hand = np.asarray(traj.get("hand", [])) if traj else np.zeros((0, 2))
    return {"phase": phase, "k": k, "kind": kind, "plan": ep.plan, "x": round(float(ep.placement[0]), 3),
            "y": round(float(ep.placement[1]), 3), "tilt": round(float(o.get("tilt", 0.0)), 3),
            "width": round(float(o.get("width", 0.0)), 3), "height": round(float(o.get("height", 0.0)), 3),
            "source": d.get("source"), "posture": d.get("posture"), "elbow": d.get("elbow"),
            "waypoints": np.round(np.asarray(d.get("waypoints", np.zeros((2, 2)))), 3).tolist(),
            "expectation": d.get("expectation"), "outcome": ep.outcome, "success": bool(ep.success),
            "dopamine": round(float(ep.dopamine), 3), "learned": bool(ep.learned),
            "points": [np.round(p["point"], 3).tolist() for p in ep.perturbations if "point" in p],
            "hand_min_y": round(float(hand[:, 1].min()), 3) if len(hand) else None}


st = seeds.child("varied_stage3_restricted")
kinds = sorted(worlds)
krng = st.rng("kinds")
for k in range(cfg["causative_attempts"]):   # train_causative's loop, recorded
    kind = kinds[int(krng.integers(len(kinds)))]
    world = worlds[kind]
    seed = int(st.int_seed(str(k)))
    rng = np.random.default_rng(seed)
    pl = world.sample_placement(rng, "restricted", world.objects[kind].kind)
    _, info = world.reset(seed=seed, options={"placements": {kind: tuple(pl)}})
    ep = L.attempt(world, kind)
    if ep.plan == "squash" or kind == "squashable":
        print(json.dumps(row(ep, info, kind, "train", k)), flush=True)

rng = np.random.default_rng(12345 + s)
w = worlds["squashable"]
for i in range(60):
    pl = w.sample_placement(rng, "restricted", "squashable")
    _, info = w.reset(seed=50_000 + i, options={"placements": {"squashable": tuple(pl)}})
    ep = L.attempt(w, "squashable", learn=False, explore=False, plan="squash")
    print(json.dumps(row(ep, info, "squashable", "test", i)), flush=True)
