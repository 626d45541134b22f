//! Dense reference solver for small models.
//!
//! With `M = L Lᵀ` (dense Cholesky), `K φ = λ M φ` becomes the standard symmetric problem
//! `C y = λ y` with `C = L⁻¹ K L⁻ᵀ` and `φ = L⁻ᵀ y` (Golub & Van Loan, *Matrix Computations*,
//! 4th ed., §8.7.2). `ΦᵀMΦ = YᵀY = I`, so the shapes are mass-normalised.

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
/// (`O(n³)`; for small models and as the test reference). Uses `n_modes`, `rigid_tolerance`
/// and `cluster_tolerance` of `params` (a cluster cut by the count is reported whole, as in
/// [`solve_sparse`](super::solve_sparse)).
///
/// # Errors
/// [`EigenError::DimensionMismatch`], [`EigenError::NotLowerTriangular`],
/// [`EigenError::MassNotPositiveDefinite`], [`EigenError::TooFewDofs`],
/// [`EigenError::Factorization`] if the dense eigen-decomposition fails.
pub fn solve_dense(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
) -> Result<EigenSolution, EigenError> {
    let t0 = Instant::now();
    let n = check_pencil(k, m)?;
    let scale = spectral_scale(k, m);
    let kd = dense_sym(k);
    let md = dense_sym(m);
    let llt = md.llt(Side::Lower).map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
            EigenError::MassNotPositiveDefinite { dof: index }
        }
    })?;
    let l = llt.L().to_owned();
    let tf = t0.elapsed();
    // C = L⁻¹ K L⁻ᵀ
    let mut c = kd.clone();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), faer::Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), ct.as_mut(), faer::Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (ct[(i, j)] + ct[(j, i)]));
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::Factorization(format!("dense eigen-decomposition: {e:?}")))?;
    let s = evd.S().column_vector();
    let lam: Vec<f64> = (0..n).map(|i| s[i]).collect();
    let rigid_thr = params.rigid_tolerance * scale;
    let n_rigid = lam.iter().filter(|l| l.abs() <= rigid_thr).count();
    let mut count = n_rigid + params.n_modes;
    if count > n {
        return Err(EigenError::TooFewDofs { n, wanted: count });
    }
    while count < n && count > 0 {
        let top = lam[count - 1];
        if (lam[count] - top).abs() <= params.cluster_tolerance * top.abs().max(rigid_thr) {
            count += 1;
        } else {
            break;
        }
    }
    // φ = L⁻ᵀ y
    let mut phi = evd.U().subcols(0, count).to_owned();
    solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), faer::Par::Seq);
    let lambda = lam[..count].to_vec();
    let relative_residuals = residuals(k, m, &lambda, phi.as_ref(), n_rigid, scale, faer::Par::Seq);
    let info = EigenInfo {
        factorizations: 1,
        factorization_time: tf,
        iteration_time: t0.elapsed() - tf,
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
