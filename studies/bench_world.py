"""World benchmark (issue 2): physics speed of the arm scene and the cost of a reset.

``physics_realtime_factor``: a 2 s trial of the arm scene with all three objects (a tube,
a squashable and a lever) while the PID tracks a goal that changes twice: simulated seconds
per wall second, median of repeats, one core. ``reset_s``: median wall seconds of
`World.reset` (which rebuilds the pymunk Space). ``step_s``: the same trials' wall seconds per
control step (PID sub-steps, contact sensing, event detectors). ``hand_distance_s``: one
`World.hand_distance` call (the reach error of thesis table 4.1).
"""
from __future__ import annotations

import statistics
import time


def measure(quick: bool = False) -> dict:
    from neurocausal.worlds import World, inverse

    world = World(objects=("tube", "squashable", "lever"))
    goals = [inverse((0.40, 0.05), "down"), inverse((0.30, 0.25), "down"), inverse((0.42, -0.15), "down")]
    repeats = 3 if quick else 15
    factors, resets = [], []
    for r in range(repeats):
        t0 = time.perf_counter()
        world.reset(seed=r)
        resets.append(time.perf_counter() - t0)
        n = int(round(2.0 / world.config.control_dt))
        t0 = time.perf_counter()
        for i in range(n):
            if i % (n // 3) == 0:
                world.set_goal(goals[(i * 3) // n])
            world.step()
        factors.append(world.time / (time.perf_counter() - t0))
    for r in range(200 if not quick else 20):
        t0 = time.perf_counter()
        world.reset(seed=r)
        resets.append(time.perf_counter() - t0)
    world.reset(seed=0)
    world.set_goal(goals[1])
    world.run(0.5)  # the hand in the workspace, touching nothing: the full computation
    dists = []
    for _ in range(20 if quick else 200):
        for name in world.names:
            t0 = time.perf_counter()
            world.hand_distance(name)
            dists.append(time.perf_counter() - t0)
    rtf = statistics.median(factors)
    return {"physics_realtime_factor": round(rtf, 1),
            "reset_s": float(f"{statistics.median(resets):.3g}"),
            "step_s": float(f"{world.config.control_dt / rtf:.3g}"),
            "hand_distance_s": float(f"{statistics.median(dists):.3g}")}


if __name__ == "__main__":
    print(measure())
