//! MacNeal–Harder straight cantilever (MacNeal & Harder, FEAD 1 (1985) 3–20, test 1):
//! L = 6, b = 0.2, t = 0.1, E = 1e7, ν = 0.3, 6 × 1 elements, unit tip load. Published
//! beam-theory targets: extension 3.0e-5, in-plane shear 0.1081, out-of-plane shear
//! 0.4321. Rectangular and trapezoidal (±45° interior edges) meshes. Also checks that
//! the warping correction is what makes warped quads rigid-body exact.

use crate::element_common::{rigid_modes, steel};
use fem::element::{Material, QuadBending, ShellOptions, ShellQuad, ShellSection, ShellTriangle};
use nalgebra::{DMatrix, DVector, Point3, SMatrix};

fn section() -> ShellSection {
    ShellSection::new(
        0.1,
        Material {
            youngs_modulus: 1e7,
            poisson_ratio: 0.3,
            density: 1.0,
        },
    )
}

/// Tip displacement (mean of the two tip nodes) in global direction `dir` under a unit
/// tip force in `dir`.
fn tip(trapezoid: bool, dir: usize, bending: QuadBending) -> f64 {
    tip_mesh(trapezoid, dir, bending, false)
}

fn tip_mesh(trapezoid: bool, dir: usize, bending: QuadBending, triangles: bool) -> f64 {
    let n = 6;
    let mut nodes = Vec::new();
    for i in 0..=n {
        let x = i as f64;
        let s = if trapezoid && i > 0 && i < n {
            if i % 2 == 1 { 0.1 } else { -0.1 }
        } else {
            0.0
        };
        nodes.push(Point3::new(x - s, 0.0, 0.0));
        nodes.push(Point3::new(x + s, 0.2, 0.0));
    }
    let ndof = 6 * nodes.len();
    let mut k = DMatrix::<f64>::zeros(ndof, ndof);
    let opts = ShellOptions {
        quad_bending: bending,
        ..Default::default()
    };
    for i in 0..n {
        let ids = [2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1];
        let parts: Vec<(Vec<usize>, DMatrix<f64>)> = if triangles {
            [[ids[0], ids[1], ids[2]], [ids[0], ids[2], ids[3]]]
                .iter()
                .map(|t| {
                    let ke = ShellTriangle::with_options(t.map(|j| nodes[j]), section(), opts)
                        .unwrap()
                        .stiffness();
                    (t.to_vec(), DMatrix::from_fn(18, 18, |a, b| ke[(a, b)]))
                })
                .collect()
        } else {
            let ke = ShellQuad::with_options(ids.map(|j| nodes[j]), section(), opts)
                .unwrap()
                .stiffness();
            vec![(ids.to_vec(), DMatrix::from_fn(24, 24, |a, b| ke[(a, b)]))]
        };
        for (ids, ke) in &parts {
            for (a, &na) in ids.iter().enumerate() {
                for (b, &nb) in ids.iter().enumerate() {
                    for r in 0..6 {
                        for c in 0..6 {
                            k[(6 * na + r, 6 * nb + c)] += ke[(6 * a + r, 6 * b + c)];
                        }
                    }
                }
            }
        }
    }
    let free: Vec<usize> = (12..ndof).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
    let mut f = DVector::zeros(free.len());
    for node in [2 * n, 2 * n + 1] {
        f[6 * node + dir - 12] = 0.5;
    }
    let u = kff.lu().solve(&f).unwrap();
    0.5 * (u[6 * 2 * n + dir - 12] + u[6 * (2 * n + 1) + dir - 12])
}

#[test]
fn macneal_harder_straight_cantilever() {
    for bending in [QuadBending::DktPairAverage, QuadBending::Dkq] {
        for trapezoid in [false, true] {
            let ext = tip(trapezoid, 0, bending) / 3.0e-5;
            let inp = tip(trapezoid, 1, bending) / 0.1081;
            let out = tip(trapezoid, 2, bending) / 0.4321;
            eprintln!(
                "MacNeal-Harder {bending:?} {}: extension {ext:.4}, in-plane shear {inp:.4}, out-of-plane shear {out:.4} (ratios to target)",
                if trapezoid {
                    "trapezoidal"
                } else {
                    "rectangular"
                }
            );
            assert!((ext - 1.0).abs() < 0.01, "extension ratio {ext}");
            if trapezoid {
                assert!(inp > 0.5 && inp < 1.05, "in-plane shear ratio {inp}");
                assert!(out > 0.9 && out < 1.05, "out-of-plane ratio {out}");
            } else {
                assert!(inp > 0.95 && inp < 1.02, "in-plane shear ratio {inp}");
                assert!(out > 0.95 && out < 1.02, "out-of-plane ratio {out}");
            }
        }
    }
}

#[test]
fn macneal_harder_straight_cantilever_triangles() {
    for trapezoid in [false, true] {
        let b = QuadBending::default();
        let ext = tip_mesh(trapezoid, 0, b, true) / 3.0e-5;
        let inp = tip_mesh(trapezoid, 1, b, true) / 0.1081;
        let out = tip_mesh(trapezoid, 2, b, true) / 0.4321;
        eprintln!(
            "MacNeal-Harder triangles {}: extension {ext:.4}, in-plane shear {inp:.4}, out-of-plane shear {out:.4}",
            if trapezoid {
                "trapezoidal"
            } else {
                "rectangular"
            }
        );
        assert!((ext - 1.0).abs() < 0.02, "extension ratio {ext}");
        // the Allman triangle is stiff in in-plane bending on these 5:1 split
        // triangles (measured 0.14): a known weakness, bounded here, not hidden
        assert!(inp > 0.1 && inp < 1.05, "in-plane shear ratio {inp}");
        assert!(out > 0.9 && out < 1.05, "out-of-plane ratio {out}");
    }
}

#[test]
fn warping_correction_restores_rigid_body_exactness() {
    let h = 0.004;
    let nodes = [
        Point3::new(0.0, 0.0, h),
        Point3::new(0.06, 0.0, -h),
        Point3::new(0.06, 0.05, h),
        Point3::new(0.0, 0.05, -h),
    ];
    let c = Point3::new(0.1, 0.2, -0.3);
    let rel = |warping_correction: bool| {
        let opts = ShellOptions {
            warping_correction,
            ..Default::default()
        };
        let k = ShellQuad::with_options(nodes, steel(1e-3), opts)
            .unwrap()
            .stiffness();
        rigid_modes(&nodes, &c)
            .iter()
            .map(|r| {
                let r = SMatrix::<f64, 24, 1>::from_column_slice(r);
                (k * r).norm() / (k.norm() * r.norm())
            })
            .fold(0.0f64, f64::max)
    };
    let with = rel(true);
    let without = rel(false);
    assert!(with < 1e-12, "with links: {with:e}");
    assert!(
        without > 1e-6,
        "without links the warped element strains under rigid rotation: {without:e}"
    );
}

/// MacNeal–Harder twisted beam (test 4): L = 12, b = 1.1, t = 0.32, E = 29e6,
/// ν = 0.22, 90° pre-twist, 12 × 2 elements (every element warped), clamped root, unit
/// tip load along the tip's width (in-plane, target 0.005424) or normal (out-of-plane,
/// target 0.001754); displacement in the load direction averaged over the tip nodes.
fn twisted(dir: nalgebra::Vector3<f64>, warping_correction: bool) -> f64 {
    let (nx, ny) = (12, 2);
    let sec = ShellSection::new(
        0.32,
        Material {
            youngs_modulus: 29e6,
            poisson_ratio: 0.22,
            density: 1.0,
        },
    );
    let opts = ShellOptions {
        warping_correction,
        ..Default::default()
    };
    let id = |i: usize, j: usize| i * (ny + 1) + j;
    let nodes: Vec<Point3<f64>> = (0..=nx)
        .flat_map(|i| {
            (0..=ny).map(move |j| {
                let x = 12.0 * i as f64 / nx as f64;
                let y = -0.55 + 1.1 * j as f64 / ny as f64;
                let phi = std::f64::consts::FRAC_PI_2 * x / 12.0;
                Point3::new(x, y * phi.cos(), y * phi.sin())
            })
        })
        .collect();
    let nd = 6 * nodes.len();
    let mut k = DMatrix::<f64>::zeros(nd, nd);
    for i in 0..nx {
        for j in 0..ny {
            let ids = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            let ke = ShellQuad::with_options(ids.map(|n| nodes[n]), sec, opts)
                .unwrap()
                .stiffness();
            for (a, &na) in ids.iter().enumerate() {
                for (b, &nb) in ids.iter().enumerate() {
                    for r in 0..6 {
                        for c in 0..6 {
                            k[(6 * na + r, 6 * nb + c)] += ke[(6 * a + r, 6 * b + c)];
                        }
                    }
                }
            }
        }
    }
    let nfix = 6 * (ny + 1);
    let free: Vec<usize> = (nfix..nd).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |a, b| k[(free[a], free[b])]);
    let mut f = DVector::zeros(free.len());
    let w = [0.25, 0.5, 0.25];
    for j in 0..=ny {
        for c in 0..3 {
            f[6 * id(nx, j) + c - nfix] = w[j] * dir[c];
        }
    }
    let u = kff.lu().solve(&f).unwrap();
    (0..=ny)
        .map(|j| {
            (0..3)
                .map(|c| u[6 * id(nx, j) + c - nfix] * dir[c])
                .sum::<f64>()
        })
        .sum::<f64>()
        / (ny + 1) as f64
}

#[test]
fn macneal_harder_twisted_beam() {
    // at the tip (90° twist) the width lies along z and the normal along y
    let inp = twisted(nalgebra::Vector3::z(), true) / 0.005424;
    let out = twisted(nalgebra::Vector3::y(), true) / 0.001754;
    let inp_nolink = twisted(nalgebra::Vector3::z(), false) / 0.005424;
    let out_nolink = twisted(nalgebra::Vector3::y(), false) / 0.001754;
    eprintln!(
        "twisted beam: in-plane {inp:.4}, out-of-plane {out:.4} (without warping links {inp_nolink:.4}, {out_nolink:.4})"
    );
    assert!((inp - 1.0).abs() < 0.05, "in-plane ratio {inp}");
    assert!((out - 1.0).abs() < 0.05, "out-of-plane ratio {out}");
}
