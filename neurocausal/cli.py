"""The ``neurocausal`` command line.

    neurocausal demo [--out DIR] [--seed S]

``demo`` is the README's main job. Until the learning stages land it runs the scripted
plans of the world (touch, grasp and lift, squash, bend), reports their events and writes an
animation of each.
"""
from __future__ import annotations

import argparse
import json
import sys


def _demo(args) -> int:
    # The CLI puts the layers together, so it may import the world (lazily: `import
    # neurocausal` alone must not load pymunk).
    from neurocausal.worlds.demo import run_demo

    summary = run_demo(out_dir=args.out, seed=args.seed, animate=not args.no_animation)
    print(json.dumps(summary, indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="neurocausal", description="A spiking model of learning causative actions.")
    sub = ap.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the main job on the embedded defaults")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.add_argument("--seed", type=int, default=0, help="root seed (default: 0)")
    demo.add_argument("--no-animation", action="store_true", help="skip writing GIFs")
    demo.set_defaults(func=_demo)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
