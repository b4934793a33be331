"""`World.hand_distance`: the reach error of thesis §4.2.4 (table 4.1)."""
import numpy as np
import pytest

from neurocausal.errors import ParameterError
from neurocausal.worlds import World, WorldConfig, inverse_any
from neurocausal.worlds import plans


def _reference(world, name, n=4001):
    # Brute force: the signed distance to the object at n points along each hand segment's
    # core, minus the segment's radius (spacing ~15 um: sampling error far below 0.1 mm).
    best = np.inf
    for hs in world.arm.hand_shapes:
        a, b = hs.body.local_to_world(hs.a), hs.body.local_to_world(hs.b)
        for s in world.objects[name].shapes:
            for t in np.linspace(0.0, 1.0, n):
                p = a + (b - a) * t
                best = min(best, s.point_query(p).distance - hs.radius)
    return max(0.0, best)


def test_distance_matches_brute_force_on_every_kind():
    # Tolerance 1e-4 m: the task asks ~1 mm; the reference's sampling error is ~1e-6 m.
    w = World(objects=("tube", "squashable", "lever"))
    rng = np.random.default_rng(0)
    checked = 0
    for seed in range(3):
        w.reset(seed=seed)
        for name in w.names:
            w.set_goal(inverse_any(w.placements[name], "down", extension=0.05 + 0.1 * rng.random()))
            w.run(0.6)
            for other in w.names:
                d = w.hand_distance(other)
                ref = _reference(w, other, n=801)
                assert d >= 0.0
                assert d == pytest.approx(ref, abs=1e-4), (seed, name, other)
                checked += d > 0
    assert checked >= 6  # most pairs apart, so the gap itself was compared


@pytest.mark.parametrize("kind", ["tube", "squashable", "lever"])
def test_zero_at_a_touch_and_grows_as_the_hand_retracts(kind):
    w = World(WorldConfig(reflex=False), objects=(kind,))
    w.reset(seed=3)
    assert w.hand_distance(kind) > 0.1  # the rest posture is far from the workspace
    r = plans.touch(w, kind, hold=0.3)
    assert "touch" in r.kinds(kind)
    assert w.hand_distance(kind) == 0.0
    # Retract the palm straight back along the forearm's axis (IK on the touch's branch),
    # 1.5 cm at a time: the gap grows by about as much each time.
    x, y, th = w.hand_pose()
    q = w.joint_angles()
    elbow = "down" if q[1] >= 0 else "up"
    ds = []
    for k in range(1, 7):
        p = (x - 0.015 * k * np.cos(th), y - 0.015 * k * np.sin(th))
        w.set_goal(inverse_any(p, elbow, w.geometry))
        w.run(0.3)
        ds.append(w.hand_distance(kind))
    print(f"{kind}: retracting {np.round(ds, 4)}")
    assert ds[-1] > 0.05
    assert all(b > a for a, b in zip(ds, ds[1:]))


def test_unknown_name_is_a_parameter_error():
    w = World()
    with pytest.raises(ParameterError, match="object"):
        w.hand_distance("lever")
