"""Batching, argument checks, model validation and identities of the spatial API."""

from __future__ import annotations

import re

import numpy as np
import pytest

import spacerobot as sp

N = 4


@pytest.fixture(scope="module")
def robot() -> sp.SpatialRobot:
    return sp.random_spatial_robot(np.random.default_rng(0), 6, parents=[0, 1, 2, 1, 4, 5])


@pytest.fixture
def batch(robot, spatial_state) -> tuple:
    rng = np.random.default_rng(1)
    states = [spatial_state(rng, robot) for _ in range(N)]
    return tuple(np.array([getattr(s, f) for s in states]) for f in ("q", "v", "v_m", "tau"))


FUNCTIONS = {
    "mass_matrix": lambda r, q, v, vm, tau: sp.mass_matrix(r, q),
    "nonlinear_terms": lambda r, q, v, vm, tau: sp.nonlinear_terms(r, q, v),
    "forward_dynamics": lambda r, q, v, vm, tau: sp.forward_dynamics(r, q, v, tau),
    "end_effector_pose": lambda r, q, v, vm, tau: sp.end_effector_pose(r, q, frame="body3"),
    "end_effector": lambda r, q, v, vm, tau: sp.end_effector(r, q),
    "end_effector_jacobian": lambda r, q, v, vm, tau: sp.end_effector_jacobian(
        r, q, reference="local"
    ),
    "generalized_jacobian": lambda r, q, v, vm, tau: sp.generalized_jacobian(
        r, q, position_only=True
    ),
    "reduced_inertia": lambda r, q, v, vm, tau: sp.reduced_inertia(r, q),
    "reduced_nonlinear_terms": lambda r, q, v, vm, tau: sp.reduced_nonlinear_terms(r, q, vm),
    "zero_momentum_base_velocity": lambda r, q, v, vm, tau: sp.zero_momentum_base_velocity(
        r, q, vm
    ),
    "momentum": lambda r, q, v, vm, tau: np.concatenate(sp.momentum(r, q, v), axis=-1),
    "center_of_mass": lambda r, q, v, vm, tau: sp.center_of_mass(r, q),
    "kinetic_energy": lambda r, q, v, vm, tau: sp.kinetic_energy(r, q, v),
    "configuration_derivative": lambda r, q, v, vm, tau: sp.configuration_derivative(r, q, v),
}


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_batch_equals_single_states(name, robot, batch) -> None:
    """A batch of N states gives, bit for bit, the N single-state results."""
    fn = FUNCTIONS[name]
    Q, V, VM, TAU = batch
    out = fn(robot, Q, V, VM, TAU)
    singles = np.array([fn(robot, Q[k], V[k], VM[k], TAU[k]) for k in range(N)])
    assert out.shape == singles.shape and out.shape[0] == N
    np.testing.assert_array_equal(out, singles)


def test_single_arguments_broadcast_over_a_batch(robot, batch) -> None:
    Q, V, _, TAU = batch
    a = sp.forward_dynamics(robot, Q, V[0], TAU[0])
    b = np.array([sp.forward_dynamics(robot, Q[k], V[0], TAU[0]) for k in range(N)])
    np.testing.assert_array_equal(a, b)


def test_rows_and_scalars_are_accepted() -> None:
    """A (1, w) row broadcasts over the batch (and a single q stays single); a scalar torque
    is accepted for one joint, on the single-state fast path as elsewhere."""
    one = sp.random_spatial_robot(np.random.default_rng(2), 1)
    q, v = one.neutral_configuration(), np.full(one.nv, 0.3)
    a = sp.forward_dynamics(one, q, v, np.array([0.5]))
    np.testing.assert_array_equal(sp.forward_dynamics(one, q, v, 0.5), a)
    np.testing.assert_array_equal(sp.forward_dynamics(one, q, v[None], [[0.5]]), a)
    np.testing.assert_array_equal(sp.forward_dynamics(one, np.stack([q, q]), v[None], 0.5), [a, a])
    assert sp.nonlinear_terms(one, q, v[None]).shape == (one.nv,)


def test_quaternion_is_renormalised(robot, batch, assert_close) -> None:
    """Scaling the quaternion changes nothing (but the configuration rate, which is linear)."""
    Q, V, _, TAU = batch
    Q2 = Q.copy()
    Q2[:, 3:7] *= 3.0
    assert_close(
        sp.forward_dynamics(robot, Q2, V, TAU), sp.forward_dynamics(robot, Q, V, TAU), 1e-13
    )
    assert_close(sp.mass_matrix(robot, Q2), sp.mass_matrix(robot, Q), 1e-13)


def test_identities(robot, batch, assert_close) -> None:
    """H SPD; H ABA + c = [0, tau]; zero-momentum velocity has zero momentum and moves the
    end-effector by J* v_m; H* = J-free Schur complement of H; T = v^T H v / 2."""
    Q, V, VM, TAU = batch
    for q, v, vm, tau in zip(Q, V, VM, TAU, strict=True):
        H = sp.mass_matrix(robot, q)
        assert np.allclose(H, H.T, atol=1e-12) and np.linalg.eigvalsh(H).min() > 0
        a = sp.forward_dynamics(robot, q, v, tau)
        assert_close(H @ a + sp.nonlinear_terms(robot, q, v), np.concatenate([np.zeros(6), tau]))
        v0 = np.concatenate([sp.zero_momentum_base_velocity(robot, q, vm), vm])
        P, L = sp.momentum(robot, q, v0)
        assert_close(np.concatenate([P, L]), np.zeros(6), 1e-12)
        assert_close(
            sp.end_effector_jacobian(robot, q) @ v0, sp.generalized_jacobian(robot, q) @ vm
        )
        assert_close(
            sp.reduced_inertia(robot, q),
            H[6:, 6:] - H[6:, :6] @ np.linalg.solve(H[:6, :6], H[:6, 6:]),
        )
        assert_close(sp.kinetic_energy(robot, q, v), 0.5 * v @ H @ v)


def test_end_effector_jacobian_matches_finite_differences(robot, batch, assert_close) -> None:
    """The local-world-aligned linear rows are d r_e / dt along q' = G(q) v."""
    q, v = batch[0][0], batch[1][0]
    eps = 1e-6
    qd = sp.configuration_derivative(robot, q, v)
    fd = (sp.end_effector(robot, q + eps * qd) - sp.end_effector(robot, q - eps * qd)) / (2 * eps)
    assert_close(sp.end_effector_jacobian(robot, q)[:3] @ v, fd, 1e-8)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: sp.mass_matrix(r, np.zeros(5)), "q: expected shape (13,) or (N, 13)"),
        (
            lambda r: sp.nonlinear_terms(r, r.neutral_configuration(), np.zeros(3)),
            "qd: expected shape (12,)",
        ),
        (
            lambda r: sp.forward_dynamics(r, r.neutral_configuration(), np.zeros(12), np.zeros(2)),
            "tau: expected shape (6,)",
        ),
        (
            lambda r: sp.forward_dynamics(
                r, np.tile(r.neutral_configuration(), (2, 1)), np.zeros((3, 12)), np.zeros(6)
            ),
            "qd: expected shape (12,) or (2, 12)",
        ),
        (
            lambda r: sp.reduced_nonlinear_terms(r, r.neutral_configuration(), np.zeros(2)),
            "qd_m: expected shape (6,)",
        ),
        (
            lambda r: sp.end_effector(r, r.neutral_configuration(), frame="nope"),
            "frame: no frame named 'nope'",
        ),
        (
            lambda r: sp.end_effector_jacobian(r, r.neutral_configuration(), reference="body"),
            "reference: expected one of",
        ),
    ],
)
def test_bad_arguments_name_the_argument(robot, call, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        call(robot)


def _args(**changes):
    base = {
        "parents": [0, 1],
        "joint_types": ["revolute", "prismatic"],
        "joint_axes": [[0, 0, 1], [1, 0, 0]],
        "joint_origins": [np.eye(4), np.eye(4)],
        "masses": [100.0, 5.0, 3.0],
        "coms": np.zeros((3, 3)),
        "inertias": [np.eye(3)] * 3,
    }
    return base | changes


def test_spatial_robot_from_numbers() -> None:
    robot = sp.spatial_robot(**_args(joint_axes=[[0, 0, 2], [3, 0, 0]]))
    assert robot.n_joints == 2 and robot.nq == 9 and robot.nv == 8
    assert np.allclose(robot.joint_axes, [[0, 0, 1], [1, 0, 0]])  # normalised
    assert robot.end_effectors == ("body2",)
    tree, geom, frames = robot.packed
    assert not (tree.flags.writeable or geom.flags.writeable or frames.flags.writeable)
    assert not robot.masses.flags.writeable


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"parents": [0, 2]}, "parents[1]: body 2 needs a parent in 0..1, got 2"),
        (
            {
                "parents": [],
                "joint_types": [],
                "joint_axes": np.zeros((0, 3)),
                "joint_origins": np.zeros((0, 4, 4)),
                "masses": [1.0],
                "coms": np.zeros((1, 3)),
                "inertias": [np.eye(3)],
            },
            "parents: the tree needs at least one joint",
        ),
        ({"joint_types": ["revolute", "ball"]}, "joint_types[1]: unknown joint type 'ball'"),
        (
            {"joint_axes": [[0, 0, 1], [0, 0, 0]]},
            "joint_axes[1]: the axis of joint 'joint2' is zero",
        ),
        ({"joint_origins": [np.eye(4), 2 * np.eye(4)]}, "joint_origins[1]: the last row"),
        (
            {"joint_origins": [np.eye(4), np.diag([1.0, 1.0, -1.0, 1.0])]},
            "joint_origins[1]: the rotation block",
        ),
        ({"masses": [100.0, -1.0, 3.0]}, "masses[1]: must be non-negative, got -1.0"),
        (
            {"masses": [100.0, 5.0, 0.0], "inertias": [np.eye(3), np.eye(3), np.zeros((3, 3))]},
            "masses: the mass matrix is singular: at the neutral configuration, joint 'joint2' (moving body 'body2') moves "
            "no mass or inertia",
        ),
        ({"masses": [100.0, 5.0]}, "masses: expected shape (3,)"),
        ({"masses": [100.0, np.nan, 1.0]}, "masses: must be finite"),
        (
            {"inertias": [np.eye(3), np.diag([1.0, 1.0, -1.0]), np.eye(3)]},
            "inertias[1]: the inertia matrix must be positive semi-definite",
        ),
        (
            {"inertias": [np.eye(3), np.triu(np.ones((3, 3))), np.eye(3)]},
            "inertias[1]: the inertia matrix must be symmetric",
        ),
        ({"end_effectors": ["hand"]}, "end_effectors: no body or frame named 'hand'"),
        ({"body_names": ["a", "b", "a"]}, "frame_names: body and frame names must be unique"),
        ({"frames": {"tip": (5, np.eye(4))}}, "frame_bodies[0]: no body 5"),
    ],
)
def test_invalid_models_name_the_field(changes, message) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        sp.spatial_robot(**_args(**changes))


def test_random_robots_are_seeded_and_depth_first() -> None:
    a = sp.random_spatial_robot(np.random.default_rng(3), 9)
    b = sp.random_spatial_robot(np.random.default_rng(3), 9)
    np.testing.assert_array_equal(a.packed[1], b.packed[1])
    for i, p in enumerate(a.parents, start=1):  # each subtree a contiguous index range
        assert p == i - 1 or p in _ancestors(a.parents, i - 1)


def _ancestors(parents: tuple[int, ...], body: int) -> set[int]:
    out = set()
    while body > 0:
        body = parents[body - 1]
        out.add(body)
    return out
