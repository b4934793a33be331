"""Population codes: Gaussian tuning, winner-take-all + local readout, serial readout.

Every quantity the model passes between areas (a retinal location, a goal motor state, a
perturbation component) is carried by a population of neurons with Gaussian tuning curves
over the quantity's range (thesis §4.3.3: 40 neurons over [-1, 1] per perturbation
component). The readout is the thesis's mixture of localist and distributed coding (fig 4.9):
take the winner, then refine its value with the activity of the neurons on either side of it.
The population-vector average is kept only to show why the thesis dropped it: on a two-mode
activity it returns the point between the modes, which is neither solution (fig 4.7 vs 4.8).

This module knows nothing of brian2: activities are numpy arrays (rates in [0, 1] or spike
counts, both non-negative).
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from .errors import ParameterError, check_int, check_positive

__all__ = ["PopulationCode", "GridCode", "SerialReadout", "DECODE_METHODS"]

DECODE_METHODS = ("wta_local", "mean")


def _finite_array(name: str, value, *, ndim: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "an array of finite numbers") from None
    if ndim is not None and arr.ndim not in ndim:
        raise ParameterError(name, f"array of shape {arr.shape}", f"an array with ndim in {ndim}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, "array with non-finite entries", "finite everywhere")
    return arr


def _check_activity(name: str, activity, n: int) -> np.ndarray:
    a = _finite_array(name, activity, ndim=(1, 2))
    if a.shape[-1] != n:
        raise ParameterError(name, f"array of shape {a.shape}", f"an array whose last axis has length {n}")
    if np.any(a < 0):
        raise ParameterError(name, f"array with minimum {a.min():g}", "non-negative (rates or spike counts)")
    return a


def _check_radius(radius) -> int:
    return check_int("decode.radius", radius, low=0)


class PopulationCode:
    r"""A 1-D population with Gaussian tuning curves.

    Neuron :math:`k` prefers :math:`p_k`, the preferred values spaced evenly over
    ``[low, high]`` (ends included), and responds to a value :math:`x` with

    .. math:: r_k(x) = \exp\left(-\frac{(x - p_k)^2}{2\sigma^2}\right) \in [0, 1]

    Thesis §4.3.3: 40 neurons over [-1, 1] for each perturbation component.

    Parameters
    ----------
    n : int
        Number of neurons (>= 2).
    low, high : float
        Range of the preferred values, ``low < high``.
    sigma : float, optional
        Tuning width; defaults to the spacing between preferred values (neighbours respond
        at :math:`e^{-1/2} \approx 0.61`, so the local readout has three informative neurons).

    Attributes
    ----------
    preferred : ndarray, shape (n,)
    spacing : float
    """
    _state = ("n", "low", "high", "preferred", "spacing", "sigma")   # persisted by neurocausal.agentfile

    ndim = 1

    def __init__(self, n: int = 40, low: float = -1.0, high: float = 1.0, sigma: float | None = None):
        self.n = check_int("PopulationCode.n", n, low=2)
        self.low, self.high = float(low), float(high)
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low < self.high):
            raise ParameterError("PopulationCode.low/high", (low, high), "finite with low < high")
        self.preferred = np.linspace(self.low, self.high, self.n)
        self.spacing = (self.high - self.low) / (self.n - 1)
        self.sigma = self.spacing if sigma is None else check_positive("PopulationCode.sigma", sigma)

    def __repr__(self) -> str:
        return f"PopulationCode(n={self.n}, low={self.low}, high={self.high}, sigma={self.sigma:g})"

    # -- encode ---------------------------------------------------------------------------
    def encode(self, x) -> np.ndarray:
        """Rates in [0, 1] for a value (scalar -> (n,)) or a batch ((m,) -> (m, n))."""
        xs = _finite_array("PopulationCode.encode.x", x, ndim=(0, 1))
        return np.exp(-0.5 * ((xs[..., None] - self.preferred) / self.sigma) ** 2)

    # -- decode ---------------------------------------------------------------------------
    def winner(self, activity) -> np.ndarray | int:
        """Index of the most active neuron (first one on ties)."""
        a = _check_activity("PopulationCode.decode.activity", activity, self.n)
        k = np.argmax(a, axis=-1)
        return int(k) if a.ndim == 1 else k

    def decode(self, activity, method: str = "wta_local", radius: int = 2):
        r"""Read a value out of an activity pattern (rates or spike counts).

        ``"wta_local"`` (thesis fig 4.9): the winner :math:`k^* = \arg\max_k a_k`, then the
        activity-weighted mean of the preferred values in its neighbourhood,

        .. math:: \hat x = \frac{\sum_{|k-k^*| \le R} a_k p_k}{\sum_{|k-k^*| \le R} a_k}

        so a second mode further than ``radius`` neurons away never pulls the value.
        ``"mean"``: the population-vector average over all neurons (kept only to show the
        averaging failure, thesis fig 4.7).

        Parameters
        ----------
        activity : array_like, shape (n,) or (m, n)
            Non-negative activity.
        method : {"wta_local", "mean"}
        radius : int
            Neighbourhood half-width R in neurons for ``"wta_local"`` (default 2).

        Returns
        -------
        float or ndarray (m,)
            NaN where the activity is all zero (nothing to read).
        """
        a = _check_activity("PopulationCode.decode.activity", activity, self.n)
        single = a.ndim == 1
        a2 = np.atleast_2d(a)
        if method == "mean":
            w, idx = a2, np.broadcast_to(np.arange(self.n), a2.shape)
        elif method == "wta_local":
            r = _check_radius(radius)
            k = np.argmax(a2, axis=1)
            idx = k[:, None] + np.arange(-r, r + 1)
            valid = (idx >= 0) & (idx < self.n)
            idx = np.clip(idx, 0, self.n - 1)
            w = np.take_along_axis(a2, idx, axis=1) * valid
        else:
            raise ParameterError("decode.method", method, f"one of {DECODE_METHODS}")
        tot = w.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            val = (w * self.preferred[idx]).sum(axis=1) / tot
        val = np.where(tot > 0, val, np.nan)
        return float(val[0]) if single else val


class GridCode:
    r"""A 2-D grid population with separable Gaussian tuning.

    Neuron :math:`k = i \cdot n_1 + j` (row-major over ``shape``) prefers
    :math:`p_k = (g^0_i, g^1_j)` and responds with

    .. math:: r_k(x) = \exp\left(-\frac{(x_0 - g^0_i)^2}{2\sigma_0^2}
                                  -\frac{(x_1 - g^1_j)^2}{2\sigma_1^2}\right)

    Used for the retina (20 x 20 over [-1, 1]^2, thesis §4.2.2) and the F2/F4 reach map over
    joint space (shoulder, elbow), where the two arm solutions are two separate modes.

    Parameters
    ----------
    shape : (int, int)
    low, high : (float, float)
    sigma : float or (float, float), optional
        Defaults to the grid spacing along each axis.

    Attributes
    ----------
    preferred : ndarray, shape (n, 2)
    spacing : ndarray, shape (2,)
    n : int
    """
    _state = ("low", "high", "axes", "spacing", "sigma", "n", "preferred")   # persisted by neurocausal.agentfile

    ndim = 2

    def __init__(self, shape=(20, 20), low=(-1.0, -1.0), high=(1.0, 1.0), sigma=None):
        if len(tuple(shape)) != 2:
            raise ParameterError("GridCode.shape", shape, "a pair of integers")
        self.shape = tuple(check_int(f"GridCode.shape[{d}]", s, low=2) for d, s in enumerate(shape))
        lo = _finite_array("GridCode.low", low, ndim=(0, 1)) * np.ones(2)
        hi = _finite_array("GridCode.high", high, ndim=(0, 1)) * np.ones(2)
        if lo.shape != (2,) or hi.shape != (2,) or np.any(lo >= hi):
            raise ParameterError("GridCode.low/high", (low, high), "two pairs with low < high on each axis")
        self.low, self.high = lo, hi
        self.axes = [np.linspace(lo[d], hi[d], self.shape[d]) for d in range(2)]
        self.spacing = (hi - lo) / (np.array(self.shape) - 1)
        if sigma is None:
            self.sigma = self.spacing.copy()
        else:
            s = np.broadcast_to(np.asarray(sigma, dtype=float), (2,)).copy()
            for d in range(2):
                check_positive(f"GridCode.sigma[{d}]", s[d])
            self.sigma = s
        self.n = self.shape[0] * self.shape[1]
        g0, g1 = np.meshgrid(self.axes[0], self.axes[1], indexing="ij")
        self.preferred = np.stack([g0.ravel(), g1.ravel()], axis=1)

    def __repr__(self) -> str:
        return f"GridCode(shape={self.shape}, low={tuple(self.low)}, high={tuple(self.high)})"

    def encode(self, x) -> np.ndarray:
        """Rates in [0, 1] for a 2-vector ((2,) -> (n,)) or a batch ((m, 2) -> (m, n))."""
        xs = _finite_array("GridCode.encode.x", x, ndim=(1, 2))
        if xs.shape[-1] != 2:
            raise ParameterError("GridCode.encode.x", f"array of shape {xs.shape}", "shape (2,) or (m, 2)")
        # Separable: outer product of the two 1-D tuning profiles (cheaper than n x 2 distances).
        e0 = np.exp(-0.5 * ((xs[..., 0:1] - self.axes[0]) / self.sigma[0]) ** 2)
        e1 = np.exp(-0.5 * ((xs[..., 1:2] - self.axes[1]) / self.sigma[1]) ** 2)
        return (e0[..., :, None] * e1[..., None, :]).reshape(xs.shape[:-1] + (self.n,))

    def winner(self, activity):
        """Flat index of the most active neuron."""
        a = _check_activity("GridCode.decode.activity", activity, self.n)
        k = np.argmax(a, axis=-1)
        return int(k) if a.ndim == 1 else k

    def decode(self, activity, method: str = "wta_local", radius: int = 2):
        """Read a 2-vector out of an activity pattern (see `PopulationCode.decode`).

        Parameters
        ----------
        activity : array_like, shape (n,) or (m, n)
            Non-negative rates or spike counts, one row per pattern.
        method : {"wta_local", "mean"}
            ``"wta_local"`` (thesis §4.3.3, fig 4.9): the winner, then the activity-weighted
            mean of the preferred values over the ``(2R+1) x (2R+1)`` grid neighbourhood of
            the winner, so two bumps (the two arm solutions) are never averaged.
            ``"mean"``: the population average over every neuron (fig 4.7, what the thesis
            abandoned).
        radius : int
            R, grid steps.

        Returns
        -------
        ndarray, shape (2,) or (m, 2)
            NaN where the activity is all zero.
        """
        a = _check_activity("GridCode.decode.activity", activity, self.n)
        single = a.ndim == 1
        a2 = np.atleast_2d(a)
        m = a2.shape[0]
        if method == "mean":
            tot = a2.sum(axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                val = (a2 @ self.preferred) / tot[:, None]
        elif method == "wta_local":
            r = _check_radius(radius)
            n0, n1 = self.shape
            k = np.argmax(a2, axis=1)
            ki, kj = np.divmod(k, n1)
            off = np.arange(-r, r + 1)
            ii = ki[:, None, None] + off[None, :, None]
            jj = kj[:, None, None] + off[None, None, :]
            valid = (ii >= 0) & (ii < n0) & (jj >= 0) & (jj < n1)
            ii, jj = np.clip(ii, 0, n0 - 1), np.clip(jj, 0, n1 - 1)
            flat = (ii * n1 + jj).reshape(m, -1)
            w = np.take_along_axis(a2, flat, axis=1) * valid.reshape(m, -1)
            tot = w.sum(axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                val = np.einsum("mk,mkd->md", w, self.preferred[flat]) / tot[:, None]
        else:
            raise ParameterError("decode.method", method, f"one of {DECODE_METHODS}")
        val = np.where((tot > 0)[:, None], val, np.nan)
        return val[0] if single else val


Stage = Callable[[object, tuple], np.ndarray]


class SerialReadout:
    """Conditional readout of interdependent components (thesis §4.3.3, fig 4.8).

    The perturbation network of fig 4.8 computes its components in series: component
    :math:`k` is produced by a stage that sees the input *and* the components already
    decoded, so the components of two different valid solutions are never combined (fig 4.7's
    parallel network learned their average, which grasps nothing).

    Parameters
    ----------
    codes : sequence of PopulationCode or GridCode
        The code of each component, in readout order.
    stages : sequence of callables
        ``stages[k](x, previous) -> activity_k`` where ``previous`` is the tuple of the
        components already decoded (empty for the first). A stage is typically a rate or
        spiking map whose input is the task input concatenated with ``codes[j].encode``
        of the previous components.
    method : str
        Decode method for every component (default ``"wta_local"``).
    radius : int

    Examples
    --------
    >>> code = PopulationCode(41)
    >>> joint = np.outer(code.encode(0.5), code.encode(-0.5))   # one solution (0.5, -0.5)
    >>> tuple(round(v, 6) for v in SerialReadout.decode_joint(joint, code, code))
    (0.5, -0.5)
    """

    def __init__(self, codes: Sequence, stages: Sequence[Stage], method: str = "wta_local", radius: int = 2):
        if len(codes) != len(stages) or len(codes) == 0:
            raise ParameterError("SerialReadout.stages", len(stages), f"one stage per code ({len(codes)})")
        if method not in DECODE_METHODS:
            raise ParameterError("SerialReadout.method", method, f"one of {DECODE_METHODS}")
        self.codes, self.stages = list(codes), list(stages)
        self.method, self.radius = method, _check_radius(radius)
        self.activities: list[np.ndarray] = []

    def decode(self, x) -> tuple:
        """Run the stages in series; return the tuple of decoded components.

        The activity of each stage is kept in ``self.activities`` (for probes and plots).
        """
        values: list = []
        self.activities = []
        for code, stage in zip(self.codes, self.stages):
            act = np.asarray(stage(x, tuple(values)), dtype=float)
            self.activities.append(act)
            values.append(code.decode(act, method=self.method, radius=self.radius))
        return tuple(values)

    @staticmethod
    def decode_joint(joint, code_a, code_b, method: str = "wta_local", radius: int = 2) -> tuple:
        r"""Serial readout of a joint activity table over two 1-D components.

        Component a is read from the marginal :math:`\sum_j J_{ij}`; component b is then read
        from the row of a's winner, :math:`J_{i^* \cdot}` (b *given* a). Reading b from its
        own marginal instead can pair the a of one solution with the b of another.

        Parameters
        ----------
        joint : array_like, shape (code_a.n, code_b.n)
            Non-negative joint activity (e.g. counts of successful (a, b) pairs).
        """
        J = _finite_array("SerialReadout.joint", joint, ndim=(2,))
        if J.shape != (code_a.n, code_b.n):
            raise ParameterError("SerialReadout.joint", f"array of shape {J.shape}", f"shape {(code_a.n, code_b.n)}")
        marg = J.sum(axis=1)
        a = code_a.decode(marg, method=method, radius=radius)
        k = int(np.argmax(marg))
        b = code_b.decode(J[k], method=method, radius=radius)
        return float(a), float(b)
