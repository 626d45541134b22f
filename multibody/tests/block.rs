//! A rigid block hung on four vertical springs attached in the plane of its centre of
//! mass: bounce, pitch and roll frequencies against the closed form.
use crate::common::*;
use multibody::*;
use nalgebra::{DMatrix, Vector3};
use std::f64::consts::PI;

#[test]
fn bounce_pitch_roll_closed_form() {
    let (m, k, a, b, l) = (20.0, 5000.0, 0.3, 0.2, 0.4);
    let j = Vector3::new(0.5, 0.8, 0.6);
    let mut model = Model::new();
    let body = model
        .insert_body(
            RigidBodyBuilder::new(m)
                .principal_inertia(j)
                .position(Vector3::new(0.1, 1.0, -0.2))
                .build(),
        )
        .unwrap();
    for (sx, sz) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let top = model
            .insert_marker(Marker::ground(Vector3::new(
                0.1 + sx * a,
                1.0 + l,
                -0.2 + sz * b,
            )))
            .unwrap();
        let p = model
            .insert_marker(Marker::body(body, Vector3::new(sx * a, 0.0, sz * b)))
            .unwrap();
        model
            .insert_element(Spring::new(top, p, k).free_length(0.3))
            .unwrap();
    }
    let eq = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions::default(),
    )
    .unwrap();
    // hand check of the sag: 4 k (L - L0) = m g
    let sag = -eq.sag[0].y;
    assert!((l + sag - 0.3 - m * STANDARD_GRAVITY / (4.0 * k)).abs() < 1e-12);
    let lin = linearize(&model, &eq.state.config, &LinearizeOptions::default());
    let mass = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![m, m, m, j.x, j.y, j.z]));
    assert!((&lin.m - &mass).abs().max() < 1e-12);
    assert!((&lin.k - lin.k.transpose()).abs().max() < 1e-8 * lin.k.abs().max());
    let modes = lin.modes().unwrap();
    let expect = [
        (1, (4.0 * k / m).sqrt()),
        (5, (4.0 * k * a * a / j.z).sqrt()),
        (3, (4.0 * k * b * b / j.x).sqrt()),
    ];
    for (dof, w) in expect {
        let mode = modes
            .iter()
            .find(|md| {
                let (big, _) = md
                    .shape
                    .iter()
                    .enumerate()
                    .fold((0, 0.0), |(bi, bv), (i, v)| {
                        if v.norm() > bv {
                            (i, v.norm())
                        } else {
                            (bi, bv)
                        }
                    });
                big == dof
            })
            .expect("mode present");
        let f = w / (2.0 * PI);
        assert!(
            rel(mode.frequency_hz, f) < 1e-8,
            "dof {dof}: {} vs {f}",
            mode.frequency_hz
        );
        assert!(mode.damping_ratio.abs() < 1e-9);
    }
}
