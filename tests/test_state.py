"""Declared state (issue 16, item 5): every stateful class says what it persists (``_state``),
and the agent file walks those declarations to write, check and restore. The tests: each
declared attribute exists on a freshly built object; a round trip of each stage restores
exactly the declared state; a file lacking a declared entry (or holding one with no declared
place) is refused; a file written by main before the declarations (tests/data) still loads
and saves back to the same file."""
import json
import pathlib
import sys


import numpy as np
import pytest

from neurocausal import state
from neurocausal.agentfile import (is_causative, is_learner, load_agent, load_causative,
                                   load_learner, read_agent_file, restore_causative, save_agent)
from neurocausal.errors import FileFormatError

MAIN_FILE = pathlib.Path(__file__).resolve().parent / "data" / "main_causative.npz"

# attributes that are configuration (rebuilt from the file's parameters) or saved by another
# section; every other attribute of a trained object must be declared in its _state
NOT_STATE = {
    "Agent": {"seeds", "exploration", "training"},
    "GraspLearner": {"agent", "params", "f5"},
    "CausativeLearner": {"grasp", "agent", "params", "object_names", "gate"},
}


@pytest.fixture(scope="module")
def main_learner():
    """The stage-3 learner of the file main wrote (3 touch, 3 grasp, 3 causative attempts)."""
    return load_causative(MAIN_FILE)


@pytest.fixture(scope="module")
def fresh():
    from neurocausal.causative import CausativeLearner
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import OBJECT_KINDS, make_touch_agent, touch_world

    agent = make_touch_agent(1, "rate", "numpy", joint_limits=touch_world().geometry.limits)
    return CausativeLearner(GraspLearner(agent), OBJECT_KINDS)


def _stateful_objects(root):
    """Every object under ``root`` (included) reached through the declarations."""
    out, todo, seen = [], [root], set()
    while todo:
        obj = todo.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        out.append(obj)
        values = [getattr(obj, n) for n in state.declared(obj) if hasattr(obj, n)]
        while values:
            v = values.pop()
            if state.is_stateful(v):
                todo.append(v)
            elif isinstance(v, dict):
                values.extend(v.values())
            elif isinstance(v, (list, tuple)):
                values.extend(v)
    return out


def test_every_declared_attribute_exists_on_a_fresh_object(fresh):
    objs = _stateful_objects(fresh) + _stateful_objects(fresh.grasp) + _stateful_objects(fresh.agent)
    names = {type(o).__name__ for o in objs}
    assert {"Agent", "Brain", "ReachMap", "VTA", "PerturbationMap", "PopulationMap", "GraspLearner", "CausativeLearner",
            "CausativeMap", "GridCode", "PopulationCode", "ConjunctiveCode", "Affordances", "CIPS", "ActionSelection",
            "ActionRecognition", "SeedTree", "RateMap"} <= names
    for o in objs:
        assert state.missing_declared(o) == [], type(o).__name__
        assert isinstance(type(o)._state, tuple) and set(state.optional(o)) <= set(state.declared(o))
    # the held dlPFC selection (None on a fresh learner)
    sel = fresh.dlpfc.select(np.zeros(len(fresh.dlpfc.plans)))
    assert state.missing_declared(sel) == []
    fresh.dlpfc.release()


def test_spiking_realisations_declare_their_run_counters():
    from neurocausal.backends.spiking import SpikingMap
    from neurocausal.grasp import SharedSpikingMap
    from neurocausal.population import PopulationCode
    from neurocausal.projection import PopulationMap

    m = PopulationMap(PopulationCode(4), PopulationCode(3))
    net = SpikingMap(m, seed=2, codegen="numpy")
    view = SharedSpikingMap(net, PopulationMap(PopulationCode(4), PopulationCode(3)), seed=5)
    assert state.missing_declared(net) == [] and state.missing_declared(view) == []
    paths = {p: e.kind for p, e in state.walk(view).entries.items()}
    assert paths == {"shared.seed": "number", "shared.window": "number", "shared.n_runs": "number",
                     "seed": "number", "n_runs": "number"}


def test_trained_objects_hold_no_undeclared_state(main_learner):
    for obj in (main_learner, main_learner.grasp, main_learner.agent):
        name = type(obj).__name__
        undeclared = set(vars(obj)) - set(state.declared(obj)) - NOT_STATE[name]
        assert not undeclared, f"{name}: declare {sorted(undeclared)} in _state (or list them as configuration here)"


def test_an_undeclared_class_is_not_walked_silently():
    class Area:
        _state = ("w", "part")

        def __init__(self, part):
            self.w, self.part = np.zeros(3), part

    class Stateless:
        _state = ()

    class Opaque:
        pass

    assert list(state.walk(Area(Stateless())).entries) == ["w"]
    with pytest.raises(state.StateError, match="part.*Opaque.*declares no _state"):
        state.walk(Area(Opaque()))
    with pytest.raises(state.StateError, match="declares no _state"):
        state.walk(Opaque())


def test_type_checks_are_by_class(main_learner):
    class Lookalike:
        agent = f5 = critic = params = grasp = cmap = None

    assert is_causative(main_learner) and not is_learner(main_learner)
    assert is_learner(main_learner.grasp) and not is_causative(main_learner.grasp)
    assert not is_learner(Lookalike()) and not is_causative(Lookalike())


def _same_declared_state(a, b):
    # a held dlPFC selection is working state of the last attempt: the file keeps it, a
    # loaded learner starts without one (as on main)
    held = ("dlpfc.held", "dlpfc.held.")
    wa = {p: e for p, e in state.walk(a).entries.items() if not p.startswith(held)}
    wb = {p: e for p, e in state.walk(b).entries.items() if not p.startswith(held)}
    assert list(wa) == list(wb)
    for p, ea in wa.items():
        eb = wb[p]
        assert ea.kind == eb.kind, p
        if ea.kind == "array":
            assert ea.value.dtype == eb.value.dtype and np.array_equal(ea.value, eb.value, equal_nan=True), p
        elif ea.kind == "generator":
            assert ea.value.bit_generator.state == eb.value.bit_generator.state, p
        elif ea.kind in ("number", "record"):
            assert type(ea.value) is type(eb.value) and ea.value == eb.value, p
    return wa


def test_round_trip_of_each_stage_restores_the_declared_state(main_learner, tmp_path):
    from neurocausal.training import train_causative_stage

    cl = load_causative(MAIN_FILE)
    train_causative_stage(cl, attempts=5)       # two more attempts: the generators and maps move on
    path = save_agent(cl, tmp_path / "c.npz")
    b = load_causative(path)
    walked = _same_declared_state(cl, b)
    assert {"cmap.maps.squash.0.weights", "critic.bend.v", "aip.weights", "rng", "dlpfc.rng", "attempts"} <= set(walked)
    assert b.attempts == cl.attempts == 5 and b.history == cl.history and b.log == cl.log
    _same_declared_state(cl.grasp, load_learner(path))
    _same_declared_state(cl.grasp.agent.brain, load_agent(path).brain)
    a, b_agent = cl.agent, load_agent(path)
    assert [(e.score, e.context) for e in a.memory] == [(e.score, e.context) for e in b_agent.memory]
    assert all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(a.reaches, b_agent.reaches))
    assert (b_agent.attempts, b_agent.touch_events, b_agent.stages) == (a.attempts, a.touch_events, ["touch", "grasp", "causative"])


sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _agentfiles import rewrite as _rewrite  # noqa: E402  (shared with the other agent-file tests)


def _drop_array(name):
    def edit(meta, arrays):
        arrays.pop(name)
        meta["arrays"].pop(name)
    return edit


@pytest.mark.parametrize("edit, message", [
    (_drop_array("causative.aip.weights"), r"lacks \['aip.weights'\]"),
    (_drop_array("causative.critic.squash.v"), r"lacks \['critic.squash.v'\]"),
    (lambda m, a: m["causative"]["counters"].pop("aip.n_updates"), r"lacks \['aip.n_updates'\]"),
    (lambda m, a: m["causative"]["generators"].pop("dlpfc.rng"), r"lacks \['dlpfc.rng'\]"),
    (lambda m, a: m["grasp"]["state"].pop("stable_grasps"), "grasp section lacks 'stable_grasps'"),
    (lambda m, a: m["grasp"].pop("rng_state"), "grasp section lacks 'rng_state'"),
    (_drop_array("grasp.critic.v"), "'grasp.critic.v' is missing"),
    (_drop_array("vta.v"), "'vta.v' is missing"),
    (_drop_array("f5.maps.1"), "'f5.maps.1' is missing"),
])
def test_a_file_lacking_a_declared_entry_is_refused(edit, message, tmp_path):
    p = _rewrite(MAIN_FILE, tmp_path / "x.npz", edit)
    with pytest.raises(FileFormatError, match=message):
        load_causative(p)


@pytest.mark.parametrize("edit, message", [
    (lambda m, a: m["causative"]["counters"].update({"aip.n_spares": 3}), "counter 'aip.n_spares' = 3 has no place"),
    (lambda m, a: m["causative"]["counters"].update({"attempts": "many"}), "counter 'attempts' = 'many' has no place"),
    (lambda m, a: m["causative"]["generators"].update({"aip.rng": m["rng_state"]}), "generator 'aip.rng'"),
    (lambda m, a: m["grasp"]["state"].update({"patience": 1}), "grasp state 'patience' has no place"),
    (lambda m, a: a.update({"causative.aip.weights": a["causative.aip.weights"][:, :-1]}), "no matching place"),
])
def test_a_file_with_an_undeclared_entry_is_refused(edit, message, tmp_path):
    p = _rewrite(MAIN_FILE, tmp_path / "x.npz", edit)
    with pytest.raises(FileFormatError, match=message):
        load_causative(p)


def test_restore_refuses_before_writing_anything(main_learner, tmp_path):
    target = load_causative(MAIN_FILE)
    target.agent.brain.vta.v[:] = 0.5
    before = state.walk(target.agent.brain).entries["vta.v"].value.copy()
    p = _rewrite(MAIN_FILE, tmp_path / "x.npz", lambda m, a: m["causative"]["counters"].pop("attempts"))
    with pytest.raises(FileFormatError, match="lacks"):
        restore_causative(target, p)
    assert np.array_equal(target.agent.brain.vta.v, before)     # the agent section was not written either


def test_a_file_from_main_loads_and_saves_back_the_same(main_learner, tmp_path):
    """tests/data/main_causative.npz was written by main at 5524958 (before the declarations,
    `tests/data/make_main_fixtures.py`): it loads at every stage, and saving what it loads
    gives the same arrays and metadata (but the time, versions, the dlPFC selection that
    was held when it was saved, and the retired ``grasp._felt``, the last touch's position:
    working state a loaded learner does not have)."""
    cl = main_learner
    assert cl.attempts == 3 and len(cl.log) > 0 and cl.grasp.attempts == 3 and cl.agent.touch_events == 1
    assert load_learner(MAIN_FILE).attempts == 3 and load_agent(MAIN_FILE).touch_events == 1
    m0, a0 = read_agent_file(MAIN_FILE)
    m1, a1 = read_agent_file(save_agent(cl, tmp_path / "again.npz"))
    held = [k for k in a0 if k.startswith("causative.dlpfc.held.")] + [k for k in a0 if k == "grasp.state._felt"]
    m0["grasp"]["array_state"] = [n for n in m0["grasp"]["array_state"] if n != "_felt"]
    for m in (m0, m1):
        m.pop("saved_at"), m.pop("versions")
    for k in held:
        m0["arrays"].pop(k)
    # issue 17: the given link lengths and object size are retired (dropped on load), the
    # learned body schema and grip are new (fresh in a file that predates them)
    for sec, keys in (("f5_params", ("upper_length", "fore_length")), ("causative.map_params", ("upper_length", "fore_length")),
                      ("grasp.params", ("grasp_offset",))):
        d = m0
        for part in sec.split("."):
            d = d[part]
        for k in keys:
            d.pop(k)
    new = ["body_schema.gram", "body_schema.moment", "grasp.state.grip"]
    m1["brain_config"].pop("body_schema"), m1["training"].pop("watch_hand"), m1["training"].pop("babble")
    assert m1["training"].pop("max_displacement") is None   # the knock check: off for a file that predates it
    m1["brain_config"]["reach"].pop("learning_rule"), m1["brain_config"]["reach"].pop("rstdp")   # issue 19
    m1["f5_params"].pop("learning_rule"), m1["f5_params"].pop("rstdp")   # issue 19, stage 2
    m1["grasp"]["state"].pop("grip_n")
    assert m1.pop("world_config") is None         # issue 18: the world record (None: the default world)
    # issue 18: cIPS's dispersion axis; a file from before it has the three-axis code
    assert m1["causative"]["params"].pop("shape_dispersion") is False and cl.aip.cips.n == 16 * 36 * 9
    # issue 18: mPFC's critic over the goal context only (the option to add the axis units is off)
    assert m1["causative"]["params"].pop("critic_sees_shape") is False and cl.critic["squash"].v.shape == (1024,)
    # F1's straight hand line between setpoints; a file from before it jumps them (0)
    assert m1["causative"]["params"].pop("hand_speed") == 0.0 and cl.params.hand_speed == 0.0
    # issue 18: the causative map's cIPS axis units; a file from before them has none
    assert m1["causative"]["map_params"].pop("axis_units") == 0
    m1["causative"]["map_params"].pop("axis_kappa")
    assert m1["causative"]["map_params"].pop("axis_direction") is False
    assert m1["causative"]["map_params"].pop("axis_gain") == 1.0   # meaningless without axis units
    assert m1["causative"]["map_params"].pop("axis_place") == [0, 0]
    assert m1["causative"]["map_params"].pop("axis_across") is False   # issue 18: the stop's side ring
    assert m1["causative"]["map_params"].pop("learning_rule") == "rate-outstar"   # issue 19, stage 3
    m1["causative"]["map_params"].pop("rstdp"), m1["causative"]["map_params"].pop("reward_delay")
    m1["grasp"]["array_state"] = [n for n in m1["grasp"]["array_state"] if n != "grip"]
    for k in new:
        m1["arrays"].pop(k)
    # issue 18: the spatial attention field's parameters are new (defaults in an older file)
    for k in ("attention_width", "n_sites", "site_radius", "effect_floor", "grasp_floor"):
        m1["causative"]["recognition_params"].pop(k)
    assert json.dumps(m0) == json.dumps(m1)                    # same content, same order
    assert [k for k in a0 if k not in held] == [k for k in a1 if k not in new]
    for k in a1:
        if k not in ("meta", "checksum", *new):
            assert a0[k].dtype == a1[k].dtype and np.array_equal(a0[k], a1[k], equal_nan=True), k


@pytest.mark.slow
def test_realisation_run_counters_follow_the_backend(tmp_path):
    """A spiking learner's run counters (its brian2 seed streams) come back on spiking, and
    are ignored by a rate load, which has no spiking realisation to give them to."""
    cl = load_causative(MAIN_FILE, backend="spiking", codegen="numpy")
    for r in cl.cmap.realisation.values():
        r.n_runs = 7
    p = save_agent(cl, tmp_path / "spiking.npz")
    assert "cmap.realisation.F5c_squash_0.n_runs" in read_agent_file(p)[0]["causative"]["counters"]
    again = load_causative(p, backend="spiking", codegen="numpy")
    assert all(r.n_runs == 7 for r in again.cmap.realisation.values())
    rate = load_causative(p, backend="rate")
    assert rate.cmap.backend == "rate" and rate.attempts == cl.attempts
