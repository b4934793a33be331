"""Probes (issue 7, "Probes"): the activity of one attempt per brain area, aligned to the
episode's phases and LF nodes, saved to .npz, plotted.

A small rate-trained agent (40 touch events, as in tests/test_agent_touch.py) is probed
through the spiking realisation with the numpy codegen target (no Cython compile).
"""
import numpy as np
import pytest

from neurocausal.agent import Agent
from neurocausal.errors import ParameterError
from neurocausal.worlds import World

pytest.importorskip("brian2")
from neurocausal import probe as P  # noqa: E402


@pytest.fixture(scope="module")
def trained():
    world = World(objects=("tube",))
    agent = Agent(world.geometry.limits, seed=3, backend="rate", codegen="numpy")
    k = 0
    while agent.touch_events < 40 and agent.attempts < 1000:
        world.reset(seed=1000 + k)
        k += 1
        agent.attempt_touch(world, "tube")
    return world, agent


@pytest.fixture(scope="module")
def probed(trained):
    world, agent = trained
    # a placement the trained agent touches (seed 5 is touched by the rate twin after 40 touches;
    # if not, the next few are tried)
    for s in range(5, 25):
        world.reset(seed=s)
        pr = P.probe_attempt(agent, world, "tube", codegen="numpy")
        if pr.meta["success"] and not pr.meta["silent"]:
            return pr
    pytest.fail("no placement touched in 20 tries")


def test_areas_and_shapes(trained, probed):
    _, agent = trained
    pr = probed
    assert set(pr.spikes) == {"V1", "F2/F4", "F2/F4-inh"}
    assert set(pr.areas) == {"V1", "F2/F4", "F2/F4-inh", "F1", "VTA"}
    assert pr.n_neurons["V1"] == agent.brain.v1.code.n and pr.n_neurons["F2/F4"] == 1600
    nb = len(pr.bins) - 1
    for a in pr.spikes:
        i, t = pr.spikes[a]
        assert i.dtype == np.int64 and i.shape == t.shape
        assert len(i) == 0 or (i.min() >= 0 and i.max() < pr.n_neurons[a])
        assert pr.rates[a].shape == (nb,)
    for s in ("F1.setpoint_shoulder", "F1.setpoint_elbow", "VTA.dopamine", "VTA.expectation"):
        assert pr.signals[s].shape == (nb,)
    assert pr.counts.shape == (1600,) and pr.grid_shape == (40, 40)
    # the counts are the F2/F4 spikes, and they decode the episode's goal
    assert pr.counts.sum() == len(pr.spikes["F2/F4"][0]) > 0
    # issue 19, item 4: the inhibitory pool takes part in the winner-take-all (it fires)
    assert len(pr.spikes["F2/F4-inh"][0]) > 0
    assert np.allclose(agent.brain.f2f4.code.decode(pr.counts, method="wta_local",
                                                    radius=agent.brain.f2f4.params.radius), pr.goal)
    assert pr.meta["backend"] == "spiking" and pr.meta["codegen"] == "numpy" and pr.meta["agent_backend"] == "spiking"
    assert agent.brain.backend == "rate"   # switched back after the probe


def test_spikes_in_planning_window_and_phase_alignment(probed):
    pr = probed
    plan = pr.phase("plan_reach")
    assert plan["area"] == "F2/F4" and plan["t_end"] == 0.0 and plan["t_start"] == pytest.approx(-0.2)
    assert pr.bins[0] == pytest.approx(plan["t_start"])
    assert pr.bins[-1] >= pr.phase("move")["t_end"] - 1e-9
    for a in ("V1", "F2/F4"):
        _, t = pr.spikes[a]
        assert len(t) > 0 and t.min() >= plan["t_start"] - 1e-12 and t.max() <= 0.0
    # rates: spiking activity only in the planning window; F1 holds its setpoint from onset
    pre = pr.centres < 0
    assert np.all(pr.rates["F2/F4"][~pre] == 0) and pr.rates["F2/F4"][pre].sum() > 0
    sp = pr.signals["F1.setpoint_shoulder"]
    assert np.all(np.isnan(sp[pre])) and np.allclose(sp[~pre], pr.executed_goal[0])
    # VTA (learn=False: no dopamine) is zero; the touch phase is inside the bins
    touch = pr.phase("touch")
    assert pr.bins[0] < touch["t_start"] <= pr.bins[-1]
    rates = pr.phase_rates()
    assert rates["plan_reach"]["V1"] > 0 and rates["move"]["F2/F4"] == 0
    # LF nodes of the success: windows inside the episode, one VP realised by F2/F4 and F1
    assert pr.meta["sentence"] and pr.lf_nodes
    assert pr.lf_nodes[0]["category"] == "IP"
    for n in pr.lf_nodes:
        if n["window"] is not None:
            assert pr.bins[0] - 1e-9 <= n["window"][0] <= n["window"][1] <= pr.bins[-1] + 1e-9
    vp = [n for n in pr.lf_nodes if n["category"] == "VP"]
    assert vp and "F2/F4" in vp[0]["circuits"]


def test_npz_round_trip(probed, tmp_path):
    pr = probed
    path = pr.save_npz(tmp_path / "probe.npz")
    back = P.Probe.load_npz(path)
    for a in pr.spikes:
        assert np.array_equal(back.spikes[a][0], pr.spikes[a][0]) and np.array_equal(back.spikes[a][1], pr.spikes[a][1])
        assert np.array_equal(back.rates[a], pr.rates[a])
    for s in pr.signals:
        assert np.array_equal(back.signals[s], pr.signals[s], equal_nan=True)
    assert np.array_equal(back.counts, pr.counts) and np.array_equal(back.bins, pr.bins)
    assert back.phases == pr.phases and back.lf_nodes == pr.lf_nodes
    assert back.meta["codegen"] == "numpy" and back.meta["versions"]["brian2"] and back.meta["seed"] == 3
    assert back.grid_shape == (40, 40)
    # validated: a file that is not a probe is refused
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(ParameterError):
        P.Probe.load_npz(tmp_path / "other.npz")


def test_figures_written(trained, probed, tmp_path):
    _, agent = trained
    for name, fn in [("raster", P.plot_raster), ("rates", P.plot_rates), ("snapshot", P.plot_snapshot)]:
        fn(probed, tmp_path / f"{name}.png")
    P.plot_wiring(agent.brain, tmp_path / "wiring.png")
    P.plot_wiring(None, tmp_path / "wiring_all.png")
    for name in ("raster", "rates", "snapshot", "wiring", "wiring_all"):
        f = tmp_path / f"{name}.png"
        assert f.exists() and f.stat().st_size > 5000


def test_rate_agent_without_switch_raises(trained):
    world, agent = trained
    world.reset(seed=5)
    with pytest.raises(ParameterError):
        P.probe_attempt(agent, world, "tube", switch_backend=False)


def test_recording_leaves_counts_unchanged():
    """Recording is opt-in and changes nothing: same seed, same counts with and without."""
    from neurocausal.backends.spiking import SpikingMap
    from neurocausal.population import GridCode
    from neurocausal.projection import PopulationMap

    pre, post = GridCode((6, 6)), GridCode((8, 8))
    m = PopulationMap(pre, post, name="probe_test")
    m.weights[...] = np.random.default_rng(0).uniform(0, 1, m.weights.shape)
    a = pre.encode([0.1, -0.2])
    s1, s2 = SpikingMap(m, seed=4, codegen="numpy"), SpikingMap(m, seed=4, codegen="numpy")
    n_objects = len(s2.net.objects)
    for k in range(3):
        c1, c2 = s1.run(a), s2.run(a, record=(k != 1))
        assert np.array_equal(c1, c2)
    rec = s2.last_record
    assert np.array_equal(np.bincount(rec["out"]["i"], minlength=m.n_post), c2)
    assert len(s2.net.objects) == n_objects     # monitors removed after the run
    assert np.all((rec["inp"]["t"] >= 0) & (rec["inp"]["t"] <= rec["duration"]))


# -- the recognition areas (issue 7, "Probes": STS, PF, F5m in probes of episodes with events) --
def _squash_episode():
    """A hand-built squash episode with the phases the scripted executor records."""
    from neurocausal.episode import Episode

    ep = Episode("scripted", 0, "squashable", "squashable", (0.3, 0.1), plan="squash")
    ep.add_phase("perceive", "V1", -0.2, -0.2)
    ep.add_phase("plan_reach", "F2/F4", -0.2, 0.0)
    ep.add_phase("move", "F1", 0.0, 1.0, setpoint=[0.5, 1.0])
    ep.add_phase("touch", "hand", 0.4, 0.4)
    # where the camera saw each event, and the agent's percept of its object (issue 18)
    ep.percept = {"centroid": [0.2, 0.1]}
    ep.events = [dict(time=0.4, object="squashable", kind="touch", part="palm", value=1.0, retina=(0.2, 0.1)),
                 dict(time=0.6, object="squashable", kind="squash", part="plates", value=0.01, extent=1.0,
                      retina=(0.2, 0.1)),
                 dict(time=0.7, object="lever", kind="bend", part="rod", value=-1.0, extent=1.0, retina=(0.2, -0.2))]
    return ep


@pytest.fixture(scope="module")
def pathway_rate():
    rec = pytest.importorskip("neurocausal.circuits.recognition")
    from neurocausal.seeding import SeedTree

    return rec.ActionRecognition(("tube", "squashable", "lever"), backend="rate", seeds=SeedTree(0))


def test_probe_episode_has_the_recognition_areas_aligned(pathway_rate, tmp_path):
    ep = _squash_episode()
    pr = P.probe_episode(ep, pathway_rate, bin_s=0.01)
    assert set(P.RECOGNITION_AREAS) <= set(pr.areas) and set(pr.recognition_areas) == set(P.RECOGNITION_AREAS)
    nb = len(pr.bins) - 1
    assert pr.bins[0] == pytest.approx(-0.2) and pr.bins[-1] >= pr.meta["recognition"]["t_end"] - 1e-9
    for a in P.RECOGNITION_AREAS:
        assert pr.rates[a].shape == (nb,) and pr.n_neurons[a] == len(pr.meta["recognition"]["labels"][a])
    assert pr.spikes == {}                                   # rate pathway: no spike trains
    # pools: the squash pool of the attended squashable fires after the event; the lever's
    # bend (unattended: the gate is on) drives STS but not PF
    c = pr.centres
    sq = pr.signals["PF.squash@squashable"]
    assert sq.shape == (nb,) and sq[c < 0.6].max() == 0 and sq.max() > 10
    assert pr.signals["STS.bend@lever"].max() > 10 and pr.signals["PF.bend@lever"].max() == 0
    assert pr.signals["F5m.squash"].max() > 0
    # phases of the pathway in the episode and the probe, after the events they report
    rec_ph = [p for p in pr.phases if p["name"] == "recognise"]
    assert {p["area"] for p in rec_ph} == {"STS", "PF", "F5m"}
    pf = [p for p in rec_ph if p["area"] == "PF" and p["detail"]["kind"] == "squash"][0]
    assert 0.6 < pf["t_start"] < pf["t_end"] <= pr.bins[-1]
    assert sq[(c >= pf["t_start"]) & (c <= pf["t_end"])].min() > 0
    # LF nodes: the inner VP (SQUASH) and its specifier realised by the pathway, in its window
    assert pr.meta["sentence"] == "the agent squashed the squashable"
    spec = [n for n in pr.lf_nodes if n["category"] == "DP" and n["role"] == "object" and "PF" in n["circuits"]]
    assert spec and spec[-1]["window"][0] >= 0.6 - 1e-9
    assert [n["head"] for n in pr.lf_nodes if n["category"] == "VP"] == ["CAUSE", "SQUASH"]
    rates = pr.phase_rates()
    assert rates["recognise"]["PF"] > 0 and rates["plan_reach"]["PF"] == 0
    # export
    back = P.Probe.load_npz(pr.save_npz(tmp_path / "rec.npz"))
    assert back.areas == pr.areas and back.meta["recognition"]["reports"] == pr.meta["recognition"]["reports"]
    for a in P.RECOGNITION_AREAS:
        assert np.array_equal(back.rates[a], pr.rates[a])
    assert np.array_equal(back.signals["PF.squash@squashable"], sq)
    for name, fn in (("rec", P.plot_recognition), ("rates", P.plot_rates)):
        f = tmp_path / f"{name}.png"
        fn(pr, f)
        assert f.stat().st_size > 5000
    with pytest.raises(ParameterError):
        P.plot_snapshot(pr)                                  # no F2/F4 window was recorded


def test_probe_episode_spiking_pathway_spike_trains(tmp_path):
    rec = pytest.importorskip("neurocausal.circuits.recognition")
    from neurocausal.seeding import SeedTree

    path = rec.ActionRecognition(("tube", "squashable", "lever"), backend="spiking", seeds=SeedTree(1),
                                 codegen="numpy")
    ep = _squash_episode()
    pr = P.probe_episode(ep, path)
    nb = len(pr.bins) - 1
    assert set(pr.spikes) == set(P.RECOGNITION_AREAS)
    for a in P.RECOGNITION_AREAS:
        i, t = pr.spikes[a]
        assert i.dtype == np.int64 and i.shape == t.shape and len(i) > 0
        assert i.min() >= 0 and i.max() < pr.n_neurons[a] and t.min() >= 0 and t.max() <= pr.bins[-1]
        assert pr.rates[a].shape == (nb,)
        assert pr.rates[a].sum() * 0.01 * pr.n_neurons[a] == pytest.approx(len(t))
    # PF spikes of the attended squash come after the event
    lab = pr.meta["recognition"]["labels"]["PF"]
    i, t = pr.spikes["PF"]
    sq = np.array([tuple(lab[k]) == ("squash", "squashable") for k in i], bool)
    assert sq.any() and t[sq].min() > 0.6
    back = P.Probe.load_npz(pr.save_npz(tmp_path / "spk.npz"))
    assert all(np.array_equal(back.spikes[a][0], pr.spikes[a][0]) for a in P.RECOGNITION_AREAS)
    P.plot_raster(pr, tmp_path / "raster.png")
    assert (tmp_path / "raster.png").stat().st_size > 5000


def test_probe_attempt_with_recognition(trained, pathway_rate):
    world, agent = trained
    for s in range(5, 25):
        world.reset(seed=s)
        pr = P.probe_attempt(agent, world, "tube", codegen="numpy", recognition=pathway_rate)
        if pr.meta["success"]:
            break
    assert {"V1", "F2/F4", "STS", "PF", "F5m", "F1", "VTA"} <= set(pr.areas)
    assert pr.meta["recognition"]["attended"] == "tube"
    assert pr.bins[-1] >= pr.meta["recognition"]["t_end"] - 1e-9
    assert all(pr.rates[a].shape == (len(pr.bins) - 1,) for a in pr.rates)
    assert agent.brain.backend == "rate"
