"""Smoke test of ``examples/``: every scenario file validates and runs through the CLI to
status success; the study and tuning files load. The examples cover the paper's cases C1-C6 and
every reference type.

For time, the scenario examples run shortened to ``SHORT_T`` seconds (a copy with ``t_final``
overridden), except ``paper_C1``, which runs at full length and writes its figure (Agg backend).
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
import tomli_w

from spacerobot.cli import main
from spacerobot.config import load_scenario, load_scenario_file

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ALL = sorted(EXAMPLES.glob("*.toml"))


def _is_scenario(path: Path) -> bool:
    """Study and tuning files name a ``base`` scenario; scenario files never do."""
    return "base" not in tomllib.loads(path.read_text(encoding="utf-8"))


SHORT_T = 2.0
FULL_LENGTH = "paper_C1"
SCENARIOS = [p for p in ALL if _is_scenario(p)]
OTHERS = [p for p in ALL if not _is_scenario(p)]


def test_examples_cover_the_paper_cases_and_every_reference_type():
    from spacerobot.references import REFERENCES

    names = {p.stem for p in SCENARIOS}
    assert {f"paper_C{i}" for i in range(1, 7)} <= names
    specs = [load_scenario_file(p) for p in SCENARIOS]
    planar = {s.reference.type for s in specs if s.kind == "planar"}
    spatial = {s.reference.type for s in specs if s.kind == "spatial"}
    assert planar == {n for n, c in REFERENCES.items() if c.dim == 2} - {"callable"}
    assert spatial == {"circle", "point"}  # the file names of Circle3D and Point3D
    assert len(ALL) == len(SCENARIOS) + len(OTHERS) and SCENARIOS


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_example_validates_and_runs(path, tmp_path, capsys):
    assert main(["validate", str(path)]) == 0
    assert "valid" in capsys.readouterr().out
    out = tmp_path / "out"
    run = path
    if path.stem != FULL_LENGTH:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
        robot = raw.get("robot", {})
        if "urdf" in robot:  # the copy lives elsewhere: name the URDF by its absolute path
            robot["urdf"] = str((path.parent / robot["urdf"]).resolve())
        controller = raw.get("controller", {})
        if "file" in controller:  # and the controller's file too
            controller["file"] = str((path.parent / controller["file"]).resolve())
        run = tmp_path / path.name
        run.write_text(tomli_w.dumps({**raw, "t_final": SHORT_T}), encoding="utf-8")
    argv = ["simulate", str(run), "--out", str(out)]
    if path.stem == FULL_LENGTH:
        argv.append("--plot")
    rc = main(argv)
    printed = capsys.readouterr()
    assert rc == 0, printed
    assert printed.err == ""
    assert len(printed.out.splitlines()) == 1 and ": success: " in printed.out
    summary = json.loads((out / "summary.json").read_text())
    scenario = load_scenario(run)
    assert summary["status"] == "success"
    assert summary["metrics"]["final_time"] == pytest.approx(scenario.t_final)
    assert (out / "scenario.toml").is_file()
    if path.stem == FULL_LENGTH:
        assert scenario.t_final == 20.0
        assert (out / "overview.png").stat().st_size > 0
        # spec 5.4: C1 tracks the circle to millimetres after the transient
        assert summary["metrics"]["rms_z1_5_10"] < 0.01


@pytest.mark.parametrize("path", OTHERS, ids=lambda p: p.stem)
def test_study_and_tuning_examples_load(path, capsys):
    """Study/tuning files load; running them belongs to ``tests/studies``. ``simulate`` rejects
    them as bad input naming the file and the 'base' key."""
    if "replicates" in tomllib.loads(path.read_text()) or path.stem.startswith("study"):
        from spacerobot.studies.spec import load_study

        spec, base = load_study(path)
    else:
        from spacerobot.studies.tune import load_tune

        spec, base = load_tune(path)
    assert spec.name == path.stem and isinstance(base, dict)
    assert main(["simulate", str(path), "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and str(path) in err and "base" in err
    assert not Path("unused").exists()


def test_readme_quickstart_runs(tmp_path, monkeypatch):
    """The README's Python quickstart runs as written (it is the users' first contact)."""
    import re

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert blocks, "the README has no Python quickstart"
    import shutil

    shutil.copytree(EXAMPLES, tmp_path / "examples")  # it runs in a clone, beside examples/
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
