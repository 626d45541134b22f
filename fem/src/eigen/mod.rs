//! Generalised symmetric eigenproblem `K φ = λ M φ` for structural modes.
//!
//! * [`solve_sparse`]: shift-invert **block Lanczos** in the `M` inner product (the spectral
//!   transformation of Ericsson & Ruhe, 1980, used by ARPACK mode 3 and by the block Lanczos of
//!   Grimes, Lewis & Simon, *SIAM J. Matrix Anal. Appl.* 15 (1994) 228–272), with full
//!   reorthogonalisation and thick (Krylov–Schur) restarts, over faer's supernodal sparse
//!   Cholesky of `K − σM` (see [`factor`](ShiftedSymbolic)). After convergence a **Sturm
//!   sequence check** factors `K − σ_c M` just above the highest reported eigenvalue and demands
//!   that the number of negative pivots equals the number of reported eigenvalues (or takes a
//!   count the caller knows from its own factorisation, [`EigenParams::count_below`]).
//! * [`solve_dense`]: the reference for small models (Cholesky `M = LLᵀ`, `C = L⁻¹ K L⁻ᵀ`,
//!   faer's `self_adjoint_eigen`, `φ = L⁻ᵀ y`).
//! * [`participation`]: participation factors `Γ = Φᵀ M R` and effective masses `Γ²`.
//!
//! Inputs are the **lower triangles** (row ≥ col) of the symmetric `K` and `M` as
//! `faer::sparse::SparseColMat<usize, f64>`. Eigenvalues are `λ = ω²` in rad²/s²,
//! frequencies `f = √λ / 2π` in Hz.
//!
//! ```
//! use faer::sparse::{SparseColMat, Triplet};
//! use fem::eigen::{solve_sparse, EigenParams};
//! // free–free chain of 30 unit masses and unit springs: one rigid-body mode
//! let n = 30;
//! let mut tk = Vec::new();
//! let mut tm = Vec::new();
//! for i in 0..n {
//!     tm.push(Triplet::new(i, i, 1.0));
//!     let d = if i == 0 || i == n - 1 { 1.0 } else { 2.0 };
//!     tk.push(Triplet::new(i, i, d));
//!     if i + 1 < n { tk.push(Triplet::new(i + 1, i, -1.0)); }
//! }
//! let k = SparseColMat::try_new_from_triplets(n, n, &tk).unwrap();
//! let m = SparseColMat::try_new_from_triplets(n, n, &tm).unwrap();
//! let sol = solve_sparse(k.as_ref(), m.as_ref(), &EigenParams { n_modes: 4, ..Default::default() }).unwrap();
//! assert_eq!(sol.n_rigid, 1);
//! // λ_k = 2 − 2 cos(kπ/n) for the free–free chain
//! let exact = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
//! assert!((sol.eigenvalues[1] - exact).abs() < 1e-10 * exact);
//! ```

mod dense;
mod factor;
mod lanczos;
pub mod metis;
pub mod nested;
pub mod ordering;
mod spmv;
mod tall;
mod trisolve;

use std::time::Duration;

use faer::sparse::SparseColMatRef;
use faer::{Mat, MatRef, Par};

pub use dense::solve_dense;
pub use factor::{FactorKind, Inertia, Ordering, ShiftedFactor, ShiftedSymbolic, SideJob};
pub use lanczos::{
    DENSE_FALLBACK_DOFS, STURM_RETRIES, count_below, solve_sparse, solve_sparse_with_factor,
    solve_sparse_with_factor_and, solve_sparse_with_symbolic, sturm_check,
};
pub use spmv::{SymLower, sym_lower_matmat, sym_lower_mul};

/// Errors of the eigen-solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EigenError {
    /// `K` and `M` are not square matrices of one size.
    #[error("K is {}×{} and M is {}×{}: both must be square and of the same size", k.0, k.1, m.0, m.1)]
    DimensionMismatch {
        /// shape of K
        k: (usize, usize),
        /// shape of M
        m: (usize, usize),
    },
    /// An entry above the diagonal was stored; only the lower triangle is accepted.
    #[error(
        "{matrix} has an entry above the diagonal at ({row}, {col}); pass the lower triangle only"
    )]
    NotLowerTriangular {
        /// "K" or "M"
        matrix: &'static str,
        /// row of the entry
        row: usize,
        /// column of the entry
        col: usize,
    },
    /// A parameter is out of range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// parameter name
        name: &'static str,
        /// what is wrong
        reason: String,
    },
    /// `K − σM` is singular (zero or tiny pivot): a mechanism or an unconstrained DOF.
    #[error(
        "K − σM is singular at DOF {dof} (σ = {shift:e} rad²/s², pivot {pivot:e}): the model has a mechanism or an unconnected DOF there; constrain or connect it, or use a negative shift for a free–free model"
    )]
    SingularMatrix {
        /// original (unpermuted) DOF index of the zero/tiny pivot
        dof: usize,
        /// the shift σ
        shift: f64,
        /// the pivot value
        pivot: f64,
    },
    /// `K − σM` is not positive definite (an `LLᵀ` was asked for).
    #[error(
        "K − σM is not positive definite (σ = {shift:e} rad²/s²); first non-positive pivot at DOF {dof}"
    )]
    NotPositiveDefinite {
        /// original DOF index of the failed pivot
        dof: usize,
        /// the shift σ
        shift: f64,
    },
    /// The mass matrix is not positive definite (dense path).
    #[error(
        "M is not positive definite (non-positive pivot at DOF {dof}); every DOF needs mass for the dense solver"
    )]
    MassNotPositiveDefinite {
        /// DOF index of the failed pivot
        dof: usize,
    },
    /// The Sturm sequence check found a different number of eigenvalues below the check shift.
    #[error(
        "Sturm check failed: {expected} eigenvalues lie below σ = {shift:e} rad²/s² but {found} were found; modes were missed"
    )]
    MissedModes {
        /// eigenvalues below `shift` according to the inertia of K − σM
        expected: usize,
        /// eigenvalues below `shift` that were found
        found: usize,
        /// the check shift σ_c
        shift: f64,
    },
    /// The iteration did not converge within `max_restarts`.
    #[error(
        "Lanczos did not converge: {converged} of {wanted} modes converged after {restarts} restarts (worst relative residual {worst_residual:e})"
    )]
    NoConvergence {
        /// modes converged
        converged: usize,
        /// modes wanted (rigid + elastic)
        wanted: usize,
        /// restarts done
        restarts: usize,
        /// worst relative residual among the wanted ones
        worst_residual: f64,
    },
    /// The Ritz pairs converged but a true relative residual stays above both the target and
    /// its rounding floor, also at the tightest tolerance.
    #[error(
        "the modes converged but the worst relative residual stays at {worst_residual:e}, above the target {target:e} and above the rounding floor {floor:e} of that mode; loosen the residual target or check the model's conditioning (very stiff springs, near-mechanisms)"
    )]
    ResidualNotMet {
        /// worst relative residual reached
        worst_residual: f64,
        /// the residual target
        target: f64,
        /// the rounding floor of the worst mode
        floor: f64,
    },
    /// More modes requested than the model has.
    #[error("{wanted} modes requested but the model has only {n} DOFs")]
    TooFewDofs {
        /// DOFs of the model
        n: usize,
        /// modes wanted
        wanted: usize,
    },
    /// A factorisation or dense decomposition failed for another reason.
    #[error("factorisation failed: {0}")]
    Factorization(String),
}

/// Parameters of the eigen-solver, with their defaults.
#[derive(Clone, Debug)]
pub struct EigenParams {
    /// Number of **elastic** modes wanted (rigid-body modes are found and reported in addition).
    /// Default 6.
    pub n_modes: usize,
    /// Shift σ in rad²/s². `None` (default) picks `σ = −shift_factor · s` with the spectral scale
    /// `s = tr(K)/tr(M)`, which keeps `K − σM` positive definite for free–free models.
    pub shift: Option<f64>,
    /// Relative size of the automatic shift, `σ = −shift_factor · tr(K)/tr(M)`. Default 1e-6.
    pub shift_factor: f64,
    /// Block size `b` of the Lanczos iteration: each pass over the factor serves `b` vectors.
    /// Should be at least the largest expected multiplicity. Default 6.
    pub block_size: usize,
    /// Convergence tolerance of a Ritz pair of the shift-inverted operator:
    /// `‖A⁻¹Mx − θx‖_M ≤ tolerance·|θ|`. Tightened automatically until `residual_target` is met.
    /// Default 1e-8 (the true residuals are checked independently).
    pub tolerance: f64,
    /// Required relative residual `‖Kφ − λMφ‖ / ‖Kφ‖` of every reported mode. Default 1e-8.
    pub residual_target: f64,
    /// Maximum number of thick restarts. Default 100.
    pub max_restarts: usize,
    /// Maximum Lanczos basis size (columns). `None`: `max(4·nev + b, nev + 3b)` rounded up to blocks,
    /// with `nev = n_modes + 7`.
    pub max_basis: Option<usize>,
    /// A mode is rigid when `|λ| ≤ rigid_tolerance · tr(K)/tr(M)`. Default 1e-10.
    pub rigid_tolerance: f64,
    /// A pivot `|d_j| ≤ pivot_tolerance·|a_jj|` marks `K − σM` singular. Default 1e-13.
    pub pivot_tolerance: f64,
    /// Eigenvalues closer than `cluster_tolerance` (relative) are one cluster: a cluster cut by
    /// the requested count is reported whole, so the Sturm check is well defined. Default 1e-6.
    pub cluster_tolerance: f64,
    /// Fill-reducing ordering. Default [`Ordering::Metis`].
    pub ordering: Ordering,
    /// Factorisation used for indefinite shifts and the Sturm check. Default [`FactorKind::Lblt`].
    pub indefinite_factor: FactorKind,
    /// Parallelism of factorisation, solves and products. Default `Par::Seq` (faster on 2 cores
    /// for these factorisations, see `shared/notes/faer-0.24.md`).
    pub par: Par,
    /// Refuse a shift at which `K − σM` is not positive definite instead of switching to
    /// the indefinite factorisation: for supported structures shifted at σ = 0, where an
    /// indefinite or singular `K` means the supports do not hold the structure. Default false.
    pub require_definite: bool,
    /// Seed of the start block. Default 0x5EED.
    pub seed: u64,
    /// `Some((s, c))`: `K − sM` is known to have `c` negative pivots, from a factorisation the
    /// caller has already made (`fem reduce --cutoff` counts the modes below its cutoff this
    /// way). When every reported eigenvalue lies below `s` and `c` of them were reported, that
    /// is the Sturm check and `K − σ_c M` is not factored; otherwise (fewer reported: missed, or
    /// not asked for) the factored check decides. `s` must be finite. Default `None`.
    pub count_below: Option<(f64, usize)>,
    /// Known null vectors of `K` (`n × r`, any basis of their span; `K x = 0` to rounding),
    /// the rigid-body motions of a free structure: the iteration runs `M`-orthogonal to
    /// their span and reports them, `M`-orthonormalised, as the first rigid-body modes, with
    /// their Rayleigh quotients and residuals; a null vector the caller did not know of (a
    /// second free part, a mechanism) is still found and reported rigid. The Sturm check
    /// counts them among the eigenvalues below its shift. If a Rayleigh–Ritz pair on their
    /// span is not a null vector (`|λ|` above the rigid-body threshold or a relative residual
    /// above 1e-8) nothing is deflated and the iteration finds the rigid-body modes itself
    /// ([`EigenInfo::deflated`] is then 0). Ignored by the dense solver, which finds them
    /// anyway. Default `None`.
    pub deflate: Option<Mat<f64>>,
}

impl Default for EigenParams {
    fn default() -> Self {
        Self {
            n_modes: 6,
            shift: None,
            shift_factor: 1e-6,
            block_size: 6,
            tolerance: 1e-8,
            residual_target: 1e-8,
            max_restarts: 100,
            max_basis: None,
            rigid_tolerance: 1e-10,
            pivot_tolerance: 1e-13,
            cluster_tolerance: 1e-6,
            ordering: Ordering::Metis,
            indefinite_factor: FactorKind::Lblt,
            par: Par::Seq,
            require_definite: false,
            seed: 0x5EED,
            count_below: None,
            deflate: None,
        }
    }
}

/// Diagnostics of a solve.
#[derive(Clone, Debug, Default)]
pub struct EigenInfo {
    /// Lanczos block steps (each one block solve).
    pub iterations: usize,
    /// Null vectors deflated from the iteration ([`EigenParams::deflate`]).
    pub deflated: usize,
    /// Thick restarts.
    pub restarts: usize,
    /// Numeric factorisations (iteration shift, retries, Sturm check).
    pub factorizations: usize,
    /// Right-hand sides solved with the factor (columns, not blocks).
    pub solves: usize,
    /// Sparse matrix–vector products (columns) with K or M.
    pub matvecs: usize,
    /// Shifts used for the iteration, in order.
    pub shifts: Vec<f64>,
    /// Negative pivots of `K − σ_c M` (eigenvalues below σ_c), or the count of
    /// [`EigenParams::count_below`] when that settled the check.
    pub sturm_count: usize,
    /// The check shift σ_c (rad²/s²), or the shift of [`EigenParams::count_below`].
    pub sturm_shift: f64,
    /// Restarts from scratch after a failed Sturm check (see
    /// [`solve_sparse_with_symbolic`]); the counters and times include the failed attempts.
    pub sturm_retries: usize,
    /// Non-zeros of `L`.
    pub nnz_l: usize,
    /// Flop count of one numeric factorisation.
    pub factor_flops: f64,
    /// Symbolic analysis time.
    pub symbolic_time: Duration,
    /// Numeric factorisation time (all factorisations, Sturm check included).
    pub factorization_time: Duration,
    /// Iteration time (solves, products, orthogonalisation, Ritz extraction, residuals).
    pub iteration_time: Duration,
    /// Time in the triangular solves (part of `iteration_time`).
    pub solve_time: Duration,
    /// Time orthogonalising new blocks (part of `iteration_time`, `M` products included).
    pub orthogonalization_time: Duration,
    /// Time in Rayleigh–Ritz, restarts, Ritz vector extraction and residuals (part of
    /// `iteration_time`).
    pub ritz_time: Duration,
    /// Per reported mode, the rounding floor of its relative residual (see
    /// [`residual_floors`]), computed only when some mode's residual missed
    /// `residual_target`: such a mode is accepted when its residual is below its floor, the
    /// best any floating-point vector can show for this model. Empty otherwise.
    pub residual_floors: Vec<f64>,
}

/// Result of an eigen solve: the lowest `n_rigid + n_elastic` eigenpairs.
#[derive(Clone, Debug)]
pub struct EigenSolution {
    /// Eigenvalues `λ = ω²` (rad²/s²), ascending; the first `n_rigid` are rigid-body modes.
    pub eigenvalues: Vec<f64>,
    /// Frequencies `√max(λ,0)/2π` (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Mode shapes, `n × len`, mass-normalised: `ΦᵀMΦ = I`.
    pub vectors: Mat<f64>,
    /// Number of rigid-body modes (`|λ| ≤ rigid_tolerance·s`), at the start of the list.
    pub n_rigid: usize,
    /// Per mode: `‖Kφ − λMφ‖ / ‖Kφ‖` for elastic modes and `‖Kφ − λMφ‖ / (s‖Mφ‖)` for rigid
    /// ones, with `s = tr(K)/tr(M)` (for a rigid mode `Kφ ≈ 0`, so `‖Kφ‖` is no scale).
    pub relative_residuals: Vec<f64>,
    /// Diagnostics.
    pub info: EigenInfo,
}

impl EigenSolution {
    /// Number of elastic modes reported.
    pub fn n_elastic(&self) -> usize {
        self.eigenvalues.len() - self.n_rigid
    }
    /// Eigenvalues of the elastic modes.
    pub fn elastic_eigenvalues(&self) -> &[f64] {
        &self.eigenvalues[self.n_rigid..]
    }
    /// Frequencies (Hz) of the elastic modes.
    pub fn elastic_frequencies_hz(&self) -> &[f64] {
        &self.frequencies_hz[self.n_rigid..]
    }
}

/// Participation factors and effective modal masses.
#[derive(Clone, Debug)]
pub struct Participation {
    /// `Γ = Φᵀ M R` (modes × directions); for mass-normalised `Φ`.
    pub factors: Mat<f64>,
    /// `m_eff = Γ²` elementwise (kg for translations, kg·m² for rotations).
    pub effective_mass: Mat<f64>,
    /// `diag(Rᵀ M R)`: total rigid-body mass (inertia) per direction; `Σ_modes m_eff` tends to it.
    pub total_mass: Vec<f64>,
}

/// Participation factors `Γ = Φᵀ M R` and effective masses `m_eff,ij = Γ_ij²` for mass-normalised
/// mode shapes `Φ` (n × modes) and a rigid-body influence matrix `R` (n × d, usually d = 6:
/// unit translations X, Y, Z and unit rotations about a reference point; build it from node
/// coordinates with [`rigid_body_influence`]). Chopra, *Dynamics of Structures*, §13.2.
///
/// # Errors
/// [`EigenError::DimensionMismatch`] if the row counts disagree.
pub fn participation(
    m_lower: SparseColMatRef<'_, usize, f64>,
    phi: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    par: Par,
) -> Result<Participation, EigenError> {
    let n = m_lower.nrows();
    if phi.nrows() != n || r.nrows() != n || m_lower.ncols() != n {
        return Err(EigenError::DimensionMismatch {
            k: (phi.nrows(), r.nrows()),
            m: (n, m_lower.ncols()),
        });
    }
    let mr = sym_lower_mul(m_lower, r, par);
    let mut factors = Mat::<f64>::zeros(phi.ncols(), mr.ncols());
    faer::linalg::matmul::matmul(
        factors.as_mut(),
        faer::Accum::Replace,
        phi.transpose(),
        mr.as_ref(),
        1.0,
        par,
    );
    let effective_mass = Mat::from_fn(factors.nrows(), factors.ncols(), |i, j| {
        factors[(i, j)].powi(2)
    });
    let total_mass = (0..r.ncols())
        .map(|j| r.col(j).transpose() * mr.col(j))
        .collect();
    Ok(Participation {
        factors,
        effective_mass,
        total_mass,
    })
}

/// Rigid-body influence matrix `R` (n × 6) of nodes with 6 DOFs each (ux, uy, uz, rx, ry, rz),
/// for node coordinates `coords` (m) and a reference point `origin`: column `d < 3` is a unit
/// translation along axis `d`; column `3 + d` is a unit rotation `e_d` about `origin`, giving
/// the displacement `e_d × (x − origin)` and the rotation `e_d`.
pub fn rigid_body_influence(coords: &[[f64; 3]], origin: [f64; 3]) -> Mat<f64> {
    let n = 6 * coords.len();
    let mut r = Mat::zeros(n, 6);
    for (a, x) in coords.iter().enumerate() {
        let d = [x[0] - origin[0], x[1] - origin[1], x[2] - origin[2]];
        let b = 6 * a;
        for t in 0..3 {
            r[(b + t, t)] = 1.0;
            r[(b + 3 + t, 3 + t)] = 1.0;
        }
        // e_x × d = (0, −d_z, d_y); e_y × d = (d_z, 0, −d_x); e_z × d = (−d_y, d_x, 0)
        r[(b + 1, 3)] = -d[2];
        r[(b + 2, 3)] = d[1];
        r[(b, 4)] = d[2];
        r[(b + 2, 4)] = -d[0];
        r[(b, 5)] = -d[1];
        r[(b + 1, 5)] = d[0];
    }
    r
}

/// `tr(K)/tr(M)` from lower triangles: the spectral scale used for the automatic shift, the
/// rigid-mode threshold and the rigid-mode residual denominator.
pub(crate) fn spectral_scale(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> f64 {
    let tr = |a: SparseColMatRef<'_, usize, f64>| {
        let s = a.symbolic();
        let mut t = 0.0;
        for j in 0..a.ncols() {
            for p in s.col_range(j) {
                if s.row_idx()[p] == j {
                    t += a.val()[p];
                }
            }
        }
        t
    };
    let (tk, tm) = (tr(k), tr(m));
    if tm > 0.0 && tk > 0.0 { tk / tm } else { 1.0 }
}

/// Frequencies in Hz from eigenvalues in rad²/s².
pub(crate) fn to_hz(l: &[f64]) -> Vec<f64> {
    l.iter()
        .map(|&v| v.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect()
}

/// Rounding floor of the relative residuals: for each pair,
/// `√p·ε · ‖ |K||φ| + |λ||M||φ| ‖ / d` (`p` the most non-zeros in a row of `K` or `M`, `d` the
/// residual's denominator, see [`EigenSolution::relative_residuals`]).
///
/// Computing `r = Kφ − λMφ` in floating point, or merely storing `φ` rounded, perturbs each
/// component by up to `γ_p (|K||φ| + |λ||M||φ|)` with `γ_p ≈ p·ε` in the worst case (Higham,
/// *Accuracy and Stability of Numerical Algorithms*, 2nd ed., 2002, §3.5) and typically by
/// `√p·ε` times that (the probabilistic bound of Higham & Mary, *SIAM J. Sci. Comput.* 41
/// (2019) A2815), which is the floor used here: residuals below it cannot be resolved. For
/// thin shells with drilling and rotary DOFs `|K||φ|` is far larger than `Kφ` (stiff membrane
/// terms cancel), so on fine meshes the floor rises towards the 1e-8 target.
pub(crate) fn residual_floors(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    lambda: &[f64],
    phi: MatRef<'_, f64>,
    n_rigid: usize,
    scale: f64,
) -> Vec<f64> {
    // most entries in a row of the symmetric matrix: below-diagonal column counts plus the
    // same row's entries left of the diagonal, bounded by twice the longest stored column
    let p = |a: SparseColMatRef<'_, usize, f64>| {
        (0..a.ncols())
            .map(|j| a.symbolic().col_range(j).len())
            .max()
            .unwrap_or(0)
            * 2
    };
    let gamma = (p(k).max(p(m)) as f64).sqrt() * f64::EPSILON;
    let phia = Mat::<f64>::from_fn(phi.nrows(), phi.ncols(), |i, j| phi[(i, j)].abs());
    // on the 150k cabinet these four products with copied |K|, |M| patterns took 2.4 s on
    // one thread; in parallel with copies of the values 1.5 s, without them 0.6 s
    let par = spmv::PAR_CHUNKED;
    // the node blocks found once for the four products (K and M share their pattern when
    // they come from the assembler)
    let k_op = spmv::SymLower::new(k.symbolic());
    let m_op = if k_op.serves(m) {
        k_op.clone()
    } else {
        spmv::SymLower::new(m.symbolic())
    };
    let kp = k_op.mul(k, phi, par);
    let mp = m_op.mul(m, phi, par);
    // |K| |φ| and |M| |φ| with the absolute values taken as the entries are read (copies of
    // |K| and |M| were 390 MB of fresh pages on the 150k cabinet, 0.8 s here)
    let abs_mul = |op: &spmv::SymLower<'_>, a: SparseColMatRef<'_, usize, f64>| {
        let mut out = Mat::<f64>::zeros(phia.nrows(), phia.ncols());
        op.matmat_abs(a, phia.as_ref(), out.as_mut(), par);
        out
    };
    let (kap, map) = (abs_mul(&k_op, k), abs_mul(&m_op, m));
    (0..lambda.len())
        .map(|i| {
            let bound = kap.col(i) + map.col(i) * faer::Scale(lambda[i].abs());
            let den = if i < n_rigid {
                scale * tall::col_norm(mp.col(i))
            } else {
                tall::col_norm(kp.col(i))
            };
            gamma * tall::col_norm(bound.as_ref()) / den.max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// Relative residuals of eigenpairs (see [`EigenSolution::relative_residuals`]).
pub(crate) fn residuals(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    lambda: &[f64],
    phi: MatRef<'_, f64>,
    n_rigid: usize,
    scale: f64,
    par: Par,
) -> Vec<f64> {
    let kp = sym_lower_mul(k, phi, par);
    let mp = sym_lower_mul(m, phi, par);
    (0..lambda.len())
        .map(|i| {
            let r = kp.col(i) - mp.col(i) * faer::Scale(lambda[i]);
            let den = if i < n_rigid {
                scale * tall::col_norm(mp.col(i))
            } else {
                tall::col_norm(kp.col(i))
            };
            tall::col_norm(r.as_ref()) / den.max(f64::MIN_POSITIVE)
        })
        .collect()
}
