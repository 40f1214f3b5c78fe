"""Shared helpers of the hostile-input tests (tests/unit/test_hostile_*.py): the shipped
inputs they start from, running ``rpfc`` in-process, and the one-line contract."""

from __future__ import annotations

from pathlib import Path

import pytest

from rpfc.cli import main

ROOT = Path(__file__).resolve().parents[1]
DESIGN = (ROOT / "examples" / "double_integrator.toml").read_text()
SHORT = "[simulation]\nduration = 1.0\n"
CAMPAIGN = 'base = "paper-pfc-condition1"\n'


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """``rpfc ARGV`` in-process: (exit code, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # a usage error: argparse exits 2
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


def assert_one_line(err: str, key: str) -> None:
    """stderr is exactly one line, holds ``key`` and no traceback."""
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert key in lines[0], lines[0]


# ------------------------------------------------------------------ the fuzzer over files
# Mutants of the shipped files, run in-process and sorted into classes; the contract
# (docs/failures.md): every mutant is accepted or refused with a documented code and one
# line, within a deadline, and a refused one leaves nothing in its output folder.

import contextlib  # noqa: E402
import copy  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
import random  # noqa: E402
import signal  # noqa: E402
import tomllib  # noqa: E402
from collections import Counter  # noqa: E402
from collections.abc import Iterator  # noqa: E402
from typing import Any  # noqa: E402

#: Odd values put in place of a key's value.
ODD: list[Any] = [
    math.nan,
    math.inf,
    -math.inf,
    True,
    "0.01",
    "\x1b]0;PWN\x07",
    r"a $\frac{ b",
    "</script><script>alert(1)</script>",
    10**12,
    10**400,
    -(10**400),
    -1,
    1e308,
    -1e308,
    5e-324,
    0,
    0.0,
    [],
    {},
    [1.0] * 7,
    [[1.0, 2.0], [3.0]],
]
#: The classes a mutant can fall in; all but the first two break the contract.
CLASSES = (
    "accepted",
    "refused",
    "internal",
    "traceback",
    "several lines",
    "undocumented code",
    "hang",
    "partial output",
    "escape",
    "injection",
)
DOCUMENTED = {0, 2, 3, 4, 5, 6, 7, 8}
TUNE_DIR = ROOT / "examples" / "tuning"


def shipped(command: str) -> dict[str, Any]:
    """The shipped input of ``command``, cut to a fraction of a second of flight."""
    if command in ("design", "export-c"):
        data = tomllib.loads(DESIGN)
        data.setdefault("simulation", {})["duration"] = 1.0
    elif command == "simulate":
        data = tomllib.loads((ROOT / "scenarios" / "dryden-gust-rpfc.toml").read_text())
        data.setdefault("simulation", {}).update(duration=0.3, engine="python")
        data["wind"]["gusts"][0]["start"] = 0.1
    elif command == "tune":
        data = tomllib.loads((TUNE_DIR / "dc-motor-pfc.toml").read_text())
        data["trials"] = 2
    elif command == "campaign":
        data = tomllib.loads((ROOT / "campaigns" / "paper-disturbance-sweep.toml").read_text())
        data["grid"]["disturbance.scale"] = [0.0, 1.0]
        data["grid"]["simulation.duration"] = [0.5]
    else:
        raise ValueError(command)
    return data


def _paths(d: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = []
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        out.append((*prefix, k))
        out += _paths(v, (*prefix, k))
    return out


def mutate(data: dict[str, Any], rng: random.Random) -> dict[str, Any]:
    """One to three mutations of ``data`` (drop, duplicate, retype, resize a key)."""
    for _ in range(rng.randint(1, 3)):
        paths = _paths(data)
        if not paths:
            break
        path = rng.choice(paths)
        parent: Any = data
        for p in path[:-1]:
            parent = parent[p]
        last = path[-1]
        how = rng.choice(["drop", "duplicate", "retype", "retype", "resize", "scale"])
        if how == "drop":
            del parent[last]
        elif how == "duplicate" and isinstance(parent, dict):
            parent[f"{last}_copy"] = parent[last]
        elif how == "resize" and isinstance(parent[last], list):
            parent[last] = parent[last] + parent[last][:1] if parent[last] else [1.0]
        elif how == "scale" and isinstance(parent[last], (int, float)):
            parent[last] = parent[last] * rng.choice([0, -1, 1e6, 1e300, 1e-300])
        else:
            parent[last] = copy.deepcopy(rng.choice(ODD))
    return data


def mutants(command: str, count: int, seed: int) -> Iterator[dict[str, Any]]:
    """``count`` reproducible mutants of the shipped file of ``command``."""
    rng = random.Random(f"{command}-{seed}")
    for _ in range(count):
        yield mutate(shipped(command), rng)


class _Deadline(BaseException):
    pass


def run_mutant(command: str, data: dict[str, Any], folder: Path, deadline: int = 120) -> str:
    """Run ``rpfc COMMAND`` on the mutant in ``folder``; return its class."""
    import shutil

    import tomli_w

    src = folder / "input.toml"
    try:
        src.write_text(tomli_w.dumps(data, multiline_strings=False))
    except (TypeError, ValueError):  # not representable in TOML
        return "accepted"
    if command == "tune":
        shutil.copy(TUNE_DIR / "dc-motor.toml", folder / "dc-motor.toml")
    out = folder / "out"
    out.mkdir()
    (out / "keep.txt").write_text("keep")
    argv = {
        "design": ["design", str(src), "--json", str(out / "d.json")],
        "export-c": ["export-c", str(src), "--out", str(out / "c")],
        "simulate": ["simulate", str(src), "--json", str(out / "r.json")],
        "tune": ["tune", str(src), "--out", str(out / "t")],
        "campaign": ["campaign", str(src), "--out", str(out / "c"), "--no-plots"],
    }[command]
    err, std = io.StringIO(), io.StringIO()
    hung = []

    def alarm(*_: Any) -> None:
        hung.append(True)
        raise _Deadline

    saved = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(deadline)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
            try:
                code = main(argv)
            except SystemExit as exc:
                code = int(exc.code or 0)
            except _Deadline:
                code = -1
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, saved)
    text = err.getvalue()
    shown = std.getvalue() + text
    if hung:
        return "hang"
    if "Traceback" in text:
        return "traceback"
    if code == 1:
        return "internal"
    if code not in DOCUMENTED:
        return "undocumented code"
    if "\x1b" in shown or "\x07" in shown:
        return "injection"
    errors = [ln for ln in text.splitlines() if ": error: " in ln]
    if len(errors) > 1 or (code == 2 and len(errors) != 1):
        return "several lines"
    if _escaped(folder):
        return "escape"
    if code in (2, 7, 8) and _partial(command, out):
        return "partial output"
    return "refused" if code in (2, 7, 8) else "accepted"


#: What a refused command may leave in its output folder: its documented resumable state.
RESUMABLE = {
    "campaign": {"manifest.json", "chunks", ".rpfc-campaign.lock"},
    "tune": {"study.sqlite3"},
}


def _partial(command: str, out: Path) -> bool:
    """Whether a refused command left anything but its resumable state in ``out``."""
    allowed = RESUMABLE.get(command, set())
    for p in out.iterdir():
        if p.name == "keep.txt":
            continue
        if not p.is_dir() or any(q.relative_to(p).parts[0] not in allowed for q in p.rglob("*")):
            return True
    return False


def _escaped(folder: Path) -> bool:
    """Whether anything was written beside the mutant's folder (outside its outputs)."""
    return any(p.name != folder.name for p in folder.parent.iterdir())


def fuzz(commands: list[str], count: int, root: Path, seed: int = 0) -> Counter[str]:
    """Run ``count`` mutants of each command under ``root``; count their classes."""
    counts: Counter[str] = Counter()
    for command in commands:
        for i, data in enumerate(mutants(command, count, seed)):
            box = root / f"{command}-{i}" / "case"
            box.mkdir(parents=True)
            cls = run_mutant(command, data, box)
            counts[cls] += 1
            counts[f"{command}:{cls}"] += 1
            if cls not in ("accepted", "refused"):
                FAILURES.append((command, i, cls, data))
    return counts


#: (command, index, class, mutant) of every mutant that broke the contract.
FAILURES: list[tuple[str, int, str, dict[str, Any]]] = []


def report(counts: Counter[str]) -> str:
    """The classes counted, one line, as the issue's catalogue states them."""
    total = sum(counts[c] for c in CLASSES)
    parts = [f"{counts[c]} {c}" for c in CLASSES]
    return f"{total} mutants: " + ", ".join(parts)
