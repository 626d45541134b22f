//! Supernodal triangular solves `L y = b` and `Lᵀ x = y` for a few right-hand sides, over
//! faer's supernodal value layout (each supernode an `nr × nc` column-major panel: the
//! `nc × nc` lower triangle on top, the `np = nr − nc` rows of its pattern below). Used by the
//! split factorisation's solves (`factor/split.rs`).
//!
//! This is the textbook column-oriented supernodal substitution (Ng & Peyton, *SIAM J. Sci.
//! Comput.* 14 (1993) 1034): per supernode a dense triangular solve on its own rows and one
//! dense product with the panel below, scattered into (forward) or gathered from (backward) the
//! rows of its pattern. It is written out here rather than called through faer's dense
//! `triangular_solve` and `matmul` per supernode because with 1–12 right-hand sides the solve
//! is bound by reading the factor, and on a shell model most supernodes are small: each split
//! half of the 37k cabinet has about 10,000 supernodes, 77 % of them a single node (≤ 6
//! columns), where a faer call (and its packing of the panel, a second pass over it) costs more
//! than the arithmetic.
//!
//! - The right-hand sides are stored by rows ([`Block`]), so the scatter and gather over a
//!   pattern touch one or two cache lines per row instead of `k`.
//! - The panel is processed in groups of [`Q`] = 4 columns; each group's small triangle is
//!   solved in a workspace `w` (`nr × k`, in cache), then the rows below are updated (forward)
//!   or dotted (backward) by two kernels that load each panel element once for two right-hand
//!   sides, over row blocks of 256 rows that stay in the first-level cache for all `k`.
//! - The kernels use AVX-512F, else AVX2 with FMA, when the processor has them (runtime
//!   detection, [`kernel::Isa`]; a portable loop otherwise; each set tested against it). On
//!   this host AVX-512 took the isolated 6-column solve from 93–101 to 85–99 ms (four
//!   interleaved pairs) and the Lanczos solves of the 37k cabinet from 1.54–1.93 to
//!   1.44–1.70 s (four pairs): the solves are mostly bound by streaming the factor.
//! - Above 12 right-hand sides the arithmetic dominates and panels of 16 or more columns go to
//!   faer's packed kernels instead ([`use_dense_kernels`]).
//! - From 3 to 8 right-hand sides (the Lanczos blocks) every panel goes to the row kernels
//!   ([`rows`], AVX-512F): the block's rows are padded to 8 values, one cache line and one
//!   register each ([`row_stride`]), the panel is read once by broadcasts, and the pattern
//!   rows are updated or read in place, with no workspace. Timed per panel width on the 37k
//!   cabinet's halves (6 right-hand sides, CPU ms of both halves, forward + backward, the two
//!   paths alternating in one run), the column kernels spent 66 ms on the single-node panels
//!   (≤ 6 columns, 10 % of the values) and 53 ms on those of 7–32 columns (15 %), where the
//!   row kernels spend 33 and 33 ms; over 64 columns (66 % of the values) they are faster too
//!   (72 → 65 ms in another run). The isolated 6-column solve went from
//!   86–94 to 70–75 ms (three interleaved pairs, quiet host; 8 columns cost the same as 6),
//!   the Lanczos solves of the 37k cabinet (`eigen_bench meshes/cabinet_37k.msh --fix feet`,
//!   87 right-hand sides) from 1.69–2.11 to 1.52–1.61 s (three pairs, loaded host). With 1
//!   or 2 right-hand sides the register is mostly empty and the column kernels stay faster
//!   (48 against 67 ms for one). Software prefetching of the panel columns gained nothing.
//! - The row kernels solve a panel's own triangle by groups of 8 columns: the group's 8 × 8
//!   block, then the top rows below it in one sweep with the group's 8 columns held in
//!   registers (forward), or the rows below dotted into 8 independent sums (backward). Column
//!   by column, the forward updates went through memory and the backward sums were chains of
//!   `nc` dependent FMAs: on the Zen 5 host of a later session, a third of each kernel's
//!   samples sat in those two loops (`perf annotate`). The 6-column split solve of the 37k
//!   cabinet on one thread, both binaries running at once on the two cores so the host's drift
//!   hits both: 135–139 → 119–125 ms (least of 20, three runs; `RAYON_NUM_THREADS=1
//!   eigen_bench meshes/cabinet_37k.msh --fix feet --factor-only --split --solve-only --cols 6`).
//!
//! Measured on the 37k cabinet (`eigen_bench meshes/cabinet_37k.msh --fix feet --factor-only
//! --split --solve-only --repeat 7`, two interleaved pairs against faer's kernels per
//! supernode): 1 right-hand side 61–74 → 58 ms, 6: 113–114 → 92–97 ms, 12: 163–165 → 155–157
//! ms, 24: 211–225 → 208–211 ms. In the whole solve (`eigen_bench ... --fix feet`, three
//! pairs) the Lanczos solves took 1.78–2.04 s before and 1.59–1.81 s after. The bound is the
//! memory traffic: one pass over a half's 27 M panel values in each direction is 430 MB, and
//! this machine streams about 11.7 GB/s on one core, 19.6 GB/s on two.

/// Panels of a supernodal factor: faer's `SymbolicSupernodalCholesky` arrays and the values.
#[derive(Clone, Copy)]
pub(super) struct Panels<'a> {
    /// First column of each supernode.
    pub begin: &'a [usize],
    /// One past the last column of each supernode.
    pub end: &'a [usize],
    /// Start of each supernode's pattern in `rows`.
    pub row_ptr: &'a [usize],
    /// Start of each supernode's panel in `values`.
    pub val_ptr: &'a [usize],
    /// Pattern length (`np`) of each supernode.
    pub n_pattern: &'a [usize],
    /// Row indices of the patterns (below the supernode's own columns).
    pub rows: &'a [usize],
    /// The factor's values.
    pub values: &'a [f64],
}

/// Right-hand sides stored by rows, `x[i·ld + j]`: the `k` values of a row share cache lines,
/// so the scatter into (and gather from) the rows of a pattern touches one or two lines per
/// row instead of `k` (by columns, 6 columns of the 37k cabinet's half span 5 MB, beyond the
/// second-level cache, and the scatter cost as much as the products).
pub(super) struct Block<'a> {
    /// The values, `x[i·ld + j]` for `j < k` (the lanes `k..ld` of a row are zero).
    pub x: &'a mut [f64],
    /// Number of right-hand sides.
    pub k: usize,
    /// Row stride, `≥ k`: [`row_stride`] pads rows of up to 8 values to 8, one 64-byte
    /// cache line each, so the row kernels move whole registers.
    pub ld: usize,
}

/// The row stride for `k` right-hand sides: 8 (a full register and cache line) if the row
/// kernels take `k`, else `k`.
pub(super) fn row_stride(k: usize) -> usize {
    if rows::takes(k) { rows::MAX_RHS } else { k }
}

/// One supernode's panel: `nc` columns of `nr` rows.
struct Panel<'a> {
    first: usize,
    nc: usize,
    nr: usize,
    pattern: &'a [usize],
    vals: &'a [f64],
}

impl<'a> Panels<'a> {
    fn panel(&self, sn: usize) -> Panel<'a> {
        let nc = self.end[sn] - self.begin[sn];
        let np = self.n_pattern[sn];
        let nr = nc + np;
        Panel {
            first: self.begin[sn],
            nc,
            nr,
            pattern: &self.rows[self.row_ptr[sn]..][..np],
            vals: &self.values[self.val_ptr[sn]..][..nr * nc],
        }
    }
}

impl Panel<'_> {
    /// Column `c` of the panel from row `from` on.
    fn col(&self, c: usize, from: usize) -> &[f64] {
        &self.vals[c * self.nr + from..(c + 1) * self.nr]
    }
}

/// Columns of the panel processed together by the kernels.
const Q: usize = 4;

/// `L y = b` in place over the supernodes whose first column is below `limit` (in order),
/// `L` unit lower triangular if `unit`. `work` is scratch (grown as needed).
///
/// Per supernode the rows of its panel are gathered into `w = [b_top; 0]` (`nr × k`), then
/// for each group of [`Q`] columns the small triangle is solved and the rows below updated,
/// `w[below] −= L[below, group] · w[group]`; finally `b_top = w_top`, `b[pattern] += w_bot`.
pub(super) fn forward(
    p: &Panels<'_>,
    limit: usize,
    unit: bool,
    b: &mut Block<'_>,
    w: &mut Vec<f64>,
) {
    forward_on(p, limit, unit, b, w, rows::takes(b.k));
}

/// [`forward`], with the row kernels if `by_rows` (which needs [`rows::takes`]).
fn forward_on(
    p: &Panels<'_>,
    limit: usize,
    unit: bool,
    b: &mut Block<'_>,
    w: &mut Vec<f64>,
    by_rows: bool,
) {
    let (k, ld) = (b.k, b.ld);
    let mut coef = [0.0f64; Q * 64];
    for sn in 0..p.begin.len() {
        if p.begin[sn] >= limit {
            break;
        }
        let pan = p.panel(sn);
        if by_rows {
            rows::forward(&pan, unit, b);
            continue;
        }
        if use_dense_kernels(&pan, k) {
            forward_dense(&pan, unit, b, w);
            continue;
        }
        let (f, nc, nr) = (pan.first, pan.nc, pan.nr);
        w.clear();
        w.resize(nr * k, 0.0);
        gather_rows(&b.x[f * ld..(f + nc) * ld], k, ld, w, nr);
        let mut c = 0;
        while c < nc {
            let q = (nc - c).min(Q);
            for a in 0..q {
                let col = pan.col(c + a, 0);
                for j in 0..k {
                    let wj = &mut w[j * nr..][..nr];
                    let v = if unit {
                        wj[c + a]
                    } else {
                        wj[c + a] / col[c + a]
                    };
                    wj[c + a] = v;
                    for bb in a + 1..q {
                        wj[c + bb] -= col[c + bb] * v;
                    }
                }
            }
            if c + q < nr {
                for j0 in (0..k).step_by(64) {
                    let kt = (k - j0).min(64);
                    for a in 0..q {
                        for jj in 0..kt {
                            coef[a * kt + jj] = w[(j0 + jj) * nr + c + a];
                        }
                    }
                    let cols: [&[f64]; Q] =
                        std::array::from_fn(|a| pan.col(c + a.min(q - 1), c + q));
                    kernel::update(
                        &cols[..q],
                        &coef[..q * kt],
                        kt,
                        &mut w[j0 * nr..],
                        nr,
                        c + q,
                    );
                }
            }
            c += q;
        }
        scatter_rows(w, nr, &mut b.x[f * ld..(f + nc) * ld], k, ld);
        for (i, &r) in pan.pattern.iter().enumerate() {
            for (j, x) in b.x[r * ld..r * ld + k].iter_mut().enumerate() {
                *x += w[j * nr + nc + i];
            }
        }
    }
}

/// `Lᵀ x = y` in place over the supernodes whose first column is below `limit` (in reverse
/// order); rows at or above `limit` are read only.
///
/// Per supernode `w = [y_top; x[pattern]]`, then for each group of [`Q`] columns from the
/// last, `w[group] −= L[below, group]ᵀ w[below]` (dot products) and the small triangle is
/// solved; finally `x_top = w_top`.
pub(super) fn backward(
    p: &Panels<'_>,
    limit: usize,
    unit: bool,
    b: &mut Block<'_>,
    w: &mut Vec<f64>,
) {
    backward_on(p, limit, unit, b, w, rows::takes(b.k));
}

/// [`backward`], with the row kernels if `by_rows` (which needs [`rows::takes`]).
fn backward_on(
    p: &Panels<'_>,
    limit: usize,
    unit: bool,
    b: &mut Block<'_>,
    w: &mut Vec<f64>,
    by_rows: bool,
) {
    let (k, ld) = (b.k, b.ld);
    let mut d = Vec::new();
    for sn in (0..p.begin.len()).rev() {
        if p.begin[sn] >= limit {
            continue;
        }
        let pan = p.panel(sn);
        if by_rows {
            rows::backward(&pan, unit, b);
            continue;
        }
        if use_dense_kernels(&pan, k) {
            backward_dense(&pan, unit, b, w);
            continue;
        }
        let (f, nc, nr) = (pan.first, pan.nc, pan.nr);
        w.clear();
        w.resize(nr * k, 0.0);
        gather_rows(&b.x[f * ld..(f + nc) * ld], k, ld, w, nr);
        for (i, &r) in pan.pattern.iter().enumerate() {
            for (j, &x) in b.x[r * ld..r * ld + k].iter().enumerate() {
                w[j * nr + nc + i] = x;
            }
        }
        let mut c = nc;
        while c > 0 {
            let q = c.min(Q);
            let s = c - q;
            if c < nr {
                let cols: [&[f64]; Q] = std::array::from_fn(|a| pan.col(s + a.min(q - 1), c));
                d.clear();
                d.resize(q * k, 0.0);
                kernel::dots(&cols[..q], w, nr, k, c, &mut d);
                for j in 0..k {
                    for a in 0..q {
                        w[j * nr + s + a] -= d[a * k + j];
                    }
                }
            }
            for j in 0..k {
                let wj = &mut w[j * nr..][..nr];
                for a in (0..q).rev() {
                    let col = pan.col(s + a, 0);
                    let mut v = wj[s + a];
                    for bb in a + 1..q {
                        v -= col[s + bb] * wj[s + bb];
                    }
                    wj[s + a] = if unit { v } else { v / col[s + a] };
                }
            }
            c = s;
        }
        scatter_rows(w, nr, &mut b.x[f * ld..(f + nc) * ld], k, ld);
    }
}

/// Whether a panel goes to faer's dense `triangular_solve` and `matmul` instead of the
/// kernels below: with many right-hand sides the products are bound by arithmetic, not by
/// reading the panel, and faer's packed GEMM is faster (on the 37k cabinet, 24 right-hand
/// sides took 190–220 ms through faer against 230–250 ms through the kernels); small panels
/// stay on the kernels whatever `k` (a faer call costs more than their arithmetic).
fn use_dense_kernels(pan: &Panel<'_>, k: usize) -> bool {
    k > DENSE_MIN_RHS && pan.nc >= 16
}

/// The dense paths view the rows as a row-major matrix: they need `ld = k`, which
/// [`row_stride`] gives above 8 right-hand sides.
fn assert_unpadded(b: &Block<'_>) {
    assert_eq!(
        b.ld, b.k,
        "padded rows reach the dense path only above 8 right-hand sides"
    );
}

/// Right-hand sides above which large panels use faer's dense kernels.
const DENSE_MIN_RHS: usize = 12;

/// The forward step of one panel through faer: `x_top ← L_top⁻¹ x_top`, `x[pattern] −=
/// L_bot x_top` (the rows of `x` are a row-major view).
fn forward_dense(pan: &Panel<'_>, unit: bool, b: &mut Block<'_>, w: &mut Vec<f64>) {
    use faer::linalg::{matmul::matmul, triangular_solve as ts};
    assert_unpadded(b);
    let (f, nc, nr, k) = (pan.first, pan.nc, pan.nr, b.k);
    let np = nr - nc;
    let l = faer::MatRef::from_column_major_slice(pan.vals, nr, nc);
    let (top, bot) = l.split_at_row(nc);
    let mut xt = faer::MatMut::from_row_major_slice_mut(&mut b.x[f * k..(f + nc) * k], nc, k);
    if unit {
        ts::solve_unit_lower_triangular_in_place(top, xt.as_mut(), faer::Par::Seq);
    } else {
        ts::solve_lower_triangular_in_place(top, xt.as_mut(), faer::Par::Seq);
    }
    if np == 0 {
        return;
    }
    w.clear();
    w.resize(np * k, 0.0);
    let t = faer::MatMut::from_column_major_slice_mut(&mut w[..], np, k);
    matmul(
        t,
        faer::Accum::Replace,
        bot,
        xt.as_ref(),
        1.0,
        faer::Par::Seq,
    );
    for (i, &r) in pan.pattern.iter().enumerate() {
        for (j, x) in b.x[r * k..(r + 1) * k].iter_mut().enumerate() {
            *x -= w[j * np + i];
        }
    }
}

/// The backward step of one panel through faer: `x_top −= L_botᵀ x[pattern]`, then
/// `x_top ← L_top⁻ᵀ x_top`.
fn backward_dense(pan: &Panel<'_>, unit: bool, b: &mut Block<'_>, w: &mut Vec<f64>) {
    use faer::linalg::{matmul::matmul, triangular_solve as ts};
    assert_unpadded(b);
    let (f, nc, nr, k) = (pan.first, pan.nc, pan.nr, b.k);
    let np = nr - nc;
    let l = faer::MatRef::from_column_major_slice(pan.vals, nr, nc);
    let (top, bot) = l.split_at_row(nc);
    w.clear();
    w.resize(np * k, 0.0);
    for (i, &r) in pan.pattern.iter().enumerate() {
        for (j, &x) in b.x[r * k..(r + 1) * k].iter().enumerate() {
            w[j * np + i] = x;
        }
    }
    let mut xt = faer::MatMut::from_row_major_slice_mut(&mut b.x[f * k..(f + nc) * k], nc, k);
    if np > 0 {
        let t = faer::MatRef::from_column_major_slice(&w[..], np, k);
        matmul(
            xt.as_mut(),
            faer::Accum::Add,
            bot.transpose(),
            t,
            -1.0,
            faer::Par::Seq,
        );
    }
    if unit {
        ts::solve_unit_upper_triangular_in_place(top.transpose(), xt.as_mut(), faer::Par::Seq);
    } else {
        ts::solve_upper_triangular_in_place(top.transpose(), xt.as_mut(), faer::Par::Seq);
    }
}

/// `w[j·nr + i] = x[i·ld + j]` for the rows `i` of `x` (by rows of stride `ld`, `k` values).
fn gather_rows(x: &[f64], k: usize, ld: usize, w: &mut [f64], nr: usize) {
    for (i, row) in x.chunks_exact(ld).enumerate() {
        for (j, &v) in row[..k].iter().enumerate() {
            w[j * nr + i] = v;
        }
    }
}

/// `x[i·ld + j] = w[j·nr + i]` for the rows `i` of `x`.
fn scatter_rows(w: &[f64], nr: usize, x: &mut [f64], k: usize, ld: usize) {
    for (i, row) in x.chunks_exact_mut(ld).enumerate() {
        for (j, v) in row[..k].iter_mut().enumerate() {
            *v = w[j * nr + i];
        }
    }
}

/// Row kernels for up to [`rows::MAX_RHS`] right-hand sides (the Lanczos blocks): one
/// 512-bit register holds a row's right-hand sides, so the panel is read once, by
/// broadcasts, and the rows of the pattern are updated (forward) or read (backward) in place
/// in the block, with no gather into a workspace and no transposition. The columns go in
/// groups of up to 8, whose solved top rows (forward) or accumulators (backward) stay in
/// registers while the group's pattern rows stream past. Rows padded to 8 values
/// ([`row_stride`]) are moved as whole registers; unpadded ones through lane masks.
mod rows {
    use super::{Block, Panel};

    /// Right-hand sides per register (eight f64 lanes).
    pub(super) const MAX_RHS: usize = 8;
    /// Fewest right-hand sides taken: with one or two the register is mostly empty and the
    /// column kernels, vectorised over rows, are faster (see the module docs).
    pub(super) const MIN_RHS: usize = 3;

    /// Whether this processor has the row kernels (AVX-512F).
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

    /// Whether the row kernels take `k` right-hand sides (on this processor).
    pub(super) fn takes(k: usize) -> bool {
        (MIN_RHS..=MAX_RHS).contains(&k) && available()
    }

    /// The forward step of one panel (see [`super::forward`]); the caller checked
    /// [`takes`].
    pub(super) fn forward(pan: &Panel<'_>, unit: bool, b: &mut Block<'_>) {
        let rows = check(pan, b);
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("`check` asserts AVX-512F");
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX-512F is available (asserted by `check`); `check` asserted that the
        // panel's own rows lie in `b.x` (`rows` of them) and that the panel holds nr × nc
        // values; the kernels check each pattern row against `rows`.
        unsafe {
            if b.ld == MAX_RHS {
                avx512::forward::<true>(pan, unit, b.x.as_mut_ptr(), b.k, b.ld, rows)
            } else {
                avx512::forward::<false>(pan, unit, b.x.as_mut_ptr(), b.k, b.ld, rows)
            }
        }
    }

    /// The backward step of one panel (see [`super::backward`]); as [`forward`].
    pub(super) fn backward(pan: &Panel<'_>, unit: bool, b: &mut Block<'_>) {
        let rows = check(pan, b);
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("`check` asserts AVX-512F");
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `forward`.
        unsafe {
            if b.ld == MAX_RHS {
                avx512::backward::<true>(pan, unit, b.x.as_mut_ptr(), b.k, b.ld, rows)
            } else {
                avx512::backward::<false>(pan, unit, b.x.as_mut_ptr(), b.k, b.ld, rows)
            }
        }
    }

    /// The bounds the kernels rely on, and the instruction set (`forward` and `backward` are
    /// safe functions: on a processor without AVX-512F they panic here). Returns the block's
    /// row count, against which the kernels check each pattern row as they read it (a
    /// separate pass over the pattern here cost 3 % of the solve's samples).
    fn check(pan: &Panel<'_>, b: &Block<'_>) -> usize {
        assert!(available(), "the row kernels need AVX-512F");
        assert!((1..=MAX_RHS).contains(&b.k) && (b.ld == b.k || b.ld == MAX_RHS));
        assert!(pan.vals.len() >= pan.nr * pan.nc && pan.nr == pan.nc + pan.pattern.len());
        let rows = b.x.len() / b.ld;
        assert!(pan.first + pan.nc <= rows);
        rows
    }

    #[cfg(target_arch = "x86_64")]
    mod avx512 {
        use super::super::Panel;
        use std::arch::x86_64::*;

        /// Panels up to this width keep their top rows on the stack.
        const STACK_COLS: usize = 64;

        /// `nc` zeroed registers' worth of memory for a panel's top rows.
        fn top_rows<'a>(
            stack: &'a mut [__m512d; STACK_COLS],
            heap: &'a mut Vec<__m512d>,
            nc: usize,
        ) -> &'a mut [__m512d] {
            if nc <= STACK_COLS {
                &mut stack[..nc]
            } else {
                // SAFETY: an all-zero __m512d is a valid value (0.0 in every lane)
                heap.resize(nc, unsafe { std::mem::zeroed() });
                &mut heap[..]
            }
        }

        /// Row `r` of the block: a whole register if `FULL` (rows padded to 8 lanes), else
        /// lanes `m`.
        ///
        /// # Safety
        /// AVX-512F; the row lies in the block.
        #[target_feature(enable = "avx512f")]
        #[inline]
        unsafe fn load<const FULL: bool>(p: *const f64, m: __mmask8) -> __m512d {
            // SAFETY: the caller guarantees the row.
            unsafe {
                if FULL {
                    _mm512_loadu_pd(p)
                } else {
                    _mm512_maskz_loadu_pd(m, p)
                }
            }
        }

        /// # Safety
        /// As [`load`].
        #[target_feature(enable = "avx512f")]
        #[inline]
        unsafe fn store<const FULL: bool>(p: *mut f64, m: __mmask8, v: __m512d) {
            // SAFETY: the caller guarantees the row.
            unsafe {
                if FULL {
                    _mm512_storeu_pd(p, v)
                } else {
                    _mm512_mask_storeu_pd(p, m, v)
                }
            }
        }

        /// # Safety
        /// AVX-512F; `x` holds `rows` rows (stride `ld`, `k` values, `ld = 8` if `FULL`),
        /// `first + nc ≤ rows`; `pan.vals` holds `nr × nc` values. (Pattern rows at or past
        /// `rows` panic before they are touched.)
        #[target_feature(enable = "avx512f")]
        pub(super) unsafe fn forward<const FULL: bool>(
            pan: &Panel<'_>,
            unit: bool,
            x: *mut f64,
            k: usize,
            ld: usize,
            rows: usize,
        ) {
            let (nc, nr) = (pan.nc, pan.nr);
            let m = ((1u32 << k) - 1) as __mmask8;
            let v = pan.vals.as_ptr();
            let (mut stack, mut heap) = ([_mm512_setzero_pd(); STACK_COLS], Vec::new());
            let t = top_rows(&mut stack, &mut heap, nc);
            // SAFETY: the caller guarantees the rows and the panel's extent.
            unsafe {
                for (a, ta) in t.iter_mut().enumerate() {
                    *ta = load::<FULL>(x.add((pan.first + a) * ld), m);
                }
                // the triangle by groups of 8 columns: each group's 8 × 8 diagonal block, then
                // the top rows below it updated by the group at once (8 FMAs per row held in
                // a register; column by column each of the nc²/2 updates went through memory,
                // a third of this kernel's time on the 37k cabinet)
                let mut g = 0;
                while g < nc {
                    let q = (nc - g).min(8);
                    for a in g..g + q {
                        let col = v.add(a * nr);
                        let ta = if unit {
                            t[a]
                        } else {
                            _mm512_div_pd(t[a], _mm512_set1_pd(*col.add(a)))
                        };
                        t[a] = ta;
                        for (bb, tb) in t.iter_mut().enumerate().take(g + q).skip(a + 1) {
                            *tb = _mm512_fnmadd_pd(_mm512_set1_pd(*col.add(bb)), ta, *tb);
                        }
                        store::<FULL>(x.add((pan.first + a) * ld), m, ta);
                    }
                    // only a last group can be narrower than 8, and nothing lies below it
                    if g + q < nc {
                        top_fwd_group(t, g, v, nr);
                    }
                    g += q;
                }
                let mut g = 0;
                while g < nc {
                    let q = (nc - g).min(8);
                    let cols = |a: usize| v.add((g + a) * nr + nc);
                    let tg = &t[g..g + q];
                    let p = pan.pattern;
                    match q {
                        8 => fwd_group::<8, FULL>(tg, cols, p, x, ld, m, rows),
                        7 => fwd_group::<7, FULL>(tg, cols, p, x, ld, m, rows),
                        6 => fwd_group::<6, FULL>(tg, cols, p, x, ld, m, rows),
                        5 => fwd_group::<5, FULL>(tg, cols, p, x, ld, m, rows),
                        4 => fwd_group::<4, FULL>(tg, cols, p, x, ld, m, rows),
                        3 => fwd_group::<3, FULL>(tg, cols, p, x, ld, m, rows),
                        2 => fwd_group::<2, FULL>(tg, cols, p, x, ld, m, rows),
                        _ => fwd_group::<1, FULL>(tg, cols, p, x, ld, m, rows),
                    }
                    g += q;
                }
            }
        }

        /// `t[r] −= Σ_a L[r, g + a] t[g + a]` over the top rows `r ≥ g + 8` of a panel of `nr`
        /// rows, for the 8 columns from `g` (values at `v`, column-major).
        ///
        /// # Safety
        /// AVX-512F; `v` holds the panel's columns `g..g + 8` of `nr ≥ t.len()` rows each.
        #[target_feature(enable = "avx512f")]
        #[inline]
        unsafe fn top_fwd_group(t: &mut [__m512d], g: usize, v: *const f64, nr: usize) {
            let tv: [__m512d; 8] = std::array::from_fn(|a| t[g + a]);
            // SAFETY: as the caller guarantees, every row r < t.len() ≤ nr of the 8 columns.
            unsafe {
                let lp: [*const f64; 8] = std::array::from_fn(|a| v.add((g + a) * nr));
                for (r, tr) in t.iter_mut().enumerate().skip(g + 8) {
                    let mut acc = *tr;
                    for a in 0..8 {
                        acc = _mm512_fnmadd_pd(_mm512_set1_pd(*lp[a].add(r)), tv[a], acc);
                    }
                    *tr = acc;
                }
            }
        }

        /// `t[g + a] −= Σ_r L[r, g + a] t[r]` over the top rows `r ≥ g + 8`, for the 8 columns
        /// from `g` (as [`top_fwd_group`], transposed).
        ///
        /// # Safety
        /// As [`top_fwd_group`].
        #[target_feature(enable = "avx512f")]
        #[inline]
        unsafe fn top_bwd_group(t: &mut [__m512d], g: usize, v: *const f64, nr: usize) {
            let mut s = [_mm512_setzero_pd(); 8];
            // SAFETY: as in `top_fwd_group`.
            unsafe {
                let lp: [*const f64; 8] = std::array::from_fn(|a| v.add((g + a) * nr));
                for (r, &tr) in t.iter().enumerate().skip(g + 8) {
                    for a in 0..8 {
                        s[a] = _mm512_fmadd_pd(_mm512_set1_pd(*lp[a].add(r)), tr, s[a]);
                    }
                }
            }
            for a in 0..8 {
                t[g + a] = _mm512_sub_pd(t[g + a], s[a]);
            }
        }

        /// `x[r] −= Σ_a L[r, g + a] t_a` over the pattern rows `r`, for the `G` columns whose
        /// pattern parts start at `cols(a)`.
        ///
        /// # Safety
        /// As [`forward`].
        #[target_feature(enable = "avx512f")]
        #[inline]
        unsafe fn fwd_group<const G: usize, const FULL: bool>(
            t: &[__m512d],
            cols: impl Fn(usize) -> *const f64,
            pattern: &[usize],
            x: *mut f64,
            ld: usize,
            m: __mmask8,
            rows: usize,
        ) {
            let tv: [__m512d; G] = std::array::from_fn(|a| t[a]);
            let lp: [*const f64; G] = std::array::from_fn(cols);
            // SAFETY: as in `forward`.
            unsafe {
                for (i, &r) in pattern.iter().enumerate() {
                    assert!(r < rows, "pattern row {r} outside the block's {rows} rows");
                    let p = x.add(r * ld);
                    let mut acc = load::<FULL>(p, m);
                    for a in 0..G {
                        acc = _mm512_fnmadd_pd(_mm512_set1_pd(*lp[a].add(i)), tv[a], acc);
                    }
                    store::<FULL>(p, m, acc);
                }
            }
        }

        /// # Safety
        /// As [`forward`].
        #[target_feature(enable = "avx512f")]
        pub(super) unsafe fn backward<const FULL: bool>(
            pan: &Panel<'_>,
            unit: bool,
            x: *mut f64,
            k: usize,
            ld: usize,
            rows: usize,
        ) {
            let (nc, nr) = (pan.nc, pan.nr);
            let m = ((1u32 << k) - 1) as __mmask8;
            let v = pan.vals.as_ptr();
            let (mut stack, mut heap) = ([_mm512_setzero_pd(); STACK_COLS], Vec::new());
            let t = top_rows(&mut stack, &mut heap, nc);
            // SAFETY: the caller guarantees the rows and the panel's extent.
            unsafe {
                let mut g = 0;
                while g < nc {
                    let q = (nc - g).min(8);
                    let cols = |a: usize| v.add((g + a) * nr + nc);
                    let tg = &mut t[g..g + q];
                    let p = pan.pattern;
                    match q {
                        8 => bwd_group::<8, FULL>(tg, cols, p, x, ld, m, rows),
                        7 => bwd_group::<7, FULL>(tg, cols, p, x, ld, m, rows),
                        6 => bwd_group::<6, FULL>(tg, cols, p, x, ld, m, rows),
                        5 => bwd_group::<5, FULL>(tg, cols, p, x, ld, m, rows),
                        4 => bwd_group::<4, FULL>(tg, cols, p, x, ld, m, rows),
                        3 => bwd_group::<3, FULL>(tg, cols, p, x, ld, m, rows),
                        2 => bwd_group::<2, FULL>(tg, cols, p, x, ld, m, rows),
                        _ => bwd_group::<1, FULL>(tg, cols, p, x, ld, m, rows),
                    }
                    g += q;
                }
                for (a, ta) in t.iter_mut().enumerate() {
                    let y = load::<FULL>(x.add((pan.first + a) * ld), m);
                    *ta = _mm512_sub_pd(y, *ta);
                }
                // the transposed triangle by groups of 8 columns from the last: the rows below
                // a group (solved already) dotted with its 8 columns at once (8 independent
                // sums; column by column one sum's chain of nc FMAs was bound by their
                // latency), then the group's 8 × 8 diagonal block from its last column
                let last = nc.div_ceil(8).saturating_sub(1) * 8;
                let mut g = last;
                loop {
                    let q = (nc - g).min(8);
                    // only the last group can be narrower than 8, and nothing lies below it
                    if g + q < nc {
                        top_bwd_group(t, g, v, nr);
                    }
                    for a in (g..g + q).rev() {
                        let col = v.add(a * nr);
                        let mut s = t[a];
                        for (bb, &tb) in t.iter().enumerate().take(g + q).skip(a + 1) {
                            s = _mm512_fnmadd_pd(_mm512_set1_pd(*col.add(bb)), tb, s);
                        }
                        if !unit {
                            s = _mm512_div_pd(s, _mm512_set1_pd(*col.add(a)));
                        }
                        t[a] = s;
                        store::<FULL>(x.add((pan.first + a) * ld), m, s);
                    }
                    if g == 0 {
                        break;
                    }
                    g -= 8;
                }
            }
        }

        /// `acc_a = Σ_r L[r, g + a] x[r]` over the pattern rows `r` (into `acc`).
        ///
        /// # Safety
        /// As [`forward`].
        #[target_feature(enable = "avx512f")]
        #[inline]
        unsafe fn bwd_group<const G: usize, const FULL: bool>(
            acc: &mut [__m512d],
            cols: impl Fn(usize) -> *const f64,
            pattern: &[usize],
            x: *const f64,
            ld: usize,
            m: __mmask8,
            rows: usize,
        ) {
            let mut s = [_mm512_setzero_pd(); G];
            let lp: [*const f64; G] = std::array::from_fn(cols);
            // SAFETY: as in `forward`.
            unsafe {
                for (i, &r) in pattern.iter().enumerate() {
                    assert!(r < rows, "pattern row {r} outside the block's {rows} rows");
                    let xv = load::<FULL>(x.add(r * ld), m);
                    for a in 0..G {
                        s[a] = _mm512_fmadd_pd(_mm512_set1_pd(*lp[a].add(i)), xv, s[a]);
                    }
                }
            }
            acc[..G].copy_from_slice(&s);
        }
    }
}

/// The two inner kernels, on AVX2 with FMA when the processor has them. Both walk the rows
/// in blocks of [`kernel::ROWS`] and serve every right-hand side from one block, so the panel
/// columns are read from memory once and from the first-level cache `k` times.
pub(super) mod kernel {
    /// Rows per block: 4 columns × 256 rows × 8 bytes = 8 KB of panel stay in L1.
    pub(super) const ROWS: usize = 256;

    /// The instruction sets the kernels are compiled for, chosen at run time (ordered by
    /// width: a processor with one has the narrower ones).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
    pub(in crate::eigen) enum Isa {
        /// Plain loops (any processor).
        Portable,
        /// 256-bit AVX2 with FMA.
        Avx2,
        /// 512-bit AVX-512F (with AVX2 and FMA for the row remainders). On this host's Xeon
        /// it took the 6-column split solve of the 37k cabinet from 113–117 to 86–89 ms
        /// (`eigen_bench --factor-only --split --solve-only --repeat 7`, two interleaved pairs).
        Avx512,
    }

    impl Isa {
        /// The widest set this processor has.
        pub(in crate::eigen) fn best() -> Self {
            #[cfg(target_arch = "x86_64")]
            {
                use std::arch::is_x86_feature_detected as has;
                if has!("avx2") && has!("fma") {
                    return if has!("avx512f") {
                        Isa::Avx512
                    } else {
                        Isa::Avx2
                    };
                }
            }
            Isa::Portable
        }

        /// Every set this processor can run (for the tests).
        #[cfg(test)]
        pub(in crate::eigen) fn available() -> Vec<Self> {
            let all = [Isa::Portable, Isa::Avx2, Isa::Avx512];
            all.into_iter().filter(|&i| i <= Isa::best()).collect()
        }
    }

    /// Calls kernel `$f` of the SIMD module of `$isa` (or of the widest one the processor has,
    /// if narrower), else the portable `$portable`, with the arguments `$arg`. The caller has
    /// asserted the lengths the kernels rely on.
    macro_rules! dispatch {
        ($isa:expr, $f:ident, $portable:ident, ($($arg:expr),*)) => {{
            #[cfg(target_arch = "x86_64")]
            match $isa.min(Isa::best()) {
                // SAFETY: the processor has the instruction set (`Isa::best`); the lengths the
                // kernels rely on are asserted by the caller.
                Isa::Avx512 => return unsafe { avx512::$f($($arg),*) },
                Isa::Avx2 => return unsafe { avx2::$f($($arg),*) },
                Isa::Portable => {}
            }
            $portable($($arg),*)
        }};
    }

    /// `w[j·ld + s + r] −= Σ_a l[a][r] · coef[a·k + j]` for `r < l[0].len()`, `j < k`.
    pub(super) fn update(l: &[&[f64]], coef: &[f64], k: usize, w: &mut [f64], ld: usize, s: usize) {
        update_on(Isa::best(), l, coef, k, w, ld, s);
    }

    /// [`update`] with the kernels of `isa` (which the processor must have, else portable).
    pub(super) fn update_on(
        isa: Isa,
        l: &[&[f64]],
        coef: &[f64],
        k: usize,
        w: &mut [f64],
        ld: usize,
        s: usize,
    ) {
        let m = l[0].len();
        assert!(l.iter().all(|x| x.len() == m) && coef.len() >= l.len() * k && l.len() <= 4);
        assert!(k == 0 || w.len() >= (k - 1) * ld + s + m);
        dispatch!(isa, update, update_portable, (l, coef, k, w, ld, s));
    }

    /// [`update`] without SIMD intrinsics.
    pub(super) fn update_portable(
        l: &[&[f64]],
        coef: &[f64],
        k: usize,
        w: &mut [f64],
        ld: usize,
        s: usize,
    ) {
        let m = l[0].len();
        for r0 in (0..m).step_by(ROWS) {
            let r1 = (r0 + ROWS).min(m);
            for j in 0..k {
                let wj = &mut w[j * ld + s + r0..j * ld + s + r1];
                for r in r0..r1 {
                    let mut x = wj[r - r0];
                    for (a, la) in l.iter().enumerate() {
                        x -= la[r] * coef[a * k + j];
                    }
                    wj[r - r0] = x;
                }
            }
        }
    }

    /// `d[a·k + j] += Σ_r l[a][r] · w[j·ld + s + r]` for every column `a` and `j < k`.
    pub(super) fn dots(l: &[&[f64]], w: &[f64], ld: usize, k: usize, s: usize, d: &mut [f64]) {
        dots_on(Isa::best(), l, w, ld, k, s, d);
    }

    /// [`dots`] with the kernels of `isa`.
    pub(super) fn dots_on(
        isa: Isa,
        l: &[&[f64]],
        w: &[f64],
        ld: usize,
        k: usize,
        s: usize,
        d: &mut [f64],
    ) {
        let m = l[0].len();
        assert!(l.iter().all(|x| x.len() == m) && d.len() >= l.len() * k && l.len() <= 4);
        assert!(k == 0 || w.len() >= (k - 1) * ld + s + m);
        dispatch!(isa, dots, dots_portable, (l, w, ld, k, s, d));
    }

    /// [`dots`] without SIMD intrinsics.
    pub(super) fn dots_portable(
        l: &[&[f64]],
        w: &[f64],
        ld: usize,
        k: usize,
        s: usize,
        d: &mut [f64],
    ) {
        let m = l[0].len();
        for r0 in (0..m).step_by(ROWS) {
            let r1 = (r0 + ROWS).min(m);
            for j in 0..k {
                let t = &w[j * ld + s + r0..j * ld + s + r1];
                for (a, la) in l.iter().enumerate() {
                    d[a * k + j] += la[r0..r1].iter().zip(t).map(|(x, y)| x * y).sum::<f64>();
                }
            }
        }
    }

    /// `x_j[r] −= Σ_a l[a][r] · coef[a·k + j]` for the `k = x.len()` columns `x_j`, each as
    /// long as `l[a]` (the products of [`crate::eigen::tall`] over a row chunk).
    pub(in crate::eigen) fn update_cols(l: &[&[f64]], coef: &[f64], x: &mut [&mut [f64]]) {
        update_cols_on(Isa::best(), l, coef, x);
    }

    /// [`update_cols`] with the kernels of `isa`.
    pub(in crate::eigen) fn update_cols_on(
        isa: Isa,
        l: &[&[f64]],
        coef: &[f64],
        x: &mut [&mut [f64]],
    ) {
        let m = l[0].len();
        let k = x.len();
        assert!(l.iter().all(|c| c.len() == m) && !l.is_empty() && l.len() <= 4);
        assert!(x.iter().all(|c| c.len() == m) && coef.len() >= l.len() * k);
        dispatch!(isa, update_cols, update_cols_portable, (l, coef, x));
    }

    /// [`update_cols`] without SIMD intrinsics.
    pub(super) fn update_cols_portable(l: &[&[f64]], coef: &[f64], x: &mut [&mut [f64]]) {
        let k = x.len();
        for (j, xj) in x.iter_mut().enumerate() {
            for (r, xr) in xj.iter_mut().enumerate() {
                for (a, la) in l.iter().enumerate() {
                    *xr -= la[r] * coef[a * k + j];
                }
            }
        }
    }

    /// `d[a·k + j] += l[a] · t_j` for the `k = t.len()` columns `t_j`.
    pub(in crate::eigen) fn dots_cols(l: &[&[f64]], t: &[&[f64]], d: &mut [f64]) {
        dots_cols_on(Isa::best(), l, t, d);
    }

    /// [`dots_cols`] with the kernels of `isa`.
    pub(in crate::eigen) fn dots_cols_on(isa: Isa, l: &[&[f64]], t: &[&[f64]], d: &mut [f64]) {
        let m = l[0].len();
        let k = t.len();
        assert!(l.iter().all(|c| c.len() == m) && !l.is_empty() && l.len() <= 4);
        assert!(t.iter().all(|c| c.len() == m) && d.len() >= l.len() * k);
        dispatch!(isa, dots_cols, dots_cols_portable, (l, t, d));
    }

    /// [`dots_cols`] without SIMD intrinsics.
    pub(super) fn dots_cols_portable(l: &[&[f64]], t: &[&[f64]], d: &mut [f64]) {
        let k = t.len();
        for (j, tj) in t.iter().enumerate() {
            for (a, la) in l.iter().enumerate() {
                d[a * k + j] += la.iter().zip(*tj).map(|(x, y)| x * y).sum::<f64>();
            }
        }
    }

    /// The SIMD kernels, compiled once per instruction set: `$wide` adds a main loop over
    /// 8 rows in 512-bit registers before the 4-row AVX2 loop and the scalar remainder.
    #[cfg(target_arch = "x86_64")]
    macro_rules! simd_kernels {
        ($name:ident, $features:literal, $wide:literal) => {
            mod $name {
                // Two right-hand sides per sweep over a row block: the four panel columns are loaded
                // once for both (one sweep per right-hand side was bound by the load ports, 5 loads
                // per 4 FMAs: 0.11 ns per element and right-hand side in cache).
                use super::ROWS;
                use std::arch::x86_64::*;

                /// `x[r] −= Σ_a l_a[r] c_a` for `J` right-hand sides `x_j = w + off_j`, rows `r0..r1`.
                ///
                /// # Safety
                /// AVX2 and FMA; `lp[a] + r` and `xs[j] + r` valid for `r < r1`.
                #[target_feature(enable = $features)]
                #[inline]
                unsafe fn update_rows<const J: usize>(
                    lp: &[*const f64; 4],
                    q: usize,
                    c: &[[f64; 4]; J],
                    xs: [*mut f64; J],
                    r0: usize,
                    r1: usize,
                ) {
                    let r4 = r0 + (r1 - r0) / 4 * 4;
                    let cv: [[__m256d; 4]; J] =
                        std::array::from_fn(|j| c[j].map(|v| _mm256_set1_pd(v)));
                    // SAFETY: the caller guarantees the ranges.
                    unsafe {
                        let mut r = r0;
                        if $wide {
                            let r8 = r0 + (r1 - r0) / 8 * 8;
                            let cw: [[__m512d; 4]; J] =
                                std::array::from_fn(|j| c[j].map(|v| _mm512_set1_pd(v)));
                            while r < r8 {
                                let l: [__m512d; 4] =
                                    std::array::from_fn(|a| _mm512_loadu_pd(lp[a].add(r)));
                                for j in 0..J {
                                    let mut x = _mm512_loadu_pd(xs[j].add(r));
                                    for a in 0..4 {
                                        x = _mm512_fnmadd_pd(l[a], cw[j][a], x);
                                    }
                                    _mm512_storeu_pd(xs[j].add(r), x);
                                }
                                r += 8;
                            }
                        }
                        while r < r4 {
                            let l: [__m256d; 4] =
                                std::array::from_fn(|a| _mm256_loadu_pd(lp[a].add(r)));
                            for j in 0..J {
                                let mut x = _mm256_loadu_pd(xs[j].add(r));
                                for a in 0..4 {
                                    // c = 0 for the padding columns a ≥ q (their pointers repeat a
                                    // real column): adds −0·l, exact
                                    x = _mm256_fnmadd_pd(l[a], cv[j][a], x);
                                }
                                _mm256_storeu_pd(xs[j].add(r), x);
                            }
                            r += 4;
                        }
                        while r < r1 {
                            for j in 0..J {
                                let mut x = *xs[j].add(r);
                                for a in 0..q {
                                    x = (-*lp[a].add(r)).mul_add(c[j][a], x);
                                }
                                *xs[j].add(r) = x;
                            }
                            r += 1;
                        }
                    }
                }

                /// See [`super::update`].
                ///
                /// # Safety
                /// AVX2 and FMA; the lengths asserted by [`super::update`].
                #[target_feature(enable = $features)]
                pub(super) unsafe fn update(
                    l: &[&[f64]],
                    coef: &[f64],
                    k: usize,
                    w: &mut [f64],
                    ld: usize,
                    s: usize,
                ) {
                    let m = l[0].len();
                    let q = l.len();
                    let lp: [*const f64; 4] = std::array::from_fn(|a| l[a.min(q - 1)].as_ptr());
                    let c = |j: usize| -> [f64; 4] {
                        std::array::from_fn(|a| if a < q { coef[a * k + j] } else { 0.0 })
                    };
                    let wp = w.as_mut_ptr();
                    for r0 in (0..m).step_by(ROWS) {
                        let r1 = (r0 + ROWS).min(m);
                        let mut j = 0;
                        // SAFETY: rows r0..r1 < m of every column; j·ld + s + r < w.len() (asserted
                        // by the caller).
                        unsafe {
                            while j + 2 <= k {
                                let xs = [wp.add(j * ld + s), wp.add((j + 1) * ld + s)];
                                update_rows::<2>(&lp, q, &[c(j), c(j + 1)], xs, r0, r1);
                                j += 2;
                            }
                            if j < k {
                                update_rows::<1>(&lp, q, &[c(j)], [wp.add(j * ld + s)], r0, r1);
                            }
                        }
                    }
                }

                /// `d[a][j] += Σ_r l_a[r] t_j[r]` for `J` right-hand sides `t_j`, rows `r0..r1`.
                ///
                /// # Safety
                /// AVX2 and FMA; `lp[a] + r` and `ts[j] + r` valid for `r < r1`.
                #[target_feature(enable = $features)]
                #[inline]
                unsafe fn dots_rows<const J: usize>(
                    lp: &[*const f64; 4],
                    ts: [*const f64; J],
                    r0: usize,
                    r1: usize,
                ) -> [[f64; 4]; J] {
                    let r4 = r0 + (r1 - r0) / 4 * 4;
                    let mut acc = [[_mm256_setzero_pd(); 4]; J];
                    let mut out = [[0.0f64; 4]; J];
                    // SAFETY: the caller guarantees the ranges.
                    unsafe {
                        let mut r = r0;
                        if $wide {
                            let r8 = r0 + (r1 - r0) / 8 * 8;
                            let mut wide = [[_mm512_setzero_pd(); 4]; J];
                            while r < r8 {
                                let l: [__m512d; 4] =
                                    std::array::from_fn(|a| _mm512_loadu_pd(lp[a].add(r)));
                                for j in 0..J {
                                    let t = _mm512_loadu_pd(ts[j].add(r));
                                    for a in 0..4 {
                                        wide[j][a] = _mm512_fmadd_pd(l[a], t, wide[j][a]);
                                    }
                                }
                                r += 8;
                            }
                            // fold the two 256-bit halves into the narrow accumulators
                            for j in 0..J {
                                for a in 0..4 {
                                    let lo = _mm512_castpd512_pd256(wide[j][a]);
                                    let hi = _mm512_extractf64x4_pd::<1>(wide[j][a]);
                                    acc[j][a] = _mm256_add_pd(lo, hi);
                                }
                            }
                        }
                        while r < r4 {
                            let l: [__m256d; 4] =
                                std::array::from_fn(|a| _mm256_loadu_pd(lp[a].add(r)));
                            for j in 0..J {
                                let t = _mm256_loadu_pd(ts[j].add(r));
                                for a in 0..4 {
                                    acc[j][a] = _mm256_fmadd_pd(l[a], t, acc[j][a]);
                                }
                            }
                            r += 4;
                        }
                        for j in 0..J {
                            for a in 0..4 {
                                let mut lanes = [0.0f64; 4];
                                _mm256_storeu_pd(lanes.as_mut_ptr(), acc[j][a]);
                                let mut sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
                                for rr in r4..r1 {
                                    sum = (*lp[a].add(rr)).mul_add(*ts[j].add(rr), sum);
                                }
                                out[j][a] = sum;
                            }
                        }
                    }
                    out
                }

                /// See [`super::update_cols`].
                ///
                /// # Safety
                /// AVX2 and FMA; the lengths asserted by [`super::update_cols`].
                #[target_feature(enable = $features)]
                pub(super) unsafe fn update_cols(l: &[&[f64]], coef: &[f64], x: &mut [&mut [f64]]) {
                    let m = l[0].len();
                    let q = l.len();
                    let k = x.len();
                    let lp: [*const f64; 4] = std::array::from_fn(|a| l[a.min(q - 1)].as_ptr());
                    let c = |j: usize| -> [f64; 4] {
                        std::array::from_fn(|a| if a < q { coef[a * k + j] } else { 0.0 })
                    };
                    let xp: Vec<*mut f64> = x.iter_mut().map(|c| c.as_mut_ptr()).collect();
                    for r0 in (0..m).step_by(ROWS) {
                        let r1 = (r0 + ROWS).min(m);
                        let mut j = 0;
                        // SAFETY: rows r0..r1 < m of every column (asserted by the caller).
                        unsafe {
                            while j + 2 <= k {
                                update_rows::<2>(
                                    &lp,
                                    q,
                                    &[c(j), c(j + 1)],
                                    [xp[j], xp[j + 1]],
                                    r0,
                                    r1,
                                );
                                j += 2;
                            }
                            if j < k {
                                update_rows::<1>(&lp, q, &[c(j)], [xp[j]], r0, r1);
                            }
                        }
                    }
                }

                /// See [`super::dots_cols`].
                ///
                /// # Safety
                /// AVX2 and FMA; the lengths asserted by [`super::dots_cols`].
                #[target_feature(enable = $features)]
                pub(super) unsafe fn dots_cols(l: &[&[f64]], t: &[&[f64]], d: &mut [f64]) {
                    let m = l[0].len();
                    let q = l.len();
                    let k = t.len();
                    let lp: [*const f64; 4] = std::array::from_fn(|a| l[a.min(q - 1)].as_ptr());
                    for r0 in (0..m).step_by(ROWS) {
                        let r1 = (r0 + ROWS).min(m);
                        let mut j = 0;
                        // SAFETY: as in `update_cols`.
                        unsafe {
                            while j + 2 <= k {
                                let o =
                                    dots_rows::<2>(&lp, [t[j].as_ptr(), t[j + 1].as_ptr()], r0, r1);
                                for (jj, oj) in o.iter().enumerate() {
                                    for a in 0..q {
                                        d[a * k + j + jj] += oj[a];
                                    }
                                }
                                j += 2;
                            }
                            if j < k {
                                let o = dots_rows::<1>(&lp, [t[j].as_ptr()], r0, r1);
                                for a in 0..q {
                                    d[a * k + j] += o[0][a];
                                }
                            }
                        }
                    }
                }

                /// See [`super::dots`].
                ///
                /// # Safety
                /// AVX2 and FMA; the lengths asserted by [`super::dots`].
                #[target_feature(enable = $features)]
                pub(super) unsafe fn dots(
                    l: &[&[f64]],
                    w: &[f64],
                    ld: usize,
                    k: usize,
                    s: usize,
                    d: &mut [f64],
                ) {
                    let m = l[0].len();
                    let q = l.len();
                    let lp: [*const f64; 4] = std::array::from_fn(|a| l[a.min(q - 1)].as_ptr());
                    let wp = w.as_ptr();
                    for r0 in (0..m).step_by(ROWS) {
                        let r1 = (r0 + ROWS).min(m);
                        let mut j = 0;
                        // SAFETY: as in `update`.
                        unsafe {
                            while j + 2 <= k {
                                let ts = [wp.add(j * ld + s), wp.add((j + 1) * ld + s)];
                                let o = dots_rows::<2>(&lp, ts, r0, r1);
                                for (jj, oj) in o.iter().enumerate() {
                                    for a in 0..q {
                                        d[a * k + j + jj] += oj[a];
                                    }
                                }
                                j += 2;
                            }
                            if j < k {
                                let o = dots_rows::<1>(&lp, [wp.add(j * ld + s)], r0, r1);
                                for a in 0..q {
                                    d[a * k + j] += o[0][a];
                                }
                            }
                        }
                    }
                }
            }
        };
    }

    #[cfg(target_arch = "x86_64")]
    simd_kernels!(avx2, "avx2,fma", false);
    #[cfg(target_arch = "x86_64")]
    simd_kernels!(avx512, "avx2,fma,avx512f", true);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense lower triangle described by the panels.
    fn dense(p: &Panels<'_>, n: usize) -> Vec<Vec<f64>> {
        let mut l = vec![vec![0.0; n]; n];
        for sn in 0..p.begin.len() {
            let pan = p.panel(sn);
            for c in 0..pan.nc {
                let col = pan.col(c, 0);
                for r in c..pan.nc {
                    l[pan.first + r][pan.first + c] = col[r];
                }
                for (q, &r) in pan.pattern.iter().enumerate() {
                    l[r][pan.first + c] = col[pan.nc + q];
                }
            }
        }
        l
    }

    /// Forward and backward passes against dense substitution, for supernodes `(begin, end,
    /// pattern)` over `n` columns, with `k` right-hand sides and two padding rows.
    fn check(sn: &[(usize, usize, Vec<usize>)], n: usize, ks: &[usize]) {
        let begin: Vec<usize> = sn.iter().map(|s| s.0).collect();
        let end: Vec<usize> = sn.iter().map(|s| s.1).collect();
        let n_pattern: Vec<usize> = sn.iter().map(|s| s.2.len()).collect();
        let rows: Vec<usize> = sn.iter().flat_map(|s| s.2.clone()).collect();
        let mut row_ptr = vec![0];
        let mut val_ptr = vec![0];
        for s in 0..sn.len() {
            let nc = end[s] - begin[s];
            row_ptr.push(row_ptr[s] + n_pattern[s]);
            val_ptr.push(val_ptr[s] + nc * (nc + n_pattern[s]));
        }
        // diagonally dominant enough that the substitutions stay well scaled
        let mut values: Vec<f64> = (0..val_ptr[sn.len()])
            .map(|i| 0.05 + ((i * 37 % 11) as f64) * 0.01)
            .collect();
        for s in 0..sn.len() {
            let nc = end[s] - begin[s];
            let nr = nc + n_pattern[s];
            for c in 0..nc {
                values[val_ptr[s] + c * nr + c] = 1.5 + 0.1 * c as f64;
            }
        }
        let p = Panels {
            begin: &begin,
            end: &end,
            row_ptr: &row_ptr,
            val_ptr: &val_ptr[..sn.len()],
            n_pattern: &n_pattern,
            rows: &rows,
            values: &values,
        };
        let l = dense(&p, n);
        let last = *begin.last().expect("a supernode");
        for unit in [false, true] {
            let diag = |i: usize| if unit { 1.0 } else { l[i][i] };
            // unpadded rows (`ld = k`) and rows padded to 8 (zero lanes that must stay zero)
            let strides = ks
                .iter()
                .flat_map(|&k| [(k, k)].into_iter().chain((k < 8).then_some((k, 8))));
            for (k, ld) in strides {
                let nrows = n + 2; // padding rows must stay untouched
                let b0: Vec<f64> = (0..nrows * ld)
                    .map(|i| {
                        if i % ld < k {
                            ((i * 13 % 7) as f64) - 3.0
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let mut y_ref = b0.clone();
                let mut x_ref = b0.clone();
                for j in 0..k {
                    let mut y: Vec<f64> = (0..n).map(|i| b0[i * ld + j]).collect();
                    for i in 0..n {
                        let s: f64 = (0..i).map(|c| l[i][c] * y[c]).sum();
                        y[i] = (y[i] - s) / diag(i);
                    }
                    let mut x = y.clone();
                    for i in (0..n).rev() {
                        let s: f64 = (i + 1..n).map(|r| l[r][i] * x[r]).sum();
                        x[i] = (x[i] - s) / diag(i);
                    }
                    for i in 0..n {
                        y_ref[i * ld + j] = y[i];
                        x_ref[i * ld + j] = x[i];
                    }
                }
                let close = |a: f64, e: f64| (a - e).abs() <= 1e-11 * e.abs().max(1.0);
                // the row kernels work for any k ≤ 8, though `takes` gives them k ≥ 3 only
                for by_rows in [false, rows::available() && k <= rows::MAX_RHS] {
                    if ld != k && !by_rows {
                        continue; // padded rows come with the row kernels only
                    }
                    let mut x = b0.clone();
                    let mut work = Vec::new();
                    let mut blk = Block { x: &mut x, k, ld };
                    forward_on(&p, n, unit, &mut blk, &mut work, by_rows);
                    for (a, e) in x.iter().zip(&y_ref) {
                        assert!(
                            close(*a, *e),
                            "forward k {k} ld {ld} rows {by_rows}: {a} vs {e}"
                        );
                    }
                    let mut blk = Block { x: &mut x, k, ld };
                    backward_on(&p, n, unit, &mut blk, &mut work, by_rows);
                    for (a, e) in x.iter().zip(&x_ref) {
                        assert!(
                            close(*a, *e),
                            "backward k {k} ld {ld} rows {by_rows}: {a} vs {e}"
                        );
                    }
                    // a limit at the last supernode leaves its rows to the caller in the
                    // forward pass (the split halves stop at their separator)
                    let mut x = b0.clone();
                    let mut blk = Block { x: &mut x, k, ld };
                    forward_on(&p, last, unit, &mut blk, &mut work, by_rows);
                    for i in 0..last * ld {
                        assert!(close(x[i], y_ref[i]), "limited forward k {k} ld {ld}");
                    }
                }
            }
        }
    }

    #[test]
    fn simd_kernels_agree_with_the_portable_ones() {
        let isas = kernel::Isa::available();
        eprintln!("instruction sets tested: {isas:?}");
        for isa in isas {
            kernels_agree_with_the_portable_ones(isa);
        }
    }

    fn kernels_agree_with_the_portable_ones(isa: kernel::Isa) {
        // row counts with remainders after the 8-row and 4-row loops and over 256-row blocks
        for (m, q, k) in [
            (1, 1, 1),
            (7, 2, 3),
            (13, 4, 2),
            (300, 4, 6),
            (517, 3, 5),
            (1031, 4, 13),
        ] {
            let cols: Vec<Vec<f64>> = (0..q)
                .map(|a| {
                    (0..m)
                        .map(|r| ((r * 7 + a * 3) % 19) as f64 * 0.1 - 0.9)
                        .collect()
                })
                .collect();
            let l: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
            let coef: Vec<f64> = (0..q * k).map(|i| (i % 5) as f64 * 0.3 - 0.6).collect();
            let (ld, s) = (m + 3, 2);
            let w0: Vec<f64> = (0..k * ld).map(|i| (i % 11) as f64 - 5.0).collect();
            let (mut w1, mut w2) = (w0.clone(), w0.clone());
            kernel::update_on(isa, &l, &coef, k, &mut w1, ld, s);
            kernel::update_portable(&l, &coef, k, &mut w2, ld, s);
            for (a, b) in w1.iter().zip(&w2) {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "{isa:?}: update {a} vs {b}"
                );
            }
            // rows outside s..s+m are untouched
            for j in 0..k {
                assert_eq!(w1[j * ld..j * ld + s], w0[j * ld..j * ld + s]);
            }
            let (mut d1, mut d2) = (vec![0.5; q * k], vec![0.5; q * k]);
            kernel::dots_on(isa, &l, &w0, ld, k, s, &mut d1);
            kernel::dots_portable(&l, &w0, ld, k, s, &mut d2);
            for (a, b) in d1.iter().zip(&d2) {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "{isa:?}: dots {a} vs {b}"
                );
            }
            assert!(d2.iter().any(|&x| x != 0.5), "the dots did something");
            // the column-slice forms of the tall products, on the rows s..s+m
            let lc: Vec<&[f64]> = l.to_vec();
            let (mut c1, mut c2) = (w0.clone(), w0.clone());
            {
                let mut x1: Vec<&mut [f64]> =
                    c1.chunks_exact_mut(ld).map(|c| &mut c[s..s + m]).collect();
                let mut x2: Vec<&mut [f64]> =
                    c2.chunks_exact_mut(ld).map(|c| &mut c[s..s + m]).collect();
                kernel::update_cols_on(isa, &lc, &coef, &mut x1);
                kernel::update_cols_portable(&lc, &coef, &mut x2);
            }
            for ((a, b), c) in c1.iter().zip(&c2).zip(&w1) {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "update_cols {a} vs {b}"
                );
                assert!(
                    (a - c).abs() <= 1e-12 * c.abs().max(1.0),
                    "update_cols vs update"
                );
            }
            let t: Vec<&[f64]> = w0.chunks_exact(ld).map(|c| &c[s..s + m]).collect();
            let (mut e1, mut e2) = (vec![0.5; q * k], vec![0.5; q * k]);
            kernel::dots_cols_on(isa, &lc, &t, &mut e1);
            kernel::dots_cols_portable(&lc, &t, &mut e2);
            for ((a, b), c) in e1.iter().zip(&e2).zip(&d1) {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "dots_cols {a} vs {b}"
                );
                assert!(
                    (a - c).abs() <= 1e-12 * c.abs().max(1.0),
                    "dots_cols vs dots"
                );
            }
        }
    }

    #[test]
    fn small_supernodes_match_dense_substitution() {
        // {0,1} → rows {4, 6}; {2,3} → rows {4, 5}; {4,5,6} the root
        let sn = [(0, 2, vec![4, 6]), (2, 4, vec![4, 5]), (4, 7, vec![])];
        check(&sn, 7, &[1, 3, 6]);
    }

    #[test]
    fn wide_supernodes_and_many_right_hand_sides_match_dense_substitution() {
        // panels of 6, 17 and 23 columns (odd widths: kernel remainders in rows and columns;
        // more than 12 right-hand sides: faer's dense path for the wide ones)
        let sn = [
            (0, 6, vec![6, 9, 23, 41, 45]),
            (6, 23, (23..30).chain([40, 44, 45]).collect()),
            (23, 46, vec![]),
        ];
        check(&sn, 46, &[1, 2, 5, 6, 12, 13, 20]);
    }

    /// A pattern row outside the block ends in a panic, not in a write past it (the row
    /// kernels check each pattern row as they read it).
    #[test]
    fn row_kernels_refuse_a_pattern_row_outside_the_block() {
        if !rows::takes(6) {
            return; // no AVX-512F here: the column kernels index safely
        }
        // one supernode of 2 columns whose pattern names row 9 of a 4-row block
        let (begin, end, n_pattern, row_ptr, val_ptr) = ([0], [2], [1], [0, 1], [0]);
        let (pattern, values) = ([9usize], [2.0, 0.1, 0.2, 0.0, 2.0, 0.3]);
        let p = Panels {
            begin: &begin,
            end: &end,
            row_ptr: &row_ptr,
            val_ptr: &val_ptr,
            n_pattern: &n_pattern,
            rows: &pattern,
            values: &values,
        };
        for forward_pass in [true, false] {
            let mut x = vec![1.0; 4 * 8];
            let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut b = Block {
                    x: &mut x,
                    k: 6,
                    ld: 8,
                };
                if forward_pass {
                    rows::forward(&p.panel(0), false, &mut b);
                } else {
                    rows::backward(&p.panel(0), false, &mut b);
                }
            }));
            assert!(caught.is_err(), "forward {forward_pass}: no panic");
        }
    }

    #[test]
    fn panels_wider_than_the_row_kernels_stack_match_dense_substitution() {
        // a 70-column panel (its top rows on the heap in the row kernels) above a root of 9;
        // 7 and 8 right-hand sides fill the register but for one lane, or exactly
        let sn = [(0, 70, (70..79).collect()), (70, 79, vec![])];
        check(&sn, 79, &[3, 7, 8, 9]);
    }
}
