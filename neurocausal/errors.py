"""Errors raised by neurocausal.

Every bad-input error names the parameter, the value and what is allowed, subclasses
`ValueError`, and stays picklable (studies raise them across worker processes).
"""
from __future__ import annotations


class ParameterError(ValueError):
    """A parameter outside its allowed range.

    Parameters
    ----------
    name : str
        Qualified name of the parameter, e.g. ``"ReachMap.n_neurons"``.
    value : object
        The value that was given.
    allowed : str
        What is allowed, phrased to follow "must be", e.g. ``"> 0"``.

    Examples
    --------
    >>> str(ParameterError("ReachMap.n_neurons", -3, "> 0"))
    'ReachMap.n_neurons: must be > 0 (got -3)'
    """

    def __init__(self, name: str, value: object, allowed: str):
        # Pass all three to Exception so that pickling round-trips them.
        super().__init__(name, value, allowed)
        self.name, self.value, self.allowed = name, value, allowed

    def __str__(self) -> str:
        return f"{self.name}: must be {self.allowed} (got {self.value!r})"


class FileFormatError(ValueError):
    """A saved file that is corrupted, truncated or from an incompatible version."""


class PhysicsError(RuntimeError):
    """The physics simulation blew up (non-finite state, a body leaving the world)."""


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``float(value)`` if it is finite and > 0 (or >= 0), else raise ParameterError."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, ">= 0" if allow_zero else "> 0") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ParameterError(name, value, "a finite number " + (">= 0" if allow_zero else "> 0"))
    return v


def check_finite(name: str, value) -> float:
    """Return ``float(value)`` if it is a finite number, else raise ParameterError."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number") from None
    if not math.isfinite(v):
        raise ParameterError(name, value, "a finite number")
    return v


def check_range(name: str, value: float, low: float, high: float) -> float:
    """Return ``float(value)`` if it is finite and in [low, high], else raise ParameterError."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, f"a number in [{low}, {high}]") from None
    if not math.isfinite(v) or not (low <= v <= high):
        raise ParameterError(name, value, f"a finite number in [{low}, {high}]")
    return v


def check_int(name: str, value: int, low: int = 1, high: int | None = None) -> int:
    """Return ``int(value)`` if it is an integer in [low, high], else raise ParameterError."""
    import numbers

    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(name, value, allowed)
    if value < low or (high is not None and value > high):
        raise ParameterError(name, value, allowed)
    return int(value)
