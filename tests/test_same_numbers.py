"""Same seeds, same numbers: a small seeded curriculum (rate twin) pinned to the values the code
gave before the one-trial refactor (main at 5524958, measured on this machine); stages 2 and 3
re-pinned when the learned body schema and the learned grip replaced the given ones (issue 17:
stage 1 is unchanged); stage 3 re-pinned when the attention gate became a spatial gain on
STS -> PF and PF's strength graded by the effect's extent (issue 18).

A change that alters what any stage does on a given seed fails here: the counters must match
exactly, the weight sums and miss distances to 1e-6 (float reductions only: the summation
order of BLAS may change in the last bits across library builds, the decisions may not).
If a change is *meant* to alter the model, update these numbers in the same commit and say
why in its message.
"""
import numpy as np
import pytest

from neurocausal.causative import CausativeLearner
from neurocausal.grasp import GraspLearner
from neurocausal.training import (evaluate_touch, make_touch_agent, sample_placements, touch_world,
                                  train_causative_stage, train_grasp, train_touch)


@pytest.fixture(scope="module")
def curriculum():
    world = touch_world("tube")
    agent = make_touch_agent(3, "rate", "numpy", joint_limits=world.geometry.limits)
    train_touch(agent, touch_events=15, seed=3, world=world)
    touch = (agent.touch_events, agent.attempts, float(agent.brain.f2f4.weights.sum()))
    rows = evaluate_touch(agent, sample_placements(5, 3))
    grasp = GraspLearner(agent)
    train_grasp(grasp, attempts=40, seed=3)
    stage2 = (grasp.attempts, grasp.grasps, grasp.stable_grasps, float(grasp.f5.maps[0].weights.sum()),
              float(agent.brain.f2f4.weights.sum()))
    causative = CausativeLearner(grasp)
    train_causative_stage(causative, attempts=40, seed=3)
    cmap = causative.cmap
    stage3 = (causative.attempts, int(sum(causative.history["afforded"])), list(causative.history["plan"][-10:]),
              float(sum(m.weights.sum() for a in cmap.actions for m in cmap.maps[a])))
    return touch, rows, stage2, stage3


def test_stage1_same_numbers(curriculum):
    (events, attempts, wsum), rows, _, _ = curriculum
    assert (events, attempts) == (15, 98)
    assert wsum == pytest.approx(86.540534, abs=1e-6)
    assert [r["success"] for r in rows] == [False, True, True, True, False]
    np.testing.assert_allclose([r["miss_distance_m"] or 0.0 for r in rows],
                               [0.168266784, 0.0, 0.0, 0.0, 0.013514351], atol=1e-8)


def test_stage2_same_numbers(curriculum):
    _, _, (attempts, grasps, stable, f5sum, f2sum), _ = curriculum
    assert (attempts, grasps, stable) == (40, 9, 7)
    assert f5sum == pytest.approx(27.942159, abs=1e-6) and f2sum == pytest.approx(172.986703, abs=1e-6)


def test_stage3_same_numbers(curriculum):
    _, _, _, (attempts, afforded, plans, csum) = curriculum
    assert (attempts, afforded) == (40, 4)
    assert plans == ["bend", "touch", "squash", "squash", "touch", "squash", "squash", "touch", "squash", "grasp"]
    # the causative map's cIPS axis units (issue 18, gain 0.5) add weights, not decisions: same plans
    assert csum == pytest.approx(120.975420, abs=1e-6)
