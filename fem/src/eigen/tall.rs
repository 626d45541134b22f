//! Products of tall, skinny dense matrices (`n × p` with `n ≫ p`) over row chunks in parallel.
//!
//! The Lanczos basis `V`, `W = MV` has `n` ≈ 10⁵–10⁶ rows and tens of columns; its products
//! `Wᵀx` (a reduction over rows) and `x − V c`, `V Y` (independent rows) are memory-bound
//! passes over the basis. faer's own parallel `matmul` synchronises its threads inside each
//! product, which on a 2-core machine costs more than it saves (see the performance notes in
//! `lanczos.rs`); here the rows are cut into fixed chunks of [`ROWS`] and the chunks are run by
//! `rayon::join`, each chunk a sequential faer product.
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
pub(crate) fn at_b(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    debug_assert_eq!(a.nrows(), b.nrows());
    let n = a.nrows();
    if n <= ROWS {
        let mut c = Mat::<f64>::zeros(a.ncols(), b.ncols());
        faer::linalg::matmul::matmul(c.as_mut(), Accum::Replace, a.transpose(), b, 1.0, Par::Seq);
        return c;
    }
    let mid = split(n);
    let (mut top, bottom) = rayon::join(
        || at_b(a.subrows(0, mid), b.subrows(0, mid)),
        || at_b(a.subrows(mid, n - mid), b.subrows(mid, n - mid)),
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
pub(crate) fn project(v: MatRef<'_, f64>, w: MatRef<'_, f64>, mut x: MatMut<'_, f64>) -> Mat<f64> {
    let c = at_b(w, x.rb());
    add_a_c(x.rb_mut(), v, c.as_ref(), -1.0);
    c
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
