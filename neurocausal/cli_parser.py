"""The ``neurocausal`` command line's vocabulary (exit codes, `CLIError`) and argument parser:
one sub-command per job, each with its own ``--help`` and examples (the commands themselves
are in `neurocausal.cli` and `neurocausal.cli_train`)."""
from __future__ import annotations

import argparse

EXIT_USAGE = 2
EXIT_NOT_AVAILABLE = 3
EXIT_NOTHING_LEARNED = 4    # a training run that learned nothing (its file is saved all the same)


class CLIError(Exception):
    """A user-facing error: printed as one line, exit with ``code``."""

    def __init__(self, message: str, code: int = EXIT_USAGE):
        super().__init__(message)
        self.code = code


def not_available(kind: str, name: str, available) -> CLIError:
    return CLIError(f"{kind} {name!r} is not available yet (being built); available: {', '.join(available)}",
                    EXIT_NOT_AVAILABLE)


def _add_demo(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal demo``: the main job on the embedded defaults."""
    demo = sub.add_parser(
        "demo", help="run the main job on the embedded defaults", formatter_class=fmt,
        description="Run the main job on the embedded defaults: the whole curriculum (touch, grasp, causative\n"
                    "actions) trained on the rate twin, every stage tested through the spiking realisation, GIFs,\n"
                    "LF trees and demo.json. The default is sized to finish within about 3 minutes on 2 cores with\n"
                    "nothing compiled (brian2's numpy target, fewer test trials); --full runs today's whole\n"
                    "curriculum test (Cython target: compiles each network once, minutes, cached after).")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.add_argument("--seed", type=int, default=0, help="root seed (default: 0)")
    demo.add_argument("--full", action="store_true",
                      help="the whole test: 30 / 30 / 10 per object test trials, Cython target")
    demo.add_argument("--no-animation", action="store_true", help="skip writing GIFs")
    demo.add_argument("--backend", choices=("spiking", "rate"), default="spiking",
                      help="realisation of the test trials (default spiking; training uses the rate twin)")
    demo.add_argument("--codegen", choices=("cython", "numpy"), default=None,
                      help="brian2 target of the spiking tests (default numpy; cython with --full)")
    demo.add_argument("--touch-events", type=int, default=200, help="touch events of stage-1 training (default 200)")
    demo.add_argument("--grasp-attempts", type=int, default=600, help="stage-2 grasp attempts (default 600)")
    demo.add_argument("--causative-attempts", type=int, default=1500,
                      help="stage-3 attempts on tube, squashable and lever (default 1500)")
    demo.add_argument("--trials", type=int, default=None,
                      help="test trials of stages 1 and 2 (default 20; 30 with --full)")
    demo.add_argument("--effect-trials", type=int, default=None,
                      help="stage-3 test trials per object, restricted area (default 5; 10 with --full)")
    demo.set_defaults(func=handlers["demo"])



def _add_train(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal train``: one stage, saved to one agent file."""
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
               "  neurocausal train --stage grasp --from touch.npz --attempts 1500 --out grasp.npz --resume"
               "   # after an interruption")
    tr.add_argument("--stage", required=True, choices=tuple(train_stages),
                    help="stage to train (available now: "
                         + ", ".join(k for k, v in train_stages.items() if v is not None) + ")")
    tr.add_argument("--seed", type=int, default=None,
                    help="root seed of a new agent (default 0); with --from, the seed of the world stream "
                         "(default: the agent's own)")
    tr.add_argument("--backend", choices=("spiking", "rate"), default=None,
                    help="realisation: spiking (brian2, the model; default) or rate (numpy twin, fast); "
                         "with --from, default the agent's")
    tr.add_argument("--codegen", choices=("cython", "numpy"), default=None,
                    help="brian2 code generation target of the spiking realisation (default cython)")
    tr.add_argument("--touch-events", type=int, default=None, metavar="N",
                    help="touch stage: train until the agent has N touch events in total (default 200, "
                         "the thesis's)")
    tr.add_argument("--max-attempts", type=int, default=None, metavar="N",
                    help="touch stage: stop after N attempts in total (default max(20 x touch events, 1000))")
    tr.add_argument("--attempts", type=int, default=None, metavar="N",
                    help="grasp / causative stage: train until N attempts of that stage in total (default 1500)")
    tr.add_argument("--region", choices=("restricted", "full"), default=None,
                    help="causative stage: where objects are placed (default restricted, thesis §5.1.6)")
    tr.add_argument("--out", required=True, metavar="FILE.npz",
                    help="where to save the trained agent (refused when it exists, unless --force)")
    tr.add_argument("--force", action="store_true", help="replace an existing --out")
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
    tr.add_argument("--learning-rule", choices=("rate-outstar", "r-stdp"), default=None,
                    help="how a new map learns (touch: F2/F4 of a new agent; grasp: F5 of a new grasp learner; "
                         "causative: the causative map of a new causative learner): r-stdp, reward-modulated "
                         "STDP in the brian2 networks (default with --backend spiking; its mean field with "
                         "rate), or rate-outstar (default with --backend rate)")
    tr.add_argument("--world", default=None, metavar="FILE.json",
                    help="the world to train in, a JSON file of keys to override (neurocausal world --json lists "
                         "them); saved with the agent; with --from, default the agent's own")
    tr.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    tr.set_defaults(func=handlers["train"])



def _add_evaluate(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal evaluate``: test trials of a saved agent."""
    ev = sub.add_parser(
        "evaluate", help="test a saved agent on a task (no exploration, no learning)", formatter_class=fmt,
        description="Test a saved agent on a task: no exploration, no learning.\n\n"
                    "Placements come from --placements, a JSON list such as\n"
                    '  [{"object": "tube", "x": 0.35, "y": 0.10}, {"object": "lever", "x": 0.2, "y": -0.1}]\n'
                    "(objects: tube, squashable, lever; metres from the shoulder, inside the workspace),\n"
                    "or are sampled: --trials N placements of a tube in --region, from --seed (the study's\n"
                    "test set of that seed).",
        epilog="examples:\n  neurocausal evaluate agent.npz --task touch --trials 30 --json touch.json\n"
               "  neurocausal workspace --sample 10 --object tube --json > tubes.json\n"
               "  neurocausal evaluate grasp.npz --task grasp --placements tubes.json --json grasp.json")
    ev.add_argument("agent", metavar="AGENT.npz", help="a saved agent (neurocausal train --out)")
    ev.add_argument("--task", required=True, choices=tuple(eval_tasks),
                    help="task (available now: " + ", ".join(k for k, v in eval_tasks.items() if v is not None)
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
    ev.add_argument("--world", default=None, metavar="FILE.json",
                    help="test in this world (default: the one the agent was trained in, saved in its file)")
    ev.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    ev.set_defaults(func=handlers["evaluate"])



def _add_workspace(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal workspace``: the workspace polygons."""
    ws = sub.add_parser(
        "workspace", help="the workspace and the restricted area; sample placements", formatter_class=fmt,
        description="The full workspace is a ring sector in front of the shoulder: 0.34-0.47 m from the\n"
                    "shoulder joint, from 50 deg below to 60 deg above the horizontal (x forward, y up, metres).\n"
                    "The restricted area (thesis §5.1.6) is a fifth of it: 0.36-0.47 m, -3 to +23 deg. As\n"
                    "polygons, as a figure (--plot), or as valid placements (--sample N, the placements format).",
        epilog="examples:\n  neurocausal workspace --json\n  neurocausal workspace --plot workspace.png\n"
               "  neurocausal workspace --sample 5 --object tube --region full --seed 0 --json > tubes.json")
    ws.add_argument("--json", action="store_true",
                    help='print {"full": [[x, y], ...], "restricted": [[x, y], ...]} (with --sample: the placements)')
    ws.add_argument("--plot", default=None, metavar="FILE.png", help="draw both regions (and --sample's points)")
    ws.add_argument("--sample", type=int, default=None, metavar="N", help="sample N valid placements")
    ws.add_argument("--object", choices=("tube", "squashable", "lever"), default="tube",
                    help="object of the sampled placements (default tube)")
    ws.add_argument("--region", choices=("full", "restricted"), default="full",
                    help="region of the sampled placements (default full)")
    ws.add_argument("--seed", type=int, default=0, help="seed of the sampled placements (default 0)")
    ws.add_argument("--world", default=None, metavar="FILE.json",
                    help="the world whose objects are placed (default: the default world)")
    ws.set_defaults(func=handlers["workspace"])


def _add_world(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal world``: the world's configuration, the format of ``--world``."""
    wo = sub.add_parser(
        "world", help="the world's configuration (arm, objects, their variation), the --world format",
        formatter_class=fmt,
        description="The world's configuration: the arm's links and joint limits, the objects' sizes and the\n"
                    "per-placement variation of sizes and poses (metres, radians, kg, N/m). --json prints it as the\n"
                    "JSON that train, evaluate and workspace read with --world FILE.json; a file may give any\n"
                    "subset of the keys (the others keep their defaults), e.g.\n"
                    '  {"arm": {"upper_length": 0.345, "fore_length": 0.2875}}\n'
                    "'variation' gives half-ranges drawn per placement: relative for sizes (0.3: +-30 %), rad\n"
                    "for lever_rest_angle.",
        epilog="examples:\n  neurocausal world --json > world.json       # edit it, or keep only the keys you change\n"
               "  neurocausal world --world world.json\n"
               "  neurocausal train --stage touch --backend rate --world world.json --out in_world.npz")
    wo.add_argument("--json", action="store_true", help="print the configuration as JSON (the --world format)")
    wo.add_argument("--world", default=None, metavar="FILE.json", help="show this world (default: the default world)")
    wo.set_defaults(func=handlers["world"])



def _add_probe(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal probe``: one recorded reach."""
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
    pr.set_defaults(func=handlers["probe"])



def _add_study(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal study``: a studies/ script."""
    st = sub.add_parser("study", help="run a studies/ script (thesis tables and figures)", formatter_class=fmt,
                        description="Run studies/NAME.py with the remaining arguments (its own --help lists them).\n"
                                    "Without NAME, list the studies. Needs a source checkout (or NEUROCAUSAL_STUDIES).",
                        epilog="example:\n  neurocausal study reach_to_touch --quick --backend rate --seeds 2 --out /tmp/q")
    st.add_argument("name", nargs="?", default=None, metavar="NAME", help="study name, e.g. reach_to_touch")
    st.add_argument("args", nargs=argparse.REMAINDER, metavar="ARGS", help="arguments passed to the study")
    st.set_defaults(func=handlers["study"])


def _add_compile(sub, fmt, handlers, train_stages, eval_tasks) -> None:
    """``neurocausal compile``: every spiking network built and cached ahead."""
    cp = sub.add_parser("compile", help="compile every spiking network once, ahead of a study", formatter_class=fmt,
                        description="Build and run once every spiking network of the curriculum (F2/F4, F5's\n"
                                    "perturbation stages, the causative map, the recognition pathway) so that\n"
                                    "brian2's Cython cache holds them: later runs start at once.",
                        epilog="example:\n  neurocausal compile")
    cp.add_argument("--codegen", choices=("cython", "numpy"), default="cython",
                    help="brian2 target (default cython; numpy compiles nothing)")
    cp.set_defaults(func=handlers["compile"])


def build_parser(description: str, epilog: str, version: str, handlers: dict, train_stages: dict,
                 eval_tasks: dict) -> argparse.ArgumentParser:
    """The parser: ``handlers`` maps each command to the function that runs it."""
    def fmt(prog):
        return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)

    ap = argparse.ArgumentParser(prog="neurocausal", description=description, epilog=epilog, formatter_class=fmt)
    ap.add_argument("--version", action="version", version=f"neurocausal {version}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND", title="commands")
    for add in (_add_demo, _add_train, _add_evaluate, _add_workspace, _add_world, _add_probe, _add_study, _add_compile):
        add(sub, fmt, handlers, train_stages, eval_tasks)
    return ap
