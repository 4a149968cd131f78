//! §4.2, the double inverted pendulum on a cart: the linearization of
//! Eqs. (55)-(56) and the closed-loop frequencies of Eq. (63), from the plant
//! file `plants/dip-cart.toml`.

mod common;

use common::{assert_printed, assert_rel, load, params};
use nalgebra::{Matrix2, Vector2};

/// `K̃ = M⁻¹K` and `B̃ = M⁻¹B` of Eq. (55) from the plant's linearization.
fn tilde() -> (Matrix2<f64>, Vector2<f64>) {
    let (_, plant) = load("dip-cart");
    let lin = plant.linearize();
    assert_eq!((lin.dof(), lin.inputs()), (2, 1));
    let m = Matrix2::from_iterator(lin.mass.iter().copied());
    let k = Matrix2::from_iterator(lin.stiffness.iter().copied());
    let b = Vector2::from_iterator(lin.input.iter().copied());
    let m_inv = m.try_inverse().expect("M is invertible");
    assert!(lin.damping.amax() <= 1e-12, "C = {}", lin.damping);
    (m_inv * k, m_inv * b)
}

#[test]
fn eq56_dip_cart_linearization() {
    let (kt, bt) = tilde();
    let (file, _) = load("dip-cart");
    let p = params(&file);
    let (m1, m2, m3, g) = (p.link1_mass, p.link2_mass, p.lump_mass, p.gravity);
    let (l1, l2) = (p.link1_length / 2.0, p.link2_length / 2.0);
    let den = 4.0 * m1 + 3.0 * m2 + 12.0 * m3;
    let want_k = -g / den
        * Matrix2::new(
            3.0 * (m1 + 2.0 * m2 + 2.0 * m3) / l1,
            -9.0 * m2 / (2.0 * l1),
            -9.0 * (m1 + 2.0 * m2 + 2.0 * m3) / (2.0 * l2),
            3.0 * (m1 + 3.0 * m2 + 3.0 * m3) / l2,
        );
    let want_b = Vector2::new(3.0 * (2.0 * m1 + m2 + 4.0 * m3) / l1, -3.0 * m1 / l2) / (2.0 * den);
    println!("Eq. (56), closed form:");
    for i in 0..2 {
        for j in 0..2 {
            assert_rel(&format!("K~{}{}", i + 1, j + 1), kt[(i, j)], want_k[(i, j)], 1e-9);
        }
        assert_rel(&format!("B~{}", i + 1), bt[i], want_b[i], 1e-9);
    }
    println!("Eq. (56), Table 1 values to 8 decimals:");
    assert_printed("K~11", kt[(0, 0)], "-73.48748611");
    assert_printed("K~12", kt[(0, 1)], "19.35811443");
    assert_printed("K~21", kt[(1, 0)], "39.98583803");
    assert_printed("K~22", kt[(1, 1)], "-39.35662109");
    assert_printed("B~1", bt[0], "5.52340527");
    assert_printed("B~2", bt[1], "-0.06420581");
}

/// §4.2: for ẍ = 0 the upright equilibrium has two eigenvalues with positive
/// real part (both eigenvalues of -K̃ are positive).
#[test]
fn sec42_open_loop_is_unstable() {
    let (kt, _) = tilde();
    let a = -kt;
    let (tr, det) = (a.trace(), a.determinant());
    let d = (tr * tr / 4.0 - det).sqrt();
    let (lo, hi) = (tr / 2.0 - d, tr / 2.0 + d);
    println!("s² = {lo:.6}, {hi:.6}: s = ±{:.6}, ±{:.6}", lo.sqrt(), hi.sqrt());
    assert!(lo > 0.0 && hi > 0.0);
}

/// Eqs. (61)-(63): under `u = -K_p θ` with the published `K_p` of Eq. (62),
/// `θ'' + (K̃ + B̃ K_p) θ = 0` oscillates at 1.5112 and 10.6642 rad/s. This
/// confirms the sign convention of `B` (angles positive towards -x). The
/// eigenvector `y = [1, 0.9442]` belongs to 1.5112 rad/s (Eq. 63 lists the
/// eigenvectors against the wrong frequencies).
#[test]
fn eq63_closed_loop_frequencies_confirm_cart_sign() {
    let (kt, bt) = tilde();
    let kp = Vector2::new(41.0562, -32.4579).transpose();
    let a = kt + bt * kp;
    let (tr, det) = (a.trace(), a.determinant());
    let d = (tr * tr / 4.0 - det).sqrt();
    let (lo, hi) = (tr / 2.0 - d, tr / 2.0 + d);
    println!("Eq. (63) frequencies:");
    assert_printed("omega1", lo.sqrt(), "1.5112");
    assert_printed("omega2", hi.sqrt(), "10.6642");
    // Right eigenvector of the 1.5112 rad/s mode: (A - λ I) y = 0, y1 = 1.
    let y2 = (lo - a[(0, 0)]) / a[(0, 1)];
    assert_printed("y(1.5112)", y2, "0.9442");
}
