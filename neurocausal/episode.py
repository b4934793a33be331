"""The record of one attempt: what each area did when, the goal, the trajectory, the outcome.

Later stages read it: the syntax module builds the LF tree of an episode from its phases
(thesis ch. 6), and the probes align spike trains to its phases (thesis §7.4).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class Phase:
    """One interval in which an area did one thing.

    Parameters
    ----------
    name : str
        What happened, e.g. ``"perceive"``, ``"plan_reach"``, ``"move"``, ``"touch"``, ``"learn"``.
    area : str
        The brain area (or world part) responsible, e.g. ``"V1"``, ``"F2/F4"``, ``"F1"``, ``"VTA"``.
    t_start, t_end : float
        Episode time in seconds (the world's clock; planning windows take network time
        before movement onset and are laid out before ``t = 0`` of the movement).
    detail : dict
        Small JSON-able facts (the decoded goal, the dopamine value, ...).
    """

    name: str
    area: str
    t_start: float
    t_end: float
    detail: dict = field(default_factory=dict)


@dataclass
class Episode:
    """One attempt of the sensorimotor loop (thesis §4.1.1: present, perceive, act, learn, reset).

    Attributes hold plain numbers and arrays so that an episode saves to JSON or ``.npz``.
    ``outcome`` is the name of the world's graded outcome (``"NONE"``, ``"TOUCH"``,
    ``"UNSTABLE_GRASP"``, ``"STABLE_GRASP"``) or of the effect caused (``"SQUASH"``, ``"BEND"``).
    """

    stage: str
    attempt: int
    object_name: str
    object_kind: str
    placement: tuple
    plan: str = "touch"
    percept: dict = field(default_factory=dict)
    goal: np.ndarray | None = None            # goal motor state proposed by the reach map (rad)
    exploration: np.ndarray | None = None     # exploratory noise added to it (rad)
    executed_goal: np.ndarray | None = None   # what F1 sent to the spinal PID
    perturbations: list = field(default_factory=list)
    timeline: list = field(default_factory=list)
    trajectory: dict = field(default_factory=dict)   # "t", "q", "hand": arrays per control step
    events: list = field(default_factory=list)       # the world's events, as dicts
    outcome: str = "NONE"
    success: bool = False
    reward: float = 0.0
    dopamine: float = 0.0
    expectation: float = 0.0
    q_final: np.ndarray | None = None
    miss_distance: float = float("nan")      # metres from the hand to the target, when missed
    learned: bool = False
    backend: str = ""

    def add_phase(self, name: str, area: str, t_start: float, t_end: float, **detail) -> Phase:
        """Record a phase of the episode on its timeline.

        Parameters
        ----------
        name : str
            What happened ("perceive", "plan_reach", "move", "touch", "dopamine", "learn").
        area : str
            The area (or "world", "hand") that did it: what `neurocausal.syntax` and the
            probes align to.
        t_start, t_end : float
            s, relative to movement onset (planning is negative).
        **detail
            JSON-able details (a goal, the dopamine, ...).

        Returns
        -------
        Phase
        """
        p = Phase(name, area, float(t_start), float(t_end), dict(detail))
        self.timeline.append(p)
        return p

    def phases(self, area: str | None = None, name: str | None = None) -> list:
        """Phases filtered by area and/or name, in time order.

        Parameters
        ----------
        area, name : str, optional
            Keep only the phases of this area / with this name.

        Returns
        -------
        list of Phase
        """
        return [p for p in self.timeline if (area is None or p.area == area) and (name is None or p.name == name)]

    def to_dict(self, trajectory: bool = True) -> dict:
        """A JSON-able dict (arrays as lists); ``trajectory=False`` drops the bulky arrays."""
        d = asdict(self)
        if not trajectory:
            d.pop("trajectory")
        return _jsonable(d)


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return o
