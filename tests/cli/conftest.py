"""Shared helpers of the CLI tests: scenario files, the CLI run in-process or as a subprocess,
and the bad-input contract.

The helpers are fixtures that return functions (as in ``tests/conftest.py``), because test
modules cannot import a ``conftest`` reliably:

- ``scenario_file(text, name="scenario.toml")`` writes a TOML file into ``tmp_path``;
- ``cli(*argv)`` runs :func:`spacerobot.cli.main` in-process and returns a :class:`CliRun`;
- ``cli_subprocess(*argv, cwd=None)`` runs ``python -m spacerobot.cli`` in a child process, so
  stderr is the real one (no pytest warning filters, real interpreter start and exit);
- ``assert_bad_input(run, file=..., field=..., folder=..., keep=...)`` checks the contract of
  bad input: exit code 2, exactly one non-empty line on stderr naming the file and the field,
  no traceback, nothing on stdout, and nothing written into ``folder`` beyond ``keep``.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import pytest

from spacerobot.cli import main

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2


@dataclass(frozen=True)
class CliRun:
    """Exit code and captured output of one CLI call."""

    rc: int
    out: str
    err: str


def run_in_process(argv: Iterable[object], capsys: pytest.CaptureFixture[str]) -> CliRun:
    """``main(argv)`` with stdout and stderr captured; argparse's ``SystemExit`` becomes rc."""
    capsys.readouterr()
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # usage errors, --version, --help
        rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    out, err = capsys.readouterr()
    return CliRun(rc, out, err)


def run_subprocess(
    argv: Iterable[object], cwd: Path | None = None
) -> subprocess.CompletedProcess[str]:
    """``python -m spacerobot.cli ARGV`` in a child process (timeout 120 s)."""
    cmd = [sys.executable, "-m", "spacerobot.cli", *(str(a) for a in argv)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=cwd, check=False)


def check_bad_input(
    run: CliRun | subprocess.CompletedProcess[str],
    *,
    file: Path | None,
    field: str | None,
    folder: Path,
    keep: Iterable[str],
) -> str:
    """Assert the bad-input contract; returns the one stderr line."""
    if isinstance(run, subprocess.CompletedProcess):
        run = CliRun(run.returncode, run.stdout, run.stderr)
    assert run.rc == EXIT_BAD_INPUT, (run.rc, run.out, run.err)
    assert "Traceback" not in run.err
    assert run.out == ""
    lines = run.err.splitlines()
    assert len(lines) == 1 and lines[0].strip(), run.err
    assert run.err.endswith("\n")
    line = lines[0]
    assert line.startswith("spacerobot"), line
    if file is not None:
        assert str(file) in line, line
    if field is not None:
        assert field in line, line
    left = sorted(p.name for p in folder.iterdir())
    assert left == sorted(keep), f"bad input wrote {left}"
    return line


@pytest.fixture(name="scenario_file")
def scenario_file_fixture(tmp_path: Path) -> Callable[..., Path]:
    """``scenario_file(text, name="scenario.toml")``: write a (dedented) TOML file."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write


@pytest.fixture(name="cli")
def cli_fixture(capsys: pytest.CaptureFixture[str]) -> Callable[..., CliRun]:
    """``cli(*argv)``: :func:`run_in_process`."""
    return lambda *argv: run_in_process(argv, capsys)


@pytest.fixture(name="cli_subprocess")
def cli_subprocess_fixture() -> Callable[..., CliRun]:
    """``cli_subprocess(*argv, cwd=None)``: :func:`run_subprocess`, as a :class:`CliRun`."""

    def run(*argv: object, cwd: Path | None = None) -> CliRun:
        proc = run_subprocess(argv, cwd)
        return CliRun(proc.returncode, proc.stdout, proc.stderr)

    return run


@pytest.fixture(name="assert_bad_input")
def assert_bad_input_fixture() -> Callable[..., str]:
    """``assert_bad_input(run, file=, field=, folder=, keep=)``: :func:`check_bad_input`."""
    return check_bad_input
