//! A/B timing of the sparse eigen-solver on a mesh (reference steel, 0.7 mm).
//!
//! `cargo run --release -p fem --example eigen_bench -- MESH [--fix GROUP] [--ordering metis|nd|node|amd|identity]
//! [--block B] [--basis M] [--tol T] [--shift-hz F] [--rayon] [--modes N] [--split] [--factor-only [--no-split] [--solve-only] [--repeat R] [--cols C,...]]`
//!
//! `--factor-only --solve-only` skips the factorisation timings (one `LLᵀ` for the solves);
//! `--cols 6` times only the solves with that many right-hand sides (default 1, 6, 12, 24).
//! `--factor-only` times the symbolic analysis, then each factorisation (LLᵀ at 0, LBLᵀ and
//! LDLᵀ at the Sturm-like shift 1.006e4) and the solves, `R` times each (default 3;
//! medians of wall and process CPU time), with the factorisation split at the top separator
//! (`ShiftedSymbolic::new_with_split`) and without it (`--no-split`: only without; `--split`:
//! only with). Without
//! `--factor-only`, `--split` / `--no-split` force the solver's factor split / unsplit
//! (default: `solve_sparse`'s choice).
use std::time::Instant;

use fem::constraint::Fix;
use fem::eigen::{EigenParams, Ordering, solve_sparse};
use fem::element::{MassKind, Material, ShellSection};
use fem::io::msh::read_msh;
use fem::model::ShellModelBuilder;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args[0].starts_with("--") {
        eprintln!(
            "usage: eigen_bench MESH [options]; see the doc comment at the top of fem/examples/eigen_bench.rs"
        );
        std::process::exit(2);
    }
    let mut fixes = Vec::new();
    let mut params = EigenParams::default();
    let mut free = true;
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--fix" => {
                fixes.push(Fix::parse(&args[i + 1]).expect("fix"));
                free = false;
                i += 1;
            }
            "--ordering" => {
                params.ordering = args[i + 1].parse::<Ordering>().expect("--ordering");
                i += 1;
            }
            "--block" => {
                params.block_size = args[i + 1].parse().expect("block");
                i += 1;
            }
            "--basis" => {
                params.max_basis = Some(args[i + 1].parse().expect("basis"));
                i += 1;
            }
            "--tol" => {
                params.tolerance = args[i + 1].parse().expect("tol");
                i += 1;
            }
            "--modes" => {
                params.n_modes = args[i + 1].parse().expect("modes");
                i += 1;
            }
            "--factor-only" | "--no-split" | "--split" | "--solve-only" => {}
            "--shift-hz" => i += 1,
            "--repeat" | "--cols" => i += 1,
            "--rayon" => params.par = fem::faer::Par::rayon(0),
            a => panic!("unknown argument {a}"),
        }
        i += 1;
    }
    let t0 = Instant::now();
    let (mesh, _) = read_msh(&args[0]).expect("mesh");
    let model =
        ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
            .build()
            .expect("model");
    let sys = fem::modal::assemble_system(&model, &fixes, MassKind::Consistent).expect("assembly");
    let t_asm = t0.elapsed();
    if free {
        let w = 2.0 * std::f64::consts::PI * fem::modal::FREE_FREE_SHIFT_HZ;
        params.shift = Some(-w * w);
    } else {
        params.shift = Some(0.0);
        params.require_definite = true;
    }
    if let Some(f) = args_value("--shift-hz") {
        let w = 2.0 * std::f64::consts::PI * f.parse::<f64>().expect("shift");
        params.shift = Some(w * w);
        params.require_definite = false;
    }
    if args.iter().any(|a| a == "--factor-only") {
        let repeat: usize = args_value("--repeat").map_or(3, |r| r.parse().expect("repeat"));
        let modes: &[bool] = if args.iter().any(|a| a == "--no-split") {
            &[false]
        } else if args.iter().any(|a| a == "--split") {
            &[true]
        } else {
            &[false, true]
        };
        for &split in modes {
            factor_bench(sys.k(), sys.m(), &params, split, repeat);
        }
        return;
    }
    let t1 = Instant::now();
    let force = if args.iter().any(|a| a == "--split") {
        Some(Some(fem::eigen::ShiftedSymbolic::SPLIT_MIN_DOFS))
    } else if args.iter().any(|a| a == "--no-split") {
        Some(None)
    } else {
        None
    };
    let sol = if let Some(split) = force {
        // as solve_sparse, with the factorisation split (or not) at the top separator
        let sym =
            fem::eigen::ShiftedSymbolic::new_with_split(sys.k(), sys.m(), &params.ordering, split)
                .expect("symbolic");
        fem::eigen::solve_sparse_with_symbolic(&sym, sys.k(), sys.m(), &params).expect("solve")
    } else {
        solve_sparse(sys.k(), sys.m(), &params).expect("solve")
    };
    let t_sol = t1.elapsed();
    let f = &sol.info;
    println!(
        "n {} rigid {} f {:.4?}\nnnz(L) {} flops {:.3e} factorizations {} solves {} restarts {}",
        sys.k().nrows(),
        sol.n_rigid,
        sol.elastic_frequencies_hz(),
        f.nnz_l,
        f.factor_flops,
        f.factorizations,
        f.solves,
        f.restarts
    );
    println!(
        "build+assembly {:.3} s | symbolic {:.3} | factor {:.3} | iteration {:.3} (solve {:.3}, orth {:.3}, ritz {:.3}) | solver total {:.3}",
        t_asm.as_secs_f64(),
        f.symbolic_time.as_secs_f64(),
        f.factorization_time.as_secs_f64(),
        f.iteration_time.as_secs_f64(),
        f.solve_time.as_secs_f64(),
        f.orthogonalization_time.as_secs_f64(),
        f.ritz_time.as_secs_f64(),
        t_sol.as_secs_f64()
    );
}

/// Process CPU time (user + system) from `/proc/self/stat`, in seconds (0 if unavailable).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // fields after the parenthesised command name: state is field 3, utime 14, stime 15
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i - 3)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(14) + ticks(15)) / 100.0
}

/// The value after `flag` on the command line, if given.
fn args_value(flag: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    let p = args.iter().position(|a| a == flag)?;
    args.get(p + 1).cloned()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn factor_bench(
    k: fem::faer::sparse::SparseColMatRef<'_, usize, f64>,
    m: fem::faer::sparse::SparseColMatRef<'_, usize, f64>,
    params: &EigenParams,
    split: bool,
    repeat: usize,
) {
    use fem::eigen::{FactorKind, ShiftedSymbolic};
    let t = Instant::now();
    let threshold = split.then_some(0);
    let sym = ShiftedSymbolic::new_with_split(k, m, &params.ordering, threshold).expect("symbolic");
    println!(
        "[{}] symbolic {:.3} s, nnz(L) {}, flops {:.3e}, split {:?}, split flops {:?}",
        if split { "split" } else { "unsplit" },
        t.elapsed().as_secs_f64(),
        sym.nnz_l(),
        sym.flops(),
        sym.split_sizes(),
        sym.split_flops().map(|f| f.map(|x| format!("{x:.3e}")))
    );
    if repeat == 0 {
        return;
    }
    let solve_only = std::env::args().any(|a| a == "--solve-only");
    let kinds: &[(f64, FactorKind)] = if solve_only {
        &[]
    } else {
        &[
            (0.0, FactorKind::Llt),
            (1.006e4, FactorKind::Lblt),
            (1.006e4, FactorKind::Ldlt),
        ]
    };
    for &(sigma, kind) in kinds {
        let (mut wall, mut cpu) = (Vec::new(), Vec::new());
        let mut info = String::new();
        for _ in 0..repeat {
            let (t, c) = (Instant::now(), cpu_seconds());
            let f = sym.factor(k, m, sigma, kind, 1e-13, params.par);
            wall.push(t.elapsed().as_secs_f64());
            cpu.push(cpu_seconds() - c);
            info = format!(
                "{:?}",
                f.as_ref().map(|f| (f.inertia().negative, f.is_split()))
            );
        }
        println!(
            "  {kind:?} at {sigma}: wall {:.3} s (runs {:.3?}), cpu {:.2} s, (negative, split) {info}",
            median(wall.clone()),
            wall,
            median(cpu)
        );
    }
    let f = sym
        .factor(k, m, 0.0, FactorKind::Llt, 1e-13, params.par)
        .expect("factor");
    let n = k.nrows();
    // `--cols 6,8`: only these right-hand-side counts (for profiling one of them)
    let cols_list: Vec<usize> = args_value("--cols").map_or(vec![1, 6, 12, 24], |v| {
        v.split(',').map(|c| c.parse().expect("--cols")).collect()
    });
    for cols in cols_list {
        let b =
            fem::faer::Mat::<f64>::from_fn(n, cols, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
        let (mut wall, mut cpu) = (Vec::new(), Vec::new());
        for _ in 0..repeat.max(5) {
            let mut x = b.clone();
            let (t, c) = (Instant::now(), cpu_seconds());
            f.solve_in_place(x.as_mut(), params.par);
            wall.push(t.elapsed().as_secs_f64());
            cpu.push(cpu_seconds() - c);
        }
        let least = wall.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "  {cols}-column solve: wall {:.1} ms (least {:.1}; {:.1} ms per vector), cpu {:.0} ms",
            1e3 * median(wall.clone()),
            1e3 * least,
            1e3 * median(wall) / cols as f64,
            1e3 * median(cpu)
        );
    }
}
