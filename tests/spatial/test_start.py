"""The default start of a spatial run and the default tool of a URDF as shipped.

A URDF's first end-effector is the leaf behind the most joints (not a frame of the spacecraft,
such as a UR arm's ``base``, nor a sensor on the forearm). Where no ``home`` is given, the
joints start at the most dexterous posture a deterministic search finds
(:func:`spacerobot.spatial.closed_form.start_configuration`), and the default circle lies
between the tool and the arm. Checked here: the plain-Python Jacobian against central
differences of the poses and against the compiled kernels; the search's result against every
candidate and every single grid step (it is the best of them); its constraints (the box, the
grid, the tool's height beyond the mounting plane); and the acceptance, real arms from their
URDFs (a UR5, a six-joint industrial arm, a Panda) mounted on a spacecraft in several poses
tracking the default circle with CNN-L2 from the default start, without reaching a
singularity.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.spatial import closed_form as cf
from spacerobot.spatial import engine
from spacerobot.spatial.closed_form import (
    START_MARGIN,
    position_jacobian,
    position_sigma_min,
    start_configuration,
)
from spacerobot.spatial.dynamics import end_effector_jacobian

ROOT = Path(__file__).resolve().parents[2]
URDFS = Path(__file__).parent / "urdfs"
EXAMPLE_ARM = ROOT / "examples" / "urdf" / "arm_on_spacecraft.urdf"
UR5 = ROOT / "examples" / "urdf" / "ur5_robot.urdf"
SAT7 = sr.model_path("satellite_7dof")
PANDA_FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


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


@pytest.mark.parametrize("seed", range(3))
def test_the_position_jacobian_equals_central_differences(seed: int) -> None:
    """Every column of every end-effector of the two-arm tree (revolute, continuous and
    prismatic joints), and a mimic robot's coordinates, against central differences."""
    rng = np.random.default_rng(seed)
    for robot in (
        sr.satellite_two_arms(),
        sr.load_urdf(URDFS / "gripper_mimic.urdf", mimic="follow"),
    ):
        q = robot.neutral_configuration()
        q[3:7] = rng.normal(size=4) / 2
        q[7:] = rng.uniform(-1.5, 1.5, robot.n_joints)
        for frame in robot.end_effectors:
            J = position_jacobian(robot, q, frame)
            for j in range(robot.n_joints):
                qp, qm = q.copy(), q.copy()
                qp[7 + j] += 1e-6
                qm[7 + j] -= 1e-6
                fd = (
                    cf.frame_pose(robot, qp, frame)[:3, 3] - cf.frame_pose(robot, qm, frame)[:3, 3]
                ) / 2e-6
                np.testing.assert_allclose(J[:, j], fd, rtol=0, atol=1e-8)


def test_a_singular_neutral_configuration_starts_at_the_searched_posture() -> None:
    """The 7-joint URDF without its preset's home: stretched out at zero (the compiled J0 is
    singular there); the start is the searched posture, regular for the compiled J0 too, on
    the grid, in the box, and the note says where it starts."""
    robot = sr.load_urdf(SAT7)
    neutral = robot.neutral_configuration()
    assert _compiled_j0_sigma(robot, neutral) < 1e-3
    q0, note = start_configuration(robot, threshold=1e-3)
    assert q0[:7] == tuple(neutral[:7])
    joints = np.array(q0[7:])
    assert np.abs(joints).max() <= cf.START_SPAN
    np.testing.assert_allclose(joints / cf.START_GRID, np.round(joints / cf.START_GRID), atol=1e-9)
    assert position_sigma_min(robot, q0) >= START_MARGIN * 1e-3
    assert _compiled_j0_sigma(robot, np.array(q0)) >= 1e-3
    shown = ", ".join(f"{v:.4g}" for v in q0[7:])
    assert note is not None and note.startswith("start: no home given; the joints start at the "
                                                f"most dexterous posture found, home = [{shown}]")  # fmt: skip


@pytest.mark.parametrize("name", ["ur5", "sat7", "panda"])
def test_the_search_returns_the_best_candidate_refined_to_a_local_maximum(name) -> None:
    """The start scores at least every candidate (the neutral and the Halton points), no
    single grid step of any coordinate improves it, the tool is at least START_HEIGHT of the
    reach beyond the mounting plane, and the same robot always gets the same start."""
    robot = {"ur5": lambda: sr.mount(UR5, sr.Spacecraft(500.0, (80.0, 80.0, 60.0))),
             "sat7": lambda: sr.load_urdf(SAT7),
             "panda": lambda: sr.load_urdf(URDFS / "panda.urdf", lock_joints=PANDA_FINGERS)}[name]()  # fmt: skip
    posture = cf._Posture(robot, None, None)
    steps, best = cf._dexterous(posture)
    q0, _ = start_configuration(robot)
    assert q0 == tuple(posture.q(steps)) == start_configuration(robot)[0]
    assert best == pytest.approx(position_sigma_min(robot, q0), rel=1e-12)
    d = len(posture.free)
    for point in cf._halton(cf.START_SAMPLES, d):
        assert posture.score([round((2 * h - 1) * posture.limit) for h in point]) <= best
    assert posture.score([0] * d) <= best
    for k in range(d):
        for sign in (1, -1):
            trial = list(steps)
            trial[k] += sign
            assert posture.score(trial) <= best
    tip = cf.frame_pose(robot, q0)[:3, 3]
    p_first = cf._bodies(robot, list(q0))[posture.first][1]
    assert posture.normal is not None and posture.height > 0.1
    assert float(np.dot(tip - np.array(p_first), posture.normal)) >= posture.height


def test_a_home_is_kept_and_a_better_posture_replaces_a_regular_zero() -> None:
    """A given home is the start as it is; without one, even a regular neutral configuration
    (the UR5 stretched out, sigma_min 0.13 only thanks to its wrist offsets) gives way to
    the searched posture."""
    robot = sr.load_urdf(SAT7)
    home = (0.1,) * robot.n_joints  # given: kept even where singular or not
    assert start_configuration(robot, home) == ((*robot.neutral_configuration()[:7], *home), None)
    ur5 = sr.load_urdf(UR5)
    s0 = position_sigma_min(ur5, ur5.neutral_configuration())
    q0, note = start_configuration(ur5)
    assert 0.1 < s0 and position_sigma_min(ur5, q0) > 1.5 * s0 and note is not None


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


# --------------------------------------------------------------------------- the acceptance

ARMS = {
    "ur5": (UR5, {}),
    "industrial6": (URDFS / "arm_on_world.urdf", {}),
    "panda7": (URDFS / "panda.urdf", {"lock_joints": PANDA_FINGERS}),
}
MOUNTS = {  # (spacecraft mass, mount_xyz, mount_rpy): top face, a side face turned, underneath
    "top": (500.0, (0.3, 0.0, 0.6), (0.0, 0.0, 0.0)),
    "side": (500.0, (0.6, 0.2, 0.0), (0.3, math.pi / 2, 2.0)),
    "below_light": (150.0, (0.0, 0.1, -0.6), (math.pi, 0.0, 1.0)),
}


def _mounted(arm: str, mount: str) -> sr.SpatialRobot:
    path, options = ARMS[arm]
    mass, xyz, rpy = MOUNTS[mount]
    craft = sr.Spacecraft(mass, (mass / 6, mass / 6, mass / 8), size=(1.2, 1.2, 1.2),
                          mount_xyz=xyz, mount_rpy=rpy)  # fmt: skip
    return sr.mount(sr.load_urdf(path, **options), craft)


@pytest.mark.slow
@pytest.mark.parametrize("mount", list(MOUNTS))
@pytest.mark.parametrize("arm", list(ARMS))
def test_a_real_arm_mounted_anywhere_tracks_the_default_circle(arm, mount) -> None:
    """CNN-L2, the default circle and the default start, no home: success over 10 s, the
    smallest sigma_min of J0 at least 50 times the singularity threshold, rms |z1| over
    5-10 s below 1 mm."""
    s = sr.circle_scenario(_mounted(arm, mount))
    assert s.home is None and isinstance(s.controller, sr.CNNL2Controller)
    r = sr.simulate(s)
    assert r.status == "success", r.message
    assert r.metrics["min_sigma_min"] > 50 * s.singularity_threshold
    assert r.metrics["rms_z1_5_10"] < 1e-3


@pytest.mark.slow
def test_the_old_default_start_meets_the_singularity() -> None:
    """The check above can fail: the UR5 on the top mount from the former default (the joints
    bent +-0.5 rad, the circle along world x) stops at a singularity within 1.5 s."""
    robot = _mounted("ur5", "top")
    old = (0.5, -0.5, 0.5, -0.5, 0.5, -0.5)
    r = sr.simulate(sr.circle_scenario(robot, home=old))
    assert r.status == "singularity" and r.metrics["final_time"] < 1.5


def test_after_a_searched_start_the_circle_lies_between_the_tool_and_the_arm() -> None:
    """Its centre is nearer the arm's first joint than the tool is; with a home (every preset)
    the phase axis stays the world's, so the presets' runs are unchanged."""
    robot = _mounted("ur5", "top")
    s = sr.circle_scenario(robot)
    x0 = cf.frame_pose(robot, s.initial_condition.q0)[:3, 3]
    first = robot.joint_origins[0][:3, 3]
    centre = np.array(s.reference.centre)
    assert np.linalg.norm(centre - first) < np.linalg.norm(x0 - first) - 0.05
    assert s.reference.axis is not None
    for preset in ("satellite_7dof", "satellite_two_arms"):
        assert sr.circle_scenario(preset).reference.axis is None
    assert sr.circle_scenario(robot, home=s.initial_condition.q0[7:]).reference.axis is None
