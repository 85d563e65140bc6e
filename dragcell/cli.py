"""``dragcell``: one command, with a subcommand per job.

Each package contributes its subcommands through a ``register(subparsers)`` function that adds
parsers whose ``func`` attribute is a handler ``func(args) -> int``.  User errors
(:class:`analysis.errors.InputError`) are printed on one line to stderr with exit status 2 and
no traceback; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from analysis.errors import InputError

#: What ``dragcell --help`` says first (plain text: argparse shows it as written).
DESCRIPTION = ("A virtual slow-drag experiment in a 2D granular cell: one command, with a "
               "subcommand per job.")


def build_parser() -> argparse.ArgumentParser:
    """Build the full argument parser, with every package's subcommands."""
    from analysis import cli as analysis_cli
    from dem_cell import cli as dem_cli
    from spring_model import cli as model_cli

    from . import demo, results_cli, sweep_cli

    parser = argparse.ArgumentParser(
        prog="dragcell", description=DESCRIPTION,
        epilog="'dragcell COMMAND --help' describes a command and its options.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo.register(sub)
    model_cli.register(sub)
    analysis_cli.register(sub)
    dem_cli.register(sub)
    importlib.import_module("dem_cell.accuracy").register(sub)
    importlib.import_module("dem_cell.rate").register(sub)
    sweep_cli.register(sub)
    results_cli.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dragcell`` console script."""
    args = build_parser().parse_args(argv)
    warnings.simplefilter("default")
    warnings.formatwarning = lambda msg, cat, *a, **k: f"dragcell: warning: {msg}\n"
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
