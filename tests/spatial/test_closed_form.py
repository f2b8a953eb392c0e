"""The readable spatial kinematics (``spacerobot.spatial.closed_form``) against the kernels.

Loading a spatial scenario file places the default circle beside the tool with these poses, so
``spacerobot validate`` compiles nothing; they follow the kernels' order of operations, so every
frame pose agrees bit for bit (and a file's circle equals the API's).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.spatial import closed_form as cf

# followers set from their masters (coordinates fewer than tree joints: it used to IndexError)
MIMIC = Path(__file__).parent / "urdfs" / "gripper_mimic.urdf"


@pytest.mark.parametrize(
    "make",
    [sr.satellite_7dof, sr.satellite_two_arms,
     lambda: sr.random_spatial_robot(np.random.default_rng(3), 6, prismatic=0.5),
     lambda: sr.load_urdf(MIMIC, mimic="follow")],
    ids=["satellite_7dof", "satellite_two_arms", "random_prismatic", "mimic_follow"],
)  # fmt: skip
def test_frame_poses_bit_identical(make):
    robot = make()
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = robot.neutral_configuration()
        q[:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(-2.0, 2.0, robot.n_joints)
        for frame in robot.all_frames:
            assert np.array_equal(
                cf.frame_pose(robot, q, frame), sr.end_effector_pose(robot, q, frame=frame)
            ), frame
