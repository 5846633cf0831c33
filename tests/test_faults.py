"""Fault injection on the campaign runner: runs that hang, exit or segfault, signals, kills,
a busy folder, damaged outputs, a full disk, a missing network. SUMO-backed, short runs.

The faulty controllers are the plug-in ``tests/plugins/faulty_plugin.py``; each steers
straight until ``fail_after`` and then fails. Processes are found through ``/proc`` by the
session id of the ``evaluate`` started in its own session (every worker shares it).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from evaluator.campaign.expand import expand
from evaluator.campaign.schema import load_campaign
from evaluator.campaign.store import KPIS_FILE, MANIFEST_FILE, RUNS_DIR, TIMING_COLUMNS, rebuild_kpis
from evaluator.cli import main
from evaluator.exit_codes import ExitCode
from evaluator.trajectory import TIMESERIES_SUFFIX

PLUGINS = Path(__file__).parent / "plugins"
sys.path.insert(0, str(PLUGINS))  # the fork server's workers inherit it

FAULTS = """\
name: faults
plugins: [faulty_plugin]
scenarios: [straight]
controllers: [smc, {name: exits, controller: test_exit, gains: {fail_after: 0.3}},
              {name: segfaults, controller: test_segfault, gains: {fail_after: 0.3}}, ii]
duration: 1.0
"""
HANGS = """\
name: hangs
plugins: [faulty_plugin]
scenarios: [straight]
controllers: [smc, {name: hangs, controller: test_hang, gains: {fail_after: 0.2}}, ii]
duration: 1.0
execution: {time_limit: 5}
"""
STEADY = """\
name: steady
scenarios: [straight]
controllers: [smc, ii]
sensing: [noisy]
seeds: [0, 1, 2]
duration: 2.0
"""


def write(folder: Path, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "campaign.yaml"
    path.write_text(text)
    return path


def evaluate(*args) -> int:
    return main([str(arg) for arg in args])


def statuses(out: Path) -> dict[str, str]:
    kpis = pd.read_csv(out / KPIS_FILE)
    return dict(zip(kpis["controller"], kpis["status"]))


def without_timing(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / KPIS_FILE).drop(columns=list(TIMING_COLUMNS))


def strict(text: str):
    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")
    return json.loads(text, parse_constant=refuse)


def assert_strict_json(out: Path) -> int:
    files = list(out.rglob("*.json"))
    for path in files:
        strict(path.read_text())
    return len(files)


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()  # state, ppid, pgrp, session, ...


def session_processes(session: int) -> list[int]:
    """Live (not zombie) processes of a session."""
    found = []
    for name in os.listdir("/proc"):
        if name.isdigit() and (fields := _stat(int(name))) is not None:
            if int(fields[3]) == session and fields[0] != "Z":
                found.append(int(name))
    return found


def workers(parent: int) -> list[int]:
    """Worker processes of the campaign ``parent``: children of its fork server."""
    live = [pid for pid in session_processes(parent) if pid != parent]
    servers = [pid for pid in live if int(_stat(pid)[1]) == parent
               and "forkserver" in Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")]
    return [pid for pid in live if servers and int(_stat(pid)[1]) in servers]


def start(file: Path, out: Path, *options, umask: int = 0o022) -> subprocess.Popen:
    log = open(out.with_suffix(".log"), "w")
    return subprocess.Popen([sys.executable, "-m", "evaluator.cli", str(file), "--out", str(out), "--no-report",
                             *options], start_new_session=True, stdout=subprocess.DEVNULL, stderr=log,
                            preexec_fn=lambda: os.umask(umask))


def wait_until(condition, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.02)
    raise AssertionError(f"not within {timeout} s: {what}")


def records(out: Path) -> int:
    folder = out / RUNS_DIR
    return len([p for p in folder.iterdir() if p.suffix == ".json"]) if folder.is_dir() else 0


def gone(session: int, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not session_processes(session):
            return True
        time.sleep(0.05)
    return False


# ------------------------------------------------------------------ runs that fail


def test_a_never_returning_controller_ends_timeout_and_the_campaign_finishes(tmp_path, capsys):
    started = time.monotonic()
    assert evaluate(write(tmp_path, HANGS), "--out", tmp_path / "out", "--jobs", "1", "--no-report") == ExitCode.OK
    elapsed = time.monotonic() - started
    assert statuses(tmp_path / "out") == {"smc": "ok", "hangs": "timeout", "ii": "ok"}
    kpis = pd.read_csv(tmp_path / "out" / KPIS_FILE).set_index("controller")
    assert "wall-clock limit 5 s exceeded" in kpis.loc["hangs", "message"]
    assert 5.0 <= kpis.loc["hangs", "wall_time"] <= 5.0 + 3.0  # ended within the grace of its limit
    assert elapsed < 60.0


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_run_that_exits_or_segfaults_fails_alone(jobs, tmp_path, capsys):
    out = tmp_path / "out"
    assert evaluate(write(tmp_path, FAULTS), "--out", out, "--jobs", jobs, "--no-report") == ExitCode.RUN_ERRORS
    assert statuses(out) == {"smc": "ok", "exits": "error", "segfaults": "error", "ii": "ok"}
    kpis = pd.read_csv(out / KPIS_FILE).set_index("controller")
    assert kpis.loc["exits", "message"].startswith("worker process exited with code 3 during this run")
    assert kpis.loc["segfaults", "message"].startswith("worker process died with signal 11 (SIGSEGV) during this run")
    assert assert_strict_json(out) == 1 + 4  # the manifest and the records


def test_fail_fast_stops_at_the_first_error(tmp_path, capsys):
    out = tmp_path / "out"
    assert evaluate(write(tmp_path, FAULTS), "--out", out, "--jobs", 1, "--fail-fast") == ExitCode.RUN_ERRORS
    assert statuses(out) == {"smc": "ok", "exits": "error"}
    assert "stopped at the first error (--fail-fast): 2 of 4 runs recorded" in capsys.readouterr().err


# ------------------------------------------------------------------ signals, kills, the lock


def test_sigterm_stops_with_one_line_and_leaves_no_process_and_files_follow_the_umask(tmp_path):
    file, out = write(tmp_path, STEADY), tmp_path / "out"
    process = start(file, out, "--jobs", "2", umask=0o027)
    wait_until(lambda: records(out) >= 1, 60, "a first record")
    os.kill(process.pid, signal.SIGTERM)
    assert process.wait(timeout=20) == ExitCode.SIGTERM
    log = out.with_suffix(".log").read_text().strip().splitlines()
    recorded = records(out)
    assert log == [f"interrupted: {recorded} of 6 runs recorded; run the same command again to resume"]
    assert len(pd.read_csv(out / KPIS_FILE)) == recorded
    assert gone(process.pid, 5.0)
    written = [out / MANIFEST_FILE, out / KPIS_FILE, out / "campaign.yaml", *(out / RUNS_DIR).iterdir(),
               *(out / "timeseries").iterdir()]
    assert {oct(path.stat().st_mode & 0o777) for path in written} == {oct(0o640)}


def test_parent_sigkill_leaves_no_process_and_a_second_campaign_on_a_busy_folder_exits_2(tmp_path, capsys):
    file, out = write(tmp_path, STEADY), tmp_path / "out"
    process = start(file, out, "--jobs", "2")
    wait_until(lambda: records(out) >= 1, 60, "a first record")
    asked = time.monotonic()
    assert evaluate(file, "--out", out, "--no-report") == ExitCode.BAD_INPUT
    assert time.monotonic() - asked < 5.0
    err = capsys.readouterr().err.strip()
    assert f"in use by another campaign (pid {process.pid} on " in err and "\n" not in err
    assert len(workers(process.pid)) == 2
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert gone(process.pid, 10.0), session_processes(process.pid)
    assert evaluate(file, "--out", out, "--no-report") == ExitCode.OK  # the dead holder's lock is taken over
    assert len(pd.read_csv(out / KPIS_FILE)) == 6


def test_a_killed_worker_changes_no_result(tmp_path, capsys):
    file = write(tmp_path, STEADY)
    reference = tmp_path / "reference"
    assert evaluate(file, "--out", reference, "--jobs", "2", "--no-report") == ExitCode.OK
    out = tmp_path / "out"
    process = start(file, out, "--jobs", "2")
    wait_until(lambda: records(out) >= 2 and workers(process.pid), 60, "two records and a worker")
    os.kill(workers(process.pid)[0], signal.SIGKILL)
    assert process.wait(timeout=60) == ExitCode.OK
    pd.testing.assert_frame_equal(without_timing(out), without_timing(reference))


# ------------------------------------------------------------------ damaged outputs


def test_damaged_outputs_are_repaired_by_a_rerun_and_never_give_a_partial_report(tmp_path, capsys):
    file, out = write(tmp_path, STEADY.replace("seeds: [0, 1, 2]", "seeds: [0, 1]")), tmp_path / "out"
    assert evaluate(file, "--out", out, "--jobs", "2", "--no-report") == ExitCode.OK
    complete = (out / KPIS_FILE).read_text()
    results = without_timing(out)
    ids = [spec.run_id for spec in expand(load_campaign(file))]

    (out / KPIS_FILE).write_text(complete[: len(complete) // 2])  # a truncated kpis.csv: the report rebuilds it
    assert rebuild_kpis(out) == 4 and (out / KPIS_FILE).read_text() == complete
    (out / KPIS_FILE).write_text(complete[: len(complete) // 2])  # and so does a rerun
    capsys.readouterr()
    assert evaluate(file, "--out", out, "--no-report") == ExitCode.OK
    assert "4 runs, 0 run now, 4 already done" in capsys.readouterr().err
    assert (out / KPIS_FILE).read_text() == complete

    series = out / "timeseries" / f"{ids[1]}{TIMESERIES_SUFFIX}"
    series.unlink()  # a deleted time series: the report refuses, a rerun runs that run again
    assert evaluate("report", out) == ExitCode.BAD_INPUT
    assert "1 of 4 runs have no valid record" in capsys.readouterr().err
    assert not (out / "report.md").exists()
    assert evaluate(file, "--out", out, "--no-report") == ExitCode.OK
    assert "4 runs, 1 run now, 3 already done, 1 rerun" in capsys.readouterr().err and series.is_file()

    data = series.read_bytes()  # a damaged one: the same
    series.write_bytes(data[:100] + bytes(200) + data[300:])
    assert evaluate(file, "--out", out, "--no-report") == ExitCode.OK
    assert "1 run now" in capsys.readouterr().err

    text = (out / MANIFEST_FILE).read_text()  # a truncated manifest: rebuilt from the records
    (out / MANIFEST_FILE).write_text(text[: len(text) // 3])
    assert evaluate(file, "--out", out, "--no-report") == ExitCode.OK
    assert "0 run now, 4 already done" in capsys.readouterr().err
    manifest = strict((out / MANIFEST_FILE).read_text())
    assert manifest["run_ids"] == ids and manifest["manifest_rebuilt"] is not None
    pd.testing.assert_frame_equal(without_timing(out), results)  # the rerun runs are the same runs
    assert assert_strict_json(out) == 1 + 4


def test_a_write_error_is_one_line_with_its_exit_code(tmp_path, capsys, monkeypatch):
    from evaluator import files

    file, out = write(tmp_path, STEADY.replace("seeds: [0, 1, 2]", "seeds: [0]")), tmp_path / "out"
    real = files.tempfile.mkstemp

    def full(*args, dir=None, prefix="", **kwargs):  # the disk fills up when the first record is written
        if prefix.startswith(".") and Path(dir).name == RUNS_DIR:
            raise OSError(28, "No space left on device")
        return real(*args, dir=dir, prefix=prefix, **kwargs)

    monkeypatch.setattr(files.tempfile, "mkstemp", full)
    assert evaluate(file, "--out", out, "--jobs", 1) == ExitCode.WRITE_ERROR
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: cannot write {out / RUNS_DIR}/") and err.endswith(": No space left on device")
    assert "\n" not in err and records(out) == 0


# ------------------------------------------------------------------ bad input up front


def test_a_missing_network_is_exit_2_at_validate_and_nothing_is_written(tmp_path, capsys):
    scenario = tmp_path / "road"
    root = Path(__file__).resolve().parents[1] / "sumo_nets" / "straight"
    scenario.mkdir()
    for path in root.iterdir():
        if not path.name.endswith(".net.xml"):
            (scenario / path.name).write_bytes(path.read_bytes())
    file = write(tmp_path, "name: broken\nscenarios: [road]\ncontrollers: [smc]\n")
    assert evaluate("validate", file) == ExitCode.BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert "scenarios[0]:" in err and "straight.net.xml, which does not exist" in err and "\n" not in err
    assert evaluate(file, "--out", tmp_path / "out") == ExitCode.BAD_INPUT
    assert not (tmp_path / "out").exists()
