"""One trial of the sensorimotor loop (thesis §4.1.1): present, perceive, plan, move, outcome,
reward, learn — written once for every stage.

A learner (`neurocausal.agent.Agent` for reach-to-touch, `neurocausal.grasp.GraspLearner`,
`neurocausal.causative.CausativeLearner`) supplies only what differs:

- ``plan(senses, ep, *, explore, learn, **options) -> Plan``: perceive through the senses and
  plan; the plan names a movement program (`neurocausal.movement`) or none (nothing to do);
- ``assess(ep, plan, result, senses)``: what the outcome is worth (the reward), and success;
- ``learn(ep, plan, result, senses)``: the dopamine and the plastic updates;
- ``finish(ep, plan)``: anything added to every episode, learned from or not.

The trial owns the rest: the episode, the movement, the `PhysicsError` policy (an attempt
whose physics blew up is recorded as ``PHYSICS_ERROR``, counted by a training learner, and
nothing is learned from it) and the graded outcome of the hand. Test trials (``learn=False``)
change no counter and no weight.
Learners see the world only through `neurocausal.senses.Senses`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .episode import Episode
from .errors import PhysicsError
from .senses import Senses

# The hand's graded outcome (thesis §4.3.4), indexed by the world's outcome level.
OUTCOMES = ("NONE", "TOUCH", "UNSTABLE_GRASP", "STABLE_GRASP")
LEVEL = {name: k for k, name in enumerate(OUTCOMES)}
# The progression of intrinsic rewards (thesis §4.1.2, §5.1.4): touch < unstable grasp <
# stable grasp; an effect caused on the object rewards by its recognised strength (up to 1).
GRASP_REWARD = {0: 0.0, 1: 0.25, 2: 0.5, 3: 1.0}
# What a touch *plan* is worth to AIP in stage 3 (less than any grasp).
TOUCH_PLAN_REWARD = 0.125


@dataclass
class Plan:
    """What a learner decided to do in one attempt.

    movement : a movement program of `neurocausal.movement` (``run(world, external)``), or
        None when there is nothing to execute (a silent map)
    memo : what the learner keeps for assessing and learning (its own keys)
    learning : whether the attempt is a training attempt (the trial sets it): only training
        attempts advance a learner's counters (attempts, grasps, physics errors)
    """

    movement: object
    memo: dict = field(default_factory=dict)
    learning: bool = True


def run_trial(world, learner, target: str, *, learn: bool = True, explore: bool = True, stage: str | None = None,
              external=None, **options) -> Episode:
    """One attempt of ``learner`` on ``target`` in a freshly reset ``world``.

    Parameters
    ----------
    world : World
        Reset by the caller (its seed fixes the placement).
    learner : Agent, GraspLearner or CausativeLearner
    target : str
        The attended object's name.
    learn, explore : bool
        Test trials: both False (no exploration noise, no plasticity).
    stage : str, optional
        The episode's label (default the learner's ``stage``).
    external : callable, optional
        ``external(world, step)`` after every control step of a movement that supports it:
        the environment's own causes (a distractor's poke).
    **options
        Passed to the learner's ``plan`` (e.g. a forced plan, a fixed perturbation).

    Returns
    -------
    Episode
    """
    senses = Senses(world)
    # the experimenter's record of what was presented where (the episode's labels); learners
    # only ever get `senses`
    obj = world.objects[target]
    ep = Episode(stage or learner.stage, learner.attempts, target, obj.kind, tuple(world.placements[target]),
                 plan=learner.stage, backend=learner.brain.backend)
    plan = learner.plan(senses, ep, explore=explore, learn=learn, **options)
    plan.learning = learn
    result = None
    if plan.movement is not None:
        try:
            result = plan.movement.run(world, external)
        except PhysicsError as err:
            learner.physics_errors += learn
            ep.outcome, ep.success = "PHYSICS_ERROR", False
            ep.add_phase("physics_error", "world", world.time, world.time, message=str(err))
            learner.finish(ep, plan)
            return ep
        ep.add_phase("move", "F1", 0.0, result.t_end, **result.phase)
        ep.trajectory = result.trajectory
        ep.events = result.events
        ep.q_final = senses.joint_angles()
        ep.outcome = OUTCOMES[result.level]
        learner.assess(ep, plan, result, senses)
    if learn:
        learner.learn(ep, plan, result, senses)
    learner.finish(ep, plan)
    return ep
