//! Curved-shell check of the flat facet element (membrane–bending coupling through the
//! facet angles, drilling DOFs): the Scordelis–Lo roof (MacNeal & Harder 1985, test 5;
//! Belytschko et al. 1985). Cylindrical roof R = 25, L = 50, half-angle 40°, t = 0.25,
//! E = 4.32e8, ν = 0, self-weight 90 per unit area, rigid diaphragms at the curved ends.
//! Reference vertical displacement at the mid-span of the free edge: 0.3024.

use fem::element::{Material, QuadBending, ShellOptions, ShellQuad, ShellSection, ShellTriangle};
use nalgebra::{DMatrix, DVector, Point3};

fn roof(n: usize, triangles: bool, bending: QuadBending) -> f64 {
    let (r, half_l, phi_max) = (25.0, 25.0, 40f64.to_radians());
    let sec = ShellSection::new(
        0.25,
        Material {
            youngs_modulus: 4.32e8,
            poisson_ratio: 0.0,
            density: 1.0,
        },
    );
    let opts = ShellOptions {
        quad_bending: bending,
        ..Default::default()
    };
    let nn = n + 1;
    // quarter model: x ∈ [0, L/2] (x = 0 diaphragm, x = L/2 symmetry),
    // φ ∈ [0, 40°] (φ = 0 crown symmetry, φ = 40° free edge)
    let id = |i: usize, j: usize| j * nn + i;
    let pos = |k: usize| {
        let (i, j) = (k % nn, k / nn);
        let x = half_l * i as f64 / n as f64;
        let phi = phi_max * j as f64 / n as f64;
        Point3::new(x, r * phi.sin(), r * phi.cos())
    };
    let nd = 6 * nn * nn;
    let mut k = DMatrix::<f64>::zeros(nd, nd);
    let mut f = DVector::<f64>::zeros(nd);
    let mut add = |nodes: &[usize], ke: &dyn Fn(usize, usize) -> f64, area: f64| {
        for (a, &na) in nodes.iter().enumerate() {
            for (b, &nb) in nodes.iter().enumerate() {
                for p in 0..6 {
                    for q in 0..6 {
                        k[(6 * na + p, 6 * nb + q)] += ke(6 * a + p, 6 * b + q);
                    }
                }
            }
            // self-weight, lumped to the nodes
            f[6 * na + 2] -= 90.0 * area / nodes.len() as f64;
        }
    };
    for j in 0..n {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            if triangles {
                for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                    let e = ShellTriangle::with_options(t.map(pos), sec, opts).unwrap();
                    let ke = e.stiffness();
                    add(&t, &|a, b| ke[(a, b)], e.area());
                }
            } else {
                let e = ShellQuad::with_options(q.map(pos), sec, opts).unwrap();
                let ke = e.stiffness();
                add(&q, &|a, b| ke[(a, b)], e.area());
            }
        }
    }
    let mut fixed = vec![false; nd];
    for kk in 0..nn * nn {
        let (i, j) = (kk % nn, kk / nn);
        let o = 6 * kk;
        if i == 0 {
            // diaphragm: uy = uz = 0 (and the rotation about the axis)
            fixed[o + 1] = true;
            fixed[o + 2] = true;
            fixed[o + 3] = true;
        }
        if i == n {
            // symmetry plane x = L/2
            fixed[o] = true;
            fixed[o + 4] = true;
            fixed[o + 5] = true;
        }
        if j == 0 {
            // symmetry plane y = 0
            fixed[o + 1] = true;
            fixed[o + 3] = true;
            fixed[o + 5] = true;
        }
    }
    let free: Vec<usize> = (0..nd).filter(|&d| !fixed[d]).collect();
    let s: Vec<f64> = free.iter().map(|&d| 1.0 / k[(d, d)].sqrt()).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |a, b| {
        k[(free[a], free[b])] * s[a] * s[b]
    });
    let ff = DVector::from_fn(free.len(), |a, _| f[free[a]] * s[a]);
    let y = kff
        .cholesky()
        .expect("roof stiffness must be positive definite")
        .solve(&ff);
    let tip = 6 * id(n, n) + 2;
    let a = free.iter().position(|&d| d == tip).unwrap();
    -y[a] * s[a]
}

#[test]
fn scordelis_lo_roof() {
    let reference = 0.3024;
    for (label, tri, bending) in [
        ("DKT-pair quads", false, QuadBending::DktPairAverage),
        ("DKQ quads", false, QuadBending::Dkq),
        ("triangles", true, QuadBending::DktPairAverage),
    ] {
        let w: Vec<f64> = [4, 8, 16].iter().map(|&n| roof(n, tri, bending)).collect();
        eprintln!(
            "Scordelis-Lo {label}: w/w_ref 4x4 {:.4}, 8x8 {:.4}, 16x16 {:.4}",
            w[0] / reference,
            w[1] / reference,
            w[2] / reference
        );
        assert!(
            (w[2] / reference - 1.0).abs() < 0.03,
            "{label}: 16x16 ratio {}",
            w[2] / reference
        );
        assert!(
            (w[2] - reference).abs() < (w[0] - reference).abs(),
            "{label}: no convergence"
        );
    }
}

/// Pinched hemisphere with an 18° hole (MacNeal & Harder 1985, test 6): R = 10,
/// t = 0.04, E = 6.825e7, ν = 0.3, two inward and two outward radial loads of 2 at the
/// equator; radial displacement under the load 0.094 (MacNeal–Harder reference; the
/// converged shell-theory value quoted by later authors is 0.0924). Quarter model with
/// symmetry planes x = 0 and y = 0; one uz fixed to remove the axial rigid motion.
fn hemisphere(n: usize, opts: ShellOptions, triangles: bool) -> f64 {
    let r = 10.0;
    let sec = ShellSection::new(
        0.04,
        Material {
            youngs_modulus: 6.825e7,
            poisson_ratio: 0.3,
            density: 1.0,
        },
    );
    let nn = n + 1;
    let id = |i: usize, j: usize| j * nn + i;
    // i: longitude θ ∈ [0, 90°], j: latitude φ ∈ [0, 72°]
    let pos = |k: usize| {
        let (i, j) = (k % nn, k / nn);
        let th = std::f64::consts::FRAC_PI_2 * i as f64 / n as f64;
        let ph = 72f64.to_radians() * j as f64 / n as f64;
        Point3::new(
            r * ph.cos() * th.cos(),
            r * ph.cos() * th.sin(),
            r * ph.sin(),
        )
    };
    let nd = 6 * nn * nn;
    let mut k = DMatrix::<f64>::zeros(nd, nd);
    for j in 0..n {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            let parts: Vec<(Vec<usize>, DMatrix<f64>)> = if triangles {
                [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                    .iter()
                    .map(|t| {
                        let ke = ShellTriangle::with_options(t.map(pos), sec, opts)
                            .unwrap()
                            .stiffness();
                        (t.to_vec(), DMatrix::from_fn(18, 18, |a, b| ke[(a, b)]))
                    })
                    .collect()
            } else {
                let ke = ShellQuad::with_options(q.map(pos), sec, opts)
                    .unwrap()
                    .stiffness();
                vec![(q.to_vec(), DMatrix::from_fn(24, 24, |a, b| ke[(a, b)]))]
            };
            for (ids, ke) in &parts {
                for (a, &na) in ids.iter().enumerate() {
                    for (b, &nb) in ids.iter().enumerate() {
                        for p in 0..6 {
                            for c in 0..6 {
                                k[(6 * na + p, 6 * nb + c)] += ke[(6 * a + p, 6 * b + c)];
                            }
                        }
                    }
                }
            }
        }
    }
    let mut f = DVector::<f64>::zeros(nd);
    f[6 * id(0, 0)] = 1.0; // +x at θ = 0 (half of 2 on the symmetry plane)
    f[6 * id(n, 0) + 1] = -1.0; // −y at θ = 90°
    let mut fixed = vec![false; nd];
    for kk in 0..nn * nn {
        let i = kk % nn;
        let o = 6 * kk;
        if i == 0 {
            // plane y = 0
            fixed[o + 1] = true;
            fixed[o + 3] = true;
            fixed[o + 5] = true;
        }
        if i == n {
            // plane x = 0
            fixed[o] = true;
            fixed[o + 4] = true;
            fixed[o + 5] = true;
        }
    }
    fixed[6 * id(0, n) + 2] = true;
    let free: Vec<usize> = (0..nd).filter(|&d| !fixed[d]).collect();
    let s: Vec<f64> = free.iter().map(|&d| 1.0 / k[(d, d)].sqrt()).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |a, b| {
        k[(free[a], free[b])] * s[a] * s[b]
    });
    let ff = DVector::from_fn(free.len(), |a, _| f[free[a]] * s[a]);
    let y = kff
        .cholesky()
        .expect("hemisphere stiffness must be positive definite")
        .solve(&ff);
    let d = 6 * id(0, 0);
    let a = free.iter().position(|&x| x == d).unwrap();
    y[a] * s[a]
}

#[test]
fn pinched_hemisphere() {
    let reference = 0.094;
    let dkq = ShellOptions {
        quad_bending: QuadBending::Dkq,
        ..Default::default()
    };
    let wd: Vec<f64> = [4, 8, 16]
        .iter()
        .map(|&n| hemisphere(n, dkq, false) / reference)
        .collect();
    let wt: Vec<f64> = [4, 8, 16]
        .iter()
        .map(|&n| hemisphere(n, ShellOptions::default(), true) / reference)
        .collect();
    eprintln!("Pinched hemisphere DKQ quads: {wd:.4?}; triangles: {wt:.4?}");
    // the Allman triangle locks on the curved facets (measured 0.87 at 16 × 16):
    // bounded here as a known weakness
    assert!(wt[2] > 0.8, "triangles 16x16 ratio {}", wt[2]);
    assert!((wd[2] - 1.0).abs() < 0.03, "DKQ 16x16 ratio {}", wd[2]);
    let w: Vec<f64> = [4, 8, 16]
        .iter()
        .map(|&n| hemisphere(n, ShellOptions::default(), false))
        .collect();
    eprintln!(
        "Pinched hemisphere: u/u_ref 4x4 {:.4}, 8x8 {:.4}, 16x16 {:.4}",
        w[0] / reference,
        w[1] / reference,
        w[2] / reference
    );
    assert!(w[1] / reference > 0.9, "8x8 ratio {}", w[1] / reference);
    assert!(
        (w[2] / reference - 1.0).abs() < 0.03,
        "16x16 ratio {}",
        w[2] / reference
    );
}
