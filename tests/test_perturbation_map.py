"""F5 perturbation map (thesis §4.3.3, figs 4.7-4.9): serial readout vs averaging."""
import numpy as np
import pytest

from neurocausal import ParameterError
from neurocausal.backends.rate import RateMap
from neurocausal.circuits.brain import Brain, BrainConfig
from neurocausal.circuits.premotor import PerturbationMap, PerturbationMapParams

LIMITS = np.array([[-2.2, 2.0], [-2.6, 2.6]])


def _f5(**kw):
    from _body import trained_schema

    f = PerturbationMap(LIMITS, PerturbationMapParams(**kw), body=trained_schema(LIMITS))
    return f, [RateMap(m) for m in f.maps]


def test_silent_before_learning():
    f, real = _f5()
    p = f.propose([0.0, 1.0], real)
    assert np.isnan(p.components).all() and np.all(p.delta == 0) and p.drive == 0.0


def test_serial_readout_never_mixes_two_solutions_averaging_does():
    # Two valid perturbations for one goal, (+0.6, -0.6) learned more often than (-0.6, +0.6).
    f, real = _f5()
    g = np.array([-0.5, 1.5])
    a, b = np.array([0.6, -0.6]), np.array([-0.6, 0.6])
    for k in range(12):
        f.learn(g, a if k % 3 else b, 1.0)     # 8 x a, 4 x b, interleaved
    f.learn(g, a, 1.0)
    ser = f.propose(g, real).components
    ave = f.propose(g, real, readout="averaging").components
    # serial: one solution within a grid spacing of the 40-neuron code (0.05); never a mix
    assert np.linalg.norm(ser - a) < 0.06
    # averaging: pulled between the two modes, far from both (the thesis's failure, fig 4.7)
    assert min(np.linalg.norm(ave - a), np.linalg.norm(ave - b)) > 0.3


def test_second_stage_is_conditional_on_the_first():
    # If stage 0 picks the b mode, stage 1 must return b's second component, not a's.
    f, real = _f5()
    g = np.array([0.3, 1.0])
    a, b = np.array([0.5, 0.5]), np.array([-0.5, -0.5])
    for _ in range(5):
        f.learn(g, a, 1.0)
    for _ in range(3):
        f.learn(g, b, 1.0)   # b most recent: the outstar's moving average favours it
    c = f.propose(g, real).components
    assert np.sign(c[0]) == np.sign(c[1])  # never (a0, b1) or (b0, a1)


def test_cartesian_frame_moves_the_hand_by_the_displacement():
    f, _ = _f5(scale=0.1, frame="cartesian")
    g = np.array([-0.4, 1.6])
    d = f.displacement(g, [0.5, -0.3])
    assert np.allclose(d, [0.05, -0.03], atol=0.004)   # the learned schema's inverse tolerance
    fj, _ = _f5(frame="joint", scale=0.5)
    assert np.allclose(fj.delta(g, [0.5, -0.3]), [0.25, -0.15])


def test_hand_frame_is_the_cartesian_frame_turned_with_the_forearm():
    # component 0 along the goal posture's forearm, component 1 across it (object centred)
    f, _ = _f5(scale=0.1, frame="hand")
    g = np.array([-0.4, 1.6])
    th = g[0] + g[1]
    assert np.allclose(f.displacement(g, [-0.5, 0.0]), -0.05 * np.array([np.cos(th), np.sin(th)]), atol=0.004)   # the learned schema's inverse tolerance
    assert np.allclose(f.displacement(g, [0.0, 0.3]), 0.03 * np.array([-np.sin(th), np.cos(th)]), atol=0.004)   # the learned schema's inverse tolerance


def test_params_validated_and_brain_wiring():
    with pytest.raises(ParameterError, match="frame"):
        PerturbationMapParams(frame="polar")
    with pytest.raises(ParameterError, match="n"):
        PerturbationMapParams(n=1)
    b = Brain(LIMITS, BrainConfig(backend="rate"))
    assert b.f5 is None and "F5" not in b.areas
    f5 = b.add_f5()
    assert b.areas["F5"] is f5 and b.rate_twin("F5.0").map is f5.maps[0]
    assert {"F5.0", "F5.1", "F2/F4"} <= set(b.realisation)
    assert any(e.source == "VTA" and e.target == "F5" and e.kind == "modulatory" for e in b.projections())
