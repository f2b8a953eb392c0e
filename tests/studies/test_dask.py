"""A study on a Dask cluster gives the local run's results.

The test starts ``dask scheduler`` and two ``dask worker`` processes (one process, one thread
each) on a free loopback port, waits until the scheduler sees both workers, runs a small study
through ``run_study(..., scheduler="tcp://127.0.0.1:PORT")`` and compares the results table
with a local single-process run: identical apart from ``elapsed_s``. Everything listens on
127.0.0.1 only, and the processes are torn down in a ``finally`` (terminate, wait, kill).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import tomli_w

from spacerobot.studies import run_study

distributed = pytest.importorskip("distributed")

STUDY = {
    "name": "dask",
    "base": "C1",
    "seed": 3,
    "replicates": 6,
    "overrides": {"t_final": 1.0, "true_robot.uncertainty": "random"},
    "grid": {"controller.k1": [5.0, 10.0]},
}  # 12 runs


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _dask(command: str) -> list[str]:
    """``dask scheduler`` / ``dask worker``: the console script beside this Python, or the module."""
    exe = Path(sys.executable).with_name("dask")
    if exe.exists():
        return [str(exe), command]
    return [sys.executable, "-m", f"distributed.cli.dask_{command}"]


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for proc in procs:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
    for proc in procs:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=20)


@pytest.fixture(name="cluster")
def cluster_fixture(tmp_path: Path) -> Iterator[str]:
    """A scheduler and two single-threaded workers on loopback; yields the scheduler address."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen[bytes]] = []
    scheduler = [*_dask("scheduler"), "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"]
    worker = [*_dask("worker"), address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
              "--host", "127.0.0.1", "--death-timeout", "60"]  # fmt: skip
    with (tmp_path / "cluster.log").open("wb") as log:
        try:
            for i, argv in enumerate([scheduler, worker, worker]):
                where = ["--local-directory", str(tmp_path / f"worker{i}")] if i else []
                procs.append(subprocess.Popen([*argv, *where], stdout=log, stderr=subprocess.STDOUT,
                                              cwd=tmp_path, start_new_session=True))  # fmt: skip
            with distributed.Client(address, timeout=60) as client:
                client.wait_for_workers(2, timeout=60)
                assert len(client.scheduler_info()["workers"]) == 2
            yield address
        finally:
            _stop(procs)


def test_study_on_a_dask_cluster_equals_the_local_run(cluster, assert_same_results, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(tomli_w.dumps(STUDY), encoding="utf-8")
    local = run_study(study, tmp_path / "local", workers=1, progress=False)
    remote = run_study(study, tmp_path / "dask", scheduler=cluster, progress=False)
    assert len(local) == 12 and set(local["status"]) == {"success"}
    assert_same_results(remote, local)
    with distributed.Client(cluster, timeout=60) as client:  # the runs did execute on the workers
        executed = client.run(lambda dask_worker: dask_worker.state.executed_count)
    assert len(executed) == 2 and all(n > 0 for n in executed.values())


@pytest.fixture(name="quick_timeout")
def quick_timeout_fixture(monkeypatch: pytest.MonkeyPatch) -> None:
    """The engine's Client gives up after 1 s instead of its 10 s, to keep the tests short."""
    real = distributed.Client
    monkeypatch.setattr(
        distributed, "Client", lambda address, timeout=10, **kw: real(address, timeout=1, **kw)
    )


def test_an_unreachable_scheduler_is_bad_input(quick_timeout, tmp_path):
    """No scheduler on the port: one line naming --scheduler."""
    from spacerobot.config import InputError

    study = tmp_path / "study.toml"
    study.write_text(tomli_w.dumps({**STUDY, "replicates": 1}), encoding="utf-8")
    with pytest.raises(InputError, match="cannot reach") as info:
        run_study(
            study, tmp_path / "out", scheduler=f"tcp://127.0.0.1:{_free_port()}", progress=False
        )
    assert str(info.value).startswith("--scheduler: ") and "\n" not in str(info.value)


def test_an_unreachable_scheduler_writes_nothing(quick_timeout, tmp_path):
    """The CLI's rule: bad input writes nothing, so the corrected command can run as it is."""
    from spacerobot.cli import main

    study = tmp_path / "study.toml"
    study.write_text(tomli_w.dumps({**STUDY, "replicates": 1}), encoding="utf-8")
    argv = ["study", str(study), "--out", str(tmp_path / "out"), "--no-progress"]
    assert main([*argv, "--scheduler", f"tcp://127.0.0.1:{_free_port()}"]) == 2
    assert not (tmp_path / "out").exists()
