//! The benchmark's machine (tub, drum, 30-mode synthetic cabinet): a shortened spin-up
//! runs with few Jacobian updates and stays bounded; FRF agrees with direct solves.
#[path = "../benches/support/machine.rs"]
mod support;
use multibody::*;

#[test]
fn short_spinup_runs() {
    let (model, com, _) = support::machine(30);
    let eq = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions {
            drum: DrumMode::Parked { angle: 0.0 },
            ..Default::default()
        },
    )
    .unwrap();
    let grid: Vec<f64> = (0..=1500).map(|i| i as f64 * 0.01).collect();
    let channels = [Channel::marker(com, Dof::Uy), Channel::marker(com, Dof::Uz)];
    let t = std::time::Instant::now();
    let sim = simulate(
        &model,
        &eq.state,
        &grid,
        &channels,
        &GeneralizedAlpha {
            step: StepControl::from_frequency(20.0, 25.0),
            displacement_tol: 1e-9,
            ..Default::default()
        },
    )
    .unwrap();
    eprintln!("15 s of spin-up: {:?}, {:?}", t.elapsed(), sim.stats);
    let ymax = sim.values[0].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let zmax = sim.values[1].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    eprintln!("max |Y| {ymax:.3e} m, max |Z| {zmax:.3e} m");
    assert!(ymax.is_finite() && ymax < 0.05 && zmax < 0.05);
    assert!(sim.stats.jacobian_updates < sim.stats.steps / 10);
}

#[test]
fn machine_frf_modal_equals_direct() {
    let (model, com, el) = support::machine(30);
    let eq = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions::default(),
    )
    .unwrap();
    let lin = linearize(&model, &eq.state.config, &LinearizeOptions::default());
    let ch = [
        Channel::marker(com, Dof::Uy),
        Channel::marker(com, Dof::Uz),
        Channel::force(el[0]),
    ];
    let f: Vec<f64> = (0..2000)
        .map(|i| 0.01 * (2000.0f64).powf(i as f64 / 1999.0))
        .collect();
    let a = FrfSolver::new(&model, &lin, &ch, &FrfOptions::default()).unwrap();
    assert!(a.is_modal());
    let t = std::time::Instant::now();
    let ra = a.solve(&f).unwrap();
    eprintln!(
        "2000-point modal FRF, 3 channels, {} DOF: {:?}",
        lin.n(),
        t.elapsed()
    );
    let b = FrfSolver::new(
        &model,
        &lin,
        &ch,
        &FrfOptions {
            method: FrfMethod::Direct,
            ..Default::default()
        },
    )
    .unwrap();
    let rb = b.solve(&f[..200]).unwrap();
    for c in 0..3 {
        for (x, y) in ra.values[c].iter().zip(&rb.values[c]) {
            assert!((x - y).norm() <= 1e-7 * y.norm() + 1e-15, "{x} vs {y}");
        }
    }
}

/// A rigid tub (no cabinet) at constant speed: the steady transient amplitudes of the
/// centre-of-mass displacements and of a spring force match the frequency response
/// (averaged unbalance, centrifugal force with its moment, plus the weight moment).
#[test]
fn rigid_tub_transient_matches_frf() {
    for rpm in [45.0, 100.0, 300.0] {
        let (model, com, el) = support::machine_with(0, SpeedProfile::constant_rpm(rpm));
        let ch = [
            Channel::marker(com, Dof::Uy),
            Channel::marker(com, Dof::Uz),
            Channel::force(el[0]),
        ];
        let eq0 = static_equilibrium(
            &model,
            &model.initial_config(),
            &EquilibriumOptions::default(),
        )
        .unwrap();
        let lin = linearize(
            &model,
            &eq0.state.config,
            &LinearizeOptions {
                gyroscopic: true,
                ..Default::default()
            },
        );
        let opts = FrfOptions {
            spin_gyroscopics: true,
            ..Default::default()
        };
        let frf = FrfSolver::new(&model, &lin, &ch, &opts)
            .unwrap()
            .solve(&[rpm / 60.0])
            .unwrap();
        let frf0 = FrfSolver::new(&model, &lin, &ch, &FrfOptions::default())
            .unwrap()
            .solve(&[rpm / 60.0])
            .unwrap();
        let eq = static_equilibrium(
            &model,
            &model.initial_config(),
            &EquilibriumOptions {
                drum: DrumMode::Parked { angle: 0.0 },
                ..Default::default()
            },
        )
        .unwrap();
        let period = 60.0 / rpm;
        let h = period / 200.0;
        let n_end = 200 * (30.0 / period).ceil() as usize;
        let grid: Vec<f64> = (0..=n_end).map(|i| i as f64 * h).collect();
        let sim = simulate(
            &model,
            &eq.state,
            &grid,
            &ch,
            &GeneralizedAlpha {
                step: StepControl::Fixed(h),
                ..Default::default()
            },
        )
        .unwrap();
        for c in 0..3 {
            // first harmonic over the last 5 periods (1000 samples): Y = (2/N) Σ y e^{-iωt}
            let w = rpm * RPM;
            let y1: nalgebra::Complex<f64> = (n_end - 1000..n_end)
                .map(|i| nalgebra::Complex::from_polar(sim.values[c][i], -w * grid[i]))
                .sum::<nalgebra::Complex<f64>>()
                * (2.0 / 1000.0);
            let want = frf.values[c][0];
            let err = (y1 - want).norm() / want.norm();
            eprintln!(
                "{rpm} rpm channel {c}: transient |Y1| {:.5e}, FRF {:.5e} (without gyroscopics {:.5e}), complex rel. diff {err:.2e}",
                y1.norm(),
                want.norm(),
                frf0.values[c][0].norm()
            );
            assert!(err < 0.01, "{rpm} rpm channel {c}: {y1} vs {want}");
        }
    }
}
