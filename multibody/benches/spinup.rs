//! Spin-up 0 → 1200 rpm over 150 s of simulated time: a tub on two springs hung from a
//! 30-mode synthetic flexible cabinet, two dampers to the floor, drum with a 0.3 kg
//! unbalance at 235 mm. Target (issue 5): ≤ 1.5 s on one core. Also the 2000-point
//! frequency response of the same system (target < 20 ms).
use criterion::{Criterion, criterion_group, criterion_main};
use multibody::*;
use std::hint::black_box;

#[path = "support/machine.rs"]
mod support;
use support::machine;

fn spinup(c: &mut Criterion) {
    let (model, com, _) = machine(30);
    let eq = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions {
            drum: DrumMode::Parked { angle: 0.0 },
            ..Default::default()
        },
    )
    .unwrap();
    let grid: Vec<f64> = (0..=15000).map(|i| i as f64 * 0.01).collect();
    let channels = [Channel::marker(com, Dof::Uy), Channel::marker(com, Dof::Uz)];
    let opts = GeneralizedAlpha {
        step: StepControl::from_frequency(20.0, 25.0),
        displacement_tol: 1e-9,
        ..Default::default()
    };
    let mut group = c.benchmark_group("spinup");
    group.sample_size(10);
    group.bench_function("tub+30 modes, 0-1200 rpm in 150 s", |b| {
        b.iter(|| {
            black_box(
                simulate(&model, &eq.state, &grid, &channels, &opts)
                    .unwrap()
                    .stats,
            )
        })
    });
    group.finish();
    let lin = linearize(&model, &eq.state.config, &LinearizeOptions::default());
    let solver = FrfSolver::new(&model, &lin, &channels, &FrfOptions::default()).unwrap();
    let f: Vec<f64> = (0..2000)
        .map(|i| 0.01 * (2000.0f64).powf(i as f64 / 1999.0))
        .collect();
    c.bench_function("frf 2000 points, tub+30 modes", |b| {
        b.iter(|| black_box(solver.solve(&f).unwrap()))
    });
    c.bench_function(
        "frf setup (linearise, modes, output rows) + 2000 points",
        |b| {
            b.iter(|| {
                let lin = linearize(&model, &eq.state.config, &LinearizeOptions::default());
                let solver =
                    FrfSolver::new(&model, &lin, &channels, &FrfOptions::default()).unwrap();
                black_box(solver.solve(&f).unwrap())
            })
        },
    );
}

criterion_group!(benches, spinup);
criterion_main!(benches);
