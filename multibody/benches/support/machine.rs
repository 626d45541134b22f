//! The washing-machine model shared by the spin-up benchmark and its test.
#![allow(dead_code)]
use multibody::nalgebra::{DMatrix, DVector, Vector3};
use multibody::*;

/// Deterministic pseudo-random numbers in [-1, 1) (64-bit LCG, fixed seed).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// 30 modes from 40 to 400 Hz, unit modal mass, 1 % damping, four interface points whose
/// rows are pseudo-random and scaled so that 1 N at an interface moves it about 0.01 mm.
pub fn cabinet(n: usize) -> ModalBody {
    let mut rng = Lcg(0x5eed_cafe);
    let w: Vec<f64> = (0..n)
        .map(|i| 2.0 * std::f64::consts::PI * (40.0 + 360.0 * i as f64 / (n - 1) as f64))
        .collect();
    let positions = vec![
        Vector3::new(0.15, 0.55, -0.3),
        Vector3::new(0.15, 0.55, 0.3),
        Vector3::new(0.1, -0.5, -0.25),
        Vector3::new(0.1, -0.5, 0.25),
    ];
    let rows = positions
        .iter()
        .map(|_| DMatrix::from_fn(6, n, |r, _| rng.next() * if r < 3 { 0.3 } else { 1.0 }))
        .collect();
    ModalBody {
        mass: DMatrix::identity(n, n),
        stiffness: DMatrix::from_diagonal(&DVector::from_iterator(n, w.iter().map(|x| x * x))),
        damping: DMatrix::from_diagonal(&DVector::from_iterator(n, w.iter().map(|x| 0.02 * x))),
        positions,
        rows,
    }
}

/// The machine: tub + drum (profile `profile`) on two springs and two dampers, with a
/// `modes`-mode synthetic cabinet (or, for `modes = 0`, the ground) at their other ends.
/// Returns the model, the tub centre-of-mass marker and the (spring, damper) handles.
pub fn machine(modes: usize) -> (Model, MarkerHandle, Vec<ElementHandle>) {
    let profile =
        SpeedProfile::from_rpm(&[(0.0, 0.0), (150.0, 1200.0)], Interpolation::MonotoneCubic)
            .unwrap();
    machine_with(modes, profile)
}

/// [`machine`] with a given speed profile.
pub fn machine_with(
    modes: usize,
    profile: SpeedProfile,
) -> (Model, MarkerHandle, Vec<ElementHandle>) {
    let mut model = Model::new();
    let tub = model
        .insert_body(
            RigidBodyBuilder::new(30.0)
                .principal_inertia(Vector3::new(0.9, 1.1, 1.0))
                .build(),
        )
        .unwrap();
    model
        .insert_drum(
            DrumBuilder::new(tub, profile)
                .center(Vector3::new(0.05, 0.0, 0.0))
                .mass(5.0)
                .inertia(0.3, 0.2)
                .unbalance(Unbalance::new(0.3, 0.235).axial(0.1))
                .build(),
        )
        .unwrap();
    let cabinet = cabinet(modes.max(2));
    let cab = (modes > 0).then(|| model.insert_flexible(&cabinet).unwrap());
    let point = |model: &mut Model, k: usize| match cab {
        Some(c) => model.insert_marker(Marker::flexible(c, k)).unwrap(),
        None => model
            .insert_marker(Marker::ground(cabinet.positions[k]))
            .unwrap(),
    };
    let mut elements = vec![];
    for (k, s) in [(0, -1.0), (1, 1.0)] {
        let top = point(&mut model, k);
        let hook = model
            .insert_marker(Marker::body(tub, Vector3::new(0.15, 0.2, 0.2 * s)))
            .unwrap();
        elements.push(
            model
                .insert_element(Spring::new(top, hook, 7500.0).free_length(0.33))
                .unwrap(),
        );
        let foot = point(&mut model, k + 2);
        let low = model
            .insert_marker(Marker::body(tub, Vector3::new(0.1, -0.2, 0.2 * s)))
            .unwrap();
        elements.push(model.insert_element(Damper::new(foot, low, 150.0)).unwrap());
        // gasket: a soft bushing towards the front of the cabinet
        let g = model
            .insert_marker(Marker::ground(Vector3::new(-0.3, 0.0, 0.1 * s)))
            .unwrap();
        let t = model
            .insert_marker(Marker::body(tub, Vector3::new(-0.3, 0.0, 0.1 * s)))
            .unwrap();
        model
            .insert_element(
                Bushing::new(g, t)
                    .stiffness(diag6([3e3, 1e3, 1e3, 10.0, 10.0, 10.0]))
                    .damping(diag6([20.0; 6])),
            )
            .unwrap();
    }
    let com = model
        .insert_marker(Marker::body(tub, Vector3::zeros()))
        .unwrap();
    (model, com, elements)
}
