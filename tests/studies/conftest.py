"""Helpers of the study tests: study files in ``tmp_path``, results tables, the SQLite store.

Every helper is a fixture returning a function (``write_study(table)``, ``assert_same_results(a,
b)``, ``stored_rows(db)``, ``cli(*argv)``, ``one_line_error(run, *needles)``,
``snapshot(folder)``, ``alive_in_group(pgid)``), because test modules in sub-folders cannot
import ``conftest`` reliably. The studies are small (runs of 1-3 s of simulated time, a handful
of runs), so the whole folder runs in well under a minute on two cores.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import tomli_w

from spacerobot.cli import main

#: A scenario file for ``base = "scenario.toml"``: the paper's C1 (Table 1 robot, circle,
#: cnn_l2 with k1 = 10, k2 = 5), 1 s long, with a noise term next to the paper's tau_d.
SCENARIO: dict[str, Any] = {
    "name": "C1-short",
    "t_final": 1.0,
    "true_robot": {"uncertainty": "random", "delta": 0.3},
    "controller": {"type": "cnn_l2", "k1": 10.0, "k2": 5.0},
    "disturbance": [{"type": "paper"}, {"type": "noise", "std": 0.05, "sample_time": 0.05}],
}


@pytest.fixture(name="write_study")
def write_study_fixture(tmp_path: Path) -> Callable[..., Path]:
    """``write_study(table, name="study.toml")``: write a study table as TOML into tmp_path."""

    def write(table: dict[str, Any], name: str = "study.toml") -> Path:
        path = tmp_path / name
        path.write_text(tomli_w.dumps(table), encoding="utf-8")
        return path

    return write


@pytest.fixture(name="scenario_file")
def scenario_file_fixture(tmp_path: Path) -> Path:
    """``tmp_path / "scenario.toml"`` holding :data:`SCENARIO`."""
    path = tmp_path / "scenario.toml"
    path.write_text(tomli_w.dumps(SCENARIO), encoding="utf-8")
    return path


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    """The results table without its only machine-dependent column, ``elapsed_s``."""
    assert "elapsed_s" in frame.columns
    return frame.drop(columns="elapsed_s").reset_index(drop=True)


def assert_same_results(actual: pd.DataFrame, expected: pd.DataFrame) -> None:
    """Equal results tables apart from ``elapsed_s``: same columns, rows, values and dtypes."""
    assert len(expected) > 0
    assert actual["run_id"].is_unique
    pd.testing.assert_frame_equal(comparable(actual), comparable(expected), check_exact=True)


@pytest.fixture(name="assert_same_results")
def assert_same_results_fixture() -> Callable[[pd.DataFrame, pd.DataFrame], None]:
    """``assert_same_results(actual, expected)``: see :func:`assert_same_results`."""
    return assert_same_results


def stored_rows(db: Path) -> list[tuple[str, str, str, float]]:
    """``(run_id, status, message, finished_at)`` of every run in a store, read-only.

    Empty while the store or its ``runs`` table does not exist yet (a study starting up).
    """
    if not db.exists():
        return []
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=10.0)
    except sqlite3.OperationalError:
        return []
    try:
        query = "SELECT run_id, status, message, finished_at FROM runs ORDER BY idx"
        return [tuple(r) for r in con.execute(query)]
    except sqlite3.OperationalError:  # the schema is not written yet
        return []
    finally:
        con.close()


@pytest.fixture(name="stored_rows")
def stored_rows_fixture() -> Callable[[Path], list[tuple[str, str, str, float]]]:
    """``stored_rows(db)``: see :func:`stored_rows`."""
    return stored_rows


@dataclass(frozen=True)
class CliRun:
    """Exit code and captured output of one in-process CLI call."""

    rc: int
    out: str
    err: str


@pytest.fixture(name="cli")
def cli_fixture(capsys: pytest.CaptureFixture[str]) -> Callable[..., CliRun]:
    """``cli(*argv)``: :func:`spacerobot.cli.main` in-process, output captured."""

    def run(*argv: object) -> CliRun:
        capsys.readouterr()
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:  # usage errors, --help
            rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        out, err = capsys.readouterr()
        return CliRun(rc, out, err)

    return run


def one_line_error(run: CliRun, *needles: str) -> str:
    """The bad-input contract (as ``tests/cli``'s ``assert_bad_input``): exit code 2, nothing
    on stdout, exactly one line on stderr that starts with ``spacerobot``, no traceback, and
    every needle in that line. Returns the line."""
    assert run.rc == 2, (run.rc, run.out, run.err)
    assert run.out == ""
    assert "Traceback" not in run.err
    lines = run.err.splitlines()
    assert len(lines) == 1 and run.err.endswith("\n"), run.err
    assert lines[0].startswith("spacerobot "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


@pytest.fixture(name="one_line_error")
def one_line_error_fixture() -> Callable[..., str]:
    """``one_line_error(run, *needles)``: see :func:`one_line_error`."""
    return one_line_error


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` (relative path -> contents); empty if it does not exist."""
    if not folder.exists():
        return {}
    return {
        str(p.relative_to(folder)): (b"<folder>" if p.is_dir() else p.read_bytes())
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(name="snapshot")
def snapshot_fixture() -> Callable[[Path], dict[str, bytes]]:
    """``snapshot(folder)``: see :func:`snapshot`."""
    return snapshot


def alive_in_group(pgid: int) -> list[int]:
    """Process ids of the group ``pgid`` that are alive (zombies, which are dead but not yet
    reaped by init, do not count). Linux reads ``/proc``; elsewhere ``killpg(pgid, 0)``."""
    proc = Path("/proc")
    if not (proc / "self" / "stat").exists():
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return []
        return [pgid]
    alive = []
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # exited meanwhile
            continue
        if int(fields[2]) == pgid and fields[0] not in ("Z", "X"):
            alive.append(int(entry.name))
    return alive


@pytest.fixture(name="alive_in_group")
def alive_in_group_fixture() -> Callable[[int], list[int]]:
    """``alive_in_group(pgid)``: see :func:`alive_in_group`."""
    return alive_in_group
