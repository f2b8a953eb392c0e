"""Reading the input files (:mod:`spacerobot._toml`): every failure to read a scenario, study or
tuning file is one line naming the file, exit code 2, nothing written, never a traceback; the
nesting depth is checked before parsing (thousands of levels used to raise ``RecursionError``).
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest
import tomli_w

from spacerobot._toml import MAX_BYTES, MAX_DEPTH, bracket_depth, read_toml, table_depth
from spacerobot.config import InputError

COMMANDS = {  # how each kind of file is read on the command line
    "scenario": lambda p, out: ["validate", p],
    "study": lambda p, out: ["study", p, "--out", out, "--workers", "1", "--no-progress"],
    "tune": lambda p, out: ["tune", p, "--out", out, "--workers", "1", "--no-progress"],
}


def _deep_array(levels: int) -> str:
    return "x = " + "[" * levels + "1" + "]" * levels + "\n"


def _deep_table(levels: int) -> str:
    return "x = " + "{a = " * levels + "1" + "}" * levels + "\n"


def _deep_dotted(levels: int) -> str:
    return "a" + ".b" * levels + " = 1\n"


# (id, bytes of the file or a callable making it, what the line must say)
BAD = [
    ("missing", None, "no such file"),
    ("folder", "mkdir", "is a folder"),
    ("fifo", "fifo", "not a regular file"),
    ("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary file (a NUL byte at offset 8)"),
    ("latin1", "name = 'caf\xe9'\n".encode("latin-1"), "byte 0xe9 on line 1"),
    ("too_large", "sparse", f"over the {MAX_BYTES // 2**20} MB limit"),
    ("malformed", b"t_final = 1.0\n\n[controller\nk1 = 3\n", "malformed TOML"),
    ("deep_arrays", _deep_array(5000).encode(), f"nested more than {MAX_DEPTH} levels"),
    ("deep_tables", _deep_table(3000).encode(), f"nested more than {MAX_DEPTH} levels"),
    ("deep_dotted", _deep_dotted(5000).encode(), "tables (dotted keys or headers) nested"),
    ("huge_integer", b"t_final = " + b"9" * 5000 + b"\n", "too many digits"),
]


def _make(tmp_path: Path, how: object) -> Path:
    path = tmp_path / "input.toml"
    if how == "mkdir":
        path.mkdir()
    elif how == "fifo":
        os.mkfifo(path)
    elif how == "sparse":
        with open(path, "wb") as fh:  # 11 MB of holes: checked by size, never read
            fh.truncate(MAX_BYTES + 2**20)
    elif isinstance(how, bytes):
        path.write_bytes(how)
    return path


@pytest.mark.parametrize("kind", sorted(COMMANDS))
@pytest.mark.parametrize("case, how, needle", BAD, ids=[b[0] for b in BAD])
def test_a_bad_file_is_one_line(case, how, needle, kind, tmp_path, cli, assert_bad_input):
    path = _make(tmp_path, how)
    keep = [] if how is None else [path.name]
    # a FIFO must not block the reader; should it, a writer comes after 60 s (no hang)
    timer = threading.Timer(60, lambda: os.close(os.open(path, os.O_WRONLY)))
    if how == "fifo":
        timer.start()
    try:
        run = cli(*COMMANDS[kind](path, tmp_path / "out"))
    finally:
        timer.cancel()
    line = assert_bad_input(run, file=path, field=None, folder=tmp_path, keep=keep)
    assert line.startswith(f"spacerobot {COMMANDS[kind](path, '')[0]}: {path}: "), line
    assert needle in line, line


def test_malformed_toml_names_its_line(tmp_path, cli, assert_bad_input):
    path = tmp_path / "s.toml"
    path.write_bytes(b"t_final = 1.0\n\n[controller\nk1 = 3\n")
    line = assert_bad_input(cli("validate", path), file=path, field=None, folder=tmp_path,
                            keep=["s.toml"])  # fmt: skip
    assert "(at line 3, column 12)" in line


def test_a_study_base_that_is_not_a_scenario_file(tmp_path, cli, assert_bad_input):
    """``base`` pointing at a folder or a binary file (used to crash)."""
    (tmp_path / "dir.toml").mkdir()
    (tmp_path / "blob.toml").write_bytes(b"\x00\x01\x02")
    for base, needle in (("dir.toml", "is a folder"), ("blob.toml", "binary file")):
        study = tmp_path / f"study-{base}"
        study.write_text(tomli_w.dumps({"base": base, "grid": {"controller.k1": [1.0]}}))
        line = assert_bad_input(
            cli("study", study, "--out", tmp_path / "out", "--no-progress"), file=study,
            field="base", folder=tmp_path, keep=["blob.toml", "dir.toml", *(
                p.name for p in tmp_path.glob("study-*"))],
        )  # fmt: skip
        assert needle in line and str(tmp_path / base) in line


def test_a_byte_order_mark_is_accepted(tmp_path, cli):
    path = tmp_path / "s.toml"
    path.write_bytes("\ufeffname = 'bom'\nt_final = 0.5\n".encode())
    run = cli("validate", path)
    assert run.rc == 0 and "valid (bom:" in run.out


# ------------------------------------------------------------------------ the depth limits


def test_the_depth_limit_is_exact():
    assert bracket_depth(_deep_array(MAX_DEPTH)) == MAX_DEPTH
    assert bracket_depth(_deep_array(MAX_DEPTH + 1)) == MAX_DEPTH + 1
    assert bracket_depth(_deep_array(10**6)) == MAX_DEPTH + 1  # stops early


def test_the_limit_applies_to_files(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(_deep_array(MAX_DEPTH - 1))  # a table (1) holding the arrays
    doc = read_toml(path, "scenario")
    assert table_depth(doc) == MAX_DEPTH
    path.write_text(_deep_array(MAX_DEPTH + 1))
    with pytest.raises(InputError, match="arrays or inline tables nested more than 64"):
        read_toml(path, "scenario")
    path.write_text(_deep_dotted(MAX_DEPTH - 1))
    assert table_depth(read_toml(path, "scenario")) == MAX_DEPTH
    path.write_text(_deep_dotted(MAX_DEPTH))
    with pytest.raises(InputError, match="dotted keys"):
        read_toml(path, "scenario")
    path.write_text("[" + ".".join(["t"] * (MAX_DEPTH + 1)) + "]\nx = 1\n")
    with pytest.raises(InputError, match="dotted keys or headers"):
        read_toml(path, "scenario")


@pytest.mark.parametrize(
    "text, depth",
    [('x = "[[[[[["\n', 0), ("x = '{{{{'\n", 0), ('x = """\n[[[[\n"""\n', 0),
     ("x = '''\n{{{{\n'''\n", 0), ("# [[[[[[[[\nx = 1\n", 0), ('x = "\\"[[[["\n', 0),
     ('"key [[[" = [1, [2]]\n', 2), ("[table]\nx = [[1], {a = [2]}]\n", 3),
     ("[[aot]]\nx = 1\n", 2), ('x = """a""""\ny = [1]\n', 1), ("x = [ # ]]]]\n 1]\n", 1)],
)  # fmt: skip
def test_brackets_in_strings_and_comments_do_not_count(text, depth):
    import tomllib

    tomllib.loads(text)  # each is valid TOML
    assert bracket_depth(text) == depth


def test_table_depth_walks_without_recursion():
    doc: dict[str, object] = {}
    node = doc
    for _ in range(100_000):
        node["a"] = {}
        node = node["a"]  # type: ignore[assignment]
    assert table_depth(doc) == MAX_DEPTH + 1
    assert table_depth({"a": [1, {"b": [[]]}], "c": 2}) == 5
    assert table_depth(3) == 0
