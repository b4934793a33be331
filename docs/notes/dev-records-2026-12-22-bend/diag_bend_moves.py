"""Dev seeds only: how the restricted learner's bends move (rate-twin tests, forced bend plan).

Trains a dev seed as the study does (stage 1 fixed world, stage 2 and 3 varied, restricted),
then runs the same 60 lever tests as ../dev-records-2026-12-22-dispersion/diag_restricted.py
with the bend plan imposed, and records per test: the lever (length, rest angle), the plan's
posture and waypoints (as the experimenter's hand positions, true kinematics, relative to the
lever's end), the first contact of the hand on the rod (where along it, which hand part, the
hand's velocity there), the largest rod angle reached, and the outcome.
usage: diag_bend_moves.py SEED [--n N]   (run from the repository root)"""
import argparse, json, pickle, sys, types
from pathlib import Path
import numpy as np
sys.path.insert(0, "studies")
import causative_actions as ca
import _common
from neurocausal.causative import train_causative
from neurocausal.seeding import SeedTree
from neurocausal.trial import run_trial
from neurocausal.worlds.kinematics import forward
from neurocausal.worlds.worldfile import world_from_dict

ap = argparse.ArgumentParser()
ap.add_argument("seed", type=int)
ap.add_argument("--n", type=int, default=60)
ap.add_argument("--cache", default="/work/exp/bend")
ap.add_argument("--hand-speed", type=float, default=None, help="test with this CausativeParams.hand_speed")
ap.add_argument("--train-hand-speed", type=float, default=None, help="train with it (default: the params' own)")
a = ap.parse_args()
s = a.seed
assert s < 100, "dev seeds only"
fixed, varied = _common.study_worlds(types.SimpleNamespace(world=None))
cfg = ca._config(False)
wcfg = world_from_dict(varied)
worlds = ca._worlds(config=wcfg)
from dataclasses import replace
tag = "" if a.train_hand_speed is None else f"_hs{a.train_hand_speed:g}"
cache = Path(a.cache) / f"learner_seed{s}{tag}.pkl"
if cache.exists():
    L = pickle.loads(cache.read_bytes())
else:
    st1 = ca._stage1(s, cfg, None, world_from_dict(fixed))
    gl = ca._stage2(st1, s, "restricted", cfg["grasp_attempts"], config=wcfg, stream="varied_grasp")
    L = ca._causative(gl)
    if a.train_hand_speed is not None:
        L.params = replace(L.params, hand_speed=a.train_hand_speed)
    train_causative(L, worlds, SeedTree(s).child("varied_stage3_restricted"), cfg["causative_attempts"], "restricted")
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_bytes(pickle.dumps(L))

if a.hand_speed is not None:
    L.params = replace(L.params, hand_speed=a.hand_speed)
rng = np.random.default_rng(12345 + s)
tests = {k: [worlds[k].sample_placement(rng, "restricted", k) for _ in range(a.n)] for k in ("squashable", "lever")}
w = worlds["lever"]
for i, xy in enumerate(tests["lever"]):
    w.reset(seed=50_000 + i, options={"placements": {"lever": tuple(xy)}})
    lev = w.objects["lever"]
    c = lev.cfg
    pivot, end0 = lev.pivot.copy(), lev.end().copy()
    u = (end0 - pivot) / np.linalg.norm(end0 - pivot)    # along the rod, pivot -> end
    nrm = np.array([-u[1], u[0]])
    rec = {"first": None, "max_angle": 0.0, "n": 0}

    def watch(world, k):
        a_ = lev.angle()
        rec["max_angle"] = max(rec["max_angle"], abs(a_))
        parts = [p for (o, p) in world.contacts() if o == "lever"]
        if parts and rec["first"] is None:
            hp = world.hand_pose()
            rel = hp[:2] - pivot
            rec["first"] = {"t": round(world.time, 3), "parts": sorted(parts),
                            "palm_along": round(float(rel @ u) / c.length, 3),
                            "palm_across": round(float(rel @ nrm), 4),
                            "angle": round(a_, 3)}
            rec["q"] = world.joint_angles().tolist()
        if parts:
            rec["n"] += 1
    ep = run_trial(w, L, "lever", learn=False, explore=False, stage="test", plan="bend", external=watch)
    g = np.asarray(ep.executed_goal, dtype=float)
    home = L.cmap.branch_goal(g, ep.perturbations[0]["posture"]) if ep.perturbations else g
    wps = []
    for pq in ep.perturbations:
        q = home + np.asarray(pq["delta"])   # F1: each waypoint is a change of the home goal
        wps.append(np.round((forward(q, w.geometry) - end0) / c.length, 3).tolist())
    print(json.dumps({"i": i, "ok": bool(ep.success), "outcome": str(ep.outcome), "length": round(c.length, 3),
                      "rest": round(c.rest_angle, 3), "xy": [round(float(v), 3) for v in xy],
                      "posture": ep.perturbations[0]["posture"] if ep.perturbations else None,
                      "home_rel_end": np.round((forward(home, w.geometry) - end0) / c.length, 3).tolist(),
                      "wp_rel_end": wps, "contact": rec["first"], "contact_steps": rec["n"],
                      "max_angle": round(rec["max_angle"], 3), "bend_angle": c.bend_angle,
                      "u": np.round(u, 3).tolist()}), flush=True)
