"""``rpfc design PLANT.toml [--json FILE]``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rpfc import UnstableDesignWarning
from rpfc.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

_SIGMA = "sigma_coincidence_points = [100, 110, 200]\nsigma_time_constant = 0.5\n"
GOOD = """\
[plant]
form = "continuous"
A = [[0.0, 1.0], [0.0, 0.0]]
B = [[0.0], [1.0]]
C = [[1.0, 0.0]]
dt = 0.01

[controller]
kind = "pfc"
coincidence_points = [80, 90, 150]
time_constant = 0.2
"""


def reference_gains(A, B, C, dt, points, T):
    """Kx, Kc of eq. 21-22 from scratch (direct sums for beta)."""
    n, m = B.shape
    N = len(points)
    beta = np.zeros((N * m, N * m))
    W = np.zeros((N * m, n))
    lam = [1.0 - np.exp(-i * dt / T) for i in points]
    for jj, i in enumerate(points):
        for p in range(N):
            acc = np.zeros((m, m))
            for j in range(i):
                acc += (
                    C
                    @ np.linalg.matrix_power(A, i - 1 - j)
                    @ B
                    * (1.0 if p == 0 else (j * dt) ** p)
                )
            beta[jj * m : (jj + 1) * m, p * m : (p + 1) * m] = acc
        W[jj * m : (jj + 1) * m] = (1 - lam[jj]) * C - C @ np.linalg.matrix_power(A, i)
    Linv = np.linalg.inv(beta)[:m]
    return Linv @ W, Linv @ np.kron(np.reshape(lam, (-1, 1)), np.eye(m))


def test_design_double_integrator_example(tmp_path, capsys):
    out = tmp_path / "design.json"
    rc = main(["design", str(EXAMPLES / "double_integrator.toml"), "--json", str(out)])
    captured = capsys.readouterr()
    assert rc == 0
    assert "STABLE" in captured.out
    assert "UNSTABLE" not in captured.out
    assert captured.err == ""
    data = json.loads(out.read_text())
    for key in ("Kx", "Kc", "eigenvalues", "spectral_radius", "stable"):
        assert key in data
    assert data["stable"] is True
    # Independent values: ZOH double integrator with dt = 0.01 (closed form), Table-2 points.
    dt = 0.01
    A = np.array([[1.0, dt], [0.0, 1.0]])
    B = np.array([[dt**2 / 2], [dt]])
    C = np.array([[1.0, 0.0]])
    Kx, Kc = reference_gains(A, B, C, dt, (80, 90, 150), 0.2)
    np.testing.assert_allclose(data["Kx"], Kx, rtol=1e-8)
    np.testing.assert_allclose(data["Kc"], Kc, rtol=1e-8)
    # RPFC example: 2 states + 1 z, so 3 eigenvalues; spectral radius is their largest modulus.
    eig = np.array([complex(re, im) for re, im in data["eigenvalues"]])
    assert eig.shape == (3,)
    assert data["spectral_radius"] == pytest.approx(np.max(np.abs(eig)), rel=1e-12)
    assert data["spectral_radius"] < 1.0
    # Block-triangular structure: the PFC poles eig(A + B Kx) are among the RPFC poles.
    pfc_eig = np.linalg.eigvals(A + B @ Kx)
    for lam in pfc_eig:
        assert np.min(np.abs(eig - lam)) < 1e-8
    assert data["controller"]["kind"] == "rpfc"
    assert data["controller"]["sigma_reference"] == "decay"


def test_design_without_json_and_pfc_kind(tmp_path, capsys):
    f = tmp_path / "pfc.toml"
    f.write_text(GOOD)
    assert main(["design", str(f)]) == 0
    out = capsys.readouterr().out
    assert "PFC closed loop: STABLE" in out
    assert "Kx =" in out
    assert "Kc =" in out


def test_design_paper_translational_example(capsys):
    assert main(["design", str(EXAMPLES / "paper_translational.toml")]) == 0
    out = capsys.readouterr().out
    assert "RPFC closed loop: STABLE" in out


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (GOOD.replace("dt = 0.01", "dt = 0.01\nfoo = 1"), "plant.foo; allowed keys in [plant]"),
        (
            GOOD.replace("time_constant = 0.2", "time_constant = 0.2\ncoincidence_pts = [1]"),
            "controller.coincidence_pts; allowed keys in [controller]",
        ),
        (GOOD + "\n[extra]\na = 1\n", "unknown key extra; allowed keys in [top level]"),
    ],
)
def test_unknown_key_exits_2_and_names_it(tmp_path, capsys, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["design", str(f)]) == 2
    captured = capsys.readouterr()
    assert needle in captured.err
    assert "unknown key" in captured.err
    assert captured.err.startswith("rpfc design: error:")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (GOOD.replace("time_constant = 0.2\n", ""), "'time_constant'"),
        (GOOD.replace("dt = 0.01\n", ""), "'dt'"),
        (GOOD.replace('kind = "pfc"', 'kind = "rpfc"'), "'switching_matrix'"),
        (GOOD.split("[controller]")[0], "'controller'"),
    ],
)
def test_missing_key_exits_2_and_names_it(tmp_path, capsys, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["design", str(f)]) == 2
    captured = capsys.readouterr()
    assert needle in captured.err
    assert "missing the key" in captured.err


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[plant\n", "not valid TOML"),
        (GOOD.replace("dt = 0.01", "dt = 0.0"), "plant.dt must be positive (s), got 0.0"),
        (GOOD.replace('form = "continuous"', 'form = "analog"'), "plant.form"),
        (GOOD.replace('kind = "pfc"', 'kind = "mpc"'), "controller.kind"),
        (GOOD.replace("[80, 90, 150]", "[80, 80, 150]"),
         "controller.coincidence_points must be strictly increasing"),
        (GOOD.replace('kind = "pfc"', 'kind = "rpfc"') + _SIGMA
         + 'switching_matrix = {method = "place", poles = [0.9, 0.8]}\n',
         "controller.switching_matrix.poles must hold n - m = 1 values, got 2"),
        (GOOD.replace('kind = "pfc"', 'kind = "rpfc"') + _SIGMA
         + 'switching_matrix = {method = "lq", Q = [[1.0, 0.0], [0.0, -1.0]]}\n',
         "controller.switching_matrix.Q must be positive definite"),
        (GOOD.replace('kind = "pfc"', 'kind = "rpfc"') + _SIGMA
         + "switching_matrix = [[1.0, 10.0, 3.0]]\n",
         "controller.switching_matrix must have shape (m, n) = (1, 2), got (1, 3)"),
        (GOOD.replace("[0.0, 0.0]]\nB", "[0.0, 1000.0]]\nB"),
         "beta has non-finite entries: the plant's numbers overflow"),
    ],
)  # fmt: skip
def test_invalid_content_exits_2(tmp_path, capsys, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["design", str(f)]) == 2
    err = capsys.readouterr().err
    assert needle in err
    assert "RuntimeWarning" not in err  # numpy's own warnings do not reach the user


def test_missing_file_exits_2(tmp_path, capsys):
    assert main(["design", str(tmp_path / "nope.toml")]) == 2
    assert "not found" in capsys.readouterr().err


def test_switching_matrix_methods_in_toml(tmp_path, capsys):
    base = GOOD.replace('kind = "pfc"', 'kind = "rpfc"') + (
        "sigma_coincidence_points = [100, 110, 200]\nsigma_time_constant = 0.5\n"
    )
    for spec in ('{method = "place", poles = [0.999]}', '{method = "lq"}'):
        f = tmp_path / "s.toml"
        f.write_text(base + f"switching_matrix = {spec}\n")
        assert main(["design", str(f)]) == 0
    capsys.readouterr()
    f.write_text(base + 'switching_matrix = {method = "magic"}\n')
    assert main(["design", str(f)]) == 2
    assert "controller.switching_matrix.method must be one of 'place', 'lq'" in (
        capsys.readouterr().err
    )


def test_unstable_design_exits_3(tmp_path, capsys):
    # Plant with a zero at z = 2 and first point 1: the PFC law cancels the zero (unstable).
    f = tmp_path / "nmp.toml"
    f.write_text(
        '[plant]\nform = "discrete"\nA = [[0.5, 0.0], [0.0, 0.8]]\nB = [[1.0], [1.0]]\n'
        'C = [[5.0, -4.0]]\ndt = 0.1\n\n[controller]\nkind = "pfc"\n'
        "coincidence_points = [1, 5, 10]\ntime_constant = 0.3\n"
    )
    with pytest.warns(UnstableDesignWarning):
        rc = main(["design", str(f)])
    assert rc == 3
    assert "UNSTABLE" in capsys.readouterr().out


def test_design_guide_shows_the_whole_output_of_rpfc_design(monkeypatch, capsys):
    """docs/guide/design.md quotes what ``rpfc design examples/double_integrator.toml``
    prints, to the last line (Diagnostics and Step response included)."""
    import re
    from pathlib import Path

    from rpfc.cli import main

    root = Path(__file__).resolve().parents[2]
    guide = (root / "docs" / "guide" / "design.md").read_text()
    shown = re.search(r"The output of the first command:\n\n```text\n(.*?)```", guide, re.S)
    assert shown is not None
    monkeypatch.chdir(root)
    assert main(["design", "examples/double_integrator.toml"]) == 0
    printed = capsys.readouterr().out
    assert "Diagnostics:" in printed
    assert "Step response" in printed
    assert shown.group(1) == printed
