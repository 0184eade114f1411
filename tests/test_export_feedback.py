"""The exported law and controlled step build in a no_std crate and run as the Python runtime does."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import arso
from arso.export import to_rust
from arso.export_feedback import feedback_to_rust
from arso.feedback_design import lqr_design

REPO = Path(__file__).resolve().parents[1]
TARGET = REPO / "target" / "export-test"
CHAIN = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.10, 0.08, 0.15])
POLES = [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j]
STEPS = 200

MAIN_RS = """
use arso_feedback_check::{feedback, inputs};
fn main() {
    let mut axis = feedback::build().expect("valid design");
    for k in 0..inputs::X_A.len() {
        println!("{} {:e}", k, axis.step(inputs::X_A[k], inputs::R[k]));
    }
}
"""


def _inputs() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(STEPS) * 1e-3
    x = np.round((1e-3 * np.sin(2 * np.pi * 3 * t) + 2e-4 * np.sin(2 * np.pi * 17 * t)) / 1e-6) * 1e-6
    return x, np.where(t > 0.05, 0.002, 0.0)


@pytest.mark.parametrize("integral", [False, True])
def test_exported_controlled_step_matches_the_python_runtime(tmp_path: Path, integral: bool) -> None:
    cargo = shutil.which("cargo")
    assert cargo is not None, "cargo is needed to compile the exported Rust"
    design = arso.design_lag_compensated(CHAIN, POLES, 1e-3)
    fb = lqr_design(CHAIN, 1e-3, delay=True, current_limit=0.05,
                    **({"integral": True, "integral_weight": 1e11, "integral_limit": 0.02} if integral else {}))
    src = tmp_path / "src"
    src.mkdir()
    (tmp_path / "Cargo.toml").write_text(
        '[package]\nname = "arso-feedback-check"\nversion = "0.0.0"\nedition = "2021"\npublish = false\n\n'
        f'[workspace]\n\n[dependencies]\narso = {{ path = "{REPO.as_posix()}", default-features = false }}\n')
    shutil.copy(REPO / "Cargo.lock", tmp_path / "Cargo.lock")
    to_rust(design, src / "estimator.rs", "f64")
    feedback_to_rust(fb, design, src / "feedback.rs", "f64")
    x, r = _inputs()
    (src / "inputs.rs").write_text(f"pub const X_A: [f64; {STEPS}] = [{', '.join(repr(float(v)) for v in x)}];\n"
                                   f"pub const R: [f64; {STEPS}] = [{', '.join(repr(float(v)) for v in r)}];\n")
    (src / "lib.rs").write_text("#![no_std]\nmod estimator;\npub mod feedback;\npub mod inputs;\n")
    (src / "main.rs").write_text(MAIN_RS)
    proc = subprocess.run([cargo, "run", "--offline", "--quiet"], cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "CARGO_TARGET_DIR": str(TARGET)}, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "warning" not in proc.stderr, proc.stderr[-4000:]
    rust = np.array([float(line.split()[1]) for line in proc.stdout.splitlines()])

    est, law = design.build(), fb.build(design)
    pending, z, python, integrals = 0.0, 0.0, [], []
    for k in range(STEPS):
        python.append(pending)
        x_hat = est.step(x[k], pending)
        pending, z = law.update(x[k], est.signals().velocity, x_hat, pending, r[k], z)
        integrals.append(z)
    np.testing.assert_allclose(rust, python, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(rust)) == pytest.approx(0.05)  # the saturation was reached
    if integral:  # the integral acted, and reached its clamp
        assert np.max(np.abs(fb.K_i * np.array(integrals))) == pytest.approx(0.02)


def test_feedback_to_rust_refuses_a_law_without_the_delay(tmp_path: Path) -> None:
    design = arso.design_arso(CHAIN, POLES, 1e-3)
    with pytest.raises(ValueError, match="feedback must be designed with delay=True"):
        feedback_to_rust(lqr_design(CHAIN, 1e-3), design, tmp_path / "f.rs")
    with pytest.raises(ValueError, match="scalar must be 'f32' or 'f64'"):
        feedback_to_rust(lqr_design(CHAIN, 1e-3, delay=True), design, tmp_path / "f.rs", "f16")  # type: ignore[arg-type]
