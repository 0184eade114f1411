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
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import arso
from arso.export import RuntimeConfig, from_json, to_json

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
    assert "NULL," in text and "ARSO_INIT_REQUIRE_STABLE" in text  # no bounds given; stability checked


def test_bounds_and_flags_reach_the_init_call(tmp_path: Path, design: arso.ObserverDesign) -> None:
    _, source = arso.to_c(design, tmp_path, bounds=((-0.25, 0.5), (-3, 3)), require_stable=False,
                          name="axis2")
    text = source.read_text()
    assert "static const arso_bounds_t axis2_bounds = {-0.25f, 0.5f, -3.0f, 3.0f};" in text
    assert "&axis2_bounds, 0u);" in text
    assert (tmp_path / "axis2.h").exists()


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
