"""The logical form (LF) of an executed episode: X-bar schemas, VP shells and head movement.

Thesis chapter 6. An episode the agent performed (or only watched) is described by the LF
of the sentence that reports it, read as Knott's sequence of sensorimotor operations
(§6.2, fig 6.10): attend to the agent (IP), attend to the object (AgrP), run the motor
program (outer VP, head CAUSE), and -- for a causative action -- the effect the object
undergoes (inner VP, head e.g. SQUASH), fig 6.12. Every X-bar schema has Knott's reading
(fig 6.11): the XP is the *context* in which an operation runs, the head X is the
*operation*, the specifier its *reafferent feedback*, the complement the *new context*.

The tree is built from what the episode recorded, not from a template:

========================================  ===============================================
what happened                             LF (surface form after head movement)
========================================  ===============================================
hand touched the attended object          transitive, V = TOUCH ("the agent touched the tube")
a grasp event (stable or unstable)        transitive, V = GRASP ("the agent grasped the tube")
a squash / bend event after the agent     VP shell: V = CAUSE > V = SQUASH / BEND
acted                                     ("the agent squashed the squashable")
planned squash / bend, contact, no        transitive, V = PRESS / PUSH: what the hand did;
effect                                    no SQUASH head ("the agent pressed the squashable")
agent acted, no contact with the object   transitive, V = MISS ("the agent missed the tube")
a squash / bend event, the agent did      intransitive alternation (§2.3, §6.1.5): no agent,
not act (observed only)                   no CAUSE, no AgrP ("the lever bent")
========================================  ===============================================

A failed causative action is reported by what the hand did, not as "tried to squash": a
control verb (TRY + infinitive) is a second clause the model has no operation for, while
the outer VP alone is exactly the stage 1-2 motor program that ran (§6.3.2). The planned
verb is kept on the `LogicalForm` (``planned``, ``confirmed``) for a study to report.

The verb is read from the plan held in dlPFC (Knott: heads describe operations *as planned*,
§6.2) -- a ``"select_plan"`` phase of area ``"dlPFC"`` when the episode has one, else
``Episode.plan`` -- and confirmed by the event the recognition pathway reported.

Circuits and time windows come from the episode's phases, sorted by `phase_role`; phases
it does not know are kept in `LogicalForm.unplaced` and do not change the tree.

This module reads an episode into an LF; the tree itself (`SensorimotorReading`, `Head`,
`XP`, `LogicalForm`, `bracketed`) and its figure (`render_tree`) are in
`neurocausal.syntax_tree`, and are re-exported here.
"""
from __future__ import annotations

from .episode import Episode, Phase
from .errors import ParameterError
from .syntax_tree import XP, Head, LogicalForm, SensorimotorReading, _window, bracketed, render_tree

PLANS = ("touch", "grasp", "squash", "bend")
EFFECTS = ("squash", "bend")  # change-of-state verbs: the ones with a causative alternation (§2.3)

# Areas named as in thesis ch. 4-5 and the circuits/ package.
REACH_AREAS = ("F2/F4",)          # stage 1: the reach map (§4.2)
PERTURBATION_AREAS = ("F5",)      # stage 2: the perturbation network (§4.3)
MOTOR_AREAS = ("F1",)             # the executed motor command
ACTION_AREAS = REACH_AREAS + PERTURBATION_AREAS + MOTOR_AREAS
PLAN_AREAS = ("dlPFC",)           # the action plan, read out at the heads (§6.2)
RECOGNITION_AREAS = ("STS", "PF")  # the action-recognition pathway (§2.2, §7.4)
REWARD_AREAS = ("VTA",)
FEEDBACK_AREAS = ("hand",)        # the agent's own body: contacts of the hand

# Head features of the LF and the verbs that spell them out.
VERB_OF_FEATURE = {"TOUCH": "touch", "GRASP": "grasp", "SQUASH": "squash", "BEND": "bend",
                   "PRESS": "press", "PUSH": "push", "MISS": "miss"}
# The result state, the complement of the inner VP (the new context).
STATE_OF_EFFECT = {"squash": "FLAT", "bend": "BENT"}
# What a hand in contact did when the planned effect did not come (a failed causative).
CONTACT_VERB_OF_PLAN = {"squash": "PRESS", "bend": "PUSH", "touch": "TOUCH", "grasp": "TOUCH"}

_IRREGULAR_PAST = {"bend": "bent", "grasp": "grasped", "catch": "caught", "hold": "held",
                   "break": "broke", "put": "put", "give": "gave", "see": "saw"}

__all__ = ["PLANS", "EFFECTS", "SensorimotorReading", "Head", "XP", "LogicalForm",
           "phase_role", "past_tense", "logical_form", "bracketed", "render_tree"]


def past_tense(verb: str) -> str:
    """The past tense of an English verb stem (the I head's PAST feature, §6.1.3).

    >>> [past_tense(v) for v in ("touch", "grasp", "squash", "bend", "press", "miss")]
    ['touched', 'grasped', 'squashed', 'bent', 'pressed', 'missed']
    """
    v = verb.lower()
    if v in _IRREGULAR_PAST:
        return _IRREGULAR_PAST[v]
    if v.endswith("e"):
        return v + "d"
    if v.endswith("y") and len(v) > 1 and v[-2] not in "aeiou":
        return v[:-1] + "ied"
    return v + "ed"


# --------------------------------------------------------------------------------------
# Reading an episode
# --------------------------------------------------------------------------------------
def phase_role(phase: Phase) -> str | None:
    """Which part of the LF a phase realises, from its name and area.

    Returns one of ``"attend_agent"`` (I), ``"attend_object"`` (Agr), ``"percept"`` (the
    object's DP: what attending to it returns), ``"plan"`` (dlPFC: the heads are read from
    it), ``"action"`` (reach / perturbation / motor: the outer V), ``"causative"`` (the
    inner V), ``"recognition"`` (STS, PF: the reafferent feedback that confirms the verb),
    ``"feedback"`` (the hand: the agent's reafferent feedback), ``"reward"`` (VTA, the new
    context reached), or None: not part of the episode as perceived (``"learn"``: plasticity
    after it) or unknown.
    """
    name, area = phase.name.lower(), phase.area
    if name.startswith("learn") or name == "physics_error":
        return None
    if "attend_agent" in name or "attend_self" in name:
        return "attend_agent"
    if "causative" in name or "causative" in area.lower():
        return "causative"
    # The attention gate sits on the recognition pathway but is attention to the object.
    if "attend" in name or "attention" in name or "gate" in name:
        return "attend_object"
    if "recogn" in name or area in RECOGNITION_AREAS:
        return "recognition"
    if name == "perceive" or area == "V1":
        return "percept"
    if area in PLAN_AREAS or name == "select_plan":
        return "plan"
    if area in ACTION_AREAS:
        return "action"
    if area in FEEDBACK_AREAS or name in ("touch", "grasp", "lift", "release", "proprioception"):
        return "feedback"
    if area in REWARD_AREAS:
        return "reward"
    return None


def _noun(ep: Episode) -> str:
    kind = ep.object_kind or ep.object_name.rstrip("0123456789_")
    return kind.replace("_", " ")


def _plan(ep: Episode) -> tuple[str, str, list]:
    sel = [p for p in ep.timeline if p.name == "select_plan" and p.area in PLAN_AREAS]
    if sel:
        d = sel[-1].detail
        plan = d.get("plan", d.get("action", ep.plan))
        return plan, "dlPFC", sel
    return ep.plan, "Episode.plan", []


def _dp(words: str, role: str, index: str, reading=None, phases=(), events=()) -> XP:
    det, _, noun = words.partition(" ")
    return XP("DP", Head("D", det), complement=XP("NP", Head("N", noun)), reading=reading,
              phases=list(phases), events=list(events), index=index, role=role)


def _object_dp(noun: str, index: str, percept_phases, episode) -> XP:
    """The attended object's DP: what attending to it returns (its V1 percept, §6.2)."""
    return _dp(noun, "object", index, phases=percept_phases,
               reading=SensorimotorReading(f"attention directed to {noun}", "identify the attended object",
                                           f"its percept (V1: {_fmt_percept(episode)})", f"{noun} represented"))


def _trace(index: str, role: str, phases=(), events=(), reading=None) -> XP:
    return XP("DP", Head("D", "t"), reading=reading, phases=list(phases), events=list(events),
              index=index, trace=True, role=role)


def logical_form(episode: Episode) -> LogicalForm:
    """Build the LF of an executed (or observed) episode (thesis §6.3, figs 6.9, 6.12).

    Parameters
    ----------
    episode : Episode
        Read: ``object_name`` / ``object_kind`` (the attended object), ``plan`` or a
        ``"select_plan"`` phase of area ``"dlPFC"`` (detail ``plan``), ``timeline`` (sorted by
        `phase_role`) and ``events`` on the attended object (touch by the hand, grasp, lift,
        squash, bend).

    Returns
    -------
    LogicalForm

    Raises
    ------
    ParameterError
        No attended object; an unknown plan; a physics blow-up; an observed episode with no
        change-of-state event on the object (nothing to report without an agent).
    """
    if not episode.object_name:
        raise ParameterError("Episode.object_name", episode.object_name, "the name of the attended object")
    if episode.outcome == "PHYSICS_ERROR":
        raise ParameterError("Episode.outcome", episode.outcome, "an episode that ran to its end")
    by_role: dict = {}
    unplaced = []
    for p in episode.timeline:
        r = phase_role(p)
        (by_role.setdefault(r, []) if r else unplaced).append(p)
    get = lambda r: by_role.get(r, [])  # noqa: E731
    obj = episode.object_name
    # Attention selects the object: events on other objects are not part of this episode.
    events = sorted((e for e in episode.events if e.get("object") == obj), key=lambda e: float(e["time"]))
    agent_acted = bool(get("action") or get("causative"))
    ep_window = _window(episode.timeline, events)
    noun = "the " + _noun(episode)

    if not agent_acted:
        return _intransitive(episode, noun, events, get, unplaced, ep_window)

    plan, source, select = _plan(episode)
    if plan not in PLANS:
        raise ParameterError("Episode.plan", plan, "one of " + ", ".join(repr(p) for p in PLANS))
    onset = min(p.t_start for p in get("action") + get("causative"))
    move = [p for p in get("action") if p.area in MOTOR_AREAS]
    if move:
        onset = min(p.t_start for p in move)
    # Only effects after the movement began were caused by it (§6.3.3).
    effect = next((e for e in events if e["kind"] in EFFECTS and float(e["time"]) >= onset), None)
    contact = [e for e in events if (e["kind"] == "touch" and e.get("part") != "arm") or e["kind"] in ("grasp", "lift")]
    grasps = [e for e in events if e["kind"] == "grasp"]
    hand_touch = [e for e in events if e["kind"] == "touch" and e.get("part") != "arm"]
    recognised, outer_feature = _recognised(plan, effect, grasps, hand_touch)
    verb = recognised if effect is not None else VERB_OF_FEATURE[outer_feature]
    confirmed = recognised == plan
    subj, obj_i = "i", "j"

    # Recognition phases that name what they recognised (the pathway's "recognise" phases
    # carry detail kind): those of the effect are the object's reafferent feedback (Spec of
    # the inner VP); those of the contact (touch, grasp) belong with the agent's (Spec of the
    # outer VP). Phases that do not say what they recognised go with the effect, as before.
    recog = [p for p in get("recognition") if p.detail.get("object", obj) == obj]
    if effect is not None:
        recog_effect = [p for p in recog if p.detail.get("kind", effect["kind"]) == effect["kind"]]
        recog_contact = [p for p in recog if p not in recog_effect]
    else:
        recog_effect, recog_contact = [], recog
    # The inner VP (the effect the object undergoes), only when it happened.
    inner = None if effect is None else _inner_vp(effect, noun, get, select, obj_i, recog_effect)
    outer = _outer_vp(inner, outer_feature, recognised, noun, get, select, subj, obj_i, contact, grasps,
                      recog_contact)
    chain_v = ([inner.head] if inner is not None else []) + [outer.head]
    agr, ip = _attention_phrases(episode, noun, verb, get, select, subj, obj_i, outer)
    kind = "causative" if inner is not None else "transitive"
    return LogicalForm(ip, kind, verb, plan, source, recognised, confirmed,
                       tuple(chain_v) + (agr.head, ip.head), ep_window, unplaced)


def _recognised(plan: str, effect, grasps, hand_touch) -> tuple:
    """(recognised event kind or None, the outer V head's feature) of an episode the agent
    acted in: the effect (CAUSE), else the grasp or touch that confirms the plan, else what
    the hand did instead (a failed causative: PRESS / PUSH), else MISS."""
    if effect is not None:
        return effect["kind"], "CAUSE"
    if plan == "grasp" and grasps:
        return "grasp", "GRASP"
    if plan == "touch" and (hand_touch or grasps):
        return "touch", "TOUCH"
    if grasps:                                        # a grasp where a touch or effect was planned
        return "grasp", "GRASP"
    if hand_touch:
        return "touch", CONTACT_VERB_OF_PLAN[plan]
    return None, "MISS"


def _inner_vp(effect, noun: str, get, select, obj_i: str, recog_effect) -> XP:
    """The inner VP of a VP shell: the effect the object undergoes, with its result state
    as complement (thesis §6.3.3, fig 6.12)."""
    eff = effect["kind"]
    state_ev = [effect]
    state = XP("AP", Head("A", STATE_OF_EFFECT[eff], events=state_ev), role="new state",
               phases=list(get("reward")),
               reading=SensorimotorReading(
                   context=f"{noun} {past_tense(eff)}",
                   operation=f"hold the state {STATE_OF_EFFECT[eff]}",
                   reafferent_feedback="-",
                   new_context="the episode complete; its reward (VTA) signalled"))
    return XP("VP", Head("V", eff.upper(), phases=get("causative"), events=[effect], read_from=select),
              specifier=_trace(obj_i, "object", phases=recog_effect, events=[effect]),
              complement=state, role="effect",
              reading=SensorimotorReading(
                  context=f"the agent touching {noun} (the outer VP's new context)",
                  operation=f"{eff.upper()}: the causative plan, defined by its effect (§6.3.3)",
                  reafferent_feedback=f"{noun} as its configuration changes, recognised (STS, PF)",
                  new_context=f"{noun} {STATE_OF_EFFECT[eff].lower()}"))


def _outer_vp(inner, outer_feature: str, recognised, noun: str, get, select, subj: str, obj_i: str, contact,
              grasps, recog_contact) -> XP:
    """The outer VP: the stage 1-2 motor program, ending with the hand on the object
    (thesis §6.3.2); its complement is the inner VP when there is one."""
    feedback_ev = contact
    if inner is not None:
        new_context = inner
        what = "touching" if not grasps else "holding"
    else:
        what = {"GRASP": "holding", "MISS": "beside"}.get(outer_feature, "touching")
        new_context = _trace(obj_i, "object", events=contact, phases=list(get("reward")),
                             reading=SensorimotorReading(
                                 context=f"the motor program on {noun} run",
                                 operation="-", reafferent_feedback="-",
                                 new_context=f"the agent {what} {noun}"))
        if recognised is None:
            new_context.role = "object (not reached)"
    areas = {p.area for p in get("action")}
    programs = [f"{what_} ({a})" for a, what_ in (("F2/F4", "reach"), ("F5", "perturbations"), ("F1", "motor command"))
                if a in areas]
    return XP("VP", Head("V", outer_feature, phases=get("action"), read_from=select,
                         events=[] if inner is not None else contact),
              specifier=_trace(subj, "agent", phases=get("feedback") + recog_contact,
                               events=feedback_ev),
              complement=new_context, role="cause" if inner is not None else "action",
              reading=SensorimotorReading(
                  context=f"attending to the agent and to {noun}: the motor program is initiated",
                  operation=f"{outer_feature}: the motor program " + (" + ".join(programs) or "(no circuit recorded)"),
                  reafferent_feedback="the agent's body moving through space; the hand's contacts",
                  new_context=(f"the agent touching {noun}" if inner is not None
                               else f"the agent {what} {noun}")))


def _attention_phrases(episode: Episode, noun: str, verb: str, get, select, subj: str, obj_i: str,
                       outer: XP) -> tuple:
    """(AgrP, IP): attending to the object, then to the agent, above the outer VP
    (Knott's sequence, thesis §6.2, fig 6.10)."""
    agr_ops = get("attend_object") or get("percept")
    agr = XP("AgrP", Head("Agr", "AGR", phases=agr_ops), specifier=_object_dp(noun, obj_i, get("percept"), episode),
             complement=outer, role="attend to the object",
             reading=SensorimotorReading(
                 context="attending to the agent",
                 operation=f"attend to {noun} (its V1 centroid selected as the target)",
                 reafferent_feedback=f"{noun}: its visual percept",
                 new_context=f"attending to the agent and {noun}: ready to act"))
    form = past_tense(verb)
    ip = XP("IP", Head("I", "PAST", form=form, phases=get("attend_agent"), read_from=select),
            specifier=_dp("the agent", "agent", subj, phases=get("attend_agent"),
                          reading=SensorimotorReading("attention directed to the agent", "identify the agent (self)",
                                                      "a representation of the agent's own body", "the agent represented")),
            complement=agr, role="attend to the agent",
            reading=SensorimotorReading(
                context="the initial state: nothing attended",
                operation="attend to the agent (self); the PAST inflection read from this planned operation (§6.2)",
                reafferent_feedback="the agent: a representation of its own body",
                new_context="attending to the agent"))
    return agr, ip


def _fmt_percept(ep: Episode) -> str:
    c = ep.percept.get("centroid") if isinstance(ep.percept, dict) else None
    try:
        return f"centroid ({float(c[0]):.3f}, {float(c[1]):.3f}) m"
    except (TypeError, IndexError, ValueError):
        return "its visual features"


def _intransitive(ep: Episode, noun: str, events, get, unplaced, ep_window) -> LogicalForm:
    """The causative alternation's intransitive half (§2.3, §6.1.5): 'the lever bent'.

    No agent acted, so there is no CAUSE shell and no agent DP; the object raises from
    Spec VP to Spec IP. No AgrP: an intransitive verb has no object to agree with.
    """
    effect = next((e for e in events if e["kind"] in EFFECTS), None)
    if effect is None:
        raise ParameterError("Episode.events", [e.get("kind") for e in events],
                             f"a squash or bend event on {ep.object_name!r} when the agent did not act "
                             "(only change-of-state verbs alternate, §2.3)")
    eff = effect["kind"]
    state = XP("AP", Head("A", STATE_OF_EFFECT[eff], events=[effect]), role="new state", phases=list(get("reward")),
               reading=SensorimotorReading(f"{noun} {past_tense(eff)}", f"hold the state {STATE_OF_EFFECT[eff]}",
                                           "-", "the episode complete"))
    vp = XP("VP", Head("V", eff.upper(), phases=get("causative"), events=[effect]),
            specifier=_trace("j", "object", phases=get("recognition"), events=[effect]), complement=state,
            role="effect",
            reading=SensorimotorReading(
                context=f"attending to {noun}",
                operation=f"{eff.upper()}: the event, recognised without an agent acting",
                reafferent_feedback=f"{noun} as its configuration changes, recognised (STS, PF)",
                new_context=f"{noun} {STATE_OF_EFFECT[eff].lower()}"))
    attend = get("attend_object") or get("percept")
    ip = XP("IP", Head("I", "PAST", form=past_tense(eff), phases=attend),
            specifier=_object_dp(noun, "j", get("percept"), ep),
            complement=vp, role="attend to the object",
            reading=SensorimotorReading(
                context="the initial state: nothing attended",
                operation=f"attend to {noun}, the subject (no agent is attended)",
                reafferent_feedback=f"{noun}: its visual percept",
                new_context=f"attending to {noun}"))
    return LogicalForm(ip, "intransitive", eff, None, "recognition", eff, True, (vp.head, ip.head),
                       ep_window, unplaced)
