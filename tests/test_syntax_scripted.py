"""LF trees of scripted episodes run in the world (issue 7, "Tests"; thesis §6.3, fig 6.12).

What tests/test_syntax.py lacks: episodes that *ran* -- the scripted executor of
worlds/plans.py moves the arm in the three-object world, the agent's V1 and F2/F4 observe
the target, and the recognition pathway (circuits/recognition.py, rate realisation) observes
the world's events with attention on it (studies/_executors.py). Structures and sentences
are compared exactly; the world is deterministic (same seed, same trajectory), and the seeds
below are placements where each plan does (or, for the failed squash, does not) cause its
event.
"""
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "studies"))
pytest.importorskip("neurocausal.circuits.recognition")
import _executors as X  # noqa: E402
import syntax_mapping as S  # noqa: E402

from neurocausal.seeding import SeedTree  # noqa: E402
from neurocausal.syntax import logical_form, render_tree  # noqa: E402

# plan -> (seed, sentence, heads, kind)
CASES = {
    "touch": (0, "the agent touched the tube", ("TOUCH",), "transitive"),
    "grasp": (0, "the agent grasped the tube", ("GRASP",), "transitive"),
    "squash": (0, "the agent squashed the squashable", ("CAUSE", "SQUASH"), "causative"),
    "bend_down": (1, "the agent bent the lever", ("CAUSE", "BEND"), "causative"),
    "bend_up": (0, "the agent bent the lever", ("CAUSE", "BEND"), "causative"),
    "failed_squash": (0, "the agent pressed the squashable", ("PRESS",), "transitive"),
}


@pytest.fixture(scope="module")
def setup():
    from neurocausal.training import make_touch_agent

    world = X.make_world()
    agent = make_touch_agent(0, "rate", "numpy", joint_limits=world.geometry.limits)   # untrained: F2/F4 silent
    rec, gate = X.make_recognition(SeedTree(0), "rate")
    return world, agent, rec, gate


@pytest.fixture(scope="module")
def trials(setup):
    world, agent, rec, gate = setup
    out = {plan: X.execute(plan, world, agent, rec, gate, seed=seed) for plan, (seed, *_) in CASES.items()}
    out["observed"] = X.observe_only(world, agent, rec, gate, seed=1)
    return out


@pytest.mark.parametrize("plan", list(CASES))
def test_scripted_episode_lf(trials, plan):
    _, sentence, heads, kind = CASES[plan]
    tr = trials[plan]
    lf = logical_form(tr.episode)
    assert (lf.sentence, lf.heads, lf.kind) == (sentence, heads, kind)
    assert tr.executor == "scripted" and lf.plan_source == "Episode.plan"
    # binary branching, and the planned verb kept on the LF
    assert all(len(p.children) <= 2 for p in lf.root.walk())
    assert lf.planned == X.ACTIONS[plan][0]
    # the heads match what the recognition pathway reported on the attended object
    moves = [p.t_start for p in tr.episode.phases(area="F1")]
    said = S.pathway_report(tr.recognition, tr.target, onset=min(moves))
    heard = S.lf_report(lf)
    assert (heard if heard in ("squash", "bend") else None) == (said if said in ("squash", "bend") else None)


def test_causative_tree_carries_the_recognition_pathway(trials):
    lf = logical_form(trials["squash"].episode)
    ip, agr, outer, inner, ap = (p for p in lf.root.walk() if p.category not in ("DP", "NP"))
    assert (outer.head.feature, inner.head.feature, ap.head.feature) == ("CAUSE", "SQUASH", "FLAT")
    # the object's reafferent feedback (Spec of the inner VP) is the pathway's activity
    spec = inner.specifier
    assert {"STS", "PF", "F5m"} <= set(spec.circuits)
    t_event = next(e["time"] for e in trials["squash"].episode.events if e["kind"] == "squash")
    assert spec.window[0] >= t_event - 1e-9           # recognition comes after the event
    assert "F1" in outer.head.circuits and "F2/F4" in outer.head.circuits
    # attention to the object: the attention gate of PF realises Agr
    assert "PF" in agr.head.circuits
    assert trials["squash"].reward > 0 and trials["squash"].episode.phases(area="VTA")


def test_failed_squash_has_no_effect_head(trials):
    tr = trials["failed_squash"]
    lf = logical_form(tr.episode)
    assert "SQUASH" not in lf.bracketed() and not lf.confirmed and lf.recognised == "touch"
    assert not tr.recognition.recognised(kind="squash", object="squashable")
    assert tr.reward == 0.0


def test_observed_event_is_intransitive(trials):
    tr = trials["observed"]
    lf = logical_form(tr.episode)
    assert lf.sentence == "the lever bent" and lf.kind == "intransitive" and lf.heads == ("BEND",)
    assert lf.bracketed() == "[IP [DP the lever]_j [I' [I bent] [VP [DP t_j] [V' [V BEND] [AP [A BENT]]]]]]"
    assert not tr.episode.phases(area="F1")                  # the agent did not act
    assert tr.recognition.recognised(kind="bend", object="lever")


def test_tree_figure_of_a_scripted_episode(trials, tmp_path):
    path = render_tree(logical_form(trials["bend_up"].episode), tmp_path / "bend.png")
    assert path.exists() and path.stat().st_size > 10_000
