"""Scenario names: they say what the scenario is."""

import pytest

from arso import Scenario, scenario_suite
from arso.compare import SCENARIOS
from arso.paper import paper_chain
from arso.vibration import _scenarios


def test_default_name_says_nominal_only_without_departures():
    assert Scenario().name == "nominal"
    assert Scenario(duration=0.5, sample_time=5e-4, encoder_resolution=0.0, seed=3).name == "nominal"
    assert Scenario(mismatch=0.1).name == "mismatch ±10%"
    assert Scenario(current_noise=0.01, initial_offset=0.002).name == "current noise 0.01 A, initial offset 0.002 m"
    assert Scenario(viscous_friction=0.5, coulomb_friction=0.05).name == \
        "viscous friction 0.5 N s/m, Coulomb friction 0.05 N"


def test_with_renames_a_described_scenario_and_keeps_a_chosen_name():
    assert Scenario().with_(mismatch=0.1).name == "mismatch ±10%"
    assert Scenario(mismatch=0.1).with_(mismatch=0.2, seed=4).name == "mismatch ±20%"
    assert Scenario(mismatch=0.1).with_(mismatch=0.0).name == "nominal"
    assert Scenario(name="rig run").with_(mismatch=0.1).name == "rig run"
    assert Scenario().with_(name="mine", mismatch=0.1).name == "mine"


@pytest.mark.parametrize("departure", [{"mismatch": 0.1}, {"viscous_friction": 0.5}, {"coulomb_friction": 0.05},
                                       {"current_noise": 0.01}, {"initial_offset": -0.002}])
def test_nominal_with_a_departure_is_refused(departure):
    with pytest.raises(ValueError, match="not nominal"):
        Scenario(name="nominal", **departure)


def test_suite_names_unchanged_and_base_departures_refused():
    suite = scenario_suite(Scenario(duration=0.5), seeds=(0,))
    assert [s.name for s in suite] == list(SCENARIOS)
    with pytest.raises(ValueError, match="base departs"):
        scenario_suite(Scenario(mismatch=0.05), seeds=(0,))


def test_vibration_scenarios_carry_their_own_names():
    scenarios = _scenarios(paper_chain(), 0.5, 1e-3, 0)
    assert {key: s.name for key, s in scenarios.items()} == {key: key for key in scenarios}
