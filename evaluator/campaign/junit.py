"""A campaign's runs judged for CI: the verdict line after the runs and the JUnit XML report
(``evaluate campaign ... --junit FILE``), the format CI servers (GitLab, Jenkins, GitHub test
reporters) read.

One ``<testsuite>`` named after the campaign; one ``<testcase>`` per run, ``classname`` the
campaign and scenario, ``name`` the run's values of the axes the campaign sweeps (and its seed
when several), ``time`` its wall time [s]. A run that fails (status not ``ok``, or a violated
criterion, :mod:`evaluator.campaign.criteria`) holds one ``<failure>`` whose ``message`` names
the status or the violated criteria.
"""

from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pandas as pd

from evaluator.campaign.criteria import Criterion, as_float, read_kpis, run_failures
from evaluator.files import write_atomic

AXIS_COLUMNS = ("scenario", "controller", "vehicle", "plant", "friction", "mu_known", "speed_profile",
                "model_error", "sensing", "seed")
"""The ``kpis.csv`` columns a test case may be named by, in that order."""


def case_name(row: pd.Series, varying: tuple[str, ...]) -> str:
    """``controller=smc, seed=0``: the run's values of the ``varying`` axes (the run id when none)."""
    return ", ".join(f"{axis}={row[axis]}" for axis in varying) or str(row["run_id"])


def junit_xml(campaign: str, kpis: pd.DataFrame, criteria: tuple[Criterion, ...]) -> tuple[str, int]:
    """The JUnit XML text of the runs in ``kpis`` (the rows of ``kpis.csv`` as text,
    :func:`evaluator.campaign.criteria.read_kpis`) and the number of failed test cases."""
    varying = tuple(axis for axis in AXIS_COLUMNS if axis != "scenario" and kpis[axis].nunique() > 1)
    suite = ElementTree.Element("testsuite", name=campaign, tests=str(len(kpis)))
    failed, total_time = 0, 0.0
    for _, row in kpis.iterrows():
        wall = as_float(row.get("wall_time", ""))
        wall = wall if math.isfinite(wall) else 0.0
        total_time += wall
        case = ElementTree.SubElement(suite, "testcase", classname=f"{campaign}.{row['scenario']}",
                                      name=case_name(row, varying), time=f"{wall:.3f}")
        ElementTree.SubElement(ElementTree.SubElement(case, "properties"), "property", name="run_id",
                               value=str(row["run_id"]))
        failures = run_failures(row, criteria)
        if failures:
            failed += 1
            failure = ElementTree.SubElement(case, "failure", message="; ".join(failures),
                                             type="status" if row["status"] != "ok" else "criteria")
            failure.text = "\n".join(failures)
    suite.set("failures", str(failed))
    suite.set("errors", "0")
    suite.set("time", f"{total_time:.3f}")
    ElementTree.indent(suite)
    return ElementTree.tostring(suite, encoding="unicode", xml_declaration=True) + "\n", failed


def write_junit(path: Path, campaign: str, kpis: pd.DataFrame, criteria: tuple[Criterion, ...]) -> int:
    """Write the JUnit report to ``path`` (atomically); the number of failed test cases."""
    text, failed = junit_xml(campaign, kpis, criteria)
    write_atomic(Path(path), text)
    return failed


def judge_campaign(name: str, criteria: tuple[Criterion, ...], out_dir: Path, junit: Path | None) -> int:
    """Judge the recorded runs in ``out_dir`` (campaign ``name``) by ``criteria`` and status,
    write the JUnit report to ``junit`` when given, print one line; the number of failed runs."""
    kpis = read_kpis(out_dir)
    failed = sum(bool(run_failures(row, criteria)) for _, row in kpis.iterrows())
    if junit is not None:
        write_junit(junit, name, kpis, criteria)
    bounds = ", ".join(criterion.text() for criterion in criteria) or "status ok"
    print(f"criteria ({bounds}): {len(kpis) - failed} of {len(kpis)} runs pass"
          f"{f'; JUnit report {junit}' if junit is not None else ''}", file=sys.stderr)
    return failed
