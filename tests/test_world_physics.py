"""The world's physics: PID, reflex, grasp, determinism, stress, memory (issue 2)."""
import gc
import math
import tracemalloc

import numpy as np
import pytest

from neurocausal.worlds import Outcome, World, WorldConfig, forward, inverse, inverse_any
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
    # The forearm link's distal cap is flush with the palm's face: pressing the palm on the
    # tube is the palm's touch, not an "arm" one.
    assert not [e for e in w.events if e.part == "arm"]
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
    return np.array(out), [(e.time, e.object, e.kind, e.part, e.value, e.q) for e in world.events]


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
                out.append([(e.time, e.object, e.kind, e.part, e.value, e.q) for e in w.events])
            # Babbling sweeps: touches found at sub-steps (and arm-link hits), both paths.
            w = World(objects=("tube", "squashable", "lever"))
            w.reset(seed=3)
            rng = np.random.default_rng(0)
            lim = w.geometry.limits
            for i in range(150):
                if i % 25 == 0:
                    w.set_goal(lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random(2))
                w.step()
                out.append(tuple(v for b in w.space.bodies for v in (*b.position, b.angle)))
            out.append([(e.time, e.object, e.kind, e.part, e.value, e.q) for e in w.events])
            return out
        finally:
            World.fast = True

    fast, api = run(True), run(False)
    assert len(fast) == len(api) and fast == api
    assert any(step[1] for step in fast if isinstance(step, tuple) and len(step) == 4)  # contacts compared
    babble = fast[-1]
    assert any(e[2] == "touch" and abs(e[0] / 0.02 - round(e[0] / 0.02)) > 1e-6 for e in babble)


def _sweep(world, place, q_mid, dq):
    """Reset with the tube at ``place`` and the arm ``dq`` (rad, shoulder) before ``q_mid``;
    jump the goal ``dq`` past it. Returns [(t, q, contacts, new events, fingers closed)] at
    the end of each control step."""
    q_mid = np.asarray(q_mid, dtype=float)
    world.reset(seed=0, options={"placements": {"tube": place}, "q0": tuple(q_mid - [dq, 0.0])})
    world.set_goal(q_mid + [dq, 0.0])
    rows = []
    for _ in range(25):
        n0 = len(world.events)
        world.step()
        rows.append((world.time, world.joint_angles(), world.contacts(), world.events[n0:], world.fingers_closed))
    return rows


def test_fast_sweep_records_a_touch_shorter_than_a_control_step():
    # A 1.4 rad goal jump sweeps the hand through the tube at about 7 rad/s: the palm hits
    # it and the tube is knocked onto the forearm within one 20 ms control step. The touch
    # is stamped at its 5 ms sub-step with the touch score and the posture of that moment;
    # at no control step's end was the palm in contact, so sensing once per control step
    # would have missed it (it did, before sub-step sensing).
    w = World(objects=("tube",))
    cdt = w.config.control_dt
    rows = _sweep(w, (0.36, 0.10), inverse((0.36, 0.10), "down"), 0.7)
    touches = [(i, e) for i, (_, _, _, new, _) in enumerate(rows) for e in new if e.kind == "touch" and e.part == "palm"]
    assert touches
    i, e = touches[0]
    t_end, q_end, contacts_end, _, closed = rows[i]
    q_prev = rows[i - 1][1]
    print(f"palm touch at {e.time:.3f} s (control step ending {t_end:.3f} s), score {e.value}, q {e.q}")
    assert abs(e.time / cdt - round(e.time / cdt)) > 1e-6  # a sub-step's time
    assert t_end - cdt < e.time < t_end
    assert ("tube", "palm") not in contacts_end
    assert not any(("tube", "palm") in c for _, _, c, _, _ in rows)
    assert 0.25 <= e.value <= 0.5  # the palm's share of the touch score at that sub-step
    # The posture at the touch: between the postures of the surrounding control steps (the
    # shoulder sweeps one way), not the one of the step's end.
    assert len(e.q) == 2 and q_prev[0] < e.q[0] < q_end[0]
    assert not np.allclose(e.q, q_end)
    # The palm touch is an inner-surface touch: the reflex closed at that control step.
    assert closed and not rows[i - 1][4]
    assert w.outcome("tube") == Outcome.TOUCH


def test_arm_link_hit_is_an_arm_touch_without_reflex_or_score():
    # The forearm sweeps into the tube (placed at 55% of the way from the elbow to the palm,
    # the hand passing beyond it): a "touch" with part "arm" and value 0; no reflex, no touch
    # score, no Outcome.TOUCH, not `by_hand`; contacts() shows it while it lasts.
    w = World(objects=("tube",))
    q = np.array([0.0, 0.9])
    elbow = w.geometry.upper_length * np.array([math.cos(q[0]), math.sin(q[0])])
    place = tuple(elbow + 0.55 * (np.asarray(forward(q)) - elbow))
    rows = _sweep(w, place, q, 0.5)
    events = [e for _, _, _, new, _ in rows for e in new]
    arm = [e for e in events if e.kind == "touch" and e.part == "arm"]
    assert arm and all(e.object == "tube" and e.value == 0.0 and not e.by_hand for e in arm)
    assert not [e for e in events if e.kind == "touch" and e.part != "arm"]
    assert any(("tube", "arm") in c for _, _, c, _, _ in rows)
    assert all(c.get(("tube", "palm"), 0) == 0 for _, _, c, _, _ in rows)
    assert not any(r[4] for r in rows) and w.touch_score("tube") == 0.0
    assert w.outcome("tube") == Outcome.NONE
    # The posture of the hit is the arm's at that sub-step, on the way to the goal.
    assert arm[0].q is not None and -0.5 < arm[0].q[0] < 0.5


def test_dropping_or_resetting_a_world_in_contact_is_safe():
    # pymunk calls the separate callback while it frees a Space that has contacts; freed by
    # the cyclic GC after its handler, that was a fatal error (seen once in this suite). The
    # World removes the callback first, at each rebuild and when it dies.
    for seed in range(5):
        w = World()
        w.reset(seed=seed)
        plans.touch(w, "tube", hold=0.1)
        w.reset(seed=seed + 1)
        gc.collect()
        plans.touch(w, "tube", hold=0.1)
        w.cycle = w
        del w
        gc.collect()
