"""Cases of the second hostile catalogue (tests/hostile_cases.py): hangs (special files
where inputs are read, huge sizes) and terminal or markup injection."""

from __future__ import annotations

import json
import os
from pathlib import Path

from hostile_cases import (  # noqa: F401
    BIDI,
    C1,
    CAMPAIGN,
    CAMPAIGN_KEEP,
    CASES,
    DC,
    DESIGN,
    ESC,
    HTML,
    JINJA,
    LIMITED,
    ROOT,
    SCEN,
    TEX,
    TUNE,
    TUNE_KEEP,
    Case,
    _campaign_folder,
    _flight_npz,
    _npy,
    _npz_members,
    _rezip,
    _unchanged_outside,
    case,
    fifo,
    json_toml,
    link,
    outside,
    sock,
    special,
    tune_box,
    w,
)

# ------------------------------------------------------------------------------ hangs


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
