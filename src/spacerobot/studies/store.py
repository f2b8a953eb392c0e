"""The result store of a study: SQLite, one row per finished run, committed atomically.

Killing a study (SIGINT or SIGKILL) loses at most the runs in flight; a restart with
``--resume`` skips every run already stored, so no run is lost or duplicated.

An existing store is checked, read-only, before anything is written to it: a file that is not
SQLite, truncated or corrupt, another program's database, another study's store, a broken row,
or one that cannot be read and written is refused with one line (:class:`StoreError`) naming
the store and the fix, and is left exactly as it was.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import time
import urllib.parse
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from spacerobot._errors import shown
from spacerobot.config import InputError

__all__ = ["ResultStore", "StoreError"]

_SCHEMA = (
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE runs (
    run_id TEXT PRIMARY KEY,
    idx INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    params TEXT NOT NULL,
    scenario TEXT NOT NULL,
    status TEXT NOT NULL,
    message TEXT NOT NULL,
    metrics TEXT NOT NULL,
    elapsed REAL NOT NULL,
    finished_at REAL NOT NULL
)""",
)
_COLUMNS = {
    "meta": ["key", "value"],
    "runs": ["run_id", "idx", "seed", "params", "scenario", "status", "message", "metrics",
             "elapsed", "finished_at"],
}  # fmt: skip
_FIX = "choose another --out, or delete the store to start again"


class StoreError(InputError):
    """A store that cannot be used: one line naming the store, what is wrong and the fix."""


def _refuse(path: Path, why: str) -> StoreError:
    return StoreError(f"{path} {why}; {_FIX}")


def _clean(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    if hasattr(v, "item") and callable(v.item):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


class ResultStore:
    """A study's runs in ``PATH`` (SQLite, WAL journal).

    Parameters
    ----------
    path : Path
        The database file; created (with its folder) when missing or empty.
    fingerprint : str
        The study's hash.

    Raises
    ------
    StoreError
        When an existing file is not a readable and writable store of this study (not SQLite,
        corrupt or truncated, another program's database, another study's store, a broken
        row, no permission); the file is then left untouched.
    """

    def __init__(self, path: Path, fingerprint: str) -> None:
        self.path = Path(path)
        fresh = not self.path.exists() or (self.path.is_file() and _size(self.path) == 0)
        if not fresh:
            _check_existing(self.path, fingerprint)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._db = sqlite3.connect(self.path, timeout=60.0)
        except sqlite3.Error as exc:
            raise _refuse(self.path, f"cannot be opened ({exc})") from None
        try:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            if not _tables(self._db):  # a new store: schema and fingerprint in one transaction
                with self._db:
                    self._db.execute("BEGIN IMMEDIATE")
                    for statement in _SCHEMA:
                        self._db.execute(statement)
                    self._db.execute("INSERT INTO meta VALUES ('fingerprint', ?)", (fingerprint,))
        except sqlite3.Error as exc:
            self._db.close()
            raise _refuse(self.path, f"cannot be written ({exc})") from None

    def close(self) -> None:
        """Close the database."""
        self._db.close()

    def done(self) -> set[str]:
        """Ids of the runs already stored."""
        return {r[0] for r in self._db.execute("SELECT run_id FROM runs")}

    def add(self, rows: Iterable[dict[str, Any]]) -> None:
        """Commit finished runs in one transaction (all or nothing); duplicates are ignored.

        Raises
        ------
        StoreError
            When the store cannot be written (a full disk, a lost folder).
        """
        now = time.time()
        values = [
            (
                r["run_id"],
                r["index"],
                r["seed"],
                json.dumps(_clean(r["params"]), sort_keys=True),
                json.dumps(_clean(r["scenario"]), sort_keys=True),
                r["status"],
                r["message"],
                json.dumps(_clean(r["metrics"]), sort_keys=True),
                float(r["elapsed"]),
                now,
            )
            for r in rows
        ]
        try:
            with self._db:
                self._db.executemany(
                    "INSERT OR IGNORE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", values
                )
        except sqlite3.Error as exc:
            raise StoreError(
                f"{self.path} cannot be written ({exc}); free some disk space and carry on "
                "with --resume, or choose another --out"
            ) from None

    def rows(self) -> Iterator[dict[str, Any]]:
        """Every stored run, in run order, with params and metrics decoded.

        Raises
        ------
        StoreError
            For a broken row (checked for every row when the store is opened).
        """
        return _rows(self._db, self.path)

    def scenario(self, run_id: str) -> dict[str, Any]:
        """The full scenario dictionary of a stored run."""
        row = self._db.execute("SELECT scenario FROM runs WHERE run_id = ?", (run_id,)).fetchone()
        if row is None:
            raise KeyError(run_id)
        result: dict[str, Any] = json.loads(row[0])
        return result

    def count(self) -> int:
        """Number of stored runs."""
        return int(self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])


_ROWS = (
    "SELECT run_id, idx, seed, params, status, message, metrics, elapsed, typeof(scenario) "
    "FROM runs ORDER BY idx"
)


def _rows(db: sqlite3.Connection, path: Path) -> Iterator[dict[str, Any]]:
    for raw in db.execute(_ROWS):
        yield _decoded(raw, path)


def _decoded(raw: tuple[Any, ...], path: Path) -> dict[str, Any]:
    """One stored run as a dictionary, or a StoreError naming the run and what is broken."""
    run_id, idx, seed, params, status, message, metrics, elapsed, scenario_type = raw
    types = {"run_id": (run_id, str), "idx": (idx, int), "seed": (seed, int),
             "status": (status, str), "message": (message, str),
             "elapsed": (elapsed, int | float)}  # fmt: skip
    for column, (value, kind) in types.items():
        if not isinstance(value, kind):
            raise _broken(path, run_id, f"{column} is {type(value).__name__}")
    if scenario_type != "text":
        raise _broken(path, run_id, f"scenario is {scenario_type}")
    decoded = {}
    for column, text in (("params", params), ("metrics", metrics)):
        try:
            decoded[column] = json.loads(text)
        except (TypeError, ValueError):
            decoded[column] = None
        if not isinstance(decoded[column], dict):
            raise _broken(path, run_id, f"{column} is not a JSON table")
    return {
        "run_id": run_id, "index": idx, "seed": seed, "params": decoded["params"],
        "status": status, "message": message, "metrics": decoded["metrics"], "elapsed": elapsed,
    }  # fmt: skip


def _broken(path: Path, run_id: Any, what: str) -> StoreError:
    return _refuse(path, f"has a broken row (run {shown(run_id)}: {what})")


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return -1


def _tables(db: sqlite3.Connection) -> dict[str, list[str]]:
    """The tables of a database and their column names (SQLite's own tables left out)."""
    names = [
        r[0]
        for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        if not str(r[0]).startswith("sqlite_")
    ]
    return {n: [c[1] for c in db.execute(f'PRAGMA table_info("{n}")')] for n in names}


def _check_existing(path: Path, fingerprint: str) -> None:
    """Refuse an existing store that this study cannot carry on, without writing to it."""
    if not path.is_file():
        raise _refuse(path, "is not a file")
    if not os.access(path, os.R_OK | os.W_OK) or not os.access(path.parent, os.W_OK):
        raise _refuse(path, "cannot be read and written here (permission denied)")
    uri = "file:" + urllib.parse.quote(str(path.resolve())) + "?mode=ro"
    # reading a WAL database creates its -wal and -shm files: remove those this check made
    made = [p for p in (Path(f"{path}-wal"), Path(f"{path}-shm")) if not p.exists()]
    try:
        db = sqlite3.connect(uri, uri=True, timeout=60.0)
        try:
            _check_contents(db, path, fingerprint)
        finally:
            db.close()
            for side in made:
                side.unlink(missing_ok=True)
    except sqlite3.Error as exc:
        raise _refuse(path, f"is not a readable study store ({exc})") from None


def _check_contents(db: sqlite3.Connection, path: Path, fingerprint: str) -> None:
    check = [r[0] for r in db.execute("PRAGMA quick_check")]
    if check != ["ok"]:
        raise _refuse(path, f"is corrupt ({str(check[0])[:80]})")
    tables = _tables(db)
    if not tables:  # an SQLite file whose creation was cut short: nothing to keep
        return
    if tables != _COLUMNS:
        listed = ", ".join(sorted(tables))[:80]
        raise _refuse(path, f"is not a spacerobot store (another program's database: {listed})")
    row = db.execute("SELECT value FROM meta WHERE key = 'fingerprint'").fetchone()
    if row is None:
        raise _refuse(path, "is not a spacerobot store (it has no study fingerprint)")
    if row[0] != fingerprint:
        raise _refuse(
            path, "holds the results of a different study (its file or base scenario changed)"
        )
    for _ in _rows(db, path):
        pass


@contextmanager
def open_store(path: Path, fingerprint: str) -> Iterator[ResultStore]:
    """A store closed on exit."""
    store = ResultStore(path, fingerprint)
    try:
        yield store
    finally:
        store.close()
