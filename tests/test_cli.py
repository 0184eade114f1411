"""The ``arso`` command: misuse in one line (status 2) before any work, --version, progress, and the
commissioning path from ``excite`` to ``design --rust`` on a log of the independent rig simulator."""

from __future__ import annotations

import csv
import pathlib
import re
import time

import numpy as np
import pytest

import rigsim
from arso.cli import main

RIG_TOML = """\
sample_time = 0.0005
[actuator]
mass = 0.0708
force_constant = 6.43
[chain]
masses = [0.0228, 0.0228]
stiffness = [360.0, 360.0]
damping = [0.12, 0.12]
[sensors]
encoder_resolution = 1e-6
current_noise = 0.0005
max_current = 5.0
[log]
t = { column = "time", scale = 1.0 }
x_a = { column = "enc", scale = 1e-6 }
i_a = { column = "iq_ref", scale = 1e-3 }
"""
# The true rig: every parameter 20 % below the data sheet above.
TRUE_RIG = rigsim.Rig(0.059, 6.43, (0.019, 0.019), (300.0, 300.0), (0.1, 0.1), current_noise=5e-4, sample_time=5e-4)
LOG_UNITS = dict(position_unit="um", current_unit="mA", columns={"t": "time", "x_a": "enc", "i_a": "iq_ref"})


def _one_line_misuse(capsys: pytest.CaptureFixture[str], argv: list[str], expected: str) -> None:
    start = time.monotonic()
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and expected in err, err
    assert out == "", out  # nothing ran, so nothing was printed
    assert time.monotonic() - start < 5.0  # refused before any work


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.metadata

    import arso

    assert main(["--version"]) == 0
    expected = getattr(arso, "__version__", None) or importlib.metadata.version("arso")
    assert capsys.readouterr().out.strip() == f"arso {expected}"


def test_misuse_is_one_line_with_status_2(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    blocker = tmp_path / "file"
    blocker.write_text("")
    for argv, expected in [
        (["excite", str(tmp_path / "missing.toml"), "--out", "r.csv"], "no such file"),
        (["excite", str(setup), "--out", str(blocker / "r.csv")], "is a file, not a directory"),
        (["excite", str(setup), "--out", str(tmp_path / "r.txt")], "expected a file ending in .csv"),
        (["excite", str(setup), "--out", str(tmp_path / "r.csv"), "--band", "60", "1"], "start frequency must be below"),
        (["excite", str(setup), "--out", str(tmp_path / "r.csv"), "--duration", "0.001"], "at least 20 samples"),
        (["compare", "--duration", "0.4"], "must exceed 0.5 s"),
        (["paper", "--out", str(blocker)], "is a file, expected a directory"),
        (["robustness", "--samples", "-1"], "expected a whole number >= 0"),
        (["design", str(setup), "--out", str(tmp_path / "d.json"), "--poles", "nofile"], "expected modal, paper or a file"),
        (["design", str(setup), "--out", str(tmp_path / "d.json"), "--method", "kalman-lag", "--poles", "paper"], "give no poles"),
        (["design", str(setup), "--out", str(tmp_path / "d.json"), "--method", "kalman-encoder", "--c", str(tmp_path / "fw")],
         "kalman-encoder has no DOB/RFOB"),
        (["validate", str(setup), str(setup), "--reference", "laser3"], "expected COLUMN=STATE"),
        # A laser measures a position: v3 was accepted and scored 1666 % against the laser's position.
        (["validate", str(setup), str(setup), "--reference", "laser3=v3"], "--reference laser3=v3: expected a mass position"),
        (["validate", str(setup), str(setup), "--reference", "laser3=x3", "laser1=f_hat"], "--reference laser1=f_hat:"),
        (["identify", str(setup), str(setup), "--out", str(tmp_path / "x.json")], "expected a file ending in .toml"),
        (["nonsense"], "invalid choice"),
        (["robustness", "--seed", "-1"], "argument --seed: expected a whole number >= 0"),
        (["control", "--seed", "-1"], "argument --seed: expected a whole number >= 0"),
        (["control", "--duration", "0.1"], "--duration 0.1: must exceed --move-time 0.15 s"),
    ]:
        _one_line_misuse(capsys, argv, expected)


def test_samples_zero_means_vertices_only(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    # Parsed (the help says "besides the vertices"): the refusal is about --out, checked before any work.
    _one_line_misuse(capsys, ["robustness", "--samples", "0", "--out", str(blocker)], "--out")


@pytest.mark.skipif(not pathlib.Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_an_out_directory_that_cannot_be_made_is_refused_before_any_work(capsys: pytest.CaptureFixture[str]) -> None:
    # Nothing can be created in /proc, even by root, for whom os.access says yes: the command used
    # to run to its end and then fail with status 1 on "[Errno 2] No such file or directory".
    for command in ("paper", "robustness", "control"):
        _one_line_misuse(capsys, [command, "--out", "/proc/arso-out"], "--out /proc/arso-out: cannot create anything in /proc")
    _one_line_misuse(capsys, ["compare", "--out", "/proc/arso-out", "--scenarios", "nominal", "--seeds", "1"],
                     "--out /proc/arso-out: cannot create anything in /proc")


def test_bad_setup_file_is_one_line_status_1(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML.replace("sample_time = 0.0005", "sample_time = 0.5"))
    assert main(["excite", str(setup), "--out", str(tmp_path / "r.csv")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "milliseconds typed as seconds" in err and str(setup) in err


def test_output_file_in_a_directory_not_yet_there(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    # The check lets a missing directory pass as creatable, so the command must create it.
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    ref = tmp_path / "new" / "ref.csv"
    assert main(["excite", str(setup), "--out", str(ref), "--quiet"]) == 0
    design, rust = tmp_path / "a" / "b" / "design.json", tmp_path / "c" / "estimator.rs"
    assert main(["design", str(setup), "--out", str(design), "--rust", str(rust), "--quiet"]) == 0
    assert "error" not in capsys.readouterr().err
    assert ref.stat().st_size > 0 and design.stat().st_size > 0 and rust.stat().st_size > 0
    # A refused command creates no directory.
    assert main(["design", str(setup), "--out", str(tmp_path / "d" / "d.json"), "--poles", "nofile"]) == 2
    assert not (tmp_path / "d").exists()


def test_a_pole_file_with_the_wrong_count_is_named(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    poles = tmp_path / "poles.txt"
    poles.write_text("-20+50j\n-20-50j\n-30\n")
    assert main(["design", str(setup), "--out", str(tmp_path / "d.json"), "--poles", str(poles)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{poles}: " in err and "got 3" in err, err


def test_noise_gain_of_an_encoder_kalman_design_without_a_warning(tmp_path: pathlib.Path) -> None:
    """``arso design`` printed scipy's LinAlgWarning (the Kronecker Lyapunov solve) for this design."""
    import warnings

    from arso.commission import design_setup, design_summary
    from arso.setup_file import Setup

    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    design = design_setup(Setup.load(setup), "kalman-encoder-disturbance")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gain = design_summary(design).noise_gain
    # Independent: P = sum_k E^k K K' E'^k by doubling (E^(2^60) vanishes for a stable design).
    e, p = design.error_matrix, design.predictor_gain @ design.predictor_gain.T
    for _ in range(60):
        p, e = p + e @ p @ e.T, e @ e
    positions = [design.state_names.index(f"x{j}") for j in (1, 2)]
    assert gain == pytest.approx(np.sqrt(max(p[i, i] for i in positions)), rel=1e-9)


def test_commissioning_from_excite_to_rust(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    ref = tmp_path / "ref.csv"
    assert main(["excite", str(setup), "--out", str(ref), "--duration", "2"]) == 0
    out = capsys.readouterr().out
    assert "peak current if the loop tracks the reference exactly:" in out and " A (" in out
    with ref.open() as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    reference = np.array([float(r["r"]) for r in rows])
    assert len(reference) == 4000

    # The user plays the reference through their own loop (here: the independent simulator) and logs it.
    log = rigsim.write_log(rigsim.run(TRUE_RIG, reference, seed=1), tmp_path / "ident.csv", **LOG_UNITS)
    identified, report = tmp_path / "identified.toml", tmp_path / "report"
    assert main(["identify", str(setup), str(log), "--out", str(identified), "--report", str(report), "--progress"]) == 0
    captured = capsys.readouterr()
    assert "\r" not in captured.err  # --progress into a redirected stream: lines, not \r frames
    assert "held-out validation (last 25 %" in captured.out and "m_a (kg)" in captured.out
    text = identified.read_text()
    assert text.startswith("# Identified by arso identify on ") and str(log) in text.splitlines()[0]
    assert sorted(p.name for p in report.iterdir()) == ["frequency_response.png", "parameters.md", "residual.png"]

    design, rust = tmp_path / "design.json", tmp_path / "estimator.rs"
    assert main(["design", str(identified), "--out", str(design), "--rust", str(rust)]) == 0
    out = capsys.readouterr().out
    assert "achieved poles (rad/s):" in out and "condition number" in out and "noise-to-estimate gain" in out
    assert "pub const" in rust.read_text()

    run = rigsim.run(TRUE_RIG, rigsim.multisine([3e-3, 1e-3], [1.3, 4.0], 1.5, 5e-4), seed=9)
    log2 = rigsim.write_log(run, tmp_path / "run.csv", laser=[2], **LOG_UNITS)
    est, plot = tmp_path / "est.csv", tmp_path / "est.png"
    assert main(["estimate", str(design), str(log2), "--setup", str(identified), "--out", str(est), "--plot", str(plot),
                 "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    with est.open() as fh:
        header = next(csv.reader(fh))
    assert header == ["t", "x1", "v1", "x2", "v2", "f_reac", "status"] and plot.stat().st_size > 0

    args = ["validate", str(design), str(log2), "--setup", str(identified), "--reference", "laser2=x2", "--after", "1"]
    assert main(args + ["--max-error", "0.3"]) == 0
    assert "laser2 vs x2: worst error" in capsys.readouterr().out
    assert main(args + ["--max-error", "0.001"]) == 3
    assert "above --max-error 0.001 %" in capsys.readouterr().out
    # The laser declared in [log] (um to m) gives the same result; a reference scale on top of it is misuse.
    assert main(args) == 0
    line = capsys.readouterr().out
    declared = tmp_path / "rig_laser.toml"
    declared.write_text(identified.read_text() + '\n[log.laser2]\ncolumn = "laser2"\nscale = 1e-6\n')
    args_declared = [*args[:4], str(declared), *args[5:]]
    assert main(args_declared) == 0
    assert capsys.readouterr().out == line
    assert main(args + ["--reference-scale", "1e-6"]) == 0 and capsys.readouterr().out == line
    _one_line_misuse(capsys, args_declared + ["--reference-scale", "1e-6"], "--reference-scale: every reference column")

    # A log at another rate than the design's is refused.
    fast = rigsim.write_log(rigsim.run(rigsim.Rig(0.059, 6.43, (0.019,) * 2, (300.0,) * 2, (0.1,) * 2, sample_time=1e-3),
                                       np.zeros(100)), tmp_path / "fast.csv")
    assert main(["estimate", str(design), str(fast), "--out", str(est)]) == 1
    assert "the set-up's sample_time is 0.0005 s" in capsys.readouterr().err


def test_compare_and_robustness_on_a_setup(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    """Any chain and sample time (here 2 masses at 2 kHz), friction relative to the set-up; progress as lines."""
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    assert main(["compare", "--setup", str(setup), "--seeds", "1", "--scenarios", "nominal", "friction", "--duration",
                 "0.8", "--no-identify", "--jobs", "1", "--quiet"]) == 0
    table = capsys.readouterr().out
    assert "| method | nominal | friction |" in table and table.strip().count("\n") == 1 + 8
    out = tmp_path / "rob"
    assert main(["robustness", "--setup", str(setup), "--samples", "0", "--out", str(out), "--jobs", "1",
                 "--progress"]) == 0
    captured = capsys.readouterr()
    assert "loop stable in" in captured.out and "\r" not in captured.err and "arso robustness" in captured.err
    assert sorted(p.name for p in out.iterdir()) == ["eigenvalue_cloud.png", "error_gain_histogram.png"]


FIGURE_COMMANDS = {
    "robustness": (["--samples", "0", "--jobs", "1"], "loop stable in"),
    "control": (["--duration", "0.6", "--mismatch-set", "2"], "SF + I: integral gain"),
    "paper": (["--seeds", "1", "--duration", "0.8", "--no-identify", "--jobs", "1"], "| method |"),
}


@pytest.mark.parametrize("command", sorted(FIGURE_COMMANDS))
def test_no_figures_writes_no_figure_and_prints_the_results(command: str, capsys: pytest.CaptureFixture[str],
                                                            tmp_path: pathlib.Path) -> None:
    """The long commands that draw figures by default take one option, --no-figures, named so in --help."""
    assert main([command, "--help"]) == 0
    assert "--no-figures" in capsys.readouterr().out
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    out = tmp_path / "out"
    extra, printed = FIGURE_COMMANDS[command]
    setup_option = [] if command == "paper" else ["--setup", str(setup)]
    assert main([command, *setup_option, *extra, "--out", str(out), "--no-figures", "--quiet"]) == 0
    assert printed in capsys.readouterr().out
    written = sorted(p.name for p in out.iterdir()) if out.exists() else []
    # The paper's tables and report are still written; robustness and control write only figures.
    assert written == (["report.md", "summary.json", "table.csv", "table.md"] if command == "paper" else [])


def test_compare_draws_no_figures_so_takes_no_figures_option(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--help"]) == 0
    help_text = capsys.readouterr().out
    assert "--no-figures" not in help_text and "table.md and table.csv" in help_text


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_robustness_progress_total_is_the_case_count_from_the_start(capsys: pytest.CaptureFixture[str],
                                                                    tmp_path: pathlib.Path, jobs: str) -> None:
    """The bar showed "0/SAMPLES" first and then jumped to the count with the vertices; every frame must show
    the one total, the number of cases the command reports (here two chunks of cases, and one task a job)."""
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    assert main(["robustness", "--setup", str(setup), "--samples", "300", "--out", str(tmp_path / "rob"), "--jobs", jobs,
                 "--progress"]) == 0
    out, err = capsys.readouterr()
    cases = int(re.search(r"^cases: (\d+),", out, re.MULTILINE).group(1))  # type: ignore[union-attr]
    frames = re.findall(r"\| *(\d+)/(\d+) \[", err)
    assert cases > 300 and len(frames) >= 2, err  # the vertices are counted; a first frame and a last one
    assert {int(total) for _, total in frames} == {cases}, err
    assert int(frames[0][0]) == 0 and int(frames[-1][0]) == cases, err


def test_estimate_gaps_dtype_and_all_states(capsys: pytest.CaptureFixture[str], tmp_path: pathlib.Path) -> None:
    setup = tmp_path / "rig.toml"
    setup.write_text(RIG_TOML)
    design = tmp_path / "design.json"
    assert main(["design", str(setup), "--out", str(design), "--quiet"]) == 0
    capsys.readouterr()
    run = rigsim.run(TRUE_RIG, rigsim.multisine([1e-3], [3.0], 0.3, 5e-4), seed=2)
    log = rigsim.write_log(run, tmp_path / "run.csv", **LOG_UNITS)
    lines = log.read_text().splitlines()
    log.write_text("\n".join(lines[:101] + lines[104:]) + "\n")  # the logger lost samples 100-102
    est = tmp_path / "est.csv"
    assert main(["estimate", str(design), str(log), "--setup", str(setup), "--out", str(est)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "row 102, column 'time': a gap of" in err and "--allow-gaps" in err
    assert main(["estimate", str(design), str(log), "--setup", str(setup), "--out", str(est), "--allow-gaps",
                 "--dtype", "float32", "--all-states"]) == 0
    assert "(3 rejected)" in capsys.readouterr().out
    with est.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:7] == ["t", "x1", "v1", "x2", "v2", "f_reac", "status"] and len(rows[0]) > 7  # + lag states
    assert [int(r[6]) for r in rows[1:]].count(3) == 3 and len(rows) == 1 + len(run.t)
