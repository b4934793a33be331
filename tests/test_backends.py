"""Two realisations of one circuit: rate (numpy) and spiking (brian2) share weights and
decode the same values (DESIGN "Two realisations of one circuit").

Fast tests use a 10x10 -> 20x20 map and the numpy codegen target (no Cython compile); the
full 400 -> 1600 Cython agreement is marked slow.
"""
import numpy as np
import pytest

from neurocausal.backends.rate import RateMap
from neurocausal.errors import ParameterError
from neurocausal.plasticity import RewardModulatedSTDP, ThreeFactorRule
from neurocausal.population import GridCode
from neurocausal.projection import PopulationMap, SpikingParams, WTAParams

spiking = pytest.importorskip("neurocausal.backends.spiking")
SpikingMap = spiking.SpikingMap

L1 = L2 = 0.3


def ik_elbow_down(x):
    """Retinal (x, y) in [-1, 1]^2 -> (shoulder, elbow) of a 2-link arm (one solution)."""
    px, py = 0.30 + 0.12 * x[..., 0], 0.05 + 0.12 * x[..., 1]
    c = (px**2 + py**2 - L1**2 - L2**2) / (2 * L1 * L2)
    e = np.arccos(np.clip(c, -1, 1))
    s = np.arctan2(py, px) - np.arctan2(L2 * np.sin(e), L1 + L2 * np.cos(e))
    return np.stack([s, e], axis=-1)


def trained_map(retina_shape, joint_shape, n_touches, seed=0, name="reach_test"):
    """A reach map trained as issue 4 will: Hebbian three-factor association of the retinal
    code with the code of the arm's actual joint angles at a touch, dopamine = touch score."""
    rng = np.random.default_rng(seed)
    retina = GridCode(retina_shape)
    joints = GridCode(joint_shape, low=(-1.2, 0.4), high=(0.8, 2.6))
    m = PopulationMap(retina, joints, name=name)
    rule = ThreeFactorRule(learning_rate=0.05, w_max=1.0)
    X = rng.uniform(-1, 1, (n_touches, 2))
    Q = ik_elbow_down(X)
    for x, q, score in zip(retina.encode(X), joints.encode(Q), rng.uniform(0.5, 1.0, n_touches)):
        rule.update(m.weights, x, q, dopamine=score)
    return m


@pytest.fixture(scope="module")
def small():
    return trained_map((10, 10), (20, 20), 1500)


def _agreement(m, spk, n_inputs, seed):
    rng = np.random.default_rng(seed)
    rate = RateMap(m)
    X = rng.uniform(-0.9, 0.9, (n_inputs, 2))
    ds, dr = [], []
    for x in X:
        a = m.pre.encode(x)
        ds.append(m.post.decode(spk.run(a)))
        dr.append(m.post.decode(rate.run(a)))
    ds, dr = np.array(ds), np.array(dr)
    diff = np.abs(ds - dr).max(axis=1) / m.post.spacing.min()  # in grid spacings, worst axis
    err_rate = np.abs(dr - ik_elbow_down(X)).max(axis=1) / m.post.spacing.min()
    return diff, err_rate


def test_rate_and_spiking_decode_the_same_value_for_a_trained_map(small):
    # Tolerance: within half a post-grid spacing on both axes for >= 95% of 100 random inputs.
    # The realisations share the drive; what differs is Poisson noise in ~10-spike counts,
    # which can move the winner to a neighbour (the local refinement then recovers most of
    # it). Measured: median 0.09, 95th percentile 0.21, max 0.33 spacings (seed 1).
    spk = SpikingMap(small, seed=3, codegen="numpy")
    diff, err_rate = _agreement(small, spk, 100, seed=1)
    assert np.all(np.isfinite(diff))
    assert np.mean(diff <= 0.5) >= 0.95, np.percentile(diff, [50, 95, 100])
    assert np.median(diff) <= 0.25
    # Learning changed something: the trained map reaches the true joint angles
    # (an untrained map has W = 0 and reads out nothing).
    assert np.mean(err_rate <= 1.5) >= 0.9, np.percentile(err_rate, [50, 90])
    assert np.all(np.isnan(small.post.decode(RateMap(PopulationMap(small.pre, small.post)).run(small.pre.encode([0, 0])))))


@pytest.mark.slow
def test_full_size_cython_agreement():
    # The issue-4 sizes: retina 20x20 (400) -> F2/F4 40x40 (1600), cython target, 200 inputs.
    # Same tolerance as the fast test; measured median 0.10, 95th pct 0.22, max 0.51 spacings.
    m = trained_map((20, 20), (40, 40), 3000, name="reach_full_test")
    spk = SpikingMap(m, seed=5, codegen="cython")
    diff, err_rate = _agreement(m, spk, 200, seed=2)
    assert np.mean(diff <= 0.5) >= 0.95, np.percentile(diff, [50, 95, 100])
    assert np.mean(err_rate <= 2.0) >= 0.9


def test_same_seed_same_result_per_realisation(small):
    from neurocausal.seeding import SeedTree

    a = small.pre.encode([0.2, -0.3])
    seed = SeedTree(11).child("reach_map").int_seed("brian2")  # one seed in, a tree out
    runs = []
    for _ in range(2):
        spk = SpikingMap(small, seed=seed, codegen="numpy")
        runs.append([spk.run(a) for _ in range(3)])
    assert all(np.array_equal(x, y) for x, y in zip(*runs))
    assert not np.array_equal(runs[0][0], runs[0][1])  # successive trials differ
    other = SpikingMap(small, seed=SeedTree(12).child("reach_map").int_seed("brian2"), codegen="numpy").run(a)
    assert not np.array_equal(other, runs[0][0])
    noisy = PopulationMap(small.pre, small.post, small.weights, wta=WTAParams(noise=0.1))
    r1, r2 = RateMap(noisy).run(a, rng=np.random.default_rng(4)), RateMap(noisy).run(a, rng=np.random.default_rng(4))
    assert np.array_equal(r1, r2) and not np.array_equal(r1, RateMap(noisy).run(a, rng=np.random.default_rng(5)))


def test_realisations_share_the_weights_in_place(small):
    m = PopulationMap(small.pre, small.post, small.weights.copy(), name="shared_test")
    spk, rate = SpikingMap(m, seed=0, codegen="numpy"), RateMap(m)
    a = m.pre.encode([0.0, 0.0])
    assert spk.run(a).sum() > 0 and rate.run(a).sum() > 0
    saved = m.weights.copy()
    m.weights[...] = 0.0  # e.g. a reset; the next run of both must see it
    assert spk.run(a).sum() == 0 and rate.run(a).sum() == 0
    m.weights[...] = saved
    assert spk.run(a).sum() > 0
    for r, name in ((spk, "spiking"), (rate, "rate")):
        info = r.info()
        assert info["realisation"] == name and info["versions"]["numpy"] and "codegen" in info
    assert spk.info()["codegen"] == "numpy" and spk.info()["versions"]["brian2"]


def test_reward_modulated_stdp_on_a_spiking_map_writes_back_to_the_shared_weights(small):
    m = PopulationMap(small.pre, small.post, np.clip(small.weights, 0.0, 0.9), name="plastic_test")
    rule = RewardModulatedSTDP(learning_rate=2.0)
    spk, rate = SpikingMap(m, seed=0, codegen="numpy", plasticity=rule), RateMap(m)
    a = m.pre.encode([0.3, 0.3])
    w0 = m.weights.copy()
    spk.run(a)
    assert np.array_equal(m.weights, w0)  # spikes alone, no dopamine: no change
    tr = spk.traces()
    assert np.abs(tr["c"]).max() > 0 and tr["d"].max() == 0
    y0 = rate.run(a)
    spk.deliver_dopamine(1.0)
    spk.run(np.zeros(m.n_pre), duration=1.0)  # let c*d integrate
    dW = m.weights - w0
    assert np.abs(dW).max() > 1e-3  # learning changed the shared weights
    # Potentiated where eligibility was positive (pre-before-post pairs), depressed where negative.
    c = tr["c"]
    assert np.all(dW[c > 0.05] > 0) and np.all(dW[c < -0.05] < 0)
    assert not np.array_equal(rate.run(a), y0)  # the rate twin sees the learned weights


def test_plastic_map_weights_follow_the_synapses_through_runs_dopamine_and_silences(small):
    """The map's weights are read back from the synapses by what moved (`SpikingMap._read_back`):
    after every step they equal a full read of the caught-up synapses, also when the weights
    were rewritten from outside in between (as a rate update does), above w_max included."""
    from neurocausal.backends.spiking import _state

    m = PopulationMap(small.pre, small.post, np.clip(small.weights, 0.0, 0.9), name="plastic_follow")
    rule = RewardModulatedSTDP(learning_rate=2.0)
    spk = SpikingMap(m, seed=0, codegen="numpy", plasticity=rule)
    a = m.pre.encode([0.3, 0.3])

    def full_read():
        st = rule.catch_up(_state(spk.syn), spk.t)
        return st["w"].reshape(m.n_pre, m.n_post).T

    w0 = m.weights.copy()
    steps = [lambda: spk.run(a), lambda: spk.deliver_dopamine(1.5), lambda: spk.run(a, duration=0.3),
             lambda: spk.elapse(0.4), lambda: m.weights.__setitem__(slice(None), np.clip(m.weights * 1.3, 0, None)),
             lambda: spk.run(a), lambda: spk.deliver_dopamine(-0.5), lambda: spk.elapse(1.0)]
    for k, step in enumerate(steps):
        step()
        if k != 4:   # (step 4 writes the map; the synapses take it at the next step)
            np.testing.assert_array_equal(m.weights, full_read(), err_msg=f"step {k}")
    assert m.weights.max() <= rule.w_max and not np.array_equal(m.weights, w0)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda m: RateMap(m).run(np.ones(3)), "pre_activity"),
        (lambda m: RateMap(m).run(np.full(m.n_pre, np.nan)), "pre_activity"),
        (lambda m: RateMap(m).run(np.full(m.n_pre, 2.0)), "pre_activity"),
        (lambda m: PopulationMap(m.pre, m.post, -m.weights), "weights"),
        (lambda m: PopulationMap(m.pre, m.post, np.ones((3, 3))), "weights"),
        (lambda m: SpikingParams(tau_m=-0.01), "tau_m"),
        (lambda m: SpikingParams(max_rate=-5.0), "max_rate"),
        (lambda m: SpikingParams(dt=0.01), "dt"),
        (lambda m: WTAParams(threshold=1.5), "threshold"),
        (lambda m: WTAParams(noise=-1.0), "noise"),
        (lambda m: SpikingMap(m, codegen="cpp"), "codegen"),
        (lambda m: SpikingMap(m, window=-0.2, codegen="numpy"), "window"),
        (lambda m: SpikingMap(m, seed=-1, codegen="numpy"), "seed"),
        (lambda m: SpikingMap(m, codegen="numpy").deliver_dopamine(1.0), "plasticity"),
    ],
)
def test_errors_name_the_parameter(small, call, name):
    with pytest.raises(ParameterError, match=name):
        call(small)


@pytest.mark.parametrize("plastic", [False, True])
def test_reusing_code_objects_gives_bit_identical_results(small, plastic):
    # The speed-up keeps brian2's code objects across runs: it must change nothing, also
    # when inputs, weights (in place) and plastic traces change between runs.
    results = []
    for reuse in (False, True):
        m = PopulationMap(small.pre, small.post, np.clip(small.weights, 0, 0.9), name="reuse_test")
        rule = RewardModulatedSTDP(learning_rate=2.0) if plastic else None
        spk = SpikingMap(m, seed=7, codegen="numpy", plasticity=rule, reuse_code=reuse)
        out = []
        for k, x in enumerate([(0.1, 0.2), (-0.5, 0.4), (0.7, -0.7)]):
            out.append(spk.run(m.pre.encode(x)))
            if plastic:
                spk.deliver_dopamine(0.5)
            else:
                m.weights[:, k] *= 0.5
        out.append(m.weights.copy())
        results.append(out)
    assert all(np.array_equal(a, b) for a, b in zip(*results))


def test_poisson_trains_have_the_law_of_a_bernoulli_draw_per_step():
    """The SpikingMap input: counts Binomial(n_steps, r dt) (mean and variance within 4
    standard errors over 4000 trains), spike steps uniform (chi-square over 10 bins below its
    0.999 quantile), at most one spike per neuron and step, sorted by step then neuron."""
    from scipy import stats

    from neurocausal.backends.spiking import poisson_trains

    rng = np.random.default_rng(3)
    rates = np.array([0.0, 5.0, 50.0, 200.0])
    dt, n_steps, reps = 2e-4, 1000, 4000
    counts = np.zeros((reps, rates.size))
    step_hist = np.zeros(10)
    for r in range(reps):
        idx, steps = poisson_trains(rates, dt, n_steps, rng)
        assert np.all(np.diff(steps) >= 0)
        same_step = np.diff(steps) == 0
        assert np.all(np.diff(idx)[same_step] > 0)      # sorted by neuron within a step, no doubles
        counts[r] = np.bincount(idx, minlength=rates.size)
        step_hist += np.bincount(steps * 10 // n_steps, minlength=10)
    p = rates * dt
    mean, var = n_steps * p, n_steps * p * (1 - p)
    assert np.all(counts[:, 0] == 0)                    # a silent input never spikes
    se_mean = np.sqrt(var[1:] / reps)
    assert np.all(np.abs(counts[:, 1:].mean(0) - mean[1:]) < 4 * se_mean)
    se_var = var[1:] * np.sqrt(2.0 / (reps - 1))
    assert np.all(np.abs(counts[:, 1:].var(0, ddof=1) - var[1:]) < 4 * se_var)
    chi2 = ((step_hist - step_hist.mean()) ** 2 / step_hist.mean()).sum()
    assert chi2 < stats.chi2.ppf(0.999, 9)


def test_poisson_trains_same_seed_same_trains_and_bad_rates_named():
    from neurocausal.backends.spiking import poisson_trains

    a = poisson_trains(np.full(50, 100.0), 2e-4, 500, np.random.default_rng(9))
    b = poisson_trains(np.full(50, 100.0), 2e-4, 500, np.random.default_rng(9))
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    with pytest.raises(ParameterError, match="poisson_trains.rates"):
        poisson_trains(np.array([-1.0, 10.0]), 2e-4, 10, np.random.default_rng(0))
    with pytest.raises(ParameterError, match="poisson_trains.rates"):
        poisson_trains(np.array([1e5]), 2e-4, 10, np.random.default_rng(0))


@pytest.mark.parametrize("reuse", [False, True])
def test_the_input_layer_plays_exactly_the_drawn_trains(small, reuse):
    """Across runs whose spike counts grow past the input arrays' capacity (weak, then strong
    input), the recorded input spikes are the trains `poisson_trains` draws for that run's
    seed, and no padding spike is ever played."""
    from neurocausal.backends.spiking import _run_seed, poisson_trains

    m = PopulationMap(small.pre, small.post, small.weights.copy(), name="trains_test")
    spk = SpikingMap(m, seed=5, codegen="numpy", reuse_code=reuse)
    p = m.spiking
    n_steps = int(round(spk.window / p.dt))
    for k, gain in enumerate([0.05, 0.05, 1.0, 0.3, 1.0]):
        a = np.clip(gain * m.pre.encode((0.2 * k - 0.4, 0.1)) * 3.0, 0.0, 1.0)
        spk.run(a, record=True)
        rec = spk.last_record["inp"]
        idx, steps = poisson_trains(a * p.max_rate, p.dt, n_steps, np.random.default_rng(_run_seed(5, k)))
        got = np.lexsort((rec["i"], np.rint(rec["t"] / p.dt)))
        assert np.array_equal(rec["i"][got], idx)
        assert np.array_equal(np.rint(rec["t"][got] / p.dt).astype(int), steps)
    assert spk._capacity > 0


def test_maps_share_their_brian2_names_and_keep_their_own_state(small):
    """Every `SpikingMap` names its brian2 objects alike (one compiled module per structure,
    not one per instance): two plastic maps run in turn give what each gives alone."""
    def build(seed):
        m = PopulationMap(small.pre, small.post, np.clip(small.weights, 0, 0.9), name=f"names_{seed}")
        return m, SpikingMap(m, seed=seed, codegen="numpy", plasticity=RewardModulatedSTDP(learning_rate=2.0))

    xs = [(0.1, 0.2), (-0.5, 0.4)]

    def steps(m, spk, x):
        out = spk.run(m.pre.encode(x))
        spk.deliver_dopamine(0.5)
        return out

    alone = []
    for seed in (3, 4):
        m, spk = build(seed)
        alone.append([steps(m, spk, x) for x in xs] + [m.weights.copy()])
    (m3, s3), (m4, s4) = build(3), build(4)
    assert s3.net.name == s4.net.name and s3.syn.name == s4.syn.name
    turns = [[], []]
    for x in xs:
        turns[0].append(steps(m3, s3, x))
        turns[1].append(steps(m4, s4, x))
    turns[0].append(m3.weights.copy())
    turns[1].append(m4.weights.copy())
    for a, b in zip(alone, turns):
        assert all(np.array_equal(u, v) for u, v in zip(a, b))
    assert not np.array_equal(turns[0][0], turns[1][0])   # two seeds, two results: the test can fail
