"""Plant-and-controller TOML files for ``rpfc design`` and ``rpfc simulate DESIGN.toml``.

The keys are declared once in :mod:`rpfc.schema.design` (listed in docs/files.md); a
complete example is ``examples/double_integrator.toml``. This module reads a file through
that declaration and builds the controller it describes.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pydantic

from rpfc.analysis import LinearResult, Step, simulate_linear
from rpfc.control.controllers import PFC, RPFC
from rpfc.control.hypersurface import switching_matrix_lq, switching_matrix_place
from rpfc.errors import DesignError
from rpfc.fields import error_message
from rpfc.io import read_toml
from rpfc.linear import DiscreteModel
from rpfc.schema.design import DESIGN_TAGS, DesignFile, LQMethod, PlaceMethod, RPFCTable

__all__ = [
    "controller_from_dict",
    "load_design_file",
    "simulation_of",
    "validate_design",
]


def validate_design(data: Any) -> DesignFile:
    """Validate a parsed design file against its declaration (:mod:`rpfc.schema.design`).

    Raises
    ------
    DesignError
        Naming the dotted key at fault (unknown, missing, wrong type or shape).
    """
    if not isinstance(data, dict):
        raise DesignError(f"a design must be a table, got {type(data).__name__}")
    try:
        return DesignFile.model_validate(data)
    except pydantic.ValidationError as exc:
        raise DesignError(error_message(exc, DesignFile, tags=DESIGN_TAGS)) from None


def controller_from_dict(data: dict[str, Any]) -> PFC | RPFC:
    """Build the controller a design dictionary (the parsed TOML) describes.

    Examples
    --------
    >>> c = controller_from_dict({
    ...     "plant": {"form": "discrete", "A": [[1.0]], "B": [[1.0]], "C": [[1.0]], "dt": 1.0},
    ...     "controller": {"kind": "pfc", "coincidence_points": [3], "time_constant": 2.0}})
    >>> type(c).__name__
    'PFC'
    >>> controller_from_dict({"plant": {"A": [[1.0]], "B": [[1.0]], "C": [[1.0]], "dt": 1.0},
    ...                       "controller": {"coincidence_points": [3], "time_constant": True}})
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: controller.time_constant must be a number (s), got True
    """
    design = validate_design(data)
    plant, ctrl = design.plant, design.controller
    A, B, C = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C))
    with _keys_of("plant", ("A", "B", "C", "dt")):
        if plant.form == "continuous":
            model = DiscreteModel.from_continuous(A, B, C, plant.dt)
        else:
            model = DiscreteModel(A, B, C, plant.dt)
    with _keys_of("controller", tuple(type(ctrl).model_fields)):
        if not isinstance(ctrl, RPFCTable):
            return PFC(
                model,
                ctrl.coincidence_points,
                ctrl.time_constant,
                coincidence_times=ctrl.coincidence_times,
            )
        spec = ctrl.switching_matrix
        with _keys_of("controller.switching_matrix", ("poles", "Q", "R")):
            if isinstance(spec, PlaceMethod):
                switching: Any = switching_matrix_place(model, spec.poles)
            elif isinstance(spec, LQMethod):
                switching = switching_matrix_lq(model, spec.Q, spec.R)
            else:
                switching = spec
        return RPFC(
            model,
            ctrl.coincidence_points,
            ctrl.time_constant,
            switching,
            ctrl.sigma_coincidence_points,
            ctrl.sigma_time_constant,
            ctrl.sigma_reference,
            coincidence_times=ctrl.coincidence_times,
            sigma_coincidence_times=ctrl.sigma_coincidence_times,
        )


@contextmanager
def _keys_of(table: str, names: tuple[str, ...]) -> Iterator[None]:
    """A :class:`DesignError` whose message starts with one of the ``names`` (what the
    library's functions call their parameters) raised as the file's dotted key,
    ``table.name`` (once: an inner table's key is left as it is)."""
    try:
        yield
    except DesignError as exc:
        text = str(exc)
        if text.split(" ", 1)[0] in names:
            raise DesignError(f"{table}.{text}") from None
        raise


def load_design_file(path: str | Path) -> PFC | RPFC:
    """Read a design TOML file and build its controller.

    Raises
    ------
    DesignError
        If the file cannot be read or parsed, or its content is invalid.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "di.toml"
    >>> _ = path.write_text('''
    ... [plant]
    ... form = "continuous"
    ... A = [[0.0, 1.0], [0.0, 0.0]]
    ... B = [[0.0], [1.0]]
    ... C = [[1.0, 0.0]]
    ... dt = 0.01
    ...
    ... [controller]
    ... kind = "rpfc"
    ... coincidence_points = [80, 90, 150]
    ... time_constant = 0.2
    ... switching_matrix = {method = "place", poles = [0.999]}
    ... sigma_coincidence_points = [100, 110, 200]
    ... sigma_time_constant = 0.5
    ... ''')
    >>> c = load_design_file(path)
    >>> type(c).__name__, c.design.sigma_reference, c.design.switching_matrix.shape
    ('RPFC', 'decay', (1, 2))
    >>> load_design_file(path.with_name("missing.toml"))
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: design file not found: ...missing.toml
    """
    p = Path(path)
    data = read_toml(p, DesignError, "design")
    return controller_from_dict(data)


def design_summary(controller: PFC | RPFC) -> dict[str, Any]:
    """Gains, eigenvalues, spectral radius and stability as a JSON-ready dict."""
    from rpfc.control.stability import closed_loop

    rep = closed_loop(controller)
    out = rep.to_dict()
    d = controller.design
    model = d.model
    out["plant"] = {"n": model.n, "m": model.m, "dt": model.dt}
    if isinstance(controller, RPFC):
        rd = controller.design
        out["controller"] = {
            "kind": "rpfc",
            "coincidence_points": list(rd.pfc.coincidence_points),
            "time_constant": rd.pfc.time_constant,
            "switching_matrix": np.asarray(rd.switching_matrix).tolist(),
            "sigma_coincidence_points": list(rd.sigma_coincidence_points),
            "sigma_time_constant": rd.sigma_time_constant,
            "sigma_reference": rd.sigma_reference,
            "beta_condition": rd.pfc.beta_condition,
            "gamma_condition": rd.gamma_condition,
            "Ksigma": rd.Ksigma.tolist(),
        }
    else:
        pd = controller.design
        out["controller"] = {
            "kind": "pfc",
            "coincidence_points": list(pd.coincidence_points),
            "time_constant": pd.time_constant,
            "beta_condition": pd.beta_condition,
        }
    return out


def simulation_of(
    data: dict[str, Any], controller: PFC | RPFC, plant: DiscreteModel | None = None
) -> LinearResult | None:
    """Fly the ``[simulation]`` table of a design dictionary; None if there is none.

    The command and the disturbance are steps (:class:`rpfc.analysis.Step`) on the
    design model, or on ``plant`` (a true plant of the same n, m, dt); a single value
    applies to every channel.

    Raises
    ------
    DesignError
        Naming ``simulation.<key>`` for a wrong number of values.
    """
    table = validate_design(data).simulation
    if table is None:
        return None
    m = controller.model.m
    steps = {}
    for name, values, at in (
        ("command", table.command, table.command_at),
        ("disturbance", table.disturbance, table.disturbance_at),
    ):
        if len(values) not in (1, m):
            raise DesignError(
                f"simulation.{name} must hold 1 or m = {m} values (one per channel), "
                f"got {len(values)}"
            )
        steps[name] = Step(tuple(values), at=at)
    try:
        return simulate_linear(
            controller,
            table.duration,
            command=steps["command"],
            disturbance=steps["disturbance"],
            plant=plant,
        )
    except DesignError as exc:  # the file's key for the parameter the message names
        text = str(exc)
        for name, key in _SIMULATION_KEYS:
            if text.startswith(name + " "):
                raise DesignError(key + text[len(name) :]) from None
        raise


#: The parameters of :func:`simulate_linear` a ``[simulation]`` table sets, by its key
#: (longest name first).
_SIMULATION_KEYS = (
    ("command.at", "simulation.command_at"),
    ("disturbance.at", "simulation.disturbance_at"),
    ("command", "simulation.command"),
    ("disturbance", "simulation.disturbance"),
)
