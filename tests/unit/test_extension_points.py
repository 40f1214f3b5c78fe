"""A user's command, disturbance and loop law fly through the public API.

Each user object here is an independent re-implementation of a built-in one (a step, a
constant inertial push, the PFC design the scenario would make), so the flight it gives
must be the built-in flight, sample for sample; the campaign loader refuses what its
kernels cannot fly, naming the controller.
"""

from __future__ import annotations

import numpy as np
import pytest

import rpfc
from rpfc.baselines import design_pid
from rpfc.campaign import load_campaign
from rpfc.errors import CampaignError, ScenarioError, SimulationError
from rpfc.quadrotor.models import translational_model
from rpfc.sim.loops import ControllerSpec, UserLoop
from rpfc.sim.specs import (
    CommandSpec,
    DisturbanceSpec,
    Scenario,
    SimulationSettings,
    UserCommand,
    UserDisturbance,
)

pytestmark = pytest.mark.usefixtures("compiled_kernels")  # compiled once per test run

SHORT = SimulationSettings(duration=1.0)


class Step:
    """A step to (1, -0.5, -1) m at t >= 0.3 s, written without rpfc."""

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        on = (t >= 0.3).astype(float)[:, None]
        return on * np.array([1.0, -0.5, -1.0])


class Push:
    """A constant 0.2 N northward push in the inertial frame and a 0.01 N m yaw moment."""

    frame = "inertial"

    def __call__(self, t):
        k = np.asarray(t).size
        return np.tile([0.2, 0.0, 0.0], (k, 1)), np.tile([0.0, 0.0, 0.01], (k, 1))


def _same(a, b) -> None:
    assert a.status == b.status
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.rotor_command, b.rotor_command)


def _builtin() -> Scenario:
    return rpfc.paper_scenario("rpfc", 1).replace(
        simulation=SHORT,
        command=CommandSpec(kind="step", amplitude=(1.0, -0.5, -1.0), start=0.3),
        disturbance=DisturbanceSpec(
            "constant", force=(0.2, 0.0, 0.0), moment=(0.0, 0.0, 0.01), frame="inertial"
        ),
    )


def test_user_command_and_disturbance_fly_as_the_builtin_ones():
    user = _builtin().replace(command=Step(), disturbance=Push())
    assert isinstance(user.command, UserCommand)
    assert isinstance(user.disturbance, UserDisturbance)
    r = rpfc.simulate(user, engine="python")
    _same(r, rpfc.simulate(_builtin(), engine="python"))
    assert r.engine == "python"
    assert r.state[-1, 0] > 0.01  # the push and the step act (north)
    assert user.to_dict()["command"]["kind"] == "custom"
    # the compiled engine generates the signals in the kernel from declared parameters:
    # it refuses a user's object, naming it; "auto" flies it on Python with the reason
    with pytest.raises(SimulationError, match="custom commands"):
        rpfc.simulate(user, engine="compiled")
    with pytest.raises(SimulationError, match="custom disturbances"):
        rpfc.simulate(_builtin().replace(disturbance=Push()), engine="compiled")
    auto = rpfc.simulate(user)
    assert auto.engine == "python"
    assert any("custom commands" in note for note in auto.notes)
    _same(auto, r)


def test_builtin_component_objects_become_their_tables():
    s = Scenario(command=rpfc.sim.StepCommand((1.0, 0.0, -1.0), start=0.5))
    assert s.command == CommandSpec(kind="step", amplitude=(1.0, 0.0, -1.0), start=0.5)
    # a hover elsewhere than the origin has no table: it is held as the user's object
    hover = rpfc.sim.HoverCommand((1.0, 0.0, 0.0))
    assert Scenario(command=hover).command == UserCommand(hover)


def test_a_value_that_is_no_command_names_the_section():
    with pytest.raises(ScenarioError, match=r"\[command\] must be a table or an object"):
        Scenario(command=3)
    with pytest.raises(ScenarioError, match=r"\[disturbance\] must be a table or an object"):
        Scenario(disturbance="constant")


def _pfc_law(s: Scenario):
    model = translational_model(s.vehicle, s.simulation.dt)
    loop = s.controller.translational
    return rpfc.design_pfc(model, loop.coincidence_points, loop.time_constant)


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_user_loop_law_flies_as_the_designed_one(engine):
    base = rpfc.paper_scenario("pfc", 2).replace(simulation=SHORT)
    user = base.replace(controller=ControllerSpec(kind="pfc", translational=_pfc_law(base)))
    assert isinstance(user.controller.translational, UserLoop)
    _same(rpfc.simulate(user, engine=engine), rpfc.simulate(base, engine=engine))


def test_a_law_without_gain_form_flies_on_python_and_compiled_refuses_it():
    base = rpfc.paper_scenario("pfc", 2).replace(simulation=SHORT)
    model = translational_model(base.vehicle, base.simulation.dt)
    pid = design_pid(model, like=_pfc_law(base), u_min=-2.0, u_max=2.0)
    user = base.replace(controller=ControllerSpec(kind="pfc", translational=pid))
    r = rpfc.simulate(user)
    assert r.engine == "python"
    assert "custom" in r.notes[0]
    same = base.replace(controller=ControllerSpec(kind="pfc", translational=pid))
    _same(r, rpfc.simulate(same, engine="python"))
    with pytest.raises(SimulationError, match=r"'custom' \(translational loop\)"):
        rpfc.simulate(user, engine="compiled")


def test_a_law_of_the_wrong_size_names_the_loop():
    base = rpfc.paper_scenario("pfc", 1)
    one = rpfc.design_pfc(rpfc.DiscreteModel([[1.0]], [[1.0]], [[1.0]], 0.01), [5], 0.1)
    s = base.replace(controller=ControllerSpec(kind="pfc", rotational=one))
    with pytest.raises(ScenarioError, match=r"controller\.rotational: the law's model has 1"):
        s.flight_controller()


@pytest.mark.parametrize("kind", ["mpc", "pid", "ismc", "ismc-bl"])
def test_campaign_refuses_a_baseline_at_load_naming_it(kind):
    if "-" not in kind:  # a preset name has no hyphenated controller
        with pytest.raises(CampaignError, match=f"controller kind '{kind}'"):
            load_campaign({"name": "b", "base": f"paper-{kind}-condition1"})
    with pytest.raises(CampaignError, match=f"controller kind '{kind}'"):
        load_campaign(
            {"name": "b", "base": "paper-pfc-condition1", "grid": {"controller.kind": [kind]}}
        )
    with pytest.raises(CampaignError, match=f"controller kind '{kind}'"):
        load_campaign(
            {
                "name": "b",
                "base": "paper-pfc-condition1",
                "random": {"controller.rotational.kind": {"choice": ["pfc", kind]}},
            }
        )


def test_the_guide_example_flies():
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "guide" / "simulate.md").read_text()
    code = text.split("## Your own command")[1].split("```python")[1].split("```")[0]
    scope: dict = {}
    exec(compile(code, "simulate.md", "exec"), scope)
    r = scope["r"]
    assert r.engine == "python"  # a user's command flies on the Python engine
    assert r.status.value == "ok"
    assert r.state[-1, 2] < -3.0  # climbed (NED: up is negative) toward -5 m at 10 s
    assert r.state[-1, 0] > 0.0  # pushed north


def test_packing_a_user_signal_for_the_kernels_is_a_clear_run_error():
    # the engines' table refuses a user's signal before the kernels; the packing, if it is
    # reached, fails that run only, naming what it cannot pack
    from rpfc.sim.packing import pack_runs

    user = _builtin().replace(command=Step())
    ins, errors = pack_runs([_builtin(), user])
    assert errors[0] is None
    assert errors[1] is not None
    assert "Step has no parameter vector" in errors[1]
    assert ins.K[1] == 1  # the placeholder row
    with pytest.raises(SimulationError, match="compiled engines fly the built-in"):
        pack_runs([user], strict=True)
