"""Compile every spiking network of the curriculum ahead of a study (``neurocausal compile``).

brian2's Cython target compiles each network structure once per machine (about a minute each
on a loaded core) and caches it. The first spiking run of a study or of the demo otherwise
pays this silently; here it is paid up front: a causative learner (which holds stage 1's
F2/F4, stage 2's two F5 perturbation stages, the causative map's stages and the recognition
pathway) is switched to the spiking realisation and each network runs one window.
"""
from __future__ import annotations

import time

import numpy as np

__all__ = ["compile_networks"]


def compile_networks(codegen: str = "cython") -> dict:
    """Build and run once every spiking network of the curriculum.

    Parameters
    ----------
    codegen : {"cython", "numpy"}
        brian2's target ("numpy" compiles nothing: a check that every network builds).

    Returns
    -------
    dict
        ``networks`` (how many distinct networks ran), ``elapsed_s``, ``codegen``.
    """
    from .causative import CausativeLearner
    from .errors import ParameterError
    from .grasp import GraspLearner
    from .training import OBJECT_KINDS, make_touch_agent

    if codegen not in ("cython", "numpy"):
        raise ParameterError("codegen", codegen, "'cython' or 'numpy'")
    t0 = time.perf_counter()
    learner = CausativeLearner(GraspLearner(make_touch_agent(0, "rate", codegen)), OBJECT_KINDS)
    learner.set_backend("spiking", codegen)
    seen = set()
    for real in [*learner.brain.realisation.values(), *learner.cmap.realisation.values()]:
        net = getattr(real, "shared", real)
        if id(net) in seen:
            continue
        seen.add(id(net))
        w = real.map.weights
        saved = w.copy()
        w[...] = 0.01          # a drive to run on (an untrained map is silent and runs nothing)
        real.run(np.full(real.map.n_pre, 0.5))
        w[...] = saved
    learner.recognition.observe([], attended=OBJECT_KINDS[0], t_end=0.3)
    return {"networks": len(seen) + 1, "elapsed_s": round(time.perf_counter() - t0, 1), "codegen": codegen}
