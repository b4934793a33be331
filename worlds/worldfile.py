"""The world as a JSON file: what `neurocausal world --json` prints and ``--world FILE.json``
reads (issue 18: the arm and the objects can change, and a saved agent records its world).

The file is a nested object of sections and keys, SI units (m, rad, kg, N/m)::

    {"arm": {"upper_length": 0.30, "fore_length": 0.25},
     "tube": {"radius": 0.02},
     "squashable": {"width": 0.09, "height": 0.055},
     "lever": {"length": 0.12, "pivot_height": 0.02, "rest_angle": 0.0},
     "variation": {"tube_radius": 0.3},
     "workspace": {"r_min": 0.34, "r_max": 0.47, "restricted_r": [0.36, 0.47]}}

Any key may be left out (it keeps its default), none may be unknown. ``variation`` holds the
per-placement half-ranges of `ObjectVariation`. The keys name what a person measures (a
squashable's outer width and height), and `WorldConfig` holds what the physics builds from
(half width; gap and plate thickness, scaled together). ``workspace`` is where the experimenter
places objects (radii from the shoulder, m); its keys are set together, so a file may move the
whole annulus outward. A longer arm needs a workspace of its own: the default one clears the
default arm's elbow, and the upper arm of a longer one sweeps through objects placed near it.
"""
from __future__ import annotations

import json
import math
import pathlib
from dataclasses import replace

from neurocausal.errors import ParameterError

from .objects import ObjectVariation
from .scene import WorldConfig

__all__ = ["WORLD_KEYS", "world_to_dict", "world_from_dict", "read_world", "world_differences"]


def _geom(key):
    return (lambda c: getattr(c.arm.geometry, key),
            lambda c, v: replace(c, arm=replace(c.arm, geometry=replace(c.arm.geometry, **{key: v}))))


def _field(section, key, scale=1.0):
    return (lambda c: getattr(getattr(c, section), key) * scale,
            lambda c, v: replace(c, **{section: replace(getattr(c, section), **{key: v / scale})}))


def _squash_height():
    def get(c):
        return c.squashable.gap + c.squashable.thickness

    def put(c, v):
        f = v / get(c)  # the gap and the plates scale together (the squash threshold stays below the gap)
        return replace(c, squashable=replace(c.squashable, gap=c.squashable.gap * f,
                                             thickness=c.squashable.thickness * f))
    return get, put


# section -> key -> (get, set, kind); kind "number" or "pair" (a (low, high) of numbers);
# set None for the keys of a section in _JOINT_SECTIONS.
WORLD_KEYS = {
    "arm": {"upper_length": (*_geom("upper_length"), "number"), "fore_length": (*_geom("fore_length"), "number"),
            "shoulder_limits": (*_geom("shoulder_limits"), "pair"), "elbow_limits": (*_geom("elbow_limits"), "pair"),
            "upper_mass": (*_field("arm", "upper_mass"), "number"), "fore_mass": (*_field("arm", "fore_mass"), "number")},
    "tube": {"radius": (*_field("tube", "radius"), "number"), "mass": (*_field("tube", "mass"), "number")},
    "squashable": {"width": (*_field("squashable", "half_width", 2.0), "number"),
                   "height": (*_squash_height(), "number"),
                   "tilt": (*_field("squashable", "tilt"), "number"),
                   "stiffness": (*_field("squashable", "stiffness"), "number")},
    "lever": {"length": (*_field("lever", "length"), "number"),
              "pivot_height": (*_field("lever", "box_half"), "number"),
              "rest_angle": (*_field("lever", "rest_angle"), "number"),
              "side": (*_field("lever", "side"), "number"),
              "stop": (*_field("lever", "stop"), "number"),
              "stiffness": (*_field("lever", "stiffness"), "number")},
    "variation": {k: (*_field("variation", k), "number") for k in ObjectVariation.__dataclass_fields__},
    # no setter: `world_from_dict` sets the section's keys together (r_min and r_max bound each other)
    "workspace": {"r_min": (lambda c: c.workspace.r_min, None, "number"),
                  "r_max": (lambda c: c.workspace.r_max, None, "number"),
                  "restricted_r": (lambda c: c.workspace.restricted_r, None, "pair")},
}
# sections whose keys constrain each other: all their keys are set in one step (r_min below r_max)
_JOINT_SECTIONS = ("workspace",)


def world_to_dict(config: WorldConfig | None = None) -> dict:
    """The world's configuration as the nested dict of the world file (every key)."""
    c = config if config is not None else WorldConfig()
    if not isinstance(c, WorldConfig):
        raise ParameterError("world_to_dict.config", config, "a WorldConfig")
    out = {}
    for section, keys in WORLD_KEYS.items():
        out[section] = {}
        for key, (get, _, kind) in keys.items():
            v = get(c)
            out[section][key] = [float(v[0]), float(v[1])] if kind == "pair" else float(v)
    return out


def _number(where: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ParameterError(where, v, "a finite number")
    return float(v)


def world_from_dict(d, base: WorldConfig | None = None, where: str = "world") -> WorldConfig:
    """A `WorldConfig`: ``base`` (default the default world) with the keys of ``d`` set.

    Raises `ParameterError` naming the key (``world.arm.upper_lenght``) for an unknown
    section or key, a value that is not a number, or a value the world refuses (a
    negative length, joint limits that exclude the rest posture, ...).
    """
    c = base if base is not None else WorldConfig()
    if not isinstance(d, dict):
        raise ParameterError(where, type(d).__name__, f"a JSON object of sections among {sorted(WORLD_KEYS)}")
    for section, keys in d.items():
        if section not in WORLD_KEYS:
            raise ParameterError(f"{where}.{section}", "an unknown section", f"sections among {sorted(WORLD_KEYS)}")
        if not isinstance(keys, dict):
            raise ParameterError(f"{where}.{section}", keys, f"an object of keys among {sorted(WORLD_KEYS[section])}")
        values = {}
        for key, v in keys.items():
            name = f"{where}.{section}.{key}"
            if key not in WORLD_KEYS[section]:
                raise ParameterError(name, "an unknown key", f"keys among {sorted(WORLD_KEYS[section])}")
            if WORLD_KEYS[section][key][2] == "pair":
                if not isinstance(v, (list, tuple)) or len(v) != 2:
                    raise ParameterError(name, v, "a [low, high] pair of numbers")
                v = (_number(name, v[0]), _number(name, v[1]))
            else:
                v = _number(name, v)
            values[key] = v
        if section in _JOINT_SECTIONS and values:
            try:
                c = replace(c, **{section: replace(getattr(c, section), **values)})
            except ParameterError as err:
                named = [k for k in values if err.name.endswith("." + k)]
                key = named[0] if named else next(iter(values))
                allowed = err.allowed if named else f"a value the world accepts ({err})"
                raise ParameterError(f"{where}.{section}.{key}", values[key], allowed) from None
            continue
        for key, v in values.items():
            try:
                c = WORLD_KEYS[section][key][1](c, v)   # a new WorldConfig: its own checks run (the rest posture within the limits, ...)
            except ParameterError as err:
                # the world's own rule, named by the file's key (the value is the file's)
                allowed = err.allowed if err.value == v else f"a value the world accepts ({err})"
                raise ParameterError(f"{where}.{section}.{key}", v, allowed) from None
    return c


def read_world(path) -> WorldConfig:
    """The `WorldConfig` of a world file (`world_from_dict` on its JSON); an unreadable or
    malformed file raises `ParameterError` naming the path."""
    p = pathlib.Path(path)
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError("--world", str(p), "an existing JSON file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ParameterError("--world", str(p), f"a readable JSON file ({err})") from None
    return world_from_dict(d, where=f"{p.name}")


def world_differences(a: dict | None, b: dict | None) -> list:
    """The ``section.key`` names whose values differ between two world dicts (None: the
    default world)."""
    a = world_to_dict() if a is None else a
    b = world_to_dict() if b is None else b
    out = []
    for section in sorted(set(a) | set(b)):
        sa, sb = a.get(section, {}), b.get(section, {})
        for key in sorted(set(sa) | set(sb)):
            if sa.get(key) != sb.get(key):
                out.append(f"{section}.{key}")
    return out
