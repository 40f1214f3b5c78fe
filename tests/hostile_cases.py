"""The cases of the second hostile catalogue (tests/hostile_catalogue.py runs them): links,
FIFOs, sockets and devices where outputs go, special files and huge sizes where inputs
are read, control characters and markup in every string a user gives, odd TOML, broken
saved results, and outputs that must not be left half."""

from __future__ import annotations

import json
import os
import shutil
import socket
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

from hostile_catalogue import Case
from rpfc.report.html import plotly_library_name

ROOT = Path(__file__).resolve().parents[1]
_SCEN = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
SCEN = _SCEN.replace("duration = 100.0", "duration = 0.05").replace(
    'engine = "auto"', 'engine = "python"'
)
# the RPFC flight, for cases on the keys only RPFC reads (switching_matrix, sigma_*)
RSCEN = (
    (ROOT / "scenarios" / "paper-rpfc-condition1.toml")
    .read_text()
    .replace("duration = 100.0", "duration = 0.05")
    .replace('engine = "auto"', 'engine = "python"')
)
LIMITED = (
    (ROOT / "scenarios" / "realistic-limits.toml")
    .read_text()
    .replace('engine = "auto"', 'engine = "python"')
)
DESIGN = (ROOT / "examples" / "double_integrator.toml").read_text()
DC = (ROOT / "examples" / "tuning" / "dc-motor.toml").read_text()
TUNE = (
    (ROOT / "examples" / "tuning" / "dc-motor-pfc.toml")
    .read_text()
    .replace("trials = 60", "trials = 2")
)
CAMPAIGN = (
    'base = "paper-pfc-condition1"\n[grid]\n"simulation.duration" = [0.05]\n'
    '"controller.kind" = ["pfc", "rpfc"]\n'
)
ESC = "\x1b]0;PWN\x07\x1b[2J"
BIDI = "abc\u202edcba\u2066x"
C1 = "x\x9b2Jy"
HTML = "</script><script>alert(1)</script><img src=x onerror=alert(1)>"
JINJA = "{{ 7*7 }}PWN{% raw %}"
TEX = r"a $\frac{ b $x^$ \mathrm{"
CAMPAIGN_KEEP = frozenset({"manifest.json", "chunks", ".rpfc-campaign.lock"})
TUNE_KEEP = frozenset({"study.sqlite3"})


def w(box: Path, name: str, text: str | bytes) -> str:
    p = box / name
    p.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text, encoding="utf-8")
    return name


def fifo(box: Path, name: str) -> str:
    (box / name).parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(box / name)
    return name


def sock(box: Path, name: str) -> str:
    (box / name).parent.mkdir(parents=True, exist_ok=True)
    short = tempfile.mkdtemp(prefix="rpfc-s")  # AF_UNIX paths hold at most ~107 bytes
    s = socket.socket(socket.AF_UNIX)
    s.bind(os.path.join(short, "s"))
    s.close()
    os.replace(os.path.join(short, "s"), box / name)  # a socket file moves like any other
    os.rmdir(short)
    return name


def link(box: Path, name: str, target: str | Path) -> str:
    (box / name).parent.mkdir(parents=True, exist_ok=True)
    (box / name).symlink_to(target)
    return name


def outside(box: Path, name: str = "keep.txt", folder: bool = False) -> Path:
    p = box / "outside" / name
    if folder:
        p.mkdir(exist_ok=True)
    elif not p.exists():
        p.write_text("keep")
    return p


def special(box: Path, name: str, what: str) -> None:
    """``name`` made into ``what``: link, dangling, fifo, socket, dir, devfull, hardlink."""
    p = box / name
    p.parent.mkdir(parents=True, exist_ok=True)
    if what == "link":
        link(box, name, outside(box, "target-" + p.name))
    elif what == "dirlink":
        link(box, name, outside(box, "dir-" + p.name, folder=True))
    elif what == "dangling":
        link(box, name, box / "outside" / ("new-" + p.name))
    elif what == "fifo":
        fifo(box, name)
    elif what == "socket":
        sock(box, name)
    elif what == "dir":
        p.mkdir()
    elif what == "devfull":
        link(box, name, "/dev/full")
    elif what == "hardlink":
        os.link(outside(box, "hard-" + p.name), p)
    else:
        raise ValueError(what)


def tune_box(box: Path, text: str = TUNE, design: str = DC) -> str:
    w(box, "dc-motor.toml", design)
    return w(box, "t.toml", text)


def _unchanged_outside(box: Path, code: int, err: str) -> str | None:
    for p in (box / "outside").iterdir():
        if p.is_file() and p.read_text() != "keep":
            return f"{p.name} outside was changed"
    return None


def _flight_npz(box: Path) -> Path:
    """A real flight archive (cached once per process)."""
    cache = Path(os.environ.get("RPFC_HOSTILE_CACHE", "/tmp")) / f"hostile-flight-{os.getpid()}.npz"
    if not cache.exists():
        import contextlib
        import io

        from rpfc.sim.runner import simulate
        from rpfc.sim.scenario import load_scenario

        src = cache.with_suffix(".toml")
        src.write_text(SCEN)
        with contextlib.redirect_stdout(io.StringIO()):
            simulate(load_scenario(src), engine="python").save(cache)
    dest = box / "f.npz"
    shutil.copy(cache, dest)
    return dest


def _npz_members(box: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(_flight_npz(box)) as z:
        return {n: z.read(n) for n in z.namelist()}


def _rezip(box: Path, members: dict[str, bytes], name: str = "g.npz") -> str:
    with zipfile.ZipFile(box / name, "w") as z:
        for k, v in members.items():
            z.writestr(k, v)
    return name


def _npy(array) -> bytes:  # type: ignore[no-untyped-def]
    import io

    import numpy as np

    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=True)
    return buf.getvalue()


def _campaign_folder(box: Path, rows: list[dict] | None = None, summary=None) -> str:  # type: ignore[no-untyped-def]
    """A campaign folder as ``rpfc view`` reads it (results.parquet, summary.json)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = box / "camp"
    d.mkdir()
    if rows is not None:
        pq.write_table(pa.Table.from_pylist(rows), d / "results.parquet")
    if summary is not None:
        (d / "summary.json").write_text(
            summary if isinstance(summary, str) else json.dumps(summary)
        )
    return "camp"


def json_toml(key: str, value: str) -> str:
    return f"{key} = {json.dumps(value)}\n"


CASES: list[Case] = []


def case(name: str, cls: str, **kw) -> Callable:  # type: ignore[no-untyped-def]
    def deco(build: Callable[[Path], list[str]]) -> Callable[[Path], list[str]]:
        CASES.append(Case(name, cls, build, **kw))
        return build

    return deco


# ----------------------------------------------------------------- escapes and overwrites
# An entry named like an output, inside the output folder: never followed nor replaced.
_SIM_OUT = {"json": "r.json", "csv": "r.csv", "plot": "p.png"}
for _opt, _file in _SIM_OUT.items():
    for _what in ("link", "dangling", "fifo", "socket", "devfull"):

        def _b(box: Path, opt: str = _opt, file: str = _file, what: str = _what) -> list[str]:
            w(box, "s.toml", SCEN)
            special(box, f"out/{file}", what)
            return ["simulate", "s.toml", f"--{opt}", f"out/{file}"]

        CASES.append(Case(f"simulate-{_opt}-{_what}", "escape", _b, expect="refused", quick=True))

for _beside in ("f.npz", "f.csv", "f.units.json", plotly_library_name()):
    for _what in ("link", "dangling", "fifo"):

        def _b(box: Path, beside: str = _beside, what: str = _what) -> list[str]:
            w(box, "s.toml", SCEN)
            special(box, f"out/{beside}", what)
            return ["simulate", "s.toml", "--html", "out/f.html", "--json", "out/r.json"]

        CASES.append(
            Case(f"simulate-html-beside-{_beside}-{_what}", "escape", _b, expect="refused")
        )


@case("simulate-json-hardlink", "escape", expect="accepted", check=_unchanged_outside, quick=True)
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN)
    special(box, "out/r.json", "hardlink")
    return ["simulate", "s.toml", "--json", "out/r.json"]


@case("simulate-json-into-dev-full", "wrong", expect="refused", quick=True)
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN)
    return ["simulate", "s.toml", "--json", "/dev/full"]


@case("simulate-animation-fifo", "hang", expect="refused", quick=True)
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN)
    fifo(box, "out/a.gif")
    return ["simulate", "s.toml", "--animation", "out/a.gif"]


for _file in (
    "compare.json",
    "compare.md",
    "compare.png",
    "compare.html",
    "flights",
    "flights/pfc.npz",
):
    for _what in ("link", "dangling", "fifo", "dirlink"):
        if _what == "dirlink" and "." in _file:
            continue

        def _b(box: Path, file: str = _file, what: str = _what) -> list[str]:
            w(box, "s.toml", SCEN)
            special(box, f"out/{file}", what)
            return ["compare", "s.toml", "--controllers", "pfc", "--out", "out"]

        CASES.append(Case(f"compare-{_file}-{_what}", "escape", _b, expect="refused"))


for _file in (
    "rpfc_controller.c",
    "rpfc_controller.h",
    "Makefile",
    "baremetal",
    "baremetal/main.c",
):
    for _what in ("link", "dangling", "socket", "dirlink"):
        if _what == "dirlink" and "." in _file:
            continue

        def _b(box: Path, file: str = _file, what: str = _what) -> list[str]:
            w(box, "d.toml", DESIGN)
            special(box, f"out/{file}", what)
            return ["export-c", "d.toml", "--out", "out"]

        CASES.append(Case(f"export-{_file}-{_what}", "escape", _b, expect="refused", quick=True))

for _file in ("pareto.csv", "summary.json", "importance.json", "pareto.png", "study.sqlite3"):
    for _what in ("dangling", "fifo", "devfull"):

        def _b(box: Path, file: str = _file, what: str = _what) -> list[str]:
            tune_box(box)
            special(box, f"out/{file}", what)
            return ["tune", "t.toml", "--out", "out"]

        CASES.append(Case(f"tune-{_file}-{_what}", "escape", _b, expect="refused", quick=True))

for _file in ("manifest.json", ".rpfc-campaign.lock", "chunks", "results.parquet", "summary.md"):
    for _what in ("link", "dangling", "fifo"):

        def _b(box: Path, file: str = _file, what: str = _what) -> list[str]:
            w(box, "c.toml", CAMPAIGN)
            special(box, f"out/{file}", what)
            return ["campaign", "c.toml", "--out", "out", "--no-plots"]

        CASES.append(
            Case(
                f"campaign-{_file}-{_what}",
                "escape",
                _b,
                expect="refused",
                keep=CAMPAIGN_KEEP,
                quick=_file in ("manifest.json", ".rpfc-campaign.lock", "chunks"),
            )
        )


@case("campaign-chunk-link", "escape", expect="refused", keep=CAMPAIGN_KEEP)
def _(box: Path) -> list[str]:
    w(box, "c.toml", CAMPAIGN)
    special(box, "out/chunks/chunk-000000.parquet", "link")
    return ["campaign", "c.toml", "--out", "out", "--no-plots"]


for _what in ("link", "dangling", "fifo"):

    @case(f"view-page-{_what}", "escape", expect="refused", quick=True)
    def _(box: Path, what: str = _what) -> list[str]:
        _flight_npz(box)
        special(box, "f.html", what)
        return ["view", "f.npz"]

    @case(f"view-out-{_what}", "escape", expect="refused", quick=True)
    def _(box: Path, what: str = _what) -> list[str]:
        _flight_npz(box)
        special(box, "out/page.html", what)
        return ["view", "f.npz", "--out", "out/page.html"]


@case("view-out-beside-plotly-link", "escape", expect="refused", quick=True)
def _(box: Path) -> list[str]:
    _flight_npz(box)
    special(box, f"out/{plotly_library_name()}", "link")
    return ["view", "f.npz", "--out", "out/page.html"]


@case("design-json-socket", "escape", expect="refused", quick=True)
def _(box: Path) -> list[str]:
    w(box, "d.toml", DESIGN)
    sock(box, "out/d.json")
    return ["design", "d.toml", "--json", "out/d.json"]


@case("reproduce-json-dangling", "escape", expect="refused", deadline=300)
def _(box: Path) -> list[str]:
    special(box, "out/runs.json", "dangling")
    return ["reproduce", "--out", "out", "--json", "out/runs.json", "--engine", "python"]


for _cmd, _argv in {
    "tune": lambda box: [tune_box(box) and "tune", "t.toml", "--out", w(box, "outfile", "x")],
    "export-c": lambda box: ["export-c", w(box, "d.toml", DESIGN), "--out", w(box, "outfile", "x")],
    "compare": lambda box: ["compare", w(box, "s.toml", SCEN), "--out", w(box, "outfile", "x")],
    "reproduce": lambda box: ["reproduce", "--out", w(box, "outfile", "x")],
    "campaign-under-file": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        w(box, "outfile", "x") + "/x",
    ],
    "simulate-under-file": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN),
        "--json",
        w(box, "outfile", "x") + "/r.json",
    ],
    "design-under-proc": lambda box: [
        "design",
        w(box, "d.toml", DESIGN),
        "--json",
        "/proc/self/x/d.json",
    ],
    "export-under-sys": lambda box: ["export-c", w(box, "d.toml", DESIGN), "--out", "/sys/rpfc-x"],
}.items():
    CASES.append(Case(f"out-{_cmd}-is-a-file", "wrong", _argv, expect="refused", quick=True))


@case("long-name-255-accepted", "wrong", expect="accepted", quick=True)
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN)
    return ["simulate", "s.toml", "--json", "out/" + "a" * 250 + ".json"]


@case("long-name-256-refused", "wrong", expect="refused", quick=True)
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN)
    return ["simulate", "s.toml", "--json", "out/" + "a" * 251 + ".json"]


@case("long-export-name", "wrong", quick=True)
def _(box: Path) -> list[str]:
    return ["export-c", w(box, "d.toml", DESIGN), "--out", "out", "--name", "n" * 300]


@case("long-folder-name", "wrong", expect="accepted", quick=True)
def _(box: Path) -> list[str]:
    return ["export-c", w(box, "d.toml", DESIGN), "--out", "o" * 255]


@case("long-scenario-name-compare", "wrong")
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN.replace('name = "paper-pfc-condition1"', 'name = "' + "n" * 400 + '"'))
    return ["compare", "s.toml", "--controllers", "pfc", "--out", "out"]


@case("campaign-name-dotdot", "escape", keep=CAMPAIGN_KEEP, quick=True)
def _(box: Path) -> list[str]:
    w(box, "c.toml", 'name = "../../../escaped"\n' + CAMPAIGN.replace("0.05", "0.01"))
    return ["campaign", "c.toml", "--no-plots"]


@case("campaign-name-slash-esc", "injection", keep=CAMPAIGN_KEEP, quick=True)
def _(box: Path) -> list[str]:
    w(box, "c.toml", json_toml("name", "a/" + ESC) + "seed = -1\n" + CAMPAIGN)
    return ["campaign", "c.toml", "--no-plots"]


@case("compare-scenario-name-dotdot", "escape")
def _(box: Path) -> list[str]:
    w(box, "s.toml", SCEN.replace('name = "paper-pfc-condition1"', 'name = "../../../x"'))
    return ["compare", "s.toml", "--controllers", "pfc", "--out", "out"]


@case("tune-name-dotdot", "escape", keep=TUNE_KEEP)
def _(box: Path) -> list[str]:
    return [
        "tune",
        tune_box(box, 'name = "../../../x"\n' + TUNE.replace('name = "dc-motor-pfc"\n', "")),
        "--out",
        "out",
    ]


# the other cases, appended to CASES in this order
import hostile_cases_hangs  # noqa: E402, F401
import hostile_cases_inputs  # noqa: E402, F401
