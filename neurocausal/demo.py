"""The README's main job: the whole curriculum -- touch, grasp, causative actions -- and what it means.

``neurocausal demo`` (on the embedded defaults; about 2 minutes on 2 cores, nothing to compile:
the spiking tests use brian2's numpy target; ``--full`` tests 30 / 30 / 10 per object trials on
the Cython target, about 7 minutes with a warm cache):

1. stage 1 (thesis §4.2): motor babbling until 200 touch events;
2. stage 2 (§4.3): reach-to-grasp by perturbing the learned reach (F5), random placements;
3. stage 3 (ch. 5, §5.1.6): causative actions on the tube, the squashable and the lever in
   the restricted area, rewarded by the attended, recognised effect (STS -> PF -> F5m);
4. test trials of every stage through the chosen realisation (spiking by default: brian2,
   weights shared with the rate twin that trained them), the thesis's tables 4.1, 4.2 and
   5.1 beside what was measured, with Wilson 95 % intervals;
5. a GIF of each learned action (touch, grasp, squash, bend) and the LF / VP-shell tree of
   one causative episode (thesis ch. 6, fig 6.12);
6. the trained agents saved (``agent.npz`` stage 1, ``grasp.npz`` stage 2, ``causative.npz``
   stage 3) and a ``demo.json`` summary with seeds, versions and realisations.

Training runs on the rate twin (seconds per thousand attempts); the studies in
``studies/`` are the full, multi-seed measurements.
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np

THESIS = {"touch": {"test_success_rate": 0.80, "miss_distance_cm": 3.55},
          "grasp": {"random_success_rate": 0.25, "grid_success_rate": 0.50},
          "causative_restricted": {"grasp": 0.867, "squash": 0.933, "bend": 0.733}}
KINDS = ("tube", "squashable", "lever")
ACTION = {"tube": "grasp", "squashable": "squash", "lever": "bend"}


def _rate(rows, key="success") -> dict:
    from neurocausal.stats import wilson_ci

    k, n = int(sum(bool(r[key]) for r in rows)), len(rows)
    lo, hi = wilson_ci(k, n)
    return {"successes": k, "trials": n, "rate": k / n if n else float("nan"), "wilson95": [lo, hi]}


def _fmt(d: dict) -> str:
    lo, hi = d["wilson95"]
    return f"{100 * d['rate']:.1f} % of {d['trials']} [{100 * lo:.0f}, {100 * hi:.0f}]"


def _gif(world, out, name, title, files):
    from neurocausal.worlds.render import ffmpeg_available, write_gif, write_mp4

    if world.snapshots:
        # 480 px wide with a 10 cm scale bar (readable on a screen); an MP4 too when ffmpeg is here
        files[f"{name}_gif"] = str(write_gif(world.snapshots, str(out / f"{name}.gif"), fps=16, title=title,
                                             width_px=480, scale_bar=0.1))
        if ffmpeg_available():
            mp4 = write_mp4(world.snapshots, str(out / f"{name}.mp4"), fps=16, title=title, width_px=480,
                            scale_bar=0.1)
            if mp4:
                files[f"{name}_mp4"] = str(mp4)


def run(out_dir="out/demo", seed: int = 0, *, touch_events: int = 200, grasp_attempts: int = 600,
        causative_attempts: int = 1500, trials: int = 30, effect_trials: int = 10, test_backend: str = "spiking",
        codegen: str = "cython", animate: bool = True, progress: bool | None = None) -> dict:
    """Run the demo and return its JSON-able summary (also written to ``out_dir/demo.json``).

    Parameters
    ----------
    out_dir : path
        Where the GIFs, LF trees, agent files and ``demo.json`` go.
    seed : int
        Root of every seed (world, exploration, spikes).
    touch_events, grasp_attempts, causative_attempts : int
        Training budgets of stages 1, 2 and 3 (rate twin).
    trials : int
        Test trials of stages 1 and 2 (random placements over the full workspace).
    effect_trials : int
        Stage-3 test trials per object, restricted area (the agent chooses the action).
    test_backend : "spiking" | "rate"
        The realisation of the test trials.
    """
    from neurocausal.errors import ParameterError, check_int
    from neurocausal.io import atomic_write_json

    for name, v, low in (("touch_events", touch_events, 1), ("grasp_attempts", grasp_attempts, 1),
                         ("causative_attempts", causative_attempts, 1), ("trials", trials, 1),
                         ("effect_trials", effect_trials, 1)):
        check_int(name, v, low=low)
    if test_backend not in ("spiking", "rate"):
        raise ParameterError("test_backend", test_backend, "'spiking' or 'rate'")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    progress = sys.stderr.isatty() if progress is None else progress
    t0 = time.perf_counter()
    timing, files = {}, {}
    agent, g, causative = _train_stages(out, seed, touch_events, grasp_attempts, causative_attempts, progress,
                                        timing, files)
    touch_agent, results = _test_stages(out, seed, causative, trials, effect_trials, test_backend, codegen,
                                        progress, timing)
    lfs = _show_episodes(out, seed, touch_agent, causative, test_backend, animate, files)
    _say("[6/6] writing demo.json ...")
    touch, misses, grasp_res, effects, choice = results
    summary = {
        "stage1": {"touch_events": agent.touch_events, "training_realisation": "rate",
                   "test_realisation": test_backend, "test_trials": touch["trials"],
                   "test_successes": touch["successes"], "test_success_rate": touch["rate"],
                   "wilson95": touch["wilson95"], "miss_distance_cm": misses},
        "stage2": {"attempts": g["attempts"], "stable_grasps_in_training": g["stable_grasps"],
                   "test": grasp_res, "regime": "random placements, full workspace"},
        "stage3": {"attempts": causative.attempts, "region": "restricted", "test": effects,
                   "choice_accuracy": choice},
        "thesis": THESIS,
        "logical_forms": lfs,
        "files": files,
        "seed": seed,
        "test_realisation": test_backend,
        "codegen": codegen if test_backend == "spiking" else None,
        "timing": timing,
        "versions": _versions(),
        "elapsed_s": round(time.perf_counter() - t0, 1),
    }
    atomic_write_json(out / "demo.json", summary)
    _print_summary(out, seed, summary, results, lfs, trials, effect_trials, test_backend)
    return summary


def _say(*a) -> None:
    print(*a, file=sys.stderr, flush=True)


def _versions() -> dict:
    from neurocausal.versions import versions

    return versions()


def _train_stages(out, seed, touch_events, grasp_attempts, causative_attempts, progress, timing, files):
    """Stages 1-3 on the rate twin, each saved as it ends."""
    from neurocausal.agentfile import save_agent
    from neurocausal.causative import CausativeLearner
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import make_touch_agent, train_causative_stage, train_grasp, train_touch

    t0 = time.perf_counter()
    _say(f"[1/6] stage 1: babbling until {touch_events} touch events (rate twin) ...")
    agent = make_touch_agent(seed, backend="rate")
    train_touch(agent, touch_events=touch_events, seed=seed, progress=progress)
    timing["stage1_train_s"] = round(time.perf_counter() - t0, 1)
    _say(f"      {agent.touch_events} touch events in {agent.attempts} attempts, {timing['stage1_train_s']:.0f} s")
    files["agent"] = str(save_agent(agent, out / "agent.npz"))   # stage 1 alone, before stage 2 refines it

    t = time.perf_counter()
    _say(f"[2/6] stage 2: {grasp_attempts} grasp attempts at random placements (rate twin) ...")
    grasp = GraspLearner(agent)
    g = train_grasp(grasp, attempts=grasp_attempts, seed=seed, progress=progress)
    timing["stage2_train_s"] = round(time.perf_counter() - t, 1)
    _say(f"      {g['stable_grasps']} stable grasps in {g['attempts']} attempts, {timing['stage2_train_s']:.0f} s")
    files["grasp_agent"] = str(save_agent(grasp, out / "grasp.npz"))

    t = time.perf_counter()
    _say(f"[3/6] stage 3: {causative_attempts} causative attempts on tube, squashable, lever (restricted area) ...")
    causative = CausativeLearner(grasp, KINDS)
    r = train_causative_stage(causative, attempts=causative_attempts, seed=seed, region="restricted", progress=progress)
    timing["stage3_train_s"] = round(time.perf_counter() - t, 1)
    _say(f"      {r['afforded']} afforded actions achieved in {r['attempts']} attempts, {timing['stage3_train_s']:.0f} s")
    files["causative_agent"] = str(save_agent(causative, out / "causative.npz"))
    return agent, g, causative


def _test_stages(out, seed, causative, trials, effect_trials, test_backend, codegen, progress, timing):
    """Each stage tested as it was when it ended (stage 2 refines the reach map for
    grasping, and stage 3 goes on teaching F5 with its grasp plans), on ``test_backend``."""
    from neurocausal.agentfile import load_agent, load_learner
    from neurocausal.evaluation import evaluate_effects, evaluate_grasp, evaluate_touch, sample_placements

    t = time.perf_counter()
    if test_backend == "spiking":
        from neurocausal.progress import spiking_notice

        _say(f"[4/6] test trials through the spiking realisation: {spiking_notice(codegen)} ...")
    else:
        _say("[4/6] test trials (rate twin) ...")
    touch_tests = sample_placements(trials, seed)
    causative.set_backend(test_backend, codegen)
    touch_agent = load_agent(out / "agent.npz", backend=test_backend, codegen=codegen)
    touch_rows = evaluate_touch(touch_agent, touch_tests, progress=progress)
    grasp_stage2 = load_learner(out / "grasp.npz", backend=test_backend, codegen=codegen)
    grasp_rows = evaluate_grasp(grasp_stage2, [{"object": "tube", "x": p["x"], "y": p["y"]}
                                               for p in sample_placements(trials, seed + 1)], progress=progress)
    effect_tests = [{"object": k, "x": p["x"], "y": p["y"]} for k in KINDS
                    for p in sample_placements(effect_trials, seed + 2, region="restricted", kind=k)]
    effect_rows = evaluate_effects(causative, effect_tests, progress=progress)
    timing["tests_s"] = round(time.perf_counter() - t, 1)
    misses = [100 * r["miss_distance_m"] for r in touch_rows if not r["success"] and np.isfinite(r["miss_distance_m"])]
    effects = {ACTION[k]: _rate([r for r in effect_rows if r["object"] == k]) for k in KINDS}
    return touch_agent, (_rate(touch_rows), misses, _rate(grasp_rows), effects, _rate(effect_rows, key="chosen_ok"))


def _show_episodes(out, seed, touch_agent, causative, test_backend, animate, files) -> dict:
    """One learned episode of each action: its GIF and its LF tree."""
    from neurocausal.errors import ParameterError
    from neurocausal.syntax import logical_form, render_tree
    from neurocausal.training import _reset_in_region, touch_world

    _say("[5/6] one learned episode of each action, its animation and logical form ...")
    shown = {}
    w = touch_world("tube")
    w.record_every = 2 if animate else 0
    for k in range(30):
        w.reset(seed=90_000 + seed * 100 + k)
        ep = touch_agent.attempt_touch(w, "tube", learn=False, explore=False)
        if ep.success:
            shown["touch"] = ep
            if animate:
                _gif(w, out, "learned_touch", f"learned touch ({test_backend})", files)
            break
    for kind in KINDS:
        w = touch_world(kind)
        w.record_every = 2 if animate else 0
        for k in range(30):
            _reset_in_region(w, kind, 91_000 + seed * 100 + k, "restricted")
            ep = causative.attempt(w, kind, learn=False, explore=False, stage="test")
            if ep.success and ep.plan == ACTION[kind]:
                shown[ACTION[kind]] = ep
                if animate:
                    _gif(w, out, f"learned_{ACTION[kind]}", f"learned {ACTION[kind]} ({test_backend})", files)
                break
    lfs = {}
    for action, ep in shown.items():
        try:
            lf = logical_form(ep)
        except ParameterError:
            continue
        lfs[action] = {"sentence": lf.sentence, "bracketed": lf.bracketed()}
        if action in ("squash", "touch") or (action == "bend" and "squash" not in shown):
            files[f"lf_{action}_png"] = str(render_tree(lf, out / f"lf_{action}.png", title=lf.sentence))
    return lfs


def _print_summary(out, seed, summary, results, lfs, trials, effect_trials, test_backend) -> None:
    touch, misses, grasp_res, effects, choice = results
    miss = f"{np.mean(misses):.2f} cm (n={len(misses)})" if misses else "no misses"
    rows = [
        ("stage 1: touch test success", "80 %", _fmt(touch)),
        ("        miss distance", "3.55 cm", miss),
        ("stage 2: stable grasps, random regime", "25 %", _fmt(grasp_res)),
        ("stage 3: grasp (tube, restricted)", "86.7 %", _fmt(effects["grasp"])),
        ("        squash (squashable)", "93.3 %", _fmt(effects["squash"])),
        ("        bend (lever)", "73.3 %", _fmt(effects["bend"])),
        ("        right action chosen from shape", "-", _fmt(choice)),
    ]
    print(f"\nneurocausal demo: the curriculum (seed {seed}; trained on the rate twin, tested {test_backend})")
    print(f"  {'':40s} {'thesis':>8s}   measured (Wilson 95 %)")
    for q, th, m in rows:
        print(f"  {q:40s} {th:>8s}   {m}")
    for action, lf in lfs.items():
        print(f"\n  LF of a learned {action}: {lf['bracketed']}\n  surface form: \"{lf['sentence']}\"")
    print(f"\n  one seed, {trials} / {trials} / {effect_trials} per object test trials; "
          f"studies/ has the multi-seed measurements")
    print(f"\n  outputs ({summary['elapsed_s']:.0f} s), in {out}/:")
    print(f"    {out / 'demo.json'}  (the numbers above, seeds, versions, realisations)")
    for key, path in summary["files"].items():
        print(f"    {path}  ({key.replace('_', ' ')})")
