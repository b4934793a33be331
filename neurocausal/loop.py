"""The sensorimotor loop's vocabulary (thesis §4.1.1): the `World` protocol, how long a
movement may run (`MoveParams`), what a movement did (`Movement`), motor babbling.

The trial itself is `neurocausal.trial.run_trial`; the movements are in
`neurocausal.movement`. The core binds a brain to anything that fits the small `World`
protocol below (the pymunk world of `neurocausal.worlds` does), so it never imports the
physics.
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
    def hand_percept(self) -> np.ndarray:
        """Where the eye sees the palm, retinal coordinates (NaN out of view)."""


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


# The reach itself lives with the other movement programs (one place for each thing).
from .movement import move_until_touch  # noqa: E402,F401
