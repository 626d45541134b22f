//! Membrane kernels with drilling rotations.
//!
//! Local membrane DOFs per node: `(u, v, θz)`.
//!
//! # Quadrilateral: Allman-type field + Hughes–Brezzi drilling + incompatible modes
//!
//! Ibrahimbegovic, Taylor & Wilson, "A robust quadrilateral membrane finite element
//! with drilling degrees of freedom", IJNME 30 (1990) 445–457, built on Hughes &
//! Brezzi, "On drilling degrees of freedom", CMAME 72 (1989) 105–121:
//!
//! ```text
//! u = Σᵢ Nᵢ uᵢ + Σₖ Mₖ (θⱼ − θᵢ)/8 · (yⱼ − yᵢ)            (edge k from node i to j)
//! v = Σᵢ Nᵢ vᵢ + Σₖ Mₖ (θⱼ − θᵢ)/8 · (xᵢ − xⱼ)
//!   + incompatible modes (1 − ξ²) α₁ + (1 − η²) α₂  (and α₃, α₄ for v)
//! θ = Σᵢ Nᵢ θᵢ,   ω(u) = ½ (∂v/∂x − ∂u/∂y)
//! Π = ½ ∫ εᵀ (t D) ε dA + ½ γ t ∫ (ω(u) − θ)² dA,   γ = G by default
//! ```
//!
//! `Nᵢ` are bilinear and `Mₖ` the hierarchical serendipity mid-side functions
//! (`M₅ = ½(1 − ξ²)(1 − η)`, …). The incompatible ("extra displacement shapes" of
//! ANSYS Shell63; Wilson, Taylor, Doherty & Ghaboussi 1973) modes use the Jacobian
//! at the centre, scaled by `det J₀ / det J` (Taylor, Beresford & Wilson, IJNME 10
//! (1976) 1211–1219, the QM6 correction), so ∫ B_α dA = 0 and the element passes the
//! patch test; they are condensed statically,
//! `K = K_dd − K_dα K_αα⁻¹ K_αd`.
//!
//! Integration: 2 × 2 Gauss points plus a drilling hourglass stabilisation. With
//! 2 × 2 points alone, a θz hourglass `θ ∝ (1, −1, 1, −1)` combined with a uniform
//! stretch has zero strain at every Gauss point and `ω = θ` (a spurious zero-energy
//! mode, found by counting eigenvalues). Exact 3 × 3 integration removes it but locks
//! curved facet meshes (pinched hemisphere, 8 × 8 quarter: 0.66 of the reference
//! against 0.94 with the scheme below), because inextensional bending of a faceted
//! shell needs exactly this θz pattern to be soft. So the mode gets a small stiffness
//! only: `K_θθ += β γ t A γ_h γ_hᵀ / |γ_h|²`, β = [`HOURGLASS_FACTOR`], with the
//! Flanagan–Belytschko hourglass vector `γ_h`, which is orthogonal to constant and
//! linear nodal fields on any quadrilateral, so rigid rotations and the patch test
//! are untouched. A free element then has exactly three membrane zero-energy modes
//! (two translations, one in-plane rotation with `θ = ω`).
//!
//! # Triangle: Allman triangle + Hughes–Brezzi drilling
//!
//! Allman, "A compatible triangular element including vertex rotations for plane
//! elasticity analysis", Comput. Struct. 19 (1984) 1–8, with the same skew-symmetric
//! penalty term as above (which removes the Allman triangle's spurious equal-rotation
//! mode):
//!
//! ```text
//! u = Σᵢ Lᵢ uᵢ + Σₖ 4 Lᵢ Lⱼ (θⱼ − θᵢ)/8 · (yⱼ − yᵢ),   v likewise with (xᵢ − xⱼ)
//! θ = Σᵢ Lᵢ θᵢ
//! ```
//!
//! Strains are linear, so the 3-point rule integrates the stiffness exactly.

use nalgebra::{Matrix3, SMatrix, SVector};

use super::quadrature::{GAUSS2, Jacobian, TRI3, bilinear, quad_jacobian, tri_gradients};

/// Membrane B matrices at one point of a quadrilateral.
pub(crate) struct QuadMembranePoint {
    /// Strain (εx, εy, γxy) from the nodal DOFs.
    pub b: SMatrix<f64, 3, 12>,
    /// `ω(u) − θ` from the nodal DOFs.
    pub bw: SMatrix<f64, 1, 12>,
    /// Strain from the incompatible modes (Taylor-corrected).
    pub g: SMatrix<f64, 3, 4>,
    /// `ω` from the incompatible modes.
    pub gw: SMatrix<f64, 1, 4>,
    /// det J at the point.
    pub det: f64,
}

/// Mid-side hierarchical functions `M₅..M₈` and their (ξ, η) derivatives.
fn midside(xi: f64, eta: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let m = [
        0.5 * (1.0 - xi * xi) * (1.0 - eta),
        0.5 * (1.0 + xi) * (1.0 - eta * eta),
        0.5 * (1.0 - xi * xi) * (1.0 + eta),
        0.5 * (1.0 - xi) * (1.0 - eta * eta),
    ];
    let dxi = [
        -xi * (1.0 - eta),
        0.5 * (1.0 - eta * eta),
        -xi * (1.0 + eta),
        -0.5 * (1.0 - eta * eta),
    ];
    let deta = [
        -0.5 * (1.0 - xi * xi),
        -(1.0 + xi) * eta,
        0.5 * (1.0 - xi * xi),
        -(1.0 - xi) * eta,
    ];
    (m, dxi, deta)
}

/// Allman coefficients `c_k = ((yⱼ − yᵢ)/8, (xᵢ − xⱼ)/8)` of edge k (nodes k → k+1).
fn allman_coefficients<const N: usize>(xy: &[[f64; 2]; N]) -> [[f64; 2]; N] {
    let mut c = [[0.0; 2]; N];
    for k in 0..N {
        let i = k;
        let j = (k + 1) % N;
        c[k] = [(xy[j][1] - xy[i][1]) / 8.0, (xy[i][0] - xy[j][0]) / 8.0];
    }
    c
}

/// Fills B for given bilinear/linear shape gradients `dn` (per node, physical x/y),
/// values `n`, mid-side gradients `dm` and Allman coefficients `c`.
fn fill_compatible<const N: usize, const D: usize>(
    n: &[f64; N],
    dn: &[[f64; 2]; N],
    dm: &[[f64; 2]; N],
    c: &[[f64; 2]; N],
) -> (SMatrix<f64, 3, D>, SMatrix<f64, 1, D>) {
    let mut b = SMatrix::<f64, 3, D>::zeros();
    let mut bw = SMatrix::<f64, 1, D>::zeros();
    for i in 0..N {
        let (u, v, r) = (3 * i, 3 * i + 1, 3 * i + 2);
        b[(0, u)] = dn[i][0];
        b[(1, v)] = dn[i][1];
        b[(2, u)] = dn[i][1];
        b[(2, v)] = dn[i][0];
        bw[(0, u)] = -0.5 * dn[i][1];
        bw[(0, v)] = 0.5 * dn[i][0];
        bw[(0, r)] = -n[i];
    }
    // Allman terms: edge k from i = k to j = k+1 contributes Mₖ (θⱼ − θᵢ) cₖ.
    for k in 0..N {
        let i = k;
        let j = (k + 1) % N;
        for (node, s) in [(j, 1.0), (i, -1.0)] {
            let r = 3 * node + 2;
            // u-part s·Mₖ·c_kx, v-part s·Mₖ·c_ky
            let ux = s * dm[k][0] * c[k][0];
            let uy = s * dm[k][1] * c[k][0];
            let vx = s * dm[k][0] * c[k][1];
            let vy = s * dm[k][1] * c[k][1];
            b[(0, r)] += ux;
            b[(1, r)] += vy;
            b[(2, r)] += uy + vx;
            bw[(0, r)] += 0.5 * (vx - uy);
        }
    }
    (b, bw)
}

/// Membrane strain operators of the quadrilateral at (ξ, η).
pub(crate) fn quad_point(
    xy: &[[f64; 2]; 4],
    jac0: &Jacobian,
    xi: f64,
    eta: f64,
) -> QuadMembranePoint {
    let (n, dnxi, dneta) = bilinear(xi, eta);
    let jac = quad_jacobian(xy, &dnxi, &dneta);
    let (_, dmxi, dmeta) = midside(xi, eta);
    let mut dn = [[0.0; 2]; 4];
    let mut dm = [[0.0; 2]; 4];
    for i in 0..4 {
        let (a, b) = jac.physical(dnxi[i], dneta[i]);
        dn[i] = [a, b];
        let (a, b) = jac.physical(dmxi[i], dmeta[i]);
        dm[i] = [a, b];
    }
    let c = allman_coefficients(xy);
    let (b, bw) = fill_compatible::<4, 12>(&n, &dn, &dm, &c);
    // Incompatible modes P₁ = 1 − ξ², P₂ = 1 − η² with J₀ and the factor det J₀ / det J.
    let scale = jac0.det / jac.det;
    let (p1x, p1y) = jac0.physical(-2.0 * xi, 0.0);
    let (p2x, p2y) = jac0.physical(0.0, -2.0 * eta);
    let (p1x, p1y, p2x, p2y) = (p1x * scale, p1y * scale, p2x * scale, p2y * scale);
    let mut g = SMatrix::<f64, 3, 4>::zeros();
    g[(0, 0)] = p1x;
    g[(0, 1)] = p2x;
    g[(1, 2)] = p1y;
    g[(1, 3)] = p2y;
    g[(2, 0)] = p1y;
    g[(2, 1)] = p2y;
    g[(2, 2)] = p1x;
    g[(2, 3)] = p2x;
    let gw = SMatrix::<f64, 1, 4>::new(-0.5 * p1y, -0.5 * p2y, 0.5 * p1x, 0.5 * p2x);
    QuadMembranePoint {
        b,
        bw,
        g,
        gw,
        det: jac.det,
    }
}

/// Stabilisation factor β of the drilling hourglass term (dimensionless).
pub(crate) const HOURGLASS_FACTOR: f64 = 1e-3;

/// Flanagan–Belytschko hourglass vector (IJNME 17 (1981) 679–706)
/// `γᵢ = ¼ [hᵢ − (h·x) b_x,i − (h·y) b_y,i]`, `h = (1, −1, 1, −1)`, `b = ∂N/∂(x, y)` at
/// the centre: orthogonal to constant and linear nodal fields on any quadrilateral.
pub(crate) fn theta_hourglass(xy: &[[f64; 2]; 4], jac0: &Jacobian) -> [f64; 4] {
    let h = [1.0, -1.0, 1.0, -1.0];
    let (_, dxi, deta) = bilinear(0.0, 0.0);
    let mut b = [[0.0; 2]; 4];
    for i in 0..4 {
        let (x, y) = jac0.physical(dxi[i], deta[i]);
        b[i] = [x, y];
    }
    let hx: f64 = (0..4).map(|i| h[i] * xy[i][0]).sum();
    let hy: f64 = (0..4).map(|i| h[i] * xy[i][1]).sum();
    std::array::from_fn(|i| 0.25 * (h[i] - hx * b[i][0] - hy * b[i][1]))
}

/// Jacobian at the element centre (ξ = η = 0), used by the incompatible modes.
pub(crate) fn centre_jacobian(xy: &[[f64; 2]; 4]) -> Jacobian {
    let (_, d0xi, d0eta) = bilinear(0.0, 0.0);
    quad_jacobian(xy, &d0xi, &d0eta)
}

/// Condensed quadrilateral membrane stiffness (12 × 12, per node `u, v, θz`) and the
/// recovery matrix `R` with `α = R d` for the incompatible modes.
pub(crate) fn quad_stiffness(
    xy: &[[f64; 2]; 4],
    dm: &Matrix3<f64>,
    gamma_t: f64,
) -> (SMatrix<f64, 12, 12>, SMatrix<f64, 4, 12>) {
    let jac0 = centre_jacobian(xy);
    // generalized strain E = [[B, G], [Bw, Gw]] (4 × 16), D' = diag(t D, γ t)
    let mut dp = SMatrix::<f64, 4, 4>::zeros();
    dp.fixed_view_mut::<3, 3>(0, 0).copy_from(dm);
    dp[(3, 3)] = gamma_t;
    // plain row-major arrays: the 16 × 16 rank-4 update vectorizes well
    let mut kf = [[0.0f64; 16]; 16];
    for &(xi, wx) in &GAUSS2 {
        for &(eta, we) in &GAUSS2 {
            let p = quad_point(xy, &jac0, xi, eta);
            let mut e = [[0.0f64; 16]; 4];
            for c in 0..12 {
                for r in 0..3 {
                    e[r][c] = p.b[(r, c)];
                }
                e[3][c] = p.bw[(0, c)];
            }
            for c in 0..4 {
                for r in 0..3 {
                    e[r][12 + c] = p.g[(r, c)];
                }
                e[3][12 + c] = p.gw[(0, c)];
            }
            let w = wx * we * p.det;
            let mut de = [[0.0f64; 16]; 4];
            for r in 0..4 {
                for c in 0..16 {
                    de[r][c] = w
                        * (dp[(r, 0)] * e[0][c]
                            + dp[(r, 1)] * e[1][c]
                            + dp[(r, 2)] * e[2][c]
                            + dp[(r, 3)] * e[3][c]);
                }
            }
            for (i, row) in kf.iter_mut().enumerate() {
                let (a0, a1, a2, a3) = (e[0][i], e[1][i], e[2][i], e[3][i]);
                for (j, v) in row.iter_mut().enumerate() {
                    *v += a0 * de[0][j] + a1 * de[1][j] + a2 * de[2][j] + a3 * de[3][j];
                }
            }
        }
    }
    let kfull = SMatrix::<f64, 16, 16>::from_fn(|i, j| 0.5 * (kf[i][j] + kf[j][i]));
    let kdd: SMatrix<f64, 12, 12> = kfull.fixed_view::<12, 12>(0, 0).into_owned();
    let kda: SMatrix<f64, 12, 4> = kfull.fixed_view::<12, 4>(0, 12).into_owned();
    let kaa: SMatrix<f64, 4, 4> = kfull.fixed_view::<4, 4>(12, 12).into_owned();
    // K_αα is SPD for any valid (convex) geometry; fall back to a pseudo-inverse-free
    // zero recovery if it is not (cannot happen after the geometry checks).
    let kaa_inv = kaa
        .cholesky()
        .map(|c| c.inverse())
        .unwrap_or_else(SMatrix::<f64, 4, 4>::zeros);
    let recovery = -(kaa_inv * kda.transpose());
    let mut k = kdd + kda * recovery;
    // drilling hourglass stabilisation (see the module docs)
    let gh = theta_hourglass(xy, &jac0);
    let gg: f64 = gh.iter().map(|g| g * g).sum();
    let area = 4.0 * jac0.det;
    let ks = HOURGLASS_FACTOR * gamma_t * area / gg;
    for i in 0..4 {
        for j in 0..4 {
            k[(3 * i + 2, 3 * j + 2)] += ks * gh[i] * gh[j];
        }
    }
    let k = (k + k.transpose()) * 0.5;
    (k, recovery)
}

/// Membrane strain `(εx, εy, γxy)` and `ω − θ` of the quadrilateral at (ξ, η) for local
/// membrane DOFs `d` (incompatible modes recovered with `recovery`).
pub(crate) fn quad_strain(
    xy: &[[f64; 2]; 4],
    recovery: &SMatrix<f64, 4, 12>,
    d: &SVector<f64, 12>,
    xi: f64,
    eta: f64,
) -> SVector<f64, 3> {
    let p = quad_point(xy, &centre_jacobian(xy), xi, eta);
    let alpha = recovery * d;
    p.b * d + p.g * alpha
}

/// Membrane strain operators of the Allman triangle at area coordinates `l`.
pub(crate) fn tri_point(
    xy: &[[f64; 2]; 3],
    l: &[f64; 3],
) -> (SMatrix<f64, 3, 9>, SMatrix<f64, 1, 9>) {
    let (g, _) = tri_gradients(xy);
    let mut dm = [[0.0; 2]; 3];
    for k in 0..3 {
        let i = k;
        let j = (k + 1) % 3;
        for a in 0..2 {
            dm[k][a] = 4.0 * (l[j] * g[i][a] + l[i] * g[j][a]);
        }
    }
    let c = allman_coefficients(xy);
    fill_compatible::<3, 9>(l, &g, &dm, &c)
}

/// Allman + Hughes–Brezzi triangle membrane stiffness (9 × 9, per node `u, v, θz`).
pub(crate) fn tri_stiffness(
    xy: &[[f64; 2]; 3],
    dm: &Matrix3<f64>,
    gamma_t: f64,
) -> SMatrix<f64, 9, 9> {
    let (_, area) = tri_gradients(xy);
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for (l, w) in &TRI3 {
        let (b, bw) = tri_point(xy, l);
        let db = dm * b;
        k.gemm_tr(w * area, &b, &db, 1.0);
        k.gemm_tr(w * area * gamma_t, &bw, &bw, 1.0);
    }
    (k + k.transpose()) * 0.5
}
