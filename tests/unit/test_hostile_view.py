"""``rpfc view`` and the input reader on hostile saved results and special files: every
malformed, truncated or edited archive, table or summary ends in exit 2 and one line
naming the file (never a traceback, never an internal error); an archive that inflates
past the memory budget is refused before it is decompressed; a FIFO, a device or a folder
given as an input is refused at once."""

from __future__ import annotations

import io
import json
import os
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hostile import ROOT, assert_one_line, run_cli

SCENARIO = (ROOT / "scenarios" / "paper-pfc-condition1.toml").read_text()
SHORT_SCENARIO = SCENARIO.replace("duration = 100.0", "duration = 0.05")


@pytest.fixture(scope="module")
def flight_npz(tmp_path_factory) -> bytes:
    """The bytes of a real flight archive (0.05 s, Python engine)."""
    from rpfc.sim.runner import simulate
    from rpfc.sim.scenario import load_scenario

    d = tmp_path_factory.mktemp("flight")
    (d / "s.toml").write_text(SHORT_SCENARIO)
    return simulate(load_scenario(d / "s.toml"), engine="python").save(d / "f.npz").read_bytes()


def _arrays(raw: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(raw)) as z:
        return {k: z[k] for k in z.files}


def _npz(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def _edit_meta(raw: bytes, **changes) -> bytes:
    arrays = _arrays(raw)
    meta = json.loads(str(arrays["meta"]))
    meta.update(changes)
    arrays["meta"] = np.array(json.dumps(meta))
    return _npz(arrays)


def _mutants(raw: bytes) -> dict[str, tuple[bytes, str]]:
    """(bytes, text in the message) of each hostile archive."""
    a = _arrays(raw)
    no_meta = {k: v for k, v in a.items() if k != "meta"}
    return {
        "no-meta": (_npz(no_meta), "'meta' is missing"),
        "meta-not-json": (_npz({**a, "meta": np.array("{not json")}), "not valid JSON"),
        "meta-a-list": (_npz({**a, "meta": np.array("[1, 2]")}), "not a JSON object"),
        "status-bogus": (_edit_meta(raw, status="bogus"), "'status' is 'bogus'"),
        "status-step-text": (_edit_meta(raw, status_step="x"), "'status_step'"),
        "scenario-bad": (_edit_meta(raw, scenario={"condition": 9}), "its scenario"),
        "saturation-3": (_edit_meta(raw, rotor_saturation=[0, 0, 0]), "rotor_saturation"),
        "loop-key-4-parts": (_npz({**a, "loop__a__b__c": a["t"]}), "loop__a__b__c"),
        "extra-array": (_npz({**a, "payload": a["t"]}), "unexpected array 'payload'"),
        "state-short": (_npz({**a, "state": a["state"][:-1]}), "'state' has shape"),
        "t-2d": (_npz({**a, "t": a["t"][:, None]}), "'t' must be a 1-D array"),
        "object-array": (_npz({**a, "force": a["force"].astype(np.int64)}), "must hold floats"),
        "truncated": (raw[: len(raw) // 2], "is not a result rpfc can read"),
        "not-a-zip": (b"hello, world\n" * 10, "not a .npz archive"),
        "empty": (b"", "not a .npz archive"),
        "member-not-npy": (_zip({"x.txt": b"1"}), "unexpected member 'x.txt'"),
        "member-bad-header": (_zip({"t.npy": b"\x93NUMPY\x01\x00garbage"}), "array header"),
    }


def _zip(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


MUTANTS = [
    "no-meta",
    "meta-not-json",
    "meta-a-list",
    "status-bogus",
    "status-step-text",
    "scenario-bad",
    "saturation-3",
    "loop-key-4-parts",
    "extra-array",
    "state-short",
    "t-2d",
    "object-array",
    "truncated",
    "not-a-zip",
    "empty",
    "member-not-npy",
    "member-bad-header",
]


@pytest.mark.parametrize("case", MUTANTS)
def test_view_refuses_a_hostile_archive(tmp_path, capsys, flight_npz, case):
    data, key = _mutants(flight_npz)[case]
    path = tmp_path / "f.npz"
    path.write_bytes(data)
    code, err = run_cli(["view", str(path)], capsys)
    assert code == 2, err
    assert_one_line(err, key)
    assert str(path) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.npz"]  # no page written


def test_the_real_archive_is_shown(tmp_path, capsys, flight_npz):
    path = tmp_path / "f.npz"
    path.write_bytes(flight_npz)
    code, err = run_cli(["view", str(path)], capsys)
    assert code == 0, err
    assert (tmp_path / "f.html").stat().st_size > 0


def test_an_inflating_archive_is_refused_before_decompressing(tmp_path, capsys, flight_npz):
    """96 MiB of zeros compress to ~100 KB; under a 64 MiB budget they are refused from
    the sizes the zip declares, before a byte is inflated."""
    a = _arrays(flight_npz)
    path = tmp_path / "f.npz"
    cols = 96 * 1024**2 // (8 * a["t"].size)
    path.write_bytes(_npz({**a, "loop__x__y": np.zeros((a["t"].size, cols))}))
    assert path.stat().st_size < 2 * 1024**2
    code, err = run_cli(["--memory-budget", "64M", "view", str(path)], capsys)
    assert code == 7, err
    assert_one_line(err, "bytes inflated")


def _campaign_folder(tmp_path: Path) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = tmp_path / "camp"
    folder.mkdir()
    rows = [{"run": 0, "seed": 1, "controller": "pfc", "status": "ok", "ise_x": 0.5}]
    pq.write_table(pa.Table.from_pylist(rows), folder / "results.parquet")
    ok = {"runs": 1, "diverged_share": 0.0, "errors": 0, "metrics": {}, "statuses": {"ok": 1}}
    summary = {"runs": 1, "controllers": {"pfc": ok}, "campaign": "c"}
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


@pytest.mark.parametrize(
    ("case", "key"),
    [
        ("parquet-garbage", "not a readable Parquet table"),
        ("parquet-truncated", "not a readable Parquet table"),
        ("parquet-no-status", "the column 'status'"),
        ("summary-not-json", "not valid JSON"),
        ("summary-no-runs", "needs 'runs'"),
        ("summary-runs-text", "needs 'runs'"),
        ("summary-controllers-list", "needs 'controllers'"),
    ],
)
def test_view_refuses_a_hostile_campaign_folder(tmp_path, capsys, case, key):
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = _campaign_folder(tmp_path)
    table = folder / "results.parquet"
    summary = json.loads((folder / "summary.json").read_text())
    if case == "parquet-garbage":
        table.write_bytes(b"PAR1" + b"x" * 100)
    elif case == "parquet-truncated":
        table.write_bytes(table.read_bytes()[:-20])
    elif case == "parquet-no-status":
        pq.write_table(pa.Table.from_pylist([{"run": 0, "controller": "pfc"}]), table)
    elif case == "summary-not-json":
        (folder / "summary.json").write_text('{"runs": ')
    else:
        change = {
            "summary-no-runs": {"runs": None},
            "summary-runs-text": {"runs": "1"},
            "summary-controllers-list": {"controllers": []},
        }[case]
        summary.update(change)
        summary = {k: v for k, v in summary.items() if v is not None}
        (folder / "summary.json").write_text(json.dumps(summary))
    code, err = run_cli(["view", str(folder)], capsys)
    assert code == 2, err
    assert_one_line(err, key)
    assert not (folder / "report.html").exists()


def _with_fifo_writer_guard(fifo: Path):
    """A thread that opens the FIFO for writing after 20 s: if rpfc waited on the FIFO,
    the test would end (and fail) instead of hanging forever."""

    def unblock():
        try:
            fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            os.close(fd)
        except OSError:
            pass

    timer = threading.Timer(20.0, unblock)
    timer.daemon = True
    timer.start()
    return timer


@pytest.mark.parametrize(
    ("command", "where"),
    [
        ("simulate", "input"),
        ("design", "input"),
        ("view", "input"),
        ("campaign", "base"),
    ],
)
def test_a_fifo_input_is_refused_at_once(tmp_path, capsys, command, where):
    fifo = tmp_path / ("f.npz" if command == "view" else "f.toml")
    os.mkfifo(fifo)
    timer = _with_fifo_writer_guard(fifo)
    argv = [command, str(fifo)]
    if where == "base":
        (tmp_path / "c.toml").write_text(f'name = "c"\nbase = "{fifo}"\n')
        argv = [command, str(tmp_path / "c.toml"), "--out", str(tmp_path / "o")]
    code, err = run_cli(argv, capsys)
    timer.cancel()
    assert code == 2, err
    assert_one_line(err, f"{fifo} is a FIFO, not a regular file")


@pytest.mark.parametrize("special", ["/dev/zero", "folder"])
@pytest.mark.parametrize("command", ["simulate", "design", "campaign", "export-c"])
def test_devices_and_folders_as_inputs_are_bad_input(tmp_path, capsys, special, command):
    path = str(tmp_path) if special == "folder" else special
    if not Path(path).exists():
        pytest.skip(f"no {path}")
    argv = [command, path] + (["--out", str(tmp_path / "o")] if command != "simulate" else [])
    if command == "design":
        argv = argv[:2]
    code, err = run_cli(argv, capsys)
    assert code == 2, err
    assert_one_line(err, path)


def test_a_fifo_manifest_is_refused_not_waited_on(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    os.mkfifo(out / "manifest.json")
    timer = _with_fifo_writer_guard(out / "manifest.json")
    (tmp_path / "c.toml").write_text('base = "paper-pfc-condition1"\n')
    code, err = run_cli(["campaign", str(tmp_path / "c.toml"), "--out", str(out)], capsys)
    timer.cancel()
    assert code == 2, err
    assert_one_line(err, "manifest.json is a FIFO, not a regular file")


def test_an_oversized_text_input_is_refused_before_parsing(tmp_path, capsys):
    from rpfc.inputs import MAX_TEXT_BYTES

    big = tmp_path / "big.toml"
    with big.open("wb") as fh:
        fh.truncate(MAX_TEXT_BYTES + 1)  # sparse: no disk used
    code, err = run_cli(["simulate", str(big)], capsys)
    assert code == 2, err
    assert_one_line(err, f"{big} is larger than the 16 MiB")
