"""Benchmarks: prints one JSON object on stdout with every speed figure of the project.

Each `studies/bench_*.py` module contributes keys through a ``measure(quick) -> dict``
function; this script merges them with the versions and the machine they ran on.
Progress goes to stderr so stdout stays one JSON object.

    python studies/benchmark.py            # all figures
    python studies/benchmark.py --only world
    python studies/benchmark.py --only curriculum   # opt-in groups (OPT_IN) run only when named
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import pathlib
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent


def _modules(only: str | None):
    for path in sorted(HERE.glob("bench_*.py")):
        name = path.stem[len("bench_"):]
        if only and name not in only.split(","):
            continue
        spec = importlib.util.spec_from_file_location(f"_bench_{name}", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        if getattr(mod, "OPT_IN", False) and not only:   # an hour-long group runs only when named
            print(f"[benchmark] {name}: skipped (opt-in: --only {name})", file=sys.stderr, flush=True)
            continue
        yield name, mod


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", help="comma-separated benchmark groups (file names bench_<group>.py)")
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run, not a measurement)")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from neurocausal.versions import versions

    result: dict = {}
    t0 = time.perf_counter()
    for name, mod in _modules(args.only):
        print(f"[benchmark] {name} ...", file=sys.stderr, flush=True)
        result.update(mod.measure(quick=args.quick))
    result["versions"] = versions()
    result["cpu_count"] = os.cpu_count()
    result["elapsed_s"] = round(time.perf_counter() - t0, 2)
    print(json.dumps(result, indent=2, sort_keys=True))
    return result


if __name__ == "__main__":
    main()
