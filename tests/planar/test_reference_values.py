"""Reference values and closed forms of the design specification (section 1 and section 8).

Two kinds of check:

* the numbers printed in the spec (prototype regression values, spec 1.3, 1.7, 5.3 and 8.10),
  each to its printed precision: abs 1e-6 where printed to 6 decimals, 1e-5 for 5 decimals,
  1e-7 for 7 decimals;
* the spec's closed forms for the two-link robot (H of 1.3, c of 1.4, the virtual manipulator
  of 1.7, the reduced model of 1.8, the base position of 1.6), written out in this file and
  compared with the general-n kernels at random states to 1e-12 (rtol and atol; the entries
  are O(1) to O(100), so this is a few hundred ulps).
"""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sr

Q_REF = np.array([0.1, -0.2, 0.3, 0.7, 1.9])  # spec 1.3 and 8.10
QD_M_REF = np.array([0.4, -0.6])  # spec 8.10
Q0 = np.array([0.0, 0.0, 0.0, np.pi / 4, 2 * np.pi / 3])  # spec 5.3, q(0)
CLOSED_FORM_TOL = {"rtol": 1e-12, "atol": 1e-12}
S = np.array([[0.0, -1.0], [1.0, 0.0]])


def rot(theta: float) -> np.ndarray:
    """R(theta), the planar rotation."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def e(angle: float) -> np.ndarray:
    """e(angle) = [cos, sin]."""
    return np.array([np.cos(angle), np.sin(angle)])


def e_prime(angle: float) -> np.ndarray:
    """e'(angle) = [-sin, cos]."""
    return np.array([-np.sin(angle), np.cos(angle)])


@pytest.fixture
def paper() -> sr.PlanarRobot:
    """The nominal robot of Table 1 (spec 1.1)."""
    return sr.paper2015()


# ----------------------------------------------------------------------- printed spec numbers


def test_mass_matrix_reference_value(paper: sr.PlanarRobot) -> None:
    """H at q = [0.1, -0.2, 0.3, 0.7, 1.9], nominal parameters (spec 1.3), abs 1e-6."""
    expected = np.array(
        [
            [47, 0, -6.14091, -5.106589, -0.478499],
            [0, 47, 4.373424, 1.029746, -1.941916],
            [-6.14091, 4.373424, 15.949696, 6.286269, -0.170468],
            [-5.106589, 1.029746, 6.286269, 5.039842, 0.686421],
            [-0.478499, -1.941916, -0.170468, 0.686421, 1.333],
        ]
    )
    np.testing.assert_allclose(sr.mass_matrix(paper, Q_REF), expected, rtol=0, atol=1e-6)


def test_zero_momentum_state_reference_values(paper: sr.PlanarRobot) -> None:
    """Spec 8.10 at q = [0.1, -0.2, 0.3, 0.7, 1.9], qd_m = [0.4, -0.6] (nominal), abs 1e-6:
    qd_b, c (at the zero-momentum qd), r_e, r_G, J*, H*, c*."""
    qd_b = sr.zero_momentum_base_velocity(paper, Q_REF, QD_M_REF)
    qd = np.concatenate([qd_b, QD_M_REF])
    tol = {"rtol": 0, "atol": 1e-6}
    np.testing.assert_allclose(qd_b, [0.017491, -0.019410, -0.152009], **tol)
    np.testing.assert_allclose(
        sr.nonlinear_terms(paper, Q_REF, qd),
        [-0.019394, -0.367817, -0.238099, -0.065271, 0.128306],
        **tol,
    )
    np.testing.assert_allclose(sr.end_effector(paper, Q_REF), [0.147012, 1.028480], **tol)
    np.testing.assert_allclose(sr.center_of_mass(paper, Q_REF), [0.193052, -0.069342], **tol)
    np.testing.assert_allclose(
        sr.generalized_jacobian(paper, Q_REF),
        [[-0.560714, -0.232963], [-0.435314, -0.929804]],
        **tol,
    )
    np.testing.assert_allclose(
        sr.reduced_inertia(paper, Q_REF), [[2.392885, 0.696571], [0.696571, 1.247708]], **tol
    )
    np.testing.assert_allclose(
        sr.reduced_nonlinear_terms(paper, Q_REF, QD_M_REF), [0.018022, 0.112179], **tol
    )


def test_initial_configuration_reference_values(paper: sr.PlanarRobot) -> None:
    """Spec 8.10 at q(0) = [0, 0, 0, pi/4, 2pi/3]: J*, H* (abs 1e-6) and det J* = 0.43331
    (printed to 5 decimals, abs 1e-5)."""
    J = sr.generalized_jacobian(paper, Q0)
    np.testing.assert_allclose(J, [[-0.573928, -0.276993], [-0.343230, -0.920637]], atol=1e-6)
    assert np.linalg.det(J) == pytest.approx(0.43331, abs=1e-5)
    np.testing.assert_allclose(
        sr.reduced_inertia(paper, Q0), [[2.241005, 0.521237], [0.521237, 1.232595]], atol=1e-6
    )


def test_initial_configuration_positions(paper: sr.PlanarRobot) -> None:
    """Spec 5.3 at q(0): r_G = [0.1161114, 0.0937601], x(0) = [0.2411810, 0.9659258] and the
    polar angle of x(0) about r_G, 1.4283662 rad (printed to 7 decimals, abs 1e-7)."""
    r_G = sr.center_of_mass(paper, Q0)
    x = sr.end_effector(paper, Q0)
    np.testing.assert_allclose(r_G, [0.1161114, 0.0937601], rtol=0, atol=1e-7)
    np.testing.assert_allclose(x, [0.2411810, 0.9659258], rtol=0, atol=1e-7)
    assert np.arctan2(*(x - r_G)[::-1]) == pytest.approx(1.4283662, abs=1e-7)


def test_total_momentum_of_reference_state_is_zero(paper: sr.PlanarRobot) -> None:
    """Spec 1.6: the 8.10 reference state, built with the zero-momentum base rates, has
    P = 0 and L_O = 0 (abs 1e-14; entries of H q-dot are sums of O(1) terms)."""
    qd = np.concatenate([sr.zero_momentum_base_velocity(paper, Q_REF, QD_M_REF), QD_M_REF])
    P, L = sr.momentum(paper, Q_REF, qd)
    np.testing.assert_allclose(P, 0.0, atol=1e-14)
    assert abs(float(L)) < 1e-14


# ------------------------------------------------------------------ two-link closed forms


def robots_for_closed_forms() -> list[sr.PlanarRobot]:
    """The paper robot and two random two-link robots with mount angle 0 (the closed forms
    assume it). The random ones use seeds 11 and 12."""
    out = [sr.paper2015()]
    for seed in (11, 12):
        rng = np.random.default_rng(seed)
        out.append(
            sr.planar_robot(
                base_mass=rng.uniform(5, 100),
                base_inertia=rng.uniform(1, 20),
                b0=rng.uniform(0, 1),
                link_masses=rng.uniform(0.5, 10, 2),
                link_inertias=rng.uniform(0.05, 10, 2),
                a=rng.uniform(0.05, 1, 2),
                b=rng.uniform(0.05, 1, 2),
            )
        )
    return out


CLOSED_FORM_ROBOTS = robots_for_closed_forms()
ROBOT_IDS = ["paper2015", "random11", "random12"]


def random_states(seed: int, count: int = 5) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` states (q, qd) of a two-link robot from seed ``seed``: positions in [-2, 2],
    angles in [-pi, pi), rates in [-1.5, 1.5]."""
    rng = np.random.default_rng(seed)
    return [
        (
            np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 3)]),
            rng.uniform(-1.5, 1.5, 5),
        )
        for _ in range(count)
    ]


def mass_moments(r: sr.PlanarRobot) -> tuple[float, float, float]:
    """beta0, beta1, beta2 of spec 1.3."""
    (m1, m2), (a1, a2), (L1, _) = r.link_masses, r.a, r.link_lengths
    return (m1 + m2) * r.b0, m1 * a1 + m2 * L1, m2 * a2


def closed_form_mass_matrix(r: sr.PlanarRobot, q: np.ndarray) -> np.ndarray:
    """H of spec 1.3, entry by entry."""
    (m1, m2), (I1, I2), (a1, a2), (L1, _) = r.link_masses, r.link_inertias, r.a, r.link_lengths
    b0, M = r.b0, r.total_mass
    beta0, beta1, beta2 = mass_moments(r)
    th, q1, q2 = q[2], q[3], q[4]
    p0, p1, p2 = th, th + q1, th + q1 + q2
    c1, c2, c12 = np.cos(q1), np.cos(q2), np.cos(q1 + q2)
    H = np.zeros((5, 5))
    H[0, 0] = H[1, 1] = M
    H[0, 2] = -(beta0 * np.sin(p0) + beta1 * np.sin(p1) + beta2 * np.sin(p2))
    H[1, 2] = beta0 * np.cos(p0) + beta1 * np.cos(p1) + beta2 * np.cos(p2)
    H[0, 3] = -(beta1 * np.sin(p1) + beta2 * np.sin(p2))
    H[1, 3] = beta1 * np.cos(p1) + beta2 * np.cos(p2)
    H[0, 4] = -beta2 * np.sin(p2)
    H[1, 4] = beta2 * np.cos(p2)
    d44 = I2 + m2 * a2**2
    d34 = d44 + m2 * a2 * L1 * c2
    d33 = I1 + m1 * a1**2 + I2 + m2 * (L1**2 + a2**2 + 2 * L1 * a2 * c2)
    H[4, 4], H[3, 4], H[3, 3] = d44, d34, d33
    H[2, 4] = d34 + b0 * beta2 * c12
    H[2, 3] = d33 + b0 * (beta1 * c1 + beta2 * c12)
    H[2, 2] = r.base_inertia + (m1 + m2) * b0**2 + d33 + 2 * b0 * (beta1 * c1 + beta2 * c12)
    return np.triu(H) + np.triu(H, 1).T


def closed_form_bias(r: sr.PlanarRobot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """c of spec 1.4 in the absolute rates Omega_0..2."""
    m2, a2, L1, b0 = r.link_masses[1], r.a[1], r.link_lengths[0], r.b0
    beta0, beta1, beta2 = mass_moments(r)
    th, q1, q2 = q[2], q[3], q[4]
    W0, W1, W2 = np.cumsum(qd[2:]) ** 2  # squared absolute rates
    A = m2 * a2 * L1 * np.sin(q2)
    B1 = b0 * beta1 * np.sin(q1)
    B2 = b0 * beta2 * np.sin(q1 + q2)
    c = np.empty(5)
    c[0:2] = -(beta0 * W0 * e(th) + beta1 * W1 * e(th + q1) + beta2 * W2 * e(th + q1 + q2))
    c[2] = -(A * (W2 - W1) + B1 * (W1 - W0) + B2 * (W2 - W0))
    c[3] = -A * (W2 - W1) + (B1 + B2) * W0
    c[4] = A * W1 + B2 * W0
    return c


def virtual_manipulator(r: sr.PlanarRobot) -> tuple[float, float, float]:
    """V0, V1, V2 of spec 1.7."""
    m1, (_, a2), (b1, b2) = r.link_masses[0], r.a, r.b
    m0, M, L1 = r.base_mass, r.total_mass, r.link_lengths[0]
    return m0 * r.b0 / M, (m0 * L1 + m1 * b1) / M, (m0 + m1) * a2 / M + b2


def reduced_closed_form(r: sr.PlanarRobot, q1: float, q2: float) -> tuple[float, ...]:
    """h00, h01, h02, h11, h12, h22 of spec 1.8."""
    m0, M, b0 = r.base_mass, r.total_mass, r.b0
    (m1, m2), (I1, I2), (a1, a2), (b1, _), (L1, _) = (
        r.link_masses,
        r.link_inertias,
        r.a,
        r.b,
        r.link_lengths,
    )
    K0 = m0 * (m1 + m2) * b0**2 / M
    K1 = (m0 * m1 * a1**2 + m0 * m2 * L1**2 + m1 * m2 * b1**2) / M
    K2 = (m0 + m1) * m2 * a2**2 / M
    P12 = m2 * a2 * (m0 * L1 + m1 * b1) / M
    P01 = m0 * b0 * (m1 * a1 + m2 * L1) / M
    P02 = m0 * m2 * a2 * b0 / M
    c1, c2, c12 = np.cos(q1), np.cos(q2), np.cos(q1 + q2)
    h22 = I2 + K2
    h12 = h22 + P12 * c2
    h11 = I1 + I2 + K1 + K2 + 2 * P12 * c2
    h02 = h12 + P02 * c12
    h01 = h11 + P01 * c1 + P02 * c12
    h00 = r.base_inertia + I1 + I2 + K0 + K1 + K2 + 2 * (P12 * c2 + P01 * c1 + P02 * c12)
    return h00, h01, h02, h11, h12, h22


def test_virtual_manipulator_nominal_numbers(paper: sr.PlanarRobot) -> None:
    """Spec 1.7: V0 = 0.42553, V1 = 0.88298, V2 = 0.95745 (5 decimals, abs 1e-5), and the
    virtual reach V0 + V1 + V2 = 2.27 m of spec 5.3 (abs 1e-2)."""
    V = virtual_manipulator(paper)
    np.testing.assert_allclose(V, [0.42553, 0.88298, 0.95745], rtol=0, atol=1e-5)
    assert sum(V) == pytest.approx(2.27, abs=1e-2)


@pytest.mark.parametrize("robot", CLOSED_FORM_ROBOTS, ids=ROBOT_IDS)
def test_mass_matrix_closed_form(robot: sr.PlanarRobot) -> None:
    """The general-n H equals the two-link closed form of spec 1.3 at 5 random states
    (seed 21), to 1e-12."""
    for q, _ in random_states(21):
        np.testing.assert_allclose(
            sr.mass_matrix(robot, q), closed_form_mass_matrix(robot, q), **CLOSED_FORM_TOL
        )


@pytest.mark.parametrize("robot", CLOSED_FORM_ROBOTS, ids=ROBOT_IDS)
def test_nonlinear_terms_closed_form(robot: sr.PlanarRobot) -> None:
    """The general-n c equals the closed form of spec 1.4 at 5 random states and rates
    (seed 22), to 1e-12."""
    for q, qd in random_states(22):
        np.testing.assert_allclose(
            sr.nonlinear_terms(robot, q, qd), closed_form_bias(robot, q, qd), **CLOSED_FORM_TOL
        )


@pytest.mark.parametrize("robot", CLOSED_FORM_ROBOTS, ids=ROBOT_IDS)
def test_virtual_manipulator_closed_form(robot: sr.PlanarRobot) -> None:
    """Spec 1.7 at 5 random states (seed 23), to 1e-12: r_e - r_G = R(theta0) p(q_m) and
    J* = R(theta0) [dp/dq_m - (S p)[h01, h02]/h00] (h from spec 1.8)."""
    V0, V1, V2 = virtual_manipulator(robot)
    for q, _ in random_states(23):
        th, q1, q2 = q[2], q[3], q[4]
        p = V0 * e(0.0) + V1 * e(q1) + V2 * e(q1 + q2)
        dp = np.column_stack([V1 * e_prime(q1) + V2 * e_prime(q1 + q2), V2 * e_prime(q1 + q2)])
        h00, h01, h02, *_ = reduced_closed_form(robot, q1, q2)
        J_B = dp - np.outer(S @ p, [h01, h02]) / h00
        offset = sr.end_effector(robot, q) - sr.center_of_mass(robot, q)
        np.testing.assert_allclose(offset, rot(th) @ p, **CLOSED_FORM_TOL)
        np.testing.assert_allclose(
            sr.generalized_jacobian(robot, q), rot(th) @ J_B, **CLOSED_FORM_TOL
        )


@pytest.mark.parametrize("robot", CLOSED_FORM_ROBOTS, ids=ROBOT_IDS)
def test_reduced_model_closed_form(robot: sr.PlanarRobot) -> None:
    """Spec 1.8 at 5 random states (seed 24), to 1e-12: H* = [[h11, h12], [h12, h22]]
    - [h01, h02]^T [h01, h02]/h00 and theta0_dot = -(h01 qd1 + h02 qd2)/h00."""
    for q, qd in random_states(24):
        h00, h01, h02, h11, h12, h22 = reduced_closed_form(robot, q[3], q[4])
        g = np.array([h01, h02])
        H_star = np.array([[h11, h12], [h12, h22]]) - np.outer(g, g) / h00
        np.testing.assert_allclose(sr.reduced_inertia(robot, q), H_star, **CLOSED_FORM_TOL)
        qd_b = sr.zero_momentum_base_velocity(robot, q, qd[3:])
        assert qd_b[2] == pytest.approx(-(g @ qd[3:]) / h00, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("robot", CLOSED_FORM_ROBOTS, ids=ROBOT_IDS)
def test_base_position_from_center_of_mass(robot: sr.PlanarRobot) -> None:
    """Spec 1.6 at 5 random states (seed 25), to 1e-12:
    r0 = r_G - R(theta0) [beta0 e(0) + beta1 e(q1) + beta2 e(q1+q2)] / M."""
    beta0, beta1, beta2 = mass_moments(robot)
    for q, _ in random_states(25):
        moment = beta0 * e(0.0) + beta1 * e(q[3]) + beta2 * e(q[3] + q[4])
        r0 = sr.center_of_mass(robot, q) - rot(q[2]) @ moment / robot.total_mass
        np.testing.assert_allclose(r0, q[:2], **CLOSED_FORM_TOL)
