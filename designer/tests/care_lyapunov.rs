//! `care` and `lyap`: agreement with SciPy on random systems
//! (`tests/data/care_lyapunov_reference.json`, made by
//! `tests/data/make_care_lyapunov_reference.py`), closed forms, the paper's
//! Eqs. (57)-(62) on the double inverted pendulum, error cases, and a
//! 100-state problem.

#[path = "common/paper_dip.rs"]
mod paper_dip;

use std::time::Instant;

use designer::care::{self, CareError, care, lqr};
use designer::lyapunov::{self, LyapunovError, lyap};
use nalgebra::{Complex, DMatrix, dmatrix};
use rand::{RngExt, SeedableRng};
use serde_json::Value;

fn reference_file() -> String {
    format!(
        "{}/tests/data/care_lyapunov_reference.json",
        std::env::var("CARGO_MANIFEST_DIR").expect("cargo test sets CARGO_MANIFEST_DIR")
    )
}

fn reference_cases() -> Vec<Value> {
    let text = std::fs::read_to_string(reference_file()).expect("reference file (run the script in tests/data)");
    let doc: Value = serde_json::from_str(&text).expect("reference JSON");
    doc["cases"].as_array().expect("cases array").clone()
}

/// A matrix stored as an array of rows.
fn matrix(value: &Value) -> DMatrix<f64> {
    let rows = value.as_array().expect("array of rows");
    let cols = rows.first().and_then(Value::as_array).map_or(0, Vec::len);
    let data: Vec<f64> =
        rows.iter().flat_map(|r| r.as_array().expect("row").iter().map(|v| v.as_f64().expect("number"))).collect();
    assert_eq!(data.len(), rows.len() * cols, "ragged matrix");
    DMatrix::from_row_slice(rows.len(), cols, &data)
}

fn relative_difference(x: &DMatrix<f64>, reference: &DMatrix<f64>) -> f64 {
    (x - reference).norm() / reference.norm()
}

#[test]
fn reference_covers_the_acceptance_range() {
    let cases = reference_cases();
    let sizes: Vec<u64> = cases.iter().map(|c| c["states"].as_u64().expect("states")).collect();
    let inputs: Vec<u64> = cases.iter().map(|c| c["inputs"].as_u64().expect("inputs")).collect();
    assert!(cases.len() >= 12, "{} cases", cases.len());
    assert_eq!(sizes.iter().min(), Some(&2));
    assert_eq!(sizes.iter().max(), Some(&40));
    assert!(inputs.contains(&1) && inputs.iter().any(|&m| m > 1));
    let kinds: Vec<&str> = cases.iter().map(|c| c["kind"].as_str().expect("kind")).collect();
    for kind in ["unstable", "light", "marginal"] {
        assert!(kinds.contains(&kind), "no {kind} case");
    }
}

#[test]
fn care_agrees_with_scipy_on_random_systems() {
    let mut worst_difference: f64 = 0.0;
    let mut worst_residual: f64 = 0.0;
    for case in reference_cases() {
        let name = case["name"].as_str().expect("name");
        let (a, b, q, r) = (matrix(&case["a"]), matrix(&case["b"]), matrix(&case["q"]), matrix(&case["r"]));
        let x_ref = matrix(&case["x_care"]);
        let sol = care(&a, &b, &q, &r).unwrap_or_else(|e| panic!("{name}: {e}"));
        let difference = relative_difference(&sol.x, &x_ref);
        let scipy_residual = care::residual(&a, &b, &q, &r, &x_ref);
        println!(
            "{name:<28} |X - X_scipy|/|X_scipy| = {difference:.2e}  residual {:.2e} (scipy's {scipy_residual:.2e})",
            sol.residual
        );
        assert!(difference < 1e-8, "{name}: relative difference {difference:e}");
        assert!(sol.residual < 1e-9, "{name}: residual {:e}", sol.residual);
        assert_eq!(sol.x, sol.x.transpose(), "{name}: X not symmetric");
        assert!(sol.closed_loop.iter().all(|s| s.re < 0.0), "{name}: closed loop not stable");
        // The gain is R⁻¹ Bᵀ X.
        let gain_error = (&r * &sol.gain - b.transpose() * &sol.x).norm() / (b.transpose() * &sol.x).norm();
        assert!(gain_error < 1e-12, "{name}: gain {gain_error:e}");
        worst_difference = worst_difference.max(difference);
        worst_residual = worst_residual.max(sol.residual);
    }
    println!("CARE: max relative difference {worst_difference:.2e}, max residual {worst_residual:.2e}");
}

#[test]
fn lyap_agrees_with_scipy_on_random_systems() {
    let mut worst_difference: f64 = 0.0;
    let mut worst_residual: f64 = 0.0;
    for case in reference_cases() {
        let name = case["name"].as_str().expect("name");
        let (a, q, x_ref) = (matrix(&case["lyap_a"]), matrix(&case["lyap_q"]), matrix(&case["x_lyap"]));
        let x = lyap(&a, &q).unwrap_or_else(|e| panic!("{name}: {e}"));
        let difference = relative_difference(&x, &x_ref);
        let res = lyapunov::residual(&a, &x, &q);
        println!(
            "{name:<28} |X - X_scipy|/|X_scipy| = {difference:.2e}  residual {res:.2e} (scipy's {:.2e})",
            lyapunov::residual(&a, &x_ref, &q)
        );
        assert!(difference < 1e-8, "{name}: relative difference {difference:e}");
        assert!(res < 1e-9, "{name}: residual {res:e}");
        if q == q.transpose() {
            assert_eq!(x, x.transpose(), "{name}: X not symmetric");
        }
        worst_difference = worst_difference.max(difference);
        worst_residual = worst_residual.max(res);
    }
    println!("Lyapunov: max relative difference {worst_difference:.2e}, max residual {worst_residual:.2e}");
}

#[test]
fn scalar_care_closed_form() {
    // 2 a x − b² x² / r + q = 0  ⇒  x = (a + sqrt(a² + b² q / r)) r / b².
    for &(a, b, q, r) in &[(1.0, 1.0, 1.0, 1.0), (-2.0, 0.5, 3.0, 0.1), (3.0, 2.0, 0.0, 5.0), (0.0, -4.0, 2.0, 7.0)] {
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let sol = care(&m(a), &m(b), &m(q), &m(r)).unwrap();
        let x = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
        println!("a={a} b={b} q={q} r={r}: x = {} (closed form {x})", sol.x[(0, 0)]);
        assert!((sol.x[(0, 0)] - x).abs() <= 1e-13 * x.abs().max(1.0));
        assert!((sol.gain[(0, 0)] - b * x / r).abs() <= 1e-12 * (b * x / r).abs().max(1.0));
        let pole = -(a * a + b * b * q / r).sqrt();
        assert!((sol.closed_loop[0] - Complex::new(pole, 0.0)).norm() <= 1e-12 * pole.abs().max(1.0));
    }
}

#[test]
fn double_integrator_care_by_hand() {
    // A = [[0,1],[0,0]], B = [0;1], Q = I, R = 1. With X = [[p, s], [s, t]]:
    // s² = 1, p = s t, t² = 2 s + 1, so s = 1, t = √3, p = √3 (the stabilizing root);
    // K = [1, √3], closed-loop poles (−√3 ± i)/2.
    let a = dmatrix![0.0, 1.0; 0.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let sol = lqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
    let s3 = 3f64.sqrt();
    assert!((&sol.x - dmatrix![s3, 1.0; 1.0, s3]).norm() < 1e-14, "{}", sol.x);
    assert!((&sol.gain - dmatrix![1.0, s3]).norm() < 1e-14);
    let pole = Complex::new(-s3 / 2.0, 0.5);
    assert!((sol.closed_loop[0] - pole).norm() < 1e-14 && (sol.closed_loop[1] - pole.conj()).norm() < 1e-14);
}

#[test]
fn lyap_closed_forms() {
    // Scalar: 2 a x + q = 0.
    let x = lyap(&dmatrix![-3.0], &dmatrix![2.0]).unwrap();
    assert!((x[(0, 0)] - 1.0 / 3.0).abs() < 1e-16);
    // Diagonal A: x_ij = −q_ij / (a_i + a_j), also for a nonsymmetric Q.
    let d = [-1.0, -2.5, 0.5, -4.0];
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&d));
    let q = DMatrix::from_fn(4, 4, |i, j| 1.0 + i as f64 - 0.3 * j as f64);
    let x = lyap(&a, &q).unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let exact = -q[(i, j)] / (d[i] + d[j]);
            assert!((x[(i, j)] - exact).abs() < 1e-14 * exact.abs().max(1.0), "({i},{j})");
        }
    }
    // 2x2 by hand: A = [[0, 1], [−2, −3]], Q = I, X = [[x, y], [y, z]]:
    // 2y + 1 = 0, z − 2x − 3y = 0, −4y − 6z + 1 = 0 ⇒ y = −1/2, z = 1/2, x = 1.
    let x = lyap(&dmatrix![0.0, 1.0; -2.0, -3.0], &DMatrix::identity(2, 2)).unwrap();
    assert!((&x - dmatrix![1.0, -0.5; -0.5, 0.5]).norm() < 1e-14, "{x}");
    assert_eq!(x, x.transpose());
}

/// §4.2, Eqs. (55)-(62): LQR on the linearized double inverted pendulum,
/// then the suboptimal position gain from the closed-loop Lyapunov equation.
#[test]
fn eq62_suboptimal_position_gain() {
    // θ'' + K̃ θ = B̃ ẍ (Eq. 55) with K̃ = M⁻¹K and B̃ from Eq. (56), Table 1.
    let (k_tilde, b_tilde) = (paper_dip::k_tilde(), paper_dip::b_tilde());
    // Eq. (58): A_s = [[0, I], [−K̃, 0]], B_s = [0; B̃].
    let mut a_s = DMatrix::<f64>::zeros(4, 4);
    a_s.view_mut((0, 2), (2, 2)).copy_from(&DMatrix::identity(2, 2));
    a_s.view_mut((2, 0), (2, 2)).copy_from(&(-&k_tilde));
    let mut b_s = DMatrix::<f64>::zeros(4, 1);
    b_s.view_mut((2, 0), (2, 1)).copy_from(&b_tilde);
    let q = DMatrix::<f64>::identity(4, 4);

    // Eq. (57): K_sf = LQR(A_s, B_s, Q, r = 1).
    let lqr_design = lqr(&a_s, &b_s, &q, &dmatrix![1.0]).unwrap();
    let k_sf = &lqr_design.gain;
    println!("K_sf (Eq. 57) = {k_sf:.6}, residual {:.1e}", lqr_design.residual);
    println!("closed-loop eigenvalues of A_s - B_s K_sf: {:?}", lqr_design.closed_loop);

    // Eq. (60): (A_s − B_s K_sf) V + V (A_s − B_s K_sf)ᵀ + Q = 0.
    let a_cl = &a_s - &b_s * k_sf;
    let v = lyap(&a_cl, &q).unwrap();
    println!("Lyapunov residual (Eq. 60) {:.1e}", lyapunov::residual(&a_cl, &v, &q));

    // Eq. (59): K_p = K_sf V C_sᵀ (C_s V C_sᵀ)⁻¹, C_s = [I, 0].
    let mut c_s = DMatrix::<f64>::zeros(2, 4);
    c_s.view_mut((0, 0), (2, 2)).copy_from(&DMatrix::identity(2, 2));
    let cvc = &c_s * &v * c_s.transpose();
    let k_p = k_sf * &v * c_s.transpose() * cvc.try_inverse().expect("C_s V C_sᵀ invertible");

    let published = [41.0562, -32.4579];
    println!(
        "K_p (Eq. 62): computed [{:.6}, {:.6}]  published [{:.4}, {:.4}]",
        k_p[(0, 0)],
        k_p[(0, 1)],
        published[0],
        published[1]
    );
    for (j, p) in published.iter().enumerate() {
        assert!((k_p[(0, j)] - p).abs() < 5e-4, "K_p[{j}] = {} vs published {p}", k_p[(0, j)]);
    }

    // Eq. (63): θ'' + (K̃ + B̃ K_p) θ = 0 then oscillates at 1.5112 and 10.6642 rad/s.
    let stiffness = &k_tilde + &b_tilde * &k_p;
    let mut omegas: Vec<f64> = real_eigenvalues_2x2(&stiffness).iter().map(|l| l.re.sqrt()).collect();
    omegas.sort_by(f64::total_cmp);
    println!("frequencies (Eq. 63): computed {omegas:.4?}  published [1.5112, 10.6642]");
    assert!((omegas[0] - 1.5112).abs() < 5e-4 && (omegas[1] - 10.6642).abs() < 5e-4);
}

/// Eigenvalues of a real 2x2 matrix with real spectrum.
fn real_eigenvalues_2x2(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
    let mean = 0.5 * (a + d);
    let disc = (0.25 * (a - d) * (a - d) + b * c).sqrt();
    vec![Complex::new(mean - disc, 0.0), Complex::new(mean + disc, 0.0)]
}

#[test]
fn uncontrollable_unstable_modes_are_named() {
    // Real: the mode at +1 sees no input.
    let a = dmatrix![1.0, 0.0; 0.0, -1.0];
    let b = dmatrix![0.0; 1.0];
    let err = care(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).unwrap_err();
    println!("{err}");
    match err {
        CareError::NotStabilizable { eigenvalue, sigma_min } => {
            assert!((eigenvalue - Complex::new(1.0, 0.0)).norm() < 1e-12 && sigma_min < 1e-14);
        }
        other => panic!("expected NotStabilizable, got {other:?}"),
    }
    // Complex pair 0.5 ± 2i hidden behind a similarity transform.
    let a0 = dmatrix![0.5, 2.0, 0.0; -2.0, 0.5, 0.0; 0.0, 0.0, -1.0];
    let b0 = dmatrix![0.0; 0.0; 1.0];
    let t = dmatrix![1.0, 0.2, -0.3; 0.1, 1.0, 0.4; 0.5, -0.2, 1.0];
    let t_inv = t.clone().try_inverse().expect("invertible");
    let err = care(&(&t * a0 * &t_inv), &(&t * b0), &DMatrix::identity(3, 3), &dmatrix![2.0]).unwrap_err();
    println!("{err}");
    match err {
        CareError::NotStabilizable { eigenvalue, .. } => {
            assert!((eigenvalue - Complex::new(0.5, 2.0)).norm() < 1e-10, "{eigenvalue}");
        }
        other => panic!("expected NotStabilizable, got {other:?}"),
    }
    // An uncontrollable but stable mode is fine.
    let a = dmatrix![-1.0, 0.0; 0.0, 1.0];
    assert!(care(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).is_ok());
}

#[test]
fn invalid_weights_and_shapes() {
    let a = dmatrix![0.0, 1.0; 2.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let q = DMatrix::<f64>::identity(2, 2);
    let err = care(&a, &b, &q, &dmatrix![-1.0]).unwrap_err();
    println!("{err}");
    assert!(matches!(err, CareError::RNotPositiveDefinite { min_eigenvalue, .. } if min_eigenvalue == -1.0));
    assert!(matches!(care(&a, &b, &q, &dmatrix![0.0]), Err(CareError::RNotPositiveDefinite { .. })));
    let err = care(&a, &b, &dmatrix![1.0, 0.0; 0.0, -2.0], &dmatrix![1.0]).unwrap_err();
    assert!(matches!(err, CareError::QNotSymmetricPsd { min_eigenvalue, .. } if min_eigenvalue == -2.0));

    let shape = |res: Result<care::Care, CareError>| match res {
        Err(CareError::Shape { matrix, .. }) => matrix,
        other => panic!("expected Shape, got {other:?}"),
    };
    assert_eq!(shape(care(&DMatrix::zeros(2, 3), &b, &q, &dmatrix![1.0])), "A");
    assert_eq!(shape(care(&a, &DMatrix::zeros(3, 1), &q, &dmatrix![1.0])), "B");
    assert_eq!(shape(care(&a, &DMatrix::zeros(2, 0), &q, &DMatrix::zeros(0, 0))), "B");
    assert_eq!(shape(care(&a, &b, &DMatrix::identity(3, 3), &dmatrix![1.0])), "Q");
    assert_eq!(shape(care(&a, &b, &q, &DMatrix::identity(2, 2))), "R");
    println!("{}", care(&a, &b, &q, &DMatrix::identity(2, 2)).unwrap_err());

    let mut bad = a.clone();
    bad[(1, 0)] = f64::NAN;
    assert!(matches!(
        care(&bad, &b, &q, &dmatrix![1.0]),
        Err(CareError::NonFinite { matrix: "A", row: 1, col: 0, .. })
    ));
    let mut bad_r = dmatrix![1.0];
    bad_r[(0, 0)] = f64::INFINITY;
    assert!(matches!(care(&a, &b, &q, &bad_r), Err(CareError::NonFinite { matrix: "R", .. })));

    assert!(matches!(lyap(&DMatrix::zeros(2, 3), &q), Err(LyapunovError::NotSquare { .. })));
    assert!(matches!(lyap(&a, &DMatrix::identity(3, 3)), Err(LyapunovError::ShapeMismatch { .. })));
    assert!(matches!(lyap(&bad, &q), Err(LyapunovError::NonFinite { matrix: "A", .. })));
    // A with eigenvalues ±√2: λ1 + λ2 = 0, singular.
    assert!(matches!(lyap(&a, &q), Err(LyapunovError::Singular { .. })));
}

#[test]
fn hundred_states() {
    let n = 100;
    let m = 5;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2008);
    // Uniform entries with variance 1/n put the spectrum in a disk of radius
    // ~1; shifted by -0.5, about a fifth of it is unstable. (Unshifted, half
    // the modes are unstable, and with few inputs X reaches 1e14: beyond
    // double precision for any solver, SciPy's included.)
    let scale = (3.0 / n as f64).sqrt();
    let a = DMatrix::from_fn(n, n, |i, j| scale * rng.random_range(-1.0..1.0) - if i == j { 0.5 } else { 0.0 });
    let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    let c = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let q = c.transpose() * c / n as f64;
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[1.0, 0.5, 2.0, 1.0, 3.0]));
    let start = Instant::now();
    let sol = care(&a, &b, &q, &r).unwrap();
    let care_time = start.elapsed();
    let unstable = count_unstable(&a);
    println!(
        "n = {n}, m = {m}, {unstable} open-loop unstable eigenvalues: care residual {:.2e} in \
         {care_time:.2?}, |X|_F = {:.3e}, slowest closed-loop pole {:.4}",
        sol.residual,
        sol.x.norm(),
        sol.closed_loop[0]
    );
    assert!(sol.residual < 1e-9);
    assert!(sol.closed_loop.iter().all(|s| s.re < 0.0));

    let a_cl = &a - &b * &sol.gain;
    let start = Instant::now();
    let v = lyap(&a_cl, &q).unwrap();
    let lyap_time = start.elapsed();
    let res = lyapunov::residual(&a_cl, &v, &q);
    println!("closed-loop lyap residual {res:.2e} in {lyap_time:.2?}");
    assert!(res < 1e-12);
}

fn count_unstable(a: &DMatrix<f64>) -> usize {
    a.complex_eigenvalues().iter().filter(|l| l.re > 0.0).count()
}
