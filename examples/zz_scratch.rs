#[path = "../benches/common/mod.rs"]
mod common;
fn main() {
    for m in [1usize, 2, 3, 4, 6] {
        let d = common::plant_side(m);
        println!(
            "plant {m}: rho(phi) {:.6} rho(err) {:.6} K {:?}",
            common::spectral_radius(&d.phi),
            d.error_spectral_radius(),
            d.k.as_slice()
        );
    }
    let d = common::full_system(3);
    println!(
        "full: rho(phi) {:.6} rho(err) {:.6}",
        common::spectral_radius(&d.phi),
        d.error_spectral_radius()
    );
    println!("phi zeros: {}", d.phi.iter().filter(|v| **v == 0.0).count());
    // compare expm with nalgebra exp
    let a = d.phi.clone();
    let e1 = common::expm(&(a.clone() * 0.7));
    let e2 = (a * 0.7).exp();
    println!("expm err {:e}", (e1 - e2).abs().max());
    // estimator accuracy: run drive sequence, compare to sim
    let mut est = common::estimator::<f64, 8>(&d);
    let seq = common::drive_sequence::<f64>();
    let mut last = arso::nalgebra::SVector::<f64, 8>::zeros();
    for &(x, i) in &seq {
        last = est.step(x, i);
    }
    println!(
        "est x_a {:.4e} (true {:.4e}) x1 {:.4e} v1 {:.4e}",
        last[0],
        seq[seq.len() - 1].0,
        last[2],
        last[3]
    );
}
