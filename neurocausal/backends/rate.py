"""Rate realisation of a `PopulationMap`: the numpy mean-field twin of `SpikingMap`.

.. math:: u = \\frac{W a}{\\max_j (W a)_j}, \\qquad
          y = \\min\\left(1, \\frac{[\\,u + \\nu \\xi - \\theta\\,]_+}{1 - \\theta}\\right)

:math:`\\theta` is the WTA threshold (fraction of the peak drive removed by lateral
inhibition), :math:`\\nu` the noise std (`WTAParams`). Dividing by the peak is the rate
twin's summary of the spiking map's own competition: there, the inhibitory pool, driven by
the map's spikes, silences all but the winner's neighbourhood (`SpikingMap`; no gain is
taken from this computation), so both realisations decode the same winner and neighbourhood
(tests/test_backends.py states the tolerance).
"""
from __future__ import annotations

import numpy as np

from ..projection import PopulationMap
from ..seeding import as_generator
from ..versions import versions

__all__ = ["RateMap"]


class RateMap:
    """Run a `PopulationMap` as rates (the fast path for sweeps).

    Parameters
    ----------
    m : PopulationMap
        Its ``weights`` are read at every run (shared with any `SpikingMap` of ``m``).

    Examples
    --------
    >>> from neurocausal.population import PopulationCode
    >>> from neurocausal.projection import PopulationMap
    >>> code = PopulationCode(40)
    >>> m = PopulationMap(code, code, weights=np.eye(40))
    >>> y = RateMap(m).run(code.encode(0.3))
    >>> round(code.decode(y), 2)
    0.3
    """
    _state = ()   # nothing to persist: it reads its map's weights

    realisation = "rate"

    def __init__(self, m: PopulationMap):
        if not isinstance(m, PopulationMap):
            from ..errors import ParameterError

            raise ParameterError("RateMap.m", m, "a PopulationMap")
        self.map = m

    def run(self, pre_activity, rng: np.random.Generator | int | None = None, drive=None) -> np.ndarray:
        """Post activity in [0, 1], shape (n_post,), after WTA lateral inhibition.

        Parameters
        ----------
        pre_activity : array_like (n_pre,), in [0, 1]
        rng : numpy Generator or int seed; needed only when ``wta.noise > 0``.
        drive : (u, peak), optional
            ``self.map.drive(pre_activity)`` when the caller has it already (a map's
            proposal reads the peak first): the same result without a second product.
        """
        u, peak = self.map.drive(pre_activity) if drive is None else drive
        wta = self.map.wta
        if wta.noise > 0:
            u = u + wta.noise * as_generator(rng, "RateMap.run.rng").standard_normal(u.shape)
        if peak == 0.0 and wta.noise == 0:
            return u  # nothing drives the map: all silent
        y = (u - wta.threshold) / (1.0 - wta.threshold)
        np.clip(y, 0.0, 1.0, out=y)
        return y

    def info(self) -> dict:
        """Record of what made a result."""
        return {"realisation": "rate", "codegen": "numpy", "versions": versions()}
