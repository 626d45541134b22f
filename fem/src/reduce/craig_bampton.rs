//! The Craig–Bampton reduction and its orthonormalisation.
//!
//! With the interface (boundary) DOFs `b` (6 per interface point) and the interior DOFs `i`
//! (Craig & Bampton, *AIAA J.* 6 (1968) 1313–1319; Craig & Kurdila, *Fundamentals of
//! Structural Dynamics*, §18.4):
//!
//! ```text
//! Ψ = −K_ii⁻¹ K_ib                   constraint modes (one LLᵀ of K_ii, nb right-hand sides)
//! K_ii Φ = M_ii Φ Λ,  ΦᵀM_iiΦ = I     fixed-interface modes (shift-invert Lanczos)
//! T = [I 0; Ψ Φ],  K̂ = TᵀKT,  M̂ = TᵀMT
//! ```
//!
//! `K̂` is formed from the block identities of `TᵀKT` (Craig & Kurdila §18.4): with
//! `K_ii Ψ = −K_ib` and `ΦᵀK_iiΦ = Λ`,
//!
//! ```text
//! K̂ = [K_bb + K_bi Ψ   0;  0   Λ]      (the interface Schur complement, the fixed-interface ω²)
//! ```
//!
//! so only `M̂ = TᵀMT` needs a product with a full matrix (one sparse-times-block product
//! `M T`, then one GEMM `Tᵀ(MT)`). In floating point the two forms differ by the solvers'
//! residuals only (the constraint solve's round-off, the Lanczos residual); the Schur
//! complement keeps a static interface load exact.
//!
//! Then, as an MNF is orthonormalised, the small pencil `K̂ q = ω² M̂ q` is solved densely
//! (spectral transformation with a small negative shift σ, so rigid-body modes of a free body
//! are allowed: `K̂ − σM̂ = LLᵀ`, `L⁻¹M̂L⁻ᵀ z = θ z`, `ω² = σ + 1/θ`, `q = L⁻ᵀz/√θ`) and the
//! retained shapes are `ψ = T Q` with `QᵀM̂Q = I`, `QᵀK̂Q = diag(ω²)`. The interface rows of
//! `T` are `[I 0]`, so the interface DOFs of every shape are the first `nb` rows of `Q`: the
//! interface motion is recovered exactly.
//!
//! **Work sharing.** One numeric `LLᵀ` of `K_ii` (σ = 0) gives the constraint modes and is the
//! Lanczos' iteration factor ([`solve_sparse_with_factor_and`]); the Sturm check's
//! factorisation (sequential) runs concurrently with the projection and the full-DOF shapes
//! ([`craig_bampton_with`]); in [`reduce`] the elements' stress operators and the mass
//! properties, which need no modes, are built concurrently with the whole eigen-solution.
//! With a cutoff frequency ([`ModeSelection::Cutoff`]) the factorisation at the cutoff that
//! counts the modes below it is the Sturm check too ([`EigenParams::count_below`]): when the
//! modes found all lie below the cutoff and all of them were found, none is factored at the
//! end (on the 37k cabinet with a 90 Hz cutoff, 14 modes: 7.3–8.3 → 6.9–7.3 s, two
//! interleaved pairs).

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Mat, MatRef, Side};

use super::body::{
    BodyInterface, BodyOptions, MassProperties, MeshSource, ReducedBody, RetainedMode, Units,
};
use super::damping::damping_ratios;
use super::spider::InterfaceSystem;
use super::stress_modes::StressOperators;
use super::{ModeSelection, ReduceError, ReduceOptions};
use crate::assembly::{lower_node_graph, quotient_graph_by};
use crate::constraint::DOF_NAMES;
use crate::eigen::metis::metis_nested_dissection_of_graph;
use crate::eigen::{
    EigenError, EigenInfo, EigenParams, FactorKind, Ordering, ShiftedSymbolic, SymLower,
    count_below, rigid_body_influence, solve_sparse_with_factor_and, solve_sparse_with_symbolic,
};
use crate::element::MassKind;
use crate::model::ShellModel;

/// The Craig–Bampton matrices and their orthonormalisation.
#[derive(Debug, Clone)]
pub struct CraigBampton {
    /// Boundary DOFs (6 per interface point).
    pub n_boundary: usize,
    /// Fixed-interface modes kept.
    pub n_modes: usize,
    /// Eigenvalues (rad²/s²) of the fixed-interface modes.
    pub fixed_interface_eigenvalues: Vec<f64>,
    /// `T` (new DOFs × N), columns: constraint modes then fixed-interface modes.
    pub t: Mat<f64>,
    /// `K̂ = TᵀKT` (N × N), from its block identities (module docs).
    pub k_hat: Mat<f64>,
    /// `M̂ = TᵀMT` (N × N).
    pub m_hat: Mat<f64>,
    /// Orthonormalising transformation `Q` (N × N), columns ascending in ω².
    pub q: Mat<f64>,
    /// ω² of each orthonormal shape (Rayleigh quotients `qᵀK̂q`).
    pub eigenvalues: Vec<f64>,
    /// Number of rigid-body shapes among them.
    pub n_rigid: usize,
    /// Fixed-interface eigen-solver diagnostics.
    pub eigen_info: EigenInfo,
    /// Wall time of the phases.
    pub timing: CraigBamptonTiming,
}

/// Wall time (s) of the phases of [`craig_bampton`].
#[derive(Debug, Clone, Copy, Default)]
pub struct CraigBamptonTiming {
    /// Splitting `K`, `M` into the interior blocks and `K_ib`.
    pub split_s: f64,
    /// Symbolic analysis (ordering, symbolic Cholesky) of `K_ii`; in [`reduce`] computed
    /// concurrently with the assembly, and so part of [`ReduceInfo::system_s`] too.
    pub symbolic_s: f64,
    /// The numeric `LLᵀ` of `K_ii` (shared by the constraint modes and the Lanczos).
    pub factor_s: f64,
    /// The constraint-mode solve with `nb` right-hand sides.
    pub constraint_solve_s: f64,
    /// Fixed-interface modes: Lanczos, refinement and Sturm check (its factorisation included;
    /// the projection and the caller's post-processing run concurrently with the check and are
    /// included too).
    pub fixed_modes_s: f64,
    /// `T`, `K̂ = TᵀKT`, `M̂ = TᵀMT` and the orthonormalisation.
    pub projection_s: f64,
}

/// Diagnostics and timing of a reduction.
#[derive(Debug, Clone, Default)]
pub struct ReduceInfo {
    /// DOFs after supports and spiders.
    pub n_dofs: usize,
    /// Interior DOFs.
    pub n_interior: usize,
    /// Boundary DOFs.
    pub n_boundary: usize,
    /// Fixed-interface modes kept.
    pub n_fixed_modes: usize,
    /// Assembly and spider elimination, with the interior's symbolic analysis beside them (s).
    pub system_s: f64,
    /// Craig–Bampton: constraint modes, fixed-interface modes, projection and
    /// orthonormalisation (s); the full-DOF shapes (overlapping the Sturm check) and the
    /// elements' stress operators and mass properties (concurrent with the eigen-solver) run
    /// inside this wall time.
    pub craig_bampton_s: f64,
    /// Of which the fixed-interface Lanczos iterations (s).
    pub eigen_s: f64,
    /// After the Craig–Bampton step: stress operators applied to the shapes, the body (s).
    pub recovery_s: f64,
    /// Everything (s).
    pub total_s: f64,
    /// The phases of the Craig–Bampton step.
    pub craig_bampton: CraigBamptonTiming,
    /// Full-DOF shapes `T Q` expanded through the spiders (s; overlaps the Sturm check).
    pub shapes_s: f64,
    /// Stress modes: the elements' stress operators (concurrent with the eigen-solver) and
    /// their application to the shapes (s).
    pub stress_s: f64,
    /// Mass properties (s; concurrent with the eigen-solver).
    pub mass_properties_s: f64,
    /// The fixed-interface eigen-solver's diagnostics (factorisations, solves, nnz(L), ...).
    pub eigen: EigenInfo,
}

/// Columns of `T` per sparse-times-block product in [`dense_sym_product`]: the product's
/// row-major copies of the block and its result stay at `n × 16` values instead of `n × N`.
const PRODUCT_BLOCK: usize = 16;

/// `TᵀAT` (symmetrised) for `A` stored as its lower triangle: `A T` one block of
/// [`PRODUCT_BLOCK`] columns at a time, each followed by one GEMM `Tᵀ(A T_block)`.
fn dense_sym_product(a: &SparseColMat<usize, f64>, t: MatRef<'_, f64>, par: faer::Par) -> Mat<f64> {
    let nn = t.ncols();
    let mut p = Mat::<f64>::zeros(nn, nn);
    let mut at = Mat::<f64>::zeros(t.nrows(), PRODUCT_BLOCK.min(nn));
    let op = SymLower::new(a.symbolic());
    for j0 in (0..nn).step_by(PRODUCT_BLOCK) {
        let w = PRODUCT_BLOCK.min(nn - j0);
        op.matmat(
            a.as_ref(),
            t.subcols(j0, w),
            at.as_mut().subcols_mut(0, w),
            par,
        );
        p.as_mut()
            .subcols_mut(j0, w)
            .copy_from(t.transpose() * at.as_ref().subcols(0, w));
    }
    Mat::from_fn(nn, nn, |i, j| 0.5 * (p[(i, j)] + p[(j, i)]))
}

/// Reduce the interface system: constraint modes, fixed-interface modes, projection and
/// orthonormalisation.
///
/// # Errors
/// [`ReduceError::SingularInterior`] if `K_ii` is singular (a part held by neither the
/// ground nor an interface point), [`ReduceError::Eigen`] for eigen-solver failures,
/// [`ReduceError::Options`] for a non-positive cutoff.
pub fn craig_bampton(
    sys: &InterfaceSystem,
    model: &ShellModel,
    modes: ModeSelection,
    params: &EigenParams,
) -> Result<CraigBampton, ReduceError> {
    craig_bampton_with(sys, model, modes, params, |_| Ok(())).map(|(cb, ())| cb)
}

/// [`craig_bampton`], and `after` on the result, run concurrently with the Sturm check of the
/// fixed-interface modes (the check's factorisation is sequential; on two cores the
/// projection, orthonormalisation and `after` overlap it; with a cutoff the count at the
/// cutoff is the check and `after` follows it). `after`'s result is returned only once the
/// check has passed.
///
/// # Errors
/// Those of [`craig_bampton`] and of `after`.
pub fn craig_bampton_with<R, F>(
    sys: &InterfaceSystem,
    model: &ShellModel,
    modes: ModeSelection,
    params: &EigenParams,
    after: F,
) -> Result<(CraigBampton, R), ReduceError>
where
    R: Send,
    F: Fn(&CraigBampton) -> Result<R, ReduceError> + Sync,
{
    craig_bampton_with_analysis(sys, model, modes, params, None, after)
}

/// The interior / interface split of the DOFs of an [`InterfaceSystem`].
struct Numbering {
    /// Position of each DOF among the interface DOFs (`usize::MAX` if interior).
    pos_b: Vec<usize>,
    /// Position of each DOF among the interior DOFs (`usize::MAX` if interface).
    pos_i: Vec<usize>,
    /// The interior DOFs, increasing.
    interior: Vec<usize>,
}

impl Numbering {
    fn of(sys: &InterfaceSystem) -> Result<Self, ReduceError> {
        let n = sys.n;
        let b = sys.boundary();
        let mut pos_b = vec![usize::MAX; n];
        for (k, &d) in b.iter().enumerate() {
            pos_b[d] = k;
        }
        let mut pos_i = vec![usize::MAX; n];
        let mut interior = Vec::with_capacity(n - b.len());
        for d in 0..n {
            if pos_b[d] == usize::MAX {
                pos_i[d] = interior.len();
                interior.push(d);
            }
        }
        if interior.is_empty() {
            return Err(ReduceError::Options(
                "every DOF is an interface DOF: nothing to reduce".into(),
            ));
        }
        Ok(Numbering {
            pos_b,
            pos_i,
            interior,
        })
    }

    /// The interior block's pattern: the interior rows of each interior column, in order
    /// (the interior numbering is increasing, so they stay sorted). The numeric split in
    /// [`craig_bampton_with_analysis`] keeps exactly these entries.
    /// The interior DOFs' quotient graph from the element node graph `lower` (see
    /// [`crate::assembly::DofMap::node_graph`]): a vertex per node with interior DOFs, which
    /// the numbering gives consecutive interior indices in node order. Their couplings are
    /// those of the original `K` (the spiders' transformation changes only the rows and
    /// columns of their points, which are interface DOFs), so this is the graph METIS would
    /// find in `K_ii`'s pattern. `None` if some node's interior DOFs are not consecutive
    /// in node order (then the pattern's supervariables are ordered instead).
    fn node_graph(
        &self,
        sys: &InterfaceSystem,
        lower: &[Vec<u32>],
    ) -> Option<(Vec<usize>, Vec<usize>, Vec<usize>)> {
        let nn = lower.len();
        let mut count = vec![0usize; nn];
        let mut next = 0usize;
        for (node, c) in count.iter_mut().enumerate() {
            for k in 0..6 {
                let Some(i) = sys.new_index_of_full(6 * node + k).map(|d| self.pos_i[d]) else {
                    continue;
                };
                if i == usize::MAX {
                    continue;
                }
                if i != next {
                    return None;
                }
                next += 1;
                *c += 1;
            }
        }
        if next != self.interior.len() {
            return None;
        }
        Some(quotient_graph_by(lower, |n| count[n]))
    }

    fn interior_pattern(
        &self,
        a: SymbolicSparseColMatRef<'_, usize>,
    ) -> SymbolicSparseColMat<usize> {
        let ni = self.interior.len();
        let mut col_ptr = Vec::with_capacity(ni + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::with_capacity(a.compute_nnz());
        for &c in &self.interior {
            let rows = &a.row_idx()[a.col_range(c)];
            row_idx.extend(
                rows.iter()
                    .map(|&r| self.pos_i[r])
                    .filter(|&r| r != usize::MAX),
            );
            col_ptr.push(row_idx.len());
        }
        SymbolicSparseColMat::new_checked(ni, ni, col_ptr, None, row_idx)
    }
}

/// The symbolic analysis of `K_ii − σM_ii` from the patterns of the system's `K` and `M`
/// ([`InterfaceSystem::patterns`]) alone, so that [`reduce`] computes it while `K` and `M`
/// are assembled; [`craig_bampton_with_analysis`] takes it.
///
/// # Errors
/// As [`ShiftedSymbolic::from_patterns`]; [`ReduceError::Options`] if every DOF is an
/// interface DOF.
pub fn interior_analysis(
    sys: &InterfaceSystem,
    k: SymbolicSparseColMatRef<'_, usize>,
    m: SymbolicSparseColMatRef<'_, usize>,
    params: &EigenParams,
) -> Result<ShiftedSymbolic, ReduceError> {
    let num = Numbering::of(sys)?;
    let kp = num.interior_pattern(k);
    let same = k.col_ptr() == m.col_ptr() && k.row_idx() == m.row_idx();
    let mp = (!same).then(|| num.interior_pattern(m));
    let mp = mp.as_ref().map_or(kp.as_ref(), |p| p.as_ref());
    Ok(ShiftedSymbolic::from_patterns(
        kp.as_ref(),
        mp,
        &params.ordering,
    )?)
}

/// [`interior_analysis`] with `K`'s and `M`'s patterns made by `patterns` (the spiders'
/// transformation of the assembler's pattern), and, for [`Ordering::Metis`], METIS on the
/// interior's node graph ([`Numbering::node_graph`], from the elements) while they are made:
/// the same order as METIS on `K_ii`'s pattern, without the pass over it that finds the
/// supervariables, and started before the pattern is there (as `fem modal` does).
///
/// # Errors
/// As [`interior_analysis`].
fn interior_analysis_on_graph<P>(
    sys: &InterfaceSystem,
    model: &ShellModel,
    patterns: P,
    params: &EigenParams,
) -> Result<ShiftedSymbolic, ReduceError>
where
    P: FnOnce() -> Option<(SymbolicSparseColMat<usize>, SymbolicSparseColMat<usize>)> + Send,
{
    let analyse = |k: SymbolicSparseColMatRef<'_, usize>, m: SymbolicSparseColMatRef<'_, usize>| {
        interior_analysis(sys, k, m, params)
    };
    if !matches!(params.ordering, Ordering::Metis) {
        return match patterns() {
            Some((kp, mp)) => analyse(kp.as_ref(), mp.as_ref()),
            None => analyse(sys.assembler.pattern(), sys.assembler.pattern()),
        };
    }
    let num = Numbering::of(sys)?;
    let t = Instant::now();
    let (order, pats) = rayon::join(
        || {
            let lower = lower_node_graph(model);
            num.node_graph(sys, &lower).map(|(start, ptr, adj)| {
                (
                    metis_nested_dissection_of_graph(&start, &ptr, adj),
                    t.elapsed(),
                )
            })
        },
        || {
            let pats = patterns();
            let (k, m) = match &pats {
                Some((kp, mp)) => (kp.as_ref(), mp.as_ref()),
                None => (sys.assembler.pattern(), sys.assembler.pattern()),
            };
            let kp = num.interior_pattern(k);
            let same = k.col_ptr() == m.col_ptr() && k.row_idx() == m.row_idx();
            let mp = (!same).then(|| num.interior_pattern(m));
            (kp, mp)
        },
    );
    let (kp, mp) = pats;
    let mp = mp.as_ref().map_or(kp.as_ref(), |p| p.as_ref());
    match order {
        Some((fwd, spent)) => Ok(ShiftedSymbolic::from_patterns_with_nd_order(
            kp.as_ref(),
            mp,
            fwd?,
            spent,
        )?),
        None => Ok(ShiftedSymbolic::from_patterns(
            kp.as_ref(),
            mp,
            &params.ordering,
        )?),
    }
}

/// [`craig_bampton_with`], with the symbolic analysis of `K_ii` given ([`interior_analysis`])
/// or `None` to compute it here. A given analysis that was not made for this `K_ii` and
/// `M_ii` (they must share its pattern) is not used: the analysis is computed anew. Whether
/// it was made with `params.ordering` is not checked (the modes do not depend on the
/// ordering, only the cost does).
///
/// # Errors
/// As [`craig_bampton_with`].
pub fn craig_bampton_with_analysis<R, F>(
    sys: &InterfaceSystem,
    model: &ShellModel,
    modes: ModeSelection,
    params: &EigenParams,
    analysis: Option<ShiftedSymbolic>,
    after: F,
) -> Result<(CraigBampton, R), ReduceError>
where
    R: Send,
    F: Fn(&CraigBampton) -> Result<R, ReduceError> + Sync,
{
    let tt = Instant::now();
    let mut timing = CraigBamptonTiming::default();
    let n = sys.n;
    if sys.k.nrows() != n || sys.m.nrows() != n {
        return Err(ReduceError::Options(
            "the interface system has no K and M: InterfaceSystem::resolve needs \
             InterfaceSystem::set_matrices before the reduction"
                .into(),
        ));
    }
    let b = sys.boundary();
    let nb = b.len();
    let Numbering {
        pos_b,
        pos_i,
        interior,
    } = Numbering::of(sys)?;
    let ni = interior.len();
    // K_ii, M_ii (lower) and K_ib (dense).
    // The interior numbering is increasing, so the interior rows of each interior column keep
    // their sorted order: the blocks are cut out in place, without a triplet sort. When K and M
    // share their pattern (no point mass off it), M_ii's values go on K_ii's pattern.
    let (ks, ms) = (sys.k.symbolic(), sys.m.symbolic());
    let shared = ks.col_ptr() == ms.col_ptr()
        && ks.row_idx() == ms.row_idx()
        && ks.col_nnz().is_none()
        && ms.col_nnz().is_none();
    let split = |a: &SparseColMat<usize, f64>, kib: Option<&mut Mat<f64>>, pattern: bool| {
        let s = a.symbolic();
        let mut kib = kib;
        let mut col_ptr = Vec::with_capacity(if pattern { ni + 1 } else { 0 });
        col_ptr.push(0usize);
        let mut row_idx = Vec::with_capacity(if pattern { a.compute_nnz() } else { 0 });
        let mut vals = Vec::with_capacity(a.compute_nnz());
        for c in 0..n {
            let ic = pos_i[c];
            for p in s.col_range(c) {
                let r = s.row_idx()[p];
                let v = a.val()[p];
                let ir = pos_i[r];
                match (ir != usize::MAX, ic != usize::MAX) {
                    (true, true) => {
                        if pattern {
                            row_idx.push(ir);
                        }
                        vals.push(v);
                    }
                    (true, false) => {
                        if let Some(m) = kib.as_deref_mut() {
                            m[(ir, pos_b[c])] += v;
                        }
                    }
                    (false, true) => {
                        if let Some(m) = kib.as_deref_mut() {
                            m[(ic, pos_b[r])] += v;
                        }
                    }
                    (false, false) => {}
                }
            }
            if pattern && ic != usize::MAX {
                col_ptr.push(row_idx.len());
            }
        }
        let sym =
            pattern.then(|| SymbolicSparseColMat::new_checked(ni, ni, col_ptr, None, row_idx));
        (sym, vals)
    };
    let ((kii, kib), (mii_pattern, mii_values)) = rayon::join(
        || {
            let mut kib = Mat::<f64>::zeros(ni, nb);
            let (sym, vals) = split(&sys.k, Some(&mut kib), true);
            (SparseColMat::new(sym.expect("K_ii's pattern"), vals), kib)
        },
        || split(&sys.m, None, !shared),
    );
    let mii_own;
    let mii = match mii_pattern {
        Some(sym) => {
            mii_own = SparseColMat::new(sym, mii_values);
            mii_own.as_ref()
        }
        None => SparseColMatRef::new(kii.symbolic(), &mii_values),
    };

    let singular = |e: EigenError| match e {
        EigenError::SingularMatrix { dof, .. } | EigenError::NotPositiveDefinite { dof, .. } => {
            let (node, dof) = sys.describe(model, interior[dof]);
            ReduceError::SingularInterior { node, dof }
        }
        e => ReduceError::Eigen(e),
    };
    timing.split_s = tt.elapsed().as_secs_f64();
    let tt = Instant::now();
    let sym = match analysis {
        Some(a) if a.is_for(kii.as_ref(), mii) => a,
        _ => ShiftedSymbolic::new(kii.as_ref(), mii, &params.ordering)?,
    };
    timing.symbolic_s = tt.elapsed().as_secs_f64();
    // Constraint modes Ψ = −K_ii⁻¹ K_ib: one factorisation, nb right-hand sides. The same
    // LLᵀ of K_ii (σ = 0) is the fixed-interface Lanczos' iteration factor.
    let tt = Instant::now();
    let mut psi = Mat::from_fn(ni, nb, |i, j| -kib[(i, j)]);
    // the fixed-interface Lanczos' parameters for `n_wanted` modes
    let lanczos_params = |n_wanted: usize| {
        let mut p = params.clone();
        p.n_modes = n_wanted;
        // A basis of 5·nev columns (the eigen-solver's default is 4·nev + b): the 20 modes of
        // the cabinets then converge without a thick restart (whose V·Y products cost more
        // than the extra columns), and the completion check stops the basis early otherwise.
        p.max_basis = p.max_basis.or(Some(5 * (n_wanted + 7) + p.block_size));
        p
    };
    // with a mode count, that Lanczos' basis (501 MB on the 37k cabinet) is first touched
    // beside this factorisation, which is its iteration factor
    let early = match (modes, params.shift) {
        (ModeSelection::Count(c), None | Some(0.0)) if c > 0 => Some(lanczos_params(c)),
        _ => None,
    };
    let prefault = |done: &AtomicBool| {
        if let Some(p) = &early {
            sym.prefault_basis(p, done);
        }
    };
    let f0 = sym
        .factor_with_side(
            kii.as_ref(),
            mii,
            0.0,
            FactorKind::Llt,
            params.pivot_tolerance,
            params.par,
            &prefault,
        )
        .map_err(singular)?;
    timing.factor_s = tt.elapsed().as_secs_f64();
    let tt = Instant::now();
    f0.solve_in_place(psi.as_mut(), params.par);
    // K̂_cc = K_bb + K_bi Ψ, the interface Schur complement (K_ib is not kept).
    let k_cc = {
        let s = sys.k.symbolic();
        let mut k_cc = kib.transpose() * &psi;
        drop(kib);
        for (kc, &c) in b.iter().enumerate() {
            for p in s.col_range(c) {
                let kr = pos_b[s.row_idx()[p]];
                if kr != usize::MAX {
                    let v = sys.k.val()[p];
                    k_cc[(kr, kc)] += v;
                    if kr != kc {
                        k_cc[(kc, kr)] += v;
                    }
                }
            }
        }
        Mat::from_fn(nb, nb, |i, j| 0.5 * (k_cc[(i, j)] + k_cc[(j, i)]))
    };
    timing.constraint_solve_s = tt.elapsed().as_secs_f64();
    let tt = Instant::now();
    // Fixed-interface modes.
    // with a cutoff, the count of modes below it (the inertia at the cutoff) is also the
    // Sturm check of the fixed-interface modes: no second factorisation at the end
    let (n_wanted, cutoff_shift) = match modes {
        ModeSelection::Count(c) => (c, None),
        ModeSelection::Cutoff(fc) => {
            if !(fc.is_finite() && fc > 0.0) {
                return Err(ReduceError::Options(format!(
                    "cutoff frequency {fc} Hz must be positive"
                )));
            }
            let sigma = (2.0 * std::f64::consts::PI * fc).powi(2);
            let count = count_below(&sym, kii.as_ref(), mii, sigma, params).map_err(singular)?;
            (count, Some(sigma))
        }
    };
    // T = [I 0; Ψ Φ], K̂ = TᵀKT, M̂ = TᵀMT, orthonormalisation, then the caller's `after`.
    let project = |phi: MatRef<'_, f64>,
                   lambda: &[f64],
                   eigen_info: &EigenInfo|
     -> Result<(CraigBampton, R), ReduceError> {
        let tp = Instant::now();
        let nm = phi.ncols();
        let nn = nb + nm;
        // column by column: each scatters one interior column through `interior`
        let mut t = Mat::<f64>::zeros(n, nn);
        for k in 0..nn {
            let src = if k < nb { psi.col(k) } else { phi.col(k - nb) };
            let mut dst = t.col_mut(k);
            for (i, &d) in interior.iter().enumerate() {
                dst[d] = src[i];
            }
            if k < nb {
                dst[b[k]] = 1.0;
            }
        }
        // K̂ = TᵀKT by its block identities (see the module docs): only M̂ needs a product
        // with the full matrix.
        let mut k_hat = Mat::<f64>::zeros(nn, nn);
        k_hat.as_mut().submatrix_mut(0, 0, nb, nb).copy_from(&k_cc);
        for (j, &l) in lambda.iter().enumerate() {
            k_hat[(nb + j, nb + j)] = l;
        }
        let m_hat = dense_sym_product(&sys.m, t.as_ref(), params.par);
        let (q, eigenvalues, n_rigid) = orthonormalise(&k_hat, &m_hat, params.rigid_tolerance)?;
        let cb = CraigBampton {
            n_boundary: nb,
            n_modes: nm,
            fixed_interface_eigenvalues: lambda.to_vec(),
            t,
            k_hat,
            m_hat,
            q,
            eigenvalues,
            n_rigid,
            eigen_info: eigen_info.clone(),
            timing: CraigBamptonTiming {
                projection_s: tp.elapsed().as_secs_f64(),
                ..Default::default()
            },
        };
        let r = after(&cb)?;
        Ok((cb, r))
    };
    let (mut cb, r) = if n_wanted == 0 {
        drop(f0);
        project(Mat::zeros(ni, 0).as_ref(), &[], &EigenInfo::default())?
    } else {
        let mut p = lanczos_params(n_wanted);
        p.count_below = cutoff_shift.map(|s| (s, n_wanted));
        // K_ii is positive definite (factored above), so shift at zero unless told otherwise
        match p.shift {
            None | Some(0.0) => {
                let (sol, res) =
                    solve_sparse_with_factor_and(&sym, f0, kii.as_ref(), mii, &p, |sol| {
                        project(sol.vectors.as_ref(), &sol.eigenvalues, &sol.info)
                    })
                    .map_err(singular)?;
                let (mut cb, r) = res?;
                cb.eigen_info = sol.info;
                (cb, r)
            }
            Some(_) => {
                drop(f0);
                let sol =
                    solve_sparse_with_symbolic(&sym, kii.as_ref(), mii, &p).map_err(singular)?;
                project(sol.vectors.as_ref(), &sol.eigenvalues, &sol.info)?
            }
        }
    };
    timing.fixed_modes_s = tt.elapsed().as_secs_f64();
    timing.projection_s = cb.timing.projection_s;
    cb.timing = timing;
    Ok((cb, r))
}

/// Dense `K̂ q = ω² M̂ q` by the spectral transformation (see the module docs), then one
/// Gram–Schmidt pass in M̂ and a Rayleigh–Ritz step on `ZᵀK̂Z`: returns `Q`
/// (`QᵀM̂Q = I`), the Rayleigh quotients ω² ascending and the number of rigid-body shapes
/// (`|ω²| ≤ max(rigid_tolerance, 1e-9) · tr(K̂)/tr(M̂)`, or the lowest `|ω²| ≤ 1e-10 ·
/// max|ω²|` when a gap of 1e6 separates them from the rest).
///
/// # Errors
/// [`ReduceError::Eigen`] if `K̂ − σM̂` is not positive definite or the decomposition fails.
pub fn orthonormalise(
    k: &Mat<f64>,
    m: &Mat<f64>,
    rigid_tolerance: f64,
) -> Result<(Mat<f64>, Vec<f64>, usize), ReduceError> {
    let n = k.nrows();
    let tr = |a: &Mat<f64>| (0..n).map(|i| a[(i, i)]).sum::<f64>();
    let s = if tr(m) > 0.0 && tr(k) > 0.0 {
        tr(k) / tr(m)
    } else {
        1.0
    };
    // σ below the rigid-body shapes' zero: −1e-6·s first, then 100× lower up to −s, since a
    // free body's rigid block of K̂ is zero only to the rounding of its cancellation (K_bb −
    // K_bi K_ii⁻¹ K_ib of stiff spiders), which can exceed 1e-6·s·M̂ (a 10 m plate free on
    // one interface point failed so). The Rayleigh–Ritz step below makes the result
    // independent of σ to rounding.
    let mut sigma = -1e-6 * s;
    let llt = loop {
        let a = Mat::from_fn(n, n, |i, j| k[(i, j)] - sigma * m[(i, j)]);
        match a.llt(Side::Lower) {
            Ok(llt) => break llt,
            Err(_) if sigma > -s => sigma *= 100.0,
            Err(_) => {
                return Err(ReduceError::Eigen(EigenError::NotPositiveDefinite {
                    dof: 0,
                    shift: sigma,
                }));
            }
        }
    };
    let l = llt.L().to_owned();
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let mut bm = m.clone();
    solve_lower_triangular_in_place(l.as_ref(), bm.as_mut(), faer::Par::Seq);
    let mut bt = bm.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), bt.as_mut(), faer::Par::Seq);
    let bsym = Mat::from_fn(n, n, |i, j| 0.5 * (bt[(i, j)] + bt[(j, i)]));
    let evd = bsym
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| ReduceError::Eigen(EigenError::Factorization(format!("{e:?}"))))?;
    let (u, th) = (evd.U(), evd.S().column_vector());
    // largest θ first = lowest ω²
    let mut z = Mat::from_fn(n, n, |i, j| u[(i, n - 1 - j)]);
    solve_upper_triangular_in_place(l.transpose(), z.as_mut(), faer::Par::Seq);
    for j in 0..n {
        let theta = th[n - 1 - j];
        let sc = 1.0 / theta.max(f64::MIN_POSITIVE).sqrt();
        for i in 0..n {
            z[(i, j)] *= sc;
        }
    }
    // Re-orthonormalise in M̂ (one Gram–Schmidt pass by a Cholesky of ZᵀM̂Z) and take the
    // Rayleigh quotients.
    let g = z.transpose() * m * &z;
    let g = Mat::from_fn(n, n, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
    if let Ok(lg) = g.llt(Side::Lower) {
        let lg = lg.L().to_owned();
        let mut zt = z.transpose().to_owned();
        solve_lower_triangular_in_place(lg.as_ref(), zt.as_mut(), faer::Par::Seq);
        z = zt.transpose().to_owned();
    }
    // Final Rayleigh–Ritz in the M̂-orthonormal basis: the standard symmetric problem
    // (ZᵀK̂Z) w = ω² w diagonalises the modal stiffness to round-off of its largest entry (the
    // spectral transformation alone leaves errors of ε·ω²/|σ| in the high shapes).
    let kz = z.transpose() * k * &z;
    let kz = Mat::from_fn(n, n, |i, j| 0.5 * (kz[(i, j)] + kz[(j, i)]));
    let evd = kz
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| ReduceError::Eigen(EigenError::Factorization(format!("{e:?}"))))?;
    let z = &z * evd.U();
    let lam: Vec<f64> = (0..n).map(|i| evd.S().column_vector()[i]).collect();
    // rigid: |ω²| ≤ max(rigid_tolerance, 1e-9)·s, or zero to the rounding of K̂'s rigid
    // block, which scales with the stiffest shapes (a 10 m plate free on one spider: rigid ω²
    // down to −4e-9 with s = 3.5e-4, the highest ω² 1.8e3, the lowest elastic 136): the
    // lowest |ω²| up to 1e-10 of the largest, where six orders of magnitude separate the last
    // of them from the next. An elastic shape would be taken for a rigid one only if it lay
    // 1e10 below the stiffest shape and 1e6 below the next one.
    let mut mag: Vec<f64> = lam.iter().map(|l| l.abs()).collect();
    mag.sort_by(f64::total_cmp);
    let top = mag.last().copied().unwrap_or(0.0);
    let mut thr = rigid_tolerance.max(1e-9) * s;
    let candidates = mag.iter().take_while(|&&v| v <= 1e-10 * top).count();
    if let Some(k) = (1..=candidates)
        .rev()
        .find(|&k| mag.get(k).is_none_or(|&next| next >= 1e6 * mag[k - 1]))
    {
        thr = thr.max(mag[k - 1]);
    }
    let n_rigid = lam.iter().filter(|l| l.abs() <= thr).count();
    Ok((z, lam, n_rigid))
}

fn row_major(a: MatRef<'_, f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(a.nrows() * a.ncols());
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            v.push(a[(i, j)]);
        }
    }
    v
}

/// Mass properties of the model plus the interface point masses: `Rᵀ M R` with the rigid-body
/// influence `R` about the origin, from the consistent (or lumped) mass without supports.
///
/// `Rᵀ M R = Σ_e R_eᵀ M_e R_e + Σ_p R_pᵀ M_p R_p` element by element (the assembly is a sum of
/// the same element matrices), so no global matrix is assembled: a parallel sum over the
/// elements.
fn mass_properties(
    model: &ShellModel,
    sys: &InterfaceSystem,
    opts: &ReduceOptions,
    mass: MassKind,
) -> Result<MassProperties, ReduceError> {
    use crate::model::ShellElement;
    use rayon::prelude::*;
    let node_r = |n: u32| {
        let p = model.mesh.nodes[n as usize];
        rigid_body_influence(&[[p.x, p.y, p.z]], [0.0; 3])
    };
    // The rigid-body influence of a node at x about the origin, rows ux..rz, columns the
    // rigid motions (translations, rotations): [I −[x]×; 0 I] (as `rigid_body_influence`).
    fn rigid_rows(x: &nalgebra::Point3<f64>) -> nalgebra::SMatrix<f64, 6, 6> {
        let mut r = nalgebra::SMatrix::<f64, 6, 6>::identity();
        // u = t + θ × x:  ux: θy z − θz y;  uy: θz x − θx z;  uz: θx y − θy x
        r[(0, 4)] = x.z;
        r[(0, 5)] = -x.y;
        r[(1, 3)] = -x.z;
        r[(1, 5)] = x.x;
        r[(2, 3)] = x.y;
        r[(2, 4)] = -x.x;
        r
    }
    // R_eᵀ M_e R_e for an element matrix over `nodes` (6 DOFs each).
    fn rmr_of<const D: usize>(
        me: &nalgebra::SMatrix<f64, D, D>,
        nodes: &[u32],
        model: &ShellModel,
    ) -> nalgebra::SMatrix<f64, 6, 6> {
        let mut re = nalgebra::SMatrix::<f64, D, 6>::zeros();
        for (a, &n) in nodes.iter().enumerate() {
            re.fixed_view_mut::<6, 6>(6 * a, 0)
                .copy_from(&rigid_rows(&model.mesh.nodes[n as usize]));
        }
        re.transpose() * (me * re)
    }
    // Fixed chunks summed in order: the result does not depend on the threads.
    const CHUNK: usize = 1024;
    let ne = model.elements.len();
    let partial: Vec<nalgebra::SMatrix<f64, 6, 6>> = (0..ne.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut acc = nalgebra::SMatrix::<f64, 6, 6>::zeros();
            for k in c * CHUNK..((c + 1) * CHUNK).min(ne) {
                let nodes = model.element_nodes(k);
                acc += match &model.elements[k] {
                    ShellElement::Quad(q) => rmr_of(&q.mass(mass), nodes, model),
                    ShellElement::Triangle(t) => rmr_of(&t.mass(mass), nodes, model),
                };
            }
            acc
        })
        .collect();
    let shells = partial
        .iter()
        .fold(nalgebra::SMatrix::<f64, 6, 6>::zeros(), |a, b| a + b);
    let mut rmr = Mat::from_fn(6, 6, |i, j| shells[(i, j)]);
    let mut add_point = |rp: Mat<f64>, mm: nalgebra::SMatrix<f64, 6, 6>| {
        let mp = Mat::from_fn(6, 6, |i, j| mm[(i, j)]);
        rmr += rp.transpose() * &mp * &rp;
    };
    for (n, pm) in &model.point_masses {
        add_point(node_r(*n), pm.mass_matrix());
    }
    for (p, ip) in sys.points.iter().zip(&opts.interface) {
        if let Some(pm) = ip.mass {
            let x = p.position;
            add_point(
                rigid_body_influence(&[[x.x, x.y, x.z]], [0.0; 3]),
                pm.mass_matrix(),
            );
        }
    }
    let rmr = Mat::from_fn(6, 6, |i, j| 0.5 * (rmr[(i, j)] + rmr[(j, i)]));
    let mt = rmr[(0, 0)];
    // translation–rotation block: (e_x × c) = (0, −c_z, c_y) etc., times m
    let c = [rmr[(1, 5)] / mt, rmr[(2, 3)] / mt, rmr[(0, 4)] / mt];
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let mut inertia = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            let d = if i == j { cc } else { 0.0 };
            inertia[3 * i + j] = rmr[(3 + i, 3 + j)] - mt * (d - c[i] * c[j]);
        }
    }
    Ok(MassProperties {
        mass: mt,
        centre_of_mass: c,
        inertia,
    })
}

/// What [`reduce`] recovers from the Craig–Bampton result while the Sturm check runs.
struct Recovery {
    /// Translations of every shape (f32) for the body file.
    shapes: Vec<f32>,
    /// Full-DOF shapes, column-major.
    full: Vec<f64>,
    shapes_s: f64,
}

/// Reduce `model` to a flexible body: interface system, Craig–Bampton, orthonormalisation,
/// damping, shapes, stress modes and mass properties.
///
/// # Errors
/// Those of [`InterfaceSystem::new`], [`craig_bampton`] and
/// [`damping_ratios`](super::damping_ratios).
pub fn reduce(
    model: &ShellModel,
    opts: &ReduceOptions,
    source: MeshSource,
) -> Result<(ReducedBody, ReduceInfo), ReduceError> {
    let t0 = Instant::now();
    // K and M are assembled while the interior's ordering and symbolic analysis, which need
    // only their pattern, are computed (as `fem modal` overlaps them)
    let mut sys = InterfaceSystem::resolve(model, &opts.interface, &opts.ground)?;
    let ((k, m), analysis) = rayon::join(
        || sys.assemble(model, opts.mass),
        || {
            let t = Instant::now();
            let a = interior_analysis_on_graph(&sys, model, || sys.patterns(), &opts.eigen);
            (a, t.elapsed().as_secs_f64())
        },
    );
    sys.set_matrices(k, m);
    let (analysis, analysis_s) = (analysis.0?, analysis.1);
    let system_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    // The shapes overlap the Sturm check's factorisation; the elements' stress operators and
    // the mass properties, which need no modes, are built while the (sequential) eigen-solver
    // runs.
    let recover = |cb: &CraigBampton| -> Result<Recovery, ReduceError> {
        let t2 = Instant::now();
        let nn = cb.q.nrows();
        let psi = &cb.t * &cb.q;
        let n_nodes = model.mesh.nodes.len();
        // full-DOF shapes (column-major, one column per shape), their f32 translations
        let nf = 6 * n_nodes;
        let mut full = vec![0.0f64; nf * nn];
        let mut shapes = vec![0.0f32; nn * n_nodes * 3];
        {
            use rayon::prelude::*;
            full.par_chunks_mut(nf)
                .zip(shapes.par_chunks_mut(3 * n_nodes))
                .enumerate()
                .for_each(|(j, (u, sh))| {
                    let col = psi.col(j).try_as_col_major().expect("contiguous column");
                    sys.expand_into(col.as_slice(), u);
                    for (node, s3) in sh.chunks_exact_mut(3).enumerate() {
                        for (k, s) in s3.iter_mut().enumerate() {
                            *s = u[6 * node + k] as f32;
                        }
                    }
                });
        }
        Ok(Recovery {
            shapes,
            full,
            shapes_s: t2.elapsed().as_secs_f64(),
        })
    };
    let (cb_res, (ops, mass_part)) = rayon::join(
        || {
            let a = Some(analysis);
            craig_bampton_with_analysis(&sys, model, opts.modes, &opts.eigen, a, recover)
        },
        || {
            let t = Instant::now();
            let ops = opts.stress_modes.then(|| StressOperators::new(model));
            let ops_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mp = mass_properties(model, &sys, opts, opts.mass);
            ((ops, ops_s), (mp, t.elapsed().as_secs_f64()))
        },
    );
    let (mut cb, rec) = cb_res?;
    cb.timing.symbolic_s += analysis_s;
    let cb_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let (ops, ops_s) = ops;
    let (mass_properties, mass_properties_s) = (mass_part.0?, mass_part.1);
    let nn = cb.q.nrows();
    let full = MatRef::from_column_major_slice(&rec.full, 6 * model.mesh.nodes.len(), nn);
    let stress = ops.map(|o| o.apply(model, full));
    let stress_s = ops_s + t2.elapsed().as_secs_f64();
    let Recovery {
        shapes, shapes_s, ..
    } = rec;
    let t2 = Instant::now();
    let nn = cb.q.nrows();
    let freqs: Vec<f64> = cb
        .eigenvalues
        .iter()
        .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    let zeta = damping_ratios(&opts.damping, &freqs)?;
    let modes = (0..nn)
        .map(|j| RetainedMode {
            frequency_hz: freqs[j],
            eigenvalue: cb.eigenvalues[j],
            damping_ratio: zeta[j],
            rigid_body: j < cb.n_rigid,
        })
        .collect();
    let nb = cb.n_boundary;
    let interface_rows = row_major(cb.q.as_ref().subrows(0, nb));
    let modal_mass = row_major((cb.q.transpose() * &cb.m_hat * &cb.q).as_ref());
    let modal_stiffness = row_major((cb.q.transpose() * &cb.k_hat * &cb.q).as_ref());
    let interface = sys
        .points
        .iter()
        .zip(&opts.interface)
        .map(|(p, ip)| BodyInterface {
            name: p.name.clone(),
            position: [p.position.x, p.position.y, p.position.z],
            location: ip.location.clone(),
            node_tag: p.node.map(|n| model.mesh.node_tags[n as usize]),
            n_spider_nodes: p.slaves.len(),
            mass: ip.mass.map(|pm| {
                let m = pm.mass_matrix();
                (
                    m[(0, 0)],
                    std::array::from_fn(|k| m[(3 + k / 3, 3 + k % 3)]),
                )
            }),
        })
        .collect();
    let ground = opts
        .ground
        .iter()
        .map(|f| {
            if f.dofs == crate::constraint::DofMask::ALL {
                f.group.clone()
            } else {
                let d: Vec<&str> = (0..6)
                    .filter(|&k| f.dofs.0[k])
                    .map(|k| DOF_NAMES[k])
                    .collect();
                format!("{}:{}", f.group, d.join(","))
            }
        })
        .collect();
    let body = ReducedBody {
        units: Units::default(),
        mesh: source,
        options: BodyOptions {
            ground,
            modes: opts.modes,
            damping: opts.damping.clone(),
            lumped_mass: opts.mass == MassKind::Lumped,
        },
        interface,
        modes,
        fixed_interface_hz: cb
            .fixed_interface_eigenvalues
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect(),
        interface_rows,
        modal_mass,
        modal_stiffness,
        cb_mass: row_major(cb.m_hat.as_ref()),
        cb_stiffness: row_major(cb.k_hat.as_ref()),
        cb_to_modal: row_major(cb.q.as_ref()),
        mass_properties,
        node_tags: model.mesh.node_tags.clone(),
        shapes,
        stress_modes: stress,
    };
    let info = ReduceInfo {
        n_dofs: sys.n,
        n_interior: sys.n - nb,
        n_boundary: nb,
        n_fixed_modes: cb.n_modes,
        system_s,
        craig_bampton_s: cb_s,
        eigen_s: cb.eigen_info.iteration_time.as_secs_f64(),
        recovery_s: t2.elapsed().as_secs_f64(),
        total_s: t0.elapsed().as_secs_f64(),
        craig_bampton: cb.timing,
        shapes_s,
        stress_s,
        mass_properties_s,
        eigen: cb.eigen_info.clone(),
    };
    Ok((body, info))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraint::Fix;
    use crate::eigen::metis::metis_nested_dissection;
    use crate::reduce::InterfacePoint;

    /// METIS on the interior's node graph orders `K_ii` exactly as METIS on its pattern's
    /// supervariables, on the 2k cabinet with node interface points, a spider (whose slaves
    /// leave the interior) and ground supports on all or chosen DOFs (nodes with fewer than
    /// six interior DOFs).
    #[test]
    fn interior_node_graph_orders_as_the_pattern() {
        let (model, _) = crate::reduce::spider::tests::cabinet_2k();
        // a spider at the centre of the top panel
        let top = model.mesh.group("top").unwrap();
        let mut c = nalgebra::Vector3::zeros();
        for &n in &top.nodes {
            c += model.mesh.nodes[n as usize].coords;
        }
        c /= top.nodes.len() as f64;
        let pts = vec![
            InterfacePoint::node("spring_top_left"),
            InterfacePoint::node("damper_bottom_right"),
            InterfacePoint::spider("hub", [c.x, c.y, c.z], 0.06),
        ];
        for ground in [vec!["feet"], vec!["feet:ux,uy,rz", "spring_top_right:uz"]] {
            let ground: Vec<Fix> = ground.iter().map(|g| Fix::parse(g).unwrap()).collect();
            let sys = InterfaceSystem::resolve(&model, &pts, &ground).unwrap();
            let num = Numbering::of(&sys).unwrap();
            let (start, ptr, adj) = num
                .node_graph(&sys, &lower_node_graph(&model))
                .expect("consecutive interior DOFs");
            assert_eq!(*start.last().unwrap(), num.interior.len());
            let on_graph = metis_nested_dissection_of_graph(&start, &ptr, adj).unwrap();
            let (kp, _) = sys.patterns().expect("a spider transforms the pattern");
            let on_pattern = metis_nested_dissection(num.interior_pattern(kp.as_ref()).as_ref());
            assert_eq!(on_graph, on_pattern.unwrap(), "ground {ground:?}");
        }
    }
}
