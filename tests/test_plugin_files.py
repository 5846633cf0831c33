"""Plug-ins from .py files: loaded by path, part of the run identity; model-free controllers
run once per case of the other axes in a model-error sweep."""

from pathlib import Path

import pandas as pd
import pytest

from controllers.registry import controller_names, load_plugins, plugin_digest
from evaluator.campaign.expand import expand
from evaluator.campaign.schema import load_campaign
from evaluator.cli import main
from evaluator.errors import ConfigError

PLUGIN = (Path(__file__).parent / "plugins" / "proportional_plugin.py").read_text(encoding="utf-8")


def pd_file(k_e: float, name: str) -> str:
    """The shipped test plug-in's proportional law with gain ``k_e`` [rad/m], registered as ``name``."""
    assert "k_e: float = 0.05" in PLUGIN and '"test_proportional"' in PLUGIN
    return PLUGIN.replace("k_e: float = 0.05", f"k_e: float = {k_e}").replace('"test_proportional"', f'"{name}"')

CAMPAIGN = """\
name: with_a_file_plugin
plugins: [{plugin}]
scenarios: [straight]
controllers: [ii, stanley, {name}]
model_errors:
  nominal: {{}}
  Cf-40%: {{Cf: 0.6}}
seeds: [0, 1]
duration: 2.0
"""


def test_run_loads_a_plugin_file_from_the_current_folder(tmp_path, monkeypatch, capsys):
    (tmp_path / "pd_run.py").write_text(pd_file(0.05, "test_pd_run"))
    monkeypatch.chdir(tmp_path)
    assert main(["run", "straight", "--controller", "test_pd_run", "--plugin", "./pd_run.py", "--offset", "0.3",
                 "--duration", "2", "--out", str(tmp_path / "run")]) == 0
    assert "straight test_pd_run seed 0: ok" in capsys.readouterr().out


def test_a_missing_plugin_file_is_one_line_naming_it(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "straight", "--controller", "ii", "--plugin", "./absent.py"]) == 2
    message = capsys.readouterr().err
    assert message.startswith("error: controller plug-in './absent.py': no such file") and message.count("\n") == 1


def test_campaign_plugin_file_is_relative_to_the_campaign_and_part_of_the_identity(tmp_path):
    folder = tmp_path / "lab"
    folder.mkdir()
    plugin = folder / "pd_campaign.py"
    plugin.write_text(pd_file(0.05, "test_pd_campaign"))
    campaign_file = folder / "campaign.yaml"
    campaign_file.write_text(CAMPAIGN.format(plugin="pd_campaign.py", name="test_pd_campaign"))
    before = {spec.run_id: spec for spec in expand(load_campaign(campaign_file))}
    assert load_campaign(campaign_file).settings.plugins == (str(plugin.resolve()),)

    plugin.write_text(pd_file(0.08, "test_pd_campaign"))  # the lab edits its controller
    after = {spec.run_id: spec for spec in expand(load_campaign(campaign_file))}
    changed = {spec.case.controller.controller for spec in before.values() if spec.run_id not in after}
    assert changed == {"test_pd_campaign"}
    assert sum(spec.case.controller.controller == "test_pd_campaign" for spec in after.values()) == 4
    assert plugin_digest("test_pd_campaign") is not None and plugin_digest("ii") is None


def test_model_free_controllers_run_once_per_case_of_the_other_axes(tmp_path):
    (tmp_path / "pd_free.py").write_text(pd_file(0.05, "test_pd_free"))
    campaign_file = tmp_path / "campaign.yaml"
    campaign_file.write_text(CAMPAIGN.format(plugin="pd_free.py", name="test_pd_free"))
    specs = expand(load_campaign(campaign_file))
    runs = {}
    for spec in specs:
        runs.setdefault(spec.case.controller.controller, []).append((spec.case.model_error.name, spec.case.seed))
    assert sorted(runs["ii"]) == [("Cf-40%", 0), ("Cf-40%", 1), ("nominal", 0), ("nominal", 1)]
    assert sorted(runs["stanley"]) == [("nominal", 0), ("nominal", 1)]  # model-free
    assert len(runs["test_pd_free"]) == 4  # a plug-in uses its model unless it says otherwise


def test_reloading_an_edited_file_replaces_its_controllers_only(tmp_path):
    plugin = tmp_path / "pd_reload.py"
    plugin.write_text(pd_file(0.05, "test_pd_reload"))
    load_plugins([str(plugin)])
    first = plugin_digest("test_pd_reload")
    load_plugins([str(plugin)])  # unchanged: not executed again (no duplicate registration)
    plugin.write_text(pd_file(0.07, "test_pd_reload"))
    load_plugins([str(plugin)])
    assert plugin_digest("test_pd_reload") != first and "test_pd_reload" in controller_names()
    other = tmp_path / "other.py"
    other.write_text(pd_file(0.05, "test_pd_reload"))
    with pytest.raises(ConfigError, match="'test_pd_reload' is already registered"):
        load_plugins([str(other)])


def test_rerun_after_editing_the_plugin_file_reruns_its_runs_only(tmp_path, capsys):
    plugin = tmp_path / "pd_rerun.py"
    plugin.write_text(pd_file(0.05, "test_pd_rerun"))
    campaign_file = tmp_path / "campaign.yaml"
    campaign_file.write_text("name: rerun\nplugins: [pd_rerun.py]\nscenarios: [straight]\n"
                             "controllers: [ii, test_pd_rerun]\nduration: 1.0\ninitial: {lateral_offset: 0.3}\n")
    out = tmp_path / "out"
    assert main([str(campaign_file), "--out", str(out), "--jobs", "1", "--no-report"]) == 0
    first = pd.read_csv(out / "kpis.csv").set_index("controller")["run_id"]
    plugin.write_text(pd_file(0.08, "test_pd_rerun"))
    capsys.readouterr()
    assert main([str(campaign_file), "--out", str(out), "--jobs", "1", "--no-report"]) == 0
    captured = capsys.readouterr()
    assert "2 runs, 1 run now, 1 already done" in captured.out + captured.err
    second = pd.read_csv(out / "kpis.csv").set_index("controller")["run_id"]
    assert second["ii"] == first["ii"] and second["test_pd_rerun"] != first["test_pd_rerun"]
    assert len(second) == 2  # the table holds the new version only
