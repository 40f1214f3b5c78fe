"""Every declared scenario key reaches the engines: perturbed in turn, it changes the flight.

For each key of the scenario declaration (the same walk that gives a campaign its
parameter names) the test flies a 0.5 s flight before and after changing that one key, in
a context where the key applies (the kind that reads it, the option it refines), and
asserts that the record (state, rotor commands, the loops' u0, u1 and sigma, status,
length) differs, on the Python
engine and, where it flies the scenario, on the compiled engine. A key that does not
change a flight must be declared so, with its reason, in
:data:`rpfc.sim.specs.NOT_FLOWN`. A new key that reaches no engine fails this test until
it is wired or declared.

Which keys each kind reads is taken from the declarations (``COMMAND_KEYS``,
``DISTURBANCE_KEYS``, ``LOOP_KEYS_BY_KIND``): every (kind, key) pair they list is flown.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from rpfc.schema.campaign import SPECIAL_KEYS, parameter_keys
from rpfc.sim import compiled
from rpfc.sim.commands import COMMAND_KEYS
from rpfc.sim.disturbances import DISTURBANCE_KEYS
from rpfc.sim.loops import LOOP_KEYS_BY_KIND
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import load_scenario, paper_scenario
from rpfc.sim.specs import NOT_FLOWN

pytestmark = pytest.mark.usefixtures("compiled_kernels")  # compiled once per test run

DURATION = 0.5

#: Contexts (dotted overrides) in which a key applies, and its perturbed value; keys not
#: listed here are derived below (vehicle and mismatch factors, per-kind keys).
TIGHT_T = [[-0.1, -0.1, -100.0], [0.1, 0.1, 100.0]]  # N: clips the 0.5 N push
TIGHT_R = [[-0.01, -0.01, -0.01], [0.01, 0.01, 0.01]]  # N m: clips the 0.07 N m push
LIGHT = {"wind.turbulence": "light"}
CASCADE = {"limits.max_tilt": 45.0, "actuators.omega_max": 800.0}
CASES: dict[str, tuple[dict[str, Any], Any]] = {
    "simulation.duration": ({}, 1.5),
    "simulation.dt": ({}, 0.005),
    "simulation.integrator": ({}, "euler"),
    "command.kind": ({}, "step"),
    "disturbance.kind": ({}, "constant"),
    "controller.kind": ({}, "pfc"),
    "actuators.omega_min": ({}, 494.0),  # just below the hover speed (~495 rad/s)
    "actuators.omega_max": ({}, 496.0),
    "actuators.delay": ({}, 0.02),
    "sensors.position_noise": ({}, 0.01),
    "sensors.velocity_noise": ({}, 0.01),
    "sensors.attitude_noise": ({}, 0.01),
    "sensors.rate_noise": ({}, 0.01),
    "sensors.seed": ({"sensors.position_noise": 0.01}, 1),
    "limits.tilt": ({}, 0.05),
    "limits.tilt_time": ({"limits.tilt": 0.05, "limits.tilt_time": 0.5}, 0.05),
    "limits.position": ({}, 0.001),
    "limits.attitude_singular": ({}, 0.05),
    "limits.max_tilt": ({}, 0.5),
    "limits.thrust_min": (CASCADE, 0.5),  # 6.4 N of 12.8 N full thrust, above M g
    "limits.thrust_max": (CASCADE, 0.3),  # 3.8 N, below M g
    "wind.steady": ({}, [2.0, 0.0, 0.0]),
    "wind.turbulence": ({}, "light"),
    "wind.w20": ({"wind.turbulence": "custom", "wind.w20": 2.0}, 5.0),
    "wind.altitude": (LIGHT, 30.0),
    "wind.airspeed": (LIGHT, 8.0),
    "wind.seed": (LIGHT, 1),
    "wind.drag": ({"wind.steady": [2.0, 0.0, 0.0]}, 0.2),
    "wind.gusts": ({}, [{"start": 0.2, "length": 0.5, "amplitude": [3.0, 0.0, 0.0]}]),
    # the criteria judge a flight flown whole: each bound, made tight, changes its status
    "criteria.position_error": ({}, 1e-6),
    "criteria.yaw_error": ({}, 1e-9),
    "criteria.tilt": ({}, 1e-6),
    "criteria.saturation": ({"actuators.omega_max": 496.0}, 0.01),  # clipped throughout
    "criteria.averaging_time": (  # over the flight's 0.5 s instead of 20 s
        {"actuators.omega_max": 496.0, "criteria.saturation": 0.05},
        0.0,
    ),
}
#: The perturbed value of a per-kind key ``None``: derived from the base value.
KIND_VALUES: dict[str, Any] = {
    "command.start": ({"command.start": 0.5}, 0.3),
    "disturbance.frame": ({}, "inertial"),
    "sigma_reference": "decay",
    "anti_windup": "conditional",
    "boundary_layer": 10.0,  # wider than sigma: the linear region acts
    "horizon": 10,
    "input_weight": 1.0,
    "reaching_rate": 3.0,
}
#: Contexts of loop keys that refine another option.
LOOP_CONTEXT: dict[str, dict[str, Any]] = {
    "anti_windup": {"input_limits": "tight"},
    "sigma_time_constant": {"sigma_reference": "decay"},  # "zero" (the paper) has no T_sigma
}


#: Keys whose effect on the flight is tested elsewhere (a perturbation of this file's paper
#: base cannot hold them), and where.
ELSEWHERE: dict[str, str] = {
    # a preset replaces the vehicle (every key of it); each preset's flight is checked
    # against the Crazyflie's own loop there
    "vehicle.preset": "tests/integration/test_crazyflie_sample_flight.py",
}


def _perturbed(value: Any) -> Any:
    """A clearly different value of the same type and shape."""
    if isinstance(value, bool):
        raise TypeError("no boolean key to perturb")
    if isinstance(value, int):
        return value + 5
    if isinstance(value, float):
        return value * 1.3 if value != 0 else 0.1
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(v, (list, tuple)) for v in value):
            return [[1.3 * e for e in row] for row in value]
        if value and all(isinstance(v, int) for v in value):
            return [v + 5 for v in value]
        if all(v == 0 for v in value):
            return [0.1 * (i + 1) for i in range(len(value))]
        return [1.3 * v for v in value]
    raise TypeError(f"no rule to perturb {value!r}")


def _base() -> dict[str, Any]:
    """The paper's RPFC flight under the periodic disturbance (every force, moment and
    frequency acts), DURATION long."""
    d = paper_scenario("rpfc", 3).to_dict()
    d["simulation"]["duration"] = DURATION
    return d


def _set(tree: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, last = dotted.split(".")
    node = tree
    for part in parents:
        node = node.setdefault(part, {})
    node[last] = value


def _get(tree: dict[str, Any], dotted: str, default: Any) -> Any:
    node: Any = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def _cases() -> list[tuple[str, str, dict[str, Any], Any]]:
    """(test id, dotted key, context overrides, perturbed value) of every declared key."""
    base = load_scenario(_base())
    out = [(k, k, ctx, v) for k, (ctx, v) in CASES.items()]
    for section in ("vehicle", "mismatch"):
        for name, value in vars(getattr(base, section)).items():
            if f"{section}.{name}" not in CASES and f"{section}.{name}" not in ELSEWHERE:
                out.append((f"{section}.{name}", f"{section}.{name}", {}, _perturbed(value)))
    for section, table, default_kind in (
        ("command", COMMAND_KEYS, "paper"),
        ("disturbance", DISTURBANCE_KEYS, "periodic"),
    ):
        for kind, keys in table.items():
            for name in keys:
                dotted = f"{section}.{name}"
                if dotted in KIND_VALUES:
                    ctx, value = KIND_VALUES[dotted]
                else:
                    ctx, value = {}, _perturbed(getattr(getattr(base, section), name))
                ctx = {f"{section}.kind": kind, **ctx}
                out.append((f"{dotted}[{kind}]", dotted, ctx, value))
    for loop, tight in (("translational", TIGHT_T), ("rotational", TIGHT_R)):
        for kind, keys in LOOP_KEYS_BY_KIND.items():
            settings = getattr(base.controller, loop).as_kind(kind, loop)  # the kind's preset
            for name in keys:
                dotted = f"controller.{loop}.{name}"
                if dotted in NOT_FLOWN:
                    continue
                ctx: dict[str, Any] = {"controller.kind": kind}
                for cname, cvalue in LOOP_CONTEXT.get(name, {}).items():
                    if cname not in keys:  # a refinement of a key this kind does not read
                        continue
                    ctx[f"controller.{loop}.{cname}"] = tight if cvalue == "tight" else cvalue
                if name == "input_limits":
                    value: Any = tight
                elif name == "input_bound":
                    value = 1.0 if loop == "translational" else 0.01
                elif name == "input_weight_fraction":
                    value = 0.01
                elif name in KIND_VALUES:
                    value = KIND_VALUES[name]
                else:
                    value = _perturbed(getattr(settings, name))
                out.append((f"{dotted}[{kind}]", dotted, ctx, value))
        out.append((f"controller.{loop}.kind", f"controller.{loop}.kind", {}, "pfc"))
    return out


CASE_LIST = _cases()


def test_every_declared_key_is_flown_or_declared_not_flown() -> None:
    declared = {k for k in parameter_keys() if k not in SPECIAL_KEYS}
    declared |= {"name", "description", "condition"}  # "condition" is also a campaign key
    flown = {dotted for _, dotted, _, _ in CASE_LIST} | set(ELSEWHERE)
    assert set(NOT_FLOWN) <= declared, "NOT_FLOWN names a key that is not declared"
    assert not flown & set(NOT_FLOWN)
    assert declared - set(NOT_FLOWN) == flown


_FLOWN: dict[tuple[str, str], tuple[Any, ...]] = {}


def _flight(tree: dict[str, Any], engine: str) -> tuple[Any, ...]:
    """The flight of ``tree`` on ``engine``; the unperturbed trees recur, so each distinct
    tree is flown once per engine."""
    key = (json.dumps(tree, sort_keys=True, default=repr), engine)
    if key not in _FLOWN:
        _FLOWN[key] = _fly(tree, engine)
    return _FLOWN[key]


def _fly(tree: dict[str, Any], engine: str) -> tuple[Any, ...]:
    r = simulate(load_scenario(tree), engine=engine)
    loops = [a for name in sorted(r.loops) for _, a in sorted(r.loops[name].items())]
    return r.status.value, r.state, r.rotor_command, *loops


def _differs(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    if a[0] != b[0] or len(a) != len(b) or a[1].shape != b[1].shape:
        return True
    return not all(np.array_equal(x, y) for x, y in zip(a[1:], b[1:], strict=True))


@pytest.mark.parametrize(
    ("dotted", "context", "value"), [c[1:] for c in CASE_LIST], ids=[c[0] for c in CASE_LIST]
)
def test_key_changes_the_flight(dotted: str, context: dict[str, Any], value: Any) -> None:
    before = _base()
    for k, v in context.items():
        _set(before, k, v)
    after = copy.deepcopy(before)
    assert _get(before, dotted, None) != value, "the perturbation must change the key"
    _set(after, dotted, value)
    engines = ["python"]
    if all(compiled.unsupported_reason(load_scenario(t)) is None for t in (before, after)):
        engines.append("compiled")
    for engine in engines:
        assert _differs(_flight(before, engine), _flight(after, engine)), (
            f"{dotted} = {value!r} did not change the {engine} engine's flight "
            f"(context {context}): wire it, or declare it in rpfc.sim.specs.NOT_FLOWN"
        )


@pytest.mark.integration
@pytest.mark.parametrize("kernel", ["lockstep", "per-flight"])
def test_every_key_reaches_the_campaign_kernels(kernel: str) -> None:
    """The campaign kernels generate the signals from the components' parameter vectors:
    a key that changes a flight's state must change its campaign metrics too."""
    from rpfc.campaign.batch import fly_batch

    pairs, names = [], []
    for name, dotted, context, value in CASE_LIST:
        before = _base()
        for k, v in context.items():
            _set(before, k, v)
        after = copy.deepcopy(before)
        _set(after, dotted, value)
        a, b = load_scenario(before), load_scenario(after)
        if compiled.unsupported_reason(a) or compiled.unsupported_reason(b):
            continue  # campaigns refuse these at load
        ra, rb = simulate(a, engine="python"), simulate(b, engine="python")
        if ra.state.shape == rb.state.shape and np.array_equal(ra.state, rb.state):
            continue  # a key that changes only the loops' records (anti-windup held)
        pairs += [a, b]
        names.append(name)
    out = fly_batch(pairs, threads=1, kernel=kernel)
    same = [
        name
        for i, name in enumerate(names)
        if out.status[2 * i] == out.status[2 * i + 1]
        and np.array_equal(out.metrics[2 * i], out.metrics[2 * i + 1], equal_nan=True)
    ]
    assert len(names) > 60
    assert same == [], f"{same} do not reach the {kernel} campaign kernel"
