//! Element mass matrices in the local frame (24 × 24 for quadrilaterals, 18 × 18 for
//! triangles; per node `u, v, w, θx, θy, θz`).
//!
//! # Consistent mass
//!
//! `M = ∫ ρ t (u² + v² + w²) dA + ∫ ρ t³/12 (βx² + βy²) dA + drilling term`:
//!
//! - in-plane `u, v`: bilinear (quadrilateral) or linear (triangle) interpolation;
//! - transverse `w`: a cubic field whose trace on every edge is the Hermite cubic that
//!   DKQ/DKT assume, so mass and stiffness see the same edge kinematics:
//!   on the quadrilateral the 12-term Adini–Clough–Melosh (ACM) functions in (ξ, η)
//!   with the nodal slopes `(w,ξ, w,η)ᵢ = Jᵢ (w,x, w,y)ᵢ` (Jᵢ the Jacobian at node i;
//!   for a rectangle this is exactly the ACM element, Adini & Clough 1961, Melosh
//!   1963):
//!   ```text
//!   N_w,i = ⅛ (1+ξ₀)(1+η₀)(2+ξ₀+η₀−ξ²−η²)
//!   N_ξ,i = ⅛ ξᵢ (1+ξ₀)²(ξ₀−1)(1+η₀),   N_η,i = ⅛ ηᵢ (1+η₀)²(η₀−1)(1+ξ₀)
//!   ```
//!   (ξ₀ = ξξᵢ, η₀ = ηηᵢ), integrated with 4 × 4 Gauss points (exact on a
//!   parallelogram); on the triangle the reduced cubic in Bernstein–Bézier form
//!   (control points `cᵢ = wᵢ`, `cᵢⱼ = wᵢ + ⅓ ∇wᵢ·(xⱼ − xᵢ)`,
//!   `c₁₁₁ = ¼ Σ cᵢⱼ − ⅙ Σ cᵢ`, which keeps quadratic precision), integrated exactly
//!   with `∫ L₁ᵃ L₂ᵇ L₃ᶜ dA = 2A a! b! c! / (a+b+c+2)!`;
//! - rotary inertia ρ t³/12 with the discrete-Kirchhoff rotation field β (`H` of DKQ on
//!   quadrilaterals, whichever bending option is chosen; of DKT on triangles);
//! - drilling rotation θz: no continuum counterpart; it gets the same per-area rotary
//!   inertia ρ t³/12 with the in-plane interpolation, so M is positive definite (its
//!   effect on the low modes is of order t²/L²).
//!
//! Every field reproduces a constant, so a rigid translation has kinetic energy
//! `½ ρ t A v²` exactly: the total translational mass is ρ·t·A (A the projected area).
//!
//! # Lumped mass
//!
//! Nodal area lumping (the row sums of the bilinear/linear consistent mass, which are
//! positive for convex elements): node i gets `ρ t Aᵢ` in u, v, w and `ρ t³/12 Aᵢ` in
//! θx, θy, θz with `Aᵢ = ∫ Nᵢ dA`. The rotational part is isotropic, so the lumped
//! matrix stays diagonal in the global frame.

use nalgebra::SMatrix;

use super::plate::{dkq_beta, dkt_point, kirchhoff_edges};
use super::quadrature::{GAUSS4, QUAD_NODES, TRI6, bilinear, quad_jacobian, tri_gradients};

/// ACM functions at (ξ, η): per node `[N_w, N_ξ, N_η]`.
pub(crate) fn acm_functions(xi: f64, eta: f64) -> [[f64; 3]; 4] {
    let mut out = [[0.0; 3]; 4];
    for i in 0..4 {
        let [xi_i, eta_i] = QUAD_NODES[i];
        let x0 = xi * xi_i;
        let e0 = eta * eta_i;
        out[i] = [
            0.125 * (1.0 + x0) * (1.0 + e0) * (2.0 + x0 + e0 - xi * xi - eta * eta),
            0.125 * xi_i * (1.0 + x0).powi(2) * (x0 - 1.0) * (1.0 + e0),
            0.125 * eta_i * (1.0 + e0).powi(2) * (e0 - 1.0) * (1.0 + x0),
        ];
    }
    out
}

/// Jacobians of the bilinear map at the four nodes.
fn nodal_jacobians(xy: &[[f64; 2]; 4]) -> [[[f64; 2]; 2]; 4] {
    std::array::from_fn(|i| {
        let [xi_i, eta_i] = QUAD_NODES[i];
        let (_, dxi, deta) = bilinear(xi_i, eta_i);
        quad_jacobian(xy, &dxi, &deta).j
    })
}

/// Row vector `w = n · d` (per node `w, θx, θy`) of the ACM-type transverse field, with
/// the nodal Jacobians `jn`.
fn quad_w_row(jn: &[[[f64; 2]; 2]; 4], xi: f64, eta: f64) -> SMatrix<f64, 1, 12> {
    let f = acm_functions(xi, eta);
    let mut row = SMatrix::<f64, 1, 12>::zeros();
    for i in 0..4 {
        let j = jn[i];
        // (w,ξ, w,η) = J (w,x, w,y), with w,x = −θy and w,y = θx.
        // w-coefficient of θx: N_ξ y_ξ + N_η y_η; of θy: −(N_ξ x_ξ + N_η x_η).
        row[3 * i] = f[i][0];
        row[3 * i + 1] = f[i][1] * j[0][1] + f[i][2] * j[1][1];
        row[3 * i + 2] = -(f[i][1] * j[0][0] + f[i][2] * j[1][0]);
    }
    row
}

const U: [usize; 3] = [0, 1, 5]; // in-plane u, v, and drilling θz slots
const B: [usize; 3] = [2, 3, 4]; // bending w, θx, θy slots

/// Consistent local mass of the quadrilateral.
pub(crate) fn quad_consistent(xy: &[[f64; 2]; 4], rho: f64, t: f64) -> SMatrix<f64, 24, 24> {
    let edges = kirchhoff_edges(xy);
    let jn = nodal_jacobians(xy);
    let rot = rho * t.powi(3) / 12.0;
    let mut mb = SMatrix::<f64, 12, 12>::zeros();
    let mut mn = SMatrix::<f64, 4, 4>::zeros(); // ∫ Nᵢ Nⱼ dA
    for &(xi, wx) in &GAUSS4 {
        for &(eta, we) in &GAUSS4 {
            let (n, dxi, deta) = bilinear(xi, eta);
            let det = quad_jacobian(xy, &dxi, &deta).det;
            let w = wx * we * det;
            let nw = quad_w_row(&jn, xi, eta);
            let h = dkq_beta(&edges, xi, eta);
            mb.gemm_tr(rho * t * w, &nw, &nw, 1.0);
            mb.gemm_tr(rot * w, &h, &h, 1.0);
            for a in 0..4 {
                for b in 0..4 {
                    mn[(a, b)] += n[a] * n[b] * w;
                }
            }
        }
    }
    assemble_local::<4, 24, 12>(&mb, &mn, rho * t, rot)
}

fn assemble_local<const N: usize, const D: usize, const DB: usize>(
    mb: &SMatrix<f64, DB, DB>,
    mn: &SMatrix<f64, N, N>,
    m_trans: f64,
    m_rot: f64,
) -> SMatrix<f64, D, D> {
    let mut m = SMatrix::<f64, D, D>::zeros();
    for a in 0..N {
        for b in 0..N {
            for c in 0..3 {
                for d in 0..3 {
                    m[(6 * a + B[c], 6 * b + B[d])] = mb[(3 * a + c, 3 * b + d)];
                }
            }
            let v = mn[(a, b)];
            m[(6 * a + U[0], 6 * b + U[0])] = m_trans * v;
            m[(6 * a + U[1], 6 * b + U[1])] = m_trans * v;
            m[(6 * a + U[2], 6 * b + U[2])] = m_rot * v;
        }
    }
    (m + m.transpose()) * 0.5
}

/// Nodal areas `Aᵢ = ∫ Nᵢ dA` of the bilinear quadrilateral.
pub(crate) fn quad_nodal_areas(xy: &[[f64; 2]; 4]) -> [f64; 4] {
    let mut a = [0.0; 4];
    for &(xi, wx) in &super::quadrature::GAUSS2 {
        for &(eta, we) in &super::quadrature::GAUSS2 {
            let (n, dxi, deta) = bilinear(xi, eta);
            let det = quad_jacobian(xy, &dxi, &deta).det;
            for i in 0..4 {
                a[i] += n[i] * wx * we * det;
            }
        }
    }
    a
}

/// Diagonal lumped mass from nodal areas.
pub(crate) fn lumped<const N: usize, const D: usize>(
    areas: &[f64; N],
    rho: f64,
    t: f64,
) -> SMatrix<f64, D, D> {
    let mut m = SMatrix::<f64, D, D>::zeros();
    let rot = rho * t.powi(3) / 12.0;
    for i in 0..N {
        for c in 0..3 {
            m[(6 * i + c, 6 * i + c)] = rho * t * areas[i];
            m[(6 * i + 3 + c, 6 * i + 3 + c)] = rot * areas[i];
        }
    }
    m
}

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

/// Multi-indices of the cubic Bernstein basis on the triangle: vertices (0..3),
/// edge points `cᵢⱼ` near i on edge i–j (3..9: 12, 21, 23, 32, 31, 13), centre (9).
const BEZIER: [[usize; 3]; 10] = [
    [3, 0, 0],
    [0, 3, 0],
    [0, 0, 3],
    [2, 1, 0],
    [1, 2, 0],
    [0, 2, 1],
    [0, 1, 2],
    [1, 0, 2],
    [2, 0, 1],
    [1, 1, 1],
];
/// (i, j) of the edge control points 3..9.
const BEZIER_EDGE: [(usize, usize); 6] = [(0, 1), (1, 0), (1, 2), (2, 1), (2, 0), (0, 2)];

/// 10 × 9 map from `(w, θx, θy)` per node to the Bézier control points of the reduced
/// cubic.
pub(crate) fn tri_bezier_map(xy: &[[f64; 2]; 3]) -> SMatrix<f64, 10, 9> {
    let mut c = SMatrix::<f64, 10, 9>::zeros();
    for i in 0..3 {
        c[(i, 3 * i)] = 1.0;
    }
    for (e, &(i, j)) in BEZIER_EDGE.iter().enumerate() {
        let dx = xy[j][0] - xy[i][0];
        let dy = xy[j][1] - xy[i][1];
        // cᵢⱼ = wᵢ + ⅓ (w,x dx + w,y dy),  w,x = −θy, w,y = θx
        c[(3 + e, 3 * i)] = 1.0;
        c[(3 + e, 3 * i + 1)] = dy / 3.0;
        c[(3 + e, 3 * i + 2)] = -dx / 3.0;
    }
    for col in 0..9 {
        let edge_sum: f64 = (3..9).map(|r| c[(r, col)]).sum();
        let vert_sum: f64 = (0..3).map(|r| c[(r, col)]).sum();
        c[(9, col)] = 0.25 * edge_sum - vert_sum / 6.0;
    }
    c
}

/// Value of the cubic Bernstein basis functions at area coordinates `l`.
#[cfg(test)]
pub(crate) fn bernstein3(l: &[f64; 3]) -> [f64; 10] {
    let mut b = [0.0; 10];
    for (k, a) in BEZIER.iter().enumerate() {
        let coef = 6.0 / (factorial(a[0]) * factorial(a[1]) * factorial(a[2]));
        b[k] = coef * l[0].powi(a[0] as i32) * l[1].powi(a[1] as i32) * l[2].powi(a[2] as i32);
    }
    b
}

/// Consistent local mass of the triangle.
pub(crate) fn tri_consistent(xy: &[[f64; 2]; 3], rho: f64, t: f64) -> SMatrix<f64, 18, 18> {
    let (_, area) = tri_gradients(xy);
    let rot = rho * t.powi(3) / 12.0;
    // Gram matrix of the Bernstein basis, exact.
    let mut g = SMatrix::<f64, 10, 10>::zeros();
    for (p, a) in BEZIER.iter().enumerate() {
        for (q, b) in BEZIER.iter().enumerate() {
            let ca = 6.0 / (factorial(a[0]) * factorial(a[1]) * factorial(a[2]));
            let cb = 6.0 / (factorial(b[0]) * factorial(b[1]) * factorial(b[2]));
            let num = factorial(a[0] + b[0]) * factorial(a[1] + b[1]) * factorial(a[2] + b[2]);
            g[(p, q)] = ca * cb * 2.0 * area * num / factorial(8);
        }
    }
    let c = tri_bezier_map(xy);
    let mut mb = c.transpose() * g * c * (rho * t);
    let edges = kirchhoff_edges(xy);
    for (l, w) in &TRI6 {
        let (h, _) = dkt_point(xy, &edges, l);
        mb.gemm_tr(rot * w * area, &h, &h, 1.0);
    }
    // ∫ Lᵢ Lⱼ dA = A/12 (1 + δᵢⱼ)
    let mn = SMatrix::<f64, 3, 3>::from_fn(|i, j| area / 12.0 * if i == j { 2.0 } else { 1.0 });
    assemble_local::<3, 18, 9>(&mb, &mn, rho * t, rot)
}
