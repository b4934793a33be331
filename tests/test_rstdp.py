"""Issue 19, items 2-4: distal reward inside a brian2 network, the rate form as the mean field
of reward-modulated STDP, and the spiking map's own dynamics (the inhibitory pool's WTA).

All networks use the numpy codegen target (no Cython compile).
"""
from dataclasses import replace

import numpy as np
import pytest

b2 = pytest.importorskip("brian2")

from neurocausal.backends.rate import RateMap  # noqa: E402
from neurocausal.backends.spiking import (  # noqa: E402
    SpikingMap,
    bump_mass,
    catch_up_synapses,
    distal_reward_network,
    dopamine_synapses,
    plastic_synapses,
    poisson_trains,
)
from neurocausal.errors import ParameterError  # noqa: E402
from neurocausal.plasticity import RewardModulatedSTDP, ThreeFactorRule  # noqa: E402
from neurocausal.population import GridCode  # noqa: E402
from neurocausal.projection import PopulationMap, SpikingParams  # noqa: E402
from neurocausal.seeding import SeedTree  # noqa: E402

# pre 3 -> post 7 pre first (potentiating), pre 5 -> post 2 post first (depressing), pre 1 ->
# post 1 pre first; 500 ms apart, the reward `delay` after the last one.
PAIRS = [(3, 7, +1), (5, 2, -1), (1, 1, +1)]


def test_the_dopamine_projection_does_not_warn_but_other_order_warnings_do():
    """brian2's "order of execution" warning is dropped for the dopamine projection (one VTA
    neuron writes each plastic synapse) and for nothing else: a synapse code that writes a
    target neuron's variable from many sources still warns."""
    from brian2.utils.logger import catch_logs

    with catch_logs() as logs:
        distal_reward_network(RewardModulatedSTDP(), PAIRS[:1], 0.2, horizon=0.5)
    assert not [m for m in logs if "order of execution" in m[2]], logs
    g = b2.NeuronGroup(3, "v : 1", threshold="True", reset="")
    s = b2.Synapses(g, g, "w : 1", on_pre="v_post = v_post * w + 1")
    s.connect()
    prev, b2.prefs.codegen.target = b2.prefs.codegen.target, "numpy"
    try:
        with catch_logs() as logs:
            b2.Network(g, s).run(1 * b2.ms, namespace={})
    finally:
        b2.prefs.codegen.target = prev
    assert [m for m in logs if "order of execution" in m[2]], logs


# -- item 2: distal reward ----------------------------------------------------------------------
@pytest.mark.parametrize("delay", [0.5, 1.0, 2.0])
def test_dopamine_seconds_later_changes_exactly_the_eligible_synapses(delay):
    """A VTA spike ``delay`` s after the pairings releases dopamine into every synapse of a
    10 x 10 network (in the network, `dopamine_synapses`); the weights change only where the
    pairings left eligibility, by the closed form of `RewardModulatedSTDP.distal_dw`.

    Tolerances: the changes of the paired synapses match ``eta D c tau_cd (1 - e^{-h/tau_cd})``
    with c the eligibility at the release, atol 1e-9 (float64 exact integration); every
    other synapse changes by < 1e-9 (their c is 0 or e^{-500 ms / 20 ms} ~ 1e-11); the paired
    ones by > 1e-3 (so the test could fail)."""
    rule = RewardModulatedSTDP(learning_rate=1.0)
    out = distal_reward_network(rule, PAIRS, delay, horizon=3.0)
    C, DW = out["c"], out["dw"]
    paired = np.zeros_like(C, dtype=bool)
    for i, j, _ in PAIRS:
        paired[i, j] = True
    np.testing.assert_allclose(DW, rule.distal_dw(C, 0.0, 1.0, horizon=3.0), atol=1e-9)
    assert np.all(np.abs(DW[paired]) > 1e-3)
    assert np.abs(DW[~paired]).max() < 1e-9
    # signs: pre-before-post potentiates, post-before-pre depresses
    assert DW[3, 7] > 0 and DW[1, 1] > 0 and DW[5, 2] < 0
    # the eligibility at the release is the pairing's STDP value decayed with tau_c over the
    # time since that pairing (rtol 1e-6: the 0.25 ms before the release is included exactly)
    lag, n = 0.005, len(PAIRS)
    for k, (i, j, sg) in enumerate(PAIRS):
        c_pair = rule.a_plus * np.exp(-lag / rule.tau_plus) if sg > 0 else -rule.a_minus * np.exp(-lag / rule.tau_minus)
        since = 0.5 * (n - 1 - k) + delay
        assert C[i, j] == pytest.approx(c_pair * np.exp(-since / rule.tau_c), rel=1e-3)


def test_the_credit_falls_with_the_delay_as_the_eligibility_trace():
    """Measured in brian2 for delays 0.2, 0.5, 1, 2 s (tau_c 1 s, tau_d 0.2 s): the change of
    the last pairing's synapse relative to its change at 0.2 s is exp(-(delay - 0.2) / tau_c)
    (rtol 1e-3: the spike times sit on the 0.5 ms clock), and `distal_dw` gives the absolute
    change (rtol 1e-3)."""
    rule = RewardModulatedSTDP(tau_c=1.0, tau_d=0.2)
    delays = np.array([0.2, 0.5, 1.0, 2.0])
    dw = np.array([distal_reward_network(rule, [(1, 1, +1)], d, horizon=3.0)["dw"][1, 1] for d in delays])
    assert np.all(np.diff(dw) < 0)
    np.testing.assert_allclose(dw / dw[0], np.exp(-(delays - 0.2) / rule.tau_c), rtol=1e-3)
    c_pair = rule.a_plus * np.exp(-0.005 / rule.tau_plus)
    np.testing.assert_allclose(dw, rule.distal_dw(c_pair, delays, 1.0, horizon=3.0), rtol=1e-3)
    # and a longer tau_c carries the credit further (2 s: e^{-1} of the immediate change)
    slow = RewardModulatedSTDP(tau_c=2.0)
    assert slow.distal_dw(1.0, 2.0) / slow.distal_dw(1.0, 0.0) == pytest.approx(np.exp(-1.0), rel=1e-12)


def test_a_negative_release_is_a_dip_and_no_release_changes_nothing():
    rule = RewardModulatedSTDP()
    up = distal_reward_network(rule, PAIRS, 0.5, release=1.0)["dw"]
    down = distal_reward_network(rule, PAIRS, 0.5, release=-1.0)["dw"]
    none = distal_reward_network(rule, PAIRS, 0.5, release=0.0)["dw"]
    assert np.all(none == 0.0)   # exactly: w moves only through c * d
    np.testing.assert_allclose(down, -up, atol=1e-12)


# -- item 3: the rate form is the mean field ----------------------------------------------------
COMBOS = [(10.0, 40.0), (40.0, 10.0), (30.0, 30.0), (60.0, 20.0)]


def _independent_poisson_run(rule, m, seed, dt=5e-4, T=1.0, t_reward=1.2, horizon=1.5):
    """``m`` one-to-one synapses per (r_pre, r_post) of COMBOS, independent Poisson trains
    (`poisson_trains`, seed tree) during [0, T], one VTA release at ``t_reward``; returns the
    eligibility just before the release and the weight change ``horizon`` later."""
    seeds = SeedTree(seed)
    r_pre = np.repeat([c[0] for c in COMBOS], m)
    r_post = np.repeat([c[1] for c in COMBOS], m)
    n, steps = r_pre.size, int(round(T / dt))
    pi, ps = poisson_trains(r_pre, dt, steps, seeds.rng("pre"))
    qi, qs = poisson_trains(r_post, dt, steps, seeds.rng("post"))
    prev = b2.prefs.codegen.target
    b2.prefs.codegen.target = "numpy"
    try:
        ddt = dt * b2.second
        pre = b2.SpikeGeneratorGroup(n, pi, ps * ddt, dt=ddt)
        post = b2.SpikeGeneratorGroup(n, qi, qs * ddt, dt=ddt)
        vta = b2.SpikeGeneratorGroup(1, [0], [t_reward] * b2.second, dt=ddt)
        syn = plastic_synapses(pre, post, rule, dt=dt)
        syn.connect(j="i")
        syn.w = 0.5
        net = b2.Network(pre, post, vta, syn, dopamine_synapses(vta, syn, rule, dt=dt))
        ns = rule.namespace()
        net.run((t_reward - dt / 2) * b2.second, namespace=ns)
        c = catch_up_synapses(syn, rule, float(net.t_))["c"].copy()
        net.run((horizon + dt / 2) * b2.second, namespace=ns)
        dw = catch_up_synapses(syn, rule, float(net.t_))["w"] - 0.5
    finally:
        b2.prefs.codegen.target = prev
    return c.reshape(len(COMBOS), m), dw.reshape(len(COMBOS), m), dict(T=T, t_reward=t_reward, horizon=horizon + dt / 2, dt=dt)


@pytest.mark.parametrize("a_minus, bound, beta", [(1.5, "hard", 0.0), (0.5, "hard", 0.0), (1.5, "soft", 0.0),
                                                  (0.5, "hard", 1.2)])
def test_expected_dw_matches_brian2_spikes_under_independent_poisson_firing(a_minus, bound, beta):
    """`RewardModulatedSTDP.expected_dw` (the mean field) against 1500 independent synapses per
    rate pair in brian2 (1 s of Poisson firing, dopamine 0.2 s after it).

    Tolerance: the mean change of each rate pair within 4 standard errors of the expectation
    (the derivation is exact in expectation, so only sampling noise remains; one-to-one
    synapses are independent samples), and the standard error below 4 % of the expectation (so
    a wrong window integral, e.g. the continuous-time one, 2-7 % off here, or a wrong sign
    fails). a_minus = 1.5 (Izhikevich's) makes uncorrelated firing depress, 0.5 potentiate;
    with soft bounds at w = 0.5 the amplitudes are halved (1 - w and w), so 1.5 still
    depresses (the weight is constant while the neurons fire: dopamine comes after). With
    ``pre_depression`` 1.2 every pre spike also takes 0.6 from c (w = 0.5): the potentiating
    window turns depressing at every rate pair, by an amount the trace terms alone miss."""
    rule = RewardModulatedSTDP(learning_rate=0.1, a_minus=a_minus, c_max=1e6, bound=bound, pre_depression=beta)
    m = 1500
    c, dw, cfg = _independent_poisson_run(rule, m, seed=19)
    w = 0.5 if bound == "soft" or beta > 0 else None
    for k, (rp, rq) in enumerate(COMBOS):
        ew = rule.expected_dw(rp, rq, duration=cfg["T"], t_reward=cfg["t_reward"], horizon=cfg["horizon"], dt=cfg["dt"],
                              w=w)
        se_w = dw[k].std(ddof=1) / np.sqrt(m)
        assert np.sign(ew) == (-1 if beta > 0 else np.sign(rule.a_plus - a_minus))
        assert se_w < 0.04 * abs(ew)
        assert abs(dw[k].mean() - ew) < 4 * se_w, (rp, rq, dw[k].mean(), ew, se_w)
        if beta > 0:   # without the presynaptic term the expectation is far off
            hebb = replace(rule, pre_depression=0.0).expected_dw(rp, rq, duration=cfg["T"], t_reward=cfg["t_reward"],
                                                                 horizon=cfg["horizon"], dt=cfg["dt"])
            assert abs(dw[k].mean() - hebb) > 20 * se_w
        if bound == "hard":
            ec = rule.expected_eligibility(rp, rq, cfg["t_reward"] - cfg["dt"] / 2, duration=cfg["T"], dt=cfg["dt"], w=w)
            se_c = c[k].std(ddof=1) / np.sqrt(m)
            assert abs(c[k].mean() - ec) < 4 * se_c, (rp, rq, c[k].mean(), ec, se_c)


def test_mean_field_closed_form_against_quadrature_and_its_limits():
    """The closed form equals the numerical integral of eta D E[c(t)] d(t) (rtol 1e-6,
    trapezoid on 4e5 points), for a release during and after the firing; it scales with
    r_pre * r_post; it is 0 without dopamine; the steady drift is the window integral."""
    rule = RewardModulatedSTDP(learning_rate=0.7)
    for tr in (0.4, 1.3):
        t = np.linspace(tr, tr + 2.0, 400001)
        c = rule.expected_eligibility(20.0, 15.0, t, duration=1.0, c0=0.3)
        quad = 0.7 * 2.0 * np.trapezoid(c * np.exp(-(t - tr) / rule.tau_d), t)
        got = rule.expected_dw(20.0, 15.0, duration=1.0, t_reward=tr, dopamine=2.0, horizon=2.0, c0=0.3)
        assert got == pytest.approx(quad, rel=1e-6)
    a = rule.expected_dw(10.0, 10.0, duration=1.0, t_reward=1.5)
    assert rule.expected_dw(20.0, 20.0, duration=1.0, t_reward=1.5) == pytest.approx(4 * a, rel=1e-12)
    assert rule.expected_dw(20.0, 20.0, duration=1.0, t_reward=1.5, dopamine=0.0) == 0.0
    kappa = rule.eligibility_rate(20.0, 20.0)
    assert kappa == pytest.approx(400 * (rule.a_plus * rule.tau_plus - rule.a_minus * rule.tau_minus), rel=1e-12)
    # long firing: E[c] tends to kappa * tau_c
    assert rule.expected_eligibility(20.0, 20.0, 30.0, duration=30.0) == pytest.approx(kappa * rule.tau_c, rel=1e-6)
    # the rate matrix of the mean field is a three-factor outer product (the rate twin's form)
    r_pre, r_post = np.array([0.0, 10.0, 20.0]), np.array([5.0, 40.0])
    M = rule.expected_dw(r_pre[None, :], r_post[:, None], duration=1.0, t_reward=1.2)
    np.testing.assert_allclose(M, np.outer(r_post, r_pre) * rule.expected_dw(1.0, 1.0, duration=1.0, t_reward=1.2),
                               rtol=1e-12)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda r: r.expected_dw(-1.0, 5.0, duration=1.0, t_reward=1.0), "r_pre"),
        (lambda r: r.expected_dw(1.0, np.nan, duration=1.0, t_reward=1.0), "r_post"),
        (lambda r: r.expected_dw(1.0, 1.0, duration=-1.0, t_reward=1.0), "duration"),
        (lambda r: r.expected_dw(1.0, 1.0, duration=1.0, t_reward=1.0, horizon=0.0), "horizon"),
        (lambda r: r.distal_dw(1.0, -0.5), "delay"),
        (lambda r: r.window_taus(dt=-1e-3), "dt"),
        (lambda r: RewardModulatedSTDP(bound="soft").expected_dw(1.0, 1.0, duration=1.0, t_reward=1.0), "w"),
        (lambda r: RewardModulatedSTDP(bound="multiplicative"), "bound"),
        (lambda r: distal_reward_network(r, [(3, 12, 1)], 0.5), "pairs"),
        (lambda r: distal_reward_network(r, [(3, 2, 1)], -0.5), "delay"),
        (lambda r: distal_reward_network(r, [(3, 2, 1)], 0.5, codegen="cpp"), "codegen"),
    ],
)
def test_errors_name_the_parameter(call, name):
    with pytest.raises(ParameterError, match=name):
        call(RewardModulatedSTDP())


# -- item 4: the spiking map's own dynamics -----------------------------------------------------
def _trained(n_touches=400, seed=0):
    """A 10 x 10 -> 20 x 20 map trained by the three-factor rule on a smooth retina -> joint map."""
    rng = np.random.default_rng(seed)
    retina, joints = GridCode((10, 10)), GridCode((20, 20))
    m = PopulationMap(retina, joints, name="pool_test")
    rule = ThreeFactorRule(learning_rate=0.05)
    X = rng.uniform(-1, 1, (n_touches, 2))
    for x, score in zip(X, rng.uniform(0.5, 1.0, n_touches)):
        rule.update(m.weights, retina.encode(x), joints.encode(0.8 * x[::-1]), dopamine=score)
    return m


def _spread(code, counts):
    """RMS distance of the spikes from the winner, in grid spacings."""
    w = np.unravel_index(int(np.argmax(counts)), code.shape)
    ii, jj = np.unravel_index(np.arange(code.n), code.shape)
    d2 = (ii - w[0]) ** 2 + (jj - w[1]) ** 2
    return float(np.sqrt(np.sum(counts * d2) / counts.sum()))


def test_the_inhibitory_pool_fires_and_its_ablation_widens_the_winner():
    """The pool takes part in the WTA: its neurons fire in every window (probe records), and
    blocking its inhibition (j_ie = 0, the GABA-A block) widens the active set around the
    winner. Over 20 inputs: pool spikes > 0 in each window; the spike spread around the winner
    and the number of active neurons larger with the block in >= 18 of 20 inputs and by at
    least 30 % in the median; the intact map decodes within half a grid spacing of its rate
    twin for >= 90 % of them (the measured block: see docs/notes/2026-12-17-rstdp.md)."""
    m = _trained()
    blocked = PopulationMap(m.pre, m.post, m.weights, spiking=SpikingParams(j_ie=0.0), name="pool_block_test")
    intact_map, blocked_map = SpikingMap(m, seed=2, codegen="numpy"), SpikingMap(blocked, seed=2, codegen="numpy")
    rate = RateMap(m)
    rng = np.random.default_rng(4)
    pool, spread, active, agree = [], [], [], []
    for x in rng.uniform(-0.8, 0.8, (20, 2)):
        a = m.pre.encode(x)
        cnt = intact_map.run(a, record=True)
        pool.append(len(intact_map.last_record["inh"]["i"]))
        cb = blocked_map.run(a)
        spread.append((_spread(m.post, cnt), _spread(m.post, cb)))
        active.append(((cnt > 0).sum(), (cb > 0).sum()))
        agree.append(np.abs(m.post.decode(cnt) - m.post.decode(rate.run(a))).max() / m.post.spacing.min())
    pool, spread, active = np.array(pool), np.array(spread), np.array(active)
    assert np.all(pool > 0), pool
    assert np.sum(spread[:, 1] > spread[:, 0]) >= 18 and np.median(spread[:, 1] / spread[:, 0]) > 1.3, spread
    assert np.sum(active[:, 1] > active[:, 0]) >= 18 and np.median(active[:, 1] / active[:, 0]) > 1.3, active
    assert np.mean(np.array(agree) <= 0.5) >= 0.9, agree


def test_no_gain_from_the_rate_twin_the_jump_follows_the_weights_not_the_input():
    """The feedforward efficacy g is a constant of the map (its codes and parameters) over
    its strongest weight: the same for weak and strong inputs, rescaled only when learning
    changes the weights; a map whose weights are halved fires less (the rate twin, which
    divides by the peak drive, would not change)."""
    m = _trained(seed=1)
    spk = SpikingMap(m, seed=0, codegen="numpy")
    p = m.spiking
    g0 = float(spk.syn.g_[:])
    assert g0 == pytest.approx(1.0 / (p.drive_threshold * bump_mass(m.pre) * p.max_rate * p.tau_m * max(1.0, m.weights.max())),
                               rel=1e-12)
    a = m.pre.encode([0.1, 0.2])
    n_full = spk.run(a).sum()
    n_weak = spk.run(0.3 * a).sum()
    assert float(spk.syn.g_[:]) == g0          # the input did not set the gain
    assert n_weak < n_full
    # halving all but the strongest weight: same g, weaker drive, fewer spikes
    keep = np.unravel_index(np.argmax(m.weights), m.weights.shape)
    top = m.weights[keep]
    m.weights[...] *= 0.5
    m.weights[keep] = top
    y_rate = RateMap(m).run(a)
    n_half = spk.run(a).sum()
    assert float(spk.syn.g_[:]) == pytest.approx(g0, rel=1e-12)
    assert n_half < n_full and y_rate.max() == pytest.approx(1.0)


def test_distal_reward_study_quick(tmp_path):
    """The study's smoke run (CONVENTIONS 12): it writes its JSON and figure, and its clean
    measurement equals the closed form (rtol 1e-3) and falls with the delay."""
    import json
    import pathlib
    import subprocess
    import sys

    script = pathlib.Path(__file__).resolve().parent.parent / "studies" / "distal_reward.py"
    out = subprocess.run([sys.executable, str(script), "--quick", "--codegen", "numpy", "--seeds", "1", "--jobs", "1",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    rec = json.loads((tmp_path / "distal_reward.json").read_text())
    rows = rec["measured"]["by_delay"]
    assert [r["delay_s"] for r in rows] == [0.2, 0.5, 1.0, 2.0]
    for r in rows:
        assert r["clean_dw"] == pytest.approx(r["clean_dw_closed_form"], rel=1e-3)
    assert all(a["clean_dw"] > b["clean_dw"] for a, b in zip(rows, rows[1:]))
    assert (tmp_path / "distal_reward.png").exists()


# -- item 1 (stage 1): learning in spikes -------------------------------------------------------
RULE_REACH = RewardModulatedSTDP(a_minus=0.5, c_max=100.0, learning_rate=0.075)


def test_a_reward_window_teaches_the_posture_in_spikes_and_matches_the_mean_field_at_the_peak():
    """An untrained 10 x 10 -> 20 x 20 map (weights 0.001: silent) learns in one reward window:
    V1 at x and the proprioceptive population at the posture fire for 100 ms, the VTA releases
    dopamine 1 at the window's start. Afterwards the map fires for x and decodes the taught
    posture within one grid spacing; the largest change is the mean field's within 25 %
    (post neurons fire at the teaching rate near the bump's peak; in its tails the pool's
    inhibition and refractoriness make them fire less than the mean field's independent
    Poisson neurons); without dopamine nothing is learned beyond the previous release's
    residue (d decays as e^{-t/0.2 s})."""
    m = PopulationMap(GridCode((10, 10)), GridCode((20, 20)), np.full((400, 100), 0.001), name="reward_window_test")
    spk = SpikingMap(m, seed=1, codegen="numpy", plasticity=RULE_REACH)
    a, posture = m.pre.encode([0.2, -0.3]), np.array([0.5, 0.1])
    q = m.post.encode(posture)
    assert spk.run(a).sum() == 0
    w0 = m.weights.copy()
    total = spk.reward_window(a, q, 1.0)
    dW = m.weights - w0
    assert total == pytest.approx(np.abs(dW).sum())
    r = m.spiking.max_rate
    pred = RULE_REACH.expected_dw(r * a[None, :], r * q[:, None], duration=0.1, t_reward=0.0, horizon=2.1)
    assert dW.max() == pytest.approx(pred.max(), rel=0.25)
    assert np.unravel_index(np.argmax(dW), dW.shape)[0] == int(np.argmax(q))
    counts = spk.run(a)
    assert counts.sum() > 0
    assert np.abs(m.post.decode(counts) - posture).max() <= m.post.spacing.max()
    w1 = m.weights.copy()
    spk.reward_window(a, q, 0.0)
    assert np.abs(m.weights - w1).max() < 1e-3 < dW.max()


def test_elapse_integrates_the_traces_exactly_without_stepping_the_network():
    m = PopulationMap(GridCode((4, 4)), GridCode((5, 5)), np.full((25, 16), 0.3), name="elapse_test")
    spk = SpikingMap(m, seed=0, codegen="numpy", plasticity=RULE_REACH)
    spk.syn.c_[:], spk.syn.d_[:] = 0.8, 0.5
    spk.syn.tlast_[:] = spk.t
    t0 = spk.t
    spk.elapse(0.7)
    assert spk.t == t0                           # the clock did not move
    c, d, dw = RULE_REACH.analytic(0.8, 0.5, 0.7)
    np.testing.assert_allclose(m.weights, 0.3 + dw, atol=1e-12)
    tr = spk.traces()
    np.testing.assert_allclose(tr["c"], c, atol=1e-12)
    np.testing.assert_allclose(tr["d"], d, atol=1e-12)


def test_reach_map_learning_rule_option_and_its_rate_mean_field():
    """``learning_rule="r-stdp"`` makes F2/F4's spiking synapses plastic; in the rate
    realisation the same rule's mean field updates the weights (and the outstar is untouched);
    a bad rule name is refused."""
    from neurocausal.circuits.premotor import ReachMap, ReachMapParams

    retina = GridCode((6, 6))
    lim = np.array([[-1.0, 1.0], [0.2, 2.0]])
    rm = ReachMap(retina, lim, ReachMapParams(shape=(8, 8), learning_rule="r-stdp"))
    assert rm.plasticity is not None and ReachMap(retina, lim, ReachMapParams(shape=(8, 8))).plasticity is None
    v1, q = retina.encode([0.1, 0.2]), np.array([0.0, 1.0])
    change = rm.learn(v1, q, 1.0, RateMap(rm.map))
    r = rm.map.spiking.max_rate
    pred = rm.plasticity.expected_dw(r * v1[None, :], r * rm.target_pattern(q)[:, None], duration=0.1,
                                     t_reward=0.0, horizon=2.1, w=np.zeros_like(rm.weights))
    np.testing.assert_allclose(rm.weights, np.clip(pred, 0, 1), atol=1e-12)
    assert change == pytest.approx(np.abs(np.clip(pred, 0, 1)).sum())
    with pytest.raises(ParameterError, match="learning_rule"):
        ReachMapParams(learning_rule="backprop")
    with pytest.raises(ParameterError, match="teach_activity"):
        SpikingMap(rm.map, codegen="numpy", plasticity=RULE_REACH).reward_window(v1, np.ones(3), 1.0)


def test_pre_gate_silences_the_inputs_below_the_maps_learn_threshold_in_both_realisations():
    """With ``pre_gate`` a reward window teaches only from inputs above the map's learn
    threshold (the outstar's reach): their weights change as without the gate, the tails'
    stay at zero; without it the tails learn too. The spiking realisation is handed the same
    gated input."""

    from neurocausal.circuits.premotor import ReachMap, ReachMapParams

    retina = GridCode((6, 6))
    lim = np.array([[-1.0, 1.0], [0.2, 2.0]])
    v1, q = retina.encode([0.1, 0.2]), np.array([0.0, 1.0])
    params = ReachMapParams(shape=(8, 8), learning_rule="r-stdp", learn_threshold=0.3)
    assert ((v1 > 0.01) & (v1 <= 0.3)).sum() >= 3 and (v1 > 0.3).sum() >= 1   # the bump has tails
    free = ReachMap(retina, lim, params)
    gated = ReachMap(retina, lim, replace(params, rstdp=replace(params.rstdp, pre_gate=True)))
    free.learn(v1, q, 1.0, RateMap(free.map))
    gated.learn(v1, q, 1.0, RateMap(gated.map))
    core, tail = v1 > 0.3, (v1 > 0.01) & (v1 <= 0.3)
    np.testing.assert_allclose(gated.weights[:, core], free.weights[:, core], atol=1e-12)
    assert np.all(gated.weights[:, tail] == 0.0) and np.all(free.weights[:, tail].max(axis=0) > 1e-4)

    class Plastic:   # a stand-in for a plastic spiking realisation: records what it is given
        plasticity = gated.plasticity

        def reward_window(self, pre, pattern, dopamine, **kw):
            self.pre = np.asarray(pre)
            return 0.0

    spk = Plastic()
    gated.learn(v1, q, 1.0, spk)
    np.testing.assert_array_equal(spk.pre, np.where(core, v1, 0.0))
    with pytest.raises(ParameterError, match="pre_gate"):
        RewardModulatedSTDP(pre_gate=1)


def test_pre_depression_moves_the_weights_toward_the_taught_pattern_and_forgets_an_earlier_one():
    """The presynaptic term (``pre_depression``) turns the rule's mean field into an outstar:
    teaching one input posture A ten times, then posture B ten times, leaves the input's
    weight onto A's peak at w_max with Hebbian R-STDP (beta 0) and takes it below 5 % of the
    weight onto B's with beta = 1.54 (the fixed point w = p for F2/F4's 100 ms window at
    200 Hz); the weight onto B's peak then lies between 0.7 and the pattern's peak, approached
    from below, while beta 0 runs it to w_max."""
    from neurocausal.circuits.premotor import ReachMap, ReachMapParams

    retina = GridCode((6, 6))
    lim = np.array([[-1.0, 1.0], [0.2, 2.0]])
    v1 = retina.encode([0.1, 0.2])
    qa, qb = np.array([-0.6, 0.6]), np.array([0.6, 1.6])
    i = int(np.argmax(v1))
    out = {}
    for beta in (0.0, 1.54):
        params = ReachMapParams(shape=(8, 8), learning_rule="r-stdp")
        rm = ReachMap(retina, lim, replace(params, rstdp=replace(params.rstdp, pre_depression=beta)))
        pa, pb = rm.target_pattern(qa), rm.target_pattern(qb)
        assert pa[np.argmax(pb)] < 1e-6   # two postures apart: A's pattern is silent at B's peak
        for q in [qa] * 10 + [qb] * 10:
            rm.learn(v1, q, 1.0, RateMap(rm.map))
        out[beta] = (rm.weights[np.argmax(pa), i], rm.weights[np.argmax(pb), i], pb.max())
    (wa0, wb0, _), (wa1, wb1, pk) = out[0.0], out[1.54]
    assert wa0 == pytest.approx(1.0) and wb0 == pytest.approx(1.0)
    assert wa1 < 0.05 * wb1
    assert 0.7 < wb1 <= pk
    with pytest.raises(ParameterError, match="w"):
        RewardModulatedSTDP(pre_depression=1.0).expected_dw(1.0, 1.0, duration=1.0, t_reward=1.0)
    with pytest.raises(ParameterError, match="pre_depression"):
        RewardModulatedSTDP(pre_depression=-1.0)
