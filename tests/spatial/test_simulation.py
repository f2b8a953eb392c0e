"""simulate_spatial: invariants over 10 s, quaternion norm, convergence order, status, errors."""

from __future__ import annotations

import re

import numpy as np
import pytest

import spacerobot as sp


def random_torque(robot: sp.SpatialRobot, q0: np.ndarray, rng: np.random.Generator):
    """Random torques: three random sinusoids per joint plus a PD pull to zero, scaled by the
    diagonal of H*(q0) (natural frequency 1 rad/s), so that joints move by about a radian at
    up to a few rad/s. Joint torques are internal: momentum must stay constant."""
    n = robot.n_joints
    h = np.diag(sp.reduced_inertia(robot, q0))
    amp = rng.uniform(-1.0, 1.0, (3, n)) * h
    freq, phase = rng.uniform(0.5, 3.0, (3, n)), rng.uniform(0.0, 2 * np.pi, (3, n))
    kp, kd = h, 1.4 * h

    def tau(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (amp * np.sin(freq * t + phase)).sum(axis=0) - kp * q[7:] - kd * v[6:]

    return tau


@pytest.mark.parametrize("model", ["satellite_7dof", "satellite_two_arms"])
def test_momentum_and_com_conserved_over_10_s(model) -> None:
    """10 s of RK4 at dt = 1 ms under random torques from a zero-momentum start: momentum
    (linear and angular about the world origin) stays constant to < 1e-9, the CoM to < 1e-9 m,
    and the base quaternion has unit norm to 1e-12."""
    robot = sp.load_urdf(sp.model_path(model))
    rng = np.random.default_rng(11)
    q0 = robot.neutral_configuration()
    q0[3:7] = rng.standard_normal(4)
    q0[7:] = rng.uniform(-1.0, 1.0, robot.n_joints)
    res = sp.simulate_plant(
        robot,
        random_torque(robot, q0, rng),
        q0=q0,
        qd_m0=rng.uniform(-0.5, 0.5, robot.n_joints),
        t_final=10.0,
        dt=1e-3,
        log_every=10,
    )
    assert res.success, res.message
    assert res.t[-1] == pytest.approx(10.0)
    assert np.abs(res.v[:, 6:]).max() > 1.0  # the arm really moves
    assert np.abs(res.linear_momentum[0]).max() < 1e-12  # zero-momentum start
    assert res.momentum_drift < 1e-9
    assert res.com_drift < 1e-9
    assert res.quaternion_drift < 1e-12


def test_free_motion_conserves_energy_and_needs_no_renormalisation() -> None:
    """No torque, a tumbling start: energy and momentum are conserved, and RK4 alone keeps the
    quaternion norm within 1e-12 (renormalisation only removes that)."""
    robot = sp.satellite_7dof()
    rng = np.random.default_rng(3)
    q0 = robot.neutral_configuration()
    v0 = rng.uniform(-0.5, 0.5, robot.nv)
    res = sp.simulate_plant(robot, None, q0=q0, qd0=v0, t_final=10.0, dt=1e-3, renormalize=False)
    assert res.energy_drift < 1e-9 * res.kinetic_energy[0]
    assert res.momentum_drift < 1e-9
    assert res.com_drift < 1e-9  # the CoM moves on a straight line at P / M
    assert 0 < res.quaternion_drift < 1e-12


def test_rk4_converges_at_fourth_order() -> None:
    """Halving dt divides the error at t = 1 s by about 16 (torques scaled by diag H*)."""
    robot = sp.satellite_two_arms()
    rng = np.random.default_rng(5)
    q0 = robot.neutral_configuration()
    q0[7:] = rng.uniform(-1, 1, robot.n_joints)
    tau = rng.uniform(-1, 1, robot.n_joints) * np.diag(sp.reduced_inertia(robot, q0))
    v_m0 = np.full(robot.n_joints, 0.5)

    def run(dt: float) -> np.ndarray:
        return sp.simulate_plant(robot, tau, q0=q0, qd_m0=v_m0, t_final=1.0, dt=dt).q[-1]

    ref = run(5e-4)
    errors = np.array([np.abs(run(dt) - ref).max() for dt in (0.04, 0.02, 0.01)])
    ratios = errors[:-1] / errors[1:]
    assert np.all((ratios > 14) & (ratios < 18)), ratios


def test_constant_and_function_torque_agree_and_are_deterministic() -> None:
    """The compiled constant-torque loop equals the Python loop with a constant function, and
    repeated runs are bit-identical."""
    robot = sp.satellite_7dof()
    q0 = robot.neutral_configuration()
    tau = np.linspace(-1, 1, 7)
    a = sp.simulate_plant(robot, tau, q0=q0, t_final=0.5, dt=1e-2)
    b = sp.simulate_plant(robot, lambda t, q, v: tau, q0=q0, t_final=0.5, dt=1e-2)
    c = sp.simulate_plant(robot, tau, q0=q0, t_final=0.5, dt=1e-2)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(a.q, c.q)
    assert a.nfev == 4 * 50 and a.t.shape == (51,) and not a.q.flags.writeable


def test_non_finite_state_returns_a_status() -> None:
    robot = sp.satellite_7dof()
    tau = lambda t, q, v: np.full(7, np.nan if t > 0.25 else 0.0)
    res = sp.simulate_plant(robot, tau, q0=robot.neutral_configuration(), t_final=1.0, dt=0.1)
    assert res.status == -1 and not res.success
    assert "non-finite" in res.message
    assert np.isfinite(res.q).all() and res.t[-1] < 0.5


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"q0": np.zeros(5)}, "q0: expected shape (14,)"),
        ({"q0": np.zeros(14)}, "q0: the base quaternion q0[3:7] is zero"),
        ({"qd0": np.zeros(13), "qd_m0": np.zeros(7)}, "qd_m0: give qd0"),
        ({"qd0": np.zeros(3)}, "qd0: expected shape (13,)"),
        ({"qd_m0": np.zeros(3)}, "qd_m0: expected shape (7,)"),
        ({"dt": 0.3}, "dt: t_final = 1.0 is not a whole number"),
        ({"dt": -1.0}, "dt: must be positive"),
        ({"log_every": 0}, "log_every: expected a positive integer"),
        ({"tau": np.zeros(3)}, "tau: expected shape (7,)"),
        ({"tau": lambda t, q, v: np.zeros(2)}, "tau: the torque function returned shape (2,)"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs, message) -> None:
    robot = sp.satellite_7dof()
    args = {"tau": None, "q0": robot.neutral_configuration(), "t_final": 1.0, "dt": 0.1} | kwargs
    tau = args.pop("tau")
    with pytest.raises(ValueError, match=re.escape(message)):
        sp.simulate_plant(robot, tau, **args)
