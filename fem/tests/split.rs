//! The factorisation split at the top separator (`ShiftedSymbolic::new_with_split`) against the
//! unsplit supernodal factor: solutions, inertia (against dense eigenvalues), the singular-DOF
//! error, and the eigenvalues of `solve_sparse`.

use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Par};
use fem::constraint::Fix;
use fem::eigen::{
    EigenError, EigenParams, FactorKind, Ordering, ShiftedSymbolic, solve_sparse_with_symbolic,
    sym_lower_matmat,
};
use fem::element::{MassKind, Material, ShellSection};
use fem::io::msh::read_msh;
use fem::model::ShellModelBuilder;

type Sp = SparseColMat<usize, f64>;

use crate::eigen::Rng;

/// The reference-steel, 0.7 mm cabinet clamped at the feet: (K, M) lower triangles.
pub(crate) fn cabinet(name: &str) -> (Sp, Sp) {
    let path = format!("{}/../meshes/{name}.msh", env!("CARGO_MANIFEST_DIR"));
    let (mesh, _) = read_msh(&path).expect("mesh");
    let model =
        ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
            .build()
            .expect("model");
    let sys =
        fem::modal::assemble_system(&model, &[Fix::parse("feet").unwrap()], MassKind::Consistent)
            .expect("assembly");
    let owned = |a: faer::sparse::SparseColMatRef<'_, usize, f64>| {
        Sp::new(a.symbolic().to_owned().expect("pattern"), a.val().to_vec())
    };
    (owned(sys.k()), owned(sys.m()))
}

/// `nx × ny` grid, 2 DOFs per node, springs of random stiffness between neighbours (and a
/// weak coupling of the two DOFs of a node), grounded along `x = 0`; random diagonal-dominant
/// consistent-like mass. Returns (K, M).
fn grid(nx: usize, ny: usize, seed: u64) -> (Sp, Sp) {
    let mut rng = Rng(seed);
    let id = |x: usize, y: usize, d: usize| 2 * (y * nx + x) + d;
    let n = 2 * nx * ny;
    let mut tk = Vec::new();
    let mut tm = Vec::new();
    let spring = |a: usize, b: usize, k: f64, t: &mut Vec<Triplet<usize, usize, f64>>| {
        t.push(Triplet::new(a, a, k));
        t.push(Triplet::new(b, b, k));
        t.push(Triplet::new(a.max(b), a.min(b), -k));
    };
    for y in 0..ny {
        for x in 0..nx {
            for d in 0..2 {
                let a = id(x, y, d);
                if x + 1 < nx {
                    spring(a, id(x + 1, y, d), 1.0 + rng.next(), &mut tk);
                    tm.push(Triplet::new(
                        id(x + 1, y, d).max(a),
                        a.min(id(x + 1, y, d)),
                        0.1,
                    ));
                }
                if y + 1 < ny {
                    spring(a, id(x, y + 1, d), 1.0 + rng.next(), &mut tk);
                }
                if x == 0 {
                    tk.push(Triplet::new(a, a, 2.0));
                }
                tm.push(Triplet::new(a, a, 1.0 + 0.5 * rng.next()));
            }
            spring(id(x, y, 0), id(x, y, 1), 0.3 * rng.next(), &mut tk);
        }
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &tk).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &tm).unwrap(),
    )
}

/// All eigenvalues of `Kφ = λMφ`, ascending, densely: `M = LLᵀ`, eig(`L⁻¹ K L⁻ᵀ`).
fn dense_eigenvalues(k: &Sp, m: &Sp) -> Vec<f64> {
    let full = |a: &Sp| {
        let d = a.to_dense();
        Mat::from_fn(d.nrows(), d.ncols(), |i, j| {
            if i >= j { d[(i, j)] } else { d[(j, i)] }
        })
    };
    let (kd, md) = (full(k), full(m));
    let l = md.llt(faer::Side::Lower).unwrap();
    let l = l.L();
    let mut c = kd.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let mut ct = c.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let mut ev = ct.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    ev.sort_by(|a, b| a.total_cmp(b));
    ev
}

/// Relative max-norm difference of two matrices.
fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut d = 0.0f64;
    let mut s = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
            s = s.max(b[(i, j)].abs());
        }
    }
    d / s
}

fn rhs(n: usize, k: usize, seed: u64) -> Mat<f64> {
    let mut rng = Rng(seed);
    Mat::from_fn(n, k, |_, _| rng.next() - 0.5)
}

/// The nested-dissection analysis of `(K, M)` split at any size, and unsplit.
fn split_and_plain(k: &Sp, m: &Sp, ordering: &Ordering) -> (ShiftedSymbolic, ShiftedSymbolic) {
    let analyse =
        |at| ShiftedSymbolic::new_with_split(k.as_ref(), m.as_ref(), ordering, at).unwrap();
    (analyse(Some(0)), analyse(None))
}

/// Split and unsplit solves of `(K − σM) x = b` for each kind, with both nested-dissection
/// orderings (METIS and drumvib's own); also the residual of the split solve and equal inertia.
fn compare_solves(k: &Sp, m: &Sp, shifts: &[(f64, FactorKind)]) {
    for ordering in [Ordering::Metis, Ordering::NestedDissection] {
        compare_solves_with(k, m, shifts, &ordering);
    }
}

fn compare_solves_with(k: &Sp, m: &Sp, shifts: &[(f64, FactorKind)], ordering: &Ordering) {
    let n = k.nrows();
    let (split, plain) = split_and_plain(k, m, ordering);
    let [n0, n1, ns] = split.split_sizes().expect("a balanced split exists");
    assert_eq!(n0 + n1 + ns, n);
    assert!(n0.min(n1) * 4 >= n0 + n1, "{n0} {n1}");
    assert!(plain.split_sizes().is_none());
    // the split's counts (halves' own columns and a dense separator) against faer's symbolic
    // factor of the whole matrix: equal up to supernode relaxation and separator fill (equal
    // to the last digit on the 2k and 10k cabinets)
    let (a, b) = (split.nnz_l() as f64, plain.nnz_l() as f64);
    assert!(
        (a - b).abs() <= 0.01 * b,
        "{ordering:?}: nnz(L) split {a} vs {b}"
    );
    let (a, b) = (split.flops(), plain.flops());
    assert!(
        (a - b).abs() <= 0.01 * b,
        "{ordering:?}: flops split {a:e} vs {b:e}"
    );
    let b = rhs(n, 6, 7);
    for &(sigma, kind) in shifts {
        let fs = split
            .factor(k.as_ref(), m.as_ref(), sigma, kind, 1e-13, Par::Seq)
            .unwrap();
        let fp = plain
            .factor(k.as_ref(), m.as_ref(), sigma, kind, 1e-13, Par::Seq)
            .unwrap();
        assert!(fs.is_split(), "{ordering:?}: {kind:?} at {sigma} fell back");
        assert!(!fp.is_split());
        assert_eq!(fs.inertia(), fp.inertia(), "{kind:?} at {sigma}");
        let mut xs = b.clone();
        fs.solve_in_place(xs.as_mut(), Par::Seq);
        let mut xp = b.clone();
        fp.solve_in_place(xp.as_mut(), Par::Seq);
        let d = rel_diff(&xs, &xp);
        assert!(
            d < 1e-10,
            "{ordering:?}: {kind:?} at σ = {sigma}: split vs unsplit {d:e}"
        );
        // residual of the split solve: ‖b − (K − σM)x‖ / (‖K‖‖x‖) small
        let a = plain.assemble(k.as_ref(), m.as_ref(), sigma).unwrap();
        let mut ax = Mat::zeros(n, b.ncols());
        sym_lower_matmat(a.as_ref(), xs.as_ref(), ax.as_mut(), Par::Seq);
        let r = rel_diff(&ax, &b);
        assert!(r < 1e-6, "{kind:?} at σ = {sigma}: residual {r:e}");
    }
}

#[test]
fn split_solves_agree_with_unsplit_on_the_2k_cabinet() {
    let (k, m) = cabinet("cabinet_2k");
    // σ = 0 (definite) and σ above the first few eigenvalues (f ≈ 16 Hz: λ ≈ 1.0e4)
    compare_solves(
        &k,
        &m,
        &[
            (0.0, FactorKind::Llt),
            (1.006e4, FactorKind::Lblt),
            (1.006e4, FactorKind::Ldlt),
        ],
    );
}

#[test]
fn split_solves_agree_with_unsplit_on_the_10k_cabinet() {
    let (k, m) = cabinet("cabinet_10k");
    compare_solves(
        &k,
        &m,
        &[(0.0, FactorKind::Llt), (1.006e4, FactorKind::Lblt)],
    );
}

#[test]
fn split_inertia_counts_dense_eigenvalues_below_each_shift() {
    let (k, m) = grid(14, 12, 3);
    let lam = dense_eigenvalues(&k, &m);
    for ordering in [Ordering::Metis, Ordering::NestedDissection] {
        let split =
            ShiftedSymbolic::new_with_split(k.as_ref(), m.as_ref(), &ordering, Some(0)).unwrap();
        assert!(split.split_sizes().is_some(), "{ordering:?}");
        inertia_counts(&k, &m, &split, &lam);
    }
}

fn inertia_counts(k: &Sp, m: &Sp, split: &ShiftedSymbolic, lam: &[f64]) {
    let n = k.nrows();
    for i in [0usize, 1, 5, 20, 60, 150, n - 2] {
        let sigma = 0.5 * (lam[i] + lam[i + 1]);
        for kind in [FactorKind::Lblt, FactorKind::Ldlt] {
            let f = split
                .factor(k.as_ref(), m.as_ref(), sigma, kind, 1e-13, Par::Seq)
                .unwrap();
            assert!(f.is_split(), "{kind:?} at λ gap {i} fell back");
            let inertia = f.inertia();
            assert_eq!(
                inertia.negative,
                i + 1,
                "{kind:?} between λ{i} and λ{}",
                i + 1
            );
            assert_eq!(inertia.positive, n - i - 1);
        }
    }
    // below the spectrum LLᵀ succeeds, above the lowest eigenvalue it reports indefiniteness
    let f = split.factor(
        k.as_ref(),
        m.as_ref(),
        0.5 * lam[0],
        FactorKind::Llt,
        1e-13,
        Par::Seq,
    );
    assert_eq!(f.unwrap().inertia().negative, 0);
    let e = split.factor(
        k.as_ref(),
        m.as_ref(),
        0.5 * (lam[3] + lam[4]),
        FactorKind::Llt,
        1e-13,
        Par::Seq,
    );
    assert!(
        matches!(e, Err(EigenError::NotPositiveDefinite { .. })),
        "{e:?}"
    );
}

#[test]
fn split_singular_dof_is_named() {
    // ungrounded grid: one node (both DOFs) disconnected from the springs has mass but no
    // stiffness, so K − 0·M has an exactly zero pivot there
    let (nx, ny) = (14, 12);
    let (k0, m) = grid(nx, ny, 5);
    let n = k0.nrows();
    let node = 2 * (5 * nx + 7); // an interior node, away from the clamp
    let mut t = Vec::new();
    let s = k0.symbolic();
    for j in 0..n {
        for p in s.col_range(j) {
            let i = s.row_idx()[p];
            if i / 2 == node / 2 || j / 2 == node / 2 {
                continue;
            }
            t.push(Triplet::new(i, j, k0.val()[p]));
        }
    }
    t.push(Triplet::new(node, node, 0.0));
    t.push(Triplet::new(node + 1, node + 1, 0.0));
    let k = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
    let (split, plain) = split_and_plain(&k, &m, &Ordering::NestedDissection);
    assert!(split.split_sizes().is_some());
    // LBLᵀ: the split path falls back to the unsplit intranode LBLᵀ on a zero pivot, so it
    // gives the very same answer (faer's intranode LBLᵀ turns an exactly zero column into a
    // NaN pivot elsewhere, a limitation of the unsplit path)
    let lblt = |s: &ShiftedSymbolic| {
        s.factor(
            k.as_ref(),
            m.as_ref(),
            0.0,
            FactorKind::Lblt,
            1e-13,
            Par::Seq,
        )
        .map(|f| f.inertia())
    };
    let (a, b) = (lblt(&split), lblt(&plain));
    assert!(a.is_err());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    match split.factor(
        k.as_ref(),
        m.as_ref(),
        0.0,
        FactorKind::Ldlt,
        1e-13,
        Par::Seq,
    ) {
        Err(EigenError::SingularMatrix { dof, .. }) => {
            assert!(dof == node || dof == node + 1, "Ldlt: dof {dof}")
        }
        other => panic!("Ldlt: expected SingularMatrix, got {other:?}"),
    }
    match split.factor(
        k.as_ref(),
        m.as_ref(),
        0.0,
        FactorKind::Llt,
        1e-13,
        Par::Seq,
    ) {
        Err(EigenError::NotPositiveDefinite { dof, .. })
        | Err(EigenError::SingularMatrix { dof, .. }) => {
            assert!(dof == node || dof == node + 1, "Llt: dof {dof}")
        }
        other => panic!("Llt: expected an error naming the DOF, got {other:?}"),
    }
}

#[test]
fn solve_sparse_eigenvalues_unchanged_by_the_split() {
    let (k, m) = cabinet("cabinet_10k");
    let params = EigenParams {
        n_modes: 6,
        shift: Some(0.0),
        require_definite: true,
        ..Default::default()
    };
    let (split, plain) = split_and_plain(&k, &m, &Ordering::Metis);
    assert!(split.split_sizes().is_some());
    let a = solve_sparse_with_symbolic(&split, k.as_ref(), m.as_ref(), &params).unwrap();
    let b = solve_sparse_with_symbolic(&plain, k.as_ref(), m.as_ref(), &params).unwrap();
    assert_eq!(a.eigenvalues.len(), b.eigenvalues.len());
    for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues) {
        assert!((x - y).abs() <= 1e-10 * y.abs(), "{x} vs {y}");
    }
}

#[test]
fn split_free_cabinet_at_zero_shift_is_singular() {
    // free–free: six rigid-body modes give tiny (not zero) pivots in floating point
    let path = format!("{}/../meshes/cabinet_2k.msh", env!("CARGO_MANIFEST_DIR"));
    let (mesh, _) = read_msh(&path).expect("mesh");
    let model =
        ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
            .build()
            .expect("model");
    let sys = fem::modal::assemble_system(&model, &[], MassKind::Consistent).expect("assembly");
    let (k, m) = (sys.k(), sys.m());
    let split =
        ShiftedSymbolic::new_with_split(k, m, &Ordering::NestedDissection, Some(0)).unwrap();
    assert!(split.split_sizes().is_some());
    for kind in [FactorKind::Llt, FactorKind::Ldlt, FactorKind::Lblt] {
        match split.factor(k, m, 0.0, kind, 1e-10, Par::Seq) {
            Err(EigenError::SingularMatrix { dof, .. })
            | Err(EigenError::NotPositiveDefinite { dof, .. }) => assert!(dof < k.nrows()),
            other => panic!("{kind:?}: expected a singular-matrix error, got {other:?}"),
        }
    }
}

/// K and M on one pattern (the assembler's) are refilled entry by entry; the same pencil with
/// one explicit zero added to M's pattern goes through faer's argsort. Both give the same
/// `K − σM` values and the same solutions.
#[test]
fn shared_pattern_refill_equals_the_argsort_refill() {
    let (k, m) = cabinet("cabinet_2k");
    assert_eq!(k.symbolic().col_ptr(), m.symbolic().col_ptr());
    // M with one extra stored zero far off the pattern: the union differs from K's pattern
    let n = k.nrows();
    let mut tm: Vec<Triplet<usize, usize, f64>> = Vec::new();
    let ms = m.symbolic();
    for j in 0..n {
        for p in ms.col_range(j) {
            tm.push(Triplet::new(ms.row_idx()[p], j, m.val()[p]));
        }
    }
    let (r, c) = (n - 1, 0);
    assert!(!ms.row_idx()[ms.col_range(c)].contains(&r));
    tm.push(Triplet::new(r, c, 0.0));
    let m2 = SparseColMat::try_new_from_triplets(n, n, &tm).unwrap();
    let sigma = 1.006e4;
    let shared = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    let sorted = ShiftedSymbolic::new(k.as_ref(), m2.as_ref(), &Ordering::Amd).unwrap();
    assert_eq!(shared.nnz_a() + 1, sorted.nnz_a());
    let a1 = shared.assemble(k.as_ref(), m.as_ref(), sigma).unwrap();
    let a2 = sorted.assemble(k.as_ref(), m2.as_ref(), sigma).unwrap();
    let dense = |a: &Sp| a.to_dense();
    let diff = &dense(&a1) - &dense(&a2);
    assert_eq!(diff.norm_max(), 0.0);
    let mut rng = Rng(7);
    let b = Mat::<f64>::from_fn(n, 3, |_, _| rng.next() - 0.5);
    let mut x1 = b.clone();
    let mut x2 = b.clone();
    let f1 = shared
        .factor(
            k.as_ref(),
            m.as_ref(),
            sigma,
            FactorKind::Ldlt,
            1e-13,
            Par::Seq,
        )
        .unwrap();
    let f2 = sorted
        .factor(
            k.as_ref(),
            m2.as_ref(),
            sigma,
            FactorKind::Ldlt,
            1e-13,
            Par::Seq,
        )
        .unwrap();
    f1.solve_in_place(x1.as_mut(), Par::Seq);
    f2.solve_in_place(x2.as_mut(), Par::Seq);
    assert!((&x1 - &x2).norm_max() <= 1e-10 * x1.norm_max());
    assert_eq!(f1.inertia(), f2.inertia());
}

/// An analysis of K and M on one pattern keeps no copy of it, only a fingerprint: K and M on
/// another pattern with the same number of entries (one entry moved within its column) are
/// refused with an error instead of being read through the analysed one; the analysed K and M
/// still factor.
#[test]
fn shared_pattern_analysis_refuses_another_pattern_of_the_same_size() {
    let (k, m) = cabinet("cabinet_2k");
    let n = k.nrows();
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Metis).unwrap();
    // move the last stored entry of the first column whose last row is not n − 1 down one row
    let ks = k.symbolic();
    let j = (0..n)
        .find(|&j| {
            let r = ks.col_range(j);
            r.len() > 1 && ks.row_idx()[r.end - 1] < n - 1
        })
        .expect("a column to change");
    let moved = |a: &Sp| {
        let s = a.symbolic();
        let mut t: Vec<Triplet<usize, usize, f64>> = Vec::new();
        for c in 0..n {
            for p in s.col_range(c) {
                let last = c == j && p == s.col_range(c).end - 1;
                let row = s.row_idx()[p] + usize::from(last);
                t.push(Triplet::new(row, c, a.val()[p]));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    };
    let (k2, m2) = (moved(&k), moved(&m));
    assert_eq!(k2.compute_nnz(), k.compute_nnz());
    let Err(err) = sym.factor(
        k2.as_ref(),
        m2.as_ref(),
        0.0,
        FactorKind::Ldlt,
        1e-13,
        Par::Seq,
    ) else {
        panic!("another pattern is accepted");
    };
    assert!(
        err.to_string().contains("not on the pattern"),
        "unexpected error: {err}"
    );
    let f = sym
        .factor(
            k.as_ref(),
            m.as_ref(),
            0.0,
            FactorKind::Llt,
            1e-13,
            Par::Seq,
        )
        .expect("the analysed pencil factors");
    assert_eq!(f.inertia().negative, 0);
}

/// The Ritz refinement locks the pairs already below the residual target and refines the
/// others against them: on the 2k cabinet with a loose Lanczos tolerance (so that some pairs
/// need refinement and some do not) the modes equal those of a tight solve to 1e-9, every
/// residual meets the target, and the vectors stay M-orthonormal to 1e-13: 1.9e-15 here, and
/// 4.9e-13 at tolerance 1e-5 when the refined vectors are not M-orthogonalised against the
/// locked ones (they keep small components along lower modes).
#[test]
fn loose_tolerance_refinement_keeps_the_modes_and_their_m_orthonormality() {
    let (k, m) = cabinet("cabinet_2k");
    let tight = fem::eigen::solve_sparse(k.as_ref(), m.as_ref(), &EigenParams::default()).unwrap();
    for tolerance in [1e-5, 1e-6] {
        let p = EigenParams {
            n_modes: 12,
            tolerance,
            ..EigenParams::default()
        };
        let loose = fem::eigen::solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
        for (i, (a, b)) in tight.eigenvalues.iter().zip(&loose.eigenvalues).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * a.abs(),
                "tolerance {tolerance:e}, mode {i}: {a} vs {b}"
            );
        }
        for (i, r) in loose.relative_residuals.iter().enumerate() {
            assert!(
                *r <= 1e-8,
                "tolerance {tolerance:e}, mode {i}: residual {r:e}"
            );
        }
        let c = loose.vectors.ncols();
        let mp = fem::eigen::sym_lower_mul(m.as_ref(), loose.vectors.as_ref(), Par::Seq);
        let g = loose.vectors.transpose() * &mp;
        let err = (&g - Mat::<f64>::identity(c, c)).norm_max();
        assert!(err <= 1e-13, "tolerance {tolerance:e}: ΦᵀMΦ − I = {err:e}");
    }
}

#[test]
fn side_job_runs_once_beside_a_split_factorisation_and_never_unsplit() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering as AtomicOrdering};
    let (k, m) = grid(14, 12, 3);
    let (split, plain) = split_and_plain(&k, &m, &Ordering::Metis);
    assert!(split.split_sizes().is_some());
    for (sym, expected) in [(&split, 1), (&plain, 0)] {
        let calls = AtomicUsize::new(0);
        let side = |_: &AtomicBool| {
            calls.fetch_add(1, AtomicOrdering::Relaxed);
        };
        let f = sym
            .factor_with_side(
                k.as_ref(),
                m.as_ref(),
                0.0,
                FactorKind::Llt,
                1e-13,
                Par::Seq,
                &side,
            )
            .unwrap();
        assert_eq!(f.is_split(), expected == 1);
        assert_eq!(calls.load(AtomicOrdering::Relaxed), expected);
    }
}

#[test]
fn a_prefaulted_basis_of_any_size_leaves_the_modes_bit_for_bit() {
    use std::sync::atomic::AtomicBool;
    let (k, m) = grid(14, 12, 3);
    let split =
        ShiftedSymbolic::new_with_split(k.as_ref(), m.as_ref(), &Ordering::Metis, Some(0)).unwrap();
    let params = EigenParams {
        n_modes: 6,
        shift: Some(0.0),
        require_definite: true,
        ..Default::default()
    };
    let solve = || solve_sparse_with_symbolic(&split, k.as_ref(), m.as_ref(), &params).unwrap();
    // the solve's own prefault beside its factorisation
    let reference = solve();
    let bigger = EigenParams {
        n_modes: 20,
        ..params.clone()
    };
    for (p, stop) in [(&params, false), (&params, true), (&bigger, false)] {
        // a whole basis, none of its columns (capacity only), one too wide
        split.prefault_basis(p, &AtomicBool::new(stop));
        let s = solve();
        assert_eq!(s.eigenvalues, reference.eigenvalues, "stop {stop}");
        assert_eq!(s.vectors, reference.vectors, "stop {stop}");
        assert_eq!(s.info.solves, reference.info.solves);
    }
}
