//! Arbitrary byte strings become sample sequences (any f32 bit pattern: NaN, inf, subnormal,
//! huge) fed to a stable 4-state estimator: step must never panic, and the estimate must
//! stay finite and unchanged by a rejected sample.
#![no_main]

use arso::nalgebra::{SMatrix, SVector};
use arso::*;
use libfuzzer_sys::fuzz_target;

fn estimator() -> ActionReactionEstimator<f32, 4> {
    let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    let rfob = Rfob::new(&RfobParams { mass_error: 0.004, coulomb: 0.02, ..RfobParams::new(628.0, 1e-3) }).unwrap();
    let phi = SMatrix::<f32, 4, 4>::from_row_slice(&[
        0.98, 0.001, 0.0, 0.0, -0.3, 0.97, 0.01, 0.0, 0.0, 0.0, 0.95, 0.001, 0.0, 0.1, -0.2, 0.96,
    ]);
    let g = SMatrix::<f32, 4, 3>::from_row_slice(&[0.01, 0.0, 0.0, 0.3, 0.001, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let c = SMatrix::<f32, 1, 4>::from_row_slice(&[-300.0, -0.1, 0.0, 0.0]);
    let d = SMatrix::<f32, 1, 3>::from_row_slice(&[300.0, 0.1, 0.0]);
    let k = SVector::<f32, 4>::from_row_slice(&[-1e-4, -1e-3, 0.0, 0.0]);
    let matrices = ObserverMatrices { phi, gamma0: g, gamma1: g * 0.5, c, d, k };
    let observer = ArsoObserver::new(&matrices, Form::Current).unwrap();
    ActionReactionEstimator::new(EstimatorGains::new(dob, rfob, observer).unwrap())
}

fuzz_target!(|data: &[u8]| {
    let mut est = estimator();
    for chunk in data.chunks_exact(8) {
        let x = f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        let i = f32::from_le_bytes([chunk[4], chunk[5], chunk[6], chunk[7]]);
        let before = est.state().estimate();
        let after = est.step(x, i);
        assert!(after.iter().all(|v| v.is_finite()));
        if !est.state().status().is_accepted() {
            assert_eq!(after, before);
        }
    }
});
