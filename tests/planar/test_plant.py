"""Tests of the plant simulator: invariants, integrator order, fast path, errors.

Reference run: the paper robot from q0 = [0, 0, 0, pi/4, 2 pi/3] (spec 8.10) with seeded random
joint rates and smooth seeded torques (sums of sinusoids in t plus a PD term on the joints), so
the arm sweeps through large angles while the torques stay bounded.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import spacerobot as sr
from spacerobot import PlantResult, simulate_plant

ROBOT = sr.paper2015()
Q0 = np.array([0.0, 0.0, 0.0, np.pi / 4, 2 * np.pi / 3])


def random_torque(seed: int, scale: float = 1.0):
    """Smooth seeded torque ``tau(t, q, qd)``: three sinusoids per joint minus a PD term."""
    rng = np.random.default_rng(seed)
    amp = scale * rng.normal(size=(3, 2))
    omega = rng.uniform(0.5, 3.0, size=(3, 2))
    phase = rng.uniform(0.0, 2 * np.pi, size=(3, 2))

    def tau(t, q, qd):
        wave = (amp * np.sin(omega * t + phase)).sum(axis=0)
        return wave - 2.0 * np.sin(q[3:] - Q0[3:]) - 0.5 * qd[3:]

    return tau


@pytest.fixture(scope="module")
def qd_m0() -> np.ndarray:
    return np.random.default_rng(7).uniform(-1.0, 1.0, size=2)


@pytest.fixture(scope="module")
def rk4_run(qd_m0) -> PlantResult:
    """10 s of RK4 at dt = 1e-3 under the random torque, zero initial momentum."""
    return simulate_plant(ROBOT, random_torque(11), q0=Q0, qd_m0=qd_m0, t_final=10.0)


def test_reference_run_moves_the_arm(rk4_run):
    """Sanity: the run succeeds, costs 4 evaluations a step, and the joints really move."""
    assert rk4_run.success and rk4_run.status == 0
    assert rk4_run.nfev == 4 * 10_000
    assert rk4_run.t.shape == (10_001,) and rk4_run.t[-1] == pytest.approx(10.0, abs=1e-12)
    assert np.ptp(rk4_run.q[:, 3:], axis=0).min() > 0.3  # rad
    assert np.abs(rk4_run.tau).max() > 0.5  # N m


def test_momentum_and_com_conserved(rk4_run):
    """Zero momentum stays zero: |P|, |L_O| and their drift < 1e-9, CoM drift < 1e-9 m.

    Measured (x86-64, RK4 at dt = 1e-3, 10 s): momentum drift 3e-12, CoM drift 4e-13 m.
    """
    assert np.abs(rk4_run.linear_momentum[0]).max() < 1e-12
    assert abs(rk4_run.angular_momentum[0]) < 1e-12
    assert rk4_run.momentum_drift < 1e-9
    assert np.abs(rk4_run.linear_momentum).max() < 1e-9
    assert np.abs(rk4_run.angular_momentum).max() < 1e-9
    assert rk4_run.com_drift < 1e-9


def test_zero_momentum_constraint_holds_along_run(rk4_run):
    """``qd_b = -H_b^-1 H_bm qd_m`` at every sample to 1e-9 (spec 1.6); measured 5e-14."""
    qd_b = sr.zero_momentum_base_velocity(ROBOT, rk4_run.q, rk4_run.qd[:, 3:])
    assert np.abs(qd_b - rk4_run.qd[:, :3]).max() < 1e-9


def test_energy_conserved_without_torque(qd_m0):
    """tau = None for 10 s: energy drift < 1e-10 relative; measured 2e-13 (T(0) = 0.56 J).

    Also the momentum (< 1e-9) and the CoM (< 1e-9 m) on the compiled path.
    """
    res = simulate_plant(ROBOT, None, q0=Q0, qd_m0=qd_m0, t_final=10.0)
    assert res.kinetic_energy[0] > 0.05
    assert res.energy_drift < 1e-10 * res.kinetic_energy[0]
    assert res.momentum_drift < 1e-9
    assert res.com_drift < 1e-9
    assert np.array_equal(res.tau, np.zeros((10_001, 2)))


def test_rk4_converges_at_fourth_order():
    """Error against DOP853 (rtol 1e-13, atol 1e-14) at dt = 4, 2, 1 ms, 2 s of fast motion.

    The observed orders log2(e(2h)/e(h)) must lie in [3.7, 4.3]; measured 3.97 and 3.98, with
    errors 1.4e-5, 8.9e-7, 5.6e-8, far above the reference's own error.
    """
    tau, qd_m0 = random_torque(3, scale=5.0), np.array([2.0, -3.0])
    kw = {"q0": Q0, "qd_m0": qd_m0, "t_final": 2.0}
    ref = simulate_plant(ROBOT, tau, **kw, dt=4e-3, method="adaptive", rtol=1e-13, atol=1e-14)
    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        res = simulate_plant(ROBOT, tau, **kw, dt=dt, log_every=round(4e-3 / dt))
        np.testing.assert_allclose(res.t, ref.t, rtol=0, atol=1e-12)
        errors.append(max(np.abs(res.q - ref.q).max(), np.abs(res.qd - ref.qd).max()))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders >= 3.7) & (orders <= 4.3)), (errors, orders)


def test_constant_torque_compiled_path_equals_callable_path(qd_m0):
    """The compiled constant-torque loop and the Python loop agree bit for bit (x86-64)."""
    u = np.array([0.3, -0.2])
    kw = {"q0": Q0, "qd_m0": qd_m0, "t_final": 2.0, "log_every": 7}
    fast = simulate_plant(ROBOT, u, **kw)
    slow = simulate_plant(ROBOT, lambda t, q, qd: u, **kw)
    assert np.array_equal(fast.t, slow.t)
    assert np.array_equal(fast.q, slow.q) and np.array_equal(fast.qd, slow.qd)
    assert np.array_equal(fast.tau, slow.tau)
    assert fast.nfev == slow.nfev == 8000


def test_zero_torque_none_equals_zeros(qd_m0):
    """tau = None is tau = zeros, and the same call twice is bit-identical (determinism)."""
    kw = {"q0": Q0, "qd_m0": qd_m0, "t_final": 0.5}
    a = simulate_plant(ROBOT, None, **kw)
    b = simulate_plant(ROBOT, np.zeros(2), **kw)
    c = simulate_plant(ROBOT, None, **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.qd, b.qd)
    assert np.array_equal(a.q, c.q) and np.array_equal(a.qd, c.qd)


def test_adaptive_agrees_with_rk4(rk4_run, qd_m0):
    """DOP853 at the default rtol 1e-10, atol 1e-12 matches RK4 (dt = 1e-3) to 1e-9 over 10 s.

    Measured: 1.8e-10 in q and qd, almost all of it the adaptive run's own error (RK4 is
    1e-12 from a DOP853 run at rtol 1e-13). Torques agree to 1e-8 (measured 4e-10).
    Cost budget: nfev < 5000 (measured 1637).
    """
    ad = simulate_plant(
        ROBOT, random_torque(11), q0=Q0, qd_m0=qd_m0, t_final=10.0, method="adaptive"
    )
    assert ad.success and ad.method == "adaptive"
    assert ad.nfev < 5000
    assert np.array_equal(ad.t, rk4_run.t)
    assert np.abs(ad.q - rk4_run.q).max() < 1e-9
    assert np.abs(ad.qd - rk4_run.qd).max() < 1e-9
    np.testing.assert_allclose(ad.tau, rk4_run.tau, rtol=0, atol=1e-8)


def test_given_qd0_keeps_its_momentum():
    """With qd0 given (nonzero momentum), P and L_O are conserved at their initial values."""
    qd0 = np.array([0.1, -0.05, 0.2, 0.5, -0.4])
    res = simulate_plant(ROBOT, random_torque(5), q0=Q0, qd0=qd0, t_final=1.0)
    np.testing.assert_array_equal(res.qd[0], qd0)
    assert np.abs(res.linear_momentum[0]).max() > 1.0
    assert res.momentum_drift < 1e-9
    # the CoM moves uniformly: r_G(t) = r_G(0) + P t / M, to 1e-9 m
    expected = res.center_of_mass[0] + np.outer(res.t, res.linear_momentum[0]) / ROBOT.total_mass
    assert np.abs(res.center_of_mass - expected).max() < 1e-9


def test_logging_grid_and_frozen_result(qd_m0):
    """log_every keeps every k-th step plus the final one; the result is read-only."""
    res = simulate_plant(ROBOT, None, q0=Q0, qd_m0=qd_m0, t_final=1.0, log_every=300)
    np.testing.assert_allclose(res.t, [0.0, 0.3, 0.6, 0.9, 1.0], rtol=0, atol=1e-15)
    assert res.q.shape == res.qd.shape == (5, 5)
    assert res.tau.shape == (5, 2)
    assert res.linear_momentum.shape == (5, 2) and res.angular_momentum.shape == (5,)
    assert res.center_of_mass.shape == (5, 2) and res.kinetic_energy.shape == (5,)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.status = 1  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        res.q[0, 0] = 1.0


def test_non_finite_state_is_a_status_not_an_exception(qd_m0):
    """A torque that turns NaN stops the run with status -1; the kept samples are finite."""

    def tau(t, q, qd):
        return np.full(2, np.nan) if t > 0.25 else np.zeros(2)

    for method in ("rk4", "adaptive"):
        res = simulate_plant(ROBOT, tau, q0=Q0, qd_m0=qd_m0, t_final=1.0, method=method)
        assert res.status == -1 and not res.success, method
        assert res.t[-1] <= 0.25 + 1e-12 and np.isfinite(res.q).all(), method
    huge = simulate_plant(ROBOT, [1e308, -1e308], q0=Q0, t_final=1.0)  # compiled path
    assert huge.status == -1 and "non-finite" in huge.message
    assert huge.t.shape == (1,) and np.isfinite(huge.qd).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"dt": 3e-3}, "dt"),  # 1 s is not a whole number of 3 ms steps
        ({"dt": 2.0}, "dt"),  # longer than t_final
        ({"t_final": 0.0}, "t_final"),
        ({"q0": np.zeros(4)}, "q0"),
        ({"q0": np.zeros((1, 5))}, "q0"),
        ({"q0": [0, 0, np.nan, 0, 0]}, "q0"),
        ({"qd_m0": np.zeros(3)}, "qd_m0"),
        ({"qd0": np.zeros(2)}, "qd0"),
        ({"qd0": np.zeros(5), "qd_m0": np.zeros(2)}, "qd_m0"),
        ({"tau": np.zeros(3)}, "tau"),
        ({"tau": lambda t, q, qd: np.zeros(3)}, "tau"),
        ({"method": "euler"}, "method"),
        ({"log_every": 0}, "log_every"),
        ({"log_every": 1.5}, "log_every"),
        ({"method": "adaptive", "rtol": 0.0}, "rtol"),
        ({"method": "adaptive", "atol": -1.0}, "atol"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(kwargs, name):
    """Each bad argument raises ValueError whose message starts with the argument's name."""
    call = {"tau": None, "q0": Q0, "t_final": 1.0} | kwargs
    tau = call.pop("tau")
    with pytest.raises(ValueError, match=f"^{name}:"):
        simulate_plant(ROBOT, tau, **call)


def test_public_api_exports():
    """simulate_plant and PlantResult are re-exported at the top level."""
    assert sr.simulate_plant is simulate_plant
    assert sr.PlantResult is PlantResult
    assert {"simulate_plant", "PlantResult"} <= set(sr.__all__)
