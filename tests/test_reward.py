"""Dopamine core: critic, reward prediction error, reward-weighted learning, replay."""
import numpy as np
import pytest

from neurocausal.errors import ParameterError
from neurocausal.plasticity import ThreeFactorRule
from neurocausal.population import PopulationCode
from neurocausal.replay import Experience, ReplayBuffer, ReplayLearner
from neurocausal.reward import Critic, RewardPredictionError, RewardWeighting


def test_critic_learns_the_expectation_per_context():
    # Delta rule: after k rewards r, V = r (1 - (1 - alpha)^k) exactly (rtol 1e-12).
    critic = Critic(learning_rate=0.2)
    for _ in range(10):
        critic.update("tube", 1.0)
        critic.update("lever", 0.25)
    assert critic.value("tube") == pytest.approx(1 - 0.8 ** 10, rel=1e-12)
    assert critic.value("lever") == pytest.approx(0.25 * (1 - 0.8 ** 10), rel=1e-12)
    assert critic.value("never seen") == 0.0
    indexed = Critic(n_contexts=3, learning_rate=0.5)
    indexed.update(2, 1.0)
    assert indexed.values() == {0: 0.0, 1: 0.0, 2: 0.5}


def test_positive_mode_blocks_a_predicted_reward_and_ignores_omission():
    # Blocking (thesis §4.1.2): a fully predicted reward releases (almost) no dopamine.
    rpe, critic = RewardPredictionError("positive"), Critic(learning_rate=0.3)
    first = rpe.step(critic, "ctx", 1.0)
    for _ in range(40):
        last = rpe.step(critic, "ctx", 1.0)
    assert first == pytest.approx(1.0) and 0 <= last < 1e-5  # 0.7^40 = 6e-7
    assert rpe.step(critic, "ctx", 0.0) == 0.0  # omitted reward: no dip in this mode
    assert rpe.step(critic, "ctx", 2.0) > 0.9  # better than predicted: a burst


def test_signed_mode_dips_when_a_predicted_reward_fails():
    rpe, critic = RewardPredictionError("signed"), Critic(learning_rate=0.3)
    for _ in range(40):
        rpe.step(critic, "ctx", 1.0)
    assert rpe.step(critic, "ctx", 0.0) == pytest.approx(-1.0, abs=1e-5)
    # Per context: an unpredicted reward in a new context is a full burst.
    assert rpe.step(critic, "other", 1.0) == pytest.approx(1.0)
    assert RewardPredictionError("signed", gain=2.0)(0.5, 1.0) == pytest.approx(-1.0)


def test_reward_weighting_scales_with_score_and_stops_below_expectation():
    rw = RewardWeighting(base=0.5)
    assert rw(0.8, expected=0.0) == pytest.approx(0.4)
    assert rw(0.4, expected=0.0) == pytest.approx(0.2)  # proportional to the score
    assert rw(0.4, expected=0.6) == 0.0  # below the expectation: not learned
    assert RewardWeighting(mode="excess")(0.9, 0.6) == pytest.approx(0.3)
    assert RewardWeighting(mode="excess")(0.5, 0.6) == 0.0


def test_replay_window_keeps_the_last_n():
    buf = ReplayBuffer(3)
    for k in range(5):
        buf.add(k)
    assert list(buf) == [2, 3, 4] and len(buf) == 3 and buf.full and buf.n_added == 5
    s = buf.sample(2, np.random.default_rng(0))
    assert len(set(s)) == 2 and set(s) <= {2, 3, 4}
    assert buf.sample(2, np.random.default_rng(0)) == s  # same seed, same sample


def test_reward_weighted_replay_learning_changes_weights_and_drops_poor_data():
    code = PopulationCode(20)
    rule = ThreeFactorRule(0.2)
    good = Experience(code.encode(-0.5), code.encode(0.5), score=0.9)
    poor = Experience(code.encode(0.5), code.encode(-0.5), score=0.2)
    learner = ReplayLearner(rule, RewardWeighting(), Critic(learning_rate=0.2), ReplayBuffer(12))
    W = np.zeros((20, 20))
    assert learner.observe(W, poor) == 1  # expectation starts low: learned at first
    w_poor_first = W[np.argmax(poor.post), np.argmax(poor.pre)]
    assert w_poor_first > 0  # learning changed something
    for _ in range(10):
        learner.observe(W, good)
    # The expectation has risen above the poor score: replaying the window no longer
    # learns it, while the good experience keeps being strengthened.
    assert learner.critic.value(None) > poor.score
    assert len(learner.buffer) == 11 and learner.train_epoch(W) == 10  # the 10 goods, not poor
    assert W[np.argmax(good.post), np.argmax(good.pre)] > 5 * W[np.argmax(poor.post), np.argmax(poor.pre)]
    assert W[np.argmax(poor.post), np.argmax(poor.pre)] == pytest.approx(w_poor_first)
    # The learned map reads out the good association (WTA-local on W @ pre).
    assert code.decode(W @ code.encode(-0.5)) == pytest.approx(0.5, abs=code.spacing)


def test_learner_without_replay_learns_each_experience_once():
    code = PopulationCode(10)
    learner = ReplayLearner(ThreeFactorRule(0.1))
    W = np.zeros((10, 10))
    n = learner.observe(W, Experience(code.encode(0.0), code.encode(0.0), score=1.0))
    assert n == 1 and W.sum() > 0
    with pytest.raises(ParameterError, match="buffer"):
        learner.train_epoch(W)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: Critic(learning_rate=0.0), "Critic.learning_rate"),
        (lambda: Critic(learning_rate=1.5), "Critic.learning_rate"),
        (lambda: Critic(n_contexts=0), "Critic.n_contexts"),
        (lambda: Critic(n_contexts=2).update(5, 1.0), "Critic.context"),
        (lambda: Critic().update("a", float("nan")), "Critic.reward"),
        (lambda: RewardPredictionError("negative"), "mode"),
        (lambda: RewardPredictionError(gain=-1.0), "gain"),
        (lambda: RewardWeighting(base=-1.0), "base"),
        (lambda: RewardWeighting()(-0.1), "score"),
        (lambda: ReplayBuffer(0), "capacity"),
        (lambda: ReplayBuffer(2).sample(3, np.random.default_rng()), "sample.k"),
    ],
)
def test_errors_name_the_parameter(call, name):
    with pytest.raises(ParameterError, match=name):
        call()
