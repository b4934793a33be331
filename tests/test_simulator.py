"""The one owner of the brian2 networks (`neurocausal.backends.simulator`)."""
import gc

import pytest

from neurocausal.backends.simulator import Simulator, quick_gc, run_context, simulator
from neurocausal.errors import ParameterError


def test_one_cache_per_kind_and_key_with_stable_indices():
    built = []

    @Simulator.register("_test_kind")
    def build(x, *, index):
        built.append((x, index))
        return {"x": x, "index": index}

    sim = Simulator()
    a = sim.network("_test_kind", ("a",), 1)
    assert sim.network("_test_kind", ("a",), 99) is a          # cached: the builder is not called again
    b = sim.network("_test_kind", ("b",), 2)
    assert built == [(1, 0), (2, 1)] and b["index"] == 1
    assert list(sim.networks["_test_kind"]) == [("a",), ("b",)]
    sim.clear("_test_kind")
    assert "_test_kind" not in sim.networks
    assert [sim.next_index("k"), sim.next_index("k"), sim.next_index("other")] == [0, 1, 0]
    assert sim.build("_test_kind", 3) == {"x": 3, "index": None} and "_test_kind" not in sim.networks


def test_unknown_kind_is_a_parameter_error():
    with pytest.raises(ParameterError):
        Simulator().network("no such kind", 0)


def test_every_area_kind_has_a_builder():
    sim = simulator()
    sim._builder("recognition")        # imports the builder modules
    want = {("population_map", "rate"), ("population_map", "spiking"), ("recognition", "spiking"),
            ("dlpfc", "spiking"), ("shared_map", "spiking"), ("causative_map", "spiking")}
    assert want <= set(Simulator.builders)


def test_the_maps_rate_builder_is_the_rate_twin():
    from neurocausal.backends.rate import RateMap
    from neurocausal.population import PopulationCode
    from neurocausal.projection import PopulationMap

    code = PopulationCode(10)
    r = simulator().build("population_map", PopulationMap(code, code), realisation="rate")
    assert isinstance(r, RateMap)


def test_gc_policy_and_codegen_are_restored():
    import brian2 as b2
    import brian2.core.network as netmod

    prev = b2.prefs.codegen.target
    with quick_gc():
        assert netmod.gc is not gc and netmod.gc.collect() >= 0
        assert netmod.gc.get_threshold() == gc.get_threshold()   # everything else is the gc module's
    assert netmod.gc is gc
    with pytest.raises(RuntimeError):
        with run_context("numpy"):
            assert b2.prefs.codegen.target == "numpy" and netmod.gc is not gc
            raise RuntimeError
    assert b2.prefs.codegen.target == prev and netmod.gc is gc


def test_spiking_areas_use_the_process_simulator():
    import numpy as np

    from neurocausal.circuits.prefrontal import ActionSelection

    before = len(simulator().networks.get("dlpfc", {}))
    sel = ActionSelection(rng=3, backend="spiking", codegen="numpy")
    sel.select(np.array([0.0, 0.9, 0.1, 0.0]))
    nets = simulator().networks["dlpfc"]
    assert len(nets) >= max(1, before) and sel._network() in nets.values()
