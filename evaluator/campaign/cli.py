"""``evaluate campaign`` (also ``evaluate CAMPAIGN.yaml``), ``schema``, ``validate``, ``report``, ``export``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from evaluator.exit_codes import ExitCode, interrupted
from evaluator.resources import campaign_file

if TYPE_CHECKING:
    from evaluator.campaign.runner import Outcome
    from evaluator.campaign.campaign import Campaign

RESULTS_ROOT = Path("results")
"""Parent of the default output directory ``results/<campaign name>`` (relative to the
working directory)."""
ERRORS_LISTED = 5
"""How many failed runs the end-of-campaign summary names."""


def jobs_option(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("campaign", help="run a campaign file (the same as `evaluate CAMPAIGN.yaml`)",
                                description="Run the runs of a campaign that the output directory has no record "
                                            "of, then write the report.")
    run.add_argument("campaign", type=Path, help="campaign file (YAML), or the name of a shipped campaign (quick, "
                                                 "paper_comparison, friction_speed)")
    run.add_argument("--out", type=Path, metavar="DIR", help=f"output directory (default {RESULTS_ROOT}/<campaign name>)")
    run.add_argument("--jobs", type=jobs_option, metavar="N", help="worker processes (default: the campaign's, else all cores)")
    run.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this scheduler")
    run.add_argument("--retry-errors", action="store_true", help="run again the recorded runs with status error")
    run.add_argument("--no-report", action="store_true", help="skip the report (tables, figures, report.md)")
    run.add_argument("--fail-fast", action="store_true", help="stop after the first run with status error")
    run.add_argument("--debug", action="store_true", help="print the full traceback of every run with status error")
    run.add_argument("--junit", type=Path, metavar="FILE",
                     help="write a JUnit XML report: one test case per run, failing on its status or criteria")
    run.set_defaults(handler=campaign_command)
    schema = subparsers.add_parser("schema", help="write the JSON schema of campaign files (for editors)")
    schema.add_argument("--out", type=Path, metavar="FILE", help="file to write (default: standard output)")
    schema.set_defaults(handler=schema_command)
    validate = subparsers.add_parser("validate", help="check a campaign file and count its runs")
    validate.add_argument("campaign", type=Path, help="campaign file (YAML) or the name of a shipped campaign")
    validate.set_defaults(handler=validate_command)
    report = subparsers.add_parser("report", help="rebuild the tables, figures and report.md of an output directory")
    report.add_argument("out_dir", type=Path)
    report.add_argument("--where", action="append", default=[], metavar="AXIS=VALUE",
                        help="draw the figures for this axis value only (repeatable; default: every swept "
                             "friction and speed profile, other axes at their reference value)")
    report.set_defaults(handler=report_command)
    export = subparsers.add_parser("export", help="write the time series of an output directory in another format",
                                   description="Write every time series of an output directory as CSV "
                                               "(DIR/csv/<run_id>.csv unless --out), full precision.")
    export.add_argument("out_dir", type=Path, metavar="DIR")
    export.add_argument("--csv", action="store_true", required=True, help="as CSV (the one format offered)")
    export.add_argument("--out", type=Path, metavar="FOLDER", help="where to write (default DIR/csv)")
    export.set_defaults(handler=export_command)


def default_out_dir(campaign: Campaign) -> Path:
    """``results/<campaign name>``."""
    return RESULTS_ROOT / campaign.name


def campaign_command(args: argparse.Namespace) -> int:
    from evaluator.campaign.expand import expand
    from evaluator.campaign.runner import run_campaign
    from evaluator.campaign.schema import load_campaign
    from evaluator.errors import ConfigError

    campaign = load_campaign(campaign_file(args.campaign))
    if campaign.search is not None:
        raise ConfigError(f"{campaign.file}: search: only evaluate envelope searches a value; allowed: evaluate "
                          f"envelope {args.campaign}, or a campaign without search: and pass:")
    specs = expand(campaign)
    out_dir = args.out or default_out_dir(campaign)
    outcome = run_campaign(campaign, specs, out_dir, jobs=args.jobs, scheduler=args.scheduler,
                           retry_errors=args.retry_errors, progress=sys.stderr.isatty(), fail_fast=args.fail_fast)
    if outcome.interrupted is not None:
        print(f"interrupted: {outcome.recorded} of {outcome.total} runs recorded; run the same command again "
              f"to resume", file=sys.stderr)
        return interrupted(outcome.interrupted)
    summarise(campaign, outcome, out_dir, args.debug)
    if outcome.stopped:
        print(f"stopped at the first error (--fail-fast): {outcome.recorded} of {outcome.total} runs recorded",
              file=sys.stderr)
    elif not args.no_report and outcome.remaining == 0:
        _build_report(out_dir)
    if outcome.remaining == 0 and not outcome.stopped and (campaign.criteria or args.junit):
        from evaluator.campaign.junit import judge_campaign

        if judge_campaign(campaign.name, campaign.criteria, out_dir, args.junit) and campaign.criteria \
                and not outcome.failed:
            return ExitCode.CRITERIA_FAILED
    return ExitCode.RUN_ERRORS if outcome.failed else ExitCode.OK


def summarise(campaign: Campaign, outcome: Outcome, out_dir: Path, debug: bool) -> None:
    """The end-of-campaign lines on stderr: counts, then the failed runs (with ``debug``
    every one with its traceback, else the first few)."""
    counts = ", ".join(f"{status} {count}" for status, count in outcome.status_counts.items())
    rerun = f", {outcome.invalid} rerun for a damaged record or time series" if outcome.invalid else ""
    print(f"{campaign.name}: {outcome.total} runs, {outcome.executed} run now, {outcome.resumed} already done"
          f"{rerun}{'; ' + counts if counts else ''} -> {out_dir}", file=sys.stderr)
    listed = outcome.failed if debug else outcome.failed[:ERRORS_LISTED]
    for run_id, message, trace in listed:
        print(f"error in run {run_id}: {message}", file=sys.stderr)
        if debug:
            print(trace.rstrip() if trace else "(no traceback: the run's worker process ended)", file=sys.stderr)
    if len(outcome.failed) > len(listed):
        print(f"... and {len(outcome.failed) - len(listed)} more errors (status error in kpis.csv; tracebacks "
              f"with --debug)", file=sys.stderr)


def _build_report(out_dir: Path, where: tuple[str, ...] = ()) -> None:
    from evaluator.report import build_report  # matplotlib is loaded only for reports

    build_report(out_dir, where)
    print(f"report: {out_dir / 'report.md'}", file=sys.stderr)


def schema_command(args: argparse.Namespace) -> int:
    from evaluator.campaign.schema import campaign_schema
    from evaluator.files import write_atomic

    text = json.dumps(campaign_schema(), indent=2) + "\n"
    if args.out is None:
        sys.stdout.write(text)
    else:
        write_atomic(args.out, text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def validate_command(args: argparse.Namespace) -> int:
    from evaluator.campaign.expand import campaign_hash, expand
    from evaluator.campaign.axes import CASE_KEYS
    from evaluator.campaign.schema import load_campaign

    campaign = load_campaign(campaign_file(args.campaign))
    specs = expand(campaign)
    sizes = " x ".join(f"{len(getattr(campaign.axes, axis))} {axis}" for axis in CASE_KEYS
                       if len(getattr(campaign.axes, axis)) > 1)
    origin = "explicit cases" if campaign.cases is not None else (sizes or "a single case")
    if campaign.search is not None:
        from evaluator.envelope.bisection import runs_needed

        search = campaign.search
        print(f"{args.campaign}: envelope {campaign.name!r} is valid: {len(specs)} cells ({origin}), each a scan of "
              f"{search.points} values of {search.axis} from {search.low:g} to {search.high:g} and bisection to "
              f"{search.tolerance:g}: about {runs_needed(search)} runs a cell (for evaluate envelope)")
        return 0
    print(f"{args.campaign}: campaign {campaign.name!r} is valid: {len(specs)} runs ({origin}; "
          f"{len(campaign.exclude)} exclude rules, {len(campaign.include)} include cases), "
          f"hash {campaign_hash(specs)[:12]}")
    return 0


def report_command(args: argparse.Namespace) -> int:
    from evaluator.campaign.store import rebuild_kpis

    rebuild_kpis(args.out_dir)
    _build_report(args.out_dir, tuple(args.where))
    return ExitCode.OK


def export_command(args: argparse.Namespace) -> int:
    from evaluator.campaign.export import export_csv

    target = args.out or args.out_dir / "csv"
    count = export_csv(args.out_dir, target)
    print(f"wrote {count} time series as CSV to {target}", file=sys.stderr)
    return ExitCode.OK
