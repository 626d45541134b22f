//! Criterion benchmark of the Craig–Bampton reduction of the bundled `cabinet_10k` (9.7k
//! quads, 59k DOFs): the sections, material and Mass21 points of `meshes/cabinet_10k.toml`,
//! feet clamped, the four node interface points, 20 fixed-interface modes, stress modes on.
//! Reading the mesh and building the model stay out of the timing. The phase split of one
//! run: `cargo run --release -p fem --example reduce_bench -- meshes/cabinet_10k.msh`.

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use fem::constraint::Fix;
use fem::element::{Material, PointMass, ShellSection};
use fem::model::{ShellModel, ShellModelBuilder};
use fem::reduce::{InterfacePoint, MeshSource, ModeSelection, ReduceOptions, reduce};

const INTERFACE: [&str; 4] = [
    "spring_top_left",
    "spring_top_right",
    "damper_bottom_left",
    "damper_bottom_right",
];

/// The model `fem reduce meshes/cabinet_10k.msh` builds from the sidecar file.
fn cabinet_10k() -> (ShellModel, Vec<u8>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/cabinet_10k.msh");
    let bytes = std::fs::read(&path).expect("meshes/cabinet_10k.msh");
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_10k.msh").expect("mesh");
    let sec = |t: f64| ShellSection::new(t, Material::steel_reference());
    let mut b = ShellModelBuilder::new(mesh, sec(0.7e-3))
        .section("front", sec(0.8e-3))
        .section("door_ring", sec(1.0e-3))
        .section("base_frame", sec(1.5e-3))
        .section("base_cross", sec(1.5e-3))
        .section("top_frame", sec(1.2e-3))
        .section("rear_flange", sec(1.2e-3));
    let mass = PointMass::diagonal(1e-6, [1e-6; 3]).expect("mass");
    for g in INTERFACE {
        b = b.point_mass(g, mass);
    }
    (b.build().expect("model"), bytes)
}

fn bench_reduce(c: &mut Criterion) {
    let (model, bytes) = cabinet_10k();
    let opts = ReduceOptions {
        interface: INTERFACE.iter().map(|g| InterfacePoint::node(g)).collect(),
        ground: vec![Fix::parse("feet").expect("fix")],
        modes: ModeSelection::Count(20),
        ..Default::default()
    };
    let mut g = c.benchmark_group("reduce");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(40));
    g.bench_function("cabinet_10k, 4 interface points, 20 modes", |b| {
        b.iter(|| {
            reduce(
                &model,
                &opts,
                MeshSource::from_bytes("cabinet_10k.msh", &bytes),
            )
            .expect("reduce")
        })
    });
    g.finish();
}

criterion_group!(benches, bench_reduce);
criterion_main!(benches);
