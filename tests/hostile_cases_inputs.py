"""Cases of the second hostile catalogue (tests/hostile_cases.py): internal errors (odd
TOML, broken saved results) and wrong results (partial outputs, exit codes)."""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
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
    RSCEN,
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
    link,
    outside,
    sock,
    special,
    tune_box,
    w,
)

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
            base = SCEN if old in SCEN else RSCEN
            assert old in base, old
            text = base.replace(old, new, 1)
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
