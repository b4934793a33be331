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

    def set_goal(self, q) -> None: ...
    def step(self): ...
    def joint_angles(self) -> np.ndarray: ...
    def joint_velocities(self) -> np.ndarray: ...
    def hand_pose(self) -> np.ndarray: ...
    def touch_score(self, name=None) -> float: ...
    def percept(self, name): ...


@dataclass(frozen=True)
class MoveParams:
    """How long a movement may run (thesis §4.2.1: "until a state producing a reward occurs").

    timeout : s; settle_speed : rad/s and settle_error : rad, below which the arm has come to
    rest at its setpoint (the attempt ends early: nothing more will happen).
    """

    timeout: float = 2.0
    settle_speed: float = 0.05
    settle_error: float = 0.05
    min_time: float = 0.2

    def __post_init__(self):
        check_positive("MoveParams.timeout", self.timeout)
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


def move_until_touch(world: World, setpoint, target: str, params: MoveParams, motor=None,
                     distance=None) -> Movement:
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
    for _ in range(n_steps):
        world.step()
        q = world.joint_angles()
        ts.append(world.time)
        qs.append(q)
        hs.append(world.hand_pose())
        ev = world.events
        for e in ev[seen:]:
            # A touch of the hand (not an arm link hitting the object), stamped by the world
            # at the physics sub-step where it began, with the posture and score of then.
            if e.kind == "touch" and e.object == target and e.part != "arm" and not touched:
                touched, t_touch, part = True, e.time, e.part
                q_touch = np.asarray(e.q, dtype=float) if getattr(e, "q", None) is not None else q.copy()
                score = float(e.value)
        seen = len(ev)
        if touched:
            break
        if motor is not None and distance is not None and motor.update(distance(world)):
            sp = motor.setpoint()
            world.set_goal(sp)
        if (world.time - t0 >= params.min_time and np.max(np.abs(world.joint_velocities())) < params.settle_speed
                and np.max(np.abs(q - world.goal if hasattr(world, "goal") else q - sp)) < params.settle_error):
            break
    traj = {"t": np.array(ts), "q": np.array(qs).reshape(-1, 2), "hand": np.array(hs).reshape(-1, 3)}
    return Movement(touched, t_touch, q_touch, score, part, traj, list(world.events[n0:]))


def uniform_goal(limits, rng: np.random.Generator) -> np.ndarray:
    """Motor babbling: a goal drawn uniformly within the joint limits (thesis §4.2.3)."""
    lim = np.asarray(limits, dtype=float)
    if lim.shape != (2, 2):
        raise ParameterError("limits", limits, "a (2, 2) array of (low, high) rows")
    return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random(2)
