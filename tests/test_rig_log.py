"""arso.read_log on logs written by the independent rig simulator: units, mapping and every check."""

from __future__ import annotations

import dataclasses
import pathlib
import pickle
import warnings

import numpy as np
import pytest

import rigsim
from arso.models import MassSpringChain
import arso
from arso.rig_log import LogGapError, LogWarning, MissingColumnError, read_log
from arso.setup_file import LogColumn, LogFormat, Setup

COLUMNS = {"t": "time", "x_a": "enc", "i_a": "iq_ref"}


def _rig(n: int, ts: float) -> rigsim.Rig:
    return rigsim.Rig(0.059, 6.43, [0.019] * n, [300.0] * n, [0.1] * n, current_noise=5e-4, sample_time=ts)


def _setup(rig: rigsim.Rig, log: LogFormat | None = None) -> Setup:
    chain = MassSpringChain(rig.actuator_mass, rig.force_constant, rig.masses, rig.stiffness, rig.damping)
    return Setup(rig.sample_time, chain, rig.encoder_resolution, log=log or LogFormat())


def _format(section: dict[str, dict[str, float]], shift: int = 0) -> LogFormat:
    return LogFormat(*(LogColumn(str(section[k]["column"]), float(section[k]["scale"])) for k in ("t", "x_a", "i_a")), shift)


@pytest.fixture(scope="module")
def runs() -> dict[tuple[int, float], rigsim.RigRun]:
    out = {}
    for n, ts in ((2, 1e-3), (4, 5e-4)):
        rig = _rig(n, ts)
        out[(n, ts)] = rigsim.run(rig, rigsim.chirp(1e-3, 1.0, 30.0, 0.3, ts), seed=2)
    return out


def _csv(tmp_path: pathlib.Path, text: str) -> pathlib.Path:
    p = tmp_path / "log.csv"
    p.write_text(text)
    return p


def _table(rows: list[tuple[float, ...]], header: str = "t,x_a,i_a") -> str:
    return header + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows)


def _rows(n: int = 50, ts: float = 1e-3) -> list[tuple[float, float, float]]:
    return [(k * ts, 1e-6 * round(1000 * np.sin(0.2 * k)), 0.1 * np.cos(0.3 * k)) for k in range(n)]


SETUP_1K = Setup(1e-3, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)


@pytest.mark.parametrize(("key", "units"), [
    ((2, 1e-3), dict(position_unit="um", current_unit="mA", time_unit="ms")),
    ((2, 1e-3), dict(counts=True, current_unit="A")),
    ((4, 5e-4), dict(position_unit="um", current_unit="mA")),
    ((4, 5e-4), dict(counts=True, current_unit="mA", time_unit="ms")),
])
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_mapping_and_scales_give_si(tmp_path: pathlib.Path, runs: dict, key: tuple[int, float], units: dict,
                                    suffix: str) -> None:
    rr = runs[key]
    path = rigsim.write_log(rr, tmp_path / f"log{suffix}", columns=COLUMNS, laser=[1], **units)
    fmt = _format(rigsim.log_section(rr.rig, columns=COLUMNS, **units))
    log = read_log(path, _setup(rr.rig, fmt))
    np.testing.assert_allclose(log.t, rr.t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(log.x_a, rr.x_enc, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(log.i_a, rr.i_cmd, rtol=1e-12, atol=1e-15)
    assert log.sample_time == pytest.approx(rr.rig.sample_time, rel=1e-9)
    assert list(log.columns) == ["laser1"] and not log.rejected.any()
    assert log.jitter < 1e-9 * rr.rig.sample_time * 1e3


def test_default_columns_are_si(tmp_path: pathlib.Path) -> None:
    log = read_log(_csv(tmp_path, _table(_rows())), SETUP_1K)
    assert log.nsamples == 50 and log.duration == pytest.approx(0.05)


def test_missing_column_lists_the_file_columns(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ValueError, match=r"no column 'i_a' \(i_a\); the file has 't', 'x_a', 'current'"):
        read_log(_csv(tmp_path, _table(_rows(), "t,x_a,current")), SETUP_1K)


def test_a_missing_column_is_told_by_its_type_and_carries_the_columns(tmp_path: pathlib.Path) -> None:
    """A caller can word its own remedy from the facts instead of matching the message."""
    path = _csv(tmp_path, _table(_rows(), "time,x_a,current"))
    with pytest.raises(MissingColumnError) as info:
        read_log(path, SETUP_1K)
    exc = info.value
    assert exc.path == str(path) and exc.missing == {"t": "t", "i_a": "i_a"}
    assert exc.available == ("time", "x_a", "current")
    assert str(exc).endswith("(map them in the set-up's [log] section)")
    again = MissingColumnError(exc.path, exc.missing, exc.available, remedy="give --setup")
    assert str(again) == f"{path}: no column 't' (t), 'i_a' (i_a); the file has 'time', 'x_a', 'current' (give --setup)"
    copy = pickle.loads(pickle.dumps(again))  # multiprocessing passes exceptions by pickle
    assert type(copy) is MissingColumnError and str(copy) == str(again) and copy.missing == again.missing
    assert arso.MissingColumnError is MissingColumnError and "MissingColumnError" in arso.__all__


def test_time_must_increase_strictly(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    rows[20] = (rows[19][0], *rows[20][1:])
    with pytest.raises(ValueError, match=r"row 22, column 't': time must increase strictly"):
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)


def test_median_interval_must_match_the_sample_time(tmp_path: pathlib.Path) -> None:
    path = _csv(tmp_path, _table(_rows(ts=1.02e-3)))
    with pytest.raises(ValueError, match=r"median sample interval is 0.00102 s, the set-up's sample_time is 0.001 s"):
        read_log(path, SETUP_1K)
    read_log(_csv(tmp_path, _table(_rows(ts=1.005e-3))), SETUP_1K)  # within 1 %


@pytest.mark.parametrize(("ts", "scale"), [(1.0, "0.001"), (1000.0, "1e-06"), (1e-6, "1000")])
def test_a_time_column_off_by_a_power_of_ten_names_the_scale(tmp_path: pathlib.Path, ts: float, scale: str) -> None:
    path = _csv(tmp_path, _table(_rows(ts=ts)))
    with pytest.raises(ValueError, match=rf"times the sample time: set log.t.scale = {scale}\)$"):
        read_log(path, SETUP_1K)


def test_jitter_is_the_largest_deviation(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    rows[10] = (rows[10][0] + 3e-5, *rows[10][1:])
    log = read_log(_csv(tmp_path, _table(rows)), SETUP_1K)
    assert log.jitter == pytest.approx(3e-5, rel=1e-6)
    rows[30] = (rows[30][0] + 2e-4, *rows[30][1:])
    with pytest.warns(LogWarning, match="timing jitter up to 0.0002 s"):
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)


@pytest.mark.parametrize(("cell", "what"), [("", "empty cell"), ("nan", "NaN"), ("1.2.3", "not a number: '1.2.3'")])
def test_bad_cells_name_row_and_column(tmp_path: pathlib.Path, cell: str, what: str) -> None:
    lines = _table(_rows()).splitlines()
    t, x, i = lines[15].split(",")
    lines[15] = ",".join((t, cell, i))
    path = _csv(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(LogGapError, match=rf"row 16, column 'x_a': {what} \(use --allow-gaps") as info:
        read_log(path, SETUP_1K)
    assert (info.value.row, info.value.column, info.value.fault, info.value.samples, info.value.gap) == (16, "x_a", what,
                                                                                                        1, None)
    log = read_log(path, SETUP_1K, allow_gaps=True)
    assert np.flatnonzero(log.rejected).tolist() == [14]
    assert np.isnan(log.x_a[14]) and np.isnan(log.i_a[14]) and np.isfinite(np.delete(log.x_a, 14)).all()


def test_a_time_gap_is_refused_or_filled_with_rejected_samples(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    del rows[20:23]
    path = _csv(tmp_path, _table(rows))
    with pytest.raises(LogGapError, match=r"row 22, column 't': a gap of 0.004 s \(3 missing samples\)") as info:
        read_log(path, SETUP_1K)
    exc = info.value
    assert (exc.path, exc.row, exc.column, exc.samples) == (str(path), 22, "t", 3)
    assert exc.gap == pytest.approx(0.004, rel=1e-9)
    assert str(exc).endswith("(use --allow-gaps / allow_gaps=True to pass them to the runtime as rejected samples)")
    copy = pickle.loads(pickle.dumps(exc))
    assert type(copy) is LogGapError and str(copy) == str(exc) and copy.samples == 3
    assert arso.LogGapError is LogGapError and "LogGapError" in arso.__all__
    log = read_log(path, SETUP_1K, allow_gaps=True)
    assert log.nsamples == 50 and np.flatnonzero(log.rejected).tolist() == [20, 21, 22]
    np.testing.assert_allclose(log.t, np.arange(50) * 1e-3, atol=1e-12)


def test_a_gap_of_one_sample_says_so_in_the_singular(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    del rows[20]
    with pytest.raises(LogGapError, match=r"a gap of 0.002 s \(1 missing sample\) .*to pass it to the runtime as a "
                                          r"rejected sample\)$"):
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)


def test_a_bad_time_cell_is_not_a_gap_that_allow_gaps_passes_on(tmp_path: pathlib.Path) -> None:
    lines = _table(_rows()).splitlines()
    lines[15] = ",".join(("",) + tuple(lines[15].split(",")[1:]))
    path = _csv(tmp_path, "\n".join(lines) + "\n")
    for allow_gaps in (False, True):
        with pytest.raises(ValueError, match=r"row 16, column 't': empty cell$") as info:
            read_log(path, SETUP_1K, allow_gaps=allow_gaps)
        assert not isinstance(info.value, LogGapError)


def test_stuck_encoder_warns(tmp_path: pathlib.Path) -> None:
    rows = [(k * 1e-3, 1e-6 * round(1000 * np.sin(0.05 * k)), 0.1 * np.cos(0.3 * k)) for k in range(400)]
    for k in range(100, 250):
        rows[k] = (rows[k][0], rows[99][1], rows[k][2])
    with pytest.warns(LogWarning, match=r"column 'x_a' is stuck at .* for 150 samples from row 101"):
        log = read_log(_csv(tmp_path, _table(rows)), SETUP_1K)
    assert any("stuck" in w for w in log.warnings)


def test_at_rest_is_not_a_stuck_encoder(tmp_path: pathlib.Path) -> None:
    rows = [(k * 1e-3, 0.0, 0.0) for k in range(300)] + [(k * 1e-3, 1e-6 * (k - 299), 0.01 * np.sin(k)) for k in range(300, 400)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", LogWarning)
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)


def test_current_plateau_warns_as_saturation(tmp_path: pathlib.Path) -> None:
    rows = [(k * 1e-3, 1e-6 * k, float(np.clip(8 * np.sin(0.05 * k), -5, 5))) for k in range(200)]
    with pytest.warns(LogWarning, match=r"column 'i_a' stays at \|i_a\| = 5 A for \d+ samples .* looks like current saturation"):
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)


def test_a_clipped_oscillation_warns_as_saturation(tmp_path: pathlib.Path) -> None:
    # 60 Hz at 1 kHz clipped at 80 % of its peak: flats of 2 to 4 samples, none of 5.
    k = np.arange(300)
    current = np.clip(np.sin(2 * np.pi * 60e-3 * k), -0.8, 0.8)
    rows = [(j * 1e-3, 1e-6 * j, float(c)) for j, c in zip(k, current)]
    with pytest.warns(LogWarning, match=r"stays at \|i_a\| = 0.8 A for \d+ samples in \d+ stretch\(es\), the longest [234] "):
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)
    unclipped = [(j * 1e-3, 1e-6 * j, float(np.sin(2 * np.pi * 60e-3 * j))) for j in k]
    with warnings.catch_warnings():
        warnings.simplefilter("error", LogWarning)
        read_log(_csv(tmp_path, _table(unclipped)), SETUP_1K)


def test_too_short_logs_are_refused(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ValueError, match="the log has 5 samples; at least 10 are needed"):
        read_log(_csv(tmp_path, _table(_rows(5))), SETUP_1K)
    with pytest.raises(ValueError, match=r"the log is 0.05 s long; identification needs at least 1 s"):
        read_log(_csv(tmp_path, _table(_rows())), SETUP_1K, min_duration=1.0, purpose="identification")


def test_current_shift_pairs_each_encoder_sample_with_its_current(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    late = [(t, x, rows[k - 2][2] if k >= 2 else 0.0) for k, (t, x, _) in enumerate(rows)]  # logger writes i_a 2 late
    setup = dataclasses.replace(SETUP_1K, log=LogFormat(current_shift=2))
    log = read_log(_csv(tmp_path, _table(late)), setup)
    assert log.nsamples == 48
    np.testing.assert_allclose(log.i_a, [r[2] for r in rows[:48]])
    np.testing.assert_allclose(log.x_a, [r[1] for r in rows[:48]])


def test_header_is_required(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ValueError, match="the first row must be a header"):
        read_log(_csv(tmp_path, "0,0,0\n0.001,0,0\n"), SETUP_1K)


@pytest.mark.parametrize(("key", "units"), [
    ((2, 1e-3), dict(position_unit="um", current_unit="mA")),
    ((4, 5e-4), dict(counts=True, current_unit="mA", time_unit="ms")),  # laser in m next to a count encoder
])
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_extra_columns_declared_in_log_come_out_in_si(tmp_path: pathlib.Path, runs: dict, key: tuple[int, float],
                                                      units: dict, suffix: str) -> None:
    rr = runs[key]
    path = rigsim.write_log(rr, tmp_path / f"log{suffix}", columns=COLUMNS, laser=[1, 2], **units)
    section = rigsim.log_section(rr.rig, columns=COLUMNS, **units)
    laser_scale = 1.0 if units.get("counts") else 1e-6
    fmt = dataclasses.replace(_format(section), columns={"ref2": LogColumn("laser2", laser_scale)})
    log = read_log(path, _setup(rr.rig, fmt))
    # Declared: under its name, in m. Undeclared: under the file's name, in the file's unit.
    assert sorted(log.columns) == ["laser1", "ref2"] and log.si_columns == {"ref2"}
    np.testing.assert_allclose(log.columns["ref2"], rr.positions[:, 2], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(log.columns["laser1"], rr.positions[:, 1] / laser_scale, rtol=1e-12, atol=1e-15)
    # Parts of the log keep the names and which are in SI.
    tail = log.tail(0.25)
    assert tail.si_columns == {"ref2"} and len(tail.columns["ref2"]) == tail.nsamples


def test_extra_column_keeps_the_samples_current_shift_keeps(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    text = _table([(t, x, i, 1e6 * x) for t, x, i in rows], "t,x_a,i_a,L")
    fmt = LogFormat(current_shift=2, columns={"laser": LogColumn("L", 1e-6)})
    log = read_log(_csv(tmp_path, text), dataclasses.replace(SETUP_1K, log=fmt))
    np.testing.assert_allclose(log.columns["laser"], log.x_a, rtol=1e-12)


def test_extra_column_errors(tmp_path: pathlib.Path) -> None:
    text = _table(_rows(), "t,x_a,i_a")
    missing = dataclasses.replace(SETUP_1K, log=LogFormat(columns={"laser": LogColumn("L")}))
    with pytest.raises(ValueError, match=r"no column 'L' \(laser\); the file has 't', 'x_a', 'i_a'"):
        read_log(_csv(tmp_path, text), missing)
    rows = _rows()
    text = _table([(t, x, i, 1.0, 2.0) for t, x, i in rows], "t,x_a,i_a,L,laser")
    with pytest.raises(ValueError, match="reads column 'L' as 'laser', but the file also has a column 'laser'"):
        read_log(_csv(tmp_path, text), missing)


def test_nan_in_an_extra_column_is_kept_as_nan(tmp_path: pathlib.Path) -> None:
    lines = _table([(t, x, i, 1.0) for t, x, i in _rows()], "t,x_a,i_a,L").splitlines()
    lines[8] = lines[8].rsplit(",", 1)[0] + ","  # sample 7: an empty reference cell
    setup = dataclasses.replace(SETUP_1K, log=LogFormat(columns={"laser": LogColumn("L", 1e-3)}))
    log = read_log(_csv(tmp_path, "\n".join(lines) + "\n"), setup)
    assert np.flatnonzero(np.isnan(log.columns["laser"])).tolist() == [7] and not log.rejected.any()
    assert np.nanmax(log.columns["laser"]) == pytest.approx(1e-3)


def _same_log(a: pathlib.Path, b: pathlib.Path) -> None:
    la, lb = read_log(a, SETUP_1K), read_log(b, SETUP_1K)
    for name in ("t", "x_a", "i_a"):
        np.testing.assert_array_equal(getattr(la, name), getattr(lb, name))


@pytest.mark.parametrize("variant", ["bom", "crlf", "semicolon", "semicolon_decimal_comma", "tab_decimal_comma",
                                     "trailing_empty_columns", "comments"])
def test_spreadsheet_and_logger_formats_read_like_plain_csv(tmp_path: pathlib.Path, variant: str) -> None:
    rows = _rows()
    plain = _csv(tmp_path, _table(rows))
    text = _table(rows)
    if variant == "bom":
        text = "\ufeff" + text
    elif variant == "crlf":
        text = text.replace("\n", "\r\n")
    elif variant == "semicolon":
        text = text.replace(",", ";")
    elif variant == "semicolon_decimal_comma":
        text = text.replace(",", ";").replace(".", ",")
    elif variant == "tab_decimal_comma":
        text = text.replace(",", "\t").replace(".", ",")
    elif variant == "trailing_empty_columns":
        text = text.replace("\n", ",,\n")
    else:
        text = "# drive logger 2.1\n# axis 1\n" + text
    other = tmp_path / f"{variant}.csv"
    other.write_bytes(text.encode())
    _same_log(other, plain)


def test_an_unnamed_column_with_values_is_refused(tmp_path: pathlib.Path) -> None:
    text = _table([(*r, 1.0) for r in _rows()], header="t,x_a,i_a,")
    with pytest.raises(ValueError, match="column 4 has values but no name"):
        read_log(_csv(tmp_path, text), SETUP_1K)


def test_a_cut_off_last_line_is_dropped_with_a_warning(tmp_path: pathlib.Path) -> None:
    rows = _rows(51)
    text = _table(rows)
    cut = text[: text.rindex(",") + 3]  # the last current cut to two characters, no line end
    with pytest.warns(LogWarning, match=r"the last line \(row 52\) has no line end"):
        log = read_log(_csv(tmp_path, cut), SETUP_1K)
    assert log.nsamples == 50
    np.testing.assert_array_equal(log.i_a, [r[2] for r in rows[:50]])


@pytest.mark.parametrize("flipped", ["x_a", "i_a"])
def test_a_flipped_sign_is_refused_and_a_negative_scale_undoes_it(tmp_path: pathlib.Path, runs: dict,
                                                                   flipped: str) -> None:
    run = runs[(2, 1e-3)]
    setup = _setup(_rig(2, 1e-3))
    x = -run.x_enc if flipped == "x_a" else run.x_enc
    i = -run.i_cmd if flipped == "i_a" else run.i_cmd
    p = _csv(tmp_path, _table(list(zip(run.t, x, i))))
    with pytest.raises(ValueError, match=r"column 'x_a' accelerates against column 'i_a' .*negate log.x_a.scale"):
        read_log(p, setup)
    fixed = dataclasses.replace(setup.log, **{flipped: LogColumn(flipped, -1.0)})
    log = read_log(p, dataclasses.replace(setup, log=fixed))
    np.testing.assert_array_equal(log.x_a, run.x_enc)
    np.testing.assert_array_equal(log.i_a, run.i_cmd)


def test_rows_are_the_files_line_numbers_with_comment_lines(tmp_path: pathlib.Path) -> None:
    rows = [tuple(repr(float(v)) for v in r) for r in _rows()]
    rows[20] = (rows[20][0], "nan", rows[20][2])
    text = "# logger 2.1\n# axis 1\nt,x_a,i_a\n" + "".join(",".join(r) + "\n" for r in rows[:10]) + "# resumed\n" + \
        "".join(",".join(r) + "\n" for r in rows[10:])
    assert text.splitlines()[24].split(",")[1] == "nan"  # line 25 of the file
    with pytest.raises(ValueError, match="row 25, column 'x_a': NaN"):
        read_log(_csv(tmp_path, text), SETUP_1K)


def test_a_repeated_timestamp_names_both_rows(tmp_path: pathlib.Path) -> None:
    rows = _rows()
    rows.insert(21, rows[20])  # the row written twice: file lines 22 and 23
    with pytest.raises(ValueError, match=r"row 23, column 't': time must increase strictly, got 0.02 s after 0.02 s "
                                         r"\(row 22 has the same time: a repeated row or timestamp\? delete it\)$"):
        read_log(_csv(tmp_path, _table(rows)), SETUP_1K)


@pytest.mark.parametrize(("x_scale", "i_scale"), [(1e-6, 1.0), (1.0, 1e3), (1.0, 1e-3), (1e6, 1.0)])
def test_a_log_read_in_the_wrong_units_is_refused_by_the_mass_it_implies(tmp_path: pathlib.Path, runs: dict,
                                                                        x_scale: float, i_scale: float) -> None:
    """um-as-m, mA-as-A and the reverse: k_f i_a against x_a's acceleration gives a mass 1e3 to 1e6 off."""
    run = runs[(2, 1e-3)]
    setup = _setup(_rig(2, 1e-3))
    p = _csv(tmp_path, _table(list(zip(run.t, run.x_enc, run.i_cmd))))
    read_log(p, setup)  # the right units pass
    fmt = dataclasses.replace(setup.log, x_a=LogColumn("x_a", x_scale), i_a=LogColumn("i_a", i_scale))
    with pytest.raises(ValueError, match=r"imply a moving mass of .* kg .*the set-up's actuator is 0.059 kg and the "
                                         r"whole chain 0.097 kg: check log.x_a.scale"):
        read_log(p, dataclasses.replace(setup, log=fmt))
