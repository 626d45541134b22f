//! Products of tall, skinny dense matrices (`n × p` with `n ≫ p`) over row chunks in parallel.
//!
//! The Lanczos basis `V`, `W = MV` has `n` ≈ 10⁵–10⁶ rows and tens of columns; its products
//! `Wᵀx` (a reduction over rows) and `x − V c`, `V Y` (independent rows) are memory-bound
//! passes over the basis. faer's own parallel `matmul` synchronises its threads inside each
//! product, which on a 2-core machine costs more than it saves (see the performance notes in
//! `lanczos.rs`); here the rows are cut into fixed chunks of [`ROWS`] and the chunks are run by
//! `rayon::join`, each chunk a sequential faer product. Products with a narrow right-hand
//! block (up to 16 columns: `Wᵀx` and `x − Vc` of a Lanczos block) use the panel kernels of
//! the supernodal solves instead ([`super::trisolve`]), which read each basis element once for
//! two columns and do not pack the basis (37k cabinet, 60 basis columns, 6-column block:
//! 18–21 → 12–13 ms per projection in isolation). Column norms are plain sums of squares on
//! eight lanes ([`norm2`]): faer's overflow-safe `norm_l2` cost 13 ms per block of six
//! 222k-row columns, which took the Lanczos orthogonalisation from 1.01–1.16 s to 0.64–0.77 s.
//!
//! **Deterministic**: the chunks depend only on `n` (not on the number of threads) and the
//! partial sums of `Wᵀx` are added in a fixed tree order, so the results are bit-for-bit the
//! same on any machine and thread count.

use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// Rows per chunk: big enough that a chunk's product outweighs a task's overhead (≈ µs),
/// small enough that a 2-core machine gets balanced work for `n` ≳ 30 000.
pub(crate) const ROWS: usize = 16_384;

/// Splits `n` rows into two parts at a multiple of [`ROWS`] (the larger part first).
fn split(n: usize) -> usize {
    n.div_ceil(ROWS).div_ceil(2) * ROWS
}

/// `aᵀ b` (`p × q`) for tall `a` (`n × p`) and `b` (`n × q`).
///
/// With up to [`KERNEL_MAX_COLS`] columns in `b` and contiguous columns the sums run through
/// the panel kernels (as in [`project`]).
pub(crate) fn at_b(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    debug_assert_eq!(a.nrows(), b.nrows());
    let (p, q) = (a.ncols(), b.ncols());
    if q <= KERNEL_MAX_COLS
        && p > 0
        && let (Some(ac), Some(bc)) = (columns(a), columns(b))
    {
        let d = at_b_cols(&ac, &bc, 0, a.nrows());
        return Mat::<f64>::from_fn(p, q, |i, j| d[i * q + j]);
    }
    at_b_faer(a, b)
}

/// [`at_b`] through faer's `matmul` over row chunks in parallel.
fn at_b_faer(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    if n <= ROWS {
        let mut c = Mat::<f64>::zeros(a.ncols(), b.ncols());
        faer::linalg::matmul::matmul(c.as_mut(), Accum::Replace, a.transpose(), b, 1.0, Par::Seq);
        return c;
    }
    let mid = split(n);
    let (mut top, bottom) = rayon::join(
        || at_b_faer(a.subrows(0, mid), b.subrows(0, mid)),
        || at_b_faer(a.subrows(mid, n - mid), b.subrows(mid, n - mid)),
    );
    top += &bottom;
    top
}

/// `x += alpha · a c` for tall `x` (`n × q`), `a` (`n × p`) and small `c` (`p × q`).
pub(crate) fn add_a_c(mut x: MatMut<'_, f64>, a: MatRef<'_, f64>, c: MatRef<'_, f64>, alpha: f64) {
    debug_assert_eq!(x.nrows(), a.nrows());
    let n = x.nrows();
    if n <= ROWS {
        faer::linalg::matmul::matmul(x.rb_mut(), Accum::Add, a, c, alpha, Par::Seq);
        return;
    }
    let mid = split(n);
    let (xt, xb) = x.split_at_row_mut(mid);
    rayon::join(
        || add_a_c(xt, a.subrows(0, mid), c, alpha),
        || add_a_c(xb, a.subrows(mid, n - mid), c, alpha),
    );
}

/// `a c` (`n × q`) for tall `a` (`n × p`) and small `c` (`p × q`).
pub(crate) fn a_c(a: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Mat<f64> {
    let mut x = Mat::<f64>::zeros(a.nrows(), c.ncols());
    add_a_c(x.as_mut(), a, c, 1.0);
    x
}

/// `x ← x r` in place for tall `x` (`n × q`) and upper-triangular `r` (`q × q`; entries below
/// the diagonal are not read), without a temporary of `x`'s size: column `c` of `x r` depends
/// only on columns `d ≤ c` of `x`, so the columns are overwritten from the last to the first,
/// over row chunks of [`ROWS`] in parallel.
pub(crate) fn mul_upper_in_place(mut x: MatMut<'_, f64>, r: MatRef<'_, f64>) {
    debug_assert_eq!(x.ncols(), r.nrows());
    debug_assert_eq!(r.nrows(), r.ncols());
    let n = x.nrows();
    if n <= ROWS {
        let q = x.ncols();
        for c in (0..q).rev() {
            let (left, mut right) = x.rb_mut().split_at_col_mut(c);
            let mut xc = right.rb_mut().col_mut(0);
            xc *= faer::Scale(r[(c, c)]);
            for d in 0..c {
                let coef = r[(d, c)];
                if coef != 0.0 {
                    xc += faer::Scale(coef) * left.rb().col(d);
                }
            }
        }
        return;
    }
    let mid = split(n);
    let (xt, xb) = x.split_at_row_mut(mid);
    rayon::join(|| mul_upper_in_place(xt, r), || mul_upper_in_place(xb, r));
}

/// `x[:, ..q] ← x[:, ..p] y` in place for tall `x` (`n × ≥p`) and small `y` (`p × q`, `q ≤ p`):
/// the thick restart's rotation of the basis onto the kept Ritz vectors, without an `n × q`
/// temporary (each row chunk of [`ROWS`] goes through its own small one), chunks in parallel.
pub(crate) fn rotate_prefix_in_place(x: MatMut<'_, f64>, y: MatRef<'_, f64>) {
    let (p, q) = (y.nrows(), y.ncols());
    debug_assert!(q <= p && p <= x.ncols());
    let n = x.nrows();
    if n <= ROWS {
        let mut t = Mat::<f64>::zeros(n, q);
        faer::linalg::matmul::matmul(
            t.as_mut(),
            Accum::Replace,
            x.rb().subcols(0, p),
            y,
            1.0,
            Par::Seq,
        );
        x.subcols_mut(0, q).copy_from(&t);
        return;
    }
    let mid = split(n);
    let (xt, xb) = x.split_at_row_mut(mid);
    rayon::join(
        || rotate_prefix_in_place(xt, y),
        || rotate_prefix_in_place(xb, y),
    );
}

/// `x −= V (Wᵀ x)` for tall `v`, `w` (`n × p`) and `x` (`n × q`); returns `Wᵀ x` (`p × q`).
///
/// With up to [`KERNEL_MAX_COLS`] columns in `x` (a Lanczos block) and contiguous columns,
/// both products go through the panel kernels of the triangular solves
/// ([`super::trisolve`]): each basis element is loaded once for two columns of `x`, over row
/// blocks whose part of `x` stays in cache; faer's `matmul` packs the basis first (a second
/// pass over it). Otherwise faer's products over row chunks ([`at_b`], [`add_a_c`]).
pub(crate) fn project(v: MatRef<'_, f64>, w: MatRef<'_, f64>, mut x: MatMut<'_, f64>) -> Mat<f64> {
    let q = x.ncols();
    if q <= KERNEL_MAX_COLS
        && v.ncols() > 0
        && let (Some(vc), Some(wc)) = (columns(v), columns(w))
        && let Some(xc) = columns(x.rb())
    {
        let p = v.ncols();
        let d = at_b_cols(&wc, &xc, 0, x.nrows());
        drop(xc);
        let c = Mat::<f64>::from_fn(p, q, |a, j| d[a * q + j]);
        let mut xm = columns_mut(x.rb_mut()).expect("contiguous columns");
        sub_a_c_cols(&vc, &d, q, &mut xm, 0);
        return c;
    }
    let c = at_b(w, x.rb());
    add_a_c(x.rb_mut(), v, c.as_ref(), -1.0);
    c
}

/// Euclidean norm of a contiguous vector: `√Σx²` on eight independent lanes (vectorised;
/// faer's `norm_l2`, which scales against overflow, took 2 ms per 222k-row column on this
/// host: 13 ms of every Lanczos step went into the six reference norms of a block). Falls
/// back to the scaled norm when the plain sum of squares overflows or nears underflow.
pub(crate) fn norm2(x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (chunks, rest) = x.as_chunks::<8>();
    for c in chunks {
        for e in 0..8 {
            acc[e] += c[e] * c[e];
        }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for v in rest {
        s += v * v;
    }
    if s.is_finite() && s > 1e-280 || s == 0.0 && x.iter().all(|&v| v == 0.0) {
        s.sqrt()
    } else {
        faer::ColRef::from_slice(x).norm_l2()
    }
}

/// Norm of a column ([`norm2`] when it is contiguous, faer's scaled norm otherwise).
pub(crate) fn col_norm(c: faer::ColRef<'_, f64>) -> f64 {
    match c.try_as_col_major() {
        Some(col) => norm2(col.as_slice()),
        None => c.norm_l2(),
    }
}

/// Norms of the columns of `a` ([`norm2`]; faer's scaled norm for a non-contiguous column).
pub(crate) fn col_norms(a: MatRef<'_, f64>) -> Vec<f64> {
    (0..a.ncols()).map(|c| col_norm(a.col(c))).collect()
}

/// Widest `x` handled by the kernel path of [`project`].
const KERNEL_MAX_COLS: usize = 16;

/// Rows per sub-block of the kernel products: 2048 rows of a 6-column `x` (98 KB) stay in the
/// second-level cache while the basis columns stream past.
const SUB_ROWS: usize = 2048;

/// The columns of `a` as slices, if each is contiguous.
fn columns<'a>(a: MatRef<'a, f64>) -> Option<Vec<&'a [f64]>> {
    (0..a.ncols())
        .map(|c| a.col(c).try_as_col_major().map(|c| c.as_slice()))
        .collect()
}

/// The columns of `a` as mutable slices, if each is contiguous.
fn columns_mut<'a>(a: MatMut<'a, f64>) -> Option<Vec<&'a mut [f64]>> {
    let mut out = Vec::with_capacity(a.ncols());
    let mut rest = a;
    while rest.ncols() > 0 {
        let (first, tail) = rest.split_at_col_mut(1);
        out.push(first.col_mut(0).try_as_col_major_mut()?.as_slice_mut());
        rest = tail;
    }
    Some(out)
}

/// `d[a·q + j] = Σ_{r0 ≤ r < r1} w_a[r] x_j[r]` (`q = x.len()`), over row chunks of [`ROWS`]
/// in parallel, partial sums added in a fixed tree order (as [`at_b`]).
fn at_b_cols(w: &[&[f64]], x: &[&[f64]], r0: usize, r1: usize) -> Vec<f64> {
    let (p, q) = (w.len(), x.len());
    if r1 - r0 <= ROWS {
        let mut d = vec![0.0; p * q];
        for s0 in (r0..r1).step_by(SUB_ROWS) {
            let s1 = (s0 + SUB_ROWS).min(r1);
            let t: Vec<&[f64]> = x.iter().map(|c| &c[s0..s1]).collect();
            for g in (0..p).step_by(4) {
                let l: Vec<&[f64]> = w[g..(g + 4).min(p)].iter().map(|c| &c[s0..s1]).collect();
                super::trisolve::kernel::dots_cols(&l, &t, &mut d[g * q..]);
            }
        }
        return d;
    }
    let mid = r0 + split(r1 - r0);
    let (mut top, bottom) = rayon::join(|| at_b_cols(w, x, r0, mid), || at_b_cols(w, x, mid, r1));
    for (t, b) in top.iter_mut().zip(&bottom) {
        *t += b;
    }
    top
}

/// `x_j −= Σ_a v_a d[a·q + j]` on the rows of the slices `x` (which start at row `r0` of
/// `v`), over row chunks of [`ROWS`] in parallel.
fn sub_a_c_cols(v: &[&[f64]], d: &[f64], q: usize, x: &mut [&mut [f64]], r0: usize) {
    let n = x.first().map_or(0, |c| c.len());
    let p = v.len();
    if n <= ROWS {
        let mut coef = Vec::with_capacity(4 * q);
        for s0 in (0..n).step_by(SUB_ROWS) {
            let s1 = (s0 + SUB_ROWS).min(n);
            let mut t: Vec<&mut [f64]> = x.iter_mut().map(|c| &mut c[s0..s1]).collect();
            for g in (0..p).step_by(4) {
                let gw = (g + 4).min(p) - g;
                let l: Vec<&[f64]> = v[g..g + gw].iter().map(|c| &c[r0 + s0..r0 + s1]).collect();
                coef.clear();
                coef.extend_from_slice(&d[g * q..(g + gw) * q]);
                super::trisolve::kernel::update_cols(&l, &coef, &mut t);
            }
        }
        return;
    }
    let mid = split(n);
    let (mut top, mut bottom): (Vec<&mut [f64]>, Vec<&mut [f64]>) =
        x.iter_mut().map(|c| c.split_at_mut(mid)).unzip();
    rayon::join(
        || sub_a_c_cols(v, d, q, &mut top, r0),
        || sub_a_c_cols(v, d, q, &mut bottom, r0 + mid),
    );
}

/// Reorders the columns of `a` in place so that new column `c` is old column `idx[c]`
/// (`idx` a permutation of `0..a.ncols()`), following the permutation's cycles with one column
/// of scratch.
pub(crate) fn permute_cols_in_place(mut a: MatMut<'_, f64>, idx: &[usize]) {
    let p = a.ncols();
    debug_assert_eq!(idx.len(), p);
    let mut done = vec![false; p];
    let mut tmp = vec![0.0f64; a.nrows()];
    for start in 0..p {
        if done[start] || idx[start] == start {
            done[start] = true;
            continue;
        }
        // cycle start ← idx[start] ← idx[idx[start]] ← … ← start
        for (t, v) in tmp.iter_mut().zip(a.rb().col(start).iter()) {
            *t = *v;
        }
        let mut c = start;
        loop {
            done[c] = true;
            let from = idx[c];
            if from == start {
                for (d, t) in a.rb_mut().col_mut(c).iter_mut().zip(&tmp) {
                    *d = *t;
                }
                break;
            }
            if from > c {
                let (l, r) = a.rb_mut().split_at_col_mut(from);
                l.col_mut(c).copy_from(r.rb().col(0));
            } else {
                let (l, r) = a.rb_mut().split_at_col_mut(c);
                r.col_mut(0).copy_from(l.rb().col(from));
            }
            c = from;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(n: usize, p: usize, seed: u64) -> Mat<f64> {
        let mut s = seed;
        Mat::from_fn(n, p, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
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

    #[test]
    fn fast_norms_agree_with_faer_and_survive_extreme_scales() {
        let a = filled(1003, 3, 4);
        for (c, nrm) in col_norms(a.as_ref()).iter().enumerate() {
            let e = a.col(c).norm_l2();
            assert!((nrm - e).abs() <= 1e-14 * e, "{nrm} vs {e}");
        }
        for scale in [1e-200, 1e200, 0.0] {
            let x: Vec<f64> = (0..37).map(|i| scale * (i as f64 - 18.0)).collect();
            let e = faer::ColRef::from_slice(&x).norm_l2();
            let got = norm2(&x);
            assert!(
                got.is_finite() && (got - e).abs() <= 1e-14 * e,
                "{scale}: {got} vs {e}"
            );
        }
    }

    #[test]
    fn kernel_projection_matches_faer_products() {
        // n beyond one row chunk (the parallel split) and not a multiple of the kernels'
        // blocks; p not a multiple of 4; q odd and even
        for (n, p, q) in [(40_003, 13, 6), (40_003, 5, 1), (1_000, 4, 7), (17, 2, 3)] {
            let v = filled(n, p, 1);
            let w = filled(n, p, 2);
            let x0 = filled(n, q, 3);
            let mut x_ref = x0.clone();
            let c_ref = at_b_faer(w.as_ref(), x_ref.as_ref());
            add_a_c(x_ref.as_mut(), v.as_ref(), c_ref.as_ref(), -1.0);
            let mut x = x0.clone();
            let c = project(v.as_ref(), w.as_ref(), x.as_mut());
            let scale = max_abs(c_ref.as_ref());
            assert!(
                max_abs((&c - &c_ref).as_ref()) <= 1e-12 * scale,
                "Wᵀx, n {n} p {p} q {q}"
            );
            let xs = max_abs(x_ref.as_ref());
            assert!(
                max_abs((&x - &x_ref).as_ref()) <= 1e-12 * xs,
                "x − Vc, n {n} p {p} q {q}"
            );
            assert!(
                max_abs((&x - &x0).as_ref()) > 1e-3,
                "the projection changed x"
            );
        }
    }

    #[test]
    fn columns_are_permuted_in_place() {
        let a = filled(37, 7, 9);
        for idx in [
            vec![0, 1, 2, 3, 4, 5, 6],
            vec![6, 5, 4, 3, 2, 1, 0],
            vec![1, 2, 0, 4, 3, 6, 5],
            vec![3, 0, 6, 1, 5, 2, 4],
        ] {
            let mut b = a.clone();
            permute_cols_in_place(b.as_mut(), &idx);
            for (c, &f) in idx.iter().enumerate() {
                assert!(b.col(c) == a.col(f), "column {c} should be old column {f}");
            }
        }
    }

    #[test]
    fn chunked_products_equal_plain_ones() {
        // n spans several chunks and does not divide by ROWS
        let n = 3 * ROWS + 1234;
        let (a, b, c) = (filled(n, 7, 1), filled(n, 5, 2), filled(7, 5, 3));
        let plain = a.transpose() * &b;
        let d = &at_b(a.as_ref(), b.as_ref()) - &plain;
        assert!(max_abs(d.as_ref()) <= 1e-12 * max_abs(plain.as_ref()));
        let plain = &a * &c;
        let d = &a_c(a.as_ref(), c.as_ref()) - &plain;
        assert!(max_abs(d.as_ref()) <= 1e-14 * max_abs(plain.as_ref()));
        let mut x = b.clone();
        let h = project(a.as_ref(), a.as_ref(), x.as_mut());
        let want = &b - &a * (a.transpose() * &b);
        assert!(max_abs((&x - &want).as_ref()) <= 1e-11 * max_abs(want.as_ref()));
        assert!(max_abs((&h - a.transpose() * &b).as_ref()) <= 1e-11);
    }

    #[test]
    fn upper_triangular_product_in_place_equals_the_plain_one() {
        let n = 2 * ROWS + 77;
        let x = filled(n, 6, 6);
        // upper triangle of a filled matrix; the lower part must be ignored
        let full = filled(6, 6, 7);
        let upper = Mat::from_fn(6, 6, |i, j| if i <= j { full[(i, j)] } else { 0.0 });
        let want = &x * &upper;
        let mut got = x.clone();
        mul_upper_in_place(got.as_mut(), full.as_ref());
        assert!(max_abs((&got - &want).as_ref()) <= 1e-14 * max_abs(want.as_ref()));
    }

    #[test]
    fn prefix_rotation_in_place_equals_the_plain_product() {
        let n = 2 * ROWS + 501;
        let x = filled(n, 9, 8);
        let y = filled(7, 4, 9);
        let want = x.as_ref().subcols(0, 7) * &y;
        let mut got = x.clone();
        rotate_prefix_in_place(got.as_mut(), y.as_ref());
        assert!(
            max_abs((got.as_ref().subcols(0, 4) - &want).as_ref())
                <= 1e-14 * max_abs(want.as_ref())
        );
        // the columns past q are untouched
        assert_eq!(got.as_ref().subcols(4, 5), x.as_ref().subcols(4, 5));
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let n = 5 * ROWS + 17;
        let (a, b) = (filled(n, 9, 4), filled(n, 6, 5));
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let r1 = one.install(|| at_b(a.as_ref(), b.as_ref()));
        let r3 = three.install(|| at_b(a.as_ref(), b.as_ref()));
        assert_eq!(r1, r3);
    }
}
