"""V1: the attended object's retinal location as a population code (thesis §4.2.2).

The world's visual routine reads the attended object's centroid off the retina image, in
retinal coordinates in [-1, 1]^2; V1 turns it into the activity of a grid of neurons with
Gaussian receptive fields. (The thesis fed the centroid to an MLP directly; a population code
is what the cortex has and what the spiking realisation needs.)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_int, check_positive
from neurocausal.population import GridCode


@dataclass(frozen=True)
class RetinaParams:
    """Receptive-field grid of V1 (thesis §4.2.2).

    shape : (int, int)
        Neurons along the retinal x and y axes over [-1, 1]^2.
    sigma : float
        Receptive-field width in retinal units (the visual field is 2 wide).
    """

    shape: tuple = (40, 40)
    sigma: float = 0.06

    def __post_init__(self):
        if len(tuple(self.shape)) != 2:
            raise ParameterError("RetinaParams.shape", self.shape, "a pair of integers")
        for d, s in enumerate(self.shape):
            check_int(f"RetinaParams.shape[{d}]", s, low=2)
        check_positive("RetinaParams.sigma", self.sigma)


class Retina:
    """V1 grid over the visual field.

    Parameters
    ----------
    params : RetinaParams

    Attributes
    ----------
    code : GridCode
        Over [-1, 1]^2 in retinal coordinates.
    probeable : tuple of str
        ``("activity",)``.
    """

    area = "V1"
    probeable = ("activity",)

    def __init__(self, params: RetinaParams | None = None):
        self.params = params or RetinaParams()
        self.code = GridCode(self.params.shape, (-1.0, -1.0), (1.0, 1.0), sigma=self.params.sigma)

    def encode(self, centroid) -> np.ndarray:
        """Activity in [0, 1], shape (n,), for a retinal centroid (2,) in [-1, 1]^2.

        Raises ParameterError for a centroid that is not finite (the object is out of view).
        """
        c = np.asarray(centroid, dtype=float)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ParameterError("Retina.centroid", centroid, "a finite (u, v) pair: the object must be in view")
        return self.code.encode(np.clip(c, -1.0, 1.0))
