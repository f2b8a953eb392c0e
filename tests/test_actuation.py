"""Base actuation and base control as data (``spacerobot.actuation``): each class's checks (one
line naming the field), the allocation matrix against the moment of a force, and the positive
spanning check against an independent oracle (non-negative least squares on random
directions of the held subspace).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import nnls

import spacerobot as sr
from spacerobot.actuation import check_base, held_components, positive_span

AXES3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _cube_thrusters() -> sr.Thrusters:
    """Twelve thrusters, two per face of a 1 m cube, each pushing along the face's tangent in
    opposite senses: the usual layout that can give any base wrench."""
    positions, directions = [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            p = np.zeros(3)
            p[axis] = 0.5 * sign
            t = np.zeros(3)
            t[(axis + 1) % 3] = 1.0
            for s in (1.0, -1.0):
                positions.append(tuple(p))
                directions.append(tuple(s * sign * t))
    # and along each axis both ways through the centre's offsets, so forces span too
    for axis in range(3):
        for sign in (1.0, -1.0):
            p = np.zeros(3)
            p[(axis + 2) % 3] = 0.3
            d = np.zeros(3)
            d[axis] = sign
            positions.append(tuple(p))
            directions.append(tuple(d))
    return sr.Thrusters(positions, directions, 5.0)


def _oracle(V: np.ndarray, rng: np.random.Generator, samples: int = 200) -> float:
    """The largest residual of min_{lambda >= 0} |V lambda - d| over random unit d: ~0 iff
    the columns of V positively span (sampled)."""
    worst = 0.0
    for _ in range(samples):
        d = rng.normal(size=V.shape[0])
        d /= np.linalg.norm(d)
        worst = max(worst, nnls(V, d)[1])
    return worst


def test_the_allocation_matrix_is_the_moment_of_each_force() -> None:
    """A unit force along x at (0, 1, 0) has the moment p x F = (0, 0, -1); in the plane
    T_z = p_x d_y - p_y d_x."""
    B = sr.Thrusters(
        [(0.0, 1.0, 0.0), (1.0, 0.0, 2.0)], [(1.0, 0.0, 0.0), (0.0, 3.0, 0.0)], 1.0
    ).matrix()
    np.testing.assert_allclose(B[:, 0], [1, 0, 0, 0, 0, -1])
    np.testing.assert_allclose(B[:, 1], [0, 1, 0, -2, 0, 1])  # direction normalised to (0, 1, 0)
    P = sr.Thrusters([(0.0, 1.0), (2.0, 0.0)], [(1.0, 0.0), (0.0, -1.0)], [1.0, 2.0])
    np.testing.assert_allclose(P.matrix(), [[1, 0], [0, -1], [-1, -2]])
    assert P.planar and P.max_force == (1.0, 2.0)


def test_axes_and_directions_are_normalised_and_values_spread_per_item() -> None:
    wheels = sr.ReactionWheels([(2.0, 0.0, 0.0), (0.0, 1.0, 1.0)], 0.05, [0.1, 0.2], 600.0)
    assert wheels.axes[0] == (1.0, 0.0, 0.0)
    assert wheels.axes[1] == pytest.approx((0.0, 1 / math.sqrt(2), 1 / math.sqrt(2)))
    assert wheels.inertia == (0.05, 0.05) and wheels.max_torque == (0.1, 0.2)
    assert wheels.count == 2 and wheels.axis_matrix.shape == (3, 2)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: sr.ReactionWheels([(1, 0, 0), (0, 0, 0)], 0.05, 0.1, 600.0),
         r"^axes\[1\]: the axis is zero"),
        (lambda: sr.ReactionWheels([], 0.05, 0.1, 600.0), r"^axes: give at least one"),
        (lambda: sr.ReactionWheels([(1, 0)], 0.05, 0.1, 600.0), r"^axes\[0\]: expected 3 numbers"),
        (lambda: sr.ReactionWheels(AXES3, [0.05, -1.0, 0.05], 0.1, 600.0),
         r"^inertia\[1\]: must be positive"),
        (lambda: sr.ReactionWheels(AXES3, 0.0, 0.1, 600.0), r"^inertia: must be positive"),
        (lambda: sr.ReactionWheels(AXES3, [0.05, 0.05], 0.1, 600.0),
         r"^inertia: expected one positive number \(kg m\^2\) or 3, got 2"),
        (lambda: sr.ReactionWheels(AXES3, 0.05, -0.1, 600.0), r"^max_torque: must be positive"),
        (lambda: sr.ReactionWheels(AXES3, 0.05, 0.1, math.inf), r"^max_speed: must be finite"),
        (lambda: sr.Thrusters([(0, 0, 0)], [(0, 0, 0)], 1.0), r"^directions\[0\]: the direction is zero"),
        (lambda: sr.Thrusters([(0, 0, 0)], [(1, 0, 0), (0, 1, 0)], 1.0),
         r"^directions: expected one per position \(1\), got 2"),
        (lambda: sr.Thrusters([(0, 0, 0)], [(1, 0)], 1.0), r"^directions: expected 3 numbers each"),
        (lambda: sr.Thrusters([(0, 0, 0), (1, 0)], [(1, 0, 0)] * 2, 1.0),
         r"^positions\[1\]: expected 3 numbers like positions\[0\]"),
        (lambda: sr.Thrusters([(0, 0, 0)], [(1, 0, 0)], True), r"^max_force"),
        (lambda: sr.BaseWrench(0.0, 1.0), r"^max_force: must be positive"),
        (lambda: sr.BaseWrench(1.0, math.nan), r"^max_torque: must be finite"),
        (lambda: sr.AttitudeHold(kp=-1.0), r"^kp: must be positive"),
        (lambda: sr.PoseHold(kd=0.0), r"^kd: must be positive"),
    ],
)  # fmt: skip
def test_a_bad_field_is_one_line_naming_it(make, message) -> None:
    with pytest.raises(ValueError, match=message) as info:
        make()
    assert "\n" not in str(info.value)


def test_positive_span_agrees_with_the_oracle() -> None:
    """Spanning sets: the oracle's residuals vanish; the others: some direction is missed."""
    rng = np.random.default_rng(0)
    cube = _cube_thrusters().matrix()
    sets = {
        "cube, all six": (cube, True),
        "cube, torques": (cube[3:], True),
        "plus and minus each axis": (np.hstack([np.eye(3), -np.eye(3)]), True),
        "a simplex": (np.array([[1.0, -1.0, 0.0], [0.0, 1.0, -1.0]]), True),  # 3 vectors in R^2
        "one side only": (np.hstack([np.eye(3), np.ones((3, 1))]), False),  # rank 3, not positive
        "rank 2": (np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0], [0, 0, 0, 0]]), False),
        "through the CoM, torques": (np.zeros((3, 6)), False),
    }
    for name, (V, expected) in sets.items():
        ok, reason = positive_span(V)
        assert ok is expected, (name, reason)
        residual = _oracle(V, rng)
        assert (residual < 1e-9) if expected else (residual > 0.1), (name, residual)
        assert (reason == "") is expected


def test_held_components() -> None:
    assert held_components(None, "spatial") == ()
    assert held_components(sr.AttitudeHold(), "spatial") == (3, 4, 5)
    assert held_components(sr.PoseHold(), "spatial") == (0, 1, 2, 3, 4, 5)
    assert held_components(sr.AttitudeHold(), "planar") == (2,)
    assert held_components(sr.PoseHold(), "planar") == (0, 1, 2)


def test_check_base_accepts_what_can_act() -> None:
    cube = _cube_thrusters()
    wheels = sr.ReactionWheels(AXES3, 0.05, 0.1, 600.0)
    for actuation, controller in [
        (sr.FreeFloating(), None), (sr.BaseWrench(10.0, 1.0), sr.PoseHold()),
        (wheels, sr.AttitudeHold()), (cube, sr.PoseHold()), (cube, sr.AttitudeHold()),
        (sr.ReactionWheels([(1, 0, 0)], 0.05, 0.1, 600.0), None),  # nothing held: no span asked
    ]:  # fmt: skip
        check_base(actuation, controller, "spatial")
    planar = sr.Thrusters([(0, 0.5), (0, -0.5), (0.5, 0), (-0.5, 0)],
                          [(1, 0), (-1, 0), (0, 1), (0, -1)], 1.0)  # fmt: skip
    check_base(planar, sr.PoseHold(), "planar")
    check_base(sr.ReactionWheels([(0, 0, -2.0)], 0.05, 0.1, 600.0), sr.AttitudeHold(), "planar")


@pytest.mark.parametrize(
    ("actuation", "controller", "kind", "message"),
    [
        (sr.FreeFloating(), sr.AttitudeHold(), "spatial", r"^base_controller: attitude_hold needs"),
        (sr.ReactionWheels(AXES3, 0.05, 0.1, 600.0), sr.PoseHold(), "spatial",
         r"^base_controller: pose_hold holds the position too"),
        (sr.ReactionWheels(AXES3[:2], 0.05, 0.1, 600.0), sr.AttitudeHold(), "spatial",
         r"^axes: the wheels span 2 of the 3 rotation axes"),
        (sr.ReactionWheels(AXES3, 0.05, 0.1, 600.0), None, "planar",
         r"^axes: a planar robot has one wheel about z"),
        (sr.Thrusters([(0, 0, 0)] * 6, [*AXES3, *(tuple(-v for v in a) for a in AXES3)], 1.0),
         sr.AttitudeHold(), "spatial",
         r"^directions: the 6 thrusters cannot hold what attitude_hold asks \(T_x, T_y, T_z\): "
         r"they span only 0 of the 3 directions"),
        (sr.Thrusters([(0, 1, 0), (0, -1, 0), (1, 0, 0), (-1, 0, 0), (0, 0, 1), (0, 0, -1)],
                      [(0, 0, 1), (0, 0, 1), (0, 1, 0), (0, 1, 0), (1, 0, 0), (1, 0, 0)], 1.0),
         sr.PoseHold(), "spatial", r"^directions: .* no positive combination"),
        (sr.Thrusters([(0, 0, 0)], [(1, 0, 0)], 1.0), None, "planar",
         r"^positions: a planar robot's thrusters need 2 numbers each"),
        (sr.Thrusters([(0, 0.5), (0, -0.5)], [(1, 0), (-1, 0)], 1.0), sr.AttitudeHold(), "planar",
         r"^directions: .*\(T_z\): no positive combination"),
    ],
)  # fmt: skip
def test_check_base_refuses_what_cannot_act(actuation, controller, kind, message) -> None:
    with pytest.raises(ValueError, match=message):
        check_base(actuation, controller, kind)
