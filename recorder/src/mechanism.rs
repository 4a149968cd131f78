//! The 2-D drawing of the paper's two-link mechanisms: link 1 from its pivot,
//! link 2 from the elbow, angles from the upright vertical, positive when a
//! link leans towards -x (the models' convention). The pendulum is drawn in
//! its cart's frame (the cart's position is not a state of the model; it is
//! plotted as a series). Screen y grows downwards, so heights are negated.

use wire::{ModelSpec, PlantFile};

/// Which mechanism, with its link lengths (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mechanism {
    /// The manipulator on a fixed base (§4.1).
    Manipulator {
        /// L1.
        link1: f64,
        /// L2.
        link2: f64,
    },
    /// The double inverted pendulum on a cart (§4.2).
    DipCart {
        /// L1.
        link1: f64,
        /// L2.
        link2: f64,
    },
}

/// A drawing: the links' polyline (pivot, elbow, tip) and, on a cart, the
/// cart's box (centre, size).
#[derive(Debug, Clone, PartialEq)]
pub struct Drawing {
    /// Pivot, elbow, tip, in screen coordinates (y down), m.
    pub links: [[f32; 2]; 3],
    /// The cart's box, if any: centre and size, m.
    pub cart: Option<([f32; 2], [f32; 2])>,
}

impl Mechanism {
    /// The mechanism of a plant file; `None` for a linear plant.
    pub fn of(file: &PlantFile) -> Option<Self> {
        match &file.model {
            Some(ModelSpec::Manipulator(p)) => Some(Self::Manipulator { link1: p.link1_length, link2: p.link2_length }),
            Some(ModelSpec::DipCart(p)) => Some(Self::DipCart { link1: p.link1_length, link2: p.link2_length }),
            None => None,
        }
    }

    /// The drawing at angles `(theta1, theta2)`.
    pub fn draw(&self, theta1: f64, theta2: f64) -> Drawing {
        let (l1, l2, cart) = match *self {
            Self::Manipulator { link1, link2 } => (link1, link2, None),
            Self::DipCart { link1, link2 } => {
                let w = 0.3 * (link1 + link2);
                (link1, link2, Some(([0.0, (0.25 * w) as f32], [w as f32, (0.5 * w) as f32])))
            }
        };
        let elbow = [-l1 * theta1.sin(), l1 * theta1.cos()];
        let tip = [elbow[0] - l2 * theta2.sin(), elbow[1] + l2 * theta2.cos()];
        let screen = |p: [f64; 2]| [p[0] as f32, -p[1] as f32];
        Drawing { links: [[0.0, 0.0], screen(elbow), screen(tip)], cart }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_is_vertical_and_positive_angles_lean_to_minus_x() {
        let m = Mechanism::DipCart { link1: 0.2, link2: 0.5 };
        let up = m.draw(0.0, 0.0);
        assert_eq!(up.links, [[0.0, 0.0], [0.0, -0.2], [0.0, -0.7]]);
        let lean = m.draw(std::f64::consts::FRAC_PI_2, 0.0);
        // Link 1 horizontal towards -x, link 2 upright from the elbow.
        assert!((lean.links[1][0] + 0.2).abs() < 1e-7 && lean.links[1][1].abs() < 1e-7);
        assert!((lean.links[2][1] + 0.5).abs() < 1e-7);
        assert!(up.cart.is_some() && Mechanism::Manipulator { link1: 1.0, link2: 1.0 }.draw(0.0, 0.0).cart.is_none());
    }

    /// The links keep their lengths at any angles.
    #[test]
    fn links_keep_their_lengths() {
        let m = Mechanism::Manipulator { link1: 0.185, link2: 0.51 };
        let d = m.draw(0.7, -1.9);
        let len = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        assert!((len(d.links[0], d.links[1]) - 0.185).abs() < 1e-6);
        assert!((len(d.links[1], d.links[2]) - 0.51).abs() < 1e-6);
    }
}
