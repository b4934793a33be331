"""Speed of the neural kernel (issue 3): one 200 ms planning window of a 400 -> 1600 map.

Keys contributed to ``studies/benchmark.py``'s JSON:

``spiking_window_s``
    median wall seconds of one 200 ms `SpikingMap.run` (retina GridCode 20x20 -> F2/F4
    GridCode 40x40, 640k synapses, Cython target), after compilation. Target <= 0.12 s.
``spiking_window_s_numpy``
    the same with the numpy target.
``rate_window_s``
    median wall seconds of the rate twin `RateMap.run`. Target <= 0.001 s.

The map is a reach-like association (retinal location -> smooth joint-space target) so the
spike counts are those of a trained map. The first Cython run compiles (about a minute on
a cold cache); it is excluded from the timing, as are the first numpy runs.
"""
from __future__ import annotations

import statistics
import sys
import time

import numpy as np


def _map():
    from neurocausal.population import GridCode
    from neurocausal.projection import PopulationMap

    rng = np.random.default_rng(0)
    retina = GridCode((20, 20))
    joints = GridCode((40, 40), low=(-1.2, 0.4), high=(0.8, 2.6))
    X = rng.uniform(-1, 1, (3000, 2))
    Q = np.stack([-0.2 + 0.8 * X[:, 0], 1.5 + 0.8 * X[:, 1] * np.cos(X[:, 0])], axis=1)
    W = joints.encode(Q).T @ retina.encode(X)  # batch Hebbian association
    return PopulationMap(retina, joints, weights=W / W.max(), name="bench_reach")


def _median_time(fn, inputs, warm: int) -> float:
    for a in inputs[:warm]:
        fn(a)
    ts = []
    for a in inputs[warm:]:
        t0 = time.perf_counter()
        fn(a)
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def measure(quick: bool = False) -> dict:
    from neurocausal.backends.rate import RateMap
    from neurocausal.backends.spiking import SpikingMap

    m = _map()
    rng = np.random.default_rng(1)
    n = 5 if quick else 20
    inputs = [m.pre.encode(x) for x in rng.uniform(-0.9, 0.9, (n + 3, 2))]
    out = {}
    for codegen, key in (("cython", "spiking_window_s"), ("numpy", "spiking_window_s_numpy")):
        t0 = time.perf_counter()
        spk = SpikingMap(m, seed=0, codegen=codegen, window=0.2)
        spk.run(inputs[0])  # compiles (cython, cold cache) / creates code objects
        print(f"[bench_core] {codegen}: build + first run {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        out[key] = round(_median_time(spk.run, inputs, warm=2), 4)
    rate = RateMap(m)
    many = inputs * (10 if quick else 50)
    out["rate_window_s"] = round(_median_time(rate.run, many, warm=5), 6)
    out["core_map"] = {"n_pre": m.n_pre, "n_post": m.n_post, "synapses": m.n_pre * m.n_post,
                       "window_s": 0.2, "dt_s": m.spiking.dt, "repeats": n}
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(measure(quick="--quick" in sys.argv), indent=2))
