"""Desired end-effector trajectories, in the plane and in 3-D: vectorised functions of time only.

Every reference returns the desired position and its first three time derivatives at once, so
the compiled simulators can tabulate it on the RK4 stage grid ``t_j = j dt / 2`` before a run.
Planar references (``dim = 2``: :class:`Circle`, :class:`Line`, :class:`PointToPoint`,
:class:`Lissajous`, :class:`CallableReference`) drive planar robots; 3-D ones (``dim = 3``:
:class:`Circle3D`, :class:`Point3D`) drive the tool point of spatial robots. One registry,
:data:`REFERENCES`, maps their names to the classes.

Glossary
--------
x_d, xdot_d, xddot_d, xdddot_d : desired end-effector position (m) and its first three time
    derivatives (m/s, m/s^2, m/s^3), each of shape (2,).
c, R, R omega : centre (m), size (m) and speed (m/s) that scale the network inputs into
    [-1, 1] (design notes section 2.3: ``(x - c)/R``, ``(x_d - c)/R``, ``xdot_d/(R omega)``).
dim : 2 for the plane, 3 for space: the last axis of every returned array.
s(tau) : the quintic rest-to-rest time law ``10 tau^3 - 15 tau^4 + 6 tau^5``, tau in [0, 1].

References
----------
Design notes (``docs/design.md``), sections 2.3 and 5.3; Zhang et al. (2015), section 4 ("a circle in the
XY plane with radius 1 m").
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown
from spacerobot._timelaw import blend
from spacerobot._validate import (
    called,
    finite,
    numbers,
    plain,
    positive,
    result,
    set_field,
    times,
)
from spacerobot.engines import engine_for

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = [
    "REFERENCES",
    "CallableReference",
    "Circle",
    "Circle3D",
    "Line",
    "Lissajous",
    "Point3D",
    "PointToPoint",
    "Reference",
]

Array = NDArray[np.float64]
Scale = tuple[Array, float, float]

#: Smallest size (m) and speed (m/s) a reference reports in ``scale``.
SCALE_FLOOR = 1e-3


class Reference(abc.ABC):
    """A desired end-effector trajectory ``t -> [x_d, xdot_d, xddot_d, xdddot_d]``.

    Subclasses are frozen dataclasses in SI units; ``name`` is their registry key and ``dim``
    the dimension of their positions (2: planar robots, 3: the tool point of spatial robots).
    """

    name: ClassVar[str]
    dim: ClassVar[int] = 2

    @abc.abstractmethod
    def evaluate(self, t: ArrayLike) -> Array:
        """The desired position and its first three time derivatives.

        Parameters
        ----------
        t : float or array_like, shape (T,)
            Times in s.

        Returns
        -------
        ndarray, shape (T, 4, dim), or (4, dim) for a scalar ``t``
            ``[x_d, xdot_d, xddot_d, xdddot_d]`` in m, m/s, m/s^2 and m/s^3.
        """

    @property
    @abc.abstractmethod
    def scale(self) -> Scale:
        """``(c, R, R omega)``: centre (dim,) in m, size in m and speed in m/s, each size > 0.

        The network inputs are ``(x - c)/R``, ``(x_d - c)/R`` and ``xdot_d/(R omega)``
        (design notes section 2.3). Sizes and speeds are floored at ``SCALE_FLOOR``.
        """

    @abc.abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain numbers, with the registry name under ``'type'``."""


@final
@dataclasses.dataclass(frozen=True)
class Circle(Reference):
    """Uniform circular motion, counter-clockwise for ``omega > 0``.

    ``x_d = c + R [cos(omega t + phi0), sin(omega t + phi0)]``, with exact derivatives
    (``xdddot_d = -omega^2 xdot_d``).

    Parameters
    ----------
    centre : tuple of float, length 2
        c, the circle centre in m. Design notes section 5.3: the nominal system CoM.
    radius : float, optional
        R > 0, in m. Paper: 1.
    omega : float, optional
        omega, angular rate in rad/s (negative: clockwise). Design notes section 5.3: 2 pi / 10.
    phase : float, optional
        phi0, the angle of ``x_d(0) - c`` in rad. Design notes section 5.3: 1.4283662.

    Raises
    ------
    ValueError
        For a non-positive radius, a non-finite number or a centre not of length 2; the message
        names the field.
    """

    centre: tuple[float, float]
    radius: float = 1.0
    omega: float = 2 * math.pi / 10
    phase: float = 0.0
    name: ClassVar[str] = "circle"

    def __post_init__(self) -> None:
        set_field(self, "centre", _point("centre", self.centre))
        set_field(self, "radius", positive("radius", self.radius))
        set_field(self, "omega", finite("omega", self.omega))
        set_field(self, "phase", finite("phase", self.phase))

    @classmethod
    def paper(cls, robot: PlanarRobot | None = None, q0: ArrayLike | None = None) -> Circle:
        """The spec's default circle: centred on the nominal CoM, through-radial start error.

        Parameters
        ----------
        robot : PlanarRobot, optional
            The nominal model; ``paper2015()`` if None.
        q0 : array_like, shape (3+n,), optional
            The initial configuration; default the paper's, :data:`spacerobot.PAPER_Q0`
            (design notes section 5.3: ``[0, 0, 0, pi/4, 2 pi/3]``).

        Returns
        -------
        Circle
            R = 1 m, omega = 2 pi / 10 rad/s, c = r_G(q0) = [0.1161114, 0.0937601] and
            phi0 = atan2(x(q0) - c) = 1.4283662 rad for the paper's robot.

        References
        ----------
        Design notes (``docs/design.md``), section 5.3.
        """
        import spacerobot

        robot = spacerobot.paper2015() if robot is None else robot
        q0 = spacerobot.PAPER_Q0 if q0 is None else q0
        engine = engine_for(robot)
        if engine.KIND != "planar":
            raise ValueError("robot: the paper circle is planar; use Circle3D for a spatial robot")
        kinematics = engine.closed_form  # compiles nothing
        c = kinematics.center_of_mass(robot, q0)
        d = kinematics.frame_pose(robot, q0)[:2, 3] - c
        phase = math.atan2(float(d[1]), float(d[0]))
        return cls(centre=(float(c[0]), float(c[1])), phase=phase)

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        th = self.omega * ts + self.phase
        u = np.stack([np.cos(th), np.sin(th)], axis=-1)
        v = np.stack([-np.sin(th), np.cos(th)], axis=-1)
        R, w = self.radius, self.omega
        out = np.stack([R * u, R * w * v, -R * w**2 * u, -R * w**3 * v], axis=1)
        out[:, 0] += np.asarray(self.centre)
        return result(out, scalar)

    @property
    def scale(self) -> Scale:
        """``(c, R, R |omega|)``, the speed floored at ``SCALE_FLOOR``."""
        speed = max(self.radius * abs(self.omega), SCALE_FLOOR)
        return np.array(self.centre), self.radius, speed

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'circle', 'centre': [cx, cy], 'radius', 'omega', 'phase'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class Line(Reference):
    """A straight rest-to-rest move with the quintic time law s(tau).

    ``x_d = p0 + s((t - t0)/D) (p1 - p0)``: held at p0 before t0 and at p1 after ``t0 + D``.
    Velocity and acceleration vanish at both ends; the jerk is that of the motion on the
    half-open interval ``[t0, t0 + D)`` and zero outside it.

    Parameters
    ----------
    start, end : tuple of float, length 2
        p0 and p1, in m.
    duration : float
        D > 0, the time of the move in s.
    t_start : float, optional
        t0, when the move begins, in s.

    Raises
    ------
    ValueError
        For a non-positive duration, a non-finite number or a point not of length 2; the
        message names the field.
    """

    start: tuple[float, float]
    end: tuple[float, float]
    duration: float
    t_start: float = 0.0
    name: ClassVar[str] = "line"

    def __post_init__(self) -> None:
        set_field(self, "start", _point("start", self.start))
        set_field(self, "end", _point("end", self.end))
        set_field(self, "duration", positive("duration", self.duration))
        set_field(self, "t_start", finite("t_start", self.t_start))

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        p0 = np.broadcast_to(np.asarray(self.start), (ts.size, 2))
        p1 = np.broadcast_to(np.asarray(self.end), (ts.size, 2))
        out = blend(p0, p1, (ts - self.t_start) / self.duration, self.duration)
        return result(out, scalar)

    @property
    def scale(self) -> Scale:
        """Midpoint, larger half-side of the bounding box, peak velocity component."""
        return _polyline_scale(np.array([self.start, self.end]), self.duration)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'line', 'start', 'end', 'duration', 't_start'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class PointToPoint(Reference):
    """Quintic rest-to-rest segments through successive waypoints.

    Segment k (from waypoint k to k+1) starts at ``k (T_s + T_w)`` and lasts ``T_s``; the
    reference then dwells ``T_w`` at waypoint k+1. It holds the first waypoint before t = 0
    and the last one after the final segment.

    Parameters
    ----------
    waypoints : tuple of (float, float), at least 2
        The points visited in order, in m.
    segment_time : float
        T_s > 0, the duration of each move in s.
    dwell : float, optional
        T_w >= 0, the rest at each reached waypoint before the next move, in s.

    Raises
    ------
    ValueError
        For fewer than two waypoints, a waypoint not of length 2, a non-positive segment time,
        a negative dwell or a non-finite number; the message names the field.
    """

    waypoints: tuple[tuple[float, float], ...]
    segment_time: float
    dwell: float = 0.0
    name: ClassVar[str] = "point_to_point"

    def __post_init__(self) -> None:
        set_field(self, "waypoints", _waypoints(self.waypoints))
        set_field(self, "segment_time", positive("segment_time", self.segment_time))
        set_field(self, "dwell", finite("dwell", self.dwell))
        if self.dwell < 0:
            raise ValueError(f"dwell: must be non-negative, got {self.dwell}")

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        P = np.array(self.waypoints)
        period = self.segment_time + self.dwell
        k = np.clip(np.floor(ts / period), 0, len(P) - 2).astype(np.intp)
        tau = (ts - k * period) / self.segment_time
        out = blend(P[k], P[k + 1], tau, self.segment_time)
        return result(out, scalar)

    @property
    def duration(self) -> float:
        """The time at which the last waypoint is reached, in s."""
        n_seg = len(self.waypoints) - 1
        return n_seg * self.segment_time + (n_seg - 1) * self.dwell

    @property
    def scale(self) -> Scale:
        """Bounding-box centre, its larger half-side, peak velocity component."""
        return _polyline_scale(np.array(self.waypoints), self.segment_time)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'point_to_point', 'waypoints': [[x, y], ...], 'segment_time', 'dwell'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class Lissajous(Reference):
    """A Lissajous figure ``x = cx + ax sin(wx t + px)``, ``y = cy + ay sin(wy t + py)``.

    With the default phases and ``wx = wy`` it is an ellipse traced counter-clockwise.

    Parameters
    ----------
    centre : tuple of float, length 2
        (cx, cy), in m.
    amplitude : tuple of float, length 2
        (ax, ay) >= 0, in m.
    frequency : tuple of float, length 2
        (wx, wy), in rad/s.
    phase : tuple of float, length 2, optional
        (px, py), in rad.

    Raises
    ------
    ValueError
        For a negative amplitude, a non-finite number or a pair not of length 2; the message
        names the field.
    """

    centre: tuple[float, float]
    amplitude: tuple[float, float]
    frequency: tuple[float, float]
    phase: tuple[float, float] = (math.pi / 2, 0.0)
    name: ClassVar[str] = "lissajous"

    def __post_init__(self) -> None:
        for field in ("centre", "amplitude", "frequency", "phase"):
            set_field(self, field, _point(field, getattr(self, field)))
        if min(self.amplitude) < 0:
            raise ValueError(f"amplitude: must be non-negative, got {self.amplitude}")

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        a, w = np.asarray(self.amplitude), np.asarray(self.frequency)
        th = ts[:, None] * w + np.asarray(self.phase)
        sn, cs = np.sin(th), np.cos(th)
        out = np.stack([a * sn, a * w * cs, -a * w**2 * sn, -a * w**3 * cs], axis=1)
        out[:, 0] += np.asarray(self.centre)
        return result(out, scalar)

    @property
    def scale(self) -> Scale:
        """``(c, max a_i, max a_i |w_i|)``, floored at ``SCALE_FLOOR``."""
        a, w = np.asarray(self.amplitude), np.abs(self.frequency)
        size = max(float(a.max()), SCALE_FLOOR)
        return np.array(self.centre), size, max(float((a * w).max()), SCALE_FLOOR)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'lissajous', 'centre', 'amplitude', 'frequency', 'phase'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True, init=False)
class CallableReference(Reference):
    """A user function ``fn(t) -> [x_d, xdot_d, xddot_d, xdddot_d]`` of shape (4, 2).

    ``evaluate`` calls ``fn`` once per time and checks each value's shape and finiteness. The
    derivatives are taken as given: keep them consistent with the position.

    Parameters
    ----------
    fn : callable ``(float) -> array_like, shape (4, 2)``
        The trajectory, in m, m/s, m/s^2, m/s^3.
    scale : tuple ``(centre, R, speed)``
        Centre (length 2, m), size R > 0 (m) and speed > 0 (m/s) for the network inputs.

    Raises
    ------
    ValueError
        From the constructor for a non-callable ``fn`` (naming 'fn') or a bad ``scale``
        (naming 'scale'); from ``evaluate`` naming 'reference' when ``fn`` returns a value of
        the wrong shape or a non-finite one.
    """

    fn: Callable[[float], ArrayLike]
    centre: tuple[float, float]
    size: float
    speed: float
    name: ClassVar[str] = "callable"

    def __init__(
        self, fn: Callable[[float], ArrayLike], scale: tuple[ArrayLike, float, float]
    ) -> None:
        if not callable(fn):
            raise ValueError(f"fn: expected a callable, got {shown(fn)}")
        try:
            centre, size, speed = scale
        except (TypeError, ValueError):
            raise ValueError(f"scale: expected (centre, R, speed), got {shown(scale)}") from None
        set_field(self, "fn", fn)
        set_field(self, "centre", _point("scale centre", centre))
        set_field(self, "size", positive("scale R", size))
        set_field(self, "speed", positive("scale speed", speed))

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        calls = [called("reference", self.fn, float(ti), (4, 2)) for ti in ts]
        out = np.stack(calls) if ts.size else np.empty((0, 4, 2))
        return result(out, scalar)

    @property
    def scale(self) -> Scale:
        """The ``(centre, R, speed)`` given to the constructor."""
        return np.array(self.centre), self.size, self.speed

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'callable', 'fn': qualified name, 'scale': [[cx, cy], R, speed]}``."""
        fn_name = getattr(self.fn, "__qualname__", repr(self.fn))
        return {
            "type": self.name,
            "fn": fn_name,
            "scale": [list(self.centre), self.size, self.speed],
        }


# --------------------------------------------------------------------------- 3-D references


@final
@dataclasses.dataclass(frozen=True)
class Circle3D(Reference):
    """Uniform circular motion in a plane of any orientation, for a spatial robot's tool.

    ``x_d = c + R (cos(omega t + phi0) u + sin(omega t + phi0) w)``, ``w = n x u``, with exact
    derivatives (``xdddot_d = -omega^2 xdot_d``): counter-clockwise about the normal n for
    omega > 0.

    Parameters
    ----------
    centre : tuple of 3 floats
        c, m.
    radius : float
        R > 0, m.
    normal : tuple of 3 floats
        n, the plane's normal (normalised here).
    omega : float
        Angular rate, rad/s.
    phase : float
        phi0, rad: ``x_d(0) = c + R (cos phi0 u + sin phi0 w)``.
    axis : tuple of 3 floats, optional
        Direction whose projection on the plane is u (phi0 = 0); default world x, or world y
        when n is within 30 degrees of x.
    """

    centre: tuple[float, float, float]
    radius: float = 0.15
    normal: tuple[float, float, float] = (1.0, 0.0, 0.0)
    omega: float = 2 * math.pi / 5
    phase: float = 0.0
    axis: tuple[float, float, float] | None = None
    name: ClassVar[str] = "circle3d"
    dim: ClassVar[int] = 3

    def __post_init__(self) -> None:
        set_field(self, "centre", _vec3("reference.centre", self.centre))
        set_field(self, "radius", positive("reference.radius", self.radius))
        set_field(self, "omega", finite("reference.omega", self.omega))
        set_field(self, "phase", finite("reference.phase", self.phase))
        nrm = np.array(_vec3("reference.normal", self.normal))
        if np.linalg.norm(nrm) < 1e-12:
            raise ValueError("reference.normal: must not be zero")
        set_field(self, "normal", _vec3("reference.normal", nrm / np.linalg.norm(nrm)))
        if self.axis is not None:
            set_field(self, "axis", _vec3("reference.axis", self.axis))
        if np.linalg.norm(self._frame()[0]) < 1e-9:
            raise ValueError("reference.axis: must not be parallel to the normal")

    def _frame(self) -> tuple[Array, Array]:
        n = np.array(self.normal)
        a = np.array(
            self.axis
            if self.axis is not None
            else ((1.0, 0.0, 0.0) if abs(n[0]) < math.cos(math.pi / 6) else (0.0, 1.0, 0.0))
        )
        u = a - np.dot(a, n) * n
        nu = np.linalg.norm(u)
        u = u / nu if nu > 1e-9 else u
        return u, np.cross(n, u)

    @property
    def in_plane_axes(self) -> tuple[Array, Array]:
        """(u, w), the orthonormal in-plane axes (each (3,))."""
        return self._frame()

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        u, w = self._frame()
        ang = self.omega * ts + self.phase
        c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
        R, om = self.radius, self.omega
        out = np.empty((ts.size, 4, 3))
        out[:, 0] = np.array(self.centre) + R * (c * u + s * w)
        out[:, 1] = R * om * (-s * u + c * w)
        out[:, 2] = -R * om**2 * (c * u + s * w)
        out[:, 3] = -(om**2) * out[:, 1]
        return result(out, scalar)

    @property
    def scale(self) -> Scale:
        """``(c, R, R |omega|)``, the speed floored at ``SCALE_FLOOR``."""
        return np.array(self.centre), self.radius, max(abs(self.radius * self.omega), SCALE_FLOOR)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'circle3d', 'centre', 'radius', 'normal', 'omega', 'phase'[, 'axis']}``."""
        d = plain(self)
        if d.get("axis") is None:
            d.pop("axis", None)
        return d


@final
@dataclasses.dataclass(frozen=True)
class Point3D(Reference):
    """A fixed desired tool position (set-point regulation) for a spatial robot.

    Parameters
    ----------
    position : tuple of 3 floats
        x_d, m.
    size : float
        R of the network input scaling, m.
    """

    position: tuple[float, float, float]
    size: float = 0.2
    name: ClassVar[str] = "point3d"
    dim: ClassVar[int] = 3

    def __post_init__(self) -> None:
        set_field(self, "position", _vec3("reference.position", self.position))
        set_field(self, "size", positive("reference.size", self.size))

    def evaluate(self, t: ArrayLike) -> Array:
        ts, scalar = times(t)
        out = np.zeros((ts.size, 4, 3))
        out[:, 0] = self.position
        return result(out, scalar)

    @property
    def scale(self) -> Scale:
        """``(x_d, size, size)``."""
        return np.array(self.position), self.size, self.size

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'point3d', 'position': [x, y, z], 'size'}``."""
        return plain(self)


#: Registry: name -> reference class (``REFERENCES[d["type"]]``), planar and 3-D.
REFERENCES: dict[str, type[Reference]] = {
    cls.name: cls
    for cls in (Circle, Line, PointToPoint, Lissajous, CallableReference, Circle3D, Point3D)
}


def _polyline_scale(points: Array, segment_time: float) -> Scale:
    """Scale of quintic moves between ``points`` (K, 2), each lasting ``segment_time``."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    size = max(float((hi - lo).max()) / 2, SCALE_FLOOR)
    step = float(np.abs(np.diff(points, axis=0)).max())
    speed = max(1.875 * step / segment_time, SCALE_FLOOR)  # max s'(tau) = s'(1/2) = 15/8
    return (lo + hi) / 2, size, speed


def _point(field: str, value: Any) -> tuple[float, float]:
    x, y = numbers(field, value, 2)
    return x, y


def _vec3(field: str, value: Any) -> tuple[float, float, float]:
    x, y, z = numbers(field, value, 3)
    return x, y, z


def _waypoints(value: Any) -> tuple[tuple[float, float], ...]:
    try:
        points = tuple(_point(f"waypoints[{i}]", p) for i, p in enumerate(value))
    except TypeError:
        raise ValueError(f"waypoints: expected a sequence of (x, y), got {shown(value)}") from None
    if len(points) < 2:
        raise ValueError(f"waypoints: need at least two points, got {len(points)}")
    return points
