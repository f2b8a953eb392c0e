"""Safe printing: text from users and files reaches the terminal with its control characters
escaped, so an escape sequence in a scenario name, a path or a file cannot retitle, clear or
recolour the terminal, hide text, or split a one-line message.

:func:`printable` escapes, the way Python writes them in a string literal (``\\x1b``, ``\\n``,
``\\u2028``): control characters (C0, DEL, C1), lone surrogates (undecodable bytes of a file
name), the line and paragraph separators, and the bidirectional overrides that reorder what is
shown ("Trojan source"). :func:`echo` prints one line through it, and never fails on a stream
whose encoding cannot show a character (it is written as a backslash escape).
"""

from __future__ import annotations

import sys
import unicodedata
from typing import TextIO

__all__ = ["echo", "printable"]

_BIDI = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def _unsafe(ch: str) -> bool:
    return unicodedata.category(ch) in ("Cc", "Cs", "Zl", "Zp") or ch in _BIDI


def printable(text: object) -> str:
    """``str(text)`` with every unsafe character written as a backslash escape.

    Parameters
    ----------
    text : object
        Anything; it is converted with ``str``.

    Returns
    -------
    str
        The text, unchanged where it is safe (letters of any script, punctuation, spaces).
    """
    s = str(text)
    if s.isprintable() and not any(ch in _BIDI for ch in s):
        return s  # the common case, checked in C
    return "".join(
        ch.encode("unicode_escape", "backslashreplace").decode("ascii") if _unsafe(ch) else ch
        for ch in s
    )


def echo(text: object, *, err: bool = False, stream: TextIO | None = None) -> None:
    """Print ``text`` as one line (control characters escaped) on stdout, or stderr with ``err``.

    Parameters
    ----------
    text : object
        The line; converted with ``str``; a newline inside it is shown as ``\\n``.
    err : bool
        Print on stderr instead of stdout.
    stream : text stream, optional
        Where to print (overrides ``err``).
    """
    out = stream if stream is not None else sys.stderr if err else sys.stdout
    line = printable(text) + "\n"
    try:
        out.write(line)
    except UnicodeEncodeError:
        encoding = getattr(out, "encoding", None) or "ascii"
        out.write(line.encode(encoding, "backslashreplace").decode(encoding))
    out.flush()
