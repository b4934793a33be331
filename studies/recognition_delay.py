"""Stage 3 with a distal reward: causative learning by R-STDP as the recognition of the effect is
delayed (issue 19, item 2; Izhikevich 2007, "Solving the distal reward problem"; thesis §5.1.6
for the stage).

Each seed trains stages 1 and 2 once (rate, as `causative_actions`), then stage 3 in the
restricted area once per condition, from the same stage-2 learner and on the same streams:

* ``cofiring``: the recognised effect's dopamine is released while the plan's components drive
  the causative map's stages (`CausativeMapParams.reward_delay` None);
* ``0.2``, ``0.5``, ``1``, ``2`` s: the plan drives the stages for the reward window and the
  dopamine comes that long after it, so only the eligibility trace (tau_c = 1 s) credits the
  plan.

The causative map learns by ``r-stdp``: on the rate twin as its mean field (``--train-backend
rate``, the default) or in each stage's plastic brian2 network (``--train-backend spiking``).
Tests: each object's afforded plan forced, 30 placements per object (the causative study's
test stream), on the rate twin, beside the constant plan (the mean of the learned plans). The
measure of where learning breaks: the first delay whose squash and bend success falls more
than 5 points below the 0.2 s delay's.

``--extend RECORD.json`` adds conditions to a finished record of these seeds (or more) and settings
(its conditions are taken from it, the new ones run here; each condition depends only on the
seed, so the merged record is the one a run of all of them gives).

    python studies/recognition_delay.py --quick --seeds 1 --out /tmp/q
    python studies/recognition_delay.py --report
    python studies/recognition_delay.py --report --conditions 2 --extend docs/results/recognition_delay/report/recognition_delay.json
"""
from __future__ import annotations

import copy
import pathlib
import sys
import time
from dataclasses import asdict


sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402
import causative_actions as ca  # noqa: E402

from neurocausal.causative import CausativeLearner, CausativeParams, train_causative  # noqa: E402
from neurocausal.circuits.f5_causative import CausativeMapParams  # noqa: E402
from neurocausal.grasp import GraspLearner  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import pooled_rate  # noqa: E402
from neurocausal.training import make_touch_agent, train_touch  # noqa: E402

NAME = "recognition_delay"
CONDITIONS = ("cofiring", "0.2", "0.5", "1", "2")
THESIS = {"note": "not in the thesis (its stage 3 learns at once from the recognised effect); issue 19 "
                  "target: with a 1 s recognition delay, stage-3 success within 5 points of the 0.2 s delay"}
PLACEMENT_STREAMS = {"test": "SeedTree(seed).rng('test_placements') (causative_actions' test stream)",
                     "stage1": "train_touch's default stream (as causative_actions)", "stage2": "SeedTree(seed).child('grasp_restricted')",
                     "stage3": "SeedTree(seed).child('stage3_restricted'), the same for every condition"}


def _config(quick: bool, region: str = "restricted") -> dict:
    c = ca._config(quick)
    full = region == "full"   # the causative study's counts for the full workspace
    return {"touch_events": c["touch_events"], "test_trials": c["test_trials"], "region": region,
            "grasp_attempts": c["full_grasp_attempts" if full else "grasp_attempts"],
            "causative_attempts": c["full_causative_attempts" if full else "causative_attempts"]}


def map_params(condition: str) -> CausativeMapParams:
    """The causative map of one condition: R-STDP, the reward co-firing or ``condition`` s late."""
    if condition not in CONDITIONS:
        from neurocausal.errors import ParameterError

        raise ParameterError("condition", condition, f"one of {CONDITIONS}")
    return CausativeMapParams(learning_rule="r-stdp", reward_delay=None if condition == "cofiring" else float(condition))


def run(seed: int, quick: bool = False, train_backend: str = "rate", codegen: str = "cython",
        region: str = "restricted", conditions=CONDITIONS, **_) -> dict:
    """Every condition for one seed, stages 2-3 and the tests in ``region``. Returns a JSON-able dict."""
    cfg = _config(quick, region)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    stage1 = make_touch_agent(seed, "rate", codegen)
    train_touch(stage1, touch_events=cfg["touch_events"])   # as causative_actions' stage 1
    worlds = ca._worlds()
    rng = seeds.rng("test_placements")
    tests = {k: [worlds[k].sample_placement(rng, "restricted", k) for _ in range(cfg["test_trials"])] for k in ca.KINDS}
    if region == "full":   # the causative study draws the full workspace's tests after the restricted ones
        tests = {k: [worlds[k].sample_placement(rng, "full", k) for _ in range(cfg["test_trials"])] for k in ca.KINDS}
    grasp = ca._stage2(stage1, seed, region, cfg["grasp_attempts"])
    out = {}
    for cond in conditions:
        t1 = time.perf_counter()
        mp = map_params(cond)
        L = CausativeLearner(copy.deepcopy(grasp), ca.KINDS, CausativeParams(), map_params=mp)
        if train_backend == "spiking":
            L.learn_in_spikes(codegen)
        train_causative(L, worlds, seeds.child(f"stage3_{region}"), cfg["causative_attempts"], region)
        untrained = CausativeLearner(GraspLearner(copy.deepcopy(stage1), ca.STAGE2_PARAMS,
                                                  f5_params=ca.STAGE2_F5_PARAMS), ca.KINDS, CausativeParams(),
                                     map_params=mp)
        b = ca._baselines(L, untrained, worlds, tests, 10_000)
        out[cond] = {k: {ACT: [bool(r["success"]) for r in rows] for ACT, rows in
                         ((ca.ACTION[kind], rows) for kind, rows in v.items())}
                     for k, v in b.items() if k in ("learned_forced", "constant_plan")}
        out[cond]["train_s"] = round(time.perf_counter() - t1, 2)
    return {"seed": seed, "train_backend": train_backend, "region": region, "conditions": out,
            "elapsed_s": round(time.perf_counter() - t0, 2)}


def merge_seed(earlier: dict, new: dict) -> dict:
    """One seed's result with ``earlier``'s conditions and ``new``'s (same seed, backend, region)."""
    for key in ("seed", "train_backend", "region"):
        if earlier.get(key) != new[key]:
            raise ValueError(f"seed {new['seed']}: {key} {earlier.get(key)!r} in the extended record, {new[key]!r} here")
    return {**new, "conditions": {**earlier["conditions"], **new["conditions"]},
            "elapsed_s": round(earlier.get("elapsed_s", 0.0) + new["elapsed_s"], 2)}


def summarise(per_seed: list) -> dict:
    """Per condition and action: pooled success (Wilson) of the learned and the constant plan;
    the difference of each delay from 0.2 s (squash and bend pooled); where learning breaks."""
    sweep = {}
    conds = [c for c in CONDITIONS if c in per_seed[0]["conditions"]]
    for cond in conds:
        row = {}
        for which in ("learned_forced", "constant_plan"):
            row[which] = {}
            for act in ("grasp", "squash", "bend"):
                xs = [r["conditions"][cond][which][act] for r in per_seed]
                row[which][act] = pooled_rate([sum(x) for x in xs], [len(x) for x in xs])
            xs = [r["conditions"][cond][which][a] for r in per_seed for a in ("squash", "bend")]
            row[which]["squash_bend"] = pooled_rate([sum(x) for x in xs], [len(x) for x in xs])
        sweep[cond] = row
    ref = sweep["0.2"]["learned_forced"]["squash_bend"]["mean"]
    drop = {c: ref - sweep[c]["learned_forced"]["squash_bend"]["mean"] for c in conds if c not in ("cofiring", "0.2")}
    broken = [c for c in ("0.5", "1", "2") if c in drop and drop[c] > 0.05]
    return {"delay_sweep": sweep, "drop_from_0.2s": drop,
            "within_5_points_at_1s": bool(drop["1"] <= 0.05) if "1" in drop else None,
            "breaks_at_s": float(broken[0]) if broken else None, "detail": {"ref_0.2s_squash_bend": ref}}


def plot(result: dict, out) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig

    out = pathlib.Path(out)
    sweep = result["measured"]["delay_sweep"]
    pairs = [(d, k) for d, k in ((0.2, "0.2"), (0.5, "0.5"), (1.0, "1"), (2.0, "2")) if k in sweep]
    delays, keys = [d for d, _ in pairs], [k for _, k in pairs]
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    for act, colour in (("squash", "tab:blue"), ("bend", "tab:orange"), ("grasp", "tab:green")):
        for which, style in (("learned_forced", "-o"), ("constant_plan", ":x")):
            r = [sweep[k][which][act] for k in keys]
            m = [100 * x["mean"] for x in r]
            lo = [100 * (x["mean"] - x["wilson_low"]) for x in r]
            hi = [100 * (x["wilson_high"] - x["mean"]) for x in r]
            ax.errorbar(delays, m, yerr=[lo, hi], fmt=style, color=colour, capsize=2,
                        label=f"{act} ({'learned' if which == 'learned_forced' else 'constant plan'})")
    ax.set_xscale("log")
    ax.minorticks_off()
    ax.set_xticks(delays)
    ax.set_xticklabels([str(d) for d in delays])
    ax.set_xlabel("recognition delay after the plan window, s")
    ax.set_ylabel("success, % (Wilson 95 %)")
    ax.set_ylim(0, 105)
    ax.set_title(f"Stage 3 by R-STDP, distal reward ({result['config']['train_backend']}-trained, "
                 f"{result['config']['region']}, {len(result['seeds'])} seeds)", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    path = out / "fig_recognition_delay.png"
    atomic_savefig(fig, path)
    plt.close(fig)
    return [path]


def read_extended(path, *, seeds: list, config: dict, conditions: tuple) -> dict:
    """The per-seed results of the earlier record ``path`` that ``--extend`` adds ``conditions``
    to, checked to be of this study, to hold every seed of ``seeds``, the same settings (``config`` without
    its conditions and jobs), and to hold none of ``conditions``. Returns its per-seed results
    (seed -> result), its conditions and the record's own history (``extended_from``)."""
    import json

    from neurocausal.errors import FileFormatError, ParameterError

    path = pathlib.Path(path)
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError("--extend", str(path), "an existing recognition_delay record (JSON)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise FileFormatError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(rec, dict) or rec.get("study") != NAME or not isinstance(rec.get("per_seed"), list):
        raise ParameterError("--extend", str(path), f"a record of the {NAME} study")
    missing = sorted(set(seeds) - {r.get("seed") for r in rec["per_seed"]})
    if missing:   # a record of more seeds is fine: a seed run alone takes its own from it
        raise ParameterError("--extend", str(path), f"a record of the seeds {seeds} (it lacks {missing})")
    ignore = ("conditions", "jobs", "extended_from")
    theirs = {k: v for k, v in rec.get("config", {}).items() if k not in ignore}
    ours = json.loads(json.dumps({k: v for k, v in config.items() if k not in ignore}))
    differ = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
    if differ:
        raise ParameterError("--extend", str(path), f"a record with this run's settings (differs in {', '.join(differ)})")
    both = sorted(set(rec["config"].get("conditions", [])) & set(conditions))
    if both:
        raise ParameterError("--conditions", ",".join(conditions), f"conditions not already in {path.name} ({', '.join(both)} are)")
    if "0.2" not in set(rec["config"].get("conditions", [])) | set(conditions):
        raise ParameterError("--conditions", ",".join(conditions), f"a set with 0.2 (the reference; {path.name} has none)")
    return {"per_seed": {r["seed"]: r for r in rec["per_seed"]}, "conditions": list(rec["config"].get("conditions", [])),
            "extended_from": _steps(rec["config"].get("extended_from"))}


def _steps(history) -> list:
    """A record's ``extended_from`` as a list of steps (None: made in one run; a dict: one step)."""
    return [] if history is None else [history] if isinstance(history, dict) else list(history)


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, train=True)
    ap.add_argument("--region", choices=("restricted", "full"), default="restricted",
                    help="where stages 2-3 train and test (default restricted, thesis §5.1.6; full: the whole "
                         "workspace, where a constant plan fails)")
    ap.add_argument("--conditions", default=",".join(CONDITIONS),
                    help=f"comma-separated subset of {','.join(CONDITIONS)} (must include 0.2, the reference, "
                         "unless --extend's record has it)")
    ap.add_argument("--extend", default=None, metavar="RECORD.json",
                    help="a finished record of the same seeds and settings: run only --conditions and write "
                         "the record of its conditions and these")
    args = ap.parse_args(argv)
    conditions = tuple(c.strip() for c in args.conditions.split(","))
    if not conditions or any(c not in CONDITIONS for c in conditions) or ("0.2" not in conditions and not args.extend):
        from neurocausal.errors import ParameterError

        raise ParameterError("--conditions", args.conditions, f"a comma-separated subset of {CONDITIONS} with 0.2")
    _common.check_args(args)
    args.train_backend = args.train_backend or "rate"
    if args.learning_rule != "rate-outstar":   # the parser's default; this study's rule is fixed
        if args.learning_rule != "r-stdp":
            from neurocausal.errors import ParameterError

            raise ParameterError("--learning-rule", args.learning_rule, "r-stdp (the rule whose delay is swept)")
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    config = {"train_backend": args.train_backend, "learning_rule": "r-stdp", "codegen": args.codegen,
              "tests_backend": "rate", "quick": args.quick, "jobs": args.jobs, "conditions": list(conditions),
              "map_params": asdict(map_params("1")), **_config(args.quick, args.region)}
    earlier = read_extended(args.extend, seeds=seeds, config=config, conditions=conditions) if args.extend else None
    t0 = time.perf_counter()
    per_seed = _common.run_seeds(run, seeds, args.jobs, quick=args.quick, train_backend=args.train_backend,
                                 codegen=args.codegen, region=args.region, conditions=conditions)
    if earlier is not None:
        per_seed = [merge_seed(earlier["per_seed"][r["seed"]], r) for r in per_seed]
        ran = conditions
        conditions = tuple(c for c in CONDITIONS if c in per_seed[0]["conditions"])
        config.update(conditions=list(conditions),
                      # every step of the record's making: the runs it was extended from, then this one
                      extended_from=earlier["extended_from"] + [{"record": str(args.extend),
                                                                "conditions_in_it": earlier["conditions"],
                                                                "conditions_run_here": list(ran)}])
    measured = summarise(per_seed)
    elapsed = time.perf_counter() - t0
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds, "per_seed": per_seed}
    path = _common.write_result(args.out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=per_seed, elapsed_s=elapsed, placement_streams=PLACEMENT_STREAMS)
    plot(result, args.out)
    sw = measured["delay_sweep"]
    _common.print_table([
        (f"{c} {'s' if c != 'cofiring' else ''}: squash / bend / grasp, learned (constant plan)", "-",
         " / ".join(f"{100 * sw[c]['learned_forced'][a]['mean']:.1f}% ({100 * sw[c]['constant_plan'][a]['mean']:.0f})"
                    for a in ("squash", "bend", "grasp")))
        for c in conditions
    ] + [("1 s within 5 points of 0.2 s (squash+bend)", "target", str(measured["within_5_points_at_1s"])),
         ("learning breaks at (first delay > 5 points below 0.2 s)", "-", str(measured["breaks_at_s"]))],
        f"Recognition delay ({args.train_backend}-trained, {args.region}, {len(seeds)} seeds, {elapsed:.0f} s) -> {path}")
    return result


if __name__ == "__main__":
    _common.script(main)
