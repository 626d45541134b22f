//! One suspended mass on a vertical spring and damper with a rotating unbalance:
//! frequency response against Eq. 28 of the reference study and a constant-speed
//! transient against the frequency response.
use crate::common::*;
use multibody::*;
use std::f64::consts::PI;

// shared/verification/unbalance_sdof.toml
const M: f64 = 30.0;
const K: f64 = 15000.0;
const C: f64 = 300.0;
const MU: f64 = 0.3;
const E: f64 = 0.235;

fn frf_solver(s: &Sdof, method: FrfMethod) -> FrfSolver {
    let eq = static_equilibrium(
        &s.model,
        &s.model.initial_config(),
        &EquilibriumOptions::default(),
    )
    .unwrap();
    let lin = linearize(&s.model, &eq.state.config, &LinearizeOptions::default());
    FrfSolver::new(
        &s.model,
        &lin,
        &[Channel::marker(s.com, Dof::Uy), Channel::force(s.spring)],
        &FrfOptions {
            method,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn verification_file_values() {
    let (w, b) = unbalance_sdof_peak(M, K, C, MU, E).unwrap();
    assert!(rel(w / (2.0 * PI), 3.7513) < 2e-5);
    assert!(rel(b * 1e3, 5.3913) < 2e-5);
    assert!(rel((K / M).sqrt(), 22.3607) < 2e-6);
    assert!(rel(unbalance_sdof_amplitude(M, K, C, MU, E, 1e7) * 1e3, 2.35) < 1e-9);
}

#[test]
fn frf_matches_eq28() {
    let s = sdof(M, K, C, MU, E, SpeedProfile::constant_rpm(0.0));
    let solver = frf_solver(&s, FrfMethod::Auto);
    assert!(solver.is_modal());
    let f = logspace(0.01, 20.0, 2000);
    let r = solver.solve(&f).unwrap();
    let amp = r.amplitude(0);
    for (fi, a) in f.iter().zip(&amp) {
        let b = unbalance_sdof_amplitude(M, K, C, MU, E, 2.0 * PI * fi);
        assert!(rel(*a, b) < 1e-6, "f = {fi}: {a} vs {b}");
    }
    // spring force amplitude = k |Y| + its velocity-free part only (spring is elastic)
    for (a, y) in r.amplitude(1).iter().zip(&amp) {
        assert!(rel(*a, K * y) < 1e-6);
    }
    // peak: amplitude at the analytic peak, and zero slope there
    let (wp, bp) = unbalance_sdof_peak(M, K, C, MU, E).unwrap();
    let fp = wp / (2.0 * PI);
    let at = |f: f64| solver.solve(&[f]).unwrap().amplitude(0)[0];
    assert!(rel(at(fp), bp) < 1e-6);
    let slope = |f: f64| (at(f * (1.0 + 1e-5)) - at(f * (1.0 - 1e-5))) / (2e-5 * f);
    let (mut lo, mut hi) = (fp * 0.9, fp * 1.1);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if slope(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(
        rel(0.5 * (lo + hi), fp) < 1e-6,
        "peak {} vs {fp}",
        0.5 * (lo + hi)
    );
    // high-speed limit m e / M
    assert!(rel(at(1e5), MU * E / M) < 1e-6);
}

#[test]
fn modal_and_direct_frf_agree() {
    let s = sdof(M, K, C, MU, E, SpeedProfile::constant_rpm(0.0));
    let f = logspace(0.05, 20.0, 50);
    let a = frf_solver(&s, FrfMethod::Auto).solve(&f).unwrap();
    let b = frf_solver(&s, FrfMethod::Direct).solve(&f).unwrap();
    assert!(a.modal && !b.modal);
    for c in 0..2 {
        for (x, y) in a.values[c].iter().zip(&b.values[c]) {
            assert!((x - y).norm() <= 1e-9 * y.norm(), "{x} vs {y}");
        }
    }
}

#[test]
fn constant_speed_transient_matches_frf() {
    for rpm in [150.0, 240.0] {
        let s = sdof(M, K, C, MU, E, SpeedProfile::constant_rpm(rpm));
        let eq = static_equilibrium(
            &s.model,
            &s.model.initial_config(),
            &EquilibriumOptions {
                drum: DrumMode::Parked { angle: 0.0 },
                ..Default::default()
            },
        )
        .unwrap();
        let h = 1e-3;
        let grid: Vec<f64> = (0..=6000).map(|i| i as f64 * h).collect();
        let sim = simulate(
            &s.model,
            &eq.state,
            &grid,
            &[Channel::marker(s.com, Dof::Uy)],
            &GeneralizedAlpha {
                step: StepControl::Fixed(h),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(sim.values[0].len(), grid.len(), "{:?}", sim.stats);
        let tail = &sim.values[0][4000..];
        let (mx, mn) = tail
            .iter()
            .fold((f64::MIN, f64::MAX), |(a, b), &y| (a.max(y), b.min(y)));
        let amp = 0.5 * (mx - mn);
        let frf = frf_solver(&s, FrfMethod::Auto)
            .solve(&[rpm / 60.0])
            .unwrap()
            .amplitude(0)[0];
        assert!(
            rel(amp, frf) < 0.01,
            "{rpm} rpm: transient {amp} vs FRF {frf}"
        );
        eprintln!(
            "sdof {rpm} rpm: transient amplitude {amp:.6e} m, FRF {frf:.6e} m, rel {:.2e}",
            rel(amp, frf)
        );
    }
}

/// The FRF on a 2000-point grid returns one value per frequency (its speed is a criterion
/// benchmark, `cargo bench -p multibody --bench spinup`, not a timed test).
#[test]
fn frf_on_2000_points() {
    let s = sdof(M, K, C, MU, E, SpeedProfile::constant_rpm(0.0));
    let solver = frf_solver(&s, FrfMethod::Auto);
    let f = logspace(0.01, 20.0, 2000);
    let r = solver.solve(&f).unwrap();
    assert_eq!(r.values[0].len(), 2000);
    assert!(r.values[0].iter().all(|v| v.is_finite()));
}
