"""The paper replica's claims, the comparison's reproducibility, and the CLI end to end."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest

from arso.cli import main
from arso.compare import compare, estimators, scenario_suite
from arso.paper import (
    BEST_ARSO,
    TARGET_CONVERGENCE_S,
    TARGET_MAX_ERROR_PCT,
    paper_chain,
    paper_m_eigenvalues,
    replica_scenario,
    replicate,
)
from arso.simulate import Scenario, simulate

CHAIN = paper_chain()


@pytest.fixture(scope="module")
def replica():  # type: ignore[no-untyped-def]
    return simulate(CHAIN, estimators(CHAIN), replica_scenario())


def test_best_arso_meets_the_papers_claims_on_the_replica(replica) -> None:  # type: ignore[no-untyped-def]
    """The bounds the README states: at most 1.2% of p2p after convergence, within 0.2 s."""
    m = replica.metrics[BEST_ARSO]
    assert m.worst_position_pct <= TARGET_MAX_ERROR_PCT
    assert m.convergence_time <= TARGET_CONVERGENCE_S
    assert TARGET_MAX_ERROR_PCT == 1.2 and TARGET_CONVERGENCE_S == 0.2


def test_lag_compensation_is_what_makes_the_difference(replica) -> None:  # type: ignore[no-untyped-def]
    """docs/design.md, "Lag compensation": comparing f_hat with the unfiltered model force injects the filters' lag."""
    plain = replica.metrics["ARSO discrete (foh)"].worst_position_pct
    lagged = replica.metrics[BEST_ARSO].worst_position_pct
    assert lagged < plain / 10


def test_the_open_loop_model_does_not_converge_from_an_offset(replica) -> None:  # type: ignore[no-untyped-def]
    """Gain zero is the floor: a 2 mm initial offset of the masses only decays with the plant's own damping."""
    assert replica.metrics["open-loop model"].worst_position_pct > 5 * replica.metrics[BEST_ARSO].worst_position_pct


def test_best_arso_within_twice_the_encoder_kalman_on_linear_scenarios() -> None:
    """Issue target: within 2x of the encoder-output Kalman's error on every linear scenario."""
    methods = estimators(CHAIN, include=[BEST_ARSO, "Kalman on encoder"])
    c = compare(CHAIN, scenario_suite(Scenario(duration=1.5), seeds=(0, 1), names=("nominal", "mismatch", "noise", "offset")), methods)
    s = c.summary()
    for scenario in c.scenarios:
        arso_err, kalman_err = s[(BEST_ARSO, scenario)][0], s[("Kalman on encoder", scenario)][0]
        assert arso_err <= 2 * kalman_err, f"{scenario}: ARSO {arso_err:.3f}% vs Kalman {kalman_err:.3f}%"


def test_comparison_is_reproducible_per_seed() -> None:
    methods = estimators(CHAIN, include=[BEST_ARSO, "Kalman on encoder + disturbance"])
    suite = scenario_suite(Scenario(duration=0.8), seeds=(4,), names=("combined",))
    first, second = compare(CHAIN, suite, methods), compare(CHAIN, suite, methods)
    assert first.rows == second.rows
    other = compare(CHAIN, scenario_suite(Scenario(duration=0.8), seeds=(5,), names=("combined",)), methods)
    assert [r.worst_position_pct for r in other.rows] != [r.worst_position_pct for r in first.rows]


def test_replicate_is_bit_identical_for_any_number_of_jobs(tmp_path: pathlib.Path) -> None:
    """The replica, the experiments, the sensitivity study and the comparison, over one or two
    processes (the figures drawn in the workers too)."""
    runs = [replicate(tmp_path / str(jobs), seeds=(0,), scenarios=("nominal", "friction"), duration=0.6, identify=False,
                      jobs=jobs) for jobs in (1, 2)]
    one, two = runs
    assert one.comparison.rows == two.comparison.rows and one.sensitivity == two.sensitivity
    for (label_a, a), (label_b, b) in zip([("replica", one.replica), *one.experiments], [("replica", two.replica), *two.experiments]):
        assert label_a == label_b and a.metrics.keys() == b.metrics.keys()
        np.testing.assert_array_equal(a.record.x_true, b.record.x_true)
        for name in a.estimates:
            np.testing.assert_array_equal(a.estimates[name].plant_states, b.estimates[name].plant_states)
    assert one.replica.record.scenario.name == "paper replica" and one.replica.record.scenario.duration == 0.6
    for r in runs:
        assert sorted(r.files) == ["fig4", "fig5", "reaction_force", "report", "summary", "summary_plot", "table_csv", "table_md"]
        assert all(path.stat().st_size > 0 for path in r.files.values())
    assert (tmp_path / "1" / "report.md").read_text() == (tmp_path / "2" / "report.md").read_text()


def test_paper_m_is_unstable_under_every_reading_on_the_assumed_setup() -> None:
    rows = paper_m_eigenvalues(CHAIN)
    assert len(rows) == 6
    assert all(r["max_real"] > 0 for r in rows), [r["max_real"] for r in rows]


def test_cli_paper_end_to_end_on_a_short_horizon(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--seeds", "1", "--duration", "0.8", "--no-identify", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert BEST_ARSO in printed and "| method |" in printed
    for name in ("fig4.png", "fig5.png", "reaction_force.png", "summary_plot.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
    table = (out / "table.md").read_text()
    assert table.count("\n") == 2 + 8  # header, rule, one row per method
    csv_lines = (out / "table.csv").read_text().strip().splitlines()
    assert len(csv_lines) == 1 + 8 * 6  # header + methods x scenarios x 1 seed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["best_arso"] == BEST_ARSO and math.isfinite(summary["worst_position_pct"])
    report = (out / "report.md").read_text()
    assert "Sensitivity to the assumed springs" in report and "printed M" in report


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["paper", "--seeds", "0"], "expected a positive whole number"),
        (["paper", "--duration", "nan"], "expected a positive number"),
        (["compare", "--scenarios", "bogus"], "invalid choice"),
        (["frobnicate"], "invalid choice"),
        ([], "required"),
    ],
)
def test_cli_misuse_is_one_line_and_exit_2(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1, err


def test_cli_compare_prints_and_writes_the_table(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--seeds", "1", "--scenarios", "nominal", "offset", "--duration", "0.8", "--quiet", "--no-identify", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "| nominal | offset |" in printed
    assert (tmp_path / "table.csv").read_text().count("\n") == 1 + 8 * 2


def test_estimates_follow_the_truth_on_the_replica(replica) -> None:  # type: ignore[no-untyped-def]
    """A sanity check independent of the metric code: correlation of estimate and truth."""
    truth = replica.record.plant_states[500:, 0]
    est = replica.estimates[BEST_ARSO].plant_states[500:, 0]
    assert np.corrcoef(truth, est)[0, 1] > 0.9999


def test_cli_robustness_reports_and_plots(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robustness", "--samples", "20", "--spread", "0.05", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "loop stable in 100.0%" in printed and "error gain" in printed
    for name in ("error_gain_histogram.png", "eigenvalue_cloud.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    assert main(["robustness", "--spread", "1.5"]) == 2
