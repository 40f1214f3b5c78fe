"""The public constructors and entry points refuse what they cannot take with the
package's typed errors, naming the parameter (never a bare TypeError)."""

from __future__ import annotations

import pytest

import rpfc
from rpfc.errors import DesignError, ScenarioError


def _model():
    return rpfc.DiscreteModel([[0.5]], [[1.0]], [[1.0]], 0.1)


@pytest.mark.parametrize(
    ("cls", "options", "match"),
    [
        (rpfc.PFC, {"time_constnat": 3},
         r"PFC\(\) has no option 'time_constnat'; did you mean 'time_constant'\?"),
        (rpfc.PFC, {"input_limit": (-1, 1)}, r"did you mean 'input_limits'\?"),
        (rpfc.PFC, {"zzz": 1}, r"'zzz'; its options: coincidence_points, time_constant"),
        (rpfc.RPFC, {"switching_matrx": [[1.0]]},
         r"RPFC\(\) has no option 'switching_matrx'; did you mean 'switching_matrix'\?"),
    ],
)  # fmt: skip
def test_a_misspelt_option_names_itself_and_the_nearest_one(cls, options, match):
    with pytest.raises(DesignError, match=match):
        cls(_model(), [1], 0.1, **options)


def test_the_options_that_exist_still_design():
    c = rpfc.PFC(_model(), [1], 0.1, input_limits=(-1.0, 1.0), warn_unstable=False)
    assert c.design.input_limits is not None


@pytest.mark.parametrize("source", [42, 1.5, None, b"paper-rpfc-condition2", ["x"]])
def test_simulate_refuses_what_is_not_a_scenario(source):
    with pytest.raises(ScenarioError, match="a scenario is a Scenario, a dict, a TOML file's path"):
        rpfc.simulate(source)


@pytest.mark.parametrize("A", [None, "1", b"1"])
def test_a_model_matrix_that_is_not_numbers_is_named_as_such(A):
    with pytest.raises(DesignError, match=r"^A must be a numeric array, got"):
        rpfc.DiscreteModel(A, [[1.0]], [[1.0]], 0.1)


def test_non_finite_sliding_poles_are_refused_by_the_package_not_by_scipy():
    import math

    from rpfc.control.hypersurface import switching_matrix_place

    m = rpfc.DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    for bad in (math.nan, math.inf):
        with pytest.raises(DesignError, match=r"^poles must be finite numbers"):
            switching_matrix_place(m, [bad])
