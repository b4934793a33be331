"""The arm, the hand and the PID "spinal" controller (thesis §3.2.3, §4.1, §4.2).

Bodies (pymunk): upper arm (pivoted on the shoulder), forearm (pivoted on the elbow; the
palm is a plate at its distal end, perpendicular to it) and two fingers pivoted at the
palm's edges. Each body's local origin is its proximal joint and its local +x runs along the
link, so joint angles are read straight from body angles.

The joints are torque-driven by one PID per joint; the fingers are driven by a velocity
motor with a limited torque between an open and a closed stop (the palmar reflex closes them,
§4.1). Chipmunk clears torques after each step, so the controller is applied every physics
sub-step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk

from neurocausal.errors import ParameterError, check_positive, check_range

from .kinematics import ArmGeometry

# Collision categories (bit masks).
CAT_ARM = 0b0001
CAT_OBJECT = 0b0010
CAT_SHELF = 0b0100
CAT_TABLE = 0b1000
ARM_GROUP = 1  # all arm shapes share a group: no self-collision
# Collision types (pymunk handler keys, no effect on the physics): the World's begin/separate
# handler on (CT_ARM, CT_OBJECT) marks the physics sub-steps where a touch can start or end.
CT_ARM = 1
CT_OBJECT = 2


@dataclass(frozen=True)
class HandConfig:
    """Palm and fingers (thesis §4.1: the palmar reflex; §4.3.4: grasp).

    Parameters
    ----------
    palm_half_width : float
        Half the palm width, m; the fingers are pivoted at its ends.
    palm_radius : float
        Half-thickness of the palm plate, m.
    finger_length, finger_radius : float
        m.
    finger_mass, palm_mass : float
        kg.
    open_angle, closed_angle : float
        Finger stops, rad, measured inward from the forearm direction (open < 0 splays).
    close_speed : float
        Finger motor speed, rad/s.
    grip_torque : float
        Maximum finger motor torque, N m.
    friction : float
        Coulomb friction of hand surfaces.
    """

    palm_half_width: float = 0.035  # m
    palm_radius: float = 0.008  # m
    finger_length: float = 0.055  # m
    finger_radius: float = 0.005  # m
    finger_mass: float = 0.02  # kg
    palm_mass: float = 0.10  # kg
    open_angle: float = -0.25  # rad (splayed outward)
    closed_angle: float = 0.9  # rad
    close_speed: float = 8.0  # rad/s
    grip_torque: float = 0.4  # N m
    friction: float = 1.0

    def __post_init__(self):
        for name in ("palm_half_width", "palm_radius", "finger_length", "finger_radius", "finger_mass",
                     "palm_mass", "close_speed", "grip_torque"):
            check_positive(f"HandConfig.{name}", getattr(self, name))
        check_range("HandConfig.open_angle", self.open_angle, -1.5, 0.5)
        check_range("HandConfig.closed_angle", self.closed_angle, self.open_angle + 0.1, 1.6)
        check_range("HandConfig.friction", self.friction, 0.0, 5.0)


@dataclass(frozen=True)
class ArmConfig:
    """Masses, link radii, torque limits and PID tuning of the arm (thesis §3.2.3).

    The PID gains are not given directly: they are scaled to each joint's inertia ``I`` (the
    measured NaN pitfall of DESIGN.md) from a natural frequency and a damping ratio,
    ``Kp = I wn^2``, ``Kd = 2 zeta wn I``, ``Ki = Kp / integral_time``. With the defaults
    ``Kd dt / I = 2 zeta wn dt`` is about 0.2 at dt = 4 ms, far below the instability near 1.

    Parameters
    ----------
    geometry : ArmGeometry
    upper_mass, fore_mass : float
        kg.
    upper_radius, fore_radius : float
        Link half-thickness, m.
    torque_limits : tuple of float
        (shoulder, elbow) maximum |torque|, N m.
    natural_frequency : float
        wn, rad/s.
    damping_ratio : float
        zeta.
    integral_time : float
        s; the integral term removes the gravity offset on this time scale.
    integral_limit : float
        Fraction of the torque limit the integral term may contribute (anti-windup). Kept
        small so a goal just inside an object does not wind up into a hard push (a light
        touch must not squash or bend).
    gravity_compensation : bool
        Add the arm's own gravity torque (from the link masses) as a feed-forward term, as
        the spinal level does; the PID then only corrects errors.
    """

    geometry: ArmGeometry = field(default_factory=ArmGeometry)
    upper_mass: float = 0.5  # kg
    fore_mass: float = 0.35  # kg
    upper_radius: float = 0.02  # m
    fore_radius: float = 0.016  # m
    torque_limits: tuple = (10.0, 6.0)  # N m
    natural_frequency: float = 18.0  # rad/s
    damping_ratio: float = 1.0
    integral_time: float = 0.25  # s
    integral_limit: float = 0.15  # fraction of the torque limit
    gravity_compensation: bool = True
    friction: float = 0.6

    def __post_init__(self):
        if not isinstance(self.geometry, ArmGeometry):
            raise ParameterError("ArmConfig.geometry", self.geometry, "an ArmGeometry")
        for name in ("upper_mass", "fore_mass", "upper_radius", "fore_radius", "natural_frequency",
                     "damping_ratio", "integral_time"):
            check_positive(f"ArmConfig.{name}", getattr(self, name))
        check_range("ArmConfig.integral_limit", self.integral_limit, 0.0, 1.0)
        check_range("ArmConfig.friction", self.friction, 0.0, 5.0)
        tl = self.torque_limits
        if not (isinstance(tl, (tuple, list)) and len(tl) == 2):
            raise ParameterError("ArmConfig.torque_limits", tl, "a (shoulder, elbow) pair of numbers > 0")
        object.__setattr__(self, "torque_limits", (check_positive("ArmConfig.torque_limits[0]", tl[0]),
                                                   check_positive("ArmConfig.torque_limits[1]", tl[1])))


class Arm:
    """The arm's bodies, shapes and joints in one pymunk Space, and its proprioception.

    Parameters
    ----------
    space : pymunk.Space
    config : ArmConfig
    hand : HandConfig
    q0 : array_like
        Initial motor state, rad.
    """

    def __init__(self, space: pymunk.Space, config: ArmConfig, hand: HandConfig, q0):
        self.config, self.hand_config = config, hand
        g = config.geometry
        l1, l2 = g.upper_length, g.fore_length
        q1, q2 = float(q0[0]), float(q0[1])
        arm_filter = pymunk.ShapeFilter(group=ARM_GROUP, categories=CAT_ARM, mask=CAT_OBJECT | CAT_TABLE)
        static = space.static_body

        self.upper = pymunk.Body()
        self.upper.position = (0.0, 0.0)
        self.upper.angle = q1
        s_up = pymunk.Segment(self.upper, (0, 0), (l1, 0), config.upper_radius)
        s_up.mass = config.upper_mass

        self.fore = pymunk.Body()
        self.fore.position = (l1 * math.cos(q1), l1 * math.sin(q1))
        self.fore.angle = q1 + q2
        s_fore = pymunk.Segment(self.fore, (0, 0), (l2 - hand.palm_radius, 0), config.fore_radius)
        s_fore.mass = config.fore_mass
        hw = hand.palm_half_width
        self.palm = pymunk.Segment(self.fore, (l2, -hw), (l2, hw), hand.palm_radius)
        self.palm.mass = hand.palm_mass

        # Fingers: +1 = left (at +hw, closes clockwise), -1 = right.
        self.fingers = []
        self.finger_shapes = []
        self.finger_motors = []
        for side in (+1, -1):
            b = pymunk.Body()
            b.position = self.fore.local_to_world((l2, side * hw))
            b.angle = q1 + q2
            s = pymunk.Segment(b, (0, 0), (hand.finger_length, 0), hand.finger_radius)
            s.mass = hand.finger_mass
            pivot = pymunk.PivotJoint(self.fore, b, (l2, side * hw), (0, 0))
            # Relative angle b.angle - fore.angle; inward is -side.
            lo, hi = sorted((-side * hand.open_angle, -side * hand.closed_angle))
            limit = pymunk.RotaryLimitJoint(self.fore, b, lo, hi)
            motor = pymunk.SimpleMotor(self.fore, b, 0.0)
            motor.max_force = hand.grip_torque
            space.add(b, s, pivot, limit, motor)
            self.fingers.append(b)
            self.finger_shapes.append(s)
            self.finger_motors.append(motor)
        self.sides = (+1, -1)

        for s in (s_up, s_fore, self.palm, *self.finger_shapes):
            s.filter = arm_filter
            s.collision_type = CT_ARM
            s.friction = hand.friction if s in (self.palm, *self.finger_shapes) else config.friction
        self.link_shapes = (s_up, s_fore)  # the "arm" touch part: no reflex, no touch score
        self.hand_shapes = (self.palm, *self.finger_shapes)  # what touches (thesis §4.1)

        shoulder = pymunk.PivotJoint(static, self.upper, (0, 0), (0, 0))
        shoulder_lim = pymunk.RotaryLimitJoint(static, self.upper, *g.shoulder_limits)
        elbow = pymunk.PivotJoint(self.upper, self.fore, (l1, 0), (0, 0))
        elbow_lim = pymunk.RotaryLimitJoint(self.upper, self.fore, *g.elbow_limits)
        space.add(self.upper, s_up, self.fore, s_fore, self.palm, shoulder, shoulder_lim, elbow, elbow_lim)
        # Open the fingers (motor drives toward the open stop).
        self.set_fingers(closed=False)

        # Joint inertias for gain scaling: the whole arm about the shoulder (elbow straight,
        # the largest), the forearm + hand about the elbow.
        fore_bodies = (self.fore, *self.fingers)
        i_elbow = sum(b.moment + b.mass * (b.local_to_world(b.center_of_gravity) - self.fore.position).length_squared
                      for b in fore_bodies)
        m_fore = sum(b.mass for b in fore_bodies)
        cog_fore = sum(((b.local_to_world(b.center_of_gravity) - self.fore.position).length * b.mass
                        for b in fore_bodies)) / m_fore
        i_shoulder = (self.upper.moment + self.upper.mass * (l1 / 2) ** 2
                      + i_elbow + m_fore * (l1 ** 2 + 2 * l1 * cog_fore))
        self.inertia = np.array([i_shoulder, i_elbow])
        # Gravity feed-forward: tau_g1 = g (a1 cos q1 + b cos(q1 + q2)), tau_g2 = g b cos(q1 + q2)
        # with a1 = m_upper c_upper + m_fore L1 and b = m_fore c_fore (fingers straight).
        c_up = (self.upper.center_of_gravity.x if self.upper.mass else l1 / 2)
        self.gravity_moments = (self.upper.mass * c_up + m_fore * l1, m_fore * cog_fore)

    def set_fingers(self, closed: bool) -> None:
        """Drive the fingers toward the closed (or open) stop at the configured speed."""
        speed = self.hand_config.close_speed
        for side, motor in zip(self.sides, self.finger_motors):
            # Chipmunk's SimpleMotor drives b.w - a.w to -rate; inward for a finger is -side.
            motor.rate = (side * speed) if closed else (-side * speed)

    def finger_angles(self) -> np.ndarray:
        """Inward finger angles relative to the forearm, rad (0 = straight, + = closing)."""
        fa = self.fore.angle
        return np.array([-side * (b.angle - fa) for side, b in zip(self.sides, self.fingers)])

    def bodies(self):
        return (self.upper, self.fore, *self.fingers)


class PID:
    """One PID per joint, torque-limited, on (2,) arrays (thesis §3.2.3).

    ``tau = clip(Kp e + Ki int(e) - Kd dq, -tau_max, tau_max)`` with ``e = goal - q``; the
    derivative acts on the measured velocity (no kick when the goal jumps) and the integral
    is clamped to ``integral_limit * tau_max`` (anti-windup).
    """

    def __init__(self, config: ArmConfig, inertia: np.ndarray):
        wn, zeta = config.natural_frequency, config.damping_ratio
        self.kp = inertia * wn * wn
        self.kd = 2.0 * zeta * wn * inertia
        self.ki = self.kp / config.integral_time
        self.tau_max = np.array(config.torque_limits, dtype=float)
        self.i_max = config.integral_limit * self.tau_max / np.maximum(self.ki, 1e-12)
        self.integral = np.zeros(2)
        # Python floats for the hot loop: with two joints, float arithmetic is several times
        # faster than numpy ufunc dispatch (measured: it dominated a physics step).
        self._p = tuple(float(v) for v in (*self.kp, *self.kd, *self.ki, *self.tau_max, *self.i_max))

    def reset(self):
        self.integral[:] = 0.0

    def torques(self, q, dq, goal, dt):
        """Vectorised PID: torque for each joint (N m)."""
        e = goal - q
        self.integral = np.clip(self.integral + e * dt, -self.i_max, self.i_max)
        tau = self.kp * e + self.ki * self.integral - self.kd * dq
        return np.clip(tau, -self.tau_max, self.tau_max)
