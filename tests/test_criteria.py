"""Campaign ``criteria:`` and ``--junit``: bounds, failures by status or criterion, exit code 3."""

import xml.etree.ElementTree as ElementTree

import pandas as pd
import pytest

from evaluator.campaign.criteria import Criterion, parse_criteria, run_failures
from evaluator.campaign.junit import junit_xml
from evaluator.campaign.schema import load_campaign
from evaluator.cli import main

ROWS = pd.DataFrame([
    {"run_id": "a1", "scenario": "straight", "controller": "smc", "seed": "0", "status": "ok", "message": "",
     "max_abs_lateral_error": "0.012", "min_time_to_collision": "inf", "wall_time": "1.5"},
    {"run_id": "a2", "scenario": "straight", "controller": "ii", "seed": "0", "status": "ok", "message": "",
     "max_abs_lateral_error": "0.02", "min_time_to_collision": "1.2", "wall_time": "2.0"},
    {"run_id": "a3", "scenario": "straight", "controller": "pbc_pi", "seed": "0", "status": "left_road",
     "message": "the ego is on no lane at t = 6.70 s", "max_abs_lateral_error": "1.9",
     "min_time_to_collision": "", "wall_time": "0.5"},
    {"run_id": "a4", "scenario": "straight", "controller": "stanley", "seed": "0", "status": "ok", "message": "",
     "max_abs_lateral_error": "0.01", "min_time_to_collision": "", "wall_time": ""},
])
for column in ("vehicle", "plant", "friction", "mu_known", "speed_profile", "model_error", "sensing"):
    ROWS[column] = "x"


def test_bounds_by_kpi_name_or_explicit():
    assert parse_criteria({"max_abs_lateral_error": 0.25, "min_time_to_collision": 1.5,
                           "rms_steer_rate": {"min": 0.0, "max": 0.2}}) == (
        Criterion("max_abs_lateral_error", high=0.25), Criterion("min_time_to_collision", low=1.5),
        Criterion("rms_steer_rate", low=0.0, high=0.2))


def test_failures_name_the_status_or_every_violated_criterion():
    criteria = parse_criteria({"max_abs_lateral_error": 0.015, "min_time_to_collision": 1.5})
    failures = [run_failures(row, criteria) for _, row in ROWS.iterrows()]
    assert failures == [
        [],  # inf meets a lower bound
        ["max_abs_lateral_error 0.02 > 0.015", "min_time_to_collision 1.2 < 1.5"],
        ["status left_road: the ego is on no lane at t = 6.70 s"],
        ["min_time_to_collision could not be computed (NaN)"],
    ]


def test_junit_has_one_testcase_per_run_named_by_its_axes():
    text, failed = junit_xml("ci", ROWS, parse_criteria({"max_abs_lateral_error": 0.015}))
    suite = ElementTree.fromstring(text)
    assert suite.tag == "testsuite" and suite.get("name") == "ci"
    assert (suite.get("tests"), suite.get("failures"), failed) == ("4", "2", 2)
    cases = suite.findall("testcase")
    assert [case.get("name") for case in cases] == ["controller=smc", "controller=ii", "controller=pbc_pi",
                                                    "controller=stanley"]
    assert {case.get("classname") for case in cases} == {"ci.straight"}
    assert [case.get("time") for case in cases] == ["1.500", "2.000", "0.500", "0.000"]
    failures = {case.get("name"): case.find("failure") for case in cases}
    assert failures["controller=smc"] is None and failures["controller=stanley"] is None
    assert failures["controller=ii"].get("message") == "max_abs_lateral_error 0.02 > 0.015"
    assert failures["controller=ii"].get("type") == "criteria"
    assert failures["controller=pbc_pi"].get("type") == "status"


CAMPAIGN = """\
name: ci
scenarios: [straight]
controllers: [smc, ii]
duration: 2.0
initial: {lateral_offset: 0.2}
"""


@pytest.mark.parametrize("criteria, code, passing", [("{max_abs_lateral_error: 0.25}", 0, 2),
                                                     ("{max_abs_lateral_error: 0.1}", 3, 0)])
def test_campaign_criteria_set_the_exit_code_and_the_junit_report(tmp_path, capsys, criteria, code, passing):
    file = tmp_path / "ci.yaml"
    file.write_text(CAMPAIGN + f"criteria: {criteria}\n")
    junit = tmp_path / "report.xml"
    assert main(["campaign", str(file), "--out", str(tmp_path / "out"), "--jobs", "1", "--no-report",
                 "--junit", str(junit)]) == code
    assert f"{passing} of 2 runs pass" in capsys.readouterr().err
    suite = ElementTree.parse(junit).getroot()
    assert suite.get("tests") == "2" and suite.get("failures") == str(2 - passing)


def test_bad_criteria_are_one_line(tmp_path):
    from evaluator.errors import ConfigError

    for text, message in (("{max_lateral: 1}", "max_lateral"), ("{rms_steer_rate: {min: 2, max: 1}}", "min 2"),
                          ("{max_abs_lateral_error: fast}", "max_abs_lateral_error")):
        file = tmp_path / "bad.yaml"
        file.write_text(CAMPAIGN + f"criteria: {text}\n")
        with pytest.raises(ConfigError, match=message):
            load_campaign(file)
