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

Each temporary folder is named after the process that made it (pid and machine): a run killed
while it writes (``kill -9``) leaves its temporary behind, and the next run into that parent,
or into that folder, removes it once that process is gone.

Failures of the file system (a full disk, a name too long, an unwritable parent) are one line,
:class:`~spacerobot.config.InputError`, with the old results intact.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import json
import os
from collections.abc import Callable
from pathlib import Path

from spacerobot._errors import InputError, shown
from spacerobot._fsops import (
    _NEW,
    MARKER,
    _fill_inside,
    _install,
    _make_folder,
    _make_folders,
    _os_message,
    _remove,
    _shielded,
    _swap_inside,
    _unmake,
    _walk,
    _writable,
    clear_stale,
)

__all__ = [
    "MARKER",
    "Marker",
    "adopt",
    "check_target",
    "open_workspace",
    "read_marker",
    "replaced_by_writing",
    "write_results",
]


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
    _clear_stale(target)
    if not force:
        reason = _reason(out, target, command)
        if reason is not None:
            raise InputError(
                f"--out: {out} {reason}; pass --force to replace it, or choose another folder"
            )
    return target


def _clear_stale(target: Path) -> None:
    """Remove the temporaries that runs killed while writing left beside ``target`` or inside
    it (see :func:`spacerobot._fsops.clear_stale`: only dead runs' own folders)."""
    for folder in (target.parent, target):
        if folder.is_dir():
            clear_stale(folder)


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
        return f"holds files spacerobot did not write ({shown(_first_entry(target, ignore))})"
    if marker.command != command or marker.entries is None:
        return f"holds the results of 'spacerobot {marker.command}' ({shown(marker.run)})"
    extra = _unlisted(target, {*marker.entries, MARKER}, ignore)
    if extra is not None:
        return f"holds files spacerobot did not write there ({shown(extra)})"
    return None


def replaced_by_writing(out: str | Path) -> str | None:
    """What a write into ``out`` replaces, as a phrase for one line (None: nothing there).

    Call it after :func:`check_target` (which clears the temporaries of dead runs) and before
    the write: ``"the results of 'spacerobot simulate' ('C1', written 2025-01-01T00:00:00+00:00)"``
    for a marked folder, ``"3 entries spacerobot did not write"`` for another (``--force``).
    """
    target = Path(os.path.realpath(os.path.abspath(os.fspath(out))))
    try:
        if not target.is_dir() or _is_empty(target):
            return None
        marker = read_marker(target)
        if marker is None:
            with os.scandir(target) as it:
                count = sum(1 for _ in it)
            return f"{count} entr{'y' if count == 1 else 'ies'} spacerobot did not write"
    except OSError:
        return None
    return (
        f"the results of 'spacerobot {marker.command}' ({shown(marker.run)}, written "
        f"{marker.created})"
    )


def _is_empty(folder: Path, ignore: str = "") -> bool:
    with os.scandir(folder) as it:
        return all(e.name == ignore for e in it)


def _first_entry(folder: Path, ignore: str = "") -> str:
    with os.scandir(folder) as it:
        return min(e.name for e in it if e.name != ignore)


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


def _write_marker(folder: Path, marker: Marker) -> None:
    tmp = folder / f"{MARKER}.tmp"
    tmp.write_text(marker.to_json(), encoding="utf-8")
    os.replace(tmp, folder / MARKER)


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
