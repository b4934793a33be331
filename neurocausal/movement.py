"""Movement programs: how F1 and the spinal PID carry out a plan (thesis §3.2.3, §4.2.1,
§4.3.2-4.3.4, §7.3.1).

A learner's plan names one of these; the trial (`neurocausal.trial.run_trial`) runs it.
A program drives the arm through the world's effectors (``set_goal``, ``step``, the lift)
and decides when to stop from the agent's senses (`neurocausal.senses.Senses`) only.

- `move_until_touch`: reach toward a setpoint until the hand rests on the target, the arm
  settles or the timeout (every stage's reach, §4.2.1);
- `Reach`: that reach as a program (stage 1);
- `ReachGraspLift`: the reach with F5's perturbation removed by F1, then the palmar reflex
  and the lift test (stage 2, §4.3.4);
- `CausativeMovement`: F1's posture change, then two waypoints each removed when the hand
  reaches it, until the agent's recognition pathway reports the effect (stage 3, §7.3.1).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .loop import MoveParams, Movement
from .senses import Senses


# rad/s: the eye takes in the hand only when it moves slower than this (a fast hand is a blur,
# and proprioception and vision of it disagree while the joints are loaded)
WATCH_SPEED = 1.0


def move_until_touch(world, setpoint, target: str, params: MoveParams, motor=None,
                     distance=None, track_closest: bool = False, watch_hand: int = 0) -> Movement:
    """Drive the arm toward ``setpoint`` until the hand touches ``target``, the arm settles,
    or the timeout.

    Parameters
    ----------
    world : World
        Driven through ``set_goal`` and ``step``; read through `Senses`.
    setpoint : (2,) rad
    target : str
        Name of the attended object.
    params : MoveParams
    motor : MotorCortex, optional
        If given, F1 updates the setpoint every step from ``distance(senses)`` (the hand's
        distance to the perturbation's target), removing perturbations as the hand arrives.
    track_closest : bool
        Also record the hand's closest approach to the target over the movement
        (``Movement.closest``, m): the experimenter's measure of a miss (table 4.1), not
        something the agent uses.
    watch_hand : int
        Every this many control steps the eye also looks at the hand: the trajectory gains
        ``seen_q`` (proprioception) and ``seen_hand`` (the palm on the retina), the body
        schema's data, taken while the joints move slower than `WATCH_SPEED` (0: not
        watched).
    """
    senses = Senses(world)
    sp = np.asarray(setpoint, dtype=float)
    world.set_goal(sp)
    n0 = senses.n_events()
    n_steps = max(1, int(round(params.timeout / senses.control_dt)))
    t0 = world.time
    ts, qs, hs, views = [], [], [], []
    touched, t_touch, q_touch, score, part = False, float("nan"), None, 0.0, ""
    seen = n0
    closest = float("inf") if track_closest else None
    for _ in range(n_steps):
        world.step()
        q = senses.joint_angles()
        ts.append(world.time)
        qs.append(q)
        hs.append(world.hand_pose())   # recorded for the episode's trajectory, not used
        if watch_hand and len(ts) % watch_hand == 0 and np.max(np.abs(senses.joint_velocities())) < WATCH_SPEED:
            views.append((q.copy(), senses.hand_percept()))
        n_now = senses.n_events()
        for e in senses.hand_reports(seen):
            # A touch of the hand (not an arm link hitting the object); the world finds its
            # onset at physics sub-step resolution, so brief contacts are not missed.
            if e.kind == "touch" and e.object == target and e.part != "arm" and not touched:
                touched, t_touch, part = True, e.time, e.part
        seen = n_now
        # The posture to learn is one with the hand resting on the object at the end of a
        # control step, not the first instant of a contact: a goal at a contact's onset is
        # reproduced just short of the surface.
        if touched and senses.hand_on(target):
            q_touch = q.copy()
            score = senses.touch_score(target)
            break
        if closest is not None:
            closest = min(closest, float(world.hand_distance(target)))
        if touched and world.time - t_touch > params.hold_after_touch:
            break   # touched, but the hand did not stay on the object
        if motor is not None and distance is not None and motor.update(distance(senses)):
            sp = motor.setpoint()
            world.set_goal(sp)
        goal = senses.motor_goal() if hasattr(world, "goal") else sp
        if (world.time - t0 >= params.min_time and np.max(np.abs(senses.joint_velocities())) < params.settle_speed
                and np.max(np.abs(q - goal)) < params.settle_error):
            break
    traj = {"t": np.array(ts), "q": np.array(qs).reshape(-1, 2), "hand": np.array(hs).reshape(-1, 3)}
    if watch_hand:
        traj["seen_q"] = np.array([a for a, _ in views]).reshape(-1, 2)
        traj["seen_hand"] = np.array([b for _, b in views]).reshape(-1, 2)
    return Movement(touched, t_touch, q_touch, score, part, traj, list(world.events[n0:]),
                    0.0 if touched else (closest if closest is not None else float("nan")))


def hand_distance(world, target: str) -> float:
    """Distance from the hand to the target's surface, m: the world's own ``hand_distance``
    if it has one, else the distance from the palm centre to the object's reference point.
    The experimenter's measurement (table 4.1's miss distance, in the episode's record); no
    learner reads it."""
    if hasattr(world, "hand_distance"):
        return float(world.hand_distance(target))
    h = np.asarray(world.hand_pose())[:2]
    return float(np.linalg.norm(h - np.asarray(world.objects[target].position())))


@dataclass
class MovementResult:
    """What a movement program did: what the trial records and the learner learns from.

    level : the hand's graded outcome, 0 nothing, 1 touch, 2 unstable grasp, 3 stable
        grasp (`neurocausal.trial.OUTCOMES`)
    movement : the reach's `Movement` (touch, posture at the touch, trajectory), if any
    phase : detail of the episode's ``move`` phase; t_end its end (s)
    events : the events the episode records (dicts)
    """

    level: int
    t_end: float
    phase: dict
    events: list
    movement: Movement | None = None
    trajectory: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)


def _event_dicts(events) -> list:
    return [dict(e.__dict__) if hasattr(e, "__dict__") else dict(e) for e in events]


@dataclass
class Reach:
    """Stage 1's movement: reach toward ``setpoint`` until a touch (thesis §4.2.1)."""

    setpoint: np.ndarray
    target: str
    params: MoveParams
    track_closest: bool = False
    watch_hand: int = 0       # look at the hand every this many steps (the body schema's data)

    def run(self, world, external=None) -> MovementResult:
        mv = move_until_touch(world, self.setpoint, self.target, self.params, track_closest=self.track_closest,
                              watch_hand=self.watch_hand)
        t_end = float(mv.trajectory["t"][-1]) if len(mv.trajectory["t"]) else 0.0
        # the experimenter's measure of a miss (table 4.1): the closest approach during the
        # movement (an object knocked away by the arm is not "far"), else the gap at the end
        miss = 0.0 if mv.touched else (mv.closest if np.isfinite(mv.closest) else hand_distance(world, self.target))
        return MovementResult(int(mv.touched), t_end, {"setpoint": np.asarray(self.setpoint).tolist()},
                              _event_dicts(mv.new_events), mv, mv.trajectory, {"miss_distance": miss})


@dataclass
class ReachGraspLift:
    """Stage 2's movement (thesis §4.3.2-4.3.4): the reach with F1 removing F5's perturbation
    at ``distance(senses)`` below its removal distance; a touch ends the approach (what is
    left of the perturbation is dropped), the palmar reflex closes and the grasp settles for
    ``hold`` s, then the lift test grades it."""

    f1: object
    setpoint: np.ndarray
    target: str
    params: MoveParams
    distance: object
    hold: float
    lift_height: float
    lift_duration: float
    feel: object = None       # (senses, target, seen at the touch) -> what the learner keeps of the grasp

    def run(self, world, external=None) -> MovementResult:
        senses, f1, target = Senses(world), self.f1, self.target
        mv = move_until_touch(world, self.setpoint, target, self.params, motor=f1, distance=self.distance)
        t_touch = world.time
        felt = None
        if mv.touched:
            touched_at = np.asarray(senses.percept(target).centroid, dtype=float)   # the eye, at the touch
            f1.active = len(f1.perturbations)
            world.set_goal(f1.setpoint())
            n = max(1, int(round(self.hold / senses.control_dt)))
            for _ in range(n):
                world.step()
                if senses.grasped() == target:
                    break
            if senses.grasped() == target:
                if self.feel is not None:
                    felt = self.feel(senses, target, touched_at)
                world.lift_test(height=self.lift_height, duration=self.lift_duration)
        level = senses.lift_outcome(target)
        return MovementResult(level, t_touch, {"setpoint": np.asarray(self.setpoint).tolist(),
                                               "removed": f1.active >= 1},
                              _event_dicts(senses.event_reports()), mv, mv.trajectory, {"felt": felt})


@dataclass
class CausativeMovement:
    """Stage 3's movement (thesis §7.3.1): F1's posture change when the plan is on the
    other arm branch (`neurocausal.circuits.motor.posture_route`, within ``joint_limits``),
    then the waypoints, each removed when the hand reaches it (body-schema distance under
    ``removal_distance``) or after ``waypoint_timeout``; the movement ends ``after_effect``
    s after the agent recognises an effect on the attended object, or at ``timeout`` after
    the posture change. ``external(world, step)`` runs after every control step: the
    environment's own causes (a distractor's poke).

    ``recognised(senses)`` is the learner's recognition pathway watching the event reports
    (`neurocausal.causative.CausativeLearner._effect_watch`): the time (s) of its report of
    an effect that passes the attention gate, or None; it is asked only on the steps when
    new event reports came. None (no pathway): the movement runs to its timeout.

    ``path(q_from, q_to, dt)`` -> (n, 2) postures: how F1 moves from one setpoint to the next
    (a waypoint removed, the return to the goal), one posture per control step
    (`neurocausal.circuits.motor.hand_line`: the hand on a straight line); None: the setpoint
    jumps (the thesis's F1, §7.3.1)."""

    f1: object
    setpoint: np.ndarray
    target: str
    distance: object          # (q, setpoint) -> m, the body schema's hand distance
    timeout: float
    waypoint_timeout: float
    after_effect: float
    recognised: object = None     # senses -> onset (s) of a recognised effect, or None
    joint_limits: object = None   # (2, 2) rad, proprioception's range (posture_route)
    path: object = None           # (q_from, q_to, dt) -> postures between setpoints, or None: a jump

    def run(self, world, external=None) -> MovementResult:
        from neurocausal.circuits.motor import posture_route

        senses, f1 = Senses(world), self.f1
        dt = senses.control_dt
        removed_at, k, seen = [], 0, senses.n_events()
        for via, duration in posture_route(senses.joint_angles(), self.setpoint, self.joint_limits):
            g0 = senses.motor_goal().copy()
            n = max(1, int(round(duration / dt)))
            for i in range(1, n + 1):
                world.set_goal(g0 + (via - g0) * i / n)
                world.step()
                if external is not None:
                    external(world, k)
                k += 1
        world.set_goal(self.setpoint)
        t_wp, t_effect = world.time, None
        ahead = []   # the postures still to come on the way to the current setpoint
        for _ in range(max(1, int(round(self.timeout / dt)))):
            if ahead:
                world.set_goal(ahead.pop(0))
            world.step()
            if external is not None:
                external(world, k)
            k += 1
            n_now = senses.n_events()
            if t_effect is None and self.recognised is not None and n_now != seen:
                seen = n_now
                t_effect = self.recognised(senses)
            if t_effect is not None and world.time - t_effect >= self.after_effect:
                break
            if f1.active < len(f1.perturbations):
                d = self.distance(senses.joint_angles(), f1.setpoint())
                if f1.update(d) or world.time - t_wp >= self.waypoint_timeout:
                    if f1.active < len(f1.perturbations) and d > f1.params.removal_distance:
                        f1.active += 1   # given up: not reached in time
                    removed_at.append(round(world.time, 3))
                    t_wp = world.time
                    if self.path is None:
                        world.set_goal(f1.setpoint())
                    else:
                        ahead = list(self.path(senses.motor_goal(), f1.setpoint(), dt))
        touched = any(e.kind == "touch" and e.object == self.target and e.part != "arm"
                      for e in senses.hand_reports())
        return MovementResult(int(touched), world.time, {"setpoint": np.asarray(self.setpoint).tolist(),
                                                         "waypoints_removed": removed_at,
                                                         "effect_recognised_at": t_effect},
                              _event_dicts(senses.event_reports()))
