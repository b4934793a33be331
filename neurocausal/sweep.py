"""Sweeps: run one function over seeds and configurations, serially, on the local cores
(joblib) or on a cluster (Dask distributed).

Every study of ``studies/`` runs its seeds through `run_tasks` (via ``studies/_common.py``
``run_seeds``)::

    results = run_tasks(run, [{"seed": s, "quick": True} for s in range(5)], jobs=4)
    results = run_tasks(run, tasks, scheduler="tcp://10.0.0.5:8786")   # a Dask cluster

The results come back in the order of the tasks, and each task computes exactly what it
computes serially: a task's randomness comes from its own seed (`neurocausal.seeding`), never
from the process it lands on, so a sweep on two workers gives the serial numbers
(``tests/test_sweep.py``).

brian2's code generation with several workers (DESIGN.md, "Measured pitfalls"): the
function ``warmup`` given to `run_tasks` runs first in this process and compiles the spiking
models into brian2's Cython cache. Each worker process then gets *its own* cache directory
(`worker_cache_dir`), filled with hard links (or copies) of the warmed cache when the worker
runs on this host, so that workers read compiled modules without compiling them again, and a
module a worker does compile is written to its own folder only: no two workers ever write
one cache. The per-worker folders live under one folder per sweep, removed when the sweep
ends. On a remote worker (another host) the folder starts empty and the worker process
compiles what it runs once per sweep (the compiled modules are tied to the CPU anyway:
``-march=native``); a cluster with a shared home folder seeds it like a local worker only
when the host names match, so a CPU mismatch never loads another machine's build.

Dask workers should run one thread each (``dask worker ADDRESS --nthreads 1``): brian2 keeps
global state (preferences, the magic network) and a spiking run is not thread-safe.
"""
from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import socket
import sys
import uuid

from .errors import ParameterError, check_int

__all__ = ["run_tasks", "worker_cache_dir", "brian2_cache_dir", "SweepInfo", "ENGINES"]

ENGINES = ("serial", "joblib", "dask")


def brian2_cache_dir() -> pathlib.Path:
    """brian2's Cython cache of this process: ``prefs.codegen.runtime.cython.cache_dir`` when
    brian2 is loaded and the preference is set, else ``$CYTHON_CACHE_DIR/brian_extensions``
    (Cython's default base is ``~/.cython``). Does not import brian2."""
    if "brian2" in sys.modules:
        from brian2.codegen.runtime.cython_rt.extension_manager import get_cython_cache_dir

        d = get_cython_cache_dir()
        if d:
            return pathlib.Path(d)
    try:
        from Cython.Build.Cache import get_cython_cache_dir as base      # Cython >= 3.1
    except ImportError:     # pragma: no cover - older Cython
        try:
            from Cython.Utils import get_cython_cache_dir as base
        except ImportError:
            return pathlib.Path.home() / ".cython" / "brian_extensions"
    return pathlib.Path(base()) / "brian_extensions"


def worker_cache_dir(sweep_dir, seed_cache=None, host: str | None = None) -> pathlib.Path:
    """Give this process its own brian2 Cython cache for the sweep.

    Parameters
    ----------
    sweep_dir : path
        The sweep's folder of per-worker caches; this process uses
        ``sweep_dir / "<hostname>-<pid>" / "brian_extensions"``.
    seed_cache : path, optional
        A warmed cache (the parent's) to start from: its files are hard-linked (copied when
        links are not possible) into the new folder. Used only on ``host``.
    host : str, optional
        The host the warmed cache is on (default: this host).

    Returns
    -------
    pathlib.Path
        The cache folder; created on the first call in a process, reused by later tasks.

    Notes
    -----
    Sets ``CYTHON_CACHE_DIR`` (read by brian2 when its preference is unset, on its first
    compile in the process) and, when brian2 is loaded already, the preference
    ``prefs.codegen.runtime.cython.cache_dir`` itself; it does not import brian2, so a task
    on the rate twin never loads it.
    """
    me = socket.gethostname()
    base = pathlib.Path(sweep_dir) / f"{me}-{os.getpid()}"
    d = base / "brian_extensions"
    if not d.is_dir():
        d.mkdir(parents=True, exist_ok=True)
        src = pathlib.Path(seed_cache) if seed_cache is not None else None
        if src is not None and (host is None or host == me) and src.is_dir():
            for f in src.iterdir():
                if not f.is_file() or f.suffix == ".lock":
                    continue
                try:
                    os.link(f, d / f.name)
                except OSError:
                    shutil.copy2(f, d / f.name)
    os.environ["CYTHON_CACHE_DIR"] = str(base)
    if "brian2" in sys.modules:
        import brian2

        brian2.prefs.codegen.runtime.cython.cache_dir = str(d)
    return d


@contextlib.contextmanager
def one_blas_thread():
    """Run the block with BLAS on one thread in this process.

    The maps' matrix-vector products (`PopulationMap.drive`) are too small for threads, and
    a sweep keeps every core busy (timings: see docs/notes/2026-12-17-docstring-history.md).
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


class SweepInfo(dict):
    """What ran a sweep (recorded in a study's JSON): ``engine`` (one of `ENGINES`),
    ``jobs``, ``scheduler``, ``workers`` (the worker count the engine reported) and
    ``worker_caches`` (per-worker brian2 caches used)."""


def _run_one(blob: bytes, kwargs: dict, sys_path: list, sweep_dir, seed_cache, host):
    """Run one task in a worker: make the parent's import path available, take this worker's
    own brian2 cache, then unpickle and call the function (unpickling may import the study
    module, hence the path first)."""
    import cloudpickle

    for p in reversed(sys_path):
        if p not in sys.path:
            sys.path.insert(0, p)
    if sweep_dir is not None:
        worker_cache_dir(sweep_dir, seed_cache, host)
    fn = cloudpickle.loads(blob)
    with one_blas_thread():
        return fn(**kwargs)


def _cloudpickle():
    try:
        import cloudpickle
    except ImportError:     # joblib vendors it
        from joblib.externals import cloudpickle
        sys.modules.setdefault("cloudpickle", cloudpickle)
    return cloudpickle


def run_tasks(fn, tasks, *, jobs: int = 1, scheduler: str | None = None, warmup=None,
              per_worker_cache: bool = True, info: dict | None = None) -> list:
    """Call ``fn(**task)`` for every task; results in the order of ``tasks``.

    Parameters
    ----------
    fn : callable
        A module-level function, or one defined in a script (it is sent to workers with
        cloudpickle: by reference when its module is importable there, else by value).
    tasks : sequence of dict
        Keyword arguments of each call: a seed, a configuration, or both.
    jobs : int
        Worker processes on this machine (joblib's ``loky`` backend); 1 runs serially in
        this process. Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``), or a
        ``distributed.Client`` / ``LocalCluster`` object: the tasks run on its workers.
    warmup : callable, optional
        ``warmup()`` runs first, in this process: compile the spiking models into brian2's
        cache here, once, before any worker starts.
    per_worker_cache : bool
        Give each worker process its own brian2 cache seeded from the warmed one (default;
        see the module notes). False: workers share this process's cache (brian2 locks each
        module while compiling it, but two workers then write one folder).
    info : dict, optional
        Filled with what ran the sweep (`SweepInfo` fields).

    Returns
    -------
    list
        ``[fn(**task) for task in tasks]``.

    Raises
    ------
    neurocausal.errors.ParameterError
        ``jobs < 1``.
    ImportError
        joblib or dask.distributed missing for a parallel sweep (``pip install
        "neurocausal[cluster]"``).
    """
    tasks = [dict(t) for t in tasks]
    jobs = check_int("jobs", jobs, low=1)
    if warmup is not None:
        warmup()
    engine = "dask" if scheduler is not None else ("joblib" if jobs > 1 and len(tasks) > 1 else "serial")
    rec = {"engine": engine, "jobs": jobs if engine == "joblib" else (1 if engine == "serial" else None),
           "scheduler": None if scheduler is None else (scheduler if isinstance(scheduler, str) else repr(scheduler)),
           "workers": 1, "worker_caches": False}
    if info is not None:
        info.update(rec)
    if engine == "serial":
        with one_blas_thread():
            return [fn(**t) for t in tasks]

    cloudpickle = _cloudpickle()
    blob = cloudpickle.dumps(fn)
    sweep_dir = seed_cache = None
    if per_worker_cache:
        seed_cache = brian2_cache_dir()
        sweep_dir = seed_cache.parent / f"{seed_cache.name}-sweeps" / f"sweep-{uuid.uuid4().hex[:12]}"
    host = socket.gethostname()
    args = (list(sys.path), None if sweep_dir is None else str(sweep_dir),
            None if seed_cache is None else str(seed_cache), host)
    try:
        if engine == "joblib":
            out, rec["workers"] = _run_joblib(jobs, blob, tasks, args)
        else:
            out, rec["workers"] = _run_dask(scheduler, blob, tasks, args)
    finally:
        if sweep_dir is not None:
            rec["worker_caches"] = True
            shutil.rmtree(sweep_dir, ignore_errors=True)
            try:
                sweep_dir.parent.rmdir()        # only when no other sweep is running
            except OSError:
                pass
    if info is not None:
        info.update(rec)
    return list(out)


def _run_joblib(jobs, blob, tasks, args):
    from joblib import Parallel, delayed

    n = min(jobs, len(tasks))
    # loky keeps its workers for the next sweep (idle ones exit after 300 s); a reused
    # worker takes the new sweep's cache folder on its first task of that sweep
    with Parallel(n_jobs=n, backend="loky", prefer="processes") as par:
        return par(delayed(_run_one)(blob, t, *args) for t in tasks), n


def _run_dask(scheduler, blob, tasks, args):
    from distributed import Client

    own = isinstance(scheduler, str)
    if own:
        client = Client(scheduler)
    elif isinstance(scheduler, Client):
        client = scheduler
    elif hasattr(scheduler, "scheduler_address"):       # a LocalCluster / SpecCluster
        client, own = Client(scheduler), True
    else:
        raise ParameterError("scheduler", scheduler, "a scheduler address or a distributed Client / cluster")
    try:
        workers = len(client.scheduler_info().get("workers", {}))
        futures = [client.submit(_run_one, blob, t, *args, pure=False) for t in tasks]
        out = client.gather(futures)
        if args[1] is not None:
            # remote workers made their caches on their own hosts: remove them there
            sweep_dir = args[1]
            client.run(shutil.rmtree, sweep_dir, True)
    finally:
        if own:
            client.close()
    return out, workers
