"""Replaying a flight: the vehicle drawn at its attitude, and the replay as a video.

The vehicle is the paper's plus-configuration quadrotor: rotor 1 on the body +x arm,
rotor 2 on +y, rotor 3 on -x, rotor 4 on -y (the moments of eq. 64: roll from
Omega_4^2 - Omega_2^2, pitch from Omega_1^2 - Omega_3^2). Its arms and rotor discs are
turned by R(eta) (:func:`rpfc.quadrotor.dynamics.rotation_body_to_inertial`) and moved to
the position; plot coordinates are ``(x, y, -z)`` (altitude up, the frame is NED). The
vehicle is drawn enlarged by a stated factor so it can be seen against a path of metres.

The same geometry feeds the browser replay (:mod:`rpfc.report.interactive`) and the video
(:func:`write_animation`, matplotlib's animation with the ffmpeg of ``imageio-ffmpeg``
for MP4, Pillow for GIF).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.quadrotor.dynamics import rotation_body_to_inertial
from rpfc.sim.result import FlightResult

__all__ = [
    "ROTOR_ARMS",
    "frame_indices",
    "round_frame_indices",
    "vehicle_scale",
    "vehicle_segments",
    "write_animation",
]

FloatArray = NDArray[np.float64]

#: Body-frame direction of each rotor's arm, rotors 1..4 (plus configuration).
ROTOR_ARMS: FloatArray = np.array(
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]
)
_DISC_POINTS = 16


def frame_indices(result: FlightResult, max_frames: int = 240) -> NDArray[np.int64]:
    """Sample indices of the replay frames: evenly spread, the first and the last kept.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> r = rpfc.simulate(rpfc.paper_scenario("pfc", 1).replace(
    ...     simulation=SimulationSettings(duration=1.0)))
    >>> idx = frame_indices(r, 11)
    >>> idx.tolist()
    [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
    """
    n = int(result.t.size)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    count = max(2, min(n, int(max_frames)))
    return np.unique(np.linspace(0, n - 1, count).round().astype(np.int64))


#: Mantissas of the replay slider's frame step (x 10^k s).
NICE_STEPS = (1.0, 2.0, 2.5, 5.0)


def round_frame_indices(result: FlightResult, max_frames: int = 201) -> NDArray[np.int64]:
    """Sample indices of the replay slider's frames: every sample if there are at most
    ``max_frames``, else the samples at whole multiples of a round step (1, 2, 2.5 or 5
    x 10^k s, the smallest that gives at most ``max_frames`` frames, a whole number of
    dt), and always the last sample, so the slider ends at the end time.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> r = rpfc.simulate(rpfc.paper_scenario("pfc", 1).replace(
    ...     simulation=SimulationSettings(duration=1.0)))
    >>> (r.t[round_frame_indices(r, 6)]).round(6).tolist()  # step 0.2 s
    [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    >>> (r.t[round_frame_indices(r, 4)]).round(6).tolist()  # step 0.5 s
    [0.0, 0.5, 1.0]
    """
    n = int(result.t.size)
    if n <= max(2, int(max_frames)):
        return np.arange(n, dtype=np.int64)
    dt = float(result.scenario.simulation.dt)
    span = float(result.t[-1] - result.t[0])
    raw = span / (max(2, int(max_frames)) - 1)
    base = 10.0 ** math.floor(math.log10(raw))
    step = next(
        m * base * 10**j for j in (0, 1) for m in NICE_STEPS if m * base * 10**j >= raw * (1 - 1e-9)
    )
    every = max(1, math.ceil(step / dt - 1e-6))
    idx = np.arange(0, n, every, dtype=np.int64)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def vehicle_scale(result: FlightResult) -> float:
    """Factor by which the vehicle is drawn enlarged, 1 to 20: its span is then 12 % of
    the largest extent of the path (command and flown), so it stays visible; a diverged
    flight's path of hundreds of metres gets the cap rather than a vehicle of tens."""
    arm = float(result.scenario.vehicle.arm_length)
    p = np.vstack([result.position, result.position_command[: result.t.size]])
    p = p[np.all(np.isfinite(p), axis=1)]
    extent = float(np.max(np.ptp(p, axis=0))) if p.size else 0.0
    return min(20.0, max(1.0, 0.06 * extent / arm)) if arm > 0 else 1.0


def vehicle_segments(
    position: Sequence[float], attitude: Sequence[float], arm: float
) -> tuple[FloatArray, FloatArray]:
    """The vehicle at one sample, in plot coordinates ``(x, y, -z)``.

    Parameters
    ----------
    position : 3 floats
        zeta, m (NED).
    attitude : 3 floats
        (Phi, Theta, Psi), rad.
    arm : float
        Drawn arm length, m (the vehicle's, times :func:`vehicle_scale`).

    Returns
    -------
    arms : ndarray, shape (4, 2, 3)
        Each arm from the centre to its rotor.
    discs : ndarray, shape (4, 17, 3)
        Each rotor's disc (radius arm / 3, closed polyline) in the arms' plane.

    Examples
    --------
    Level at the origin, rotor 1 is at +x and rotor 2 at +y; yawed 90 deg, rotor 1 is at +y:

    >>> arms, discs = vehicle_segments([0, 0, 0], [0, 0, 0], 1.0)
    >>> arms[0, 1].round(6).tolist(), arms[1, 1].round(6).tolist(), discs.shape
    ([1.0, 0.0, -0.0], [0.0, 1.0, -0.0], (4, 17, 3))
    >>> arms, _ = vehicle_segments([0, 0, -2], [0, 0, np.pi / 2], 1.0)
    >>> arms[0, 1].round(6).tolist()
    [0.0, 1.0, 2.0]
    """
    R = np.asarray(rotation_body_to_inertial(*map(float, attitude)), dtype=float)
    centre = np.asarray(position, dtype=float)
    tips = centre + arm * (ROTOR_ARMS @ R.T)  # (4, 3), NED
    angle = np.linspace(0.0, 2.0 * np.pi, _DISC_POINTS + 1)
    ring = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
    ring = (arm / 3.0) * (ring @ R.T)  # disc in the body x-y plane
    discs = tips[:, None, :] + ring[None, :, :]
    arms = np.stack([np.broadcast_to(centre, tips.shape), tips], axis=1)
    flip = np.array([1.0, 1.0, -1.0])
    return arms * flip, discs * flip


def write_animation(
    result: FlightResult,
    path: str | os.PathLike[str],
    *,
    fps: int = 20,
    max_frames: int = 240,
    dpi: int = 90,
) -> Path:
    """Render the replay of ``result`` to an MP4 (ffmpeg) or GIF (Pillow) file.

    Each frame shows the path flown so far (red), the command (black dashed), the
    commanded position (black cross) and the vehicle at its attitude, titled with the
    time and the attitude in degrees.

    Parameters
    ----------
    result : FlightResult
    path : str or path-like
        ``.mp4`` or ``.gif``; written atomically.
    fps : int, optional
        Frames per second of the video.
    max_frames : int, optional
        At most this many frames, evenly spread over the flight.
    dpi : int, optional
        Resolution.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        If the suffix is neither ``.mp4`` nor ``.gif``, or the flight has no sample.
    ImportError
        For MP4 without ``imageio-ffmpeg`` (``pip install 'rpfc[video]'``).
    """
    import shutil
    import tempfile

    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise ValueError(f"--animation must end in .mp4 or .gif, got {target.name!r}")
    idx = frame_indices(result, max_frames)
    if idx.size == 0:
        raise ValueError("the flight has no sample to replay")
    writer: Any
    if suffix == ".mp4":
        import imageio_ffmpeg  # the extra "video"
        import matplotlib as mpl

        mpl.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    else:
        writer = PillowWriter(fps=fps)

    n = int(result.t.size)
    p = result.position
    c = result.position_command[:n]
    arm = float(result.scenario.vehicle.arm_length) * vehicle_scale(result)
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax: Any = fig.add_subplot(projection="3d")
    ax.plot(c[:, 0], c[:, 1], -c[:, 2], "k--", lw=0.8, label="command")
    both = np.vstack([p, c])
    both = both[np.all(np.isfinite(both), axis=1)]
    lo, hi = both.min(axis=0) - arm, both.max(axis=0) + arm
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(-hi[2], -lo[2])
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_zlabel("-z (up), m")
    (trail,) = ax.plot([], [], [], color="tab:red", lw=1.2, label="flown")
    (target_mark,) = ax.plot([], [], [], "kx", ms=8, label="commanded position")
    arm_lines = [ax.plot([], [], [], color="0.15", lw=2.0)[0] for _ in range(4)]
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
    discs = [ax.plot([], [], [], color=col, lw=1.5)[0] for col in colours]
    ax.legend(loc="upper left", fontsize=8)

    def draw(k: int) -> list[Any]:
        i = int(idx[k])
        trail.set_data_3d(p[: i + 1, 0], p[: i + 1, 1], -p[: i + 1, 2])
        target_mark.set_data_3d([c[i, 0]], [c[i, 1]], [-c[i, 2]])
        arms, rings = vehicle_segments(p[i], result.attitude[i], arm)
        for line, seg in zip(arm_lines, arms, strict=True):
            line.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
        for line, ring in zip(discs, rings, strict=True):
            line.set_data_3d(ring[:, 0], ring[:, 1], ring[:, 2])
        att = np.degrees(result.attitude[i])
        ax.set_title(
            f"{result.scenario.name}  t = {result.t[i]:.2f} s\n"
            f"Phi {att[0]:+.1f} deg, Theta {att[1]:+.1f} deg, Psi {att[2]:+.1f} deg",
            fontsize=9,
            parse_math=False,  # the scenario's name is text, never TeX
        )
        return [trail, target_mark, *arm_lines, *discs]

    anim = FuncAnimation(fig, draw, frames=int(idx.size), blit=False)
    from rpfc.io import check_replaceable, ensure_dir, move_into_place, output_path

    shown = target
    target = output_path(target)  # staged; no link inside an output folder is followed
    check_replaceable(target)  # a FIFO or link named like the video is refused, not replaced
    ensure_dir(target.parent)
    # the writers pick the format from the suffix: render under the real name in a
    # private folder beside the target, then move it in whole (atomic on one file system)
    work = Path(tempfile.mkdtemp(prefix=".replay-", dir=target.parent))
    try:
        anim.save(str(work / f"replay{suffix}"), writer=writer, dpi=dpi)
        move_into_place(work / f"replay{suffix}", target)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return shown
