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

import numpy as np

from neurocausal.errors import ParameterError
from neurocausal.plasticity import LEARNING_RULES
from neurocausal.io import atomic_write_json
from neurocausal.versions import versions


# The held-out protocol (issue 17): designs are tuned on the development seeds; reported
# numbers come from the report seeds, whose world and placement streams no tuning looked at.
DEVELOPMENT_SEEDS = tuple(range(0, 5))
REPORT_SEEDS = tuple(range(100, 105))
TRAIN_BACKENDS = ("rate", "spiking")   # where the maps learn (`parser(train=True)`)


def plan_modes(learned, iters: int = 50) -> np.ndarray:
    """The two modes of a set of learned plans (2 x d, each plan flattened to d numbers):
    2-means started from the two plans farthest apart (deterministic). A map that perturbs
    one way below the shoulder and another above it, or bends a lever up in one pose and down
    in another, has two modes, and their mean lies between them, where neither works: the mean
    alone is then a weak constant baseline, so the studies test each mode as well."""
    x = np.asarray(learned, float)
    if x.size == 0:
        return np.zeros((2, 2))
    x = x.reshape(len(x), -1)
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    i, j = np.unravel_index(np.argmax(d), d.shape)
    centres = x[[i, j]].copy()
    for _ in range(iters):
        near = np.argmin(np.linalg.norm(x[:, None] - centres[None], axis=-1), axis=1)
        new = np.array([x[near == k].mean(axis=0) if np.any(near == k) else centres[k] for k in (0, 1)])
        if np.allclose(new, centres):
            break
        centres = new
    return centres


def seed_set(seeds) -> str:
    """"development" (all in 0-4), "report" (all in 100-104) or "other"."""
    s = set(int(x) for x in seeds)
    return "development" if s <= set(DEVELOPMENT_SEEDS) else "report" if s <= set(REPORT_SEEDS) else "other"


def parser(description: str, default_seeds: int = 5, world: bool = False, train: bool = False) -> argparse.ArgumentParser:
    """The studies' common options; ``world``: the study runs in ``--world FILE.json``;
    ``train``: ``--train-backend`` and ``--learning-rule`` (issue 19, item 5)."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=default_seeds, help=f"number of seeds (default {default_seeds})")
    ap.add_argument("--seed0", type=int, default=None,
                    help="first seed (default 0, the development seeds; 100 with --report)")
    ap.add_argument("--report", action="store_true",
                    help="run on the report seeds 100-104, which no design choice was tuned on (issue 17)")
    ap.add_argument("--backend", choices=("spiking", "rate"), default="spiking", help="realisation (default spiking)")
    ap.add_argument("--codegen", choices=("cython", "numpy"), default="cython", help="brian2 codegen target for the spiking realisation")
    ap.add_argument("--quick", action="store_true", help="a CI-sized run (fewer trials; numbers are not the study's)")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="parallel worker processes on this machine, through joblib (default: 2 or the core count)")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run the seeds on a Dask distributed cluster: the scheduler's address, e.g. "
                         "tcp://10.0.0.5:8786 (start one with `dask scheduler`, workers with "
                         "`dask worker ADDRESS --nthreads 1`); --jobs is then ignored")
    if train:
        ap.add_argument("--train-backend", choices=TRAIN_BACKENDS, default=None,
                        help="the realisation the agent trains on (default: the study's, see its docstring); "
                             "'spiking' with --learning-rule r-stdp learns in the brian2 networks during each "
                             "attempt, and the rate twin is trained beside it for measured.agreement")
        ap.add_argument("--learning-rule", choices=LEARNING_RULES, default="rate-outstar",
                        help="the plastic maps' rule: 'rate-outstar' (default, on the weights after a reward) or "
                             "'r-stdp' (reward-modulated STDP: in spikes when training on spiking, its mean field "
                             "on the rate twin)")
    if world:
        ap.add_argument("--world", default=None, metavar="FILE.json",
                        help="the study's world, a JSON file of keys to override (`neurocausal world --json`); "
                             "a varied table draws objects with the file's 'variation', or the issue-18 ranges "
                             "(VARIED) when it gives none")
    ap.add_argument("--out", default="results", help="output folder (default results/)")
    return ap


def study_worlds(args) -> tuple[dict, dict]:
    """The world-file dicts of the study's two tables (picklable, for the seed workers):
    the *fixed* world (``--world``'s, objects that never change: the thesis's table) and the
    *varied* one (its sizes and poses drawn per placement: ``--world``'s variation, or
    `neurocausal.worlds.objects.VARIED`)."""
    from dataclasses import replace

    from neurocausal.worlds import WorldConfig
    from neurocausal.worlds.objects import VARIED, ObjectVariation
    from neurocausal.worlds.worldfile import read_world, world_to_dict

    base = read_world(args.world) if getattr(args, "world", None) else WorldConfig()
    varied = base if base.variation.any else replace(base, variation=VARIED)
    return world_to_dict(replace(base, variation=ObjectVariation())), world_to_dict(varied)


def script(main) -> None:
    """A study's ``__main__``: run ``main()``; bad arguments or files (`ParameterError`,
    `FileFormatError`, a missing file) end it with one line on stderr and exit 2, as the
    ``neurocausal`` CLI does, before anything long has run."""
    from neurocausal.errors import FileFormatError

    try:
        main()
    except (ParameterError, FileFormatError, FileNotFoundError) as err:
        print(f"{pathlib.Path(sys.argv[0]).name}: error: {err}", file=sys.stderr)
        sys.exit(2)


def check_args(args) -> None:
    """Refuse bad common arguments (`ParameterError`), and remember ``--scheduler`` so that
    `run_seeds` uses it for the study that parsed it."""
    if args.seeds < 1:
        raise ParameterError("--seeds", args.seeds, ">= 1")
    if args.seed0 is None:
        args.seed0 = REPORT_SEEDS[0] if args.report else DEVELOPMENT_SEEDS[0]
    elif args.report and args.seed0 != REPORT_SEEDS[0]:
        raise ParameterError("--seed0", args.seed0, f"unset (or {REPORT_SEEDS[0]}) with --report")
    if args.jobs < 1:
        raise ParameterError("--jobs", args.jobs, ">= 1")
    scheduler = getattr(args, "scheduler", None)
    if scheduler is not None and not str(scheduler).strip():
        raise ParameterError("--scheduler", scheduler, "a Dask scheduler address such as tcp://host:8786")
    _SWEEP["scheduler"] = scheduler
    _SWEEP["out"] = getattr(args, "out", None)


# What ran the last sweep of this process (`run_seeds`); `write_result` records it.
_SWEEP: dict = {"scheduler": None, "last": None, "out": None}


def source_hash() -> str:
    """SHA-256 of the code a study runs (every ``.py`` file of ``neurocausal/``, ``circuits/``,
    ``worlds/`` and ``studies/``): a seed's saved result is reused only by the same code."""
    import hashlib

    root = pathlib.Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for sub in ("neurocausal", "circuits", "worlds", "studies"):
        for f in sorted((root / sub).rglob("*.py")):
            h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def run_seeds(fn, seeds, jobs: int, warmup=None, scheduler=None, **kwargs) -> list:
    """Run ``fn(seed, **kwargs)`` for every seed, in the order of ``seeds``.

    Serially when ``jobs`` is 1, on ``jobs`` local worker processes through joblib, or on a
    Dask distributed cluster when a scheduler is given (``scheduler=`` or the study's
    ``--scheduler``, remembered by `check_args`). See `neurocausal.sweep.run_tasks`.

    ``warmup()`` runs first in this process: it compiles brian2's Cython code into the cache
    here; each worker then gets its own cache folder, seeded from the warmed one (no two
    workers write one cache).

    Each seed's numbers depend on the seed only, so every engine returns the serial results.

    Each seed's result is saved as it finishes (``<--out>/seeds/<study>/seed_<N>.pkl``, written
    atomically, with the study, its arguments and `source_hash`): a run stopped part-way and
    started again with the same arguments on the same code reuses the seeds already done.
    With ``NEUROCAUSAL_REUSE_SEEDS=any-source`` a seed saved by other code is reused too (e.g.
    after a fix to a study's summary); the record lists them (``sweep.seeds_reused_other_source``).
    """
    from neurocausal.sweep import run_tasks

    if scheduler is None:
        scheduler = _SWEEP.get("scheduler")
    info: dict = {}
    out_dir = _SWEEP.get("out")
    call = _SeedCall(fn, kwargs, None if out_dir is None else str(pathlib.Path(out_dir) / "seeds"))
    saved = {s: call.saved(s) for s in seeds}
    out = run_tasks(call, [{"seed": s} for s in seeds], jobs=jobs, scheduler=scheduler, warmup=warmup, info=info)
    info["seeds_reused"] = [s for s, r in saved.items() if r is not None]
    other = {s: r["key"]["source_sha256"] for s, r in saved.items() if r is not None and r["key"] != call.key}
    if other:
        info["seeds_reused_other_source"] = other
    _SWEEP["last"] = info
    return out


class _SeedCall:
    """``fn(seed, **kwargs)`` as a picklable callable of ``seed=`` (sent to workers), saving
    each seed's result in ``save_dir`` (see `run_seeds`)."""

    # where runs with --jobs > 1 saved their seeds before 2026-12-22: workers named the folder
    # after the file of the function they were sent, which cloudpickle calls "<dynamic-code>"
    _OLD_WORKER_DIR = "<dynamic-code>"

    def __init__(self, fn, kwargs, save_dir=None):
        self.fn, self.kwargs, self.save_dir = fn, dict(kwargs), save_dir
        self.key = {"study": f"{fn.__module__}.{fn.__qualname__}", "kwargs": repr(sorted(self.kwargs.items())),
                    "source_sha256": source_hash()} if save_dir is not None else None
        # one folder per study script (studies sharing an --out, the default results/, keep
        # their own seeds), named here in the study's process and sent to the workers with
        # the call: a worker sent a script's function by value cannot tell its file
        self.study_dir = self._study_name(fn)

    @staticmethod
    def _study_name(fn) -> str:
        import inspect

        try:
            return pathlib.Path(inspect.getfile(fn)).stem
        except TypeError:
            return fn.__module__

    def _path(self, seed) -> pathlib.Path:
        return pathlib.Path(self.save_dir) / self.study_dir / f"seed_{int(seed)}.pkl"

    def saved(self, seed):
        """The saved record of ``seed`` (``key``, ``result``) when it matches this call, else
        None; also looked for where older code put it (``<save_dir>/seed_<N>.pkl``, before the
        per-study folders, and ``_OLD_WORKER_DIR``), the key telling whose it is."""
        import pickle

        if self.save_dir is None:
            return None
        name = f"seed_{int(seed)}.pkl"
        old = (pathlib.Path(self.save_dir) / name, pathlib.Path(self.save_dir) / self._OLD_WORKER_DIR / name)
        path = next((p for p in (self._path(seed),) + old if p.is_file()), None)
        if path is None:
            return None
        try:
            rec = pickle.loads(path.read_bytes())
        except Exception:      # a file that does not load is not a result: run the seed again
            return None
        if not isinstance(rec, dict) or not isinstance(rec.get("key"), dict):
            return None
        same = rec["key"] == self.key
        if not same and os.environ.get("NEUROCAUSAL_REUSE_SEEDS") == "any-source":
            same = {k: v for k, v in rec["key"].items() if k != "source_sha256"} == \
                {k: v for k, v in self.key.items() if k != "source_sha256"}
        return rec if same else None

    def __call__(self, seed):
        import pickle

        from neurocausal.io import atomic_write_bytes

        rec = self.saved(seed)
        if rec is not None:
            print(f"[run_seeds] seed {seed}: reusing its saved result in {self.save_dir}", file=sys.stderr, flush=True)
            return rec["result"]
        result = self.fn(seed, **self.kwargs)
        if self.save_dir is not None:
            self._path(seed).parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(self._path(seed), pickle.dumps({"key": self.key, "result": result}))
        return result


# Where each study's test placements come from, per seed (the placement streams).
PLACEMENT_STREAMS = {"test": "SeedTree(seed).rng('test_placements')"}


def write_result(out_dir, name: str, *, thesis: dict, measured: dict, config: dict, seeds: list,
                 per_seed: list, elapsed_s: float, extra: dict | None = None,
                 placement_streams: dict | None = None) -> pathlib.Path:
    record = {
        "study": name,
        "thesis": thesis,
        "measured": measured,
        "config": config,
        "seeds": seeds,
        "seed_set": seed_set(seeds),
        "placement_streams": placement_streams or PLACEMENT_STREAMS,
        "per_seed": per_seed,
        "versions": versions(),
        "elapsed_s": round(float(elapsed_s), 2),
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if _SWEEP.get("last"):
        record["sweep"] = dict(_SWEEP["last"])
    if extra:
        record.update(extra)
    _SWEEP["out"] = None     # the study that parsed --out is done with it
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


def fmt_agreement(v: dict) -> str:
    """'80.7% / 88.3% (-7.7 points, t95 [-25.4, +10.1] over seeds; same outcome 80%)' from an
    `agreement` dict (records written before the interval existed print without it)."""
    ci = v.get("difference_ci")
    span = f", t95 [{100 * ci[0]:+.1f}, {100 * ci[1]:+.1f}] over seeds" if ci else ""
    return (f"{100 * v['spiking_trained']['mean']:.1f}% / {100 * v['rate_trained']['mean']:.1f}% "
            f"({100 * v['difference']:+.1f} points{span}; same outcome {100 * v['same_outcome']:.0f}%)")


def agreement(spiking_trained: list, rate_trained: list, margin: float = 0.03) -> dict:
    """Spiking-trained agents beside their rate-trained twin on the same placements (issue 19,
    item 5): ``spiking_trained[s][i]``, ``rate_trained[s][i]`` the outcome (bool) of test ``i``
    of seed ``s``. Pooled rates with Wilson intervals, their difference, the fraction of tests
    with the same outcome, and whether the difference is within the issue's 3 points
    (``margin``).

    The seeds are the independent units (a seed's tests share its learned maps, so they are
    not independent draws): ``difference_ci`` is the Student-t 95 % interval of the per-seed
    differences (``difference_per_seed``), and ``equivalent_within_3_points`` the two one-sided
    tests at 5 % (the 90 % interval inside +-``margin``), which a point estimate near zero does
    not show: ``within_3_points`` only says where the estimate fell. With one seed both are
    None."""
    from scipy.stats import t as student_t

    from neurocausal.stats import pooled_rate

    if len(spiking_trained) != len(rate_trained) or any(len(a) != len(b) for a, b in zip(spiking_trained, rate_trained)):
        raise ParameterError("agreement.rate_trained", "outcome lists of other lengths", "the spiking-trained tests' shape")
    a = pooled_rate([sum(x) for x in spiking_trained], [len(x) for x in spiking_trained])
    b = pooled_rate([sum(x) for x in rate_trained], [len(x) for x in rate_trained])
    same = [x == y for xs, ys in zip(spiking_trained, rate_trained) for x, y in zip(xs, ys)]
    d = np.array([np.mean(xs) - np.mean(ys) for xs, ys in zip(spiking_trained, rate_trained) if len(xs)])
    ci, equivalent = None, None
    if d.size >= 2:
        se = float(np.std(d, ddof=1)) / np.sqrt(d.size)
        m = float(np.mean(d))
        t95, t90 = student_t.ppf(0.975, d.size - 1), student_t.ppf(0.95, d.size - 1)
        ci = [m - t95 * se, m + t95 * se]
        equivalent = bool(m - t90 * se > -margin and m + t90 * se < margin)
    return {"spiking_trained": a, "rate_trained": b, "difference": a["mean"] - b["mean"],
            "difference_per_seed": d.tolist(), "difference_ci": ci,
            "same_outcome": float(np.mean(same)) if same else float("nan"),
            "within_3_points": bool(abs(a["mean"] - b["mean"]) <= margin),
            "equivalent_within_3_points": equivalent}
