//! Property tests over random element shapes (fixed seed): convex distorted, warped,
//! rotated quadrilaterals and random triangles, thin to thick, small to large.

use crate::element_common::{rigid_modes, scaled_eigenvalues, steel, zero_count};
use fem::element::{ElementError, MassKind, QuadBending, ShellOptions, ShellQuad, ShellTriangle};
use nalgebra::{DMatrix, Point3, Rotation3, SMatrix, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config() -> Config {
    Config {
        cases: 96,
        rng_seed: RngSeed::Fixed(0x5eed_5e11),
        failure_persistence: None,
        ..Config::default()
    }
}

fn check<const D: usize>(
    k: &SMatrix<f64, D, D>,
    m: &SMatrix<f64, D, D>,
    nodes: &[Point3<f64>],
    mass: f64,
) -> Result<(), TestCaseError> {
    let c = Point3::new(0.3, -0.1, 0.2);
    for r in rigid_modes(nodes, &c) {
        let r = SMatrix::<f64, D, 1>::from_column_slice(&r);
        let rel = (k * r).norm() / (k.norm() * r.norm());
        prop_assert!(rel < 1e-10, "rigid mode force {rel:e}");
    }
    for (i, r) in rigid_modes(nodes, &c).iter().take(3).enumerate() {
        let r = SMatrix::<f64, D, 1>::from_column_slice(r);
        let mm = (r.transpose() * m * r)[0];
        prop_assert!(
            ((mm - mass) / mass).abs() < 1e-12,
            "translational mass {i}: {mm} vs {mass}"
        );
    }
    let ev = scaled_eigenvalues(&DMatrix::from_fn(D, D, |i, j| k[(i, j)]));
    let (n, gap) = zero_count(&ev, 1e-9);
    prop_assert_eq!(n, 6, "eigenvalues {:?}", &ev[..8]);
    prop_assert!(gap > 1e-9, "gap {gap:e}");
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_quads(
        l in 0.01f64..1.0,
        d in prop::array::uniform8(-0.25f64..0.25),
        warp in 0.0f64..0.05,
        ang in prop::array::uniform3(-3.0f64..3.0),
        t_rel in 0.005f64..0.1,
        pair in any::<bool>(),
    ) {
        let r = Rotation3::from_euler_angles(ang[0], ang[1], ang[2]);
        let base = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let hs = [1.0, -1.0, 1.0, -1.0];
        let nodes: [Point3<f64>; 4] = std::array::from_fn(|i| {
            let p = Vector3::new(base[i][0] + d[2 * i], base[i][1] + d[2 * i + 1], warp * hs[i]) * l;
            Point3::from(r * p) + Vector3::new(0.5, 0.1, -0.2)
        });
        let opts = ShellOptions {
            quad_bending: if pair { QuadBending::DktPairAverage } else { QuadBending::Dkq },
            ..Default::default()
        };
        let q = match ShellQuad::with_options(nodes, steel(t_rel * l), opts) {
            Ok(q) => q,
            Err(ElementError::NonConvexQuad { .. }) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        };
        let mass = 7800.0 * t_rel * l * q.area();
        check(&q.stiffness(), &q.mass(MassKind::Consistent), &nodes, mass)?;
        check(&q.stiffness(), &q.mass(MassKind::Lumped), &nodes, mass)?;
    }

    #[test]
    fn random_triangles(
        l in 0.01f64..1.0,
        p in prop::array::uniform6(-1.0f64..1.0),
        ang in prop::array::uniform3(-3.0f64..3.0),
        t_rel in 0.005f64..0.1,
    ) {
        let r = Rotation3::from_euler_angles(ang[0], ang[1], ang[2]);
        let nodes: [Point3<f64>; 3] =
            std::array::from_fn(|i| Point3::from(r * Vector3::new(p[2 * i], p[2 * i + 1], 0.0) * l));
        // keep reasonably shaped triangles (smallest angle above ~10°)
        let e = |a: usize, b: usize| (nodes[b] - nodes[a]).norm();
        let area = 0.5 * (nodes[1] - nodes[0]).cross(&(nodes[2] - nodes[0])).norm();
        let longest = e(0, 1).max(e(1, 2)).max(e(2, 0));
        prop_assume!(area > 0.08 * longest * longest);
        let tri = ShellTriangle::new(nodes, steel(t_rel * l)).unwrap();
        let mass = 7800.0 * t_rel * l * tri.area();
        check(&tri.stiffness(), &tri.mass(MassKind::Consistent), &nodes, mass)?;
    }
}
