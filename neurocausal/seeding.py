"""One seed in, a tree of seeds out (CONVENTIONS 7).

Every random stream in a run — the world, each circuit, brian2's own ``seed`` — is derived
from one integer through `numpy.random.SeedSequence`. Children are keyed by *name*, not by
spawn order, so adding a new consumer never changes the streams of the existing ones.
"""
from __future__ import annotations

import zlib

import numpy as np

from .errors import ParameterError


def _key(name: str) -> int:
    # crc32 is stable across processes and Python versions (unlike hash()).
    return zlib.crc32(name.encode("utf-8"))


class SeedTree:
    """A named tree of `numpy.random.SeedSequence` streams rooted at one seed.

    Parameters
    ----------
    seed : int
        The root seed, a non-negative integer.

    Examples
    --------
    >>> tree = SeedTree(1)
    >>> rng = tree.rng("world")              # a numpy Generator for the world
    >>> sub = tree.child("reach_map")        # a subtree for one circuit
    >>> s = sub.int_seed("brian2")           # an int for brian2.seed()
    """
    _state = ("seed",)   # persisted by neurocausal.agentfile

    def __init__(self, seed: int, _path: tuple[int, ...] = ()):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError("seed", seed, "a non-negative integer")
        self.seed = int(seed)
        self._path = tuple(_path)

    def sequence(self, name: str | None = None) -> np.random.SeedSequence:
        """The SeedSequence of this node, or of its child ``name``."""
        path = self._path if name is None else self._path + (_key(name),)
        return np.random.SeedSequence(entropy=self.seed, spawn_key=path)

    def child(self, name: str) -> "SeedTree":
        """The subtree named ``name``."""
        return SeedTree(self.seed, self._path + (_key(name),))

    def rng(self, name: str) -> np.random.Generator:
        """A fresh `numpy.random.Generator` for the stream ``name``."""
        return np.random.default_rng(self.sequence(name))

    def int_seed(self, name: str) -> int:
        """A 31-bit integer seed for the stream ``name`` (for brian2.seed, pymunk, ...)."""
        return int(self.sequence(name).generate_state(1, dtype=np.uint32)[0] >> 1)


def as_generator(rng: "np.random.Generator | int | None", name: str = "rng") -> np.random.Generator:
    """A `numpy.random.Generator` from what a function was given (never the global state).

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        A Generator (returned as is), a non-negative integer seed, or None (fresh OS
        entropy: not reproducible).
    name : str
        The argument's name, for the error message.

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    neurocausal.errors.ParameterError
        Anything else (e.g. the ``numpy.random`` module, a negative seed, a bool).
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise ParameterError(name, rng, "a numpy.random.Generator or a non-negative integer seed")
