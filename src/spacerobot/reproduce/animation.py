"""An animated GIF of the robot tracking the circle: base, links, end-effector trace.

Frames are drawn directly with Pillow (supersampled, then reduced), which costs a few ms per
frame, instead of matplotlib's animation writer.

Glossary
--------
r0, theta0 : base CoM (m) and attitude (rad).
J1, J2     : joints 1 and 2 (m);  x: end-effector (m).
phi_i      : absolute link angles ``theta0 + alpha + q1 + ... + qi`` (rad).

References
----------
Design specification, sections 1.2 (kinematics) and 5.3 (the default circle).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from spacerobot.planar.model import PlanarRobot

__all__ = ["chain_points", "write_gif"]

Array = NDArray[np.float64]

_SUPER = 2


def chain_points(robot: PlanarRobot, q: Array) -> Array:
    """Base CoM, joints and end-effector of each sample (spec section 1.2).

    Parameters
    ----------
    robot : PlanarRobot
    q : ndarray, shape (T, 3 + n)
        ``[x0, y0, theta0, q1..qn]``.

    Returns
    -------
    ndarray, shape (T, n + 2, 2)
        ``[r0, J1, ..., Jn, x]``.
    """
    T, n = q.shape[0], robot.n_joints
    pts = np.zeros((T, n + 2, 2))
    pts[:, 0] = q[:, :2]
    th0 = q[:, 2]
    pts[:, 1] = pts[:, 0] + robot.b0 * np.stack([np.cos(th0), np.sin(th0)], axis=1)
    phi = th0 + robot.mount_angle
    for i, length in enumerate(robot.link_lengths):
        phi = phi + q[:, 3 + i]
        pts[:, 2 + i] = pts[:, 1 + i] + length * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return pts


def _base_corners(r0: Array, th0: float, half: float) -> Array:
    c, s = np.cos(th0), np.sin(th0)
    R = np.array([[c, -s], [s, c]])
    square = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=np.float64) * half
    return np.asarray(r0 + square @ R.T, dtype=np.float64)


class _Canvas:
    """World-to-pixel mapping of a square view."""

    def __init__(self, lo: Array, hi: Array, size: int) -> None:
        span = float(np.max(hi - lo))
        self.lo, self.scale, self.size = lo - 0.5 * (span - (hi - lo)), size / span, size

    def px(self, p: Array) -> list[tuple[float, float]]:
        u = (np.atleast_2d(p) - self.lo) * self.scale
        return [(float(a), float(self.size - b)) for a, b in u]


def _frame(
    cv: _Canvas, pts: Array, corners: Array, trace: Array, circle: Array, t: float, w: int
) -> Image.Image:
    img = Image.new("RGB", (cv.size, cv.size), "white")
    g = ImageDraw.Draw(img)
    g.line(cv.px(circle), fill=(150, 150, 150), width=w)
    if trace.shape[0] > 1:
        g.line(cv.px(trace), fill=(214, 39, 40), width=w)
    g.polygon(cv.px(corners), fill=(174, 199, 232), outline=(31, 119, 180), width=w)
    g.line(cv.px(pts[1:]), fill=(20, 20, 20), width=3 * w)
    for p in cv.px(pts[1:]):
        r = 2.5 * w
        g.ellipse((p[0] - r, p[1] - r, p[0] + r, p[1] + r), fill=(255, 127, 14))
    g.text((4 * w, 4 * w), f"t = {t:5.2f} s", fill=(0, 0, 0), font_size=11 * w)
    return img


def write_gif(
    path: Path,
    robot: PlanarRobot,
    data: Mapping[str, Array],
    *,
    frames: int = 100,
    size: int = 320,
    fps: float = 10.0,
) -> Path:
    """Write the animation of one run as a GIF.

    Parameters
    ----------
    path : Path
    robot : PlanarRobot
        The simulated (true) robot; its link lengths and b0 place the drawing.
    data : mapping
        The run's logged ``t``, ``q``, ``x`` and ``xd``.
    frames : int
        Number of frames, evenly spaced over the run.
    size : int
        Width and height in pixels.
    fps : float
        Frames per second of the playback.

    Returns
    -------
    Path
    """
    t, q, x, xd = data["t"], data["q"], data["x"], data["xd"]
    pts = chain_points(robot, q)
    half = robot.b0 if robot.b0 > 0 else 0.5
    allp = np.concatenate([pts.reshape(-1, 2), xd, pts[:, 0] + half * 1.5, pts[:, 0] - half * 1.5])
    margin = 0.1
    cv = _Canvas(allp.min(axis=0) - margin, allp.max(axis=0) + margin, size * _SUPER)
    idx = np.unique(np.linspace(0, t.size - 1, frames).round().astype(int))
    images = []
    for k in idx:
        img = _frame(
            cv,
            pts[k],
            _base_corners(pts[k, 0], float(q[k, 2]), half),
            x[: k + 1],
            xd,
            float(t[k]),
            _SUPER,
        )
        images.append(img.resize((size, size), Image.Resampling.LANCZOS))
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
    )
    return path
