"""Export PFC/RPFC controllers and the paper's flight controller as dependency-free C99.

The generated step is the gain form of the law (:mod:`rpfc.control.kernel`), loop for
loop; the flight controller (:mod:`rpfc.codegen.flight`) mirrors
:func:`rpfc.quadrotor.cascade.flight_control_step`.
Files are rendered from Jinja2 templates shipped in ``rpfc/codegen/templates``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.codegen.escape import check_c_name, check_symbols, environment, include_guard
from rpfc.codegen.gains import c_literal, design_hash, loop_data
from rpfc.control.constraints import BACKCALC_GAIN
from rpfc.control.controllers import PFC, RPFC
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError
from rpfc.io import atomic_write_text, ensure_dir

__all__ = ["ExportResult", "c_literal", "export_c"]

PRECISIONS = {"double": "double", "float": "float"}
#: A runtime gain must be within this factor of the design's (both ways), of the same sign.
GAIN_RANGE = 10.0


@dataclass
class ExportResult:
    """What an export wrote.

    ``multiplications`` counts the gain multiplications of one step (fewer with
    ``eliminate_zeros``); ``design_hash`` is the ``NAME_DESIGN_HASH`` of the header.

    Attributes
    ----------
    name : str
        The C identifier prefixing every symbol.
    out_dir : Path
        The folder written.
    files : dict
        File name -> path of each file written.
    precision : str
        "double" or "float".
    runtime_gains, eliminate_zeros : bool
        The export's options.
    multiplications : int
        Gain multiplications of one step.
    design_hash : str
        The design's hash in the header.
    matrices : list of tuple
        (name, rows, columns) of each gain matrix exported.

    Examples
    --------
    >>> import tempfile
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> res = export_c(PFC(m, (80, 90, 150), 0.2), tempfile.mkdtemp(), name="di",
    ...                precision="float")
    >>> res.name, res.precision, res.files["di.h"].name
    ('di', 'float', 'di.h')
    >>> all(p == res.out_dir / f and p.is_file() for f, p in res.files.items())
    True
    """

    name: str
    out_dir: Path
    files: dict[str, Path] = field(default_factory=dict)
    precision: str = "double"
    runtime_gains: bool = False
    eliminate_zeros: bool = False
    multiplications: int = 0
    design_hash: str = ""
    matrices: list[tuple[str, int, int]] = field(default_factory=list)


def _env() -> Any:
    return environment()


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


def _common(precision: str, runtime_gains: bool, eliminate_zeros: bool) -> dict[str, Any]:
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
        "backcalc_gain": lit(BACKCALC_GAIN),
        "thousand": lit(1000.0),
        "fs": "" if precision == "double" else "f",
        "gain_range": lit(GAIN_RANGE),
        "precision": precision,
        "runtime": bool(runtime_gains),
        "sparse": bool(eliminate_zeros),
    }


def _write(
    out: Path, files: dict[str, str], name: str = "", tables: tuple[str, ...] = ()
) -> dict[str, Path]:
    if name:
        check_symbols(name, files, list(tables))  # before anything is written
    ensure_dir(out)
    written = {}
    for fname, text in files.items():
        written[fname] = atomic_write_text(out / fname, text)
    return written


def _build_files(env: Any, ctx: dict[str, Any], example: str) -> dict[str, str]:
    """The build files, the hosted example and the bare-metal example of an export."""
    name = ctx["name"]
    return {
        f"{name}.h": "",  # placeholders keep the order: header, source first
        f"{name}.c": "",
        "example_main.c": env.get_template(example).render(ctx),
        "Makefile": env.get_template("Makefile.j2").render(ctx),
        "CMakeLists.txt": env.get_template("CMakeLists.txt.j2").render(ctx),
        "arm-none-eabi.cmake": env.get_template("arm-none-eabi.cmake.j2").render(ctx),
        "baremetal/startup.c": env.get_template("baremetal_startup.c.j2").render(ctx),
        "baremetal/main.c": env.get_template("baremetal_main.c.j2").render(ctx),
        "baremetal/semihost.h": env.get_template("baremetal_semihost.h.j2").render(ctx),
        "baremetal/mps2_an386.ld": env.get_template("baremetal_mps2_an386.ld.j2").render(ctx),
    }


def _check_options(runtime_gains: Any, eliminate_zeros: Any) -> None:
    for opt, v in (("runtime_gains", runtime_gains), ("eliminate_zeros", eliminate_zeros)):
        if not isinstance(v, bool):
            raise DesignError(f"{opt} must be True or False, got {v!r}")


def export_c(
    controller: PFC | RPFC | PFCDesign | RPFCDesign,
    out_dir: str | Path,
    name: str = "rpfc_controller",
    precision: str = "double",
    example_steps: int = 200,
    *,
    runtime_gains: bool = False,
    eliminate_zeros: bool = False,
) -> ExportResult:
    """Write ``NAME.h``, ``NAME.c``, the examples (hosted and bare-metal) and build files.

    Parameters
    ----------
    controller : PFC, RPFC or their design
    out_dir : path
        Created if missing; existing files of the same names are replaced atomically.
    name : str
        C identifier prefixing every symbol (``NAME_step``, ``NAME_state``, ...) and
        every build target (``NAME``, ``NAME_example``, ``NAME_firmware``).
    precision : {"double", "float"}
        The scalar type ``NAME_real``.
    example_steps : int
        Steps of the closed loop in ``example_main.c``.
    runtime_gains : bool
        Gains in a ``const NAME_params`` struct passed to ``NAME_reset`` and
        ``NAME_step`` (``NAME_default_params`` holds the design's), for a parameter
        system; else static tables in ``NAME.c``.
    eliminate_zeros : bool
        Leave out every product with an exactly zero gain (same result for finite
        inputs; inputs read by no non-zero gain are then not checked).

    Returns
    -------
    ExportResult

    Examples
    --------
    >>> import tempfile
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> res = export_c(PFC(m, (80, 90, 150), 0.2), tempfile.mkdtemp(), name="di")
    >>> sorted(res.files)[:4]
    ['CMakeLists.txt', 'Makefile', 'arm-none-eabi.cmake', 'baremetal/main.c']
    >>> res.multiplications  # u0 = Kx x + Kc yc: 1 x 2 + 1 x 1
    3
    """
    name = _check_name(name)
    precision = _check_precision(precision)
    _check_options(runtime_gains, eliminate_zeros)
    d = _design_of(controller)
    rp = isinstance(d, RPFCDesign)
    model = d.model
    env = _env()
    lit = lambda v: c_literal(v, precision)  # noqa: E731

    def law_of(sparse: bool) -> dict[str, Any]:
        return loop_data(
            d,
            pre="",
            fn="law",
            lst=f"{name}_state",
            title="the law",
            precision=precision,
            eliminate_zeros=sparse,
            downstream=False,
        )

    law, dense = law_of(eliminate_zeros), law_of(False)
    dhash = design_hash("PFC/RPFC", model.dt, *(m["values"] for m in law["matrices"]))
    ctx = {
        **_common(precision, runtime_gains, eliminate_zeros),
        "name": name,
        "NAME": name.upper(),
        "guard": include_guard(name),
        "rpfc": rp,
        "kind_title": "RPFC" if rp else "PFC",
        "nx": model.n,
        "nu": model.m,
        "dt_literal": lit(model.dt),
        "design_comment": _describe(d),
        "law": law,
        "matrices": law["matrices"],
        "needs_huge_val": any(
            "HUGE_VAL" in e for m in law["matrices"] for row in m["entries"] for e in row
        ),
        "limited": law["limited"],
        "rated": law["rated"],
        "aw": law["aw"],
        "mults": law["multiplications"],
        "mults_dense": dense["multiplications"],
        "design_hash": dhash,
        "flight": False,
        "fallback_doc": "the last valid command (0 after a reset)",
        "model_A": [[lit(v) for v in row] for row in model.A],
        "model_B": [[lit(v) for v in row] for row in model.B],
        "model_C": [[lit(v) for v in row] for row in model.C],
        "steps": int(example_steps),
        "print_every": max(1, int(example_steps) // 10),
        "ldlibs": "",
    }
    files = _build_files(env, ctx, "example_main.c.j2")
    files[f"{name}.h"] = env.get_template("controller.h.j2").render(ctx)
    files[f"{name}.c"] = env.get_template("controller.c.j2").render(ctx)
    return ExportResult(
        name=name,
        out_dir=Path(out_dir),
        files=_write(Path(out_dir), files, name, tuple(m["name"] for m in law["matrices"])),
        precision=precision,
        runtime_gains=runtime_gains,
        eliminate_zeros=eliminate_zeros,
        multiplications=law["multiplications"],
        design_hash=dhash,
        matrices=[(m["name"], m["rows"], m["cols"]) for m in law["matrices"]],
    )
