//! Invariants of single elements: rigid-body modes, zero-energy mode count, symmetry,
//! exact mass, frame, warping and input errors.

use crate::element_common::{place, rigid_modes, scaled_eigenvalues, steel, tilt, zero_count};
use fem::element::{ElementError, MassKind, QuadBending, ShellOptions, ShellQuad, ShellTriangle};

const BENDINGS: [QuadBending; 2] = [QuadBending::Dkq, QuadBending::DktPairAverage];
use nalgebra::{DMatrix, Point3, SMatrix};

/// A distorted quadrilateral in the plane, then tilted; `h` is its warping height.
fn quad_nodes(h: f64) -> [Point3<f64>; 4] {
    let r = tilt();
    [
        place(&r, 0.0, 0.0, h),
        place(&r, 0.062, 0.008, -h),
        place(&r, 0.055, 0.047, h),
        place(&r, -0.006, 0.04, -h),
    ]
}

fn tri_nodes() -> [Point3<f64>; 3] {
    let r = tilt();
    [
        place(&r, 0.0, 0.0, 0.0),
        place(&r, 0.05, 0.01, 0.0),
        place(&r, 0.012, 0.043, 0.0),
    ]
}

fn dense<const D: usize>(m: &SMatrix<f64, D, D>) -> DMatrix<f64> {
    DMatrix::from_fn(D, D, |i, j| m[(i, j)])
}

fn assert_rigid_zero<const D: usize>(k: &SMatrix<f64, D, D>, nodes: &[Point3<f64>]) {
    let c = Point3::from(
        nodes
            .iter()
            .map(|p| p.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / nodes.len() as f64,
    );
    let c = c + nalgebra::Vector3::new(0.11, -0.05, 0.07); // axis off the element
    for (m, r) in rigid_modes(nodes, &c).into_iter().enumerate() {
        let r = SMatrix::<f64, D, 1>::from_column_slice(&r);
        let f = k * r;
        let rel = f.norm() / (k.norm() * r.norm());
        assert!(rel < 1e-12, "rigid mode {m}: |K r| / (|K| |r|) = {rel:e}");
    }
}

fn assert_symmetric<const D: usize>(a: &SMatrix<f64, D, D>, what: &str) {
    let asym = (a - a.transpose()).norm() / a.norm();
    assert!(asym < 1e-14, "{what} asymmetry {asym:e}");
}

#[test]
fn quad_rigid_body_motions_give_zero_force() {
    for &h in &[0.0, 0.002] {
        for &t in &[0.7e-3, 5e-3] {
            for quad_bending in BENDINGS {
                let nodes = quad_nodes(h);
                let opts = ShellOptions {
                    quad_bending,
                    ..Default::default()
                };
                let q = ShellQuad::with_options(nodes, steel(t), opts).unwrap();
                assert_rigid_zero(&q.stiffness(), &nodes);
            }
        }
    }
}

#[test]
fn triangle_rigid_body_motions_give_zero_force() {
    let nodes = tri_nodes();
    for &t in &[0.7e-3, 5e-3] {
        let e = ShellTriangle::new(nodes, steel(t)).unwrap();
        assert_rigid_zero(&e.stiffness(), &nodes);
    }
}

#[test]
fn quad_has_exactly_six_zero_eigenvalues() {
    // flat, mildly and strongly warped; thin and thick; two drilling penalties
    for &h in &[0.0, 0.001, 0.006] {
        for &t in &[0.7e-3, 5e-3] {
            for (&gamma, quad_bending) in [1.0, 1e-3].iter().flat_map(|g| BENDINGS.map(|b| (g, b)))
            {
                let opts = ShellOptions {
                    drilling_penalty: gamma,
                    quad_bending,
                    ..Default::default()
                };
                let q = ShellQuad::with_options(quad_nodes(h), steel(t), opts).unwrap();
                let ev = scaled_eigenvalues(&dense(&q.stiffness()));
                let (n, gap) = zero_count(&ev, 1e-9);
                assert_eq!(
                    n,
                    6,
                    "h={h} t={t} gamma={gamma}: eigenvalues {:?}",
                    &ev[..8]
                );
                assert!(gap > 1e-7, "h={h} t={t} gamma={gamma}: gap {gap:e}");
                assert!(ev[0] > -1e-10, "negative eigenvalue {}", ev[0]);
            }
        }
    }
}

#[test]
fn rectangle_and_parallelogram_have_six_zero_eigenvalues() {
    let p = |x: f64, y: f64| Point3::new(x, y, 0.0);
    for nodes in [
        [p(0.0, 0.0), p(2.0, 0.0), p(2.0, 1.0), p(0.0, 1.0)],
        [p(0.0, 0.0), p(1.0, 0.0), p(1.5, 0.8), p(0.5, 0.8)],
    ] {
        for quad_bending in BENDINGS {
            let opts = ShellOptions {
                quad_bending,
                ..Default::default()
            };
            let q = ShellQuad::with_options(nodes, steel(0.05), opts).unwrap();
            let ev = scaled_eigenvalues(&dense(&q.stiffness()));
            let (n, gap) = zero_count(&ev, 1e-9);
            assert_eq!(n, 6, "eigenvalues {:?}", &ev[..8]);
            assert!(gap > 1e-6);
        }
    }
}

#[test]
fn triangle_has_exactly_six_zero_eigenvalues() {
    for &t in &[0.7e-3, 5e-3] {
        let e = ShellTriangle::new(tri_nodes(), steel(t)).unwrap();
        let ev = scaled_eigenvalues(&dense(&e.stiffness()));
        let (n, gap) = zero_count(&ev, 1e-9);
        assert_eq!(n, 6, "t={t}: eigenvalues {:?}", &ev[..8]);
        assert!(gap > 1e-7, "gap {gap:e}");
    }
}

#[test]
fn global_matrices_are_the_transformed_local_ones() {
    // K = Tᵀ K_local T with the public transformation (rotation + warping links)
    for h in [0.0, 0.003] {
        let q = ShellQuad::new(quad_nodes(h), steel(1e-3)).unwrap();
        let t = q.transformation();
        let k = t.transpose() * q.local_stiffness() * t;
        assert!((k - q.stiffness()).norm() < 1e-12 * k.norm());
    }
    let e = ShellTriangle::new(tri_nodes(), steel(1e-3)).unwrap();
    let t = e.transformation();
    let k = t.transpose() * e.local_stiffness() * t;
    assert!((k - e.stiffness()).norm() < 1e-12 * k.norm());
}

#[test]
fn stiffness_and_mass_are_symmetric() {
    let q = ShellQuad::new(quad_nodes(0.002), steel(1e-3)).unwrap();
    assert_symmetric(&q.stiffness(), "quad K");
    assert_symmetric(&q.mass(MassKind::Consistent), "quad M");
    let e = ShellTriangle::new(tri_nodes(), steel(1e-3)).unwrap();
    assert_symmetric(&e.stiffness(), "tri K");
    assert_symmetric(&e.mass(MassKind::Consistent), "tri M");
}

/// Total translational mass in each global direction: rᵀ M r = ρ t A.
fn check_mass<const D: usize>(m: &SMatrix<f64, D, D>, nodes: &[Point3<f64>], expect: f64) {
    let modes = rigid_modes(nodes, &Point3::origin());
    for (k, r) in modes.iter().take(3).enumerate() {
        let r = SMatrix::<f64, D, 1>::from_column_slice(r);
        let mass = (r.transpose() * m * r)[0];
        assert!(
            ((mass - expect) / expect).abs() < 1e-13,
            "direction {k}: {mass} vs {expect}"
        );
        // no coupling between translations
        for (l, s) in modes.iter().take(3).enumerate() {
            if l != k {
                let s = SMatrix::<f64, D, 1>::from_column_slice(s);
                let c = (s.transpose() * m * r)[0];
                assert!(c.abs() < 1e-13 * expect, "coupling {k}-{l}: {c}");
            }
        }
    }
}

#[test]
fn total_translational_mass_is_exact() {
    for &h in &[0.0, 0.002] {
        let nodes = quad_nodes(h);
        let t = 0.8e-3;
        let q = ShellQuad::new(nodes, steel(t)).unwrap();
        let expect = 7800.0 * t * q.area();
        check_mass(&q.mass(MassKind::Consistent), &nodes, expect);
        check_mass(&q.mass(MassKind::Lumped), &nodes, expect);
    }
    // the projected area of a flat quad is its polygon area (shoelace, in plane coords)
    let xy = [[0.0, 0.0], [0.062, 0.008], [0.055, 0.047], [-0.006, 0.04]];
    let shoelace: f64 = 0.5
        * (0..4)
            .map(|i| xy[i][0] * xy[(i + 1) % 4][1] - xy[(i + 1) % 4][0] * xy[i][1])
            .sum::<f64>();
    let q = ShellQuad::new(quad_nodes(0.0), steel(1e-3)).unwrap();
    assert!((q.area() - shoelace).abs() < 1e-15);

    let nodes = tri_nodes();
    let e = ShellTriangle::new(nodes, steel(1e-3)).unwrap();
    let area = 0.5 * (0.05 * 0.043 - 0.012 * 0.01);
    assert!((e.area() - area).abs() < 1e-16);
    check_mass(&e.mass(MassKind::Consistent), &nodes, 7800.0 * 1e-3 * area);
    check_mass(&e.mass(MassKind::Lumped), &nodes, 7800.0 * 1e-3 * area);
}

#[test]
fn rotary_inertia_of_rigid_rotation_about_in_plane_axis() {
    // Rigid rotation about the local x-axis through the centroid of a flat rectangle
    // a × b: kinetic energy 2T/ω² = ρ t a b (b²/12) + ρ (t³/12) a b (exact fields).
    let (a, b, t, rho) = (0.3, 0.2, 0.01, 7800.0);
    let p = |x: f64, y: f64| Point3::new(x, y, 0.0);
    let nodes = [
        p(-a / 2.0, -b / 2.0),
        p(a / 2.0, -b / 2.0),
        p(a / 2.0, b / 2.0),
        p(-a / 2.0, b / 2.0),
    ];
    let q = ShellQuad::new(nodes, steel(t)).unwrap();
    let r = SMatrix::<f64, 24, 1>::from_column_slice(&rigid_modes(&nodes, &Point3::origin())[3]);
    let i = (r.transpose() * q.mass(MassKind::Consistent) * r)[0];
    let expect = rho * t * a * b * b * b / 12.0 + rho * t.powi(3) / 12.0 * a * b;
    assert!(((i - expect) / expect).abs() < 1e-12, "{i} vs {expect}");
}

#[test]
fn mass_matrices_are_positive_definite() {
    let q = ShellQuad::new(quad_nodes(0.001), steel(1e-3)).unwrap();
    for kind in [MassKind::Consistent, MassKind::Lumped] {
        let ev = scaled_eigenvalues(&dense(&q.mass(kind)));
        assert!(ev[0] > 1e-6, "{kind:?}: min scaled eigenvalue {}", ev[0]);
    }
    let e = ShellTriangle::new(tri_nodes(), steel(1e-3)).unwrap();
    let ev = scaled_eigenvalues(&dense(&e.mass(MassKind::Consistent)));
    assert!(ev[0] > 1e-6, "tri: min scaled eigenvalue {}", ev[0]);
}

#[test]
fn lumped_mass_is_diagonal_in_the_global_frame() {
    let q = ShellQuad::new(quad_nodes(0.002), steel(1e-3)).unwrap();
    let m = q.mass(MassKind::Lumped);
    for i in 0..24 {
        for j in 0..24 {
            if i != j {
                assert_eq!(m[(i, j)], 0.0);
            }
        }
    }
}

#[test]
fn local_frame_and_warping() {
    let h = 0.002;
    let nodes = quad_nodes(h);
    let q = ShellQuad::new(nodes, steel(1e-3)).unwrap();
    let f = q.frame();
    let r = f.rotation;
    assert!((r * r.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-14);
    assert!((r.determinant() - 1.0).abs() < 1e-14);
    // normal ⟂ both diagonals
    let e3 = f.axis(2);
    assert!((nodes[2] - nodes[0]).dot(&e3).abs() < 1e-15);
    assert!((nodes[3] - nodes[1]).dot(&e3).abs() < 1e-15);
    // e1 along side 1→2 projected
    let s = (nodes[1] - nodes[0]).normalize();
    assert!(f.axis(0).dot(&s) > 0.99);
    assert!(f.axis(1).dot(&s).abs() < 1e-14);
    // The tilted construction puts the nodes at ±h from the plane of (x, y); the mean
    // plane of the diagonals may differ slightly, so compare against the projection.
    let w = q.warping();
    let exact: f64 = (0..4).map(|i| f.to_local(&nodes[i]).z.abs()).sum::<f64>() / 4.0;
    assert!((w.height - exact).abs() < 1e-15);
    assert!((w.area_factor - 2.0 * w.height / q.area().sqrt()).abs() < 1e-15);
    assert!((w.thickness_factor - 2.0 * w.height / 1e-3).abs() < 1e-12);
    assert_eq!(w.factor(), w.area_factor.max(w.thickness_factor));
    let flat = ShellQuad::new(quad_nodes(0.0), steel(1e-3)).unwrap();
    assert!(flat.warping().height < 1e-16);
}

#[test]
fn bad_input_is_rejected_with_clear_errors() {
    let p = |x: f64, y: f64| Point3::new(x, y, 0.0);
    let sq = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
    assert!(matches!(
        ShellQuad::new(sq, steel(0.0)),
        Err(ElementError::NonPositiveThickness { .. })
    ));
    assert!(matches!(
        ShellQuad::new(sq, steel(-1e-3)),
        Err(ElementError::NonPositiveThickness { .. })
    ));
    let mut bad = steel(1e-3);
    bad.material.poisson_ratio = 0.5;
    assert!(matches!(
        ShellQuad::new(sq, bad),
        Err(ElementError::InvalidMaterial { .. })
    ));
    // re-entrant (arrowhead) quad: corner 3 is pushed inside
    let arrow = [p(0.0, 0.0), p(1.0, 0.0), p(0.3, 0.3), p(0.0, 1.0)];
    let err = ShellQuad::new(arrow, steel(1e-3)).unwrap_err();
    assert!(
        matches!(err, ElementError::NonConvexQuad { corner: 3, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("corner 3"));
    // collapsed side (two coincident nodes)
    let collapsed = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)];
    assert!(ShellQuad::new(collapsed, steel(1e-3)).is_err());
    // all collinear
    let line = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0), p(3.0, 0.0)];
    assert!(matches!(
        ShellQuad::new(line, steel(1e-3)),
        Err(ElementError::DegenerateGeometry { .. })
    ));
    let tri = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)];
    assert!(matches!(
        ShellTriangle::new(tri, steel(1e-3)),
        Err(ElementError::DegenerateGeometry { .. })
    ));
    let nan = [p(0.0, 0.0), p(f64::NAN, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
    assert!(ShellQuad::new(nan, steel(1e-3)).is_err());
    let opts = ShellOptions {
        drilling_penalty: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        ShellQuad::with_options(sq, steel(1e-3), opts),
        Err(ElementError::InvalidOption { .. })
    ));
}

/// Free meshes: a warped hyperbolic-paraboloid patch of quads, and a folded (90°) strip
/// of quads and triangles: the assembled stiffness has exactly six zero eigenvalues (no
/// spurious mechanism from the drilling DOFs where the elements meet at an angle).
#[test]
fn free_meshes_have_exactly_six_zero_eigenvalues() {
    let n = 3;
    let id = |i: usize, j: usize| j * (n + 1) + i;
    type Mesh = (Vec<Point3<f64>>, Vec<Vec<usize>>);
    let mut meshes: Vec<Mesh> = Vec::new();
    // hypar z = 0.3 x y on [0, 0.3]² (every quad warped)
    let pts: Vec<Point3<f64>> = (0..(n + 1) * (n + 1))
        .map(|k| {
            let (x, y) = ((k % (n + 1)) as f64 * 0.1, (k / (n + 1)) as f64 * 0.1);
            Point3::new(x, y, 3.0 * x * y)
        })
        .collect();
    let quads: Vec<Vec<usize>> = (0..n)
        .flat_map(|j| {
            (0..n).map(move |i| vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)])
        })
        .collect();
    meshes.push((pts, quads));
    // folded strip: x in [0, 0.3], the y-direction folded up at y = 0.1 by 90°
    let pts: Vec<Point3<f64>> = (0..(n + 1) * (n + 1))
        .map(|k| {
            let (x, j) = ((k % (n + 1)) as f64 * 0.1, k / (n + 1));
            if j <= 1 {
                Point3::new(x, j as f64 * 0.1, 0.0)
            } else {
                Point3::new(x, 0.1, (j - 1) as f64 * 0.1)
            }
        })
        .collect();
    let mut elems: Vec<Vec<usize>> = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            if (i + j) % 2 == 0 {
                elems.push(q.to_vec());
            } else {
                elems.push(vec![q[0], q[1], q[2]]);
                elems.push(vec![q[0], q[2], q[3]]);
            }
        }
    }
    meshes.push((pts, elems));
    for (pts, elems) in &meshes {
        for quad_bending in BENDINGS {
            let opts = ShellOptions {
                quad_bending,
                ..Default::default()
            };
            let nd = 6 * pts.len();
            let mut k = DMatrix::<f64>::zeros(nd, nd);
            for e in elems {
                let (ke, nn): (DMatrix<f64>, usize) = if e.len() == 4 {
                    let q = ShellQuad::with_options(
                        [pts[e[0]], pts[e[1]], pts[e[2]], pts[e[3]]],
                        steel(1e-3),
                        opts,
                    )
                    .unwrap();
                    (dense(&q.stiffness()), 4)
                } else {
                    let t = ShellTriangle::with_options(
                        [pts[e[0]], pts[e[1]], pts[e[2]]],
                        steel(1e-3),
                        opts,
                    )
                    .unwrap();
                    (dense(&t.stiffness()), 3)
                };
                for a in 0..nn {
                    for b in 0..nn {
                        for r in 0..6 {
                            for c in 0..6 {
                                k[(6 * e[a] + r, 6 * e[b] + c)] += ke[(6 * a + r, 6 * b + c)];
                            }
                        }
                    }
                }
            }
            let ev = scaled_eigenvalues(&k);
            let (nz, gap) = zero_count(&ev, 1e-9);
            assert_eq!(nz, 6, "{quad_bending:?}: eigenvalues {:?}", &ev[..8]);
            assert!(gap > 1e-8, "{quad_bending:?}: gap {gap:e}");
        }
    }
}

/// Kernel cost (informational; run with --ignored --nocapture in release).
#[test]
#[ignore = "timing only"]
fn kernel_timing() {
    let nodes = quad_nodes(0.001);
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    let n = 20_000;
    for i in 0..n {
        let mut p = nodes;
        p[0].x += i as f64 * 1e-9;
        let q = ShellQuad::new(p, steel(1e-3)).unwrap();
        acc += q.stiffness()[(0, 0)];
    }
    let tk = t0.elapsed().as_secs_f64() / n as f64;
    let t0 = std::time::Instant::now();
    for i in 0..n {
        let mut p = nodes;
        p[0].x += i as f64 * 1e-9;
        let q = ShellQuad::new(p, steel(1e-3)).unwrap();
        acc += q.mass(MassKind::Consistent)[(0, 0)];
    }
    let tm = t0.elapsed().as_secs_f64() / n as f64;
    eprintln!(
        "quad: new+stiffness {:.1} us, new+consistent mass {:.1} us ({acc:e})",
        tk * 1e6,
        tm * 1e6
    );
}
