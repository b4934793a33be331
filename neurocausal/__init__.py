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
from .errors import FileFormatError, ParameterError, PhysicsError
from .seeding import SeedTree
from .versions import versions

__version__ = "0.1.0"
__all__ = ["ParameterError", "FileFormatError", "PhysicsError", "SeedTree", "versions", "__version__"]
