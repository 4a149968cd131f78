//! The spectrum engine on a large structure: a chain of unit masses and
//! springs under PDP feedback on one mass (a DDE of dimension 2n). The
//! shift-invert Krylov path against a dense eigensolve of the same
//! collocation matrix, both refined on the exact characteristic matrix.

use std::time::Instant;

use designer::closed_loop::DelayedSecondOrder;
use designer::spectrum::{Engine, Spectrum, SpectrumOptions, rightmost};
use nalgebra::DMatrix;

/// n unit masses, unit springs, both ends fixed, force on mass 1 under
/// `u = -0.5 q1 + 0.3 q1(t - 0.5)` (the benchmark's chain).
fn chain(n: usize) -> DelayedSecondOrder {
    let k = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 2.0,
        1 => -1.0,
        _ => 0.0,
    });
    let mut p = DMatrix::zeros(n, n);
    p[(0, 0)] = 0.5;
    let mut d = DMatrix::zeros(n, n);
    d[(0, 0)] = -0.3;
    DelayedSecondOrder {
        mass: DMatrix::identity(n, n),
        damping: DMatrix::zeros(n, n),
        stiffness: k + p,
        delayed_stiffness: d,
        tau: 0.5,
    }
}

fn timed(system: &DelayedSecondOrder, engine: Engine) -> Spectrum {
    let start = Instant::now();
    let s = rightmost(system, 0.1, &SpectrumOptions { engine, ..SpectrumOptions::default() }).expect("spectrum");
    let count: usize = s.roots.iter().map(|r| r.multiplicity).sum();
    println!(
        "{engine:?}: {count} roots, abscissa {:.6e}, N = {}, size {}, resolved {}, {:.3?}",
        s.abscissa(),
        s.nodes,
        s.matrix_size,
        s.resolved,
        start.elapsed()
    );
    s
}

#[test]
fn chain_krylov_agrees_with_a_dense_solve() {
    let system = chain(50);
    let krylov = timed(&system, Engine::Krylov);
    let dense = timed(&system, Engine::Dense);
    assert_eq!(krylov.roots.len(), 100);
    assert_eq!(dense.roots.len(), 100);
    let worst = krylov.roots.iter().zip(&dense.roots).map(|(a, b)| (a.s - b.s).norm()).fold(0.0, f64::max);
    println!("largest difference {worst:.2e}");
    assert!(worst < 1e-10);
}
