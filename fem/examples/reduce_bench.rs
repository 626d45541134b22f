//! Phase timing of the Craig–Bampton reduction of a bundled cabinet (the sections, material
//! and interface masses of `meshes/cabinet*.toml`, feet clamped, the four node interface
//! points, 20 fixed-interface modes).
//!
//! `cargo run --release -p fem --example reduce_bench -- MESH [--gasket] [--modes N]
//! [--ordering metis|nd|node|amd|identity] [--block B] [--basis COLS] [--tol T] [--residual R] [--rayon]
//! [--no-stress]`
use std::time::Instant;

use fem::constraint::Fix;
use fem::eigen::Ordering;
use fem::element::{Material, PointMass, ShellSection};
use fem::io::msh::read_msh;
use fem::model::ShellModelBuilder;
use fem::reduce::{InterfacePoint, MeshSource, ModeSelection, ReduceOptions, reduce};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args[0].starts_with("--") {
        eprintln!(
            "usage: reduce_bench MESH [options]; see the doc comment at the top of fem/examples/reduce_bench.rs"
        );
        std::process::exit(2);
    }
    let mut opts = ReduceOptions::default();
    let mut gasket = false;
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--gasket" => gasket = true,
            "--no-stress" => opts.stress_modes = false,
            "--rayon" => opts.eigen.par = fem::faer::Par::rayon(0),
            "--modes" => {
                opts.modes = ModeSelection::Count(args[i + 1].parse().expect("modes"));
                i += 1;
            }
            "--tol" => {
                opts.eigen.tolerance = args[i + 1].parse().expect("tol");
                i += 1;
            }
            "--residual" => {
                opts.eigen.residual_target = args[i + 1].parse().expect("residual");
                i += 1;
            }
            "--basis" => {
                opts.eigen.max_basis = Some(args[i + 1].parse().expect("basis"));
                i += 1;
            }
            "--block" => {
                opts.eigen.block_size = args[i + 1].parse().expect("block");
                i += 1;
            }
            "--ordering" => {
                opts.eigen.ordering = args[i + 1].parse::<Ordering>().expect("--ordering");
                i += 1;
            }
            a => panic!("unknown argument {a}"),
        }
        i += 1;
    }
    let t0 = Instant::now();
    let bytes = std::fs::read(&args[0]).expect("mesh");
    let (mesh, _) = read_msh(&args[0]).expect("mesh");
    let steel = Material::steel_reference();
    let sec = |t: f64| ShellSection::new(t, steel);
    let mass = PointMass::diagonal(1e-6, [1e-6; 3]).expect("mass");
    let groups = [
        "spring_top_left",
        "spring_top_right",
        "damper_bottom_left",
        "damper_bottom_right",
    ];
    let mut b = ShellModelBuilder::new(mesh, sec(0.7e-3))
        .section("front", sec(0.8e-3))
        .section("door_ring", sec(1.0e-3))
        .section("base_frame", sec(1.5e-3))
        .section("base_cross", sec(1.5e-3))
        .section("top_frame", sec(1.2e-3))
        .section("rear_flange", sec(1.2e-3));
    for g in groups {
        b = b.point_mass(g, mass);
    }
    let model = b.build().expect("model");
    opts.interface = groups.iter().map(|g| InterfacePoint::node(g)).collect();
    if gasket {
        opts.interface
            .push(InterfacePoint::spider("gasket", [0.27, 0.48, 0.0], 0.17));
    }
    opts.ground = vec![Fix::parse("feet").expect("fix")];
    let read_s = t0.elapsed().as_secs_f64();
    let (body, info) =
        reduce(&model, &opts, MeshSource::from_bytes(&args[0], &bytes)).expect("reduce");
    let e = &info.eigen;
    let c = &info.craig_bampton;
    println!(
        "read+model {read_s:.2} s | reduce {:.2} s: system {:.2}, CB {:.2} (split {:.2}, symbolic {:.2}, \
         factor {:.2}, constraint solve {:.2}, fixed modes {:.2} [factor {:.2} x{}, iteration {:.2}: \
         solve {:.2} ({} rhs), orth {:.2}, ritz {:.2}; restarts {}], projection {:.2}), recovery {:.2} \
         (shapes {:.2}, stress {:.2}, mass {:.2})",
        info.total_s,
        info.system_s,
        info.craig_bampton_s,
        c.split_s,
        c.symbolic_s,
        c.factor_s,
        c.constraint_solve_s,
        c.fixed_modes_s,
        e.factorization_time.as_secs_f64(),
        e.factorizations,
        e.iteration_time.as_secs_f64(),
        e.solve_time.as_secs_f64(),
        e.solves,
        e.orthogonalization_time.as_secs_f64(),
        e.ritz_time.as_secs_f64(),
        e.restarts,
        c.projection_s,
        info.recovery_s,
        info.shapes_s,
        info.stress_s,
        info.mass_properties_s,
    );
    println!(
        "{} DOFs, nnz(L) {:.2} M, {:.2e} flop per factorisation, {} modes, first {:.4} Hz, mass {:.4} kg",
        info.n_dofs,
        e.nnz_l as f64 * 1e-6,
        e.factor_flops,
        body.modes.len(),
        body.modes[0].frequency_hz,
        body.mass_properties.mass
    );
}
