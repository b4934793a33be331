"""Three-factor plasticity: rate rule and reward-modulated STDP (Izhikevich 2007).

brian2 tests use the numpy codegen target (no Cython compile in the fast suite).
"""
import numpy as np
import pytest

from neurocausal.errors import ParameterError
from neurocausal.plasticity import RewardModulatedSTDP, ThreeFactorRule

b2 = pytest.importorskip("brian2")


# -- rate form ------------------------------------------------------------------------------
def _pre_post(rng):
    return rng.random(6), rng.random(4)


def test_no_dopamine_no_weight_change():
    rng = np.random.default_rng(0)
    W = rng.random((4, 6)) * 0.5
    W0 = W.copy()
    dW = ThreeFactorRule(0.5).update(W, *_pre_post(rng), dopamine=0.0)
    assert np.array_equal(W, W0) and not dW.any()


@pytest.mark.parametrize("bound", ["soft", "hard"])
def test_sign_of_change_follows_dopamine(bound):
    rng = np.random.default_rng(1)
    pre, post = _pre_post(rng)
    for d in (+0.7, -0.7):
        W = np.full((4, 6), 0.5)
        dW = ThreeFactorRule(0.2, bound=bound).update(W, pre, post, dopamine=d)
        assert np.all(np.sign(dW) == np.sign(d)) and np.abs(dW).sum() > 0
    # Only co-active pairs change: a silent pre neuron keeps its weights.
    pre[2] = 0.0
    W = np.full((4, 6), 0.5)
    ThreeFactorRule(0.2, bound=bound).update(W, pre, post, dopamine=1.0)
    assert np.all(W[:, 2] == 0.5)


def test_weights_cannot_run_away():
    rng = np.random.default_rng(2)
    for rule in (ThreeFactorRule(5.0, w_max=1.0), ThreeFactorRule(5.0, bound="hard"),
                 ThreeFactorRule(1.0, row_max=2.0)):
        W = rng.random((4, 6))
        for k in range(500):
            rule.update(W, *_pre_post(rng), dopamine=rng.normal(0.5, 2.0))
            assert W.min() >= 0.0 and W.max() <= rule.w_max
        if rule.row_max is not None:
            assert W.sum(axis=1).max() <= 2.0 + 1e-9


def test_soft_bound_is_the_stated_equation():
    # atol 1e-12: a closed form, only rounding.
    W = np.array([[0.2, 0.9]])
    dW = ThreeFactorRule(0.1, w_max=1.0).update(W.copy(), pre=[1.0, 0.5], post=[0.8], dopamine=2.0)
    np.testing.assert_allclose(dW, 0.1 * 2.0 * np.outer([0.8], [1.0, 0.5]) * (1.0 - np.array([[0.2, 0.9]])), atol=1e-12)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: ThreeFactorRule(-0.1), "learning_rate"),
        (lambda: ThreeFactorRule(0.1, w_max=0), "w_max"),
        (lambda: ThreeFactorRule(0.1, bound="none"), "bound"),
        (lambda: ThreeFactorRule(0.1).update(np.zeros((4, 6)), np.ones(5), np.ones(4), 1.0), "pre"),
        (lambda: ThreeFactorRule(0.1).update(np.zeros((4, 6)), np.ones(6), [np.nan] * 4, 1.0), "post"),
        (lambda: ThreeFactorRule(0.1).update(np.zeros((4, 6)), np.ones(6), np.ones(4), np.inf), "dopamine"),
        (lambda: RewardModulatedSTDP(tau_c=-1.0), "tau_c"),
        (lambda: RewardModulatedSTDP(tau_d=0.0), "tau_d"),
        (lambda: RewardModulatedSTDP(learning_rate=-1.0), "learning_rate"),
        (lambda: RewardModulatedSTDP(a_plus=-1.0), "a_plus"),
    ],
)
def test_errors_name_the_parameter(call, name):
    with pytest.raises(ParameterError, match=name):
        call()


# -- spiking form -----------------------------------------------------------------------------
def test_numpy_catch_up_matches_the_analytic_traces():
    # atol 1e-12: the closed form of c, d and the integral of c*d, only rounding.
    rule = RewardModulatedSTDP()
    st = {k: np.array([v]) for k, v in dict(w=0.3, c=0.8, d=0.5, apre=1.0, apost=-1.5, tlast=0.0).items()}
    rule.catch_up(st, 0.7)
    c, d, dw = rule.analytic(0.8, 0.5, 0.7)
    assert st["c"][0] == pytest.approx(0.8 * np.exp(-0.7 / 1.0), abs=1e-12) == pytest.approx(c, abs=1e-12)
    assert st["d"][0] == pytest.approx(0.5 * np.exp(-0.7 / 0.2), abs=1e-12) == pytest.approx(d, abs=1e-12)
    assert st["w"][0] == pytest.approx(0.3 + dw, abs=1e-12)
    # The integral against a fine numerical quadrature of c(t) d(t) (rtol 1e-6, trapezoid).
    t = np.linspace(0, 0.7, 200001)
    assert dw == pytest.approx(np.trapezoid(0.8 * np.exp(-t / 1.0) * 0.5 * np.exp(-t / 0.2), t), rel=1e-6)



@pytest.mark.parametrize("common", [True, False])
def test_catch_up_is_bit_for_bit_the_dense_closed_form(common):
    # catch_up computes only the entries that change (sparse traces, a shared update time):
    # it must equal the elementwise closed form (`advance` and the trace decays) exactly, with
    # weights pushed past both bounds, zero and signed traces, and mixed update times.
    rule = RewardModulatedSTDP(learning_rate=5.0)
    rng = np.random.default_rng(3)
    n = 20000
    sparse = lambda frac: np.where(rng.random(n) < frac, rng.normal(0, 3, n), 0.0)  # noqa: E731
    st = {"w": rng.random(n), "c": sparse(0.01), "d": rng.normal(0, 1, n), "apre": sparse(0.2),
          "apost": -np.abs(sparse(0.05)), "tlast": np.full(n, 1.25)}
    st["c"][:50] = 80.0      # large eligibility: these weights run into a bound
    st["d"][:25], st["d"][25:50] = 2.0, -2.0
    touched = rng.random(n) < (0.1 if common else 0.9)
    st["tlast"][touched] = 1.25 + rng.integers(1, 400, touched.sum()) * 5e-4
    ref = {k: v.copy() for k, v in st.items()}
    s = 1.6 - ref["tlast"]
    w, c, d = rule.advance(ref["w"], ref["c"], ref["d"], s)
    expected = {"w": w, "c": c, "d": d, "apre": ref["apre"] * np.exp(-s / rule.tau_plus),
                "apost": ref["apost"] * np.exp(-s / rule.tau_minus), "tlast": np.full(n, 1.6)}
    again = {k: v.copy() for k, v in st.items()}
    rule.catch_up(st, 1.6)
    assert (expected["w"][:25] == rule.w_max).all() and (expected["w"][25:50] == 0).all()
    for k in expected:
        np.testing.assert_array_equal(st[k], expected[k], err_msg=k)
    # ``bounded`` (every weight in [0, w_max], as the network's code keeps them): only what
    # moves is checked and clipped, the same result; ``stamp`` writes another tlast
    changed = []
    rule.catch_up(again, 1.6, changed, bounded=True, stamp=1.25)
    for k in expected:
        np.testing.assert_array_equal(again[k], expected[k] if k != "tlast" else np.full(n, 1.25), err_msg=k)
    assert set(changed[0]) == set(np.flatnonzero(ref["c"]))

def _net(pre_spikes, post_spikes, rule, n=2, dt=1e-3, w0=0.5):
    from neurocausal.backends.spiking import plastic_synapses

    b2.prefs.codegen.target = "numpy"
    pi, pt = pre_spikes
    qi, qt = post_spikes
    pre = b2.SpikeGeneratorGroup(n, np.asarray(pi, int), np.asarray(pt) * b2.second, dt=dt * b2.second)
    post = b2.SpikeGeneratorGroup(n, np.asarray(qi, int), np.asarray(qt) * b2.second, dt=dt * b2.second)
    syn = plastic_synapses(pre, post, rule, dt=dt)
    syn.connect(j="i")
    syn.w = w0
    return b2.Network(pre, post, syn), syn


def test_brian2_traces_decay_as_exp_against_the_analytic_value():
    # Eligibility and dopamine set at t=0, then a lone pre spike at T makes the brian2 event
    # code integrate them: c = c0 exp(-T/tau_c) (+ post trace, 0 here), d = d0 exp(-T/tau_d),
    # w = w0 + eta c0 d0 tau_cd (1 - exp(-T/tau_cd)). atol 1e-9: exact closed form in float64.
    rule = RewardModulatedSTDP()
    net, syn = _net(([0], [0.4]), ([], []), rule, n=1)
    syn.c, syn.d = 0.8, 0.6
    net.run(0.5 * b2.second, namespace=rule.namespace())
    T = float(syn.tlast_[0])
    assert T == pytest.approx(0.4, abs=1e-3)
    c, d, dw = rule.analytic(0.8, 0.6, T)
    assert syn.c_[0] == pytest.approx(c, abs=1e-9)
    assert syn.d_[0] == pytest.approx(d, abs=1e-9)
    assert syn.w_[0] == pytest.approx(0.5 + dw, abs=1e-9)
    assert syn.apre_[0] == pytest.approx(rule.a_plus, abs=1e-12)


def test_spiking_no_dopamine_no_weight_change_and_sign_follows_dopamine():
    rule = RewardModulatedSTDP()
    # Pre-before-post (5 ms) on synapse 0, post-before-pre on synapse 1.
    pre = ([0, 1], [0.100, 0.105])
    post = ([0, 1], [0.105, 0.100])
    results = {}
    for d in (0.0, +1.0, -1.0):
        net, syn = _net(pre, post, rule)
        ns = rule.namespace()
        net.run(0.2 * b2.second, namespace=ns)
        from neurocausal.backends.spiking import catch_up_synapses, deliver_dopamine

        c = catch_up_synapses(syn, rule, float(net.t_))["c"].copy()
        assert c[0] > 0 > c[1]  # STDP set the eligibility signs
        if d:
            deliver_dopamine(syn, rule, float(net.t_), d)
        net.run(1.0 * b2.second, namespace=ns)
        results[d] = catch_up_synapses(syn, rule, float(net.t_))["w"] - 0.5
    assert np.all(results[0.0] == 0.0)  # exactly: w changes only through c*d
    assert results[+1.0][0] > 0 > results[+1.0][1]
    assert results[-1.0][0] < 0 < results[-1.0][1]
    # Linear in dopamine away from the bounds (rtol 1e-9).
    np.testing.assert_allclose(results[+1.0], -results[-1.0], rtol=1e-9)


def test_distal_reward_the_paired_synapse_is_the_one_that_grows():
    """Izhikevich 2007 fig 1 in small: 10 x 10 synapses, 1 Hz random pre and post spikes;
    each 2 s trial pairs pre 3 -> post 7 (5 ms) once and rewards 0.1-1 s later (the last
    three trials exactly 1 s). Random pairings also make eligibility, but only the
    target's is reliably followed by dopamine."""
    from neurocausal.backends.spiking import catch_up_synapses, deliver_dopamine

    rule = RewardModulatedSTDP(learning_rate=0.5)
    rng = np.random.default_rng(0)
    n, trials, trial_T, dt = 10, 15, 2.0, 1e-3
    T = trials * trial_T

    def background():
        ids, ts = [], []
        for i in range(n):
            tt = rng.uniform(0, T, rng.poisson(1.0 * T))
            ts += list(tt)
            ids += [i] * len(tt)
        return np.array(ids, int), np.array(ts)

    (pi, pt), (qi, qt) = background(), background()
    t_pair = np.arange(trials) * trial_T + rng.uniform(0.1, 0.5, trials)
    delays = rng.uniform(0.1, 1.0, trials)
    delays[-3:] = 1.0
    pi, pt = np.r_[pi, [3] * trials], np.r_[pt, t_pair]
    qi, qt = np.r_[qi, [7] * trials], np.r_[qt, t_pair + 0.005]

    def unique(i, t):  # one spike per neuron per time step
        k = np.unique(np.stack([i, np.round(t / dt)]), axis=1)
        return k[0].astype(int), k[1] * dt

    b2.prefs.codegen.target = "numpy"
    from neurocausal.backends.spiking import plastic_synapses

    pi, pt = unique(pi, pt)
    qi, qt = unique(qi, qt)
    pre = b2.SpikeGeneratorGroup(n, pi, pt * b2.second, dt=dt * b2.second)
    post = b2.SpikeGeneratorGroup(n, qi, qt * b2.second, dt=dt * b2.second)
    syn = plastic_synapses(pre, post, rule, dt=dt)
    syn.connect()
    syn.w = 0.5
    net = b2.Network(pre, post, syn)
    ns = rule.namespace()
    for k in range(trials):
        net.run((t_pair[k] + delays[k] - float(net.t_)) * b2.second, namespace=ns)
        deliver_dopamine(syn, rule, float(net.t_), 1.0)
    net.run((T - float(net.t_)) * b2.second, namespace=ns)
    st = catch_up_synapses(syn, rule, float(net.t_))
    D = np.zeros((n, n))
    D[np.asarray(syn.i[:]), np.asarray(syn.j[:])] = st["w"] - 0.5
    others = np.delete(D.ravel(), 3 * n + 7)
    assert np.unravel_index(np.argmax(D), D.shape) == (3, 7)
    # Margin: the target grew by at least twice the largest chance growth (measured 0.5 vs
    # <= 0.2 over seeds 0-3), and the others did not grow on average.
    assert D[3, 7] > 0.3 and D[3, 7] > 2 * others.max()
    assert others.mean() < 0.02


# -- outstar form -----------------------------------------------------------------------------
def test_outstar_no_dopamine_no_change_sign_and_bounds():
    from neurocausal.plasticity import OutstarRule

    rng = np.random.default_rng(3)
    pre, post = _pre_post(rng)
    W = np.full((4, 6), 0.5)
    assert OutstarRule(0.5).update(W, pre, post, 0.0) == 0.0 and np.all(W == 0.5)
    up = OutstarRule(0.5).delta(W, pre, np.ones(4), +1.0)
    down = OutstarRule(0.5).delta(W, pre, np.ones(4), -1.0)
    assert np.all(up > 0) and np.all(down < 0) and np.all(W == 0.5)
    assert OutstarRule(0.5).update(W, pre, np.ones(4), +1.0) == pytest.approx(np.abs(up).sum())
    for _ in range(300):
        OutstarRule(3.0).update(W, *_pre_post(rng), dopamine=rng.normal(0.5, 3.0))
        assert W.min() >= 0 and W.max() <= 1.0


def test_outstar_learns_the_dopamine_weighted_mean_pattern_and_keeps_two_modes():
    # One input neuron seen with two joint-space patterns (elbow up / down) at rates 3:2:
    # its weights converge (atol 0.15: three std, 0.05, of a rate-0.02 running mean of a
    # 0.6/0.4 Bernoulli mixture) to the
    # mixture 0.6 p_up + 0.4 p_down, and WTA-local on the result picks the stronger solution.
    from neurocausal.plasticity import OutstarRule
    from neurocausal.population import GridCode

    grid = GridCode((21, 21))
    up, down = grid.encode([0.5, 0.5]), grid.encode([-0.5, -0.5])
    rule, W = OutstarRule(0.02), np.zeros((grid.n, 1))
    rng = np.random.default_rng(0)
    for k in range(2000):
        rule.update(W, [1.0], up if rng.random() < 0.6 else down, dopamine=1.0)
    np.testing.assert_allclose(W[:, 0], 0.6 * up + 0.4 * down, atol=0.15)
    np.testing.assert_allclose(grid.decode(W[:, 0]), [0.5, 0.5], atol=1e-6)
    avg = grid.decode(W[:, 0], method="mean")  # the population average is neither solution
    assert min(np.linalg.norm(avg - [0.5, 0.5]), np.linalg.norm(avg + [0.5, 0.5])) > 0.4
