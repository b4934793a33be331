"""The body schema learned from watching the hand (`neurocausal.circuits.body_schema`)."""
import numpy as np
import pytest

from neurocausal.circuits.body_schema import BodySchema, BodySchemaParams, UntrainedBodySchema
from neurocausal.errors import ParameterError

from _body import HALF, trained_schema, two_link_retina

LIM = np.array([[-2.2, 2.0], [-2.6, 2.6]])


def test_an_untrained_schema_says_so_instead_of_guessing():
    b = BodySchema(LIM)
    with pytest.raises(UntrainedBodySchema, match="stage 1"):
        b.forward([0.3, 1.0])
    assert not b.trained and b.info()["samples"] == 0


def test_views_out_of_sight_or_at_the_edge_are_not_learned():
    b = BodySchema(LIM)
    q = np.array([[0.1, 0.5], [0.2, 0.6], [0.3, 0.7]])
    h = np.array([[0.1, 0.2], [np.nan, np.nan], [0.97, 0.1]])
    assert b.observe(q, h) == 1 and b.samples == 1
    with pytest.raises(ParameterError, match="BodySchema.observe"):
        b.observe(q, h[:2])


def test_the_learned_forward_model_matches_the_arm_it_watched():
    # tolerance: 2 mm (in the arm's metres), also where the eye never saw the hand
    b = trained_schema(LIM)
    rng = np.random.default_rng(5)
    q = rng.uniform(LIM[:, 0] + 0.3, LIM[:, 1] - 0.3, (600, 2))
    err = np.array([np.linalg.norm(b.forward(x) - two_link_retina(x)[0]) for x in q]) * HALF
    assert np.median(err) < 0.001 and np.percentile(err, 95) < 0.002


def test_learning_changes_the_model_and_another_arm_gives_another_schema():
    short, long_ = trained_schema(LIM), trained_schema(LIM, l1=0.345, l2=0.2875)   # links +15 %
    q = np.array([0.3, 1.2])
    assert np.linalg.norm(short.forward(q) - long_.forward(q)) * HALF > 0.03
    assert np.allclose(long_.forward(q), two_link_retina(q, 0.345, 0.2875)[0], atol=0.004)


def test_inverse_stays_on_the_branch_and_reaches_the_point():
    b = trained_schema(LIM)
    for start in ([0.2, 1.3], [1.2, -1.0]):
        start = np.array(start)
        target = b.forward(start) + np.array([0.05, -0.04])
        q = b.inverse(target, start)
        assert q is not None and np.sign(q[1]) == np.sign(start[1])
        assert np.linalg.norm(b.forward(q) - target) < b.params.tolerance
    # far outside the arm's reach: no solution
    assert b.inverse(np.array([3.0, 3.0]), np.array([0.2, 1.3])) is None


def test_other_branch_puts_the_hand_at_the_same_place_with_the_elbow_the_other_way():
    b = trained_schema(LIM)
    q = np.array([0.1, 1.4])
    o = b.other_branch(q)
    assert o is not None and o[1] < 0
    assert np.linalg.norm(b.forward(o) - b.forward(q)) < b.params.tolerance


def test_hand_axis_is_the_forearm_direction():
    b = trained_schema(LIM)
    for q in ([0.3, 1.0], [-0.4, 2.0], [1.1, -1.2]):
        th = q[0] + q[1]
        assert np.dot(b.hand_axis(q), [np.cos(th), np.sin(th)]) > 0.995


def test_load_state_copies_and_params_are_checked():
    a = trained_schema(LIM)
    c = BodySchema(LIM)
    c.load_state(a)
    assert np.allclose(c.forward([0.2, 1.0]), a.forward([0.2, 1.0]))
    c.observe([[0.2, 1.0]], [[0.0, 0.0]])
    assert c.samples == a.samples + 1
    with pytest.raises(ParameterError, match="BodySchemaParams.units"):
        BodySchemaParams(units=2)
    with pytest.raises(ParameterError, match="BodySchema.load_state"):
        BodySchema(LIM, BodySchemaParams(units=4)).load_state(a)
