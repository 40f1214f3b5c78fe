"""Cross-compile an export for a Cortex-M, run it bare-metal on QEMU's MPS2 AN386 board
(Cortex-M4F) with semihosting, and measure it: sizes, stack use, instructions per step.

Needs the Debian packages of :data:`DEBIAN_PACKAGES` (``arm-none-eabi-gcc``, newlib and
``qemu-system-arm``). Instructions are counted by QEMU itself: with one instruction per
translation block (``-singlestep``) and ``-d exec,nochain`` every executed instruction is
logged once with the function it belongs to; the count of a step is every logged
instruction outside the replay harness (its ``main`` and the semihosting output), that
is the step and everything it calls (libm, ``memcpy``, the soft-float helpers of a
double build), divided by the number of steps.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from rpfc.codegen.check import STRICT_FLAGS
from rpfc.codegen.export import ExportResult
from rpfc.errors import DesignError

__all__ = [
    "ACCURACY_FLAGS",
    "DEBIAN_PACKAGES",
    "M4F_FLAGS",
    "build_replay_firmware",
    "cross_object",
    "instructions_per_step",
    "measured_stack",
    "missing_tools",
    "object_sizes",
    "run_firmware",
    "run_semihosted",
    "stack_usage",
    "undefined_symbols",
    "worst_stack",
]

#: Debian packages that provide the cross toolchain, its C library and the emulator.
DEBIAN_PACKAGES = ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm")
#: Cortex-M4F with its single-precision FPU, hard-float ABI.
M4F_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
#: Flags that keep the accuracy claims: no fused multiply-add, sqrt inline (vsqrt).
ACCURACY_FLAGS = ("-ffp-contract=off", "-fno-math-errno")
#: Functions of the replay harness (not counted as the step's instructions).
HARNESS_SYMBOLS = frozenset(
    {"main", "Reset_Handler", "fault", "semihost_call", "semihost_puts", "semihost_hex",
     "semihost_int", "semihost_exit", "put_real", "paint_stack", "stack_used"}
)  # fmt: skip
CROSS = "arm-none-eabi-"


def missing_tools() -> list[str]:
    """Names of the tools (or newlib) this module needs and cannot find; [] if all are there."""
    missing = [
        t
        for t in (f"{CROSS}gcc", f"{CROSS}nm", f"{CROSS}size", "qemu-system-arm")
        if shutil.which(t) is None
    ]
    if not missing:
        proc = subprocess.run(
            [f"{CROSS}gcc", *M4F_FLAGS, "-print-file-name=libc_nano.a"],
            capture_output=True,
            text=True,
        )
        if not Path(proc.stdout.strip()).is_absolute():
            missing.append("newlib (libc_nano.a)")
    return missing


def _run(cmd: Sequence[str], what: str, timeout: float = 120.0) -> str:
    try:
        proc = subprocess.run(list(cmd), capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise DesignError(f"{what} took more than {timeout:g} s: {' '.join(cmd)}") from exc
    if proc.returncode != 0 or proc.stderr.strip():
        raise DesignError(f"{what} failed or warned:\n{' '.join(cmd)}\n{proc.stderr}")
    return proc.stdout


def cross_object(
    export: ExportResult,
    *,
    cpu_flags: Sequence[str] = M4F_FLAGS,
    extra: Sequence[str] = ("-Wdouble-promotion",),
    opt: str = "-O2",
    out: Path | None = None,
) -> Path:
    """Compile ``NAME.c`` with ``arm-none-eabi-gcc`` (strict flags, ``-Werror``,
    :data:`ACCURACY_FLAGS`, ``-fstack-usage -fcallgraph-info=su``); return the object
    (``.su`` and ``.ci`` beside it)."""
    obj = out or export.out_dir / f"{export.name}.arm.o"
    _run(
        [
            f"{CROSS}gcc", *cpu_flags, *STRICT_FLAGS, *extra, opt, *ACCURACY_FLAGS,
            "-fstack-usage", "-fcallgraph-info=su", "-c", "-o", str(obj),
            str(export.out_dir / f"{export.name}.c"),
        ],
        "cross-compilation",
    )  # fmt: skip
    return obj


def undefined_symbols(obj: Path) -> list[str]:
    """The symbols ``obj`` needs from elsewhere (``arm-none-eabi-nm -u``)."""
    out = _run([f"{CROSS}nm", "-u", str(obj)], "nm")
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


def object_sizes(obj: Path) -> dict[str, int]:
    """Bytes of code (``.text``), constants (``.rodata``), ``.data`` and ``.bss`` of an object."""
    out = _run([f"{CROSS}size", "-A", str(obj)], "size")
    sizes = {"text": 0, "rodata": 0, "data": 0, "bss": 0}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            for key in sizes:
                if parts[0] == f".{key}" or parts[0].startswith(f".{key}."):
                    sizes[key] += int(parts[1])
    return sizes


def stack_usage(obj: Path) -> dict[str, int]:
    """Stack bytes of each function of ``obj`` (gcc ``-fstack-usage``: ``NAME.su``)."""
    su = obj.with_suffix(".su")
    if not su.exists():  # gcc names it after the object's stem
        su = obj.parent / (obj.name.rsplit(".", 1)[0] + ".su")
    usage = {}
    for line in su.read_text().splitlines():
        parts = line.split("\t")
        if len(parts) >= 2:
            usage[parts[0].rsplit(":", 1)[-1]] = int(parts[1])
    return usage


def worst_stack(obj: Path, root: str) -> int:
    """Worst-case stack bytes of ``root`` and the functions of the object it calls, from
    the call graph gcc writes with ``-fcallgraph-info=su`` (``.ci`` beside the object):
    the largest sum of frames along a call path. Functions of other objects (libm,
    ``memcpy``) count 0 here; :func:`measured_stack` includes them."""
    ci = obj.parent / (obj.name.rsplit(".", 1)[0] + ".ci")
    text = ci.read_text()
    size: dict[str, int] = {}
    for m in re.finditer(r'node: \{ title: "([^"]+)" label: "[^"]*?\\n(\d+) bytes', text):
        size[m.group(1)] = int(m.group(2))
    calls: dict[str, set[str]] = {}
    for m in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        calls.setdefault(m.group(1), set()).add(m.group(2))

    def depth(f: str, seen: frozenset[str]) -> int:
        if f in seen:  # the export has no recursion; a cycle would be unbounded
            raise DesignError(f"recursion through {f} in {ci}")
        below = [depth(g, seen | {f}) for g in calls.get(f, ())]
        return size.get(f, 0) + max(below, default=0)

    return depth(root, frozenset())


def measured_stack(output: str) -> int:
    """The stack bytes a replay firmware measured (the ``stack N`` line it prints)."""
    m = re.search(r"^stack (\d+)$", output, re.M)
    if m is None:
        raise DesignError("the firmware printed no stack measurement")
    return int(m.group(1))


def _c_array(name: str, ctype: str, rows: np.ndarray) -> str:
    suffix = "f" if ctype == "float" else ""
    body = ",\n".join(
        "    { " + ", ".join(float(v).hex() + suffix for v in row) + " }" for row in rows
    )
    return f"static const {ctype} {name}[{rows.shape[0]}][{rows.shape[1]}] = {{\n{body}\n}};\n"


def _replay_main(export: ExportResult, X: np.ndarray, C: np.ndarray) -> str:
    n, N = export.name, export.name.upper()
    ctype = "float" if export.precision == "float" else "double"
    lead = f"&{n}_default_params, " if export.runtime_gains else ""
    words = 1 if ctype == "float" else 2
    return (
        f'#include <stdint.h>\n#include "{n}.h"\n#include "semihost.h"\n'
        + _c_array("X", ctype, X)
        + _c_array("C", ctype, C)
        + f"""
#define PAINT_WORDS 4096u
#define PAINT 0xA5C3E1F7u

/* Paint PAINT_WORDS words of the free stack below the caller's frame (volatile stores:
   kept by the compiler); return the painted region's top. */
static __attribute__((noinline)) volatile uint32_t *paint_stack(void)
{{
    volatile uint32_t *top = (volatile uint32_t *)__builtin_frame_address(0) - 16;
    volatile uint32_t *q;
    for (q = top - PAINT_WORDS; q < top; ++q) {{ *q = PAINT; }}
    return top;
}}

/* Bytes below the caller's frame that were written since (the 64 B margin included). */
static uint32_t stack_used(volatile uint32_t *top)
{{
    volatile uint32_t *q;
    for (q = top - PAINT_WORDS; q < top; ++q) {{
        if (*q != PAINT) {{ return 4u * (uint32_t)(top - q) + 64u; }}
    }}
    return 64u;
}}

static void put_real({n}_real v)
{{
    union {{ {n}_real v; uint32_t w[{words}]; }} u;
    int i;
    u.v = v;
    for (i = {words} - 1; i >= 0; --i) {{ semihost_hex(u.w[i]); }}
}}

int main(void)
{{
    static {n}_state s;
    {n}_real out[{N}_NU];
    int k, i, st;
    volatile uint32_t *top = paint_stack();
    {n}_reset({lead}&s, X[0]);
    for (k = 0; k < {X.shape[0]}; ++k) {{
        st = {n}_step({lead}&s, X[k], C[k], out);
        semihost_int(st);
        semihost_puts(" ");
        for (i = 0; i < {N}_NU; ++i) {{ put_real(out[i]); }}
        semihost_puts("\\n");
    }}
    semihost_puts("stack ");
    semihost_int((long)stack_used(top));
    semihost_puts("\\n");
    return 0;
}}
"""
    )


def build_replay_firmware(
    export: ExportResult,
    states: ArrayLike,
    commands: ArrayLike,
    *,
    cpu_flags: Sequence[str] = M4F_FLAGS,
    out_dir: Path | None = None,
) -> Path:
    """A firmware that resets at ``states[0]``, steps through the recorded inputs and
    prints each step's status and outputs (their bits, in hex); returns the ELF."""
    X = np.atleast_2d(np.asarray(states, dtype=float))
    C = np.atleast_2d(np.asarray(commands, dtype=float))
    d = Path(out_dir or tempfile.mkdtemp(prefix="rpfc-fw-"))
    main = d / f"replay_{export.name}.c"
    main.write_text(_replay_main(export, X, C))
    return _link_firmware(export, main, cpu_flags, "firmware build")


def _link_firmware(
    export: ExportResult,
    main: Path,
    cpu_flags: Sequence[str],
    what: str,
    timeout: float = 120.0,
) -> Path:
    """Cross-compile ``main`` with the export and its bare-metal start-up and linker
    script into ``main.with_suffix(".elf")`` (the MPS2-AN386 board QEMU emulates)."""
    elf = main.with_suffix(".elf")
    bm = export.out_dir / "baremetal"
    _run(
        [
            f"{CROSS}gcc", *cpu_flags, *STRICT_FLAGS, "-O2", *ACCURACY_FLAGS,
            f"-I{export.out_dir}", f"-I{bm}", "-nostartfiles", "--specs=nano.specs",
            "-T", str(bm / "mps2_an386.ld"), "-o", str(elf), str(bm / "startup.c"), str(main),
            str(export.out_dir / f"{export.name}.c"), "-lm",
        ],
        what,
        timeout=timeout,
    )  # fmt: skip
    return elf


def run_semihosted(elf: Path, extra: Sequence[str] = (), timeout: float = 60.0) -> str:
    """Run an ELF on ``qemu-system-arm -M mps2-an386`` with semihosting on stdout (killed
    after ``timeout`` s); return what it printed. A non-zero exit code is a DesignError."""
    cmd = ["qemu-system-arm", "-M", "mps2-an386", "-display", "none", "-serial", "null",
           "-monitor", "none", "-chardev", "stdio,id=semihosting",
           "-semihosting-config", "enable=on,target=native,chardev=semihosting",
           "-kernel", str(elf), *extra]  # fmt: skip
    try:
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL
        )
    except subprocess.TimeoutExpired as exc:
        raise DesignError(f"the firmware did not finish within {timeout:g} s on QEMU") from exc
    if proc.returncode != 0:
        raise DesignError(f"the firmware exited with {proc.returncode}:\n{proc.stdout[-2000:]}")
    return proc.stdout


def run_firmware(elf: Path, precision: str, timeout: float = 60.0) -> tuple[np.ndarray, np.ndarray]:
    """Run a replay firmware on ``qemu-system-arm -M mps2-an386``; return the statuses
    and the outputs (float64, decoded from their bits)."""
    out = run_semihosted(elf, (), timeout)
    status, values = [], []
    for line in out.splitlines():
        parts = line.split()
        if not parts or not re.fullmatch(r"-?\d+", parts[0]):
            continue
        status.append(int(parts[0]))
        words = [int(w, 16) for w in parts[1:]]
        if precision == "float":
            vals = np.array(words, dtype=np.uint32).view(np.float32).astype(float)
        else:
            pairs = [(hi << 32) | lo for hi, lo in zip(words[::2], words[1::2], strict=True)]
            vals = np.array(pairs, dtype=np.uint64).view(np.float64)
        values.append(vals)
    return np.array(status), np.array(values)


def instructions_per_step(elf: Path, steps: int, timeout: float = 300.0) -> float:
    """Instructions QEMU executes per step of a replay firmware (module docstring)."""
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "exec.log"
        run_semihosted(elf, ("-singlestep", "-d", "exec,nochain", "-D", str(log)), timeout)
        count = 0
        with log.open() as fh:
            for line in fh:
                if not line.startswith("Trace"):
                    continue
                sym = line.rsplit(" ", 1)[-1].strip()
                if sym not in HARNESS_SYMBOLS and not sym.endswith("_reset"):
                    count += 1
    return count / steps
