"""The ``evaluate`` command.

``evaluate CAMPAIGN.yaml [--out DIR] [--jobs N]`` runs a campaign; the other sub-commands
come from the modules in ``COMMAND_MODULES``, each with a ``register(subparsers)`` function
that adds its parsers with ``set_defaults(handler=...)``. A handler returns the exit code
(the table is in :mod:`evaluator.exit_codes`). User errors
(:class:`evaluator.errors.EvaluatorError`) print one line and exit with code 2; a file that
cannot be written (:class:`evaluator.files.WriteError`) one line and code 4.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from evaluator.errors import EvaluatorError
from evaluator.exit_codes import ExitCode
from evaluator.files import WriteError

COMMAND_MODULES = (
    "evaluator.demo",
    "evaluator.controllers_cli",
    "evaluator.cosim.cli",
    "evaluator.analysis.cli",
    "evaluator.scenario.cli",
    "evaluator.campaign.cli",
    "evaluator.envelope.cli",
    "evaluator.plot_cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="evaluate",
        description="lateval: test bench for lateral (steering) controllers on SUMO roads.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0].endswith((".yaml", ".yml")):
        argv = ["campaign", *argv]
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "handler", None) is None:
        parser.print_help()
        return ExitCode.BAD_INPUT
    try:
        return int(args.handler(args) or 0)
    except EvaluatorError as error:
        print(f"error: {error}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    except WriteError as error:
        print(f"error: {error}", file=sys.stderr)
        return ExitCode.WRITE_ERROR
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return ExitCode.SIGINT


if __name__ == "__main__":
    sys.exit(main())
