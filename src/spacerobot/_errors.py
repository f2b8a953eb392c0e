"""The error type of bad input, in a module that imports nothing, so that the light modules (file
reading, results folders, the command line) can raise it without importing the scenario schema.

:class:`InputError` is re-exported by :mod:`spacerobot.config`, its public home.
"""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input: the message is one line naming the field and the fix."""
