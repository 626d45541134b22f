//! The whole modal pipeline (mesh → model → assembly → sparse Lanczos) against closed
//! forms, published benchmarks, dense reference solves and physics identities.

use fem::FemError;
use fem::constraint::{DofMask, Fix};
use fem::element::{MassKind, Material, PointMass, ShellSection};
use fem::mesh::{Element, ElementKind, Entity, Mesh};
use fem::modal::{ModalOptions, assemble_system, modal, modal_with_system};
use fem::model::ShellModelBuilder;
use nalgebra::Point3;

/// A structured `nx × ny` quad (or split-triangle) mesh of an `a × b` plate in the x–y
/// plane, with line groups `x0`, `x1`, `y0`, `y1` on its edges and surface group `plate`.
pub fn plate_mesh(nx: usize, ny: usize, a: f64, b: f64, triangles: bool) -> Mesh {
    let mut m = Mesh::default();
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    for j in 0..=ny {
        for i in 0..=nx {
            m.nodes.push(Point3::new(
                a * i as f64 / nx as f64,
                b * j as f64 / ny as f64,
                0.0,
            ));
            m.node_tags.push(m.nodes.len() as u64);
            m.node_entity.push(u32::MAX);
        }
    }
    m.entities.push(Entity {
        dim: 2,
        tag: 1,
        physical_tags: vec![1],
    });
    for (t, _) in ["x0", "x1", "y0", "y1"].iter().enumerate() {
        m.entities.push(Entity {
            dim: 1,
            tag: t as i32 + 1,
            physical_tags: vec![10 + t as i32],
        });
    }
    m.physical_names.insert((2, 1), "plate".into());
    for (t, n) in ["x0", "x1", "y0", "y1"].iter().enumerate() {
        m.physical_names.insert((1, 10 + t as i32), n.to_string());
    }
    let mut tag = 0u64;
    let mut push = |m: &mut Mesh, kind: ElementKind, nodes: &[u32], entity: u32| {
        tag += 1;
        let mut ns = [0u32; 4];
        ns[..nodes.len()].copy_from_slice(nodes);
        m.elements.push(Element {
            tag,
            kind,
            nodes: ns,
            entity,
        });
    };
    for j in 0..ny {
        for i in 0..nx {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            if triangles {
                push(&mut m, ElementKind::Triangle, &[q[0], q[1], q[2]], 0);
                push(&mut m, ElementKind::Triangle, &[q[0], q[2], q[3]], 0);
            } else {
                push(&mut m, ElementKind::Quad, &q, 0);
            }
        }
    }
    for j in 0..ny {
        push(&mut m, ElementKind::Line, &[id(0, j), id(0, j + 1)], 1);
        push(&mut m, ElementKind::Line, &[id(nx, j), id(nx, j + 1)], 2);
    }
    for i in 0..nx {
        push(&mut m, ElementKind::Line, &[id(i, 0), id(i + 1, 0)], 3);
        push(&mut m, ElementKind::Line, &[id(i, ny), id(i + 1, ny)], 4);
    }
    m.resolve_groups();
    m
}

/// Every mode within 1 % of its reference and with a relative residual below 1e-8; the
/// errors are printed (`--nocapture`) for the README's table.
fn assert_within_one_percent(label: &str, modes: &[fem::modal::Mode], reference: &[f64]) {
    assert!(modes.len() >= reference.len());
    for (m, f) in modes.iter().zip(reference) {
        let err = (m.frequency_hz - f) / f;
        eprintln!(
            "{label}: {:.4} Hz vs {f} Hz ({:+.2} %)",
            m.frequency_hz,
            100.0 * err
        );
        assert!(
            err.abs() < 0.01,
            "{label}: {} Hz vs {f} Hz ({:+.2} %)",
            m.frequency_hz,
            100.0 * err
        );
        assert!(
            m.relative_residual < 1e-8,
            "{label}: residual {}",
            m.relative_residual
        );
    }
}

fn nafems_section() -> ShellSection {
    ShellSection::new(
        0.05,
        Material {
            youngs_modulus: 200e9,
            poisson_ratio: 0.3,
            density: 8000.0,
        },
    )
}

/// NAFEMS FV16, through the sparse pipeline on a 16 × 16 quad mesh: all six frequencies
/// within 1 % of the published values.
#[test]
fn nafems_fv16_cantilever_plate_within_one_percent() {
    let reference = [0.421, 1.029, 2.582, 3.306, 3.753, 6.555];
    let model = ShellModelBuilder::new(plate_mesh(16, 16, 10.0, 10.0, false), nafems_section())
        .build()
        .unwrap();
    let r = modal(
        &model,
        &ModalOptions {
            n_modes: 6,
            fixes: vec![Fix::parse("x0").unwrap()],
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.n_rigid, 0);
    assert_within_one_percent("FV16 16x16", &r.modes, &reference);
}

/// NAFEMS FV12, the free thin square plate (10 m, 0.05 m, E = 200 GPa, ν = 0.3, ρ = 8000
/// kg/m³), through the sparse pipeline free–free on a 16 × 16 quad mesh: six rigid-body modes
/// apart and the six elastic frequencies within 1 % of the published 1.622, 2.360, 2.922,
/// 4.233, 4.233, 7.416 Hz, the repeated pair found twice. Measured (release): +0.06, 0.00,
/// +0.05, −0.85, −0.85, −0.74 %; on 32 × 32 (Gmsh, `fem modal`) 1.6220, 2.3595, 2.9225,
/// 4.1918, 4.1918, 7.3568 Hz: as for FV16, the converged thin-plate values of modes 4–6 lie
/// 0.8–1.0 % below the published ones.
#[test]
fn nafems_fv12_free_plate_within_one_percent() {
    let reference = [1.622, 2.360, 2.922, 4.233, 4.233, 7.416];
    let model = ShellModelBuilder::new(plate_mesh(16, 16, 10.0, 10.0, false), nafems_section())
        .build()
        .unwrap();
    let r = modal(&model, &ModalOptions::default()).unwrap();
    assert_eq!(r.n_rigid, 6);
    assert_within_one_percent("FV12 16x16", &r.modes[r.n_rigid..], &reference);
    let (f4, f5) = (r.modes[9].frequency_hz, r.modes[10].frequency_hz);
    assert!(
        (f4 - f5).abs() < 1e-6 * f4,
        "the repeated pair: {f4} vs {f5}"
    );
}

/// Simply supported square plate (Navier): w = 0 on all edges, in-plane motion held only
/// enough to remove rigid in-plane motion.
#[test]
fn simply_supported_plate_matches_navier_within_one_percent() {
    let reference = [2.3767, 5.9418, 5.9418, 9.5069, 11.8836, 11.8836];
    let model = ShellModelBuilder::new(plate_mesh(16, 16, 10.0, 10.0, false), nafems_section())
        .build()
        .unwrap();
    let fixes = ["x0", "x1", "y0", "y1"].map(|g| Fix {
        group: g.into(),
        dofs: DofMask::parse("ux,uy,uz").unwrap(),
    });
    let r = modal(
        &model,
        &ModalOptions {
            n_modes: 6,
            fixes: fixes.to_vec(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_within_one_percent("simply supported 16x16", &r.modes, &reference);
}

/// A free plate has exactly six rigid-body modes, reported apart, and the requested number
/// of elastic modes after them; the sparse solver agrees with the dense one to 1e-9.
#[test]
fn free_free_plate_six_rigid_modes_and_dense_agreement() {
    for triangles in [false, true] {
        let mesh = plate_mesh(6, 4, 0.6, 0.4, triangles);
        let model =
            ShellModelBuilder::new(mesh, ShellSection::new(2e-3, Material::steel_reference()))
                .build()
                .unwrap();
        let r = modal(
            &model,
            &ModalOptions {
                n_modes: 8,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.n_rigid, 6, "triangles = {triangles}");
        assert_eq!(r.modes.len(), 14);
        // the rigid-body motions were deflated, not iterated for
        assert_eq!(r.solution_info.deflated, 6);
        let sys = assemble_system(&model, &[], MassKind::Consistent).unwrap();
        let dense = fem::eigen::solve_dense(
            sys.k(),
            sys.m(),
            &fem::eigen::EigenParams {
                n_modes: 8,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(dense.n_rigid, 6);
        for (s, d) in r.modes[6..].iter().zip(&dense.frequencies_hz[6..]) {
            assert!(
                (s.frequency_hz - d).abs() <= 1e-9 * d,
                "{} vs {d}",
                s.frequency_hz
            );
        }
        // Effective masses of the rigid modes sum to the total mass in each direction.
        for d in 0..3 {
            let s: f64 = r.modes[..6]
                .iter()
                .map(|m| m.effective_mass_fraction[d])
                .sum();
            assert!((s - 1.0).abs() < 1e-9, "direction {d}: {s}");
        }
    }
}

/// `ModalOptions::cutoff_hz` returns exactly the modes below the cutoff: the same
/// frequencies as a run asking for more modes (to 1e-9), their number given by the inertia at
/// the cutoff, which settles the Sturm check (no third factorisation); on a free plate the six
/// rigid-body modes come on top (also on a model small enough for the dense solver); a cutoff
/// below the first mode gives none; a non-positive one is refused.
#[test]
fn a_cutoff_selects_exactly_the_modes_below_it() {
    let steel = ShellSection::new(2e-3, Material::steel_reference());
    for (mesh, fixes) in [
        (
            plate_mesh(12, 8, 0.6, 0.4, false),
            vec![Fix::parse("x0").unwrap()],
        ),
        (plate_mesh(6, 4, 0.6, 0.4, false), vec![]),
        // 36 DOFs: the dense solver's path
        (plate_mesh(2, 1, 0.6, 0.4, false), vec![]),
    ] {
        let model = ShellModelBuilder::new(mesh, steel).build().unwrap();
        let run = |n_modes: usize, cutoff_hz: Option<f64>| {
            modal(
                &model,
                &ModalOptions {
                    n_modes,
                    cutoff_hz,
                    fixes: fixes.clone(),
                    ..Default::default()
                },
            )
        };
        let all = run(10, None).unwrap();
        let rigid = all.n_rigid;
        let f: Vec<f64> = all.modes[rigid..].iter().map(|m| m.frequency_hz).collect();
        // the cutoff in the widest relative gap among modes 3–9
        let k = (3..10)
            .max_by(|&a, &b| {
                let gap = |i: usize| (f[i] - f[i - 1]) / f[i];
                gap(a).total_cmp(&gap(b))
            })
            .unwrap();
        let fc = 0.5 * (f[k - 1] + f[k]);
        let r = run(6, Some(fc)).unwrap();
        assert_eq!(r.n_rigid, rigid);
        assert_eq!(r.modes.len() - r.n_rigid, k, "modes below {fc} Hz");
        for (m, &e) in r.modes[rigid..].iter().zip(&f) {
            assert!(
                (m.frequency_hz - e).abs() <= 1e-9 * e,
                "{} vs {e}",
                m.frequency_hz
            );
            assert!(m.relative_residual < 1e-8);
        }
        assert_eq!(r.shapes.ncols(), r.modes.len());
        let info = &r.solution_info;
        assert_eq!(info.sturm_count, rigid + k);
        assert!(
            (info.sturm_shift - (std::f64::consts::TAU * fc).powi(2)).abs()
                < 1e-6 * info.sturm_shift
        );
        assert_eq!(
            info.factorizations, 2,
            "the count at the cutoff is the Sturm check"
        );
        // on a system assembled without the symbolic analysis, which the count then makes
        // once for itself and the iteration
        let bare = assemble_system(&model, &fixes, MassKind::Consistent).unwrap();
        assert!(bare.analysis.is_none());
        let opts = ModalOptions {
            cutoff_hz: Some(fc),
            fixes: fixes.clone(),
            ..Default::default()
        };
        let again = modal_with_system(&model, &bare, &opts).unwrap();
        assert_eq!(again.modes.len(), r.modes.len());
        for (a, b) in again.modes.iter().zip(&r.modes).skip(rigid) {
            assert!((a.frequency_hz - b.frequency_hz).abs() <= 1e-9 * b.frequency_hz);
        }
        // below the first mode: none (the rigid-body modes of the free plate only)
        let none = run(6, Some(0.5 * f[0])).unwrap();
        assert_eq!(none.modes.len(), rigid);
        assert_eq!(none.solution_info.sturm_count, rigid);
        for bad in [0.0, -5.0, f64::NAN] {
            assert!(
                matches!(run(6, Some(bad)), Err(FemError::Eigen(_))),
                "cutoff {bad} accepted"
            );
        }
    }
}

/// Deflation of known null vectors (`EigenParams::deflate`) on a free plate: the six
/// rigid-body motions, three of them only (the iteration finds the other three), and six
/// vectors that are not null vectors (not deflated, the iteration finds all six) give the
/// same elastic frequencies as the dense solver to 1e-9, six rigid-body modes and the Sturm
/// count; a block with the wrong number of rows is refused.
#[test]
fn deflated_rigid_body_motions_give_the_dense_frequencies() {
    let mesh = plate_mesh(6, 4, 0.6, 0.4, false);
    let model = ShellModelBuilder::new(mesh, ShellSection::new(2e-3, Material::steel_reference()))
        .build()
        .unwrap();
    let sys = assemble_system(&model, &[], MassKind::Consistent).unwrap();
    let dm = &sys.assembler.dofs;
    let coords: Vec<[f64; 3]> = model.mesh.nodes.iter().map(|p| [p.x, p.y, p.z]).collect();
    let r_full = fem::eigen::rigid_body_influence(&coords, [0.1, 0.3, -0.2]);
    let r = fem::faer::Mat::from_fn(dm.n_free(), 6, |i, j| r_full[(dm.full[i] as usize, j)]);
    let base = fem::eigen::EigenParams {
        n_modes: 8,
        shift: Some(-1.0),
        ..Default::default()
    };
    let dense = fem::eigen::solve_dense(sys.k(), sys.m(), &base).unwrap();
    // rigid motions plus a bending shape: no longer null vectors
    let bent = fem::faer::Mat::from_fn(r.nrows(), 6, |i, j| {
        r[(i, j)]
            + if dm.full[i] % 6 == 2 {
                1e-2 * coords[dm.full[i] as usize / 6][0].powi(2)
            } else {
                0.0
            }
    });
    for (label, deflate, deflated) in [
        ("all six", r.clone(), 6),
        ("translations", r.subcols(0, 3).to_owned(), 3),
        ("not null", bent, 0),
    ] {
        let p = fem::eigen::EigenParams {
            deflate: Some(deflate),
            ..base.clone()
        };
        let s = fem::eigen::solve_sparse(sys.k(), sys.m(), &p).unwrap();
        assert_eq!(s.info.deflated, deflated, "{label}");
        assert_eq!(s.n_rigid, 6, "{label}");
        assert_eq!(s.info.sturm_count, s.eigenvalues.len(), "{label}");
        assert_eq!(s.eigenvalues.len(), dense.eigenvalues.len(), "{label}");
        for (a, d) in s.frequencies_hz[6..].iter().zip(&dense.frequencies_hz[6..]) {
            assert!((a - d).abs() <= 1e-9 * d, "{label}: {a} vs {d}");
        }
        // the modes are M-orthonormal, the rigid ones included
        let mp = fem::eigen::sym_lower_mul(sys.m(), s.vectors.as_ref(), fem::faer::Par::Seq);
        let g = s.vectors.transpose() * &mp;
        let n = g.nrows();
        let err = (&g - fem::faer::Mat::<f64>::identity(n, n)).norm_max();
        assert!(err < 1e-9, "{label}: ΦᵀMΦ − I = {err:e}");
    }
    let wrong = fem::eigen::EigenParams {
        deflate: Some(r.subrows(0, 12).to_owned()),
        ..base.clone()
    };
    assert!(matches!(
        fem::eigen::solve_sparse(sys.k(), sys.m(), &wrong),
        Err(fem::eigen::EigenError::InvalidParameter {
            name: "deflate",
            ..
        })
    ));
}

/// The assembled mass matrix carries exactly ρ t A plus the point masses in each direction.
#[test]
fn assembled_mass_is_exact() {
    let mesh = plate_mesh(5, 3, 0.5, 0.3, false);
    let mut mesh2 = mesh.clone();
    // A point group "corner" on node 0.
    mesh2.entities.push(Entity {
        dim: 0,
        tag: 1,
        physical_tags: vec![50],
    });
    mesh2.physical_names.insert((0, 50), "corner".into());
    mesh2.elements.push(Element {
        tag: 999,
        kind: ElementKind::Point,
        nodes: [0, 0, 0, 0],
        entity: 5,
    });
    mesh2.resolve_groups();
    let sec = ShellSection::new(1.5e-3, Material::steel_reference());
    let model = ShellModelBuilder::new(mesh2, sec)
        .point_mass("corner", PointMass::diagonal(2.0, [0.1; 3]).unwrap())
        .build()
        .unwrap();
    let expected = 7800.0 * 1.5e-3 * 0.15 + 2.0;
    assert!((model.total_mass() - expected).abs() < 1e-12 * expected);
    for kind in [MassKind::Consistent, MassKind::Lumped] {
        let sys = assemble_system(&model, &[], kind).unwrap();
        // uᵀ M u for a unit translation along each axis.
        let n = sys.assembler.n();
        for d in 0..3 {
            let u: Vec<f64> = (0..n)
                .map(|i| {
                    if sys.assembler.dofs.full[i] % 6 == d as u32 {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect();
            let mut s = 0.0;
            for j in 0..n {
                for (&i, &v) in sys
                    .m()
                    .row_idx_of_col_raw(j)
                    .iter()
                    .zip(sys.m().val_of_col(j))
                {
                    let w = if i == j { 1.0 } else { 2.0 };
                    s += w * u[i] * v * u[j];
                }
            }
            assert!(
                (s - expected).abs() < 1e-10 * expected,
                "{kind:?} axis {d}: {s} vs {expected}"
            );
        }
    }
}

/// Frequencies converge at second order under refinement: the simply supported plate
/// against its Navier closed form, through the sparse pipeline, 8 × 8 → 16 × 16 → 32 × 32.
/// The error falls by about 4 per halving; every mode is asserted to fall by at least 3.
/// (FV16 is not used for rates: its published values are Barton's approximate closed form,
/// and mode 1 converges non-monotonically to a value 0.7 % below it.)
#[test]
#[allow(clippy::needless_range_loop)]
fn simply_supported_plate_converges_at_second_order() {
    let navier = [2.3767, 5.9418, 5.9418, 9.5069, 11.8836, 11.8836];
    // Exact Navier values to more digits: f_mn = (π/2)((m/a)² + (n/b)²) √(D/ρt).
    let d = 200e9 * 0.05f64.powi(3) / (12.0 * (1.0 - 0.09));
    let c = (d / (8000.0 * 0.05)).sqrt() * std::f64::consts::FRAC_PI_2 / 100.0;
    let exact = [2.0, 5.0, 5.0, 8.0, 10.0, 10.0].map(|s: f64| s * c);
    for (e, n) in exact.iter().zip(navier) {
        assert!((e - n).abs() < 1e-4 * n);
    }
    let fixes: Vec<Fix> = ["x0", "x1", "y0", "y1"]
        .map(|g| Fix {
            group: g.into(),
            dofs: DofMask::parse("ux,uy,uz").unwrap(),
        })
        .to_vec();
    let mut errs = Vec::new();
    for n in [8, 16, 32] {
        let model = ShellModelBuilder::new(plate_mesh(n, n, 10.0, 10.0, false), nafems_section())
            .build()
            .unwrap();
        let r = modal(
            &model,
            &ModalOptions {
                n_modes: 6,
                fixes: fixes.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        errs.push(
            r.modes
                .iter()
                .zip(exact)
                .map(|(m, e)| (m.frequency_hz - e).abs() / e)
                .collect::<Vec<_>>(),
        );
    }
    for k in 0..6 {
        let rates = [errs[0][k] / errs[1][k], errs[1][k] / errs[2][k]];
        assert!(
            rates[0] > 3.0 && rates[1] > 3.0,
            "mode {}: errors {:?}, ratios {rates:?}",
            k + 1,
            [errs[0][k], errs[1][k], errs[2][k]]
        );
    }
}

#[test]
fn bad_models_are_refused_with_the_node_or_group() {
    let mesh = plate_mesh(4, 4, 1.0, 1.0, false);
    let steel = Material::steel_reference();
    // Missing group.
    let e = ShellModelBuilder::new(mesh.clone(), ShellSection::new(1e-3, steel))
        .section("lid", ShellSection::new(1e-3, steel))
        .build()
        .unwrap_err();
    assert!(
        e.to_string().contains("lid") && e.to_string().contains("plate"),
        "{e}"
    );
    // Zero thickness.
    let e = ShellModelBuilder::new(mesh.clone(), ShellSection::new(0.0, steel))
        .build()
        .unwrap_err();
    assert!(matches!(e, FemError::Section { .. }), "{e}");
    // Supported on one edge against uz only: the plate can still slide in-plane.
    let model = ShellModelBuilder::new(mesh.clone(), ShellSection::new(1e-3, steel))
        .build()
        .unwrap();
    let fixes = vec![Fix {
        group: "x0".into(),
        dofs: DofMask::parse("uz").unwrap(),
    }];
    let e = modal(
        &model,
        &ModalOptions {
            n_modes: 3,
            fixes,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, FemError::Singular { .. }), "{e}");
    assert!(e.to_string().contains("node"), "{e}");
    // A fix on a group that does not exist.
    let e = modal(
        &model,
        &ModalOptions {
            n_modes: 3,
            fixes: vec![Fix::parse("feet").unwrap()],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("feet"), "{e}");
    // An unknown DOF name.
    assert!(Fix::parse("x0:uw").unwrap_err().to_string().contains("uw"));
}

/// The MSH 4.1 ASCII `$Elements` section of `text` rewritten as first order: every block of
/// 3-node lines, 6-node triangles, 9- or 8-node quadrangles becomes a block of 2-node lines,
/// 3-node triangles or 4-node quadrangles on the first nodes of each element (Gmsh lists the
/// corners first). Independent of the reader's own corner-node path.
fn first_order_msh41(text: &str) -> String {
    let (head, rest) = text.split_once("$Elements\n").expect("$Elements");
    let (body, tail) = rest.split_once("$EndElements").expect("$EndElements");
    let mut lines = body.lines();
    let mut out = format!("{head}$Elements\n{}\n", lines.next().unwrap());
    while let Some(block) = lines.next() {
        let f: Vec<&str> = block.split_whitespace().collect();
        let (t, n): (i32, usize) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        let (t1, keep) = match t {
            8 => (1, 2),
            9 => (2, 3),
            10 | 16 => (3, 4),
            _ => (t, usize::MAX),
        };
        out += &format!("{} {} {t1} {n}\n", f[0], f[1]);
        for _ in 0..n {
            let e: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
            let k = e.len().min(keep.saturating_add(1));
            out += &e[..k].join(" ");
            out += "\n";
        }
    }
    format!("{out}$EndElements{tail}")
}

/// A second-order Gmsh mesh (6-node triangles, 9-node quadrangles, 3-node lines on the
/// clamped edge) runs through the corner nodes: the mid-side nodes get no DOFs, the clamp on a
/// group of 3-node lines holds its corner nodes, and the frequencies equal those of the same
/// mesh written as first order to the last digits.
#[test]
fn second_order_mesh_runs_on_its_corner_nodes() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/msh/plate_o2_v41_ascii.msh"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let linear = first_order_msh41(&text);
    let run = |src: &str| {
        let (mesh, _) = fem::io::msh::parse_msh(src.as_bytes(), "plate_o2.msh").unwrap();
        let corners = mesh.corner_only.values().sum::<usize>();
        let model = ShellModelBuilder::new(mesh, nafems_section())
            .build()
            .unwrap();
        let r = modal(
            &model,
            &ModalOptions {
                n_modes: 6,
                fixes: vec![Fix::parse("clamped").unwrap()],
                ..Default::default()
            },
        )
        .unwrap();
        (corners, r)
    };
    let (c2, r2) = run(&text);
    let (c1, r1) = run(&linear);
    assert_eq!((c2, c1), (15 + 93 + 22, 0));
    assert_eq!(r2.n_rigid, 0);
    assert_eq!(r2.n_free, r1.n_free);
    for (a, b) in r2.modes.iter().zip(&r1.modes) {
        let rel = (a.frequency_hz - b.frequency_hz).abs() / b.frequency_hz;
        assert!(rel < 1e-12, "{} vs {} Hz", a.frequency_hz, b.frequency_hz);
        assert!(a.relative_residual < 1e-8);
    }
}
