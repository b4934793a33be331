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


REMOVAL_RULES = ("object", "via")


@dataclass(frozen=True)
class MotorParams:
    """F1 parameters (thesis §4.3.2).

    removal_distance : m, the distance at which a perturbation is removed (§4.3.2).
    removal : "object" | "via", what that distance is measured to.
        ``"object"`` (thesis §4.3.2): the hand's distance to the object's surface.
        ``"via"``: the hand's distance to the perturbed goal's hand position, the via point
        the perturbation sends the hand to (the movement's sub-goal is reached, so it is
        dropped). Measured (`neurocausal.grasp`, stage 2): with ``"object"`` the fingers,
        5.5 cm ahead of the palm, come within the distance while the hand still sweeps
        sideways past the object, so below the shoulder almost no perturbation grasps (0-3
        stable of 81 sampled per placement); a via point 6-12 cm back along the grasp
        posture's forearm axis, dropped at 1-3 cm, grasps stably at all 12 placements
        tested. The caller measures the distance (`update`); F1 knows no world.
    """

    removal_distance: float = 0.05
    removal: str = "object"

    def __post_init__(self):
        check_positive("MotorParams.removal_distance", self.removal_distance)
        if self.removal not in REMOVAL_RULES:
            raise ParameterError("MotorParams.removal", self.removal, f"one of {REMOVAL_RULES}")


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
        target (the object or the via point, ``params.removal``, measured by the caller);
        returns True when the setpoint changed."""
        if self.active < len(self.perturbations) and distance_to_target <= self.params.removal_distance:
            self.active += 1
            return True
        return False
