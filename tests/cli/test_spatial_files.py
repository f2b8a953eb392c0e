"""Spatial scenario files through the CLI: one schema for both kinds (the one-front issue).

Acceptance lines tested here: the issue's ``kind = "spatial"`` file passes ``validate`` and
``simulate FILE --out DIR --plot`` writes ``summary.json`` (status and metrics),
``timeseries.parquet`` and the figures; the same with ``urdf = PATH`` instead of the preset;
``k1 = -3.0`` gives exit 2 and one line naming ``controller.k1``; ``list`` names the spatial
presets and ``schema`` documents both kinds. Fields of the other kind are refused by name.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import spacerobot as sr
from spacerobot.config import load_scenario

ISSUE_FILE = """\
kind = "spatial"
name = "sat7"
t_final = 1.0
[robot]
preset = "satellite_7dof"
[controller]
type = "cnn_l2"
k1 = 10.0
k2 = 5.0
[reference]
type = "circle"
"""


def _urdf_file() -> str:
    """The issue's file with the shipped URDF named by path (and the preset's home pose)."""
    home = ", ".join(str(v) for v in sr.ROBOT_PRESETS["satellite_7dof"].home or ())
    text = ISSUE_FILE.replace("t_final = 1.0", f"t_final = 1.0\nhome = [{home}]")
    return text.replace(
        'preset = "satellite_7dof"', f'urdf = "{sr.model_path("satellite_7dof")}"\ntool = "tool"'
    )


@pytest.mark.parametrize("text", [ISSUE_FILE, _urdf_file()], ids=["preset", "urdf"])
def test_issue_file_validates_and_simulates(text, scenario_file, cli, tmp_path):
    path = scenario_file(text)
    run = cli("validate", path)
    assert run.rc == 0 and "valid (sat7: spatial" in run.out, run.err
    out = tmp_path / "out"
    run = cli("simulate", path, "--out", out, "--plot")
    assert run.rc == 0, run.err
    names = sorted(p.name for p in out.iterdir())
    assert {"summary.json", "timeseries.parquet", "overview.png", "animation.gif"} <= set(names)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "success" and summary["metrics"]["iae_z1"] > 0
    frame = pd.read_parquet(out / "timeseries.parquet")
    assert len(frame) == 101 and {"xd_0", "xd_2", "tau_6", "base_attitude_angle"} <= set(frame)
    assert (out / "overview.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "animation.gif").read_bytes()[:6] == b"GIF89a"


def test_preset_and_urdf_files_run_the_same_robot(scenario_file):
    """The shipped URDF named by path is the preset robot: same scenario, same numbers."""
    a = load_scenario(scenario_file(ISSUE_FILE, "a.toml"))
    b = load_scenario(scenario_file(_urdf_file(), "b.toml"))
    ra, rb = sr.simulate(a), sr.simulate(b)
    assert np.array_equal(ra.data["q"], rb.data["q"])


def test_file_equals_the_api_scenario(scenario_file):
    """The file and ``circle_scenario`` with the same gains run bit-identically."""
    s = load_scenario(scenario_file(ISSUE_FILE))
    api = sr.circle_scenario("satellite_7dof", sr.CNNL2Controller(k1=10.0, k2=5.0), t_final=1.0)
    ra, rb = sr.simulate(s), sr.simulate(api)
    for key in ra.data:
        assert np.array_equal(ra.data[key], rb.data[key]), key


def test_negative_gain_names_the_field(scenario_file, cli, assert_bad_input, tmp_path):
    path = scenario_file(ISSUE_FILE.replace("k1 = 10.0", "k1 = -3.0"))
    out = tmp_path / "out"
    run = cli("simulate", path, "--out", out)
    assert_bad_input(run, file=path, field="controller.k1", folder=tmp_path, keep=[path.name])


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (("[robot]", "[robot]\nbase_mass = 40.0"), "robot.base_mass"),
        (("[robot]", "[robot]\nmount_angle = 0.1"), "robot.mount_angle"),
        (('preset = "satellite_7dof"', 'preset = "paper2015"'), "robot.preset"),
        (('type = "circle"', 'type = "line"\nstart = [0, 0]\nend = [1, 1]\nduration = 1.0'),
         "reference.type"),
        (('type = "circle"', 'type = "circle"\ncentre = [1.0, 2.0]'), "reference.centre"),
        (("k2 = 5.0", 'k2 = 5.0\n[controller.input_map]\nkind = "velocity"'),
         "controller.input_map.kind"),
        (("t_final = 1.0", "t_final = 1.0\n[outputs]\nlog_weights = true"), "outputs.log_weights"),
        (("t_final = 1.0", 't_final = 1.0\nframe = "nowhere"'), "frame"),
        (("t_final = 1.0", "t_final = 1.0\ntask_joints = [0, 1]"), "task_joints"),
        (("t_final = 1.0", "t_final = 1.0\n[initial_condition]\nq0 = [0, 0, 0, 0, 0, 0, 0]"),
         "initial_condition.q0"),
        (("[robot]", "[robot]\nurdf = \"missing.urdf\""), "robot"),
    ],
)  # fmt: skip
def test_bad_spatial_fields(change, field, scenario_file, cli, assert_bad_input, tmp_path):
    path = scenario_file(ISSUE_FILE.replace(*change))
    run = cli("validate", path)
    assert_bad_input(run, file=path, field=field, folder=tmp_path, keep=[path.name])


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('frame = "tool"\n', "frame"),
        ('task = "pose"\n', "task"),
        ("[robot]\nurdf = \"x.urdf\"\n", "robot.urdf"),
        ("[robot]\nlock_joints = { j1 = 0.0 }\n", "robot.lock_joints"),
        ("[true_robot]\nuncertainty = \"none\"\nmasses = [1.0]\n", "true_robot.masses"),
        ("[controller]\nk_null = 1.0\n", "controller.k_null"),
        ("[reference]\ntype = \"point\"\nposition = [1, 0, 0]\n", "reference.type"),
    ],
)  # fmt: skip
def test_spatial_fields_in_a_planar_file(
    text, field, scenario_file, cli, assert_bad_input, tmp_path
):
    path = scenario_file(text)
    run = cli("validate", path)
    assert_bad_input(run, file=path, field=field, folder=tmp_path, keep=[path.name])


def test_unknown_kind(scenario_file, cli, assert_bad_input, tmp_path):
    path = scenario_file('kind = "orbital"\n')
    run = cli("validate", path)
    assert_bad_input(run, file=path, field="kind", folder=tmp_path, keep=[path.name])


def test_list_and_schema_cover_both_kinds(cli):
    run = cli("list")
    assert run.rc == 0
    assert "satellite_7dof" in run.out and "satellite_two_arms" in run.out
    run = cli("schema")
    assert run.rc == 0
    text = run.out
    assert "kind = 'planar'" in text and "'spatial'" in text
    for key in ("urdf", "lock_joints", "mimic", "task_joints", "desired_attitude", "k_null"):
        assert f"{key} = " in text, key


def test_validate_compiles_nothing(tmp_path):
    """``spacerobot validate`` of a spatial file imports neither numba nor the kernels."""
    import subprocess
    import sys

    path = tmp_path / "s.toml"
    path.write_text(ISSUE_FILE)
    code = (
        "import sys; from spacerobot.cli import main; rc = main(['validate', sys.argv[1]]); "
        "print([m for m in ('numba', 'spacerobot.spatial._kernels') if m in sys.modules]); "
        "sys.exit(rc)"
    )
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("[]")


def test_spatial_study_file_runs(tmp_path):
    """A study over a spatial base (the studies engine reads the same schema)."""
    from spacerobot.studies import run_study

    study = tmp_path / "study.toml"
    study.write_text(
        'name = "tiny"\nreplicates = 2\n[base]\nkind = "spatial"\nt_final = 0.2\n'
        '[base.true_robot]\nuncertainty = "random"\n[grid]\n"controller.k1" = [5.0, 10.0]\n'
    )
    frame = run_study(study, tmp_path / "out", workers=1, progress=False)
    assert len(frame) == 4 and set(frame["status"]) == {"success"}
    assert frame["iae_z1"].notna().all()


def test_written_spatial_scenario_is_a_fixed_point(scenario_file, cli, tmp_path):
    """``scenario.toml`` of a spatial run loads and rewrites to itself, and repeats the run."""
    path = scenario_file(ISSUE_FILE)
    first, second = tmp_path / "one", tmp_path / "two"
    assert cli("simulate", path, "--out", first).rc == 0
    assert cli("simulate", first / "scenario.toml", "--out", second).rc == 0
    assert (first / "scenario.toml").read_text() == (second / "scenario.toml").read_text()
    a = pd.read_parquet(first / "timeseries.parquet")
    b = pd.read_parquet(second / "timeseries.parquet")
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_example_spatial_files_exist():
    folder = Path(__file__).resolve().parents[2] / "examples"
    assert (folder / "spatial_sat7.toml").exists()


def test_a_scenario_file_on_the_bare_urdf_runs_from_the_searched_start(tmp_path, cli) -> None:
    """Issue 11's file with ``urdf =`` the 7-joint URDF (no preset home): validate says where
    it starts, simulate finishes (exit 0) from there, and the file's start and circle are the
    API's (:func:`circle_scenario` on the same robot)."""
    from spacerobot.spatial.closed_form import start_configuration

    path = tmp_path / "sat7.toml"
    path.write_text(
        f'kind = "spatial"\nname = "sat7"\nt_final = 0.2\n[robot]\nurdf = "{sr.model_path("satellite_7dof")}"\n'
        '[controller]\ntype = "cnn_l2"\nk1 = 10.0\nk2 = 5.0\n[reference]\ntype = "circle"\n'
    )
    run = cli("validate", path)
    assert run.rc == 0 and "start: no home given; the joints start at the most dexterous" in run.out
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert run.rc == 0 and "success" in run.out, run
    scenario = sr.load_scenario(path)
    api = sr.circle_scenario(scenario.robot)
    assert scenario.initial_condition.q0 == start_configuration(scenario.robot)[0]
    assert scenario.initial_condition.q0 == api.initial_condition.q0
    assert scenario.reference == api.reference and api.reference.axis is not None


def test_a_circle_beside_the_tool_of_a_robot_with_mimic_followers(tmp_path, cli) -> None:
    """``mimic = "follow"``: the file's circle is placed from the tool pose with the followers
    set from their masters (this was an IndexError traceback)."""
    urdf = Path(__file__).parents[1] / "spatial" / "urdfs" / "gripper_mimic.urdf"
    path = tmp_path / "mimic.toml"
    path.write_text(
        f'kind = "spatial"\nt_final = 0.05\n[robot]\nurdf = "{urdf}"\nmimic = "follow"\n'
        '[controller]\ntype = "cnn_l2"\n[reference]\ntype = "circle"\n'
    )
    run = cli("validate", path)
    assert run.rc == 0 and "valid" in run.out, run
    scenario = sr.load_scenario(path)
    api = sr.circle_scenario(scenario.robot)
    assert scenario.reference.centre == api.reference.centre


def test_a_task_joint_out_of_range_is_one_line(tmp_path, cli, assert_bad_input) -> None:
    urdf = Path(__file__).parents[2] / "examples" / "urdf" / "arm_on_spacecraft.urdf"
    path = tmp_path / "tj.toml"
    path.write_text(
        f'kind = "spatial"\ntask_joints = [0, 1, 6]\n[robot]\nurdf = "{urdf}"\n'
        '[controller]\ntype = "cnn_l2"\n[reference]\ntype = "circle"\n'
    )
    assert_bad_input(cli("validate", path), file=path, field="task_joints", folder=tmp_path,
                     keep=[path.name])  # fmt: skip


# ------------------------------------------------------- presets take the loader's options (19)

SAT7 = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7")


def test_a_preset_takes_the_urdf_loader_options(scenario_file, cli) -> None:
    """A preset is a shipped URDF: ``tool`` and ``lock_joints`` apply to it (they said
    "applies to planar robots only"). The robot is the URDF loaded with those options, the
    preset's home and task joints follow the joints by name, and the tool is tracked."""
    text = ISSUE_FILE.replace(
        'preset = "satellite_7dof"',
        'preset = "satellite_7dof"\ntool = "link6"\nlock_joints = { joint7 = 0.3 }',
    )
    path = scenario_file(text)
    run = cli("validate", path)
    assert run.rc == 0 and "valid (sat7: spatial" in run.out, run.err
    assert "locked joint7 = 0.3" in run.out, run.out
    scenario = load_scenario(path)
    robot = sr.load_urdf(sr.model_path("satellite_7dof"), tool="link6", lock_joints={"joint7": 0.3})
    assert scenario.robot.joint_names == SAT7[:6] == robot.joint_names
    assert np.array_equal(scenario.robot.joint_origins, robot.joint_origins)
    assert np.array_equal(scenario.robot.inertias, robot.inertias)
    assert scenario.robot.end_effectors[0] == "link6" and scenario.frame == "link6"
    home = sr.ROBOT_PRESETS["satellite_7dof"].home
    assert scenario.home == home[:6] and scenario.initial_condition.q0[7:] == home[:6]
    assert cli("simulate", path, "--out", path.parent / "out").rc == 0


def test_a_preset_with_a_locked_task_joint_keeps_the_other_task_joints(tmp_path, cli) -> None:
    """satellite_two_arms tracks its right tool with the right arm (joints 7..12); with
    right_joint1 locked, the task joints are the other five, renumbered."""
    path = tmp_path / "two.toml"
    path.write_text(
        'kind = "spatial"\nt_final = 0.1\n[robot]\npreset = "satellite_two_arms"\n'
        "lock_joints = { right_joint1 = 0.0 }\n"
    )
    assert cli("validate", path).rc == 0
    s = load_scenario(path)
    names = [s.robot.joint_names[j] for j in s.task_joints]
    assert names == [f"right_joint{i}" for i in range(2, 7)]
    assert s.frame == "right_tool"


def test_another_tool_of_a_preset_is_served_by_every_joint(tmp_path) -> None:
    """The preset's task joints serve its own tool; for another tool every joint serves."""
    path = tmp_path / "left.toml"
    path.write_text(
        'kind = "spatial"\nt_final = 0.1\n[robot]\npreset = "satellite_two_arms"\n'
        'tool = "left_tool"\n'
    )
    s = load_scenario(path)
    assert s.frame == "left_tool" and s.task_joints is None


@pytest.mark.parametrize(
    ("robot", "field", "hint"),
    [
        ('tool = "nowhere"', "robot.tool", "no link named 'nowhere'"),
        ("lock_joints = { joint9 = 0.0 }", "robot.lock_joints", "no joint named 'joint9'"),
        ('base_link = "nowhere"', "robot.base_link", "no link named 'nowhere'"),
    ],
)
def test_bad_loader_options_of_a_preset_name_the_option(
    robot, field, hint, scenario_file, cli, assert_bad_input, tmp_path
) -> None:
    path = scenario_file(
        ISSUE_FILE.replace('preset = "satellite_7dof"', f'preset = "satellite_7dof"\n{robot}')
    )
    line = assert_bad_input(cli("validate", path), file=path, field=field, folder=tmp_path,
                            keep=[path.name])  # fmt: skip
    assert hint in line and "planar" not in line, line


def test_a_long_urdf_path_is_one_line(tmp_path, cli, assert_bad_input) -> None:
    """A path too long for the file system (an OSError from stat) is "no URDF file"."""
    path = tmp_path / "long.toml"
    path.write_text(f'kind = "spatial"\n[robot]\nurdf = "{"k" * 5000}.urdf"\n')
    line = assert_bad_input(cli("validate", path), file=path, field="robot.urdf", folder=tmp_path,
                            keep=[path.name])  # fmt: skip
    assert "no URDF file" in line and len(line) < 600


def test_an_unknown_frame_is_named_as_the_frame(scenario_file, cli, assert_bad_input, tmp_path):
    path = scenario_file(ISSUE_FILE.replace("t_final = 1.0", 't_final = 1.0\nframe = "nowhere"'))
    line = assert_bad_input(cli("validate", path), file=path, field="frame", folder=tmp_path,
                            keep=[path.name])  # fmt: skip
    assert ": frame: no frame named 'nowhere'" in line, line


# ------------------------------------------------------ every shipped preset runs every task (19)


@pytest.mark.parametrize("task", ["position", "pose"])
@pytest.mark.parametrize("preset", ["satellite_7dof", "satellite_two_arms"])
def test_every_preset_starts_regular_for_every_task(preset, task, tmp_path, cli) -> None:
    """The default start of each shipped preset is regular for each task: the smallest
    singular value of the task Jacobian J0 there (the free-floating J* over the task joints,
    pose rows included) clears the run's threshold 10 times over, and a short run from the
    file succeeds (satellite_two_arms stopped at t = 0 for the pose: its right wrist was
    straight, right_joint5 = 0, aligning the axes of joints 2, 4 and 6)."""
    path = tmp_path / "s.toml"
    path.write_text(
        f'kind = "spatial"\nt_final = 0.2\ntask = "{task}"\n[robot]\npreset = "{preset}"\n'
    )
    s = load_scenario(path)
    J = sr.generalized_jacobian(s.robot, s.initial_condition.q0, frame=s.frame)
    cols = list(s.task_joints) if s.task_joints is not None else list(range(s.robot.n_joints))
    rows = 6 if task == "pose" else 3
    sigma = np.linalg.svd(J[:rows, cols], compute_uv=False).min()
    assert sigma >= 10 * s.singularity_threshold, sigma
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert run.rc == 0 and ": success:" in run.out, run


def test_a_desired_attitude_that_is_no_rotation_is_one_line(
    scenario_file, cli, assert_bad_input, tmp_path
):
    """The issue's ``[2,0,0, 0,1,0, 0,0,1]`` passed validate; now exit 2 naming the field."""
    text = ISSUE_FILE.replace(
        "t_final = 1.0", 't_final = 1.0\ntask = "pose"\ndesired_attitude = [2,0,0, 0,1,0, 0,0,1]'
    )
    path = scenario_file(text)
    for command in ("validate", "simulate"):
        line = assert_bad_input(cli(command, path), file=path, field="desired_attitude",
                                folder=tmp_path, keep=[path.name])  # fmt: skip
        assert "not a rotation" in line


def test_a_urdf_declaring_xml_version_0_0_validates_with_a_note(tmp_path, cli) -> None:
    """minitaur's ``<?xml version="0.0" ?>`` (issue 19): validate accepts the file and the
    loader's report line says the version was read as 1.0."""
    urdf = Path(__file__).parents[1] / "spatial" / "urdfs" / "quadruped_version_0_0.urdf"
    path = tmp_path / "quadruped.toml"
    path.write_text(f'kind = "spatial"\nt_final = 0.1\n[robot]\nurdf = "{urdf}"\n')
    run = cli("validate", path)
    assert run.rc == 0 and "valid (scenario: spatial quadruped_version_0_0" in run.out, run
    assert "read the XML declaration's version '0.0' as 1.0" in run.out


def test_inertia_fix_in_a_scenario_file(tmp_path, cli, assert_bad_input) -> None:
    """A URDF with an inertia that is not positive semi-definite is refused with the option
    named; ``inertia_fix = "nearest_psd"`` in ``[robot]`` loads it and the report says so."""
    text = Path(sr.model_path("satellite_7dof")).read_text()
    start = text.index("<inertia ", text.index('<link name="link3"'))
    end = text.index("/>", start) + 2
    bad = '<inertia ixx="0.1" ixy="0.3" ixz="0" iyy="0.1" iyz="0" izz="0.05"/>'
    (tmp_path / "bad.urdf").write_text(text[:start] + bad + text[end:])
    path = tmp_path / "bad.toml"
    path.write_text('kind = "spatial"\nt_final = 0.1\n[robot]\nurdf = "bad.urdf"\n')
    line = assert_bad_input(cli("validate", path), file=path, field="robot.urdf",
                            folder=tmp_path, keep=["bad.urdf", "bad.toml"])  # fmt: skip
    assert 'inertia_fix="nearest_psd"' in line
    path.write_text(path.read_text() + 'inertia_fix = "nearest_psd"\n')
    run = cli("validate", path)
    assert run.rc == 0, run
    assert "projected the inertia of link 'link3' to the nearest positive semi-definite" in run.out
    planar = tmp_path / "planar.toml"
    planar.write_text('[robot]\ninertia_fix = "nearest_psd"\n')
    assert_bad_input(cli("validate", planar), file=planar, field="robot.inertia_fix",
                     folder=tmp_path, keep=["bad.urdf", "bad.toml", "planar.toml"])  # fmt: skip
