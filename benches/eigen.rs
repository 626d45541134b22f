//! Criterion benchmarks of the sparse eigen-solver on a synthetic shell-like problem:
//! an `nc × nc` grid of 4-node cells with 6 DOFs per node (9-node stencil), one edge clamped.
//! Symbolic analysis, numeric `LLᵀ`, a 6-column block solve and the full 6-mode solve are timed
//! separately; setup stays out of the timing.

#![allow(clippy::needless_range_loop)]
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use fem::eigen::{EigenParams, FactorKind, Ordering, ShiftedSymbolic, solve_sparse_with_symbolic};
use fem::faer::sparse::{SparseColMat, Triplet};
use fem::faer::{Mat, Par};

type Sp = SparseColMat<usize, f64>;

/// `K_e = s_e (L_q ⊗ S)`, `M_e = s_e (M_q ⊗ D)` per cell: the bilinear quad Laplacian `L_q`
/// and its consistent mass `M_q`, a fixed SPD 6×6 coupling `S`, `D = diag(1,1,1,r,r,r)`, and a
/// seeded random factor `s_e ∈ [0.5, 1.5]`. For timings on the real cabinet use
/// `cargo run --release -p fem --example eigen_bench -- meshes/cabinet_37k.msh --fix feet`.
fn grid6(nc: usize) -> (Sp, Sp) {
    let nn = nc + 1;
    let n = 6 * nn * nn;
    let lq = [
        [4.0, -1.0, -2.0, -1.0],
        [-1.0, 4.0, -1.0, -2.0],
        [-2.0, -1.0, 4.0, -1.0],
        [-1.0, -2.0, -1.0, 4.0],
    ];
    let mq = [
        [4.0, 2.0, 1.0, 2.0],
        [2.0, 4.0, 2.0, 1.0],
        [1.0, 2.0, 4.0, 2.0],
        [2.0, 1.0, 2.0, 4.0],
    ];
    let s6 = |a: usize, b: usize| {
        if a == b {
            2.0
        } else {
            0.3 / (1.0 + (a as f64 - b as f64).abs())
        }
    };
    let d6 = [1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3];
    let mut seed = 0x1234_5678_u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut tk, mut tm) = (Vec::new(), Vec::new());
    for cy in 0..nc {
        for cx in 0..nc {
            let nodes = [
                cy * nn + cx,
                cy * nn + cx + 1,
                (cy + 1) * nn + cx + 1,
                (cy + 1) * nn + cx,
            ];
            let se = 0.5 + rnd();
            for (a, &na) in nodes.iter().enumerate() {
                for (b, &nb) in nodes.iter().enumerate() {
                    for p in 0..6 {
                        for q in 0..6 {
                            let (i, j) = (6 * na + p, 6 * nb + q);
                            if i >= j {
                                tk.push(Triplet::new(i, j, se * lq[a][b] / 6.0 * s6(p, q)));
                                if p == q {
                                    tm.push(Triplet::new(i, j, se * mq[a][b] / 36.0 * d6[p]));
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    for x in 0..nn {
        for p in 0..6 {
            tk.push(Triplet::new(6 * x + p, 6 * x + p, 1.0));
        }
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &tk).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &tm).unwrap(),
    )
}

fn bench_eigen(c: &mut Criterion) {
    let nc = 48; // 14,406 DOFs
    let (k, m) = grid6(nc);
    let n = k.nrows();
    let mut g = c.benchmark_group(format!("eigen_grid6_n{n}"));
    g.sample_size(10);
    g.bench_function("symbolic_amd", |b| {
        b.iter(|| ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap())
    });
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    for (name, par) in [("seq", Par::Seq), ("rayon", Par::rayon(0))] {
        g.bench_function(format!("numeric_llt_{name}"), |b| {
            b.iter(|| {
                sym.factor(k.as_ref(), m.as_ref(), -1.0, FactorKind::Llt, 1e-13, par)
                    .unwrap()
            })
        });
    }
    let f = sym
        .factor(
            k.as_ref(),
            m.as_ref(),
            -1.0,
            FactorKind::Llt,
            1e-13,
            Par::Seq,
        )
        .unwrap();
    g.bench_function("solve_block6", |b| {
        b.iter_batched(
            || Mat::<f64>::from_fn(n, 6, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0),
            |mut x| f.solve_in_place(x.as_mut(), Par::Seq),
            BatchSize::LargeInput,
        )
    });
    let params = EigenParams {
        n_modes: 6,
        ..Default::default()
    };
    g.bench_function("solve_sparse_6_modes", |b| {
        b.iter(|| solve_sparse_with_symbolic(&sym, k.as_ref(), m.as_ref(), &params).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench_eigen);
criterion_main!(benches);
