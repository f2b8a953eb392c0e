"""Structural properties of the planar dynamics on random robots, n = 1..6.

Each test draws a random robot (masses, inertias, lengths, b0 and mount angle; see
``conftest.make_random_robot``) and random states from ``numpy.random.default_rng(seed)``.
Finite differences are central with step ``FD_STEP = 1e-5``: their truncation error is
O(h^2) ~ 1e-10 and their rounding error O(eps |H| / h) ~ 1e-9 for |H| ~ 100, so FD checks use
a relative tolerance ``FD_RTOL = 1e-7`` of the scale of the compared quantity. Identities that
involve no finite difference are checked to 1e-12 (exact algebra) or 1e-10 (a linear solve).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

import spacerobot as sr

FD_STEP = 1e-5
FD_RTOL = 1e-7
N_JOINTS = (1, 2, 3, 4, 5, 6)
SEEDS = (0, 1, 2)
CASES = [(n, seed) for n in N_JOINTS for seed in SEEDS]
CASE_IDS = [f"n{n}-seed{seed}" for n, seed in CASES]
N_STATES = 3

pytestmark = pytest.mark.parametrize(("n", "seed"), CASES, ids=CASE_IDS)


def assert_rel_close(actual: np.ndarray, expected: np.ndarray, rtol: float, scale: float) -> None:
    """max |actual - expected| <= rtol * scale (a norm-wise relative check)."""
    err = float(np.max(np.abs(np.asarray(actual) - np.asarray(expected))))
    assert err <= rtol * scale, f"max error {err:.3e} > {rtol:.1e} * scale {scale:.3e}"


def fd_derivatives(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
    """Central differences of f (batched over its first axis) at x: out[l] = df/dx_l."""
    steps = FD_STEP * np.eye(x.size)
    return (f(x + steps) - f(x - steps)) / (2 * FD_STEP)


def christoffel(dM: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """From dM[l] = dM/dq_l: the vector c_k = sum_ij Gamma_kij v_i v_j and the matrix
    C_kj = sum_i Gamma_kij v_i, with Gamma_kij = (dM_ki/dq_j + dM_kj/dq_i - dM_ij/dq_k) / 2."""
    gamma = 0.5 * (
        np.einsum("jki->kij", dM) + np.einsum("ikj->kij", dM) - np.einsum("kij->kij", dM)
    )
    C = np.einsum("kij,i->kj", gamma, v)
    return C @ v, C


@pytest.fixture
def rng(seed: int) -> np.random.Generator:
    """The test's generator, from its seed parameter."""
    return np.random.default_rng(seed)


@pytest.fixture
def robot(rng: np.random.Generator, n: int, random_robot) -> sr.PlanarRobot:
    """A random robot with n joints, drawn first from the test's generator."""
    return random_robot(rng, n)


@pytest.fixture
def states(rng: np.random.Generator, robot: sr.PlanarRobot, random_state) -> list:
    """N_STATES random states of the robot, drawn next from the same generator."""
    return [random_state(rng, robot) for _ in range(N_STATES)]


def test_mass_matrix_symmetric_positive_definite(robot, states) -> None:
    """H(q) is exactly symmetric and positive definite (Cholesky succeeds, eigenvalues > 0)."""
    for s in states:
        H = sr.mass_matrix(robot, s.q)
        np.testing.assert_array_equal(H, H.T)
        np.linalg.cholesky(H)
        assert np.linalg.eigvalsh(H).min() > 0


def test_nonlinear_terms_are_christoffel_form_of_mass_matrix(robot, states) -> None:
    """Spec 1.4 / 8.1: c_k = sum_ij Gamma_kij qd_i qd_j with Gamma from central finite
    differences of H, FD_RTOL relative to |H|_max |qd|_inf^2. Checked with a generic qd and
    with the zero-momentum qd."""
    for s in states:
        dH = fd_derivatives(lambda Q: sr.mass_matrix(robot, Q), s.q)
        for qd in (s.qd, s.qd0):
            c_fd, _ = christoffel(dH, qd)
            scale = np.abs(sr.mass_matrix(robot, s.q)).max() * np.abs(qd).max() ** 2
            assert_rel_close(sr.nonlinear_terms(robot, s.q, qd), c_fd, FD_RTOL, scale)


def test_mass_matrix_time_derivative_minus_twice_coriolis_is_skew(robot, states) -> None:
    """Hdot - 2C is skew-symmetric with C_kj = sum_i Gamma_kij qd_i (FD). With C built from
    Christoffel symbols this is an identity, so the content is that our c equals C qd (tested
    above) and the power identity qd^T Hdot qd = 2 qd^T c for our c. FD_RTOL relative to
    |Hdot|_max (skew) and |Hdot|_max |qd|_inf^2 (power)."""
    for s in states:
        dH = fd_derivatives(lambda Q: sr.mass_matrix(robot, Q), s.q)
        H_dot = np.einsum("lij,l->ij", dH, s.qd)
        _, C = christoffel(dH, s.qd)
        N = H_dot - 2 * C
        scale = np.abs(H_dot).max()
        assert_rel_close(N + N.T, 0.0, FD_RTOL, scale)
        power = s.qd @ H_dot @ s.qd - 2 * s.qd @ sr.nonlinear_terms(robot, s.q, s.qd)
        assert_rel_close(power, 0.0, FD_RTOL, scale * np.abs(s.qd).max() ** 2)


def test_end_effector_jacobian_matches_finite_differences(robot, states) -> None:
    """d r_e / dq equals central differences of end_effector, FD_RTOL relative to the
    largest Jacobian entry."""
    for s in states:
        J = sr.end_effector_jacobian(robot, s.q)
        J_fd = fd_derivatives(lambda Q: sr.end_effector(robot, Q), s.q).T
        assert_rel_close(J, J_fd, FD_RTOL, np.abs(J).max())


def test_end_effector_jacobian_matches_independent_kinematics(robot, states, body_frames) -> None:
    """r_e from the spec 1.2 chain written out in conftest; J[:, 2 + k] = S (r_e - pivot_k)
    with pivot_0 = r0, pivot_k = J_k (spec 1.2), both to 1e-12."""
    for s in states:
        f = body_frames(robot, s.q)
        np.testing.assert_allclose(sr.end_effector(robot, s.q), f.ee, rtol=1e-12, atol=1e-12)
        pivots = np.vstack([s.q[:2], f.joints])
        d = f.ee - pivots
        J_ref = np.hstack([np.eye(2), np.vstack([-d[:, 1], d[:, 0]])])
        np.testing.assert_allclose(
            sr.end_effector_jacobian(robot, s.q), J_ref, rtol=1e-12, atol=1e-12
        )


def test_generalized_jacobian_gives_end_effector_velocity(robot, states) -> None:
    """Spec 1.7 / 8.3: J* qd_m equals the FD end-effector velocity along q(t) = q + t qd with
    qd = [zero-momentum base rates; qd_m], FD_RTOL relative to |J*|_max |qd_m|_inf."""
    for s in states:
        xdot_fd = (
            sr.end_effector(robot, s.q + FD_STEP * s.qd0)
            - sr.end_effector(robot, s.q - FD_STEP * s.qd0)
        ) / (2 * FD_STEP)
        J_star = sr.generalized_jacobian(robot, s.q)
        scale = np.abs(J_star).max() * np.abs(s.qd_m).max()
        assert_rel_close(J_star @ s.qd_m, xdot_fd, FD_RTOL, scale)


def test_generalized_jacobian_is_schur_formula(robot, states) -> None:
    """Spec 1.7: J* = J_m - J_b H_b^-1 H_bm (numpy solve on our H and J), to 1e-10."""
    for s in states:
        H = sr.mass_matrix(robot, s.q)
        J = sr.end_effector_jacobian(robot, s.q)
        X = np.linalg.solve(H[:3, :3], H[:3, 3:])
        np.testing.assert_allclose(
            sr.generalized_jacobian(robot, s.q), J[:, 3:] - J[:, :3] @ X, rtol=1e-10, atol=1e-10
        )
        np.testing.assert_allclose(
            sr.reduced_inertia(robot, s.q), H[3:, 3:] - H[:3, 3:].T @ X, rtol=1e-10, atol=1e-10
        )


def test_reduced_model_reproduces_full_joint_accelerations(robot, states) -> None:
    """Spec 1.8 / 8.4: with zero-momentum qd, solve(H*, tau - c*) equals the joint rows of
    forward_dynamics, to 1e-10 relative to max(1, |qdd_m|_inf)."""
    for s in states:
        H_star = sr.reduced_inertia(robot, s.q)
        c_star = sr.reduced_nonlinear_terms(robot, s.q, s.qd_m)
        qdd_m = np.linalg.solve(H_star, s.tau - c_star)
        qdd = sr.forward_dynamics(robot, s.q, s.qd0, s.tau)
        assert_rel_close(qdd[3:], qdd_m, 1e-10, max(1.0, np.abs(qdd_m).max()))


def test_reduced_inertia_independent_of_base_pose(robot, states, rng) -> None:
    """Spec 1.8: H* depends on q_m only: changing x0, y0, theta0 changes it by rounding only
    (1e-12 relative to |H*|_max). J* is independent of x0, y0 (same tolerance)."""
    for s in states:
        H_star = sr.reduced_inertia(robot, s.q)
        J_star = sr.generalized_jacobian(robot, s.q)
        moved = s.q.copy()
        moved[:3] = rng.uniform(-5.0, 5.0, 3)
        assert_rel_close(sr.reduced_inertia(robot, moved), H_star, 1e-12, np.abs(H_star).max())
        moved[2] = s.q[2]
        assert_rel_close(sr.generalized_jacobian(robot, moved), J_star, 1e-12, np.abs(J_star).max())


def test_reduced_bias_is_christoffel_form_of_reduced_inertia(robot, states) -> None:
    """Spec 1.8 / 8.4: c*_k = sum_ij Gamma*_kij qd_i qd_j with Gamma* from central FD of H*
    in q_m, FD_RTOL relative to |H*|_max |qd_m|_inf^2."""
    for s in states:

        def h_star(Qm: np.ndarray, q: np.ndarray = s.q) -> np.ndarray:
            return sr.reduced_inertia(robot, np.hstack([np.broadcast_to(q[:3], (len(Qm), 3)), Qm]))

        dH = fd_derivatives(h_star, s.q[3:])
        c_fd, _ = christoffel(dH, s.qd_m)
        scale = np.abs(sr.reduced_inertia(robot, s.q)).max() * np.abs(s.qd_m).max() ** 2
        assert_rel_close(sr.reduced_nonlinear_terms(robot, s.q, s.qd_m), c_fd, FD_RTOL, scale)


def test_reduced_inertia_rate_minus_twice_coriolis_is_skew(robot, states) -> None:
    """Spec 1.8: Hdot* - 2C* is skew-symmetric, C*_kj = sum_i Gamma*_kij qd_i (FD), and for
    our c* the power identity qd_m^T Hdot* qd_m = 2 qd_m^T c* holds (the content of the
    property, as c* = C* qd_m is tested above). FD_RTOL relative to |H*|_max |qd_m|_inf
    (skew) and |H*|_max |qd_m|_inf^3 (power)."""
    for s in states:

        def h_star(Qm: np.ndarray, q: np.ndarray = s.q) -> np.ndarray:
            return sr.reduced_inertia(robot, np.hstack([np.broadcast_to(q[:3], (len(Qm), 3)), Qm]))

        dH = fd_derivatives(h_star, s.q[3:])
        H_dot = np.einsum("lij,l->ij", dH, s.qd_m)
        _, C = christoffel(dH, s.qd_m)
        N = H_dot - 2 * C
        scale = np.abs(sr.reduced_inertia(robot, s.q)).max() * np.abs(s.qd_m).max()
        assert_rel_close(N + N.T, 0.0, FD_RTOL, scale)
        c_star = sr.reduced_nonlinear_terms(robot, s.q, s.qd_m)
        power = s.qd_m @ H_dot @ s.qd_m - 2 * s.qd_m @ c_star
        assert_rel_close(power, 0.0, FD_RTOL, scale * np.abs(s.qd_m).max() ** 2)


def test_zero_momentum_base_velocity_gives_zero_momentum(robot, states) -> None:
    """Spec 1.6: with qd_b = zero_momentum_base_velocity, P = 0 and L_O = 0 to 1e-12."""
    for s in states:
        P, L = sr.momentum(robot, s.q, s.qd0)
        np.testing.assert_allclose(P, 0.0, atol=1e-12)
        assert abs(float(L)) < 1e-12


def test_momentum_is_first_rows_of_generalized_momentum(robot, states) -> None:
    """Spec 1.6: P = (H qd)[0:2] and L_O = (H qd)[2] + (r0 x P)_z, to 1e-12."""
    for s in states:
        h = sr.mass_matrix(robot, s.q) @ s.qd
        P, L = sr.momentum(robot, s.q, s.qd)
        np.testing.assert_allclose(P, h[:2], rtol=1e-12, atol=1e-12)
        L_ref = h[2] + s.q[0] * h[1] - s.q[1] * h[0]
        assert float(L) == pytest.approx(L_ref, rel=1e-12, abs=1e-12)


def test_kinetic_energy_is_quadratic_form(robot, states) -> None:
    """T = 1/2 qd^T H qd, to 1e-12 relative."""
    for s in states:
        T = 0.5 * s.qd @ sr.mass_matrix(robot, s.q) @ s.qd
        assert float(sr.kinetic_energy(robot, s.q, s.qd)) == pytest.approx(T, rel=1e-12)


def test_kinetic_energy_from_body_velocities(robot, states, body_frames) -> None:
    """T = 1/2 sum_i (m_i |v_i|^2 + I_i Omega_i^2) with v_i from central FD of the body CoMs
    of the independent kinematics (conftest) along qd, FD_RTOL relative."""
    masses = np.array([robot.base_mass, *robot.link_masses])
    inertias = np.array([robot.base_inertia, *robot.link_inertias])
    for s in states:
        v = (
            body_frames(robot, s.q + FD_STEP * s.qd).com
            - body_frames(robot, s.q - FD_STEP * s.qd).com
        ) / (2 * FD_STEP)
        omega = np.cumsum(s.qd[2:])
        T = 0.5 * (masses @ np.sum(v**2, axis=1) + inertias @ omega**2)
        assert float(sr.kinetic_energy(robot, s.q, s.qd)) == pytest.approx(T, rel=FD_RTOL)


def test_center_of_mass(robot, states, body_frames) -> None:
    """r_G = sum_i m_i r_i / M from the independent kinematics, to 1e-12; its FD rate along
    qd equals P / M (FD_RTOL relative to |P|/M)."""
    masses = np.array([robot.base_mass, *robot.link_masses])
    for s in states:
        r_G = masses @ body_frames(robot, s.q).com / robot.total_mass
        np.testing.assert_allclose(sr.center_of_mass(robot, s.q), r_G, rtol=1e-12, atol=1e-12)
        rate = (
            sr.center_of_mass(robot, s.q + FD_STEP * s.qd)
            - sr.center_of_mass(robot, s.q - FD_STEP * s.qd)
        ) / (2 * FD_STEP)
        P, _ = sr.momentum(robot, s.q, s.qd)
        v_G = P / robot.total_mass
        assert_rel_close(rate, v_G, FD_RTOL, max(np.abs(v_G).max(), 1e-3))


def test_forward_dynamics_satisfies_equations_of_motion(robot, states) -> None:
    """Spec 1.5: H qdd + c = [0, 0, 0, tau] (base unactuated), to 1e-10 relative to
    max(1, |c|_inf, |tau|_inf)."""
    for s in states:
        qdd = sr.forward_dynamics(robot, s.q, s.qd, s.tau)
        c = sr.nonlinear_terms(robot, s.q, s.qd)
        lhs = sr.mass_matrix(robot, s.q) @ qdd + c
        scale = max(1.0, np.abs(c).max(), np.abs(s.tau).max())
        assert_rel_close(lhs, np.concatenate([np.zeros(3), s.tau]), 1e-10, scale)


def test_forward_dynamics_conserves_momentum_and_balances_power(robot, states) -> None:
    """Spec 1.5-1.6: along (qd, qdd = forward_dynamics), dP/dt = 0 and dL_O/dt = 0, and
    dT/dt = qd_m . tau (central FD in time along (q + t qd, qd + t qdd)), FD_RTOL relative
    to |H|_max |qd|_inf max(|qd|_inf, |qdd|_inf) (momentum) and that times |qd|_inf (power)."""
    for s in states:
        qdd = sr.forward_dynamics(robot, s.q, s.qd, s.tau)
        ahead = (s.q + FD_STEP * s.qd, s.qd + FD_STEP * qdd)
        behind = (s.q - FD_STEP * s.qd, s.qd - FD_STEP * qdd)
        P1, L1 = sr.momentum(robot, *ahead)
        P0, L0 = sr.momentum(robot, *behind)
        rate = np.append(P1 - P0, L1 - L0) / (2 * FD_STEP)
        v = np.abs(s.qd).max()
        scale = np.abs(sr.mass_matrix(robot, s.q)).max() * v * max(v, np.abs(qdd).max())
        assert_rel_close(rate, 0.0, FD_RTOL, scale)
        T_rate = (sr.kinetic_energy(robot, *ahead) - sr.kinetic_energy(robot, *behind)) / (
            2 * FD_STEP
        )
        assert_rel_close(T_rate, s.qd[3:] @ s.tau, FD_RTOL, scale * v)


def test_mount_angle_is_an_offset_of_the_first_joint(robot, states) -> None:
    """A mount angle alpha is the same robot with alpha = 0 and q1 + alpha: every quantity
    agrees to 1e-12 (relative to its largest entry; only the order of additions differs)."""
    flat = dataclasses.replace(robot, mount_angle=0.0)
    for s in states:
        q = s.q.copy()
        q[3] += robot.mount_angle
        pairs = [
            (sr.mass_matrix(robot, s.q), sr.mass_matrix(flat, q)),
            (sr.nonlinear_terms(robot, s.q, s.qd), sr.nonlinear_terms(flat, q, s.qd)),
            (sr.end_effector(robot, s.q), sr.end_effector(flat, q)),
            (sr.end_effector_jacobian(robot, s.q), sr.end_effector_jacobian(flat, q)),
            (sr.center_of_mass(robot, s.q), sr.center_of_mass(flat, q)),
            (
                sr.forward_dynamics(robot, s.q, s.qd, s.tau),
                sr.forward_dynamics(flat, q, s.qd, s.tau),
            ),
            (sr.generalized_jacobian(robot, s.q), sr.generalized_jacobian(flat, q)),
            (sr.reduced_inertia(robot, s.q), sr.reduced_inertia(flat, q)),
            (
                sr.reduced_nonlinear_terms(robot, s.q, s.qd_m),
                sr.reduced_nonlinear_terms(flat, q, s.qd_m),
            ),
        ]
        for ours, offset in pairs:
            assert_rel_close(ours, offset, 1e-12, max(1.0, np.abs(offset).max()))
