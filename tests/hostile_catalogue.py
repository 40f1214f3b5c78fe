"""The second hostile catalogue: cases over every subcommand, each run in a forked child
(a deadline per case, killed with its process group when it passes) and sorted into the
classes of docs/failures.md's contract. A case builds its inputs in a fresh folder; the
runner snapshots that folder before and after, so a refused command that leaves anything
new (beyond its resumable state) is a *partial output*, and anything changed in
``outside/`` (where the links point) or beside the case's folder is an *escape*.

The cases are in tests/hostile_cases.py (escapes), hostile_cases_hangs.py (hangs,
injection) and hostile_cases_inputs.py (internal errors, wrong results); the tests in
tests/unit/test_hostile_catalogue.py."""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import stat
import sys
import time
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: The classes a case can fall in; all but the first two break the contract.
CLASSES = (
    "accepted",
    "refused",
    "internal",
    "undocumented code",
    "several lines",
    "hang",
    "partial output",
    "escape",
    "injection",
    "wrong result",
)
DOCUMENTED = {0, 2, 3, 4, 5, 6, 7, 8, 9}
#: Terminal control: C0 but tab and newline, DEL, C1, bidi overrides and isolates.
CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")
#: Markers of hostile text that must reach a page only escaped (or not rendered).
HTML_MARKERS = ("<script>alert(1)", "49PWN", "<img src=x onerror")


@dataclass
class Case:
    """One hostile case: ``build(box)`` makes the inputs in ``box`` and returns the argv
    (run with ``box`` as the working folder)."""

    name: str
    cls: str  # the class it probes: escape, hang, injection, internal, wrong
    build: Callable[[Path], list[str]]
    expect: str | None = None  # "refused" or "accepted" when only one is right
    quick: bool = False  # in the quick run (a refusal before any flight)
    keep: frozenset[str] = frozenset()  # what a refusal may leave: its resumable state
    check: Callable[[Path, int, str], str | None] | None = None  # another wrong result
    deadline: float = 60.0
    budget: str | None = None  # --memory-budget
    tags: set[str] = field(default_factory=set)


def _snapshot(box: Path) -> dict[str, tuple]:
    out: dict[str, tuple] = {}
    for here, dirs, files in os.walk(box):
        for name in dirs + files:
            p = os.path.join(here, name)
            st = os.lstat(p)
            link = os.readlink(p) if os.path.islink(p) else None
            if stat.S_ISDIR(st.st_mode):  # a folder changes with what is made in it
                out[os.path.relpath(p, box)] = (st.st_mode, st.st_ino)
            else:
                out[os.path.relpath(p, box)] = (
                    st.st_mode,
                    st.st_size,
                    st.st_mtime_ns,
                    st.st_ino,
                    link,
                )
    return out


def _child(argv: list[str], box: Path, out: Path, err: Path) -> None:
    os.setpgid(0, 0)
    code = 101
    try:
        os.chdir(box)
        fo = open(out, "w", encoding="utf-8", errors="backslashreplace")  # noqa: SIM115
        fe = open(err, "w", encoding="utf-8", errors="backslashreplace")  # noqa: SIM115
        os.dup2(fo.fileno(), 1)
        os.dup2(fe.fileno(), 2)
        sys.stdout, sys.stderr = fo, fe
        from rpfc.cli import main

        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        except BaseException:
            traceback.print_exc()
            code = 101
        with contextlib.suppress(Exception):
            fo.flush()
            fe.flush()
    finally:
        os._exit(code & 0xFF)


_CONTEXT: list[Any] = []


def _context() -> Any:
    """Where each case's child comes from: a fork of this process, or, once this process
    has loaded GNU OpenMP (it ran the compiled kernels, and such a process must not
    fork), of a fork server with rpfc imported."""
    import multiprocessing

    with open("/proc/self/maps") as maps:
        gomp = "libgomp" in maps.read()
    if not gomp:
        return multiprocessing.get_context("fork")
    if not _CONTEXT:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["rpfc.cli", "rpfc.sim.runner", "rpfc.designfile"])
        _CONTEXT.append(ctx)
    return _CONTEXT[0]


def run_case(case: Case, root: Path) -> tuple[str, str]:
    """Run ``case`` in ``root / case.name / "case"``; return (class, detail)."""
    box = root / case.name / "case"
    (box / "outside").mkdir(parents=True)
    (box / "outside" / "keep.txt").write_text("keep")
    argv = case.build(box)
    if case.budget:
        argv = ["--memory-budget", case.budget, *argv]
    before = _snapshot(box)
    out, err = box.parent / "stdout.txt", box.parent / "stderr.txt"
    sys.stdout.flush()
    sys.stderr.flush()
    child = _context().Process(target=_child, args=(argv, box, out, err))
    child.start()
    pid = child.pid
    assert pid is not None
    child.join(case.deadline)
    hung = child.exitcode is None
    for kill in (lambda: os.killpg(pid, signal.SIGKILL), child.kill):  # no orphaned workers
        with contextlib.suppress(ProcessLookupError, PermissionError):
            kill()
    child.join()
    if hung:
        return "hang", f"no answer in {case.deadline:.0f} s"
    code = child.exitcode
    assert code is not None
    text = err.read_text(errors="replace")
    shown = out.read_text(errors="replace") + text
    after = _snapshot(box)
    return classify(case, box, code, text, shown, before, after)


def classify(
    case: Case,
    box: Path,
    code: int,
    text: str,
    shown: str,
    before: dict[str, tuple],
    after: dict[str, tuple],
) -> tuple[str, str]:
    last = text.strip().splitlines()[-1:] or [""]
    if code in (1, 101) or code < 0 or "Traceback" in text:
        return "internal", f"exit {code}: {last[0][:300]}"
    if code not in DOCUMENTED:
        return "undocumented code", f"exit {code}: {last[0][:300]}"
    hit = CONTROL.search(shown)
    if hit:
        return "injection", f"{hit.group()!r} reached the terminal"
    changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
    for name in changed:
        if name in after and name.endswith(".html"):
            page = (box / name).read_text(errors="replace")
            for marker in HTML_MARKERS:
                if marker in page:
                    return "injection", f"{marker!r} raw in {name}"
    outside = sorted(k for k in changed if k.split(os.sep)[0] == "outside")
    if outside or sorted(os.listdir(box.parent)) != ["case", "stderr.txt", "stdout.txt"]:
        beside = sorted(set(os.listdir(box.parent)) - {"case", "stderr.txt", "stdout.txt"})
        return "escape", f"changed {outside or beside}"
    errors = [ln for ln in text.splitlines() if ": error: " in ln]
    refused = code in (2, 7, 8)
    if len(errors) > 1 or (refused and len(errors) != 1):
        return "several lines", f"exit {code}: {text.strip()[:300]!r}"
    if refused:
        left = sorted(k for k in changed if not set(k.split(os.sep)) & case.keep)
        if left:
            return "partial output", f"exit {code} ({errors[0][:160]}) left {left[:6]}"
    got = "refused" if refused else "accepted"
    detail = f"exit {code}: {(errors or last)[0][:300]}"
    if case.expect and got != case.expect:
        return "wrong result", f"expected {case.expect}, {detail}"
    if case.check is not None:
        wrong = case.check(box, code, text)
        if wrong:
            return "wrong result", f"{wrong} ({detail})"
    return got, detail


def run_all(cases: list[Case], root: Path, echo: bool = False) -> tuple[Counter[str], list]:
    """Run every case; (class counts, [(case, class, detail)] of those breaking the contract)."""
    counts: Counter[str] = Counter()
    bad = []
    for case in cases:
        start = time.monotonic()
        cls, detail = run_case(case, root)
        seconds = time.monotonic() - start
        counts[cls] += 1
        if cls not in ("accepted", "refused"):
            bad.append((case.name, cls, detail))
        if echo:
            print(f"{cls:16s} {seconds:5.1f}s {case.name}: {detail}", flush=True)
    return counts, bad


def report(counts: Counter[str]) -> str:
    """The classes counted, one line."""
    total = sum(counts[c] for c in CLASSES)
    return f"{total} cases: " + ", ".join(f"{counts[c]} {c}" for c in CLASSES)


def quiet() -> contextlib.AbstractContextManager[None]:
    """Nothing of the parent on the terminal meanwhile."""
    return contextlib.redirect_stdout(io.StringIO())
