"""A log too short for what was asked of it is refused, by each command and each public function.

The needed durations are computed here from their documented rule (docs/commissioning.md),
with the chain's eigenfrequencies from scipy on matrices assembled in this file and the
estimator's error modes from the design's raw matrices: never from the helper under test.
A log of exactly the needed number of samples is accepted, one sample fewer is refused.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re

import numpy as np
import pytest
import scipy.linalg

import rigsim
from arso.cli import main
from arso.commission import design_setup, estimate, validate
from arso.identify_rig import identify_setup
from arso.models import MassSpringChain
from arso.rig_log import Log
from arso.setup_file import Setup

TS = 1e-3
MASSES, STIFFNESS, DAMPING = (0.019, 0.025), (300.0, 200.0), (0.1, 0.1)
DOB_BW, RFOB_BW, DOB_ORDER = 500.0, 300.0, 3
SETUP = Setup(TS, MassSpringChain(0.059, 6.43, MASSES, STIFFNESS, DAMPING), 1e-6, current_noise=5e-4,
              dob_bandwidth=DOB_BW, rfob_bandwidth=RFOB_BW, dob_order=DOB_ORDER)
RIG = rigsim.Rig(0.059, 6.43, MASSES, STIFFNESS, DAMPING, current_noise=5e-4, sample_time=TS)
HELD_OUT = 0.25


def _slowest_mode_hz() -> float:
    """Lowest natural frequency of the chain with the actuator held still, Hz."""
    n = len(MASSES)
    k = np.zeros((n, n))
    for j, kj in enumerate(STIFFNESS):  # spring j joins body j - 1 (the actuator, held, for j = 0) to body j
        k[j, j] += kj
        if j > 0:
            k[j - 1, j - 1] += kj
            k[j - 1, j] -= kj
            k[j, j - 1] -= kj
    w2 = scipy.linalg.eigh(k, np.diag(MASSES), eigvals_only=True)
    return math.sqrt(w2.min()) / (2 * math.pi)


F1 = _slowest_mode_hz()
# Settling of the DOB (DOB_ORDER poles at DOB_BW) and the RFOB (one pole at RFOB_BW): 5 time constants.
SETTLING = 5 * (DOB_ORDER / DOB_BW + 1 / RFOB_BW)
NEEDED_IDENTIFICATION = (3 / F1 + SETTLING) / (1 - HELD_OUT)


def _convergence(design) -> float:
    """DOB/RFOB settling, then ln(100 / 5) time constants of the slowest error mode of the design."""
    k_pred = design.k if design.form == "predictor" else design.phi @ design.k
    rho = np.max(np.abs(np.linalg.eigvals(design.phi - k_pred @ design.c)))
    decay = max(math.log(20.0) * -TS / math.log(rho), design.nstates * TS)
    return (SETTLING if design.dob is not None else 0.0) + decay


def _samples(seconds: float) -> int:
    return math.ceil(seconds / TS - 1e-9)


@pytest.fixture(scope="module")
def run() -> rigsim.RigRun:
    """A chirp through the simulated rig, longer than every need here."""
    n = _samples(NEEDED_IDENTIFICATION) + 400
    return rigsim.run(RIG, rigsim.chirp(2e-3, 0.5, 60.0, n * TS, TS), seed=3)


def _log(run: rigsim.RigRun, n: int) -> Log:
    return Log("short.csv", run.t[:n], run.x_enc[:n], run.i_cmd[:n], {"laser2": run.positions[:n, 2]}, TS, 0.0,
               np.zeros(n, dtype=bool))


def test_the_rule_differs_from_the_other_views_of_the_chain() -> None:
    """The slowest mode is the plant view's (actuator held), not the free chain's first flexible mode."""
    full = SETUP.chain.natural_frequencies("full") / (2 * math.pi)
    assert abs(full[full > 1e-3].min() - F1) > 0.2 * F1


def test_identify_setup_refuses_one_sample_short_and_takes_just_long_enough(run: rigsim.RigRun) -> None:
    n = _samples(NEEDED_IDENTIFICATION)
    expected = (rf"^short\.csv: the log is {(n - 1) * TS:.3g} s long \({n - 1} samples\); identification needs at "
                rf"least {NEEDED_IDENTIFICATION:.3g} s: 3 periods of the slowest mode \({F1:.3g} Hz, {3 / F1:.3g} s\) "
                rf"\+ the DOB/RFOB settling \({SETTLING:.3g} s\) in the fitted 75 %, \+ 25 % held out$")
    with pytest.raises(ValueError, match=expected):
        identify_setup(SETUP, _log(run, n - 1))
    ident = identify_setup(SETUP, _log(run, n))
    assert ident.log.nsamples == n


def test_estimate_refuses_one_sample_short_and_takes_just_long_enough(run: rigsim.RigRun) -> None:
    for method in ("lag-compensated", "kalman-encoder"):  # with and without DOB/RFOB
        design = design_setup(SETUP, method)
        needed = _convergence(design)
        n = _samples(needed)
        with pytest.raises(ValueError, match=rf"^short\.csv: the log is .*; estimation needs at least {needed:.3g} s: "
                                             r"the estimator's convergence"):
            estimate(design, _log(run, n - 1))
        assert estimate(design, _log(run, n)).states.shape[0] == n


@pytest.mark.parametrize("after", [None, 0.3])
def test_validate_refuses_one_sample_short_and_takes_just_long_enough(run: rigsim.RigRun, after: float | None) -> None:
    design = design_setup(SETUP)
    needed = (_convergence(design) if after is None else after) + 1 / F1
    n = _samples(needed)
    with pytest.raises(ValueError, match=rf"^short\.csv: .*; validation needs at least {needed:.3g} s: .* \+ one period "
                                         rf"of the slowest mode \({F1:.3g} Hz, {1 / F1:.3g} s\) to score$"):
        validate(design, _log(run, n - 1), {"laser2": "x2"}, after=after)
    v = validate(design, _log(run, n), {"laser2": "x2"}, after=after)
    assert v.estimate.states.shape[0] == n


def _cli_refuses(capsys: pytest.CaptureFixture[str], argv: list[str], purpose: str, needed: float) -> None:
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    found = re.search(rf"{purpose} needs at least ([0-9.e+-]+) s: ", err)
    assert found is not None, err
    assert float(found.group(1)) == pytest.approx(needed, rel=5e-3)  # printed to 3 digits


def _files(tmp_path: pathlib.Path, run: rigsim.RigRun, n: int) -> tuple[pathlib.Path, pathlib.Path]:
    setup = SETUP.save(tmp_path / "rig.toml")
    cut = rigsim.RigRun(run.t[:n], run.x_enc[:n], run.i_cmd[:n], run.i_applied[:n], run.positions[:n],
                        run.velocities[:n], run.reference[:n], run.rig)
    return setup, rigsim.write_log(cut, tmp_path / "short.csv", laser=[2])


def test_cli_identify_refuses_a_short_log(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path,
                                          run: rigsim.RigRun) -> None:
    setup, log = _files(tmp_path, run, _samples(NEEDED_IDENTIFICATION) - 1)
    _cli_refuses(capsys, ["identify", str(setup), str(log), "--out", str(tmp_path / "id.toml"), "--quiet"],
                 "identification", NEEDED_IDENTIFICATION)
    assert not (tmp_path / "id.toml").exists()


@pytest.mark.parametrize("command", ["estimate", "validate"])
def test_cli_estimate_and_validate_refuse_a_short_log(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path,
                                                      run: rigsim.RigRun, command: str) -> None:
    needed = _convergence(design_setup(SETUP)) + (1 / F1 if command == "validate" else 0.0)
    setup, log = _files(tmp_path, run, _samples(needed) - 1)
    design = tmp_path / "design.json"
    assert main(["design", str(setup), "--out", str(design), "--quiet"]) == 0
    capsys.readouterr()
    extra = ["--out", str(tmp_path / "est.csv")] if command == "estimate" else ["--reference", "laser2=x2"]
    _cli_refuses(capsys, [command, str(design), str(log), "--setup", str(setup), *extra, "--quiet"],
                 "estimation" if command == "estimate" else "validation", needed)


def test_cli_excite_warns_of_a_reference_too_short_or_missing_a_mode(capsys: pytest.CaptureFixture[str],
                                                                     tmp_path: pathlib.Path) -> None:
    setup = SETUP.save(tmp_path / "rig.toml")
    short = 0.9 * NEEDED_IDENTIFICATION
    assert main(["excite", str(setup), "--out", str(tmp_path / "r.csv"), "--duration", f"{short:.4f}", "--band",
                 f"{1.2 * F1:.3f}", "60"]) == 0
    err = capsys.readouterr().err
    assert f"identification needs at least {NEEDED_IDENTIFICATION:.3g} s" in err
    assert f"misses the chain's mode(s) at {F1:.3g} Hz" in err
    assert main(["excite", str(setup), "--out", str(tmp_path / "r.csv"), "--duration", f"{1.1 * NEEDED_IDENTIFICATION:.4f}",
                 "--band", f"{0.8 * F1:.3f}", "60"]) == 0
    out, err = capsys.readouterr()
    assert "warning" not in out and "warning" not in err, (out, err)


def test_cli_excite_warns_on_standard_error_one_line_each(capsys: pytest.CaptureFixture[str],
                                                          tmp_path: pathlib.Path) -> None:
    """Each of the three warnings is one line ``arso excite: warning: ...`` on standard error, as other
    commands warn; standard output holds only the peak current and the note on the file written."""
    setup = dataclasses.replace(SETUP, max_current=1e-3).save(tmp_path / "rig.toml")
    ref = tmp_path / "r.csv"
    assert main(["excite", str(setup), "--out", str(ref), "--duration", f"{0.9 * NEEDED_IDENTIFICATION:.4f}",
                 "--band", f"{1.2 * F1:.3f}", "60"]) == 0
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 3 and err.endswith("\n"), err
    assert all(line.startswith("arso excite: warning: ") for line in lines), err
    assert "above the set-up's max_current 0.001 A" in lines[0], err
    assert "is too short: identification needs at least" in lines[1], err
    assert f"misses the chain's mode(s) at {F1:.3g} Hz" in lines[2], err
    samples = len(ref.read_text().splitlines()) - 2  # less the comment and the header rows
    assert re.fullmatch(r"peak current if the loop tracks the reference exactly: \S+ A \(\S+ N\)\n"
                        rf"wrote {samples} samples \(.*\) to {re.escape(str(ref))}\n", out), out
    # --quiet leaves out the note, not the warnings.
    assert main(["excite", str(setup), "--out", str(ref), "--duration", f"{0.9 * NEEDED_IDENTIFICATION:.4f}",
                 "--band", f"{1.2 * F1:.3f}", "60", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert out.count("\n") == 1 and out.startswith("peak current") and err.splitlines() == lines, (out, err)
