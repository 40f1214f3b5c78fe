"""Stability verdict with a tolerance, warnings at the caller, coincidence times, reset."""

from __future__ import annotations

import inspect
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from rpfc import (
    PFC,
    RPFC,
    ControllerStateError,
    DesignError,
    DiscreteModel,
    UnstableDesignWarning,
    closed_loop,
    design_pfc,
)
from rpfc.cli import main
from rpfc.control.augmented import stability_verdict


def di(dt=0.01):
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], dt)


def di2(dt=0.01):
    """Two decoupled double integrators (a 2x2 plant)."""
    a = np.kron(np.eye(2), [[0, 1], [0, 0]])
    return DiscreteModel.from_continuous(
        a, np.kron(np.eye(2), [[0], [1]]), np.kron(np.eye(2), [[1, 0]]), dt
    )


@pytest.mark.parametrize(
    ("rho", "verdict"),
    [
        (0.5, "STABLE"),
        (1 - 2e-6, "STABLE"),
        (1 - 1e-6, "MARGINAL"),
        (1 - 1e-15, "MARGINAL"),
        (1.0, "MARGINAL"),
        (1 + 1e-6, "MARGINAL"),
        (1 + 2e-6, "UNSTABLE"),
        (np.inf, "UNSTABLE"),
    ],
)
def test_verdict_bands(rho, verdict):
    assert stability_verdict(rho, 1e-6) == verdict


@pytest.mark.parametrize("plant", [di, di2])
def test_points_1_2_3_on_double_integrators_are_marginal(plant):
    # The one-step dead-beat part of the law puts an eigenvalue at z = -1 exactly:
    # with points (1, 2, 3) the law inverts the plant's zero at z = -1 (ZOH of 1/s^2).
    with pytest.warns(UnstableDesignWarning, match="marginal"):
        c = PFC(plant(), (1, 2, 3), 0.2)
    rep = closed_loop(c)
    assert rep.verdict == "MARGINAL"
    assert not rep.stable
    assert np.min(np.abs(rep.eigenvalues + 1.0)) < 1e-9
    assert "MARGINAL" in str(rep)
    assert closed_loop(c, tolerance=0.0).verdict in {"STABLE", "UNSTABLE"}  # rounding decides


def test_design_cli_exits_4_on_marginal_and_0_on_stable(tmp_path, capsys):
    text = Path("examples/double_integrator.toml").read_text()
    good = tmp_path / "good.toml"
    good.write_text(text)
    bad = tmp_path / "bad.toml"
    bad.write_text(
        text.replace("coincidence_points = [80, 90, 150]", "coincidence_points = [1, 2, 3]")
    )
    assert main(["design", str(good)]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableDesignWarning)
        assert main(["design", str(bad)]) == 4
    assert "RPFC closed loop: MARGINAL" in capsys.readouterr().out


def test_unstable_warning_points_at_the_callers_line():
    m = DiscreteModel([[0.5, 0.0], [0.0, 0.8]], [[1.0], [1.0]], [[5.0, -4.0]], 0.1)
    for build in (
        lambda: PFC(m, (1, 5, 10), 0.3),
        lambda: design_pfc(m, (1, 5, 10), 0.3),
        lambda: RPFC(m, (1, 5, 10), 0.3, [[1.0, 1.0]], (1, 5, 10), 0.3),
    ):
        with pytest.warns(UnstableDesignWarning) as rec:
            build()
        assert Path(rec[0].filename).resolve() == Path(__file__).resolve()


def test_coincidence_times_in_seconds_equal_the_points_in_samples():
    m = di(0.01)
    a = PFC(m, (80, 90, 150), 0.2)
    b = PFC(m, time_constant=0.2, coincidence_times=(0.8, 0.9, 1.5))
    np.testing.assert_array_equal(a.Kx, b.Kx)
    assert b.design.coincidence_points == (80, 90, 150)
    r1 = RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    r2 = RPFC(
        m,
        time_constant=0.2,
        switching_matrix=[[1.0, 10.0]],
        sigma_time_constant=0.5,
        coincidence_times=(0.8, 0.9, 1.5),
        sigma_coincidence_times=(1.0, 1.1, 2.0),
    )
    np.testing.assert_array_equal(r1.design.Ksigma, r2.design.Ksigma)
    assert r2.design.sigma_coincidence_points == (100, 110, 200)
    # the same times at another dt give rescaled points
    assert PFC(
        di(0.005), time_constant=0.2, coincidence_times=(0.8, 0.9, 1.5)
    ).design.coincidence_points == (160, 180, 300)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"coincidence_times": (0.8, 0.905)},
            r"coincidence_times\[1\] = 0.905 s is not on a sample",
        ),
        ({"coincidence_points": (80,), "coincidence_times": (0.8,)}, "not both"),
        ({}, "coincidence_points must be a sequence"),
        ({"coincidence_times": (0.8, True)}, r"coincidence_times\[1\] must be a number"),
    ],
)
def test_bad_coincidence_times(kwargs, match):
    with pytest.raises(DesignError, match=match):
        PFC(di(), time_constant=0.2, **kwargs)


def test_pfc_and_rpfc_both_raise_before_reset():
    m = di()
    for c in (
        PFC(m, (80, 90, 150), 0.2),
        RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5),
    ):
        with pytest.raises(ControllerStateError, match="before reset"):
            c.step([0.0, 0.0], [1.0])
        c2 = type(c).from_design(c.design)
        with pytest.raises(ControllerStateError, match="before reset"):
            c2.step([0.0, 0.0], [1.0])
        c.reset([0.0, 0.0])
        assert c.step([0.0, 0.0], [1.0]).shape == (1,)


@pytest.mark.parametrize("cls", [PFC, RPFC])
def test_every_parameter_is_documented_with_a_unit_or_type(cls):
    doc = inspect.getdoc(cls) or ""
    for name in inspect.signature(cls).parameters:
        if name == "options":
            continue
        assert re.search(rf"^\s*(\w+, )*{name}\b.*:", doc, re.M), f"{cls.__name__}: {name}"
    for name in ("time_constant", "coincidence_points"):
        block = doc.split(f"{name} :")[1].split("\n    ")[1]
        assert re.search(r"\b(s|samples)\b", block), (name, block)
