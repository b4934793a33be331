"""Sweeps beyond one process (issue 8): a two-seed sweep of the reach-to-touch study
(``--quick``, rate twin) on two joblib workers and on two workers of a Dask
``LocalCluster`` gives the serial numbers exactly (each seed's run depends on its seed only;
the rate realisation is deterministic, so equality is the tolerance), and each worker used
its own brian2 cache, removed after the sweep."""
import json
import pathlib
import sys

import pytest

STUDIES = pathlib.Path(__file__).resolve().parent.parent / "studies"
sys.path.insert(0, str(STUDIES))

import _common  # noqa: E402
import reach_to_touch as study  # noqa: E402

from neurocausal.sweep import brian2_cache_dir, run_tasks, worker_cache_dir  # noqa: E402

SEEDS = [0, 1]
TIMING = {"elapsed_s", "train_s", "test_s", "stage1_s"}


def _numbers(results):
    """A seed's result without its wall-clock fields (they differ run to run)."""
    return json.loads(json.dumps([{k: v for k, v in r.items() if k not in TIMING} for r in results],
                                 default=str))


def _small_run(seed):
    """The study's `run`, made smaller: the study's loop with 12 touch events and 4 test
    trials (the sweep machinery, not the study's numbers, is under test)."""
    cfg = study._config(True)
    cfg.update(touch_events=12, test_trials=4, heldout=6, max_attempts=300)
    orig = study._config
    study._config = lambda quick: cfg
    try:
        return study.run(seed, quick=True, backend="rate", codegen="numpy")
    finally:
        study._config = orig


@pytest.fixture(scope="module")
def serial():
    info = {}
    out = run_tasks(_small_run, [{"seed": s} for s in SEEDS], jobs=1, info=info)
    assert info["engine"] == "serial"
    return _numbers(out)


def test_joblib_two_workers_equal_serial(serial):
    info = {}
    out = run_tasks(_small_run, [{"seed": s} for s in SEEDS], jobs=2, info=info)
    assert info["engine"] == "joblib" and info["workers"] == 2 and info["worker_caches"]
    assert _numbers(out) == serial


def test_run_seeds_jobs_2_equals_serial(serial):
    """The studies' entry point (``--jobs 2``) with the same function."""
    got = _common.run_seeds(lambda seed: _small_run(seed), SEEDS, 2)
    assert _numbers(got) == serial and _common._SWEEP["last"]["engine"] == "joblib"


def test_dask_local_cluster_two_workers_equals_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster:
        info = {}
        out = _common.run_seeds(lambda seed: _small_run(seed), SEEDS, 1, scheduler=cluster.scheduler_address)
        info = _common._SWEEP["last"]
        assert info["engine"] == "dask" and info["workers"] == 2
        assert _numbers(out) == serial
        # each task ran in a worker process of the cluster, not here
        pids = run_tasks(_pid, [{}, {}], scheduler=cluster.scheduler_address)
        assert all(p != _pid() for p in pids)


def _pid():
    import os

    return os.getpid()


def _cache_of_worker(_):
    import os

    return os.environ.get("CYTHON_CACHE_DIR"), os.getpid()


def _link_check(tmp):
    """In a worker (so this test process keeps its own CYTHON_CACHE_DIR and brian2 prefs)."""
    import os

    tmp = pathlib.Path(tmp)
    warm = tmp / "warm"
    d = worker_cache_dir(tmp / "sweep", warm)
    f = d / "_cython_magic_abc.so"
    return {"parent_ok": d.parent.parent == tmp / "sweep", "content": f.read_bytes().decode(),
            "lock_copied": (d / "_cython_magic_abc.lock").exists(),
            "linked": f.stat().st_ino == (warm / "_cython_magic_abc.so").stat().st_ino,
            "env": os.environ["CYTHON_CACHE_DIR"] == str(d.parent)}


def test_each_worker_has_its_own_cache_seeded_from_the_warm_one(tmp_path):
    warm = tmp_path / "warm"
    warm.mkdir()
    (warm / "_cython_magic_abc.so").write_bytes(b"compiled")
    (warm / "_cython_magic_abc.lock").write_bytes(b"")
    [r] = run_tasks(_link_check, [{"tmp": str(tmp_path)}, {"tmp": str(tmp_path)}], jobs=2,
                    per_worker_cache=False)[:1]
    assert r == {"parent_ok": True, "content": "compiled", "lock_copied": False, "linked": True, "env": True}
    # in a sweep, workers get distinct caches, removed when the sweep ends
    out = run_tasks(_cache_of_worker, [{"_": i} for i in range(4)], jobs=2)
    by_pid = {pid: c for c, pid in out}
    assert len(set(by_pid.values())) == len(by_pid) >= 1
    assert all(c is not None and not pathlib.Path(c).exists() for c in by_pid.values())
    assert brian2_cache_dir().name == "brian_extensions"


def test_bad_jobs():
    from neurocausal.errors import ParameterError

    with pytest.raises(ParameterError, match="jobs"):
        run_tasks(_pid, [{}], jobs=0)


_CALLS: list = []


def _counted(seed, scale=1):
    _CALLS.append(seed)
    return {"seed": seed, "value": seed * scale}


def test_run_seeds_saves_each_seed_and_reuses_it_on_the_same_call(tmp_path, monkeypatch):
    """A study stopped part-way keeps the seeds it finished: each is saved under
    ``<--out>/seeds``; the same study, arguments and code reuse them, anything else (another
    argument, a file that does not load) runs the seed again."""
    monkeypatch.setitem(_common._SWEEP, "out", str(tmp_path))
    _CALLS.clear()
    first = _common.run_seeds(_counted, [3, 4], 1, scale=2)
    saved = tmp_path / "seeds" / "test_sweep"   # one folder per study script
    assert _CALLS == [3, 4] and sorted(p.name for p in saved.iterdir()) == ["seed_3.pkl", "seed_4.pkl"]
    assert _common.run_seeds(_counted, [3, 4, 5], 1, scale=2) == first + [{"seed": 5, "value": 10}]
    assert _CALLS == [3, 4, 5] and _common._SWEEP["last"]["seeds_reused"] == [3, 4]
    assert _common.run_seeds(_counted, [3], 1, scale=3) == [{"seed": 3, "value": 9}]   # other kwargs: run again
    (saved / "seed_4.pkl").write_bytes(b"not a pickle")
    assert _common.run_seeds(_counted, [4], 1, scale=2) == [{"seed": 4, "value": 8}]
    assert _CALLS == [3, 4, 5, 3, 4]
    # a seed saved before the per-study folders (<out>/seeds/seed_N.pkl) is still found
    (saved / "seed_5.pkl").rename(tmp_path / "seeds" / "seed_5.pkl")
    assert _common.run_seeds(_counted, [5], 1, scale=2) == [{"seed": 5, "value": 10}] and _CALLS == [3, 4, 5, 3, 4]



def test_run_seeds_reuses_a_seed_of_other_code_only_when_told(tmp_path, monkeypatch):
    monkeypatch.setitem(_common._SWEEP, "out", str(tmp_path))
    _CALLS.clear()
    _common.run_seeds(_counted, [7], 1)          # saved with this code's hash
    real = _common.source_hash()
    monkeypatch.setattr(_common, "source_hash", lambda: "other code")
    monkeypatch.setenv("NEUROCAUSAL_REUSE_SEEDS", "any-source")
    assert _common.run_seeds(_counted, [7], 1) == [{"seed": 7, "value": 7}] and _CALLS == [7]
    assert _common._SWEEP["last"]["seeds_reused_other_source"] == {7: real}
    monkeypatch.delenv("NEUROCAUSAL_REUSE_SEEDS")
    _common.run_seeds(_counted, [7], 1)          # other code, not told: run again
    assert _CALLS == [7, 7]


def test_seed_folder_is_named_in_the_study_process(tmp_path, monkeypatch):
    """A worker sent a script's function by value (cloudpickle, ``--jobs 2``) sees its file as
    "<dynamic-code>". The folder is named where the call is made, so every engine saves where
    the same command looks; seeds that older workers saved under that name are still found."""
    import inspect
    import types

    call = _common._SeedCall(_counted, {}, str(tmp_path))
    # the worker's view of the function it was sent
    call.fn = types.FunctionType(_counted.__code__.replace(co_filename="<dynamic-code>"), _counted.__globals__,
                                 argdefs=_counted.__defaults__)
    assert inspect.getfile(call.fn) == "<dynamic-code>"
    _CALLS.clear()
    assert call(3) == {"seed": 3, "value": 3}
    assert (tmp_path / "test_sweep" / "seed_3.pkl").is_file() and not (tmp_path / "<dynamic-code>").exists()
    # a seed saved by an older worker in <out>/seeds/<dynamic-code>/ is reused
    monkeypatch.setitem(_common._SWEEP, "out", str(tmp_path / "run"))
    _common.run_seeds(_counted, [5], 1)
    seeds = tmp_path / "run" / "seeds"
    (seeds / "<dynamic-code>").mkdir()
    (seeds / "test_sweep" / "seed_5.pkl").rename(seeds / "<dynamic-code>" / "seed_5.pkl")
    assert _common.run_seeds(_counted, [5], 1) == [{"seed": 5, "value": 5}]
    assert _CALLS == [3, 5] and _common._SWEEP["last"]["seeds_reused"] == [5]
