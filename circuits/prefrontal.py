"""Prefrontal cortex: dlPFC action selection and the mPFC expected effect (thesis §5.1.3-5.1.4,
§5.1.6, ch. 6; §2.2.1: dlPFC holds the plan, Tanji & Hoshi 2001; Fagg & Arbib 1998).

**dlPFC** — candidate plans (touch, grasp, squash, bend) are pools of a rate population that
compete by winner-take-all: self-excitation within a pool, inhibition between pools,

.. math:: \\tau \\dot u_i = -u_i + I_i + \\alpha\\, r_i - \\beta \\sum_{j \\ne i} r_j, \\qquad
          r_i = \\min(1, [u_i]_+), \\qquad I_i = I_0 + g\\, b_i + \\xi_i ,

where :math:`b_i` is the AIP affordance bias (`circuits.parietal.Affordances.bias`) and
:math:`\\xi_i` the exploration noise (fixed over one selection, drawn from the circuit's
``rng``). With :math:`\\alpha > 1` the winner's pool is bistable: once the input is removed it
stays active, so the selected plan is held through execution (`ActionSelection.hold`; ch. 6
reads the verb from it), and the losers stay silent. That is the rate realisation; the
spiking one (``backend="spiking"``, `SpikingSelectionParams`) has LIF pools with slow
recurrent excitation and a shared inhibitory pool in brian2, and reads the winner from spike
counts after a short commit period without input.

**mPFC** — the expected effect of a plan in a shape context: the effect kind the plan is meant
to cause, and the expected recognition reward, a linear read of the context population (AIP /
cIPS activity) per plan, taught by the delta rule. It is the prediction VTA compares the
recognition reward with (`neurocausal.reward.RewardPredictionError`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurocausal.errors import ParameterError, check_finite, check_int, check_positive, check_range
from neurocausal.reward import RewardPredictionError
from neurocausal.seeding import as_generator

from .parietal import PLANS

__all__ = ["PLANS", "EXPECTED_EFFECT", "SelectionParams", "SpikingSelectionParams", "Selection", "ActionSelection",
           "ExpectedEffect"]

# The effect a plan is meant to cause (the event the recognition pathway should report).
EXPECTED_EFFECT = {"touch": "touch", "grasp": "grasp", "squash": "squash", "bend": "bend"}


@dataclass(frozen=True)
class SelectionParams:
    """dlPFC winner-take-all (thesis §5.1.3).

    n_per_plan : int
        Neurons per plan pool (all of a pool share its rate in this rate realisation).
    tau : float, s
        Time constant of the pools.
    self_excitation : float > 1
        alpha: above 1 the winner holds itself once the input is gone.
    inhibition : float > 0
        beta, between pools.
    baseline : float
        I_0, drive common to every plan.
    bias_gain : float >= 0
        g, gain of the AIP affordance bias.
    explore : float >= 0
        Default standard deviation of the exploration noise xi.
    noise : float > 0
        Small fixed noise that breaks exact ties (no plan favoured).
    duration, dt : float, s
        Length and step of one selection.
    win_rate : float in (0, 1)
        A selection is decided when one pool is above this and all others below 1 - it.
    """

    n_per_plan: int = 20
    tau: float = 0.02
    self_excitation: float = 1.5
    inhibition: float = 2.0
    baseline: float = 0.3
    bias_gain: float = 1.0
    explore: float = 0.0
    noise: float = 0.01
    duration: float = 0.3
    dt: float = 0.001
    win_rate: float = 0.9

    def __post_init__(self):
        check_int("SelectionParams.n_per_plan", self.n_per_plan, low=1, high=10000)
        check_positive("SelectionParams.tau", self.tau)
        check_range("SelectionParams.self_excitation", self.self_excitation, 1.0 + 1e-6, 10.0)
        check_positive("SelectionParams.inhibition", self.inhibition)
        check_finite("SelectionParams.baseline", self.baseline)
        check_positive("SelectionParams.bias_gain", self.bias_gain, allow_zero=True)
        check_positive("SelectionParams.explore", self.explore, allow_zero=True)
        check_positive("SelectionParams.noise", self.noise)
        check_positive("SelectionParams.duration", self.duration)
        check_positive("SelectionParams.dt", self.dt)
        if self.dt > self.tau / 2:
            raise ParameterError("SelectionParams.dt", self.dt, f"<= tau / 2 ({self.tau / 2})")
        check_range("SelectionParams.win_rate", self.win_rate, 0.5 + 1e-6, 1.0 - 1e-6)


@dataclass(frozen=True)
class SpikingSelectionParams:
    """The spiking realisation of dlPFC (brian2): per plan a pool of ``n_per_plan`` LIF
    neurons, each driven by its own Poisson input at ``in_rate * [I_i]_+``, recurrently
    excited within the pool through a slow (NMDA-like, ``tau_e``) current with probability
    ``p_connect``, and all inhibited by one shared inhibitory pool (Wang 2002 style):

    .. math:: \\tau_m \\dot v = -v + g_e - g_i, \\quad \\tau_e \\dot g_e = -g_e, \\quad
              \\tau_{inh} \\dot g_i = -g_i

    After the input phase (``SelectionParams.duration``) the input is removed for
    ``commit`` s: the attractor settles on one pool (ties resolve there), which then holds
    itself. The winner is the pool with most spikes in the commit window; activity is the
    pool rate over ``rate_ref`` (clipped to [0, 1]) in ``bin`` s bins. The network is built
    by `neurocausal.backends.networks.SpikingDLPFC` (measurements of its attractor:
    ``docs/notes/2026-12-17-f5-and-backends.md``).
    """

    n_inh: int = 10
    in_rate: float = 400.0
    j_in: float = 0.5
    j_ee: float = 0.2
    j_ei: float = 0.05
    j_ie: float = 1.5
    tau_m: float = 0.02
    tau_e: float = 0.1
    tau_inh: float = 0.01
    refractory: float = 0.005
    p_connect: float = 0.5
    commit: float = 0.15
    rate_ref: float = 200.0
    dt: float = 0.001
    bin: float = 0.01

    def __post_init__(self):
        check_int("SpikingSelectionParams.n_inh", self.n_inh, low=1, high=10000)
        for name in ("in_rate", "j_in", "j_ee", "j_ei", "j_ie", "tau_m", "tau_e", "tau_inh", "commit", "rate_ref",
                     "dt", "bin"):
            check_positive(f"SpikingSelectionParams.{name}", getattr(self, name))
        check_positive("SpikingSelectionParams.refractory", self.refractory, allow_zero=True)
        check_range("SpikingSelectionParams.p_connect", self.p_connect, 1e-3, 1.0)
        if abs(self.tau_inh - self.tau_m) < 1e-6:
            raise ParameterError("SpikingSelectionParams.tau_inh", self.tau_inh, "!= tau_m (exact integration)")
        if self.bin < self.dt or self.dt > 0.002:
            raise ParameterError("SpikingSelectionParams.dt/bin", (self.dt, self.bin), "dt <= 2 ms and bin >= dt")


@dataclass
class Selection:
    """One dlPFC decision.

    plan : str
        The winner.
    activity : (T, n_plans) array
        Pool rates in [0, 1] over the selection.
    winner_rate : float
        The winner's final rate.
    t : (T,) array, s
    decided_at : float, s
        When one pool won (NaN if the competition had not settled by the end).
    inputs : (n_plans,) array
        I_i (baseline + gain x bias + noise).
    """
    _state = ("activity", "t", "inputs", "spikes")   # persisted by neurocausal.agentfile (while held)

    plan: str
    activity: np.ndarray
    winner_rate: float
    t: np.ndarray
    decided_at: float
    inputs: np.ndarray
    plans: tuple = PLANS
    spikes: tuple | None = None   # spiking realisation: (neuron index, time s) over the selection

    @property
    def index(self) -> int:
        return self.plans.index(self.plan)


class ActionSelection:
    """dlPFC: winner-take-all over candidate plans, biased by affordances, holding the winner.

    Parameters
    ----------
    plans : tuple of str
    params : SelectionParams
    rng : numpy Generator or int seed
        Source of the exploration noise (and, spiking, of brian2's seed for each selection).
    backend : {"rate", "spiking"}
        Rate: the equations above, integrated in numpy. Spiking: LIF pools in brian2
        (`SpikingSelectionParams`); one network per structure and constants, built once per
        process by the `Simulator` (`neurocausal.backends.networks.SpikingDLPFC`) and reused.
    spiking : SpikingSelectionParams
    codegen : {"cython", "numpy"}

    Examples
    --------
    >>> sel = ActionSelection(rng=1).select(np.array([0.0, 0.9, 0.1, 0.0]))
    >>> sel.plan
    'grasp'
    """
    _state = ("rng", "held")   # persisted by neurocausal.agentfile; held: the last selection, or None
    _state_optional = ("held",)

    area = "dlPFC"
    probeable = ("activity",)

    def __init__(self, plans: tuple = PLANS, params: SelectionParams | None = None, rng=None,
                 backend: str = "rate", spiking: SpikingSelectionParams | None = None, codegen: str = "cython"):
        plans = tuple(plans)
        if backend not in ("rate", "spiking"):
            raise ParameterError("ActionSelection.backend", backend, "'rate' or 'spiking'")
        if codegen not in ("cython", "numpy"):
            raise ParameterError("ActionSelection.codegen", codegen, "'cython' or 'numpy'")
        if spiking is not None and not isinstance(spiking, SpikingSelectionParams):
            raise ParameterError("ActionSelection.spiking", spiking, "a SpikingSelectionParams")
        self.backend, self.codegen = backend, codegen
        self.spiking = spiking or SpikingSelectionParams()
        if len(plans) < 2 or len(set(plans)) != len(plans):
            raise ParameterError("ActionSelection.plans", plans, "at least two distinct plan names")
        if params is not None and not isinstance(params, SelectionParams):
            raise ParameterError("ActionSelection.params", params, "a SelectionParams")
        self.plans = plans
        self.params = params or SelectionParams()
        self.rng = as_generator(rng, "ActionSelection.rng")
        self.held: Selection | None = None

    def _bias(self, aip_bias) -> np.ndarray:
        if aip_bias is None:
            return np.zeros(len(self.plans))
        b = np.asarray(aip_bias, dtype=float)
        if b.shape != (len(self.plans),) or not np.all(np.isfinite(b)):
            raise ParameterError("ActionSelection.aip_bias", aip_bias, f"a finite array of shape ({len(self.plans)},)")
        return b

    def _integrate(self, u: np.ndarray, inputs: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        a, se, inh = p.dt / p.tau, p.self_excitation, p.inhibition
        # Python floats, not numpy (with a handful of plan units the ufunc dispatch of
        # np.clip dominated): the same arithmetic in the same order, bit-identical.
        uu, xs = [float(v) for v in u], [float(v) for v in inputs]
        out = np.empty((steps, u.size))
        for k in range(steps):
            r = [min(max(v, 0.0), 1.0) for v in uu]
            total = sum(r)
            uu = [v + a * (-v + x + se * ri - inh * (total - ri)) for v, x, ri in zip(uu, xs, r)]
            out[k] = [min(max(v, 0.0), 1.0) for v in uu]
        return np.array(uu), out

    def select(self, aip_bias=None, explore: float | None = None, mask=None) -> Selection:
        """Run the competition and hold its winner.

        Parameters
        ----------
        aip_bias : (n_plans,) array or None
            Affordances from AIP (None: no bias).
        explore : float >= 0, optional
            Standard deviation of the exploration noise (default ``params.explore``).
        mask : sequence of bool, optional
            Plans allowed to compete (others get no input; e.g. a curriculum stage).
        """
        p = self.params
        b = self._bias(aip_bias)
        sd = p.explore if explore is None else check_positive("ActionSelection.explore", explore, allow_zero=True)
        n = len(self.plans)
        xi = self.rng.normal(0.0, 1.0, n) * np.hypot(sd, p.noise)
        inputs = p.baseline + p.bias_gain * b + xi
        if mask is not None:
            m = np.asarray(mask, dtype=bool)
            if m.shape != (n,) or not m.any():
                raise ParameterError("ActionSelection.mask", mask, f"({n},) booleans with at least one True")
            inputs = np.where(m, inputs, -1.0)
        if self.backend == "spiking":
            self.held = self._select_spiking(inputs)
            return self.held
        steps = max(1, int(round(p.duration / p.dt)))
        u, act = self._integrate(np.zeros(n), inputs, steps)
        t = (np.arange(steps) + 1) * p.dt
        order = np.sort(act, axis=1)
        decided = (order[:, -1] >= p.win_rate) & (order[:, -2] <= 1.0 - p.win_rate)
        decided_at = float(t[np.argmax(decided)]) if decided.any() else float("nan")
        win = int(np.argmax(act[-1] + 1e-9 * inputs))   # ties: the larger input
        self._u = u
        self.held = Selection(self.plans[win], act, float(act[-1, win]), t, decided_at, inputs, self.plans)
        return self.held

    def hold(self, duration: float) -> np.ndarray:
        """Continue the dlPFC dynamics without input for ``duration`` s (execution): the pool
        rates (T, n_plans). The winner's self-excitation keeps it active."""
        if self.held is None:
            raise ParameterError("ActionSelection.hold", None, "called after select()")
        d = check_positive("ActionSelection.hold.duration", duration)
        if self.backend == "spiking":
            net = self._network()
            act, _, _ = net.run(np.zeros(len(self.plans)), d, self, reset=False)
            return act
        steps = max(1, int(round(d / self.params.dt)))
        self._u, act = self._integrate(self._u, np.zeros(len(self.plans)), steps)
        return act

    def release(self) -> None:
        """End of the episode: the held plan is dropped."""
        self.held, self._u = None, None

    def set_backend(self, backend: str, codegen: str | None = None) -> None:
        """Choose the realisation (``codegen`` None: keep the current one); a held plan is
        dropped (its state belongs to the other realisation)."""
        if backend not in ("rate", "spiking"):
            raise ParameterError("ActionSelection.backend", backend, "'rate' or 'spiking'")
        if codegen is not None and codegen not in ("cython", "numpy"):
            raise ParameterError("ActionSelection.codegen", codegen, "'cython' or 'numpy'")
        self.backend, self.held = backend, None
        self.codegen = codegen or self.codegen

    def neurons(self, activity) -> np.ndarray:
        """Per-neuron rates of pool activity ((..., n_plans) -> (..., n_plans * n_per_plan))."""
        return np.repeat(np.asarray(activity, dtype=float), self.params.n_per_plan, axis=-1)

    # -- spiking realisation ---------------------------------------------------------------
    def _network(self):
        """The process's spiking dlPFC of this structure and these constants
        (`neurocausal.backends.networks.SpikingDLPFC`, owned by the `Simulator`)."""
        from neurocausal.backends.simulator import simulator

        sp, n = self.spiking, self.params.n_per_plan
        return simulator().network("dlpfc", (len(self.plans), n, sp, self.codegen), len(self.plans), n, sp,
                                   self.codegen)

    def _select_spiking(self, inputs: np.ndarray) -> Selection:
        p, sp = self.params, self.spiking
        net = self._network()
        self._b2_seed = int(self.rng.integers(2 ** 31 - 1))
        act_in, spk_in, counts_in = net.run(inputs, p.duration, self, reset=True, seed=self._b2_seed)
        act_c, spk_c, counts_c = net.run(np.zeros(len(self.plans)), sp.commit, self, reset=False)
        act = np.concatenate([act_in, act_c])
        nb = act.shape[0]
        t = (np.arange(nb) + 0.5) * sp.bin
        win = int(np.argmax(counts_c + 1e-6 * counts_in + 1e-9 * inputs))
        order = np.sort(act, axis=1)
        # decided: the top pool above half of rate_ref, every other one below a tenth
        decided = (order[:, -1] >= 0.5) & (order[:, -2] <= 0.1) & (np.argmax(act, axis=1) == win)
        decided_at = float(t[np.argmax(decided)]) if decided.any() else float("nan")
        spikes = (np.concatenate([spk_in[0], spk_c[0]]), np.concatenate([spk_in[1], spk_c[1] + p.duration]))
        return Selection(self.plans[win], act, float(act[-1, win]), t, decided_at, inputs, self.plans, spikes)


class ExpectedEffect:
    """mPFC: the expected effect of a plan in a shape context, the prediction VTA uses.

    :math:`V_p(a) = v_p \\cdot a / \\sum a`, taught by the normalised delta rule
    :math:`v_p \\leftarrow v_p + \\alpha (r - V_p(a))\\, a \\sum a / \\sum a^2`, which moves
    :math:`V_p(a)` a fraction alpha of the way to r.

    Parameters
    ----------
    n_context : int
        Size of the context population (e.g. ``Affordances.cips.n``).
    plans : tuple of str
    learning_rate : float in (0, 1]
    rpe : RewardPredictionError
        The dopamine rule ("positive": the thesis; "signed": the option).
    """

    area = "mPFC"
    probeable = ("expectation",)

    def __init__(self, n_context: int, plans: tuple = PLANS, learning_rate: float = 0.2,
                 rpe: RewardPredictionError | None = None):
        self.n_context = check_int("ExpectedEffect.n_context", n_context, low=1)
        self.plans = tuple(plans)
        self.learning_rate = check_range("ExpectedEffect.learning_rate", learning_rate, 1e-9, 1.0)
        if rpe is not None and not isinstance(rpe, RewardPredictionError):
            raise ParameterError("ExpectedEffect.rpe", rpe, "a RewardPredictionError")
        self.rpe = rpe or RewardPredictionError()
        self.v = np.zeros((len(self.plans), self.n_context))

    def _args(self, context, plan):
        if plan not in self.plans:
            raise ParameterError("ExpectedEffect.plan", plan, f"one of {self.plans}")
        a = np.asarray(context, dtype=float)
        if a.shape != (self.n_context,) or not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ParameterError("ExpectedEffect.context", f"array of shape {a.shape}",
                                 f"a finite non-negative array of shape ({self.n_context},)")
        return a, self.plans.index(plan)

    def effect(self, plan: str) -> str:
        """The effect kind the plan is meant to cause."""
        if plan not in self.plans:
            raise ParameterError("ExpectedEffect.plan", plan, f"one of {self.plans}")
        return EXPECTED_EFFECT.get(plan, plan)

    def expectation(self, context, plan: str) -> float:
        a, i = self._args(context, plan)
        s = a.sum()
        return float(self.v[i] @ a / s) if s > 0 else 0.0

    def dopamine(self, context, plan: str, reward: float, learn: bool = True) -> tuple[float, float]:
        """VTA's response to a recognition reward: (dopamine, expectation), then learn."""
        r = check_finite("ExpectedEffect.reward", reward)
        a, i = self._args(context, plan)
        v = self.expectation(a, plan)
        d = self.rpe(r, v)
        if learn and a.max() > 0:
            self.v[i] += self.learning_rate * (r - v) * a * a.sum() / (a @ a)
        return d, v
