"""The shared YAML loader: YAML 1.2 numbers, duplicate and non-string keys."""

import shutil

import pytest
import yaml

from evaluator.api import parse_speed_option
from evaluator.errors import ConfigError, ScenarioError
from evaluator.scenario import load_scenario
from evaluator.scenario.scenario import catalogue_root
from evaluator.yamlfile import load_yaml


@pytest.mark.parametrize("text, number", [("1e2", 100.0), ("3.0e+1", 30.0), ("-2E-3", -0.002), ("1.5e1", 15.0),
                                          (".5", 0.5), ("+7e0", 7.0), ("1.", 1.0), ("2", 2), ("-4", -4)])
def test_yaml_12_numbers_are_numbers(text, number):
    value = load_yaml(f"x: {text}")["x"]
    assert value == number and type(value) is type(number)


def test_pyyaml_alone_reads_exponents_without_a_dot_as_strings():  # the reason for the loader
    assert yaml.safe_load("x: 1e2")["x"] == "1e2" and yaml.safe_load("x: 3.0e+1")["x"] == 30.0


@pytest.mark.parametrize("text", ["1e", "e1", "1.0.0", "'1e2'", "1e2x", "0x1Q"])
def test_what_is_not_a_number_stays_a_string(text):
    assert isinstance(load_yaml(f"x: {text}")["x"], str)


def test_duplicate_and_non_string_keys_are_errors():
    with pytest.raises(ConfigError, match="^line 2: duplicate key 'a'$"):
        load_yaml("a: 1\na: 2\n")
    with pytest.raises(ConfigError, match="^line 1: key 1 is not a string; quote it$"):
        load_yaml("1: x\n")


def test_scenario_yaml_and_the_speed_option_accept_exponents(tmp_path):
    folder = tmp_path / "straight"
    shutil.copytree(catalogue_root() / "straight", folder)
    file = folder / "scenario.yaml"
    data = yaml.safe_load(file.read_text())
    data["end"] = {"duration": "DURATION"}
    data["speed_profile"] = {"type": "constant", "speed": "SPEED"}
    file.write_text(yaml.safe_dump(data).replace("DURATION", "1e1").replace("SPEED", "2.0e+1"))
    scenario = load_scenario(folder)
    assert scenario.end.duration == 10.0 and scenario.speed_profile["speed"] == 20.0
    assert parse_speed_option("2e1").speed == 20.0
    assert parse_speed_option("{type: constant, speed: 1.5e+1}").speed == 15.0
    file.write_text(file.read_text() + "end: {duration: 5}\n")
    with pytest.raises(ScenarioError, match=r"scenario.yaml: line \d+: duplicate key 'end'$"):
        load_scenario(folder)


def test_a_campaign_with_exponents_is_the_campaign_with_decimals(tmp_path):
    from evaluator.campaign.expand import campaign_hash, expand
    from evaluator.campaign.schema import load_campaign

    text = ("name: c\nscenarios: [straight]\ncontrollers: [smc]\nduration: DURATION\n"
            "friction: {table: {wet: MU}}\nspeed_profiles: {fast: {type: constant, speed: SPEED}}\n")
    hashes = []
    for name, numbers in (("exponents", ("1e1", "7e-1", "2.5e+1")), ("decimals", ("10.0", "0.7", "25.0")),
                          ("longer", ("2e1", "7e-1", "2.5e+1"))):
        file = tmp_path / f"{name}.yaml"
        file.write_text(text.replace("DURATION", numbers[0]).replace("MU", numbers[1]).replace("SPEED", numbers[2]))
        hashes.append(campaign_hash(expand(load_campaign(file))))
    assert hashes[0] == hashes[1] != hashes[2]
