"""``dragcell``: one command, with a subcommand per job.

Each module of this package holds one group of subcommands and adds them through a
``register(subparsers)`` function: parsers whose ``func`` attribute is a handler
``func(args) -> int``, thin over the library packages.  User errors
(:class:`analysis.errors.InputError`) are printed on one line to stderr with exit status 2 and
no traceback; anything else is a bug and keeps its traceback.  Warnings raised while a command
runs are printed as ``dragcell: warning: MESSAGE``; importing this module changes nothing.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from importlib import metadata

from analysis.errors import InputError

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
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"dragcell: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dragcell: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `dragcell analyze ... | head`: the reader has gone
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
