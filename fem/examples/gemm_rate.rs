//! This machine's dense matrix-multiply rate, the yardstick for the sparse factorisation's
//! flop rate that `fem modal` prints: `C = A·B` for square `f64` matrices with faer, on one
//! core and on all cores, best of several runs.
//!
//! `cargo run --release -p fem --example gemm_rate [-- N]` (default N = 2000)
use std::time::Instant;

use fem::faer::{Accum, Mat, Par};

fn rate(n: usize, par: Par) -> f64 {
    let a = Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    let b = Mat::<f64>::from_fn(n, n, |i, j| ((i * 5 + j * 11) % 19) as f64 - 9.0);
    let mut c = Mat::<f64>::zeros(n, n);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        fem::faer::linalg::matmul::matmul(
            c.as_mut(),
            Accum::Replace,
            a.as_ref(),
            b.as_ref(),
            1.0,
            par,
        );
        best = best.min(t.elapsed().as_secs_f64());
    }
    2.0 * (n as f64).powi(3) / best * 1e-9
}

fn main() {
    let n = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("N must be a positive integer"))
        .unwrap_or(2000);
    let threads = rayon::current_num_threads();
    println!("dense GEMM {n}×{n} f64 (faer, best of 5)");
    println!("  1 core:    {:6.1} GFLOP/s", rate(n, Par::Seq));
    println!(
        "  {threads} threads: {:6.1} GFLOP/s",
        rate(n, Par::rayon(threads))
    );
}
