"""The commissioning commands as a new user meets them: wrong files named in one line, typos caught
before the runtime runs, and a progress bar on estimate and validate."""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
import pytest

import rigsim
from arso.cli import main
from arso.models import MassSpringChain
from arso.setup_file import LogColumn, LogFormat, Setup

TS = 1e-3
SETUP = Setup(TS, MassSpringChain(0.059, 6.43, [0.019, 0.019], [300.0, 300.0], [0.1, 0.1]), 1e-6)
RIG = rigsim.Rig(0.059, 6.43, (0.019, 0.019), (300.0, 300.0), (0.1, 0.1), sample_time=TS)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, pathlib.Path]:
    d = tmp_path_factory.mktemp("rig")
    setup = SETUP.save(d / "rig.toml")
    run = rigsim.run(RIG, rigsim.multisine([2e-3], [3.0], 1.0, TS), seed=1)
    log = rigsim.write_log(run, d / "run.csv", laser=[2])
    renamed = rigsim.write_log(run, d / "drive.csv", columns={"t": "time", "x_a": "enc", "i_a": "iq"})
    design = d / "design.json"
    assert main(["design", str(setup), "--out", str(design), "--quiet"]) == 0
    return {"setup": setup, "log": log, "renamed": renamed, "design": design, "dir": d}


def _one_line_failure(capsys: pytest.CaptureFixture[str], argv: list[str], *expected: str) -> None:
    capsys.readouterr()
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and all(e in err for e in expected), err


def test_a_setup_file_given_as_design_is_named(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    _one_line_failure(capsys, ["estimate", str(files["setup"]), str(files["log"]), "--out", str(files["dir"] / "e.csv")],
                      f"{files['setup']}: ", "not valid JSON", "expected a design file from arso design")


def test_unmapped_columns_without_setup_point_to_setup(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    _one_line_failure(capsys, ["estimate", str(files["design"]), str(files["renamed"]), "--out",
                               str(files["dir"] / "e.csv")],
                      "no column 't'", "no --setup was given")
    # One remedy, the one that applies: the set-up file, not a [log] section the user has not given.
    main(["estimate", str(files["design"]), str(files["renamed"]), "--out", str(files["dir"] / "e.csv")])
    err = capsys.readouterr().err
    assert err.endswith("(no --setup was given: give the set-up file whose [log] section maps them)\n"), err
    assert "map them in the set-up's [log] section" not in err, err


def test_unknown_reference_state_is_refused_before_the_runtime_runs(capsys: pytest.CaptureFixture[str], files: dict,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    import arso.commission

    def boom(*_args: object, **_kw: object) -> None:
        raise AssertionError("the runtime ran")

    monkeypatch.setattr(arso.commission, "_run", boom)
    _one_line_failure(capsys, ["validate", str(files["design"]), str(files["log"]), "--reference", "laser2=x9"],
                      "reference laser2=x9: unknown state 'x9'; the design estimates x1, v1, x2, v2")


@pytest.mark.parametrize("command", ["estimate", "validate"])
def test_estimate_and_validate_draw_a_progress_bar(capsys: pytest.CaptureFixture[str], files: dict,
                                                   command: str) -> None:
    extra = ["--out", str(files["dir"] / "e.csv")] if command == "estimate" else ["--reference", "laser2=x2"]
    capsys.readouterr()
    assert main([command, str(files["design"]), str(files["log"]), *extra, "--progress"]) == 0
    err = capsys.readouterr().err
    assert f"arso {command}" in err and "\r" not in err
    assert "100%" in err.splitlines()[-1], err  # the last line says it finished, not "0%"
    assert main([command, str(files["design"]), str(files["log"]), *extra, "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_design_c_takes_a_header_name_or_a_directory(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    d = files["dir"]
    assert main(["design", str(files["setup"]), "--out", str(d / "d1.json"), "--c", str(d / "fw" / "axis.h"),
                 "--quiet"]) == 0
    assert sorted(p.name for p in (d / "fw").iterdir()) == ["axis.c", "axis.h"]
    assert "int32_t axis_init(void);" in (d / "fw" / "axis.h").read_text()
    assert main(["design", str(files["setup"]), "--out", str(d / "d2.json"), "--c", str(d / "fwdir"), "--quiet"]) == 0
    assert sorted(p.name for p in (d / "fwdir").iterdir()) == ["arso_design.c", "arso_design.h"]
    _one_line_failure(capsys, ["design", str(files["setup"]), "--out", str(d / "d3.json"), "--c",
                               str(d / "fw" / "Bad-Name.h"), "--quiet"], "--c ", "Bad-Name.h: name must be")
    assert not (d / "d3.json").exists()  # nothing written when the C name is refused


def test_validate_takes_allow_gaps(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    lines = files["log"].read_text().splitlines()
    gappy = files["dir"] / "gappy.csv"
    gappy.write_text("\n".join(lines[:401] + lines[404:]) + "\n")  # the logger lost samples 400-402
    argv = ["validate", str(files["design"]), str(gappy), "--reference", "laser2=x2", "--quiet"]
    _one_line_failure(capsys, argv, "a gap of", "--allow-gaps")
    assert main(argv + ["--allow-gaps"]) == 0
    assert "laser2 vs x2: worst error" in capsys.readouterr().out


def test_missing_reference_samples_do_not_delay_convergence(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    """Empty laser cells (the reference sensor dropped out) are left out, not counted as outside the band."""
    lines = files["log"].read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("laser2")
    holey = files["dir"] / "holey.csv"
    rows = [line.split(",") for line in lines[1:]]
    for k in (600, 601, 602):
        rows[k][col] = ""
    holey.write_text("\n".join([lines[0]] + [",".join(r) for r in rows]) + "\n")
    capsys.readouterr()
    outputs = []
    for log in (files["log"], holey):
        assert main(["validate", str(files["design"]), str(log), "--reference", "laser2=x2", "--quiet"]) == 0
        outputs.append(capsys.readouterr().out)
    assert "converged (within 5 %) after 0.000 s" in outputs[0]
    assert outputs[1] == outputs[0]


def test_identify_does_not_suggest_allow_gaps_it_lacks(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    lines = files["log"].read_text().splitlines()
    gappy = files["dir"] / "ident_gappy.csv"
    gappy.write_text("\n".join(lines[:301] + lines[303:]) + "\n")
    argv = ["identify", str(files["setup"]), str(gappy), "--out", str(files["dir"] / "id.toml")]
    _one_line_failure(capsys, argv, "row 302, column 't': a gap of", "identification needs a complete log")
    assert main(argv) == 1 and "--allow-gaps" not in capsys.readouterr().err
    # An empty encoder cell too (allow_gaps would pass it on, identify cannot).
    rows = [line.split(",") for line in lines]
    rows[200][rows[0].index("x_a")] = ""
    holey = files["dir"] / "ident_holey.csv"
    holey.write_text("\n".join(",".join(r) for r in rows) + "\n")
    argv = ["identify", str(files["setup"]), str(holey), "--out", str(files["dir"] / "id.toml")]
    _one_line_failure(capsys, argv, "row 201, column 'x_a': empty cell (identification needs a complete log")
    assert main(argv) == 1 and "--allow-gaps" not in capsys.readouterr().err


def test_excite_draws_a_progress_bar(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    argv = ["excite", str(files["setup"]), "--out", str(files["dir"] / "ref.csv")]
    capsys.readouterr()
    assert main(argv + ["--progress"]) == 0
    err = capsys.readouterr().err
    assert "arso excite" in err and "\r" not in err
    assert main(argv + ["--quiet"]) == 0 and capsys.readouterr().err == ""


def test_validate_reports_the_logs_timing(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    """The jitter the log check measured is printed (here a logger whose clock is 20 µs late once)."""
    lines = files["log"].read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("t")
    rows = [line.split(",") for line in lines[1:]]
    rows[500][col] = repr(float(rows[500][col]) + 2e-5)
    late = files["dir"] / "late.csv"
    late.write_text("\n".join([lines[0]] + [",".join(r) for r in rows]) + "\n")
    capsys.readouterr()
    assert main(["validate", str(files["design"]), str(late), "--reference", "laser2=x2"]) == 0
    out = capsys.readouterr().out
    assert f"{late}: {len(rows)} samples at 0.001 s, timing jitter 2e-05 s" in out, out


def test_identify_names_the_units_of_a_log_read_at_the_wrong_scale(capsys: pytest.CaptureFixture[str],
                                                                   files: dict) -> None:
    """An encoder in m read as if in um (scale 1e6): refused when read, naming the mass it implies and both scales."""
    d = files["dir"]
    wrong = dataclasses.replace(SETUP, log=LogFormat(x_a=LogColumn("x_a", 1e6))).save(d / "um_as_m.toml")
    _one_line_failure(capsys, ["identify", str(wrong), str(files["log"]), "--out", str(d / "id.toml")],
                      "columns 'x_a' and 'i_a' imply a moving mass of ", "check log.x_a.scale = 1e+06 (to m) and "
                      "log.i_a.scale = 1 (to A)")


def test_identify_refuses_a_current_far_above_max_current(capsys: pytest.CaptureFixture[str], files: dict,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """A current in A read as if in mA (scale 1e3) with max_current set: refused before the fit, naming i_a's scale.

    The log is refused when read (the mass its x_a and i_a imply), before identify's own max_current check.
    """
    import arso.identify_rig

    def boom(*args: object, **kwargs: object) -> None:
        raise AssertionError("the fit ran")

    monkeypatch.setattr(arso.identify_rig, "identify", boom)
    d = files["dir"]
    wrong = dataclasses.replace(SETUP, max_current=0.1, log=LogFormat(i_a=LogColumn("i_a", 1e3))).save(d / "ma.toml")
    _one_line_failure(capsys, ["identify", str(wrong), str(files["log"]), "--out", str(d / "id.toml")],
                      "imply a moving mass of 118 kg", "log.i_a.scale = 1000 (to A)")
    # The same current within the limit's reach is not refused by this check (the fit runs).
    right = dataclasses.replace(SETUP, max_current=0.1).save(d / "a.toml")
    with pytest.raises(AssertionError, match="the fit ran"):
        main(["identify", str(right), str(files["log"]), "--out", str(d / "id.toml")])


def test_log_warnings_are_one_line_naming_the_command(capsys: pytest.CaptureFixture[str], files: dict) -> None:
    """A stuck encoder is warned about in one line, without Python's file:line and source line."""
    lines = files["log"].read_text().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    for row in rows[300:500]:
        row[1] = rows[300][1]
    stuck = files["dir"] / "stuck.csv"
    stuck.write_text("\n".join([lines[0], *(",".join(row) for row in rows)]) + "\n")
    capsys.readouterr()
    assert main(["estimate", str(files["design"]), str(stuck), "--out", str(files["dir"] / "e.csv"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("arso estimate: warning: ") and "is stuck at" in err and err.count("\n") == 1, err


def test_estimate_counts_the_samples_clamped_to_the_setups_bounds(capsys: pytest.CaptureFixture[str],
                                                                   files: dict) -> None:
    """The log's current peaks at about 0.04 A: with max_current 0.01 A many samples are clamped, and said so."""
    d = files["dir"]
    tight = dataclasses.replace(SETUP, max_current=0.01).save(d / "tight.toml")
    capsys.readouterr()
    assert main(["estimate", str(files["design"]), str(files["log"]), "--setup", str(tight), "--out", str(d / "e.csv")]) == 0
    out = capsys.readouterr().out
    status = np.loadtxt(d / "e.csv", delimiter=",", skiprows=1)[:, -1]
    clamped = int((status == 2).sum())
    assert clamped > 0 and f"(0 rejected, {clamped} clamped to the set-up's bounds)" in out, out
    assert main(["estimate", str(files["design"]), str(files["log"]), "--out", str(d / "e.csv")]) == 0
    assert "clamped" not in capsys.readouterr().out
