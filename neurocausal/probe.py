"""Probes: what each brain area did during one attempt, as an experimenter would record it
(thesis §7.4; DESIGN "Probes"; CONVENTIONS 9: plots read probe data only).

`probe_attempt` runs one attempt through the spiking realisation and returns a `Probe`:

- spike trains of the areas that have a spiking realisation: ``"V1"`` (the Poisson input of
  the reach map), ``"F2/F4"`` (its LIF output) and ``"F2/F4-inh"`` (the inhibitory pool of
  its winner-take-all);
- binned population rates (Hz per neuron) of those areas on a common time axis;
- rate-level signals of the areas without a spiking realisation yet, from the episode:
  ``"F1"`` (the setpoint, a step function from movement onset) and ``"VTA"`` (dopamine and
  expectation, steps at the touch);
- the episode's phases, and the LF nodes of `neurocausal.syntax.logical_form` when the
  attempt succeeded, all in episode time: the planning window lies before movement onset
  ``t = 0`` (``-window .. 0``), the movement after it;
- with a ``recognition`` pathway (`neurocausal.circuits.recognition.ActionRecognition`), the
  recognition areas ``"STS"``, ``"PF"`` and ``"F5m"`` observing the episode's events with
  attention on the target: their spikes (spiking pathway), population rates, per-pool rates
  (signals ``"PF.squash@squashable"``, ``"F5m.squash"``, ...), their reports and phases
  (``"recognise"``, ``"attention_gate"``), aligned with the rest (thesis §5.1.2, §7.4).

`probe_episode` does the same for an episode that has already run (a replay: a scripted
execution, an observed event): the recognition pathway observes its events, and the F2/F4
planning run can be passed in if it was recorded.

Export with `Probe.save_npz` / `Probe.load_npz`; draw with `plot_raster`, `plot_rates`,
`plot_snapshot` (fig 4.9 style) and `plot_wiring` (the wiring of `Brain.projections()`).
matplotlib is imported only by the plot helpers.
"""
from __future__ import annotations

import io as _io
import json
import pathlib
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, check_positive
from .io import atomic_savefig, atomic_write_bytes, json_default
from .versions import versions

__all__ = ["Probe", "probe_attempt", "probe_episode", "SPIKING_AREAS", "RATE_AREAS", "RECOGNITION_AREAS",
           "plot_raster", "plot_rates", "plot_recognition", "plot_snapshot", "plot_wiring"]

SPIKING_AREAS = ("V1", "F2/F4", "F2/F4-inh")   # area -> SpikingMap group: inp, out, inh
RATE_AREAS = {"F1": ("setpoint_shoulder", "setpoint_elbow"), "VTA": ("dopamine", "expectation")}
RECOGNITION_AREAS = ("STS", "PF", "F5m")      # the action-recognition pathway (circuits/recognition.py)
_GROUP = {"V1": "inp", "F2/F4": "out", "F2/F4-inh": "inh"}
FORMAT = "neurocausal.probe/1"


@dataclass
class Probe:
    """The recorded activity of one attempt.

    Attributes
    ----------
    spikes : dict
        Area -> ``(i, t)``: neuron indices (int64) and spike times (s, episode time). The
        recognition areas appear here only when their pathway ran spiking.
    n_neurons : dict
        Area -> population size (every area with rates).
    bins : (n_bins + 1,) array
        Bin edges, s, episode time (from the start of the planning window to the end of
        the movement).
    rates : dict
        Area -> (n_bins,) population rate, Hz per neuron: the spiking areas, and the
        recognition areas (binned spikes, or the rate pathway's mean-field rates).
    signals : dict
        ``"F1.setpoint_shoulder"``, ``"VTA.dopamine"``, ...: (n_bins,) rate-level signals
        sampled at the bin centres (NaN where the area holds no value yet); with a
        recognition pathway also its pool rates, ``"STS.grasp@tube"``, ``"PF.squash@squashable"``,
        ``"F5m.squash"`` (Hz per neuron of the pool).
    phases : list of dict
        The episode's phases: ``name, area, t_start, t_end, detail``.
    lf_nodes : list of dict
        LF phrases of the episode (a success; with recognition, any episode the LF reads):
        ``category, head, role, circuits, window``.
    counts : (n_post,) int array
        F2/F4 spike counts of the planning window (what the WTA-local readout decodes).
    grid_shape, grid_low, grid_high : the F2/F4 joint-space grid (shoulder, elbow), rad
    goal : (2,) decoded goal motor state (NaN if the map was silent), rad
    executed_goal : (2,) the setpoint F1 sent (goal + exploration), rad
    meta : dict
        ``versions, seed, backend, codegen, dt_s, window_s, bin_s, target, outcome,
        success, sentence`` ...; with recognition ``recognition`` (its realisation, reports,
        the attended object and the pool labels).
    episode : Episode or None
        The probed episode (not saved in the npz; its phases are).
    """

    spikes: dict
    n_neurons: dict
    bins: np.ndarray
    rates: dict
    signals: dict
    phases: list
    lf_nodes: list
    counts: np.ndarray
    grid_shape: tuple
    grid_low: np.ndarray
    grid_high: np.ndarray
    goal: np.ndarray
    executed_goal: np.ndarray
    meta: dict = field(default_factory=dict)
    episode: object = None

    # -- access ------------------------------------------------------------------------------
    @property
    def areas(self) -> tuple:
        """Every probed area: the spiking ones, the recognition areas of a rate pathway, then
        the rate-level ones."""
        return (tuple(self.spikes) + tuple(a for a in self.rates if a not in self.spikes)
                + tuple(a for a in RATE_AREAS if any(k.startswith(a + ".") for k in self.signals)))

    @property
    def recognition_areas(self) -> tuple:
        return tuple(a for a in RECOGNITION_AREAS if a in self.rates)

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.bins[1:] + self.bins[:-1])

    def phase(self, name: str) -> dict:
        """The first phase called ``name`` (KeyError if the episode has none)."""
        for p in self.phases:
            if p["name"] == name:
                return p
        raise KeyError(name)

    def spikes_in(self, area: str, t_start: float, t_end: float) -> tuple:
        """``(i, t)`` of the spikes of ``area`` with ``t_start <= t <= t_end``."""
        i, t = self.spikes[area]
        sel = (t >= t_start) & (t <= t_end)
        return i[sel], t[sel]

    def phase_rates(self) -> dict:
        """Mean population rate (Hz per neuron) of each spiking area in each phase that has a
        duration: ``{phase name: {area: rate}}``."""
        out = {}
        for p in self.phases:
            d = p["t_end"] - p["t_start"]
            if d <= 0:
                continue
            row = {a: len(self.spikes_in(a, p["t_start"], p["t_end"])[0]) / (self.n_neurons[a] * d)
                   for a in self.spikes}
            c = self.centres
            sel = (c >= p["t_start"]) & (c <= p["t_end"])
            for a in self.rates:
                if a not in row and sel.any():
                    row[a] = float(self.rates[a][sel].mean())
            out[p["name"]] = row
        return out

    # -- files -------------------------------------------------------------------------------
    def save_npz(self, path) -> pathlib.Path:
        """Write the probe to a ``.npz`` (atomically): arrays, and JSON metadata with the
        versions, seed, backend, codegen, phases and LF nodes."""
        arrays = {"bins": self.bins, "counts": self.counts, "grid_low": self.grid_low,
                  "grid_high": self.grid_high, "goal": self.goal, "executed_goal": self.executed_goal}
        for k, a in enumerate(self.spikes):
            arrays[f"spikes_i_{k}"], arrays[f"spikes_t_{k}"] = self.spikes[a]
        for k, a in enumerate(self.rates):
            arrays[f"rate_{k}"] = self.rates[a]
        for k, s in enumerate(self.signals):
            arrays[f"signal_{k}"] = self.signals[s]
        header = {"format": FORMAT, "spiking_areas": list(self.spikes), "rate_areas": list(self.rates),
                  "signals": list(self.signals), "n_neurons": self.n_neurons,
                  "grid_shape": list(self.grid_shape), "phases": self.phases, "lf_nodes": self.lf_nodes,
                  "meta": self.meta}
        arrays["header"] = np.array(json.dumps(header, default=_json_default))
        buf = _io.BytesIO()
        np.savez_compressed(buf, **arrays)
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load_npz(cls, path) -> "Probe":
        """Read a probe written by `save_npz`, checking its format and shapes."""
        with np.load(path, allow_pickle=False) as z:
            if "header" not in z.files:
                raise ParameterError("Probe.load_npz.path", str(path), "a probe .npz (no header)")
            h = json.loads(str(z["header"]))
            if h.get("format") != FORMAT:
                raise ParameterError("Probe.load_npz.format", h.get("format"), FORMAT)
            bins = z["bins"]
            nb = len(bins) - 1
            spikes = {a: (z[f"spikes_i_{k}"].astype(np.int64), z[f"spikes_t_{k}"]) for k, a in enumerate(h["spiking_areas"])}
            rates = {a: z[f"rate_{k}"] for k, a in enumerate(h["rate_areas"])}
            signals = {s: z[f"signal_{k}"] for k, s in enumerate(h["signals"])}
            p = cls(spikes=spikes, n_neurons={k: int(v) for k, v in h["n_neurons"].items()}, bins=bins,
                    rates=rates, signals=signals, phases=h["phases"], lf_nodes=h["lf_nodes"], counts=z["counts"],
                    grid_shape=tuple(h["grid_shape"]), grid_low=z["grid_low"], grid_high=z["grid_high"],
                    goal=z["goal"], executed_goal=z["executed_goal"], meta=h["meta"])
        for a, (i, t) in p.spikes.items():
            if i.shape != t.shape or (len(i) and (i.min() < 0 or i.max() >= p.n_neurons[a])):
                raise ParameterError(f"Probe.load_npz.spikes[{a}]", i.shape, "indices within the population")
        for name, arr in list(p.rates.items()) + list(p.signals.items()):
            if arr.shape != (nb,):
                raise ParameterError(f"Probe.load_npz[{name}]", arr.shape, f"shape ({nb},)")
        if p.counts.shape != (int(np.prod(p.grid_shape)) if p.grid_shape else 0,):
            raise ParameterError("Probe.load_npz.counts", p.counts.shape, "one count per grid neuron")
        return p


def _json_default(o):
    # metadata is descriptive: anything else is written as its string
    return json_default(o, fallback=str)


# ---------------------------------------------------------------------------------------------
# running a probed attempt
# ---------------------------------------------------------------------------------------------

def probe_attempt(agent, world, target: str, *, learn: bool = False, explore: bool = False,
                  switch_backend: bool = True, codegen: str | None = None, bin_s: float = 0.01,
                  recognition=None, tail: float = 0.3, **attempt_kw) -> Probe:
    """Run one reach-to-touch attempt through the spiking realisation and record it.

    Parameters
    ----------
    agent : neurocausal.agent.Agent
    world : a World, reset by the caller (the attempt starts from its current state)
    target : str, the object to reach
    learn, explore : passed to `Agent.attempt_touch` (default: a test trial, no learning)
    switch_backend : bool
        An agent on the rate backend is switched to the spiking realisation for the probe
        (its weights are shared, so nothing learned is lost) and switched back after it;
        with ``False`` a rate agent raises `ParameterError`.
    codegen : "cython" | "numpy", optional
        brian2 target for the probe (default: the brain's). A spiking agent with another
        target is switched for the probe and back.
    bin_s : float, s
        Width of the rate bins.
    recognition : ActionRecognition, optional
        The STS -> PF -> F5m pathway: it observes the attempt's events (attention on
        ``target``) from ``t = 0`` to ``tail`` s after the movement, and its areas, pools,
        reports and phases are added to the probe (see `probe_episode`). Its realisation is
        the pathway's own (build it with ``backend="spiking"`` for spike trains).

    Notes
    -----
    The attempt is a real one: it advances the agent's attempt counter and random streams.
    Switching a spiking agent's codegen rebuilds its spiking map, whose run counter (and so
    its later spike seeds) restarts.
    """
    check_positive("probe_attempt.bin_s", bin_s)
    brain = agent.brain
    orig_backend, orig_codegen = brain.backend, brain.config.codegen
    orig_real = brain.realisation.get("F2/F4")
    cur_codegen = getattr(orig_real, "codegen", orig_codegen)
    want = codegen or cur_codegen
    if orig_backend != "spiking" and not switch_backend:
        raise ParameterError("probe_attempt.agent", f"backend={orig_backend!r}",
                             "an agent on the spiking backend (or switch_backend=True)")
    switched = orig_backend != "spiking" or want != cur_codegen
    if switched:
        brain.set_backend("spiking", codegen=want)
    try:
        spk = brain.realisation["F2/F4"]
        spk = getattr(spk, "shared", spk)   # a learner's view of a shared network (neurocausal.grasp)
        with spk.recording() as recs:
            ep = agent.attempt_touch(world, target, learn=learn, explore=explore, **attempt_kw)
        r = None
        if recognition is not None and ep.outcome != "PHYSICS_ERROR":
            r = observe_episode(recognition, ep, tail=tail)
        return _build_probe(agent, ep, spk, recs, bin_s, recognition=r)
    finally:
        if switched:
            if orig_backend == "spiking":
                brain.set_backend("spiking", codegen=cur_codegen)
            else:
                brain.set_backend(orig_backend)


def observe_episode(recognition, episode, *, attended: str | None = None, tail: float = 0.3, gate: bool = True):
    """Run the recognition pathway on an episode's events (attention on its object, from
    ``t = 0`` to ``tail`` s after its last phase) and add the pathway's phases to it.
    Returns the `Recognition`."""
    check_positive("observe_episode.tail", tail)
    t_end = max([p.t_end for p in episode.timeline] + [float(e["time"]) for e in episode.events] + [0.0]) + tail
    r = recognition.observe(episode.events, attended=attended or episode.object_name, t_end=t_end, gate=gate)
    for name, area, t0, t1, detail in r.phases():
        episode.add_phase(name, area, t0, t1, **(detail or {}))
    return r


def _lf_nodes(ep, any_outcome: bool) -> tuple:
    if not (ep.success or any_outcome):
        return [], None
    from .syntax import logical_form

    try:
        lf = logical_form(ep)
    except ParameterError:
        return [], None
    return ([{"category": x.category, "head": x.head.feature, "role": x.role, "circuits": list(x.circuits),
              "window": None if x.window is None else [float(x.window[0]), float(x.window[1])]}
             for x in lf.root.walk()], lf.sentence)


def _move_setpoint(ep, centres, sp) -> None:
    """Fill ``sp`` (bins x 2, rad) with the setpoint of ``ep``'s ``move`` phase from its
    start on (F1's target posture, thesis §3.2), when the phase records one."""
    move = ep.phases(name="move")
    if move and "setpoint" in move[0].detail:
        sp[centres >= move[0].t_start] = np.asarray(move[0].detail["setpoint"], dtype=float)


def _f1_vta_signals(ep, centres, sp, signals) -> None:
    """Add F1's setpoint ``sp`` (bins x 2) and VTA's dopamine and expectation, held from
    each ``dopamine`` phase of ``ep`` on (thesis §3.3), to ``signals``."""
    signals["F1.setpoint_shoulder"], signals["F1.setpoint_elbow"] = sp[:, 0], sp[:, 1]
    da, ex = np.zeros(len(centres)), np.zeros(len(centres))
    for p in ep.phases(area="VTA", name="dopamine"):
        on = centres >= p.t_start
        da[on] = p.detail.get("dopamine", 0.0)
        ex[on] = p.detail.get("expectation", 0.0)
    signals["VTA.dopamine"], signals["VTA.expectation"] = da, ex


def _phase_records(ep) -> list:
    """The phases of ``ep`` as JSON-ready dicts."""
    return [{"name": p.name, "area": p.area, "t_start": p.t_start, "t_end": p.t_end,
             "detail": json.loads(json.dumps(p.detail, default=_json_default))} for p in ep.timeline]


def _goals(ep) -> tuple:
    """``(goal, executed_goal)`` of ``ep`` as float arrays (NaN when absent)."""
    goal = np.asarray(ep.goal if ep.goal is not None else [np.nan, np.nan], dtype=float)
    exe = np.asarray(ep.executed_goal if ep.executed_goal is not None else [np.nan, np.nan], dtype=float)
    return goal, exe


def _recognition_into(r, bins, spikes, n_neurons, rates, signals) -> dict:
    """Add the recognition areas of one observation on the probe's bins; returns its meta."""
    centres = 0.5 * (bins[1:] + bins[:-1])
    width = np.diff(bins)
    rt = np.asarray(r.t, dtype=float)
    half = 0.5 * (rt[1] - rt[0]) if len(rt) > 1 else 0.005
    idx = np.clip(np.round((centres - rt[0]) / (2 * half)).astype(int), 0, max(len(rt) - 1, 0))
    inside = (centres >= rt[0] - half) & (centres < rt[-1] + half) if len(rt) else np.zeros(len(centres), bool)
    for area in RECOGNITION_AREAS:
        if area not in r.rates:
            continue
        x = np.asarray(r.rates[area], dtype=float)            # (T, n) Hz per neuron
        n = x.shape[1]
        n_neurons[area] = int(n)
        if area in (r.spikes or {}):
            i, t = r.spikes[area]
            i, t = np.asarray(i, np.int64), np.asarray(t, float)
            spikes[area] = (i, t)
            rates[area] = np.histogram(t, bins=bins)[0] / (n * width)
        else:
            pop = np.zeros(len(centres))
            pop[inside] = x.mean(axis=1)[idx[inside]]
            rates[area] = pop
        labels = r.labels[area]
        pools = list(dict.fromkeys(labels))
        for pool in pools:
            cols = np.array([j for j, lab in enumerate(labels) if lab == pool])
            sig = np.zeros(len(centres))
            sig[inside] = x[:, cols].mean(axis=1)[idx[inside]]
            kind, obj = pool
            signals[f"{area}.{kind}" + (f"@{obj}" if obj is not None else "")] = sig
    return {"backend": r.backend, "attended": r.attended, "gate": bool(r.gate), "t_end": float(r.t_end),
            "reports": [{k: v for k, v in rep.items()} for rep in r.reports],
            "labels": {a: [list(lab) for lab in r.labels[a]] for a in RECOGNITION_AREAS if a in r.labels}}


def _build_probe(agent, ep, spk, recs, bin_s: float, recognition=None) -> Probe:
    brain = agent.brain
    window = float(spk.window)
    plan = ep.phases(name="plan_reach")
    t_plan = plan[0].t_start if plan else -window
    move = ep.phases(name="move")
    t_end = max([p.t_end for p in ep.timeline] + [0.0])
    if move:
        t_end = max(t_end, move[0].t_end)
    if recognition is not None:
        t_end = max(t_end, float(recognition.t_end))
    n_bins = max(1, int(np.ceil((t_end - t_plan) / bin_s - 1e-9)))
    bins = t_plan + bin_s * np.arange(n_bins + 1)
    centres = 0.5 * (bins[1:] + bins[:-1])
    spikes, n_neurons, rates = {}, {}, {}
    rec = recs[-1] if recs else None
    for area in SPIKING_AREAS:
        g = _GROUP[area]
        n = int(getattr(spk, g).N)
        if rec is None:   # the map was silent: no planning run, no spikes
            i, t = np.zeros(0, np.int64), np.zeros(0)
        else:
            # the run's own clock starts at 0; its window ends at movement onset
            i, t = rec[g]["i"], rec[g]["t"] - rec["duration"]
        spikes[area], n_neurons[area] = (i, t), n
        rates[area] = np.histogram(t, bins=bins)[0] / (n * bin_s)
    signals = {}
    sp = np.full((n_bins, 2), np.nan)
    _move_setpoint(ep, centres, sp)
    _f1_vta_signals(ep, centres, sp, signals)
    phases = _phase_records(ep)
    lf_nodes, sentence = _lf_nodes(ep, any_outcome=recognition is not None)
    rec_meta = None
    if recognition is not None:
        rec_meta = _recognition_into(recognition, bins, spikes, n_neurons, rates, signals)
    code = brain.f2f4.code
    counts = np.zeros(code.n, np.int64) if rec is None else np.bincount(rec["out"]["i"], minlength=code.n)
    meta = {"versions": versions(), "seed": int(agent.seeds.seed),
            "map_seed": int(spk.seed), "backend": "spiking", "agent_backend": ep.backend, "codegen": spk.codegen,
            "dt_s": float(spk.map.spiking.dt), "window_s": window, "bin_s": float(bin_s),
            "target": ep.object_name, "attempt": int(ep.attempt), "outcome": ep.outcome,
            "success": bool(ep.success), "sentence": sentence, "silent": rec is None,
            "radius": int(brain.f2f4.params.radius), "n_runs_recorded": len(recs),
            "input_rates_hz_max": float(rec["rates_hz"].max()) if rec is not None else 0.0}
    if rec_meta is not None:
        meta["recognition"] = rec_meta
    goal, exe = _goals(ep)
    return Probe(spikes=spikes, n_neurons=n_neurons, bins=bins, rates=rates, signals=signals, phases=phases,
                 lf_nodes=lf_nodes, counts=counts, grid_shape=tuple(code.shape), grid_low=np.asarray(code.low, float),
                 grid_high=np.asarray(code.high, float), goal=goal, executed_goal=exe, meta=meta, episode=ep)


def probe_episode(episode, recognition=None, *, result=None, agent=None, f2f4_record=None, setpoint=None,
                  bin_s: float = 0.01, tail: float = 0.3) -> Probe:
    """Probe an episode that has already run (a replay): a scripted execution, an observed
    event, a saved attempt.

    Parameters
    ----------
    episode : Episode
        Its phases and events (episode time; movement onset at ``t = 0``).
    recognition : ActionRecognition, optional
        Observes the episode's events with attention on ``episode.object_name`` (see
        `observe_episode`); its phases are added to the episode. Give either this or
        ``result``.
    result : Recognition, optional
        An observation already made (its phases are assumed to be in the episode).
    agent : Agent, optional
        With ``f2f4_record`` (a `SpikingMap` record of the F2/F4 planning window, as
        ``SpikingMap.last_record``): the V1, F2/F4 and F2/F4-inh spikes of that window and
        the F2/F4 counts on the agent's joint grid.
    setpoint : dict, optional
        ``{"t": (T,), "setpoint": (T, 2)}``: F1's setpoint per control step (rad) -> the
        ``F1.setpoint_*`` signals (else they come from the ``move`` phase, if any).
    bin_s : float, s
    tail : float, s
        How long after the last phase the pathway keeps observing.

    Returns
    -------
    Probe
        Areas: the recognition areas (and V1, F2/F4, F2/F4-inh with a recorded window),
        F1 and VTA signals, phases and LF nodes (any episode the LF reads: failures and
        observed events too).
    """
    check_positive("probe_episode.bin_s", bin_s)
    if (recognition is None) == (result is None):
        raise ParameterError("probe_episode.recognition", "both or neither", "a pathway or a result, not both")
    r = result if result is not None else observe_episode(recognition, episode, tail=tail)
    ts = [p.t_start for p in episode.timeline] + [0.0]
    t0 = min(ts)
    t_end = max([p.t_end for p in episode.timeline] + [float(r.t_end), 0.0])
    n_bins = max(1, int(np.ceil((t_end - t0) / bin_s - 1e-9)))
    bins = t0 + bin_s * np.arange(n_bins + 1)
    centres = 0.5 * (bins[1:] + bins[:-1])
    spikes, n_neurons, rates, signals = {}, {}, {}, {}
    counts = np.zeros(0, np.int64)
    grid_shape, lo, hi = (), np.zeros(0), np.zeros(0)
    if agent is not None and f2f4_record is not None:
        code = agent.brain.f2f4.code
        for area in SPIKING_AREAS:
            g = f2f4_record[_GROUP[area]]
            i, t = np.asarray(g["i"], np.int64), np.asarray(g["t"], float) - f2f4_record["duration"]
            spikes[area], n_neurons[area] = (i, t), int(g["n"])
            rates[area] = np.histogram(t, bins=bins)[0] / (int(g["n"]) * bin_s)
        counts = np.bincount(np.asarray(f2f4_record["out"]["i"], np.int64), minlength=code.n)
        grid_shape, lo, hi = tuple(code.shape), np.asarray(code.low, float), np.asarray(code.high, float)
    sp = np.full((n_bins, 2), np.nan)
    if setpoint is not None and len(setpoint["t"]):
        st, sq = np.asarray(setpoint["t"], float), np.asarray(setpoint["setpoint"], float)
        k = np.searchsorted(st, centres)
        on = (centres >= 0.0) & (k < len(st))
        sp[on] = sq[k[on]]
    else:
        _move_setpoint(episode, centres, sp)
    _f1_vta_signals(episode, centres, sp, signals)
    rec_meta = _recognition_into(r, bins, spikes, n_neurons, rates, signals)
    phases = _phase_records(episode)
    lf_nodes, sentence = _lf_nodes(episode, any_outcome=True)
    goal, exe = _goals(episode)
    meta = {"versions": versions(), "backend": r.backend, "agent_backend": episode.backend, "bin_s": float(bin_s),
            "target": episode.object_name, "attempt": int(episode.attempt), "outcome": episode.outcome,
            "success": bool(episode.success), "sentence": sentence, "plan": episode.plan, "stage": episode.stage,
            "silent": f2f4_record is None, "recognition": rec_meta, "replay": True}
    if agent is not None:
        meta["seed"] = int(agent.seeds.seed)
        meta["radius"] = int(agent.brain.f2f4.params.radius)
        meta["codegen"] = getattr(agent.brain.realisation.get("F2/F4"), "codegen", None)
    return Probe(spikes=spikes, n_neurons=n_neurons, bins=bins, rates=rates, signals=signals, phases=phases,
                 lf_nodes=lf_nodes, counts=counts, grid_shape=grid_shape, grid_low=lo, grid_high=hi, goal=goal,
                 executed_goal=exe, meta=meta, episode=episode)


# ---------------------------------------------------------------------------------------------
# plots (read probe data only)
# ---------------------------------------------------------------------------------------------

_PHASE_COLOURS = {"plan_reach": "tab:blue", "move": "tab:green", "touch": "tab:red", "dopamine": "tab:purple",
                  "perceive": "tab:gray", "learn": "tab:olive", "recognise": "tab:orange",
                  "attention_gate": "tab:brown", "grasp": "tab:pink", "lift": "tab:cyan"}


def _figure(**kw):
    from matplotlib.figure import Figure   # no pyplot: no global state, no GUI backend

    return Figure(**kw)


def _finish(fig, path):
    if path is not None:
        atomic_savefig(fig, path, dpi=110, bbox_inches="tight")
    return fig


def _phase_markers(ax, probe: Probe, labels: bool = False):
    for p in probe.phases:
        c = _PHASE_COLOURS.get(p["name"], "k")
        if p["t_end"] > p["t_start"]:
            ax.axvspan(p["t_start"], p["t_end"], color=c, alpha=0.08, lw=0)
        else:
            ax.axvline(p["t_start"], color=c, ls="--", lw=1)
        if labels:
            ax.text(p["t_start"], 1.0, p["name"], transform=ax.get_xaxis_transform(), fontsize=7, color=c,
                    rotation=90, va="top", ha="right", clip_on=True)
    ax.axvline(0.0, color="k", lw=0.8)


def plot_raster(probe: Probe, path=None, areas=None, t_range=None):
    """Spike raster per spiking area, with the episode's phases (shaded intervals, dashed
    instants) and movement onset (``t = 0``). ``t_range`` defaults to the planning window
    (the only time the spiking maps run in stage 1), or to the whole episode when a
    recognition area is drawn."""
    areas = list(areas or probe.spikes)
    if not areas:
        raise ParameterError("plot_raster.areas", areas, "a probe with spike trains (a spiking realisation)")
    fig = _figure(figsize=(7, 1.6 + 1.5 * len(areas)))
    axs = fig.subplots(len(areas), 1, sharex=True, squeeze=False)[:, 0]
    lo = probe.bins[0]
    if t_range is None and any(a in RECOGNITION_AREAS for a in areas):
        t_range = (lo, probe.bins[-1])
    t_range = t_range or (lo - 0.01, 0.02)
    for k, (ax, a) in enumerate(zip(axs, areas)):
        i, t = probe.spikes[a]
        ax.plot(t, i, "|", ms=2, color="k")
        ax.set_ylim(-0.5, probe.n_neurons[a] - 0.5)
        ax.set_ylabel(f"{a}\nneuron")
        _phase_markers(ax, probe, labels=(k == 0))
    axs[-1].set_xlim(*t_range)
    axs[-1].set_xlabel("episode time (s); movement onset at 0")
    fig.suptitle(f"{probe.meta.get('target')}: {probe.meta.get('outcome')} "
                 f"({probe.meta.get('codegen') or probe.meta.get('backend')})")
    return _finish(fig, path)


def plot_rates(probe: Probe, path=None):
    """Population rates of the spiking areas and the rate-level signals of F1 and VTA over
    the whole episode, with phase markers and the LF nodes' windows of a success."""
    fig = _figure(figsize=(8, 7))
    ax_r, ax_f1, ax_da, ax_lf = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2, 2, 2]})
    x = probe.centres
    for a, r in probe.rates.items():
        ax_r.step(x, r, where="mid", label=a)
    ax_r.set_ylabel("rate (Hz/neuron)")
    ax_r.legend(fontsize=7, loc="upper right")
    for s in ("F1.setpoint_shoulder", "F1.setpoint_elbow"):
        ax_f1.step(x, probe.signals[s], where="mid", label=s.split(".", 1)[1])
    ax_f1.set_ylabel("F1 (rad)")
    ax_f1.legend(fontsize=7)
    for s in ("VTA.dopamine", "VTA.expectation"):
        ax_da.step(x, probe.signals[s], where="mid", label=s.split(".", 1)[1])
    ax_da.set_ylabel("VTA")
    ax_da.legend(fontsize=7)
    nodes = _plot_lf_windows(ax_lf, probe)
    ax_lf.set_ylabel("LF nodes" if nodes else "LF (no success)")
    for k, ax in enumerate((ax_r, ax_f1, ax_da, ax_lf)):
        _phase_markers(ax, probe, labels=(k == 0))
    ax_lf.set_xlabel("episode time (s); movement onset at 0")
    return _finish(fig, path)


def _plot_lf_windows(ax, probe: Probe) -> list:
    """One bar per LF node with a time window (thesis §6.2), labelled with its category
    and head; returns those nodes."""
    nodes = [n for n in probe.lf_nodes if n["window"] is not None]
    for k, n in enumerate(nodes):
        w0, w1 = n["window"]
        ax.plot([w0, max(w1, w0 + 1e-3)], [k, k], lw=4)
        ax.text(w0, k + 0.2, f"{n['category']} {n['head']}", fontsize=6)
    ax.set_yticks([])
    return nodes


def plot_recognition(probe: Probe, path=None, min_rate: float = 0.5):
    """The recognition pathway over the episode (thesis §5.1.2, §7.4): per area (STS, PF,
    F5m) the rates of the pools that were active (peak over ``min_rate`` Hz), its reports
    (onset markers, attended in colour), the episode's phases and the LF nodes' windows."""
    areas = probe.recognition_areas
    if not areas:
        raise ParameterError("plot_recognition.probe", "no recognition areas", "a probe made with a recognition pathway")
    fig = _figure(figsize=(8, 2.0 * len(areas) + 2.2))
    axs = fig.subplots(len(areas) + 1, 1, sharex=True, squeeze=False,
                       gridspec_kw={"height_ratios": [3] * len(areas) + [2]})[:, 0]
    x = probe.centres
    reports = (probe.meta.get("recognition") or {}).get("reports", [])
    for k, (ax, a) in enumerate(zip(axs, areas)):
        shown = 0
        for name, sig in probe.signals.items():
            if name.startswith(a + ".") and np.nanmax(sig) > min_rate:
                ax.plot(x, sig, lw=1, label=name.split(".", 1)[1])
                shown += 1
        if not shown:
            ax.text(0.5, 0.5, "silent", transform=ax.transAxes, ha="center", color="0.5")
        for rep in reports:
            t = rep["onset"] if a != "F5m" else rep.get("f5m_onset")
            if t is not None and a != "STS":
                ax.axvline(t, color="tab:red" if rep["attended"] else "0.6", lw=0.8, ls=":")
        ax.set_ylabel(f"{a}\n(Hz/neuron)")
        if shown:
            ax.legend(fontsize=6, loc="upper left")
        _phase_markers(ax, probe, labels=(k == 0))
    ax_lf = axs[-1]
    _plot_lf_windows(ax_lf, probe)
    ax_lf.set_ylabel("LF nodes")
    _phase_markers(ax_lf, probe)
    ax_lf.set_xlabel("episode time (s); movement onset at 0")
    fig.suptitle(f"{probe.meta.get('target')}: \u201c{probe.meta.get('sentence')}\u201d "
                 f"(recognition: {(probe.meta.get('recognition') or {}).get('backend')})", fontsize=9)
    return _finish(fig, path)


def plot_snapshot(probe: Probe, path=None):
    """F2/F4 spike counts of the planning window over the joint grid, with the WTA winner,
    its readout neighbourhood and the decoded goal (thesis fig 4.9 style)."""
    if not probe.grid_shape:
        raise ParameterError("plot_snapshot.probe", "no F2/F4 window", "a probe with a recorded F2/F4 planning window")
    counts = probe.counts.reshape(probe.grid_shape)
    lo, hi = probe.grid_low, probe.grid_high
    fig = _figure(figsize=(5.5, 4.5))
    ax = fig.subplots()
    im = ax.imshow(counts.T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), aspect="auto", cmap="viridis",
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, label="spikes in the planning window")
    if counts.max() > 0:
        w = np.unravel_index(int(np.argmax(counts)), counts.shape)
        sp = (hi - lo) / (np.array(probe.grid_shape) - 1)
        r = probe.meta.get("radius", 1)
        c = lo + sp * np.array(w)
        from matplotlib.patches import Rectangle

        ax.add_patch(Rectangle(c - sp * (r + 0.5), *(sp * (2 * r + 1)), fill=False, ec="w", lw=1, ls="--",
                               label="WTA winner's neighbourhood"))
    if np.all(np.isfinite(probe.goal)):
        ax.plot(*probe.goal, "r+", ms=14, mew=2, label="decoded goal (WTA-local)")
    if np.all(np.isfinite(probe.executed_goal)):
        ax.plot(*probe.executed_goal, "wx", ms=8, label="executed goal")
    ax.set_xlabel("shoulder (rad)")
    ax.set_ylabel("elbow (rad)")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("F2/F4 population snapshot")
    return _finish(fig, path)


_LAYOUT = {"retina": (0, 2), "V1": (1, 2), "F2/F4": (2, 2), "F1": (3, 2), "spinal PID": (4, 2),
           "proprioception": (2, 3.2), "touch": (1, 0.2), "VTA": (2, 0.8), "F5": (3, 3.2), "grasp": (3, 0.2),
           # stage 3 (thesis fig 5.1): selection along the top, recognition on the right
           "dlPFC": (4.4, 3.2), "AIP": (5.6, 3.2), "cIPS": (6.8, 3.2), "mPFC": (4.6, 1.1),
           "attention": (5.8, 1.7), "PF": (5.8, 0.6), "STS": (7.0, 0.6), "events": (7.0, -0.15),
           "F5m": (7.0, 1.7)}


def plot_wiring(brain_or_projections=None, path=None):
    """The wiring diagram: areas as nodes, `Projection` s as edges (thesis fig 4.1a, 5.1).

    Solid: excitatory; dashed: modulatory (dopamine); dotted: efference copy / teaching.
    Plastic projections are drawn thick and red and labelled "plastic". Pass a `Brain` (its
    stage-2 F5 projections are left out until ``add_f5()`` built F5), a list of
    projections, or nothing (every projection of `Brain.projections()`).
    """
    from neurocausal.circuits.brain import Brain

    if brain_or_projections is None:
        projs = Brain.projections()
    elif isinstance(brain_or_projections, Brain):
        projs = brain_or_projections.projections()
        if brain_or_projections.f5 is None:
            projs = [p for p in projs if "F5" not in (p.source, p.target) and p.source != "grasp"]
    else:
        projs = list(brain_or_projections)
    names = []
    for p in projs:
        for n in (p.source, p.target):
            if n not in names:
                names.append(n)
    pos = {}
    extra = [n for n in names if n not in _LAYOUT]
    for k, n in enumerate(extra):
        pos[n] = (5 + 0.8 * np.cos(2 * np.pi * k / max(len(extra), 1)), 2 + 0.8 * np.sin(2 * np.pi * k / max(len(extra), 1)))
    pos.update({n: _LAYOUT[n] for n in names if n in _LAYOUT})
    fig = _figure(figsize=(9, 5))
    ax = fig.subplots()
    style = {"excitatory": "-", "modulatory": "--", "efference": ":"}
    for p in projs:
        (x0, y0), (x1, y1) = pos[p.source], pos[p.target]
        col, lw = ("tab:red", 2.5) if p.plastic else ("0.3", 1.2)
        if p.source == p.target:
            ax.annotate("", xy=(x0 + 0.15, y0 + 0.2), xytext=(x0 - 0.15, y0 + 0.2),
                        arrowprops=dict(arrowstyle="->", color=col, lw=lw, ls=style.get(p.kind, "-"),
                                        connectionstyle="arc3,rad=-1.5"))
            xm, ym = x0, y0 + 0.55
        else:
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                        arrowprops=dict(arrowstyle="-|>", color=col, lw=lw, ls=style.get(p.kind, "-"),
                                        shrinkA=22, shrinkB=22, connectionstyle="arc3,rad=0.12"))
            xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
        if p.plastic:
            ax.text(xm, ym + 0.07, "plastic", color="tab:red", fontsize=7, ha="center", va="bottom")
    for n, (x, y) in pos.items():
        area = not n.islower() or n == "spinal PID"
        ax.text(x, y, n, ha="center", va="center", fontsize=9,
                bbox=dict(boxstyle="round", fc="lightyellow" if area else "white", ec="k" if area else "0.6"))
    ax.set_xlim(-0.6, max(x for x, _ in pos.values()) + 0.6)
    ax.set_ylim(-0.4, 3.8)
    ax.axis("off")
    ax.set_title("wiring (solid excitatory, dashed dopamine, dotted efference; red = plastic)", fontsize=9)
    return _finish(fig, path)
