//! The reference study's planar 3-DOF model: symmetry, and its damping matrix (with the
//! typos resolved) against the dissipation function of Eqs. 4, 6, 7.
use multibody::*;
use nalgebra::{Matrix3, Vector3};

fn params() -> PlanarParams {
    PlanarParams {
        tub_mass: 30.0,
        eccentric_mass: 0.3,
        tub_inertia: 0.9,
        eccentric_inertia: 0.3 * 0.235 * 0.235,
        k: 7500.0,
        c: 150.0,
        e: 0.235,
        l: 0.25,
        alpha: 0.3,
        alpha1: 0.2,
        h: 0.12,
        h1: 0.2,
        b: 0.18,
        g: STANDARD_GRAVITY,
    }
}

#[test]
fn matrices_are_symmetric_and_positive() {
    let pm = planar_lagrange_model(&params());
    for a in [pm.m, pm.c, pm.k] {
        assert!((a - a.transpose()).abs().max() < 1e-14 * a.abs().max());
    }
    assert!(pm.m.cholesky().is_some());
    assert!(pm.c.cholesky().is_some());
    assert!((pm.m[(2, 2)] - 30.3).abs() < 1e-12);
}

#[test]
fn damping_matrix_is_the_dissipation_hessian() {
    let p = params();
    let b1 = 0.25;
    let pm = planar_lagrange_model(&p);
    // ∂δ/∂q at q = 0 by central differences of Eqs. 6–7
    let grad = |which: usize| {
        Vector3::from_fn(|i, _| {
            let mut e = Vector3::zeros();
            e[i] = 1e-6;
            let f = |q: Vector3<f64>| {
                let (a, b) = planar_damper_elongations(&p, b1, q);
                if which == 0 { a } else { b }
            };
            (f(e) - f(-e)) / 2e-6
        })
    };
    let (g3, g4) = (grad(0), grad(1));
    let c: Matrix3<f64> = p.c * (g3 * g3.transpose() + g4 * g4.transpose());
    assert!(
        (c - pm.c).abs().max() < 1e-7 * pm.c.abs().max(),
        "{c} vs {}",
        pm.c
    );
}
