"""The one owner of the brian2 networks of a process (issue 16, item 3).

Areas (`neurocausal.circuits`) describe populations and parameters; the spiking networks
that realise them are built here, by one builder per *kind* of network, registered in the
manner of Nengo's ``Builder.register``:

>>> @Simulator.register("my_kind")              # doctest: +SKIP
... def build_my_kind(*args, index, **kw): ...

`Simulator.network` returns the network of a kind and a key, building it on first use; the
key holds everything the network's structure and constants depend on, so areas with the same
key share one compiled network (brian2 compiles per network: about a minute cold on one
core). One cache (`Simulator.networks`) and one garbage-collection policy (`quick_gc`) serve
every kind. brian2 is imported only when a network is built or run.

Kinds registered by `neurocausal.backends.networks`: ``"population_map"`` (a `PopulationMap`,
rate and spiking: `RateMap`, `SpikingMap`), ``"recognition"`` (STS -> PF -> F5m),
``"dlpfc"`` (the plan competition), ``"shared_map"`` (F2/F4 and F5 maps shared by the
learners of a process, `neurocausal.backends.shared.share_spiking`) and
``"causative_map"`` (the causative map's stages).
"""
from __future__ import annotations

import contextlib
import gc
import importlib

from ..errors import ParameterError

__all__ = ["Simulator", "simulator", "quick_gc", "run_context", "keep_code_objects", "keep_queue"]

# modules whose import registers builders (imported on the first `Simulator.network` call)
_BUILDER_MODULES = ("neurocausal.backends.networks",)


class _QuickGC:
    """Stand-in for the ``gc`` module inside brian2's ``Network.run``.

    ``Network.run`` calls ``gc.collect()`` on every run only to warn about objects left out
    of a network; a full collection costs tens of ms per run in a process holding a large
    model, so during our own runs it collects the youngest generation only (no process-wide
    ``gc.freeze``, which would keep every later garbage cycle alive).
    """

    @staticmethod
    def collect(generation: int = 2) -> int:
        return gc.collect(0)

    def __getattr__(self, name):
        return getattr(gc, name)


@contextlib.contextmanager
def quick_gc():
    """Inside the block, brian2's ``Network.run`` collects the youngest generation only."""
    import brian2.core.network as netmod

    netmod.gc = _QuickGC()
    try:
        yield
    finally:
        netmod.gc = gc


@contextlib.contextmanager
def run_context(codegen: str):
    """The context of every run: brian2's code generation target ``codegen``, and
    `quick_gc`; both restored afterwards."""
    import brian2 as b2

    prev = b2.prefs.codegen.target
    b2.prefs.codegen.target = codegen
    try:
        with quick_gc():
            yield b2
    finally:
        b2.prefs.codegen.target = prev


def keep_code_objects(run_namespace) -> None:
    """Replaces a brian2 object's ``create_code_objects`` once its code objects exist:
    nothing they depend on changes between our runs (structure, namespace constants of one
    parameter set, arrays written in place), so they are kept from the first run."""



def keep_queue(pathway) -> None:
    """After its first run, a brian2 synaptic pathway keeps its prepared spike queue.

    brian2 prepares the queue before every run (one pass over every synapse: its source
    and delay, 3 ms for F5.1's 330 k synapses, five pathways a window). Preparing again with
    the same delays, dt and sources leaves the queue as it was (it never clears pending
    spikes), so only the reference to the source's events is taken again.
    """
    def initialise_queue():
        pathway.eventspace = pathway.source.variables[pathway.eventspace_name].get_value()

    pathway.initialise_queue = initialise_queue


class Simulator:
    """Owns every brian2 network of the process: one cache, one gc policy, one builder per
    area kind and realisation.

    Attributes
    ----------
    networks : dict
        kind -> {key -> network}, in order of construction.
    """

    builders: dict = {}

    def __init__(self):
        self.networks: dict = {}
        self._counters: dict = {}

    @classmethod
    def register(cls, kind: str, realisation: str = "spiking"):
        """Decorator: ``builder(*args, index=i, **kw)`` builds the ``realisation`` of an area
        of ``kind``; ``index`` is the position of a cached network in its kind's cache (None
        for one built by `build`), so that it can give its brian2 objects stable names."""
        def deco(builder):
            cls.builders[(kind, realisation)] = builder
            return builder
        return deco

    def _builder(self, kind: str, realisation: str = "spiking"):
        if (kind, realisation) not in self.builders:
            for mod in _BUILDER_MODULES:
                importlib.import_module(mod)
        if (kind, realisation) not in self.builders:
            raise ParameterError("Simulator.kind", (kind, realisation), f"one of {tuple(sorted(self.builders))}")
        return self.builders[(kind, realisation)]

    def network(self, kind: str, key, *args, **kw):
        """The spiking network of ``kind`` for ``key``, built by the kind's builder with
        ``args`` on first use and shared by every later caller with that key."""
        cache = self.networks.setdefault(kind, {})
        net = cache.get(key)
        if net is None:
            net = cache[key] = self._builder(kind)(*args, index=len(cache), **kw)
        return net

    def build(self, kind: str, *args, realisation: str = "spiking", **kw):
        """A private (not cached) ``realisation`` of an area of ``kind``, e.g. a brain's own
        `SpikingMap` or `RateMap` of a population map."""
        return self._builder(kind, realisation)(*args, index=None, **kw)

    def next_index(self, kind: str) -> int:
        """A counter per kind for networks that are not shared: the ``k``-th one of the
        process gets ``k``. (`SpikingMap` no longer uses it: its names are one constant,
        `spiking.POPMAP_UID`, so that every map of a structure shares one compiled module.)"""
        k = self._counters.get(kind, 0)
        self._counters[kind] = k + 1
        return k

    def clear(self, kind: str | None = None) -> None:
        """Forget the cached networks (of one kind, or all): the next use builds anew."""
        if kind is None:
            self.networks.clear()
        else:
            self.networks.pop(kind, None)


_SIMULATOR = Simulator()


def simulator() -> Simulator:
    """The process's `Simulator`."""
    return _SIMULATOR
