"""Campaigns: expansion and seeds, determinism across execution modes, faults, resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from rpfc import ScenarioError, paper_scenario
from rpfc.campaign import apply_parameters, load_campaign, run_campaign
from rpfc.sim import scenario_to_toml
from rpfc.sim.scenario import SimulationSettings

pytestmark = pytest.mark.integration


def _base(tmp_path: Path, duration: float = 2.0) -> Path:
    s = paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=duration))
    path = tmp_path / "base.toml"
    path.write_text(scenario_to_toml(s))
    return path


def _campaign(tmp_path: Path, **extra) -> dict:
    d = {
        "name": "t",
        "base": str(_base(tmp_path)),
        "seed": 7,
        "grid": {"controller.kind": ["pfc", "rpfc"], "disturbance.scale": [0.0, 1.0, 4.0]},
        "random": {"draws": 2, "mismatch.mass": {"uniform": [0.9, 1.1]}},
    }
    d.update(extra)
    return d


def test_runs_seeds_come_from_seedsequence_spawn(tmp_path):
    spec = load_campaign(_campaign(tmp_path))
    runs = spec.runs()
    assert len(runs) == spec.size == 12
    children = np.random.SeedSequence(7).spawn(12)
    for run, child in zip(runs, children, strict=True):
        assert run.seed == int(child.generate_state(1, np.uint64)[0]) & ((1 << 63) - 1)
        expected = np.random.default_rng(child).uniform(0.9, 1.1)
        assert run.parameters["mismatch.mass"] == pytest.approx(expected)
    assert [r.parameters["controller.kind"] for r in runs[:6]] == ["pfc"] * 6


def test_paired_draws_repeat_across_grid_points(tmp_path):
    d = _campaign(tmp_path)
    d["random"]["paired"] = True
    runs = load_campaign(d).runs()
    masses = [r.parameters["mismatch.mass"] for r in runs]
    assert masses[0:2] == masses[2:4] == masses[10:12]
    assert masses[0] != masses[1]


def test_apply_parameters_condition_and_scale():
    s = apply_parameters(
        paper_scenario("pfc", 1),
        {"condition": 3, "disturbance.scale": 2.0, "mismatch.inertia": 1.1},
    )
    assert s.disturbance.kind == "periodic"
    assert s.disturbance.force == (1.0, -1.0, 1.0)
    assert s.disturbance.moment == pytest.approx((0.14, 0.14, -0.14))
    assert s.plant_vehicle.inertia == pytest.approx((0.0088, 0.0099, 0.0165))
    assert s.vehicle.inertia == (0.008, 0.009, 0.015)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"grid": {"vehicle.mas": [1.0]}}, "unknown key vehicle.mas"),
        ({"random": {"mismatch.mass": {"gauss": [1, 2]}}}, "random.mismatch.mass must be one of"),
        ({"seed": -1}, "seed must be a non-negative integer"),
        ({"bogus": 1}, r"unknown key bogus; allowed keys in \[top level\]: base"),
        ({"base": "paper-xyz"}, "base: preset name must look like"),
    ],
)
def test_campaign_errors_name_the_key(tmp_path, change, match):
    d = _campaign(tmp_path)
    d.update(change)
    with pytest.raises(ScenarioError, match=match):
        load_campaign(d)


def _rows(path: Path) -> list[dict]:
    return pq.read_table(path / "results.parquet").to_pylist()


def test_rows_identical_serial_pool_and_dask(tmp_path):
    from rpfc import simulate

    spec = load_campaign(_campaign(tmp_path))
    a = run_campaign(spec, tmp_path / "serial", chunk_size=5, plots=False)
    b = run_campaign(spec, tmp_path / "pool", workers=2, chunk_size=5, plots=False)
    distributed = pytest.importorskip("dask.distributed")
    # our own cluster on a free dashboard port (":8787" may be taken on this machine)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        c = run_campaign(
            spec, tmp_path / "dask", scheduler=cluster.scheduler_address, chunk_size=5, plots=False
        )
    assert c.mode.startswith("dask")
    assert len(a.rows) == 12
    assert a.rows == b.rows == c.rows  # every field of every run, in run order
    assert _rows(tmp_path / "serial") == _rows(tmp_path / "pool") == _rows(tmp_path / "dask")
    # each run's status is the one a single flight of its scenario gets (Python engine)
    single = [simulate(spec.scenario(run), engine="python").status.value for run in spec.runs()]
    assert [r["status"] for r in a.rows] == [r["status"] for r in c.rows] == single


def test_campaign_rows_match_single_flights(tmp_path):
    from rpfc import simulate

    spec = load_campaign(_campaign(tmp_path))
    res = run_campaign(spec, tmp_path / "out", plots=True)
    for run, row in zip(spec.runs(), res.rows, strict=True):
        r = simulate(spec.scenario(run), engine="python")
        assert row["status"] == r.status.value
        for k, v in r.ise.items():
            assert row[f"ise_{k}"] == pytest.approx(v, rel=1e-9, abs=1e-12)
        for k, v in r.msv.items():
            assert row[f"msv_{k}"] == pytest.approx(v, rel=1e-9)
    for name in (
        "results.csv",
        "results.parquet",
        "summary.json",
        "summary.md",
        "ise_distributions.png",
        "metric_vs_disturbance_scale.png",
    ):
        assert (tmp_path / "out" / name).exists()
    summ = res.summary["controllers"]
    assert set(summ) == {"pfc", "rpfc"}
    for e in summ.values():
        assert 0.0 <= e["diverged_share"] <= 1.0
        ok = [r["ise_x"] for r in res.rows if r["controller"] == "pfc" and r["status"] == "ok"]
    assert summ["pfc"]["metrics"]["ise_x"]["median"] == pytest.approx(np.median(ok))


def test_failing_run_is_recorded_and_campaign_goes_on(tmp_path):
    d = _campaign(tmp_path)
    d["grid"] = {"controller.translational.coincidence_points": [[80, 90, 150], [90, 80, 150]]}
    d.pop("random")
    res = run_campaign(load_campaign(d), tmp_path / "out", plots=False)
    assert [r["status"] for r in res.rows] == ["ok", "error"]
    assert "strictly increasing" in res.rows[1]["message"]


def test_existing_folder_needs_resume(tmp_path):
    from rpfc.errors import SimulationError

    spec = load_campaign(_campaign(tmp_path))
    run_campaign(spec, tmp_path / "out", plots=False)
    with pytest.raises(SimulationError, match="pass --resume"):
        run_campaign(spec, tmp_path / "out", plots=False)
    again = run_campaign(spec, tmp_path / "out", plots=False, resume=True)
    assert again.computed_chunks == 0
    other = load_campaign(_campaign(tmp_path, seed=8))
    with pytest.raises(SimulationError, match="the campaign changed"):
        run_campaign(other, tmp_path / "out", plots=False, resume=True)


def test_kill_and_resume_recomputes_only_missing_chunks(tmp_path):
    base = _base(tmp_path, duration=400.0)
    camp = tmp_path / "c.toml"
    camp.write_text(
        f'name = "kill"\nbase = "{base}"\nseed = 3\n[grid]\n'
        '"disturbance.scale" = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75]\n'
        '"controller.kind" = ["pfc", "rpfc"]\n'
    )
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "rpfc.cli",
        "campaign",
        str(camp),
        "--out",
        str(out),
        "--chunk-size",
        "1",
        "--threads",
        "1",
        "--no-plots",
    ]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    chunks = out / "chunks"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if chunks.exists() and len(list(chunks.glob("chunk-*.parquet"))) >= 3:
            break
        if proc.poll() is not None:
            break
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = {
        p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in chunks.glob("chunk-*.parquet")
    }
    assert 3 <= len(done_before) < 16, "the campaign was not interrupted mid-way"
    assert not (out / "results.parquet").exists()
    spec = load_campaign(camp)
    res = run_campaign(spec, out, resume=True, chunk_size=1, plots=False)
    assert res.reused_chunks == len(done_before)
    assert res.computed_chunks == 16 - len(done_before)
    for name, (mtime, data) in done_before.items():
        p = chunks / name
        assert p.stat().st_mtime_ns == mtime
        assert p.read_bytes() == data
    fresh = run_campaign(spec, tmp_path / "fresh", chunk_size=1, plots=False)
    assert res.rows == fresh.rows


def test_parameters_apply_as_a_scenario_file_would():
    # The campaign path (each section replaced and validated by its declaration) against
    # the file path: the same keys written into the base's TOML table and loaded.
    import tomllib

    from rpfc.sim.scenario import load_scenario, scenario_to_toml

    base = paper_scenario("rpfc", 3)  # periodic: its kind reads angular_frequency
    rng = np.random.default_rng(5)
    for _ in range(20):
        params = {
            "controller.kind": ["pfc", "rpfc"][rng.integers(2)],
            "mismatch.mass": float(rng.uniform(0.8, 1.2)),
            "mismatch.rotor_time_constant": float(rng.uniform(0.8, 1.2)),
            "vehicle.arm_length": float(rng.uniform(0.15, 0.25)),
            "disturbance.angular_frequency": float(rng.uniform(0.1, 2.0)),
            "controller.rotational.time_constant": float(rng.uniform(0.03, 0.08)),
            "actuators.omega_max": float(rng.uniform(700, 900)),
        }
        table = tomllib.loads(scenario_to_toml(base))
        for dotted, value in params.items():
            *parents, last = dotted.split(".")
            node = table
            for part in parents:
                node = node.setdefault(part, {})
            node[last] = value
        assert apply_parameters(base, params) == load_scenario(table)
        scale = float(rng.uniform(0, 2))
        scaled = apply_parameters(base, {**params, "disturbance.scale": scale})
        assert scaled.disturbance.force == tuple(scale * f for f in base.disturbance.force)


def test_campaign_with_wind_noise_and_actuator_limits(tmp_path):
    from rpfc import simulate

    d = _campaign(tmp_path)
    d["grid"] = {"controller.kind": ["pfc", "rpfc"], "wind.turbulence": ["none", "light"]}
    d["random"] = {
        "draws": 1,
        "sensors.position_noise": {"uniform": [0.0, 0.01]},
        "actuators.omega_max": {"uniform": [800.0, 900.0]},
    }
    spec = load_campaign(d)
    res = run_campaign(spec, tmp_path / "out", plots=False)
    assert len(res.rows) == 4
    for run, row in zip(spec.runs(), res.rows, strict=True):
        r = simulate(spec.scenario(run), engine="python")
        assert row["status"] == r.status.value
        assert row["ise_y"] == pytest.approx(r.ise["y"], rel=1e-9)
        assert row["saturation_omega1"] == pytest.approx(r.rotor_saturation[0])
