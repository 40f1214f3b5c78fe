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
