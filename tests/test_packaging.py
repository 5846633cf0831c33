"""Packaging: what the wheel carries, where shipped data is found, user scenario folders,
shipped campaigns by name, optional extras."""

import shutil
import sys
import tomllib
from pathlib import Path

import pytest
from setuptools import find_packages

from evaluator import resources
from evaluator.cli import main
from evaluator.errors import ConfigError, ScenarioError
from evaluator.extras import require
from evaluator.resources import campaign_file, campaigns_root, catalogue_root, shipped_campaigns
from evaluator.scenario import load_scenario, scenario_names
from evaluator.scenario.scenario import SCENARIOS_ENV, scenario_index

from conftest import CATALOGUE

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_wheel_lists_every_code_package_and_maps_the_shipped_data():
    setuptools = PYPROJECT["tool"]["setuptools"]
    mapped = setuptools["package-dir"]
    code = sorted(set(setuptools["packages"]) - set(mapped))
    assert code == sorted(find_packages(str(ROOT), include=["evaluator*", "controllers*"]))
    assert mapped == {"evaluator._data.sumo_nets": "sumo_nets", "evaluator._data.campaigns": "campaigns"}
    assert set(mapped) <= set(setuptools["packages"])
    for package, folder in mapped.items():
        assert (ROOT / folder).is_dir() and setuptools["package-data"][package]


def test_a_checkout_finds_its_top_level_data_and_an_installed_package_its_own(tmp_path, monkeypatch):
    assert catalogue_root() == ROOT / "sumo_nets" and campaigns_root() == ROOT / "campaigns"
    (tmp_path / "sumo_nets").mkdir()
    monkeypatch.setattr(resources, "INSTALLED_DATA", tmp_path)
    assert catalogue_root() == tmp_path / "sumo_nets" and campaigns_root() == ROOT / "campaigns"


def test_build_system_and_extras_bounds():
    assert PYPROJECT["build-system"]["requires"] == ["setuptools>=77"]  # PEP 639 license string
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert not any(dep.startswith(("dask", "gymnasium")) for dep in PYPROJECT["project"]["dependencies"])
    assert extras["dask"] == ["dask[distributed]>=2024.1,<2027"] and extras["gym"] == ["gymnasium>=1.0,<2"]
    assert "lateval[dask,gym]" in extras["test"]
    for dep in (*PYPROJECT["project"]["dependencies"], *extras["dask"], *extras["gym"]):
        assert "<" in dep or "==" in dep, dep  # every dependency has an upper bound


def test_a_missing_extra_is_one_line_naming_it():
    with pytest.raises(ConfigError, match=r"^--scheduler needs no_such_module_xyz, which is not installed; "
                                          r"install the extra: pip install 'lateval\[dask\]'$"):
        require("no_such_module_xyz.sub", "dask", "--scheduler")


def test_shipped_campaigns_by_name_from_any_folder(tmp_path, monkeypatch, capsys):
    assert shipped_campaigns() == ["envelopes", "friction_speed", "paper_comparison", "quick"]
    assert campaign_file("quick") == ROOT / "campaigns" / "quick.yaml"
    assert campaign_file("campaigns/quick.yaml") == Path("campaigns/quick.yaml")
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "quick"]) == 0
    assert "campaign 'quick' is valid: 6 runs" in capsys.readouterr().out
    assert main(["validate", "no_such_campaign"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("error: campaign 'no_such_campaign': no such file and no shipped campaign of that name; "
                   "shipped: envelopes, friction_speed, paper_comparison, quick")


@pytest.fixture
def user_folder(tmp_path, monkeypatch):
    folder = tmp_path / "my_scenarios"
    shutil.copytree(catalogue_root() / "straight", folder / "my_straight")
    shutil.copytree(catalogue_root() / "straight", folder / "straight")
    shadow = folder / "straight" / "scenario.yaml"
    shadow.write_text(shadow.read_text().replace("description: >\n", "description: >\n  My own copy.\n"))
    monkeypatch.setenv(SCENARIOS_ENV, str(folder))
    return folder


def test_lateval_scenarios_are_listed_beside_the_catalogue_and_come_first(user_folder, tmp_path, monkeypatch,
                                                                          capsys):
    monkeypatch.chdir(tmp_path)
    assert scenario_names() == sorted((*CATALOGUE, "my_straight"))
    assert scenario_index()["straight"] == user_folder / "straight"  # searched before the catalogue
    assert load_scenario("straight").description.startswith("My own copy.")
    assert scenario_index()["paper_circuit"] == catalogue_root() / "paper_circuit"
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "my_straight " in out and "paper_circuit " in out
    assert out.splitlines()[-1] == f"searched: {user_folder}, {catalogue_root()}"
    assert main(["run", "my_straight", "--controller", "smc", "--duration", "1", "--out", str(tmp_path / "run")]) == 0
    assert "my_straight" in capsys.readouterr().out


def test_a_lateval_scenarios_entry_that_is_no_folder_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv(SCENARIOS_ENV, str(tmp_path / "missing"))
    with pytest.raises(ScenarioError, match=f"^{SCENARIOS_ENV}: .*missing is not a folder"):
        scenario_names()


def test_scenario_new_writes_into_the_working_directory_not_the_package(tmp_path, monkeypatch):
    before = sorted(p.name for p in catalogue_root().iterdir())
    monkeypatch.chdir(tmp_path)
    circuit = catalogue_root() / "paper_circuit" / "paper_circuit.net.xml"
    assert main(["scenario", "new", "lap", "--net", str(circuit), "--from", "c1", "--to", "c2", "--speed", "10"]) == 0
    assert (tmp_path / "sumo_nets" / "lap" / "scenario.yaml").is_file()
    assert sorted(p.name for p in catalogue_root().iterdir()) == before
    assert "lap" in scenario_names() and load_scenario("lap").folder == tmp_path / "sumo_nets" / "lap"
    assert main(["scenario", "new", "lap2", "--net", str(circuit), "--route", "c1", "--speed", "10",
                 "--dest", str(tmp_path / "elsewhere")]) == 0
    assert (tmp_path / "elsewhere" / "lap2" / "scenario.yaml").is_file()


def test_a_campaigns_scenario_paths_are_searched_first(tmp_path, monkeypatch):
    from evaluator.campaign.schema import load_campaign

    folder = tmp_path / "roads"
    shutil.copytree(catalogue_root() / "straight", folder / "straight")
    shadow = folder / "straight" / "scenario.yaml"
    shadow.write_text(shadow.read_text().replace("description: >\n", "description: >\n  The campaign's own.\n"))
    shutil.copytree(catalogue_root() / "straight", folder / "my_road")
    file = tmp_path / "c.yaml"
    file.write_text("name: c\nscenario_paths: [roads]\nscenarios: [straight, my_road, paper_circuit]\n"
                    "controllers: [smc]\n")
    campaign = load_campaign(file)
    assert [Path(ref.source).parent for ref in campaign.axes.scenario] == [
        folder / "straight", folder / "my_road", catalogue_root() / "paper_circuit"]
    file.write_text("name: c\nscenario_paths: [nowhere]\nscenarios: [straight]\ncontrollers: [smc]\n")
    with pytest.raises(ConfigError, match=r"c.yaml: scenario_paths\[0\]: 'nowhere' is not a folder"):
        load_campaign(file)


def test_dask_without_the_extra_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import dask.distributed now fails
    out = tmp_path / "out"
    assert main(["campaign", "quick", "--scheduler", "tcp://127.0.0.1:1", "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip().endswith(
        "needs dask, which is not installed; install the extra: pip install 'lateval[dask]'")
    assert not out.exists()
