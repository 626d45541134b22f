//! Factorisation of `A = K − σM` split at the top separator, the two halves factored
//! concurrently (one core each); see [`super::ShiftedSymbolic::new_with_split`] and the
//! measurements at [`super::ShiftedSymbolic::SPLIT_MIN_DOFS`].
//!
//! Where the separator rows `S_h` form exactly the last supernode of `B_h`, `G_h` is read off
//! faer's own assembly instead of being factored and multiplied back: the first separator
//! diagonal entry of `B_h` is set to NaN, faer's numeric factorisation stops with a pivot error
//! at that column after it has assembled `A_SS − U_h` into the supernode (its left-looking
//! loop), and `U_h[0,0] = Σ_c L[n_h,c]² d_c` is summed from the half's columns. Otherwise (a
//! supernode mixing half and separator columns) `G_h = L⁽ʰ⁾D⁽ʰ⁾L⁽ʰ⁾ᵀ` is formed. Only the
//! separator nodes coupled to half `h` (`S_h ⊆ S`) enter `B_h`: the other rows of `U_h` vanish.
//!
//! # Block formulas
//! In a nested-dissection order the top separator `S` is numbered last and no entry couples
//! the two parts below it (`h = 1, 2`):
//!
//! ```text
//!     ⎡ A₁₁  0    A₁S ⎤        ⎡ L₁₁  0    0  ⎤
//! A = ⎢ 0    A₂₂  A₂S ⎥ = L D Lᵀ,  L = ⎢ 0    L₂₂  0  ⎥,  D = diag(D₁, D₂, D_S)
//!     ⎣ AS₁  AS₂  ASS ⎦        ⎣ LS₁  LS₂  L_S⎦
//! ```
//!
//! (`D = I` for `LLᵀ`). Each `B_h = A[h∪S, h∪S]` is a principal submatrix of `A`; its
//! supernodal factor (faer, [`FactorKind::Llt`] or `LDLᵀ` without pivoting) is
//! `B_h = [L_hh 0; LS_h L⁽ʰ⁾] diag(D_h, D⁽ʰ⁾) [..]ᵀ` with the **same** `L_hh`, `D_h`, `LS_h` as the
//! factor of `A` (the first `n_h` pivots of `B_h` are those of `A_hh`) and
//! `G_h := L⁽ʰ⁾ D⁽ʰ⁾ L⁽ʰ⁾ᵀ = A_SS − LS_h D_h LS_hᵀ = A_SS − A_Sh A_hh⁻¹ A_hS`. The Schur complement
//! of `A` is therefore
//!
//! `Ŝ = A_SS − Σ_h A_Sh A_hh⁻¹ A_hS = G₁ + G₂ − A_SS = L_S D_S L_Sᵀ`,
//!
//! an `s × s` dense matrix factored by faer's dense `LLᵀ` (positive definite shifts) or
//! Bunch–Kaufman `LBLᵀ` with partial diagonal pivoting (indefinite shifts).
//!
//! **Solve** `A x = b` (block elimination): with `y_h = L_hh⁻¹ b_h` (forward, the halves
//! concurrently), `A_Sh A_hh⁻¹ b_h = LS_h y_h`, so
//!
//! `Ŝ x_S = b_S − LS₁ y₁ − LS₂ y₂` (dense), then
//! `x_h = A_hh⁻¹ (b_h − A_hS x_S) = L_hh⁻ᵀ (D_h⁻¹ y_h − LS_hᵀ x_S)` (backward, concurrently).
//!
//! Both triangular passes run over the supernodes of `B_h` with the `S × S` block of its factor
//! overwritten by the identity (`L⁽ʰ⁾ = I`, `D⁽ʰ⁾ = I`): the forward pass on `[b_h; 0]` leaves
//! `[y_h; −LS_h y_h]`, the backward pass on `[D_h⁻¹ y_h; x_S]` leaves `[x_h; x_S]`, and the
//! supernodes that hold only separator columns are skipped.
//!
//! **Inertia** (Haynsworth's additivity, E. V. Haynsworth, *Linear Algebra Appl.* 1 (1968)
//! 73–81): `In(A) = In(A₁₁) + In(A₂₂) + In(Ŝ)`, read from the first `n_h` pivots of each `B_h` and
//! from the blocks of `Ŝ`'s `LBLᵀ`. The tiny-pivot test of the unsplit path is applied to the same
//! pivots (those of `A_hh` are identical, and so are those of `Ŝ` for `LLᵀ`), naming the original
//! DOF.
//!
//! # Stability
//! The halves' factors are ordinary Cholesky factors of principal submatrices of `A`, so they
//! carry Cholesky's backward error `|ΔB_h| ≤ γ_{c}|L̂||L̂ᵀ|` (Higham, *Accuracy and Stability
//! of Numerical Algorithms*, 2nd ed., SIAM 2002, Theorem 10.3 and §10.1.1). The only new operations
//! are forming `G_h = L⁽ʰ⁾L⁽ʰ⁾ᵀ` and `G₁ + G₂ − A_SS`; for a positive definite `A`,
//! `0 ≼ Ŝ ≼ G_h ≼ A_SS`, so `‖G_h‖₂ ≤ ‖A_SS‖₂` and the rounding error of these sums is
//! `O(ε‖A_SS‖) ≤ O(ε‖A‖)`: it is a perturbation of `A_SS` (of `A`) of the same order as the
//! backward error of plain Cholesky (Higham, Theorem 10.4: `‖ΔA‖₂ ≤ c n² ε ‖A‖₂`), and `Ŝ`'s dense
//! Cholesky adds its own `O(ε‖Ŝ‖)`. The computed factor is thus the exact factor of `A + ΔA` with
//! `‖ΔA‖ = O(ε‖A‖)`, as for the unsplit factorisation. For an indefinite shift the halves use
//! `LDLᵀ` without pivoting (as Bathe's SSPACE and most FE Sturm checks do, *Finite Element
//! Procedures*, §11.4.3): faer's intranode Bunch–Kaufman would permute inside supernodes, which can
//! mix half and separator columns in one supernode and make the `S` block hard to extract. That
//! carries no stability bound (Higham §11.1); a zero or tiny pivot on that path therefore falls
//! back to the unsplit intranode `LBLᵀ` when `LBLᵀ` was asked for.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltRegularization};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::linalg::matmul::triangular::BlockStructure;
use faer::perm::PermRef;
use faer::prelude::Reborrow;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::supernodal::{self, SymbolicSupernodalCholesky};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par, Side};

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering as AtomicOrdering};

use super::super::trisolve;
use super::{FactorKind, Inertia, SideJob};
use crate::eigen::EigenError;

/// Largest separator handled densely (`s² · 8` bytes per dense block: 512 MB at 8000). The
/// 150k cabinet's top separator has 5154 DOFs (METIS) and its factor 2 GB; at 4000 it was
/// factored unsplit (80 s against 41 s split for `eigen_bench --fix feet`).
pub(super) const MAX_SEPARATOR: usize = 8000;
/// Smallest admissible fraction of the non-separator columns in the smaller half.
pub(super) const MIN_HALF_FRACTION: f64 = 0.25;

/// One half `B_h = A[h∪S, h∪S]`: its columns, pattern, refill map and symbolic factor.
#[derive(Debug)]
struct HalfSymbolic {
    /// ND positions (in `A`'s permuted order) of the half's own columns, ascending.
    pos: Vec<usize>,
    /// `S_h`: separator-local indices of the separator nodes coupled to the half (ascending);
    /// `B_h = A[h∪S_h, h∪S_h]`, its local column `n_h + k` is separator node `sep[k]`.
    sep: Vec<usize>,
    pattern: SymbolicSparseColMat<usize>,
    /// For each stored entry of `pattern`, the index into the values of `A`'s lower triangle
    /// (the union pattern of [`super::ShiftedSymbolic`]): `B_h`'s values are a gather, with
    /// no sort and no copy of the pattern per factorisation.
    /// (32-bit: `A` has fewer than 2³² stored entries, checked; 25 MB less per half on the
    /// 37k cabinet than `usize`).
    gather: Vec<u32>,
    symbolic: SymbolicCholesky<usize>,
    flops: f64,
    /// Position in `pattern` of the first separator diagonal entry `B_h[n_h, n_h]`, when the
    /// separator is exactly the last supernode of `B_h` (see [`SplitSymbolic::factor_half`]:
    /// `G_h` is then read off faer's assembly, unfactored).
    stop_at: Option<usize>,
    /// The value buffer of the last factorisation, returned by [`SplitSymbolic::recycle`]:
    /// a fresh one costs its first-touch page faults (about 0.6 ms per MB on this host,
    /// 0.13 s for a half of the 37k cabinet).
    spare: std::sync::Mutex<Vec<f64>>,
}

/// One chunk's entries of a half: local (row, col) pairs and their indices into `A`'s values.
type HalfEntries<'a> = (&'a [Local], &'a [u32]);

/// A stored entry of `B_h`: (row, col) local to the half, lower triangle (`row ≥ col`). 32-bit
/// (the split is only tried below 2³² columns and stored entries): the entry lists of the
/// 37k cabinet's halves are 6 M long, and half the bytes halve the time to write and sort them.
#[derive(Clone, Copy)]
struct Local {
    row: u32,
    col: u32,
}

impl Local {
    fn new(row: usize, col: usize) -> Self {
        // both below n < 2³² (checked by `SplitSymbolic::new`)
        Self {
            row: row as u32,
            col: col as u32,
        }
    }
}

/// The entries of one column chunk of `A`, sorted to the halves (see [`SplitSymbolic::new`]).
#[derive(Default)]
struct ChunkEntries {
    /// Per half: (row, col) local to `B_h`, lower triangle.
    pairs: [Vec<Local>; 2],
    /// Per half: the index of each pair's entry in `A`'s values.
    src: [Vec<u32>; 2],
    /// Entries of `A_SS`: (index into `A`'s values, row, col), separator-local, row ≥ col.
    ass: Vec<(usize, usize, usize)>,
}

/// Symbolic split of `A` at its top separator.
#[derive(Debug)]
pub(super) struct SplitSymbolic {
    n: usize,
    ns: usize,
    halves: [HalfSymbolic; 2],
    /// Entries of `A_SS`: (index into `A`'s values, row, col) with row ≥ col, separator-local.
    ass: Vec<(usize, usize, usize)>,
    /// Per half: the entries of `A_SS` in `S_h × S_h`, as (index into `A`'s values, row, col)
    /// local to `S_h`.
    ass_local: [Vec<(usize, usize, usize)>; 2],
    /// The dense Schur complement's buffer of the last factorisation, returned by
    /// [`SplitSymbolic::recycle`] (its `s²` entries' first-touch page faults, 45 MB on the 37k
    /// cabinet, 212 MB on the 150k, are not paid again by the Sturm check's factorisation).
    dense_spare: std::sync::Mutex<Mat<f64>>,
}

fn supernodal(sym: &SymbolicCholesky<usize>) -> Option<&SymbolicSupernodalCholesky<usize>> {
    match sym.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => Some(s),
        SymbolicCholeskyRaw::Simplicial(_) => None,
    }
}

/// `(nnz, flops, supernodes)` of the columns below `cols` of a supernodal symbolic factor:
/// `Σ_j c_j` and `Σ_j c_j²` over their column counts (relaxation zeros included, as faer stores
/// them; George & Liu, 1981, §2.2), and the supernodes holding them.
pub(super) fn column_counts(
    s: &SymbolicSupernodalCholesky<usize>,
    cols: usize,
) -> (usize, f64, usize) {
    let (begin, end, pat) = (s.supernode_begin(), s.supernode_end(), s.nnz_per_super());
    let (mut nnz, mut flops, mut supernodes) = (0usize, 0.0f64, 0usize);
    for sn in 0..s.n_supernodes() {
        if begin[sn] >= cols {
            break;
        }
        supernodes += 1;
        let nr = end[sn] - begin[sn] + pat[sn];
        for jl in 0..(end[sn].min(cols) - begin[sn]) {
            let c = nr - jl;
            nnz += c;
            flops += (c * c) as f64;
        }
    }
    (nnz, flops, supernodes)
}

/// Elimination tree of `P A Pᵀ` for the lower-triangle pattern of `A` and the inverse
/// permutation `inv` (new position of each original index): `parent[k]` in the permuted
/// numbering, `usize::MAX` at a root. Liu's algorithm with path compression (J. W. H. Liu,
/// "The role of elimination trees in sparse factorization", *SIAM J. Matrix Anal. Appl.* 11
/// (1990) 134–172, §3.2): for each column `k` in order and each `i < k` of row `k`, climb
/// from `i` through the compressed ancestors to its root, which becomes a child of `k`.
/// The pattern must have fewer than 2³² columns.
pub(super) fn elimination_tree(
    pat: SymbolicSparseColMatRef<'_, usize>,
    inv: &[usize],
) -> Vec<usize> {
    const NONE: usize = usize::MAX;
    let n = inv.len();
    // the strict upper triangle of P A Pᵀ by columns: column max(p, q) holds row min(p, q)
    let mut ptr = vec![0usize; n + 1];
    for j in 0..n {
        let q = inv[j];
        for &i in &pat.row_idx()[pat.col_range(j)] {
            let p = inv[i];
            if p != q {
                ptr[p.max(q) + 1] += 1;
            }
        }
    }
    for k in 0..n {
        ptr[k + 1] += ptr[k];
    }
    let mut rows = vec![0u32; ptr[n]];
    let mut next = ptr.clone();
    for j in 0..n {
        let q = inv[j];
        for &i in &pat.row_idx()[pat.col_range(j)] {
            let p = inv[i];
            if p != q {
                let hi = p.max(q);
                rows[next[hi]] = p.min(q) as u32;
                next[hi] += 1;
            }
        }
    }
    drop(next);
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &i in &rows[ptr[k]..ptr[k + 1]] {
            let mut r = i as usize;
            while ancestor[r] != NONE && ancestor[r] != k {
                let up = ancestor[r];
                ancestor[r] = k;
                r = up;
            }
            if ancestor[r] == NONE {
                ancestor[r] = k;
                parent[r] = k;
            }
        }
    }
    parent
}

impl SplitSymbolic {
    /// Finds the top separator in the column elimination tree of `P A Pᵀ` (the chain of
    /// columns from the root down to the first one with two or more children), groups the
    /// subtrees below it into two halves of balanced size, and builds the halves' symbolic
    /// factors. `None` if there is no balanced split with a separator of at most
    /// [`MAX_SEPARATOR`] columns, numbered last and contiguously.
    ///
    /// Only the elimination tree is needed (Liu's algorithm, [`elimination_tree`]), not the
    /// symbolic factor of the whole `A`: on the 37k cabinet that analysis (faer's supernodal
    /// symbolic Cholesky) took 0.21 s of the 0.95 s ordering phase, and with the split it was
    /// used for nothing else.
    pub(super) fn new(
        pattern: SymbolicSparseColMatRef<'_, usize>,
        perm_fwd: &[usize],
    ) -> Result<Option<Self>, EigenError> {
        let n = perm_fwd.len();
        // 32-bit local indices and entry indices ([`Local`], the gather maps)
        if n < 3 || u32::try_from(n).is_err() || u32::try_from(pattern.compute_nnz()).is_err() {
            return Ok(None);
        }
        let mut inv = vec![0usize; n];
        for (i, &f) in perm_fwd.iter().enumerate() {
            inv[f] = i;
        }
        let parent = elimination_tree(pattern, &inv);
        let mut n_children = vec![0usize; n];
        let mut roots = Vec::new();
        for (col, &p) in parent.iter().enumerate() {
            if p == usize::MAX {
                roots.push(col);
            } else {
                n_children[p] += 1;
            }
        }
        // descend the chain from the single root
        if roots.len() != 1 {
            return Ok(None);
        }
        let mut c = roots[0];
        while n_children[c] == 1 {
            // the single child of c (c − 1 in a postorder)
            let Some(ch) = (0..c).rev().find(|&q| parent[q] == c) else {
                return Ok(None);
            };
            c = ch;
        }
        if n_children[c] < 2 {
            return Ok(None);
        }
        let sep_begin = c;
        // the separator must be the contiguous tail of the order
        if (sep_begin..n - 1).any(|col| parent[col] != col + 1) {
            return Ok(None);
        }
        let ns = n - sep_begin;
        if ns > MAX_SEPARATOR {
            return Ok(None);
        }
        // every column below c descends from one child of c (`top`); the parent of a column is
        // above it (Liu's tree), and below c unless it is c itself (c is the only chain
        // column with more than one child)
        let mut top = vec![usize::MAX; c];
        for col in (0..c).rev() {
            let p = parent[col];
            top[col] = match p.cmp(&c) {
                std::cmp::Ordering::Equal => col,
                std::cmp::Ordering::Less => top[p],
                std::cmp::Ordering::Greater => return Ok(None),
            };
        }
        let mut size = vec![0usize; c];
        for col in 0..c {
            size[top[col]] += 1;
        }
        let mut subtrees: Vec<usize> = (0..c).filter(|&col| parent[col] == c).collect();
        subtrees.sort_by(|&a, &b| size[b].cmp(&size[a]).then(a.cmp(&b)));
        let mut bin = vec![0u8; c];
        let mut load = [0usize; 2];
        for &t in &subtrees {
            let h = usize::from(load[1] < load[0]);
            bin[t] = h as u8;
            load[h] += size[t];
        }
        if (load[0].min(load[1]) as f64) < MIN_HALF_FRACTION * sep_begin as f64 {
            return Ok(None);
        }
        // ND position -> (half, local index); separator positions are local n_h + (p − sep_begin)
        let mut half_of = vec![2u8; n];
        let mut local = vec![0usize; n];
        let mut pos: [Vec<usize>; 2] = [Vec::with_capacity(load[0]), Vec::with_capacity(load[1])];
        for p in 0..sep_begin {
            let h = bin[top[p]];
            half_of[p] = h;
            local[p] = pos[h as usize].len();
            pos[h as usize].push(p);
        }
        let nh = [pos[0].len(), pos[1].len()];
        let pat = pattern.as_ref();
        // the column range cut in two at about half the stored entries: the two scans below
        // run on both cores (0.19 s on one for the 37k cabinet's 6.1 M entries)
        let total = pat.compute_nnz();
        let mid = (0..n)
            .find(|&j| pat.col_range(j).start * 2 >= total)
            .unwrap_or(n);
        let chunks = [(0, mid), (mid, n)];
        // S_h: the separator nodes coupled to half h (no other row of U_h is non-zero);
        // `None` if the halves are coupled
        let couplings = |(c0, c1): (usize, usize)| -> Option<[Vec<bool>; 2]> {
            let mut coupled = [vec![false; ns], vec![false; ns]];
            for j in c0..c1 {
                for &i in &pat.row_idx()[pat.col_range(j)] {
                    let (p, q) = (inv[i], inv[j]);
                    match (half_of[p], half_of[q]) {
                        (2, 2) => {}
                        (2, h) => coupled[h as usize][p - sep_begin] = true,
                        (h, 2) => coupled[h as usize][q - sep_begin] = true,
                        (a, b) if a != b => return None,
                        _ => {}
                    }
                }
            }
            Some(coupled)
        };
        let (c0, c1) = rayon::join(|| couplings(chunks[0]), || couplings(chunks[1]));
        let (Some(coupled), Some(c1)) = (c0, c1) else {
            return Ok(None); // the halves are coupled
        };
        let coupled: [Vec<bool>; 2] = std::array::from_fn(|h| {
            coupled[h]
                .iter()
                .zip(&c1[h])
                .map(|(a, b)| *a || *b)
                .collect()
        });
        let mut sloc = [vec![usize::MAX; ns], vec![usize::MAX; ns]];
        let mut sep: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for h in 0..2 {
            for si in 0..ns {
                if coupled[h][si] {
                    sloc[h][si] = nh[h] + sep[h].len();
                    sep[h].push(si);
                }
            }
        }
        // each stored entry of A goes to the half that holds it (both halves for an entry of
        // A_SS coupled to both), as a pair of local indices and the entry's index in A
        let entries_of = |(c0, c1): (usize, usize)| -> ChunkEntries {
            let mut out = ChunkEntries::default();
            // room for every entry of the chunk in either half (only the pages written are
            // mapped): no reallocation and copy while the lists grow
            let chunk = pat.col_ptr()[c1] - pat.col_ptr()[c0];
            for h in 0..2 {
                out.pairs[h].reserve_exact(chunk);
                out.src[h].reserve_exact(chunk);
            }
            for j in c0..c1 {
                for e in pat.col_range(j) {
                    let i = pat.row_idx()[e];
                    let (p, q) = (inv[i], inv[j]);
                    let (hp, hq) = (half_of[p], half_of[q]);
                    if (hp, hq) == (2, 2) {
                        let (a, b) = (p - sep_begin, q - sep_begin);
                        out.ass.push((e, a.max(b), a.min(b)));
                        for (h, sl) in sloc.iter().enumerate() {
                            let (la, lb) = (sl[a], sl[b]);
                            if la != usize::MAX && lb != usize::MAX {
                                out.pairs[h].push(Local::new(la.max(lb), la.min(lb)));
                                out.src[h].push(e as u32);
                            }
                        }
                    } else {
                        let h = if hp == 2 { hq } else { hp } as usize;
                        let loc = |p: usize, hp: u8| {
                            if hp == 2 {
                                sloc[h][p - sep_begin]
                            } else {
                                local[p]
                            }
                        };
                        let (lp, lq) = (loc(p, hp), loc(q, hq));
                        out.pairs[h].push(Local::new(lp.max(lq), lp.min(lq)));
                        out.src[h].push(e as u32);
                    }
                }
            }
            out
        };
        let (e0, e1) = rayon::join(|| entries_of(chunks[0]), || entries_of(chunks[1]));
        let mut ass = e0.ass;
        ass.extend_from_slice(&e1.ass);
        let [pos0, pos1] = pos;
        let [sep0, sep1] = sep;
        let half = |h: usize, pos, sep| {
            let parts = [
                (&e0.pairs[h][..], &e0.src[h][..]),
                (&e1.pairs[h][..], &e1.src[h][..]),
            ];
            HalfSymbolic::new(pos, sep, parts)
        };
        let (h0, h1) = rayon::join(|| half(0, pos0, sep0), || half(1, pos1, sep1));
        let ass_local = std::array::from_fn(|h| {
            let local = |i: usize| (sloc[h][i] != usize::MAX).then(|| sloc[h][i] - nh[h]);
            ass.iter()
                .filter_map(|&(e, i, j)| Some((e, local(i)?, local(j)?)))
                .collect()
        });
        Ok(Some(Self {
            n,
            ns,
            halves: [h0?, h1?],
            ass,
            ass_local,
            dense_spare: std::sync::Mutex::new(Mat::new()),
        }))
    }

    /// Keeps the value buffers of a factorisation that is dropped for the next one.
    pub(super) fn recycle(&self, f: &mut SplitFactor) {
        for (half, num) in self.halves.iter().zip(&mut f.halves) {
            let v = std::mem::take(&mut num.values);
            if let Ok(mut spare) = half.spare.lock() {
                *spare = v;
            }
        }
        let dense = match &mut f.schur {
            DenseSchur::Llt(l) | DenseSchur::Lblt { l, .. } => std::mem::replace(l, Mat::new()),
        };
        if let Ok(mut spare) = self.dense_spare.lock() {
            *spare = dense;
        }
    }

    /// Frees the buffers kept by [`Self::recycle`].
    pub(super) fn release(&self) {
        for half in &self.halves {
            if let Ok(mut spare) = half.spare.lock() {
                *spare = Vec::new();
            }
        }
        if let Ok(mut spare) = self.dense_spare.lock() {
            *spare = Mat::new();
        }
    }

    /// An `s × s` zero matrix, on the recycled buffer when there is one.
    fn dense_zeros(&self) -> Mat<f64> {
        let ns = self.ns;
        let spare = self
            .dense_spare
            .lock()
            .map(|mut s| std::mem::replace(&mut *s, Mat::new()))
            .unwrap_or_else(|_| Mat::new());
        if spare.nrows() == ns && spare.ncols() == ns {
            let mut m = spare;
            m.fill(0.0);
            m
        } else {
            Mat::zeros(ns, ns)
        }
    }

    /// `[n₀, n₁, s]`: the halves' own sizes and the separator size.
    pub(super) fn sizes(&self) -> [usize; 3] {
        [self.halves[0].pos.len(), self.halves[1].pos.len(), self.ns]
    }

    /// `(nnz(L), flops, supernodes)` of the factor as stored: the halves' own columns (their
    /// supernodal column counts, relaxation zeros included, as faer stores them) and the dense
    /// lower triangle of the separator; flops `Σ_j c_j²` over the same columns.
    pub(super) fn factor_counts(&self) -> (usize, f64, usize) {
        let s = self.ns;
        let mut nnz = s * (s + 1) / 2;
        let mut flops: f64 = (1..=s).map(|c| (c * c) as f64).sum();
        let mut supernodes = usize::from(s > 0);
        for half in &self.halves {
            let (z, f, k) = column_counts(half.sn(), half.pos.len());
            nnz += z;
            flops += f;
            supernodes += k;
        }
        (nnz, flops, supernodes)
    }

    /// Flop counts `Σ c_j²` of the two halves' sparse factors and of the dense `s³/3`.
    pub(super) fn flops(&self) -> [f64; 3] {
        let s = self.ns as f64;
        [self.halves[0].flops, self.halves[1].flops, s * s * s / 3.0]
    }
}

impl HalfSymbolic {
    /// The half's pattern from its entries (local pairs and their indices into `A`'s values,
    /// in parts: one per scanned column chunk), its symbolic factor and refill map.
    fn new(
        pos: Vec<usize>,
        sep: Vec<usize>,
        parts: [HalfEntries<'_>; 2],
    ) -> Result<Self, EigenError> {
        let ns = sep.len();
        let m = pos.len() + ns;
        // the pattern by a counting sort over the columns, each column's rows then sorted
        // with their sources: `gather[p]` is the index into `A`'s values of stored entry `p`
        let nnz = parts.iter().map(|(pairs, _)| pairs.len()).sum();
        let mut col_ptr = vec![0usize; m + 1];
        for p in parts.iter().flat_map(|(pairs, _)| pairs.iter()) {
            col_ptr[p.col as usize + 1] += 1;
        }
        for c in 0..m {
            col_ptr[c + 1] += col_ptr[c];
        }
        // (row, source) pairs of 8 bytes: the sort below moves half the bytes of (usize, u32)
        let mut entries = vec![(0u32, 0u32); nnz];
        let mut next = col_ptr.clone();
        for (pairs, src) in parts {
            for (p, &e) in pairs.iter().zip(src) {
                let c = p.col as usize;
                entries[next[c]] = (p.row, e);
                next[c] += 1;
            }
        }
        drop(next);
        for c in 0..m {
            let col = &mut entries[col_ptr[c]..col_ptr[c + 1]];
            col.sort_unstable_by_key(|&(r, _)| r);
            // the pairs are an injective image of the union pattern's entries
            if col.windows(2).any(|w| w[0].0 == w[1].0) {
                return Err(EigenError::Factorization(
                    "pattern of a split half: duplicate entry".into(),
                ));
            }
        }
        let (row_idx, gather): (Vec<usize>, Vec<u32>) =
            entries.into_iter().map(|(r, e)| (r as usize, e)).unzip();
        let pattern = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx);
        let position = |row: usize, col: usize| -> Option<usize> {
            let range = pattern.col_range(col);
            pattern.row_idx()[range.clone()]
                .binary_search(&row)
                .ok()
                .map(|i| range.start + i)
        };
        let fwd: Vec<usize> = (0..m).collect();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Lower,
            SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &fwd, m)),
            params,
        )
        .map_err(|e| EigenError::Factorization(format!("symbolic Cholesky of a half: {e:?}")))?;
        let nh = pos.len();
        let sn = supernodal(&symbolic);
        let flops = sn.map_or(f64::NAN, |s| column_counts(s, usize::MAX).1);
        let last_is_separator = sn.is_some_and(|s| {
            let k = s.n_supernodes();
            ns > 0 && k > 0 && s.supernode_begin()[k - 1] == nh && s.supernode_end()[k - 1] == m
        });
        let stop_at = if last_is_separator {
            position(nh, nh)
        } else {
            None
        };
        Ok(Self {
            pos,
            sep,
            pattern,
            gather,
            symbolic,
            flops,
            stop_at,
            spare: Default::default(),
        })
    }

    fn sn(&self) -> &SymbolicSupernodalCholesky<usize> {
        supernodal(&self.symbolic).expect("forced supernodal")
    }
}

/// Frees the panels of the supernodes that hold only separator columns (the last ones): once
/// `G_h` is read off and the separator block replaced by the identity, the solves skip them
/// (on the 37k cabinet 12 M values, 96 MB, for the two halves; 5154² / 2 per half on the
/// 150k).
fn drop_separator_panels(s: &SymbolicSupernodalCholesky<usize>, nh: usize, values: &mut Vec<f64>) {
    let begin = s.supernode_begin();
    if let Some(first) = (0..s.n_supernodes()).find(|&sn| begin[sn] >= nh) {
        values.truncate(s.col_ptr_for_val()[first]);
        values.shrink_to_fit();
    }
}

/// Why a half's sparse factorisation stopped (local index in `B_h`).
enum HalfFail {
    NotPositive(usize),
    Zero(usize),
    Other(EigenError),
}

/// Numeric factor of one half, with `L⁽ʰ⁾` replaced by the identity.
#[derive(Debug)]
struct HalfNumeric {
    values: Vec<f64>,
}

/// Dense factor of the Schur complement `Ŝ`.
#[derive(Debug)]
enum DenseSchur {
    /// `Ŝ = L Lᵀ`, `L` in the lower triangle.
    Llt(Mat<f64>),
    /// `P Ŝ Pᵀ = L B Lᵀ` (faer's Bunch–Kaufman): unit `L` below the diagonal, `B`'s diagonal on it.
    Lblt {
        l: Mat<f64>,
        subdiag: faer::diag::Diag<f64>,
        fwd: Vec<usize>,
        inv: Vec<usize>,
    },
}

/// A half's solve block and scratch, kept between solves.
#[derive(Debug, Default)]
struct SolveBuffers {
    /// The block's rows from `off` on, `ld` values each ([`trisolve::row_stride`]); `off`
    /// puts the first row on a 64-byte boundary, so a padded row is one cache line.
    x: Vec<f64>,
    off: usize,
    ld: usize,
    work: Vec<f64>,
}

impl SolveBuffers {
    fn rows(&self) -> &[f64] {
        &self.x[self.off..]
    }
    fn rows_mut(&mut self) -> &mut [f64] {
        &mut self.x[self.off..]
    }
}

/// A split numeric factorisation.
#[derive(Debug)]
pub(super) struct SplitFactor {
    halves: [HalfNumeric; 2],
    /// per half, reused by [`SplitSymbolic::solve_in_place`]
    buffers: [std::sync::Mutex<SolveBuffers>; 2],
    schur: DenseSchur,
    /// the halves were factored by `LDLᵀ` (unit `L`, `D` on the diagonal)
    ldlt: bool,
    pub(super) inertia: Inertia,
    pub(super) min_pivot_ratio: f64,
    pub(super) min_pivot_dof: usize,
}

/// Running inertia and smallest pivot ratio, as in the unsplit path.
struct PivotScan<'d> {
    diag: &'d [f64],
    floor: f64,
    inertia: Inertia,
    worst: (f64, usize, f64),
}

impl PivotScan<'_> {
    fn count(&mut self, p: f64) {
        if p < 0.0 {
            self.inertia.negative += 1;
        } else if p > 0.0 {
            self.inertia.positive += 1;
        } else {
            self.inertia.zero += 1;
        }
    }
    fn ratio(&mut self, ev: f64, orig: usize) {
        let r = ev.abs() / self.diag[orig].abs().max(self.floor).max(f64::MIN_POSITIVE);
        if r < self.worst.0 || !ev.is_finite() {
            self.worst = (if ev.is_finite() { r } else { 0.0 }, orig, ev);
        }
    }
    fn one(&mut self, p: f64, orig: usize) {
        self.count(p);
        self.ratio(p, orig);
    }
    /// 2×2 block `[a sd; sd c]`: eigenvalue signs from the determinant and trace.
    fn two(&mut self, a: f64, c: f64, sd: f64, orig: [usize; 2]) {
        let det = a * c - sd * sd;
        let half = 0.5 * (a + c);
        let disc = (0.25 * (a - c) * (a - c) + sd * sd).sqrt();
        let (e1, e2) = (half - disc, half + disc);
        if det < 0.0 {
            self.inertia.negative += 1;
            self.inertia.positive += 1;
        } else {
            self.count(e1);
            self.count(e2);
        }
        self.ratio(e1, orig[0]);
        self.ratio(e2, orig[1]);
    }
}

/// The values of `A = K − σM` by their index into the union pattern's entries.
#[derive(Clone, Copy)]
pub(super) enum Values<'a> {
    /// `A`'s values themselves.
    Of(&'a [f64]),
    /// `K` and `M` on `A`'s own pattern: entry `e` is `k[e] − σ m[e]`, computed where it is
    /// read (the halves' gathers, `A_SS`), so no `nnz(A)` array is made per factorisation
    /// (49 MB on the 37k cabinet). The same operation as forming `A` first: the same values
    /// to the bit.
    Shifted {
        /// `K`'s values.
        k: &'a [f64],
        /// `M`'s values.
        m: &'a [f64],
        /// The shift σ.
        sigma: f64,
    },
}

impl Values<'_> {
    /// Entry `e` of `A`.
    #[inline]
    pub(super) fn get(&self, e: usize) -> f64 {
        match *self {
            Values::Of(a) => a[e],
            Values::Shifted { k, m, sigma } => k[e] - sigma * m[e],
        }
    }
}

/// Outcome of [`SplitSymbolic::factor`].
pub(super) enum SplitOutcome {
    /// The split factor.
    Done(Box<SplitFactor>),
    /// Use the unsplit path (an `LDLᵀ` breakdown where `LBLᵀ` was asked for).
    Fallback,
}

impl SplitSymbolic {
    fn factor_half(
        &self,
        h: usize,
        a_val: Values<'_>,
        ldlt: bool,
    ) -> Result<(HalfNumeric, Vec<f64>, Mat<f64>, f64), HalfFail> {
        let half = &self.halves[h];
        let nh = half.pos.len();
        let ns = half.sep.len();
        let mut vals: Vec<f64> = half.gather.iter().map(|&e| a_val.get(e as usize)).collect();
        if let Some(k) = half.stop_at {
            vals[k] = f64::NAN;
        }
        let b = SparseColMatRef::new(half.pattern.as_ref(), &vals);
        // `B_h` is stored in its elimination order (the symbolic factor's permutation is the
        // identity) as a sorted lower triangle: faer's supernodal kernels take it as it is.
        // (`SymbolicCholesky::factorize_numeric_*` would first copy it through the identity
        // permutation: 3 M entries per half of the 37k cabinet, 9 % of its page faults.)
        let sn = half.sn();
        let par = Par::Seq;
        let req = if ldlt {
            supernodal::factorize_supernodal_numeric_ldlt_scratch::<usize, f64>(
                sn,
                par,
                Default::default(),
            )
        } else {
            supernodal::factorize_supernodal_numeric_llt_scratch::<usize, f64>(
                sn,
                par,
                Default::default(),
            )
        };
        let mut mem = MemBuffer::try_new(req).map_err(|_| {
            HalfFail::Other(EigenError::Factorization(
                "out of memory for a half's factorisation".into(),
            ))
        })?;
        let stack = MemStack::new(&mut mem);
        // faer zero-fills the values itself; a recycled buffer has its pages mapped already
        let mut values = std::mem::take(&mut *half.spare.lock().unwrap_or_else(|e| e.into_inner()));
        if values.capacity() == 0 {
            // a fresh buffer from zeroed pages, which faer's fill is the first to write
            // (`resize` would write every value once more before it)
            values = vec![0.0; half.symbolic.len_val()];
        } else {
            // a recycled buffer lost its separator panels (see `drop_separator_panels`): only
            // those pages are new
            values.resize(half.symbolic.len_val(), 0.0);
        }
        if ldlt {
            let r = supernodal::factorize_supernodal_numeric_ldlt(
                &mut values,
                b.as_ref(),
                LdltRegularization::default(),
                sn,
                par,
                stack,
                Default::default(),
            );
            match (r, half.stop_at) {
                (Err(LdltError::ZeroPivot { index }), Some(_)) if index == nh => {}
                (Err(LdltError::ZeroPivot { index }), _) => return Err(HalfFail::Zero(index)),
                (Ok(_), Some(_)) => return Err(HalfFail::Zero(nh)),
                (Ok(_), None) => {}
            }
        } else {
            let r = supernodal::factorize_supernodal_numeric_llt(
                &mut values,
                b.as_ref(),
                LltRegularization::default(),
                sn,
                par,
                stack,
                Default::default(),
            );
            match (r, half.stop_at) {
                (Err(LltError::NonPositivePivot { index }), Some(_)) if index == nh => {}
                (Err(LltError::NonPositivePivot { index }), _) => {
                    return Err(HalfFail::NotPositive(index));
                }
                (Ok(_), Some(_)) => return Err(HalfFail::Zero(nh)),
                (Ok(_), None) => {}
            }
        }
        drop(vals);
        // pivots of A_hh, L⁽ʰ⁾ extracted and replaced by the identity
        let s = half.sn();
        let (begin, end) = (s.supernode_begin(), s.supernode_end());
        let (cpv, nps) = (s.col_ptr_for_val(), s.nnz_per_super());
        let rows = s.row_idx();
        let cpr = s.col_ptr_for_row_idx();
        let mut piv = Vec::with_capacity(nh);
        let mut lss = Mat::<f64>::zeros(ns, ns);
        for sn in 0..s.n_supernodes() {
            let (b0, e0) = (begin[sn], end[sn]);
            let nc = e0 - b0;
            let pat = &rows[cpr[sn]..][..nps[sn]];
            let nr = nc + pat.len();
            let blk = &mut values[cpv[sn]..cpv[sn] + nr * nc];
            for jl in 0..nc {
                let j = b0 + jl;
                let col = &mut blk[jl * nr..(jl + 1) * nr];
                if j < nh {
                    let d = col[jl];
                    piv.push(if ldlt { d } else { d * d });
                    continue;
                }
                let js = j - nh;
                for (r, v) in col.iter_mut().enumerate().skip(jl) {
                    let i = if r < nc { b0 + r } else { pat[r - nc] };
                    lss[(i - nh, js)] = *v;
                    *v = if r == jl { 1.0 } else { 0.0 };
                }
            }
        }
        if half.stop_at.is_some() {
            // faer stopped at the NaN on the separator's first pivot, after assembling the
            // separator supernode: `lss` holds `G_h = A_SS − U_h` except at (0, 0), where
            // `U_h[0,0] = Σ_c L[n_h, c]² d_c` over the half's columns c (d_c = 1 for LLᵀ).
            let mut u00 = 0.0;
            for sn in 0..s.n_supernodes() {
                let (b0, e0) = (begin[sn], end[sn]);
                if b0 >= nh {
                    break;
                }
                let pat = &rows[cpr[sn]..][..nps[sn]];
                let nc = e0 - b0;
                let nr = nc + pat.len();
                if let Ok(r) = pat.binary_search(&nh) {
                    for jl in 0..nc {
                        let col = &values[cpv[sn] + jl * nr..][..nr];
                        let l = col[nc + r];
                        u00 += if ldlt { l * l * col[jl] } else { l * l };
                    }
                }
            }
            lss[(0, 0)] = f64::NAN;
            drop_separator_panels(s, nh, &mut values);
            return Ok((HalfNumeric { values }, piv, lss, u00));
        }
        // G_h = L⁽ʰ⁾ D⁽ʰ⁾ L⁽ʰ⁾ᵀ (lower triangle)
        let mut g = Mat::<f64>::zeros(ns, ns);
        if ns > 0 {
            if ldlt {
                let mut w = lss.clone();
                for j in 0..ns {
                    let d = lss[(j, j)];
                    for i in j + 1..ns {
                        w[(i, j)] *= d;
                    }
                }
                faer::linalg::matmul::triangular::matmul(
                    g.as_mut(),
                    BlockStructure::TriangularLower,
                    Accum::Replace,
                    w.as_ref(),
                    BlockStructure::TriangularLower,
                    lss.transpose(),
                    BlockStructure::UnitTriangularUpper,
                    1.0,
                    par,
                );
            } else {
                faer::linalg::matmul::triangular::matmul(
                    g.as_mut(),
                    BlockStructure::TriangularLower,
                    Accum::Replace,
                    lss.as_ref(),
                    BlockStructure::TriangularLower,
                    lss.transpose(),
                    BlockStructure::TriangularUpper,
                    1.0,
                    par,
                );
            }
        }
        drop_separator_panels(s, nh, &mut values);
        Ok((HalfNumeric { values }, piv, g, f64::NAN))
    }

    /// Numeric split factorisation of `A` (lower triangle in original order, values on the
    /// union pattern), with the pivot checks of the unsplit path.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn factor(
        &self,
        a_val: Values<'_>,
        diag: &[f64],
        max_diag: f64,
        perm_fwd: &[usize],
        sigma: f64,
        kind: FactorKind,
        tol: f64,
        par: Par,
        side: SideJob<'_>,
    ) -> Result<SplitOutcome, EigenError> {
        let ldlt = kind != FactorKind::Llt;
        // The core of the half that finishes first runs `side` until the other half is done
        // (37k cabinet: 0.05–0.2 s of the first factorisation; which half it is varies)
        let finished = AtomicUsize::new(0);
        let other_done = AtomicBool::new(false);
        let run = |h: usize| {
            let r = self.factor_half(h, a_val, ldlt);
            if finished.fetch_add(1, AtomicOrdering::AcqRel) == 0 {
                side(&other_done);
            } else {
                other_done.store(true, AtomicOrdering::Release);
            }
            r
        };
        let (r0, r1) = rayon::join(|| run(0), || run(1));
        let n = self.n;
        let ns = self.ns;
        let off = n - ns;
        let dof_of = |h: usize, local: usize| -> usize {
            let nh = self.halves[h].pos.len();
            if local < nh {
                perm_fwd[self.halves[h].pos[local]]
            } else {
                perm_fwd[off + self.halves[h].sep[local - nh]]
            }
        };
        let mut ok = Vec::with_capacity(2);
        for (h, r) in [r0, r1].into_iter().enumerate() {
            match r {
                Ok(v) => ok.push(v),
                Err(HalfFail::Other(e)) => return Err(e),
                Err(HalfFail::NotPositive(index)) => {
                    // a non-positive pivot of A_hh or of G_h ≽ Ŝ: A is not positive definite
                    return Err(EigenError::NotPositiveDefinite {
                        dof: dof_of(h, index),
                        shift: sigma,
                    });
                }
                Err(HalfFail::Zero(index)) => {
                    if kind == FactorKind::Ldlt && index < self.halves[h].pos.len() {
                        return Err(EigenError::SingularMatrix {
                            dof: dof_of(h, index),
                            shift: sigma,
                            pivot: 0.0,
                        });
                    }
                    return Ok(SplitOutcome::Fallback);
                }
            }
        }
        let (h1, p1, mut g1, u1) = ok.pop().expect("two halves");
        let (h0, p0, mut g0, u0) = ok.pop().expect("two halves");
        // Ŝ = A_SS + Σ_h (G_h − A_SS) on S_h × S_h (lower triangle; S_h ascending), with the
        // operations of the dense formula (each G_h − A_SS formed first, then added) but A_SS
        // taken from its sparse entries: no dense copy of it
        let mut schur = self.dense_zeros();
        for &(e, i, j) in &self.ass {
            schur[(i, j)] += a_val.get(e);
        }
        for (h, g, u) in [(0, &mut g0, u0), (1, &mut g1, u1)] {
            let sep = &self.halves[h].sep;
            if self.halves[h].stop_at.is_some() {
                // G_h[0,0] of a half stopped at its first separator pivot: A_SS[0,0] − U_h[0,0]
                let a00: f64 = self.ass_local[h]
                    .iter()
                    .filter(|&&(_, i, j)| i == 0 && j == 0)
                    .map(|&(e, _, _)| a_val.get(e))
                    .sum();
                g[(0, 0)] = a00 - u;
            }
            for &(e, il, jl) in &self.ass_local[h] {
                g[(il, jl)] -= a_val.get(e);
            }
            for (jl, &sj) in sep.iter().enumerate() {
                for (il, &si) in sep.iter().enumerate().skip(jl) {
                    schur[(si, sj)] += g[(il, jl)];
                }
            }
        }
        drop((g0, g1));
        let mut g0 = schur;
        let mut scan = PivotScan {
            diag,
            floor: f64::EPSILON * max_diag,
            inertia: Inertia::default(),
            worst: (f64::INFINITY, 0, 0.0),
        };
        for (h, piv) in [p0, p1].iter().enumerate() {
            for (j, &p) in piv.iter().enumerate() {
                scan.one(p, dof_of(h, j));
            }
        }
        // both cores are free again: the dense factorisation may use them all
        let _ = par;
        let par = if rayon::current_num_threads() > 1 {
            Par::rayon(0)
        } else {
            Par::Seq
        };
        let schur = if kind == FactorKind::Llt {
            let mut mem = MemBuffer::new(
                faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                    ns,
                    par,
                    Default::default(),
                ),
            );
            let r = faer::linalg::cholesky::llt::factor::cholesky_in_place(
                g0.as_mut(),
                LltRegularization::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            );
            if let Err(LltError::NonPositivePivot { index }) = r {
                return Err(EigenError::NotPositiveDefinite {
                    dof: perm_fwd[(off + index).min(n - 1)],
                    shift: sigma,
                });
            }
            for j in 0..ns {
                let d = g0[(j, j)];
                scan.one(d * d, perm_fwd[off + j]);
            }
            DenseSchur::Llt(g0)
        } else {
            let mut subdiag = faer::diag::Diag::<f64>::zeros(ns);
            let mut fwd = vec![0usize; ns];
            let mut inv = vec![0usize; ns];
            let mut mem = MemBuffer::new(
                faer::linalg::cholesky::lblt::factor::cholesky_in_place_scratch::<usize, f64>(
                    ns,
                    par,
                    Default::default(),
                ),
            );
            let _ = faer::linalg::cholesky::lblt::factor::cholesky_in_place(
                g0.as_mut(),
                subdiag.as_mut(),
                &mut fwd,
                &mut inv,
                par,
                MemStack::new(&mut mem),
                Default::default(),
            );
            let sd = subdiag.column_vector();
            let mut j = 0;
            while j < ns {
                if sd[j] != 0.0 && j + 1 < ns {
                    scan.two(
                        g0[(j, j)],
                        g0[(j + 1, j + 1)],
                        sd[j],
                        [perm_fwd[off + fwd[j]], perm_fwd[off + fwd[j + 1]]],
                    );
                    j += 2;
                } else {
                    scan.one(g0[(j, j)], perm_fwd[off + fwd[j]]);
                    j += 1;
                }
            }
            DenseSchur::Lblt {
                l: g0,
                subdiag,
                fwd,
                inv,
            }
        };
        if scan.worst.0 <= tol || scan.inertia.zero > 0 {
            if kind == FactorKind::Lblt {
                return Ok(SplitOutcome::Fallback);
            }
            return Err(EigenError::SingularMatrix {
                dof: scan.worst.1,
                shift: sigma,
                pivot: scan.worst.2,
            });
        }
        Ok(SplitOutcome::Done(Box::new(SplitFactor {
            halves: [h0, h1],
            buffers: Default::default(),
            schur,
            ldlt,
            inertia: scan.inertia,
            min_pivot_ratio: scan.worst.0,
            min_pivot_dof: scan.worst.1,
        })))
    }

    /// The panels of half `h`'s factor, for [`trisolve`].
    fn panels<'a>(&'a self, h: usize, f: &'a SplitFactor) -> trisolve::Panels<'a> {
        let s = self.halves[h].sn();
        trisolve::Panels {
            begin: s.supernode_begin(),
            end: s.supernode_end(),
            row_ptr: s.col_ptr_for_row_idx(),
            val_ptr: s.col_ptr_for_val(),
            n_pattern: s.nnz_per_super(),
            rows: s.row_idx(),
            values: &f.halves[h].values,
        }
    }

    /// Forward pass of half `h` on `[b_h; 0]`: leaves `[D_h⁻¹ y_h; −LS_h y_h]` in `buf`
    /// (`n_h + |S_h|` rows of `k` values each, by rows of stride [`trisolve::row_stride`] as
    /// [`trisolve::Block`]; its previous content is discarded).
    fn forward(
        &self,
        h: usize,
        f: &SplitFactor,
        rhs: MatRef<'_, f64>,
        perm_fwd: &[usize],
        buf: &mut SolveBuffers,
    ) {
        let half = &self.halves[h];
        let nh = half.pos.len();
        let rows = nh + half.sep.len();
        let k = rhs.ncols();
        let ld = trisolve::row_stride(k);
        // by rows (`x[i·ld + j]`, zero padding); every entry is written before it is read (no
        // zero-filled pages faulted twice)
        let x = &mut buf.x;
        x.clear();
        x.reserve(rows * ld + 8);
        let off = x.as_ptr().align_offset(64).min(7);
        x.resize(off, 0.0);
        for &p in &half.pos {
            let src = perm_fwd[p];
            x.extend((0..ld).map(|j| if j < k { rhs[(src, j)] } else { 0.0 }));
        }
        x.resize(off + rows * ld, 0.0);
        (buf.off, buf.ld) = (off, ld);
        let x = &mut buf.x[off..];
        let mut blk = trisolve::Block { x, k, ld };
        trisolve::forward(&self.panels(h, f), nh, f.ldlt, &mut blk, &mut buf.work);
        if f.ldlt {
            let s = half.sn();
            let (begin, end, cpv, nps) = (
                s.supernode_begin(),
                s.supernode_end(),
                s.col_ptr_for_val(),
                s.nnz_per_super(),
            );
            let values = &f.halves[h].values;
            let mut d = Vec::with_capacity(nh);
            for sn in 0..s.n_supernodes() {
                if begin[sn] >= nh {
                    break;
                }
                let nc = end[sn] - begin[sn];
                let nr = nc + nps[sn];
                for jl in 0..nc {
                    if d.len() < nh {
                        d.push(values[cpv[sn] + jl * nr + jl]);
                    }
                }
            }
            for (row, dj) in buf.rows_mut().chunks_exact_mut(ld).zip(&d) {
                for xi in &mut row[..k] {
                    *xi /= dj;
                }
            }
        }
    }

    /// Backward pass of half `h` on `x = [D_h⁻¹ y_h; x_S]`: leaves `[x_h; x_S]`.
    fn backward(&self, h: usize, f: &SplitFactor, k: usize, buf: &mut SolveBuffers) {
        let half = &self.halves[h];
        let nh = half.pos.len();
        let ld = buf.ld;
        let x = &mut buf.x[buf.off..];
        let mut blk = trisolve::Block { x, k, ld };
        trisolve::backward(&self.panels(h, f), nh, f.ldlt, &mut blk, &mut buf.work);
    }

    /// Overwrites `rhs` (`n × k`, original DOF order) with `A⁻¹ rhs` (block formulas in the
    /// module docs; the halves' passes concurrently).
    pub(super) fn solve_in_place(
        &self,
        f: &SplitFactor,
        mut rhs: MatMut<'_, f64>,
        perm_fwd: &[usize],
        par: Par,
    ) {
        let k = rhs.ncols();
        if k == 0 {
            return;
        }
        let ns = self.ns;
        let off = self.n - ns;
        // each half's block and scratch are reused across solves (a fresh n_h × k block costs
        // its page faults, about 0.6 ms per MB on this host); a concurrent solve on the same
        // factor finds them taken and allocates its own
        let (mut g0, mut g1) = (f.buffers[0].try_lock().ok(), f.buffers[1].try_lock().ok());
        let (mut own0, mut own1) = (SolveBuffers::default(), SolveBuffers::default());
        let b0 = g0.as_deref_mut().unwrap_or(&mut own0);
        let b1 = g1.as_deref_mut().unwrap_or(&mut own1);
        {
            let r = rhs.rb();
            rayon::join(
                || self.forward(0, f, r, perm_fwd, b0),
                || self.forward(1, f, r, perm_fwd, b1),
            );
        }
        let (n0, n1) = (self.halves[0].pos.len(), self.halves[1].pos.len());
        let ld = b0.ld;
        debug_assert_eq!(ld, b1.ld, "both halves' blocks have the stride of k");
        let mut xs = Mat::<f64>::from_fn(ns, k, |i, j| rhs[(perm_fwd[off + i], j)]);
        for (h, x, nh) in [(0, b0.rows(), n0), (1, b1.rows(), n1)] {
            for (row, &si) in x[nh * ld..].chunks_exact(ld).zip(&self.halves[h].sep) {
                for (j, &v) in row[..k].iter().enumerate() {
                    xs[(si, j)] += v;
                }
            }
        }
        match &f.schur {
            DenseSchur::Llt(l) => faer::linalg::cholesky::llt::solve::solve_in_place_with_conj(
                l.as_ref(),
                Conj::No,
                xs.as_mut(),
                par,
                MemStack::new(&mut MemBuffer::new(StackReq::EMPTY)),
            ),
            DenseSchur::Lblt {
                l,
                subdiag,
                fwd,
                inv,
            } => {
                let mut mem = MemBuffer::new(
                    faer::linalg::cholesky::lblt::solve::solve_in_place_scratch::<usize, f64>(
                        ns, k, par,
                    ),
                );
                faer::linalg::cholesky::lblt::solve::solve_in_place_with_conj(
                    l.as_ref(),
                    l.diagonal(),
                    subdiag.as_ref(),
                    Conj::No,
                    PermRef::new_checked(fwd, inv, ns),
                    xs.as_mut(),
                    par,
                    MemStack::new(&mut mem),
                )
            }
        }
        for (h, x, nh) in [(0, b0.rows_mut(), n0), (1, b1.rows_mut(), n1)] {
            for (row, &si) in x[nh * ld..].chunks_exact_mut(ld).zip(&self.halves[h].sep) {
                for (j, v) in row[..k].iter_mut().enumerate() {
                    *v = xs[(si, j)];
                }
            }
        }
        rayon::join(|| self.backward(0, f, k, b0), || self.backward(1, f, k, b1));
        for (h, x) in [(0, b0.rows()), (1, b1.rows())] {
            for (row, &p) in x.chunks_exact(ld).zip(&self.halves[h].pos) {
                let dest = perm_fwd[p];
                for (j, &v) in row[..k].iter().enumerate() {
                    rhs[(dest, j)] = v;
                }
            }
        }
        for j in 0..k {
            for i in 0..ns {
                rhs[(perm_fwd[off + i], j)] = xs[(i, j)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::elimination_tree;
    use faer::sparse::{Pair, SymbolicSparseColMat};

    /// `parent[k] = min{i > k : L[i, k] ≠ 0}` from a dense symbolic elimination of the
    /// permuted pattern (fill by the rule "eliminating k joins its higher neighbours").
    fn reference(n: usize, edges: &[(usize, usize)], inv: &[usize]) -> Vec<usize> {
        let mut adj = vec![vec![false; n]; n];
        for &(i, j) in edges {
            let (p, q) = (inv[i], inv[j]);
            adj[p][q] = true;
            adj[q][p] = true;
        }
        let mut parent = vec![usize::MAX; n];
        for k in 0..n {
            let higher: Vec<usize> = (k + 1..n).filter(|&i| adj[i][k]).collect();
            parent[k] = higher.first().copied().unwrap_or(usize::MAX);
            for &a in &higher {
                for &b in &higher {
                    adj[a][b] = true;
                }
            }
        }
        parent
    }

    #[test]
    fn elimination_tree_matches_symbolic_elimination() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = |m: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % m as u64) as usize
        };
        for trial in 0..40 {
            let n = 5 + next(60);
            let mut edges = Vec::new();
            for j in 0..n {
                edges.push((j, j));
                for _ in 0..next(4) {
                    let i = next(n);
                    edges.push((i.max(j), i.min(j)));
                }
            }
            edges.sort_unstable();
            edges.dedup();
            let pairs: Vec<Pair<usize, usize>> =
                edges.iter().map(|&(i, j)| Pair::new(i, j)).collect();
            let (pattern, _) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs).unwrap();
            // a random permutation (Fisher–Yates)
            let mut fwd: Vec<usize> = (0..n).collect();
            for i in (1..n).rev() {
                fwd.swap(i, next(i + 1));
            }
            let mut inv = vec![0; n];
            for (i, &f) in fwd.iter().enumerate() {
                inv[f] = i;
            }
            assert_eq!(
                elimination_tree(pattern.as_ref(), &inv),
                reference(n, &edges, &inv),
                "trial {trial}, n = {n}"
            );
        }
    }
}
