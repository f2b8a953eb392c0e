"""Spatial controllers: identities of the law, the null space, the task Jacobian, the presets.

Tolerances are stated in each test; "relative" means divided by max(1, the largest reference
entry). Random states come from stated seeds.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import spacerobot as sp
import spacerobot as sr
from spacerobot.control.controllers import CONTROLLERS
from spacerobot.spatial import dynamics as spatial_dynamics
from spacerobot.spatial import engine
from spacerobot.spatial import layout as spatial_layout


def _random_state(scenario: sr.Scenario, rng: np.random.Generator) -> np.ndarray:
    """The initial augmented state with the joints moved by up to 0.3 rad, random joint rates
    at zero momentum (true model), the base turned by up to about 0.35 rad and random network
    weights in [-0.01, 0.01]."""
    x = engine.initial_state(scenario).copy()
    r = scenario.robot
    n = r.n_joints
    quat = np.append(rng.uniform(-0.1, 0.1, 3), 1.0)
    x[3:7] = quat / np.linalg.norm(quat)
    x[7 : r.nq] += rng.uniform(-0.3, 0.3, n)
    v_m = rng.uniform(-0.5, 0.5, n)
    x[r.nq : r.nq + 6] = sp.zero_momentum_base_velocity(scenario.true_robot, x[: r.nq], v_m)
    x[r.nq + 6 : r.nq + r.nv] = v_m
    x[r.nq + r.nv :] = rng.uniform(-0.01, 0.01, x.size - r.nq - r.nv)
    return x


@pytest.mark.parametrize("k_null", [0.0, 1.5])
@pytest.mark.parametrize("task", ["position", "pose"])
def test_s_hat_equals_J0_z2(k_null: float, task: str) -> None:
    """Eq. (25): s_hat = J0 qdot_m + f1_hat - xdot_d + k1 z1 equals J0 z2 to 1e-10 (absolute),
    with the networks' weights random and the null-space term off or on, at 5 random states."""
    rng = np.random.default_rng(25)
    ctrl = sr.CNNL2Controller(k_null=k_null)
    s = sr.circle_scenario(controller=ctrl, task=task, uncertainty="paper")
    for _ in range(5):
        x = _random_state(s, rng)
        sig = engine.control_signals(s, x, t=rng.uniform(0, 5))
        _, J0 = engine.task_jacobian(s, x[: s.robot.nq])
        assert np.abs(sig["f1_hat"]).max() > 1e-3  # the networks are active
        assert np.abs(sig["s_hat"] - J0 @ sig["z2"]).max() < 1e-10


@pytest.mark.parametrize(
    ("model", "joints"), [("satellite_7dof", None), ("satellite_two_arms", tuple(range(7, 13)))]
)
@pytest.mark.parametrize("task", ["position", "pose"])
def test_null_space_term_does_not_disturb_the_task(
    model: str, joints: tuple[int, ...] | None, task: str
) -> None:
    """J0 (I - J0^+ J0) = 0 to 1e-12 (absolute), N symmetric and idempotent to 1e-12, at 5
    random configurations; with task joints, N is the identity on the other joints."""
    rng = np.random.default_rng(3)
    s = sr.circle_scenario(model, task=task, task_joints=joints)
    for _ in range(5):
        q = _random_state(s, rng)[: s.robot.nq]
        _, J0 = engine.task_jacobian(s, q)
        N = spatial_dynamics.null_space_projector(J0)
        assert np.abs(J0 @ N).max() < 1e-12
        assert np.abs(N - N.T).max() < 1e-12
        assert np.abs(N @ N - N).max() < 1e-12
        if joints is not None:
            other = [j for j in range(s.robot.n_joints) if j not in joints]
            assert np.abs(J0[:, other]).max() == 0.0
            assert np.abs(N[np.ix_(other, other)] - np.eye(len(other))).max() < 1e-12


def test_null_space_term_leaves_the_task_velocity_unchanged() -> None:
    """J0 q_bar = -k1 z1 + xdot_d - f1_hat whatever k_null is (to 1e-10): the joint centering
    moves only the null space."""
    rng = np.random.default_rng(7)
    x = None
    outs = []
    for k_null in (0.0, 2.0):
        s = sr.circle_scenario(controller=sr.CNNL2Controller(k_null=k_null))
        x = _random_state(s, rng) if x is None else x
        sig = engine.control_signals(s, x, t=1.0)
        _, J0 = engine.task_jacobian(s, x[: s.robot.nq])
        outs.append((J0 @ sig["qbar"], sig["qbar"]))
    assert np.abs(outs[0][0] - outs[1][0]).max() < 1e-10
    assert np.abs(outs[0][1] - outs[1][1]).max() > 1e-3  # but q_bar itself differs


@pytest.mark.parametrize("task", ["position", "pose"])
def test_task_jacobian_matches_finite_differences(task: str) -> None:
    """At zero momentum dx/dt = J0 qdot_m: central differences of the task value (tool
    position and e_R) along the configuration rate, step 1e-6 s, agree to 1e-8 (relative)."""
    rng = np.random.default_rng(11)
    s = sr.circle_scenario(task=task, uncertainty="ideal")
    h = 1e-6
    for _ in range(5):
        x = _random_state(s, rng)
        q, v = x[: s.robot.nq], x[s.robot.nq : s.robot.nq + s.robot.nv]
        dq = sp.configuration_derivative(s.robot, q, v)
        xp, _ = engine.task_jacobian(s, q + h * dq)
        xm, _ = engine.task_jacobian(s, q - h * dq)
        _, J0 = engine.task_jacobian(s, q)
        fd = (xp - xm) / (2 * h)
        analytic = J0 @ v[6:]
        assert np.abs(fd - analytic).max() < 1e-8 * max(1.0, np.abs(analytic).max())


def test_measured_task_rate_equals_J0_qdot_for_the_ideal_model() -> None:
    """f1 = xdot - J0 qdot_m (logged) vanishes to 1e-12 when true = nominal and every joint
    serves the task: J* maps joint rates to the tool's (linear and e_R) rates at zero momentum."""
    rng = np.random.default_rng(5)
    s = sr.circle_scenario(task="pose", uncertainty="ideal")
    x = _random_state(s, rng)
    f1 = engine.control_signals(s, x)["f1"]
    assert f1.shape == (6,)
    assert np.abs(f1).max() < 1e-12


def test_orientation_error_is_sin_angle_times_axis() -> None:
    """e_R(R_d Rot(a, th), R_d) = sin(th) a (the axis in the R_d frame) to 1e-15, and 0 at
    R = R_d."""
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    Rd = Q * np.sign(np.linalg.det(Q))
    a = rng.standard_normal(3)
    a /= np.linalg.norm(a)
    th = 0.7
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    Rot = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
    assert np.abs(spatial_dynamics.orientation_error(Rd @ Rot, Rd) - math.sin(th) * a).max() < 1e-15
    assert np.abs(spatial_dynamics.orientation_error(Rd, Rd)).max() == 0.0


def test_analytic_qbar_rate_matches_the_closed_loop_derivative() -> None:
    """Option A: the logged dq_bar/dt agrees with the central difference of the logged q_bar
    (every step, dt = 1e-4 s) along a CNN-L2 run with the paper uncertainty to 2e-6
    (relative): the exact rate of the network input, of W1 and of J0 are consistent."""
    s = sr.circle_scenario(uncertainty="paper", t_final=0.3, dt=1e-4, log_every=1)
    r = sr.simulate(s)
    assert r.ok, r.message
    qbar, qbd, t = r.data["qbar"], r.data["qbar_dot"], r.t
    fd = (qbar[2:] - qbar[:-2]) / (t[2:] - t[:-2])[:, None]
    scale = np.abs(qbd).max()
    assert scale > 0.1
    assert np.abs(fd - qbd[1:-1]).max() < 2e-6 * scale  # measured 2.7e-7 (the FD error, ~dt^2)


def test_true_robot_presets() -> None:
    """'paper' scales the base by 0.9, body 1 by 1.1 and the rest by 1.3 (masses and inertias,
    exactly); 'random' is seeded and within [1 - delta, 1 + delta]; 'ideal' is the nominal
    model; the geometry never changes."""
    nom = sp.satellite_7dof()
    paper = sr.true_robot(nom, "paper")
    f = np.array([0.9, 1.1, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3])
    assert np.array_equal(paper.masses, nom.masses * f)
    assert np.array_equal(paper.inertias, nom.inertias * f[:, None, None])
    assert np.array_equal(paper.joint_origins, nom.joint_origins)
    assert np.array_equal(paper.coms, nom.coms)
    r1 = sr.true_robot(nom, "random", delta=0.2, seed=4)
    r2 = sr.true_robot(nom, "random", delta=0.2, seed=4)
    r3 = sr.true_robot(nom, "random", delta=0.2, seed=5)
    assert np.array_equal(r1.masses, r2.masses) and not np.array_equal(r1.masses, r3.masses)
    ratio = r1.masses / nom.masses
    assert ratio.min() >= 0.8 and ratio.max() <= 1.2
    assert sr.true_robot(nom, "ideal") is nom
    with pytest.raises(ValueError, match="uncertainty: unknown preset"):
        sr.true_robot(nom, "bogus")


def test_circle_reference_is_exact() -> None:
    """|x_d - c| = R and (x_d - c) . n = 0 to 1e-15 m; the derivatives match central
    differences (step 1e-5 s) to 1e-9 (relative)."""
    ref = sr.Circle3D(centre=(2.0, 0.1, 0.3), radius=0.2, normal=(1, 1, 1), omega=1.3)
    t = np.linspace(0, 5, 11)
    d = ref.evaluate(t)
    rel = d[:, 0] - np.array(ref.centre)
    assert np.abs(np.linalg.norm(rel, axis=1) - 0.2).max() < 1e-15
    assert np.abs(rel @ np.array(ref.normal)).max() < 1e-15
    h = 1e-5
    for k in range(3):
        fd = (ref.evaluate(t + h)[:, k] - ref.evaluate(t - h)[:, k]) / (2 * h)
        assert np.abs(fd - d[:, k + 1]).max() < 1e-9 * max(1.0, np.abs(d[:, k + 1]).max())


def test_controller_parameters_are_validated() -> None:
    """Bad gains and options raise ValueError naming the field."""
    with pytest.raises(ValueError, match=r"controller\.k1"):
        sr.CNNL2Controller(k1=-1.0)
    with pytest.raises(ValueError, match=r"controller\.derivative"):
        sr.CNNL2Controller(derivative="euler")
    with pytest.raises(ValueError, match=r"controller\.null_damping"):
        sr.TaskSpacePD(null_damping=-1.0)
    with pytest.raises(ValueError, match=r"input_map\.z1_scale"):
        sr.InputMap(z1_scale=0.0)
    assert CONTROLLERS["backstepping"]().networks is False
    # the basis length: 1 + 3 (2n + m + 9) = 79 for 7 joints and a position task
    assert spatial_layout.network_size(sr.CNNL2Controller(), 7, 3) == 79
    s = sr.circle_scenario()
    with pytest.raises(ValueError, match="task_joints"):
        dataclasses.replace(s, task_joints=(0, 1))
    with pytest.raises(ValueError, match="task: unknown"):
        dataclasses.replace(s, task="orientation")
