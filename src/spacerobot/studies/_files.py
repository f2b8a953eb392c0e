"""The results folder of a study or tuning run: an exclusive lock, and atomic file writes.

One run at a time may use a results folder. :func:`folder_lock` holds an exclusive
``fcntl.flock`` on ``FOLDER/.spacerobot.lock`` for the whole run; the kernel releases it when
the process ends, however it ends (``kill -9`` included), so a stale lock file never blocks a
later run. A second run on the same folder is refused with one line naming the first one's
process id. Files are written under a unique temporary name in the same folder and then
renamed into place (:func:`write_atomic`), so a reader never sees half a file and two writers
never share a temporary file.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from spacerobot.config import InputError

__all__ = ["LOCK_NAME", "folder_lock", "write_atomic"]

#: The lock file inside a results folder, present only while a run holds the folder.
LOCK_NAME = ".spacerobot.lock"


@contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (created if missing) while the block runs.

    Parameters
    ----------
    folder : Path
        The results folder.

    Raises
    ------
    InputError
        ``--out: FOLDER is in use by another spacerobot run (pid N)`` when another process
        holds the lock; nothing is then created or changed.

    Notes
    -----
    The lock file is removed on release. Folders that this call created are removed again if
    they are still empty when the block ends (bad input found after the lock was taken).
    On platforms without ``fcntl`` the folder is not locked.
    """
    created = _make_folder(folder)
    try:
        fd = _acquire(folder / LOCK_NAME)
    except BaseException:
        _remove_empty(created)
        raise
    try:
        yield
    finally:
        _release(folder / LOCK_NAME, fd)
        _remove_empty(created)


def _make_folder(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns the folders created, deepest first."""
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--out: {folder} exists and is not a folder; choose another path")
    missing = [p for p in (folder, *folder.parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _remove_empty(missing)
        raise InputError(
            f"--out: cannot create {folder} ({exc.strerror or type(exc).__name__}); choose "
            "another path"
        ) from None
    return missing


def _remove_empty(created: list[Path]) -> None:
    for path in created:  # deepest first; stops at the first one that is not empty
        try:
            path.rmdir()
        except OSError:
            return


def _acquire(path: Path) -> int | None:
    """Open and lock the lock file, write this process's id into it; returns the descriptor."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        return None
    for _ in range(100):  # a holder that releases removes the file: lock the current one
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise InputError(
                f"--out: {path.parent} is in use by another spacerobot run (pid {holder}); wait "
                "for it to finish, or choose another --out"
            ) from None
        if _same_file(fd, path):
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)
    raise InputError(f"--out: {path.parent}: cannot lock {path.name}; try again")


def _holder(fd: int) -> str:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return "unknown"
    return text if text.isdigit() else "unknown"


def _same_file(fd: int, path: Path) -> bool:
    try:
        st = path.stat()
    except FileNotFoundError:
        return False
    own = os.fstat(fd)
    return (own.st_dev, own.st_ino) == (st.st_dev, st.st_ino)


def _release(path: Path, fd: int | None) -> None:
    if fd is None:
        return
    try:
        if _same_file(fd, path):
            path.unlink()
    finally:
        os.close(fd)


def write_atomic(path: Path, write: Callable[[Path], object]) -> None:
    """Write a file through a unique temporary name in its folder, then rename it into place.

    Parameters
    ----------
    path : Path
        The file to (re)place.
    write : callable
        ``write(tmp)`` writes the whole file at ``tmp``; if it raises, the temporary file is
        removed and ``path`` is left as it was.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
