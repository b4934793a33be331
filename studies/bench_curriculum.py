"""The whole curriculum of one seed learned in spikes, timed (issue 19, target: 20 minutes).

Runs what ``neurocausal train --backend spiking`` runs for each stage, in one process, on 2
cores' worth of one (BLAS on one thread, as the studies' workers):

1. stage 1: a fresh R-STDP agent (`make_touch_agent(..., "spiking", learning_rule="r-stdp")`)
   babbles until 200 touch events (`train_touch`; thesis §4.2.4), V1 -> F2/F4 learning in its
   brian2 network;
2. stage 2: a `GraspLearner` whose F5 learns by R-STDP in its stages' plastic networks, 600
   grasp attempts (`train_grasp`, the random regime; the causative study's stage-2 count);
3. stage 3: a `CausativeLearner` learning in spikes (`CausativeLearner.learn_in_spikes`), 900
   attempts in the restricted area (`train_causative_stage`; the causative study's count,
   thesis §5.1.6).

Keys contributed to ``studies/benchmark.py``'s JSON:

``curriculum_spiking_s``
    wall seconds of the three stages together (compiling included: it is part of what a
    user waits for; ``curriculum_spiking_cached_modules``: how many compiled modules brian2's
    Cython cache held at the start, 0 for a cold cache).
``curriculum_spiking_stage_s``
    the seconds of each stage; ``curriculum_spiking_counts``: what each stage achieved
    (touch events and attempts, stable grasps, afforded effects), so that a fast run that
    learned nothing is seen as such.

Opt-in (about an hour): ``python studies/benchmark.py --only curriculum``; a plain
``benchmark.py`` skips it (`OPT_IN`). ``--quick`` runs 10 touches, 20 and 20 attempts.
"""
from __future__ import annotations

import sys
import time

OPT_IN = True
TOUCHES, GRASP_ATTEMPTS, CAUSATIVE_ATTEMPTS = 200, 600, 900
SEED = 0   # a development seed


def _stamp(out: dict, stage: str, t0: float) -> None:
    out.setdefault("curriculum_spiking_stage_s", {})[stage] = round(time.perf_counter() - t0, 1)
    print(f"[curriculum] {stage}: {out['curriculum_spiking_stage_s'][stage]} s", file=sys.stderr, flush=True)


def _cached_modules() -> int:
    """Compiled modules in brian2's Cython cache (`neurocausal.sweep.brian2_cache_dir`)."""
    from neurocausal.sweep import brian2_cache_dir

    return len(list(brian2_cache_dir().glob("*.so")))


def measure(quick: bool = False) -> dict:
    from neurocausal.causative import CausativeLearner
    from neurocausal.circuits.f5 import PerturbationMapParams
    from neurocausal.circuits.f5_causative import CausativeMapParams
    from neurocausal.grasp import GraspLearner
    from neurocausal.sweep import one_blas_thread
    from neurocausal.training import OBJECT_KINDS, make_touch_agent, train_causative_stage, train_grasp, train_touch

    touches, grasps, causes = (10, 20, 20) if quick else (TOUCHES, GRASP_ATTEMPTS, CAUSATIVE_ATTEMPTS)
    out: dict = {"curriculum_spiking_cached_modules": _cached_modules()}
    with one_blas_thread():
        t_all = t0 = time.perf_counter()
        agent = make_touch_agent(SEED, "spiking", "cython", learning_rule="r-stdp")
        touch = train_touch(agent, touch_events=touches, progress=True)
        _stamp(out, "touch", t0)

        t0 = time.perf_counter()
        gl = GraspLearner(agent, f5_params=PerturbationMapParams(learning_rule="r-stdp"))
        assert gl.brain.realisation["F5.0"].plasticity is not None, "stage 2 must learn in spikes"
        train_grasp(gl, attempts=grasps, progress=True)
        _stamp(out, "grasp", t0)

        t0 = time.perf_counter()
        cl = CausativeLearner(gl, OBJECT_KINDS, map_params=CausativeMapParams(learning_rule="r-stdp"))
        assert cl.learn_in_spikes("cython"), "stage 3 must learn in spikes"
        cause = train_causative_stage(cl, attempts=causes, region="restricted", progress=True)
        _stamp(out, "causative", t0)
        out["curriculum_spiking_s"] = round(time.perf_counter() - t_all, 1)
    out["curriculum_spiking_counts"] = {
        "seed": SEED, "touch_events": agent.touch_events, "touch_attempts": int(touch["attempts"]),
        "grasp_attempts": gl.attempts, "stable_grasps": gl.stable_grasps,
        "causative_attempts": cl.attempts, "causative_region": "restricted", "afforded": int(cause["afforded"])}
    out["curriculum_spiking_bench"] = {"codegen": "cython", "blas_threads": 1, "learning_rule": "r-stdp",
                                       "quick": quick}
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(measure(quick="--quick" in sys.argv), indent=2))
