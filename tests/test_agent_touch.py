"""End to end, stage 1 (thesis §4.2): babbling learns to reach and touch.

Rate realisation (the spiking one is exercised by the study's quick run and the backend
tests), a few hundred attempts, against the untrained agent on the same placements.
"""
import numpy as np
import pytest

from neurocausal.agent import Agent, ExplorationParams, TouchTraining
from neurocausal.worlds import World


def _test(agent, world, n=20, seed=7):
    rng = np.random.default_rng(seed)
    wins = 0
    for i in range(n):
        p = world.sample_placement(rng, "full", "tube")
        world.reset(seed=100 + i, options={"placements": {"tube": p}})
        wins += agent.attempt_touch(world, "tube", learn=False, explore=False).success
    return wins / n


@pytest.fixture(scope="module")
def trained():
    world = World(objects=("tube",))
    agent = Agent(world.geometry.limits, seed=3, backend="rate")
    untrained = _test(agent, world)
    w0 = agent.brain.f2f4.weights.copy()
    k = 0
    while agent.touch_events < 100 and agent.attempts < 2000:
        world.reset(seed=1000 + k)
        k += 1
        agent.attempt_touch(world, "tube")
    return world, agent, untrained, w0


def test_learning_beats_the_untrained_agent(trained):
    world, agent, untrained, w0 = trained
    after = _test(agent, world)
    # Untrained: the map is silent and the arm stays at rest (0 %). After 100 touches the
    # rate twin touched 65-100 % of these 20 placements over seeds 0-5 (95 % for seed 3):
    # require >= 55 % (20 trials have a binomial sd of ~10 %), 50 points above untrained.
    assert untrained == 0.0
    assert after >= 0.55 and after - untrained >= 0.5
    assert not np.array_equal(agent.brain.f2f4.weights, w0)  # learning changed the weights
    assert agent.touch_events == 100 and agent.attempts > 100


def test_episode_records_the_attempt(trained):
    world, agent, _, _ = trained
    world.reset(seed=5)
    ep = agent.attempt_touch(world, "tube", learn=False, explore=False)
    areas = [p.area for p in ep.timeline]
    assert areas[:3] == ["V1", "F2/F4", "F1"]
    assert ep.trajectory["q"].shape[1] == 2 and len(ep.trajectory["t"]) == len(ep.trajectory["q"])
    assert ep.success == (ep.outcome == "TOUCH")
    assert ep.success or ep.miss_distance > 0


def test_same_seed_same_training():
    def train(seed):
        world = World(objects=("tube",))
        agent = Agent(world.geometry.limits, seed=seed, backend="rate")
        for k in range(40):
            world.reset(seed=k)
            agent.attempt_touch(world, "tube")
        return agent.brain.f2f4.weights.copy(), agent.touch_events

    (wa, na), (wb, nb) = train(11), train(11)
    assert na == nb and np.array_equal(wa, wb)


def test_bad_parameters_are_named():
    from neurocausal import ParameterError

    with pytest.raises(ParameterError, match="annealing"):
        ExplorationParams(annealing="sometimes")
    with pytest.raises(ParameterError, match="window"):
        TouchTraining(window=0)


class _Seen:
    """Senses that report the object at one retinal place (NaN: out of view)."""

    def __init__(self, centroid):
        self.centroid = np.asarray(centroid, dtype=float)

    def percept(self, name):
        return self


class _Touch:
    touched, touch_time, touch_score, trajectory = True, 0.4, 1.0, {}
    q_touch = np.array([0.3, 1.8])


@pytest.mark.parametrize("seen, max_displacement, learned", [
    ((0.12, 0.02), 0.1, True),          # pushed 2 cm: a touch, learned where it is now
    ((0.10, 0.45), 0.1, False),         # carried 20 cm up: a knock
    ((np.nan, np.nan), 0.1, False),     # carried out of the eye's field: a knock
    ((0.10, 0.45), None, True),         # no check (files written before it)
])
def test_a_knock_is_not_learned_as_a_touch(seen, max_displacement, learned):
    """A touch after which the object is seen far from where it was planned on (or not at
    all) teaches F2/F4 nothing and counts no touch event (TouchTraining.max_displacement)."""
    from neurocausal.episode import Episode

    agent = Agent(((-2.2, 2.0), (-2.6, 2.6)), seed=0, backend="rate",
                  training=TouchTraining(max_displacement=max_displacement))
    planned = np.array([0.1, 0.0])
    v1 = agent.brain.v1.encode(planned)
    ep = Episode("touch", 0, "tube", "tube", (0.4, 0.0))
    w0 = agent.brain.f2f4.weights.copy()
    agent._learn_touch(_Seen(seen), ep, v1, planned, _Touch(), 0.5)
    assert (agent.touch_events == 1) == learned
    assert (not np.array_equal(agent.brain.f2f4.weights, w0)) == learned
    assert bool(ep.phases(name="knock")) == (not learned)
    from neurocausal import ParameterError

    with pytest.raises(ParameterError, match="max_displacement"):
        TouchTraining(max_displacement=-0.1)
