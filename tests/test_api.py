"""Tests of the public API at the top level: one front over the planar and spatial engines.

Contract (the one-front issue): ``spacerobot.simulate`` and ``spacerobot.paper_scenario`` (and
every name of ``__all__``) are importable from the top level; ``import spacerobot`` imports
nothing heavy (PEP 562 lazy names); one result class for both robot kinds; the dynamics
functions dispatch on the robot's type.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import spacerobot as sr


def test_every_public_name_resolves():
    """Each name of ``__all__`` imports (lazily) and ``dir`` lists it."""
    for name in sr.__all__:
        assert getattr(sr, name) is not None, name
        assert name in dir(sr)
    with pytest.raises(AttributeError, match="no attribute 'simulate_spatial'"):
        sr.simulate_spatial


def test_import_is_light():
    """``import spacerobot`` loads neither numba, the kernels, pydantic nor the URDF parser
    (they cost seconds of start-up); a fresh interpreter shows what is loaded."""
    code = (
        "import sys, spacerobot; "
        "heavy = [m for m in ('numba', 'pydantic', 'yourdfpy', 'scipy', 'pandas', 'matplotlib', "
        "'spacerobot.planar._kernels', 'spacerobot.spatial') if m in sys.modules]; "
        "print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_one_result_class_for_both_kinds():
    """The acceptance lines: C1 and the 7-joint circle return the same class with t, z1, tau,
    status, message and metrics (``iae_z1`` among the spatial metrics)."""
    planar = sr.simulate(sr.paper_scenario("C1", t_final=1.0))
    spatial = sr.simulate(sr.circle_scenario("satellite_7dof", t_final=0.5))
    for r in (planar, spatial):
        assert type(r) is sr.SimulationResult
        assert r.status == "success" and r.message.startswith("finished at t =")
        assert r.t.ndim == 1 and r.z1.shape[0] == r.t.size and r.tau.shape[0] == r.t.size
        assert np.isfinite(r.metrics["iae_z1"]) and r.metrics["status"] == "success"
    assert planar.scenario.kind == "planar" and spatial.scenario.kind == "spatial"
    assert planar.z1.shape[1] == 2 and spatial.z1.shape[1] == 3
    assert spatial.v is spatial.qd and planar.qd.shape[1] == 5


def test_results_are_read_only():
    """Both kinds of result hold read-only arrays (the frozen result of the style guide)."""
    for r in (
        sr.simulate(sr.paper_scenario("C1", t_final=0.1)),
        sr.simulate(sr.circle_scenario("satellite_7dof", t_final=0.1)),
    ):
        for name, value in r.data.items():
            assert not value.flags.writeable, name
        assert not r.final_state.flags.writeable


def test_dynamics_dispatch_on_the_robot_type():
    """The same function names serve both kinds: planar shapes (3 + n) and spatial (6 + n)."""
    planar = sr.paper2015()
    q = np.array([0.1, -0.2, 0.3, 0.7, 1.9])
    assert sr.mass_matrix(planar, q).shape == (5, 5)
    assert sr.generalized_jacobian(planar, q).shape == (2, 2)
    spatial = sr.satellite_7dof()
    qs = spatial.neutral_configuration()
    assert sr.mass_matrix(spatial, qs).shape == (13, 13)
    assert sr.generalized_jacobian(spatial, qs, position_only=True).shape == (3, 7)
    assert sr.end_effector(spatial, qs, frame="tool").shape == (3,)


def test_planar_robots_refuse_spatial_options():
    """A planar robot has one end-effector: a frame name is refused by name."""
    with pytest.raises(ValueError, match="frame: applies to spatial robots only"):
        sr.end_effector(sr.paper2015(), np.zeros(5), frame="tool")
    with pytest.raises(ValueError, match="reference: applies to spatial robots only"):
        sr.end_effector_jacobian(sr.paper2015(), np.zeros(5), reference="world")
    with pytest.raises(ValueError, match="robot: expected a PlanarRobot or a SpatialRobot"):
        sr.mass_matrix("paper2015", np.zeros(5))


def test_planar_end_effector_pose():
    """A planar robot's pose: the end-effector position in z = 0 and the rotation about z by
    the absolute angle of the last link (theta0 + alpha + q1 + q2)."""
    robot = sr.paper2015()
    q = np.array([0.1, -0.2, 0.3, 0.7, 1.9])
    T = sr.end_effector_pose(robot, q)
    phi = 0.3 + 0.7 + 1.9
    np.testing.assert_allclose(
        T[:2, :2], [[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]], atol=1e-15
    )
    np.testing.assert_array_equal(T[:2, 3], sr.end_effector(robot, q))
    np.testing.assert_array_equal(T[2:, :], [[0, 0, 1, 0], [0, 0, 0, 1]])
    assert sr.end_effector_pose(robot, np.tile(q, (3, 1))).shape == (3, 4, 4)
    np.testing.assert_array_equal(sr.configuration_derivative(robot, q, q), q)


def test_plant_of_either_kind():
    """``simulate_plant`` takes both kinds and returns one class; zero torque from rest keeps
    everything still, and the spatial result records the quaternion norm."""
    planar = sr.simulate_plant(sr.paper2015(), None, q0=np.array([0, 0, 0, 0.7, 1.9]), t_final=0.1)
    robot = sr.satellite_7dof()
    spatial = sr.simulate_plant(robot, None, q0=robot.neutral_configuration(), t_final=0.1)
    for r in (planar, spatial):
        assert type(r) is sr.PlantResult and r.success
        assert np.all(r.qd == 0.0) and r.com_drift == 0.0
    assert spatial.quaternion_drift == 0.0
    with pytest.raises(ValueError, match="quaternion_drift: a planar robot"):
        planar.quaternion_drift


def test_none_is_not_zero_rates():
    """``None`` given as joint rates is refused (it used to be read as zeros)."""
    q = np.array([0.0, 0.0, 0.0, 0.7, 1.9])
    with pytest.raises(ValueError, match="qd_m: expected real numbers, got None"):
        sr.reduced_nonlinear_terms(sr.paper2015(), q, None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("value", "what"),
    [([1j, 0, 0, 0, 0], "complex"), ([True] * 5, "booleans"), ([None] * 5, "None")],
)
def test_planar_arrays_must_be_real(value, what):
    """Complex, boolean and None states are refused by name, not cast (no silent garbage)."""
    with pytest.raises(ValueError, match=f"q: expected real numbers, got .*{what}"):
        sr.mass_matrix(sr.paper2015(), value)


def test_planar_arrays_any_real_dtype():
    """Big-endian, float16 and integer states are converted, with the same numbers."""
    robot = sr.paper2015()
    q = np.array([0.0, 0.0, 0.0, 1.0, 2.0])
    H = sr.mass_matrix(robot, q)
    for arr in (q.astype(">f8"), q.astype(np.float16), q.astype(np.int64)):
        np.testing.assert_array_equal(sr.mass_matrix(robot, arr), H)


# ----------------------------------------------------------------- scenario files (issue 19)


def test_load_scenario_returns_a_scenario_and_the_file_spec_has_its_own_name(tmp_path):
    """``sr.load_scenario(path)`` is the Scenario (a user passes it to ``sr.simulate``);
    ``sr.load_scenario_file(path)`` is the validated file (``ScenarioFile``), and resolving
    it gives the same scenario."""
    from spacerobot.config import ScenarioFile, resolve, scenario_file_from_dict

    path = tmp_path / "c1.toml"
    path.write_text('name = "short"\nt_final = 0.1\n[controller]\nk1 = 3.0\n', encoding="utf-8")
    scenario = sr.load_scenario(path)
    assert type(scenario) is sr.Scenario and scenario.controller.k1 == 3.0
    spec = sr.load_scenario_file(path)
    assert type(spec) is ScenarioFile and spec.name == "short"
    assert resolve(spec, source=path) == scenario
    assert sr.simulate(scenario).status == "success"
    from spacerobot.config import scenario_from_dict

    assert (
        scenario_from_dict({"name": "short", "t_final": 0.1, "controller": {"k1": 3.0}}) == scenario
    )
    assert scenario_file_from_dict({"name": "short"}).name == "short"


def test_errors_show_at_most_about_200_characters_of_a_value():
    """A huge value in an error (a tuple passed as a scenario, a 10-kB string as a gain, a
    list of 100,000 numbers as a reference centre) is shown cut to about 200 characters."""
    from spacerobot._errors import shown

    pair = (sr.paper_scenario("C1", t_final=0.1), "x" * 10_000)
    text = shown(pair)
    assert len(text) <= 200 and text.startswith("(Scenario(")
    assert shown(3.5) == "3.5" and shown("k1") == "'k1'"
    assert len(shown(list(range(100_000)))) <= 200
    for make in (
        lambda: sr.CNNL2Controller(k1="k" * 10_000),
        lambda: sr.Circle(centre=tuple(range(100_000)), radius=1.0),
        lambda: sr.Step(joint="j" * 10_000, time=1.0, magnitude=1.0),
        lambda: sr.InitialCondition(kind="m" * 10_000),
        lambda: sr.Scenario(robot=pair, true_robot=pair, controller=sr.CNNL2Controller(),
                            reference=sr.Circle.paper(sr.paper2015())),
    ):  # fmt: skip
        with pytest.raises(ValueError) as info:
            make()
        assert len(str(info.value)) <= 300, str(info.value)[:400]


def test_the_two_arm_preset_runs_the_pose_task_from_its_pose_home():
    """``circle_scenario("satellite_two_arms", task="pose")`` starts from the preset's
    pose_home (its home has a straight right wrist, singular for the pose) and runs; the
    position task keeps its home (its runs are unchanged)."""
    preset = sr.ROBOT_PRESETS["satellite_two_arms"]
    pose = sr.circle_scenario("satellite_two_arms", task="pose", t_final=0.2)
    assert pose.home == preset.pose_home != preset.home
    assert pose.initial_condition.q0[7:] == preset.pose_home
    assert sr.circle_scenario("satellite_two_arms", t_final=0.2).home == preset.home
    assert sr.simulate(pose).status == "success"


def test_a_tuple_passed_to_simulate_is_named_in_a_short_message():
    pair = (sr.paper_scenario("C1", t_final=0.1), "x" * 10_000)
    with pytest.raises(ValueError) as info:
        sr.simulate(pair)  # type: ignore[arg-type]
    assert len(str(info.value)) <= 300
