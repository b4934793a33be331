"""A body schema trained on an exact two-link arm: the tests play the world the agent watches."""
import numpy as np

from neurocausal.circuits.body_schema import BodySchema

L1, L2 = 0.30, 0.25          # m, the arm the synthetic views come from
CENTRE, HALF = np.array([0.27, 0.02]), 0.47   # the eye: retinal = (xy - CENTRE) / HALF


def two_link_retina(q, l1: float = L1, l2: float = L2) -> np.ndarray:
    """Where an eye sees the palm of a two-link arm at ``q`` ((m, 2) or (2,)), retinal units."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    xy = np.stack([l1 * np.cos(q[:, 0]) + l2 * np.cos(q.sum(1)), l1 * np.sin(q[:, 0]) + l2 * np.sin(q.sum(1))], 1)
    return (xy - CENTRE) / HALF


def trained_schema(limits, n: int = 6000, seed: int = 0, l1: float = L1, l2: float = L2, params=None) -> BodySchema:
    """A `BodySchema` over ``limits`` that has watched ``n`` uniform postures of the arm."""
    lim = np.asarray(limits, dtype=float)
    rng = np.random.default_rng(seed)
    q = rng.uniform(lim[:, 0], lim[:, 1], (n, 2))
    b = BodySchema(lim, params)
    b.observe(q, two_link_retina(q, l1, l2))
    return b


def give_body(agent):
    """Load a schema of the world's default arm into ``agent`` (as if stage 1 had babbled);
    returns the agent. For tests that build stage-2/3 learners on an untrained agent."""
    agent.brain.body_schema.load_state(trained_schema(agent.brain.joint_limits))
    return agent
