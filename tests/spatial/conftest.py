"""Shared helpers of the spatial tests: random states and the same robots built in Pinocchio.

Randomness is explicit: each test makes its ``numpy.random.Generator`` from a stated seed. The
helpers are fixtures returning functions, because sub-folder test modules cannot import
``conftest`` reliably.

Two independent routes build a Pinocchio model of a :class:`SpatialRobot`:

* ``pinocchio_model(robot)`` programmatically: a ``JointModelFreeFlyer`` root carrying the base
  inertia, then one ``JointModelRevoluteUnaligned`` / ``JointModelPrismaticUnaligned`` per body
  at the robot's joint origin on the parent's joint (Pinocchio joint id = body index + 1), the
  body inertia appended at the identity, a joint frame per joint, and each extra frame as an
  operational frame. Its
  q and v layouts are exactly the robot's.
* ``urdf_case(path)``: ``pinocchio.buildModelFromUrdf(path, JointModelFreeFlyer())`` next to
  :func:`load_urdf`. Pinocchio orders sibling subtrees by its own rule and gives continuous
  joints two configuration entries ``(cos, sin)``, so the case carries the maps: ``to_pin_q``
  and the permutation ``perm`` with ``x_ours = x_pin[perm]`` for velocity-like vectors.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pytest

import spacerobot as sp

try:  # Pinocchio (PyPI ``pin``) is a test extra; the tests that need it skip without it
    import pinocchio as pin
except ImportError:  # pragma: no cover
    pin = None

Array = np.ndarray
TOL = 1e-10


class SpatialState(NamedTuple):
    """A random state: q (unit quaternion), v, joint rates v_m and joint torques tau."""

    q: Array
    v: Array
    v_m: Array
    tau: Array


def make_random_state(rng: np.random.Generator, robot: sp.SpatialRobot) -> SpatialState:
    """Base position in [-2, 2] m, a uniform random attitude, joints in [-pi, pi) (prismatic
    in [-0.5, 0.5] m), velocities in [-1, 1], torques in [-5, 5]."""
    n = robot.n_joints
    quat = rng.standard_normal(4)
    joints = rng.uniform(-np.pi, np.pi, n)
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    joints[prismatic] = rng.uniform(-0.5, 0.5, int(prismatic.sum()))
    q = np.concatenate([rng.uniform(-2.0, 2.0, 3), quat / np.linalg.norm(quat), joints])
    return SpatialState(
        q, rng.uniform(-1.0, 1.0, 6 + n), rng.uniform(-1.0, 1.0, n), rng.uniform(-5, 5, n)
    )


def pinocchio_model(robot: sp.SpatialRobot) -> Any:
    """The programmatic Pinocchio model described in the module docstring, no gravity."""
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(root, _inertia(robot, 0), pin.SE3.Identity())
    model.addJointFrame(root)
    for i in range(1, robot.n_bodies):
        axis = robot.joint_axes[i - 1]
        kind = robot.joint_types[i - 1]
        joint = (
            pin.JointModelPrismaticUnaligned(axis)
            if kind == "prismatic"
            else pin.JointModelRevoluteUnaligned(axis)
        )
        T = robot.joint_origins[i - 1]
        jid = model.addJoint(
            robot.parents[i - 1] + 1, joint, pin.SE3(T[:3, :3], T[:3, 3]), robot.joint_names[i - 1]
        )
        model.appendBodyToJoint(jid, _inertia(robot, i), pin.SE3.Identity())
        model.addJointFrame(jid)
    for name, body, T in zip(
        robot.frame_names, robot.frame_bodies, robot.frame_placements, strict=True
    ):
        model.addFrame(
            pin.Frame(name, body + 1, pin.SE3(T[:3, :3], T[:3, 3]), pin.FrameType.OP_FRAME)
        )
    return model


def _inertia(robot: sp.SpatialRobot, i: int) -> Any:
    return pin.Inertia(float(robot.masses[i]), robot.coms[i].copy(), robot.inertias[i].copy())


def pinocchio_frame(model: Any, robot: sp.SpatialRobot, name: str) -> int:
    """Pinocchio frame id of a robot frame (bodies are the frames of their joints)."""
    if name in robot.body_names:
        i = robot.body_names.index(name)
        joint = "root_joint" if i == 0 else robot.joint_names[i - 1]
        return int(model.getFrameId(joint, pin.FrameType.JOINT))
    return int(model.getFrameId(name))


class UrdfCase(NamedTuple):
    """A URDF loaded by both: our robot, Pinocchio's model, and the maps between layouts."""

    robot: sp.SpatialRobot
    model: Any
    perm: Array  # x_ours = x_pin[perm] for v, accelerations, generalized forces
    to_pin_q: Callable[[Array], Array]


def urdf_case(path: str) -> UrdfCase:
    """See the module docstring."""
    robot = sp.load_urdf(path)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    model.gravity = pin.Motion.Zero()
    ids = [model.getJointId(name) for name in robot.joint_names]
    perm = np.concatenate([np.arange(6), [model.idx_vs[j] for j in ids]]).astype(int)

    def to_pin_q(q: Array) -> Array:
        qp = np.zeros(model.nq)
        qp[:7] = q[:7]
        for k, j in enumerate(ids):
            iq = model.idx_qs[j]
            if model.nqs[j] == 2:
                qp[iq : iq + 2] = np.cos(q[7 + k]), np.sin(q[7 + k])
            else:
                qp[iq] = q[7 + k]
        return qp

    return UrdfCase(robot, model, perm, to_pin_q)


def pinocchio_mass_matrix(model: Any, data: Any, q: Array) -> Array:
    """CRBA fills the upper triangle only; symmetrise it."""
    M = pin.crba(model, data, q).copy()
    return np.triu(M) + np.triu(M, 1).T


def assert_close(actual: Array, expected: Array, tol: float = TOL) -> None:
    """max |actual - expected| <= tol * max(1, |expected|_max)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    scale = max(1.0, float(np.abs(expected).max(initial=0.0)))
    err = float(np.abs(actual - expected).max(initial=0.0))
    assert err <= tol * scale, f"max error {err:.3e} > {tol:.0e} * {scale:.3e}"


@pytest.fixture(name="spatial_state")
def spatial_state_fixture() -> Callable[[np.random.Generator, sp.SpatialRobot], SpatialState]:
    """``spatial_state(rng, robot)``: see :func:`make_random_state`."""
    return make_random_state


@pytest.fixture(name="pin_model")
def pin_model_fixture() -> Callable[[sp.SpatialRobot], Any]:
    """``pin_model(robot)``: see :func:`pinocchio_model`."""
    pytest.importorskip("pinocchio")
    return pinocchio_model


@pytest.fixture(name="pin_frame")
def pin_frame_fixture() -> Callable[[Any, sp.SpatialRobot, str], int]:
    """``pin_frame(model, robot, name)``: see :func:`pinocchio_frame`."""
    return pinocchio_frame


@pytest.fixture(name="pin_mass_matrix")
def pin_mass_matrix_fixture() -> Callable[[Any, Any, Array], Array]:
    """``pin_mass_matrix(model, data, q)``: see :func:`pinocchio_mass_matrix`."""
    return pinocchio_mass_matrix


@pytest.fixture(name="urdf_case")
def urdf_case_fixture() -> Callable[[str], UrdfCase]:
    """``urdf_case(path)``: see :func:`urdf_case`."""
    pytest.importorskip("pinocchio")
    return urdf_case


@pytest.fixture(name="assert_close")
def assert_close_fixture() -> Callable[..., None]:
    """``assert_close(actual, expected, tol=1e-10)``: see :func:`assert_close`."""
    return assert_close
