"""Results folders (:mod:`spacerobot.folders`): a folder holding anything spacerobot did not write
is never replaced without ``force``; replacement is atomic (the old results stay whole on any
error or interrupt, no temporary is left); the current folder, mount points, symlinks, long names,
full disks and unwritable places work or are one clear line; study workspaces start only in a
new, empty or own folder.

File-system failures are simulated by making ``os.rename`` / ``os.mkdir`` / the fill raise the
``OSError`` the kernel gives (``EBUSY``, ``EXDEV``, ``ENOSPC``, ``EACCES``); a real tmpfs mount
(``mount -t tmpfs``, needs root; skipped otherwise) checks a real mount point and a real full disk.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

import spacerobot
from spacerobot import folders
from spacerobot.config import InputError
from spacerobot.folders import MARKER, check_target, open_workspace, read_marker, write_results

FILES = {"summary.json": "{}\n", "data/a.csv": "t\n0\n", "figures/f.png": "png"}


def fill_with(files: dict[str, str]) -> Callable[[Path], None]:
    """A fill that writes ``files`` (relative path -> text) into the folder it is given."""

    def fill(folder: Path) -> None:
        for rel, text in files.items():
            (folder / rel).parent.mkdir(parents=True, exist_ok=True)
            (folder / rel).write_text(text)

    return fill


def snapshot(folder: Path) -> dict[str, tuple[str, bytes, int]]:
    """Every entry below ``folder``: kind, content (files) and modification time."""
    out = {}
    for path in sorted(folder.rglob("*")):
        info = path.lstat()
        kind = "dir" if path.is_dir() else "file"
        out[str(path.relative_to(folder))] = (
            kind,
            path.read_bytes() if kind == "file" else b"",
            info.st_mtime_ns,
        )
    return out


def names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def user_folder(path: Path) -> Path:
    """A folder of a user's own files (nested), none written by spacerobot."""
    (path / "chapter").mkdir(parents=True)
    (path / "thesis.tex").write_text("\\begin{document}")
    (path / "chapter" / "intro.tex").write_text("intro")
    return path


def results(path: Path, files: dict[str, str] = FILES, command: str = "simulate") -> Path:
    write_results(path, fill_with(files), command=command, run="first")
    return path


# ----------------------------------------------------------------------------- the marker


def test_a_new_folder_holds_the_marker_and_follows_the_umask(tmp_path):
    out = tmp_path / "a" / "out"
    old = os.umask(0o027)
    try:
        target = write_results(out, fill_with(FILES), command="simulate", run="C1")
    finally:
        os.umask(old)
    assert target == out.resolve()
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "data", "figures", "summary.json"]
    assert out.stat().st_mode & 0o777 == 0o750  # mkdtemp would make 0700
    assert (out / "data").stat().st_mode & 0o777 == 0o750
    assert (tmp_path / "a").stat().st_mode & 0o777 == 0o750  # a parent made on the way too
    data = json.loads((out / MARKER).read_text())
    assert data["tool"] == "spacerobot" and data["version"] == spacerobot.__version__
    assert data["command"] == "simulate" and data["run"] == "C1"
    created = datetime.datetime.fromisoformat(data["created"])
    assert abs((datetime.datetime.now(datetime.UTC) - created).total_seconds()) < 3600
    assert data["entries"] == ["data", "data/a.csv", "figures", "figures/f.png", "summary.json"]
    assert read_marker(out) == folders.Marker(
        "simulate", "C1", spacerobot.__version__, data["created"], tuple(data["entries"])
    )
    assert names(tmp_path / "a") == ["out"]  # no temporary beside it


@pytest.mark.parametrize(
    "content",
    ["not json", json.dumps({"tool": "other", "command": "simulate"}), json.dumps([1, 2]),
     json.dumps({"tool": "spacerobot", "command": 3, "run": "x", "version": "0", "created": "t"}),
     json.dumps({"tool": "spacerobot", "command": "simulate", "run": "x", "version": "0",
                 "created": "t", "entries": "summary.json"})],
    ids=["text", "other-tool", "list", "bad-field", "bad-entries"],
)  # fmt: skip
def test_a_foreign_or_broken_marker_is_no_marker(tmp_path, content):
    (tmp_path / MARKER).write_text(content)
    (tmp_path / "summary.json").write_text("mine")
    assert read_marker(tmp_path) is None
    with pytest.raises(InputError, match="did not write"):
        check_target(tmp_path, command="simulate")


def test_a_marker_folder_is_no_marker(tmp_path):
    (tmp_path / MARKER).mkdir()
    assert read_marker(tmp_path) is None


# ---------------------------------------------------------------------------- refusals


def test_a_folder_of_other_files_is_refused_and_untouched(tmp_path):
    out = user_folder(tmp_path / "thesis")
    before = snapshot(out)
    with pytest.raises(InputError) as info:
        write_results(out, fill_with(FILES), command="simulate", run="x")
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"--out: {out} ")
    assert "'chapter'" in message and "--force" in message and "another folder" in message
    assert snapshot(out) == before
    assert names(tmp_path) == ["thesis"]


def test_the_fill_does_not_run_for_a_refused_folder(tmp_path):
    out = user_folder(tmp_path / "thesis")
    calls = []
    with pytest.raises(InputError):
        write_results(out, calls.append, command="simulate", run="x")
    assert calls == []


def test_results_of_another_command_are_refused(tmp_path):
    out = results(tmp_path / "out", command="reproduce")
    before = snapshot(out)
    with pytest.raises(InputError, match=r"results of 'spacerobot reproduce' \('first'\)"):
        write_results(out, fill_with(FILES), command="simulate", run="x")
    ws = open_workspace(tmp_path / "ws", command="study", run="grid")
    (ws / "store.sqlite").write_text("rows")
    with pytest.raises(InputError, match="results of 'spacerobot study'"):
        check_target(ws, command="simulate")
    assert snapshot(out) == before


@pytest.mark.parametrize("extra", ["notes.txt", "figures/annotated.png", "data/more/x.csv"])
def test_a_file_added_to_earlier_results_is_refused(tmp_path, extra):
    """Earlier results with a file the user put there: replacing them would lose that file."""
    out = results(tmp_path / "out")
    (out / extra).parent.mkdir(parents=True, exist_ok=True)
    (out / extra).write_text("mine")
    before = snapshot(out)
    with pytest.raises(InputError, match="did not write there"):
        write_results(out, fill_with(FILES), command="simulate", run="x")
    assert snapshot(out) == before


def test_a_file_in_place_of_the_folder_is_refused(tmp_path):
    (tmp_path / "out").write_text("x")
    with pytest.raises(InputError, match="exists and is not a folder"):
        write_results(tmp_path / "out", fill_with(FILES), command="simulate", run="x")
    assert (tmp_path / "out").read_text() == "x"


def test_a_folder_holding_the_current_folder_is_refused(tmp_path, monkeypatch):
    out = results(tmp_path / "out")
    (out / "data" / "deeper").mkdir()
    monkeypatch.chdir(out / "data" / "deeper")
    for given in ("../..", str(out)):
        with pytest.raises(InputError, match="holds the current folder"):
            write_results(given, fill_with(FILES), command="simulate", run="x")
    assert (out / "data" / "deeper").is_dir()


def test_the_root_and_the_home_folder_are_refused_even_with_force(tmp_path, monkeypatch):
    home = user_folder(tmp_path / "home")
    monkeypatch.setenv("HOME", str(home))
    before = snapshot(home)
    for given, where in (("/", "the root folder"), (home, "your home folder")):
        with pytest.raises(InputError, match=f"is {where}; choose a folder inside it"):
            write_results(given, fill_with(FILES), command="simulate", run="x", force=True)
        with pytest.raises(InputError, match=where):
            open_workspace(given, command="study", run="x", force=True)
    assert snapshot(home) == before


def test_an_unreadable_folder_is_one_line(tmp_path, monkeypatch):
    out = user_folder(tmp_path / "out")

    def denied(path):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(os, "scandir", denied)
    for call in (lambda: check_target(out, command="simulate"),
                 lambda: open_workspace(out, command="study", run="x")):  # fmt: skip
        with pytest.raises(InputError, match=r"cannot read .* \(Permission denied\)"):
            call()


@pytest.mark.parametrize("given", ["", "a\x00b"], ids=["empty", "nul"])
def test_invalid_paths(tmp_path, given, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=r"^--out: "):
        check_target(given, command="simulate")
    assert names(tmp_path) == []


def test_a_name_too_long_is_refused_before_any_work(tmp_path):
    calls = []
    with pytest.raises(InputError) as info:
        write_results(tmp_path / ("n" * 300), calls.append, command="simulate", run="x")
    assert "300 bytes long" in str(info.value) and "shorter name" in str(info.value)
    with pytest.raises(InputError, match="shorter name"):
        check_target(tmp_path / ("n" * 300) / "sub", command="simulate")
    assert calls == [] and names(tmp_path) == []


def test_a_name_just_within_the_limit_works(tmp_path):
    """The temporary beside it has a short name of its own, so a 255-byte name works."""
    out = results(tmp_path / ("n" * 255))
    assert (out / "summary.json").is_file() and names(tmp_path) == ["n" * 255]


def test_a_link_to_a_file_or_a_looping_link_is_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "to-file").symlink_to(tmp_path / "file")
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    with pytest.raises(InputError, match="not a folder"):
        check_target(tmp_path / "to-file", command="simulate")
    with pytest.raises(InputError, match="looping link"):
        check_target(tmp_path / "loop", command="simulate")
    assert (tmp_path / "file").read_text() == "x"


# ------------------------------------------------------------------------------ replacing


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_earlier_results_are_replaced_as_a_whole(tmp_path, monkeypatch, exchange):
    from spacerobot import _fsops

    if not exchange:
        monkeypatch.setattr(_fsops, "_renameat2", lambda: None)
    elif _fsops._renameat2() is None:
        pytest.skip("no renameat2 here")
    out = results(tmp_path / "out", {"old.txt": "old", "data/old.csv": "old"})
    swaps: list[bool] = []
    real = _fsops._exchange
    monkeypatch.setattr(_fsops, "_exchange", lambda a, b: swaps.append(real(a, b)) or swaps[-1])
    write_results(out, fill_with(FILES), command="simulate", run="second")
    assert swaps == [exchange]  # one atomic exchange, or none and two renames
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == sorted(
        [MARKER, "data", "data/a.csv", "figures", "figures/f.png", "summary.json"]
    )
    assert read_marker(out).run == "second"  # type: ignore[union-attr]
    assert names(tmp_path) == ["out"]


def test_an_empty_folder_is_filled(tmp_path):
    (tmp_path / "out").mkdir()
    results(tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").read_text() == "{}\n"


def test_force_replaces_other_files(tmp_path):
    out = user_folder(tmp_path / "thesis")
    write_results(out, fill_with(FILES), command="simulate", run="x", force=True)
    assert names(out) == [MARKER, "data", "figures", "summary.json"]
    assert names(tmp_path) == ["thesis"]


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()], ids=repr)
def test_an_error_while_filling_keeps_the_old_results(tmp_path, error):
    out = results(tmp_path / "out")
    before = snapshot(out)

    def fill(folder: Path) -> None:
        fill_with({"half.txt": "x", "data/half.csv": "x"})(folder)
        raise error

    with pytest.raises(type(error)):
        write_results(out, fill, command="simulate", run="x")
    assert snapshot(out) == before
    assert names(tmp_path) == ["out"]


def test_an_error_in_a_new_folder_leaves_nothing(tmp_path):
    def fill(folder: Path) -> None:
        (folder / "half.txt").write_text("x")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        write_results(tmp_path / "out", fill, command="simulate", run="x")
    assert names(tmp_path) == []


@pytest.mark.parametrize(
    "code, hint",
    [(errno.ENOSPC, "free some space"), (errno.EDQUOT, "free some space"),
     (errno.EROFS, "read-only"), (errno.EIO, "choose another folder")],
)  # fmt: skip
def test_a_full_disk_while_filling_is_one_line(tmp_path, code, hint):
    out = results(tmp_path / "out")
    before = snapshot(out)

    def fill(folder: Path) -> None:
        (folder / "summary.json").write_text("partial")
        raise OSError(code, os.strerror(code), str(folder / "timeseries.parquet"))

    with pytest.raises(InputError) as info:
        write_results(out, fill, command="simulate", run="x")
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"--out: cannot write {out}: ")
    assert os.strerror(code) in message and errno.errorcode[code] in message and hint in message
    assert snapshot(out) == before and names(tmp_path) == ["out"]


def test_parents_made_for_a_failed_write_are_removed(tmp_path):
    def fill(folder: Path) -> None:
        (folder / "summary.json").write_text("partial")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    (tmp_path / "a").mkdir()
    with pytest.raises(InputError, match="ENOSPC"):
        write_results(tmp_path / "a" / "b" / "c" / "out", fill, command="simulate", run="x")
    assert names(tmp_path) == ["a"] and names(tmp_path / "a") == []


def test_an_errno_only_in_the_message_is_recognised(tmp_path):
    """pyarrow raises ``OSError("... [Errno 28] No space left on device")`` without errno."""

    def fill(folder: Path) -> None:
        raise OSError("IOError: [Errno 28] No space left on device. Detail: write")

    with pytest.raises(InputError, match=r"No space left on device \(ENOSPC\); free some space"):
        write_results(tmp_path / "out", fill, command="simulate", run="x")
    assert names(tmp_path) == []


def test_an_unwritable_parent_is_one_line(tmp_path, monkeypatch):
    """Simulated (root may write anywhere): creating the temporary folder fails with EACCES."""
    real = os.mkdir

    def denied(path, *args, **kwargs):
        if Path(path).parent == tmp_path:
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", denied)
    with pytest.raises(InputError, match=r"Permission denied \(EACCES\); choose a folder you can"):
        write_results(tmp_path / "out", fill_with(FILES), command="simulate", run="x")
    assert names(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_a_read_only_parent_is_refused_up_front(tmp_path):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        with pytest.raises(InputError, match="cannot write under"):
            check_target(parent / "out", command="simulate")
    finally:
        parent.chmod(0o755)
    assert names(parent) == []


# ------------------------------------------------------- folders that cannot be renamed


def test_the_current_folder_is_replaced_in_place(tmp_path, monkeypatch):
    """``--out .``: renaming it would leave the shell in a deleted folder, so its entries are
    swapped instead; the folder itself (its inode) stays."""
    out = results(tmp_path / "here", {"old.txt": "old"})
    inode = out.stat().st_ino
    monkeypatch.chdir(out)
    write_results(".", fill_with(FILES), command="simulate", run="second")
    assert out.stat().st_ino == inode and Path.cwd() == out
    assert names(out) == [MARKER, "data", "figures", "summary.json"]
    assert read_marker(out).run == "second"  # type: ignore[union-attr]
    assert names(tmp_path) == ["here"]


def test_the_current_folder_with_other_files_is_refused(tmp_path, monkeypatch):
    user_folder(tmp_path / "work")
    monkeypatch.chdir(tmp_path / "work")
    before = snapshot(tmp_path)
    with pytest.raises(InputError, match=r"^--out: \. holds files spacerobot did not write"):
        write_results(".", fill_with(FILES), command="simulate", run="x")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("code", [errno.EBUSY, errno.EXDEV])
def test_a_folder_that_cannot_be_renamed_is_replaced_in_place(tmp_path, monkeypatch, code):
    """A mount point that ``os.path.ismount`` misses (a bind mount): the rename fails."""
    out = results(tmp_path / "mnt", {"old.txt": "old"})
    inode = out.stat().st_ino
    real = os.rename

    def busy(src, dst):
        if Path(src) == out or Path(dst) == out:
            raise OSError(code, os.strerror(code), str(src))
        return real(src, dst)

    monkeypatch.setattr(os, "rename", busy)
    from spacerobot import _fsops

    monkeypatch.setattr(
        _fsops, "_exchange", lambda a, b: (_ for _ in ()).throw(OSError(code, "busy"))
    )
    write_results(out, fill_with(FILES), command="simulate", run="second")
    assert out.stat().st_ino == inode
    assert names(out) == [MARKER, "data", "figures", "summary.json"]
    assert (out / "data" / "a.csv").read_text() == "t\n0\n"
    assert names(tmp_path) == ["mnt"]


def test_a_failed_swap_in_place_puts_everything_back(tmp_path, monkeypatch):
    out = results(tmp_path / "here", {"old.txt": "old", "data/old.csv": "old"})
    before = snapshot(out)
    monkeypatch.chdir(out)
    real, calls = os.rename, []

    def flaky(src, dst):
        calls.append(src)
        if len(calls) == 4:  # midway: the 3 old entries are aside, the first new one fails
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))
        return real(src, dst)

    monkeypatch.setattr(os, "rename", flaky)
    with pytest.raises(InputError, match="ENOSPC"):
        write_results(".", fill_with({"summary.json": "{}", "z.txt": "z"}), command="simulate",
                      run="x")  # fmt: skip
    assert len(calls) > 4  # the rollback renamed entries back
    assert {k: v[:2] for k, v in snapshot(out).items()} == {k: v[:2] for k, v in before.items()}
    assert names(tmp_path) == ["here"]


def test_a_real_mount_point_and_a_real_full_disk(tmp_path):
    """A 256 kB tmpfs: replace results on the mount point itself, then fill it up."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
        capture_output=True, check=False,
    )  # fmt: skip
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        assert os.path.ismount(mnt)
        results(mnt, {"old.txt": "old"})
        write_results(mnt, fill_with(FILES), command="simulate", run="second")
        assert names(mnt) == [MARKER, "data", "figures", "summary.json"]
        before = snapshot(mnt)

        def big(folder: Path) -> None:
            (folder / "timeseries.csv").write_bytes(b"0" * 2**20)

        with pytest.raises(InputError, match=r"No space left on device \(ENOSPC\)"):
            write_results(mnt, big, command="simulate", run="third")
        assert snapshot(mnt) == before
        with pytest.raises(InputError, match="ENOSPC"):
            write_results(mnt / "new", big, command="simulate", run="fourth")
        assert names(mnt) == [MARKER, "data", "figures", "summary.json"]
    finally:
        subprocess.run(["umount", str(mnt)], check=True)
    assert not os.path.ismount(mnt) and names(mnt) == []


# --------------------------------------------------------------------------------- links


def test_a_symlinked_folder_is_written_through(tmp_path):
    real = results(tmp_path / "real", {"old.txt": "old"})
    link = tmp_path / "link"
    link.symlink_to(real)
    write_results(link, fill_with(FILES), command="simulate", run="second")
    assert link.is_symlink() and link.resolve() == real
    assert names(real) == [MARKER, "data", "figures", "summary.json"]
    assert names(tmp_path) == ["link", "real"]


def test_a_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "elsewhere" / "out")
    write_results(link, fill_with(FILES), command="simulate", run="x")
    assert link.is_symlink()
    assert (tmp_path / "elsewhere" / "out" / "summary.json").is_file()


def test_a_symlink_inside_earlier_results_is_not_followed(tmp_path):
    """A link the user put into a results folder is theirs: refused, and its target intact."""
    keep = user_folder(tmp_path / "keep")
    out = results(tmp_path / "out")
    (out / "data" / "mine").symlink_to(keep)
    before = snapshot(keep)
    with pytest.raises(InputError, match="data/mine"):
        write_results(out, fill_with(FILES), command="simulate", run="x")
    write_results(out, fill_with(FILES), command="simulate", run="x", force=True)
    assert snapshot(keep) == before


# ----------------------------------------------------------------------- study workspaces


def test_a_workspace_is_created_with_its_marker(tmp_path):
    old = os.umask(0o022)
    try:
        ws = open_workspace(tmp_path / "a" / "grid", command="study", run="grid")
    finally:
        os.umask(old)
    assert ws == (tmp_path / "a" / "grid").resolve() and names(ws) == [MARKER]
    assert ws.stat().st_mode & 0o777 == 0o755
    marker = read_marker(ws)
    assert marker is not None and marker.command == "study" and marker.run == "grid"
    assert marker.entries is None
    (tmp_path / "empty").mkdir()
    assert names(open_workspace(tmp_path / "empty", command="tune", run="t")) == [MARKER]


def test_a_workspace_carries_on_in_its_own_folder(tmp_path):
    ws = open_workspace(tmp_path / "grid", command="study", run="grid")
    (ws / "store.sqlite").write_text("rows")
    before = snapshot(ws)
    for resume in (False, True):  # the store decides whether --resume is needed
        assert open_workspace(ws, command="study", run="grid", resume=resume) == ws
    assert open_workspace(ws, command="study", run="grid", force=True, resume=True) == ws
    assert snapshot(ws) == before


@pytest.mark.parametrize("kind", ["user", "simulate", "tune"])
def test_a_workspace_may_not_start_elsewhere(tmp_path, kind):
    out = tmp_path / "out"
    if kind == "user":
        user_folder(out)
    elif kind == "simulate":
        results(out)
    else:
        open_workspace(out, command="tune", run="t")
        (out / "store.sqlite").write_text("rows")
    before = snapshot(out)
    with pytest.raises(InputError, match=r"^--out: .*pass --force to replace it"):
        open_workspace(out, command="study", run="grid")
    with pytest.raises(InputError, match=r"^--resume: .*not a 'spacerobot study' run"):
        open_workspace(out, command="study", run="grid", resume=True)
    with pytest.raises(InputError, match=r"^--resume: "):
        open_workspace(out, command="study", run="grid", resume=True, force=True)
    assert snapshot(out) == before
    assert names(tmp_path) == ["out"]


def test_force_gives_a_workspace_an_empty_folder(tmp_path):
    out = user_folder(tmp_path / "out")
    ws = open_workspace(out, command="study", run="grid", force=True)
    assert names(ws) == [MARKER] and read_marker(ws).entries is None  # type: ignore[union-attr]
    (ws / "store.sqlite").write_text("rows")
    ws = open_workspace(out, command="study", run="grid", force=True)  # starts afresh
    assert names(ws) == [MARKER] and names(tmp_path) == ["out"]


def test_a_workspace_in_the_current_folder(tmp_path, monkeypatch):
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    assert open_workspace(".", command="study", run="grid") == here
    (here / "store.sqlite").write_text("rows")
    assert open_workspace(".", command="study", run="grid", resume=True) == here
    assert open_workspace(".", command="study", run="grid", force=True) == here
    assert names(here) == [MARKER] and Path.cwd() == here


def test_a_workspace_that_cannot_be_made_is_one_line(tmp_path, monkeypatch):
    def full(path, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(InputError, match="ENOSPC"):
        open_workspace(tmp_path / "grid" / "deeper", command="study", run="grid")
    assert names(tmp_path) == []
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="ENOSPC"):
        open_workspace(tmp_path / "empty", command="study", run="grid")
    assert names(tmp_path) == ["empty"] and names(tmp_path / "empty") == []


@contextlib.contextmanager
def _umask(mask: int) -> Iterator[None]:
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def test_a_private_umask_gives_private_folders(tmp_path):
    with _umask(0o077):
        out = results(tmp_path / "out")
        ws = open_workspace(tmp_path / "ws", command="study", run="grid")
    assert out.stat().st_mode & 0o777 == 0o700 and ws.stat().st_mode & 0o777 == 0o700
    assert (out / "summary.json").stat().st_mode & 0o777 == 0o600


# ------------------------------------------------------- temporaries of a killed run (issue 19)

_KILLED_WRITE = """
import os, signal, sys
from spacerobot.folders import write_results

def fill(folder):
    (folder / "half.csv").write_text("t\\n0\\n")
    os.kill(os.getpid(), signal.SIGKILL)  # kill -9 in the middle of the write

write_results(sys.argv[1], fill, command="simulate", run="killed")
"""


def _killed_write(out: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", _KILLED_WRITE, str(out)], check=False)
    assert proc.returncode == -9


def _dead_pid() -> int:
    """The pid of a process that has exited (and been reaped)."""
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True)  # fmt: skip
    return int(proc.stdout)


def _temporary(parent: Path, kind: str, pid: int, token: str = "0badf00d") -> Path:
    """A folder named as this machine's runs name their temporaries."""
    from spacerobot._fsops import _host_tag

    path = parent / f".spacerobot-{kind}-{pid}-{_host_tag()}-{token}"
    path.mkdir()
    (path / "summary.json").write_text("{}")
    return path


@pytest.mark.skipif(os.name != "posix", reason="liveness is checked on POSIX only")
def test_the_next_run_clears_the_temporary_of_a_killed_run(tmp_path):
    """kill -9 during the write leaves ``.spacerobot-new-PID-...`` beside the target (it
    cannot be helped); the next write into that parent removes it, as its owner is dead."""
    out = tmp_path / "out"
    _killed_write(out)
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".spacerobot-new-"), left
    write_results(tmp_path / "other", fill_with(FILES), command="simulate", run="next")
    assert names(tmp_path) == ["other"]


@pytest.mark.skipif(os.name != "posix", reason="liveness is checked on POSIX only")
def test_the_check_before_a_run_clears_a_killed_run_inside_the_target(tmp_path):
    """A temporary left inside earlier results (a folder replaced in place) would make them
    look edited ("holds files spacerobot did not write"): the check clears it first."""
    out = results(tmp_path / "out")
    stale = _temporary(out, "new", _dead_pid())
    check_target(out, command="simulate")
    assert not stale.exists()
    results(out)
    assert (out / MARKER).is_file()


@pytest.mark.skipif(os.name != "posix", reason="liveness is checked on POSIX only")
def test_what_is_not_a_dead_run_s_temporary_is_left_alone(tmp_path):
    """Left alone: a temporary of a live process (this one), one of another machine (another
    host tag), one of the name format before the pid (no owner to ask), a file and a symlink
    with a temporary's name (and the link's target), a user's folder; and a pair of a dead
    run cut between its two renames (a full new folder beside the old results: both hold
    results, the target is missing)."""
    dead = _dead_pid()
    keep = [
        _temporary(tmp_path, "new", os.getpid()),
        tmp_path / f".spacerobot-new-{dead}-00000000-0badf00d",
        tmp_path / ".spacerobot-new-0badf00d",
        _temporary(tmp_path, "new", dead, token="feedf00d"),
        _temporary(tmp_path, "old", dead, token="feedf00d"),
        user_folder(tmp_path / "mine"),
    ]
    keep[1].mkdir()
    keep[2].mkdir()
    from spacerobot._fsops import _host_tag

    elsewhere = user_folder(tmp_path.parent / f"{tmp_path.name}-target")
    link = tmp_path / f".spacerobot-new-{dead}-{_host_tag()}-11111111"
    link.symlink_to(elsewhere, target_is_directory=True)
    file = tmp_path / f".spacerobot-old-{dead}-{_host_tag()}-22222222"
    file.write_text("a user's file")
    before = snapshot(tmp_path) | {"elsewhere": snapshot(elsewhere)}  # type: ignore[dict-item]
    write_results(tmp_path / "out", fill_with(FILES), command="simulate", run="next")
    after = snapshot(tmp_path) | {"elsewhere": snapshot(elsewhere)}  # type: ignore[dict-item]
    assert {k: v for k, v in after.items() if not k.startswith("out")} == before


@pytest.mark.skipif(os.name != "posix", reason="liveness is checked on POSIX only")
def test_a_dead_run_s_old_results_or_emptied_pair_are_cleared(tmp_path):
    """A dead run's old results left after a finished swap (no new folder beside them), and a
    pair whose new folder is empty (every entry swapped in), are cleared."""
    dead = _dead_pid()
    old = _temporary(tmp_path, "old", dead, token="aaaaaaaa")
    emptied = _temporary(tmp_path, "new", dead, token="bbbbbbbb")
    (emptied / "summary.json").unlink()
    emptied_old = _temporary(tmp_path, "old", dead, token="bbbbbbbb")
    write_results(tmp_path / "out", fill_with(FILES), command="simulate", run="next")
    assert not old.exists() and not emptied.exists() and not emptied_old.exists()


def test_temporaries_name_their_owner(tmp_path, monkeypatch):
    """The work folder of a write is ``.spacerobot-new-PID-HOST-TOKEN`` (this process)."""
    import re

    from spacerobot._fsops import _host_tag

    seen = []

    def fill(folder: Path) -> None:
        seen.append(folder.name)

    write_results(tmp_path / "out", fill, command="simulate", run="r")
    pattern = rf"\.spacerobot-new-{os.getpid()}-{_host_tag()}-[0-9a-f]{{8}}"
    assert re.fullmatch(pattern, seen[0]), seen
