//! Symmetric sparse matrix–vector and matrix–block products over lower-triangle storage.
//!
//! A symmetric matrix `A` is stored as its lower triangle `L` (row ≥ col) in compressed sparse
//! column form. The product is `A x = L x + Lᵀ x − diag(A) x`: every stored entry `a_ij` with
//! `i > j` contributes `a_ij x_j` to `y_i` and `a_ij x_i` to `y_j`; a diagonal entry contributes
//! once. One pass over the stored entries serves a panel of up to [`PANEL`] columns of the
//! block, held row-major as fixed-size arrays so the inner loops are unrolled.
//!
//! **Node blocks.** Shell matrices have 6 DOFs per node, so the 6 columns of a node share
//! their rows below the node's diagonal block: column `j + k` stores exactly the rows of
//! column `j` from its `k`-th on. Such a group of [`GROUP`] columns is detected from the
//! structure (never assumed) and processed together: each shared row `i` reads `x_i` and
//! updates `y_i` once for the 6 columns instead of 6 times. Columns not in a group take the
//! one-column path; both give `y` up to rounding order.
//!
//! **Parallel.** With `Par::Rayon(_)` (any thread count, even one) and enough work the stored
//! columns are cut into [`PAR_CHUNKS`] contiguous chunks of about equal stored entries (the
//! cut depends only on the matrix, not on the thread count). A chunk owning columns `j0..j1` writes rows `j0..j1` of `y`
//! directly and the rows `≥ j1` it reaches through `L x` into a private buffer; the buffers
//! are then added in chunk order. The result therefore does not depend on the number of
//! threads; it may differ from `Par::Seq` (one chunk) in the last bits, because the sums are
//! grouped differently.

use std::cell::RefCell;

use faer::reborrow::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Widest panel of columns of `x` handled in one pass over the matrix.
pub const PANEL: usize = 8;

/// Columns processed together when they form a node block (6 DOFs per node).
pub const GROUP: usize = 6;

/// A `Par` that selects the chunked parallel product of [`sym_lower_matmat`] (the thread count
/// is not read): fixed column chunks on rayon's pool, without faer's thread barriers, the same
/// bits for any thread count.
pub(crate) const PAR_CHUNKED: Par = Par::Rayon(std::num::NonZeroUsize::MIN);

/// Stored entries times panel width below which a product stays on one thread.
const PAR_WORK_THRESHOLD: usize = 1_000_000;

/// Chunks of columns of a parallel product (two: the far-row buffers of a chunk span most
/// rows on a mesh numbered by Gmsh, so more chunks cost more than they gain on 2 cores).
pub const PAR_CHUNKS: usize = 2;

/// `out = A · x` for the symmetric `A` whose lower triangle is `a_lower` (entries above the
/// diagonal are ignored).
///
/// `x` is `n × b` (any `b`; one pass over the matrix per panel of [`PANEL`] columns), `out` is
/// `n × b` and is overwritten. With `Par::Rayon(_)` and enough work the product runs in
/// [`PAR_CHUNKS`] chunks on rayon's pool (see the module docs: independent of the thread
/// count, equal to `Par::Seq` up to rounding).
///
/// # Panics
/// If the dimensions do not agree.
pub fn sym_lower_matmat(
    a_lower: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    mut out: MatMut<'_, f64>,
    par: Par,
) {
    let n = a_lower.nrows();
    assert_eq!(a_lower.ncols(), n, "matrix must be square");
    assert_eq!(x.nrows(), n, "x has the wrong number of rows");
    assert_eq!(out.nrows(), n, "out has the wrong number of rows");
    assert_eq!(
        out.ncols(),
        x.ncols(),
        "out has the wrong number of columns"
    );
    let b = x.ncols();
    if b == 0 || n == 0 {
        return;
    }
    let mut c0 = 0;
    while c0 < b {
        let w = (b - c0).min(PANEL);
        let xp = x.subcols(c0, w);
        let op = out.rb_mut().subcols_mut(c0, w);
        match w {
            1 => panel::<1>(a_lower, xp, op, par),
            2 => panel::<2>(a_lower, xp, op, par),
            3 => panel::<3>(a_lower, xp, op, par),
            4 => panel::<4>(a_lower, xp, op, par),
            5 => panel::<5>(a_lower, xp, op, par),
            6 => panel::<6>(a_lower, xp, op, par),
            7 => panel::<7>(a_lower, xp, op, par),
            _ => panel::<8>(a_lower, xp, op, par),
        }
        c0 += w;
    }
}

/// `A · x` as a new matrix; see [`sym_lower_matmat`].
pub fn sym_lower_mul(
    a_lower: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    par: Par,
) -> Mat<f64> {
    let mut out = Mat::zeros(x.nrows(), x.ncols());
    sym_lower_matmat(a_lower, x, out.as_mut(), par);
    out
}

/// Rows per block of the row-major copies.
const ROW_BLOCK: usize = 4096;

thread_local! {
    /// Row-major copies of `x` and `y` kept between products on this thread, so the
    /// repeated products of an iteration reuse mapped memory instead of faulting in fresh
    /// pages (`x`, `y` and the far rows of a parallel product; at most [`SCRATCH_MAX`] values
    /// each).
    static SCRATCH: RefCell<[Vec<f64>; 3]> = const { RefCell::new([Vec::new(), Vec::new(), Vec::new()]) };
}

/// Largest scratch array kept per thread (values).
const SCRATCH_MAX: usize = 1 << 25;

/// One panel of exactly `W` columns.
fn panel<const W: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    out: MatMut<'_, f64>,
    par: Par,
) {
    let len = a.nrows() * W;
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut s) if len <= SCRATCH_MAX => {
            let [xs, ys, fs] = &mut *s;
            panel_in::<W>(a, x, out, par, xs, ys, fs)
        }
        // re-entered on this thread (a rayon worker running another product while it
        // waits) or too large to keep: fresh buffers
        _ => panel_in::<W>(
            a,
            x,
            out,
            par,
            &mut Vec::new(),
            &mut Vec::new(),
            &mut Vec::new(),
        ),
    });
}

/// [`panel`] with the scratch vectors `xs`, `ys`, `fs` (any contents; resized here).
fn panel_in<const W: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    mut out: MatMut<'_, f64>,
    par: Par,
    xs: &mut Vec<f64>,
    ys: &mut Vec<f64>,
    fs: &mut Vec<f64>,
) {
    let n = a.nrows();
    if xs.len() < n * W {
        xs.resize(n * W, 0.0);
    }
    ys.clear();
    ys.resize(n * W, 0.0);
    let (xt, _) = xs[..n * W].as_chunks_mut::<W>();
    let (y, _) = ys.as_chunks_mut::<W>();
    // Row-major copy of x, block of rows by block of rows (cache-friendly both ways).
    for (blk, rows) in xt.chunks_mut(ROW_BLOCK).enumerate() {
        let r0 = blk * ROW_BLOCK;
        for c in 0..W {
            let col = x.col(c).subrows(r0, rows.len());
            for (r, v) in rows.iter_mut().zip(col.iter()) {
                r[c] = *v;
            }
        }
    }
    let xt: &[[f64; W]] = xt;
    let nnz = a.compute_nnz();
    // Whatever the thread count (even one), so the result depends only on `par`'s kind.
    let parallel = matches!(par, Par::Rayon(_)) && nnz * W >= PAR_WORK_THRESHOLD;
    if parallel {
        let chunks = split_by_nnz(a, PAR_CHUNKS);
        let mut own: Vec<&mut [[f64; W]]> = Vec::with_capacity(chunks.len());
        let mut rest = &mut *y;
        for &(j0, j1) in &chunks {
            let (head, tail) = rest.split_at_mut(j1 - j0);
            own.push(head);
            rest = tail;
        }
        // far rows j1..n of every chunk (a Gmsh numbering reaches most of them), carved
        // from one zeroed scratch array
        let far_len: Vec<usize> = chunks.iter().map(|&(_, j1)| n - j1).collect();
        let total: usize = far_len.iter().sum();
        fs.clear();
        fs.resize(total * W, 0.0);
        let (far_all, _) = fs.as_chunks_mut::<W>();
        let mut far: Vec<&mut [[f64; W]]> = Vec::with_capacity(chunks.len());
        let mut rest = far_all;
        for &l in &far_len {
            let (head, tail) = rest.split_at_mut(l);
            far.push(head);
            rest = tail;
        }
        chunks
            .par_iter()
            .zip(own.into_par_iter())
            .zip(far.par_iter_mut())
            .for_each(|((&(j0, j1), own), far)| accumulate_best::<W>(a, xt, own, far, j0, j1));
        // y[j1_c ..] += far_c, in chunk order for every row.
        y.par_chunks_mut(ROW_BLOCK)
            .enumerate()
            .for_each(|(blk, ys)| {
                let r0 = blk * ROW_BLOCK;
                let r1 = r0 + ys.len();
                for (&(_, j1), f) in chunks.iter().zip(&far) {
                    let (lo, hi) = (r0.max(j1), r1.min(j1 + f.len()));
                    for r in lo..hi.max(lo) {
                        add(&mut ys[r - r0], &f[r - j1]);
                    }
                }
            });
    } else {
        accumulate_best::<W>(a, xt, y, &mut [], 0, n);
    }
    for (blk, rows) in y.chunks(ROW_BLOCK).enumerate() {
        let r0 = blk * ROW_BLOCK;
        for c in 0..W {
            let col = out.rb_mut().col_mut(c).subrows_mut(r0, rows.len());
            for (o, r) in col.iter_mut().zip(rows) {
                *o = r[c];
            }
        }
    }
}

#[inline(always)]
fn add<const W: usize>(y: &mut [f64; W], x: &[f64; W]) {
    for c in 0..W {
        y[c] += x[c];
    }
}

#[inline(always)]
fn axpy<const W: usize>(y: &mut [f64; W], v: f64, x: &[f64; W]) {
    for c in 0..W {
        y[c] += v * x[c];
    }
}

/// Splits the columns into `parts` contiguous ranges with about equal stored entries.
fn split_by_nnz(a: SparseColMatRef<'_, usize, f64>, parts: usize) -> Vec<(usize, usize)> {
    let n = a.ncols();
    let sym = a.symbolic();
    let total = a.compute_nnz().max(1);
    let mut out = Vec::with_capacity(parts);
    let mut start = 0usize;
    let mut acc = 0usize;
    let mut k = 1usize;
    for j in 0..n {
        acc += sym.col_range(j).len();
        if acc * parts >= total * k && out.len() + 1 < parts {
            out.push((start, j + 1));
            start = j + 1;
            k += 1;
        }
    }
    out.push((start, n));
    out
}

/// Whether columns `j..j + GROUP` form a node block: column `j + k` holds exactly the rows
/// of column `j` from position `k` on, the first `GROUP` rows of column `j` are
/// `j..j + GROUP`, and every later row lies below them. Returns the position ranges'
/// starts of the `GROUP` columns and the number of shared rows below the block.
#[inline(always)]
fn node_group(
    a: SparseColMatRef<'_, usize, f64>,
    j: usize,
    j1: usize,
) -> Option<([usize; GROUP], usize)> {
    if j + GROUP > j1 {
        return None;
    }
    let sym = a.symbolic();
    let rows = sym.row_idx();
    let r0 = sym.col_range(j);
    let len = r0.len();
    if len < GROUP {
        return None;
    }
    let head = &rows[r0.start..r0.start + GROUP];
    if (0..GROUP).any(|k| head[k] != j + k) {
        return None;
    }
    let tail = &rows[r0.start + GROUP..r0.end];
    let mut starts = [r0.start; GROUP];
    for k in 1..GROUP {
        let rk = sym.col_range(j + k);
        if rk.len() != len - k || rows[rk.start + GROUP - k..rk.end] != *tail {
            return None;
        }
        if rows[rk.start..rk.start + GROUP - k] != head[k..] {
            return None;
        }
        starts[k] = rk.start;
    }
    if tail.iter().any(|&i| i < j + GROUP) {
        return None;
    }
    Some((starts, len - GROUP))
}

/// [`accumulate`] compiled for AVX2 with FMA when the processor has them (runtime detection;
/// the `[f64; W]` row operations then use 256-bit registers). Same arithmetic, same order.
fn accumulate_best<const W: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[[f64; W]],
    own: &mut [[f64; W]],
    far: &mut [[f64; W]],
    j0: usize,
    j1: usize,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma")]
        fn avx2<const W: usize>(
            a: SparseColMatRef<'_, usize, f64>,
            xt: &[[f64; W]],
            own: &mut [[f64; W]],
            far: &mut [[f64; W]],
            j0: usize,
            j1: usize,
        ) {
            accumulate::<W>(a, xt, own, far, j0, j1)
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor supports AVX2 and FMA (checked at run time).
            return unsafe { avx2::<W>(a, xt, own, far, j0, j1) };
        }
    }
    accumulate::<W>(a, xt, own, far, j0, j1)
}

/// `y += (L + Lᵀ − diag) x` restricted to the stored columns `j0..j1`: rows `j0..j1` go to
/// `own` (indexed from `j0`), rows `≥ j1` to `far` (indexed from `j1`, length `n − j1`).
#[inline(always)]
fn accumulate<const W: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[[f64; W]],
    own: &mut [[f64; W]],
    far: &mut [[f64; W]],
    j0: usize,
    j1: usize,
) {
    let sym = a.symbolic();
    let rows = sym.row_idx();
    let vals = a.val();
    let mut j = j0;
    while j < j1 {
        if let Some((starts, n_tail)) = node_group(a, j, j1) {
            let mut xg = [[0.0f64; W]; GROUP];
            xg.copy_from_slice(&xt[j..j + GROUP]);
            let mut yg = [[0.0f64; W]; GROUP];
            // diagonal block: entry (j + r, j + k), r ≥ k, at starts[k] + r − k
            for k in 0..GROUP {
                axpy(&mut yg[k], vals[starts[k]], &xg[k]);
                for r in k + 1..GROUP {
                    let v = vals[starts[k] + r - k];
                    let xk = xg[k];
                    axpy(&mut yg[r], v, &xk);
                    let xr = xg[r];
                    axpy(&mut yg[k], v, &xr);
                }
            }
            // shared rows below the block
            let tail_rows = &rows[starts[0] + GROUP..starts[0] + GROUP + n_tail];
            let tv: [&[f64]; GROUP] = std::array::from_fn(|k| {
                &vals[starts[k] + GROUP - k..starts[k] + GROUP - k + n_tail]
            });
            for (t, &i) in tail_rows.iter().enumerate() {
                let xi = xt[i];
                let mut acc = [0.0f64; W];
                for k in 0..GROUP {
                    let v = tv[k][t];
                    axpy(&mut acc, v, &xg[k]);
                    axpy(&mut yg[k], v, &xi);
                }
                let yi = if i < j1 {
                    &mut own[i - j0]
                } else {
                    &mut far[i - j1]
                };
                add(yi, &acc);
            }
            for k in 0..GROUP {
                add(&mut own[j + k - j0], &yg[k]);
            }
            j += GROUP;
            continue;
        }
        let xj = xt[j];
        let mut yj = [0.0f64; W];
        let range = sym.col_range(j);
        for (&i, &v) in rows[range.clone()].iter().zip(&vals[range]) {
            if i > j {
                axpy(&mut yj, v, &xt[i]);
                let yi = if i < j1 {
                    &mut own[i - j0]
                } else {
                    &mut far[i - j1]
                };
                axpy(yi, v, &xj);
            } else if i == j {
                axpy(&mut yj, v, &xj);
            }
        }
        add(&mut own[j - j0], &yj);
        j += 1;
    }
}
