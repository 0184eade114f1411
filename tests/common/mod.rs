//! Reading the golden vectors (`tests/data/golden.json`) and building runtime blocks from a
//! case's parameters: shared by the golden, fault and long-run tests.
#![allow(dead_code)] // each test crate uses a different part

use arso::*;
use nalgebra::{RealField, SMatrix};
use serde_json::Value;

pub fn golden() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden.json"))
        .expect("tests/data/golden.json is checked in");
    serde_json::from_str(&text).expect("golden.json parses")
}

pub fn cases(kind: &str) -> Vec<Value> {
    let all = golden()["cases"].as_array().unwrap().clone();
    let selected: Vec<Value> = all.into_iter().filter(|c| c["kind"] == kind).collect();
    assert!(!selected.is_empty(), "no golden case of kind {kind}");
    selected
}

pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("expected a number, got {v}"))
}

pub fn list(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(num).collect()
}

pub fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(list).collect()
}

pub fn mat<T: RealField + Copy, const R: usize, const C: usize>(v: &Value, cast: fn(f64) -> T) -> SMatrix<T, R, C> {
    let r = rows(v);
    assert_eq!((r.len(), r[0].len()), (R, C), "matrix shape");
    SMatrix::from_fn(|i, j| cast(r[i][j]))
}

pub fn order(p: &Value) -> DobOrder {
    match p["order"].as_i64().unwrap() {
        2 => DobOrder::Second,
        3 => DobOrder::Third,
        o => panic!("order {o}"),
    }
}

pub fn dob_params<T: RealField + Copy>(p: &Value, cast: fn(f64) -> T) -> DobParams<T> {
    DobParams::new(
        cast(num(&p["mass"])),
        cast(num(&p["force_constant"])),
        cast(num(&p["bandwidth"])),
        cast(num(&p["sample_time"])),
        order(p),
    )
}

pub fn rfob_params<T: RealField + Copy>(p: &Value, cast: fn(f64) -> T) -> RfobParams<T> {
    RfobParams {
        bandwidth: cast(num(&p["bandwidth"])),
        sample_time: cast(num(&p["sample_time"])),
        mass_error: cast(num(&p["delta_mass"])),
        force_constant_error: cast(num(&p["delta_force_constant"])),
        viscous: cast(num(&p["viscous"])),
        coulomb: cast(num(&p["coulomb"])),
        coulomb_velocity: cast(num(&p["smoothing_velocity"])),
    }
}

pub fn form(p: &Value) -> Form {
    match p["form"].as_str().unwrap() {
        "predictor" => Form::Predictor,
        "current" => Form::Current,
        f => panic!("form {f}"),
    }
}

pub fn observer<T: RealField + Copy, const NX: usize, const NU: usize>(
    p: &Value,
    cast: fn(f64) -> T,
) -> (LinearObserver<T, NX, NU, 1>, ObserverState<T, NX>) {
    let x0 = list(&p["x0"]);
    let matrices = ObserverMatrices {
        phi: mat(&p["phi"], cast),
        gamma0: mat(&p["gamma0"], cast),
        gamma1: mat(&p["gamma1"], cast),
        c: mat(&p["c"], cast),
        d: mat(&p["d"], cast),
        k: mat(&p["k"], cast),
    };
    let obs = LinearObserver::new(&matrices, form(p)).unwrap();
    (obs, ObserverState::new(nalgebra::SVector::from_fn(|r, _| cast(x0[r]))))
}

/// The golden case of this name.
pub fn case(name: &str) -> Value {
    golden()["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no golden case {name}"))
        .clone()
}
