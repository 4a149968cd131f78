//! [`Plant`]: one type for every plant a plant file can describe, in the
//! common form `M(q) q'' + p(q, q') = B(q) u` (the paper's Eqs. 45 and 54;
//! Eq. 1 when linear).

use wire::{ModelSpec, PlantFile, TwoLinkParams};

use crate::{LinearModel, ModelError, TwoLink};

/// A plant `M(q) q'' + p(q, q') = B(q) u`.
///
/// Matrices are written into caller-provided slices, row-major, so that the
/// simulator's per-tick path allocates nothing.
#[derive(Debug, Clone, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "one Plant per program, built once; boxing would only add an indirection to every call"
)]
pub enum Plant {
    /// The two-link robotic manipulator under direct drive (§4.1, Eqs. 45-46):
    /// `B = I`, the inputs are the two joint torques (times 3).
    Manipulator(TwoLink),
    /// The double inverted pendulum on a cart (§4.2, Eq. 54): one input, the
    /// cart's acceleration `ẍ`, with `B(θ)` of [`TwoLink::cart_input`].
    DipCart(TwoLink),
    /// A linear plant `M q'' + C q' + K q = B u` (Eq. 1).
    Linear(LinearModel),
}

impl Plant {
    /// The plant a validated plant file describes.
    ///
    /// # Panics
    /// If the file was not validated (files from [`PlantFile::load`] and
    /// [`PlantFile::from_toml_str`] are) and [`Plant::try_from_file`] fails.
    pub fn from_file(file: &PlantFile) -> Plant {
        match Self::try_from_file(file) {
            Ok(plant) => plant,
            Err(e) => panic!("plant file {:?} was not validated: {e}", file.name),
        }
    }

    /// The plant a plant file describes, checking what [`PlantFile`]'s
    /// validation checks (for files built by hand).
    pub fn try_from_file(file: &PlantFile) -> Result<Plant, ModelError> {
        match (&file.model, &file.linear) {
            (Some(ModelSpec::Manipulator(p)), None) => Ok(Plant::Manipulator(two_link(p)?)),
            (Some(ModelSpec::DipCart(p)), None) => Ok(Plant::DipCart(two_link(p)?)),
            (None, Some(spec)) => LinearModel::from_spec(spec).map(Plant::Linear),
            _ => Err(ModelError::NotExactlyOneModel),
        }
    }

    /// Number of degrees of freedom n.
    pub fn dof(&self) -> usize {
        match self {
            Plant::Manipulator(_) | Plant::DipCart(_) => 2,
            Plant::Linear(l) => l.dof(),
        }
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        match self {
            Plant::Manipulator(_) => 2,
            Plant::DipCart(_) => 1,
            Plant::Linear(l) => l.inputs(),
        }
    }

    /// Names of the coordinates (`theta1`, `theta2` for the mechanisms).
    pub fn coordinates(&self) -> Vec<String> {
        match self {
            Plant::Manipulator(_) | Plant::DipCart(_) => vec!["theta1".into(), "theta2".into()],
            Plant::Linear(l) => l.coordinates().to_vec(),
        }
    }

    /// `M(q)`, row-major n x n into `out` (Eq. 46 for the mechanisms, times 3).
    ///
    /// # Panics
    /// If `q` is shorter than n or `out` than n².
    pub fn mass_matrix(&self, q: &[f64], out: &mut [f64]) {
        match self {
            Plant::Manipulator(m) | Plant::DipCart(m) => {
                let [[a, b], [c, d]] = m.mass_matrix(pair(q));
                out[..4].copy_from_slice(&[a, b, c, d]);
            }
            Plant::Linear(l) => row_major(l.mass(), out),
        }
    }

    /// `p(q, q')` of `M(q) q'' + p(q, q') = B(q) u` into `out` (Eq. 46
    /// corrected, see [`TwoLink::bias`]; `C q' + K q` when linear).
    ///
    /// # Panics
    /// If a slice is shorter than n.
    pub fn bias(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        match self {
            Plant::Manipulator(m) | Plant::DipCart(m) => {
                out[..2].copy_from_slice(&m.bias(pair(q), pair(qd)));
            }
            Plant::Linear(l) => l.bias(q, qd, out),
        }
    }

    /// `B(q)`, row-major n x m into `out` (`I` for the manipulator, Eq. 45;
    /// Eq. 54's `B(θ)` for the cart).
    ///
    /// # Panics
    /// If `q` is shorter than n or `out` than n m.
    pub fn input_matrix(&self, q: &[f64], out: &mut [f64]) {
        match self {
            Plant::Manipulator(_) => out[..4].copy_from_slice(&[1.0, 0.0, 0.0, 1.0]),
            Plant::DipCart(m) => out[..2].copy_from_slice(&m.cart_input(pair(q))),
            Plant::Linear(l) => row_major(l.input(), out),
        }
    }

    /// `q''` solving `M(q) q'' = B(q) u - p(q, q')`, with `u` held as given.
    /// Allocation-free: a closed-form 2x2 solve for the mechanisms, `M⁻¹`
    /// products precomputed at construction for linear plants.
    ///
    /// # Panics
    /// If `q`, `qd`, `qdd` are shorter than n or `u` than m.
    pub fn acceleration(&self, q: &[f64], qd: &[f64], u: &[f64], qdd: &mut [f64]) {
        match self {
            Plant::Manipulator(m) => {
                let (q, p) = (pair(q), m.bias(pair(q), pair(qd)));
                qdd[..2].copy_from_slice(&m.solve_mass(q, [u[0] - p[0], u[1] - p[1]]));
            }
            Plant::DipCart(m) => {
                let (q, p) = (pair(q), m.bias(pair(q), pair(qd)));
                let b = m.cart_input(q);
                qdd[..2].copy_from_slice(&m.solve_mass(q, [b[0] * u[0] - p[0], b[1] * u[0] - p[1]]));
            }
            Plant::Linear(l) => l.acceleration(q, qd, u, qdd),
        }
    }

    /// Total energy `T + V`: for the mechanisms times 3, like `M` (see
    /// [`TwoLink::energy`]); for linear plants `½ q'ᵀ M q' + ½ qᵀ K q`.
    /// Conserved in free, undamped motion.
    ///
    /// # Panics
    /// If a slice is shorter than n.
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        match self {
            Plant::Manipulator(m) | Plant::DipCart(m) => m.energy(pair(q), pair(qd)),
            Plant::Linear(l) => l.energy(q, qd),
        }
    }
}

fn pair(x: &[f64]) -> [f64; 2] {
    [x[0], x[1]]
}

/// Copies `m` into `out`, row-major; allocation-free.
fn row_major(m: &nalgebra::DMatrix<f64>, out: &mut [f64]) {
    let (r, c) = m.shape();
    for i in 0..r {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

/// Builds a mechanism from Table 1's parameters, checking them as a plant
/// file's validation does (lump mass may be zero).
fn two_link(p: &TwoLinkParams) -> Result<TwoLink, ModelError> {
    let fields = [
        ("link1_mass", p.link1_mass, false),
        ("link2_mass", p.link2_mass, false),
        ("lump_mass", p.lump_mass, true),
        ("link1_length", p.link1_length, false),
        ("link2_length", p.link2_length, false),
        ("gravity", p.gravity, false),
    ];
    for (field, value, zero_ok) in fields {
        if !value.is_finite() || value < 0.0 || (value == 0.0 && !zero_ok) {
            return Err(ModelError::BadParameter { field, value });
        }
    }
    Ok(TwoLink::new(*p))
}
