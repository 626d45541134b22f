//! Symmetric sparse matrix–vector and matrix–block products over lower-triangle storage.
//!
//! A symmetric matrix `A` is stored as its lower triangle `L` (row ≥ col) in compressed sparse
//! column form. The product is `A x = L x + Lᵀ x − diag(A) x`: every stored entry `a_ij` with
//! `i > j` contributes `a_ij x_j` to `y_i` and `a_ij x_i` to `y_j`; a diagonal entry contributes
//! once. One pass over the stored entries serves a panel of up to [`PANEL`] columns of the
//! block.
//!
//! **Node blocks.** Shell matrices have 6 DOFs per node, so the 6 columns of a node share
//! their rows below the node's diagonal block: column `j + k` stores exactly the rows of
//! column `j` from its `k`-th on. Such a group of [`GROUP`] columns is detected from the
//! structure (never assumed; [`SymLower`] keeps what it found for an iteration's repeated
//! products) and processed together. Columns not in a group take a one-column path; both
//! give `y` up to rounding order.
//!
//! **Two kernels.** Where the processor has AVX-512F the product runs on `x` and `y` in place
//! (column-major): a neighbouring node's 6 shared rows are a stored 6 × 6 block, whose
//! columns give `y_I += B x_J` and whose rows, transposed in registers, `y_J += Bᵀ x_I`
//! (module `wide`). Elsewhere, and for a row-strided `x`, the panel is copied to rows of `W`
//! values (fixed-size arrays, so the loops unroll) and each shared row `i` reads `x_i` and
//! updates `y_i` once for the 6 columns. On the 37k cabinet's `M` (6.1 M stored entries, 6
//! columns) a product takes 13–14 ms on two cores with the first and its kept blocks, against
//! 25–33 ms with the second finding the blocks on every call (`eigen_bench`'s Lanczos
//! orthogonalisation, whose `M·U` it is, 0.53–0.66 → 0.43–0.50 s in three interleaved pairs).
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
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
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
/// count, equal to `Par::Seq` up to rounding). Each call finds the node blocks anew; an
/// iteration that multiplies by the same matrix many times keeps a [`SymLower`].
///
/// # Panics
/// If the dimensions do not agree.
pub fn sym_lower_matmat(
    a_lower: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    out: MatMut<'_, f64>,
    par: Par,
) {
    SymLower::new(a_lower.symbolic()).matmat(a_lower, x, out, par);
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

/// A lower-triangle pattern with its node blocks and parallel chunks found once, for the
/// repeated products of an iteration (`M·U` every Lanczos step; `K·Φ` and `M·Φ` of the
/// Rayleigh quotients, when `K` and `M` share their pattern).
///
/// Finding the node blocks compares every column's row indices with its node's first column
/// (on the 37k cabinet 4 ms, a seventh of a 6-column product before the blocks were kept).
#[derive(Clone, Debug)]
pub struct SymLower<'a> {
    sym: SymbolicSparseColMatRef<'a, usize>,
    /// `group[j]`: columns `j..j + GROUP` form a node block inside one chunk.
    group: Vec<bool>,
    /// The parallel chunks of columns (about equal stored entries).
    chunks: Vec<(usize, usize)>,
}

impl<'a> SymLower<'a> {
    /// Finds the node blocks of `sym` (a square lower-triangle pattern).
    ///
    /// # Panics
    /// If `sym` is not square.
    pub fn new(sym: SymbolicSparseColMatRef<'a, usize>) -> Self {
        let n = sym.nrows();
        assert_eq!(sym.ncols(), n, "matrix must be square");
        let chunks = split_by_nnz(sym, PAR_CHUNKS);
        let mut group = vec![false; n];
        for &(j0, j1) in &chunks {
            let mut j = j0;
            while j < j1 {
                if node_group(sym, j, j1).is_some() {
                    group[j] = true;
                    j += GROUP;
                } else {
                    j += 1;
                }
            }
        }
        Self { sym, group, chunks }
    }

    /// Whether `a`'s pattern is this one (the same arrays, not a copy), so that
    /// [`SymLower::matmat`] takes it.
    pub fn serves(&self, a: SparseColMatRef<'_, usize, f64>) -> bool {
        let s = a.symbolic();
        std::ptr::eq(s.col_ptr(), self.sym.col_ptr())
            && std::ptr::eq(s.row_idx(), self.sym.row_idx())
            && s.col_nnz().is_none() == self.sym.col_nnz().is_none()
    }

    /// `out = A · x` for the matrix `a_lower` on this pattern; see [`sym_lower_matmat`].
    ///
    /// # Panics
    /// If `a_lower` is not on this pattern (the same arrays) or the dimensions disagree.
    pub fn matmat(
        &self,
        a_lower: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        out: MatMut<'_, f64>,
        par: Par,
    ) {
        self.matmat_of(a_lower, x, out, par, false);
    }

    /// `out = |A| · x`, `|A|` the matrix of the absolute values of `a_lower`'s entries, taken
    /// as the entries are read (no copy of the values: on the 150k cabinet the two copies
    /// for `|K|` and `|M|` were 390 MB of fresh pages, 0.8 s here); the same kernels as
    /// [`SymLower::matmat`]. It serves the rounding floors of the residuals.
    ///
    /// # Panics
    /// As [`SymLower::matmat`].
    pub fn matmat_abs(
        &self,
        a_lower: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        out: MatMut<'_, f64>,
        par: Par,
    ) {
        self.matmat_of(a_lower, x, out, par, true);
    }

    /// [`SymLower::matmat`], or [`SymLower::matmat_abs`] for `abs`.
    fn matmat_of(
        &self,
        a_lower: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        mut out: MatMut<'_, f64>,
        par: Par,
        abs: bool,
    ) {
        assert!(self.serves(a_lower), "the matrix is not on this pattern");
        let n = a_lower.nrows();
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
        let wide = wide::available() && x.row_stride() == 1 && out.row_stride() == 1;
        let mut c0 = 0;
        while c0 < b {
            let w = (b - c0).min(PANEL);
            let xp = x.subcols(c0, w);
            let op = out.rb_mut().subcols_mut(c0, w);
            if wide {
                match w {
                    1 => self.panel_wide::<1>(a_lower, xp, op, par, abs),
                    2 => self.panel_wide::<2>(a_lower, xp, op, par, abs),
                    3 => self.panel_wide::<3>(a_lower, xp, op, par, abs),
                    4 => self.panel_wide::<4>(a_lower, xp, op, par, abs),
                    5 => self.panel_wide::<5>(a_lower, xp, op, par, abs),
                    6 => self.panel_wide::<6>(a_lower, xp, op, par, abs),
                    7 => self.panel_wide::<7>(a_lower, xp, op, par, abs),
                    _ => self.panel_wide::<8>(a_lower, xp, op, par, abs),
                }
            } else {
                // the portable kernel, with the entries' absolute values for `abs`
                macro_rules! portable {
                    ($w:literal) => {
                        if abs {
                            self.panel::<$w>(a_lower, xp, op, par, accumulate_best::<$w, true>)
                        } else {
                            self.panel::<$w>(a_lower, xp, op, par, accumulate_best::<$w, false>)
                        }
                    };
                }
                match w {
                    1 => portable!(1),
                    2 => portable!(2),
                    3 => portable!(3),
                    4 => portable!(4),
                    5 => portable!(5),
                    6 => portable!(6),
                    7 => portable!(7),
                    _ => portable!(8),
                }
            }
            c0 += w;
        }
    }

    /// `A · x` as a new matrix; see [`SymLower::matmat`].
    pub fn mul(
        &self,
        a_lower: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        par: Par,
    ) -> Mat<f64> {
        let mut out = Mat::zeros(x.nrows(), x.ncols());
        self.matmat(a_lower, x, out.as_mut(), par);
        out
    }

    /// One panel of `W` columns by the AVX-512F kernel ([`wide`]), on `x` and `out` in place
    /// (both with unit row stride); in [`PAR_CHUNKS`] chunks as [`SymLower::panel`].
    fn panel_wide<const W: usize>(
        &self,
        a: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        mut out: MatMut<'_, f64>,
        par: Par,
        abs: bool,
    ) {
        let n = a.nrows();
        debug_assert_eq!(x.ncols(), W);
        out.fill(0.0);
        let ldx = x.col_stride().unsigned_abs();
        let ldy = out.col_stride().unsigned_abs();
        let (xp, yp) = (x.as_ptr(), out.as_ptr_mut());
        let view = |ptr: *mut f64, ld, r0, rows| wide::Cols { ptr, ld, r0, rows };
        let parallel = matches!(par, Par::Rayon(_)) && a.compute_nnz() * W >= PAR_WORK_THRESHOLD;
        if !parallel {
            let all = view(yp, ldy, 0, n);
            // SAFETY: AVX-512F is present (checked by the caller); x and out are n × W with
            // unit row stride and the given column strides; `out` is written only here
            unsafe { wide::accumulate::<W>(a, &self.group, xp, ldx, all, all, 0, n, abs) };
            return;
        }
        // the far rows j1..n of every chunk, column-major (n − j1) × W each, in one zeroed
        // array kept on this thread (a fresh one faults in its pages on every product)
        let chunks = &self.chunks;
        let far_len: Vec<usize> = chunks.iter().map(|&(_, j1)| n - j1).collect();
        let total = far_len.iter().sum::<usize>() * W;
        let mut fresh = Vec::new();
        let mut kept = SCRATCH.with(|cell| {
            cell.try_borrow_mut()
                .ok()
                .filter(|_| total <= SCRATCH_MAX)
                .map(|mut s| std::mem::take(&mut s[2]))
        });
        let fs = kept.as_mut().unwrap_or(&mut fresh);
        fs.clear();
        fs.resize(total, 0.0);
        let mut far_views = Vec::with_capacity(chunks.len());
        let mut offset = 0;
        for (&l, &(_, j1)) in far_len.iter().zip(chunks) {
            far_views.push(view(fs[offset..].as_mut_ptr(), l, j1, l));
            offset += l * W;
        }
        let xv = view(xp.cast_mut(), ldx, 0, n);
        let yv = view(yp, ldy, 0, n);
        chunks
            .par_iter()
            .zip(&far_views)
            .for_each(|(&(j0, j1), &far)| {
                let (xv, yv) = (&xv, &yv);
                let own = view(yv.ptr.wrapping_add(j0), yv.ld, j0, j1 - j0);
                // SAFETY: as above; the chunks write the disjoint rows j0..j1 of `out` and their
                // own far blocks, and only read x
                unsafe {
                    wide::accumulate::<W>(a, &self.group, xv.ptr, xv.ld, own, far, j0, j1, abs)
                };
            });
        // out[j1_c ..] += far_c, in chunk order
        let mut offset = 0;
        for (&l, &(_, j1)) in far_len.iter().zip(chunks) {
            for c in 0..W {
                let dst = out.rb_mut().col_mut(c).subrows_mut(j1, l);
                let src = &fs[offset + c * l..offset + (c + 1) * l];
                for (o, v) in dst.iter_mut().zip(src) {
                    *o += *v;
                }
            }
            offset += l * W;
        }
        if let Some(buf) = kept {
            SCRATCH.with(|cell| {
                if let Ok(mut s) = cell.try_borrow_mut() {
                    s[2] = buf;
                }
            });
        }
    }

    /// One panel of the `x.ncols() ≤ W` columns of `x`, held in rows of `W` values (the
    /// lanes past `x.ncols()` are zero and are not written back).
    fn panel<const W: usize>(
        &self,
        a: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        out: MatMut<'_, f64>,
        par: Par,
        kernel: Kernel<W>,
    ) {
        let len = a.nrows() * W;
        SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut s) if len <= SCRATCH_MAX => {
                let [xs, ys, fs] = &mut *s;
                self.panel_in::<W>(a, x, out, par, kernel, [xs, ys, fs])
            }
            // re-entered on this thread (a rayon worker running another product while it
            // waits) or too large to keep: fresh buffers
            _ => self.panel_in::<W>(
                a,
                x,
                out,
                par,
                kernel,
                [&mut Vec::new(), &mut Vec::new(), &mut Vec::new()],
            ),
        });
    }

    /// [`SymLower::panel`] with the scratch vectors `xs`, `ys`, `fs` (any contents; resized
    /// here).
    fn panel_in<const W: usize>(
        &self,
        a: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        mut out: MatMut<'_, f64>,
        par: Par,
        kernel: Kernel<W>,
        [xs, ys, fs]: [&mut Vec<f64>; 3],
    ) {
        let n = a.nrows();
        let used = x.ncols();
        debug_assert!(used <= W);
        if xs.len() < n * W {
            xs.resize(n * W, 0.0);
        }
        ys.clear();
        ys.resize(n * W, 0.0);
        let (xt, _) = xs[..n * W].as_chunks_mut::<W>();
        let (y, _) = ys.as_chunks_mut::<W>();
        // Row-major copy of x: every row written whole, the columns read as streams; the
        // unused lanes zeroed (the scratch keeps an earlier product's values).
        let cols: Vec<_> = (0..used).map(|c| x.col(c)).collect();
        for (r, row) in xt.iter_mut().enumerate() {
            let mut v = [0.0f64; W];
            for (c, col) in cols.iter().enumerate() {
                v[c] = col[r];
            }
            *row = v;
        }
        let xt: &[[f64; W]] = xt;
        let nnz = a.compute_nnz();
        // Whatever the thread count (even one), so the result depends only on `par`'s kind.
        let parallel = matches!(par, Par::Rayon(_)) && nnz * W >= PAR_WORK_THRESHOLD;
        if parallel {
            let chunks = &self.chunks;
            let mut own: Vec<&mut [[f64; W]]> = Vec::with_capacity(chunks.len());
            let mut rest = &mut *y;
            for &(j0, j1) in chunks {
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
                .for_each(|((&(j0, j1), own), far)| kernel(a, &self.group, xt, own, far, j0, j1));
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
            kernel(a, &self.group, xt, y, &mut [], 0, n);
        }
        for (c, col) in out.rb_mut().col_iter_mut().enumerate() {
            for (o, row) in col.iter_mut().zip(y.iter()) {
                *o = row[c];
            }
        }
    }
}

/// The kernel of a panel: `y += (L + Lᵀ − diag) x` over the stored columns `j0..j1` of `L`,
/// on row-major rows of `W` values, with the node blocks `group` (see [`accumulate`]).
type Kernel<const W: usize> = fn(
    SparseColMatRef<'_, usize, f64>,
    &[bool],
    &[[f64; W]],
    &mut [[f64; W]],
    &mut [[f64; W]],
    usize,
    usize,
);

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
fn split_by_nnz(sym: SymbolicSparseColMatRef<'_, usize>, parts: usize) -> Vec<(usize, usize)> {
    let n = sym.ncols();
    let total = sym.compute_nnz().max(1);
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
fn node_group(
    sym: SymbolicSparseColMatRef<'_, usize>,
    j: usize,
    j1: usize,
) -> Option<([usize; GROUP], usize)> {
    if j + GROUP > j1 {
        return None;
    }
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

/// The position-range starts of a node block found by [`node_group`] (`group[j]`) and the
/// number of its shared rows.
#[inline(always)]
fn group_at(sym: SymbolicSparseColMatRef<'_, usize>, j: usize) -> ([usize; GROUP], usize) {
    let starts = std::array::from_fn(|k| sym.col_range(j + k).start);
    (starts, sym.col_range(j).len() - GROUP)
}

/// [`accumulate`] compiled for AVX2 with FMA when the processor has them (runtime detection;
/// the `[f64; W]` row operations then use 256-bit registers). Same arithmetic, same order.
fn accumulate_best<const W: usize, const ABS: bool>(
    a: SparseColMatRef<'_, usize, f64>,
    group: &[bool],
    xt: &[[f64; W]],
    own: &mut [[f64; W]],
    far: &mut [[f64; W]],
    j0: usize,
    j1: usize,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma")]
        fn avx2<const W: usize, const ABS: bool>(
            a: SparseColMatRef<'_, usize, f64>,
            group: &[bool],
            xt: &[[f64; W]],
            own: &mut [[f64; W]],
            far: &mut [[f64; W]],
            j0: usize,
            j1: usize,
        ) {
            accumulate::<W, ABS>(a, group, xt, own, far, j0, j1)
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor supports AVX2 and FMA (checked at run time).
            return unsafe { avx2::<W, ABS>(a, group, xt, own, far, j0, j1) };
        }
    }
    accumulate::<W, ABS>(a, group, xt, own, far, j0, j1)
}

/// `y += (L + Lᵀ − diag) x` restricted to the stored columns `j0..j1`: rows `j0..j1` go to
/// `own` (indexed from `j0`), rows `≥ j1` to `far` (indexed from `j1`, length `n − j1`).
/// With `ABS` every entry of `L` is taken by its absolute value.
#[inline(always)]
fn accumulate<const W: usize, const ABS: bool>(
    a: SparseColMatRef<'_, usize, f64>,
    group: &[bool],
    xt: &[[f64; W]],
    own: &mut [[f64; W]],
    far: &mut [[f64; W]],
    j0: usize,
    j1: usize,
) {
    let sym = a.symbolic();
    let rows = sym.row_idx();
    let vals = a.val();
    let val = |p: usize| if ABS { vals[p].abs() } else { vals[p] };
    let mut j = j0;
    while j < j1 {
        if group[j] {
            let (starts, n_tail) = group_at(sym, j);
            let mut xg = [[0.0f64; W]; GROUP];
            xg.copy_from_slice(&xt[j..j + GROUP]);
            let mut yg = [[0.0f64; W]; GROUP];
            // diagonal block: entry (j + r, j + k), r ≥ k, at starts[k] + r − k
            for k in 0..GROUP {
                axpy(&mut yg[k], val(starts[k]), &xg[k]);
                for r in k + 1..GROUP {
                    let v = val(starts[k] + r - k);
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
                    let v = if ABS { tv[k][t].abs() } else { tv[k][t] };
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
        one_column::<W, ABS>(a, xt, own, far, j, j0, j1);
        j += 1;
    }
}

/// The part of [`accumulate`] of one stored column `j` (not in a node block).
#[inline(always)]
fn one_column<const W: usize, const ABS: bool>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[[f64; W]],
    own: &mut [[f64; W]],
    far: &mut [[f64; W]],
    j: usize,
    j0: usize,
    j1: usize,
) {
    let sym = a.symbolic();
    let rows = sym.row_idx();
    let vals = a.val();
    let xj = xt[j];
    let mut yj = [0.0f64; W];
    let range = sym.col_range(j);
    for (&i, &v) in rows[range.clone()].iter().zip(&vals[range]) {
        let v = if ABS { v.abs() } else { v };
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
}

/// The AVX-512F kernel, on `x` and `out` as they are (column-major): no row-major copies.
///
/// A node block `J` (6 columns) keeps its `y` rows as `W` registers of 6 lanes (one per
/// column of `x`, lanes over the node's DOFs) while its shared rows are taken 6 at a time when
/// they are a neighbouring node `I`'s 6 consecutive rows. That stored 6 × 6 block `B` is 6
/// contiguous runs of 6 values, its columns: `y_I += B x_J` is `6W` multiply–adds on them,
/// `y_J += Bᵀ x_I` another `6W` on its rows, which an in-register transpose (20 shuffles)
/// gives. Other rows, and columns not in a node block, take scalar loops.
///
/// On the 37k cabinet's `M` (6.1 M stored entries, 6 columns, one core) the row-major kernel
/// took 27 ms a product, 10 of them in the copies of `x` and `y` to and from rows of `W`
/// values and their zeroing, and its node-block loop was bound by its memory traffic
/// (values, the copies, the random rows of `x` and `y`).
mod wide {
    use faer::sparse::SparseColMatRef;

    /// Whether the processor has AVX-512F (run-time detection, cached by `std`).
    #[inline]
    pub(super) fn available() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx512f")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// A column-major block of rows `r0..r0 + rows` of `n × W` (column stride `ld`), as a raw
    /// pointer: the chunks of a parallel product write disjoint row ranges of the same output.
    #[derive(Clone, Copy)]
    pub(super) struct Cols {
        pub(super) ptr: *mut f64,
        pub(super) ld: usize,
        pub(super) r0: usize,
        pub(super) rows: usize,
    }
    // SAFETY: `Cols` is a view of rows no other chunk writes (the caller splits them)
    unsafe impl Send for Cols {}
    unsafe impl Sync for Cols {}

    /// `y += (L + Lᵀ − diag) x` over the stored columns `j0..j1`, for `x` (`n × W`,
    /// contiguous columns with stride `ldx`): rows `j0..j1` of `y` go to `own` (rows `j0..j1`
    /// of the output), rows `≥ j1` to `far` (rows `j1..n`).
    ///
    /// # Safety
    /// The processor has AVX-512F; `x` points to `n × W` values with column stride `ldx`;
    /// `own` and `far` are valid for writes of their rows and columns and are not written by
    /// anyone else meanwhile; `group` is the node blocks of `a`'s pattern. With `abs` every
    /// entry of `L` is taken by its absolute value.
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn accumulate<const W: usize>(
        a: SparseColMatRef<'_, usize, f64>,
        group: &[bool],
        x: *const f64,
        ldx: usize,
        own: Cols,
        far: Cols,
        j0: usize,
        j1: usize,
        abs: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as the caller's
        unsafe {
            if abs {
                x86::accumulate::<W, true>(a, group, x, ldx, own, far, j0, j1)
            } else {
                x86::accumulate::<W, false>(a, group, x, ldx, own, far, j0, j1)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (a, group, x, ldx, own, far, j0, j1, abs);
            unreachable!("AVX-512F kernel off x86-64")
        }
    }

    #[cfg(target_arch = "x86_64")]
    mod x86 {
        use super::super::{GROUP, group_at};
        use super::{Cols, SparseColMatRef};
        use std::arch::x86_64::{
            __m512d, _mm512_abs_pd, _mm512_add_pd, _mm512_fmadd_pd, _mm512_mask_storeu_pd,
            _mm512_maskz_loadu_pd, _mm512_set1_pd, _mm512_setzero_pd, _mm512_shuffle_f64x2,
            _mm512_unpackhi_pd, _mm512_unpacklo_pd,
        };

        /// The lanes of a node's 6 DOFs.
        const SIX: u8 = 0b0011_1111;

        /// The pointer to row `i` of column `c` of the output, in `own` or `far`.
        #[inline(always)]
        unsafe fn row_ptr(own: Cols, far: Cols, i: usize, c: usize) -> *mut f64 {
            let v = if i < own.r0 + own.rows { own } else { far };
            debug_assert!(i >= v.r0 && i < v.r0 + v.rows);
            // SAFETY: i is a row of that block (the caller's ranges)
            unsafe { v.ptr.add(c * v.ld + (i - v.r0)) }
        }

        /// Rows of the 6 × 6 block whose columns are `b` (lanes 6 and 7 zero): `out[r][k] =
        /// b[k][r]`, the usual 8 × 8 transpose by unpacks and 128-bit lane shuffles with the
        /// last two rows zero.
        #[inline]
        #[target_feature(enable = "avx512f")]
        fn transpose6(b: &[__m512d; GROUP]) -> [__m512d; GROUP] {
            let z = _mm512_setzero_pd();
            let t0 = _mm512_unpacklo_pd(b[0], b[1]);
            let t1 = _mm512_unpackhi_pd(b[0], b[1]);
            let t2 = _mm512_unpacklo_pd(b[2], b[3]);
            let t3 = _mm512_unpackhi_pd(b[2], b[3]);
            let t4 = _mm512_unpacklo_pd(b[4], b[5]);
            let t5 = _mm512_unpackhi_pd(b[4], b[5]);
            let u0 = _mm512_shuffle_f64x2::<0x88>(t0, t2);
            let u1 = _mm512_shuffle_f64x2::<0x88>(t1, t3);
            let u2 = _mm512_shuffle_f64x2::<0xdd>(t0, t2);
            let u3 = _mm512_shuffle_f64x2::<0xdd>(t1, t3);
            let u4 = _mm512_shuffle_f64x2::<0x88>(t4, z);
            let u5 = _mm512_shuffle_f64x2::<0x88>(t5, z);
            let u6 = _mm512_shuffle_f64x2::<0xdd>(t4, z);
            let u7 = _mm512_shuffle_f64x2::<0xdd>(t5, z);
            [
                _mm512_shuffle_f64x2::<0x88>(u0, u4),
                _mm512_shuffle_f64x2::<0x88>(u1, u5),
                _mm512_shuffle_f64x2::<0x88>(u2, u6),
                _mm512_shuffle_f64x2::<0x88>(u3, u7),
                _mm512_shuffle_f64x2::<0xdd>(u0, u4),
                _mm512_shuffle_f64x2::<0xdd>(u1, u5),
            ]
        }

        /// See [`super::accumulate`].
        #[target_feature(enable = "avx512f")]
        #[allow(clippy::too_many_arguments)]
        pub(super) unsafe fn accumulate<const W: usize, const ABS: bool>(
            a: SparseColMatRef<'_, usize, f64>,
            group: &[bool],
            x: *const f64,
            ldx: usize,
            own: Cols,
            far: Cols,
            j0: usize,
            j1: usize,
        ) {
            let sym = a.symbolic();
            let rows = sym.row_idx();
            let vals = a.val();
            let cp = sym.col_ptr();
            // SAFETY (the whole loop): x is n × W with stride ldx, every row index is < n,
            // the value runs lie in their columns' ranges, and row_ptr stays in own/far
            unsafe {
                let xv = |i: usize, c: usize| *x.add(c * ldx + i);
                let mut j = j0;
                while j < j1 {
                    if !group[j] {
                        // one stored column: y_i += a_ij x_j, y_j += a_ij x_i
                        let mut yj = [0.0f64; W];
                        for p in sym.col_range(j) {
                            let (i, v) = (rows[p], if ABS { vals[p].abs() } else { vals[p] });
                            if i > j {
                                for (c, y) in yj.iter_mut().enumerate() {
                                    *y += v * xv(i, c);
                                    *row_ptr(own, far, i, c) += v * xv(j, c);
                                }
                            } else if i == j {
                                for (c, y) in yj.iter_mut().enumerate() {
                                    *y += v * xv(j, c);
                                }
                            }
                        }
                        for (c, y) in yj.iter().enumerate() {
                            *row_ptr(own, far, j, c) += *y;
                        }
                        j += 1;
                        continue;
                    }
                    let (starts, n_tail) = group_at(sym, j);
                    // the next node block's runs of values and rows, fetched ahead (each
                    // run is a few cache lines that the hardware prefetcher does not
                    // learn before it ends)
                    if j + 2 * GROUP < cp.len() {
                        let (p0, p1) = (cp[j + GROUP], cp[j + 2 * GROUP]);
                        let mut q = p0;
                        while q < p1 {
                            prefetch(vals.as_ptr().add(q));
                            q += 8;
                        }
                        let mut q = p0;
                        while q < cp[j + GROUP + 1] {
                            prefetch(rows.as_ptr().add(q).cast());
                            q += 8;
                        }
                    }
                    // x_J's values, broadcast from here: xj[k][c] = x[j + k, c]
                    let mut xj = [[0.0f64; W]; GROUP];
                    for (k, r) in xj.iter_mut().enumerate() {
                        for (c, v) in r.iter_mut().enumerate() {
                            *v = xv(j + k, c);
                        }
                    }
                    // y_J, lanes over the node's DOFs, one register a column of x
                    let mut yj = [_mm512_setzero_pd(); W];
                    // diagonal block: D[k][m] with entry (j + r, j + k), r ≥ k, at
                    // starts[k] + r − k
                    let mut d = [[0.0f64; 8]; GROUP];
                    for k in 0..GROUP {
                        for r in k..GROUP {
                            let v = vals[starts[k] + r - k];
                            let v = if ABS { v.abs() } else { v };
                            d[k][r] = v;
                            d[r][k] = v;
                        }
                    }
                    for (m, dm) in d.iter().enumerate() {
                        let col = _mm512_maskz_loadu_pd(SIX, dm.as_ptr());
                        for (c, y) in yj.iter_mut().enumerate() {
                            *y = _mm512_fmadd_pd(col, _mm512_set1_pd(xj[m][c]), *y);
                        }
                    }
                    let base = starts[0] + GROUP;
                    let tail_rows = &rows[base..base + n_tail];
                    let vp: [*const f64; GROUP] =
                        std::array::from_fn(|k| vals.as_ptr().add(starts[k] + GROUP - k));
                    let mut t = 0;
                    while t < n_tail {
                        let i = tail_rows[t];
                        // rows are sorted and distinct: 6 consecutive ones when the 6th is
                        // i + 5; all of them in `own` or all in `far`
                        let run = t + GROUP <= n_tail
                            && tail_rows[t + GROUP - 1] == i + GROUP - 1
                            && (i + GROUP <= j1 || i >= j1);
                        if run {
                            let b: [__m512d; GROUP] = std::array::from_fn(|k| {
                                let bk = _mm512_maskz_loadu_pd(SIX, vp[k].add(t));
                                if ABS { _mm512_abs_pd(bk) } else { bk }
                            });
                            // y_I += B x_J
                            #[allow(clippy::needless_range_loop)] // c indexes xj's rows and y
                            for c in 0..W {
                                let mut acc = _mm512_setzero_pd();
                                for (k, bk) in b.iter().enumerate() {
                                    acc = _mm512_fmadd_pd(*bk, _mm512_set1_pd(xj[k][c]), acc);
                                }
                                let yp = row_ptr(own, far, i, c);
                                let cur = _mm512_maskz_loadu_pd(SIX, yp);
                                _mm512_mask_storeu_pd(yp, SIX, _mm512_add_pd(cur, acc));
                            }
                            // y_J += Bᵀ x_I
                            let br = transpose6(&b);
                            for (c, y) in yj.iter_mut().enumerate() {
                                for (r, row) in br.iter().enumerate() {
                                    *y = _mm512_fmadd_pd(*row, _mm512_set1_pd(xv(i + r, c)), *y);
                                }
                            }
                            t += GROUP;
                        } else {
                            let bi: [f64; GROUP] = std::array::from_fn(|k| {
                                let v = *vp[k].add(t);
                                if ABS { v.abs() } else { v }
                            });
                            let mut brow = [0.0f64; 8];
                            brow[..GROUP].copy_from_slice(&bi);
                            let row = _mm512_maskz_loadu_pd(SIX, brow.as_ptr());
                            for (c, y) in yj.iter_mut().enumerate() {
                                let mut acc = 0.0;
                                for (k, v) in bi.iter().enumerate() {
                                    acc += v * xj[k][c];
                                }
                                *row_ptr(own, far, i, c) += acc;
                                *y = _mm512_fmadd_pd(row, _mm512_set1_pd(xv(i, c)), *y);
                            }
                            t += 1;
                        }
                    }
                    for (c, y) in yj.iter().enumerate() {
                        let yp = row_ptr(own, far, j, c);
                        let cur = _mm512_maskz_loadu_pd(SIX, yp);
                        _mm512_mask_storeu_pd(yp, SIX, _mm512_add_pd(cur, *y));
                    }
                    j += GROUP;
                }
            }
        }

        #[inline(always)]
        unsafe fn prefetch(p: *const f64) {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            // SAFETY: a prefetch does not fault
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.cast()) }
        }
    }
}

#[cfg(test)]
mod tests {
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Mat, Par};

    use super::SymLower;

    /// A lower triangle on `nodes` nodes of 6 DOFs, node `i` coupled to `i + 1` and `i + 3`
    /// by full 6 × 6 blocks (node blocks for the kernels), plus one lone column coupled to
    /// a few DOFs; entries of both signs.
    fn lower(nodes: usize) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let n = 6 * nodes + 1;
        for a in 0..nodes {
            for b in [a, a + 1, a + 3] {
                if b >= nodes {
                    continue;
                }
                for ca in 0..6 {
                    for rb in 0..6 {
                        let (r, c) = (6 * b + rb, 6 * a + ca);
                        if r >= c {
                            t.push(Triplet::new(r, c, next()));
                        }
                    }
                }
            }
        }
        for r in [0, 7, 6 * nodes] {
            t.push(Triplet::new(6 * nodes, r.min(6 * nodes), next()));
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn abs_product_equals_the_product_with_absolute_values() {
        // large enough for the parallel chunks at 4 or more columns (PAR_WORK_THRESHOLD)
        let a = lower(3000);
        assert!(a.compute_nnz() * 4 >= super::PAR_WORK_THRESHOLD);
        let n = a.nrows();
        let abs = SparseColMat::new(
            a.symbolic().to_owned().unwrap(),
            a.val().iter().map(|v| v.abs()).collect(),
        );
        let op = SymLower::new(a.symbolic());
        let op_abs = SymLower::new(abs.symbolic());
        for (w, by_rows) in [1, 3, 6, 7, 8, 11]
            .into_iter()
            .flat_map(|w| [(w, false), (w, true)])
        {
            // x by columns (the AVX-512F kernel, where the processor has it) or as the
            // transpose of a row-major array (the portable kernel)
            let f = |i: usize, j: usize| ((i * 7 + j * 3) % 11) as f64 - 5.0;
            let xt = Mat::<f64>::from_fn(w, n, |j, i| f(i, j));
            let xc = Mat::<f64>::from_fn(n, w, f);
            let x = if by_rows { xt.transpose() } else { xc.as_ref() };
            assert_eq!(x.row_stride() == 1, !by_rows);
            for par in [Par::Seq, Par::rayon(2)] {
                let mut got = Mat::<f64>::zeros(n, w);
                op.matmat_abs(a.as_ref(), x.as_ref(), got.as_mut(), par);
                let mut want = Mat::<f64>::zeros(n, w);
                op_abs.matmat(abs.as_ref(), x.as_ref(), want.as_mut(), par);
                let err = (&got - &want).norm_max() / want.norm_max();
                assert!(err < 1e-14, "w {w}: relative error {err}");
                // and it is not the plain product
                let mut plain = Mat::<f64>::zeros(n, w);
                op.matmat(a.as_ref(), x.as_ref(), plain.as_mut(), par);
                assert!((&plain - &want).norm_max() > 1e-3 * want.norm_max());
            }
        }
    }
}
