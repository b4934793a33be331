"""The sensor boundary (issue 16): learners read the world only through `Senses`.

Every learner runs whole attempts (plan, move, outcome, learn) on a world handle that raises
on any attribute access from code outside the trial, the senses, the movement programs and
the world itself; so the agent, the grasp and causative learners and every circuit they
call touch the world only through `neurocausal.senses.Senses`. And `oracle_*` is the list of
what the agent is given: every use in the learners names a member `Senses` defines.
"""
from __future__ import annotations

import pathlib
import re
import sys

import numpy as np
import pytest

from neurocausal.causative import CausativeLearner, CausativeParams
from neurocausal.grasp import GraspLearner
from neurocausal.senses import Senses
from neurocausal.training import make_touch_agent, touch_world
from neurocausal.worlds import World

ROOT = pathlib.Path(__file__).resolve().parents[1]
# modules that may hold the world: the trial and what it runs (the effectors, the senses) and
# the world's own code; this test module resets it between attempts (the experimenter)
ALLOWED = ("neurocausal.trial", "neurocausal.senses", "neurocausal.movement", "neurocausal.worlds", __name__)


class WorldAccessError(AssertionError):
    pass


class GuardedWorld:
    """A world handle that raises on attribute access from any module outside ``ALLOWED``."""

    def __init__(self, world):
        object.__setattr__(self, "_w", world)
        object.__setattr__(self, "reads", set())

    def __getattr__(self, name):
        caller = sys._getframe(1).f_globals.get("__name__", "")
        if not caller.startswith(ALLOWED):
            raise WorldAccessError(f"{caller} read world.{name}")
        return getattr(object.__getattribute__(self, "_w"), name)

    def __setattr__(self, name, value):
        raise WorldAccessError(f"world.{name} set by {sys._getframe(1).f_globals.get('__name__')}")


def test_the_guard_catches_a_learner_module_reading_the_world():
    g = GuardedWorld(touch_world("tube"))
    ns = {"__name__": "neurocausal.agent"}
    exec("def peek(w):\n    return w.objects", ns)
    with pytest.raises(WorldAccessError, match="neurocausal.agent read world.objects"):
        ns["peek"](g)
    assert g.objects                                    # the test module may


@pytest.fixture(scope="module")
def touch_agent():
    world = touch_world("tube")
    agent = make_touch_agent(0, "rate", "numpy", joint_limits=world.geometry.limits)
    g = GuardedWorld(world)
    outcomes = []
    for k in range(250):
        g.reset(seed=k)
        outcomes.append(agent.attempt_touch(g, "tube").outcome)
        if agent.touch_events >= 10:
            break
    return agent, outcomes


def test_touch_learner_senses_only(touch_agent):
    agent, outcomes = touch_agent
    assert agent.touch_events >= 10 and "TOUCH" in outcomes      # it moved and learned
    g = GuardedWorld(touch_world("tube"))
    g.reset(seed=500)
    ep = agent.attempt_touch(g, "tube", learn=False, explore=False, stage="test")
    assert ep.outcome in ("TOUCH", "NONE") and np.isfinite(ep.miss_distance)


def test_grasp_learner_senses_only(touch_agent):
    agent, _ = touch_agent
    learner = GraspLearner(agent)
    g = GuardedWorld(touch_world("tube"))
    moved = 0
    for k in range(12):
        g.reset(seed=100 + k)
        ep = learner.attempt_grasp(g, "tube")
        moved += ep.outcome != "NONE" or bool(ep.phases(name="move"))
    assert moved > 0 and learner.attempts == 12


def test_causative_learner_senses_only(touch_agent):
    agent, _ = touch_agent
    learner = CausativeLearner(GraspLearner(agent), params=CausativeParams())
    worlds = {k: GuardedWorld(World(objects=(k, *[o for o in ("tube", "squashable", "lever") if o != k])))
              for k in ("squashable", "lever")}
    plans = set()
    for k in range(12):
        kind = ("squashable", "lever")[k % 2]
        worlds[kind].reset(seed=200 + k)
        ep = learner.attempt(worlds[kind], kind)
        plans.add(ep.plan)
    for plan in ("squash", "grasp", "touch"):           # each kind of movement, forced
        worlds["lever"].reset(seed=300)
        learner.attempt(worlds["lever"], "lever", plan=plan, learn=True)
    assert learner.attempts == 15 and plans


def test_oracle_members_are_the_senses_list():
    """`Senses` has no ``oracle_*`` member, and the package calls none."""
    defined = {n for n in dir(Senses) if n.startswith("oracle_")}
    used = set()
    for path in [*(ROOT / "neurocausal").rglob("*.py"), *(ROOT / "circuits").rglob("*.py")]:
        if path.name == "senses.py":
            continue
        used |= set(re.findall(r"\.(oracle_\w+)\(", path.read_text()))
    assert not defined, defined          # issue 17: the agent is given nothing through Senses
    assert used <= defined, used - defined
    readme = (ROOT / "README.md").read_text()
    missing = [n for n in used if n not in readme]
    assert not missing, f"oracle members not listed in the README: {missing}"


def test_test_trials_change_no_counter_and_no_weight(touch_agent):
    """Evaluation and probing are not training (issue 20): learn=False leaves every counter
    and every weight of the learner as it was."""
    agent, _ = touch_agent
    learner = CausativeLearner(GraspLearner(agent), params=CausativeParams())

    def state():
        g = learner.grasp
        counters = (agent.attempts, agent.touch_events, agent.physics_errors, g.attempts, g.grasps,
                    g.stable_grasps, g.physics_errors, learner.attempts, learner.physics_errors)
        weights = [agent.brain.f2f4.weights, *g.f5.maps, *[m for a in learner.cmap.actions for m in learner.cmap.maps[a]]]
        return counters, [np.array(getattr(w, "weights", w)) for w in weights]

    c0, w0 = state()
    world = World(objects=("lever", "tube", "squashable"))
    for k, plan in enumerate((None, "grasp", "touch", "bend")):
        world.reset(seed=700 + k)
        learner.attempt(world, "lever", plan=plan, learn=False, explore=False, stage="test")
    tube = touch_world("tube")
    tube.reset(seed=701)
    learner.grasp.attempt_grasp(tube, "tube", learn=False, explore=False, stage="test")
    tube.reset(seed=702)
    agent.attempt_touch(tube, "tube", learn=False, explore=False, stage="test")
    c1, w1 = state()
    assert c1 == c0
    assert all(np.array_equal(a, b) for a, b in zip(w0, w1))
