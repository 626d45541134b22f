//! Eigen-solver tests: closed forms, dense vs sparse, rigid-body modes, repeated eigenvalues,
//! Sturm check, singular shifts, participation factors.

use std::f64::consts::PI;

use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Par};
use fem::eigen::{
    EigenError, EigenParams, EigenSolution, FactorKind, Ordering, ShiftedSymbolic, participation,
    rigid_body_influence, solve_dense, solve_sparse, sturm_check, sym_lower_mul,
};

type Sp = SparseColMat<usize, f64>;
/// Symmetric triplets `(row, col, value)`.
type Trip = Vec<(usize, usize, f64)>;

/// Seeded SplitMix64 in [0, 1).
pub(crate) struct Rng(pub(crate) u64);
impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Lower triangle from symmetric triplets given with any (row, col) order.
fn lower(n: usize, t: &[(usize, usize, f64)]) -> Sp {
    let tr: Vec<_> = t
        .iter()
        .map(|&(i, j, v)| Triplet::new(i.max(j), i.min(j), v))
        .collect();
    SparseColMat::try_new_from_triplets(n, n, &tr).unwrap()
}

fn identity(n: usize) -> Sp {
    lower(n, &(0..n).map(|i| (i, i, 1.0)).collect::<Vec<_>>())
}

/// Chain of `n` masses `mass` and springs `k`; `fixed` attaches the first mass to ground.
fn chain(n: usize, k: f64, mass: f64, fixed: bool) -> (Sp, Sp) {
    let mut t = Vec::new();
    for i in 0..n {
        let mut d = 0.0;
        if i > 0 || fixed {
            d += k;
        }
        if i + 1 < n {
            d += k;
            t.push((i + 1, i, -k));
        }
        t.push((i, i, d));
    }
    let mm: Vec<_> = (0..n).map(|i| (i, i, mass)).collect();
    (lower(n, &t), lower(n, &mm))
}

/// 1D linear-element stiffness and consistent mass on `m` interior nodes (Dirichlet ends), h = 1.
fn fe1d(m: usize) -> (Trip, Trip) {
    let mut k = Vec::new();
    let mut ms = Vec::new();
    for i in 0..m {
        k.push((i, i, 2.0));
        ms.push((i, i, 4.0 / 6.0));
        if i + 1 < m {
            k.push((i + 1, i, -1.0));
            ms.push((i + 1, i, 1.0 / 6.0));
        }
    }
    (k, ms)
}

/// Kronecker product of symmetric lower-triangle triplet lists (full symmetric expansion).
fn kron(
    a: &[(usize, usize, f64)],
    b: &[(usize, usize, f64)],
    nb: usize,
) -> Vec<(usize, usize, f64)> {
    let full = |t: &[(usize, usize, f64)]| {
        let mut f = Vec::new();
        for &(i, j, v) in t {
            f.push((i, j, v));
            if i != j {
                f.push((j, i, v));
            }
        }
        f
    };
    let (fa, fb) = (full(a), full(b));
    let mut out = Vec::new();
    for &(i, j, va) in &fa {
        for &(p, q, vb) in &fb {
            let (r, c) = (i * nb + p, j * nb + q);
            if r >= c {
                out.push((r, c, va * vb));
            }
        }
    }
    out
}

/// 2D bilinear FE Laplacian on an m×m interior grid with consistent mass:
/// K = Kx⊗My + Mx⊗Ky, M = Mx⊗My; λ_pq = κ_p/μ_p + κ_q/μ_q,
/// κ_p = 2 − 2cos(pπ/(m+1)), μ_p = (4 + 2cos(pπ/(m+1)))/6.
fn fe2d(m: usize) -> (Sp, Sp, Vec<f64>) {
    let (k1, m1) = fe1d(m);
    let mut kt = kron(&k1, &m1, m);
    kt.extend(kron(&m1, &k1, m));
    let mt = kron(&m1, &m1, m);
    let n = m * m;
    let r = |p: usize| {
        let c = (p as f64 * PI / (m as f64 + 1.0)).cos();
        (2.0 - 2.0 * c) / ((4.0 + 2.0 * c) / 6.0)
    };
    let mut ex: Vec<f64> = (1..=m)
        .flat_map(|p| (1..=m).map(move |q| r(p) + r(q)))
        .collect();
    ex.sort_by(f64::total_cmp);
    (lower(n, &kt), lower(n, &mt), ex)
}

/// 5-point Dirichlet Laplacian, M = I: λ_pq = 4 − 2cos(pπ/(m+1)) − 2cos(qπ/(m+1)).
fn laplace5(m: usize) -> (Sp, Sp, Vec<f64>) {
    let n = m * m;
    let id = |i: usize, j: usize| i * m + j;
    let mut t = Vec::new();
    for i in 0..m {
        for j in 0..m {
            t.push((id(i, j), id(i, j), 4.0));
            if j + 1 < m {
                t.push((id(i, j + 1), id(i, j), -1.0));
            }
            if i + 1 < m {
                t.push((id(i + 1, j), id(i, j), -1.0));
            }
        }
    }
    let h = PI / (m as f64 + 1.0);
    let mut ex: Vec<f64> = (1..=m)
        .flat_map(|p| {
            (1..=m).map(move |q| 4.0 - 2.0 * (p as f64 * h).cos() - 2.0 * (q as f64 * h).cos())
        })
        .collect();
    ex.sort_by(f64::total_cmp);
    (lower(n, &t), identity(n), ex)
}

/// Weighted graph Laplacian with `comps` connected components (one zero eigenvalue each)
/// and a random SPD mass (diagonally dominant, with off-diagonal coupling on the edges).
fn random_pencil(n: usize, comps: usize, seed: u64) -> (Sp, Sp) {
    let mut rng = Rng(seed);
    let mut kt = Vec::new();
    let mut mt = Vec::new();
    let mut kd = vec![0.0; n];
    let mut md = vec![0.0; n];
    let mut edge = |i: usize, j: usize, rng: &mut Rng, kt: &mut Vec<_>, mt: &mut Vec<_>| {
        let w = 0.5 + rng.next();
        kt.push((i, j, -w));
        kd[i] += w;
        kd[j] += w;
        let c = 0.1 * rng.next();
        mt.push((i, j, c));
        md[i] += c;
        md[j] += c;
    };
    // nodes are assigned to components round-robin; a path per component plus random chords
    for c in 0..comps {
        let nodes: Vec<usize> = (c..n).step_by(comps).collect();
        for w in nodes.windows(2) {
            edge(w[0], w[1], &mut rng, &mut kt, &mut mt);
        }
        for _ in 0..2 * nodes.len() {
            let a = nodes[(rng.next() * nodes.len() as f64) as usize];
            let b = nodes[(rng.next() * nodes.len() as f64) as usize];
            if a != b {
                edge(a, b, &mut rng, &mut kt, &mut mt);
            }
        }
    }
    for i in 0..n {
        kt.push((i, i, kd[i]));
        mt.push((i, i, md[i] + 0.5 + rng.next()));
    }
    (lower(n, &kt), lower(n, &mt))
}

/// Random 3D spring network of `nodes` points (3 DOF each), each joined to its 8 nearest
/// neighbours: generically rigid, so K has exactly 6 zero eigenvalues. Lumped random masses.
fn truss3d(nodes: usize, seed: u64) -> (Sp, Sp) {
    let mut rng = Rng(seed);
    let x: Vec<[f64; 3]> = (0..nodes)
        .map(|_| [rng.next(), rng.next(), rng.next()])
        .collect();
    let mut t = Vec::new();
    let mut pairs = std::collections::BTreeSet::new();
    for a in 0..nodes {
        let mut d: Vec<(f64, usize)> = (0..nodes)
            .filter(|&b| b != a)
            .map(|b| ((0..3).map(|c| (x[a][c] - x[b][c]).powi(2)).sum::<f64>(), b))
            .collect();
        d.sort_by(|p, q| p.0.total_cmp(&q.0));
        for &(_, b) in d.iter().take(8) {
            pairs.insert((a.min(b), a.max(b)));
        }
    }
    for &(a, b) in &pairs {
        let e: Vec<f64> = (0..3).map(|c| x[b][c] - x[a][c]).collect();
        let l2: f64 = e.iter().map(|v| v * v).sum();
        let kk = (1.0 + rng.next()) / l2;
        for p in 0..3 {
            for q in 0..3 {
                let v = kk * e[p] * e[q];
                t.push((3 * a + p, 3 * a + q, v));
                t.push((3 * b + p, 3 * b + q, v));
                t.push((3 * a + p, 3 * b + q, -v));
            }
        }
    }
    let n = 3 * nodes;
    let t: Vec<_> = t
        .into_iter()
        .filter(|&(i, j, _)| i >= j || (i / 3 != j / 3))
        .collect();
    // keep each symmetric pair once: lower() maps (i, j) to the lower triangle, so drop the
    // upper copies of the within-node blocks and keep the off-node coupling once
    let t: Vec<_> = t
        .into_iter()
        .filter(|&(i, j, _)| i >= j || i / 3 != j / 3)
        .collect();
    let mut dedup = Vec::new();
    for (i, j, v) in t {
        if i / 3 == j / 3 && i < j {
            continue;
        }
        dedup.push((i, j, v));
    }
    let m: Vec<_> = (0..nodes)
        .flat_map(|a| {
            let w = 0.5 + rng.next();
            (0..3).map(move |p| (3 * a + p, 3 * a + p, w))
        })
        .collect();
    (lower(n, &dedup), lower(n, &m))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Checks residuals, M-orthonormality and ascending order of a solution.
fn check_solution(k: &Sp, m: &Sp, s: &EigenSolution, res_tol: f64) {
    let len = s.eigenvalues.len();
    assert_eq!(s.vectors.ncols(), len);
    assert_eq!(s.relative_residuals.len(), len);
    for w in s.eigenvalues.windows(2) {
        assert!(
            w[0] <= w[1],
            "eigenvalues not ascending: {:?}",
            s.eigenvalues
        );
    }
    for (i, r) in s.relative_residuals.iter().enumerate() {
        assert!(*r < res_tol, "mode {i}: residual {r:e}");
    }
    let mp = sym_lower_mul(m.as_ref(), s.vectors.as_ref(), Par::Seq);
    let g = s.vectors.transpose() * &mp;
    let err = (&g - Mat::<f64>::identity(len, len)).norm_max();
    assert!(err < 1e-9, "ΦᵀMΦ − I = {err:e}");
    let _ = k;
}

/// Frequencies of sparse and dense agree to `tol` relative (elastic) and rigid counts match.
fn compare(k: &Sp, m: &Sp, p: &EigenParams, tol: f64) -> (EigenSolution, EigenSolution) {
    let s = solve_sparse(k.as_ref(), m.as_ref(), p).unwrap();
    let d = solve_dense(k.as_ref(), m.as_ref(), p).unwrap();
    assert_eq!(s.n_rigid, d.n_rigid, "rigid counts differ");
    assert_eq!(
        s.eigenvalues.len(),
        d.eigenvalues.len(),
        "{:?} vs {:?}",
        s.eigenvalues,
        d.eigenvalues
    );
    for i in s.n_rigid..s.eigenvalues.len() {
        let e = rel(s.frequencies_hz[i], d.frequencies_hz[i]);
        assert!(
            e < tol,
            "mode {i}: sparse {} Hz vs dense {} Hz (rel {e:e})",
            s.frequencies_hz[i],
            d.frequencies_hz[i]
        );
    }
    check_solution(k, m, &s, 1e-8);
    check_solution(k, m, &d, 1e-8);
    (s, d)
}

#[test]
fn fixed_free_chain_closed_form() {
    // λ_j = (2k/m)(1 − cos((2j − 1)π/(2n + 1))), j = 1..n
    let (n, kk, mm) = (200, 3.0e5, 0.7);
    let (k, m) = chain(n, kk, mm, true);
    let p = EigenParams {
        n_modes: 8,
        ..Default::default()
    };
    let s = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
    assert_eq!(s.n_rigid, 0);
    assert_eq!(s.eigenvalues.len(), 8);
    for (j, l) in s.eigenvalues.iter().enumerate() {
        let ex = 2.0 * kk / mm * (1.0 - ((2 * j + 1) as f64 * PI / (2 * n + 1) as f64).cos());
        assert!(rel(*l, ex) < 1e-9, "mode {j}: {l} vs {ex}");
    }
    check_solution(&k, &m, &s, 1e-8);
    assert!(s.info.sturm_count == 8 && s.info.sturm_shift > s.eigenvalues[7]);
}

#[test]
fn free_free_chain_one_rigid_mode() {
    // λ_j = 2 − 2cos(jπ/n), j = 0..n−1
    let n = 150;
    let (k, m) = chain(n, 1.0, 1.0, false);
    let p = EigenParams {
        n_modes: 5,
        ..Default::default()
    };
    let (s, _) = compare(&k, &m, &p, 1e-9);
    assert_eq!(s.n_rigid, 1);
    assert_eq!(s.n_elastic(), 5);
    for (j, l) in s.elastic_eigenvalues().iter().enumerate() {
        let ex = 2.0 - 2.0 * ((j + 1) as f64 * PI / n as f64).cos();
        assert!(rel(*l, ex) < 1e-9);
    }
}

#[test]
fn dirichlet_laplacian_closed_form_with_multiplicities() {
    let m_grid = 24;
    let (k, m, ex) = laplace5(m_grid);
    // 10 lowest contain the double eigenvalues (1,2)/(2,1), (1,3)/(3,1), (2,3)/(3,2) ...
    let p = EigenParams {
        n_modes: 10,
        ..Default::default()
    };
    let s = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
    assert!(s.eigenvalues.len() >= 10);
    for (i, l) in s.eigenvalues.iter().enumerate() {
        assert!(rel(*l, ex[i]) < 1e-9, "mode {i}: {l} vs {}", ex[i]);
    }
    // every copy of a repeated eigenvalue is present
    let double = ex[1];
    assert!(rel(ex[2], double) < 1e-12);
    assert_eq!(
        s.eigenvalues
            .iter()
            .filter(|l| rel(**l, double) < 1e-9)
            .count(),
        2
    );
    check_solution(&k, &m, &s, 1e-8);
}

#[test]
fn fe_laplacian_consistent_mass_closed_form_and_dense() {
    let (k, m, ex) = fe2d(14);
    for nm in [1, 2, 3, 6] {
        // cutting at a double eigenvalue (n_modes = 2) reports the whole pair
        let p = EigenParams {
            n_modes: nm,
            ..Default::default()
        };
        let (s, _) = compare(&k, &m, &p, 1e-9);
        for (i, l) in s.eigenvalues.iter().enumerate() {
            assert!(rel(*l, ex[i]) < 1e-9, "mode {i}: {l} vs {}", ex[i]);
        }
        if nm == 2 {
            assert_eq!(
                s.eigenvalues.len(),
                3,
                "the double eigenvalue λ₂ = λ₃ is reported whole"
            );
        }
    }
}

#[test]
fn random_pencils_free_free_one_to_six_zero_modes() {
    for comps in 1..=6 {
        let (k, m) = random_pencil(300, comps, 42 + comps as u64);
        let p = EigenParams {
            n_modes: 6,
            ..Default::default()
        };
        let (s, _) = compare(&k, &m, &p, 1e-9);
        assert_eq!(s.n_rigid, comps, "components = {comps}");
    }
}

#[test]
fn truss_six_rigid_body_modes() {
    let (k, m) = truss3d(80, 7);
    let p = EigenParams {
        n_modes: 6,
        ..Default::default()
    };
    let (s, _) = compare(&k, &m, &p, 1e-9);
    assert_eq!(s.n_rigid, 6);
}

#[test]
fn block_size_one_and_amd_vs_identity() {
    let (k, m, ex) = fe2d(10);
    for (b, ord) in [
        (1, Ordering::Amd),
        (3, Ordering::Identity),
        (8, Ordering::Amd),
    ] {
        let p = EigenParams {
            n_modes: 6,
            block_size: b,
            ordering: ord,
            // the basis of 26 columns (the default before it grew to 4·nev + b) keeps the
            // b = 1 Krylov space small enough to miss the double eigenvalue (see below)
            max_basis: if b == 1 { Some(26) } else { None },
            ..Default::default()
        };
        let s = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
        for (i, l) in s.eigenvalues.iter().enumerate() {
            assert!(rel(*l, ex[i]) < 1e-9, "b = {b}, mode {i}: {l} vs {}", ex[i]);
        }
        // Regression: with b = 1 (and a Ritz tolerance of 1e-8) the single-vector Krylov space
        // missed the second copy of the double eigenvalue λ₂ = λ₃; the Sturm check caught it
        // (MissedModes { expected: 8, found: 6 }) and the retry with a larger block found it.
        if b == 1 {
            assert!(
                s.info.sturm_retries >= 1,
                "expected the Sturm retry path on b = 1"
            );
        }
        assert!(s.info.sturm_retries <= fem::eigen::STURM_RETRIES);
    }
}

#[test]
fn shift_inside_spectrum() {
    let (k, m, ex) = fe2d(12);
    // σ between λ₃ and λ₄: K − σM indefinite, 3 eigenvalues below σ
    let sigma = 0.5 * (ex[3] + ex[4]);
    let p = EigenParams {
        n_modes: 6,
        shift: Some(sigma),
        ..Default::default()
    };
    let s = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
    for (i, l) in s.eigenvalues.iter().enumerate() {
        assert!(rel(*l, ex[i]) < 1e-9, "mode {i}: {l} vs {}", ex[i]);
    }
    assert!(
        s.info.factorizations >= 3,
        "LLᵀ attempt, indefinite factor, Sturm check"
    );
}

#[test]
fn inertia_matches_dense_count_for_ldlt_and_lblt() {
    let (k, m) = random_pencil(200, 1, 5);
    let d = solve_dense(
        k.as_ref(),
        m.as_ref(),
        &EigenParams {
            n_modes: 199,
            ..Default::default()
        },
    )
    .unwrap();
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    for idx in [3usize, 17, 60] {
        let sigma = 0.5 * (d.eigenvalues[idx] + d.eigenvalues[idx + 1]);
        for kind in [FactorKind::Ldlt, FactorKind::Lblt] {
            let f = sym
                .factor(k.as_ref(), m.as_ref(), sigma, kind, 1e-14, Par::Seq)
                .unwrap();
            assert_eq!(f.inertia().negative, idx + 1, "{kind:?} at σ = {sigma}");
            assert_eq!(f.inertia().negative + f.inertia().positive, 200);
            // solve accuracy of the indefinite factor
            let b = Mat::<f64>::from_fn(200, 2, |i, j| ((i * 7 + j) % 5) as f64 - 2.0);
            let mut x = b.clone();
            f.solve_in_place(x.as_mut(), Par::Seq);
            let a = sym.assemble(k.as_ref(), m.as_ref(), sigma).unwrap();
            let r = sym_lower_mul(a.as_ref(), x.as_ref(), Par::Seq) - &b;
            assert!(r.norm_l2() < 1e-8 * b.norm_l2() * x.norm_l2().max(1.0));
        }
        assert!(matches!(
            sym.factor(
                k.as_ref(),
                m.as_ref(),
                sigma,
                FactorKind::Llt,
                1e-14,
                Par::Seq
            ),
            Err(EigenError::NotPositiveDefinite { .. })
        ));
    }
}

#[test]
fn sturm_check_catches_a_removed_mode() {
    let (k, m, _) = fe2d(12);
    let p = EigenParams {
        n_modes: 6,
        ..Default::default()
    };
    let s = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    let sc = s.info.sturm_shift;
    assert_eq!(
        sturm_check(&sym, k.as_ref(), m.as_ref(), &s.eigenvalues, sc, &p).unwrap(),
        s.eigenvalues.len()
    );
    for drop in [0, 2, s.eigenvalues.len() - 1] {
        let mut fewer = s.eigenvalues.clone();
        fewer.remove(drop);
        match sturm_check(&sym, k.as_ref(), m.as_ref(), &fewer, sc, &p) {
            Err(EigenError::MissedModes {
                expected,
                found,
                shift,
            }) => {
                assert_eq!(expected, s.eigenvalues.len());
                assert_eq!(found, s.eigenvalues.len() - 1);
                assert_eq!(shift, sc);
            }
            other => panic!("expected MissedModes, got {other:?}"),
        }
    }
}

/// The number of eigenvalues below `s`, from an indefinite factorisation of `K − sM`.
fn count_below(k: &Sp, m: &Sp, s: f64) -> usize {
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    sym.factor(k.as_ref(), m.as_ref(), s, FactorKind::Lblt, 1e-13, Par::Seq)
        .unwrap()
        .inertia()
        .negative
}

#[test]
fn a_known_count_below_a_shift_replaces_the_sturm_factorisation() {
    // a clamped problem and a free–free one (whose count includes the six rigid-body modes)
    for (k, m) in [
        {
            let (k, m, _) = fe2d(12);
            (k, m)
        },
        truss3d(80, 7),
    ] {
        let p = EigenParams {
            n_modes: 6,
            ..Default::default()
        };
        let plain = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
        let top = *plain.eigenvalues.last().unwrap();
        // the count below a shift just above the highest reported eigenvalue
        let s = top * (1.0 + 1e-6);
        let count = count_below(&k, &m, s);
        assert_eq!(count, plain.eigenvalues.len());
        let known = EigenParams {
            count_below: Some((s, count)),
            ..p.clone()
        };
        let sol = solve_sparse(k.as_ref(), m.as_ref(), &known).unwrap();
        assert_eq!(sol.eigenvalues, plain.eigenvalues);
        assert_eq!(sol.info.factorizations, plain.info.factorizations - 1);
        assert_eq!((sol.info.sturm_shift, sol.info.sturm_count), (s, count));
        // a count that does not match what was found (wrong, or more modes below `s` than
        // asked for) cannot settle the check: K − σ_c M is factored, as without a count
        for c in [count - 1, count + 1] {
            let other = EigenParams {
                count_below: Some((s, c)),
                ..p.clone()
            };
            let sol = solve_sparse(k.as_ref(), m.as_ref(), &other).unwrap();
            assert_eq!(sol.eigenvalues, plain.eigenvalues);
            assert_eq!(sol.info.factorizations, plain.info.factorizations);
            assert_eq!(sol.info.sturm_shift, plain.info.sturm_shift);
        }
        let fewer = EigenParams {
            n_modes: 4,
            count_below: Some((s, count)),
            ..p.clone()
        };
        let sol = solve_sparse(k.as_ref(), m.as_ref(), &fewer).unwrap();
        assert!(sol.eigenvalues.len() < count);
        assert_eq!(sol.info.sturm_count, sol.eigenvalues.len());
        // a count below the highest reported eigenvalue cannot confirm it: the check factors
        let below = EigenParams {
            count_below: Some((0.5 * top, 1)),
            ..p.clone()
        };
        let sol = solve_sparse(k.as_ref(), m.as_ref(), &below).unwrap();
        assert_eq!(sol.info.factorizations, plain.info.factorizations);
        assert_eq!(sol.info.sturm_shift, plain.info.sturm_shift);
        let infinite = EigenParams {
            count_below: Some((f64::INFINITY, count)),
            ..p
        };
        assert!(matches!(
            solve_sparse(k.as_ref(), m.as_ref(), &infinite),
            Err(EigenError::InvalidParameter {
                name: "count_below",
                ..
            })
        ));
    }
}

#[test]
fn singular_k_at_zero_shift_names_the_dof() {
    // clamped chain plus one DOF (index 37) that has mass but no stiffness at all
    let n = 120;
    let (k0, m) = chain(n, 1.0, 1.0, true);
    let mut t = Vec::new();
    let s = k0.symbolic();
    for j in 0..n {
        for p in s.col_range(j) {
            let i = s.row_idx()[p];
            let v = k0.val()[p];
            // cut the springs of DOF 37 and remove its diagonal; DOF 38 keeps its diagonal,
            // so its former spring to 37 now grounds the rest of the chain
            if i == 37 || j == 37 {
                continue;
            }
            let v = if i == 36 && j == 36 { v - 1.0 } else { v };
            t.push((i, j, v));
        }
    }
    t.push((37, 37, 0.0));
    let k = lower(n, &t);
    let p = EigenParams {
        n_modes: 3,
        shift: Some(0.0),
        ..Default::default()
    };
    match solve_sparse(k.as_ref(), m.as_ref(), &p) {
        Err(EigenError::SingularMatrix { dof, shift, .. }) => {
            assert_eq!(dof, 37);
            assert_eq!(shift, 0.0);
        }
        other => panic!("expected SingularMatrix, got {other:?}"),
    }
    // with the automatic negative shift the free DOF is a rigid-body mode instead
    let s = solve_sparse(
        k.as_ref(),
        m.as_ref(),
        &EigenParams {
            n_modes: 3,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.n_rigid, 1);
    assert!(s.vectors[(37, 0)].abs() > 0.99);
}

#[test]
fn free_free_at_zero_shift_is_a_typed_error() {
    // a floating-point mechanism (tiny, not exactly zero pivot) must not give garbage
    let (k, m) = truss3d(60, 3);
    let p = EigenParams {
        n_modes: 3,
        shift: Some(0.0),
        ..Default::default()
    };
    match solve_sparse(k.as_ref(), m.as_ref(), &p) {
        Err(EigenError::SingularMatrix { dof, .. }) => assert!(dof < 180),
        other => panic!("expected SingularMatrix, got {other:?}"),
    }
}

#[test]
fn effective_masses_sum_to_total_mass() {
    // full modal basis of a free–free truss: Σ_modes Γ² = diag(RᵀMR) (completeness of Φ)
    let nodes = 30;
    let (k, m) = truss3d(nodes, 11);
    let d = solve_dense(
        k.as_ref(),
        m.as_ref(),
        &EigenParams {
            n_modes: 3 * nodes - 6,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(d.eigenvalues.len(), 3 * nodes);
    // 3-DOF nodes: translation columns of the 6-DOF influence matrix restricted to ux, uy, uz
    let mut rng = Rng(1);
    let coords: Vec<[f64; 3]> = (0..nodes)
        .map(|_| [rng.next(), rng.next(), rng.next()])
        .collect();
    let r6 = rigid_body_influence(&coords, [0.5, 0.5, 0.5]);
    let r = Mat::<f64>::from_fn(3 * nodes, 3, |i, j| r6[((i / 3) * 6 + i % 3, j)]);
    let pf = participation(m.as_ref(), d.vectors.as_ref(), r.as_ref(), Par::Seq).unwrap();
    for dir in 0..3 {
        let sum: f64 = (0..3 * nodes).map(|i| pf.effective_mass[(i, dir)]).sum();
        assert!(
            rel(sum, pf.total_mass[dir]) < 1e-10,
            "dir {dir}: {sum} vs {}",
            pf.total_mass[dir]
        );
        // elastic modes of a free–free body carry no translational effective mass
        let elastic: f64 = (6..3 * nodes).map(|i| pf.effective_mass[(i, dir)]).sum();
        assert!(elastic < 1e-10 * pf.total_mass[dir]);
    }
}

#[test]
fn rigid_body_influence_is_a_rigid_motion() {
    // the rotation columns give u = e × (x − o)
    let coords = [[1.0, 2.0, 3.0], [-0.5, 0.25, 4.0]];
    let o = [0.5, -1.0, 2.0];
    let r = rigid_body_influence(&coords, o);
    for (a, x) in coords.iter().enumerate() {
        let d = [x[0] - o[0], x[1] - o[1], x[2] - o[2]];
        for e in 0..3 {
            let mut ev = [0.0; 3];
            ev[e] = 1.0;
            let cross = [
                ev[1] * d[2] - ev[2] * d[1],
                ev[2] * d[0] - ev[0] * d[2],
                ev[0] * d[1] - ev[1] * d[0],
            ];
            for c in 0..3 {
                assert_eq!(r[(6 * a + c, 3 + e)], cross[c]);
                assert_eq!(r[(6 * a + 3 + c, 3 + e)], ev[c]);
            }
        }
    }
}

#[test]
fn sparse_matmat_matches_dense() {
    let (k, _) = random_pencil(120, 2, 9);
    let x = Mat::<f64>::from_fn(120, 5, |i, j| ((i * 31 + j * 17) % 11) as f64 - 5.0);
    let kd = {
        let mut d = Mat::<f64>::zeros(120, 120);
        let s = k.symbolic();
        for j in 0..120 {
            for p in s.col_range(j) {
                let i = s.row_idx()[p];
                d[(i, j)] += k.val()[p];
                if i != j {
                    d[(j, i)] += k.val()[p];
                }
            }
        }
        d
    };
    let y_ref = &kd * &x;
    for par in [Par::Seq, Par::rayon(2)] {
        let y = sym_lower_mul(k.as_ref(), x.as_ref(), par);
        assert!((&y - &y_ref).norm_max() < 1e-12 * y_ref.norm_max());
    }
}

#[test]
fn upper_entries_are_rejected() {
    let k = SparseColMat::<usize, f64>::try_new_from_triplets(
        3,
        3,
        &[
            Triplet::new(0, 0, 2.0),
            Triplet::new(0, 1, -1.0),
            Triplet::new(1, 1, 2.0),
            Triplet::new(2, 2, 2.0),
        ],
    )
    .unwrap();
    let m = identity(3);
    assert!(matches!(
        solve_dense(k.as_ref(), m.as_ref(), &EigenParams::default()),
        Err(EigenError::NotLowerTriangular {
            matrix: "K",
            row: 0,
            col: 1
        })
    ));
}

#[test]
fn custom_orderings_and_parallel_give_the_same_modes() {
    let (k, m, ex) = fe2d(12);
    let n = 144;
    let mut rng = Rng(99);
    let mut shuffled: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        shuffled.swap(i, j);
    }
    let orders = [
        Ordering::Custom((0..n).rev().collect()),
        Ordering::Custom(shuffled),
    ];
    for ord in orders {
        for par in [Par::Seq, Par::rayon(2)] {
            let p = EigenParams {
                n_modes: 5,
                ordering: ord.clone(),
                par,
                ..Default::default()
            };
            let s = solve_sparse(k.as_ref(), m.as_ref(), &p).unwrap();
            for (i, l) in s.eigenvalues.iter().enumerate() {
                assert!(rel(*l, ex[i]) < 1e-9, "mode {i}: {l} vs {}", ex[i]);
            }
        }
    }
    // a custom ordering that is not a permutation is a typed error
    let bad = Ordering::Custom(vec![0; n]);
    assert!(matches!(
        ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &bad),
        Err(EigenError::InvalidParameter {
            name: "ordering",
            ..
        })
    ));
}

#[test]
fn symbolic_is_reused_across_shifts() {
    // one symbolic analysis, many numeric factorisations: inertia counts agree with the dense
    // spectrum at every shift
    let (k, m) = random_pencil(150, 3, 21);
    let d = solve_dense(
        k.as_ref(),
        m.as_ref(),
        &EigenParams {
            n_modes: 147,
            ..Default::default()
        },
    )
    .unwrap();
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    assert!(sym.nnz_l() >= sym.nnz_a());
    for idx in [5usize, 40, 100] {
        let sigma = 0.5 * (d.eigenvalues[idx] + d.eigenvalues[idx + 1]);
        let f = sym
            .factor(
                k.as_ref(),
                m.as_ref(),
                sigma,
                FactorKind::Lblt,
                1e-14,
                Par::Seq,
            )
            .unwrap();
        assert_eq!(f.inertia().negative, idx + 1);
    }
}

/// The Craig–Bampton path hands the `LLᵀ` of `K` at σ = 0 (already used for its constraint
/// modes) to the Lanczos instead of factoring again: same start block and iteration, so the
/// same modes as a fresh solve at σ = 0, and one factorisation fewer.
#[test]
fn given_factor_gives_the_same_modes_as_a_fresh_solve() {
    use fem::eigen::{solve_sparse_with_factor, solve_sparse_with_symbolic};
    let (k, m, exact) = fe2d(20);
    let p = EigenParams {
        n_modes: 12,
        shift: Some(0.0),
        ..Default::default()
    };
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::SupervariableAmd).unwrap();
    let fresh = solve_sparse_with_symbolic(&sym, k.as_ref(), m.as_ref(), &p).unwrap();
    let f0 = sym
        .factor(
            k.as_ref(),
            m.as_ref(),
            0.0,
            FactorKind::Llt,
            1e-13,
            Par::Seq,
        )
        .unwrap();
    // the shift comes from the factor, whatever params.shift says
    let q = EigenParams {
        shift: Some(123.0),
        ..p.clone()
    };
    let given = solve_sparse_with_factor(&sym, f0, k.as_ref(), m.as_ref(), &q).unwrap();
    assert_eq!(given.eigenvalues.len(), fresh.eigenvalues.len());
    for (a, b) in given.eigenvalues.iter().zip(&fresh.eigenvalues) {
        assert!(rel(*a, *b) <= 1e-10, "{a} vs {b}");
    }
    for (a, e) in given.eigenvalues.iter().zip(&exact) {
        assert!(rel(*a, *e) <= 1e-9, "{a} vs closed form {e}");
    }
    // shapes agree up to sign (the spectrum of this grid has double eigenvalues: compare the
    // projector onto each cluster instead of single vectors)
    let n = k.nrows();
    let g = &given.vectors;
    let f = &fresh.vectors;
    let mut i = 0;
    while i < g.ncols() {
        let mut j = i + 1;
        while j < g.ncols() && rel(given.eigenvalues[j], given.eigenvalues[i]) < 1e-6 {
            j += 1;
        }
        let pg = g.subcols(i, j - i) * g.subcols(i, j - i).transpose();
        let pf = f.subcols(i, j - i) * f.subcols(i, j - i).transpose();
        let d = (&pg - &pf).norm_max();
        assert!(
            d <= 1e-8 * pf.norm_max(),
            "cluster {i}..{j}: projectors differ by {d:e}"
        );
        i = j;
    }
    assert_eq!(n, g.nrows());
    check_solution(&k, &m, &given, 1e-8);
    assert_eq!(given.info.factorizations + 1, fresh.info.factorizations);
    // a factor of another analysis is refused
    let other = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    let f1 = other
        .factor(
            k.as_ref(),
            m.as_ref(),
            0.0,
            FactorKind::Llt,
            1e-13,
            Par::Seq,
        )
        .unwrap();
    assert!(matches!(
        solve_sparse_with_factor(&sym, f1, k.as_ref(), m.as_ref(), &p),
        Err(EigenError::InvalidParameter { name: "factor", .. })
    ));
}

/// `work` runs on the final modes while the Sturm check factors: its result is that of the
/// returned solution, and the check still counts every eigenvalue below its shift.
#[test]
fn work_overlapping_the_sturm_check_sees_the_final_modes() {
    use fem::eigen::solve_sparse_with_factor_and;
    let (k, m, exact) = fe2d(16);
    let p = EigenParams {
        n_modes: 8,
        ..Default::default()
    };
    let sym = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::SupervariableAmd).unwrap();
    let f0 = sym
        .factor(
            k.as_ref(),
            m.as_ref(),
            0.0,
            FactorKind::Llt,
            1e-13,
            Par::Seq,
        )
        .unwrap();
    let (sol, (sum, cols)) =
        solve_sparse_with_factor_and(&sym, f0, k.as_ref(), m.as_ref(), &p, |s| {
            (s.eigenvalues.iter().sum::<f64>(), s.vectors.ncols())
        })
        .unwrap();
    assert_eq!(sum, sol.eigenvalues.iter().sum::<f64>());
    assert_eq!(cols, sol.eigenvalues.len());
    let below = exact.iter().filter(|&&l| l < sol.info.sturm_shift).count();
    assert_eq!(sol.info.sturm_count, below);
    assert_eq!(below, sol.eigenvalues.len());
    check_solution(&k, &m, &sol, 1e-8);
}

/// A residual target below what floating point can show (1e-17) ends promptly: either every
/// mode is accepted at its rounding floor (each floor at least `√p·ε ≥ 2ε`, and each residual
/// below its floor), or a typed `ResidualNotMet` error, never 100 restarts; and at the default
/// target of 1e-8 the floors of this cabinet are below the target (it stays binding).
#[test]
fn an_unreachable_residual_target_ends_at_the_rounding_floor() {
    let (k, m) = crate::split::cabinet("cabinet_2k");
    let p = EigenParams {
        shift: Some(0.0),
        residual_target: 1e-17,
        max_restarts: 100,
        ..Default::default()
    };
    match solve_sparse(k.as_ref(), m.as_ref(), &p) {
        Ok(s) => {
            let f = &s.info.residual_floors;
            assert_eq!(f.len(), s.relative_residuals.len());
            for (r, fl) in s.relative_residuals.iter().zip(f) {
                assert!(*fl >= 2.0 * f64::EPSILON, "floor {fl}");
                assert!(r <= fl, "residual {r} above its floor {fl}");
            }
            assert!(s.info.restarts < 10, "{} restarts", s.info.restarts);
        }
        Err(EigenError::ResidualNotMet {
            worst_residual,
            floor,
            ..
        }) => assert!(worst_residual > floor && floor >= 2.0 * f64::EPSILON),
        Err(e) => panic!("unexpected error {e}"),
    }
    let ok = solve_sparse(
        k.as_ref(),
        m.as_ref(),
        &EigenParams {
            shift: Some(0.0),
            residual_target: 1e-13,
            ..Default::default()
        },
    )
    .expect("residuals of about 1e-10 are accepted at floors above them");
    let worst_floor = ok.info.residual_floors.iter().copied().fold(0.0, f64::max);
    assert!(
        worst_floor > 0.0 && worst_floor < 1e-8,
        "floor {worst_floor}"
    );
}
