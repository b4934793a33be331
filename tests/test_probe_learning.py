"""Probes of the learning (issue 19, item 6): c(t), d(t), w(t) of sampled R-STDP synapses and
the weight change of an attempt, their round trip through .npz, the plot, the Neo export and
the size count of the spiking maps.

A small stage-1 agent (V1 16 x 16 -> F2/F4 16 x 16: 65536 plastic synapses, the numpy
codegen target: no Cython compile) is trained on the rate twin of R-STDP for 6 touches, then
probed in spikes with learning on until an attempt ran both a planning window and a reward
window.
"""
import sys
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("brian2")

from neurocausal import probe as P  # noqa: E402
from neurocausal.agent import Agent  # noqa: E402
from neurocausal.circuits.brain import BrainConfig  # noqa: E402
from neurocausal.circuits.retina import RetinaParams  # noqa: E402
from neurocausal.errors import ParameterError  # noqa: E402
from neurocausal.probe_learning import LearningRecorder  # noqa: E402
from neurocausal.worlds import World  # noqa: E402

SHAPE = (16, 16)


def _small_agent(learning_rule: str, touches: int, pre_depression: float = 0.0):
    """A world with a tube and an agent with 16 x 16 V1 and F2/F4, trained on the rate twin
    for ``touches`` touches."""
    bc = BrainConfig()
    rstdp = replace(bc.reach.rstdp, pre_depression=pre_depression)
    bc = replace(bc, retina=RetinaParams(shape=SHAPE),
                 reach=replace(bc.reach, shape=SHAPE, learning_rule=learning_rule, rstdp=rstdp))
    world = World(objects=("tube",))
    agent = Agent(world.geometry.limits, seed=3, backend="rate", codegen="numpy", brain_config=bc)
    k = 0
    while agent.touch_events < touches and agent.attempts < 1500:
        world.reset(seed=1000 + k)
        k += 1
        agent.attempt_touch(world, "tube")
    return world, agent


def _agent(pre_depression: float = 0.0):
    world, agent = _small_agent("r-stdp", 6, pre_depression)
    agent.brain.set_backend("spiking", codegen="numpy")
    return world, agent


@pytest.fixture(scope="module")
def learned():
    """``(agent, probe, W_before, W_after)`` of a rewarded learning attempt."""
    return _rewarded_probe(*_agent())


def _rewarded_probe(world, agent):
    m = agent.brain.f2f4.map
    n_post = m.n_post
    for s in range(60):
        world.reset(seed=s)
        # monitor every synapse of the 6 V1 inputs the target drives most (the experimenter
        # knows where the object is), besides the random sample
        v1 = agent.brain.v1.encode(np.asarray(world.percept("tube").centroid, dtype=float))
        top_in = np.argsort(-v1)[:6]
        extra = (top_in[:, None] * n_post + np.arange(n_post)[None, :]).ravel()
        rec = LearningRecorder(n_top=20, n_random=20, seed=7, monitor=extra)
        W0 = m.weights.copy()
        pr = P.probe_attempt(agent, world, "tube", learn=True, explore=True, codegen="numpy", learning=rec)
        kinds = [o["kind"] for o in pr.learning["ops"]]
        if "release" in kinds and not pr.meta["silent"]:
            return agent, pr, W0, m.weights.copy()
    pytest.fail("no rewarded attempt with a planning window in 60 tries")


def test_the_replay_follows_the_presynaptic_term():
    """With ``pre_depression`` (each pre spike takes beta w / w_max from c) the numpy replay
    still gives brian2's weights (atol 1e-9) and the monitored eligibility, and the term is
    at work: the attempt depresses more weights than it potentiates (the active inputs'
    synapses onto outputs the teacher left silent; without the term 36 against 66)."""
    agent, pr, W0, W1 = _rewarded_probe(*_agent(pre_depression=1.54))
    L = pr.learning
    assert L["meta"]["rule"]["pre_depression"] == 1.54
    assert L["meta"]["replay_max_error"] < 1e-9
    np.testing.assert_allclose(L["w"][:, -1], W1[L["post"], L["pre"]], atol=1e-9)
    _assert_replay_is_the_monitor(L, ("c",))
    assert (W1 < W0).sum() > (W1 > W0).sum() > 0


def test_traces_are_nonzero_after_a_rewarded_trial_and_d_is_the_release(learned):
    """The synapses that changed most carry eligibility; d jumps by the VTA's release at the
    touch on every synapse (one global signal) and decays with tau_d (rtol 1e-9: closed form);
    the largest |dw| are the sample's ``is_top`` synapses, in decreasing order."""
    _, pr, W0, W1 = learned
    L = pr.learning
    top = L["is_top"]
    assert top.sum() == 20 and L["is_random"].sum() == 20
    assert np.abs(L["c"][top]).max(axis=1).min() > 0          # every top synapse was eligible
    rel = next(o for o in L["ops"] if o["kind"] == "release")
    touch = pr.phase("touch")["t_start"]
    assert rel["t_start"] == pytest.approx(touch, abs=1e-9)
    t = L["t"]
    k = int(np.searchsorted(t, rel["t_start"] + 0.01))        # 10 ms after the release
    d_before = L["d"][:, max(int(np.searchsorted(t, rel["t_start"])) - 1, 0)]
    expect = (d_before + rel["amount"]) * np.exp(-(t[k] - rel["t_start"]) / L["meta"]["rule"]["tau_d"])
    np.testing.assert_allclose(L["d"][:, k], expect, rtol=1e-6)
    assert rel["amount"] > 0 and L["d"][:, k].min() > 0
    dw = np.abs(L["dw"][top])
    assert np.all(np.diff(dw) <= 0)
    everything = np.abs(W1 - W0)
    assert dw[0] == pytest.approx(everything.max(), rel=1e-12)
    assert dw[-1] >= np.sort(everything.ravel())[-20] - 1e-15
    # the reward window's spikes joined the probe at the touch
    i, tt = pr.spikes["F2/F4"]
    assert np.any(tt >= touch) and np.any(tt < 0)


def test_dw_summary_equals_w_after_minus_w_before(learned):
    _, pr, W0, W1 = learned
    L = pr.learning
    dW = W1 - W0
    sm = L["summary"]
    assert sm["total_abs_dw"] == pytest.approx(np.abs(dW).sum(), rel=1e-12, abs=1e-15)
    assert sm["max_abs_dw"] == pytest.approx(np.abs(dW).max(), rel=1e-12)
    assert sm["n_changed"] == int((dW != 0).sum()) > 0
    assert sm["n_potentiated"] + sm["n_depressed"] == sm["n_changed"]
    assert sm["n_synapses"] == dW.size
    np.testing.assert_array_equal(L["dw"], dW[L["post"], L["pre"]])
    # the per-op changes add up to no less than the net change (they are |dW| per op)
    assert sum(o["total_abs_dw"] for o in L["ops"] if o["total_abs_dw"] is not None) >= sm["total_abs_dw"] - 1e-12
    # the replayed weight trace starts at W_before and ends at W_after (atol 1e-9: float64)
    np.testing.assert_allclose(L["w"][:, 0], W0[L["post"], L["pre"]], atol=1e-9)
    np.testing.assert_allclose(L["w"][:, -1], W1[L["post"], L["pre"]], atol=1e-9)
    assert L["meta"]["replay_max_error"] < 1e-9


def test_the_replay_matches_brian2s_state_monitor(learned):
    """The monitored synapses' (random sample and the 6 most driven inputs) c, d and w, read
    by a brian2 StateMonitor and corrected from tlast, equal the numpy replay at the same
    times (atol 1e-9); some of them were eligible, so the comparison is not of zeros."""
    _, pr, _, _ = learned
    L = pr.learning
    assert L["monitor_c"].shape[0] > 20 and L["monitor_t"].size > 0
    assert np.abs(L["monitor_c"]).max() > 0.1
    cols = _assert_replay_is_the_monitor(L, ("c", "d", "w"))
    assert np.abs(L["t"][cols] - L["monitor_t"]).max() < 1e-9


def _assert_replay_is_the_monitor(L, keys):
    """The replayed ``keys`` of every monitored synapse in the sample equal brian2's monitor
    (atol 1e-9); returns the replay's columns at the monitor's times."""
    pos = {int(s): k for k, s in enumerate(L["synapse"])}
    cols = np.round((L["monitor_t"] - L["t"][0]) / L["meta"]["record_dt_s"]).astype(int)
    for key in keys:
        mon = L[f"monitor_{key}"]
        for r, s in enumerate(L["monitor_synapse"]):
            if int(s) in pos:
                np.testing.assert_allclose(L[key][pos[int(s)], cols], mon[r], atol=1e-9, err_msg=f"{key} of {s}")
    return cols


def test_npz_round_trip_and_validation(learned, tmp_path):
    _, pr, _, _ = learned
    path = pr.save_npz(tmp_path / "p.npz")
    q = P.Probe.load_npz(path)
    for k in ("t", "c", "d", "w", "pre", "post", "synapse", "is_top", "is_random", "dw", "monitor_c"):
        np.testing.assert_array_equal(q.learning[k], pr.learning[k])
    assert q.learning["summary"] == pr.learning["summary"]
    assert q.learning["ops"][-1]["kind"] == "elapse"
    # a corrupt file (a trace cut short) is refused, naming the array
    z = dict(np.load(path))
    z["learning_c"] = z["learning_c"][:, :-1]
    np.savez(tmp_path / "bad.npz", **z)
    with pytest.raises(ParameterError, match="learning"):
        P.Probe.load_npz(tmp_path / "bad.npz")
    # a probe without learning still round-trips (learning None)
    pr2 = replace(pr, learning=None)
    assert P.Probe.load_npz(pr2.save_npz(tmp_path / "none.npz")).learning is None


def test_plot_learning(learned, tmp_path):
    _, pr, _, _ = learned
    fig = P.plot_learning(pr, tmp_path / "learning.png")
    assert (tmp_path / "learning.png").stat().st_size > 10_000
    assert len(fig.axes) >= 3
    with pytest.raises(ParameterError, match="learning"):
        P.plot_learning(replace(pr, learning=None))


def test_to_neo_spike_trains_match_the_probe(learned):
    neo = pytest.importorskip("neo")
    _, pr, _, _ = learned
    block = pr.to_neo()
    assert isinstance(block, neo.Block) and len(block.segments) == 1
    seg = block.segments[0]
    assert len(seg.spiketrains) == sum(pr.n_neurons[a] for a in pr.spikes)
    for area, (i, t) in pr.spikes.items():
        trains = [st for st in seg.spiketrains if st.annotations["area"] == area]
        assert len(trains) == pr.n_neurons[area]
        counts = np.array([len(st) for st in trains])
        np.testing.assert_array_equal(counts, np.bincount(i, minlength=pr.n_neurons[area]))
        n = int(np.argmax(counts))
        st = trains[n]
        assert st.annotations["neuron"] == n and str(st.units.dimensionality) == "s"
        np.testing.assert_allclose(st.times.magnitude, np.sort(t[i == n]))
        assert float(st.t_start) == pytest.approx(pr.bins[0]) and float(st.t_stop) == pytest.approx(pr.bins[-1])
    names = {a.name for a in seg.analogsignals}
    assert set(pr.rates) <= names and set(pr.signals) <= names and {"learning.c", "learning.w"} <= names
    c = next(a for a in seg.analogsignals if a.name == "learning.c")
    assert c.shape == pr.learning["c"].T.shape
    assert seg.epochs[0].labels.tolist() == [p["name"] for p in pr.phases]


def test_to_neo_without_neo_says_how_to_install(learned, monkeypatch):
    _, pr, _, _ = learned
    monkeypatch.setitem(sys.modules, "neo", None)
    with pytest.raises(ImportError, match=r'pip install "neurocausal\[neo\]"'):
        pr.to_neo()


def test_learning_probe_needs_plastic_synapses_and_a_valid_recorder():
    class Plain:
        plasticity = None

    with pytest.raises(ParameterError, match="r-stdp"):
        P._learning_recorder(True, True, Plain())
    assert P._learning_recorder(None, True, Plain()) is None        # outstar learning: nothing to probe
    with pytest.raises(ParameterError, match="n_top"):
        LearningRecorder(n_top=-1)
    with pytest.raises(ParameterError, match="learning"):
        P._learning_recorder("yes", True, Plain())


def test_spiking_sizes_count_the_brian2_objects(learned):
    """The r-stdp F2/F4 of the small agent: 256 V1 inputs, 256 LIF, the pool, 256
    proprioceptive neurons and the VTA; 256 x 256 plastic synapses, the pool's E <-> I
    synapses, 256 one-to-one teaching synapses; as many dopamine contacts as plastic synapses.
    `studies/bench_spiking_learning.spiking_sizes` sums them per map."""
    agent, _, _, _ = learned
    real = agent.brain.realisation["F2/F4"]
    n, n_inh = 16 * 16, agent.brain.f2f4.map.spiking.n_inh
    sz = real.sizes()
    assert sz["neurons"] == {"input": n, "output": n, "inhibitory": n_inh, "proprioceptive": n, "vta": 1}
    assert sz["synapses"] == {"feedforward": n * n, "wta": 2 * n * n_inh, "proprioceptive": n}
    assert sz["dopamine_contacts"] == n * n and sz["plastic"]
    import importlib.util
    import pathlib

    spec = importlib.util.spec_from_file_location(
        "bench_spiking_learning", pathlib.Path(__file__).resolve().parents[1] / "studies" / "bench_spiking_learning.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.spiking_sizes(agent.brain)
    assert out["neurons_per_map"]["F2/F4"] == 3 * n + n_inh + 1 == out["neurons_total"]
    assert out["synapses_total"] == n * n + 2 * n * n_inh + n


def test_grasp_probe_records_both_f5_stages(tmp_path):
    """A stage-2 attempt probed in spikes: F5.0 and F5.1 (each a `SpikingMap`: input, LIF
    output, inhibitory pool) ran once each in the planning window, and their spikes are the
    probe's, in that window; they survive the .npz and Neo exports. F5's weights are set to
    a random association (drive > 0: an untrained F5 is silent and is not run)."""
    from neurocausal.grasp import GraspLearner

    world, agent = _small_agent("rate-outstar", 8)
    gl = GraspLearner(agent)
    rng = np.random.default_rng(0)
    for m in gl.f5.maps:
        m.weights[...] = 0.3 * rng.random(m.weights.shape)
    for s in range(10):
        world.reset(seed=s)
        pr = P.probe_grasp_attempt(gl, world, "tube", codegen="numpy")
        if not pr.meta["silent"]:
            break
    assert not pr.meta["silent"] and agent.brain.backend == "rate"          # switched back
    for a, m in zip(P.F5_STAGES, gl.f5.maps):
        assert pr.meta["f5"][a]["runs"] == 1
        assert pr.n_neurons[a + "-in"] == m.n_pre and pr.n_neurons[a] == m.n_post
        for area in (a + "-in", a, a + "-inh"):
            i, t = pr.spikes[area]
            assert len(i) > 0 and t.min() >= pr.phase("plan_perturbation")["t_start"] - 1e-12 and t.max() < 0.0
    q = P.Probe.load_npz(pr.save_npz(tmp_path / "g.npz"))
    np.testing.assert_array_equal(q.spikes["F5.1"][0], pr.spikes["F5.1"][0])
    pytest.importorskip("neo")
    seg = pr.to_neo().segments[0]
    f51 = [st for st in seg.spiketrains if st.annotations["area"] == "F5.1"]
    assert sum(len(st) for st in f51) == len(pr.spikes["F5.1"][0])
