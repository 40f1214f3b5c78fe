"""The second hostile catalogue (tests/hostile_cases.py, run by tests/hostile_catalogue.py):
links, FIFOs, sockets and devices where outputs go, special files and huge sizes where
inputs are read, terminal controls and markup in every string a user gives, odd TOML,
broken saved results and refusals that must leave nothing behind, over every subcommand.
Each case runs in a forked child with a deadline; its class is counted and printed. The
contract (docs/failures.md): every case accepted or refused (a documented code, one
error line), none an escape, injection, hang, internal error, partial output or wrong
result."""

from __future__ import annotations

import pytest

from hostile_cases import CASES
from hostile_catalogue import CLASSES, report, run_all

BY_NAME = {c.name: c for c in CASES}
#: A few fast cases of every class (each refused before any flight or a flight of 0.05 s
#: on the Python engine): the quick run's share of the catalogue.
QUICK = [
    "simulate-json-dangling",
    "simulate-csv-fifo",
    "fifo-design",
    "fifo-simulate-devzero-design",
    "inject-esc-file-name",
    "inject-bidi-simulate-engine-value",
    "toml-deep-inline-simulate",
    "raw-bom-design",
    "size-simulate-dt-tiny",
    "out-simulate-under-file-is-a-file",
    "input-design-socket",
]


def _run(names: list[str], root, capsys, label: str) -> None:  # type: ignore[no-untyped-def]
    counts, bad = run_all([BY_NAME[n] for n in names], root)
    with capsys.disabled():
        print(f"\nhostile catalogue ({label}): {report(counts)}")
    assert sum(counts[c] for c in CLASSES) == len(names)
    assert not bad, bad


def test_the_catalogue_names_are_unique():
    assert len(BY_NAME) == len(CASES)
    assert set(QUICK) <= set(BY_NAME)


@pytest.fixture(scope="module")
def warm() -> None:
    """The modules every case imports, loaded once before the children are forked (the
    quick run loads them for its other tests anyway)."""
    import rpfc.designfile
    import rpfc.sim.runner
    import rpfc.sim.scenario  # noqa: F401


def test_catalogue_quick_subset_keeps_the_contract(tmp_path, capsys, warm):
    _run(QUICK, tmp_path, capsys, "quick subset")


@pytest.mark.integration
@pytest.mark.filterwarnings("ignore")
def test_catalogue_keeps_the_contract(tmp_path, capsys, compiled_kernels):
    """Every case of the catalogue (385, over the nine subcommands)."""
    pytest.importorskip("optuna")
    _run([c.name for c in CASES], tmp_path, capsys, "all")
