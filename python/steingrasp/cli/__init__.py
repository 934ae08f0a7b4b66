"""The ``steingrasp`` command line: ``plan`` grasps on a cloud file, render ``views`` of a mesh,
``evaluate`` grasps in MuJoCo, generate ``data``, ``train`` the model, run an ``experiment``.

One module per command family, each with its ``add_*_parser``; errors are one line on stderr
and a non-zero exit status; ``--debug`` shows the traceback. Heavy imports happen inside the
commands so that ``--help`` is instant.
"""

from __future__ import annotations

import argparse
import sys

from .codes import (
    EXIT_CODES,
    EXIT_ERROR,
    EXIT_INTERRUPTED,
    EXIT_NO_FREE_GRASP,
    EXIT_OK,
    EXIT_USAGE,
)
from .datasets import add_data_parser
from .experiments import QUICK, _bundled_groups, add_experiment_parser
from .plan import add_plan_parser
from .simulate import add_evaluate_parser, add_views_parser
from .train import add_ebm_parser, add_train_parser


def _version() -> str:
    """The installed package's version (the core's when the metadata is missing)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("steingrasp")
    except PackageNotFoundError:
        from .. import _core

        return _core.__version__


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``steingrasp``."""
    p = argparse.ArgumentParser(
        prog="steingrasp",
        description="Grasp planning from a single partial point cloud (Stein ICP).",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    p.add_argument("--version", action="version", version=f"steingrasp {_version()}")
    sub = p.add_subparsers(dest="command", required=True)

    for add in (
        add_plan_parser,
        add_views_parser,
        add_evaluate_parser,
        add_data_parser,
        add_train_parser,
        add_ebm_parser,
        add_experiment_parser,
    ):
        add(sub)
    _complete_help(p)
    return p


#: Help of the options that are self-explanatory by name but still deserve a line.
_HELP = {
    "--seed": "seed of every random draw",
    "--table-z": "height of the table plane, m",
    "--executor": "where the tasks run: a local process pool or Ray",
    "--iterations": "SVGD iterations",
    "--particles": "particles per preshape",
    "--quiet": "print nothing but errors",
    "--epochs": "training epochs",
    "--batch": "pairs per batch",
    "--lr": "Adam learning rate",
    "--weight-decay": "Adam weight decay",
    "--gripper": "gripper name or gripper.json",
    "--resolution": "grid points per axis",
    "--seeds": "plans per group (the naive grasp runs once)",
    "--output": "file or folder to write",
    "run": "an experiment run folder",
}


def _complete_help(parser: argparse.ArgumentParser) -> None:
    """Every option gets a help line, and its default is shown where the help does not say it."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _complete_help(sub)
            continue
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        names = [*action.option_strings, action.dest]
        if not action.help:
            action.help = next((_HELP[n] for n in names if n in _HELP), None)
        # `is`, not `in`: a default of 0 equals False but is worth showing.
        hidden = any(action.default is v for v in (None, False, argparse.SUPPRESS))
        shown = not hidden and action.option_strings
        if action.help and shown and "default" not in action.help:
            action.help += " (default: %(default)s)"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``steingrasp`` command."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("steingrasp: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:  # one clear line for the user; --debug shows the rest
        if args.debug:
            raise
        from ..extras import install_hint, missing_extra

        if missing_extra(e):
            print(f"steingrasp: {install_hint(e)}", file=sys.stderr)
            return EXIT_ERROR
        kind = "error" if isinstance(e, (ValueError, OSError)) else type(e).__name__
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        print(f"steingrasp: {kind}: {msg}", file=sys.stderr)
        return EXIT_ERROR


__all__ = [
    "EXIT_CODES",
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_NO_FREE_GRASP",
    "EXIT_OK",
    "EXIT_USAGE",
    "QUICK",
    "_bundled_groups",
    "build_parser",
    "main",
]
