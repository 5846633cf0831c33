"""Operating envelopes: the bisection (pure), the search:/pass: keys, and one short envelope
whose bracket plain campaign runs with the same run ids confirm."""

import json
import math
import sys
from pathlib import Path

import pandas as pd
import pytest

from evaluator.campaign.values import Search
from evaluator.cli import main
from evaluator.envelope.bisection import ALL_FAIL, ALL_PASS, BRACKETED, Bisection, Boundary, bisect

sys.path.insert(0, str(Path(__file__).parent / "plugins"))  # faulty_plugin, for the pool's workers too


def search(low=0.05, high=1.0, tolerance=0.01, points=6):
    return Search("mu", low, high, tolerance, points)


# ------------------------------------------------------------------ bisection, against synthetic outcomes


@pytest.mark.parametrize("boundary", [0.0731, 0.3333, 0.5, 0.9999])
def test_monotonic_increasing_outcome_is_bracketed_to_the_tolerance(boundary):
    asked = []
    found = bisect(search(), lambda value: asked.append(value) or value >= boundary)
    assert found.result == BRACKETED and found.monotonic
    assert found.failing < boundary <= found.passing
    assert found.passing - found.failing <= 0.01 + 1e-12
    assert len(asked) == len(set(asked)) == len(found.values)   # each value asked once
    # six scan values, then bisection of a 0.19 interval down to 0.01: ceil(log2(19)) = 5 steps
    assert len(asked) == 6 + 5


def test_decreasing_outcome_bisects_the_other_way():
    found = bisect(search(low=5.0, high=40.0, tolerance=0.5), lambda speed: speed <= 23.3)
    assert found.result == BRACKETED and found.monotonic
    assert found.passing <= 23.3 < found.failing and found.failing - found.passing <= 0.5


def test_non_monotonic_outcome_is_flagged_and_the_passing_end_edge_is_bisected():
    # passes above 0.3 except in a dip (0.55, 0.7) that the scan value 0.62 falls into
    def passes(mu):
        return mu > 0.3 and not 0.55 < mu < 0.7

    found = bisect(search(), passes)
    assert Bisection(search()).scan() == (0.05, 0.24, 0.43, 0.62, 0.81, 1.0)
    assert found.result == BRACKETED and not found.monotonic
    # the high end passes: the edge of the passing region that holds it, at 0.7
    assert found.failing < 0.7 <= found.passing and found.passing - found.failing <= 0.01 + 1e-12


def test_both_ends_failing_bisects_the_change_nearest_low():
    found = bisect(search(), lambda mu: 0.2 < mu < 0.7)
    assert not found.monotonic and found.failing <= 0.2 < found.passing


@pytest.mark.parametrize("outcome, result", [(True, ALL_PASS), (False, ALL_FAIL)])
def test_no_change_over_the_scan(outcome, result):
    found = bisect(search(), lambda mu: outcome)
    assert found == Boundary(result, None, None, True, Bisection(search()).scan())


def test_speed_figure_legend_names_the_speeds_without_a_bracket():
    """A line of the speed figure can only show bracketed cells: the others are named in its
    legend entry, written out here by hand from the table's rows."""
    from evaluator.report.envelope import speed_series_label
    speeds = {"v15": 15.0, "v22": 22.0, "v30": 30.0}
    group = pd.DataFrame({"speed_profile": ["v30", "v15", "v22"], "result": [ALL_FAIL, BRACKETED, ALL_PASS]})
    assert speed_series_label("smc", group, speeds) == "smc (22 m/s: all pass, 30 m/s: all fail)"
    assert speed_series_label("ii", group[group["result"] == BRACKETED], speeds) == "ii"


def test_step_is_a_replay_of_the_outcomes_known_so_far():
    bisection, boundary = Bisection(search()), 0.3
    assert bisection.step({}) == bisection.scan()   # the whole scan at once
    outcomes = {value: value >= boundary for value in bisection.scan()}
    first = bisection.step(outcomes)
    assert first == (0.335,) and bisection.step(dict(outcomes)) == first   # same outcomes, same step
    outcomes[0.335] = True   # passes: the bracket becomes (0.24, 0.335)
    (second,) = bisection.step(outcomes)
    assert 0.24 < second < 0.335 and abs(second - 0.2875) <= 0.0005 + 1e-12
    # probed values are short decimals (a plain campaign file writes them exactly)
    assert all(len(repr(value)) <= 5 for value in bisect(search(), lambda mu: mu >= 0.4321).values)


# ------------------------------------------------------------------ the keys: one line and exit code 2


BASE = """\
name: env
scenarios: [straight]
controllers: [smc]
duration: 2.0
"""
SEARCH = "search: {axis: mu, low: 0.05, high: 1.0, tolerance: 0.01}\n"


@pytest.mark.parametrize("text, key, allowed", [
    (SEARCH + "friction: {table: {dry: 1.0}}\n", "friction", "leave friction out"),
    ("search: {axis: speed, low: 5, high: 30, tolerance: 1}\nspeed_profiles: {a: {type: constant, speed: 20}}\n",
     "speed_profiles", "leave speed_profiles out"),
    ("search: {axis: offset, low: 0, high: 1, tolerance: 0.1}\ninitial: {lateral_offset: 0.3}\n",
     "initial.lateral_offset", "leave initial.lateral_offset out"),
    ("search: {axis: model_error.Cf, low: 0.3, high: 1.5, tolerance: 0.05}\nmodel_errors: {a: {Cf: 0.6}}\n",
     "model_errors", "leave model_errors out"),
    ("search: {axis: mu, low: 0.6, high: 0.6, tolerance: 0.01}\n", "search.low", "low < high"),
    ("search: {axis: mu, low: 0.9, high: 0.1, tolerance: 0.01}\n", "search.low", "low < high"),
    ("search: {axis: mu, low: 0.05, high: 1.0, tolerance: 0}\n", "search.tolerance", "a number > 0"),
    ("search: {axis: mu, low: 0.05, high: 1.0, tolerance: -0.1}\n", "search.tolerance", "a number > 0"),
    ("search: {axis: mu, low: 0.05, high: 1.0, tolerance: 2}\n", "search.tolerance", "tolerance < high - low"),
    ("search: {axis: mu, low: 0.05, high: 2.0, tolerance: 0.01}\n", "search.high", "friction coefficient in (0, 1.5]"),
    ("search: {axis: wind, low: 0, high: 1, tolerance: 0.1}\n", "search.axis", "mu, speed, offset, model_error.Cf"),
    (SEARCH + "pass: {max_wobble: 0.25}\n", "pass.max_wobble", "max_abs_lateral_error"),
    ("pass: {max_abs_lateral_error: 0.25}\n", "pass", "search: {axis, low, high, tolerance} beside it"),
    (SEARCH + "criteria: {max_abs_lateral_error: 0.25}\n", "criteria", "pass: {KPI: bound}"),
    (SEARCH + "exclude: [{friction: scenario}]\n", "exclude[0].friction", "the other axes"),
])
def test_bad_search_keys_are_one_line_naming_file_key_and_what_is_allowed(tmp_path, capsys, text, key, allowed):
    file = tmp_path / "env.yaml"
    file.write_text(BASE + text)
    assert main(["envelope", str(file), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and error.startswith(f"error: {file}: {key}: ") and allowed in error
    assert not (tmp_path / "out").exists()


def test_search_belongs_to_envelope_and_envelope_needs_search(tmp_path, capsys):
    with_search, without = tmp_path / "a.yaml", tmp_path / "b.yaml"
    with_search.write_text(BASE + SEARCH)
    without.write_text(BASE)
    assert main(["campaign", str(with_search), "--out", str(tmp_path / "a")]) == 2
    assert "search: only evaluate envelope searches" in capsys.readouterr().err
    assert main(["envelope", str(without), "--out", str(tmp_path / "b")]) == 2
    assert f"{without}: search: missing" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


# ------------------------------------------------------------------ end to end, confirmed by a plain campaign


ENVELOPE = """\
name: recovery
description: How low a friction smc still recovers from a 1 m offset at 25 m/s, by the RMS error over 4 s.
plugins: [faulty_plugin]
scenarios: [straight]
controllers: [smc, test_raising]
speed_profiles: {v25: {type: constant, speed: 25.0}}
duration: 4.0
initial: {lateral_offset: 1.0}
search: {axis: mu, low: 0.05, high: 1.0, tolerance: 0.02, points: 4}
pass: {rms_lateral_error: 0.7}
"""
PLAIN = """\
name: recovery_check
scenarios: [straight]
controllers: [smc]
speed_profiles: {{v25: {{type: constant, speed: 25.0}}}}
duration: 4.0
initial: {{lateral_offset: 1.0}}
friction:
  table: {{mu_{passing!r}: {passing!r}, mu_{failing!r}: {failing!r}}}
"""


def test_envelope_bracket_is_confirmed_by_plain_runs_with_the_same_run_ids(tmp_path, capsys):
    file = tmp_path / "recovery.yaml"
    file.write_text(ENVELOPE)
    out = tmp_path / "envelope"
    assert main(["envelope", str(file), "--out", str(out), "--jobs", "2"]) == 1   # test_raising's runs: error
    table = pd.read_csv(out / "envelope.csv")
    # a run with status error ends its own cell's search (after its scan of 4) and no other
    raising = table.set_index("controller").loc["test_raising"]
    assert raising["result"] == "error" and raising["runs"] == 4 and math.isnan(raising["passing"])
    table = table[table["controller"] == "smc"].reset_index(drop=True)
    assert list(table.columns) == ["scenario", "controller", "vehicle", "plant", "speed_profile", "model_error",
                                   "sensing", "seed", "result", "passing", "failing", "runs", "monotonic",
                                   "passing_run_id", "failing_run_id"]
    row = table.iloc[0]
    assert row["result"] == BRACKETED and bool(row["monotonic"])
    assert row["failing"] < row["passing"] and row["passing"] - row["failing"] <= 0.02 + 1e-12
    # the scan (0.05, 0.367, 0.683, 1.0) and bisection of a 0.317 interval to 0.02: 4 steps
    assert row["runs"] == 4 + 4
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["run_count"] == len(manifest["run_ids"]) == 8 + 4
    assert (out / "figures" / "envelope_straight.png").is_file() and (out / "figures" / "envelope_straight.pdf").is_file()

    # a plain campaign at the reported values: the same run ids, and each on its side of the criterion
    plain = tmp_path / "plain.yaml"
    plain.write_text(PLAIN.format(passing=float(row["passing"]), failing=float(row["failing"])))
    assert main(["campaign", str(plain), "--out", str(tmp_path / "plain"), "--no-report", "--jobs", "2"]) == 0
    kpis = pd.read_csv(tmp_path / "plain" / "kpis.csv").set_index("mu")
    assert kpis.loc[row["passing"], "run_id"] == row["passing_run_id"]
    assert kpis.loc[row["failing"], "run_id"] == row["failing_run_id"]
    assert kpis.loc[row["passing"], "rms_lateral_error"] <= 0.7 < kpis.loc[row["failing"], "rms_lateral_error"]
    assert (kpis["status"] == "ok").all()
    recorded = pd.read_csv(out / "kpis.csv").set_index("run_id")
    for run_id in (row["passing_run_id"], row["failing_run_id"]):   # same run, same numbers
        assert recorded.loc[run_id, "rms_lateral_error"] == kpis.set_index("run_id").loc[run_id, "rms_lateral_error"]

    # resumable: the same command reruns nothing and writes the same table
    capsys.readouterr()
    assert main(["envelope", str(file), "--out", str(out)]) == 1
    assert "0 run now, 12 already done" in capsys.readouterr().err
    again = pd.read_csv(out / "envelope.csv")
    assert again[again["controller"] == "smc"].reset_index(drop=True).equals(table)
    # a damaged manifest is rebuilt from the records, the bisection's included
    (out / "manifest.json").write_text("{")
    assert main(["envelope", str(file), "--out", str(out)]) == 1
    assert "0 run now, 12 already done" in capsys.readouterr().err
    assert json.loads((out / "manifest.json").read_text())["manifest_rebuilt"] is not None
