"""The README's main job: learn to reach and touch, show what was learned, and what it means.

``neurocausal demo`` (on the embedded defaults, a few minutes):

1. stage 1 (thesis §4.2): motor babbling until 200 touch events, learned by the rate twin
   (seconds) — the weights are shared with the spiking realisation;
2. 30 test trials at new random placements through the *spiking* realisation (brian2), with
   the thesis's table 4.1 beside what was measured;
3. a GIF of a learned reach, and the LF / VP-shell tree of that episode (thesis ch. 6);
4. GIFs of the world's scripted plans (grasp and lift, squash, bend), the affordances that
   the later stages learn;
5. the trained agent saved to ``agent.npz`` and a ``demo.json`` summary.

Later stages (grasp, causative) join the demo as they reach their targets.
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np

THESIS_TOUCH = {"test_success_rate": 0.80, "miss_distance_cm": 3.55}


def run(out_dir="out/demo", seed: int = 0, *, touch_events: int = 200, trials: int = 30,
        test_backend: str = "spiking", codegen: str = "cython", animate: bool = True,
        progress: bool | None = None) -> dict:
    """Run the demo and return its JSON-able summary (also written to ``out_dir/demo.json``)."""
    from neurocausal.agentfile import save_agent
    from neurocausal.io import atomic_write_json
    from neurocausal.stats import wilson_ci
    from neurocausal.syntax import logical_form, render_tree
    from neurocausal.training import evaluate_touch, make_touch_agent, sample_placements, train_touch, touch_world
    from neurocausal.versions import versions

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    progress = sys.stderr.isatty() if progress is None else progress
    say = (lambda *a: print(*a, file=sys.stderr, flush=True))
    t0 = time.perf_counter()

    say(f"[1/5] stage 1: babbling until {touch_events} touch events (rate twin) ...")
    agent = make_touch_agent(seed, backend="rate")
    train_touch(agent, touch_events=touch_events, seed=seed, progress=progress)
    t_train = time.perf_counter() - t0
    say(f"      {agent.touch_events} touch events in {agent.attempts} attempts, {t_train:.0f} s")

    if test_backend == "spiking":
        say("[2/5] test trials through the spiking realisation (brian2 compiles on first use, ~1 min) ...")
    else:
        say("[2/5] test trials (rate twin) ...")
    agent.brain.set_backend(test_backend, codegen=codegen)
    results = evaluate_touch(agent, sample_placements(trials, seed), progress=progress)
    wins = sum(r["success"] for r in results)
    misses = [100 * r["miss_distance_m"] for r in results if not r["success"] and np.isfinite(r["miss_distance_m"])]
    lo, hi = wilson_ci(wins, len(results))

    say("[3/5] a learned reach and its logical form ...")
    world = touch_world("tube")
    ep = None
    for k in range(50):
        world.record_every = 2 if animate else 0
        world.reset(seed=90_000 + seed * 100 + k)
        ep = agent.attempt_touch(world, "tube", learn=False, explore=False)
        if ep.success:
            break
    files = {}
    if animate and world.snapshots:
        from neurocausal.worlds.render import write_gif

        files["learned_reach_gif"] = str(write_gif(world.snapshots, str(out / "learned_reach.gif"), fps=16,
                                                   title=f"learned reach ({test_backend})"))
    lf = logical_form(ep) if ep is not None and ep.success else None
    if lf is not None:
        files["lf_tree_png"] = str(render_tree(lf, out / "lf_touch.png", title=lf.sentence))

    say("[4/5] the world's scripted plans (grasp, squash, bend) ...")
    from neurocausal.worlds.demo import run_demo as scripted

    plans = scripted(out_dir=str(out / "scripted"), seed=seed, animate=animate, trials_per_plan=1)

    say("[5/5] saving the agent ...")
    files["agent"] = str(save_agent(agent, out / "agent.npz"))
    summary = {
        "stage1": {"touch_events": agent.touch_events, "attempts": agent.attempts,
                   "training_realisation": "rate", "test_realisation": test_backend,
                   "test_trials": len(results), "test_successes": wins,
                   "test_success_rate": wins / len(results), "wilson95": [lo, hi],
                   "miss_distance_cm": misses},
        "thesis": THESIS_TOUCH,
        "logical_form": {"sentence": lf.sentence, "bracketed": lf.bracketed()} if lf is not None else None,
        "scripted_plans": {"success_rate": plans["success_rate"],
                           "trials": [{"plan": t["plan"] if "plan" in t else None, "success": t["success"]}
                                      for t in plans["trials"]]},
        "files": files,
        "seed": seed,
        "versions": versions(),
        "elapsed_s": round(time.perf_counter() - t0, 1),
    }
    atomic_write_json(out / "demo.json", summary)

    miss = f"{np.mean(misses):.2f} cm (n={len(misses)})" if misses else "no misses"
    print("\nneurocausal demo: reach-to-touch (thesis table 4.1)")
    print(f"  {'':32s} {'thesis':>10s}   measured")
    print(f"  {'touch events of training':32s} {'200':>10s}   {agent.touch_events} ({agent.attempts} babbling attempts)")
    print(f"  {'test success':32s} {'80 %':>10s}   {100 * wins / len(results):.1f} % of {len(results)} "
          f"(Wilson 95 % [{100 * lo:.1f}, {100 * hi:.1f}], {test_backend})")
    print(f"  {'distance in unsuccessful trials':32s} {'3.55 cm':>10s}   {miss}")
    if lf is not None:
        print(f"\n  LF of a learned reach: {lf.bracketed()}\n  surface form: \"{lf.sentence}\"")
    print(f"\n  scripted plans (grasp, squash, bend, touch): {100 * plans['success_rate']:.0f} % achieved their event")
    print(f"  wrote {out}/ (demo.json, agent.npz, GIFs, lf_touch.png) in {summary['elapsed_s']:.0f} s")
    return summary
