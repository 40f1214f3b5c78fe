"""A closed-loop firmware: the exported flight controller flies the nonlinear quadrotor
inside the emulated Cortex-M4F. The plant (eqs. 56-69, RK4 with the commands held over a
step) runs in double in the firmware, written operation for operation as
:func:`rpfc.quadrotor.dynamics.quadrotor_derivative_into` and
:func:`rpfc.quadrotor.integrators.rk4_step_into`; the command and the disturbance are
tables computed on the host. The firmware prints the status and the true position (the
bits of the doubles, in hex) every ``every`` steps.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.codegen.export import ExportResult
from rpfc.codegen.firmware import (
    M4F_FLAGS,
    _c_array,
    _link_firmware,
    run_semihosted,
)
from rpfc.errors import DesignError

__all__ = ["build_closed_loop_firmware", "run_closed_loop"]

_PLANT = r"""
/* dx = f(x, w) of the 16-state quadrotor, as rpfc.quadrotor.dynamics computes it. */
static void plant_derivative(const double x[16], const double w[13], double dx[16])
{
    const double mass = PAR[0], arm = PAR[1], jxx = PAR[2], jyy = PAR[3], jzz = PAR[4];
    const double cl = PAR[5], cd = PAR[6], tau = PAR[7], g = PAR[8];
    double phi = x[6], theta = x[7], psi = x[8], P = x[9], Q = x[10], R = x[11];
    double o1s = x[12] * x[12], o2s = x[13] * x[13], o3s = x[14] * x[14], o4s = x[15] * x[15];
    double fx = w[4], fy = w[5], fz = -cl * (o1s + o2s + o3s + o4s) + w[6];
    double mx = arm * cl * (o4s - o2s) + w[7];
    double my = arm * cl * (o1s - o3s) + w[8];
    double mz = cd * (o1s - o2s + o3s - o4s) + w[9];
    double cph = cos(phi), sph = sin(phi), cth = cos(theta), sth = sin(theta);
    double cps = cos(psi), sps = sin(psi), tth = sth / cth;
    dx[0] = x[3];
    dx[1] = x[4];
    dx[2] = x[5];
    dx[3] = (cps * cth * fx + (cps * sth * sph - sps * cph) * fy
             + (cps * sth * cph + sps * sph) * fz + w[10]) / mass;
    dx[4] = (sps * cth * fx + (sps * sth * sph + cps * cph) * fy
             + (sps * sth * cph - cps * sph) * fz + w[11]) / mass;
    dx[5] = g + (-sth * fx + cth * sph * fy + cth * cph * fz + w[12]) / mass;
    dx[6] = P + sph * tth * Q + cph * tth * R;
    dx[7] = cph * Q - sph * R;
    dx[8] = (sph * Q + cph * R) / cth;
    dx[9] = ((jyy - jzz) * Q * R + mx) / jxx;
    dx[10] = ((jzz - jxx) * R * P + my) / jyy;
    dx[11] = ((jxx - jyy) * P * Q + mz) / jzz;
    dx[12] = (w[0] - x[12]) / tau;
    dx[13] = (w[1] - x[13]) / tau;
    dx[14] = (w[2] - x[14]) / tau;
    dx[15] = (w[3] - x[15]) / tau;
}

/* One RK4 step, w held (rpfc.quadrotor.integrators.rk4_step_into). */
static void plant_step(double x[16], const double w[13], double dt)
{
    static double k1[16], k2[16], k3[16], k4[16], tmp[16];
    int i;
    plant_derivative(x, w, k1);
    for (i = 0; i < 16; ++i) { tmp[i] = x[i] + 0.5 * dt * k1[i]; }
    plant_derivative(tmp, w, k2);
    for (i = 0; i < 16; ++i) { tmp[i] = x[i] + 0.5 * dt * k2[i]; }
    plant_derivative(tmp, w, k3);
    for (i = 0; i < 16; ++i) { tmp[i] = x[i] + dt * k3[i]; }
    plant_derivative(tmp, w, k4);
    for (i = 0; i < 16; ++i) {
        x[i] = x[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

static void put_double(double v)
{
    union { double v; uint32_t w[2]; } u;
    u.v = v;
    semihost_hex(u.w[1]);
    semihost_hex(u.w[0]);
}
"""


def _main(export: ExportResult, steps: int, every: int, dt: float) -> str:
    n, N = export.name, export.name.upper()
    lead = f"&{n}_default_params, " if export.runtime_gains else ""
    return f"""
int main(void)
{{
    static {n}_state s;
    static double x[16], w[13];
    {n}_real xs[16], out[{N}_NU];
    int k, i, st, refused = 0;
    for (i = 0; i < 16; ++i) {{ x[i] = X0[0][i]; xs[i] = ({n}_real)x[i]; }}
    for (i = 0; i < 13; ++i) {{ w[i] = 0.0; }}
    if ({n}_reset({lead}&s, xs) != {N}_STATUS_OK) {{ return 2; }}
    for (k = 0; k < {steps}; ++k) {{
        for (i = 0; i < 16; ++i) {{ xs[i] = ({n}_real)x[i]; }}
        st = {n}_step({lead}&s, xs, ZC[k], out);
        if ({N}_STATUS_IS_ERROR(st)) {{ ++refused; }}
        for (i = 0; i < 4; ++i) {{ w[i] = (double)out[i]; }}
        for (i = 0; i < 6; ++i) {{ w[4 + i] = FD[k][i]; }}
        if (k % {every} == 0) {{
            semihost_int(k);
            semihost_puts(" ");
            semihost_int(st);
            semihost_puts(" ");
            for (i = 0; i < 3; ++i) {{ put_double(x[i]); }}
            semihost_puts("\\n");
        }}
        plant_step(x, w, {float(dt).hex()});
    }}
    semihost_puts("refused ");
    semihost_int(refused);
    semihost_puts("\\nfinal ");
    for (i = 0; i < 3; ++i) {{ put_double(x[i]); }}
    semihost_puts("\\n");
    return 0;
}}
"""


def build_closed_loop_firmware(
    export: ExportResult,
    params: ArrayLike,
    x0: ArrayLike,
    commands: ArrayLike,
    disturbance: ArrayLike,
    dt: float,
    *,
    every: int = 10,
    cpu_flags: Sequence[str] = M4F_FLAGS,
    out_dir: Path | None = None,
) -> Path:
    """A firmware flying the exported flight controller ``export`` on the plant of
    parameters ``params`` (:meth:`~rpfc.quadrotor.params.QuadrotorParams.as_vector`)
    from ``x0``; ``commands`` (steps x 3, m) and ``disturbance`` (steps x 6: body force,
    N, and moment, N m) per step. Returns the ELF."""
    zc = np.atleast_2d(np.asarray(commands, dtype=float))
    fd = np.atleast_2d(np.asarray(disturbance, dtype=float))
    if zc.shape[1] != 3 or fd.shape != (zc.shape[0], 6):
        raise DesignError(f"commands must be steps x 3 and disturbance steps x 6, got "
                          f"{zc.shape} and {fd.shape}")  # fmt: skip
    ctype = "float" if export.precision == "float" else "double"
    d = Path(out_dir or tempfile.mkdtemp(prefix="rpfc-loop-"))
    src = (
        f'#include <math.h>\n#include <stdint.h>\n#include "{export.name}.h"\n'
        '#include "semihost.h"\n'
        + _c_array("PAR", "double", np.asarray(params, dtype=float).reshape(1, -1)).replace(
            "PAR[1][9]", "PAR_[1][9]"
        )
        + "#define PAR (PAR_[0])\n"
        + _c_array("X0", "double", np.asarray(x0, dtype=float).reshape(1, 16))
        + _c_array("ZC", ctype, zc)
        + _c_array("FD", "double", fd)
        + _PLANT
        + _main(export, zc.shape[0], every, dt)
    )
    main = d / f"loop_{export.name}.c"
    main.write_text(src)
    return _link_firmware(export, main, cpu_flags, "closed-loop firmware build", timeout=600.0)


def run_closed_loop(
    elf: Path, timeout: float = 600.0
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], int]:
    """Run a closed-loop firmware; return the printed steps, their statuses, the true
    positions (m) at those steps and the number of refused steps."""
    out = run_semihosted(elf, (), timeout)
    ks, sts, pos, refused = [], [], [], -1
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 8 and parts[0].isdigit():
            ks.append(int(parts[0]))
            sts.append(int(parts[1]))
            words = [int(w, 16) for w in parts[2:]]
            bits = [(hi << 32) | lo for hi, lo in zip(words[::2], words[1::2], strict=True)]
            pos.append(np.array(bits, dtype=np.uint64).view(np.float64))
        elif parts[:1] == ["refused"]:
            refused = int(parts[1])
    if refused < 0:
        raise DesignError(f"the closed-loop firmware did not finish:\n{out[-1000:]}")
    return np.array(ks), np.array(sts), np.array(pos), refused
