"""Planar two-link kinematics of the arm (thesis §3.2.2).

The frame is centred on the shoulder joint: x points forward (away from the body), y up,
metres and radians. ``q = (q1, q2)``: q1 is the angle of the upper arm from +x
(counter-clockwise), q2 the elbow angle of the forearm relative to the upper arm. The hand
point is the palm centre at the distal end of the forearm; the palm faces along the forearm
(there is no wrist joint), so the hand orientation is ``q1 + q2``.

The *goal motor state* of the thesis is a ``q``; many goal motor states give one hand
position (here two: elbow up, ``q2 < 0``, and elbow down, ``q2 > 0``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_positive

ELBOWS = ("up", "down")


@dataclass(frozen=True)
class ArmGeometry:
    """Link lengths and joint limits of the two-link arm (thesis §3.2.1, §4.2).

    Parameters
    ----------
    upper_length : float
        Shoulder to elbow, m.
    fore_length : float
        Elbow to palm centre, m.
    shoulder_limits : tuple of float
        (low, high) of q1, rad.
    elbow_limits : tuple of float
        (low, high) of q2, rad. Both signs are allowed so that both IK branches exist.
    """

    upper_length: float = 0.30  # m
    fore_length: float = 0.25  # m, elbow to palm centre
    shoulder_limits: tuple = (-2.2, 2.0)  # rad (about -126 deg .. 115 deg)
    elbow_limits: tuple = (-2.6, 2.6)  # rad (about +-149 deg)

    def __post_init__(self):
        check_positive("ArmGeometry.upper_length", self.upper_length)
        check_positive("ArmGeometry.fore_length", self.fore_length)
        for name in ("shoulder_limits", "elbow_limits"):
            lim = getattr(self, name)
            ok = (
                isinstance(lim, (tuple, list))
                and len(lim) == 2
                and all(isinstance(v, (int, float)) and math.isfinite(v) for v in lim)
                and lim[0] < lim[1]
                and -math.pi <= lim[0]
                and lim[1] <= math.pi
            )
            if not ok:
                raise ParameterError(f"ArmGeometry.{name}", lim, "a (low, high) pair with -pi <= low < high <= pi")
            object.__setattr__(self, name, (float(lim[0]), float(lim[1])))

    @property
    def reach(self) -> float:
        """Maximum distance of the palm centre from the shoulder, m."""
        return self.upper_length + self.fore_length

    @property
    def limits(self) -> np.ndarray:
        """Joint limits as a (2, 2) array: rows (shoulder, elbow), columns (low, high)."""
        return np.array([self.shoulder_limits, self.elbow_limits], dtype=float)

    def clip(self, q) -> np.ndarray:
        """Clip a motor state to the joint limits."""
        lim = self.limits
        return np.clip(np.asarray(q, dtype=float), lim[:, 0], lim[:, 1])

    def within_limits(self, q) -> bool:
        lim = self.limits
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1]))


DEFAULT_GEOMETRY = ArmGeometry()


def forward(q, geometry: ArmGeometry = DEFAULT_GEOMETRY, extension: float = 0.0) -> np.ndarray:
    """Palm-centre position for motor state ``q``.

    ``x = L1 cos q1 + L2' cos(q1 + q2)``, ``y = L1 sin q1 + L2' sin(q1 + q2)`` with
    ``L2' = L2 + extension`` (an extension along the forearm names a point in front of the
    palm, e.g. the centre of an object the palm touches).
    """
    q1, q2 = float(q[0]), float(q[1])
    l1, l2 = geometry.upper_length, geometry.fore_length + extension
    return np.array([l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l1 * math.sin(q1) + l2 * math.sin(q1 + q2)])


def elbow_position(q, geometry: ArmGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Elbow position for motor state ``q``, m."""
    return geometry.upper_length * np.array([math.cos(q[0]), math.sin(q[0])])


def inverse(xy, elbow: str = "down", geometry: ArmGeometry = DEFAULT_GEOMETRY, extension: float = 0.0):
    """Analytic inverse kinematics (thesis §3.2.2): the motor state that puts the palm centre
    (or the point ``extension`` in front of it, along the forearm) at ``xy``.

    Parameters
    ----------
    xy : array_like, shape (2,)
        Target, m, shoulder frame.
    elbow : {"up", "down"}
        The branch: ``"up"`` has the elbow above the shoulder-target line (q2 < 0).
    extension : float
        Distance in front of the palm centre along the forearm, m.

    Returns
    -------
    numpy.ndarray of shape (2,) or None
        None when the target is out of reach or the solution breaks a joint limit.
    """
    if elbow not in ELBOWS:
        raise ParameterError("inverse.elbow", elbow, f"one of {ELBOWS}")
    x, y = float(xy[0]), float(xy[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ParameterError("inverse.xy", xy, "finite coordinates")
    l1, l2 = geometry.upper_length, geometry.fore_length + extension
    r2 = x * x + y * y
    c2 = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if c2 > 1.0 or c2 < -1.0:
        return None
    q2 = math.acos(c2) * (1.0 if elbow == "down" else -1.0)
    q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    q1 = (q1 + math.pi) % (2 * math.pi) - math.pi
    q = np.array([q1, q2])
    return q if geometry.within_limits(q) else None


def inverse_any(xy, prefer: str = "down", geometry: ArmGeometry = DEFAULT_GEOMETRY, extension: float = 0.0):
    """`inverse` on the preferred branch, else the other one; None if neither exists."""
    other = "up" if prefer == "down" else "down"
    for e in (prefer, other):
        q = inverse(xy, e, geometry, extension)
        if q is not None:
            return q
    return None
