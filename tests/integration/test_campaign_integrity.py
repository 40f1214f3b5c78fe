"""Campaign integrity: one writer per output folder, resume verifies every chunk, pool
workers die with their parent, Dask failures stop cleanly and leave a resumable folder."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rpfc.campaign import load_campaign, run_campaign
from rpfc.campaign.errors import CampaignEnvironmentError
from rpfc.errors import ScenarioError
from rpfc.sim import SimulationSettings
from rpfc.sim.scenario import paper_scenario, scenario_to_toml

pytestmark = pytest.mark.integration

CLI = (sys.executable, "-m", "rpfc.cli", "campaign")
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")


def _base(tmp_path: Path, duration: float = 2.0) -> Path:
    s = paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=duration))
    path = tmp_path / f"base-{duration:g}.toml"
    path.write_text(scenario_to_toml(s))
    return path


def _campaign_file(tmp_path: Path, name: str, scales: list[float], duration: float = 2.0) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(
        f'name = "{name}"\nbase = "{_base(tmp_path, duration)}"\nseed = 5\n[grid]\n'
        f'"disturbance.scale" = {json.dumps(scales)}\n"controller.kind" = ["pfc", "rpfc"]\n'
    )
    return path


def _chunk(out: Path, i: int) -> Path:
    return out / "chunks" / f"chunk-{i:06d}.parquet"


# --- one writer ---------------------------------------------------------------------------

_HOLD = """
import sys, time, pathlib
from rpfc.campaign.integrity import lock_output
with lock_output(pathlib.Path(sys.argv[1])):
    print("held", flush=True)
    time.sleep(60)
"""


def test_locked_folder_refuses_a_second_writer_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(out)], stdout=subprocess.PIPE, text=True, env=ENV
    )
    try:
        assert holder.stdout is not None
        assert holder.stdout.readline().strip() == "held"
        spec = load_campaign(_campaign_file(tmp_path, "a", [0.0]))
        with pytest.raises(CampaignEnvironmentError, match="in use by another running campaign"):
            run_campaign(spec, out, plots=False)
        assert sorted(p.name for p in out.iterdir()) == [".rpfc-campaign.lock"]
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    # the kernel released the killed holder's lock: the folder is usable at once
    res = run_campaign(spec, out, plots=False)
    assert len(res.rows) == 2


def test_two_campaigns_started_together_one_wins_with_its_own_rows(tmp_path):
    out = tmp_path / "out"
    files = {
        "first": _campaign_file(tmp_path, "first", [0.0, 1.0, 2.0], duration=20.0),
        "second": _campaign_file(tmp_path, "second", [0.5, 1.5], duration=20.0),
    }
    procs = {
        name: subprocess.Popen(
            [*CLI, str(f), "--out", str(out), "--chunk-size", "1", "--threads", "1", "--no-plots"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
        )
        for name, f in files.items()
    }
    results = {name: (p.wait(timeout=300), *p.communicate()) for name, p in procs.items()}
    winners = [n for n, (rc, _, _) in results.items() if rc == 0]
    assert len(winners) == 1, results
    (loser,) = set(results) - set(winners)
    rc, _, err = results[loser]
    assert "Traceback" not in err
    # refused by the lock while the other runs (environment, 8), or by the other's manifest
    # once it has finished (bad input, 2)
    if "in use by another running campaign" in err:
        assert rc == 8
    else:
        assert "already holds campaign" in err
        assert rc == 2
    manifest = json.loads((out / "manifest.json").read_text())
    winner_spec = load_campaign(files[winners[0]])
    assert manifest["name"] == winners[0]
    assert manifest["digest"] == winner_spec.digest()
    import pyarrow.parquet as pq

    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert len(rows) == winner_spec.size  # 6 or 4: never the other campaign's rows
    expected = [r.parameters["disturbance.scale"] for r in winner_spec.runs()]
    assert [r["disturbance.scale"] for r in rows] == expected


# --- resume verifies chunks ---------------------------------------------------------------


def test_resume_recomputes_truncated_flipped_deleted_and_miscounted_chunks(tmp_path):
    spec = load_campaign(_campaign_file(tmp_path, "v", [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]))
    out = tmp_path / "out"
    first = run_campaign(spec, out, chunk_size=2, plots=False)
    assert first.computed_chunks == 6
    # damage four chunks in four ways
    c0 = _chunk(out, 0).read_bytes()
    _chunk(out, 0).write_bytes(c0[: len(c0) // 2])  # truncated
    c1 = bytearray(_chunk(out, 1).read_bytes())
    c1[len(c1) // 2] ^= 0x01  # one flipped bit
    _chunk(out, 1).write_bytes(bytes(c1))
    _chunk(out, 2).unlink()  # deleted
    man = json.loads((out / "manifest.json").read_text())
    man["chunks"]["3"]["rows"] = 1  # a record that disagrees with the chunk's size
    (out / "manifest.json").write_text(json.dumps(man))
    untouched = {i: _chunk(out, i).stat().st_mtime_ns for i in (4, 5)}
    again = run_campaign(spec, out, chunk_size=2, resume=True, plots=False)
    assert (again.computed_chunks, again.reused_chunks, again.repaired_chunks) == (4, 2, 4)
    assert again.rows == first.rows
    assert {i: _chunk(out, i).stat().st_mtime_ns for i in (4, 5)} == untouched
    man = json.loads((out / "manifest.json").read_text())
    assert sorted(man["chunks"], key=int) == [str(i) for i in range(6)]
    import hashlib

    for i in range(6):  # every record holds the sha256 of its file (independent hash)
        digest = hashlib.sha256(_chunk(out, i).read_bytes()).hexdigest()
        assert man["chunks"][str(i)] == {"rows": 2, "sha256": digest}


@pytest.mark.parametrize("text", ['{"name": "v", "dig', "[1, 2]", "\xff\xfe", ""])
def test_corrupt_manifest_is_a_clear_error_naming_the_file(tmp_path, text):
    camp = _campaign_file(tmp_path, "m", [0.0])
    out = tmp_path / "out"
    run_campaign(load_campaign(camp), out, plots=False)
    (out / "manifest.json").write_bytes(text.encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"manifest.json is corrupt"):
        run_campaign(load_campaign(camp), out, resume=True, plots=False)
    proc = subprocess.run(
        [*CLI, str(camp), "--out", str(out), "--resume", "--no-plots"],
        capture_output=True,
        text=True,
        env=ENV,
    )
    assert proc.returncode == 2
    assert "manifest.json is corrupt" in proc.stderr
    assert "Traceback" not in proc.stderr


# --- pool workers die with their parent ---------------------------------------------------

_POOL = """
import sys
from rpfc.campaign import load_campaign, run_campaign
run_campaign(load_campaign(sys.argv[1]), sys.argv[2], workers=2, chunk_size=1, plots=False)
"""


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
                cmd = (entry / "cmdline").read_bytes()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid and b"spawn_main" in cmd:
                kids.append(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has died (only its exit status is left)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_die_when_the_parent_is_killed(tmp_path):
    # 600 flights of 400 s, about a minute on two workers: far longer than the test
    camp = _campaign_file(tmp_path, "p", [0.01 * k for k in range(300)], duration=400.0)
    parent = subprocess.Popen(
        [sys.executable, "-c", _POOL, str(camp), str(tmp_path / "out")], env=ENV
    )
    try:
        deadline = time.monotonic() + 120
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2:
            workers = _children(parent.pid)
            time.sleep(0.1)
        assert len(workers) == 2, "the pool did not start"
        time.sleep(2.0)  # past the initializer, flying
        assert all(_alive(w) for w in workers)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        # the kernel kills them at once (PR_SET_PDEATHSIG), but on a loaded machine the
        # signal and the reaping take a while: poll with a generous deadline
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        assert not any(_alive(w) for w in workers)
    finally:
        for w in _children(parent.pid):
            os.kill(w, signal.SIGKILL)
        parent.kill()
        parent.wait()


# --- Dask ---------------------------------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_unreachable_scheduler_fails_fast_and_writes_nothing(tmp_path):
    pytest.importorskip("dask.distributed")
    spec = load_campaign(_campaign_file(tmp_path, "u", [0.0]))
    out = tmp_path / "out"
    start = time.monotonic()
    with pytest.raises(CampaignEnvironmentError, match="did not answer within 1 s"):
        run_campaign(spec, out, scheduler=f"tcp://127.0.0.1:{_free_port()}", connect_timeout=1.0)
    assert time.monotonic() - start < 15.0
    assert not out.exists()
    assert len(run_campaign(spec, out, plots=False).rows) == 2  # a rerun is not blocked


def test_cluster_without_workers_stops_and_resume_finishes(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_campaign(_campaign_file(tmp_path, "n", [0.0, 1.0]))
    out = tmp_path / "out"
    with distributed.LocalCluster(
        n_workers=0, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        start = time.monotonic()
        with pytest.raises(CampaignEnvironmentError, match=r"no worker for 1 s.*--resume"):
            run_campaign(spec, out, scheduler=cluster.scheduler_address, worker_wait=1.0)
        assert time.monotonic() - start < 20.0
    res = run_campaign(spec, out, resume=True, plots=False)
    fresh = run_campaign(spec, tmp_path / "fresh", plots=False)
    assert res.rows == fresh.rows


def test_cluster_losing_every_worker_keeps_finished_chunks(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_campaign(
        _campaign_file(tmp_path, "l", [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5], duration=60.0)
    )
    out = tmp_path / "out"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:

        def lose_workers(done: int, total: int) -> None:
            cluster.scale(0)  # every worker leaves after the first finished chunk

        with pytest.raises(CampaignEnvironmentError, match=r"--resume"):
            run_campaign(
                spec,
                out,
                scheduler=cluster.scheduler_address,
                chunk_size=1,
                worker_wait=2.0,
                on_chunk=lose_workers,
            )
    man = json.loads((out / "manifest.json").read_text())
    kept = len(man["chunks"])
    assert 1 <= kept < 16
    res = run_campaign(spec, out, chunk_size=1, resume=True, plots=False)
    assert res.reused_chunks == kept
    fresh = run_campaign(spec, tmp_path / "fresh", chunk_size=1, plots=False)
    assert res.rows == fresh.rows


def test_cluster_whose_workers_return_within_the_wait_finishes(tmp_path):
    import threading

    distributed = pytest.importorskip("dask.distributed")
    spec = load_campaign(_campaign_file(tmp_path, "r", [0.0, 0.5, 1.0, 1.5], duration=30.0))
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        left: list[threading.Timer] = []

        def lose_then_regain(done: int, total: int) -> None:
            if not left:  # after the first chunk: every worker leaves, one returns later
                cluster.scale(0)
                left.append(threading.Timer(2.0, cluster.scale, (1,)))
                left[0].start()

        res = run_campaign(
            spec,
            tmp_path / "out",
            scheduler=cluster.scheduler_address,
            chunk_size=1,
            worker_wait=60.0,
            on_chunk=lose_then_regain,
        )
        left[0].join()
    fresh = run_campaign(spec, tmp_path / "fresh", chunk_size=1, plots=False)
    assert res.computed_chunks == 8
    assert res.rows == fresh.rows
