"""Parietal cortex: cIPS shape features -> AIP affordances (thesis §5.1.3: "a way to allow the
model to select different causative actions"; §5.1.4; §2.2.1: the dorsal "grasp" pathway,
Sakata et al. 1995, Murata et al. 2000; Fagg & Arbib 1998).

cIPS receives the camera's visual routine (`neurocausal.worlds.camera.VisualPercept`: area,
elongation, orientation and dispersion of the attended object's mask;
`neurocausal.agent.Agent.perceive` returns them as a dict) and codes the object's shape as a
4-D Gaussian population over (log10 area, e cos 2θ, e sin 2θ, log10 dispersion), e the
elongation and θ the orientation of the major axis: the elongation as an axial vector, so that
a round blob (the tube; its orientation is arbitrary, its elongation pixel noise) sits near the
origin in every direction, while the squashable's plates (elongated along x, θ = 0) and the
lever's rod sit on the positive axis. With (log area, elongation) only, tubes and squashables
overlap on the world's camera (see docs/notes/2026-12-17-docstring-history.md); with sizes
varied per placement they overlap in all three of those axes (a quarter of the varied
squashables are less elongated than 0.1). The dispersion, Hu's first moment invariant
(`VisualPercept.dispersion`), tells a solid round shape (0.159, the disc's) from two plates
with a gap (0.62-0.76) whatever their size or tilt (docs/notes/2026-12-22-cips-dispersion.md):
cIPS and AIP neurons tell rings, plates and cylinders apart (Sakata et al. 1995; Murata et al.
2000). A `CIPSParams` with three axes is the code without it (agent files saved before it).

AIP holds, per candidate plan, a linear read of the cIPS population: the affordance of plan
p for a shape is

.. math:: b_p(f) = \\sum_k W_{pk}\\, \\hat a_k(f), \\qquad \\hat a = a / \\sum_k a_k ,

which biases the dlPFC competition (`circuits.prefrontal.ActionSelection`). It is learned by
a three-factor rule — presynaptic cIPS activity x the selected plan (postsynaptic, one-hot) x
dopamine — from which plans were rewarded on which shapes:

.. math:: \\Delta W_{pk} = \\eta\\, D\\, [p = p_{sel}]\\, \\hat a_k / \\textstyle\\sum_j \\hat a_j^2

(normalised so that one update moves :math:`b_{p_{sel}}(f)` by exactly eta D; weights kept
in [0, w_max]).

With the signed error of the affordance's own prediction as dopamine,
:math:`D = r - b_{p_{sel}}(f)` (`Affordances.error`), this is the delta rule: b converges to
the expected reward of each plan on each shape, so a plan that fails on a shape loses its
affordance there. With a positive-only D, affordances only grow.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_finite, check_int, check_positive, check_range

__all__ = ["PLANS", "SHAPE_KEYS", "AXES", "CIPSParams", "CIPS_WITHOUT_DISPERSION", "AffordanceParams", "CIPS",
           "Affordances", "AxisCode", "shape_vector"]

PLANS = ("touch", "grasp", "squash", "bend")


SHAPE_KEYS = ("area", "elongation", "orientation", "dispersion")   # the percept's features
AXES = ("log10 area", "e cos 2θ", "e sin 2θ", "log10 dispersion")   # the code's axes, from them


def shape_vector(features, n: int = 4) -> np.ndarray:
    """(log10 area [m^2], e cos 2θ, e sin 2θ, log10 dispersion), the first ``n`` (3 or 4),
    from a percept dict (``Agent.perceive``: keys area, elongation, orientation,
    dispersion), a `VisualPercept`, or an ``n``-vector already in those units."""
    if n not in (3, 4):
        raise ParameterError("shape_vector.n", n, "3 or 4 (the axes of the cIPS code)")
    keys = SHAPE_KEYS[:n]
    if isinstance(features, dict):
        vals = [features.get(k) for k in keys]
    elif all(hasattr(features, k) for k in keys):
        vals = [getattr(features, k) for k in keys]
    else:
        try:
            v = np.asarray(features, dtype=float).ravel()
        except (TypeError, ValueError):
            v = np.zeros(0)
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise ParameterError("shape_features", features,
                                 f"a percept dict, a VisualPercept or ({', '.join(AXES[:n])})")
        return v
    for key, val in zip(keys, vals):
        if val is None:
            raise ParameterError(f"shape_features.{key}", features, f"a percept with '{key}'")
    vals = [check_finite(f"shape_features.{k}", v) for k, v in zip(keys, vals)]
    area, elong, theta = vals[:3]
    if area <= 0:
        raise ParameterError("shape_features.area", area, "> 0 (the object is not in view)")
    out = [np.log10(area), elong * np.cos(2 * theta), elong * np.sin(2 * theta)]
    if n == 4:
        # a disc's 1 / (2 pi) = 0.159 is the least any shape has (0.15: room for pixel error);
        # below it is a broken percept
        if vals[3] < 0.15:
            raise ParameterError("shape_features.dispersion", vals[3],
                                 ">= 0.15 (a disc's 1 / (2 pi) = 0.159 is the least of any shape)")
        out.append(np.log10(vals[3]))
    return np.array(out)


@dataclass(frozen=True)
class CIPSParams:
    """cIPS shape population (thesis §5.1.3, §2.2.1). The ranges cover the world's objects
    on the foveal image (default chosen by measurement:
    see docs/notes/2026-12-17-docstring-history.md).

    shape : (int, int, int, int)
        Neurons along log10 area, e cos 2θ, e sin 2θ and log10 dispersion (three: the code
        without dispersion, as in agent files saved before it).
    low, high : tuples of as many floats
        Span of each axis (shapes outside saturate at the edge). The dispersion axis spans
        the disc's 0.14 to 1.26 (a long thin rod): the tube sits on its lowest unit, the
        squashable five units up (0.136 in log10 per unit).
    sigma_spacings : float
        Tuning width in grid spacings.
    """

    shape: tuple = (16, 36, 9, 8)
    low: tuple = (-3.1, -0.3, -0.3, -0.85)
    high: tuple = (-2.3, 1.0, 0.3, 0.1)
    sigma_spacings: float = 1.0

    def __post_init__(self):
        n = len(tuple(self.shape))
        if n not in (3, 4):
            raise ParameterError("CIPSParams.shape", self.shape, "three or four integers")
        for d, s in enumerate(self.shape):
            check_int(f"CIPSParams.shape[{d}]", s, low=2, high=1000)
        if len(tuple(self.low)) != n or len(tuple(self.high)) != n:
            raise ParameterError("CIPSParams.low/high", (self.low, self.high), f"two tuples of {n} floats (one per axis)")
        for d in range(n):
            lo = check_finite(f"CIPSParams.low[{d}]", self.low[d])
            if not check_finite(f"CIPSParams.high[{d}]", self.high[d]) > lo:
                raise ParameterError("CIPSParams.low/high", (self.low, self.high), "low < high on every axis")
        check_positive("CIPSParams.sigma_spacings", self.sigma_spacings)


# The code before the dispersion axis (agent files saved before it; the ablation)
CIPS_WITHOUT_DISPERSION = CIPSParams(shape=(16, 36, 9), low=(-3.1, -0.3, -0.3), high=(-2.3, 1.0, 0.3))


class CIPS:
    """Caudal intraparietal sulcus: shape features as a population code (thesis §2.2.1, §5.1.4)."""
    _state = ("low", "high", "axes", "sigma", "n")   # persisted by neurocausal.agentfile (the code's geometry)

    area = "cIPS"
    probeable = ("activity",)

    def __init__(self, params: CIPSParams | None = None):
        if params is not None and not isinstance(params, CIPSParams):
            raise ParameterError("CIPS.params", params, "a CIPSParams")
        self.params = p = params or CIPSParams()
        self.low, self.high = np.array(p.low, dtype=float), np.array(p.high, dtype=float)
        self.axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(self.low, self.high, p.shape)]
        self.sigma = p.sigma_spacings * (self.high - self.low) / (np.array(p.shape) - 1)
        self.n = int(np.prod(p.shape))

    def encode(self, features) -> np.ndarray:
        """cIPS activity (n,) in [0, 1] for one object's shape features: separable Gaussian
        tuning, neuron (i, j, k[, l]) flat in C order."""
        dims = len(self.axes)
        x = np.clip(shape_vector(features, dims), self.low, self.high)   # out-of-range shapes saturate
        out = np.ones(1)
        for d in range(dims):
            out = np.multiply.outer(out, np.exp(-0.5 * ((x[d] - self.axes[d]) / self.sigma[d]) ** 2)).ravel()
        return out


class AxisCode:
    r"""cIPS axis-orientation units: the orientation of the attended object's major axis,
    the part of cIPS's shape code that F5's causative map reads (thesis §2.2.1: cIPS neurons
    tuned to the orientation of an object's axis, Sakata et al. 1997; issue 18: a plan that
    fits a tilted squashable or lever needs it).

    ``n`` units with preferred axis orientations evenly over the half circle, von Mises tuned
    in the doubled angle (an axis at θ and θ + π is the same axis),

    .. math:: a_k = r(e)\, \exp\big(\kappa (\cos(2\theta - \phi_k) - 1)\big),
              \qquad r(e) = \min(1, e / e_0),

    scaled by how elongated the object looks (``e`` the elongation; a round blob's axis is
    pixel noise, so its units stay nearly silent).

    With ``direction``, ``units`` more code where the axis *points*: the direction of the
    mask's thin end, :math:`\psi = \theta + \pi [s < 0]` (``s`` the percept's skew along
    the axis), von Mises tuned on the full circle and scaled by :math:`\min(1, |s| / s_0)`: a
    lever's rod points away from its box, whichever way it is mounted; a symmetric shape (the
    squashable's plates) leaves them silent.

    Parameters
    ----------
    units : int >= 4
        Units per ring (``n`` is ``units`` times 1 + ``direction`` + ``across``).
    kappa : float > 0
        Tuning sharpness (2: about five units respond to one axis).
    e0 : float > 0
        Elongation at which the axis ring responds fully.
    direction : bool
    s0 : float > 0
        |skew| at which the direction ring responds fully.
    across : bool
        ``units`` more code on which side of the axis a thin part sticks out (the direction
        :math:`\theta \pm \pi/2`, by the sign of the percept's ``skew_across``, von Mises on
        the full circle and scaled by :math:`\min(1, |s_\perp| / s_0)`): where a lever's stop
        stands, under or above its rod, which decides the way it can bend.
    exclusive : bool
        With ``direction``: the axis ring fades as the direction ring takes over (by
        :math:`1 - \min(1, |s| / s_0)`), so a skewed object (a lever) is coded by where it
        points only, and the two mountings of a lever share no unit.
    gain : float in (0, 1]
        The units' peak rate relative to the goal code's (1: as strong). The block is added to
        a stage's input beside the goal context, so its summed activity competes with the goal
        code's bump for the stage's winner: at gain 1 the two rings outweigh the goal bump and
        pull every plan toward the mean plan of the axis.
    """

    _state = ("n",)   # persisted by its owner (the code's geometry)

    def __init__(self, units: int = 16, kappa: float = 2.0, e0: float = 0.08, direction: bool = False,
                 s0: float = 0.3, gain: float = 1.0, exclusive: bool = False, across: bool = False):
        self.units = check_int("AxisCode.units", units, low=4, high=1000)
        self.kappa = check_positive("AxisCode.kappa", kappa)
        self.e0 = check_positive("AxisCode.e0", e0)
        self.s0 = check_positive("AxisCode.s0", s0)
        self.gain = check_range("AxisCode.gain", gain, 1e-6, 1.0)
        self.direction = bool(direction)
        self.exclusive = bool(exclusive) and self.direction
        self.across = bool(across)
        self.n = self.units * (1 + self.direction + self.across)
        self.preferred = np.arange(self.units) * 2 * np.pi / self.units   # in 2θ, and in ψ
        # the summed activity of one ring's full response (an elongated object's axis)
        self.mass = self.gain * float(np.exp(self.kappa * (np.cos(self.preferred) - 1.0)).sum())

    def encode(self, features) -> np.ndarray:
        """(n,) activity in [0, gain] for a percept dict (``elongation``, ``orientation``,
        ``skew``); None or a percept out of view gives silence."""
        out = np.zeros(self.n)
        if features is None:
            return out
        e, theta = features.get("elongation"), features.get("orientation")
        if e is None or theta is None or not (np.isfinite(e) and np.isfinite(theta)):
            return out
        r = self.gain * min(1.0, max(0.0, float(e)) / self.e0)
        out[:self.units] = self._ring(2.0 * float(theta), r)
        s = features.get("skew", 0.0)
        if self.direction and s is not None and np.isfinite(s) and s != 0.0:
            m = min(1.0, abs(float(s)) / self.s0)
            out[self.units:2 * self.units] = self._ring(float(theta) + (np.pi if s < 0 else 0.0), r * m)
            if self.exclusive:
                out[:self.units] *= 1.0 - m
        s = features.get("skew_across", 0.0)
        if self.across and s is not None and np.isfinite(s) and s != 0.0:
            m = min(1.0, abs(float(s)) / self.s0)
            out[-self.units:] = self._ring(float(theta) + (0.5 * np.pi if s > 0 else -0.5 * np.pi), r * m)
        return out

    def _ring(self, angle: float, peak: float) -> np.ndarray:
        # one ring's von Mises response to ``angle`` (rad, on the ring's circle), peak ``peak``
        return peak * np.exp(self.kappa * (np.cos(angle - self.preferred) - 1.0))


@dataclass(frozen=True)
class AffordanceParams:
    """AIP affordances (thesis §5.1.3-5.1.4).

    learning_rate : float in (0, 1]
        eta of the three-factor rule per unit dopamine (default chosen by measurement:
        see docs/notes/2026-12-17-docstring-history.md).
    w_max : float > 0
        Weights are kept in [0, w_max].
    initial : float >= 0
        Initial weight (no plan favoured before learning).
    cips : CIPSParams
    """

    learning_rate: float = 0.1
    w_max: float = 1.0
    initial: float = 0.0
    cips: CIPSParams = CIPSParams()

    def __post_init__(self):
        check_range("AffordanceParams.learning_rate", self.learning_rate, 1e-9, 1.0)
        check_positive("AffordanceParams.w_max", self.w_max)
        check_range("AffordanceParams.initial", self.initial, 0.0, self.w_max)
        if not isinstance(self.cips, CIPSParams):
            raise ParameterError("AffordanceParams.cips", self.cips, "a CIPSParams")


class Affordances:
    """AIP: learned affordances of each plan for a shape, read from cIPS (module doc).

    Parameters
    ----------
    params : AffordanceParams
    plans : tuple of str
        The candidate plans of dlPFC, in its order.

    Examples
    --------
    >>> aip = Affordances()
    >>> f = {"area": 1.25e-3, "elongation": 0.08, "orientation": 0.3, "dispersion": 0.16}
    >>> dw = aip.learn(f, "grasp", aip.error(f, "grasp", reward=1.0))
    >>> int(np.argmax(aip.bias(f))) == PLANS.index("grasp")
    True
    """
    _state = ("cips", "weights", "n_updates")   # persisted by neurocausal.agentfile

    area = "AIP"
    probeable = ("bias", "weights")

    def __init__(self, params: AffordanceParams | None = None, plans: tuple = PLANS):
        if params is not None and not isinstance(params, AffordanceParams):
            raise ParameterError("Affordances.params", params, "an AffordanceParams")
        plans = tuple(plans)
        if not plans or len(set(plans)) != len(plans):
            raise ParameterError("Affordances.plans", plans, "distinct plan names")
        self.params = p = params or AffordanceParams()
        self.plans = plans
        self.cips = CIPS(p.cips)
        self.weights = np.full((len(plans), self.cips.n), p.initial)
        self.n_updates = 0

    def _plan(self, plan: str) -> int:
        if plan not in self.plans:
            raise ParameterError("Affordances.plan", plan, f"one of {self.plans}")
        return self.plans.index(plan)

    def activity(self, shape_features) -> np.ndarray:
        """Normalised cIPS activity :math:`\\hat a` (sums to 1)."""
        a = self.cips.encode(shape_features)
        return a / a.sum()

    def bias(self, shape_features) -> np.ndarray:
        """Affordance of every plan for this shape, (n_plans,) in [0, w_max]."""
        return self.weights @ self.activity(shape_features)

    def error(self, shape_features, plan: str, reward: float) -> float:
        """Signed prediction error of the affordance, ``reward - b_plan(shape)`` (the
        dopamine of the delta-rule form of the rule)."""
        r = check_finite("Affordances.reward", reward)
        return r - float(self.bias(shape_features)[self._plan(plan)])

    def learn(self, shape_features, plan: str, dopamine: float) -> np.ndarray:
        """Three-factor update of the selected plan's weights; returns the weight change."""
        d = check_finite("Affordances.dopamine", dopamine)
        i = self._plan(plan)
        a = self.activity(shape_features)
        old = self.weights[i].copy()
        self.weights[i] = np.clip(old + self.params.learning_rate * d * a / (a @ a), 0.0, self.params.w_max)
        self.n_updates += 1
        return self.weights[i] - old

    def state(self) -> dict:
        """Arrays to save with an agent."""
        return {"weights": self.weights.copy()}

    def load_state(self, state: dict) -> None:
        w = np.asarray(state["weights"], dtype=float)
        if w.shape != self.weights.shape or not np.all(np.isfinite(w)):
            raise ParameterError("Affordances.weights", f"array of shape {w.shape}", f"finite, shape {self.weights.shape}")
        self.weights[...] = w
