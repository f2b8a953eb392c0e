"""Spatial closed loop: exact tracking with the ideal model, CNN-L2 under model error,
invariants, determinism, statuses, the two-arm tree, the scenario dictionaries and the example.

The default scenario is :func:`circle_scenario`: ``satellite_7dof`` at its home configuration,
a circle of radius 0.15 m with normal (1, 0.5, 0.5) and one lap in 5 s, starting 5 cm from the
tool; RK4 at dt = 1 ms. Measured values (this machine) are quoted next to each bound.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.control.controllers import CONTROLLERS, Controller
from spacerobot.scenarios import ROBOT_PRESETS

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "spatial_circle_7dof.py"


def _error(result: sr.SimulationResult) -> np.ndarray:
    return np.linalg.norm(result.z1[:, :3], axis=1)


@pytest.fixture(scope="module")
def cnn_paper() -> sr.SimulationResult:
    """CNN-L2 on the 10-s circle against the "paper" true model."""
    return sr.simulate(sr.circle_scenario(t_final=10.0))


@pytest.mark.parametrize(
    "controller",
    [CONTROLLERS["backstepping"](), sr.ComputedTorque()],
    ids=["backstepping", "computed_torque"],
)
def test_ideal_model_tracks_exactly(controller: Controller) -> None:
    """True = nominal, no disturbance, networks off: the error dynamics are exact, so |z1|
    decays to round-off: < 1e-9 m after 3 s of a 5-s run (measured 1.4e-11 m for
    backstepping, 3e-13 m for computed torque), from 5 cm."""
    r = sr.simulate(sr.circle_scenario(controller=controller, uncertainty="ideal", t_final=5.0))
    assert r.ok, r.message
    e = _error(r)
    assert e[0] == pytest.approx(0.05, rel=1e-9)
    assert e[r.t >= 3.0].max() < 1e-9


@pytest.mark.parametrize("derivative", ["analytic", "filter"])
def test_cnn_l2_tracks_a_3d_circle_under_model_error(
    cnn_paper: sr.SimulationResult, derivative: str
) -> None:
    """CNN-L2 with the "paper" mass and inertia errors tracks the circle: rms |z1| over the
    second half < 1 mm (measured 0.22 mm for both derivatives), below the plain backstepping
    law's 1.26 mm; sigma_min(J0) stays above 0.3 (reachable, away from singularities)."""
    if derivative == "analytic":
        r = cnn_paper
    else:
        ctrl = sr.CNNL2Controller(derivative="filter")
        r = sr.simulate(sr.circle_scenario(controller=ctrl, t_final=10.0))
    assert r.ok, r.message
    assert r.metrics["rms_z1_second_half"] < 1e-3
    assert r.metrics["min_sigma_min"] > 0.3
    assert 0.1 < r.metrics["max_base_attitude_deg"] < 5.0  # the base turns (measured 1.09 deg)
    if derivative == "analytic":
        plain = sr.simulate(
            sr.circle_scenario(controller=CONTROLLERS["backstepping"](), t_final=10.0)
        )
        assert plain.ok
        assert r.metrics["rms_z1_second_half"] < 0.5 * plain.metrics["rms_z1_second_half"]


def test_invariants_over_the_run(cnn_paper: sr.SimulationResult) -> None:
    """Joint torques are internal and the start has zero momentum (true model): momentum stays
    below 1e-9 (measured 1.1e-10; RK4 error), the CoM within 1e-9 m, and the base quaternion
    has unit norm to 1e-12 after every step."""
    d = cnn_paper.data
    assert np.abs(d["linear_momentum"][0]).max() < 1e-12
    assert np.abs(d["angular_momentum"][0]).max() < 1e-12
    assert cnn_paper.metrics["momentum_drift"] < 1e-9
    assert cnn_paper.metrics["com_drift"] < 1e-9
    assert np.abs(d["quaternion_norm"] - 1.0).max() < 1e-12
    angle = d["base_attitude_angle"]
    assert angle[0] == 0.0 and np.isclose(np.degrees(angle.max()), 1.09, atol=0.05)


def test_metrics_and_series_shapes(cnn_paper: sr.SimulationResult) -> None:
    """The result has the planar metric names plus the spatial ones; series are (T, ...)."""
    from spacerobot.analysis.metrics import METRIC_KEYS

    r = cnn_paper
    T = r.t.size
    assert T == 1001 and r.t[-1] == pytest.approx(10.0)
    assert set(METRIC_KEYS) <= set(r.metrics)
    assert r.metrics["status"] == "success"
    assert r.data["x"].shape == (T, 3) and r.z1.shape == (T, 3) and r.tau.shape == (T, 7)
    assert r.data["base_quaternion"].shape == (T, 4)
    assert r.final_state.shape == (14 + 13 + 79 * 10,)
    with pytest.raises(ValueError):
        r.data["t"][0] = 1.0  # read-only


def test_rk4_converges_at_fourth_order() -> None:
    """The closed loop (controller evaluated at every stage, quaternion renormalised) keeps
    RK4's order: against dt = 0.25 ms, the final-state errors at dt = 4, 2 and 1 ms over
    0.4 s of CNN-L2 shrink by 2^(4 +- 0.3) per halving (measured 4.005, 4.005)."""
    final = {}
    for dt in (4e-3, 2e-3, 1e-3, 2.5e-4):
        s = sr.circle_scenario(t_final=0.4, dt=dt, log_every=round(0.4 / dt))
        final[dt] = sr.simulate(s).final_state
    err = [np.abs(final[dt] - final[2.5e-4]).max() for dt in (4e-3, 2e-3, 1e-3)]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.3), orders


def test_determinism() -> None:
    """The same scenario twice gives bit-identical series and final states."""
    s = sr.circle_scenario(t_final=1.0, uncertainty="random", seed=3)
    a, b = sr.simulate(s), sr.simulate(s)
    assert np.array_equal(a.final_state, b.final_state)
    for key in a.data:
        assert np.array_equal(a.data[key], b.data[key]), key


def test_run_into_a_singularity_returns_a_status() -> None:
    """Task-space PD towards a point out of reach stretches the arm until sigma_min(J0) falls
    below 1e-3: status 'singularity' (measured at t = 2.79 s), no exception, data up to then."""
    s = sr.circle_scenario(controller=sr.TaskSpacePD(), t_final=5.0)
    s = dataclasses.replace(s, reference=sr.Point3D((2.9, 0.1, 0.3)))
    r = sr.simulate(s)
    assert r.status == "singularity", r.message
    assert 0.5 < r.t[-1] < 5.0
    assert r.data["sigma_min"][-1] < 0.05
    assert "sigma_min" in r.message


def test_singular_start_returns_a_status() -> None:
    """Starting at the straight arm (sigma_min = 2.4e-5) stops at t = 0 with 'singularity'."""
    q0 = sr.satellite_7dof().neutral_configuration()
    ic = sr.InitialCondition(kind="rest", q0=tuple(q0))
    r = sr.simulate(sr.circle_scenario(initial_condition=ic, t_final=1.0))
    assert r.status == "singularity"
    assert r.t.size == 1 and r.data["sigma_min"][0] < 1e-3


class _NaNAfter:
    """A disturbance that becomes NaN at t >= 0.05 s."""

    def evaluate(self, t, n_joints):  # type: ignore[no-untyped-def]
        t = np.atleast_1d(t)
        return np.where(t[:, None] >= 0.05, np.nan, 0.0) * np.ones((1, n_joints))


def test_other_statuses() -> None:
    """'torque_limit' (abort mode), 'diverged' (|z1| beyond the limit), 'nan' (a NaN torque);
    the saturating limit keeps every |tau| at or below it."""
    base = sr.circle_scenario(t_final=0.5)
    r = sr.simulate(dataclasses.replace(base, torque_limit=1.0, torque_limit_mode="abort"))
    assert r.status == "torque_limit"
    sat = sr.simulate(dataclasses.replace(base, torque_limit=5.0))
    assert sat.ok and np.abs(sat.tau).max() <= 5.0 and np.isclose(np.abs(sat.tau).max(), 5.0)
    r = sr.simulate(dataclasses.replace(base, divergence_limit=0.01))
    assert r.status == "diverged" and r.t.size == 1
    r = sr.simulate(dataclasses.replace(base, disturbance=_NaNAfter()))
    assert r.status == "nan" and r.t[-1] < 0.06


@pytest.mark.parametrize(
    "controller",
    [sr.CNNL2Controller(), sr.ComputedTorque(), sr.TaskSpacePD()],
    ids=["cnn_l2", "computed_torque", "pd"],
)
def test_two_arm_tree_tracks_with_one_arm(controller: Controller) -> None:
    """satellite_two_arms: the right arm's tool tracks the circle with the right arm's joints
    while the left arm and the boom are held at home by the null-space joint servo (damping).
    Over 6 s with the paper model error: rms |z1| over the second half < 2 mm for CNN-L2 and
    computed torque (measured 0.14, 0.69 mm), < 5 cm for PD (36 mm); the held joints stay
    within 0.01 rad of home for CNN-L2 and computed torque (measured 1.4e-3, 6.8e-3 rad) and
    within 0.2 rad for PD, which holds them by damping alone (measured 0.11 rad)."""
    s = sr.circle_scenario("satellite_two_arms", controller=controller, t_final=6.0)
    assert s.frame == "right_tool" and s.task_joints == tuple(range(7, 13))
    r = sr.simulate(s)
    assert r.ok, r.message
    held = np.abs(r.q[:, 7:14] - np.array(ROBOT_PRESETS["satellite_two_arms"].home[:7])).max()
    if isinstance(controller, sr.TaskSpacePD):
        assert r.metrics["rms_z1_second_half"] < 0.05 and held < 0.2
    else:
        assert r.metrics["rms_z1_second_half"] < 2e-3 and held < 0.01
    assert r.metrics["momentum_drift"] < 1e-8


def test_held_arm_stays_exactly_at_home_with_the_ideal_model() -> None:
    """With true = nominal the held joints start at rest at home and z2 = 0 there, so they
    never move: deviation < 1e-12 rad over 2 s of backstepping on the two-arm tree."""
    s = sr.circle_scenario(
        "satellite_two_arms", controller=CONTROLLERS["backstepping"](),
        uncertainty="ideal", t_final=2.0,
    )  # fmt: skip
    r = sr.simulate(s)
    assert r.ok
    held = np.abs(r.q[:, 7:14] - np.array(ROBOT_PRESETS["satellite_two_arms"].home[:7])).max()
    assert held < 1e-12


def test_pose_task_holds_the_tool_attitude() -> None:
    """Optional 6-D task: position and e_R to the initial tool attitude. CNN-L2 over 5 s with
    the paper model error: rms position error over the second half < 1 mm and the tool
    attitude error below 0.5 degrees throughout (measured 0.11 deg), where the position task
    lets the tool turn by 23 degrees."""
    pose = sr.simulate(sr.circle_scenario(task="pose", t_final=5.0))
    pos = sr.simulate(sr.circle_scenario(t_final=5.0))
    assert pose.ok and pose.z1.shape[1] == 6
    assert pose.metrics["rms_z1_second_half"] < 1e-3
    assert pose.metrics["max_tool_attitude_error_deg"] < 0.5
    assert pos.metrics["max_tool_attitude_error_deg"] > 5.0


def test_scenario_dictionary_round_trip() -> None:
    """scenario_from_dict(scenario_to_dict(s)) of a spatial mapping runs identically; bad
    fields raise spacerobot.config.InputError naming the field (the studies-engine hook)."""
    from spacerobot.config import (
        InputError,
        resolve,
        scenario_file_from_dict,
        scenario_from_dict,
        scenario_to_dict,
    )

    spec = scenario_file_from_dict(
        {"kind": "spatial", "robot": "satellite_7dof", "t_final": 0.5,
         "controller": {"type": "cnn_l2", "k1": 8.0},
         "true_robot": {"uncertainty": "random", "delta": 0.2, "seed": 9},
         "disturbance": [{"type": "visible"}, {"type": "step", "joint": 6, "time": 0.1,
                                                "magnitude": 0.5}]}
    )  # fmt: skip
    s = resolve(spec)
    assert s.controller.k1 == 8.0  # type: ignore[attr-defined]
    taud = s.disturbance.evaluate(np.array([0.3]), 7)  # type: ignore[union-attr]
    assert taud.shape == (1, 7) and taud[0, 6] == 0.5 and taud[0, 0] != 0.0
    again = scenario_from_dict(scenario_to_dict(spec, s))
    a, b = sr.simulate(s), sr.simulate(again)
    assert np.array_equal(a.final_state, b.final_state)
    for bad, field in (
        ({"bogus": 1}, "bogus"),
        ({"controller": {"type": "lqr"}}, "controller.type"),
        ({"controller": {"k1": -1.0}}, "controller.k1"),
        ({"true_robot": {"uncertainty": "huge"}}, "uncertainty"),
        ({"reference": {"radius": -0.1}}, "reference.radius"),
        ({"disturbance": [{"type": "gust"}]}, "disturbance"),
    ):
        with pytest.raises(InputError, match=field):
            scenario_from_dict({"kind": "spatial", **bad})


def test_example_script_runs_quickly(tmp_path: Path) -> None:
    """examples/spatial_circle_7dof.py --quick (2 s) prints the rms error and the base
    attitude change and writes its PNG."""
    out = tmp_path / "fig.png"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLE), "--quick", "--out", str(out)],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "rms position error" in proc.stdout and "max base attitude change" in proc.stdout
    assert out.stat().st_size > 10_000
