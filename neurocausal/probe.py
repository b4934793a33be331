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
    The attempt is a real one: it draws from the agent's random streams; with ``learn=False``
    (the default) it changes no counter and no weight.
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
    r = recognition.observe(episode.events, attended=attended or episode.object_name, t_end=t_end, gate=gate,
                            attend_at=(episode.percept or {}).get("centroid"))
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


# The plots live in `neurocausal.probe_plots`; re-exported so that every import keeps working.
from .probe_plots import (_LAYOUT, _figure, _finish, _phase_markers, _plot_lf_windows,  # noqa: E402,F401
                          plot_raster, plot_rates, plot_recognition, plot_snapshot, plot_wiring)
