//! Multifrontal numeric `LLᵀ` / `LDLᵀ` (no pivoting) over faer's supernodal symbolic
//! structure, writing faer's value layout so that faer's supernodal solves apply unchanged.
//!
//! # Method
//! The multifrontal method of Duff & Reid (*ACM TOMS* 9 (1983) 302–325), in the supernodal
//! form of Liu (*SIAM Review* 34 (1992) 82–109, §4): supernodes are processed in column order
//! (a topological order of the supernodal elimination tree). The frontal matrix of supernode
//! `s` (columns `J`, off-diagonal row pattern `P`) is
//!
//! ```text
//!   F_s = ⎡ F₁₁  ·  ⎤ = A[J∪P, J] (first |J| columns) ⊕ Σ_children U_c   (extend-add)
//!         ⎣ F₂₁  F₂₂⎦
//! ```
//!
//! and its partial factorisation `F₁₁ = L₁₁ D₁₁ L₁₁ᵀ`, `L₂₁ = F₂₁ L₁₁⁻ᵀ D₁₁⁻¹`,
//! `U_s = F₂₂ − L₂₁ D₁₁ L₂₁ᵀ` (`D = I` for `LLᵀ`) leaves the columns `[L₁₁; L₂₁]` of the factor
//! and the update matrix `U_s`, which is extend-added into the parent's front. The first `|J|`
//! columns of `F_s` are held in place in the factor's value array (faer's layout: the
//! `(|J|+|P|) × |J|` block of `s`, column-major, rows `J` then `P`), so only `U_s` is a
//! separate dense matrix. When only the inertia is wanted (a Sturm count), the block lives in a
//! reused buffer instead and the factor is never stored.
//!
//! Against faer 0.24's left-looking supernodal numeric factorisation (one gather–scatter
//! product per descendant and ancestor pair), each supernode here makes one dense update
//! `U_s −= L₂₁ D L₂₁ᵀ` (lower triangle only) and one scatter of `U_s`.
//!
//! **Stopping early** (`stop < n`, see `split.rs`): the columns `S = stop..n` are not factored
//! (a supernode that straddles `stop` is eliminated partially: its columns from `stop` on join
//! the rows of its update matrix, and its block keeps zeros there). Every update matrix that
//! lands on them is summed into one dense matrix `G = −A[S, H] A[H, H]⁻¹ A[H, S]`
//! (`H = 0..stop`), so that `A[S, S] + G` is the Schur complement of `A[H, H]`; the entries of
//! `A[S, S]` are not read.
//!
//! `LDLᵀ` without pivoting has no stability bound (Higham, *Accuracy and Stability of Numerical
//! Algorithms*, 2nd ed., §11.1); the callers test the pivots (see `factor.rs`).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltRegularization};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::linalg::matmul::triangular::{BlockStructure, matmul};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
};
use faer::prelude::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, Mat, MatMut, Par};

/// Why the factorisation stopped: the column (in the symbolic's order) whose pivot is not
/// positive (`LLᵀ`) or zero (`LDLᵀ`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct PivotFailure {
    pub column: usize,
}

/// Numeric factorisation of the lower triangle `a` (in the symbolic's column order: the
/// symbolic analysis was made with the identity ordering) into `values` (length
/// `sym.len_val()`, faer's supernodal layout, zero on entry; the entries of the columns from
/// `stop` on are left zero), or, with `values = None`, without storing the factor. `ldlt`
/// selects `LDLᵀ` (unit `L`, `D` on the diagonal) instead of `LLᵀ`. `pivots` receives the
/// pivots of the columns `0..stop` in order (`D`'s entries, or `L_jj²` for `LLᵀ`).
///
/// Returns the dense `(n − stop)²` matrix `G = −A[S, H] A[H, H]⁻¹ A[H, S]` (lower triangle;
/// `S = stop..n`, `H = 0..stop`; empty for `stop = n`): `A[S, S] + G` is the Schur complement
/// of `A[H, H]`.
///
/// # Errors
/// [`PivotFailure`] at the first failed pivot.
///
/// # Panics
/// If `stop > n`, if `values` has the wrong length, or if `a`'s pattern is not covered by the
/// symbolic factor.
pub(super) fn factor(
    sym: &SymbolicSupernodalCholesky<usize>,
    a: SparseColMatRef<'_, usize, f64>,
    ldlt: bool,
    stop: usize,
    mut values: Option<&mut [f64]>,
    pivots: &mut Vec<f64>,
) -> Result<Mat<f64>, PivotFailure> {
    let n = sym.nrows();
    assert!(stop <= n, "stop {stop} beyond the dimension {n}");
    if let Some(v) = &values {
        assert_eq!(v.len(), sym.len_val());
    }
    pivots.clear();
    let nsn = sym.n_supernodes();
    let (begin, end) = (sym.supernode_begin(), sym.supernode_end());
    let (cpr, cpv, nps, rows) = (
        sym.col_ptr_for_row_idx(),
        sym.col_ptr_for_val(),
        sym.nnz_per_super(),
        sym.row_idx(),
    );
    let pattern = |s: usize| &rows[cpr[s]..][..nps[s]];
    let mut col2sn = vec![0usize; n];
    for s in 0..nsn {
        col2sn[begin[s]..end[s]].fill(s);
    }
    // children of each supernode (CSR), from parent = supernode of the first pattern row
    let parent = |s: usize| pattern(s).iter().min().map(|&r| col2sn[r]);
    let mut child_ptr = vec![0usize; nsn + 1];
    for s in 0..nsn {
        if let Some(p) = parent(s) {
            child_ptr[p + 1] += 1;
        }
    }
    for s in 0..nsn {
        child_ptr[s + 1] += child_ptr[s];
    }
    let mut child = vec![0usize; child_ptr[nsn]];
    let mut fill = child_ptr.clone();
    for s in 0..nsn {
        if let Some(p) = parent(s) {
            child[fill[p]] = s;
            fill[p] += 1;
        }
    }
    drop(fill);

    let ng = n - stop;
    // filled by writes (see `take_zeroed`)
    let mut g = Mat::<f64>::from_fn(ng, ng, |_, _| 0.0);

    let max_nc = (0..nsn).map(|s| end[s] - begin[s]).max().unwrap_or(0);
    let req = if ldlt {
        faer::linalg::cholesky::ldlt::factor::cholesky_in_place_scratch::<f64>(
            max_nc,
            Par::Seq,
            Default::default(),
        )
    } else {
        faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
            max_nc,
            Par::Seq,
            Default::default(),
        )
    };
    let mut mem = MemBuffer::new(req);
    let mut map = vec![usize::MAX; n];
    let mut scatter = Scatter::default();
    // update matrices, column-major `np × np` (lower triangle valid); freed buffers are kept
    // for reuse (at the 37k cabinet's sizes a fresh `np²` block is an mmap of up to 50 MB whose
    // release costs a TLB shootdown on the other core)
    let mut contrib: Vec<Option<Vec<f64>>> = (0..nsn).map(|_| None).collect();
    let mut pool: Vec<Vec<f64>> = Vec::new();
    let mut w = Mat::<f64>::zeros(0, 0);
    for s in 0..nsn {
        let (b0, e0) = (begin[s], end[s]);
        if b0 >= stop {
            break;
        }
        let nc = e0 - b0;
        // eliminated columns: all of them, or those before `stop` in a supernode straddling it
        let k = e0.min(stop) - b0;
        let pat = pattern(s);
        let nr = nc + pat.len();
        // the update matrix has the trailing rows: columns b0+k..e0, then the pattern
        let nt = nr - k;
        let trail = |t: usize| {
            if t < nc - k {
                b0 + k + t
            } else {
                pat[t - (nc - k)]
            }
        };
        for r in 0..nc {
            map[b0 + r] = r;
        }
        for (i, &r) in pat.iter().enumerate() {
            map[r] = nc + i;
        }
        let mut own = Vec::new();
        let blk = match values.as_deref_mut() {
            Some(v) => &mut v[cpv[s]..][..nr * nc],
            None => {
                own = take(&mut pool, nr * nc);
                own[..nr * nc].fill(0.0);
                &mut own[..nr * nc]
            }
        };
        for jl in 0..k {
            let j = b0 + jl;
            let col = &mut blk[jl * nr..][..nr];
            for (i, &v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
                if i >= j {
                    col[map[i]] += v;
                }
            }
        }
        let children = &child[child_ptr[s]..child_ptr[s + 1]];
        // pass 1: the children's update columns that land on the eliminated columns
        for &c in children {
            if let Some(uc) = &contrib[c] {
                scatter.prepare(pattern(c), &map);
                scatter.add(uc, 0..scatter.split(k), blk, nr, 0);
            }
        }
        let f = MatMut::from_column_major_slice_mut(blk, nr, nc);
        let (f, _) = f.split_at_col_mut(k);
        let (mut l11, mut l21) = f.split_at_row_mut(k);
        let stack = MemStack::new(&mut mem);
        // U_s = −L₂₁ D L₂₁ᵀ is written (not accumulated), so its buffer needs no zeroing
        let mut ubuf = take(&mut pool, nt * nt);
        {
            let u = MatMut::from_column_major_slice_mut(&mut ubuf[..nt * nt], nt, nt);
            if ldlt {
                faer::linalg::cholesky::ldlt::factor::cholesky_in_place(
                    l11.rb_mut(),
                    LdltRegularization::default(),
                    Par::Seq,
                    stack,
                    Default::default(),
                )
                .map_err(|LdltError::ZeroPivot { index }| PivotFailure { column: b0 + index })?;
                if nt > 0 {
                    // X = F₂₁ L₁₁⁻ᵀ = L₂₁ D; U = −X D⁻¹ Xᵀ = −X L₂₁ᵀ
                    solve_unit_lower_triangular_in_place(
                        l11.as_ref(),
                        l21.rb_mut().transpose_mut(),
                        Par::Seq,
                    );
                    w.resize_with(nt, k, |_, _| 0.0);
                    w.copy_from(l21.as_ref());
                    for j in 0..k {
                        let inv = 1.0 / l11[(j, j)];
                        for v in l21.rb_mut().col_mut(j).iter_mut() {
                            *v *= inv;
                        }
                    }
                    matmul(
                        u,
                        BlockStructure::TriangularLower,
                        Accum::Replace,
                        w.as_ref(),
                        BlockStructure::Rectangular,
                        l21.as_ref().transpose(),
                        BlockStructure::Rectangular,
                        -1.0,
                        Par::Seq,
                    );
                }
            } else {
                faer::linalg::cholesky::llt::factor::cholesky_in_place(
                    l11.rb_mut(),
                    LltRegularization::default(),
                    Par::Seq,
                    stack,
                    Default::default(),
                )
                .map_err(|LltError::NonPositivePivot { index }| PivotFailure {
                    column: b0 + index,
                })?;
                if nt > 0 {
                    solve_lower_triangular_in_place(
                        l11.as_ref(),
                        l21.rb_mut().transpose_mut(),
                        Par::Seq,
                    );
                    matmul(
                        u,
                        BlockStructure::TriangularLower,
                        Accum::Replace,
                        l21.as_ref(),
                        BlockStructure::Rectangular,
                        l21.as_ref().transpose(),
                        BlockStructure::Rectangular,
                        -1.0,
                        Par::Seq,
                    );
                }
            }
        }
        pivots.extend((0..k).map(|j| {
            let d = blk[j * nr + j];
            if ldlt { d } else { d * d }
        }));
        if values.is_none() {
            pool.push(own);
        }
        // pass 2: the children's remaining update columns land on U_s
        for &c in children {
            if let Some(uc) = contrib[c].take() {
                scatter.prepare(pattern(c), &map);
                let q0 = scatter.split(k);
                scatter.add(&uc, q0..pattern(c).len(), &mut ubuf, nt, k);
                pool.push(uc);
            }
        }
        if nt == 0 {
            pool.push(ubuf);
            continue;
        }
        if trail(0) >= stop {
            // the update lands on the unfactored columns: sum it into G
            for q in 0..nt {
                let src = &ubuf[q * nt + q..(q + 1) * nt];
                let dst = g.col_as_slice_mut(trail(q) - stop);
                for (t, &v) in (q..nt).zip(src) {
                    dst[trail(t) - stop] += v;
                }
            }
            pool.push(ubuf);
        } else {
            contrib[s] = Some(ubuf);
        }
    }
    Ok(g)
}

/// Extend-add of one update matrix `U_c` (rows `P_c`) into a front: the local rows
/// `idx[p] = map[P_c[p]]` (increasing), grouped into runs of consecutive targets so that the
/// inner loop is a contiguous, vectorisable slice addition (a shell node's six DOFs are
/// consecutive in both fronts).
#[derive(Default)]
struct Scatter {
    idx: Vec<usize>,
    /// `(first p, first target, length)`
    runs: Vec<(usize, usize, usize)>,
}

impl Scatter {
    fn prepare(&mut self, patc: &[usize], map: &[usize]) {
        self.idx.clear();
        self.idx.extend(patc.iter().map(|&r| map[r]));
        self.runs.clear();
        let mut p = 0;
        while p < self.idx.len() {
            let t = self.idx[p];
            let mut l = 1;
            while p + l < self.idx.len() && self.idx[p + l] == t + l {
                l += 1;
            }
            self.runs.push((p, t, l));
            p += l;
        }
    }

    /// First update column whose target is not below `nc` (a column of the parent's `U`).
    fn split(&self, nc: usize) -> usize {
        self.idx.partition_point(|&t| t < nc)
    }

    /// Adds the lower triangle of columns `cols` of `uc` (`npc × npc`) into `dst`
    /// (column-major, leading dimension `ld`, target rows and columns offset by `off`).
    fn add(
        &self,
        uc: &[f64],
        cols: std::ops::Range<usize>,
        dst: &mut [f64],
        ld: usize,
        off: usize,
    ) {
        let npc = self.idx.len();
        let mut r0 = 0;
        for q in cols {
            while self.runs[r0].0 + self.runs[r0].2 <= q {
                r0 += 1;
            }
            let col = &uc[q * npc..(q + 1) * npc];
            let d = &mut dst[(self.idx[q] - off) * ld..][..ld];
            for &(p0, t0, l) in &self.runs[r0..] {
                let skip = q.saturating_sub(p0);
                let dd = &mut d[t0 + skip - off..t0 + l - off];
                for (x, &y) in dd.iter_mut().zip(&col[p0 + skip..p0 + l]) {
                    *x += y;
                }
            }
        }
    }
}

/// A buffer of at least `len` values (contents unspecified), reusing the smallest pooled buffer
/// that is large enough. New buffers are written before use (`U_s` by the update product), so a
/// calloc'd block's pages fault once, on that first write.
fn take(pool: &mut Vec<Vec<f64>>, len: usize) -> Vec<f64> {
    let best = pool
        .iter()
        .enumerate()
        .filter(|(_, b)| b.len() >= len)
        .min_by_key(|(_, b)| b.len())
        .map(|(i, _)| i);
    match best {
        Some(i) => pool.swap_remove(i),
        None => vec![0.0; len],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::perm::PermRef;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::cholesky::SymbolicCholesky;
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
    };
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{MatRef, Side, linalg::solvers::Solve};

    /// A 3-DOF-per-node grid operator `nx × ny` (dense node blocks coupling neighbours), made
    /// symmetric; `shift` is subtracted from the diagonal (indefinite for large shifts).
    fn grid(nx: usize, ny: usize, shift: f64) -> Mat<f64> {
        let (dof, nn) = (3, nx * ny);
        let n = dof * nn;
        let mut a = Mat::<f64>::zeros(n, n);
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for y in 0..ny {
            for x in 0..nx {
                let p = y * nx + x;
                let mut nb = vec![p];
                if x + 1 < nx {
                    nb.push(p + 1);
                }
                if y + 1 < ny {
                    nb.push(p + nx);
                }
                for &q in &nb[1..] {
                    for i in 0..dof {
                        for j in 0..dof {
                            let v = 0.3 * rnd();
                            a[(dof * p + i, dof * q + j)] += v;
                            a[(dof * q + j, dof * p + i)] += v;
                        }
                    }
                }
            }
        }
        for i in 0..n {
            let off: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
            a[(i, i)] = off + 0.5 + (i % 5) as f64 * 0.1 - shift;
        }
        a
    }

    /// Lower triangle of `a` as a sparse matrix, entries with `|v| > 0` (and the diagonal).
    fn lower(a: &Mat<f64>) -> SparseColMat<usize, f64> {
        let n = a.nrows();
        let mut t = Vec::new();
        for j in 0..n {
            for i in j..n {
                if a[(i, j)] != 0.0 || i == j {
                    t.push(Triplet::new(i, j, a[(i, j)]));
                }
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).expect("triplets")
    }

    fn symbolic(a: &SparseColMat<usize, f64>) -> SymbolicCholesky<usize> {
        let n = a.nrows();
        let id: Vec<usize> = (0..n).collect();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Custom(PermRef::new_checked(&id, &id, n)),
            params,
        )
        .expect("symbolic")
    }

    fn supernodal(s: &SymbolicCholesky<usize>) -> &SymbolicSupernodalCholesky<usize> {
        match s.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => s,
            SymbolicCholeskyRaw::Simplicial(_) => panic!("forced supernodal"),
        }
    }

    /// Dense `L` (unit for `LDLᵀ`) and `D` of the first `stop` columns from faer's layout.
    fn unpack(
        s: &SymbolicSupernodalCholesky<usize>,
        values: &[f64],
        stop: usize,
        ldlt: bool,
    ) -> (Mat<f64>, Vec<f64>) {
        let n = s.nrows();
        let mut l = Mat::<f64>::zeros(n, stop);
        let mut d = vec![1.0; stop];
        let (begin, end) = (s.supernode_begin(), s.supernode_end());
        for sn in 0..s.n_supernodes() {
            let (b0, e0) = (begin[sn], end[sn]);
            let nc = e0 - b0;
            let pat = &s.row_idx()[s.col_ptr_for_row_idx()[sn]..][..s.nnz_per_super()[sn]];
            let nr = nc + pat.len();
            let blk = &values[s.col_ptr_for_val()[sn]..][..nr * nc];
            for jl in 0..nc {
                let j = b0 + jl;
                for r in jl..nr {
                    let v = blk[jl * nr + r];
                    let i = if r < nc { b0 + r } else { pat[r - nc] };
                    if j >= stop {
                        assert_eq!(v, 0.0, "unfactored column {j} written at row {i}");
                        continue;
                    }
                    if ldlt && r == jl {
                        d[j] = v;
                        l[(i, j)] = 1.0;
                    } else {
                        l[(i, j)] = v;
                    }
                }
            }
        }
        (l, d)
    }

    fn max_abs(a: MatRef<'_, f64>) -> f64 {
        let mut m = 0.0f64;
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                m = m.max(a[(i, j)].abs());
            }
        }
        m
    }

    /// For every stop column (supernode boundaries and columns inside supernodes alike), the
    /// factor reproduces `A[:, H]` and `G` equals the dense `−A_SH A_HH⁻¹ A_HS`.
    fn check(shift: f64, ldlt: bool) {
        let dense = grid(6, 5, shift);
        let n = dense.nrows();
        let a = lower(&dense);
        let sym = symbolic(&a);
        let s = supernodal(&sym);
        assert!(
            (0..s.n_supernodes()).any(|k| s.supernode_end()[k] - s.supernode_begin()[k] > 1),
            "the test needs supernodes wider than one column"
        );
        let scale = max_abs(dense.as_ref());
        for stop in 0..=n {
            let mut values = vec![0.0; s.len_val()];
            let mut piv = Vec::new();
            let g = factor(s, a.as_ref(), ldlt, stop, Some(&mut values), &mut piv).expect("pivots");
            let mut piv_only = Vec::new();
            let g_only = factor(s, a.as_ref(), ldlt, stop, None, &mut piv_only).expect("pivots");
            assert_eq!(
                piv, piv_only,
                "stop {stop}: pivots without the stored factor"
            );
            assert!(g == g_only, "stop {stop}: G without the stored factor");
            let (l, d) = unpack(s, &values, stop, ldlt);
            for j in 0..stop {
                let want = if ldlt { d[j] } else { l[(j, j)] * l[(j, j)] };
                assert_eq!(piv[j], want, "stop {stop}: pivot {j}");
            }
            if ldlt && stop == n {
                let neg = d.iter().filter(|&&x| x < 0.0).count();
                assert!(
                    neg > n / 10,
                    "only {neg} negative pivots: not an indefinite test"
                );
            }
            // L D L[H, :]ᵀ = A[:, H]
            let mut ld = l.clone();
            for j in 0..stop {
                for i in 0..n {
                    ld[(i, j)] *= d[j];
                }
            }
            let rec = &ld * l.subrows(0, stop).transpose();
            let err = max_abs((&rec - dense.subcols(0, stop)).as_ref());
            assert!(err < 1e-12 * scale, "stop {stop}: |LDLᵀ − A| = {err:e}");
            // G = −A_SH A_HH⁻¹ A_HS (lower triangle)
            let ns = n - stop;
            assert_eq!((g.nrows(), g.ncols()), (ns, ns));
            if ns == 0 || stop == 0 {
                assert!(max_abs(g.as_ref()) == 0.0);
                continue;
            }
            let ahh = dense.submatrix(0, 0, stop, stop).to_owned();
            let ahs = dense.submatrix(0, stop, stop, ns).to_owned();
            let x = ahh.partial_piv_lu().solve(&ahs);
            let want = -(dense.submatrix(stop, 0, ns, stop) * &x);
            for j in 0..ns {
                for i in j..ns {
                    let e = (g[(i, j)] - want[(i, j)]).abs();
                    assert!(e < 1e-10 * scale, "stop {stop}: G[{i},{j}] off by {e:e}");
                }
            }
        }
    }

    #[test]
    fn llt_reproduces_a_and_its_schur_complement_at_every_stop() {
        check(0.0, false);
    }

    #[test]
    fn ldlt_of_an_indefinite_matrix_reproduces_a_and_its_schur_complement_at_every_stop() {
        // a shift that makes about a third of the pivots negative
        let dense = grid(6, 5, 0.0);
        let mut diag: Vec<f64> = (0..dense.nrows()).map(|i| dense[(i, i)]).collect();
        diag.sort_by(f64::total_cmp);
        check(diag[diag.len() / 3], true);
    }

    #[test]
    fn llt_names_the_first_non_positive_pivot() {
        let mut dense = grid(4, 4, 0.0);
        let n = dense.nrows();
        // make column 17 a negative pivot by a dominant negative diagonal
        dense[(17, 17)] = -100.0;
        let a = lower(&dense);
        let sym = symbolic(&a);
        let s = supernodal(&sym);
        let mut values = vec![0.0; s.len_val()];
        let err = factor(s, a.as_ref(), false, n, Some(&mut values), &mut Vec::new())
            .expect_err("indefinite");
        assert_eq!(err, PivotFailure { column: 17 });
    }
}
