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


# The learners (stages, training, CLI) build on circuits/, never the other way round.
LEARNER_MODULES = ("agent", "grasp", "causative", "training", "cli", "loop", "agentfile", "demo", "probe")


def _imported_modules(path) -> set:
    """Every module a source file imports, at top level or inside a function (absolute names;
    relative ones resolved against ``neurocausal.circuits``)."""
    import ast

    tree = ast.parse(path.read_text(), filename=str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                base = node.module or ""
            else:
                pkg = "neurocausal.circuits".split(".")
                base = ".".join(pkg[:len(pkg) - node.level + 1] + ([node.module] if node.module else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
    return out


def test_circuits_import_nothing_from_the_learners():
    import pathlib

    import neurocausal.circuits as c

    forbidden = {f"neurocausal.{m}" for m in LEARNER_MODULES}
    bad = {}
    for path in sorted(pathlib.Path(c.__path__[0]).glob("*.py")):
        hits = sorted(m for m in _imported_modules(path) if m in forbidden or any(m.startswith(f + ".") for f in forbidden))
        if hits:
            bad[path.name] = hits
    assert not bad, f"circuits/ imports learner modules: {bad}"


def test_circuits_modules_load_no_learner_module():
    import pkgutil

    import neurocausal.circuits as c

    names = [m.name for m in pkgutil.iter_modules(c.__path__)]
    code = ("import sys; " + "; ".join(f"import neurocausal.circuits.{n}" for n in names)
            + f"; print([m for m in {LEARNER_MODULES!r} if 'neurocausal.' + m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]", f"circuits/ loaded {out.stdout.strip()}"


def test_brian2_is_driven_from_the_backends_only():
    """Areas are descriptions: no module of circuits/ imports brian2, even lazily; the
    networks are built by `neurocausal.backends` (`Simulator`)."""
    import pathlib

    import neurocausal.circuits as c

    bad = [p.name for p in sorted(pathlib.Path(c.__path__[0]).glob("*.py"))
           if any(m == "brian2" or m.startswith("brian2.") for m in _imported_modules(p))]
    assert not bad, f"circuits/ modules importing brian2: {bad}"
    names = [m.name for m in __import__("pkgutil").iter_modules(c.__path__)]
    assert not _loaded_after("; ".join(f"import neurocausal.circuits.{n}" for n in names), "brian2")
