//! Membrane and bending patch tests on the distorted MacNeal–Harder patch (MacNeal &
//! Harder, "A proposed standard set of problems to test finite element accuracy",
//! FEAD 1 (1985) 3–20: 0.24 × 0.12 with four interior nodes), placed in a tilted
//! plane; quadrilaterals and the same patch split into triangles.
//!
//! The four corner nodes carry the exact field; the interior nodes are solved for.
//! A linear membrane field (with θz = ω) and a quadratic transverse field (constant
//! curvature, θ = ∇w) must be reproduced exactly, with exact constant N and M.

use crate::element_common::{place, steel, tilt};
use fem::element::{QuadBending, ShellOptions, ShellQuad, ShellStress, ShellTriangle};
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Rotation3, Vector3};

const XY: [[f64; 2]; 8] = [
    [0.0, 0.0],
    [0.24, 0.0],
    [0.24, 0.12],
    [0.0, 0.12],
    [0.04, 0.02],
    [0.18, 0.03],
    [0.16, 0.08],
    [0.08, 0.08],
];
const QUADS: [[usize; 4]; 5] = [
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
    [4, 5, 6, 7],
];
const T: f64 = 0.001;

fn triangles() -> Vec<[usize; 3]> {
    QUADS
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

/// Exact field: returns, per node, the global 6-vector, given the in-plane field
/// (u, v, w, θx, θy, θz) in the patch's plane coordinates.
fn global_field(r: &Rotation3<f64>, f: &dyn Fn(f64, f64) -> [f64; 6]) -> Vec<f64> {
    let mut out = Vec::new();
    for p in XY {
        let l = f(p[0], p[1]);
        let u = r * Vector3::new(l[0], l[1], l[2]);
        let th = r * Vector3::new(l[3], l[4], l[5]);
        out.extend_from_slice(&[u.x, u.y, u.z, th.x, th.y, th.z]);
    }
    out
}

fn solve_patch(k: &DMatrix<f64>, exact: &[f64]) -> Vec<f64> {
    // boundary nodes 0..4 prescribed, interior 4..8 free
    let free: Vec<usize> = (24..48).collect();
    let fixed: Vec<usize> = (0..24).collect();
    // Jacobi-scaled solve (S K S) y = S f, x = S y: the thin patch mixes membrane and
    // bending stiffnesses that differ by ~1e5.
    let s: Vec<f64> = free.iter().map(|&i| 1.0 / k[(i, i)].sqrt()).collect();
    let kff = DMatrix::from_fn(24, 24, |i, j| k[(free[i], free[j])] * s[i] * s[j]);
    let rhs = DVector::from_fn(24, |i, _| {
        -s[i]
            * fixed
                .iter()
                .map(|&j| k[(free[i], j)] * exact[j])
                .sum::<f64>()
    });
    let y = kff.lu().solve(&rhs).expect("patch stiffness is singular");
    let x = DVector::from_fn(24, |i, _| s[i] * y[i]);
    let mut u = exact.to_vec();
    for (i, &d) in free.iter().enumerate() {
        u[d] = x[i];
    }
    u
}

fn assemble<const D: usize>(mats: &[(Vec<usize>, nalgebra::SMatrix<f64, D, D>)]) -> DMatrix<f64> {
    let mut k = DMatrix::zeros(48, 48);
    for (nodes, ke) in mats {
        for (a, &na) in nodes.iter().enumerate() {
            for (b, &nb) in nodes.iter().enumerate() {
                for i in 0..6 {
                    for j in 0..6 {
                        k[(6 * na + i, 6 * nb + j)] += ke[(6 * a + i, 6 * b + j)];
                    }
                }
            }
        }
    }
    k
}

fn element_dofs(u: &[f64], nodes: &[usize]) -> Vec<f64> {
    nodes
        .iter()
        .flat_map(|&n| u[6 * n..6 * n + 6].to_vec())
        .collect()
}

/// Expresses a plane-coordinate symmetric tensor (xx, yy, xy) in an element's frame.
fn in_frame(r: &Rotation3<f64>, e1: Vector3<f64>, e2: Vector3<f64>, t: [f64; 3]) -> [f64; 3] {
    let a = r * Vector3::x();
    let b = r * Vector3::y();
    let g: Matrix3<f64> = a * a.transpose() * t[0]
        + b * b.transpose() * t[1]
        + (a * b.transpose() + b * a.transpose()) * t[2];
    [e1.dot(&(g * e1)), e2.dot(&(g * e2)), e1.dot(&(g * e2))]
}

fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * scale,
            "{what}[{i}]: {x} vs {y} (scale {scale})"
        );
    }
}

fn nodes_of(r: &Rotation3<f64>, ids: &[usize]) -> Vec<Point3<f64>> {
    ids.iter()
        .map(|&i| place(r, XY[i][0], XY[i][1], 0.0))
        .collect()
}

struct Case {
    field: fn(f64, f64) -> [f64; 6],
    n: [f64; 3],
    m: [f64; 3],
}

fn membrane_case() -> Case {
    // u = 1e-3 (2 + x + 0.4 y), v = 1e-3 (−1 + 0.3 x − 0.5 y): ε = 1e-3 (1, −0.5, 0.7),
    // ω = ½ (v,x − u,y) = −0.05e-3
    let sec = steel(T);
    let eps = nalgebra::Vector3::new(1e-3, -0.5e-3, 0.7e-3);
    let n = sec.membrane_rigidity() * eps;
    Case {
        field: |x, y| {
            [
                1e-3 * (2.0 + x + 0.4 * y),
                1e-3 * (-1.0 + 0.3 * x - 0.5 * y),
                0.0,
                0.0,
                0.0,
                0.5 * (0.3e-3 - 0.4e-3),
            ]
        },
        n: [n[0], n[1], n[2]],
        m: [0.0; 3],
    }
}

fn bending_case() -> Case {
    // w = 1e-3 (1 + 2x − y + 3x² + 1.5xy − 2y²): θx = w,y, θy = −w,x;
    // κ = (βx,x, βy,y, βx,y + βy,x) with β = −∇w: −1e-3 (6, −4, 3)
    let sec = steel(T);
    let kappa = nalgebra::Vector3::new(-6e-3, 4e-3, -3e-3);
    let m = sec.bending_rigidity() * kappa;
    Case {
        field: |x, y| {
            let wx = 1e-3 * (2.0 + 6.0 * x + 1.5 * y);
            let wy = 1e-3 * (-1.0 + 1.5 * x - 4.0 * y);
            let w = 1e-3 * (1.0 + 2.0 * x - y + 3.0 * x * x + 1.5 * x * y - 2.0 * y * y);
            [0.0, 0.0, w, wy, -wx, 0.0]
        },
        n: [0.0; 3],
        m: [m[0], m[1], m[2]],
    }
}

fn check_stress(
    s: &ShellStress,
    r: &Rotation3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    case: &Case,
) {
    let n = in_frame(r, e1, e2, case.n);
    let m = in_frame(r, e1, e2, case.m);
    let expect = ShellStress::from_resultants(n, m, T);
    let got = [
        s.top.sx,
        s.top.sy,
        s.top.txy,
        s.bottom.sx,
        s.bottom.sy,
        s.bottom.txy,
    ];
    let want = [
        expect.top.sx,
        expect.top.sy,
        expect.top.txy,
        expect.bottom.sx,
        expect.bottom.sy,
        expect.bottom.txy,
    ];
    // surface stresses (Pa) compare membrane and bending parts in one unit
    assert_close(&got, &want, 1e-8, "surface stress");
    assert!((s.top.von_mises - expect.top.von_mises).abs() <= 1e-8 * expect.top.von_mises);
}

fn run_quad_patch(case: &Case) {
    for quad_bending in [QuadBending::Dkq, QuadBending::DktPairAverage] {
        run_quad_patch_with(
            case,
            ShellOptions {
                quad_bending,
                ..Default::default()
            },
        );
    }
}

fn run_quad_patch_with(case: &Case, opts: ShellOptions) {
    let r = tilt();
    let exact = global_field(&r, &case.field);
    let elems: Vec<ShellQuad> = QUADS
        .iter()
        .map(|q| {
            let p = nodes_of(&r, q);
            ShellQuad::with_options([p[0], p[1], p[2], p[3]], steel(T), opts).unwrap()
        })
        .collect();
    let k = assemble(
        &QUADS
            .iter()
            .zip(&elems)
            .map(|(q, e)| (q.to_vec(), e.stiffness()))
            .collect::<Vec<_>>(),
    );
    let u = solve_patch(&k, &exact);
    assert_close(&u, &exact, 1e-9, "quad patch displacement");
    for (q, e) in QUADS.iter().zip(&elems) {
        let ue = nalgebra::SVector::<f64, 24>::from_column_slice(&element_dofs(&u, q));
        let f = e.frame();
        for s in std::iter::once(e.stress_at_centroid(&ue)).chain(e.stress_at_nodes(&ue)) {
            check_stress(&s, &r, f.axis(0), f.axis(1), case);
        }
    }
}

fn run_tri_patch(case: &Case) {
    let r = tilt();
    let exact = global_field(&r, &case.field);
    let tris = triangles();
    let elems: Vec<ShellTriangle> = tris
        .iter()
        .map(|t| {
            let p = nodes_of(&r, t);
            ShellTriangle::new([p[0], p[1], p[2]], steel(T)).unwrap()
        })
        .collect();
    let k = assemble(
        &tris
            .iter()
            .zip(&elems)
            .map(|(t, e)| (t.to_vec(), e.stiffness()))
            .collect::<Vec<_>>(),
    );
    let u = solve_patch(&k, &exact);
    assert_close(&u, &exact, 1e-9, "triangle patch displacement");
    for (t, e) in tris.iter().zip(&elems) {
        let ue = nalgebra::SVector::<f64, 18>::from_column_slice(&element_dofs(&u, t));
        let f = e.frame();
        for s in std::iter::once(e.stress_at_centroid(&ue)).chain(e.stress_at_nodes(&ue)) {
            check_stress(&s, &r, f.axis(0), f.axis(1), case);
        }
    }
}

#[test]
fn membrane_patch_test_quads() {
    run_quad_patch(&membrane_case());
}

#[test]
fn bending_patch_test_quads() {
    run_quad_patch(&bending_case());
}

#[test]
fn membrane_patch_test_triangles() {
    run_tri_patch(&membrane_case());
}

#[test]
fn bending_patch_test_triangles() {
    run_tri_patch(&bending_case());
}

#[test]
fn surface_stresses_follow_from_resultants() {
    let s = ShellStress::from_resultants([1000.0, -200.0, 50.0], [3.0, 1.0, -0.5], 0.002);
    // σ = N/t ± 6M/t²
    assert!((s.top.sx - (1000.0 / 0.002 + 6.0 * 3.0 / 4e-6)).abs() < 1e-6);
    assert!((s.bottom.sy - (-200.0 / 0.002 - 6.0 * 1.0 / 4e-6)).abs() < 1e-6);
    let (a, b, c) = (s.top.sx, s.top.sy, s.top.txy);
    assert!((s.top.von_mises - (a * a - a * b + b * b + 3.0 * c * c).sqrt()).abs() < 1e-6);
}
