"""Named layouts of the arrays between engines, and the per-sample functions both
engines run: each checked against closed forms or an independent reading."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc.campaign import batch
from rpfc.control.kernel import GainPack
from rpfc.quadrotor.dynamics import controller_states_into, euler_rates, quadrotor_derivative
from rpfc.quadrotor.integrators import euler_step_into, rk4_step, rk4_step_into
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim import commands, compiled, disturbances, harness, layout
from rpfc.sim.kinds import COMMAND_KINDS, DISTURBANCE_KINDS, ENGINE_NAMES, FRAMES
from rpfc.sim.result import STATUS_CODES, FlightResult, FlightStatus
from rpfc.sim.runner import ENGINES
from rpfc.sim.scenario import CommandSpec, DisturbanceSpec

finite = st.floats(-5.0, 5.0)
times = st.lists(st.floats(0.0, 200.0), min_size=1, max_size=20).map(np.array)


# ------------------------------------------------------------------ layouts
def test_record_columns_tile_the_record_and_name_flight_result_fields():
    widths = dict(layout.RECORD_COLUMNS)
    assert layout.RECORD_WIDTH == sum(widths.values()) == 16 + 3 + 4 + 3 + 3 + 2 * 9
    covered = np.zeros(layout.RECORD_WIDTH, dtype=int)
    for name, sl in layout.RECORD_SLICES.items():
        assert sl.stop - sl.start == widths[name]
        covered[sl] += 1
    assert covered.tolist() == [1] * layout.RECORD_WIDTH  # no gap, no overlap
    fields = {f.name for f in dataclasses.fields(FlightResult)}
    blocks = [n for n, _ in layout.RECORD_COLUMNS if "." not in n]
    assert set(blocks) <= fields
    assert layout.REC_ROTATIONAL_SIGMA == layout.RECORD_WIDTH - 3


def test_record_arrays_reads_every_column_by_name():
    rec = np.arange(3.0 * layout.RECORD_WIDTH).reshape(3, layout.RECORD_WIDTH)
    blocks, loops = layout.record_arrays(rec, layout.LOOP_NAMES)
    parts = [blocks[n] for n, _ in layout.RECORD_COLUMNS if "." not in n]
    parts += [loops[lp][s] for lp in layout.LOOP_NAMES for s in layout.LOOP_SIGNALS]
    assert np.array_equal(np.hstack(parts), rec)


def test_metric_and_option_names():
    assert batch.METRIC_NAMES is layout.METRIC_NAMES
    assert layout.METRIC_NAMES[:6] == ("ise_x", "ise_y", "ise_z", "ise_phi", "ise_theta", "ise_psi")
    assert layout.METRICS_WIDTH == 12
    assert layout.MET_MAX_ROTOR_SPEED == 11
    assert len(set(layout.OPTION_NAMES)) == len(layout.OPTION_NAMES) == 10
    assert {layout.OPTION_NAMES[i] for i in (layout.OPT_TILT, layout.OPT_POSITION)} == {
        "tilt",
        "position",
    }


def test_status_codes_follow_flight_status():
    assert tuple(s.value for s in FlightStatus) == STATUS_CODES
    assert compiled.STATUS_CODES is STATUS_CODES
    for s in FlightStatus:
        assert FlightStatus.from_code(s.code) is s
    assert FlightStatus.OK.code == harness.OK == 0
    assert STATUS_CODES[harness.TILT_EXCEEDED] == "tilt_exceeded"
    assert ENGINES == ENGINE_NAMES


def test_gain_pack_is_a_named_tuple():
    assert GainPack._fields == ("is_rpfc", "Kx", "Kc", "S", "Ksigma", "SAmI", "SB")
    frozen = dataclasses.fields(compiled.CompiledFlight)
    assert "metrics" in {f.name for f in frozen}


# ------------------------------------------------------------------ commands
@given(times, st.tuples(finite, finite, finite), st.floats(0.0, 3.0), st.floats(0.0, 100.0))
@settings(max_examples=40, deadline=None)
def test_commands_equal_the_closed_forms(t, a, w, start):
    cx, cy, cz = a
    expected = {
        "paper": np.column_stack(
            [cx * np.sin(w * t), cy * (1 - np.cos(w * t)), np.full_like(t, -cz)]
        ),
        "as-printed": np.column_stack(
            [cx * np.sin(w * t), cy * np.cos(w * t), np.full_like(t, cz)]
        ),
        "hover": np.zeros((t.size, 3)),
        "step": np.where((t >= start)[:, None], np.array(a)[None, :], 0.0),
    }
    assert set(expected) == set(COMMAND_KINDS)
    for kind, ref in expected.items():
        values = {"amplitude": a, "angular_frequency": w, "start": start}
        reads = commands.COMMAND_KEYS[kind]  # the other keys are refused
        comp = CommandSpec(kind=kind, **{k: v for k, v in values.items() if k in reads}).build()
        got = comp(t)
        np.testing.assert_allclose(got, ref, rtol=1e-15, atol=1e-15, err_msg=kind)
        # the batch kernel's per-sample call gives the very same numbers
        row = np.empty(3)
        for k in range(t.size):
            commands.command_sample_into(comp.parameters(), float(t[k]), row)
            assert row.tolist() == got[k].tolist()
        assert int(comp.parameters()[commands.CMD_CODE]) == COMMAND_KINDS.index(kind)


def test_hover_command_holds_its_position():
    assert commands.HoverCommand((1.0, -2.0, 3.0))(np.zeros(2)).tolist() == [[1.0, -2.0, 3.0]] * 2


# ------------------------------------------------------------------ disturbances
@given(
    times,
    st.tuples(finite, finite, finite),
    st.tuples(finite, finite, finite),
    st.floats(0.0, 3.0),
    st.sampled_from(FRAMES),
)
@settings(max_examples=40, deadline=None)
def test_disturbances_equal_the_closed_forms(t, f, m, w, frame):
    F, M = np.array(f)[None, :], np.array(m)[None, :]
    expected = {
        "none": (np.zeros((t.size, 3)), np.zeros((t.size, 3))),
        "constant": (np.repeat(F, t.size, 0), np.repeat(M, t.size, 0)),
        "periodic": (np.cos(w * t)[:, None] * F, np.sin(w * t)[:, None] * M),
    }
    assert set(expected) == set(DISTURBANCE_KINDS)
    for kind, (fr, mr) in expected.items():
        values = {"force": f, "moment": m, "angular_frequency": w, "frame": frame}
        reads = disturbances.DISTURBANCE_KEYS[kind]  # the other keys are refused
        comp = DisturbanceSpec(kind=kind, **{k: v for k, v in values.items() if k in reads}).build()
        got_f, got_m = comp(t)
        np.testing.assert_allclose(got_f, fr, rtol=1e-15, atol=1e-15, err_msg=kind)
        np.testing.assert_allclose(got_m, mr, rtol=1e-15, atol=1e-15, err_msg=kind)
        row = np.empty(disturbances.DISTURBANCE_INPUT_WIDTH)
        body, inertial = slice(0, 3), slice(6, 9)
        for k in range(t.size):
            disturbances.disturbance_input_into(comp.parameters(), float(t[k]), row)
            assert row[3:6].tolist() == got_m[k].tolist()
            on, off = (inertial, body) if frame == "inertial" else (body, inertial)
            assert row[on].tolist() == got_f[k].tolist()
            assert row[off].tolist() == [0.0, 0.0, 0.0]


# ------------------------------------------------------------------ harness
def _opts(omin=0.0, omax=1e9, delay=0, tilt=1.0, tilt_steps=3, position=100.0, singular=1.5):
    o = np.zeros(len(layout.OPTION_NAMES))
    values = {
        "omega_min": omin,
        "omega_max": omax,
        "delay_steps": delay,
        "tilt": tilt,
        "tilt_steps": tilt_steps,
        "position": position,
        "attitude_singular": singular,
    }
    for name, v in values.items():
        o[layout.OPTION_NAMES.index(name)] = v
    return o


@given(st.integers(0, 4), st.lists(st.floats(-10.0, 10.0), min_size=4, max_size=40))
@settings(max_examples=40, deadline=None)
def test_actuation_delays_by_whole_samples_and_saturates(delay, values):
    opts = _opts(omin=-5.0, omax=5.0, delay=delay)
    x0 = np.zeros(16)
    x0[12:16] = (1.0, 2.0, 3.0, 4.0)
    queue = harness.command_queue(opts, x0)
    sat, w = np.zeros(4), np.zeros(13)
    cmds = [np.full(4, v) + np.arange(4) for v in values]
    for k, c in enumerate(cmds):
        harness.actuate_into(queue, k, c, -5.0, 5.0, sat, w)
        sent = cmds[k - delay] if k >= delay else x0[12:16]  # a FIFO of depth `delay`
        assert w[0:4].tolist() == np.clip(sent, -5.0, 5.0).tolist()
    n_sat = sum(
        (np.abs(cmds[k - delay] if k >= delay else x0[12:16]) > 5.0) for k in range(len(cmds))
    )
    assert sat.tolist() == np.asarray(n_sat, dtype=float).tolist()


def test_status_checks_in_order():
    opts = _opts(tilt=0.5, tilt_steps=2, position=10.0, singular=1.4)
    x = np.zeros(16)
    assert harness.status_code(x, opts, 0) == FlightStatus.OK.code
    x[0] = 11.0
    assert FlightStatus.from_code(harness.status_code(x, opts, 0)) is FlightStatus.POSITION_DIVERGED
    assert FlightStatus.from_code(harness.status_code(x, opts, 2)) is FlightStatus.TILT_EXCEEDED
    x[7] = 1.4
    assert FlightStatus.from_code(harness.status_code(x, opts, 2)) is FlightStatus.ATTITUDE_SINGULAR
    x[3] = math.nan
    assert FlightStatus.from_code(harness.status_code(x, opts, 2)) is FlightStatus.NON_FINITE
    y = np.zeros(16)
    y[6] = 0.6
    assert harness.tilt_count_after(y, opts, 4) == 5
    assert harness.tilt_count_after(np.zeros(16), opts, 4) == 0


# ------------------------------------------------------------------ Euler rates, integrators
@given(st.floats(-1.4, 1.4), st.floats(-1.4, 1.4), st.tuples(finite, finite, finite))
def test_controller_states_use_the_euler_rate_matrix(phi, theta, om):
    x = np.zeros(16)
    x[0:6] = np.arange(6.0)
    x[6:9] = (phi, theta, 0.3)
    x[9:12] = om
    xt, xr = np.empty(6), np.empty(6)
    c = controller_states_into(x, xt, xr)
    # R_r(eta) of eq. 64 written as a matrix, an independent reading
    sp, cp, tt, ct = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
    Rr = np.array([[1, sp * tt, cp * tt], [0, cp, -sp], [0, sp / ct, cp / ct]])
    np.testing.assert_allclose(xr[3:6], Rr @ np.array(om), rtol=1e-12, atol=1e-12)
    assert xr[3:6].tolist() == euler_rates(phi, theta, np.array(om)).tolist()
    assert xt.tolist() == x[0:6].tolist()
    assert xr[0:3].tolist() == x[6:9].tolist()
    assert c == pytest.approx(math.cos(phi) * math.cos(theta), rel=1e-15)
    dx = quadrotor_derivative(x, np.zeros(13), QuadrotorParams().as_vector())
    np.testing.assert_allclose(dx[6:9], Rr @ np.array(om), rtol=1e-12, atol=1e-12)


def test_in_place_integrators_equal_the_functional_ones():
    par = QuadrotorParams()
    p = par.as_vector()
    rng = np.random.default_rng(3)
    x = rng.normal(scale=0.3, size=16)
    x[12:16] += 500.0
    w = np.concatenate([rng.uniform(480, 520, 4), rng.normal(size=9)])
    work = [np.empty(16) for _ in range(5)]
    y = x.copy()
    rk4_step_into(y, w, p, 0.01, *work)
    assert y.tolist() == rk4_step(quadrotor_derivative, x, w, p, 0.01).tolist()
    z = x.copy()
    euler_step_into(z, w, p, 0.01, *work)
    assert z.tolist() == (x + 0.01 * quadrotor_derivative(x, w, p)).tolist()
    # RK4 of x' = -x over one step: the Taylor polynomial of exp(-h) to 4th order
    h = 0.1
    got = rk4_step(lambda v, w_, p_: -v, np.array([1.0]), np.zeros(0), np.zeros(0), h)[0]
    assert got == pytest.approx(1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24, rel=1e-15)


# ------------------------------------------------------------------ the work row and packing
def test_work_row_tiles_the_row_without_the_stages():
    widths = dict(layout.WORK_ROW)
    assert widths["x"] == widths["x_measured"] == 16
    assert widths["translational"] == widths["rotational"] == 6 + 10 * 3
    assert sum(dict(layout.LOOP_BLOCK).values()) == widths["translational"]
    starts = layout.WORK_START
    assert not {"k1", "k2", "k3", "k4", "tmp", "w"} & set(starts)  # in the plant's lanes
    # x 16, its trig 6, x_measured 16, two loop blocks of 36, eta_c 3, zeta_c 3,
    # omega_c 4, d 9 (the disturbance inputs, w[4:13]), Fz, ctilt, min_ctilt,
    # command_from: 133 floats, padded to 136
    assert widths["trig"] == 6  # cos, sin of the three Euler angles
    assert widths["d"] == 9  # the plant input's disturbance part
    assert sum(widths.values()) == 16 + 6 + 16 + 2 * 36 + 3 + 3 + 4 + 9 + 4 == 133
    assert layout.WORK_WIDTH == 136
    ends = sorted((starts[n], starts[n] + w) for n, w in layout.WORK_ROW)
    assert all(a[1] == b[0] for a, b in itertools.pairwise(ends))  # no gap, no overlap
    assert layout.WORK_WIDTH % 8 == 0
    assert ends[-1][1] <= layout.WORK_WIDTH < ends[-1][1] + 8
    assert (layout.X_ANGLES, layout.X_ROTORS, layout.W_DISTURBANCE) == (6, 12, 4)


def test_pack_runs_fills_each_named_field_from_the_scenario():
    from rpfc import paper_scenario
    from rpfc.sim.designs import flight_packs
    from rpfc.sim.packing import RunInputs, pack_runs

    s = paper_scenario("rpfc", 3)
    ins, errors = pack_runs([ValueError("bad run"), s])
    assert errors == ["bad run", None]
    assert set(RunInputs._fields) >= {"Kx", "S", "Bm", "opts", "K", "dt"}
    gt, gr, mt, mr = flight_packs(s)
    for j, (g, lim) in enumerate(((gt, mt), (gr, mr))):
        np.testing.assert_array_equal(ins.Kx[1, j], g.Kx)
        np.testing.assert_array_equal(ins.Ks[1, j], g.Ksigma)
        np.testing.assert_array_equal(ins.Bm[1, j], g.SB)
        assert ins.lim[1, j] == lim.limited
    assert ins.K.tolist() == [1, 10_001]  # the failed row is a one-sample placeholder
    assert ins.dt[1] == s.simulation.dt
    np.testing.assert_array_equal(ins.pp[1], s.plant_vehicle.as_vector())
    sub = ins.rows(np.array([1]))
    assert isinstance(sub, RunInputs)
    assert sub.K.tolist() == [10_001]
