//! Generalised-α on a torque-free asymmetric rigid body spinning near its intermediate
//! axis (the tennis-racket flip): conservation and second-order convergence.
use multibody::*;
use nalgebra::Vector3;

fn free_body() -> Model {
    let mut model = Model::new();
    model.gravity = Vector3::zeros();
    model
        .insert_body(
            RigidBodyBuilder::new(2.0)
                .principal_inertia(Vector3::new(1.0, 2.0, 3.0))
                .angular_velocity(Vector3::new(0.05, 2.0, 0.05))
                .velocity(Vector3::new(0.1, 0.0, 0.0))
                .build(),
        )
        .unwrap();
    model
}

fn run(model: &Model, h: f64, t_end: f64, rho: f64) -> State {
    let st = State {
        time: 0.0,
        config: model.initial_config(),
        velocity: model.initial_velocity(),
        acceleration: vec![0.0; 6],
    };
    simulate(
        model,
        &st,
        &[t_end],
        &[],
        &GeneralizedAlpha {
            rho_inf: rho,
            step: StepControl::Fixed(h),
            displacement_tol: 1e-14,
            ..Default::default()
        },
    )
    .unwrap()
    .final_state
}

fn err(a: &State, b: &State) -> f64 {
    let dw = (0..6)
        .map(|k| (a.velocity[k] - b.velocity[k]).abs())
        .fold(0.0, f64::max);
    let dr = 2.0 * (a.config.rot[0] * b.config.rot[0].inverse()).imag().norm();
    dw.max(dr)
}

/// Global error at t = 8 s (the body flips once), ρ∞ = 0.9; the table printed by
/// `cargo test --release -p multibody torque_free -- --nocapture` is copied into the
/// module docs of `integrate.rs`. Ratios of successive errors are asserted in [3.5, 4.5].
#[test]
fn torque_free_second_order_and_conservation() {
    let model = free_body();
    let t_end = 8.0;
    let reference = run(&model, 0.02 / 64.0, t_end, 0.9);
    let s0 = State {
        time: 0.0,
        config: model.initial_config(),
        velocity: model.initial_velocity(),
        acceleration: vec![0.0; 6],
    };
    let (e0, h0) = (
        model.kinetic_energy(&s0),
        model.angular_momentum(&s0).norm(),
    );
    let mut prev: Option<(f64, f64, f64)> = None;
    eprintln!(
        "| h (s) | global error | ratio | energy rel drift | ratio | |H| rel drift | ratio |"
    );
    for h in [0.02, 0.01, 0.005, 0.0025] {
        let s = run(&model, h, t_end, 0.9);
        let e = err(&s, &reference);
        let de = ((model.kinetic_energy(&s) - e0) / e0).abs();
        let dh = ((model.angular_momentum(&s).norm() - h0) / h0).abs();
        let ratios = prev.map(|(pe, pde, pdh)| (pe / e, pde / de, pdh / dh));
        eprintln!(
            "| {h} | {e:.3e} | {} | {de:.3e} | {} | {dh:.3e} | {} |",
            ratios.map_or("-".into(), |r| format!("{:.2}", r.0)),
            ratios.map_or("-".into(), |r| format!("{:.2}", r.1)),
            ratios.map_or("-".into(), |r| format!("{:.2}", r.2)),
        );
        if let Some((r, re, rh)) = ratios {
            assert!((3.5..4.5).contains(&r), "error ratio {r} at h = {h}");
            assert!(re > 3.5, "energy drift ratio {re} at h = {h}");
            assert!(rh > 3.5, "momentum drift ratio {rh} at h = {h}");
        }
        prev = Some((e, de, dh));
    }
    // the body did flip: the intermediate axis reversed its direction once
    assert!(
        reference.velocity[4] < 0.0,
        "ω_y at the end {}",
        reference.velocity[4]
    );
    // free translation is exact
    assert!((reference.config.x[0].x - 0.1 * t_end).abs() < 1e-12);
}

#[test]
fn adaptive_steps_track_the_fixed_step_solution() {
    let model = free_body();
    let reference = run(&model, 0.02 / 64.0, 4.0, 0.9);
    let st = State::at_rest(model.initial_config(), 0.0, 6);
    let st = State {
        velocity: model.initial_velocity(),
        ..st
    };
    let sim = simulate(
        &model,
        &st,
        &[4.0],
        &[],
        &GeneralizedAlpha {
            step: StepControl::Adaptive {
                initial: 1e-3,
                min: 1e-7,
                max: 0.1,
                tolerance: 1e-7,
            },
            displacement_tol: 1e-13,
            ..Default::default()
        },
    )
    .unwrap();
    let e = err(&sim.final_state, &reference);
    eprintln!(
        "adaptive: {} steps, {} rejected, error {e:.2e}",
        sim.stats.steps, sim.stats.rejected_steps
    );
    assert!(e < 1e-3, "error {e}");
    assert!(sim.stats.steps < 4000);
}
