"""Resource budgets: every size an input can ask for is checked here before any work.

One memory budget (bytes) bounds each allocation an input controls: the flight record
(samples x columns), the Markov parameters of the coincidence points, the actuator delay
line, the MPC problem, the Dryden turbulence noise and the campaign's run list. A request
over the budget raises :class:`~rpfc.errors.ResourceBudgetError` naming the key, the
requested size and the limit (``rpfc`` exit code 7, docs/failures.md).

The budget is :data:`DEFAULT_MEMORY_BUDGET` (2 GiB), or the environment variable
``RPFC_MEMORY_BUDGET`` (bytes, or with a suffix ``K``, ``M``, ``G``, ``T``: binary
multiples), or ``rpfc --memory-budget SIZE``, or :func:`set_memory_budget`.

Examples
--------
>>> require("simulation.duration", 10_001, 64 * 8, "samples", budget=2**30)
>>> parse_size("512M")
536870912
"""

from __future__ import annotations

import functools
import math
import os

from rpfc.errors import ResourceBudgetError, RpfcError

__all__ = [
    "BUDGET_ENV",
    "DEFAULT_MEMORY_BUDGET",
    "memory_budget",
    "parse_size",
    "require",
    "set_memory_budget",
]

#: Default memory budget, bytes (2 GiB).
DEFAULT_MEMORY_BUDGET = 2 * 1024**3
#: The environment variable that sets the memory budget (bytes or 512M, 4G, ...).
BUDGET_ENV = "RPFC_MEMORY_BUDGET"

_UNITS = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}
_override: int | None = None


def parse_size(text: str, where: str = BUDGET_ENV) -> int:
    """A size in bytes from ``"2147483648"``, ``"512M"``, ``"4G"`` (binary multiples).

    Raises
    ------
    RpfcError
        Naming ``where`` if the text is not a positive size (bad input, exit 2).

    Examples
    --------
    >>> parse_size("4G"), parse_size("1024")
    (4294967296, 1024)
    >>> parse_size("lots")
    Traceback (most recent call last):
    ...
    rpfc.errors.RpfcError: RPFC_MEMORY_BUDGET must be a positive size in bytes ...
    """
    s = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = s[-1:] if s[-1:] in _UNITS and s[-1:] else ""
    number = s[: len(s) - len(unit)]
    try:
        value = float(number) * _UNITS[unit]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 1):
        raise RpfcError(
            f"{where} must be a positive size in bytes (e.g. 2147483648, 512M, 4G), got {text!r}"
        )
    return int(value)


def set_memory_budget(size: int | None) -> None:
    """Set the memory budget (bytes) for this process; ``None`` goes back to the
    environment variable or the default."""
    global _override
    _override = size


def memory_budget() -> int:
    """The memory budget in bytes: :func:`set_memory_budget`, else ``RPFC_MEMORY_BUDGET``,
    else :data:`DEFAULT_MEMORY_BUDGET`."""
    if _override is not None:
        return _override
    env = os.environ.get(BUDGET_ENV, "")
    return _env_budget(env) if env else DEFAULT_MEMORY_BUDGET


@functools.lru_cache(maxsize=8)
def _env_budget(text: str) -> int:
    """:func:`parse_size` of the variable's text, remembered (a campaign asks per run)."""
    text = text.strip()
    return parse_size(text) if text else DEFAULT_MEMORY_BUDGET


def _human(size: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if size < 1024 or unit == "PiB":
            return f"{size:.3g} {unit}"
        size /= 1024
    return f"{size:.3g} PiB"  # pragma: no cover


def require(
    key: str, count: float, item_bytes: float, what: str, *, budget: int | None = None
) -> None:
    """Refuse ``count`` items of ``item_bytes`` bytes each if they exceed the budget.

    Parameters
    ----------
    key : str
        The dotted key (or option) that asks for the size, for the message.
    count : float
        Number of items (samples, runs, ...); may be a huge float or inf.
    item_bytes : float
        Bytes per item (an estimate of what the work allocates per item).
    what : str
        What the items are ("samples", "runs", ...).
    budget : int, optional
        The limit in bytes; default :func:`memory_budget`.

    Raises
    ------
    ResourceBudgetError
        ``KEY asks for N WHAT (SIZE), over the memory budget of LIMIT``.
    """
    limit = memory_budget() if budget is None else budget
    need = float(count) * float(item_bytes)
    if not math.isfinite(need) or need > limit:
        raise ResourceBudgetError(
            f"{key} asks for {float(count):.4g} {what} ({_human(need)}), over the memory "
            f"budget of {_human(limit)}; raise it with --memory-budget or {BUDGET_ENV} "
            "(docs/failures.md)"
        )


# ----------------------------------------------------------------------------- the checks
# Each estimate is the bytes the work allocates per item (float64 = 8 bytes), rounded up.

#: Bytes per flight sample: the record row (rpfc.sim.layout) and the command, disturbance,
#: wind and noise series around it (an upper estimate).
SAMPLE_BYTES = 8 * 160
#: Bytes per campaign run: its expanded run (parameters, seed, scenario overrides), its
#: result row in the chunks and the assembled table, and the summary's columns (an upper
#: estimate: ``rpfc campaign`` measured 24 KiB of peak resident memory per run above the
#: one-run baseline, at 2,000 and 4,000 runs; tests/unit/test_hostile_budgets.py).
RUN_BYTES = 32 * 1024


def check_flight(samples: float, key: str = "simulation.duration") -> None:
    """Refuse a flight of more samples than the budget holds."""
    require(key, samples, SAMPLE_BYTES, "samples")


def check_points(
    last_point: float, rows: int, cols: int, count: int, key: str, states: int = 0
) -> None:
    """Refuse coincidence points whose Markov parameters (eq. 20: ``A^q B``, ``states x
    cols``, twice while doubling, and one ``rows x cols`` block per sample up to the last
    point, with the basis weights) exceed the budget."""
    per_sample = 2 * states * cols + rows * cols * (count + 1) + count + 1
    require(key, last_point, 8 * per_sample, "samples of horizon")


def check_delay(steps: float, key: str = "actuators.delay") -> None:
    """Refuse an actuator delay line (4 rotor commands per step) over the budget."""
    require(key, steps, 8 * 4 * 4, "samples of delay")


def check_mpc(horizon: float, n: int, m: int, key: str = "horizon") -> None:
    """Refuse an MPC problem (states and inputs over the horizon, the sparse QP matrices
    and OSQP's factorisation, an upper estimate) over the budget."""
    require(key, horizon, 8 * 8 * (n + m) * (n + m + 2), "steps of horizon")


def check_turbulence(samples: float, key: str = "wind.turbulence") -> None:
    """Refuse Dryden turbulence (warm-up plus flight samples, 3 axes, noise, filter and
    output) over the budget."""
    require(key, samples, 8 * 3 * 4, "samples of turbulence")


def check_campaign(runs: float, key: str = "campaign size (grid x draws)") -> None:
    """Refuse a campaign of more runs than the budget holds (checked before expanding)."""
    require(key, runs, RUN_BYTES, "runs")


#: Bytes per tune trial: Optuna's in-memory trial (parameters, values, attributes) and its
#: rows in the study database (an upper estimate).
TRIAL_BYTES = 16 * 1024


def check_tune(trials: float, draws: float = 0, validate_draws: float = 0) -> None:
    """Refuse a tune whose trials, or whose flights per trial (one campaign batch of
    ``[flights] draws`` runs) or validation draws exceed the budget (checked before the
    study starts)."""
    require("trials", trials, TRIAL_BYTES, "trials")
    require("flights.draws", draws, RUN_BYTES, "flights per trial")
    require("flights.validate_draws", validate_draws, RUN_BYTES, "validation flights")


def check_linear(samples: float, n: int, m: int, key: str = "simulation.duration") -> None:
    """Refuse a linear-loop simulation (a design file's ``[simulation]``) whose record
    (states, inputs, command, disturbances, noise and outputs per sample) exceeds the
    budget."""
    require(key, samples, 8 * (4 * n + 16 * m + 8), "samples")
