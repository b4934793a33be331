"""End to end, stage 2 (thesis §4.3): F5 perturbations learn to grasp (rate realisation).

A stage-1 agent (60 touch events) then 800 random-regime grasp attempts, tested on 20 random
placements against the untrained F5 and the touch-only reach (no perturbation) of the same
stage-1 agent, on the same placements and world seeds.
"""
import sys
import pathlib

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "studies"))

from neurocausal import ParameterError  # noqa: E402
from neurocausal.grasp import GraspLearner, GraspParams, evaluate, train_random  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402


@pytest.fixture(scope="module")
def trained():
    import reach_to_grasp as rg
    import reach_to_touch as rt

    world = rt.make_world()
    stage1 = rg.train_stage1(world, 0, 60)
    learner = GraspLearner(rg._clone(world, stage1, 0), rg.GRASP_PARAMS, f5_params=rg.F5_PARAMS)
    untrained = GraspLearner(rg._clone(world, stage1, 0), rg.GRASP_PARAMS, f5_params=rg.F5_PARAMS)
    w0 = learner.f5.maps[0].weights.copy()
    train_random(learner, world, SeedTree(0).child("train"), 800)
    rng = np.random.default_rng(11)
    P = [world.sample_placement(rng, "full", "tube") for _ in range(20)]
    rates = {k: np.mean([t["success"] for t in evaluate(L, world, P, 500, perturb=m)])
             for k, L, m in (("trained", learner, "map"), ("untrained", untrained, "map"),
                             ("touch_only", learner, "none"))}
    return learner, rates, w0


def test_grasp_learning_beats_touch_only(trained):
    learner, rates, w0 = trained
    # Measured (seed 0, 800 attempts): trained 75 %, touch-only reach of the same agent 20 %
    # (the study's 200 touches and 1500 attempts reach 84-91 % on the rate twin). 20 trials
    # have a binomial sd of ~10 % per rate, ~14 % for the difference: require 25 points
    # above (the measured 55-point gap is 2 sd clear of that).
    assert rates["trained"] >= rates["touch_only"] + 0.25, rates
    assert not np.array_equal(learner.f5.maps[0].weights, w0)   # learning changed F5
    assert learner.stable_grasps > 0 and len(learner.log) > 0  # (evaluate counts grasps too)


def test_grasp_learning_beats_the_untrained_map(trained):
    _, rates, _ = trained
    # Measured (seed 0, 800 attempts): trained 75 %, untrained F5 20 %. The untrained F5 is
    # silent, so it reaches like the touch-only agent. Same margin.
    assert rates["trained"] >= rates["untrained"] + 0.25, rates


def test_unstable_grasps_stop_teaching_as_the_critic_learns(trained):
    learner, _, _ = trained
    # the critic's expectation at a well-trained goal exceeds an unstable grasp's 0.5
    stable = [e for e in learner.log if e["outcome"] == "STABLE_GRASP"]
    v = max(learner.expectation(np.array(e["goal"])) for e in stable)
    assert v > 0.5
    late_unstable = [e for e in learner.log[len(learner.log) // 2:] if e["outcome"] == "UNSTABLE_GRASP"]
    assert all(e["dopamine"] <= 0.5 for e in late_unstable)


def test_grasp_params_validated():
    with pytest.raises(ParameterError, match="removal_distance"):
        GraspParams(removal_distance=-1)
    with pytest.raises(ParameterError, match="p_random_min"):
        GraspParams(p_random_min=2.0)
    with pytest.raises(ParameterError, match="removal"):
        GraspParams(removal="elbow")
    with pytest.raises(ParameterError, match="refine_target"):
        GraspParams(refine_target="touch")
    with pytest.raises(ParameterError, match="component_bound"):
        GraspParams(component_bound="wrap")
    with pytest.raises(ParameterError, match="failure_dip"):
        GraspParams(failure_dip=-1.0)
    with pytest.raises(ParameterError, match="refine_gain"):
        GraspParams(refine_gain=1.5)
    with pytest.raises(TypeError):
        GraspParams(grasp_offset=0.025)   # retired: the object's size is not the agent's to know
    from neurocausal.circuits.motor import MotorParams

    with pytest.raises(ParameterError, match="MotorParams.removal"):
        MotorParams(removal="hand")


def test_exploration_noise_is_reflected_at_the_edge_of_the_code():
    # reflecting keeps every value in [-1, 1] and piles none onto the edge (clipping put
    # about half of the noise around a proposal at -0.97 exactly on -1)
    from neurocausal.grasp import _reflect

    assert np.allclose(_reflect(np.array([-1.2, 1.3, 0.5, -3.5, 1.0, -1.0])), [-0.8, 0.7, 0.5, 0.5, 1.0, -1.0])
    x = _reflect(-0.97 + 0.2 * np.random.default_rng(0).standard_normal(10_000))
    assert x.min() >= -1.0 and x.max() <= 1.0 and np.mean(x == -1.0) == 0.0


def test_a_failure_the_critic_did_not_expect_depresses_f5():
    # the dip -(V - r) of a failed grasp moves F5 away from the perturbation tried there
    import reach_to_touch as rt

    world = rt.make_world()
    from _body import give_body

    L = GraspLearner(give_body(rt.make_agent(world, 0, "rate", "numpy")), GraspParams(failure_dip=1.0))
    g, c = np.array([-0.6, 1.6]), np.array([-0.5, 0.3])
    L.f5.learn(g, c, 1.0)
    L.critic.v[...] = 0.8                       # the critic expects a stable-ish grasp here
    w = L.f5.maps[0].weights.copy()
    from neurocausal.episode import Episode

    ep = Episode("grasp", 0, "tube", "tube", (0.4, 0.0), plan="grasp", backend="rate")
    L._learn(world, ep, None, g, c, level=1)    # a touch (reward 0.25): dip -0.55
    k = L.f5.component_code.winner(L.f5.component_code.encode(c[0]))
    assert L.f5.maps[0].weights[k].sum() < w[k].sum()
    assert any(ph.area == "F5" and ph.detail["dopamine"] < 0 for ph in ep.timeline if ph.name == "learn")


def test_palm_refinement_puts_the_seen_object_at_the_learned_grip():
    # refine_target="palm": the grip (object relative to the palm, hand axes) is learned from
    # what the eye saw in stable grasps the palm felt; the taught posture puts the object, as
    # seen at the first touch, at that grip, through the body schema, on the goal's branch
    import reach_to_touch as rt
    from _body import give_body

    world = rt.make_world()
    L = GraspLearner(give_body(rt.make_agent(world, 0, "rate", "numpy")), GraspParams(refine_target="palm"))
    body = L.brain.body_schema
    goal = np.array([-1.0, 1.7])
    assert L._refine_posture(None, None, goal, {"touched_at": np.zeros(2)}) is None   # no grip learned yet
    q_hold = np.array([-0.9, 1.6])
    u = body.hand_axis(q_hold)
    seen = body.forward(q_hold) + 0.06 * u                     # the object 0.06 out along the forearm
    held = {"q": q_hold, "palm": True, "seen": seen, "hand": body.forward(q_hold), "touched_at": seen}
    L._learn_grip(dict(held, palm=False))                      # fingertips only: not a power grasp
    assert L.grip_n == 0
    L._learn_grip(held)
    assert L.grip_n == 1 and np.allclose(L.grip, [0.06, 0.0], atol=1e-6)
    target = body.forward(goal) + np.array([0.02, -0.03])
    q, v1 = L._refine_posture(None, None, goal, dict(held, touched_at=target))
    assert v1 is None and q[1] > 0
    assert np.linalg.norm(body.forward(q) + 0.06 * body.hand_axis(q) - target) < 2 * body.params.tolerance
    q, v1 = GraspLearner(give_body(rt.make_agent(world, 0, "rate", "numpy")),
                         GraspParams(refine_target="goal"))._refine_posture(None, None, goal, held)
    assert np.array_equal(q, goal) and v1 is None


def test_forced_components_and_the_via_point(trained):
    # attempt_grasp(components=...) applies exactly that perturbation (the diagnosis samples
    # them); F1 (via rule by default) has dropped it by the end of the approach.
    import reach_to_touch as rt

    learner, _, _ = trained
    world = rt.make_world()
    world.reset(seed=3, options={"placements": {"tube": (0.41, 0.03)}})
    ep = learner.attempt_grasp(world, "tube", learn=False, explore=False, components=(-0.6, 0.2))
    assert ep.perturbations[0]["components"] == [-0.6, 0.2]
    assert learner.brain.f1.params.removal == "via" and learner.brain.f1.active == 1


@pytest.mark.slow
def test_grasp_diagnosis_quick(tmp_path):
    import grasp_diagnosis as gd

    rec = gd.main(["--quick", "--out", str(tmp_path)])
    assert set(rec["measured"]) == {"object/reach", "object/grasp_posture", "via/reach", "via/grasp_posture"}
    assert (tmp_path / "grasp_diagnosis.json").exists() and (tmp_path / "scan_via_reach.png").exists()


@pytest.mark.slow
def test_learners_share_one_spiking_network_per_map():
    # Two learners, one compiled network per map structure; each run uses its own weights.
    import reach_to_touch as rt

    from neurocausal.grasp import SharedSpikingMap, share_spiking

    world = rt.make_world()
    from _body import give_body

    a = GraspLearner(give_body(rt.make_agent(world, 0, "rate", "numpy")))
    b = GraspLearner(give_body(rt.make_agent(world, 1, "rate", "numpy")))
    g = np.array([-0.6, 1.6])
    a.f5.learn(g, [-0.8, 0.3], 1.0)
    b.f5.learn(g, [0.5, -0.5], 1.0)
    share_spiking(a.brain, "numpy")
    share_spiking(b.brain, "numpy")
    ra, rb = a.brain.realisation, b.brain.realisation
    assert all(isinstance(r, SharedSpikingMap) for r in (*ra.values(), *rb.values()))
    assert all(ra[k].shared is rb[k].shared for k in ra)
    pa = a.f5.propose(g, a.f5_realisations())
    pb = b.f5.propose(g, b.f5_realisations())
    # spiking WTA-local readout within two code spacings (2/39) of what each learned
    assert np.allclose(pa.components, [-0.8, 0.3], atol=0.11), pa.components
    assert np.allclose(pb.components, [0.5, -0.5], atol=0.11), pb.components
    b.brain.set_backend("spiking", "numpy")     # keeps the shared views
    assert b.brain.realisation["F5.1"].shared is ra["F5.1"].shared
    # a view's spikes depend on its own seed and run count, not on who ran in between
    from neurocausal.backends.spiking import SpikingMap

    own = SpikingMap(a.f5.maps[0], seed=ra["F5.0"].seed, codegen="numpy")
    x = a.f5.goal_input(g)
    own.run(x)   # a's first F5.0 run was in propose() above
    rb["F5.0"].run(b.f5.goal_input(g))
    assert np.array_equal(ra["F5.0"].run(x), own.run(x))
