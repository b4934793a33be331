"""The LF / VP-shell tree of an episode (thesis ch. 6, §6.3, figs 6.9-6.12).

Scripted episodes of each kind, built by hand with the phases and events the agent records
(stage 1 as `Agent.attempt_touch` fills them; stages 2-3 with F5, dlPFC, STS and PF phases),
and one real stage-1 touch. Structures and sentences are compared exactly; windows to 1e-9 s
(they are copied from the phases, not computed).
"""
import numpy as np
import pytest

from neurocausal.episode import Episode
from neurocausal.errors import ParameterError
from neurocausal.syntax import XP, LogicalForm, bracketed, logical_form, past_tense, phase_role, render_tree


def _episode(plan, kind, events, phases, name=None):
    ep = Episode("scripted", 0, name or kind, kind, (0.3, 0.1), plan=plan, percept={"centroid": [0.3, 0.1]})
    for ph in phases:
        ep.add_phase(*ph)
    ep.events = [dict(e, object=e.get("object", name or kind)) for e in events]
    return ep


# Stage 1-2 circuits: V1 percept, dlPFC plan, F2/F4 reach, F5 perturbation, F1 movement.
def _acting(extra=()):
    return [("perceive", "V1", -0.1, -0.1), ("select_plan", "dlPFC", -0.1, 0.0), ("plan_reach", "F2/F4", -0.1, 0.0),
            ("perturb", "F5", 0.4, 0.6), ("move", "F1", 0.0, 1.5), *extra,
            ("learn", "F2/F4", 1.5, 1.5)]


TOUCH = dict(time=0.8, kind="touch", part="palm", value=0.9)
KINDS = {
    "touch": lambda: _episode("touch", "tube", [TOUCH], [p for p in _acting([("touch", "hand", 0.8, 0.8),
                                                                             ("dopamine", "VTA", 0.8, 0.8)])
                                                         if p[1] not in ("F5", "dlPFC")]),
    "grasp": lambda: _episode("grasp", "tube", [TOUCH, dict(time=0.9, kind="grasp", part="fingers", value=0.8),
                                                dict(time=1.3, kind="lift", part="hand", value=1.0)],
                              _acting([("touch", "hand", 0.8, 0.8), ("recognise", "STS", 0.8, 1.0)])),
    "squash": lambda: _episode("squash", "squashable",
                               [TOUCH, dict(time=1.1, kind="squash", part="plates", value=0.01)],
                               _acting([("touch", "hand", 0.8, 0.8), ("recognise", "STS", 0.8, 1.2),
                                        ("recognise", "PF", 0.9, 1.2), ("dopamine", "VTA", 1.1, 1.1)])),
    "bend": lambda: _episode("bend", "lever", [TOUCH, dict(time=1.0, kind="bend", part="rod", value=-1.0)],
                             _acting([("causative_plan", "F5", 0.5, 1.0), ("recognise", "PF", 0.9, 1.1)])),
    "failed squash": lambda: _episode("squash", "squashable", [TOUCH], _acting([("touch", "hand", 0.8, 0.8)])),
    "observed": lambda: _episode("touch", "lever", [dict(time=0.5, kind="bend", part="rod", value=-1.0)],
                                 [("perceive", "V1", 0.0, 0.0), ("recognise", "STS", 0.4, 0.6)]),
}

EXPECTED = {
    "touch": ("the agent touched the tube", ("TOUCH",), "transitive",
              "[IP [DP the agent]_i [I' [I touched] [AgrP [DP the tube]_j [Agr' [Agr AGR] "
              "[VP [DP t_i] [V' [V TOUCH] [DP t_j]]]]]]]"),
    "grasp": ("the agent grasped the tube", ("GRASP",), "transitive",
              "[IP [DP the agent]_i [I' [I grasped] [AgrP [DP the tube]_j [Agr' [Agr AGR] "
              "[VP [DP t_i] [V' [V GRASP] [DP t_j]]]]]]]"),
    "squash": ("the agent squashed the squashable", ("CAUSE", "SQUASH"), "causative",
               "[IP [DP the agent]_i [I' [I squashed] [AgrP [DP the squashable]_j [Agr' [Agr AGR] "
               "[VP [DP t_i] [V' [V CAUSE] [VP [DP t_j] [V' [V SQUASH] [AP [A FLAT]]]]]]]]]]"),
    "bend": ("the agent bent the lever", ("CAUSE", "BEND"), "causative",
             "[IP [DP the agent]_i [I' [I bent] [AgrP [DP the lever]_j [Agr' [Agr AGR] "
             "[VP [DP t_i] [V' [V CAUSE] [VP [DP t_j] [V' [V BEND] [AP [A BENT]]]]]]]]]]"),
    "failed squash": ("the agent pressed the squashable", ("PRESS",), "transitive",
                      "[IP [DP the agent]_i [I' [I pressed] [AgrP [DP the squashable]_j [Agr' [Agr AGR] "
                      "[VP [DP t_i] [V' [V PRESS] [DP t_j]]]]]]]"),
    "observed": ("the lever bent", ("BEND",), "intransitive",
                 "[IP [DP the lever]_j [I' [I bent] [VP [DP t_j] [V' [V BEND] [AP [A BENT]]]]]]"),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_structure_sentence_and_bracketing(kind):
    lf = logical_form(KINDS[kind]())
    sentence, heads, lf_kind, brackets = EXPECTED[kind]
    assert lf.sentence == sentence
    assert lf.heads == heads
    assert lf.kind == lf_kind
    assert lf.bracketed() == brackets
    assert bracketed(lf.root) == brackets
    # Binary branching (§6.1.5): at most a specifier and a complement under every head.
    assert all(len(p.children) <= 2 for p in lf.root.walk())


def test_which_projections_exist():
    cats = {k: [p.category for p in logical_form(f()).root.walk() if p.category not in ("DP", "NP")]
            for k, f in KINDS.items()}
    assert cats["squash"] == ["IP", "AgrP", "VP", "VP", "AP"]
    assert cats["grasp"] == cats["touch"] == cats["failed squash"] == ["IP", "AgrP", "VP"]
    # The intransitive alternation: no agent, no CAUSE shell, no object agreement.
    assert cats["observed"] == ["IP", "VP", "AP"]
    obs = logical_form(KINDS["observed"]())
    assert obs.root.specifier.role == "object" and obs.planned is None
    assert "CAUSE" not in obs.heads and "the agent" not in obs.bracketed()


def test_a_failed_squash_has_no_squash_head_and_keeps_the_plan():
    lf = logical_form(KINDS["failed squash"]())
    assert "SQUASH" not in lf.bracketed()
    assert (lf.planned, lf.recognised, lf.confirmed) == ("squash", "touch", False)
    ok = logical_form(KINDS["squash"]())
    assert (ok.planned, ok.plan_source, ok.recognised, ok.confirmed) == ("squash", "dlPFC", "squash", True)


def test_failed_bend_and_miss():
    ep = KINDS["failed squash"]()
    ep.object_name = ep.object_kind = "lever"
    ep.plan = "bend"
    ep.timeline = [p for p in ep.timeline if p.area != "dlPFC"]   # plan from Episode.plan
    for e in ep.events:
        e["object"] = "lever"
    lf = logical_form(ep)
    assert lf.sentence == "the agent pushed the lever" and lf.plan_source == "Episode.plan"
    ep.events = []
    miss = logical_form(ep)
    assert miss.sentence == "the agent missed the lever" and miss.recognised is None and miss.heads == ("MISS",)


def test_the_verb_is_read_from_the_dlpfc_plan():
    # dlPFC selected squash although Episode.plan still says touch (the select_plan detail wins).
    ep = KINDS["squash"]()
    ep.plan = "touch"
    ep.timeline[1].detail["plan"] = "squash"
    lf = logical_form(ep)
    assert lf.planned == "squash" and lf.plan_source == "dlPFC" and lf.confirmed
    # The verb passed I, Agr, CAUSE from SQUASH (head movement, §6.1.3): one chain.
    assert [h.feature for h in lf.head_chain] == ["SQUASH", "CAUSE", "AGR", "PAST"]
    assert lf.root.head.form == "squashed"


def test_unstable_grasp_is_still_grasp_and_effects_on_other_objects_are_ignored():
    ep = KINDS["grasp"]()
    ep.events[-1]["value"] = 0.0                                   # unstable lift
    ep.events.append(dict(time=1.0, object="lever", kind="bend", part="rod", value=1.0))
    lf = logical_form(ep)
    assert lf.sentence == "the agent grasped the tube" and lf.kind == "transitive"


def test_effect_before_the_movement_is_not_caused():
    ep = KINDS["failed squash"]()
    ep.events.insert(0, dict(time=-0.05, object="squashable", kind="squash", part="plates", value=0.01))
    assert logical_form(ep).heads == ("PRESS",)


def test_knott_readings_are_attached():
    lf = logical_form(KINDS["squash"]())
    ip, agr, outer, inner, ap = (p for p in lf.root.walk() if p.category not in ("DP", "NP"))
    for p in (ip, agr, outer, inner, ap):
        r = p.reading
        assert r.context and r.operation and r.reafferent_feedback and r.new_context
    assert "attend to the agent" in ip.reading.operation
    assert "attend to the squashable" in agr.reading.operation
    assert outer.reading.operation.startswith("CAUSE") and "F2/F4" in outer.reading.operation
    assert "F5" in outer.reading.operation
    assert "agent's body" in outer.reading.reafferent_feedback
    # §6.3.3: the inner VP's context is the outer VP's new context, the agent touching the object.
    assert inner.reading.context.startswith(outer.reading.new_context)
    assert "configuration changes" in inner.reading.reafferent_feedback


def test_circuits_and_windows_come_from_the_phases():
    lf = logical_form(KINDS["squash"]())
    outer, inner = lf.find("VP")
    assert outer.head.circuits == ("F2/F4", "F1", "F5", "dlPFC")
    assert outer.head.window == pytest.approx((-0.1, 1.5), abs=1e-9)
    assert outer.specifier.circuits == ("hand",)                    # the agent's reafferent feedback
    assert outer.specifier.window == pytest.approx((0.8, 0.8), abs=1e-9)
    # No causative phase recorded (stage 3 not yet): SQUASH is timed by the recognised event.
    assert inner.head.circuits == ("dlPFC",) and inner.head.window == pytest.approx((1.1, 1.1), abs=1e-9)
    assert inner.specifier.circuits == ("STS", "PF")
    assert inner.specifier.window == pytest.approx((0.8, 1.2), abs=1e-9)
    assert lf.find("AP")[0].circuits == ("VTA",)
    assert lf.find("AgrP")[0].head.circuits == ("V1",)
    assert lf.root.window == pytest.approx((-0.1, 1.5), abs=1e-9)
    # Learning comes after the episode as perceived: not in the tree.
    assert [(p.name, p.area) for p in lf.unplaced] == [("learn", "F2/F4")]
    # A stage-3 causative-map phase realises the inner head.
    bend = logical_form(KINDS["bend"]()).find("VP")[1]
    assert bend.head.circuits == ("F5", "dlPFC") and bend.head.window == pytest.approx((0.5, 1.0), abs=1e-9)
    # The IP has no modelled circuit (§7.4: only the two VPs are modelled): dlPFC only.
    assert lf.root.head.circuits == ("dlPFC",) and lf.root.specifier.circuits == ()


def test_unknown_phases_are_tolerated():
    ep = KINDS["squash"]()
    ep.add_phase("mystery", "cerebellum", 0.2, 0.3)
    lf = logical_form(ep)
    assert lf.sentence == "the agent squashed the squashable"
    assert ("mystery", "cerebellum") in [(p.name, p.area) for p in lf.unplaced]
    assert "cerebellum" not in lf.root.circuits


def test_phase_roles():
    from neurocausal.episode import Phase
    role = lambda n, a: phase_role(Phase(n, a, 0.0, 0.0))  # noqa: E731
    assert role("perceive", "V1") == "percept"
    assert role("plan_reach", "F2/F4") == "action" and role("perturb", "F5") == "action"
    assert role("select_plan", "dlPFC") == "plan"
    assert role("recognise", "STS") == "recognition" and role("recognise", "F5") == "recognition"
    assert role("attention_gate", "STS") == "attend_object"
    assert role("causative_plan", "F5") == "causative"
    assert role("learn", "F2/F4") is None and role("x", "y") is None


def test_annotated_bracketing():
    text = logical_form(KINDS["squash"]()).bracketed(annotate=True)
    assert "[V CAUSE {F2/F4,F1,F5,dlPFC t = -0.10 to 1.50 s}]" in text
    assert "[V SQUASH {dlPFC t = 1.10 s}]" in text


def test_past_tense():
    assert [past_tense(v) for v in ("touch", "grasp", "squash", "bend", "press", "push", "miss", "lift")] == \
        ["touched", "grasped", "squashed", "bent", "pressed", "pushed", "missed", "lifted"]


def test_errors_name_the_parameter():
    ep = KINDS["touch"]()
    ep.plan = "juggle"
    with pytest.raises(ParameterError) as e:
        logical_form(ep)
    assert e.value.name == "Episode.plan" and e.value.value == "juggle"
    ep = KINDS["touch"]()
    ep.object_name = ""
    with pytest.raises(ParameterError, match="Episode.object_name"):
        logical_form(ep)
    obs = KINDS["observed"]()
    obs.events = [dict(TOUCH, object="lever")]                     # touch does not alternate
    with pytest.raises(ParameterError, match="Episode.events"):
        logical_form(obs)
    import pickle
    err = pickle.loads(pickle.dumps(e.value))
    assert err.name == "Episode.plan"


def test_to_dict_is_json():
    import json
    d = logical_form(KINDS["squash"]()).to_dict()
    assert json.loads(json.dumps(d))["sentence"] == "the agent squashed the squashable"


@pytest.mark.parametrize("kind", ["squash", "observed"])
def test_figure_is_written(tmp_path, kind):
    path = render_tree(logical_form(KINDS[kind]()), tmp_path / f"{kind}.png")
    assert path.exists() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))                        # atomic: no leftovers


def test_real_stage1_touch():
    from neurocausal.agent import Agent
    from neurocausal.worlds import World

    world = World(objects=("tube",))
    agent = Agent(world.geometry.limits, seed=0, backend="rate")
    for k in range(60):            # babbling touches ~30% of attempts: P(no touch in 60) < 1e-9
        world.reset(seed=k)
        ep = agent.attempt_touch(world, "tube")
        if ep.success:
            break
    assert ep.success
    lf = logical_form(ep)
    assert isinstance(lf, LogicalForm) and isinstance(lf.root, XP)
    assert lf.sentence == "the agent touched the tube" and lf.heads == ("TOUCH",) and lf.confirmed
    (vp,) = lf.find("VP")
    assert set(vp.head.circuits) == {"F2/F4", "F1"}
    move = ep.phases(area="F1", name="move")[0]
    touch = ep.phases(name="touch")[0]
    t0, t1 = vp.head.window
    assert t0 <= 0.0 < t1 and t1 == pytest.approx(move.t_end)
    assert vp.specifier.window[0] == pytest.approx(touch.t_start)   # the hand's contact
    assert t0 <= touch.t_start <= t1
    assert lf.find("AgrP")[0].head.circuits == ("V1",)
