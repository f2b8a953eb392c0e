"""The error type of bad input, and the one way error messages show a user's value, in a module
that imports nothing of the package (nor anything heavy), so that the light modules (file
reading, results folders, the command line) can use them without importing the scenario schema.

:class:`InputError` is re-exported by :mod:`spacerobot.config`, its public home. :func:`shown`
is what every error message that quotes a value calls: a value is shown as its ``repr``, cut to
about :data:`SHOWN_CHARS` characters, so a tuple passed where a scenario belongs, or a 10-kB
string given as a gain, cannot fill the terminal with one line of several kilobytes; a name
from a file (a key, a dotted field) is cut by :func:`shortened`.
"""

from __future__ import annotations

import reprlib
from typing import Any

__all__ = ["SHOWN_CHARS", "InputError", "shortened", "shown"]

#: The most characters of a value that an error message shows.
SHOWN_CHARS = 200

_REPR = reprlib.Repr()  # keyword arguments need Python 3.12
_REPR.maxlevel = 3
_REPR.maxtuple = _REPR.maxlist = _REPR.maxarray = _REPR.maxdict = 8
_REPR.maxset = _REPR.maxfrozenset = _REPR.maxdeque = 8
_REPR.maxstring = _REPR.maxlong = _REPR.maxother = SHOWN_CHARS


class InputError(ValueError):
    """Bad input: the message is one line naming the field and the fix."""


def shown(value: Any) -> str:
    """``repr(value)`` for an error message, at most :data:`SHOWN_CHARS` characters.

    Containers show their first 8 items and a ``...`` (nested 3 deep), a long string or
    number keeps its start and end around a ``...``, and any other object's repr is cut in
    the middle; a repr of several lines (numpy's) is put on one. A repr that raises is shown
    as the value's type.

    Parameters
    ----------
    value : object

    Returns
    -------
    str
        The (shortened) repr: ``'k1'``, ``3.5``, ``(Scenario(robot=Pla...ame='C1'), ...)``.
    """
    try:
        text = _REPR.repr(value)
    except Exception:  # a broken __repr__ of a user's object: name its type instead
        return f"<{type(value).__name__}>"
    if "\n" in text:  # a multi-line repr (numpy's) on one line
        text = " ".join(part.strip() for part in text.splitlines())
    if len(text) <= SHOWN_CHARS:
        return text
    half = (SHOWN_CHARS - 3) // 2
    return text[:half] + "..." + text[-half:]


def shortened(text: str, limit: int = 60) -> str:
    """``text`` as it is, or its first ``limit - 3`` characters and ``...`` (a key or a dotted
    field of a file, named in an error message).

    Parameters
    ----------
    text : str
    limit : int
        The most characters returned.

    Returns
    -------
    str
    """
    return text if len(text) <= limit else text[: limit - 3] + "..."
