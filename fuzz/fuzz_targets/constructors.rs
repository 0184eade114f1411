//! Arbitrary parameters for every constructor: each must return Ok with finite gains or an
//! Err naming the problem, never panic.
#![no_main]

use arso::*;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let v: Vec<f64> = data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    if v.len() < 8 {
        return;
    }
    for order in [DobOrder::Second, DobOrder::Third] {
        if let Ok(dob) = Dob::new(&DobParams::new(v[0], v[1], v[2], v[3], order)) {
            assert!(dob.gain().iter().all(|g| g.is_finite()));
        }
    }
    let _ = Rfob::new(&RfobParams {
        bandwidth: v[2],
        sample_time: v[3],
        mass_error: v[4],
        force_constant_error: v[5],
        viscous: v[6],
        coulomb: v[7],
        coulomb_velocity: v[0],
    });
    let _ = Bounds::new((v[4], v[5]), (v[6], v[7]));
});
