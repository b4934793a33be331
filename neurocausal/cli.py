"""The ``neurocausal`` command line.

    neurocausal demo [--out DIR] [--seed S]
    neurocausal train --stage touch --seed S --backend rate --touch-events N --out agent.npz [--resume]
    neurocausal train --stage grasp --from agent.npz --attempts N --out grasp.npz [--resume]
    neurocausal evaluate agent.npz --task touch [--placements FILE.json] [--json out.json]
    neurocausal train --stage causative --from grasp.npz --attempts N --out causative.npz [--resume]
    neurocausal evaluate grasp.npz --task grasp [--placements FILE.json] [--json out.json]
    neurocausal evaluate causative.npz --task squash|bend [--placements FILE.json] [--json out.json]
    neurocausal workspace --json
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
no traceback); 3 a stage or task that is not available yet; 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys

EXIT_USAGE = 2
EXIT_NOT_AVAILABLE = 3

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
exit codes: 0 success, 2 bad arguments/parameters/files, 3 stage or task not available yet.
Positions are metres in the vertical plane, relative to the shoulder joint."""


class CLIError(Exception):
    """A user-facing error: printed as one line, exit with ``code``."""

    def __init__(self, message: str, code: int = EXIT_USAGE):
        super().__init__(message)
        self.code = code


def _not_available(kind: str, name: str, available) -> CLIError:
    return CLIError(f"{kind} {name!r} is not available yet (being built); available: {', '.join(available)}",
                    EXIT_NOT_AVAILABLE)


# -- demo ---------------------------------------------------------------------------------------
def _demo(args) -> int:
    # The CLI puts the layers together, so it may import the world (lazily: `import
    # neurocausal` alone must not load pymunk).
    from neurocausal.demo import run

    run(out_dir=args.out, seed=args.seed, animate=not args.no_animation, test_backend=args.backend,
        touch_events=args.touch_events, grasp_attempts=args.grasp_attempts,
        causative_attempts=args.causative_attempts, trials=args.trials, effect_trials=args.effect_trials)
    return 0


# -- train --------------------------------------------------------------------------------------
def _checkpoint_path(out: pathlib.Path) -> pathlib.Path:
    name = out.name[:-4] if out.name.endswith(".npz") else out.name
    return out.with_name(name + ".ckpt.npz")


def _given(value, default):
    return default if value is None else value


def _checkpoint_for(args, out: pathlib.Path):
    """The checkpoint file of this run (None with ``--checkpoint-every 0``), after the
    ``--resume`` rule: an existing checkpoint is continued only with ``--resume``; without
    it, the command refuses to overwrite it (an interrupted run's progress is never lost
    by accident)."""
    if args.checkpoint_every <= 0:
        if args.resume:
            raise CLIError("--resume needs checkpoints (--checkpoint-every K > 0)")
        return None
    ckpt = pathlib.Path(args.checkpoint) if args.checkpoint else _checkpoint_path(out)
    if ckpt.exists():
        if not args.resume:
            raise CLIError(f"{ckpt} exists (an interrupted run's checkpoint): pass --resume to continue from it, "
                           "or remove it to start again")
        print(f"resuming from checkpoint {ckpt}", file=sys.stderr)
    elif args.resume:
        print(f"no checkpoint {ckpt} yet: starting from the beginning", file=sys.stderr)
    return ckpt


def _finish_checkpoint(ckpt, out: pathlib.Path) -> None:
    if ckpt is not None and ckpt.exists() and ckpt.resolve() != out.resolve():
        ckpt.unlink()  # the run finished: its final state is in --out


def _check_low(*bounds) -> None:
    """Each ``(flag, value, low)``: a given ``value`` must be ``>= low``."""
    from neurocausal.errors import ParameterError

    for flag, value, low in bounds:
        if value is not None and value < low:
            raise ParameterError(flag, value, f">= {low}")


def _reject_touch_flags(args, stage: str, takes: str) -> None:
    """The flags of the touch stage are refused by ``--stage stage`` (which takes ``takes``)."""
    given = [k for k, v in {"--touch-events": args.touch_events, "--max-attempts": args.max_attempts,
                            "--training": args.training, "--window": args.window, "--rpe": args.rpe,
                            "--annealing": args.annealing}.items() if v is not None]
    if given:
        raise CLIError(f"{', '.join(given)} belong to the touch stage; --stage {stage} takes {takes}")


def _learner_stage_args(args, stage: str, needs: str, takes: str):
    """The argument checks of ``--stage grasp`` and ``--stage causative`` (which need
    ``--from``: ``needs`` describes what it must hold): the touch-stage flags refused,
    ``--region`` refused unless the stage is causative, the ``>= low`` bounds.

    Returns
    -------
    tuple
        ``(attempts, out, ckpt)``: the attempts to reach (default 1500), the ``--out`` path,
        the checkpoint (`_checkpoint_for`).
    """
    if not args.from_path:
        raise CLIError(f"--stage {stage} needs --from FILE.npz: {needs}")
    _reject_touch_flags(args, stage, takes)
    if stage != "causative" and args.region is not None:
        raise CLIError(f"--region places the objects of --stage causative; the {stage} stage samples the full "
                       "workspace")
    _check_low(("--attempts", args.attempts, 1), ("--checkpoint-every", args.checkpoint_every, 0),
               ("--seed", args.seed, 0))
    attempts = 1500 if args.attempts is None else args.attempts
    out = pathlib.Path(args.out)
    return attempts, out, _checkpoint_for(args, out)


def _save_trained(trained, ckpt, out: pathlib.Path, res: dict) -> str:
    """Save the trained agent or learner to ``out``, drop its checkpoint, and return the
    ``", resumed at attempt K"`` note of the summary line (empty when it did not resume)."""
    from neurocausal.agentfile import save_agent

    save_agent(trained, out)
    _finish_checkpoint(ckpt, out)
    return "" if res["resumed_at"] is None else f", resumed at attempt {res['resumed_at']}"


def _train_touch(args) -> int:
    from neurocausal.agentfile import load_agent
    from neurocausal.training import make_touch_agent, train_touch, touch_world

    if args.touch_events is None:
        raise CLIError("--stage touch needs --touch-events N")
    if args.attempts is not None:
        raise CLIError("--attempts counts grasp attempts (--stage grasp); the touch stage counts --touch-events")
    if args.region is not None:
        raise CLIError("--region places the objects of --stage causative; the touch stage samples the full workspace")
    _check_low(("--touch-events", args.touch_events, 1), ("--max-attempts", args.max_attempts, 1),
               ("--checkpoint-every", args.checkpoint_every, 0), ("--window", args.window, 1), ("--seed", args.seed, 0))
    fresh_only = {"--training": args.training, "--window": args.window, "--rpe": args.rpe,
                  "--annealing": args.annealing}
    out = pathlib.Path(args.out)
    ckpt = _checkpoint_for(args, out)        # before the (slower) agent build
    world = touch_world()
    if args.from_path:
        given = [k for k, v in fresh_only.items() if v is not None]
        if given:
            raise CLIError(f"{', '.join(given)} configure a new agent; an agent given with --from keeps its own")
        agent = load_agent(args.from_path, backend=args.backend, codegen=args.codegen)
    else:
        agent = make_touch_agent(args.seed if args.seed is not None else 0, args.backend or "spiking",
                                 args.codegen or "cython", joint_limits=world.geometry.limits,
                                 training=_given(args.training, "online"), window=_given(args.window, 50),
                                 rpe=_given(args.rpe, "positive"), annealing=_given(args.annealing, "confidence"))
    res = train_touch(agent, touch_events=args.touch_events, seed=args.seed if args.from_path else None,
                      world=world, max_attempts=args.max_attempts, checkpoint=ckpt, every=max(1, args.checkpoint_every),
                      progress=not args.quiet)
    resumed = _save_trained(agent, ckpt, out, res)
    note = "" if res["stopped"] == "touch_events" else f" (stopped at --max-attempts {agent.attempts})"
    print(f"touch: {agent.touch_events} touch events in {agent.attempts} attempts{note} "
          f"(seed {agent.seeds.seed}, {agent.brain.backend}{resumed}, {res['elapsed_s']:.1f} s) -> {out}")
    return 0


def _train_grasp(args) -> int:
    """Stage 2 (thesis §4.3): F5 perturbations of a saved stage-1 reach, random regime."""
    from neurocausal.agentfile import file_kind, load_agent, load_learner
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import train_grasp, touch_world

    attempts, out, ckpt = _learner_stage_args(
        args, "grasp", "a stage-1 agent (neurocausal train --stage touch) or a grasp learner to continue",
        "--attempts N")
    if file_kind(args.from_path) == "grasp_learner":
        learner = load_learner(args.from_path, backend=args.backend, codegen=args.codegen)
    else:
        agent = load_agent(args.from_path, backend=args.backend, codegen=args.codegen)
        if agent.touch_events == 0:
            print(f"warning: {args.from_path} has no touch events (an untrained reach)", file=sys.stderr)
        learner = GraspLearner(agent)
    res = train_grasp(learner, attempts=attempts, seed=args.seed, world=touch_world("tube"), checkpoint=ckpt,
                      every=max(1, args.checkpoint_every), progress=not args.quiet)
    resumed = _save_trained(learner, ckpt, out, res)
    print(f"grasp: {learner.stable_grasps} stable grasps ({learner.grasps} grasps) in {learner.attempts} attempts "
          f"(seed {learner.agent.seeds.seed}, {learner.brain.backend}{resumed}, {res['elapsed_s']:.1f} s) -> {out}")
    return 0


def _train_causative(args) -> int:
    """Stage 3 (thesis ch. 5): causative actions learned from their recognised effects."""
    from neurocausal.agentfile import file_kind, load_causative, load_learner
    from neurocausal.causative import CausativeLearner
    from neurocausal.training import OBJECT_KINDS, train_causative_stage

    attempts, out, ckpt = _learner_stage_args(
        args, "causative", "a grasp learner (neurocausal train --stage grasp) or a causative learner to continue",
        "--attempts N and --region")
    region = args.region or "restricted"
    kind = file_kind(args.from_path)
    if kind == "agent":
        raise CLIError(f"{args.from_path}: a stage-1 agent; stage 3 builds on a grasp learner "
                       "(neurocausal train --stage grasp --from it first)")
    if kind == "causative_learner":
        learner = load_causative(args.from_path, backend=args.backend, codegen=args.codegen)
    else:
        learner = CausativeLearner(load_learner(args.from_path, backend=args.backend, codegen=args.codegen),
                                   OBJECT_KINDS)
    res = train_causative_stage(learner, attempts=attempts, seed=args.seed, region=region, checkpoint=ckpt,
                                every=max(1, args.checkpoint_every), progress=not args.quiet)
    resumed = _save_trained(learner, ckpt, out, res)
    print(f"causative: {res['afforded']} afforded actions achieved in {learner.attempts} attempts ({region} area; "
          f"seed {learner.agent.seeds.seed}, {learner.brain.backend}{resumed}, {res['elapsed_s']:.1f} s) -> {out}")
    return 0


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


def _task_record(task, learner, per) -> tuple[dict, str]:
    """The task's own entries of the evaluation record, and the tail of its printed line."""
    if task == "touch":
        misses = [p["miss_distance_m"] for p in per if not p["success"] and p["miss_distance_m"] is not None]
        mean = 100 * sum(misses) / len(misses) if misses else None
        tail = "" if not misses else f"; misses {mean:.2f} cm from the target on average"
        return {"miss_distance_cm_mean": mean}, tail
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
    placements = _task_placements(args, obj)   # checked before the (slower) agent load
    learner = getattr(agentfile, spec["load"])(args.agent, backend=args.backend, codegen=args.codegen)
    agent = getattr(learner, "agent", learner)
    seed = agent.seeds.seed if args.seed is None else args.seed
    if placements is None:
        placements = sample_placements(args.trials or 30, seed, region=args.region, kind=obj or "tube")
    per = evaluate(learner, placements, progress=not args.quiet,
                   desc="grasp test trials" if task == "grasp" else "test trials")
    n, k = len(per), sum(p["success"] for p in per)
    lo, hi = wilson_ci(k, n)
    extra, tail = _task_record(task, learner, per)
    sampled = {"sampled": "full" if args.region is None else args.region, "seed": seed}
    record = {"task": task, "trials": n, "success_rate": k / n, "successes": k, "success_wilson95": [lo, hi],
              **({"success": spec["success"]} if spec["success"] else {}), **extra, "per_placement": per,
              "agent": str(args.agent), "backend": learner.brain.backend,
              "placements": str(args.placements) if args.placements else sampled,
              **_trained_counts(task, learner), "versions": versions()}
    if args.json:
        atomic_write_json(args.json, record)
    what = "stable grasps" if task == "grasp" else "successes"
    print(f"{task}: {k}/{n} {what} ({100 * k / n:.1f}%, Wilson 95% [{100 * lo:.1f}, {100 * hi:.1f}]){tail}"
          + (f" -> {args.json}" if args.json else ""))
    return 0


# -- workspace ----------------------------------------------------------------------------------
def _workspace(args) -> int:
    import numpy as np

    from neurocausal.training import touch_world

    world = touch_world()
    polys = {r: world.workspace(r) for r in ("full", "restricted")}
    if args.json:
        print(json.dumps({r: p.tolist() for r, p in polys.items()}))
        return 0
    for r, p in polys.items():
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * abs(float(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))
        print(f"{r:<10} {len(p)} vertices, x [{x.min():.3f}, {x.max():.3f}] m, y [{y.min():.3f}, {y.max():.3f}] m, "
              f"area {area:.4f} m^2")
    print("(metres from the shoulder joint; --json for the polygons)")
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


# -- parser -------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The ``neurocausal`` argument parser: one sub-command per job (demo, train, evaluate,
    workspace, probe, study), each with its own ``--help`` and examples."""
    from neurocausal import __version__


    def fmt(prog):
        return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)
    ap = argparse.ArgumentParser(prog="neurocausal", description=_DESCRIPTION, epilog=_EPILOG, formatter_class=fmt)
    ap.add_argument("--version", action="version", version=f"neurocausal {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND", title="commands")

    demo = sub.add_parser("demo", help="run the main job on the embedded defaults", formatter_class=fmt,
                          description="Run the main job on the embedded defaults.")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.add_argument("--seed", type=int, default=0, help="root seed (default: 0)")
    demo.add_argument("--no-animation", action="store_true", help="skip writing GIFs")
    demo.add_argument("--backend", choices=("spiking", "rate"), default="spiking",
                      help="realisation of the test trials (default spiking; training uses the rate twin)")
    demo.add_argument("--touch-events", type=int, default=200, help="touch events of stage-1 training (default 200)")
    demo.add_argument("--grasp-attempts", type=int, default=600, help="stage-2 grasp attempts (default 600)")
    demo.add_argument("--causative-attempts", type=int, default=1500,
                      help="stage-3 attempts on tube, squashable and lever (default 1500)")
    demo.add_argument("--trials", type=int, default=30, help="test trials of stages 1 and 2 (default 30)")
    demo.add_argument("--effect-trials", type=int, default=10,
                      help="stage-3 test trials per object, restricted area (default 10)")
    demo.set_defaults(func=_demo)

    tr = sub.add_parser(
        "train", help="train an agent on a stage and save it to one .npz file", formatter_class=fmt,
        description="Train an agent on a stage and save it to one .npz file.\n\n"
                    "touch (thesis §4.2): motor babbling until the agent has --touch-events touches in\n"
                    "total.\n"
                    "grasp (thesis §4.3): F5 perturbations of the reach of a saved agent (--from), at\n"
                    "random placements, until --attempts grasp attempts in total (random regime of\n"
                    "table 4.2). Saves a stage-2 learner (agent file format 2).\n"
                    "causative (thesis ch. 5): on a saved grasp learner (--from), attempts on a tube, a\n"
                    "squashable and a lever in --region; plans are labelled with the effect they caused.\n\n"
                    "A checkpoint (<out>.ckpt.npz: the agent with its generators and counters) is written\n"
                    "every --checkpoint-every attempts. After an interruption, run the same command with\n"
                    "--resume: it continues from the last checkpoint (losing at most one interval) and\n"
                    "ends with the agent an uninterrupted run makes.",
        epilog="examples:\n  neurocausal train --stage touch --backend rate --touch-events 200 --out touch.npz\n"
               "  neurocausal train --stage grasp --from touch.npz --attempts 1500 --out grasp.npz\n"
               "  neurocausal train --stage grasp --from touch.npz --attempts 1500 --out grasp.npz --resume")
    tr.add_argument("--stage", required=True, choices=tuple(TRAIN_STAGES),
                    help="stage to train (available now: "
                         + ", ".join(k for k, v in TRAIN_STAGES.items() if v is not None) + ")")
    tr.add_argument("--seed", type=int, default=None,
                    help="root seed of a new agent (default 0); with --from, the seed of the world stream "
                         "(default: the agent's own)")
    tr.add_argument("--backend", choices=("spiking", "rate"), default=None,
                    help="realisation: spiking (brian2, the model; default) or rate (numpy twin, fast); "
                         "with --from, default the agent's")
    tr.add_argument("--codegen", choices=("cython", "numpy"), default=None,
                    help="brian2 code generation target of the spiking realisation (default cython)")
    tr.add_argument("--touch-events", type=int, default=None, metavar="N",
                    help="touch stage: train until the agent has N touch events in total (thesis: 200)")
    tr.add_argument("--max-attempts", type=int, default=None, metavar="N",
                    help="touch stage: stop after N attempts in total (default max(20 x touch events, 1000))")
    tr.add_argument("--attempts", type=int, default=None, metavar="N",
                    help="grasp / causative stage: train until N attempts of that stage in total (default 1500)")
    tr.add_argument("--region", choices=("restricted", "full"), default=None,
                    help="causative stage: where objects are placed (default restricted, thesis §5.1.6)")
    tr.add_argument("--out", required=True, metavar="FILE.npz", help="where to save the trained agent")
    tr.add_argument("--from", dest="from_path", default=None, metavar="FILE.npz",
                    help="continue training a saved agent (grasp: the stage-1 agent to build on)")
    tr.add_argument("--checkpoint-every", type=int, default=100, metavar="K",
                    help="write a checkpoint every K attempts (default 100; 0: none)")
    tr.add_argument("--checkpoint", default=None, metavar="FILE.npz",
                    help="checkpoint file (default: <out>.ckpt.npz; removed when the run finishes)")
    tr.add_argument("--resume", action="store_true",
                    help="continue from the checkpoint of an interrupted run (start afresh when there is none); "
                         "without it an existing checkpoint is an error, never silently overwritten")
    g = tr.add_argument_group("options of a new agent (as in studies/reach_to_touch.py)")
    g.add_argument("--training", choices=("online", "replay"), default=None,
                   help="learn online from each touch (default) or replay a sliding window (thesis §4.1.1)")
    g.add_argument("--window", type=int, default=None, help="replay window, experiences (default 50)")
    g.add_argument("--rpe", choices=("positive", "signed"), default=None,
                   help="dopamine error: positive-only (thesis blocking, default) or signed")
    g.add_argument("--annealing", choices=("confidence", "global"), default=None,
                   help="exploration noise shrinks with the map's local confidence (default) or globally")
    tr.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    tr.set_defaults(func=_train)

    ev = sub.add_parser(
        "evaluate", help="test a saved agent on a task (no exploration, no learning)", formatter_class=fmt,
        description="Test a saved agent on a task: no exploration, no learning.\n\n"
                    "Placements come from --placements, a JSON list such as\n"
                    '  [{"object": "tube", "x": 0.35, "y": 0.10}, {"object": "lever", "x": 0.2, "y": -0.1}]\n'
                    "(objects: tube, squashable, lever; metres from the shoulder, inside the workspace),\n"
                    "or are sampled: --trials N placements of a tube in --region, from --seed (the study's\n"
                    "test set of that seed).",
        epilog="examples:\n  neurocausal evaluate agent.npz --task touch --trials 30 --json touch.json\n"
               "  neurocausal evaluate grasp.npz --task grasp --placements tubes.json --json grasp.json")
    ev.add_argument("agent", metavar="AGENT.npz", help="a saved agent (neurocausal train --out)")
    ev.add_argument("--task", required=True, choices=tuple(EVAL_TASKS),
                    help="task (available now: " + ", ".join(k for k, v in EVAL_TASKS.items() if v is not None)
                         + "); grasp needs a stage-2 file, success = a stable grasp")
    ev.add_argument("--placements", default=None, metavar="FILE.json", help="placements to test")
    ev.add_argument("--trials", type=int, default=None, metavar="N",
                    help="number of sampled placements (default 30, as thesis table 4.1)")
    ev.add_argument("--region", choices=("full", "restricted"), default="full",
                    help="region of sampled placements (default full)")
    ev.add_argument("--seed", type=int, default=None, help="seed of sampled placements (default: the agent's)")
    ev.add_argument("--backend", choices=("spiking", "rate"), default=None,
                    help="run on this realisation (default: the agent's)")
    ev.add_argument("--codegen", choices=("cython", "numpy"), default=None, help="brian2 code generation target")
    ev.add_argument("--json", default=None, metavar="OUT.json",
                    help='write {"task", "trials", "success_rate", "per_placement": [...], ...}')
    ev.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    ev.set_defaults(func=_evaluate)

    ws = sub.add_parser("workspace", help="the workspace and the restricted area as polygons", formatter_class=fmt,
                        description="The full reachable workspace and the restricted area (thesis §5.1.6) as "
                                    "polygons, metres from the shoulder joint.")
    ws.add_argument("--json", action="store_true", help='print {"full": [[x, y], ...], "restricted": [[x, y], ...]}')
    ws.set_defaults(func=_workspace)

    pr = sub.add_parser("probe", help="record what each area did in one reach of a saved agent", formatter_class=fmt,
                        description="One test reach of a saved agent through the spiking realisation: spike trains\n"
                                    "of V1, F2/F4 and its inhibitory pool, binned rates, F1 and VTA signals, aligned to\n"
                                    "the episode's phases (probe.npz) and plotted (raster, rates, F2/F4 snapshot, wiring).",
                        epilog="example:\n  neurocausal probe agent.npz --out probe/ --x 0.38 --y 0.05")
    pr.add_argument("agent", metavar="AGENT.npz", help="a saved agent (neurocausal train)")
    pr.add_argument("--out", default="probe", help="output folder (default: probe/)")
    pr.add_argument("--seed", type=int, default=0, help="world seed (placement when --x/--y are not given)")
    pr.add_argument("--x", type=float, default=None, help="tube placement x, m from the shoulder")
    pr.add_argument("--y", type=float, default=None, help="tube placement y, m from the shoulder")
    pr.add_argument("--codegen", choices=("cython", "numpy"), default=None, help="brian2 code generation target")
    pr.set_defaults(func=_probe)

    st = sub.add_parser("study", help="run a studies/ script (thesis tables and figures)", formatter_class=fmt,
                        description="Run studies/NAME.py with the remaining arguments (its own --help lists them).\n"
                                    "Without NAME, list the studies. Needs a source checkout (or NEUROCAUSAL_STUDIES).",
                        epilog="example:\n  neurocausal study reach_to_touch --quick --backend rate --seeds 2 --out /tmp/q")
    st.add_argument("name", nargs="?", default=None, metavar="NAME", help="study name, e.g. reach_to_touch")
    st.add_argument("args", nargs=argparse.REMAINDER, metavar="ARGS", help="arguments passed to the study")
    st.set_defaults(func=_study)
    return ap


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
    from neurocausal.errors import FileFormatError, ParameterError

    from neurocausal.sweep import one_blas_thread

    args = build_parser().parse_args(argv)
    try:
        with one_blas_thread():
            return args.func(args)
    except CLIError as err:
        print(f"neurocausal {args.command}: error: {err}", file=sys.stderr)
        return err.code
    except (ParameterError, FileFormatError, FileNotFoundError) as err:
        # Bad input, not a bug: one line, no traceback.
        print(f"neurocausal {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # stdout closed early (`| head`): not an error of ours; silence the flush at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print(f"neurocausal {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
