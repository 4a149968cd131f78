//! Dense eigenvalues of a real matrix: faer's blocked QR algorithm first
//! (robust on the large, highly non-normal matrices of the collocation
//! operator and the lifted sampled loop, whose delay lines are long shift
//! registers), nalgebra's real Schur form as the fallback.

use nalgebra::Complex;
use nalgebra::DMatrix;

type C64 = Complex<f64>;

/// Eigenvalues by faer (about 4.5 times faster than nalgebra's Schur at
/// size 1500 on this kind of machine), or `None` if they are not finite.
pub(crate) fn faer_eigenvalues(a: &DMatrix<f64>) -> Option<Vec<C64>> {
    let m = faer::Mat::<f64>::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)]);
    let values = m.eigenvalues().ok()?;
    let out: Vec<C64> = values.iter().map(|v| C64::new(v.re, v.im)).collect();
    out.iter().all(|v| v.re.is_finite() && v.im.is_finite()).then_some(out)
}

/// All eigenvalues of `a`: faer, then nalgebra's Schur iteration if faer
/// fails; `None` only if both do.
pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<C64>> {
    if a.nrows() == 0 {
        return Some(Vec::new());
    }
    faer_eigenvalues(a).or_else(|| crate::lyapunov::eigenvalues(a))
}
