"""The axis table: everything about an axis follows its one AxisDef (docs/ADDING_AN_AXIS.md)."""

import dataclasses
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

from evaluator.campaign import axes
from evaluator.campaign.axes import AXES, AXIS_COLUMNS, CASE_KEYS, EXPANSION_ORDER, Axes, Case
from evaluator.campaign.schema import campaign_schema
from evaluator.report import results

ROOT = Path(__file__).resolve().parents[1]
WALKTHROUGH = ROOT / "docs" / "ADDING_AN_AXIS.md"


def test_the_records_schema_and_report_follow_the_table():
    names = [axis.name for axis in AXES]
    assert CASE_KEYS == tuple(names)
    assert [f.name for f in dataclasses.fields(Case)] == names == [f.name for f in dataclasses.fields(Axes)]
    assert sorted(axis.expansion for axis in AXES) == list(range(len(AXES)))  # one position each
    assert EXPANSION_ORDER[-2:] == ("controller", "seed")
    schema = campaign_schema()
    for axis in AXES:
        assert axis.key in schema["properties"]
        assert schema["$defs"]["case"]["properties"][axis.name] == axis.label_schema
        assert axis.name in schema["properties"]["exclude"]["items"]["properties"]
    assert results.AXES == tuple(column for column in AXIS_COLUMNS if column != "seed")
    assert results.SORT_AXES[-1] == "controller" and set(results.SORT_AXES) == set(results.AXES)


def _walkthrough_axis() -> str:
    """The example AxisDef of the walkthrough, as the walkthrough prints it."""
    return textwrap.dedent(re.search(r"```python\n(.*?)\n *```", WALKTHROUGH.read_text(), re.S).group(1))


SCRIPT = """
import importlib.util, json, sys, types
from pathlib import Path

spec = importlib.util.find_spec("evaluator.campaign.axes")
source = Path(spec.origin).read_text()
listed = "SENSING, SEED,\\n)"
assert source.count(listed) == 1
source = source.replace("AXES: tuple[AxisDef, ...] = (", EXAMPLE + "\\n\\n\\nAXES: tuple[AxisDef, ...] = (")
source = source.replace(listed, "SENSING, SEED, REPLICATE,\\n)")
module = types.ModuleType(spec.name)
module.__file__ = spec.origin
sys.modules[spec.name] = module
exec(compile(source, spec.origin, "exec"), module.__dict__)

from evaluator.cli import main
from evaluator.report.results import AXES, load_results

folder = Path(sys.argv[1])
codes = [main(["validate", str(folder / "bad.yaml")]), main(["validate", str(folder / "c.yaml")]),
         main([str(folder / "c.yaml"), "--out", str(folder / "out"), "--jobs", "1", "--no-report"])]
loaded = load_results(folder / "out")
print(json.dumps({"codes": codes, "report_axes": list(AXES), "orders": list(loaded.orders["replicate"])}))
"""


def test_an_axis_added_in_one_place_reaches_schema_runs_kpis_and_report(tmp_path):
    campaign = "name: replicated\nscenarios: [straight]\ncontrollers: [ii]\nduration: 1.0\nreplicates: [1, 2]\n"
    (tmp_path / "c.yaml").write_text(campaign)
    (tmp_path / "bad.yaml").write_text(campaign.replace("[1, 2]", "[0]"))
    script = f"EXAMPLE = {_walkthrough_axis()!r}\n" + SCRIPT
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])})
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["codes"] == [2, 0, 0]
    assert f"{tmp_path / 'bad.yaml'}: replicates[0]: 0 is not allowed; allowed: an integer >= 1" in done.stderr
    assert "is valid: 2 runs (2 replicate;" in done.stdout
    import pandas as pd
    from evaluator.campaign.store import TIMING_COLUMNS

    kpis = pd.read_csv(tmp_path / "out" / "kpis.csv")
    assert list(kpis.columns[kpis.columns.get_loc("seed") + 1:][:1]) == ["replicate"]
    assert list(kpis["replicate"]) == [1, 2] and kpis["run_id"].nunique() == 2
    same = kpis.drop(columns=["run_id", "replicate", *TIMING_COLUMNS])
    pd.testing.assert_frame_equal(same.iloc[[0]].reset_index(drop=True), same.iloc[[1]].reset_index(drop=True))
    assert "replicate" in report["report_axes"] and report["orders"] == ["1", "2"]
    assert "replicate" not in axes.CASE_KEYS  # the table of this process is untouched
