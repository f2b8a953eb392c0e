"""The result store of a study: SQLite, one row per finished run, committed atomically.

Killing a study (SIGINT or SIGKILL) loses at most the runs in flight; a restart with
``--resume`` skips every run already stored, so no run is lost or duplicated.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["ResultStore"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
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
);
"""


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
        The database file.
    fingerprint : str
        The study's hash; opening an existing store of another study raises ValueError.
    """

    def __init__(self, path: Path, fingerprint: str) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=60.0)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SCHEMA)
        row = self._db.execute("SELECT value FROM meta WHERE key = 'fingerprint'").fetchone()
        if row is None:
            with self._db:
                self._db.execute("INSERT INTO meta VALUES ('fingerprint', ?)", (fingerprint,))
        elif row[0] != fingerprint:
            self._db.close()
            raise ValueError(
                f"{self.path}: holds the results of a different study (its file or base scenario "
                "changed); choose another --out"
            )

    def close(self) -> None:
        """Close the database."""
        self._db.close()

    def done(self) -> set[str]:
        """Ids of the runs already stored."""
        return {r[0] for r in self._db.execute("SELECT run_id FROM runs")}

    def add(self, rows: Iterable[dict[str, Any]]) -> None:
        """Commit finished runs in one transaction (all or nothing); duplicates are ignored."""
        now = time.time()
        with self._db:
            self._db.executemany(
                "INSERT OR IGNORE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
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
                ],
            )

    def rows(self) -> Iterator[dict[str, Any]]:
        """Every stored run, in run order, with params and metrics decoded."""
        cur = self._db.execute(
            "SELECT run_id, idx, seed, params, status, message, metrics, elapsed FROM runs ORDER BY idx"
        )
        for run_id, idx, seed, params, status, message, metrics, elapsed in cur:
            yield {
                "run_id": run_id, "index": idx, "seed": seed, "params": json.loads(params),
                "status": status, "message": message, "metrics": json.loads(metrics),
                "elapsed": elapsed,
            }  # fmt: skip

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


@contextmanager
def open_store(path: Path, fingerprint: str) -> Iterator[ResultStore]:
    """A store closed on exit."""
    store = ResultStore(path, fingerprint)
    try:
        yield store
    finally:
        store.close()
