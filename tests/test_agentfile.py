"""Saved agents (issue 8): the round trip reproduces the agent bit for bit (rate realisation:
deterministic given the seeds, so exact equality is the tolerance), and every kind of bad file
is refused with `FileFormatError` before an agent is handed out. Format 2 also saves a
stage-2 `GraspLearner` (F5, the grasp critic, its parameters, generator and counters) that
loads back to make the same grasp attempts; format-1 files are still read."""
import json
import pathlib
import sys


import numpy as np
import pytest

from neurocausal.agentfile import (FORMAT_VERSION, agent_config, file_kind, load,
                                   load_agent, load_learner, read_agent_file, restore_agent, save_agent)
from neurocausal.errors import FileFormatError
from neurocausal.seeding import SeedTree
from neurocausal.training import make_touch_agent, touch_world, train_touch

STUDIES = pathlib.Path(__file__).resolve().parent.parent / "studies"


@pytest.fixture(scope="module")
def world():
    return touch_world()


@pytest.fixture(scope="module")
def trained(world, tmp_path_factory):
    """An agent after 4 touch events (about 100 attempts, 1.5 s on the rate twin), saved."""
    agent = make_touch_agent(3, "rate", "numpy", joint_limits=world.geometry.limits)
    train_touch(agent, touch_events=4, world=world)
    path = tmp_path_factory.mktemp("agents") / "agent.npz"
    save_agent(agent, path)
    return agent, path


sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _agentfiles import rewrite as _rewrite  # noqa: E402  (shared with the other agent-file tests)


def test_round_trip_state(trained):
    agent, path = trained
    b = load_agent(path)
    assert b is not agent and agent.touch_events == 4
    assert np.array_equal(b.brain.f2f4.weights, agent.brain.f2f4.weights)
    assert np.array_equal(b.brain.vta.v, agent.brain.vta.v)
    assert b.rng.bit_generator.state == agent.rng.bit_generator.state
    assert (b.attempts, b.touch_events, b.physics_errors) == (agent.attempts, agent.touch_events, agent.physics_errors)
    assert agent_config(b) == json.loads(json.dumps(agent_config(agent)))
    assert b.brain.config == agent.brain.config and b.exploration == agent.exploration and b.training == agent.training
    assert len(b.memory) == len(agent.memory) == 4 and b.memory.n_added == agent.memory.n_added
    for e, f in zip(agent.memory, b.memory):
        assert np.array_equal(e.pre, f.pre) and np.array_equal(e.post, f.post) and e.score == f.score
        assert np.array_equal(e.info["q"], f.info["q"]) and np.array_equal(e.info["centroid"], f.info["centroid"])
    assert b.history == agent.history and len(b.history["attempt"]) == agent.attempts
    assert b.stages == ["touch"]
    meta, _ = read_agent_file(path)
    assert meta["format_version"] == FORMAT_VERSION and meta["versions"]["numpy"] == np.__version__


def _same_attempts(a, b, world, seeds, act):
    """Yield the episodes ``act(a)``, ``act(b)`` on worlds reset with each seed, checking
    that they end alike (outcome, executed goal)."""
    for seed in seeds:
        eps = []
        for x in (a, b):
            world.reset(seed=seed)
            eps.append(act(x))
        assert eps[0].outcome == eps[1].outcome and np.array_equal(eps[0].executed_goal, eps[1].executed_goal)
        yield eps


def test_loaded_agent_makes_the_same_next_attempts(trained, world):
    """Same world seeds in, same episodes and weights out, bit for bit (rate realisation)."""
    agent, path = trained
    a, b = load_agent(path), load_agent(path)   # `agent` itself stays untouched for other tests
    list(_same_attempts(a, b, world, range(1000, 1040), lambda x: x.attempt_touch(world, "tube")))  # checks each
    assert a.touch_events == b.touch_events
    assert np.array_equal(a.brain.f2f4.weights, b.brain.f2f4.weights)
    # ... and the same as the agent that was saved, continued
    world.reset(seed=1000)
    ref = load_agent(path)
    ep_ref = ref.attempt_touch(world, "tube")
    world.reset(seed=1000)
    ep_orig = agent.attempt_touch(world, "tube", learn=False)
    assert np.array_equal(ep_ref.executed_goal, ep_orig.executed_goal)


def test_non_default_configuration_round_trips(world, tmp_path):
    from neurocausal.circuits.premotor import ReachMapParams

    agent = make_touch_agent(5, "rate", "numpy", joint_limits=world.geometry.limits, training="replay",
                             window=7, rpe="signed", annealing="global")
    agent.brain.f2f4.weights[3, 5] = 0.25
    p = save_agent(agent, tmp_path / "x.npz", compress=False)
    b = load_agent(p)
    assert b.training.replay and b.training.window == 7 and b.memory.capacity == 7
    assert b.brain.config.vta.mode == "signed" and b.exploration.annealing == "global"
    assert b.brain.config.reach == ReachMapParams() and isinstance(b.brain.config.reach.shape, tuple)
    assert b.brain.f2f4.weights[3, 5] == 0.25


def test_train_touch_is_the_study_loop(world):
    """train_touch draws the same worlds as studies/reach_to_touch.py `run`, so it learns the same weights."""
    sys.path.insert(0, str(STUDIES))
    try:
        import reach_to_touch as study
    finally:
        sys.path.remove(str(STUDIES))
    a = study.make_agent(world, 2, "rate", "numpy")
    seeds, k = SeedTree(2), 0
    while a.touch_events < 3:
        world.reset(seed=int(seeds.child("train_world").int_seed(str(k))))
        k += 1
        a.attempt_touch(world, "tube")
    b = make_touch_agent(2, "rate", "numpy", joint_limits=world.geometry.limits)
    train_touch(b, touch_events=3, world=world)
    assert b.attempts == a.attempts and np.array_equal(a.brain.f2f4.weights, b.brain.f2f4.weights)


# -- bad files ----------------------------------------------------------------------------------
def test_truncated_and_garbage_files(trained, tmp_path):
    _, path = trained
    data = path.read_bytes()
    for name, blob in (("trunc.npz", data[: len(data) // 2]), ("empty.npz", b""), ("text.npz", b"hello\n" * 100)):
        (tmp_path / name).write_bytes(blob)
        with pytest.raises(FileFormatError, match="corrupted or truncated"):
            load_agent(tmp_path / name)
    with pytest.raises(FileNotFoundError, match="no such agent file"):
        load_agent(tmp_path / "nothing.npz")


def test_flipped_bytes_are_caught(trained, tmp_path):
    """A changed byte anywhere: the zip CRC or the checksum catches it."""
    _, path = trained
    data = bytearray(path.read_bytes())
    for i, pos in enumerate((len(data) // 3, len(data) // 2, 2 * len(data) // 3)):
        bad = bytearray(data)
        bad[pos] ^= 0xFF
        (tmp_path / f"flip{i}.npz").write_bytes(bytes(bad))
        with pytest.raises(FileFormatError):
            load_agent(tmp_path / f"flip{i}.npz")


def test_checksum_mismatch(trained, tmp_path):
    _, path = trained
    meta, arrays = read_agent_file(path)
    arrays["vta.v"] = arrays["vta.v"] + 1.0           # edited, checksum left as it was
    np.savez(tmp_path / "edited.npz", **arrays)
    with pytest.raises(FileFormatError, match="checksum mismatch"):
        load_agent(tmp_path / "edited.npz")


def test_other_format_version(trained, tmp_path):
    _, path = trained
    p = _rewrite(path, tmp_path / "v99.npz", lambda m, a: m.update(format_version=99))
    with pytest.raises(FileFormatError, match="format version 99.*reads versions 1, 2"):
        load_agent(p)


def test_format_1_files_are_still_read(trained, tmp_path):
    """A stage-1 file as format 1 wrote it (no ``kind``) loads to the same agent."""
    agent, path = trained

    def as_v1(m, a):
        m["format_version"] = 1
        m.pop("kind")
    p = _rewrite(path, tmp_path / "v1.npz", as_v1)
    assert read_agent_file(p)[0]["format_version"] == 1 and file_kind(p) == "agent"
    b, ref = load_agent(p), load_agent(path)     # (`agent` itself has made test attempts since)
    assert np.array_equal(b.brain.f2f4.weights, ref.brain.f2f4.weights) and b.attempts == ref.attempts
    assert b.rng.bit_generator.state == ref.rng.bit_generator.state and b.history == ref.history
    assert type(load(p)).__name__ == "Agent"
    with pytest.raises(FileFormatError, match="stage-1 agent, not a stage-2"):
        load_learner(p)


# -- stage 2: a GraspLearner (format 2) ----------------------------------------------------------
@pytest.fixture(scope="module")
def learner_file(trained, world, tmp_path_factory):
    """A grasp learner on the 4-touch agent after 40 random-regime attempts (rate), saved."""
    from neurocausal.grasp import GraspLearner, GraspParams
    from neurocausal.training import train_grasp

    _, path = trained
    learner = GraspLearner(load_agent(path), GraspParams(removal_distance=0.06, critic_rate=0.3))
    train_grasp(learner, attempts=40, world=world)
    assert learner.grasps > 0, "no grasp in 40 attempts: the round trip would not test the critic"
    return learner, save_agent(learner, tmp_path_factory.mktemp("grasp") / "grasp.npz")


def test_learner_round_trip_state(learner_file):
    learner, path = learner_file
    meta, arrays = read_agent_file(path)
    assert meta["format_version"] == FORMAT_VERSION == 2 and meta["kind"] == "grasp_learner"
    assert meta["stages"] == ["touch", "grasp"] and meta["grasp"]["skipped"] == []
    b = load_learner(path)
    assert b is not learner and type(load(path)) is type(learner)
    assert b.params == learner.params and b.critic.params == learner.critic.params
    assert b.brain.f1.params.removal_distance == learner.brain.f1.params.removal_distance == 0.06
    assert all(np.array_equal(x.weights, y.weights) for x, y in zip(b.f5.maps, learner.f5.maps))
    assert np.array_equal(b.critic.v, learner.critic.v) and np.any(b.critic.v != 0)
    assert np.array_equal(b.brain.f2f4.weights, learner.brain.f2f4.weights)
    assert b.rng.bit_generator.state == learner.rng.bit_generator.state
    assert (b.attempts, b.grasps, b.stable_grasps, b.physics_errors) == (
        learner.attempts, learner.grasps, learner.stable_grasps, learner.physics_errors)
    assert b.log == learner.log and b.history == learner.history
    # a stage-2 file still gives its agent (with F5) to load_agent
    a = load_agent(path)
    assert a.brain.f5 is not None and a.stages == ["touch", "grasp"]
    assert a.history == learner.agent.history and set(a.history) >= {"touched", "touch_events"}
    assert set(b.history) == {"attempt", "outcome", "reward", "stable_grasps"} and len(b.history["attempt"]) == 40


def test_loaded_learner_makes_the_same_grasp_attempts(learner_file, world):
    """Same world seeds in, same grasp episodes, F5 weights and critic out, bit for bit."""
    _, path = learner_file
    a, b = load_learner(path), load_learner(path)
    for eps in _same_attempts(a, b, world, range(5000, 5030), lambda x: x.attempt_grasp(world, "tube")):
        assert eps[0].perturbations == eps[1].perturbations
    assert a.log == b.log and np.array_equal(a.critic.v, b.critic.v)
    assert all(np.array_equal(x.weights, y.weights) for x, y in zip(a.f5.maps, b.f5.maps))


def test_bad_learner_files(learner_file, tmp_path):
    _, path = learner_file
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "flip.npz").write_bytes(bytes(data))
    with pytest.raises(FileFormatError):
        load_learner(tmp_path / "flip.npz")
    p = _rewrite(path, tmp_path / "nograsp.npz", lambda m, a: m.pop("grasp"))
    with pytest.raises(FileFormatError, match="grasp"):
        load_learner(p)
    p = _rewrite(path, tmp_path / "critic.npz", lambda m, a: a.update({"grasp.critic.v": a["grasp.critic.v"][:-1]}))
    with pytest.raises(FileFormatError, match="grasp.critic.v"):
        load_learner(p)
    p = _rewrite(path, tmp_path / "params.npz", lambda m, a: m["grasp"]["params"].update(removal_distance=-1))
    with pytest.raises(FileFormatError, match="removal_distance"):
        load_learner(p)
    p = _rewrite(path, tmp_path / "kind.npz", lambda m, a: m.update(kind="reflex_learner"))
    with pytest.raises(FileFormatError, match="unknown kind"):
        load(p)


def test_shapes_are_checked_against_the_configuration(trained, tmp_path):
    _, path = trained
    p = _rewrite(path, tmp_path / "shape.npz", lambda m, a: a.update({"f2f4.weights": a["f2f4.weights"][:, :-1]}))
    with pytest.raises(FileFormatError, match="f2f4.weights.*shape"):
        load_agent(p)

    def smaller_map(m, a):
        m["brain_config"]["reach"]["shape"] = [20, 20]     # config now implies (400, 1600)
    p = _rewrite(path, tmp_path / "cfg.npz", smaller_map)
    with pytest.raises(FileFormatError, match="configuration implies"):
        load_agent(p)


def test_bad_parameters_and_unknown_fields(trained, tmp_path):
    _, path = trained
    p = _rewrite(path, tmp_path / "bad.npz", lambda m, a: m["exploration"].update(sigma_max=-1.0))
    with pytest.raises(FileFormatError, match="sigma_max"):
        load_agent(p)
    p = _rewrite(path, tmp_path / "unknown.npz", lambda m, a: m["training"].update(new_knob=3))
    with pytest.raises(FileFormatError, match="new_knob"):
        load_agent(p)
    p = _rewrite(path, tmp_path / "nan.npz", lambda m, a: a["vta.v"].__setitem__(0, np.nan))
    with pytest.raises(FileFormatError, match="non-finite"):
        load_agent(p)


def test_restore_refuses_another_configuration_and_leaves_the_agent_alone(trained, world):
    _, path = trained
    other = make_touch_agent(4, "rate", "numpy", joint_limits=world.geometry.limits)   # another seed
    before = other.brain.f2f4.weights.copy()
    with pytest.raises(FileFormatError, match="another configuration.*seed"):
        restore_agent(other, path)
    assert np.array_equal(other.brain.f2f4.weights, before) and other.attempts == 0


def test_save_is_atomic_and_leaves_no_temporary_files(trained, tmp_path):
    agent, _ = trained
    p = save_agent(agent, tmp_path / "sub" / "a.npz")
    save_agent(agent, p)       # overwrite in place
    assert sorted(x.name for x in p.parent.iterdir()) == ["a.npz"]
    load_agent(p)


# -- stage 3: a CausativeLearner (format 2, saved generically) ------------------------------------
@pytest.fixture(scope="module")
def causative_file(learner_file, tmp_path_factory):
    """A causative learner on the grasp learner after 24 stage-3 attempts (rate), saved."""
    from neurocausal.causative import CausativeLearner
    from neurocausal.training import OBJECT_KINDS, train_causative_stage

    _, path = learner_file
    cl = CausativeLearner(load_learner(path), OBJECT_KINDS)
    train_causative_stage(cl, attempts=24)
    return cl, save_agent(cl, tmp_path_factory.mktemp("causative") / "causative.npz")


def test_causative_learner_round_trip(causative_file, learner_file):
    from neurocausal.agentfile import load_causative

    cl, path = causative_file
    meta, arrays = read_agent_file(path)
    assert meta["kind"] == "causative_learner" and meta["stages"] == ["touch", "grasp", "causative"]
    assert any(k.startswith("causative.cmap.maps.") for k in arrays)
    b = load_causative(path)
    assert b.params == cl.params and b.attempts == cl.attempts == 24 and b.log == cl.log
    assert b.history == cl.history
    for e in cl.critic:
        assert np.array_equal(b.critic[e].v, cl.critic[e].v)
    for a in cl.cmap.maps:
        assert all(np.array_equal(x.weights, y.weights) for x, y in zip(cl.cmap.maps[a], b.cmap.maps[a]))
    assert b.rng.bit_generator.state == cl.rng.bit_generator.state
    assert type(load(path)) is type(cl) and type(load_learner(path)) is type(cl.grasp)
    with pytest.raises(FileFormatError, match="not a stage-3"):
        load_causative(learner_file[1])


def test_loaded_causative_learner_makes_the_same_attempts(causative_file):
    from neurocausal.agentfile import load_causative
    from neurocausal.training import _reset_in_region

    _, path = causative_file
    a, b = load_causative(path), load_causative(path)
    worlds = {k: touch_world(k) for k in ("tube", "squashable", "lever")}
    for k in range(12):
        kind = ("squashable", "lever", "tube")[k % 3]
        eps = []
        for x in (a, b):
            _reset_in_region(worlds[kind], kind, 700 + k, "restricted")
            eps.append(x.attempt(worlds[kind], kind))
        assert (eps[0].plan, eps[0].outcome) == (eps[1].plan, eps[1].outcome)
    assert a.log == b.log and all(np.array_equal(a.critic[e].v, b.critic[e].v) for e in a.critic)


def test_causative_file_with_foreign_state_is_refused(causative_file, tmp_path):
    from neurocausal.agentfile import load_causative

    _, path = causative_file
    p = _rewrite(path, tmp_path / "extra.npz", lambda m, a: a.update({"causative.cmap.maps.poke.0.weights": np.zeros(3)}))
    with pytest.raises(FileFormatError, match="no matching place"):
        load_causative(p)
    p = _rewrite(path, tmp_path / "nocaus.npz", lambda m, a: m.pop("causative"))
    with pytest.raises(FileFormatError, match="causative"):
        load_causative(p)
