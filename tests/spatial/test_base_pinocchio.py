"""The actuated base against Pinocchio (issue 18): reaction wheels as continuous joints on the
base, and a base wrench as an external force on the free flyer's body, to 1e-9.

Pinocchio's model is the programmatic one of ``conftest`` (the same q and v layout), with one
``JointModelRevoluteUnaligned`` per wheel added on the root joint (a massless body of
rotational inertia ``I a a^T`` at a point of the base), so its q and v end with the wheels'
angles and speeds. Its ABA with the motor torques in the wheels' entries gives the base, arm
and wheel accelerations; our simulator's own kernel (``base_actuated_dynamics``) must give the
same, whatever the wheels' angles (on which nothing depends). The momentum with the wheels
is checked against Pinocchio's centroidal momentum of the same model.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sp

pin = pytest.importorskip("pinocchio")

TOL = 1e-9
N_STATES = 50


def _robots():
    rng = np.random.default_rng(21)
    return {
        "satellite_7dof": sp.satellite_7dof(),
        "random_tree": sp.random_spatial_robot(rng, 6, parents=[0, 1, 2, 1, 4, 5]),
    }


ROBOTS = _robots()
WHEELS = sp.ReactionWheels(
    axes=[[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]],
    inertia=[0.2, 0.15, 0.3, 0.05],
    max_torque=1e6,
    max_speed=1e9,
)


def _with_wheels(model, wheels, rng):
    """The model with the wheels on its root joint, at random points of the base."""
    for j, (axis, inertia) in enumerate(zip(wheels.axes, wheels.inertia, strict=True)):
        a = np.asarray(axis)
        jid = model.addJoint(1, pin.JointModelRevoluteUnaligned(a),
                             pin.SE3(np.eye(3), rng.uniform(-0.5, 0.5, 3)), f"wheel{j}")  # fmt: skip
        model.appendBodyToJoint(jid, pin.Inertia(0.0, np.zeros(3), inertia * np.outer(a, a)),
                                pin.SE3.Identity())  # fmt: skip
    return model


def _close(actual, expected, tol=TOL):
    scale = max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(np.asarray(actual) - expected).max())
    assert err <= tol * scale, f"max error {err:.3e} > {tol:.0e} * {scale:.3e}"


@pytest.mark.parametrize("name", list(ROBOTS))
def test_wheels_equal_pinocchio_rotors_on_the_base(name, pin_model, spatial_state) -> None:
    """50 random states, wheel speeds and motor torques: base, arm and wheel accelerations
    equal Pinocchio's ABA of the model with the wheels as joints, to 1e-9; the angular
    momentum with the wheels equals Pinocchio's (about the world origin)."""
    robot = ROBOTS[name]
    rng = np.random.default_rng(22)
    model = _with_wheels(pin_model(robot), WHEELS, rng)
    data = model.createData()
    k = WHEELS.count
    for _ in range(N_STATES):
        s = spatial_state(rng, robot)
        speeds, torques = rng.uniform(-50, 50, k), rng.uniform(-2, 2, k)
        angles = rng.uniform(-np.pi, np.pi, k)
        acc, wacc, _ = sp.base_actuated_dynamics(robot, WHEELS, s.q, s.v, s.tau, torques,
                                                 wheel_speeds=speeds)  # fmt: skip
        qp = np.concatenate([s.q, angles])
        vp = np.concatenate([s.v, speeds])
        a_pin = pin.aba(model, data, qp, vp, np.concatenate([np.zeros(6), s.tau, torques]))
        _close(np.concatenate([acc, wacc]), a_pin)
        hg = pin.computeCentroidalMomentum(model, data, qp, vp)
        com = data.com[0]
        L_pin = hg.angular + np.cross(com, hg.linear)
        P, L = sp.momentum(robot, s.q, s.v, wheels=WHEELS, wheel_speeds=speeds)
        _close(P, hg.linear)
        _close(L, L_pin)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_base_wrench_equals_pinocchio_external_force(name, pin_model, spatial_state) -> None:
    """A base wrench (base axes, about the base origin) gives Pinocchio's ABA with the same
    external force on the free flyer's body (in its frame), to 1e-9: through forward_dynamics,
    an ideal wrench, and thrusters (their wrench B f)."""
    robot = ROBOTS[name]
    rng = np.random.default_rng(23)
    model = pin_model(robot)
    data = model.createData()
    thrusters = sp.Thrusters(positions=rng.uniform(-1, 1, (8, 3)).tolist(),
                             directions=rng.standard_normal((8, 3)).tolist(), max_force=1e6)  # fmt: skip
    B = thrusters.matrix()
    for _ in range(N_STATES):
        s = spatial_state(rng, robot)
        w = rng.uniform(-10, 10, 6)
        fext = pin.StdVec_Force()
        for j in range(model.njoints):
            fext.append(pin.Force(w) if j == 1 else pin.Force.Zero())
        tau = np.concatenate([np.zeros(6), s.tau])
        a_pin = pin.aba(model, data, s.q, s.v, tau, fext)
        _close(sp.forward_dynamics(robot, s.q, s.v, s.tau, base_wrench=w), a_pin)
        acc, _, applied = sp.base_actuated_dynamics(robot, sp.BaseWrench(1e6, 1e6), s.q, s.v,
                                                    s.tau, w)  # fmt: skip
        _close(acc, a_pin)
        np.testing.assert_array_equal(applied, w)
        f = rng.uniform(0, 5, 8)
        fext = pin.StdVec_Force()
        for j in range(model.njoints):
            fext.append(pin.Force(B @ f) if j == 1 else pin.Force.Zero())
        acc, _, _ = sp.base_actuated_dynamics(robot, thrusters, s.q, s.v, s.tau, f)
        _close(acc, pin.aba(model, data, s.q, s.v, tau, fext))


def test_mimic_robot_with_a_base_wrench_is_the_dense_solve() -> None:
    """A robot with followers (mimic joints, ``mimic="follow"``) takes the projected solve:
    with a base wrench it is ``H^-1 ([w, tau] - c)`` in its coordinates (H, c the projected
    ones), to 1e-10."""
    from pathlib import Path

    robot = sp.load_urdf(Path(__file__).parent / "urdfs" / "gripper_mimic.urdf", mimic="follow")
    assert robot.coupled
    rng = np.random.default_rng(24)
    for _ in range(5):
        q = robot.neutral_configuration()
        q[7:] = rng.uniform(-0.5, 0.5, robot.n_joints)
        v = rng.uniform(-1, 1, robot.nv)
        tau = rng.uniform(-1, 1, robot.n_joints)
        w = rng.uniform(-3, 3, 6)
        H = sp.mass_matrix(robot, q)
        c = sp.nonlinear_terms(robot, q, v)
        want = np.linalg.solve(H, np.concatenate([w, tau]) - c)
        _close(sp.forward_dynamics(robot, q, v, tau, base_wrench=w), want, 1e-10)
        acc, _, _ = sp.base_actuated_dynamics(robot, sp.BaseWrench(1e6, 1e6), q, v, tau, w)
        _close(acc, want, 1e-10)
