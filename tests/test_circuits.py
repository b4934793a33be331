"""Brain areas of stage 1: V1, F2/F4, F1, VTA (thesis §4.1-4.2)."""
import numpy as np
import pytest

from neurocausal import ParameterError
from neurocausal.backends.rate import RateMap
from neurocausal.circuits.brain import Brain, BrainConfig
from neurocausal.circuits.dopamine import VTA, VTAParams
from neurocausal.circuits.motor import MotorCortex, MotorParams
from neurocausal.circuits.premotor import ReachMap, ReachMapParams
from neurocausal.circuits.retina import Retina, RetinaParams

LIMITS = np.array([[-2.2, 2.0], [-2.6, 2.6]])


def test_retina_codes_the_centroid_and_refuses_out_of_view():
    v1 = Retina()
    a = v1.encode([0.2, -0.3])
    assert a.shape == (v1.code.n,) and 0 <= a.min() and a.max() <= 1
    # the grid readout recovers the centroid to a fraction of the spacing (0.05)
    assert np.allclose(v1.code.decode(a), [0.2, -0.3], atol=0.01)
    with pytest.raises(ParameterError, match="Retina.centroid"):
        v1.encode([np.nan, 0.0])


def test_reach_map_learns_one_association_and_keeps_two_solutions_apart():
    v1 = Retina()
    f = ReachMap(v1.code, LIMITS)
    real = RateMap(f.map)
    a = v1.encode([0.1, 0.1])
    assert np.isnan(f.propose(a, real).goal).all()  # silent before learning
    up, down = np.array([0.9, -1.2]), np.array([-0.4, 1.2])   # two arm solutions for one place
    for _ in range(3):
        f.learn(a, down, 1.0)
    f.learn(a, up, 0.5)
    goal = f.propose(a, real).goal
    # WTA-local returns the better-learned solution, within a grid spacing (0.11 rad), never the mean
    assert np.linalg.norm(goal - down) < 0.11
    assert np.linalg.norm(goal - (up + down) / 2) > 0.5


def test_outstar_has_no_effect_without_dopamine_and_is_bounded():
    v1 = Retina()
    f = ReachMap(v1.code, LIMITS)
    a = v1.encode([0.0, 0.0])
    assert f.learn(a, [0.0, 1.0], 0.0) == 0.0 and not f.weights.any()
    for _ in range(50):
        f.learn(a, [0.0, 1.0], 1.0)
    assert f.weights.max() <= 1.0 + 1e-12 and f.weights.min() >= 0.0


def test_vta_positive_and_signed_modes():
    ctx = np.zeros(10)
    ctx[3] = 1.0
    pos, sig = VTA(10, VTAParams(mode="positive", critic_rate=0.5)), VTA(10, VTAParams(mode="signed", critic_rate=0.5))
    for v in (pos, sig):
        d0, e0 = v.respond(1.0, ctx)
        assert d0 == pytest.approx(1.0) and e0 == 0.0     # unpredicted reward: a burst
        for _ in range(20):
            v.respond(1.0, ctx)
        assert v.expectation(ctx) == pytest.approx(1.0, abs=1e-4)  # now predicted
    assert pos.respond(0.0, ctx, learn=False)[0] == 0.0          # omitted reward: no dip (blocking)
    assert sig.respond(0.0, ctx, learn=False)[0] == pytest.approx(-1.0, abs=1e-4)  # dip
    other = np.zeros(10)
    other[7] = 1.0
    assert pos.expectation(other) == 0.0                          # per-context expectation


def test_motor_cortex_removes_perturbations_in_order():
    f1 = MotorCortex(MotorParams(removal_distance=0.05))
    sp = f1.start([0.1, 0.2], perturbations=[[0.3, 0.0], [0.0, -0.2]])
    assert np.allclose(sp, [0.4, 0.2])
    assert not f1.update(0.2) and f1.update(0.04)
    assert np.allclose(f1.setpoint(), [0.1, 0.0])
    assert f1.update(0.01) and np.allclose(f1.setpoint(), [0.1, 0.2])
    with pytest.raises(ParameterError, match="MotorCortex.goal"):
        f1.start([np.nan, 0.0])


def test_brain_wiring_and_backend_switch_share_weights():
    b = Brain(LIMITS, BrainConfig(backend="rate"))
    assert b.realisation["F2/F4"].realisation == "rate"
    edges = b.projections()
    assert any(e.source == "V1" and e.target == "F2/F4" and e.plastic for e in edges)
    assert any(e.source == "VTA" and e.kind == "modulatory" for e in edges)
    b.f2f4.learn(b.v1.encode([0.0, 0.0]), [0.2, 1.0], 1.0)
    assert b.rate_twin("F2/F4").map.weights is b.f2f4.weights
    with pytest.raises(ParameterError, match="backend"):
        BrainConfig(backend="gpu")
    with pytest.raises(ParameterError):
        ReachMapParams(shape=(1, 40))
    with pytest.raises(ParameterError):
        RetinaParams(sigma=-1)
