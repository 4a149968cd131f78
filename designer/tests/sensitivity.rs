//! Step 2's eigenvalue sensitivities (Eqs. 34-36, Remark 4 and Eq. 44)
//! against oracle O4 and against finite differences of the exact roots.

use designer::spectrum::{C64, SpectrumOptions, roots_right_of};
use designer::under::design::closed_loop;
use designer::under::sensitivity::sensitivities;
use designer::under::step1::eigenpairs;
use models::LinearPlant;
use nalgebra::{DMatrix, dmatrix};

fn o4_plant(damping: DMatrix<f64>) -> LinearPlant {
    LinearPlant {
        mass: DMatrix::from_diagonal(&nalgebra::dvector![2.0, 1.0, 1.5]),
        damping,
        stiffness: dmatrix![3.0, -1.0, 0.0; -1.0, 2.0, -1.0; 0.0, -1.0, 1.0],
        input: dmatrix![1.0; 0.0; 0.0],
    }
}

#[test]
fn o4_sensitivities_at_zero_delay() {
    let plant = o4_plant(DMatrix::zeros(3, 3));
    let kp = dmatrix![0.5, 0.2, -0.1];
    let kdp = dmatrix![0.3, 0.1, 0.05];
    let pairs = eigenpairs(&plant, &kp).unwrap();
    let s = sensitivities(&plant, &pairs);
    // O4: ds/dtau = -0.009481529, -0.059745214, -0.005773257 at omega = 0.4638, 1.2171, 1.6493.
    let want = [(0.463756388397, -0.009481529), (1.217126647921, -0.059745214), (1.649302701692, -0.005773257)];
    for (x, (omega, rate)) in s.iter().zip(want) {
        println!("omega {:.9}: Re ds/dtau = {:.9} (O4: {rate})", x.s.im, x.rate(&kdp));
        assert!((x.s.im - omega).abs() < 1e-9);
        assert!((x.rate(&kdp) - rate).abs() < 1e-9);
    }
}

/// `Re ds/dtau` at 0 by a central-free forward difference of the exact root
/// nearest `s0` at `tau = h` (the root is analytic in tau at 0+).
fn finite_difference(plant: &LinearPlant, kp: &DMatrix<f64>, kdp: &DMatrix<f64>, s0: C64) -> C64 {
    let h = 1e-6;
    let dde = closed_loop(plant, kp, kdp, h).to_dde().expect("valid loop");
    let spectrum = roots_right_of(&dde, s0.re - 0.5, &SpectrumOptions::default()).expect("spectrum");
    let near = spectrum.roots.iter().min_by(|a, b| (a.s - s0).norm().total_cmp(&(b.s - s0).norm())).expect("a root");
    (near.s - s0) / h
}

#[test]
fn damped_sensitivities_of_eq44_match_finite_differences() {
    // Proportional damping C = 0.05 M + 0.02 K (Remark 4).
    let undamped = o4_plant(DMatrix::zeros(3, 3));
    let damping = &undamped.mass * 0.05 + &undamped.stiffness * 0.02;
    let plant = o4_plant(damping);
    let kp = dmatrix![0.5, 0.2, -0.1];
    let kdp = dmatrix![0.3, 0.1, 0.05];
    for (x, pair) in
        sensitivities(&plant, &eigenpairs(&plant, &kp).unwrap()).iter().zip(eigenpairs(&plant, &kp).unwrap())
    {
        let fd = finite_difference(&plant, &kp, &kdp, pair.s);
        println!("s = {:.6}: Eq. (44) Re ds/dtau = {:.8}, finite difference {:.8}", x.s, x.rate(&kdp), fd.re);
        assert!(pair.s.re < 0.0, "damped step-1 eigenvalues are in the left half plane");
        assert!((x.rate(&kdp) - fd.re).abs() < 1e-4 * (1.0 + fd.norm()));
    }
}

#[test]
fn undamped_sensitivities_match_finite_differences() {
    let plant = o4_plant(DMatrix::zeros(3, 3));
    let kp = dmatrix![0.5, 0.2, -0.1];
    let kdp = dmatrix![0.3, 0.1, 0.05];
    let pairs = eigenpairs(&plant, &kp).unwrap();
    for (x, pair) in sensitivities(&plant, &pairs).iter().zip(&pairs) {
        let fd = finite_difference(&plant, &kp, &kdp, pair.s);
        assert!((x.rate(&kdp) - fd.re).abs() < 1e-5, "{} vs {}", x.rate(&kdp), fd.re);
    }
}
