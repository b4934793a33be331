"""The model description of a population map, apart from how it runs (CONVENTIONS 2).

A `PopulationMap` is a feedforward projection from one population code to another with
winner-take-all lateral inhibition in the target: the pre code, the post code, the weight
matrix and the parameters of both realisations. It holds no brian2 object: the builders in
`neurocausal.backends` turn it into numpy arrays (`RateMap`) or a `brian2.Network`
(`SpikingMap`). Both read ``m.weights`` — the *same* array — at every run, so learning
applied to it in place is seen by the next run of either.

Shared drive (both realisations)
--------------------------------
.. math:: u = \\frac{W a}{\\max_j (W a)_j}

the feedforward drive of the post neurons, divided by its peak: a divisive normalisation
(gain control by shunting inhibition, Carandini & Heeger 2012) that makes the map's output
independent of the overall scale of learned weights. Without it an untrained map (small W)
would never fire and a saturated one would fire everywhere.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, check_int, check_positive, check_range

__all__ = ["WTAParams", "SpikingParams", "PopulationMap"]


@dataclass(frozen=True)
class WTAParams:
    """Winner-take-all lateral inhibition in the post population (thesis fig 4.9 readout).

    Rate form: :math:`y = [\\,u + \\nu\\xi - \\theta\\,]_+ / (1 - \\theta)`, clipped to
    [0, 1], with :math:`\\xi \\sim N(0, 1)` per neuron and per run. The spiking form puts the
    firing threshold at the same relative drive :math:`\\theta` (see `SpikingParams`) and adds
    an inhibitory pool that sharpens the winner further.

    Parameters
    ----------
    threshold : float in [0, 1)
        Fraction of the peak drive removed by lateral inhibition (theta). Default 0.5.
    noise : float >= 0
        Std of the Gaussian noise added to the normalised drive in the rate realisation
        (exploration noise is the circuits' business; default 0).
    """

    threshold: float = 0.5
    noise: float = 0.0

    def __post_init__(self):
        check_range("WTAParams.threshold", self.threshold, 0.0, 0.999)
        check_positive("WTAParams.noise", self.noise, allow_zero=True)


@dataclass(frozen=True)
class SpikingParams:
    """Parameters of the spiking realisation, SI floats (brian2 units added by the builder).

    Input: Poisson neurons firing at ``max_rate * a_i``. Output: LIF neurons,

    .. math:: \\tau_m \\dot v = -v - g_i, \\quad v > 1 \\to v = 0,\\ \\text{refractory } t_{ref}

    each input spike adding :math:`J\\,\\hat w_{ji}` to :math:`v`. The network runs on its own
    dynamics (issue 19, item 4): nothing is computed from the rate twin at run time.

    * Synaptic scaling (homeostatic, multiplicative; Turrigiano 2008) as a ceiling: weights are
      in units of ``w_ref``, the weight of a fully learned synapse (the outstar and three-factor
      rules' bound, 1), :math:`\\hat w = W / \\max(w_{ref}, \\max W)`: when learning pushes
      the strongest synapse past ``w_ref`` every synapse of the map is scaled down together.
      It changes only when the weights change, never with the input, and keeps which neuron
      is driven most (the winner) unchanged. A map that has learned little (small W) is
      driven little.
    * Fixed jump :math:`J = 1 / (\\theta_{ff}\\, S\\, r_{max} \\tau_m)`, with :math:`S` the
      summed activity of the pre code's bump (`bump_mass`): an input whose normalised drive
      :math:`\\hat u_j = (\\hat w a)_j / S` exceeds ``drive_threshold`` (theta_ff) brings
      neuron ``j``'s free membrane above threshold. A map that has learned nothing for an
      input stays silent.
    * The winner-take-all is the inhibitory pool's: ``n_inh`` LIF neurons excited by every
      output spike (``j_ei``) inhibit every output neuron (``j_ie`` into :math:`g_i`, decaying
      with ``tau_inh``): the more the map fires, the stronger the inhibition, so only the
      winner's neighbourhood keeps firing whatever the drive.

    Parameters
    ----------
    max_rate : float, Hz
    tau_m, tau_inh, refractory, dt : float, s
    n_inh : int
    j_ei, j_ie : float (dimensionless jumps; threshold is 1)
    drive_threshold : float in (0, 1]
        theta_ff, the normalised drive at which a neuron fires without inhibition.
    w_ref : float > 0
        The weight of a fully learned synapse (synaptic scaling's ceiling).
    """

    max_rate: float = 200.0
    tau_m: float = 0.02
    tau_inh: float = 0.005
    refractory: float = 0.002
    # 0.5 ms: exponential Euler is exact for these linear membranes (default chosen by
    # measurement: see docs/notes/2026-12-17-docstring-history.md)
    dt: float = 0.0005
    # Pool and feedforward jumps chosen by measurement on stage-1 F2/F4 weights (dev seed 0,
    # docs/notes/2026-12-17-rstdp.md): the pool fires about 60-200 spikes a window and the
    # active set matches the rate twin's; with j_ie = 0 (the pool's inhibition blocked) the
    # active set is about 2-3x wider. drive_threshold sits below the agent's silent
    # confidence (0.02), so an input the agent plans from drives the map.
    n_inh: int = 10
    j_ei: float = 0.3
    j_ie: float = 1.0
    drive_threshold: float = 0.015
    w_ref: float = 1.0

    def __post_init__(self):
        for name in ("max_rate", "tau_m", "tau_inh", "dt", "w_ref"):
            check_positive(f"SpikingParams.{name}", getattr(self, name))
        for name in ("refractory", "j_ei", "j_ie"):
            check_positive(f"SpikingParams.{name}", getattr(self, name), allow_zero=True)
        check_int("SpikingParams.n_inh", self.n_inh, low=1)
        check_range("SpikingParams.drive_threshold", self.drive_threshold, 1e-6, 1.0)
        if self.dt > self.tau_m / 5 or self.dt > self.tau_inh / 2:
            raise ParameterError("SpikingParams.dt", self.dt, "<= tau_m / 5 and <= tau_inh / 2")


def check_weights(name: str, weights, shape: tuple[int, int]) -> np.ndarray:
    """Check a weight matrix and return it as a C-contiguous float64 array.

    Parameters
    ----------
    name : str
        For the error message.
    weights : array_like
    shape : (int, int)
        ``(n_post, n_pre)``.

    Returns
    -------
    ndarray
        The same array when it is already float64 and C-contiguous (so realisations share
        it), else a converted copy.

    Raises
    ------
    neurocausal.errors.ParameterError
        Another shape, non-finite or negative entries (the synapses are excitatory).
    """
    try:
        W = np.ascontiguousarray(weights, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, weights, f"an array of shape {shape}") from None
    if W.shape != shape:
        raise ParameterError(name, f"array of shape {W.shape}", f"shape (n_post, n_pre) = {shape}")
    if not np.all(np.isfinite(W)):
        raise ParameterError(name, "array with non-finite entries", "finite everywhere")
    if np.any(W < 0):
        raise ParameterError(name, f"array with minimum {W.min():g}", "non-negative (excitatory synapses)")
    return W


@dataclass(frozen=True, eq=False)
class PopulationMap:
    """A projection ``pre -> post`` with WTA in ``post``: the model, not its realisation.

    Parameters
    ----------
    pre, post : PopulationCode or GridCode
    weights : ndarray, shape (post.n, pre.n), optional
        Non-negative. Kept by reference if already float64 C-contiguous (so the caller's
        array *is* the map's weights); zeros if omitted.
    wta : WTAParams
    spiking : SpikingParams
    name : str
        For probes and error messages.

    Examples
    --------
    >>> from neurocausal.population import GridCode
    >>> m = PopulationMap(GridCode((20, 20)), GridCode((40, 40)))
    >>> m.weights.shape
    (1600, 400)
    """
    _state = ("weights",)   # persisted by neurocausal.agentfile

    pre: object
    post: object
    weights: np.ndarray | None = None
    wta: WTAParams = field(default_factory=WTAParams)
    spiking: SpikingParams = field(default_factory=SpikingParams)
    name: str = "map"

    def __post_init__(self):
        shape = (int(self.post.n), int(self.pre.n))
        W = np.zeros(shape) if self.weights is None else check_weights(f"{self.name}.weights", self.weights, shape)
        object.__setattr__(self, "weights", W)
        if not isinstance(self.wta, WTAParams):
            raise ParameterError(f"{self.name}.wta", self.wta, "a WTAParams")
        if not isinstance(self.spiking, SpikingParams):
            raise ParameterError(f"{self.name}.spiking", self.spiking, "a SpikingParams")

    @property
    def n_pre(self) -> int:
        """Size of the presynaptic population."""
        return self.weights.shape[1]

    @property
    def n_post(self) -> int:
        """Size of the postsynaptic population."""
        return self.weights.shape[0]

    def check_pre_activity(self, pre_activity) -> np.ndarray:
        """Validate a pre activity: shape (n_pre,), finite, in [0, 1]."""
        try:
            a = np.asarray(pre_activity, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{self.name}.pre_activity", pre_activity, "an array of rates in [0, 1]") from None
        if a.shape != (self.n_pre,):
            raise ParameterError(f"{self.name}.pre_activity", f"array of shape {a.shape}", f"shape ({self.n_pre},)")
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"{self.name}.pre_activity", "array with non-finite entries", "finite everywhere")
        if a.min() < 0 or a.max() > 1:
            raise ParameterError(f"{self.name}.pre_activity", f"array in [{a.min():g}, {a.max():g}]", "in [0, 1]")
        return a

    def drive(self, pre_activity) -> tuple[np.ndarray, float]:
        """Normalised drive ``u = W a / max(W a)`` and the normaliser ``max(W a)``.

        Returns zeros and 0.0 when no post neuron is driven (untrained map or silent input).
        """
        a = self.check_pre_activity(pre_activity)
        # BLAS gemv, faster than einsum; sweeps and the CLI run it on one BLAS thread per
        # process (`neurocausal.sweep.one_blas_thread`; timings:
        # see docs/notes/2026-12-17-docstring-history.md).
        raw = self.weights @ a
        peak = float(raw.max()) if raw.size else 0.0
        if peak <= 0.0:
            return np.zeros(self.n_post), 0.0
        return raw / peak, peak
