"""The X-bar tree of a logical form (LF): heads, phrases, the LF, its bracketing and its figure.

Thesis chapter 6 (§6.1.1 X-bar schemas, §6.1.3 movement, §6.2 Knott's sensorimotor reading,
fig 6.11; §6.3 VP shells, fig 6.12). An `XP` is ``[XP specifier [X' X complement]]`` with a
`Head` (one sensorimotor operation); each schema carries Knott's `SensorimotorReading` and
the episode phases and events that realise it, from which its circuits and time window are
read. `LogicalForm` is the tree of one episode with what it was built from; `bracketed`
writes it as a labelled bracketing and `render_tree` draws it.

`neurocausal.syntax` builds a `LogicalForm` from an episode (`neurocausal.syntax.logical_form`)
and re-exports every public name of this module.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["SensorimotorReading", "Head", "XP", "LogicalForm", "bracketed", "render_tree"]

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
    and time window, e.g. ``[V CAUSE {F2/F4,F1 t = 0.00 to 1.20 s}]``.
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
# The figure
# --------------------------------------------------------------------------------------
def _fmt_window(w) -> str:
    """An episode-time window for people: ``t = 1.10 s`` (an instant), ``t = -0.30 to -0.20 s``
    (a span; "to", so that negative times read), ``t: ?`` when unknown."""
    if w is None:
        return "t: ?"
    if abs(w[1] - w[0]) < 5e-3:
        return f"t = {w[0]:.2f} s"
    return f"t = {w[0]:.2f} to {w[1]:.2f} s"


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
    ax.set_xlim(-0.8, leaves[0] + 0.3)   # room for the annotations right of the last phrase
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
        # "tight": no node label or annotation is cut at the figure's edge
        return atomic_savefig(fig, path, dpi=120, bbox_inches="tight", pad_inches=0.15)
    finally:
        plt.close(fig)
