"""Stage 3: the causative map, causative learning from recognised effects, the attention gate,
the LF of causative episodes, World.poke and a quick run of the study (thesis ch. 5, §7.3)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from neurocausal.causative import CausativeLearner, CausativeParams, _reset, evaluate_causative, train_causative
from neurocausal.circuits.motor import MotorCortex, MotorParams, hand_line
from neurocausal.circuits.premotor import CausativeMap, CausativeMapParams
from neurocausal.errors import ParameterError
from neurocausal.grasp import GraspLearner
from neurocausal.seeding import SeedTree
from neurocausal.syntax import logical_form
from neurocausal.training import make_touch_agent, train_touch

LIMITS = np.array([[-2.2, 2.0], [-2.6, 2.6]])


def _body():
    from _body import trained_schema

    return trained_schema(LIMITS)


def test_causative_map_learns_waypoints_and_frame():
    m = CausativeMap(LIMITS, body=_body())
    ctx = np.array([0.3, 1.2])
    assert m.propose(ctx, "squash").silent          # nothing learned yet
    w = np.array([[0.2, 0.8], [0.1, -0.6]])
    for _ in range(3):
        m.learn(ctx, "squash", w, 1.0)
    got = m.propose(ctx, "squash").waypoints
    # WTA-local readout of a 40-neuron code over [-1, 1]: within a tenth of the spacing
    np.testing.assert_allclose(got, w, atol=0.02)
    assert m.propose(ctx, "bend").silent             # one block of stages per action
    # object-centred frame: the waypoint is h(goal) + scale * c, reached through the learned
    # body schema (a goal with the hand 0.38 m from the shoulder: both points within reach)
    g = np.array([-0.3, 1.6])
    w2 = np.array([[0.2, 0.5], [0.1, -0.5]])
    for d, p in zip(m.deltas(g, w2), m.points(g, w2)):
        assert np.linalg.norm(m.forward(g + d) - p) < m.body.params.tolerance
    with pytest.raises(ParameterError, match="CausativeMap.body"):
        CausativeMap(LIMITS).deltas(g, w2)
    with pytest.raises(ParameterError):
        m.propose(ctx, "throw")
    with pytest.raises(ParameterError):
        CausativeMapParams(scale=-1.0)
    with pytest.raises(ParameterError):
        CausativeMapParams(posture="yes")


def test_causative_map_learns_the_posture_of_a_plan():
    """The first stage stores the arm branch of the plan that caused the effect; the
    waypoints are conditioned on it, and run through the body schema on that branch."""
    m = CausativeMap(LIMITS, body=_body())
    up, down = np.array([[0.0, 0.6], [0.0, -0.6]]), np.array([[-0.5, -0.2], [0.4, 0.3]])
    ctx_a, ctx_b = np.array([0.3, 1.2]), np.array([-0.6, 1.6])
    for _ in range(3):
        m.learn(ctx_a, "squash", up, 1.0, posture=-0.6)      # elbow up here
        m.learn(ctx_b, "squash", down, 1.0)                  # the goal's own branch
    pa, pb = m.propose(ctx_a, "squash"), m.propose(ctx_b, "squash")
    assert pa.posture == pytest.approx(-0.6, abs=0.02) and pb.posture == pytest.approx(0.5, abs=0.02)
    np.testing.assert_allclose(pa.waypoints, up, atol=0.02)
    np.testing.assert_allclose(pb.waypoints, down, atol=0.02)
    # elbow up: the same hand positions, reached with the elbow angle of the other sign
    g = np.array([-0.3, 1.6])
    home = m.branch_goal(g, -0.6)
    assert home[1] < 0 and np.linalg.norm(m.forward(home) - m.forward(g)) < m.body.params.tolerance
    np.testing.assert_allclose(m.branch_goal(g, 0.3), g)
    for d, p in zip(m.deltas(g, up * 0.5, -0.6), m.points(g, up * 0.5)):
        assert (home + d)[1] < 0
        assert np.linalg.norm(m.forward(home + d) - p) < m.body.params.tolerance
    # without the posture stage: four stages, every plan on the goal's branch
    m4 = CausativeMap(LIMITS, CausativeMapParams(posture=False))
    assert len(m4.maps["squash"]) == 4 and len(m.maps["squash"]) == 5
    m4.learn(ctx_a, "squash", up, 1.0, posture=-0.6)
    assert np.isnan(m4.propose(ctx_a, "squash").posture)


def test_posture_change_folds_the_arm_first():
    """F1's posture route (a generic synergy of the current posture, the target posture and
    the joint limits): none on one branch; to the other, fold toward the elbow's stop on the
    current branch, rotate the shoulder folded to the target's, unfold onto the target."""
    from neurocausal.circuits.motor import posture_route

    assert posture_route([-1.4, 2.4], [0.2, 1.0], LIMITS) == []
    for a, b in (([-1.4, 2.4], [0.2, -1.0]), ([-1.4, 2.4], [0.9, -1.7]), ([0.3, -1.2], [-0.5, 1.5])):
        route = posture_route(a, b, LIMITS)
        vias = [v for v, _ in route]
        assert [np.sign(v[1]) for v in vias] == [np.sign(a[1])] * 2 + [np.sign(b[1])]
        np.testing.assert_allclose(vias[-1], b)                     # ends on the target, its branch
        assert vias[0][0] == a[0] and vias[1][0] == b[0]            # the shoulder moves only folded
        assert abs(vias[0][1]) > 2.0 and vias[0][1] == vias[1][1]   # folded near the elbow's stop
        assert all(np.all(v >= LIMITS[:, 0]) and np.all(v <= LIMITS[:, 1]) for v in vias)
        assert all(t > 0 for _, t in route)
    # no fixed posture: other targets, other routes; other limits, another fold
    r1, r2 = posture_route([-1.4, 2.4], [0.2, -1.0], LIMITS), posture_route([-1.4, 2.4], [0.8, -0.6], LIMITS)
    assert not np.allclose(r1[1][0], r2[1][0]) and not np.allclose(r1[2][0], r2[2][0])
    narrow = np.array([[-2.2, 2.0], [-2.0, 2.0]])
    r3 = posture_route([-1.4, 1.9], [0.2, -1.0], narrow)
    assert abs(r3[0][0][1]) < abs(r1[0][0][1]) and abs(r3[0][0][1]) <= 2.0
    # a longer swing ramps for longer (a saturated swing overshoots)
    assert r2[1][1] > r1[1][1]
    with pytest.raises(ParameterError):
        posture_route([0.0, np.nan], [0.0, 1.0], LIMITS)
    with pytest.raises(ParameterError):
        posture_route([0.0, 1.0], [0.0, -1.0], None)
    with pytest.raises(ParameterError):
        posture_route([0.0, 1.0], [0.0, -1.0], [[-2.2, 2.0], [0.1, 2.6]])   # one branch only


def test_hand_line_moves_the_hand_on_a_straight_line():
    """F1's virtual trajectory between two setpoints: the hand (true two-link kinematics, the
    eye's frame) stays within 0.002 retinal units (1 mm) of the straight line, where joint-space
    interpolation bows 0.026-0.15 away; one posture per control step at the asked speed, on
    the target's arm branch, ending at the target."""
    from _body import trained_schema, two_link_retina

    body = trained_schema(LIMITS)
    for a, b in (([1.19, -1.79], [0.47, -0.51]), ([0.3, 1.2], [-0.2, 0.5]), ([1.0, -1.5], [1.4, -0.4])):
        a, b = np.array(a), np.array(b)
        path = hand_line(body, a, b, 1.0, 0.01, LIMITS)
        h0, h1 = two_link_retina(a)[0], two_link_retina(b)[0]
        across = np.array([h0[1] - h1[1], h1[0] - h0[0]]) / np.linalg.norm(h1 - h0)
        assert abs(len(path) - np.linalg.norm(h1 - h0) / 0.01) <= 3           # speed x dt per step
        assert np.allclose(path[-1], b) and np.all(np.sign(path[:, 1]) == np.sign(b[1]))
        assert np.abs((two_link_retina(path) - h0) @ across).max() < 0.002
        joint = a + (b - a) * np.linspace(0.0, 1.0, 50)[:, None]
        assert np.abs((two_link_retina(joint) - h0) @ across).max() > 0.02
        assert np.abs(np.diff(np.vstack([a, path]), axis=0)).max() < 0.1       # no jump on the way
    with pytest.raises(ParameterError, match="hand_line.speed"):
        hand_line(body, [0.0, 1.0], [0.2, 1.0], 0.0, 0.01)
    with pytest.raises(ParameterError, match="hand_line.q"):
        hand_line(body, [0.0, np.nan], [0.2, 1.0], 1.0, 0.01)


def test_causative_movement_ramps_between_setpoints_with_a_path():
    """With ``path`` F1 goes from a removed waypoint back to the goal by the path's postures
    (each control step a small change); without it the setpoint jumps (the thesis's F1)."""
    from _body import trained_schema

    from neurocausal.movement import CausativeMovement
    from neurocausal.worlds import World

    world = World(objects=("squashable",))
    body = trained_schema(world.geometry.limits)
    steps = {}
    for name, path in (("jump", None),
                       ("line", lambda a, b, dt: hand_line(body, a, b, 1.0, dt, world.geometry.limits))):
        world.reset(seed=2)
        home = world.joint_angles().copy()
        f1 = MotorCortex(MotorParams())
        sp = f1.start(home, [np.array([0.3, -0.4])])
        goals = []
        mv = CausativeMovement(f1, sp, "squashable", lambda q, s: 0.0, 0.8, 1.2, 0.2,   # reached at once
                               joint_limits=world.geometry.limits, path=path)
        mv.run(world, lambda w, k: goals.append(w.goal.copy()))
        assert np.allclose(goals[-1], home)
        steps[name] = np.abs(np.diff(np.array(goals), axis=0)).max()
    assert steps["jump"] >= 0.4 - 1e-9 and steps["line"] < 0.1


def _still_movement(world, recognised, timeout=2.0):
    """A causative movement that holds the arm where it is (no posture change, no waypoints)."""
    from neurocausal.movement import CausativeMovement

    f1 = MotorCortex(MotorParams())
    sp = f1.start(world.joint_angles(), [])
    return CausativeMovement(f1, sp, "squashable", lambda q, s: 1.0, timeout, 1.2, 0.2, recognised=recognised,
                             joint_limits=world.geometry.limits)


def test_causative_movement_ends_on_the_recognition_pathway():
    """A causative movement ends ``after_effect`` s after the learner's recognition pathway
    reports an effect on the attended object (after its latency), not on the world's event
    list: without a report it runs to its timeout; the pathway runs only when reports came."""
    from neurocausal.worlds import World

    world = World(objects=("squashable", "lever"))
    agent = make_touch_agent(0, "rate", "numpy", joint_limits=world.geometry.limits)
    poke = {n: (lambda w, k, n=n: w.poke(n) if k == 3 else None) for n in ("squashable", "lever")}
    # recognition that never reports: the effect happens, the movement goes on to the timeout
    asked = []
    world.reset(seed=2)
    r = _still_movement(world, lambda senses: asked.append(senses.n_events()) or None).run(world, poke["squashable"])
    assert any(e["kind"] == "squash" for e in r.events) and r.t_end >= 2.0 - 1e-9
    assert 0 < len(asked) == len(set(asked)) < 20                 # asked only when reports came
    world.reset(seed=2)
    assert _still_movement(world, None).run(world, poke["squashable"]).t_end >= 2.0 - 1e-9
    # the learner's own pathway: stops after its report, which comes after the event; a
    # same-kind twin elsewhere is kept out by where it is (attention at the agent's percept)
    twin = World(objects=("squashable", "squashable"))
    poke["squashable_2"] = lambda w, k: w.poke("squashable_2") if k == 3 else None
    for gate in (True, False):
        L = CausativeLearner(GraspLearner(agent), ("squashable", "lever"), CausativeParams(gate=gate))
        for w, target_poked in ((world, "squashable"), (world, "lever"), (twin, "squashable_2")):
            w.reset(seed=2)
            n_obs = L.recognition.n_observations
            here = w.percept("squashable").centroid
            r = _still_movement(w, L._effect_watch(here, "squashable")).run(w, poke[target_poked])
            assert L.recognition.n_observations == n_obs          # a look, not the attempt's observation
            t_event = next(e["time"] for e in r.events if e["kind"] in ("squash", "bend"))
            t_rec = r.phase["effect_recognised_at"]
            if target_poked != "squashable" and gate:             # elsewhere: the gate keeps it out
                assert t_rec is None and r.t_end >= 2.0 - 1e-9
            else:
                assert t_event < t_rec < t_event + 0.3
                assert t_rec + 0.2 - 1e-9 <= r.t_end < t_rec + 0.2 + 0.03


def test_waypoints_removed_in_order_when_reached():
    """§7.3.1: F1 applies waypoint 1, removes it when the hand reaches it, then waypoint 2."""
    m = CausativeMap(LIMITS, body=_body())
    goal = np.array([0.3, 1.2])
    deltas = m.deltas(goal, np.array([[0.0, 0.9], [0.0, -0.9]]))
    f1 = MotorCortex(MotorParams(removal_distance=m.params.reach_distance))
    sp = f1.start(goal, deltas)
    np.testing.assert_allclose(sp, goal + deltas[0])
    q_far = goal + deltas[1]                       # the hand elsewhere: nothing removed
    assert not f1.update(m.distance(q_far, f1.setpoint()))
    assert f1.update(m.distance(goal + deltas[0], f1.setpoint()))   # reached waypoint 1
    np.testing.assert_allclose(f1.setpoint(), goal + deltas[1])
    assert f1.update(m.distance(goal + deltas[1], f1.setpoint()))   # reached waypoint 2
    np.testing.assert_allclose(f1.setpoint(), goal)                 # back to the reach goal


def test_world_poke_is_an_external_cause():
    from neurocausal.worlds import World

    w = World(objects=("squashable", "lever"))
    w.reset(seed=1)
    w.poke("squashable")
    w.poke("lever", direction=1.0)
    w.run(0.6)
    kinds = {(e.object, e.kind) for e in w.events}
    assert ("squashable", "squash") in kinds and ("lever", "bend") in kinds
    w.reset(seed=1)
    w.poke("lever", impulse=0.05)                  # too weak to bend it
    w.run(0.6)
    assert not w.events_of("bend")
    tw = World(objects=("tube",))
    with pytest.raises(ParameterError):
        tw.poke("tube")


@pytest.fixture(scope="module")
def trained():
    """A quick stage 1-3 run on the rate twin (about 30 s on a free core)."""
    from neurocausal.worlds import World

    agent = make_touch_agent(3, "rate")
    train_touch(agent, touch_events=120)
    gl = GraspLearner(agent)
    worlds = {k: World(objects=(k,)) for k in ("squashable", "lever")}
    seeds = SeedTree(3)
    rng = seeds.rng("test")
    tests = {k: [worlds[k].sample_placement(rng, "restricted", k) for _ in range(20)] for k in worlds}
    chance = CausativeLearner(gl, ("squashable", "lever"))
    # chance: the untrained agent's random two-waypoint plans from the same goals
    hits = {k: 0 for k in worlds}
    for k, pls in tests.items():
        for i, pl in enumerate(pls):
            _reset(worlds[k], k, 10_000 + i, "full", placement=pl)
            ep = chance.attempt(worlds[k], k, learn=False, explore=True, plan={"squashable": "squash", "lever": "bend"}[k])
            hits[k] += ep.success
    learner = CausativeLearner(gl, ("squashable", "lever"))
    train_causative(learner, worlds, seeds.child("train"), 750, "restricted")
    res = evaluate_causative(learner, worlds, tests, 10_000, forced=True)
    return {"learner": learner, "worlds": worlds, "tests": tests, "res": res,
            "chance": {k: v / len(tests[k]) for k, v in hits.items()}}


def test_squash_and_bend_learned_above_chance(trained):
    """Chance = random plans (posture and two waypoints) from the same goals (measured here,
    20 placements each; 0.6-0.75 for squash, half the random postures being elbow-up, and
    0.35-0.55 for bend over seeds 3-5). The learned plans must beat it by 0.2, or reach 0.95
    where chance leaves less room (measured on this seed, 750 attempts: 1.0 and 1.0 against
    0.75 and 0.55; see the assertion message)."""
    res, chance = trained["res"], trained["chance"]
    rate = {k: float(np.mean([r["success"] for r in v])) for k, v in res.items()}
    msg = f"learned {rate} vs chance {chance}"
    assert rate["squashable"] >= min(chance["squashable"] + 0.2, 0.95), msg
    assert rate["lever"] >= min(chance["lever"] + 0.2, 0.95), msg
    # every plan stored came from an effect on the attended object
    assert trained["learner"].log and all(e["attended"] for e in trained["learner"].log)


def test_causative_episode_reads_as_lf(trained):
    learner, worlds, tests = trained["learner"], trained["worlds"], trained["tests"]
    want = {"squashable": "the agent squashed the squashable", "lever": "the agent bent the lever"}
    for kind in ("squashable", "lever"):
        seen = False
        for i, pl in enumerate(tests[kind]):
            _reset(worlds[kind], kind, 10_000 + i, "full", placement=pl)
            ep = learner.attempt(worlds[kind], kind, learn=False, explore=False,
                                 plan={"squashable": "squash", "lever": "bend"}[kind])
            names = [p.name for p in ep.timeline]
            assert names[:3] == ["attend_self", "attend_object", "select_plan"]
            if ep.success:
                assert logical_form(ep).sentence == want[kind]
                assert any(p.name == "recognise" and p.area == "PF" for p in ep.timeline)
                seen = True
                break
        assert seen, f"no successful {kind} test episode to read"


def test_unattended_event_gives_no_dopamine():
    """The attention gate (§5.1.2): an effect the environment causes on another object, of
    another kind or of the same kind, is recognised by STS but passes PF only when the gate
    is off or its gain opened (issue 18: the gate is the gain, not a name)."""
    from neurocausal.circuits.recognition import RecognitionParams
    from neurocausal.worlds import World

    from _body import give_body

    agent = give_body(make_touch_agent(0, "rate"))
    gl = GraspLearner(agent)
    for objects, other in ((("squashable", "lever"), "lever"), (("squashable", "squashable"), "squashable_2")):
        world = World(objects=objects)
        poke = lambda w, k: w.poke(other) if k == 1 else None  # noqa: E731
        out = {}
        for gate, gu in ((True, 0.0), (True, 0.25), (True, 1.0), (False, 0.0)):
            # an untrained reach map is silent, so build one goal for it: the learner acts anyway
            L = CausativeLearner(gl, world.names, CausativeParams(gate=gate, timeout=0.6),
                                 recognition_params=RecognitionParams(unattended_gain=gu))
            agent.brain.f2f4.map.weights[...] = 0.5
            world.reset(seed=2)
            ep = L.attempt(world, "squashable", plan="squash", external=poke)
            assert any(e["object"] == other and e["kind"] in ("bend", "squash") for e in ep.events)
            out[(gate, gu)] = (ep.dopamine, list(L.log))
        for key in ((True, 0.0), (True, 0.25)):
            assert out[key][0] == 0.0 and not out[key][1], (objects, key)
        for key in ((True, 1.0), (False, 0.0)):
            assert out[key][0] > 0.0 and out[key][1] and not out[key][1][0]["attended"], (objects, key)
            assert out[key][1][0]["object"] == other
    # the same effect on the attended object passes the gate
    world = World(objects=("squashable", "lever"))
    L = CausativeLearner(gl, ("squashable", "lever"), CausativeParams(gate=True, timeout=0.6))
    world.reset(seed=2)
    ep = L.attempt(world, "squashable", plan="squash", external=lambda w, k: w.poke("squashable") if k == 1 else None)
    assert ep.dopamine > 0.0 and L.log and L.log[0]["attended"] and L.log[0]["effect"] == "squash"


def test_study_quick(tmp_path):
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "studies" / "causative_actions.py"
    spec = importlib.util.spec_from_file_location("causative_actions", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--quick", "--backend", "rate", "--seeds", "1", "--jobs", "1", "--out", str(tmp_path)]) == 0
    rec = json.loads((tmp_path / "causative_actions" / "causative_actions.json").read_text())
    for reg in ("restricted", "full"):
        for k in ("grasp", "squash", "bend", "choice_accuracy"):
            assert 0.0 <= rec["measured"][reg][k] <= 1.0
    for k in ("thesis", "measured", "config", "seeds", "versions", "elapsed_s"):
        assert k in rec
    assert (tmp_path / "causative_actions" / "table5_1.png").exists()
    # issue 17: baselines on the same placements, for both regions; the seed set named
    for reg in ("restricted", "full"):
        for key in ("baselines", "baselines_fixed"):     # issue 18: "baselines" on the varied objects
            b = rec["measured"][key][reg]
            assert {"random_plan", "constant_plan", "touch_only", "untrained", "constant_mode_0", "constant_mode_1",
                    "constant_plan_best"} <= set(b)
            assert all(0.0 <= b[k][a] <= 1.0 for k in b for a in ("grasp", "squash", "bend") if k != "stats")
            # the best constant is at least the mean of the learned plans and each of its modes
            assert all(b["constant_plan_best"][a] >= max(b[k][a] for k in ("constant_plan", "constant_mode_0",
                                                                         "constant_mode_1")) - 1e-9
                       for a in ("grasp", "squash", "bend"))
    v = rec["measured"]["varied"]
    assert all(0.0 <= v[a] <= 1.0 and 0.0 <= v["full"][a] <= 1.0 for a in ("grasp", "squash", "bend"))
    tilts = [o["tilt"] for o in rec["per_seed"][0]["varied"]["objects"]["restricted"]["squashable"]]
    assert max(abs(t) for t in tilts) <= 0.7 + 1e-9 and len(set(tilts)) == len(tilts)
    assert rec["seed_set"] == "development" and rec["placement_streams"]["test"]
    # issue 17 item 4: the branch-change synergy's ablation beside the learned result
    nb = rec["measured"]["ablations"]["no_branch_change"]
    for k in ("learned", "without_synergy"):
        assert all(0.0 <= nb[k][a] <= 1.0 for a in ("grasp", "squash", "bend")) and nb[k]["stats"]["squash"]
    # issue 18: the unattended-gain sweep with a same-kind distractor, beside the gate on/off result
    att = rec["measured"]["attention"]
    assert [d["unattended_gain"] for d in att["gain_sweep"]] == [0.0, 0.25, 0.5, 1.0]
    for d in att["gain_sweep"]:
        assert 0.0 <= d["effects"] <= 1.0 and d["stats"]["squash"]["trials"] == 3
    assert att["same_kind"]["gate_on"] == att["gain_sweep"][0] and isinstance(att["monotone"], bool)
    assert {"gate_on", "gate_off"} <= set(rec["measured"]["ablation"])


def test_imposed_plans_run_as_given():
    """The baselines' imposed plans: given waypoints and posture are what F1 runs; "random"
    draws them; a grasp plan takes F5's perturbation as given (plan options of the trial)."""
    from neurocausal.worlds import World

    world = World(objects=("squashable",))
    agent = make_touch_agent(0, "rate", "numpy", joint_limits=world.geometry.limits)
    train_touch(agent, touch_events=5, world=World(objects=("tube",)))
    L = CausativeLearner(GraspLearner(agent), ("squashable",))
    w = np.array([[0.1, 0.5], [0.0, -0.4]])
    world.reset(seed=3)
    ep = L.attempt(world, "squashable", plan="squash", learn=False, explore=False, waypoints=w, posture=-0.5)
    assert np.allclose([q["components"] for q in ep.perturbations], w) and ep.perturbations[0]["posture"] == -0.5
    assert [ph.detail.get("source") for ph in ep.timeline if ph.name == "plan_causative"] == ["given"]
    with pytest.raises(ParameterError):
        world.reset(seed=3)
        L.attempt(world, "squashable", plan="squash", learn=False, explore=False, waypoints="constant")


def test_aip_reads_the_dispersion_axis_unless_told_not_to():
    """Issue 18: cIPS's fourth axis (the shape's dispersion) by default; the three-axis code
    for ``shape_dispersion=False`` (files saved before the axis) and a bad flag refused."""
    from neurocausal.circuits.parietal import CIPS_WITHOUT_DISPERSION, CIPS

    agent = make_touch_agent(0, "rate")
    on = CausativeLearner(GraspLearner(agent), ("tube",), CausativeParams())
    off = CausativeLearner(GraspLearner(agent), ("tube",), CausativeParams(shape_dispersion=False))
    assert on.aip.cips.n == CIPS().n == 8 * CIPS(CIPS_WITHOUT_DISPERSION).n == 8 * off.aip.cips.n
    with pytest.raises(ParameterError, match="shape_dispersion"):
        CausativeParams(shape_dispersion=1)


def test_critic_sees_the_axis_when_asked():
    """``critic_sees_shape``: mPFC's expectation over the goal context and the cIPS axis
    units, so that after a rewarded bend it expects more of a lever with that axis than of
    one turned the other way at the same place; refused for a map without axis units."""
    from neurocausal.worlds import World

    agent = make_touch_agent(0, "rate")
    L = CausativeLearner(GraspLearner(agent), ("lever",), CausativeParams(critic_sees_shape=True))
    goal_only = CausativeLearner(GraspLearner(agent), ("lever",), CausativeParams())
    n_goal = L.cmap.goal_code.n
    assert L.critic["bend"].v.shape == (n_goal + L.cmap.axis.n,) and goal_only.critic["bend"].v.shape == (n_goal,)
    ctx = L.cmap.context_input(np.array([0.3, 1.2]))
    up, down = ({"elongation": 0.8, "orientation": a, "skew": 0.5} for a in (0.7, -0.7))   # levers at +-40 deg
    a_up, a_down = (np.concatenate([ctx, L.cmap.axis.encode(f)]) for f in (up, down))
    for _ in range(5):
        L.critic["bend"].respond(1.0, a_up)
    assert L.critic["bend"].expectation(a_up) > L.critic["bend"].expectation(a_down) + 0.05   # measured 0.41 vs 0.31
    with pytest.raises(ParameterError, match="critic_sees_shape"):
        CausativeLearner(GraspLearner(agent), ("lever",), CausativeParams(critic_sees_shape=True),
                         map_params=CausativeMapParams(axis_units=0))
    world = World(objects=("lever",))   # an attempt plans and learns with that context
    world.reset(seed=3)
    L.attempt(world, "lever", plan="bend")
    assert L.attempts == 1 and np.isfinite(L.critic["bend"].v).all()
