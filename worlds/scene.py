"""The world: arm, hand, table, shelves and objects in one pymunk Space (thesis §3.2, §4.2, §5.1.5).

`World` follows the Gymnasium contract where it can: ``reset(*, seed=None, options=None) ->
(obs, info)``, ``step()``, randomness only from ``self.np_random``. ``reset`` *rebuilds* the
Space: moving bodies back is not a true reset in pymunk (cached contacts drift by millimetres
over 2 s, measured), and a rebuild costs well under a millisecond.

The frame is centred on the shoulder joint, x forward, y up, SI units. The PID runs every
physics sub-step. Sensing (contacts, touch score, reflex, event detectors, blow-up checks)
runs once per control step, after the physics sub-steps, and in addition touch onsets are
found at sub-step resolution: a pymunk begin/separate handler on (arm shape, object shape)
pairs marks the sub-steps where a contact started or ended, and only after those the hand's
contacts are read again (`World._scan`). A touch that begins and ends within one control step
(a fast sweep that bounces off or knocks the object away) still gives its "touch" Event,
stamped with the sub-step's time, the touch score of that moment and the posture of that
moment (`Event.q`). The palmar reflex closes, at the end of the control step, when an
inner-surface touch happened at any of its sub-steps. A contact of the upper arm or forearm
link (not the palm or fingers) gives a "touch" Event with part "arm" and value 0: it neither
triggers the reflex nor counts in the touch score or the outcome.

Speed (`studies/bench_world.py`): the hot loop calls Chipmunk through pymunk's own cffi
binding (``pymunk._chipmunk.lib``: the very C functions pymunk's properties call, so the
floats are the same), and `_sense` visits the hand's arbiters with raw pointers. Set
``World.fast = False`` (read at each reset) for the plain pymunk API path; a test checks both give the same
trajectory bit for bit.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
import pymunk

try:  # pymunk's own cffi binding of Chipmunk: the same C calls as its properties, minus wrappers
    from pymunk._chipmunk import ffi as _ffi, lib as _lib
except ImportError:  # pragma: no cover - every pymunk 7 has it
    _ffi = _lib = None

from neurocausal.errors import ParameterError, PhysicsError, check_int, check_positive, check_range

from .arm import CAT_OBJECT, CAT_TABLE, CT_ARM, CT_OBJECT, Arm, ArmConfig, HandConfig, PID
from .camera import Camera, CameraConfig, VisualPercept
from .kinematics import inverse, inverse_any
from .objects import KINDS, OBJECT_CLASSES, LeverConfig, ObjectVariation, SquashableConfig, TubeConfig, object_dims

EVENT_KINDS = ("touch", "grasp", "lift", "squash", "bend", "release")
HAND_PARTS = ("palm", "inner_finger", "finger")  # touch parts of the hand
ARM_PART = "arm"  # touch part of the upper arm / forearm links
TOUCH_PARTS = HAND_PARTS + (ARM_PART,)
REGIONS = ("full", "restricted")


class Outcome(IntEnum):
    """Graded outcome of a reach (thesis §4.1.2, §4.3.4): touch < unstable < stable grasp."""

    NONE = 0
    TOUCH = 1
    UNSTABLE_GRASP = 2
    STABLE_GRASP = 3

    @property
    def reward(self) -> float:
        """Reward in [0, 1] for this level (the progression of rewards of §4.1.2)."""
        return _REWARD[self]


_REWARD = {0: 0.0, 1: 0.25, 2: 0.5, 3: 1.0}


@dataclass(frozen=True)
class Event:
    """Something that happened to an object (thesis §5.1.2: the recognition "oracle").

    time : s since reset; object : its name; kind : one of EVENT_KINDS; part : the hand
    part or object part involved ("palm", "inner_finger", "finger", "arm", "fingers",
    "plates", "rod", "hand"); value : touch score (touch, grasp), plate gap in m (squash),
    bend direction +1 up / -1 down (bend), 1.0 stable / 0.0 unstable (lift).
    q : (shoulder, elbow) joint angles in rad at ``time`` (None only for an Event built by
    hand).
    extent : how complete the effect was, in [0, 1], from the object's detector (squash,
    bend: `worlds.objects`); None for the other kinds.
    retina : (u, v), where the camera sees the object at ``time`` (the visual routine's
    centroid of its percept, retinal coordinates): where STS sees the event happen.

    A "touch" is the onset of contact between a part and an object, found at physics
    sub-step resolution: ``time`` is then a sub-step's time (not always a multiple of
    ``control_dt``), ``value`` the touch score at that sub-step and ``q`` the posture at that
    sub-step, the arm's *actual* joint angles at the touch (thesis §4.2.3). Part "arm" (the
    upper arm or forearm link hit the object) has value 0 and is not a touch of the hand:
    no reflex, no touch score, no Outcome.TOUCH.
    """

    time: float
    object: str
    kind: str
    part: str
    value: float = 0.0
    q: tuple | None = None
    extent: float | None = None
    retina: tuple | None = None

    @property
    def by_hand(self) -> bool:
        """A touch by the palm or the fingers (not by an arm link)."""
        return self.kind == "touch" and self.part != ARM_PART


@dataclass(frozen=True)
class WorkspaceConfig:
    """Workspace regions as annular sectors about the shoulder (thesis §4.2.3, §5.1.6).

    The full region is where objects may be placed (all of it reachable by the palm); the
    restricted one, used for causative training in §5.1.6, is about 20% of its area.
    Radii in m, angles in rad from +x.
    """

    # r_min clears the default arm's elbow (0.30 m from the shoulder, link radius 0.02 m) so a
    # sweeping upper arm never hits an object. A longer upper arm needs a workspace of its own
    # (the world file's "workspace" section): with links 15 % longer and this one, the scripted
    # squash fails on objects nearer than 0.37 m (docs/notes/2026-12-22-long-arm-workspace.md).
    r_min: float = 0.34
    r_max: float = 0.47
    angle_min: float = -0.87  # rad (-50 deg)
    angle_max: float = 1.05  # rad (60 deg)
    # Radially as wide as the full region, so that the 16 cm lever fits in it.
    restricted_r: tuple = (0.36, 0.47)
    restricted_angle: tuple = (-0.05, 0.40)  # rad (-3 .. 23 deg)
    arc_points: int = 24

    def __post_init__(self):
        check_positive("WorkspaceConfig.r_min", self.r_min)
        check_range("WorkspaceConfig.r_max", self.r_max, self.r_min + 1e-3, 10.0)
        check_range("WorkspaceConfig.angle_min", self.angle_min, -math.pi, math.pi)
        check_range("WorkspaceConfig.angle_max", self.angle_max, self.angle_min + 1e-3, math.pi)
        check_int("WorkspaceConfig.arc_points", self.arc_points, 2, 1000)
        for key, (lo, hi) in (("restricted_r", (self.r_min, self.r_max)),
                              ("restricted_angle", (self.angle_min, self.angle_max))):
            v = tuple(getattr(self, key))
            if len(v) != 2 or not all(math.isfinite(float(x)) for x in v) or not lo <= v[0] < v[1] <= hi:
                raise ParameterError(f"WorkspaceConfig.{key}", getattr(self, key),
                                     f"a (low, high) pair with {lo:g} <= low < high <= {hi:g} (inside the full region)")


def _sector(r0, r1, a0, a1, n) -> np.ndarray:
    a = np.linspace(a0, a1, n)
    outer = np.c_[r1 * np.cos(a), r1 * np.sin(a)]
    inner = np.c_[r0 * np.cos(a[::-1]), r0 * np.sin(a[::-1])]
    return np.vstack([outer, inner])


def point_in_polygon(p, poly) -> bool:
    """Even-odd rule; ``poly`` is (N, 2)."""
    x, y = float(p[0]), float(p[1])
    inside = False
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < (x2 - x1) * (y - y1) / (y2 - y1) + x1:
            inside = not inside
    return inside


def polygon_area(poly) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@dataclass(frozen=True)
class WorldConfig:
    """Everything physical about the world (thesis §3.2, §4.2, §5.1.5). SI units.

    Parameters
    ----------
    control_dt : float
        s, one `World.step` (the brain-world coupling step, 50 Hz).
    substeps : int
        Fixed-dt physics sub-steps per control step (physics dt = control_dt / substeps).
    gravity : float
        m/s^2, pointing -y.
    table_y : float
        m, height of the table top.
    bound : float
        m; a body farther than this from the shoulder is a blow-up (PhysicsError).
    q0 : tuple
        Rest motor state at reset, rad: the hand tucked in by the body, outside the workspace.
    reflex : bool
        Palmar reflex on (close the fingers when the palm / inner fingers touch an object).
    grasp_settle : float
        s after the fingers start closing before a grasp is checked.
    reflex_lapse : float
        s without any hand contact after which closed fingers open again.
    """

    control_dt: float = 0.02  # s
    substeps: int = 4
    gravity: float = 9.81  # m/s^2
    iterations: int = 10
    table_y: float = -0.43  # m
    bound: float = 2.0  # m
    q0: tuple = (-1.4, 2.4)  # rad
    reflex: bool = True
    grasp_settle: float = 0.16  # s
    reflex_lapse: float = 0.3  # s
    arm: ArmConfig = field(default_factory=ArmConfig)
    hand: HandConfig = field(default_factory=HandConfig)
    tube: TubeConfig = field(default_factory=TubeConfig)
    squashable: SquashableConfig = field(default_factory=SquashableConfig)
    lever: LeverConfig = field(default_factory=LeverConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    min_separation: float = 0.08  # m between key points of different objects when sampling
    variation: ObjectVariation = field(default_factory=ObjectVariation)  # per-placement sizes, poses

    def __post_init__(self):
        check_positive("WorldConfig.control_dt", self.control_dt)
        check_int("WorldConfig.substeps", self.substeps, 1, 1000)
        if self.physics_dt > 0.01:
            raise ParameterError("WorldConfig.physics_dt", self.physics_dt, "<= 0.01 s (raise substeps)")
        check_positive("WorldConfig.gravity", self.gravity, allow_zero=True)
        check_int("WorldConfig.iterations", self.iterations, 1, 1000)
        check_range("WorldConfig.table_y", self.table_y, -5.0, -0.05)
        check_positive("WorldConfig.bound", self.bound)
        check_positive("WorldConfig.grasp_settle", self.grasp_settle)
        check_positive("WorldConfig.reflex_lapse", self.reflex_lapse)
        check_positive("WorldConfig.min_separation", self.min_separation, allow_zero=True)
        for name, typ in (("arm", ArmConfig), ("hand", HandConfig), ("tube", TubeConfig),
                          ("squashable", SquashableConfig), ("lever", LeverConfig),
                          ("workspace", WorkspaceConfig), ("camera", CameraConfig),
                          ("variation", ObjectVariation)):
            if not isinstance(getattr(self, name), typ):
                raise ParameterError(f"WorldConfig.{name}", getattr(self, name), f"a {typ.__name__}")
        q0 = np.asarray(self.q0, dtype=float)
        if q0.shape != (2,) or not np.all(np.isfinite(q0)) or not self.arm.geometry.within_limits(q0):
            raise ParameterError("WorldConfig.q0", self.q0, "a finite (shoulder, elbow) pair within the joint limits")

    @property
    def physics_dt(self) -> float:
        return self.control_dt / self.substeps

    def object_config(self, kind: str):
        return {"tube": self.tube, "squashable": self.squashable, "lever": self.lever}[kind]


def _reach(key_points) -> float:
    """How far an object's key points extend from its reference point (at the origin), m."""
    return float(np.max(np.hypot(key_points[:, 0], key_points[:, 1])))


class World:
    """The physical world of the model (thesis §3.2, §4.2, §5.1.5).

    Parameters
    ----------
    config : WorldConfig
    objects : sequence of str
        Object kinds among ``"tube"``, ``"squashable"``, ``"lever"``; each is named after its
        kind (a repeated kind gets ``_2``, ``_3``...). Several objects share the scene.

    Notes
    -----
    ``set_goal`` clips a goal outside the joint limits to the limits (the spinal level cannot
    command an impossible posture); non-finite or mis-shaped goals raise ParameterError.
    """

    fast = True  # raw Chipmunk calls in the hot loop (same floats as the pymunk API path)

    def __init__(self, config: WorldConfig | None = None, objects=("tube",)):
        self.config = config if config is not None else WorldConfig()
        if not isinstance(self.config, WorldConfig):
            raise ParameterError("World.config", config, "a WorldConfig")
        if isinstance(objects, str):
            objects = (objects,)
        self.kinds, self.names = [], []
        for k in objects:
            if k not in KINDS:
                raise ParameterError("World.objects", k, f"kinds among {KINDS}")
            n = sum(1 for kk in self.kinds if kk == k)
            self.kinds.append(k)
            self.names.append(k if n == 0 else f"{k}_{n + 1}")
        self.kinds, self.names = tuple(self.kinds), tuple(self.names)
        self.geometry = self.config.arm.geometry
        self.camera = Camera(self.config.camera)
        ws = self.config.workspace
        self._sectors = {"full": (ws.r_min, ws.r_max, ws.angle_min, ws.angle_max),
                         "restricted": (*ws.restricted_r, *ws.restricted_angle)}
        self._regions = {k: _sector(*v, ws.arc_points) for k, v in self._sectors.items()}
        self.np_random = None
        self.space = None
        self.record_every = 0  # > 0: keep a snapshot every this many control steps
        self.reset(seed=None)

    # ------------------------------------------------------------------ workspace
    def workspace(self, region: str = "full") -> np.ndarray:
        """The region's polygon, (N, 2) array in m (thesis §5.1.6 for "restricted")."""
        if region not in REGIONS:
            raise ParameterError("region", region, f"one of {REGIONS}")
        return self._regions[region].copy()

    def in_region(self, points, region: str = "full") -> np.ndarray:
        """Whether each point (an (N, 2) array or one (2,) point) lies in the region (the
        exact annular sector that the polygon of `workspace` approximates)."""
        r0, r1, a0, a1 = self._sectors[region]
        p = np.asarray(points, dtype=float)
        x, y = p[..., 0], p[..., 1]
        r2 = x * x + y * y
        a = np.arctan2(y, x)
        return (r2 >= r0 * r0) & (r2 <= r1 * r1) & (a >= a0) & (a <= a1)

    def _sector_test(self, region, margin: float = 0.0):
        r0, r1, a0, a1 = self._sectors[region]
        if margin > 0:  # the sector grown by ``margin`` m on every side
            r0, r1, a0, a1 = max(0.0, r0 - margin), r1 + margin, a0 - margin / r0, a1 + margin / r0
        lo2, hi2, atan2 = r0 * r0, r1 * r1, math.atan2

        def inside(x, y):
            r2 = x * x + y * y
            return lo2 <= r2 <= hi2 and a0 <= atan2(y, x) <= a1
        return inside

    def sample_placement(self, rng: np.random.Generator, region: str = "full", kind: str = "tube",
                         avoid=(), max_tries: int = 10000, object_config=None):
        """A valid (x, y) for an object of ``kind``: its reference point inside ``region``,
        all its key points inside the full workspace, and at least ``min_separation`` from
        the key points in ``avoid`` (an (M, 2) array or a sequence of points).
        ``object_config`` is the object's drawn size (default: the configured one); an
        object drawn larger than configured may reach beyond the full workspace by as much
        as it is larger (a lever 30 % longer than the ring is wide still has a place)."""
        if kind not in KINDS:
            raise ParameterError("kind", kind, f"one of {KINDS}")
        if not isinstance(rng, np.random.Generator):
            raise ParameterError("rng", rng, "a numpy.random.Generator")
        poly = self.workspace(region)
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        cls = OBJECT_CLASSES[kind]
        cfg = self.config.object_config(kind) if object_config is None else object_config
        avoid = [(float(x), float(y)) for x, y in np.asarray(avoid, dtype=float).reshape(-1, 2)]
        sep = self.config.min_separation
        # Scalar tests (the same comparisons as `in_region`): numpy on one point at a time
        # was a quarter of a reset.
        nominal = self.config.object_config(kind)
        grown = max(0.0, _reach(cls.key_points(cfg, (0.0, 0.0))) - _reach(cls.key_points(nominal, (0.0, 0.0))))
        inside, inside_full = self._sector_test(region), self._sector_test("full", grown)
        for _ in range(max_tries):
            p = lo + (hi - lo) * rng.random(2)
            if not inside(float(p[0]), float(p[1])):
                continue
            kp = cls.key_points(cfg, p).tolist()
            if not all(inside_full(x, y) for x, y in kp):
                continue
            if avoid and min(math.sqrt((x - u) * (x - u) + (y - v) * (y - v)) for x, y in kp for u, v in avoid) < sep:
                continue
            return (float(p[0]), float(p[1]))
        raise ParameterError("sample_placement.region", region, f"a region that can hold a {kind} (none found)")

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed=None, options=None):
        """Rebuild the scene and place the objects.

        Parameters
        ----------
        seed : int, optional
            Reseeds ``self.np_random``.
        options : dict, optional
            ``"placements"``: {name: (x, y)} (others are sampled from ``np_random``);
            ``"region"``: "full" (default) or "restricted", for sampled placements;
            ``"q0"``: initial motor state.

        Returns
        -------
        obs : dict
        info : dict with "placements"
        """
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise ParameterError("seed", seed, "a non-negative integer or None")
            self.np_random = np.random.default_rng(int(seed))
        elif self.np_random is None:
            self.np_random = np.random.default_rng()
        options = dict(options or {})
        unknown = set(options) - {"placements", "region", "q0"}
        if unknown:
            raise ParameterError("options", sorted(unknown), "keys among ['placements', 'q0', 'region']")
        region = options.get("region", "full")
        if region not in REGIONS:
            raise ParameterError("options['region']", region, f"one of {REGIONS}")
        given = dict(options.get("placements") or {})
        for name in given:
            if name not in self.names:
                raise ParameterError("options['placements']", name, f"object names among {self.names}")
        # Each object's size and pose for this placement, drawn before where it goes (the
        # key points depend on them); nothing is drawn when nothing varies.
        var = self.config.variation
        sizes = {name: var.draw(kind, self.config.object_config(kind), self.np_random)
                 for name, kind in zip(self.names, self.kinds)}
        placements, taken = {}, []
        for name, kind in zip(self.names, self.kinds):
            if name in given:
                xy = given[name]
                try:
                    p = np.asarray(xy, dtype=float)
                except (TypeError, ValueError):
                    p = np.array([np.nan])
                if p.shape != (2,) or not np.all(np.isfinite(p)) or not self.in_region(p, "full"):
                    raise ParameterError(f"placements[{name!r}]", xy, "a finite (x, y) inside the full workspace")
                p = (float(p[0]), float(p[1]))
            else:
                p = None
            placements[name] = p
        fixed = []
        for name, kind in zip(self.names, self.kinds):  # given ones first, then sample around them
            if placements[name] is not None:
                fixed.extend(OBJECT_CLASSES[kind].key_points(sizes[name], placements[name]))
        # Largest objects first; if the region gets too crowded, start the draw again.
        order = sorted((i for i, n in enumerate(self.names) if placements[n] is None),
                       key=lambda i: KINDS.index(self.kinds[i]), reverse=True)
        for attempt in range(100):
            taken, drawn = list(fixed), {}
            try:
                for i in order:
                    name, kind = self.names[i], self.kinds[i]
                    drawn[name] = self.sample_placement(self.np_random, region, kind, avoid=taken, max_tries=500,
                                                        object_config=sizes[name])
                    taken.extend(OBJECT_CLASSES[kind].key_points(sizes[name], drawn[name]))
                break
            except ParameterError:
                if attempt == 99:
                    raise
        placements.update(drawn)
        q0 = options.get("q0", self.config.q0)
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (2,) or not np.all(np.isfinite(q0)) or not self.geometry.within_limits(q0):
            raise ParameterError("options['q0']", options.get("q0"), "a finite (shoulder, elbow) within the joint limits")
        self._build(placements, q0, sizes)
        info = {"placements": {k: tuple(v) for k, v in placements.items()}, "region": region,
                "objects": {k: object_dims(v) for k, v in sizes.items()}}
        return self._obs(), info

    def _build(self, placements, q0, sizes):
        c = self.config
        space = pymunk.Space()
        space.gravity = (0.0, -c.gravity)
        space.iterations = c.iterations
        # Defaults are in pixels: 0.1 "units" of slop would be 10 cm here.
        space.collision_slop = 0.0005
        space.sleep_time_threshold = float("inf")
        table = pymunk.Segment(space.static_body, (-1.0, c.table_y - 0.02), (1.5, c.table_y - 0.02), 0.02)
        table.friction = 1.0
        table.filter = pymunk.ShapeFilter(categories=CAT_TABLE, mask=CAT_OBJECT | 0b0001)
        # Walls at the table's ends keep a knocked object in the room.
        walls = [pymunk.Segment(space.static_body, (x, c.table_y - 0.02), (x, 1.0), 0.02) for x in (-0.6, 1.0)]
        for w_ in walls:
            w_.friction, w_.filter = 0.5, table.filter
        space.add(table, *walls)
        self.table = table
        self.arm = Arm(space, c.arm, c.hand, q0)
        self.pid = PID(c.arm, self.arm.inertia)
        gm = self.arm.gravity_moments
        self._grav = (c.gravity * gm[0], c.gravity * gm[1]) if c.arm.gravity_compensation else (0.0, 0.0)
        self.objects = {}
        self._owner = {}
        for i, (name, kind) in enumerate(zip(self.names, self.kinds)):
            obj = OBJECT_CLASSES[kind](space, name, 10 + i, sizes[name], placements[name])
            self.objects[name] = obj
            for s in obj.shapes:
                self._owner[s] = name
                s.collision_type = CT_OBJECT
        self.placements = placements
        # Sub-step touch sensing: the handler only raises a flag (read after each sub-step);
        # the flag list, not the World, is what the space holds (no reference cycle).
        flag = self._contact_flag = [False]

        def mark(arbiter, space, data):
            flag[0] = True

        space.on_collision(CT_ARM, CT_OBJECT, begin=mark, separate=mark)
        # pymunk calls separate callbacks while it frees a Space (it removes the shapes), and
        # a Space with a handler is freed by the cyclic GC, possibly after the handler: a
        # fatal "ffi.from_handle ... garbage" (measured). So the separate callback goes
        # before the Space is let go: at the next rebuild, or when the World dies.
        if getattr(self, "_quiet", None) is not None:
            self._quiet()
        self._quiet = weakref.finalize(self, _quiet_separate, space)
        self.space = space
        self._obj_bodies = [b for o in self.objects.values() for b in o.bodies]
        self._dyn = [(b, b in self._obj_bodies) for b in space.bodies if b.body_type == pymunk.Body.DYNAMIC]
        self._raw = self._raw_handles() if (self.fast and _lib is not None) else None
        self.goal = np.array(q0, dtype=float)
        self._goal_f = (float(q0[0]), float(q0[1]))
        self._integ = [0.0, 0.0]
        self.time = 0.0
        self._nstep = 0
        self.events: list = []
        self.fingers_closed = False
        self._closed_at = None
        self._last_contact = 0.0
        self._refractory_until = -1.0
        self._grasped = None
        self._lift_results = {}
        self._contacts = {}  # (object, part) -> touch quality
        self._prev_pairs = set()
        self._touch = {}
        self._inner_seen = False  # an inner-surface touch at a sub-step of this control step
        self.snapshots = []
        if self.record_every:
            self._record()

    # ------------------------------------------------------------------ control
    def set_goal(self, q) -> None:
        """Set the goal motor state (shoulder, elbow), rad, for the PID (thesis §3.2.3).

        A goal outside the joint limits is clipped to them; NaN, inf or a wrong shape raise
        ParameterError.
        """
        try:
            g = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("goal", q, "a finite (shoulder, elbow) pair in rad") from None
        if g.shape != (2,) or not np.all(np.isfinite(g)):
            raise ParameterError("goal", q, "a finite (shoulder, elbow) pair in rad")
        self.goal = self.geometry.clip(g)
        self._goal_f = (float(self.goal[0]), float(self.goal[1]))

    def step(self):
        """Advance one control step (``control_dt``) of fixed-dt physics sub-steps.

        Returns the observation. Raises PhysicsError on a non-finite state or a body leaving
        the world.
        """
        c = self.config
        dt = c.physics_dt
        space = self.space
        kp1, kp2, kd1, kd2, ki1, ki2, tm1, tm2, im1, im2 = self.pid._p
        g1, g2 = self._goal_f
        i1, i2 = self._integ
        ga, gb = self._grav
        cos = math.cos
        raw = self._raw
        # A contact of an arm shape with an object began or ended in a sub-step: read the
        # contacts right after it (the last sub-step's are read by `_sense`).
        flag, last, t0 = self._contact_flag, c.substeps - 1, self.time
        # Space.step adds nothing to cpSpaceStep but bookkeeping for bodies and shapes added,
        # removed or post-step callbacks; when there are none, call Chipmunk directly.
        if raw is not None and not (space._bodies_to_check or space._add_later or space._remove_later
                                    or space._post_step_callbacks):
            sp, upb, foreb = raw["space"], raw["upper"], raw["fore"]
            get_a, get_w, set_t, cp_step = _lib.cpBodyGetAngle, _lib.cpBodyGetAngularVelocity, _lib.cpBodySetTorque, _lib.cpSpaceStep
            for k in range(c.substeps):
                # PID per joint (thesis §3.2.3) in scalar floats: the hot loop of the world.
                # Clamps written out: the same floats as min(max(x, -m), m), NaN included.
                a1 = get_a(upb)
                w1 = get_w(upb)
                a2 = get_a(foreb)
                e1 = g1 - a1
                e2 = g2 - (a2 - a1)
                i1 += e1 * dt
                if i1 > im1:
                    i1 = im1
                elif i1 < -im1:
                    i1 = -im1
                i2 += e2 * dt
                if i2 > im2:
                    i2 = im2
                elif i2 < -im2:
                    i2 = -im2
                t1 = kp1 * e1 + ki1 * i1 - kd1 * w1
                t2 = kp2 * e2 + ki2 * i2 - kd2 * (get_w(foreb) - w1)
                if ga:
                    cf = gb * cos(a2)
                    t1 += ga * cos(a1) + cf
                    t2 += cf
                if t1 > tm1:
                    t1 = tm1
                elif t1 < -tm1:
                    t1 = -tm1
                if t2 > tm2:
                    t2 = tm2
                elif t2 < -tm2:
                    t2 = -tm2
                # Chipmunk zeroes torques after every step: reapply each sub-step.
                set_t(upb, t1 - t2)
                set_t(foreb, t2)
                cp_step(sp, dt)
                if flag[0] and k < last:
                    flag[0] = False
                    self._scan(t0 + (k + 1) * dt)
        else:
            up, fore = self.arm.upper, self.arm.fore
            for k in range(c.substeps):
                a1 = up.angle
                w1 = up.angular_velocity
                e1 = g1 - a1
                e2 = g2 - (fore.angle - a1)
                i1 = min(max(i1 + e1 * dt, -im1), im1)
                i2 = min(max(i2 + e2 * dt, -im2), im2)
                t1 = kp1 * e1 + ki1 * i1 - kd1 * w1
                t2 = kp2 * e2 + ki2 * i2 - kd2 * (fore.angular_velocity - w1)
                if ga:
                    cf = gb * cos(fore.angle)
                    t1 += ga * cos(a1) + cf
                    t2 += cf
                t1 = min(max(t1, -tm1), tm1)
                t2 = min(max(t2, -tm2), tm2)
                up.torque = t1 - t2
                fore.torque = t2
                space.step(dt)
                if flag[0] and k < last:
                    flag[0] = False
                    self._scan(t0 + (k + 1) * dt)
        self._integ = [i1, i2]
        self._nstep += 1
        self.time = self._nstep * c.control_dt
        self._check_physics()
        self._sense()
        if self.record_every and self._nstep % self.record_every == 0:
            self._record()
        return self._obs()

    def run(self, duration: float, until=None):
        """Step for ``duration`` s, or until ``until(world)`` is true. Returns the time run."""
        t0 = self.time
        n = int(round(duration / self.config.control_dt))
        for _ in range(n):
            self.step()
            if until is not None and until(self):
                break
        return self.time - t0

    def _check_physics(self):
        b2 = self.config.bound ** 2
        floor = self.config.table_y - 0.06
        raw = self._raw
        if raw is not None:
            get_p = _lib.cpBodyGetPosition
            states = []
            for b, o in raw["dyn"]:
                v = get_p(b)
                states.append((v.x, v.y, o))
        else:
            states = [(b.position.x, b.position.y, o) for b, o in self._dyn]
        for x, y, is_obj in states:
            # NaN fails every comparison, so "not (<=)" catches it as well as a runaway body.
            if not (x * x + y * y <= b2):
                raise PhysicsError(f"a body left the world or went non-finite at t={self.time:.3f} s: ({x:.3g}, {y:.3g})")
            if is_obj and y < floor:
                raise PhysicsError(f"an object went through the table at t={self.time:.3f} s")

    # ------------------------------------------------------------------ sensing
    def _raw_handles(self) -> dict:
        """Chipmunk pointers of this scene for the fast path (rebuilt with the scene)."""
        arm = self.arm
        hits = self._raw_hits = []
        pa, pb = _ffi.new("cpShape *[1]"), _ffi.new("cpShape *[1]")
        get_shapes = _lib.cpArbiterGetShapes
        owner = {sh._shape: name for sh, name in self._owner.items()}

        def visitor(shapes):
            ptrs = [(s._shape, k) for s, k in shapes] + [(None, None)]
            (me, k), (me2, k2) = ptrs[0], ptrs[1]

            def visit(arb):
                # Same filter as the API path: a hand shape (palm, finger) or a link shape
                # against an object's shape; the shape pointer identifies both.
                p = arb._arbiter
                get_shapes(p, pa, pb)
                sa, sb = pa[0], pb[0]
                if sa == me:
                    other, kk = sb, k
                elif sb == me:
                    other, kk = sa, k
                elif sa == me2:
                    other, kk = sb, k2
                elif sb == me2:
                    other, kk = sa, k2
                else:
                    return
                name = owner.get(other)
                if name is None:
                    return
                cps = _lib.cpArbiterGetContactPointSet(p)
                if cps.count:
                    q = cps.points[0]
                    hits.append((kk, name, (q.pointA.x + q.pointB.x) * 0.5, (q.pointA.y + q.pointB.y) * 0.5))
            return visit

        # Handles kept alive with the scene: pymunk's arbiter iterator reads
        # (body, func, args, kwargs) from them.
        keep = [(b, visitor(shapes), (), {}) for b, shapes in self._contact_plan()]
        return {"space": self.space._space, "upper": arm.upper._body, "fore": arm.fore._body,
                "bodies": [b._body for b, _ in self._contact_plan()], "keep": keep,
                "handles": [_ffi.new_handle(t) for t in keep],
                "dyn": [(b._body, o) for b, o in self._dyn]}

    def _contact_plan(self):
        """[(body, ((shape, k), ...))]: the bodies whose arbiters `_hand_contacts` visits, in
        order, and their shapes that touch: k = 0 palm, 1 finger +1, 2 finger -1, 3 upper
        arm link, 4 forearm link (which shares the palm's body)."""
        arm = self.arm
        up, fore = arm.link_shapes
        return [(arm.fore, ((arm.palm, 0), (fore, 4))),
                (arm.fingers[0], ((arm.finger_shapes[0], 1),)),
                (arm.fingers[1], ((arm.finger_shapes[1], 2),)),
                (arm.upper, ((up, 3),))]

    def _hand_contacts(self) -> list:
        """[(k, object, x, y)]: the first contact point of every arbiter of shape ``k``
        (0 palm, 1 finger +1, 2 finger -1, 3 upper arm link, 4 forearm link) against an
        object shape, in pymunk's arbiter order."""
        raw = self._raw
        if raw is not None:
            hits = self._raw_hits
            hits.clear()
            each, it = _lib.cpBodyEachArbiter, _lib.ext_cpBodyArbiterIteratorFunc
            for b, h in zip(raw["bodies"], raw["handles"]):
                each(b, it, h)
            return list(hits)
        owner, hits = self._owner, []
        for body, shapes in self._contact_plan():
            def visit(arb, body=body, shapes=shapes):
                sa, sb = arb.shapes
                other, mine = (sb, sa) if sa.body is body else (sa, sb)
                if other not in owner:
                    return
                for me, k in shapes:
                    if mine is me:
                        break
                else:
                    return
                pts = arb.contact_point_set.points
                if pts:
                    p = (pts[0].point_a + pts[0].point_b) * 0.5
                    hits.append((k, owner[other], p.x, p.y))

            body.each_arbiter(visit)
        return hits

    def _q_now(self) -> tuple:
        """(shoulder, elbow) rad now, the floats of `joint_angles`."""
        raw = self._raw
        if raw is not None:
            a1 = _lib.cpBodyGetAngle(raw["upper"])
            return (a1, _lib.cpBodyGetAngle(raw["fore"]) - a1)
        a1 = self.arm.upper.angle
        return (a1, self.arm.fore.angle - a1)

    def _scan(self, t):
        """Read the contacts now (at time ``t``, a sub-step's or the control step's end):
        ``_contacts``, ``_touch``, and a "touch" Event for every (object, part) pair that was
        not in contact at the previous scan."""
        arm, hc = self.arm, self.config.hand
        contacts = {}
        hw, flen = hc.palm_half_width, hc.finger_length
        hits = self._hand_contacts()
        if hits:
            bodies = (arm.fore, *arm.fingers)
            # The forearm link's distal cap lies within the palm plate's thickness (its tip
            # is flush with the palm's face): a contact there is the palm's, not the arm's.
            wrist = self.geometry.fore_length - hc.palm_radius
            for k, name, x, y in hits:
                if k >= 3:
                    if k == 3 or arm.fore.world_to_local((x, y)).x <= wrist:
                        contacts[(name, ARM_PART)] = 1.0
                    continue
                loc = bodies[k].world_to_local((x, y))
                if k == 0:
                    q = 1.0 - 0.5 * min(1.0, abs(loc.y) / hw)
                    key = (name, "palm")
                    contacts[key] = max(contacts.get(key, 0.0), q)
                else:
                    side = arm.sides[k - 1]
                    inner = side * loc.y < 0 and loc.x < flen
                    part = "inner_finger" if inner else "finger"
                    key = (name, part)
                    contacts[key] = contacts.get(key, 0.0) + (1.0 if inner else 0.0)
                    contacts[(name, "finger_%+d" % side)] = 1.0
        self._contacts = contacts
        if contacts:
            touch = {}
            for (name, part), v in contacts.items():
                if part == "palm":
                    touch[name] = touch.get(name, 0.0) + 0.5 * v
                elif part == "inner_finger":
                    touch[name] = touch.get(name, 0.0) + 0.25 * min(v, 2.0)
            self._touch = {k: min(1.0, v) for k, v in touch.items()}
            pairs = {k for k in contacts if k[1] in TOUCH_PARTS}
            new = pairs - self._prev_pairs
            if new:
                q = self._q_now()
                for name, part in sorted(new):
                    v = 0.0 if part == ARM_PART else self._touch.get(name, 0.0)
                    self.events.append(Event(t, name, "touch", part, v, q, retina=self._seen(name)))
            if any(v > 0 for v in self._touch.values()):
                self._inner_seen = True
            if any(p[1] != ARM_PART for p in pairs):
                self._last_contact = t
        else:  # the common case: the hand touches nothing
            self._touch = {}
            pairs = set()
        self._prev_pairs = pairs

    def _sense(self):
        t = self.time
        self._contact_flag[0] = False  # the last sub-step's changes: read now
        self._scan(t)
        contacts = self._contacts

        # Palmar reflex (thesis §4.1): close on an inner-surface touch (at any sub-step of
        # this control step), open when hand contact lapses.
        inner_touch, self._inner_seen = self._inner_seen, False
        if self.config.reflex and not self.fingers_closed and inner_touch and t >= self._refractory_until:
            self._close(t)
        if self.fingers_closed:
            if self._grasped is None and t - self._closed_at >= self.config.grasp_settle - 1e-9:
                for name in self.names:
                    if (name, "finger_+1") in contacts and (name, "finger_-1") in contacts:
                        self._grasped = name
                        self.events.append(Event(t, name, "grasp", "fingers", self._touch.get(name, 0.0),
                                                 self._q_now(), retina=self._seen(name)))
                        break
            if t - self._last_contact >= self.config.reflex_lapse:
                self.release()
        for name, obj in self.objects.items():
            for kind, part, value, extent in obj.detect(t):
                self.events.append(Event(t, name, kind, part, float(value), self._q_now(), float(extent),
                                         self._seen(name)))

    def _seen(self, name: str) -> tuple:
        """Where the camera sees object ``name`` now: its percept's centroid (retinal)."""
        return tuple(float(c) for c in self.camera.percept(self.objects[name].shapes).centroid)

    def _close(self, t):
        self.fingers_closed = True
        self._closed_at = t
        self.arm.set_fingers(True)

    def close_fingers(self) -> None:
        """Close the fingers now (as the reflex does)."""
        if not self.fingers_closed:
            self._close(self.time)

    def release(self, refractory: float = 0.3) -> None:
        """Open the fingers; a "release" event if an object was grasped. The reflex stays off
        for ``refractory`` s so the hand can withdraw."""
        if self._grasped is not None:
            self.events.append(Event(self.time, self._grasped, "release", "fingers", 0.0, self._q_now()))
        self._grasped = None
        self.fingers_closed = False
        self._closed_at = None
        self._refractory_until = self.time + refractory
        self.arm.set_fingers(False)

    # ------------------------------------------------------------------ proprioception
    def joint_angles(self) -> np.ndarray:
        """(shoulder, elbow) angles, rad."""
        a1 = self.arm.upper.angle
        return np.array([a1, self.arm.fore.angle - a1])

    def joint_velocities(self) -> np.ndarray:
        """(shoulder, elbow) angular velocities, rad/s."""
        w1 = self.arm.upper.angular_velocity
        return np.array([w1, self.arm.fore.angular_velocity - w1])

    def hand_pose(self) -> np.ndarray:
        """(x, y, theta) of the palm centre, m and rad (theta = the forearm direction)."""
        p = self.arm.fore.local_to_world((self.geometry.fore_length, 0.0))
        return np.array([p.x, p.y, self.arm.fore.angle])

    def touch_score(self, name: str | None = None) -> float:
        """Extent of contact of the hand's inner surfaces now, in [0, 1] (thesis §4.2.3).

        0.5 for the palm (times 1 at its centre down to 0.5 at its edge) plus 0.25 for each
        finger whose inner face touches; for one object, or the best over objects.
        """
        if name is not None:
            self._check_name(name)
            return self._touch.get(name, 0.0)
        return max(self._touch.values(), default=0.0)

    def contacts(self) -> dict:
        """{(object, part): value} of the hand's and arm's contacts at the last control step
        (parts "palm", "inner_finger", "finger", "finger_+1", "finger_-1", "arm")."""
        return dict(self._contacts)

    def grasped_object(self):
        """Name of the object held between the fingers, or None."""
        return self._grasped

    def hand_distance(self, name: str) -> float:
        """Distance from the hand to the surface of object ``name`` now, m (thesis §4.2.4,
        table 4.1: "the distance from the target" of an unsuccessful reach).

        The hand is the palm and both fingers with their real shapes (rounded segments,
        radii included); the object is every one of its visible shapes (the lever's box
        too, not the shelves). The result is the minimum over all shape pairs of the
        gap between the surfaces, and 0 when the hand touches the object (a contact of the
        last control step) or overlaps it.

        Parameters
        ----------
        name : str
            An object of this world.

        Returns
        -------
        float
            m, >= 0.

        Notes
        -----
        For a rounded segment with core ``a + t (b - a)``, ``t`` in [0, 1], and radius
        ``r``, the gap to a convex shape S is ``min_t sd_S(a + t (b - a)) - r`` with
        ``sd_S`` the signed distance to S. Every object shape is convex, so the minimum is
        found exactly from pymunk queries (`_segment_gap`): `Shape.segment_query` with the
        radius for overlap, else the closest vertex-feature pair.
        """
        self._check_name(name)
        if any(k[0] == name and k[1] in ("palm", "inner_finger", "finger") for k in self._contacts):
            return 0.0
        best = math.inf
        for hs in self.arm.hand_shapes:
            b = hs.body
            a, e = b.local_to_world(hs.a), b.local_to_world(hs.b)
            for os_ in self.objects[name].shapes:
                d = _segment_gap(a, e, hs.radius, os_)
                if d < best:
                    best = d
                    if best <= 0.0:
                        return 0.0
        return float(best)

    def _check_name(self, name):
        if name not in self.objects:
            raise ParameterError("object", name, f"one of {self.names}")

    # ------------------------------------------------------------------ grasp outcome
    def lift_test(self, height: float = 0.06, duration: float = 0.6, hold: float = 0.3,
                  tolerance: float = 0.015) -> Outcome:
        """The scripted lift of thesis §4.3.4: raise the hand by ``height`` m over
        ``duration`` s, hold ``hold`` s; the grasp is *stable* when the object moved with the
        hand (its displacement in the hand frame under ``tolerance`` m, still held).

        Records a "lift" event (value 1 stable, 0 unstable) and returns the Outcome.
        Without a grasp it returns the current outcome and records nothing.
        """
        check_positive("lift_test.height", height)
        check_positive("lift_test.duration", duration)
        check_positive("lift_test.hold", hold, allow_zero=True)
        check_positive("lift_test.tolerance", tolerance)
        name = self._grasped
        if name is None:
            return self.outcome()
        obj = self.objects[name]
        fore = self.arm.fore
        rel0 = fore.world_to_local(tuple(obj.position()))
        obj0 = obj.position()
        q_start = self.joint_angles()
        h = self.hand_pose()
        elbow = "down" if q_start[1] >= 0 else "up"
        target = h[:2] + np.array([0.0, height])
        q_end = inverse_any(target, elbow, self.geometry)
        if q_end is None:
            q_end = q_start + np.array([0.05 * np.sign(math.cos(q_start[0])) or 0.05, 0.0])
        n = max(1, int(round(duration / self.config.control_dt)))
        g0 = self.goal.copy()
        for i in range(1, n + 1):
            self.set_goal(g0 + (q_end - q_start) * i / n)
            self.step()
        self.run(hold)
        rel1 = fore.world_to_local(tuple(obj.position()))
        rose = obj.position()[1] - obj0[1]
        stable = (self._grasped == name and (rel1 - rel0).length < tolerance and rose > 0.5 * height)
        self.events.append(Event(self.time, name, "lift", "hand", 1.0 if stable else 0.0, self._q_now(),
                                 retina=self._seen(name)))
        self._lift_results[name] = stable
        return self.outcome(name)

    def outcome(self, name: str | None = None) -> Outcome:
        """Graded outcome so far: STABLE_GRASP only after a passed lift test."""
        if name is not None:
            self._check_name(name)
        best = Outcome.NONE
        for e in self.events:
            if name is not None and e.object != name:
                continue
            if e.kind == "touch" and e.part != ARM_PART:  # an arm link's hit is no touch
                best = max(best, Outcome.TOUCH)
            elif e.kind == "grasp":
                best = max(best, Outcome.UNSTABLE_GRASP)
            elif e.kind == "lift" and e.value > 0:
                best = max(best, Outcome.STABLE_GRASP)
        return Outcome(best)

    def events_of(self, kind: str | None = None, name: str | None = None) -> list:
        """The events of a kind and/or object."""
        if kind is not None and kind not in EVENT_KINDS:
            raise ParameterError("kind", kind, f"one of {EVENT_KINDS}")
        return [e for e in self.events if (kind is None or e.kind == kind) and (name is None or e.object == name)]

    def poke(self, name: str, direction: float = -1.0, impulse: float = 0.2) -> None:
        """An external cause, not the agent (the distractor of the attention ablation, thesis
        §5.1.2): an impulse of ``impulse`` N s now on the object's moving part -- the top
        plate of a squashable (pressed down), the end of a lever's rod (down for
        ``direction`` < 0, up otherwise). The object's own detector reports what follows
        (0.2 N s squashes the default squashable and bends the default lever; 0.05 does
        neither). A tube has no such part: ParameterError."""
        self._check_name(name)
        check_positive("poke.impulse", impulse)
        obj = self.objects[name]
        if obj.kind == "squashable":
            obj.top.apply_impulse_at_local_point((0.0, -float(impulse)), (0.0, 0.0))
        elif obj.kind == "lever":
            j = float(impulse) if direction >= 0 else -float(impulse)
            # the rod's local +y is up when it points toward the body, down when mounted the other way
            obj.rod.apply_impulse_at_local_point((0.0, j * obj.cfg.side), (-obj.cfg.length, 0.0))
        else:
            raise ParameterError("poke.name", name, "a squashable or a lever")

    # ------------------------------------------------------------------ vision
    def percept(self, name: str) -> VisualPercept:
        """Camera + visual routine for the attended object (thesis §4.2.2)."""
        self._check_name(name)
        return self.camera.percept(self.objects[name].shapes)

    def hand_percept(self) -> np.ndarray:
        """Where the eye sees the palm, retinal coordinates (NaN out of view): what the body
        schema learns from (the hand is seen, its position is not told)."""
        return self.camera.locate([self.arm.palm])

    def retina_image(self, name: str | None = None) -> np.ndarray:
        """The retina image of one object, or of all objects."""
        shapes = self.objects[name].shapes if name is not None else [s for o in self.objects.values() for s in o.shapes]
        return self.camera.render(shapes)

    # ------------------------------------------------------------------ observation and snapshots
    def _obs(self) -> dict:
        raw = self._raw
        if raw is not None:
            upb, foreb = raw["upper"], raw["fore"]
            a1, a2 = _lib.cpBodyGetAngle(upb), _lib.cpBodyGetAngle(foreb)
            w1 = _lib.cpBodyGetAngularVelocity(upb)
            p = _lib.cpBodyLocalToWorld(foreb, (self.geometry.fore_length, 0.0))
            return {
                "q": np.array([a1, a2 - a1]),
                "dq": np.array([w1, _lib.cpBodyGetAngularVelocity(foreb) - w1]),
                "hand": np.array([p.x, p.y, a2]),
                "touch": np.array([max(self._touch.values(), default=0.0)]),
                "fingers_closed": int(self.fingers_closed),
            }
        return {
            "q": self.joint_angles(),
            "dq": self.joint_velocities(),
            "hand": self.hand_pose(),
            "touch": np.array([self.touch_score()]),
            "fingers_closed": int(self.fingers_closed),
        }

    def _record(self):
        self.snapshots.append(self.snapshot())

    def snapshot(self) -> dict:
        """Geometry of every shape now, in world coordinates (for rendering)."""
        shapes = []
        for s in self.space.shapes:
            b = s.body
            if isinstance(s, pymunk.Segment):
                a, e = b.local_to_world(s.a), b.local_to_world(s.b)
                shapes.append(("segment", (a.x, a.y, e.x, e.y), s.radius, _role(self, s)))
            elif isinstance(s, pymunk.Circle):
                p = b.local_to_world(s.offset)
                shapes.append(("circle", (p.x, p.y), s.radius, _role(self, s)))
            elif isinstance(s, pymunk.Poly):
                v = [tuple(b.local_to_world(p)) for p in s.get_vertices()]
                shapes.append(("poly", v, 0.0, _role(self, s)))
        return {"time": self.time, "shapes": shapes, "goal": self.goal.copy(),
                "fingers_closed": self.fingers_closed,
                "events": [(e.kind, e.object) for e in self.events if e.time > self.time - 0.3]}


def _quiet_separate(space) -> None:
    """Remove the World's separate callback from ``space`` (see `World._build`)."""
    space.on_collision(CT_ARM, CT_OBJECT, separate=pymunk.empty_callback)


def _point_segment(px, py, ax, ay, dx, dy, ll) -> float:
    """Distance from (px, py) to the segment a + t d, t in [0, 1] (``ll`` = |d|^2)."""
    t = ((px - ax) * dx + (py - ay) * dy) / ll if ll > 0 else 0.0
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def _segment_gap(a, b, radius, shape) -> float:
    """Gap between a rounded segment (core a-b, ``radius``) and a convex pymunk shape, m;
    <= 0 when they touch or overlap.

    Overlap is `Shape.segment_query` with the segment's radius (a swept disc) or an end
    inside the shape. Otherwise the cores are disjoint convex sets in the plane, whose
    distance is attained at a vertex of one of them: the segment's ends against the shape
    (`Shape.point_query`, the shape's own radius included) and the shape's vertices (a
    circle's centre, a segment's ends, a polygon's corners) against the segment's core
    minus the shape's radius. Exact up to rounding.
    """
    if shape.segment_query(a, b, radius) is not None:
        return 0.0
    best = min(shape.point_query(a).distance, shape.point_query(b).distance)
    ax, ay, dx, dy = a.x, a.y, b.x - a.x, b.y - a.y
    ll = dx * dx + dy * dy
    body = shape.body
    if isinstance(shape, pymunk.Circle):
        verts = (body.local_to_world(shape.offset),)
    elif isinstance(shape, pymunk.Segment):
        verts = (body.local_to_world(shape.a), body.local_to_world(shape.b))
    else:
        verts = [body.local_to_world(v) for v in shape.get_vertices()]
    r = shape.radius
    for v in verts:
        d = _point_segment(v.x, v.y, ax, ay, dx, dy, ll) - r
        if d < best:
            best = d
    return best - radius


def _role(world, s) -> str:
    if s.filter.categories & CAT_OBJECT:
        return "object:" + world._owner.get(s, "")
    if s.filter.categories & CAT_TABLE:
        return "table"
    if s.body is world.space.static_body:
        return "shelf"
    return "arm"
