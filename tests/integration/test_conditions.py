"""Flight conditions closer to real flight, and failure detection."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
import scipy.signal

import rpfc
from rpfc import FlightStatus, load_scenario, simulate
from rpfc.cli import main
from rpfc.sim.scenario import scenario_to_toml
from rpfc.sim.wind import Gust, dryden_parameters, dryden_psd, dryden_velocity

pytestmark = pytest.mark.integration


def _scen(**tables):
    d = {"simulation": {"duration": tables.pop("duration", 10.0)}}
    d.update(tables)
    return load_scenario(d)


@pytest.mark.parametrize(
    ("tables", "status"),
    [
        ({"disturbance": {"kind": "constant", "moment": [1e307, 0.0, 0.0]}}, "non_finite"),
        ({"limits": {"tilt": 2.0, "tilt_time": 0.05}}, "tilt_exceeded"),
        ({"limits": {"position": 1.0}}, "position_diverged"),
        (
            {"limits": {"tilt": 89.0, "tilt_time": 50.0, "attitude_singular": 3.0}},
            "attitude_singular",
        ),
    ],
)
@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_each_failure_status(tables, status, engine, tmp_path, capsys):
    s = _scen(**tables)
    r = simulate(s, engine=engine)
    assert r.status.value == status
    assert r.status_step is not None
    assert r.status_time == pytest.approx(r.status_step * 0.01)
    assert r.t.size == r.status_step  # the record is kept up to the failure
    assert r.message
    if engine == "python":
        path = tmp_path / "s.toml"
        path.write_text(scenario_to_toml(s))
        js = tmp_path / "r.json"
        code = main(["simulate", str(path), "--json", str(js)])
        assert code == FlightStatus(status).exit_code != 0
        run = json.loads(js.read_text())["runs"][0]
        assert run["status"] == status
        assert run["status_time"] == pytest.approx(r.status_time)
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1
        assert status in err[0]


def test_tilt_must_last_the_tilt_time():
    # the paper flight pitches past 2 deg (up to 3.7 deg) for less than 5 s at the start
    short = simulate(_scen(limits={"tilt": 2.0, "tilt_time": 0.05}))
    longer = simulate(_scen(limits={"tilt": 2.0, "tilt_time": 5.0}))
    assert short.status is FlightStatus.TILT_EXCEEDED
    assert longer.ok


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_rotor_saturation_is_a_flag_not_a_failure(engine):
    r = simulate(_scen(actuators={"omega_max": 700.0}), engine=engine)
    assert r.ok
    assert r.rotor_saturated
    assert all(0 < v < 1 for v in r.rotor_saturation)
    assert r.rotor_speed.max() <= 700.0 + 1e-9  # the plant never exceeds the limit
    assert r.to_dict()["rotor_saturated"] is True


def test_actuator_delay_holds_the_initial_command():
    delayed = simulate(_scen(duration=0.5, actuators={"delay": 0.05}), engine="python")
    plain = simulate(_scen(duration=0.5), engine="python")
    hover = rpfc.QuadrotorParams().hover_speed
    # with a 5-sample delay the rotors stay at hover for the first 5 steps
    np.testing.assert_allclose(delayed.rotor_speed[:6], hover, rtol=1e-12)
    assert abs(plain.rotor_speed[1, 0] - hover) > 1.0
    with pytest.raises(rpfc.ScenarioError, match="multiple of dt"):
        simulate(_scen(actuators={"delay": 0.015}))


def test_measurement_noise_is_seeded():
    a = simulate(_scen(duration=2.0, sensors={"position_noise": 0.01, "seed": 1}))
    b = simulate(_scen(duration=2.0, sensors={"position_noise": 0.01, "seed": 1}))
    c = simulate(_scen(duration=2.0, sensors={"position_noise": 0.01, "seed": 2}))
    clean = simulate(_scen(duration=2.0))
    np.testing.assert_array_equal(a.state, b.state)
    assert not np.array_equal(a.state, c.state)
    assert not np.array_equal(a.state, clean.state)


def test_dryden_spectrum_matches_the_analytic_psd():
    """Welch PSD of 2^21 samples (128 segments of 2^14) against MIL-F-8785C's
    Phi(omega): averages over 8 log-spaced bands from 0.05 to 5 Hz (each >= 8 bins, so
    the estimate's relative standard deviation is about 3 %) within 10 %, and the
    variance within 5 %."""
    dt, V, h, w20 = 0.01, 5.0, 10.0, 15 * 0.514444
    v = dryden_velocity(2**21, dt, h, w20, V, np.random.default_rng(11))
    L, sig = dryden_parameters(h, w20)
    f, P = scipy.signal.welch(v, fs=1 / dt, nperseg=2**14, axis=0)
    edges = np.geomspace(0.05, 5.0, 9)
    for i, axis in enumerate("uvw"):
        assert v[:, i].std() == pytest.approx(sig[i], rel=0.05)
        measured = P[:, i] / (2 * np.pi)  # per Hz -> per rad/s
        theory = dryden_psd(2 * np.pi * f, L[i], sig[i], V, "u" if axis == "u" else "v")
        for lo, hi in itertools.pairwise(edges):
            band = (f >= lo) & (f < hi)
            assert measured[band].mean() == pytest.approx(theory[band].mean(), rel=0.10)


def test_dryden_scales_follow_mil_f_8785c():
    L, sig = dryden_parameters(100 * 0.3048, 30 * 0.514444)  # h = 100 ft, W20 = 30 kt
    h = 100.0
    assert L[2] == pytest.approx(h * 0.3048)
    assert L[0] == pytest.approx(h / (0.177 + 0.000823 * h) ** 1.2 * 0.3048)
    assert sig[2] == pytest.approx(0.1 * 30 * 0.514444)
    assert sig[0] == pytest.approx(sig[2] / (0.177 + 0.000823 * h) ** 0.4)


def test_gust_shape_and_wind_force():
    g = Gust(start=1.0, length=2.0, amplitude=(0.0, 4.0, 0.0))
    v = g(np.array([0.5, 1.0, 2.0, 3.0, 3.5]))
    np.testing.assert_allclose(v[:, 1], [0.0, 0.0, 4.0, 0.0, 0.0], atol=1e-12)
    s = _scen(duration=1.0, wind={"steady": [2.0, -1.0, 0.0], "drag": 0.3})
    t, _, D = rpfc.sim.runner.signals_of(s)
    np.testing.assert_allclose(D[:, 6:9], np.tile([0.6, -0.3, 0.0], (t.size, 1)))


def test_wind_pushes_pfc_off_track_more_than_rpfc():
    s = load_scenario("scenarios/dryden-gust-rpfc.toml")
    rp = simulate(s)
    pf = simulate(s.replace(controller=rpfc.sim.ControllerSpec(kind="pfc")))
    assert rp.ok
    assert pf.ok
    assert rp.ise["y"] < pf.ise["y"]


def test_compare_command_json_shape(tmp_path):
    s = _scen(
        duration=3.0,
        disturbance={"kind": "constant", "force": [0.5, -0.5, 0.5], "moment": [0.07, 0.07, -0.07]},
    )
    path = tmp_path / "s.toml"
    path.write_text(scenario_to_toml(s))
    js = tmp_path / "c.json"
    assert (
        main(
            [
                "compare",
                str(path),
                "--controllers",
                "pfc,rpfc,mpc,pid,ismc",
                "--json",
                str(js),
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 0
    )
    data = json.loads(js.read_text())["controllers"]
    assert set(data) == {"pfc", "rpfc", "mpc", "pid", "ismc"}
    for entry in data.values():
        assert set(entry["ise"]) == {"x", "y", "z", "phi", "theta", "psi"}
        assert set(entry["msv"]) == {"omega1", "omega2", "omega3", "omega4"}
        assert entry["step_time_us"]["median"] > 0
        assert entry["step_time_us"]["p99"] >= entry["step_time_us"]["median"]
        assert set(entry["chattering"]) == {"rotor", "force", "moment"}
    assert data["rpfc"]["ratio_to_rpfc"]["ise"]["x"] == pytest.approx(1.0)
    assert data["mpc"]["step_time_us"]["median"] > data["rpfc"]["step_time_us"]["median"]
    for name in ("compare.json", "compare.md", "compare.png"):
        assert (tmp_path / "out" / name).exists()
    assert math.isfinite(data["pfc"]["ise"]["x"])
