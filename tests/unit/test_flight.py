"""Short flights through the Python engine: statuses, records, results I/O."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

import rpfc
from rpfc import FlightResult, FlightStatus, paper_scenario, simulate
from rpfc.cli import main
from rpfc.sim.scenario import SimulationSettings


def short(ctrl: str, cond: int, seconds: float = 2.0, **kw) -> rpfc.Scenario:
    return paper_scenario(ctrl, cond, **kw).replace(simulation=SimulationSettings(duration=seconds))


def test_hover_flight_stays_at_hover():
    s = short("rpfc", 1).replace(command=rpfc.sim.CommandSpec(kind="hover"))
    r = simulate(s)
    assert r.ok
    assert_allclose(r.position, 0.0, atol=1e-9)
    assert_allclose(r.rotor_speed, rpfc.QuadrotorParams().hover_speed, rtol=1e-12)
    assert all(v < 1e-12 for v in r.ise.values())


def test_rpfc_nominal_sigma_decays_after_the_start_transient():
    r = simulate(short("rpfc", 1, 5.0))
    # The 2 m altitude step at t = 0 meets rotor lag and attitude dynamics the linear
    # model does not have, so sigma jumps first; u1 then drives it back towards zero.
    sig = r.loops["translational"]["sigma"]
    assert sig[0].tolist() == [0.0, 0.0, 0.0]  # z(0) = S x(0)
    peak = np.abs(sig[:100]).max()
    assert np.sqrt(np.mean(sig[300:] ** 2)) < 0.05 * peak
    assert set(r.loops) == {"translational", "rotational"}


def test_ise_and_msv_definitions_on_the_record():
    r = simulate(short("pfc", 2))
    e = r.position_command[:, 1] - r.state[:, 1]
    assert r.ise["y"] == pytest.approx(float(np.sum(e**2)))
    assert r.msv["omega3"] == pytest.approx(float(np.mean(r.state[:, 14] ** 2)))
    assert r.t.size == 201


def test_as_printed_command_diverges_with_status_and_keeps_record():
    s = paper_scenario("rpfc", 1, "as-printed-command")
    r = simulate(s)
    assert r.status is not FlightStatus.OK
    assert r.status.diverged
    assert r.status_step is not None
    assert 0 < r.status_step < 10000
    assert r.t.size == r.status_step == r.state.shape[0]
    assert np.all(np.isfinite(r.state))
    assert r.message
    assert r.to_dict()["status"] == r.status.value


def test_result_save_load_round_trip(tmp_path):
    r = simulate(short("rpfc", 3, 1.0))
    path = r.save(tmp_path / "flight.npz")
    back = FlightResult.load(path)
    assert back.scenario == r.scenario
    assert_allclose(back.state, r.state)
    assert_allclose(back.loops["rotational"]["u1"], r.loops["rotational"]["u1"])
    assert back.ise == r.ise
    assert back.status == r.status
    assert not list(tmp_path.glob(".*tmp"))


def test_csv_columns(tmp_path):
    r = simulate(short("rpfc", 2, 0.5))
    r.to_csv(tmp_path / "f.csv")
    with open(tmp_path / "f.csv") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    for col in (
        "t",
        "x",
        "phi",
        "x_c",
        "phi_c",
        "omega1",
        "omega4_c",
        "translational_u0_1",
        "rotational_sigma_3",
    ):
        assert col in head
    assert len(rows) == 1 + r.t.size
    assert float(rows[-1][head.index("t")]) == pytest.approx(0.5)


def test_cli_simulate_writes_json_csv_and_exit_codes(tmp_path, capsys):
    scen = tmp_path / "s.toml"
    scen.write_text(rpfc.sim.scenario_to_toml(short("pfc", 2, 1.0)))
    js, cs = tmp_path / "r.json", tmp_path / "r.csv"
    assert main(["simulate", str(scen), "--json", str(js), "--csv", str(cs)]) == 0
    data = json.loads(js.read_text())
    run = data["runs"][0]
    assert run["controller"] == "pfc"
    assert run["condition"] == 2
    assert run["status"] == "ok"
    assert set(run["ise"]) == {"x", "y", "z", "phi", "theta", "psi"}
    assert set(run["msv"]) == {"omega1", "omega2", "omega3", "omega4"}
    assert "ISE" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\nmas = 1.0\n")
    assert main(["simulate", str(bad)]) == 2
    assert "unknown key vehicle.mas" in capsys.readouterr().err
    div = tmp_path / "div.toml"
    div.write_text(rpfc.sim.scenario_to_toml(paper_scenario("pfc", 1, "as-printed-command")))
    expected = simulate(paper_scenario("pfc", 1, "as-printed-command")).status
    assert expected.diverged
    assert main(["simulate", str(div)]) == expected.exit_code
    err = capsys.readouterr().err
    assert expected.value in err
    assert len(err.strip().splitlines()) == 1
