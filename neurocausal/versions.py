"""Versions of everything that makes a result, recorded with every result.

Reads installed package metadata only, so calling it imports neither brian2 nor pymunk
(the layering rules of DESIGN.md hold).
"""
from __future__ import annotations

import platform
import sys
from importlib import metadata

_PACKAGES = ("neurocausal", "numpy", "scipy", "brian2", "pymunk", "matplotlib", "cython")


def versions() -> dict:
    """Return ``{"python": ..., "platform": ..., "<package>": version or None}``."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out
