//! Global assembly and the symmetric block product: the one-pass parallel assembler equals
//! the former two-pass serial-scatter assembler bit for bit (on a warped cabinet with
//! sections, supports on chosen DOFs and point masses, and on a mixed quad/triangle plate),
//! does not depend on the thread count, holds the rigid-body motions in the null space of a
//! free K and the exact total mass in M; `sym_lower_matmat` agrees with a dense product, and
//! with an entry-by-entry product on the cabinet's node blocks (`SymLower`, every panel width,
//! both kernels).

use std::path::Path;

use fem::assembly::{Assembler, Operator};
use fem::constraint::{Fix, fixed_dofs};
use fem::eigen::{SymLower, rigid_body_influence, sym_lower_matmat, sym_lower_mul};
use fem::element::{MassKind, Material, PointMass, ShellSection};
use fem::faer::sparse::{SparseColMat, Triplet};
use fem::faer::{Mat, Par};
use fem::io::msh::parse_msh;
use fem::model::{ShellModel, ShellModelBuilder};

use crate::assembly_reference::old_pattern;

type Sp = SparseColMat<usize, f64>;

fn cabinet_2k(with_masses: bool) -> ShellModel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    let bytes = std::fs::read(&path).unwrap();
    let (mesh, _) = parse_msh(&bytes, "cabinet_2k.msh").unwrap();
    let steel = Material::steel_reference();
    let mut b = ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, steel))
        .section("front", ShellSection::new(0.8e-3, steel))
        .section("base_frame", ShellSection::new(1.5e-3, steel));
    if with_masses {
        for g in ["spring_top_left", "damper_bottom_right"] {
            b = b.point_mass(g, PointMass::diagonal(0.5, [1e-3, 2e-3, 3e-3]).unwrap());
        }
    }
    b.build().unwrap()
}

/// A 6 × 4 plate, quads in the left half and split triangles in the right half, slightly
/// warped (z = 0.05 x y), with point masses on the edge group `y1`.
fn mixed_plate() -> ShellModel {
    let mut mesh = crate::modal::plate_mesh(6, 4, 0.6, 0.4, false);
    let tri = crate::modal::plate_mesh(6, 4, 0.6, 0.4, true);
    for p in &mut mesh.nodes {
        p.z = 0.05 * p.x * p.y;
    }
    // replace the quads of columns 3.. by the triangles of the same cells
    let quads: Vec<_> = mesh
        .elements
        .iter()
        .filter(|e| e.kind == fem::mesh::ElementKind::Quad)
        .cloned()
        .collect();
    let others: Vec<_> = mesh
        .elements
        .iter()
        .filter(|e| e.kind != fem::mesh::ElementKind::Quad)
        .cloned()
        .collect();
    let tris: Vec<_> = tri
        .elements
        .iter()
        .filter(|e| e.kind == fem::mesh::ElementKind::Triangle)
        .cloned()
        .collect();
    mesh.elements.clear();
    for (c, q) in quads.iter().enumerate() {
        if c % 6 < 3 {
            mesh.elements.push(q.clone());
        } else {
            mesh.elements.push(tris[2 * c].clone());
            mesh.elements.push(tris[2 * c + 1].clone());
        }
    }
    mesh.elements.extend(others);
    for (t, e) in mesh.elements.iter_mut().enumerate() {
        e.tag = t as u64 + 1;
    }
    mesh.resolve_groups();
    ShellModelBuilder::new(mesh, ShellSection::new(2e-3, Material::steel_reference()))
        .point_mass("y1", PointMass::diagonal(0.3, [1e-4, 2e-4, 5e-5]).unwrap())
        .build()
        .unwrap()
}

fn bits(a: faer::sparse::SparseColMatRef<'_, usize, f64>) -> Vec<u64> {
    a.val().iter().map(|v| v.to_bits()).collect()
}

fn same_structure(
    a: faer::sparse::SparseColMatRef<'_, usize, f64>,
    b: faer::sparse::SparseColMatRef<'_, usize, f64>,
) {
    assert_eq!(a.nrows(), b.nrows());
    assert_eq!(a.symbolic().col_ptr(), b.symbolic().col_ptr());
    assert_eq!(a.symbolic().row_idx(), b.symbolic().row_idx());
}

/// New (one pass, parallel scatter) against old (two passes, serial scatter): same
/// pattern, same values bit for bit, for `assemble_pair`, `assemble` and `assemble_system`.
fn check_against_old(model: &ShellModel, fixes: &[Fix], mass: MassKind) {
    let fixed = fixed_dofs(&model.mesh, fixes).unwrap();
    let asm = Assembler::new(model, &fixed).unwrap();
    let old = old_pattern(model, &asm.dofs);
    let (k_old, m_old) = old.assemble_pair(model, mass);
    let (k, m) = asm.assemble_pair(model, mass);
    same_structure(k.as_ref(), k_old.as_ref());
    same_structure(m.as_ref(), m_old.as_ref());
    assert!(
        bits(k.as_ref()) == bits(k_old.as_ref()),
        "K differs from the reference assembly"
    );
    assert!(
        bits(m.as_ref()) == bits(m_old.as_ref()),
        "M differs from the reference assembly"
    );
    let k1 = asm.assemble(model, Operator::Stiffness);
    let m1 = asm.assemble(model, Operator::Mass(mass));
    assert!(bits(k1.as_ref()) == bits(k_old.as_ref()) && bits(m1.as_ref()) == bits(m_old.as_ref()));
    let sys = fem::modal::assemble_system(model, fixes, mass).unwrap();
    assert!(bits(sys.k()) == bits(k_old.as_ref()) && bits(sys.m()) == bits(m_old.as_ref()));
    // a sanity check that the comparison can fail: K and M differ
    assert!(bits(k.as_ref()) != bits(m.as_ref()));
}

#[test]
fn cabinet_assembly_equals_the_reference_bit_for_bit() {
    let model = cabinet_2k(true);
    assert!(model.warped.0 > 0 || model.elements.len() > 1000);
    check_against_old(&model, &[], MassKind::Consistent);
    // supports on all DOFs of one group and on chosen DOFs of another
    let fixes = [
        Fix::parse("feet").unwrap(),
        Fix::parse("spring_top_left:uy,rx,rz").unwrap(),
    ];
    check_against_old(&model, &fixes, MassKind::Consistent);
    check_against_old(&model, &fixes, MassKind::Lumped);
}

#[test]
fn mixed_quad_triangle_assembly_equals_the_reference() {
    let model = mixed_plate();
    let n_tri = model
        .elements
        .iter()
        .filter(|e| matches!(e, fem::model::ShellElement::Triangle(_)))
        .count();
    assert!(n_tri > 0 && n_tri < model.elements.len());
    check_against_old(&model, &[], MassKind::Consistent);
    check_against_old(
        &model,
        &[Fix::parse("x0:uz,ry").unwrap()],
        MassKind::Consistent,
    );
}

#[test]
fn assembly_does_not_depend_on_the_thread_count() {
    let model = cabinet_2k(true);
    let fixes = [Fix::parse("feet:ux,uy,uz").unwrap()];
    let fixed = fixed_dofs(&model.mesh, &fixes).unwrap();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let asm = Assembler::new(&model, &fixed).unwrap();
                let (k, m) = asm.assemble_pair(&model, MassKind::Consistent);
                (
                    bits(k.as_ref()),
                    bits(m.as_ref()),
                    k.symbolic().row_idx().to_vec(),
                )
            })
    };
    let one = run(1);
    for t in [2, 3, 5] {
        assert!(run(t) == one, "{t} threads differ from 1 thread");
    }
}

/// Dense `A` from the stored lower triangle (upper part mirrored).
fn dense_sym(a: faer::sparse::SparseColMatRef<'_, usize, f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut d = Mat::zeros(n, n);
    for j in 0..n {
        for (&i, &v) in a
            .symbolic()
            .row_idx_of_col_raw(j)
            .iter()
            .zip(a.val_of_col(j))
        {
            if i >= j {
                d[(i, j)] = v;
                d[(j, i)] = v;
            }
        }
    }
    d
}

#[test]
fn free_k_holds_rigid_motions_and_m_the_exact_mass() {
    for model in [cabinet_2k(true), mixed_plate()] {
        let sys = fem::modal::assemble_system(&model, &[], MassKind::Consistent).unwrap();
        let dm = &sys.assembler.dofs;
        let coords: Vec<[f64; 3]> = model.mesh.nodes.iter().map(|p| [p.x, p.y, p.z]).collect();
        let r_full = rigid_body_influence(&coords, [0.1, 0.2, -0.3]);
        let r = Mat::from_fn(dm.n_free(), 6, |i, j| r_full[(dm.full[i] as usize, j)]);
        let kr = sym_lower_mul(sys.k(), r.as_ref(), Par::Seq);
        let kmax = sys.k().val().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let rmax = r.norm_max();
        // ‖K r‖∞ against the size of the terms that cancel in it
        assert!(
            kr.norm_max() <= 1e-9 * kmax * rmax,
            "rigid motions strained: ‖K r‖ = {:e}, scale {:e}",
            kr.norm_max(),
            kmax * rmax
        );
        let mr = sym_lower_mul(sys.m(), r.as_ref(), Par::Seq);
        let total = model.total_mass();
        for d in 0..3 {
            let md: f64 = (0..dm.n_free()).map(|i| r[(i, d)] * mr[(i, d)]).sum();
            assert!(
                (md - total).abs() <= 1e-12 * total,
                "direction {d}: rᵀ M r = {md} against total mass {total}"
            );
        }
        let shells: f64 = model
            .elements
            .iter()
            .map(|e| e.area() * e.section().thickness * e.section().material.density)
            .sum();
        let points: f64 = model.point_masses.iter().map(|(_, p)| p.mass).sum();
        assert!((total - shells - points).abs() <= 1e-12 * total);
    }
}

#[test]
fn assembled_matrices_equal_a_dense_scatter_and_are_symmetric() {
    let model = mixed_plate();
    let fixes = [Fix::parse("x0").unwrap()];
    let sys = fem::modal::assemble_system(&model, &fixes, MassKind::Consistent).unwrap();
    let dm = &sys.assembler.dofs;
    let n = dm.n_free();
    for (a, stiff) in [(sys.k(), true), (sys.m(), false)] {
        // full dense scatter of the element matrices (both triangles)
        let mut d = Mat::<f64>::zeros(n, n);
        let mut add = |nodes: &[u32], e: &dyn Fn(usize, usize) -> f64| {
            let m = 6 * nodes.len();
            for i in 0..m {
                for j in 0..m {
                    let ri = dm.free[6 * nodes[i / 6] as usize + i % 6];
                    let rj = dm.free[6 * nodes[j / 6] as usize + j % 6];
                    if ri != u32::MAX && rj != u32::MAX {
                        d[(ri as usize, rj as usize)] += e(i, j);
                    }
                }
            }
        };
        for (k, el) in model.elements.iter().enumerate() {
            let nodes = model.element_nodes(k);
            match el {
                fem::model::ShellElement::Quad(q) => {
                    let m = if stiff {
                        q.stiffness()
                    } else {
                        q.mass(MassKind::Consistent)
                    };
                    add(nodes, &|i, j| m[(i, j)]);
                }
                fem::model::ShellElement::Triangle(t) => {
                    let m = if stiff {
                        t.stiffness()
                    } else {
                        t.mass(MassKind::Consistent)
                    };
                    add(nodes, &|i, j| m[(i, j)]);
                }
            }
        }
        if !stiff {
            for (node, pm) in &model.point_masses {
                let m = pm.mass_matrix();
                add(std::slice::from_ref(node), &|i, j| m[(i, j)]);
            }
        }
        let s = dense_sym(a);
        let scale = d.norm_max();
        let mut asym = 0.0f64;
        let mut diff = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                asym = asym.max((d[(i, j)] - d[(j, i)]).abs());
                diff = diff.max((d[(i, j)] - s[(i, j)]).abs());
            }
        }
        assert!(
            asym <= 1e-14 * scale,
            "dense scatter not symmetric: {asym:e}"
        );
        assert!(
            diff <= 1e-14 * scale,
            "sparse differs from dense: {diff:e} (scale {scale:e})"
        );
        // every stored entry is in the lower triangle
        for j in 0..n {
            assert!(a.symbolic().row_idx_of_col_raw(j).iter().all(|&i| i >= j));
        }
    }
}

/// A seeded pseudo-random symmetric matrix stored as a lower triangle, with some upper
/// entries (ignored by the product) and unsorted rows when `unsorted`.
fn random_lower(n: usize, density: f64, seed: u64, with_upper: bool) -> Sp {
    let mut s = seed;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut t = Vec::new();
    for j in 0..n {
        t.push(Triplet::new(j, j, 1.0 + rnd()));
        for i in 0..n {
            if i != j && rnd() < density && (i > j || with_upper) {
                t.push(Triplet::new(i, j, rnd() - 0.5));
            }
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

#[test]
fn block_product_equals_a_dense_product() {
    for (n, density, upper) in [
        (1, 1.0, false),
        (7, 0.5, true),
        (60, 0.2, false),
        (300, 0.05, true),
    ] {
        let a = random_lower(n, density, 12345 + n as u64, upper);
        // dense symmetric from the lower triangle only
        let mut d = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            for (&i, &v) in a
                .symbolic()
                .row_idx_of_col_raw(j)
                .iter()
                .zip(a.val_of_col(j))
            {
                if i >= j {
                    d[(i, j)] = v;
                    d[(j, i)] = v;
                }
            }
        }
        for b in [1usize, 2, 5, 6, 8, 9, 17] {
            let x = Mat::from_fn(n, b, |i, j| ((i * 31 + j * 17) % 23) as f64 / 7.0 - 1.5);
            let want = &d * &x;
            let got = sym_lower_mul(a.as_ref(), x.as_ref(), Par::Seq);
            let scale = want.norm_max().max(1.0);
            assert!(
                (&got - &want).norm_max() <= 1e-13 * scale,
                "n {n} b {b}: {:e}",
                (&got - &want).norm_max()
            );
            let mut out = Mat::from_fn(n, b, |_, _| f64::NAN); // overwritten, not added to
            sym_lower_matmat(a.as_ref(), x.as_ref(), out.as_mut(), Par::rayon(0));
            assert!((&out - &want).norm_max() <= 1e-13 * scale);
        }
    }
}

#[test]
fn block_product_does_not_depend_on_threads_on_a_large_matrix() {
    let model = cabinet_2k(false);
    let sys = fem::modal::assemble_system(&model, &[], MassKind::Consistent).unwrap();
    let n = sys.m().nrows();
    let x = Mat::from_fn(n, 6, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    let seq = sym_lower_mul(sys.m(), x.as_ref(), Par::Seq);
    let in_pool = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| sym_lower_mul(sys.m(), x.as_ref(), Par::rayon(0)))
    };
    let one = in_pool(1);
    let scale = seq.norm_max();
    assert!(
        (&one - &seq).norm_max() <= 1e-13 * scale,
        "rayon against seq"
    );
    for t in [2, 3] {
        let par = in_pool(t);
        for j in 0..6 {
            for i in 0..n {
                assert_eq!(
                    one[(i, j)].to_bits(),
                    par[(i, j)].to_bits(),
                    "row {i} col {j}, {t} threads"
                );
            }
        }
    }
    // a column alone gives the same as within the block
    let x0 = x.subcols(0, 1).to_owned();
    let y0 = sym_lower_mul(sys.m(), x0.as_ref(), Par::Seq);
    for i in 0..n {
        assert!((y0[(i, 0)] - seq[(i, 0)]).abs() <= 1e-14 * scale);
    }
}

/// `assemble_system_analysed_once` frees the assembler's pattern and scatter maps: K, M, the
/// DOF numbering and the counts are those of the system that keeps them, and a further
/// assembly is refused loudly rather than read from freed maps.
#[test]
fn released_assembler_keeps_the_system_and_refuses_to_assemble_again() {
    let model = cabinet_2k(true);
    let fixes = [Fix::parse("feet").unwrap()];
    let ordering = fem::eigen::Ordering::Metis;
    let kept =
        fem::modal::assemble_system_analysed(&model, &fixes, MassKind::Consistent, &ordering)
            .unwrap();
    let once =
        fem::modal::assemble_system_analysed_once(&model, &fixes, MassKind::Consistent, &ordering)
            .unwrap();
    assert_eq!(bits(kept.k()), bits(once.k()));
    assert_eq!(bits(kept.m()), bits(once.m()));
    same_structure(kept.k(), once.k());
    // K and M share one pattern
    assert!(std::ptr::eq(
        once.k().symbolic().row_idx(),
        once.m().symbolic().row_idx()
    ));
    assert_eq!(kept.assembler.n(), once.assembler.n());
    assert_eq!(kept.assembler.nnz(), once.assembler.nnz());
    assert_eq!(kept.assembler.dofs.full, once.assembler.dofs.full);
    let again = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        once.assembler.assemble(&model, Operator::Stiffness)
    }));
    assert!(again.is_err(), "assembly after release_maps must panic");
    let k = kept.assembler.assemble(&model, Operator::Stiffness);
    assert_eq!(bits(k.as_ref()), bits(kept.k()));
}

/// `A x` entry by entry from the stored lower triangle (the reference of the block kernels).
fn entrywise_product(a: &Sp, x: &Mat<f64>) -> Mat<f64> {
    let s = a.symbolic();
    let mut y = Mat::<f64>::zeros(a.nrows(), x.ncols());
    for j in 0..a.ncols() {
        for p in s.col_range(j) {
            let (i, v) = (s.row_idx()[p], a.val()[p]);
            for c in 0..x.ncols() {
                y[(i, c)] += v * x[(j, c)];
                if i != j {
                    y[(j, c)] += v * x[(i, c)];
                }
            }
        }
    }
    y
}

/// The node-block kernels (the AVX-512F one where the processor has it, on `x` as it is; the
/// row-major one for a row-strided `x`) against the entry-by-entry product, on the cabinet's K
/// and M with supports on chosen DOFs, so that some nodes keep fewer than six DOFs (columns
/// outside node blocks, shared rows outside runs of six), for every panel width, one thread
/// and two chunks, and with `x` a column range of a wider matrix.
#[test]
fn node_block_products_equal_the_entrywise_product() {
    let model = cabinet_2k(true);
    let fixes = [
        Fix::parse("feet:ux,uz,ry").unwrap(),
        Fix::parse("spring_top_left:rx").unwrap(),
    ];
    let sys = fem::modal::assemble_system(&model, &fixes, MassKind::Consistent).unwrap();
    let copy = |a: fem::faer::sparse::SparseColMatRef<'_, usize, f64>| {
        Sp::new(a.symbolic().to_owned().unwrap(), a.val().to_vec())
    };
    let (k, m) = (copy(sys.k()), copy(sys.m()));
    let n = k.nrows();
    assert_ne!(
        n % 6,
        0,
        "the supports should leave nodes with fewer than six DOFs"
    );
    let wide = Mat::from_fn(n, 20, |i, j| (((i * 37 + j * 11) % 29) as f64 - 14.0) / 7.0);
    for a in [&k, &m] {
        let op = SymLower::new(a.symbolic());
        for b in [1usize, 3, 6, 8, 13] {
            let x = wide.subcols(2, b).to_owned();
            let want = entrywise_product(a, &x);
            let scale = want.norm_max();
            let xt = x.transpose().to_owned(); // x again, through a row-strided view
            for par in [Par::Seq, Par::rayon(2)] {
                for (label, got) in [
                    ("in place", op.mul(a.as_ref(), wide.subcols(2, b), par)),
                    ("row-strided", op.mul(a.as_ref(), xt.transpose(), par)),
                    ("fresh", sym_lower_mul(a.as_ref(), x.as_ref(), par)),
                ] {
                    let err = (&got - &want).norm_max();
                    assert!(
                        err <= 1e-13 * scale,
                        "{label} b {b} {par:?}: {err:e} of {scale:e}"
                    );
                }
            }
        }
    }
    // a matrix on another pattern is refused, not multiplied on the wrong blocks
    let other = m.clone();
    let op = SymLower::new(m.symbolic());
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        op.mul(other.as_ref(), wide.subcols(0, 1), Par::Seq)
    }));
    assert!(caught.is_err());
}
