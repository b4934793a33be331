"""What limits reach-to-grasp (thesis §4.3.2, §4.3.4, fig 4.12): exhaustive perturbations.

At placements over the full workspace, every perturbation of a 9 x 9 grid of components (in the
frame of `reach_to_grasp.F5_PARAMS`, the thesis's cartesian one) is tried once on the rate
realisation, with no learning, and its outcome recorded (nothing, touch, unstable grasp, stable
grasp). Two removal rules of F1 (`MotorParams.removal`): near the object (the thesis, 5 cm) and
at the via point (2 cm); two goals: the stage-1 reach (the learned touch goal) and the grasp
posture (the palm 2.5 cm short of the tube's centre along the forearm, body-schema inverse
kinematics). It answers: where do grasps fail, with which outcome, and does *any* perturbation
give a stable grasp there (is the limit the physics or the model)?

With ``--trained`` it diagnoses a *trained* agent instead (why a seed plateaus): the study's
random regime is trained (rate), tested at random placements, and at each failing test
placement it records the outcome, what F5 proposes, the grasp critic's expectation there, how
far the reach-goal refinement moved the goal from the stage-1 reach, the training grasps
nearby, and an exhaustive 9 x 9 scan of the components with the learned goal (does any
perturbation grasp from there, and how far is the proposal from one that does?).

    python studies/grasp_diagnosis.py --out docs/results/reach_to_grasp/diagnosis
    python studies/grasp_diagnosis.py --trained --out docs/results/reach_to_grasp/diagnosis
    python studies/grasp_diagnosis.py --goal-ablation --refine-target goal --seeds 5 --jobs 2

``--goal-ablation`` asks whether the reach goal or F5 limits the trained agent: the random
regime trained and tested with the goal F2/F4 learned and with the body schema's power-grasp
posture as the goal (`goal_ablation`).
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import reach_to_grasp as rg  # noqa: E402
import reach_to_touch as rt  # noqa: E402

from neurocausal.circuits.premotor import PerturbationMapParams, ReachProposal  # noqa: E402
from neurocausal.grasp import GraspLearner, GraspParams  # noqa: E402
from neurocausal.io import atomic_savefig, atomic_write_json  # noqa: E402
from neurocausal.versions import versions  # noqa: E402
from neurocausal.worlds.kinematics import inverse  # noqa: E402

LEVEL = {"NONE": 0, "TOUCH": 1, "UNSTABLE_GRASP": 2, "STABLE_GRASP": 3}
RULES = {"object": 0.05, "via": 0.02}


def scan(seed: int = 0, placements: int = 12, touches: int = 60, n: int = 9, f5_params=None) -> dict:
    world = rt.make_world()
    stage1 = rg.train_stage1(world, seed, touches)
    rng = np.random.default_rng(seed + 5)
    P = [np.asarray(world.sample_placement(rng, "full", "tube")) for _ in range(placements)]
    vals = np.linspace(-1.0, 1.0, n)
    out = {"placements": [p.tolist() for p in P], "components": vals.tolist(), "maps": {}}
    for rule, dist in RULES.items():
        L = GraspLearner(rg._clone(world, stage1, seed), GraspParams(removal=rule, removal_distance=dist), f5_params)
        plan = L.agent.plan_reach
        for goal_kind in ("reach", "grasp_posture"):
            maps = []
            for i, pl in enumerate(P):
                if goal_kind == "grasp_posture":
                    q = np.asarray(inverse(pl, "down", extension=0.025), dtype=float)
                    L.agent.plan_reach = (lambda v1, q=q: ReachProposal(q.copy(), np.zeros(1), 1.0))
                else:
                    L.agent.plan_reach = plan
                res = np.zeros((n, n), dtype=int)
                for a, c0 in enumerate(vals):
                    for b, c1 in enumerate(vals):
                        world.reset(seed=100 + i, options={"placements": {"tube": tuple(pl)}})
                        ep = L.attempt_grasp(world, "tube", learn=False, explore=False, perturb="none",
                                             components=(c0, c1))
                        res[a, b] = LEVEL.get(ep.outcome, -1)
                maps.append(res.tolist())
            out["maps"][f"{rule}/{goal_kind}"] = maps
    return out


def trained(seed: int = 0, attempts: int = 1500, tests: int = 60, n: int = 9, grasp_params=None,
            f5_params=None) -> dict:
    """Diagnose a trained random-regime learner at its failing test placements (rate).

    The learner, its training and its test placements are those of
    `reach_to_grasp.run` (same seed tree: ``train_random``, ``test_placements``, world seeds
    10000 + i). Returns the success rate and one record per failing placement.
    """
    from neurocausal.grasp import evaluate, train_random
    from neurocausal.seeding import SeedTree

    world = rt.make_world()
    seeds = SeedTree(seed)
    stage1 = rg.train_stage1(world, seed, 200)
    ref = rg._clone(world, stage1, seed)   # the stage-1 reach, not refined by grasping
    L = GraspLearner(rg._clone(world, stage1, seed), grasp_params or rg.GRASP_PARAMS, f5_params or rg.F5_PARAMS)
    train_random(L, world, seeds.child("train_random"), attempts)
    rng = seeds.rng("test_placements")
    P = [np.asarray(world.sample_placement(rng, "full", "tube")) for _ in range(tests)]
    res = evaluate(L, world, P, 10_000)
    vals = np.linspace(-1.0, 1.0, n)
    log_pl = np.array([e["placement"] for e in L.log]) if L.log else np.zeros((0, 2))
    log_stable = np.array([e["outcome"] == "STABLE_GRASP" for e in L.log], dtype=bool)
    fails = []
    for i, (pl, r) in enumerate(zip(P, res)):
        if r["success"]:
            continue
        world.reset(seed=10_000 + i, options={"placements": {"tube": tuple(pl)}})
        g = L.agent.plan_reach(L.agent.perceive(world, "tube")[1]).goal
        g0 = ref.plan_reach(ref.perceive(world, "tube")[1]).goal
        m = np.zeros((n, n), dtype=int)
        for a, c0 in enumerate(vals):
            for b, c1 in enumerate(vals):
                world.reset(seed=10_000 + i, options={"placements": {"tube": tuple(pl)}})
                ep = L.attempt_grasp(world, "tube", learn=False, explore=False, perturb="none", components=(c0, c1))
                m[a, b] = LEVEL.get(ep.outcome, -1)
        st = vals[np.argwhere(m == 3)]
        c = np.asarray(r["components"], dtype=float)
        near = np.linalg.norm(log_pl - pl, axis=1) < 0.04 if len(log_pl) else np.zeros(0, dtype=bool)
        fails.append({"index": i, "placement": pl.round(4).tolist(), "outcome": r["outcome"],
                      "proposal": c.round(3).tolist(), "expectation": round(L.expectation(g), 3),
                      "f5_confidence": round(L.f5.confidence(g), 3), "goal": g.round(4).tolist(),
                      "goal_drift_rad": (g - g0).round(4).tolist(),
                      "palm_to_tube_m": round(float(np.linalg.norm(L.f5.forward(g) - pl)), 4),
                      "palm_to_tube_stage1_m": round(float(np.linalg.norm(L.f5.forward(g0) - pl)), 4),
                      "stable_cells": int(len(st)), "stable_centre": st.mean(axis=0).round(3).tolist() if len(st) else None,
                      "proposal_to_nearest_stable": round(float(np.min(np.linalg.norm(st - c, axis=1))), 3)
                      if len(st) else None,
                      "training_grasps_within_4cm": int(near.sum()), "training_stable_within_4cm": int((near & log_stable).sum()),
                      "scan": m.tolist()})
    return {"seed": seed, "attempts": attempts, "tests": tests, "success_rate": float(np.mean([r["success"] for r in res])),
            "components": vals.tolist(), "failures": fails}


def goal_ablation(seed: int = 0, attempts: int = 1500, tests: int = 60, grasp_params=None, f5_params=None) -> dict:
    """Is the reach goal or F5 the limit? The study's random regime trained and tested twice
    on the same seed tree (rate): with the goal F2/F4 proposes (the learned reach, refined by
    grasping), and with the body schema's grasp posture as the goal (the palm 2.5 cm short of
    the tube's centre along the forearm, elbow down: the posture from which one constant
    perturbation grasped every tested placement). For the learned reach it also records, per
    test placement, how far the goal's palm lies from the grasp posture's palm.
    """
    from neurocausal.grasp import evaluate, train_random
    from neurocausal.seeding import SeedTree

    world = rt.make_world()
    stage1 = rg.train_stage1(world, seed, 200)
    out = {"seed": seed, "attempts": attempts, "tests": tests}
    for goal_kind in ("learned_reach", "grasp_posture"):
        seeds = SeedTree(seed)
        L = GraspLearner(rg._clone(world, stage1, seed), grasp_params or rg.GRASP_PARAMS, f5_params or rg.F5_PARAMS)
        learned = L.agent.plan_reach

        def posture(v1, world=world):
            q = np.asarray(inverse(np.asarray(world.placements["tube"]), "down", extension=0.025), dtype=float)
            return ReachProposal(q, np.zeros(1), 1.0)

        if goal_kind == "grasp_posture":
            L.agent.plan_reach = posture
        train_random(L, world, seeds.child("train_random"), attempts)
        rng = seeds.rng("test_placements")
        P = [np.asarray(world.sample_placement(rng, "full", "tube")) for _ in range(tests)]
        res = evaluate(L, world, P, 10_000)
        rows = []
        for i, (pl, r) in enumerate(zip(P, res)):
            world.reset(seed=10_000 + i, options={"placements": {"tube": tuple(pl)}})
            g = learned(L.agent.perceive(world, "tube")[1]).goal
            ideal = posture(None).goal
            rows.append({"placement": pl.round(4).tolist(), "success": bool(r["success"]), "outcome": r["outcome"],
                         "palm_to_grasp_posture_m": round(float(np.linalg.norm(L.f5.forward(g) - L.f5.forward(ideal))), 4)
                         if np.all(np.isfinite(g)) else None})
        out[goal_kind] = {"success_rate": float(np.mean([r["success"] for r in res])), "tests": rows}
    return out


def summarise_goal_ablation(recs: list) -> dict:
    """Pooled success of both goals (Wilson 95 %), and the learned reach's success by how
    far its palm lies from the grasp posture's."""
    from neurocausal.stats import pooled_rate

    m = {}
    for k in ("learned_reach", "grasp_posture"):
        ok = [sum(t["success"] for t in r[k]["tests"]) for r in recs]
        m[k] = pooled_rate(ok, [len(r[k]["tests"]) for r in recs])
    rows = [t for r in recs for t in r["learned_reach"]["tests"] if t["palm_to_grasp_posture_m"] is not None]
    d = np.array([t["palm_to_grasp_posture_m"] for t in rows])
    s = np.array([t["success"] for t in rows], dtype=float)
    bins = [0.0, 0.02, 0.04, 0.06, 0.1, 1.0]
    m["learned_reach_by_palm_offset"] = [
        {"palm_offset_m": [lo, hi], "tests": int(((d >= lo) & (d < hi)).sum()),
         "success_rate": float(s[(d >= lo) & (d < hi)].mean()) if ((d >= lo) & (d < hi)).any() else None}
        for lo, hi in zip(bins[:-1], bins[1:])]
    m["learned_reach_median_palm_offset_m"] = float(np.median(d)) if len(d) else float("nan")
    return m


def summarise_trained(rec: dict) -> dict:
    f = rec["failures"]
    by = {}
    for x in f:
        by[x["outcome"]] = by.get(x["outcome"], 0) + 1
    d = [x["proposal_to_nearest_stable"] for x in f if x["proposal_to_nearest_stable"] is not None]
    return {"success_rate": rec["success_rate"], "failures": len(f), "outcomes": by,
            "failures_below_shoulder_y<-0.1": sum(x["placement"][1] < -0.1 for x in f),
            "failures_with_no_stable_perturbation_from_the_learned_goal": sum(x["stable_cells"] == 0 for x in f),
            "median_proposal_to_nearest_stable": float(np.median(d)) if d else float("nan"),
            "median_abs_goal_drift_rad": float(np.median([np.abs(x["goal_drift_rad"]).max() for x in f])) if f else 0.0,
            "median_expectation": float(np.median([x["expectation"] for x in f])) if f else float("nan")}


def summarise(out: dict) -> dict:
    """Per scan: stable grasps per placement, outcome fractions, and the number of separate
    patches (4-connected) of stable perturbations per placement: more than one patch is a
    multimodal set of solutions, whose average the fig 4.7 readout would fall between."""
    from scipy.ndimage import label

    s = {}
    for key, maps in out["maps"].items():
        m = np.asarray(maps)
        stable = (m == 3).sum(axis=(1, 2))
        patches = [int(label(x == 3)[1]) for x in m]
        big = [int(sum(np.bincount(label(x == 3)[0].ravel())[1:] >= 2)) for x in m]
        s[key] = {"stable_per_placement": stable.tolist(), "placements_with_a_stable_grasp": int((stable > 0).sum()),
                  "stable_patches_per_placement": patches, "patches_of_2_or_more_cells": big,
                  "fraction_stable": float((m == 3).mean()), "fraction_touch_only": float((m == 1).mean()),
                  "fraction_nothing": float((m == 0).mean()), "fraction_unstable": float((m == 2).mean())}
    return s


def plot(out: dict, out_dir) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap(["0.85", "tab:orange", "tab:blue", "tab:green"])
    paths = []
    for key, maps in out["maps"].items():
        k = len(maps)
        cols = 6
        rows = int(np.ceil(k / cols))
        fig, axes = plt.subplots(rows, cols, figsize=(2.0 * cols, 2.1 * rows), squeeze=False)
        for j, ax in enumerate(axes.ravel()):
            ax.set_xticks([])
            ax.set_yticks([])
            if j >= k:
                ax.axis("off")
                continue
            ax.imshow(np.asarray(maps[j]), cmap=cmap, vmin=0, vmax=3, origin="lower", extent=(-1, 1, -1, 1))
            x, y = out["placements"][j]
            ax.set_title(f"({x:.2f}, {y:.2f})", fontsize=8)
        fig.suptitle(f"{key}: vertical c0 (along the forearm, bottom -1: back), horizontal c1 (across)\n"
                     "grey nothing, orange touch, blue unstable, green stable", fontsize=9)
        fig.tight_layout()
        paths.append(atomic_savefig(fig, pathlib.Path(out_dir) / f"scan_{key.replace('/', '_')}.png", dpi=110))
        plt.close(fig)
    return paths


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--placements", type=int, default=12)
    ap.add_argument("--touches", type=int, default=60)
    ap.add_argument("--quick", action="store_true", help="3 placements, 5 x 5 components")
    ap.add_argument("--scale", type=float, default=rg.F5_PARAMS.scale,
                    help="m per unit of a component (default: the reach_to_grasp study's F5)")
    ap.add_argument("--out", default="docs/results/reach_to_grasp/diagnosis")
    ap.add_argument("--replot", action="store_true", help="redraw the figures from the JSON in --out")
    ap.add_argument("--trained", action="store_true",
                    help="diagnose the failing test placements of a trained random-regime learner")
    ap.add_argument("--attempts", type=int, default=1500, help="--trained: training attempts")
    ap.add_argument("--tests", type=int, default=60, help="--trained: test placements")
    ap.add_argument("--goal-ablation", action="store_true",
                    help="train and test the random regime with the learned reach and with the grasp posture as goal")
    ap.add_argument("--seeds", type=int, default=5, help="--goal-ablation: seeds 0..N-1")
    ap.add_argument("--jobs", type=int, default=1, help="--goal-ablation: worker processes (one seed each)")
    ap.add_argument("--refine-target", default=None, choices=("goal", "posture", "palm"),
                    help="--goal-ablation: GraspParams.refine_target of the learned reach (default: the study's)")
    ap.add_argument("--package-defaults", action="store_true",
                    help="--trained: the package's GraspParams() instead of the study's GRASP_PARAMS")
    args = ap.parse_args(argv)
    if args.goal_ablation:
        t0 = time.perf_counter()
        from dataclasses import replace

        gp = replace(rg.GRASP_PARAMS, refine_target=args.refine_target or rg.GRASP_PARAMS.refine_target)
        from neurocausal.sweep import run_tasks

        f5 = PerturbationMapParams(scale=args.scale)
        recs = run_tasks(goal_ablation, [{"seed": s, "attempts": args.attempts, "tests": args.tests, "grasp_params": gp,
                                          "f5_params": f5} for s in range(args.seeds)], jobs=args.jobs)
        summary = summarise_goal_ablation(recs)
        out = {"study": "grasp_diagnosis_goal_ablation", "measured": summary,
               "config": {"seeds": list(range(args.seeds)), "attempts": args.attempts, "tests": args.tests,
                          "backend": "rate", "jobs": args.jobs, "grasp": {k: v for k, v in gp.__dict__.items() if k != "move"},
                          "scale_m": args.scale},
               "per_seed": recs, "versions": versions(), "elapsed_s": round(time.perf_counter() - t0, 2)}
        path = atomic_write_json(pathlib.Path(args.out) / f"goal_ablation_refine_{gp.refine_target}.json", out)
        print(f"goal ablation (rate, {args.seeds} seeds x {args.tests} tests, {out['elapsed_s']:.0f} s) -> {path}")
        for k in ("learned_reach", "grasp_posture"):
            v = summary[k]
            print(f"  goal = {k:14s} {100 * v['mean']:.1f} % (Wilson [{100 * v['wilson_low']:.1f}, {100 * v['wilson_high']:.1f}]) "
                  f"per seed {[round(100 * x) for x in v['per_seed']]}")
        for b in summary["learned_reach_by_palm_offset"]:
            print(f"  learned reach, palm {b['palm_offset_m']} m from the grasp posture's: {b['tests']} tests, "
                  f"success {b['success_rate']}")
        return out
    if args.trained:
        t0 = time.perf_counter()
        gp = GraspParams() if args.package_defaults else rg.GRASP_PARAMS
        rec = trained(args.seed, args.attempts, args.tests, 5 if args.quick else 9, gp,
                      PerturbationMapParams(scale=args.scale))
        summary = summarise_trained(rec)
        tag = "package_defaults" if args.package_defaults else "study"
        out = {"study": "grasp_diagnosis_trained", "measured": summary,
               "config": {"seed": args.seed, "attempts": args.attempts, "tests": args.tests, "backend": "rate",
                          "grasp": {k: v for k, v in gp.__dict__.items() if k != "move"}, "scale_m": args.scale},
               "trained": rec, "versions": versions(), "elapsed_s": round(time.perf_counter() - t0, 2)}
        path = atomic_write_json(pathlib.Path(args.out) / f"trained_seed{args.seed}_{tag}.json", out)
        print(f"trained-agent diagnosis (rate, seed {args.seed}, {tag}, {out['elapsed_s']:.0f} s) -> {path}")
        for k, v in summary.items():
            print(f"  {k}: {v}")
        for x in rec["failures"]:
            print(f"  #{x['index']:2d} {x['placement']} {x['outcome']:14s} proposal {x['proposal']} V {x['expectation']:.2f} "
                  f"drift {x['goal_drift_rad']} stable cells {x['stable_cells']} centre {x['stable_centre']} "
                  f"gap {x['proposal_to_nearest_stable']}")
        return out
    if args.replot:
        import json

        path = pathlib.Path(args.out) / "grasp_diagnosis.json"
        rec = json.loads(path.read_text())
        rec["measured"] = summarise(rec["scan"])
        atomic_write_json(path, rec)
        plot(rec["scan"], args.out)
        return rec
    t0 = time.perf_counter()
    n, k = (5, 3) if args.quick else (9, args.placements)
    f5 = PerturbationMapParams(scale=args.scale)
    out = scan(args.seed, k, args.touches, n, f5)
    summary = summarise(out)
    elapsed = time.perf_counter() - t0
    rec = {"study": "grasp_diagnosis", "measured": summary, "config": {"seed": args.seed, "placements": k,
           "touches": args.touches, "grid": n, "rules": RULES, "backend": "rate",
           "frame": f5.frame, "scale_m": f5.scale},
           "scan": out, "versions": versions(), "elapsed_s": round(elapsed, 2)}
    path = atomic_write_json(pathlib.Path(args.out) / "grasp_diagnosis.json", rec)
    plot(out, args.out)
    print(f"grasp diagnosis (rate, seed {args.seed}, {k} placements x {n * n} perturbations, {elapsed:.0f} s) -> {path}")
    for key, v in summary.items():
        print(f"  {key:22s} placements with a stable grasp {v['placements_with_a_stable_grasp']}/{k}; "
              f"stable per placement {v['stable_per_placement']}; patches {v['stable_patches_per_placement']}")
    return rec


if __name__ == "__main__":
    main()
