"""Checkpoints and resume (issue 8): a training run killed with SIGKILL right after its first
checkpoint, continued with ``--resume``, ends with the agent an uninterrupted run with the
same seed makes, bit for bit (rate realisation: deterministic given the seeds, so exact
equality is the tolerance), having lost at most one checkpoint interval. Both stages: touch
(counted in attempts) and grasp (a stage-2 learner, agent file format 2)."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from neurocausal.agentfile import load_agent, load_learner, read_agent_file, save_agent
from neurocausal.errors import FileFormatError
from neurocausal.training import make_touch_agent, touch_world, train_grasp, train_touch


def _kill_after_first_checkpoint(cmd, ckpt, timeout=90):
    """Start ``cmd``, SIGKILL it as soon as ``ckpt`` holds a readable checkpoint; return
    that checkpoint's counters."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    counters = None
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < timeout and proc.poll() is None:
            if ckpt.exists():
                # written atomically (temporary file + os.replace): always whole
                counters = read_agent_file(ckpt)[0]["counters"]
                os.kill(proc.pid, signal.SIGKILL)
                break
            time.sleep(0.01)
    finally:
        proc.wait(timeout=30)
    assert counters is not None and proc.returncode == -signal.SIGKILL, \
        f"the run ended before it was killed ({proc.returncode}): {proc.stderr.read().decode()[-500:]}"
    return counters


def _cli(*args):
    return [sys.executable, "-m", "neurocausal", *map(str, args)]


def test_touch_run_killed_after_its_first_checkpoint_resumes_to_the_same_agent(tmp_path):
    n, every = 10, 20
    out, ckpt = tmp_path / "agent.npz", tmp_path / "agent.ckpt.npz"
    cmd = _cli("train", "--stage", "touch", "--seed", "0", "--backend", "rate", "--touch-events", n,
               "--checkpoint-every", every, "--out", out, "-q")
    saved = _kill_after_first_checkpoint(cmd, ckpt)
    assert not out.exists() and saved["attempts"] % every == 0 and saved["touch_events"] < n

    again = subprocess.run(cmd, capture_output=True, text=True, timeout=120)   # without --resume: refused
    assert again.returncode == 2 and "--resume" in again.stderr and "Traceback" not in again.stderr
    assert read_agent_file(ckpt)[0]["counters"] == saved                        # ... and left alone

    res = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "resuming from checkpoint" in res.stderr and f"resumed at attempt {saved['attempts']}" in res.stdout
    assert not ckpt.exists()

    world = touch_world()
    ref = make_touch_agent(0, "rate", "cython", joint_limits=world.geometry.limits)
    train_touch(ref, touch_events=n, world=world)
    got = load_agent(out)
    assert got.touch_events == ref.touch_events == n and got.attempts == ref.attempts
    assert np.array_equal(got.brain.f2f4.weights, ref.brain.f2f4.weights)
    assert np.array_equal(got.brain.vta.v, ref.brain.vta.v)
    assert got.rng.bit_generator.state == ref.rng.bit_generator.state
    assert got.history == ref.history


@pytest.fixture(scope="module")
def touch_file(tmp_path_factory):
    """A stage-1 agent with 15 touch events (rate twin, about 2 s)."""
    world = touch_world()
    agent = make_touch_agent(2, "rate", "cython", joint_limits=world.geometry.limits)
    train_touch(agent, touch_events=15, world=world)
    return save_agent(agent, tmp_path_factory.mktemp("stage1") / "touch.npz")


def _grasp_reference(touch_file, attempts):
    from neurocausal.grasp import GraspLearner

    ref = GraspLearner(load_agent(touch_file))
    train_grasp(ref, attempts=attempts, world=touch_world())
    return ref


def _same_learner(a, b):
    assert (a.attempts, a.grasps, a.stable_grasps, a.physics_errors) == (b.attempts, b.grasps, b.stable_grasps,
                                                                         b.physics_errors)
    assert all(np.array_equal(x.weights, y.weights) for x, y in zip(a.f5.maps, b.f5.maps))
    assert np.array_equal(a.critic.v, b.critic.v)
    assert np.array_equal(a.brain.f2f4.weights, b.brain.f2f4.weights)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    assert a.log == b.log and a.history == b.history


def test_grasp_run_killed_after_its_first_checkpoint_resumes_to_the_same_learner(touch_file, tmp_path):
    n, every = 200, 20
    out, ckpt = tmp_path / "grasp.npz", tmp_path / "grasp.ckpt.npz"
    cmd = _cli("train", "--stage", "grasp", "--from", touch_file, "--attempts", n, "--checkpoint-every", every,
               "--out", out, "-q")
    saved = _kill_after_first_checkpoint(cmd, ckpt)
    assert not out.exists() and saved["attempts"] > 0
    meta = read_agent_file(ckpt)[0]
    assert meta["kind"] == "grasp_learner" and meta["grasp"]["state"]["attempts"] % every == 0
    res = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert f"resumed at attempt {meta['grasp']['state']['attempts']}" in res.stdout and not ckpt.exists()
    _same_learner(load_learner(out), _grasp_reference(touch_file, n))


def test_train_grasp_resumes_in_process_and_refuses_a_foreign_checkpoint(touch_file, tmp_path):
    """The library loop: stop after 40 attempts (checkpoint every 20), continue a fresh learner
    from the checkpoint to 60 == 60 in one go."""
    from neurocausal.grasp import GraspLearner, GraspParams

    ckpt = tmp_path / "c.npz"
    first = GraspLearner(load_agent(touch_file))
    train_grasp(first, attempts=40, world=touch_world(), checkpoint=ckpt, every=20)
    second = GraspLearner(load_agent(touch_file))
    info = train_grasp(second, attempts=60, world=touch_world(), checkpoint=ckpt, every=20)
    assert info["resumed_at"] == 40
    _same_learner(second, _grasp_reference(touch_file, 60))
    other = GraspLearner(load_agent(touch_file), GraspParams(removal_distance=0.08))
    with pytest.raises(FileFormatError, match="GraspParams"):
        train_grasp(other, attempts=100, world=touch_world(), checkpoint=ckpt)
    assert other.attempts == 0


def test_train_causative_resumes_in_process(touch_file, tmp_path):
    """Stage 3: 20 attempts with a checkpoint every 10, then a fresh learner continues from
    the checkpoint to 30 == 30 in one go (kinds, worlds, plans and learning identical)."""
    from neurocausal.agentfile import load_causative
    from neurocausal.causative import CausativeLearner
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import OBJECT_KINDS, train_causative_stage

    def fresh():
        g = GraspLearner(load_agent(touch_file))
        train_grasp(g, attempts=20, world=touch_world())
        return CausativeLearner(g, OBJECT_KINDS)

    ckpt = tmp_path / "c.npz"
    train_causative_stage(fresh(), attempts=20, checkpoint=ckpt, every=10)
    second = fresh()
    info = train_causative_stage(second, attempts=30, checkpoint=ckpt, every=10)
    assert info["resumed_at"] == 20
    ref = fresh()
    train_causative_stage(ref, attempts=30)
    assert second.history == ref.history and second.log == ref.log and second.attempts == ref.attempts == 30
    assert all(np.array_equal(second.critic[e].v, ref.critic[e].v) for e in ref.critic)
    got = load_causative(ckpt)
    assert got.history == ref.history
