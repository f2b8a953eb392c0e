"""The closed loop of the CNN L2 controller written plainly: numpy per right-hand side.

A readable reference for :mod:`spacerobot.planar._loop` (and the yardstick of
``bench_closed_loop.py``): the same plant, the same control law (16) with the adaptive laws
(17), (18) and the analytic derivative of the virtual command (option A, spec 2.5), the same
velocity-free network input (spec 2.3) and the same RK4 on the tabulated stage grid, but
every right-hand side is a handful of public ``spacerobot`` dynamics calls and numpy array
expressions. Only what paper case C1 needs is covered: the CNN controller with networks and
the analytic derivative, the velocity-free input map, no torque limit.

Glossary
--------
q, qd        : generalized coordinates and rates (3 + n);  qd_m = qd[3:].
W1, W2       : network weights (L, 2) and (L, n);  Theta: the Chebyshev basis (L,).
J0, M0, c0   : nominal J_G0, M0 = H*, c0 = c* (spec 1.9);  Jd: dJ0/dt along qd.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

import spacerobot as sr
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.planar.engine import prepare
from spacerobot.simulation.scenario import Scenario

Array = NDArray[np.float64]


def _skew(v: Array) -> Array:
    """S(v) = [-v_y, v_x], the planar cross product z x v (last axis)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def body_points(robot: sr.PlanarRobot, q: Array) -> tuple[Array, Array, Array]:
    """Pivots (n+2, 2: base CoM, joints, end-effector), body CoMs (n+1, 2), angles (n+1,)."""
    phi = np.concatenate([[q[2]], q[2] + robot.mount_angle + np.cumsum(q[3:])])
    e = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    lengths = np.concatenate([[robot.b0], np.asarray(robot.link_lengths)])
    pivots = q[:2] + np.concatenate([[[0.0, 0.0]], np.cumsum(lengths[:, None] * e, axis=0)])
    coms = np.concatenate([[q[:2]], pivots[1:-1] + np.asarray(robot.a)[:, None] * e[1:]])
    return pivots, coms, phi


def point_jacobians(pivots: Array, points: Array, bodies: Array) -> Array:
    """Jacobians (k, 2, 3+n) of points fixed on the given bodies (0 = base)."""
    d = pivots.shape[0] + 1
    J = np.zeros((len(points), 2, d))
    J[:, 0, 0] = J[:, 1, 1] = 1.0
    for row, (x, body) in enumerate(zip(points, bodies, strict=True)):
        J[row, :, 2 : 3 + body] = _skew(x - pivots[: body + 1]).T
    return J


def jacobian_rate(robot: sr.PlanarRobot, q: Array, qd: Array) -> Array:
    """dJ*/dt (2, n) along qd from the product rule on J* = J_m - J_b H_b^-1 H_bm (spec 2.5)."""
    n = robot.n_joints
    pivots, coms, _ = body_points(robot, q)
    Jc = point_jacobians(pivots, coms, np.arange(n + 1))  # CoM Jacobians
    Jp = point_jacobians(pivots, pivots, np.minimum(np.arange(n + 2), n))  # pivot Jacobians
    vc, vp = Jc @ qd, Jp @ qd
    dJc = np.zeros_like(Jc)  # d/dt of the columns S(c_i - p_k)
    for i in range(n + 1):
        dJc[i, :, 2 : 3 + i] = _skew(vc[i] - vp[: i + 1]).T
    m = np.array([robot.base_mass, *robot.link_masses])
    dH = np.einsum("i,iak,ial->kl", m, dJc, Jc)
    dH = dH + dH.T  # dH/dt; the angular parts are constant
    H = sr.mass_matrix(robot, q)
    X = np.linalg.solve(H[:3, :3], H[:3, 3:])
    dX = np.linalg.solve(H[:3, :3], dH[:3, 3:] - dH[:3, :3] @ X)
    x, v = pivots[-1], vp[-1]
    Jb = np.column_stack([np.eye(2), _skew(x - pivots[0])])
    dJb = np.column_stack([np.zeros((2, 2)), _skew(v - vp[0])])
    dJm = _skew(v - vp[1 : n + 1]).T
    return dJm - dJb @ X - Jb @ dX


def chebyshev_basis(X: Array, Xd: Array, order: int) -> tuple[Array, Array]:
    """Theta = [1, T_1..T_N (x_1), ..] and its rate, T_{k+1} = 2 x T_k - T_{k-1} (eqs. 5-7)."""
    T = [np.ones_like(X), X]
    dT = [np.zeros_like(X), np.ones_like(X)]
    for _ in range(order - 1):
        T.append(2.0 * X * T[-1] - T[-2])
        dT.append(2.0 * T[-2] + 2.0 * X * dT[-1] - dT[-2])
    theta = np.concatenate([[1.0], np.stack(T[1:], axis=1).ravel()])
    thetad = np.concatenate([[0.0], (np.stack(dT[1:], axis=1) * Xd[:, None]).ravel()])
    return theta, thetad


class NumpyClosedLoop:
    """A C1-like scenario, prepared once (tables on the stage grid, initial state) by the
    simulator's own :func:`~spacerobot.planar.engine.prepare`."""

    def __init__(self, scenario: Scenario) -> None:
        c = scenario.controller
        if not (isinstance(c, CNNL2Controller) and c.networks and c.derivative == "analytic"):
            raise ValueError("controller: the numpy closed loop covers the analytic CNN law only")
        if c.input_map.kind != "velocity_free" or scenario.torque_limit is not None:
            raise ValueError("scenario: velocity-free input map and no torque limit only")
        self.scenario = scenario
        self.controller = c
        self.prep = prepare(scenario)

    def rhs(self, j: int, x: Array) -> Array:
        """dx at the state x and the stage-grid row j."""
        s, p, c = self.scenario, self.prep, self.controller
        n, L = s.robot.n_joints, p.L
        d = 3 + n
        q, qd = x[:d], x[d : 2 * d]
        qd_m = qd[3:]
        W1 = x[2 * d : 2 * d + 2 * L].reshape(L, 2)
        W2 = x[2 * d + 2 * L : 2 * d + (2 + n) * L].reshape(L, n)
        ref = p.ref[j]  # x_d, its rate, acceleration, jerk
        # the plant as measured
        xe = sr.end_effector(s.true_robot, q)
        xdot = sr.end_effector_jacobian(s.true_robot, q) @ qd
        # the nominal reduced model
        J0 = sr.generalized_jacobian(s.robot, q)
        M0 = sr.reduced_inertia(s.robot, q)
        c0 = sr.reduced_nonlinear_terms(s.robot, q, qd_m)
        Jd = jacobian_rate(s.robot, q, qd)
        # network input (velocity-free map) and basis
        X, Xd = self.network_input(q, qd, xe, xdot, ref)
        theta, thetad = chebyshev_basis(X, Xd, c.order)
        # virtual command, eqs. (11) to (16)
        z1 = xe - ref[0]
        v = -c.k1 * z1 + ref[1] - W1.T @ theta
        A = J0 @ J0.T
        w = np.linalg.solve(A, v)
        qbar = J0.T @ w
        z2 = qd_m - qbar
        s_hat = J0 @ qd_m - v
        # adaptive laws (17), (18)
        dW1 = (np.outer(theta, z1) - c.eta1 * (z1 @ z1) * W1) / c.xi1
        dW2 = (np.outer(theta, z2) - c.eta2 * (z2 @ z2) * W2) / c.xi2
        # dqbar/dt exactly (option A)
        vd = -c.k1 * (xdot - ref[1]) + ref[2] - dW1.T @ theta - W1.T @ thetad
        Adot_w = Jd @ (J0.T @ w) + J0 @ (Jd.T @ w)
        qbar_dot = Jd.T @ w + J0.T @ np.linalg.solve(A, vd - Adot_w)
        # control law (16), actuator faults, disturbance, plant
        u = -c.k2 * z2 - J0.T @ z1 - c.rho1 * (J0.T @ s_hat) - W2.T @ theta + qbar_dot
        tau = c0 + M0 @ u
        tau_applied = p.eff[j] * tau + p.bias[j] + p.taud[j]
        qdd = sr.forward_dynamics(s.true_robot, q, qd, tau_applied)
        return np.concatenate([qd, qdd, dW1.ravel(), dW2.ravel()])

    def network_input(
        self, q: Array, qd: Array, xe: Array, xdot: Array, ref: Array
    ) -> tuple[Array, Array]:
        """X and dX/dt of the velocity-free map (spec 2.3): angles, z1, x, x_d, xdot_d."""
        s, ip = self.scenario, self.controller.input_map
        centre, radius, speed = s.reference.scale
        phi = q[2] + s.true_robot.mount_angle + np.cumsum(q[3:])
        om = qd[2] + np.cumsum(qd[3:])
        angles = np.concatenate([q[2:], phi])
        rates = np.concatenate([qd[2:], om])
        X = np.stack([np.cos(angles), np.sin(angles)], axis=1).ravel()
        Xd = np.stack([-np.sin(angles) * rates, np.cos(angles) * rates], axis=1).ravel()
        th = np.tanh((xe - ref[0]) / ip.z1_scale)
        centre = np.asarray(centre if ip.centre is None else ip.centre, dtype=float)
        radius = radius if ip.radius is None else ip.radius
        speed = speed if ip.speed is None else ip.speed
        X = np.concatenate(
            [X, th, (xe - centre) / radius, (ref[0] - centre) / radius, ref[1] / speed]
        )
        Xd = np.concatenate(
            [Xd, (1.0 - th * th) * (xdot - ref[1]) / ip.z1_scale, xdot / radius, ref[1] / radius,
             ref[2] / speed]
        )  # fmt: skip
        return X, Xd

    def run(self, t_final: float) -> Array:
        """RK4 from the scenario's initial state to t_final; returns the final state."""
        p, dt = self.prep, self.scenario.dt
        x = p.x0.copy()
        for k in range(round(t_final / dt)):
            j = 2 * k
            k1 = self.rhs(j, x)
            k2 = self.rhs(j + 1, x + 0.5 * dt * k1)
            k3 = self.rhs(j + 1, x + 0.5 * dt * k2)
            k4 = self.rhs(j + 2, x + dt * k3)
            x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x
