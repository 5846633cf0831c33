"""Campaign engine: schema, expansion, run ids, execution, resume, failures, determinism, Dask."""

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest
import yaml
from jsonschema import Draft202012Validator

from controllers.pbc_pi import MARGIN_GAINS

from evaluator.campaign import execute
from evaluator.campaign.execute import execute_run, timeseries_path
from evaluator.campaign.expand import EXPANSION_ORDER, campaign_hash, expand
from evaluator.campaign.schema import load_campaign
from evaluator.campaign.store import KPIS_CSV_COLUMNS, MANIFEST_FILE, RUNS_DIR, TIMING_COLUMNS
from evaluator.cli import main
from evaluator.cosim.loop import STATUSES
from evaluator.kpi import FAILURE_KPIS, KPIS, RUN_KPIS
from evaluator.scenario import load_scenario
from evaluator.trajectory import read_timeseries

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGNS = ROOT / "campaigns"
PLUGINS = Path(__file__).parent / "plugins"
sys.path.insert(0, str(PLUGINS))  # spawned pool workers inherit it; Dask workers get PYTHONPATH

TINY = """\
name: tiny
description: Four controllers, one a plug-in, two seeds of sensor noise, 3 s on the straight road.
plugins: [proportional_plugin]
scenarios: [straight]
controllers: [smc, ii, pbc_pi, test_proportional]
sensing: [noisy]
seeds: [0, 1]
duration: 3.0
initial: {lateral_offset: 0.2}
"""
RESUMABLE = """\
name: resumable
scenarios: [straight]
controllers: [smc, ii, pbc_pi]
sensing: [noisy]
seeds: [0, 1, 2, 3]
duration: 8.0
"""
RAISING = "test_raising"


def write(folder: Path, text: str, name: str = "campaign.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def without_timing(out_dir: Path) -> pd.DataFrame:
    return pd.read_csv(out_dir / "kpis.csv").drop(columns=list(TIMING_COLUMNS))


def evaluate(*args) -> int:
    return main([str(arg) for arg in args])


def run_tiny(tmp_path_factory, *options) -> Path:
    folder = tmp_path_factory.mktemp("tiny")
    out = folder / "out"
    assert evaluate(write(folder, TINY), "--out", out, "--no-report", *options) == 0
    return out


@pytest.fixture(scope="module")
def local_1(tmp_path_factory):
    return run_tiny(tmp_path_factory, "--jobs", "1")


@pytest.fixture(scope="module")
def pool_2(tmp_path_factory):
    return run_tiny(tmp_path_factory, "--jobs", "2")


# ------------------------------------------------------------------ shipped campaigns


SHIPPED = {
    # name: runs by hand = product of the axis sizes
    "quick": 2 * 3,  # scenarios x controllers
    # model-based controllers x (nominal + Cf and m at -40, -20, +20, +40 %) x seeds, plus the
    # model-free pure pursuit once per seed
    "paper_comparison": 6 * 9 * 3 + 3,
    "friction_speed": 2 * 4 * 4 * 3 * 3,  # scenarios x controllers x friction x speeds x seeds
    "envelopes": 6 * 3,  # the cells of evaluate envelope: controllers x speeds (the searched mu at its default)
}


def test_every_shipped_campaign_is_checked_here():
    assert sorted(path.stem for path in CAMPAIGNS.glob("*.yaml")) == sorted(SHIPPED)


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_campaign_loads_and_expands(name):
    specs = expand(load_campaign(CAMPAIGNS / f"{name}.yaml"))
    assert len(specs) == SHIPPED[name]
    assert len({spec.run_id for spec in specs}) == len(specs)


def test_paper_comparison_sweeps_the_papers_model_errors():
    campaign = load_campaign(CAMPAIGNS / "paper_comparison.yaml")
    levels = {dict(error.multipliers).get(field, 1.0) for error in campaign.axes.model_error for field in ("Cf", "m")}
    assert levels == {0.6, 0.8, 1.0, 1.2, 1.4}
    assert [s.name for s in campaign.axes.scenario] == ["paper_circuit"]
    assert {c.controller for c in campaign.axes.controller} == {"smc", "ii", "pbc_pi", "lqr", "mpc", "pure_pursuit"}
    assert [c.name for c in campaign.axes.controller if c.controller == "pbc_pi"] == ["pbc_pi", "pbc_pi_margin"]


@pytest.mark.parametrize("name", ["paper_comparison", "friction_speed"])
def test_the_pbc_pi_margin_variant_has_the_gains_of_the_analysis(name):
    variants = {c.name: c for c in load_campaign(CAMPAIGNS / f"{name}.yaml").axes.controller}
    assert variants["pbc_pi_margin"].controller == "pbc_pi"
    assert dict(variants["pbc_pi_margin"].gains) == MARGIN_GAINS
    assert dict(variants["pbc_pi"].gains) == {}


def test_friction_speed_runs_in_traffic_on_four_road_conditions():
    campaign = load_campaign(CAMPAIGNS / "friction_speed.yaml")
    assert {c.name: c.mu for c in campaign.axes.friction} == {"dry": 1.0, "wet": 0.7, "snow": 0.3, "ice": 0.1}
    for ref in campaign.axes.scenario:
        assert load_scenario(ref.source).traffic().vehicles > 0


# ------------------------------------------------------------------ expansion and run ids


SWEEP = """\
name: sweep
scenarios: [straight]
controllers: [smc, {name: ii_soft, controller: ii, gains: {K1: 1.0}}]
friction: {table: {dry: 1.0, wet: 0.7, own: scenario}, known_to_controller: [true, false], assumed_mu: 0.9}
speed_profiles: {default: scenario, slow: {type: constant, speed: 15}}
seeds: [0, 1]
exclude: [{controller: smc, friction: [wet, own]}]
include: [{controller: smc, friction: wet, seed: 7}, {controller: smc}]
"""


def test_product_then_exclude_then_include(tmp_path):
    specs = expand(load_campaign(write(tmp_path, SWEEP)))
    # friction x known: dry, wet with known true/false, own once (the scenario's friction is never known)
    product = 2 * (2 + 2 + 1) * 2 * 2
    excluded = 1 * (2 + 1) * 2 * 2  # smc on wet (known or not) and on own
    assert len(specs) == product - excluded + 1  # {controller: smc} is already in the campaign
    assert specs[-1].case.seed == 7 and specs[-1].case.friction.name == "wet"
    assert [s.axes()["seed"] for s in specs[:4]] == [0, 1, 0, 1]  # seed innermost, then controller
    assert [s.axes()["controller"] for s in specs[:4]] == ["smc", "smc", "ii_soft", "ii_soft"]
    assert EXPANSION_ORDER[-2:] == ("controller", "seed")
    own = [s for s in specs if s.case.friction.name == "own"]
    assert own and all(not s.case.mu_known and s.controller_mu == 0.9 for s in own)
    unknown_wet = [s for s in specs if s.case.friction.name == "wet" and not s.case.mu_known]
    assert unknown_wet and all(s.controller_mu == 0.9 for s in unknown_wet)
    assert all(s.controller_mu == 0.7 for s in specs if s.case.friction.name == "wet" and s.case.mu_known)
    assert specs[0].case.controller.gains == () and dict(specs[2].case.controller.gains) == {"K1": 1.0}


def test_explicit_cases_replace_the_product(tmp_path):
    text = SWEEP.split("exclude:")[0] + "cases: [{controller: ii_soft, seed: 1}, {friction: own, seed: 5}]\n"
    specs = expand(load_campaign(write(tmp_path, text)))
    assert [(s.case.controller.name, s.case.friction.name, s.case.seed) for s in specs] == [
        ("ii_soft", "dry", 1), ("smc", "own", 5)]


def test_run_ids_are_stable_unique_and_follow_every_setting(tmp_path):
    file = write(tmp_path, SWEEP)
    specs = expand(load_campaign(file))
    ids = [s.run_id for s in specs]
    assert len(set(ids)) == len(ids) and all(len(i) == 12 and set(i) <= set("0123456789abcdef") for i in ids)
    assert ids == [s.run_id for s in expand(load_campaign(file))]
    script = (f"from evaluator.campaign.schema import load_campaign; from evaluator.campaign.expand import expand; "
              f"print(' '.join(s.run_id for s in expand(load_campaign({str(file)!r}))))")
    other = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True,
                           env={**os.environ, "PYTHONHASHSEED": "12345"})
    assert other.stdout.split() == ids
    spec = specs[0]
    case, settings = spec.case, spec.settings
    changed = [replace(spec, case=replace(case, seed=99)), replace(spec, case=replace(case, mu_known=False)),
               replace(spec, case=replace(case, controller=replace(case.controller, gains=(("lam", 9.0),)))),
               replace(spec, controller_mu=0.5), replace(spec, settings=replace(settings, duration=10.0)),
               replace(spec, settings=replace(settings, evaluation_window=(1.0, 2.0))),
               replace(spec, settings=replace(settings, kpi=replace(settings.kpi, lateral_bound=0.3))),
               replace(spec, settings=replace(settings, initial=replace(settings.initial, lateral_offset=0.1)))]
    assert len({s.run_id for s in changed} | {spec.run_id}) == len(changed) + 1
    not_results = [replace(spec, settings=replace(settings, limits=replace(settings.limits, wall_time=1.0))),
                   replace(spec, settings=replace(settings, plugins=("my_lab",))),
                   replace(spec, case=replace(case, scenario=replace(case.scenario, source="/elsewhere")))]
    assert {s.run_id for s in not_results} == {spec.run_id}


def test_campaign_hash_follows_the_runs_not_the_text(tmp_path):
    specs = expand(load_campaign(write(tmp_path, SWEEP)))
    reworded = SWEEP.replace("name: sweep", "name: sweep\ndescription: the same runs, described")
    assert campaign_hash(expand(load_campaign(write(tmp_path, reworded, "other.yaml")))) == campaign_hash(specs)
    assert campaign_hash(specs[:-1]) != campaign_hash(specs)


# ------------------------------------------------------------------ the schema and bad files


def test_schema_command_writes_a_valid_schema_that_accepts_the_shipped_campaigns(tmp_path):
    out = tmp_path / "campaign.schema.json"
    assert evaluate("schema", "--out", out) == 0
    schema = json.loads(out.read_text())
    Draft202012Validator.check_schema(schema)
    for path in CAMPAIGNS.glob("*.yaml"):
        Draft202012Validator(schema).validate(yaml.safe_load(path.read_text()))


GOOD = "name: bad\nscenarios: [straight]\ncontrollers: [smc]\nduration: 1.0\n"
BAD_FILES = {
    "unknown key": (GOOD + "sedds: [1]\n", "sedds: unknown key; allowed:"),
    "nested unknown key": (GOOD + "friction: {table: {dry: 1.0}, known: true}\n", "friction.known: unknown key"),
    "misspelt variant key": (GOOD.replace("[smc]", "[{name: x, controler: smc}]"), "controllers[0].controler: unknown key"),
    "wrong type": (GOOD.replace("1.0", "soon"), "duration: 'soon' is not allowed; allowed: a number"),
    "unknown scenario": (GOOD.replace("[straight]", "[straigth]"), "scenarios[0]: unknown scenario 'straigth'; allowed:"),
    "unknown controller": (GOOD.replace("[smc]", "[smc, lqg]"), "controllers[1]: unknown controller 'lqg'; allowed:"),
    "unknown gain": (GOOD.replace("[smc]", "[{controller: smc, gains: {lambda: 2}}]"),
                     "controllers[0].gains: controller 'smc': unknown gain 'lambda'; allowed:"),
    "unknown preset": (GOOD + "vehicles: [tesla]\n", "vehicles[0]: 'tesla' is not allowed; allowed: commonroad_bmw320i"),
    "mu above 1.5": (GOOD + "friction: {table: {glue: 1.6}}\n", "friction.table.glue: 1.6 is not allowed; allowed:"),
    "mu zero": (GOOD + "friction: {table: {ice: 0}}\n", "friction.table.ice: 0 is not allowed; allowed:"),
    "empty axis": (GOOD + "seeds: []\n", "seeds: must not be empty"),
    "empty table": (GOOD + "model_errors: {}\n", "model_errors: must not be empty"),
    "bad speed profile": (GOOD + "speed_profiles: {slow: {type: constant}}\n",
                          "speed_profiles.slow: a 'constant' profile needs 'speed'"),
    "exclude names nothing": (GOOD + "exclude: [{controller: ii}]\n",
                              "exclude[0].controller: 'ii' is not a value of the campaign's controller axis"),
    "rates not whole": (GOOD + "rates: {control_dt: 0.015}\n", "rates: sumo_dt / control_dt"),  # the default sumo_dt 0.1 s is no multiple of 0.015 s
    "duplicate key": (GOOD + "duration: 2.0\n", "line 5: duplicate key 'duration'"),
}


@pytest.mark.parametrize("label", sorted(BAD_FILES))
def test_bad_campaign_file_is_one_line_naming_file_and_key_and_writes_nothing(label, tmp_path, capsys):
    text, expected = BAD_FILES[label]
    file = write(tmp_path, text)
    out = tmp_path / "out"
    assert evaluate(file, "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {file}: ") and "\n" not in err
    assert expected in err
    assert not out.exists()


def test_out_dir_holding_another_campaign_is_refused_untouched(tmp_path, capsys):
    first = write(tmp_path, GOOD)
    out = tmp_path / "out"
    assert evaluate(first, "--out", out, "--no-report", "--jobs", "1") == 0
    before = {path: path.read_bytes() for path in out.rglob("*") if path.is_file()}
    capsys.readouterr()
    second = write(tmp_path, GOOD + "seeds: [1]\n", "second.yaml")
    assert evaluate(second, "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {out}: holds a different campaign ('bad'") and "\n" not in err
    assert {path: path.read_bytes() for path in out.rglob("*") if path.is_file()} == before


def test_non_empty_folder_without_manifest_is_refused(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    assert evaluate(write(tmp_path, GOOD), "--out", out) == 2
    assert f"{out}: is not empty and holds neither a readable {MANIFEST_FILE} nor run records" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_validate_counts_the_runs(tmp_path, capsys):
    assert evaluate("validate", write(tmp_path, SWEEP)) == 0
    assert "is valid: 29 runs" in capsys.readouterr().out


def test_a_campaign_beyond_max_runs_is_refused_with_its_count(tmp_path, capsys):
    file = write(tmp_path, SWEEP + "max_runs: 28\n")
    assert evaluate("validate", file) == 2  # 29 runs after the rules
    assert f"{file}: max_runs: the campaign expands to 29 runs, more than max_runs 28;" in capsys.readouterr().err
    product = write(tmp_path, GOOD.replace("[smc]", "[smc, ii, pbc_pi]") + "seeds: [0, 1, 2, 3]\nmax_runs: 11\n", "p.yaml")
    assert evaluate("validate", product) == 2  # 3 x 4, refused before expanding
    assert "expands to up to 12 runs, more than max_runs 11;" in capsys.readouterr().err
    assert evaluate("validate", write(tmp_path, SWEEP + "max_runs: 29\n")) == 0


# ------------------------------------------------------------------ running


def test_outputs_follow_the_contract(local_1):
    specs = expand(load_campaign(local_1 / "campaign.yaml"))
    kpis = pd.read_csv(local_1 / "kpis.csv")
    assert tuple(kpis.columns) == KPIS_CSV_COLUMNS
    assert KPIS_CSV_COLUMNS[-len(KPIS) - len(FAILURE_KPIS) - len(RUN_KPIS):] == (*KPIS, *FAILURE_KPIS, *RUN_KPIS)
    assert list(kpis["run_id"]) == [spec.run_id for spec in specs]
    assert set(kpis["status"]) <= set(STATUSES) - {"error"}, kpis[["controller", "status", "message"]]
    assert (kpis["max_abs_lateral_error"] >= 0.2 - 1e-9).all()  # the 0.2 m start offset
    assert set(kpis["controller"]) == {"smc", "ii", "pbc_pi", "test_proportional"}
    manifest = json.loads((local_1 / MANIFEST_FILE).read_text())
    for key in ("schema_version", "campaign", "campaign_hash", "versions", "seeds", "start", "end", "kpi_settings",
                "model_errors", "friction"):
        assert key in manifest
    assert manifest["campaign_hash"] == campaign_hash(specs) and manifest["seeds"] == [0, 1]
    assert {"lateval", "eclipse-sumo", "python"} <= set(manifest["versions"])
    assert manifest["end"] is not None and sum(manifest["status_counts"].values()) == len(specs)
    for spec, sim_time in zip(specs, kpis["sim_time"]):
        record = json.loads((local_1 / RUNS_DIR / f"{spec.run_id}.json").read_text())
        assert record["identity"] == spec.identity() and record["row"]["run_id"] == spec.run_id
        series = read_timeseries(timeseries_path(local_1, spec.run_id))
        assert series["t"].iloc[-1] == pytest.approx(sim_time) and sim_time <= 3.0
    assert not [p for p in local_1.rglob("*") if p.name.endswith((".tmp", ".partial"))]


def test_time_series_are_parquet_for_plain_pandas_and_export_as_exact_csv(local_1, tmp_path):
    spec = expand(load_campaign(local_1 / "campaign.yaml"))[0]
    path = timeseries_path(local_1, spec.run_id)
    plain = pd.read_parquet(path)  # no lateval needed to read it
    assert plain.equals(read_timeseries(path)) and len(plain) > 100
    assert evaluate("export", local_1, "--csv", "--out", tmp_path / "csv") == 0
    exported = pd.read_csv(tmp_path / "csv" / f"{spec.run_id}.csv")
    assert list(exported.columns) == list(plain.columns)
    assert ((exported.values == plain.values) | (exported.isna().values & plain.isna().values)).all()
    assert len(list((tmp_path / "csv").iterdir())) == len(list((local_1 / "timeseries").iterdir()))


def test_rerun_skips_finished_runs_and_changes_nothing(local_1, capsys):
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in (local_1 / RUNS_DIR).iterdir()}
    kpis = (local_1 / "kpis.csv").read_bytes()
    assert evaluate(local_1 / "campaign.yaml", "--out", local_1, "--no-report") == 0
    assert "8 runs, 0 run now, 8 already done" in capsys.readouterr().err
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in (local_1 / RUNS_DIR).iterdir()} == before
    assert (local_1 / "kpis.csv").read_bytes() == kpis
    assert len(json.loads((local_1 / MANIFEST_FILE).read_text())["sessions"]) == 2


def test_same_campaign_twice_gives_the_same_kpis_apart_from_timing(local_1, tmp_path_factory):
    again = run_tiny(tmp_path_factory, "--jobs", "1")
    pd.testing.assert_frame_equal(without_timing(again), without_timing(local_1))
    assert set(TIMING_COLUMNS) == {"wall_time", "real_time_factor", "mean_controller_time", "max_controller_time"}


def test_jobs_1_and_jobs_2_give_the_same_kpis(local_1, pool_2):
    pd.testing.assert_frame_equal(without_timing(pool_2), without_timing(local_1))


def test_dask_local_cluster_gives_the_same_kpis_as_the_local_pool(pool_2, tmp_path_factory, monkeypatch):
    from dask.distributed import LocalCluster

    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(PLUGINS), os.environ.get("PYTHONPATH", "")]))
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        out = run_tiny(tmp_path_factory, "--scheduler", cluster.scheduler_address)
    pd.testing.assert_frame_equal(without_timing(out), without_timing(pool_2))
    assert json.loads((out / MANIFEST_FILE).read_text())["sessions"][0]["mode"] == "dask"


def test_a_run_that_raises_is_an_error_row_the_others_finish_exit_code_1(tmp_path, capsys):
    file = write(tmp_path, "plugins: [faulty_plugin]\n" + GOOD.replace("[smc]", f"[smc, {RAISING}, ii]").replace("1.0", "2.0"))
    out = tmp_path / "out"
    assert evaluate(file, "--out", out, "--jobs", "1", "--no-report", "--debug") == 1
    kpis = pd.read_csv(out / "kpis.csv").set_index("controller")
    assert list(kpis.index) == ["smc", RAISING, "ii"]
    assert kpis.loc[RAISING, "status"] == "error" and "RuntimeError: boom after one second" in kpis.loc[RAISING, "message"]
    assert list(kpis.loc[["smc", "ii"], "status"]) == ["ok", "ok"]
    err = capsys.readouterr().err
    assert f"error in run {kpis.loc[RAISING, 'run_id']}: RuntimeError: boom" in err
    record = json.loads((out / RUNS_DIR / f"{kpis.loc[RAISING, 'run_id']}.json").read_text())
    assert record["traceback"].startswith("Traceback (most recent call last)") and "in fail" in record["traceback"]
    assert record["traceback"].rstrip() in err  # --debug prints it


def test_execute_run_never_raises(tmp_path, monkeypatch):
    spec = expand(load_campaign(write(tmp_path, GOOD)))[0]

    def broken(config):
        raise ValueError("a bug in the loop")

    monkeypatch.setattr(execute, "run_cosim", broken)
    executed = execute_run(spec, tmp_path / "out")
    row = executed.row
    assert executed.series_digest is None and "ValueError: a bug in the loop" in executed.traceback
    assert row["status"] == "error" and row["message"] == "ValueError: a bug in the loop"
    assert tuple(row) == KPIS_CSV_COLUMNS and row["run_id"] == spec.run_id and row["wall_time"] >= 0
    assert pd.isna(row["max_abs_lateral_error"])


def _start(file: Path, out: Path, *options) -> subprocess.Popen:
    """``evaluate FILE`` in a new session (its own process group), stderr to ``out``.log."""
    log = open(out.with_suffix(".log"), "w")
    return subprocess.Popen([sys.executable, "-m", "evaluator.cli", str(file), "--out", str(out), "--no-report",
                             *options], start_new_session=True, stdout=subprocess.DEVNULL, stderr=log)


def _log(out: Path) -> str:
    return out.with_suffix(".log").read_text()


def _wait_for_records(out: Path, count: int, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and process.poll() is None:
        if (out / RUNS_DIR).is_dir() and len([p for p in (out / RUNS_DIR).iterdir() if p.suffix == ".json"]) >= count:
            return
        time.sleep(0.01)
    raise AssertionError(f"no {count} run records in {out}: {_log(out)}")


def _assert_consistent(out: Path) -> list[str]:
    """Every file complete: records, kpis.csv and the manifest parse. Returns the recorded ids."""
    json.loads((out / MANIFEST_FILE).read_text())
    recorded = sorted(p.stem for p in (out / RUNS_DIR).iterdir() if p.suffix == ".json")
    for run_id in recorded:
        assert json.loads((out / RUNS_DIR / f"{run_id}.json").read_text())["row"]["run_id"] == run_id
    listed = pd.read_csv(out / "kpis.csv")["run_id"]
    assert set(listed) <= set(recorded) and listed.is_unique
    return recorded


def test_sigkill_mid_campaign_then_resume_runs_everything_exactly_once(tmp_path):
    file = write(tmp_path, RESUMABLE)
    out = tmp_path / "out"
    specs = expand(load_campaign(file))
    process = _start(file, out, "--jobs", "1")
    _wait_for_records(out, 1, process)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    recorded = _assert_consistent(out)
    assert 1 <= len(recorded) < len(specs)
    before = {run_id: (out / RUNS_DIR / f"{run_id}.json").stat().st_mtime_ns for run_id in recorded}
    assert evaluate(file, "--out", out, "--no-report", "--jobs", "1") == 0
    kpis = pd.read_csv(out / "kpis.csv")
    assert list(kpis["run_id"]) == [spec.run_id for spec in specs]  # each once, in expansion order
    assert _assert_consistent(out) == sorted(spec.run_id for spec in specs)
    assert {r: (out / RUNS_DIR / f"{r}.json").stat().st_mtime_ns for r in recorded} == before
    assert not [p for p in out.rglob("*") if p.name.endswith((".tmp", ".partial"))]


def test_ctrl_c_stops_the_pool_cleanly_with_130_and_the_rerun_resumes(tmp_path):
    file = write(tmp_path, RESUMABLE)
    out = tmp_path / "out"
    process = _start(file, out, "--jobs", "2")
    _wait_for_records(out, 1, process)
    interrupted = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)  # what a terminal sends to the whole process group
    assert process.wait(timeout=30) == 130
    assert time.monotonic() - interrupted < 10.0
    assert "run the same command again to resume" in _log(out)
    recorded = _assert_consistent(out)
    assert len(pd.read_csv(out / "kpis.csv")) == len(recorded)
    assert evaluate(file, "--out", out, "--no-report", "--jobs", "1") == 0
    assert len(pd.read_csv(out / "kpis.csv")) == len(expand(load_campaign(file)))


def test_every_kpis_column_is_documented():
    documented = (ROOT / "docs" / "CAMPAIGN.md").read_text()
    assert [column for column in KPIS_CSV_COLUMNS if f"| `{column}` |" not in documented] == []
