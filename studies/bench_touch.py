"""Benchmark of one whole reach-to-touch attempt (issue 4): perception, the planning window
of the reach map, the movement (physics included) and the learning that follows.

Keys: ``trial_spiking_s`` (cython target, after compilation) and ``trial_rate_s`` — median
wall seconds per attempt of an agent trained on 60 touches, over the same placements.
"""
from __future__ import annotations

import time

import numpy as np


def _trained_agent(world, seed: int = 0, touches: int = 60):
    from neurocausal.agent import Agent

    agent = Agent(world.geometry.limits, seed=seed, backend="rate")
    k = 0
    while agent.touch_events < touches and agent.attempts < 2000:
        world.reset(seed=1000 + k)
        k += 1
        agent.attempt_touch(world, "tube")
    return agent


def _time_attempts(agent, world, n: int) -> float:
    times = []
    for i in range(n):
        world.reset(seed=50_000 + i)
        t0 = time.perf_counter()
        agent.attempt_touch(world, "tube")
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def measure(quick: bool = False) -> dict:
    from neurocausal.worlds import World

    world = World(objects=("tube",))
    agent = _trained_agent(world, touches=20 if quick else 60)
    n = 5 if quick else 30
    out = {"trial_rate_s": _time_attempts(agent, world, n)}
    agent.brain.set_backend("spiking", codegen="cython")
    world.reset(seed=1)
    agent.attempt_touch(world, "tube", learn=False)   # compile / load the cache outside the timing
    out["trial_spiking_s"] = _time_attempts(agent, world, n)
    return out
