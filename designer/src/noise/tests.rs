//! The frequency integral against O9, the closed-form stationary variance
//! of the scalar delay equation `dX = (a X + b X(t - τ)) dt + σ dW`.

use nalgebra::DVector;

use super::quadrature::half_line;

/// `Var = (1/π) ∫_0^∞ |iω - a - b e^{-iωτ}|^{-2} dω` for σ = 1.
fn o9_variance(a: f64, b: f64, tau: f64) -> f64 {
    let f = |w: f64| {
        let (re, im) = (-a - b * (w * tau).cos(), w + b * (w * tau).sin());
        DVector::from_element(1, 1.0 / (re * re + im * im))
    };
    half_line(&f, 1.0, 1e9, 1e-10)[0] / std::f64::consts::PI
}

#[test]
fn o9_stationary_variances() {
    for (a, b, tau, var) in [
        (-1.0, -0.5, 1.0, 0.4603917647),
        (0.0, -1.0, 1.0, 1.7041117212),
        (-1.0, 0.5, 2.0, 0.6348140005),
        (-0.5, -1.0, 1.0, 0.8187434589),
    ] {
        let got = o9_variance(a, b, tau);
        assert!((got - var).abs() < 2e-9, "a = {a}, b = {b}, tau = {tau}: {got} vs {var}");
    }
}
