"""The comparison over scenario runs (arso.compare): spread over processes without changing a bit."""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
import pytest

from arso.compare import SCENARIOS, compare, estimators, modal_poles, paper_poles, scenario_levels, scenario_suite
from arso.models import MassSpringChain
from arso.paper import paper_chain
from arso.simulate import Record, Scenario


def test_results_are_bit_identical_for_any_number_of_jobs() -> None:
    chain = paper_chain()
    methods = estimators(chain, include=["ARSO lag-compensated", "Kalman on encoder"])
    runs = scenario_suite(Scenario(duration=0.7), seeds=(0, 1), names=["mismatch", "noise"])
    one = compare(chain, runs, methods, jobs=1)
    two = compare(chain, runs, methods, jobs=2)
    assert one.rows == two.rows
    assert len(one.rows) == 2 * len(runs)
    for a, b in zip(one.results, two.results):
        assert b.record.scenario is a.record.scenario  # the caller's scenario objects come back
        np.testing.assert_array_equal(a.record.x_true, b.record.x_true)
        for name in a.estimates:
            np.testing.assert_array_equal(a.estimates[name].plant_states, b.estimates[name].plant_states)
    # Different seeds are different runs: the mismatch draws differ.
    assert one.results[0].record.true_chain != one.results[1].record.true_chain


def test_each_identification_experiment_runs_once_and_the_result_does_not_depend_on_jobs(tmp_path: pathlib.Path) -> None:
    """The identified methods share one fit per true set-up and conditions, done once before
    the runs, whichever process runs them."""
    chain = paper_chain()
    runs = scenario_suite(Scenario(duration=0.6), seeds=(0, 1), names=["nominal", "mismatch"])
    names = ["identified + ARSO lag/Kalman", "identified + Kalman on encoder + disturbance"]
    results = []
    for jobs in (1, 2):
        log = tmp_path / f"fits-{jobs}.txt"

        def identify(record: Record, nominal: MassSpringChain, log: pathlib.Path = log) -> MassSpringChain:
            with log.open("a") as f:  # appended to by whichever process fits
                f.write(f"{record.true_chain.actuator_mass!r}\n")
            return dataclasses.replace(nominal, actuator_mass=record.true_chain.actuator_mass)

        results.append(compare(chain, runs, estimators(chain, identify=identify, include=names), jobs=jobs))
        fitted = sorted(float(line) for line in log.read_text().split())
        # Nominal (both seeds share it) and one per mismatch draw.
        assert fitted == sorted({r.record.true_chain.actuator_mass for r in results[-1].results})
        assert len(fitted) == 3
    assert results[0].rows == results[1].rows


@pytest.mark.parametrize("poles", [modal_poles, paper_poles])
def test_pole_specifications_take_a_chain_only(poles) -> None:
    # A plant-side model (no masses to speak of) failed with an AttributeError on plant_model.
    with pytest.raises(TypeError, match=r"^chain must be a MassSpringChain, got LinearModel$"):
        poles(paper_chain().plant_model())


def test_jobs_must_be_a_positive_whole_number() -> None:
    chain = paper_chain()
    with pytest.raises(ValueError, match="jobs must be a positive whole number of processes, got 0"):
        compare(chain, scenario_suite(Scenario(duration=0.1), seeds=(0,), names=["nominal"]),
                estimators(chain, include=["Kalman on encoder"]), jobs=0)


def test_scenario_levels_follow_the_set_up() -> None:
    reference = scenario_levels()
    assert scenario_levels(paper_chain()) == reference  # the paper's set-up is the reference
    assert list(reference) == list(SCENARIOS)
    assert reference["friction"] == {"viscous_friction": 0.5, "coulomb_friction": 0.05}
    assert reference["noise"] == {"current_noise": 0.01}
    # Twice the moving mass: twice the friction force and the current noise; twice the
    # force constant as well: the noise current is back to 10 mA (same force per kg).
    heavy = MassSpringChain(0.118, 12.86, [0.038] * 3, [600.0] * 3, [0.2] * 3)
    levels = scenario_levels(heavy)
    assert levels["friction"] == pytest.approx({"viscous_friction": 1.0, "coulomb_friction": 0.1}, rel=1e-12)
    assert levels["noise"]["current_noise"] == pytest.approx(0.01, rel=1e-12)
    assert levels["combined"]["coulomb_friction"] == levels["friction"]["coulomb_friction"]
    assert levels["mismatch"] == reference["mismatch"] and levels["offset"] == reference["offset"]
    runs = scenario_suite(Scenario(sample_time=5e-4), seeds=(4,), names=["noise"], chain=heavy)
    assert runs[0].current_noise == levels["noise"]["current_noise"] and runs[0].sample_time == 5e-4
    with pytest.raises(TypeError, match="chain must be a MassSpringChain"):
        scenario_levels((0.059, 6.43))  # type: ignore[arg-type]


def test_any_chain_and_sample_time() -> None:
    # A 2-mass set-up at 2 kHz: designs, scenarios and runs all at the set-up's own values.
    chain = MassSpringChain(0.08, 5.0, [0.03, 0.02], [400.0, 300.0], [0.1, 0.1])
    dt = 5e-4
    methods = estimators(chain, dt, include=["ARSO lag-compensated", "Kalman on encoder"])
    runs = scenario_suite(Scenario(duration=0.7, sample_time=dt), seeds=(0,), names=["nominal", "friction"], chain=chain)
    c = compare(chain, runs, methods, jobs=1)
    assert c.results[0].record.t[1] == pytest.approx(dt)
    assert c.results[0].record.x_true.shape[1] == 2 * chain.nmasses + 2
    nominal = {r.method: r.worst_position_pct for r in c.rows if r.scenario == "nominal"}
    assert nominal["ARSO lag-compensated"] < 1.0  # % of peak-to-peak: it works on this set-up too
