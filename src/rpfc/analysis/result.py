"""The record of a linear simulation: named columns, step metrics, exports and a figure."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.analysis.metrics import (
    DisturbanceMetrics,
    StepMetrics,
    disturbance_metrics,
    step_metrics,
)
from rpfc.errors import DesignError
from rpfc.io import atomic_write_text

__all__ = ["LinearResult"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LinearResult:
    """Result of :func:`~rpfc.analysis.simulate_linear`.

    Attributes
    ----------
    kind : str
        "pfc" or "rpfc".
    dt : float
        Sampling time, s.
    m : int
        Number of inputs (= outputs).
    columns : dict of str to ndarray
        One entry per sample: ``t`` (s), ``yc[i]``, ``y[i]`` (output units), ``u[i]``
        (the input the controller applied, after ``input_bounds``), ``u_law[i]`` (the
        law's value before the bounds), ``disturbance[i]`` (input units), ``x[j]``;
        for RPFC also ``u0[i]``, ``u1[i]`` and ``sigma[i]`` (eqs. 23, 25).
    status : str
        "ok"; "diverged" when an output or a state left the divergence limit,
        "non_finite" when the state overflowed or the input's square would overflow the
        metrics (the record stops before either; :func:`simulate_linear`).
    message : str
        Why the run stopped ("" for ok).
    setpoint_output : ndarray or None
        Shape (samples, m): the output of the same run without the disturbances (None
        when the run has none): the setpoint response the step metrics are measured on.
    disturbance_active : ndarray of bool or None
        Per sample, True where a disturbance (input or output) is non-zero.
    metrics : tuple of StepMetrics
        Per channel (output i with input i): setpoint metrics, and costs over the run; see
        :mod:`rpfc.analysis.metrics`.
    disturbance : tuple of (DisturbanceMetrics or None)
        Per channel, the disturbance rejection (None without a disturbance).

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> from rpfc.analysis import simulate_linear
    >>> res = simulate_linear(PFC(DiscreteModel([[0.5]], [[1.0]], [[1.0]], 0.1), [1], 0.1), 1.0)
    >>> res.names[:4], res.metrics[0].overshoot
    (['t', 'yc[0]', 'y[0]', 'u[0]'], 0.0)
    """

    kind: str
    dt: float
    m: int
    columns: dict[str, FloatArray]
    status: str = "ok"
    message: str = ""
    setpoint_output: FloatArray | None = None
    disturbance_active: NDArray[np.bool_] | None = None
    metrics: tuple[StepMetrics, ...] = field(init=False)
    disturbance: tuple[DisturbanceMetrics | None, ...] = field(init=False)

    def __post_init__(self) -> None:
        c = self.columns
        ref = self.setpoint_output
        per = tuple(
            step_metrics(
                c["t"],
                c[f"y[{i}]"],
                c[f"yc[{i}]"],
                c[f"u[{i}]"],
                None if ref is None else ref[:, i],
            )
            for i in range(self.m)
        )
        object.__setattr__(self, "metrics", per)
        dist: tuple[DisturbanceMetrics | None, ...] = (None,) * self.m
        if ref is not None and self.disturbance_active is not None:
            dist = tuple(
                disturbance_metrics(c["t"], c[f"y[{i}]"], ref[:, i], self.disturbance_active)
                for i in range(self.m)
            )
        object.__setattr__(self, "disturbance", dist)

    @property
    def names(self) -> list[str]:
        """Column names, in order."""
        return list(self.columns)

    @property
    def t(self) -> FloatArray:
        """Sample times, s."""
        return self.columns["t"]

    def column(self, name: str) -> FloatArray:
        """One column by name.

        Parameters
        ----------
        name : str
            A column name (``"t"``, ``"y[0]"``, ``"u[1]"``, ...; :attr:`names`).

        Returns
        -------
        ndarray, shape (samples,)
            Its values, one per sample, in the column's units (see ``columns``).

        Raises
        ------
        DesignError
            No such column, naming the known ones.
        """
        try:
            return self.columns[name]
        except KeyError:
            raise DesignError(
                f"no column {name!r}; the columns are {', '.join(self.columns)}"
            ) from None

    def group(self, name: str) -> FloatArray:
        """All channels of a signal, side by side.

        Parameters
        ----------
        name : str
            A signal name without its channel index (``"y"``, ``"u"``, ``"x"``, ...).

        Returns
        -------
        ndarray, shape (samples, channels)
            Columns ``name[0]``, ``name[1]``, ... in order, in the signal's units.

        Raises
        ------
        DesignError
            No column of that signal, naming the known ones.
        """
        keys = [k for k in self.columns if k.startswith(f"{name}[")]
        if not keys:
            raise DesignError(f"no signal {name!r}; the columns are {', '.join(self.columns)}")
        return np.column_stack([self.columns[k] for k in keys])

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary.

        Returns
        -------
        dict
            ``kind``, ``dt`` (s), ``status``, ``message``, ``metrics`` and
            ``disturbance`` (one dict per channel, :meth:`StepMetrics.to_dict`; None
            without a disturbance) and ``columns`` (name to list of floats).
        """
        return {
            "kind": self.kind,
            "dt": self.dt,
            "status": self.status,
            "message": self.message,
            "metrics": [s.to_dict() for s in self.metrics],
            "disturbance": [None if d is None else d.to_dict() for d in self.disturbance],
            "columns": {k: v.tolist() for k, v in self.columns.items()},
        }

    def to_arrow(self) -> Any:
        """The columns as a :class:`pyarrow.Table`.

        Returns
        -------
        pyarrow.Table
            One float64 column per entry of ``columns``, one row per sample.
        """
        import pyarrow as pa

        return pa.table(self.columns)

    def to_pandas(self) -> Any:
        """The columns as a :class:`pandas.DataFrame` (needs pandas installed).

        Returns
        -------
        pandas.DataFrame
            One column per entry of ``columns``, one row per sample.
        """
        return self.to_arrow().to_pandas()

    def to_csv(self, path: str | Path) -> Path:
        """Write the columns as CSV (header row, one row per sample), atomically.

        Parameters
        ----------
        path : str or Path
            The file to write (replaced whole or left untouched).

        Returns
        -------
        Path
            The file written.
        """
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.names)
        w.writerows(np.column_stack(list(self.columns.values())).tolist())
        return atomic_write_text(path, buf.getvalue())

    def metrics_table(self) -> str:
        """The metrics as aligned text, one column per channel: the setpoint response
        (without the disturbances), the costs of the whole run and, with a disturbance,
        its rejection.

        Returns
        -------
        str
            One row per metric (units in brackets), one column per channel; ``-`` for a
            metric that does not apply.
        """
        setpoint = [
            ("rise time 10-90 %", "rise_time", "s"),
            ("settling time 2 %", "settling_time", "s"),
            ("overshoot", "overshoot", "%"),
            ("undershoot", "undershoot", "%"),
            ("peak |y - y0|", "peak", ""),
            ("peak time", "peak_time", "s"),
            ("final value", "final_value", ""),
        ]
        costs = [
            ("steady-state error", "steady_state_error", ""),
            ("ISE", "ise", ""),
            ("IAE", "iae", ""),
            ("control effort sum u^2 dt", "control_effort", ""),
            ("peak input max |u|", "peak_input", ""),
            ("total variation of u", "total_variation", ""),
        ]
        rejection = [
            ("peak deviation", "peak_deviation", ""),
            ("peak deviation time", "peak_time", "s"),
            ("recovery time 2 %", "recovery_time", "s"),
            ("offset", "offset", ""),
            ("IAE of the deviation", "iae", ""),
        ]
        head = f"  {'metric':<30}" + "".join(f"{f'channel {i}':>14}" for i in range(self.m))
        what = "setpoint response" + (
            " (run without the disturbance)" if self.setpoint_output is not None else ""
        )
        lines = [head, f"  {what}:"]

        def rows(spec: list[tuple[str, str, str]], objs: Any) -> None:
            for label, attr, unit in spec:
                vals = [None if o is None else getattr(o, attr) for o in objs]
                cells = "".join(f"{'-' if v is None else f'{v:.4g}':>14}" for v in vals)
                lines.append(f"    {label + (f' [{unit}]' if unit else ''):<28}{cells}")

        rows(setpoint, self.metrics)
        lines.append("  whole run:")
        rows(costs, self.metrics)
        if any(d is not None for d in self.disturbance):
            onset = next(d.onset for d in self.disturbance if d is not None)
            lines.append(f"  disturbance rejection (y - setpoint response, from {onset:g} s):")
            rows(rejection, self.disturbance)
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None, *, title: str | None = None) -> Any:
        """Outputs and commands, inputs (u0 and u1 for RPFC) and sigma over time.

        Parameters
        ----------
        path : str or Path or None, optional
            Also save the figure there, atomically (PNG, SVG or PDF by the suffix; no
            suffix: PNG); None: only return it.
        title : str or None, optional
            The figure's title (None: the controller kind and the run's status).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from rpfc.analysis.plots import plot_result

        return plot_result(self, path, title=title)
