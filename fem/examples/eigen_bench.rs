//! A/B timing of the sparse eigen-solver on a mesh (reference steel, 0.7 mm).
//!
//! `cargo run --release -p fem --example eigen_bench -- MESH [--fix GROUP] [--ordering amd|node]
//! [--block B] [--rayon] [--modes N]`
use std::time::Instant;

use fem::constraint::Fix;
use fem::eigen::{EigenParams, Ordering, solve_sparse};
use fem::element::{MassKind, Material, ShellSection};
use fem::io::msh::read_msh;
use fem::model::ShellModelBuilder;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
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
                params.ordering = match args[i + 1].as_str() {
                    "amd" => Ordering::Amd,
                    _ => Ordering::SupervariableAmd,
                };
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
            "--modes" => {
                params.n_modes = args[i + 1].parse().expect("modes");
                i += 1;
            }
            "--factor-only" => {}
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
    if args.iter().any(|a| a == "--factor-only") {
        use fem::eigen::{FactorKind, ShiftedSymbolic};
        let (k, m) = (sys.k.as_ref(), sys.m.as_ref());
        let t = Instant::now();
        let sym = ShiftedSymbolic::new(k, m, &params.ordering).expect("symbolic");
        println!(
            "symbolic {:.3} s, nnz(L) {}",
            t.elapsed().as_secs_f64(),
            sym.nnz_l()
        );
        for (sigma, kind) in [
            (0.0, FactorKind::Llt),
            (1.006e4, FactorKind::Lblt),
            (1.006e4, FactorKind::Ldlt),
        ] {
            let t = Instant::now();
            let f = sym.factor(k, m, sigma, kind, 1e-13, params.par);
            println!(
                "{kind:?} at {sigma}: {:.3} s, inertia {:?}",
                t.elapsed().as_secs_f64(),
                f.map(|f| f.inertia())
            );
        }
        return;
    }
    let t1 = Instant::now();
    let sol = solve_sparse(sys.k.as_ref(), sys.m.as_ref(), &params).expect("solve");
    let t_sol = t1.elapsed();
    let f = &sol.info;
    println!(
        "n {} rigid {} f {:.4?}\nnnz(L) {} flops {:.3e} factorizations {} solves {} restarts {}",
        sys.k.nrows(),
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
