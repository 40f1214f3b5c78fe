"""A declared section's constructor gives what pydantic's own dataclass ``__init__``
gives, for good and bad values alike: the same object, or the same error naming the key.
(The constructor validates the values by name into a new object and takes its fields,
which costs half of pydantic's path; a campaign makes thousands of these.)"""

from __future__ import annotations

import dataclasses
import math

import pydantic
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpfc.errors import ResourceBudgetError, RpfcError, ScenarioError
from rpfc.fields import error_message
from rpfc.quadrotor.params import QuadrotorParams
from rpfc.sim.conditions import ActuatorSpec, LimitsSpec
from rpfc.sim.scenario import paper_scenario
from rpfc.sim.sections import PeriodicDisturbanceSpec, StepCommandSpec
from rpfc.sim.specs import MismatchSpec, SimulationSettings

#: (the section's key in a scenario file, its class)
CLASSES = [
    ("vehicle", QuadrotorParams),
    ("mismatch", MismatchSpec),
    ("simulation", SimulationSettings),
    ("actuators", ActuatorSpec),
    ("limits", LimitsSpec),
    ("disturbance", PeriodicDisturbanceSpec),
    ("command", StepCommandSpec),
]

_odd = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.integers(-3, 3),
    st.booleans(),
    st.none(),
    st.sampled_from(["x", "rk4", "body", "inertial", "cf21B_500", ""]),
    st.lists(st.floats(-2, 2), max_size=4).map(tuple),
)


def _reference(cls, where, values):
    """pydantic's own dataclass __init__ on a new object, its error as the package words
    it (rpfc.fields.error_message)."""
    obj = object.__new__(cls)
    try:
        cls.__init__.__wrapped__(obj, **values)
    except pydantic.ValidationError as exc:
        return "error: " + error_message(exc, cls, where)
    except RpfcError as exc:  # raised by a validator (e.g. a memory budget), as it is
        return f"{type(exc).__name__}: {exc}"
    return obj


def _made(cls, values):
    try:
        return cls(**values)
    except ResourceBudgetError as exc:
        return f"{type(exc).__name__}: {exc}"
    except ScenarioError as exc:
        return f"error: {exc}"


def _same(a, b):
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return type(a) is type(b) and repr(a) == repr(b) and a == b


@pytest.mark.parametrize(("where", "cls"), CLASSES, ids=[w for w, _ in CLASSES])
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_constructor_equals_pydantic_init(where, cls, data):
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    chosen = data.draw(st.lists(st.sampled_from(names), unique=True, max_size=len(names)))
    default = cls()  # each key either its default (a valid value) or an odd one
    values = {n: data.draw(st.one_of(st.just(getattr(default, n)), _odd), label=n) for n in chosen}
    if data.draw(st.booleans(), label="unknown key"):
        values["not_a_key"] = 1.0
    got, want = _made(cls, values), _reference(cls, where, values)
    assert _same(got, want), (values, got, want)


@pytest.mark.parametrize(("where", "cls"), CLASSES, ids=[w for w, _ in CLASSES])
def test_defaults_and_paper_values_construct_alike(where, cls):
    assert _same(_made(cls, {}), _reference(cls, where, {}))
    section = getattr(paper_scenario("rpfc", 3), where, None)
    if type(section) is cls:
        values = {f.name: getattr(section, f.name) for f in dataclasses.fields(cls)}
        assert _same(_made(cls, values), section)


def test_a_scaled_vehicle_is_validated_and_frozen():
    q = QuadrotorParams().scaled(mass=1.2)
    assert math.isclose(q.mass, 0.6)
    assert q == QuadrotorParams(mass=0.5 * 1.2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        q.mass = 1.0  # type: ignore[misc]
    with pytest.raises(ScenarioError, match=r"vehicle\.mass"):
        QuadrotorParams().scaled(mass=-1.0)
