//! Dense reference solver for small models.
//!
//! The spectral transformation of Ericsson & Ruhe (1980), done densely: with a shift σ below
//! the lowest eigenvalue and `K − σM = L Lᵀ` (dense Cholesky), `K φ = λ M φ` becomes the
//! standard symmetric problem `B y = θ y` with `B = L⁻¹ M L⁻ᵀ`, `θ = 1/(λ − σ)` and
//! `φ = L⁻ᵀ y / √θ` (then `φᵀMφ = 1`). The low modes are the *largest* θ, which a dense
//! symmetric eigen-decomposition gets with an absolute error of about ε·θ_max; so unlike
//! the textbook `L⁻¹ K L⁻ᵀ` form with `M = LLᵀ` (Golub & Van Loan §8.7.2), whose low
//! eigenvalues carry an error of ε·λ_max (huge for shells, whose rotary inertia ρt³/12 is
//! tiny), the low modes come out to near machine precision, and massless DOFs (θ = 0) are
//! allowed. Eigenvalues are finally refined by their Rayleigh quotients `φᵀKφ`.

use std::time::Instant;

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::SparseColMatRef;
use faer::{Mat, Side};

use super::factor::check_pencil;
use super::{EigenError, EigenInfo, EigenParams, EigenSolution, residuals, spectral_scale, to_hz};

/// Dense full symmetric matrix from a lower triangle.
fn dense_sym(a: SparseColMatRef<'_, usize, f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut d = Mat::<f64>::zeros(n, n);
    let s = a.symbolic();
    for j in 0..n {
        for p in s.col_range(j) {
            let i = s.row_idx()[p];
            let v = a.val()[p];
            d[(i, j)] += v;
            if i != j {
                d[(j, i)] += v;
            }
        }
    }
    d
}

/// Lowest `n_rigid + params.n_modes` eigenpairs of `K φ = λ M φ` by dense decomposition
/// (`O(n³)`; for small models and as the test reference). Uses `n_modes`, `shift` (or the
/// automatic negative shift `−shift_factor · tr(K)/tr(M)`), `rigid_tolerance` and
/// `cluster_tolerance` of `params` (a cluster cut by the count is reported whole, as in
/// [`solve_sparse`](super::solve_sparse)).
///
/// # Errors
/// [`EigenError::DimensionMismatch`], [`EigenError::NotLowerTriangular`],
/// [`EigenError::NotPositiveDefinite`] if `K − σM` is not positive definite (σ above the
/// lowest eigenvalue, or a mechanism), [`EigenError::TooFewDofs`],
/// [`EigenError::Factorization`] if the dense eigen-decomposition fails.
pub fn solve_dense(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
) -> Result<EigenSolution, EigenError> {
    let t0 = Instant::now();
    let n = check_pencil(k, m)?;
    let scale = spectral_scale(k, m);
    let sigma = params.shift.unwrap_or(-params.shift_factor * scale);
    let kd = dense_sym(k);
    let md = dense_sym(m);
    let a = Mat::from_fn(n, n, |i, j| kd[(i, j)] - sigma * md[(i, j)]);
    let llt = a.llt(Side::Lower).map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
            EigenError::NotPositiveDefinite {
                dof: index,
                shift: sigma,
            }
        }
    })?;
    let l = llt.L().to_owned();
    let tf = t0.elapsed();
    // B = L⁻¹ M L⁻ᵀ
    let mut b = md.clone();
    solve_lower_triangular_in_place(l.as_ref(), b.as_mut(), faer::Par::Seq);
    let mut bt = b.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), bt.as_mut(), faer::Par::Seq);
    let b = Mat::from_fn(n, n, |i, j| 0.5 * (bt[(i, j)] + bt[(j, i)]));
    let evd = b
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::Factorization(format!("dense eigen-decomposition: {e:?}")))?;
    let s = evd.S().column_vector();
    // Largest θ first; θ ≤ 0 (massless DOFs, round-off) are infinite eigenvalues.
    let order: Vec<usize> = (0..n).rev().filter(|&i| s[i] > 0.0).collect();
    let lam0: Vec<f64> = order.iter().map(|&i| sigma + 1.0 / s[i]).collect();
    let rigid_thr = params.rigid_tolerance * scale;
    let n_rigid = lam0.iter().filter(|l| l.abs() <= rigid_thr).count();
    let mut count = n_rigid + params.n_modes;
    if count > lam0.len() {
        return Err(EigenError::TooFewDofs { n, wanted: count });
    }
    while count < lam0.len() && count > 0 {
        let top = lam0[count - 1];
        if (lam0[count] - top).abs() <= params.cluster_tolerance * top.abs().max(rigid_thr) {
            count += 1;
        } else {
            break;
        }
    }
    // φ = L⁻ᵀ y / √θ
    let y = Mat::from_fn(n, count, |r, c| evd.U()[(r, order[c])]);
    let mut phi = y;
    solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), faer::Par::Seq);
    for c in 0..count {
        let f = 1.0 / s[order[c]].sqrt();
        for r in 0..n {
            phi[(r, c)] *= f;
        }
    }
    // Rayleigh quotients φᵀKφ / φᵀMφ.
    let kphi = &kd * &phi;
    let mphi = &md * &phi;
    let lambda: Vec<f64> = (0..count)
        .map(|c| {
            let num = phi.col(c).transpose() * kphi.col(c);
            let den = phi.col(c).transpose() * mphi.col(c);
            if c < n_rigid { lam0[c] } else { num / den }
        })
        .collect();
    // Refinement can swap the last bits of a repeated pair: keep the list ascending.
    let mut idx: Vec<usize> = (0..count).collect();
    idx[n_rigid..].sort_by(|&a, &b| lambda[a].total_cmp(&lambda[b]));
    let lambda: Vec<f64> = idx.iter().map(|&i| lambda[i]).collect();
    let phi = Mat::from_fn(n, count, |r, c| phi[(r, idx[c])]);
    let relative_residuals = residuals(k, m, &lambda, phi.as_ref(), n_rigid, scale, faer::Par::Seq);
    let info = EigenInfo {
        factorizations: 1,
        factorization_time: tf,
        iteration_time: t0.elapsed() - tf,
        shifts: vec![sigma],
        sturm_count: count,
        sturm_shift: f64::NAN,
        ..Default::default()
    };
    Ok(EigenSolution {
        frequencies_hz: to_hz(&lambda),
        eigenvalues: lambda,
        vectors: phi,
        n_rigid,
        relative_residuals,
        info,
    })
}
