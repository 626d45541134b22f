//! Discrete-Kirchhoff plate bending: DKQ (Batoz & Ben Tahar, "Evaluation of a new
//! quadrilateral thin plate bending element", IJNME 18 (1982) 1655–1677) and DKT
//! (Batoz, Bathe & Ho, "A study of three-node triangular plate bending elements",
//! IJNME 15 (1980) 1771–1812).
//!
//! Local bending DOFs per node: `(w, θx, θy)`, right-handed rotations about the local
//! axes. The rotations of the normal `β = (βx, βy)` (displacement `u = z βx`,
//! `v = z βy`) are, in Kirchhoff theory, `β = −∇w`, and since a rotation `θ` moves the
//! surface by `w_x = −θy`, `w_y = θx`, the nodal values are `βᵢ = (θyᵢ, −θxᵢ)`.
//!
//! Both elements interpolate β with quadratic functions (8-node serendipity on the
//! quadrilateral, 6-node on the triangle) and eliminate the mid-side values `βₖ` by
//! the discrete Kirchhoff constraints of Batoz et al.: along each edge `k` from node
//! `i` to `j` (length `l`, unit tangent `s`, normal `n`), `w` is cubic (Hermite), the
//! tangential rotation satisfies the Kirchhoff condition at the mid-side node and the
//! normal rotation varies linearly:
//!
//! ```text
//! β_s,k = −∂w/∂s|ₖ = −3/(2l) (wⱼ − wᵢ) − ¼ (β_s,i + β_s,j)
//! β_n,k = ½ (β_n,i + β_n,j)
//! ⇒ βₖ = 3/(2l) (wᵢ − wⱼ) s + Pₖ (βᵢ + βⱼ),   Pₖ = −¼ s sᵀ + ½ n nᵀ
//! ```
//!
//! Curvatures `κ = (βx,x, βy,y, βx,y + βy,x)`, moments `M = (t³/12) D κ`
//! (so `Mx = −D (w,xx + ν w,yy)`), energy `½ ∫ κᵀ (t³/12) D κ dA`: 2 × 2 Gauss for DKQ
//! (as in Batoz & Ben Tahar), the exact 3-point rule for DKT. No transverse-shear
//! energy, hence no shear locking.
//!
//! # Quadrilateral from overlapping DKT triangles
//!
//! `dkt_pair_average_stiffness`: the quadrilateral's bending stiffness as the mean of
//! its two diagonal splits into DKT triangles,
//! `K = ½ (K_DKT(1,2,3) + K_DKT(1,3,4)) + ½ (K_DKT(1,2,4) + K_DKT(2,3,4))`
//! (the "four overlapping triangles" construction of early NASTRAN quadrilaterals,
//! here with DKT triangles). Each split passes the
//! constant-curvature patch test and has only rigid zero-energy modes, so the mean
//! does too; on the benchmark plates it is markedly more accurate than DKQ on coarse
//! meshes (measured in `fem/tests/plate_benchmarks.rs`).

use nalgebra::{Matrix2, SMatrix, Vector2};

use super::quadrature::{GAUSS2, TRI3, bilinear, quad_jacobian, tri_gradients};

/// Edge data of the discrete Kirchhoff constraints.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KirchhoffEdge {
    /// `3 / (2 l) · s`
    w_coef: Vector2<f64>,
    /// `Pₖ`
    p: Matrix2<f64>,
}

pub(crate) fn kirchhoff_edges<const N: usize>(xy: &[[f64; 2]; N]) -> [KirchhoffEdge; N] {
    let mut e = [KirchhoffEdge {
        w_coef: Vector2::zeros(),
        p: Matrix2::zeros(),
    }; N];
    for k in 0..N {
        let i = k;
        let j = (k + 1) % N;
        let d = Vector2::new(xy[j][0] - xy[i][0], xy[j][1] - xy[i][1]);
        let l = d.norm();
        let s = d / l;
        let n = Vector2::new(s.y, -s.x);
        e[k] = KirchhoffEdge {
            w_coef: s * (1.5 / l),
            p: s * s.transpose() * (-0.25) + n * n.transpose() * 0.5,
        };
    }
    e
}

/// `S` with `βᵢ = S (θxᵢ, θyᵢ)`.
fn s_matrix() -> Matrix2<f64> {
    Matrix2::new(0.0, 1.0, -1.0, 0.0)
}

/// The 2 × 3N matrix `H` with `β = H d` for corner-function values (or derivatives)
/// `nc` and mid-side function values (or derivatives) `nm` (mid-side k on edge k→k+1).
pub(crate) fn beta_matrix<const N: usize, const D: usize>(
    edges: &[KirchhoffEdge; N],
    nc: &[f64; N],
    nm: &[f64; N],
) -> SMatrix<f64, 2, D> {
    let s = s_matrix();
    let mut h = SMatrix::<f64, 2, D>::zeros();
    for m in 0..N {
        let mut blk = Matrix2::identity() * nc[m];
        let mut wcol = Vector2::zeros();
        // edges that touch node m: k = m (m is i) and k = m − 1 (m is j)
        let k_i = m;
        let k_j = (m + N - 1) % N;
        blk += edges[k_i].p * nm[k_i] + edges[k_j].p * nm[k_j];
        wcol += edges[k_i].w_coef * nm[k_i] - edges[k_j].w_coef * nm[k_j];
        let blk = blk * s;
        h.fixed_view_mut::<2, 1>(0, 3 * m).copy_from(&wcol);
        h.fixed_view_mut::<2, 2>(0, 3 * m + 1).copy_from(&blk);
    }
    h
}

/// Curvature matrix from the x- and y-derivatives of `H`.
fn curvature<const D: usize>(
    hx: &SMatrix<f64, 2, D>,
    hy: &SMatrix<f64, 2, D>,
) -> SMatrix<f64, 3, D> {
    let mut b = SMatrix::<f64, 3, D>::zeros();
    b.row_mut(0).copy_from(&hx.row(0));
    b.row_mut(1).copy_from(&hy.row(1));
    b.row_mut(2).copy_from(&(hy.row(0) + hx.row(1)));
    b
}

/// Serendipity functions of the 8-node quadrilateral: corners and mid-sides, with
/// (ξ, η) derivatives.
#[allow(clippy::type_complexity)]
fn serendipity(xi: f64, eta: f64) -> ([[f64; 4]; 3], [[f64; 4]; 3]) {
    let nodes = super::quadrature::QUAD_NODES;
    let mut c = [[0.0; 4]; 3];
    for i in 0..4 {
        let [xi_i, eta_i] = nodes[i];
        let x0 = xi * xi_i;
        let e0 = eta * eta_i;
        c[0][i] = 0.25 * (1.0 + x0) * (1.0 + e0) * (x0 + e0 - 1.0);
        c[1][i] = 0.25 * xi_i * (1.0 + e0) * (2.0 * x0 + e0);
        c[2][i] = 0.25 * eta_i * (1.0 + x0) * (x0 + 2.0 * e0);
    }
    let m = [
        [
            0.5 * (1.0 - xi * xi) * (1.0 - eta),
            0.5 * (1.0 + xi) * (1.0 - eta * eta),
            0.5 * (1.0 - xi * xi) * (1.0 + eta),
            0.5 * (1.0 - xi) * (1.0 - eta * eta),
        ],
        [
            -xi * (1.0 - eta),
            0.5 * (1.0 - eta * eta),
            -xi * (1.0 + eta),
            -0.5 * (1.0 - eta * eta),
        ],
        [
            -0.5 * (1.0 - xi * xi),
            -(1.0 + xi) * eta,
            0.5 * (1.0 - xi * xi),
            -(1.0 - xi) * eta,
        ],
    ];
    (c, m)
}

/// DKQ: `H` (β = H d) alone at (ξ, η).
pub(crate) fn dkq_beta(edges: &[KirchhoffEdge; 4], xi: f64, eta: f64) -> SMatrix<f64, 2, 12> {
    let (c, m) = serendipity(xi, eta);
    beta_matrix::<4, 12>(edges, &c[0], &m[0])
}

/// DKQ: `H` (β = H d), curvature matrix `B` (κ = B d) and det J at (ξ, η).
pub(crate) fn dkq_point(
    xy: &[[f64; 2]; 4],
    edges: &[KirchhoffEdge; 4],
    xi: f64,
    eta: f64,
) -> (SMatrix<f64, 2, 12>, SMatrix<f64, 3, 12>, f64) {
    let (_, dxi, deta) = bilinear(xi, eta);
    let jac = quad_jacobian(xy, &dxi, &deta);
    let (c, m) = serendipity(xi, eta);
    let mut cx = [0.0; 4];
    let mut cy = [0.0; 4];
    let mut mx = [0.0; 4];
    let mut my = [0.0; 4];
    for i in 0..4 {
        (cx[i], cy[i]) = jac.physical(c[1][i], c[2][i]);
        (mx[i], my[i]) = jac.physical(m[1][i], m[2][i]);
    }
    let h = beta_matrix::<4, 12>(edges, &c[0], &m[0]);
    let hx = beta_matrix::<4, 12>(edges, &cx, &mx);
    let hy = beta_matrix::<4, 12>(edges, &cy, &my);
    (h, curvature(&hx, &hy), jac.det)
}

/// DKQ bending stiffness (12 × 12, per node `w, θx, θy`), 2 × 2 Gauss.
pub(crate) fn dkq_stiffness(
    xy: &[[f64; 2]; 4],
    db: &nalgebra::Matrix3<f64>,
) -> SMatrix<f64, 12, 12> {
    let edges = kirchhoff_edges(xy);
    let mut k = SMatrix::<f64, 12, 12>::zeros();
    for &(xi, wx) in &GAUSS2 {
        for &(eta, we) in &GAUSS2 {
            let (_, b, det) = dkq_point(xy, &edges, xi, eta);
            let dbb = db * b;
            k.gemm_tr(wx * we * det, &b, &dbb, 1.0);
        }
    }
    (k + k.transpose()) * 0.5
}

/// DKT: `H` and curvature `B` at area coordinates `l`.
pub(crate) fn dkt_point(
    xy: &[[f64; 2]; 3],
    edges: &[KirchhoffEdge; 3],
    l: &[f64; 3],
) -> (SMatrix<f64, 2, 9>, SMatrix<f64, 3, 9>) {
    let (g, _) = tri_gradients(xy);
    let mut c = [0.0; 3];
    let mut cx = [0.0; 3];
    let mut cy = [0.0; 3];
    let mut m = [0.0; 3];
    let mut mx = [0.0; 3];
    let mut my = [0.0; 3];
    for i in 0..3 {
        c[i] = l[i] * (2.0 * l[i] - 1.0);
        cx[i] = (4.0 * l[i] - 1.0) * g[i][0];
        cy[i] = (4.0 * l[i] - 1.0) * g[i][1];
        let j = (i + 1) % 3;
        m[i] = 4.0 * l[i] * l[j];
        mx[i] = 4.0 * (l[j] * g[i][0] + l[i] * g[j][0]);
        my[i] = 4.0 * (l[j] * g[i][1] + l[i] * g[j][1]);
    }
    let h = beta_matrix::<3, 9>(edges, &c, &m);
    let hx = beta_matrix::<3, 9>(edges, &cx, &mx);
    let hy = beta_matrix::<3, 9>(edges, &cy, &my);
    (h, curvature(&hx, &hy))
}

/// DKT bending stiffness (9 × 9, per node `w, θx, θy`), exact 3-point rule.
pub(crate) fn dkt_stiffness(xy: &[[f64; 2]; 3], db: &nalgebra::Matrix3<f64>) -> SMatrix<f64, 9, 9> {
    let edges = kirchhoff_edges(xy);
    let (_, area) = tri_gradients(xy);
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for (l, w) in &TRI3 {
        let (_, b) = dkt_point(xy, &edges, l);
        let dbb = db * b;
        k.gemm_tr(w * area, &b, &dbb, 1.0);
    }
    (k + k.transpose()) * 0.5
}

/// The two diagonal splits of a quadrilateral into triangles (node indices).
pub(crate) const QUAD_SPLITS: [[[usize; 3]; 2]; 2] =
    [[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]];

/// Mean of the DKT stiffnesses of the two diagonal splits (12 × 12, per node
/// `w, θx, θy`).
pub(crate) fn dkt_pair_average_stiffness(
    xy: &[[f64; 2]; 4],
    db: &nalgebra::Matrix3<f64>,
) -> SMatrix<f64, 12, 12> {
    let mut k = SMatrix::<f64, 12, 12>::zeros();
    for split in &QUAD_SPLITS {
        for tri in split {
            let txy = [xy[tri[0]], xy[tri[1]], xy[tri[2]]];
            let kt = dkt_stiffness(&txy, db);
            for a in 0..3 {
                for b in 0..3 {
                    for c in 0..3 {
                        for d in 0..3 {
                            k[(3 * tri[a] + c, 3 * tri[b] + d)] += 0.5 * kt[(3 * a + c, 3 * b + d)];
                        }
                    }
                }
            }
        }
    }
    k
}

/// Curvature of the pair-averaged element at local point (x, y) for bending DOFs `d`:
/// per split, the mean over the triangles that contain the point, then the mean of the
/// two splits.
pub(crate) fn dkt_pair_average_curvature(
    xy: &[[f64; 2]; 4],
    d: &nalgebra::SVector<f64, 12>,
    p: [f64; 2],
) -> nalgebra::Vector3<f64> {
    let mut total = nalgebra::Vector3::zeros();
    for split in &QUAD_SPLITS {
        let mut sum = nalgebra::Vector3::zeros();
        let mut count = 0usize;
        let mut best: Option<(f64, nalgebra::Vector3<f64>)> = None;
        for tri in split {
            let txy = [xy[tri[0]], xy[tri[1]], xy[tri[2]]];
            let (g, _) = tri_gradients(&txy);
            let mut l = [0.0; 3];
            for i in 0..3 {
                l[i] =
                    g[i][0] * (p[0] - txy[(i + 1) % 3][0]) + g[i][1] * (p[1] - txy[(i + 1) % 3][1]);
            }
            let edges = kirchhoff_edges(&txy);
            let (_, b) = dkt_point(&txy, &edges, &l);
            let dt = nalgebra::SVector::<f64, 9>::from_fn(|r, _| d[3 * tri[r / 3] + r % 3]);
            let kappa = b * dt;
            let min_l = l.iter().fold(f64::INFINITY, |a, &v| a.min(v));
            if min_l >= -1e-9 {
                sum += kappa;
                count += 1;
            }
            if best.as_ref().is_none_or(|(m, _)| min_l > *m) {
                best = Some((min_l, kappa));
            }
        }
        total += if count > 0 {
            sum / count as f64
        } else {
            best.map(|(_, k)| k).unwrap_or_default()
        };
    }
    total * 0.5
}

/// [`dkt_pair_average_curvature`] as a matrix: `κ = B d` with `B` (3 × 12) over the quad's
/// bending DOFs (the choice of triangles depends on the geometry and `p` only, so the
/// curvature is linear in `d`).
pub(crate) fn dkt_pair_average_curvature_operator(
    xy: &[[f64; 2]; 4],
    p: [f64; 2],
) -> nalgebra::SMatrix<f64, 3, 12> {
    let mut total = nalgebra::SMatrix::<f64, 3, 12>::zeros();
    for split in &QUAD_SPLITS {
        let mut sum = nalgebra::SMatrix::<f64, 3, 12>::zeros();
        let mut count = 0usize;
        let mut best: Option<(f64, nalgebra::SMatrix<f64, 3, 12>)> = None;
        for tri in split {
            let txy = [xy[tri[0]], xy[tri[1]], xy[tri[2]]];
            let (g, _) = tri_gradients(&txy);
            let mut l = [0.0; 3];
            for i in 0..3 {
                l[i] =
                    g[i][0] * (p[0] - txy[(i + 1) % 3][0]) + g[i][1] * (p[1] - txy[(i + 1) % 3][1]);
            }
            let edges = kirchhoff_edges(&txy);
            let (_, b) = dkt_point(&txy, &edges, &l);
            let mut bq = nalgebra::SMatrix::<f64, 3, 12>::zeros();
            for r in 0..9 {
                bq.set_column(3 * tri[r / 3] + r % 3, &b.column(r));
            }
            let min_l = l.iter().fold(f64::INFINITY, |a, &v| a.min(v));
            if min_l >= -1e-9 {
                sum += bq;
                count += 1;
            }
            if best.as_ref().is_none_or(|(m, _)| min_l > *m) {
                best = Some((min_l, bq));
            }
        }
        total += if count > 0 {
            sum / count as f64
        } else {
            best.map(|(_, k)| k).unwrap_or_default()
        };
    }
    total * 0.5
}
