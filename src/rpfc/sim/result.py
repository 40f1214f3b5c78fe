"""Flight results: time series, metrics, status, and the scenario that produced them.

How a flight ended (:class:`~rpfc.sim.status.FlightStatus`, :func:`~rpfc.sim.status.judge`)
is declared in :mod:`rpfc.sim.status`; the names are re-exported here.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.errors import SimulationError
from rpfc.io import atomic_path, atomic_write_text, json_safe
from rpfc.sim.layout import LOOP_SIGNALS
from rpfc.sim.metrics import FlightMetrics
from rpfc.sim.scenario import Scenario, load_scenario
from rpfc.sim.status import STATUS_CODES, FlightStatus, judge, status_message

__all__ = [
    "LOOP_SIGNALS",
    "STATUS_CODES",
    "FlightResult",
    "FlightStatus",
    "judge",
    "status_message",
]

FloatArray = NDArray[np.float64]


@dataclass(eq=False)
class FlightResult:
    """One flight: time series (rows are samples k), metrics and status.

    Attributes
    ----------
    scenario : Scenario
    t : ndarray, shape (K,)
        Sample times, s.
    state : ndarray, shape (K, 16)
        Vehicle state (see :mod:`rpfc.quadrotor.dynamics`).
    position_command : ndarray, shape (K, 3)
        zeta_c, m.
    attitude_command : ndarray, shape (K, 3)
        eta_c, rad.
    rotor_command : ndarray, shape (K, 4)
        O_c, rad/s.
    force : ndarray, shape (K, 3)
        f_u of the translational loop, N.
    moment : ndarray, shape (K, 3)
        M_c of the rotational loop, N m.
    loops : dict
        For RPFC: ``{"translational": {"u0":..,"u1":..,"sigma":..}, "rotational": {...}}``.
    status : FlightStatus
        A flight the engine flew whole (``ok``) is judged against the scenario's
        ``[criteria]`` when the result is made (:func:`judge`): ``ok`` means flown
        whole *and* within them.
    status_step : int or None
        Sample index where the flight stopped (None if it was flown whole).
    message : str
        One-line reason.
    clipped_steps : int
        Samples where the mixer clipped a negative squared rotor speed (with the
        cascade limits of docs/guide/saturation.md: where it gave up part of the moment).
    engine : str
        Which simulator produced it.
    elapsed : float
        Wall time of the flight loop, s (without compiling the kernels: :attr:`compile_s`).
    notes : list of str
        Remarks, e.g. why the compiled engine was not used.
    rotor_saturation : tuple of 4 float
        Share of samples in which the *plant* clipped each rotor's command to
        ``[omega_min, omega_max]``: a command the controller sent beyond the actuator
        limits. With ``[limits] max_tilt`` the priority mixer keeps every command
        inside the limits, so this stays 0 even where the rotors run at a limit; how
        often the limits acted is :attr:`limit_activity`.
    step_time : dict
        Per-loop controller compute time of each step, s (Python engine only, when
        ``simulate(..., time_steps=True)``).
    metrics : FlightMetrics, optional
        ISE, MSV and largest tilt (:attr:`ise`, :attr:`msv`, :attr:`max_tilt_deg`);
        computed from the record when not given. The compiled engine gives its
        kernel's, accumulated sample by sample: the same values bit for bit.
    compile_s : float
        Time numba spent compiling the engine's kernels within this flight's call, s (0
        when they were compiled already; not part of :attr:`elapsed`). The first call of
        a process also loads the cached kernels from disk, which stays in :attr:`elapsed`
        (a few hundred ms).

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.5))
    >>> r = rpfc.simulate(s)
    >>> r.ok, r.status_time, r.t.shape, r.state.shape, r.rotor_speed.shape
    (True, None, (51,), (51, 16), (51, 4))
    >>> list(r.ise), sorted(r.loops["translational"])
    (['x', 'y', 'z', 'phi', 'theta', 'psi'], ['sigma', 'u0', 'u1'])
    >>> d = r.to_dict()
    >>> d["controller"], d["condition"], d["status"], d["samples"]
    ('rpfc', 2, 'ok', 51)
    """

    scenario: Scenario
    t: FloatArray
    state: FloatArray
    position_command: FloatArray
    attitude_command: FloatArray
    rotor_command: FloatArray
    force: FloatArray
    moment: FloatArray
    loops: dict[str, dict[str, FloatArray]] = field(default_factory=dict)
    status: FlightStatus = FlightStatus.OK
    status_step: int | None = None
    message: str = ""
    clipped_steps: int = 0
    engine: str = "python"
    elapsed: float = 0.0
    notes: list[str] = field(default_factory=list)
    rotor_saturation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    step_time: dict[str, FloatArray] = field(default_factory=dict)
    metrics: FlightMetrics | None = field(default=None, repr=False)
    compile_s: float = 0.0

    def __post_init__(self) -> None:
        self.status = FlightStatus(self.status)
        if self.status is FlightStatus.OK and self.t.size:
            self.status, self.message = judge(
                self.scenario,
                ise=self._metrics.ise,
                max_tilt_deg=self._metrics.max_tilt_deg,
                saturation=self.rotor_saturation,
                clipped_steps=self.clipped_steps,
                samples=int(self.t.size),
            )

    # ------------------------------------------------------------------ views
    @property
    def position(self) -> FloatArray:
        """zeta, m."""
        return self.state[:, 0:3]

    @property
    def attitude(self) -> FloatArray:
        """eta = (Phi, Theta, Psi), rad."""
        return self.state[:, 6:9]

    @property
    def rotor_speed(self) -> FloatArray:
        """Actual rotor speeds O_1..O_4, rad/s."""
        return self.state[:, 12:16]

    @property
    def rotor_saturated(self) -> bool:
        """True if the plant clipped any rotor command (a command beyond
        ``[omega_min, omega_max]``, see :attr:`rotor_saturation`); not whether the
        rotors ran at a limit (:attr:`limit_activity`)."""
        return any(v > 0 for v in self.rotor_saturation)

    @property
    def limit_activity(self) -> dict[str, Any]:
        """How often the limits acted, as shares of the recorded samples (0..1).

        Derived from the record (see :mod:`rpfc.sim.activity`): ``rotor_at_omega_max``
        and ``rotor_at_omega_min`` (per rotor: the command at the limit),
        ``rotor_at_limit`` (any rotor at either limit), ``mixer_gave_up``
        (``clipped_steps`` / samples), ``tilt_limited`` and ``thrust_limited`` (the
        cascade's tilt limit / thrust bounds changed the force f_u). A limit the
        scenario does not set is ``None``.
        """
        from rpfc.sim.activity import limit_activity

        return limit_activity(self)

    @property
    def status_time(self) -> float | None:
        """Time (s) at which the flight stopped, or None if it was flown whole."""
        if self.status_step is None:
            return None
        return float(self.status_step * self.scenario.simulation.dt)

    @property
    def ok(self) -> bool:
        """True when the whole flight was flown within the scenario's ``[criteria]``."""
        return self.status is FlightStatus.OK

    @property
    def flown(self) -> bool:
        """True when the whole flight was flown (``ok`` or a criteria status)."""
        return self.status.flown

    @property
    def max_tilt_deg(self) -> float:
        """Largest tilt arccos(cos Phi cos Theta) over the recorded samples, deg (the
        ``max_tilt_deg`` metric of the kernels)."""
        return self._metrics.max_tilt_deg

    @property
    def ise(self) -> dict[str, float]:
        """ISE per output (x, y, z, phi, theta, psi) over the recorded samples."""
        return dict(self._metrics.ise)

    @property
    def msv(self) -> dict[str, float]:
        """MSV per rotor (omega1..omega4) over the recorded samples, (rad/s)^2."""
        return dict(self._metrics.msv)

    @property
    def _metrics(self) -> FlightMetrics:
        if self.metrics is None:  # not given: from the record
            self.metrics = FlightMetrics.of_record(
                self.position_command, self.attitude_command, self.state
            )
        return self.metrics

    # ------------------------------------------------------------------ exports
    def to_dict(self) -> dict[str, Any]:
        """The JSON run record: controller, condition, status, ise, msv (+ details);
        a non-finite metric (a diverged flight) is ``None`` (JSON ``null``, never NaN).

        Returns
        -------
        dict
            JSON-ready values (``rpfc simulate --json`` writes a list of them).
        """
        return json_safe(
            {
                "name": self.scenario.name,
                "controller": self.scenario.controller.kind,
                "condition": self.scenario.condition,
                "status": self.status.value,
                "status_step": self.status_step,
                "status_time": self.status_time,
                "message": self.message,
                "ise": self.ise,
                "msv": self.msv,
                "clipped_steps": self.clipped_steps,
                "rotor_saturated": self.rotor_saturated,
                "rotor_saturation": list(self.rotor_saturation),
                "limit_activity": self.limit_activity,
                "engine": self.engine,
                "samples": int(self.t.size),
            }
        )

    def columns(self) -> dict[str, FloatArray]:
        """All time series as named columns (the CSV layout).

        Returns
        -------
        dict
            Column name (:data:`rpfc.sim.layout.FLIGHT_COLUMNS`) -> array, shape (K,).
        """
        cols: dict[str, FloatArray] = {"t": self.t}
        names = {
            "position": ("x", "y", "z"),
            "velocity": ("vx", "vy", "vz"),
            "attitude": ("phi", "theta", "psi"),
            "rate": ("p", "q", "r"),
        }
        for i, n in enumerate(names["position"]):
            cols[n] = self.state[:, i]
        for i, n in enumerate(names["velocity"]):
            cols[n] = self.state[:, 3 + i]
        for i, n in enumerate(names["attitude"]):
            cols[n] = self.state[:, 6 + i]
        for i, n in enumerate(names["rate"]):
            cols[n] = self.state[:, 9 + i]
        for i, n in enumerate(("x_c", "y_c", "z_c")):
            cols[n] = self.position_command[:, i]
        for i, n in enumerate(("phi_c", "theta_c", "psi_c")):
            cols[n] = self.attitude_command[:, i]
        for i in range(4):
            cols[f"omega{i + 1}"] = self.rotor_speed[:, i]
        for i in range(4):
            cols[f"omega{i + 1}_c"] = self.rotor_command[:, i]
        for i, a in enumerate("xyz"):
            cols[f"f_u_{a}"] = self.force[:, i]
        for i, a in enumerate("xyz"):
            cols[f"M_c_{a}"] = self.moment[:, i]
        for loop, sig in self.loops.items():
            for name, arr in sig.items():
                for i in range(arr.shape[1]):
                    cols[f"{loop}_{name}_{i + 1}"] = arr[:, i]
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write the time series as CSV (atomically), and beside it the column units.

        The CSV has one header row of plain column names (``t, x, y, ...``, see
        :data:`rpfc.sim.layout.FLIGHT_COLUMNS`); the sidecar (a Frictionless-style table
        schema) gives each column's unit and meaning, e.g.
        ``{"fields": [{"name": "t", "type": "number", "unit": "s", ...}, ...]}``.
        Angles are in rad, positions in the NED frame (z down). A path ending in
        ``.gz`` is written gzip-compressed (the same text; pandas and polars read it
        directly).

        Parameters
        ----------
        path : str or Path
            The CSV file to write (``.csv`` or ``.csv.gz``).

        Returns
        -------
        pathlib.Path
            The CSV file. The sidecar is named after it without a ``.gz`` and its last
            suffix, plus ``.units.json``: ``flight.units.json`` for ``flight.csv`` and
            ``flight.csv.gz``, ``f.units.json`` for ``f``.
        """
        from rpfc.sim.layout import flight_column_units

        cols = self.columns()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols.keys())
        # Python floats: the csv module writes str(float), the shortest repr, in C
        w.writerows(np.column_stack(list(cols.values())).tolist())
        fields = []
        for name in cols:
            unit, description = flight_column_units(name)
            fields.append(
                {"name": name, "type": "number", "unit": unit, "description": description}
            )
        target = Path(path)
        if target.suffix == ".gz":
            import gzip

            # the same flight gives the same bytes: mtime 0, and the header names the CSV
            # (not the temporary file); level 6 (gzip's own default): the size of level 9
            # to 0.2 %, in 60 % of its time
            with (
                atomic_path(target) as tmp,
                open(tmp, "wb") as fh,
                gzip.GzipFile(target.name, "wb", 6, fh, mtime=0) as gz,
            ):
                gz.write(buf.getvalue().encode("utf-8"))
            stem = Path(target.stem).stem
        else:
            target = atomic_write_text(target, buf.getvalue())
            stem = target.stem
        sidecar = {"path": target.name, "scenario": self.scenario.name, "fields": fields}
        atomic_write_text(
            target.with_name(stem + ".units.json"), json.dumps(sidecar, indent=2) + "\n"
        )
        return target

    def save(self, path: str | Path) -> Path:
        """Save to a NumPy ``.npz`` archive with the scenario and metadata as JSON.

        Parameters
        ----------
        path : str or Path
            The archive to write (atomically).

        Returns
        -------
        pathlib.Path
            The archive written.
        """
        arrays = {
            "t": self.t,
            "state": self.state,
            "position_command": self.position_command,
            "attitude_command": self.attitude_command,
            "rotor_command": self.rotor_command,
            "force": self.force,
            "moment": self.moment,
        }
        for loop, sig in self.loops.items():
            for name, arr in sig.items():
                arrays[f"loop__{loop}__{name}"] = arr
        meta = {
            "scenario": self.scenario.to_dict(),
            "status": self.status.value,
            "status_step": self.status_step,
            "message": self.message,
            "clipped_steps": self.clipped_steps,
            "engine": self.engine,
            "elapsed": self.elapsed,
            "compile_s": self.compile_s,
            "rotor_saturation": list(self.rotor_saturation),
            "notes": self.notes,
        }
        arrays["meta"] = np.array(json.dumps(meta))
        target = Path(path)
        if target.suffix != ".npz":
            target = target.with_suffix(".npz")
        with atomic_path(target) as tmp, open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
        return target

    @classmethod
    def load(cls, path: str | Path) -> FlightResult:
        """Load a result written by :meth:`save`.

        Parameters
        ----------
        path : str or Path
            The ``.npz`` archive.

        Returns
        -------
        FlightResult
            The result, its scenario validated again.

        Raises
        ------
        SimulationError
            The file cannot be read.
        """
        try:
            with np.load(Path(path), allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:
            raise SimulationError(f"cannot read flight result {path}: {exc}") from exc
        meta = json.loads(str(data.pop("meta")))
        loops: dict[str, dict[str, FloatArray]] = {}
        for key in [k for k in data if k.startswith("loop__")]:
            _, loop, name = key.split("__")
            loops.setdefault(loop, {})[name] = data.pop(key)
        return cls(
            scenario=load_scenario(meta["scenario"]),
            loops=loops,
            status=FlightStatus(meta["status"]),
            status_step=meta["status_step"],
            message=meta["message"],
            clipped_steps=meta["clipped_steps"],
            engine=meta["engine"],
            elapsed=meta["elapsed"],
            compile_s=meta.get("compile_s", 0.0),
            rotor_saturation=tuple(meta.get("rotor_saturation", (0.0,) * 4)),
            notes=meta.get("notes", []),
            **data,
        )

    def summary(self) -> str:
        """Two lines: status and metrics (and what the limits did).

        Returns
        -------
        str
            The text ``rpfc simulate`` prints.
        """
        ise = ", ".join(f"{k} {v:.3f}" for k, v in self.ise.items())
        msv = ", ".join(f"{k} {v:,.0f}" for k, v in self.msv.items())
        head = f"{self.scenario.name}: {self.status.value}"
        if not self.flown:
            head += f" at step {self.status_step} (t = {self.status_time:.2f} s): {self.message}"
        elif not self.ok:
            head += f" (flown whole, outside the criteria): {self.message}"
        if self.rotor_saturated:
            share = ", ".join(f"{100 * v:.1f} %" for v in self.rotor_saturation)
            head += f"\n  plant clipped the rotor commands: share of time per rotor {share}"
        from rpfc.sim.activity import activity_lines

        for line in activity_lines(self.limit_activity):
            head += f"\n  {line}"
        return f"{head}\n  ISE {ise}\n  MSV {msv}"
