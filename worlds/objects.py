"""Objects with motor affordances and their event detectors (thesis §4.3.4, §5.1.5).

- `Tube`: a horizontal tube seen end-on (a disc) resting in a shallow V cradle; graspable.
- `Squashable`: two plates held apart by a spring, sliding along a groove (fig 5.2). A
  *squash* event when the gap falls below a threshold.
- `Lever`: a rod pivoted on a fixed box, held level by a torsion spring (fig 5.3). A *bend*
  event when it turns past an angle, up (+1) or down (-1).

Each object's detector reads the physics (the "oracle" of the event-recognition module).
A *placement* ``(x, y)`` is the object's reference point in the shoulder frame: the tube's
centre, the point midway between the squashable's plates, the lever's pivot. Each object
stands on its own static shelf (the lever's box is its shelf); shelves collide with objects
only, so the arm may pass through them and every side of an object can be reached.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from neurocausal.errors import check_positive, check_range

from .arm import CAT_ARM, CAT_OBJECT, CAT_SHELF, CAT_TABLE

KINDS = ("tube", "squashable", "lever")
# s: an effect (squash, bend) is reported when the object stops deforming, at most this long
# after it crossed its threshold (its extent is then known: how complete the effect was)
EFFECT_SETTLE = 0.1

_OBJ_MASK = CAT_ARM | CAT_OBJECT | CAT_SHELF | CAT_TABLE
_SHELF_FILTER = pymunk.ShapeFilter(categories=CAT_SHELF, mask=CAT_OBJECT)


@dataclass(frozen=True)
class TubeConfig:
    """A graspable tube (thesis §4.3.4, §5.1.5), seen end-on.

    radius : m; mass : kg; cradle_angle : rad, slope of the V cradle that stops it rolling.
    """

    radius: float = 0.02  # m
    mass: float = 0.05  # kg
    friction: float = 1.0
    cradle_angle: float = 0.35  # rad

    def __post_init__(self):
        check_positive("TubeConfig.radius", self.radius)
        check_positive("TubeConfig.mass", self.mass)
        check_range("TubeConfig.friction", self.friction, 0.0, 5.0)
        check_range("TubeConfig.cradle_angle", self.cradle_angle, 0.0, 1.2)


@dataclass(frozen=True)
class SquashableConfig:
    """Two plates held apart by a spring (thesis §5.1.5, fig 5.2).

    A squash is the gap between the plate centres falling below ``squash_fraction`` of its
    rest value. The stiffness sets the force needed: about ``k (1 - squash_fraction) gap``,
    6 N with the defaults, several times what a touch (goal on the surface) applies.
    """

    half_width: float = 0.045  # m
    thickness: float = 0.01  # m
    gap: float = 0.045  # m, rest distance between plate centres
    stiffness: float = 250.0  # N/m
    damping: float = 3.0  # N s/m
    squash_fraction: float = 0.5  # squash when gap < fraction * rest gap
    bottom_mass: float = 0.15  # kg
    top_mass: float = 0.04  # kg
    friction: float = 0.8

    def __post_init__(self):
        for n in ("half_width", "thickness", "gap", "stiffness", "bottom_mass", "top_mass"):
            check_positive(f"SquashableConfig.{n}", getattr(self, n))
        check_positive("SquashableConfig.damping", self.damping, allow_zero=True)
        check_range("SquashableConfig.squash_fraction", self.squash_fraction, 0.05, 0.95)
        check_range("SquashableConfig.friction", self.friction, 0.0, 5.0)
        if self.squash_fraction * self.gap <= self.thickness:
            from neurocausal.errors import ParameterError

            raise ParameterError("SquashableConfig.squash_fraction", self.squash_fraction,
                                 f"> thickness / gap = {self.thickness / self.gap:.3g} (the plates touch first)")


@dataclass(frozen=True)
class LeverConfig:
    """A rod pivoted on a fixed box (thesis §5.1.5, fig 5.3); it points toward the body (-x).

    The torsion spring holds it level; the force at the end needed to reach the bend angle is
    about ``stiffness * bend_angle / length``, 4.7 N with the defaults.
    """

    length: float = 0.12  # m, pivot to end
    radius: float = 0.006  # m
    mass: float = 0.05  # kg
    box_half: float = 0.02  # m
    stiffness: float = 1.6  # N m / rad
    damping: float = 0.02  # N m s / rad
    bend_angle: float = 0.35  # rad (20 deg)
    max_angle: float = 0.9  # rad, mechanical stop
    friction: float = 0.8

    def __post_init__(self):
        for n in ("length", "radius", "mass", "box_half", "stiffness"):
            check_positive(f"LeverConfig.{n}", getattr(self, n))
        check_positive("LeverConfig.damping", self.damping, allow_zero=True)
        check_range("LeverConfig.bend_angle", self.bend_angle, 0.05, 1.2)
        check_range("LeverConfig.max_angle", self.max_angle, self.bend_angle + 0.05, 1.5)
        check_range("LeverConfig.friction", self.friction, 0.0, 5.0)


class WorldObject:
    """Base: an object's bodies and shapes in a Space and its event detector.

    Attributes
    ----------
    name, kind : str
    shapes : list of pymunk.Shape
        The visible shapes (rendered by the camera), excluding the shelf.
    bodies : list of pymunk.Body
        Its dynamic bodies.
    """

    kind = ""
    graspable = False

    def __init__(self, name: str, group: int):
        self.name = name
        self.filter = pymunk.ShapeFilter(group=group, categories=CAT_OBJECT, mask=_OBJ_MASK)
        self.shapes: list = []
        self.bodies: list = []
        self.static_shapes: list = []  # shelves (drawn, not seen by the camera)

    @staticmethod
    def key_points(cfg, xy) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    def detect(self, time: float):
        """Return a list of (kind, part, value, extent) events that happened in this step;
        ``extent`` in [0, 1] is how complete the effect was."""
        return []

    def position(self) -> np.ndarray:
        """Centre of mass of the object's dynamic bodies, m."""
        m = sum(b.mass for b in self.bodies)
        p = sum((b.local_to_world(b.center_of_gravity) * b.mass for b in self.bodies), pymunk.Vec2d(0, 0)) / m
        return np.array([p.x, p.y])


class Tube(WorldObject):
    """A graspable tube (disc) in a V cradle (thesis §4.3.4)."""

    kind = "tube"
    graspable = True

    def __init__(self, space, name, group, cfg: TubeConfig, xy):
        super().__init__(name, group)
        x, y = float(xy[0]), float(xy[1])
        self.body = pymunk.Body()
        self.body.position = (x, y)
        c = pymunk.Circle(self.body, cfg.radius)
        c.mass, c.friction, c.filter = cfg.mass, cfg.friction, self.filter
        shelf_r = 0.003
        a = cfg.cradle_angle
        d = (cfg.radius + shelf_r) / math.cos(a)  # the disc touches both sides of the V
        bx, by = x, y - d
        arm = 0.035
        segs = [pymunk.Segment(space.static_body, (bx, by), (bx + s * arm * math.cos(a), by + arm * math.sin(a)), shelf_r)
                for s in (-1, 1)]
        for s in segs:
            s.filter, s.friction = _SHELF_FILTER, 1.0
        space.add(self.body, c, *segs)
        self.shapes, self.bodies, self.static_shapes = [c], [self.body], segs

    @staticmethod
    def key_points(cfg: TubeConfig, xy) -> np.ndarray:
        return np.array([xy], dtype=float)


class Squashable(WorldObject):
    """Two plates held apart by a spring (thesis §5.1.5, fig 5.2)."""

    kind = "squashable"

    def __init__(self, space, name, group, cfg: SquashableConfig, xy):
        super().__init__(name, group)
        self.cfg = cfg
        x, y = float(xy[0]), float(xy[1])
        hw, t, gap = cfg.half_width, cfg.thickness, cfg.gap
        self.bottom = pymunk.Body()
        self.bottom.position = (x, y - gap / 2)
        self.top = pymunk.Body()
        self.top.position = (x, y + gap / 2)
        box = [(-hw, -t / 2), (hw, -t / 2), (hw, t / 2), (-hw, t / 2)]
        pb = pymunk.Poly(self.bottom, box)
        pt = pymunk.Poly(self.top, box)
        pb.mass, pt.mass = cfg.bottom_mass, cfg.top_mass
        for p in (pb, pt):
            p.friction, p.filter = cfg.friction, self.filter
        groove = pymunk.GrooveJoint(self.bottom, self.top, (0, t * 1.05), (0, 2 * gap), (0, 0))
        gear = pymunk.GearJoint(self.bottom, self.top, 0.0, 1.0)
        spring = pymunk.DampedSpring(self.bottom, self.top, (0, 0), (0, 0), gap, cfg.stiffness, cfg.damping)
        shelf = pymunk.Segment(space.static_body, (x - hw * 1.1, y - gap / 2 - t / 2 - 0.003),
                               (x + hw * 1.1, y - gap / 2 - t / 2 - 0.003), 0.003)
        shelf.filter, shelf.friction = _SHELF_FILTER, 1.0
        # Preload: start at the static sag so the object does not bounce at t = 0.
        sag = cfg.top_mass * 9.81 / cfg.stiffness
        self.top.position = (x, y + gap / 2 - sag)
        space.add(self.bottom, self.top, pb, pt, groove, gear, spring, shelf)
        self.shapes, self.bodies, self.static_shapes = [pb, pt], [self.bottom, self.top], [shelf]
        self.threshold = cfg.squash_fraction * gap
        self._armed = True
        self.min_gap = gap

    def gap(self) -> float:
        """Distance between the plate centres, m."""
        return (self.top.position - self.bottom.position).length

    def detect(self, time):
        """A squash: the gap crosses the threshold, and is reported when the plates stop
        closing (or ``EFFECT_SETTLE`` s after the crossing), with value = the smallest gap
        (m) and extent = how far past the threshold it went toward the plates meeting
        (0 at the threshold, 1 when they meet, at the groove's stop)."""
        g = self.gap()
        self.min_gap = min(self.min_gap, g)
        pending = getattr(self, "_pending", None)    # (crossing time, smallest gap so far)
        if self._armed and g < self.threshold:
            self._armed = False
            self._pending = (time, g)
            return []
        if pending is not None:
            t0, deepest = pending
            if g < deepest - 1e-4 and time - t0 < EFFECT_SETTLE:   # still closing (> 5 mm/s)
                self._pending = (t0, g)
                return []
            self._pending = None
            deepest = min(deepest, g)
            meet = 1.05 * self.cfg.thickness
            extent = min(1.0, max(0.0, (self.threshold - deepest) / (self.threshold - meet)))
            return [("squash", "plates", deepest, extent)]
        if not self._armed and g > self.threshold + 0.25 * (self.cfg.gap - self.threshold):
            self._armed = True  # hysteresis: a new squash needs the plates to part again
        return []

    @staticmethod
    def key_points(cfg: SquashableConfig, xy) -> np.ndarray:
        x, y = xy
        hw, h = cfg.half_width, cfg.gap / 2 + cfg.thickness / 2
        return np.array([[x, y], [x - hw, y + h], [x + hw, y + h], [x - hw, y - h], [x + hw, y - h]], dtype=float)


class Lever(WorldObject):
    """A rod pivoted on a fixed box (thesis §5.1.5, fig 5.3)."""

    kind = "lever"

    def __init__(self, space, name, group, cfg: LeverConfig, xy):
        super().__init__(name, group)
        self.cfg = cfg
        x, y = float(xy[0]), float(xy[1])
        self.pivot = np.array([x, y])
        bh = cfg.box_half
        box = pymunk.Poly(space.static_body, [(x, y - bh), (x + 2 * bh, y - bh), (x + 2 * bh, y + bh), (x, y + bh)])
        box.friction, box.filter = cfg.friction, self.filter
        self.rod = pymunk.Body()
        self.rod.position = (x, y)
        rod = pymunk.Segment(self.rod, (0, 0), (-cfg.length, 0), cfg.radius)
        rod.mass, rod.friction, rod.filter = cfg.mass, cfg.friction, self.filter
        static = space.static_body
        pivot = pymunk.PivotJoint(static, self.rod, (x, y), (0, 0))
        spring = pymunk.DampedRotarySpring(static, self.rod, 0.0, cfg.stiffness, cfg.damping)
        limit = pymunk.RotaryLimitJoint(static, self.rod, -cfg.max_angle, cfg.max_angle)
        space.add(box, self.rod, rod, pivot, spring, limit)
        self.shapes, self.bodies, self.static_shapes = [rod, box], [self.rod], []
        self._armed = True
        self.max_abs_angle = 0.0

    def angle(self) -> float:
        """Rod angle from level, rad; + = its end (toward the body) turned down.

        The rod points along -x, so a counter-clockwise body rotation lowers its end.
        """
        return float(self.rod.angle)

    def end(self) -> np.ndarray:
        p = self.rod.local_to_world((-self.cfg.length, 0))
        return np.array([p.x, p.y])

    def detect(self, time):
        """A bend: the rod turns past ``bend_angle``, and is reported when it stops turning
        further (or ``EFFECT_SETTLE`` s after the crossing), with value +1 (its end went up)
        or -1 (down) and extent = how far past the bend angle it went, relative to the bend
        angle (0 at the bend angle, 1 at twice it or more)."""
        a = self.angle()
        self.max_abs_angle = max(self.max_abs_angle, abs(a))
        pending = getattr(self, "_pending", None)    # (crossing time, largest angle so far)
        if self._armed and abs(a) > self.cfg.bend_angle:
            self._armed = False
            self._pending = (time, a)
            return []
        if pending is not None:
            t0, peak = pending
            if abs(a) > abs(peak) + 1e-3 and time - t0 < EFFECT_SETTLE:   # still turning (> 0.05 rad/s)
                self._pending = (t0, a)
                return []
            self._pending = None
            peak = a if abs(a) > abs(peak) else peak
            c = self.cfg
            extent = min(1.0, max(0.0, (abs(peak) - c.bend_angle) / c.bend_angle))
            # value: +1 the end went up, -1 it went down.
            return [("bend", "rod", -1.0 if peak > 0 else 1.0, extent)]
        if not self._armed and abs(a) < 0.5 * self.cfg.bend_angle:
            self._armed = True
        return []

    def position(self) -> np.ndarray:
        # The visible centre of rod + box, not just the rod's mass centre.
        return self.pivot.copy()

    @staticmethod
    def key_points(cfg: LeverConfig, xy) -> np.ndarray:
        x, y = xy
        # The pivot and the end: the box is static and may stand beyond reach.
        return np.array([[x, y], [x - cfg.length, y]], dtype=float)


OBJECT_CLASSES = {"tube": Tube, "squashable": Squashable, "lever": Lever}
