"""``evaluate controllers``: the registered controllers, their gains and a conformance check."""

from __future__ import annotations

import argparse
import dataclasses


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("controllers", help="list the registered controllers, their gains and metadata")
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE",
                        help="import a module or a .py file that registers controllers (repeatable)")
    parser.add_argument("--check", action="store_true", help="run the conformance checks on each controller")
    parser.set_defaults(handler=list_controllers)


def describe(name: str) -> list[str]:
    """The lines ``evaluate controllers`` prints for controller ``name``: its name, whether it
    uses its model of the car and declares a preview, then one line per gain with default,
    unit and meaning (from :func:`controllers.base.gain`; blank when a plug-in gives none)."""
    from controllers.base import uses_model
    from controllers.registry import controller_class, gains_class

    cls = controller_class(name)
    traits = ["uses its model of the car" if uses_model(cls) else "model-free"]
    if getattr(cls, "preview_distances", None) is not None:
        traits.append("preview")
    lines = [f"{name} ({', '.join(traits)})"]
    for field in dataclasses.fields(gains_class(name)):
        unit = field.metadata.get("unit", "")
        meaning = field.metadata.get("meaning", "")
        lines.append(f"  {field.name} = {field.default!r}{f' [{unit}]' if unit else ''}  {meaning}".rstrip())
    return lines


def list_controllers(args: argparse.Namespace) -> int:
    from controllers.conformance import check_controller
    from controllers.registry import controller_names, load_plugins

    load_plugins(args.plugin)
    for name in controller_names():
        lines = describe(name)
        if args.check:
            check_controller(name)
            lines[0] += "  [conformant]"
        print("\n".join(lines))
    return 0
