"""Bode and Nyquist figures of a :class:`~rpfc.analysis.robustness.RobustnessReport`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from rpfc.analysis.plots import CHANNEL_COLOURS, save_figure

__all__ = ["bode_figure", "nyquist_figure"]


def bode_figure(report: Any, path: str | Path | None = None) -> Figure:
    """Magnitude (dB) and phase (deg) of each channel's loop ``L_i``, and sigma_max of S, T."""
    w = report.omega[report.omega < np.pi / report.loop.dt * (1 - 1e-12)]
    fig = Figure(figsize=(8.0, 8.0), layout="constrained")
    ax_mag, ax_ph, ax_st = fig.subplots(3, 1, sharex=True)
    for i, ch in enumerate(report.channels):
        c = CHANNEL_COLOURS[i % len(CHANNEL_COLOURS)]
        Lw = report.loop.channel(i).response(w)[:, 0, 0]
        ax_mag.semilogx(w, 20 * np.log10(np.abs(Lw)), color=c, label=f"L{i} (channel {i})")
        ax_ph.semilogx(w, np.degrees(np.unwrap(np.angle(Lw))), color=c, label=f"L{i}")
        if ch.gain_crossover is not None:
            ax_mag.axvline(ch.gain_crossover, color=c, ls=":", lw=1.0)
            ax_ph.annotate(
                f"PM {ch.phase_margin:.1f} deg",
                (ch.gain_crossover, 0.0),
                xycoords=("data", "axes fraction"),
                color=c,
                fontsize="small",
                xytext=(3, 3 + 12 * i),
                textcoords="offset points",
            )
    ax_mag.axhline(0.0, color="0.4", lw=0.8)
    ax_mag.set_ylabel("|L| [dB]")
    ax_mag.legend(loc="best", fontsize="small")
    ax_ph.axhline(-180.0, color="0.4", lw=0.8)
    ax_ph.set_ylabel("phase of L [deg]")
    Lw = report.loop.response(w)
    S = np.linalg.inv(np.eye(report.loop.m)[None] + Lw)
    T = np.eye(report.loop.m)[None] - S
    ax_st.semilogx(
        w,
        20 * np.log10(np.linalg.norm(S, 2, axis=(1, 2))),
        color="#0072B2",
        label=f"sigma_max(S), Ms = {report.Ms:.3f}",
    )
    ax_st.semilogx(
        w,
        20 * np.log10(np.linalg.norm(T, 2, axis=(1, 2))),
        color="#D55E00",
        label=f"sigma_max(T), Mt = {report.Mt:.3f}",
    )
    ax_st.set_ylabel("gain [dB]")
    ax_st.set_xlabel("frequency omega [rad/s]")
    ax_st.legend(loc="best", fontsize="small")
    for a in (ax_mag, ax_ph, ax_st):
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle(
        f"Loop broken at the plant input; disk margin {report.disk_margin:.3f} "
        f"({report.disk_gain_margin:.2f} dB, {report.disk_phase_margin:.1f} deg)"
    )
    if path is not None:
        save_figure(fig, path)
    return fig


def nyquist_figure(report: Any, path: str | Path | None = None) -> Figure:
    """Nyquist plot of each channel's loop around -1, with the unit circle (zoomed to |L| <= 4)."""
    w = report.omega
    fig = Figure(figsize=(6.5, 6.0), layout="constrained")
    ax = fig.subplots()
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), color="0.6", lw=0.8, ls="--", label="unit circle")
    for i, ch in enumerate(report.channels):
        c = CHANNEL_COLOURS[i % len(CHANNEL_COLOURS)]
        Lw = report.loop.channel(i).response(w)[:, 0, 0]
        keep = np.abs(Lw) <= 4.0
        Lk = np.where(keep, Lw, np.nan)
        ax.plot(Lk.real, Lk.imag, color=c, label=f"L{i}(e^(j omega dt)), omega > 0")
        ax.plot(Lk.real, -Lk.imag, color=c, ls=":", lw=1.0, label=f"L{i}, omega < 0")
        ax.text(
            0.03,
            0.04 + 0.06 * i,
            f"L{i}: stability margin min |1 + L{i}| = {ch.stability_margin:.3f}",
            transform=ax.transAxes,
            color=c,
            fontsize="small",
        )
    ax.plot([-1.0], [0.0], "k+", ms=12, mew=2, label="-1")
    ax.set_xlim(-4, 4)
    ax.set_ylim(-4, 4)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title("Nyquist, loop broken at the plant input (other channels closed)")
    if path is not None:
        save_figure(fig, path)
    return fig
