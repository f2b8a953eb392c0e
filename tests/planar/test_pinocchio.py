"""Cross-check against an independent rigid-body engine: Pinocchio (PyPI ``pin``).

The same random planar robot (``conftest.make_random_robot``, n = 1..6) is built as a
Pinocchio model: world -> PX -> PY -> RZ (base attitude; base body of mass m0 and inertia
I0 about z at the joint origin, which is the base CoM) -> one RZ joint per link. Joint 1 sits
at b0 along the base x-axis, rotated about z by the mount angle; joint i+1 sits at L_i = a_i +
b_i along link i's x-axis; link i has its CoM at a_i along x and Izz = I_i (Ixx, Iyy are
arbitrary positive values that cannot affect planar motion). An operational frame sits at L_n
along the last link. Pinocchio's configuration for this chain is exactly
``[x0, y0, theta0, q1..qn]`` and its velocity is ``qd``.

Pinocchio's algorithms (CRBA, RNEA, ABA, frame Jacobians, centroidal momentum) share no code
with the spacerobot kernels, so agreement to 1e-10 (relative to the largest entry of the
compared quantity, floored at 1) at random states is strong evidence that both are right.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sr

pin = pytest.importorskip("pinocchio")

N_JOINTS = (1, 2, 3, 4, 5, 6)
SEEDS = (0, 1, 2)
N_STATES = 3
TOL = 1e-10
EE_FRAME = "end_effector"

pytestmark = pytest.mark.parametrize(
    ("n", "seed"),
    [(n, seed) for n in N_JOINTS for seed in SEEDS],
    ids=[f"n{n}-seed{seed}" for n in N_JOINTS for seed in SEEDS],
)


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def planar_inertia(mass: float, com_x: float, izz: float) -> object:
    """A spatial inertia with CoM at (com_x, 0, 0) and rotational inertia diag(1, 1, izz)."""
    return pin.Inertia(mass, np.array([com_x, 0.0, 0.0]), np.diag([1.0, 1.0, izz]))


def pinocchio_model(robot: sr.PlanarRobot) -> object:
    """The Pinocchio model described in the module docstring, gravity set to zero."""
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    parent = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x0")
    parent = model.addJoint(parent, pin.JointModelPY(), pin.SE3.Identity(), "y0")
    parent = model.addJoint(parent, pin.JointModelRZ(), pin.SE3.Identity(), "theta0")
    model.appendBodyToJoint(
        parent, planar_inertia(robot.base_mass, 0.0, robot.base_inertia), pin.SE3.Identity()
    )
    placement = pin.SE3(rot_z(robot.mount_angle), np.array([robot.b0, 0.0, 0.0]))
    for i, length in enumerate(robot.link_lengths):
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"q{i + 1}")
        inertia = planar_inertia(robot.link_masses[i], robot.a[i], robot.link_inertias[i])
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        placement = pin.SE3(np.eye(3), np.array([length, 0.0, 0.0]))
    model.addFrame(pin.Frame(EE_FRAME, parent, placement, pin.FrameType.OP_FRAME))
    return model


def assert_close(actual: np.ndarray, expected: np.ndarray) -> None:
    """max |actual - expected| <= TOL * max(1, |expected|_max)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape
    scale = max(1.0, float(np.abs(expected).max()))
    err = float(np.abs(actual - expected).max())
    assert err <= TOL * scale, f"max error {err:.3e} > {TOL:.0e} * {scale:.3e}"


@pytest.fixture
def case(n: int, seed: int, random_robot, random_state) -> tuple:
    """(robot, pinocchio model, data, states) for one parametrisation."""
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, n)
    model = pinocchio_model(robot)
    states = [random_state(rng, robot) for _ in range(N_STATES)]
    return robot, model, model.createData(), states


def pinocchio_mass_matrix(model: object, data: object, q: np.ndarray) -> np.ndarray:
    """CRBA fills the upper triangle only; symmetrise it."""
    M = pin.crba(model, data, q).copy()
    return np.triu(M) + np.triu(M, 1).T


def test_model_layout(case) -> None:
    """The Pinocchio model has nq = nv = 3 + n (PX, PY and RZ joints are one-dimensional),
    and its total mass is M."""
    robot, model, _, _ = case
    assert model.nq == model.nv == robot.n_coordinates
    assert pin.computeTotalMass(model) == pytest.approx(robot.total_mass, rel=1e-14)


def test_mass_matrix_matches_crba(case) -> None:
    """H(q) equals Pinocchio's CRBA (lower triangle filled), to 1e-10."""
    robot, model, data, states = case
    for s in states:
        assert_close(sr.mass_matrix(robot, s.q), pinocchio_mass_matrix(model, data, s.q))


def test_nonlinear_terms_match_rnea(case) -> None:
    """c(q, qd) equals Pinocchio's RNEA(q, qd, 0) with zero gravity, to 1e-10."""
    robot, model, data, states = case
    for s in states:
        for qd in (s.qd, s.qd0):
            c_pin = pin.rnea(model, data, s.q, qd, np.zeros(model.nv))
            assert_close(sr.nonlinear_terms(robot, s.q, qd), c_pin)


def test_end_effector_matches_frame_placement(case) -> None:
    """r_e equals the xy translation of Pinocchio's end-effector frame, to 1e-10."""
    robot, model, data, states = case
    frame = model.getFrameId(EE_FRAME)
    for s in states:
        pin.framesForwardKinematics(model, data, s.q)
        assert_close(sr.end_effector(robot, s.q), data.oMf[frame].translation[:2])


def test_end_effector_jacobian_matches_frame_jacobian(case) -> None:
    """d r_e/dq equals the x, y linear rows of Pinocchio's frame Jacobian in the
    LOCAL_WORLD_ALIGNED frame, to 1e-10."""
    robot, model, data, states = case
    frame = model.getFrameId(EE_FRAME)
    for s in states:
        J = pin.computeFrameJacobian(model, data, s.q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert_close(sr.end_effector_jacobian(robot, s.q), J[:2])


def test_forward_dynamics_matches_aba(case) -> None:
    """forward_dynamics equals Pinocchio's ABA with generalized force [0, 0, 0, tau], 1e-10."""
    robot, model, data, states = case
    for s in states:
        qdd_pin = pin.aba(model, data, s.q, s.qd, np.concatenate([np.zeros(3), s.tau]))
        assert_close(sr.forward_dynamics(robot, s.q, s.qd, s.tau), qdd_pin)


def test_reduced_model_matches_pinocchio_schur_complement(case) -> None:
    """J* = J_m - J_b M_b^-1 M_bm, H* = M_m - M_bm^T M_b^-1 M_bm and c* = c_m - M_bm^T M_b^-1
    c_b (c from RNEA at the zero-momentum qd), and qd_b = -M_b^-1 M_bm qd_m, all from
    Pinocchio's CRBA, RNEA and frame Jacobian with numpy solves, to 1e-10."""
    robot, model, data, states = case
    frame = model.getFrameId(EE_FRAME)
    for s in states:
        M = pinocchio_mass_matrix(model, data, s.q)
        J = pin.computeFrameJacobian(model, data, s.q, frame, pin.LOCAL_WORLD_ALIGNED)[:2]
        X = np.linalg.solve(M[:3, :3], M[:3, 3:])
        qd_b = -X @ s.qd_m
        c = pin.rnea(model, data, s.q, np.concatenate([qd_b, s.qd_m]), np.zeros(model.nv))
        assert_close(sr.zero_momentum_base_velocity(robot, s.q, s.qd_m), qd_b)
        assert_close(sr.generalized_jacobian(robot, s.q), J[:, 3:] - J[:, :3] @ X)
        assert_close(sr.reduced_inertia(robot, s.q), M[3:, 3:] - M[:3, 3:].T @ X)
        assert_close(sr.reduced_nonlinear_terms(robot, s.q, s.qd_m), c[3:] - X.T @ c[:3])


def test_momentum_energy_and_center_of_mass_match(case) -> None:
    """center_of_mass, kinetic_energy and momentum (P, and L_O = L_G + (r_G x P)_z from
    Pinocchio's centroidal momentum about the CoM) agree with Pinocchio, to 1e-10."""
    robot, model, data, states = case
    for s in states:
        r_G = pin.centerOfMass(model, data, s.q)
        T = pin.computeKineticEnergy(model, data, s.q, s.qd)
        h_G = pin.computeCentroidalMomentum(model, data, s.q, s.qd)
        P_pin, L_G = h_G.linear[:2], h_G.angular[2]
        P, L = sr.momentum(robot, s.q, s.qd)
        assert_close(sr.center_of_mass(robot, s.q), r_G[:2])
        assert_close(sr.kinetic_energy(robot, s.q, s.qd), T)
        assert_close(P, P_pin)
        assert_close(L, L_G + r_G[0] * P_pin[1] - r_G[1] * P_pin[0])
