"""The one-way dependencies of DESIGN.md ("Layout"), checked in fresh interpreters.

A subprocess per check: an import in this pytest process would already have loaded
everything, so `sys.modules` here proves nothing.
"""
import subprocess
import sys

import pytest


def _loaded_after(import_stmt: str, module: str) -> bool:
    code = f"import sys; {import_stmt}; print({module!r} in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1] == "True"


@pytest.mark.parametrize(
    "import_stmt, forbidden",
    [
        ("import neurocausal.worlds", "brian2"),
        ("import neurocausal", "pymunk"),
        ("import neurocausal", "brian2"),  # the spiking backend loads brian2 on first use only
        ("import neurocausal.circuits", "pymunk"),
    ],
)
def test_layer_does_not_import(import_stmt, forbidden):
    assert not _loaded_after(import_stmt, forbidden), f"`{import_stmt}` imported {forbidden}"


def test_all_worlds_modules_free_of_brian2():
    import pkgutil

    import neurocausal.worlds as w

    names = [m.name for m in pkgutil.iter_modules(w.__path__) if m.name != "gym"]
    stmt = "; ".join(f"import neurocausal.worlds.{n}" for n in names) or "pass"
    assert not _loaded_after(stmt, "brian2")


def test_all_circuits_modules_free_of_pymunk():
    import pkgutil

    import neurocausal.circuits as c

    names = [m.name for m in pkgutil.iter_modules(c.__path__)]
    stmt = "; ".join(f"import neurocausal.circuits.{n}" for n in names) or "pass"
    assert not _loaded_after(stmt, "pymunk")
