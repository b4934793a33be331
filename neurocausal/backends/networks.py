"""Builders of the spiking networks of areas (brian2), registered with `Simulator`.

Each class holds the brian2 objects of one network with stable names (so that the Cython
cache hits across processes), resets its state in place at each run, and keeps its code
objects from the first run (`keep_code_objects`). The areas describe them:
`neurocausal.circuits.recognition` (STS -> PF -> F5m) and `neurocausal.circuits.prefrontal`
(dlPFC); the population maps of F2/F4 and F5 run on `SpikingMap`.
"""
from __future__ import annotations

import numpy as np

from .simulator import Simulator, keep_code_objects, run_context

__all__ = ["SpikingPathway", "SpikingDLPFC"]


_LIF = """
dv/dt = -v / tau_m : 1 (unless refractory)
gain : 1
"""


class SpikingPathway:
    """brian2 objects of the pathway: STS generator -> PF LIF -> F5m LIF
    (`neurocausal.circuits.recognition`).

    Stable names (``recog``, ``recog1``, ...) so that the Cython cache hits across
    processes; membranes are reset in place at each run; spike monitors are emptied in place
    before each run (none grows across runs).
    """

    reuse_code = True

    def __init__(self, nk: int, no: int, p, codegen: str, uid: str):
        import brian2 as b2

        self.b2, self.codegen, self._frozen = b2, codegen, False
        dt = p.dt * b2.second
        n_sts, n_pf, n_f5 = nk * no * p.n_sts, nk * no * p.n_pf, nk * p.n_f5m
        prev = b2.prefs.codegen.target
        b2.prefs.codegen.target = codegen
        try:
            self.sts = b2.SpikeGeneratorGroup(n_sts, np.zeros(0, dtype=int), np.zeros(0) * b2.second, dt=dt,
                                              name=f"sts_{uid}")
            self.pf = b2.NeuronGroup(n_pf, _LIF, threshold="v > 1", reset="v = 0", refractory="t_ref",
                                     method="exact", dt=dt, name=f"pf_{uid}")
            self.f5 = b2.NeuronGroup(n_f5, "dv/dt = -v / tau_m : 1 (unless refractory)", threshold="v > 1",
                                     reset="v = 0", refractory="t_ref", method="exact", dt=dt, name=f"f5m_{uid}")
            # STS pool (k, o) -> PF pool (k, o), all to all
            pool_sts, pool_pf = np.arange(n_sts) // p.n_sts, np.arange(n_pf) // p.n_pf
            # fixed structure: seeded by the sizes only (same network in every process)
            struct = np.random.default_rng(np.random.SeedSequence([n_sts, n_pf, n_f5, int(p.p_connect * 1e6)]))
            i, j = np.nonzero((pool_sts[:, None] == pool_pf[None, :])
                              & (struct.random((n_sts, n_pf)) < p.p_connect))
            self.s1 = b2.Synapses(self.sts, self.pf, on_pre="v_post += j_sts_pf * gain_post", dt=dt,
                                  name=f"stspf_{uid}")
            self.s1.connect(i=i, j=j)
            kind_pf, kind_f5 = pool_pf // no, np.arange(n_f5) // p.n_f5m
            i, j = np.nonzero((kind_pf[:, None] == kind_f5[None, :]) & (struct.random((n_pf, n_f5)) < p.p_connect))
            self.s2 = b2.Synapses(self.pf, self.f5, on_pre="v_post += j_pf_f5m", dt=dt, name=f"pff5m_{uid}")
            self.s2.connect(i=i, j=j)
            self.m_pf = b2.SpikeMonitor(self.pf, name=f"monpf_{uid}")
            self.m_f5 = b2.SpikeMonitor(self.f5, name=f"monf5m_{uid}")
            self.net = b2.Network(self.sts, self.pf, self.f5, self.s1, self.s2, self.m_pf, self.m_f5,
                                  name=f"net_{uid}")
        finally:
            b2.prefs.codegen.target = prev

    @staticmethod
    def _empty(mon) -> None:
        mon.resize(0)
        mon.variables["N"].set_value(0)

    def observe(self, sts: np.ndarray, g: np.ndarray, rng, p, sizes: dict) -> tuple[dict, dict]:
        """One observation: Poisson STS spikes drawn with ``rng`` from the pool rates ``sts``
        (steps, kinds, objects), attention gains ``g`` per object; returns the pool rates
        (area -> (steps, pools), Hz) and the spikes (area -> (i, t))."""
        steps, nk, no = sts.shape
        neuron_rate = np.repeat(sts.reshape(steps, nk * no), p.n_sts, axis=1)   # (steps, n_sts_total)
        fired = rng.random(neuron_rate.shape) < neuron_rate * p.dt
        step_i, idx = np.nonzero(fired)
        spikes = self.run(idx, step_i, np.repeat(g, p.n_pf)[None, :].repeat(nk, 0).ravel(), steps, p)
        spikes["STS"] = (idx.astype(np.int64), (step_i + 0.5) * p.dt)
        pools = {"STS": sts.reshape(steps, nk * no)}
        for area, size in (("PF", p.n_pf), ("F5m", p.n_f5m)):
            i, ts = spikes[area]
            counts = np.zeros((steps, sizes[area] // size))
            np.add.at(counts, (np.minimum(np.rint(ts / p.dt).astype(int), steps - 1), i // size), 1.0)
            pools[area] = counts / (size * p.dt)
        return pools, spikes

    # Simulate only the span in which the pathway can fire: before the first STS spike every
    # neuron is at rest (the reset state), and a while after the last no neuron can reach
    # threshold (membranes only decay without input). The spikes are those of a run over all
    # ``steps``, for a fraction of the cost: a causative attempt's looks and its observation
    # are mostly silence before the hand reaches the object.
    trim_silence = True

    @staticmethod
    def settle_steps(p) -> int:
        """Steps after the last STS spike in which the pathway can still fire: an input's jump
        lands in the step of the spike and crosses threshold at the next; a neuron refractory
        then fires when it ends (v is held, ``unless refractory``); twice, for PF and F5m."""
        return 2 * (int(np.ceil(p.refractory / p.dt)) + 2) + 2

    def run(self, idx, step_i, gain, steps: int, p) -> dict:
        b2 = self.b2
        step_i = np.asarray(step_i, dtype=np.int64)
        lo, hi = 0, steps
        if self.trim_silence:
            if not len(step_i):   # no input: a network at rest stays silent
                return {area: (np.zeros(0, dtype=np.int64), np.zeros(0)) for area in ("PF", "F5m")}
            lo, hi = int(step_i.min()), min(steps, int(step_i.max()) + self.settle_steps(p))
        t0 = float(self.net.t_)
        s0 = int(round(t0 / p.dt))
        self.sts.set_spikes(np.asarray(idx, dtype=int), (s0 + step_i - lo) * p.dt * b2.second)
        self.pf.v_[:] = 0.0
        self.pf.gain_[:] = gain
        self.f5.v_[:] = 0.0
        for g in (self.pf, self.f5):   # no refractoriness carried over from an earlier run
            g.lastspike_[:] = -1e9
            g.not_refractory_[:] = True
        for m in (self.m_pf, self.m_f5):
            self._empty(m)
        ns = {"tau_m": p.tau_m * b2.second, "t_ref": p.refractory * b2.second,
              "j_sts_pf": p.j_sts_pf / p.p_connect, "j_pf_f5m": p.j_pf_f5m / p.p_connect}
        with run_context(self.codegen):
            self.net.run((hi - lo) * p.dt * b2.second, namespace=ns)
        if self.reuse_code and not self._frozen:
            # As `SpikingMap`: keep the code objects from the first run (tests check
            # identical spikes).
            # The spike generator and the monitors change their arrays' sizes: they regenerate.
            for obj in (self.pf, self.f5, self.s1, self.s2):
                for sub in [obj] + list(obj.contained_objects):
                    if hasattr(sub, "create_code_objects"):
                        sub.create_code_objects = keep_code_objects
            self._frozen = True
        out = {}
        for area, m in (("PF", self.m_pf), ("F5m", self.m_f5)):
            # times from the observation's start, on its step grid (spikes fall on steps)
            step = np.rint((np.asarray(m.t_[:], dtype=float) - t0) / p.dt) + lo
            out[area] = (np.asarray(m.i[:], dtype=np.int64), step * p.dt)
        return out


_EXC = """
dv/dt = (-v + ge - gi) / tau_m : 1 (unless refractory)
dge/dt = -ge / tau_e : 1
dgi/dt = -gi / tau_inh : 1
"""


class SpikingDLPFC:
    """brian2 objects of the spiking dlPFC 
    (`neurocausal.circuits.prefrontal.SpikingSelectionParams`). Stable names so
    the Cython cache hits; the state of the last owner is saved so that interleaved
    selections of two `ActionSelection` sharing this network do not disturb each other's
    held plan."""

    def __init__(self, n_plans: int, n: int, sp, codegen: str, uid: str):
        import brian2 as b2

        self.b2, self.codegen, self.sp, self.n, self.n_plans = b2, codegen, sp, n, n_plans
        dt = sp.dt * b2.second
        N = n_plans * n
        prev = b2.prefs.codegen.target
        b2.prefs.codegen.target = codegen
        try:
            self.inp = b2.PoissonGroup(N, np.zeros(N) * b2.Hz, dt=dt, name=f"inp_{uid}")
            self.exc = b2.NeuronGroup(N, _EXC, threshold="v > 1", reset="v = 0", refractory="t_ref",
                                      method="exact", dt=dt, name=f"exc_{uid}")
            self.inh = b2.NeuronGroup(sp.n_inh, "dv/dt = -v / tau_m : 1 (unless refractory)", threshold="v > 1",
                                      reset="v = 0", refractory="t_ref", method="exact", dt=dt, name=f"inh_{uid}")
            s_in = b2.Synapses(self.inp, self.exc, on_pre="v_post += j_in", dt=dt, name=f"in_{uid}")
            s_in.connect(j="i")
            pool = np.arange(N) // n
            struct = np.random.default_rng(np.random.SeedSequence([n_plans, n, int(sp.p_connect * 1e6)]))
            i, j = np.nonzero((pool[:, None] == pool[None, :]) & (struct.random((N, N)) < sp.p_connect)
                              & ~np.eye(N, dtype=bool))
            s_ee = b2.Synapses(self.exc, self.exc, on_pre="ge_post += j_ee", dt=dt, name=f"ee_{uid}")
            s_ee.connect(i=i, j=j)
            s_ei = b2.Synapses(self.exc, self.inh, on_pre="v_post += j_ei", dt=dt, name=f"ei_{uid}")
            s_ei.connect()
            s_ie = b2.Synapses(self.inh, self.exc, on_pre="gi_post += j_ie", dt=dt, name=f"ie_{uid}")
            s_ie.connect()
            self.mon = b2.SpikeMonitor(self.exc, name=f"mon_{uid}")
            self.net = b2.Network(self.inp, self.exc, self.inh, s_in, s_ee, s_ei, s_ie, self.mon, name=f"net_{uid}")
        finally:
            b2.prefs.codegen.target = prev
        self.ns = {"tau_m": sp.tau_m * b2.second, "tau_e": sp.tau_e * b2.second, "tau_inh": sp.tau_inh * b2.second,
                   "t_ref": sp.refractory * b2.second, "j_in": sp.j_in, "j_ee": sp.j_ee, "j_ei": sp.j_ei,
                   "j_ie": sp.j_ie}
        self.owner, self.saved = None, None

    def _state(self) -> dict:
        return {"v": self.exc.v_[:].copy(), "ge": self.exc.ge_[:].copy(), "gi": self.exc.gi_[:].copy(),
                "vi": self.inh.v_[:].copy(), "t": float(self.net.t_)}

    def run(self, inputs, duration: float, owner, reset: bool, seed: int | None = None):
        """Run with pool inputs I for ``duration`` s; returns (activity (T, n_plans),
        spikes (i, t from the start of this run), spike counts per pool)."""
        b2, sp = self.b2, self.sp
        if reset:
            self.exc.v_[:] = 0.0
            self.exc.ge_[:] = 0.0
            self.exc.gi_[:] = 0.0
            self.inh.v_[:] = 0.0
            for g in (self.exc, self.inh):   # no refractoriness carried over from an earlier run
                g.lastspike_[:] = -1e9
                g.not_refractory_[:] = True
        elif self.owner is not owner and getattr(owner, "_dlpfc_state", None) is not None:
            st = owner._dlpfc_state
            self.exc.v_[:], self.exc.ge_[:], self.exc.gi_[:], self.inh.v_[:] = st["v"], st["ge"], st["gi"], st["vi"]
        if seed is None:
            seed = int(owner.rng.integers(2 ** 31 - 1))
        self.inp.rates_[:] = np.repeat(np.clip(np.asarray(inputs, dtype=float), 0.0, None), self.n) * sp.in_rate
        self.mon.resize(0)
        self.mon.variables["N"].set_value(0)
        t0 = float(self.net.t_)
        with run_context(self.codegen):
            b2.seed(seed)
            self.net.run(duration * b2.second, namespace=self.ns)
        owner._dlpfc_state, self.owner = self._state(), owner
        i = np.asarray(self.mon.i[:], dtype=np.int64)
        t = np.asarray(self.mon.t_[:], dtype=float) - t0
        nb = max(1, int(round(duration / sp.bin)))
        counts = np.zeros((nb, self.n_plans))
        np.add.at(counts, (np.minimum((t / sp.bin).astype(int), nb - 1), i // self.n), 1.0)
        act = np.clip(counts / (self.n * sp.bin * sp.rate_ref), 0.0, 1.0)
        return act, (i, t), counts.sum(axis=0)


@Simulator.register("recognition")
def _build_recognition(nk: int, no: int, p, codegen: str, *, index: int) -> SpikingPathway:
    return SpikingPathway(nk, no, p, codegen, uid="recog" if index == 0 else f"recog{index}")


@Simulator.register("dlpfc")
def _build_dlpfc(n_plans: int, n: int, sp, codegen: str, *, index: int) -> SpikingDLPFC:
    return SpikingDLPFC(n_plans, n, sp, codegen, uid=f"dlpfc{index or ''}")


def _build_map(m, seed: int = 0, codegen: str = "cython", *, index=None, plasticity=None):
    from .spiking import SpikingMap

    return SpikingMap(m, seed=seed, codegen=codegen, plasticity=plasticity)


@Simulator.register("population_map", "rate")
def _build_rate_map(m, *, index=None):
    from .rate import RateMap

    return RateMap(m)


# a brain's own maps (`Brain.set_backend`, through `Simulator.build`); F2/F4 and F5 maps
# shared by the learners of a process (`share_spiking`); the causative map's stages
# (`CausativeMap.set_backend`): three uses of one builder, two caches, as before the Simulator
Simulator.register("population_map")(_build_map)
Simulator.register("shared_map")(_build_map)
Simulator.register("causative_map")(_build_map)
