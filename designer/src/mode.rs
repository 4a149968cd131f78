//! One decoupled mode under PDP feedback (§3.1, Eqs. 6-11 and 16):
//!
//! `m y'' + c y' + k y = kp y(t) + kdp y(t - tau)`, whose characteristic
//! equation is `D(s) = m s^2 + c s + (k - kp) - kdp e^{-s tau} = 0`.

use std::f64::consts::PI;

use nalgebra::DMatrix;

use crate::closed_loop::DelayedSecondOrder;

use crate::spectrum::{Dde, Spectrum, SpectrumError, SpectrumOptions, rightmost, roots_right_of};

/// One mode with its PDP gains, in §3.1's convention `v = kp y + kdp y(t - tau)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalEquation {
    /// Modal mass m > 0.
    pub mass: f64,
    /// Modal damping c (0 for the paper's undamped systems).
    pub damping: f64,
    /// Modal stiffness k.
    pub stiffness: f64,
    /// Position gain kp.
    pub kp: f64,
    /// Delayed position gain kdp.
    pub kdp: f64,
    /// Delay tau > 0, s.
    pub tau: f64,
}

impl ModalEquation {
    /// Eq. (16) as a delayed second-order system.
    pub fn to_second_order(&self) -> DelayedSecondOrder {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        DelayedSecondOrder {
            mass: one(self.mass),
            damping: one(self.damping),
            stiffness: one(self.stiffness - self.kp),
            delayed_stiffness: one(-self.kdp),
            tau: self.tau,
        }
    }

    /// The first-order form of Eq. (16) (a mass must be non-zero).
    pub fn to_dde(&self) -> Dde {
        self.to_second_order()
            .to_dde()
            .unwrap_or_else(|_| Dde { a0: DMatrix::from_element(2, 2, f64::NAN), delayed: vec![] })
    }

    /// Lemma 1 (Eq. 11): asymptotic stability of the undamped mode in closed
    /// form. `None` for a damped mode, where the lemma does not apply.
    ///
    /// The paper states Eq. (11) "for any nonnegative integer j"; it must read
    /// "for some j": the stable set is a union of triangles, one per j
    /// (reference oracle O3), and no gains satisfy all j at once.
    pub fn lemma1_stable(&self) -> Option<bool> {
        if self.damping != 0.0 {
            return None;
        }
        let (a, b) = ((self.stiffness - self.kp) / self.mass, self.kdp / self.mass);
        if !(self.tau > 0.0) || a <= 0.0 {
            return Some(false);
        }
        let unit = PI * PI / (self.tau * self.tau);
        let last = (a / unit).sqrt().floor() as u64;
        Some((0..=last).any(|j| {
            let jf = j as f64;
            let signed = if j % 2 == 0 { b } else { -b };
            let room = (a - jf * jf * unit).min((jf + 1.0) * (jf + 1.0) * unit - a);
            room > signed && signed > 0.0
        }))
    }

    /// Every characteristic root with non-negative real part (exact count,
    /// independent of Lemma 1).
    pub fn unstable_roots(&self, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
        roots_right_of(&self.to_second_order(), 0.0, options)
    }

    /// The rightmost roots, within `window` of the spectral abscissa.
    pub fn rightmost(&self, window: f64, options: &SpectrumOptions) -> Result<Spectrum, SpectrumError> {
        rightmost(&self.to_second_order(), window, options)
    }
}

/// The gains with the fastest decay for one mode at a given delay, and the
/// decay rate they achieve.
///
/// Not in the paper, which reads gains off the chart of Fig. 1. Placing a
/// root of maximal multiplicity (three) makes it dominant (multiplicity-induced
/// dominancy; reference oracle O5a): `D = D' = D'' = 0` at `s0` gives
/// `s0 = -1/tau - c/(2m)`, `kdp = (2m/tau^2) e^{s0 tau}` and
/// `kp = k - m (2/tau^2 - s0^2 - (c/m) s0)`. With damping the problem is the
/// undamped one shifted by `-c/(2m)`, so the same design is optimal.
pub fn fastest_decay_gains(mass: f64, damping: f64, stiffness: f64, tau: f64) -> (f64, f64, f64) {
    let c = damping / mass;
    let s0 = -1.0 / tau - c / 2.0;
    let kdp = 2.0 * mass / (tau * tau) * (s0 * tau).exp();
    let kp = stiffness - mass * (2.0 / (tau * tau) - s0 * s0 - c * s0);
    (kp, kdp, s0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lemma1_matches_oracle_o3_example() {
        // O3: omega_i^2 = 1, kp = 2, kdp = 3 in q'' + (w^2 + kp + kdp) q - kdp q(t - tau) = 0,
        // first loss of stability at tau = pi/3 (crossing at 3i).
        let mode = |tau| ModalEquation { mass: 1.0, damping: 0.0, stiffness: 6.0, kp: 0.0, kdp: 3.0, tau };
        let edge = PI / 3.0;
        assert_eq!(mode(edge * 0.999).lemma1_stable(), Some(true));
        assert_eq!(mode(edge * 1.001).lemma1_stable(), Some(false));
        let opts = SpectrumOptions::default();
        assert_eq!(mode(edge * 0.999).unstable_roots(&opts).unwrap().count_right_of(0.0), 0);
        assert_eq!(mode(edge * 1.001).unstable_roots(&opts).unwrap().count_right_of(0.0), 2);
    }

    #[test]
    fn fastest_decay_places_a_triple_root() {
        for (m, c, k, tau) in [(1.0, 0.0, -23.7834, 0.1), (2.0, 0.7, 5.0, 0.3)] {
            let (kp, kdp, s0) = fastest_decay_gains(m, c, k, tau);
            let mode = ModalEquation { mass: m, damping: c, stiffness: k, kp, kdp, tau };
            let s = mode.rightmost(1.0 / tau, &SpectrumOptions::default()).unwrap();
            assert_eq!(s.roots[0].multiplicity, 3, "{:?}", s.roots);
            assert!((s.abscissa() - s0).abs() < 1e-9 * s0.abs(), "{} vs {s0}", s.abscissa());
        }
    }
}
