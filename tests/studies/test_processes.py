"""Worker processes: capped in number, and never outliving the run that started them.

Issue 10, defect classes of the studies: ``--workers 1000`` for a handful of runs must not fork
1,000 processes; the engine caps the workers at the runs to do and at ``WORKERS_PER_CORE`` x
the cores, for API users too (7). After ``kill -9`` of a tuning run its pool workers exit by
themselves and ``--resume`` finishes the search with the uninterrupted result (6; the study's
test is in ``test_resume.py``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from spacerobot.studies import engine
from spacerobot.studies.engine import WORKERS_PER_CORE, worker_count
from spacerobot.studies.tune import run_tune

CORES = os.cpu_count() or 1


@pytest.fixture(name="pools")
def pools_fixture(monkeypatch):
    """The process pools the engine starts: ``[(max_workers, processes started)]``."""
    started: list[tuple[int, int]] = []

    class Spy(engine.cf.ProcessPoolExecutor):
        def shutdown(self, *args, **kwargs):
            started.append((self._max_workers, len(self._processes or {})))
            super().shutdown(*args, **kwargs)

    monkeypatch.setattr(engine.cf, "ProcessPoolExecutor", Spy)
    return started


def test_worker_count_is_capped_at_the_runs_and_the_cores():
    assert worker_count(1000, 16) == min(16, WORKERS_PER_CORE * CORES)
    assert worker_count(1000, 10**6) == WORKERS_PER_CORE * CORES
    assert worker_count(None, 3) == min(3, CORES)
    assert worker_count(None, 10**6) == CORES
    assert worker_count(2, 0) == 1


def test_a_thousand_workers_for_three_runs_start_three(write_study, tmp_path, cli, pools):
    path = write_study({"base": "C1", "replicates": 3, "overrides": {"t_final": 0.2}})
    run = cli("study", path, "--out", tmp_path / "out", "--workers", 1000, "--no-progress")
    assert run.rc == 0, run.err
    assert "3 runs, 0 not successful" in run.out
    n = min(3, WORKERS_PER_CORE * CORES)
    assert pools == [(n, n)]


def test_tuning_caps_its_workers_at_the_candidates_of_a_generation(write_study, tmp_path, cli,
                                                                   pools):  # fmt: skip
    table = {"base": "C1", "generations": 1, "population": 2, "overrides": {"t_final": 0.2},
             "parameters": {"controller.k1": {"low": 5.0, "high": 15.0}}}  # fmt: skip
    run = cli("tune", write_study(table), "--out", tmp_path / "out", "--workers", 1000,
              "--no-progress")  # fmt: skip
    assert run.rc == 0, run.err
    n = min(2, WORKERS_PER_CORE * CORES)  # population 2 x 1 field
    assert pools == [(n, n)]


@pytest.mark.parametrize("command", ["study", "tune"])
def test_help_states_the_cap(command, cli):
    run = cli(command, "--help")
    assert run.rc == 0
    assert f"{WORKERS_PER_CORE} x the cores" in " ".join(run.out.split())


# --------------------------------------------------------------------------- kill -9 of tune

TUNE = {
    "name": "orphans",
    "base": "C1",
    "seed": 3,
    "generations": 3,
    "population": 4,
    "overrides": {"t_final": 2.0},
    "parameters": {"controller.k1": {"low": 2.0, "high": 20.0}},
}  # fmt: skip  (16 evaluations of about 0.15 s)


@pytest.mark.slow
def test_tuning_workers_die_with_their_killed_parent(
    write_study, tmp_path, stored_rows, alive_in_group
):
    path = write_study(TUNE)
    expected = run_tune(path, tmp_path / "uninterrupted", workers=1, progress=False)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "spacerobot.cli", "tune", str(path), "--out", str(out),
           "--workers", "2", "--no-progress"]  # fmt: skip
    with (tmp_path / "log.txt").open("wb") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            deadline = time.monotonic() + 300
            while len(stored_rows(out / "store.sqlite")) < 2 and time.monotonic() < deadline:
                assert proc.poll() is None, (tmp_path / "log.txt").read_text()
                time.sleep(0.02)
            assert [pid for pid in alive_in_group(proc.pid) if pid != proc.pid], "no workers"
        finally:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    deadline = time.monotonic() + 5.0
    while alive_in_group(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = alive_in_group(proc.pid)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes of the killed tuning run alive 5 s later: {left}"
    assert len(stored_rows(out / "store.sqlite")) < 16, "the kill came too late"
    done = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    best = json.loads((out / "best.json").read_text())
    assert best == expected
