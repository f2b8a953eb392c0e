"""Shared test helpers: seeded random robots and states, and an independent kinematics model.

Randomness is explicit: every test builds its own ``numpy.random.Generator`` from a stated seed
and passes it to the helpers below, so a failure is reproduced by the seed in its test id.

The helpers are exposed as fixtures that return functions (``random_robot(rng, n)``,
``random_state(rng, robot)``, ``body_frames(robot, q)``), because test modules in
sub-folders cannot import ``conftest`` reliably.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pytest

from spacerobot import PlanarRobot, planar_robot, zero_momentum_base_velocity

Array = np.ndarray


def make_random_robot(rng: np.random.Generator, n: int) -> PlanarRobot:
    """A random planar robot with n links: positive masses and inertias, random geometry.

    Masses: base 5-100 kg, links 0.5-10 kg; inertias 0.05-10 kg m^2 (links) and 1-20 kg m^2
    (base); a_i, b_i in [0.05, 1] m; b0 in [0, 1] m; mount angle uniform in [-pi, pi).
    """
    return planar_robot(
        base_mass=rng.uniform(5.0, 100.0),
        base_inertia=rng.uniform(1.0, 20.0),
        b0=rng.uniform(0.0, 1.0),
        link_masses=rng.uniform(0.5, 10.0, n),
        link_inertias=rng.uniform(0.05, 10.0, n),
        a=rng.uniform(0.05, 1.0, n),
        b=rng.uniform(0.05, 1.0, n),
        mount_angle=rng.uniform(-np.pi, np.pi),
        name=f"random-{n}",
    )


class State(NamedTuple):
    """A random state: q, a generic qd, joint rates qd_m, zero-momentum qd0 and torques tau."""

    q: Array
    qd: Array
    qd_m: Array
    qd0: Array
    tau: Array


def make_random_state(rng: np.random.Generator, robot: PlanarRobot) -> State:
    """A random state of ``robot``: positions in [-2, 2] m, angles in [-pi, pi), rates in
    [-1, 1], torques in [-5, 5] N m; ``qd0`` has the zero-momentum base rates."""
    n = robot.n_joints
    q = np.concatenate([rng.uniform(-2.0, 2.0, 2), rng.uniform(-np.pi, np.pi, 1 + n)])
    qd = rng.uniform(-1.0, 1.0, 3 + n)
    qd_m = rng.uniform(-1.0, 1.0, n)
    qd0 = np.concatenate([zero_momentum_base_velocity(robot, q, qd_m), qd_m])
    tau = rng.uniform(-5.0, 5.0, n)
    return State(q, qd, qd_m, qd0, tau)


class BodyFrames(NamedTuple):
    """Independent planar kinematics: absolute angles, pivots (r0, joints, EE), body CoMs."""

    phi: Array  # (n+1,) absolute angles of bodies 0..n
    joints: Array  # (n, 2) joint positions J_1..J_n
    ee: Array  # (2,) end-effector
    com: Array  # (n+1, 2) body CoMs r_0..r_n


def body_frames(robot: PlanarRobot, q: Array) -> BodyFrames:
    """Spec section 1.2 written out directly, for one state (independent of the kernels)."""
    n = robot.n_joints
    r0 = np.asarray(q[:2], dtype=float)
    phi = np.concatenate([[q[2]], q[2] + robot.mount_angle + np.cumsum(q[3:])])
    joint = r0 + robot.b0 * np.array([np.cos(q[2]), np.sin(q[2])])
    joints, com = [], [r0]
    for i in range(n):
        e = np.array([np.cos(phi[i + 1]), np.sin(phi[i + 1])])
        joints.append(joint)
        com.append(joint + robot.a[i] * e)
        joint = joint + (robot.a[i] + robot.b[i]) * e
    return BodyFrames(phi, np.array(joints), joint, np.array(com))


@pytest.fixture(name="random_robot")
def random_robot_fixture() -> Callable[[np.random.Generator, int], PlanarRobot]:
    """``random_robot(rng, n)``: see :func:`make_random_robot`."""
    return make_random_robot


@pytest.fixture(name="random_state")
def random_state_fixture() -> Callable[[np.random.Generator, PlanarRobot], State]:
    """``random_state(rng, robot)``: see :func:`make_random_state`."""
    return make_random_state


@pytest.fixture(name="body_frames")
def body_frames_fixture() -> Callable[[PlanarRobot, Array], BodyFrames]:
    """``body_frames(robot, q)``: see :func:`body_frames`."""
    return body_frames
