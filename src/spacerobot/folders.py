"""Results folders that never lose a user's files.

Every results folder spacerobot writes holds a marker file, :data:`MARKER` (``.spacerobot``,
JSON): the tool, its version, the command, the run's name, the time and, for folders that a later
run may replace (``simulate``, ``reproduce``), every entry written. A command may replace a folder
only if it is new, empty, or carries the marker of the same command and nothing beyond the
entries listed there; anything else is refused with one line (``--force`` replaces it anyway).

Replacement is atomic. The new results are written into a folder beside the target and swapped
in by one ``renameat2(RENAME_EXCHANGE)`` on Linux (two renames elsewhere): the old results are
removed only after the new ones are in place, and an error or Ctrl-C leaves the old results
intact and no temporary behind. A folder that cannot be renamed (the current folder, a mount
point, a folder whose parent is not writable) is filled in place instead: the work folder lives
inside it and the entries are swapped one by one, the marker last. A symlinked target writes into
the link's target (the link stays); folders are created with the permissions the umask allows.

``study`` and ``tune`` write into their folder while they run (the SQLite store, resumable):
:func:`open_workspace` lets them start only in a folder that is new, empty, or carries their own
marker, and writes the marker when it creates the folder. A folder of an earlier version (a
store, no marker) may be resumed: the store's own checks decide, and :func:`adopt` marks it.

Failures of the file system (a full disk, a name too long, an unwritable parent) are one line,
:class:`~spacerobot.config.InputError`, with the old results intact.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import datetime
import errno
import json
import os
import re
import secrets
import shutil
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from spacerobot._errors import InputError

__all__ = [
    "MARKER",
    "Marker",
    "adopt",
    "check_target",
    "open_workspace",
    "read_marker",
    "write_results",
]

#: Name of the marker file in every results folder.
MARKER = ".spacerobot"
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


@dataclasses.dataclass(frozen=True)
class Marker:
    """The content of a results folder's marker file.

    Attributes
    ----------
    command : str
        The command that wrote the folder ("simulate", "reproduce", "study", "tune").
    run : str
        The run's name (scenario, study or tuning name).
    version : str
        spacerobot's version.
    created : str
        ISO 8601 time (UTC) of the write.
    entries : tuple of str or None
        Every file and folder written, relative POSIX paths, for a folder that a later run may
        replace; None for a folder written while a study runs.
    tool : str
        Always "spacerobot".
    """

    command: str
    run: str
    version: str
    created: str
    entries: tuple[str, ...] | None = None
    tool: str = "spacerobot"

    def to_json(self) -> str:
        """The marker file's text."""
        data = dataclasses.asdict(self)
        data["entries"] = None if self.entries is None else list(self.entries)
        return json.dumps(data, indent=2) + "\n"


def read_marker(folder: str | Path) -> Marker | None:
    """The marker of ``folder``, or None where it has none or not a valid one.

    Parameters
    ----------
    folder : str or Path
        A folder.

    Returns
    -------
    Marker or None
    """
    path = Path(folder) / MARKER
    try:
        if not path.is_file() or path.is_symlink() or path.stat().st_size > 2**24:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("tool") != "spacerobot":
        return None
    text = ("command", "run", "version", "created")
    if not all(isinstance(data.get(k), str) for k in text):
        return None
    entries = data.get("entries")
    if entries is not None and not (
        isinstance(entries, list) and all(isinstance(e, str) for e in entries)
    ):
        return None
    return Marker(
        command=data["command"],
        run=data["run"],
        version=data["version"],
        created=data["created"],
        entries=None if entries is None else tuple(entries),
    )


def _new_marker(command: str, run: str, entries: tuple[str, ...] | None) -> Marker:
    from spacerobot import __version__

    now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    return Marker(command, run, __version__, now, entries)


# ------------------------------------------------------------------------------ the target


def check_target(out: str | Path, *, command: str, force: bool = False) -> Path:
    """Check, before any work, that ``command`` may write its results into ``out``.

    Parameters
    ----------
    out : str or Path
        The ``--out`` folder as given.
    command : str
        The command that writes it ("simulate", "reproduce").
    force : bool
        Replace a folder that holds other files.

    Returns
    -------
    Path
        The real target (absolute, symlinks followed).

    Raises
    ------
    InputError
        One line naming ``--out`` and the fix.
    """
    target = _target(out)
    if not force:
        reason = _reason(out, target, command)
        if reason is not None:
            raise InputError(
                f"--out: {out} {reason}; pass --force to replace it, or choose another folder"
            )
    return target


def _target(out: str | Path) -> Path:
    """The real target of ``--out``: valid names, a folder or nothing, a writable place."""
    text = os.fspath(out)
    if not text:
        raise InputError("--out: an empty path; give a folder")
    if "\x00" in text:
        raise InputError("--out: the path contains a NUL character; give another folder")
    target = Path(os.path.realpath(os.path.abspath(text)))
    _check_names(out, target)
    if os.path.lexists(target) and not target.is_dir():
        what = "a broken or looping link" if os.path.islink(target) else "not a folder"
        raise InputError(f"--out: {out} exists and is {what}; choose another path")
    if target == Path(target.anchor) or target == _home():
        where = "the root folder" if target == Path(target.anchor) else "your home folder"
        raise InputError(f"--out: {out} is {where}; choose a folder inside it")
    try:
        cwd = Path(os.path.realpath(os.getcwd()))
    except OSError:
        cwd = None
    if cwd is not None and target != cwd and target in cwd.parents:
        raise InputError(f"--out: {out} holds the current folder; choose another path")
    _check_writable(out, target)
    return target


def _home() -> Path | None:
    try:
        return Path(os.path.realpath(Path.home()))
    except (OSError, RuntimeError, KeyError):
        return None


def _check_names(out: str | Path, target: Path) -> None:
    """Each name within the file system's limit (255 bytes), the path within 4096 bytes."""
    anchor = _existing_ancestor(target)
    try:
        name_max = os.pathconf(anchor, "PC_NAME_MAX")
        path_max = os.pathconf(anchor, "PC_PATH_MAX")
    except (OSError, ValueError, AttributeError):
        name_max, path_max = 255, 4096
    longest = max((len(os.fsencode(part)) for part in target.parts), default=0)
    if longest > name_max:
        raise InputError(
            f"--out: a name in {out} is {longest} bytes long, over the limit of {name_max}; "
            "use a shorter name"
        )
    if len(os.fsencode(target)) >= path_max:
        raise InputError(f"--out: {out} is longer than {path_max} bytes; use a shorter path")


def _existing_ancestor(path: Path) -> Path:
    probe = path
    while not os.path.lexists(probe) and probe != probe.parent:
        probe = probe.parent
    return probe


def _check_writable(out: str | Path, target: Path) -> None:
    if target.is_dir():
        if _writable(target) or _writable(target.parent):
            return
        raise InputError(f"--out: cannot write into {out}; choose a folder you can write to")
    anchor = _existing_ancestor(target.parent)
    if not anchor.is_dir():
        raise InputError(f"--out: {anchor} is a file, not a folder; choose another path")
    if not _writable(anchor):
        raise InputError(f"--out: cannot write under {anchor}; choose a folder you can write to")


def _writable(folder: Path) -> bool:
    return os.access(folder, os.W_OK | os.X_OK)


def _reason(out: str | Path, target: Path, command: str, ignore: str = "") -> str | None:
    """:func:`_not_ours`, with a folder that cannot be read refused as one line."""
    try:
        return _not_ours(target, command, ignore)
    except OSError as exc:
        raise InputError(
            f"--out: cannot read {out} ({exc.strerror}); choose a folder you can read and write"
        ) from None


def _not_ours(target: Path, command: str, ignore: str = "") -> str | None:
    """Why ``command`` may not replace ``target`` (None: it may); ``ignore`` is our work folder."""
    if not target.is_dir() or _is_empty(target, ignore):
        return None
    marker = read_marker(target)
    if marker is None:
        return f"holds files spacerobot did not write ({_first_entry(target, ignore)!r})"
    if marker.command != command or marker.entries is None:
        return f"holds the results of 'spacerobot {marker.command}' ({marker.run!r})"
    extra = _unlisted(target, {*marker.entries, MARKER}, ignore)
    if extra is not None:
        return f"holds files spacerobot did not write there ({extra!r})"
    return None


def _is_empty(folder: Path, ignore: str = "") -> bool:
    with os.scandir(folder) as it:
        return all(e.name == ignore for e in it)


def _first_entry(folder: Path, ignore: str = "") -> str:
    with os.scandir(folder) as it:
        return min(e.name for e in it if e.name != ignore)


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


def _unlisted(folder: Path, listed: set[str], skip: str = "") -> str | None:
    """The first entry below ``folder`` that is not in ``listed``."""
    for name in _walk(folder, skip):
        if name not in listed:
            return name
    return None


# ------------------------------------------------------------------------------- writing


def write_results(
    out: str | Path,
    fill: Callable[[Path], None],
    *,
    command: str,
    run: str,
    force: bool = False,
) -> Path:
    """Write a results folder atomically: ``fill`` a new folder, then swap it in for ``out``.

    Parameters
    ----------
    out : str or Path
        The ``--out`` folder as given; a symlink writes into its target.
    fill : callable
        ``fill(folder)`` writes the results into the (empty) folder it is given.
    command : str
        The command writing it, recorded in the marker.
    run : str
        The run's name, recorded in the marker.
    force : bool
        Replace a folder that holds other files.

    Returns
    -------
    Path
        The real target folder.

    Raises
    ------
    InputError
        One line for a target that may not be replaced or a file-system failure (full disk,
        name too long, no permission); the old results are then intact and nothing is left.
    """
    return _write(out, fill, command=command, run=run, force=force, listed=True)


def _write(
    out: str | Path,
    fill: Callable[[Path], None],
    *,
    command: str,
    run: str,
    force: bool,
    listed: bool,
) -> Path:
    """:func:`write_results`; ``listed`` records the entries in the marker (a replaceable
    folder), otherwise the marker has none (a study's workspace)."""
    target = check_target(out, command=command, force=force)
    inside = _fill_inside(target)
    made: list[Path] = []
    try:
        made = [] if inside else _make_folders(target.parent)
        work = _make_folder(target if inside else target.parent, _NEW)
    except OSError as exc:
        _unmake(made)
        raise InputError(_os_message(out, exc)) from None
    try:
        fill(work)
        entries = tuple(sorted(_walk(work))) if listed else None
        _write_marker(work, _new_marker(command, run, entries))
        if not force:  # nothing of someone else's appeared meanwhile
            reason = _reason(out, target, command, ignore=work.name if inside else "")
            if reason is not None:
                raise InputError(
                    f"--out: {out} {reason}; pass --force to replace it, or choose another folder"
                )
        with _shielded():
            if inside:
                _swap_inside(work, target)
            else:
                _install(work, target)
    except OSError as exc:
        raise InputError(_os_message(out, exc)) from None
    finally:
        with _shielded():
            _remove(work)
            if not os.path.lexists(target):
                _unmake(made)  # the parents made for it, on an error
    return target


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
        old = _fresh(target.parent, _OLD)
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
    old = _make_folder(target, _OLD)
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


def _fresh(parent: Path, prefix: str) -> Path:
    return parent / f"{prefix}{secrets.token_hex(4)}"


def _make_folder(parent: Path, prefix: str) -> Path:
    """A new folder with a unique name; its mode is what the umask allows (not 0700)."""
    for _ in range(100):
        path = _fresh(parent, prefix)
        try:
            os.mkdir(path)
        except FileExistsError:
            continue
        return path
    raise FileExistsError(errno.EEXIST, "no free temporary name", os.fspath(parent))


def _write_marker(folder: Path, marker: Marker) -> None:
    tmp = folder / f"{MARKER}.tmp"
    tmp.write_text(marker.to_json(), encoding="utf-8")
    os.replace(tmp, folder / MARKER)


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


def open_workspace(
    out: str | Path, *, command: str, run: str, force: bool = False, resume: bool = False
) -> Path:
    """The folder a study or tuning run writes into while it runs, checked and marked.

    It may be new or empty (it is created, with the marker), or carry the marker of ``command``
    (the store inside then decides about ``resume``). Anything else is refused, unless ``force``
    (without ``resume``), which replaces it by a new empty folder; ``force`` also starts a
    marked folder afresh.

    Parameters
    ----------
    out : str or Path
        The ``--out`` folder as given.
    command : str
        "study" or "tune".
    run : str
        The study's or tuning run's name.
    force : bool
        Replace a folder that holds other files, or earlier results of ``command``.
    resume : bool
        Carry on the run stored in the folder.

    Returns
    -------
    Path
        The real folder (symlinks followed).

    Raises
    ------
    InputError
        One line naming ``--out`` and the fix.
    """
    target = _target(out)
    if _occupied(out, target):
        marker = read_marker(target)
        ours = marker is not None and marker.command == command
        if ours and (resume or not force):
            return target
        if resume and marker is None and (target / STORE).is_file():
            return target  # a run of a version before the marker: its store decides, then adopt()
        if resume:
            what = "nothing to resume" if marker is None else f"the results of '{marker.command}'"
            raise InputError(
                f"--resume: {out} holds {what}, not a 'spacerobot {command}' run; "
                "choose the folder of the run to carry on"
            )
        if not force:
            reason = _reason(out, target, command)
            raise InputError(
                f"--out: {out} {reason}; pass --force to replace it, or choose another folder"
            )
        return _replace_by_empty(out, command, run)
    made: list[Path] = []
    try:
        made = _make_folders(target)
        _write_marker(target, _new_marker(command, run, None))
    except OSError as exc:
        with _shielded():
            for name in (f"{MARKER}.tmp", MARKER):
                with contextlib.suppress(OSError):
                    (target / name).unlink()
            _unmake(made)
        raise InputError(_os_message(out, exc)) from None
    return target


#: The result store of ``study`` and ``tune`` folders.
STORE = "store.sqlite"


def adopt(folder: Path, *, command: str, run: str) -> None:
    """Mark a folder whose store a run has just opened, if it has no marker yet (a study or
    tuning run of a version before the marker, resumed). A marker that cannot be written
    is left out: the run goes on."""
    if read_marker(folder) is None:
        with contextlib.suppress(OSError):
            _write_marker(folder, _new_marker(command, run, None))


def _occupied(out: str | Path, target: Path) -> bool:
    """Whether ``target`` is a folder with something in it (one line if it cannot be read)."""
    try:
        return target.is_dir() and not _is_empty(target)
    except OSError as exc:
        raise InputError(
            f"--out: cannot read {out} ({exc.strerror}); choose a folder you can read and write"
        ) from None


def _replace_by_empty(out: str | Path, command: str, run: str) -> Path:
    def nothing(folder: Path) -> None:
        return None

    return _write(out, nothing, command=command, run=run, force=True, listed=False)
