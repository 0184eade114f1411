//! Realistic matrices for the benchmarks, the allocation test and the instruction-count example.
//!
//! Included with `#[path = "../benches/common/mod.rs"] mod common;` (or `mod common;` from
//! `benches/`), so it is plain std code, never part of the library.
//!
//! What the matrices are (not random: a physical model, discretised exactly):
//!
//! * **The plant.** A chain of `N` lumped masses of 0.019 kg joined by springs of 300 N/m and
//!   dampers of 0.05 N·s/m, driven through the same spring/damper by an actuator of 0.059 kg
//!   with force constant 6.43 N/A and viscous friction 0.05 N·s/m. The far end is tied to
//!   ground by another 300 N/m spring and 0.05 N·s/m damper, so the full system has no
//!   rigid-body mode (a free chain has an eigenvalue at 1 that the reaction force cannot see;
//!   a bounded estimate keeps every benchmark on the accepted path of `step`).
//! * **Plant side** (`2N` states `[x_1, v_1, …]`): inputs `u = [x_a, v_a, i_a]`, output
//!   `y = f_reac = C x + D u` with `C = [−k_0, −c_0, 0, …]`, `D = [k_0, c_0, 0]`. `x_a, v_a`
//!   are discretised with a first-order (triangle) hold (`Γ₀`, `Γ₁` both non-zero), `i_a`
//!   does not act (column 2 zero).
//! * **Full system** (`2N + 2` states `[x_a, v_a, x_1, v_1, …]`): input `i_a` through a
//!   zero-order hold (column 2 of `Γ₀`; `Γ₁ = 0`), output `f_reac = C x`, `D = 0`.
//! * **Discretisation.** `Ts = 1 ms`; `Φ = exp(A Ts)` and the hold integrals from one matrix
//!   exponential of the augmented matrix `[[A Ts, B Ts, 0], [0, 0, I], [0, 0, 0]]`, computed
//!   by scaling and squaring of an 18-term Taylor series (accurate to rounding here, since
//!   the scaled norm is ≤ 1/2). `Φ` is dense (all entries non-zero) with spectral radius
//!   just below 1 (lightly damped modes near 20–80 Hz).
//! * **Observer gain.** The steady-state Kalman filter gain in current (filter) form, from
//!   iterating the discrete Riccati equation with process noise on the velocities and
//!   0.01 N of noise on `f̂_reac`; the error matrix `Φ (I − K C)` is checked to have
//!   spectral radius < 1.
//! * **Input sequences.** The full system simulated (same exact discretisation) under a
//!   current of three sines (3, 17 and 61 Hz, 60 mA peak, a few mm of motion), with `x_a`
//!   quantised to a 1 µm encoder; for the bare observer, the plant side driven by an `x_a`
//!   of two sines with its exact velocity, and the resulting `f_reac`. Both are cyclic
//!   tables of `SEQUENCE_LEN` samples, so the per-step overhead of the driver is one
//!   indexed load.
#![allow(dead_code)]

use arso::nalgebra::{self, DMatrix, RealField, SMatrix, SVector};
use arso::{
    ActionReactionEstimator, ArsoObserver, Dob, DobOrder, DobParams, EstimatorGains, Form, ObserverMatrices, Rfob,
    RfobParams,
};

/// Sample time (s).
pub const TS: f64 = 1e-3;
/// Length of the cyclic input tables (a power of two: index with `k & (SEQUENCE_LEN - 1)`).
pub const SEQUENCE_LEN: usize = 4096;

const ACTUATOR_MASS: f64 = 0.059;
const FORCE_CONSTANT: f64 = 6.43;
const ACTUATOR_FRICTION: f64 = 0.05;
const MASS: f64 = 0.019;
const SPRING: f64 = 300.0;
const DAMPER: f64 = 0.05;
const DOB_BANDWIDTH: f64 = 628.0;
const RFOB_BANDWIDTH: f64 = 628.0;

/// A discrete design: `Φ` (n×n), `Γ₀`, `Γ₁` (n×3), `C` (1×n), `D` (1×3), `K` (n×1, filter gain).
#[derive(Debug, Clone)]
pub struct Design {
    pub phi: DMatrix<f64>,
    pub gamma0: DMatrix<f64>,
    pub gamma1: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub k: DMatrix<f64>,
}

impl Design {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.phi.nrows()
    }

    /// Spectral radius of the current-form error matrix `Φ (I − K C)`.
    pub fn error_spectral_radius(&self) -> f64 {
        let n = self.n();
        let e = &self.phi * (DMatrix::identity(n, n) - &self.k * &self.c);
        spectral_radius(&e)
    }
}

/// Largest eigenvalue modulus.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.clone()
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// `exp(m)` by scaling and squaring of a Taylor series.
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = m
        .row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    while norm / f64::from(1u32 << squarings) > 0.5 {
        squarings += 1;
    }
    let scaled = m / f64::from(1u32 << squarings);
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for j in 1..=18 {
        term = &term * &scaled / j as f64;
        sum += &term;
    }
    for _ in 0..squarings {
        sum = &sum * &sum;
    }
    sum
}

/// Continuous full-system model of the chain with `masses` plant masses:
/// `A` (2(N+1) square, interleaved `[x_a, v_a, x_1, v_1, …]`) and the current input column.
fn full_continuous(masses: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let nodes = masses + 1;
    let mass = |j: usize| if j == 0 { ACTUATOR_MASS } else { MASS };
    // Stiffness and damping over the nodes: spring j joins node j and j+1; the last node is grounded.
    let mut stiffness = DMatrix::<f64>::zeros(nodes, nodes);
    let mut damping = DMatrix::<f64>::zeros(nodes, nodes);
    for j in 0..nodes - 1 {
        for (matrix, value) in [(&mut stiffness, SPRING), (&mut damping, DAMPER)] {
            matrix[(j, j)] += value;
            matrix[(j + 1, j + 1)] += value;
            matrix[(j, j + 1)] -= value;
            matrix[(j + 1, j)] -= value;
        }
    }
    stiffness[(nodes - 1, nodes - 1)] += SPRING;
    damping[(nodes - 1, nodes - 1)] += DAMPER;
    damping[(0, 0)] += ACTUATOR_FRICTION;
    let n = 2 * nodes;
    let mut a = DMatrix::<f64>::zeros(n, n);
    for j in 0..nodes {
        a[(2 * j, 2 * j + 1)] = 1.0;
        for l in 0..nodes {
            a[(2 * j + 1, 2 * l)] = -stiffness[(j, l)] / mass(j);
            a[(2 * j + 1, 2 * l + 1)] = -damping[(j, l)] / mass(j);
        }
    }
    let mut b = DMatrix::<f64>::zeros(n, 1);
    b[(1, 0)] = FORCE_CONSTANT / ACTUATOR_MASS;
    (a, b)
}

/// Exact discretisation with a first-order hold: `(Φ, Γ₀, Γ₁)` for `x[k+1] = Φ x + Γ₀ u[k] + Γ₁ u[k+1]`.
fn foh(a: &DMatrix<f64>, b: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = b.shape();
    let mut aug = DMatrix::<f64>::zeros(n + 2 * m, n + 2 * m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * TS));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * TS));
    aug.view_mut((n, n + m), (m, m)).fill_with_identity();
    let e = expm(&aug);
    let phi = e.view((0, 0), (n, n)).into_owned();
    let psi0 = e.view((0, n), (n, m)).into_owned();
    let psi1 = e.view((0, n + m), (n, m)).into_owned();
    (phi, &psi0 - &psi1, psi1)
}

/// Exact discretisation with a zero-order hold: `(Φ, Γ)`.
fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let (phi, gamma0, gamma1) = foh(a, b);
    (phi, gamma0 + gamma1)
}

/// Steady-state Kalman filter gain (current form) by iterating the discrete Riccati equation.
fn kalman_filter_gain(phi: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let n = phi.nrows();
    let mut q = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        // Interleaved [x, v] pairs: small noise on positions, more on velocities.
        q[(j, j)] = if j % 2 == 0 { 1e-14 } else { 1e-8 };
    }
    let r = 1e-4; // (0.01 N)² on f̂_reac
    let mut p = q.clone();
    for _ in 0..200_000 {
        let s = (c * &p * c.transpose())[(0, 0)] + r;
        let posterior = &p - &p * c.transpose() * c * &p / s;
        let next = phi * posterior * phi.transpose() + &q;
        let change = (&next - &p).abs().max() / next.abs().max();
        p = next;
        if change < 1e-13 {
            break;
        }
    }
    let s = (c * &p * c.transpose())[(0, 0)] + r;
    &p * c.transpose() / s
}

/// Plant-side design (`2 masses` states), observer input `u = [x_a, v_a, i_a]`.
pub fn plant_side(masses: usize) -> Design {
    let (a_full, _) = full_continuous(masses);
    let n = 2 * masses;
    // The plant rows/columns of the full model; the actuator's columns become inputs.
    let a = a_full.view((2, 2), (n, n)).into_owned();
    let b2 = a_full.view((2, 0), (n, 2)).into_owned();
    let (phi, g0, g1) = foh(&a, &b2);
    let mut gamma0 = DMatrix::<f64>::zeros(n, 3);
    let mut gamma1 = DMatrix::<f64>::zeros(n, 3);
    gamma0.view_mut((0, 0), (n, 2)).copy_from(&g0);
    gamma1.view_mut((0, 0), (n, 2)).copy_from(&g1);
    let mut c = DMatrix::<f64>::zeros(1, n);
    c[(0, 0)] = -SPRING;
    c[(0, 1)] = -DAMPER;
    let d = DMatrix::from_row_slice(1, 3, &[SPRING, DAMPER, 0.0]);
    let k = kalman_filter_gain(&phi, &c);
    let design = Design {
        phi,
        gamma0,
        gamma1,
        c,
        d,
        k,
    };
    assert!(design.error_spectral_radius() < 1.0, "plant-side design must be stable");
    design
}

/// Full-system design (`2 masses + 2` states), current through a zero-order hold.
pub fn full_system(masses: usize) -> Design {
    let (a, b) = full_continuous(masses);
    let n = a.nrows();
    let (phi, g) = zoh(&a, &b);
    let mut gamma0 = DMatrix::<f64>::zeros(n, 3);
    gamma0.view_mut((0, 2), (n, 1)).copy_from(&g);
    let gamma1 = DMatrix::<f64>::zeros(n, 3);
    let mut c = DMatrix::<f64>::zeros(1, n);
    c[(0, 0)] = SPRING;
    c[(0, 1)] = DAMPER;
    c[(0, 2)] = -SPRING;
    c[(0, 3)] = -DAMPER;
    let d = DMatrix::<f64>::zeros(1, 3);
    let k = kalman_filter_gain(&phi, &c);
    let design = Design {
        phi,
        gamma0,
        gamma1,
        c,
        d,
        k,
    };
    assert!(
        design.error_spectral_radius() < 1.0,
        "full-system design must be stable"
    );
    design
}

fn fixed<T: RealField + Copy, const R: usize, const C: usize>(m: &DMatrix<f64>) -> SMatrix<T, R, C> {
    assert_eq!(m.shape(), (R, C), "matrix size does not match the const generic size");
    SMatrix::from_fn(|i, j| nalgebra::convert(m[(i, j)]))
}

/// The design as a fixed-size observer (current form).
pub fn observer<T: RealField + Copy, const NX: usize>(design: &Design) -> ArsoObserver<T, NX> {
    let matrices = ObserverMatrices {
        phi: fixed(&design.phi),
        gamma0: fixed(&design.gamma0),
        gamma1: fixed(&design.gamma1),
        c: fixed(&design.c),
        d: fixed(&design.d),
        k: fixed(&design.k),
    };
    ArsoObserver::new(&matrices, Form::Current).expect("finite design")
}

/// DOB (second order, 628 rad/s) and RFOB (628 rad/s, the actuator's viscous friction) of the set-up.
pub fn blocks<T: RealField + Copy>() -> (Dob<T>, Rfob<T>) {
    let c = |v: f64| -> T { nalgebra::convert(v) };
    let dob = Dob::new(&DobParams::new(
        c(ACTUATOR_MASS),
        c(FORCE_CONSTANT),
        c(DOB_BANDWIDTH),
        c(TS),
        DobOrder::Second,
    ))
    .expect("valid DOB");
    let rfob = Rfob::new(&RfobParams {
        viscous: c(ACTUATOR_FRICTION),
        ..RfobParams::new(c(RFOB_BANDWIDTH), c(TS))
    })
    .expect("valid RFOB");
    (dob, rfob)
}

/// Estimator gains for a design.
pub fn gains<T: RealField + Copy, const NX: usize>(design: &Design) -> EstimatorGains<T, NX> {
    let (dob, rfob) = blocks();
    EstimatorGains::new(dob, rfob, observer(design)).expect("same sample time")
}

/// A ready estimator for a design.
pub fn estimator<T: RealField + Copy, const NX: usize>(design: &Design) -> ActionReactionEstimator<T, NX> {
    ActionReactionEstimator::new(gains(design))
}

/// Encoder and current samples `(x_a[k], i_a[k])` of the 3-mass full system under a three-sine current.
pub fn drive_sequence<T: RealField + Copy>() -> Vec<(T, T)> {
    let (a, b) = full_continuous(3);
    let (phi, gamma) = zoh(&a, &b);
    let mut x = DMatrix::<f64>::zeros(a.nrows(), 1);
    (0..SEQUENCE_LEN)
        .map(|k| {
            let t = k as f64 * TS;
            let tau = core::f64::consts::TAU;
            let i_a = 0.04 * (tau * 3.0 * t).sin() + 0.015 * (tau * 17.0 * t).sin() + 0.005 * (tau * 61.0 * t).sin();
            let x_a = (x[(0, 0)] / 1e-6).round() * 1e-6; // 1 µm encoder
            x = &phi * &x + &gamma * i_a;
            (nalgebra::convert(x_a), nalgebra::convert(i_a))
        })
        .collect()
}

/// Observer samples `(u[k], y[k])` of the plant-side design driven by an `x_a` of two sines.
pub fn observer_sequence<T: RealField + Copy>(design: &Design) -> Vec<(SVector<T, 3>, SVector<T, 1>)> {
    let tau = core::f64::consts::TAU;
    let input = |k: usize| {
        let t = k as f64 * TS;
        let (w1, w2) = (tau * 5.0, tau * 23.0);
        let x_a = 2e-3 * (w1 * t).sin() + 5e-4 * (w2 * t).sin();
        let v_a = 2e-3 * w1 * (w1 * t).cos() + 5e-4 * w2 * (w2 * t).cos();
        DMatrix::from_column_slice(3, 1, &[x_a, v_a, 0.0])
    };
    let mut x = DMatrix::<f64>::zeros(design.n(), 1);
    (0..SEQUENCE_LEN)
        .map(|k| {
            let (u, u_next) = (input(k), input(k + 1));
            let y = &design.c * &x + &design.d * &u;
            x = &design.phi * &x + &design.gamma0 * &u + &design.gamma1 * &u_next;
            (fixed::<T, 3, 1>(&u), fixed::<T, 1, 1>(&y))
        })
        .collect()
}
