//! The drum's inertial action on its carrier against finite differences of the exact
//! kinematics: centrifugal, tangential, Coriolis and gyroscopic terms.
use multibody::*;
use nalgebra::{UnitQuaternion, Vector3};

#[test]
fn unbalance_and_rotor_inertial_forces_match_kinematics() {
    let mut model = Model::new();
    model.gravity = Vector3::zeros();
    let (mb, jb) = (10.0, Vector3::new(0.3, 0.4, 0.5));
    let body = model
        .insert_body(RigidBodyBuilder::new(mb).principal_inertia(jb).build())
        .unwrap();
    let profile = SpeedProfile::from_rpm(
        &[(0.0, 0.0), (2.0, 900.0), (4.0, 400.0)],
        Interpolation::MonotoneCubic,
    )
    .unwrap();
    let (ja, jt) = (0.15, 0.09);
    let center = Vector3::new(0.05, -0.02, 0.01);
    let axis = Vector3::new(1.0, 0.1, -0.05).normalize();
    let ub = Unbalance::new(0.3, 0.235).axial(0.12).phase(0.7);
    model
        .insert_drum(
            DrumBuilder::new(body, profile.clone())
                .center(center)
                .axis(axis)
                .inertia(ja, jt)
                .mass(2.0)
                .unbalance(ub)
                .build(),
        )
        .unwrap();
    let drum = model.drums()[0].clone();
    let (u1, u2) = drum.transverse_axes();
    // prescribed tub motion: x(t) = x0 + v0 t + a0 t²/2, R(t) = R0 exp(ω0 t) (ω0 body axes)
    let (x0, v0, a0) = (
        Vector3::new(0.1, 0.2, 0.3),
        Vector3::new(0.5, -0.3, 0.2),
        Vector3::new(1.0, 2.0, -1.5),
    );
    let r0 = UnitQuaternion::from_scaled_axis(Vector3::new(0.2, -0.4, 0.3));
    let w0 = Vector3::new(1.5, -2.0, 0.7);
    let rot = |t: f64| r0 * UnitQuaternion::from_scaled_axis(w0 * t);
    let pos = |t: f64| x0 + v0 * t + 0.5 * a0 * t * t;
    let p_unb = |t: f64| {
        let th = profile.angle(t) + ub.phase;
        center + axis * ub.axial + ub.radius * (u1 * th.cos() + u2 * th.sin())
    };
    let r_unb = |t: f64| pos(t) + rot(t) * p_unb(t);
    let r_drum = |t: f64| pos(t) + rot(t) * center;
    let id = axis * axis.transpose() * ja
        + (nalgebra::Matrix3::identity() - axis * axis.transpose()) * jt;
    let h_rotor = |t: f64| rot(t) * (id * (w0 + profile.speed(t) * axis)); // world
    for t in [0.3, 1.1, 2.5, 3.7] {
        let cfg = Config {
            x: vec![pos(t)],
            rot: vec![rot(t)],
            q: vec![],
        };
        let v = v0 + a0 * t;
        let u = [v.x, v.y, v.z, w0.x, w0.y, w0.z];
        let ud = [a0.x, a0.y, a0.z, 0.0, 0.0, 0.0];
        let mut r = [0.0; 6];
        model.residual(&cfg, &u, &ud, t, DrumMode::Profile, &mut r);
        // expected: body part + point masses m r̈ + rotor dH/dt, by finite differences
        let dt = 2e-5;
        let acc =
            |f: &dyn Fn(f64) -> Vector3<f64>| (f(t + dt) - 2.0 * f(t) + f(t - dt)) / (dt * dt);
        let f_unb = ub.mass * acc(&r_unb);
        let f_drum = 2.0 * acc(&r_drum);
        let force = mb * a0 + f_unb + f_drum;
        let rt = rot(t).inverse();
        let hdot = (h_rotor(t + dt) - h_rotor(t - dt)) / (2.0 * dt);
        let moment = w0.cross(&(jb.component_mul(&w0)))
            + p_unb(t).cross(&(rt * f_unb))
            + center.cross(&(rt * f_drum))
            + rt * hdot;
        for k in 0..3 {
            assert!(
                (r[k] - force[k]).abs() < 1e-5 * force.norm(),
                "t {t} force {k}: {} vs {}",
                r[k],
                force[k]
            );
            assert!(
                (r[3 + k] - moment[k]).abs() < 1e-5 * moment.norm(),
                "t {t} moment {k}: {} vs {}",
                r[3 + k],
                moment[k]
            );
        }
    }
}

#[test]
fn averaged_unbalance_mass_matrix() {
    let mut model = Model::new();
    let body = model
        .insert_body(
            RigidBodyBuilder::new(30.0)
                .principal_inertia(Vector3::new(1.0, 1.0, 1.0))
                .build(),
        )
        .unwrap();
    let (m, e, a) = (0.3, 0.235, 0.1);
    model
        .insert_drum(
            DrumBuilder::new(body, SpeedProfile::constant_rpm(0.0))
                .unbalance(Unbalance::new(m, e).axial(a))
                .build(),
        )
        .unwrap();
    let g = model
        .insert_marker(Marker::ground(Vector3::zeros()))
        .unwrap();
    let c = model
        .insert_marker(Marker::body(body, Vector3::zeros()))
        .unwrap();
    model
        .insert_element(Bushing::new(g, c).stiffness(diag6([1e4; 6])))
        .unwrap();
    let lin = linearize(
        &model,
        &model.initial_config(),
        &LinearizeOptions::default(),
    );
    // translations: 30 + m; about the axis X: 1 + m e²; across: 1 + m e²/2 + m a²
    assert!((lin.m[(1, 1)] - 30.3).abs() < 1e-12);
    assert!((lin.m[(3, 3)] - (1.0 + m * e * e)).abs() < 1e-12);
    assert!((lin.m[(4, 4)] - (1.0 + 0.5 * m * e * e + m * a * a)).abs() < 1e-12);
    // coupling of translation and rotation through the axial offset: m [a]ₓ
    assert!((lin.m[(1, 5)] - m * a).abs() < 1e-12);
}

#[test]
fn gyroscopic_matrix_is_skew_and_proportional_to_axial_inertia() {
    let mut model = Model::new();
    let body = model
        .insert_body(
            RigidBodyBuilder::new(30.0)
                .principal_inertia(Vector3::new(1.0, 1.2, 1.3))
                .build(),
        )
        .unwrap();
    model
        .insert_drum(
            DrumBuilder::new(body, SpeedProfile::constant_rpm(0.0))
                .inertia(0.4, 0.2)
                .build(),
        )
        .unwrap();
    let g = model
        .insert_marker(Marker::ground(Vector3::zeros()))
        .unwrap();
    let c = model
        .insert_marker(Marker::body(body, Vector3::zeros()))
        .unwrap();
    model
        .insert_element(Bushing::new(g, c).stiffness(diag6([1e4; 6])))
        .unwrap();
    let lin = linearize(
        &model,
        &model.initial_config(),
        &LinearizeOptions {
            gyroscopic: true,
            ..Default::default()
        },
    );
    let gm = lin.g.unwrap();
    // ω × (J_a Ω x̂): moment_y = J_a Ω ω_z, moment_z = −J_a Ω ω_y
    assert!((gm[(4, 5)] - 0.4).abs() < 1e-10 && (gm[(5, 4)] + 0.4).abs() < 1e-10);
    assert!((&gm + gm.transpose()).abs().max() < 1e-10);
}
