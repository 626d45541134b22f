//! Shift-invert block Lanczos in the `M` inner product with thick restarts and a Sturm check.
//!
//! **Spectral transformation** (Ericsson & Ruhe, *Math. Comp.* 35 (1980) 1251): with
//! `A = K − σM`, the operator `Op = A⁻¹M` is self-adjoint in `⟨x, y⟩_M = xᵀMy` and
//! `Kφ = λMφ ⇔ Op φ = θ φ` with `θ = 1/(λ − σ)`; the eigenvalues nearest σ become the largest
//! `|θ|` and converge first.
//!
//! **Block Lanczos with full reorthogonalisation** (Grimes, Lewis & Simon, 1994): an
//! `M`-orthonormal basis `V = [V₀ V₁ …]` of blocks of `b` columns, with `W = MV` stored, satisfies
//! `Op V_m = V_m T_m + V_{m+1} B_m E_mᵀ`, `T_m = V_mᵀ M Op V_m = W_mᵀ A⁻¹ W_m`. Each step solves
//! `U = A⁻¹ W_j` (b right-hand sides, one pass over the factor), orthogonalises `U` against all
//! of `V` twice (classical Gram–Schmidt, "twice is enough", Giraud et al. 2005), whose
//! coefficients are the new column block of `T`, and `M`-orthonormalises the rest by modified
//! Gram–Schmidt, whose triangle is `B_m`. A rank-deficient block (an invariant subspace) is
//! refilled with random vectors orthogonal to `V`.
//!
//! **Thick restart** (Krylov–Schur; Stewart 2001, Wu & Simon 2000): with `T_m = YΘYᵀ`, a Ritz
//! pair `(θ_i, V_m y_i)` has residual `‖Op x − θx‖_M = ‖B_m E_mᵀ y_i‖`; it is converged when
//! that is `≤ tol·|θ_i|`. On restart the wanted Ritz vectors `V_m Y_k` are kept with
//! `T = diag(Θ_k)` and the coupling `B_m E_mᵀ Y_k` to the last block, which is carried over.
//!
//! **Completion**: the Ritz values are ranked by `|θ|`; the leading run of converged ones must
//! contain every eigenvalue below σ (the inertia of the first factorisation), `n_modes` elastic
//! ones (`|λ| > rigid_tolerance·s`), any eigenvalues clustered with the last of them, and one
//! more (a guard). The reported pairs get Rayleigh quotients `λ = φᵀKφ` and their true relative
//! residuals are checked against `residual_target`. The pairs that miss it get up to three
//! steps of block inverse iteration with a Rayleigh–Ritz step on their span (Bathe, *Finite
//! Element Procedures*, §11.6), M-orthogonalised against the pairs that meet it, which are
//! locked; if one still misses, the tolerance is tightened 100× and the iteration goes on.
//! Finally `K − σ_c M` is factored at `σ_c` halfway between the highest reported eigenvalue
//! and the guard, and its negative pivot count must equal the number reported; a count the
//! caller already knows ([`EigenParams::count_below`]) replaces that factorisation when every
//! reported eigenvalue lies below its shift and exactly that many were reported.
//!
//! **Performance notes** (37k-quad cabinet clamped at the feet, 221,280 DOFs, nnz(L) 65.1 M,
//! 7.2e10 flop per factorisation; `cargo run --release -p fem --example eigen_bench --
//! meshes/cabinet_37k.msh --fix feet [...]`, single runs on the shared 2-core machine at load
//! average 7–9, so absolute times are about 2× those of a quiet machine; compare rows):
//!
//! | change | predicted | measured |
//! | --- | --- | --- |
//! | dense products (`Wᵀx`, `V·Y`, Ritz) with the explicit `par` instead of faer's `*` (global rayon pool; 14 % of profile samples were its barrier) | orthogonalisation −50 % | orthogonalisation 12.5 s → 1.9 s, iteration 20.0 s → 9.3 s |
//! | node-graph (supervariable) AMD instead of DOF-graph AMD | ordering 1.1 s → 0.3 s, same fill | identical nnz(L) (faer's AMD already merges the 6 DOFs of a node), symbolic time within noise: no gain |
//! | default basis `max(2·nev, nev+3b)` = 36 → `4·nev + b` = 60 columns | restarts 4 → 1, Ritz time −50 % | restarts 4 → 0, Ritz 2.1–2.5 s → 1.1 s, same 72 solves |
//! | block size 6 → 8 (basis 64) / 12 | fewer passes over L, −20 % solve time | 84 solves, solve 4.2 → 3.7 s, iteration unchanged within noise; b = 12: 102 solves, slower. Kept 6 |
//! | `Par::rayon(0)` for factorisation, solves and products | −30 % on 2 cores (quiet) | under load 2× slower (factor 16.3 s vs 9.5 s): kept `Par::Seq` |
//! | Sturm factorisation by LDLᵀ or LLᵀ-speed kernels instead of LBLᵀ | −10 % of one factorisation | LLᵀ 3.72 s, LBLᵀ 4.17 s, LDLᵀ 3.64 s: not changed (LBLᵀ kept for a robust inertia) |
//! | block size 4 with the AVX-512 solve kernels (later session, quiet host) | fewer vectors | clamped: 70 instead of 90 solves, iteration 2.39–2.66 s against 2.90–3.08 s (three pairs); free–free 2.86–3.50 against 2.97–3.68 s; the 37k reduction and the 150k cabinet within noise: kept 6 (a block narrower than a multiplicity, such as the six rigid-body modes, leaves the rest to rounding) |
//! | free–free basis sized with the six rigid-body modes counted in `nev` (`fem modal`, 84 instead of 60 columns; later session) | no thick restart | 37k free–free: 102 → 96 solves, restarts 2 → 0, Lanczos 2.73–3.91 → 2.53–3.74 s (four interleaved pairs), basis +85 MB |
//! | Ritz refinement of the pairs above the residual target only, the others locked and the refined ones M-orthogonalised against them (later session) | fewer solves and products | 37k clamped: 90 → 87 solves (3 of 6 pairs refined) |
//! | free–free: the rigid-body motions deflated ([`EigenParams::deflate`]), basis `5·nev + b` (later session, `fem modal --thickness 0.7mm`) | six fewer wanted pairs, a narrower basis | 90 → 83 solves, 84 + 6 → 72 + 6 columns, Lanczos within its spread (three pairs); with the rest of that session's work free–free 5.28–6.20 → 4.90–5.43 s |
//! | `M·U` by the AVX-512F node-block kernel with the blocks kept ([`SymLower`], later session) | `M·U` 25–33 → ~10 ms | 13–14 ms on two cores; orthogonalisation 0.53–0.66 → 0.43–0.50 s (three pairs) |
//! | shift inside the wanted cluster (`eigen_bench --shift-hz F`, one run each) | faster convergence | σ at 50 Hz: 66 solves, at 60.5 Hz (just above the 6th mode, 59.7 Hz): 78, against 90 at σ = 0; above the 6th mode the iteration's own inertia would be the Sturm count, one factorisation fewer. Not adopted: it needs an estimate of the 6th eigenvalue before the first factorisation |
//!
//! Craig–Bampton of `cabinet_10k` (58,944 interior DOFs, 20 fixed-interface modes at σ = 0,
//! nnz(L) 12.5 M; `cargo run --release -p fem --example reduce_bench -- meshes/cabinet_10k.msh`,
//! machine at load 3–7, so compare counts rather than seconds):
//!
//! | change | predicted | measured |
//! | --- | --- | --- |
//! | the caller's `LLᵀ` at σ = 0 reused ([`solve_sparse_with_factor`]) | −1 factorisation | 3 → 2 factorisations per reduction (identical modes) |
//! | completion checked on the small `T` after every block, not only on a full basis | fewer solves | 162 → 146 right-hand sides |
//! | first CGS pass against the last two blocks only, full second pass | orthogonalisation −40 % | orthogonalisation 1.0–1.5 s → 0.6–0.9 s |
//! | residuals from the `Kφ`, `Mφ` of the Rayleigh quotients; refinement returns its `Kφ`, `Mφ` | −4 products of 21 columns | Ritz phase 0.9 → 0.5 s |
//! | basis 5·nev (Craig–Bampton only) | no thick restart | restarts 1 → 0, same 146 solves |
//! | tolerance 1e-6 instead of 1e-8 | fewer solves | more: 206 (the true residual then misses 1e-8, refinement and a restart follow): kept 1e-8 |
//! | block size 8 / 10 / 12 | fewer passes over L | 168 / 190 / 212 solves, no faster: kept 6 |
//! | Ritz refinement of the pairs above the residual target only (3 of 20 on the 37k; later session, `reduce_bench meshes/cabinet_37k.msh`) | −17 solves | 37k: 146 → 129 right-hand sides, iteration 4.46–4.72 → 3.78–4.34 s, Ritz phase 0.68–0.80 → 0.44–0.49 s (three interleaved pairs) |

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use faer::reborrow::{IntoConst, Reborrow, ReborrowMut};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, MatRef, Par, Side};

use super::factor::{FactorKind, ShiftedFactor, ShiftedSymbolic, SideJob};
use super::spmv::{PAR_CHUNKED, SymLower};
use super::tall;
use super::{EigenError, EigenInfo, EigenParams, EigenSolution, spectral_scale, to_hz};

/// Models with fewer DOFs than this go to the dense solver.
pub const DENSE_FALLBACK_DOFS: usize = 48;

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny seeded generator for the start block.
struct SplitMix(u64);
impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Lowest eigenpairs of `K φ = λ M φ` (K, M lower triangles) by shift-invert block Lanczos,
/// with rigid-body modes reported apart and a Sturm check; see the module docs.
///
/// Models with fewer than 48 DOFs are solved by [`solve_dense`](super::solve_dense).
///
/// # Errors
/// Input errors ([`EigenError::DimensionMismatch`], [`EigenError::NotLowerTriangular`],
/// [`EigenError::InvalidParameter`]), [`EigenError::SingularMatrix`] when `K − σM` is singular
/// (e.g. σ = 0 with a mechanism), [`EigenError::NoConvergence`], [`EigenError::MissedModes`].
pub fn solve_sparse(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
) -> Result<EigenSolution, EigenError> {
    let n = super::factor::check_pencil(k, m)?;
    if n < DENSE_FALLBACK_DOFS {
        return super::solve_dense(k, m, params);
    }
    let sym = ShiftedSymbolic::new(k, m, &params.ordering)?;
    solve_sparse_with_symbolic(&sym, k, m, params)
}

fn check_params(p: &EigenParams) -> Result<(), EigenError> {
    let bad = |name, reason: &str| {
        Err(EigenError::InvalidParameter {
            name,
            reason: reason.into(),
        })
    };
    if p.n_modes == 0 {
        return bad("n_modes", "at least one elastic mode must be requested");
    }
    if p.count_below.is_some_and(|(s, _)| !s.is_finite()) {
        return bad("count_below", "the shift of a known count must be finite");
    }
    if p.block_size == 0 {
        return bad("block_size", "must be at least 1");
    }
    if !(p.tolerance > 0.0 && p.tolerance < 1.0) {
        return bad("tolerance", "must lie in (0, 1)");
    }
    if p.residual_target.is_nan() || p.residual_target <= 0.0 {
        return bad("residual_target", "must be positive");
    }
    if let Some(s) = p.shift
        && !s.is_finite()
    {
        return bad("shift", "must be finite");
    }
    if !(p.rigid_tolerance >= 0.0 && p.cluster_tolerance >= 0.0 && p.pivot_tolerance >= 0.0) {
        return bad("rigid_tolerance", "tolerances must be non-negative");
    }
    Ok(())
}

/// Factor at σ: `LLᵀ` first, the indefinite factorisation if `A` is not positive definite.
fn factor_at<'s>(
    sym: &'s ShiftedSymbolic,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    sigma: f64,
    params: &EigenParams,
    info: &mut EigenInfo,
    side: SideJob<'_>,
) -> Result<ShiftedFactor<'s>, EigenError> {
    info.factorizations += 1;
    let t = Instant::now();
    let r = match sym.factor_with_side(
        k,
        m,
        sigma,
        FactorKind::Llt,
        params.pivot_tolerance,
        params.par,
        side,
    ) {
        Err(EigenError::NotPositiveDefinite { .. }) if !params.require_definite => {
            info.factorizations += 1;
            sym.factor_with_side(
                k,
                m,
                sigma,
                params.indefinite_factor,
                params.pivot_tolerance,
                params.par,
                side,
            )
        }
        r => r,
    };
    info.factorization_time += t.elapsed();
    r
}

/// Sturm sequence check: factors `K − σ_c M` and compares its number of negative pivots with
/// the number of `eigenvalues` below `sigma_c`. Returns the count when they agree.
///
/// # Errors
/// [`EigenError::MissedModes`] when they differ; factorisation errors.
pub fn sturm_check(
    sym: &ShiftedSymbolic,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    eigenvalues: &[f64],
    sigma_c: f64,
    params: &EigenParams,
) -> Result<usize, EigenError> {
    let mut info = EigenInfo::default();
    sturm_inner(sym, k, m, eigenvalues, sigma_c, params, &mut info)
}

/// The number of eigenvalues of `K φ = λ M φ` below `shift` (Sylvester's law of inertia):
/// the negative pivots of `K − shift·M`, factored with `params.indefinite_factor` as the Sturm
/// check factors it; the factor is dropped. Used for that check and for the mode counts of a
/// cutoff frequency (`fem modal --cutoff`, `fem reduce --cutoff`).
///
/// # Errors
/// Factorisation errors ([`EigenError::SingularMatrix`] when `shift` is an eigenvalue to
/// rounding).
pub fn count_below(
    sym: &ShiftedSymbolic,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    shift: f64,
    params: &EigenParams,
) -> Result<usize, EigenError> {
    let f = sym.factor(
        k,
        m,
        shift,
        params.indefinite_factor,
        params.pivot_tolerance,
        params.par,
    )?;
    Ok(f.inertia().negative)
}

fn sturm_inner(
    sym: &ShiftedSymbolic,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    eigenvalues: &[f64],
    sigma_c: f64,
    params: &EigenParams,
    info: &mut EigenInfo,
) -> Result<usize, EigenError> {
    info.factorizations += 1;
    let t = Instant::now();
    let expected = count_below(sym, k, m, sigma_c, params);
    info.factorization_time += t.elapsed();
    let expected = expected?;
    let found = eigenvalues.iter().filter(|&&l| l < sigma_c).count();
    info.sturm_count = expected;
    info.sturm_shift = sigma_c;
    if expected != found {
        return Err(EigenError::MissedModes {
            expected,
            found,
            shift: sigma_c,
        });
    }
    Ok(expected)
}

/// Counters and the factor used by the iteration.
struct Ctx<'a, 'f> {
    m: SparseColMatRef<'a, usize, f64>,
    /// `M`'s node blocks, found once for the iteration's products.
    m_op: &'f SymLower<'a>,
    /// The deflated null vectors `Q` (`M`-orthonormal) and `MQ`, projected out of every solve.
    deflate: Option<(MatRef<'f, f64>, MatRef<'f, f64>)>,
    factor: &'f ShiftedFactor<'f>,
    par: Par,
    solves: usize,
    matvecs: usize,
    solve_time: Duration,
    rng: SplitMix,
}

impl Ctx<'_, '_> {
    fn solve(&mut self, mut x: MatMut<'_, f64>) {
        let t = Instant::now();
        self.solves += x.ncols();
        self.factor.solve_in_place(x.rb_mut(), self.par);
        if let Some((q, mq)) = self.deflate {
            // x ← (I − Q Qᵀ M) x, twice: A⁻¹M maps span(Q) to itself, so the iteration
            // stays in its M-orthogonal complement up to rounding, which this removes
            for _ in 0..2 {
                tall::project(q, mq, x.rb_mut());
            }
        }
        self.solve_time += t.elapsed();
    }
    /// `out = M x`, on rayon's column chunks whatever `par` (faer's own parallelism; see
    /// [`PAR_CHUNKED`]): on the 37k cabinet a 6-column `M·U` takes 13–14 ms on two cores
    /// with the node blocks kept (30 ms on one thread with the row-major kernel).
    fn mul_m(&mut self, x: MatRef<'_, f64>, out: MatMut<'_, f64>) {
        self.matvecs += x.ncols();
        self.m_op.matmat(self.m, x, out, PAR_CHUNKED);
    }
}

/// `op(a) · b` with the explicit parallelism `par` (faer's `*` operator uses the global
/// parallelism, whose thread barriers cost more than the product on a loaded 2-core machine).
fn mm(a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(c.as_mut(), faer::Accum::Replace, a, b, 1.0, par);
    c
}

/// `x -= V (Wᵀ x)` twice; returns the accumulated coefficients `Wᵀ x` (p × b).
fn project_out(v: MatRef<'_, f64>, w: MatRef<'_, f64>, x: MatMut<'_, f64>) -> Mat<f64> {
    project_out_local_first(v, w, x, v.ncols())
}

/// Block classical Gram–Schmidt in two passes whose first pass runs over the last `local`
/// columns of `V` only, the second over all of them; returns the accumulated `Wᵀ x`.
///
/// In the Lanczos step `x = Op V_j`, the components along all but the last two blocks vanish
/// in exact arithmetic (`V_iᵀ M Op V_j = T_ij = 0` for `|i − j| > 1`) and are of the order of
/// the loss of orthogonality in floating point, so the first pass of CGS2 ("twice is enough",
/// Giraud, Langou & Rozložník 2005) only has large components to remove against the last two
/// blocks; the full second pass then removes the small rest to working precision, exactly as
/// CGS2's second pass. That halves the passes over the stored basis `V`, `W`.
fn project_out_local_first(
    v: MatRef<'_, f64>,
    w: MatRef<'_, f64>,
    mut x: MatMut<'_, f64>,
    local: usize,
) -> Mat<f64> {
    let p = v.ncols();
    let mut h = Mat::<f64>::zeros(p, x.ncols());
    if p == 0 {
        return h;
    }
    let l0 = p - local.min(p);
    for (from, ncols) in [(l0, p - l0), (0, p)] {
        let c = tall::project(v.subcols(from, ncols), w.subcols(from, ncols), x.rb_mut());
        let mut hs = h.as_mut().subrows_mut(from, ncols);
        hs += &c;
    }
    h
}

/// M-orthonormalises the columns of `u` (with `wu = M u` kept in step) by modified Gram–Schmidt
/// (two passes), against the basis `v`/`w` too for refilled columns. Returns `R` (b × b, upper
/// triangular) with `u_in = u_out R`; `ref_norm[c]` is the Euclidean norm of column `c` before any
/// orthogonalisation (a column that shrinks below 1e-10 of it is deflated and refilled).
fn m_orthonormalize(
    ctx: &mut Ctx<'_, '_>,
    v: MatRef<'_, f64>,
    w: MatRef<'_, f64>,
    mut u: MatMut<'_, f64>,
    mut wu: MatMut<'_, f64>,
    ref_norm: &[f64],
) -> Result<Mat<f64>, EigenError> {
    if let Some(r) = chol_qr2(u.rb_mut(), wu.rb_mut(), ref_norm) {
        return Ok(r);
    }
    let b = u.ncols();
    let n = u.nrows();
    let mut r = Mat::<f64>::zeros(b, b);
    for c in 0..b {
        let mut refilled = false;
        loop {
            for _ in 0..2 {
                for d in 0..c {
                    let coef = {
                        let (wd, _) = col_pair(wu.rb_mut(), d, c);
                        dot(wd, col_slice(u.rb(), c))
                    };
                    let (ud, uc) = col_pair(u.rb_mut(), d, c);
                    axpy(uc, -coef, ud);
                    let (wd, wc) = col_pair(wu.rb_mut(), d, c);
                    axpy(wc, -coef, wd);
                    if !refilled {
                        r[(d, c)] += coef;
                    }
                }
            }
            let nrm2 = dot(col_slice(u.rb(), c), col_slice(wu.rb(), c));
            let enorm = dot(col_slice(u.rb(), c), col_slice(u.rb(), c)).sqrt();
            let ok = nrm2 > 0.0
                && nrm2.is_finite()
                && enorm > 1e-10 * ref_norm[c].max(f64::MIN_POSITIVE);
            if ok {
                let nrm = nrm2.sqrt();
                if !refilled {
                    r[(c, c)] = nrm;
                }
                let s = 1.0 / nrm;
                u.rb_mut().col_mut(c).iter_mut().for_each(|x| *x *= s);
                wu.rb_mut().col_mut(c).iter_mut().for_each(|x| *x *= s);
                break;
            }
            if refilled {
                return Err(EigenError::Factorization(
                    "Lanczos basis exhausted: cannot extend the M-orthonormal basis (M singular?)"
                        .into(),
                ));
            }
            // deflation: refill with a random vector orthogonal to v and to u[:, ..c]
            refilled = true;
            let mut x = Mat::<f64>::from_fn(n, 1, |_, _| ctx.rng.next_f64());
            // purify: x = A⁻¹ M x keeps the vector in range(A⁻¹M)
            let mut mx = Mat::<f64>::zeros(n, 1);
            ctx.mul_m(x.as_ref(), mx.as_mut());
            x.copy_from(&mx);
            ctx.solve(x.as_mut());
            project_out(v, w, x.as_mut());
            ctx.mul_m(x.as_ref(), mx.as_mut());
            u.rb_mut().col_mut(c).copy_from(x.col(0));
            wu.rb_mut().col_mut(c).copy_from(mx.col(0));
        }
    }
    Ok(r)
}

/// `M`-orthonormalisation of a well-conditioned block by Cholesky QR, twice (CholQR2;
/// Fukaya, Nakatsukasa, Yanagisawa & Yamamoto, 2014; for a non-Euclidean inner product Lowery &
/// Langou, 2014): `G = uᵀ(Mu) = LLᵀ`, `u ← u L⁻ᵀ`, `Mu ← (Mu) L⁻ᵀ`, repeated once to restore
/// orthogonality to working precision. Returns `R = R₂R₁` (upper triangular, `u_in = u_out R`).
/// Two products over the tall block per pass instead of one per column pair of modified
/// Gram–Schmidt, and they run over row chunks in parallel ([`tall`]).
///
/// `None` (the caller falls back to modified Gram–Schmidt with deflation) when the block is
/// not safely of full rank: the first pass sees a column that keeps less than 1e-4 of its
/// `M`-norm against the columns before it (CholQR loses `cond(u)²` digits), or one whose
/// Euclidean norm shrank below 1e-10 of `ref_norm`, or a Cholesky breakdown.
fn chol_qr2(mut u: MatMut<'_, f64>, mut wu: MatMut<'_, f64>, ref_norm: &[f64]) -> Option<Mat<f64>> {
    let b = u.ncols();
    let mut r_total = Mat::<f64>::identity(b, b);
    for pass in 0..2 {
        let g = tall::at_b(u.as_ref(), wu.as_ref());
        let g = Mat::<f64>::from_fn(b, b, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
        if !g.as_ref().is_all_finite() {
            return None;
        }
        let llt = g.llt(Side::Lower).ok()?;
        let l = llt.L();
        if pass == 0 {
            for c in 0..b {
                let keep = l[(c, c)] * l[(c, c)] / g[(c, c)];
                let enorm = tall::col_norm(u.rb().col(c));
                let full_rank = keep >= 1e-8 && enorm > 1e-10 * ref_norm[c].max(f64::MIN_POSITIVE);
                if !full_rank {
                    return None;
                }
            }
        }
        // L⁻ᵀ (upper triangular) from L⁻¹
        let mut linv = Mat::<f64>::identity(b, b);
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, linv.as_mut(), Par::Seq);
        let linv_t = linv.transpose().to_owned();
        tall::mul_upper_in_place(u.as_mut(), linv_t.as_ref());
        tall::mul_upper_in_place(wu.as_mut(), linv_t.as_ref());
        let rt = l.transpose().to_owned();
        r_total = &rt * &r_total;
    }
    Some(r_total)
}

/// Column `c` as a contiguous slice.
fn col_slice(a: MatRef<'_, f64>, c: usize) -> &[f64] {
    a.col(c)
        .try_as_col_major()
        .expect("contiguous column")
        .as_slice()
}

/// Column `d < c` shared and column `c` mutable, as contiguous slices.
fn col_pair(a: MatMut<'_, f64>, d: usize, c: usize) -> (&[f64], &mut [f64]) {
    debug_assert!(d < c);
    let (left, right) = a.split_at_col_mut(c);
    let left = left.into_const();
    let l = left
        .col(d)
        .try_as_col_major()
        .expect("contiguous column")
        .as_slice();
    let r = right
        .col_mut(0)
        .try_as_col_major_mut()
        .expect("contiguous column")
        .as_slice_mut();
    (l, r)
}

/// `Σ a_i b_i` with four accumulators (vectorisable without reassociation flags).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, ra) = a.as_chunks::<4>();
    let (cb, rb) = b.as_chunks::<4>();
    for (x, y) in ca.iter().zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `y += a x`.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Like [`solve_sparse`] with a symbolic analysis computed by the caller (reused across calls
/// with the same pattern, e.g. design studies).
///
/// If the Sturm check fails (a Krylov space can miss a copy of a repeated eigenvalue, most
/// likely with a block smaller than the multiplicity), the solve is repeated from a new random
/// start block, larger by the number of missing modes, up to [`STURM_RETRIES`] times; the
/// number of retries is [`EigenInfo::sturm_retries`]. Only then is
/// [`EigenError::MissedModes`] returned.
///
/// # Errors
/// As [`solve_sparse`].
pub fn solve_sparse_with_symbolic(
    sym: &ShiftedSymbolic,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
) -> Result<EigenSolution, EigenError> {
    solve_with_retries::<(), NoWork>(sym, None, k, m, params, None).map(|(s, _)| s)
}

/// Like [`solve_sparse_with_symbolic`] with the iteration's factorisation of `K − σM` computed
/// by the caller (for example the `LLᵀ` of `K_ii` at σ = 0 that a Craig–Bampton reduction has
/// already used for its constraint modes): the iteration shift is `factor.shift()` and
/// `params.shift` is ignored. The factor is consumed and freed before the Sturm check's own
/// factorisation, so the peak memory is that of [`solve_sparse_with_symbolic`]; a retry after a
/// failed Sturm check factors again. Same answer as [`solve_sparse_with_symbolic`] with
/// `params.shift = Some(factor.shift())` (same start block, same iteration).
///
/// # Errors
/// As [`solve_sparse`]; [`EigenError::InvalidParameter`] if `factor` does not belong to `sym`.
pub fn solve_sparse_with_factor<'s>(
    sym: &'s ShiftedSymbolic,
    factor: ShiftedFactor<'s>,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
) -> Result<EigenSolution, EigenError> {
    solve_sparse_with_factor_and(sym, factor, k, m, params, |_| ()).map(|(s, ())| s)
}

/// Like [`solve_sparse_with_factor`], and runs `work` on the converged, residual-checked modes
/// **concurrently with the Sturm check's factorisation** (`rayon::join`: on two cores the
/// check's sequential factorisation and the caller's post-processing overlap; when a known
/// count settles the check, [`EigenParams::count_below`], `work` simply follows it). `work`'s
/// result is returned only if the Sturm check passes; after a failed check the solve is
/// retried (see [`solve_sparse_with_symbolic`]) and `work` runs again on the new modes. The
/// solution's `info` seen by `work` lacks the Sturm check's factorisation and count.
///
/// # Errors
/// As [`solve_sparse_with_factor`].
pub fn solve_sparse_with_factor_and<'s, R, F>(
    sym: &'s ShiftedSymbolic,
    factor: ShiftedFactor<'s>,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
    work: F,
) -> Result<(EigenSolution, R), EigenError>
where
    R: Send,
    F: Fn(&EigenSolution) -> R + Sync,
{
    if !std::ptr::eq(factor.symbolic(), sym) {
        return Err(EigenError::InvalidParameter {
            name: "factor",
            reason: "the factorisation was not made from this symbolic analysis".into(),
        });
    }
    let mut p = params.clone();
    p.shift = Some(factor.shift());
    let (sol, r) = solve_with_retries(sym, Some(factor), k, m, &p, Some(&work))?;
    Ok((sol, r.expect("work ran")))
}

type NoWork = fn(&EigenSolution);

fn solve_with_retries<'s, R, F>(
    sym: &'s ShiftedSymbolic,
    mut factor: Option<ShiftedFactor<'s>>,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
    work: Option<&F>,
) -> Result<(EigenSolution, Option<R>), EigenError>
where
    R: Send,
    F: Fn(&EigenSolution) -> R + Sync,
{
    let mut p = params.clone();
    let mut retries = 0;
    let mut spent = EigenInfo::default();
    loop {
        match solve_once(sym, factor.take(), k, m, &p, &mut spent, work) {
            Err(EigenError::MissedModes {
                expected, found, ..
            }) if retries < STURM_RETRIES => {
                retries += 1;
                p.block_size += expected.abs_diff(found).max(1);
                p.seed = p
                    .seed
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .wrapping_add(retries as u64);
            }
            Ok((mut sol, r)) => {
                sol.info.sturm_retries = retries;
                sym.release_buffers();
                return Ok((sol, r));
            }
            Err(e) => {
                sym.release_buffers();
                return Err(e);
            }
        }
    }
}

/// Maximum number of restarts from scratch after a failed Sturm check.
pub const STURM_RETRIES: usize = 2;

/// Block size `b` and basis columns `mcap` (a multiple of `b`) for `n` DOFs with
/// `nu_sigma` eigenvalues below the shift.
pub(super) fn basis_size(
    n: usize,
    params: &EigenParams,
    nu_sigma: usize,
) -> Result<(usize, usize), EigenError> {
    let b = params.block_size.min(n / 4).max(1);
    let nev0 = params.n_modes + 7 + nu_sigma;
    if nev0 + 2 * b > n {
        return Err(EigenError::TooFewDofs {
            n,
            wanted: nev0 + 2 * b,
        });
    }
    let mut mcap = params
        .max_basis
        .unwrap_or((4 * nev0 + b).max(nev0 + 3 * b))
        .max(nev0 + 2 * b);
    mcap = mcap.div_ceil(b) * b;
    if mcap + b > n {
        mcap = ((n - b) / b) * b;
    }
    Ok((b, mcap))
}

/// One solve; `spent` accumulates the work of failed attempts (added to the final info).
fn solve_once<'s, R, F>(
    sym: &'s ShiftedSymbolic,
    given: Option<ShiftedFactor<'s>>,
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
    spent: &mut EigenInfo,
    work: Option<&F>,
) -> Result<(EigenSolution, Option<R>), EigenError>
where
    R: Send,
    F: Fn(&EigenSolution) -> R + Sync,
{
    check_params(params)?;
    let n = super::factor::check_pencil(k, m)?;
    if n != sym.n() {
        return Err(EigenError::DimensionMismatch {
            k: (n, n),
            m: (sym.n(), sym.n()),
        });
    }
    let scale = spectral_scale(k, m);
    let rigid_thr = params.rigid_tolerance * scale;
    let sigma = params.shift.unwrap_or(-params.shift_factor * scale);
    let mut info = EigenInfo {
        symbolic_time: sym.time(),
        nnz_l: sym.nnz_l(),
        factor_flops: sym.flops(),
        shifts: vec![sigma],
        ..Default::default()
    };
    // the basis V and W is first touched beside the factorisation, on the core whose half
    // is factored first (a caller's factorisation may have done the same)
    let factor = match given {
        Some(f) => f,
        None => {
            let prefault = |other_done: &AtomicBool| sym.prefault_basis(params, other_done);
            factor_at(sym, k, m, sigma, params, &mut info, &prefault)?
        }
    };
    let nu_sigma = factor.inertia().negative;
    let t_iter = Instant::now();

    let (b, mcap) = basis_size(n, params, nu_sigma)?;
    // the node blocks of M, and of K (the same when they share their pattern, as the
    // assembled systems do)
    let m_op = SymLower::new(m.symbolic());
    let k_op = if m_op.serves(k) {
        m_op.clone()
    } else {
        SymLower::new(k.symbolic())
    };
    let deflated = match &params.deflate {
        Some(r) if r.nrows() != n => {
            return Err(EigenError::InvalidParameter {
                name: "deflate",
                reason: format!("{} rows for a model of {n} DOFs", r.nrows()),
            });
        }
        // vectors that are not null vectors (or not independent) are not deflated: the
        // iteration then finds the rigid-body modes itself
        Some(r) => deflation_basis(k, &k_op, m, &m_op, r.as_ref(), rigid_thr, scale),
        None => None,
    };
    info.deflated = deflated.as_ref().map_or(0, |d| d.lambda.len());
    let mut ctx = Ctx {
        m,
        m_op: &m_op,
        deflate: deflated.as_ref().map(|d| (d.q.as_ref(), d.mq.as_ref())),
        factor: &factor,
        par: params.par,
        solves: 0,
        matvecs: 0,
        solve_time: Duration::ZERO,
        rng: SplitMix(params.seed),
    };
    let cols = mcap + b;
    // V and W zero-filled on both cores: their first writes are page faults (37k cabinet:
    // 0.09 s on one thread, 0.05 s on two); the columns touched beside the factorisation
    // are kept
    let (mut v, mut w) = match sym.take_basis() {
        Some((mut v, mut w)) => {
            let zero = |_, _| 0.0;
            rayon::join(
                || v.resize_with(n, cols, zero),
                || w.resize_with(n, cols, zero),
            );
            (v, w)
        }
        None => rayon::join(|| Mat::<f64>::zeros(n, cols), || Mat::<f64>::zeros(n, cols)),
    };
    let mut t = Mat::<f64>::zeros(cols, cols);

    // start block: purified random block A⁻¹ M R
    {
        let r0 = Mat::<f64>::from_fn(n, b, |_, _| ctx.rng.next_f64());
        let mut u = Mat::<f64>::zeros(n, b);
        ctx.mul_m(r0.as_ref(), u.as_mut());
        ctx.solve(u.as_mut());
        let ref_norm = tall::col_norms(u.as_ref());
        let mut wu = Mat::<f64>::zeros(n, b);
        ctx.mul_m(u.as_ref(), wu.as_mut());
        let empty = Mat::<f64>::zeros(n, 0);
        m_orthonormalize(
            &mut ctx,
            empty.as_ref(),
            empty.as_ref(),
            u.as_mut(),
            wu.as_mut(),
            &ref_norm,
        )?;
        v.subcols_mut(0, b).copy_from(&u);
        w.subcols_mut(0, b).copy_from(&wu);
    }

    let mut j = 0usize; // complete columns; block [j, j+b) is the residual block
    let mut tol = params.tolerance;
    let mut restarts = 0usize;
    let mut worst_residual = f64::INFINITY;
    let mut best_complete_residual = f64::INFINITY;
    let mut last_converged;
    let wanted_base = params.n_modes + nu_sigma;
    // the wanted modes, the guard and one block of slack before an early check pays
    let early_check_from = (wanted_base + 2 + b).min(mcap);
    loop {
        // ---- expand the basis to mcap complete columns ----
        while j + b <= mcap {
            // the new block is built in its place in V and W (no n × b buffers and no copies
            // into the basis: 4 ms a step on the 37k cabinet)
            let (v_old, v_rest) = v.as_mut().split_at_col_mut(j + b);
            let mut u = v_rest.subcols_mut(0, b);
            u.copy_from(w.subcols(j, b));
            let (w_old, w_rest) = w.as_mut().split_at_col_mut(j + b);
            let (v_old, w_old) = (v_old.into_const(), w_old.into_const());
            let mut wu = w_rest.subcols_mut(0, b);
            ctx.solve(u.rb_mut());
            info.iterations += 1;
            let t_o = Instant::now();
            let ref_norm = tall::col_norms(u.rb());
            let h = project_out_local_first(v_old, w_old, u.rb_mut(), 2 * b);
            // T[0..j+b, j..j+b] = H (the diagonal block symmetrised)
            for c in 0..b {
                for i in 0..j {
                    t[(i, j + c)] = h[(i, c)];
                    t[(j + c, i)] = h[(i, c)];
                }
                for i in 0..b {
                    let s = 0.5 * (h[(j + i, c)] + h[(j + c, i)]);
                    t[(j + i, j + c)] = s;
                }
            }
            ctx.mul_m(u.rb(), wu.rb_mut());
            let r = m_orthonormalize(&mut ctx, v_old, w_old, u, wu, &ref_norm)?;
            for c in 0..b {
                for i in 0..b {
                    t[(j + b + i, j + c)] = r[(i, c)];
                    t[(j + c, j + b + i)] = r[(i, c)];
                }
            }
            j += b;
            info.orthogonalization_time += t_o.elapsed();
            // Early exit: a Rayleigh–Ritz on the small T (no n-sized work) once the basis can
            // hold the wanted modes; the full basis is not built when they have converged.
            if j + b <= mcap && j >= early_check_from {
                let t_e = Instant::now();
                let done = {
                    let tm = t.submatrix(0, 0, j, j).to_owned();
                    match tm.self_adjoint_eigen(Side::Lower) {
                        Ok(evd) => {
                            let theta: Vec<f64> =
                                (0..j).map(|i| evd.S().column_vector()[i]).collect();
                            let by = mm(t.submatrix(j, 0, b, j), evd.U(), ctx.par);
                            let rho: Vec<f64> = (0..j).map(|i| by.col(i).norm_l2()).collect();
                            select(&theta, &rho, sigma, tol, rigid_thr, nu_sigma, params).complete
                        }
                        Err(_) => false,
                    }
                };
                info.ritz_time += t_e.elapsed();
                if done {
                    break;
                }
            }
        }
        let t_r = Instant::now();

        // ---- Rayleigh–Ritz on T[0..j, 0..j] ----
        let tm = t.submatrix(0, 0, j, j).to_owned();
        let evd = tm
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| EigenError::Factorization(format!("projected eigenproblem: {e:?}")))?;
        let theta: Vec<f64> = (0..j).map(|i| evd.S().column_vector()[i]).collect();
        let y = evd.U().to_owned();
        let bfull = t.submatrix(j, 0, b, j).to_owned();
        let by = mm(bfull.as_ref(), y.as_ref(), ctx.par); // b × j
        let rho: Vec<f64> = (0..j).map(|i| by.col(i).norm_l2()).collect();
        let sel_info = select(&theta, &rho, sigma, tol, rigid_thr, nu_sigma, params);
        let Selection {
            order,
            lead,
            sel,
            n_rigid_c,
            count,
            complete,
        } = sel_info;
        let lam = |i: usize| sigma + 1.0 / theta[i];
        last_converged = lead.len();
        if complete {
            // ---- extract, refine by Rayleigh quotients, verify residuals ----
            let ysel = Mat::<f64>::from_fn(j, count, |r, c| y[(r, sel[c])]);
            let mut phi = tall::a_c(v.subcols(0, j), ysel.as_ref());
            let mut kp = k_op.mul(k, phi.as_ref(), PAR_CHUNKED);
            let mut mp = m_op.mul(m, phi.as_ref(), PAR_CHUNKED);
            ctx.matvecs += 2 * count;
            let mut lambda = Vec::with_capacity(count);
            for c in 0..count {
                let mm = phi.col(c).transpose() * mp.col(c);
                let kk = phi.col(c).transpose() * kp.col(c);
                lambda.push(kk / mm);
                let s = faer::Scale(1.0 / mm.sqrt());
                let mut pc = phi.col_mut(c);
                pc *= s;
                let mut kc = kp.col_mut(c);
                kc *= s;
                let mut mc = mp.col_mut(c);
                mc *= s;
            }
            let mut idx: Vec<usize> = (0..count).collect();
            idx.sort_by(|&a, &c| lambda[a].total_cmp(&lambda[c]));
            let lambda: Vec<f64> = idx.iter().map(|&i| lambda[i]).collect();
            // columns reordered in place (no n × count copies: element-wise `from_fn` copies of
            // the three blocks cost 0.29 s for 20 modes on the 37k cabinet)
            for a in [&mut phi, &mut kp, &mut mp] {
                tall::permute_cols_in_place(a.as_mut(), &idx);
            }
            let mut lambda = lambda;
            let mut n_rigid = lambda.iter().filter(|l| l.abs() <= rigid_thr).count();
            // K φ and M φ are at hand: the residuals need no further products
            let mut res = residuals_from(kp.as_ref(), mp.as_ref(), &lambda, n_rigid, scale);
            worst_residual = res.iter().copied().fold(0.0, f64::max);
            // Ill-conditioned pencils (shells: drilling and rotary DOFs put λ_max/λ₁ near
            // 1e11) can leave the Ritz vectors' true residual above the target although
            // the Ritz values have converged. One or two steps of block inverse iteration
            // with Rayleigh–Ritz (Bathe's subspace iteration step, *Finite Element
            // Procedures* §11.6) damp the components along stiff modes by θ_high/θ_low.
            let mut refine_steps = 0;
            // rounding floors of the current pairs (empty: not computed for them)
            let mut floors = Vec::new();
            let at_floor = |res: &[f64], floors: &[f64]| {
                res.iter()
                    .zip(floors)
                    .all(|(&r, &f)| r <= params.residual_target.max(f))
            };
            while worst_residual > params.residual_target
                && refine_steps < 3
                && count - n_rigid >= params.n_modes
            {
                if refine_steps > 0 {
                    // a step did not reach the target: refining further cannot resolve
                    // residuals that already lie at their rounding floor (the 150k cabinet
                    // spent two more steps, 2 s, for nothing)
                    floors = super::residual_floors(k, m, &lambda, phi.as_ref(), n_rigid, scale);
                    ctx.matvecs += 4 * count;
                    if at_floor(&res, &floors) {
                        break;
                    }
                }
                refine_steps += 1;
                // Only the pairs above their limit are refined; the others are locked. The
                // locked pairs go first (the columns of φ and Mφ reordered in place) and the new
                // vectors are M-orthogonalised against them, twice, before the Rayleigh–Ritz
                // step: inverse iteration amplifies their small components along lower modes,
                // which a Rayleigh–Ritz step on the new vectors alone could not remove. On the
                // 37k cabinet 3 of 6 pairs (`fem modal`) and 3 of 20 (`fem reduce`) need it.
                let limit = |i: usize| {
                    params
                        .residual_target
                        .max(floors.get(i).copied().unwrap_or(0.0))
                };
                let mut order: Vec<usize> = (0..count).filter(|&i| res[i] <= limit(i)).collect();
                let n_locked = order.len();
                order.extend((0..count).filter(|&i| res[i] > limit(i)));
                let n_new = count - n_locked;
                let reorder = |idx: &[usize], v: &mut Vec<f64>| {
                    *v = idx.iter().map(|&i| v[i]).collect();
                };
                for a in [&mut phi, &mut mp] {
                    tall::permute_cols_in_place(a.as_mut(), &order);
                }
                reorder(&order, &mut lambda);
                reorder(&order, &mut res);
                let mut x = mp.subcols(n_locked, n_new).to_owned();
                ctx.solve(x.as_mut());
                for _ in 0..2 {
                    tall::project(
                        phi.subcols(0, n_locked),
                        mp.subcols(0, n_locked),
                        x.as_mut(),
                    );
                }
                let refined = rayleigh_ritz((k, &k_op), (m, &m_op), x, ctx.par).and_then(
                    |(l2, p2, kp2, mp2)| {
                        ctx.matvecs += 2 * n_new;
                        let nr2 = l2.iter().filter(|l| l.abs() <= rigid_thr).count();
                        let r2 = residuals_from(kp2.as_ref(), mp2.as_ref(), &l2, nr2, scale);
                        let w2 = r2.iter().copied().fold(0.0, f64::max);
                        let w_locked = res[..n_locked].iter().copied().fold(0.0, f64::max);
                        (w2.max(w_locked) < worst_residual).then_some((
                            l2,
                            p2,
                            mp2,
                            r2,
                            w2.max(w_locked),
                        ))
                    },
                );
                // back to ascending eigenvalues: the refined order, or exactly the one before
                let improved = refined.is_some();
                let back: Vec<usize> = match refined {
                    Some((l2, p2, mp2, r2, w)) => {
                        phi.subcols_mut(n_locked, n_new).copy_from(&p2);
                        mp.subcols_mut(n_locked, n_new).copy_from(&mp2);
                        lambda[n_locked..].copy_from_slice(&l2);
                        res[n_locked..].copy_from_slice(&r2);
                        worst_residual = w;
                        floors.clear();
                        let mut idx: Vec<usize> = (0..count).collect();
                        idx.sort_by(|&a, &c| lambda[a].total_cmp(&lambda[c]));
                        idx
                    }
                    None => {
                        let mut inv = vec![0usize; count];
                        for (c, &i) in order.iter().enumerate() {
                            inv[i] = c;
                        }
                        inv
                    }
                };
                for a in [&mut phi, &mut mp] {
                    tall::permute_cols_in_place(a.as_mut(), &back);
                }
                reorder(&back, &mut lambda);
                reorder(&back, &mut res);
                n_rigid = lambda.iter().filter(|l| l.abs() <= rigid_thr).count();
                if !improved {
                    break;
                }
            }
            // a residual above the target is accepted only at the model's rounding floor
            if worst_residual <= params.residual_target {
                floors.clear();
            } else if floors.is_empty() && count - n_rigid >= params.n_modes {
                floors = super::residual_floors(k, m, &lambda, phi.as_ref(), n_rigid, scale);
                ctx.matvecs += 4 * count;
            }
            let accepted = res.iter().enumerate().all(|(i, &r)| {
                r <= params
                    .residual_target
                    .max(floors.get(i).copied().unwrap_or(0.0))
            });
            if accepted && count - n_rigid >= params.n_modes {
                info.residual_floors = floors;
                let guard = lam(sel[count]);
                let top = *lambda.last().unwrap_or(&sigma);
                let sigma_c = 0.5 * (top + guard);
                // the deflated null vectors go first, as rigid-body modes
                let (lambda, phi, res, n_rigid) = match &deflated {
                    Some(d) => {
                        let nd = d.lambda.len();
                        let mut all = Mat::<f64>::zeros(n, nd + phi.ncols());
                        all.subcols_mut(0, nd).copy_from(&d.q);
                        all.subcols_mut(nd, phi.ncols()).copy_from(&phi);
                        drop(phi);
                        let cat = |a: &[f64], b: Vec<f64>| a.iter().copied().chain(b).collect();
                        (
                            cat(&d.lambda, lambda),
                            all,
                            cat(&d.residuals, res),
                            n_rigid + nd,
                        )
                    }
                    None => (lambda, phi, res, n_rigid),
                };
                info.iteration_time = t_iter.elapsed();
                info.solves = ctx.solves;
                info.matvecs = ctx.matvecs;
                info.solve_time = ctx.solve_time;
                info.restarts = restarts;
                info.ritz_time += t_r.elapsed();
                // free the iteration factor and the basis before the Sturm factorisation
                drop(factor);
                drop(v);
                drop(w);
                info.factorizations += spent.factorizations;
                info.iterations += spent.iterations;
                info.restarts += spent.restarts;
                info.solves += spent.solves;
                info.matvecs += spent.matvecs;
                info.factorization_time += spent.factorization_time;
                info.iteration_time += spent.iteration_time;
                info.solve_time += spent.solve_time;
                info.orthogonalization_time += spent.orthogonalization_time;
                info.ritz_time += spent.ritz_time;
                let mut sol = EigenSolution {
                    frequencies_hz: to_hz(&lambda),
                    eigenvalues: lambda,
                    vectors: phi,
                    n_rigid,
                    relative_residuals: res,
                    info,
                };
                let mut sturm_info = EigenInfo::default();
                // A count the caller already knows settles the check when every reported
                // eigenvalue lies below its shift and that many were found: then none below
                // the highest reported one was missed. Any other case (fewer found: missed,
                // or merely not asked for) is decided by factoring K − σ_c M, beside `work`.
                let known = params.count_below.filter(|&(s, c)| {
                    sol.eigenvalues.iter().all(|&l| l < s) && sol.eigenvalues.len() == c
                });
                let (check, extra) = match known {
                    Some((s, count)) => {
                        sturm_info.sturm_count = count;
                        sturm_info.sturm_shift = s;
                        (Ok(count), work.map(|f| f(&sol)))
                    }
                    None => {
                        let check = |info: &mut EigenInfo| {
                            sturm_inner(sym, k, m, &sol.eigenvalues, sigma_c, params, info)
                        };
                        match work {
                            Some(f) => rayon::join(|| check(&mut sturm_info), || Some(f(&sol))),
                            None => (check(&mut sturm_info), None),
                        }
                    }
                };
                sol.info.factorizations += sturm_info.factorizations;
                sol.info.factorization_time += sturm_info.factorization_time;
                sol.info.sturm_count = sturm_info.sturm_count;
                sol.info.sturm_shift = sturm_info.sturm_shift;
                if let Err(e) = check {
                    *spent = sol.info;
                    return Err(e);
                }
                return Ok((sol, extra));
            }
            // at the tightest tolerance a further restart only repeats the same vectors
            if tol <= 1e-15 && worst_residual >= best_complete_residual {
                let worst = (0..res.len())
                    .max_by(|&a, &b| res[a].total_cmp(&res[b]))
                    .unwrap_or(0);
                return Err(EigenError::ResidualNotMet {
                    worst_residual,
                    target: params.residual_target,
                    floor: floors.get(worst).copied().unwrap_or(0.0),
                });
            }
            best_complete_residual = best_complete_residual.min(worst_residual);
            tol = (tol * 1e-2).max(1e-15);
        }

        // ---- thick restart ----
        if restarts >= params.max_restarts {
            return Err(EigenError::NoConvergence {
                converged: last_converged,
                wanted: wanted_base + n_rigid_c,
                restarts,
                worst_residual,
            });
        }
        restarts += 1;
        let n_rigid_ritz = (0..j).filter(|&i| lam(i).abs() <= rigid_thr * 1e3).count();
        let nev = (wanted_base + n_rigid_ritz.max(n_rigid_c) + 2).max(lead.len() + 1);
        let nkeep = (nev + (j - nev.min(j)) / 2).max(nev).min(j - b);
        let keep: Vec<usize> = order[..nkeep].to_vec();
        let yk = Mat::<f64>::from_fn(j, nkeep, |r, c| y[(r, keep[c])]);
        // V ← [V_j Y_k, V_res] and W alike, in place (nkeep + b ≤ j: the residual block's
        // new place does not overlap its old one)
        for x in [&mut v, &mut w] {
            tall::rotate_prefix_in_place(x.as_mut(), yk.as_ref());
            let (mut left, right) = x.as_mut().split_at_col_mut(j);
            left.rb_mut()
                .subcols_mut(nkeep, b)
                .copy_from(right.as_ref().subcols(0, b));
        }
        t.fill(0.0);
        for (c, &i) in keep.iter().enumerate() {
            t[(c, c)] = theta[i];
            for r in 0..b {
                t[(nkeep + r, c)] = by[(r, i)];
                t[(c, nkeep + r)] = by[(r, i)];
            }
        }
        j = nkeep;
        info.ritz_time += t_r.elapsed();
    }
}

/// Eigenvalues, `φ`, `Kφ` and `Mφ` of a Rayleigh–Ritz step.
type RitzBlock = (Vec<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// The deflated null vectors of [`EigenParams::deflate`] as modes: `M`-orthonormal and
/// rotated to diagonalise `QᵀKQ` (a Rayleigh–Ritz step on their span), with `MQ`, the
/// Rayleigh quotients and the residuals.
struct Deflated {
    q: Mat<f64>,
    mq: Mat<f64>,
    lambda: Vec<f64>,
    residuals: Vec<f64>,
}

/// [`Deflated`] from the caller's vectors `r` (`n` rows), or `None` when their columns are
/// not independent in the `M` inner product or a Rayleigh–Ritz pair on their span is not a
/// null vector (`|λ|` above the rigid-body threshold, or a relative residual above 1e-8): an
/// iteration run `M`-orthogonal to them could then skip a mode.
fn deflation_basis(
    k: SparseColMatRef<'_, usize, f64>,
    k_op: &SymLower<'_>,
    m: SparseColMatRef<'_, usize, f64>,
    m_op: &SymLower<'_>,
    r: MatRef<'_, f64>,
    rigid_thr: f64,
    scale: f64,
) -> Option<Deflated> {
    let (lambda, q, kq, mq) = rayleigh_ritz((k, k_op), (m, m_op), r.to_owned(), Par::Seq)?;
    let residuals = residuals_from(kq.as_ref(), mq.as_ref(), &lambda, lambda.len(), scale);
    let null = lambda
        .iter()
        .zip(&residuals)
        .all(|(&l, &res)| l.abs() <= rigid_thr && res <= 1e-8);
    null.then_some(Deflated {
        q,
        mq,
        lambda,
        residuals,
    })
}

/// Rayleigh–Ritz on the span of `x`: M-orthonormalise (Cholesky of `XᵀMX`), solve the small
/// symmetric problem `QᵀKQ u = λ u`, return the eigenvalues ascending, `φ = Q U`
/// (M-normalised), `Kφ = (KQ) U` and `Mφ = (MX) L⁻ᵀ U`. `None` if `XᵀMX` is not positive
/// definite. `x` is consumed: `Q` and `φ` take its place, and `MX`'s buffer becomes `Mφ`
/// (on this host every fresh n × c block costs its page faults, about 0.6 ms per MB).
fn rayleigh_ritz(
    (k, k_op): (SparseColMatRef<'_, usize, f64>, &SymLower<'_>),
    (m, m_op): (SparseColMatRef<'_, usize, f64>, &SymLower<'_>),
    x: Mat<f64>,
    par: Par,
) -> Option<RitzBlock> {
    let c = x.ncols();
    let mx = m_op.mul(m, x.as_ref(), PAR_CHUNKED);
    let g = tall::at_b(x.as_ref(), mx.as_ref());
    let g = Mat::<f64>::from_fn(c, c, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
    let llt = g.llt(faer::Side::Lower).ok()?;
    // Q = X L⁻ᵀ  ⇔  Qᵀ = L⁻¹ Xᵀ (and M Q = (M X) L⁻ᵀ alike), solved in place on the transposed
    // view (two explicit transposes of the n × c blocks cost 0.38 s for 20 modes on the 37k)
    let lower_solve = |mut a: Mat<f64>| {
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            llt.L(),
            a.as_mut().transpose_mut(),
            par,
        );
        a
    };
    let mut q = lower_solve(x);
    let mut mq = lower_solve(mx);
    let mut kq = k_op.mul(k, q.as_ref(), PAR_CHUNKED);
    let h = tall::at_b(q.as_ref(), kq.as_ref());
    let h = Mat::<f64>::from_fn(c, c, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
    let evd = h.self_adjoint_eigen(faer::Side::Lower).ok()?;
    let lam: Vec<f64> = (0..c).map(|i| evd.S().column_vector()[i]).collect();
    for a in [&mut q, &mut kq, &mut mq] {
        tall::rotate_prefix_in_place(a.as_mut(), evd.U());
    }
    Some((lam, q, kq, mq))
}

/// Relative residuals from `Kφ` and `Mφ` (see [`EigenSolution::relative_residuals`]).
fn residuals_from(
    kp: MatRef<'_, f64>,
    mp: MatRef<'_, f64>,
    lambda: &[f64],
    n_rigid: usize,
    scale: f64,
) -> Vec<f64> {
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

/// The Ritz values ranked for completion (see the module docs).
struct Selection {
    /// All Ritz indices by decreasing `|θ|`.
    order: Vec<usize>,
    /// The leading run of converged ones.
    lead: Vec<usize>,
    /// `lead` by ascending λ.
    sel: Vec<usize>,
    /// Rigid-body modes among `sel`.
    n_rigid_c: usize,
    /// Modes to report (rigid + `n_modes` + the rest of a cut cluster).
    count: usize,
    /// Whether `sel` holds every eigenvalue below σ, `count` modes and a guard.
    complete: bool,
}

fn select(
    theta: &[f64],
    rho: &[f64],
    sigma: f64,
    tol: f64,
    rigid_thr: f64,
    nu_sigma: usize,
    params: &EigenParams,
) -> Selection {
    let j = theta.len();
    let mut order: Vec<usize> = (0..j).collect();
    order.sort_by(|&a, &c| theta[c].abs().total_cmp(&theta[a].abs()));
    let lam = |i: usize| sigma + 1.0 / theta[i];
    let conv = |i: usize| rho[i] <= tol * theta[i].abs();
    let lead: Vec<usize> = order.iter().copied().take_while(|&i| conv(i)).collect();
    let n_neg = lead.iter().filter(|&&i| theta[i] < 0.0).count();
    let mut sel: Vec<usize> = lead.clone();
    sel.sort_by(|&a, &c| lam(a).total_cmp(&lam(c)));
    let n_rigid_c = sel.iter().filter(|&&i| lam(i).abs() <= rigid_thr).count();
    let mut count = n_rigid_c + params.n_modes;
    let mut complete = n_neg >= nu_sigma && count < sel.len();
    if complete {
        while count < sel.len() {
            let top = lam(sel[count - 1]);
            if (lam(sel[count]) - top).abs() <= params.cluster_tolerance * top.abs().max(rigid_thr)
            {
                count += 1;
            } else {
                break;
            }
        }
        complete = count < sel.len();
    }
    Selection {
        order,
        lead,
        sel,
        n_rigid_c,
        count,
        complete,
    }
}
