"""The planar robot is a special case of the spatial one: identical numbers, to 1e-10.

:func:`from_planar` turns a :class:`PlanarRobot` into a tree of revolute-z joints. A planar
state ``q = [x0, y0, theta0, q_m]`` is the spatial state ``[x0, y0, 0, 0, 0, sin(theta0/2),
cos(theta0/2), q_m]``. The planar code uses world-frame base rates ``[x0', y0', theta0']``, the
spatial code base-frame ones, so ``v = T(theta0) qd`` with ``T = blkdiag(R(theta0)^T (xy rows),
1 (yaw), I_n)`` placed in the x, y, yaw and joint slots of v. Convention-free quantities (J*,
H*, c*, the joint accelerations) are compared directly, the others through T: ``H_planar =
T^T H T``, ``c_planar = T^T (c + H dT/dt qd)``, ``J_planar = J T``.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sp
import spacerobot as sr

SEEDS = (0, 1, 2)


def spatial_q(q: np.ndarray) -> np.ndarray:
    """The spatial configuration of a planar one."""
    th = q[2]
    return np.concatenate([[q[0], q[1], 0.0, 0.0, 0.0, np.sin(th / 2), np.cos(th / 2)], q[3:]])


def velocity_map(q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
    """T (6+n, 3+n) with v = T qd; with qd given, dT/dt instead."""
    n = q.shape[0] - 3
    c, s = np.cos(q[2]), np.sin(q[2])
    T = np.zeros((6 + n, 3 + n))
    if qd is None:
        T[0, :2] = c, s
        T[1, :2] = -s, c
        T[5, 2] = 1.0
        T[6:, 3:] = np.eye(n)
    else:
        T[0, :2] = -s * qd[2], c * qd[2]
        T[1, :2] = -c * qd[2], -s * qd[2]
    return T


@pytest.fixture(params=["paper2015", *(f"random-{s}" for s in SEEDS)])
def planar_case(request, random_robot) -> tuple:
    """(planar robot, spatial robot, planar states [(q, qd, qd_m, tau)])."""
    if request.param == "paper2015":
        rng = np.random.default_rng(2015)
        robot = sr.paper2015()
    else:
        rng = np.random.default_rng(int(request.param.split("-")[1]))
        robot = random_robot(rng, int(rng.integers(1, 6)))
    n = robot.n_joints
    states = [
        (
            np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1 + n)]),
            rng.uniform(-1, 1, 3 + n),
            rng.uniform(-1, 1, n),
            rng.uniform(-5, 5, n),
        )
        for _ in range(3)
    ]
    return robot, sp.from_planar(robot), states


def test_mass_matrix_and_nonlinear_terms_transform(planar_case, assert_close) -> None:
    """H_planar = T^T H T and c_planar = T^T (c + H dT/dt qd), to 1e-10."""
    robot, spatial, states = planar_case
    for q, qd, _, _ in states:
        T, Td = velocity_map(q), velocity_map(q, qd)
        H = sp.mass_matrix(spatial, spatial_q(q))
        c = sp.nonlinear_terms(spatial, spatial_q(q), T @ qd)
        assert_close(T.T @ H @ T, sr.mass_matrix(robot, q))
        assert_close(T.T @ (c + H @ Td @ qd), sr.nonlinear_terms(robot, q, qd))


def test_forward_dynamics_equal(planar_case, assert_close) -> None:
    """Same accelerations: joint and yaw directly, base xy after the frame change
    ``a_world = R (dv0/dt) + w x (R v0)``; the out-of-plane ones vanish."""
    robot, spatial, states = planar_case
    for q, qd, _, tau in states:
        v = velocity_map(q) @ qd
        a = sp.forward_dynamics(spatial, spatial_q(q), v, tau)
        a_planar = sr.forward_dynamics(robot, q, qd, tau)
        c, s = np.cos(q[2]), np.sin(q[2])
        R = np.array([[c, -s], [s, c]])
        xy = R @ a[:2] + qd[2] * np.array([[0.0, -1.0], [1.0, 0.0]]) @ (R @ v[:2])
        assert_close(np.concatenate([xy, [a[5]], a[6:]]), a_planar)
        assert_close(a[[2, 3, 4]], np.zeros(3))


def test_reduced_model_equal(planar_case, assert_close) -> None:
    """J* (x, y rows of the position J*), H*, c* and the zero-momentum base velocity (after
    the frame change) equal the planar ones, to 1e-10."""
    robot, spatial, states = planar_case
    for q, _, qd_m, _ in states:
        qs = spatial_q(q)
        J = sp.generalized_jacobian(spatial, qs, position_only=True)
        assert_close(J[:2], sr.generalized_jacobian(robot, q))
        assert_close(J[2], np.zeros(robot.n_joints))
        assert_close(sp.reduced_inertia(spatial, qs), sr.reduced_inertia(robot, q))
        assert_close(
            sp.reduced_nonlinear_terms(spatial, qs, qd_m),
            sr.reduced_nonlinear_terms(robot, q, qd_m),
        )
        v_b = sp.zero_momentum_base_velocity(spatial, qs, qd_m)
        qd_b = sr.zero_momentum_base_velocity(robot, q, qd_m)
        assert_close(v_b, velocity_map(q)[:6, :3] @ qd_b)


def test_kinematics_and_invariants_equal(planar_case, assert_close) -> None:
    """End-effector position and Jacobian (J_planar = J T), momentum, CoM and energy."""
    robot, spatial, states = planar_case
    for q, qd, _, _ in states:
        qs, T = spatial_q(q), velocity_map(q)
        v = T @ qd
        assert_close(sp.end_effector(spatial, qs)[:2], sr.end_effector(robot, q))
        J = sp.end_effector_jacobian(spatial, qs)
        assert_close((J @ T)[:2], sr.end_effector_jacobian(robot, q))
        P, L = sp.momentum(spatial, qs, v)
        P_planar, L_planar = sr.momentum(robot, q, qd)
        assert_close(np.concatenate([P, L]), np.array([*P_planar, 0.0, 0.0, 0.0, L_planar]))
        assert_close(sp.center_of_mass(spatial, qs)[:2], sr.center_of_mass(robot, q))
        assert_close(sp.kinetic_energy(spatial, qs, v), sr.kinetic_energy(robot, q, qd))


def test_simulation_matches_planar_simulator(assert_close) -> None:
    """2 s under constant torque from a zero-momentum start: simulate_spatial and the planar
    simulate_plant give the same joint angles and end-effector path (both RK4 at 1 ms; they
    differ only by their truncation errors in different coordinates), to 1e-9."""
    robot = sr.paper2015()
    spatial = sp.from_planar(robot)
    q0 = np.array([0.1, -0.2, 0.3, 0.4, -0.5])
    tau = np.array([0.3, -0.2])
    planar = sr.simulate_plant(robot, tau, q0=q0, qd_m0=[0.2, -0.1], t_final=2.0, dt=1e-3)
    res = sp.simulate_plant(spatial, tau, q0=spatial_q(q0), qd_m0=[0.2, -0.1], t_final=2.0, dt=1e-3)
    assert_close(res.q[:, 7:], planar.q[:, 3:], tol=1e-9)
    assert_close(sp.end_effector(spatial, res.q)[:, :2], sr.end_effector(robot, planar.q), tol=1e-9)
    yaw = 2.0 * np.arctan2(res.q[:, 5], res.q[:, 6])
    assert_close(np.angle(np.exp(1j * (yaw - planar.q[:, 2]))), np.zeros(yaw.shape), tol=1e-9)
