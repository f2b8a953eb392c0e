"""Error messages show a user's value through one helper, :func:`spacerobot._errors.shown`,
which caps it at about 200 characters (issue 19: a tuple passed to ``sr.simulate`` gave an
error of several kilobytes on one line).

The helper is tested on values of every kind; a check of the source (with :mod:`ast`) finds
every ``repr`` of a value in the package, as ``{value!r}`` in an f-string or ``repr(value)``,
and fails unless it goes through the helper or is listed below as no error message.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot._errors import SHOWN_CHARS, shown

SRC = Path(sr.__file__).parent

#: (file, text of the line) of the reprs that are not error messages: texts of the schema, of
#: a callable's description in a scenario's record, and the CSV writer's numbers (Python's
#: shortest round-trip form, as pandas writes them).
NOT_ERRORS = {
    ("outputs.py", "repr(field.get_default(call_default_factory=True))"),
    ("outputs.py", 'lines += [",".join("" if v != v else repr(v) for v in row) for row in table]'),
    ("disturbances.py", 'getattr(self.fn, "__qualname__", repr(self.fn))'),
    ("references.py", 'getattr(self.fn, "__qualname__", repr(self.fn))'),
}


def _reprs(path: Path) -> list[str]:
    """``line: text`` of each ``!r`` conversion and ``repr(...)`` call in a file."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    found = []
    for node in ast.walk(ast.parse(text)):
        is_r = isinstance(node, ast.FormattedValue) and node.conversion == ord("r")
        is_call = (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "repr"
        )
        if is_r or is_call:
            line = lines[node.lineno - 1]
            rel = path.relative_to(SRC).as_posix()
            if not any(rel == f and t in line for f, t in NOT_ERRORS):
                found.append(f"{rel}:{node.lineno}: {line.strip()}")
    return found


def _files() -> list[object]:
    out: list[object] = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        if rel == "_errors.py":
            continue
        out.append(pytest.param(path, id=rel))
    return out


@pytest.mark.parametrize("path", _files())
def test_no_value_is_shown_without_the_helper(path: Path) -> None:
    found = _reprs(path)
    assert not found, "show values with spacerobot._errors.shown:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "value",
    [
        "k" * 10_000,
        list(range(100_000)),
        tuple(float(i) for i in range(1000)),
        {f"key{i}": i for i in range(1000)},
        np.arange(100_000.0),
        np.arange(100_000.0).reshape(1000, 100),
        10**1000,
        [[[[["deep"] * 100] * 100] * 100]],
    ],
    ids=["string", "list", "tuple", "dict", "array", "matrix", "integer", "nested"],
)
def test_shown_caps_a_value(value: object) -> None:
    text = shown(value)
    assert len(text) <= SHOWN_CHARS and "\n" not in text and "..." in text, text


def test_shown_keeps_a_short_value_as_its_repr() -> None:
    for value in (3.5, np.int64(3), "k1", (1.0, 2.0, 3.0), None, True, {"a": [1, 2]}):
        assert shown(value) == repr(value)


def test_shown_survives_a_broken_repr() -> None:
    class Broken:
        def __repr__(self) -> str:
            raise RuntimeError("no repr")

    assert shown(Broken()).startswith("<Broken")
    assert shown(10**5000) == "<int>"  # past Python's 4300 digits, repr raises
