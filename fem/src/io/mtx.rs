//! Matrix Market coordinate files (NIST "The Matrix Market Exchange Formats", Boisvert,
//! Pozo & Remington 1996) for K and M, readable by `scipy.io.mmread`, MATLAB and Octave.
//! Symmetric matrices are written as `symmetric` with their lower triangle, 1-based.

use std::io::Write;

use faer::sparse::SparseColMatRef;

/// Write a symmetric matrix given by its lower triangle (entries with row ≥ col; any
/// upper entries are ignored) as `%%MatrixMarket matrix coordinate real symmetric`.
/// `comment` lines are written after the header, each prefixed with `%`.
///
/// # Errors
/// The errors of `out`.
pub fn write_symmetric_lower<W: Write>(
    a: SparseColMatRef<'_, usize, f64>,
    comment: &str,
    mut out: W,
) -> std::io::Result<()> {
    let nnz: usize = (0..a.ncols())
        .map(|j| a.row_idx_of_col_raw(j).iter().filter(|&&i| i >= j).count())
        .sum();
    writeln!(out, "%%MatrixMarket matrix coordinate real symmetric")?;
    for line in comment.lines() {
        writeln!(out, "% {line}")?;
    }
    writeln!(out, "{} {} {}", a.nrows(), a.ncols(), nnz)?;
    for j in 0..a.ncols() {
        let rows = a.row_idx_of_col_raw(j);
        let vals = a.val_of_col(j);
        for (&i, &v) in rows.iter().zip(vals) {
            if i >= j {
                // `{:e}` round-trips f64 exactly in Rust.
                writeln!(out, "{} {} {:e}", i + 1, j + 1, v)?;
            }
        }
    }
    Ok(())
}
