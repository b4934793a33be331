"""Declared state: what a stateful object persists, and the walk that reads and writes it.

A class says which of its attributes an agent file keeps, in the order they are written (as
pymunk's bodies list their pickled attributes)::

    class VTA:
        _state = ("v",)

Each declared attribute holds one of

- a numeric `numpy.ndarray`: an *array*, restored in place (same shape);
- a `numpy.random.Generator`: a *generator*, restored through ``bit_generator.state``;
- an ``int`` or ``float``: a *number*, restored with its type;
- an object whose class declares ``_state``: a *child*, walked under ``<name>.``;
- a ``list``, ``tuple`` or ``dict`` of arrays, generators or children, walked under
  ``<name>.<index or key>.`` (numbers inside containers are configuration, not walked);
- ``None``: nothing yet (state that exists after first use: `NONE`);
- anything else (a log, a history: JSON-able records): a *record*, which the agent file keeps
  only for the top-level object.

``_state_optional`` names declared attributes that may be missing on the object (set later,
e.g. by training) and whose state may be missing from a file (the run counters of a
realisation the file was not saved with). An object reached twice (a population code shared
by two maps) is walked once, under the first path, as pickle's memo does.

A class without a ``_state`` declaration cannot be walked: `walk` raises `StateError`,
naming the path, rather than silently dropping what it holds. ``_state = ()`` declares an
object with nothing to keep.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ARRAY", "GENERATOR", "NUMBER", "RECORD", "NONE", "Entry", "Walk", "StateError", "declared",
           "optional", "retired", "is_stateful", "walk", "missing_declared"]

ARRAY, GENERATOR, NUMBER, RECORD, NONE = "array", "generator", "number", "record", "none"
_ARRAY_KINDS = "fiub"


class StateError(TypeError):
    """A declaration that cannot be walked (an undeclared class, a declared attribute that
    does not exist, a value of a kind the agent file cannot keep)."""


@dataclass
class Entry:
    """One declared value: its ``path`` (``"cmap.maps.squash.0.weights"``), ``kind``
    (`ARRAY`, `GENERATOR`, `NUMBER`, `RECORD`, `NONE`), the ``value``, and where it lives
    (``holder[key]`` for a container, ``getattr(holder, key)`` otherwise), so that it can be
    written back without resolving the path again."""

    path: str
    kind: str
    value: object
    holder: object
    key: object
    optional: bool = False

    def put(self, value) -> None:
        """Replace the value in its holder (an attribute or a container item)."""
        if isinstance(self.holder, (dict, list)):
            self.holder[self.key] = value
        else:
            setattr(self.holder, self.key, value)


@dataclass
class Walk:
    """The result of `walk`: ``entries`` by path, in declaration order, and the paths of the
    optional attributes met on the way (present or not)."""

    entries: dict = field(default_factory=dict)
    optional_paths: list = field(default_factory=list)

    def under_optional(self, path: str) -> bool:
        """Whether ``path`` lies under an optional declared attribute."""
        return any(path == p or path.startswith(p + ".") for p in self.optional_paths)

    def under_none(self, path: str) -> bool:
        """Whether a holder on the way to ``path`` is `NONE` here (working state that a
        fresh object does not have yet)."""
        parts = path.split(".")
        return any(self.entries.get(".".join(parts[:i]), Entry("", "", None, None, None)).kind == NONE
                   for i in range(1, len(parts)))

    def of_kind(self, kind: str) -> dict:
        return {p: e for p, e in self.entries.items() if e.kind == kind}


def declared(obj) -> tuple:
    """The ``_state`` declaration of ``obj``'s class. Raises `StateError` if it has none."""
    names = getattr(type(obj), "_state", None)
    if not isinstance(names, tuple):
        raise StateError(f"{type(obj).__module__}.{type(obj).__qualname__} declares no _state (a tuple of the "
                         "attribute names it persists; () for none)")
    return names


def retired(obj) -> tuple:
    """The ``_state_retired`` names of ``obj``'s class: state that older files carry and a
    load drops (default none)."""
    return tuple(getattr(type(obj), "_state_retired", ()))


def optional(obj) -> tuple:
    """The ``_state_optional`` names of ``obj``'s class (default none)."""
    return tuple(getattr(type(obj), "_state_optional", ()))


def is_stateful(obj) -> bool:
    """Whether ``obj``'s class declares the state it persists."""
    return not isinstance(obj, type) and isinstance(getattr(type(obj), "_state", None), tuple)


def walk(obj, prefix: str = "", skip=()) -> Walk:
    """Every declared value under ``obj``, by path (``prefix`` + attribute path).

    Parameters
    ----------
    obj : object
        An instance of a class that declares ``_state``.
    prefix : str
        Prepended to every path.
    skip : iterable of objects
        Objects not to walk (saved elsewhere), as if already met.
    """
    out = Walk()
    _walk_object(obj, prefix, out, {id(o) for o in skip} | {id(obj)}, inherited=False)
    return out


def _walk_object(obj, prefix: str, out: Walk, seen: set, inherited: bool) -> None:
    names, opt = declared(obj), optional(obj)
    for name in names:
        path = f"{prefix}{name}"
        is_opt = inherited or name in opt
        if name in opt and not inherited:
            out.optional_paths.append(path)
        if not hasattr(obj, name):
            if name in opt:
                continue
            raise StateError(f"{path}: {type(obj).__qualname__} declares {name!r} in _state but has no such attribute")
        _visit(obj, name, getattr(obj, name), path, out, seen, is_opt, in_container=False)


def _visit(holder, key, value, path: str, out: Walk, seen: set, opt: bool, in_container: bool) -> None:
    def add(kind):
        out.entries[path] = Entry(path, kind, value, holder, key, opt)

    if isinstance(value, np.ndarray):
        if value.dtype.kind not in _ARRAY_KINDS:
            raise StateError(f"{path}: an array of dtype {value.dtype}, the agent file keeps numeric arrays only")
        if id(value) not in seen:
            seen.add(id(value))
            add(ARRAY)
    elif isinstance(value, np.random.Generator):
        add(GENERATOR)
    elif value is None:
        add(NONE)
    elif isinstance(value, (bool, np.bool_, str, bytes)):
        if not in_container:
            add(RECORD)
    elif isinstance(value, (int, float, np.integer, np.floating)):
        if not in_container:
            add(NUMBER)
    elif is_stateful(value):
        if id(value) not in seen:
            seen.add(id(value))
            _walk_object(value, path + ".", out, seen, opt)
    elif isinstance(value, (list, tuple, dict)):
        if _plain(value):
            if not in_container:
                add(RECORD)          # records (a log, a history), or nothing yet
            return
        items = list(value.items()) if isinstance(value, dict) else list(enumerate(value))
        if id(value) in seen:
            return
        seen.add(id(value))
        for k, v in items:
            if isinstance(k, (str, int)):
                _visit(value, k, v, f"{path}.{k}", out, seen, opt, in_container=True)
    else:
        raise StateError(f"{path}: a {type(value).__module__}.{type(value).__qualname__}, which declares no _state "
                         "(add one to its class)")


def _plain(value) -> bool:
    """Whether ``value`` is JSON-like data only (no arrays, generators or objects)."""
    if value is None or isinstance(value, (bool, str, int, float, np.integer, np.floating)):
        return True
    if isinstance(value, dict):
        return all(_plain(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_plain(v) for v in value)
    return False


def missing_declared(obj) -> list:
    """The declared, non-optional attribute names ``obj`` lacks (empty for a well-formed
    object; the tests check every stateful class with it)."""
    return [n for n in declared(obj) if n not in optional(obj) and not hasattr(obj, n)]
