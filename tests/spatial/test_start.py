"""The default start of a spatial run and the default tool of a URDF as shipped.

A URDF's first end-effector is the leaf behind the most joints (not a frame of the spacecraft,
such as a UR arm's ``base``, nor a sensor on the forearm), and where no ``home`` is given and
the tool is singular at the neutral configuration (most arms at zero are stretched out), the
joints start bent (:func:`spacerobot.spatial.closed_form.start_configuration`). Checked against
the compiled kernels: the plain-Python singularity measure equals the fixed-base Jacobian's,
and the compiled J0 of the run is singular where the check says so and regular where it bends.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.spatial import engine
from spacerobot.spatial.closed_form import (
    START_BENDS,
    START_MARGIN,
    position_sigma_min,
    start_configuration,
)
from spacerobot.spatial.dynamics import end_effector_jacobian

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE_ARM = ROOT / "examples" / "urdf" / "arm_on_spacecraft.urdf"
SAT7 = sr.model_path("satellite_7dof")


def _sigma_fixed_base(robot, q, frame=None) -> float:
    """sigma_min of the compiled Jacobian's position rows over the joint columns."""
    J = end_effector_jacobian(robot, q, frame=frame)[:3, 6:]
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def _compiled_j0_sigma(robot, q) -> float:
    s = sr.circle_scenario(robot, initial_condition=sr.InitialCondition(q0=tuple(q)))
    _, J = engine.task_jacobian(s, q)
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def test_the_default_tool_is_the_tip_behind_the_most_joints() -> None:
    robot = sr.load_urdf(EXAMPLE_ARM)
    assert robot.end_effectors == ("tool0", "camera_optical_frame", "base")
    assert sr.load_urdf(EXAMPLE_ARM, tool="base").end_effectors[0] == "base"  # asked for


@pytest.mark.parametrize("seed", range(3))
def test_the_singularity_measure_equals_the_compiled_jacobian(seed: int) -> None:
    robot = sr.load_urdf(SAT7)
    q = robot.neutral_configuration()
    q[7:] = np.random.default_rng(seed).uniform(-1.5, 1.5, robot.n_joints)
    assert position_sigma_min(robot, q) == pytest.approx(_sigma_fixed_base(robot, q), abs=1e-8)


def test_a_singular_neutral_configuration_starts_bent() -> None:
    """The 7-joint URDF without its preset's home: stretched out at zero (sigma_min 0), so the
    compiled J0 is singular there; the first bend clears the margin, and there the run's J0
    is regular."""
    robot = sr.load_urdf(SAT7)
    neutral = robot.neutral_configuration()
    assert _compiled_j0_sigma(robot, neutral) < 1e-3
    q0, note = start_configuration(robot, threshold=1e-3)
    a = START_BENDS[0]
    assert q0[:7] == tuple(neutral[:7])
    assert q0[7:] == tuple(a * (-1) ** i for i in range(robot.n_joints))
    assert position_sigma_min(robot, q0) >= START_MARGIN * 1e-3
    assert _compiled_j0_sigma(robot, np.array(q0)) >= 1e-3
    assert note is not None and note.startswith("start: the tool is singular")
    assert "home = [0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5]" in note


def test_a_regular_neutral_configuration_or_a_home_is_kept() -> None:
    arm = sr.load_urdf(EXAMPLE_ARM)
    q0, note = start_configuration(arm)
    assert q0 == tuple(arm.neutral_configuration()) and note is None
    assert position_sigma_min(arm, q0) >= START_MARGIN * 1e-3
    robot = sr.load_urdf(SAT7)
    home = (0.1,) * robot.n_joints  # given: kept even where singular or not
    assert start_configuration(robot, home)[0][7:] == home
    assert start_configuration(robot, home)[1] is None


def test_fewer_than_three_task_joints_cannot_be_helped() -> None:
    """Two task joints cannot move the tool in three directions: no bend helps, so the start
    stays neutral (the run reports the singularity)."""
    robot = sr.load_urdf(SAT7)
    assert position_sigma_min(robot, robot.neutral_configuration(), task_joints=(0, 1)) == 0.0
    q0, note = start_configuration(robot, task_joints=(0, 1))
    assert q0 == tuple(robot.neutral_configuration()) and note is None


def test_a_task_joint_out_of_range_or_a_short_home_is_refused_naming_the_field() -> None:
    arm = sr.load_urdf(EXAMPLE_ARM)
    with pytest.raises(ValueError, match=r"task_joints: expected distinct joint indices in 0\.\.5"):
        start_configuration(arm, task_joints=(0, 1, 6))
    with pytest.raises(ValueError, match="home: expected 6 joint positions, got 2"):
        start_configuration(arm, (0.1, 0.2))
    with pytest.raises(ValueError, match="task_joints"):
        sr.circle_scenario(arm, task_joints=(0, 1, 9))


@pytest.mark.parametrize("options", [{}, {"mimic": "follow"}, {"mimic": "lock"}])
def test_a_hands_prismatic_fingers_do_not_outrank_its_tool_point(options) -> None:
    """Depth counts revolute joints that are not mimic followers, so the fixed tcp, behind the
    arm's four, comes before the fingers on their prismatic joints, in every mimic mode."""
    robot = sr.load_urdf(Path(__file__).parent / "urdfs" / "arm_with_hand.urdf", **options)
    assert robot.end_effectors == ("tcp", "finger_l", "finger_r")
