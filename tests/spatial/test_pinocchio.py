"""Cross-check of the spatial dynamics against Pinocchio (free-flyer root joint), to 1e-10.

Random trees from :func:`random_spatial_robot` (random joint types including prismatic and
continuous, random unit axes, rotated and offset joint origins, inertial origins away from the
body frames, rotated inertias) are built in Pinocchio programmatically (``conftest``), with
the same q and v layout. Topologies: a single joint, a chain, a chain that branches in the
middle (body 2 carries two sub-chains), and random parents. The shipped URDF models are also
compared with ``pinocchio.buildModelFromUrdf``, through the layout maps of ``conftest``.

Pinocchio's CRBA, RNEA, ABA, frame Jacobians and centroidal momentum share no code with the
kernels, so agreement to 1e-10 (relative to the largest entry, floored at 1) at random states
is strong evidence that both are right.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sp

pin = pytest.importorskip("pinocchio")

N_STATES = 3
TOPOLOGIES = {
    "single": (1, [0]),
    "chain": (6, list(range(6))),
    "branch": (7, [0, 1, 2, 3, 2, 5, 6]),
    "random5": (5, None),
    "random12": (12, None),
}
CASES = [(name, seed) for name in TOPOLOGIES for seed in (0, 1)]
REFERENCES = {
    "local_world_aligned": pin.LOCAL_WORLD_ALIGNED,
    "local": pin.LOCAL,
    "world": pin.WORLD,
}


@pytest.fixture(params=CASES, ids=[f"{name}-seed{seed}" for name, seed in CASES])
def case(request, pin_model, spatial_state) -> tuple:
    """(robot, pinocchio model, data, states) of one random tree."""
    name, seed = request.param
    rng = np.random.default_rng(seed)
    n, parents = TOPOLOGIES[name]
    robot = sp.random_spatial_robot(rng, n, parents=parents, prismatic=0.3)
    model = pin_model(robot)
    states = [spatial_state(rng, robot) for _ in range(N_STATES)]
    return robot, model, model.createData(), states


def test_model_layout(case) -> None:
    """nq = 7 + n, nv = 6 + n, the same total mass."""
    robot, model, _, _ = case
    assert (model.nq, model.nv) == (robot.nq, robot.nv)
    assert pin.computeTotalMass(model) == pytest.approx(robot.total_mass, rel=1e-14)


def test_mass_matrix_matches_crba(case, pin_mass_matrix, assert_close) -> None:
    """H(q) equals Pinocchio's CRBA, base blocks included, to 1e-10."""
    robot, model, data, states = case
    for s in states:
        assert_close(sp.mass_matrix(robot, s.q), pin_mass_matrix(model, data, s.q))


def test_nonlinear_terms_match_rnea(case, assert_close) -> None:
    """c(q, v) equals RNEA(q, v, 0) with zero gravity, to 1e-10."""
    robot, model, data, states = case
    for s in states:
        c_pin = pin.rnea(model, data, s.q, s.v, np.zeros(model.nv))
        assert_close(sp.nonlinear_terms(robot, s.q, s.v), c_pin)


def test_forward_dynamics_matches_aba(case, assert_close) -> None:
    """forward_dynamics equals ABA with generalized force [0 (6), tau], to 1e-10."""
    robot, model, data, states = case
    for s in states:
        a_pin = pin.aba(model, data, s.q, s.v, np.concatenate([np.zeros(6), s.tau]))
        assert_close(sp.forward_dynamics(robot, s.q, s.v, s.tau), a_pin)


def test_frame_placements_match(case, pin_frame, assert_close) -> None:
    """The world placement of every body and extra frame equals Pinocchio's oMf."""
    robot, model, data, states = case
    for s in states:
        pin.framesForwardKinematics(model, data, s.q)
        for name in robot.all_frames:
            T_pin = data.oMf[pin_frame(model, robot, name)].homogeneous
            assert_close(sp.end_effector_pose(robot, s.q, frame=name), T_pin)
            assert_close(sp.end_effector(robot, s.q, frame=name), T_pin[:3, 3])


@pytest.mark.parametrize("reference", list(REFERENCES))
def test_frame_jacobians_match(case, reference, pin_frame, assert_close) -> None:
    """Frame Jacobians of the end-effectors and of the last body, in Pinocchio's three
    reference frames, to 1e-10."""
    robot, model, data, states = case
    for s in states:
        for name in (*robot.end_effectors, robot.body_names[-1]):
            fid = pin_frame(model, robot, name)
            J_pin = pin.computeFrameJacobian(model, data, s.q, fid, REFERENCES[reference])
            J = sp.end_effector_jacobian(robot, s.q, frame=name, reference=reference)
            assert_close(J, J_pin)


def test_reduced_model_matches_schur_complement(case, pin_mass_matrix, assert_close) -> None:
    """J* = J_m - J_b M_b^-1 M_bm (6 x n and 3 x n), H* = M_m - M_bm^T M_b^-1 M_bm,
    v_b = -M_b^-1 M_bm v_m and c* = c_m - M_bm^T M_b^-1 c_b (c from RNEA at [v_b, v_m]), all
    from Pinocchio's CRBA, RNEA and frame Jacobian with numpy solves, to 1e-10."""
    robot, model, data, states = case
    fid = model.getFrameId(robot.end_effectors[0])
    for s in states:
        M = pin_mass_matrix(model, data, s.q)
        J = pin.computeFrameJacobian(model, data, s.q, fid, pin.LOCAL_WORLD_ALIGNED)
        X = np.linalg.solve(M[:6, :6], M[:6, 6:])
        v_b = -X @ s.v_m
        c = pin.rnea(model, data, s.q, np.concatenate([v_b, s.v_m]), np.zeros(model.nv))
        J_star = J[:, 6:] - J[:, :6] @ X
        assert_close(sp.generalized_jacobian(robot, s.q), J_star)
        assert_close(sp.generalized_jacobian(robot, s.q, position_only=True), J_star[:3])
        assert_close(sp.reduced_inertia(robot, s.q), M[6:, 6:] - M[:6, 6:].T @ X)
        assert_close(sp.zero_momentum_base_velocity(robot, s.q, s.v_m), v_b)
        assert_close(sp.reduced_nonlinear_terms(robot, s.q, s.v_m), c[6:] - X.T @ c[:6])


def test_momentum_energy_and_center_of_mass_match(case, assert_close) -> None:
    """P and L_O = L_G + r_G x P (Pinocchio's centroidal momentum about the CoM), r_G and T."""
    robot, model, data, states = case
    for s in states:
        h_G = pin.computeCentroidalMomentum(model, data, s.q, s.v)
        r_G = pin.centerOfMass(model, data, s.q)
        P, L = sp.momentum(robot, s.q, s.v)
        assert_close(P, h_G.linear)
        assert_close(L, h_G.angular + np.cross(r_G, h_G.linear))
        assert_close(sp.center_of_mass(robot, s.q), r_G)
        assert_close(
            sp.kinetic_energy(robot, s.q, s.v), pin.computeKineticEnergy(model, data, s.q, s.v)
        )


def test_configuration_derivative_matches_integrate(case, assert_close) -> None:
    """dq/dt equals the derivative of Pinocchio's integrate(q, v t) at t = 0 (the free-flyer
    exponential map), by central differences, to 1e-8."""
    robot, model, _, states = case
    eps = 1e-6
    for s in states:
        fd = (pin.integrate(model, s.q, eps * s.v) - pin.integrate(model, s.q, -eps * s.v)) / (
            2 * eps
        )
        assert_close(sp.configuration_derivative(robot, s.q, s.v), fd, tol=1e-8)


@pytest.mark.parametrize("name", ["satellite_7dof", "satellite_two_arms"])
def test_shipped_urdfs_match_pinocchio_urdf_parser(
    name, urdf_case, spatial_state, pin_mass_matrix, assert_close
) -> None:
    """load_urdf and pinocchio.buildModelFromUrdf (fixed joints merged by Pinocchio, continuous
    joints as (cos, sin)) give the same mass, H, c, ABA, end-effector placements and
    Jacobians, and J*, to 1e-10, at random states."""
    robot, model, perm, to_pin_q = urdf_case(sp.model_path(name))
    data = model.createData()
    assert pin.computeTotalMass(model) == pytest.approx(robot.total_mass, rel=1e-14)
    rng = np.random.default_rng(7)
    for _ in range(N_STATES):
        s = spatial_state(rng, robot)
        qp = to_pin_q(s.q)
        vp = np.zeros(model.nv)
        vp[perm] = s.v
        tau_p = np.zeros(model.nv)
        tau_p[perm[6:]] = s.tau
        M = pin_mass_matrix(model, data, qp)[np.ix_(perm, perm)]
        assert_close(sp.mass_matrix(robot, s.q), M)
        assert_close(
            sp.nonlinear_terms(robot, s.q, s.v), pin.rnea(model, data, qp, vp, 0 * vp)[perm]
        )
        assert_close(
            sp.forward_dynamics(robot, s.q, s.v, s.tau), pin.aba(model, data, qp, vp, tau_p)[perm]
        )
        pin.framesForwardKinematics(model, data, qp)
        X = np.linalg.solve(M[:6, :6], M[:6, 6:])
        for ee in robot.end_effectors:
            fid = model.getFrameId(ee)
            assert_close(sp.end_effector_pose(robot, s.q, frame=ee), data.oMf[fid].homogeneous)
            J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, perm]
            assert_close(sp.end_effector_jacobian(robot, s.q, frame=ee), J)
            assert_close(sp.generalized_jacobian(robot, s.q, frame=ee), J[:, 6:] - J[:, :6] @ X)
