//! The paper's two-link mechanisms (Liu & Hu 2008, §4.1 Eqs. 45-46 and §4.2
//! Eq. 54), derived from their Lagrangian: [`TwoLink`].

use wire::TwoLinkParams;

/// One of the paper's two-link mechanisms (§4.1, §4.2), with its
/// coefficients precomputed from Table 1's physical parameters.
///
/// Link 1 is a uniform rod of mass `m1` and length `L1 = 2 l1`, pivoted at its
/// base, carrying the lump mass `m3` at its far end (the elbow), where link 2,
/// a uniform rod of mass `m2` and length `L2 = 2 l2`, is pinned. `θ1`, `θ2` are
/// absolute angles from the upright vertical, positive when a link leans
/// towards `-x`. Both mechanisms obey
///
/// ```text
/// M(θ) θ'' + p(θ, θ') = B(θ) u        (Eqs. 45, 54)
/// ```
///
/// with the same `M` and `p`; they differ in `B` only: the manipulator is
/// driven by the torques at both joints (`B = I`), the double inverted
/// pendulum by the acceleration `ẍ` of the cart it stands on (`B(θ)` of
/// [`TwoLink::cart_input`]).
///
/// **Scaling.** As in the paper, the equations are three times the physical
/// ones: `M`, `p`, `B`, the energy and the manipulator's torques all carry the
/// factor 3 (the cart acceleration `ẍ` itself is physical). This keeps the
/// paper's numbers (Eqs. 48, 50, 56, 62-63) reproducible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLink {
    params: TwoLinkParams,
    /// `M11 = 4 (m1 + 3 m2 + 3 m3) l1²` (Eq. 46).
    m11: f64,
    /// `6 m2 l1 l2`: `M12 = M21 = 6 m2 l1 l2 cos(θ1 - θ2)` and the Coriolis
    /// coefficient of `p` (Eq. 46, corrected).
    m12: f64,
    /// `M22 = 4 m2 l2²` (Eq. 46).
    m22: f64,
    /// `3 (m1 + 2 m2 + 2 m3) l1`: first moment of link 1 and what it carries.
    s1: f64,
    /// `3 m2 l2`: first moment of link 2 about the elbow.
    s2: f64,
    /// g.
    g: f64,
}

impl TwoLink {
    /// Precomputes the coefficients of Eq. (46) from Table 1's parameters.
    ///
    /// The parameters are those of a validated plant file (positive masses
    /// and lengths); with them `det M(θ) ≥ 4 m2 l1² l2² (4 m1 + 3 m2 + 12 m3) > 0`
    /// for every θ.
    pub fn new(params: TwoLinkParams) -> Self {
        let TwoLinkParams { link1_mass: m1, link2_mass: m2, lump_mass: m3, gravity: g, .. } = params;
        let l1 = params.link1_length / 2.0;
        let l2 = params.link2_length / 2.0;
        Self {
            params,
            m11: 4.0 * (m1 + 3.0 * m2 + 3.0 * m3) * l1 * l1,
            m12: 6.0 * m2 * l1 * l2,
            m22: 4.0 * m2 * l2 * l2,
            s1: 3.0 * (m1 + 2.0 * m2 + 2.0 * m3) * l1,
            s2: 3.0 * m2 * l2,
            g,
        }
    }

    /// The physical parameters (Table 1) this mechanism was built from.
    pub fn params(&self) -> &TwoLinkParams {
        &self.params
    }

    /// The inertia matrix of Eq. (46), times 3:
    ///
    /// ```text
    /// M(θ) = [ 4 (m1 + 3 m2 + 3 m3) l1²      6 m2 l1 l2 cos(θ1 - θ2) ]
    ///        [ 6 m2 l1 l2 cos(θ1 - θ2)      4 m2 l2²                ]
    /// ```
    pub fn mass_matrix(&self, q: [f64; 2]) -> [[f64; 2]; 2] {
        let c = self.m12 * (q[0] - q[1]).cos();
        [[self.m11, c], [c, self.m22]]
    }

    /// The Coriolis, centrifugal and gravity terms `p(θ, θ')` of Eq. (46), times 3:
    ///
    /// ```text
    /// p = [  6 m2 l1 l2 θ2'² sin(θ1 - θ2) - 3 (m1 + 2 m2 + 2 m3) l1 g sin θ1 ]
    ///     [ -6 m2 l1 l2 θ1'² sin(θ1 - θ2) - 3 m2 l2 g sin θ2                 ]
    /// ```
    ///
    /// **Correction of Eq. (46).** As printed, the paper's first row has
    /// `6 m2 l1 θ2'²` (missing `l2`) and its second row `-6 m2 l2 θ1'²` (missing
    /// `l1`). The Lagrangian gives both Coriolis coefficients equal to the
    /// off-diagonal inertia coefficient `6 m2 l1 l2`, and only then is the energy
    /// [`TwoLink::energy`] conserved in free motion (tested in `tests/energy.rs`,
    /// which also shows the printed version failing that test).
    pub fn bias(&self, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let s12 = (q[0] - q[1]).sin();
        [
            self.m12 * qd[1] * qd[1] * s12 - self.s1 * self.g * q[0].sin(),
            -self.m12 * qd[0] * qd[0] * s12 - self.s2 * self.g * q[1].sin(),
        ]
    }

    /// The input matrix `B(θ)` of the double inverted pendulum on a cart
    /// (Eq. 54), times 3; the input is the cart's acceleration `ẍ` (physical,
    /// not scaled):
    ///
    /// ```text
    /// B(θ) = 3 [ (m1 + 2 m2 + 2 m3) l1 cos θ1 ]
    ///          [ m2 l2 cos θ2                 ]
    /// ```
    ///
    /// It is the generalized force of the inertial force `-m ẍ` on each mass
    /// in the cart's frame. With angles positive when a link leans towards
    /// `-x`, an acceleration towards `+x` tips the links towards `-x`, so `B` is
    /// positive near upright, as the paper's `B̃_uu` of Eq. (56) is.
    pub fn cart_input(&self, q: [f64; 2]) -> [f64; 2] {
        [self.s1 * q[0].cos(), self.s2 * q[1].cos()]
    }

    /// Solves `M(θ) θ'' = rhs` in closed form (Cramer's rule on the 2x2 of
    /// Eq. 46); allocation-free.
    pub fn solve_mass(&self, q: [f64; 2], rhs: [f64; 2]) -> [f64; 2] {
        let [[a, b], [_, d]] = self.mass_matrix(q);
        let det = a * d - b * b;
        [(d * rhs[0] - b * rhs[1]) / det, (a * rhs[1] - b * rhs[0]) / det]
    }

    /// Kinetic energy `T = ½ θ'ᵀ M(θ) θ'`, times 3 (consistent with Eq. 46).
    pub fn kinetic_energy(&self, q: [f64; 2], qd: [f64; 2]) -> f64 {
        let [[a, b], [_, d]] = self.mass_matrix(q);
        0.5 * (a * qd[0] * qd[0] + 2.0 * b * qd[0] * qd[1] + d * qd[1] * qd[1])
    }

    /// Potential energy `V = 3 g [ (m1 + 2 m2 + 2 m3) l1 cos θ1 + m2 l2 cos θ2 ]`
    /// (times 3; its gradient is the gravity part of `p` in Eq. 46, and its
    /// Hessian at θ = 0 is `K_uu` of Eq. 48).
    pub fn potential_energy(&self, q: [f64; 2]) -> f64 {
        self.g * (self.s1 * q[0].cos() + self.s2 * q[1].cos())
    }

    /// Total energy `T + V`, times 3. Conserved in free motion (`u = 0`).
    pub fn energy(&self, q: [f64; 2], qd: [f64; 2]) -> f64 {
        self.kinetic_energy(q, qd) + self.potential_energy(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table1() -> TwoLinkParams {
        TwoLinkParams {
            link1_mass: 0.035,
            link2_mass: 0.1302,
            lump_mass: 0.223,
            link1_length: 0.185,
            link2_length: 0.51,
            gravity: 9.8,
        }
    }

    #[test]
    fn det_m_matches_closed_form_at_upright() {
        let p = table1();
        let (l1, l2) = (p.link1_length / 2.0, p.link2_length / 2.0);
        let [[a, b], [_, d]] = TwoLink::new(p).mass_matrix([0.0, 0.0]);
        let want =
            4.0 * p.link2_mass * l1 * l1 * l2 * l2 * (4.0 * p.link1_mass + 3.0 * p.link2_mass + 12.0 * p.lump_mass);
        assert!(((a * d - b * b) - want).abs() < 1e-14 * want);
    }

    #[test]
    fn gravity_part_of_bias_is_gradient_of_potential() {
        let m = TwoLink::new(table1());
        let q = [0.7, -1.3];
        let h = 1e-5;
        let p = m.bias(q, [0.0, 0.0]);
        for i in 0..2 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let dv = (m.potential_energy(qp) - m.potential_energy(qm)) / (2.0 * h);
            assert!((p[i] - dv).abs() < 1e-8, "row {i}: p = {}, dV = {dv}", p[i]);
        }
    }
}
