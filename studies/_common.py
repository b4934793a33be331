"""What every study script shares: arguments, seeds run in parallel, the thesis-vs-measured
table, and the JSON record (``thesis``, ``measured``, ``config``, ``seeds``, ``versions``,
``elapsed_s``). Brian2 (Brette_2012 style): one script per thesis table/figure family, each
with ``run(seed, quick, backend)``, ``plot(result, out)`` and ``main()``.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from neurocausal.errors import ParameterError
from neurocausal.io import atomic_write_json
from neurocausal.versions import versions


def parser(description: str, default_seeds: int = 5) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=default_seeds, help=f"number of seeds, 0..N-1 (default {default_seeds})")
    ap.add_argument("--seed0", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--backend", choices=("spiking", "rate"), default="spiking", help="realisation (default spiking)")
    ap.add_argument("--codegen", choices=("cython", "numpy"), default="cython", help="brian2 codegen target for the spiking realisation")
    ap.add_argument("--quick", action="store_true", help="a CI-sized run (fewer trials; numbers are not the study's)")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), help="parallel worker processes (default: 2 or the core count)")
    ap.add_argument("--out", default="results", help="output folder (default results/)")
    return ap


def check_args(args) -> None:
    if args.seeds < 1:
        raise ParameterError("--seeds", args.seeds, ">= 1")
    if args.jobs < 1:
        raise ParameterError("--jobs", args.jobs, ">= 1")


def run_seeds(fn, seeds, jobs: int, warmup=None, **kwargs) -> list:
    """Run ``fn(seed, **kwargs)`` for every seed; in ``jobs`` forked workers when jobs > 1.

    ``warmup()`` runs first in this process: it compiles brian2's Cython code into the shared
    cache so that the workers only read it (no two workers compile and write one cache entry).
    """
    seeds = list(seeds)
    if warmup is not None:
        warmup()
    if jobs <= 1 or len(seeds) <= 1:
        return [fn(s, **kwargs) for s in seeds]
    import multiprocessing as mp

    ctx = mp.get_context("fork") if sys.platform.startswith("linux") else mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(seeds)), mp_context=ctx) as ex:
        futures = [ex.submit(fn, s, **kwargs) for s in seeds]
        return [f.result() for f in futures]


def write_result(out_dir, name: str, *, thesis: dict, measured: dict, config: dict, seeds: list,
                 per_seed: list, elapsed_s: float, extra: dict | None = None) -> pathlib.Path:
    record = {
        "study": name,
        "thesis": thesis,
        "measured": measured,
        "config": config,
        "seeds": seeds,
        "per_seed": per_seed,
        "versions": versions(),
        "elapsed_s": round(float(elapsed_s), 2),
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if extra:
        record.update(extra)
    return atomic_write_json(pathlib.Path(out_dir) / f"{name}.json", record)


def print_table(rows, title: str) -> None:
    """rows: (quantity, thesis, measured) strings."""
    w0 = max(len(r[0]) for r in rows + [("quantity", "", "")])
    w1 = max(len(r[1]) for r in rows + [("", "thesis", "")])
    print(f"\n{title}")
    print(f"{'quantity':<{w0}}  {'thesis':<{w1}}  measured")
    print("-" * (w0 + w1 + 40))
    for q, t, m in rows:
        print(f"{q:<{w0}}  {t:<{w1}}  {m}")
    print()


def fmt_rate(d: dict) -> str:
    """'96.7% [t95 91.2, 100.0] (pooled 145/150, Wilson [...])' from a pooled_rate dict; the
    t-interval over seeds is clipped to [0, 100] %."""
    lo, hi = max(0.0, d["ci_low"]), min(1.0, d["ci_high"])
    return (f"{100 * d['mean']:.1f}% [t95 {100 * lo:.1f}, {100 * hi:.1f}] "
            f"(pooled {d['successes']}/{d['trials']}, Wilson [{100 * d['wilson_low']:.1f}, {100 * d['wilson_high']:.1f}])")
