"""The readable planar kinematics (``spacerobot.planar.closed_form``) against the kernels.

The file loader uses them so that validating a scenario compiles nothing; they follow the
kernels' order of operations, so positions agree bit for bit (the paper circle built from them
is the one the simulations always used) and the generalized Jacobian to 1e-12.
"""

from __future__ import annotations

import numpy as np

import spacerobot as sr
from spacerobot.planar import closed_form as cf


def _robots(rng: np.random.Generator):
    yield sr.paper2015()
    for n in range(1, 7):
        yield sr.planar_robot(
            40.0, 6.0, 0.5, rng.uniform(1, 4, n), rng.uniform(0.1, 0.5, n),
            rng.uniform(0.2, 0.6, n), rng.uniform(0.2, 0.6, n), mount_angle=0.3,
        )  # fmt: skip


def test_positions_bit_identical_and_jacobian_to_1e_12():
    rng = np.random.default_rng(5)
    worst = 0.0
    for robot in _robots(rng):
        for _ in range(40):
            q = rng.normal(size=robot.n_coordinates)
            assert np.array_equal(cf.end_effector(robot, q), sr.end_effector(robot, q))
            assert np.array_equal(cf.center_of_mass(robot, q), sr.center_of_mass(robot, q))
            J = sr.generalized_jacobian(robot, q)
            worst = max(worst, float(np.abs(cf.generalized_jacobian(robot, q) - J).max()))
    assert worst < 1e-12


def test_paper_circle_is_unchanged():
    """Circle.paper uses the closed forms; its centre and phase are the spec's (5.3)."""
    c = sr.Circle.paper()
    np.testing.assert_allclose(c.centre, [0.1161114, 0.0937601], atol=1e-7)
    assert abs(c.phase - 1.4283662) < 1e-7
