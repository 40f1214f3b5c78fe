"""Robustness margins against python-control on three plants (within 1e-6)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rpfc import PFC, RPFC, DesignError, DiscreteModel, closed_loop
from rpfc.analysis import robustness

control = pytest.importorskip("control")

TOL = 1e-6


def double_integrator():
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)


def maglev():
    # x'' = 400 x + 10 u: an unstable pole at +20 rad/s
    return DiscreteModel.from_continuous([[0, 1], [400, 0]], [[0], [10]], [[1, 0]], 0.005)


def two_mass():
    k, c, m1, m2 = 4.0, 0.2, 1.0, 0.5
    A = [
        [0, 1, 0, 0],
        [-k / m1, -c / m1, k / m1, c / m1],
        [0, 0, 0, 1],
        [k / m2, c / m2, -k / m2, -c / m2],
    ]
    B = [[0, 0], [1 / m1, 0], [0, 0], [0, 1 / m2]]
    return DiscreteModel.from_continuous(A, B, [[1, 0, 0, 0], [0, 0, 1, 0]], 0.01)


CASES = {
    "di-pfc": lambda: PFC(double_integrator(), (80, 90, 150), 0.2),
    "di-rpfc": lambda: RPFC(
        double_integrator(), (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5
    ),
    "maglev-pfc": lambda: PFC(maglev(), (10, 20, 40), 0.05),
    "maglev-rpfc": lambda: RPFC(maglev(), (10, 20, 40), 0.05, [[20.0, 1.0]], (10, 20, 40), 0.05),
    "two-mass-rpfc": lambda: RPFC(
        two_mass(), (40, 60, 100), 0.2, [[1, 0.5, 0, 0], [0, 0, 1, 0.5]], (40, 60, 100), 0.3
    ),
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    c = CASES[request.param]()
    return request.param, c, robustness(c)


def _genuine(sys, w, kind):
    """python-control's crossings (poly method) that its own evaluation confirms."""
    z = np.exp(1j * np.asarray(w) * sys.dt)
    # at a pole (z = 1 for a loop with an integrator) python-control returns inf and,
    # unless told not to, warns (here slycot's tb05ad refuses the point, and it falls back)
    v = np.array([complex(sys(zz, warn_infinite=False)) for zz in z])
    if kind == "phase":
        return np.abs(v.imag) <= 1e-6 * np.abs(v)
    return np.abs(np.abs(v) - 1.0) <= 1e-6


def test_loop_closes_back_to_the_closed_loop(case):
    _, c, rep = case
    L = rep.loop
    np.testing.assert_allclose(L.A - L.B @ L.C, closed_loop(c).matrix, atol=1e-12)


def _oracle(sys, lowest, nyq):
    """Crossings of control.stability_margins: its exact 'poly' method, keeping the roots
    its own evaluation of L confirms (for the 6th-order two-mass loops the polynomial
    roots are inaccurate); where none is confirmed, its 'frd' method (interpolated)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _, w180, wc, _ = control.stability_margins(sys, returnall=True, method="poly")
        fgm, fpm, _, fw180, fwc, _ = control.stability_margins(sys, returnall=True, method="frd")
    k180 = _genuine(sys, w180, "phase") & (w180 < nyq) & ((w180 == 0) | (w180 >= lowest))
    kc = _genuine(sys, wc, "gain") & (wc >= lowest)
    phase = (w180[k180], gm[k180]) if k180.any() else (fw180, fgm)
    gain = (wc[kc], pm[kc]) if kc.any() else (fwc, fpm)
    return phase, gain


def test_gain_and_phase_margins_equal_control_stability_margins(case):
    _, _, rep = case
    nyq = np.pi / rep.loop.dt
    for i, ch in enumerate(rep.channels):
        sys = rep.loop.channel(i).to_statespace()
        (w180, gm), (wc, pm) = _oracle(sys, rep.omega[0], nyq)
        # python-control stops short of the Nyquist frequency (z = -1) and below the grid
        inner = [
            (v, g)
            for v, g in zip(ch.phase_crossovers, ch.gain_margins, strict=True)
            if v < nyq * (1 - 1e-12) and (v == 0.0 or v >= rep.omega[0])
        ]
        np.testing.assert_allclose(sorted(v for v, _ in inner), sorted(w180), rtol=TOL)
        np.testing.assert_allclose(sorted(g for _, g in inner), sorted(gm), rtol=TOL, atol=TOL)
        np.testing.assert_allclose(sorted(ch.gain_crossovers), sorted(wc), rtol=TOL)
        np.testing.assert_allclose(sorted(ch.phase_margins), sorted(pm), atol=TOL)
        assert len(ch.phase_margins) >= 1
        # the z = -1 crossing python-control misses: L(-1) real and negative
        Lm1 = complex(sys(-1.0))
        at_nyq = [g for v, g in zip(ch.phase_crossovers, ch.gain_margins, strict=True) if v == nyq]
        if Lm1.real < 0:
            assert at_nyq == [pytest.approx(1 / abs(Lm1), rel=1e-12)]
        else:
            assert at_nyq == []


def test_disk_margins_equal_control_disk_margins(case):
    _, _, rep = case
    for i, ch in enumerate(rep.channels):
        sys = rep.loop.channel(i).to_statespace()
        # at the worst frequency rpfc finds, python-control's disk margin is rpfc's ...
        dm, dgm, dpm = control.disk_margins(sys, np.array([ch.disk_frequency]))
        assert ch.disk_margin == pytest.approx(dm, abs=TOL)
        assert ch.disk_gain_margin == pytest.approx(dgm, abs=TOL)
        assert ch.disk_phase_margin == pytest.approx(dpm, abs=TOL)
        # ... and on the grid alone (no refinement, no z = +-1) it is no smaller
        assert control.disk_margins(sys, rep.omega)[0] >= ch.disk_margin - 1e-12
    if rep.loop.m == 1:
        assert rep.disk_margin == pytest.approx(rep.channels[0].disk_margin, abs=1e-12)


def test_multiloop_disk_margin_equals_control_disk_margins():
    pytest.importorskip("slycot")  # python-control's MIMO disk margins use slycot's ab13md
    rep = robustness(CASES["two-mass-rpfc"]())
    dm, dgm, dpm = control.disk_margins(rep.loop.to_statespace(), np.array([rep.disk_frequency]))
    assert rep.disk_margin == pytest.approx(dm, abs=TOL)
    assert rep.disk_gain_margin == pytest.approx(dgm, abs=TOL)
    assert rep.disk_phase_margin == pytest.approx(dpm, abs=TOL)
    # all channels at once is harder than one at a time
    assert rep.disk_margin <= min(ch.disk_margin for ch in rep.channels) + 1e-12


@pytest.mark.integration  # a 100,000-point frequency sweep per case (~2 s each)
def test_sensitivity_peaks_and_stability_margin_equal_a_dense_control_sweep(case):
    _, _, rep = case
    L = rep.loop.to_statespace()
    m = rep.loop.m
    eye = control.ss([], [], [], np.eye(m), rep.loop.dt)
    S = control.feedback(eye, L)
    w = np.geomspace(rep.omega[0], rep.omega[-1] * (1 - 1e-9), 100_000)

    def peak(sys):
        resp = np.asarray(sys.frequency_response(w, squeeze=False).complex)
        return float(np.max(np.linalg.norm(resp.transpose(2, 0, 1), 2, axis=(1, 2))))

    assert rep.Ms == pytest.approx(peak(S), abs=TOL)
    assert rep.Mt == pytest.approx(peak(eye - S), abs=TOL)
    for i, ch in enumerate(rep.channels):
        Li = rep.loop.channel(i).to_statespace()
        resp = np.asarray(Li.frequency_response(w).complex)
        assert ch.stability_margin == pytest.approx(np.min(np.abs(1 + resp)), abs=TOL)


@pytest.mark.integration  # figures of every example (~6 s in all): kept out of the quick unit run
def test_report_exports_and_figures(case, tmp_path):
    name, _, rep = case
    d = rep.to_dict()
    assert len(d["channels"]) == rep.loop.m
    assert "Ms =" in str(rep)
    rep.bode(tmp_path / f"{name}-bode.png")
    rep.nyquist(tmp_path / f"{name}-nyquist.png")
    assert (tmp_path / f"{name}-bode.png").stat().st_size > 20_000


def test_bad_omega():
    with pytest.raises(DesignError, match="omega"):
        robustness(CASES["di-pfc"](), omega=[1.0])
    with pytest.raises(DesignError, match="Nyquist"):
        robustness(CASES["di-pfc"](), omega=[1.0, 1e4])


def test_three_channel_disk_margin_equals_control_disk_margins():
    pytest.importorskip("slycot")
    # three unit masses in a chain (springs 2 N/m, dampers 0.3 N s/m), a force on each
    k, c = 2.0, 0.3
    K = np.array([[2 * k, -k, 0], [-k, 2 * k, -k], [0, -k, k]])
    Cd = K * (c / k)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-K, -Cd]])
    B = np.vstack([np.zeros((3, 3)), np.eye(3)])
    C = np.hstack([np.eye(3), np.zeros((3, 3))])
    m = DiscreteModel.from_continuous(A, B, C, 0.01)
    S = np.hstack([np.eye(3), 0.5 * np.eye(3)])
    ctrl = RPFC(m, (40, 60, 100), 0.2, S, (40, 60, 100), 0.3)
    rep = robustness(ctrl, omega=np.geomspace(1e-3, np.pi / 0.01, 600))
    dm, dgm, dpm = control.disk_margins(rep.loop.to_statespace(), np.array([rep.disk_frequency]))
    assert rep.disk_margin == pytest.approx(dm, abs=TOL)
    assert rep.disk_gain_margin == pytest.approx(dgm, abs=TOL)
    assert rep.disk_phase_margin == pytest.approx(dpm, abs=TOL)
