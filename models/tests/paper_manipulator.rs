//! §4.1, the two-link manipulator: the linearization of Eq. (48) and the modal
//! decoupling of Eqs. (49)-(50), from the plant file `plants/manipulator.toml`.

mod common;

use common::{assert_printed, assert_rel, load, params};
use nalgebra::{DMatrix, Matrix2};

#[test]
fn eq48_manipulator_linearization() {
    let (file, plant) = load("manipulator");
    let lin = plant.linearize();
    assert_eq!((lin.dof(), lin.inputs()), (2, 2));

    // The values of Eq. (48) with Table 1's parameters, as published to 8 digits.
    println!("Eq. (48), printed digits:");
    assert_printed("M11", lin.mass[(0, 0)], "0.03746269");
    assert_printed("M12", lin.mass[(0, 1)], "0.01842656");
    assert_printed("M21", lin.mass[(1, 0)], "0.01842656");
    assert_printed("M22", lin.mass[(1, 1)], "0.03386502");
    assert_printed("K11", lin.stiffness[(0, 0)], "-2.0162373");
    assert_printed("K22", lin.stiffness[(1, 1)], "-0.9761094");

    // Eq. (48) in closed form.
    let p = params(&file);
    let (m1, m2, m3, g) = (p.link1_mass, p.link2_mass, p.lump_mass, p.gravity);
    let (l1, l2) = (p.link1_length / 2.0, p.link2_length / 2.0);
    let m =
        [[4.0 * (m1 + 3.0 * m2 + 3.0 * m3) * l1 * l1, 6.0 * m2 * l1 * l2], [6.0 * m2 * l1 * l2, 4.0 * m2 * l2 * l2]];
    let k = [-3.0 * (m1 + 2.0 * m2 + 2.0 * m3) * l1 * g, -3.0 * m2 * l2 * g];
    println!("Eq. (48), closed form:");
    for (i, row) in m.iter().enumerate() {
        for (j, want) in row.iter().enumerate() {
            assert_rel(&format!("M{}{}", i + 1, j + 1), lin.mass[(i, j)], *want, 1e-9);
        }
        assert_rel(&format!("K{0}{0}", i + 1), lin.stiffness[(i, i)], k[i], 1e-9);
    }
    let off = lin.stiffness[(0, 1)].abs().max(lin.stiffness[(1, 0)].abs());
    assert!(off <= 1e-12 * k[1].abs(), "K off-diagonal {off}");
    assert!(lin.damping.amax() <= 1e-12, "C = {}", lin.damping);
    assert_eq!(lin.input, DMatrix::identity(2, 2));
}

#[test]
fn eq49_eq50_modal_decoupling() {
    let (_, plant) = load("manipulator");
    let lin = plant.linearize();
    let m = Matrix2::from_iterator(lin.mass.iter().copied());
    let k = Matrix2::from_iterator(lin.stiffness.iter().copied());
    // Eq. (50): x1'' - 23.7834 x1 = v1, x2'' - 89.0607 x2 = v2, i.e. the
    // eigenvalues of -M⁻¹K.
    let a = -m.try_inverse().expect("M is invertible") * k;
    let (tr, det) = (a.trace(), a.determinant());
    let d = (tr * tr / 4.0 - det).sqrt();
    println!("Eq. (50) modal stiffnesses:");
    assert_printed("lambda1", tr / 2.0 - d, "23.7834");
    assert_printed("lambda2", tr / 2.0 + d, "89.0607");
    // Eq. (49): the published T (4 decimals) is mass-normalized, Tᵀ M T = I and
    // Tᵀ K T = -diag(23.7834, 89.0607), to the precision of its digits.
    let t = Matrix2::new(-1.6775, -5.7995, -4.3073, 4.6655);
    let tm = t.transpose() * m * t;
    let tk = t.transpose() * k * t;
    println!("Eq. (49): Tᵀ M T = {tm}Tᵀ K T = {tk}");
    assert!((tm - Matrix2::identity()).amax() < 1e-4, "Tᵀ M T = {tm}");
    assert!((tk - Matrix2::new(-23.7834, 0.0, 0.0, -89.0607)).amax() < 1e-2, "Tᵀ K T = {tk}");
}
