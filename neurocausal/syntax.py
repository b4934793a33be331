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
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .episode import Episode, Phase
from .errors import ParameterError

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
# The tree
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SensorimotorReading:
    """Knott's sensorimotor reading of one X-bar schema (thesis §6.2, fig 6.11).

    Attributes
    ----------
    context : str
        The XP: the state in which the operation is executed.
    operation : str
        The head X: the sensorimotor operation (as planned).
    reafferent_feedback : str
        The specifier: the sensory consequence of the operation.
    new_context : str
        The complement: the context the operation brings about.
    """

    context: str
    operation: str
    reafferent_feedback: str
    new_context: str


def _window(phases, events) -> tuple | None:
    ts = [t for p in phases for t in (p.t_start, p.t_end)] + [float(e["time"]) for e in events]
    return (min(ts), max(ts)) if ts else None


def _span(windows) -> tuple | None:
    ws = [w for w in windows if w is not None]
    return (min(w[0] for w in ws), max(w[1] for w in ws)) if ws else None


def _unique(seq) -> tuple:
    return tuple(dict.fromkeys(seq))


@dataclass
class Head:
    """The head X of an X-bar schema: one sensorimotor operation (§6.1.1, §6.2).

    Attributes
    ----------
    category : str
        ``"I"``, ``"Agr"``, ``"V"``, ``"A"``, ``"D"`` or ``"N"``.
    feature : str
        Its LF content: ``"PAST"`` (I), ``"AGR"``, ``"CAUSE"``, ``"SQUASH"``, ``"GRASP"``, ...;
        the word itself for D and N.
    form : str or None
        What is pronounced there after head movement (``"squashed"`` at I), None for a
        head that moved up and left a trace of its semantic content (§6.1.3).
    phases, events : list
        The episode's phases and events that realise the operation.
    read_from : list
        The dlPFC plan phases the head is read out from (§6.2). The plan is held tonically,
        so it names a circuit but does not set the window of the operation.
    """

    category: str
    feature: str
    form: str | None = None
    phases: list = field(default_factory=list)
    events: list = field(default_factory=list)
    read_from: list = field(default_factory=list)

    @property
    def circuits(self) -> tuple:
        """Brain areas whose phases realise this head, in time order of first activity, then
        the plan area it is read from."""
        return _unique([p.area for p in sorted(self.phases, key=lambda p: p.t_start)]
                       + [p.area for p in self.read_from])

    @property
    def window(self) -> tuple | None:
        """(t_start, t_end) in episode seconds when this operation ran: its phases and
        events, else the plan it is read from; None if unknown."""
        return _window(self.phases, self.events) or _window(self.read_from, [])


@dataclass
class XP:
    """An X-bar schema, the phrase a head projects (thesis §6.1.1, fig 6.1).

    ``[XP specifier [X' X complement]]``, binary branching (§6.1.5). A DP is an XP with a
    D head and an NP complement; a DP *trace* (``trace=True``) marks the position a DP left
    by DP movement, co-indexed with it by ``index`` (§6.1.3).

    Attributes
    ----------
    category : str
        ``"IP"``, ``"AgrP"``, ``"VP"``, ``"AP"``, ``"DP"``, ``"NP"``.
    head : Head
    specifier, complement : XP or None
    reading : SensorimotorReading or None
        Knott's reading of the schema (fig 6.11); for a DP, of attending to its referent.
    phases, events : list
        Phases and events that realise the phrase as a whole (for a specifier DP: the
        reafferent feedback it stands for).
    index : str or None
        Co-index of a moved DP and its traces (``"i"`` the subject, ``"j"`` the object).
    trace : bool
    role : str
        What the phrase stands for, e.g. ``"agent"``, ``"object"``, ``"new state"``.
    """

    category: str
    head: Head
    specifier: XP | None = None
    complement: XP | None = None
    reading: SensorimotorReading | None = None
    phases: list = field(default_factory=list)
    events: list = field(default_factory=list)
    index: str | None = None
    trace: bool = False
    role: str = ""

    @property
    def label(self) -> str:
        return self.category

    @property
    def children(self) -> list:
        """The specifier and the complement that are present (the head is `head`)."""
        return [c for c in (self.specifier, self.complement) if c is not None]

    @property
    def circuits(self) -> tuple:
        """Areas realising this phrase: its own phases, its head's, then its daughters'."""
        own = _unique(p.area for p in sorted(self.phases, key=lambda p: p.t_start))
        return _unique(own + self.head.circuits + tuple(a for c in self.children for a in c.circuits))

    @property
    def window(self) -> tuple | None:
        """Episode time spanned by the phrase: the context from its operation to the new
        context it brings about (its head, specifier and complement)."""
        return _span([_window(self.phases, self.events), self.head.window] + [c.window for c in self.children])

    @property
    def own_window(self) -> tuple | None:
        return _window(self.phases, self.events)

    @property
    def words(self) -> str:
        """The words of a DP (``"the agent"``), ``"t_i"`` for its trace."""
        if self.trace:
            return f"t_{self.index}" if self.index else "t"
        parts = [self.head.feature] + ([self.complement.head.feature] if self.complement else [])
        return " ".join(parts)

    def walk(self):
        """This phrase and every phrase below it, pre-order (specifier before complement)."""
        yield self
        for c in self.children:
            yield from c.walk()


@dataclass
class LogicalForm:
    """The LF of one episode and what it was built from (thesis §6.3, fig 6.12).

    Attributes
    ----------
    root : XP
        The IP.
    kind : str
        ``"causative"`` (VP shell), ``"transitive"`` (one VP) or ``"intransitive"``
        (the causative alternation without an agent).
    verb : str
        The verb stem spelled out at I after head movement (``"squash"``).
    planned : str or None
        The plan held in dlPFC (None for an observed episode: the observer has no plan).
    plan_source : str
        ``"dlPFC"`` (a select_plan phase) or ``"Episode.plan"``; ``"recognition"`` when
        observed.
    recognised : str or None
        The event on the attended object that confirms the verb (``"squash"``, ``"grasp"``,
        ``"touch"``), None for a miss.
    confirmed : bool
        Whether the planned action is what was recognised (a failed squash: False).
    head_chain : tuple of Head
        The heads the verb passed through by head movement, lowest first (§6.1.3, §6.2).
    unplaced : list of Phase
        Phases `phase_role` does not know, or that come after the episode (learning).
    """

    root: XP
    kind: str
    verb: str
    planned: str | None
    plan_source: str
    recognised: str | None
    confirmed: bool
    head_chain: tuple
    episode_window: tuple | None = None
    unplaced: list = field(default_factory=list)

    @property
    def sentence(self) -> str:
        """The surface form (PF): Spec IP, the inflected verb at I, Spec AgrP (English SVO)."""
        words = [self.root.specifier.words, self.root.head.form]
        agr = self.find("AgrP")
        if agr:
            words.append(agr[0].specifier.words)
        return " ".join(words)

    @property
    def heads(self) -> tuple:
        """The LF features of the V heads, top down (``("CAUSE", "SQUASH")``)."""
        return tuple(p.head.feature for p in self.root.walk() if p.category == "VP")

    def find(self, category: str) -> list:
        """Phrases of a category, top down (``lf.find("VP")[0]`` is the outer VP)."""
        return [p for p in self.root.walk() if p.category == category]

    def bracketed(self, annotate: bool = False) -> str:
        """Labelled bracketing; see `bracketed`."""
        return bracketed(self.root, annotate=annotate)

    def to_dict(self) -> dict:
        """A JSON-able summary: sentence, bracketing and every phrase's reading and circuits."""
        return {"sentence": self.sentence, "kind": self.kind, "verb": self.verb, "planned": self.planned,
                "plan_source": self.plan_source, "recognised": self.recognised, "confirmed": self.confirmed,
                "lf": self.bracketed(),
                "phrases": [{"category": p.category, "head": p.head.feature, "role": p.role,
                             "circuits": list(p.circuits), "window": p.window,
                             "head_circuits": list(p.head.circuits), "head_window": p.head.window,
                             "reading": None if p.reading is None else vars(p.reading)}
                            for p in self.root.walk()],
                "unplaced": [(p.name, p.area) for p in self.unplaced]}


def bracketed(node: XP, annotate: bool = False) -> str:
    """Labelled bracketing of an LF, after movement (thesis fig 6.9).

    ``[IP [DP the agent]_i [I' [I squashed] [AgrP [DP the squashable]_j [Agr' [Agr AGR]
    [VP [DP t_i] [V' [V CAUSE] [VP [DP t_j] [V' [V SQUASH] [AP [A FLAT]]]]]]]]]]``

    The inflected verb is pronounced at I; the lower heads keep the semantic content the
    verb left behind when it raised (§6.1.3). ``annotate=True`` adds each head's circuits
    and time window, e.g. ``[V CAUSE {F2/F4,F1 t=0.00-1.20s}]``.
    """
    if node.category == "DP":
        return f"[DP {node.words}]" + (f"_{node.index}" if node.index and not node.trace else "")
    x = node.category[:-1] if node.category.endswith("P") else node.category
    h = node.head
    head = h.form or h.feature
    if annotate and (h.circuits or h.window):
        head += " {" + " ".join(filter(None, [",".join(h.circuits), h.window and _fmt_window(h.window)])) + "}"
    if node.specifier is None and node.complement is None:
        return f"[{node.category} [{x} {head}]]"   # a bare head: no X' level to show
    bar = f"[{x}' [{x} {head}]" + (f" {bracketed(node.complement, annotate)}" if node.complement else "") + "]"
    spec = f" {bracketed(node.specifier, annotate)}" if node.specifier else ""
    return f"[{node.category}{spec} {bar}]"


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

    if effect is not None:
        recognised = effect["kind"]
        outer_feature = "CAUSE"
    elif plan == "grasp" and grasps:
        recognised, outer_feature = "grasp", "GRASP"
    elif plan == "touch" and (hand_touch or grasps):
        recognised, outer_feature = "touch", "TOUCH"
    elif grasps:                                      # a grasp where a touch or effect was planned
        recognised, outer_feature = "grasp", "GRASP"
    elif hand_touch:
        recognised, outer_feature = "touch", CONTACT_VERB_OF_PLAN[plan]
    else:
        recognised, outer_feature = None, "MISS"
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
    inner = None
    if effect is not None:
        eff = effect["kind"]
        state_ev = [effect]
        state = XP("AP", Head("A", STATE_OF_EFFECT[eff], events=state_ev), role="new state",
                   phases=list(get("reward")),
                   reading=SensorimotorReading(
                       context=f"{noun} {past_tense(eff)}",
                       operation=f"hold the state {STATE_OF_EFFECT[eff]}",
                       reafferent_feedback="-",
                       new_context="the episode complete; its reward (VTA) signalled"))
        inner = XP("VP", Head("V", eff.upper(), phases=get("causative"), events=[effect], read_from=select),
                   specifier=_trace(obj_i, "object", phases=recog_effect, events=[effect]),
                   complement=state, role="effect",
                   reading=SensorimotorReading(
                       context=f"the agent touching {noun} (the outer VP's new context)",
                       operation=f"{eff.upper()}: the causative plan, defined by its effect (§6.3.3)",
                       reafferent_feedback=f"{noun} as its configuration changes, recognised (STS, PF)",
                       new_context=f"{noun} {STATE_OF_EFFECT[eff].lower()}"))

    # The outer VP: the stage 1-2 motor program, ending with the hand on the object (§6.3.2).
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
    outer = XP("VP", Head("V", outer_feature, phases=get("action"), read_from=select,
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
    chain_v = ([inner.head] if inner is not None else []) + [outer.head]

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
    kind = "causative" if inner is not None else "transitive"
    return LogicalForm(ip, kind, verb, plan, source, recognised, confirmed,
                       tuple(chain_v) + (agr.head, ip.head), ep_window, unplaced)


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


# --------------------------------------------------------------------------------------
# The figure
# --------------------------------------------------------------------------------------
def _fmt_window(w) -> str:
    return "t: ?" if w is None else (f"t={w[0]:.2f}s" if abs(w[1] - w[0]) < 5e-3 else f"t={w[0]:.2f}-{w[1]:.2f}s")


def _layout(node: XP):
    """(label, annotation, children) display nodes with X-bar levels: XP > Spec, X' > X, Comp."""
    if node.category == "DP":
        txt = f"DP{'_' + node.index if node.index and not node.trace else ''}"
        return (txt, node.words, _annot(node.circuits, node.window if (node.phases or node.events) else None), [])
    x = node.category[:-1] if node.category.endswith("P") else node.category
    h = node.head
    head = (x, h.form or h.feature, _annot(h.circuits, h.window), [])
    own = ",".join(_unique(p.area for p in node.phases))
    annot = (own + "\n" if own else "") + _fmt_window(node.window)
    if node.specifier is None and node.complement is None:
        return (node.category, node.role, annot, [head])
    bar = (f"{x}'", "", "", [head] + ([_layout(node.complement)] if node.complement else []))
    kids = ([_layout(node.specifier)] if node.specifier else []) + [bar]
    return (node.category, node.role, annot, kids)


def _annot(circuits, window) -> str:
    c = ",".join(circuits)
    if not c and window is None:
        return ""
    return (c + "\n" if c else "") + _fmt_window(window)


def render_tree(lf: LogicalForm, path, *, title: str | None = None, readings: bool = True):
    """Draw the LF as a tree (thesis fig 6.12), heads annotated with circuits and windows.

    Under each head: the areas whose phases realise it and when (episode seconds); under
    each XP: its role and the window it spans. With ``readings``, Knott's reading of each
    schema (fig 6.11) is listed below the tree. Written atomically with
    `neurocausal.io.atomic_savefig`.

    Returns
    -------
    pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .io import atomic_savefig

    tree = _layout(lf.root)
    pos, leaves = {}, [0]

    def place(n, depth, key):
        kids = n[3]
        if not kids:
            x = leaves[0]
            leaves[0] += 1
        else:
            xs = [place(k, depth + 1, key + (i,)) for i, k in enumerate(kids)]
            x = sum(xs) / len(xs)
        pos[key] = (x, -depth, n)
        return x

    place(tree, 0, ())
    depth = -min(p[1] for p in pos.values())
    phrases = [p for p in lf.root.walk() if p.category != "DP" and p.reading is not None]
    h_tree = 0.95 * (depth + 1.5)                        # inches
    h_read = 0.12 * 3 * len(phrases) + 0.2 if readings else 0.0
    total = h_tree + h_read + 0.4
    fig = plt.figure(figsize=(max(8.0, 1.4 * leaves[0]), total))
    ax = fig.add_axes([0.02, h_read / total, 0.96, h_tree / total])
    for key, (x, y, n) in pos.items():
        if key:
            px, py, _ = pos[key[:-1]]
            ax.plot([px, x], [py - 0.12, y + 0.12], color="#888888", lw=0.8, zorder=1)
    for key, (x, y, n) in pos.items():
        label, word, annot, kids = n
        is_head = not kids and not label.startswith("DP")
        colour = "#fbe3c0" if is_head else ("#d9e8f5" if label.startswith("DP") else "#ffffff")
        ax.text(x, y, label + (f"\n{word}" if word else ""), ha="center", va="center", fontsize=8,
                bbox=dict(boxstyle="round,pad=0.25", fc=colour, ec="#555555", lw=0.6), zorder=2)
        if annot and (not kids or label.endswith("P")):
            dx = 0.0 if not kids else 0.35   # beside a phrase, off its branches
            ax.text(x + dx, y - (0.3 if kids else 0.32), annot, ha="left" if kids else "center", va="top",
                    fontsize=6, color="#7a2a2a", zorder=2)
    ax.set_xlim(-0.8, leaves[0] - 0.2)
    ax.set_ylim(-depth - 1.0, 0.6)
    ax.axis("off")
    ax.set_title(title or f"LF: \u201c{lf.sentence}\u201d  ({lf.kind}; planned: {lf.planned}, "
                 f"recognised: {lf.recognised})", fontsize=10)
    if readings:
        lines = []
        for p in phrases:
            r = p.reading
            lines.append(f"{p.category} [{p.head.feature}]  context: {r.context}")
            lines.append(f"    operation: {r.operation}")
            lines.append(f"    reafferent feedback: {r.reafferent_feedback}   new context: {r.new_context}")
        fig.text(0.02, 0.01, "\n".join(lines), fontsize=6.5, va="bottom", ha="left", family="monospace")
    try:
        return atomic_savefig(fig, path, dpi=120)
    finally:
        plt.close(fig)
