//! Craig–Bampton reduction: rigid spiders, exactness identities of the reduced body against
//! full-model solves, convergence, mass properties, stress modes and the file format.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas
use std::path::Path;

use faer::Mat;
use fem::constraint::Fix;
use fem::eigen::{EigenParams, FactorKind, ShiftedSymbolic, solve_sparse};
use fem::element::{MassKind, Material, PointMass, ShellSection};
use fem::mesh::Mesh;
use fem::model::{ShellModel, ShellModelBuilder};
use fem::reduce::craig_bampton::orthonormalise;
use fem::reduce::stress_modes::{components, element_stress};
use fem::reduce::{
    BodyError, Damping, FORMAT_VERSION, InterfacePoint, InterfaceSystem, MeshSource, ModeSelection,
    ReduceError, ReduceOptions, ReducedBody, adams_default_ratio, craig_bampton, damping_ratios,
    fnv1a64, reduce,
};

use crate::modal::plate_mesh;
use fem::modal::{ModalOptions, modal};

const INTERFACE_GROUPS: [&str; 4] = [
    "spring_top_left",
    "spring_top_right",
    "damper_bottom_left",
    "damper_bottom_right",
];

fn cabinet() -> (Mesh, Vec<u8>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    let bytes = std::fs::read(&path).unwrap();
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_2k.msh").unwrap();
    (mesh, bytes)
}

fn steel(t: f64) -> ShellSection {
    ShellSection::new(t, Material::steel_reference())
}

fn cabinet_model() -> (ShellModel, Vec<u8>) {
    let (mesh, bytes) = cabinet();
    (
        ShellModelBuilder::new(mesh, steel(1e-3)).build().unwrap(),
        bytes,
    )
}

/// The four node interface points (with the reference study's Mass21 of 1e-6) and a spider
/// at the middle of the top panel.
fn cabinet_interface(model: &ShellModel) -> Vec<InterfacePoint> {
    let mass = PointMass::diagonal(1e-6, [1e-6; 3]).unwrap();
    let mut pts: Vec<InterfacePoint> = INTERFACE_GROUPS
        .iter()
        .map(|g| InterfacePoint::node(g).with_mass(mass))
        .collect();
    // centre of the top panel: mean of its nodes, pushed to the panel's height
    let g = model.mesh.group("top").unwrap();
    let mut c = nalgebra::Vector3::zeros();
    for &n in &g.nodes {
        c += model.mesh.nodes[n as usize].coords;
    }
    c /= g.nodes.len() as f64;
    pts.push(InterfacePoint::spider("top_centre", [c.x, c.y, c.z], 0.05).with_mass(mass));
    pts
}

fn feet() -> Vec<Fix> {
    vec![Fix::parse("feet").unwrap()]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// Lowest `n` eigenvalues of a dense symmetric-definite pencil (reference).
fn dense_pencil(k: &Mat<f64>, m: &Mat<f64>, n: usize) -> Vec<f64> {
    let (_, l, _) = orthonormalise(k, m, 1e-10).unwrap();
    l[..n].to_vec()
}

fn block(a: &[f64], n: usize, from: usize) -> Mat<f64> {
    Mat::from_fn(n - from, n - from, |i, j| a[(from + i) * n + from + j])
}

#[test]
fn spider_transformation_keeps_the_six_rigid_body_motions() {
    // Free plate with a spider above its centre: K' r = 0 for every rigid motion r of the new
    // DOFs (master DOFs moving rigidly with the rest), to round-off of ‖K'‖.
    let mesh = plate_mesh(8, 6, 0.4, 0.3, false);
    let model = ShellModelBuilder::new(mesh, steel(2e-3)).build().unwrap();
    let p = InterfacePoint::spider("hub", [0.2, 0.15, 0.02], 0.08);
    let sys = InterfaceSystem::new(&model, &[p], &[], MassKind::Consistent).unwrap();
    assert!(sys.points[0].slaves.len() >= 4);
    let n_slave = sys.points[0].slaves.len();
    assert_eq!(sys.n, 6 * (model.mesh.nodes.len() - n_slave) + 6);
    let x = sys.points[0].position;
    // rigid motion in the new numbering: expand() of a candidate must equal the rigid field
    let coords: Vec<[f64; 3]> = model.mesh.nodes.iter().map(|p| [p.x, p.y, p.z]).collect();
    let r_full = fem::eigen::rigid_body_influence(&coords, [x.x, x.y, x.z]);
    let b0 = sys.boundary_start[0];
    for d in 0..6 {
        // new DOFs: retained node DOFs from r_full, master DOFs = unit motion d at the point
        // retained DOFs are numbered in node order (the plate has no inactive node)
        let mut v = vec![0.0; sys.n];
        let mut k = 0;
        for (node, _) in model.mesh.nodes.iter().enumerate() {
            if sys.points[0].slaves.contains(&(node as u32)) {
                continue;
            }
            for c in 0..6 {
                v[k] = r_full[(6 * node + c, d)];
                k += 1;
            }
        }
        v[b0 + d] = 1.0;
        let u = sys.expand(&v);
        for f in 0..u.len() {
            assert!(
                (u[f] - r_full[(f, d)]).abs() < 1e-14,
                "expand of rigid {d} at {f}"
            );
        }
        let mut kv = Mat::<f64>::zeros(sys.n, 1);
        let vm = Mat::from_fn(sys.n, 1, |i, _| v[i]);
        fem::eigen::sym_lower_matmat(sys.k.as_ref(), vm.as_ref(), kv.as_mut(), faer::Par::Seq);
        let kmax = sys.k.val().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let res = (0..sys.n).fold(0.0f64, |a, i| a.max(kv[(i, 0)].abs()));
        assert!(
            res < 1e-9 * kmax,
            "rigid motion {d}: ‖K'r‖∞ = {res:e}, max|K| = {kmax:e}"
        );
    }
}

#[test]
fn spider_without_nodes_and_bad_points_are_refused() {
    let mesh = plate_mesh(4, 4, 0.4, 0.4, false);
    let model = ShellModelBuilder::new(mesh, steel(2e-3)).build().unwrap();
    let far = InterfacePoint::spider("far", [5.0, 5.0, 5.0], 0.1);
    match InterfaceSystem::new(&model, &[far], &[], MassKind::Consistent) {
        Err(ReduceError::NoNodeInRadius { name, radius, .. }) => {
            assert_eq!(name, "far");
            assert_eq!(radius, 0.1);
        }
        other => panic!("expected NoNodeInRadius, got {other:?}"),
    }
    // a line group is not a single node
    let line = InterfacePoint::node("x0");
    assert!(matches!(
        InterfaceSystem::new(&model, &[line], &[], MassKind::Consistent),
        Err(ReduceError::Interface(_))
    ));
    // a spider reaching a clamped node
    let p = InterfacePoint::spider("edge", [0.0, 0.2, 0.0], 0.05);
    assert!(matches!(
        InterfaceSystem::new(&model, &[p], &feet_plate(), MassKind::Consistent),
        Err(ReduceError::Interface(_))
    ));
}

fn feet_plate() -> Vec<Fix> {
    vec![Fix::parse("x0").unwrap()]
}

#[test]
fn clamped_interface_gives_the_full_clamped_frequencies() {
    // Reduced model with the interface DOFs also held: the fixed-interface block of K̂, M̂.
    // Reference: the full model with feet, the interface nodes and every spider slave node
    // clamped (holding the spider master holds its slaves).
    let (model, bytes) = cabinet_model();
    let pts = cabinet_interface(&model);
    let sys = InterfaceSystem::new(&model, &pts, &feet(), MassKind::Consistent).unwrap();
    let cb = craig_bampton(
        &sys,
        &model,
        ModeSelection::Count(10),
        &EigenParams::default(),
    )
    .unwrap();
    let nb = cb.n_boundary;
    assert_eq!(nb, 30);
    let nn = nb + cb.n_modes;
    let kb = Mat::from_fn(nn - nb, nn - nb, |i, j| cb.k_hat[(nb + i, nb + j)]);
    let mb = Mat::from_fn(nn - nb, nn - nb, |i, j| cb.m_hat[(nb + i, nb + j)]);
    let reduced = dense_pencil(&kb, &mb, 10);

    let mut fixed = fem::constraint::fixed_dofs(&model.mesh, &feet()).unwrap();
    for p in &sys.points {
        let nodes: Vec<u32> = match p.node {
            Some(n) => vec![n],
            None => p.slaves.clone(),
        };
        for n in nodes {
            for k in 0..6 {
                fixed[6 * n as usize + k] = true;
            }
        }
    }
    let asm = fem::assembly::Assembler::new(&model, &fixed).unwrap();
    let k = asm.assemble(&model, fem::assembly::Operator::Stiffness);
    // the interface point masses sit on held DOFs: they do not enter
    let m = asm.assemble(&model, fem::assembly::Operator::Mass(MassKind::Consistent));
    let full = solve_sparse(
        k.as_ref(),
        m.as_ref(),
        &EigenParams {
            n_modes: 10,
            ..Default::default()
        },
    )
    .unwrap();
    for i in 0..10 {
        let e = rel(reduced[i], full.eigenvalues[i]);
        assert!(
            e < 1e-8,
            "mode {i}: reduced {} full {} (rel {e:e})",
            reduced[i],
            full.eigenvalues[i]
        );
    }
    // the same through reduce(): the body's record of the fixed-interface frequencies
    let opts = ReduceOptions {
        interface: pts,
        ground: feet(),
        modes: ModeSelection::Count(10),
        stress_modes: false,
        ..Default::default()
    };
    let (body, _) = reduce(
        &model,
        &opts,
        MeshSource::from_bytes("cabinet_2k.msh", &bytes),
    )
    .unwrap();
    let n = body.n_modes();
    let kb = block(&body.cb_stiffness, n, 30);
    let mb = block(&body.cb_mass, n, 30);
    let again = dense_pencil(&kb, &mb, 10);
    for i in 0..10 {
        assert!(rel(again[i], full.eigenvalues[i]) < 1e-8);
        let f = full.frequencies_hz[i];
        assert!(rel(body.fixed_interface_hz[i], f) < 1e-8);
    }
}

/// Relative frequency errors of the first six modes of the reduced body against the full
/// model (feet clamped, interface free) for 5, 10 and 20 fixed-interface modes; a table.
fn convergence(model: &ShellModel, bytes: &[u8], pts: &[InterfacePoint]) -> (Vec<f64>, String) {
    let sys = InterfaceSystem::new(model, pts, &feet(), MassKind::Consistent).unwrap();
    let full = solve_sparse(
        sys.k.as_ref(),
        sys.m.as_ref(),
        &EigenParams {
            n_modes: 6,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(full.n_rigid, 0);
    let mut table = format!(
        "full model (Hz): {:?}\nfixed-interface modes | relative frequency error of modes 1..6\n",
        full.frequencies_hz
    );
    let mut worst = Vec::new();
    for nm in [5usize, 10, 20] {
        let opts = ReduceOptions {
            interface: pts.to_vec(),
            ground: feet(),
            modes: ModeSelection::Count(nm),
            stress_modes: false,
            ..Default::default()
        };
        let (body, _) = reduce(model, &opts, MeshSource::from_bytes("c", bytes)).unwrap();
        assert!(
            body.modes.iter().all(|m| !m.rigid_body),
            "feet clamped: no rigid modes"
        );
        let mut w = 0.0f64;
        table.push_str(&format!("{nm:>21} |"));
        for i in 0..6 {
            let e = (body.modes[i].eigenvalue - full.eigenvalues[i]) / full.eigenvalues[i];
            // Rayleigh–Ritz: the reduced eigenvalues are upper bounds
            assert!(
                e > -1e-9,
                "mode {i} with {nm} modes below the full one ({e:e})"
            );
            let ef = rel(body.modes[i].frequency_hz, full.frequencies_hz[i]);
            table.push_str(&format!(" {ef:9.2e}"));
            w = w.max(ef);
        }
        table.push_str(&format!(
            "  (highest fixed-interface mode {:.1} Hz)\n",
            body.fixed_interface_hz.last().unwrap()
        ));
        worst.push(w);
    }
    assert!(worst[1] <= worst[0] && worst[2] <= worst[1], "{worst:?}");
    (worst, table)
}

#[test]
fn free_interface_frequencies_converge_with_fixed_interface_modes() {
    let (model, bytes) = cabinet_model();
    let mut pts = cabinet_interface(&model);
    // the four node interface points of the issue: within 0.5 % with 20 modes
    let spider = pts.pop().unwrap();
    let (worst, table) = convergence(&model, &bytes, &pts);
    eprintln!("cabinet_2k, 4 node interface points\n{table}");
    assert!(
        worst[2] < 5e-3,
        "20 modes: worst relative frequency error {}",
        worst[2]
    );
    // with a rigid spider on the top panel as well: slower, still monotone from above
    pts.push(spider);
    let (worst, table) = convergence(&model, &bytes, &pts);
    eprintln!("cabinet_2k, 4 node points + spider (r = 5 cm) on the top panel\n{table}");
    assert!(worst[2] < 2e-2, "20 modes with the spider: {}", worst[2]);
}

/// Full static solve K' u = F on the interface system.
fn full_static(sys: &InterfaceSystem, f: &[f64]) -> Vec<f64> {
    let sym = ShiftedSymbolic::new(sys.k.as_ref(), sys.m.as_ref(), &Default::default()).unwrap();
    let fac = sym
        .factor(
            sys.k.as_ref(),
            sys.m.as_ref(),
            0.0,
            FactorKind::Llt,
            1e-13,
            faer::Par::Seq,
        )
        .unwrap();
    let mut x = Mat::from_fn(sys.n, 1, |i, _| f[i]);
    fac.solve_in_place(x.as_mut(), faer::Par::Seq);
    (0..sys.n).map(|i| x[(i, 0)]).collect()
}

/// A seeded load at the interface DOFs (N, N·m).
fn interface_load(nb: usize) -> Vec<f64> {
    let mut s: u64 = 0x1234_5678;
    (0..nb)
        .map(|k| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
            if k % 6 < 3 { 100.0 * r } else { 5.0 * r }
        })
        .collect()
}

#[test]
fn static_interface_load_is_exact_in_displacement_and_stress() {
    let (model, bytes) = cabinet_model();
    let pts = cabinet_interface(&model);
    let opts = ReduceOptions {
        interface: pts.clone(),
        ground: feet(),
        modes: ModeSelection::Count(8),
        ..Default::default()
    };
    let (body, _) = reduce(&model, &opts, MeshSource::from_bytes("c", &bytes)).unwrap();
    let sys = InterfaceSystem::new(&model, &pts, &feet(), MassKind::Consistent).unwrap();
    let b = sys.boundary();
    let fb = interface_load(b.len());
    let mut f = vec![0.0; sys.n];
    for (k, &d) in b.iter().enumerate() {
        f[d] = fb[k];
    }
    let u = full_static(&sys, &f);
    // reduced: q_j = (Σ_r ψ_rj F_r) / ω_j²,  u_b = Σ_j ψ_bj q_j
    let n = body.n_modes();
    let q: Vec<f64> = (0..n)
        .map(|j| {
            let g: f64 = (0..b.len())
                .map(|r| body.interface_rows[r * n + j] * fb[r])
                .sum();
            g / body.modes[j].eigenvalue
        })
        .collect();
    let umax = b.iter().fold(0.0f64, |a, &d| a.max(u[d].abs()));
    for (r, &d) in b.iter().enumerate() {
        let ur: f64 = (0..n).map(|j| body.interface_rows[r * n + j] * q[j]).sum();
        assert!(
            (ur - u[d]).abs() < 1e-8 * umax,
            "interface DOF {r}: reduced {ur:e}, full {:e}",
            u[d]
        );
    }
    // stress by modal superposition of the stress modes against the full model's stress
    let uf = sys.expand(&u);
    let sm = body.stress_modes.as_ref().unwrap();
    assert_eq!(sm.n_elements(), model.elements.len());
    let full_s: Vec<[f64; 6]> = (0..model.elements.len())
        .map(|k| components(&element_stress(&model, k, &uf)))
        .collect();
    let smax = full_s.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(smax > 0.0);
    let mut worst = 0.0f64;
    for (k, fs) in full_s.iter().enumerate() {
        let rs = sm.superpose(k, &q);
        for c in 0..6 {
            worst = worst.max((rs[c] - fs[c]).abs());
        }
    }
    // f32 storage: about 1e-7 of each modal stress; the superposition sums N of them
    assert!(
        worst < 2e-5 * smax,
        "stress: worst {worst:e} of max {smax:e}"
    );
}

#[test]
fn mass_properties_equal_the_full_model() {
    // flat rectangular plate: the model's lumped-centroid centre of mass is exact there
    let mesh = plate_mesh(10, 6, 0.5, 0.3, false);
    let model = ShellModelBuilder::new(mesh, steel(1.5e-3)).build().unwrap();
    let pm = PointMass::diagonal(0.2, [1e-4; 3]).unwrap();
    let pts = vec![
        InterfacePoint::spider("a", [0.1, 0.1, 0.03], 0.06).with_mass(pm),
        InterfacePoint::spider("b", [0.4, 0.2, -0.02], 0.06),
    ];
    let opts = ReduceOptions {
        interface: pts,
        modes: ModeSelection::Count(6),
        stress_modes: false,
        ..Default::default()
    };
    // free body (no ground): six rigid-body modes
    let (body, _) = reduce(&model, &opts, MeshSource::default()).unwrap();
    let mp = body.mass_properties;
    let m_full = model.total_mass() + 0.2;
    assert!(rel(mp.mass, m_full) < 1e-12, "{} vs {m_full}", mp.mass);
    let c0 = model.centre_of_mass();
    let cm = [
        (c0.x * model.total_mass() + 0.1 * 0.2) / m_full,
        (c0.y * model.total_mass() + 0.1 * 0.2) / m_full,
        (c0.z * model.total_mass() + 0.03 * 0.2) / m_full,
    ];
    for d in 0..3 {
        assert!((mp.centre_of_mass[d] - cm[d]).abs() < 1e-12, "com {d}");
    }
    assert_eq!(body.modes.iter().filter(|m| m.rigid_body).count(), 6);
    // the reduced mass matrix carries the same rigid-body mass: r̂ = [R_b; 0]
    let n = body.n_modes();
    for d in 0..3 {
        let mut r = vec![0.0; n];
        for p in 0..2 {
            r[6 * p + d] = 1.0;
        }
        let mut mr = 0.0;
        for i in 0..n {
            for j in 0..n {
                mr += r[i] * body.cb_mass[i * n + j] * r[j];
            }
        }
        assert!(rel(mr, m_full) < 1e-10, "direction {d}: {mr} vs {m_full}");
    }
    // unit modal mass, diagonal stiffness
    for i in 0..n {
        for j in 0..n {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((body.modal_mass[i * n + j] - want).abs() < 1e-9);
            if i != j {
                let s = body.modal_stiffness[i * n + j].abs();
                let scale = body.modes[n - 1].eigenvalue;
                assert!(s < 1e-9 * scale, "K̂ off-diagonal ({i},{j}) = {s:e}");
            }
        }
    }
    // and the cabinet's total mass (consistent mass is exact for any flat quad)
    let (cab, bytes) = cabinet_model();
    let opts = ReduceOptions {
        interface: INTERFACE_GROUPS
            .iter()
            .map(|g| InterfacePoint::node(g))
            .collect(),
        ground: feet(),
        modes: ModeSelection::Count(2),
        stress_modes: false,
        ..Default::default()
    };
    let (b2, _) = reduce(&cab, &opts, MeshSource::from_bytes("c", &bytes)).unwrap();
    assert!(rel(b2.mass_properties.mass, cab.total_mass()) < 1e-10);
}

#[test]
fn cutoff_selects_the_modes_below_it_and_damping_follows_adams() {
    let (model, bytes) = cabinet_model();
    let interface: Vec<InterfacePoint> = INTERFACE_GROUPS
        .iter()
        .map(|g| InterfacePoint::node(g))
        .collect();
    let base = ReduceOptions {
        interface,
        ground: feet(),
        modes: ModeSelection::Count(12),
        stress_modes: false,
        ..Default::default()
    };
    let (b12, i12) = reduce(&model, &base, MeshSource::from_bytes("c", &bytes)).unwrap();
    // a count of modes: the Sturm check factors K_ii − σ_c M_ii once at the end
    assert_eq!(i12.eigen.factorizations, 1);
    let fc = 0.5 * (b12.fixed_interface_hz[6] + b12.fixed_interface_hz[7]);
    let cut = ReduceOptions {
        modes: ModeSelection::Cutoff(fc),
        ..base.clone()
    };
    let (bc, ic) = reduce(&model, &cut, MeshSource::from_bytes("c", &bytes)).unwrap();
    assert_eq!(bc.fixed_interface_hz.len(), 7);
    // a cutoff: the inertia at the cutoff, which counted the modes, is the Sturm check
    assert_eq!(ic.eigen.factorizations, 0);
    assert_eq!(ic.eigen.sturm_count, 7);
    let sigma = (2.0 * std::f64::consts::PI * fc).powi(2);
    assert_eq!(ic.eigen.sturm_shift, sigma);
    for (a, b) in bc.fixed_interface_hz.iter().zip(&b12.fixed_interface_hz) {
        assert!(rel(*a, *b) < 1e-9, "{a} vs {b}");
    }
    for m in &b12.modes {
        assert_eq!(m.damping_ratio, adams_default_ratio(m.frequency_hz));
    }
    assert_eq!(adams_default_ratio(99.9), 0.01);
    assert_eq!(adams_default_ratio(100.0), 0.1);
    assert_eq!(adams_default_ratio(999.0), 0.1);
    assert_eq!(adams_default_ratio(1000.0), 1.0);
    assert_eq!(
        damping_ratios(&Damping::Ratio(0.02), &[1.0, 2.0]).unwrap(),
        vec![0.02; 2]
    );
    assert!(matches!(
        damping_ratios(&Damping::PerMode(vec![0.01]), &[1.0, 2.0]),
        Err(ReduceError::Damping(_))
    ));
    assert!(damping_ratios(&Damping::Ratio(-0.1), &[1.0]).is_err());
}

#[test]
fn file_round_trip_and_typed_errors() {
    let (model, bytes) = cabinet_model();
    let opts = ReduceOptions {
        interface: cabinet_interface(&model),
        ground: feet(),
        modes: ModeSelection::Count(4),
        damping: Damping::Ratio(0.02),
        ..Default::default()
    };
    let (body, _) = reduce(
        &model,
        &opts,
        MeshSource::from_bytes("cabinet_2k.msh", &bytes),
    )
    .unwrap();
    assert_eq!(body.mesh.hash, fnv1a64(&bytes));
    let file = body.to_bytes();
    let back = ReducedBody::from_bytes_with_mesh(&file, &bytes).unwrap();
    assert_eq!(back, body);
    assert_eq!(back.interface[4].name, "top_centre");
    assert!(back.interface[4].n_spider_nodes > 0);
    assert!(back.modes.iter().all(|m| m.damping_ratio == 0.02));
    // through a file
    let dir = std::env::temp_dir().join(format!("drumvib-reduce-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("body.rb");
    body.save(&path).unwrap();
    assert_eq!(ReducedBody::load(&path).unwrap(), body);
    std::fs::remove_dir_all(&dir).unwrap();

    // corrupted payload byte
    let mut bad = file.clone();
    let mid = 20 + (bad.len() - 28) / 2;
    bad[mid] ^= 0x40;
    assert!(matches!(
        ReducedBody::from_bytes(&bad),
        Err(BodyError::Corrupted { .. })
    ));
    // wrong version
    let mut bad = file.clone();
    bad[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    match ReducedBody::from_bytes(&bad) {
        Err(BodyError::UnsupportedVersion { found, supported }) => {
            assert_eq!(found, FORMAT_VERSION + 1);
            assert_eq!(supported, FORMAT_VERSION);
        }
        other => panic!("expected UnsupportedVersion, got {other:?}"),
    }
    // not a body file, truncated
    assert!(matches!(
        ReducedBody::from_bytes(&bytes),
        Err(BodyError::BadMagic { .. })
    ));
    assert!(matches!(
        ReducedBody::from_bytes(&file[..file.len() - 3]),
        Err(BodyError::Truncated { .. })
    ));
    // changed mesh
    let mut mesh2 = bytes.clone();
    let last = mesh2.len() - 2;
    mesh2[last] ^= 1;
    match ReducedBody::from_bytes_with_mesh(&file, &mesh2) {
        Err(BodyError::MeshHashMismatch { file, expected, .. }) => {
            assert_eq!(file, "cabinet_2k.msh");
            assert_eq!(expected, fnv1a64(&bytes));
        }
        other => panic!("expected MeshHashMismatch, got {other:?}"),
    }
    // FNV-1a 64 reference values (Fowler–Noll–Vo test vectors)
    assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
    assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
}

/// Timing on the 37k-quad cabinet (4 node interface points, 20 fixed-interface modes); run
/// with `cargo test -p fem --release -- --ignored reduce::cabinet_37k --nocapture`.
#[test]
#[ignore = "timing on the 37k cabinet: about 100 s with the eigen-solver on main"]
fn cabinet_37k_reduction_timing() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_37k.msh");
    let bytes = std::fs::read(&path).unwrap();
    let t0 = std::time::Instant::now();
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_37k.msh").unwrap();
    let model = ShellModelBuilder::new(mesh, steel(1e-3)).build().unwrap();
    let read_s = t0.elapsed().as_secs_f64();
    let opts = ReduceOptions {
        interface: INTERFACE_GROUPS
            .iter()
            .map(|g| {
                InterfacePoint::node(g).with_mass(PointMass::diagonal(1e-6, [1e-6; 3]).unwrap())
            })
            .collect(),
        ground: feet(),
        modes: ModeSelection::Count(20),
        eigen: EigenParams {
            // the default basis (54 columns) and residual target 1e-8 do not converge here in
            // 100 restarts with the eigen-solver on main (15 of 20 modes)
            max_basis: Some(96),
            residual_target: 1e-7,
            ..Default::default()
        },
        ..Default::default()
    };
    let (body, info) = reduce(
        &model,
        &opts,
        MeshSource::from_bytes("cabinet_37k.msh", &bytes),
    )
    .unwrap();
    let t1 = std::time::Instant::now();
    let file = body.to_bytes();
    let back = ReducedBody::from_bytes_with_mesh(&file, &bytes).unwrap();
    let load_s = t1.elapsed().as_secs_f64();
    assert_eq!(back.n_modes(), 44);
    eprintln!(
        "read+model {read_s:.2} s; reduce {info:?}; file {} bytes, save+load {load_s:.3} s; first modes {:?}",
        file.len(),
        body.modes
            .iter()
            .take(6)
            .map(|m| m.frequency_hz)
            .collect::<Vec<_>>()
    );
}

/// With more than 24 shapes the stress modes are built from each element's linear stress map
/// (24 unit displacements) instead of one element evaluation per shape: the two must agree to
/// round-off (stored as f32) with direct evaluations of every shape.
#[test]
fn stress_modes_by_element_operator_equal_direct_evaluation() {
    use fem::reduce::stress_modes;
    let (model, _) = cabinet_model();
    let nf = 6 * model.mesh.nodes.len();
    let mut seed = 0x51A7_u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let nm = 30;
    let shapes = Mat::<f64>::from_fn(nf, nm, |i, _| {
        // displacements of mm and rotations of mrad, as in a mode shape
        if i % 6 < 3 {
            1e-3 * rnd()
        } else {
            1e-2 * rnd()
        }
    });
    let sm = stress_modes(&model, shapes.as_ref());
    let ne = model.elements.len();
    assert_eq!(sm.n_modes, nm);
    let mut worst = 0.0f64;
    for i in [0usize, 7, 29] {
        let u: Vec<f64> = shapes.col(i).iter().copied().collect();
        let mut scale = 0.0f64;
        let mut err = 0.0f64;
        for e in 0..ne {
            let d = components(&element_stress(&model, e, &u));
            let mut q = vec![0.0; nm];
            q[i] = 1.0;
            let s = sm.superpose(e, &q);
            for c in 0..6 {
                scale = scale.max(d[c].abs());
                err = err.max((s[c] - d[c]).abs());
            }
        }
        worst = worst.max(err / scale);
    }
    // f32 storage: about 6e-8 of the largest stress
    assert!(worst <= 2e-7, "relative difference {worst:e}");
}

/// A free body on a single interface point (NAFEMS FV12's 10 m plate, 0.05 m, reference steel,
/// held by nothing): the reduced stiffness's rigid block is zero only to the rounding of
/// `K_bb − K_bi K_ii⁻¹ K_ib`, which once made `K̂ − σM̂` indefinite at the small shift of the
/// reduced eigenproblem ("not positive definite" at DOF 0). Six rigid-body modes and positive
/// elastic ones come out, each an upper bound of the free plate's frequency (a Ritz space).
#[test]
fn free_body_on_one_interface_point_has_six_rigid_modes() {
    let mesh = plate_mesh(8, 8, 10.0, 10.0, false);
    let model = ShellModelBuilder::new(mesh, steel(0.05)).build().unwrap();
    let opts = ReduceOptions {
        interface: vec![InterfacePoint::spider("p", [5.0, 5.0, 0.0], 1.5)],
        modes: ModeSelection::Count(4),
        stress_modes: false,
        ..Default::default()
    };
    let (body, _) = reduce(&model, &opts, MeshSource::default()).unwrap();
    assert_eq!(body.modes.iter().filter(|m| m.rigid_body).count(), 6);
    let elastic: Vec<f64> = body
        .modes
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| m.frequency_hz)
        .collect();
    assert_eq!(elastic.len(), 4);
    let full = modal(
        &model,
        &ModalOptions {
            n_modes: 4,
            ..Default::default()
        },
    )
    .unwrap();
    let free: Vec<f64> = full
        .modes
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| m.frequency_hz)
        .collect();
    for (r, f) in elastic.iter().zip(&free) {
        assert!(
            *r >= f * (1.0 - 1e-9),
            "{r} Hz below the free plate's {f} Hz"
        );
    }
}

/// The reduced eigenproblem's rigid-body count on diagonal pencils: heavy boundary DOFs (as a
/// large body's rotary inertia) make `tr K̂ / tr M̂` tiny, so rigid shapes whose ω² is zero only
/// to rounding (and negative) are told by their gap to the elastic ones, through a shift that
/// has to step down until `K̂ − σM̂` factors; an elastic ω² of 39 beside a stiff shape of 4e11 is
/// not taken for a rigid one, for want of such a gap.
#[test]
fn reduced_rigid_shapes_are_told_by_their_gap() {
    let pencil = |w2: &[f64], m: &[f64]| {
        let n = w2.len();
        let k = Mat::from_fn(n, n, |i, j| if i == j { w2[i] * m[i] } else { 0.0 });
        let mm = Mat::from_fn(n, n, |i, j| if i == j { m[i] } else { 0.0 });
        orthonormalise(&k, &mm, 0.0).unwrap()
    };
    let heavy = [1e7, 1e7, 1e7, 1e7, 1e7, 1e7, 1.0, 1.0, 1.0];
    let noisy = [
        -4e-9, -3e-9, 1e-12, 2e-12, -5e-12, 1e-13, 136.0, 457.0, 1845.0,
    ];
    let (_, lam, n_rigid) = pencil(&noisy, &heavy);
    assert_eq!(n_rigid, 6, "{lam:?}");
    assert!((lam[6] - 136.0).abs() < 1e-9 * 136.0, "{lam:?}");
    let stiff = [0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 39.0, 150.0, 4e11];
    let (_, lam, n_rigid) = pencil(&stiff, &heavy);
    assert_eq!(n_rigid, 0, "{lam:?}");
}
