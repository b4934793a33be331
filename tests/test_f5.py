"""F5's serial stages (`neurocausal.circuits.f5.SerialStages`) and the two maps built on them."""
import numpy as np
import pytest

from neurocausal.backends.rate import RateMap
from neurocausal.circuits.f5 import (
    PULL_BACK,
    CausativeMap,
    PerturbationMap,
    SerialStages,
    check_joint_limits,
    pulled_back_delta,
)
from neurocausal.errors import ParameterError
from neurocausal.plasticity import OutstarRule
from neurocausal.projection import WTAParams

from _body import CENTRE, HALF, trained_schema

LIM = np.array([[-1.5, 2.5], [0.1, 2.8]])


def test_old_imports_still_work():
    from neurocausal.circuits import premotor

    for name in ("PerturbationMap", "CausativeMap", "CausativeMapParams", "ConjunctiveCode",
                 "elbow_sign", "g_clip", "STAGE_OUTPUTS", "STAGE_PARENTS", "POSTURE"):
        assert hasattr(premotor, name), name
    assert premotor.CausativeMap is CausativeMap and premotor.PerturbationMap is PerturbationMap


def test_both_maps_use_one_chain():
    pm, cm = PerturbationMap(LIM), CausativeMap(LIM)
    assert isinstance(pm._chain, SerialStages) and isinstance(cm._chain, SerialStages)
    assert pm._chain.stage_input is pm.stage_input and cm._chain.stage_input is cm.stage_input
    assert len(pm._chain) == 2 and len(cm._chain) == len(cm.stages)


def test_joint_limits_are_checked_once_for_both():
    for bad in ([[0, 1]], [[1, 0], [0, 1]], [[0, np.inf], [0, 1]]):
        for cls in (PerturbationMap, CausativeMap):
            with pytest.raises(ParameterError):
                cls(bad)
    assert check_joint_limits(LIM.tolist(), "x").dtype == float


def test_a_later_stage_follows_the_mode_its_parent_chose():
    # two modes at one goal: (c0, c1) = (-0.6, +0.5) or (+0.6, -0.5); the chain never mixes them
    chain = SerialStages(LIM, (16, 16), 40, 8, (None, 0))
    maps = chain.maps(("s0", "s1"), WTAParams(threshold=0.5))
    rule = OutstarRule(learning_rate=0.5, pre_threshold=0.1)
    g = np.array([0.5, 1.2])
    for k in range(20):
        chain.learn(maps, rule, g, [-0.6, 0.5] if k % 2 else [0.6, -0.5], 1.0)
    decoded, acts = chain.run(maps, [RateMap(m) for m in maps], g)
    assert len(acts) == 2 and np.sign(decoded[0]) == -np.sign(decoded[1])
    assert abs(abs(decoded[0]) - 0.6) < 0.1 and abs(abs(decoded[1]) - 0.5) < 0.1


def test_pull_back_reaches_in_reach_and_clips_limits():
    # through the learned body schema (retinal units), on the goal's branch
    body = trained_schema([[-2.2, 2.0], [-2.6, 2.6]])
    g = np.array([0.4, 1.0])
    h = body.forward(g)
    dq = pulled_back_delta(body, g, h, 0.1, np.array([1.0, 0.0]), LIM)
    assert np.linalg.norm(body.forward(g + dq) - (h + [0.1, 0.0])) < body.params.tolerance
    # out of reach along the radius from the shoulder: pulled back to the first reachable fraction
    shoulder = -CENTRE / HALF   # where the eye sees the shoulder
    out = (h - shoulder) / np.linalg.norm(h - shoulder)
    far = pulled_back_delta(body, g, h, 0.4, out, LIM)
    s = next(s for s in PULL_BACK if body.inverse(h + s * 0.4 * out, g) is not None)
    assert s < 1.0 and np.linalg.norm(body.forward(g + far) - (h + s * 0.4 * out)) < body.params.tolerance
    # nothing in reach: no change
    assert np.array_equal(pulled_back_delta(body, g, h, 4.0, out, LIM), np.zeros(2))