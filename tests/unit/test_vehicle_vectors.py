"""The plant vectors packed for many runs at once equal the declared plant's, and a
plant the declaration refuses is refused with its message."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc import paper_scenario
from rpfc.errors import ScenarioError
from rpfc.fields import replaced
from rpfc.quadrotor.dynamics import hover_state
from rpfc.quadrotor.params import QuadrotorParams, factor_vector, valid_vectors
from rpfc.sim.engines import unsupported_reason
from rpfc.sim.packing import pack_runs
from rpfc.sim.specs import MismatchSpec

_POSITIVE = st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False)
_FACTOR = st.one_of(st.floats(0.5, 2.0), _POSITIVE)
_KEYS = ("mass", "arm_length", "inertia", "lift_coefficient", "drag_coefficient")


@settings(max_examples=200, deadline=None)
@given(
    mass=_POSITIVE,
    lift=_POSITIVE,
    gravity=st.one_of(st.just(9.80665), _POSITIVE),
    factors=st.dictionaries(st.sampled_from(_KEYS), _FACTOR, max_size=4),
)
def test_valid_vectors_is_the_declarations_verdict_on_a_scaled_vehicle(
    mass, lift, gravity, factors
):
    try:
        vehicle = QuadrotorParams(mass=mass, lift_coefficient=lift, gravity=gravity)
    except ScenarioError:
        return  # not a vehicle (its hover speed is not finite)
    with np.errstate(over="ignore", under="ignore"):  # as Python's floats do
        scaled_vector = vehicle.as_vector() * factor_vector(**factors)
    try:
        scaled = vehicle.scaled(**factors)
    except ScenarioError:
        assert not valid_vectors(scaled_vector[None])[0]
    else:
        assert valid_vectors(scaled_vector[None])[0]
        assert scaled_vector.tobytes() == scaled.as_vector().tobytes()  # bit for bit


def test_factor_vector_refuses_an_unknown_key():
    with pytest.raises(ScenarioError, match="unknown vehicle parameter 'mas'"):
        factor_vector(mas=1.2)


def _with_mismatch(scenario, **factors):
    return scenario.replace(mismatch=MismatchSpec(**factors))


def test_packed_vehicle_rows_are_the_declared_plants():
    base = paper_scenario("rpfc", 2)
    runs = [
        base,
        _with_mismatch(base, mass=1.13, inertia=0.91),
        _with_mismatch(base, lift_coefficient=0.8, rotor_time_constant=1.7),
        base.replace(vehicle=QuadrotorParams(mass=0.7, arm_length=0.25)),
        _with_mismatch(paper_scenario("pfc", 1), drag_coefficient=1.3),
    ]
    ins, errors = pack_runs(runs)
    assert errors == [None] * len(runs)
    for r, sc in enumerate(runs):
        plant = sc.plant_vehicle  # the declared path: a validated QuadrotorParams
        assert ins.x0[r].tobytes() == hover_state(plant).tobytes()
        assert ins.pp[r].tobytes() == plant.as_vector().tobytes()
        assert ins.pc[r].tobytes() == sc.vehicle.as_vector().tobytes()


def test_a_refused_plant_fails_its_run_only_with_the_declarations_message():
    base = paper_scenario("rpfc", 2)
    heavy = base.replace(vehicle=QuadrotorParams(mass=1e290))
    bad = _with_mismatch(heavy, mass=1e20)  # the plant's mass overflows to inf
    with pytest.raises(ScenarioError) as declared:
        _ = bad.plant_vehicle
    ins, errors = pack_runs([base, bad, heavy])
    assert errors[0] is None
    assert errors[2] is None
    assert errors[1] == str(declared.value)
    assert "vehicle.mass" in errors[1]
    assert ins.K[1] == 1  # the placeholder row
    alone, _ = pack_runs([base, heavy])
    for name, a, b in zip(ins._fields, ins, alone, strict=True):
        assert a[[0, 2]].tobytes() == b.tobytes(), name
    with pytest.raises(ScenarioError, match=r"vehicle\.mass"):
        pack_runs([base, bad], strict=True)


def test_replaced_validates_as_the_constructor_does():
    v = QuadrotorParams()
    assert replaced(v, mass=0.7, inertia=(0.01, 0.01, 0.02)) == dataclasses.replace(
        v, mass=0.7, inertia=(0.01, 0.01, 0.02)
    )
    with pytest.raises(ScenarioError, match=r"vehicle.inertia\[1\] must be positive"):
        replaced(v, inertia=(0.01, -0.01, 0.02))
    with pytest.raises(ScenarioError, match="vehicle: unknown key 'masss'"):
        replaced(v, masss=0.7)


def test_remembered_engine_answers_follow_the_sections():
    base = paper_scenario("pfc", 1)
    windy = base.to_dict()
    windy["wind"] = {"steady": [1.0, 0.0, 0.0]}
    from rpfc import load_scenario

    windy = load_scenario(windy)
    for _ in range(2):  # the second time from the remembered answers
        assert unsupported_reason(base, "batch") is None
        assert unsupported_reason(windy, "batch") == "the batch engine does not fly wind (wind)"
        assert unsupported_reason(windy, "compiled") is None
    noisy = base.to_dict()
    noisy["sensors"] = {"position_noise": 0.01}
    assert "sensor noise" in unsupported_reason(load_scenario(noisy), "batch")


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"mass": 1e308}, "mass"),
        ({"gravity": 1e308}, "gravity"),
        ({"lift_coefficient": 1e-320}, "lift_coefficient"),
    ],
)
def test_an_overflowing_hover_speed_names_the_key_that_makes_it(changes, key):
    import math

    v = {"mass": 1.0, "gravity": 9.8, "lift_coefficient": 1e-5, **changes}
    assert not math.isfinite(v["mass"] * v["gravity"] / (4 * v["lift_coefficient"]))
    with pytest.raises(ScenarioError, match=rf"^vehicle\.{key}: the hover rotor speed .* {key} \("):
        QuadrotorParams(**v)
