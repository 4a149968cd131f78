//! Energy conservation in free motion (`u = 0`), the check that the Coriolis
//! terms are right: RK4 at 1 ms for 10 s from a large swing about the hanging
//! position, θ = (π - 0.3, π + 0.2), θ' = 0. The paper's Eq. (46) as printed
//! (Coriolis coefficients `6 m2 l1` and `6 m2 l2` instead of `6 m2 l1 l2`)
//! fails the same check.

mod common;

use common::{load, params};
use models::{Plant, Rk4};

const DT: f64 = 1e-3;
const STEPS: usize = 10_000;
const Q0: [f64; 2] = [std::f64::consts::PI - 0.3, std::f64::consts::PI + 0.2];

/// `max |E(t) - E(0)| / |E(0)|` over the run, with `accel` giving θ''.
fn drift(plant: &Plant, accel: impl Fn(&[f64], &[f64], &mut [f64])) -> f64 {
    let (mut q, mut qd) = (Q0, [0.0; 2]);
    let e0 = plant.energy(&q, &qd);
    let mut rk4 = Rk4::new(2);
    let mut worst = 0.0_f64;
    for _ in 0..STEPS {
        rk4.step_with(&accel, &mut q, &mut qd, DT);
        worst = worst.max((plant.energy(&q, &qd) - e0).abs());
    }
    worst / e0.abs()
}

fn correct_drift(name: &str) -> f64 {
    let (_, plant) = load(name);
    let u = vec![0.0; plant.inputs()];
    // The same path as Rk4::step(&plant, ..).
    let d = drift(&plant, |q, qd, qdd| plant.acceleration(q, qd, &u, qdd));
    println!("{name}: relative energy drift over 10 s = {d:.3e}");
    d
}

#[test]
fn manipulator_conserves_energy() {
    assert!(correct_drift("manipulator") < 1e-8);
}

#[test]
fn dip_cart_conserves_energy() {
    assert!(correct_drift("dip-cart") < 1e-8);
}

/// `Rk4::step` and `Rk4::step_with(Plant::acceleration)` are the same.
#[test]
fn step_is_step_with_plant_acceleration() {
    let (_, plant) = load("dip-cart");
    let (mut q1, mut v1, mut q2, mut v2) = (Q0, [0.3, -0.1], Q0, [0.3, -0.1]);
    let mut rk4 = Rk4::new(2);
    for _ in 0..100 {
        rk4.step(&plant, &mut q1, &mut v1, &[0.5], DT);
        rk4.step_with(|q, v, a| plant.acceleration(q, v, &[0.5], a), &mut q2, &mut v2, DT);
    }
    assert_eq!((q1, v1), (q2, v2));
}

#[test]
fn eq46_as_printed_violates_energy_conservation() {
    let (file, plant) = load("manipulator");
    let p = params(&file);
    let (m1, m2, m3, g) = (p.link1_mass, p.link2_mass, p.lump_mass, p.gravity);
    let (l1, l2) = (p.link1_length / 2.0, p.link2_length / 2.0);
    // p(θ, θ') of Eq. (46) exactly as printed.
    let printed_bias = |q: &[f64], qd: &[f64]| {
        let s = (q[0] - q[1]).sin();
        [
            6.0 * m2 * l1 * qd[1] * qd[1] * s - 3.0 * (m1 + 2.0 * m2 + 2.0 * m3) * l1 * g * q[0].sin(),
            -6.0 * m2 * l2 * qd[0] * qd[0] * s - 3.0 * m2 * l2 * g * q[1].sin(),
        ]
    };
    let accel = |q: &[f64], qd: &[f64], qdd: &mut [f64]| {
        let mut m = [0.0; 4];
        plant.mass_matrix(q, &mut m);
        let r = printed_bias(q, qd).map(|x| -x);
        let det = m[0] * m[3] - m[1] * m[2];
        qdd[0] = (m[3] * r[0] - m[1] * r[1]) / det;
        qdd[1] = (m[0] * r[1] - m[2] * r[0]) / det;
    };
    let d = drift(&plant, accel);
    println!("Eq. (46) as printed: relative energy drift over 10 s = {d:.3e}");
    assert!(d > 1e-6);
}
