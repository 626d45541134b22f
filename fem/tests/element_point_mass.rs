//! Mass21-style point mass.

use fem::element::{ElementError, PointMass};
use nalgebra::{Matrix3, Rotation3, Vector3};

#[test]
fn diagonal_point_mass_matrix() {
    let p = PointMass::diagonal(2.5, [0.1, 0.2, 0.3]).unwrap();
    let m = p.mass_matrix();
    for i in 0..3 {
        assert_eq!(m[(i, i)], 2.5);
    }
    assert_eq!(m[(3, 3)], 0.1);
    assert_eq!(m[(4, 4)], 0.2);
    assert_eq!(m[(5, 5)], 0.3);
    assert_eq!(m.sum(), 2.5 * 3.0 + 0.6);
}

#[test]
fn inertia_in_a_rotated_frame_keeps_invariants() {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let p = PointMass::in_frame(
        1.0,
        Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        &r,
    )
    .unwrap();
    // a quarter turn about z swaps the x and y moments
    assert!((p.inertia[(0, 0)] - 2.0).abs() < 1e-15);
    assert!((p.inertia[(1, 1)] - 1.0).abs() < 1e-15);
    let r = Rotation3::from_euler_angles(0.3, 0.9, -1.4);
    let il = Matrix3::new(2.0, 0.1, 0.0, 0.1, 1.5, -0.2, 0.0, -0.2, 1.0);
    let p = PointMass::in_frame(1.0, il, &r).unwrap();
    assert!((p.inertia.trace() - il.trace()).abs() < 1e-14);
    assert!((p.inertia.determinant() - il.determinant()).abs() < 1e-14);
    // kinetic energy of the same angular velocity is frame independent
    let w_local = Vector3::new(0.3, -1.0, 0.7);
    let w_global = r * w_local;
    let e_local = w_local.dot(&(il * w_local));
    let e_global = w_global.dot(&(p.mass_matrix().fixed_view::<3, 3>(3, 3) * w_global));
    assert!((e_local - e_global).abs() < 1e-14);
}

#[test]
fn invalid_point_masses_are_rejected() {
    assert!(matches!(
        PointMass::diagonal(-1.0, [0.0; 3]),
        Err(ElementError::InvalidPointMass { .. })
    ));
    assert!(PointMass::diagonal(1.0, [0.1, -0.1, 0.1]).is_err());
    let asym = Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(PointMass::new(1.0, asym).is_err());
    assert!(PointMass::new(f64::NAN, Matrix3::identity()).is_err());
    // the reference study's 1e-6 masses and inertias are valid
    assert!(PointMass::diagonal(1e-6, [1e-6; 3]).is_ok());
}
