"""neurocausal: a spiking model of how an agent learns causative actions.

The core (this package) holds population codes, plasticity, the two realisations
(spiking brian2 / rate numpy) and the sensorimotor loop. It imports no pymunk; brian2 is
imported only by the spiking backend, on first use.

Subpackages
-----------
neurocausal.worlds
    The pymunk world: arm, hand, objects, camera (knows nothing of brains).
neurocausal.circuits
    Brain areas built from the core (knows nothing of pymunk).
"""
import os as _os

# circuits/ and worlds/ live beside this folder and are *installed* as neurocausal.circuits
# and neurocausal.worlds (setuptools package-dir). When this package is imported straight
# from a source checkout instead (``python -m pytest`` in the repository puts it first on
# sys.path, ahead of the installed copy), let the subpackages resolve from the checkout too.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if not _os.path.isdir(_os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "worlds")) and all(
        _os.path.isfile(_os.path.join(_root, sub, "__init__.py")) for sub in ("circuits", "worlds")):
    __path__.append(_root)  # noqa: F821 (the package's own __path__)

from .errors import FileFormatError, ParameterError, PhysicsError
from .seeding import SeedTree
from .versions import versions

__version__ = "0.1.0"
__all__ = ["ParameterError", "FileFormatError", "PhysicsError", "SeedTree", "versions", "__version__"]
