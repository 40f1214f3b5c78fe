"""The cases of the second hostile catalogue (tests/hostile_catalogue.py runs them): links,
FIFOs, sockets and devices where outputs go, special files and huge sizes where inputs
are read, control characters and markup in every string a user gives, odd TOML, broken
saved results, and outputs that must not be left half."""

from __future__ import annotations

import json
import os
import shutil
import socket
import zipfile
from collections.abc import Callable
from pathlib import Path

from hostile_catalogue import Case

ROOT = Path(__file__).resolve().parents[1]
_SCEN = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
SCEN = _SCEN.replace("duration = 100.0", "duration = 0.05").replace(
    'engine = "auto"', 'engine = "python"'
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
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(box / name))
    s.close()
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

for _beside in ("f.npz", "f.csv", "f.units.json", "plotly-7.2.0.min.js"):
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
    special(box, "out/plotly-7.2.0.min.js", "link")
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


# ------------------------------------------------------------------------------ hangs
def json_toml(key: str, value: str) -> str:
    return f"{key} = {json.dumps(value)}\n"


for _cmd, _build in {
    "simulate": lambda box: ["simulate", fifo(box, "s.toml")],
    "compare": lambda box: ["compare", fifo(box, "s.toml")],
    "design": lambda box: ["design", fifo(box, "d.toml")],
    "export-c": lambda box: ["export-c", fifo(box, "d.toml"), "--out", "out"],
    "tune": lambda box: ["tune", fifo(box, "t.toml"), "--out", "out"],
    "tune-design": lambda box: [
        "tune",
        w(box, "t.toml", TUNE) and fifo(box, "dc-motor.toml") and "t.toml",
        "--out",
        "out",
    ],
    "tune-scenario": lambda box: [
        "tune",
        w(box, "t.toml", TUNE.replace('design = "dc-motor.toml"', 'scenario = "s.toml"'))
        and fifo(box, "s.toml")
        and "t.toml",
        "--out",
        "out",
    ],
    "campaign": lambda box: ["campaign", fifo(box, "c.toml"), "--out", "out"],
    "campaign-base": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN.replace('"paper-pfc-condition1"', '"s.toml"'))
        and fifo(box, "s.toml")
        and "c.toml",
        "--out",
        "out",
    ],
    "view-npz": lambda box: ["view", fifo(box, "f.npz")],
    "view-summary": lambda box: ["view", fifo(box, "camp/summary.json") and "camp"],
    "view-parquet": lambda box: ["view", fifo(box, "camp/results.parquet") and "camp"],
    "view-compare-json": lambda box: ["view", fifo(box, "cmp/compare.json") and "cmp"],
    "simulate-devzero-design": lambda box: ["simulate", "/dev/zero"],
    "tune-devzero-design": lambda box: [
        "tune",
        w(box, "t.toml", TUNE.replace('"dc-motor.toml"', '"/dev/zero"')),
        "--out",
        "out",
    ],
    "campaign-devurandom-base": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN.replace('"paper-pfc-condition1"', '"/dev/urandom"')),
        "--out",
        "out",
    ],
    "view-devzero": lambda box: ["view", "/dev/zero"],
    "tune-dir": lambda box: ["tune", (box / "t.toml").mkdir() or "t.toml"],
    "compare-dir": lambda box: ["compare", (box / "s.toml").mkdir() or "s.toml"],
    "view-dir-empty": lambda box: ["view", (box / "empty").mkdir() or "empty"],
}.items():
    CASES.append(Case(f"fifo-{_cmd}", "hang", _build, expect="refused", quick=True, deadline=30))


@case("campaign-resume-fifo-chunk", "hang", expect="refused", keep=CAMPAIGN_KEEP, deadline=120)
def _(box: Path) -> list[str]:
    import subprocess
    import sys

    w(box, "c.toml", CAMPAIGN)
    # in a process of its own: the runner forks, and a process that ran the compiled
    # kernels (GNU OpenMP) must not fork
    code = "from rpfc.cli import main; main(['campaign', 'c.toml', '--out', 'out', '--no-plots'])"
    subprocess.run([sys.executable, "-c", code], cwd=box, capture_output=True, check=True)
    chunk = box / "out" / "chunks" / "chunk-000000.parquet"
    chunk.unlink()
    os.mkfifo(chunk)
    for name in ("results.parquet", "results.csv", "summary.json", "summary.md"):
        (box / "out" / name).unlink(missing_ok=True)
    return ["campaign", "c.toml", "--out", "out", "--no-plots", "--resume"]


_BIG = 10**12
for _name, _build in {
    "tune-cli-trials": lambda box: ["tune", tune_box(box), "--out", "out", "--trials", str(_BIG)],
    "tune-file-trials": lambda box: [
        "tune",
        tune_box(box, TUNE.replace("trials = 2", f"trials = {_BIG}")),
        "--out",
        "out",
    ],
    "tune-batch": lambda box: [
        "tune",
        tune_box(box, TUNE.replace("batch = 4", f"batch = {_BIG}")),
        "--out",
        "out",
    ],
    "tune-workers": lambda box: ["tune", tune_box(box), "--out", "out", "--workers", str(10**7)],
    "tune-horizon-space": lambda box: [
        "tune",
        tune_box(
            box,
            TUNE.replace(
                '{low = 0.01, high = 0.5, unit = "s"}',
                f'{{low = 1, high = {_BIG}, unit = "samples"}}',
            ),
        ),
        "--out",
        "out",
    ],
    "tune-design-duration": lambda box: [
        "tune",
        tune_box(box, design=DC.replace("duration = 3.0", "duration = 1e9")),
        "--out",
        "out",
    ],
    "campaign-draws": lambda box: [
        "campaign",
        w(
            box,
            "c.toml",
            CAMPAIGN + f"[random]\ndraws = {_BIG}\n" + '"vehicle.mass" = {uniform = [0.4, 0.6]}\n',
        ),
        "--out",
        "out",
    ],
    "campaign-grid-product": lambda box: [
        "campaign",
        w(
            box,
            "c.toml",
            CAMPAIGN
            + "".join(f'"vehicle.mass{""}" = {list(range(1, 2))}\n' for _ in range(0))
            + "condition = [1, 2, 3]\n"
            + '"disturbance.scale" = '
            + str([i / 10 for i in range(2000)])
            + "\n"
            + '"simulation.dt" = '
            + str([0.01 + i * 1e-6 for i in range(2000)])
            + "\n",
        ),
        "--out",
        "out",
    ],
    "campaign-chunk-size": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        "out",
        "--chunk-size",
        str(10**15),
    ],
    "campaign-workers": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        "out",
        "--workers",
        str(10**6),
    ],
    "campaign-threads": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        "out",
        "--threads",
        str(10**6),
    ],
    "campaign-dask-local": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        "out",
        "--dask-local",
        str(10**6),
    ],
    "campaign-duration-grid": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN.replace("[0.05]", "[1e7]")),
        "--out",
        "out",
    ],
    "simulate-dt-tiny": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN.replace("dt = 0.01", "dt = 1e-12")),
    ],
    "simulate-duration-huge-int": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN.replace("duration = 0.05", f"duration = {10**30}")),
    ],
    "simulate-points-huge": lambda box: [
        "simulate",
        w(
            box,
            "s.toml",
            SCEN.replace(
                "coincidence_points = [80, 90, 150]", f"coincidence_points = [80, 90, {2**62}]"
            ),
        ),
    ],
    "simulate-mpc-horizon": lambda box: [
        "simulate",
        w(
            box,
            "s.toml",
            SCEN.replace(
                'kind = "pfc"\n\n[controller.translational]',
                f'kind = "mpc"\n\n[controller.translational]\nhorizon = {10**9}',
            ),
        ),
    ],
    "simulate-turbulence-long": lambda box: [
        "simulate",
        w(
            box,
            "s.toml",
            SCEN.replace("duration = 0.05", "duration = 1e8") + '[wind]\nturbulence = "moderate"\n',
        ),
    ],
    "simulate-gust-length": lambda box: [
        "simulate",
        w(
            box,
            "s.toml",
            SCEN + "[[wind.gusts]]\nstart = 0.0\nlength = 1e300\namplitude = [1.0, 0.0, 0.0]\n",
        ),
    ],
    "design-points-huge": lambda box: [
        "design",
        w(box, "d.toml", DESIGN.replace("[80, 90, 150]", "[80, 90, 1000000000]")),
    ],
    "design-times-huge": lambda box: [
        "design",
        w(
            box,
            "d.toml",
            DESIGN.replace(
                "coincidence_points = [80, 90, 150]", "coincidence_times = [0.8, 0.9, 1e9]"
            ),
        ),
    ],
    "design-sim-duration": lambda box: [
        "simulate",
        w(box, "d.toml", DESIGN.replace("duration = 6.0", "duration = 1e12")),
    ],
    "design-sim-duration-64M": lambda box: [
        "simulate",
        w(box, "d.toml", DESIGN.replace("duration = 6.0", "duration = 2e5")),
    ],
    "export-points-huge": lambda box: [
        "export-c",
        w(box, "d.toml", DESIGN.replace("[100, 110, 200]", f"[100, 110, {10**10}]")),
        "--out",
        "out",
    ],
    "compare-monte-carlo": lambda box: [
        "compare",
        w(box, "s.toml", SCEN),
        "--monte-carlo",
        str(_BIG),
        "--out",
        "out",
    ],
    "budget-huge": lambda box: ["--memory-budget", "1e400", "simulate", w(box, "s.toml", SCEN)],
    "budget-tiny": lambda box: ["--memory-budget", "1", "simulate", w(box, "s.toml", SCEN)],
    "connect-timeout-inf": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        "out",
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--connect-timeout",
        "inf",
    ],
    "worker-wait-huge": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        "out",
        "--worker-wait",
        "1e300",
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--connect-timeout",
        "1",
    ],
}.items():
    CASES.append(
        Case(
            f"size-{_name}",
            "hang",
            _build,
            quick=not _name.startswith(("campaign-draws", "connect", "worker")),
            keep=CAMPAIGN_KEEP | TUNE_KEEP,
            deadline=240 if _name.endswith(("workers", "dask-local")) else 60,  # spawn
            budget="64M" if _name.endswith("64M") else None,
        )
    )


# ------------------------------------------------------------------------ injection
for _label, _text in {"esc": ESC, "bidi": BIDI, "c1": C1}.items():
    for _name, _build in {
        "simulate-name": lambda box, t=_text: [
            "simulate",
            w(box, "s.toml", SCEN.replace('"paper-pfc-condition1"', json.dumps(t))),
        ],
        "simulate-engine-value": lambda box, t=_text: [
            "simulate",
            w(box, "s.toml", SCEN.replace('engine = "python"', f"engine = {json.dumps(t)}")),
        ],
        "design-kind-value": lambda box, t=_text: [
            "design",
            w(box, "d.toml", DESIGN.replace('kind = "rpfc"', f"kind = {json.dumps(t)}")),
        ],
        "design-unknown-key": lambda box, t=_text: [
            "design",
            w(box, "d.toml", DESIGN + f"{json.dumps(t)} = 1\n"),
        ],
        "campaign-grid-key": lambda box, t=_text: [
            "campaign",
            w(box, "c.toml", CAMPAIGN + f"{json.dumps(t)} = [1]\n"),
            "--out",
            "out",
        ],
        "campaign-cell": lambda box, t=_text: [
            "campaign",
            w(box, "c.toml", CAMPAIGN.replace('["pfc", "rpfc"]', json.dumps(["pfc", t]))),
            "--out",
            "out",
        ],
        "tune-objective": lambda box, t=_text: [
            "tune",
            tune_box(box, TUNE.replace('"effort"', json.dumps(t))),
            "--out",
            "out",
        ],
        "tune-space-key": lambda box, t=_text: [
            "tune",
            tune_box(box, TUNE.replace("point_spread =", f"{json.dumps(t)} =")),
            "--out",
            "out",
        ],
        "file-name": lambda box, t=_text: ["design", f"missing{t}.toml"],
        "folder-name": lambda box, t=_text: [
            "export-c",
            w(box, "d.toml", DESIGN),
            "--out",
            w(box, "x", "") + f"/{t}",
        ],
        "out-folder-name": lambda box, t=_text: [
            "simulate",
            w(box, "s.toml", SCEN),
            "--json",
            f"out{t}/r.json",
        ],
        "argparse-controllers": lambda box, t=_text: [
            "compare",
            w(box, "s.toml", SCEN),
            "--controllers",
            t,
        ],
        "argparse-precision": lambda box, t=_text: [
            "export-c",
            w(box, "d.toml", DESIGN),
            "--out",
            "out",
            "--precision",
            t,
        ],
        "argparse-command": lambda box, t=_text: [t],
        "memory-budget": lambda box, t=_text: ["--memory-budget", t, "schema", "scenario"],
        "schema-kind": lambda box, t=_text: ["schema", t],
        "reproduce-variant": lambda box, t=_text: ["reproduce", "--variant", t, "--out", "out"],
        "scheduler": lambda box, t=_text: ["tune", tune_box(box), "--out", "out", "--scheduler", t],
        "view-npz-name": lambda box, t=_text: ["view", w(box, f"f{t}.npz", b"PK\x03\x04junk")],
        "description": lambda box, t=_text: [
            "simulate",
            w(
                box,
                "s.toml",
                SCEN.replace('description = "', f"description = {json.dumps(t)[:-1]}"),
            ),
        ],
    }.items():
        CASES.append(
            Case(
                f"inject-{_label}-{_name}",
                "injection",
                _build,
                quick=_name not in ("campaign-cell",),
                keep=CAMPAIGN_KEEP,
                deadline=60,
            )
        )

for _label, _text in {"html": HTML, "jinja": JINJA, "tex": TEX}.items():
    _q = json.dumps(_text)

    @case(f"markup-{_label}-simulate-html", "injection")
    def _(box: Path, q: str = _q) -> list[str]:
        w(
            box,
            "s.toml",
            SCEN.replace('"paper-pfc-condition1"', q).replace(
                'description = "', f"description = {q[:-1]}"
            ),
        )
        return ["simulate", "s.toml", "--html", "out/f.html", "--plot", "out/p.png"]

    @case(f"markup-{_label}-compare", "injection")
    def _(box: Path, q: str = _q) -> list[str]:
        w(box, "s.toml", SCEN.replace('"paper-pfc-condition1"', q))
        return ["compare", "s.toml", "--controllers", "pfc,rpfc", "--out", "out"]

    @case(f"markup-{_label}-tune", "injection", keep=TUNE_KEEP)
    def _(box: Path, q: str = _q) -> list[str]:
        return [
            "tune",
            tune_box(
                box,
                TUNE.replace('"dc-motor-pfc"', q).replace(
                    'description = "', f"description = {q[:-1]}"
                ),
            ),
            "--out",
            "out",
        ]

    @case(f"markup-{_label}-campaign", "injection", keep=CAMPAIGN_KEEP, deadline=240)
    def _(box: Path, q: str = _q) -> list[str]:
        w(box, "c.toml", f"name = {q}\ndescription = {q}\n" + CAMPAIGN)
        return ["campaign", "c.toml", "--out", "out"]

    @case(f"markup-{_label}-design-plot", "injection", quick=True)
    def _(box: Path, t: str = _text) -> list[str]:
        return [
            "simulate",
            w(box, "d" + t.replace("/", "_") + ".toml", DESIGN),
            "--plot",
            "out/p.png",
        ]

    @case(f"markup-{_label}-view-campaign-status", "injection", quick=True)
    def _(box: Path, t: str = _text) -> list[str]:
        rows = [{"run": 0, "controller": t, "status": t, "ise_x": 1.0}]
        return [
            "view",
            _campaign_folder(box, rows, {"name": t, "description": t, "controllers": {}}),
        ]


# ------------------------------------------------------------------- internal errors
_ODD_TOML = {
    "date": ("duration = 0.05", "duration = 1979-05-27"),
    "datetime": ("duration = 0.05", "duration = 1979-05-27T07:32:00Z"),
    "time": ("dt = 0.01", "dt = 07:32:00"),
    "array-of-tables": ("[simulation]", "[[simulation]]"),
    "neg-zero": ("duration = 0.05", "duration = -0.0"),
    "nan-string": ("duration = 0.05", 'duration = "nan"'),
    "inf-string": ("mass = 0.5", 'mass = "inf"'),
    "huge-int-mass": ("mass = 0.5", f"mass = {10**300}"),
    "huge-int-overflow": ("mass = 0.5", "mass = 9223372036854775807"),
    "unicode-key": ("mass = 0.5", "masse\u0301 = 0.5"),
    "bool-list": ("inertia = [0.008, 0.009, 0.015]", "inertia = [true, false, true]"),
    "nested-list": ("inertia = [0.008, 0.009, 0.015]", "inertia = [[0.008], [0.009], [0.015]]"),
    "mixed-list": ("inertia = [0.008, 0.009, 0.015]", 'inertia = [0.008, "a", {x = 1}]'),
    "points-float": ("coincidence_points = [80, 90, 150]", "coincidence_points = [80.5, 90, 150]"),
    "points-zero": ("coincidence_points = [80, 90, 150]", "coincidence_points = [0, 0, 0]"),
    "points-empty": ("coincidence_points = [80, 90, 150]", "coincidence_points = []"),
    "points-neg": ("coincidence_points = [80, 90, 150]", "coincidence_points = [-80, 90, 150]"),
    "matrix-ragged": (
        "switching_matrix = [[1.0, 0.0, 0.0, 10.0, 0.0, 0.0], [",
        "switching_matrix = [[1.0], [",
    ),
    "matrix-inf": ("[[1.0, 0.0, 0.0, 10.0, 0.0, 0.0],", "[[1e999, 0.0, 0.0, 10.0, 0.0, 0.0],"),
    "table-for-number": ("time_constant = 0.2", "time_constant = {value = 0.2}"),
    "kind-int": ('kind = "pfc"', "kind = 3"),
    "command-kind-unknown": ('kind = "paper"', 'kind = "paper\\u0000"'),
    "disturbance-frame": ('frame = "body"', 'frame = ["body"]'),
    "gravity-tiny": ("gravity = 9.80665", "gravity = 5e-324"),
    "lift-zero": ("lift_coefficient = 5e-06", "lift_coefficient = 0.0"),
    "deep-dotted": ("[vehicle]", "[" + ".".join(["v"] * 400) + "]\n[vehicle]"),
    "deep-inline": ("mass = 0.5", "mass = 0.5\nx = " + "{a = " * 3000 + "1" + "}" * 3000),
    "deep-array": ("mass = 0.5", "mass = 0.5\nx = " + "[" * 3000 + "]" * 3000),
    "empty-key": ("mass = 0.5", 'mass = 0.5\n"" = 1'),
}
for _name, (_old, _new) in _ODD_TOML.items():
    for _cmd in (
        ("simulate", "export-c")
        if _name in ("matrix-inf", "points-zero", "gravity-tiny")
        else ("simulate",)
    ):

        def _b(box: Path, old: str = _old, new: str = _new, cmd: str = _cmd) -> list[str]:
            assert old in SCEN, old
            text = SCEN.replace(old, new, 1)
            w(box, "s.toml", text)
            extra = ["--flight-controller", "--out", "out"] if cmd == "export-c" else []
            return [cmd, "s.toml", *extra]

        CASES.append(Case(f"toml-{_name}-{_cmd}", "internal", _b, quick=True))

_RAW = {
    "bom": "\ufeff" + SCEN,
    "crlf": SCEN.replace("\n", "\r\n"),
    "cr-only": SCEN.replace("\n", "\r"),
    "nul": SCEN + "\x00",
    "latin1": SCEN.encode("utf-8") + b"# \xe9\n",
    "utf16": SCEN.encode("utf-16"),
    "empty": "",
    "only-comment": "# nothing\n",
    "huge-string": SCEN + 'note = "' + "x" * (15 * 1024**2) + '"\n',
    "big-int-5000-digits": SCEN.replace("mass = 0.5", "mass = " + "9" * 5000),
}
for _name, _text in _RAW.items():
    # an empty scenario is the paper's 100 s flight: not a hostile input
    commands = (
        ("design", "campaign", "tune")
        if _name in ("empty", "only-comment")
        else ("simulate", "design", "campaign", "tune")
    )
    for _cmd in commands:

        def _b(box: Path, text: str | bytes = _text, cmd: str = _cmd) -> list[str]:
            if cmd == "design":
                text = text.replace(SCEN, DESIGN) if isinstance(text, str) else text
                return ["design", w(box, "d.toml", text)]
            if cmd == "campaign":
                text = text.replace(SCEN, CAMPAIGN) if isinstance(text, str) else text
                return ["campaign", w(box, "c.toml", text), "--out", "out"]
            if cmd == "tune":
                text = text.replace(SCEN, TUNE) if isinstance(text, str) else text
                tune_box(box)
                return ["tune", w(box, "t.toml", text), "--out", "out"]
            return ["simulate", w(box, "s.toml", text)]

        CASES.append(
            Case(
                f"raw-{_name}-{_cmd}",
                "internal",
                _b,
                quick=_cmd != "campaign" or _name != "crlf",
                keep=CAMPAIGN_KEEP | TUNE_KEEP,
            )
        )


def _npz_case(name: str, edit: Callable[[dict[str, bytes]], dict[str, bytes] | bytes]) -> None:
    def _b(box: Path) -> list[str]:
        members = _npz_members(box)
        got = edit(members)
        if isinstance(got, bytes):
            return ["view", w(box, "g.npz", got)]
        return ["view", _rezip(box, got)]

    CASES.append(Case(f"npz-{name}", "internal", _b, quick=True))


def _first(m: dict[str, bytes]) -> str:
    return sorted(m)[0]


_npz_case("empty-zip", lambda m: {})
_npz_case("not-npy-member", lambda m: {**m, "junk.npy": b"not an npy"})
_npz_case("non-npy-name", lambda m: {**m, "readme.txt": b"hello"})
_npz_case("zero-bytes", lambda m: b"")
_npz_case("gzip-not-zip", lambda m: b"\x1f\x8b\x08\x00" + b"\x00" * 100)
_npz_case("truncated-half", lambda m: open_bytes(m)[: len(open_bytes(m)) // 2])
_npz_case(
    "pickled-object",
    lambda m: {**m, _first(m): _npy(__import__("numpy").array([{"a": 1}], dtype=object))},
)
_npz_case(
    "meta-object",
    lambda m: {
        **m,
        **{k: _npy(__import__("numpy").array([object()], dtype=object)) for k in m if "meta" in k},
    },
)
_npz_case(
    "meta-json-list",
    lambda m: {**m, **{k: _npy(__import__("numpy").array("[1, 2]")) for k in m if "meta" in k}},
)
_npz_case(
    "meta-json-deep",
    lambda m: {
        **m,
        **{
            k: _npy(__import__("numpy").array("[" * 100000 + "]" * 100000))
            for k in m
            if "meta" in k
        },
    },
)
_npz_case(
    "meta-json-nan",
    lambda m: {
        **m,
        **{k: _npy(__import__("numpy").array('{"dt": NaN}')) for k in m if "meta" in k},
    },
)
_npz_case("array-2d-to-1d", lambda m: {**m, _first(m): _npy(__import__("numpy").zeros(3))})
_npz_case(
    "array-complex",
    lambda m: {
        k: _npy(__import__("numpy").zeros(5, dtype=complex)) if k != _first(m) else v
        for k, v in m.items()
    },
)
_npz_case(
    "arrays-empty",
    lambda m: {
        k: (_npy(__import__("numpy").zeros((0,))) if "meta" not in k else v) for k, v in m.items()
    },
)
_npz_case(
    "arrays-strings",
    lambda m: {
        k: (_npy(__import__("numpy").array(["a", "b"])) if "meta" not in k else v)
        for k, v in m.items()
    },
)
_npz_case(
    "fortran-huge-header",
    lambda m: {
        **m,
        _first(m): b"\x93NUMPY\x01\x00\xff\xff"
        + b"{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }"
        + b" " * 100,
    },
)


def open_bytes(m: dict[str, bytes]) -> bytes:
    import io

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for k, v in m.items():
            z.writestr(k, v)
    return buf.getvalue()


_GOOD_ROW = {"run": 0, "controller": "pfc", "status": "ok", "ise_x": 1.0}
for _name, _folder in {
    "parquet-garbage": lambda box: (
        (w(box, "camp/results.parquet", b"PAR1garbagePAR1"), w(box, "camp/summary.json", "{}"))
        and "camp"
    ),
    "parquet-empty-file": lambda box: (
        (w(box, "camp/results.parquet", b""), w(box, "camp/summary.json", "{}")) and "camp"
    ),
    "parquet-no-columns": lambda box: _campaign_folder(box, [{"x": 1}], {}),
    "parquet-status-int": lambda box: _campaign_folder(box, [{**_GOOD_ROW, "status": 7}], {}),
    "parquet-status-bogus": lambda box: _campaign_folder(
        box, [{**_GOOD_ROW, "status": "bogus"}], {}
    ),
    "parquet-ise-string": lambda box: _campaign_folder(box, [{**_GOOD_ROW, "ise_x": "big"}], {}),
    "parquet-ise-inf": lambda box: _campaign_folder(
        box, [{**_GOOD_ROW, "ise_x": float("inf")}], {}
    ),
    "summary-list": lambda box: _campaign_folder(box, [_GOOD_ROW], "[1, 2, 3]"),
    "summary-deep": lambda box: _campaign_folder(box, [_GOOD_ROW], "[" * 100000 + "]" * 100000),
    "summary-nan": lambda box: _campaign_folder(box, [_GOOD_ROW], '{"name": NaN}'),
    "summary-bom": lambda box: _campaign_folder(box, [_GOOD_ROW], "\ufeff{}"),
    "summary-truncated": lambda box: _campaign_folder(box, [_GOOD_ROW], '{"name": "x", "contr'),
    "summary-controllers-list": lambda box: _campaign_folder(
        box, [_GOOD_ROW], '{"controllers": [1, 2]}'
    ),
    "summary-huge-int": lambda box: _campaign_folder(
        box, [_GOOD_ROW], '{"runs": ' + "9" * 5000 + "}"
    ),
    "manifest-only": lambda box: w(box, "camp/manifest.json", '{"version": "x"}') and "camp",
    "compare-json-garbage": lambda box: w(box, "cmp/compare.json", "{not json") and "cmp",
    "compare-json-list": lambda box: w(box, "cmp/compare.json", "[]") and "cmp",
    "compare-json-runs-wrong": lambda box: (
        w(box, "cmp/compare.json", '{"runs": {"a": 1}, "scenario": 3}') and "cmp"
    ),
    "compare-flights-missing": lambda box: (
        w(
            box,
            "cmp/compare.json",
            json.dumps({"scenario": "s", "controllers": ["pfc"], "runs": [{"controller": "pfc"}]}),
        )
        and "cmp"
    ),
    "reproduce-runs-garbage": lambda box: (
        (w(box, "rep/runs.json", '{"runs": 5}'), w(box, "rep/table5.md", "x")) and "rep"
    ),
    "reproduce-runs-truncated": lambda box: (
        (w(box, "rep/runs.json", '{"runs": [{"name": '), w(box, "rep/table5.md", "x")) and "rep"
    ),
}.items():
    CASES.append(Case(f"view-{_name}", "internal", _folder, quick=True))


@case("scheduler-garbage-campaign", "internal", expect="refused", quick=True, keep=CAMPAIGN_KEEP)
def _(box: Path) -> list[str]:
    return ["campaign", w(box, "c.toml", CAMPAIGN), "--out", "out", "--scheduler", "::::[]"]


@case("scheduler-garbage-tune", "internal", expect="refused", quick=True, keep=TUNE_KEEP)
def _(box: Path) -> list[str]:
    return ["tune", tune_box(box), "--out", "out", "--scheduler", "tcp://[::1"]


# -------------------------------------------------------------- wrong results: partial
for _name, _build in {
    "simulate-json-then-fifo-plot": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN),
        "--json",
        "out/r.json",
        "--plot",
        fifo(box, "out/p.png"),
    ],
    "simulate-csv-dir": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN),
        "--json",
        "out/r.json",
        "--csv",
        (box / "out" / "r.csv").mkdir(parents=True) or "out/r.csv",
    ],
    "simulate-html-then-bad-animation": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN),
        "--html",
        "out/f.html",
        "--animation",
        "out/a.avi",
    ],
    "simulate-json-and-devnull": lambda box: [
        "simulate",
        w(box, "s.toml", SCEN),
        "--json",
        "out/r.json",
        "--csv",
        "/dev/null",
    ],
    "design-json-then-fail": lambda box: [
        "design",
        w(box, "d.toml", DESIGN.replace("dt = 0.01", "dt = -1")),
        "--json",
        "out/d.json",
    ],
    "export-float-overflow": lambda box: [
        "export-c",
        w(box, "d.toml", DESIGN.replace("time_constant = 0.2", "time_constant = 1e-300")),
        "--out",
        "out",
        "--precision",
        "float",
    ],
    "export-float-underflow": lambda box: [
        "export-c",
        w(
            box,
            "d.toml",
            DESIGN.replace(
                "switching_matrix = [[1.0, 10.0]]", "switching_matrix = [[1e-60, 1e-59]]"
            ),
        ),
        "--out",
        "out",
        "--precision",
        "float",
    ],
    "compare-bad-kind-after": lambda box: [
        "compare",
        w(box, "s.toml", SCEN),
        "--controllers",
        "pfc,nope",
        "--out",
        "out",
        "--json",
        "out/c.json",
    ],
    "compare-json-is-dir": lambda box: [
        "compare",
        w(box, "s.toml", SCEN),
        "--controllers",
        "pfc",
        "--out",
        "out",
        "--json",
        (box / "jd").mkdir() or "jd",
    ],
    "tune-png-dir": lambda box: [
        "tune",
        tune_box(box),
        "--out",
        (box / "out" / "pareto.png").mkdir(parents=True) or "out",
    ],
    "tune-bad-bound": lambda box: [
        "tune",
        tune_box(box, TUNE.replace("low = 1.0, high = 3.0", "low = 3.0, high = 1.0")),
        "--out",
        "out",
    ],
    "campaign-bad-cell": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN.replace('["pfc", "rpfc"]', '["pfc", "nope"]')),
        "--out",
        "out",
    ],
    "campaign-summary-dir": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN),
        "--out",
        (box / "out" / "summary.json").mkdir(parents=True) or "out",
        "--no-plots",
    ],
    "reproduce-json-dir": lambda box: [
        "reproduce",
        "--out",
        "out",
        "--json",
        (box / "jd").mkdir() or "jd",
    ],
    "view-out-dir": lambda box: [
        "view",
        str(_flight_npz(box).name),
        "--out",
        (box / "pd").mkdir() or "pd",
    ],
    "view-animation-bad": lambda box: [
        "view",
        str(_flight_npz(box).name),
        "--animation",
        "out/a.xyz",
    ],
}.items():
    CASES.append(
        Case(
            f"partial-{_name}",
            "wrong",
            _build,
            quick=_name.startswith(
                (
                    "simulate-csv",
                    "simulate-json-and",
                    "design",
                    "export",
                    "compare-bad",
                    "tune-bad",
                    "view",
                )
            ),
            keep=CAMPAIGN_KEEP | TUNE_KEEP,
            deadline=240,
        )
    )


def _c_is_finite(box: Path, code: int, err: str) -> str | None:
    """No gain of the exported C is an infinity or a NaN (comments aside)."""
    import re

    for p in sorted((box / "out").glob("*.[ch]")) if (box / "out").exists() else []:
        text = re.sub(r"/\*.*?\*/|//[^\n]*", "", p.read_text(), flags=re.S)
        hit = re.search(r"\b(inf|nan|INFINITY|NAN|HUGE_VAL)\b|inf\.0f", text, flags=re.I)
        if hit:
            return f"{p.name} holds {hit.group()}"
    return None


CASES.append(
    Case(
        "export-runtime-gains-overflow",
        "wrong",
        lambda box: [
            "export-c",
            w(box, "d.toml", DESIGN.replace("time_constant = 0.2", "time_constant = 1e-300")),
            "--out",
            "out",
            "--precision",
            "float",
            "--runtime-gains",
        ],
        quick=True,
        check=_c_is_finite,
    )
)

# exit codes of special inputs in the commands the earlier catalogue left out
for _cmd, _build in {
    "tune-devzero": lambda box: ["tune", "/dev/zero", "--out", "out"],
    "compare-devzero": lambda box: ["compare", "/dev/zero"],
    "view-devnull": lambda box: ["view", "/dev/null"],
    "simulate-proc": lambda box: ["simulate", "/proc/self/status"],
    "design-socket": lambda box: ["design", sock(box, "d.toml")],
    "campaign-base-dir": lambda box: [
        "campaign",
        w(box, "c.toml", CAMPAIGN.replace('"paper-pfc-condition1"', '"bd"'))
        if not (box / "bd").mkdir()
        else "",
        "--out",
        "out",
    ],
    "tune-design-dir": lambda box: [
        "tune",
        w(box, "t.toml", TUNE) if not (box / "dc-motor.toml").mkdir() else "",
        "--out",
        "out",
    ],
    "tune-design-link-fifo": lambda box: [
        "tune",
        w(box, "t.toml", TUNE)
        and fifo(box, "real.fifo")
        and link(box, "dc-motor.toml", "real.fifo")
        and "t.toml",
        "--out",
        "out",
    ],
}.items():
    CASES.append(
        Case(
            f"input-{_cmd}",
            "wrong",
            _build,
            expect="refused",
            quick=True,
            deadline=30,
            check=lambda box, code, err: None if code == 2 else f"exit {code}, not 2",
        )
    )
