"""The vibration-control demonstration: the README's bounds (seed 0) and reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from arso.compare import estimators
from arso.feedback_design import EstimateFeedback, lqr_design
from arso.paper import BEST_ARSO, paper_chain
from arso.simulate import Scenario, simulate_plant
from arso.vibration import format_table, move_reference, vibration_study, zvd_shaper


@pytest.fixture(scope="module")
def study() -> dict:  # type: ignore[type-arg]
    chain = paper_chain()
    return vibration_study(chain, estimators(chain, include=[BEST_ARSO])[0].design, seed=0)  # type: ignore[attr-defined]


def _row(study: dict, controller: str, scenario: str) -> dict:  # type: ignore[type-arg]
    return next(r for r in study["table"] if r["controller"] == controller and r["scenario"] == scenario)


def test_readme_bounds_hold(study: dict) -> None:  # type: ignore[type-arg]
    for scenario in ("nominal", "mismatch"):
        assert _row(study, "SF on ARSO", scenario)["settling_time"] < 0.2
        assert _row(study, "PD + ZVD", scenario)["settling_time"] < 0.25
        assert _row(study, "PD", scenario)["settling_time"] > 0.9
    assert _row(study, "SF on ARSO", "friction")["settling_time"] > _row(study, "PD + ZVD", "friction")["settling_time"]
    assert _row(study, "SF on ARSO", "noise")["residual_vibration"] > _row(study, "PD", "noise")["residual_vibration"]
    for controller in ("SF on ARSO", "SF on Kalman", "SF + I on ARSO"):
        assert study["robust"][controller]["stable_fraction"] == 1.0


def test_readme_bounds_on_integral_action_hold(study: dict) -> None:  # type: ignore[type-arg]
    """Integral action does not pay on this chain: slower when linear, no gain under friction."""
    for scenario in ("nominal", "mismatch"):
        with_i, without = _row(study, "SF + I on ARSO", scenario), _row(study, "SF on ARSO", scenario)
        assert 1.5 * without["settling_time"] < with_i["settling_time"] < 0.5
    friction_i = _row(study, "SF + I on ARSO", "friction")
    assert friction_i["settling_time"] > 0.9 > _row(study, "PD + ZVD", "friction")["settling_time"]
    assert friction_i["settling_time"] > 0.95 * _row(study, "SF on ARSO", "friction")["settling_time"]
    assert study["integral_feedback"].K_i > 0


def test_runs_are_reproducible_per_seed() -> None:
    chain = paper_chain()
    fb = lqr_design(chain, 1e-3, delay=True)
    design = estimators(chain, include=[BEST_ARSO])[0].design  # type: ignore[attr-defined]
    scenario = Scenario(reference=move_reference(0.002, 0.15), duration=0.3, fade_in=0.0, current_noise=0.01, mismatch=0.1)
    runs = [simulate_plant(chain, scenario.with_(seed=s), controller=EstimateFeedback(fb, design, chain)) for s in (3, 3, 4)]
    np.testing.assert_array_equal(runs[0].x_true, runs[1].x_true)
    assert not np.array_equal(runs[0].x_true, runs[2].x_true)


def test_zvd_shaper_cancels_its_mode() -> None:
    """An undamped oscillator driven by the shaped step ends at rest (the ZV and ZVD conditions)."""
    w = 2 * np.pi * 5.0
    shaped = zvd_shaper(move_reference(1.0, 1e-3), w, 0.0)
    t = np.arange(0.0, 1.0, 1e-4)
    # x'' = w² (r − x): the residual amplitude after the last impulse, by convolution.
    drive = np.gradient(shaped.position(t), t)
    impulse_sin, impulse_cos = np.sin(w * (t[-1] - t)), np.cos(w * (t[-1] - t))
    residual = np.hypot(np.trapezoid(drive * impulse_sin, t), np.trapezoid(drive * impulse_cos, t))
    unshaped = move_reference(1.0, 1e-3)
    drive0 = np.gradient(unshaped.position(t), t)
    residual0 = np.hypot(np.trapezoid(drive0 * impulse_sin, t), np.trapezoid(drive0 * impulse_cos, t))
    assert residual0 > 0.9 and residual < 1e-3 * residual0


def test_table_says_never_and_gives_the_peak_in_ma() -> None:
    # Like the comparison table (and the README), a run that never settles reads "never", not "inf";
    # the peak current is in mA, since 3 decimals of A could not tell 5 mA from 6 mA apart.
    rows = [{"controller": "PD", "scenario": "friction", "settling_time": float("inf"), "residual_vibration": 5e-5,
             "peak_current": 0.0194},
            {"controller": "PD + ZVD", "scenario": "nominal", "settling_time": 0.2214, "residual_vibration": 6.7e-7,
             "peak_current": 0.00549}]
    header, never, settled = format_table(rows).splitlines()
    assert header.split()[-2:] == ["peak", "(mA)"]
    assert never.split()[-3:] == ["never", "50.00", "19.4"] and "inf" not in never
    assert settled.split()[-3:] == ["0.221", "0.67", "5.5"]


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="duration must be a positive move time"):
        move_reference(0.002, 0.0)
    with pytest.raises(ValueError, match="damping must be a damping ratio"):
        zvd_shaper(move_reference(0.002, 0.1), 10.0, 1.0)


def test_cli_runs_on_a_setup_chain(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from arso.cli import main
    from arso.models import MassSpringChain
    from arso.setup_file import Setup

    setup = Setup(5e-4, MassSpringChain(0.059, 6.43, [0.019, 0.019], [300.0] * 2, [0.1] * 2), 1e-6).save(tmp_path / "rig.toml")
    out = tmp_path / "figures"
    assert main(["control", "--setup", str(setup), "--duration", "0.6", "--mismatch-set", "2", "--out", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [f"move_{s}.png" for s in ("friction", "mismatch", "noise", "nominal")]


def test_cli_progress_counts_every_run_and_every_plant(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    # arso control accepted --progress and drew nothing for its 15 s; the bar counts the 24 runs and the plants.
    import re

    from arso.cli import main
    from arso.models import MassSpringChain
    from arso.setup_file import Setup
    from arso.vibration import CONTROLLERS, vibration_runs

    setup = Setup(5e-4, MassSpringChain(0.059, 6.43, [0.019, 0.019], [300.0] * 2, [0.1] * 2), 1e-6).save(tmp_path / "rig.toml")
    assert main(["control", "--setup", str(setup), "--duration", "0.6", "--mismatch-set", "2", "--out",
                 str(tmp_path / "figures"), "--progress"]) == 0
    frames = re.findall(r"arso control:.*?\| *(\d+)/(\d+) \[", capsys.readouterr().err)
    assert vibration_runs(2) == 4 * len(CONTROLLERS) + 2
    assert frames and {int(total) for _, total in frames} == {vibration_runs(2)}
    assert int(frames[-1][0]) == vibration_runs(2)

