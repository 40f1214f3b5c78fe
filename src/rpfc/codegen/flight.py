"""Export the whole flight controller of a scenario as C (both loops, the attitude-command
generator, the cascade limits and the mixer), mirroring
:func:`rpfc.quadrotor.cascade.flight_control_step`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rpfc.codegen.escape import include_guard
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

__all__ = [
    "HOLD_TIME",
    "PITCH_MARGIN_DEG",
    "check_rotor_limits",
    "export_flight_controller",
    "with_rotor_limits",
]

#: A step is refused when the pitch (or the roll) is within this many degrees of +-90 deg
#: or beyond: the Euler-rate transform (eq. 64) divides by cos(Theta) (1/cos 85 deg = 11.5),
#: and the attitude command (eqs. 83-84) is made for a vehicle the right way up.
PITCH_MARGIN_DEG = 5.0
#: Refused steps in a row (times dt, s) for which the last valid command is held; from the
#: next refusal on the fallback is the hover command, and the step accepted after such a
#: run (or after an attitude refusal) starts from a re-initialised state.
HOLD_TIME = 0.5


def check_rotor_limits(lim: Any, where: str) -> None:
    """Refuse a flight controller whose rotor commands would not be bounded.

    Without cascade limits the paper's mixer writes 0 rad/s for a negative square and has no
    upper bound; the export needs ``[limits] max_tilt`` with ``[actuators] omega_min > 0``
    and a finite ``omega_max`` (``where`` names the source in the message).
    """
    if lim is None:
        raise DesignError(
            f"{where}: the flight-controller export needs the vehicle's rotor limits, and "
            "this design has none (without them the paper mixer commands 0 rad/s or any speed): "
            "set [limits] max_tilt and [actuators] omega_min > 0 and a finite omega_max "
            "(as scenarios/realistic-limits.toml does)"
        )
    if not (math.isfinite(lim.omega_min) and lim.omega_min > 0.0):
        raise DesignError(
            f"{where}: actuators.omega_min must be > 0 rad/s for the flight-controller "
            f"export (the rotors must never be commanded to stop), got {lim.omega_min!r}"
        )
    if not math.isfinite(lim.omega_max):
        raise DesignError(
            f"{where}: actuators.omega_max must be finite for the flight-controller "
            f"export (an unbounded rotor command), got {lim.omega_max!r}"
        )


def with_rotor_limits(
    design: Any, omega_min: float, omega_max: float, max_tilt_deg: float = 80.0
) -> Any:
    """``design`` (a FlightControllerDesign) with cascade limits: rotors within
    ``[omega_min, omega_max]`` rad/s, thrust from the rotors' least to their full thrust
    ``4 C_L omega^2``, tilt at most ``max_tilt_deg``; the loops are unchanged.

    Examples
    --------
    >>> import rpfc
    >>> d = with_rotor_limits(rpfc.paper_scenario("rpfc", 2).flight_controller(), 50, 2000)
    >>> d.limits.omega_min, d.limits.omega_max, round(d.limits.max_thrust, 6)
    (50.0, 2000.0, 80.0)
    """
    import dataclasses

    from rpfc.quadrotor.limits import CascadeLimits

    cl = design.params.lift_coefficient
    lim = CascadeLimits(
        max_tilt=math.radians(max_tilt_deg),
        min_thrust=4.0 * cl * float(omega_min) ** 2,
        max_thrust=4.0 * cl * float(omega_max) ** 2,
        omega_min=float(omega_min),
        omega_max=float(omega_max),
    )
    check_rotor_limits(lim, "with_rotor_limits")
    return dataclasses.replace(design, limits=lim)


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


def _cascade_ctx(lim: Any, par: Any, dt: float, precision: str) -> dict[str, Any]:
    """Literals of the cascade limits, computed as rpfc.quadrotor.limits computes them."""
    lo = lim.omega_min * lim.omega_min
    hi = lim.omega_max * lim.omega_max
    hover = min(max(par.hover_speed, lim.omega_min), lim.omega_max)
    real = lambda v, k: c_real(v, precision, k)  # noqa: E731
    lit = lambda v, k: c_literal(v, precision, k)  # noqa: E731
    return {
        "cascade": True,
        "hover_cmd": lit(hover, "hover speed"),
        "tan_max_tilt": real(math.tan(lim.max_tilt), "tan(limits.max_tilt)"),
        "min_thrust": real(lim.min_thrust, "limits.thrust_min"),
        "max_thrust": real(lim.max_thrust, "limits.thrust_max"),
        "omega_sq_min": real(lo, "actuators.omega_min squared"),
        "omega_sq_max": real(hi, "actuators.omega_max squared"),
        "bound_tol": real(1e-9 * hi, "the rounding tolerance 1e-9 omega_max^2"),
        "one_plus_1e9": lit(1.0 + 1e-9, "1 + 1e-9"),
        "one_minus_share": lit(1.0 - YAW_THRUST_SHARE, "1 - YAW_THRUST_SHARE"),
        "one_plus_share": lit(1.0 + YAW_THRUST_SHARE, "1 + YAW_THRUST_SHARE"),
        "e9": lit(1e-9, "1e-9"),
        "e6": lit(1e-6, "1e-6"),
        "max_tilt_deg": f"{math.degrees(lim.max_tilt):.6g}",
        "min_thrust_text": f"{lim.min_thrust:g}",
        "max_thrust_text": f"{lim.max_thrust:g}",
        "omega_min_text": f"{lim.omega_min:g}",
        "omega_max_text": f"{lim.omega_max:g}",
        "omega_min_lit": lit(lim.omega_min, "actuators.omega_min"),
        "omega_max_lit": lit(lim.omega_max, "actuators.omega_max"),
        "hold_steps": max(1, round(HOLD_TIME / dt)),
        "hold_time": f"{HOLD_TIME:g}",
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
    tilt limit and thrust cap -> attitude-command generator -> rotational law ->
    priority mixer within the rotor limits, exactly as
    :func:`rpfc.quadrotor.cascade.flight_control_step`, and returns a status. The design
    must have cascade limits with ``omega_min > 0`` and a finite ``omega_max``
    (:func:`check_rotor_limits`; :func:`with_rotor_limits` adds them to a design), so that
    every rotor command is bounded. The fail-safe contract (refusal count, the held and
    hover fallbacks, the re-initialised resume) is in the header and
    docs/guide/export-c.md. The options are those of :func:`~rpfc.codegen.export.export_c`.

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
    >>> design = with_rotor_limits(rpfc.paper_scenario("rpfc", 2).flight_controller(), 50, 2000)
    >>> res = export_flight_controller(design, tempfile.mkdtemp())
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
    where = f"scenario {scen_name!r}" if scen_name else "FlightControllerDesign.limits"
    check_rotor_limits(design.limits, where)
    cascade = True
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
        **_cascade_ctx(lim, par, t_design.model.dt, precision),
        "name": name,
        "NAME": name.upper(),
        "guard": include_guard(name),
        "t_kind": "RPFC" if t_design.records_sliding else "PFC",
        "r_kind": "RPFC" if r_design.records_sliding else "PFC",
        "t_law": t_law,
        "r_law": r_law,
        "scenario_comment": scen_comment,
        "scenario_name": scen_name,
        "scenario_description": scen_description,
        "t_comment": _describe(t_design),
        "r_comment": _describe(r_design),
        "dt_literal": c_literal(t_design.model.dt, precision, "simulation.dt"),
        "mass": c_literal(par.mass, precision, "vehicle.mass"),
        "gravity": c_literal(par.gravity, precision, "vehicle.gravity"),
        "arm": c_literal(par.arm_length, precision, "vehicle.arm_length"),
        "cl": c_literal(par.lift_coefficient, precision, "vehicle.lift_coefficient"),
        "cd": c_literal(par.drag_coefficient, precision, "vehicle.drag_coefficient"),
        "hover": c_literal(par.hover_speed, precision, "hover speed"),
        "min_cos_pitch": lit(math.cos(math.radians(90.0 - PITCH_MARGIN_DEG))),
        "pitch_margin_deg": f"{PITCH_MARGIN_DEG:g}",
        "matrices": matrices,
        "mults": t_law["multiplications"] + r_law["multiplications"],
        "mults_dense": dense,
        "design_hash": dhash,
        "flight": True,
        "fallback_doc": (
            f"the last valid command for up to {name.upper()}_HOLD_STEPS refused steps in a "
            f"row, then {name.upper()}_HOVER_OMEGA on every rotor"
        ),
        "ldlibs": "-lm",
    }
    files = _build_files(env, ctx, "flight_example_main.c.j2")
    files[f"{name}.h"] = env.get_template("flight.h.j2").render(ctx)
    files[f"{name}.c"] = env.get_template("flight.c.j2").render(ctx)
    return ExportResult(
        name=name,
        out_dir=Path(out_dir),
        files=_write(Path(out_dir), files, name, tuple(m["name"] for m in matrices)),
        precision=precision,
        runtime_gains=runtime_gains,
        eliminate_zeros=eliminate_zeros,
        multiplications=ctx["mults"],
        design_hash=dhash,
        matrices=[(m["name"], m["rows"], m["cols"]) for m in matrices],
    )
