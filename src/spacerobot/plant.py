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
Design notes (``docs/design.md``), sections 1.5, 1.6 and 1.10.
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
        quaternion drift). Both: ``base_actuation`` (a :class:`~spacerobot.BaseWrench`,
        :class:`~spacerobot.ReactionWheels` or :class:`~spacerobot.Thrusters`; default none:
        the free-floating base), its ``base_command`` (the wrench in base axes, the wheels'
        motor torques or the thrusters' forces: a constant, or ``command(t, q, qd,
        wheel_speeds)``, limits applied; default zero) and ``wheel_speeds0`` (the wheels'
        speeds relative to the base at the start, rad/s; default zero). With a base
        actuation the plant runs RK4, the kernel of the closed loop at every stage.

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
    actuation = options.pop("base_actuation", None)
    command = options.pop("base_command", None)
    wheel_speeds0 = options.pop("wheel_speeds0", None)
    if actuation is not None and actuation.name != "free_floating":
        return _simulate_actuated(
            robot, tau, actuation, command, wheel_speeds0, q0=q0, qd_m0=qd_m0, qd0=qd0,
            t_final=t_final, dt=dt, log_every=log_every, **options,
        )  # fmt: skip
    for name, value in (("base_command", command), ("wheel_speeds0", wheel_speeds0)):
        if value is not None:
            raise ValueError(f"{name}: give base_actuation (a wrench, wheels or thrusters) too")
    return engine_for(robot).simulate_plant(
        robot, tau, q0=q0, qd_m0=qd_m0, qd0=qd0, t_final=t_final, dt=dt, log_every=log_every,
        **options,
    )  # fmt: skip


def _command_size(robot: Any, actuation: Any) -> int:
    if actuation.name == "wrench":
        return 6 if engine_for(robot).KIND == "spatial" else 3
    return int(actuation.count)


def _simulate_actuated(
    robot: Any,
    tau: ArrayLike | TorqueFunction | None,
    actuation: Any,
    command: Any,
    wheel_speeds0: ArrayLike | None,
    *,
    q0: ArrayLike,
    qd_m0: ArrayLike | None,
    qd0: ArrayLike | None,
    t_final: float,
    dt: float,
    log_every: int,
    **options: Any,
) -> PlantResult:
    """The open-loop plant with a base actuation under a command (``base_command``: constant
    or ``command(t, q, qd, wheel_speeds)``), by classic RK4 on ``[q, qd, wheel speeds]``; each
    stage calls the engine's ``base_actuated_dynamics`` (the closed loop's kernel)."""
    from spacerobot.actuation import ACTUATIONS, ReactionWheels
    from spacerobot.simulation.result import PlantResult

    if not isinstance(actuation, tuple(ACTUATIONS.values())):
        raise ValueError(f"base_actuation: expected BaseWrench, ReactionWheels or Thrusters, got "
                         f"{shown(actuation)}")  # fmt: skip
    eng = engine_for(robot)
    spatial = eng.KIND == "spatial"
    unknown = sorted(set(options) - ({"renormalize"} if spatial else {"method"}))
    if unknown or options.get("method", "rk4") != "rk4":
        raise ValueError(f"{(unknown or ['method'])[0]}: with base_actuation the plant runs RK4 "
                         "and takes no other option")  # fmt: skip
    renormalize = bool(options.get("renormalize", True))
    steps = sample_steps(t_final, dt, log_every)
    first = eng.simulate_plant(robot, None, q0=q0, qd_m0=qd_m0, qd0=qd0, t_final=dt, dt=dt)
    q, qd = first.q[0].copy(), first.qd[0].copy()
    nq, nv, n = q.size, qd.size, robot.n_joints
    k = actuation.count if isinstance(actuation, ReactionWheels) else 0
    speeds = np.zeros(k) if wheel_speeds0 is None else np.asarray(wheel_speeds0, dtype=float)
    if speeds.shape != (k,):
        raise ValueError(f"wheel_speeds0: expected {k} wheel speeds, got shape {speeds.shape}")
    size = _command_size(robot, actuation)

    def inputs(t: float, x: Array) -> tuple[Array, Array]:
        qq, vv, ss = x[:nq], x[nq : nq + nv], x[nq + nv :]
        u = np.zeros(n) if tau is None else tau(t, qq, vv) if callable(tau) else tau
        c = command(t, qq, vv, ss) if callable(command) else command
        u = np.asarray(u, dtype=np.float64)
        c = np.zeros(size) if c is None else np.asarray(c, dtype=np.float64)
        if u.shape != (n,):
            raise ValueError(f"tau: expected shape ({n},), got {u.shape}")
        if c.shape != (size,):
            raise ValueError(f"base_command: expected shape ({size},), got {c.shape}")
        return u, c

    def rate(t: float, x: Array) -> tuple[Array, Array, Array]:
        u, c = inputs(t, x)
        qq, vv, ss = x[:nq], x[nq : nq + nv], x[nq + nv :]
        acc, wacc, w = eng.base_actuated_dynamics(
            robot, actuation, qq, vv, u, c, wheel_speeds=ss if k else None
        )
        dq = eng.configuration_derivative(robot, qq, vv)
        return np.concatenate([dq, acc, wacc]), u, w

    x = np.concatenate([q, qd, speeds])
    X = np.empty((steps.size, x.size))
    U = np.empty((steps.size, n))
    W = np.empty((steps.size, 6 if spatial else 3))
    j, h, status, done = 0, float(dt), 0, int(steps[-1])
    for step in range(int(steps[-1]) + 1):
        t = step * h
        k1, u, w = rate(t, x)
        if step == steps[j]:
            X[j], U[j], W[j], j = x, u, w, j + 1
        if step == steps[-1]:
            break
        k2 = rate(t + 0.5 * h, x + 0.5 * h * k1)[0]
        k3 = rate(t + 0.5 * h, x + 0.5 * h * k2)[0]
        k4 = rate(t + h, x + h * k3)[0]
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if spatial and renormalize:
            x[3:7] /= np.linalg.norm(x[3:7])
        if not np.all(np.isfinite(x)):
            status, done = -1, step
            break
    X, U, W = X[:j], U[:j], W[:j]
    Q, V, S = X[:, :nq], X[:, nq : nq + nv], X[:, nq + nv :]
    P, L = eng.momentum(robot, Q, V, wheels=actuation if k else None, wheel_speeds=S if k else None)
    message = "reached t_final" if status == 0 else f"non-finite state after t = {done * h:.9g} s"
    return PlantResult(
        t=steps[:j].astype(np.float64) * h, q=Q, qd=V, tau=U, linear_momentum=P,
        angular_momentum=L, center_of_mass=eng.center_of_mass(robot, Q),
        kinetic_energy=eng.kinetic_energy(robot, Q, V), total_mass=robot.total_mass,
        status=status, message=message, nfev=4 * done,
        quaternion_norm=np.linalg.norm(Q[:, 3:7], axis=1) if spatial else None,
        wheel_speeds=S.copy() if k else None, base_wrench=W,
    )  # fmt: skip
