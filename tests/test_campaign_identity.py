"""A run's identity follows the scenario files it reads, so resume never reuses stale runs."""

import shutil
from pathlib import Path

from evaluator.campaign.expand import expand
from evaluator.campaign.schema import load_campaign
from evaluator.scenario.scenario import catalogue_root

ROOT = Path(__file__).resolve().parents[1]


def run_ids(campaign_file):
    return [spec.run_id for spec in expand(load_campaign(campaign_file))]


def test_editing_a_scenario_changes_its_run_ids_and_nothing_else(tmp_path):
    shutil.copytree(catalogue_root() / "straight", tmp_path / "my_straight")
    campaign = tmp_path / "c.yaml"
    campaign.write_text("name: identity\nscenarios: [my_straight, paper_circuit]\ncontrollers: [ii]\n")
    before = run_ids(campaign)
    assert run_ids(campaign) == before  # stable
    scenario_file = tmp_path / "my_straight" / "scenario.yaml"
    scenario_file.write_text(scenario_file.read_text().replace("speed: 20.0", "speed: 21.0"))
    after = run_ids(campaign)
    assert after[0] != before[0]  # the edited scenario's run
    assert after[1] == before[1]  # the untouched catalogue scenario's run


def test_a_plant_variant_can_replace_the_tyre_shape(tmp_path):
    from evaluator.campaign.execute import run_config
    from evaluator.cli import main

    campaign = tmp_path / "tyres.yaml"
    campaign.write_text("name: tyres\nscenarios: [straight]\ncontrollers: [ii]\n"
                        "plants: [nonlinear, {name: peaky, model: nonlinear, tyre: {C: 1.9, E: 0.5}}]\n")
    specs = expand(load_campaign(campaign))
    standard, peaky = (run_config(spec) for spec in specs)
    assert (peaky.vehicle.tyre_front.C, peaky.vehicle.tyre_rear.E) == (1.9, 0.5)
    assert standard.vehicle.tyre_front.C == 1.3507  # the preset's (ADAMS handbook) shape
    assert peaky.controller_model == standard.controller_model  # the controller's model is unchanged
    bad = tmp_path / "bad.yaml"
    bad.write_text(campaign.read_text().replace("C: 1.9", "C: 2.5"))
    assert main(["validate", str(bad)]) == 2


def test_the_identity_text_is_the_canonical_json_of_the_resolved_run():
    """The run id's text, composed part by part, against the identity built in one piece."""
    import dataclasses
    import hashlib

    from evaluator.campaign.axes import CASE_KEYS
    from evaluator.campaign.expand import IDENTITY_VERSION, RUN_ID_LENGTH, canonical_json

    for spec in expand(load_campaign(ROOT / "campaigns" / "friction_speed.yaml"))[::37]:
        case = {axis: dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
                for axis, value in ((axis, getattr(spec.case, axis)) for axis in CASE_KEYS)}
        case["scenario"] = {"name": spec.case.scenario.name, "digest": spec.case.scenario.digest}
        settings = dataclasses.asdict(spec.settings)
        del settings["plugins"], settings["limits"]["wall_time"]
        whole = canonical_json({"identity_version": IDENTITY_VERSION, "case": case,
                                "controller_mu": spec.controller_mu, "settings": settings})
        assert spec.identity_text() == whole
        assert spec.run_id == hashlib.sha256(whole.encode()).hexdigest()[:RUN_ID_LENGTH]
