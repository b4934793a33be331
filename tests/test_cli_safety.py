"""Nothing lost (issue 20): the command line refuses, before any work starts, what would
overwrite a result, drop what a later stage learned or fail only after training; a run that
learned nothing says so and exits 4; an interrupted run says how to continue."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest

from neurocausal import cli


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("safety")
    assert cli.main(["train", "--stage", "touch", "--backend", "rate", "--touch-events", "3", "--seed", "1",
                     "--out", str(d / "touch.npz"), "-q"]) == 0
    assert cli.main(["train", "--stage", "grasp", "--from", str(d / "touch.npz"), "--attempts", "5",
                     "--out", str(d / "grasp.npz"), "-q"]) == 0
    assert cli.main(["train", "--stage", "causative", "--from", str(d / "grasp.npz"), "--attempts", "5",
                     "--out", str(d / "caus.npz"), "-q"]) == 0
    return d


def test_an_existing_out_is_refused_unless_force(files, tmp_path, capsys):
    target = tmp_path / "kept.npz"
    target.write_bytes((files / "grasp.npz").read_bytes())
    before = target.read_bytes()
    code, _, err = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--touch-events", "1",
                       "--out", target, "-q")
    assert code == 2 and "exists" in err and "--force" in err and len(err.strip().splitlines()) == 1
    assert target.read_bytes() == before                       # untouched
    code, _, _ = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--touch-events", "1",
                     "--out", target, "--force", "-q")
    assert code == 0 and target.read_bytes() != before


@pytest.mark.parametrize("stage,source", [("touch", "grasp.npz"), ("touch", "caus.npz"), ("grasp", "caus.npz")])
def test_an_earlier_stage_from_a_later_file_is_refused(files, tmp_path, capsys, stage, source):
    extra = ["--touch-events", "1"] if stage == "touch" else ["--attempts", "9"]
    code, _, err = run(capsys, "train", "--stage", stage, "--from", files / source, *extra,
                       "--out", tmp_path / "x.npz", "-q")
    assert code == 2 and "would drop what it learned later" in err and not (tmp_path / "x.npz").exists()


def test_outputs_are_checked_before_any_work(files, tmp_path, capsys):
    folder = tmp_path / "adir"
    folder.mkdir()
    code, _, err = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--out", folder, "-q")
    assert code == 2 and "is a folder" in err
    assert not any(tmp_path.glob("*.ckpt.npz"))               # no checkpoint left beside it
    code, _, err = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--out", tmp_path / "no" / "a.npz")
    assert code == 2 and "does not exist" in err
    if os.geteuid() != 0:                                      # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        code, _, err = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--out", ro / "a.npz")
        assert code == 2 and "not writable" in err
    code, _, err = run(capsys, "evaluate", files / "touch.npz", "--task", "touch", "--trials", "1",
                       "--json", folder)
    assert code == 2 and "--json" in err and "is a folder" in err
    code, _, err = run(capsys, "evaluate", files / "touch.npz", "--task", "touch", "--placements", folder)
    assert code == 2 and "a folder, not a placements file" in err


def test_a_run_that_learned_nothing_exits_4_and_keeps_its_file(tmp_path, capsys):
    out = tmp_path / "empty.npz"
    code, stdout, err = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--touch-events", "5",
                            "--max-attempts", "1", "--seed", "2", "--out", out, "-q")
    if "0 touch events" not in stdout:
        pytest.skip("seed 2's first attempt touched (the case needs a miss)")
    assert code == cli.EXIT_NOTHING_LEARNED == 4 and "learned nothing" in err and out.exists()


def test_interrupted_training_says_how_to_resume(tmp_path, capsys, monkeypatch):
    import neurocausal.training as T

    def interrupt(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(T, "train_touch", interrupt)
    code, _, err = run(capsys, "train", "--stage", "touch", "--backend", "rate", "--touch-events", "2",
                       "--out", tmp_path / "a.npz")
    assert code == 130 and "--resume" in err and "a.ckpt.npz" in err


def test_evaluation_leaves_the_file_and_its_counters_alone(files, tmp_path, capsys):
    before = (files / "caus.npz").read_bytes()
    code, _, _ = run(capsys, "evaluate", files / "caus.npz", "--task", "squash", "--trials", "2", "--backend", "rate",
                     "--json", tmp_path / "e.json")
    assert code == 0 and (files / "caus.npz").read_bytes() == before
    rec = json.loads((tmp_path / "e.json").read_text())
    assert 0.0 <= rec["success_rate"] <= 1.0 and np.isfinite(rec["success_wilson95"]).all()
