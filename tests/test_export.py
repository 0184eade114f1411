"""Export (arso.export): Rust source compiled against the crate, and exact JSON.

The Rust test: designs are written with ``to_rust`` into a temporary crate (a
``#![no_std]`` library depending on this repository with ``default-features = false``,
plus a std binary that steps the estimators and prints every estimate), which cargo builds
and runs offline with the repository's Cargo.lock. The printed estimates are compared with
the Python runtime (``arso._core``) fed the same samples.

Tolerances, fixed before measuring: f64 within 1e-12 of each state's peak (same code and
constants; only libm's ``exp`` in the no_std constructors may differ from std's by an
ulp); f32 within 1e-4 of each state's peak (the golden-vector tests allow 1e-3). Literals
and JSON are checked bit for bit.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import shutil
import struct
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, reject
from hypothesis import strategies as st

from arso.designs import DOBParams, ObserverDesign, RFOBParams, design_arso, design_paper_form
from arso.export import FORMAT, VERSION, from_json, to_json, to_rust
from arso.runtime import Bounds, RuntimeConfig
from arso.kalman_design import kalman_encoder, kalman_reaction
from arso.lag import design_lag_compensated
from arso.models import MassSpringChain
from arso.robustness import robustness
from strategies import FAST, SAMPLE_TIMES, finite, physical_chains, stable_pole_sets

REPO = Path(__file__).resolve().parents[1]
TARGET = REPO / "target" / "export-test"
DT = 1e-3
CHAIN = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.10, 0.08, 0.15])
POLES = np.array([-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j])
STEPS = 300
# Tighter than the test signal (1.2 mm, 70 mA peak), so the clamping shows.
BOUNDS = Bounds(position=(-5e-4, 8e-4), current=(-0.04, 0.05))


def estimator_design() -> ObserverDesign:
    """Lag-compensated, current form, third-order DOB, RFOB corrections, non-zero x0."""
    d = design_lag_compensated(CHAIN, POLES, DT, form="current", dob=DOBParams(0.059, 6.43, 628.0, 3),
                               rfob=RFOBParams(mass_error=0.002, force_constant_error=0.1, viscous=0.05))
    return dataclasses.replace(d, x0=np.linspace(-1e-3, 2e-3, d.nstates))


def encoder_design() -> ObserverDesign:
    return kalman_encoder(CHAIN, DT)


def inputs() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(STEPS) * DT
    x = 1e-3 * np.sin(2 * np.pi * 3 * t) + 2e-4 * np.sin(2 * np.pi * 17 * t + 0.4)
    x = np.round(x / 1e-6) * 1e-6  # 1 µm encoder
    i = 0.05 * np.sin(2 * np.pi * 5 * t + 0.3) + 0.02 * np.sin(2 * np.pi * 40 * t)
    return x, i


MAIN_RS = """
use arso_export_check::{bounded, enc_f32, enc_f64, est_f32, est_f64, inputs, unstable};

macro_rules! run_estimator {
    ($m:ident, $t:ty, $tag:expr) => {{
        let mut e = $m::build().expect("build");
        for k in 0..inputs::X_A.len() {
            let x = e.step(inputs::X_A[k] as $t, inputs::I_A[k] as $t);
            let v: Vec<String> = x.iter().map(|v| format!("{:?}", v)).collect();
            println!("{} {} {}", $tag, k, v.join(" "));
        }
    }};
}

macro_rules! run_encoder {
    ($m:ident, $t:ty, $tag:expr) => {{
        let o = $m::build().expect("build");
        let mut s = $m::initial_state();
        for k in 0..inputs::X_A.len() {
            let (xa, ia) = (inputs::X_A[k] as $t, inputs::I_A[k] as $t);
            let x = o.step(&mut s, &arso::nalgebra::Vector3::new(xa, 0.0, ia), &arso::nalgebra::Vector1::new(xa));
            let v: Vec<String> = x.iter().map(|v| format!("{:?}", v)).collect();
            println!("{} {} {}", $tag, k, v.join(" "));
        }
    }};
}

fn main() {
    run_estimator!(est_f32, f32, "est_f32");
    run_estimator!(est_f64, f64, "est_f64");
    run_encoder!(enc_f32, f32, "enc_f32");
    run_encoder!(enc_f64, f64, "enc_f64");
    run_estimator!(bounded, f64, "bounded");
    match unstable::build() {
        Err(arso::Error::Unstable { spectral_radius }) => println!("unstable rejected {:?}", spectral_radius),
        Err(e) => println!("unstable other error {}", e),
        Ok(_) => println!("unstable accepted"),
    }
}
"""


@pytest.fixture(scope="session")
def rust_run(tmp_path_factory) -> subprocess.CompletedProcess[str]:
    """Build and run the generated crate once per session."""
    cargo = shutil.which("cargo")
    assert cargo is not None, "cargo is needed to compile the exported Rust (it builds the package too)"
    root = tmp_path_factory.mktemp("export-crate")
    src = root / "src"
    src.mkdir()
    (root / "Cargo.toml").write_text(
        '[package]\nname = "arso-export-check"\nversion = "0.0.0"\nedition = "2021"\npublish = false\n\n'
        "[workspace]\n\n[dependencies]\n"
        f'arso = {{ path = "{REPO.as_posix()}", default-features = false }}\n')
    shutil.copy(REPO / "Cargo.lock", root / "Cargo.lock")
    est, enc = estimator_design(), encoder_design()
    for scalar in ("f32", "f64"):
        to_rust(est, src / f"est_{scalar}.rs", scalar)
        to_rust(enc, src / f"enc_{scalar}.rs", scalar, name="ENCODER")
    unstable = RuntimeConfig(np.eye(2) * 1.01, np.zeros((2, 3)), np.zeros((2, 3)), [[1.0, 0.0]], np.zeros((1, 3)),
                             np.zeros((2, 1)), "predictor", DT, DOBParams(0.059, 6.43), RFOBParams())
    with pytest.warns(UserWarning, match=r"design is unstable.*spectral radius 1.01 >= 1; the firmware's build\(\) will refuse it"):
        to_rust(unstable, src / "unstable.rs", "f64", name="UNSTABLE")
    assert "// WARNING: unstable design" in (src / "unstable.rs").read_text()
    to_rust(est, src / "bounded.rs", "f64", name="BOUNDED", bounds=BOUNDS)
    x, i = inputs()
    (src / "inputs.rs").write_text(
        f"pub const X_A: [f64; {STEPS}] = [{', '.join(repr(float(v)) for v in x)}];\n"
        f"pub const I_A: [f64; {STEPS}] = [{', '.join(repr(float(v)) for v in i)}];\n")
    # Also used as documented, as private modules (`mod estimator; estimator::build()`),
    # where an unused item would warn.
    to_rust(est, src / "estimator.rs")
    to_rust(enc, src / "encoder.rs", name="ENCODER")
    (src / "lib.rs").write_text("#![no_std]\npub mod est_f32;\npub mod est_f64;\npub mod enc_f32;\npub mod enc_f64;\n"
                                "pub mod inputs;\npub mod unstable;\npub mod bounded;\nmod estimator;\nmod encoder;\n"
                                "pub fn private_modules_build() -> bool {\n"
                                "    estimator::build().is_ok() && encoder::build().is_ok()\n}\n")
    (src / "main.rs").write_text(MAIN_RS)
    env = {**os.environ, "CARGO_TARGET_DIR": str(TARGET)}
    proc = subprocess.run([cargo, "run", "--offline", "--quiet"], cwd=root, env=env, capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc


@pytest.fixture(scope="session")
def rust_output(rust_run) -> dict[str, np.ndarray]:
    """Estimates printed by the generated crate, by tag, shape (STEPS, nx)."""
    out: dict[str, list[list[float]]] = {}
    for line in rust_run.stdout.splitlines():
        if line.startswith("unstable"):
            out.setdefault("unstable", []).append([1.0 if "rejected" in line else 0.0])
            continue
        tag, k, *vals = line.split()
        rows = out.setdefault(tag, [])
        assert int(k) == len(rows)
        rows.append([float(v) for v in vals])
    return {tag: np.array(rows) for tag, rows in out.items()}


def test_rust_generated_files_build_without_warnings(rust_run):
    assert "warning" not in rust_run.stderr, rust_run.stderr[-4000:]


def assert_close_to_peak(got: np.ndarray, want: np.ndarray, rtol: float) -> float:
    assert got.shape == want.shape
    peak = np.max(np.abs(want), axis=0)
    err = np.max(np.abs(got - want), axis=0)
    assert np.all(peak > 0.0)
    worst = float(np.max(err / peak))
    assert worst <= rtol, f"worst relative error {worst:.3g} > {rtol:g}"
    return worst


@pytest.mark.parametrize("scalar, rtol", [("f64", 1e-12), ("f32", 1e-4)])
def test_rust_estimator_matches_python(rust_output, scalar, rtol):
    dtype = "float64" if scalar == "f64" else "float32"
    cast = np.float64 if scalar == "f64" else np.float32
    x, i = inputs()
    want = estimator_design().build(dtype=dtype).run(x.astype(cast).astype(np.float64),
                                                     i.astype(cast).astype(np.float64))["x_hat"]
    got = rust_output[f"est_{scalar}"]
    assert got.shape == (STEPS, estimator_design().nstates)
    assert_close_to_peak(got, np.asarray(want, dtype=np.float64), rtol)
    # x0 was exported: starting from zero instead gives a visibly different first estimate.
    zero = dataclasses.replace(estimator_design(), x0=None).build(dtype=dtype).run(x, i)["x_hat"]
    assert np.max(np.abs(got[0] - zero[0])) > 1e-4


@pytest.mark.parametrize("scalar, rtol", [("f64", 1e-12), ("f32", 1e-4)])
def test_rust_encoder_observer_matches_python(rust_output, scalar, rtol):
    dtype = "float64" if scalar == "f64" else "float32"
    cast = np.float64 if scalar == "f64" else np.float32
    x, i = inputs()
    xc, ic = x.astype(cast).astype(np.float64), i.astype(cast).astype(np.float64)
    obs = encoder_design().build(dtype=dtype)
    want = obs.run(np.column_stack([xc, np.zeros_like(xc), ic]), xc[:, None])
    assert_close_to_peak(rust_output[f"enc_{scalar}"], np.asarray(want, dtype=np.float64), rtol)


def test_rust_bounds_match_python(rust_output):
    x, i = inputs()
    want = estimator_design().build(bounds=BOUNDS).run(x, i)["x_hat"]
    assert_close_to_peak(rust_output["bounded"], np.asarray(want, dtype=np.float64), 1e-12)
    # The bounds matter: without them the estimate differs.
    free = estimator_design().build().run(x, i)["x_hat"]
    assert np.max(np.abs(rust_output["bounded"] - free)) > 1e-2 * np.max(np.abs(free))


def test_rust_build_rejects_an_unstable_observer(rust_output):
    assert rust_output["unstable"].tolist() == [[1.0]]


def constant(text: str, name: str) -> list[str]:
    m = re.search(rf"pub const {name}: \[f(32|64); (\d+)\] = \[(.*?)\];", text, re.S)
    assert m, name
    items = [v.strip() for v in m.group(3).replace("\n", " ").split(",") if v.strip()]
    assert len(items) == int(m.group(2))
    return items


@pytest.mark.parametrize("scalar", ["f32", "f64"])
def test_rust_literals_are_exact_and_row_major(tmp_path, scalar):
    d = estimator_design()
    text = to_rust(d, tmp_path / "e.rs", scalar, name="GAINS").read_text()
    cast = np.float32 if scalar == "f32" else np.float64
    for field, name in (("phi", "PHI"), ("gamma0", "GAMMA0"), ("gamma1", "GAMMA1"), ("c", "C"), ("d", "D"),
                        ("k", "K"), ("x0", "X0")):
        got = np.array([cast(float(v)) for v in constant(text, f"GAINS_{name}")])
        want = np.asarray(getattr(d, field), dtype=np.float64).astype(cast).ravel()  # row-major
        assert got.tobytes() == want.tobytes(), field
    assert f"pub const GAINS_NX: usize = {d.nstates};" in text
    assert "arso::Form::Current" in text and "arso::DobOrder::Third" in text
    assert "mass_error: 0.002," in text and "#![" not in text and "\nuse " not in text


def test_to_rust_errors(tmp_path):
    d = estimator_design()
    with pytest.raises(ValueError, match="scalar must be 'f32' or 'f64'"):
        to_rust(d, tmp_path / "x.rs", "f16")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="name must be an upper-case Rust identifier"):
        to_rust(d, tmp_path / "x.rs", name="estimator")
    big = dataclasses.replace(d, x0=np.full(d.nstates, 1e39))
    with pytest.raises(ValueError, match=r"ESTIMATOR_X0\[0\] = 1e\+39 is not finite in f32"):
        to_rust(big, tmp_path / "x.rs", "f32")
    with pytest.raises(ValueError, match="design has no 'k'"):
        to_rust({"phi": d.phi, "gamma0": d.gamma0, "gamma1": d.gamma1, "c": d.c, "d": d.d}, tmp_path / "x.rs")
    with pytest.raises(ValueError, match="bounds: an encoder design builds a bare LinearObserver"):
        to_rust(encoder_design(), tmp_path / "x.rs", bounds=BOUNDS)
    with pytest.raises(TypeError, match=r"bounds must be an arso.Bounds or \(\(x_low, x_high\), \(i_low, i_high\)\), got str"):
        to_rust(d, tmp_path / "x.rs", bounds="-1..1")  # type: ignore[arg-type]
    pairs = to_rust(d, tmp_path / "pairs.rs", bounds=(BOUNDS.position, BOUNDS.current)).read_text()
    assert pairs == to_rust(d, tmp_path / "bounds.rs", bounds=BOUNDS).read_text()


def test_to_rust_refuses_an_f32_sample_time_that_underflows(tmp_path):
    tiny = RuntimeConfig.from_design(estimator_design())
    tiny = dataclasses.replace(tiny, sample_time=1e-46, rfob=None, dob=None, output="x_a")
    with pytest.raises(ValueError, match=r"ESTIMATOR_SAMPLE_TIME = 1e-46 underflows in f32"):
        to_rust(tiny, tmp_path / "x.rs", "f32", require_stable=False)
    assert to_rust(tiny, tmp_path / "x.rs", "f64", require_stable=False).exists()


HOSTILE = "x\npub fn injected() {}\n//"


@pytest.mark.parametrize("where", ["method", "state_names", "metadata key", "metadata value"])
@pytest.mark.parametrize("character", ["\n", "\r", "\u2028", "\x00", "\x1b"])
def test_hostile_json_cannot_inject_code(tmp_path, where, character):
    doc = json.loads(to_json(RuntimeConfig.from_design(estimator_design())))
    payload = HOSTILE.replace("\n", character)
    if where == "method":
        doc["data"]["method"] = payload
    elif where == "state_names":
        doc["data"]["state_names"][1] = payload
    elif where == "metadata key":
        doc["data"]["metadata"] = {"dict": {payload: "v"}}
    else:
        doc["data"]["metadata"] = {"dict": {"note": payload}}
    with pytest.raises(ValueError, match="must not contain control characters"):
        design = from_json(json.dumps(doc))
        to_rust(design, tmp_path / "x.rs")
    assert not (tmp_path / "x.rs").exists()


def test_from_json_wraps_parser_failures():
    with pytest.raises(ValueError, match="text: the JSON is nested too deeply"):
        from_json("[" * 100_000 + "]" * 100_000)
    doc = json.loads(to_json(RuntimeConfig.from_design(estimator_design())))
    doc["data"]["sample_time"] = 10**400
    with pytest.raises(ValueError, match=r"RuntimeConfig.sample_time: 10+\.\.\. is outside the float range"):
        from_json(json.dumps(doc))
    doc = json.loads(to_json(RuntimeConfig.from_design(estimator_design())))
    doc["data"]["phi"]["ndarray"]["shape"] = [2**70, 0]
    doc["data"]["phi"]["ndarray"]["data"] = []
    with pytest.raises(ValueError, match=r"RuntimeConfig.phi.shape: .* is not a valid array shape"):
        from_json(json.dumps(doc))


# ---------------------------------------------------------------------------------------
# JSON


def assert_identical(a, b, where="design"):
    """Same type and bit-identical content, recursively."""
    assert type(a) is type(b), where
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            assert_identical(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    elif isinstance(a, float):
        assert struct.pack("<d", a) == struct.pack("<d", b), where
    elif isinstance(a, complex):
        assert struct.pack("<dd", a.real, a.imag) == struct.pack("<dd", b.real, b.imag), where
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), where
        for j, (x, y) in enumerate(zip(a, b)):
            assert_identical(x, y, f"{where}[{j}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for key in a:
            assert_identical(a[key], b[key], f"{where}[{key!r}]")
    else:
        assert a == b, where


def json_designs():
    special = np.array([[-0.0, math.inf, -math.inf], [math.nan, 5e-324, 1.7976931348623157e308]])
    cfg = RuntimeConfig.from_design(estimator_design())
    return {
        "arso": design_arso(CHAIN, POLES, DT),
        "lag-current-x0": estimator_design(),
        "kalman-encoder": encoder_design(),
        "kalman-reaction": kalman_reaction(CHAIN, DT),
        "paper-form": design_paper_form(CHAIN, POLES),
        "paper-form-discretized": design_paper_form(CHAIN, POLES).discretize(DT),
        "special-floats": dataclasses.replace(design_arso(CHAIN, POLES, DT), covariance=special),
        "runtime-config": dataclasses.replace(cfg, metadata={"author": "test", "run": 3, "gain": 0.1, "ok": True,
                                                             "none": None}),
    }


@pytest.mark.parametrize("name", list(json_designs()))
def test_json_round_trip_is_exact(name):
    d = json_designs()[name]
    text = to_json(d)
    back = from_json(text)
    assert_identical(d, back)
    assert to_json(back) == text
    doc = json.loads(text)
    assert doc["format"] == FORMAT and doc["version"] == VERSION and doc["kind"] == type(d).__name__


def test_json_classes_are_registered_dataclasses():
    """The serialiser does not import the designs: they register with json_class, which takes dataclasses only."""
    from arso.export import json_class
    from arso.paper_form import PaperFormDesign

    with pytest.raises(TypeError, match="not a dataclass"):
        json_class(int)

    @dataclasses.dataclass(frozen=True)
    class Unregistered:
        x: float = 1.0

    with pytest.raises(TypeError, match="design must be an ObserverDesign, PaperFormDesign or RuntimeConfig"):
        to_json(Unregistered())
    assert json_class(PaperFormDesign) is PaperFormDesign  # registering twice changes nothing


def corrupt(text: str, edit) -> str:
    doc = json.loads(text)
    edit(doc)
    return json.dumps(doc)


def test_json_errors_name_the_field():
    text = to_json(design_arso(CHAIN, POLES, DT))
    cases = [
        (lambda d: d["data"].pop("phi"), "ObserverDesign.phi: missing field"),
        (lambda d: d["data"]["dob"]["fields"].pop("mass"), "ObserverDesign.dob.mass: missing field"),
        (lambda d: d["data"]["phi"]["ndarray"]["data"].pop(), r"ObserverDesign.phi.data: expected 36 entries"),
        (lambda d: d["data"]["phi"]["ndarray"]["data"].__setitem__(3, "x"),
         r"ObserverDesign.phi.data\[3\]: expected a number"),
        (lambda d: d["data"].__setitem__("sample_time", "1 ms"), "ObserverDesign.sample_time: expected float"),
        (lambda d: d["data"]["dob"]["fields"].__setitem__("mass", -1.0),
         "ObserverDesign.dob: invalid DOBParams: mass must be finite and positive"),
        (lambda d: d["data"]["gamma0"]["ndarray"].__setitem__("shape", [5, 3]),
         r"ObserverDesign.gamma0.data: expected 15 entries"),
        (lambda d: d["data"].__setitem__("extra", 1), "ObserverDesign.extra: unknown field"),
        (lambda d: d["data"]["placement"].__setitem__("dataclass", "Evil"), "ObserverDesign.placement: unknown class"),
        (lambda d: d.__setitem__("version", VERSION + 1), "version: 2 is newer"),
        (lambda d: d.__setitem__("format", "other"), "format: expected 'arso-design'"),
        (lambda d: d.__setitem__("kind", "DOBParams"), "kind: expected one of"),
        (lambda d: d.pop("data"), "data: missing field of the document"),
    ]
    for edit, message in cases:
        with pytest.raises(ValueError, match=message):
            from_json(corrupt(text, edit))
    # Consistent shapes are checked across fields, not only per array.
    bad = corrupt(text, lambda d: d["data"]["k"]["ndarray"].update(shape=[5, 1], data=[0.0] * 5))
    with pytest.raises(ValueError, match=r"ObserverDesign.k must have shape \(6, 1\)"):
        from_json(bad)
    with pytest.raises(ValueError, match="text is not valid JSON"):
        from_json(text[:-5])
    with pytest.raises(TypeError, match="design must be an ObserverDesign, PaperFormDesign or RuntimeConfig"):
        to_json(CHAIN)


def test_runtime_config_is_a_design_everywhere():
    d = estimator_design()
    cfg = RuntimeConfig.from_design(d)
    for f in ("phi", "gamma0", "gamma1", "c", "d", "k", "x0"):
        np.testing.assert_array_equal(getattr(cfg, f), getattr(d, f))
    assert (cfg.form, cfg.sample_time, cfg.dob, cfg.rfob) == (d.form, d.sample_time, d.dob, d.rfob)
    assert cfg.state_names == d.state_names and cfg.method == d.method and cfg.output == "f_reac"
    x, i = inputs()
    np.testing.assert_array_equal(cfg.build().run(x, i)["x_hat"], d.build().run(x, i)["x_hat"])
    mapping = {f: getattr(d, f) for f in ("phi", "gamma0", "gamma1", "c", "d", "k", "form", "sample_time", "dob",
                                          "rfob")}
    assert_identical(RuntimeConfig.from_design(mapping).phi, cfg.phi)
    # The robustness analysis accepts it (no chain inside: pass the nominal).
    iv = {"k0": (270.0, 330.0), "m_a": (0.055, 0.063)}
    a = robustness(d, iv, samples=10)
    b = robustness(cfg, iv, samples=10, nominal=CHAIN)
    np.testing.assert_array_equal(a.error_gain, b.error_gain)
    with pytest.raises(ValueError, match="form must be 'predictor' or 'current'"):
        dataclasses.replace(cfg, form="filter")
    with pytest.raises(ValueError, match="dob and rfob must both be given"):
        dataclasses.replace(cfg, rfob=None)
    n = cfg.nstates
    with pytest.raises(ValueError, match=rf"gamma0 must have shape \({n}, 3\)"):
        dataclasses.replace(cfg, gamma0=np.zeros((n, 2)))
    with pytest.raises(ValueError, match=r"metadata\['x'\] must map a str"):
        dataclasses.replace(cfg, metadata={"x": [1, 2]})


def test_design_methods_delegate_to_export(tmp_path: Path) -> None:
    """``design.to_rust`` / ``design.to_json`` are the method spelling of the export functions."""
    from arso.export import from_json, to_json, to_rust
    from arso.paper import paper_chain
    from arso.kalman_design import kalman_encoder

    design = kalman_encoder(paper_chain(), 1e-3)
    assert design.to_json() == to_json(design)
    assert np.array_equal(from_json(design.to_json()).k, design.k)
    written = design.to_rust(tmp_path / "a.rs", scalar="f64")
    to_rust(design, tmp_path / "b.rs", scalar="f64")
    assert written.read_text() == (tmp_path / "b.rs").read_text()


@st.composite
def random_designs(draw: st.DrawFn) -> Any:
    """A design of every kind to_json takes, on a random chain, with random filters."""
    chain = draw(physical_chains())
    dt = draw(SAMPLE_TIMES)
    form = draw(st.sampled_from(["predictor", "current"]))
    dob = DOBParams(chain.actuator_mass, chain.force_constant, draw(finite(200.0, 2000.0)), draw(st.sampled_from([2, 3])))
    rfob = RFOBParams(draw(finite(200.0, 2000.0)), draw(finite(-0.01, 0.01)), draw(finite(-0.5, 0.5)),
                      draw(finite(0.0, 0.2)), draw(finite(0.0, 0.1)), draw(finite(0.0, 1e-3)))
    _, poles = draw(stable_pole_sets(2 * chain.nmasses, top=300.0))
    kind = draw(st.sampled_from(["arso", "lag", "kalman-reaction", "kalman-encoder", "paper-form",
                                 "paper-form-discretized", "runtime-config"]))
    if kind == "arso":
        return design_arso(chain, poles, dt, form, dob=dob, rfob=rfob)
    if kind == "lag":
        return design_lag_compensated(chain, poles, dt, form, dob=dob, rfob=rfob)
    if kind == "kalman-reaction":
        return kalman_reaction(chain, dt, form, lag=draw(st.booleans()), dob=dob, rfob=rfob)
    if kind == "kalman-encoder":
        return kalman_encoder(chain, dt, form, disturbance=draw(st.booleans()))
    if kind.startswith("paper-form"):
        try:
            paper = design_paper_form(chain, poles)
        except ValueError:  # a pole on the observed link's zero: no paper-form gain
            reject()
        return paper if kind == "paper-form" else paper.discretize(dt, form=form, dob=dob, rfob=rfob)
    cfg = RuntimeConfig.from_design(design_arso(chain, poles, dt, form, dob=dob, rfob=rfob))
    x0 = np.asarray(draw(st.lists(finite(-1e-3, 1e-3), min_size=cfg.phi.shape[0], max_size=cfg.phi.shape[0])))
    # Metadata text without control, format or line-break characters, which RuntimeConfig
    # refuses (they could end a comment in the exported Rust).
    note = draw(st.text(st.characters(blacklist_categories=("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp")), max_size=8))
    return dataclasses.replace(cfg, x0=x0, metadata={"seed": draw(st.integers(0, 2**53)), "note": note})


@FAST
@given(random_designs(), st.integers(0, 1000))
def test_json_round_trip_of_random_designs_is_exact(design: Any, seed: int) -> None:
    # Any design reads back bit-identical, writes the same text again, and builds an
    # estimator that runs bit-identically.
    text = to_json(design)
    back = from_json(text)
    assert_identical(design, back)
    assert to_json(back) == text
    if not hasattr(design, "build"):  # the continuous paper form has no runtime
        return
    rng = np.random.default_rng(seed)
    x, i = 1e-4 * np.cumsum(rng.standard_normal(40)), 0.3 * rng.standard_normal(40)
    want, got = design.build(), back.build()
    if design.dob is None:  # encoder baseline: the bare observer
        u = np.column_stack([x, np.zeros_like(x), i])
        np.testing.assert_array_equal(got.run(u, x[:, None]), want.run(u, x[:, None]))
        return
    a, b = want.run(x, i), got.run(x, i)
    for key in a:
        np.testing.assert_array_equal(b[key], a[key], err_msg=key)
