"""Campaign reports from synthetic output directories whose numbers are known by construction."""

import functools
import json
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from evaluator.cosim.loop import COSIM_COLUMNS
from evaluator.kpi import FAILURE_KPIS, KPIS, RUN_KPIS, KpiSettings, compute_kpis, failure_kpis
from evaluator.report import ReportError, build_report
from evaluator.report.claims import FAILS, HOLDS, UNCHECKED, paper_claims
from evaluator.report.estimation import estimation_table
from evaluator.report.figures import _draw_runs, log_scale_interval, new_figure
from evaluator.report.results import AXES, load_results
from evaluator.report.summary import SUMMARY_COLUMNS, kpi_statistics
from evaluator.report.tables import latex_escape
from evaluator.trajectory import BASE_COLUMNS, write_timeseries

DT = 0.1
DURATION = 30.0
TURN_TIME = 25.0  # the large turn, as in Tagne Section VI
PAPER_ERRORS = {"nominal": {}, **{f"{field.lower()}_{'minus' if level < 0 else 'plus'}_{abs(level)}":
                                  {field: 1 + level / 100} for field in ("Cf", "m") for level in (-40, -20, 20, 40)}}
AXIS_DEFAULTS = {"scenario": "paper_circuit", "vehicle": "rajamani_sedan", "plant": "nonlinear", "friction": "dry",
                 "mu": "1.0", "mu_known": "True", "speed_profile": "scenario", "model_error": "nominal",
                 "sensing": "estimated"}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SAVED_COLUMNS = ("t", "x", "y", "yaw", "vx", "yaw_rate", "lateral_error", "heading_error", "curvature_ref",
                 "yaw_rate_ref", "steer", "ctrl_ke")
"""The time-series columns the report reads (the files keep only these, to stay small)."""


def series(amplitude, peak_time=TURN_TIME, steer_wiggle=0.0, chatter=0.0, ke_peak=None):
    """A run's time series: a lateral-error bump of height ``amplitude`` [m] at ``peak_time``
    [s] on a path whose curvature peaks at TURN_TIME; steering = the turn's feed-forward plus a
    3 Hz ``steer_wiggle`` and a 4.5 Hz ``chatter`` [rad]; a PBC gain peaking at ``ke_peak``."""
    t = np.arange(0.0, DURATION + DT / 2, DT)
    data = {name: np.zeros_like(t) for name in BASE_COLUMNS}
    curvature = 0.02 * np.exp(-((t - TURN_TIME) / 2.0) ** 2)
    vx = np.full_like(t, 25.0)
    yaw = np.cumsum(vx * curvature) * DT
    error = amplitude * np.exp(-((t - peak_time) / 1.5) ** 2)
    data.update(t=t, vx=vx, yaw=yaw, x=np.cumsum(vx * np.cos(yaw)) * DT, y=np.cumsum(vx * np.sin(yaw)) * DT,
                curvature_ref=curvature, yaw_rate_ref=vx * curvature,
                yaw_rate=vx * curvature + np.gradient(error, DT) / 10,
                ay=vx**2 * curvature, lateral_error=error, heading_error=np.gradient(error, DT) / 25.0,
                steer=(2.7 * curvature + steer_wiggle * np.sin(2 * np.pi * 3.0 * t)
                       + chatter * np.sin(2 * np.pi * 4.5 * t)),
                mu=np.ones_like(t), controller_time=np.full_like(t, 1e-5))
    if ke_peak is not None:
        data["ctrl_ke"] = 1.0 + (ke_peak - 1.0) * np.exp(-((t - TURN_TIME) / 1.5) ** 2)
    data.update({name: np.zeros_like(t) for name in COSIM_COLUMNS}, gap_leader=np.full_like(t, np.nan),
                ttc=np.full_like(t, np.inf))
    return pd.DataFrame(data)


@functools.lru_cache(maxsize=None)
def saved_run(shape):
    """The KPIs and the time-series file content of the run ``series(**dict(shape))``, computed
    once per shape (most runs of the claim tests are alike)."""
    frame = series(**dict(shape))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.parquet"
        write_timeseries(frame[[name for name in SAVED_COLUMNS if name in frame]], path)
        return compute_kpis(frame), path.read_bytes()


def write_campaign(out, runs, model_errors, friction=None, name="synthetic"):
    """An output directory: ``runs`` are (axes, seed, status, keyword arguments of ``series`` or
    None for a run without time series, KPI overrides)."""
    (out / "timeseries").mkdir(parents=True)
    rows = []
    for number, (axes, seed, status, shape, overrides) in enumerate(runs):
        run_id = f"run{number:03d}"
        kpis = {kpi: math.nan for kpi in (*KPIS, *FAILURE_KPIS)}
        if shape is not None:
            computed, content = saved_run(tuple(sorted(shape.items())))
            kpis = {**computed, **failure_kpis(status, series(**shape))}
            (out / "timeseries" / f"{run_id}.parquet").write_bytes(content)
        kpis.update(wall_time=1.0, real_time_factor=DURATION, **overrides)
        rows.append({"run_id": run_id, **AXIS_DEFAULTS, **axes, "seed": seed, "status": status,
                     "message": "" if status == "ok" else f"{status} at t=3.0", "sim_time": DURATION, **kpis})
    columns = ["run_id", *AXES, "seed", "status", "message", "sim_time", *KPIS, *FAILURE_KPIS, *RUN_KPIS]
    pd.DataFrame(rows)[columns].to_csv(out / "kpis.csv", index=False)
    manifest = {"campaign": name, "campaign_hash": "abc123", "model_errors": model_errors,
                "friction": friction or {"dry": 1.0}, "versions": {"lateval": "0.1.0", "sumo": "1.28.0"},
                "start": "2026-01-01T00:00:00", "end": "2026-01-01T00:10:00", "kpi_settings": KpiSettings().record()}
    (out / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")
    return out


# The paper comparison by design: every claim of Section VI holds.
PAPER_DESIGN = {
    "amplitude": {"smc": 0.06, "ii": 0.04, "pbc_pi": 0.05},   # nominal max |e| [m]
    "sensitivity": {"smc": 6.0, "ii": 1.5, "pbc_pi": 0.1},    # growth of max |e| per unit of |model error|
    "steer_wiggle": {"smc": 0.0, "ii": 0.0, "pbc_pi": 0.0003},
    "chatter": {"smc": 0.002, "ii": 0.0, "pbc_pi": 0.0},
    "ke_peak": 2.0,
    "smc_peak_time": TURN_TIME,
}


def paper_campaign(out, seeds=(0, 1), **changes):
    design = {key: (dict(value) if isinstance(value, dict) else value) for key, value in PAPER_DESIGN.items()}
    for key, value in changes.items():
        design[key].update(value) if isinstance(value, dict) else design.__setitem__(key, value)
    runs = []
    for error_name, multipliers in PAPER_ERRORS.items():
        level = sum(abs(factor - 1.0) for factor in multipliers.values())
        for controller in ("smc", "ii", "pbc_pi"):
            for seed in seeds:
                growth = 1 + design["sensitivity"][controller] * level
                amplitude = design["amplitude"][controller] * growth * (1 + 0.05 * seed)
                shape = {"amplitude": amplitude, "steer_wiggle": design["steer_wiggle"][controller],
                         "peak_time": design["smc_peak_time"] if controller == "smc" and level else TURN_TIME,
                         "chatter": design["chatter"][controller],
                         "ke_peak": design["ke_peak"] if controller == "pbc_pi" else None}
                runs.append(({"controller": controller, "model_error": error_name}, seed, "ok", shape, {}))
    return write_campaign(out, runs, PAPER_ERRORS, name="paper_comparison")


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory):
    out = paper_campaign(tmp_path_factory.mktemp("paper") / "out")
    build_report(out)
    return out


@pytest.fixture(scope="module")
def grid_dir(tmp_path_factory):
    """Friction x speed x 2 controllers x 3 seeds; ii on wet/fast diverges once; TTC partly inf."""
    runs = []
    for friction, mu in (("dry", "1.0"), ("wet", "0.7")):
        for speed, gain in (("slow", 1.0), ("fast", 1.6)):
            for controller, base in (("ii", 0.03), ("pbc_pi", 0.04)):
                for seed in (0, 1, 2):
                    failed = (friction, speed, controller, seed) == ("wet", "fast", "ii", 1)
                    amplitude = base * gain / float(mu) * (1 + 0.1 * seed)
                    ttc = math.inf if seed == 0 else 4.0 + seed
                    runs.append(({"controller": controller, "friction": friction, "mu": mu, "speed_profile": speed,
                                  "scenario": "ring"}, seed, "diverged" if failed else "ok",
                                 {"amplitude": amplitude, "ke_peak": 2.0 if controller == "pbc_pi" else None},
                                 {"min_time_to_collision": ttc}))
    out = write_campaign(tmp_path_factory.mktemp("grid") / "out", runs, {"nominal": {}},
                         friction={"wet": 0.7, "dry": 1.0})
    build_report(out)
    return out


def read_summary(out):
    numbers = SUMMARY_COLUMNS[len(AXES):]
    return pd.read_csv(out / "summary.csv", keep_default_na=False, na_values={name: [""] for name in numbers},
                       dtype={axis: str for axis in AXES})


# --- summary numbers -----------------------------------------------------------------------


@pytest.mark.parametrize("fixture", ["paper_dir", "grid_dir"])
def test_summary_matches_independent_statistics(fixture, request):
    out = request.getfixturevalue(fixture)
    kpis = pd.read_csv(out / "kpis.csv", dtype={axis: str for axis in AXES}, keep_default_na=False,
                       na_values={kpi: [""] for kpi in KPIS})
    summary = read_summary(out)
    assert tuple(summary.columns) == SUMMARY_COLUMNS
    assert len(summary) == len(kpis.groupby(list(AXES)))
    for _, cell in summary.iterrows():
        runs = kpis[(kpis[list(AXES)] == cell[list(AXES)]).all(axis=1)]
        ok = runs[runs["status"] == "ok"]
        assert cell["runs"] == len(runs)
        assert cell["success_rate"] == pytest.approx(len(ok) / len(runs))
        for kpi in ("max_abs_lateral_error", "rms_steer_rate", "min_time_to_collision"):
            finite = ok[kpi].to_numpy(dtype=float)
            finite = finite[np.isfinite(finite)]
            assert cell[f"{kpi}_n"] == finite.size
            if finite.size == 0:
                assert cell[f"{kpi}_mean"] == math.inf  # all inf: never closing in
                continue
            assert cell[f"{kpi}_mean"] == pytest.approx(finite.mean(), rel=1e-12)
            if finite.size > 1:
                half = stats.t.ppf(0.975, finite.size - 1) * finite.std(ddof=1) / math.sqrt(finite.size)
                assert cell[f"{kpi}_ci95"] == pytest.approx(half, rel=1e-9)
            else:
                assert math.isnan(cell[f"{kpi}_ci95"])


def test_degradation_ratio_is_against_the_same_controller_at_nominal(paper_dir):
    summary = read_summary(paper_dir)
    for _, cell in summary.iterrows():
        nominal = summary[(summary["controller"] == cell["controller"]) & (summary["model_error"] == "nominal")].iloc[0]
        expected = cell["max_abs_lateral_error_mean"] / nominal["max_abs_lateral_error_mean"]
        assert cell["max_abs_lateral_error_ratio"] == pytest.approx(expected, rel=1e-12)
    smc = summary[(summary["controller"] == "smc") & (summary["model_error"] == "cf_minus_40")].iloc[0]
    assert smc["max_abs_lateral_error_ratio"] == pytest.approx(1 + 6.0 * 0.4, rel=1e-3)  # by design


def test_failed_runs_count_in_success_rate_and_status_table(grid_dir):
    summary = read_summary(grid_dir)
    cell = summary[(summary["controller"] == "ii") & (summary["friction"] == "wet")
                   & (summary["speed_profile"] == "fast")].iloc[0]
    assert (cell["runs"], cell["n_ok"], cell["n_diverged"]) == (3, 2, 1)
    assert cell["success_rate"] == pytest.approx(2 / 3)
    assert cell["max_abs_lateral_error_n"] == 2
    text = (grid_dir / "summary.md").read_text()
    assert "[2/3 ok; †" in text and "| ii | 11 | 1 | 0 | 0 | 0 | 0 | 0 | 12 |" in text
    # frictions follow the manifest's order (wet first), not the alphabet
    assert summary["friction"].tolist().index("wet") < summary["friction"].tolist().index("dry")


def test_kpi_statistics_handle_infinities():
    mean, half, count = kpi_statistics(np.array([2.0, math.inf, 4.0, math.nan]))
    assert (mean, count) == (3.0, 2)
    assert half == pytest.approx(stats.t.ppf(0.975, 1) * math.sqrt(2) / math.sqrt(2))
    assert kpi_statistics(np.array([math.inf, math.inf]))[:1] == (math.inf,)
    assert math.isnan(kpi_statistics(np.array([math.inf, -math.inf]))[0])
    assert math.isnan(kpi_statistics(np.array([math.nan]))[0])


def test_markdown_and_latex_tables(paper_dir, grid_dir):
    summary_md = (paper_dir / "summary.md").read_text()
    assert "| Cf -40 % | 0.0656 ± 0.02 (×1.6) |" in summary_md  # mean ± CI (×ratio), ii first
    assert "Student-t" in summary_md and "never closes in" in summary_md and "× nominal" in summary_md
    assert "× nominal" not in (grid_dir / "summary.md").read_text()  # no model errors, no ratio
    tex = (paper_dir / "summary.tex").read_text()
    body = "\n".join(line for line in tex.splitlines() if not line.startswith("%"))
    assert r"\begin{tabular}" in body and r"pbc\_pi" in body and r"Cf -40 \%" in body and r"$\pm$" in body
    assert "_" not in body.replace(r"\_", "") and "|" not in body


def test_latex_escape():
    assert latex_escape(r"a_b & 50% {x} ~ ^ \ # $ | ± ×") == (
        r"a\_b \& 50\% \{x\} \textasciitilde{} \textasciicircum{} \textbackslash{} \# \$ \textbar{} $\pm$ $\times$")


# --- figures -------------------------------------------------------------------------------


def png_size(data):
    """Width and height [px] from a PNG's IHDR chunk."""
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def assert_figures(out, expected):
    report = (out / "report.md").read_text()
    written = sorted(path.name for path in (out / "figures").glob("*.png"))
    assert written == sorted(expected)
    assert sorted(path.name for path in (out / "figures").glob("*.pdf")) == sorted(
        name.replace(".png", ".pdf") for name in expected)
    for name in written:
        data = (out / "figures" / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000
        assert (out / "figures" / name.replace(".png", ".pdf")).read_bytes().startswith(b"%PDF-")
        assert f"](figures/{name})" in report and f"](figures/{name.replace('.png', '.pdf')})" in report
        if name.startswith("steering_"):
            assert png_size(data) == (7.5 * 200, 4.0 * 200)  # 7.5 x 4 inch at 200 dpi
    return report


def test_paper_figures_are_written_and_referenced(paper_dir):
    report = assert_figures(paper_dir, [f"{kind}_paper_circuit.png" for kind in
                                        ("tracking", "steering", "pbc_gain", "model_error")])
    assert "Max lateral error over friction and speed profile, paper_circuit: skipped" in report
    assert "### Paths, lateral and yaw-rate errors, paper_circuit (cf. Tagne Fig. 9)" in report


GRID_CONDITIONS = [f"{friction}_{speed}" for friction in ("dry", "wet") for speed in ("slow", "fast")]


def test_friction_speed_campaign_draws_every_friction_and_speed(grid_dir):
    report = assert_figures(grid_dir, ["friction_speed_ring.png"] + [
        f"{kind}_ring_{condition}.png" for kind in ("tracking", "steering", "pbc_gain")
        for condition in GRID_CONDITIONS])
    assert "no model error of a single parameter" in report
    assert "The paper's claims" not in report and "Tagne Fig" not in report
    assert "### Steering angle, ring_wet_fast\n" in report
    # Each controller drawn at its representative seed: ii's ok seeds 0 and 2 (seed 1 diverged),
    # the lower median of the two is seed 0; pbc_pi's error grows with the seed: median seed 1.
    assert "Runs: friction wet (mu 0.7); speed_profile fast; representative seed ii 0, pbc_pi 1." in report


def test_where_chooses_the_condition_drawn(grid_dir, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(grid_dir, out)
    shutil.rmtree(out / "figures")
    build_report(out, ["friction=wet", "speed_profile=fast", "seed=1"])  # = evaluate report DIR --where ...
    report = assert_figures(out, [f"{kind}_ring_wet_fast.png" for kind in ("tracking", "steering", "pbc_gain")])
    assert "Figures drawn for friction=wet, speed_profile=fast, seed=1" in report
    assert "Runs: friction wet (mu 0.7); speed_profile fast; seed 1." in report
    assert "ring has 1 friction(s)" in report  # the heatmap needs the frictions that --where left out
    for bad, message in ((["friction=icy"], "friction has no value 'icy' in .*; values: wet, dry"),
                         (["colour=red"], "give AXIS=VALUE with AXIS one of scenario,"),
                         (["seed=0", "seed=1"], "seed is already '0'")):
        with pytest.raises(ReportError, match=message):
            build_report(out, bad)


def test_failed_runs_do_not_set_the_y_limits():
    t = np.arange(0.0, 10.0, 0.1)
    ok = pd.Series({"controller": "smc", "status": "ok"}), pd.DataFrame({"t": t, "e": 0.1 * np.sin(t)})
    failed = (pd.Series({"controller": "ii", "status": "diverged"}),
              pd.DataFrame({"t": t[:60], "e": np.exp(t[:60])}))  # 400 m at t = 5.9 s
    figure, axes = new_figure(1, 1, (4.0, 3.0))
    _draw_runs(axes[0, 0], (ok, failed), "t", "e")
    low, high = axes[0, 0].get_ylim()
    e_min, e_max = (0.1 * np.sin(t)).min(), (0.1 * np.sin(t)).max()  # the ok run's range, 5 % margin
    assert (low, high) == pytest.approx((e_min - 0.05 * (e_max - e_min), e_max + 0.05 * (e_max - e_min)))
    lines = axes[0, 0].get_lines()
    assert len(lines) == 3 and lines[1].get_xdata()[-1] == t[59]  # the failed run up to where it failed
    assert tuple(lines[2].get_xydata()[0]) == (t[59], high)  # its x, kept inside the limits


def test_log_scale_intervals_stay_above_zero_and_match_the_t_interval_when_narrow():
    low, high = log_scale_interval(np.array([0.01, 1.0, 0.0, 0.5]), np.array([0.02, 0.01, 0.0, np.nan]))
    assert low[0] == pytest.approx(0.01 * math.exp(-2.0)) and high[0] == pytest.approx(0.01 * math.exp(2.0))
    assert 0 < low[0] < 0.01 - 0.02 + 0.02  # mean - half would be -0.01
    assert low[1] == pytest.approx(1.0 - 0.01, abs=1e-4) and high[1] == pytest.approx(1.0 + 0.01, abs=1e-4)
    assert np.isnan(low[2:]).all() and np.isnan(high[2:]).all()


# --- the paper's claims --------------------------------------------------------------------


def verdicts(out):
    (measured,) = paper_claims(load_results(out))
    return {claim.topic: claim.verdict for claim in measured.claims}


def test_claims_hold_on_data_built_to_satisfy_them(paper_dir):
    assert set(verdicts(paper_dir).values()) == {HOLDS}
    report, summary = (paper_dir / "report.md").read_text(), (paper_dir / "summary.md").read_text()
    for text in (report, summary):
        section = text.split("## The paper's claims, re-measured", 1)[1]
        assert section.count(": holds.") == 11 and "does not hold" not in section
    assert "smc ×3.4 (Cf -40 %)" in report  # numbers, not fixed text


@pytest.mark.parametrize("changes, topic", [
    ({"amplitude": {"pbc_pi": 0.12}}, "Nominal accuracy"),
    ({"amplitude": {"ii": 0.07}}, "Smallest error"),
    ({"chatter": {"pbc_pi": 0.004}}, "Steering without chattering"),
    ({"steer_wiggle": {"ii": 0.001}}, "Smoothest steering"),
    ({"ke_peak": 4.0}, "PBC gain in the large turn"),
    ({"sensitivity": {"ii": 20.0}}, "I&I and PBC-PI at the largest Cf errors"),
    ({"sensitivity": {"pbc_pi": 1.0}}, "PBC-PI insensitive to the model"),
    ({"sensitivity": {"ii": 11.0}}, "I&I below SMC under model errors"),
    ({"sensitivity": {"smc": 1.0}}, "SMC degrades most"),
    ({"smc_peak_time": 5.0}, "SMC peak in the large turn"),
])
def test_claim_verdict_flips_with_the_data(tmp_path, changes, topic):
    result = verdicts(paper_campaign(tmp_path / "out", seeds=(0,), **changes))
    assert result[topic] == FAILS
    assert sum(verdict == HOLDS for verdict in result.values()) >= 7


def test_a_diverged_run_fails_the_bound_claims(tmp_path):
    out = paper_campaign(tmp_path / "out", seeds=(0,))
    kpis = pd.read_csv(out / "kpis.csv", dtype=str, keep_default_na=False)
    kpis.loc[(kpis["controller"] == "ii") & (kpis["model_error"] == "cf_plus_40"), "status"] = "diverged"
    kpis.to_csv(out / "kpis.csv", index=False)
    (measured,) = paper_claims(load_results(out))
    claims = {claim.topic: claim for claim in measured.claims}
    assert claims["I&I and PBC-PI at the largest Cf errors"].verdict == FAILS
    assert "ii failed (diverged)" in claims["I&I and PBC-PI at the largest Cf errors"].finding
    assert claims["Nominal accuracy"].verdict == HOLDS


def test_without_time_series_the_claims_that_need_them_are_unchecked(tmp_path):
    out = paper_campaign(tmp_path / "out", seeds=(0,))
    for path in (out / "timeseries").iterdir():
        path.unlink()
    build_report(out)
    result = verdicts(out)
    assert result["PBC gain in the large turn"] == result["SMC peak in the large turn"] == UNCHECKED
    assert sum(verdict == HOLDS for verdict in result.values()) == 9
    report = assert_figures(out, ["model_error_paper_circuit.png"])  # from kpis.csv alone
    assert "has no time-series file" in report and report.count(": skipped: ") == 4


# --- small and broken directories ----------------------------------------------------------


def test_campaign_with_one_value_per_axis_builds(tmp_path):
    out = write_campaign(tmp_path / "out", [({"controller": "ii"}, 0, "ok", {"amplitude": 0.05}, {})], {"nominal": {}})
    build_report(out)
    report = assert_figures(out, ["tracking_paper_circuit.png", "steering_paper_circuit.png"])
    assert "logs the PBC gain" in report and "The paper's claims" not in report
    assert len(read_summary(out)) == 1
    assert "seed 0" in (out / "summary.md").read_text()


def test_directory_without_kpis_is_a_report_error(tmp_path):
    out = write_campaign(tmp_path / "out", [({"controller": "ii"}, 0, "ok", None, {})], {"nominal": {}})
    (out / "kpis.csv").unlink()
    with pytest.raises(ReportError, match=r"kpis\.csv: missing"):
        build_report(out)


@pytest.mark.parametrize("column, value, message", [
    ("status", "exploded", "unknown status 'exploded'"),
    ("run_id", "run000", "run id run000 appears more than once"),
    ("model_error", "cf_minus_10", "model error 'cf_minus_10' of kpis.csv is not in model_errors"),
    ("seed", "one", "column seed must hold integers"),
])
def test_malformed_kpis_name_the_file(tmp_path, column, value, message):
    runs = [({"controller": "ii"}, seed, "ok", None, {}) for seed in (0, 1)]
    out = write_campaign(tmp_path / "out", runs, {"nominal": {}})
    kpis = pd.read_csv(out / "kpis.csv", dtype=str, keep_default_na=False)
    kpis.loc[1, column] = value
    kpis.to_csv(out / "kpis.csv", index=False)
    with pytest.raises(ReportError, match=message) as error:
        build_report(out)
    assert str(out) in str(error.value) and "\n" not in str(error.value)


def test_importing_the_report_does_not_import_matplotlib():
    code = "import sys, evaluator.report; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_campaign_where_most_runs_fail_still_compares_controllers(tmp_path):
    # Per controller 4 seeds, 3 of which collide after 10, 20 and 30 s of tracking (the time
    # series cut there); smc tracks with 0.05 m bumps, ii with 0.02 m: the failed runs' own
    # KPIs must keep them apart, with their time and distance to failure.
    runs, ran = [], {1: 10.0, 2: 20.0, 3: 30.0}
    for controller, amplitude in (("smc", 0.05), ("ii", 0.02)):
        for seed in range(4):
            status = "collision" if seed in ran else "ok"
            overrides = {"time_to_failure": ran[seed], "distance_to_failure": 25.0 * ran[seed]} if seed in ran else {}
            runs.append(({"controller": controller}, seed, status, {"amplitude": amplitude * (1 + 0.1 * seed)},
                         overrides))
    out = write_campaign(tmp_path / "out", runs, {"nominal": {}})
    build_report(out)
    summary = read_summary(out).set_index("controller")
    kpis = pd.read_csv(out / "kpis.csv")
    for controller in ("smc", "ii"):
        failed = kpis[(kpis.controller == controller) & (kpis.status != "ok")]
        cell = summary.loc[controller]
        assert (cell["n_ok"], cell["n_failed"], cell["n_collision"]) == (1, 3, 3)
        assert cell["max_abs_lateral_error_failed_mean"] == pytest.approx(failed.max_abs_lateral_error.mean(), rel=1e-12)
        assert cell["max_abs_lateral_error_failed_n"] == 3
        assert cell["time_to_failure_failed_mean"] == pytest.approx(20.0)
        assert cell["distance_to_failure_failed_mean"] == pytest.approx(500.0)
        assert cell["time_to_failure_mean"] == math.inf  # the ok run never failed
    smc, ii = (summary.loc[name, "max_abs_lateral_error_failed_mean"] for name in ("smc", "ii"))
    assert smc == pytest.approx(0.05 * 1.2) and ii == pytest.approx(0.02 * 1.2)  # means of 1.1, 1.2, 1.3
    text = (out / "summary.md").read_text()
    assert "[1/4 ok; †0.06 over 20 s]" in text and "[1/4 ok; †0.024 over 20 s]" in text
    assert "| smc † | 3 | 3 collision | 0.06 |" in text and "| 20 | 500 |" in text
    assert "†: mean over the cell's runs that did not end ok" in text
    assert r"\dag{}" in (out / "summary.tex").read_text()


def test_the_representative_run_has_the_common_status_and_the_median_error():
    """Worked by hand: three seeds ok with max |e| 0.03, 0.01, 0.02 and one left_road: the ok
    run of median error is seed 2 (0.02). Two left_road against one ok: the left_road run of the
    lower median error (seed 1 of 0.9 and 2.5). A tie of one ok and one diverged: ok, the
    earlier status."""
    from evaluator.report.figures import representative_run

    def runs(*cells):
        return pd.DataFrame([{"seed": seed, "status": status, "max_abs_lateral_error": error}
                             for seed, status, error in cells])

    assert representative_run(runs((0, "ok", 0.03), (1, "ok", 0.01), (2, "ok", 0.02), (3, "left_road", 2.0)))["seed"] == 2
    assert representative_run(runs((0, "ok", 0.01), (1, "left_road", 0.9), (2, "left_road", 2.5)))["seed"] == 1
    assert representative_run(runs((0, "diverged", 3.1), (1, "ok", 0.05)))["seed"] == 1


def test_claims_are_checked_once_per_pbc_pi_variant(tmp_path):
    """The paper's pbc_pi leaves the road in every run, a variant of it (pbc_pi_margin, defined in
    the manifest's axes) does not: the claims that need PBC-PI cannot be checked with the first
    and hold with the second, whose name the findings use."""
    out = paper_campaign(tmp_path / "out", seeds=(0,))
    kpis = pd.read_csv(out / "kpis.csv", dtype=str, keep_default_na=False)
    variant = kpis[kpis["controller"] == "pbc_pi"].copy()
    variant["controller"] = "pbc_pi_margin"
    variant["run_id"] = variant["run_id"] + "m"
    for run_id in variant["run_id"]:
        shutil.copy(out / "timeseries" / f"{run_id[:-1]}.parquet", out / "timeseries" / f"{run_id}.parquet")
    kpis.loc[kpis["controller"] == "pbc_pi", "status"] = "left_road"
    pd.concat([kpis, variant]).to_csv(out / "kpis.csv", index=False)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["axes"] = {"controllers": {name: {"controller": name, "gains": {}} for name in ("smc", "ii", "pbc_pi")}
                        | {"pbc_pi_margin": {"controller": "pbc_pi", "gains": {"lam": 0.5}}}}
    (out / "manifest.json").write_text(json.dumps(manifest))
    paper, margin = paper_claims(load_results(out))
    assert (paper.pbc, margin.pbc) == ("pbc_pi", "pbc_pi_margin")
    assert {claim.topic: claim.verdict for claim in paper.claims}["PBC-PI insensitive to the model"] == UNCHECKED
    assert {claim.verdict for claim in margin.claims} == {HOLDS}
    nominal = next(claim for claim in margin.claims if claim.topic == "Nominal accuracy")
    assert "pbc_pi_margin 5.0 cm" in nominal.finding and "pbc_pi " not in nominal.finding
    build_report(out)
    assert "### Scenario paper_circuit, PBC-PI as pbc_pi_margin" in (out / "report.md").read_text()


# The state-estimation section against numbers worked out by hand.
def _run(controller, sensing, seed, beta_error, beta_rms, rate_error, rate_rms, status="ok"):
    return ({"controller": controller, "sensing": sensing}, seed, status, None,
            {"rms_sideslip_estimate_error": beta_error, "rms_sideslip": beta_rms,
             "rms_lateral_error_rate_estimate_error": rate_error, "rms_lateral_error_rate": rate_rms})


@pytest.fixture(scope="module")
def estimation_dir(tmp_path_factory):
    runs = [
        # smc estimated: errors 0.4 and 0.6 mrad of sideslips 4 and 12 mrad RMS (10 % and 5 %:
        # mean 7.5 %), e_dot errors 0.006 and 0.010 m/s of 0.02 and 0.02 (30 %, 50 %: 40 %).
        _run("smc", "estimated", 0, 4e-4, 4e-3, 0.006, 0.02),
        _run("smc", "estimated", 1, 6e-4, 12e-3, 0.010, 0.02),
        # a failed run is left out, whatever its numbers
        _run("smc", "estimated", 2, 1.0, 1e-3, 1.0, 0.01, status="left_road"),
        # ii estimated: one run, and the ideal runs give zero error
        _run("ii", "estimated", 0, 3e-4, 6e-3, 0.008, 0.016),
        _run("smc", "ideal", 0, 0.0, 5e-3, 0.0, 0.02),
        _run("ii", "ideal", 0, 0.0, 5e-3, 0.0, 0.02),
    ]
    return write_campaign(tmp_path_factory.mktemp("estimation"), runs, {"nominal": {}})


def test_rows_are_means_over_ok_runs_of_the_errors_and_of_the_relative_errors(estimation_dir):
    table = estimation_table(load_results(estimation_dir))
    assert table.header == ("sensing", "controller", "ok runs", "RMS sideslip error [mrad]",
                            "sideslip error / RMS sideslip [%]", "RMS e_dot error [m/s]",
                            "e_dot error / RMS e_dot [%]")
    rows = {row[:2]: row[2:] for row in table.rows}
    assert rows[("estimated", "smc")] == ("2", "0.5", "7.5", "0.008", "40")
    assert rows[("estimated", "ii")] == ("1", "0.3", "5", "0.008", "50")
    assert rows[("ideal", "smc")] == rows[("ideal", "ii")] == ("1", "0", "0", "0", "0")
    assert len(rows) == 4


def test_report_has_the_section(estimation_dir):
    build_report(estimation_dir)
    report = (estimation_dir / "report.md").read_text(encoding="utf-8")
    section = report[report.index("## State estimation"):report.index("## Figures")]
    assert "| estimated | smc | 2 | 0.5 | 7.5 | 0.008 | 40 |" in section
