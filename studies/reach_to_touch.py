"""Stage 1: learning to reach and touch by motor babbling (thesis §4.2, table 4.1, figs 4.4-4.6).

The agent sees a tube at a random place, its reach map (V1 -> F2/F4) proposes a goal motor
state, exploratory noise is added, and the spinal PID drives the arm until a touch or a
timeout. On a touch the retinal location is associated with the arm's actual joint angles at
the touch, at a rate set by the touch score's dopamine (VTA). This script reproduces, side by
side with the thesis:

- table 4.1: after 200 touch events, 30 test trials at new random placements: success rate,
  and the distance from the target in unsuccessful trials (thesis: 80 %; 3.55 cm +- 1.3);
- fig 4.4: error on a held-out test set gathered from a prior run, against touch events;
- fig 4.5: error on the training data, against touch events;
- fig 4.6: success over a uniform grid of placements spanning the whole workspace.

    python studies/reach_to_touch.py                      # 5 seeds, spiking, full run
    python studies/reach_to_touch.py --quick --backend rate --seeds 2 --out /tmp/q

Errors are in hand space: the distance between the palm positions of the predicted and the
recorded postures (cm). A joint-space error would count a correct prediction on the other
arm solution as wrong. Learning curves are evaluated with the rate twin of the map (it reads
the same weights); the test trials and the grid run on the chosen realisation.
"""
from __future__ import annotations

import pathlib
import sys
import time
from dataclasses import asdict, replace

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402

from neurocausal.agent import Agent  # noqa: E402
from neurocausal.circuits.brain import BrainConfig  # noqa: E402
from neurocausal.training import train_touch  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import mean_ci, pooled_rate  # noqa: E402

NAME = "reach_to_touch"
THESIS = {
    "test_success_rate": 0.80,
    "test_trials": 30,
    "miss_distance_cm_mean": 3.55,
    "miss_distance_cm_std": 1.3,
    "touch_events": 200,
    "source": "thesis table 4.1, figs 4.4-4.6 (section 4.2.4)",
}


def _config(quick: bool) -> dict:
    if quick:
        return {"touch_events": 40, "test_trials": 10, "grid_spacing_m": 0.06, "heldout": 20,
                "curve_every": 10, "max_attempts": 600}
    return {"touch_events": 200, "test_trials": 30, "grid_spacing_m": 0.025, "heldout": 60,
            "curve_every": 10, "max_attempts": 4000}


def make_world(world: dict | None = None):
    """The stage-1 world: one tube; ``world`` a world-file dict (``--world``; None: the default)."""
    from neurocausal.worlds import World
    from neurocausal.worlds.worldfile import world_from_dict

    return World(objects=("tube",), config=world_from_dict(world or {}))


def heldout_set(world, seeds: SeedTree, n: int) -> list:
    """Touches from a prior run of the untrained model (thesis §4.2.4): pure motor babbling
    (uniform goals, no learning), logging (V1 input, posture at the touch)."""
    from neurocausal.errors import PhysicsError
    from neurocausal.loop import MoveParams, move_until_touch, uniform_goal

    rng = seeds.rng("heldout")
    out, k = [], 0
    while len(out) < n and k < 50 * n:
        world.reset(seed=int(seeds.child("heldout_world").int_seed(str(k))))
        k += 1
        c = np.asarray(world.percept("tube").centroid)
        try:
            mv = move_until_touch(world, uniform_goal(world.geometry.limits, rng), "tube", MoveParams())
        except PhysicsError:
            continue
        if mv.touched and mv.touch_score > 0:
            out.append((c, mv.q_touch))
    return out


def hand_error(agent, pairs, geometry=None) -> float:
    """Median palm-position distance (m) between predicted and recorded postures (rate twin),
    through the arm's ``geometry`` (the experimenter's: the world's; default the default
    arm); a silent map (no prediction) counts as its distance from the rest posture."""
    from neurocausal.worlds.kinematics import DEFAULT_GEOMETRY, forward

    geometry = geometry or DEFAULT_GEOMETRY

    twin = agent.brain.rate_twin("F2/F4")
    errs = []
    for c, q in pairs:
        v1 = agent.brain.v1.encode(c)
        prop = agent.plan_reach(v1, realisation=twin)
        qp = prop.goal if not np.isnan(prop.goal).any() else np.asarray(agent_rest(agent))
        errs.append(float(np.linalg.norm(forward(qp, geometry) - forward(q, geometry))))
    return float(np.median(errs)) if errs else float("nan")


def agent_rest(agent):
    from neurocausal.worlds import WorldConfig

    return WorldConfig().q0


def grid_placements(world, spacing: float) -> np.ndarray:
    poly = world.workspace("full")
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    xs = np.arange(lo[0], hi[0] + 1e-9, spacing)
    ys = np.arange(lo[1], hi[1] + 1e-9, spacing)
    pts = np.array([(x, y) for x in xs for y in ys])
    return pts[world.in_region(pts, "full")]


def evaluate(agent, world, placements, seed_base: int) -> list:
    """Test trials (no exploration, no learning) at the given placements.

    Each test also records ``goal_error_m``: how far the palm of F2/F4's proposed goal posture
    is from the tube's centre (the experimenter's measure, through the world's arm; NaN for a
    silent map). A touch scores any contact on the way, so a reach that swings through the
    tube counts as a success; its goal error shows it (docs/notes/2026-12-22-stage-1-knocks.md).
    ``goal_elbow``: the arm branch of the proposed goal (+1, -1; 0 for a silent map). A map
    that settled on the branch whose reaches knock in a region misses there
    (docs/notes/2026-12-25-long-arm-holes-dev-seeds.md).
    """
    from neurocausal.worlds.kinematics import forward

    out = []
    for i, p in enumerate(placements):
        world.reset(seed=seed_base + i, options={"placements": {"tube": tuple(p)}})
        ep = agent.attempt_touch(world, "tube", learn=False, explore=False, stage="test")
        goal = np.asarray(ep.goal, dtype=float) if ep.goal is not None else np.full(2, np.nan)
        finite = bool(np.all(np.isfinite(goal)))   # NaN: a silent map
        err = float(np.linalg.norm(forward(goal, world.geometry) - np.asarray(p, dtype=float))) if finite else float("nan")
        elbow = (1 if goal[1] >= 0 else -1) if finite else 0
        out.append({"x": float(p[0]), "y": float(p[1]), "success": bool(ep.success),
                    "miss_distance_m": float(ep.miss_distance), "outcome": ep.outcome, "goal_error_m": err,
                    "goal_elbow": elbow})
    return out


def grid_by_elbow(per_seed: list) -> dict:
    """Grid success split by the arm branch of the map's proposal, pooled over seeds
    (``{"+1": {...}, "-1": {...}}``, each ``successes``, ``trials``, ``rate``), and each seed's
    share of elbow -1 proposals; empty for records without ``goal_elbow``."""
    rows = [g for r in per_seed for g in r["grid"]]
    if not rows or any("goal_elbow" not in g for g in rows):
        return {}
    out = {}
    for name, sign in (("+1", 1), ("-1", -1)):
        ok = [g["success"] for g in rows if g["goal_elbow"] == sign]
        out[name] = {"successes": int(sum(ok)), "trials": len(ok), "rate": float(np.mean(ok)) if ok else float("nan")}
    out["per_seed_share_-1"] = [float(np.mean([g["goal_elbow"] == -1 for g in r["grid"]])) for r in per_seed]
    return out


def _fmt_branch(d: dict) -> str:
    return f"{100 * d['rate']:.1f}% ({d['successes']}/{d['trials']})" if d["trials"] else "no proposals"


def goal_errors(per_seed: list) -> dict:
    """The reach goals' palm error over the new-placement tests, cm: pooled median and 90th
    percentile, and each seed's median (a seed whose map learned swings stands out)."""
    per = [[100 * t["goal_error_m"] for t in r["test"] if np.isfinite(t.get("goal_error_m", np.nan))] for r in per_seed]
    pooled = [e for p in per for e in p]
    if not pooled:
        return {"median": float("nan"), "p90": float("nan"), "per_seed_median": []}
    return {"median": float(np.median(pooled)), "p90": float(np.percentile(pooled, 90)),
            "per_seed_median": [float(np.median(p)) if p else float("nan") for p in per]}


def make_agent(world, seed: int, backend: str, codegen: str, training: str = "online", window: int = 50,
               rpe: str = "positive", annealing: str = "confidence", learning_rule: str = "rate-outstar") -> Agent:
    """The stage-1 agent with the study's options (defaults: online learning, positive-only
    dopamine error, confidence-driven exploration; ``training="replay"`` is the thesis's;
    ``learning_rule="r-stdp"``: R-STDP in the spiking network with the spiking backend)."""
    from neurocausal.training import make_touch_agent

    return make_touch_agent(seed, backend, codegen, joint_limits=world.geometry.limits, training=training,
                            window=window, rpe=rpe, annealing=annealing, learning_rule=learning_rule)


def run(seed: int, quick: bool = False, backend: str = "spiking", codegen: str = "cython",
        progress: bool = True, world: dict | None = None, train_backend: str | None = None, **options) -> dict:
    """Train one agent from scratch and test it (one seed). Returns a JSON-able dict.

    ``train_backend``: the realisation it trains on (default ``backend``); it is tested on
    ``backend``. ``options``: ``training`` ("replay" | "online"), ``window``, ``rpe``
    ("positive" | "signed"), ``annealing`` ("confidence" | "global"), ``learning_rule``
    ("rate-outstar" | "r-stdp") — see `make_agent`.
    """
    cfg = _config(quick)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    world = make_world(world)
    train_backend = train_backend or backend
    agent = make_agent(world, seed, train_backend, codegen, **options)
    heldout = heldout_set(world, seeds.child("prior_run"), cfg["heldout"])
    curve = {"touch_events": [], "test_error_m": [], "train_error_m": [], "attempts": []}

    def record():
        train_pairs = [(e.info["centroid"], e.info["q"]) for e in agent.memory]
        curve["touch_events"].append(agent.touch_events)
        curve["attempts"].append(agent.attempts)
        curve["test_error_m"].append(hand_error(agent, heldout, world.geometry))
        curve["train_error_m"].append(hand_error(agent, train_pairs, world.geometry) if train_pairs else float("nan"))

    record()
    train_touch(agent, touch_events=cfg["touch_events"], seed=seed, world=world, max_attempts=cfg["max_attempts"],
                progress=progress and sys.stderr.isatty(),
                on_touch=lambda a: record() if a.touch_events % cfg["curve_every"] == 0 else None)
    t_train = time.perf_counter() - t0
    if train_backend != backend:
        agent.brain.set_backend(backend, codegen)

    rng = seeds.rng("test_placements")
    test_p = [world.sample_placement(rng, "full", "tube") for _ in range(cfg["test_trials"])]
    test = evaluate(agent, world, test_p, seed_base=10_000)
    grid = evaluate(agent, world, grid_placements(world, cfg["grid_spacing_m"]), seed_base=20_000)
    twin = None
    if train_backend == "spiking":
        # the rate-trained twin (the same rule on the rate realisation), same streams, same tests
        tw = make_agent(world, seed, "rate", codegen, **options)
        train_touch(tw, touch_events=cfg["touch_events"], seed=seed, world=world, max_attempts=cfg["max_attempts"],
                    progress=False)
        tw.brain.set_backend(backend, codegen)
        twin = {"test": [t["success"] for t in evaluate(tw, world, test_p, seed_base=10_000)],
                "touch_events": tw.touch_events, "attempts": tw.attempts}
    # a physics blow-up has no distance: it is counted as a failure and reported apart
    misses = [t["miss_distance_m"] for t in test if not t["success"] and np.isfinite(t["miss_distance_m"])]
    return {
        "seed": seed,
        "backend": backend, "train_backend": train_backend, "learning_rule": options.get("learning_rule", "rate-outstar"),
        "realisation": agent.brain.info(),
        "touch_events": agent.touch_events,
        "attempts": agent.attempts,
        "physics_errors_training": agent.physics_errors,
        "physics_errors_testing": sum(t["outcome"] == "PHYSICS_ERROR" for t in test + grid),
        "test": test,
        "test_successes": sum(t["success"] for t in test),
        "grid": grid,
        "grid_successes": sum(t["success"] for t in grid),
        "miss_distances_cm": [100 * m for m in misses],
        "curve": curve,
        "train_s": round(t_train, 2), "rate_twin": twin,
        "elapsed_s": round(time.perf_counter() - t0, 2),
    }


def summarise(per_seed: list) -> dict:
    test = pooled_rate([r["test_successes"] for r in per_seed], [len(r["test"]) for r in per_seed])
    grid = pooled_rate([r["grid_successes"] for r in per_seed], [len(r["grid"]) for r in per_seed])
    misses = [m for r in per_seed for m in r["miss_distances_cm"]]
    return {
        "test_success_rate": test["mean"],
        "test_success": test,
        "grid_success_rate": grid["mean"],
        "grid_success": grid,
        "miss_distance_cm_median": float(np.median(misses)) if misses else 0.0,
        "miss_distance_cm_mean": float(np.mean(misses)) if misses else 0.0,
        "miss_distance_cm_std": float(np.std(misses, ddof=1)) if len(misses) > 1 else 0.0,
        "misses": len(misses),
        "goal_error_cm": goal_errors(per_seed),
        "grid_by_elbow": grid_by_elbow(per_seed),
        "touch_events": float(np.mean([r["touch_events"] for r in per_seed])),
        "attempts": float(np.mean([r["attempts"] for r in per_seed])),
        # a count: at least one attempt per touch event
        "attempts_ci": mean_ci([r["attempts"] for r in per_seed], bounds=(min(r["touch_events"] for r in per_seed), None)),
        "physics_errors": int(sum(r["physics_errors_training"] + r["physics_errors_testing"] for r in per_seed)),
        "final_test_error_cm": mean_ci([100 * r["curve"]["test_error_m"][-1] for r in per_seed], bounds=(0.0, None)),
        "train_s_per_seed": mean_ci([r["train_s"] for r in per_seed], bounds=(0.0, None)),
        **({"agreement": {"test": _common.agreement([[t["success"] for t in r["test"]] for r in per_seed],
                                                    [r["rate_twin"]["test"] for r in per_seed])}}
           if all(r.get("rate_twin") for r in per_seed) else {}),
    }


def _log_ticks(ax, values) -> None:
    """Readable ticks for a log y axis: 1-2-5 steps labelled as plain numbers ("0.5", "2",
    "10"), no minor labels."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    v = np.asarray([x for x in values if np.isfinite(x) and x > 0])
    if not len(v):
        return
    lo, hi = v.min() / 1.3, v.max() * 1.3
    ticks = [m * 10.0 ** e for e in range(-3, 4) for m in (1, 2, 5) if lo <= m * 10.0 ** e <= hi]
    if len(ticks) < 3:   # a narrow range: add the 1-2-5 values just outside it
        ticks = sorted(set(ticks) | {m * 10.0 ** e for e in range(-3, 4) for m in (1, 2, 5)
                                     if lo / 2.5 <= m * 10.0 ** e <= hi * 2.5})
    ax.set_ylim(min(lo, ticks[0] / 1.1), max(hi, ticks[-1] * 1.1))
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_minor_formatter(NullFormatter())


def _mean_band(curves: list) -> tuple:
    """Curves ``[(x, y), ...]`` (y > 0) sampled on a common x (touch events every
    ``curve_every``) -> x, the geometric mean over the seeds that reached each x, and its
    95 % Student-t interval, both computed on log y (what a log axis shows; the interval
    stays positive). NaN where fewer than two seeds are finite."""
    from neurocausal.stats import mean_ci

    xs = sorted({x for c in curves for x in c[0]})
    mean, lo, hi = [], [], []
    for x in xs:
        v = [y[list(cx).index(x)] for cx, y in curves if x in cx]
        v = [float(e) for e in v if np.isfinite(e) and e > 0]
        if len(v) >= 2:
            m = mean_ci(np.log(v))
            mean.append(np.exp(m["mean"])), lo.append(np.exp(m["ci_low"])), hi.append(np.exp(m["ci_high"]))
        else:
            mean.append(v[0] if v else np.nan), lo.append(np.nan), hi.append(np.nan)
    return np.asarray(xs), np.asarray(mean), np.asarray(lo), np.asarray(hi)


# What fig 4.5 measures, and why it rises (checked on seeds 0 and 1, rate, 120 touches: the
# error on the first 10 touches, a fixed set, goes 0.8 -> 1.5-2.1 cm too; it is not an
# artefact of the growing set alone).
_FIG45_NOTE = ("training error: the touches in the replay memory at that moment (the last <= {w}).\n"
               "It rises from memorisation to interference: a few touches each own their F2/F4\n"
               "neighbourhood and are reproduced almost exactly; later touches with overlapping\n"
               "receptive fields move the same weights, so earlier ones drift by ~1-2 cm (plateau),\n"
               "while the held-out error (fig 4.4) falls.")


def _fig_success_vs_attempts(result: dict, out: pathlib.Path, plt, atomic_savefig):
    """The figure to look at first: training success (touches per attempt, between the
    curve's samples every ``curve_every`` touch events) against attempts, every seed, each
    seed's test success at its last attempt, and the thesis's 80 % as a line."""
    per_seed = result["per_seed"]
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for k, r in enumerate(per_seed):
        c = r["curve"]
        a, t = np.asarray(c["attempts"], float), np.asarray(c["touch_events"], float)
        if len(a) < 2:
            continue
        da, dt = np.diff(a), np.diff(t)
        col = f"C{k % 10}"
        ax.stairs(dt / np.maximum(da, 1), a, color=col, lw=1.2, alpha=0.85, baseline=None,
                  label=f"seed {r['seed']}")
        if r.get("test"):
            ax.plot([r["attempts"]], [r["test_successes"] / len(r["test"])], "D", color=col, ms=6, mec="k",
                    label=f"test success, {len(r['test'])} trials (each seed)" if k == 0 else None)
    th = result.get("thesis", THESIS)["test_success_rate"]
    ax.axhline(th, color="k", ls="--", lw=1, label=f"thesis: {100 * th:.0f}% test success (table 4.1)")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(left=0)
    ax.set_xlabel("training attempts")
    ax.set_ylabel("success rate")
    ax.set_title(f"Reach-to-touch: success vs attempts ({result['config']['backend']}, {len(per_seed)} seeds)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.text(0.01, 0.005, "training: exploration on (noisy goals), rate between samples every "
             f"{result['config'].get('curve_every', 10)} touches; test: no exploration, no learning",
             fontsize=6.5, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    path = atomic_savefig(fig, out / "success_vs_attempts.png", dpi=120)
    plt.close(fig)
    return path


def plot(result: dict, out_dir) -> list:
    """Figures 4.4, 4.5 and 4.6 and the success-vs-attempts overview; returns the paths
    written (the overview first)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from neurocausal.io import atomic_savefig

    out = pathlib.Path(out_dir)
    per_seed = result["per_seed"]
    paths = [_fig_success_vs_attempts(result, out, plt, atomic_savefig)]
    window = result["config"].get("window", 50)
    for key, fig_name, title in (("test_error_m", "fig4_4_test_error.png", "Fig 4.4: held-out test error"),
                                 ("train_error_m", "fig4_5_train_error.png", "Fig 4.5: training error")):
        fig, ax = plt.subplots(figsize=(6.2, 4.4 if key == "train_error_m" else 3.8))
        curves = [(list(r["curve"]["touch_events"]), 100 * np.asarray(r["curve"][key], float)) for r in per_seed]
        for r, (x, y) in zip(per_seed, curves):
            ax.plot(x, y, lw=0.8, alpha=0.45, label=f"seed {r['seed']}")
        xs, mean, lo, hi = _mean_band(curves)
        ax.plot(xs, mean, color="k", lw=2, label=f"geometric mean, {len(per_seed)} seeds")
        if np.isfinite(lo).any():
            ax.fill_between(xs, lo, hi, color="k", alpha=0.12, lw=0, label="95% t-interval (log scale)")
        ax.set_xlabel("touch events")
        ax.set_ylabel("median hand-position error (cm)")
        ax.set_title(f"{title} ({result['config']['backend']})", fontsize=10)
        ax.set_yscale("log")
        _log_ticks(ax, np.concatenate([y for _, y in curves] + [lo[np.isfinite(lo)], hi[np.isfinite(hi)]]))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        if key == "train_error_m":
            fig.text(0.01, 0.01, _FIG45_NOTE.format(w=window), fontsize=6.5, color="0.25", va="bottom")
            fig.tight_layout(rect=(0, 0.2, 1, 1))
        else:
            fig.tight_layout()
        paths.append(atomic_savefig(fig, out / fig_name, dpi=120))
        plt.close(fig)

    # Fig 4.6: grid success, the fraction of seeds that touched each grid point; beside it each
    # seed's misses, marked by the arm branch of the goal F2/F4 proposed there (a region that a
    # seed's map reaches on the branch that knocks there shows as a cluster of one marker).
    pts = np.array([[g["x"], g["y"]] for g in per_seed[0]["grid"]])
    frac = np.mean([[g["success"] for g in r["grid"]] for r in per_seed], axis=0)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 5), sharex=True, sharey=True)
    poly = make_world(result["config"].get("world")).workspace("full")
    for a in (ax, ax2):
        a.fill(poly[:, 0], poly[:, 1], color="0.92", zorder=0)
        a.plot([0], [0], "k+", ms=12)
        a.set_aspect("equal")
        a.set_xlabel("x (m, from the shoulder)")
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=frac, s=20 + 60 * frac, cmap="viridis", vmin=0, vmax=1,
                    edgecolors="k", linewidths=0.3)
    ax.set_ylabel("y (m)")
    gs = result["measured"]["grid_success_rate"]
    ax.set_title(f"Fig 4.6: touched grid points ({100 * gs:.1f}%)\nfraction of {len(per_seed)} seeds")
    fig.colorbar(sc, ax=ax, shrink=0.7, label="fraction of seeds touching")
    colours = plt.get_cmap("tab10")
    markers = {1: ("o", "elbow +1"), -1: ("v", "elbow -1"), 0: ("x", "silent map"), None: (".", "branch not recorded")}
    seen = set()
    for k, r in enumerate(per_seed):
        for sign, (marker, _) in markers.items():
            m = [g for g in r["grid"] if not g["success"] and g.get("goal_elbow") == sign]
            if m:
                seen.add(sign)
                ax2.scatter([g["x"] for g in m], [g["y"] for g in m], marker=marker, s=22, color=colours(k % 10))
    handles = [Line2D([], [], ls="", marker="s", color=colours(k % 10), label=f"seed {r['seed']}")
               for k, r in enumerate(per_seed)]
    handles += [Line2D([], [], ls="", marker=markers[sg][0], color="0.3", label=markers[sg][1])
                for sg in markers if sg in seen]
    ax2.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax2.set_title("missed grid points, by seed and\nthe arm branch of the goal F2/F4 proposed")
    fig.tight_layout()
    paths.append(atomic_savefig(fig, out / "fig4_6_grid_success.png", dpi=120))
    plt.close(fig)
    return paths


def warmup(backend: str, codegen: str):
    """Compile the spiking map once in this process, before workers fork."""
    if backend != "spiking":
        return
    world = make_world()
    agent = Agent(world.geometry.limits, seed=0, backend=backend, codegen=codegen)
    v1 = agent.brain.v1.encode(np.zeros(2))
    agent.brain.f2f4.map.weights[:, :] = 0.01
    agent.brain.realisation["F2/F4"].run(v1)


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, world=True, train=True)
    ap.add_argument("--training", choices=("online", "replay"), default="online",
                    help="learn online from each touch (default) or replay a sliding window after each touch (thesis §4.1.1)")
    ap.add_argument("--window", type=int, default=50, help="replay window, experiences (default 50)")
    ap.add_argument("--rpe", choices=("positive", "signed"), default="positive",
                    help="dopamine error: positive-only (thesis blocking, default) or signed")
    ap.add_argument("--annealing", choices=("confidence", "global"), default="confidence",
                    help="exploration noise shrinks with the map's local confidence (default) or globally")
    args = ap.parse_args(argv)
    _common.check_args(args)
    if args.window < 1:
        from neurocausal.errors import ParameterError

        raise ParameterError("--window", args.window, ">= 1")
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    args.train_backend = args.train_backend or args.backend   # stage 1 trains on its tests' realisation
    options = {"training": args.training, "window": args.window, "rpe": args.rpe, "annealing": args.annealing,
               "learning_rule": args.learning_rule}
    fixed_world, _ = _common.study_worlds(args)   # the tube never varies in stage 1's table
    t0 = time.perf_counter()
    per_seed = _common.run_seeds(run, seeds, args.jobs, warmup=lambda: warmup(args.backend, args.codegen),
                                 quick=args.quick, backend=args.backend, codegen=args.codegen, world=fixed_world,
                                 train_backend=args.train_backend, **options)
    measured = summarise(per_seed)
    config = {"backend": args.backend, "codegen": args.codegen if "spiking" in (args.backend, args.train_backend) else None,
              "quick": args.quick, "jobs": args.jobs, "world": fixed_world, "train_backend": args.train_backend,
              **options, **_config(args.quick),
              # F2/F4's parameters, its R-STDP rule's included (which rule trained the agents)
              "reach_params": asdict(replace(BrainConfig().reach, learning_rule=args.learning_rule))}
    elapsed = time.perf_counter() - t0
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds, "per_seed": per_seed}
    path = _common.write_result(args.out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=per_seed, elapsed_s=elapsed)
    plot(result, args.out)
    m = measured
    _common.print_table([
        (f"test success ({config['test_trials']} trials/seed)", "80.0% (24/30)", _common.fmt_rate(m["test_success"])),
        ("grid success", "clusters fail (fig 4.6)", _common.fmt_rate(m["grid_success"])),
        ("miss distance, cm", "3.55 +- 1.3 (mean, sd)",
         f"median {m['miss_distance_cm_median']:.2f}, mean {m['miss_distance_cm_mean']:.2f} +- {m['miss_distance_cm_std']:.2f} ({m['misses']} misses)"),
        ("reach goal's palm from the tube, cm", "-",
         f"median {m['goal_error_cm']['median']:.1f}, p90 {m['goal_error_cm']['p90']:.1f}; "
         f"worst seed's median {max(m['goal_error_cm']['per_seed_median'], default=float('nan')):.1f}"),
        *[("grid by the goal's elbow branch", "-",
           f"+1: {_fmt_branch(e['+1'])}; -1: {_fmt_branch(e['-1'])}")
          for e in [m["grid_by_elbow"]] if e],
        ("touch events", "200", f"{m['touch_events']:.0f}"),
        ("babbling attempts", "not reported", f"{m['attempts']:.0f} [t95 {m['attempts_ci']['ci_low']:.0f}, {m['attempts_ci']['ci_high']:.0f}]"),
        ("held-out error after training, cm", "SSE ~1.5 (joint units)", f"{m['final_test_error_cm']['mean']:.2f}"),
        *[("agreement: spiking-trained / rate-trained twin", "-",
           _common.fmt_agreement(v))
          for v in m.get("agreement", {}).values()],
    ], f"Reach-to-touch ({args.backend}, {len(seeds)} seeds, {elapsed:.0f} s) -> {path}")
    return result


if __name__ == "__main__":
    _common.script(main)
