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
SQUASH = Event(time=0.5, object="squashable", kind="squash", part="plates", value=0.012)
BEND = {"time": 0.8, "object": "lever", "kind": "bend", "part": "rod", "value": -1.0}


def rate_rec(**kw):
    return ActionRecognition(OBJECTS, params=RecognitionParams(**kw), backend="rate")


def test_kinds_and_kernel():
    assert RECOGNISED_KINDS == ("touch", "grasp", "squash", "bend")
    p = RecognitionParams()
    s = np.linspace(-0.1, 1.0, 2001)
    k = p.kernel(s)
    assert k.max() == pytest.approx(1.0, abs=1e-4) and np.all(k[s <= 0] == 0)   # peak 1 by construction


def test_attended_squash_is_reported_after_the_event_and_gives_dopamine():
    r = rate_rec().observe([SQUASH], attended="squashable", t_end=1.5)
    assert isinstance(r, Recognition)
    (rep,) = r.recognised(kind="squash", object="squashable")
    # onset after event + latency (the STS kernel starts at the latency), well before the decay
    assert SQUASH.time + RecognitionParams().latency < rep["onset"] < SQUASH.time + 0.3
    assert rep["attended"] and rep["strength"] == pytest.approx(1.0, abs=0.02)
    assert rep["f5m_onset"] is not None and rep["f5m_onset"] >= rep["onset"]
    reward = AttentionGate(True).reward(r, attended="squashable", effect="squash")
    da = RewardPredictionError("positive")(reward, expected=0.0)
    assert da > 0.5
    # population activity with a time course: PF rises after the onset, not before
    pf = r.pool_rates["PF"][:, RECOGNISED_KINDS.index("squash") * 3 + 1]
    assert pf[r.t < SQUASH.time].max() == 0.0 and pf.max() > 50.0
    names = {(name, area) for name, area, *_ in r.phases()}
    assert {("recognise", "STS"), ("recognise", "PF"), ("recognise", "F5m"), ("attention_gate", "PF")} <= names


def test_unattended_event_gives_exactly_zero_dopamine_with_the_gate_and_some_without():
    rec = rate_rec()
    rpe = RewardPredictionError("signed")
    gated = rec.observe([SQUASH, BEND], attended="squashable", t_end=2.0, gate=True)
    assert AttentionGate(True).reward(gated, attended="squashable", effect="bend") == 0.0
    assert rpe(AttentionGate(True).reward(gated, effect="bend"), 0.0) == 0.0
    # PF and F5m bend pools are silent: the gate is a gain of exactly 0 on the lever's drive
    k = RECOGNISED_KINDS.index("bend")
    assert np.all(gated.pool_rates["PF"][:, k * 3 + 2] == 0.0) and np.all(gated.pool_rates["F5m"][:, k] == 0.0)
    assert gated.pool_rates["STS"][:, k * 3 + 2].max() > 0            # STS saw it (pre-attentive)
    open_ = rec.observe([SQUASH, BEND], attended="squashable", t_end=2.0, gate=False)
    reward = AttentionGate(False).reward(open_, attended="squashable", effect="bend")
    assert reward > 0.5 and rpe(reward, 0.0) > 0.5
    (rep,) = open_.recognised(kind="bend", attended_only=False)
    assert not rep["attended"] and rep["value"] == -1.0
    assert open_.recognised(kind="bend") == []


def test_expectation_blocks_a_predicted_recognition_reward():
    # mPFC-like expectation per (object, plan): a fully predicted reward teaches nothing
    rec, gate, critic, rpe = rate_rec(), AttentionGate(True), Critic(None, learning_rate=0.5), RewardPredictionError()
    das = []
    for _ in range(8):
        r = rec.observe([SQUASH], attended="squashable", t_end=1.2)
        das.append(rpe.step(critic, ("squashable", "squash"), gate.reward(r, effect="squash")))
    assert das[0] > 0.9 and das[-1] < 0.01


def test_kinds_outside_recognition_and_no_attention():
    rec = rate_rec()
    evs = [{"time": 0.2, "object": "tube", "kind": "lift", "value": 1.0},
           {"time": 0.3, "object": "tube", "kind": "release"},
           {"time": 0.3, "object": "ghost", "kind": "squash"}]
    assert rec.observe(evs, attended="tube", t_end=1.0).reports == []
    r = rec.observe([SQUASH], attended=None, t_end=1.0)
    assert r.reports == [] and AttentionGate(True).reward(r) == 0.0
    # an arm link's touch has touch score 0: not a touch by the hand
    arm = {"time": 0.2, "object": "tube", "kind": "touch", "part": "arm", "value": 0.0}
    assert rec.observe([arm], attended="tube", t_end=1.0).reports == []
    # several touch onsets (one per hand part) close in time are one report
    touches = [{"time": 0.2 + 0.01 * i, "object": "tube", "kind": "touch", "value": 0.6} for i in range(3)]
    assert len(rec.observe(touches, attended="tube", t_end=1.0).recognised(kind="touch")) == 1


@pytest.fixture(scope="module")
def spiking_pair():
    evs = [SQUASH, BEND]
    rate = ActionRecognition(OBJECTS, backend="rate").observe(evs, attended="squashable", t_end=1.5, gate=False)
    spk = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(3), codegen="numpy")
    s = spk.observe(evs, attended="squashable", t_end=1.5, gate=False)
    return rate, s, spk


def test_rate_and_spiking_recognise_the_same_events_with_close_onsets(spiking_pair):
    rate, s, _ = spiking_pair
    key = lambda r: [(x["kind"], x["object"]) for x in r.reports]
    assert key(rate) == key(s) == [("squash", "squashable"), ("bend", "lever")]
    # Tolerance 30 ms: the smoothing window of the spiking pool rate (RecognitionParams.smooth)
    for a, b in zip(rate.reports, s.reports):
        assert abs(a["onset"] - b["onset"]) < 0.03
        assert b["strength"] > 0.7
    assert s.spikes["PF"][0].size > 0 and s.rates["PF"].shape == rate.rates["PF"].shape
    assert rate.spikes == {}


def test_spiking_gate_silences_pf_and_is_reproducible(spiking_pair):
    _, s, spk = spiking_pair
    gated = spk.observe([SQUASH, BEND], attended="squashable", t_end=1.5, gate=True)
    assert AttentionGate(True).reward(gated, effect="bend") == 0.0
    i_pf = gated.spikes["PF"][0]
    lever_bend = [n for n, lab in enumerate(gated.labels["PF"]) if lab == ("bend", "lever")]
    assert not np.isin(i_pf, lever_bend).any()
    # same seed, same observation sequence -> the same spikes (network reused across instances)
    again = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(3), codegen="numpy")
    s2 = again.observe([SQUASH, BEND], attended="squashable", t_end=1.5, gate=False)
    for area in ("STS", "PF", "F5m"):
        np.testing.assert_array_equal(s.spikes[area][0], s2.spikes[area][0])
        np.testing.assert_allclose(s.spikes[area][1], s2.spikes[area][1], atol=1e-9)
    other = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(4), codegen="numpy")
    s3 = other.observe([SQUASH, BEND], attended="squashable", t_end=1.5, gate=False)
    assert not np.array_equal(s.spikes["STS"][0], s3.spikes["STS"][0])


@pytest.mark.parametrize("kw, name", [
    ({"n_sts": 0}, "n_sts"), ({"latency": -0.1}, "latency"), ({"tau_decay": 0.01}, "tau_decay"),
    ({"unattended_gain": 1.5}, "unattended_gain"), ({"threshold": 0.0}, "threshold"),
    ({"dt": 0.01}, "dt"), ({"sts_baseline": 500.0}, "sts_baseline"), ({"j_sts_pf": 0.001}, "j_sts_pf"),
    ({"p_connect": 0.0}, "p_connect"), ({"touch_floor": 1.5}, "touch_floor"),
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
        (lambda: rec.observe([SQUASH], attended="cup"), "attended"),
        (lambda: rec.observe([SQUASH], t_end=-1), "t_end"),
        (lambda: rec.observe([{"object": "tube", "kind": "touch"}]), "time"),
        (lambda: AttentionGate("yes"), "enabled"),
        (lambda: AttentionGate().reward(rec.observe([]), effect="lift"), "effect"),
    ]:
        with pytest.raises(ParameterError, match=name):
            call()


def test_events_of_a_scripted_squash_in_the_world_are_recognised_on_the_attended_object():
    from neurocausal.worlds import World
    from neurocausal.worlds.plans import run_plan

    w = World(objects=("squashable", "tube"))
    w.reset(seed=1, options={"region": "restricted"})
    run_plan(w, "squash", "squashable")
    assert any(e.kind == "squash" for e in w.events)
    rec = ActionRecognition(("squashable", "tube"), backend="rate")
    r = rec.observe(w.events, attended="squashable", t_end=w.time + 0.3)
    (rep,) = r.recognised(kind="squash")
    squash_t = min(e.time for e in w.events if e.kind == "squash")
    assert rep["object"] == "squashable" and rep["event_time"] == pytest.approx(squash_t)
    assert rep["onset"] > squash_t and AttentionGate().reward(r, effect="squash") > 0.9
    # attending to the tube instead: the squash rewards nothing
    other = rec.observe(w.events, attended="tube", t_end=w.time + 0.3)
    assert AttentionGate().reward(other, effect="squash") == 0.0 and other.recognised(object="squashable") == []


def test_spiking_networks_are_shared_per_structure_and_constants():
    from neurocausal.backends.simulator import simulator

    evs = [SQUASH]
    a = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(5), codegen="numpy")
    ra = a.observe(evs, attended="squashable", t_end=1.0)
    # a stronger STS -> PF synapse (same structure) must not reuse the first network's constants
    b = ActionRecognition(OBJECTS, params=RecognitionParams(j_sts_pf=0.25), backend="spiking", seeds=SeedTree(5),
                          codegen="numpy")
    rb = b.observe(evs, attended="squashable", t_end=1.0)
    np.testing.assert_array_equal(ra.spikes["STS"][0], rb.spikes["STS"][0])          # same input spikes
    assert rb.spikes["PF"][0].size > 1.3 * ra.spikes["PF"][0].size                   # stronger drive
    keys = [k for k in simulator().networks["recognition"] if k[-1] == "numpy"]
    assert len(keys) >= 2


def test_summary_is_json():
    import json

    r = rate_rec().observe([SQUASH], attended="squashable", t_end=1.0)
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
        ev = [{"time": 0.4, "object": obj, "kind": kind, "part": "palm", "value": 0.6}]
        ref = rate.observe(ev, attended=obj, t_end=1.2).reports
        diffs = []
        for seed in range(20):
            s = ActionRecognition(OBJECTS, backend="spiking", seeds=SeedTree(seed)).observe(ev, attended=obj, t_end=1.2)
            assert [(x["kind"], x["object"]) for x in s.reports] == [(kind, obj)]
            diffs.append(s.reports[0]["onset"] - ref[0]["onset"])
        assert abs(np.mean(diffs)) < 0.025 and np.max(np.abs(diffs)) < 0.035
