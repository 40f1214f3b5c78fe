"""Flight criteria: the statuses of a flight flown whole but badly, their keys, their
verdict on every engine, their exit code and their campaign summary."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rpfc
from rpfc import FlightStatus, paper_scenario, simulate
from rpfc.campaign.batch import fly_batch
from rpfc.campaign.spec import apply_parameters
from rpfc.campaign.summary import FLOWN, METRICS_SUMMARIZED, summarize
from rpfc.cli import main
from rpfc.errors import ScenarioError
from rpfc.sim.criteria import CRITERIA_STATUSES, CriteriaSpec, verdict, within
from rpfc.sim.scenario import SimulationSettings, load_scenario, scenario_to_toml

pytestmark = pytest.mark.usefixtures("compiled_kernels")  # compiled once per test run

ZERO = {"x": 0.0, "y": 0.0, "z": 0.0, "psi": 0.0}


def judged(criteria=None, *, ise=None, tilt=0.0, sat=(0.0,) * 4, clipped=0, n=10001, dt=0.01):
    return verdict(
        criteria or CriteriaSpec(),
        ise={**ZERO, **(ise or {})},
        max_tilt_deg=tilt,
        saturation=sat,
        clipped_steps=clipped,
        samples=n,
        dt=dt,
    )


def test_criteria_statuses_are_flown_and_exit_9():
    for name in CRITERIA_STATUSES:
        s = FlightStatus(name)
        assert s.flown
        assert not s.diverged
        assert s.exit_code == 9
    for s in (FlightStatus.NON_FINITE, FlightStatus.TILT_EXCEEDED, FlightStatus.POSITION_DIVERGED):
        assert s.diverged
        assert not s.flown
        assert s.exit_code in (3, 4, 5)
    assert FlightStatus.OK.flown
    assert FlightStatus.OK.exit_code == 0
    assert set(FLOWN) == {"ok", *CRITERIA_STATUSES}


def test_rms_position_error_bound_closed_form():
    # a steady error e on every one of n samples: ISE = n e^2, RMS = e
    n = 10001
    for e, expected in ((0.5, "ok"), (0.5 * (1 + 1e-9), "position_error")):
        split = {"x": 0.36 * n * e**2, "y": 0.64 * n * e**2}  # 3-4-5: |e| = e
        assert judged(ise=split, n=n)[0] == expected
    status, message = judged(ise={"z": 4.0 * n}, n=n)  # 2 m
    assert status == "position_error"
    assert message == "RMS position error 2 m above criteria.position_error = 0.5 m"


def test_rms_yaw_error_bound_in_degrees():
    n = 5000
    psi = math.radians(5.0)
    assert judged(ise={"psi": n * psi**2}, n=n)[0] == "ok"
    assert judged(ise={"psi": n * (1.001 * psi) ** 2}, n=n)[0] == "yaw_error"
    assert judged(CriteriaSpec(yaw_error=10.0), ise={"psi": n * (1.9 * psi) ** 2}, n=n) == (
        "ok",
        "",
    )


def test_tilt_and_saturation_bounds():
    assert judged(tilt=50.0)[0] == "ok"
    assert judged(tilt=50.01)[0] == "tilt_high"
    # plant clip share of the worst rotor, or the mixer's clipped share, whichever larger
    assert judged(sat=(0.0, 0.1, 0.05, 0.0))[0] == "ok"
    assert judged(sat=(0.0, 0.1001, 0.0, 0.0))[0] == "saturated"
    assert judged(clipped=1000)[0] == "ok"  # 1000 / 10001
    assert judged(clipped=1001)[0] == "saturated"
    assert judged(CriteriaSpec(saturation=1.0), sat=(1.0,) * 4, clipped=10001)[0] == "ok"


def test_first_criterion_names_the_status_message_names_every_one():
    status, message = judged(ise={"x": 10001.0}, tilt=80.0, clipped=5000)
    assert status == "position_error"
    assert "criteria.position_error = 0.5 m" in message
    assert "largest tilt 80 deg above criteria.tilt = 50 deg" in message
    assert "saturated share 0.5 above criteria.saturation = 0.1" in message
    assert "yaw" not in message


def test_a_short_flight_is_averaged_over_the_averaging_time():
    # 1 m of error on every sample of a 5 s flight (501 samples at 0.01 s): averaged over
    # 20 s (2000 samples) the RMS is sqrt(501 / 2000) = 0.5005 m, just above 0.5
    assert judged(ise={"x": 501.0}, n=501)[0] == "position_error"
    assert judged(ise={"x": 499.0}, n=499)[0] == "ok"  # 0.4995 m
    assert judged(CriteriaSpec(averaging_time=0.0), ise={"x": 499.0}, n=499)[0] == (
        "position_error"
    )
    assert judged(clipped=200, n=501)[0] == "ok"  # 200 / 2000 = 0.1
    assert judged(clipped=201, n=501)[0] == "saturated"


def test_a_nan_metric_fails_and_no_samples_is_ok():
    assert judged(ise={"psi": math.nan})[0] == "yaw_error"
    assert judged(n=0) == ("ok", "")


@settings(max_examples=60, deadline=None)
@given(
    e=st.floats(0.0, 3.0),
    bound=st.floats(0.01, 3.0),
    n=st.integers(1, 20000),
    window=st.floats(0.0, 50.0),
)
def test_position_verdict_is_the_rms_over_the_longer_of_flight_and_window(e, bound, n, window):
    crit = CriteriaSpec(position_error=bound, averaging_time=window)
    rms = e * math.sqrt(n / max(n, window / 0.01))
    status, _ = judged(crit, ise={"y": n * e * e}, n=n)
    if abs(rms - bound) > 1e-9 * bound:
        assert (status == "position_error") == (rms > bound)


def test_criteria_keys_are_declared_typed_and_round_trip(tmp_path):
    with pytest.raises(ScenarioError, match=r"criteria.saturation must be <= 1.0, got 1.5"):
        CriteriaSpec(saturation=1.5)
    with pytest.raises(ScenarioError, match=r"criteria.yaw_error must be a number \(deg\)"):
        CriteriaSpec(yaw_error="5")
    with pytest.raises(ScenarioError, match=r"criteria.averaging_time"):
        CriteriaSpec(averaging_time=math.inf)
    with pytest.raises(ScenarioError, match=r"criteria\.tilts"):
        load_scenario({"criteria": {"tilts": 3.0}})
    s = load_scenario({"criteria": {"tilt": 30.0, "position_error": math.inf}})
    assert s.criteria == CriteriaSpec(tilt=30.0, position_error=math.inf)
    assert load_scenario(s.to_dict()) == s
    path = tmp_path / "s.toml"
    path.write_text(scenario_to_toml(s))
    assert load_scenario(path).criteria == s.criteria
    assert "criteria" not in paper_scenario("rpfc", 2).to_dict()  # the defaults are omitted
    assert apply_parameters(s, {"criteria.yaw_error": 2.0}).criteria.yaw_error == 2.0
    with pytest.raises(ScenarioError, match=r"criteria\.yaw_error"):
        apply_parameters(s, {"criteria.yaw_error": -2.0})


def test_schema_declares_the_criteria_section(capsys):
    assert main(["schema", "scenario"]) == 0
    import json

    schema = json.loads(capsys.readouterr().out)
    text = json.dumps(schema)
    for k in ("position_error", "yaw_error", "averaging_time"):
        assert f'"{k}"' in text


def _short(seconds=2.0, **criteria):
    s = paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=seconds))
    return s.replace(criteria=CriteriaSpec(**criteria))


def _record_metrics(r):
    """Independent metrics from the record (numpy only, not rpfc.sim.metrics)."""
    e = r.position_command - r.position
    n = r.t.size
    pos = math.sqrt(float(np.sum(e * e)) / max(n, 2000))
    yaw = math.degrees(
        math.sqrt(float(np.sum((r.attitude_command[:, 2] - r.attitude[:, 2]) ** 2)) / max(n, 2000))
    )
    tilt = math.degrees(
        float(np.max(np.arccos(np.cos(r.attitude[:, 0]) * np.cos(r.attitude[:, 1]))))
    )
    return pos, yaw, tilt


def test_a_flight_outside_its_criteria_gets_the_status_on_every_engine():
    base = simulate(_short())
    assert base.ok
    pos, yaw, tilt = _record_metrics(base)
    cases = [
        ({"position_error": 0.9 * pos}, "position_error"),
        ({"yaw_error": 0.5 * yaw}, "yaw_error"),
        ({"tilt": 0.9 * tilt}, "tilt_high"),
        ({"position_error": 1.1 * pos, "yaw_error": 2 * yaw, "tilt": 1.1 * tilt}, "ok"),
    ]
    scenarios = [_short(**c) for c, _ in cases]
    lockstep = fly_batch(scenarios, threads=1)
    per_flight = fly_batch(scenarios, threads=1, kernel="per-flight")
    for j, (s, (_, expected)) in enumerate(zip(scenarios, cases, strict=True)):
        compiled = simulate(s, engine="compiled")
        python = simulate(s, engine="python")
        for r in (compiled, python):
            assert r.status.value == expected
            assert r.status_step is None
            assert r.flown
        assert lockstep.status[j] == per_flight.status[j] == expected
        assert lockstep.messages[j] == compiled.message == python.message
        assert (compiled.to_dict()["status"], compiled.ok) == (expected, expected == "ok")


def test_criteria_status_survives_save_load_and_summary(tmp_path):
    r = simulate(_short(tilt=1.0))
    assert r.status is FlightStatus.TILT_HIGH
    assert "(flown whole, outside the criteria)" in r.summary()
    back = rpfc.FlightResult.load(r.save(tmp_path / "f.npz"))
    assert back.status is FlightStatus.TILT_HIGH
    assert back.message == r.message


def test_cli_simulate_exits_9_with_one_line(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(scenario_to_toml(_short(1.0, tilt=1.0)))
    assert main(["simulate", str(path)]) == 9
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("rpfc simulate: flight tilt_high (flown whole, outside the criteria)")
    assert "criteria.tilt = 1 deg" in err[0]


def test_summary_splits_ok_flown_diverged_and_errors():
    names = ["ok", "ok", "yaw_error", "saturated", "tilt_exceeded", "error"]
    rows = [
        {"controller": "rpfc", "status": s, **dict.fromkeys(METRICS_SUMMARIZED, float(i))}
        for i, s in enumerate(names)
    ]
    e = summarize(rows)["controllers"]["rpfc"]
    assert (e["runs"], e["ok"], e["flown"], e["errors"]) == (6, 2, 4, 1)
    assert e["outside_criteria_share"] == pytest.approx(2 / 6)
    assert e["diverged_share"] == pytest.approx(1 / 6)
    assert e["metrics"]["ise_x"]["median"] == 1.5  # over the 4 flown: 0, 1, 2, 3


def test_reports_of_a_flight_flown_whole_outside_its_criteria(tmp_path):
    from rpfc.report.figstyle import status_suffix
    from rpfc.report.pages import flight_summary_html, write_flight_page

    r = simulate(_short(1.0, tilt=1.0))
    assert status_suffix(r) == " — tilt_high"  # no stop time: the flight was flown whole
    html = flight_summary_html(r)
    assert "tilt_high" in html
    assert "criteria.tilt = 1 deg" in html
    assert "at step" not in html
    page = write_flight_page(r, tmp_path / "f.html")
    assert "tilt_high" in page.read_text()


_METRIC = st.one_of(
    st.floats(0.0, 1e7),
    st.sampled_from([0.0, 0.25, 2500.0, 2500.5, math.inf, math.nan]),
)


@settings(max_examples=150, deadline=None)
@given(
    rows=st.lists(
        st.tuples(
            _METRIC,  # ise x
            _METRIC,  # ise y
            _METRIC,  # ise z
            st.one_of(st.floats(0.0, 10.0), st.just(math.nan)),  # ise psi
            st.one_of(st.floats(0.0, 90.0), st.sampled_from([50.0, math.nan])),  # tilt
            st.lists(st.one_of(st.floats(0.0, 1.0), st.just(math.nan)), min_size=4, max_size=4),
            st.integers(0, 20000),  # clipped samples
            st.integers(0, 20000),  # recorded samples
            st.sampled_from([0.01, 0.005, 0.02]),  # dt
        ),
        min_size=1,
        max_size=12,
    ),
    position=st.sampled_from([0.5, 0.1, 2.0]),
    averaging=st.sampled_from([20.0, 0.0, 200.0]),
)
def test_within_is_verdicts_ok_for_every_flight(rows, position, averaging):
    crit = CriteriaSpec(position_error=position, averaging_time=averaging)
    cols = list(zip(*rows, strict=True))
    x, y, z, psi, tilt = (np.array(c, dtype=float) for c in cols[:5])
    sat = np.array(cols[5], dtype=float)
    got = within(
        crit,
        ise_xyz=x + y + z,
        ise_psi=psi,
        max_tilt_deg=tilt,
        saturation_max=sat.max(axis=1),
        clipped_steps=np.array(cols[6], dtype=float),
        samples=np.array(cols[7], dtype=float),
        dt=np.array(cols[8], dtype=float),
    )
    for i, (ix, iy, iz, ip, it, s, c, n, dt) in enumerate(rows):
        status, _ = verdict(
            crit,
            ise={"x": ix, "y": iy, "z": iz, "psi": ip},
            max_tilt_deg=it,
            saturation=s,
            clipped_steps=c,
            samples=n,
            dt=dt,
        )
        if got[i]:  # a flight `within` passes, verdict passes (the batch trusts it)
            assert status == "ok", rows[i]
        elif not any(map(math.isnan, s)):  # without a NaN share both take the same max
            assert status != "ok", rows[i]
