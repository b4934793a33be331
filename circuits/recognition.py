"""The action-recognition pathway STS -> PF -> F5 (mirror) and the attention gate
(thesis §5.1.2-5.1.3, §2.2; the deictic routine of ch. 6).

The thesis used an "oracle" for event recognition (§5.1.3): the world's event detectors say
that an event of some kind happened to some object. Here the oracle drives a small pathway
whose activity has a latency and a time course, so that a reward (and the neural predictions
of §7.4) come with an onset in time, not only as a flag:

* **STS** — pools tuned to the event kind (touch, grasp, squash, bend) and bound to the object
  by its location (one pool per (kind, object)). An event of amplitude A at time t_e drives
  its pool at

  .. math:: r_{STS}(t) = b + (r_{max} - b)\\,\\min\\big(1, \\textstyle\\sum_e A_e\\,k(t - t_e - \\ell)\\big),
            \\qquad k(s) = \\frac{e^{-s/\\tau_d} - e^{-s/\\tau_r}}{\\max_s(\\cdot)}\\ (s > 0)

  (latency :math:`\\ell`, rise :math:`\\tau_r`, decay :math:`\\tau_d`). STS is pre-attentive:
  it responds to every object.
* **PF** — binds the event to the attended object. Attention is a gain on the STS -> PF
  drive: 1 on the attended object, ``unattended_gain`` on the others (0: the gate is on, an
  unattended event leaves PF silent). LIF pools, one per (kind, object).
* **F5m** — mirror pools, one per kind: the recognised action, whichever object it happened to.

Rate realisation (numpy): each pool is a mean-field LIF population — the membrane low-passes
its drive, :math:`\\tau_m \\dot\\mu = -\\mu + \\tau_m J \\sum r_{in}`, and fires at
:math:`\\phi(\\mu) = [t_{ref} + \\tau_m \\ln(\\mu / (\\mu - 1))]^{-1}` for :math:`\\mu > 1`.
Spiking realisation (brian2): STS spikes are Poisson (generated in numpy from the same rate,
seeded) in a ``SpikeGeneratorGroup``; PF and F5m are LIF groups with the same constants. The
network (`neurocausal.backends.networks.SpikingPathway`) is built by the process's `Simulator`
once per structure and constants, and reused by every `ActionRecognition` with them.

A *report* is an event recognised in PF: its pool rate crosses ``threshold`` x the pathway's
response to a full attended event. Its ``strength`` (in [0, 1]) is the pool's peak over that
reference; `AttentionGate` turns reports into the recognition reward that VTA compares with
the mPFC expectation (`neurocausal.reward.RewardPredictionError`).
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
        Neurons per pool (STS and PF: one pool per (kind, object); F5m: one per kind).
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
        Attention gain on the STS -> PF drive of objects not attended (0 = the gate is on).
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
    threshold: float = 0.3
    merge_window: float = 0.5
    touch_floor: float = 0.5
    dt: float = 0.001
    bin: float = 0.01
    smooth: float = 0.03

    def __post_init__(self):
        for name in ("n_sts", "n_pf", "n_f5m"):
            check_int(f"RecognitionParams.{name}", getattr(self, name), low=1, high=10000)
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
        d = {k: getattr(e, k, None) for k in ("time", "object", "kind", "part", "value", "q")}
    for key in ("time", "object", "kind"):
        if d.get(key) is None:
            raise ParameterError(f"ActionRecognition.observe.events[{key}]", e, f"an Event or a dict with '{key}'")
    d["time"] = float(d["time"])
    if not np.isfinite(d["time"]):
        raise ParameterError("ActionRecognition.observe.events[time]", d["time"], "a finite number")
    d["value"] = float(d.get("value") or 0.0)
    return d


def amplitude(event: dict, touch_floor: float = 0.5) -> float:
    """How strongly an event drives its STS pool, in [0, 1].

    A touch by the hand: ``touch_floor + (1 - touch_floor) * touch score`` (any visible hand
    contact is a touch, a fuller one is a stronger one); a touch by an arm link (part "arm")
    is not a touch by the hand: 0. Grasp (both fingers on the object), squash and bend: 1
    (their value is a touch score at the closing, a gap or a direction, not a strength: a
    grasp's touch score is often 0 when only the finger tips hold it).
    """
    if event["kind"] == "touch":
        if event.get("part") == "arm":
            return 0.0
        return float(touch_floor + (1.0 - touch_floor) * np.clip(event["value"], 0.0, 1.0))
    return 1.0


class ActionRecognition:
    """The STS -> PF -> F5m pathway (thesis §5.1.2-5.1.3, §2.2).

    Parameters
    ----------
    object_names : sequence of str
        The objects whose locations STS and PF pools are bound to.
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
    >>> r = rec.observe([{"time": 0.5, "object": "squashable", "kind": "squash", "value": 0.01}],
    ...                 attended="squashable", t_end=1.5)
    >>> [(x["kind"], x["object"]) for x in r.recognised()]
    [('squash', 'squashable')]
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
        nk, no = len(RECOGNISED_KINDS), len(names)
        self.n = {"STS": nk * no * p.n_sts, "PF": nk * no * p.n_pf, "F5m": nk * p.n_f5m}
        self.labels = {
            "STS": [(k, o) for k in RECOGNISED_KINDS for o in names for _ in range(p.n_sts)],
            "PF": [(k, o) for k in RECOGNISED_KINDS for o in names for _ in range(p.n_pf)],
            "F5m": [(k, None) for k in RECOGNISED_KINDS for _ in range(p.n_f5m)],
        }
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

    def gains(self, attended: str | None, gate: bool = True) -> np.ndarray:
        """Attention gain per object on the STS -> PF drive."""
        g = np.ones(len(self.object_names))
        if gate:
            g[:] = [1.0 if o == attended else self.params.unattended_gain for o in self.object_names]
        return g

    def sts_rates(self, events: list, t_end: float) -> tuple[np.ndarray, list]:
        """STS pool rates (steps, kinds, objects), Hz, at the integration step; and the events
        used (recognised kinds on known objects, before ``t_end``)."""
        p = self.params
        steps = int(round(t_end / p.dt))
        t = (np.arange(steps) + 0.5) * p.dt
        drive = np.zeros((steps, len(RECOGNISED_KINDS), len(self.object_names)))
        used = []
        for e in events:
            if e["kind"] not in RECOGNISED_KINDS or e["object"] not in self.object_names or e["time"] >= t_end:
                continue
            used.append(e)
            k, o = RECOGNISED_KINDS.index(e["kind"]), self.object_names.index(e["object"])
            drive[:, k, o] += amplitude(e, p.touch_floor) * p.kernel(t - e["time"] - p.latency)
        sts = p.sts_baseline + (p.sts_max_rate - p.sts_baseline) * np.minimum(drive, 1.0)
        return sts, used

    # -- observing -------------------------------------------------------------------------
    def observe(self, events, attended: str | None = None, t_end: float = 2.0, gate: bool = True,
                advance: bool = True) -> Recognition:
        """Run the pathway on the events of one episode.

        Parameters
        ----------
        events : list of `worlds.Event` or dicts
            Keys time, object, kind (part, value, q optional). Kinds outside
            `RECOGNISED_KINDS` and unknown objects are ignored.
        attended : str or None
            The object the agent attends to (None: nothing).
        t_end : float, s
            Duration observed, from episode time 0.
        gate : bool
            Attention gates PF (gain ``unattended_gain`` off the attended object); False
            gives every object gain 1 (the ablation).
        advance : bool
            Count this observation (the next one draws new STS spikes). False: a look during
            the episode (a causative movement watching for its effect): it draws the spikes
            of the episode's own observation to come, so that its STS input up to ``t_end``
            is that observation's, and leaves the seeds of the observations that follow as
            they were.
        """
        t_end = check_positive("ActionRecognition.observe.t_end", t_end)
        if t_end > 600:
            raise ParameterError("ActionRecognition.observe.t_end", t_end, "<= 600 s")
        if attended is not None and attended not in self.object_names:
            raise ParameterError("ActionRecognition.observe.attended", attended, f"None or one of {self.object_names}")
        if events is None:
            events = []
        evs = [_event_dict(e) for e in events]
        p = self.params
        sts, used = self.sts_rates(evs, t_end)
        g = self.gains(attended, bool(gate))
        if self.backend == "rate":
            pools, spikes = self._run_rate(sts, g), {}
        else:
            pools, spikes = self._run_spiking(sts, g)
        self.n_observations += bool(advance)
        reports = self._reports(pools, used, attended, t_end)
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
        return Recognition(t=t, rates=rates, spikes=spikes, reports=reports, labels=self.labels,
                           attended=attended, gate=bool(gate), backend=self.backend, t_end=t_end,
                           events=used, pool_rates=pool_rates)

    def _run_rate(self, sts: np.ndarray, g: np.ndarray) -> dict:
        p = self.params
        steps, nk, no = sts.shape
        pf = self._lif((p.j_sts_pf * p.n_sts * sts * g[None, None, :]).reshape(steps, nk * no))
        f5 = self._lif(p.j_pf_f5m * p.n_pf * pf.reshape(steps, nk, no).sum(axis=2))
        return {"STS": sts.reshape(steps, nk * no), "PF": pf, "F5m": f5}

    def _reports(self, pools: dict, used: list, attended, t_end: float) -> list:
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
        no = len(self.object_names)
        reports = []
        clusters = {}
        for e in sorted(used, key=lambda d: d["time"]):
            key = (e["kind"], e["object"])
            cl = clusters.setdefault(key, [])
            if cl and e["time"] - cl[-1][-1]["time"] <= p.merge_window:
                cl[-1].append(e)
            else:
                cl.append([e])
        tail = p.latency + 6 * p.tau_decay
        for (kind, obj), groups in clusters.items():
            k, o = RECOGNISED_KINDS.index(kind), self.object_names.index(obj)
            x, y = pf[:, k * no + o], f5[:, k]
            for grp in groups:
                t0, t1 = grp[0]["time"], min(grp[-1]["time"] + tail, t_end)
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
                reports.append({
                    "kind": kind, "object": obj, "onset": float(onset), "end": float(end),
                    "attended": obj == attended,
                    "strength": float(np.clip(seg.max() / self.reference, 0.0, 1.0)),
                    "event_time": float(cause[-1]["time"]), "value": float(cause[-1]["value"]),
                    "f5m_onset": float((i0 + ya[0] + 0.5) * p.dt) if ya.size else None,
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
