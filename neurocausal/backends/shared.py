"""Spiking networks shared by several learners of one process (one compile per structure).

A `SpikingMap` is a compiled brian2 network; brian2 compiles per network (about a minute on a
loaded core), and the learners of one study (regimes, baselines, seeds in one worker) have
maps of the same structure. `SharedSpikingMap` is one learner's view of such a network: it
writes its own weights before each run and keeps its own seed and run count, so its spikes
are those a private `SpikingMap` of that seed would draw.
"""
from __future__ import annotations

from ..errors import ParameterError

__all__ = ["SharedSpikingMap", "share_spiking", "shared_network"]


class SharedSpikingMap:
    """A learner's view of a spiking network shared with other learners in this process.

    Each `SpikingMap` is a compiled brian2 network with its synapses; F5.1 alone has 8192 x
    40 of them. Learners of one study (regimes, baselines, seeds run in one worker) have
    maps of the same structure, so they run one network, each writing its own weights in
    place before its run (`SpikingMap` rewrites the synapses only when the weights differ
    from those last written). Spikes depend on this view only: it keeps its own seed and run
    count and lends them to the network for its runs, so the k-th run of a view draws the
    spikes a private `SpikingMap` of that seed would, whichever learners ran in between (the
    membrane state is reset at every run).

    Parameters
    ----------
    shared : SpikingMap
    m : PopulationMap
        This learner's map (same shapes as ``shared.map``).
    seed : int
        Seed of this view's runs.
    """

    _state = ("shared", "seed", "n_runs")   # persisted by neurocausal.agentfile (its map is its owner's)

    realisation = "spiking"

    def __init__(self, shared, m, seed: int = 0):
        if (m.n_pre, m.n_post) != (shared.map.n_pre, shared.map.n_post):
            raise ParameterError("SharedSpikingMap.m", (m.n_pre, m.n_post),
                                 f"the shape of the shared map {(shared.map.n_pre, shared.map.n_post)}")
        self.shared, self.map = shared, m
        self.seed, self.n_runs = int(seed), 0

    @property
    def codegen(self):
        return self.shared.codegen

    @property
    def window(self):
        return self.shared.window

    def run(self, pre_activity, duration=None, record=False):
        net = self.shared
        net.map, net.seed, net.n_runs = self.map, self.seed, self.n_runs
        counts = net.run(pre_activity, duration=duration, record=record)
        self.n_runs = net.n_runs
        return counts

    def info(self) -> dict:
        return {**self.shared.info(), "shared": True}


def shared_network(kind: str, key, m, seed: int, codegen: str):
    """The process's `SpikingMap` of ``kind`` and ``key`` (`Simulator.network`), built for map
    ``m`` with ``seed`` on first use."""
    from .simulator import simulator

    return simulator().network(kind, key, m, seed, codegen)


def share_spiking(brain, codegen: str = "cython") -> None:
    """Run ``brain``'s F2/F4 and F5 maps on spiking networks shared in this process.

    The first brain of each structure builds the networks (seeded from its own seed tree);
    later brains reuse them (`SharedSpikingMap`). Switching a brain to the rate realisation
    and back keeps the views (`Brain.set_backend` keeps a spiking realisation whose map and
    codegen match).
    """
    maps = {"F2/F4": brain.f2f4.map}
    if brain.f5 is not None:
        maps.update({"F5.0": brain.f5.maps[0], "F5.1": brain.f5.maps[1]})
    brain.set_backend("rate")   # the rate twins, rebuilt for the current maps
    real = {}
    for k, m in maps.items():
        name = k.replace("/", "").replace(".", "_")
        net = shared_network("shared_map", (k, m.n_pre, m.n_post, codegen), m, brain.seeds.int_seed("shared_" + name),
                             codegen)
        real[k] = SharedSpikingMap(net, m, seed=brain.seeds.int_seed(name))
    brain.backend = "spiking"
    brain.realisation = real
