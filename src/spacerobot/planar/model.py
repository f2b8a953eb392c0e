"""Planar free-floating robot model: parameters as frozen data.

A rigid base (body 0) carries a serial chain of ``n`` revolute links (bodies 1..n) in the plane.
Conventions follow the design notes (``docs/design.md``), section 1 (Umetani-Yoshida / Xu convention):

Glossary
--------
m_i, I_i : mass (kg) and inertia about the body's own CoM (kg m^2), i = 0 (base) .. n.
a_i      : distance from joint i to the CoM of link i (m), i = 1..n.
b_i      : distance from the CoM of link i to joint i+1, or to the end-effector for i = n (m).
b0       : distance from the base CoM to joint 1, along the base body x-axis (m).
alpha    : mounting angle of joint 1: link 1 points along ``theta0 + alpha + q1`` (rad).

References
----------
Zhang, Wang, Wei & Xiao (2015), Table 1; design notes (``docs/design.md``) section 1.1.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from spacerobot._errors import shown
from spacerobot._validate import number

__all__ = ["PAPER_Q0", "PlanarRobot", "paper2015", "planar_robot"]

PAPER_Q0 = (0.0, 0.0, 0.0, math.pi / 4, 2 * math.pi / 3)
"""The paper robot's start ``[x0, y0, theta0, q1, q2]`` (m, rad; design notes section 5.3)."""


@dataclasses.dataclass(frozen=True)
class PlanarRobot:
    """Parameters of a planar free-floating robot (SI units).

    Parameters
    ----------
    base_mass : float
        m0, base (spacecraft) mass in kg. Table 1: 40.
    base_inertia : float
        I0, base inertia about its CoM in kg m^2. Table 1: 6.667.
    b0 : float
        Base CoM to joint 1 along the base x-axis, in m. Spec decision: 0.5.
    link_masses : tuple of float, length n
        m_i, link masses in kg. Table 1: (3, 4).
    link_inertias : tuple of float, length n
        I_i, link inertias about their CoMs in kg m^2. Table 1: (0.25, 0.333).
    a : tuple of float, length n
        a_i, joint i to CoM of link i, in m. Table 1: (0.5, 0.5).
    b : tuple of float, length n
        b_i, CoM of link i to joint i+1 (the end-effector for i = n), in m. Table 1: (0.5, 0.5).
    mount_angle : float, optional
        alpha, angle of joint 1's zero direction from the base x-axis, in rad. Default 0.
    name : str, optional
        A label used in reports.

    Raises
    ------
    ValueError
        For a non-positive mass or inertia, a negative length, a zero-length link, mismatched
        sequence lengths, or a non-finite number; the message names the field.
    """

    base_mass: float
    base_inertia: float
    b0: float
    link_masses: tuple[float, ...]
    link_inertias: tuple[float, ...]
    a: tuple[float, ...]
    b: tuple[float, ...]
    mount_angle: float = 0.0
    name: str = "planar"

    #: The engine that runs this robot (:func:`spacerobot.engines.engine_for`).
    ENGINE: ClassVar[str] = "spacerobot.planar"

    def __post_init__(self) -> None:
        for field in ("link_masses", "link_inertias", "a", "b"):
            object.__setattr__(self, field, _as_tuple(field, getattr(self, field)))
        for field in ("base_mass", "base_inertia", "b0", "mount_angle"):
            object.__setattr__(self, field, _as_float(field, getattr(self, field)))
        _validate(self)
        object.__setattr__(self, "_packed", _pack(self))
        object.__setattr__(self, "_n", len(self.link_masses))

    @property
    def n_joints(self) -> int:
        """n, the number of revolute joints."""
        n: int = self._n  # type: ignore[attr-defined]
        return n

    @property
    def n_bodies(self) -> int:
        """n + 1, the number of rigid bodies (base included)."""
        n: int = self._n  # type: ignore[attr-defined]
        return n + 1

    @property
    def n_coordinates(self) -> int:
        """3 + n, the number of generalized coordinates ``[x0, y0, theta0, q1..qn]``."""
        n: int = self._n  # type: ignore[attr-defined]
        return 3 + n

    @property
    def total_mass(self) -> float:
        """M, the total mass in kg."""
        return self.base_mass + sum(self.link_masses)

    @property
    def link_lengths(self) -> tuple[float, ...]:
        """L_i = a_i + b_i, in m."""
        return tuple(ai + bi for ai, bi in zip(self.a, self.b, strict=True))

    @property
    def packed(self) -> NDArray[np.float64]:
        """The parameters as one read-only float64 array, the compiled kernels' input.

        Layout: ``[b0, alpha, m0..mn, I0..In, a1..an, b1..bn]`` (length 4 n + 4).
        """
        packed: NDArray[np.float64] = self._packed  # type: ignore[attr-defined]
        return packed

    def scaled(
        self, mass_factors: Sequence[float], inertia_factors: Sequence[float]
    ) -> PlanarRobot:
        """A copy with each body's mass and inertia multiplied by a factor (base first).

        Parameters
        ----------
        mass_factors, inertia_factors : sequence of float, length n + 1
            Factors for bodies 0..n.
        """
        n = self.n_joints
        if len(mass_factors) != n + 1 or len(inertia_factors) != n + 1:
            raise ValueError(f"mass_factors and inertia_factors need {n + 1} entries (base first)")
        return dataclasses.replace(
            self,
            base_mass=self.base_mass * mass_factors[0],
            base_inertia=self.base_inertia * inertia_factors[0],
            link_masses=tuple(
                m * f for m, f in zip(self.link_masses, mass_factors[1:], strict=True)
            ),
            link_inertias=tuple(
                i * f for i, f in zip(self.link_inertias, inertia_factors[1:], strict=True)
            ),
        )

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain numbers (for TOML, JSON and reports)."""
        d = dataclasses.asdict(self)
        for key in ("link_masses", "link_inertias", "a", "b"):
            d[key] = list(d[key])
        return d


def _as_tuple(field: str, value: Any) -> tuple[float, ...]:
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{field}: expected a sequence of numbers, got {shown(value)}") from None
    return tuple(number(field, v) for v in items)


def _as_float(field: str, value: Any) -> float:
    return number(field, value)


def _validate(robot: PlanarRobot) -> None:
    n = len(robot.link_masses)
    if n < 1:
        raise ValueError("link_masses: the chain needs at least one link (n >= 1)")
    for field in ("link_inertias", "a", "b"):
        if len(getattr(robot, field)) != n:
            raise ValueError(
                f"{field}: has {len(getattr(robot, field))} entries but link_masses has {n}; "
                "give one value per link"
            )
    scalars = {f: getattr(robot, f) for f in ("base_mass", "base_inertia", "b0", "mount_angle")}
    for field, value in scalars.items():
        if not math.isfinite(value):
            raise ValueError(f"{field}: must be finite, got {value}")
    for field in ("link_masses", "link_inertias", "a", "b"):
        for i, v in enumerate(getattr(robot, field)):
            if not math.isfinite(v):
                raise ValueError(f"{field}[{i}]: must be finite, got {v}")
    for field in ("base_mass", "base_inertia"):
        if scalars[field] <= 0:
            raise ValueError(f"{field}: must be positive, got {scalars[field]}")
    for field in ("link_masses", "link_inertias"):
        for i, v in enumerate(getattr(robot, field)):
            if v <= 0:
                raise ValueError(f"{field}[{i}]: must be positive, got {v}")
    if robot.b0 < 0:
        raise ValueError(f"b0: must be non-negative, got {robot.b0}")
    for field in ("a", "b"):
        for i, v in enumerate(getattr(robot, field)):
            if v < 0:
                raise ValueError(f"{field}[{i}]: must be non-negative, got {v}")
    for i, (ai, bi) in enumerate(zip(robot.a, robot.b, strict=True)):
        if ai + bi <= 0:
            raise ValueError(
                f"a[{i}] + b[{i}]: link {i + 1} has zero length; give a positive a or b"
            )


def _pack(robot: PlanarRobot) -> NDArray[np.float64]:
    packed = np.array(
        [
            robot.b0,
            robot.mount_angle,
            robot.base_mass,
            *robot.link_masses,
            robot.base_inertia,
            *robot.link_inertias,
            *robot.a,
            *robot.b,
        ],
        dtype=np.float64,
    )
    packed.setflags(write=False)
    return packed


def planar_robot(
    base_mass: float,
    base_inertia: float,
    b0: float,
    link_masses: Sequence[float],
    link_inertias: Sequence[float],
    a: Sequence[float],
    b: Sequence[float],
    *,
    mount_angle: float = 0.0,
    name: str = "planar",
) -> PlanarRobot:
    """Build a planar free-floating robot from plain numbers (SI units).

    Parameters
    ----------
    base_mass, base_inertia : float
        m0 (kg) and I0 about the base CoM (kg m^2).
    b0 : float
        Base CoM to joint 1 along the base x-axis (m).
    link_masses, link_inertias, a, b : sequence of float, length n
        Link masses (kg), inertias about the link CoMs (kg m^2), joint-to-CoM a_i and
        CoM-to-next-joint b_i (m).
    mount_angle : float, optional
        Joint-1 zero direction relative to the base x-axis (rad).
    name : str, optional
        A label.

    Returns
    -------
    PlanarRobot
    """
    return PlanarRobot(
        base_mass=base_mass,
        base_inertia=base_inertia,
        b0=b0,
        link_masses=_as_tuple("link_masses", link_masses),
        link_inertias=_as_tuple("link_inertias", link_inertias),
        a=_as_tuple("a", a),
        b=_as_tuple("b", b),
        mount_angle=mount_angle,
        name=name,
    )


def paper2015() -> PlanarRobot:
    """The two-link robot of Zhang et al. (2015), Table 1, with b0 = 0.5 m (design notes section 1.1).

    Returns
    -------
    PlanarRobot
        m0 = 40 kg, I0 = 6.667 kg m^2, m = (3, 4) kg, I = (0.25, 0.333) kg m^2,
        a = b = (0.5, 0.5) m, b0 = 0.5 m.
    """
    return PlanarRobot(
        base_mass=40.0,
        base_inertia=6.667,
        b0=0.5,
        link_masses=(3.0, 4.0),
        link_inertias=(0.25, 0.333),
        a=(0.5, 0.5),
        b=(0.5, 0.5),
        name="paper2015",
    )
