"""Killing a study and resuming it gives exactly the uninterrupted results.

Each test starts ``python -m spacerobot.cli study FILE --out DIR --workers 2 --no-progress`` in
a new process group (so a signal to the group reaches the worker processes too, as Ctrl-C in a
terminal does), waits until some but not all of the 24 runs are in ``DIR/store.sqlite``, kills
the group with SIGKILL or SIGINT, then runs the same command with ``--resume`` and compares the
results table with an uninterrupted run's: identical apart from ``elapsed_s``, every run once.
Two more tests (issue 10) kill the study process alone, so that its workers must exit by
themselves, and start a second run on the folder of a running one, which must be refused.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

import pandas as pd
import pytest
import tomli_w

from spacerobot.config import InputError
from spacerobot.studies import run_study

N_RUNS = 24
STUDY = {
    "name": "resume",
    "base": "C1",
    "seed": 7,
    "replicates": N_RUNS // 2,
    "overrides": {"t_final": 2.0, "true_robot.uncertainty": "random"},
    "grid": {"controller.k1": [5.0, 10.0]},
}  # 24 runs of about 0.15 s each: 2 s on two workers, after about 2 s of start-up
TIMEOUT = 300.0


@pytest.fixture(scope="module", name="study")
def study_fixture(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    """The study file and its uninterrupted results (run in this process, two workers)."""
    folder = tmp_path_factory.mktemp("resume")
    path = folder / "study.toml"
    path.write_text(tomli_w.dumps(STUDY), encoding="utf-8")
    frame = run_study(path, folder / "uninterrupted", workers=2, progress=False)
    assert len(frame) == N_RUNS and set(frame["status"]) == {"success"}
    return path, frame


def _command(study: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "spacerobot.cli", "study", str(study), "--out", str(out),
            "--workers", "2", "--no-progress", *extra]  # fmt: skip


def _start(study: Path, out: Path, log: Path) -> tuple[subprocess.Popen[bytes], IO[bytes]]:
    """Start the study in a new session (its own process group), output to ``log``."""
    stream = log.open("wb")
    proc = subprocess.Popen(
        _command(study, out), stdout=stream, stderr=subprocess.STDOUT, start_new_session=True
    )
    return proc, stream


def _wait_partial(proc: subprocess.Popen[bytes], db: Path, stored_rows, log: Path) -> int:
    """Poll the store until some runs are in it; fail if the study ends first."""
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline:
        n = len(stored_rows(db))
        if n >= 2:
            return n
        if proc.poll() is not None:
            pytest.fail(
                f"the study ended (rc {proc.returncode}) before it was killed: {log.read_text()}"
            )
        time.sleep(0.02)
    pytest.fail("no runs stored in time")


def _group_gone(pgid: int, timeout: float = 30.0) -> bool:
    """Whether every process of the group has exited (the worker processes included)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def _kill(proc: subprocess.Popen[bytes], sig: signal.Signals) -> int:
    """Signal the whole group and wait; SIGKILL it if it has not exited within 60 s."""
    try:
        os.killpg(proc.pid, sig)
        return proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _resume_and_check(
    study: Path, out: Path, before: list, expected: pd.DataFrame, stored_rows, assert_same_results
) -> None:
    assert 0 < len(before) < N_RUNS, "the kill came too late: make the study longer"
    done = subprocess.run(
        _command(study, out, "--resume"), capture_output=True, text=True, timeout=TIMEOUT
    )
    assert done.returncode == 0, done.stderr
    assert f"resume: {N_RUNS} runs, 0 not successful" in done.stdout
    frame = pd.read_parquet(out / "results.parquet")
    assert frame["run_id"].is_unique
    assert list(frame["run_id"]) == [f"r{i:07d}" for i in range(N_RUNS)]
    assert_same_results(frame, expected)
    after = stored_rows(out / "store.sqlite")
    assert len(after) == N_RUNS
    assert set(before) <= set(after)  # the runs stored before the kill were kept, not run again


@pytest.mark.slow
def test_resume_after_sigkill(study, stored_rows, assert_same_results, tmp_path):
    path, expected = study
    out = tmp_path / "out"
    proc, stream = _start(path, out, tmp_path / "log.txt")
    with stream:
        _wait_partial(proc, out / "store.sqlite", stored_rows, tmp_path / "log.txt")
        assert _kill(proc, signal.SIGKILL) == -signal.SIGKILL
    assert _group_gone(proc.pid), "worker processes survived the kill"
    before = stored_rows(out / "store.sqlite")
    with pytest.raises(InputError, match="--resume"):  # not without --resume
        run_study(path, out, workers=2, progress=False)
    assert stored_rows(out / "store.sqlite") == before
    _resume_and_check(path, out, before, expected, stored_rows, assert_same_results)


@pytest.mark.slow
def test_resume_after_sigint(study, stored_rows, assert_same_results, tmp_path):
    path, expected = study
    out = tmp_path / "out"
    log = tmp_path / "log.txt"
    proc, stream = _start(path, out, log)
    with stream:
        _wait_partial(proc, out / "store.sqlite", stored_rows, log)
        rc = _kill(proc, signal.SIGINT)
    text = log.read_text()
    assert rc in (0, 130), text  # exits by itself, not killed by the signal
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    if rc == 130:
        assert text.strip().splitlines()[-1] == "spacerobot: interrupted"
    assert _group_gone(proc.pid), "worker processes survived the interrupt"
    _resume_and_check(
        path, out, stored_rows(out / "store.sqlite"), expected, stored_rows, assert_same_results
    )


@pytest.mark.slow
def test_workers_die_with_their_killed_parent(
    study, stored_rows, alive_in_group, assert_same_results, tmp_path
):
    """Issue 10: ``kill -9`` of the study process alone (not of its group, as a user's
    ``kill -9 PID`` does): its pool workers exit by themselves, no process of the study is
    alive 5 s later, and ``--resume`` then gives the uninterrupted results."""
    path, expected = study
    out = tmp_path / "out"
    log = tmp_path / "log.txt"
    proc, stream = _start(path, out, log)
    with stream:
        _wait_partial(proc, out / "store.sqlite", stored_rows, log)
        workers = [pid for pid in alive_in_group(proc.pid) if pid != proc.pid]
        assert workers, "the study runs no worker processes to orphan"
        os.kill(proc.pid, signal.SIGKILL)
        assert proc.wait(timeout=60) == -signal.SIGKILL
    deadline = time.monotonic() + 5.0
    while alive_in_group(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = alive_in_group(proc.pid)
    for pid in left:  # leave nothing behind, even when the test fails
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes of the killed study alive 5 s later: {left}"
    _resume_and_check(
        path, out, stored_rows(out / "store.sqlite"), expected, stored_rows, assert_same_results
    )


@pytest.mark.slow
def test_a_second_run_on_the_folder_is_refused_and_the_first_finishes(
    study, stored_rows, assert_same_results, cli, one_line_error, tmp_path
):
    """Issue 10: two runs on one results folder. The second (``--resume``, here from this
    process) is refused naming the first one's pid, and the first finishes untouched: its
    results are the uninterrupted ones, and no lock or temporary file is left."""
    path, expected = study
    out = tmp_path / "out"
    log = tmp_path / "log.txt"
    proc, stream = _start(path, out, log)
    with stream:
        _wait_partial(proc, out / "store.sqlite", stored_rows, log)
        second = cli("study", path, "--out", out, "--workers", "2", "--no-progress", "--resume")
        if proc.poll() is not None:
            pytest.fail("the first run ended before the second started: make the study longer")
        try:
            rc = proc.wait(timeout=TIMEOUT)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    line = one_line_error(second, f"--out: {out} is in use by another spacerobot run "
                                  f"(pid {proc.pid}); wait for it to finish")  # fmt: skip
    assert line.startswith("spacerobot study: ")
    assert rc == 0, log.read_text()
    assert_same_results(pd.read_parquet(out / "results.parquet"), expected)
    assert len(stored_rows(out / "store.sqlite")) == N_RUNS
    left = sorted(p.name for p in out.iterdir() if p.name.startswith("."))
    assert left == [".spacerobot"], f"left behind: {left}"  # only the results folder's marker
