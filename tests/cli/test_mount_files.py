"""Scenario files that mount arm URDFs on a spacecraft: ``[robot.spacecraft]`` (one arm, the
[robot] table's ``urdf``) and ``[[robot.arms]]`` (several), through the CLI.

Acceptance lines tested here: ``spacerobot simulate examples/ur5_on_spacecraft.toml --out D
--plot`` exits 0 with status success; a mount on a link that is not the arm's root, and every
other bad spacecraft or arm field, gets exit 2, one line naming the field, and nothing
written; planar robots refuse ``[robot.spacecraft]`` (they keep base_mass, base_inertia, b0).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.config import load_scenario, load_scenario_file

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "ur5_on_spacecraft.toml"
UR5 = ROOT / "examples" / "urdf" / "ur5_robot.urdf"
ARM = ROOT / "tests" / "spatial" / "urdfs" / "arm_on_world.urdf"

ONE_ARM = f"""\
kind = "spatial"
name = "ur5"
t_final = 0.3
[robot]
urdf = "{UR5}"
tool = "tool0"
[robot.spacecraft]
mass = 500.0
inertia = [80.0, 80.0, 60.0]
mount_xyz = [0.3, 0.0, 0.6]
"""

TWO_ARMS = f"""\
kind = "spatial"
name = "two"
t_final = 0.3
frame = "r_tool0"
[robot.spacecraft]
mass = 600.0
inertia = [90.0, 80.0, 70.0]
size = [1.4, 1.2, 1.2]
[[robot.arms]]
urdf = "{UR5}"
mount_xyz = [0.4, 0.0, 0.6]
prefix = "l_"
tool = "tool0"
[[robot.arms]]
urdf = "{ARM}"
mount_xyz = [-0.7, 0.0, 0.0]
mount_rpy = [0.0, -1.5707963267948966, 0.0]
prefix = "r_"
"""

PLANAR = """\
[robot.spacecraft]
mass = 500.0
inertia = [80.0, 80.0, 60.0]
"""


def test_the_example_simulates_to_success_with_its_pictures(cli, tmp_path) -> None:
    out = tmp_path / "D"
    run = cli("simulate", EXAMPLE, "--out", out, "--plot")
    assert run.rc == 0, run.err
    assert run.err == "" and ": success: " in run.out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "success" and summary["metrics"]["final_time"] == 10.0
    assert summary["metrics"]["rms_z1_5_10"] < 1e-3
    assert summary["metrics"]["min_sigma_min"] > 0.05
    assert (out / "overview.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "animation.gif").read_bytes()[:6] == b"GIF89a"


def test_validate_says_what_merged_and_where_the_arm_starts(cli) -> None:
    run = cli("validate", EXAMPLE)
    assert run.rc == 0, run.err
    lines = run.out.splitlines()
    assert lines[0].endswith("valid (ur5_on_spacecraft: spatial ur5_on_spacecraft, cnn_l2, "
                             "circle3d, 10 s at dt = 0.001 s)")  # fmt: skip
    assert "ur5_robot.urdf on spacecraft (500 kg): merged 5 link(s)" in lines[1]
    assert lines[2].startswith("start: no home given; the joints start at the most dexterous")


def test_one_arm_file_equals_the_api(scenario_file) -> None:
    """[robot.spacecraft] builds the robot that sr.mount builds, and the same circle."""
    scenario = load_scenario(scenario_file(ONE_ARM))
    craft = sr.Spacecraft(500.0, (80.0, 80.0, 60.0), mount_xyz=(0.3, 0.0, 0.6))
    robot = sr.mount(sr.load_urdf(UR5, tool="tool0"), craft)
    for field in ("masses", "coms", "inertias", "joint_origins", "frame_placements"):
        assert np.array_equal(getattr(scenario.robot, field), getattr(robot, field)), field
    api = sr.circle_scenario(robot, t_final=0.3)
    assert scenario.reference == api.reference
    assert scenario.initial_condition == api.initial_condition


def test_two_arms_validate_simulate_and_write_a_scenario_that_reloads(cli, scenario_file, tmp_path):
    path = scenario_file(TWO_ARMS)
    assert cli("validate", path).rc == 0
    out = tmp_path / "out"
    run = cli("simulate", path, "--out", out)
    assert run.rc == 0 and ": success: " in run.out, run
    a, spec = load_scenario(path), load_scenario_file(path)
    assert a.robot.n_joints == 12 and a.frame == "r_tool0" and spec.robot.arms is not None
    b = load_scenario(out / "scenario.toml")
    assert np.array_equal(a.robot.masses, b.robot.masses)
    assert a.reference == b.reference and a.initial_condition == b.initial_condition


def test_a_relative_urdf_is_written_as_the_file_it_named(cli, tmp_path) -> None:
    """The written scenario names the URDF from the scenario file's folder, not from the
    working directory."""
    folder = tmp_path / "case"
    folder.mkdir()
    (folder / "arm.urdf").write_bytes(UR5.read_bytes())
    path = folder / "s.toml"
    path.write_text(ONE_ARM.replace(str(UR5), "arm.urdf"), encoding="utf-8")
    out = tmp_path / "out"
    assert cli("simulate", path, "--out", out).rc == 0
    spec = load_scenario_file(out / "scenario.toml")
    assert spec.robot.urdf == str((folder / "arm.urdf").resolve())


# fmt: off
BAD = [
    ("mount_not_root", ONE_ARM + 'mount_link = "forearm_link"\n', "robot.spacecraft.mount_link",
     "is not the arm's root"),
    ("mount_unknown", ONE_ARM + 'mount_link = "nowhere"\n', "robot.spacecraft.mount_link",
     "no link named"),
    ("mass_zero", ONE_ARM.replace("mass = 500.0", "mass = 0.0"), "robot.spacecraft.mass", ""),
    ("mass_bool", ONE_ARM.replace("mass = 500.0", "mass = true"), "robot.spacecraft.mass", ""),
    ("inertia_two", ONE_ARM.replace("[80.0, 80.0, 60.0]", "[80.0, 60.0]"),
     "robot.spacecraft.inertia", ""),
    ("inertia_four", ONE_ARM.replace("[80.0, 80.0, 60.0]", "[80.0, 80.0, 60.0, 1.0]"),
     "robot.spacecraft.inertia", "3 principal values or 9"),
    ("inertia_triangle", ONE_ARM.replace("[80.0, 80.0, 60.0]", "[10.0, 10.0, 30.0]"),
     "robot.spacecraft.inertia", "triangle inequality"),
    ("inertia_negative", ONE_ARM.replace("[80.0, 80.0, 60.0]", "[80.0, -80.0, 60.0]"),
     "robot.spacecraft.inertia", "positive"),
    ("size_zero", ONE_ARM + "size = [1.0, 0.0, 1.0]\n", "robot.spacecraft.size", ""),
    ("unknown_key", ONE_ARM + "masss = 3.0\n", "robot.spacecraft.masss", "did you mean 'mass'"),
    ("name_clash", ONE_ARM + 'name = "world"\n', "robot.spacecraft.name", "another name"),
    ("preset", ONE_ARM.replace(f'urdf = "{UR5}"', 'preset = "satellite_7dof"'), "robot.preset",
     "brings its own spacecraft"),
    ("base_link", ONE_ARM.replace('tool = "tool0"', 'base_link = "base_link"'), "robot.base_link",
     "mount_link"),
    ("no_arm", ONE_ARM.replace(f'urdf = "{UR5}"\ntool = "tool0"\n', ""), "robot.spacecraft",
     "robot.urdf"),
    ("arms_without_spacecraft", TWO_ARMS.replace("[robot.spacecraft]\nmass = 600.0\n"
     "inertia = [90.0, 80.0, 70.0]\nsize = [1.4, 1.2, 1.2]\n", ""), "robot.arms",
     "[robot.spacecraft]"),
    ("arms_and_urdf", TWO_ARMS.replace('frame = "r_tool0"\n', f'frame = "r_tool0"\n[robot]\n'
     f'urdf = "{UR5}"\n'), "robot.urdf", "not both"),
    ("arms_prefix_clash", TWO_ARMS.replace('prefix = "r_"', 'prefix = "l_"'), "robot.arms[1].prefix",
     "own prefix"),
    ("arms_mount_on_spacecraft", TWO_ARMS.replace("size = [1.4, 1.2, 1.2]",
     "size = [1.4, 1.2, 1.2]\nmount_xyz = [0.0, 0.0, 0.6]"), "robot.spacecraft.mount_xyz",
     "each arm's mount_xyz"),
    ("arms_tool_at_robot", TWO_ARMS.replace('frame = "r_tool0"\n', 'frame = "r_tool0"\n[robot]\n'
     'tool = "tool0"\n'), "robot.tool", "each arm's table"),
    ("arm_not_root", TWO_ARMS.replace('prefix = "r_"', 'prefix = "r_"\nmount_link = "wrist_1_link"'),
     "robot.arms[1].mount_link", "is not the arm's root"),
    ("arm_missing_urdf", TWO_ARMS.replace(f'urdf = "{ARM}"', 'urdf = "missing.urdf"'),
     "robot.arms[1].urdf", "no URDF file"),
    ("arm_no_mount", TWO_ARMS.replace("mount_xyz = [0.4, 0.0, 0.6]\n", ""),
     "robot.arms[0].mount_xyz", "missing"),
    ("planar", PLANAR, "robot.spacecraft", "base_mass, base_inertia, b0"),
    ("planar_arms", f'[[robot.arms]]\nurdf = "{UR5}"\nmount_xyz = [0, 0, 1]\n', "robot.arms",
     "spatial robots only"),
]
# fmt: on


@pytest.mark.parametrize(("text", "field", "hint"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
@pytest.mark.parametrize("command", ["validate", "simulate"])
def test_bad_spacecraft_input_is_one_line_naming_the_field(
    command, text, field, hint, scenario_file, cli, assert_bad_input, tmp_path
) -> None:
    path = scenario_file(text)
    argv = [command, path] + (["--out", tmp_path / "out"] if command == "simulate" else [])
    line = assert_bad_input(cli(*argv), file=path, field=field, folder=tmp_path, keep=[path.name])
    assert hint in line, line


def test_the_two_arm_file_mounts_each_arm_where_it_says(scenario_file) -> None:
    """Each arm's root link sits at its mount (the right one turned by -pi/2 about y)."""
    scenario = load_scenario(scenario_file(TWO_ARMS))
    robot = scenario.robot
    q = robot.neutral_configuration()
    T = sr.end_effector_pose(robot, q, frame="r_world")
    np.testing.assert_allclose(T[:3, 3], [-0.7, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [-1.0, 0.0, 0.0], atol=1e-15)
    assert sr.end_effector_pose(robot, q, frame="l_world")[:3, 3] == pytest.approx([0.4, 0, 0.6])
    assert robot.spacecraft is not None and robot.spacecraft.size == (1.4, 1.2, 1.2)
    assert math.isclose(robot.masses[0], 600.0 + 4.0 + 4.0)


def test_a_mount_off_the_root_is_one_line_on_a_real_stderr(
    scenario_file, cli_subprocess, assert_bad_input, tmp_path
) -> None:
    path = scenario_file(ONE_ARM + 'mount_link = "forearm_link"\n')
    run = cli_subprocess("simulate", path, "--out", tmp_path / "out")
    assert_bad_input(run, file=path, field="robot.spacecraft.mount_link", folder=tmp_path,
                     keep=[path.name])  # fmt: skip


def test_a_study_base_with_arms_names_its_urdfs_from_its_folder(tmp_path, monkeypatch) -> None:
    """[[robot.arms]] with relative URDF paths in a study's base file: the study finds them
    from the base file's folder wherever it runs."""
    from spacerobot.studies.spec import load_study

    folder = tmp_path / "case"
    folder.mkdir()
    (folder / "ur5.urdf").write_bytes(UR5.read_bytes())
    (folder / "arm.urdf").write_bytes(ARM.read_bytes())
    (folder / "base.toml").write_text(
        TWO_ARMS.replace(str(UR5), "ur5.urdf").replace(str(ARM), "arm.urdf"), encoding="utf-8"
    )
    (folder / "study.toml").write_text('name = "s"\nbase = "base.toml"\nreplicates = 1\n')
    monkeypatch.chdir(tmp_path)
    _, base = load_study(folder / "study.toml")
    urdfs = [arm["urdf"] for arm in base["robot"]["arms"]]
    assert urdfs == [str((folder / "ur5.urdf").resolve()), str((folder / "arm.urdf").resolve())]
    from spacerobot.config import scenario_from_dict

    scenario = scenario_from_dict(base)
    assert scenario.robot.n_joints == 12
