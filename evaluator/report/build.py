"""The campaign report, rebuilt from a campaign's output directory without rerunning anything."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

from evaluator.report.claims import claims_markdown, is_paper_comparison, paper_claims
from evaluator.report.estimation import estimation_markdown
from evaluator.report.figures import FigureEntry, make_figures, parse_where
from evaluator.report.results import CampaignResults, load_results
from evaluator.report.summary import summarize, summary_latex, summary_markdown
from evaluator.report.tables import format_number


def build_report(out_dir: Path, where: Sequence[str] = ()) -> None:
    """Write the report of the campaign saved in ``out_dir``; the figures show the runs with
    the ``where`` axis values (``AXIS=VALUE`` items, see :mod:`evaluator.report.figures`).

    Reads ``kpis.csv``, ``manifest.json`` and ``timeseries/``; writes ``summary.csv`` (one row
    per cell, :data:`evaluator.report.summary.SUMMARY_COLUMNS`), ``summary.md`` and
    ``summary.tex`` (the comparison tables; for a paper comparison ``summary.md`` also answers
    the paper's claims), ``figures/*.png`` and ``*.pdf`` and ``report.md`` (tables, the state
    estimation's errors (:mod:`evaluator.report.estimation`), figures, the claims, and the figures
    skipped for want of data). Each file is replaced atomically.

    Raises
    ------
    ReportError
        When the directory is not a readable campaign output (see
        :func:`evaluator.report.results.load_results`).
    """
    out_dir = Path(out_dir)
    results = load_results(out_dir)
    chosen = parse_where(where, results)
    summary = summarize(results)
    claims = claims_markdown(results, paper_claims(results)) if is_paper_comparison(results) else ""
    tables = summary_markdown(results, summary)
    figures = make_figures(results, summary, out_dir, chosen)
    _write(out_dir / "summary.csv", summary.to_csv(index=False))
    _write(out_dir / "summary.md", f"# Summary of campaign {results.name}\n\n{tables}\n{claims}")
    _write(out_dir / "summary.tex", summary_latex(results, summary))
    _write(out_dir / "report.md", _report(results, tables, figures, claims, chosen))


def _write(path: Path, text: str) -> None:
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text, encoding="utf-8")
    os.replace(partial, path)


def _report(results: CampaignResults, tables: str, figures: list[FigureEntry], claims: str,
            where: Mapping[str, str]) -> str:
    manifest = results.manifest
    runs = results.runs
    versions = manifest["versions"]
    versions_text = (", ".join(f"{name} {version}" for name, version in versions.items())
                     if isinstance(versions, dict) else str(versions))
    parts = [
        f"# Report of campaign {results.name}\n",
        f"- Campaign hash: `{manifest['campaign_hash']}`",
        f"- Runs: {len(runs)}, {int((runs['status'] == 'ok').sum())} ended ok; started {manifest['start']}, "
        f"ended {manifest['end'] or 'not recorded (campaign unfinished?)'}",
        f"- Versions: {versions_text}",
        f"- KPI settings: lateral bound {format_number(results.lateral_bound)} m, chattering cut-off "
        f"{format_number(results.chattering_cutoff)} Hz (all in manifest.json)",
        "- Files: kpis.csv (every run), summary.csv (every cell and KPI: mean, 95 % CI half-width, "
        "finite count, ratio to nominal), summary.md, summary.tex, figures/, timeseries/\n",
        tables,
        estimation_markdown(results),
        "## Figures\n",
    ]
    if where:
        parts.append(f"Figures drawn for {', '.join(f'{axis}={value}' for axis, value in where.items())} "
                     f"(`evaluate report --where`).\n")
    for entry in figures:
        if entry.path is not None:
            parts += [f"### {entry.title}\n", f"![{entry.title}]({entry.path})\n",
                      f"{entry.caption} PDF: [{entry.pdf}]({entry.pdf}).\n"]
    skipped = [entry for entry in figures if entry.path is None]
    if skipped:
        parts += ["Figures not drawn, for want of data:\n",
                  "".join(f"- {entry.title}: {entry.caption}\n" for entry in skipped)]
    if claims:
        parts.append(claims)
    if results.missing_kpis:
        parts += ["## Notes\n", f"kpis.csv has no column {', '.join(results.missing_kpis)}; "
                                "these KPIs are n/a throughout.\n"]
    return "\n".join(parts)
