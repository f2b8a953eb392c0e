"""A study folder written before results folders had a marker (spacerobot 0.1) can still be
resumed: its store decides (the same study's store carries on, anything else is refused with
one line and the folder left as it was), and the folder is then marked. Finished work is never
lost to the marker check."""

from __future__ import annotations

import pandas as pd

from spacerobot.folders import MARKER, read_marker


def _table(scenario_file):
    return {"name": "legacy", "base": scenario_file.name, "replicates": 2,
            "grid": {"controller.k1": [5.0, 10.0]}}  # fmt: skip


def test_unmarked_study_folder_resumes_and_is_marked(write_study, scenario_file, cli, tmp_path):
    path = write_study(_table(scenario_file))
    out = tmp_path / "out"
    assert cli("study", path, "--out", out, "--no-progress", "--workers", "1").rc == 0
    first = pd.read_parquet(out / "results.parquet")
    (out / MARKER).unlink()  # as a 0.1 study left it
    run = cli("study", path, "--out", out, "--no-progress", "--workers", "1", "--resume")
    assert run.rc == 0, run.err
    marker = read_marker(out)
    assert marker is not None and marker.command == "study"
    again = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(first.drop(columns="elapsed_s"), again.drop(columns="elapsed_s"))


def test_unmarked_folder_with_a_foreign_store_is_refused(
    write_study, scenario_file, cli, one_line_error, snapshot, tmp_path
):
    path = write_study(_table(scenario_file))
    out = tmp_path / "out"
    out.mkdir()
    (out / "store.sqlite").write_text("my own notes, not a database\n")
    (out / "thesis.tex").write_text("\\documentclass{article}\n")
    before = snapshot(out)
    run = cli("study", path, "--out", out, "--no-progress", "--resume")
    one_line_error(run, "store")
    assert snapshot(out) == before
