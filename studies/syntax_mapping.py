"""The LF / VP-shell mapping of executed episodes (thesis ch. 6: §6.1-6.3, figs 6.10-6.12).

For every kind of episode -- the agent's own learned touch (stage 1), and scripted touch,
grasp + lift, squash, bend down / up, a failed squash (the squash plan carried out as a light
press), and an effect the agent only watched (the lever pushed by an external impulse) --
the agent's circuits observe the episode (V1, the F2/F4 planning window on its own goal,
F1's setpoint, and the STS -> PF -> F5m recognition pathway with attention on the acted-on
object; see ``studies/_executors.py``), `neurocausal.syntax.logical_form` builds its LF from
what happened, and the study

- prints and draws the LF of a successful and a failed episode of each kind (bracketing,
  sentence, tree figure with each head's circuits and time window: fig 6.12);
- tabulates over many episodes that the tree's heads match what the recognition pathway
  reported on the attended object, three ways: (a) the change-of-state head (the inner VP's
  SQUASH / BEND, or its absence) against the pathway's change-of-state reports; (b) the LF's
  lowest V head -- SQUASH / BEND, GRASP, or the contact verb TOUCH / PRESS / PUSH -- is
  confirmed by a report of its kind (MISS: no report), and every reported change of state
  has its head; (c) strict: that head is the pathway's strongest report (effect > grasp >
  touch). The consistency should be 100 %. (c) falls short where a touch plan ends in the
  palmar reflex's grasp: the LF keeps the planned, confirmed TOUCH (heads are read from
  the plan, §6.2) while the pathway's strongest report is the grasp;
- counts how often the plan held (the verb the executor was asked for) was confirmed.

The executor is recorded in the JSON (``executor``, ``--agent``): ``scripted``
(worlds/plans.py: the categories above) or ``trained`` -- the stage-3 causative agent of
`neurocausal.causative`, trained here on the rate twin as ``studies/causative_actions.py``
trains its main learner (200 touches, 600 grasps, 1500 causative attempts in the restricted
area), tested on ``--backend``: it chooses its plan on the tube, the squashable and the lever
(dlPFC's select_plan is what the LF's verb is read from), beside its own stage-1 touch and
the observed bend. ``auto`` (default) takes the trained agent when it is available.

    python studies/syntax_mapping.py --seeds 3 --out docs/results/syntax_mapping
    python studies/syntax_mapping.py --quick --backend rate --seeds 1 --out /tmp/q
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402
import _executors as X  # noqa: E402

from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.stats import pooled_rate, wilson_ci  # noqa: E402
from neurocausal.syntax import EFFECTS, logical_form, render_tree  # noqa: E402

NAME = "syntax_mapping"
THESIS = {
    "lf_heads_match_recognition": 1.0,
    "source": "thesis ch. 6 (§6.2 Knott's sensorimotor reading, fig 6.11; §6.3 VP shells, fig 6.12); "
              "§2.3 and §6.1.5: the intransitive alternation ('the lever bent')",
    "note": "the thesis gives no measured number: the LF is read off the sensorimotor sequence, so its effect "
            "head is by construction what the recognition module reported",
}
# episode categories: (label, runner key, scripted plan)
CATEGORIES = (("touch (agent)", "agent", "touch"), ("touch", "scripted", "touch"), ("grasp", "scripted", "grasp"),
              ("squash", "scripted", "squash"), ("bend down", "scripted", "bend_down"),
              ("bend up", "scripted", "bend_up"), ("failed squash", "scripted", "failed_squash"),
              ("observed bend", "observed", "observed"))
# with the trained causative agent (--agent trained): it chooses its plan on each object
TRAINED_CATEGORIES = (("touch (agent)", "agent", "touch"), ("tube (agent's choice)", "trained", "tube"),
                      ("squashable (agent's choice)", "trained", "squashable"),
                      ("lever (agent's choice)", "trained", "lever"), ("observed bend", "observed", "observed"))
RANK = {"touch": 1, "grasp": 2, "squash": 3, "bend": 3}
LF_KIND_OF_HEAD = {"SQUASH": "squash", "BEND": "bend", "GRASP": "grasp", "TOUCH": "touch", "PRESS": "touch",
                   "PUSH": "touch", "MISS": None}


def _config(quick: bool) -> dict:
    if quick:
        return {"touch_events": 20, "episodes_per_category": 1}
    return {"touch_events": 100, "episodes_per_category": 8}


def lf_report(lf) -> str | None:
    """What the LF says was recognised on the attended object: its lowest V head."""
    return LF_KIND_OF_HEAD.get(lf.heads[-1]) if lf.heads else None


def pathway_report(recognition, target: str, onset: float | None = None) -> str | None:
    """The recognition pathway's verdict on the attended object: its highest-ranked report
    (a change of state > a grasp > a touch); change-of-state reports before ``onset`` (before
    the movement began: not caused by it, §6.3.3) are left out, as the LF leaves them out."""
    reps = recognition.recognised(object=target, attended_only=True)
    reps = [r for r in reps if onset is None or r["kind"] not in EFFECTS or float(r["onset"]) >= onset]
    if not reps:
        return None
    best = max(RANK.get(r["kind"], 0) for r in reps)
    first = min((r for r in reps if RANK.get(r["kind"], 0) == best), key=lambda r: float(r["onset"]))
    return first["kind"]


def pathway_kinds(recognition, target: str, onset: float | None = None) -> set:
    """Every kind the pathway reported on the attended object (change-of-state reports before
    ``onset`` left out, as in `pathway_report`)."""
    reps = recognition.recognised(object=target, attended_only=True)
    return {r["kind"] for r in reps if onset is None or r["kind"] not in EFFECTS or float(r["onset"]) >= onset}


def heads_confirmed(heard: str | None, kinds: set) -> bool:
    """The LF's lowest V head is confirmed by a report of its kind (MISS: no report at all),
    and every change of state the pathway reported has its head in the tree."""
    if heard is None:
        return not kinds
    return heard in kinds and {k for k in kinds if k in EFFECTS} <= {heard}


def _run_one(cat, runner, plan, world, agent, rec, gate, seed_i, k, spiking, learner=None, worlds=None):
    if runner == "trained":
        from neurocausal.worlds import World

        w = worlds.setdefault(plan, World(objects=(plan,)))
        return X.execute_trained(learner, w, plan, seed=seed_i, attempt=k, spiking=spiking)
    if runner == "agent":
        return X.agent_touch(world, agent, rec, gate, seed=seed_i, attempt=k, spiking=spiking)
    if runner == "observed":
        return X.observe_only(world, agent, rec, gate, seed=seed_i, attempt=k)
    return X.execute(plan, world, agent, rec, gate, seed=seed_i, attempt=k, spiking=spiking)


def run(seed: int, quick: bool = False, backend: str = "spiking", codegen: str = "cython", executor: str = "scripted",
        figures: str | None = None) -> dict:
    """All categories for one seed; LF figures of the first success and failure of each
    category into ``figures`` (a folder) when given."""
    cfg = _config(quick)
    t0 = time.perf_counter()
    seeds = SeedTree(seed)
    spiking = backend == "spiking"
    learner, training, categories = None, None, CATEGORIES
    if executor == "trained":
        learner, training = X.train_causative_agent(seed, quick)
        learner.set_backend(backend, codegen)
        agent, rec, gate = learner.agent, learner.recognition, learner.gate
        categories = TRAINED_CATEGORIES
    else:
        agent = X.train_observer(seed, cfg["touch_events"], codegen)
        if spiking:
            agent.brain.set_backend("spiking", codegen=codegen)
        rec, gate = X.make_recognition(seeds, backend, codegen)
    world = X.make_world()
    worlds = {}
    wseeds = seeds.child("worlds")
    episodes, drawn, examples = [], set(), {}
    k = 0
    for cat, runner, plan in categories:
        for j in range(cfg["episodes_per_category"] * (2 if runner == "trained" else 1)):
            tr = _run_one(cat, runner, plan, world, agent, rec, gate, int(wseeds.int_seed(f"{cat}/{j}")), k, spiking,
                          learner, worlds)
            k += 1
            ep = tr.episode
            if ep.outcome == "PHYSICS_ERROR":
                episodes.append({"category": cat, "executor": tr.executor, "outcome": ep.outcome, "consistent": None})
                continue
            lf = logical_form(ep)
            moves = [p.t_start for p in ep.phases(area="F1")]
            said = pathway_report(tr.recognition, tr.target, onset=min(moves) if moves else None)
            heard = lf_report(lf)
            kinds = pathway_kinds(tr.recognition, tr.target, onset=min(moves) if moves else None)
            eff_said = said if said in EFFECTS else None
            eff_heard = heard if heard in EFFECTS else None
            row = {"category": cat, "executor": tr.executor, "plan": tr.plan, "verb": tr.verb, "target": tr.target,
                   "outcome": ep.outcome, "effect": bool(tr.effect), "sentence": lf.sentence, "kind": lf.kind,
                   "heads": list(lf.heads), "lf": lf.bracketed(), "planned": lf.planned, "recognised": lf.recognised,
                   "confirmed": bool(lf.confirmed), "lf_report": heard, "pathway_report": said,
                   "consistent": heard == said, "consistent_effect": eff_heard == eff_said,
                   "heads_confirmed": heads_confirmed(heard, kinds),
                   "pathway_reports": [{"kind": r["kind"], "object": r["object"], "onset": round(float(r["onset"]), 3),
                                        "attended": bool(r["attended"])} for r in tr.recognition.reports],
                   "recognition_circuits": sorted({a for p in lf.root.walk() for a in p.circuits
                                                   if a in ("STS", "PF", "F5m")}),
                   "reward": tr.reward, "placement": [float(v) for v in ep.placement]}
            episodes.append(row)
            status = "success" if tr.effect else "failure"
            key = (cat, status)
            if figures is not None and key not in drawn:
                drawn.add(key)
                slug = "_".join(w for w in "".join(c if c.isalnum() else " " for c in cat.lower()).split()
                                if w not in ("s",))
                path = pathlib.Path(figures) / f"lf_{slug}_{status}.png"
                render_tree(lf, path)
                examples[f"{cat} / {status}"] = {"png": path.name, "sentence": lf.sentence,
                                                 "lf": lf.bracketed(), "lf_annotated": lf.bracketed(annotate=True),
                                                 "lf_dict": lf.to_dict()}
    return {"seed": seed, "backend": backend, "executor": executor, "touch_events": agent.touch_events,
            "training": training, "categories": [c for c, _, _ in categories],
            "episodes": episodes, "examples": examples, "elapsed_s": round(time.perf_counter() - t0, 2)}


def _rate(rows, key) -> dict:
    k = sum(bool(e[key]) for e in rows)
    lo, hi = wilson_ci(k, len(rows)) if rows else (float("nan"), float("nan"))
    return {"rate": k / len(rows) if rows else float("nan"), "successes": k, "trials": len(rows),
            "wilson_low": lo, "wilson_high": hi}


def summarise(per_seed: list) -> dict:
    """Two consistencies: of the change-of-state heads (the inner VP's SQUASH / BEND, or its
    absence, against the pathway's change-of-state reports on the attended object) and of
    every lowest V head (also GRASP and the contact verbs against grasp / touch reports)."""
    rows = [e for r in per_seed for e in r["episodes"] if e.get("consistent") is not None]
    eff = _rate(rows, "consistent_effect")
    allh = _rate(rows, "consistent")
    conf = _rate(rows, "heads_confirmed")
    by_cat = {}
    cats = list(dict.fromkeys(c for r in per_seed for c in r.get("categories", [c for c, _, _ in CATEGORIES])))
    for cat in cats:
        cr = [e for e in rows if e["category"] == cat]
        if not cr:
            continue
        sentences = {}
        for e in cr:
            sentences[e["sentence"]] = sentences.get(e["sentence"], 0) + 1
        by_cat[cat] = {"episodes": len(cr), "consistent": sum(e["consistent"] for e in cr),
                       "consistent_effect": sum(e["consistent_effect"] for e in cr),
                       "heads_confirmed": sum(e["heads_confirmed"] for e in cr),
                       "effect": sum(e["effect"] for e in cr), "confirmed": sum(e["confirmed"] for e in cr),
                       "sentences": sentences}
    per_seed_rows = [[e for e in r["episodes"] if e.get("consistent") is not None] for r in per_seed]
    n = [len(x) for x in per_seed_rows]
    pooled = {}
    if all(n):
        for key in ("consistent_effect", "heads_confirmed", "consistent"):
            pooled[key] = pooled_rate([sum(e[key] for e in x) for x in per_seed_rows], n)
    mismatches = [e for e in rows if not e["consistent"]]
    return {"effect_head_consistency": eff, "all_head_consistency": allh, "heads_confirmed": conf,
            "consistency": eff["rate"], "episodes": len(rows), "pooled": pooled,
            "physics_errors": sum(1 for r in per_seed for e in r["episodes"] if e.get("consistent") is None),
            "by_category": by_cat,
            "mismatches": [{k: e[k] for k in ("category", "sentence", "lf_report", "pathway_report", "pathway_reports")}
                           for e in mismatches[:20]],
            "mismatch_kinds": sorted({f"LF {e['lf_report']} / pathway {e['pathway_report']}" for e in mismatches})}


def plot(result: dict, out_dir) -> list:
    """The consistency table as a figure (episodes per category: LF head = pathway report)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig

    m = result["measured"]["by_category"]
    cats = list(m)
    fig, ax = plt.subplots(figsize=(10, 3.6))
    x = np.arange(len(cats))
    n = np.array([m[c]["episodes"] for c in cats])
    for off, key, col, lab in ((-0.32, "consistent_effect", "tab:green", "effect head = pathway's effect report"),
                               (-0.16, "heads_confirmed", "tab:cyan", "V head confirmed by a report"),
                               (0.0, "consistent", "tab:olive", "V head = pathway's strongest report"),
                               (0.16, "effect", "tab:blue", "intended event happened"),
                               (0.32, "confirmed", "tab:orange", "plan confirmed (LF)")):
        v = np.array([m[c][key] for c in cats])
        ax.bar(x + off, 100 * v / n, 0.15, color=col, label=lab)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{c}\n(n={k})" for c, k in zip(cats, n)], fontsize=7)
    ax.set_ylabel("% of episodes")
    ax.set_ylim(0, 110)
    meas = result["measured"]
    e, a, h = meas["effect_head_consistency"], meas["all_head_consistency"], meas["heads_confirmed"]
    ax.set_title(f"LF heads vs the recognition pathway ({meas['episodes']} episodes, {result['config']['backend']}, "
                 f"executor {result['config']['executor']}):\neffect heads {100 * e['rate']:.1f}% "
                 f"[{100 * e['wilson_low']:.1f}, {100 * e['wilson_high']:.1f}], head confirmed {100 * h['rate']:.1f}% "
                 f"[{100 * h['wilson_low']:.1f}, {100 * h['wilson_high']:.1f}], = strongest {100 * a['rate']:.1f}% "
                 f"[{100 * a['wilson_low']:.1f}, {100 * a['wilson_high']:.1f}] (Wilson 95%)", fontsize=8)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    path = atomic_savefig(fig, pathlib.Path(out_dir) / "consistency.png", dpi=120)
    plt.close(fig)
    return [path]


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, default_seeds=3)
    X.add_agent_option(ap, "who acts: the scripted executor, the trained causative agent (neurocausal.causative), "
                           "or auto (trained if available)")
    args = ap.parse_args(argv)
    _common.check_args(args)
    executor = X.resolve_executor(args.agent)
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    out = pathlib.Path(args.out)
    source = X.source_state()
    t0 = time.perf_counter()
    per_seed = []
    for s in seeds:   # one process: figures of the first seed, brian2 networks built once per seed
        per_seed.append(run(s, quick=args.quick, backend=args.backend, codegen=args.codegen, executor=executor,
                            figures=str(out) if s == seeds[0] else None))
    measured = summarise(per_seed)
    config = {"backend": args.backend, "codegen": args.codegen if args.backend == "spiking" else None,
              "quick": args.quick, "executor": executor, "categories": per_seed[0]["categories"],
              **_config(args.quick)}
    elapsed = time.perf_counter() - t0
    examples = per_seed[0]["examples"]
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds}
    path = _common.write_result(out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=per_seed, elapsed_s=elapsed, extra={"examples": examples, "source": source})
    plot(result, out)
    print(f"\nLogical forms (seed {seeds[0]}, {args.backend}, executor {executor}):")
    for key, ex in examples.items():
        print(f"  {key:<28} \u201c{ex['sentence']}\u201d\n      {ex['lf']}")
    rows = [(f"{c} ({v['episodes']} ep.): effect head / head confirmed / = strongest", "100%",
             f"{v['consistent_effect']} / {v['heads_confirmed']} / {v['consistent']} of {v['episodes']}; "
             f"event happened {v['effect']}/{v['episodes']}; {v['sentences']}")
            for c, v in measured["by_category"].items()]
    for label, key in (("all episodes: effect (SQUASH/BEND) heads", "effect_head_consistency"),
                       ("all episodes: V head confirmed by a report", "heads_confirmed"),
                       ("all episodes: V head = strongest report", "all_head_consistency")):
        c = measured[key]
        rows.append((label, "100% (by construction)",
                     f"{100 * c['rate']:.1f}% ({c['successes']}/{c['trials']}, "
                     f"Wilson [{100 * c['wilson_low']:.1f}, {100 * c['wilson_high']:.1f}])"))
    _common.print_table(rows, f"LF / recognition consistency ({args.backend}, {len(seeds)} seeds, "
                              f"{elapsed:.0f} s) -> {path}")
    return result


if __name__ == "__main__":
    _common.script(main)
