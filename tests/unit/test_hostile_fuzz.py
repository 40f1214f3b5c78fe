"""Hypothesis mutates the shipped design, scenario and campaign files (drop a key,
duplicate a table entry under a new name, retype, resize a vector, NaN, huge values) and
checks the contract of docs/failures.md: exit 0 or a documented code, at most one error
line, never a traceback."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpfc.cli import main

ROOT = Path(__file__).resolve().parents[2]
FILES = {
    "design": ROOT / "examples" / "double_integrator.toml",
    "simulate": ROOT / "scenarios" / "dryden-gust-rpfc.toml",
}  # campaigns fly the compiled kernels: their mutants are in the integration fuzzer
DOCUMENTED = {0, 1, 2, 3, 4, 5, 6, 7, 8}
ODD = [
    math.nan,
    math.inf,
    -math.inf,
    True,
    "0.01",
    10**12,
    -1,
    1e308,
    0,
    [],
    {},
    [1.0] * 7,
]


def _paths(d: Any, prefix: tuple = ()) -> list[tuple]:
    out: list[tuple] = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


def shipped(command: str) -> dict:
    """The shipped file of ``command``, shortened to flights of a second or two."""
    data = tomllib.loads(FILES[command].read_text())
    if command == "simulate":
        data.setdefault("simulation", {}).update(duration=2.0, engine="python")
        data["wind"]["gusts"][0]["start"] = 1.0
    if command == "campaign":
        data["grid"]["disturbance.scale"] = [0.0, 1.0]
        data["grid"]["simulation.duration"] = [1.0]
    return data


def _mutate(data: dict, path: tuple, how: str, value: Any) -> dict:
    parent: Any = data
    for p in path[:-1]:
        parent = parent[p]
    last = path[-1]
    if how == "drop":
        del parent[last]
    elif how == "duplicate" and isinstance(parent, dict):
        parent[f"{last}_copy"] = parent[last]
    elif how == "resize" and isinstance(parent[last], list):
        parent[last] = parent[last] + parent[last][:1] if parent[last] else [1.0]
    else:
        parent[last] = value
    return data


@pytest.mark.filterwarnings("ignore::rpfc.errors.UnstableDesignWarning")  # documented
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    command=st.sampled_from(sorted(FILES)),
    pick=st.integers(0, 10**6),
    how=st.sampled_from(["drop", "duplicate", "retype", "resize"]),
    value=st.sampled_from(ODD),
)
def test_mutated_shipped_file_keeps_the_contract(tmp_path_factory, command, pick, how, value):
    data = shipped(command)
    paths = _paths(data)
    path = paths[pick % len(paths)]
    data = _mutate(data, path, how, value)
    folder = tmp_path_factory.mktemp("fuzz")
    src = folder / "input.toml"
    try:
        src.write_text(tomli_w.dumps(data, multiline_strings=False))
    except (TypeError, ValueError):  # not representable in TOML (e.g. None)
        return
    argv = [command, str(src)]
    if command == "campaign":
        argv += ["--out", str(folder / "out"), "--no-plots"]
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
    text = err.getvalue()
    assert "Traceback" not in text, text
    assert code in DOCUMENTED, (code, text)
    assert code != 1, text  # no internal error
    errors = [ln for ln in text.splitlines() if ": error: " in ln]
    assert len(errors) <= 1, text
    if code == 2:
        assert len(errors) == 1, text


# --- the fuzzer over the shipped files, classes counted (tests/hostile.py) -----------------


def _fuzz_and_report(commands: dict[str, int], root: Path, capsys, seed: int) -> None:
    import hostile

    hostile.FAILURES.clear()
    counts = hostile.Counter()
    for command, count in commands.items():
        counts += hostile.fuzz([command], count, root / command, seed=seed)
    line = hostile.report(counts)
    with capsys.disabled():
        print(f"\nfuzz (seed {seed}): {line}")
    assert sum(counts[c] for c in hostile.CLASSES) == sum(commands.values())
    broken = {c: counts[c] for c in hostile.CLASSES[2:] if counts[c]}
    assert not broken, (line, [f[:3] for f in hostile.FAILURES[:10]])


@pytest.mark.filterwarnings("ignore")  # a mutant's warnings are one line each (documented)
def test_fuzz_fast_subset_keeps_the_contract(tmp_path, capsys):
    """48 mutants (design, export-c, simulate, tune): 0 internal errors, tracebacks,
    hangs, partial outputs, escapes or injections."""
    pytest.importorskip("optuna")
    counts = {"design": 15, "export-c": 10, "simulate": 15, "tune": 8}
    _fuzz_and_report(counts, tmp_path, capsys, seed=7)


@pytest.mark.integration
@pytest.mark.filterwarnings("ignore")
def test_fuzz_two_thousand_mutants_keep_the_contract(tmp_path, capsys, compiled_kernels):
    """>= 2,000 mutants of the five shipped inputs, campaigns included."""
    pytest.importorskip("optuna")
    counts = {"design": 500, "export-c": 350, "simulate": 500, "tune": 400, "campaign": 250}
    _fuzz_and_report(counts, tmp_path, capsys, seed=26)


@pytest.mark.filterwarnings("ignore::rpfc.errors.UnstableDesignWarning")  # documented
def test_a_huge_output_matrix_entry_is_no_internal_error(tmp_path):
    """Found by the fuzzer: C[0][0] = 1e308 overflowed the output time constant's mode
    amplitudes (a RuntimeWarning, an internal error under warnings-as-errors)."""
    data = shipped("design")
    data["plant"]["C"][0][0] = 1e308
    src = tmp_path / "huge.toml"
    src.write_text(tomli_w.dumps(data))
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["design", str(src)])
    assert code in (0, 2, 3, 4), err.getvalue()
    assert "internal error" not in err.getvalue()
