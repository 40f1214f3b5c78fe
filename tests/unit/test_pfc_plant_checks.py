"""design_pfc refuses a plant whose input does not move its output with that cause (not
"beta is singular ... spread the points"): B = 0, C = 0, or an input direction without
effect, checked against scipy's simulation of the plant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from rpfc import DesignError, DiscreteModel
from rpfc.cli import main
from rpfc.control.pfc import design_pfc
from rpfc.control.rpfc import design_rpfc

ROOT = Path(__file__).resolve().parents[2]


def test_zero_b_says_the_input_has_no_effect():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [0]], [[1, 0]], 0.01)
    with pytest.raises(DesignError, match=r"^the input has no effect on the plant: B is all zero"):
        design_pfc(m, (80, 90, 150), 0.2)
    with pytest.raises(DesignError, match="B is all zero"):
        design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)


def test_zero_c_says_the_output_sees_nothing():
    m = DiscreteModel([[0.9]], [[1.0]], [[0.0]], 0.1)
    with pytest.raises(DesignError, match="C is all zero"):
        design_pfc(m, (2, 4), 0.3)


def test_uncontrollable_channel_names_the_input_without_effect():
    # u enters only x2, y reads only x1, and x1, x2 are decoupled: y never moves
    m = DiscreteModel([[0.5, 0.0], [0.0, 0.7]], [[0.0], [1.0]], [[1.0, 0.0]], 0.01)
    with pytest.raises(DesignError, match=r"^the input has no effect on the output") as info:
        design_pfc(m, (1, 2), 0.05)
    assert "spread the points" not in str(info.value)
    _, y, _ = signal.dlsim((m.A, m.B, m.C, np.zeros((1, 1)), m.dt), np.ones(200))
    assert np.all(y == 0.0)  # scipy: the step response is zero at every sample


def test_two_inputs_with_one_effect_name_the_direction():
    A = np.diag([0.5, 0.7])
    B = np.array([[1.0, 2.0], [1.0, 2.0]])  # the columns are parallel: rank 1
    C = np.eye(2)
    with pytest.raises(DesignError, match=r"the input direction u = \[") as info:
        design_pfc(DiscreteModel(A, B, C, 0.01), (1, 2, 3), 0.05)
    text = str(info.value)
    v = np.array([float(x) for x in text.split("u = [")[1].split("]")[0].split(",")])
    # scipy: a step along v moves nothing, along the other direction it does
    sys = (A, B, C, np.zeros((2, 2)), 0.01)
    _, y, _ = signal.dlsim(sys, np.tile(v, (50, 1)))
    np.testing.assert_allclose(y, 0.0, atol=1e-3)  # v is printed to 4 decimals
    _, y2, _ = signal.dlsim(sys, np.tile([1.0, 0.0], (50, 1)))
    assert np.max(np.abs(y2)) > 1.0


def test_a_controllable_plant_still_designs():
    m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    assert design_pfc(m, (80, 90, 150), 0.2).Kx.shape == (1, 2)


def test_cli_design_with_zero_b(tmp_path, capsys):
    text = (ROOT / "examples" / "double_integrator.toml").read_text()
    bad = tmp_path / "zero-b.toml"
    bad.write_text(text.replace("B = [[0.0], [1.0]]", "B = [[0.0], [0.0]]"))
    assert "B = [[0.0], [0.0]]" in bad.read_text()
    assert main(["design", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "the input has no effect on the plant: B is all zero" in err[0]
    assert "spread the points" not in err[0]


def test_ill_conditioned_basis_gives_the_points_times():
    """A period far too short for the plant (a 0.1 s lag sampled at 1 ns): the points
    (80, 90, 150) span 80 ns to 150 ns, where the plant hardly moves; the error says so
    in seconds (80 x 1e-9 s, 150 x 1e-9 s) beside the points in samples."""
    m = DiscreteModel.from_continuous([[-10.01]], [[1.0]], [[1.0]], 1e-9)
    with pytest.raises(DesignError, match=r"span 8e-08 to 1\.5e-07 s at dt = 1e-09 s") as info:
        design_pfc(m, (80, 90, 150), 0.2)
    assert "beta is singular or ill-conditioned" in str(info.value)
    # gamma: sliding points (100, 200, 300) at 1 ns through the paper's kind of surface
    di = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 1e-9)
    with pytest.raises(DesignError, match=r"(beta|gamma) .*span [0-9.e+-]+ to [0-9.e+-]+ s"):
        design_rpfc(di, (2, 3), 1e-9, [[1.0, 10.0]], (100, 200, 300), 0.5)
