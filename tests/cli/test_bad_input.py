"""Bad input: one clear line naming the file and the field, exit code 2, no traceback, nothing
written (the issue's acceptance list, class by class).

Every class runs in-process through :func:`spacerobot.cli.main` for both ``simulate`` (with
``--out``) and ``validate``; a representative handful also runs as real subprocesses, in
parallel, so the one-line/no-traceback property is checked on a real stderr (no pytest warning
filters). Known bugs are ``xfail(strict=True)`` with their reproducer in the reason.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

_ROBOT = """\
    [robot]
    base_mass = {m0}
    base_inertia = 6.667
    b0 = 0.5
    link_masses = [3.0, 4.0]
    link_inertias = {inertias}
    a = [0.5, 0.5]
    b = [0.5, 0.5]
"""


@dataclass(frozen=True)
class Bad:
    """One bad scenario file: its text, the field the message must name, and hints it must give."""

    id: str
    text: str
    field: str | None
    hints: tuple[str, ...] = ()


# fmt: off
CASES = [
    Bad("malformed_toml", "t_final = = 3\n", None, ("malformed TOML", "line 1")),
    Bad("malformed_toml_unclosed_table", "[controller\nk1 = 3\n", None, ("malformed TOML",)),
    Bad("unknown_key", "[controller]\nk11 = 3\n", "controller.k11", ("did you mean 'k1'",)),
    Bad("unknown_table", "[controler]\nk1 = 3\n", "controler", ("did you mean 'controller'",)),
    Bad("unknown_top_key", "t_finl = 3.0\n", "t_finl", ("did you mean 't_final'",)),
    Bad("unknown_key_in_list",
        "[[disturbance]]\ntype = 'step'\njoint = 0\ntime = 1.0\nmagnitude = 1.0\nmagnitud = 1.0\n",
        "magnitud", ("did you mean 'magnitude'",)),
    Bad("unknown_key_other_controller", "[controller]\ntype = 'pd'\nk1 = 3\n", "controller.k1",
        ("unknown key", "kp")),
    Bad("wrong_type_gain", '[controller]\nk1 = "abc"\n', "controller.k1", ("'abc'",)),
    Bad("wrong_type_q0", '[initial_condition]\nq0 = "x"\n', "initial_condition.q0", ("list",)),
    Bad("wrong_type_table", "controller = 3\n", "controller", ()),
    Bad("wrong_type_date", "t_final = 1979-05-27\n", "t_final", ()),
    Bad("nonfinite_nan_duration", "t_final = nan\n", "t_final", ("finite",)),
    Bad("nonfinite_inf_gain", "[controller]\nk1 = inf\n", "controller.k1", ("finite",)),
    Bad("nonfinite_q0_entry", "[initial_condition]\nq0 = [0, 0, 0, nan, 2.0]\n",
        "initial_condition.q0", ("finite",)),
    Bad("nonpositive_base_mass", textwrap.dedent(_ROBOT).format(m0=-1.0, inertias=[0.25, 0.333]),
        "robot.base_mass", ("greater than 0",)),
    Bad("nonpositive_link_inertia", textwrap.dedent(_ROBOT).format(m0=40.0, inertias=[0.25, 0.0]),
        "robot.link_inertias", ("greater than 0",)),
    Bad("nonpositive_true_mass", "[true_robot]\nuncertainty = 'none'\nbase_mass = -1\n",
        "true_robot.base_mass", ("greater than 0",)),
    Bad("nonpositive_gain_k2", "[controller]\nk2 = 0\n", "controller.k2", ("greater than 0",)),
    Bad("nonpositive_gain_xi1", "[controller]\nxi1 = -1\n", "controller.xi1", ("greater than 0",)),
    Bad("nonpositive_gain_pd", "[controller]\ntype = 'pd'\nkp = 0\n", "controller.kp", ("greater than 0",)),
    Bad("cnn_order_zero", "[controller]\norder = 0\n", "controller.order", ("1",)),
    Bad("step_longer_than_duration", "t_final = 0.5\ndt = 1.0\n", "dt", ("t_final",)),
    Bad("duration_not_multiple_of_step", "t_final = 1.0\ndt = 0.3\n", "dt", ("whole number",)),
    Bad("singular_start", "[initial_condition]\nq0 = [0, 0, 0, 0.3, 0.09367844114566196]\n",
        "initial_condition.q0", ("singularity", "bend the arm")),
    Bad("reference_outside_workspace", "[reference]\ncentre = [5, 5]\n", "reference",
        ("workspace", "move or shrink")),
    Bad("line_outside_workspace",
        "[reference]\ntype = 'line'\nstart = [0.24, 0.97]\nend = [4.0, 0.0]\nduration = 2.0\n",
        "reference", ("workspace",)),
    Bad("unknown_reference_type", "[reference]\ntype = 'spiral'\n", "reference.type",
        ("'spiral'", "circle")),
    Bad("unknown_controller_type", "[controller]\ntype = 'lqr'\n", "controller.type", ("cnn_l2",)),
    Bad("disturbance_joint_out_of_range",
        "[[disturbance]]\ntype = 'step'\njoint = 5\ntime = 1.0\nmagnitude = 1.0\n",
        "disturbance[0].joint", ("2 joints",)),
    Bad("disturbance_without_type", "[[disturbance]]\njoint = 0\n", "disturbance", ("type",)),
    Bad("fault_joint_out_of_range", "[[faults]]\njoint = 5\nstart = 1.0\n", "faults[0].joint", ()),
    Bad("q0_wrong_length", "[initial_condition]\nq0 = [0, 0, 0]\n", "initial_condition.q0", ("5",)),
    Bad("explicit_without_rates", "[initial_condition]\nkind = 'explicit'\n",
        "initial_condition.qd_m0", ()),
    Bad("robot_numbers_incomplete", "[robot]\nbase_mass = 40.0\n", "robot.base_inertia", ("missing",)),
]
# fmt: on
BY_ID = {c.id: c for c in CASES}


def _commands(path: Path, out: Path) -> dict[str, list[str]]:
    return {
        "simulate": ["simulate", str(path), "--out", str(out)],
        "validate": ["validate", str(path)],
    }


@pytest.mark.parametrize("command", ["simulate", "validate"])
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input_in_process(case, command, tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file(case.text)
    run = cli(*_commands(path, tmp_path / "out")[command])
    line = assert_bad_input(run, file=path, field=case.field, folder=tmp_path, keep=[path.name])
    assert line.startswith(f"spacerobot {command}: {path}: ")
    for hint in case.hints:
        assert hint in line, line


@pytest.mark.parametrize("command", ["simulate", "validate"])
def test_missing_file(command, tmp_path, cli, assert_bad_input):
    path = tmp_path / "nowhere.toml"
    run = cli(*_commands(path, tmp_path / "out")[command])
    line = assert_bad_input(run, file=path, field=None, folder=tmp_path, keep=[])
    assert "no such file" in line


def test_not_a_text_file(tmp_path, cli, assert_bad_input):
    path = tmp_path / "binary.toml"
    path.write_bytes(b'name = "\xff\xfe"\n')
    line = assert_bad_input(
        cli("validate", path), file=path, field=None, folder=tmp_path, keep=[path.name]
    )
    assert "UTF-8" in line


def test_folder_given_as_scenario(tmp_path, cli, assert_bad_input):
    (tmp_path / "dir.toml").mkdir()
    run = cli("simulate", tmp_path / "dir.toml", "--out", tmp_path / "out")
    assert_bad_input(
        run, file=tmp_path / "dir.toml", field=None, folder=tmp_path, keep=["dir.toml"]
    )


def test_out_is_a_file(tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file("t_final = 0.01\n")
    (tmp_path / "taken").write_text("x")
    run = cli("simulate", path, "--out", tmp_path / "taken")
    line = assert_bad_input(
        run, file=None, field="--out", folder=tmp_path, keep=[path.name, "taken"]
    )
    assert (tmp_path / "taken").read_text() == "x"
    assert "choose another path" in line


def test_bad_input_leaves_an_existing_results_folder_untouched(tmp_path, scenario_file, cli):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old")
    path = scenario_file(BY_ID["unknown_key"].text)
    run = cli("simulate", path, "--out", out)
    assert run.rc == 2
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", path.name]


def test_bad_input_without_out_writes_no_results_folder(tmp_path, scenario_file, cli, monkeypatch):
    path = scenario_file(BY_ID["singular_start"].text)
    monkeypatch.chdir(tmp_path)
    assert cli("simulate", path).rc == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["bogus"], "invalid choice"),
        (["simulate"], "required: scenario"),
        (["validate"], "required: scenario"),
        (["simulate", "a.toml", "--bogus"], "unrecognized arguments"),
        (["check-gains", "--k1", "abc"], "--k1"),
        (["check-gains", "--k1", "nan"], "--k1"),
        (["check-gains", "--k2", "-1"], "--k2"),
        (["check-gains", "--eta1", "-0.5"], "--eta1"),
        (["check-gains", "--gamma", "0"], "--gamma"),
        (["check-gains", "--q2-range", "146", "70"], "--q2-range"),
        (["check-gains", "--q2-range", "70"], "--q2-range"),
    ],
    ids=lambda v: "_".join(v) if isinstance(v, list) else None,
)
def test_usage_errors(argv, expected, tmp_path, cli, assert_bad_input):
    line = assert_bad_input(cli(*argv), file=None, field=expected, folder=tmp_path, keep=[])
    assert line.startswith("spacerobot")


# ----------------------------------------------------------------- real subprocesses, in parallel

SUBPROCESS_CASES = [  # (case, command): one real child each, both commands represented
    ("malformed_toml", "simulate"),
    ("unknown_key", "validate"),
    ("wrong_type_gain", "simulate"),
    ("singular_start", "validate"),
    ("reference_outside_workspace", "simulate"),
]  # fmt: skip
USAGE = {"usage_unknown_command": ["bogus"]}


@pytest.fixture(scope="module")
def subprocess_runs(tmp_path_factory):
    """Every representative case for both commands, plus usage errors, as parallel children.

    Returns ``{(case, command): (CompletedProcess, folder, scenario path or None)}``.
    """
    jobs = {}
    for name, command in SUBPROCESS_CASES:
        folder = tmp_path_factory.mktemp(f"{name}-{command}")
        path = folder / "scenario.toml"
        path.write_text(BY_ID[name].text, encoding="utf-8")
        jobs[name, command] = (_commands(path, folder / "out")[command], folder, path)
    jobs["missing_file", "simulate"] = (
        ["simulate", "nowhere.toml", "--out", "out"], tmp_path_factory.mktemp("missing"), None,
    )  # fmt: skip
    for name, argv in USAGE.items():
        jobs[name, "usage"] = (argv, tmp_path_factory.mktemp(name), None)
    procs = {
        key: subprocess.Popen(
            [sys.executable, "-m", "spacerobot.cli", *argv],
            cwd=folder,
            text=True,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for key, (argv, folder, _) in jobs.items()
    }
    runs = {}
    for key, proc in procs.items():
        out, err = proc.communicate(timeout=180)
        runs[key] = (
            subprocess.CompletedProcess(proc.args, proc.returncode, out, err),
            *jobs[key][1:],
        )
    return runs


def _subprocess_keys():
    return [*SUBPROCESS_CASES, ("missing_file", "simulate"), *((n, "usage") for n in USAGE)]


@pytest.mark.parametrize("key", _subprocess_keys(), ids=lambda k: f"{k[0]}-{k[1]}")
def test_bad_input_subprocess(key, subprocess_runs, assert_bad_input):
    proc, folder, path = subprocess_runs[key]
    name, command = key
    case = BY_ID.get(name)
    keep = [path.name] if path is not None else []
    field = case.field if case is not None else None
    line = assert_bad_input(proc, file=path, field=field, folder=folder, keep=keep)
    if command in ("simulate", "validate"):
        assert line.startswith(f"spacerobot {command}: ")
    for hint in case.hints if case is not None else ():
        assert hint in line, line


# ------------------------------------------------------------------------------- known bugs


def test_bug_misspelt_required_key(tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file("[[disturbance]]\ntype = 'step'\njoint = 0\ntime = 1.0\nmagnitud = 1.0\n")
    line = assert_bad_input(
        cli("validate", path), file=path, field="magnitud", folder=tmp_path, keep=[path.name]
    )
    assert "did you mean 'magnitude'" in line


@pytest.mark.parametrize("command", ["simulate", "validate"])
def test_bug_huge_reference_rate(command, tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file("[reference]\nomega = 1e300\n")
    run = cli(*_commands(path, tmp_path / "out")[command])
    assert_bad_input(run, file=path, field="reference.omega", folder=tmp_path, keep=[path.name])


def test_bug_newline_in_key_gives_two_lines(tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file('[controller]\n"k\\n1" = 3\n')
    assert_bad_input(
        cli("validate", path), file=path, field="controller", folder=tmp_path, keep=[path.name]
    )


def test_bug_overflow_warnings_on_stderr(tmp_path, scenario_file, cli_subprocess, assert_bad_input):
    path = scenario_file("[reference]\ncentre = [1e300, 1e300]\n")
    run = cli_subprocess("validate", path)
    assert_bad_input(run, file=path, field="reference", folder=tmp_path, keep=[path.name])


def test_bug_out_below_a_file(tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file("t_final = 0.01\n")
    (tmp_path / "taken").write_text("x")
    run = cli("simulate", path, "--out", tmp_path / "taken" / "sub")
    assert_bad_input(run, file=None, field="--out", folder=tmp_path, keep=[path.name, "taken"])


@pytest.mark.parametrize(
    "text", ["t_final = 1e7\n", "t_final = 1.0\ndt = 1e-300\n"], ids=["long", "tiny_dt"]
)
def test_bug_unbounded_step_count(text, tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file(text)
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert_bad_input(run, file=path, field=None, folder=tmp_path, keep=[path.name])


def test_bug_huge_log_every(tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file("t_final = 0.1\nlog_every = 100000000000000000000\n")
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert_bad_input(run, file=path, field="log_every", folder=tmp_path, keep=[path.name])


def test_bug_boolean_accepted_as_number(tmp_path, scenario_file, cli, assert_bad_input):
    path = scenario_file("[controller]\nk1 = true\n")
    assert_bad_input(
        cli("validate", path), file=path, field="controller.k1", folder=tmp_path, keep=[path.name]
    )


@pytest.mark.parametrize(
    "b0, a, field",
    [(1e308, [0.5, 0.5], "robot.b0"), (0.5, [0.0, 0.0], "robot.a")],
    ids=["b0_huge", "zero_link"],
)
def test_bug_robot_errors_unqualified(b0, a, field, tmp_path, scenario_file, cli, assert_bad_input):
    text = textwrap.dedent(_ROBOT).format(m0=40.0, inertias=[0.25, 0.333])
    text = text.replace("b0 = 0.5", f"b0 = {b0!r}").replace("a = [0.5, 0.5]", f"a = {a}")
    if a == [0.0, 0.0]:
        text = text.replace("b = [0.5, 0.5]", "b = [0.0, 0.0]")
    path = scenario_file(text)
    assert_bad_input(
        cli("validate", path), file=path, field=field, folder=tmp_path, keep=[path.name]
    )
