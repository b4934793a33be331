"""Errors, seeding and version records shared by every layer."""
import pickle

import numpy as np
import pytest

from neurocausal import ParameterError, SeedTree, versions
from neurocausal.errors import check_int, check_positive, check_range


def test_parameter_error_names_parameter_value_and_range_and_pickles():
    err = ParameterError("ReachMap.n_neurons", -3, "> 0")
    assert isinstance(err, ValueError)
    assert str(err) == "ReachMap.n_neurons: must be > 0 (got -3)"
    back = pickle.loads(pickle.dumps(err))
    assert str(back) == str(err) and back.name == "ReachMap.n_neurons"


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "x", None])
def test_check_positive_refuses(bad):
    with pytest.raises(ParameterError, match="tau"):
        check_positive("tau", bad)


def test_checks_accept_good_values():
    assert check_positive("tau", 0.5) == 0.5
    assert check_positive("x", 0, allow_zero=True) == 0.0
    assert check_range("p", 0.3, 0, 1) == 0.3
    assert check_int("n", 40) == 40
    with pytest.raises(ParameterError):
        check_range("p", 1.5, 0, 1)
    with pytest.raises(ParameterError):
        check_int("n", 2.0)


def test_seed_tree_is_deterministic_and_named():
    a, b = SeedTree(7), SeedTree(7)
    assert np.array_equal(a.rng("world").random(5), b.rng("world").random(5))
    assert not np.array_equal(a.rng("world").random(5), a.rng("brain").random(5))
    assert a.child("x").int_seed("brian2") == b.child("x").int_seed("brian2")
    assert SeedTree(8).int_seed("brian2") != a.int_seed("brian2")
    assert 0 <= a.int_seed("brian2") < 2**31


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True])
def test_seed_tree_refuses_bad_seeds(bad):
    with pytest.raises(ParameterError, match="seed"):
        SeedTree(bad)


def test_versions_records_the_stack():
    v = versions()
    for key in ("python", "numpy", "brian2", "pymunk", "neurocausal"):
        assert key in v
    assert v["numpy"] is not None
