"""Speed and size of learning in spikes (issue 19, targets): stage 1 with reward-modulated STDP
in the brian2 network (``make_touch_agent(..., learning_rule="r-stdp")``, thesis §4.2.3 with
Izhikevich 2007's rule).

Keys contributed to ``studies/benchmark.py``'s JSON:

``trial_spiking_learning_s``
    median wall seconds of one stage-1 *learning* attempt (``attempt_touch(learn=True)``:
    perception, the F2/F4 planning window, the movement (physics), the plastic synapses'
    integration over the movement (`SpikingMap.elapse`) and, after a touch, the reward window
    and the 2 s after it), Cython, after warm-up, on an agent first trained on the rate twin
    of the same rule (its mean field) so that the map plans and touches; ``..._n`` trials.
    ``trial_spiking_learning_rewarded_s``: the median over the attempts that ran a reward
    window (the dearest ones), ``..._n`` of them.
``neurons_total``, ``synapses_total``, ``neurons_per_map``, ``synapses_per_map``
    of the spiking realisation, counted on the brian2 objects (`SpikingMap.sizes`): the
    stage-1 r-stdp F2/F4 map (V1 input, LIF output, inhibitory pool, proprioceptive
    population, VTA) and the other spiking maps of the model: F5's perturbation stages
    F5.0 and F5.1 (stage 2) and the causative map's stages (stage 3; one brian2 network per
    stage structure is shared by the stages, each stage counted as the population it models)
    and dlPFC. ``dopamine_contacts_total``: VTA -> plastic synapse connections (onto
    synapses, not neurons: not in ``synapses_total``).
``elapse_f2f4_s``
    median wall seconds of one `SpikingMap.elapse` of the r-stdp F2/F4 (every synapse's
    traces integrated over a silence; a learning attempt makes one, two with a touch).
``touch_spiking_learning_s``
    wall seconds of stage-1 training in spikes from a fresh r-stdp agent until 200 touch
    events (quick: 10), Cython (``touch_spiking_learning_touches``, ``..._attempts``).
``grasp_spiking_learning_attempt_s``, ``causative_spiking_learning_attempt_s``
    median wall seconds of one stage-2 learning attempt (F5 learning by R-STDP in its two
    stages' networks, `PerturbationMapParams.learning_rule`) and one stage-3 learning attempt
    (the causative map's stages each in a plastic network, `CausativeMapParams.learning_rule`;
    F2/F4 and F5 as shared networks, the recognition pathway in spikes), after warm-up
    (``..._n`` attempts), on the stage-1 agent of ``trial_spiking_learning_s``.
``curriculum_spiking_s_estimate``
    the whole spiking-trained curriculum projected from its parts: ``touch_spiking_learning_s``
    + 600 stage-2 attempts + 900 stage-3 attempts (the causative study's restricted-area
    counts) at the medians above. The curriculum run whole is the opt-in group
    ``studies/bench_curriculum.py`` (``--only curriculum``, ``curriculum_spiking_s``).

Run with BLAS on one thread (`neurocausal.sweep.one_blas_thread`), as the studies' workers.
"""
from __future__ import annotations

import statistics
import sys
import time

CURRICULUM_NOTE = ("curriculum_spiking_s_estimate = touch_spiking_learning_s + 600 x "
                   "grasp_spiking_learning_attempt_s + 900 x causative_spiking_learning_attempt_s (the causative "
                   "study's stage-2 and stage-3 attempts in the restricted area); run whole: "
                   "benchmark.py --only curriculum")
GRASP_ATTEMPTS, CAUSATIVE_ATTEMPTS = 600, 900


def _rate_trained(touches: int, seed: int = 0):
    """A stage-1 r-stdp agent trained on the rate twin (the rule's mean field) to ``touches``."""
    from neurocausal.training import make_touch_agent, train_touch

    agent = make_touch_agent(seed, "rate", "cython", learning_rule="r-stdp")
    train_touch(agent, touch_events=touches)
    return agent


def _time_learning_trials(agent, n: int, warm: int = 2) -> dict:
    from neurocausal.seeding import SeedTree
    from neurocausal.training import touch_world

    world = touch_world()
    seeds = SeedTree(0).child("bench_spiking_learning")
    times, rewarded = [], []
    for k in range(warm + n):
        world.reset(seed=int(seeds.int_seed(str(k))))
        t0 = time.perf_counter()
        ep = agent.attempt_touch(world, "tube", learn=True, explore=True)
        dt = time.perf_counter() - t0
        if k < warm:            # the first runs load the compiled code, create code objects
            continue
        times.append(dt)
        if ep.learned:
            rewarded.append(dt)
    return {"trial_spiking_learning_s": round(statistics.median(times), 4), "trial_spiking_learning_n": len(times),
            "trial_spiking_learning_rewarded_s": round(statistics.median(rewarded), 4) if rewarded else None,
            "trial_spiking_learning_rewarded_n": len(rewarded)}


def spiking_sizes(brain, causative=None) -> dict:
    """Neurons and synapses per spiking map of ``brain`` (and of a `CausativeMap`), and the
    totals (see the module docstring)."""
    from neurocausal.backends.spiking import network_sizes

    per = {}
    for name, real in brain.realisation.items():
        real = getattr(real, "shared", real)
        if hasattr(real, "sizes"):
            per[name] = real.sizes()
    if causative is not None:
        for name, real in causative.realisation.items():
            per[f"F5c.{name}"] = getattr(real, "shared", real).sizes()
    dl = getattr(brain, "dlpfc", None)
    if dl is not None and getattr(dl, "backend", None) == "spiking":
        per["dlPFC"] = network_sizes(dl._network().net)
    return {"neurons_per_map": {k: v["neurons_total"] for k, v in per.items()},
            "synapses_per_map": {k: v["synapses_total"] for k, v in per.items()},
            "neurons_total": sum(v["neurons_total"] for v in per.values()),
            "synapses_total": sum(v["synapses_total"] for v in per.values()),
            "dopamine_contacts_total": sum(v.get("dopamine_contacts", 0) for v in per.values()),
            "sizes_detail": {k: {"neurons": v["neurons"], "synapses": v["synapses"]} for k, v in per.items()}}


def _later_stages(agent, n: int, warm: int = 2) -> dict:
    """Median seconds of stage-2 and stage-3 learning attempts in spikes, R-STDP everywhere."""
    from neurocausal.causative import CausativeLearner, CausativeParams, _reset
    from neurocausal.circuits.f5 import PerturbationMapParams
    from neurocausal.circuits.f5_causative import CausativeMapParams
    from neurocausal.grasp import GraspLearner
    from neurocausal.seeding import SeedTree
    from neurocausal.training import OBJECT_KINDS
    from neurocausal.worlds import World

    seeds = SeedTree(0).child("bench_later_stages")
    gl = GraspLearner(agent, f5_params=PerturbationMapParams(learning_rule="r-stdp"))
    assert gl.brain.realisation["F5.0"].plasticity is not None
    world, ts = World(objects=("tube",)), []
    for k in range(warm + n):
        _reset(world, "tube", seeds.int_seed(f"g{k}"), "restricted")
        t0 = time.perf_counter()
        gl.attempt_grasp(world, "tube")
        ts.append(time.perf_counter() - t0)
    out = {"grasp_spiking_learning_attempt_s": round(statistics.median(ts[warm:]), 4),
           "grasp_spiking_learning_attempt_n": n}
    # the learner runs the causative map on shared non-plastic networks; learning in spikes
    # asks for its plastic ones, as the causative study does
    cl = CausativeLearner(gl, OBJECT_KINDS, CausativeParams(), map_params=CausativeMapParams(learning_rule="r-stdp"))
    cl.learn_in_spikes("cython")
    assert all(r.plasticity is not None for r in cl.cmap.realisation.values())
    worlds, ts = {k: World(objects=(k,)) for k in OBJECT_KINDS}, []
    for k in range(warm + n):
        kind = OBJECT_KINDS[k % len(OBJECT_KINDS)]
        _reset(worlds[kind], kind, seeds.int_seed(f"c{k}"), "restricted")
        t0 = time.perf_counter()
        cl.attempt(worlds[kind], kind)
        ts.append(time.perf_counter() - t0)
    out.update({"causative_spiking_learning_attempt_s": round(statistics.median(ts[warm:]), 4),
                "causative_spiking_learning_attempt_n": n})
    return out


def _touch_training(touches: int) -> dict:
    from neurocausal.training import make_touch_agent, train_touch

    agent = make_touch_agent(1, "spiking", "cython", learning_rule="r-stdp")
    t0 = time.perf_counter()
    out = train_touch(agent, touch_events=touches)
    return {"touch_spiking_learning_s": round(time.perf_counter() - t0, 2), "touch_spiking_learning_touches": touches,
            "touch_spiking_learning_attempts": int(out["attempts"]), "touch_spiking_learning_stopped": out["stopped"]}


def measure(quick: bool = False) -> dict:
    from neurocausal.circuits.f5_causative import CausativeMap
    from neurocausal.sweep import one_blas_thread

    out = {}
    with one_blas_thread():
        # first in the process: the fresh agent's map gets the process's first brian2 names,
        # whose compiled code the cache holds after one benchmark run (a cold compile is
        # about a minute and would be timed)
        out.update(_touch_training(10 if quick else 200))
        print(f"[spiking_learning] touch training: {out}", file=sys.stderr, flush=True)
        agent = _rate_trained(10 if quick else 40)
        agent.brain.set_backend("spiking", codegen="cython")
        out.update(_time_learning_trials(agent, 5 if quick else 30))
        real = agent.brain.realisation["F2/F4"]
        ts = []
        for _ in range(5):
            t0 = time.perf_counter()
            real.elapse(1.0)
            ts.append(time.perf_counter() - t0)
        out["elapse_f2f4_s"] = round(statistics.median(ts), 4)
        print(f"[spiking_learning] trials: {out}", file=sys.stderr, flush=True)
        out.update(_later_stages(agent, 5 if quick else 30))
        print(f"[spiking_learning] stages 2-3: {out}", file=sys.stderr, flush=True)
        # the other spiking maps of the model, for their sizes (built, not run)
        agent.brain.add_f5()
        agent.brain.add_selection(backend="spiking")
        cm = CausativeMap(agent.brain.joint_limits)
        cm.set_backend("spiking", codegen="cython")
        out.update(spiking_sizes(agent.brain, cm))
        out["sizes_stage1_f2f4"] = real.sizes()
    out["curriculum_spiking_s_estimate"] = round(out["touch_spiking_learning_s"]
                                                 + GRASP_ATTEMPTS * out["grasp_spiking_learning_attempt_s"]
                                                 + CAUSATIVE_ATTEMPTS * out["causative_spiking_learning_attempt_s"], 1)
    out["curriculum_spiking_note"] = CURRICULUM_NOTE
    out["spiking_learning_bench"] = {"codegen": "cython", "blas_threads": 1, "warm_up_trials": 2,
                                     "rate_pretraining_touches": 10 if quick else 40, "learning_rule": "r-stdp",
                                     "recognition_pathway": "not counted (built per observation structure)"}
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(measure(quick="--quick" in sys.argv), indent=2))
