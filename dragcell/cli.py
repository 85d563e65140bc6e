"""``dragcell``: one command, with a subcommand per job.

Each module of this package holds one group of subcommands and adds them through a
``register(subparsers)`` function: parsers whose ``func`` attribute is a handler
``func(args) -> int``, thin over the library packages.  User errors
(:class:`analysis.errors.InputError`, and an output the system refuses: a read-only folder, a
name that is a folder) are printed on one line to stderr with exit status 2 and no traceback;
a full disk or an I/O error (:class:`analysis.atomic.StorageError`) on one line with status 1;
anything else is a bug and keeps its traceback.  Warnings raised while a command
runs are printed as ``dragcell: warning: MESSAGE``; importing this module changes nothing.
"""

from __future__ import annotations

import argparse
import errno
import os
import re
import sys
import warnings
from importlib import metadata

from analysis.errors import InputError
from analysis.storage import StorageError, storage_error

#: What ``dragcell --help`` says first (plain text: argparse shows it as written).
DESCRIPTION = (
    "A virtual slow-drag experiment in a 2D granular cell: one command, with a subcommand per job."
)


def build_parser() -> argparse.ArgumentParser:
    """Build the full argument parser, with every package's subcommands."""
    from . import analyze, dem, demo, model, onset, results, studies, sweep

    parser = argparse.ArgumentParser(
        prog="dragcell",
        description=DESCRIPTION,
        epilog="'dragcell COMMAND --help' describes a command and its options.",
    )
    parser.add_argument(
        "--version", action="version", version=f"dragcell {metadata.version('dragcell')}"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo.register(sub)
    model.register(sub)
    analyze.register(sub)
    dem.register(sub)
    studies.register(sub)
    sweep.register(sub)
    onset.register(sub)
    results.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dragcell`` console script."""
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():  # the filter and the printer are the command's alone
        warnings.simplefilter("default")
        warnings.showwarning = show_warning
        return _run(args)


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Print a warning raised by a command as ``dragcell: warning: MESSAGE`` on stderr.

    Installed by :func:`main` for the command's run only (a :func:`warnings.showwarning`).
    """
    stream = sys.stderr if file is None else file
    try:
        stream.write(f"dragcell: warning: {message}\n")
    except (AttributeError, OSError):  # no stderr, or it has gone (as the stdlib's printer)
        pass


def _run(args: argparse.Namespace) -> int:
    swallowed: list[StorageError] = []
    previous, printer = sys.unraisablehook, sys.excepthook

    def hook(unraisable) -> None:
        # HDF5 fails some writes where h5py cannot raise (an object being freed is flushed):
        # such a failure must still fail the command, not print a traceback and go on
        found = storage_error(unraisable.exc_value, _os_path(unraisable.exc_value))
        if found is None:
            previous(unraisable)
        else:
            swallowed.append(found)

    def quiet(kind, value, tb) -> None:  # Cython prints that failure's traceback here first
        if storage_error(value, _os_path(value)) is None:
            printer(kind, value, tb)

    sys.unraisablehook, sys.excepthook = hook, quiet
    try:
        status = int(args.func(args) or 0)
        return _storage_exit(swallowed[0]) if swallowed else status
    except StorageError as exc:
        return _storage_exit(exc)
    except InputError as exc:
        print(f"dragcell: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dragcell: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `dragcell analyze ... | head`: the reader has gone
        sys.stderr.close()
        return 0
    except OSError as exc:
        found = storage_error(exc, _os_path(exc))
        if found is not None:
            return _storage_exit(found)
        if exc.errno not in _REFUSED:
            raise
        print(f"dragcell: error: {_os_path(exc)}: {os.strerror(exc.errno)}", file=sys.stderr)
        return 2
    finally:
        sys.unraisablehook, sys.excepthook = previous, printer


#: What the system says when a path given by the user cannot be written: a user error.
_REFUSED = {
    errno.EACCES,
    errno.EPERM,
    errno.EROFS,
    errno.EISDIR,
    errno.ENOTDIR,
    errno.ENOENT,
    errno.ENAMETOOLONG,
    errno.EEXIST,
}


def _os_path(exc: BaseException) -> str:
    """Return the path an OSError is about (an HDF5 error names it ``name = '...'``)."""
    if getattr(exc, "filename", None):
        return str(exc.filename)
    found = re.search(r"name = '([^']*)'", str(exc))
    return found.group(1) if found else "output"


def _storage_exit(exc: StorageError) -> int:
    """Print a storage error; leave at once if HDF5 has been writing in this process.

    After a failed write HDF5's state may be broken (a file it cannot close, a metadata entry
    it cannot flush), and its own clean-up at interpreter exit then crashes: a segmentation
    fault after the message.  Everything committed is on disk by then (fsynced), and locks
    are the kernel's, so nothing is lost by skipping that clean-up.
    """
    print(f"dragcell: error: {exc}", file=sys.stderr)
    if "h5py" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(1)
    return 1


if __name__ == "__main__":
    sys.exit(main())
