"""scenario.yaml has a JSON schema; its violations are one line like a campaign file's."""

import pytest
import yaml
from jsonschema import Draft202012Validator

from evaluator.errors import ScenarioError
from evaluator.resources import catalogue_root
from evaluator.scenario import load_scenario
from evaluator.scenario.schema import scenario_schema


def test_the_schema_is_valid_and_accepts_every_shipped_scenario():
    schema = scenario_schema()
    Draft202012Validator.check_schema(schema)
    files = sorted(catalogue_root().glob("*/scenario.yaml"))
    assert files
    for file in files:
        Draft202012Validator(schema).validate(yaml.safe_load(file.read_text()))


@pytest.mark.parametrize("text, expected", [
    ("[1, 2]\n", "must be a mapping of scenario keys, got list; allowed: curvature_window, description, ego"),
    ("description: x\n", "(top level): missing key 'network'; allowed: curvature_window, description, ego"),
    ("description: x\nnetwork: n.net.xml\nego: {route: [a], start_position: far}\nend: {duration: 1}\n"
     "speed_profile: {type: constant, speed: 10}\n", "ego.start_position: 'far' is not allowed; allowed: a number >= 0"),
    ("description: x\nnetwork: n.net.xml\nego: {route: []}\nend: {duration: 1}\n"
     "speed_profile: {type: constant, speed: 10}\n", "ego.route: must not be empty; allowed: the ego's edges"),
    ("description: x\nnetwork: n.net.xml\nego: {route: [a]}\nend: {duration: 1}\n"
     "speed_profile: {type: constant, speed: 10}\ncurvature_window: 500\n",
     "curvature_window: 500 is not allowed; allowed: a number >= 1.0 and <= 200.0"),
])
def test_schema_violations_are_one_line_naming_file_key_and_what_is_allowed(tmp_path, text, expected):
    file = tmp_path / "road" / "scenario.yaml"
    file.parent.mkdir()
    file.write_text(text)
    with pytest.raises(ScenarioError) as raised:
        load_scenario(file)
    message = str(raised.value)
    assert message.startswith(f"{file.resolve()}: ") and "\n" not in message
    assert expected in message, message
