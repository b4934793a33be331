"""dlPFC action selection biased by AIP affordances learned from cIPS shape features, and
the mPFC expected effect (thesis §5.1.4, §5.1.6)."""
import numpy as np
import pytest

from neurocausal.circuits.parietal import PLANS, CIPS, CIPS_WITHOUT_DISPERSION, AffordanceParams, Affordances, CIPSParams, shape_vector
from neurocausal.circuits.prefrontal import ActionSelection, ExpectedEffect, Selection, SelectionParams
from neurocausal.errors import ParameterError
from neurocausal.reward import RewardPredictionError
from neurocausal.seeding import SeedTree

RIGHT = {"tube": "grasp", "squashable": "squash", "lever": "bend"}


@pytest.fixture(scope="module")
def shapes():
    """cIPS features of each object at 30 random placements in the full workspace (camera)."""
    from neurocausal.worlds import World

    out = {}
    for kind in RIGHT:
        w = World(objects=(kind,))
        feats = []
        for s in range(30):
            w.reset(seed=1000 + s)
            p = w.percept(kind)
            feats.append({"area": p.area, "elongation": p.elongation, "orientation": p.orientation,
                          "dispersion": p.dispersion})
        out[kind] = feats
    return out


def test_dispersion_tells_varied_tubes_from_squashables():
    """Sizes and tilts drawn per placement (`VARIED`): without the dispersion axis some tube
    and squashable codes nearly coincide; with it, no pair is alike (cosine < 0.1)."""
    from dataclasses import replace

    from neurocausal.worlds import World, WorldConfig
    from neurocausal.worlds.objects import VARIED

    feats = {}
    for kind in ("tube", "squashable"):
        w = World(objects=(kind,), config=replace(WorldConfig(), variation=VARIED))
        feats[kind] = []
        for s in range(40):
            w.reset(seed=2000 + s)
            feats[kind].append(w.percept(kind))
    assert max(p.dispersion for p in feats["tube"]) < 0.17 < 0.5 < min(p.dispersion for p in feats["squashable"])

    def worst(code):
        t = np.array([code.encode(p) for p in feats["tube"]])
        q = np.array([code.encode(p) for p in feats["squashable"]])
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return float((t @ q.T).max())

    assert worst(CIPS(CIPS_WITHOUT_DISPERSION)) > 0.5
    assert worst(CIPS()) < 0.1


def reward_of(kind, plan):
    # What the world would reward: a touch happens on every object (the graded touch
    # reward, 0.25, thesis §4.1.2); the object's own effect rewards fully; others nothing.
    return 1.0 if plan == RIGHT[kind] else (0.25 if plan == "touch" else 0.0)


def accuracy(aip, sel, shapes, split):
    hits = [sel.select(aip.bias(f), explore=0.0).plan == RIGHT[k] for k, fs in shapes.items() for f in split(fs)]
    return float(np.mean(hits))


def test_learned_affordances_make_the_right_plan_win_on_each_shape(shapes):
    aip, sel = Affordances(), ActionSelection(rng=SeedTree(1).rng("dlPFC"))
    train, test = (lambda fs: fs[:20]), (lambda fs: fs[20:])
    before = {k: [sel.select(aip.bias(f), explore=0.0).plan for f in test(fs)] for k, fs in shapes.items()}
    assert np.all(aip.bias(shapes["lever"][0]) == 0.0)            # no plan favoured before learning
    assert accuracy(aip, sel, shapes, test) < 0.6                  # ... so no better than chance-ish
    rng = np.random.default_rng(2)
    for epoch in range(4):
        for kind, fs in shapes.items():
            for f in train(fs):
                # exploration: dlPFC picks with a large noise, the world rewards, AIP learns
                plan = sel.select(aip.bias(f), explore=1.0).plan
                aip.learn(f, plan, aip.error(f, plan, reward_of(kind, plan)))
                other = PLANS[rng.integers(len(PLANS))]
                aip.learn(f, other, aip.error(f, other, reward_of(kind, other)))
    for kind, fs in shapes.items():
        chosen = [sel.select(aip.bias(f), explore=0.0).plan for f in test(fs)]
        assert np.mean([c == RIGHT[kind] for c in chosen]) >= 0.9, (kind, chosen, before[kind])
    assert aip.n_updates > 0 and aip.weights.max() > 0.5


def test_wta_holds_one_winner_through_execution():
    sel = ActionSelection(rng=3)
    s = sel.select(np.array([0.2, 0.6, 0.1, 0.0]))
    assert isinstance(s, Selection) and s.plan == "grasp" and s.winner_rate > 0.9
    assert np.isfinite(s.decided_at) and s.decided_at < 0.2
    final = s.activity[-1]
    assert (final > 0.9).sum() == 1 and np.all(np.delete(final, s.index) < 0.1)
    held = sel.hold(1.0)                                 # input removed: the winner stays active
    assert np.all(held[:, s.index] > 0.9) and np.all(np.delete(held, s.index, axis=1) < 0.1)
    assert sel.neurons(held).shape == (held.shape[0], 4 * sel.params.n_per_plan)
    # exploration: a large noise lets other plans win sometimes
    plans = {ActionSelection(rng=k).select(np.array([0.2, 0.6, 0.1, 0.0]), explore=1.0).plan for k in range(30)}
    assert len(plans) >= 3
    masked = sel.select(np.array([0.2, 0.6, 0.1, 0.0]), mask=[True, False, True, True])
    assert masked.plan == "touch"


def test_mpfc_expected_effect_feeds_vta():
    cips = CIPS()
    a = cips.encode({"area": 1.7e-3, "elongation": 0.14, "orientation": 0.0, "dispersion": 0.63})
    for mode in ("positive", "signed"):
        mpfc = ExpectedEffect(cips.n, rpe=RewardPredictionError(mode))
        assert mpfc.effect("squash") == "squash"
        das = [mpfc.dopamine(a, "squash", 1.0)[0] for _ in range(30)]
        assert das[0] == pytest.approx(1.0) and das[-1] < 0.05      # a predicted effect teaches little
        d_fail, v = mpfc.dopamine(a, "squash", 0.0)                 # the predicted effect fails
        assert v > 0.9 and (d_fail == 0.0 if mode == "positive" else d_fail < -0.9)
        assert mpfc.expectation(a, "bend") == 0.0


def test_shape_vector_and_parameters():
    f = {"area": 1e-3, "elongation": 0.5, "orientation": np.pi / 4, "dispersion": 1.0}
    assert shape_vector(f) == pytest.approx([-3.0, 0.0, 0.5, 0.0])
    assert shape_vector(f, 3) == pytest.approx([-3.0, 0.0, 0.5])
    old = CIPS_WITHOUT_DISPERSION   # files before dispersion
    assert CIPS(old).n == 16 * 36 * 9 and CIPS().n == 16 * 36 * 9 * 8
    assert CIPS(old).encode({k: v for k, v in f.items() if k != "dispersion"}).shape == (CIPS(old).n,)
    cips3 = CIPS(old)
    tube = cips3.encode({"area": 1.19e-3, "elongation": 0.15, "orientation": np.pi / 2})
    squashable = cips3.encode({"area": 1.29e-3, "elongation": 0.13, "orientation": 0.0})
    assert tube @ squashable / np.linalg.norm(tube) / np.linalg.norm(squashable) < 0.2   # an axial elongation
    g = {"area": 1e-3, "elongation": 0.1, "orientation": 0.0, "dispersion": 0.3}
    for bad, name in [
        (lambda: shape_vector({"area": 0.0, "elongation": 0.1, "orientation": 0.0}), "area"),
        (lambda: shape_vector({"elongation": 0.1, "orientation": 0.0}), "area"),
        (lambda: shape_vector({"area": 1e-3, "elongation": 0.1}), "orientation"),
        (lambda: shape_vector([1.0, 2.0]), "shape_features"),
        (lambda: shape_vector({"area": 1e-3, "elongation": 0.1, "orientation": 0.0}), "dispersion"),
        (lambda: shape_vector({**g, "dispersion": 0.1}), "dispersion"),
        (lambda: shape_vector(g, 5), "shape_vector.n"),
        (lambda: CIPSParams(shape=(5, 5, 5, 5), low=(0, 0, 0), high=(1, 1, 1)), "low/high"),
        (lambda: CIPSParams(shape=(1, 5, 5)), "shape"),
        (lambda: CIPSParams(shape=(5, 5)), "shape"),
        (lambda: CIPSParams(low=(-2.0, 0.0, 0.0, 0.0), high=(-3.0, 1.0, 1.0, 1.0)), "low/high"),
        (lambda: AffordanceParams(learning_rate=0.0), "learning_rate"),
        (lambda: AffordanceParams(initial=2.0), "initial"),
        (lambda: Affordances().learn(g, "kick", 1.0), "plan"),
        (lambda: Affordances().learn(g, "grasp", float("nan")), "dopamine"),
        (lambda: SelectionParams(self_excitation=0.9), "self_excitation"),
        (lambda: SelectionParams(dt=0.05), "dt"),
        (lambda: SelectionParams(win_rate=0.3), "win_rate"),
        (lambda: ActionSelection(plans=("touch",)), "plans"),
        (lambda: ActionSelection().select(np.zeros(3)), "aip_bias"),
        (lambda: ActionSelection().select(None, explore=-1.0), "explore"),
        (lambda: ActionSelection().hold(0.5), "hold"),
        (lambda: ExpectedEffect(10).dopamine(np.ones(9), "grasp", 1.0), "context"),
        (lambda: ExpectedEffect(10, rpe="signed"), "rpe"),
    ]:
        with pytest.raises(ParameterError, match=name):
            bad()


def test_brain_builds_the_stage3_areas_and_wiring():
    from neurocausal.circuits.brain import Brain, BrainConfig

    b = Brain([[-1.0, 2.5], [0.0, 2.6]], BrainConfig(backend="rate"))
    assert b.recognition is None and "AIP" not in b.areas
    rec = b.add_recognition()
    aip, dlpfc, mpfc = b.add_selection()
    assert {"STS/PF/F5m", "AIP", "dlPFC", "mPFC"} <= set(b.areas) and rec.backend == "rate"
    assert mpfc.rpe.mode == b.config.vta.mode and dlpfc.plans == aip.plans == PLANS
    edges = {(e.source, e.target): e for e in Brain.projections()}
    for src, dst in [("STS", "PF"), ("PF", "F5m"), ("attention", "PF"), ("AIP", "dlPFC"), ("dlPFC", "F5"),
                     ("mPFC", "VTA"), ("PF", "VTA"), ("cIPS", "AIP")]:
        assert (src, dst) in edges, (src, dst)
    assert edges[("cIPS", "AIP")].plastic and edges[("attention", "PF")].kind == "modulatory"
    rec.backend = dlpfc.backend = "spiking"   # (switching the brain to spiking would build its F2/F4 network)
    b.set_backend("rate")
    assert rec.backend == dlpfc.backend == "rate"


def test_spiking_dlpfc_picks_the_rate_winner_holds_it_and_is_reproducible():
    """Spiking realisation (numpy codegen, about 0.5 s of network per selection and hold)."""
    from neurocausal.circuits.prefrontal import SpikingSelectionParams

    bias = np.array([0.1, 0.6, 0.0, 0.2])
    rate = ActionSelection(rng=0).select(bias)
    for seed in (0, 1):
        sel = ActionSelection(rng=seed, backend="spiking", codegen="numpy")
        s = sel.select(bias)
        assert s.plan == rate.plan == "grasp" and s.spikes is not None and np.isfinite(s.decided_at)
        held = sel.hold(0.4)
        assert held[-10:, s.index].mean() > 0.3                       # the winner holds itself (> 60 Hz)
        assert np.all(np.delete(held[-10:], s.index, axis=1) == 0.0)  # the others are silent
    a = ActionSelection(rng=5, backend="spiking", codegen="numpy").select(np.zeros(4))
    b = ActionSelection(rng=5, backend="spiking", codegen="numpy").select(np.zeros(4))
    np.testing.assert_array_equal(a.spikes[0], b.spikes[0])
    assert a.plan == b.plan and (a.activity[-1] > 0.1).sum() == 1      # a tie resolves to one plan
    with pytest.raises(ParameterError, match="tau_inh"):
        SpikingSelectionParams(tau_inh=0.02)
    with pytest.raises(ParameterError, match="backend"):
        ActionSelection(backend="gpu")


@pytest.mark.slow
def test_spiking_and_rate_dlpfc_agree_when_the_bias_is_clear():
    """Measured (cython, 60 random biases in [0, 1]^4): same winner 80 % overall; 36/36 when the
    top bias leads by >= 0.1, 6/16 below 0.05 (there spike noise decides, like exploration)."""
    rng = np.random.default_rng(0)
    spk, rate = ActionSelection(rng=1, backend="spiking"), ActionSelection(rng=1)
    for _ in range(30):
        b = rng.random(4)
        top = np.sort(b)
        if top[-1] - top[-2] >= 0.1:
            assert spk.select(b).plan == rate.select(b, explore=0.0).plan
