"""Named layouts of the arrays that cross between the engines.

The compiled kernel (:mod:`rpfc.sim.compiled`), the Python engine
(:mod:`rpfc.sim.runner`) and the batch kernel (:mod:`rpfc.campaign.batch`) exchange
plain float arrays; each one's columns are declared here once. The kernels index through
the integer constants (numba reads module-level integers as compile-time constants), the
Python side through the names and slices.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rpfc.quadrotor.dynamics import INPUT_SIZE, STATE_SIZE
from rpfc.sim.metrics import ISE_KEYS, MSV_KEYS

__all__ = [
    "FLIGHT_COLUMNS",
    "LOOP_NAMES",
    "LOOP_SIGNALS",
    "LOOP_SIGNAL_UNITS",
    "METRIC_NAMES",
    "OPTION_NAMES",
    "RECORD_COLUMNS",
    "RECORD_SLICES",
    "RECORD_WIDTH",
    "WORK_ROW",
    "WORK_WIDTH",
    "flight_column_units",
    "loop_columns",
    "record_arrays",
    "record_views",
]

FloatArray = NDArray[np.float64]

#: The two loops of the cascade, translational (outer) then rotational (inner).
LOOP_NAMES = ("translational", "rotational")
#: Names of the per-loop RPFC signals recorded when present (3 values each).
LOOP_SIGNALS = ("u0", "u1", "sigma")


def loop_columns(loop: str) -> tuple[str, ...]:
    """Record column names of a loop's signals, e.g. ``"translational.u0"``."""
    return tuple(f"{loop}.{s}" for s in LOOP_SIGNALS)


# ---------------------------------------------------------------- one recorded sample
#: Columns of one recorded sample: (name, width). The first five are the
#: :class:`~rpfc.sim.result.FlightResult` attributes of the same name.
RECORD_COLUMNS: tuple[tuple[str, int], ...] = (
    ("state", STATE_SIZE),  # x, see rpfc.quadrotor.dynamics
    ("attitude_command", 3),  # eta_c, rad
    ("rotor_command", 4),  # O_c, rad/s
    ("force", 3),  # f_u, N
    ("moment", 3),  # M_c, N m
    *((name, 3) for loop in LOOP_NAMES for name in loop_columns(loop)),
)


def _slices(columns: tuple[tuple[str, int], ...]) -> dict[str, slice]:
    out, start = {}, 0
    for name, width in columns:
        out[name] = slice(start, start + width)
        start += width
    return out


#: Column slice of each record name.
RECORD_SLICES: dict[str, slice] = _slices(RECORD_COLUMNS)
RECORD_WIDTH: int = sum(width for _, width in RECORD_COLUMNS)
#: First column of each block (for the kernels).
REC_STATE: int = RECORD_SLICES["state"].start
REC_ATTITUDE_COMMAND: int = RECORD_SLICES["attitude_command"].start
REC_ROTOR_COMMAND: int = RECORD_SLICES["rotor_command"].start
REC_FORCE: int = RECORD_SLICES["force"].start
REC_MOMENT: int = RECORD_SLICES["moment"].start
REC_TRANSLATIONAL_U0: int = RECORD_SLICES["translational.u0"].start
REC_TRANSLATIONAL_U1: int = RECORD_SLICES["translational.u1"].start
REC_TRANSLATIONAL_SIGMA: int = RECORD_SLICES["translational.sigma"].start
REC_ROTATIONAL_U0: int = RECORD_SLICES["rotational.u0"].start
REC_ROTATIONAL_U1: int = RECORD_SLICES["rotational.u1"].start
REC_ROTATIONAL_SIGMA: int = RECORD_SLICES["rotational.sigma"].start


def record_arrays(
    record: FloatArray, loops: tuple[str, ...]
) -> tuple[dict[str, FloatArray], dict[str, dict[str, FloatArray]]]:
    """Split a record (K, RECORD_WIDTH) into the named arrays (contiguous copies).

    Returns the per-sample blocks by name (``state``, ``attitude_command``, ...) and, for
    each loop in ``loops``, its signals ``{"u0", "u1", "sigma"}``.

    Examples
    --------
    >>> rec = np.arange(2.0 * RECORD_WIDTH).reshape(2, RECORD_WIDTH)
    >>> blocks, sig = record_arrays(rec, ("rotational",))
    >>> u0 = sig["rotational"]["u0"]
    >>> blocks["rotor_command"].shape, sorted(sig["rotational"]), float(u0[0, 0])
    ((2, 4), ['sigma', 'u0', 'u1'], 38.0)
    """
    blocks = {
        name: np.ascontiguousarray(record[:, RECORD_SLICES[name]])
        for name, _ in RECORD_COLUMNS
        if "." not in name
    }
    signals = {
        loop: {
            s: np.ascontiguousarray(record[:, RECORD_SLICES[f"{loop}.{s}"]]) for s in LOOP_SIGNALS
        }
        for loop in loops
    }
    return blocks, signals


def record_views(
    buf: FloatArray, samples: int, n: int, loops: tuple[str, ...]
) -> tuple[dict[str, FloatArray], dict[str, dict[str, FloatArray]]]:
    """The named arrays of a flat record, as views (no copy), trimmed to ``n`` samples.

    The compiled engine writes its record of ``samples`` rows in this final layout:
    ``buf`` (samples * RECORD_WIDTH,) holds each column block of
    :data:`RECORD_COLUMNS` as one C-contiguous (samples, width) array, block after block
    (block ``b`` starts at ``RECORD_SLICES[b].start * samples``). Returns the blocks and
    the loop signals like :func:`record_arrays`.

    Examples
    --------
    >>> buf = np.arange(2.0 * RECORD_WIDTH)
    >>> blocks, sig = record_views(buf, 2, 1, ("rotational",))
    >>> blocks["state"].shape, blocks["state"].flags.c_contiguous, float(blocks["state"][0, 1])
    ((1, 16), True, 1.0)
    >>> float(blocks["attitude_command"][0, 0]), float(sig["rotational"]["sigma"][0, 0])
    (32.0, 88.0)
    """

    def view(name: str) -> FloatArray:
        sl = RECORD_SLICES[name]
        width = sl.stop - sl.start
        return buf[sl.start * samples : sl.start * samples + n * width].reshape(n, width)

    blocks = {name: view(name) for name, _ in RECORD_COLUMNS if "." not in name}
    signals = {loop: {s: view(f"{loop}.{s}") for s in LOOP_SIGNALS} for loop in loops}
    return blocks, signals


# ---------------------------------------------------------------- state and input
#: First index of each part of the vehicle state x (16,): position zeta (m), velocity
#: (m/s), Euler angles eta (rad), body rates Omega (rad/s), rotor speeds O (rad/s).
X_POSITION, X_VELOCITY, X_ANGLES, X_RATES, X_ROTORS = 0, 3, 6, 9, 12
#: First index of each part of the plant input w (13,): the rotor speeds the actuators
#: deliver (rad/s), then the disturbance inputs (:mod:`rpfc.sim.disturbances`).
W_ROTORS, W_DISTURBANCE = 0, 4


# ---------------------------------------------------------------- a flight's work row
#: One loop's block of a flight's work row: the loop's state (x_t or x_r, 6), then the
#: arrays its law and limits carry from sample to sample (3 values each): sigma, S x(k-1),
#: q(k-1), the Kahan compensation, the "conditional" hold flags, the input applied at the
#: last step, the input applied downstream (cascade limits), u, u0 and u1.
LOOP_BLOCK: tuple[tuple[str, int], ...] = (
    ("x", 6),
    *((name, 3) for name in ("sigma", "Sx_prev", "q", "comp", "hold", "u_prev", "applied")),
    *((name, 3) for name in ("u", "u0", "u1")),
)
#: One flight's work memory, one row of a block's ``work`` array (every address of a
#: flight's sample is one base pointer plus a constant): the state with the cos and sin
#: of its Euler angles (the plant computes them with the state), the state the
#: controllers measure, each loop's block
#: (:data:`LOOP_BLOCK`), the signals of the sample (eta_c, zeta_c, O_c, the disturbance
#: inputs, F_z), cos of the tilt with its least value over the flight, and the first
#: flight of the block with the same command (its index; the command is computed once
#: per sample for the flights that share it). The integrator's
#: stages and the plant input are not in it: the plant runs across the flights
#: (:class:`rpfc.sim.packing.Lanes`), its input written there.
WORK_ROW: tuple[tuple[str, int], ...] = (
    ("x", STATE_SIZE),
    ("trig", 6),  # cos, sin of x's Euler angles (rpfc.quadrotor.dynamics.attitude_trig_lanes)
    ("x_measured", STATE_SIZE),
    *((loop, sum(w for _, w in LOOP_BLOCK)) for loop in ("translational", "rotational")),
    ("eta_c", 3),
    ("zeta_c", 3),
    ("omega_c", 4),
    ("d", INPUT_SIZE - W_DISTURBANCE),  # w[4:13] of the sample
    ("Fz", 1),
    ("ctilt", 1),
    ("min_ctilt", 1),
    ("command_from", 1),  # the flight of the block whose command this one shares
)


def _starts(columns: tuple[tuple[str, int], ...]) -> dict[str, int]:
    return {name: sl.start for name, sl in _slices(columns).items()}


LOOP_START: dict[str, int] = _starts(LOOP_BLOCK)
WORK_START: dict[str, int] = _starts(WORK_ROW)
#: Width of a flight's row, rounded up to 8 doubles (rows start on cache lines).
WORK_WIDTH: int = -(-sum(w for _, w in WORK_ROW) // 8) * 8

# ---------------------------------------------------------------- plant-side options
#: The plant-side settings both engines use, one float each: rotor speed limits (rad/s),
#: actuator delay (samples), tilt limit (rad) and the samples it may last, position
#: bound (m), attitude-singularity limit (rad); the cascade's tilt limit (rad, inf: off)
#: least thrust and thrust cap (N; inf: none), see :mod:`rpfc.quadrotor.limits`.
OPTION_NAMES = (
    "omega_min",
    "omega_max",
    "delay_steps",
    "tilt",
    "tilt_steps",
    "position",
    "attitude_singular",
    "max_tilt",
    "min_thrust",
    "max_thrust",
)
OPT_OMEGA_MIN: int = OPTION_NAMES.index("omega_min")
OPT_OMEGA_MAX: int = OPTION_NAMES.index("omega_max")
OPT_DELAY_STEPS: int = OPTION_NAMES.index("delay_steps")
OPT_TILT: int = OPTION_NAMES.index("tilt")
OPT_TILT_STEPS: int = OPTION_NAMES.index("tilt_steps")
OPT_POSITION: int = OPTION_NAMES.index("position")
OPT_ATTITUDE_SINGULAR: int = OPTION_NAMES.index("attitude_singular")
OPT_MAX_TILT: int = OPTION_NAMES.index("max_tilt")
OPT_MIN_THRUST: int = OPTION_NAMES.index("min_thrust")
OPT_MAX_THRUST: int = OPTION_NAMES.index("max_thrust")
#: The limit options in the order of :meth:`rpfc.sim.conditions.LimitsSpec.vector`.
LIMIT_OPTIONS = ("tilt", "tilt_steps", "position", "attitude_singular")

# ---------------------------------------------------------------- per-flight metrics
#: Columns of the metrics row: ISE x..psi, MSV of each rotor ((rad/s)^2), the largest
#: tilt (deg) and the largest rotor speed (rad/s). Inside the kernels the MSV columns
#: hold the sum of O^2 and the tilt is in rad until :func:`finish_metrics`.
METRIC_NAMES: tuple[str, ...] = (
    *(f"ise_{k}" for k in ISE_KEYS),
    *(f"msv_{k}" for k in MSV_KEYS),
    "max_tilt_deg",
    "max_rotor_speed",
)
METRICS_WIDTH: int = len(METRIC_NAMES)
MET_ISE: int = METRIC_NAMES.index("ise_x")
MET_MSV: int = METRIC_NAMES.index("msv_omega1")
MET_MAX_TILT: int = METRIC_NAMES.index("max_tilt_deg")
MET_MAX_ROTOR_SPEED: int = METRIC_NAMES.index("max_rotor_speed")


def finish_metrics(metrics: FloatArray, samples: NDArray[np.float64]) -> None:
    """Turn kernel metric rows (R, METRICS_WIDTH) into the named values in place: MSV =
    sum of O^2 / samples, the tilt in degrees."""
    msv = slice(MET_MSV, MET_MSV + len(MSV_KEYS))
    metrics[:, msv] /= samples[:, None]
    metrics[:, MET_MAX_TILT] = np.degrees(metrics[:, MET_MAX_TILT])


# ---------------------------------------------------------------- the flight's CSV columns
#: Unit and meaning of every column of a flight's CSV (:meth:`FlightResult.columns
#: <rpfc.sim.result.FlightResult.columns>`, in that order): ``(name, unit, description)``.
#: Angles are in rad here (the figures show degrees); the frame is NED (z down). The
#: per-loop signals of an RPFC flight follow, see :func:`flight_column_units`.
FLIGHT_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("t", "s", "sample time"),
    ("x", "m", "position zeta_x, inertial NED frame"),
    ("y", "m", "position zeta_y, inertial NED frame"),
    ("z", "m", "position zeta_z, inertial NED frame (down; -z is altitude)"),
    ("vx", "m/s", "velocity, inertial NED frame"),
    ("vy", "m/s", "velocity, inertial NED frame"),
    ("vz", "m/s", "velocity, inertial NED frame (down)"),
    ("phi", "rad", "roll angle Phi"),
    ("theta", "rad", "pitch angle Theta"),
    ("psi", "rad", "yaw angle Psi"),
    ("p", "rad/s", "body roll rate"),
    ("q", "rad/s", "body pitch rate"),
    ("r", "rad/s", "body yaw rate"),
    ("x_c", "m", "position command zeta_c, x"),
    ("y_c", "m", "position command zeta_c, y"),
    ("z_c", "m", "position command zeta_c, z (NED, down)"),
    ("phi_c", "rad", "attitude command Phi_c"),
    ("theta_c", "rad", "attitude command Theta_c"),
    ("psi_c", "rad", "attitude command Psi_c"),
    *((f"omega{i}", "rad/s", f"rotor {i} speed Omega_{i}") for i in range(1, 5)),
    *((f"omega{i}_c", "rad/s", f"rotor {i} speed command Omega_c{i}") for i in range(1, 5)),
    *((f"f_u_{a}", "N", f"force f_u of the translational loop, {a}") for a in "xyz"),
    *((f"M_c_{a}", "N m", f"moment M_c of the rotational loop, {a}") for a in "xyz"),
)

#: Units of the per-loop RPFC signals (u0, u1 in the loop's input unit; sigma = S x in the
#: unit of the loop's first state, since S = [I, s I] weighs the rates by a time).
LOOP_SIGNAL_UNITS: dict[str, dict[str, str]] = {
    "translational": {"u0": "N", "u1": "N", "sigma": "m"},
    "rotational": {"u0": "N m", "u1": "N m", "sigma": "rad"},
}
_LOOP_SIGNAL_MEANING = {
    "u0": "PFC part u0 of the input",
    "u1": "sliding-mode part u1 of the input",
    "sigma": "sliding variable sigma = S x - z",
}


def flight_column_units(name: str) -> tuple[str, str]:
    """``(unit, description)`` of a flight CSV column, the loop signals included.

    Examples
    --------
    >>> flight_column_units("phi")
    ('rad', 'roll angle Phi')
    >>> flight_column_units("rotational_sigma_2")
    ('rad', 'rotational loop: sliding variable sigma = S x - z, component 2')
    >>> flight_column_units("nope")
    Traceback (most recent call last):
    ...
    KeyError: "no unit declared for the flight column 'nope'"
    """
    for column, unit, description in FLIGHT_COLUMNS:
        if column == name:
            return unit, description
    for loop, units in LOOP_SIGNAL_UNITS.items():
        for signal, unit in units.items():
            prefix = f"{loop}_{signal}_"
            if name.startswith(prefix) and name[len(prefix) :].isdigit():
                meaning = _LOOP_SIGNAL_MEANING[signal]
                return unit, f"{loop} loop: {meaning}, component {name[len(prefix) :]}"
    raise KeyError(f"no unit declared for the flight column {name!r}")
