"""Build an exported controller with the system C compiler and call it from Python.

Used by the tests (generated code against the Python step) and available to users who
want the same proof for their own exports.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.codegen.export import ExportResult
from rpfc.errors import DesignError

__all__ = [
    "STATUS",
    "STRICT_FLAGS",
    "CController",
    "CFlightController",
    "build_shared",
    "find_compiler",
]

#: The warning flags the generated code must compile cleanly with.
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")


def find_compiler() -> str | None:
    """Path of ``cc`` (or ``gcc``/``clang``), or None if there is no C compiler."""
    for cc in ("cc", "gcc", "clang"):
        path = shutil.which(cc)
        if path:
            return path
    return None


def build_shared(
    export: ExportResult, *, defines: tuple[str, ...] = (), opt: str = "-O2", suffix: str = ""
) -> Path:
    """Compile ``NAME.c`` into a shared library with :data:`STRICT_FLAGS`.

    Raises
    ------
    DesignError
        If no compiler exists or compilation fails (the compiler output is included).
    """
    cc = find_compiler()
    if cc is None:
        raise DesignError("no C compiler found (cc, gcc or clang)")
    src = export.out_dir / f"{export.name}.c"
    lib = export.out_dir / f"lib{export.name}{suffix}.so"
    cmd = [
        cc,
        *STRICT_FLAGS,
        opt,
        "-ffp-contract=off",
        "-fno-math-errno",
        "-fPIC",
        "-shared",
        *(f"-D{d}" for d in defines),
        "-o",
        str(lib),
        str(src),
        "-lm",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 or proc.stderr.strip():
        raise DesignError(f"compilation failed or warned:\n{' '.join(cmd)}\n{proc.stderr}")
    return lib


def _bind(
    lib_path: Path, name: str, state_type: Any, real: Any, runtime_gains: bool
) -> tuple[Any, Any, Any, Any, tuple[Any, ...]]:
    """Load the library and type ``NAME_reset`` and ``NAME_step`` (both return a
    status); return (lib, reset, step, real pointer, leading arguments: the
    ``NAME_default_params`` pointer with runtime gains, else none)."""
    lib = ctypes.CDLL(str(lib_path))
    ptr = ctypes.POINTER(real)
    reset = getattr(lib, f"{name}_reset")
    step = getattr(lib, f"{name}_step")
    lead: tuple[Any, ...] = ()
    head: list[Any] = []
    if runtime_gains:
        params = ctypes.c_char.in_dll(lib, f"{name}_default_params")
        lead = (ctypes.c_void_p(ctypes.addressof(params)),)
        head = [ctypes.c_void_p]
    reset.argtypes = [*head, ctypes.POINTER(state_type), ptr]
    reset.restype = ctypes.c_int
    step.argtypes = [*head, ctypes.POINTER(state_type), ptr, ptr, ptr]
    step.restype = ctypes.c_int
    return lib, reset, step, ptr, lead


def _real(precision: str) -> Any:
    return ctypes.c_double if precision == "double" else ctypes.c_float


#: ``NAME_STATUS_*`` codes of the generated step (``_status.h.j2``).
STATUS = {
    "ok": 0,
    "saturated": 1,
    "input_rejected": 2,
    "output_nonfinite": 3,
    "state_nonfinite": 4,
    "pitch_rejected": 5,
    "roll_rejected": 6,
    "not_initialised": 7,
    "gains_rejected": 8,
}


class _Params:
    """A writable copy of ``NAME_default_params`` and ``NAME_set_params`` (runtime gains)."""

    def __init__(self, lib: Any, name: str, real: Any, matrices: list[tuple[str, int, int]]):
        fields = [(m, real * (r * c)) for m, r, c in matrices]
        self.shapes = {m: (r, c) for m, r, c in matrices}
        struct_type: Any = type("Params", (ctypes.Structure,), {"_fields_": fields})
        self.struct_type = struct_type
        default = struct_type.in_dll(lib, f"{name}_default_params")
        self.current = self.struct_type()
        ctypes.memmove(ctypes.byref(self.current), ctypes.byref(default), ctypes.sizeof(default))
        self.default = {m: self.table(default, m) for m in self.shapes}
        self._set = getattr(lib, f"{name}_set_params")
        self._set.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self._set.restype = ctypes.c_int

    def table(self, struct: Any, m: str) -> NDArray[np.float64]:
        return np.array(getattr(struct, m)[:], dtype=np.float64).reshape(self.shapes[m])

    def set(self, tables: dict[str, ArrayLike]) -> int:
        """Call ``NAME_set_params`` with the current tables, some replaced; its status."""
        src = self.struct_type()
        ctypes.memmove(ctypes.byref(src), ctypes.byref(self.current), ctypes.sizeof(src))
        for m, v in tables.items():
            flat = np.asarray(v, dtype=np.float64).reshape(-1)
            getattr(src, m)[:] = [float(a) for a in flat]
        return int(self._set(ctypes.byref(self.current), ctypes.byref(src)))

    @property
    def pointer(self) -> Any:
        return ctypes.c_void_p(ctypes.addressof(self.current))


def _params(
    obj: Any, name: str, real: Any, runtime: bool, matrices: list[tuple[str, int, int]] | None
) -> _Params | None:
    """With runtime gains and the export's table layout: the calls use a writable copy."""
    if not (runtime and matrices):
        return None
    params = _Params(obj.lib, name, real, matrices)
    obj._lead = (params.pointer,)
    return params


class CController:
    """ctypes view of an exported PFC/RPFC controller (``NAME_reset`` / ``NAME_step``).

    After :meth:`step`, :attr:`status` holds the step's ``NAME_STATUS_*`` code.
    """

    def __init__(
        self,
        lib_path: Path,
        name: str,
        nx: int,
        nu: int,
        precision: str,
        limited: bool = False,
        runtime_gains: bool = False,
        matrices: list[tuple[str, int, int]] | None = None,
    ) -> None:
        real = _real(precision)
        self._np = np.float64 if precision == "double" else np.float32
        del limited  # every state has the limit members now (controller.h.j2)

        class State(ctypes.Structure):
            _fields_ = [
                ("u0", real * nu),
                ("u1", real * nu),
                ("sigma", real * nu),
                ("sx_prev", real * nu),
                ("q", real * nu),
                ("comp", real * nu),
                ("u_prev", real * nu),
                ("u_last", real * nu),
                ("hold", ctypes.c_int * nu),
                ("have_prev", ctypes.c_int),
                ("status", ctypes.c_int),
                ("refusals", ctypes.c_int),
                ("initialised", ctypes.c_ulong),
            ]

        self.nx, self.nu = nx, nu
        self.state = State()
        self.status = 0
        self.lib, self._reset, self._step, self._ptr, self._lead = _bind(
            lib_path, name, State, real, runtime_gains
        )
        self.params = _params(self, name, real, runtime_gains, matrices)

    def _arr(self, v: ArrayLike, n: int) -> NDArray[Any]:
        return np.ascontiguousarray(np.asarray(v, dtype=self._np).reshape(n))

    def reset(self, x0: ArrayLike) -> int:
        """Call ``NAME_reset``; return its ``NAME_STATUS_*`` code."""
        a = self._arr(x0, self.nx)
        return int(self._reset(*self._lead, ctypes.byref(self.state), a.ctypes.data_as(self._ptr)))

    def step(self, x: ArrayLike, yc: ArrayLike) -> NDArray[np.float64]:
        """Call ``NAME_step``; return u as float64 (the status in :attr:`status`)."""
        a, b = self._arr(x, self.nx), self._arr(yc, self.nu)
        u = np.zeros(self.nu, dtype=self._np)
        self.status = int(
            self._step(
                *self._lead,
                ctypes.byref(self.state),
                a.ctypes.data_as(self._ptr),
                b.ctypes.data_as(self._ptr),
                u.ctypes.data_as(self._ptr),
            )
        )
        return u.astype(np.float64)

    def field(self, name: str) -> NDArray[np.float64]:
        """A state member (u0, u1, sigma, sx_prev, q, ...) as float64."""
        return np.array(getattr(self.state, name)[:], dtype=np.float64)


class CFlightController:
    """ctypes view of an exported flight controller (:attr:`status` after :meth:`step`)."""

    def __init__(
        self,
        lib_path: Path,
        name: str,
        precision: str,
        runtime_gains: bool = False,
        matrices: list[tuple[str, int, int]] | None = None,
    ) -> None:
        real = _real(precision)
        self._np = np.float64 if precision == "double" else np.float32

        class Loop(ctypes.Structure):
            _fields_ = [
                ("u0", real * 3),
                ("u1", real * 3),
                ("sigma", real * 3),
                ("sx_prev", real * 3),
                ("q", real * 3),
                ("comp", real * 3),
                ("u_prev", real * 3),
                ("hold", ctypes.c_int * 3),
                ("have_prev", ctypes.c_int),
            ]

        class State(ctypes.Structure):
            _fields_ = [
                ("translational", Loop),
                ("rotational", Loop),
                ("force", real * 3),
                ("force_applied", real * 3),
                ("thrust", real),
                ("attitude_command", real * 3),
                ("moment", real * 3),
                ("moment_applied", real * 3),
                ("thrust_given_up", real),
                ("omega_last", real * 4),
                ("clipped", ctypes.c_int),
                ("status", ctypes.c_int),
                ("refusals", ctypes.c_int),
                ("reinit", ctypes.c_int),
                ("initialised", ctypes.c_ulong),
            ]

        self.state = State()
        self.status = 0
        self.lib, self._reset, self._step, self._ptr, self._lead = _bind(
            lib_path, name, State, real, runtime_gains
        )
        self.params = _params(self, name, real, runtime_gains, matrices)

    def reset(self, x0: ArrayLike) -> int:
        """Call ``NAME_reset``; return its ``NAME_STATUS_*`` code."""
        a = np.ascontiguousarray(np.asarray(x0, dtype=self._np).reshape(16))
        return int(self._reset(*self._lead, ctypes.byref(self.state), a.ctypes.data_as(self._ptr)))

    def step(self, x: ArrayLike, zeta_c: ArrayLike) -> NDArray[np.float64]:
        """Call ``NAME_step``; return the rotor commands as float64."""
        a = np.ascontiguousarray(np.asarray(x, dtype=self._np).reshape(16))
        b = np.ascontiguousarray(np.asarray(zeta_c, dtype=self._np).reshape(3))
        out = np.zeros(4, dtype=self._np)
        self.status = int(
            self._step(
                *self._lead,
                ctypes.byref(self.state),
                a.ctypes.data_as(self._ptr),
                b.ctypes.data_as(self._ptr),
                out.ctypes.data_as(self._ptr),
            )
        )
        return out.astype(np.float64)
