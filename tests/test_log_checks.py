"""A late or offset current against the estimator's chain (arso.log_checks), on logs of the independent rig simulator.

Every fault is made by hand from a correct log, so the expected answer is the fault itself:
a current one row late (``i_a[k]`` on row ``k + 1``), one row early (a set-up that still
says ``current_shift = 1`` after the logger was fixed), or a constant offset of 3 % of the
current's rms.
"""

from __future__ import annotations

import dataclasses
import pathlib
import warnings

import numpy as np
import pytest

import arso
import rigsim
from arso.cli import main
from arso.log_checks import OFFSET_SHARE, check_current
from arso.models import MassSpringChain
from arso.rig_log import Log, LogWarning, read_log
from arso.setup_file import LogFormat, Setup

NOISE = 5e-4  # A rms the simulated current loop adds (not logged), as in test_commission.py


def _rig(n: int, ts: float) -> rigsim.Rig:
    return rigsim.Rig(0.059, 6.43, [0.019] * n, [300.0] * n, [0.1] * n, current_noise=NOISE, sample_time=ts)


def _setup(rig: rigsim.Rig, scale: float = 1.0, shift: int = 0) -> Setup:
    chain = MassSpringChain(scale * rig.actuator_mass, rig.force_constant, [scale * m for m in rig.masses],
                            [scale * k for k in rig.stiffness], [scale * c for c in rig.damping])
    return Setup(rig.sample_time, chain, rig.encoder_resolution, log=LogFormat(current_shift=shift))


def _log(x: np.ndarray, i: np.ndarray, ts: float) -> Log:
    return Log("run.csv", np.arange(len(x)) * ts, x, i, {}, ts, 0.0, np.zeros(len(x), bool))


# The slow runs of test_commission.py (the weakest case: 1.3 and 4 Hz), and an identification chirp.
RUNS = {(n, ts, seed): rigsim.multisine([3e-3, 1e-3], [1.3, 4.0], 1.5, ts)
        for n in (2, 4) for ts in (1e-3, 5e-4) for seed in (3, 11)}


@pytest.fixture(scope="module")
def runs() -> dict[tuple[int, float, int], rigsim.RigRun]:
    out = {key: rigsim.run(_rig(key[0], key[1]), ref, seed=key[2]) for key, ref in RUNS.items()}
    out[(3, 1e-3, 0)] = rigsim.run(_rig(3, 1e-3), rigsim.chirp(2e-3, 0.5, 60.0, 2.0, 1e-3), seed=0)
    return out


def _gentle_move(n: int, ts: float, seed: int) -> rigsim.RigRun:
    """10 mm in one direction over 1.2 s: 0.8 mA rms of current, whose unlogged noise averages 2 % of it."""
    t = np.arange(int(round(1.5 / ts))) * ts
    return rigsim.run(_rig(n, ts), 10e-3 * (0.5 - 0.5 * np.cos(np.pi * np.clip(t / 1.2, 0.0, 1.0))), seed=seed)


def test_a_correct_log_does_not_warn(runs: dict) -> None:
    """Not with the true chain, and not with a data sheet 20 % off either (the residual is larger, not one-sided)."""
    gentle = {(n, ts, seed): _gentle_move(n, ts, seed) for n, ts, seed in [(2, 1e-3, 3), (4, 5e-4, 11)]}
    for (n, ts, seed), rr in {**runs, **gentle}.items():
        for scale in (1.0, 1.2):
            check = check_current(_setup(rr.rig, scale), _log(rr.x_enc, rr.i_cmd, ts))
            assert check is not None and check.notes() == [], (n, ts, seed, scale, check)
            assert check.residual_rms_later > 0.9 * check.residual_rms, (n, ts, seed, scale, check)


def test_a_current_one_row_late_is_named(runs: dict) -> None:
    for (n, ts, seed), rr in runs.items():
        late = np.concatenate(([0.0], rr.i_cmd[:-1]))
        check = check_current(_setup(rr.rig), _log(rr.x_enc, late, ts))
        assert check is not None and check.suggested_shift == 1, (n, ts, seed, check)
        [note] = check.notes()
        assert note.endswith("the logger writes the current a sample late, set log.current_shift = 1"), note


def test_a_shift_the_logger_no_longer_needs_is_named(runs: dict) -> None:
    """The set-up says current_shift = 1 (the old logger), the new log is on time: read with the shift, i_a is early."""
    rr = runs[(2, 1e-3, 3)]
    early = _log(rr.x_enc[:-1], rr.i_cmd[1:], 1e-3)  # what read_log makes of it with current_shift = 1
    [note] = check_current(_setup(rr.rig, shift=1), early).notes()
    assert "i_a read one row earlier" in note and note.endswith("set log.current_shift = 0"), note
    # Read with the right shift, a late log is quiet, and so is a correct one with shift 0.
    late = np.concatenate(([0.0], rr.i_cmd[:-1]))
    cured = check_current(_setup(rr.rig, shift=1), _log(rr.x_enc[:-1], late[1:], 1e-3))
    assert cured is not None and cured.notes() == []


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_current_offset_is_named_with_its_size(runs: dict, sign: float) -> None:
    for (n, ts, seed), rr in runs.items():
        applied = sign * 0.03 * float(np.std(rr.i_cmd))
        check = check_current(_setup(rr.rig), _log(rr.x_enc, rr.i_cmd + applied, ts))
        assert check is not None and check.offset == pytest.approx(applied, rel=0.1), (n, ts, seed, check)
        [note] = check.notes()
        assert note.startswith(f"i_a carries {check.offset:+.3g} A") and "current offset" in note, note
        # An offset below the threshold is not named.
        small = 0.3 * OFFSET_SHARE * float(np.std(rr.i_cmd))
        quiet = check_current(_setup(rr.rig), _log(rr.x_enc, rr.i_cmd + sign * small, ts))
        assert quiet is not None and quiet.notes() == [], (n, ts, seed, quiet)


def test_logs_that_cannot_be_checked() -> None:
    rig = _rig(2, 1e-3)
    zeros = np.zeros(300)
    assert check_current(_setup(rig), _log(zeros, zeros, 1e-3)) is None  # no current
    moving = _log(zeros, np.sin(np.arange(300.0)), 1e-3)
    assert check_current(_setup(rig), dataclasses.replace(moving, rejected=np.arange(300) == 5)) is None  # a gap
    assert check_current(_setup(rig), dataclasses.replace(moving, warnings=("stuck",))) is None  # read_log warned
    assert check_current(_setup(rig), _log(zeros[:30], np.ones(30), 1e-3)) is None  # shorter than the settling


@pytest.mark.parametrize("command", ["estimate", "validate"])
def test_estimate_and_validate_warn_in_one_line(capsys: pytest.CaptureFixture[str], runs: dict, tmp_path: pathlib.Path,
                                                command: str) -> None:
    """The logger changed after identification: the correct log is quiet, the late one names the fix."""
    rr = runs[(2, 5e-4, 3)]
    setup = _setup(rr.rig).save(tmp_path / "rig.toml")
    design = tmp_path / "design.json"
    assert main(["design", str(setup), "--out", str(design), "--quiet"]) == 0
    good = rigsim.write_log(rr, tmp_path / "good.csv", laser=[2])
    late = dataclasses.replace(rr, i_cmd=np.concatenate(([0.0], rr.i_cmd[:-1])))
    bad = rigsim.write_log(late, tmp_path / "late.csv", laser=[2])
    extra = ["--out", str(tmp_path / "e.csv")] if command == "estimate" else ["--reference", "laser2=x2"]
    # With the set-up, and without (the design's chain, the log in SI columns t, x_a, i_a).
    for given in (["--setup", str(setup)], []):
        for log, warned in ((good, False), (bad, True)):
            capsys.readouterr()
            assert main([command, str(design), str(log), *given, *extra, "--quiet"]) == 0
            err = capsys.readouterr().err
            if warned:  # once: the command inherits the warning of arso.estimate / arso.validate
                assert err.startswith(f"arso {command}: warning: {bad}: the chain's force residual falls from")
                assert err.endswith("set log.current_shift = 1\n") and err.count("\n") == 1, err
            else:
                assert err == "", err


def test_estimate_and_validate_warn_in_python(runs: dict) -> None:
    """arso.estimate and arso.validate warn as the commands do, at the caller's line; a correct log is quiet."""
    rr = runs[(2, 5e-4, 3)]
    setup = _setup(rr.rig)
    design = arso.design_setup(setup)
    good = dataclasses.replace(_log(rr.x_enc, rr.i_cmd, 5e-4), columns={"laser2": rr.positions[:, 2]})
    late = dataclasses.replace(good, i_a=np.concatenate(([0.0], rr.i_cmd[:-1])))
    for given in (setup, None):
        calls = (lambda log: arso.estimate(design, log, setup=given),
                 lambda log: arso.validate(design, log, {"laser2": "x2"}, setup=given))
        for call in calls:
            with warnings.catch_warnings():
                warnings.simplefilter("error", LogWarning)
                call(good)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                call(late)
            [w] = [w for w in caught if issubclass(w.category, LogWarning)]
            assert str(w.message).startswith("run.csv: the chain's force residual falls from"), w.message
            assert str(w.message).endswith("set log.current_shift = 1"), w.message
            assert w.filename == __file__, w.filename  # the caller's line, not commission.py's


def test_without_a_setup_the_check_takes_the_shift_the_log_was_read_with(runs: dict, tmp_path: pathlib.Path) -> None:
    """An on-time log read with a stale current_shift = 1 is a row early; arso.estimate says so without the set-up."""
    rr = runs[(2, 1e-3, 3)]
    log = read_log(rigsim.write_log(rr, tmp_path / "run.csv"), _setup(rr.rig, shift=1))
    assert log.current_shift == 1 and log.head(0.5).current_shift == 1
    design = arso.design_setup(_setup(rr.rig))
    with pytest.warns(LogWarning, match=r"i_a read one row earlier.*set log\.current_shift = 0$"):
        arso.estimate(design, log)
