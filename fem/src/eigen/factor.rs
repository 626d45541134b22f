//! Sparse factorisation of the shifted matrix `A = K − σM` with symbolic reuse and inertia.
//!
//! * **Symbolic phase, once** ([`ShiftedSymbolic::new`]): the union of the lower-triangle
//!   patterns of `K` and `M`, a fill-reducing ordering (METIS nested dissection of the node
//!   graph by default; drumvib's own nested dissection, faer's AMD, the identity, or a custom
//!   permutation) and faer's supernodal symbolic Cholesky (`factorize_symbolic_cholesky`,
//!   supernodal forced so the pivots can be read from the diagonal blocks).
//! * **Numeric phase, per shift** ([`ShiftedSymbolic::factor`]): `A` is refilled entry by
//!   entry when `K` and `M` share one pattern (the assembler's do), else by an argsort
//!   (no pattern work either way) and factored by faer's supernodal `LLᵀ` (positive definite), `LDLᵀ`
//!   (no pivoting) or intranodal Bunch–Kaufman `LBLᵀ` (pivoting inside supernodes), each with an
//!   explicit `MemBuffer`.
//! * **Inertia**: by Sylvester's law of inertia, `A = P L D Lᵀ Pᵀ` has as many negative
//!   eigenvalues as `D` has negative pivots (for a `2×2` block of `LBLᵀ`: from its determinant and
//!   trace). For `A = K − σM` with `M` positive definite this is the number of eigenvalues of
//!   `Kφ = λMφ` below `σ` (the Sturm sequence count; Bathe, *Finite Element Procedures*, §11.4.3).
//! * **Singular shifts**: faer's `LDLᵀ` only reports an exactly zero or non-finite pivot
//!   (`LdltError::ZeroPivot`), and `LLᵀ` a non-positive one (`LltError::NonPositivePivot`), both
//!   with the index in the permuted order. A mechanism in floating point gives a *tiny* pivot
//!   instead, so every pivot `d_j` is also compared with the diagonal entry `a_jj` it came from:
//!   `|d_j| ≤ pivot_tolerance · max(|a_jj|, ε·max_i |a_ii|)` is reported as
//!   [`EigenError::SingularMatrix`] naming the original DOF `P[j]`.
//! * **Split factorisation** (default for nested dissection above
//!   [`ShiftedSymbolic::SPLIT_MIN_DOFS`]; [`ShiftedSymbolic::new_with_split`], `split.rs`): the two
//!   halves below the top separator factored concurrently and the separator's Schur complement
//!   densely. The top separator is found in the column elimination tree (Liu's algorithm); the
//!   halves get their own symbolic factors, and (for a given order, such as the nested
//!   dissections; AMD orders inside it) the symbolic factor of the whole `A` is only built
//!   should a factorisation fall back to the unsplit path.

use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltRegularization};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::perm::PermRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, IntranodeLbltRef, LdltRef, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{
    Argsort, Pair, SparseColMat, SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef,
};
use faer::{Conj, Mat, MatMut, Par, Side};

use super::{EigenError, EigenParams};

/// Work run beside a split factorisation ([`ShiftedSymbolic::factor_with_side`]); its argument
/// turns true when the other half is done.
pub type SideJob<'a> = &'a (dyn Fn(&AtomicBool) + Sync);

#[path = "split.rs"]
mod split;

/// Fill-reducing ordering used by the symbolic analysis.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Ordering {
    /// faer's approximate minimum degree ordering on the DOF graph.
    Amd,
    /// AMD on the graph of supervariables (consecutive indistinguishable DOFs: the nodes of a
    /// shell model), expanded to DOFs (see [`super::ordering`]).
    SupervariableAmd,
    /// drumvib's own nested dissection of the supervariable (node) graph, expanded to DOFs (on
    /// the 10k and 37k cabinets it gives fewer non-zeros and flops in `L` and a faster
    /// factorisation than [`Ordering::SupervariableAmd`]; see [`super::nested`]).
    NestedDissection,
    /// METIS multilevel nested dissection of the supervariable (node) graph, expanded to DOFs
    /// (the default; see [`super::metis`]). Against [`Ordering::NestedDissection`]: on the 37k
    /// cabinet nnz(L) 56.1 M → 53.0 M and 4.34e10 → 3.76e10 flop with a balanced top split
    /// (halves 112k/108k DOFs instead of 128k/92k); on the 150k cabinet 272 M → 257 M and
    /// 3.86e11 → 3.41e11 flop.
    #[default]
    Metis,
    /// No reordering (for tests and already-ordered matrices).
    Identity,
    /// A caller-supplied permutation `fwd`: new position `i` holds original DOF `fwd[i]`
    /// (for example a nested-dissection ordering of the node graph expanded to DOFs).
    Custom(Vec<usize>),
}

impl std::str::FromStr for Ordering {
    type Err = String;

    /// `metis`, `nd` (drumvib's own nested dissection), `node` (supervariable AMD), `amd`
    /// (AMD on the DOF graph) or `identity`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "metis" => Ok(Self::Metis),
            "nd" => Ok(Self::NestedDissection),
            "node" => Ok(Self::SupervariableAmd),
            "amd" => Ok(Self::Amd),
            "identity" => Ok(Self::Identity),
            _ => Err(format!(
                "unknown ordering '{s}': expected metis, nd, node, amd or identity"
            )),
        }
    }
}

/// How [`ShiftedSymbolic`] refills the values of `A = K − σM`.
enum Refill<'a> {
    /// `K` and `M` share `A`'s pattern: `A`'s values are `k − σm` entry by entry.
    Shared,
    /// The entries of `K` and then `M` are summed into `A`'s pattern by this argsort.
    Argsort(&'a Argsort<usize>),
}

/// Which numeric factorisation of `A = K − σM` to compute.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FactorKind {
    /// `A = L Lᵀ`; fails with [`EigenError::NotPositiveDefinite`] if `A` is not positive definite.
    Llt,
    /// `A = L D Lᵀ` without pivoting; fine for mildly indefinite shifts, unstable in the worst case.
    Ldlt,
    /// `A = L B Lᵀ` with Bunch–Kaufman pivoting inside each supernode (`B` has 1×1 and 2×2 blocks).
    Lblt,
}

/// Inertia of a symmetric matrix: numbers of negative, zero and positive eigenvalues.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Inertia {
    /// Number of negative pivots (eigenvalues of `Kφ = λMφ` below σ).
    pub negative: usize,
    /// Number of exactly zero pivots.
    pub zero: usize,
    /// Number of positive pivots.
    pub positive: usize,
}

/// Symbolic analysis of `K − σM`, computed once and reused for every shift.
#[derive(Debug)]
pub struct ShiftedSymbolic {
    n: usize,
    /// `A`'s pattern (the union of K's and M's); `None` when it is K's own, shared by M (the
    /// assembler's K and consistent M): then K's is used and not copied (49 MB on the 37k
    /// cabinet), and `pattern_hash` checks that a later K is on it.
    pattern: Option<SymbolicSparseColMat<usize>>,
    /// [`pattern_hash`] of `A`'s pattern.
    pattern_hash: u64,
    /// Stored entries of `A`'s pattern.
    nnz_a: usize,
    /// How `K` and `M` map onto `pattern`: `None` when both already have exactly that pattern
    /// (the assembler's K and consistent M share one), so `A`'s values are `k − σm`
    /// entry by entry; otherwise faer's argsort of all their entries.
    argsort: Option<Argsort<usize>>,
    nnz_k: usize,
    /// faer's symbolic Cholesky of the whole `A`: computed with the analysis unless the
    /// factorisation is split, then on first need (a split factorisation falling back to the
    /// unsplit one).
    symbolic: OnceLock<Result<SymbolicCholesky<usize>, EigenError>>,
    perm_fwd: Vec<usize>,
    nnz_l: usize,
    flops: f64,
    n_supernodes: usize,
    time: Duration,
    split: Option<split::SplitSymbolic>,
    /// A zero-filled Lanczos basis `V`, `W` made ahead of its solve by
    /// [`Self::prefault_basis`] (its columns' first touches in a core's idle time).
    basis: Mutex<Option<(Mat<f64>, Mat<f64>)>>,
}

fn check_lower(
    s: SymbolicSparseColMatRef<'_, usize>,
    name: &'static str,
) -> Result<(), EigenError> {
    for j in 0..s.ncols() {
        for &i in &s.row_idx()[s.col_range(j)] {
            if i < j {
                return Err(EigenError::NotLowerTriangular {
                    matrix: name,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// A 64-bit fingerprint of a pattern's column pointers and row indices (FNV-1a's prime over
/// whole words, four lanes): the check that K and M are on an analysed pattern that was not
/// kept (see [`ShiftedSymbolic`]'s `pattern`).
fn pattern_hash(s: SymbolicSparseColMatRef<'_, usize>) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01B3;
    let mut h = [0xCBF2_9CE4_8422_2325u64; 4];
    for words in [s.col_ptr(), s.row_idx()] {
        let chunks = words.chunks_exact(4);
        let tail = chunks.remainder();
        for c in chunks {
            for (hl, &w) in h.iter_mut().zip(c) {
                *hl = (*hl ^ w as u64).wrapping_mul(PRIME);
            }
        }
        for &w in tail {
            h[0] = (h[0] ^ w as u64).wrapping_mul(PRIME);
        }
        h[1] ^= words.len() as u64;
    }
    h.iter().fold(0u64, |acc, &x| (acc ^ x).wrapping_mul(PRIME))
}

/// An owned copy of a pattern.
fn owned_pattern(s: SymbolicSparseColMatRef<'_, usize>) -> SymbolicSparseColMat<usize> {
    SymbolicSparseColMat::new_checked(
        s.nrows(),
        s.ncols(),
        s.col_ptr().to_vec(),
        s.col_nnz().map(<[usize]>::to_vec),
        s.row_idx().to_vec(),
    )
}

fn lower_pairs(s: SymbolicSparseColMatRef<'_, usize>, out: &mut Vec<Pair<usize, usize>>) {
    for j in 0..s.ncols() {
        for &i in &s.row_idx()[s.col_range(j)] {
            out.push(Pair::new(i, j));
        }
    }
}

fn lower_values(a: SparseColMatRef<'_, usize, f64>, scale: f64, out: &mut Vec<f64>) {
    let s = a.symbolic();
    for j in 0..a.ncols() {
        for &v in &a.val()[s.col_range(j)] {
            out.push(scale * v);
        }
    }
}

/// Checks that `K` and `M` are square, of one size and lower triangular.
pub(crate) fn check_pencil(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> Result<usize, EigenError> {
    check_patterns(k.symbolic(), m.symbolic())
}

/// [`check_pencil`] on the patterns.
fn check_patterns(
    k: SymbolicSparseColMatRef<'_, usize>,
    m: SymbolicSparseColMatRef<'_, usize>,
) -> Result<usize, EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(EigenError::DimensionMismatch {
            k: (k.nrows(), k.ncols()),
            m: (m.nrows(), m.ncols()),
        });
    }
    check_lower(k, "K")?;
    check_lower(m, "M")?;
    Ok(n)
}

/// Checks that `fwd` is a permutation of `0..n`.
fn check_permutation(fwd: &[usize], n: usize) -> Result<(), EigenError> {
    if fwd.len() != n {
        return Err(EigenError::InvalidParameter {
            name: "ordering",
            reason: format!("custom permutation has length {}, expected {n}", fwd.len()),
        });
    }
    let mut seen = vec![false; n];
    for (i, &f) in fwd.iter().enumerate() {
        if f >= n || seen[f] {
            return Err(EigenError::InvalidParameter {
                name: "ordering",
                reason: format!(
                    "custom permutation is not a permutation of 0..{n} (entry {i} = {f})"
                ),
            });
        }
        seen[f] = true;
    }
    Ok(())
}

/// faer's supernodal symbolic Cholesky of `pattern` in the order `fwd` (a permutation checked
/// by [`check_permutation`]), or in faer's AMD order for `None`.
fn symbolic_of(
    pattern: SymbolicSparseColMatRef<'_, usize>,
    fwd: Option<&[usize]>,
) -> Result<SymbolicCholesky<usize>, EigenError> {
    let n = pattern.ncols();
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        ..Default::default()
    };
    let inv;
    let ord = match fwd {
        Some(fwd) => {
            let mut p = vec![0usize; n];
            for (i, &f) in fwd.iter().enumerate() {
                p[f] = i;
            }
            inv = p;
            SymmetricOrdering::Custom(PermRef::new_checked(fwd, &inv, n))
        }
        None => SymmetricOrdering::Amd,
    };
    factorize_symbolic_cholesky(pattern, Side::Lower, ord, params)
        .map_err(|e| EigenError::Factorization(format!("symbolic Cholesky: {e:?}")))
}

/// `(nnz(L), flops, supernodes)` of a symbolic factor (see [`split::column_counts`]).
fn counts_of(symbolic: &SymbolicCholesky<usize>) -> (usize, f64, usize) {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => split::column_counts(s, usize::MAX),
        SymbolicCholeskyRaw::Simplicial(s) => (s.len_val(), f64::NAN, 0),
    }
}

impl ShiftedSymbolic {
    /// Union pattern of `K` and `M` (lower triangles), fill-reducing ordering and supernodal
    /// symbolic Cholesky.
    ///
    /// # Errors
    /// [`EigenError::DimensionMismatch`], [`EigenError::NotLowerTriangular`],
    /// [`EigenError::InvalidParameter`] for a custom ordering that is not a permutation of `0..n`,
    /// [`EigenError::Factorization`] if faer's symbolic analysis fails (out of memory).
    pub fn new(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        ordering: &Ordering,
    ) -> Result<Self, EigenError> {
        let split = matches!(ordering, Ordering::NestedDissection | Ordering::Metis)
            .then_some(Self::SPLIT_MIN_DOFS);
        Self::new_with_split(k, m, ordering, split)
    }

    /// Smallest model (DOFs) for which [`Self::new`] factors `K − σM` split at the top
    /// separator of its nested-dissection ordering (see [`Self::new_with_split`]). Measured on
    /// the 2-core machine at load average ≈ 1.2 (`eigen_bench --split` vs `--no-split`, medians
    /// of 3): 10k cabinet (57k DOFs) solver total 2.40 s vs 2.81 s, 37k cabinet 9.4 s vs 10.4 s
    /// (`LLᵀ` 1.40 s vs 1.81 s, `LBLᵀ` 1.48 s vs 2.16 s, solves −26 %, symbolic +0.5 s, peak
    /// memory +23 %). Under heavy load (≈ 5 on 2 cores) the split was slower.
    pub const SPLIT_MIN_DOFS: usize = 20_000;

    /// As [`Self::new`], with an explicit choice of the split factorisation: with
    /// `split_min_dofs = Some(t)` and `n ≥ t`, the top separator of the elimination tree is
    /// found and, if it splits the rest into two halves of balanced size (the smaller at least a
    /// quarter) with at most 8000 separator DOFs, every [`Self::factor`] factors the two halves
    /// `A[h∪S, h∪S]` concurrently (one core each) and the separator's Schur complement densely;
    /// the solves run the halves' triangular passes concurrently too (formulas, inertia and
    /// stability in `split.rs`). `None` (or no balanced split) keeps the single supernodal
    /// factorisation. [`Self::new`] uses `Some(SPLIT_MIN_DOFS)` for
    /// the nested-dissection orderings ([`Ordering::Metis`], [`Ordering::NestedDissection`]) and
    /// `None` otherwise.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn new_with_split(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        ordering: &Ordering,
        split_min_dofs: Option<usize>,
    ) -> Result<Self, EigenError> {
        Self::from_patterns_with_split(k.symbolic(), m.symbolic(), ordering, split_min_dofs)
    }

    /// As [`Self::new`] from the patterns of `K` and `M` alone (the analysis reads no
    /// values), so it can run while the values are being assembled.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn from_patterns(
        k: SymbolicSparseColMatRef<'_, usize>,
        m: SymbolicSparseColMatRef<'_, usize>,
        ordering: &Ordering,
    ) -> Result<Self, EigenError> {
        let split = matches!(ordering, Ordering::NestedDissection | Ordering::Metis)
            .then_some(Self::SPLIT_MIN_DOFS);
        Self::from_patterns_with_split(k, m, ordering, split)
    }

    /// As [`Self::from_patterns`] with [`Ordering::Metis`], but with the nested-dissection
    /// order `fwd` made by the caller (as [`Ordering::Custom`], the split at the top separator
    /// tried as for METIS): a finite-element model runs
    /// [`metis_nested_dissection_of_graph`](super::metis::metis_nested_dissection_of_graph) on
    /// its node graph ([`DofMap::node_graph`](crate::assembly::DofMap::node_graph)) while its
    /// pattern is built. `spent` is the time that took; [`Self::time`] includes it.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn from_patterns_with_nd_order(
        k: SymbolicSparseColMatRef<'_, usize>,
        m: SymbolicSparseColMatRef<'_, usize>,
        fwd: Vec<usize>,
        spent: Duration,
    ) -> Result<Self, EigenError> {
        let mut s = Self::from_patterns_with_split(
            k,
            m,
            &Ordering::Custom(fwd),
            Some(Self::SPLIT_MIN_DOFS),
        )?;
        s.time += spent;
        Ok(s)
    }

    /// As [`Self::new_with_split`] from the patterns of `K` and `M`.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn from_patterns_with_split(
        k: SymbolicSparseColMatRef<'_, usize>,
        m: SymbolicSparseColMatRef<'_, usize>,
        ordering: &Ordering,
        split_min_dofs: Option<usize>,
    ) -> Result<Self, EigenError> {
        let t0 = Instant::now();
        let n = check_patterns(k, m)?;
        let nnz_k = k.compute_nnz();
        // Two independent halves, computed concurrently: (1) the pattern with its argsort
        // (faer's per-column sort of all entries of K and M, for `assemble`); (2) the union
        // pattern merged column by column, the ordering on it and (unless the factorisation
        // is to be split: then the halves' analyses replace it) faer's symbolic Cholesky.
        // When K and M have one pattern (sorted, duplicate-free: then it is the union), no
        // argsort is needed; the structural comparison is checked against the union below.
        let shared = k.col_ptr() == m.col_ptr()
            && k.row_idx() == m.row_idx()
            && k.col_nnz().is_none()
            && m.col_nnz().is_none();
        let with_argsort = || {
            let mut pairs = Vec::with_capacity(nnz_k + m.compute_nnz());
            lower_pairs(k, &mut pairs);
            lower_pairs(m, &mut pairs);
            SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
                .map(|(pattern, argsort)| (pattern, Some(argsort)))
        };
        let (built, analysed) = rayon::join(
            || {
                if shared {
                    Ok(None)
                } else {
                    with_argsort().map(Some)
                }
            },
            || {
                // one pattern shared by K and M, sorted and duplicate-free, is the union itself
                let k_sorted =
                    || (0..n).all(|j| k.row_idx()[k.col_range(j)].windows(2).all(|w| w[0] < w[1]));
                let merged =
                    (!(shared && k_sorted())).then(|| super::ordering::union_pattern(k, m));
                let union = merged.as_ref().map_or(k, |u| u.as_ref());
                // faer 0.24's supernodal path mishandles `SymmetricOrdering::Identity` with a
                // lower triangle (index panic in the numeric phase), so the identity goes in as
                // a custom order.
                let fwd = match ordering {
                    Ordering::Amd => None,
                    Ordering::Identity => Some((0..n).collect()),
                    Ordering::SupervariableAmd => Some(super::ordering::supervariable_amd(union)?),
                    Ordering::NestedDissection => Some(super::nested::nested_dissection(union)?),
                    Ordering::Metis => Some(super::metis::metis_nested_dissection(union)?),
                    Ordering::Custom(fwd) => Some(fwd.clone()),
                };
                if let Some(f) = &fwd {
                    check_permutation(f, n)?;
                }
                // the whole symbolic factor is needed now unless a split is tried (AMD orders
                // inside faer's analysis)
                let symbolic = match (&fwd, split_min_dofs) {
                    (Some(_), Some(t)) if n >= t => None,
                    _ => Some(symbolic_of(union, fwd.as_deref())?),
                };
                Ok::<_, EigenError>((merged, fwd, symbolic))
            },
        );
        let pattern_error = |e| EigenError::Factorization(format!("pattern of K − σM: {e:?}"));
        let built = built.map_err(pattern_error)?;
        let (merged, fwd, mut symbolic) = analysed?;
        // the pattern the analysis was made on (K's own unless a union was merged); `same`:
        // it is the pattern kept (`None`: K's, shared by M)
        let analysed_on = merged.as_ref().map_or(k, |u| u.as_ref());
        let equal = |a: SymbolicSparseColMatRef<'_, usize>,
                     b: SymbolicSparseColMatRef<'_, usize>| {
            a.col_ptr() == b.col_ptr() && a.row_idx() == b.row_idx()
        };
        let (pattern, argsort, same) = match built {
            Some((pattern, argsort)) => {
                let same = equal(analysed_on, pattern.as_ref());
                (Some(pattern), argsort, same)
            }
            None if equal(analysed_on, k) => (None, None, true),
            None => {
                // unsorted or duplicate rows in K: faer's sort sums them
                let (pattern, argsort) = with_argsort().map_err(pattern_error)?;
                let same = equal(analysed_on, pattern.as_ref());
                (Some(pattern), argsort, same)
            }
        };
        drop(merged);
        let kept = pattern.as_ref().map_or(k, |p| p.as_ref());
        if !same && symbolic.is_some() {
            symbolic = Some(symbolic_of(kept, fwd.as_deref())?);
        }
        // without `fwd` (AMD) the order is the symbolic analysis's own
        let perm_fwd = fwd.unwrap_or_else(|| match symbolic.as_ref().and_then(|s| s.perm()) {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..n).collect(),
        });
        // the split is tried whenever asked for (with AMD on the order of the symbolic factor
        // already made, which AMD needs anyway)
        let split = match split_min_dofs {
            Some(t) if n >= t => split::SplitSymbolic::new(kept, &perm_fwd)?,
            _ => None,
        };
        let analysed = |s: SymbolicCholesky<usize>| {
            let counts = counts_of(&s);
            (OnceLock::from(Ok(s)), counts)
        };
        let (symbolic, (nnz_l, flops, n_supernodes)) = match (symbolic, &split) {
            (Some(s), _) => analysed(s),
            // split: the whole analysis only on a fallback
            (None, Some(sp)) => (OnceLock::new(), sp.factor_counts()),
            (None, None) => analysed(symbolic_of(kept, Some(&perm_fwd))?),
        };
        let (pattern_hash, nnz_a) = (pattern_hash(kept), kept.compute_nnz());
        Ok(Self {
            n,
            pattern,
            pattern_hash,
            nnz_a,
            argsort,
            nnz_k,
            symbolic,
            perm_fwd,
            nnz_l,
            flops,
            n_supernodes,
            time: t0.elapsed(),
            split,
            basis: Mutex::new(None),
        })
    }

    /// Frees the value buffers that dropped factorisations left for the next one (the split
    /// halves' factors, 424 MB on the 37k cabinet; reusing them saves their first-touch page
    /// faults), and a prefaulted Lanczos basis no solve took. Call it when no further
    /// factorisation follows.
    pub fn release_buffers(&self) {
        if let Some(sp) = &self.split {
            sp.release();
        }
        drop(self.take_basis());
    }

    /// Makes the zero-filled basis `V`, `W` of the next Lanczos solve with `params` on this
    /// analysis, two columns at a time until `stop` turns true (the columns not reached are
    /// reserved, untouched, and filled by the solve). Meant as the `side` job of
    /// [`Self::factor_with_side`]: the first touches of the basis' pages (234 MB on the 37k
    /// cabinet, 0.09 s on one thread) then fall in the idle time of the core whose half is
    /// factored first. A solve whose basis has another size reallocates it. The basis
    /// assumes no eigenvalue below the shift (a definite shift), as the iteration's own
    /// factorisation at σ = 0 or below the rigid-body modes has.
    pub fn prefault_basis(&self, params: &EigenParams, stop: &AtomicBool) {
        let n = self.n;
        let Ok((b, mcap)) = super::lanczos::basis_size(n, params, 0) else {
            return;
        };
        let cols = mcap + b;
        let Ok(mut slot) = self.basis.lock() else {
            return;
        };
        if slot.is_some() {
            return;
        }
        let mut v = Mat::<f64>::with_capacity(n, cols);
        let mut w = Mat::<f64>::with_capacity(n, cols);
        let mut c = 0;
        while c < cols && !stop.load(AtomicOrdering::Acquire) {
            c = (c + 2).min(cols);
            v.resize_with(n, c, |_, _| 0.0);
            w.resize_with(n, c, |_, _| 0.0);
        }
        *slot = Some((v, w));
    }

    /// The basis [`Self::prefault_basis`] made, if any.
    pub(super) fn take_basis(&self) -> Option<(Mat<f64>, Mat<f64>)> {
        self.basis.lock().ok().and_then(|mut s| s.take())
    }

    /// faer's symbolic Cholesky of the whole `K − σM` (computed on first use when the
    /// factorisation is split).
    fn full_symbolic(
        &self,
        pattern: SymbolicSparseColMatRef<'_, usize>,
    ) -> Result<&SymbolicCholesky<usize>, EigenError> {
        self.symbolic
            .get_or_init(|| symbolic_of(pattern, Some(&self.perm_fwd)))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// Dimension `n`.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Non-zeros of the factor `L` (lower triangle including the diagonal).
    pub fn nnz_l(&self) -> usize {
        self.nnz_l
    }
    /// Floating-point operations of one numeric `LLᵀ`, `Σ_j c_j²` with `c_j` the column counts
    /// of `L` (George & Liu, 1981, §2.2; one multiply-add counted as two).
    pub fn flops(&self) -> f64 {
        self.flops
    }
    /// Number of supernodes.
    pub fn n_supernodes(&self) -> usize {
        self.n_supernodes
    }
    /// Wall time of the symbolic analysis (pattern union, ordering, symbolic Cholesky).
    pub fn time(&self) -> Duration {
        self.time
    }
    /// The fill-reducing permutation: new position `i` holds original DOF `perm()[i]`.
    pub fn perm(&self) -> &[usize] {
        &self.perm_fwd
    }
    /// `Some([n₀, n₁, s])` if [`Self::factor`] splits at the top separator: the sizes of the
    /// two halves and of the separator.
    pub fn split_sizes(&self) -> Option<[usize; 3]> {
        self.split.as_ref().map(|s| s.sizes())
    }
    /// `Some([f₀, f₁, f_S])` for a split factorisation: the flop counts (as [`Self::flops`]) of
    /// the two halves' sparse factors, each including its copy of the separator block, and
    /// `s³/3` of the dense Schur complement.
    pub fn split_flops(&self) -> Option<[f64; 3]> {
        self.split.as_ref().map(|s| s.flops())
    }
    /// Non-zeros of the lower triangle of `K − σM` (union pattern).
    pub fn nnz_a(&self) -> usize {
        self.nnz_a
    }

    /// `A`'s pattern: the kept one, or K's own (see [`Self::refill`], which checks it).
    fn pattern_of<'a>(
        &'a self,
        k: SparseColMatRef<'a, usize, f64>,
    ) -> SymbolicSparseColMatRef<'a, usize> {
        self.pattern.as_ref().map_or(k.symbolic(), |p| p.as_ref())
    }

    /// The lower triangle of `K − σM` on the union pattern (duplicates summed by argsort).
    ///
    /// # Errors
    /// [`EigenError::DimensionMismatch`] if `K`/`M` are not those of the analysis.
    pub fn assemble(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        sigma: f64,
    ) -> Result<SparseColMat<usize, f64>, EigenError> {
        let argsort = match self.refill(k, m)? {
            Refill::Shared => {
                let vals = k
                    .val()
                    .iter()
                    .zip(m.val())
                    .map(|(&kv, &mv)| kv - sigma * mv)
                    .collect();
                return Ok(SparseColMat::new(owned_pattern(self.pattern_of(k)), vals));
            }
            Refill::Argsort(argsort) => argsort,
        };
        let mut vals = Vec::with_capacity(k.compute_nnz() + m.compute_nnz());
        lower_values(k, 1.0, &mut vals);
        lower_values(m, -sigma, &mut vals);
        SparseColMat::new_from_argsort(owned_pattern(self.pattern_of(k)), argsort, &vals)
            .map_err(|e| EigenError::Factorization(format!("refill of K − σM: {e:?}")))
    }

    /// Whether `K` and `M` share one pattern and it is the one this analysis was made for
    /// (its size, entry count and fingerprint), so [`Self::factor`] takes them entry by entry.
    pub fn is_for(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
    ) -> bool {
        matches!(self.refill(k, m), Ok(Refill::Shared))
    }

    /// How `K − σM` is refilled on [`Self::assemble`]'s pattern: entry by entry when `K` and
    /// `M` share it (no copy of the pattern is needed), else by the argsort.
    ///
    /// # Errors
    /// [`EigenError::DimensionMismatch`] if `K`/`M` do not have the analysis' size or entry
    /// count; [`EigenError::Factorization`] if they do but are not on its pattern.
    fn refill(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
    ) -> Result<Refill<'_>, EigenError> {
        let mismatch = || EigenError::DimensionMismatch {
            k: (k.nrows(), k.ncols()),
            m: (m.nrows(), m.ncols()),
        };
        if k.nrows() != self.n || m.nrows() != self.n || k.compute_nnz() != self.nnz_k {
            return Err(mismatch());
        }
        if let Some(argsort) = &self.argsort {
            return Ok(Refill::Argsort(argsort));
        }
        // K and M on one pattern, the analysed one: the values of A are k − σm entry by entry
        let (ks, ms) = (k.symbolic(), m.symbolic());
        let same = ms.col_ptr() == ks.col_ptr()
            && ms.row_idx() == ks.row_idx()
            && ks.col_nnz().is_none()
            && ms.col_nnz().is_none();
        if !same || pattern_hash(ks) != self.pattern_hash {
            return Err(EigenError::Factorization(
                "K and M are not on the pattern this analysis was made for".into(),
            ));
        }
        Ok(Refill::Shared)
    }

    /// Numeric factorisation of `K − σM`, reusing this symbolic analysis.
    ///
    /// # Errors
    /// * [`EigenError::SingularMatrix`] for a zero or tiny pivot (see the module docs), naming
    ///   the original DOF;
    /// * [`EigenError::NotPositiveDefinite`] for [`FactorKind::Llt`] on an indefinite matrix.
    pub fn factor(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        sigma: f64,
        kind: FactorKind,
        pivot_tolerance: f64,
        par: Par,
    ) -> Result<ShiftedFactor<'_>, EigenError> {
        self.factor_with_side(k, m, sigma, kind, pivot_tolerance, par, &|_| {})
    }

    /// As [`Self::factor`], and `side` runs on the core of the split half that finishes
    /// first, while the other half is still being factored (a flag it is given turns true
    /// when that one is done; `side` should then return soon). The caller's use: the Lanczos
    /// basis' first touches (`fem modal` on the 37k cabinet: 234 MB of fresh pages, 0.09 s on
    /// one thread) in a core's idle time instead of after the factorisation.
    /// Without a split `side` is not run.
    ///
    /// # Errors
    /// As [`Self::factor`].
    #[allow(clippy::too_many_arguments)]
    pub fn factor_with_side(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        sigma: f64,
        kind: FactorKind,
        pivot_tolerance: f64,
        par: Par,
        side: SideJob<'_>,
    ) -> Result<ShiftedFactor<'_>, EigenError> {
        let t0 = Instant::now();
        // K − σM on the union pattern. On a pattern shared by K and M its values are
        // `k − σm` entry by entry: the split factorisation computes them where it reads them,
        // and only the unsplit path forms them (no pattern copy either way: 50 MB each on the
        // 37k cabinet)
        let owned = match self.refill(k, m)? {
            Refill::Shared => None,
            Refill::Argsort(_) => Some(self.assemble(k, m, sigma)?),
        };
        let values = match &owned {
            Some(a) => split::Values::Of(a.val()),
            None => split::Values::Shifted {
                k: k.val(),
                m: m.val(),
                sigma,
            },
        };
        let n = self.n;
        // diagonal of A in permuted order, for the pivot-ratio test
        let mut diag = vec![0.0f64; n];
        {
            let s = self.pattern_of(k);
            for (j, dj) in diag.iter_mut().enumerate() {
                for p in s.col_range(j) {
                    if s.row_idx()[p] == j {
                        *dj += values.get(p);
                    }
                }
            }
        }
        let max_diag = diag.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        if let Some(sp) = &self.split {
            let out = sp.factor(
                values,
                &diag,
                max_diag,
                &self.perm_fwd,
                sigma,
                kind,
                pivot_tolerance,
                par,
                side,
            )?;
            if let split::SplitOutcome::Done(sf) = out {
                return Ok(ShiftedFactor {
                    sym: self,
                    full: None,
                    sigma,
                    kind,
                    values: Vec::new(),
                    lblt: None,
                    inertia: sf.inertia,
                    min_pivot_ratio: sf.min_pivot_ratio,
                    min_pivot_dof: sf.min_pivot_dof,
                    time: t0.elapsed(),
                    split: Some(*sf),
                });
            }
        }
        let shared: Vec<f64>;
        let a = match &owned {
            Some(a) => a.as_ref(),
            None => {
                shared = (0..self.nnz_a).map(|e| values.get(e)).collect();
                SparseColMatRef::new(self.pattern_of(k), &shared)
            }
        };
        let sym = self.full_symbolic(self.pattern_of(k))?;
        let mut req = vec![
            sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
        ];
        if kind == FactorKind::Lblt {
            req.push(sym.factorize_numeric_intranode_lblt_scratch::<f64>(par, Default::default()));
        }
        let mut mem = MemBuffer::try_new(StackReq::any_of(&req)).map_err(|_| {
            EigenError::Factorization("out of memory for the numeric factorisation".into())
        })?;
        let stack = MemStack::new(&mut mem);
        let mut values = vec![0.0f64; sym.len_val()];
        let mut lblt = None;
        let fwd = &self.perm_fwd;
        match kind {
            FactorKind::Llt => {
                let res = sym.factorize_numeric_llt::<f64>(
                    &mut values,
                    a.as_ref(),
                    Side::Lower,
                    LltRegularization::default(),
                    par,
                    stack,
                    Default::default(),
                );
                if let Err(LltError::NonPositivePivot { index }) = res {
                    let dof = fwd[index.min(n - 1)];
                    return Err(EigenError::NotPositiveDefinite { dof, shift: sigma });
                }
            }
            FactorKind::Ldlt => {
                let res = sym.factorize_numeric_ldlt::<f64>(
                    &mut values,
                    a.as_ref(),
                    Side::Lower,
                    LdltRegularization::default(),
                    par,
                    stack,
                    Default::default(),
                );
                if let Err(LdltError::ZeroPivot { index }) = res {
                    let dof = fwd[index.min(n - 1)];
                    return Err(EigenError::SingularMatrix {
                        dof,
                        shift: sigma,
                        pivot: 0.0,
                    });
                }
            }
            FactorKind::Lblt => {
                let mut subdiag = vec![0.0f64; n];
                let mut pf = vec![0usize; n];
                let mut pi = vec![0usize; n];
                let _ = sym.factorize_numeric_intranode_lblt::<f64>(
                    &mut values,
                    &mut subdiag,
                    &mut pf,
                    &mut pi,
                    a.as_ref(),
                    Side::Lower,
                    par,
                    stack,
                    Default::default(),
                );
                lblt = Some(Lblt {
                    subdiag,
                    perm_fwd: pf,
                    perm_inv: pi,
                });
            }
        }
        let mut f = ShiftedFactor {
            sym: self,
            full: Some(sym),
            sigma,
            kind,
            values,
            lblt,
            inertia: Inertia::default(),
            min_pivot_ratio: f64::INFINITY,
            min_pivot_dof: 0,
            time: Duration::ZERO,
            split: None,
        };
        f.scan_pivots(&diag, max_diag, pivot_tolerance)?;
        f.time = t0.elapsed();
        Ok(f)
    }
}

#[derive(Debug)]
struct Lblt {
    subdiag: Vec<f64>,
    perm_fwd: Vec<usize>,
    perm_inv: Vec<usize>,
}

/// A numeric factorisation of `K − σM` (borrows its [`ShiftedSymbolic`]).
#[derive(Debug)]
pub struct ShiftedFactor<'a> {
    sym: &'a ShiftedSymbolic,
    /// The whole symbolic factor, for an unsplit factorisation.
    full: Option<&'a SymbolicCholesky<usize>>,
    sigma: f64,
    kind: FactorKind,
    values: Vec<f64>,
    lblt: Option<Lblt>,
    inertia: Inertia,
    min_pivot_ratio: f64,
    min_pivot_dof: usize,
    time: Duration,
    split: Option<split::SplitFactor>,
}

impl Drop for ShiftedFactor<'_> {
    /// The split halves' value buffers go back to the symbolic analysis for the next
    /// factorisation (see [`ShiftedSymbolic::release_buffers`]).
    fn drop(&mut self) {
        if let (Some(sp), Some(sf)) = (&self.sym.split, &mut self.split) {
            sp.recycle(sf);
        }
    }
}

impl<'a> ShiftedFactor<'a> {
    /// The symbolic analysis this factorisation was made from.
    pub fn symbolic(&self) -> &'a ShiftedSymbolic {
        self.sym
    }
    /// The shift σ of this factorisation.
    pub fn shift(&self) -> f64 {
        self.sigma
    }
    /// The kind of factorisation asked for. A split factorisation (see
    /// [`ShiftedSymbolic::new_with_split`]) of kind [`FactorKind::Lblt`] factors the halves by
    /// `LDLᵀ` without pivoting and the separator by dense Bunch–Kaufman `LBLᵀ` (it falls back
    /// to the unsplit intranode `LBLᵀ` on a zero or tiny pivot).
    pub fn kind(&self) -> FactorKind {
        self.kind
    }
    /// Inertia of `K − σM`; `negative` is the Sturm count (eigenvalues below σ).
    pub fn inertia(&self) -> Inertia {
        self.inertia
    }
    /// Smallest pivot ratio `|d_j| / |a_jj|` seen and the original DOF where it occurred.
    pub fn min_pivot_ratio(&self) -> (f64, usize) {
        (self.min_pivot_ratio, self.min_pivot_dof)
    }
    /// Wall time of the numeric factorisation (refill included).
    pub fn time(&self) -> Duration {
        self.time
    }
    /// Whether this factorisation is split at the top separator.
    pub fn is_split(&self) -> bool {
        self.split.is_some()
    }

    fn scan_pivots(&mut self, diag: &[f64], max_diag: f64, tol: f64) -> Result<(), EigenError> {
        let Some(SymbolicCholeskyRaw::Supernodal(s)) = self.full.map(|f| f.raw()) else {
            return Err(EigenError::Factorization(
                "expected a supernodal factor".into(),
            ));
        };
        let fwd = &self.sym.perm_fwd;
        let begin = s.supernode_begin();
        let end = s.supernode_end();
        let pat = s.nnz_per_super();
        let cpv = s.col_ptr_for_val();
        let floor = f64::EPSILON * max_diag;
        let mut inertia = Inertia::default();
        let mut worst = (f64::INFINITY, 0usize, 0.0f64);
        let count = |p: f64, inertia: &mut Inertia| {
            if p < 0.0 {
                inertia.negative += 1;
            } else if p > 0.0 {
                inertia.positive += 1;
            } else {
                inertia.zero += 1;
            }
        };
        for sn in 0..s.n_supernodes() {
            let (b, e) = (begin[sn], end[sn]);
            let nc = e - b;
            let nr = nc + pat[sn];
            let base = cpv[sn];
            let d = |jl: usize| self.values[base + jl * nr + jl];
            let mut jl = 0;
            while jl < nc {
                let j = b + jl;
                match (&self.kind, &self.lblt) {
                    (FactorKind::Lblt, Some(lb)) if lb.subdiag[j] != 0.0 && jl + 1 < nc => {
                        // 2×2 block [a s; s c]: eigenvalue signs from det and trace
                        let (a, c, sd) = (d(jl), d(jl + 1), lb.subdiag[j]);
                        let det = a * c - sd * sd;
                        let tr = a + c;
                        let half = 0.5 * tr;
                        let disc = (0.25 * (a - c) * (a - c) + sd * sd).sqrt();
                        let (e1, e2) = (half - disc, half + disc);
                        if det < 0.0 {
                            inertia.negative += 1;
                            inertia.positive += 1;
                        } else {
                            count(e1, &mut inertia);
                            count(e2, &mut inertia);
                        }
                        for (q, ev) in [(jl, e1), (jl + 1, e2)] {
                            let orig = fwd[b + lb.perm_fwd[b + q] - b];
                            let r = ev.abs() / diag[orig].abs().max(floor).max(f64::MIN_POSITIVE);
                            if r < worst.0 {
                                worst = (r, orig, ev);
                            }
                        }
                        jl += 2;
                    }
                    _ => {
                        let raw = d(jl);
                        let p = if self.kind == FactorKind::Llt {
                            raw * raw
                        } else {
                            raw
                        };
                        count(p, &mut inertia);
                        let orig = match &self.lblt {
                            Some(lb) => fwd[lb.perm_fwd[j]],
                            None => fwd[j],
                        };
                        let r = p.abs() / diag[orig].abs().max(floor).max(f64::MIN_POSITIVE);
                        if r < worst.0 || !p.is_finite() {
                            worst = (if p.is_finite() { r } else { 0.0 }, orig, p);
                        }
                        jl += 1;
                    }
                }
            }
        }
        self.inertia = inertia;
        self.min_pivot_ratio = worst.0;
        self.min_pivot_dof = worst.1;
        if worst.0 <= tol || inertia.zero > 0 {
            return Err(EigenError::SingularMatrix {
                dof: worst.1,
                shift: self.sigma,
                pivot: worst.2,
            });
        }
        Ok(())
    }

    /// Overwrites `rhs` (`n × k`) with `(K − σM)⁻¹ rhs`; all columns in one pass over `L`.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>, par: Par) {
        let sym = match (&self.sym.split, &self.split, self.full) {
            (Some(sp), Some(sf), _) => {
                sp.solve_in_place(sf, rhs, &self.sym.perm_fwd, par);
                return;
            }
            (_, _, Some(sym)) => sym,
            _ => unreachable!("a factorisation is split or has the whole symbolic factor"),
        };
        let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(rhs.ncols(), par));
        let stack = MemStack::new(&mut mem);
        match (&self.kind, &self.lblt) {
            (FactorKind::Llt, _) => {
                LltRef::new(sym, &self.values).solve_in_place_with_conj(Conj::No, rhs, par, stack)
            }
            (FactorKind::Lblt, Some(lb)) => {
                let perm = PermRef::new_checked(&lb.perm_fwd, &lb.perm_inv, self.sym.n);
                IntranodeLbltRef::new(sym, &self.values, &lb.subdiag, perm)
                    .solve_in_place_with_conj(Conj::No, rhs, par, stack)
            }
            _ => {
                LdltRef::new(sym, &self.values).solve_in_place_with_conj(Conj::No, rhs, par, stack)
            }
        }
    }
}
