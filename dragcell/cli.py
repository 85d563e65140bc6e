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

from analysis.atomic import StorageError, storage_error
from analysis.errors import InputError

#: What ``dragcell --help`` says first (plain text: argparse shows it as written).
DESCRIPTION = (
    "A virtual slow-drag experiment in a 2D granular cell: one command, with a subcommand per job."
)


def build_parser() -> argparse.ArgumentParser:
    """Build the full argument parser, with every package's subcommands."""
    from . import analyze, dem, demo, model, results, studies, sweep

    parser = argparse.ArgumentParser(
        prog="dragcell",
        description=DESCRIPTION,
        epilog="'dragcell COMMAND --help' describes a command and its options.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo.register(sub)
    model.register(sub)
    analyze.register(sub)
    dem.register(sub)
    studies.register(sub)
    sweep.register(sub)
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
    try:
        return int(args.func(args) or 0)
    except StorageError as exc:
        return _storage_exit(exc)
    except InputError as exc:
        print(f"dragcell: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        found = storage_error(exc, _os_path(exc))
        if found is not None:
            return _storage_exit(found)
        if getattr(exc, "errno", None) not in _REFUSED:
            raise
        print(f"dragcell: error: {_os_path(exc)}: {os.strerror(exc.errno)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dragcell: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `dragcell analyze ... | head`: the reader has gone
        sys.stderr.close()
        return 0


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


def _os_path(exc: OSError) -> str:
    """Return the path an OSError is about (an HDF5 error names it ``name = '...'``)."""
    if exc.filename:
        return str(exc.filename)
    found = re.search(r"name = '([^']*)'", str(exc))
    return found.group(1) if found else "output"


def _storage_exit(exc: StorageError) -> int:
    """Print a storage error; leave at once if HDF5 still holds a file it failed to write.

    After a failed write HDF5 cannot close the file, and its own clean-up at interpreter exit
    then crashes (a segmentation fault after the message).  Everything committed is on disk
    by then, so nothing is lost by skipping that clean-up.
    """
    import h5py

    print(f"dragcell: error: {exc}", file=sys.stderr)
    if h5py.h5f.get_obj_count(h5py.h5f.OBJ_ALL, h5py.h5f.OBJ_FILE):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(1)
    return 1


if __name__ == "__main__":
    sys.exit(main())
