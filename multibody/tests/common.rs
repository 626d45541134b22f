//! Shared builders for the tests.
use multibody::*;
use nalgebra::Vector3;

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Logarithmically spaced grid.
pub fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// SDOF: a body on a vertical spring and damper, other DOFs held by a bushing
/// without vertical stiffness, a drum (axis X) with one unbalance at the centre of mass.
pub struct Sdof {
    pub model: Model,
    pub com: MarkerHandle,
    pub spring: ElementHandle,
}

pub fn sdof(total_mass: f64, k: f64, c: f64, m: f64, e: f64, profile: SpeedProfile) -> Sdof {
    let mut model = Model::new();
    let g = STANDARD_GRAVITY;
    let body = model
        .insert_body(
            RigidBodyBuilder::new(total_mass - m)
                .principal_inertia(Vector3::new(1.0, 1.2, 1.1))
                .build(),
        )
        .unwrap();
    let top = model
        .insert_marker(Marker::ground(Vector3::new(0.0, 0.5, 0.0)))
        .unwrap();
    let com = model
        .insert_marker(Marker::body(body, Vector3::zeros()))
        .unwrap();
    let spring = model
        .insert_element(Spring::new(top, com, k).preload(total_mass * g))
        .unwrap();
    model.insert_element(Damper::new(top, com, c)).unwrap();
    let gnd = model
        .insert_marker(Marker::ground(Vector3::zeros()))
        .unwrap();
    model
        .insert_element(
            Bushing::new(gnd, com)
                .stiffness(diag6([1e5, 0.0, 1e5, 1e4, 1e4, 1e4]))
                .damping(diag6([300.0, 0.0, 300.0, 20.0, 20.0, 20.0])),
        )
        .unwrap();
    model
        .insert_drum(
            DrumBuilder::new(body, profile)
                .axis(Vector3::x())
                .unbalance(Unbalance::new(m, e))
                .build(),
        )
        .unwrap();
    Sdof { model, com, spring }
}
