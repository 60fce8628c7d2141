"""The ``spacebot`` command line: one module per command (``compare``, ``trial``, ``view``, ``stability``,
``sweep``, ``robots``, ``report``, ``bench``), the options and the output they share in ``_options``,
``_output`` and ``_run``."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from spacebot.apps.cli._options import config_from
from spacebot.apps.cli._output import ClosedPipeTolerantStdout, warn
from spacebot.apps.cli._run import partial_log_path, real_time_factor_text, tracked_names, viewer_host_warning
from spacebot.apps.cli.compare import parse_controllers
from spacebot.apps.command import run_command
from spacebot.run_folder import check_output_folder

COMMANDS: tuple[str, ...] = ("compare", "trial", "view", "stability", "sweep", "robots", "report", "bench")
"""The command modules of this package, in the order ``spacebot --help`` lists them; each ``add_command(sub)``
adds its command (``sweep`` adds ``sweep-plot`` too)."""

_config_from = config_from
"""The trial config of a parsed command line (:func:`spacebot.apps.cli._options.config_from`), by its former name."""


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``spacebot``: --version and one subcommand per module of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="spacebot",
        description="Simulate and control a free-flying space robot with a flexible appendage "
        "(virtual joint model). Start with `spacebot compare`: the paper's experiment (i) vs. (ii).",
    )
    from spacebot._version import __version__

    parser.add_argument("--version", action="version", version=f"spacebot {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``spacebot`` command; returns the exit status (:func:`spacebot.apps.command.run_command`: 0 ok,
    2 a bad input or output, 130 Ctrl-C, 143 SIGTERM)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    stdout = sys.stdout
    tolerant = ClosedPipeTolerantStdout(stdout)
    sys.stdout = tolerant
    try:
        return run_command(lambda: args.func(args))
    finally:
        sys.stdout = stdout
        real = sys.__stdout__
        if tolerant.broken and real is not None and stdout is real:
            # the interpreter flushes stdout once more at exit: point it at /dev/null, not the closed pipe
            os.dup2(os.open(os.devnull, os.O_WRONLY), real.fileno())


__all__ = [
    "COMMANDS",
    "build_parser",
    "check_output_folder",
    "config_from",
    "main",
    "parse_controllers",
    "partial_log_path",
    "real_time_factor_text",
    "tracked_names",
    "viewer_host_warning",
    "warn",
]
