"""What the agent may know of the world: its senses (thesis §4.1.1, §4.2.2-4.2.3, §5.1.2).

A learner never holds the world. The trial (`neurocausal.trial.run_trial`) hands it a
`Senses` view, which carries what the thesis lets an agent know:

- the retina: the visual routine's percept of an object (retinal centroid, area,
  elongation, orientation), V1's and cIPS's input, and where it sees the palm (the body
  schema's teacher);
- proprioception: joint angles and velocities, and the goal motor state F1 last sent to
  the spinal PID (the agent's own command);
- the hand's contact sensors: the touch score, which parts touch what, the touch and
  grasp reports of the hand (onset time, part, the posture at that instant);
- the lift outcome: whether the object moved with the hand (the graded outcome of the
  hand, `lift_outcome`);
- the world's event reports, the input of STS (the thesis's own oracle for event
  recognition, §5.1.5): each with how complete the effect was and where the camera saw it.

Nothing else: no member gives world truth (object positions or sizes, the hand's true
position, link lengths). A shortcut that ever becomes unavoidable goes through a member
named ``oracle_*`` and is listed in the README; there is none.
"""
from __future__ import annotations

import numpy as np

HAND_PARTS = ("palm", "inner_finger", "finger")


class Senses:
    """A read-only view of a world through the agent's senses.

    Parameters
    ----------
    world : World
        The world of the trial (`neurocausal.loop.World` protocol, plus ``contacts``,
        ``outcome`` and the event list). Only this class and the movement programs of
        `neurocausal.movement` read it.
    """

    __slots__ = ("_world",)

    def __init__(self, world):
        self._world = world

    # -- clock ----------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """s, the world's clock (the agent's own sense of elapsed time)."""
        return self._world.time

    @property
    def control_dt(self) -> float:
        """s, one control step (one brain step; physics sub-steps inside)."""
        return getattr(getattr(self._world, "config", None), "control_dt", 0.02)

    # -- retina ---------------------------------------------------------------------------
    def percept(self, name: str):
        """The visual routine's percept of the attended object ``name`` (thesis §4.2.2):
        ``centroid`` in retinal coordinates in [-1, 1] (NaN out of view), ``area``,
        ``elongation``, ``orientation``."""
        return self._world.percept(name)

    def hand_percept(self) -> np.ndarray:
        """Where the eye sees the palm, retinal coordinates in [-1, 1] (NaN out of view): what
        the body schema learns from (`neurocausal.circuits.body_schema`)."""
        return np.asarray(self._world.hand_percept(), dtype=float)

    # -- proprioception -------------------------------------------------------------------
    def joint_angles(self) -> np.ndarray:
        """(shoulder, elbow) angles, rad."""
        return self._world.joint_angles()

    def joint_velocities(self) -> np.ndarray:
        """(shoulder, elbow) angular velocities, rad/s."""
        return self._world.joint_velocities()

    def motor_goal(self) -> np.ndarray:
        """The goal motor state the spinal PID is driving toward (rad): F1's own command,
        as the PID clipped it to the joint limits."""
        return self._world.goal

    # -- contact sensors ------------------------------------------------------------------
    def touch_score(self, name: str | None = None) -> float:
        """How much of the hand's inner surface touches ``name`` now, in [0, 1] (§4.2.3)."""
        return float(self._world.touch_score(name))

    def contacts(self) -> dict:
        """{(object, part): value} of the hand's and arm's contacts at the last control step."""
        return self._world.contacts() if hasattr(self._world, "contacts") else {}

    def hand_on(self, name: str) -> bool:
        """The palm or a finger's inner face is in contact with ``name`` now."""
        return any(obj == name and part in HAND_PARTS for obj, part in self.contacts())

    def hand_reports(self, since: int = 0) -> list:
        """The hand's own reports from the ``since``-th event on: touches (onset at physics
        sub-step resolution, the part that touched) and the palmar reflex's grasps (with the
        posture at that instant, proprioception). Events of other kinds are left out."""
        return [e for e in self._world.events[since:] if e.kind in ("touch", "grasp")]

    def grasped(self):
        """Name of the object the closed fingers hold, or None (the reflex's own state)."""
        return self._world.grasped_object()

    # -- the lift outcome -----------------------------------------------------------------
    def lift_outcome(self, name: str) -> int:
        """The hand's graded outcome on ``name`` so far: 0 nothing, 1 a touch, 2 an unstable
        grasp, 3 a stable grasp (the object moved with the hand in the lift, §4.3.4)."""
        return int(self._world.outcome(name))

    # -- STS input ------------------------------------------------------------------------
    def event_reports(self) -> list:
        """Every event report of the world so far: the input of STS (the event-recognition
        oracle the thesis grants, §5.1.5). Learners read effects only through the
        recognition pathway that observes these (a causative movement ends on its report,
        `neurocausal.causative.CausativeLearner._effect_watch`)."""
        return self._world.events

    def n_events(self) -> int:
        """How many event reports there are so far (a bookmark for `hand_reports`, and what
        tells a watcher that new reports came)."""
        return len(self._world.events)
