"""The file-system steps behind atomic results folders (:mod:`spacerobot.folders` decides
what may be replaced; this module only does it).

A new folder is made beside its target (or, where the target itself cannot be renamed, inside
it) and swapped in by one ``renameat2(RENAME_EXCHANGE)`` on Linux, by two renames elsewhere,
or entry by entry inside a folder that cannot move; folders are made with the permissions the
umask allows, and parents made on the way are removed again on failure. Ctrl-C is held back
while a swap or a clean-up runs, so it cannot leave a half-swapped folder.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import secrets
import shutil
import signal
import stat
import sys
import threading
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

MARKER = ".spacerobot"
"""Name of the marker file in every results folder (written last when a folder is swapped)."""
_NEW, _OLD = ".spacerobot-new-", ".spacerobot-old-"
#: A rename of the folder itself fails with these where it is busy or on another file system.
_NO_RENAME = frozenset({errno.EBUSY, errno.EXDEV, errno.EPERM, errno.EACCES})
_HINTS = {
    errno.ENOSPC: "free some space or choose another folder",
    errno.EDQUOT: "free some space or choose another folder",
    errno.ENAMETOOLONG: "use a shorter name",
    errno.EACCES: "choose a folder you can write to",
    errno.EPERM: "choose a folder you can write to",
    errno.EROFS: "the file system is read-only; choose another folder",
}


def _writable(folder: Path) -> bool:
    return os.access(folder, os.W_OK | os.X_OK)


def _walk(folder: Path, skip: str = "") -> Iterator[str]:
    """Every entry below ``folder`` as a relative POSIX path, except the top-level ``skip``;
    links are not followed."""
    todo = [""]
    while todo:
        rel = todo.pop()
        with os.scandir(folder / rel if rel else folder) as it:
            for entry in it:
                if not rel and entry.name == skip:
                    continue
                name = f"{rel}/{entry.name}" if rel else entry.name
                yield name
                if entry.is_dir(follow_symlinks=False):
                    todo.append(name)


def _make_folders(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents (modes as the umask allows); returns those
    made, outermost first."""
    missing = []
    probe = folder
    while not os.path.lexists(probe):
        missing.append(probe)
        probe = probe.parent
    made: list[Path] = []
    for path in reversed(missing):
        try:
            os.mkdir(path)
        except FileExistsError:  # made meanwhile by another run
            continue
        except OSError:
            _unmake(made)
            raise
        made.append(path)
    return made


def _unmake(made: list[Path]) -> None:
    """Remove the folders :func:`_make_folders` made, innermost first, if they are still empty."""
    for path in reversed(made):
        with contextlib.suppress(OSError):
            path.rmdir()


def _fill_inside(target: Path) -> bool:
    """Whether ``target`` must be filled in place: it exists but cannot be renamed."""
    if not target.is_dir():
        return False
    try:
        here = Path(os.path.realpath(os.getcwd()))
    except OSError:
        here = None
    return target == here or os.path.ismount(target) or not _writable(target.parent)


def _install(work: Path, target: Path) -> None:
    """Put the finished folder ``work`` (beside ``target``) in place of ``target``."""
    if not os.path.lexists(target):
        os.rename(work, target)
        return
    try:
        if _exchange(work, target):  # ``work`` now holds the old results
            return
        old = _fresh(target.parent, _OLD, _token(work))  # the twin: a cut swap stays whole
        os.rename(target, old)
    except OSError as exc:
        if exc.errno not in _NO_RENAME:
            raise
        _copy_inside(work, target)  # a mount point or a busy folder: swap its entries instead
        return
    try:
        os.rename(work, target)
    except BaseException:
        os.rename(old, target)
        raise
    _remove(old)


def _copy_inside(work: Path, target: Path) -> None:
    inner = _make_folder(target, _NEW)
    try:
        for entry in os.listdir(work):
            src, dst = work / entry, inner / entry
            if src.is_dir() and not src.is_symlink():
                shutil.copytree(src, dst, symlinks=True)
            else:
                shutil.copy2(src, dst, follow_symlinks=False)
        _swap_inside(inner, target)
    finally:
        _remove(inner)


def _swap_inside(work: Path, target: Path) -> None:
    """Swap the entries of ``target`` for those of ``work`` (a folder inside it), marker last.

    The old entries go into a hidden folder first (the marker first of all, so that a swap cut
    short is never taken for complete results) and are removed once the new ones are in place;
    on an error every entry goes back where it was.
    """
    old = _make_folder(target, _OLD, twin=work)
    moved_old: list[str] = []
    moved_new: list[str] = []
    try:
        names = sorted(os.listdir(target), key=lambda n: n != MARKER)
        for name in names:
            if name not in (work.name, old.name):
                os.rename(target / name, old / name)
                moved_old.append(name)
        for name in sorted(os.listdir(work), key=lambda n: n == MARKER):
            os.rename(work / name, target / name)
            moved_new.append(name)
    except BaseException:
        for name in reversed(moved_new):
            os.rename(target / name, work / name)
        for name in reversed(moved_old):
            os.rename(old / name, target / name)
        old.rmdir()  # empty again; were it not, the old results would stay there, not be lost
        raise
    _remove(old)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); False where that is not available."""
    func = _renameat2()
    if func is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if func(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False  # the file system or kernel cannot exchange: two renames instead
    raise OSError(code, os.strerror(code), os.fspath(b))


_RENAMEAT2: list[Any] = []


def _renameat2() -> Any:
    if not _RENAMEAT2:
        func = None
        if sys.platform.startswith("linux"):
            try:
                func = ctypes.CDLL(None, use_errno=True).renameat2
                func.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
                func.argtypes += [ctypes.c_uint]
                func.restype = ctypes.c_int
            except (OSError, AttributeError):
                func = None
        _RENAMEAT2.append(func)
    return _RENAMEAT2[0]


# --------------------------------------------------------------------------- temporaries
# A temporary is named ``PREFIX PID-HOST-TOKEN``: the pid of the process that made it, a tag of
# its machine, and a token shared by the new folder and the old one of one swap (its twin).
_OWNED = re.compile(r"\.spacerobot-(new|old)-([0-9]+)-([0-9a-f]{8})-([0-9a-f]{8})\Z")


def _host_tag() -> str:
    """8 hex digits naming this machine (a shared file system may hold others' temporaries)."""
    node = os.uname().nodename if hasattr(os, "uname") else ""
    return f"{zlib.crc32(node.encode('utf-8', 'surrogateescape')):08x}"


def _fresh(parent: Path, prefix: str, token: str | None = None) -> Path:
    token = secrets.token_hex(4) if token is None else token
    return parent / f"{prefix}{os.getpid()}-{_host_tag()}-{token}"


def _token(work: Path) -> str:
    return work.name.rsplit("-", 1)[1]


def _make_folder(parent: Path, prefix: str, twin: Path | None = None) -> Path:
    """A new folder with a unique name; its mode is what the umask allows (not 0700). With
    ``twin`` (a new folder), the old folder of the same swap, named with its token."""
    for _ in range(100):
        path = _fresh(parent, prefix, None if twin is None else _token(twin))
        try:
            os.mkdir(path)
        except FileExistsError:
            if twin is not None:
                raise
            continue
        return path
    raise FileExistsError(errno.EEXIST, "no free temporary name", os.fspath(parent))


def _alive(pid: int) -> bool:
    """Whether process ``pid`` may be running (signal 0 asks without sending anything). Only
    a pid that certainly does not exist is dead: no permission to ask means alive."""
    if pid <= 0 or os.name != "posix":  # elsewhere os.kill would terminate it: never ask
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):  # EPERM: it exists, as another user's; no such pid
        return True
    return True


def clear_stale(folder: Path) -> list[str]:
    """Remove from ``folder`` the temporaries of runs that died (``kill -9`` while writing).

    A temporary is removed only if all of this holds: its name is one this module gives
    (``.spacerobot-new-`` or ``-old-``, then pid, machine and token), it was made on this
    machine by a process that no longer exists, it is a real folder (not a link) owned by this
    user, and it is not one half of a swap cut between its two renames (a new folder that
    still holds entries, beside the old folder of the same token: together they hold the
    results, and both are left). Nothing else is touched; errors are ignored.

    Returns
    -------
    list of str
        The names removed.
    """
    try:
        with os.scandir(folder) as it:
            found = {e.name: e for e in it if _OWNED.match(e.name)}
    except OSError:
        return []
    owners = {name: _OWNED.match(name).groups()[1:] for name in found}  # type: ignore[union-attr]
    held = {  # the (pid, host, token) of swaps cut between their renames: kept whole
        owner for name, owner in owners.items()
        if name.startswith(_NEW) and not _is_empty_folder(folder / name)
        and _OLD + "-".join(owner) in found
    }  # fmt: skip
    removed = []
    for name, entry in found.items():
        pid, host, _ = owners[name]
        if host != _host_tag() or owners[name] in held or _alive(int(pid)) or not _ours(entry):
            continue
        shutil.rmtree(entry.path, ignore_errors=True)
        removed.append(name)
    return removed


def _ours(entry: os.DirEntry[str]) -> bool:
    try:
        info = entry.stat(follow_symlinks=False)
    except OSError:
        return False
    return stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid()


def _is_empty_folder(path: Path) -> bool:
    try:
        with os.scandir(path) as it:
            return next(it, None) is None
    except OSError:
        return False


def _remove(path: Path) -> None:
    """Remove a folder this module made, if it is still there."""
    if os.path.lexists(path):
        shutil.rmtree(path, ignore_errors=True)


@contextlib.contextmanager
def _shielded() -> Iterator[None]:
    """Hold Ctrl-C back while a few renames or a clean-up run; it takes effect right after."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not (
        threading.main_thread()
    ):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _os_message(out: str | Path, exc: OSError) -> str:
    code = exc.errno
    if code is None:  # e.g. pyarrow: "[Errno 28] No space left on device"
        found = re.search(r"\[Errno (\d+)\]", str(exc))
        code = int(found.group(1)) if found else None
    if code is None:
        reason, hint = str(exc) or type(exc).__name__, "choose another folder"
    else:
        reason = os.strerror(code) + (
            f" ({errno.errorcode[code]})" if code in errno.errorcode else ""
        )
        hint = _HINTS.get(code, "choose another folder")
    return f"--out: cannot write {out}: {reason}; {hint}; nothing was changed there"


# ----------------------------------------------------------------------- study and tune
