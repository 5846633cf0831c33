"""``evaluate controllers``: the registered controllers, their gains and a conformance check."""

from __future__ import annotations

import argparse
import dataclasses



def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("controllers", help="list the registered controllers and their default gains")
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                        help="import a module that registers controllers (repeatable)")
    parser.add_argument("--check", action="store_true", help="run the conformance checks on each controller")
    parser.set_defaults(handler=list_controllers)


def list_controllers(args: argparse.Namespace) -> int:
    from controllers.conformance import check_controller
    from controllers.registry import controller_names, gains_class, load_plugins

    load_plugins(args.plugin)
    for name in controller_names():
        gains = ", ".join(f"{f.name}={f.default}" for f in dataclasses.fields(gains_class(name)))
        verdict = ""
        if args.check:
            check_controller(name)
            verdict = "  [conformant]"
        print(f"{name}: {gains}{verdict}")
    return 0
