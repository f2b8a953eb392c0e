"""``[base_actuation]`` and ``[base_controller]`` in scenario files: parsed into the
:mod:`spacerobot.actuation` classes (:func:`spacerobot.config.base_parts`) and checked: a zero
axis, a negative wheel inertia, thrusters that cannot span the wrench asked of them, a hold
without an actuator each get exit 2, one line naming the field, and nothing written.

A file whose tables pass the checks runs with them: the result has the base series, the base
metrics, and the written scenario keeps the tables.
"""

from __future__ import annotations

import pytest

import spacerobot as sr
from spacerobot.config import base_parts, schema

SPATIAL = 'kind = "spatial"\nt_final = 0.2\n'
PLANAR = "t_final = 0.2\n"
WHEELS = """\
[base_actuation]
type = "reaction_wheels"
axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]
inertia = 0.05
max_torque = [0.2, 0.2, 0.3]
max_speed = 600.0
"""
CUBE = """\
[base_actuation]
type = "thrusters"
positions = [[0.5, 0, 0], [0.5, 0, 0], [-0.5, 0, 0], [-0.5, 0, 0], [0, 0.5, 0], [0, 0.5, 0],
             [0, -0.5, 0], [0, -0.5, 0], [0, 0, 0.5], [0, 0, 0.5], [0, 0, -0.5], [0, 0, -0.5]]
directions = [[0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1],
              [0, 0, -1], [0, 0, 1], [1, 0, 0], [-1, 0, 0], [-1, 0, 0], [1, 0, 0]]
max_force = 10.0
"""
HOLD = '[base_controller]\ntype = "attitude_hold"\nkp = 4.0\nkd = 4.0\n'
POSE = '[base_controller]\ntype = "pose_hold"\n'


def _spec(text: str) -> schema.ScenarioFile:
    import tomllib

    return schema.ScenarioFile.model_validate(tomllib.loads(text))


def test_the_tables_parse_into_the_classes() -> None:
    actuation, controller = base_parts(_spec(SPATIAL + WHEELS + HOLD))
    assert actuation == sr.ReactionWheels(((1, 0, 0), (0, 1, 0), (0, 0, 1)), 0.05,
                                          (0.2, 0.2, 0.3), 600.0)  # fmt: skip
    assert actuation.axes[2] == (0.0, 0.0, 1.0)  # normalised
    assert controller == sr.AttitudeHold(4.0, 4.0)
    actuation, controller = base_parts(_spec(SPATIAL + CUBE + HOLD))
    assert isinstance(actuation, sr.Thrusters) and actuation.count == 12
    assert base_parts(_spec(SPATIAL)) == (sr.FreeFloating(), None)
    wrench = '[base_actuation]\ntype = "wrench"\nmax_force = 20.0\nmax_torque = 2.0\n'
    assert base_parts(_spec(PLANAR + wrench + POSE)) == (sr.BaseWrench(20.0, 2.0), sr.PoseHold())


# fmt: off
BAD = [
    ("zero_axis", SPATIAL + WHEELS.replace("[0.0, 1.0, 0.0]", "[0.0, 0.0, 0.0]"),
     "base_actuation.axes[1]", "is zero"),
    ("negative_inertia", SPATIAL + WHEELS.replace("inertia = 0.05", "inertia = -0.05"),
     "base_actuation.inertia", "must be positive"),
    ("one_negative_inertia", SPATIAL + WHEELS.replace("inertia = 0.05", "inertia = [0.05, -1, 0.05]"),
     "base_actuation.inertia[1]", "must be positive"),
    ("wheel_count", SPATIAL + WHEELS.replace("max_torque = [0.2, 0.2, 0.3]", "max_torque = [0.2]"),
     "base_actuation.max_torque", "or 3, got 1"),
    ("two_wheels_hold", SPATIAL + WHEELS.replace(", [0.0, 0.0, 2.0]]", "]").replace(
        "[0.2, 0.2, 0.3]", "0.2") + HOLD, "base_actuation.axes", "span 2 of the 3"),
    ("planar_three_wheels", PLANAR + WHEELS, "base_actuation.axes", "one wheel about z"),
    ("wheels_pose_hold", SPATIAL + WHEELS + POSE, "base_controller", "wheels cannot"),
    ("hold_without_actuator", SPATIAL + HOLD, "base_controller", "needs an actuator"),
    ("thrusters_cannot_hold", SPATIAL + CUBE.replace("[0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0]",
     "[1, 0, 0], [-1, 0, 0], [-1, 0, 0], [1, 0, 0]") + POSE, "base_actuation.directions",
     "cannot hold what pose_hold asks"),
    ("zero_direction", SPATIAL + CUBE.replace("[[0, 1, 0],", "[[0, 0, 0],"),
     "base_actuation.directions[0]", "is zero"),
    ("planar_3d_thrusters", PLANAR + CUBE, "base_actuation.positions", "2 numbers each"),
    ("unknown_type", SPATIAL + '[base_actuation]\ntype = "jets"\n', "base_actuation.type",
     "free_floating"),
    ("typo", SPATIAL + '[base_actuation]\ntype = "wrench"\nmax_forc = 1.0\nmax_torque = 1.0\n',
     "base_actuation.max_forc", "did you mean 'max_force'"),
    ("negative_gain", SPATIAL + CUBE + HOLD.replace("kp = 4.0", "kp = -4.0"),
     "base_controller.kp", "greater than 0"),
]
# fmt: on


@pytest.mark.parametrize(("text", "field", "hint"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
@pytest.mark.parametrize("command", ["validate", "simulate"])
def test_bad_base_tables_are_one_line_naming_the_field(
    command, text, field, hint, scenario_file, cli, assert_bad_input, tmp_path
) -> None:
    path = scenario_file(text)
    argv = [command, path] + (["--out", tmp_path / "out"] if command == "simulate" else [])
    line = assert_bad_input(cli(*argv), file=path, field=field, folder=tmp_path, keep=[path.name])
    assert hint in line, line


def test_free_floating_written_out_runs_as_today(scenario_file, cli, tmp_path) -> None:
    path = scenario_file(SPATIAL + '[base_actuation]\ntype = "free_floating"\n')
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert run.rc == 0 and ": success: " in run.out, run


def test_a_zero_axis_is_one_line_on_a_real_stderr(
    scenario_file, cli_subprocess, assert_bad_input, tmp_path
) -> None:
    path = scenario_file(SPATIAL + WHEELS.replace("[0.0, 1.0, 0.0]", "[0.0, 0.0, 0.0]"))
    run = cli_subprocess("simulate", path, "--out", tmp_path / "out")
    assert_bad_input(run, file=path, field="base_actuation.axes[1]", folder=tmp_path,
                     keep=[path.name])  # fmt: skip


@pytest.mark.parametrize("tables", [WHEELS + HOLD, CUBE + POSE, CUBE + HOLD],
                         ids=["wheels_attitude", "thrusters_pose", "thrusters_attitude"])  # fmt: skip
def test_valid_tables_run_with_the_base_actuated(tables, scenario_file, cli, tmp_path) -> None:
    """A valid file runs: status success, the base series in the data, the base metrics, and
    the written scenario.toml keeps the tables (it reloads to the same actuation)."""
    import json
    import tomllib

    path = scenario_file(SPATIAL + tables)
    out = tmp_path / "out"
    run = cli("simulate", path, "--out", out)
    assert run.rc == 0 and ": success: " in run.out, run
    metrics = json.loads((out / "summary.json").read_text())["metrics"]
    assert {"time_saturated", "propellant", "max_base_drift"} <= set(metrics)
    written = tomllib.loads((out / "scenario.toml").read_text())
    assert written["base_actuation"]["type"] == tomllib.loads(tables)["base_actuation"]["type"]
    again = base_parts(schema.ScenarioFile.model_validate(written))
    assert again == base_parts(_spec(SPATIAL + tables))


def test_a_none_hold_is_no_hold() -> None:
    """``[base_controller] type = "none"`` (for a study's grid) is the same as no table."""
    assert base_parts(_spec(SPATIAL + WHEELS + '[base_controller]\ntype = "none"\n'))[1] is None
