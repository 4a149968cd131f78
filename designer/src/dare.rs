//! The discrete algebraic Riccati equation
//!
//! `X = Aᵀ X A - Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q`,
//!
//! by the structure-preserving doubling algorithm (Chu, Fan and Lin, 2005):
//! with `G = B R⁻¹ Bᵀ` the equation reads `X = Aᵀ X (I + G X)⁻¹ A + Q`, and
//! the iteration
//!
//! `A' = A (I + G H)⁻¹ A`, `G' = G + A (I + G H)⁻¹ G Aᵀ`,
//! `H' = H + Aᵀ H (I + G H)⁻¹ A`, from `(A, G, Q)`,
//!
//! converges quadratically to `H → X` when `(A, B)` is stabilizable and
//! `(A, Q)` detectable. The Kalman filter's equation is its dual
//! (`A → Φᵀ`, `B → Cᵀ`).

use nalgebra::DMatrix;

/// Why the DARE has no stabilizing solution here.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DareError {
    /// The matrices do not fit together, or R is singular.
    #[error("DARE: {0}")]
    Shape(String),
    /// The doubling did not converge (or its solution does not satisfy the equation).
    #[error("DARE: no stabilizing solution found (doubling did not converge; relative residual {residual:.1e})")]
    NoConvergence {
        /// The relative residual of the last iterate.
        residual: f64,
    },
}

/// Doubling steps allowed: quadratic convergence needs a few dozen.
const MAX_STEPS: usize = 100;

/// The stabilizing solution X of the DARE.
pub fn dare(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<DMatrix<f64>, DareError> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (b.ncols(), b.ncols()) {
        return Err(DareError::Shape(format!(
            "A {:?}, B {:?}, Q {:?}, R {:?} do not fit",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape()
        )));
    }
    let r_inv_bt = r.clone().lu().solve(&b.transpose()).ok_or_else(|| DareError::Shape("R is singular".into()))?;
    let (mut ak, mut gk, mut hk) = (a.clone(), b * r_inv_bt, q.clone());
    let identity = DMatrix::<f64>::identity(n, n);
    for _ in 0..MAX_STEPS {
        let w = (&identity + &gk * &hk).lu();
        let (Some(w_a), Some(w_g)) = (w.solve(&ak), w.solve(&gk)) else {
            break;
        };
        let h_next = &hk + ak.transpose() * &hk * &w_a;
        let g_next = &gk + &ak * w_g * ak.transpose();
        ak = &ak * w_a;
        let change = (&h_next - &hk).norm();
        hk = (&h_next + h_next.transpose()) / 2.0;
        gk = (&g_next + g_next.transpose()) / 2.0;
        if !hk.iter().all(|v| v.is_finite()) {
            break;
        }
        if change <= 1e-14 * hk.norm() {
            let res = residual(a, b, q, r, &hk);
            if res <= 1e-9 {
                return Ok(hk);
            }
            return Err(DareError::NoConvergence { residual: res });
        }
    }
    Err(DareError::NoConvergence { residual: residual(a, b, q, r, &hk) })
}

/// The relative residual `|AᵀXA - AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q - X| / |X|`.
pub fn residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let bx_a = b.transpose() * x * a;
    let Some(k) = (r + b.transpose() * x * b).lu().solve(&bx_a) else { return f64::INFINITY };
    let res = a.transpose() * x * a - bx_a.transpose() * k + q - x;
    res.norm() / x.norm().max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar: `x = a² x r / (r + b² x) + q` has the positive root of
    /// `b² x² + (r - a² r - q b²) x - q r = 0`.
    #[test]
    fn scalar_dare_matches_the_quadratic_root() {
        for (a, b, q, r) in [(1.2, 0.5, 1.0, 2.0), (0.3, 1.0, 0.1, 1.0), (2.0, 0.01, 3.0, 0.5)] {
            let x = dare(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                &DMatrix::from_element(1, 1, q),
                &DMatrix::from_element(1, 1, r),
            )
            .expect("solvable")[(0, 0)];
            let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
            let root = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
            assert!((x - root).abs() < 1e-12 * root, "a = {a}: {x} vs {root}");
        }
    }

    /// A 4-state unstable system: the doubling's X against the Riccati
    /// difference equation iterated to its fixed point (a second method),
    /// and the closed loop `A - B K` stable.
    #[test]
    fn doubling_agrees_with_the_riccati_recursion() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[1.01, 0.01, 0.0, 0.0, 0.02, 1.0, 0.01, 0.0, 0.0, 0.0, 0.99, 0.05, 0.1, 0.0, -0.05, 1.0],
        );
        let b = DMatrix::from_row_slice(4, 1, &[0.0, 0.01, 0.0, 0.02]);
        let (q, r) = (DMatrix::identity(4, 4), DMatrix::from_element(1, 1, 0.5));
        let x = dare(&a, &b, &q, &r).expect("stabilizable");
        assert!(residual(&a, &b, &q, &r, &x) < 1e-12);
        let mut y = q.clone();
        for _ in 0..200_000 {
            let k = (&r + b.transpose() * &y * &b).lu().solve(&(b.transpose() * &y * &a)).expect("R > 0");
            y = a.transpose() * &y * &a - a.transpose() * &y * &b * k + &q;
        }
        assert!((&x - &y).norm() < 1e-8 * x.norm(), "{x:.6} vs {y:.6}");
        let k = (&r + b.transpose() * &x * &b).lu().solve(&(b.transpose() * &x * &a)).expect("R > 0");
        let closed = &a - &b * k;
        let radius = closed.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!(radius < 1.0, "{radius}");
    }

    #[test]
    fn mismatched_shapes_are_refused() {
        let e =
            dare(&DMatrix::identity(2, 2), &DMatrix::zeros(3, 1), &DMatrix::identity(2, 2), &DMatrix::identity(1, 1));
        assert!(matches!(e, Err(DareError::Shape(_))));
    }
}
