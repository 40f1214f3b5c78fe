"""Reading saved results back for ``rpfc view``: every flight archive, manifest and table
is checked against the shapes rpfc writes before it is used, and a malformed, truncated or
hand-edited file is refused with a typed error naming it (exit 2), never a traceback.

An archive's inflated size is checked against the memory budget before anything is
decompressed (a small ``.npz`` can inflate to gigabytes).
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.errors import RpfcError, ScenarioError
from rpfc.inputs import open_input, read_input

__all__ = ["ArchiveError", "load_flight_archive", "read_json_object", "read_result_rows"]

#: The arrays of a flight archive and their columns (None: one column, a 1-D array).
FLIGHT_ARRAYS: dict[str, int | None] = {
    "t": None,
    "position_command": 3,
    "attitude_command": 3,
    "rotor_command": 4,
    "force": 3,
    "moment": 3,
}
#: The state array has at least the 12 rigid-body states (more: rotor speeds, ...).
MIN_STATE_COLUMNS = 12
#: The metadata keys of a flight archive and their types.
META_KEYS: dict[str, tuple[type, ...]] = {
    "scenario": (dict,),
    "status": (str,),
    "status_step": (int, type(None)),
    "message": (str,),
    "clipped_steps": (int,),
    "engine": (str,),
    "elapsed": (int, float),
}


class ArchiveError(ScenarioError):
    """A saved result that is not what rpfc writes (malformed, truncated, edited)."""


def _bad(path: Path, why: str) -> ArchiveError:
    return ArchiveError(f"{path} is not a result rpfc can read: {why}")


def _headers(zf: zipfile.ZipFile, path: Path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Shape and dtype of each ``.npy`` member, from its header alone."""
    out = {}
    for info in zf.infolist():
        if not info.filename.endswith(".npy"):
            raise _bad(path, f"unexpected member {info.filename!r}")
        with zf.open(info) as fh:
            try:
                fmt = np.lib.format
                major, _ = fmt.read_magic(fh)
                read = fmt.read_array_header_1_0 if major == 1 else fmt.read_array_header_2_0
                shape, _, dtype = read(fh)
            except (ValueError, OSError, EOFError, zipfile.BadZipFile, SyntaxError) as exc:
                why = f"member {info.filename!r} has no valid array header ({exc})"
                raise _bad(path, why) from None
        out[info.filename.removesuffix(".npy")] = (tuple(shape), dtype)
    return out


def _check_shapes(heads: dict[str, tuple[tuple[int, ...], np.dtype]], path: Path) -> None:
    for name in (*FLIGHT_ARRAYS, "state", "meta"):
        if name not in heads:
            raise _bad(path, f"the array {name!r} is missing")
    n = heads["t"][0][0] if len(heads["t"][0]) == 1 else -1
    if n < 1:
        raise _bad(path, f"'t' must be a 1-D array of samples, has shape {heads['t'][0]}")
    for name, (shape, dtype) in heads.items():
        if name == "meta":
            if shape != () or dtype.kind != "U":
                raise _bad(path, "'meta' must be one JSON text")
            continue
        if dtype.kind != "f":
            raise _bad(path, f"{name!r} must hold floats, holds {dtype}")
        cols = FLIGHT_ARRAYS.get(name, 0)
        if name == "state":
            ok = len(shape) == 2 and shape[0] == n and shape[1] >= MIN_STATE_COLUMNS
        elif name.startswith("loop__"):
            ok = name.count("__") == 2 and len(shape) >= 1 and shape[0] == n
        elif name in FLIGHT_ARRAYS:
            ok = shape == ((n,) if cols is None else (n, cols))
        else:
            raise _bad(path, f"unexpected array {name!r}")
        if not ok:
            raise _bad(path, f"{name!r} has shape {shape} for {n} samples")


def _meta(text: str, path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise _bad(path, f"its metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise _bad(path, "its metadata is not a JSON object")
    for key, types in META_KEYS.items():
        if key not in meta:
            raise _bad(path, f"its metadata has no {key!r}")
        if not isinstance(meta[key], types) or isinstance(meta[key], bool):
            raise _bad(path, f"metadata {key!r} has the wrong type ({type(meta[key]).__name__})")
    from rpfc.sim.result import FlightStatus

    allowed = [s.value for s in FlightStatus]
    if meta["status"] not in allowed:
        raise _bad(path, f"metadata 'status' is {meta['status']!r}, not one of {allowed}")
    sat = meta.get("rotor_saturation", [0.0] * 4)
    if not (
        isinstance(sat, list)
        and len(sat) == 4
        and all(isinstance(v, (int, float)) and math.isfinite(v) for v in sat)
    ):
        raise _bad(path, "metadata 'rotor_saturation' must be 4 finite numbers")
    notes = meta.get("notes", [])
    if not (isinstance(notes, list) and all(isinstance(v, str) for v in notes)):
        raise _bad(path, "metadata 'notes' must be a list of strings")
    return meta


def load_flight_archive(path: str | Path) -> Any:
    """The :class:`~rpfc.sim.result.FlightResult` saved in ``path``, after checking it.

    Raises
    ------
    ArchiveError
        The file is not a zip of the arrays rpfc writes (missing or extra arrays, wrong
        shapes or types, bad metadata), naming the file and what is wrong.
    ResourceBudgetError
        Its arrays inflate to more than the memory budget (checked before decompressing).
    """
    from rpfc.budget import require
    from rpfc.sim.result import FlightResult

    src = Path(path)
    try:
        with open_input(src, ArchiveError, "flight archive") as fh:
            try:
                zf = zipfile.ZipFile(fh)
            except (zipfile.BadZipFile, EOFError, ValueError) as exc:
                raise _bad(src, f"not a .npz archive ({exc})") from None
            with zf:
                inflated = sum(i.file_size for i in zf.infolist())
                require(f"the flight archive {src}", inflated, 1, "bytes inflated")
                heads = _headers(zf, src)
                _check_shapes(heads, src)
                try:
                    data: dict[str, Any] = {}
                    for info in zf.infolist():
                        with zf.open(info) as member:
                            array = np.lib.format.read_array(member, allow_pickle=False)
                        data[info.filename.removesuffix(".npy")] = array
                except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
                    raise _bad(src, f"truncated or corrupt ({exc})") from None
    except FileNotFoundError:
        raise ScenarioError(f"{src} does not exist") from None
    meta = _meta(str(data.pop("meta")), src)
    sat = [float(v) for v in meta.get("rotor_saturation", [0.0] * 4)]
    loops: dict[str, dict[str, Any]] = {}
    for key in [k for k in data if k.startswith("loop__")]:
        _, loop, name = key.split("__")
        loops.setdefault(loop, {})[name] = data.pop(key)
    from rpfc.sim.scenario import load_scenario

    try:
        scenario = load_scenario(meta["scenario"])
    except RpfcError as exc:
        raise _bad(src, f"its scenario is not valid ({exc})") from None
    return FlightResult(
        scenario=scenario,
        loops=loops,
        status=FlightStatus_of(meta["status"]),
        status_step=meta["status_step"],
        message=meta["message"],
        clipped_steps=meta["clipped_steps"],
        engine=meta["engine"],
        elapsed=float(meta["elapsed"]),
        rotor_saturation=(sat[0], sat[1], sat[2], sat[3]),
        notes=list(meta.get("notes", [])),
        **data,
    )


def FlightStatus_of(value: str) -> Any:
    from rpfc.sim.result import FlightStatus

    return FlightStatus(value)


def read_json_object(path: str | Path, what: str, required: dict[str, tuple[type, ...]]) -> Any:
    """A JSON object file with the ``required`` keys of the given types, else
    :class:`ArchiveError` naming the file (capped and regular-only, like every input)."""
    src = Path(path)
    try:
        raw = read_input(src, ArchiveError, what)
        data = json.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise _bad(src, "it does not exist") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _bad(src, f"not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise _bad(src, f"not a JSON object ({what})")
    for key, types in required.items():
        if key not in data or not isinstance(data[key], types) or isinstance(data[key], bool):
            raise _bad(src, f"{what} needs {key!r} of type {types[0].__name__}")
    return data


#: The columns every campaign results table has, and their Arrow type names.
RESULT_COLUMNS = {"controller": "string", "status": "string", "run": "int64"}


def read_result_rows(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a campaign's ``results.parquet`` after checking its columns; the file
    size (and the rows it would inflate to) against the memory budget first."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from rpfc.budget import require

    src = Path(path)
    try:
        with open_input(src, ArchiveError, "campaign results") as fh:
            try:
                pf = pq.ParquetFile(fh)
                meta = pf.metadata
                require(f"the results table {src}", meta.num_rows, 4096, "rows")
                table = pf.read()
            except (pa.ArrowException, OSError, ValueError) as exc:
                raise _bad(src, f"not a readable Parquet table ({exc})") from None
    except FileNotFoundError:
        raise _bad(src, "it does not exist") from None
    for name, kind in RESULT_COLUMNS.items():
        field = table.schema.field(name) if name in table.schema.names else None
        if field is None or str(field.type) != kind:
            raise _bad(src, f"the column {name!r} ({kind}) is missing or of another type")
    return table.to_pylist()
