"""Reading the TOML input files (scenario, study, tuning) with one clear line for every failure.

:func:`read_toml` refuses, each with one line naming the file and the fix: a missing file, a
folder or other non-regular file (a FIFO would block, ``/dev/zero`` never ends), an unreadable
file, a file over :data:`MAX_BYTES` (checked before reading), bytes that are not UTF-8 text or that
contain NUL (a binary file), malformed TOML (with its line and column), a number too long to
convert, and nesting deeper than :data:`MAX_DEPTH`. The nesting of arrays and inline tables is
checked *before* parsing, by scanning the brackets and braces outside strings and comments
(:func:`bracket_depth`), because the parser recurses on them (thousands of levels raise
``RecursionError``); the nesting that dotted keys and table headers build (``a.b.c.d = 1``,
which the parser handles without recursion) is checked after parsing, without recursion, before
anything else walks the tables.
"""

from __future__ import annotations

import os
import re
import stat
import sys
import tomllib
from pathlib import Path
from typing import Any

from spacerobot._errors import InputError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "bracket_depth", "read_toml", "table_depth"]

#: Largest input file read, bytes (the largest example is a few kB).
MAX_BYTES = 10 * 2**20
#: Deepest nesting of arrays and tables accepted (the scenario schema needs 4).
MAX_DEPTH = 64

# Tokens of the bracket scan: strings (the four TOML kinds) and comments are matched whole so that
# brackets inside them do not count; what matches none of the alternatives is skipped.
_TOKENS = re.compile(
    r'"""(?:[^"\\]|\\.|"(?!""))*"""'  # multi-line basic string
    r"|'''.*?'''"  # multi-line literal string
    r'|"(?:[^"\\\n]|\\.)*"'  # basic string
    r"|'[^'\n]*'"  # literal string
    r"|#[^\n]*"  # comment
    r"|[\[\]{}]",
    re.DOTALL,
)


def bracket_depth(text: str, limit: int = MAX_DEPTH) -> int:
    """Deepest nesting of ``[ ]`` and ``{ }`` outside strings and comments, up to ``limit + 1``.

    Parameters
    ----------
    text : str
        TOML text.
    limit : int
        The scan stops as soon as the depth exceeds ``limit``.

    Returns
    -------
    int
        The deepest nesting seen, at most ``limit + 1``.
    """
    depth = deepest = 0
    for match in _TOKENS.finditer(text):
        token = match.group()
        if token == "[" or token == "{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > limit:
                    break
        elif token == "]" or token == "}":
            depth = max(depth - 1, 0)
    return deepest


def table_depth(value: Any, limit: int = MAX_DEPTH) -> int:
    """Deepest nesting of tables and arrays in parsed TOML, up to ``limit + 1`` (no recursion).

    Parameters
    ----------
    value : Any
        A parsed TOML document (dicts, lists and scalars).
    limit : int
        The walk stops as soon as the depth exceeds ``limit``.

    Returns
    -------
    int
        The number of nested containers on the deepest path (a flat table is 1).
    """
    deepest = 0
    stack = [(value, 1)]
    while stack:
        node, depth = stack.pop()
        if not isinstance(node, dict | list):
            continue
        deepest = max(deepest, depth)
        if deepest > limit:
            break
        children = node.values() if isinstance(node, dict) else node
        stack.extend((child, depth + 1) for child in children)
    return deepest


def read_toml(path: str | Path, purpose: str) -> dict[str, Any]:
    """Read and parse a TOML input file, turning every failure into one line.

    Parameters
    ----------
    path : str or Path
        The file.
    purpose : str
        What the file is for ("scenario", "study", "tuning"), used in the messages.

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    InputError
        ``PATH: what is wrong; how to fix it``, for a missing, unreadable, oversized, binary or
        malformed file, or one nested deeper than :data:`MAX_DEPTH`.
    """
    p = Path(path)
    text = _decode(p, _read_bytes(p, purpose))
    if bracket_depth(text) > MAX_DEPTH:
        raise InputError(_too_deep(p, "arrays or inline tables"))
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: malformed TOML: {exc}") from None
    except ValueError as exc:  # an integer beyond Python's conversion limit (4300 digits)
        if "digits" not in str(exc):
            raise InputError(f"{p}: malformed TOML: {exc}") from None
        raise InputError(
            f"{p}: malformed TOML: an integer has too many digits (more than "
            f"{sys.get_int_max_str_digits()}); shorten it"
        ) from None
    except RecursionError:  # not expected after the bracket scan; never a traceback
        raise InputError(_too_deep(p, "arrays or inline tables")) from None
    if table_depth(doc) > MAX_DEPTH:
        raise InputError(_too_deep(p, "tables (dotted keys or headers)"))
    return doc


def _too_deep(p: Path, what: str) -> str:
    return f"{p}: {what} nested more than {MAX_DEPTH} levels deep; flatten the file"


def _read_bytes(p: Path, purpose: str) -> bytes:
    """The file's bytes: a regular, readable file of at most MAX_BYTES, checked before reading.

    The file is opened non-blocking, so a FIFO given by mistake is refused instead of waiting
    for a writer.
    """
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise InputError(f"{p}: no such file; check the path") from None
    except IsADirectoryError:
        raise InputError(_folder(p, purpose)) from None
    except PermissionError:
        raise InputError(
            f"{p}: cannot be read (permission denied); check its permissions"
        ) from None
    except OSError as exc:
        raise InputError(f"{p}: cannot be read ({exc.strerror}); check the path") from None
    except ValueError:  # a NUL character in the path
        raise InputError(f"{p}: not a valid file name (it contains a NUL character)") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise InputError(_folder(p, purpose))
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"{p}: is not a regular file; give a {purpose} TOML file")
        if info.st_size > MAX_BYTES:
            raise InputError(_too_large(p, purpose, info.st_size))
        with os.fdopen(os.dup(fd), "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:  # EIO and the like
        raise InputError(f"{p}: cannot be read ({exc.strerror}); check the file") from None
    finally:
        os.close(fd)
    if len(data) > MAX_BYTES:  # a file that grew meanwhile
        raise InputError(_too_large(p, purpose, MAX_BYTES + 1))
    return data


def _folder(p: Path, purpose: str) -> str:
    return f"{p}: is a folder, not a {purpose} file; give the TOML file"


def _too_large(p: Path, purpose: str, size: int) -> str:
    return (
        f"{p}: is {size / 2**20:.1f} MB, over the {MAX_BYTES // 2**20} MB limit for a {purpose} "
        "file; is it the right file?"
    )


def _decode(p: Path, data: bytes) -> str:
    """UTF-8 text (a leading byte-order mark is dropped); a binary file is refused."""
    if b"\x00" in data:
        at = data.index(b"\x00")
        raise InputError(
            f"{p}: is a binary file (a NUL byte at offset {at}), not UTF-8 TOML text; "
            "give the TOML file"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(
            f"{p}: cannot be read as UTF-8 text (byte 0x{data[exc.start]:02x} on line {line}); "
            "save it as UTF-8"
        ) from None
