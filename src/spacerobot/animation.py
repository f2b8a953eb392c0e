"""Animated GIFs of a run: the robot, the desired path and the end-effector's trace.

Planar runs (:func:`write_gif`) draw the base square, the links and the joints in the plane;
spatial runs (:func:`write_spatial_gif`) draw a stick figure of the body frames (each body's
origin joined to its parent's) with the base as a box, in a fixed oblique orthographic view.
Frames are drawn directly with Pillow (supersampled, then reduced), which costs a few ms per
frame, instead of matplotlib's animation writer.

Glossary
--------
r0, theta0 : base CoM (m) and attitude (rad) of a planar robot.
J1, J2     : joints 1 and 2 (m);  x: end-effector (m).
phi_i      : absolute link angles ``theta0 + alpha + q1 + ... + qi`` (rad).

References
----------
Design notes (``docs/design.md``), sections 1.2 (kinematics) and 5.3 (the default circle).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from spacerobot.dynamics import end_effector_pose

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = ["chain_points", "write_animation", "write_gif", "write_spatial_gif"]

Array = NDArray[np.float64]

_SUPER = 2


def chain_points(robot: PlanarRobot, q: Array) -> Array:
    """Base CoM, joints and end-effector of each sample (design notes section 1.2).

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


def _save_gif(path: Path, images: list[Image.Image], fps: float) -> Path:
    """Write frames as a looping GIF at ``fps`` frames per second."""
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
    )
    return path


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
    return _save_gif(path, images, fps)


# --------------------------------------------------------------------------- spatial robots

#: The view of the spatial animation: azimuth and elevation of the camera, degrees.
VIEW = (-60.0, 25.0)


def _view_axes(azimuth: float, elevation: float) -> Array:
    """Rows: the screen's right and up axes in world coordinates (orthographic camera)."""
    az, el = np.radians(azimuth), np.radians(elevation)
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    up = np.array([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)])
    return np.stack([right, up])


def _body_poses(robot: Any, q: Array) -> Array:
    """World pose (T, n + 1, 4, 4) of every body frame of each sample."""
    return np.stack([end_effector_pose(robot, q, frame=b) for b in robot.body_names], axis=1)


def _box(pose: Array, half: float | Array) -> Array:
    """The 12 edges of a box of half-sizes ``half`` (a number: a cube) at a pose, (12, 2, 3)."""
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    c = c * np.broadcast_to(np.asarray(half, dtype=float), (3,))
    w = c @ pose[:3, :3].T + pose[:3, 3]
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return np.array([[w[a], w[b]] for a, b in edges])


def write_spatial_gif(
    path: Path,
    robot: Any,
    data: Mapping[str, Array],
    *,
    frames: int = 100,
    size: int = 320,
    fps: float = 10.0,
    view: tuple[float, float] = VIEW,
) -> Path:
    """Write the animation of a spatial run as a GIF: the body frames as a stick figure, the
    base as a box (a mounted robot's spacecraft at its size), the desired path and the tool's
    trace; the time, the base's attitude change and, with an actuated base, the wheel speeds
    or the impulse so far are written in a corner.

    Parameters
    ----------
    path : Path
    robot : SpatialRobot
        The simulated (true) robot.
    data : mapping
        The run's logged ``t``, ``q``, ``x`` and ``xd``.
    frames, size, fps
        As :func:`write_gif`.
    view : (azimuth, elevation)
        The camera, degrees.

    Returns
    -------
    Path
    """
    t, q, x, xd = data["t"], data["q"], data["x"], data["xd"]
    idx = np.unique(np.linspace(0, t.size - 1, frames).round().astype(int))
    poses = _body_poses(robot, np.ascontiguousarray(q[idx]))
    origins = poses[:, :, :3, 3]
    reach = float(np.ptp(np.concatenate([origins.reshape(-1, 3), xd]), axis=0).max())
    craft = getattr(robot, "spacecraft", None)
    if craft is not None and craft.size is not None:
        half: float | Array = 0.5 * np.asarray(craft.size, dtype=float)
    else:
        half = 0.12 * reach if reach > 0 else 0.1
    P = _view_axes(*view)
    boxes = np.stack([_box(p[0], half) for p in poses])
    notes = _corner_notes(data, idx)
    allp = np.concatenate([origins.reshape(-1, 3), xd, x, boxes.reshape(-1, 3)]) @ P.T
    margin = 0.05 * float(np.ptp(allp, axis=0).max() or 1.0)
    cv = _Canvas(allp.min(axis=0) - margin, allp.max(axis=0) + margin, size * _SUPER)
    images = []
    for j, k in enumerate(idx):
        img = Image.new("RGB", (cv.size, cv.size), "white")
        g = ImageDraw.Draw(img)
        w = _SUPER
        g.line(cv.px(xd @ P.T), fill=(150, 150, 150), width=w)
        if k > 0:
            g.line(cv.px(x[: k + 1] @ P.T), fill=(214, 39, 40), width=w)
        for edge in boxes[j]:
            g.line(cv.px(edge @ P.T), fill=(31, 119, 180), width=w)
        for i, parent in enumerate(robot.parents, start=1):
            g.line(cv.px(origins[j, [parent, i]] @ P.T), fill=(20, 20, 20), width=3 * w)
        for p in cv.px(origins[j] @ P.T):
            r = 2.0 * w
            g.ellipse((p[0] - r, p[1] - r, p[0] + r, p[1] + r), fill=(255, 127, 14))
        g.text((4 * w, 4 * w), f"t = {float(t[k]):5.2f} s", fill=(0, 0, 0), font_size=11 * w)
        for line, text in enumerate(notes[j]):
            g.text((4 * w, (18 + 13 * line) * w), text, fill=(0, 0, 0), font_size=10 * w)
        images.append(img.resize((size, size), Image.Resampling.LANCZOS))
    return _save_gif(path, images, fps)


def _corner_notes(data: Mapping[str, Array], idx: Array) -> list[list[str]]:
    """Per frame: the base attitude change and, where logged, the wheel speeds or the impulse
    of the base actuators so far."""
    out: list[list[str]] = []
    angle = data.get("base_attitude_angle")
    for k in idx:
        lines = [] if angle is None else [f"base turned {np.degrees(float(angle[k])):.2f} deg"]
        if "wheel_speed" in data:
            speeds = ", ".join(f"{v:.0f}" for v in data["wheel_speed"][k])
            lines.append(f"wheels {speeds} rad/s")
        elif "base_impulse" in data:
            lines.append(f"impulse {float(data['base_impulse'][k]):.1f} N s")
        out.append(lines)
    return out


def write_animation(path: Path, result: Any, **options: Any) -> Path:
    """The animation of a :class:`~spacerobot.simulation.result.SimulationResult`, of either
    kind of robot (the true robot is drawn)."""
    s = result.scenario
    if s.kind == "planar":
        return write_gif(path, s.true_robot, result.data, **options)
    return write_spatial_gif(path, s.true_robot, result.data, **options)
