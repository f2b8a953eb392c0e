"""Tests of the desired trajectories: closed forms, spec section 5.3 numbers, derivatives.

Derivative checks compare each returned derivative with a central finite difference of the
one below it, step h = 1e-5 s: truncation error h^2 |f'''| / 6 and round-off ~1e-16 / h are both
far below the stated tolerance of 1e-6 (relative to the signal's magnitude).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import spacerobot
from spacerobot.references import (
    REFERENCES,
    SCALE_FLOOR,
    CallableReference,
    Circle,
    Circle3D,
    Line,
    Lissajous,
    Point3D,
    PointToPoint,
    Reference,
)

H = 1e-5  # finite-difference step, s
FD_TOL = 1e-6  # tolerance on derivatives, relative to max(1, |signal|)

P2P = PointToPoint(waypoints=((0.0, 0.0), (1.0, 0.5), (0.2, 1.5)), segment_time=2.0, dwell=0.5)
LINE = Line(start=(0.3, -0.2), end=(1.1, 0.9), duration=3.0, t_start=1.0)


def _circle_fn(t: float) -> np.ndarray:
    return Circle(centre=(0.5, -0.5), radius=0.3, omega=1.3).evaluate(t)


EXAMPLES: dict[str, Reference] = {
    "circle": Circle(centre=(0.2, -0.1), radius=0.7, omega=1.7, phase=0.4),
    "paper": Circle.paper(),
    "line": LINE,
    "point_to_point": P2P,
    "lissajous": Lissajous(centre=(0.1, 0.2), amplitude=(0.5, 0.3), frequency=(1.1, 2.3)),
    "callable": CallableReference(_circle_fn, scale=((0.5, -0.5), 0.3, 0.39)),
    "circle3d": Circle3D(centre=(2.0, 0.1, 0.3), radius=0.2, normal=(1.0, 0.5, 0.5), omega=1.3),
    "circle3d_axis": Circle3D(
        centre=(0.0, 0.0, 1.0), normal=(0.0, 0.0, 1.0), axis=(1.0, 1.0, 0.0), phase=0.7, omega=-0.9
    ),
    "point3d": Point3D(position=(1.0, -0.5, 0.25), size=0.3),
}

# Times away from the quintic segment ends (LINE: 1, 4; P2P: 0, 2, 2.5, 4.5), where the jerk jumps.
SMOOTH_TIMES = np.array([0.37, 1.9, 2.2, 3.1, 4.05, 5.6, 7.3, 8.8])


def _finite_difference(ref: Reference, t: np.ndarray) -> np.ndarray:
    """Central differences of [x, xd, xdd], shape (T, 3, dim)."""
    return (ref.evaluate(t + H)[:, :3] - ref.evaluate(t - H)[:, :3]) / (2 * H)


@pytest.mark.parametrize("key", list(EXAMPLES))
def test_derivatives_match_finite_differences(key: str) -> None:
    ref = EXAMPLES[key]
    t = SMOOTH_TIMES
    exact = ref.evaluate(t)[:, 1:]
    scale = np.maximum(1.0, np.abs(exact).max())
    np.testing.assert_allclose(_finite_difference(ref, t), exact, rtol=0, atol=FD_TOL * scale)


@pytest.mark.parametrize("key", list(EXAMPLES))
def test_shapes_and_scalar(key: str) -> None:
    ref = EXAMPLES[key]
    t = np.linspace(-1.0, 12.0, 7)
    table = ref.evaluate(t)
    d = ref.dim
    assert table.shape == (7, 4, d)
    assert table.dtype == np.float64
    assert ref.evaluate(2.5).shape == (4, d)
    np.testing.assert_array_equal(ref.evaluate(t[3]), table[3])
    assert ref.evaluate(np.empty(0)).shape == (0, 4, d)


@pytest.mark.parametrize("key", list(EXAMPLES))
def test_scale_is_positive(key: str) -> None:
    centre, size, speed = EXAMPLES[key].scale
    assert centre.shape == (EXAMPLES[key].dim,)
    assert size >= SCALE_FLOOR
    assert speed >= SCALE_FLOOR


def test_paper_circle_matches_spec_section_5_3() -> None:
    ref = Circle.paper()
    np.testing.assert_allclose(ref.centre, [0.1161114, 0.0937601], atol=1e-7)
    assert ref.radius == 1.0
    assert ref.omega == pytest.approx(2 * math.pi / 10)
    assert ref.phase == pytest.approx(1.4283662, abs=1e-7)
    x_d0 = ref.evaluate(0.0)[0]
    np.testing.assert_allclose(x_d0, [0.2580605, 1.0836341], atol=1e-7)
    x0 = np.array([0.2411810, 0.9659258])
    z1 = x0 - x_d0
    assert np.linalg.norm(z1) == pytest.approx(0.119, abs=5e-4)
    radial = x_d0 - np.asarray(ref.centre)
    assert abs(z1[0] * radial[1] - z1[1] * radial[0]) < 1e-6  # purely radial initial error


def test_paper_circle_uses_the_nominal_robot() -> None:
    q0 = np.array([0.0, 0.0, 0.0, math.pi / 4, 2 * math.pi / 3])
    robot = spacerobot.paper2015()
    x0 = spacerobot.end_effector(robot, q0)
    np.testing.assert_allclose(x0, [0.2411810, 0.9659258], atol=1e-7)
    centre, size, speed = Circle.paper(robot, q0).scale
    np.testing.assert_allclose(centre, spacerobot.center_of_mass(robot, q0), atol=1e-15)
    assert (size, speed) == (1.0, pytest.approx(2 * math.pi / 10))


def test_circle_closed_form() -> None:
    ref = Circle(centre=(1.0, 2.0), radius=0.5, omega=-2.0, phase=0.3)
    t = np.linspace(0.0, 4.0, 9)
    th = -2.0 * t + 0.3
    table = ref.evaluate(t)
    np.testing.assert_allclose(table[:, 0, 0], 1.0 + 0.5 * np.cos(th), atol=1e-15)
    np.testing.assert_allclose(table[:, 0, 1], 2.0 + 0.5 * np.sin(th), atol=1e-15)
    np.testing.assert_allclose(table[:, 3], -4.0 * table[:, 1], atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(table[:, 1], axis=1), 1.0, atol=1e-14)
    assert ref.scale[2] == 1.0


def test_lissajous_closed_form() -> None:
    ref = Lissajous(centre=(0.1, 0.2), amplitude=(0.5, 0.3), frequency=(1.1, 2.3), phase=(0.2, 0.4))
    t = np.linspace(0.0, 5.0, 11)
    table = ref.evaluate(t)
    np.testing.assert_allclose(table[:, 0, 0], 0.1 + 0.5 * np.sin(1.1 * t + 0.2), atol=1e-15)
    np.testing.assert_allclose(table[:, 0, 1], 0.2 + 0.3 * np.sin(2.3 * t + 0.4), atol=1e-15)
    assert ref.scale[1:] == (0.5, pytest.approx(0.69))


def test_lissajous_default_phase_is_an_ellipse() -> None:
    ref = Lissajous(centre=(0.0, 0.0), amplitude=(2.0, 1.0), frequency=(0.5, 0.5))
    x = ref.evaluate(np.linspace(0.0, 20.0, 50))[:, 0]
    np.testing.assert_allclose((x[:, 0] / 2.0) ** 2 + x[:, 1] ** 2, 1.0, atol=1e-14)
    np.testing.assert_allclose(ref.evaluate(0.0)[0], [2.0, 0.0], atol=1e-15)


def _assert_at_rest(table: np.ndarray, point: tuple[float, float]) -> None:
    np.testing.assert_array_equal(table[0], point)
    np.testing.assert_array_equal(table[1:3], 0.0)


def test_line_rest_to_rest() -> None:
    before, begin, end, after = LINE.evaluate([0.0, 1.0, 4.0, 9.0])
    _assert_at_rest(before, LINE.start)
    _assert_at_rest(begin, LINE.start)
    _assert_at_rest(end, LINE.end)
    _assert_at_rest(after, LINE.end)
    np.testing.assert_array_equal(before[3], 0.0)
    np.testing.assert_array_equal(after[3], 0.0)


def test_line_midpoint_and_peak_speed() -> None:
    mid = LINE.evaluate(2.5)
    delta = np.subtract(LINE.end, LINE.start)
    np.testing.assert_allclose(mid[0], np.add(LINE.start, LINE.end) / 2, atol=1e-15)
    np.testing.assert_allclose(mid[1], 1.875 * delta / 3.0, atol=1e-15)
    np.testing.assert_allclose(mid[2], 0.0, atol=1e-15)
    centre, size, speed = LINE.scale
    np.testing.assert_allclose(centre, [0.7, 0.35])
    assert size == pytest.approx(0.55)
    assert speed == pytest.approx(1.875 * 1.1 / 3.0)


@settings(max_examples=50, deadline=None)
@given(
    p0=st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    p1=st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    duration=st.floats(0.05, 50.0),
    t_start=st.floats(-10.0, 10.0),
)
def test_quintic_boundary_conditions(
    p0: tuple[float, float], p1: tuple[float, float], duration: float, t_start: float
) -> None:
    ref = Line(start=p0, end=p1, duration=duration, t_start=t_start)
    begin, end = ref.evaluate([t_start, t_start + duration])
    np.testing.assert_allclose(begin[0], p0, atol=1e-12)
    np.testing.assert_allclose(end[0], p1, atol=1e-9 * (1 + np.abs(p1).max()))
    np.testing.assert_allclose(begin[1:3], 0.0, atol=1e-12)
    np.testing.assert_allclose(end[1:3], 0.0, atol=1e-9 * (1 + np.abs(np.subtract(p1, p0)).max()))


def test_point_to_point_visits_waypoints_at_rest() -> None:
    # segments start at 0, 2.5, and end at 2, 4.5; dwell on [2, 2.5)
    for t, point in [(-1.0, 0), (0.0, 0), (2.0, 1), (2.25, 1), (2.5, 1), (4.5, 2), (20.0, 2)]:
        _assert_at_rest(P2P.evaluate(t), P2P.waypoints[point])
    assert P2P.duration == 4.5


def test_point_to_point_is_continuous_at_joins() -> None:
    eps = 1e-9
    for join in (2.0, 2.5, 4.5):
        left, right = P2P.evaluate([join - eps, join + eps])
        np.testing.assert_allclose(left[:3], right[:3], atol=1e-6)


def test_point_to_point_without_dwell_matches_lines() -> None:
    ref = PointToPoint(waypoints=((0.0, 0.0), (1.0, 2.0), (3.0, -1.0)), segment_time=1.5)
    t = np.linspace(0.0, 3.0, 31)
    first = Line(start=(0.0, 0.0), end=(1.0, 2.0), duration=1.5).evaluate(t)
    second = Line(start=(1.0, 2.0), end=(3.0, -1.0), duration=1.5, t_start=1.5).evaluate(t)
    np.testing.assert_allclose(ref.evaluate(t)[t < 1.5], first[t < 1.5], atol=1e-12)
    np.testing.assert_allclose(ref.evaluate(t)[t > 1.5], second[t > 1.5], atol=1e-12)


def test_point_to_point_scale() -> None:
    centre, size, speed = P2P.scale
    np.testing.assert_allclose(centre, [0.5, 0.75])
    assert size == pytest.approx(0.75)
    assert speed == pytest.approx(1.875 * 1.0 / 2.0)


def test_degenerate_line_has_floored_scale() -> None:
    _, size, speed = Line(start=(1.0, 1.0), end=(1.0, 1.0), duration=1.0).scale
    assert (size, speed) == (SCALE_FLOOR, SCALE_FLOOR)
    _, size, speed = Circle(centre=(0.0, 0.0), omega=0.0).scale
    assert (size, speed) == (1.0, SCALE_FLOOR)


def test_callable_reference_checks_values() -> None:
    ref = CallableReference(lambda t: np.zeros((3, 2)), scale=((0.0, 0.0), 1.0, 1.0))
    with pytest.raises(ValueError, match="reference"):
        ref.evaluate([0.0, 1.0])
    ref = CallableReference(lambda t: np.full((4, 2), np.nan), scale=((0.0, 0.0), 1.0, 1.0))
    with pytest.raises(ValueError, match="reference"):
        ref.evaluate(0.0)


def test_callable_reference_reproduces_its_function() -> None:
    ref = EXAMPLES["callable"]
    t = np.linspace(0.0, 3.0, 7)
    expected = Circle(centre=(0.5, -0.5), radius=0.3, omega=1.3).evaluate(t)
    np.testing.assert_array_equal(ref.evaluate(t), expected)
    assert ref.to_dict()["scale"] == [[0.5, -0.5], 0.3, 0.39]


@pytest.mark.parametrize("key", ["circle", "paper", "line", "point_to_point", "lissajous"])
def test_to_dict_round_trips_through_the_registry(key: str) -> None:
    ref = EXAMPLES[key]
    d = ref.to_dict()
    assert d["type"] == ref.name
    rebuilt = REFERENCES[d.pop("type")](**d)
    assert rebuilt == ref


def test_registry_names() -> None:
    """One registry for both kinds: the planar references (dim 2) and the 3-D ones (dim 3)."""
    planar = {"circle", "line", "point_to_point", "lissajous", "callable"}
    assert set(REFERENCES) == planar | {"circle3d", "point3d"}
    for key, cls in REFERENCES.items():
        assert cls.name == key
        assert cls.dim == (2 if key in planar else 3)


def test_references_are_frozen() -> None:
    with pytest.raises(AttributeError):
        Circle.paper().radius = 2.0  # type: ignore[misc]


INVALID = [
    (lambda: Circle(centre=(0.0, 0.0), radius=0.0), "radius"),
    (lambda: Circle(centre=(0.0, 0.0), radius=-1.0), "radius"),
    (lambda: Circle(centre=(0.0, math.nan)), "centre"),
    (lambda: Circle(centre=(0.0, 0.0, 0.0)), "centre"),  # type: ignore[arg-type]
    (lambda: Circle(centre=(0.0, 0.0), omega=math.inf), "omega"),
    (lambda: Circle(centre=(0.0, 0.0), phase=math.nan), "phase"),
    (lambda: Line(start=(0.0, 0.0), end=(1.0, 1.0), duration=0.0), "duration"),
    (lambda: Line(start=(0.0,), end=(1.0, 1.0), duration=1.0), "start"),  # type: ignore[arg-type]
    (lambda: Line(start=(0.0, 0.0), end=(1.0, math.inf), duration=1.0), "end"),
    (lambda: Line(start=(0.0, 0.0), end=(1.0, 1.0), duration=1.0, t_start=math.nan), "t_start"),
    (lambda: PointToPoint(waypoints=((0.0, 0.0),), segment_time=1.0), "waypoints"),
    (lambda: PointToPoint(waypoints=((0.0, 0.0), (1.0,)), segment_time=1.0), "waypoints"),  # type: ignore[arg-type]
    (lambda: PointToPoint(waypoints=((0.0, 0.0), (1.0, 1.0)), segment_time=-1.0), "segment_time"),
    (lambda: PointToPoint(waypoints=((0.0, 0.0), (1.0, 1.0)), segment_time=1.0, dwell=-1), "dwell"),
    (lambda: Lissajous(centre=(0, 0), amplitude=(-1, 1), frequency=(1, 1)), "amplitude"),
    (lambda: Lissajous(centre=(0, 0), amplitude=(1, 1), frequency=(1, math.nan)), "frequency"),
    (lambda: Lissajous(centre=(0, 0), amplitude=(1, 1), frequency=(1, 1), phase=(0,)), "phase"),  # type: ignore[arg-type]
    (lambda: CallableReference(3.0, scale=((0, 0), 1, 1)), "fn"),  # type: ignore[arg-type]
    (lambda: CallableReference(_circle_fn, scale=((0, 0), 0.0, 1)), "scale"),
    (lambda: CallableReference(_circle_fn, scale=((0, 0), 1, -1)), "scale"),
    (lambda: CallableReference(_circle_fn, scale=(1, 1)), "scale"),  # type: ignore[arg-type]
    (lambda: Circle.paper().evaluate(np.zeros((2, 2))), "t"),
    (lambda: Circle.paper().evaluate(math.nan), "t"),
]


@pytest.mark.parametrize(("build", "field"), INVALID)
def test_validation_errors_name_the_field(build: object, field: str) -> None:
    with pytest.raises(ValueError, match=rf"^{field}"):
        build()  # type: ignore[operator]
