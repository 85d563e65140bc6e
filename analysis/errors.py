"""The one exception type for bad user input.

Every module raises :class:`InputError` (a ``ValueError``) for input a user can fix: a bad
parameter, an unreadable file, a malformed scene.  The command line catches exactly this type,
prints its message on one line and exits with status 2; anything else is a bug and keeps its
traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input; the message names the field, the value and what is allowed."""


def require(condition: bool, message: str) -> None:
    """Raise :class:`InputError` with ``message`` unless ``condition`` holds.

    Used instead of ``assert`` so the check survives ``python -O``.
    """
    if not condition:
        raise InputError(message)
