"""The sensorimotor loop (thesis §4.1.1): present an object, perceive, plan, act, learn, reset.

It binds a brain to anything that fits the small `World` protocol below (the pymunk world of
`neurocausal.worlds` does), so the core never imports the physics.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import ParameterError, check_positive


@runtime_checkable
class World(Protocol):
    """What the loop needs of a world."""

    time: float
    events: list

    def set_goal(self, q) -> None:
        """Give the spinal PID a goal motor state, (shoulder, elbow) rad."""
    def step(self):
        """Advance one control step (physics sub-steps inside)."""
    def joint_angles(self) -> np.ndarray:
        """The arm's (shoulder, elbow) angles, rad."""
    def joint_velocities(self) -> np.ndarray:
        """The arm's joint velocities, rad/s."""
    def hand_pose(self) -> np.ndarray:
        """The palm's (x, y, angle), m and rad, from the shoulder."""
    def touch_score(self, name=None) -> float:
        """How much of the hand's inner surface touches ``name`` (the best object when None), in [0, 1]."""
    def percept(self, name):
        """The visual routine's percept of ``name``: retinal centroid, area, elongation, orientation."""


@dataclass(frozen=True)
class MoveParams:
    """How long a movement may run (thesis §4.2.1: "until a state producing a reward occurs").

    timeout : s; hold_after_touch : s a movement goes on after a touch onset while waiting for
    the hand to rest on the object (a bounce that never rests is a touch with nothing to
    learn); settle_speed : rad/s and settle_error : rad, below which the arm has come to
    rest at its setpoint (the attempt ends early: nothing more will happen).
    """

    timeout: float = 2.0
    hold_after_touch: float = 0.1
    settle_speed: float = 0.05
    settle_error: float = 0.05
    min_time: float = 0.2

    def __post_init__(self):
        check_positive("MoveParams.timeout", self.timeout)
        check_positive("MoveParams.hold_after_touch", self.hold_after_touch, allow_zero=True)
        check_positive("MoveParams.settle_speed", self.settle_speed)
        check_positive("MoveParams.settle_error", self.settle_error)
        check_positive("MoveParams.min_time", self.min_time, allow_zero=True)


@dataclass
class Movement:
    """What happened during one movement."""

    touched: bool
    touch_time: float
    q_touch: np.ndarray | None
    touch_score: float
    touch_part: str
    trajectory: dict
    new_events: list
    closest: float = float("nan")


def move_until_touch(world: World, setpoint, target: str, params: MoveParams, motor=None,
                     distance=None, track_closest: bool = False) -> Movement:
    """Drive the arm toward ``setpoint`` until the hand touches ``target``, the arm settles,
    or the timeout.

    Parameters
    ----------
    world : World
    setpoint : (2,) rad
    target : str
        Name of the attended object.
    params : MoveParams
    motor : MotorCortex, optional
        If given, F1 updates the setpoint every step from ``distance(world)`` (the hand's
        distance to the perturbation's target), removing perturbations as the hand arrives.
    track_closest : bool
        Also record the hand's closest approach to the target over the movement
        (``Movement.closest``, m; needs ``world.hand_distance``).
    """
    sp = np.asarray(setpoint, dtype=float)
    world.set_goal(sp)
    n0 = len(world.events)
    dt = getattr(getattr(world, "config", None), "control_dt", 0.02)
    n_steps = max(1, int(round(params.timeout / dt)))
    t0 = world.time
    ts, qs, hs = [], [], []
    touched, t_touch, q_touch, score, part = False, float("nan"), None, 0.0, ""
    seen = n0
    closest = float("inf") if track_closest else None
    for _ in range(n_steps):
        world.step()
        q = world.joint_angles()
        ts.append(world.time)
        qs.append(q)
        hs.append(world.hand_pose())
        ev = world.events
        for e in ev[seen:]:
            # A touch of the hand (not an arm link hitting the object); the world finds its
            # onset at physics sub-step resolution, so brief contacts are not missed.
            if e.kind == "touch" and e.object == target and e.part != "arm" and not touched:
                touched, t_touch, part = True, e.time, e.part
        seen = len(ev)
        # The posture to learn is one with the hand resting on the object at the end of a
        # control step, not the first instant of a contact: a brief bounce leaves the hand
        # off the object, and a goal at a contact's onset is reproduced just short of the
        # surface (measured, rate twin, 4 seeds: 94 % test success, against 99 % below).
        if touched and _hand_on(world, target):
            q_touch = q.copy()
            score = float(world.touch_score(target))
            break
        if closest is not None:
            closest = min(closest, float(world.hand_distance(target)))
        if touched and world.time - t_touch > params.hold_after_touch:
            break   # touched, but the hand did not stay on the object
        if motor is not None and distance is not None and motor.update(distance(world)):
            sp = motor.setpoint()
            world.set_goal(sp)
        if (world.time - t0 >= params.min_time and np.max(np.abs(world.joint_velocities())) < params.settle_speed
                and np.max(np.abs(q - world.goal if hasattr(world, "goal") else q - sp)) < params.settle_error):
            break
    traj = {"t": np.array(ts), "q": np.array(qs).reshape(-1, 2), "hand": np.array(hs).reshape(-1, 3)}
    return Movement(touched, t_touch, q_touch, score, part, traj, list(world.events[n0:]),
                    0.0 if touched else (closest if closest is not None else float("nan")))


def _hand_on(world, target: str) -> bool:
    """The palm or a finger is in contact with ``target`` at the end of this control step."""
    contacts = world.contacts() if hasattr(world, "contacts") else {}
    return any(obj == target and part in ("palm", "inner_finger", "finger") for obj, part in contacts)


def uniform_goal(limits, rng: np.random.Generator) -> np.ndarray:
    """Motor babbling: a goal drawn uniformly within the joint limits (thesis §4.2.3).

    Parameters
    ----------
    limits : array_like, shape (2, 2)
        (shoulder, elbow) x (low, high), rad.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (2,)
    """
    lim = np.asarray(limits, dtype=float)
    if lim.shape != (2, 2):
        raise ParameterError("limits", limits, "a (2, 2) array of (low, high) rows")
    return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random(2)
