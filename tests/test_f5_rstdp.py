"""Issue 19, item 5 (stage 2): the F5 perturbation map learns by reward-modulated STDP, in its
spiking stages' networks, or as the rule's mean field on the rate twin.

Small maps (goal code 8 x 8; 40 neurons per component, as F5) and the numpy codegen target.
"""
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("brian2")

from neurocausal.backends.rate import RateMap  # noqa: E402
from neurocausal.backends.spiking import SpikingMap  # noqa: E402
from neurocausal.circuits.f5 import PerturbationMap, PerturbationMapParams  # noqa: E402
from neurocausal.errors import ParameterError  # noqa: E402

LIM = np.array([[-1.0, 1.0], [0.2, 2.0]])
SMALL = PerturbationMapParams(input_shape=(8, 8), n=40, n_condition=3, frame="joint")
GOAL, COMPS = np.array([0.1, 1.1]), np.array([0.5, -0.5])


def _f5(rule: str) -> PerturbationMap:
    return PerturbationMap(LIM, replace(SMALL, learning_rule=rule))


def test_the_rule_is_chosen_by_name_and_a_bad_name_is_refused():
    assert _f5("r-stdp").plasticity is SMALL.rstdp
    assert _f5("rate-outstar").plasticity is None
    with pytest.raises(ParameterError, match="PerturbationMapParams.learning_rule"):
        replace(SMALL, learning_rule="backprop")
    with pytest.raises(ParameterError, match="PerturbationMapParams.rstdp"):
        replace(SMALL, rstdp=0.1)


def test_the_rate_twin_learns_the_mean_field_of_r_stdp_in_every_stage():
    """From zero weights, one reward at dopamine 1 leaves each stage (and the parallel map of
    fig 4.7) with exactly the clipped expected dw of a 100 ms reward window (tolerance 1e-12);
    the outstar map learns something else (its weights do not equal the mean field)."""
    f5 = _f5("r-stdp")
    rule, r = f5.plasticity, f5.maps[0].spiking.max_rate
    change = f5.learn(GOAL, COMPS, 1.0, [RateMap(m) for m in f5.maps])
    total = 0.0
    g = np.clip(GOAL, f5.goal_code.low, f5.goal_code.high)
    for k, m in enumerate(list(f5.maps) + [f5.parallel]):
        a = f5._chain.stage_input_of(g, list(COMPS), min(k, 1)) if k < 2 else f5.goal_input(GOAL)
        p = f5.component_code.encode(COMPS[min(k, 1)] if k < 2 else COMPS[1])
        pred = np.clip(rule.expected_dw(r * a[None, :], r * p[:, None], duration=0.1, t_reward=0.0, horizon=2.1,
                                        w=np.zeros_like(m.weights)), 0, rule.w_max)
        np.testing.assert_allclose(m.weights, pred, atol=1e-12)
        total += np.abs(pred).sum()
    assert change == pytest.approx(total)
    out = _f5("rate-outstar")
    out.learn(GOAL, COMPS, 1.0)
    assert not np.allclose(out.maps[0].weights, f5.maps[0].weights)


def test_the_spiking_stages_learn_in_their_networks_and_then_decode_the_taught_components():
    """Untrained stages (silent) learn in one reward window each, in spikes: afterwards both
    stages fire for the goal and decode the taught components within two preferred-value
    spacings of the 40-neuron code. The total change of stage 0 is 0.35-1.05 of the mean
    field's: taught output neurons fire below the teaching rate (refractoriness, and the
    inhibitory pool the taught bump recruits), which the independent-Poisson mean field
    ignores (measured 0.45-0.66 over seeds 1, 5, 9, 13)."""
    f5 = _f5("r-stdp")
    reals = [SpikingMap(m, seed=5 + k, codegen="numpy", plasticity=f5.plasticity) for k, m in enumerate(f5.maps)]
    before = f5.propose(GOAL, reals)
    assert np.isnan(before.components).all()           # nothing learned: the map is silent
    w0 = [m.weights.copy() for m in f5.maps]
    f5.learn(GOAL, COMPS, 1.0, reals)
    dW = f5.maps[0].weights - w0[0]
    assert all(np.abs(m.weights - w).sum() > 0 for m, w in zip(f5.maps, w0))
    rule, r = f5.plasticity, f5.maps[0].spiking.max_rate
    a, p = f5.goal_input(GOAL), f5.component_code.encode(COMPS[0])
    pred = rule.expected_dw(r * a[None, :], r * p[:, None], duration=0.1, t_reward=0.0, horizon=2.1)
    assert 0.35 <= dW.sum() / pred.sum() <= 1.05
    after = f5.propose(GOAL, reals)
    spacing = 2.0 / (SMALL.n - 1)
    assert np.abs(after.components - COMPS).max() <= 2 * spacing
    # a failure's dip (negative dopamine) weakens what the same pairing strengthened
    w1 = f5.maps[0].weights.copy()
    f5.learn(GOAL, COMPS, -1.0, reals)
    assert (f5.maps[0].weights - w1)[np.argmax(p)].sum() < 0


# -- stage 3: the causative map, and the distal reward of a recognised effect ----------------------
def test_a_distal_reward_credits_the_window_by_its_eligibility_decayed_over_the_delay():
    """Mean field: a reward released ``delay`` s after the teaching window credits
    ``E[c(T)] e^{-delay/tau_c}`` (tolerance 1e-9); so the change at 1 s is e^{-0.8} of the
    change at 0.2 s. In spikes the delayed reward changes only synapses from active inputs
    onto taught outputs, by 0.35-1.05 of the mean field in total (measured 0.44-0.66 over
    four seeds; see the test above for why it is below)."""
    f5 = _f5("r-stdp")
    rule, m = f5.plasticity, f5.maps[0]
    a, p = f5.goal_input(GOAL), f5.component_code.encode(COMPS[0])
    changes = {}
    for delay in (0.2, 1.0):
        m.weights[...] = 0.0
        changes[delay] = rule.reward_window(m, a, p, 1.0, delay=delay)
    assert changes[1.0] / changes[0.2] == pytest.approx(np.exp(-0.8 / rule.tau_c), rel=1e-9)
    m.weights[...] = 0.0
    spk = SpikingMap(m, seed=9, codegen="numpy", plasticity=rule)
    spk.reward_window(a, p, 1.0, delay=0.5)
    r = m.spiking.max_rate
    pred = rule.expected_dw(r * a[None, :], r * p[:, None], duration=0.1, t_reward=0.6, horizon=2.0)
    assert 0.35 <= m.weights.sum() / pred.sum() <= 1.05
    changed = m.weights > 1e-9
    assert not changed[:, a < 1e-6].any() and not changed[p < 1e-6, :].any()


def test_the_causative_map_learns_by_r_stdp_and_its_spiking_stages_are_plastic_networks():
    """CausativeMapParams.learning_rule="r-stdp": learning a plan changes only that action's
    stages (the mean field on the rate twin; the planned stage decodes the taught posture);
    the spiking backend gives each stage its own plastic network; ``reward_delay`` and a bad
    rule are checked."""
    from neurocausal.circuits.f5_causative import CausativeMap, CausativeMapParams

    p = CausativeMapParams(input_shape=(8, 8), n=20, n_condition=3, axis_units=0, learning_rule="r-stdp",
                           reward_delay=0.5)
    cm = CausativeMap(LIM, p)
    ctx, w = np.array([0.1, 1.1]), np.array([[0.3, -0.2], [0.5, 0.1]])
    before = {a: [m.weights.copy() for m in cm.maps[a]] for a in cm.actions}
    assert cm.learn(ctx, "squash", w, 1.0, posture=0.5) > 0
    assert all(np.array_equal(m.weights, b) for m, b in zip(cm.maps["bend"], before["bend"]))
    assert all(not np.array_equal(m.weights, b) for m, b in zip(cm.maps["squash"], before["squash"]))
    prop = cm.propose(ctx, "squash")
    assert abs(prop.posture - 0.5) <= 2 * 2.0 / (p.n - 1)
    cm.set_backend("spiking", "numpy")
    assert all(r.plasticity is p.rstdp for r in cm.realisation.values())
    cm.set_backend("spiking", "numpy", plastic=False)   # tests: the shared networks, nothing learns
    assert not any(getattr(r, "plasticity", None) for r in cm.realisation.values())
    with pytest.raises(ParameterError, match="CausativeMapParams.learning_rule"):
        CausativeMapParams(learning_rule="hebb")
    with pytest.raises(ParameterError, match="CausativeMapParams.reward_delay"):
        CausativeMapParams(reward_delay=-1.0)


@pytest.mark.parametrize("forcing", [True, False])
def test_teacher_forcing_keeps_the_maps_own_plan_silent_during_a_reward_window(forcing):
    """A stage that learned component -0.5 is taught +0.5: with teacher forcing
    (`RewardModulatedSTDP.teacher_forcing`, F5's default) only the taught neurons fire in the
    window, so the old plan's synapses are not strengthened; without it the learned drive fires
    the old plan too (the runaway toward old plans, 75 % against 88 % in spikes, dev seed 0)."""
    f5 = _f5("r-stdp")
    m = f5.maps[0]
    a = f5.goal_input(GOAL)
    for _ in range(3):
        f5.plasticity.reward_window(m, a, f5.component_code.encode(-0.5), 1.0)   # the mean field: a learned plan
    rule = replace(f5.plasticity, teacher_forcing=forcing)
    spk = SpikingMap(m, seed=3, codegen="numpy", plasticity=rule)
    old, new = np.argmax(f5.component_code.encode(-0.5)), np.argmax(f5.component_code.encode(0.5))
    w_old = m.weights[old].copy()
    with spk.recording() as recs:
        spk.reward_window(a, f5.component_code.encode(0.5), 1.0)
    fired = recs[0]["out"]["i"]
    assert np.abs(fired - new).max() <= 4 if forcing else np.any(np.abs(fired - old) <= 2)
    assert (m.weights[old].sum() > w_old.sum()) is not forcing


@pytest.mark.parametrize("recall", [True, False])
def test_a_plan_window_makes_eligibility_only_with_recall_eligibility(recall):
    """A learned stage is read (a plan window, no teacher): with ``recall_eligibility`` STDP
    leaves eligibility on the synapses that drove the plan; without it (stage 1's default) c
    stays exactly 0, so a later reward credits only its own window, which still makes
    eligibility (the taught neurons fire with V1)."""
    f5 = _f5("r-stdp")
    m = f5.maps[0]
    a = f5.goal_input(GOAL)
    for _ in range(3):
        f5.plasticity.reward_window(m, a, f5.component_code.encode(-0.5), 1.0)   # the mean field: a learned plan
    spk = SpikingMap(m, seed=3, codegen="numpy", plasticity=replace(f5.plasticity, recall_eligibility=recall))
    counts = spk.run(a)
    assert counts.sum() > 0                                    # the plan fired either way
    c = spk.traces()["c"]
    assert (np.abs(c).max() > 0.1) if recall else np.all(c == 0.0)
    spk.reward_window(a, f5.component_code.encode(0.5), 0.0)   # no dopamine: only the traces move
    assert np.abs(spk.traces()["c"]).max() > 0.1
    with pytest.raises(ParameterError, match="recall_eligibility"):
        replace(f5.plasticity, recall_eligibility=1)


@pytest.mark.parametrize("rule", ["r-stdp", "rate-outstar"])
def test_a_causative_learner_learns_in_spikes_only_by_r_stdp(rule):
    """`CausativeLearner.learn_in_spikes` (the study's, the benchmark's and `neurocausal train
    --stage causative --backend spiking`'s one way to stage 3 in spikes): with R-STDP every
    stage of the causative map gets its own plastic network and the brain stays on its
    realisation; the rate outstar rule has no spiking form, so nothing changes."""
    from neurocausal.causative import CausativeLearner
    from neurocausal.circuits.f5_causative import CausativeMapParams
    from neurocausal.grasp import GraspLearner
    from neurocausal.training import make_touch_agent

    learner = CausativeLearner(GraspLearner(make_touch_agent(0, "rate")), ("squashable", "lever"),
                               map_params=CausativeMapParams(learning_rule=rule))
    before = dict(learner.cmap.realisation)
    assert learner.learn_in_spikes("numpy") is (rule == "r-stdp")
    if rule == "r-stdp":
        assert all(isinstance(r, SpikingMap) and r.plasticity is learner.cmap.plasticity
                   for r in learner.cmap.realisation.values())
    else:
        assert learner.cmap.realisation == before
    assert learner.brain.backend == "rate"
