"""Base actuation and base control (issue 18, parts 2 and 3), on both engines.

What is checked, against what:

* the arm's model on a held base (J_act, H_act, c_act, eqs. 2-3 of :mod:`spacerobot.control.base`)
  against the closed form computed here from the mass matrix, the bias and the full Jacobian;
* the base wrench's forward dynamics against the dense solve ``H^-1 ([Q_b, tau] - c)``;
* the planar wheel against the closed form of a rotor on the base (the spatial wheels and the
  wrench are checked against Pinocchio in ``tests/spatial/test_base_pinocchio.py``);
* conservation: open loop with joint and wheel torques, the momentum of base, arm and wheels
  drifts < 1e-9 over 10 s of RK4 at 1 ms (spatial and planar);
* the outcomes on satellite_7dof's circle: reaction wheels with an attitude hold keep the peak
  base attitude <= 1/10 of the free-floating run's with the tracking error <= 2x; thrusters
  with a pose hold keep the base within 1 cm, every thruster force in [0, f_max];
* a free-floating scenario's runs are unchanged (the default; the bit-identity benchmark checks
  the same thing over 1,275 arrays).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.planar import engine as planar_engine
from spacerobot.spatial import engine as spatial_engine

WHEELS3 = sr.ReactionWheels(
    axes=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], inertia=0.5, max_torque=100.0, max_speed=300.0
)


def _thrusters_3d(force: float) -> sr.Thrusters:
    """12 thrusters in pairs on a 1 m box: every force and torque direction, positively."""
    positions, directions = [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            for offset in (0.5, -0.5):
                d = np.zeros(3)
                d[axis] = sign
                p = np.zeros(3)
                p[(axis + 1) % 3] = offset
                positions.append(p.tolist())
                directions.append(d.tolist())
    return sr.Thrusters(positions=positions, directions=directions, max_force=force)


# --------------------------------------------------------------------------- the held model


def _held_closed_form(robot, q, v_m, free, rows):
    """J_act (rows of the full Jacobian), H_act, c_act of eq. (3), in numpy."""
    nb = free.size
    H = np.asarray(sr.mass_matrix(robot, q))
    J = np.asarray(sr.end_effector_jacobian(robot, q))[rows]
    f = np.flatnonzero(free)
    X = np.zeros((nb, robot.n_joints))
    if f.size:
        X[f] = np.linalg.solve(H[np.ix_(f, f)], H[f, nb:])
    vel = np.concatenate([-X @ v_m, v_m])
    c = np.asarray(sr.nonlinear_terms(robot, q, vel))
    return J[:, nb:] - J[:, :nb] @ X, H[nb:, nb:] - H[:nb, nb:].T @ X, c[nb:] - X.T @ c[:nb]


@pytest.mark.parametrize("hold", [None, sr.AttitudeHold(), sr.PoseHold()], ids=str)
def test_spatial_arm_model_on_the_held_base(hold) -> None:
    """The spatial controller's J0, M0, c0 are the closed form of eq. (3) for the free base
    coordinates of the hold (all six free: J*, H*, c*; none: the fixed-base arm), to 1e-10."""
    s = sr.circle_scenario("satellite_7dof")
    act = WHEELS3 if isinstance(hold, sr.AttitudeHold) else _thrusters_3d(50.0)
    s = dataclasses.replace(s, base_actuation=act, base_controller=hold)
    free = (
        np.ones(6)
        if hold is None
        else (np.r_[1, 1, 1, 0, 0, 0] if hold.name == "attitude_hold" else np.zeros(6))
    )
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = np.array(s.initial_condition.q0)
        q[7:] += rng.uniform(-0.3, 0.3, s.robot.n_joints)
        v = rng.uniform(-0.5, 0.5, s.robot.nv)
        J0, M0, c0 = spatial_engine.task_model(s, q, v)
        J, H, c = _held_closed_form(s.robot, q, v[6:], free, slice(0, 3))
        np.testing.assert_allclose(J0, J, atol=1e-10)
        np.testing.assert_allclose(M0, H, atol=1e-10 * np.abs(H).max())
        np.testing.assert_allclose(c0, c, atol=1e-10 * max(1.0, np.abs(c).max()))
    if hold is not None and hold.name == "pose_hold":  # the fixed-base arm
        np.testing.assert_allclose(J0, np.asarray(sr.end_effector_jacobian(s.robot, q))[:3, 6:],
                                   atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("hold", [None, sr.AttitudeHold(), sr.PoseHold()], ids=str)
def test_planar_arm_model_on_the_held_base(hold) -> None:
    """The planar controller's J0, M0, c0 are the closed form of eq. (3), to 1e-10."""
    s = sr.paper_scenario("C1")
    act = sr.BaseWrench(100.0, 100.0)
    s = dataclasses.replace(s, base_actuation=act, base_controller=hold)
    free = (
        np.ones(3)
        if hold is None
        else (np.r_[1, 1, 0] if hold.name == "attitude_hold" else np.zeros(3))
    )
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = np.array(s.initial_condition.q0) + rng.uniform(-0.3, 0.3, 5)
        qd = rng.uniform(-0.5, 0.5, 5)
        J0, M0, c0 = planar_engine.task_model(s, q, qd)
        J, H, c = _held_closed_form(s.robot, q, qd[3:], free, slice(0, 2))
        np.testing.assert_allclose(J0, J, atol=1e-10)
        np.testing.assert_allclose(M0, H, atol=1e-10 * np.abs(H).max())
        np.testing.assert_allclose(c0, c, atol=1e-10 * max(1.0, np.abs(c).max()))


# --------------------------------------------------------------------------- dynamics


@pytest.mark.parametrize("kind", ["planar", "spatial"])
def test_base_wrench_dynamics_is_the_dense_solve(kind) -> None:
    """forward_dynamics with a base wrench solves ``H a = [Q_b, tau] - c`` (Q_b: the wrench in
    the engine's base coordinates), to 1e-10; an ideal wrench within its limits does the
    same through the closed loop's kernel."""
    s = sr.paper_scenario("C1") if kind == "planar" else sr.circle_scenario("satellite_7dof")
    r = s.robot
    rng = np.random.default_rng(6)
    nb = 3 if kind == "planar" else 6
    q = np.array(s.initial_condition.q0)
    q[3 if kind == "planar" else 7 :] += rng.uniform(-0.5, 0.5, r.n_joints)
    v = rng.uniform(-1, 1, nb + r.n_joints)
    tau = rng.uniform(-2, 2, r.n_joints)
    w = rng.uniform(-5, 5, nb)
    a = sr.forward_dynamics(r, q, v, tau, base_wrench=w)
    H, c = np.asarray(sr.mass_matrix(r, q)), np.asarray(sr.nonlinear_terms(r, q, v))
    Q = w.copy()
    if kind == "planar":  # the base frame turned by theta0 into the world's
        ct, st = np.cos(q[2]), np.sin(q[2])
        Q[:2] = [ct * w[0] - st * w[1], st * w[0] + ct * w[1]]
    want = np.linalg.solve(H, np.concatenate([Q, tau]) - c)
    np.testing.assert_allclose(a, want, atol=1e-10 * max(1.0, np.abs(want).max()))
    acc, wacc, applied = sr.base_actuated_dynamics(r, sr.BaseWrench(1e3, 1e3), q, v, tau, w)
    np.testing.assert_allclose(acc, want, atol=1e-10 * max(1.0, np.abs(want).max()))
    np.testing.assert_array_equal(applied, w)
    assert wacc.shape == (0,)


def test_planar_wheel_is_a_rotor_on_the_base() -> None:
    """One wheel about z: the base gets -a_z tau, the wheel spins up by tau / I - a_z
    theta0'', and the angular momentum counts ``a_z I (a_z theta0' + Omega)`` (closed form,
    1e-10)."""
    s = sr.paper_scenario("C1")
    r = s.robot
    for az in (1.0, -1.0):
        wheel = sr.ReactionWheels(axes=[[0, 0, az]], inertia=0.07, max_torque=9.0, max_speed=400.0)
        rng = np.random.default_rng(7)
        q = np.array(s.initial_condition.q0) + rng.uniform(-0.3, 0.3, 5)
        qd = rng.uniform(-1, 1, 5)
        tau, tw, om = rng.uniform(-2, 2, 2), 3.0, 12.0
        acc, wacc, w = sr.base_actuated_dynamics(r, wheel, q, qd, tau, [tw], wheel_speeds=[om])
        want = sr.forward_dynamics(r, q, qd, tau, base_wrench=[0.0, 0.0, -az * tw])
        np.testing.assert_allclose(acc, want, atol=1e-10)
        np.testing.assert_allclose(wacc, [tw / 0.07 - az * want[2]], atol=1e-10)
        np.testing.assert_allclose(w, [0.0, 0.0, -az * tw], atol=1e-14)
        L = sr.momentum(r, q, qd, wheels=wheel, wheel_speeds=[om])[1]
        L0 = sr.momentum(r, q, qd)[1]
        assert L == pytest.approx(L0 + az * 0.07 * (az * qd[2] + om), abs=1e-12)


def test_limits_are_applied() -> None:
    """A wheel torque beyond its limit is clipped, a torque that would spin a wheel at its
    speed limit faster is cut to zero, thrust is clamped to [0, f_max], a wrench is scaled to
    its magnitude limits with its direction kept."""
    s = sr.circle_scenario("satellite_7dof")
    r = s.robot
    q, v, tau = np.array(s.initial_condition.q0), np.zeros(r.nv), np.zeros(r.n_joints)
    wheels = sr.ReactionWheels(axes=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], inertia=0.1,
                               max_torque=2.0, max_speed=50.0)  # fmt: skip
    _, _, w = sr.base_actuated_dynamics(r, wheels, q, v, tau, [5.0, -1.0, 3.0],
                                        wheel_speeds=[0.0, 0.0, 50.0])  # fmt: skip
    np.testing.assert_allclose(w[3:], [-2.0, 1.0, 0.0], atol=1e-14)
    thr = _thrusters_3d(4.0)
    f = np.linspace(-3.0, 9.0, 12)
    _, _, w = sr.base_actuated_dynamics(r, thr, q, v, tau, f)
    np.testing.assert_allclose(w, thr.matrix() @ np.clip(f, 0.0, 4.0), atol=1e-12)
    _, _, w = sr.base_actuated_dynamics(r, sr.BaseWrench(3.0, 1.0), q, v, tau,
                                        [6.0, 0.0, 8.0, 0.0, 0.5, 0.0])  # fmt: skip
    np.testing.assert_allclose(w, [1.8, 0.0, 2.4, 0.0, 0.5, 0.0], atol=1e-14)


# --------------------------------------------------------------------------- conservation


def _smooth(rng, scale, k, shape=3):
    """Sum of ``shape`` random sinusoids per channel, amplitudes ``scale`` (k,)."""
    amp = rng.uniform(-1.0, 1.0, (shape, k)) * scale
    freq, phase = rng.uniform(0.5, 3.0, (shape, k)), rng.uniform(0.0, 2 * np.pi, (shape, k))
    return lambda t: (amp * np.sin(freq * t + phase)).sum(axis=0)


def test_spatial_momentum_with_wheels_is_conserved_over_10_s() -> None:
    """Open loop, random joint and wheel torques (scaled by the inertias, joints moving about a
    radian at up to a few rad/s, wheels spinning at several rad/s), four wheels (one skew):
    the momentum of base, arm and wheels drifts < 1e-9 over 10 s of RK4 at 1 ms, and the
    wheels do take momentum (their spin momentum changes by far more than the drift)."""
    robot = sr.load_urdf(sr.model_path("satellite_7dof"))
    rng = np.random.default_rng(11)
    q0 = robot.neutral_configuration()
    q0[3:7] = rng.standard_normal(4)
    q0[7:] = rng.uniform(-1.0, 1.0, robot.n_joints)
    h = np.diag(sr.reduced_inertia(robot, q0))
    joint = _smooth(rng, h, robot.n_joints)
    wheels = sr.ReactionWheels(axes=[[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]],
                               inertia=[0.2, 0.2, 0.2, 0.1], max_torque=50.0, max_speed=1e4)  # fmt: skip
    I = np.asarray(wheels.inertia)
    spin = _smooth(rng, 2.0 * I, 4)
    res = sr.simulate_plant(
        robot, lambda t, q, v: joint(t) - h * q[7:] - 1.4 * h * v[6:], q0=q0,
        qd_m0=rng.uniform(-0.5, 0.5, robot.n_joints), t_final=10.0, dt=1e-3, log_every=10,
        base_actuation=wheels, base_command=lambda t, q, v, w: spin(t),
        wheel_speeds0=[1.0, -2.0, 0.5, 3.0],
    )  # fmt: skip
    assert res.success, res.message
    assert np.ptp(res.wheel_speeds, axis=0).min() > 0.5  # the wheels spin up and down
    assert res.momentum_drift < 1e-9
    without = sr.momentum(robot, res.q, res.qd)[1]
    assert np.abs(without - without[0]).max() > 1e-3  # the wheels' share is not negligible


def test_planar_momentum_with_a_wheel_is_conserved_over_10_s() -> None:
    """The planar twin: one wheel about z, random joint and wheel torques, drift < 1e-9."""
    s = sr.paper_scenario("C1")
    rng = np.random.default_rng(12)
    q0 = np.array(s.initial_condition.q0)
    h = np.diag(sr.reduced_inertia(s.robot, q0))
    joint = _smooth(rng, h, 2)
    spin = _smooth(rng, np.array([0.1]), 1)
    wheel = sr.ReactionWheels(axes=[[0, 0, 1]], inertia=0.05, max_torque=10.0, max_speed=1e4)
    res = sr.simulate_plant(
        s.robot, lambda t, q, qd: joint(t) - h * (q[3:] - q0[3:]) - 1.4 * h * qd[3:], q0=q0,
        t_final=10.0, dt=1e-3, log_every=10, base_actuation=wheel,
        base_command=lambda t, q, qd, w: spin(t),
    )  # fmt: skip
    assert res.success, res.message
    assert np.ptp(res.wheel_speeds) > 0.5
    assert res.momentum_drift < 1e-9


# --------------------------------------------------------------------------- outcomes


@pytest.fixture(scope="module")
def circle_runs():
    """satellite_7dof's circle free-floating, with wheels and an attitude hold, and with
    thrusters and a pose hold."""
    s = sr.circle_scenario("satellite_7dof")
    wheels = dataclasses.replace(s, base_actuation=WHEELS3, base_controller=sr.AttitudeHold())
    thrusters = dataclasses.replace(s, base_actuation=_thrusters_3d(50.0),
                                    base_controller=sr.PoseHold())  # fmt: skip
    return {name: sr.simulate(x) for name, x in
            (("free", s), ("wheels", wheels), ("thrusters", thrusters))}  # fmt: skip


def test_wheels_hold_the_attitude_and_the_arm_still_tracks(circle_runs) -> None:
    """Issue 18: the peak base attitude with wheels and an attitude hold is <= 1/10 of the
    free-floating run's, the tracking error (rms over 5-10 s) <= 2x; the wheels carry the
    momentum (total drift < 1e-9) and report their peak speed and saturated time."""
    free, held = circle_runs["free"], circle_runs["wheels"]
    assert free.status == held.status == "success"
    assert free.metrics["max_base_attitude_deg"] > 0.5  # the free base does turn
    assert held.metrics["max_base_attitude_deg"] <= 0.1 * free.metrics["max_base_attitude_deg"]
    assert held.metrics["rms_z1_5_10"] <= 2.0 * free.metrics["rms_z1_5_10"]
    assert held.metrics["momentum_drift"] < 1e-9
    assert 1.0 < held.metrics["peak_wheel_speed"] <= 300.0
    assert held.metrics["time_saturated"] == 0.0
    assert held.data["wheel_speed"].shape == (held.data["t"].size, 3)


def test_thrusters_hold_the_position_within_a_centimetre(circle_runs) -> None:
    """Issue 18: thrusters with a pose hold keep the base within 1 cm of its start, and within
    1/5 of the free-floating base's excursion (4.7 mm on this circle: the 1 cm alone would
    not tell); every logged thruster force is in [0, f_max]; the propellant is the impulse
    sum |f| dt."""
    free, held = circle_runs["free"], circle_runs["thrusters"]
    assert held.status == "success", held.message
    drift = np.linalg.norm(free.data["q"][:, :3] - free.data["q"][0, :3], axis=1).max()
    assert held.metrics["max_base_drift"] <= min(0.01, 0.2 * drift)
    f = held.data["base_command"]
    assert f.min() >= 0.0 and f.max() <= 50.0
    t = held.data["t"]
    impulse = np.sum(0.5 * (f[1:].sum(axis=1) + f[:-1].sum(axis=1)) * np.diff(t))
    assert held.metrics["propellant"] == pytest.approx(impulse, rel=0.02)


def test_planar_thrusters_hold_the_base() -> None:
    """Planar C1 (its free base wanders 0.4 m): eight thrusters in the plane with a pose hold
    keep the base within 1 cm and its angle within 0.1 rad (free: 9 rad), forces in [0,
    f_max]."""
    s = sr.paper_scenario("C1")
    pos = [[0.5, 0.5], [0.5, -0.5], [-0.5, 0.5], [-0.5, -0.5]] * 2
    dirs = [[1, 0], [1, 0], [-1, 0], [-1, 0], [0, 1], [0, -1], [0, 1], [0, -1]]
    thr = sr.Thrusters(positions=pos, directions=dirs, max_force=50.0)
    free = sr.simulate(s)
    held = sr.simulate(dataclasses.replace(s, base_actuation=thr, base_controller=sr.PoseHold()))
    assert held.status == "success"
    assert "max_base_drift" not in free.metrics  # a free-floating run has no base metrics
    assert np.linalg.norm(free.data["q"][:, :2] - free.data["q"][0, :2], axis=1).max() > 0.1
    assert held.metrics["max_base_drift"] <= 0.01
    assert np.abs(held.data["q"][:, 2] - held.data["q"][0, 2]).max() <= 0.1
    f = held.data["base_command"]
    assert f.min() >= 0.0 and f.max() <= 50.0


def test_an_idle_actuator_changes_nothing() -> None:
    """Wheels without a controller (no torque) leave the planar C1 run's tracking as it is
    free-floating: the wheel stays at rest in the world and the base sees no torque."""
    s = sr.paper_scenario("C1")
    wheel = sr.ReactionWheels(axes=[[0, 0, 1]], inertia=0.05, max_torque=1.0, max_speed=100.0)
    a, b = sr.simulate(s), sr.simulate(dataclasses.replace(s, base_actuation=wheel))
    np.testing.assert_allclose(b.data["z1"], a.data["z1"], atol=1e-12)
    assert b.metrics["time_saturated"] == 0.0
    assert "wheel_speed" in b.data and "wheel_speed" not in a.data


def test_a_held_base_needs_an_actuator() -> None:
    """A hold without an actuator, or a pose hold on wheels, is refused with one line."""
    s = sr.paper_scenario("C1")
    with pytest.raises(ValueError, match=r"^base_controller: attitude_hold needs an actuator"):
        dataclasses.replace(s, base_controller=sr.AttitudeHold())
    wheel = sr.ReactionWheels(axes=[[0, 0, 1]], inertia=0.05, max_torque=1.0, max_speed=100.0)
    with pytest.raises(ValueError, match=r"^base_controller: pose_hold holds the position"):
        dataclasses.replace(s, base_actuation=wheel, base_controller=sr.PoseHold())
    with pytest.raises(ValueError, match=r"^base_actuation: expected"):
        dataclasses.replace(s, base_actuation="wheels")
