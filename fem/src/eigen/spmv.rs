//! Symmetric sparse matrix–vector and matrix–block products over lower-triangle storage.
//!
//! A symmetric matrix `A` is stored as its lower triangle `L` (row ≥ col) in compressed sparse
//! column form. The product is `A x = L x + Lᵀ x − diag(A) x`: every stored entry `a_ij` with
//! `i > j` contributes `a_ij x_j` to `y_i` and `a_ij x_i` to `y_j`; a diagonal entry contributes
//! once. One pass over the stored entries serves all columns of a block.

use faer::reborrow::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Minimum number of stored entries times block width before the product is split across threads.
const PAR_WORK_THRESHOLD: usize = 200_000;

/// `out = A · x` for the symmetric `A` whose lower triangle is `a_lower` (entries above the
/// diagonal are ignored).
///
/// `x` is `n × b` (any `b`, one pass over the matrix), `out` is `n × b` and is overwritten.
/// With `Par::Rayon(t)` and enough work, the stored columns are split into `t` contiguous
/// chunks, each accumulating into its own buffer, then summed.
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
    // Row-major copy of x: the b values of one row are contiguous, so one stored entry
    // updates a short contiguous run.
    let mut xt = vec![0.0f64; n * b];
    for c in 0..b {
        let col = x.col(c);
        for i in 0..n {
            xt[i * b + c] = col[i];
        }
    }
    let nnz = a_lower.compute_nnz();
    let threads = match par {
        Par::Seq => 1,
        Par::Rayon(t) => t.get(),
    };
    let yt = if threads > 1 && nnz * b >= PAR_WORK_THRESHOLD {
        let chunks = split_by_nnz(a_lower, threads);
        let parts: Vec<Vec<f64>> = chunks
            .par_iter()
            .map(|&(j0, j1)| {
                let mut y = vec![0.0f64; n * b];
                accumulate(a_lower, &xt, &mut y, b, j0, j1);
                y
            })
            .collect();
        let mut it = parts.into_iter();
        let mut y = it.next().unwrap_or_else(|| vec![0.0; n * b]);
        for p in it {
            y.par_iter_mut()
                .zip(p.par_iter())
                .for_each(|(a, b)| *a += *b);
        }
        y
    } else {
        let mut y = vec![0.0f64; n * b];
        accumulate(a_lower, &xt, &mut y, b, 0, n);
        y
    };
    for c in 0..b {
        let mut col = out.rb_mut().col_mut(c);
        for i in 0..n {
            col[i] = yt[i * b + c];
        }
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

/// y += (L + Lᵀ − diag) x restricted to stored columns `j0..j1`, row-major blocks of width `b`.
fn accumulate(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[f64],
    y: &mut [f64],
    b: usize,
    j0: usize,
    j1: usize,
) {
    let sym = a.symbolic();
    let rows = sym.row_idx();
    let vals = a.val();
    let mut yj = vec![0.0f64; b];
    for j in j0..j1 {
        let xj = &xt[j * b..(j + 1) * b];
        yj.iter_mut().for_each(|v| *v = 0.0);
        for p in sym.col_range(j) {
            let i = rows[p];
            let v = vals[p];
            if i == j {
                for c in 0..b {
                    yj[c] += v * xj[c];
                }
            } else if i > j {
                let xi = &xt[i * b..(i + 1) * b];
                let yi = &mut y[i * b..(i + 1) * b];
                for c in 0..b {
                    yi[c] += v * xj[c];
                    yj[c] += v * xi[c];
                }
            }
        }
        let yjj = &mut y[j * b..(j + 1) * b];
        for c in 0..b {
            yjj[c] += yj[c];
        }
    }
}
