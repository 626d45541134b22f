//! Static equilibrium of a tub hung on two inclined springs against a hand calculation.
use multibody::*;
use nalgebra::Vector3;

#[test]
fn tub_on_two_inclined_springs() {
    let (m, k, l0) = (30.0, 7500.0, 0.42);
    let (gz, hy, bz, by) = (0.35, 0.5, 0.2, 0.1);
    let mut model = Model::new();
    let tub = model
        .insert_body(
            RigidBodyBuilder::new(m)
                .principal_inertia(Vector3::new(0.8, 0.9, 0.7))
                .build(),
        )
        .unwrap();
    let mut springs = vec![];
    for s in [-1.0, 1.0] {
        let top = model
            .insert_marker(Marker::ground(Vector3::new(0.0, hy, s * gz)))
            .unwrap();
        let hook = model
            .insert_marker(Marker::body(tub, Vector3::new(0.0, by, s * bz)))
            .unwrap();
        springs.push(
            model
                .insert_element(Spring::new(top, hook, k).free_length(l0))
                .unwrap(),
        );
    }
    let eq = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions::default(),
    )
    .unwrap();
    // Hand calculation: by symmetry only a vertical sag s; each spring of length
    // L(s) = √(dz² + (hy − by + s)²) carries T = k (L − L0) and 2 T (hy − by + s)/L = m g.
    let dz = gz - bz;
    let f = |s: f64| {
        let dy = hy - by + s;
        let len = (dz * dz + dy * dy).sqrt();
        2.0 * k * (len - l0) * dy / len - m * STANDARD_GRAVITY
    };
    let (mut lo, mut hi) = (-0.1, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    let dy = hy - by + s;
    let len = (dz * dz + dy * dy).sqrt();
    let t = k * (len - l0);
    assert!(
        (eq.sag[0].y + s).abs() < 1e-10,
        "sag {} vs {s}",
        -eq.sag[0].y
    );
    assert!(eq.sag[0].x.abs() < 1e-12 && eq.sag[0].z.abs() < 1e-12);
    assert!(eq.rotation[0].norm() < 1e-12);
    for e in &springs {
        let p = eq.preloads[e.index()];
        assert!(
            (p.force[0] - t).abs() < 1e-7,
            "preload {} vs {t}",
            p.force[0]
        );
        assert!((p.elongation[0] - (len - l0)).abs() < 1e-12);
    }
    assert!(eq.iterations < 10);
}

#[test]
fn free_body_is_singular() {
    let mut model = Model::new();
    model
        .insert_body(
            RigidBodyBuilder::new(1.0)
                .principal_inertia(Vector3::new(1.0, 1.0, 1.0))
                .build(),
        )
        .unwrap();
    let r = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions::default(),
    );
    assert!(matches!(r, Err(Error::Singular { .. })));
}
