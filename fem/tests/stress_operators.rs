//! The batched centroid stress operators (`centroid_stress_operator`, the stress modes'
//! `StressOperators`) against the per-element recovery from a displacement field
//! (`stress_at_centroid`, `element_stress`): the same linear map, so equal to round-off.

use std::path::Path;

use faer::Mat;
use fem::element::{Material, QuadBending, ShellOptions, ShellQuad, ShellSection, ShellTriangle};
use fem::model::{ShellElement, ShellModelBuilder};
use fem::reduce::StressOperators;
use fem::reduce::stress_modes::{STRESS_COMPONENTS, components, element_stress};
use nalgebra::{Point3, SVector};

/// xorshift64 in [−0.5, 0.5), seeded.
fn rng(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Displacements of mm and rotations of mrad, as in a mode shape.
fn field(rnd: &mut impl FnMut() -> f64, i: usize) -> f64 {
    if i % 6 < 3 {
        1e-3 * rnd()
    } else {
        1e-2 * rnd()
    }
}

/// `max_c |a_c − b_c| / max_c |b_c|`.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    err / scale
}

/// Every element of the 2k cabinet: `S_e u` equals the direct recovery to 1e-12 relative,
/// for three random fields; and `StressOperators` holds exactly `S_e`.
#[test]
fn cabinet_operators_equal_per_element_recovery() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    let bytes = std::fs::read(&path).unwrap();
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_2k.msh").unwrap();
    let model = ShellModelBuilder::new(mesh, ShellSection::new(1e-3, Material::steel_reference()))
        .build()
        .unwrap();
    let ops = StressOperators::new(&model);
    let nf = 6 * model.mesh.nodes.len();
    let mut rnd = rng(0xC0FF_EE00_1234_5678);
    let mut worst = 0.0f64;
    for _ in 0..3 {
        let u: Vec<f64> = (0..nf).map(|i| field(&mut rnd, i)).collect();
        for k in 0..model.elements.len() {
            let direct = components(&element_stress(&model, k, &u));
            let nodes = model.element_nodes(k);
            let ue: Vec<f64> = (0..6 * nodes.len())
                .map(|d| u[6 * nodes[d / 6] as usize + d % 6])
                .collect();
            let s = ops.element(k);
            assert_eq!(s.len(), STRESS_COMPONENTS * ue.len());
            let mut by_op = [0.0; STRESS_COMPONENTS];
            for (sd, ud) in s.chunks_exact(STRESS_COMPONENTS).zip(&ue) {
                for c in 0..STRESS_COMPONENTS {
                    by_op[c] += sd[c] * ud;
                }
            }
            let e = rel(&by_op, &direct);
            assert!(e <= 1e-12, "element {k}: relative difference {e:e}");
            worst = worst.max(e);
            // the stored map is the element's own operator
            let own: Vec<f64> = match &model.elements[k] {
                ShellElement::Quad(q) => q.centroid_stress_operator().as_slice().to_vec(),
                ShellElement::Triangle(t) => t.centroid_stress_operator().as_slice().to_vec(),
            };
            assert_eq!(own.as_slice(), s);
        }
    }
    assert!(worst > 0.0 || model.elements.is_empty());
}

/// `StressOperators::apply` to many shapes at once equals the per-element recovery of each
/// shape (stored as f32: 2e-7 of the largest stress), including a non-contiguous view.
#[test]
fn batched_apply_equals_per_shape_recovery() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    let bytes = std::fs::read(&path).unwrap();
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_2k.msh").unwrap();
    let model = ShellModelBuilder::new(mesh, ShellSection::new(1e-3, Material::steel_reference()))
        .build()
        .unwrap();
    let nf = 6 * model.mesh.nodes.len();
    let nm = 5;
    let mut rnd = rng(0x5EED_0042);
    let shapes = Mat::<f64>::from_fn(nf, nm, |i, _| field(&mut rnd, i));
    let ops = StressOperators::new(&model);
    let sm = ops.apply(&model, shapes.as_ref());
    // a row-major copy (row stride ≠ 1) gives identical values
    let t = shapes.transpose().to_owned();
    let sm_t = ops.apply(&model, t.transpose());
    assert_eq!(sm.values, sm_t.values);
    let ne = model.elements.len();
    for i in 0..nm {
        let u: Vec<f64> = shapes.col(i).iter().copied().collect();
        let mut direct = Vec::with_capacity(ne * 6);
        let mut stored = Vec::with_capacity(ne * 6);
        for e in 0..ne {
            direct.extend(components(&element_stress(&model, e, &u)));
            let base = (i * ne + e) * STRESS_COMPONENTS;
            stored.extend(sm.values[base..base + 6].iter().map(|&v| f64::from(v)));
        }
        let e = rel(&stored, &direct);
        assert!(e <= 2e-7, "shape {i}: relative difference {e:e}");
    }
}

/// Single elements in every formulation (DKQ and DKT-pair bending, warped with and without
/// the link correction, triangle): operator times displacement equals the recovery.
#[test]
fn element_operators_equal_recovery_every_formulation() {
    let sec = ShellSection::new(1.2e-3, Material::steel_reference());
    // a warped, skewed, rotated quad
    let quad = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.11, 0.02, 0.004),
        Point3::new(0.13, 0.09, -0.003),
        Point3::new(-0.01, 0.08, 0.005),
    ]
    .map(|p| Point3::new(0.3 * p.x + 0.9 * p.z, p.y, -0.9 * p.x + 0.3 * p.z + 0.1));
    let mut rnd = rng(0xABCD);
    for bending in [QuadBending::Dkq, QuadBending::DktPairAverage] {
        for warping_correction in [true, false] {
            let opts = ShellOptions {
                quad_bending: bending,
                warping_correction,
                ..ShellOptions::default()
            };
            let q = ShellQuad::with_options(quad, sec, opts).unwrap();
            let s = q.centroid_stress_operator();
            for _ in 0..5 {
                let u = SVector::<f64, 24>::from_fn(|i, _| field(&mut rnd, i));
                let a = s * u;
                let b = components(&q.stress_at_centroid(&u));
                let e = rel(a.as_slice(), &b);
                assert!(e <= 1e-12, "{bending:?}, links {warping_correction}: {e:e}");
            }
        }
    }
    let t = ShellTriangle::new([quad[0], quad[1], quad[2]], sec).unwrap();
    let s = t.centroid_stress_operator();
    for _ in 0..5 {
        let u = SVector::<f64, 18>::from_fn(|i, _| field(&mut rnd, i));
        let e = rel((s * u).as_slice(), &components(&t.stress_at_centroid(&u)));
        assert!(e <= 1e-12, "triangle: {e:e}");
    }
}
