//! The Craig–Bampton stiffness `K̂` formed from its block identities equals the explicit
//! projection `TᵀKT` (a sparse-times-block product and a GEMM, here the reference) to the
//! solvers' residuals; `M̂` is the explicit projection.

use std::path::Path;

use faer::Mat;
use fem::constraint::Fix;
use fem::eigen::{EigenParams, sym_lower_matmat};
use fem::element::{MassKind, Material, PointMass, ShellSection};
use fem::model::ShellModelBuilder;
use fem::reduce::{InterfacePoint, InterfaceSystem, ModeSelection, craig_bampton};

#[test]
fn k_hat_by_block_identities_equals_explicit_projection() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    let bytes = std::fs::read(&path).unwrap();
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_2k.msh").unwrap();
    let model = ShellModelBuilder::new(mesh, ShellSection::new(1e-3, Material::steel_reference()))
        .build()
        .unwrap();
    let mass = PointMass::diagonal(1e-6, [1e-6; 3]).unwrap();
    let mut pts: Vec<InterfacePoint> = [
        "spring_top_left",
        "spring_top_right",
        "damper_bottom_left",
        "damper_bottom_right",
    ]
    .iter()
    .map(|g| InterfacePoint::node(g).with_mass(mass))
    .collect();
    // and a spider, so the transformation is not the identity
    let g = model.mesh.group("top").unwrap();
    let c = g.nodes.iter().fold(nalgebra::Vector3::zeros(), |a, &n| {
        a + model.mesh.nodes[n as usize].coords
    }) / g.nodes.len() as f64;
    pts.push(InterfacePoint::spider("hub", [c.x, c.y, c.z], 0.05));
    let feet = vec![Fix::parse("feet").unwrap()];
    let sys = InterfaceSystem::new(&model, &pts, &feet, MassKind::Consistent).unwrap();
    let cb = craig_bampton(
        &sys,
        &model,
        ModeSelection::Count(8),
        &EigenParams::default(),
    )
    .unwrap();
    let nn = cb.t.ncols();
    let nb = cb.n_boundary;
    assert_eq!(nn, nb + 8);
    let project = |a: &faer::sparse::SparseColMat<usize, f64>| {
        let mut at = Mat::<f64>::zeros(sys.n, nn);
        sym_lower_matmat(a.as_ref(), cb.t.as_ref(), at.as_mut(), faer::Par::Seq);
        cb.t.transpose() * &at
    };
    let (k_ref, m_ref) = (project(&sys.k), project(&sys.m));
    let max_abs = |a: &Mat<f64>, r: std::ops::Range<usize>, c: std::ops::Range<usize>| {
        let mut m = 0.0f64;
        for i in r {
            for j in c.clone() {
                m = m.max(a[(i, j)].abs());
            }
        }
        m
    };
    let diff = |a: &Mat<f64>, b: &Mat<f64>| Mat::from_fn(nn, nn, |i, j| a[(i, j)] - b[(i, j)]);
    let dk = diff(&cb.k_hat, &k_ref);
    // interface block: the Schur complement, to round-off of the constraint solve
    let e_bb = max_abs(&dk, 0..nb, 0..nb) / max_abs(&k_ref, 0..nb, 0..nb);
    assert!(e_bb < 1e-9, "K̂_bb: {e_bb:e}");
    // modal block and coupling: to the Lanczos residual (tolerance 1e-8) of the largest ω²
    let kmax = max_abs(&k_ref, nb..nn, nb..nn);
    let e_mm = max_abs(&dk, nb..nn, nb..nn) / kmax;
    assert!(e_mm < 1e-7, "K̂_φφ: {e_mm:e}");
    let e_bm = max_abs(&dk, 0..nb, nb..nn) / kmax.max(max_abs(&k_ref, 0..nb, 0..nb));
    assert!(e_bm < 1e-7, "K̂_bφ: {e_bm:e}");
    // M̂ is the explicit projection
    let e_m = max_abs(&diff(&cb.m_hat, &m_ref), 0..nn, 0..nn) / max_abs(&m_ref, 0..nn, 0..nn);
    assert!(e_m < 1e-12, "M̂: {e_m:e}");
}
