"""Export PFC/RPFC controllers and the paper's flight controller as dependency-free C99.

The generated step is the gain form of the law (:mod:`rpfc.control.kernel`), loop for
loop; the flight controller mirrors :func:`rpfc.quadrotor.cascade.flight_control_step`.
Files are rendered from Jinja2 templates shipped in ``rpfc/codegen/templates``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.codegen.escape import check_c_name, environment
from rpfc.control.controllers import PFC, RPFC
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError
from rpfc.io import atomic_write_text

__all__ = ["ExportResult", "export_c", "export_flight_controller"]

PRECISIONS = {"double": "double", "float": "float"}


@dataclass
class ExportResult:
    """What an export wrote.

    Examples
    --------
    >>> import tempfile
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> res = export_c(PFC(m, (80, 90, 150), 0.2), tempfile.mkdtemp(), name="di",
    ...                precision="float")
    >>> res.name, res.precision, res.files["di.h"].name
    ('di', 'float', 'di.h')
    >>> all(p.parent == res.out_dir and p.is_file() for p in res.files.values())
    True
    """

    name: str
    out_dir: Path
    files: dict[str, Path] = field(default_factory=dict)
    precision: str = "double"


def _env() -> Any:
    return environment()


def c_literal(value: float, precision: str) -> str:
    """A C literal that round-trips ``value`` in the chosen precision.

    Examples
    --------
    >>> c_literal(2.0, "double"), c_literal(0.1, "float"), c_literal(-1e-20, "double")
    ('2.0', '0.100000001f', '-9.9999999999999995e-21')
    """
    v = float(value)
    if not math.isfinite(v):
        raise DesignError(f"cannot export a non-finite value {v!r}")
    if precision == "float":
        text = f"{float(np.float32(v)):.9g}"
    else:
        text = f"{v:.17g}"
        if float(text) != v:  # pragma: no cover - .17g always round-trips
            text = repr(v)
    if not any(c in text for c in ".e"):
        text += ".0"
    return text + ("f" if precision == "float" else "")


def _matrix(name: str, arr: NDArray[np.float64], doc: str, precision: str) -> dict[str, Any]:
    a = np.atleast_2d(np.asarray(arr, dtype=float))
    return {
        "name": name,
        "doc": doc,
        "rows": a.shape[0],
        "cols": a.shape[1],
        "entries": [[c_literal(v, precision) for v in row] for row in a],
    }


def _check_name(name: str) -> str:
    return check_c_name(name)


def _check_precision(precision: str) -> str:
    if precision not in PRECISIONS:
        raise DesignError(f"precision must be 'double' or 'float', got {precision!r}")
    return precision


def _design_of(controller: Any) -> PFCDesign | RPFCDesign:
    if isinstance(controller, (PFC, RPFC)):
        return controller.design
    if isinstance(controller, (PFCDesign, RPFCDesign)):
        return controller
    raise DesignError(f"expected a PFC, RPFC or their design, got {type(controller).__name__}")


def _describe(d: PFCDesign | RPFCDesign) -> str:
    base = d.pfc if isinstance(d, RPFCDesign) else d
    text = (
        f"{'RPFC' if isinstance(d, RPFCDesign) else 'PFC'}, n = {base.model.n}, "
        f"m = {base.model.m}, dt = {base.model.dt:g} s, coincidence points "
        f"{base.coincidence_points}, T = {base.time_constant:g} s"
    )
    if isinstance(d, RPFCDesign):
        text += (
            f",\nS = {np.asarray(d.switching_matrix).tolist()},\nsigma points "
            f"{d.sigma_coincidence_points}, T_sigma = {d.sigma_time_constant:g} s, "
            f"sigma reference {d.sigma_reference!r}"
        )
    return text


def _loop_matrices(
    d: PFCDesign | RPFCDesign, prefix: str, precision: str, full: bool
) -> list[dict[str, Any]]:
    rp = isinstance(d, RPFCDesign)
    m, n = d.Kx.shape
    mats = [
        _matrix(f"{prefix}Kx", d.Kx, "state gain of u0", precision),
        _matrix(f"{prefix}Kc", d.Kc, "command gain of u0", precision),
    ]
    if rp:
        assert isinstance(d, RPFCDesign)
        mats += [
            _matrix(f"{prefix}S", d.switching_matrix, "switching matrix S", precision),
            _matrix(f"{prefix}Ksigma", d.Ksigma, "u1 = Ksigma sigma", precision),
            _matrix(f"{prefix}SAmI", d.SAmI, "S (A - I), z update", precision),
            _matrix(f"{prefix}SB", d.SB, "S B, z update", precision),
        ]
    elif full:  # the flight controller's generic loop function takes every matrix
        z6, z3 = np.zeros((m, n)), np.zeros((m, m))
        mats += [
            _matrix(f"{prefix}S", z6, "unused (PFC)", precision),
            _matrix(f"{prefix}Ksigma", z3, "unused (PFC)", precision),
            _matrix(f"{prefix}SAmI", z6, "unused (PFC)", precision),
            _matrix(f"{prefix}SB", z3, "unused (PFC)", precision),
        ]
    return mats


def _limit_flags(d: PFCDesign | RPFCDesign) -> dict[str, Any]:
    """Template flags of a design's input limits (docs/guide/saturation.md)."""
    lim = d.input_limits
    aw = d.anti_windup if isinstance(d, RPFCDesign) else "none"
    return {"limited": lim is not None, "rated": lim is not None and lim.rate is not None, "aw": aw}


def _limit_matrices(d: PFCDesign | RPFCDesign, precision: str) -> list[dict[str, Any]]:
    """The bounds as 1 x m tables (+-inf as the largest finite value of the precision)."""
    lim = d.input_limits
    if lim is None:
        return []
    big = float(np.finfo(np.float64 if precision == "double" else np.float32).max)
    rows = [
        ("lower", lim.lower, "lower bounds of u"),
        ("upper", lim.upper, "upper bounds of u"),
    ]
    if lim.rate is not None:
        rows.append(("rate_dt", lim.rate * d.model.dt, "rate bounds times dt, per step"))
    return [_matrix(n, np.clip(v, -big, big).reshape(1, -1), doc, precision) for n, v, doc in rows]


def _common(precision: str) -> dict[str, Any]:
    from rpfc import __version__

    lit = lambda v: c_literal(v, precision)  # noqa: E731
    return {
        "version": __version__,
        "ctype": PRECISIONS[precision],
        "zero": lit(0.0),
        "one": lit(1.0),
        "two": lit(2.0),
        "four": lit(4.0),
        "half_pi": lit(math.pi / 2),
        "fs": "" if precision == "double" else "f",
        "precision": precision,
    }


def _write(out: Path, files: dict[str, str]) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    return {fname: atomic_write_text(out / fname, text) for fname, text in files.items()}


def export_c(
    controller: PFC | RPFC | PFCDesign | RPFCDesign,
    out_dir: str | Path,
    name: str = "rpfc_controller",
    precision: str = "double",
    example_steps: int = 200,
) -> ExportResult:
    """Write ``NAME.h``, ``NAME.c``, ``example_main.c``, ``Makefile`` and ``CMakeLists.txt``.

    Parameters
    ----------
    controller : PFC, RPFC or their design
    out_dir : path
        Created if missing; existing files of the same names are replaced atomically.
    name : str
        C identifier prefixing every symbol (``NAME_step``, ``NAME_state``, ...).
    precision : {"double", "float"}
        The scalar type ``NAME_real``.
    example_steps : int
        Steps of the closed loop in ``example_main.c``.

    Returns
    -------
    ExportResult

    Examples
    --------
    >>> import tempfile
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> res = export_c(PFC(m, (80, 90, 150), 0.2), tempfile.mkdtemp(), name="di")
    >>> sorted(res.files)
    ['CMakeLists.txt', 'Makefile', 'di.c', 'di.h', 'example_main.c']
    """
    name = _check_name(name)
    precision = _check_precision(precision)
    d = _design_of(controller)
    rp = isinstance(d, RPFCDesign)
    model = d.model
    env = _env()
    lit = lambda v: c_literal(v, precision)  # noqa: E731
    ctx = {
        **_common(precision),
        "name": name,
        "NAME": name.upper(),
        "rpfc": rp,
        "kind_title": "RPFC" if rp else "PFC",
        "nx": model.n,
        "nu": model.m,
        "dt_literal": lit(model.dt),
        "design_comment": _describe(d),
        "matrices": _loop_matrices(d, "", precision, full=False) + _limit_matrices(d, precision),
        **_limit_flags(d),
        "model_A": [[lit(v) for v in row] for row in model.A],
        "model_B": [[lit(v) for v in row] for row in model.B],
        "model_C": [[lit(v) for v in row] for row in model.C],
        "steps": int(example_steps),
        "print_every": max(1, int(example_steps) // 10),
        "ldlibs": "",
    }
    files = {
        f"{name}.h": env.get_template("controller.h.j2").render(ctx),
        f"{name}.c": env.get_template("controller.c.j2").render(ctx),
        "example_main.c": env.get_template("example_main.c.j2").render(ctx),
        "Makefile": env.get_template("Makefile.j2").render(ctx),
        "CMakeLists.txt": env.get_template("CMakeLists.txt.j2").render(ctx),
    }
    return ExportResult(
        name=name, out_dir=Path(out_dir), files=_write(Path(out_dir), files), precision=precision
    )


def export_flight_controller(
    source: Any, out_dir: str | Path, name: str = "rpfc_flight", precision: str = "double"
) -> ExportResult:
    """Export the whole cascade of a scenario (or a FlightControllerDesign) as C.

    ``NAME_step(state, x[16], zeta_c[3], omega_c[4])`` runs: translational law ->
    attitude-command generator -> rotational law -> mixer, exactly as
    :func:`rpfc.quadrotor.cascade.flight_control_step`.

    Examples
    --------
    >>> import tempfile, rpfc
    >>> res = export_flight_controller(rpfc.paper_scenario("rpfc", 2), tempfile.mkdtemp())
    >>> sorted(res.files)
    ['CMakeLists.txt', 'Makefile', 'example_main.c', 'rpfc_flight.c', 'rpfc_flight.h']
    """
    from rpfc.quadrotor.cascade import FlightControllerDesign
    from rpfc.sim.scenario import Scenario

    name = _check_name(name)
    precision = _check_precision(precision)
    if isinstance(source, Scenario):
        design = source.flight_controller()
        scen_comment = f"{source.name} ({source.description or 'custom'})"
        scen_name, scen_description = source.name, source.description
    elif isinstance(source, FlightControllerDesign):
        design, scen_comment = source, "custom FlightControllerDesign"
        scen_name, scen_description = "", ""
    else:
        raise DesignError(
            f"expected a Scenario or FlightControllerDesign, got {type(source).__name__}"
        )
    loops: dict[str, PFCDesign | RPFCDesign] = {}
    for loop in ("translational", "rotational"):
        d = getattr(design, loop)
        if not isinstance(d, (PFCDesign, RPFCDesign)):
            raise DesignError(
                f"{loop} loop: the C export needs a PFC or RPFC design, got {type(d).__name__}"
            )
        if d.Kx.shape != (3, 6):
            raise DesignError(f"{loop} loop must have 6 states and 3 inputs, got {d.Kx.shape}")
        if d.input_limits is not None or design.limits is not None:
            raise DesignError(
                "the flight-controller export has no input or cascade limits "
                "(docs/guide/saturation.md); export each loop with export_c instead"
            )
        loops[loop] = d
    t_design, r_design = loops["translational"], loops["rotational"]
    par = design.params
    lit = lambda v: c_literal(v, precision)  # noqa: E731
    env = _env()
    ctx = {
        **_common(precision),
        "name": name,
        "NAME": name.upper(),
        "t_kind": "RPFC" if t_design.records_sliding else "PFC",
        "r_kind": "RPFC" if r_design.records_sliding else "PFC",
        "t_rpfc": int(t_design.records_sliding),
        "r_rpfc": int(r_design.records_sliding),
        "scenario_comment": scen_comment,
        "scenario_name": scen_name,
        "scenario_description": scen_description,
        "t_comment": _describe(t_design),
        "r_comment": _describe(r_design),
        "dt_literal": lit(t_design.model.dt),
        "mass": lit(par.mass),
        "gravity": lit(par.gravity),
        "arm": lit(par.arm_length),
        "cl": lit(par.lift_coefficient),
        "cd": lit(par.drag_coefficient),
        "hover": lit(par.hover_speed),
        "matrices": (
            _loop_matrices(t_design, "T_", precision, full=True)
            + _loop_matrices(r_design, "R_", precision, full=True)
        ),
        "ldlibs": "-lm",
    }
    files = {
        f"{name}.h": env.get_template("flight.h.j2").render(ctx),
        f"{name}.c": env.get_template("flight.c.j2").render(ctx),
        "example_main.c": env.get_template("flight_example_main.c.j2").render(ctx),
        "Makefile": env.get_template("Makefile.j2").render(ctx),
        "CMakeLists.txt": env.get_template("CMakeLists.txt.j2").render(ctx),
    }
    return ExportResult(
        name=name, out_dir=Path(out_dir), files=_write(Path(out_dir), files), precision=precision
    )
