"""What a full disk or an I/O error becomes: one line naming the path and the free space.

A write refused by the storage (``ENOSPC``, ``EDQUOT``, ``EIO``, ``EFBIG``) is no bug and no bad
input: :func:`storage_error` turns it into a :class:`StorageError`, whose message names the path,
the free space in its folder and, where the writer knows it, the space still needed;
:func:`disk_errors` does so for a block of writes, including the failures HDF5 cannot raise.
:func:`synced` runs a step after a file was published, where an error must not be reported as
a failure to write it.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError

#: ``errno`` values that mean the storage failed, not the input: full disk, quota, I/O error.
STORAGE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG})


class StorageError(InputError):
    """The disk refused a write (full, over quota, I/O error); what was committed is safe.

    The command line prints it on one line and exits with status 1 (the machine, not the
    input, is at fault).
    """


def synced(step, path, what: str) -> None:
    """Run ``step``, a tidying or syncing step after ``path`` was published; warn if it fails.

    The file is complete and has its name by then: an error here must not be reported as a
    failure to write it.  The warning says what failed (the name's durability against a power
    cut, or leftovers to tidy) and that the disk reported an error.
    """
    try:
        step()
    except OSError as exc:
        warnings.warn(
            f"{path}: complete and published, but {what} failed ({exc.strerror or exc}); "
            "the file is whole, check the disk (an I/O error may mean it is failing)",
            stacklevel=2,
        )


def storage_error(exc: BaseException, path, *, need: float | None = None, advice: str = ""):
    """Return the one-line :class:`StorageError` for ``exc`` if the disk caused it, else None.

    ``exc`` is an ``OSError`` or an HDF5 error (h5py raises ``OSError`` or ``RuntimeError``
    whose text carries ``errno = N``); ``need`` is the space [bytes] the write still needs.
    """
    code = getattr(exc, "errno", None)
    if code not in STORAGE_ERRNOS:
        found = re.search(r"errno = (\d+)", str(exc))
        code = int(found.group(1)) if found else code
    if code not in STORAGE_ERRNOS:
        return None
    folder = Path(path).resolve().parent
    try:
        free = f"{_mb(shutil.disk_usage(folder).free)} free in {folder}"
    except OSError:
        free = f"free space in {folder} unknown"
    needed = f"; it needs about {_mb(need)} more" if need else ""
    return StorageError(f"{path}: {os.strerror(code).lower()} ({free}{needed}){advice}")


@contextmanager
def disk_errors(path, *, need=lambda: None, advice: str = "") -> Iterator[None]:
    """Turn a full disk or an I/O error inside the block into one :class:`StorageError`.

    ``need()`` estimates the space [bytes] still needed, ``advice`` ends the message.  HDF5
    also fails writes where h5py cannot raise (freeing an object flushes it; h5py reports that
    to :func:`sys.unraisablehook` and goes on): the hook is watched meanwhile, and such a
    failure raises when the block ends.
    """
    caught: list[BaseException] = []
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        if storage_error(unraisable.exc_value, path) is not None:
            caught.append(unraisable.exc_value)
        else:
            previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    except (OSError, RuntimeError) as exc:
        if storage_error(exc, path) is None:
            raise
        caught.insert(0, exc)
    finally:
        sys.unraisablehook = previous
    if caught:
        raise storage_error(caught[0], path, need=need(), advice=advice) from None


def _mb(size: float) -> str:
    return f"{size / 1e9:.3g} GB" if size >= 1e9 else f"{size / 1e6:.3g} MB"
