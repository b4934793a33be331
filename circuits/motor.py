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
        dropped; with ``"object"`` the fingers, 5.5 cm ahead of the palm, come within the
        distance while the hand still sweeps past the object; measurements:
        see docs/notes/2026-12-17-docstring-history.md).
        The caller measures the distance (`update`); F1 knows no world.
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


def hand_line(body, q_from, q_to, speed: float, dt: float, joint_limits=None) -> np.ndarray:
    """F1's change from one setpoint to the next as a virtual trajectory (an
    equilibrium-point path: Flash & Hogan 1985): one posture per control step of ``dt`` s that
    moves the hand, as the learned body schema ``body`` predicts it, along the straight line
    from where ``q_from`` puts it to where ``q_to`` puts it, at ``speed`` retinal units/s
    (reaching hands move on nearly straight paths, Morasso 1981). A jumped setpoint leaves
    the path to the arm's joint dynamics instead: with the fingers on a lever's end, the
    hand can rise off it on the way (docs/notes/2026-12-22-hand-line.md).

    Each posture is the schema's inverse (`BodySchema.inverse`) from the previous one, on
    ``q_to``'s arm branch; where there is none (the point out of reach) it is interpolated in
    joint space. The last posture is ``q_to`` itself; ``joint_limits`` (2, 2) clip.

    Returns
    -------
    (n, 2) array of postures, rad, n >= 1
    """
    check_positive("hand_line.speed", speed)
    check_positive("hand_line.dt", dt)
    a, b = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    if a.shape != (2,) or b.shape != (2,) or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ParameterError("hand_line.q", (q_from, q_to), "two finite (shoulder, elbow) pairs in rad")
    h0, h1 = body.forward(a), body.forward(b)
    n = max(1, int(np.ceil(float(np.hypot(*(h1 - h0))) / (speed * dt))))
    out, q = np.empty((n, 2)), a
    for i in range(1, n):
        s = i / n
        qi = body.inverse(h0 + (h1 - h0) * s, q, elbow_sign=b[1])
        q = a + (b - a) * s if qi is None else qi
        out[i - 1] = q
    out[-1] = b
    if joint_limits is not None:
        lim = np.asarray(joint_limits, dtype=float)
        out = np.clip(out, lim[:, 0], lim[:, 1])
    return out


# F1's branch-change synergy: how far toward the elbow's stop the arm folds (a fraction of
# the way from straight to the limit on its branch) and how fast the ramps between the via
# postures go. Generic motor constants of the arm's own range, not of any object's place.
FOLD_FRACTION = 0.9
RAMP_SPEED = 4.5      # rad/s, the largest joint's change per second along a ramp
RAMP_MIN = 0.2        # s, the shortest ramp


def posture_route(q_now, q_target, joint_limits, fold: float = FOLD_FRACTION, speed: float = RAMP_SPEED,
                  min_duration: float = RAMP_MIN) -> list:
    """F1's posture change (an innate, generic motor synergy, not learned): the via
    postures, each with the time (s) to ramp to it, that take the arm from ``q_now`` onto
    the branch of ``q_target`` (the sign of the elbow angle); empty when both are on one
    branch.

    The route is made of the current posture, the target posture and the joint limits
    (proprioception's range) only: (1) fold the elbow to ``fold`` of the way to its stop on
    the current branch, at the current shoulder angle (folded, the hand is close to the
    shoulder and sweeps little of the workspace); (2) rotate the shoulder, folded, to the
    target's shoulder angle; (3) unfold the elbow through the straight arm (the only way
    between the branches within an elbow range that does not reach +-pi) onto the other
    branch, to the target's elbow angle. Each ramp lasts its largest joint change over
    ``speed``, at least ``min_duration``: ramped, not jumped (a saturated swing of the
    folded arm overshoots).

    Parameters
    ----------
    q_now, q_target : array_like (2,), rad (shoulder, elbow)
    joint_limits : array_like (2, 2), rad
        Rows (shoulder, elbow), columns (low, high); the elbow's range must hold both signs.
    fold : float in (0, 1]
    speed : float > 0, rad/s; min_duration : float >= 0, s

    Returns
    -------
    list of (posture (2,) rad, duration s)
    """
    a, b = np.asarray(q_now, dtype=float), np.asarray(q_target, dtype=float)
    if a.shape != (2,) or b.shape != (2,) or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ParameterError("posture_route.q", (q_now, q_target), "two finite (shoulder, elbow) pairs in rad")
    lim = np.asarray(joint_limits, dtype=float)
    if lim.shape != (2, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]) \
            or not lim[1, 0] < 0.0 < lim[1, 1]:
        raise ParameterError("posture_route.joint_limits", joint_limits,
                             "a (2, 2) array of (low, high) rows, the elbow's holding both signs")
    if not 0.0 < fold <= 1.0:
        raise ParameterError("posture_route.fold", fold, "in (0, 1]")
    check_positive("posture_route.speed", speed)
    check_positive("posture_route.min_duration", min_duration, allow_zero=True)
    s_now = 1.0 if a[1] >= 0 else -1.0
    s_target = 1.0 if b[1] >= 0 else -1.0
    if s_now == s_target:
        return []
    a, b = np.clip(a, lim[:, 0], lim[:, 1]), np.clip(b, lim[:, 0], lim[:, 1])
    folded = fold * (lim[1, 1] if s_now > 0 else lim[1, 0])
    vias = [np.array([a[0], folded]), np.array([b[0], folded]), b.copy()]
    route, prev = [], a
    for v in vias:
        route.append((v, float(max(min_duration, np.max(np.abs(v - prev)) / speed))))
        prev = v
    return route
