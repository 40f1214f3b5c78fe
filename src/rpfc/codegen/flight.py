"""Export the whole flight controller of a scenario as C (both loops, the attitude-command
generator, the cascade limits and the mixer), mirroring
:func:`rpfc.quadrotor.cascade.flight_control_step`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rpfc.codegen.export import (
    ExportResult,
    _build_files,
    _check_name,
    _check_options,
    _check_precision,
    _common,
    _describe,
    _env,
    _write,
)
from rpfc.codegen.gains import c_literal, c_real, design_hash, loop_data
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError
from rpfc.quadrotor.limits import YAW_THRUST_SHARE

if TYPE_CHECKING:
    from rpfc.quadrotor.cascade import FlightControllerDesign
    from rpfc.sim.scenario import Scenario

__all__ = ["PITCH_MARGIN_DEG", "export_flight_controller"]

#: A step is refused when the pitch is within this many degrees of +-90 deg, where the
#: Euler-rate transform (eq. 64) divides by cos(Theta) (1/cos 85 deg = 11.5).
PITCH_MARGIN_DEG = 5.0


def _loops(design: Any) -> dict[str, PFCDesign | RPFCDesign]:
    loops: dict[str, PFCDesign | RPFCDesign] = {}
    for loop in ("translational", "rotational"):
        d = getattr(design, loop)
        if not isinstance(d, (PFCDesign, RPFCDesign)):
            raise DesignError(
                f"{loop} loop: the C export needs a PFC or RPFC design, got {type(d).__name__}"
            )
        if d.Kx.shape != (3, 6):
            raise DesignError(f"{loop} loop must have 6 states and 3 inputs, got {d.Kx.shape}")
        loops[loop] = d
    return loops


def _cascade_ctx(lim: Any, par: Any, precision: str) -> dict[str, Any]:
    """Literals of the cascade limits, computed as rpfc.quadrotor.limits computes them."""
    if lim is None:
        hover = par.hover_speed
        return {"cascade": False, "hover_cmd": c_literal(hover, precision)}
    lo = lim.omega_min * lim.omega_min
    hi = lim.omega_max * lim.omega_max
    hover = min(max(par.hover_speed, lim.omega_min), lim.omega_max)
    real = lambda v: c_real(v, precision)  # noqa: E731
    text = lambda v: f"{v:g}".replace("inf", "unbounded")  # noqa: E731
    return {
        "cascade": True,
        "hover_cmd": c_literal(hover, precision),
        "tan_max_tilt": real(math.tan(lim.max_tilt)),
        "min_thrust": real(lim.min_thrust),
        "max_thrust": real(lim.max_thrust),
        "omega_sq_min": real(lo),
        "omega_sq_max": real(hi),
        "bound_tol": real(1e-9 * hi if math.isfinite(hi) else 0.0),
        "one_plus_1e9": c_literal(1.0 + 1e-9, precision),
        "one_minus_share": c_literal(1.0 - YAW_THRUST_SHARE, precision),
        "one_plus_share": c_literal(1.0 + YAW_THRUST_SHARE, precision),
        "e9": c_literal(1e-9, precision),
        "e6": c_literal(1e-6, precision),
        "max_tilt_deg": f"{math.degrees(lim.max_tilt):.6g}",
        "min_thrust_text": text(lim.min_thrust),
        "max_thrust_text": text(lim.max_thrust),
        "omega_min_text": text(lim.omega_min),
        "omega_max_text": text(lim.omega_max),
    }


def export_flight_controller(
    source: Scenario | FlightControllerDesign,
    out_dir: str | Path,
    name: str = "rpfc_flight",
    precision: str = "double",
    *,
    runtime_gains: bool = False,
    eliminate_zeros: bool = False,
) -> ExportResult:
    """Export the whole cascade of a scenario (or a FlightControllerDesign) as C.

    ``NAME_step(state, x[16], zeta_c[3], omega_c[4])`` runs: translational law ->
    (tilt limit and thrust cap) -> attitude-command generator -> rotational law ->
    mixer (with priority and rotor limits when the design has cascade limits), exactly
    as :func:`rpfc.quadrotor.cascade.flight_control_step`, and returns a status; a
    refused step writes ``NAME_HOVER_OMEGA`` to every rotor. The options are those of
    :func:`~rpfc.codegen.export.export_c`.

    Parameters
    ----------
    source : Scenario or FlightControllerDesign
        The scenario whose cascade to export (designed here), or its design.
    out_dir : str or Path
        The folder of the ``.c`` and ``.h`` files.
    name : str, optional
        The C identifier prefixing every symbol.
    precision : {"double", "float"}, optional
        The C type of the arithmetic.
    runtime_gains : bool, optional
        Read the gains from a struct at run time instead of compiling them in.
    eliminate_zeros : bool, optional
        Leave out the multiplications by gains that are exactly zero.

    Returns
    -------
    ExportResult
        The files written and the export's options.

    Examples
    --------
    >>> import tempfile, rpfc
    >>> res = export_flight_controller(rpfc.paper_scenario("rpfc", 2), tempfile.mkdtemp())
    >>> [f for f in sorted(res.files) if f.startswith("rpfc")]
    ['rpfc_flight.c', 'rpfc_flight.h']
    """
    from rpfc.quadrotor.cascade import FlightControllerDesign
    from rpfc.sim.scenario import Scenario

    name = _check_name(name)
    precision = _check_precision(precision)
    _check_options(runtime_gains, eliminate_zeros)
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
    loops = _loops(design)
    t_design, r_design = loops["translational"], loops["rotational"]
    cascade = design.limits is not None
    par = design.params
    lit = lambda v: c_literal(v, precision)  # noqa: E731
    env = _env()

    def law(tag: str, d: PFCDesign | RPFCDesign, sparse: bool) -> dict[str, Any]:
        return loop_data(
            d,
            pre=f"{tag[0].upper()}_",
            fn=f"law_{tag}",
            lst=f"{name}_loop_state",
            title=f"the {tag} law",
            precision=precision,
            eliminate_zeros=sparse,
            downstream=cascade,
        )

    t_law, r_law = (
        law("translational", t_design, eliminate_zeros),
        law("rotational", r_design, eliminate_zeros),
    )
    dense = (
        law("translational", t_design, False)["multiplications"]
        + law("rotational", r_design, False)["multiplications"]
    )
    matrices = t_law["matrices"] + r_law["matrices"]
    lim = design.limits
    dhash = design_hash(
        "flight",
        t_design.model.dt,
        par.as_vector(),
        repr(lim),
        *(m["values"] for m in matrices),
    )
    ctx = {
        **_common(precision, runtime_gains, eliminate_zeros),
        **_cascade_ctx(lim, par, precision),
        "name": name,
        "NAME": name.upper(),
        "t_kind": "RPFC" if t_design.records_sliding else "PFC",
        "r_kind": "RPFC" if r_design.records_sliding else "PFC",
        "t_law": t_law,
        "r_law": r_law,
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
        "min_cos_pitch": lit(math.cos(math.radians(90.0 - PITCH_MARGIN_DEG))),
        "pitch_margin_deg": f"{PITCH_MARGIN_DEG:g}",
        "matrices": matrices,
        "mults": t_law["multiplications"] + r_law["multiplications"],
        "mults_dense": dense,
        "design_hash": dhash,
        "flight": True,
        "fallback_doc": f"{name.upper()}_HOVER_OMEGA on every rotor (the safe hover command)",
        "ldlibs": "-lm",
    }
    files = _build_files(env, ctx, "flight_example_main.c.j2")
    files[f"{name}.h"] = env.get_template("flight.h.j2").render(ctx)
    files[f"{name}.c"] = env.get_template("flight.c.j2").render(ctx)
    return ExportResult(
        name=name,
        out_dir=Path(out_dir),
        files=_write(Path(out_dir), files),
        precision=precision,
        runtime_gains=runtime_gains,
        eliminate_zeros=eliminate_zeros,
        multiplications=ctx["mults"],
        design_hash=dhash,
    )
