"""Errors raised by neurocausal.

Every bad-input error names the parameter, the value and what is allowed, subclasses
`ValueError`, and stays picklable (studies raise them across worker processes).
"""
from __future__ import annotations

import math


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


def _finite(name: str, value, allowed: str, not_a_number: str) -> float:
    """``float(value)`` when it is a finite number, else ``ParameterError(name, value, ...)``
    with ``not_a_number`` (no number at all) or ``allowed`` (NaN or infinite) as what is
    allowed. The shared first step of the ``check_*`` functions."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, not_a_number) from None
    if not math.isfinite(v):
        raise ParameterError(name, value, allowed)
    return v


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Check a positive parameter.

    Parameters
    ----------
    name : str
        The parameter's name, as the user would write it (``"ReachMap.n_neurons"``).
    value : float
    allow_zero : bool
        Accept 0 too.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ParameterError
        ``value`` is not a finite number > 0 (>= 0 with ``allow_zero``).
    """
    bound = ">= 0" if allow_zero else "> 0"
    v = _finite(name, value, "a finite number " + bound, bound)
    if v < 0 or (v == 0 and not allow_zero):
        raise ParameterError(name, value, "a finite number " + bound)
    return v


def check_finite(name: str, value) -> float:
    """Check a finite number (a learning signal, a reward).

    Parameters
    ----------
    name : str
    value : float

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ParameterError
        Not a number, NaN or infinite.
    """
    return _finite(name, value, "a finite number", "a finite number")


def check_range(name: str, value: float, low: float, high: float) -> float:
    """Check a number in a closed interval.

    Parameters
    ----------
    name : str
    value : float
    low, high : float
        The bounds, both allowed.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ParameterError
        Not finite or outside ``[low, high]``.
    """
    v = _finite(name, value, f"a finite number in [{low}, {high}]", f"a number in [{low}, {high}]")
    if not (low <= v <= high):
        raise ParameterError(name, value, f"a finite number in [{low}, {high}]")
    return v


def check_int(name: str, value: int, low: int = 1, high: int | None = None) -> int:
    """Check an integer (a count, a size).

    Parameters
    ----------
    name : str
    value : int
        Any integral type except ``bool``; floats are refused even when whole.
    low : int
        Smallest allowed value (default 1).
    high : int, optional
        Largest allowed value.

    Returns
    -------
    int
        ``int(value)``.

    Raises
    ------
    ParameterError
        Not an integer, or outside ``[low, high]``.
    """
    import numbers

    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(name, value, allowed)
    if value < low or (high is not None and value > high):
        raise ParameterError(name, value, allowed)
    return int(value)
