"""Design, estimate and validate on logs of the independent rig simulator; identification of a rig."""

from __future__ import annotations

import csv
import dataclasses
import re
import pathlib
import warnings

import numpy as np
import pytest

import rigsim
from arso.commission import METHODS, design_setup, design_summary, estimate, validate
from arso.identify import UnexcitedRecordError
from arso.identify_rig import identify_setup
from arso.models import MassSpringChain
from arso.placement import UnstablePolesError
from arso.rig_log import Log, read_log
from arso.setup_file import LogColumn, LogFormat, Setup

NOISE = 5e-4  # A rms added by the simulated current loop (not logged): the unknown force the estimator cannot see


def _rig(n: int, ts: float) -> rigsim.Rig:
    return rigsim.Rig(0.059, 6.43, [0.019] * n, [300.0] * n, [0.1] * n, current_noise=NOISE, sample_time=ts)


def _setup(rig: rigsim.Rig, scale: float = 1.0, log: LogFormat | None = None) -> Setup:
    chain = MassSpringChain(scale * rig.actuator_mass, rig.force_constant, [scale * m for m in rig.masses],
                            [scale * k for k in rig.stiffness], [scale * c for c in rig.damping])
    return Setup(rig.sample_time, chain, rig.encoder_resolution, current_noise=NOISE, log=log or LogFormat())


def _log_format(rig: rigsim.Rig, **units: object) -> LogFormat:
    sec = rigsim.log_section(rig, **units)  # type: ignore[arg-type]
    return LogFormat(*(LogColumn(str(sec[k]["column"]), float(sec[k]["scale"])) for k in ("t", "x_a", "i_a")))


def _separate_run(rig: rigsim.Rig, duration: float, seed: int) -> rigsim.RigRun:
    return rigsim.run(rig, rigsim.multisine([3e-3, 1e-3], [1.3, 4.0], duration, rig.sample_time), seed=seed)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n", [2, 4])
def test_every_method_designs_and_names_its_plant_columns(method: str, n: int) -> None:
    d = design_setup(_setup(_rig(n, 1e-3)), method)
    assert d.form == "current"
    cols = d.plant_columns()
    assert [d.state_names[j] for j in cols] == [f"{s}{j}" for j in range(1, n + 1) for s in ("x", "v")]
    summary = design_summary(d)
    assert summary.spectral_radius < 1 and summary.noise_gain > 0
    assert len(summary.achieved_poles_s) == d.nstates


def test_poles_file_and_bad_options(tmp_path: pathlib.Path) -> None:
    s = _setup(_rig(2, 1e-3))
    p = tmp_path / "poles.txt"
    p.write_text("# rad/s\n-30+60j\n-30-60j\n-40+130j\n-40-130j\n")
    d = design_setup(s, "lag-compensated", str(p))
    wanted = np.exp(np.array([-30 + 60j, -30 - 60j, -40 + 130j, -40 - 130j]) * 1e-3)
    assert all(np.min(np.abs(d.achieved_poles - w)) < 1e-6 for w in wanted)
    with pytest.raises(ValueError, match="method must be one of"):
        design_setup(s, "luenberger")
    with pytest.raises(ValueError, match="give no poles"):
        design_setup(s, "kalman-lag", "paper")
    p.write_text("-30+60j\nminus thirty\n")
    with pytest.raises(ValueError, match="entry 2 must be a pole in rad/s"):
        design_setup(s, "arso", str(p))
    # Discrete poles in the file: the hint is about units, not about a pole_domain argument
    # that neither design_setup nor arso design has.
    p.write_text("0.9\n0.9\n0.8\n0.8\n")
    with pytest.raises(ValueError, match=r"they lie inside the unit circle: poles here are continuous, in rad/s "
                                         r"\(a discrete pole z is s = ln\(z\)/Ts, Ts = 0.001 s\)$") as info:
        design_setup(s, "arso", str(p))
    assert str(info.value).startswith(f"{p}: poles must be stable") and "pole_domain" not in str(info.value)
    with pytest.raises(ValueError, match=r"^poles must be stable: .*poles here are continuous, in rad/s"):
        design_setup(s, "arso", [0.9, 0.9, 0.8, 0.8])
    # Refused by type, with the facts; the lag-compensated design judges the poles given, not
    # with the filter poles at -628 rad/s appended (which hid the hint).
    with pytest.raises(UnstablePolesError) as refused:
        design_setup(s, "lag-compensated", [0.9, 0.9, 0.8, 0.8])
    assert refused.value.domain == "continuous" and refused.value.looks_misplaced
    assert sorted(refused.value.unstable.real) == [0.8, 0.8, 0.9, 0.9]
    assert "pole_domain" not in str(refused.value)


@pytest.mark.parametrize(("n", "ts", "units"), [
    (2, 1e-3, dict(position_unit="um", current_unit="mA")),
    (4, 5e-4, dict(counts=True, current_unit="mA")),
])
def test_estimate_on_a_separate_run_tracks_the_true_states(tmp_path: pathlib.Path, n: int, ts: float, units: dict) -> None:
    rig = _rig(n, ts)
    rr = _separate_run(rig, 1.5, seed=3)
    path = rigsim.write_log(rr, tmp_path / "run.csv", **units)
    setup = _setup(rig, log=_log_format(rig, **units))
    est = estimate(design_setup(setup), read_log(path, setup), setup=setup)
    assert est.names == tuple(f"{s}{j}" for j in range(1, n + 1) for s in ("x", "v"))
    after = rr.t >= 1.0
    truth = rr.plant_states()
    for j in range(n):
        ptp = np.ptp(truth[:, 2 * j])
        assert np.abs(est.states[after, 2 * j] - truth[after, 2 * j]).max() < 0.003 * ptp
    # f_hat is the reaction force seen through the DOB and RFOB (628 rad/s): a lag of about 4.5 ms.
    f = rr.reaction_force
    lags = np.arange(int(round(0.01 / ts)))
    f_err = [np.abs(est.f_reac[after] - np.roll(f, int(d))[after]).max() for d in lags]
    best = int(np.argmin(f_err))
    assert 3e-3 <= best * ts <= 6e-3 and f_err[best] < 0.03 * np.ptp(f)
    assert (est.status == 1).all()
    out = est.write_csv(tmp_path / "est.csv")
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", *est.names, "f_reac", "status"] and len(rows) == len(rr.t) + 1
    assert float(rows[-1][1]) == est.states[-1, 0]


def test_estimate_refuses_another_sample_time_and_passes_rejected_samples() -> None:
    rig = _rig(2, 1e-3)
    design = design_setup(_setup(rig))
    t = np.arange(200) * 5e-4
    zeros = np.zeros(200)
    with pytest.raises(ValueError, match="the log's sample time is 0.0005 s, the design's is 0.001 s"):
        estimate(design, Log("log.csv", t, zeros, zeros, {}, 5e-4, 0.0, zeros.astype(bool)))
    x = np.where(np.arange(200) == 50, np.nan, 0.0)
    est = estimate(design, Log("log.csv", 2 * t, x, zeros, {}, 1e-3, 0.0, np.isnan(x)))
    assert est.rejected.tolist() == (np.arange(200) == 50).tolist() and np.isfinite(est.states).all()


def test_encoder_design_estimate_has_the_same_columns() -> None:
    rig = _rig(2, 1e-3)
    rr = _separate_run(rig, 1.0, seed=4)
    design = design_setup(_setup(rig), "kalman-encoder-disturbance")
    log = Log("mem", rr.t, rr.x_enc, rr.i_cmd, {}, 1e-3, 0.0, np.zeros(len(rr.t), bool))
    est = estimate(design, log)
    assert est.names == ("x1", "v1", "x2", "v2") and "x_a" in est.extra_names
    after = rr.t >= 0.5
    assert np.abs(est.f_reac[after] - rr.reaction_force[after]).max() < 0.1 * np.ptp(rr.reaction_force)


def test_validate_reports_error_and_convergence_against_a_laser(tmp_path: pathlib.Path) -> None:
    rig = _rig(2, 1e-3)
    rr = _separate_run(rig, 1.5, seed=5)
    path = rigsim.write_log(rr, tmp_path / "run.npz", position_unit="um", laser=[2])
    setup = _setup(rig, log=_log_format(rig, position_unit="um"))
    v = validate(design_setup(setup), read_log(path, setup), {"laser2": "x2"}, after=1.0, setup=setup)
    err = v.estimate.state("x2") - rr.positions[:, 2]
    expected = 100 * np.abs(err[rr.t >= 1.0]).max() / np.ptp(rr.positions[:, 2])
    assert v.error_pct["laser2"] == pytest.approx(expected, rel=1e-6)
    assert v.convergence_time["laser2"] < 0.5
    # A wrongly scaled laser is far off and never converges.
    bad = validate(design_setup(setup), read_log(path, setup), {"laser2": "x2"}, scale=1e-3, setup=setup)
    assert bad.error_pct["laser2"] > 50 and bad.convergence_time["laser2"] == np.inf
    with pytest.raises(ValueError, match="no column 'laser1'"):
        validate(design_setup(setup), read_log(path, setup), {"laser1": "x1"}, setup=setup)
    with pytest.raises(ValueError, match="unknown state 'x7'"):
        validate(design_setup(setup), read_log(path, setup), {"laser2": "x7"}, setup=setup)
    # A velocity (or a filter state) is estimated but no laser measures it.
    for state in ("v2", "f_hat"):
        with pytest.raises(ValueError, match=f"laser2={state}: '{state}' is not a mass position; .* one of x1, x2$"):
            validate(design_setup(setup), read_log(path, setup), {"laser2": state}, setup=setup)



def test_validate_reads_a_reference_declared_in_log_once_in_si(tmp_path: pathlib.Path) -> None:
    """A [log]-declared reference is in SI already; the scale applies only to undeclared columns."""
    rig = _rig(2, 1e-3)
    rr = _separate_run(rig, 1.5, seed=5)
    path = rigsim.write_log(rr, tmp_path / "run.csv", position_unit="um", laser=[1, 2])
    plain = _log_format(rig, position_unit="um")
    setup = _setup(rig, log=dataclasses.replace(plain, columns={"laser2": LogColumn("laser2", 1e-6)}))
    design, log = design_setup(setup), read_log(path, setup)
    v = validate(design, log, {"laser2": "x2"}, after=1.0, setup=setup)
    err = v.estimate.state("x2") - rr.positions[:, 2]
    assert v.error_pct["laser2"] == pytest.approx(100 * np.abs(err[rr.t >= 1.0]).max() / np.ptp(rr.positions[:, 2]),
                                                  rel=1e-6)
    assert v.error_pct["laser2"] < 1.0  # not scaled a second time by the encoder's 1e-6
    # Mixed: the explicit scale converts the undeclared laser1 (um) and leaves laser2 alone.
    mixed = validate(design, log, {"laser1": "x1", "laser2": "x2"}, after=1.0, scale=1e-6, setup=setup)
    assert mixed.error_pct["laser2"] == v.error_pct["laser2"] and mixed.error_pct["laser1"] < 1.0
    np.testing.assert_allclose(mixed.references["laser1"][1], rr.positions[:, 1], rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="applies only to columns the set-up's \\[log\\] section does not declare; "
                                         "'laser2' is read in SI there already"):
        validate(design, log, {"laser2": "x2"}, scale=1e-6, setup=setup)
    # The file's name of a renamed column points to its new name.
    renamed = _setup(rig, log=dataclasses.replace(plain, columns={"ref2": LogColumn("laser2", 1e-6)}))
    with pytest.raises(ValueError, match="no column 'laser2' .*reads it as 'ref2'"):
        validate(design, read_log(path, renamed), {"laser2": "x2"}, setup=renamed)


# (masses, sample time, chirp length, log units): the target case is the 4-mass rig at 1 kHz from a 3 s chirp.
IDENTIFICATION_CASES = {
    "2-mass-2kHz-counts": (2, 5e-4, 2.0, dict(counts=True, current_unit="mA")),
    "4-mass-1kHz-um": (4, 1e-3, 3.0, dict(position_unit="um", current_unit="mA")),
}


@pytest.fixture(scope="module", params=list(IDENTIFICATION_CASES))
def identified(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """A rig with every parameter started 20 % off, identified from a chirp logged in the case's units."""
    from arso.excitation import excitation

    n, ts, duration, units = IDENTIFICATION_CASES[request.param]
    rig = _rig(n, ts)
    start = _setup(rig, 1.2, _log_format(rig, **units))
    ref = excitation(start, duration=duration, amplitude=2e-3, band=(0.5, 60.0))
    path = rigsim.write_log(rigsim.run(rig, ref.position, seed=1), tmp_path_factory.mktemp("ident") / "ident.csv", **units)
    return rig, start, identify_setup(start, read_log(path, start)), units


def test_identification_from_a_chirp(identified: tuple) -> None:
    """Target: masses and springs within 1 % (k_f fixed)."""
    rig, start, ident, _ = identified
    c = ident.setup.chain
    assert c.force_constant == start.chain.force_constant  # k_f stays at the data sheet's value
    for got, true in [(c.actuator_mass, rig.actuator_mass), *zip(c.masses, rig.masses), *zip(c.stiffness, rig.stiffness)]:
        assert got == pytest.approx(true, rel=0.01)
    assert ident.validation_error_pct < 5.0 and len(ident.measured) == round(0.25 * ident.log.nsamples)
    n = len(rig.masses)
    fitted = ", ".join(["m_a", *(f"m{j}" for j in range(1, n + 1)), *(f"k{j}" for j in range(n)), *(f"c{j}" for j in range(n))])
    assert f"Fitted: {fitted}" in ident.setup.comment and "ident.csv" in ident.setup.comment
    assert ident.setup.log == start.log


def test_estimator_on_the_identified_setup_meets_the_target_on_separate_runs(identified: tuple,
                                                                             tmp_path: pathlib.Path) -> None:
    """Target: at most 0.3 % of peak-to-peak worst position error after 1 s, every mass, on separate runs.

    The runs are logged like the identification log, with a laser on every mass that the
    set-up's [log] section declares, so the lasers are read in SI once.
    """
    rig, _, ident, units = identified
    n = len(rig.masses)
    lasers = list(range(1, n + 1))
    sec = rigsim.log_section(rig, laser=lasers, **units)
    fmt = dataclasses.replace(ident.setup.log, columns={f"laser{j}": LogColumn(f"laser{j}", sec[f"laser{j}"]["scale"])
                                                        for j in lasers})
    setup = dataclasses.replace(ident.setup, log=fmt)
    design = design_setup(setup)
    for seed in (11, 12):
        path = rigsim.write_log(_separate_run(rig, 1.5, seed), tmp_path / f"run{seed}.csv", laser=lasers, **units)
        v = validate(design, read_log(path, setup), {f"laser{j}": f"x{j}" for j in lasers}, after=1.0, setup=setup)
        assert v.worst_error_pct <= 0.3


def test_a_current_offset_warns(identified: tuple) -> None:
    """A constant 0.5 % of the current's rms on i_a (a drive's offset) is warned about; the clean log is not."""
    from arso.rig_log import LogWarning

    _, start, ident, _ = identified
    log = ident.log
    with warnings.catch_warnings():
        warnings.simplefilter("error", LogWarning)
        identify_setup(start, log)
    offset = 0.006 * float(np.std(log.i_a))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LogWarning)
        identify_setup(start, dataclasses.replace(log, i_a=log.i_a + offset))
    messages = [str(w.message) for w in caught if issubclass(w.category, LogWarning)]
    assert any(re.search(r"i_a averages \+.* A \(0.6\d? % of its rms\).*current offset", m) for m in messages), messages
    # The offset also spoils the held-out prediction on some rigs; that warning names an offset current as a cause.
    assert all("current offset" in m or "offset current" in m for m in messages), messages


def test_a_current_logged_late_is_named_when_shifting_cures_the_fit(identified: tuple) -> None:
    """i_a written one row late: the refusal (1 kHz) or the held-out warning (2 kHz) names current_shift = 1.

    At 1 kHz the fit fails; at 2 kHz it converges to masses 6-19 % off with a held-out
    error of 80 %, which only the warning tells apart from a good fit.
    """
    _, start, ident, _ = identified
    log = ident.log
    late = np.concatenate(([0.0], log.i_a[:-1]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            identify_setup(start, dataclasses.replace(log, i_a=late))
            message = " ".join(str(w.message) for w in caught if "held-out" in str(w.message))
        except ValueError as exc:
            message = str(exc)
    assert message.endswith("the logger writes the current a sample late, set log.current_shift = 1"), message
    cured = identify_setup(start, dataclasses.replace(log, x_a=log.x_a[:-1], i_a=late[1:], t=log.t[:-1],
                                                      rejected=log.rejected[:-1]))
    assert cured.setup.chain.actuator_mass == pytest.approx(ident.setup.chain.actuator_mass, rel=1e-3)


def test_identify_setup_refuses_a_current_far_above_max_current(identified: tuple) -> None:
    """A Log built in Python skips read_log's unit check; identify_setup still refuses mA read as A."""
    _, start, ident, _ = identified
    log = dataclasses.replace(ident.log, i_a=1e3 * ident.log.i_a)
    with pytest.raises(ValueError, match=r"times sensors.max_current \(0.1 A\): check the scale of i_a"):
        identify_setup(dataclasses.replace(start, max_current=0.1), log)


def test_report_files(identified: tuple, tmp_path: pathlib.Path) -> None:
    files = identified[2].write_report(tmp_path / "report")
    assert [f.name for f in files] == ["parameters.md", "residual.png", "frequency_response.png"]
    table = files[0].read_text()
    assert "| m_a | kg |" in table and "| k1 | N/m |" in table and "| c0 | N s/m |" in table and "std %" in table


def test_uninformative_data_are_refused_naming_the_log() -> None:
    """arso.identify refuses a record that does not excite the modes; the message names the log."""
    rig = _rig(2, 1e-3)
    zeros = np.zeros(1500)
    log = Log("still.csv", np.arange(1500) * 1e-3, zeros, zeros, {}, 1e-3, 0.0, zeros.astype(bool))
    with pytest.raises(ValueError, match=r"^still.csv: .*does not (excite|determine)") as info:
        identify_setup(_setup(rig, 1.2), log)
    assert "[log]" not in str(info.value)  # a log that never moves is not a scale error
    assert isinstance(info.value, UnexcitedRecordError)  # and a caller can tell it by its type
    with pytest.raises(ValueError, match="still.csv: identification needs a log without gaps"):
        identify_setup(_setup(rig, 1.2), dataclasses.replace(log, rejected=np.arange(1500) == 7))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_setup_bounds_clamp_in_the_runtime(dtype: str) -> None:
    rig = _rig(2, 1e-3)
    setup = dataclasses.replace(_setup(rig), max_current=0.05)
    rr = _separate_run(rig, 0.3, seed=6)
    log = Log("mem", rr.t, rr.x_enc, rr.i_cmd, {}, 1e-3, 0.0, np.zeros(len(rr.t), bool))
    est = estimate(design_setup(setup), log, dtype, setup=setup)  # type: ignore[arg-type]
    over = np.abs(rr.i_cmd) > 0.05
    assert over.any() and (est.status[over] == 2).all() and (est.status[~over] == 1).all()
    assert (estimate(design_setup(setup), log, dtype).status == 1).all()  # no set-up: no bounds
