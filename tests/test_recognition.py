"""The action-recognition pathway STS -> PF -> F5m and the attention gate (thesis §5.1.2-5.1.3).

Spiking tests use the numpy codegen target (no Cython compile) and 1-2 s observations: about
0.3 s each after the first run builds the network.
"""
import numpy as np
import pytest

from neurocausal.circuits.recognition import (
    RECOGNISED_KINDS, ActionRecognition, AttentionGate, Recognition, RecognitionParams,
)
from neurocausal.errors import ParameterError
from neurocausal.reward import Critic, RewardPredictionError
from neurocausal.seeding import SeedTree
from neurocausal.worlds import Event

OBJECTS = ("tube", "squashable", "lever")
HERE, THERE = (0.2, 0.1), (0.2, -0.15)       # retinal places: the attended object, another 0.25 away
SQUASH = Event(time=0.5, object="squashable", kind="squash", part="plates", value=0.012, extent=1.0, retina=HERE)
BEND = {"time": 0.8, "object": "lever", "kind": "bend", "part": "rod", "value": -1.0, "extent": 1.0, "retina": THERE}


def rate_rec(**kw):
    return ActionRecognition(OBJECTS, params=RecognitionParams(**kw), backend="rate")


def test_kinds_and_kernel():
    assert RECOGNISED_KINDS == ("touch", "grasp", "squash", "bend")
    p = RecognitionParams()
    s = np.linspace(-0.1, 1.0, 2001)
    k = p.kernel(s)
    assert k.max() == pytest.approx(1.0, abs=1e-4) and np.all(k[s <= 0] == 0)   # peak 1 by construction


def test_attended_squash_is_reported_after_the_event_and_gives_dopamine():
    r = rate_rec().observe([SQUASH], attended="squashable", attend_at=HERE, t_end=1.5)
    assert isinstance(r, Recognition)
    (rep,) = r.recognised(kind="squash")
    # onset after event + latency (the STS kernel starts at the latency), well before the decay
    assert SQUASH.time + RecognitionParams().latency < rep["onset"] < SQUASH.time + 0.3
    assert rep["attended"] and rep["strength"] == pytest.approx(1.0, abs=0.02) and rep["retina"] == list(HERE)
    assert rep["f5m_onset"] is not None and rep["f5m_onset"] >= rep["onset"]
    reward = AttentionGate(True).reward(r, effect="squash")
    da = RewardPredictionError("positive")(reward, expected=0.0)
    assert da > 0.5
    # population activity with a time course: PF rises after the onset, not before
    pf = r.pool_rates["PF"][:, RECOGNISED_KINDS.index("squash") * RecognitionParams().n_sites + rep["site"]]
    assert pf[r.t < SQUASH.time].max() == 0.0 and pf.max() > 50.0
    names = {(name, area) for name, area, *_ in r.phases()}
    assert {("recognise", "STS"), ("recognise", "PF"), ("recognise", "F5m"), ("attention_gate", "PF")} <= names


def test_an_event_elsewhere_gives_exactly_zero_dopamine_with_the_gate_and_some_without():
    rec = rate_rec()
    rpe = RewardPredictionError("signed")
    gated = rec.observe([SQUASH, BEND], attended="squashable", attend_at=HERE, t_end=2.0, gate=True)
    assert AttentionGate(True).reward(gated, effect="bend") == 0.0
    assert rpe(AttentionGate(True).reward(gated, effect="bend"), 0.0) == 0.0
    # PF and F5m bend pools are silent: the spotlight's gain 0.25 away is below PF's threshold
    k, ns = RECOGNISED_KINDS.index("bend"), RecognitionParams().n_sites
    site = [e["site"] for e in gated.events if e["kind"] == "bend"][0]
    assert gated.gains[site] < 0.1
    assert np.all(gated.pool_rates["PF"][:, k * ns + site] == 0.0) and np.all(gated.pool_rates["F5m"][:, k] == 0.0)
    assert gated.pool_rates["STS"][:, k * ns + site].max() > 0            # STS saw it (pre-attentive)
    open_ = rec.observe([SQUASH, BEND], attended="squashable", attend_at=HERE, t_end=2.0, gate=False)
    reward = AttentionGate(False).reward(open_, effect="bend")
    assert reward > 0.9 and rpe(reward, 0.0) > 0.9
    (rep,) = open_.recognised(kind="bend", attended_only=False)
    assert not rep["attended"] and rep["value"] == -1.0
    assert open_.recognised(kind="bend") == []


def test_the_gate_is_the_gain_not_a_name():
    """Issue 18: with the unattended gain at 1 the gate passes everything, whatever the names;
    a same-kind event (the same name even) elsewhere is gated by where it is."""
    twin = {"time": 0.5, "object": "squashable", "kind": "squash", "extent": 1.0, "retina": THERE}
    rewards = []
    for gu in (0.0, 0.25, 0.5, 1.0):
        r = rate_rec(unattended_gain=gu).observe([twin], attended="squashable", attend_at=HERE, t_end=1.5)
        rewards.append(AttentionGate(True).reward(r, effect="squash"))
    assert rewards[0] == rewards[1] == 0.0 and 0.2 < rewards[2] < 0.8 and rewards[3] > 0.95
    assert rewards == sorted(rewards)
    # the attended place is the agent's percept: move it onto the twin and it rewards
    r = rate_rec().observe([twin], attended="squashable", attend_at=THERE, t_end=1.5)
    assert AttentionGate(True).reward(r, effect="squash") > 0.95
    # the open gate (the ablation) is the gain 1 everywhere
    places = np.array([HERE, THERE, (0.0, 0.0)])
    np.testing.assert_array_equal(rate_rec().gains(HERE, False, places),
                                  rate_rec(unattended_gain=1.0).gains(HERE, True, places))
    # two of a kind, one here, one there: one report each, told apart by their sites
    r = rate_rec(unattended_gain=1.0).observe([SQUASH, twin], attend_at=HERE, t_end=1.5)
    assert sorted((x["attended"], x["site"]) for x in r.reports) == [(False, 1), (True, 0)]


def test_report_strength_grows_with_how_complete_the_event_was():
    rec = rate_rec()
    strengths = []
    for extent in (0.0, 0.5, 1.0):
        ev = dict(BEND, extent=extent, retina=HERE)
        (rep,) = rec.observe([ev], attend_at=HERE, t_end=1.5).reports
        strengths.append(rep["strength"])
    assert strengths[0] > RecognitionParams().threshold and strengths[0] < strengths[1] < strengths[2]
    assert strengths[2] == pytest.approx(1.0, abs=0.02)
    # a grasp the lift shows stable is a fuller grasp than one that slipped
    grasp = {"time": 0.3, "object": "tube", "kind": "grasp", "value": 0.0, "retina": HERE}
    lift = {"time": 1.2, "object": "tube", "kind": "lift", "value": 1.0, "retina": HERE}
    bare = AttentionGate().reward(rec.observe([grasp], attend_at=HERE, t_end=2.0), effect="grasp")
    stable = AttentionGate().reward(rec.observe([grasp, lift], attend_at=HERE, t_end=2.0), effect="grasp")
    slipped = AttentionGate().reward(rec.observe([grasp, dict(lift, value=0.0)], attend_at=HERE, t_end=2.0),
                                     effect="grasp")
    assert 0.3 < bare == slipped < stable and stable > 0.95


def test_expectation_blocks_a_predicted_recognition_reward():
    # mPFC-like expectation per (object, plan): a fully predicted reward teaches nothing
    rec, gate, critic, rpe = rate_rec(), AttentionGate(True), Critic(None, learning_rate=0.5), RewardPredictionError()
    das = []
    for _ in range(8):
        r = rec.observe([SQUASH], attended="squashable", attend_at=HERE, t_end=1.2)
        das.append(rpe.step(critic, ("squashable", "squash"), gate.reward(r, effect="squash")))
    assert das[0] > 0.9 and das[-1] < 0.01


def test_kinds_outside_recognition_and_no_attention():
    rec = rate_rec()
    evs = [{"time": 0.3, "object": "tube", "kind": "release", "retina": HERE},
           {"time": 0.4, "object": "tube", "kind": "touch", "value": 1.0, "retina": (np.nan, np.nan)}]  # unseen
    assert rec.observe(evs, attend_at=HERE, t_end=1.0).reports == []
    r = rec.observe([SQUASH], attended=None, t_end=1.0)
    assert r.reports == [] and AttentionGate(True).reward(r) == 0.0
    # an arm link's touch has touch score 0: not a touch by the hand
    arm = {"time": 0.2, "object": "tube", "kind": "touch", "part": "arm", "value": 0.0, "retina": HERE}
    assert rec.observe([arm], attend_at=HERE, t_end=1.0).reports == []
    # several touch onsets (one per hand part) close in time are one report
    touches = [{"time": 0.2 + 0.01 * i, "object": "tube", "kind": "touch", "value": 0.6, "retina": HERE}
               for i in range(3)]
    assert len(rec.observe(touches, attend_at=HERE, t_end=1.0).recognised(kind="touch")) == 1


@pytest.fixture(scope="module")
def spiking_pair():
    evs = [SQUASH, BEND]
    rate = ActionRecognition(OBJECTS, backend="rate").observe(evs, attend_at=HERE, t_end=1.5, gate=False)
    spk = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(3), codegen="numpy")
    s = spk.observe(evs, attend_at=HERE, t_end=1.5, gate=False)
    return rate, s, spk


def test_rate_and_spiking_recognise_the_same_events_with_close_onsets(spiking_pair):
    rate, s, _ = spiking_pair
    key = lambda r: [(x["kind"], x["site"], x["object"]) for x in r.reports]
    assert key(rate) == key(s) == [("squash", 0, "squashable"), ("bend", 1, "lever")]
    # Tolerance 30 ms: the smoothing window of the spiking pool rate (RecognitionParams.smooth)
    for a, b in zip(rate.reports, s.reports):
        assert abs(a["onset"] - b["onset"]) < 0.03
        assert b["strength"] > 0.7
    assert s.spikes["PF"][0].size > 0 and s.rates["PF"].shape == rate.rates["PF"].shape
    assert rate.spikes == {}


def test_spiking_gate_silences_pf_and_is_reproducible(spiking_pair):
    _, s, spk = spiking_pair
    gated = spk.observe([SQUASH, BEND], attended="squashable", attend_at=HERE, t_end=1.5, gate=True)
    assert AttentionGate(True).reward(gated, effect="bend") == 0.0
    assert AttentionGate(True).reward(gated, effect="squash") > 0.7
    i_pf = gated.spikes["PF"][0]
    lever_bend = [n for n, lab in enumerate(gated.labels["PF"]) if lab == ("bend", "lever")]
    assert len(lever_bend) == RecognitionParams().n_pf and not np.isin(i_pf, lever_bend).any()
    # same seed, same observation sequence -> the same spikes (network reused across instances)
    again = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(3), codegen="numpy")
    s2 = again.observe([SQUASH, BEND], attend_at=HERE, t_end=1.5, gate=False)
    for area in ("STS", "PF", "F5m"):
        np.testing.assert_array_equal(s.spikes[area][0], s2.spikes[area][0])
        np.testing.assert_allclose(s.spikes[area][1], s2.spikes[area][1], atol=1e-9)
    other = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(4), codegen="numpy")
    s3 = other.observe([SQUASH, BEND], attend_at=HERE, t_end=1.5, gate=False)
    assert not np.array_equal(s.spikes["STS"][0], s3.spikes["STS"][0])


@pytest.mark.parametrize("codegen", ["numpy", "cython"])
def test_the_spiking_pathway_simulates_only_where_it_can_fire(monkeypatch, codegen):
    """`SpikingPathway.trim_silence`: the run skips the rest before the first STS spike and
    stops `settle_steps` after the last; its PF and F5m spikes are exactly those of a run over
    the whole observation (same neurons, same steps), and with no event nothing runs."""
    from neurocausal.backends.networks import SpikingPathway

    late = dict(BEND, time=2.2)
    out = {}
    for trim in (True, False):
        monkeypatch.setattr(SpikingPathway, "trim_silence", trim)
        rec = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(6), codegen=codegen)
        out[trim] = [rec.observe(evs, attend_at=HERE, t_end=t, gate=False)
                     for evs, t in (([SQUASH, late], 3.0), ([], 1.0), ([SQUASH], 0.62))]
    dt = RecognitionParams().dt
    for a, b in zip(out[True], out[False]):
        for area in ("STS", "PF", "F5m"):
            np.testing.assert_array_equal(a.spikes[area][0], b.spikes[area][0])
            np.testing.assert_array_equal(np.rint(a.spikes[area][1] / dt), np.rint(b.spikes[area][1] / dt))
            np.testing.assert_array_equal(a.rates[area], b.rates[area])
        assert [r["onset"] for r in a.reports] == [r["onset"] for r in b.reports]
    assert out[True][0].spikes["PF"][0].size > 0 and out[True][1].spikes["PF"][0].size == 0
    assert out[True][0].spikes["PF"][1].max() > late["time"]   # the late event's spikes are kept


@pytest.mark.parametrize("kw, name", [
    ({"n_sts": 0}, "n_sts"), ({"latency": -0.1}, "latency"), ({"tau_decay": 0.01}, "tau_decay"),
    ({"unattended_gain": 1.5}, "unattended_gain"), ({"threshold": 0.0}, "threshold"),
    ({"dt": 0.01}, "dt"), ({"sts_baseline": 500.0}, "sts_baseline"), ({"j_sts_pf": 0.001}, "j_sts_pf"),
    ({"p_connect": 0.0}, "p_connect"), ({"touch_floor": 1.5}, "touch_floor"), ({"n_sites": 0}, "n_sites"),
    ({"attention_width": 0.0}, "attention_width"), ({"site_radius": -1.0}, "site_radius"),
    ({"effect_floor": 1.2}, "effect_floor"), ({"grasp_floor": -0.1}, "grasp_floor"),
])
def test_bad_parameters_raise(kw, name):
    with pytest.raises(ParameterError, match=name):
        ActionRecognition(OBJECTS, params=RecognitionParams(**kw))


def test_bad_arguments_raise():
    rec = rate_rec()
    for call, name in [
        (lambda: ActionRecognition(OBJECTS, backend="gpu"), "backend"),
        (lambda: ActionRecognition(("a", "a")), "object_names"),
        (lambda: ActionRecognition(OBJECTS, codegen="cpp"), "codegen"),
        (lambda: rec.observe([SQUASH], attended=3), "attended"),
        (lambda: rec.observe([SQUASH], attend_at=(1.0, 2.0, 3.0)), "attend_at"),
        (lambda: rec.observe([SQUASH], t_end=-1), "t_end"),
        (lambda: rec.observe([{"object": "tube", "kind": "touch"}]), "time"),
        (lambda: rec.observe([{"time": 0.1, "object": "tube", "kind": "touch"}]), "retina"),
        (lambda: AttentionGate("yes"), "enabled"),
        (lambda: AttentionGate().reward(rec.observe([]), effect="lift"), "effect"),
        (lambda: AttentionGate(True).reward(rec.observe([SQUASH], gate=False)), "gate=True"),
    ]:
        with pytest.raises(ParameterError, match=name):
            call()


def test_events_of_a_scripted_squash_in_the_world_are_recognised_where_the_agent_looks():
    from neurocausal.worlds import World
    from neurocausal.worlds.plans import run_plan

    w = World(objects=("squashable", "tube"))
    w.reset(seed=1, options={"region": "restricted"})
    seen = {n: w.percept(n).centroid for n in w.names}       # the agent's percepts, before
    run_plan(w, "squash", "squashable")
    (sq,) = [e for e in w.events if e.kind == "squash"]
    assert sq.extent is not None and 0.0 <= sq.extent <= 1.0 and sq.retina is not None
    rec = ActionRecognition(("squashable", "tube"), backend="rate")
    r = rec.observe(w.events, attend_at=seen["squashable"], t_end=w.time + 0.3)
    (rep,) = r.recognised(kind="squash")
    assert rep["object"] == "squashable" and rep["event_time"] == pytest.approx(sq.time)
    assert rep["onset"] > sq.time and AttentionGate().reward(r, effect="squash") > 0.6
    # looking at the tube instead: the squash rewards nothing
    other = rec.observe(w.events, attend_at=seen["tube"], t_end=w.time + 0.3)
    assert AttentionGate().reward(other, effect="squash") == 0.0 and other.recognised(object="squashable") == []


def test_a_poked_twin_of_the_attended_object_rewards_only_through_an_open_gate():
    from neurocausal.worlds import World

    w = World(objects=("squashable", "squashable"))
    w.reset(seed=2)
    here = w.percept("squashable").centroid
    for impulse, k in ((0.12, 0), (0.2, 30)):               # a partial squash, then (re-armed) a full one
        w.poke("squashable_2", impulse=impulse)
        for _ in range(30):
            w.step()
    ext = [e.extent for e in w.events if e.kind == "squash"]
    assert [e.object for e in w.events if e.kind == "squash"] == ["squashable_2"] * 2 and ext[0] < ext[1]
    rewards = []
    for gu in (0.0, 1.0):
        rec = ActionRecognition(w.names, RecognitionParams(unattended_gain=gu), backend="rate")
        r = rec.observe(w.events, attended="squashable", attend_at=here, t_end=w.time + 0.3)
        rewards.append(AttentionGate().reward(r, effect="squash"))
        if gu == 1.0:
            s = [x["strength"] for x in r.reports if x["kind"] == "squash"]
            assert len(s) == 2 and s[0] < s[1] and not any(x["attended"] for x in r.reports)
    assert rewards[0] == 0.0 and rewards[1] > 0.9


def test_spiking_networks_are_shared_per_structure_and_constants():
    from neurocausal.backends.simulator import simulator

    evs = [SQUASH]
    a = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(5), codegen="numpy")
    ra = a.observe(evs, attend_at=HERE, t_end=1.0)
    # a stronger STS -> PF synapse (same structure) must not reuse the first network's constants
    b = ActionRecognition(OBJECTS, params=RecognitionParams(j_sts_pf=0.25), backend="spiking", seeds=SeedTree(5),
                          codegen="numpy")
    rb = b.observe(evs, attend_at=HERE, t_end=1.0)
    np.testing.assert_array_equal(ra.spikes["STS"][0], rb.spikes["STS"][0])          # same input spikes
    assert rb.spikes["PF"][0].size > 1.3 * ra.spikes["PF"][0].size                   # stronger drive
    keys = [k for k in simulator().networks["recognition"] if k[-1] == "numpy"]
    assert len(keys) >= 2


def test_summary_is_json():
    import json

    r = rate_rec().observe([SQUASH], attended="squashable", attend_at=HERE, t_end=1.0)
    d = json.loads(json.dumps(r.to_dict(rates=True)))
    assert d["reports"][0]["kind"] == "squash" and len(d["pool_rates"]["PF"]) == len(d["t"])


@pytest.mark.slow
def test_rate_and_spiking_agree_over_seeds_for_every_kind():
    """Measured (cython, 20 seeds per kind, 1.2 s observations): same reports 20/20 for each
    kind; spiking onsets 12-15 ms earlier than the rate twin's on average (sd 4-6 ms, max 23 ms):
    Poisson fluctuations cross the LIF threshold before the mean drive does, and the 30 ms
    centred smoothing looks 15 ms ahead."""
    rate = ActionRecognition(OBJECTS, backend="rate")
    for kind, obj in (("touch", "tube"), ("grasp", "tube"), ("squash", "squashable"), ("bend", "lever")):
        ev = [{"time": 0.4, "object": obj, "kind": kind, "part": "palm", "value": 0.6, "retina": HERE}]
        ref = rate.observe(ev, attend_at=HERE, t_end=1.2).reports
        diffs = []
        for seed in range(20):
            s = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(seed)).observe(ev, attend_at=HERE, t_end=1.2)
            assert [(x["kind"], x["object"]) for x in s.reports] == [(kind, obj)]
            diffs.append(s.reports[0]["onset"] - ref[0]["onset"])
        assert abs(np.mean(diffs)) < 0.025 and np.max(np.abs(diffs)) < 0.035
