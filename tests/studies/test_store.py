"""Stores that cannot be carried on, folders in use, and temporary files.

Issue 10, defect classes of the studies: a corrupt, truncated, foreign or unreadable
``store.sqlite`` (or one broken row) given to ``--resume`` is one line naming the store and the
fix, exit 2, with every file of the folder left byte for byte as it was (2); a results folder
is held by one run at a time, a second is refused naming the first one's pid, and files are
written under unique temporary names (3). Each store is made here from a real study or tuning
run and then damaged; the concurrent-run test with two processes is in ``test_resume.py``.
"""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pytest
import tomli_w

from spacerobot.config import InputError
from spacerobot.studies import run_study
from spacerobot.studies._files import LOCK_NAME, folder_lock, write_atomic
from spacerobot.studies.store import ResultStore, StoreError
from spacerobot.studies.tune import run_tune

STUDY = {"name": "store", "base": "C1", "replicates": 3, "overrides": {"t_final": 0.2}}
TUNE = {
    "name": "tune_store", "base": "C1", "generations": 1, "population": 2,
    "overrides": {"t_final": 0.2}, "parameters": {"controller.k1": {"low": 5.0, "high": 15.0}},
    "constraints": {"max_abs_tau": 100.0},
}  # fmt: skip


@pytest.fixture(scope="module", name="finished")
def finished_fixture(tmp_path_factory):
    """``{"study": (file, folder), "tune": (file, folder)}``: finished runs, to copy and damage."""
    root = tmp_path_factory.mktemp("finished")
    made = {}
    for kind, table, run in (("study", STUDY, run_study), ("tune", TUNE, run_tune)):
        path = root / f"{kind}.toml"
        path.write_text(tomli_w.dumps(table), encoding="utf-8")
        run(path, root / kind, workers=1, progress=False)
        made[kind] = (path, root / kind)
    return made


def _garbage(db: Path) -> None:
    db.write_bytes(b"these are not the results you are looking for\n" * 40)


def _truncated(db: Path) -> None:
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 2])


def _header_only(db: Path) -> None:
    db.write_bytes(db.read_bytes()[:100])


def _foreign(db: Path) -> None:
    db.unlink()
    with sqlite3.connect(db) as con:
        con.execute("CREATE TABLE notes (text TEXT)")
        con.execute("INSERT INTO notes VALUES ('my thesis')")
    con.close()


def _foreign_same_names(db: Path) -> None:
    db.unlink()
    with sqlite3.connect(db) as con:
        con.execute("CREATE TABLE meta (k, v)")
        con.execute("CREATE TABLE runs (a, b)")
    con.close()


def _update(sql: str):
    def damage(db: Path) -> None:
        with sqlite3.connect(db) as con:
            assert con.execute(sql).rowcount == 1
        con.close()

    return damage


def _a_folder(db: Path) -> None:
    db.unlink()
    db.mkdir()
    (db / "inside.txt").write_text("mine")


DAMAGES = {
    "not SQLite": (_garbage, "is not a readable study store (file is not a database)"),
    "truncated": (_truncated, "is not a readable study store"),
    "header only": (_header_only, "is not a readable study store"),
    "foreign SQLite": (_foreign, "is not a spacerobot store (another program's database: notes)"),
    "foreign with our table names": (_foreign_same_names, "is not a spacerobot store"),
    "row with bad JSON": (_update("UPDATE runs SET metrics = '{oops' WHERE idx = 1"), "has a broken row"),
    "row with a JSON list": (_update("UPDATE runs SET params = '[1, 2]' WHERE idx = 0"), "params is not a JSON table"),
    "row with text for a number": (_update("UPDATE runs SET seed = 'x' WHERE idx = 1"), "seed is str"),
    "row with a blob scenario": (_update("UPDATE runs SET scenario = x'00ff' WHERE idx = 0"), "scenario is blob"),
    "a folder": (_a_folder, "is not a file"),
}  # fmt: skip


@pytest.mark.parametrize("kind", ["study", "tune"])
@pytest.mark.parametrize("case", list(DAMAGES))
def test_a_damaged_store_is_one_line_and_left_alone(
    case, kind, finished, tmp_path, cli, one_line_error, snapshot
):
    path, done = finished[kind]
    out = tmp_path / "out"
    shutil.copytree(done, out)
    db = out / "store.sqlite"
    damage, needle = DAMAGES[case]
    damage(db)
    before = snapshot(out)
    run = cli(kind, path, "--out", out, "--workers", "1", "--no-progress", "--resume")
    line = one_line_error(run, f"--out: {db} ", needle)
    assert line.endswith("; choose another --out, or delete the store to start again")
    assert snapshot(out) == before  # nothing written, changed or left behind
    if case == "not SQLite":  # and the fix it names works
        shutil.rmtree(out)
        assert cli(kind, path, "--out", out, "--workers", "1", "--no-progress").rc in (0, 1)


@contextmanager
def _no_permission(path: Path) -> Iterator[None]:
    """``path`` made unusable by its permissions: mode 000, or for root (who reads and writes
    any file) the immutable attribute (``chattr +i``)."""
    if os.geteuid() != 0:
        path.chmod(0)
        try:
            yield
        finally:
            path.chmod(0o644)
        return
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", path], capture_output=True).returncode:
        pytest.skip("root, and no chattr +i on this file system")
    try:
        yield
    finally:
        subprocess.run([chattr, "-i", path], check=True)


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_a_store_without_permission_is_one_line(finished, tmp_path, cli, one_line_error, snapshot):
    path, done = finished["study"]
    out = tmp_path / "out"
    shutil.copytree(done, out)
    before = snapshot(out)
    with _no_permission(out / "store.sqlite"):
        run = cli("study", path, "--out", out, "--workers", "1", "--no-progress", "--resume")
    one_line_error(run, "cannot be read and written here (permission denied)", "delete the store")
    assert snapshot(out) == before


def test_a_sound_store_resumes(finished, tmp_path, cli, snapshot, assert_same_results):
    """The checks accept the stores this program writes (and an empty file, a store whose
    creation was cut short): resuming a finished study runs nothing and changes no run."""
    path, done = finished["study"]
    out = tmp_path / "out"
    shutil.copytree(done, out)
    before = snapshot(out)["results.csv"]
    run = cli("study", path, "--out", out, "--workers", "1", "--no-progress", "--resume")
    assert run.rc == 0, run.err
    assert snapshot(out)["results.csv"] == before
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "store.sqlite").write_bytes(b"")
    run = cli("study", path, "--out", empty, "--workers", "1", "--no-progress", "--resume")
    assert run.rc == 0, run.err
    expected = pd.read_parquet(done / "results.parquet")
    assert_same_results(pd.read_parquet(empty / "results.parquet"), expected)


# --------------------------------------------------------------------------- class 3: in use


@pytest.mark.parametrize("kind", ["study", "tune"])
def test_a_folder_in_use_is_refused_with_the_holders_pid(
    kind, finished, tmp_path, cli, one_line_error, snapshot
):
    """While a run holds the folder (here this process, through the same lock), another
    ``--resume`` is refused before it reads or writes anything; the lock goes with the run."""
    path, done = finished[kind]
    out = tmp_path / "out"
    shutil.copytree(done, out)
    before = snapshot(out)
    with folder_lock(out):
        assert (out / LOCK_NAME).read_text().strip() == str(os.getpid())
        run = cli(kind, path, "--out", out, "--workers", "1", "--no-progress", "--resume")
        one_line_error(run, f"--out: {out} is in use by another spacerobot run (pid {os.getpid()})")
        assert {k: v for k, v in snapshot(out).items() if k != LOCK_NAME} == before
    assert snapshot(out) == before  # the lock file is gone with the lock
    run = cli(kind, path, "--out", out, "--workers", "1", "--no-progress", "--resume")
    assert run.rc == 0, run.err


def test_the_lock_is_exclusive_and_leaves_nothing(tmp_path):
    folder = tmp_path / "a" / "b"
    with folder_lock(folder):
        with pytest.raises(InputError, match=r"is in use by another spacerobot run \(pid \d+\)"):
            with folder_lock(folder):
                pass
        assert (folder / LOCK_NAME).exists()
    assert not (tmp_path / "a").exists()  # the folders it made, empty again, are removed
    with folder_lock(folder):  # a stale lock file (a run killed with -9) does not block
        (folder / "kept.txt").write_text("result")
    (folder / LOCK_NAME).write_text("12345\n")
    with folder_lock(folder):
        assert (folder / LOCK_NAME).read_text() == f"{os.getpid()}\n"
    assert sorted(p.name for p in folder.iterdir()) == ["kept.txt"]


def test_temporary_files_have_unique_names_and_never_stay(tmp_path):
    target = tmp_path / "results.csv"
    names = []
    for text in ("one", "two"):
        write_atomic(target, lambda tmp, text=text: (names.append(tmp), tmp.write_text(text)))
    assert target.read_text() == "two"
    assert len(set(names)) == 2 and all(n.parent == tmp_path for n in names)

    def half_then_fail(tmp):
        tmp.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        write_atomic(target, half_then_fail)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv"]
    assert target.read_text() == "two"


def test_a_store_that_cannot_be_written_is_one_line(tmp_path):
    """A full disk while a study commits its runs: one line naming the store and the fix."""
    store = ResultStore(tmp_path / "store.sqlite", "f" * 16)

    class FullDisk:
        def __init__(self, db):
            self.db = db

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def executemany(self, *args):
            raise sqlite3.OperationalError("database or disk is full")

        def close(self):
            self.db.close()

    store._db = FullDisk(store._db)
    row = {"run_id": "r0000000", "index": 0, "seed": 1, "params": {}, "scenario": {},
           "status": "success", "message": "", "metrics": {}, "elapsed": 0.1}  # fmt: skip
    try:
        with pytest.raises(StoreError) as info:
            store.add([row])
    finally:
        store.close()
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{tmp_path / 'store.sqlite'} cannot be written (database or disk")
    assert "free some disk space and carry on with --resume" in message
