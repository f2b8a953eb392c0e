"""The open-loop plant of any robot under joint torques: :func:`simulate_plant` and its result.

The free-floating robot (base unactuated) is integrated with fixed-step classic RK4, the torque
evaluated at every stage; planar robots also offer DOP853 (``method = "adaptive"``) as the
accuracy reference, and spatial robots renormalise the base quaternion after every step. The
engines do the work (:mod:`spacerobot.planar.plant`, :mod:`spacerobot.spatial.plant`); the
robot's type picks one. Both return a :class:`PlantResult`.

Glossary
--------
q, qd   : generalized coordinates and velocities: planar ``[x0, y0, theta0, q_m]`` and its
          rate; spatial ``[p0, quat0 (x, y, z, w), q_m]`` and ``v = [v0, w0, qd_m]`` (base
          twist in the base frame).
P, L    : linear momentum and angular momentum about the world origin.
r_G, T  : system centre of mass and kinetic energy.

References
----------
Design specification, sections 1.5, 1.6 and 1.10.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.planar.model import PlanarRobot

__all__ = ["PlantResult", "TorqueFunction", "sample_steps", "simulate_plant"]

Array = NDArray[np.float64]
TorqueFunction = Callable[[float, Array, Array], ArrayLike]
"""``tau(t, q, qd) -> (n,)``: joint torques from time and state (must not modify q, qd)."""

#: Relative tolerance for t_final being a whole number of steps.
STEP_TOL = 1e-9


@dataclasses.dataclass(frozen=True, eq=False)
class PlantResult:
    """Time series and invariants of one plant run (read-only arrays, T samples).

    Parameters
    ----------
    t : ndarray, shape (T,)
        Sample times in s: ``k dt`` at every ``log_every``-th step and at the final step.
    q, qd : ndarray, shape (T, nq) and (T, nv)
        Generalized coordinates and velocities (spatial: unit base quaternion; ``qd`` is v).
    tau : ndarray, shape (T, n)
        Joint torques applied at the samples (N m).
    linear_momentum : ndarray, shape (T, 2) or (T, 3)
        P (kg m/s), world frame.
    angular_momentum : ndarray, shape (T,) or (T, 3)
        L_O about the world origin (kg m^2/s).
    center_of_mass : ndarray, shape (T, 2) or (T, 3)
        r_G (m).
    kinetic_energy : ndarray, shape (T,)
        T (J).
    total_mass : float
        M, the robot's mass in kg.
    status : int
        0: reached ``t_final``; -1: stopped early (non-finite state or integrator failure),
        the arrays then end at the last good sample.
    message : str
        What happened, in words.
    nfev : int
        Number of evaluations of the dynamics (right-hand side).
    method : {"rk4", "adaptive"}
        The integrator used.
    quaternion_norm : ndarray, shape (T,), optional
        Spatial robots: ``|quat0|`` of the stored configurations.

    References
    ----------
    Spec sections 1.6 (invariants) and 1.10 (what to monitor).
    """

    t: Array
    q: Array
    qd: Array
    tau: Array
    linear_momentum: Array
    angular_momentum: Array
    center_of_mass: Array
    kinetic_energy: Array
    total_mass: float
    status: int
    message: str
    nfev: int
    method: str = "rk4"
    quaternion_norm: Array | None = None

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @property
    def v(self) -> Array:
        """The generalized velocities, the same array as ``qd``."""
        return self.qd

    @property
    def success(self) -> bool:
        """Whether the run reached ``t_final``."""
        return self.status == 0

    @property
    def center_of_mass_velocity(self) -> Array:
        """``P(0) / M``, the constant CoM velocity of the exact motion (m/s)."""
        out: Array = self.linear_momentum[0] / self.total_mass
        return out

    @property
    def linear_momentum_drift(self) -> float:
        """``max_t |P(t) - P(0)|`` in kg m/s."""
        return float(np.linalg.norm(self.linear_momentum - self.linear_momentum[0], axis=1).max())

    @property
    def angular_momentum_drift(self) -> float:
        """``max_t |L_O(t) - L_O(0)|`` in kg m^2/s."""
        dl = self.angular_momentum - self.angular_momentum[0]
        return float((np.abs(dl) if dl.ndim == 1 else np.linalg.norm(dl, axis=1)).max())

    @property
    def momentum_drift(self) -> float:
        """The larger of :attr:`linear_momentum_drift` (kg m/s) and
        :attr:`angular_momentum_drift` (kg m^2/s): a single pass/fail figure in mixed units."""
        return max(self.linear_momentum_drift, self.angular_momentum_drift)

    @property
    def com_drift(self) -> float:
        """``max_t |r_G(t) - r_G(0) - P(0) t / M|`` in m (zero for the exact dynamics)."""
        line = self.center_of_mass[0] + np.outer(self.t - self.t[0], self.center_of_mass_velocity)
        return float(np.linalg.norm(self.center_of_mass - line, axis=1).max())

    @property
    def energy_drift(self) -> float:
        """``max_t |T(t) - T(0)|`` in J (conserved only when no torque acts)."""
        return float(np.abs(self.kinetic_energy - self.kinetic_energy[0]).max())

    @property
    def quaternion_drift(self) -> float:
        """Spatial robots: ``max_t | |quat0(t)| - 1 |``."""
        if self.quaternion_norm is None:
            raise ValueError("quaternion_drift: a planar robot has no base quaternion")
        return float(np.abs(self.quaternion_norm - 1.0).max())


def sample_steps(t_final: float, dt: float, log_every: int) -> NDArray[np.int64]:
    """Logged step indices: every ``log_every``-th step and the last one.

    Raises
    ------
    ValueError
        For a non-positive step or duration, a duration that is not a whole number of steps
        (within :data:`STEP_TOL`), or a ``log_every`` that is not a positive integer.
    """
    for name, value in (("dt", dt), ("t_final", t_final)):
        if isinstance(value, bool) or not (
            isinstance(value, int | float | np.floating | np.integer)
            and math.isfinite(value)
            and value > 0
        ):
            raise ValueError(f"{name}: must be positive and finite, got {value!r}")
    n_steps = round(t_final / dt)
    if n_steps < 1 or abs(n_steps * dt - t_final) > STEP_TOL * t_final:
        raise ValueError(
            f"dt: t_final = {t_final!r} is not a whole number of steps of dt = {dt!r} "
            f"(within {STEP_TOL:g} relative)"
        )
    if isinstance(log_every, bool) or not isinstance(log_every, int | np.integer) or log_every < 1:
        raise ValueError(f"log_every: expected a positive integer, got {log_every!r}")
    steps = np.arange(0, n_steps + 1, int(log_every), dtype=np.int64)
    return steps if steps[-1] == n_steps else np.append(steps, np.int64(n_steps))


def simulate_plant(
    robot: Any,
    tau: ArrayLike | TorqueFunction | None,
    *,
    q0: ArrayLike,
    qd_m0: ArrayLike | None = None,
    qd0: ArrayLike | None = None,
    t_final: float,
    dt: float = 1e-3,
    log_every: int = 1,
    **options: Any,
) -> PlantResult:
    """Simulate the free-floating robot (base unactuated) under joint torques.

    Parameters
    ----------
    robot : PlanarRobot or SpatialRobot
        The plant parameters.
    tau : None, array_like of shape (n,), or callable
        Joint torques in N m: None for zero, a constant array, or ``tau(t, q, qd) -> (n,)``
        evaluated at every Runge-Kutta stage (it must not modify its arguments).
    q0 : array_like, shape (nq,)
        Initial coordinates (spatial: its quaternion is renormalised).
    qd_m0 : array_like, shape (n,), optional
        Initial joint rates (default zeros) with the zero-momentum base velocity. Not together
        with ``qd0``.
    qd0 : array_like, shape (nv,), optional
        All initial velocities, base included (any momentum).
    t_final : float
        End time in s; a whole number of steps of ``dt`` (1e-9 relative).
    dt : float, optional
        RK4 step in s (default 1e-3).
    log_every : int, optional
        Keep every ``log_every``-th step (the final step is always kept). Default 1.
    **options
        Planar robots: ``method`` ("rk4" or "adaptive", DOP853 at ``rtol``/``atol``, default
        1e-10 and 1e-12). Spatial robots: ``renormalize`` (default True; False shows RK4's
        quaternion drift).

    Returns
    -------
    PlantResult
        A run that meets a non-finite state stops there with ``status = -1`` instead of
        raising.

    Raises
    ------
    ValueError
        For a bad argument; the message names it.
    """
    if isinstance(robot, PlanarRobot):
        from spacerobot.planar import plant as engine
    else:
        from spacerobot.spatial import plant as engine  # type: ignore[no-redef]
    result: PlantResult = engine.simulate_plant(
        robot, tau, q0=q0, qd_m0=qd_m0, qd0=qd0, t_final=t_final, dt=dt, log_every=log_every,
        **options,
    )  # fmt: skip
    return result
