"""``evaluate envelope CAMPAIGN.yaml``: the operating envelope of every cell of a campaign."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evaluator.exit_codes import ExitCode, interrupted
from evaluator.resources import campaign_file


def register(subparsers: argparse._SubParsersAction) -> None:
    from evaluator.campaign.cli import RESULTS_ROOT, jobs_option

    envelope = subparsers.add_parser(
        "envelope", help="find where runs stop passing: the boundary of the campaign's search: value per cell",
        description="For every cell of the campaign's other axes, scan the search: value from low to high, then "
                    "bisect the change of outcome to the tolerance; write envelope.csv and figures. Its runs are "
                    "ordinary runs of the output folder: the same command resumes.")
    envelope.add_argument("campaign", type=Path, help="campaign file (YAML) with a search: key, or the name of a "
                                                      "shipped one (envelopes)")
    envelope.add_argument("--out", type=Path, metavar="DIR", help=f"output directory (default {RESULTS_ROOT}/<campaign name>)")
    envelope.add_argument("--jobs", type=jobs_option, metavar="N",
                          help="worker processes (default: the campaign's, else all cores)")
    envelope.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this scheduler")
    envelope.add_argument("--retry-errors", action="store_true", help="run again the recorded runs with status error")
    envelope.add_argument("--debug", action="store_true", help="print the full traceback of every run with status error")
    envelope.set_defaults(handler=envelope_command)


def envelope_command(args: argparse.Namespace) -> int:
    from evaluator.campaign.cli import default_out_dir, summarise
    from evaluator.campaign.runner import run_campaign
    from evaluator.campaign.schema import load_campaign
    from evaluator.envelope.envelope import ENVELOPE_FILE, Envelope, RecordedRows, write_envelope
    from evaluator.errors import ConfigError

    file = campaign_file(args.campaign)
    campaign = load_campaign(file)
    if campaign.search is None:
        raise ConfigError(f"{file}: search: missing; allowed: search: {{axis, low, high, tolerance}} (evaluate "
                          f"envelope searches that value; evaluate campaign runs a campaign without it)")
    envelope = Envelope(campaign)
    out_dir = args.out or default_out_dir(campaign)
    outcome = run_campaign(campaign, envelope.scan_runs(), out_dir, jobs=args.jobs, scheduler=args.scheduler,
                           retry_errors=args.retry_errors, progress=sys.stderr.isatty(), more=envelope.next_runs)
    if outcome.interrupted is not None:
        print(f"interrupted: {outcome.recorded} runs recorded; run the same command again to resume", file=sys.stderr)
        return interrupted(outcome.interrupted)
    summarise(campaign, outcome, out_dir, args.debug)
    results = envelope.results(RecordedRows(out_dir))
    frame = write_envelope(out_dir, envelope, results)
    from evaluator.report.envelope import envelope_figures  # matplotlib is loaded only for figures

    speeds = {choice.name: choice.profile.speed for choice in campaign.axes.speed_profile
              if choice.profile is not None and choice.profile.type == "constant"}
    figures = envelope_figures(frame, campaign.search, Path(out_dir), speeds)
    print(frame.to_string(index=False), file=sys.stderr)
    print(f"envelope: {Path(out_dir) / ENVELOPE_FILE}; figures: {', '.join(str(path) for path in figures)}",
          file=sys.stderr)
    return ExitCode.RUN_ERRORS if outcome.failed else ExitCode.OK
