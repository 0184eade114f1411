"""The comparison over scenario runs (arso.compare): spread over processes without changing a bit."""

from __future__ import annotations

import numpy as np
import pytest

from arso.compare import compare, estimators, scenario_suite
from arso.paper import paper_chain
from arso.simulate import Scenario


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


def test_jobs_must_be_a_positive_whole_number() -> None:
    chain = paper_chain()
    with pytest.raises(ValueError, match="jobs must be a positive whole number of processes, got 0"):
        compare(chain, scenario_suite(Scenario(duration=0.1), seeds=(0,), names=["nominal"]),
                estimators(chain, include=["Kalman on encoder"]), jobs=0)
