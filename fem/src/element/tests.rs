//! Unit tests of the private kernels (shape functions, quadrature).

use super::mass::{acm_functions, bernstein3, tri_bezier_map};
use super::quadrature::{GAUSS4, QUAD_NODES, TRI6};

#[test]
fn acm_functions_are_hermite_interpolants() {
    // values and (ξ, η) slopes at the nodes are Kronecker deltas
    let h = 1e-6;
    for (j, &[xj, ej]) in QUAD_NODES.iter().enumerate() {
        let f = acm_functions(xj, ej);
        let fx = acm_functions(xj + h, ej);
        let fxm = acm_functions(xj - h, ej);
        let fe = acm_functions(xj, ej + h);
        let fem = acm_functions(xj, ej - h);
        for i in 0..4 {
            for k in 0..3 {
                let val = f[i][k];
                let dxi = (fx[i][k] - fxm[i][k]) / (2.0 * h);
                let deta = (fe[i][k] - fem[i][k]) / (2.0 * h);
                let expect = |kk: usize| if i == j && k == kk { 1.0 } else { 0.0 };
                assert!(
                    (val - expect(0)).abs() < 1e-9,
                    "value N[{i}][{k}] at node {j}"
                );
                assert!(
                    (dxi - expect(1)).abs() < 1e-6,
                    "d/dxi N[{i}][{k}] at node {j}"
                );
                assert!(
                    (deta - expect(2)).abs() < 1e-6,
                    "d/deta N[{i}][{k}] at node {j}"
                );
            }
        }
    }
}

#[test]
fn reduced_cubic_reproduces_quadratics() {
    let xy = [[0.1, -0.2], [1.3, 0.1], [0.4, 0.9]];
    let (a, b, c, d, e, f) = (0.3, -1.2, 0.7, 2.1, -0.4, 0.9);
    let w = |x: f64, y: f64| a + b * x + c * y + d * x * x + e * x * y + f * y * y;
    let grad = |x: f64, y: f64| (b + 2.0 * d * x + e * y, c + e * x + 2.0 * f * y);
    let mut dofs = nalgebra::SVector::<f64, 9>::zeros();
    for i in 0..3 {
        let (gx, gy) = grad(xy[i][0], xy[i][1]);
        dofs[3 * i] = w(xy[i][0], xy[i][1]);
        dofs[3 * i + 1] = gy; // θx = w,y
        dofs[3 * i + 2] = -gx; // θy = −w,x
    }
    let ctrl = tri_bezier_map(&xy) * dofs;
    for l in [[0.2, 0.3, 0.5], [0.6, 0.1, 0.3], [1.0 / 3.0; 3]] {
        let bb = bernstein3(&l);
        let val: f64 = (0..10).map(|k| bb[k] * ctrl[k]).sum();
        let x = l[0] * xy[0][0] + l[1] * xy[1][0] + l[2] * xy[2][0];
        let y = l[0] * xy[0][1] + l[1] * xy[1][1] + l[2] * xy[2][1];
        assert!((val - w(x, y)).abs() < 1e-12, "{val} vs {}", w(x, y));
    }
}

#[test]
fn quadrature_rules_are_exact() {
    // Gauss 4: ∫ x^6 over [−1, 1] = 2/7
    let s: f64 = GAUSS4.iter().map(|(x, w)| w * x.powi(6)).sum();
    assert!((s - 2.0 / 7.0).abs() < 1e-14);
    // TRI6, degree 4: ∫ L1^2 L2^2 dA / A = 2·2!2!/6! = 8/720
    let s: f64 = TRI6
        .iter()
        .map(|(l, w)| w * l[0].powi(2) * l[1].powi(2))
        .sum();
    assert!((s - 8.0 / 720.0).abs() < 1e-12, "{s}");
    let s: f64 = TRI6.iter().map(|(l, w)| w * l[0].powi(4)).sum();
    assert!((s - 2.0 * 24.0 / 720.0).abs() < 1e-12, "{s}");
}

/// Regression: with 2 × 2 Gauss points the Allman-type quadrilateral membrane had a
/// fourth zero-energy mode (a θz hourglass θ = (1, −1, 1, −1) with a uniform stretch,
/// whose quadratic strain vanishes at the 2 × 2 points); found by counting the
/// eigenvalues of a free element. The hourglass stabilisation removes it.
#[test]
fn membrane_and_bending_parts_each_have_three_zero_modes() {
    for xy in [
        [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
        [[0.0, 0.0], [1.1, 0.1], [0.9, 0.8], [-0.1, 0.7]],
    ] {
        let sec = super::ShellSection::new(0.05, super::Material::steel_reference());
        let g = sec.material.shear_modulus() * 0.05;
        let (km, _) = super::membrane::quad_stiffness(&xy, &sec.membrane_rigidity(), g);
        let kb = super::plate::dkq_stiffness(&xy, &sec.bending_rigidity());
        for (name, k) in [("membrane", km), ("bending", kb)] {
            let d = nalgebra::DMatrix::from_fn(12, 12, |i, j| {
                k[(i, j)] / (k[(i, i)] * k[(j, j)]).sqrt()
            });
            let ev = d.symmetric_eigenvalues();
            let zeros = ev.iter().filter(|v| v.abs() < 1e-10).count();
            let min_nonzero = ev
                .iter()
                .filter(|v| v.abs() >= 1e-10)
                .fold(f64::INFINITY, |a, &b| a.min(b));
            assert_eq!(zeros, 3, "{name}: {ev:?}");
            assert!(min_nonzero > 1e-6, "{name}: {ev:?}");
        }
    }
}

#[test]
#[ignore = "timing only"]
fn kernel_piece_timing() {
    let xy = [[0.0, 0.0], [0.062, 0.008], [0.055, 0.047], [-0.006, 0.04]];
    let sec = super::ShellSection::new(1e-3, super::Material::steel_reference());
    let n = 20_000;
    let time = |name: &str, f: &dyn Fn(f64) -> f64| {
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            acc += f(i as f64 * 1e-12);
        }
        eprintln!(
            "{name}: {:.2} us ({acc:e})",
            t0.elapsed().as_secs_f64() / n as f64 * 1e6
        );
    };
    let dm = sec.membrane_rigidity();
    let db = sec.bending_rigidity();
    let pert = |e: f64| {
        let mut p = xy;
        p[0][0] += e;
        p
    };
    time("membrane", &|e| {
        super::membrane::quad_stiffness(&pert(e), &dm, 1e8).0[(0, 0)]
    });
    let j0 = super::membrane::centre_jacobian(&xy);
    time("membrane point x9", &|e| {
        let mut a = 0.0;
        for k in 0..9 {
            let p = super::membrane::quad_point(&pert(e), &j0, 0.1 * k as f64, -0.3);
            a += p.b.sum() + p.g.sum() + p.bw.sum() + p.gw.sum();
        }
        a
    });
    time("dkq", &|e| {
        super::plate::dkq_stiffness(&pert(e), &db)[(0, 0)]
    });
    time("dkt pair", &|e| {
        super::plate::dkt_pair_average_stiffness(&pert(e), &db)[(0, 0)]
    });
    time("mass", &|e| {
        super::mass::quad_consistent(&pert(e), 7800.0, 1e-3)[(0, 0)]
    });
    let k = super::mass::quad_consistent(&xy, 7800.0, 1e-3);
    let r = nalgebra::Matrix3::identity();
    time("to_global", &|e| {
        super::frame::to_global(&k, &r, Some(&[e, -e, e, -e]))[(0, 0)]
    });
}
