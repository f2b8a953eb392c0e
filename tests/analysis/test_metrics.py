"""Tracking metrics against hand-computed arrays and closed forms.

Closed forms (``|z1| = A exp(-t)``, A = 0.119 m as in spec 5.3) on a uniform grid dt = 1e-3 s:
crossing times are interpolated linearly, so they are accurate to ~dt^2 (tolerance 1e-6 s);
trapezoid integrals are accurate to ~dt^2/12 relative (tolerance rtol 1e-6).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spacerobot.analysis import first_crossing, settling_time, tracking_metrics
from spacerobot.analysis.metrics import METRIC_KEYS

A = 0.119
DT = 1e-3
T_END = 20.0


def exp_run(t_end: float = T_END) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t, z1 with |z1| = A exp(-t) along a fixed direction, and zero torques (2 joints)."""
    t = np.linspace(0.0, t_end, round(t_end / DT) + 1)
    e = A * np.exp(-t)
    z1 = e[:, None] * np.array([0.6, -0.8])
    return t, z1, np.zeros((t.size, 2))


def test_keys_exact_and_optional_none() -> None:
    m = tracking_metrics(*exp_run())
    assert tuple(m) == METRIC_KEYS
    assert set(m) == {
        "rms_z1_5_10", "max_abs_z1_after_5", "settling_time_5mm", "convergence_time_10pct",
        "iae_z1", "overshoot", "rms_tau", "max_abs_tau", "max_W1_fro", "max_W2_fro",
        "momentum_drift", "com_drift",
    }  # fmt: skip
    for key in ("max_W1_fro", "max_W2_fro", "momentum_drift", "com_drift"):
        assert m[key] is None
    assert all(v is None or isinstance(v, float) for v in m.values())


def test_exponential_closed_forms() -> None:
    m = tracking_metrics(*exp_run())
    assert m["convergence_time_10pct"] == pytest.approx(math.log(10.0), abs=1e-6)
    assert m["settling_time_5mm"] == pytest.approx(math.log(A / 0.005), abs=1e-6)
    assert m["iae_z1"] == pytest.approx(A * (1 - math.exp(-T_END)), rel=1e-6)
    rms = A * math.sqrt((math.exp(-10.0) - math.exp(-20.0)) / (2 * 5.0))
    assert m["rms_z1_5_10"] == pytest.approx(rms, rel=1e-6)
    assert m["max_abs_z1_after_5"] == pytest.approx(A * math.exp(-5.0), rel=1e-12)
    # monotone decay: the worst error after coming in is the 10 % level itself
    assert m["overshoot"] == pytest.approx(0.1 * A, rel=1e-12)


def test_window_partly_covered_and_uncovered() -> None:
    m = tracking_metrics(*exp_run(7.0))
    rms = A * math.sqrt((math.exp(-10.0) - math.exp(-14.0)) / (2 * 2.0))
    assert m["rms_z1_5_10"] == pytest.approx(rms, rel=1e-6)
    short = tracking_metrics(*exp_run(4.0))
    assert short["rms_z1_5_10"] is None
    assert short["max_abs_z1_after_5"] is None


def test_window_interpolated_at_its_ends() -> None:
    # a coarse grid that does not hit 5 s or 10 s: |z1|^2 linear in t is integrated exactly
    t = np.array([0.0, 4.0, 7.0, 11.0])
    e = np.sqrt(1.0 + t)  # |z1|^2 = 1 + t
    m = tracking_metrics(t, np.column_stack([e, 0 * e]), np.zeros((4, 1)))
    assert m["rms_z1_5_10"] == pytest.approx(math.sqrt(1.0 + 7.5), rel=1e-12)


def test_hand_array_nonmonotone() -> None:
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    e = np.array([1.0, 0.05, 0.2, 0.01, 0.0])
    assert first_crossing(t, e, 0.1) == pytest.approx(0.9 / 0.95)
    assert settling_time(t, e, 0.1) == pytest.approx(2.0 + 0.1 / 0.19)
    m = tracking_metrics(t, np.column_stack([0 * e, e]), np.zeros((5, 2)), band=0.1)
    assert m["convergence_time_10pct"] == pytest.approx(0.9 / 0.95)
    assert m["settling_time_5mm"] == pytest.approx(2.0 + 0.1 / 0.19)
    assert m["overshoot"] == pytest.approx(0.2)
    assert m["iae_z1"] == pytest.approx(0.525 + 0.125 + 0.105 + 0.005)


def test_crossing_edge_cases() -> None:
    t = np.array([0.0, 1.0, 2.0])
    assert first_crossing(t, [1.0, 2.0, 3.0], 0.5) is None
    assert first_crossing(t, [0.1, 2.0, 3.0], 0.5) == 0.0
    assert settling_time(t, [0.1, 0.2, 0.3], 0.5) == 0.0
    assert settling_time(t, [0.1, 0.2, 0.9], 0.5) is None
    never = tracking_metrics(t, np.ones((3, 2)), np.zeros((3, 2)))
    assert never["convergence_time_10pct"] is None
    assert never["overshoot"] is None
    assert never["settling_time_5mm"] is None


def test_torques() -> None:
    t = np.linspace(0.0, 10.0, 10001)
    const = tracking_metrics(t, np.zeros((t.size, 2)), np.tile([1.0, -2.0], (t.size, 1)))
    assert const["rms_tau"] == pytest.approx(math.sqrt(2.5), rel=1e-12)
    assert const["max_abs_tau"] == 2.0
    # two whole periods of 3 sin: rms 3/sqrt(2) (trapezoid on a periodic signal is exact)
    tau = 3.0 * np.sin(2 * np.pi * t / 5.0)[:, None]
    sine = tracking_metrics(t, np.zeros((t.size, 2)), tau)
    assert sine["rms_tau"] == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-9)
    assert sine["max_abs_tau"] == pytest.approx(3.0)


def test_weights_momentum_and_com() -> None:
    t, z1, tau = exp_run(2.0)
    T = t.size
    rng = np.random.default_rng(7)
    W = rng.normal(size=(T, 55, 2))
    fro = np.sqrt(np.sum(W**2, axis=(1, 2)))
    P = np.column_stack([1e-9 * t, np.zeros(T)]) + np.array([0.5, -0.5])
    L = 3e-9 * t + 1.0
    com = np.column_stack([np.zeros(T), -4e-10 * t]) + np.array([0.1, 0.2])
    m = tracking_metrics(
        t, z1, tau, W1_fro=fro, W2_fro=W, linear_momentum=P, angular_momentum=L, com=com
    )
    assert m["max_W1_fro"] == pytest.approx(fro.max(), rel=1e-14)
    assert m["max_W2_fro"] == pytest.approx(fro.max(), rel=1e-14)
    assert m["momentum_drift"] == pytest.approx(6e-9, rel=1e-9)
    assert m["com_drift"] == pytest.approx(8e-10, rel=1e-9)
    only_p = tracking_metrics(t, z1, tau, linear_momentum=P)
    assert only_p["momentum_drift"] == pytest.approx(2e-9, rel=1e-9)


def test_bad_input() -> None:
    t, z1, tau = exp_run(1.0)
    with pytest.raises(ValueError, match="z1"):
        tracking_metrics(t, z1[:-1], tau)
    with pytest.raises(ValueError, match="non-decreasing"):
        tracking_metrics(t[::-1], z1, tau)
    with pytest.raises(ValueError, match="com"):
        tracking_metrics(t, z1, tau, com=np.zeros((3, 2)))


def test_count_overshoots_of_a_damped_oscillation() -> None:
    """|e| = exp(-t/2) |cos(2 pi t)|: maxima near t = k/2 of height about exp(-k/4)."""
    from spacerobot.analysis import count_overshoots

    t = np.linspace(0.0, 10.0, 10_001)
    e = np.exp(-t / 2) * np.abs(np.cos(2 * np.pi * t))
    # heights 0.78, 0.61, 0.47, 0.37, 0.29, ...: four above 0.3; the start t = 0 is no maximum
    assert count_overshoots(t, e, 0.3, 0.0) == 4
    assert count_overshoots(t, e, 0.3, 0.75) == 3  # the maximum near t = 0.5 is cut off
    assert count_overshoots(t, e, 1.0, 0.0) == 0
    flat = np.array([0.0, 1.0, 2.0, 2.0, 2.0, 1.0, 0.0])
    assert count_overshoots(np.arange(7.0), flat, 1.5, 0.0) == 1  # a flat top counts once
    assert count_overshoots(np.arange(7.0), flat, 2.0, 0.0) == 0  # strictly above the level
