"""Tests of the closed loop (spec sections 2.4, 2.5, 5.3 and 8, items 7 to 9).

Provenance: the spec's identities (eq. 25: ``s_hat = J0 z2``), the exact analytic dq_bar/dt
of option A checked against numerical derivatives of the logged q_bar, the ideal-model
convergence to 1e-12 (spec 8.9), the zero-momentum invariants (spec 1.10), and the contracts
of :func:`simulate` (determinism, ``simulate_batch`` equal to ``simulate``, faults, torque
limits). Tolerances are stated per test with the value measured on x86-64 (RK4, dt = 1e-3
unless said otherwise).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import spacerobot as sr
from spacerobot import (
    InitialCondition,
    SimulationResult,
    simulate,
    simulate_batch,
)
from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, TaskSpacePD
from spacerobot.control.inputs import InputMap
from spacerobot.disturbances import ActuatorFault
from spacerobot.scenarios import paper_scenario

replace = dataclasses.replace


def norm_z1(r: SimulationResult) -> np.ndarray:
    """|z1| per sample, m."""
    return np.linalg.norm(r.z1, axis=1)


def assert_same_result(a: SimulationResult, b: SimulationResult) -> None:
    """Bit-identical data, final state, status, message and metrics."""
    assert a.status == b.status and a.message == b.message
    assert a.data.keys() == b.data.keys()
    for key in a.data:
        assert np.array_equal(a.data[key], b.data[key]), key
    assert np.array_equal(a.final_state, b.final_state)
    assert a.metrics == b.metrics


@pytest.fixture(scope="module")
def c1() -> SimulationResult:
    """Case C1 as specified: 20 s, dt = 1e-3, logged every 10 steps."""
    return simulate(paper_scenario("C1"))


@pytest.fixture(scope="module")
def c1_dense() -> SimulationResult:
    """Case C1 for 10 s, logged at every step."""
    return simulate(replace(paper_scenario("C1", t_final=10.0), log_every=1))


def test_c1_runs_on_the_specified_grid(c1):
    """C1 finishes; samples at k * 10 * dt up to t_final exactly, 2001 rows."""
    assert c1.ok and c1.status == "success" and c1.message == "finished at t = 20.000 s"
    assert c1.t.shape == (2001,)
    np.testing.assert_array_equal(c1.t, np.arange(2001) * 10 * 1e-3)
    assert "W1" not in c1.data and c1.data["theta"].shape == (2001, 55)


def test_logging_does_not_change_the_run(c1, c1_dense):
    """Logging every step for 10 s reproduces the first 10 s of the 20-s run bit for bit at
    the common samples (the loop is causal and logging is a read-only side output)."""
    for key in c1.data:
        assert np.array_equal(c1_dense.data[key][::10], c1.data[key][:1001]), key


def test_s_hat_equals_J0_z2(c1_dense):
    """Eq. (25): s_hat = J0 q_m' + f1_hat - x_d' + k1 z1 is identically J0 z2 (spec 8.7).

    J0 recomputed from the public ``generalized_jacobian`` (nominal robot) at the logged q.
    Tolerance 1e-12 of max |J0 z2| (0.12 m/s); measured 1.8e-14 relative (2e-15 m/s).
    """
    d = c1_dense.data
    J0 = sr.generalized_jacobian(c1_dense.scenario.robot, d["q"])
    J0z2 = np.einsum("tij,tj->ti", J0, d["z2"])
    scale = np.abs(J0z2).max()
    assert scale > 0.05  # the identity is not trivially 0 = 0
    assert np.abs(d["s_hat"] - J0z2).max() <= 1e-12 * scale


def test_z2_is_joint_rate_minus_virtual_command(c1_dense):
    """z2 = q_m' - q_bar (eq. 12) in the log (1e-14 rad/s, measured exact), and
    q_bar = J0^-1(-k1 z1 + x_d' - f1_hat) (eq. 11) from the public Jacobian to 1e-12 of
    max |q_bar| = 2.7 rad/s (measured 1.2e-15 relative)."""
    d = c1_dense.data
    np.testing.assert_allclose(d["z2"], d["qd"][:, 3:] - d["qbar"], rtol=0, atol=1e-14)
    J0 = sr.generalized_jacobian(c1_dense.scenario.robot, d["q"])
    v = -10.0 * d["z1"] + d["xd_dot"] - d["f1_hat"]
    qbar = np.linalg.solve(J0, v[..., None])[..., 0]
    np.testing.assert_allclose(d["qbar"], qbar, rtol=0, atol=1e-12 * np.abs(qbar).max())


def test_qbar_dot_is_derivative_of_qbar():
    """Option A's analytic dq_bar/dt equals the time derivative of the logged q_bar (spec 8.8).

    The central difference of a sampled q_bar has an O(dt^2) error of its own (measured
    2.2e-4 rad/s^2 at dt = 1e-3, during the 0.1-s transient where q_bar''' ~ 1e3), so the
    test runs C1 for 0.2 s at dt = 1e-4, logs every step and uses the five-point stencil
    (Richardson of the h and 2h central differences, O(dt^4)), at interior samples.
    Tolerance 1e-8 rad/s^2 absolute (|dq_bar/dt| up to 8.6); measured 1.1e-10. The plain
    central differences at dt = 1e-3 and 1e-4 show their O(dt^2) error: ratio 100 +- 10
    (measured 99.98), so the residual is the difference formula's, not the controller's.
    """
    runs = {
        dt: simulate(replace(paper_scenario("C1", t_final=0.2), dt=dt, log_every=1))
        for dt in (1e-3, 1e-4)
    }
    err2 = {}
    for dt, r in runs.items():
        qb, qbd = r.data["qbar"], r.data["qbar_dot"]
        err2[dt] = np.abs((qb[2:] - qb[:-2]) / (2 * dt) - qbd[1:-1]).max()
    qb, qbd = runs[1e-4].data["qbar"], runs[1e-4].data["qbar_dot"]
    assert np.abs(qbd).max() > 1.0
    five = (-qb[4:] + 8 * qb[3:-1] - 8 * qb[1:-3] + qb[:-4]) / (12 * 1e-4)
    assert np.abs(five - qbd[2:-2]).max() < 1e-8
    assert 90.0 < err2[1e-3] / err2[1e-4] < 110.0


def test_ideal_model_converges_to_machine_precision():
    """p_true = p_nom, tau_d = 0, networks off: max |z1| over [9, 10] s < 1e-9 m (spec 8.9).

    The error dynamics are then exactly linear and exponentially stable; measured 5.7e-13 m
    (the spec's prototype: 1e-12).
    """
    s = paper_scenario("C1", uncertainty="ideal", disturbance=False, networks=False, t_final=10.0)
    r = simulate(s)
    assert r.ok
    assert norm_z1(r)[r.t >= 9.0].max() < 1e-9


def test_matched_initial_condition(c1):
    """Matched IC (spec 5.3): z2(0) = 0 to 1e-12 (measured 9e-16), |z1(0)| = 0.119 m, and
    the base rates give zero linear and angular momentum with the TRUE model to 1e-12
    (measured 3e-15); the nominal model would not give zero (the check is not vacuous)."""
    s = c1.scenario
    q0, qd0 = c1.q[0], c1.qd[0]
    np.testing.assert_array_equal(q0, [0.0, 0.0, 0.0, np.pi / 4, 2 * np.pi / 3])
    assert np.abs(c1.z2[0]).max() < 1e-12
    assert np.linalg.norm(c1.z1[0]) == pytest.approx(0.119, abs=5e-4)
    P, L = sr.momentum(s.true_robot, q0, qd0)
    assert np.abs(P).max() < 1e-12 and abs(L) < 1e-12
    Pn, Ln = sr.momentum(s.robot, q0, qd0)
    assert max(np.abs(Pn).max(), abs(Ln)) > 1e-3
    qd_b = sr.zero_momentum_base_velocity(s.true_robot, q0, qd0[3:])
    np.testing.assert_allclose(qd0[:3], qd_b, rtol=0, atol=1e-15)


def test_rest_initial_condition():
    """Rest IC: q'(0) = 0 exactly; explicit IC: the given joint rates, zero-momentum base."""
    r = simulate(paper_scenario("C1", initial_condition="rest", t_final=0.01))
    assert np.all(r.qd[0] == 0.0)
    ic = InitialCondition(kind="explicit", qd_m0=(0.2, -0.1))
    r = simulate(replace(paper_scenario("C1", t_final=0.01), initial_condition=ic))
    np.testing.assert_array_equal(r.qd[0, 3:], [0.2, -0.1])
    P, L = sr.momentum(r.scenario.true_robot, r.q[0], r.qd[0])
    assert np.abs(P).max() < 1e-12 and abs(L) < 1e-12


def test_runs_are_deterministic():
    """Two runs of the same scenario are bit-identical (data, final state, metrics)."""
    s = paper_scenario("C1", t_final=2.0)
    assert_same_result(simulate(s), simulate(s))


def test_batch_equals_single_runs():
    """``simulate_batch`` over 4 different scenarios returns, in order, results bit-identical
    to ``simulate`` of each: different gains, IC, uncertainty, and a controller without
    networks (another state size, so another compiled group)."""
    scenarios = [
        paper_scenario("C1", t_final=2.0),
        paper_scenario("C4", initial_condition="rest", t_final=2.0),
        paper_scenario("C2", uncertainty="pert30", t_final=2.0),
        replace(paper_scenario("C1", t_final=2.0), controller=TaskSpacePD()),
    ]
    batch = simulate_batch(scenarios)
    assert len(batch) == 4
    for s, b in zip(scenarios, batch, strict=True):
        assert b.scenario is s
        assert_same_result(b, simulate(s))
    assert not np.array_equal(batch[0].z1, batch[2].z1)


def test_option_b_command_filter_tracks(c1_dense):
    """Option B (first-order command filter, tau_f = 0.01 s, spec 2.5) tracks and agrees with
    option A: rms |z1| on [5, 10] s < 3 mm (measured 1.43 mm; A: 1.41 mm), max |z1_B - z1_A|
    over the run < 5 mm (measured 4.0 mm, in the transient; 2.5 mm after 1 s). At t = 0,
    alpha = q_bar so the filtered dq_bar/dt is 0 (to 1e-12)."""
    ctrl = CNNL2Controller(derivative="filter")
    rb = simulate(replace(paper_scenario("C1", t_final=10.0), controller=ctrl))
    assert rb.ok
    assert rb.metrics["rms_z1_5_10"] < 3e-3
    assert np.abs(rb.z1 - c1_dense.z1[::10]).max() < 5e-3
    assert np.abs(rb.data["qbar_dot"][0]).max() < 1e-12


def test_velocity_input_map_tracks():
    """The velocity-including input map with option B performs about like the default
    (spec 2.3: steady |z1| ~ 1.9 mm): rms |z1| on [5, 10] s within 1.9 mm +- 25 %
    (measured 1.78 mm)."""
    ctrl = CNNL2Controller(input_map=InputMap(kind="velocity"), derivative="filter")
    r = simulate(replace(paper_scenario("C1", t_final=10.0), controller=ctrl))
    assert r.ok
    assert r.metrics["rms_z1_5_10"] == pytest.approx(1.9e-3, rel=0.25)


def test_invariants_conserved_in_closed_loop(c1):
    """The true plant keeps zero momentum and a fixed CoM under the controller (spec 1.10):
    momentum drift < 1e-9 and CoM drift < 1e-9 m over 20 s (measured 4.8e-11, 9.2e-12 m)."""
    assert c1.metrics["momentum_drift"] < 1e-9
    assert c1.metrics["com_drift"] < 1e-9


def test_logged_signals_match_public_functions(c1_dense):
    """x = r_e(q), x' = [J_b J_m] q', and f1 = x' - J0 q_m' (spec 2.6) recomputed from the
    public kinematics (true model for x', nominal J0), to 1e-13 m/s absolute (|x'| up to
    1.23 m/s, |f1| up to 0.13 m/s; measured 2e-16 and 4e-16)."""
    d, s = c1_dense.data, c1_dense.scenario
    np.testing.assert_allclose(d["x"], sr.end_effector(s.true_robot, d["q"]), rtol=0, atol=1e-14)
    J = sr.end_effector_jacobian(s.true_robot, d["q"])
    xdot = np.einsum("tij,tj->ti", J, d["qd"])
    np.testing.assert_allclose(d["xdot"], xdot, rtol=0, atol=1e-13)
    J0 = sr.generalized_jacobian(s.robot, d["q"])
    f1 = xdot - np.einsum("tij,tj->ti", J0, d["qd"][:, 3:])
    assert np.abs(f1).max() > 1e-3  # the model uncertainty really shows in f1
    np.testing.assert_allclose(d["f1"], f1, rtol=0, atol=1e-13)
    np.testing.assert_allclose(d["z1"], d["x"] - d["xd"], rtol=0, atol=0)


def test_logged_weights_and_network_outputs():
    """With ``log_weights``: W1 (T, L, 2) and W2 (T, L, 2); their Frobenius norms are the
    logged W1_fro, W2_fro, and f1_hat = W1^T Theta, f2_hat = W2^T Theta (eq. 7), to 1e-14."""
    r = simulate(replace(paper_scenario("C1", t_final=1.0), log_weights=True))
    d = r.data
    assert d["W1"].shape == (101, 55, 2) and d["W2"].shape == (101, 55, 2)
    assert np.all(d["W1"][0] == 0.0) and np.all(d["W2"][0] == 0.0)
    np.testing.assert_allclose(np.linalg.norm(d["W1"], axis=(1, 2)), d["W1_fro"], atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(d["W2"], axis=(1, 2)), d["W2_fro"], atol=1e-14)
    np.testing.assert_allclose(
        np.einsum("tli,tl->ti", d["W1"], d["theta"]), d["f1_hat"], atol=1e-14
    )
    np.testing.assert_allclose(
        np.einsum("tli,tl->ti", d["W2"], d["theta"]), d["f2_hat"], atol=1e-14
    )
    assert d["W1_fro"][-1] > 0.01


@pytest.mark.parametrize(
    "controller",
    [TaskSpacePD(), ComputedTorque(), CNNL2Controller(networks=False)],
    ids=["pd", "computed_torque", "no_networks"],
)
def test_baselines_run_on_c1(controller):
    """The baselines run C1 (10 s) to success with finite metrics and hold the EE within a
    sanity band of rms |z1| on [5, 10] s < 3 cm (measured: PD 22.7 mm, computed torque 0.9 mm,
    no networks 9.0 mm). Without networks the weights stay exactly 0."""
    r = simulate(replace(paper_scenario("C1", t_final=10.0), controller=controller))
    assert r.ok, r.message
    assert np.isfinite(r.metrics["rms_z1_5_10"]) and r.metrics["rms_z1_5_10"] < 0.03
    assert np.all(r.data["W1_fro"] == 0.0) and np.all(r.data["W2_fro"] == 0.0)


def test_computed_torque_exact_with_ideal_model():
    """Computed torque with p_true = p_nom and no disturbance linearises the error exactly:
    max |z1| after 5 s < 1e-9 m (measured 2.7e-12 m; kp = 100, kd = 20)."""
    s = paper_scenario("C1", uncertainty="ideal", disturbance=False, t_final=10.0)
    r = simulate(replace(s, controller=ComputedTorque()))
    assert r.ok
    assert norm_z1(r)[r.t >= 5.0].max() < 1e-9


def test_actuator_fault_halves_torque(c1):
    """ActuatorFault(joint 0, start 5 s, effectiveness 0.5): tau_m = 0.5 tau on joint 0 from
    t = 5 s on and tau_m = tau elsewhere, exactly (a product by 0.5 is exact). The run is
    bit-identical to the healthy one before 5 s and differs after."""
    fault = ActuatorFault(joint=0, start=5.0, effectiveness=0.5)
    r = simulate(replace(c1.scenario, t_final=10.0, faults=(fault,)))
    assert r.ok
    on = r.t >= 5.0
    tau, tau_m = r.tau, r.data["tau_m"]
    np.testing.assert_array_equal(tau_m[on, 0], 0.5 * tau[on, 0])
    np.testing.assert_array_equal(tau_m[~on], tau[~on])
    np.testing.assert_array_equal(tau_m[:, 1], tau[:, 1])
    healthy = {k: v[: r.t.size] for k, v in c1.data.items()}
    assert np.array_equal(r.data["q"][~on], healthy["q"][~on])
    assert not np.array_equal(r.data["q"][r.t > 5.0], healthy["q"][r.t > 5.0])


def test_torque_limit_saturates(c1):
    """torque_limit = 10 N m (mode 'saturate'; C1 peaks at 12.2 N m): |tau| <= 10 everywhere,
    the limit is reached (24 samples in the measured run) and the run still succeeds."""
    assert np.abs(c1.tau).max() > 12.0
    r = simulate(replace(c1.scenario, t_final=10.0, torque_limit=10.0))
    assert r.ok
    assert np.abs(r.tau).max() <= 10.0
    assert np.sum(np.abs(r.tau) == 10.0) >= 5
    np.testing.assert_array_equal(r.data["tau_m"], r.tau)
