"""Failures are values: runs that meet a singularity, blow up or hit a torque limit return a
status, a message, the data up to that point and a metrics dict, and never raise.

Provenance: the house style ("a run that diverges or meets a singularity returns a status, so
a study of 10,000 runs finishes") and the PIW guard of spec section 7, item 24 (stop when
|det J_G0| < 1e-3). The singular set of J* is not q2 = 0 but a curve near it (spec 1.11);
the tests locate it with the public ``generalized_jacobian``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import spacerobot as sr
from spacerobot import InitialCondition, SimulationResult, simulate
from spacerobot.analysis.metrics import METRIC_KEYS
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.disturbances import Step
from spacerobot.references import Circle
from spacerobot.scenarios import paper_scenario

replace = dataclasses.replace
STATUSES = {"success", "singularity", "nan", "diverged", "torque_limit"}
NOMINAL = sr.paper2015()


def singular_q2(q1: float) -> float:
    """The q2 in [0, 0.5] rad where det J_G0(theta0 = 0, q1, q2) = 0 (nominal model)."""

    def det(q2: float) -> float:
        return float(np.linalg.det(sr.generalized_jacobian(NOMINAL, [0.0, 0.0, 0.0, q1, q2])))

    return brentq(det, 0.0, 0.5, xtol=1e-15)


def check_failure_result(r: SimulationResult, status: str) -> None:
    """The common contract of a stopped run."""
    assert r.status == status and not r.ok
    assert r.status in STATUSES
    assert r.message.startswith("stopped at t = ")
    assert isinstance(r.metrics, dict)
    assert r.metrics["status"] == status
    assert r.metrics["final_time"] == r.t[-1]
    assert r.t.size >= 1 and np.all(np.diff(r.t) > 0)
    for key, value in r.data.items():
        assert value.shape[0] == r.t.size, key


def test_singular_curve_is_near_but_not_at_q2_zero():
    """At q1 = 0.3 rad, det J_G0 = 0 at q2 = 0.0937 rad (spec 1.11: the singular set is a
    curve, not q2 = 0); at q2 = 0 the determinant is -0.0249. Reference values from the
    nominal model, 1e-4."""
    assert singular_q2(0.3) == pytest.approx(0.09368, abs=1e-4)
    det0 = np.linalg.det(sr.generalized_jacobian(NOMINAL, [0.0, 0.0, 0.0, 0.3, 0.0]))
    assert det0 == pytest.approx(-0.02486, abs=1e-4)


def test_start_at_dynamic_singularity():
    """A rest start on the singular curve (q1 = 0.3, q2 = 0.0937) returns 'singularity' at
    t = 0 without raising: one logged row (the initial state, |det J_G0| < 1e-12) and a
    message naming the singularity."""
    q0 = (0.0, 0.0, 0.0, 0.3, singular_q2(0.3))
    s = replace(
        paper_scenario("C1", t_final=1.0), initial_condition=InitialCondition(kind="rest", q0=q0)
    )
    r = simulate(s)
    check_failure_result(r, "singularity")
    assert "dynamic singularity" in r.message and "t = 0.000 s" in r.message
    assert r.t.size == 1 and r.data["manipulability"][0] < 1e-12
    np.testing.assert_array_equal(r.q[0], q0)


def test_singularity_threshold_is_honoured():
    """At q2 = 0 (|det J_G0| = 0.0249 > the default 1e-3) a rest start is not stopped by the
    guard; it blows up in the first step instead ('diverged' or 'nan', no exception). With
    ``singularity_threshold = 0.05`` the guard stops it at t = 0 as 'singularity'."""
    ic = InitialCondition(kind="rest", q0=(0.0, 0.0, 0.0, 0.3, 0.0))
    s = replace(paper_scenario("C1", t_final=1.0), initial_condition=ic)
    r = simulate(s)
    assert r.status in {"diverged", "nan"} and not r.ok
    assert r.data["manipulability"][0] == pytest.approx(0.02486, abs=1e-4)
    r = simulate(replace(s, singularity_threshold=0.05))
    check_failure_result(r, "singularity")
    assert r.t.size == 1


def test_singularity_reached_during_run():
    """A radius-1 circle centred at (0.8, 1.0), off the system CoM, drives the arm towards a
    dynamic singularity (spec 5.3). With the guard at 0.05 the run stops as 'singularity'
    after about 1.9 s (measured 1.941 s) with the data up to then: every logged |det J_G0|
    is >= 0.05 and the last one is within 0.01 of it (the stopping step is not a log row)."""
    c = (0.8, 1.0)
    phase = math.atan2(0.9659258 - c[1], 0.2411810 - c[0])  # x_d(0) - c along x(0) - c
    s = replace(
        paper_scenario("C1", t_final=5.0),
        reference=Circle(centre=c, radius=1.0, phase=phase),
        singularity_threshold=0.05,
    )
    r = simulate(s)
    check_failure_result(r, "singularity")
    assert 1.0 < r.t[-1] < 3.0
    m = r.data["manipulability"]
    assert np.all(m >= 0.05) and m[-1] < 0.06
    assert r.metrics["rms_z1_5_10"] is None  # the window was never reached


@pytest.mark.parametrize(
    "controller",
    [CNNL2Controller(xi1=1e-9), CNNL2Controller(k1=1e6)],
    ids=["xi1=1e-9", "k1=1e6"],
)
def test_extreme_gain_returns_failure(controller):
    """An absurd gain (adaptation 3e8 times faster than Table 1's, or k1 = 1e6 with
    dt = 1e-3, far beyond RK4's stability limit) blows the state up: the run returns
    'diverged' or 'nan' (measured: 'diverged' after the first step), never raises."""
    r = simulate(replace(paper_scenario("C1", t_final=2.0), controller=controller))
    assert r.status in {"diverged", "nan"}
    check_failure_result(r, r.status)
    assert r.t[-1] < 0.1


def test_torque_limit_abort_at_start():
    """torque_limit = 5 N m in mode 'abort': C1 needs 12 N m at t = 0, so the run stops at
    once with status 'torque_limit' and a message naming the limit."""
    r = simulate(
        replace(paper_scenario("C1", t_final=2.0), torque_limit=5.0, torque_limit_mode="abort")
    )
    check_failure_result(r, "torque_limit")
    assert "limit 5 N m" in r.message and r.t.size == 1


def test_torque_limit_abort_during_run():
    """torque_limit = 13 N m (above C1's 12.2 N m peak) in mode 'abort', and a 20 N m step
    disturbance on joint 0 at t = 5 s: the controller's answer exceeds the limit soon after
    (measured t = 5.047 s); the data and the full metrics of the first 5 s come back."""
    s = replace(
        paper_scenario("C1", t_final=10.0),
        disturbance=Step(joint=0, time=5.0, magnitude=20.0),
        torque_limit=13.0,
        torque_limit_mode="abort",
    )
    r = simulate(s)
    check_failure_result(r, "torque_limit")
    assert 5.0 <= r.t[-1] < 5.5
    assert np.abs(r.tau).max() <= 13.0
    assert set(METRIC_KEYS) <= r.metrics.keys()
    assert r.metrics["rms_z1_5_10"] is not None


def test_metrics_keys_present_when_stopped_at_start():
    """Even a run stopped at t = 0 reports every tracking-metric key (None where undefined),
    so a study can tabulate all runs with the same columns."""
    r = simulate(
        replace(paper_scenario("C1", t_final=2.0), torque_limit=5.0, torque_limit_mode="abort")
    )
    assert r.status == "torque_limit"
    missing = set(METRIC_KEYS) - r.metrics.keys()
    assert not missing, sorted(missing)
