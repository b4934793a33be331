"""Probes: what each brain area did during one attempt, as an experimenter would record it
(thesis §7.4; DESIGN "Probes"; CONVENTIONS 9: plots read probe data only).

`probe_attempt` runs one attempt through the spiking realisation and returns a `Probe`:

- spike trains of the areas that have a spiking realisation: ``"V1"`` (the Poisson input of
  the reach map), ``"F2/F4"`` (its LIF output) and ``"F2/F4-inh"`` (the inhibitory pool of
  its winner-take-all), and with R-STDP ``"F2/F4-prop"`` (the proprioceptive population that
  drives F2/F4 with the touch posture in the reward window);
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

With R-STDP learning in spikes (``make_touch_agent(..., learning_rule="r-stdp")``,
``learn=True``), the probe also records the learning (`Probe.learning`,
`neurocausal.probe_learning`): c(t), d(t) and w(t) of the synapses that changed most and of a
fixed random sample, and the attempt's weight change; the reward window's spikes join the
spiking areas at the touch. Only V1 -> F2/F4 learns in spikes: F5's perturbation and
causative maps have spiking realisations (`SpikingMap`) but learn by the rate outstar rule
on shared weights, so they have no learning record.

`probe_grasp_attempt` probes a stage-2 attempt: F2/F4 and both F5 perturbation stages
(``"F5.0"``, ``"F5.1"``, their inputs and inhibitory pools). Not probed yet: the causative
map's spiking stages and dlPFC of a stage-3 attempt (their networks record nothing).

Export with `Probe.save_npz` / `Probe.load_npz` and `Probe.to_neo` (a Neo ``Block``, the
optional extra ``neurocausal[neo]``); draw with `plot_raster`, `plot_rates`, `plot_snapshot`
(fig 4.9 style), `plot_learning` and `plot_wiring` (the wiring of `Brain.projections()`).
matplotlib is imported only by the plot helpers.
"""
from __future__ import annotations

import contextlib
import io as _io
import json
import pathlib
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, check_positive
from .io import atomic_savefig, atomic_write_bytes, json_default
from .versions import versions

__all__ = ["Probe", "probe_attempt", "probe_grasp_attempt", "probe_episode", "F5_STAGES", "SPIKING_AREAS",
           "RATE_AREAS", "RECOGNITION_AREAS",
           "plot_raster", "plot_rates", "plot_recognition", "plot_snapshot", "plot_wiring",
           "plot_learning"]

SPIKING_AREAS = ("V1", "F2/F4", "F2/F4-inh")   # area -> SpikingMap group: inp, out, inh
RATE_AREAS = {"F1": ("setpoint_shoulder", "setpoint_elbow"), "VTA": ("dopamine", "expectation")}
RECOGNITION_AREAS = ("STS", "PF", "F5m")      # the action-recognition pathway (circuits/recognition.py)
_GROUP = {"V1": "inp", "F2/F4": "out", "F2/F4-inh": "inh", "F2/F4-prop": "teach"}
PROPRIOCEPTIVE_AREA = "F2/F4-prop"   # R-STDP's teaching population (a plastic map only; spikes in reward windows)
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
    learning : dict or None
        The learning of the attempt, when V1 -> F2/F4 learned by R-STDP in the spiking
        network (`neurocausal.probe_learning.LearningRecorder.finish`): arrays ``t`` (T,),
        ``c``, ``d``, ``w`` (S, T) of the sampled synapses (``pre``, ``post``, ``synapse``,
        ``is_top``, ``is_random``, their ``dw``), the brian2 monitor of the random sample
        (``monitor_t``, ``monitor_c``, ...), ``summary`` (the weight change of the attempt
        over all synapses: ``total_abs_dw``, ``max_abs_dw``, ``n_changed``, ...), ``ops``
        (runs, silences, releases with their episode times and ``total_abs_dw``) and
        ``meta``. Only F2/F4 learns in spikes: F5's perturbation and causative maps and
        cIPS -> AIP learn by the rate outstar rule on shared weights in every realisation,
        so they have no plastic synapses to probe.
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
    learning: dict | None = None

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

    # -- export ------------------------------------------------------------------------------
    def to_neo(self):
        """The probe as a Neo ``Block`` (the electrophysiology ecosystem's container: Elephant,
        NWB and Spyke Viewer read it). Requires the optional extra ``neurocausal[neo]``.

        Returns
        -------
        neo.Block
            One ``Segment`` holding

            - one ``SpikeTrain`` per neuron of every spiking area (``spikes``), times in s
              (episode time), ``t_start``/``t_stop`` the probe's first and last bin edge,
              annotated ``area`` and ``neuron`` (its index in the area);
            - the population rates as ``AnalogSignal`` (Hz, one per area, ``name`` the area),
              and the rate-level signals (``F1.*`` in rad, the rest dimensionless), sampled
              at the bin centres (``t_start`` the first centre, period the bin width);
            - the phases as one ``Epoch`` (labels their names);
            - with a learning record, ``c``, ``d``, ``w`` of the sampled synapses as three
              multi-channel ``AnalogSignal`` (``learning.c`` ...; ``array_annotations`` pre,
              post, top, random).

            The block's annotations hold the probe's metadata that Neo can store (seed,
            backend, codegen, target, outcome, ...).
        """
        try:
            import neo
            import quantities as pq
        except ImportError as e:   # optional extra
            raise ImportError('Probe.to_neo needs Neo: pip install "neurocausal[neo]"') from e
        meta = {k: v for k, v in self.meta.items() if isinstance(v, (str, int, float, bool)) or v is None}
        block = neo.Block(name=f"neurocausal probe: {self.meta.get('target', '')}", **{k: v for k, v in meta.items()
                                                                                     if v is not None})
        seg = neo.Segment(name="attempt", index=0)
        block.segments.append(seg)
        t0, t1 = float(self.bins[0]), float(self.bins[-1])
        for area, (i, t) in self.spikes.items():
            i, t = np.asarray(i, np.int64), np.asarray(t, float)
            order = np.argsort(i, kind="stable")
            starts = np.searchsorted(i[order], np.arange(self.n_neurons[area] + 1))
            for n in range(self.n_neurons[area]):
                times = np.sort(t[order[starts[n]:starts[n + 1]]])
                seg.spiketrains.append(neo.SpikeTrain(times * pq.s, t_start=t0 * pq.s, t_stop=t1 * pq.s,
                                                      name=f"{area}#{n}", area=area, neuron=n))
        if len(self.bins) > 1:
            width = float(self.bins[1] - self.bins[0])
            c0 = float(self.centres[0])
            for area, r in self.rates.items():
                seg.analogsignals.append(neo.AnalogSignal(np.asarray(r, float)[:, None], units="Hz",
                                                          sampling_period=width * pq.s, t_start=c0 * pq.s,
                                                          name=area, area=area, kind="population rate"))
            for name, x in self.signals.items():
                units = "rad" if name.startswith("F1.setpoint") else "dimensionless"
                seg.analogsignals.append(neo.AnalogSignal(np.asarray(x, float)[:, None], units=units,
                                                          sampling_period=width * pq.s, t_start=c0 * pq.s,
                                                          name=name, area=name.split(".")[0], kind="signal"))
        if self.phases:
            seg.epochs.append(neo.Epoch(times=np.array([p["t_start"] for p in self.phases]) * pq.s,
                                        durations=np.array([p["t_end"] - p["t_start"] for p in self.phases]) * pq.s,
                                        labels=np.array([p["name"] for p in self.phases]), name="phases"))
        L = self.learning
        if L is not None and len(L["t"]) > 1 and len(L["synapse"]):
            ann = {"pre": np.asarray(L["pre"]), "post": np.asarray(L["post"]), "top": np.asarray(L["is_top"]),
                   "random": np.asarray(L["is_random"])}
            for k in ("c", "d", "w"):
                seg.analogsignals.append(neo.AnalogSignal(np.asarray(L[k], float).T, units="dimensionless",
                                                          sampling_period=float(L["meta"]["record_dt_s"]) * pq.s,
                                                          t_start=float(L["t"][0]) * pq.s, name=f"learning.{k}",
                                                          area=L["meta"]["area"], kind="plasticity",
                                                          array_annotations=ann))
        return block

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
                  "meta": self.meta, "learning": None}
        if self.learning is not None:
            from .probe_learning import LEARNING_ARRAYS

            for k in LEARNING_ARRAYS:
                arrays[f"learning_{k}"] = np.asarray(self.learning[k])
            header["learning"] = {k: self.learning[k] for k in ("summary", "ops", "meta")}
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
            if h.get("learning") is not None:
                p.learning = _load_learning(z, h["learning"], path)
        for a, (i, t) in p.spikes.items():
            if i.shape != t.shape or (len(i) and (i.min() < 0 or i.max() >= p.n_neurons[a])):
                raise ParameterError(f"Probe.load_npz.spikes[{a}]", i.shape, "indices within the population")
        for name, arr in list(p.rates.items()) + list(p.signals.items()):
            if arr.shape != (nb,):
                raise ParameterError(f"Probe.load_npz[{name}]", arr.shape, f"shape ({nb},)")
        if p.counts.shape != (int(np.prod(p.grid_shape)) if p.grid_shape else 0,):
            raise ParameterError("Probe.load_npz.counts", p.counts.shape, "one count per grid neuron")
        return p


def _load_learning(z, head: dict, path) -> dict:
    """The learning record of a probe file (`Probe.learning`), its shapes and indices checked."""
    from .probe_learning import LEARNING_ARRAYS

    where = "Probe.load_npz.learning"
    missing = [k for k in LEARNING_ARRAYS if f"learning_{k}" not in z.files]
    if missing or not all(k in head for k in ("summary", "ops", "meta")):
        raise ParameterError(where, f"{path}: missing {missing or 'summary/ops/meta'}", "a complete learning record")
    rec = {k: z[f"learning_{k}"] for k in LEARNING_ARRAYS}
    sizes = {}
    for k, axes in LEARNING_ARRAYS.items():
        if rec[k].ndim != len(axes):
            raise ParameterError(f"{where}.{k}", rec[k].shape, f"axes {axes}")
        for ax, n in zip(axes, rec[k].shape):
            if sizes.setdefault(ax, n) != n:
                raise ParameterError(f"{where}.{k}", rec[k].shape, f"axis {ax} of length {sizes[ax]} (as the others)")
    meta = head["meta"]
    n_pre, n_post = int(meta["n_pre"]), int(meta["n_post"])
    pre, post, syn = (rec[k].astype(np.int64) for k in ("pre", "post", "synapse"))
    if len(syn) and (pre.min() < 0 or pre.max() >= n_pre or post.min() < 0 or post.max() >= n_post
                     or np.any(syn != pre * n_post + post)):
        raise ParameterError(f"{where}.synapse", syn[:5].tolist(),
                             f"pre * {n_post} + post, pre < {n_pre}, post < {n_post}")
    mon = rec["monitor_synapse"].astype(np.int64)
    if len(mon) and (mon.min() < 0 or mon.max() >= n_pre * n_post):
        raise ParameterError(f"{where}.monitor_synapse", mon[:5].tolist(), f"indices < {n_pre * n_post}")
    summ = head["summary"]
    if not (0 <= summ["n_changed"] <= summ["n_synapses"] and summ["max_abs_dw"] <= summ["total_abs_dw"] + 1e-12):
        raise ParameterError(f"{where}.summary", summ, "0 <= n_changed <= n_synapses, max_abs_dw <= total_abs_dw")
    for k in ("pre", "post", "synapse", "monitor_synapse"):
        rec[k] = rec[k].astype(np.int64)
    for k in ("is_top", "is_random"):
        rec[k] = rec[k].astype(bool)
    rec.update(summary=summ, ops=head["ops"], meta=meta)
    return rec


def _json_default(o):
    # metadata is descriptive: anything else is written as its string
    return json_default(o, fallback=str)


# ---------------------------------------------------------------------------------------------
# running a probed attempt
# ---------------------------------------------------------------------------------------------

def probe_attempt(agent, world, target: str, *, learn: bool = False, explore: bool = False,
                  switch_backend: bool = True, codegen: str | None = None, bin_s: float = 0.01,
                  recognition=None, tail: float = 0.3, learning=None, **attempt_kw) -> Probe:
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
    learning : bool or LearningRecorder, optional
        Probe the learning (`Probe.learning`, `neurocausal.probe_learning`): c, d and w of
        the 20 synapses with the largest :math:`|\\Delta w|` and of a fixed random sample of
        20, and the attempt's weight change. Default: when ``learn`` and V1 -> F2/F4 learns
        by R-STDP in the spiking network (``learning_rule="r-stdp"``); ``True`` asks for it
        (`ParameterError` without plastic synapses); a `LearningRecorder` sets the sample.
        Its runs (the reward window at the touch) add their V1, F2/F4 and F2/F4-inh spikes
        to the probe, at their episode time.

    Notes
    -----
    The attempt is a real one: it draws from the agent's random streams; with ``learn=False``
    (the default) it changes no counter and no weight.
    Switching a spiking agent's codegen rebuilds its spiking map, whose run counter (and so
    its later spike seeds) restarts.
    """
    check_positive("probe_attempt.bin_s", bin_s)
    brain = agent.brain
    with _on_spiking(brain, codegen, switch_backend, "probe_attempt.agent"):
        spk = brain.realisation["F2/F4"]
        spk = getattr(spk, "shared", spk)   # a learner's view of a shared network (neurocausal.grasp)
        recorder = _learning_recorder(learning, learn, spk)
        with spk.recording(learning=recorder) as recs:
            ep = agent.attempt_touch(world, target, learn=learn, explore=explore, **attempt_kw)
        r = None
        if recognition is not None and ep.outcome != "PHYSICS_ERROR":
            r = observe_episode(recognition, ep, tail=tail)
        return _build_probe(agent, ep, spk, recs, bin_s, recognition=r, recorder=recorder)


@contextlib.contextmanager
def _on_spiking(brain, codegen, switch_backend: bool, where: str):
    """Run the block with ``brain`` on the spiking realisation (target ``codegen``, default
    its own), switching it there and back when needed (weights are shared)."""
    orig_backend, orig_codegen = brain.backend, brain.config.codegen
    cur_codegen = getattr(brain.realisation.get("F2/F4"), "codegen", orig_codegen)
    want = codegen or cur_codegen
    if orig_backend != "spiking" and not switch_backend:
        raise ParameterError(where, f"backend={orig_backend!r}",
                             "an agent on the spiking backend (or switch_backend=True)")
    switched = orig_backend != "spiking" or want != cur_codegen
    if switched:
        brain.set_backend("spiking", codegen=want)
    try:
        yield
    finally:
        if switched:
            if orig_backend == "spiking":
                brain.set_backend("spiking", codegen=cur_codegen)
            else:
                brain.set_backend(orig_backend)


F5_STAGES = ("F5.0", "F5.1")   # the perturbation map's serial stages (circuits/f5.py), each a SpikingMap


def probe_grasp_attempt(learner, world, target: str = "tube", *, learn: bool = False, explore: bool = False,
                        switch_backend: bool = True, codegen: str | None = None, bin_s: float = 0.01,
                        **attempt_kw) -> Probe:
    """Run one reach-to-grasp attempt (stage 2, thesis §4.3) through the spiking realisation
    and record F2/F4 and both F5 perturbation stages.

    Besides the areas of `probe_attempt`, the probe holds for each stage ``s`` of
    `F5_STAGES` its input population ``"s-in"`` (the goal context, and for F5.1 the first
    component, as Poisson spikes), its LIF output ``"s"`` and its inhibitory pool
    ``"s-inh"``. F5's stages run in series inside the planning window (phase
    ``plan_perturbation``, ``-window .. 0``), each for its own window: their spikes are placed
    on that window (``meta["f5"]`` gives each stage's run durations). F5 learns by the rate
    outstar rule on its shared weights (no plastic synapses): a grasp probe has no learning
    record.

    Parameters
    ----------
    learner : neurocausal.grasp.GraspLearner
    world, target, learn, explore, switch_backend, codegen, bin_s
        As `probe_attempt`; other keywords go to `GraspLearner.attempt_grasp`.
    """
    check_positive("probe_grasp_attempt.bin_s", bin_s)
    brain = learner.brain
    with _on_spiking(brain, codegen, switch_backend, "probe_grasp_attempt.learner"):
        nets = {a: getattr(brain.realisation[a], "shared", brain.realisation[a]) for a in ("F2/F4",) + F5_STAGES}
        distinct = list({id(n): n for n in nets.values()}.values())
        with contextlib.ExitStack() as stack:
            recs = {id(n): stack.enter_context(n.recording()) for n in distinct}
            ep = learner.attempt_grasp(world, target, learn=learn, explore=explore, **attempt_kw)
        spk = nets["F2/F4"]
        pr = _build_probe(learner.agent, ep, spk, recs[id(spk)], bin_s)
        # the runs of a network shared by several stages alternate between them in series
        per = {}
        for a in F5_STAGES:
            per.setdefault(id(nets[a]), []).append(a)
        f5_meta = {}
        for key, areas in per.items():
            for k, a in enumerate(areas):
                mine = recs[key][k::len(areas)]
                f5_meta[a] = {"runs": len(mine), "durations_s": [float(r["duration"]) for r in mine]}
                for g, suffix in (("inp", "-in"), ("out", ""), ("inh", "-inh")):
                    area = a + suffix
                    n = int(getattr(nets[a], g).N)
                    i = np.concatenate([r[g]["i"] for r in mine]).astype(np.int64) if mine else np.zeros(0, np.int64)
                    t = (np.concatenate([r[g]["t"] for r in mine]) + float(pr.bins[0])) if mine else np.zeros(0)
                    t = np.minimum(t, float(pr.bins[-1]))
                    pr.spikes[area], pr.n_neurons[area] = (i, t), n
                    pr.rates[area] = np.histogram(t, bins=pr.bins)[0] / (n * np.diff(pr.bins))
        pr.meta.update(f5=f5_meta, plan=ep.plan, stage=ep.stage)
        return pr


def _learning_recorder(learning, learn: bool, spk):
    """The `LearningRecorder` of a probed attempt (see `probe_attempt`), or None."""
    from .probe_learning import LearningRecorder

    plastic = getattr(spk, "plasticity", None) is not None
    if isinstance(learning, LearningRecorder):
        rec = learning
    elif learning is None:
        rec = LearningRecorder() if (learn and plastic) else None
    elif learning is True:
        rec = LearningRecorder()
    elif learning is False:
        rec = None
    else:
        raise ParameterError("probe_attempt.learning", learning, "None, a bool or a LearningRecorder")
    if rec is not None and not plastic:
        raise ParameterError("probe_attempt.learning", learning,
                             "a spiking F2/F4 with R-STDP (make_touch_agent(..., learning_rule='r-stdp'))")
    return rec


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


def _build_probe(agent, ep, spk, recs, bin_s: float, recognition=None, recorder=None) -> Probe:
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
    # the planning window is the first run, unless the map was silent (no planning run); the
    # later runs (R-STDP's reward window at the touch) are placed by the learning recorder
    silent = bool(plan[0].detail.get("silent")) if plan else not recs
    rec = recs[0] if recs and not silent else None
    later = [(r, t0) for r, t0 in (recorder.runs() if recorder is not None else []) if r is not rec]
    for r, t0 in later:
        t_end = max(t_end, t0 + r["duration"])
    n_bins = max(1, int(np.ceil((t_end - t_plan) / bin_s - 1e-9)))
    bins = t_plan + bin_s * np.arange(n_bins + 1)
    centres = 0.5 * (bins[1:] + bins[:-1])
    spikes, n_neurons, rates = {}, {}, {}
    plastic = getattr(spk, "teach", None) is not None
    for area in SPIKING_AREAS + ((PROPRIOCEPTIVE_AREA,) if plastic else ()):
        g = _GROUP[area]
        n = int(getattr(spk, g).N)
        # the run's own clock starts at 0; the planning window ends at movement onset
        parts = [] if rec is None or g not in rec else [(rec[g]["i"], rec[g]["t"] - rec["duration"])]
        parts += [(r[g]["i"], r[g]["t"] + t0) for r, t0 in later if g in r]
        i = np.concatenate([p[0] for p in parts]).astype(np.int64) if parts else np.zeros(0, np.int64)
        t = np.concatenate([p[1] for p in parts]).astype(float) if parts else np.zeros(0)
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
            "input_rates_hz_max": float(rec["rates_hz"].max()) if rec is not None else 0.0,
            "learning_rule": brain.f2f4.params.learning_rule}
    if rec_meta is not None:
        meta["recognition"] = rec_meta
    goal, exe = _goals(ep)
    return Probe(spikes=spikes, n_neurons=n_neurons, bins=bins, rates=rates, signals=signals, phases=phases,
                 lf_nodes=lf_nodes, counts=counts, grid_shape=tuple(code.shape), grid_low=np.asarray(code.low, float),
                 grid_high=np.asarray(code.high, float), goal=goal, executed_goal=exe, meta=meta, episode=ep,
                 learning=recorder.finish(spk) if recorder is not None else None)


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
                          plot_learning, plot_raster, plot_rates, plot_recognition, plot_snapshot, plot_wiring)
