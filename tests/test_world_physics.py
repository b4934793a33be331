"""The world's physics: PID, reflex, grasp, determinism, stress, memory (issue 2)."""
import gc
import tracemalloc

import numpy as np
import pytest

from neurocausal.worlds import Outcome, World, WorldConfig, inverse_any
from neurocausal.worlds import plans


def test_pid_reaches_goals_across_the_workspace():
    # Tolerance 0.02 rad (about 1 cm at the hand) within 1.5 s, for 24 goals sampled across
    # the full workspace on both IK branches: the spinal level must settle well inside the
    # thesis's 3.55 cm reach error so that reach errors are the brain's, not the PID's.
    w = World(objects=())
    rng = np.random.default_rng(0)
    worst, t_worst = 0.0, 0.0
    for i in range(24):
        w.reset(seed=i)
        q = inverse_any(w.sample_placement(rng), "down" if i % 2 else "up")
        w.set_goal(q)
        for _ in range(int(1.5 / w.config.control_dt)):
            w.step()
            if np.max(np.abs(w.joint_angles() - q)) < 0.02 and np.max(np.abs(w.joint_velocities())) < 0.2:
                break
        err = np.max(np.abs(w.joint_angles() - q))
        worst, t_worst = max(worst, err), max(t_worst, w.time)
    print(f"PID: worst final error {worst:.4f} rad, slowest settle {t_worst:.2f} s")
    assert worst < 0.02 and t_worst < 1.5


def test_pid_float_loop_matches_numpy_reference():
    # The scalar hot loop is the vectorised PID.torques written out: same gains, same state.
    w = World(objects=())
    w.reset(seed=0)
    w.config.arm.gravity_compensation  # (gravity feed-forward is added on top in both)
    q, dq, goal = np.array([0.1, 0.5]), np.array([0.2, -0.1]), np.array([0.3, 0.2])
    tau = w.pid.torques(q, dq, goal, w.config.physics_dt)
    kp1, kp2, kd1, kd2, ki1, ki2, tm1, tm2, im1, im2 = w.pid._p
    e = goal - q
    ref = np.clip([kp1 * e[0] + ki1 * e[0] * w.config.physics_dt - kd1 * dq[0],
                   kp2 * e[1] + ki2 * e[1] * w.config.physics_dt - kd2 * dq[1]], [-tm1, -tm2], [tm1, tm2])
    assert np.allclose(tau, ref, rtol=1e-12)


def test_palmar_reflex_closes_on_touch_and_not_without_it():
    w = World()
    w.reset(seed=4)
    plans.touch(w, "tube", hold=0.3)
    assert any(e.kind == "touch" and e.part in ("palm", "inner_finger") for e in w.events)
    assert w.fingers_closed
    w.release()
    assert not w.fingers_closed
    off = World(WorldConfig(reflex=False))
    off.reset(seed=4)
    plans.touch(off, "tube", hold=0.3)
    assert off.touch_score("tube") > 0 and not off.fingers_closed


def test_grasp_without_lift_is_not_stable_and_lift_makes_it_stable():
    w = World()
    w.reset(seed=1)
    r = plans.grasp(w, "tube", lift=False)
    assert w.grasped_object() == "tube"
    assert r.outcome == Outcome.UNSTABLE_GRASP  # never STABLE without the lift test
    tube0 = w.objects["tube"].position()
    hand0 = w.hand_pose()[:2]
    out = w.lift_test()
    assert out == Outcome.STABLE_GRASP
    # The tube moved with the hand: same displacement within 1.5 cm (the lift tolerance).
    d_tube = w.objects["tube"].position() - tube0
    d_hand = w.hand_pose()[:2] - hand0
    print(f"lift: hand {d_hand}, tube {d_tube}")
    assert d_hand[1] > 0.04 and np.linalg.norm(d_tube - d_hand) < 0.015
    assert w.grasped_object() == "tube"
    assert w.events[-1].kind == "lift" and w.events[-1].value == 1.0


def test_touch_score_is_in_unit_interval_and_graded():
    # A palm touch scores at least the palm's share (0.25 at its edge .. 0.5 at its centre);
    # once the fingers close on the tube their inner faces add to it; never above 1.
    scores = []
    for seed in range(5):
        w = World()
        w.reset(seed=seed)
        orig = w.step

        def step():
            r = orig()
            scores.append(w.touch_score())
            return r

        w.step = step
        plans.grasp(w, "tube", lift=False)
        touches = [e for e in w.events if e.kind == "touch" and e.part == "palm"]
        assert touches and all(0.25 <= e.value <= 1.0 for e in touches)
    assert all(0.0 <= s <= 1.0 for s in scores) and max(scores) > 0.5


def _trajectory(world, seed, options=None):
    world.reset(seed=seed, options=options)
    goals = [inverse_any(world.placements[n], "down", extension=0.03) for n in world.names]
    out = []
    for i in range(150):
        if i % 50 == 0:
            world.set_goal(goals[(i // 50) % len(goals)])
        world.step()
        out.append(np.concatenate([[b.position.x, b.position.y, b.angle] for b in world.space.bodies]))
    return np.array(out), [(e.time, e.object, e.kind, e.part, e.value) for e in world.events]


def test_determinism_bit_for_bit_and_reset_equals_fresh():
    # Exact replay (==, not allclose): same seed and actions give the same floats.
    objs = ("tube", "squashable", "lever")
    a, ea = _trajectory(World(objects=objs), 7)
    w = World(objects=objs)
    _trajectory(w, 3)  # dirty the world first: the reset must forget it
    b, eb = _trajectory(w, 7)
    c, ec = _trajectory(World(objects=objs), 7)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert ea == eb == ec


def test_max_torque_stress_no_nan_nothing_through_the_table():
    # 20 s of bang-bang goals at the joint limits (the PID saturates at its torque limits)
    # with all three objects: no PhysicsError, finite state, objects above the table top
    # (minus 1 cm of allowed penetration).
    w = World(objects=("tube", "squashable", "lever"))
    w.reset(seed=11)
    lim = w.geometry.limits
    rng = np.random.default_rng(0)
    for i in range(1000):
        if i % 15 == 0:
            w.set_goal(lim[np.arange(2), rng.integers(0, 2, 2)])
        w.step()
        for o in w.objects.values():
            for b in o.bodies:
                assert np.isfinite(b.position.x) and b.position.y > w.config.table_y - 0.01
    assert np.all(np.isfinite(w.joint_angles()))


def test_memory_flat_over_1000_resets():
    # Growth between reset 200 and reset 1000 under 256 kB: a leak of even one scene per
    # reset (tens of kB) would show as megabytes.
    w = World(objects=("tube", "squashable", "lever"))
    for i in range(200):
        w.reset(seed=i)
        w.step()
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for i in range(800):
        w.reset(seed=i)
        w.step()
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    print(f"memory growth over 800 resets: {grown / 1024:.1f} kB")
    assert grown < 256 * 1024


def test_fast_path_equals_the_pymunk_api_path_bit_for_bit():
    # World.fast calls Chipmunk through pymunk's cffi binding (the same C functions its
    # properties wrap): trajectories, contacts, touch scores and events must be identical
    # (==) to the plain-API path, on a touch, a grasp with lift and a squash.
    def run(fast):
        World.fast = fast
        try:
            out = []
            for kind, plan in (("tube", "touch"), ("tube", "grasp"), ("squashable", "squash")):
                w = World(objects=(kind, "lever"))
                w.reset(seed=21)
                orig = w.step

                def step():
                    obs = orig()
                    out.append((tuple(v for b in w.space.bodies for v in (*b.position, b.angle, b.angular_velocity)),
                                tuple(sorted(w.contacts().items())), w.touch_score(),
                                tuple(float(x) for k in ("q", "dq", "hand", "touch") for x in obs[k])))
                    return obs

                w.step = step
                plans.run_plan(w, plan, kind)
                out.append([(e.time, e.object, e.kind, e.part, e.value) for e in w.events])
            return out
        finally:
            World.fast = True

    fast, api = run(True), run(False)
    assert len(fast) == len(api) and fast == api
    assert any(step[1] for step in fast if isinstance(step, tuple))  # contacts were compared
