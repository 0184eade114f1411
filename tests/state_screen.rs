//! The observer's finiteness screen of `ξ` rejects a step where any one entry overflows and
//! accepts one where every entry is finite, however large, at every position and at sizes
//! whose columns fill whole SIMD registers and sizes that do not (6 states in `f32` tests
//! the last two entries folded into the register before them).

use arso::{Form, LinearObserver, ObserverMatrices, ObserverState, Status};
use nalgebra::{RealField, SMatrix, SVector};

/// One step from the initial estimate `x₀ = scale · e_i` with `Φ = I + (big − 1) e_i e_iᵀ`,
/// `C`, `K`, `Γ₀`, `Γ₁`, `D` zero: `ξ = Φ x₀` has `big · scale` at entry `i` and zeros elsewhere.
fn status_of_step<T: RealField + Copy, const NX: usize>(i: usize, big: T, scale: T) -> Status {
    let mut phi = SMatrix::<T, NX, NX>::identity();
    phi[(i, i)] = big;
    let m = ObserverMatrices::<T, NX, 2, 1> {
        phi,
        ..ObserverMatrices::zeros()
    };
    let obs = LinearObserver::new(&m, Form::Predictor).unwrap();
    let mut initial = SVector::<T, NX>::zeros();
    initial[i] = scale;
    let mut state = ObserverState::new(initial);
    obs.step(&mut state, &SVector::zeros(), &SVector::zeros());
    state.status()
}

fn screen<T: RealField + Copy, const NX: usize>(big: f64) {
    let big: T = nalgebra::convert(big);
    for i in 0..NX {
        // big · big overflows to +∞, −big · big to −∞; big · 1 stays finite.
        assert_eq!(
            status_of_step::<T, NX>(i, big, big),
            Status::RejectedState,
            "+inf at {i} of {NX}"
        );
        assert_eq!(
            status_of_step::<T, NX>(i, big, -big),
            Status::RejectedState,
            "-inf at {i} of {NX}"
        );
        assert_eq!(
            status_of_step::<T, NX>(i, big, T::one()),
            Status::Accepted,
            "finite at {i} of {NX}"
        );
    }
}

#[test]
fn f32_sizes() {
    screen::<f32, 1>(1e30);
    screen::<f32, 2>(1e30);
    screen::<f32, 3>(1e30);
    screen::<f32, 5>(1e30);
    screen::<f32, 6>(1e30);
    screen::<f32, 7>(1e30);
    screen::<f32, 8>(1e30);
    screen::<f32, 9>(1e30);
    screen::<f32, 10>(1e30);
}

#[test]
fn f64_sizes() {
    screen::<f64, 1>(1e200);
    screen::<f64, 3>(1e200);
    screen::<f64, 5>(1e200);
    screen::<f64, 6>(1e200);
    screen::<f64, 8>(1e200);
}
