"""C export (arso.to_c): generated header and source for the firmware's C API.

The literals are read back here with a regular expression and Python's float parser (not
with the exporter's own code) and compared bit for bit with the design rounded to f32.
The files are compiled with the host C compiler against ``include/arso.h``. Running them is
``make firmware-arm``'s job (QEMU, two design sizes, bit-exact against the host).
Hostile strings (newlines, other control characters, ``*/``) must be refused, directly and
through a JSON design file.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

import arso
from arso.export import RuntimeConfig, from_json, to_json
from arso.simulate import Sample, Scenario

REPO = Path(__file__).resolve().parents[1]
INCLUDE = REPO / "examples" / "firmware" / "include"
CHAIN = arso.MassSpringChain(0.059, 6.43, [0.019, 0.019], [300.0, 250.0], [0.10, 0.08])
DT = 1e-3


@pytest.fixture(scope="module")
def design() -> arso.ObserverDesign:
    return arso.design_lag_compensated(CHAIN, arso.modal_poles(CHAIN), DT, form="current",
                                       rfob=arso.RFOBParams(viscous=0.05, coulomb_velocity=0.01))


def arrays(source: str) -> dict[str, np.ndarray]:
    found = {}
    for name, body in re.findall(r"const float arso_design_(\w+)\[\d+\] = \{([^}]*)\};", source):
        found[name] = np.array([float(v.rstrip("f")) for v in re.findall(r"-?[0-9][0-9.e+-]*f", body)])
    return found


def test_literals_are_the_f32_design_bit_for_bit_row_major(tmp_path: Path, design: arso.ObserverDesign) -> None:
    header, source = arso.to_c(design, tmp_path)
    n = design.nstates
    assert n == 7
    assert f"#define ARSO_NX {n}" in header.read_text()
    got = arrays(source.read_text())
    assert sorted(got) == ["c", "d", "gamma0", "gamma1", "k", "phi"]
    for name in got:
        want = np.asarray(getattr(design, name), dtype=np.float32).ravel()  # row-major
        assert got[name].astype(np.float32).view(np.uint32).tolist() == want.view(np.uint32).tolist(), name
    text = source.read_text()
    dob = re.search(r"arso_design_dob = \{([^}]*)\}", text)
    assert dob is not None
    values = [v.strip() for v in dob.group(1).split(",")]
    assert np.float32(float(values[0].rstrip("f"))) == np.float32(design.dob.mass)
    assert np.float32(float(values[3].rstrip("f"))) == np.float32(DT)
    assert values[4] == str(design.dob.order)
    assert "NULL, 0u);" in text  # no bounds given; stability checked here, not again on the target


def test_bounds_and_flags_reach_the_init_call(tmp_path: Path, design: arso.ObserverDesign) -> None:
    _, source = arso.to_c(design, tmp_path, bounds=((-0.25, 0.5), (-3, 3)), require_stable=False,
                          name="axis2")
    text = source.read_text()
    assert "static const arso_bounds_t axis2_bounds = {-0.25f, 0.5f, -3.0f, 3.0f};" in text
    assert "&axis2_bounds, 0u);" in text
    assert (tmp_path / "axis2.h").exists()
    _, source = arso.to_c(design, tmp_path, check_on_target=True)
    assert "NULL, ARSO_INIT_REQUIRE_STABLE);" in source.read_text()


def test_generated_code_compiles_against_the_c_api(tmp_path: Path, design: arso.ObserverDesign) -> None:
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc is not None, "a C compiler is needed (make firmware needs one too)"
    arso.to_c(design, tmp_path, bounds=((-0.1, 0.1), (-3.0, 3.0)))
    main = tmp_path / "main.c"
    main.write_text('#include "arso_design.h"\nint use(void) { return arso_design_init() + ARSO_NX; }\n')
    for src in ("arso_design.c", "main.c"):
        subprocess.run([cc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{INCLUDE}",
                        f"-I{tmp_path}", "-c", str(tmp_path / src), "-o", str(tmp_path / (src + ".o"))],
                       check=True)
    # A translation unit that expects another size does not compile.
    wrong = tmp_path / "wrong.c"
    wrong.write_text('#define ARSO_NX 8\n#include "arso_design.h"\n')
    result = subprocess.run([cc, "-std=c11", f"-I{INCLUDE}", f"-I{tmp_path}", "-c", str(wrong), "-o",
                             str(tmp_path / "wrong.o")], capture_output=True, text=True)
    assert result.returncode != 0 and "7-state design" in result.stderr


HOSTILE = ["x\n#include <stdlib.h>\nint injected;", "x\r\ny", "tab\there", "nul\x00", "bell\x07", "del\x7f",
           "c1\x85control", "ends */ int injected; /*"]


@pytest.mark.parametrize("text", HOSTILE)
@pytest.mark.parametrize("where", ["method", "state_names", "metadata_key", "metadata_value"])
def test_hostile_strings_are_refused(tmp_path: Path, design: arso.ObserverDesign, text: str, where: str) -> None:
    cfg = RuntimeConfig.from_design(design)
    # RuntimeConfig refuses control characters itself (dataclasses.replace re-validates);
    # to_c refuses what can still reach it, e.g. a comment terminator.
    with pytest.raises(ValueError, match=r"control characters|\*/"):
        if where == "method":
            cfg = dataclasses.replace(cfg, method=text)
        elif where == "state_names":
            cfg = dataclasses.replace(cfg, state_names=(text,) + cfg.state_names[1:])
        elif where == "metadata_key":
            cfg = dataclasses.replace(cfg, metadata={text: 1})
        else:
            cfg = dataclasses.replace(cfg, metadata={"note": text})
        arso.to_c(cfg, tmp_path)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_hostile_json_design_is_refused(tmp_path: Path, design: arso.ObserverDesign) -> None:
    doc = json.loads(to_json(RuntimeConfig.from_design(design)))
    doc["data"]["method"] = "lag\n}\nint arso_design_init(void) { return 0; }\n/*"
    with pytest.raises(ValueError, match="method must not contain control characters"):
        arso.to_c(from_json(json.dumps(doc)), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_unstable_design_is_refused_unless_asked(tmp_path: Path, design: arso.ObserverDesign) -> None:
    unstable = dataclasses.replace(RuntimeConfig.from_design(design), k=np.zeros((design.nstates, 1)),
                                   phi=1.01 * np.eye(design.nstates))
    with pytest.raises(ValueError, match=r"unstable: .* spectral radius 1.01 >= 1"):
        arso.to_c(unstable, tmp_path)
    assert list(tmp_path.iterdir()) == []
    _, source = arso.to_c(unstable, tmp_path, require_stable=False)
    assert "NULL, 0u);" in source.read_text()


def test_errors_name_the_argument(tmp_path: Path, design: arso.ObserverDesign) -> None:
    with pytest.raises(ValueError, match="name must be a lower-case C identifier"):
        arso.to_c(design, tmp_path, name="Bad-Name")
    for taken in ("arso", "arso_feedback"):  # arso_init / arso_feedback_init are library functions
        with pytest.raises(ValueError, match=f"{taken}_init is a function of the C library"):
            arso.to_c(design, tmp_path, name=taken)
    assert not list(tmp_path.iterdir()), "a refused export must write nothing"
    with pytest.raises(ValueError, match="directory must be an existing directory"):
        arso.to_c(design, tmp_path / "missing")
    with pytest.raises(ValueError, match="bounds must be"):
        arso.to_c(design, tmp_path, bounds=(1.0, 2.0))
    with pytest.raises(ValueError, match="lower end"):
        arso.to_c(design, tmp_path, bounds=((1.0, -1.0), (-3.0, 3.0)))
    with pytest.raises(ValueError, match="bounds must be finite"):
        arso.to_c(design, tmp_path, bounds=((-np.inf, 1.0), (-3.0, 3.0)))
    with pytest.raises(ValueError, match="x0 must be zero"):
        arso.to_c(dataclasses.replace(design, x0=np.ones(design.nstates)), tmp_path)
    with pytest.raises(ValueError, match="not finite in f32"):
        arso.to_c(dataclasses.replace(design, phi=design.phi * 1e40), tmp_path)
    with pytest.raises(ValueError, match="rounds to zero in f32"):
        arso.to_c(dataclasses.replace(RuntimeConfig.from_design(design), sample_time=1e-50), tmp_path)
    with pytest.raises(ValueError, match="reaction-force design"):
        arso.to_c(arso.kalman_encoder(CHAIN, DT), tmp_path)


# --- State feedback through the C path (arso.feedback_to_c, arso_control_step) ---------------

FIRMWARE = REPO / "examples" / "firmware"
STEPS = 600
MOVE = 2e-3  # m, of the last mass
LIMIT = 0.15  # A: below the unsaturated peak of the move (0.21 A), so both branches of the law run


@pytest.fixture(scope="module")
def lag_design() -> arso.ObserverDesign:
    # The recommended design of the paper's chain: 6 plant + 2 DOB error + 1 RFOB states. (The
    # 8-state full-system ARSO of the default library build is unstable with state feedback:
    # its reaction force lags.)
    chain = arso.paper_chain()
    return arso.design_lag_compensated(chain, arso.modal_poles(chain), DT, form="current")


@pytest.fixture(scope="module", params=["plain", "integral"])
def law(request: pytest.FixtureRequest) -> arso.StateFeedbackDesign:
    # The integral law (default weight): conditional integration while saturated, a clamp at 0.05 A.
    extra = {"integral": True, "integral_limit": 0.05} if request.param == "integral" else {}
    return arso.lqr_design(arso.paper_chain(), DT, delay=True, current_limit=LIMIT, **extra)


class Recorder:
    """The f64 Python runtime's controlled step on the simulated plant, recording the encoder."""

    def __init__(self, design: object, law: arso.StateFeedbackDesign) -> None:
        self.est = RuntimeConfig.from_design(design).build("float64")  # type: ignore[arg-type]
        self.fb = law.build(design)  # type: ignore[arg-type]
        self.encoder: list[float] = []
        self.pending, self.integral = 0.0, 0.0

    def reset(self) -> None:
        self.est.reset()
        self.encoder, self.pending, self.integral = [], 0.0, 0.0

    def step(self, sample: Sample) -> float:
        applied = self.pending
        self.est.step(sample.encoder, applied)
        self.pending, self.integral = self.fb.update(sample.encoder, self.est.signals().velocity, self.est.estimate,
                                                     applied, MOVE if sample.k >= 5 else 0.0, self.integral)
        self.encoder.append(sample.encoder)
        return applied




def signals(design: object, law: arso.StateFeedbackDesign) -> tuple[np.ndarray, np.ndarray]:
    """Encoder readings of a closed-loop 2 mm move on the paper's plant, and its reference, in f32."""
    rec = Recorder(design, law)
    arso.simulate_plant(arso.paper_chain(), Scenario(duration=STEPS * DT), controller=rec)
    r = np.where(np.arange(STEPS) >= 5, MOVE, 0.0)
    return np.array(rec.encoder, dtype=np.float32), r.astype(np.float32)


def python_currents(design: object, law: arso.StateFeedbackDesign, dtype: str, x_a: np.ndarray,
                    r: np.ndarray) -> np.ndarray:
    """The Python runtime's controlled step: apply the pending command, step, compute the next."""
    est = RuntimeConfig.from_design(design).build(dtype)  # type: ignore[arg-type]
    fb = law.build(design, dtype=dtype)  # type: ignore[arg-type]
    pending, z, out = 0.0, 0.0, []
    for x, ref in zip(x_a, r):
        applied = pending
        est.step(float(x), applied)
        pending, z = fb.update(float(x), est.signals().velocity, est.estimate, applied, float(ref), z)
        out.append(applied)
    return np.array(out)


def firmware_library(nx: int) -> Path:
    """The host release library for ``nx`` states, in its own target directory (so that it
    does not rebuild `make firmware`'s default 8-state one); a no-op when up to date."""
    cargo = shutil.which("cargo")
    assert cargo is not None, "cargo is needed to build the firmware library (make firmware needs it too)"
    target = FIRMWARE / "target" / f"pytest-nx{nx}"
    subprocess.run([cargo, "build", "--quiet", "--locked", "--release", "--manifest-path",
                    str(FIRMWARE / "Cargo.toml"), "--target-dir", str(target)], check=True,
                   env={**os.environ, "ARSO_NX": str(nx)})
    return target / "release" / "libarso_firmware.a"


def test_feedback_to_c_step_matches_the_python_runtime(tmp_path: Path, lag_design: arso.ObserverDesign,
                                                       law: arso.StateFeedbackDesign) -> None:
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc is not None, "a C compiler is needed (make firmware needs one too)"
    assert lag_design.nstates == 9
    arso.to_c(lag_design, tmp_path)
    arso.feedback_to_c(law, lag_design, tmp_path)
    x_a, r = signals(lag_design, law)
    assert x_a.shape == (STEPS,) and abs(float(x_a[-1]) - MOVE) < 0.1 * MOVE  # the loop made the move
    lit = lambda a: ", ".join(f"{float(v)!r}f" for v in a)  # noqa: E731 - repr of an f32 round-trips
    main = tmp_path / "main.c"
    main.write_text("\n".join([
        "#include <stdio.h>", '#include "arso_design.h"', '#include "arso_law.h"',
        f"static const float x_a[{STEPS}] = {{{lit(x_a)}}};", f"static const float r[{STEPS}] = {{{lit(r)}}};",
        "int main(void) {",
        "    if (arso_design_init() != ARSO_OK || arso_law_init() != ARSO_OK) return 2;",
        "    float x_hat[ARSO_NX], i;",
        f"    for (int k = 0; k < {STEPS}; k++) {{",
        "        if (arso_control_step(x_a[k], r[k], &i, x_hat) != ARSO_STATUS_ACCEPTED) return 3;",
        '        printf("%.9g\\n", (double)i);',
        "    }",
        "    return 0;",
        "}", ""]))
    exe = tmp_path / "controlled"
    subprocess.run([cc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{INCLUDE}", f"-I{tmp_path}",
                    str(main), str(tmp_path / "arso_design.c"), str(tmp_path / "arso_law.c"),
                    str(firmware_library(lag_design.nstates)),                    "-lm", "-o", str(exe)], check=True)
    c_out = np.array([float(v) for v in subprocess.run([str(exe)], check=True, capture_output=True,
                                                        text=True).stdout.split()])
    f32 = python_currents(lag_design, law, "float32", x_a, r)
    f64 = python_currents(lag_design, law, "float64", x_a, r)
    assert c_out.shape == (STEPS,) and c_out[0] == 0.0  # one-sample delay: nothing computed yet
    peak = float(np.max(np.abs(f64)))
    saturated = np.abs(f64) == LIMIT
    assert peak == LIMIT and 0 < np.sum(saturated) < 0.1 * STEPS
    # Same f32 arithmetic (the crate's, on bit-identical constants, printed with 9 digits):
    # equal to the f32 Python runtime to f32 rounding of each current.
    np.testing.assert_allclose(c_out, f32, rtol=0, atol=float(np.spacing(np.float32(peak))))
    # Against the float64 runtime: f32 rounds each constant and operation to 6e-8 relative,
    # and the observer's slow error poles carry the rounding over hundreds of samples; 4e-6 of
    # the peak was measured, so 2e-5 of it is the bound. A wrong gain, layout or delay
    # changes the currents by a fraction of the peak itself.
    err = float(np.max(np.abs(c_out - f64)))
    print(f"max |i_C - i_f64| = {err:.3g} A of a {peak:.3g} A peak")
    assert err <= 2e-5 * peak


def test_feedback_to_c_refuses_what_it_cannot_write(tmp_path: Path, lag_design: arso.ObserverDesign,
                                                     law: arso.StateFeedbackDesign) -> None:
    with pytest.raises(ValueError, match="delay=True"):
        arso.feedback_to_c(dataclasses.replace(law, delay=False, k_delay=0.0), lag_design, tmp_path)
    with pytest.raises(ValueError, match="name must not be 'arso_feedback'"):
        arso.feedback_to_c(law, lag_design, tmp_path, name="arso_feedback")
    with pytest.raises(ValueError, match="name must be a lower-case C identifier"):
        arso.feedback_to_c(law, lag_design, tmp_path, name="Law")
    with pytest.raises(ValueError, match="directory must be an existing directory"):
        arso.feedback_to_c(law, lag_design, tmp_path / "missing")
    cfg = RuntimeConfig.from_design(lag_design)
    with pytest.raises(ValueError, match=r"must not contain '\*/'"):
        arso.feedback_to_c(law, dataclasses.replace(cfg, method="x */ int injected; /*"), tmp_path)
    with pytest.raises(ValueError, match="not finite in f32"):
        arso.feedback_to_c(dataclasses.replace(law, N=1e40), lag_design, tmp_path)
    with pytest.raises(ValueError, match="does not estimate"):
        arso.feedback_to_c(law, arso.design_lag_compensated(CHAIN, arso.modal_poles(CHAIN), DT), tmp_path)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_feedback_header_refuses_another_size(tmp_path: Path, lag_design: arso.ObserverDesign,
                                              law: arso.StateFeedbackDesign) -> None:
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc is not None
    header, source = arso.feedback_to_c(law, lag_design, tmp_path)
    assert "static const float arso_law_current_limit = 0.15f;" in source.read_text()
    assert "arso_feedback_init(arso_law_actuator_gain, arso_law_gain, arso_law_reference_gain, " \
           "arso_law_delay_gain, &arso_law_current_limit);" in source.read_text()
    wrong = tmp_path / "wrong.c"
    wrong.write_text('#define ARSO_NX 8\n#include "arso_law.h"\n')
    result = subprocess.run([cc, "-std=c11", f"-I{INCLUDE}", f"-I{tmp_path}", "-c", str(wrong), "-o",
                             str(tmp_path / "wrong.o")], capture_output=True, text=True)
    assert result.returncode != 0 and "law for 9 states" in result.stderr


def test_to_c_warns_of_a_dob_outside_the_f32_range(tmp_path: Path) -> None:
    # The firmware runs in f32 only, so to_c warns as build("float32") does: g·Ts = 2e-3 < 3e-3.
    chain = arso.paper_chain()
    slow = arso.design_lag_compensated(chain, list(arso.modal_poles(chain)) + [-2.0] * 3, 1e-3,
                                       dob=arso.DOBParams(0.059, 6.43, 2.0), rfob=arso.RFOBParams(2.0))
    with pytest.warns(UserWarning, match="float32 DOB at g·Ts = 0.002"):
        arso.to_c(slow, tmp_path)
    (tmp_path / "ok").mkdir()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the paper's 628 rad/s DOB at 1 ms is inside the range
        arso.to_c(arso.design_lag_compensated(chain, arso.modal_poles(chain), 1e-3), tmp_path / "ok")
