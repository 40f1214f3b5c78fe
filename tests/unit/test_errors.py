"""Bad input: typed errors that name the parameter."""

from __future__ import annotations

import numpy as np
import pytest

import rpfc
from rpfc import (
    PFC,
    RPFC,
    ControllerStateError,
    DesignError,
    DiscreteModel,
    design_pfc,
    design_rpfc,
    pfc_step,
    rpfc_step,
)
from rpfc.control.basis import basis_matrix

DT = 0.01


def di() -> DiscreteModel:
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], DT)


def rpfc_args(**over):
    args = {
        "model": di(),
        "coincidence_points": (80, 90, 150),
        "time_constant": 0.2,
        "switching_matrix": [[1.0, 10.0]],
        "sigma_coincidence_points": (100, 110, 200),
        "sigma_time_constant": 0.5,
        "sigma_reference": "decay",
    }
    args.update(over)
    return args


def test_error_hierarchy():
    assert issubclass(DesignError, ValueError)
    assert issubclass(DesignError, rpfc.RpfcError)
    assert issubclass(ControllerStateError, RuntimeError)
    assert issubclass(rpfc.UnstableDesignWarning, UserWarning)


# ------------------------------------------------------------ plant


def test_non_square_plant():
    with pytest.raises(DesignError, match=r"square.*B has 2 input.*C has 1 output"):
        DiscreteModel(np.eye(3), np.ones((3, 2)), np.ones((1, 3)), DT)
    with pytest.raises(DesignError, match="square"):
        DiscreteModel.from_continuous(np.eye(3), np.ones((3, 1)), np.ones((2, 3)), DT)


@pytest.mark.parametrize(
    ("A", "B", "C", "match"),
    [
        (np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 3)), r"A must be square .* shape \(2, 3\)"),
        (np.eye(2), np.ones((3, 1)), np.ones((1, 2)), r"B must have n = 2 rows .* shape \(3, 1\)"),
        (
            np.eye(2),
            np.ones((2, 1)),
            np.ones((1, 3)),
            r"C must have n = 2 columns .* shape \(1, 3\)",
        ),
        (np.ones((2, 2, 2)), np.ones((2, 1)), np.ones((1, 2)), "A must be 2-D"),
        (np.zeros((0, 0)), np.ones((2, 1)), np.ones((1, 2)), "A must not be empty"),
        ("abc", np.ones((2, 1)), np.ones((1, 2)), "A must be a numeric array"),
    ],
)
def test_dimension_mismatch(A, B, C, match):
    with pytest.raises(DesignError, match=match):
        DiscreteModel(A, B, C, DT)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("which", ["A", "B", "C"])
def test_non_finite_entries(bad, which):
    mats = {"A": np.eye(2), "B": np.ones((2, 1)), "C": np.ones((1, 2))}
    mats[which] = mats[which].copy()
    mats[which].flat[0] = bad
    with pytest.raises(DesignError, match=f"{which} has non-finite entries"):
        DiscreteModel(mats["A"], mats["B"], mats["C"], DT)
    with pytest.raises(DesignError, match=f"{which} has non-finite entries"):
        DiscreteModel.from_continuous(mats["A"], mats["B"], mats["C"], DT)


@pytest.mark.parametrize("dt", [0.0, -0.01, np.nan, np.inf, "x", None])
def test_dt_not_positive(dt):
    with pytest.raises(DesignError, match="dt must be a positive number"):
        DiscreteModel(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), dt)
    with pytest.raises(DesignError, match="dt must be a positive number"):
        DiscreteModel.from_continuous(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), dt)


# ------------------------------------------------------------ coincidence points


@pytest.mark.parametrize("points", [(80, 80, 150), (90, 80, 150), (150, 90, 80)])
def test_points_not_strictly_increasing(points):
    with pytest.raises(DesignError, match="coincidence_points must be strictly increasing"):
        design_pfc(di(), points, 0.2)
    with pytest.raises(DesignError, match="sigma_coincidence_points must be strictly increasing"):
        design_rpfc(**rpfc_args(sigma_coincidence_points=points))


@pytest.mark.parametrize(
    "points", [(0, 90, 150), (-1, 90, 150), (1.5, 90, 150), (True, 90, 150), ("a", 90, 150)]
)
def test_points_not_positive_integers(points):
    with pytest.raises(DesignError, match="coincidence_points must be positive integers"):
        design_pfc(di(), points, 0.2)
    with pytest.raises(DesignError, match="sigma_coincidence_points must be positive integers"):
        design_rpfc(**rpfc_args(sigma_coincidence_points=points))


@pytest.mark.parametrize("points", [80, "80", None])
def test_points_not_a_sequence(points):
    with pytest.raises(DesignError, match="coincidence_points must be a sequence"):
        design_pfc(di(), points, 0.2)


def test_points_wrong_count():
    with pytest.raises(DesignError, match=r"coincidence_points must hold 3 point\(s\).*got 2"):
        design_pfc(di(), (80, 150), 0.2, basis_functions=3)
    with pytest.raises(DesignError, match=r"coincidence_points must hold 3 point\(s\).*got 2"):
        PFC(di(), (80, 150), 0.2, basis_functions=3)
    with pytest.raises(DesignError, match=r"coincidence_points must hold 3 point\(s\).*got 2"):
        RPFC(**rpfc_args(coincidence_points=(80, 150)), basis_functions=3)
    with pytest.raises(DesignError, match="at least one point"):
        design_pfc(di(), (), 0.2)


# ------------------------------------------------------------ time constants


@pytest.mark.parametrize("T", [0.0, -0.2, np.nan, np.inf, "fast"])
def test_time_constants_not_positive(T):
    with pytest.raises(DesignError, match="time_constant must be a positive number"):
        design_pfc(di(), (80, 90, 150), T)
    with pytest.raises(DesignError, match=r"^time_constant must be a positive number"):
        design_rpfc(**rpfc_args(time_constant=T))
    with pytest.raises(DesignError, match="sigma_time_constant must be a positive number"):
        design_rpfc(**rpfc_args(sigma_time_constant=T))


# ------------------------------------------------------------ beta / gamma conditioning


def test_beta_singular_when_CB_is_zero():
    # x1+ = x1 + x2, x2+ = x2 + u, y = x1: C B = 0, so the one-step prediction does not
    # depend on u and beta0(1) = 0; with points (1, 2) and two basis functions the first
    # row of beta is [C B, 0] = [0, 0] (beta1(1) = C B * 0 = 0): singular.
    model = DiscreteModel([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]], [[1.0, 0.0]], 1.0)
    assert basis_matrix(model.C, model.A, model.B, (1, 2), 1.0)[0].tolist() == [0.0, 0.0]
    with pytest.raises(
        DesignError,
        match=r"beta is singular or ill-conditioned \(condition number inf"
        r".*coincidence_points=\(1, 2\)",
    ):
        design_pfc(model, (1, 2), 1.0)
    with pytest.raises(DesignError, match=r"beta .*condition number inf"):
        design_pfc(model, (1,), 1.0)
    with pytest.raises(DesignError, match=r"beta .*condition number inf"):
        RPFC(**rpfc_args(model=model, coincidence_points=(1, 2), switching_matrix=[[0.0, 1.0]]))


def test_beta_ill_conditioned_reports_the_condition_number():
    model = di()
    # Independent condition number of beta for the paper points (direct sums, numpy cond).
    pts = (80, 90, 150)
    A, B, C = model.A, model.B, model.C
    beta = np.array(
        [
            [
                sum(
                    (C @ np.linalg.matrix_power(A, i - 1 - j) @ B)[0, 0]
                    * (1.0 if p == 0 else (j * DT) ** p)
                    for j in range(i)
                )
                for p in range(3)
            ]
            for i in pts
        ]
    )
    cond = np.linalg.cond(beta)
    assert 100 < cond < 1e4
    with pytest.raises(DesignError, match=rf"condition number {cond:.3g} > 1e\+02"):
        design_pfc(model, pts, 0.2, max_condition=100.0)
    assert design_pfc(model, pts, 0.2).beta_condition == pytest.approx(cond, rel=1e-9)


def test_gamma_singular():
    # A = -1, B = 1, S = 1: S B = 1 is fine, but gamma0(2) = S A B + S B = 0.
    model = DiscreteModel([[-1.0]], [[1.0]], [[1.0]], 1.0)
    with pytest.raises(
        DesignError,
        match=r"gamma is singular or ill-conditioned \(condition number inf"
        r".*sigma_coincidence_points=\(2,\)",
    ):
        design_rpfc(model, (1,), 1.0, [[1.0]], (2,), 1.0)


# ------------------------------------------------------------ S


@pytest.mark.parametrize("S", [[[1.0, 10.0, 0.0]], [[1.0], [10.0]], [[1.0, 10.0], [1.0, 1.0]]])
def test_S_wrong_shape(S):
    with pytest.raises(DesignError, match=r"switching_matrix must have shape \(m, n\) = \(1, 2\)"):
        design_rpfc(**rpfc_args(switching_matrix=S))


def test_S_non_finite():
    with pytest.raises(DesignError, match="switching_matrix has non-finite entries"):
        design_rpfc(**rpfc_args(switching_matrix=[[1.0, np.nan]]))


def test_SB_singular():
    # Discrete double integrator with B = [0; 1]: S = [1, 0] gives S B = 0.
    model = DiscreteModel([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]], [[1.0, 0.0]], 1.0)
    with pytest.raises(DesignError, match=r"singular S B \(condition number inf\)"):
        design_rpfc(model, (2, 3), 1.0, [[1.0, 0.0]], (2, 3), 1.0)
    # MIMO: rank-deficient S B.
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    model2 = DiscreteModel.from_continuous(
        np.block([[Z2, I2], [Z2, Z2]]), np.vstack([Z2, I2]), np.hstack([I2, Z2]), DT
    )
    with pytest.raises(DesignError, match="singular S B"):
        design_rpfc(model2, (80, 90, 150), 0.2, [[1, 0, 1, 1], [1, 0, 1, 1]], (100, 110, 200), 0.5)


@pytest.mark.parametrize("reading", ["Decay", "exp", "", None, 0])
def test_unknown_sigma_reference(reading):
    with pytest.raises(
        DesignError, match="sigma_reference must be one of 'decay', 'printed', 'zero'"
    ):
        design_rpfc(**rpfc_args(sigma_reference=reading))
    with pytest.raises(DesignError, match="sigma_reference must be one of"):
        RPFC(**rpfc_args(sigma_reference=reading))


def test_model_must_be_a_DiscreteModel():
    with pytest.raises(DesignError, match="model must be a DiscreteModel"):
        design_pfc(np.eye(2), (80, 90, 150), 0.2)  # type: ignore[arg-type]


# ------------------------------------------------------------ step inputs


BAD_X = [
    ([0.0], r"x must have shape \(2,\)"),
    ([0.0, 0.0, 0.0], r"x must have shape \(2,\)"),
    ([[0.0, 0.0], [0.0, 0.0]], r"x must have shape \(2,\)"),
    ([np.nan, 0.0], "x has non-finite entries"),
    ([0.0, np.inf], "x has non-finite entries"),
    (["a", 0.0], "x must be a numeric vector"),
]
BAD_YC = [
    ([0.0, 1.0], r"yc must have shape \(1,\)"),
    (1.0, r"yc must have shape \(1,\)"),
    ([np.nan], "yc has non-finite entries"),
    ([-np.inf], "yc has non-finite entries"),
]


@pytest.mark.parametrize(("x", "match"), BAD_X)
def test_step_bad_state(x, match):
    p = PFC(di(), (80, 90, 150), 0.2)
    p.reset()
    with pytest.raises(DesignError, match=match):
        p.step(x, [1.0])
    with pytest.raises(DesignError, match=match):
        pfc_step(p.design, None, x, [1.0])
    r = RPFC(**rpfc_args())
    r.reset([0.0, 0.0])
    with pytest.raises(DesignError, match=match):
        r.step(x, [1.0])
    with pytest.raises(DesignError, match=match):
        rpfc_step(r.design, r.state, x, [1.0])


@pytest.mark.parametrize(("yc", "match"), BAD_YC)
def test_step_bad_command(yc, match):
    p = PFC(di(), (80, 90, 150), 0.2)
    p.reset()
    with pytest.raises(DesignError, match=match):
        p.step([0.0, 0.0], yc)
    r = RPFC(**rpfc_args())
    r.reset([0.0, 0.0])
    with pytest.raises(DesignError, match=match):
        r.step([0.0, 0.0], yc)
    with pytest.raises(DesignError, match=match):
        rpfc_step(r.design, r.state, [0.0, 0.0], yc)


def test_reset_bad_state():
    with pytest.raises(DesignError, match=r"x0 must have shape \(2,\)"):
        PFC(di(), (80, 90, 150), 0.2).reset([0.0])
    with pytest.raises(DesignError, match="x0 has non-finite entries"):
        RPFC(**rpfc_args()).reset([np.nan, 0.0])


def test_failed_step_leaves_rpfc_state_unchanged():
    r = RPFC(**rpfc_args())
    r.reset([1.0, 0.0])
    z = r.z.copy()
    with pytest.raises(DesignError, match="non-finite"):
        r.step([np.nan, 0.0], [1.0])
    np.testing.assert_array_equal(r.z, z)


# ------------------------------------------------------------ order of use


def test_rpfc_step_before_reset():
    r = RPFC(**rpfc_args())
    with pytest.raises(ControllerStateError, match="before reset"):
        r.step([0.0, 0.0], [1.0])
    for attr in ("z", "u0", "u1", "sigma", "state", "active"):
        with pytest.raises(ControllerStateError, match="before reset"):
            getattr(r, attr)
    r2 = RPFC.from_design(r.design)
    with pytest.raises(ControllerStateError, match="before reset"):
        r2.step([0.0, 0.0], [1.0])
    with pytest.raises(ControllerStateError, match="rpfc_initial_state"):
        rpfc_step(r.design, None, [0.0, 0.0], [1.0])  # type: ignore[arg-type]


def test_pfc_before_reset_behaves_like_rpfc():
    r = RPFC(**rpfc_args())
    p = PFC(r.design.model, r.design.pfc.coincidence_points, r.design.pfc.time_constant)
    for c in (p, PFC.from_design(p.design)):
        with pytest.raises(ControllerStateError, match=r"PFC\.step called before reset"):
            c.step([0.0, 0.0], [1.0])
        with pytest.raises(ControllerStateError, match="before reset"):
            _ = c.active
    p.reset([0.0, 0.0])
    assert p.active is None  # no input limits
    assert type(PFC.from_design(p.design)) is PFC
    assert type(RPFC.from_design(r.design)) is RPFC
