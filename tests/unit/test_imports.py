"""No import cycles in the package, and the layer contracts of pyproject.toml hold.

The module graph comes from grimp (the graph import-linter checks); its imports include
those inside functions, so a lazy import does not hide a cycle. The cycles are the
strongly connected components found by scipy.
"""

from __future__ import annotations

from pathlib import Path

import grimp
import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parents[2]

#: Import cycles allowed, as sets of modules: none.
ALLOWED_CYCLES: list[set[str]] = []


def import_cycles(graph: grimp.ImportGraph) -> list[set[str]]:
    """The sets of modules that import each other (directly or through others)."""
    modules = sorted(graph.modules)
    index = {m: i for i, m in enumerate(modules)}
    edges = [
        (index[a], index[b]) for a in modules for b in graph.find_modules_directly_imported_by(a)
    ]
    rows, cols = (np.array(c, dtype=int) for c in zip(*edges, strict=True))
    adjacency = coo_matrix((np.ones(len(edges)), (rows, cols)), shape=(len(modules),) * 2)
    _, labels = connected_components(adjacency, directed=True, connection="strong")
    groups: dict[int, set[str]] = {}
    for module, label in zip(modules, labels, strict=True):
        groups.setdefault(int(label), set()).add(module)
    return sorted((g for g in groups.values() if len(g) > 1), key=sorted)


def test_the_cycle_finder_finds_a_cycle_through_three_modules() -> None:
    graph = grimp.ImportGraph()
    for a, b in [("p.a", "p.b"), ("p.b", "p.c"), ("p.c", "p.a"), ("p.c", "p.d"), ("p.e", "p.d")]:
        graph.add_import(importer=a, imported=b)
    assert import_cycles(graph) == [{"p.a", "p.b", "p.c"}]


def test_the_package_has_no_import_cycle() -> None:
    graph = grimp.build_graph("rpfc", cache_dir=None)
    assert "rpfc.control.rpfc" in graph.modules  # the graph is the real package
    unexpected = [c for c in import_cycles(graph) if c not in ALLOWED_CYCLES]
    assert unexpected == []


def test_import_linter_contracts_hold(capsys: pytest.CaptureFixture[str]) -> None:
    from importlinter.cli import lint_imports

    code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True)
    out = capsys.readouterr().out
    assert "2 kept, 0 broken" in out, out
    assert code == 0, out


# ------------------------------------------------------------------ start-up and lazy names

#: Packages whose public names are imported on first use (PEP 562).
LAZY_PACKAGES = ("rpfc", "rpfc.sim", "rpfc.campaign", "rpfc.quadrotor", "rpfc.control")
HEAVY = ("numba", "scipy", "pydantic")


def _loaded_after(code: str) -> set[str]:
    """The modules loaded by a fresh interpreter that runs ``code``."""
    import json
    import os
    import subprocess
    import sys

    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True
    )
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def test_version_and_help_load_no_engine_nor_validator() -> None:
    # both in one fresh interpreter: what neither loads, the two together do not load
    code = (
        "import contextlib, io\nfrom rpfc.cli import main\n"
        "for argv in (['--version'], ['--help']):\n"
        "    with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "        try:\n            main(argv)\n        except SystemExit:\n            pass\n"
        "    assert out.getvalue().strip(), argv  # the command printed its answer"
    )
    loaded = _loaded_after(code)
    assert "rpfc.cli" in loaded  # the probe ran the command line
    assert not {m.split(".")[0] for m in loaded} & set(HEAVY)


def test_the_declarations_import_without_the_engines() -> None:
    code = (
        "import rpfc.sim.specs\nfrom rpfc.sim.scenario import load_scenario\n"
        "load_scenario({'controller': {'kind': 'pfc'}, 'command': {'kind': 'step'}})"
    )
    loaded = _loaded_after(code)
    assert "rpfc.sim.specs" in loaded
    assert "numba" not in loaded
    assert "scipy" not in loaded  # validating a scenario designs nothing
    engines = {m for m in loaded if m.startswith(("rpfc.sim.compiled", "rpfc.sim.lockstep"))}
    assert engines | {m for m in loaded if m in ("rpfc.sim.runner", "rpfc.sim.harness")} == set()


def _type_checking_names(module: str) -> dict[str, str]:
    """name -> module of the ``if TYPE_CHECKING:`` imports of a package's __init__."""
    import ast
    import importlib

    tree = ast.parse(Path(importlib.import_module(module).__file__).read_text())
    out: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom)
                out.update({a.name: str(imp.module) for a in imp.names})
    return out


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_lazy_names_agree_with_the_type_checking_imports(package: str) -> None:
    import importlib

    mod = importlib.import_module(package)
    untyped = {"tune"} if package == "rpfc" else set()  # above the layers importing rpfc
    assert _type_checking_names(package) == {k: v for k, v in mod._LAZY.items() if k not in untyped}
    eager = {n for n in mod.__all__ if n not in mod._LAZY}
    assert all(n in vars(mod) for n in eager)  # imported at once (e.g. the errors)
    for name in mod.__all__:
        assert getattr(mod, name) is not None
        assert name in dir(mod)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        mod.nothing
