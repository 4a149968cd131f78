//! The spectrum engine against the exact values of
//! `shared/reference/delay-systems-methods-and-oracles.md` (O1, O5a, O7, O8, O10).

use designer::spectrum::{C64, Dde, Spectrum, SpectrumOptions, roots_right_of, rightmost};
use nalgebra::{DMatrix, dmatrix};

fn scalar(a: f64, b: f64, tau: f64) -> Dde {
    Dde { a0: DMatrix::from_element(1, 1, a), delayed: vec![(tau, DMatrix::from_element(1, 1, b))] }
}

fn find(spectrum: &Spectrum, want: C64) -> (C64, usize) {
    let r = spectrum
        .roots
        .iter()
        .min_by(|x, y| (x.s - want).norm().total_cmp(&(y.s - want).norm()))
        .unwrap_or_else(|| panic!("no roots at all, wanted {want}"));
    (r.s, r.multiplicity)
}

fn assert_root(spectrum: &Spectrum, want: C64, tol: f64) {
    let (got, _) = find(spectrum, want);
    println!("root {want:.13} computed {got:.13}");
    assert!((got - want).norm() <= tol * (1.0 + want.norm()), "wanted {want}, nearest {got}");
}

#[test]
fn o1_lambert_w_roots_of_scalar_dde() {
    // (a, b, tau, W0 root, W1 root)
    let cases = [
        (0.0, -1.0, 1.0, (-0.3181315052047641, 1.337235701430689), (-2.062277729598284, 7.588631178472513)),
        (0.0, -1.0, std::f64::consts::PI, (0.159403834901978, 0.584717885864480), (-0.2890711546580765, 2.46280867757334)),
        (-1.0, -2.0, 1.0, (-0.0924843222914664, 1.997282691039464), (-1.363019832881977, 7.807518913600586)),
        (1.0, -2.0, 0.5, (-0.3258184862120253, 1.944957845411886), (-4.146935582757174, 15.04887678465118)),
        (0.5, -1.0, 1.0, (-0.1629092431060126, 0.9724789227059431), (-2.073467791378587, 7.524438392325591)),
    ];
    for (a, b, tau, w0, w1) in cases {
        let dde = scalar(a, b, tau);
        let s = roots_right_of(&dde, w1.0 - 0.01, &SpectrumOptions::default()).unwrap();
        assert!(s.resolved);
        assert_root(&s, C64::new(w0.0, w0.1), 1e-12);
        assert_root(&s, C64::new(w0.0, -w0.1), 1e-12);
        assert_root(&s, C64::new(w1.0, w1.1), 1e-12);
        assert!((s.abscissa() - w0.0).abs() < 1e-12, "W0 is rightmost");
        // Exactly the W0 pair and the W1 pair lie right of the line.
        assert_eq!(s.count_right_of(w1.0 - 0.01), 4, "{:?}", s.roots);
    }
    // Two real roots (W0 and W-1) for a = 0, b = -0.2, tau = 1.
    let s = rightmost(&scalar(0.0, -0.2, 1.0), 3.0, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(-0.259171101819074, 0.0), 1e-12);
    assert_root(&s, C64::new(-2.542641357773526, 0.0), 1e-12);
}

#[test]
fn o1_hopf_root_on_the_axis() {
    let s = rightmost(&scalar(0.0, -std::f64::consts::FRAC_PI_2, 1.0), 0.1, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(0.0, std::f64::consts::FRAC_PI_2), 1e-13);
}

#[test]
fn o5a_triple_root_of_the_optimal_pdp_mode() {
    // q'' + alpha q - beta q(t - tau) = 0 with alpha = 1/tau^2, beta = 2/(e tau^2):
    // a triple root at -1/tau; next roots (-4.8386020477829 +- 8.3668155066743i)/tau.
    for tau in [0.1, 1.0, 2.5] {
        let alpha = 1.0 / (tau * tau);
        let beta = 2.0 / (std::f64::consts::E * tau * tau);
        let dde = Dde {
            a0: dmatrix![0.0, 1.0; -alpha, 0.0],
            delayed: vec![(tau, dmatrix![0.0, 0.0; beta, 0.0])],
        };
        let s = rightmost(&dde, 4.0 / tau, &SpectrumOptions::default()).unwrap();
        let (triple, multiplicity) = find(&s, C64::new(-1.0 / tau, 0.0));
        println!("tau {tau}: triple root {triple:.15} (multiplicity {multiplicity}), published {}", -1.0 / tau);
        assert_eq!(multiplicity, 3);
        assert!((triple * tau + 1.0).norm() < 1e-10, "{triple}");
        assert_root(&s, C64::new(-4.8386020477829, 8.3668155066743) / tau, 1e-11);
        assert!((s.abscissa() * tau + 1.0).abs() < 1e-10);
    }
}

#[test]
fn o8_no_spurious_roots_for_a_long_delay() {
    // x' = -x + y(t - tau), y' = -y: the only root is -1 (double).
    for tau in [20.0, 50.0] {
        let dde = Dde { a0: dmatrix![-1.0, 0.0; 0.0, -1.0], delayed: vec![(tau, dmatrix![0.0, 1.0; 0.0, 0.0])] };
        // Right of -1.5 the disc bound grows like e^{1.5 tau}: the size limit is
        // reached, where plain collocation shows spurious pairs right of -1.
        let options = SpectrumOptions { max_matrix_size: 402, ..SpectrumOptions::default() };
        let s = rightmost(&dde, 0.5, &options).unwrap();
        println!("tau {tau}: {:?}", s.roots);
        assert_eq!(s.roots.len(), 1, "{:?}", s.roots);
        assert_eq!(s.roots[0].multiplicity, 2);
        assert!((s.roots[0].s + 1.0).norm() < 1e-10);
        let s = roots_right_of(&dde, -0.9, &options).unwrap();
        assert!(s.roots.is_empty(), "spurious roots reported: {:?}", s.roots);
    }
}

#[test]
fn o7_neuron_demo_with_two_delays() {
    // x' = -k x + beta x(t - tau_s) + [[0, a12],[0, 0]] x(t - tau2) + [[0, 0],[a21, 0]] x(t - tau1)
    let neuron = |a21: f64| Dde {
        a0: dmatrix![-0.5, 0.0; 0.0, -0.5],
        delayed: vec![
            (1.5, dmatrix![-1.0, 0.0; 0.0, -1.0]),
            (0.2, dmatrix![0.0, 1.0; a21, 0.0]),
        ],
    };
    let s = rightmost(&neuron(2.34), 1.0, &SpectrumOptions::default()).unwrap();
    for want in [C64::new(0.3088659978, 0.0), C64::new(-0.0971279524, 0.0), C64::new(-0.4558476549, 1.6884551234)] {
        assert_root(&s, want, 1e-9);
    }
    let s = rightmost(&neuron(0.5), 0.1, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(-0.0332771061, 0.8977591587), 1e-9);
    let s = rightmost(&neuron(0.807123224967979), 0.1, &SpectrumOptions::default()).unwrap();
    assert_root(&s, C64::new(0.0, 0.781965162120929), 1e-11);
}

#[test]
fn o10_tds_control_example_needs_adaptive_size() {
    let dde = Dde {
        a0: dmatrix![-1.0, 0.0, 0.0, 0.0; 0.0, 1.0, 0.0, 0.0; 0.0, 0.0, -10.0, -4.0; 0.0, 0.0, 4.0, -10.0],
        delayed: vec![(1.0, dmatrix![3.0, 3.0, 3.0, 3.0; 0.0, -1.5, 0.0, 0.0; 0.0, 0.0, 3.0, -5.0; 0.0, 5.0, 5.0, 5.0])],
    };
    let s = roots_right_of(&dde, -0.5, &SpectrumOptions::default()).unwrap();
    for want in [
        C64::new(0.617642467, 0.0),
        C64::new(0.272774828, 0.880380971),
        C64::new(-0.452716816, 6.881164585),
        C64::new(-0.453030981, 1.179697848),
        C64::new(-0.479923660, 4.819875556),
    ] {
        assert_root(&s, want, 1e-8);
    }
    assert!((s.abscissa() - 0.617642467).abs() < 1e-8);
    // The far root -2.4203 + 74.82i is right of -2.5: the size must adapt to reach it.
    let s = roots_right_of(&dde, -2.5, &SpectrumOptions::default()).unwrap();
    println!("N = {}, size {}", s.nodes, s.matrix_size);
    let (far, _) = find(&s, C64::new(-2.4203, 74.82));
    assert!((far - C64::new(-2.4203, 74.82)).norm() < 1e-2, "{far}");
}
