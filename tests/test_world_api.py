"""World API, kinematics, camera and bad input (issue 2). Fast."""
import math
import pickle

import numpy as np
import pytest

from neurocausal.errors import ParameterError, PhysicsError
from neurocausal.worlds import (ArmConfig, ArmGeometry, Outcome, World, WorldConfig, forward, inverse)
from neurocausal.worlds.scene import polygon_area


def test_ik_round_trip_both_branches():
    # Analytic IK is exact up to float rounding: atol 1e-9 m.
    rng = np.random.default_rng(0)
    w = World()
    n = 0
    for _ in range(200):
        p = w.sample_placement(rng)
        for elbow in ("up", "down"):
            q = inverse(p, elbow)
            if q is not None:
                n += 1
                assert np.allclose(forward(q), p, atol=1e-9)
                assert (q[1] < 0) == (elbow == "up")
    assert n > 300
    assert inverse((2.0, 0.0)) is None


def test_workspace_regions():
    w = World()
    full, restricted = w.workspace("full"), w.workspace("restricted")
    ratio = polygon_area(restricted) / polygon_area(full)
    print(f"restricted / full area = {ratio:.3f}")
    assert 0.15 < ratio < 0.25  # thesis §5.1.6: "about 20%"
    rng = np.random.default_rng(1)
    for kind in ("tube", "squashable", "lever"):
        for region in ("full", "restricted"):
            p = w.sample_placement(rng, region, kind)
            assert w.in_region(p, region)


def test_outcome_is_graded():
    assert Outcome.NONE < Outcome.TOUCH < Outcome.UNSTABLE_GRASP < Outcome.STABLE_GRASP
    rewards = [o.reward for o in Outcome]
    assert rewards == sorted(rewards) and rewards[0] == 0.0 and rewards[-1] == 1.0


def test_reset_places_and_reports():
    w = World(objects=("squashable", "lever"))
    obs, info = w.reset(seed=3, options={"placements": {"lever": (0.42, 0.05)}})
    assert info["placements"]["lever"] == (0.42, 0.05)
    assert set(info["placements"]) == {"squashable", "lever"}
    assert obs["q"].shape == (2,) and obs["hand"].shape == (3,)
    assert w.time == 0.0 and w.events == []
    w.step()
    assert w.time == pytest.approx(w.config.control_dt)
    # Same seed, same sampled placements.
    a = w.reset(seed=9)[1]["placements"]
    b = w.reset(seed=9)[1]["placements"]
    assert a == b


def test_percept_reads_the_image():
    # Centroid within one pixel (2/128 in retinal units) of the object's true centre.
    w = World(objects=("tube", "lever"))
    w.reset(seed=0, options={"placements": {"tube": (0.40, 0.0), "lever": (0.36, 0.28)}})
    pt = w.percept("tube")
    expect = w.camera.to_retina((0.40, 0.0))
    assert np.all(np.abs(pt.centroid) <= 1)
    assert np.allclose(pt.centroid, expect, atol=2 / 128)
    assert pt.area == pytest.approx(math.pi * 0.02 ** 2, rel=0.25)
    pl = w.percept("lever")
    assert pl.elongation > 0.5 > pt.elongation  # the lever is long, the tube round
    assert abs(pl.orientation) < 0.3  # level rod


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: ArmGeometry(upper_length=-0.3), "ArmGeometry.upper_length"),
        (lambda: ArmGeometry(elbow_limits=(1.0, -1.0)), "ArmGeometry.elbow_limits"),
        (lambda: ArmConfig(upper_mass=0.0), "ArmConfig.upper_mass"),
        (lambda: ArmConfig(natural_frequency=float("nan")), "ArmConfig.natural_frequency"),
        (lambda: ArmConfig(torque_limits=(5.0, -1.0)), "ArmConfig.torque_limits[1]"),
        (lambda: WorldConfig(control_dt=-0.02), "WorldConfig.control_dt"),
        (lambda: WorldConfig(substeps=0), "WorldConfig.substeps"),
        (lambda: World(objects=("ball",)), "World.objects"),
    ],
)
def test_bad_parameters_name_themselves(make, name):
    with pytest.raises(ValueError) as ei:
        make()
    assert isinstance(ei.value, ParameterError)
    assert str(ei.value).startswith(name + ":")
    assert "must be" in str(ei.value) and "(got" in str(ei.value)
    assert str(pickle.loads(pickle.dumps(ei.value))) == str(ei.value)  # crosses processes


def test_bad_placements_and_goals():
    w = World()
    with pytest.raises(ParameterError, match=r"placements\['tube'\]"):
        w.reset(options={"placements": {"tube": (2.0, 0.0)}})  # outside the workspace
    with pytest.raises(ParameterError, match=r"placements\['tube'\]"):
        w.reset(options={"placements": {"tube": (float("nan"), 0.0)}})
    with pytest.raises(ParameterError, match=r"options\['placements'\]"):
        w.reset(options={"placements": {"lever": (0.4, 0.0)}})  # not in this world
    w.reset(seed=0)
    for bad in ([float("nan"), 0.0], [0.0, float("inf")], [0.1, 0.2, 0.3], "up"):
        with pytest.raises(ParameterError, match="goal"):
            w.set_goal(bad)
    # Out of the joint limits: clipped, not an error.
    w.set_goal([10.0, -10.0])
    assert np.allclose(w.goal, w.geometry.limits[:, [1, 0]].diagonal())


def test_blow_up_is_reported_not_continued():
    w = World()
    w.reset(seed=0)
    w.objects["tube"].body.velocity = (1e6, 0.0)
    with pytest.raises(PhysicsError):
        w.step()
    w.reset(seed=0)
    w.arm.fingers[0].position = (float("nan"), 0.0)
    with pytest.raises(PhysicsError):
        w.step()
