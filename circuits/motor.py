"""F1, primary motor cortex: the goal motor state (and its perturbation) to the spinal
setpoint (thesis §3.2.3, §3.4.1, §4.3.2).

F1 holds the goal that the reach map proposed and sends it to the spinal PID. In the grasp
and causative stages it adds the perturbation from F5 at movement onset and removes it when
the hand comes within ``removal_distance`` of the object (§4.3.2), so the hand approaches on
a curved path; trajectories are never precomputed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_positive


@dataclass(frozen=True)
class MotorParams:
    """removal_distance : m, hand-object distance at which a perturbation is removed (§4.3.2)."""

    removal_distance: float = 0.05

    def __post_init__(self):
        check_positive("MotorParams.removal_distance", self.removal_distance)


class MotorCortex:
    """F1: holds the goal and the active perturbation; computes the setpoint.

    Attributes
    ----------
    probeable : ("setpoint", "perturbation_active")
    """

    area = "F1"
    probeable = ("setpoint", "perturbation_active")

    def __init__(self, params: MotorParams | None = None):
        self.params = params or MotorParams()
        self.goal = None
        self.perturbations: list = []
        self.active = 0  # index of the perturbation being applied; == len() when none left

    def start(self, goal, perturbations=()) -> np.ndarray:
        """Movement onset: hold ``goal`` (rad, (2,)) and the perturbations to apply in order."""
        g = np.asarray(goal, dtype=float)
        if g.shape != (2,) or not np.all(np.isfinite(g)):
            raise ParameterError("MotorCortex.goal", goal, "a finite (shoulder, elbow) pair in rad")
        self.goal = g
        self.perturbations = [np.asarray(p, dtype=float) for p in perturbations]
        self.active = 0
        return self.setpoint()

    def setpoint(self) -> np.ndarray:
        """The goal plus the active perturbation, if any."""
        if self.goal is None:
            raise ParameterError("MotorCortex.goal", None, "set by start() before the movement")
        if self.active < len(self.perturbations):
            return self.goal + self.perturbations[self.active]
        return self.goal.copy()

    def update(self, distance_to_target: float) -> bool:
        """Remove the active perturbation once the hand is within the removal distance of its
        target; returns True when the setpoint changed."""
        if self.active < len(self.perturbations) and distance_to_target <= self.params.removal_distance:
            self.active += 1
            return True
        return False
