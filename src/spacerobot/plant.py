"""The open-loop plant of any robot under joint torques: :func:`simulate_plant` and its result.

The free-floating robot (base unactuated) is integrated with fixed-step classic RK4, the torque
evaluated at every stage; planar robots also offer DOP853 (``method = "adaptive"``) as the
accuracy reference, and spatial robots renormalise the base quaternion after every step. The
robot's engine does the work (:func:`spacerobot.engines.engine_for`); both return a
:class:`~spacerobot.simulation.result.PlantResult`.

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

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown
from spacerobot.engines import engine_for

if TYPE_CHECKING:
    from spacerobot.simulation.result import PlantResult

__all__ = ["TorqueFunction", "sample_steps", "simulate_plant"]

Array = NDArray[np.float64]
TorqueFunction = Callable[[float, Array, Array], ArrayLike]
"""``tau(t, q, qd) -> (n,)``: joint torques from time and state (must not modify q, qd)."""

#: Relative tolerance for t_final being a whole number of steps.
STEP_TOL = 1e-9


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
            raise ValueError(f"{name}: must be positive and finite, got {shown(value)}")
    n_steps = round(t_final / dt)
    if n_steps < 1 or abs(n_steps * dt - t_final) > STEP_TOL * t_final:
        raise ValueError(
            f"dt: t_final = {shown(t_final)} is not a whole number of steps of dt = {shown(dt)} "
            f"(within {STEP_TOL:g} relative)"
        )
    if isinstance(log_every, bool) or not isinstance(log_every, int | np.integer) or log_every < 1:
        raise ValueError(f"log_every: expected a positive integer, got {shown(log_every)}")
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
    return engine_for(robot).simulate_plant(
        robot, tau, q0=q0, qd_m0=qd_m0, qd0=qd0, t_final=t_final, dt=dt, log_every=log_every,
        **options,
    )  # fmt: skip
