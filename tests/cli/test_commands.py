"""The CLI commands: --version, list, schema, check-gains, simulate (results folder, atomic
writes, exact repeat from the written scenario.toml) and runtime faults (exit code 1, a one-line
summary, the data up to the stop saved).

Runs are in-process through :func:`spacerobot.cli.main`; short scenarios keep this fast.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest

import spacerobot
from spacerobot.config import ScenarioFile, load_scenario

RESULT_FILES = [
    ".spacerobot",
    "scenario.toml",
    "summary.json",
    "timeseries.csv",
    "timeseries.parquet",
]
SHORT = "name = 'short'\nt_final = 1.0\n"


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


# ---------------------------------------------------------------------------- small commands


def test_version(cli):
    run = cli("--version")
    assert run.rc == 0
    assert run.out.strip() == f"spacerobot {spacerobot.__version__}"


def test_no_command_prints_help(cli):
    run = cli()
    assert run.rc == 0
    assert "usage: spacerobot" in run.out
    for command in ("simulate", "validate", "check-gains", "list", "schema", "reproduce"):
        assert command in run.out


def test_list_shows_the_registries(cli):
    from spacerobot.control.controllers import CONTROLLERS
    from spacerobot.references import REFERENCES
    from spacerobot.uncertainty import UNCERTAINTY_PRESETS

    run = cli("list")
    assert run.rc == 0 and run.err == ""
    rows = dict(line.split(":", 1) for line in run.out.splitlines())
    rows = {k.strip(): [n.strip() for n in v.split(",") if n.strip()] for k, v in rows.items()}
    assert rows["robots (planar)"] == ["paper2015"]
    assert rows["robots (spatial)"] == ["satellite_7dof", "satellite_two_arms", "urdf = PATH"]
    assert rows["controllers"] == sorted(CONTROLLERS)
    assert set(rows["references (planar)"]) == {n for n, c in REFERENCES.items() if c.dim == 2} - {
        "callable"
    }
    assert rows["references (spatial)"] == ["circle", "point"]
    assert {"paper", "visible", "step", "sinusoid", "noise"} <= set(rows["disturbances"])
    assert rows["uncertainty presets"] == list(UNCERTAINTY_PRESETS)
    assert {"C1", "C6"} <= set(rows["paper cases"])


def test_schema_documents_every_top_level_key(cli):
    run = cli("schema")
    assert run.rc == 0 and run.err == ""
    lines = run.out.splitlines()
    for name, field in ScenarioFile.model_fields.items():
        scalar = [ln for ln in lines if ln.startswith(f"{name} = ")]
        table = [ln for ln in lines if re.match(rf"^\[\[?{name}\]\]?", ln)]
        assert scalar or table, f"schema lacks top-level key {name!r}"
        for ln in scalar + table:
            assert "#" in ln and ln.split("#", 1)[1].strip(), f"no description: {ln!r}"
        if scalar:
            assert field.description and field.description in scalar[0]
    # units are stated where the field has one
    assert re.search(r"^t_final = .*# .*\bs\b", run.out, re.M)
    assert re.search(r"^dt = .*# .*\bs\b", run.out, re.M)
    assert "kg" in run.out and "N m" in run.out and "rad/s" in run.out


def test_schema_has_no_duplicates_and_describes_every_field(cli):
    lines = cli("schema").out.splitlines()
    headers = [ln for ln in lines if ln.startswith("[")]
    assert len(headers) == len(set(headers)), "a section is printed twice"
    fields = [ln for ln in lines if re.match(r"^\s*[\w.]+ = ", ln)]
    assert all(ln.split("#", 1)[1].strip() for ln in fields), [
        ln for ln in fields if not ln.split("#", 1)[1].strip()
    ]


def test_check_gains_table_1_gains(cli):
    run = cli("check-gains", "--k1", "10", "--k2", "5")
    assert run.rc == 0 and run.err == ""
    m = re.search(r"gamma_min: printed ([\d.]+), corrected ([\d.]+)", run.out)
    assert m, run.out
    assert float(m.group(1)) == pytest.approx(0.369, abs=1e-3)
    assert float(m.group(2)) == pytest.approx(0.516, abs=1e-3)
    assert "q2 in [70, 146] deg" in run.out


def test_check_gains_json(cli):
    run = cli("check-gains", "--k1", "10", "--k2", "5", "--json")
    assert run.rc == 0
    data = json.loads(run.out)
    t4 = data["theorem4"]
    assert t4["gamma_min_printed"] == pytest.approx(0.369, abs=1e-3)
    assert t4["gamma_min_corrected"] == pytest.approx(0.516, abs=1e-3)
    assert t4["k1"] == 10.0 and t4["k2"] == 5.0
    assert {"delta_J", "sigma_J", "delta_Minv"} <= set(data["bounds"])
    assert "q2 in [70.0, 146.0] deg" in data["bounds"]["region"]


def test_check_gains_given_gamma(cli):
    run = cli("check-gains", "--k1", "10", "--k2", "50", "--gamma", "0.3", "--json")
    assert run.rc == 0
    t4 = json.loads(run.out)["theorem4"]
    assert t4["gamma"] == 0.3
    assert isinstance(t4["ok_19"], bool) and isinstance(t4["ok_20_corrected"], bool)


def test_bug_check_gains_tiny_gamma(cli):
    run = cli("check-gains", "--gamma", "1e-300")
    assert run.rc in (0, 2)


# ---------------------------------------------------------------------------------- simulate


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """``simulate`` of a 1-s scenario with --plot, run once for the module."""
    import contextlib
    import io

    from spacerobot.cli import main

    folder = tmp_path_factory.mktemp("short")
    path = folder / "short.toml"
    path.write_text(SHORT)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["simulate", str(path), "--out", str(folder / "out"), "--plot"])
    return rc, out.getvalue(), err.getvalue(), folder


def test_simulate_writes_the_results_folder(short_run):
    rc, out, err, folder = short_run
    assert rc == 0, err
    assert err == ""
    assert _names(folder) == ["out", "short.toml"]  # no temporary folder left beside it
    assert _names(folder / "out") == sorted([*RESULT_FILES, "overview.png", "animation.gif"])
    summary = json.loads((folder / "out" / "summary.json").read_text())
    assert summary["status"] == "success" and summary["name"] == "short"
    assert summary["metrics"]["final_time"] == pytest.approx(1.0)
    assert len(out.splitlines()) == 1
    assert out.startswith("short: success: finished at t = 1.000 s") and str(folder / "out") in out
    csv = pd.read_csv(folder / "out" / "timeseries.csv")
    parquet = pd.read_parquet(folder / "out" / "timeseries.parquet")
    assert list(csv.columns) == list(parquet.columns)
    assert len(parquet) == 101  # 1000 steps, every 10th, plus t = 0
    assert parquet["t"].iloc[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(csv.to_numpy(), parquet.to_numpy(), rtol=1e-12, atol=0)
    assert (folder / "out" / "overview.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (folder / "out" / "animation.gif").read_bytes()[:6] == b"GIF89a"


def test_written_scenario_repeats_bit_identically(short_run, cli):
    rc, _, _, folder = short_run
    assert rc == 0
    written = folder / "out" / "scenario.toml"
    scenario = load_scenario(written)
    original = load_scenario(folder / "short.toml")
    assert scenario.t_final == original.t_final and scenario.dt == original.dt
    assert scenario.robot.packed.tolist() == original.robot.packed.tolist()
    assert scenario.true_robot.packed.tolist() == original.true_robot.packed.tolist()
    again = folder.parent / f"{folder.name}-again"
    run = cli("simulate", written, "--out", again)
    assert run.rc == 0, run.err
    first = pd.read_parquet(folder / "out" / "timeseries.parquet")
    second = pd.read_parquet(again / "timeseries.parquet")
    pd.testing.assert_frame_equal(first, second, check_exact=True)
    # the repeat writes the same resolved scenario again (a fixed point)
    assert (again / "scenario.toml").read_text() == written.read_text()


def test_simulate_default_folder_and_name(tmp_path, scenario_file, cli, monkeypatch):
    path = scenario_file("name = 'my run/1'\nt_final = 0.1\n")
    monkeypatch.chdir(tmp_path)
    run = cli("simulate", path)
    assert run.rc == 0, run.err
    assert _names(tmp_path / "results") == ["my_run_1"]
    assert _names(tmp_path / "results" / "my_run_1") == RESULT_FILES


def test_simulate_replaces_its_own_earlier_results(tmp_path, scenario_file, cli):
    """An earlier run's folder (its marker, only the files it lists) is replaced as a whole."""
    path = scenario_file("t_final = 0.1\n")
    out = tmp_path / "out"
    assert cli("simulate", path, "--out", out).rc == 0
    first = (out / ".spacerobot").read_text()
    path.write_text("t_final = 0.1\n[outputs]\nformats = ['csv']\n")
    run = cli("simulate", path, "--out", out)
    assert run.rc == 0, run.err
    assert _names(out) == [".spacerobot", "scenario.toml", "summary.json", "timeseries.csv"]
    assert json.loads((out / ".spacerobot").read_text())["entries"] == [
        "scenario.toml", "summary.json", "timeseries.csv"
    ]  # fmt: skip
    assert (out / ".spacerobot").read_text() != first
    assert _names(tmp_path) == ["out", path.name]


def test_a_rerun_into_the_same_folder_says_what_it_replaced(tmp_path, scenario_file, cli):
    """Issue 19: the first run into --out says nothing on stderr; a rerun says, in one line,
    which earlier results it replaced (command, run and time from the folder's marker); a
    --force over a user's files says how many entries it replaced."""
    path = scenario_file("name = 'c1'\nt_final = 0.1\n")
    out = tmp_path / "out"
    first = cli("simulate", path, "--out", out)
    assert first.rc == 0 and first.err == "", first
    created = json.loads((out / ".spacerobot").read_text())["created"]
    again = cli("simulate", path, "--out", out)
    assert again.rc == 0 and len(again.out.splitlines()) == 1, again
    assert again.err == (
        f"spacerobot simulate: replaced the results of 'spacerobot simulate' ('c1', written "
        f"{created}) in {out}\n"
    )
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("x")
    (mine / "data").mkdir()
    forced = cli("simulate", path, "--out", mine, "--force")
    assert forced.rc == 0, forced
    assert (
        forced.err
        == f"spacerobot simulate: replaced 2 entries spacerobot did not write in {mine}\n"
    )


def test_failed_write_leaves_nothing_behind(tmp_path, scenario_file, cli, monkeypatch):
    """Outputs go to a temporary folder and are moved into place only when complete."""
    import spacerobot.outputs

    real = spacerobot.outputs.write_run

    def broken(folder, *args, **kwargs):
        real(folder, *args, **kwargs)
        (folder / "half-written").write_text("x")
        raise RuntimeError("disk full")

    monkeypatch.setattr(spacerobot.outputs, "write_run", broken)
    path = scenario_file("t_final = 0.05\n")
    with pytest.raises(RuntimeError, match="disk full"):
        cli("simulate", path, "--out", tmp_path / "out")
    assert _names(tmp_path) == [path.name]
    monkeypatch.setattr(spacerobot.outputs, "write_run", real)
    assert cli("simulate", path, "--out", tmp_path / "kept").rc == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "kept").iterdir()}
    monkeypatch.setattr(spacerobot.outputs, "write_run", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        cli("simulate", path, "--out", tmp_path / "kept")
    assert _names(tmp_path) == ["kept", path.name]
    assert {p.name: p.read_bytes() for p in (tmp_path / "kept").iterdir()} == before


# ----------------------------------------------------------------------------- runtime faults

FAULTS = {
    "torque_limit": "t_final = 2.0\n[limits]\ntorque_limit = 10.0\ntorque_limit_mode = 'abort'\n",
    # the paper run's |det J_G0| starts at 0.433 and dips to about 0.26 along the circle
    "singularity": "t_final = 10.0\n[limits]\nsingularity_threshold = 0.3\n",
    "diverged": "t_final = 3.0\n[[disturbance]]\ntype = 'step'\njoint = 1\ntime = 1.0\nmagnitude = 1e4\n",
    "nan": "t_final = 0.5\n[reference]\nradius = 1e-300\n",
}


_BUG_NO_METRICS = (
    "BUG (regression of 88f9249): the summary line crashes (TypeError: unsupported format "
    "string passed to NoneType.__format__, traceback, rc 1) when a run stops before its second "
    "sample: 't_final = 0.5 / [limits] divergence_limit = 1e-308' (or '[reference] radius = "
    "1e-300', status nan) -> metrics['max_abs_tau'] is None and cli._simulate formats it with "
    ":.3g (m.get's default does not apply to a None value); the folder is written, the print fails"
)


@pytest.mark.parametrize(
    "status",
    list(FAULTS),
)
def test_runtime_fault_status(status, tmp_path, scenario_file, cli):
    path = scenario_file(f"name = 'fault'\n{FAULTS[status]}")
    out = tmp_path / "out"
    run = cli("simulate", path, "--out", out)
    assert run.rc == 1, (run.out, run.err)
    assert run.err == ""
    assert len(run.out.splitlines()) == 1 and run.out.endswith("\n")
    assert run.out.startswith(f"fault: {status}: stopped at t = ")
    assert _names(tmp_path) == ["out", path.name]
    assert _names(out) == RESULT_FILES
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == status
    assert summary["message"] in run.out
    t_stop = float(re.search(r"stopped at t = ([\d.]+) s", summary["message"]).group(1))
    frame = pd.read_parquet(out / "timeseries.parquet")
    assert len(frame) >= 1 and frame["t"].iloc[0] == 0.0
    assert np.all(np.diff(frame["t"]) > 0)
    # the data run up to the stop: the last logged row is at most one log interval before it
    assert frame["t"].iloc[-1] <= t_stop + 1e-9
    assert t_stop - frame["t"].iloc[-1] <= 10 * 1e-3 + 1e-9
    assert len(pd.read_csv(out / "timeseries.csv")) == len(frame)


def test_torque_limit_stops_mid_run(tmp_path, scenario_file, cli):
    path = scenario_file(FAULTS["torque_limit"])
    assert cli("simulate", path, "--out", tmp_path / "out").rc == 1
    frame = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    assert 0.0 < frame["t"].iloc[-1] < 2.0
    assert len(frame) > 1


def test_bug_summary_with_no_metrics(tmp_path, scenario_file, cli):
    path = scenario_file("t_final = 0.5\n[limits]\ndivergence_limit = 1e-308\n")
    run = cli("simulate", path, "--out", tmp_path / "out")
    assert run.rc == 1
    assert "diverged" in run.out and len(run.out.splitlines()) == 1


def test_summary_metrics_are_json(tmp_path, scenario_file, cli):
    """Non-finite metrics become null, so summary.json is strict JSON."""
    path = scenario_file(FAULTS["singularity"])
    cli("simulate", path, "--out", tmp_path / "out")
    text = (tmp_path / "out" / "summary.json").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert not any(
        isinstance(v, float) and not math.isfinite(v) for v in json.loads(text)["metrics"].values()
    )


def test_schema_says_dt_is_the_integrator_s_step(cli):
    """Issue 19: a user set dt = 0.01 to emulate a 100 Hz controller. The schema says that dt
    is the integrator's step and that the controller runs continuously (at every stage),
    naming the [sampling] table where the schema has one."""
    run = cli("schema")
    assert run.rc == 0
    (line,) = [ln.lower() for ln in run.out.splitlines() if ln.startswith("dt = ")]
    assert "the integrator's step" in line and "continuously" in line, line
    if "[sampling]" in run.out:
        assert "a sampled controller is set by [sampling]" in line, line
    else:
        assert "continuously, at every integrator stage" in line, line
