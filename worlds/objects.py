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
    rest value. Upright (``tilt`` 0) the bottom plate rests on a shelf; tilted, it is held
    by a wall bracket (fixed) and the top plate slides along the tilted axis. The stiffness sets the force needed: about ``k (1 - squash_fraction) gap``,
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
    tilt: float = 0.0  # rad, the squash axis from vertical (+ = the top plate toward the body)

    def __post_init__(self):
        for n in ("half_width", "thickness", "gap", "stiffness", "bottom_mass", "top_mass"):
            check_positive(f"SquashableConfig.{n}", getattr(self, n))
        check_positive("SquashableConfig.damping", self.damping, allow_zero=True)
        check_range("SquashableConfig.squash_fraction", self.squash_fraction, 0.05, 0.95)
        check_range("SquashableConfig.friction", self.friction, 0.0, 5.0)
        check_range("SquashableConfig.tilt", self.tilt, -1.2, 1.2)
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
    rest_angle: float = 0.0  # rad, the pose the spring holds (+ = end down); bends count from it
    side: int = 1  # 1: the rod points toward the body (-x), its box beyond; -1: mounted the other way
    stop: int = 0  # 0: it turns both ways; 1: a stop under the rod (its end can only go up); -1: above (only down)

    def __post_init__(self):
        for n in ("length", "radius", "mass", "box_half", "stiffness"):
            check_positive(f"LeverConfig.{n}", getattr(self, n))
        check_positive("LeverConfig.damping", self.damping, allow_zero=True)
        check_range("LeverConfig.bend_angle", self.bend_angle, 0.05, 1.2)
        check_range("LeverConfig.max_angle", self.max_angle, self.bend_angle + 0.05, 1.5)
        check_range("LeverConfig.friction", self.friction, 0.0, 5.0)
        check_range("LeverConfig.rest_angle", self.rest_angle, -1.0, 1.0)
        if self.side not in (1, -1):
            from neurocausal.errors import ParameterError

            raise ParameterError("LeverConfig.side", self.side, "1 (the rod toward the body) or -1 (away)")
        object.__setattr__(self, "side", int(self.side))
        if self.stop not in (0, 1, -1):
            from neurocausal.errors import ParameterError

            raise ParameterError("LeverConfig.stop", self.stop, "0 (no stop), 1 (under the rod) or -1 (above it)")
        object.__setattr__(self, "stop", int(self.stop))


@dataclass(frozen=True)
class ObjectVariation:
    """How much each placement's objects differ from their configured size and pose
    (issue 18: so that no constant plan fits every object).

    Each size is drawn per placement uniformly in ``[1 - v, 1 + v]`` times its configured
    value; ``lever_rest_angle`` is a half-range in rad around the configured rest angle.
    All zero (the default) is the thesis's world: fixed objects, and no random numbers
    drawn for them (the placement stream is unchanged).

    tube_radius, squashable_width, squashable_height, lever_length, lever_pivot_height :
        relative half-ranges in [0, 0.6]; ``squashable_height`` scales the gap and the plates
        together, ``lever_pivot_height`` the pivot's height above the base of its box.
    lever_rest_angle : rad in [0, 1].
    squashable_tilt : rad in [0, 1.2], half-range of the squash axis's tilt from vertical
        (`SquashableConfig.tilt`: a tilted squashable hangs on a wall bracket).
    lever_flip : probability in [0, 1] that a lever is mounted the other way
        (`LeverConfig.side` -1: its rod points away from the body).
    lever_stop : probability in [0, 1] that a lever has a stop on one side (which side,
        under or above the rod, drawn 50/50; `LeverConfig.stop`): it bends one way only, so
        that bending it up and bending it down are different plans.
    """

    tube_radius: float = 0.0
    squashable_width: float = 0.0
    squashable_height: float = 0.0
    lever_length: float = 0.0
    lever_pivot_height: float = 0.0
    lever_rest_angle: float = 0.0  # rad
    squashable_tilt: float = 0.0  # rad
    lever_flip: float = 0.0  # probability
    lever_stop: float = 0.0  # probability

    RELATIVE = ("tube_radius", "squashable_width", "squashable_height", "lever_length", "lever_pivot_height")

    def __post_init__(self):
        for n in self.RELATIVE:
            check_range(f"ObjectVariation.{n}", getattr(self, n), 0.0, 0.6)
        check_range("ObjectVariation.lever_rest_angle", self.lever_rest_angle, 0.0, 1.0)
        check_range("ObjectVariation.squashable_tilt", self.squashable_tilt, 0.0, 1.2)
        check_range("ObjectVariation.lever_flip", self.lever_flip, 0.0, 1.0)
        check_range("ObjectVariation.lever_stop", self.lever_stop, 0.0, 1.0)

    @property
    def any(self) -> bool:
        return (any(getattr(self, n) > 0 for n in self.RELATIVE) or self.lever_rest_angle > 0
                or self.squashable_tilt > 0 or self.lever_flip > 0 or self.lever_stop > 0)

    def draw(self, kind: str, cfg, rng: np.random.Generator):
        """The configuration of one object of ``kind`` for one placement (``cfg`` itself
        when nothing of that kind varies; then no random number is drawn)."""
        from dataclasses import replace

        def scale(v):
            return float(rng.uniform(1.0 - v, 1.0 + v))

        if kind == "tube" and self.tube_radius > 0:
            return replace(cfg, radius=cfg.radius * scale(self.tube_radius))
        if kind == "squashable" and (self.squashable_width > 0 or self.squashable_height > 0 or self.squashable_tilt > 0):
            w, h = scale(self.squashable_width), scale(self.squashable_height)
            tilt = cfg.tilt + (float(rng.uniform(-self.squashable_tilt, self.squashable_tilt))
                               if self.squashable_tilt > 0 else 0.0)
            return replace(cfg, half_width=cfg.half_width * w, gap=cfg.gap * h, thickness=cfg.thickness * h,
                           tilt=min(1.2, max(-1.2, tilt)))
        if kind == "lever" and (self.lever_length > 0 or self.lever_pivot_height > 0 or self.lever_rest_angle > 0
                                or self.lever_flip > 0 or self.lever_stop > 0):
            ln, ph = scale(self.lever_length), scale(self.lever_pivot_height)
            rest = cfg.rest_angle + float(rng.uniform(-self.lever_rest_angle, self.lever_rest_angle))
            side = -cfg.side if (self.lever_flip > 0 and rng.random() < self.lever_flip) else cfg.side
            stop = cfg.stop
            if self.lever_stop > 0:   # drawn after the rest (the streams without a stop are unchanged)
                has, under = rng.random() < self.lever_stop, rng.random() < 0.5
                stop = (1 if under else -1) if has else 0
            return replace(cfg, length=cfg.length * ln, box_half=cfg.box_half * ph,
                           rest_angle=min(1.0, max(-1.0, rest)), side=side, stop=stop)
        return cfg


# Issue 18's floor (tube radius +-30 %, squashable width and height +-25 %, lever length and
# pivot height +-30 %), with the poses widened past the floor's +-15 deg: the lever's rest
# angle and the squashable's tilt +-40 deg. At +-15 deg one constant plan still squashed and
# bent every object on the development seeds; at +-40 deg the reach alone squashes 60 % (97 %
# upright). Measured in docs/notes/2026-12-17-varied-objects.md.
VARIED = ObjectVariation(tube_radius=0.3, squashable_width=0.25, squashable_height=0.25, lever_length=0.3,
                         lever_pivot_height=0.3, lever_rest_angle=math.radians(40.0),
                         squashable_tilt=math.radians(40.0))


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
        self.cfg = cfg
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
        tilted = cfg.tilt != 0.0
        # the squash axis, bottom plate -> top plate (tilt + leans the top toward the body, -x)
        ax = np.array([-math.sin(cfg.tilt), math.cos(cfg.tilt)])
        # tilted: the bottom plate is fixed to its wall bracket (a static body)
        self.bottom = pymunk.Body(body_type=pymunk.Body.STATIC) if tilted else pymunk.Body()
        self.bottom.position = tuple(np.array([x, y]) - ax * gap / 2)
        self.top = pymunk.Body()
        self.top.position = tuple(np.array([x, y]) + ax * gap / 2)
        if tilted:
            self.bottom.angle = self.top.angle = cfg.tilt
        box = [(-hw, -t / 2), (hw, -t / 2), (hw, t / 2), (-hw, t / 2)]
        pb = pymunk.Poly(self.bottom, box)
        pt = pymunk.Poly(self.top, box)
        if not tilted:
            pb.mass = cfg.bottom_mass
        pt.mass = cfg.top_mass
        for p in (pb, pt):
            p.friction, p.filter = cfg.friction, self.filter
        groove = pymunk.GrooveJoint(self.bottom, self.top, (0, t * 1.05), (0, 2 * gap), (0, 0))
        gear = pymunk.GearJoint(self.bottom, self.top, 0.0, 1.0)
        spring = pymunk.DampedSpring(self.bottom, self.top, (0, 0), (0, 0), gap, cfg.stiffness, cfg.damping)
        # Preload: start at the static sag so the object does not bounce at t = 0.
        sag = cfg.top_mass * 9.81 * math.cos(cfg.tilt) / cfg.stiffness
        self.top.position = tuple(np.array([x, y]) + ax * (gap / 2 - sag))
        if tilted:
            space.add(self.bottom, self.top, pb, pt, groove, gear, spring)
            self.shapes, self.bodies, self.static_shapes = [pb, pt], [self.top], []
        else:
            shelf = pymunk.Segment(space.static_body, (x - hw * 1.1, y - gap / 2 - t / 2 - 0.003),
                                   (x + hw * 1.1, y - gap / 2 - t / 2 - 0.003), 0.003)
            shelf.filter, shelf.friction = _SHELF_FILTER, 1.0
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
        corners = np.array([[0.0, 0.0], [-hw, h], [hw, h], [-hw, -h], [hw, -h]])
        if cfg.tilt != 0.0:
            c, s = math.cos(cfg.tilt), math.sin(cfg.tilt)
            corners = corners @ np.array([[c, s], [-s, c]])   # rotated by the tilt
        return corners + np.array([x, y], dtype=float)


class Lever(WorldObject):
    """A rod pivoted on a fixed box (thesis §5.1.5, fig 5.3)."""

    kind = "lever"

    def __init__(self, space, name, group, cfg: LeverConfig, xy):
        super().__init__(name, group)
        self.cfg = cfg
        x, y = _lever_pivot(cfg, xy)
        self.pivot = np.array([x, y])
        bh, sd = cfg.box_half, cfg.side
        bx = x + 2 * bh * sd   # the box beyond the pivot, on the side away from the rod
        box = pymunk.Poly(space.static_body, [(x, y - bh), (bx, y - bh), (bx, y + bh), (x, y + bh)])
        box.friction, box.filter = cfg.friction, self.filter
        self.rod = pymunk.Body()
        self.rod.position = (x, y)
        # the rod's body angle at rest: its local -x axis along the rod; mounted the other way
        # (side -1) it is turned by pi, and + rest still lowers the end
        self._a0 = cfg.rest_angle if sd == 1 else math.pi - cfg.rest_angle
        self.rod.angle = self._a0
        rod = pymunk.Segment(self.rod, (0, 0), (-cfg.length, 0), cfg.radius)
        rod.mass, rod.friction, rod.filter = cfg.mass, cfg.friction, self.filter
        static = space.static_body
        pivot = pymunk.PivotJoint(static, self.rod, (x, y), (0, 0))
        r0 = self._a0
        # Chipmunk springs hold (a.angle - b.angle) at their rest angle: -r0 holds the rod at +r0.
        spring = pymunk.DampedRotarySpring(static, self.rod, -r0, cfg.stiffness, cfg.damping)
        # the rod's range from rest, in angle()'s sense (+ = end down); a stop closes one side
        lo, hi = -cfg.max_angle, cfg.max_angle
        if cfg.stop == 1:
            hi = STOP_CLEARANCE
        elif cfg.stop == -1:
            lo = -STOP_CLEARANCE
        # RotaryLimitJoint holds (b.angle - a.angle), the rod's body angle, in [min, max]
        limit = pymunk.RotaryLimitJoint(static, self.rod, *sorted((r0 + sd * lo, r0 + sd * hi)))
        space.add(box, self.rod, rod, pivot, spring, limit)
        self.shapes, self.bodies, self.static_shapes = [rod, box], [self.rod], []
        if cfg.stop:
            # the stop: a block beside the rod's middle, on the side it cannot turn to. It is
            # what the eye sees of the stop (the percept's skew across the axis); the limit
            # joint is what holds the rod, so the rod never sinks into it.
            block = pymunk.Poly(space.static_body, [tuple(p) for p in _stop_corners(cfg, (x, y))])
            block.friction, block.filter = cfg.friction, self.filter
            space.add(block)
            self.shapes.append(block)
        self._armed = True
        self.max_abs_angle = 0.0

    def angle(self) -> float:
        """Rod angle from its rest pose (level unless ``rest_angle``), rad; + = its end
        (toward the body) turned down.

        The rod points along -x, so a counter-clockwise body rotation lowers its end.
        """
        return self.cfg.side * (float(self.rod.angle) - self._a0)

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
        x, y = _lever_pivot(cfg, xy)
        # The pivot and the end at rest: the box is static and may stand beyond reach.
        a, sd = cfg.rest_angle, cfg.side
        return np.array([[x, y], [x - sd * cfg.length * math.cos(a), y - cfg.length * math.sin(a)]], dtype=float)


STOP_CLEARANCE = 0.03  # rad: how far a lever with a stop turns toward it (the rod's play)
STOP_GAP = 0.004       # m between the rod and its stop block
STOP_HEIGHT = 0.025  # m, the block's depth across the rod (deep enough that its skew outweighs the box's)


def _stop_corners(cfg: LeverConfig, pivot) -> np.ndarray:
    """The four corners of a lever's stop block (world, m): along the rod from 5 to 35 % of
    its length from the pivot, just clear of the rod, under it (``stop`` 1) or above it (-1)
    in the rest pose. Near the pivot, so that the hand can still push the free way at the
    rod's outer part (a block at the rod's middle left no room: no bend was learned)."""
    a, sd = cfg.rest_angle, cfg.side
    d = np.array([-sd * math.cos(a), -math.sin(a)])   # pivot -> rod end, at rest
    n = np.array([-d[1], d[0]])
    if n[1] < 0:
        n = -n                                           # the normal that points up
    side = -float(cfg.stop)                              # under the rod: -n
    near = cfg.radius + STOP_GAP
    p = np.asarray(pivot, dtype=float)
    a0, a1 = p + d * cfg.length * 0.05, p + d * cfg.length * 0.35
    return np.array([a0 + side * n * near, a1 + side * n * near,
                     a1 + side * n * (near + STOP_HEIGHT), a0 + side * n * (near + STOP_HEIGHT)])


def _lever_pivot(cfg: LeverConfig, xy) -> tuple:
    """The pivot of a lever placed at ``xy``. The placement is the pivot of a lever mounted
    as usual (its rod toward the body). One mounted the other way keeps the rod where it was:
    its pivot is where the usual rod's end would be, and its box stands nearer the body. Pivoting
    at the placement instead would put its rod's end up to a rod length beyond the arm's reach."""
    x, y = float(xy[0]), float(xy[1])
    if cfg.side == 1:
        return x, y
    a = cfg.rest_angle
    return x - cfg.length * math.cos(a), y - cfg.length * math.sin(a)


OBJECT_CLASSES = {"tube": Tube, "squashable": Squashable, "lever": Lever}


def object_dims(cfg) -> dict:
    """An object's size and pose as the world file names them, m and rad (what a
    placement drew; records and plots only, never the agent's input)."""
    if isinstance(cfg, TubeConfig):
        return {"radius": cfg.radius}
    if isinstance(cfg, SquashableConfig):
        return {"width": 2.0 * cfg.half_width, "height": cfg.gap + cfg.thickness, "tilt": cfg.tilt}
    if isinstance(cfg, LeverConfig):
        return {"length": cfg.length, "pivot_height": cfg.box_half, "rest_angle": cfg.rest_angle, "side": cfg.side,
                "stop": cfg.stop}
    raise TypeError(f"not an object configuration: {cfg!r}")
