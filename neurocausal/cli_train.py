"""``neurocausal train``: one stage of the curriculum, with checkpoints, saved to one agent
file (the commands' arguments are checked before any work starts)."""
from __future__ import annotations

import os
import pathlib
import sys

from neurocausal.cli_parser import EXIT_NOTHING_LEARNED, CLIError

# The curriculum's order: a file of a later stage holds what an earlier stage would drop.
STAGE_OF_FILE = {"agent": 1, "grasp_learner": 2, "causative_learner": 3}
STAGE_ORDER = {"touch": 1, "grasp": 2, "causative": 3}
FILE_WORDS = {"agent": "a stage-1 agent", "grasp_learner": "a stage-2 grasp learner",
              "causative_learner": "a stage-3 causative learner"}


def check_output(path, flag: str, *, force: bool = True) -> pathlib.Path:
    """An output file the command will write, checked before any work starts: not a folder,
    its folder exists and is writable, and (unless ``force``) it does not exist yet."""
    out = pathlib.Path(path)
    if out.is_dir():
        raise CLIError(f"{flag} {out} is a folder: give a file name")
    parent = out.parent if str(out.parent) else pathlib.Path(".")
    if not parent.is_dir():
        raise CLIError(f"{flag} {out}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise CLIError(f"{flag} {out}: the folder {parent} is not writable")
    if out.exists() and not force:
        raise CLIError(f"{flag} {out} exists: pass --force to replace it, or choose another name")
    return out


def _check_outputs(args) -> pathlib.Path:
    """``--out`` (refused when it exists, unless ``--force``) and the checkpoint's folder."""
    out = check_output(args.out, "--out", force=args.force)
    if args.checkpoint:
        check_output(args.checkpoint, "--checkpoint")
    return out


def _check_from(args, stage: str):
    """``--from``'s kind: a file of a later stage than ``--stage`` is refused (training an
    earlier stage would drop what was learned later and leave metadata that lies)."""
    from neurocausal.agentfile import file_kind

    kind = file_kind(args.from_path)
    if STAGE_OF_FILE.get(kind, 1) > STAGE_ORDER[stage]:
        later = [s for s, k in STAGE_ORDER.items() if k == STAGE_OF_FILE[kind]][0]
        raise CLIError(f"{args.from_path} holds {FILE_WORDS[kind]}: --stage {stage} would drop what it learned "
                       f"later; continue it with --stage {later}")
    return kind


def _checkpoint_path(out: pathlib.Path) -> pathlib.Path:
    name = out.name[:-4] if out.name.endswith(".npz") else out.name
    return out.with_name(name + ".ckpt.npz")


def _given(value, default):
    return default if value is None else value


def _rule_for(args, backend: str) -> str:
    """``--learning-rule``, by default the realisation's own (issue 19, item 5): R-STDP in the
    brian2 networks on ``spiking``, the rate outstar on ``rate``."""
    return _given(args.learning_rule, "r-stdp" if backend == "spiking" else "rate-outstar")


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
    out = _check_outputs(args)
    return attempts, out, _checkpoint_for(args, out)


def _world_for(args, agent=None):
    """The world of this run: ``--world`` for a new agent (None: the default world); for an
    agent given with ``--from``, the world it was trained in, and a ``--world`` that differs
    from it is refused (a file trained in two worlds would record only one)."""
    from neurocausal.cli import read_world_arg
    from neurocausal.worlds.worldfile import world_differences, world_to_dict

    given = read_world_arg(args.world)
    if agent is None:
        return given
    if given is not None:
        diff = world_differences(agent.world_config, world_to_dict(given))
        if diff:
            raise CLIError(f"--world {args.world} differs from the world {args.from_path} was trained in "
                           f"({', '.join(diff[:4])}{', ...' if len(diff) > 4 else ''}); train a new agent in it, "
                           "or test this one there with evaluate --world")
    return agent.world_config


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
        args.touch_events = 200   # the thesis's stage 1 (§4.2.4)
    if args.attempts is not None:
        raise CLIError("--attempts counts grasp attempts (--stage grasp); the touch stage counts --touch-events")
    if args.region is not None:
        raise CLIError("--region places the objects of --stage causative; the touch stage samples the full workspace")
    _check_low(("--touch-events", args.touch_events, 1), ("--max-attempts", args.max_attempts, 1),
               ("--checkpoint-every", args.checkpoint_every, 0), ("--window", args.window, 1), ("--seed", args.seed, 0))
    fresh_only = {"--training": args.training, "--window": args.window, "--rpe": args.rpe,
                  "--annealing": args.annealing, "--learning-rule": args.learning_rule}
    out = _check_outputs(args)
    ckpt = _checkpoint_for(args, out)        # before the (slower) agent build
    if args.from_path:
        _check_from(args, "touch")
        given = [k for k, v in fresh_only.items() if v is not None]
        if given:
            raise CLIError(f"{', '.join(given)} configure a new agent; an agent given with --from keeps its own")
        agent = load_agent(args.from_path, backend=args.backend, codegen=args.codegen)
        world = touch_world(config=_world_for(args, agent))
    else:
        wcfg = _world_for(args)
        world = touch_world(config=wcfg)
        backend = args.backend or "spiking"
        agent = make_touch_agent(args.seed if args.seed is not None else 0, backend,
                                 args.codegen or "cython", joint_limits=world.geometry.limits,
                                 training=_given(args.training, "online"), window=_given(args.window, 50),
                                 rpe=_given(args.rpe, "positive"), annealing=_given(args.annealing, "confidence"),
                                 world=wcfg, learning_rule=_rule_for(args, backend))
    if agent.brain.backend == "spiking" and not args.quiet:
        from neurocausal.progress import spiking_notice

        print(spiking_notice(agent.brain.config.codegen), file=sys.stderr, flush=True)
    res = train_touch(agent, touch_events=args.touch_events, seed=args.seed if args.from_path else None,
                      world=world, max_attempts=args.max_attempts, checkpoint=ckpt, every=max(1, args.checkpoint_every),
                      progress=not args.quiet)
    resumed = _save_trained(agent, ckpt, out, res)
    note = "" if res["stopped"] == "touch_events" else f" (stopped at --max-attempts {agent.attempts})"
    print(f"touch: {agent.touch_events} touch events in {agent.attempts} attempts{note} "
          f"(seed {agent.seeds.seed}, {agent.brain.backend}{resumed}, {res['elapsed_s']:.1f} s) -> {out}")
    if agent.touch_events == 0:
        print(f"neurocausal train: warning: the agent learned nothing (0 touch events in {agent.attempts} "
              f"attempts); {out} holds an untrained reach (exit {EXIT_NOTHING_LEARNED})", file=sys.stderr)
        return EXIT_NOTHING_LEARNED
    return 0


def _train_grasp(args) -> int:
    """Stage 2 (thesis §4.3): F5 perturbations of a saved stage-1 reach, random regime."""
    from neurocausal.agentfile import load_agent, load_learner
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import train_grasp, touch_world

    attempts, out, ckpt = _learner_stage_args(
        args, "grasp", "a stage-1 agent (neurocausal train --stage touch) or a grasp learner to continue",
        "--attempts N")
    if _check_from(args, "grasp") == "grasp_learner":
        if args.learning_rule is not None:
            raise CLIError("--learning-rule configures a new grasp learner; one given with --from keeps its own")
        learner = load_learner(args.from_path, backend=args.backend, codegen=args.codegen)
    else:
        from neurocausal.circuits.f5 import PerturbationMapParams

        agent = load_agent(args.from_path, backend=args.backend, codegen=args.codegen)
        if agent.touch_events == 0:
            print(f"warning: {args.from_path} has no touch events (an untrained reach)", file=sys.stderr)
        learner = GraspLearner(agent, f5_params=PerturbationMapParams(learning_rule=_rule_for(args, agent.brain.backend)))
    world = touch_world("tube", _world_for(args, learner.agent))
    res = train_grasp(learner, attempts=attempts, seed=args.seed, world=world, checkpoint=ckpt,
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
        if args.learning_rule is not None:
            raise CLIError("--learning-rule configures a new causative learner; one given with --from keeps its own")
        learner = load_causative(args.from_path, backend=args.backend, codegen=args.codegen)
    else:
        from neurocausal.circuits.f5_causative import CausativeMapParams

        grasp = load_learner(args.from_path, backend=args.backend, codegen=args.codegen)
        learner = CausativeLearner(grasp, OBJECT_KINDS,
                                   map_params=CausativeMapParams(learning_rule=_rule_for(args, grasp.brain.backend)))
    _world_for(args, learner.agent)   # trained in the world its agent was (train_causative_stage builds it)
    if learner.brain.backend == "spiking":
        learner.learn_in_spikes(args.codegen)   # R-STDP in the map's own plastic networks (issue 19)
    res = train_causative_stage(learner, attempts=attempts, seed=args.seed, region=region, checkpoint=ckpt,
                                every=max(1, args.checkpoint_every), progress=not args.quiet)
    resumed = _save_trained(learner, ckpt, out, res)
    print(f"causative: {res['afforded']} afforded actions achieved in {learner.attempts} attempts ({region} area; "
          f"seed {learner.agent.seeds.seed}, {learner.brain.backend}{resumed}, {res['elapsed_s']:.1f} s) -> {out}")
    return 0
