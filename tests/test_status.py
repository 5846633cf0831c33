"""Run statuses are an enum written as the documented strings."""

import json

import pandas as pd

from evaluator.status import STATUSES, Status


def test_statuses_are_the_documented_strings_in_summary_order():
    assert STATUSES == ("ok", "diverged", "left_road", "collision", "desync", "timeout", "error")
    assert [Status(text) for text in STATUSES] == list(Status)


def test_a_status_is_written_as_its_plain_string():
    assert json.dumps({"status": Status.LEFT_ROAD}) == '{"status": "left_road"}'
    assert f"{Status.TIMEOUT}" == "timeout" and str(Status.ERROR) == "error" and Status.OK == "ok"
    assert pd.DataFrame({"status": [Status.DESYNC]}).to_csv(index=False) == "status\ndesync\n"
