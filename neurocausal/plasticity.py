"""Three-factor plasticity: pre x post eligibility, times dopamine (DESIGN "Learning rule").

Two forms of one rule:

* `ThreeFactorRule` — the rate form, applied to a weight matrix between trials (the thesis's
  training on logged experiences, §4.1.1, §4.2.3, with the back-propagated error replaced by
  a dopamine-gated Hebbian association):

  .. math:: e_{ji} = y_j a_i, \\qquad \\Delta W_{ji} = \\eta\\, D\\, e_{ji}\\, B(W_{ji})

  with soft bounds :math:`B = w_{max} - W` when :math:`D e > 0` and :math:`B = W` when
  :math:`D e < 0`, so weights stay in :math:`[0, w_{max}]` whatever the dopamine history.

* `RewardModulatedSTDP` — the spiking form inside brian2 ``Synapses`` (Izhikevich 2007,
  "Solving the distal reward problem"; brian2's ``examples/frompapers/Izhikevich_2007.py``):

  .. math:: \\dot c = -c/\\tau_c + \\mathrm{STDP}(\\Delta t)\\,\\delta(t - t_{pre/post}), \\quad
            \\dot d = -d/\\tau_d + \\textstyle\\sum_k D_k \\delta(t - t_k), \\quad
            \\dot w = \\eta\\, c\\, d

  The eligibility trace c (tau ~ 1 s) remembers a pre-post pairing long enough for a reward
  arriving up to about a second later to turn it into a weight change.

This module does not import brian2: `RewardModulatedSTDP` writes the brian2 model strings and
the namespace (brian2 is imported only inside `RewardModulatedSTDP.namespace`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError, check_finite, check_positive, check_range

__all__ = ["ThreeFactorRule", "OutstarRule", "RewardModulatedSTDP", "TEACHING_RULE", "LEARNING_RULES", "REWARD_WINDOW_S",
           "AFTER_REWARD_S"]

LEARNING_RULES = ("rate-outstar", "r-stdp")   # how a map's plastic projection learns
REWARD_WINDOW_S = 0.1   # the reward window of R-STDP learning: input and teaching population fire together
AFTER_REWARD_S = 2.0    # the silence after it, in which c * d turns into weight


def _vector(name: str, value, n: int | None = None) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "an array of finite non-negative numbers") from None
    if v.ndim != 1 or (n is not None and v.shape[0] != n):
        raise ParameterError(name, f"array of shape {v.shape}", f"shape ({'n' if n is None else n},)")
    if not np.all(np.isfinite(v)):
        raise ParameterError(name, "array with non-finite entries", "finite everywhere")
    if np.any(v < 0):
        raise ParameterError(name, f"array with minimum {v.min():g}", "non-negative (rates or counts)")
    return v


_scalar = check_finite  # one finite-number check for the core (errors.check_finite)


def _decay(x, t: float, tlast, tau: float, dense: bool = False) -> None:
    """``x *= exp(-(t - tlast) / tau)`` in place, bit for bit the elementwise product, at the
    cost of the entries that change: the nonzero ones; with ``dense`` (a trace nonzero
    everywhere) one exponential for every entry updated last at the oldest ``tlast`` and one
    per other entry (``t - tlast`` is monotone in ``tlast``, also in floating point)."""
    if not dense:
        nz = np.flatnonzero(x != 0)   # (a bool mask: 2-4x faster than on floats)
        if nz.size:
            x[nz] = x[nz] * np.exp(-(t - tlast[nz]) / tau)
        return
    if not x.size:
        return
    oldest = tlast.min()
    other = np.flatnonzero(tlast != oldest)
    if other.size > x.size // 2:          # no common update: the plain product
        x *= np.exp(-(t - tlast) / tau)
        return
    x_other = x[other] * np.exp(-(t - tlast[other]) / tau)
    x *= np.exp(-(t - np.full(1, oldest)) / tau)[0]
    x[other] = x_other


def _rates(r_pre, r_post) -> np.ndarray:
    """Product of firing rates (Hz), broadcast; non-negative and finite."""
    a, b = np.asarray(r_pre, dtype=float), np.asarray(r_post, dtype=float)
    for name, v in (("r_pre", a), ("r_post", b)):
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ParameterError(f"RewardModulatedSTDP.{name}", v, "finite rates >= 0 Hz")
    out = a * b
    return out if out.ndim else float(out)


def _horizon(name: str, h) -> float:
    """A reading time after a release: > 0 s, infinity allowed (when c*d has vanished)."""
    try:
        v = float(h)
    except (TypeError, ValueError):
        raise ParameterError(name, h, "a number of seconds > 0 (inf allowed)") from None
    if math.isnan(v) or v <= 0:
        raise ParameterError(name, h, "a number of seconds > 0 (inf allowed)")
    return v


def _target(code: str) -> str:
    """The synapse's own variables renamed to ``name_post``: the same code run by a
    projection whose targets are these synapses (a dopamine release)."""
    import re

    return re.sub(r"\b(w|c|d|apre|apost|tlast)\b", r"\1_post", code)


@dataclass(frozen=True)
class ThreeFactorRule:
    """Rate-form three-factor rule: ``dW = learning_rate * dopamine * post x pre * bound``.

    Parameters
    ----------
    learning_rate : float > 0
        eta, per unit dopamine and unit eligibility (rates in [0, 1]).
    w_max : float > 0
        Upper weight bound; the lower bound is 0 (excitatory synapses).
    bound : {"soft", "hard"}
        ``"soft"`` (default): multiplicative bounds, ``(w_max - W)`` for potentiation and
        ``W`` for depression, so weights approach the bounds smoothly. ``"hard"``: additive
        change clipped to ``[0, w_max]``.
    row_max : float or None
        Optional cap on each post neuron's summed input weight (synaptic scaling): rows
        whose sum exceeds it are scaled down to it after the update.

    Notes
    -----
    Thesis §4.2.3: the reach map associates the retinal input with the output pattern
    encoding the arm's *actual* joint angles at a touch, the learning rate set by the touch
    score; here dopamine carries score x reward prediction error.
    """

    learning_rate: float = 0.1
    w_max: float = 1.0
    bound: str = "soft"
    row_max: float | None = None

    def __post_init__(self):
        check_positive("ThreeFactorRule.learning_rate", self.learning_rate)
        check_positive("ThreeFactorRule.w_max", self.w_max)
        if self.bound not in ("soft", "hard"):
            raise ParameterError("ThreeFactorRule.bound", self.bound, "'soft' or 'hard'")
        if self.row_max is not None:
            check_positive("ThreeFactorRule.row_max", self.row_max)

    def eligibility(self, pre, post) -> np.ndarray:
        """The Hebbian eligibility of every synapse.

        Parameters
        ----------
        pre : array_like, shape (n_pre,)
        post : array_like, shape (n_post,)

        Returns
        -------
        ndarray, shape (n_post, n_pre)
            :math:`e_{ji} = a^{post}_j a^{pre}_i`.
        """
        return np.outer(_vector("ThreeFactorRule.post", post), _vector("ThreeFactorRule.pre", pre))

    def update(self, W: np.ndarray, pre, post, dopamine: float, *, in_place: bool = True) -> np.ndarray:
        """Apply one update and return the change actually applied.

        Parameters
        ----------
        W : ndarray (n_post, n_pre), float
            Modified in place if ``in_place`` (the default), so every realisation sharing it
            sees the change.
        pre : array_like (n_pre,), non-negative
        post : array_like (n_post,), non-negative
        dopamine : float
            The third factor (signed); 0 gives no change.

        Returns
        -------
        dW : ndarray (n_post, n_pre)
        """
        if not isinstance(W, np.ndarray) or W.ndim != 2 or not np.issubdtype(W.dtype, np.floating):
            raise ParameterError("ThreeFactorRule.W", type(W).__name__, "a 2-D float numpy array")
        pre = _vector("ThreeFactorRule.pre", pre, W.shape[1])
        post = _vector("ThreeFactorRule.post", post, W.shape[0])
        d = _scalar("ThreeFactorRule.dopamine", dopamine)
        if d == 0.0:
            return np.zeros_like(W)
        step = (self.learning_rate * d) * np.outer(post, pre)
        if self.bound == "soft":
            dW = np.where(step > 0, step * (self.w_max - W), step * W)
        else:
            dW = step
        new = np.clip(W + dW, 0.0, self.w_max)
        if self.row_max is not None:
            rows = new.sum(axis=1)
            over = rows > self.row_max
            if np.any(over):
                new[over] *= (self.row_max / rows[over])[:, None]
        dW = new - W
        if in_place:
            W[...] = new
        return dW


@dataclass(frozen=True)
class OutstarRule:
    r"""Three-factor outstar rule (Grossberg): each active input learns the post *pattern*.

    .. math:: \Delta W_{ji} = \min(1, \eta D a_i)\,(p_j - W_{ji})

    for dopamine :math:`D > 0`; with :math:`D < 0` the weights move away from the pattern,
    :math:`\Delta W_{ji} = \eta D a_i\, p_j\, W_{ji}` (depression of the co-active pairs
    only, proportional to the weight). Weights stay in ``[0, w_max]`` (with patterns in
    [0, 1]; results are clipped). An input neuron's outgoing weights converge to the
    dopamine-weighted mean of the patterns seen with it: a mixture of bumps, so two arm
    solutions stay two bumps for the WTA-local readout instead of being averaged into one
    value (thesis §4.2.3, §4.3.3).

    Parameters
    ----------
    learning_rate : float > 0
        eta, per unit dopamine and unit pre activity.
    w_max : float > 0
    """

    learning_rate: float = 0.1
    w_max: float = 1.0
    pre_threshold: float = 1e-2

    def __post_init__(self):
        check_positive("OutstarRule.learning_rate", self.learning_rate)
        check_positive("OutstarRule.w_max", self.w_max)
        check_range("OutstarRule.pre_threshold", self.pre_threshold, 0.0, 1.0)

    def update(self, W: np.ndarray, pre, post, dopamine: float) -> float:
        """Apply one update to ``W`` in place.

        Parameters
        ----------
        W : ndarray, shape (n_post, n_pre), float
            Modified in place: every realisation sharing it sees the change.
        pre : array_like, shape (n_pre,)
            Presynaptic activity in [0, 1]; only inputs above ``pre_threshold`` learn.
        post : array_like, shape (n_post,)
            The teaching pattern (e.g. the code of the actual joint angles at a touch).
        dopamine : float
            The third factor, signed; 0 gives no change.

        Returns
        -------
        float
            The size of the change, :math:`\\sum |\\Delta W|` (`delta` returns the change
            itself without applying it).
        """
        cols, new, sub = self._columns(W, pre, post, dopamine)
        if cols.size == 0:
            return 0.0
        W[:, cols] = new
        return float(np.abs(new - sub).sum())

    def delta(self, W: np.ndarray, pre, post, dopamine: float) -> np.ndarray:
        """The change one update would make; ``W`` is not modified.

        Parameters
        ----------
        W, pre, post, dopamine
            As in `update`.

        Returns
        -------
        ndarray, shape (n_post, n_pre)
        """
        cols, new, sub = self._columns(W, pre, post, dopamine)
        dW = np.zeros_like(W)
        if cols.size:
            dW[:, cols] = new - sub
        return dW

    def _columns(self, W, pre, post, dopamine):
        """(columns that move, their new values, their old values)."""
        if not isinstance(W, np.ndarray) or W.ndim != 2 or not np.issubdtype(W.dtype, np.floating):
            raise ParameterError("OutstarRule.W", type(W).__name__, "a 2-D float numpy array")
        pre = _vector("OutstarRule.pre", pre, W.shape[1])
        post = _vector("OutstarRule.post", post, W.shape[0])
        d = _scalar("OutstarRule.dopamine", dopamine)
        # Only inputs above pre_threshold learn: a population bump has long Gaussian tails,
        # and updating every column would cost the whole matrix per experience.
        cols = np.flatnonzero(pre > self.pre_threshold) if d != 0.0 else np.zeros(0, dtype=int)
        if cols.size == 0:
            return cols, None, None
        gate = self.learning_rate * d * pre[cols]
        sub = W[:, cols]
        if d > 0:
            new = sub + np.minimum(gate, 1.0) * (post[:, None] - sub)
        else:
            new = sub + gate * post[:, None] * sub
        np.clip(new, 0.0, self.w_max, out=new)
        return cols, new, sub


@dataclass(frozen=True)
class RewardModulatedSTDP:
    """Reward-modulated STDP with eligibility and dopamine traces (Izhikevich 2007).

    STDP sets the eligibility: a post spike adds the pre trace
    :math:`x_{pre}` (each pre spike adds ``a_plus``, decays with ``tau_plus``), a pre spike
    adds the post trace :math:`x_{post}` (each post spike subtracts ``a_minus``, decays with
    ``tau_minus``); c is clipped to ``[-c_max, c_max]``. Dopamine pulses add to d; the
    weight integrates :math:`\\dot w = \\eta c d`, clipped to ``[0, w_max]``.

    Implementation: every variable is integrated *exactly* and lazily, at the synapse's own
    events (and at `catch_up` between runs), from the closed form

    .. math:: w(t_0+s) = w_0 + \\eta\\, c_0 d_0\\, \\tau_{cd}\\,(1 - e^{-s/\\tau_{cd}}),\\quad
              \\tau_{cd} = \\frac{\\tau_c \\tau_d}{\\tau_c + \\tau_d}

    so a 640k-synapse map costs nothing per time step (no clock-driven synaptic update).

    Parameters
    ----------
    tau_c, tau_d, tau_plus, tau_minus : float, s
        Eligibility (1 s), dopamine (0.2 s) and STDP window (20 ms) time constants.
    a_plus, a_minus : float >= 0
        STDP amplitudes (Izhikevich: 1.0 and 1.5).
    learning_rate : float > 0
        eta in 1/s: weight change per unit c, unit d and second.
    w_max, c_max : float > 0
    bound : {"hard", "soft"}
        "hard" (Izhikevich 2007): STDP adds the traces to c, w is clipped to [0, w_max].
        "soft" (weight-dependent STDP, van Rossum et al. 2000; Gütig et al. 2003):
        potentiation of c scaled by (1 - w / w_max), depression by w / w_max, so a synapse
        whose own spikes cause the post spikes cannot run away to the bound.
    teacher_forcing : bool
        During a reward window (`SpikingMap.reward_window`) the plastic synapses do not drive
        their outputs: only the teaching population fires them, while their pre spikes still
        make STDP (acetylcholine's suppression of feedforward transmission while learning,
        Hasselmo 1999). Without it the map's learned drive fires its earlier plans beside the
        taught one and STDP strengthens them too; the mean field (`expected_dw`) counts only
        the taught firing. Dev seed 0, stage 2, 1500 attempts in spikes: 88.3 % of spiking
        tests with it, 75.0 % without, 95.0 % for the mean-field twin
        (``docs/notes/2026-12-18-learning-in-spikes-stages-2-3.md``).
    recall_eligibility : bool
        Whether STDP makes eligibility when the map is only read (`SpikingMap.run` without a
        teaching population: a plan window). False: only a reward window makes eligibility,
        as acetylcholine separates encoding from recall (Hasselmo 2006), so a reward credits
        the taught pattern and not the map's own plan; the mean field (`expected_dw`) has no
        plan term either. With it, the plan's eligibility (output fired by the map's strongest
        synapses, a causal pre -> post correlation) is credited by the touch's dopamine
        1-2 s later and F2/F4's weights run away to w_max (stage 1 in spikes, dev seed 1:
        35/60 tests with it, 57/60 without; docs/notes/2026-12-18-stage-1-in-spikes.md).
        In the brian2 synapses it is the shared flag ``stdp_off``.
    pre_gate : bool
        Whether, in a reward window, inputs less active than the map's learn threshold (its
        outstar's ``pre_threshold``: ``ReachMapParams.learn_threshold`` and the F5 maps')
        stay silent, so that the window's eligibility, like the outstar's update, is
        confined to the core of the input bump. False (the default, and every record's): all
        inputs fire at their rates and an association reaches as far as the input code's
        Gaussian tails; stage 3's causative map then learns 3-5 times as many weights as the
        outstar's (dev seed 0). Measured on dev seeds in
        docs/notes/2026-12-25-reruns-after-knock-check.md; not yet in spikes.
    pre_depression : float >= 0
        beta: each pre spike also subtracts :math:`\\beta\\, w / w_{max}` from c, whether or not
        the output fires (homosynaptic LTD by presynaptic activity alone: the presynaptic
        term :math:`w^{in}` of Kempter, Gerstner & van Hemmen 1999, made weight-dependent).
        Under dopamine an active input's synapses onto outputs the teacher leaves silent then
        weaken, and the mean field becomes the outstar's (Grossberg's dW ~ a (p - W)):
        :math:`\\dot{E}[c] \\propto r_{pre}(r_{post} B - \\beta w / w_{max})`, B the net
        window :math:`A_+\\tau_+ - A_-\\tau_-`, which moves w toward
        :math:`w_{max} r_{post} B / \\beta`; with :math:`\\beta = r_{max} B` toward the taught
        pattern. 0 (the default, and every record's): Hebbian growth only, every rewarded
        association is kept.
    """

    tau_c: float = 1.0
    tau_d: float = 0.2
    tau_plus: float = 0.02
    tau_minus: float = 0.02
    a_plus: float = 1.0
    a_minus: float = 1.5
    learning_rate: float = 1.0
    w_max: float = 1.0
    c_max: float = 5.0
    bound: str = "hard"
    teacher_forcing: bool = False
    recall_eligibility: bool = True
    pre_gate: bool = False
    pre_depression: float = 0.0

    def __post_init__(self):
        for name in ("teacher_forcing", "recall_eligibility", "pre_gate"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"RewardModulatedSTDP.{name}", getattr(self, name), "True or False")
        if self.bound not in ("hard", "soft"):
            raise ParameterError("RewardModulatedSTDP.bound", self.bound, "'hard' or 'soft'")
        for name in ("tau_c", "tau_d", "tau_plus", "tau_minus", "learning_rate", "w_max", "c_max"):
            check_positive(f"RewardModulatedSTDP.{name}", getattr(self, name))
        for name in ("a_plus", "a_minus", "pre_depression"):
            check_positive(f"RewardModulatedSTDP.{name}", getattr(self, name), allow_zero=True)

    @property
    def tau_cd(self) -> float:
        """Time constant of the product c·d."""
        return self.tau_c * self.tau_d / (self.tau_c + self.tau_d)

    # -- brian2 model strings ---------------------------------------------------------------
    STATE = ("w", "c", "d", "apre", "apost")

    def model(self) -> str:
        """Variables of the brian2 ``Synapses`` model (no clock-driven equation); ``stdp_off``
        (shared, 0 until set) closes STDP's writes to c (``recall_eligibility``)."""
        return "w : 1\nc : 1\nd : 1\napre : 1\napost : 1\ntlast : second\nstdp_off : 1 (shared)"

    def catch_up_code(self) -> str:
        """Exact integration from ``tlast`` to ``t``; run before any event's own changes."""
        return (
            "w = clip(w + rstdp_eta * c * d * rstdp_tau_cd * (1 - exp(-(t - tlast) / rstdp_tau_cd)), 0, rstdp_w_max)\n"
            "c = c * exp(-(t - tlast) / rstdp_tau_c)\n"
            "d = d * exp(-(t - tlast) / rstdp_tau_d)\n"
            "apre = apre * exp(-(t - tlast) / rstdp_tau_plus)\n"
            "apost = apost * exp(-(t - tlast) / rstdp_tau_minus)\n"
            "tlast = t\n"
        )

    def on_pre(self, transmit: str = "") -> str:
        """Pre spike: catch up, pre trace, depression of c by the post trace, then transmit."""
        dep = "apost * w / rstdp_w_max" if self.bound == "soft" else "apost"
        if self.pre_depression > 0:   # the presynaptic term, whether or not the output fires
            dep += " - rstdp_beta * w / rstdp_w_max"
        return (
            self.catch_up_code()
            + "apre += rstdp_a_plus\n"
            + f"c = clip(c + (1 - stdp_off) * ({dep}), -rstdp_c_max, rstdp_c_max)\n"
            + transmit
        )

    def on_post(self) -> str:
        """Post spike: catch up, post trace, potentiation of c by the pre trace."""
        pot = "apre * (1 - w / rstdp_w_max)" if self.bound == "soft" else "apre"
        return (
            self.catch_up_code()
            + "apost -= rstdp_a_minus\n"
            + f"c = clip(c + (1 - stdp_off) * {pot}, -rstdp_c_max, rstdp_c_max)\n"
        )

    def on_dopamine(self) -> str:
        """A dopamine release onto the synapse (the ``on_pre`` of a VTA -> synapse projection,
        as brian2's Izhikevich 2007 example): catch the *target* synapse up to now, then add
        the release ``da`` (a variable of the VTA projection) to its d."""
        return _target(self.catch_up_code()) + "d_post += da\n"

    def namespace(self) -> dict:
        """brian2 namespace entries for the model strings (imports brian2)."""
        import brian2 as b2

        s = b2.second
        return {
            "rstdp_tau_c": self.tau_c * s,
            "rstdp_tau_d": self.tau_d * s,
            "rstdp_tau_cd": self.tau_cd * s,
            "rstdp_tau_plus": self.tau_plus * s,
            "rstdp_tau_minus": self.tau_minus * s,
            "rstdp_a_plus": self.a_plus,
            "rstdp_a_minus": self.a_minus,
            "rstdp_eta": self.learning_rate / s,
            "rstdp_w_max": self.w_max,
            "rstdp_c_max": self.c_max,
            "rstdp_beta": self.pre_depression,
        }

    # -- numpy twin of the event code (used between runs and as the test reference) --------
    def catch_up(self, state: dict, t: float, changed: list | None = None, bounded: bool = False,
                 stamp: float | None = None) -> dict:
        """Integrate the synapses' state exactly to time ``t`` with no spikes in between.

        With :math:`\\tau_{cd} = \\tau_c \\tau_d / (\\tau_c + \\tau_d)`, over :math:`s = t - t_{last}`:
        :math:`w \\mathrel{+}= \\eta c d \\tau_{cd} (1 - e^{-s/\\tau_{cd}})` (clipped to
        ``[0, w_max]``), and ``c``, ``d``, ``apre``, ``apost`` decay exponentially.

        Parameters
        ----------
        state : dict of ndarray
            ``w, c, d, apre, apost, tlast`` (times in s); modified in place.
        t : float
            s, not before any synapse's ``tlast``.
        changed : list, optional
            Receives the indices of the weights that changed (an int array; None when any
            may have: a weight outside ``[0, w_max]`` was clipped).
        bounded : bool
            The caller knows every weight is in ``[0, w_max]`` (the spiking network's code
            clips each update): only the weights this catch-up moves are checked and
            clipped, which gives what clipping all of them would.
        stamp : float, optional
            The time written into ``tlast`` (default ``t``; `SpikingMap.elapse` writes the
            network's clock, which a silence does not advance).

        Returns
        -------
        dict
            ``state``.
        """
        tl = state["tlast"]
        if tl.size and t - tl.max() < -1e-12:
            raise ParameterError("RewardModulatedSTDP.catch_up.t", t, ">= every synapse's last update")
        # Bit for bit the elementwise closed form (`advance`), computed where it changes
        # something: a zero trace stays zero and a zero eligibility leaves w alone, and most
        # traces are zero (a learned F2/F4: c on 0.5 % of 2.6 M synapses, apre on 16 %); the
        # dense dopamine trace decays by one exponential for the synapses sharing the
        # oldest update (most of them: the last release or silence touched every synapse).
        w, c, d = state["w"], state["c"], state["d"]
        nz = np.flatnonzero(c != 0)
        if nz.size:
            sc = t - tl[nz]
            cd = c[nz]
            tcd = self.tau_cd
            w[nz] = w[nz] + self.learning_rate * cd * d[nz] * tcd * (1 - np.exp(-sc / tcd))
            c[nz] = cd * np.exp(-sc / self.tau_c)
        if bounded:   # the rest is in bounds already: clip what moved
            wn = w[nz]
            if nz.size and (wn.min() < 0.0 or wn.max() > self.w_max):
                w[nz] = np.clip(wn, 0.0, self.w_max)
            clipped = False
        else:
            clipped = bool(w.size and (w.min() < 0.0 or w.max() > self.w_max))
            if clipped:
                np.clip(w, 0.0, self.w_max, out=w)
        if changed is not None:
            changed.append(None if clipped else nz)
        _decay(d, t, tl, self.tau_d, dense=True)
        _decay(state["apre"], t, tl, self.tau_plus)
        _decay(state["apost"], t, tl, self.tau_minus)
        tl[...] = t if stamp is None else stamp
        return state

    def advance(self, w, c, d, s):
        """``(w, c, d)`` after ``s`` seconds without events (arrays or floats, broadcast; w
        clipped to ``[0, w_max]``): the closed form of `catch_up`, which a record of the
        rule's state (`neurocausal.probe_learning`) also reads its traces from."""
        tcd = self.tau_cd
        w = np.clip(w + self.learning_rate * c * d * tcd * (1 - np.exp(-s / tcd)), 0.0, self.w_max)
        return w, c * np.exp(-s / self.tau_c), d * np.exp(-s / self.tau_d)

    def analytic(self, c0: float, d0: float, s: float) -> tuple[float, float, float]:
        """The closed form of one synapse with no events and no clipping (the test reference).

        Parameters
        ----------
        c0, d0 : float
            Eligibility and dopamine at time 0.
        s : float
            Elapsed time, s.

        Returns
        -------
        (float, float, float)
            ``c(s)``, ``d(s)`` and the weight change over ``[0, s]``.
        """
        check_positive("RewardModulatedSTDP.analytic.s", s, allow_zero=True)
        tcd = self.tau_cd
        return (
            c0 * math.exp(-s / self.tau_c),
            d0 * math.exp(-s / self.tau_d),
            self.learning_rate * c0 * d0 * tcd * (1 - math.exp(-s / tcd)),
        )

    # -- distal reward and the mean field (issue 19, items 2 and 3) ---------------------------
    def distal_dw(self, c0, delay, dopamine: float = 1.0, horizon: float = math.inf):
        """Weight change of a synapse tagged with eligibility ``c0`` when dopamine arrives
        ``delay`` seconds later (no other spike; Izhikevich 2007, "the distal reward problem").

        .. math:: \\Delta w = \\eta\\, D\\, c_0\\, e^{-\\delta/\\tau_c}\\, \\tau_{cd}
                  \\left(1 - e^{-h/\\tau_{cd}}\\right)

        The credit falls as :math:`e^{-\\delta/\\tau_c}`: with tau_c = 1 s, 82 % of the
        immediate change at 0.2 s, 61 % at 0.5 s, 37 % at 1 s, 14 % at 2 s.

        Parameters
        ----------
        c0 : float or array
            Eligibility just after the pairing.
        delay : float or array, s >= 0
            Pairing to dopamine.
        dopamine : float
            The release D added to d.
        horizon : float, s > 0
            How long after the release the weight is read (default: when c*d has vanished).

        Returns
        -------
        float or ndarray (broadcast of ``c0`` and ``delay``)
        """
        delay = np.asarray(delay, dtype=float)
        if not np.all(np.isfinite(delay)) or np.any(delay < 0):
            raise ParameterError("RewardModulatedSTDP.distal_dw.delay", delay, "finite delays >= 0 s")
        horizon = _horizon("RewardModulatedSTDP.distal_dw.horizon", horizon)
        d = _scalar("RewardModulatedSTDP.distal_dw.dopamine", dopamine)
        tcd = self.tau_cd
        out = (self.learning_rate * d * np.asarray(c0, dtype=float) * np.exp(-delay / self.tau_c)
               * tcd * -np.expm1(-horizon / tcd))
        return out if out.ndim else float(out)

    def window_taus(self, dt: float | None = None) -> tuple[float, float]:
        """Effective STDP window widths (tau+', tau-') of the trace sums at time step ``dt``.

        Continuous time (``dt`` None): (tau_plus, tau_minus). On a clock with step dt, with
        Bernoulli spikes and a pre spike in the same step as a post spike counted as
        pre-before-post (brian2 runs a synapse's ``on_pre`` before its ``on_post``):
        :math:`\\tau_+' = dt / (1 - e^{-dt/\\tau_+})` (lags 0, 1, 2, ... steps) and
        :math:`\\tau_-' = dt\\, e^{-dt/\\tau_-} / (1 - e^{-dt/\\tau_-})` (lags 1, 2, ...).
        """
        if dt is None:
            return self.tau_plus, self.tau_minus
        dt = check_positive("RewardModulatedSTDP.dt", dt)
        qp, qm = math.exp(-dt / self.tau_plus), math.exp(-dt / self.tau_minus)
        return dt / (1 - qp), dt * qm / (1 - qm)

    def _c_terms(self, dt):
        """E[c(t)] per unit rate product on [0, T] as sum_k alpha_k exp(-mu_k t)."""
        tp, tm = self.window_taus(dt)
        A = self.a_plus * tp - self.a_minus * tm
        Bp, Bm = self.a_plus * tp, self.a_minus * tm
        lc, lp, lm = 1 / self.tau_c, 1 / self.tau_plus, 1 / self.tau_minus
        # dE[c]/dt = -E[c]/tau_c + k(t), k(t) = A - Bp e^{-t/tau+} + Bm e^{-t/tau-} (traces
        # start empty at t = 0); integrated with the causal kernel e^{-(t-s)/tau_c}.
        mus = np.array([0.0, lc, lp, lm])
        alphas = np.array([A * self.tau_c, -A * self.tau_c + Bp / (lc - lp) - Bm / (lc - lm),
                           -Bp / (lc - lp), Bm / (lc - lm)])
        return mus, alphas

    def eligibility_rate(self, r_pre, r_post, dt: float | None = None):
        """Drift of the eligibility under independent Poisson firing (steady traces).

        .. math:: \\kappa = r_{pre}\\, r_{post}\\, (A_+ \\tau_+ - A_- \\tau_-)

        per second (see `expected_dw`). With Izhikevich's amplitudes (1.0, 1.5) and equal
        windows it is negative: uncorrelated firing depresses under positive dopamine; only
        the causal pre -> post correlation of a driven synapse (not in this term) potentiates.
        """
        tp, tm = self.window_taus(dt)
        return _rates(r_pre, r_post) * (self.a_plus * tp - self.a_minus * tm)

    def expected_eligibility(self, r_pre, r_post, t, *, duration: float, c0=0.0, dt: float | None = None, w=None):
        """E[c(t)] for independent Poisson firing at (r_pre, r_post) Hz during [0, duration]
        (silence afterwards), traces empty and eligibility ``c0`` at 0 (see `expected_dw`);
        hard bounds; ``w`` the (constant) weight, needed with ``pre_depression``."""
        if self.bound == "soft":
            raise ParameterError("RewardModulatedSTDP.bound", self.bound, "'hard' for expected_eligibility")
        rho = _rates(r_pre, r_post)
        t = np.asarray(t, dtype=float)
        T = check_positive("RewardModulatedSTDP.duration", duration, allow_zero=True)
        mus, alphas = self._c_terms(dt)
        tt = np.minimum(t, T)
        after = np.exp(-np.maximum(t - T, 0.0) / self.tau_c)
        unit = np.tensordot(alphas, np.exp(-np.multiply.outer(mus, tt)), axes=1) * after
        out = rho * unit + np.asarray(c0, dtype=float) * np.exp(-t / self.tau_c)
        if self.pre_depression > 0:
            if w is None:
                raise ParameterError("RewardModulatedSTDP.expected_eligibility.w", None, "the weight, with pre_depression > 0")
            x = np.asarray(w, dtype=float) / self.w_max
            out = out - self.pre_depression * x * _rates(r_pre, 1.0) * self.tau_c * -np.expm1(-tt / self.tau_c) * after
        return out

    def expected_dw(self, r_pre, r_post, *, duration: float, t_reward: float, dopamine: float = 1.0,
                    horizon: float = math.inf, c0=0.0, dt: float | None = None, w=None):
        """The mean-field of the rule: expected weight change under independent Poisson firing.

        Setting: pre and post fire as independent Poisson processes at ``r_pre``, ``r_post``
        (Hz) during ``[0, duration]``, then are silent; the traces start empty, the eligibility
        at ``c0``; one dopamine release ``dopamine`` arrives at ``t_reward`` (s, before or
        after the end of firing); the weight is read at ``t_reward + horizon``.

        Derivation. A post spike adds the pre trace to c, a pre spike adds the post trace.
        With independent processes the expected addition per second is the rate of one times
        the mean trace of the other,
        :math:`E[a_{pre}(t)] = A_+ r_{pre} \\tau_+ (1 - e^{-t/\\tau_+})` and
        :math:`E[a_{post}(t)] = -A_- r_{post} \\tau_- (1 - e^{-t/\\tau_-})`, so

        .. math:: \\frac{dE[c]}{dt} = -\\frac{E[c]}{\\tau_c} + r_{pre} r_{post}
                  \\left[A_+\\tau_+(1 - e^{-t/\\tau_+}) - A_-\\tau_-(1 - e^{-t/\\tau_-})\\right]

        (steady state :math:`\\kappa = r_{pre} r_{post}(A_+\\tau_+ - A_-\\tau_-)`, the
        integral of the STDP window times the rates), integrated in closed form; after the
        firing, E[c] decays with tau_c. Dopamine is deterministic,
        :math:`d(t) = D e^{-(t - t_r)/\\tau_d}`, and :math:`\\dot w = \\eta c d` is linear in
        c, so

        .. math:: E[\\Delta w] = \\eta D \\int_{t_r}^{t_r + h} E[c(t)]\\,
                  e^{-(t - t_r)/\\tau_d}\\, dt

        exactly, also in closed form (exponential segments). On a clock of step ``dt`` the
        window widths become `window_taus` (the discrete trace sums). Valid while c stays
        inside ``[-c_max, c_max]`` and w inside ``[0, w_max]`` (the clips are not linear).
        The rate form of the rule is this expectation: ``outer(r_post, r_pre) * K`` with the
        factor ``K = expected_dw(1, 1, ...)``. tests/test_rstdp.py compares it with brian2
        spikes.

        Parameters
        ----------
        r_pre, r_post : float or array, Hz >= 0 (broadcast together)
        duration, t_reward : float, s >= 0
        dopamine : float
        horizon : float, s > 0
        c0 : float or array
        dt : float, s, optional
        w : float or array, optional
            The weight (with ``bound="soft"``, needed: the amplitudes become
            :math:`A_+(1 - w/w_{max})` and :math:`A_- w / w_{max}`, the weight taken as constant
            over the window; E[dw] is linear in the amplitudes); with ``pre_depression``
            :math:`\\beta`, also needed: the presynaptic term adds
            :math:`-\\eta D \\beta (w/w_{max}) r_{pre} \\int e^{-(t - t_r)/\\tau_d}\\,
            \\tau_c (1 - e^{-t/\\tau_c})` (its E[c], decaying with tau_c after the firing).

        Returns
        -------
        float or ndarray
        """
        needs_w = self.bound == "soft" or self.pre_depression > 0
        if needs_w and w is None:
            raise ParameterError("RewardModulatedSTDP.expected_dw.w", None,
                                 "the weight, with bound='soft' or pre_depression > 0")
        if self.bound == "soft":
            from dataclasses import replace

            x = np.asarray(w, dtype=float) / self.w_max
            kw = dict(duration=duration, t_reward=t_reward, dopamine=dopamine, horizon=horizon, dt=dt, w=w)
            pot = replace(self, bound="hard", a_minus=0.0, pre_depression=0.0).expected_dw(r_pre, r_post, **kw)
            dep = replace(self, bound="hard", a_plus=0.0, pre_depression=0.0).expected_dw(r_pre, r_post, **kw)
            rest = replace(self, bound="hard", a_plus=0.0, a_minus=0.0).expected_dw(r_pre, 0.0, c0=c0, **kw)
            out = pot * (1 - x) + dep * x + rest
            return out if np.ndim(out) else float(out)
        rho = _rates(r_pre, r_post)
        T = check_positive("RewardModulatedSTDP.duration", duration, allow_zero=True)
        tr = check_positive("RewardModulatedSTDP.t_reward", t_reward, allow_zero=True)
        h = _horizon("RewardModulatedSTDP.horizon", horizon)
        D = _scalar("RewardModulatedSTDP.dopamine", dopamine)
        unit = self._unit_dw(*self._c_terms(dt), T, tr, h)
        from_c0 = self.distal_dw(1.0, tr, 1.0, h)
        out = self.learning_rate * D * rho * unit + D * np.asarray(c0, dtype=float) * from_c0
        if self.pre_depression > 0:
            # the presynaptic term: dE[c]/dt = -E[c]/tau_c - beta (w/w_max) r_pre while firing,
            # E[c] = -beta (w/w_max) r_pre tau_c (1 - e^{-t/tau_c}); w constant over the window
            lc = 1 / self.tau_c
            pre_unit = self._unit_dw(np.array([0.0, lc]), np.array([-self.tau_c, self.tau_c]), T, tr, h)
            x = np.asarray(w, dtype=float) / self.w_max
            r = _rates(r_pre, 1.0)
            out = out + self.learning_rate * D * self.pre_depression * x * r * pre_unit
        return out if np.ndim(out) else float(out)

    def _unit_dw(self, mus, alphas, T: float, tr: float, h: float) -> float:
        """:math:`\\int_{t_r}^{t_r+h} c(t) e^{-(t - t_r)/\\tau_d} dt` for
        :math:`c(t) = \\sum_k \\alpha_k e^{-\\mu_k t}` on [0, T], decaying with tau_c after T."""
        ld, t_end = 1 / self.tau_d, tr + h
        unit = 0.0
        if tr < T:   # dopamine during the firing: integrate each exponential of E[c] over [tr, min(T, t_end)]
            b = min(T, t_end)
            rate = mus + ld
            unit += float(np.sum(alphas * np.exp(-mus * tr) * -np.expm1(-rate * (b - tr)) / rate))
        s0 = max(T, tr)
        if t_end > s0:   # after the firing: c decays from E[c(s0)], d from D e^{-(s0 - tr)/tau_d}
            c_s0 = float(np.sum(alphas * np.exp(-mus * T))) * math.exp(-(s0 - T) / self.tau_c)
            unit += c_s0 * math.exp(-(s0 - tr) * ld) * self.tau_cd * -math.expm1(-(t_end - s0) / self.tau_cd)
        return unit

    def reward_window(self, m, pre_activity, pattern, dopamine: float, realisation=None, *,
                      duration: float = REWARD_WINDOW_S, after: float = AFTER_REWARD_S,
                      delay: float | None = None, pre_threshold: float = 0.0) -> float:
        """One reward of R-STDP learning on the map ``m`` (a `PopulationMap`): the input
        ``pre_activity`` and a teaching population over the output (``pattern``, e.g. the
        posture or the executed component) fire for ``duration`` s, the VTA releasing
        ``dopamine`` at the window's start; then ``after`` s of silence.

        In ``realisation``'s spiking network when it has plastic synapses
        (`SpikingMap.reward_window`), else this rule's mean field on the weights (the rate
        twin): :math:`\\Delta W = E[\\Delta w](r_{max} p_j, r_{max} a_i)` (`expected_dw`),
        clipped to ``[0, w_max]``. Both write ``m.weights``; returns :math:`\\sum |\\Delta W|`.

        ``delay`` (s, None: the release at the window's start): a distal reward, released
        ``delay`` s after the window's end, crediting only the window's eligibility.
        ``pre_threshold``: the map's learn threshold, the inputs silenced below it with
        ``pre_gate`` (in both realisations).
        """
        if self.pre_gate and pre_threshold > 0:
            a = np.asarray(pre_activity, dtype=float)
            pre_activity = np.where(a > pre_threshold, a, 0.0)
        if getattr(realisation, "plasticity", None) is not None:
            return realisation.reward_window(pre_activity, pattern, dopamine, duration=duration, after=after,
                                             delay=delay)
        a = m.check_pre_activity(pre_activity)
        r = m.spiking.max_rate
        W = m.weights
        t_r = 0.0 if delay is None else duration + check_positive("RewardModulatedSTDP.reward_window.delay", delay,
                                                                   allow_zero=True)
        dW = self.expected_dw(r * a[None, :], r * np.asarray(pattern, dtype=float)[:, None], duration=duration,
                              t_reward=t_r, dopamine=dopamine, horizon=duration + after if delay is None else after,
                              w=W)
        new = np.clip(W + dW, 0.0, self.w_max)
        change = float(np.abs(new - W).sum())
        W[...] = new
        return change


# The R-STDP of every plastic map (F2/F4, the F5 stages, the causative map): a potentiating
# window (A- 0.5: co-activity under dopamine strengthens, as the outstar's association), c_max
# 100, eta 0.075 /s, hard bounds (`ReachMapParams` says why), and encoding apart from recall:
# in a reward window only the teacher fires the map (teacher_forcing), and reading a plan
# makes no eligibility (recall_eligibility). Dev seeds 0-1 in spikes: stage 1 50 / 57 of 60
# tests (outstar 56 / 57), stage 2 91.7 / 98.3 % (mean-field twin 95.0 / 88.3 %);
# docs/notes/2026-12-18-stage-1-in-spikes.md.
TEACHING_RULE = RewardModulatedSTDP(a_minus=0.5, c_max=100.0, learning_rate=0.075, teacher_forcing=True,
                                    recall_eligibility=False)
