"""Spiking realisation of a `PopulationMap` in brian2 (the model; `RateMap` is its twin).

Poisson input neurons (rate ``max_rate * a_i``) -> LIF output neurons through synapses holding
``m.weights`` -> an inhibitory pool that every output spike excites and that inhibits every
output neuron (winner-take-all). Decoded from spike counts over a window.

The network runs on its own dynamics (issue 19, item 4): the feedforward efficacy is a
structural constant of the map with multiplicative synaptic scaling (it follows the weights,
never the input), and the competition is the inhibitory pool's; nothing is taken from the
rate twin at run time (`neurocausal.projection.SpikingParams`).

Performance rules (DESIGN "Measured pitfalls"): one explicit `brian2.Network` per instance,
built once and reused across trials; explicit namespace; no ``from brian2 import *``;
weights written in place (``syn.w_[:] = ...``) only when ``m.weights`` changed; state reset
in place instead of store/restore (restore would revert the weights); spike counts kept in a
neuron variable (no monitor that grows); brian2's per-run full ``gc.collect()`` replaced by
a youngest-generation collection during our runs (`neurocausal.backends.simulator.quick_gc`,
the one gc policy of every network); code objects kept from the first run (see
``reuse_code``). Maps shared by several learners are cached by the process's `Simulator`
(`neurocausal.backends.shared`).
"""
from __future__ import annotations

import contextlib
import gc
import logging

import numpy as np

import brian2 as b2

from ..errors import ParameterError, check_positive
from ..plasticity import RewardModulatedSTDP
from ..projection import PopulationMap
from ..versions import versions
from .simulator import keep_code_objects, keep_queue, quick_gc


class _OneDopamineWriter(logging.Filter):
    """Drops brian2's "order of execution" warning for the VTA -> plastic synapse projection
    only (`dopamine_synapses`, whose code updates the target synapse's ``w``, ``c`` and ``d``):
    each plastic synapse there is written by the one VTA neuron of its map, so the order of
    the writes cannot matter (docs/notes/2026-12-17-rstdp.md). Brian2 would print it once per
    plastic network, hundreds of times in a study log. Every other warning passes."""

    def filter(self, record: logging.LogRecord) -> bool:
        msg = record.getMessage()
        return not ("order of execution" in msg and "d_post" in msg and "w_post" in msg)


logging.getLogger("brian2.codegen.generators.base").addFilter(_OneDopamineWriter())

# A realisation that is replaced before it ever ran (a brain switched to shared networks, an
# agent loaded onto another backend) leaves brian2 objects that were never in a network:
# brian2 warns about each when it is collected. Expected here, and only this warning is
# silenced (issue 20: 24 such lines after a probe).
b2.BrianLogger.suppress_name("unused_brian_object")

__all__ = ["SpikingMap", "bump_mass", "poisson_trains", "plastic_synapses", "catch_up_synapses", "deliver_dopamine", "dopamine_synapses",
           "distal_reward_network", "network_sizes", "CODEGEN_TARGETS"]

CODEGEN_TARGETS = ("cython", "numpy")

_OUT_EQS = """
dv/dt = (-v - gi) / tau_m : 1 (unless refractory)
dgi/dt = -gi / tau_inh : 1
nspk : 1
"""


def _run_seed(seed: int, k: int) -> int:
    # Seed of the k-th run: same (seed, k), same spikes, independent of other instances.
    return int(np.random.SeedSequence([seed, k]).generate_state(1, dtype=np.uint32)[0] >> 1)


def poisson_trains(rates, dt: float, n_steps: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """Spike trains of independent Bernoulli neurons: neuron ``i`` spikes at each of
    ``n_steps`` steps with probability ``rates[i] * dt`` (brian2's PoissonGroup process).

    Drawn as the count of each neuron, Binomial(n_steps, p_i), and its spike steps, a uniform
    subset of that size: the same law as a draw per step, at a cost in the number of spikes
    instead of neurons x steps.

    Returns
    -------
    (indices, steps) : int arrays, sorted by step then neuron (a SpikeGeneratorGroup's order)
    """
    p = np.asarray(rates, dtype=float) * float(dt)
    if p.ndim != 1 or not np.all(np.isfinite(p)) or p.min(initial=0.0) < 0 or p.max(initial=0.0) > 1:
        raise ParameterError("poisson_trains.rates", "rates * dt outside [0, 1]", "rates in [0, 1 / dt] Hz")
    counts = rng.binomial(int(n_steps), p)
    idx = np.repeat(np.arange(p.size), counts)
    steps = np.empty(idx.size, dtype=np.int64)
    at = 0
    for i in np.flatnonzero(counts):
        c = counts[i]
        steps[at:at + c] = rng.choice(n_steps, size=c, replace=False)
        at += c
    order = np.lexsort((idx, steps))
    return idx[order], steps[order]


def plastic_synapses(source, target, rule: RewardModulatedSTDP, *, transmit: str = "", name: str | None = None,
                     dt: float | None = None, clock=None) -> "b2.Synapses":
    """brian2 ``Synapses`` implementing `RewardModulatedSTDP` (not yet connected).

    Parameters
    ----------
    source, target : brian2 groups
    rule : RewardModulatedSTDP
    transmit : str
        Extra ``on_pre`` statement for transmission, e.g. ``"v_post += g * w"``.
    dt : float, s, optional
        Clock of the synapses (defaults to brian2's default clock).
    clock : brian2.Clock, optional
        A clock shared with other objects (instead of ``dt``).

    Pass ``rule.namespace()`` to the network's ``run``. Dopamine is delivered between runs by
    `deliver_dopamine`; read weights after `catch_up_synapses`.
    """
    kw = _clock_kw(dt, clock)
    if name is not None:
        kw["name"] = name
    model = rule.model()
    if transmit and "g :" not in model and "g * w" in transmit:
        model += "\ng : 1 (shared)"
    return b2.Synapses(source, target, model=model, on_pre=rule.on_pre(transmit), on_post=rule.on_post(), **kw)


def _clock_kw(dt, clock) -> dict:
    if clock is not None:
        return {"clock": clock}
    return {"dt": dt * b2.second} if dt is not None else {}


def _state(syn) -> dict:
    return {k: np.asarray(getattr(syn, k + "_")[:], dtype=float) for k in RewardModulatedSTDP.STATE + ("tlast",)}


def _state_views(syn) -> dict:
    # the synapses' own arrays (brian2's runtime device holds them; the code objects read
    # them in place): a catch-up writes into them without a copy of 6 x 2.6 M floats
    return {k: syn.variables[k].get_value() for k in RewardModulatedSTDP.STATE + ("tlast",)}


def catch_up_synapses(syn, rule: RewardModulatedSTDP, t: float) -> dict:
    """Integrate every synapse of ``syn`` exactly to time ``t`` and write it back.

    Parameters
    ----------
    syn : brian2.Synapses
        Built by `plastic_synapses` (holds ``w, c, d, apre, apost, tlast``).
    rule : neurocausal.plasticity.RewardModulatedSTDP
    t : float
        s.

    Returns
    -------
    dict
        The state (arrays ``w, c, d, apre, apost, tlast``), see `RewardModulatedSTDP.catch_up`:
        the synapses' own arrays, valid until the network runs again (copy what you keep).
    """
    return rule.catch_up(_state_views(syn), float(t))


def deliver_dopamine(syn, rule: RewardModulatedSTDP, t: float, amount: float) -> None:
    """A dopamine pulse at time ``t``: catch up, then ``d += amount`` on every synapse.

    Parameters
    ----------
    syn : brian2.Synapses
    rule : neurocausal.plasticity.RewardModulatedSTDP
    t : float
        s.
    amount : float
        The pulse (signed), e.g. the VTA's error.
    """
    amount = float(amount)
    if not np.isfinite(amount):
        raise ParameterError("deliver_dopamine.amount", amount, "a finite number")
    catch_up_synapses(syn, rule, t)["d"][...] += amount


def bump_mass(code) -> float:
    """Summed activity of a population code's bump at the centre of its range (``S`` of
    `neurocausal.projection.SpikingParams`): the input a map's jump is scaled for.

    Parameters
    ----------
    code : PopulationCode, GridCode, a conjunctive code (``codes``: the product of theirs) or
        a code with an extra block (``base`` and ``extra_mass``: the sum)

    Returns
    -------
    float
    """
    if hasattr(code, "codes"):
        return float(np.prod([bump_mass(c) for c in code.codes]))
    if hasattr(code, "base") and hasattr(code, "extra_mass"):   # an input code with an extra block
        return bump_mass(code.base) + float(code.extra_mass)
    low, high = np.asarray(code.low, dtype=float), np.asarray(code.high, dtype=float)
    centre = (low + high) / 2
    a = code.encode(centre if centre.ndim else float(centre))
    s = float(np.sum(a))
    if not np.isfinite(s) or s <= 0:
        raise ParameterError("bump_mass.code", code, "a population code whose bump has positive activity")
    return s


def dopamine_synapses(vta, syn, rule: RewardModulatedSTDP, *, release: float = 1.0, name: str | None = None,
                      dt: float | None = None, clock=None) -> "b2.Synapses":
    """The VTA's projection onto plastic synapses: dopamine delivered *inside* the network.

    Every spike of ``vta`` releases ``release`` into the dopamine trace d of every synapse
    of ``syn`` at the time of the spike (brian2's Izhikevich 2007 example: a ``Synapses``
    whose targets are synapses), after integrating that synapse exactly to now
    (`RewardModulatedSTDP.on_dopamine`). A graded reward is a release of another size
    (``proj.da = x``) or a burst of several spikes.

    Parameters
    ----------
    vta : brian2 group with spikes (e.g. a ``SpikeGeneratorGroup``: the reward's times)
    syn : brian2.Synapses built by `plastic_synapses`
    rule : RewardModulatedSTDP
    release : float
        ``da``, the dopamine added per VTA spike (signed: a negative release is a dip).
    dt : float, s, optional

    Returns
    -------
    brian2.Synapses
        Connected (every VTA neuron to every synapse); add it to the network that holds
        ``syn`` and run with ``rule.namespace()``.
    """
    release = float(release)
    if not np.isfinite(release):
        raise ParameterError("dopamine_synapses.release", release, "a finite number")
    kw = _clock_kw(dt, clock)
    if name is not None:
        kw["name"] = name
    proj = b2.Synapses(vta, syn, model="da : 1 (shared)", on_pre=rule.on_dopamine(), **kw)
    proj.connect()
    proj.da = release
    return proj


def distal_reward_network(rule: RewardModulatedSTDP, pairs, delay: float, *, n: int = 10, lag: float = 0.005,
                          release: float = 1.0, horizon: float = 3.0, dt: float = 5e-4, codegen: str = "numpy",
                          t_pair: float = 0.1, background: float = 0.0, trials: int = 1, seed: int = 0) -> dict:
    """Izhikevich's distal-reward experiment in one brian2 network.

    ``n`` pre and ``n`` post neurons, all-to-all plastic synapses (`plastic_synapses`, no
    transmission: the spikes are imposed). In each of ``trials`` trials, at ``t_pair`` from
    the trial's start each ``(i, j, sign)`` of ``pairs`` fires pre ``i`` and post ``j``
    ``lag`` apart (pre first when ``sign > 0``), the pairs 500 ms apart; ``delay`` s after
    the trial's *last* pairing one VTA spike releases ``release`` into every synapse
    (`dopamine_synapses`); the next trial starts 1 s after the release; the weights are read
    ``horizon`` s after the last release. With ``background`` > 0 Hz every neuron also fires
    Poisson spikes at that rate throughout (`poisson_trains`, drawn from ``seed``): chance
    pairings then make eligibility too, and only the reward's timing singles out the paired
    synapses (Izhikevich 2007, fig 1).

    Returns
    -------
    dict
        ``c`` (eligibility at the last release), ``dw`` (weight change over the run), both
        (n, n) indexed (pre, post); ``t_release`` (s, the release times).
    """
    from ..errors import check_int

    delay = check_positive("distal_reward_network.delay", delay, allow_zero=True)
    horizon = check_positive("distal_reward_network.horizon", horizon)
    background = check_positive("distal_reward_network.background", background, allow_zero=True)
    trials = check_int("distal_reward_network.trials", trials, low=1)
    if codegen not in CODEGEN_TARGETS:
        raise ParameterError("distal_reward_network.codegen", codegen, f"one of {CODEGEN_TARGETS}")
    pairs = [(int(i), int(j), float(sg)) for i, j, sg in pairs]
    if not pairs or any(not (0 <= i < n and 0 <= j < n) or sg == 0 for i, j, sg in pairs):
        raise ParameterError("distal_reward_network.pairs", pairs, f"(pre, post, sign) with indices < {n}, sign != 0")
    step = lambda t: np.round(np.asarray(t, dtype=float) / dt) * dt  # noqa: E731  (times on the clock)
    in_trial = t_pair + 0.5 * (len(pairs) - 1) + lag + delay      # release, from a trial's start
    period = in_trial + 1.0
    pi, pt, qi, qt = [], [], [], []
    for k in range(trials):
        for m, (i, j, sg) in enumerate(pairs):
            t0 = k * period + t_pair + 0.5 * m
            pi.append(i)
            qi.append(j)
            pt.append(t0 if sg > 0 else t0 + lag)
            qt.append(t0 + lag if sg > 0 else t0)
    t_release = step(np.arange(trials) * period + in_trial)
    if background > 0:
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 19]))
        n_steps = int(np.ceil((t_release[-1] + horizon) / dt))
        for ids, ts in ((pi, pt), (qi, qt)):
            bi, bs = poisson_trains(np.full(n, background), dt, n_steps, rng)
            ids.extend(bi.tolist())
            ts.extend((bs * dt).tolist())

    def unique(ids, ts):   # one spike per neuron and step (a SpikeGeneratorGroup's rule)
        k = np.unique(np.stack([np.asarray(ids, dtype=float), np.round(np.asarray(ts) / dt)]), axis=1)
        return k[0].astype(int), k[1] * dt

    pi, pt = unique(pi, pt)
    qi, qt = unique(qi, qt)
    prev = b2.prefs.codegen.target
    b2.prefs.codegen.target = codegen
    try:
        ddt = dt * b2.second
        pre = b2.SpikeGeneratorGroup(n, pi, step(pt) * b2.second, dt=ddt)
        post = b2.SpikeGeneratorGroup(n, qi, step(qt) * b2.second, dt=ddt)
        vta = b2.SpikeGeneratorGroup(1, np.zeros(trials, dtype=int), t_release * b2.second, dt=ddt)
        syn = plastic_synapses(pre, post, rule, dt=dt)
        syn.connect()
        syn.w = rule.w_max / 2
        da = dopamine_synapses(vta, syn, rule, release=release, dt=dt)
        net = b2.Network(pre, post, vta, syn, da)
        ns = rule.namespace()
        with quick_gc():
            net.run((t_release[-1] - dt / 2) * b2.second, namespace=ns)
            # the eligibility at the release (integrated on a copy: the network is untouched)
            c = rule.catch_up(_state(syn), float(t_release[-1]))["c"].copy()
            net.run((horizon + dt / 2) * b2.second, namespace=ns)
        st = catch_up_synapses(syn, rule, float(net.t_))
    finally:
        b2.prefs.codegen.target = prev
    i, j = np.asarray(syn.i[:]), np.asarray(syn.j[:])
    C, DW = np.zeros((n, n)), np.zeros((n, n))
    C[i, j], DW[i, j] = c, st["w"] - rule.w_max / 2
    return {"c": C, "dw": DW, "t_release": t_release.tolist()}


def network_sizes(net) -> dict:
    """Neurons and synapses of any brian2 ``Network`` (the recognition pathway, dlPFC), per
    object name: ``{"neurons": {name: N}, "synapses": {name: n}, "neurons_total",
    "synapses_total"}`` (monitors are not counted)."""
    neurons, synapses = {}, {}
    for obj in net.objects:
        if isinstance(obj, b2.Synapses):
            synapses[obj.name] = int(len(obj))
        elif isinstance(obj, (b2.NeuronGroup, b2.SpikeGeneratorGroup, b2.PoissonGroup)):
            neurons[obj.name] = int(obj.N)
    return {"neurons": neurons, "synapses": synapses, "neurons_total": sum(neurons.values()),
            "synapses_total": sum(synapses.values())}


def _monitor(cls, name: str, *args, **kw):
    """A brian2 monitor called ``name`` (``name*``, brian2's unique variant, when an earlier
    monitor of that name is not yet collected)."""
    try:
        return cls(*args, name=name, **kw)
    except ValueError:
        gc.collect()
        try:
            return cls(*args, name=name, **kw)
        except ValueError:
            return cls(*args, name=name + "*", **kw)


POPMAP_UID = "popmap"   # the names of every SpikingMap's brian2 objects end with it


class SpikingMap:
    """Run a `PopulationMap` as a spiking network (brian2).

    Parameters
    ----------
    m : PopulationMap
        Its ``weights`` are written into the synapses before a run whenever they changed,
        and (with ``plasticity``) written back after it, so `RateMap` sees learned weights.
    seed : int
        Seed of this instance: the k-th run draws its input trains from (seed, k),
        so two instances with the same seed give the same counts run for run.
    codegen : {"cython", "numpy"}
        brian2 code generation target. Cython compiles once per machine (about a minute
        cold) and runs about 5x faster.
    window : float, s
        Default duration of a run (the 200 ms planning window).
    plasticity : RewardModulatedSTDP, optional
        Makes the feedforward synapses plastic (eligibility and dopamine traces). Deliver
        rewards with `deliver_dopamine` between runs.
    reuse_code : bool
        Keep brian2's code objects from the first run instead of regenerating them at
        every run (default True; about halves the cost of a window; results identical).

    Examples
    --------
    >>> spk = SpikingMap(m, seed=1, codegen="numpy")          # doctest: +SKIP
    >>> counts = spk.run(m.pre.encode([0.2, -0.4]))           # doctest: +SKIP
    >>> m.post.decode(counts)                                 # doctest: +SKIP
    """
    _state = ("seed", "window", "n_runs")   # persisted by neurocausal.agentfile (its map is its owner's)

    realisation = "spiking"

    def __init__(self, m: PopulationMap, seed: int = 0, codegen: str = "cython", window: float = 0.2,
                 plasticity: RewardModulatedSTDP | None = None, reuse_code: bool = True, teach_jump: float = 2.0):
        if not isinstance(m, PopulationMap):
            raise ParameterError("SpikingMap.m", m, "a PopulationMap")
        if codegen not in CODEGEN_TARGETS:
            raise ParameterError("SpikingMap.codegen", codegen, f"one of {CODEGEN_TARGETS}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError("SpikingMap.seed", seed, "a non-negative integer")
        if plasticity is not None and not isinstance(plasticity, RewardModulatedSTDP):
            raise ParameterError("SpikingMap.plasticity", plasticity, "None or a RewardModulatedSTDP")
        self.map, self.seed, self.codegen = m, int(seed), codegen
        self.window = check_positive("SpikingMap.window", window)
        self.plasticity = plasticity
        self.teach_jump = check_positive("SpikingMap.teach_jump", teach_jump)
        self.reuse_code = bool(reuse_code)
        self.n_runs = 0
        prev = b2.prefs.codegen.target
        b2.prefs.codegen.target = codegen  # synapse creation runs generated code too
        try:
            self._build()
        finally:
            b2.prefs.codegen.target = prev

    # -- construction ----------------------------------------------------------------------
    def _build(self) -> None:
        m, p = self.map, self.map.spiking
        dt = p.dt * b2.second
        n_pre, n_post = m.n_pre, m.n_post
        # One set of names for every map: brian2 writes object names into the generated code,
        # so names that never change let every map of the same structure (sizes are run-time
        # values) use one compiled Cython module, in this process and the next. brian2 wants
        # names unique only within a Network, and each map owns its own. (Names from an
        # instance counter made every new plastic network compile anew: 15 per causative
        # learner, several minutes per seed and condition.)
        uid = POPMAP_UID
        self.namespace = {
            "tau_m": p.tau_m * b2.second,
            "tau_inh": p.tau_inh * b2.second,
        }
        # Jump per unit scaled weight (`SpikingParams`): the free membrane of a neuron whose
        # normalised drive (w_hat a) / S is u sits at u / drive_threshold. A structural
        # constant of the map (its codes and parameters), never recomputed from an input.
        self.bump_mass = bump_mass(m.pre)
        self._j = 1.0 / (p.drive_threshold * self.bump_mass * p.max_rate * p.tau_m)
        # The input layer is a Poisson process drawn in numpy (`poisson_trains`) and played
        # by a SpikeGeneratorGroup: a PoissonGroup draws a random number per neuron per step,
        # 8192 x 1000 of them per window for F5's conjunctive maps, where a population code
        # drives about 130 inputs (70 % of a window's cost, measured); the trains have the
        # same law (Bernoulli with p = rate * dt at every step).
        # One clock for every object of the network: brian2 then steps them in its
        # single-clock loop (with a clock per object it looks for the next clocks at every
        # step); the same dt, so the same dynamics.
        self.clock = clk = b2.Clock(dt, name=f"clock_{uid}")
        self.inp = b2.SpikeGeneratorGroup(n_pre, np.zeros(0, dtype=int), np.zeros(0) * b2.second, clock=clk,
                                          name=f"inp_{uid}")
        # The output neurons and the inhibitory pool are one NeuronGroup (`out` and `inh` are
        # its two subgroups) and their two all-to-all projections one Synapses (`wta`): the
        # same equations and jumps as two groups and two projections (the pool's gi stays 0,
        # nothing projects there), with half the objects brian2 steps through at every dt
        # (its per-step Python overhead dominated a window; counts checked bit-identical).
        self.neurons = b2.NeuronGroup(n_post + p.n_inh, _OUT_EQS, threshold="v > 1", reset="v = 0\nnspk += 1",
                                      refractory=p.refractory * b2.second, method="exponential_euler", clock=clk,
                                      name=f"out_{uid}")
        self.out, self.inh = self.neurons[:n_post], self.neurons[n_post:]
        if self.plasticity is None:
            self.syn = b2.Synapses(self.inp, self.out, model="w : 1\ng : 1 (shared)", on_pre="v_post += g * w",
                                   clock=clk, name=f"ff_{uid}")
        else:
            self.syn = plastic_synapses(self.inp, self.out, self.plasticity, transmit="v_post += g * w",
                                        name=f"ff_{uid}", clock=clk)
            self.namespace.update(self.plasticity.namespace())
        # i-major order, so the synapse array is W.T.ravel() (W is (n_post, n_pre)).
        self.syn.connect(i=np.repeat(np.arange(n_pre), n_post), j=np.tile(np.arange(n_post), n_pre))
        # E -> I (every output neuron excites every pool neuron by j_ei) and I -> E (every pool
        # neuron adds j_ie to every output neuron's gi)
        self.wta = b2.Synapses(self.neurons, self.neurons, model="jv : 1 (constant)\njg : 1 (constant)",
                               on_pre="v_post += jv\ngi_post += jg", clock=clk, name=f"wta_{uid}")
        exc, inh = np.arange(n_post), n_post + np.arange(p.n_inh)
        self.wta.connect(i=np.concatenate([np.repeat(exc, p.n_inh), np.repeat(inh, n_post)]),
                         j=np.concatenate([np.tile(inh, n_post), np.tile(exc, p.n_inh)]))
        n_ei = n_post * p.n_inh
        self.wta.jv_[:] = np.r_[np.full(n_ei, p.j_ei), np.zeros(n_ei)]
        self.wta.jg_[:] = np.r_[np.zeros(n_ei), np.full(n_ei, p.j_ie)]
        self._capacity = 0      # length of the input's spike arrays (`_set_input`)
        self.net = b2.Network(self.inp, self.neurons, self.syn, self.wta, name=f"net_{uid}")
        self.teach = self.vta = None
        if self.plasticity is not None:
            # Learning in spikes (issue 19, item 1): a proprioceptive population over the
            # output's code (one neuron per output neuron, one-to-one, ``teach_jump`` per
            # spike: the posture drives its F2/F4 neurons), and the VTA, whose spikes release
            # dopamine into every plastic synapse (`dopamine_synapses`). Silent outside
            # `reward_window`.
            self.teach = b2.SpikeGeneratorGroup(n_post, np.zeros(0, dtype=int), np.zeros(0) * b2.second, clock=clk,
                                                name=f"teach_{uid}")
            self.teach_syn = b2.Synapses(self.teach, self.out, model="jt : 1 (shared, constant)",
                                         on_pre="v_post += jt", clock=clk, name=f"teachsyn_{uid}")
            self.teach_syn.connect(j="i")
            self.teach_syn.jt = self.teach_jump
            # one VTA spike, always (its arrays keep their size for the frozen code objects):
            # at t = 0 with release 0 until a reward moves it
            self.vta = b2.SpikeGeneratorGroup(1, np.zeros(1, dtype=int), np.zeros(1) * b2.second, clock=clk,
                                              name=f"vta_{uid}")
            self.vta_syn = dopamine_synapses(self.vta, self.syn, self.plasticity, release=0.0, clock=clk,
                                             name=f"da_{uid}")
            self._teach_capacity = 0
            self.net.add(self.teach, self.teach_syn, self.vta, self.vta_syn)
            # the teaching objects take part only in a reward window (outside one the
            # proprioceptive population and the VTA are silent): inactive, brian2 skips them
            self._teaching = (self.teach, self.teach_syn, self.vta, self.vta_syn)
        self._w_written = None
        self._write_weights()

    def _write_weights(self) -> None:
        W = self.map.weights
        if self._w_written is not None and np.array_equal(W, self._w_written):
            return
        flat = W.T.ravel()   # synapse k = i * n_post + j (i-major)
        self.syn.w_[:] = flat
        self._w_written, self._w_flat = W.copy(), flat
        # the network's code clips every update to [0, w_max]: once the written weights are
        # in bounds they stay so, and a catch-up need only check what it moves
        self._w_bounded = self.plasticity is not None and bool(
            not W.size or (W.min() >= 0.0 and W.max() <= self.plasticity.w_max))
        # Synaptic scaling (`SpikingParams`): efficacies in units of a fully learned synapse,
        # all scaled down together once the strongest passes it; it follows learning (a
        # weight change), not the input.
        w_top = float(W.max()) if W.size else 0.0
        self.syn.g = self._j / max(w_top, self.map.spiking.w_ref)

    # -- running ---------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Network time in seconds."""
        return float(self.net.t_)

    def run(self, pre_activity, duration: float | None = None, record: bool = False) -> np.ndarray:
        """Spike counts of the post neurons over one window, shape (n_post,).

        Parameters
        ----------
        pre_activity : array_like (n_pre,), in [0, 1]
            Scaled to Poisson rates ``max_rate * pre_activity``.
        duration : float, s, optional
            Defaults to ``window``.
        record : bool
            Opt-in (probes): record the spikes of ``inp``, ``out`` and ``inh`` (and with
            plasticity ``teach``, the proprioceptive population) during this run only, into
            `last_record`. Monitors are added for this run and removed afterwards (no
            monitor grows across runs); the counts are identical to an
            unrecorded run (monitors draw no random numbers). Runs inside `recording` record
            too.

        The membrane state is reset at the start of each run, so runs are independent
        trials (plastic traces, by contrast, carry over: they are the memory of the rule).
        """
        dur = self.window if duration is None else check_positive("SpikingMap.run.duration", duration)
        a = self.map.check_pre_activity(pre_activity)
        self._write_weights()
        p = self.map.spiking
        self._set_input(a * p.max_rate, int(round(dur / p.dt)))
        self.neurons.v_[:] = 0.0
        self.neurons.gi_[:] = 0.0
        self.neurons.nspk_[:] = 0.0
        prev = b2.prefs.codegen.target
        b2.prefs.codegen.target = self.codegen
        record = record or self._recordings is not None
        if self.plasticity is not None:   # a plan window makes eligibility only with recall_eligibility
            self.syn.stdp_off = 0.0 if self._teach_rates is not None or self.plasticity.recall_eligibility else 1.0
            for obj in self._teaching:
                obj.active = self._teach_rates is not None
        mons = self._add_monitors() if record else None
        t0 = self.t
        try:
            with quick_gc():
                self.net.run(dur * b2.second, namespace=self.namespace)
        finally:
            b2.prefs.codegen.target = prev
            if mons is not None:
                rec = self._remove_monitors(mons, t0, dur, a)
        self.n_runs += 1
        if mons is not None:
            self.last_record = rec
            if self._recordings is not None:
                self._recordings.append(rec)
        if self.reuse_code:
            self._freeze_code_objects()
        if self.plasticity is not None:
            self._read_back()
            self._log("run", rec=rec if mons is not None else None, t0=t0, duration=dur,
                      stdp=bool(self.syn.stdp_off[:] == 0))
        return self.out.nspk_[:].astype(np.int64)

    def _set_input(self, rates, n_steps: int) -> None:
        """This run's input trains into the SpikeGeneratorGroup.

        The group's arrays keep a fixed length (``_capacity``): the spikes of this run, then
        padding spikes of neuron 0 one per step after the run's end, which are never played
        (the next run sets new trains). Frozen code objects hold these arrays, so they stay
        valid; when a run needs more room the arrays grow and the input's code objects are
        made anew for that run.
        """
        self._set_trains(self.inp, "_capacity", rates, n_steps, _run_seed(self.seed, self.n_runs))
        if self.teach is not None and self._teach_rates is not None:   # (inactive outside a reward window)
            self._set_trains(self.teach, "_teach_capacity", self._teach_rates, n_steps,
                             _run_seed(self.seed + 1, self.n_runs))

    _teach_rates = None   # the proprioceptive population's rates during `reward_window`

    def _set_trains(self, group, cap: str, rates, n_steps: int, seed: int) -> None:
        dt = self.map.spiking.dt
        idx, steps = poisson_trains(rates, dt, n_steps, np.random.default_rng(seed))
        grown = idx.size > getattr(self, cap)
        if grown:
            setattr(self, cap, max(2 * getattr(self, cap), idx.size + 64))
            group.__dict__.pop("create_code_objects", None)
        pad = getattr(self, cap) - idx.size
        idx = np.concatenate([idx, np.zeros(pad, dtype=idx.dtype)])
        steps = np.concatenate([steps, n_steps + 1 + np.arange(pad)])
        group.set_spikes(idx, (self.t + steps * dt) * b2.second, sorted=True)

    # -- recording (opt-in, for probes) -----------------------------------------------------
    _recordings = None   # a list while inside `recording()`
    last_record = None   # the spikes of the last recorded run

    _learning = None     # a `neurocausal.probe_learning.LearningRecorder` inside `recording(learning=...)`

    @contextlib.contextmanager
    def recording(self, learning=None):
        """Record every run made inside the block; yields the list of records (see `run`).

        Parameters
        ----------
        learning : neurocausal.probe_learning.LearningRecorder, optional
            With plastic synapses: also log what the plasticity saw (every run, `elapse`,
            dopamine release) and record the recorder's synapse sample with a brian2
            ``StateMonitor`` during each run (``rec["state"]``).

        >>> with spk.recording() as recs:              # doctest: +SKIP
        ...     agent.attempt_touch(world, "tube")
        >>> recs[0]["out"]["t"]                        # doctest: +SKIP
        """
        if self._recordings is not None:
            raise ParameterError("SpikingMap.recording", "nested", "one recording block at a time")
        if learning is not None and self.plasticity is None:
            raise ParameterError("SpikingMap.recording.learning", learning, "None for a map without plasticity")
        self._recordings = recs = []
        if learning is not None:
            learning.start(self)
        self._learning = learning
        try:
            yield recs
        finally:
            self._recordings = None
            self._learning = None

    def _log(self, kind: str, **info) -> None:
        # what the plastic synapses saw (inside `recording(learning=...)` only)
        if self._learning is not None:
            self._learning.op(self, kind, **info)

    def _add_monitors(self) -> dict:
        mons = {}
        # (an inactive group's spike space holds its last spikes: the silent teaching
        # population is not monitored, `_remove_monitors` records it empty)
        for key in ("inp", "out", "inh") + (("teach",) if self.teach is not None and self.teach.active else ()):
            group = getattr(self, key)
            mons[key] = _monitor(b2.SpikeMonitor, f"probe_{key}_{self.net.name}", group, record=True)
        if self._learning is not None and len(self._learning.monitored):
            mons["state"] = _monitor(b2.StateMonitor, f"probe_state_{self.net.name}", self.syn, ("w", "c", "d", "tlast"),
                                     record=self._learning.monitored, dt=self._learning.record_dt * b2.second)
        self.net.add(*mons.values())
        return mons

    def _remove_monitors(self, mons: dict, t0: float, dur: float, a) -> dict:
        self.net.remove(*mons.values())
        rec = {"t0": t0, "duration": float(dur), "dt": float(self.map.spiking.dt),
               "rates_hz": np.asarray(a * self.map.spiking.max_rate, dtype=float)}
        state = mons.pop("state", None)
        if state is not None:   # the synapses' stored (lazily integrated) variables, see `probe_learning`
            rec["state"] = {"t": np.asarray(state.t_[:], dtype=float) - t0,
                            **{k: np.asarray(getattr(state, k + "_")[:], dtype=float) for k in ("w", "c", "d", "tlast")}}
        for key, mon in mons.items():
            rec[key] = {"i": np.asarray(mon.i[:], dtype=np.int64),
                        "t": np.asarray(mon.t_[:], dtype=float) - t0,
                        "n": int(getattr(self, key).N)}
        if self.teach is not None and "teach" not in rec:
            rec["teach"] = {"i": np.zeros(0, dtype=np.int64), "t": np.zeros(0), "n": int(self.teach.N)}
        mons.clear()
        return rec

    def _freeze_code_objects(self) -> None:
        # brian2 regenerates every code object at every run (about 60% of a 200 ms window
        # of this map). Nothing they depend on changes between our runs: the structure,
        # the namespace (constants of frozen parameter sets) and the arrays (written in
        # place) stay the same. So after the first run each object keeps its code objects.
        # tests/test_backends.py checks the counts are bit-identical to regenerating.
        # The input's spike arrays keep one size (`_set_input`), so the arrays its code
        # objects hold stay the ones `set_spikes` writes into.
        # Objects that did not run yet (inactive: the teaching ones before the first reward
        # window) are frozen after their first run. A synaptic pathway's spike queue is
        # likewise prepared once (`keep_queue`): its synapses and delays never change.
        for obj in self.net.sorted_objects:
            if obj.active and obj.__dict__.get("create_code_objects") is not keep_code_objects:
                if hasattr(obj, "create_code_objects"):
                    obj.create_code_objects = keep_code_objects
                if hasattr(obj, "initialise_queue") and "initialise_queue" not in obj.__dict__:
                    keep_queue(obj)

    def _catch_up(self, t: float, changed: list | None = None, stamp: float | None = None) -> dict:
        # every synapse integrated to ``t`` in its own arrays (`RewardModulatedSTDP.catch_up`)
        st = self.plasticity.catch_up(_state_views(self.syn), t, changed, bounded=self._w_bounded, stamp=stamp)
        self._w_bounded = True   # what it moved was clipped, or (not bounded) every weight
        return st

    def _read_back(self, st: dict | None = None, changed=None) -> None:
        # the map's weights from the synapses' state (``st``: one already caught up to now);
        # ``changed``: the only synapses whose weight changed since the weights were last
        # written or read back (a catch-up's `RewardModulatedSTDP.catch_up` ``changed``).
        # Without them (after a run, whose spikes moved weights too) the synapses that
        # differ from the last written or read weights are found by comparison: the same
        # weights as a full read, without transposing 2.6 M of them.
        if st is None:
            st = self._catch_up(self.t)
            if self._w_written is not None:
                changed = np.flatnonzero(st["w"] != self._w_flat)
        if changed is not None and self._w_written is not None:
            i, j = np.divmod(changed, self.map.n_post)     # synapse k = i * n_post + j (i-major)
            w = st["w"][changed]
            self.map.weights[j, i] = w
            self._w_written[j, i] = w
            self._w_flat[changed] = w
            return
        self.map.weights[...] = st["w"].reshape(self.map.n_pre, self.map.n_post).T
        self._w_written = self.map.weights.copy()
        self._w_flat = st["w"].copy()

    def deliver_dopamine(self, amount: float) -> None:
        """A dopamine pulse now (between runs) into every plastic synapse."""
        if self.plasticity is None:
            raise ParameterError("SpikingMap.plasticity", None, "a RewardModulatedSTDP to deliver dopamine")
        self._write_weights()
        amount = float(amount)
        if not np.isfinite(amount):
            raise ParameterError("SpikingMap.deliver_dopamine.amount", amount, "a finite number")
        changed: list = []
        st = self._catch_up(self.t, changed)   # as `deliver_dopamine`, reading back what moved
        st["d"][...] += amount
        self._read_back(st, changed[0])
        self._log("dopamine", t=self.t, amount=amount)

    def reward_window(self, pre_activity, teach_activity, dopamine: float, duration: float = 0.1,
                      after: float = 2.0, delay: float | None = None) -> float:
        """Learning in spikes at a reward (issue 19, item 1): one window in which the input
        (e.g. V1 at the touch) and the proprioceptive population (``teach_activity``, the
        code of the posture) fire, the VTA releasing ``dopamine`` into every plastic synapse
        at the window's start (the moment of the touch); then ``after`` s of silence
        (`elapse`) in which c * d turns into weight. The weights are written back to the map.

        With ``delay`` (s) the reward is *distal* (item 2): the window fires with the VTA
        silent (the plan held while it is executed), then ``delay`` s pass before the release
        and only the eligibility left by the window is credited (Izhikevich 2007).

        Parameters
        ----------
        pre_activity : array_like (n_pre,), in [0, 1]
        teach_activity : array_like (n_post,), in [0, 1]
            Rates ``max_rate * teach_activity`` of the proprioceptive neurons.
        dopamine : float
            The VTA's release (signed).
        duration, after : float, s

        Returns
        -------
        float
            :math:`\\sum |\\Delta W|` over the window and the silence after it.
        """
        if self.plasticity is None:
            raise ParameterError("SpikingMap.plasticity", None, "a RewardModulatedSTDP to learn")
        teach = np.asarray(teach_activity, dtype=float)
        if teach.shape != (self.map.n_post,) or not np.all(np.isfinite(teach)) or teach.min() < 0 or teach.max() > 1:
            raise ParameterError("SpikingMap.reward_window.teach_activity", f"array of shape {teach.shape}",
                                 f"shape ({self.map.n_post},) in [0, 1]")
        da = float(dopamine)
        if not np.isfinite(da):
            raise ParameterError("SpikingMap.reward_window.dopamine", dopamine, "a finite number")
        after = check_positive("SpikingMap.reward_window.after", after, allow_zero=True)
        if delay is not None:
            delay = check_positive("SpikingMap.reward_window.delay", delay, allow_zero=True)
        self._write_weights()
        w0 = self.map.weights.copy()
        if delay is None:
            self.vta.set_spikes(np.zeros(1, dtype=int), np.array([self.t]) * b2.second)
            self.vta_syn.da = da
            self._log("release", t=self.t, amount=da)
        self._teach_rates = teach * self.map.spiking.max_rate
        forced = self.plasticity.teacher_forcing
        if forced:   # the input's spikes make STDP but do not drive the outputs
            self.syn.g = 0.0
        try:
            self.run(pre_activity, duration=duration)
        finally:
            self._teach_rates = None
            self.vta_syn.da = 0.0
            if forced:   # the synaptic scaling of the (new) weights again
                self._w_written = None
                self._write_weights()
        if delay is not None:
            self.elapse(delay)
            self.deliver_dopamine(da)
        self.elapse(after)
        return float(np.abs(self.map.weights - w0).sum())

    def elapse(self, seconds: float) -> None:
        """``seconds`` of silence for the plastic synapses (the arm moving, the map not run):
        every trace and the weight integrated exactly over it (`RewardModulatedSTDP.catch_up`)
        without stepping the network; the weights are written back to the map."""
        if self.plasticity is None:
            raise ParameterError("SpikingMap.plasticity", None, "a RewardModulatedSTDP to elapse")
        seconds = check_positive("SpikingMap.elapse.seconds", seconds, allow_zero=True)
        self._write_weights()
        changed: list = []
        # the same state stamped with the network's clock (a silence does not advance it)
        st = self._catch_up(self.t + seconds, changed, stamp=self.t)
        self._read_back(st, changed[0])    # already caught up to the network's time
        self._log("elapse", t=self.t, seconds=float(seconds))

    def traces(self) -> dict:
        """Current eligibility ``c`` and dopamine ``d`` as (n_post, n_pre) arrays (caught up)."""
        if self.plasticity is None:
            raise ParameterError("SpikingMap.plasticity", None, "a RewardModulatedSTDP to have traces")
        changed: list = []
        st = self._catch_up(self.t, changed)
        self._read_back(st, changed[0])   # the catch-up moved weights: the map holds them too
        shape = (self.map.n_pre, self.map.n_post)
        return {"c": st["c"].reshape(shape).T.copy(), "d": st["d"].reshape(shape).T.copy()}

    def sizes(self) -> dict:
        """What this network is made of, counted on its brian2 objects.

        Returns
        -------
        dict
            ``neurons`` (``input``: the Poisson input, ``output``: the LIF map,
            ``inhibitory``: the WTA pool, and with plasticity ``proprioceptive``, ``vta``),
            ``synapses`` (``feedforward``: input -> output, plastic with R-STDP, ``wta``:
            output <-> pool, ``proprioceptive``: one-to-one teaching), ``dopamine_contacts``
            (VTA -> every plastic synapse: connections onto synapses, not neurons; 0 without
            plasticity) and the totals ``neurons_total``, ``synapses_total``.
        """
        neurons = {"input": int(self.inp.N), "output": int(self.out.N), "inhibitory": int(self.inh.N)}
        synapses = {"feedforward": int(len(self.syn)), "wta": int(len(self.wta))}
        contacts = 0
        if self.plasticity is not None:
            neurons.update(proprioceptive=int(self.teach.N), vta=int(self.vta.N))
            synapses["proprioceptive"] = int(len(self.teach_syn))
            contacts = int(len(self.vta_syn))
        return {"neurons": neurons, "synapses": synapses, "dopamine_contacts": contacts,
                "neurons_total": sum(neurons.values()), "synapses_total": sum(synapses.values()),
                "plastic": self.plasticity is not None}

    def info(self) -> dict:
        """Record of what made a result."""
        return {"realisation": "spiking", "codegen": self.codegen, "versions": versions(),
                "dt_s": self.map.spiking.dt, "window_s": self.window}
