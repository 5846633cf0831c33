"""A run gives the same kpis.csv row in this process as on the supervised worker pool.

With tests/test_campaign.py (pool with 1 and 2 workers, and a Dask LocalCluster, against each
other), every executor gives the same rows apart from the timing columns.
"""

import pandas as pd

from evaluator.campaign.execute import execute_run
from evaluator.campaign.expand import expand
from evaluator.campaign.schema import load_campaign
from evaluator.campaign.store import KPIS_CSV_COLUMNS, TIMING_COLUMNS
from evaluator.cli import main

CAMPAIGN = """\
name: executors
scenarios: [straight]
controllers: [smc, ii]
sensing: [noisy]
seeds: [3]
duration: 2.0
initial: {lateral_offset: 0.3}
"""


def test_in_process_and_pool_give_the_same_kpis(tmp_path):
    file = tmp_path / "executors.yaml"
    file.write_text(CAMPAIGN)
    specs = expand(load_campaign(file))
    assert len(specs) == 2
    here = pd.DataFrame([execute_run(spec, tmp_path / "here").row for spec in specs], columns=KPIS_CSV_COLUMNS)
    assert main([str(file), "--out", str(tmp_path / "pool"), "--jobs", "1", "--no-report"]) == 0
    pool = pd.read_csv(tmp_path / "pool" / "kpis.csv").drop(columns=list(TIMING_COLUMNS))
    here = here.drop(columns=list(TIMING_COLUMNS)).astype(pool.dtypes.to_dict())  # the CSV's types (True, NaN)
    assert (here["status"] == "ok").all() and (here["max_abs_lateral_error"] >= 0.3 - 1e-9).all()
    pd.testing.assert_frame_equal(pool, here)
