//! Timing of `fem::eigen::solve_sparse` on a synthetic problem with shell-like sparsity:
//! an `nc × nc` grid of 4-node cells, 6 DOFs per node (9-node stencil, like a quad shell mesh).
//! Element matrices: `K_e = s_e (L_q ⊗ S)`, `M_e = s_e (M_q ⊗ D)` with the bilinear quad Laplacian
//! `L_q`, its consistent mass `M_q`, a fixed SPD 6×6 coupling `S`, `D = diag(1,1,1,r,r,r)` and a
//! seeded random factor `s_e ∈ [0.5, 1.5]`. `clamped`: one edge grounded; `free`: free–free
//! (6 rigid-body modes).
//!
//! Run: `cargo run -p fem --release --example eigen_perf -- [nc=192] [seq|rayon] [clamped|free] [modes=6] [block=6] [max_basis]`

use std::time::Instant;

use faer::Par;
use faer::sparse::{SparseColMat, Triplet};
use fem::eigen::{EigenParams, ShiftedSymbolic, solve_sparse_with_symbolic};

#[allow(clippy::needless_range_loop)]
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let nc: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(192);
    let par = if args.get(2).map(|s| s.as_str()) == Some("rayon") {
        Par::rayon(0)
    } else {
        Par::Seq
    };
    let free = args.get(3).map(|s| s.as_str()) == Some("free");
    let modes: usize = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(6);
    let block: usize = args.get(5).map(|s| s.parse().unwrap()).unwrap_or(6);
    let max_basis: Option<usize> = args.get(6).map(|s| s.parse().unwrap());
    faer::set_global_parallelism(par);

    let nn = nc + 1;
    let n = 6 * nn * nn;
    let t0 = Instant::now();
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
    let mut s6 = [[0.0f64; 6]; 6];
    for (a, row) in s6.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = if a == b {
                2.0
            } else {
                0.3 / (1.0 + (a as f64 - b as f64).abs())
            };
        }
    }
    let d6 = [1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3];
    let mut seed = 0x1234_5678_u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tk = Vec::with_capacity(nc * nc * 300);
    let mut tm = Vec::with_capacity(nc * nc * 100);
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
                            if i < j {
                                continue;
                            }
                            let kv = se * lq[a][b] / 6.0 * s6[p][q];
                            if kv != 0.0 {
                                tk.push(Triplet::new(i, j, kv));
                            }
                            if p == q {
                                tm.push(Triplet::new(i, j, se * mq[a][b] / 36.0 * d6[p]));
                            }
                        }
                    }
                }
            }
        }
    }
    if !free {
        for x in 0..nn {
            for p in 0..6 {
                tk.push(Triplet::new(6 * x + p, 6 * x + p, 1.0));
            }
        }
    }
    let k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tk).unwrap();
    let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tm).unwrap();
    let t_asm = t0.elapsed();
    drop(tk);
    drop(tm);

    let params = EigenParams {
        n_modes: modes,
        block_size: block,
        par,
        max_basis,
        tolerance: std::env::var("EIG_TOL")
            .map(|s| s.parse().unwrap())
            .unwrap_or(1e-8),
        ..Default::default()
    };
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &params.ordering).unwrap();
    let t1 = Instant::now();
    let sol = solve_sparse_with_symbolic(&sym, k.as_ref(), m.as_ref(), &params).unwrap();
    let t_solve = t1.elapsed();
    let i = &sol.info;
    println!(
        "n = {n} DOFs ({nn}x{nn} nodes, {} cells), nnz(K lower) = {}, {} , par = {par:?}, modes = {modes}, block = {block}",
        nc * nc,
        k.compute_nnz(),
        if free { "free-free" } else { "clamped edge" }
    );
    println!(
        "nnz(L) = {} ({:.0} MB), flops(LLt) = {:.3e}, supernodes = {}",
        i.nnz_l,
        i.nnz_l as f64 * 8e-6,
        i.factor_flops,
        sym.n_supernodes()
    );
    let fact = i.factorization_time.as_secs_f64();
    println!(
        "assembly(triplets) {:.3} s | symbolic {:.3} s | numeric factorisations {} in {:.3} s ({:.3} s each, {:.1} GFLOP/s) | iteration {:.3} s (solves {} cols in {:.3} s = {:.4} s/col) | restarts {} | block steps {} | total solve {:.3} s",
        t_asm.as_secs_f64(),
        i.symbolic_time.as_secs_f64(),
        i.factorizations,
        fact,
        fact / i.factorizations as f64,
        i.factor_flops / (fact / i.factorizations as f64) * 1e-9,
        i.iteration_time.as_secs_f64(),
        i.solves,
        i.solve_time.as_secs_f64(),
        i.solve_time.as_secs_f64() / i.solves.max(1) as f64,
        i.restarts,
        i.iterations,
        t_solve.as_secs_f64()
    );
    println!(
        "iteration split: solves {:.3} s, orthogonalisation {:.3} s, Ritz/restart/residuals {:.3} s, matvecs {}",
        i.solve_time.as_secs_f64(),
        i.orthogonalization_time.as_secs_f64(),
        i.ritz_time.as_secs_f64(),
        i.matvecs
    );
    println!(
        "rigid {} | frequencies (Hz) {:?} | max residual {:.2e} | sturm {} at σc = {:.4e}",
        sol.n_rigid,
        sol.frequencies_hz
            .iter()
            .map(|f| format!("{f:.5}"))
            .collect::<Vec<_>>(),
        sol.relative_residuals.iter().copied().fold(0.0, f64::max),
        i.sturm_count,
        i.sturm_shift
    );
}
