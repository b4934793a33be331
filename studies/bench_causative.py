"""Speed of stage 3 (issue 6): F5's causative-map windows, a spiking test trial, a rate attempt.

Keys contributed to ``studies/benchmark.py``'s JSON:

``spiking_window_s_f5_conj``
    median wall seconds of one 200 ms `SpikingMap.run` of a conjunctive causative-map stage
    (goal context 32 x 32 x parent component 8 = 8192 inputs -> 40 neurons, 328k synapses,
    Cython). A population code drives about 130 of the 8192 inputs.
``spiking_window_s_f5_first``
    the same for the first stage (1024 -> 40).
``causative_test_trial_spiking_s``
    median wall seconds of one table-5.1 test trial (`evaluate_causative`, spiking: F2/F4,
    the two F5 perturbation stages, the causative-map stages, STS -> PF -> F5m, the
    movement), on a small trained learner (stage 1 60 touches, stage 2 60 attempts, stage 3
    150 attempts, rate); the study runs 180 of them per seed.
``causative_attempt_rate_s``
    median wall seconds of one stage-3 training attempt on the rate twin (the study runs
    7100 per seed).

Run with BLAS on one thread (`neurocausal.sweep.one_blas_thread`), as the studies' workers.
"""
from __future__ import annotations

import statistics
import sys
import time

import numpy as np


def _window(stage: int, n: int) -> float:
    from neurocausal.backends.spiking import SpikingMap
    from neurocausal.circuits.premotor import CausativeMap

    cm = CausativeMap([[-1.5, 1.5], [0.0, 2.5]])
    m = cm.maps["squash"][stage]
    rng = np.random.default_rng(0)
    ctx = [(float(s), float(e)) for s, e in zip(rng.uniform(-1, 1, n + 2), rng.uniform(0.5, 2.0, n + 2))]
    inputs = [cm.stage_input[stage].encode(c if stage == 0 else [c, 0.3]) for c in ctx]
    # an outstar-like association, so the output counts are a trained stage's
    m.weights[...] = 0.02 * rng.random(m.weights.shape) + np.outer(cm.component_code.encode(0.3), inputs[0])
    spk = SpikingMap(m, seed=1, codegen="cython")
    ts = []
    for k, a in enumerate(inputs):
        t0 = time.perf_counter()
        spk.run(a)
        if k >= 2:     # the first runs compile / create code objects
            ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def _learner(quick: bool):
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
    import causative_actions as ca

    from neurocausal.causative import CausativeLearner, CausativeParams, train_causative
    from neurocausal.seeding import SeedTree
    from neurocausal.training import make_touch_agent, train_touch

    stage1 = make_touch_agent(0, "rate")
    train_touch(stage1, touch_events=30 if quick else 60)
    gl = ca._stage2(stage1, 0, "restricted", 30 if quick else 60)
    learner = CausativeLearner(gl, ca.KINDS, CausativeParams())
    worlds = ca._worlds()
    seeds = SeedTree(0).child("bench")
    train_causative(learner, worlds, seeds.child("warm"), 60 if quick else 150, "restricted")
    return ca, learner, worlds, seeds


def measure(quick: bool = False) -> dict:
    from neurocausal.causative import evaluate_causative, train_causative
    from neurocausal.sweep import one_blas_thread

    out = {}
    with one_blas_thread():
        n = 4 if quick else 12
        out["spiking_window_s_f5_conj"] = round(_window(1, n), 4)
        out["spiking_window_s_f5_first"] = round(_window(0, n), 4)
        ca, learner, worlds, seeds = _learner(quick)
        t = []
        for k in range(20 if quick else 100):
            t0 = time.perf_counter()
            train_causative(learner, worlds, seeds.child(f"a{k}"), 1, "restricted")
            t.append(time.perf_counter() - t0)
        out["causative_attempt_rate_s"] = round(statistics.median(t), 4)
        rng = np.random.default_rng(5)
        per = 2 if quick else 6
        tests = {k: [worlds[k].sample_placement(rng, "restricted", k) for _ in range(per + 1)] for k in ca.KINDS}
        learner.set_backend("spiking", "cython")
        evaluate_causative(learner, worlds, {k: v[:1] for k, v in tests.items()}, 10_000)   # compiles, warms
        t = []
        for i in range(1, per + 1):
            for k in ca.KINDS:
                t0 = time.perf_counter()
                evaluate_causative(learner, worlds, {k: [tests[k][i]]}, 10_000 + 10 * i)
                t.append(time.perf_counter() - t0)
        out["causative_test_trial_spiking_s"] = round(statistics.median(t), 4)
    out["causative_bench"] = {"window_repeats": n, "test_trials": len(t), "codegen": "cython", "blas_threads": 1}
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(measure(quick="--quick" in sys.argv), indent=2))
