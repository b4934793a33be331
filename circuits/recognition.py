"""The action-recognition pathway STS -> PF -> F5 (mirror) and the attention gate
(thesis §5.1.2-5.1.3, §2.2; the deictic routine of ch. 6).

The thesis used an "oracle" for event recognition (§5.1.3): the world's event detectors say
that an event of some kind happened, and the camera says where it was seen (the percept's
centroid of the object it happened to, retinal coordinates). Here the oracle drives a small
pathway whose activity has a latency and a time course, so that a reward (and the neural
predictions of §7.4) come with an onset in time, not only as a flag:

* **STS** — retinotopic: pools tuned to the event kind (touch, grasp, squash, bend) in
  columns tuned to where on the retina it was seen. Only the columns where something
  happened are simulated: the ``n_sites`` *sites* of an observation, each one the column of
  the first event seen at that place (events within ``site_radius`` of it fall in it). An
  event of amplitude A at time t_e drives its (kind, site) pool at

  .. math:: r_{STS}(t) = b + (r_{max} - b)\\,\\min\\big(1, \\textstyle\\sum_e A_e\\,k(t - t_e - \\ell)\\big),
            \\qquad k(s) = \\frac{e^{-s/\\tau_d} - e^{-s/\\tau_r}}{\\max_s(\\cdot)}\\ (s > 0)

  (latency :math:`\\ell`, rise :math:`\\tau_r`, decay :math:`\\tau_d`). The amplitude grows with
  how complete the event was (`amplitude`). STS is pre-attentive: it responds everywhere.
* **PF** — one pool per STS pool (kind, site); attention is a spatial gain field on the
  STS -> PF drive (the parietal spotlight, §5.1.2): at a site seen at retinal location c,
  with the agent attending to its own percept of the object at :math:`u_{att}`,

  .. math:: g(c) = g_u + (1 - g_u)\\,\\exp\\big(-|c - u_{att}|^2 / 2\\sigma_{att}^2\\big)

  (:math:`g_u` = ``unattended_gain``; 0: the gate is on, an event away from the attended
  place leaves PF below threshold). No object name enters: a distractor of the same kind
  elsewhere is ignored because it is elsewhere.
* **F5m** — mirror pools, one per kind: the recognised action, wherever it happened.

Rate realisation (numpy): each pool is a mean-field LIF population — the membrane low-passes
its drive, :math:`\\tau_m \\dot\\mu = -\\mu + \\tau_m J \\sum r_{in}`, and fires at
:math:`\\phi(\\mu) = [t_{ref} + \\tau_m \\ln(\\mu / (\\mu - 1))]^{-1}` for :math:`\\mu > 1`.
Spiking realisation (brian2): STS spikes are Poisson (generated in numpy from the same rate,
seeded) in a ``SpikeGeneratorGroup``; PF and F5m are LIF groups with the same constants. The
network (`neurocausal.backends.networks.SpikingPathway`) is built by the process's `Simulator`
once per structure and constants, and reused by every `ActionRecognition` with them.

A *report* is an event recognised in PF: its pool rate crosses ``threshold`` x the pathway's
response to a full attended event. Its ``strength`` (in [0, 1]) is the pool's peak over that
reference; `AttentionGate` turns PF's reports into the recognition reward that VTA compares
with the mPFC expectation (`neurocausal.reward.RewardPredictionError`), from PF activity
alone.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from neurocausal.errors import ParameterError, check_int, check_positive, check_range
from neurocausal.seeding import SeedTree

from .recognition_reports import RECOGNISED_KINDS, AttentionGate, Recognition  # noqa: F401 (AttentionGate: re-export)

__all__ = ["RECOGNISED_KINDS", "RecognitionParams", "ActionRecognition", "Recognition", "AttentionGate",
           "BACKENDS", "AREAS"]

BACKENDS = ("rate", "spiking")
AREAS = ("STS", "PF", "F5m")
_CODEGEN = ("cython", "numpy")


@dataclass(frozen=True)
class RecognitionParams:
    """Parameters of the recognition pathway (thesis §5.1.2-5.1.3, §2.2.1; time constants
    from the visual latencies of STS, about 100 ms, Perrett et al. 1989).

    n_sts, n_pf, n_f5m : int
        Neurons per pool (STS and PF: one pool per (kind, site); F5m: one per kind).
    n_sites : int
        Retinotopic columns simulated per observation: the places where events were seen
        (a place beyond the last one joins its nearest site).
    site_radius : float, retinal units
        Events seen within this distance of a site's place fall in its column (an object
        that moves or deforms a little stays in one column).
    latency : float, s
        From the physical event to the start of the STS response.
    tau_rise, tau_decay : float, s
        Rise and decay of the STS event kernel (tau_decay > tau_rise).
    sts_max_rate, sts_baseline : float, Hz
        STS pool rate at full response and at rest.
    tau_m, refractory : float, s
        LIF membrane time constant and refractory period of PF and F5m.
    j_sts_pf, j_pf_f5m : float
        Jump of the membrane (threshold 1) per input spike; every PF neuron receives from
        every STS neuron of its pool, every F5m neuron from every PF neuron of its kind.
        Defaults put the peak drive of a full attended event at about 3 thresholds.
    p_connect : float in (0, 1]
        Spiking: each of those synapses exists with this probability (a fixed random
        structure, the same in every process), its jump scaled by 1 / p_connect so that the
        mean drive is the rate twin's. Without it every neuron of a pool sees the same
        spikes and the pool fires in lockstep.
    unattended_gain : float in [0, 1]
        Attention gain on the STS -> PF drive far from the attended place (0 = the gate is
        on: only the spotlight reaches PF).
    attention_width : float, retinal units
        Width (sigma) of the Gaussian spotlight around the attended object's percept; a
        site within about one width of it is the attended one (``report["attended"]``).
    effect_floor : float in [0, 1]
        STS amplitude of a squash or bend that just crossed its threshold (extent 0); a
        complete one (extent 1) drives at 1 (see `amplitude`).
    grasp_floor : float in [0, 1]
        STS amplitude of a grasp (the fingers closed on the object); the lift that shows it
        stable (the object rose with the hand) drives the same pool at 1.
    threshold : float in (0, 1)
        A PF pool whose rate crosses this fraction of the reference peak reports its event.
    merge_window : float, s
        Events of one kind on one object closer than this are one report (the world emits a
        touch per hand part).
    touch_floor : float in [0, 1]
        STS amplitude of a hand touch of score 0 (see `amplitude`).
    dt : float, s
        Integration step of both realisations.
    bin : float, s
        Width of the bins of `Recognition.rates`.
    smooth : float, s
        Width of the centred boxcar that smooths the spiking pool rates before onsets and
        strengths are read.
    """

    n_sts: int = 10
    n_pf: int = 10
    n_f5m: int = 10
    latency: float = 0.08
    tau_rise: float = 0.02
    tau_decay: float = 0.15
    sts_max_rate: float = 120.0
    sts_baseline: float = 0.0
    tau_m: float = 0.02
    refractory: float = 0.002
    j_sts_pf: float = 0.125
    j_pf_f5m: float = 0.15
    p_connect: float = 0.5
    unattended_gain: float = 0.0
    attention_width: float = 0.1
    n_sites: int = 4
    site_radius: float = 0.08
    effect_floor: float = 0.6
    grasp_floor: float = 0.5
    threshold: float = 0.3
    merge_window: float = 0.5
    touch_floor: float = 0.5
    dt: float = 0.001
    bin: float = 0.01
    smooth: float = 0.03

    def __post_init__(self):
        for name in ("n_sts", "n_pf", "n_f5m"):
            check_int(f"RecognitionParams.{name}", getattr(self, name), low=1, high=10000)
        check_int("RecognitionParams.n_sites", self.n_sites, low=1, high=64)
        check_range("RecognitionParams.attention_width", self.attention_width, 1e-3, 2.0)
        check_range("RecognitionParams.site_radius", self.site_radius, 1e-3, 2.0)
        check_range("RecognitionParams.effect_floor", self.effect_floor, 0.0, 1.0)
        check_range("RecognitionParams.grasp_floor", self.grasp_floor, 0.0, 1.0)
        for name in ("latency", "merge_window"):
            check_positive(f"RecognitionParams.{name}", getattr(self, name), allow_zero=True)
        for name in ("tau_rise", "tau_decay", "sts_max_rate", "tau_m", "j_sts_pf", "j_pf_f5m", "dt", "bin",
                     "smooth"):
            check_positive(f"RecognitionParams.{name}", getattr(self, name))
        check_positive("RecognitionParams.refractory", self.refractory, allow_zero=True)
        if self.tau_decay <= self.tau_rise:
            raise ParameterError("RecognitionParams.tau_decay", self.tau_decay, f"> tau_rise ({self.tau_rise})")
        check_range("RecognitionParams.sts_baseline", self.sts_baseline, 0.0, self.sts_max_rate)
        check_range("RecognitionParams.unattended_gain", self.unattended_gain, 0.0, 1.0)
        check_range("RecognitionParams.touch_floor", self.touch_floor, 0.0, 1.0)
        check_range("RecognitionParams.p_connect", self.p_connect, 1e-3, 1.0)
        check_range("RecognitionParams.threshold", self.threshold, 1e-6, 1.0 - 1e-6)
        if self.dt > 0.002:
            raise ParameterError("RecognitionParams.dt", self.dt, "<= 0.002 s (LIF integration)")
        if self.bin < self.dt:
            raise ParameterError("RecognitionParams.bin", self.bin, f">= dt ({self.dt})")
        if self.sts_max_rate * self.dt > 1.0:
            raise ParameterError("RecognitionParams.sts_max_rate", self.sts_max_rate, f"<= 1/dt ({1 / self.dt:g} Hz)")

    def kernel(self, s) -> np.ndarray:
        """The STS event kernel k(s), s in seconds after the latency; peak 1, 0 for s <= 0."""
        s = np.asarray(s, dtype=float)
        tr, td = self.tau_rise, self.tau_decay
        s_peak = tr * td / (td - tr) * np.log(td / tr)
        norm = np.exp(-s_peak / td) - np.exp(-s_peak / tr)
        with np.errstate(over="ignore"):
            k = (np.exp(-s / td) - np.exp(-s / tr)) / norm
        return np.where(s > 0, k, 0.0)

    def phi(self, mu) -> np.ndarray:
        """LIF rate (Hz) for a mean drive ``mu`` in thresholds (noise-free mean field)."""
        mu = np.asarray(mu, dtype=float)
        out = np.zeros_like(mu)
        on = mu > 1.0
        out[on] = 1.0 / (self.refractory + self.tau_m * np.log(mu[on] / (mu[on] - 1.0)))
        return out


def _event_dict(e) -> dict:
    if isinstance(e, dict):
        d = dict(e)
    else:
        d = {k: getattr(e, k, None) for k in ("time", "object", "kind", "part", "value", "q", "extent", "retina")}
    for key in ("time", "kind"):
        if d.get(key) is None:
            raise ParameterError(f"ActionRecognition.observe.events[{key}]", e, f"an Event or a dict with '{key}'")
    d["time"] = float(d["time"])
    if not np.isfinite(d["time"]):
        raise ParameterError("ActionRecognition.observe.events[time]", d["time"], "a finite number")
    d["value"] = float(d.get("value") or 0.0)
    return d


def _retina(e: dict) -> np.ndarray:
    """Where STS saw the event (retinal (u, v)): the camera's, carried by the report."""
    r = e.get("retina")
    try:
        u = np.asarray(r, dtype=float).reshape(2)
    except (TypeError, ValueError):
        u = None
    if u is None or np.isinf(u).any():
        raise ParameterError("ActionRecognition.observe.events[retina]", r,
                             "a (u, v): where the camera saw the event (worlds.Event.retina; NaN: out of view)")
    return u


def _attended_place(attend_at, t=None):
    """The place attended at time ``t`` (s): ``attend_at`` itself, or on a path of (t, u, v)
    rows the latest finite one at or before ``t`` (else the first finite one); None if none."""
    if attend_at is None:
        return None
    a = np.asarray(attend_at, dtype=float)
    if a.ndim == 1:
        return a
    a = a[np.all(np.isfinite(a), axis=1)]
    if not len(a):
        return None
    before = a[a[:, 0] <= t] if t is not None else a[:0]
    return (before[-1] if len(before) else a[0])[1:]


def amplitude(event: dict, params: "RecognitionParams | float" = 0.5) -> float:
    """How strongly an event drives its STS pool, in [0, 1]: more for a more complete event.

    A touch by the hand: ``touch_floor + (1 - touch_floor) * touch score`` (any visible hand
    contact is a touch, a fuller one is a stronger one); a touch by an arm link (part "arm")
    is not a touch by the hand: 0. A squash or a bend: ``effect_floor + (1 - effect_floor) *
    extent``, the extent its detector reports (0 just past the threshold, 1 complete: the
    plates met, the rod turned twice its bend angle; an event without one counts as complete). A grasp
    (both fingers on the object): ``grasp_floor``; a stable lift of it ("lift", value 1,
    seen as the grasp pool's) 1, an unstable one 0. ``params`` may be a bare touch floor
    (the other floors then default).
    """
    if isinstance(params, RecognitionParams):
        touch_floor, effect_floor, grasp_floor = params.touch_floor, params.effect_floor, params.grasp_floor
    else:
        touch_floor, effect_floor, grasp_floor = float(params), 0.6, 0.5
    kind = event["kind"]
    if kind == "touch":
        if event.get("part") == "arm":
            return 0.0
        return float(touch_floor + (1.0 - touch_floor) * np.clip(event["value"], 0.0, 1.0))
    if kind == "grasp":
        return float(grasp_floor)
    if kind == "lift":
        return 1.0 if event["value"] > 0 else 0.0
    x = event.get("extent")
    x = 1.0 if x is None else float(np.clip(x, 0.0, 1.0))
    return float(effect_floor + (1.0 - effect_floor) * x)


class ActionRecognition:
    """The STS -> PF -> F5m pathway (thesis §5.1.2-5.1.3, §2.2).

    Parameters
    ----------
    object_names : sequence of str
        The scene's objects (kept with a learner's state; the pools do not depend on them:
        they are per (kind, site), `RecognitionParams.n_sites`).
    params : RecognitionParams
    backend : {"rate", "spiking"}
    seeds : SeedTree
        Spiking: the STS Poisson spikes of the k-th observation come from
        ``seeds.child("recognition").rng(f"sts{k}")``.
    codegen : {"cython", "numpy"}
        brian2 target of the spiking realisation.

    Examples
    --------
    >>> rec = ActionRecognition(("tube", "squashable", "lever"), backend="rate")
    >>> ev = {"time": 0.5, "object": "squashable", "kind": "squash", "value": 0.01, "extent": 1.0,
    ...       "retina": (0.2, 0.1)}
    >>> r = rec.observe([ev], attend_at=(0.2, 0.1), t_end=1.5)
    >>> [(x["kind"], x["attended"], round(x["strength"], 2)) for x in r.recognised()]
    [('squash', True, 1.0)]
    """
    _state = ("seeds", "n_observations", "reference")   # persisted by neurocausal.agentfile

    area = "STS/PF/F5m"
    probeable = ("STS", "PF", "F5m")

    def __init__(self, object_names=("tube", "squashable", "lever"), params: RecognitionParams | None = None,
                 backend: str = "rate", seeds: SeedTree | None = None, codegen: str = "cython"):
        names = tuple(object_names) if not isinstance(object_names, str) else (object_names,)
        if not names or len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
            raise ParameterError("ActionRecognition.object_names", object_names, "distinct non-empty names")
        if params is not None and not isinstance(params, RecognitionParams):
            raise ParameterError("ActionRecognition.params", params, "a RecognitionParams")
        if backend not in BACKENDS:
            raise ParameterError("ActionRecognition.backend", backend, f"one of {BACKENDS}")
        if codegen not in _CODEGEN:
            raise ParameterError("ActionRecognition.codegen", codegen, f"one of {_CODEGEN}")
        if seeds is not None and not isinstance(seeds, SeedTree):
            raise ParameterError("ActionRecognition.seeds", seeds, "a SeedTree")
        self.object_names = names
        self.params = p = params or RecognitionParams()
        self.backend, self.codegen = backend, codegen
        self.seeds = (seeds or SeedTree(0)).child("recognition")
        self.n_observations = 0
        nk, ns = len(RECOGNISED_KINDS), p.n_sites
        self.n = {"STS": nk * ns * p.n_sts, "PF": nk * ns * p.n_pf, "F5m": nk * p.n_f5m}
        self.reference = self._reference_peak()
        self._net = None

    # -- the model, shared by both realisations -------------------------------------------
    def _reference_peak(self) -> float:
        """PF pool peak rate (Hz) for one full attended event (rate realisation)."""
        p = self.params
        s = np.arange(0.0, p.latency + 8 * p.tau_decay, p.dt)
        sts = p.sts_baseline + (p.sts_max_rate - p.sts_baseline) * p.kernel(s - p.latency)
        pf = self._lif(p.j_sts_pf * p.n_sts * sts[:, None])
        peak = float(pf.max())
        if peak <= 0:
            raise ParameterError("RecognitionParams.j_sts_pf", p.j_sts_pf,
                                 "large enough for a full event to make PF fire (peak drive > 1 threshold)")
        return peak

    def _lif(self, drive_hz: np.ndarray) -> np.ndarray:
        """Mean-field LIF: drive (T, n) in thresholds per second -> rate (T, n), Hz."""
        p = self.params
        a = p.dt / p.tau_m
        # Euler step of tau_m dmu/dt = tau_m drive - mu from mu = 0:
        # mu[i] = (1 - a) mu[i-1] + a tau_m drive[i], a first-order recursive filter run
        # by scipy over time (a Python loop over steps was a quarter of a stage-3 attempt)
        out = lfilter([a * p.tau_m], [1.0, -(1.0 - a)], np.asarray(drive_hz, dtype=float), axis=0)
        return p.phi(out)

    def spotlight(self, places, attend_at) -> np.ndarray:  # attend_at: one place (u, v)
        """The attention field's Gaussian at retinal ``places`` (M, 2) around ``attend_at``
        (in [0, 1]; 0 everywhere when nothing is attended: ``attend_at`` None or not seen)."""
        places = np.asarray(places, dtype=float).reshape(-1, 2)
        if attend_at is None or not np.all(np.isfinite(attend_at)):
            return np.zeros(len(places))
        d2 = ((places - np.asarray(attend_at, dtype=float)[None, :]) ** 2).sum(axis=1)
        return np.exp(-0.5 * d2 / self.params.attention_width ** 2)

    def gains(self, attend_at, gate: bool = True, places=None, times=None) -> np.ndarray:
        """Attention gain on the STS -> PF drive of each site seen at ``places`` (M, 2; one
        per site, default: no sites): ``g_u + (1 - g_u) spotlight``; 1 everywhere without
        the gate (the ablation). ``attend_at`` may be a path of the spotlight, (K, 3) rows
        (t, u, v): each site then has the gain of the place attended when its first event
        was seen (``times``, s), the latest row at or before it (else the first)."""
        places = np.zeros((0, 2)) if places is None else np.asarray(places, dtype=float).reshape(-1, 2)
        g = np.ones(self.params.n_sites)
        if gate:
            gu = self.params.unattended_gain
            for j, c in enumerate(places):
                g[j] = gu + (1.0 - gu) * self.spotlight(c, _attended_place(attend_at, None if times is None
                                                                           else times[j]))[0]
        return g

    def sites(self, events: list) -> tuple[np.ndarray, list]:
        """Assign each event (recognised kinds) to a retinotopic site: the column of the
        first event seen within ``site_radius`` of it, a new one while there are fewer than
        ``n_sites``, else the nearest. Returns the sites' places (M, 2) and each event's site."""
        p = self.params
        places, idx = [], []
        for e in events:
            u = _retina(e)
            if places:
                d = np.hypot(*(np.asarray(places) - u).T)
                j = int(np.argmin(d))
                if d[j] > p.site_radius and len(places) < p.n_sites:
                    places.append(u)
                    j = len(places) - 1
            else:
                places.append(u)
                j = 0
            idx.append(j)
        return np.asarray(places, dtype=float).reshape(-1, 2), idx

    def sts_rates(self, events: list, t_end: float) -> tuple[np.ndarray, list, np.ndarray]:
        """STS pool rates (steps, kinds, sites), Hz, at the integration step; the events used
        (recognised kinds before ``t_end``, time order, each with its ``site``; a lift is
        seen by the grasp pool: ``pool`` "grasp"); and the sites' retinal places."""
        p = self.params
        steps = int(round(t_end / p.dt))
        t = (np.arange(steps) + 0.5) * p.dt
        drive = np.zeros((steps, len(RECOGNISED_KINDS), p.n_sites))
        # an event out of the camera's view (retina NaN) is not seen
        used = [dict(e, pool="grasp" if e["kind"] == "lift" else e["kind"]) for e in
                sorted(events, key=lambda d: d["time"])
                if (e["kind"] in RECOGNISED_KINDS or e["kind"] == "lift") and e["time"] < t_end
                and not np.isnan(_retina(e)).any()]
        places, idx = self.sites(used)
        for e, j in zip(used, idx):
            e["site"] = j
            k = RECOGNISED_KINDS.index(e["pool"])
            drive[:, k, j] += amplitude(e, p) * p.kernel(t - e["time"] - p.latency)
        sts = p.sts_baseline + (p.sts_max_rate - p.sts_baseline) * np.minimum(drive, 1.0)
        return sts, used, places

    # -- observing -------------------------------------------------------------------------
    def observe(self, events, attended: str | None = None, t_end: float = 2.0, gate: bool = True,
                advance: bool = True, attend_at=None) -> Recognition:
        """Run the pathway on the events of one episode.

        Parameters
        ----------
        events : list of `worlds.Event` or dicts
            Keys time, kind, retina (where the camera saw it; part, value, extent, q,
            object optional). Kinds outside `RECOGNISED_KINDS` (but "lift", the grasp
            pool's) are ignored.
        attended : str or None
            The name of the object attended, for the record only (`Recognition.attended`,
            the phases); the pathway never reads it.
        t_end : float, s
            Duration observed, from episode time 0.
        gate : bool
            Attention gates PF (the spatial gain field, `gains`); False gives every site
            gain 1 (the ablation).
        advance : bool
            Count this observation (the next one draws new STS spikes). False: a look during
            the episode (a causative movement watching for its effect): it draws the spikes
            of the episode's own observation to come, so that its STS input up to ``t_end``
            is that observation's, and leaves the seeds of the observations that follow as
            they were.
        attend_at : (u, v), (K, 3) array or None
            Where the agent attends: its own percept of the object (retinal centroid, the
            visual routine's, `neurocausal.senses.Senses.percept`), or the path of that
            percept as the agent followed the object, rows (t, u, v). None or NaN: nothing.
        """
        t_end = check_positive("ActionRecognition.observe.t_end", t_end)
        if t_end > 600:
            raise ParameterError("ActionRecognition.observe.t_end", t_end, "<= 600 s")
        if attended is not None and not isinstance(attended, str):
            raise ParameterError("ActionRecognition.observe.attended", attended, "None or an object's name")
        if attend_at is not None:
            a = np.asarray(attend_at, dtype=float) if np.size(attend_at) else np.zeros((0, 3))
            if not (a.shape == (2,) or (a.ndim == 2 and a.shape[1] == 3)) or np.isinf(a).any():
                raise ParameterError("ActionRecognition.observe.attend_at", attend_at,
                                     "None, a retinal (u, v), or a path of (t, u, v) rows")
            attend_at = a
        if events is None:
            events = []
        evs = [_event_dict(e) for e in events]
        p = self.params
        sts, used, places = self.sts_rates(evs, t_end)
        first = [min(e["time"] for e in used if e["site"] == j) for j in range(len(places))]
        g = self.gains(attend_at, bool(gate), places, first)
        if self.backend == "rate":
            pools, spikes = self._run_rate(sts, g), {}
        else:
            pools, spikes = self._run_spiking(sts, g)
        self.n_observations += bool(advance)
        att = [_attended_place(attend_at, t) for t in first]
        reports = self._reports(pools, used, places, g, att, t_end)
        # bin per-neuron rates
        nb = max(1, int(round(p.bin / p.dt)))
        steps = sts.shape[0]
        nbins = steps // nb
        t = (np.arange(nbins) + 0.5) * nb * p.dt
        sizes = {"STS": p.n_sts, "PF": p.n_pf, "F5m": p.n_f5m}
        rates, pool_rates = {}, {}
        for area in AREAS:
            x = pools[area][: nbins * nb].reshape(nbins, nb, -1).mean(axis=1)
            pool_rates[area] = x
            if self.backend == "spiking" and area in spikes:
                i, ts = spikes[area]
                b = np.minimum((ts / (nb * p.dt)).astype(int), nbins - 1)
                counts = np.zeros((nbins, self.n[area]))
                np.add.at(counts, (b, i), 1.0)
                rates[area] = counts / (nb * p.dt)
            else:
                rates[area] = np.repeat(x, sizes[area], axis=1)
        return Recognition(t=t, rates=rates, spikes=spikes, reports=reports, labels=self._labels(used),
                           attended=attended, gate=bool(gate), backend=self.backend, t_end=t_end,
                           events=used, pool_rates=pool_rates, sites=places.tolist(),
                           gains=g[: len(places)].tolist(),
                           attend_at=None if attend_at is None else attend_at.tolist())

    def _labels(self, used: list) -> dict:
        """Per neuron (kind, site name): a site is named, for plots and records only, after
        the world's label of the first event seen there ("site<j>" for an unused one)."""
        p = self.params
        names = [f"site{j}" for j in range(p.n_sites)]
        for e in reversed(used):
            if e.get("object"):
                names[e["site"]] = str(e["object"])
        return {"STS": [(k, names[j]) for k in RECOGNISED_KINDS for j in range(p.n_sites) for _ in range(p.n_sts)],
                "PF": [(k, names[j]) for k in RECOGNISED_KINDS for j in range(p.n_sites) for _ in range(p.n_pf)],
                "F5m": [(k, None) for k in RECOGNISED_KINDS for _ in range(p.n_f5m)]}

    def _run_rate(self, sts: np.ndarray, g: np.ndarray) -> dict:
        p = self.params
        steps, nk, ns = sts.shape
        pf = self._lif((p.j_sts_pf * p.n_sts * sts * g[None, None, :]).reshape(steps, nk * ns))
        f5 = self._lif(p.j_pf_f5m * p.n_pf * pf.reshape(steps, nk, ns).sum(axis=2))
        return {"STS": sts.reshape(steps, nk * ns), "PF": pf, "F5m": f5}

    def _reports(self, pools: dict, used: list, places, g, attend_at, t_end: float) -> list:
        p = self.params
        pf, f5 = pools["PF"], pools["F5m"]
        if self.backend == "spiking":
            w = max(1, int(round(p.smooth / p.dt)))
            box = np.ones(w) / w
            pf = np.apply_along_axis(lambda x: np.convolve(x, box, mode="same"), 0, pf)
            f5 = np.apply_along_axis(lambda x: np.convolve(x, box, mode="same"), 0, f5)
        thr = p.threshold * self.reference
        f5_ref = float(p.phi(p.tau_m * p.j_pf_f5m * p.n_pf * self.reference))
        steps = pf.shape[0]
        ns = p.n_sites
        # the attended site(s): in the spotlight (of the place attended when each was seen)
        near = [bool(self.spotlight(c, a)[0] >= 0.5) for c, a in zip(places, attend_at)]
        reports = []
        clusters = {}
        for e in used:
            cl = clusters.setdefault((e["pool"], e["site"]), [])
            # a lift completes the grasp seen at its place; other events of one kind at one
            # place closer than merge_window are one report (a touch per hand part)
            if cl and (e["kind"] == "lift" or e["time"] - cl[-1][-1]["time"] <= p.merge_window):
                cl[-1].append(e)
            else:
                cl.append([e])
        tail = p.latency + 6 * p.tau_decay
        for (kind, site), groups in clusters.items():
            k = RECOGNISED_KINDS.index(kind)
            x, y = pf[:, k * ns + site], f5[:, k]
            for g_i, grp in enumerate(groups):
                # a report's window ends where the next one of its pool begins
                nxt = groups[g_i + 1][0]["time"] if g_i + 1 < len(groups) else np.inf
                t0, t1 = grp[0]["time"], min(grp[-1]["time"] + tail, nxt, t_end)
                i0, i1 = int(t0 / p.dt), min(int(np.ceil(t1 / p.dt)), steps)
                if i1 <= i0:
                    continue
                seg = x[i0:i1]
                above = np.nonzero(seg >= thr)[0]
                if above.size == 0:
                    continue
                onset = (i0 + above[0] + 0.5) * p.dt
                end = (i0 + above[-1] + 0.5) * p.dt
                ya = np.nonzero(y[i0:i1] >= p.threshold * f5_ref)[0]
                # the event that made PF cross (a merged chain of touches can start weakly)
                cause = [e for e in grp if e["time"] + p.latency <= onset] or grp[:1]
                c = cause[-1]
                reports.append({
                    "kind": kind, "site": int(site), "retina": [float(v) for v in places[site]],
                    "gain": float(g[site]), "attended": bool(near[site]), "onset": float(onset), "end": float(end),
                    "strength": float(np.clip(seg.max() / self.reference, 0.0, 1.0)),
                    "event_time": float(c["time"]), "value": float(c["value"]),
                    "extent": None if c.get("extent") is None else float(c["extent"]),
                    "f5m_onset": float((i0 + ya[0] + 0.5) * p.dt) if ya.size else None,
                    # the world's label of what was seen there: for the records, never read
                    # by the gate or the reward
                    "object": c.get("object"),
                })
        return sorted(reports, key=lambda r: r["onset"])

    # -- spiking realisation ---------------------------------------------------------------
    def _run_spiking(self, sts: np.ndarray, g: np.ndarray) -> tuple[dict, dict]:
        # the network and its run live in `neurocausal.backends.networks.SpikingPathway`
        net = _pathway(self.n["STS"], sts.shape[1], sts.shape[2], self.params, self.codegen)
        return net.observe(sts, g, self.seeds.rng(f"sts{self.n_observations}"), self.params, self.n)

    def set_backend(self, backend: str, codegen: str | None = None) -> None:
        """Choose the realisation of the pathway (``codegen`` None: keep the current one); the
        observations made so far (and so the seeds of the next ones) carry over."""
        if backend not in BACKENDS:
            raise ParameterError("ActionRecognition.backend", backend, f"one of {BACKENDS}")
        if codegen is not None and codegen not in _CODEGEN:
            raise ParameterError("ActionRecognition.codegen", codegen, f"one of {_CODEGEN}")
        self.backend = backend
        self.codegen = codegen or self.codegen

    def info(self) -> dict:
        """What realisation made a result."""
        from neurocausal.versions import versions

        d = {"realisation": self.backend, "versions": versions(), "dt_s": self.params.dt}
        if self.backend == "spiking":
            d["codegen"] = self.codegen
        return d


# -- one brian2 network per structure, built once per process --------------------------------
def _pathway(n_sts: int, nk: int, no: int, p: RecognitionParams, codegen: str):
    """The process's spiking pathway of this structure and these constants
    (`neurocausal.backends.networks.SpikingPathway`, owned by the `Simulator`)."""
    from neurocausal.backends.simulator import simulator

    # Everything the kept code objects depend on is in the key (namespace constants included).
    key = (n_sts, nk, no, p.n_sts, p.n_pf, p.n_f5m, p.p_connect, p.dt, p.tau_m, p.refractory, p.j_sts_pf,
           p.j_pf_f5m, codegen)
    return simulator().network("recognition", key, nk, no, p, codegen)
