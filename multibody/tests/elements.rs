//! Force elements: laws, preloads, and action–reaction balance.
use multibody::*;
use nalgebra::{UnitQuaternion, Vector3};

fn two_bodies() -> (Model, MarkerHandle, MarkerHandle) {
    let mut model = Model::new();
    model.gravity = Vector3::zeros();
    let a = model
        .insert_body(
            RigidBodyBuilder::new(2.0)
                .principal_inertia(Vector3::new(0.1, 0.2, 0.3))
                .build(),
        )
        .unwrap();
    let b = model
        .insert_body(
            RigidBodyBuilder::new(3.0)
                .principal_inertia(Vector3::new(0.2, 0.2, 0.1))
                .position(Vector3::new(0.4, 0.3, -0.1))
                .build(),
        )
        .unwrap();
    let i = model
        .insert_marker(
            Marker::body(a, Vector3::new(0.1, -0.05, 0.02)).with_orientation(
                UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.2, 0.3)),
            ),
        )
        .unwrap();
    let j = model
        .insert_marker(Marker::body(b, Vector3::new(-0.1, 0.04, 0.03)))
        .unwrap();
    (model, i, j)
}

/// Net force and net moment about the origin that the elements apply (global axes).
fn net(model: &Model, cfg: &Config, u: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    let n = model.n_dofs();
    let mut r = vec![0.0; n];
    model.residual(cfg, u, &vec![0.0; n], 0.0, DrumMode::Profile, &mut r);
    let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
    for b in 0..model.n_bodies() {
        // residual = inertia − applied; subtract the inertia (ω × Jω) to get −applied
        let w = Vector3::new(u[6 * b + 3], u[6 * b + 4], u[6 * b + 5]);
        let body = &model.bodies()[b];
        let gyro = w.cross(&(body.inertia * w));
        let fb = -Vector3::new(r[6 * b], r[6 * b + 1], r[6 * b + 2]);
        let mb = -(Vector3::new(r[6 * b + 3], r[6 * b + 4], r[6 * b + 5]) - gyro);
        f += fb;
        m += cfg.x[b].cross(&fb) + cfg.rot[b] * mb;
    }
    (f, m)
}

#[test]
fn action_reaction_balance_for_all_elements() {
    let mut k6 = nalgebra::Matrix6::<f64>::zeros();
    let mut c6 = nalgebra::Matrix6::<f64>::zeros();
    for r in 0..6 {
        for c in 0..6 {
            k6[(r, c)] = 1000.0 * (1.0 + ((r * 7 + c * 3) % 5) as f64);
            c6[(r, c)] = 10.0 * (1.0 + ((r * 5 + c * 2) % 3) as f64);
        }
    }
    for kind in 0..4 {
        let (mut model, i, j) = two_bodies();
        match kind {
            0 => model
                .insert_element(Spring::new(i, j, 800.0).free_length(0.2))
                .map(|_| ()),
            1 => model.insert_element(Damper::new(i, j, 50.0)).map(|_| ()),
            2 => model
                .insert_element(FrictionDamper::new(i, j, 30.0, 0.002).viscous(5.0))
                .map(|_| ()),
            _ => model
                .insert_element(Bushing::new(i, j).stiffness(k6).damping(c6))
                .map(|_| ()),
        }
        .unwrap();
        let d = [
            0.01, -0.02, 0.03, 0.1, -0.2, 0.15, -0.03, 0.02, 0.01, -0.1, 0.05, 0.2,
        ];
        let cfg = model.initial_config().retract(&d);
        let u = [
            0.1, 0.2, -0.1, 0.5, -0.3, 0.2, -0.2, 0.1, 0.3, -0.4, 0.6, 0.1,
        ];
        let (f, m) = net(&model, &cfg, &u);
        assert!(f.norm() < 1e-10, "kind {kind}: net force {f}");
        assert!(m.norm() < 1e-10, "kind {kind}: net moment {m}");
    }
}

#[test]
fn line_laws_and_preloads() {
    let (mut model, i, j) = two_bodies();
    let table = vec![(-0.1, -50.0), (0.0, 0.0), (0.02, 100.0), (0.1, 900.0)];
    let s = model
        .insert_element(Spring::new(i, j, 0.0).table(table.clone()).preload(500.0))
        .unwrap();
    let fr = model
        .insert_element(FrictionDamper::new(i, j, 40.0, 0.003).viscous(2.0))
        .unwrap();
    let cfg = model.initial_config();
    let zero = vec![0.0; 12];
    let out = model.element_output(&cfg, &zero, s);
    assert!((out.force[0] - 500.0).abs() < 1e-9);
    assert!((out.elongation[0] - 0.06).abs() < 1e-12);
    assert!((LineLaw::Table(table).tension(0.2) - 1900.0).abs() < 1e-9);
    // relative velocity along the line: move body b along the line at 5 mm/s
    let n = {
        // direction from marker i to marker j in the initial configuration
        let ri = Vector3::new(0.1, -0.05, 0.02);
        let rj = Vector3::new(0.4, 0.3, -0.1) + Vector3::new(-0.1, 0.04, 0.03);
        (rj - ri).normalize()
    };
    let mut u = zero.clone();
    for k in 0..3 {
        u[6 + k] = 0.005 * n[k];
    }
    let o = model.element_output(&cfg, &u, fr);
    assert!((o.velocity[0] - 0.005).abs() < 1e-14);
    assert!((o.force[0] - (40.0 * (0.005f64 / 0.003).tanh() + 2.0 * 0.005)).abs() < 1e-12);
}

#[test]
fn invalid_parameters_are_rejected() {
    let (mut model, i, j) = two_bodies();
    assert!(model.insert_element(Damper::new(i, j, -1.0)).is_err());
    assert!(
        model
            .insert_element(FrictionDamper::new(i, j, 1.0, 0.0))
            .is_err()
    );
    assert!(
        model
            .insert_element(Spring::new(i, j, 1.0).table(vec![(0.0, 0.0), (0.0, 1.0)]))
            .is_err()
    );
    assert!(
        model
            .insert_body(RigidBodyBuilder::new(-1.0).build())
            .is_err()
    );
    assert!(
        model
            .insert_body(RigidBodyBuilder::new(1.0).build())
            .is_err()
    ); // zero inertia
}

mod prop {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config as PtConfig, RngSeed};

    proptest! {
        #![proptest_config(PtConfig { cases: 64, rng_seed: RngSeed::Fixed(0x5eed), failure_persistence: None, ..PtConfig::default() })]
        /// Every element applies equal and opposite forces and moments (about the origin)
        /// to its two bodies, in any configuration and motion.
        #[test]
        fn balance_in_random_states(
            d in proptest::collection::vec(-0.5f64..0.5, 12),
            u in proptest::collection::vec(-2.0f64..2.0, 12),
            kind in 0usize..4,
        ) {
            let (mut model, i, j) = two_bodies();
            match kind {
                0 => model.insert_element(Spring::new(i, j, 800.0).free_length(0.2)).map(|_| ()),
                1 => model.insert_element(Damper::new(i, j, 50.0)).map(|_| ()),
                2 => model.insert_element(FrictionDamper::new(i, j, 30.0, 0.002).viscous(5.0)).map(|_| ()),
                _ => model
                    .insert_element(Bushing::new(i, j).stiffness(diag6([1e3, 2e3, 3e3, 10.0, 20.0, 30.0])).damping(diag6([5.0; 6])))
                    .map(|_| ()),
            }
            .unwrap();
            let cfg = model.initial_config().retract(&d);
            let (f, m) = net(&model, &cfg, &u);
            prop_assert!(f.norm() < 1e-9 && m.norm() < 1e-9, "{f} {m}");
        }
    }
}
