"""The ``neurocausal`` command line.

    neurocausal demo [--out DIR] [--seed S]
    neurocausal train --stage touch --seed S --backend rate --touch-events N --out agent.npz [--resume]
    neurocausal train --stage grasp --from agent.npz --attempts N --out grasp.npz [--resume]
    neurocausal evaluate agent.npz --task touch [--placements FILE.json] [--json out.json]
    neurocausal train --stage causative --from grasp.npz --attempts N --out causative.npz [--resume]
    neurocausal evaluate grasp.npz --task grasp [--placements FILE.json] [--json out.json]
    neurocausal evaluate causative.npz --task squash|bend [--placements FILE.json] [--json out.json]
    neurocausal workspace --json
    neurocausal world --json
    neurocausal probe agent.npz --out DIR [--x X --y Y]
    neurocausal study NAME [ARGS...]

``demo`` is the README's main job (`neurocausal.demo`): it trains the whole curriculum
(touch, grasp, causative actions) on the rate twin, tests each stage through the spiking
realisation beside the thesis's tables 4.1, 4.2 and 5.1, and writes a GIF of each learned
action and the LF tree of a causative episode.

Stages and tasks slot in through `TRAIN_STAGES` and `EVAL_TASKS`: a name maps to the
function that runs it from the parsed arguments, or to ``None`` while its module is being
built (the command then says "not available yet" and exits with `EXIT_NOT_AVAILABLE`).

Exit codes: 0 success; 2 bad arguments, bad input files or parameters (one line on stderr,
no traceback); 3 a stage or task that is not available yet; 4 a training run that learned
nothing (its file is saved all the same); 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys


_DESCRIPTION = """\
A spiking, biologically grounded model of how an agent learns causative actions
(squash, bend) on top of reach-to-touch and reach-to-grasp (thesis chapters 3-7).
`neurocausal COMMAND --help` describes each command.

examples:
  neurocausal train --stage touch --backend rate --touch-events 200 --out agent.npz
  neurocausal evaluate agent.npz --task touch --trials 30 --json touch.json
  neurocausal workspace --json
  neurocausal study reach_to_touch --quick --backend rate --seeds 2
"""

_EPILOG = """\
exit codes: 0 success, 2 bad arguments/parameters/files, 3 stage or task not available yet,
4 a training run that learned nothing (0 touch events; the file is saved), 130 interrupted.
Positions are metres in the vertical plane, relative to the shoulder joint."""


from neurocausal.cli_parser import (EXIT_NOT_AVAILABLE, EXIT_NOTHING_LEARNED, EXIT_USAGE, CLIError,  # noqa: E402,F401
                                    not_available as _not_available)
from neurocausal.cli_train import _train_causative, _train_grasp, _train_touch  # noqa: E402
from neurocausal.cli_train import _checkpoint_path as _checkpoint_name  # noqa: E402
from neurocausal.cli_train import check_output  # noqa: E402


def _demo(args) -> int:
    # The CLI puts the layers together, so it may import the world (lazily: `import
    # neurocausal` alone must not load pymunk).
    from neurocausal.demo import run

    full = args.full
    run(out_dir=args.out, seed=args.seed, animate=not args.no_animation, test_backend=args.backend,
        codegen=args.codegen or ("cython" if full else "numpy"),
        touch_events=args.touch_events, grasp_attempts=args.grasp_attempts,
        causative_attempts=args.causative_attempts,
        trials=args.trials if args.trials is not None else (30 if full else 20),
        effect_trials=args.effect_trials if args.effect_trials is not None else (10 if full else 5))
    return 0


# -- train --------------------------------------------------------------------------------------
TRAIN_STAGES = {"touch": _train_touch, "grasp": _train_grasp, "causative": _train_causative}


def _train(args) -> int:
    fn = TRAIN_STAGES[args.stage]
    if fn is None:
        raise _not_available("stage", args.stage, [k for k, v in TRAIN_STAGES.items() if v is not None])
    return fn(args)


# -- evaluate -----------------------------------------------------------------------------------
def read_placements(path) -> list:
    """Read and check a placements file: a JSON list of ``{"object", "x", "y"}``.

    Raises
    ------
    neurocausal.errors.ParameterError
        An unknown object, a coordinate that is not a finite number, or a point outside the
        full workspace; the message names the entry.
    FileNotFoundError, neurocausal.errors.FileFormatError
        No file, or not JSON / not a list of objects.
    """
    import math
    import numbers

    from neurocausal.errors import FileFormatError, ParameterError
    from neurocausal.training import OBJECT_KINDS, touch_world

    path = pathlib.Path(path)
    if path.is_dir():
        raise FileFormatError(f"{path}: a folder, not a placements file (a JSON list of {{\"object\", \"x\", \"y\"}})")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such placements file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise FileFormatError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(data, list) or not data:
        raise FileFormatError(f"{path}: expected a non-empty JSON list of {{\"object\", \"x\", \"y\"}} objects")
    world = touch_world()
    out = []
    for i, p in enumerate(data):
        where = f"{path.name}[{i}]"
        if not isinstance(p, dict):
            raise FileFormatError(f"{where}: expected an object {{\"object\", \"x\", \"y\"}}, got {json.dumps(p)}")
        extra = sorted(set(p) - {"object", "x", "y"})
        if extra:
            raise ParameterError(f"{where}", extra, "only the keys 'object', 'x', 'y'")
        if p.get("object") not in OBJECT_KINDS:
            raise ParameterError(f"{where}.object", p.get("object"), f"one of {', '.join(OBJECT_KINDS)}")
        for key in ("x", "y"):
            v = p.get(key)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise ParameterError(f"{where}.{key}", v, "a finite number (m, from the shoulder)")
        if not bool(world.in_region((float(p["x"]), float(p["y"])), "full")):
            raise ParameterError(where, (p["x"], p["y"]), "inside the full workspace (see `neurocausal workspace`)")
        out.append({"object": p["object"], "x": float(p["x"]), "y": float(p["y"])})
    return out


# What `neurocausal evaluate` does per task: the agent file's loader, the object the task is
# about (None: any), what a success is, and what the record adds.
EVAL_TASKS = {
    "touch": {"load": "load_agent", "object": None, "success": None},
    "grasp": {"load": "load_learner", "object": "tube", "success": "stable grasp (lift test, thesis §4.3.4)"},
    "squash": {"load": "load_causative", "object": "squashable",
               "success": "the squash effect on the squashable, with the plan dlPFC selected (thesis table 5.1)"},
    "bend": {"load": "load_causative", "object": "lever",
             "success": "the bend effect on the lever, with the plan dlPFC selected (thesis table 5.1)"},
}
GRASP_OUTCOMES = ("STABLE_GRASP", "UNSTABLE_GRASP", "TOUCH", "NONE", "PHYSICS_ERROR")


def _task_placements(args, obj):
    """The placements file's entries, each checked to be the task's object; None: sample."""
    from neurocausal.errors import ParameterError

    if args.placements and args.trials is not None:
        raise CLIError("--trials samples placements; it cannot be combined with --placements")
    if args.trials is not None and args.trials < 1:
        raise CLIError(f"--trials must be >= 1 (got {args.trials})")
    placements = read_placements(args.placements) if args.placements else None
    for i, p in enumerate((placements or []) if obj else []):
        if p["object"] != obj:
            what = "the graspable object of stage 2" if args.task == "grasp" else f"the object of --task {args.task}"
            raise ParameterError(f"{pathlib.Path(args.placements).name}[{i}].object", p["object"], f"{obj!r} ({what})")
    return placements


def _say_spiking(learner, args) -> None:
    """Before the first spiking run: what it will cost (compilation) and where it is cached."""
    if learner.brain.backend == "spiking" and not getattr(args, "quiet", False):
        from neurocausal.progress import spiking_notice

        print(spiking_notice(args.codegen or learner.brain.config.codegen), file=sys.stderr, flush=True)


def _task_record(task, learner, per) -> tuple[dict, str]:
    """The task's own entries of the evaluation record, and the tail of its printed line."""
    if task == "touch":
        misses = [p["miss_distance_m"] for p in per if not p["success"] and p["miss_distance_m"] is not None]
        mean = sum(misses) / len(misses) if misses else None   # m, as per_placement's miss_distance_m
        tail = "" if not misses else f"; misses {100 * mean:.2f} cm from the target on average"
        return {"miss_distance_m_mean": mean}, tail
    if task == "grasp":
        outcomes = {o: sum(p["outcome"] == o for p in per) for o in GRASP_OUTCOMES}
        return ({"outcomes": outcomes},
                f"; {outcomes['UNSTABLE_GRASP']} unstable, {outcomes['TOUCH']} touches only")
    chosen = sum(p["chosen_ok"] for p in per)
    return {"plan_chosen_rate": chosen / len(per)}, f"; the {task} plan chosen in {chosen}/{len(per)}"


def _trained_counts(task, learner) -> dict:
    if task == "touch":
        return {"touch_events_trained": learner.touch_events}
    if task == "grasp":
        return {"grasp_attempts_trained": learner.attempts, "touch_events_trained": learner.agent.touch_events}
    return {"causative_attempts_trained": learner.attempts}


def _evaluate(args) -> int:
    """Test trials of a saved agent on ``--task`` (no exploration, no learning): touch
    (table 4.1), stable grasps (table 4.2), squash or bend with the plan dlPFC selects
    from the shape (table 5.1)."""
    from neurocausal import agentfile
    from neurocausal.evaluation import evaluate, sample_placements
    from neurocausal.io import atomic_write_json
    from neurocausal.stats import wilson_ci
    from neurocausal.versions import versions

    task = args.task
    spec = EVAL_TASKS[task]
    if spec is None:
        raise _not_available("task", task, [k for k, v in EVAL_TASKS.items() if v is not None])
    obj = spec["object"]
    if args.json:
        check_output(args.json, "--json")
    placements = _task_placements(args, obj)   # checked before the (slower) agent load
    given_world = read_world_arg(args.world)
    learner = getattr(agentfile, spec["load"])(args.agent, backend=args.backend, codegen=args.codegen)
    agent = getattr(learner, "agent", learner)
    _say_spiking(learner, args)
    from neurocausal.training import touch_world, world_config
    from neurocausal.worlds.worldfile import world_to_dict

    wcfg = given_world if given_world is not None else world_config(agent.world_config)
    seed = agent.seeds.seed if args.seed is None else args.seed
    if placements is None:
        placements = sample_placements(args.trials or 30, seed, region=args.region, kind=obj or "tube",
                                       world_config=wcfg)
    worlds = {k: touch_world(k, wcfg) for k in {p["object"] for p in placements}}
    per = evaluate(learner, placements, worlds=worlds, progress=not args.quiet,
                   desc="grasp test trials" if task == "grasp" else "test trials")
    n, k = len(per), sum(p["success"] for p in per)
    lo, hi = wilson_ci(k, n)
    extra, tail = _task_record(task, learner, per)
    sampled = {"sampled": "full" if args.region is None else args.region, "seed": seed}
    record = {"task": task, "trials": n, "success_rate": k / n, "successes": k, "success_wilson95": [lo, hi],
              **({"success": spec["success"]} if spec["success"] else {}), **extra, "per_placement": per,
              "agent": str(args.agent), "backend": learner.brain.backend,
              "placements": str(args.placements) if args.placements else sampled,
              "world": world_to_dict(wcfg), "trained_world": world_to_dict(world_config(agent.world_config)),
              **_trained_counts(task, learner), "versions": versions()}
    if args.json:
        atomic_write_json(args.json, record)
    what = "stable grasps" if task == "grasp" else "successes"
    print(f"{task}: {k}/{n} {what} ({100 * k / n:.1f}%, Wilson 95% [{100 * lo:.1f}, {100 * hi:.1f}]){tail}"
          + (f" -> {args.json}" if args.json else ""))
    return 0


# -- workspace ----------------------------------------------------------------------------------
def _workspace(args) -> int:
    """The workspace's polygons, a figure of them, or ``--sample N`` valid placements."""
    import numpy as np

    from neurocausal.evaluation import sample_placements
    from neurocausal.training import touch_world

    if args.sample is not None and args.sample < 1:
        raise CLIError(f"--sample must be >= 1 (got {args.sample})")
    if args.plot:
        check_output(args.plot, "--plot")
    wcfg = read_world_arg(args.world)
    world = touch_world(config=wcfg)
    polys = {r: world.workspace(r) for r in ("full", "restricted")}
    points = (sample_placements(args.sample, args.seed, region=args.region, kind=args.object, world_config=wcfg)
              if args.sample is not None else None)
    if args.plot:
        _plot_workspace(polys, points, args.plot)
    if points is not None:
        print(json.dumps(points) if args.json else "\n".join(f"{p['object']} x {p['x']:.3f} y {p['y']:.3f}"
                                                             for p in points))
        return 0
    if args.json:
        print(json.dumps({r: p.tolist() for r, p in polys.items()}))
        return 0
    for r, p in polys.items():
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * abs(float(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))
        print(f"{r:<10} {len(p)} vertices, x [{x.min():.3f}, {x.max():.3f}] m, y [{y.min():.3f}, {y.max():.3f}] m, "
              f"area {area:.4f} m^2")
    print("(metres from the shoulder joint; --json for the polygons, --plot FILE.png for a figure)")
    return 0


def _plot_workspace(polys, points, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurocausal.io import atomic_savefig

    fig, ax = plt.subplots(figsize=(5, 5))
    for r, colour in (("full", "#9ecae1"), ("restricted", "#fdae6b")):
        p = polys[r]
        ax.fill(p[:, 0], p[:, 1], color=colour, alpha=0.6, label=f"{r} workspace" if r == "full" else "restricted area")
    ax.plot([0], [0], "ko")
    ax.annotate("shoulder", (0, 0), textcoords="offset points", xytext=(6, 6), fontsize=8)
    if points:
        ax.plot([p["x"] for p in points], [p["y"] for p in points], "k+", label="sampled placements")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, forward)")
    ax.set_ylabel("y (m, up)")
    ax.set_title("Where objects can be placed (m from the shoulder)", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    atomic_savefig(fig, path)
    plt.close(fig)


# -- world --------------------------------------------------------------------------------------
def read_world_arg(path):
    """``--world FILE.json`` as a `WorldConfig` (None when not given); a bad file or key is
    a ParameterError naming it (exit 2, one line)."""
    if path is None:
        return None
    from neurocausal.worlds.worldfile import read_world

    return read_world(path)


def _world(args) -> int:
    """The world's configuration (`neurocausal.worlds.worldfile`), as JSON or as a table."""
    from neurocausal.worlds.worldfile import world_to_dict

    d = world_to_dict(read_world_arg(args.world))
    if args.json:
        print(json.dumps(d, indent=1))
        return 0
    units = {"limits": "rad", "angle": "rad", "tilt": "rad", "mass": "kg", "stiffness": "N/m"}
    for section, keys in d.items():
        for key, v in keys.items():
            unit = next((u for k, u in units.items() if key.endswith(k)), "m")
            if section == "variation":
                unit = "rad (half-range)" if key.endswith(("angle", "tilt")) else "(relative half-range)"
            if section == "lever" and key == "stiffness":
                unit = "N m/rad"
            shown = f"[{v[0]:.4g}, {v[1]:.4g}]" if isinstance(v, list) else f"{v:.4g}"
            print(f"{section + '.' + key:<30} {shown:>18} {unit}")
    print("(neurocausal world --json for the --world FILE.json format)")
    return 0


# -- probe --------------------------------------------------------------------------------------
def _probe(args) -> int:
    """One test reach of a saved agent through the spiking realisation, recorded per area."""
    from neurocausal.agentfile import load_agent
    from neurocausal.probe import plot_raster, plot_rates, plot_snapshot, plot_wiring, probe_attempt
    from neurocausal.training import touch_world

    agent = load_agent(args.agent, codegen=args.codegen)
    world = touch_world("tube")
    options = {}
    if (args.x is None) != (args.y is None):
        raise CLIError("--x and --y go together (a placement of the tube, metres from the shoulder)")
    if args.x is not None:
        options = {"placements": {"tube": (args.x, args.y)}}   # validated by the world
    world.reset(seed=args.seed, options=options)
    p = probe_attempt(agent, world, "tube", codegen=args.codegen)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    p.save_npz(out / "probe.npz")
    plot_raster(p, out / "raster.png")
    plot_rates(p, out / "rates.png")
    plot_snapshot(p, out / "f2f4_snapshot.png")
    plot_wiring(agent.brain, out / "wiring.png")
    files = ("probe.npz", "raster.png", "rates.png", "f2f4_snapshot.png", "wiring.png")
    ep = p.episode
    print(f"probe: {'touched' if ep.success else 'missed'} the tube at {tuple(round(v, 3) for v in ep.placement)}; "
          + ", ".join(f"{a} {len(p.spikes[a][0])} spikes" for a in p.spikes)
          + f" -> {out}/ ({', '.join(files)})")
    return 0


# -- study --------------------------------------------------------------------------------------
def studies_dir() -> pathlib.Path | None:
    """The ``studies/`` folder: ``$NEUROCAUSAL_STUDIES``, else next to the package in a
    source checkout (an editable install); None when not found (e.g. a wheel install)."""
    env = os.environ.get("NEUROCAUSAL_STUDIES")
    if env:
        return pathlib.Path(env)
    import neurocausal

    d = pathlib.Path(neurocausal.__file__).resolve().parent.parent / "studies"
    return d if (d / "_common.py").is_file() else None


def _study_names(d: pathlib.Path) -> list:
    return sorted(p.stem for p in d.glob("*.py") if not p.stem.startswith("_"))


def _study(args) -> int:
    import runpy

    d = studies_dir()
    if d is None or not d.is_dir():
        raise CLIError("the studies/ folder was not found (it is not installed with the package, e.g. "
                       "from a wheel); run from a source checkout (pip install -e .) or set NEUROCAUSAL_STUDIES "
                       "to the folder")
    names = _study_names(d)
    if args.name is None or args.name == "--list":
        print(f"studies in {d}:")
        for n in names:
            print(f"  {n}")
        return 0
    name = args.name[:-3] if args.name.endswith(".py") else args.name
    if name not in names:
        raise CLIError(f"unknown study {args.name!r}; available: {', '.join(names)}")
    script = d / f"{name}.py"
    argv, path = sys.argv, list(sys.path)
    sys.argv = [str(script), *args.args]
    try:
        runpy.run_path(str(script), run_name="__main__")
    except SystemExit as e:  # the study's own argparse (--help, bad arguments)
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    finally:
        sys.argv, sys.path[:] = argv, path
    return 0


def _compile(args) -> int:
    from neurocausal.progress import spiking_notice
    from neurocausal.warm import compile_networks

    print(spiking_notice(args.codegen) + " ...", file=sys.stderr, flush=True)
    res = compile_networks(args.codegen)
    print(f"compile: {res['networks']} spiking networks ready ({args.codegen} target, {res['elapsed_s']:.0f} s)")
    return 0


# -- parser -------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The ``neurocausal`` argument parser: one sub-command per job (demo, train, evaluate,
    workspace, probe, study, compile), each with its own ``--help`` and examples
    (`neurocausal.cli_parser`)."""
    from neurocausal import __version__
    from neurocausal.cli_parser import build_parser as _build

    handlers = {"demo": _demo, "train": _train, "evaluate": _evaluate, "workspace": _workspace, "world": _world,
                "probe": _probe, "study": _study, "compile": _compile}
    return _build(_DESCRIPTION, _EPILOG, __version__, handlers, TRAIN_STAGES, EVAL_TASKS)


def main(argv=None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (the console script exits with it): 0 success, 2 bad arguments,
        parameters or files (one line on stderr, no traceback), 3 a stage or task not
        available yet, 130 interrupted.
    """
    from neurocausal.circuits.body_schema import UntrainedBodySchema
    from neurocausal.errors import FileFormatError, ParameterError

    from neurocausal.sweep import one_blas_thread

    args = build_parser().parse_args(argv)
    try:
        with one_blas_thread():
            return args.func(args)
    except CLIError as err:
        print(f"neurocausal {args.command}: error: {err}", file=sys.stderr)
        return err.code
    except (ParameterError, FileFormatError, FileNotFoundError, UntrainedBodySchema) as err:
        # Bad input, not a bug (an agent file that never saw its hand included): one line.
        print(f"neurocausal {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # stdout closed early (`| head`): not an error of ours; silence the flush at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        hint = ""
        if args.command == "train" and getattr(args, "checkpoint_every", 0) > 0:
            hint = ("; run the same command with --resume to continue from the last checkpoint "
                    f"({args.checkpoint or _checkpoint_name(pathlib.Path(args.out))})")
        print(f"neurocausal {args.command}: interrupted{hint}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
