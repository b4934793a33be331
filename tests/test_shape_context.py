"""The causative map hears the object's axis (issue 18): cIPS axis units (`AxisCode`) beside
the goal context, so that one place can hold two plans for two poses of the object."""
import numpy as np
import pytest

from neurocausal.circuits.parietal import AxisCode
from neurocausal.circuits.premotor import CausativeMap, CausativeMapParams
from neurocausal.errors import ParameterError

LIMITS = np.array([[-2.2, 2.0], [-2.6, 2.6]])
GOAL = np.array([0.3, 1.2])
TILT = {"left": {"elongation": 0.15, "orientation": 0.6}, "right": {"elongation": 0.15, "orientation": -0.6}}
PLAN = {"left": np.array([[0.4, 0.5], [0.4, -0.3]]), "right": np.array([[-0.5, 0.5], [-0.5, -0.3]])}


def test_axis_code_codes_an_axis_not_a_direction_and_is_silent_for_a_blob():
    code = AxisCode(16, kappa=2.0, e0=0.08)
    a = code.encode({"elongation": 0.3, "orientation": 0.4})
    assert np.allclose(a, code.encode({"elongation": 0.3, "orientation": 0.4 + np.pi}))   # the same axis
    assert a.max() == pytest.approx(np.exp(2.0 * (np.cos(0.8 - code.preferred[np.argmax(a)]) - 1.0)))
    assert abs(code.preferred[np.argmax(a)] - 0.8) <= np.pi / 16 + 1e-12        # peak at the doubled angle
    assert code.encode({"elongation": 0.0, "orientation": 1.0}).max() == 0.0      # a disc: no axis
    assert code.encode(None).sum() == 0.0 and code.encode({"elongation": np.nan, "orientation": 0}).sum() == 0.0
    assert 0.4 < code.encode({"elongation": 0.04, "orientation": 0.4}).max() / a.max() < 0.6   # half as elongated as e0
    with pytest.raises(ParameterError, match="AxisCode.units"):
        AxisCode(2)
    # the direction ring: where the axis points (the thin end), from the skew's sign
    d = AxisCode(16, direction=True)
    left, right = (d.encode({"elongation": 0.5, "orientation": 0.0, "skew": s}) for s in (-0.67, 0.67))
    assert d.n == 32 and np.allclose(left[:16], right[:16])                # the same axis
    assert np.argmax(left[16:]) == 8 and np.argmax(right[16:]) == 0         # pointing to -x, to +x
    assert d.encode({"elongation": 0.5, "orientation": 0.0, "skew": 0.0})[16:].max() == 0.0


def _trained(axis_units: int) -> CausativeMap:
    m = CausativeMap(LIMITS, CausativeMapParams(axis_units=axis_units, axis_direction=False))
    for _ in range(6):      # the two poses alternate at the same place
        for side in ("left", "right"):
            m.learn(GOAL, "squash", PLAN[side], 1.0, posture=0.5, shape=TILT[side])
    return m


def test_one_place_holds_two_plans_for_two_poses_only_with_the_axis_units():
    m = _trained(16)
    for side in ("left", "right"):
        p = m.propose(GOAL, "squash", shape=TILT[side])
        assert np.abs(p.waypoints - PLAN[side]).max() < 0.1, (side, p.waypoints)   # tolerance: 2 preferred values
    # without them the map cannot tell the poses apart: one plan for both
    flat = _trained(0)
    a, b = (flat.propose(GOAL, "squash", shape=TILT[s]).waypoints for s in ("left", "right"))
    assert np.array_equal(a, b)
    # learning changed the map: before it, the map was silent
    assert CausativeMap(LIMITS, CausativeMapParams(axis_units=16)).propose(GOAL, "squash", shape=TILT["left"]).silent


def test_the_axis_gain_scales_the_block_and_too_weak_a_block_loses_the_pose():
    a, half = (AxisCode(16, gain=g).encode(TILT["left"]) for g in (1.0, 0.5))
    assert np.allclose(half, 0.5 * a) and AxisCode(16, gain=0.5).mass == pytest.approx(0.5 * AxisCode(16).mass)
    # the goal block's weights learn the mean of the two plans; a block a quarter as strong as
    # the goal code no longer outweighs it at this place, so one pose gets the other's plan
    weak = CausativeMap(LIMITS, CausativeMapParams(axis_units=16, axis_direction=False, axis_gain=0.25))
    for _ in range(6):
        for side in ("left", "right"):
            weak.learn(GOAL, "squash", PLAN[side], 1.0, posture=0.5, shape=TILT[side])
    errors = [np.abs(weak.propose(GOAL, "squash", shape=TILT[s]).waypoints - PLAN[s]).max() for s in ("left", "right")]
    assert max(errors) > 0.5, errors


def test_bad_axis_parameters_are_named():
    with pytest.raises(ParameterError, match="axis_units"):
        CausativeMapParams(axis_units=2)
    with pytest.raises(ParameterError, match="axis_kappa"):
        CausativeMapParams(axis_kappa=0.0)
    with pytest.raises(ParameterError, match="axis_gain"):
        CausativeMapParams(axis_gain=1.5)
    with pytest.raises(ParameterError, match="AxisCode.gain"):
        AxisCode(16, gain=0.0)
    m = CausativeMap(LIMITS, CausativeMapParams(axis_units=16))
    with pytest.raises(ParameterError, match="SerialStages.extra"):
        m._chain.stage_input_of(GOAL, [], 0, np.zeros(3))


def test_the_spiking_map_hears_the_axis_units_too():
    """The spiking realisation of the same map (brian2, numpy target): the axis block is part
    of its input layer and of the bump its input jump is scaled by."""
    m = _trained(16)
    m.set_backend("spiking", "numpy")
    for side in ("left", "right"):
        p = m.propose(GOAL, "squash", shape=TILT[side])
        assert np.abs(p.waypoints - PLAN[side]).max() < 0.2, (side, p.waypoints)   # spiking noise: 4 preferred values


MOUNT = {1: {"elongation": 0.3, "orientation": 0.1, "skew": -0.6}, -1: {"elongation": 0.3, "orientation": 0.1, "skew": 0.6}}


def test_the_basis_function_block_conjoins_place_and_pose():
    m = CausativeMap(LIMITS, CausativeMapParams(axis_units=16, axis_place=(8, 8)))
    assert m._chain.extra_n == 64 * 32 and m.axis.exclusive
    a, b = (m.shape_input(MOUNT[k], GOAL) for k in (1, -1))
    assert a.shape == (2048,) and a.max() > 0.4 and b.max() > 0.4
    assert np.minimum(a, b).max() < 0.1           # the two mountings share no unit that learns (> 0.4)
    far = m.shape_input(MOUNT[1], np.array([-1.8, -2.0]))
    assert np.minimum(a, far).max() < 0.05        # nor do two distant places (tails only)
    # the additive block: one mounting's axis ring is the other's
    add = CausativeMap(LIMITS, CausativeMapParams(axis_units=16))
    a, b = (add.shape_input(MOUNT[k]) for k in (1, -1))
    assert np.allclose(a[:16], b[:16]) and not add.axis.exclusive
    with pytest.raises(ParameterError, match="axis_place"):
        CausativeMapParams(axis_place=(1, 8))
    with pytest.raises(ParameterError, match="shape_input.context"):
        m.shape_input(MOUNT[1])


@pytest.mark.parametrize("place", [(0, 0), (8, 8)])
def test_two_mountings_at_one_place_need_the_full_gain(place):
    """The causative map's rule learns only inputs above its threshold (0.4): at gain 0.5 only
    the peak of the direction ring learns, too little to outweigh the goal block, whose
    weights follow the latest plan; at gain 1 each mounting keeps its plan."""
    errors = {}
    for gain in (0.5, 1.0):
        m = CausativeMap(LIMITS, CausativeMapParams(axis_units=16, axis_gain=gain, axis_place=place))
        for _ in range(6):      # the two mountings alternate at the same place
            for k in (1, -1):
                m.learn(GOAL, "bend", PLAN["left" if k == 1 else "right"], 1.0, posture=0.5, shape=MOUNT[k])
        errors[gain] = max(np.abs(m.propose(GOAL, "bend", shape=MOUNT[k]).waypoints - PLAN["left" if k == 1 else "right"]).max()
                           for k in (1, -1))
    assert errors[1.0] < 0.1 and errors[0.5] > 0.5, errors


def test_the_across_ring_codes_which_side_of_the_axis_a_stop_stands():
    """`AxisCode.across`: a ring on the side of the axis where a thin part sticks out (a lever's
    stop under or above its rod, the percept's ``skew_across``); the axis ring is shared."""
    code = AxisCode(16, direction=True, across=True)
    assert code.n == 48 and AxisCode(16, direction=True).n == 32
    under, above = (code.encode({"elongation": 0.5, "orientation": 0.0, "skew": -0.2, "skew_across": s})
                    for s in (-0.3, 0.3))
    assert np.allclose(under[:32], above[:32])                  # the same axis and direction
    assert np.argmax(under[32:]) == 12 and np.argmax(above[32:]) == 4   # -pi/2 (down), +pi/2 (up)
    assert np.minimum(under[32:], above[32:]).max() < 0.15      # no unit that learns (> 0.4) is shared
    assert code.encode({"elongation": 0.5, "orientation": 0.0, "skew_across": 0.0})[32:].max() == 0.0
    # a map built with it hears it; files written before it have no such ring
    m = CausativeMap(LIMITS, CausativeMapParams(axis_units=16, axis_across=True))
    assert m.axis.n == 48 and CausativeMapParams._absent_fields["axis_across"] is False
    with pytest.raises(ParameterError, match="axis_across"):
        CausativeMapParams(axis_across=1)
