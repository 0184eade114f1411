//! Behavioural and property tests of the runtime blocks against physics simulated here.

use arso::*;
use nalgebra::{Matrix2, Matrix2x3, RowVector2, SMatrix, SVector, Vector1, Vector2, Vector3};
use proptest::prelude::*;

const TS: f64 = 1e-3;
const M_N: f64 = 0.059;
const KF_N: f64 = 6.43;

/// Exact sampled motion of `m ẍ = kf i − f` with `i` and `f` held over each sample.
struct Actuator {
    mass: f64,
    force_constant: f64,
    x: f64,
    v: f64,
}

impl Actuator {
    fn advance(&mut self, current: f64, force: f64) {
        let a = (self.force_constant * current - force) / self.mass;
        self.x += self.v * TS + 0.5 * a * TS * TS;
        self.v += a * TS;
    }
}

fn current_profile(k: usize, amplitude: f64, offset: f64) -> f64 {
    let t = k as f64 * TS;
    offset + amplitude * ((31.0 * t).sin() + 0.5 * (7.0 * t).cos())
}

fn dob_tracks_constant_disturbance(order: DobOrder, disturbance: f64, amplitude: f64, offset: f64) {
    let dob = Dob::new(&DobParams::new(M_N, KF_N, 628.0, TS, order)).unwrap();
    let mut state = DobState::default();
    let mut plant = Actuator {
        mass: M_N,
        force_constant: KF_N,
        x: 0.003,
        v: 0.0,
    };
    let mut i_prev = 0.0;
    for k in 0..600 {
        let out = dob.step(&mut state, plant.x, i_prev);
        if k > 300 {
            // After settling the estimates are exact: the model matches the plant.
            let scale = disturbance.abs().max(1.0);
            assert!(
                (out.disturbance - disturbance).abs() < 1e-6 * scale,
                "{order:?} k={k}: d̂={} d={disturbance}",
                out.disturbance
            );
            assert!(
                (out.velocity - plant.v).abs() < 1e-7 * (plant.v.abs() + 1.0),
                "{order:?} k={k}: v̂={} v={}",
                out.velocity,
                plant.v
            );
        }
        let i = current_profile(k, amplitude, offset);
        plant.advance(i, disturbance);
        i_prev = i;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn dob_second_order_unbiased_on_moving_actuator(d in -5.0..5.0f64, amp in 0.0..2.0f64, off in -1.0..1.0f64) {
        dob_tracks_constant_disturbance(DobOrder::Second, d, amp, off);
    }

    #[test]
    fn dob_third_order_unbiased_on_moving_actuator(d in -5.0..5.0f64, amp in 0.0..2.0f64, off in -1.0..1.0f64) {
        dob_tracks_constant_disturbance(DobOrder::Third, d, amp, off);
    }

    /// With exact Δm and Δk_f, an accelerating actuator pushing a constant load reads that load.
    #[test]
    fn rfob_equals_reaction_force_in_steady_state(
        load in -3.0..3.0f64, current in -2.0..2.0f64, dm in -0.01..0.01f64, dkf in -0.5..0.5f64,
        order in prop_oneof![Just(DobOrder::Second), Just(DobOrder::Third)],
    ) {
        let dob = Dob::new(&DobParams::new(M_N, KF_N, 628.0, TS, order)).unwrap();
        let rfob = Rfob::new(&RfobParams { mass_error: dm, force_constant_error: dkf, ..RfobParams::new(628.0, TS) }).unwrap();
        let (mut ds, mut rs) = (DobState::default(), RfobState::default());
        let mut plant = Actuator { mass: M_N + dm, force_constant: KF_N + dkf, x: 0.0, v: 0.0 };
        let mut i_prev = 0.0;
        for k in 0..500 {
            let out = dob.step(&mut ds, plant.x, i_prev);
            let f = rfob.step(&mut rs, out.disturbance, out.velocity, i_prev);
            if k > 400 {
                prop_assert!((f - load).abs() < 1e-6, "k={k}: f̂={f} f={load}");
            }
            plant.advance(current, load);
            i_prev = current;
        }
    }

    /// A design that places the error poles inside the unit circle makes any initial error decay
    /// at the placed rate: the position/velocity observer of a double integrator.
    #[test]
    fn observer_error_decays_for_stable_design(
        pole in 0.05..0.95f64, x0 in -1.0..1.0f64, v0 in -1.0..1.0f64,
        form in prop_oneof![Just(Form::Predictor), Just(Form::Current)],
    ) {
        let q = 1.0 - pole;
        let phi = Matrix2::new(1.0, TS, 0.0, 1.0);
        let predictor_gain = Vector2::new(2.0 * q, q * q / TS);
        let k = match form {
            Form::Predictor => predictor_gain,
            Form::Current => phi.try_inverse().unwrap() * predictor_gain,
        };
        let gamma = Matrix2x3::new(0.0, 0.0, 0.5 * TS * TS, 0.0, 0.0, TS);
        let matrices = ObserverMatrices { phi, gamma0: gamma, c: RowVector2::new(1.0, 0.0), k, ..ObserverMatrices::zeros() };
        let obs = ArsoObserver::<f64, 2>::new(&matrices, form).unwrap();
        let mut state = ObserverState::new(Vector2::new(x0, v0));
        let (mut x, mut v) = (0.0, 0.0);
        let mut errors = Vec::new();
        for k in 0..200 {
            let accel = (k as f64 * 0.05).sin();
            let u = Vector3::new(0.0, 0.0, accel);
            let est = obs.step(&mut state, &u, &Vector1::new(x));
            errors.push(((est[0] - x).powi(2) + (TS * (est[1] - v)).powi(2)).sqrt());
            x += v * TS + 0.5 * accel * TS * TS;
            v += accel * TS;
        }
        // Double pole: error ~ k pole^k; after 150 steps it is below (150 pole^150 + tiny) of the start.
        let bound = 200.0 * pole.powi(150) * (errors[0] + 1e-300) + 1e-12;
        prop_assert!(errors[199] <= bound, "error {} > bound {bound} (pole {pole})", errors[199]);
    }

    /// Current form with filter gain K returns x̂⁻ + K r, where x̂⁻ is what the predictor form
    /// with gain ΦK returns: the two forms are the same recursion, as docs/runtime.md states.
    #[test]
    fn current_form_is_predictor_form_with_phi_k(seed in any::<u64>()) {
        let mut rng = seed;
        let mut next = || { rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((rng >> 11) as f64 / (1u64 << 53) as f64) - 0.5 };
        let phi = SMatrix::<f64, 4, 4>::from_fn(|_, _| 0.4 * next());
        let g0 = SMatrix::<f64, 4, 3>::from_fn(|_, _| next());
        let g1 = SMatrix::<f64, 4, 3>::from_fn(|_, _| next());
        let c = SMatrix::<f64, 1, 4>::from_fn(|_, _| next());
        let d = SMatrix::<f64, 1, 3>::from_fn(|_, _| next());
        let k = SVector::<f64, 4>::from_fn(|_, _| 0.3 * next());
        let matrices = ObserverMatrices { phi, gamma0: g0, gamma1: g1, c, d, k };
        let current = ArsoObserver::new(&matrices, Form::Current).unwrap();
        let predictor = ArsoObserver::new(&ObserverMatrices { k: phi * k, ..matrices }, Form::Predictor).unwrap();
        let (mut sc, mut sp) = (ObserverState::default(), ObserverState::default());
        for _ in 0..50 {
            let u = Vector3::new(next(), next(), next());
            let y = Vector1::new(next());
            let prior = predictor.step(&mut sp, &u, &y);
            let posterior = current.step(&mut sc, &u, &y);
            let expected = prior + k * (y - c * prior - d * u);
            prop_assert!((posterior - expected).norm() < 1e-12 * (1.0 + expected.norm()));
        }
    }
}

/// The predictor form's recursion, written out: x̂[k+1] = Φx̂[k] + Γ₀u[k] + Γ₁u[k+1] + K r[k].
#[test]
fn predictor_form_matches_its_definition_with_first_order_hold() {
    let phi = Matrix2::new(0.9, 0.1, -0.2, 0.8);
    let g0 = Matrix2x3::new(0.1, 0.2, 0.0, 0.3, -0.1, 0.05);
    let g1 = Matrix2x3::new(0.05, -0.02, 0.0, 0.1, 0.2, 0.0);
    let c = RowVector2::new(1.0, -0.5);
    let d = SMatrix::<f64, 1, 3>::new(0.2, 0.0, 0.1);
    let k = Vector2::new(0.3, -0.1);
    let obs = ArsoObserver::new(
        &ObserverMatrices {
            phi,
            gamma0: g0,
            gamma1: g1,
            c,
            d,
            k,
        },
        Form::Predictor,
    )
    .unwrap();
    let x0 = Vector2::new(0.5, -0.25);
    let mut state = ObserverState::new(x0);
    let inputs: Vec<Vector3<f64>> = (0..20)
        .map(|k| Vector3::new((k as f64).sin(), (k as f64 * 0.3).cos(), 0.1 * k as f64))
        .collect();
    let outputs: Vec<f64> = (0..20).map(|k| (k as f64 * 0.7).sin()).collect();
    let mut expected = x0;
    for k in 0..20 {
        let got = obs.step(&mut state, &inputs[k], &Vector1::new(outputs[k]));
        assert!((got - expected).norm() < 1e-14, "k={k}");
        if k + 1 < 20 {
            let r = outputs[k] - (c * expected)[0] - (d * inputs[k])[0];
            expected = phi * expected + g0 * inputs[k] + g1 * inputs[k + 1] + k_times(k, r);
        }
    }
    fn k_times(_k: usize, r: f64) -> Vector2<f64> {
        Vector2::new(0.3, -0.1) * r
    }
}

#[test]
fn constructors_name_the_bad_parameter() {
    let ok = DobParams::new(M_N, KF_N, 628.0, TS, DobOrder::Second);
    assert_eq!(
        Dob::new(&DobParams { sample_time: 0.0, ..ok }).unwrap_err(),
        Error::NotPositive("sample_time")
    );
    assert_eq!(
        Dob::new(&DobParams { bandwidth: -1.0, ..ok }).unwrap_err(),
        Error::NotPositive("bandwidth")
    );
    assert_eq!(
        Dob::new(&DobParams {
            force_constant: f64::NAN,
            ..ok
        })
        .unwrap_err(),
        Error::NonFinite("force_constant")
    );
    assert_eq!(
        Dob::new(&DobParams {
            force_constant: -6.43,
            ..ok
        })
        .unwrap_err(),
        Error::NotPositive("force_constant")
    );
    let r = RfobParams::new(628.0, TS);
    // A subnormal smoothing velocity is legal and must not turn the friction term into NaN.
    let tiny = Rfob::new(&RfobParams {
        coulomb: 0.1,
        coulomb_velocity: 5e-324,
        ..r
    })
    .unwrap();
    assert_eq!(tiny.friction(0.0), 0.0);
    assert_eq!(tiny.friction(1e-3), 0.1);
    assert_eq!(
        Rfob::new(&RfobParams { coulomb: -0.1, ..r }).unwrap_err(),
        Error::Negative("coulomb")
    );
    assert_eq!(
        Rfob::new(&RfobParams {
            mass_error: f64::INFINITY,
            ..r
        })
        .unwrap_err(),
        Error::NonFinite("mass_error")
    );
    assert_eq!(
        Rfob::<f64>::new(&RfobParams {
            sample_time: f64::NAN,
            ..r
        })
        .unwrap_err(),
        Error::NonFinite("sample_time")
    );
    let e = Error::NotPositive("mass");
    assert_eq!(e.to_string(), "mass must be > 0");
}

#[test]
fn f32_and_f64_dob_agree() {
    let d64 = Dob::<f64>::new(&DobParams::new(M_N, KF_N, 628.0, TS, DobOrder::Third)).unwrap();
    let d32 = Dob::<f32>::new(&DobParams::new(
        M_N as f32,
        KF_N as f32,
        628.0,
        TS as f32,
        DobOrder::Third,
    ))
    .unwrap();
    let (mut s64, mut s32) = (DobState::default(), DobState::default());
    let mut plant = Actuator {
        mass: M_N,
        force_constant: KF_N,
        x: 0.0,
        v: 0.0,
    };
    let mut i_prev = 0.0;
    let mut worst: f64 = 0.0;
    for k in 0..3000 {
        let a = d64.step(&mut s64, plant.x, i_prev);
        let b = d32.step(&mut s32, plant.x as f32, i_prev as f32);
        worst = worst.max((a.disturbance - b.disturbance as f64).abs());
        // Offset balances the load so the actuator oscillates within a few centimetres.
        let i = 0.3 / KF_N + 0.5 * (31.0 * k as f64 * TS).cos();
        plant.advance(i, 0.3);
        i_prev = i;
    }
    assert!(plant.x.abs() < 0.2, "the test motion should stay on a realistic stroke");
    // f32 position resolution near 0.1 m is ~7e-9 m; times |β| ≈ 1.3e4 N/m gives ~1e-4 N.
    assert!(worst < 2e-3, "f32 disturbance differs from f64 by {worst} N");
}
