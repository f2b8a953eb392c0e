"""Tests of the disturbance torques and actuator faults: closed forms, spec section 5.2 presets,
noise determinism, fault-table semantics and validation messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spacerobot.disturbances import (
    DISTURBANCES,
    NOISE_BLOCK,
    ActuatorFault,
    CallableDisturbance,
    Disturbance,
    Noise,
    PaperDisturbance,
    Sinusoid,
    Step,
    Sum,
    Zero,
    fault_tables,
)

T = np.linspace(0.0, 400.0, 801)


def _paper_components(a: float, nc: float, t: np.ndarray) -> np.ndarray:
    """Table 1 written out: a [2 sin(nc t), cos(2 nc t), -4 sin(nc t)], shape (T, 3)."""
    return a * np.stack([2 * np.sin(nc * t), np.cos(2 * nc * t), -4 * np.sin(nc * t)], axis=-1)


def test_paper_disturbance_uses_the_first_two_components() -> None:
    tau = PaperDisturbance().evaluate(T, 2)
    np.testing.assert_allclose(tau, _paper_components(0.01, 0.02, T)[:, :2], atol=1e-17)
    assert np.abs(tau).max() == pytest.approx(0.02, rel=1e-4)  # spec: |tau_d| <= 0.02-0.04
    assert np.linalg.norm(tau, axis=1).max() <= 0.04


@pytest.mark.parametrize("components", [(0, 2), (2, 1), (-1, 0), (1, -1, 2), (2,)])
def test_paper_disturbance_component_map(components: tuple[int, ...]) -> None:
    tau = PaperDisturbance(components=components).evaluate(T, len(components))
    full = np.concatenate([_paper_components(0.01, 0.02, T), np.zeros((T.size, 1))], axis=1)
    np.testing.assert_allclose(tau, full[:, list(components)], atol=1e-17)


def test_visible_preset() -> None:
    visible = PaperDisturbance.visible()
    assert (visible.amplitude, visible.frequency, visible.components) == (5.0, 2.0, (0, 1))
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_allclose(visible.evaluate(t, 2), _paper_components(5, 2, t)[:, :2])
    assert PaperDisturbance.visible((0, 2)).components == (0, 2)


def test_paper_components_must_match_the_joint_count() -> None:
    with pytest.raises(ValueError, match=r"^components"):
        PaperDisturbance().evaluate(T, 3)


def test_step_and_sinusoid_closed_forms() -> None:
    t = np.array([0.0, 0.99, 1.0, 2.0])
    np.testing.assert_array_equal(
        Step(joint=1, time=1.0, magnitude=-2.5).evaluate(t, 3),
        [[0, 0, 0], [0, 0, 0], [0, -2.5, 0], [0, -2.5, 0]],
    )
    tau = Sinusoid(joint=0, amplitude=0.7, frequency=3.0, phase=0.1).evaluate(t, 2)
    np.testing.assert_allclose(tau[:, 0], 0.7 * np.sin(3.0 * t + 0.1), atol=1e-16)
    np.testing.assert_array_equal(tau[:, 1], 0.0)


def test_sum_and_zero() -> None:
    parts = (PaperDisturbance.visible(), Step(0, 1.0, 2.0), Sinusoid(1, 0.3, 5.0))
    total = Sum(parts).evaluate(T, 2)
    np.testing.assert_allclose(total, sum(p.evaluate(T, 2) for p in parts), atol=1e-15)
    np.testing.assert_array_equal(Zero().evaluate(T, 4), np.zeros((T.size, 4)))
    np.testing.assert_array_equal(Sum(()).evaluate(1.0, 2), [0.0, 0.0])


def test_callable_disturbance() -> None:
    ref = CallableDisturbance(lambda t: [math.sin(t), 2.0 * t])
    t = np.array([0.0, 0.5, 2.0])
    np.testing.assert_allclose(ref.evaluate(t, 2), np.stack([np.sin(t), 2 * t], axis=1))
    np.testing.assert_allclose(ref.evaluate(0.5, 2), [math.sin(0.5), 1.0])


@pytest.mark.parametrize(
    "fn", [lambda t: [0.0, 0.0, 0.0], lambda t: [[0.0, 0.0]], lambda t: [0.0, math.inf]]
)
def test_callable_disturbance_checks_values(fn: object) -> None:
    with pytest.raises(ValueError, match=r"^disturbance"):
        CallableDisturbance(fn).evaluate([0.0, 1.0], 2)  # type: ignore[arg-type]


EXAMPLES: list[Disturbance] = [
    PaperDisturbance(),
    PaperDisturbance.visible(),
    Step(1, 2.0, 0.5),
    Sinusoid(0, 1.0, 2.0, 0.5),
    Noise(0.1, sample_time=0.02, seed=3),
    Noise((0.1, 0.2), seed=4),
    Zero(),
    Sum((Step(0, 1.0, 1.0), Noise(0.05))),
]


@pytest.mark.parametrize("dist", EXAMPLES, ids=lambda d: d.name)
def test_shapes_and_scalar(dist: Disturbance) -> None:
    t = np.linspace(0.0, 5.0, 11)
    table = dist.evaluate(t, 2)
    assert table.shape == (11, 2)
    assert table.dtype == np.float64
    np.testing.assert_array_equal(dist.evaluate(t[4], 2), table[4])
    assert dist.evaluate(np.empty(0), 2).shape == (0, 2)


@pytest.mark.parametrize("dist", EXAMPLES[:-2], ids=lambda d: d.name)
def test_to_dict_round_trips_through_the_registry(dist: Disturbance) -> None:
    d = dist.to_dict()
    assert d["type"] == dist.name
    assert DISTURBANCES[d.pop("type")](**d) == dist


def test_registry_names() -> None:
    expected = {"paper", "step", "sinusoid", "noise", "callable", "sum", "zero"}
    assert set(DISTURBANCES) == expected
    for key, cls in DISTURBANCES.items():
        assert cls.name == key
    assert Sum((Zero(), Step(0, 1.0, 2.0))).to_dict()["terms"][1]["type"] == "step"


def test_noise_is_deterministic_and_independent_of_the_query_grid() -> None:
    noise = Noise(0.3, sample_time=0.01, seed=7)
    fine = np.arange(0, 40_000) * 5e-4  # the RK4 stage grid of dt = 1e-3, 20 s
    table = noise.evaluate(fine, 2)
    np.testing.assert_array_equal(table, Noise(0.3, sample_time=0.01, seed=7).evaluate(fine, 2))
    rng = np.random.default_rng(0)
    pick = rng.choice(fine.size, size=300, replace=False)
    np.testing.assert_array_equal(noise.evaluate(fine[pick], 2), table[pick])
    late = fine[fine > 15.0]
    np.testing.assert_array_equal(noise.evaluate(late, 2), table[fine > 15.0])
    assert not np.array_equal(Noise(0.3, sample_time=0.01, seed=8).evaluate(fine, 2), table)


def test_noise_is_zero_order_held() -> None:
    noise = Noise(1.0, sample_time=0.1, seed=1)
    t = np.arange(0, 200) * 0.005  # 20 queries per sample
    table = noise.evaluate(t, 3).reshape(10, 20, 3)
    np.testing.assert_array_equal(table, np.broadcast_to(table[:, :1], table.shape))
    assert np.all(np.diff(table[:, 0], axis=0) != 0)
    np.testing.assert_array_equal(noise.evaluate([-1.0, -1e-9], 3), 0.0)


def test_noise_statistics_and_per_joint_std() -> None:
    n = 3 * NOISE_BLOCK  # spans several seeded blocks
    t = np.arange(n) * 0.01
    table = Noise((0.5, 2.0), sample_time=0.01, seed=11).evaluate(t, 2)
    np.testing.assert_allclose(table.std(axis=0), [0.5, 2.0], rtol=0.05)
    np.testing.assert_allclose(table.mean(axis=0), 0.0, atol=0.1)
    assert abs(np.mean(table[:, 0] * table[:, 1])) < 0.05  # 0.5 * 2 * corr
    assert np.unique(table[:, 0]).size == n


def test_noise_of_a_joint_does_not_depend_on_the_joint_count() -> None:
    t = np.linspace(0.0, 3.0, 31)
    noise = Noise(0.2, seed=5)
    np.testing.assert_array_equal(noise.evaluate(t, 2), noise.evaluate(t, 4)[:, :2])


def test_fault_tables_without_faults() -> None:
    eta, bias = fault_tables([], T, 3)
    np.testing.assert_array_equal(eta, np.ones((T.size, 3)))
    np.testing.assert_array_equal(bias, np.zeros((T.size, 3)))


def test_fault_window_is_start_inclusive_end_exclusive() -> None:
    fault = ActuatorFault(joint=1, start=1.0, effectiveness=0.4, bias=0.3, end=2.0)
    t = np.array([0.5, 1.0, 1.5, 2.0, 3.0])
    eta, bias = fault_tables([fault], t, 2)
    np.testing.assert_array_equal(eta, [[1, 1], [1, 0.4], [1, 0.4], [1, 1], [1, 1]])
    np.testing.assert_array_equal(bias, [[0, 0], [0, 0.3], [0, 0.3], [0, 0], [0, 0]])
    eta1, bias1 = fault_tables([fault], 1.5, 2)
    np.testing.assert_array_equal(eta1, [1.0, 0.4])
    np.testing.assert_array_equal(bias1, [0.0, 0.3])


def test_faults_on_one_joint_combine() -> None:
    faults = [
        ActuatorFault(0, start=1.0, effectiveness=0.5, bias=0.1),
        ActuatorFault(0, start=2.0, effectiveness=0.5, bias=-0.3, end=3.0),
        ActuatorFault(1, start=0.0, effectiveness=0.0),
    ]
    eta, bias = fault_tables(faults, [0.0, 1.0, 2.5, 4.0], 2)
    np.testing.assert_allclose(eta, [[1.0, 0.0], [0.5, 0.0], [0.25, 0.0], [0.5, 0.0]])
    np.testing.assert_allclose(bias, [[0.0, 0.0], [0.1, 0.0], [-0.2, 0.0], [0.1, 0.0]])


def test_fault_tables_check_joint_range() -> None:
    with pytest.raises(ValueError, match=r"^joint"):
        fault_tables([ActuatorFault(2, start=0.0)], T, 2)
    with pytest.raises(ValueError, match=r"^faults"):
        fault_tables([Step(0, 1.0, 1.0)], T, 2)  # type: ignore[list-item]


INVALID = [
    (lambda: PaperDisturbance(amplitude=math.nan), "amplitude"),
    (lambda: PaperDisturbance(frequency=math.inf), "frequency"),
    (lambda: PaperDisturbance(components=(0, 3)), "components"),
    (lambda: PaperDisturbance(components=(0, 1.0)), "components"),  # type: ignore[arg-type]
    (lambda: Step(-1, 0.0, 1.0), "joint"),
    (lambda: Step(0.5, 0.0, 1.0), "joint"),  # type: ignore[arg-type]
    (lambda: Step(0, math.nan, 1.0), "time"),
    (lambda: Step(0, 0.0, math.inf), "magnitude"),
    (lambda: Step(2, 0.0, 1.0).evaluate(T, 2), "joint"),
    (lambda: Sinusoid(0, math.nan, 1.0), "amplitude"),
    (lambda: Sinusoid(0, 1.0, math.inf), "frequency"),
    (lambda: Sinusoid(0, 1.0, 1.0, math.nan), "phase"),
    (lambda: Sinusoid(3, 1.0, 1.0).evaluate(T, 2), "joint"),
    (lambda: Noise(-0.1), "std"),
    (lambda: Noise((0.1, math.nan)), "std"),
    (lambda: Noise(0.1, sample_time=0.0), "sample_time"),
    (lambda: Noise(0.1, seed=-1), "seed"),
    (lambda: Noise((0.1, 0.2)).evaluate(T, 3), "std"),
    (lambda: CallableDisturbance(1.0), "fn"),  # type: ignore[arg-type]
    (lambda: Sum((Zero(), 1.0)), "terms"),  # type: ignore[arg-type]
    (lambda: Zero().evaluate(T, 0), "n_joints"),
    (lambda: Zero().evaluate(np.zeros((2, 2)), 2), "t"),
    (lambda: Zero().evaluate([0.0, math.nan], 2), "t"),
    (lambda: ActuatorFault(-1, 0.0), "joint"),
    (lambda: ActuatorFault(0, math.nan), "start"),
    (lambda: ActuatorFault(0, 0.0, effectiveness=1.5), "effectiveness"),
    (lambda: ActuatorFault(0, 0.0, effectiveness=-0.1), "effectiveness"),
    (lambda: ActuatorFault(0, 0.0, bias=math.inf), "bias"),
    (lambda: ActuatorFault(0, 1.0, end=1.0), "end"),
    (lambda: ActuatorFault(0, 1.0, end=math.nan), "end"),
]


@pytest.mark.parametrize(("build", "field"), INVALID)
def test_validation_errors_name_the_field(build: object, field: str) -> None:
    with pytest.raises(ValueError, match=rf"^{field}"):
        build()  # type: ignore[operator]
