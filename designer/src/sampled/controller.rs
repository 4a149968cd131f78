//! A controller file's law at one tick rate as a discrete-time state-space
//! system, the same arithmetic [`wire::law::ControlLaw`] runs:
//!
//! `ξ_{k+1} = A ξ_k + B_y y_k + B_v v_k`, `u_k = C ξ_k + D_y y_k + D_v v_k`,
//!
//! with `y` the measured positions and `v` the measured velocities.
//!
//! - **PDP** `u_k = -P y_k - D y_{k-N}`: the delay line holds `D y` (m
//!   values per tap, not n: B·D has rank m), `ξ = [(Dy)_{k-1}; ...; (Dy)_{k-N}]`.
//! - **LQR, velocity sensor**: no state, `D_y = -K_q`, `D_v = -K_v`.
//! - **LQR, differenced**: `ξ = y_{k-1}`, `u = -K_q y - K_v (y - ξ) / h`.
//! - **LQR, filtered derivative** (`a = exp(-h/T)`, `c = (1 - a) / h`):
//!   `ξ = [y_{k-1}; v_{k-1}]`, `v_k = a v_{k-1} + c (y_k - y_{k-1})`.
//! - **LQG**: `ξ_k = x̂_{k-1}`; `x̂_k = (I - L C_q) Ā ξ_k + L y_k` with
//!   `Ā = Φ - Γ K` (the filter predicts with the command it sent), `u_k = -K x̂_k`.

use nalgebra::DMatrix;
use wire::ControllerFile;

use super::SampledError;
use crate::closed_loop::gain_matrix;

/// `ξ_{k+1} = A ξ + B_y y + B_v v`, `u = C ξ + D_y y + D_v v`.
#[derive(Debug, Clone, PartialEq)]
pub struct DigitalController {
    /// A, r x r.
    pub a: DMatrix<f64>,
    /// B_y, r x n.
    pub b_y: DMatrix<f64>,
    /// B_v, r x n.
    pub b_v: DMatrix<f64>,
    /// C, m x r.
    pub c: DMatrix<f64>,
    /// D_y, m x n.
    pub d_y: DMatrix<f64>,
    /// D_v, m x n (zero unless a velocity sensor is read).
    pub d_v: DMatrix<f64>,
}

/// Where a plain LQR law's velocities come from (controller-proc's
/// `--velocity`); a file with an estimator has its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocitySource {
    /// The velocity sensor.
    Sensor,
    /// Backward differences of the positions over one tick.
    Difference,
}

impl DigitalController {
    /// A controller without state: `u = D_y y + D_v v`.
    fn stateless(d_y: DMatrix<f64>, d_v: DMatrix<f64>) -> Self {
        let (m, n) = d_y.shape();
        Self {
            a: DMatrix::zeros(0, 0),
            b_y: DMatrix::zeros(0, n),
            b_v: DMatrix::zeros(0, n),
            c: DMatrix::zeros(m, 0),
            d_y,
            d_v,
        }
    }

    /// PDP `u_k = -P y_k - D y_{k - taps}`.
    pub fn pdp(p: &DMatrix<f64>, d: &DMatrix<f64>, taps: usize) -> Self {
        let (m, n) = p.shape();
        let r = taps * m;
        let mut a = DMatrix::zeros(r, r);
        for i in 1..taps {
            a.view_mut((i * m, (i - 1) * m), (m, m)).fill_diagonal(1.0);
        }
        let mut b_y = DMatrix::zeros(r, n);
        b_y.view_mut((0, 0), (m, n)).copy_from(d);
        let mut c = DMatrix::zeros(m, r);
        c.view_mut((0, r - m), (m, m)).fill_diagonal(-1.0);
        Self { a, b_y, b_v: DMatrix::zeros(r, n), c, d_y: -p, d_v: DMatrix::zeros(m, n) }
    }

    /// LQR `u = -K [q; q']` reading the velocity sensor.
    pub fn lqr_sensor(k: &DMatrix<f64>) -> Self {
        let n = k.ncols() / 2;
        Self::stateless(-k.columns(0, n), -k.columns(n, n))
    }

    /// LQR with backward-differenced velocities over a tick of `h` s.
    pub fn lqr_difference(k: &DMatrix<f64>, h: f64) -> Self {
        let n = k.ncols() / 2;
        let (kq, kv) = (k.columns(0, n), k.columns(n, n) / h);
        Self {
            a: DMatrix::zeros(n, n),
            b_y: DMatrix::identity(n, n),
            b_v: DMatrix::zeros(n, n),
            c: kv.clone(),
            d_y: -(kq + &kv),
            d_v: DMatrix::zeros(k.nrows(), n),
        }
    }

    /// LQR with the filtered derivative of time constant `t` s at a tick of `h` s.
    pub fn lqr_filtered(k: &DMatrix<f64>, h: f64, t: f64) -> Self {
        let (m, n) = (k.nrows(), k.ncols() / 2);
        let a_f = (-h / t).exp();
        let c_f = (1.0 - a_f) / h;
        let (kq, kv) = (k.columns(0, n).into_owned(), k.columns(n, n).into_owned());
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((n, 0), (n, n)).fill_diagonal(-c_f);
        a.view_mut((n, n), (n, n)).fill_diagonal(a_f);
        let mut b_y = DMatrix::zeros(2 * n, n);
        b_y.view_mut((0, 0), (n, n)).fill_diagonal(1.0);
        b_y.view_mut((n, 0), (n, n)).fill_diagonal(c_f);
        let mut c = DMatrix::zeros(m, 2 * n);
        c.view_mut((0, 0), (m, n)).copy_from(&(&kv * c_f));
        c.view_mut((0, n), (m, n)).copy_from(&(&kv * -a_f));
        Self { a, b_y, b_v: DMatrix::zeros(2 * n, n), c, d_y: -(kq + kv * c_f), d_v: DMatrix::zeros(m, n) }
    }

    /// LQG: `u = -K x̂` on the Kalman filter `(Φ, Γ, L)`.
    pub fn lqg(k: &DMatrix<f64>, phi: &DMatrix<f64>, gamma: &DMatrix<f64>, l: &DMatrix<f64>) -> Self {
        let (m, n2) = k.shape();
        let n = n2 / 2;
        let a_bar = phi - gamma * k;
        let mut i_lc = DMatrix::identity(n2, n2);
        let lc = l * DMatrix::identity(n, n2);
        i_lc -= lc;
        let a = &i_lc * a_bar;
        Self { c: -k * &a, d_y: -k * l, a, b_y: l.clone(), b_v: DMatrix::zeros(n2, n), d_v: DMatrix::zeros(m, n) }
    }

    /// The law of `file` at `rate_hz` (a plain LQR's velocities from
    /// `velocity`), refusing what `controller-proc` refuses: a delay that is
    /// not a whole number of ticks, a Kalman filter of another rate.
    pub fn of_file(file: &ControllerFile, rate_hz: f64, velocity: VelocitySource) -> Result<Self, SampledError> {
        let h = 1.0 / rate_hz;
        if let Some(pdp) = &file.pdp {
            let ticks = pdp.tau_s * rate_hz;
            let taps = ticks.round();
            if (ticks - taps).abs() > 1e-6 * ticks.max(1.0) || taps < 1.0 {
                return Err(SampledError::FractionalDelay { tau: pdp.tau_s, rate_hz });
            }
            return Ok(Self::pdp(&gain_matrix(&pdp.position_gain), &gain_matrix(&pdp.delayed_gain), taps as usize));
        }
        let lqr = file.lqr.as_ref().ok_or(SampledError::NoLaw)?;
        let k = gain_matrix(&lqr.state_gain);
        Ok(match (&lqr.filtered_derivative, &lqr.kalman, velocity) {
            (Some(f), _, _) => Self::lqr_filtered(&k, h, f.time_constant_s),
            (None, Some(kalman), _) => {
                if (kalman.rate_hz - rate_hz).abs() > 1e-9 * rate_hz {
                    return Err(SampledError::RateMismatch { designed_hz: kalman.rate_hz, rate_hz });
                }
                let (phi, gamma, l) =
                    (gain_matrix(&kalman.transition), gain_matrix(&kalman.input), gain_matrix(&kalman.gain));
                Self::lqg(&k, &phi, &gamma, &l)
            }
            (None, None, VelocitySource::Sensor) => Self::lqr_sensor(&k),
            (None, None, VelocitySource::Difference) => Self::lqr_difference(&k, h),
        })
    }

    /// States r.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Whether it reads the velocity sensor.
    pub fn reads_velocity(&self) -> bool {
        self.d_v.iter().chain(self.b_v.iter()).any(|v| *v != 0.0)
    }
}
