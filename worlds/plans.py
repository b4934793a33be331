"""Scripted plans: analytic IK plus waypoints (thesis §3.4.1, §4.3.2, §5.1.5).

They prove that every affordance is physically achievable in this world, and give the
demo and the tests their reference behaviour. The learning model never uses them.

- `touch`: reach the object's surface and press lightly (palm on the tube; finger tips on
  the squashable's top plate or the lever's end).
- `grasp`: reach the tube with the palm (elbow down), let the palmar reflex close the
  fingers, then the lift test (§4.3.4).
- `squash`: above the top plate, then through toward a point below the bottom plate
  (§5.1.5). Elbow up, so the hand comes down on it.
- `bend`: at the lever's end, then down (from above, elbow up) or up (from below, elbow down).

Elbow-up plans first fold the arm up by the face and straighten it pointing above the
workspace, so that no link sweeps through an object on the way.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from neurocausal.errors import ParameterError

from .kinematics import inverse, inverse_any
from .scene import Outcome, World

PLANS = ("touch", "grasp", "squash", "bend_down", "bend_up")
CAUSATIVE = ("squash", "bend")
TIP_MARGIN = 0.005  # m, finger tip radius and a little more


@dataclass
class PlanResult:
    """What a scripted plan did: the events, the outcome and the time it took."""

    plan: str
    object: str
    outcome: Outcome
    events: list = field(default_factory=list)
    time: float = 0.0
    reached: bool = True

    def kinds(self, name: str | None = None) -> set:
        return {e.kind for e in self.events if name is None or e.object == name}

    def as_dict(self) -> dict:
        return {"plan": self.plan, "object": self.object, "outcome": self.outcome.name,
                "reward": self.outcome.reward, "time": round(self.time, 3), "reached": self.reached,
                "events": [{"time": round(e.time, 3), "object": e.object, "kind": e.kind, "part": e.part,
                            "value": round(float(e.value), 4)} for e in self.events]}


def goto(world: World, q, tol: float = 0.03, timeout: float = 1.5, until=None) -> bool:
    """Set the goal to ``q`` and step until every joint is within ``tol`` rad of it (and
    nearly still), ``until(world)`` holds, or ``timeout`` s pass. True if it arrived."""
    world.set_goal(q)
    goal = world.goal
    n = int(round(timeout / world.config.control_dt))
    for _ in range(n):
        world.step()
        if until is not None and until(world):
            return True
        if np.max(np.abs(world.joint_angles() - goal)) < tol and np.max(np.abs(world.joint_velocities())) < 0.5:
            return True
    return False


def _ik(world, xy, elbow, extension=0.0):
    """IK on the asked branch; if out of reach, pull the point toward the shoulder."""
    xy = np.asarray(xy, dtype=float)
    for scale in np.linspace(1.0, 0.8, 9):
        q = inverse(xy * scale, elbow, world.geometry, extension)
        if q is not None:
            return q
    q = inverse_any(xy, elbow, world.geometry, extension)
    if q is None:
        raise ParameterError("plan target", tuple(xy), "a point the arm can reach")
    return q


# Joint-space route into an elbow-up posture above the workspace (rad).
_FOLD_UP = np.array([1.45, 2.4])
_HIGH_UP = np.array([1.45, -0.3])


def _elbow_up_route(world):
    if world.joint_angles()[1] < 0:
        return
    # Ramped, not jumped: a saturated swing of the folded arm overshoots into the workspace.
    ramp(world, _FOLD_UP, 0.6)
    ramp(world, _HIGH_UP, 0.4)
    goto(world, _HIGH_UP, tol=0.15, timeout=0.6)


def _tip(world) -> float:
    h = world.config.hand
    return h.finger_length + h.finger_radius


def touch_target(world: World, name: str):
    """(point, elbow, extension) of the touch plan for an object: where the hand presses."""
    obj = world.objects[name]
    c = world.config
    if obj.kind == "tube":
        return np.asarray(world.placements[name]), "down", c.hand.palm_radius + obj.cfg.radius - 0.002
    if obj.kind == "squashable":
        top = obj.top.position
        return np.array([top.x, top.y + obj.cfg.thickness / 2]), "up", _tip(world) - 0.002
    end = obj.end()
    return np.array([end[0] + 0.02, end[1] + obj.cfg.radius]), "up", _tip(world) - 0.002


def ramp(world: World, q, duration: float, until=None) -> bool:
    """Move the goal linearly in joint space from the current goal to ``q`` over
    ``duration`` s (a slow, controlled approach); stop early when ``until(world)`` holds."""
    g0 = world.goal.copy()
    q = np.asarray(q, dtype=float)
    n = max(1, int(round(duration / world.config.control_dt)))
    for i in range(1, n + 1):
        world.set_goal(g0 + (q - g0) * i / n)
        world.step()
        if until is not None and until(world):
            return True
    return False


def glide(world: World, xy, elbow: str, extension: float, duration: float = 0.8, until=None) -> bool:
    """Move the point ``extension`` m in front of the palm along a straight Cartesian line
    from where the goal puts it now to ``xy`` over ``duration`` s (goals from analytic IK on
    one branch), then settle. Keeps the links from sweeping through objects."""
    from .kinematics import forward

    p0 = forward(world.goal, world.geometry, extension)
    p1 = np.asarray(xy, dtype=float)
    n = max(1, int(round(duration / world.config.control_dt)))
    for i in range(1, n + 1):
        q = inverse(p0 + (p1 - p0) * i / n, elbow, world.geometry, extension)
        if q is not None:
            world.set_goal(q)
        world.step()
        if until is not None and until(world):
            return True
    return goto(world, _ik(world, p1, elbow, extension), timeout=0.6, until=until)


def _from_above(world, xy, extension):
    """Elbow-up route, then a vertical descent to ``xy`` from well above it."""
    _elbow_up_route(world)
    for dy in (0.10, 0.08, 0.065, 0.05):  # as high as the arm reaches, straight above
        q = inverse((xy[0], xy[1] + dy), "up", world.geometry, extension)
        if q is not None:
            break
    else:
        q = _ik(world, (xy[0], xy[1] + 0.05), "up", extension)
    goto(world, q, timeout=1.2)
    glide(world, xy, "up", extension, duration=0.6)


def touch(world: World, name: str, hold: float = 1.0, press: float | None = None, approach_time: float = 1.0) -> PlanResult:
    """Reach-to-touch (thesis §4.2): move to a point in front of the surface, then approach
    it slowly (the goal ramps to ``press`` m inside the surface over ``approach_time`` s);
    at the first touch the goal freezes at the current posture (the touch ends the reach,
    §4.2.1), which keeps the contact light; hold ``hold`` s. ``press`` defaults to 1 cm, and
    to 7 cm for the lever (its thin rod can pass between the open fingers to the palm)."""
    t0, n0 = world.time, len(world.events)
    point, elbow, ext = touch_target(world, name)
    if elbow == "up":
        _from_above(world, point + np.array([0.0, 0.04]), ext)
    else:
        goto(world, _ik(world, point, elbow, ext + 0.07), timeout=1.5)
    if press is None:
        press = 0.07 if world.objects[name].kind == "lever" else 0.01
    touched = _event_on(world, n0, name, "touch")
    reached = ramp(world, _ik(world, point, elbow, ext - press), approach_time, until=touched)
    if reached:
        world.set_goal(world.joint_angles())
    world.run(hold)
    return PlanResult("touch", name, world.outcome(name), world.events[n0:], world.time - t0, reached)


def grasp(world: World, name: str, lift: bool = True) -> PlanResult:
    """Reach-to-grasp and lift (thesis §4.3.4): palm to the tube, the reflex closes the
    fingers, then `World.lift_test` (skipped with ``lift=False``: then the outcome is at
    best UNSTABLE_GRASP)."""
    t0, n0 = world.time, len(world.events)
    c = world.config
    centre = np.asarray(world.objects[name].position())
    ext = c.hand.palm_radius + world.objects[name].cfg.radius
    goto(world, _ik(world, centre, "down", ext + 0.07), timeout=1.5)
    # Aim slightly beyond contact so the palm presses in and the reflex triggers.
    goto(world, _ik(world, centre, "down", ext - 0.01), tol=0.05, timeout=1.5,
         until=lambda w: w.grasped_object() == name)
    world.run(0.6, until=lambda w: w.grasped_object() == name)
    if lift:
        world.lift_test()
    return PlanResult("grasp", name, world.outcome(name), world.events[n0:], world.time - t0,
                      world.grasped_object() == name or not lift)


def _event_on(world, n0, name, kind):
    # A touch ends a reach only when the hand made it, not an arm link (part "arm").
    return lambda w: any(e.kind == kind and e.object == name and e.part != "arm" for e in w.events[n0:])


def squash(world: World, name: str, depth: float = 0.06, push_time: float = 1.5) -> PlanResult:
    """Squash (thesis §5.1.5): finger tips above the top plate, then toward a point
    ``depth`` m below the bottom plate, until the squash event or ``push_time`` s."""
    t0, n0 = world.time, len(world.events)
    obj = world.objects[name]
    x = obj.top.position.x
    top = obj.top.position.y + obj.cfg.thickness / 2
    bottom = obj.bottom.position.y - obj.cfg.thickness / 2
    _from_above(world, (x, top + 0.03), _tip(world))
    reached = goto(world, _ik(world, (x, bottom - depth), "up", _tip(world)), tol=0.01, timeout=push_time,
                   until=_event_on(world, n0, name, "squash"))
    world.run(0.2)
    return PlanResult("squash", name, world.outcome(name), world.events[n0:], world.time - t0, reached)


def bend(world: World, name: str, direction: str = "down", travel: float = 0.16, push_time: float = 1.5) -> PlanResult:
    """Bend (thesis §5.1.5): at the lever's end, then ``travel`` m down (from above) or up
    (from below), until the bend event or ``push_time`` s."""
    if direction not in ("down", "up"):
        raise ParameterError("bend.direction", direction, "'down' or 'up'")
    t0, n0 = world.time, len(world.events)
    obj = world.objects[name]
    end = obj.end()
    x = end[0] + 0.025  # a little inboard of the tip so the hand does not slip off it
    clear = obj.cfg.radius + 0.03
    if direction == "down":
        _from_above(world, (x, end[1] + clear), _tip(world))
        target = (x, end[1] - travel)
        elbow = "up"
    else:
        goto(world, _ik(world, (x - 0.03, end[1] - clear - 0.04), "down", _tip(world) + 0.04), timeout=1.5)
        goto(world, _ik(world, (x, end[1] - clear), "down", _tip(world)), timeout=1.5)
        target = (x, end[1] + travel)
        elbow = "down"
    reached = goto(world, _ik(world, target, elbow, _tip(world)), tol=0.01, timeout=push_time,
                   until=_event_on(world, n0, name, "bend"))
    world.run(0.2)
    return PlanResult("bend_" + direction, name, world.outcome(name), world.events[n0:], world.time - t0, reached)


def run_plan(world: World, plan: str, name: str) -> PlanResult:
    """Run a scripted plan by name (one of PLANS) on object ``name``."""
    if plan not in PLANS:
        raise ParameterError("plan", plan, f"one of {PLANS}")
    world._check_name(name)
    if plan == "touch":
        return touch(world, name)
    if plan == "grasp":
        return grasp(world, name)
    if plan == "squash":
        return squash(world, name)
    return bend(world, name, plan.split("_")[1])


EXPECTED = {"touch": None, "grasp": "grasp", "squash": "squash", "bend_down": "bend", "bend_up": "bend"}
KIND_OF_PLAN = {"touch": "tube", "grasp": "tube", "squash": "squashable", "bend_down": "lever", "bend_up": "lever"}
