//! Reading the bundled cabinet meshes (37k quads) in ASCII and binary MSH 4.1, and the 150k
//! gzip-compressed one. Parsing is timed from bytes in memory (the file read is set up
//! outside the timing), plus one end-to-end `read_msh` from disk.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use drumvib::fem::io::msh::{parse_msh, read_msh};

fn mesh(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("meshes")
        .join(name)
}

fn bench_read(c: &mut Criterion) {
    let mut g = c.benchmark_group("msh_read");
    g.sample_size(20);
    for (label, file) in [
        ("cabinet_37k_ascii", "cabinet_37k.msh"),
        ("cabinet_37k_binary", "cabinet_37k_bin.msh"),
        ("cabinet_2k_ascii", "cabinet_2k.msh"),
    ] {
        let bytes = std::fs::read(mesh(file)).expect("bundled mesh");
        g.bench_function(format!("parse/{label}"), |b| {
            b.iter(|| parse_msh(black_box(&bytes), file).expect("valid mesh"))
        });
    }
    g.bench_function("read_msh/cabinet_37k_ascii", |b| {
        b.iter(|| read_msh(mesh("cabinet_37k.msh")).expect("valid mesh"))
    });
    g.bench_function("read_msh/cabinet_37k_binary", |b| {
        b.iter(|| read_msh(mesh("cabinet_37k_bin.msh")).expect("valid mesh"))
    });
    g.sample_size(10);
    g.bench_function("read_msh/cabinet_150k_ascii_gzip", |b| {
        b.iter(|| read_msh(mesh("cabinet_150k.msh.gz")).expect("valid mesh"))
    });
    g.finish();
}

criterion_group!(benches, bench_read);
criterion_main!(benches);
