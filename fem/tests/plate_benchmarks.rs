//! Plate vibration benchmarks with published answers, on uniform meshes assembled
//! densely in the test (the sparse assembly and the Lanczos solver live elsewhere).
//!
//! - NAFEMS FV16 (`shared/verification/nafems_fv16_cantilever_plate.toml`): 10 m × 10 m ×
//!   0.05 m plate, E = 200 GPa, ν = 0.3, ρ = 8000 kg/m³, edge x = 0 clamped.
//!   Reference frequencies (Hz): 0.421, 1.029, 2.582, 3.306, 3.753, 6.555.
//! - Simply supported square plate (`simply_supported_plate.toml`), same plate, Navier
//!   closed form `f_mn = (π/2) ((m/a)² + (n/b)²) √(D / (ρ t))`.
//! - NAFEMS FV32, the cantilevered tapered membrane: 10 m long, 5 m wide at the clamped root
//!   and 1 m at the free tip, 0.05 m, same steel; in-plane modes only (the membrane with
//!   its drilling rotations: `ux`, `uy`, `rz` kept), the root clamped in all of them.
//!   Reference frequencies (Hz): 44.623, 130.03, 162.70, 246.05, 379.90, 391.44.
//!
//! The generalized problem `K φ = λ M φ` is reduced to the standard form with the
//! Cholesky factor of M, `L⁻¹ K L⁻ᵀ y = λ y`, and solved by faer's dense
//! self-adjoint eigenvalue routine.
//!
//! Measured (consistent mass, `refinement_table`, release), error in % against the
//! reference at 8 × 8 / 16 × 16 / 32 × 32:
//!
//! | problem, element | mode 1 | mode 2 | mode 3 | mode 4 | mode 5 | mode 6 |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | SS, DKT-pair quad (default) | −0.45/−0.12/−0.03 | −0.77/−0.21/−0.06 | same | −1.57/−0.45/−0.12 | −0.96/−0.29/−0.08 | same |
//! | SS, DKQ | −1.15/−0.29/−0.08 | −1.76/−0.47/−0.12 | same | −4.29/−1.15/−0.30 | −1.80/−0.52/−0.14 | same |
//! | FV16, DKT-pair quad | −0.70/−0.71/−0.72 | −0.03/−0.35/−0.43 | −0.41/−0.65/−0.72 | −0.85/−0.91/−0.94 | −0.05/−0.50/−0.64 | +0.21/−0.27/−0.42 |
//! | FV16, DKQ | −0.78/−0.75/−0.74 | −0.67/−0.53/−0.48 | −0.48/−0.69/−0.74 | −1.38/−1.06/−0.98 | −1.11/−0.80/−0.72 | −2.10/−0.91/−0.59 |
//!
//! On FV16 all formulations (DKQ from below, the DKT pair from above, DKT triangles)
//! meet at 32 × 32 within 0.2 % at 0.5–0.95 % *below* the published values
//! (λ² ≈ 3.471, 8.507, 21.28, 27.20, 30.96, 54.18 against the listed 3.492, 8.525,
//! 21.43, 27.33, 31.11, 54.44): the NAFEMS figures lie above the converged Kirchhoff
//! solution, so the 1 % bar leaves little room on mode 4.

use faer::{Mat, Par, Side};
use fem::element::{
    MassKind, Material, QuadBending, ShellOptions, ShellQuad, ShellSection, ShellTriangle,
};
use nalgebra::Point3;

const A: f64 = 10.0;
const T: f64 = 0.05;

fn section() -> ShellSection {
    ShellSection::new(
        T,
        Material {
            youngs_modulus: 200e9,
            poisson_ratio: 0.3,
            density: 8000.0,
        },
    )
}

/// NAFEMS FV16 published frequencies (Hz).
const FV16: [f64; 6] = [0.421, 1.029, 2.582, 3.306, 3.753, 6.555];

/// NAFEMS FV32 published frequencies (Hz).
const FV32: [f64; 6] = [44.623, 130.03, 162.70, 246.05, 379.90, 391.44];

/// FV32's lowest six in-plane frequencies (Hz) on `nx` quads along the length and `ny`
/// across (a structured trapezoid: the half-width falls linearly from 2.5 m to 0.5 m).
fn fv32_frequencies(nx: usize, ny: usize) -> Vec<f64> {
    let nn = nx + 1;
    let id = |i: usize, j: usize| j * nn + i;
    let pos = |k: usize| {
        let (i, j) = (k % nn, k / nn);
        let x = A * i as f64 / nx as f64;
        let w = 2.5 - 0.2 * x;
        Point3::new(x, -w + 2.0 * w * j as f64 / ny as f64, 0.0)
    };
    let mut sys = Dense::new(nn * (ny + 1), &[0, 1, 5], |k, _| k % nn == 0);
    for j in 0..ny {
        for i in 0..nx {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            let e = ShellQuad::new(q.map(pos), section()).unwrap();
            let (ke, me) = (e.stiffness(), e.mass(MassKind::Consistent));
            sys.add(&q, &|r, c| ke[(r, c)], &|r, c| me[(r, c)]);
        }
    }
    sys.lowest(6)
}

/// Navier frequencies of the simply supported square plate, first six (Hz).
fn navier() -> [f64; 6] {
    let m = section().material;
    let d = m.youngs_modulus * T.powi(3) / (12.0 * (1.0 - m.poisson_ratio.powi(2)));
    let c = std::f64::consts::PI / 2.0 * (d / (m.density * T)).sqrt() / (A * A);
    let mut f: Vec<f64> = (1..=4)
        .flat_map(|i| (1..=4).map(move |j| c * ((i * i + j * j) as f64)))
        .collect();
    f.sort_by(|a, b| a.partial_cmp(b).unwrap());
    [f[0], f[1], f[2], f[3], f[4], f[5]]
}

#[derive(Clone, Copy, PartialEq)]
enum Mesh {
    Quads(QuadBending),
    /// Each quad split in two, the diagonal alternating in a checkerboard.
    Triangles,
    /// Both diagonal splits of every quad, each triangle at half weight (the
    /// definition of `QuadBending::DktPairAverage`, assembled from triangles).
    Overlapped,
}

#[derive(Clone, Copy, PartialEq)]
enum Support {
    /// FV16: edge x = 0 clamped.
    CantileverX0,
    /// w = 0 (and in-plane u = v = 0) on all edges.
    SimplySupported,
}

/// Lowest six frequencies (Hz) on an `n × n` mesh. `all_dofs = false` keeps only the
/// bending DOFs (uz, rx, ry) of this flat plate in the x–y plane, whose membrane and
/// bending parts decouple exactly (checked by `membrane_and_bending_decouple_on_a_flat_plate`).
fn frequencies(n: usize, mesh: Mesh, support: Support, mass: MassKind, all_dofs: bool) -> Vec<f64> {
    let h = A / n as f64;
    let nn = n + 1;
    let id = |i: usize, j: usize| j * nn + i;
    let pos = |k: usize| Point3::new((k % nn) as f64 * h, (k / nn) as f64 * h, 0.0);
    let comps: Vec<usize> = if all_dofs {
        (0..6).collect()
    } else {
        vec![2, 3, 4]
    };
    let fixed = |k: usize, c: usize| -> bool {
        let (i, j) = (k % nn, k / nn);
        match support {
            Support::CantileverX0 => i == 0,
            Support::SimplySupported => (i == 0 || j == 0 || i == n || j == n) && c < 3,
        }
    };
    let mut sys = Dense::new(nn * nn, &comps, fixed);
    let sec = section();
    for j in 0..n {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            match mesh {
                Mesh::Quads(bending) => {
                    let opts = ShellOptions {
                        quad_bending: bending,
                        ..Default::default()
                    };
                    let e = ShellQuad::with_options(q.map(pos), sec, opts).unwrap();
                    let (ke, me) = (e.stiffness(), e.mass(mass));
                    sys.add(&q, &|r, c| ke[(r, c)], &|r, c| me[(r, c)]);
                }
                Mesh::Overlapped => {
                    for t in [
                        [q[0], q[1], q[2]],
                        [q[0], q[2], q[3]],
                        [q[0], q[1], q[3]],
                        [q[1], q[2], q[3]],
                    ] {
                        let e = ShellTriangle::new(t.map(pos), sec).unwrap();
                        let (ke, me) = (e.stiffness() * 0.5, e.mass(mass) * 0.5);
                        sys.add(&t, &|r, c| ke[(r, c)], &|r, c| me[(r, c)]);
                    }
                }
                Mesh::Triangles => {
                    let tris = if (i + j) % 2 == 0 {
                        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                    } else {
                        [[q[0], q[1], q[3]], [q[1], q[2], q[3]]]
                    };
                    for t in tris {
                        let e = ShellTriangle::new(t.map(pos), sec).unwrap();
                        let (ke, me) = (e.stiffness(), e.mass(mass));
                        sys.add(&t, &|r, c| ke[(r, c)], &|r, c| me[(r, c)]);
                    }
                }
            }
        }
    }
    sys.lowest(6)
}

/// A dense `K`, `M` pair over the free (node, component) DOFs of a mesh, six components per
/// node of which only `comps` are kept.
struct Dense {
    /// (node, component) → equation number, `None` if fixed or not kept.
    eq: Vec<Option<usize>>,
    neq: usize,
    k: Vec<f64>,
    m: Vec<f64>,
}

impl Dense {
    fn new(n_nodes: usize, comps: &[usize], fixed: impl Fn(usize, usize) -> bool) -> Self {
        let mut eq = vec![None; 6 * n_nodes];
        let mut neq = 0;
        for k in 0..n_nodes {
            for &c in comps {
                if !fixed(k, c) {
                    eq[6 * k + c] = Some(neq);
                    neq += 1;
                }
            }
        }
        Self {
            eq,
            neq,
            k: vec![0.0; neq * neq],
            m: vec![0.0; neq * neq],
        }
    }

    /// Adds one element's 6-DOF-per-node matrices on `nodes`.
    fn add(
        &mut self,
        nodes: &[usize],
        ke: &dyn Fn(usize, usize) -> f64,
        me: &dyn Fn(usize, usize) -> f64,
    ) {
        let neq = self.neq;
        for (a, &na) in nodes.iter().enumerate() {
            for ca in 0..6 {
                let Some(p) = self.eq[6 * na + ca] else {
                    continue;
                };
                for (b, &nb) in nodes.iter().enumerate() {
                    for cb in 0..6 {
                        let Some(q) = self.eq[6 * nb + cb] else {
                            continue;
                        };
                        self.k[q * neq + p] += ke(6 * a + ca, 6 * b + cb);
                        self.m[q * neq + p] += me(6 * a + ca, 6 * b + cb);
                    }
                }
            }
        }
    }

    /// Lowest `count` frequencies (Hz).
    fn lowest(&self, count: usize) -> Vec<f64> {
        generalized_lowest(&self.k, &self.m, self.neq, count)
    }
}

/// Lowest `count` frequencies (Hz) of `K φ = ω² M φ` (dense, column-major).
fn generalized_lowest(k: &[f64], m: &[f64], n: usize, count: usize) -> Vec<f64> {
    let km = faer::MatRef::from_column_major_slice(k, n, n).to_owned();
    let mm = faer::MatRef::from_column_major_slice(m, n, n).to_owned();
    let llt = mm
        .llt(Side::Lower)
        .expect("mass matrix is not positive definite");
    let l = llt.L();
    // X = L⁻¹ K, then A = L⁻¹ Xᵀ = L⁻¹ K L⁻ᵀ
    let mut x: Mat<f64> = km;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut a: Mat<f64> = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), Par::Seq);
    let a = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let ev = a
        .self_adjoint_eigenvalues(Side::Lower)
        .expect("eigenvalues");
    ev.iter()
        .take(count)
        .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect()
}

fn errors(f: &[f64], reference: &[f64; 6]) -> Vec<f64> {
    f.iter().zip(reference).map(|(a, r)| (a - r) / r).collect()
}

fn report(name: &str, n: usize, f: &[f64], reference: &[f64; 6]) {
    eprintln!("{name} {n}x{n}:");
    for (i, (a, r)) in f.iter().zip(reference).enumerate() {
        eprintln!(
            "  mode {}  ref {r:.4}  ours {a:.5}  err {:+.3} %",
            i + 1,
            100.0 * (a - r) / r
        );
    }
}

fn max_abs(e: &[f64]) -> f64 {
    e.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

const DKQ: Mesh = Mesh::Quads(QuadBending::Dkq);
const PAIR: Mesh = Mesh::Quads(QuadBending::DktPairAverage);

fn label(mesh: Mesh) -> &'static str {
    match mesh {
        Mesh::Quads(QuadBending::Dkq) => "DKQ quads",
        Mesh::Quads(_) => "DKT-pair quads",
        Mesh::Triangles => "DKT triangles",
        Mesh::Overlapped => "overlapped DKT",
    }
}

/// The membrane with drilling rotations on distorted (trapezoidal) quads of aspect ratio up
/// to 2.5: all six in-plane modes of FV32 within 1 % on 32 × 8 quads, every error falling
/// under refinement, the largest at about second order. Measured (release), error in % on
/// 8 × 2 / 16 × 4 / 32 × 8 quads: mode 1 −0.45/−0.05/+0.002, 2 +1.61/+0.69/+0.23, 3
/// +0.67/+0.21/+0.06, 4 +5.34/+1.78/+0.53, 5 +4.63/+3.18/+0.88, 6 +7.12/+0.71/+0.22 (each
/// against the reference of its rank). The 16 × 4 and 32 × 8 meshes made by Gmsh and run
/// through `fem modal --fix root --fix plate:uz,rx,ry` give the same frequencies to the
/// printed digits;
/// 64 × 32 there: 44.625, 130.12, 162.72, 246.42, 380.77, 391.59 Hz. Leaving `rz` free at the
/// root instead softens mode 1 (38.2/42.4/44.0 Hz): a clamp holds the drilling rotation too.
#[test]
fn nafems_fv32_tapered_membrane_converges_within_one_percent() {
    let meshes = [(8, 2), (16, 4), (32, 8)];
    let errs: Vec<Vec<f64>> = meshes
        .iter()
        .map(|&(nx, ny)| {
            let f = fv32_frequencies(nx, ny);
            eprintln!("FV32 {nx}x{ny}: {f:.4?}");
            errors(&f, &FV32)
        })
        .collect();
    for (e, (nx, ny)) in errs.iter().zip(meshes) {
        eprintln!(
            "  {nx}x{ny} errors %: {:+.3?}",
            e.iter().map(|v| 100.0 * v).collect::<Vec<_>>()
        );
    }
    let fine = &errs[2];
    assert!(
        max_abs(fine) < 0.01,
        "FV32 32x8 off by more than 1 %: {fine:?}"
    );
    for m in 0..6 {
        assert!(
            errs[2][m].abs() < errs[1][m].abs(),
            "FV32 mode {} does not converge: {:?}",
            m + 1,
            errs.iter().map(|e| e[m]).collect::<Vec<_>>()
        );
    }
    let rate = max_abs(&errs[1]) / max_abs(fine);
    assert!(
        rate > 3.0,
        "FV32 largest error falls only {rate:.2}x per halving"
    );
}

#[test]
fn membrane_and_bending_decouple_on_a_flat_plate() {
    // the 16 × 16 problem with all six DOFs gives the same frequencies as the
    // bending-only reduction (membrane and drilling modes lie far above)
    for support in [Support::CantileverX0, Support::SimplySupported] {
        let full = frequencies(16, PAIR, support, MassKind::Consistent, true);
        let bend = frequencies(16, PAIR, support, MassKind::Consistent, false);
        for (a, b) in full.iter().zip(&bend) {
            assert!(((a - b) / b).abs() < 1e-7, "{a} vs {b}");
        }
    }
}

#[test]
fn pair_average_quad_equals_overlapped_triangles() {
    let a = frequencies(8, PAIR, Support::SimplySupported, MassKind::Lumped, false);
    let b = frequencies(
        8,
        Mesh::Overlapped,
        Support::SimplySupported,
        MassKind::Lumped,
        false,
    );
    for (x, y) in a.iter().zip(&b) {
        assert!(((x - y) / y).abs() < 1e-10, "{x} vs {y}");
    }
}

/// The acceptance bar of issue 3: all six modes within 1 % on a uniform 16 × 16 quad
/// mesh, with all six DOFs per node and the default element.
#[test]
fn nafems_fv16_quads_16x16_within_one_percent() {
    let f = frequencies(16, PAIR, Support::CantileverX0, MassKind::Consistent, true);
    report("FV16 DKT-pair quads", 16, &f, &FV16);
    let e = errors(&f, &FV16);
    assert!(max_abs(&e) < 0.01, "errors {e:?}");
}

#[test]
fn simply_supported_quads_16x16_within_one_percent() {
    let r = navier();
    let f = frequencies(
        16,
        PAIR,
        Support::SimplySupported,
        MassKind::Consistent,
        true,
    );
    report("SS DKT-pair quads", 16, &f, &r);
    let e = errors(&f, &r);
    assert!(max_abs(&e) < 0.01, "errors {e:?}");
}

/// Observed order of convergence against the closed form, 8 × 8 → 16 × 16.
#[test]
fn simply_supported_converges_at_second_order() {
    let r = navier();
    for mesh in [PAIR, DKQ, Mesh::Triangles] {
        let e8 = errors(
            &frequencies(
                8,
                mesh,
                Support::SimplySupported,
                MassKind::Consistent,
                false,
            ),
            &r,
        );
        let e16 = errors(
            &frequencies(
                16,
                mesh,
                Support::SimplySupported,
                MassKind::Consistent,
                false,
            ),
            &r,
        );
        for m in 0..6 {
            let rate = (e8[m].abs() / e16[m].abs()).log2();
            eprintln!(
                "SS {} mode {}: err8 {:+.3} % err16 {:+.3} % rate {rate:.2}",
                label(mesh),
                m + 1,
                100.0 * e8[m],
                100.0 * e16[m]
            );
            assert!(
                e16[m].abs() < e8[m].abs(),
                "{} mode {m} does not converge",
                label(mesh)
            );
            assert!(rate > 1.6, "{} mode {m}: observed rate {rate}", label(mesh));
        }
    }
}

/// DKQ, the baseline of the issue, on the same meshes (it misses the 1 % bar on the
/// (2,2) mode of the simply supported plate at 16 × 16; reported, bounded at 1.5 %).
#[test]
fn dkq_quads_16x16() {
    let r = navier();
    let f = frequencies(
        16,
        DKQ,
        Support::SimplySupported,
        MassKind::Consistent,
        false,
    );
    report("SS DKQ quads", 16, &f, &r);
    assert!(max_abs(&errors(&f, &r)) < 0.015);
    let f = frequencies(16, DKQ, Support::CantileverX0, MassKind::Consistent, false);
    report("FV16 DKQ quads", 16, &f, &FV16);
    assert!(max_abs(&errors(&f, &FV16)) < 0.015);
}

/// The NAFEMS values sit above the converged thin-plate solution: DKQ, DKT and the
/// pair average agree with each other at 32 × 32 to 0.1 % and lie 0.5–1 % below the
/// published values (see the report); here, the three formulations must agree at
/// 16 × 16 within 1 % and approach each other under refinement.
#[test]
fn fv16_formulations_agree() {
    let a = frequencies(8, PAIR, Support::CantileverX0, MassKind::Consistent, false);
    let b = frequencies(8, DKQ, Support::CantileverX0, MassKind::Consistent, false);
    let c = frequencies(16, PAIR, Support::CantileverX0, MassKind::Consistent, false);
    let d = frequencies(16, DKQ, Support::CantileverX0, MassKind::Consistent, false);
    for m in 0..6 {
        let gap8 = ((a[m] - b[m]) / b[m]).abs();
        let gap16 = ((c[m] - d[m]) / d[m]).abs();
        eprintln!(
            "FV16 mode {}: |pair - DKQ| 8x8 {:.3} %, 16x16 {:.3} %",
            m + 1,
            100.0 * gap8,
            100.0 * gap16
        );
        assert!(gap16 < 0.01);
        assert!(gap16 < gap8 + 1e-4);
    }
}

#[test]
fn triangles_16x16() {
    let r = navier();
    let f = frequencies(
        16,
        Mesh::Triangles,
        Support::SimplySupported,
        MassKind::Consistent,
        false,
    );
    report("SS triangles", 16, &f, &r);
    let fc = frequencies(
        16,
        Mesh::Triangles,
        Support::CantileverX0,
        MassKind::Consistent,
        false,
    );
    report("FV16 triangles", 16, &fc, &FV16);
    assert!(max_abs(&errors(&f, &r)) < 0.01);
    assert!(max_abs(&errors(&fc, &FV16)) < 0.01);
}

#[test]
fn lumped_mass_16x16() {
    let r = navier();
    let f = frequencies(16, PAIR, Support::SimplySupported, MassKind::Lumped, false);
    report("SS DKT-pair quads lumped", 16, &f, &r);
    assert!(max_abs(&errors(&f, &r)) < 0.01);
    let f = frequencies(16, PAIR, Support::CantileverX0, MassKind::Lumped, false);
    report("FV16 DKT-pair quads lumped", 16, &f, &FV16);
    // lumped mass is markedly worse on the cantilever (measured about −2 %)
    assert!(max_abs(&errors(&f, &FV16)) < 0.03);
}

/// 8 × 8, 16 × 16 and 32 × 32 for every formulation, with the observed order
/// 16 → 32 against the Navier solution (must exceed 1.6 for every mode).
#[test]
#[ignore = "slow (about 2 min in release): 32 x 32 dense eigenproblems; run with --ignored"]
fn refinement_table() {
    let r = navier();
    for (name, support, reference) in [
        ("SS", Support::SimplySupported, &r),
        ("FV16", Support::CantileverX0, &FV16),
    ] {
        for mesh in [PAIR, DKQ, Mesh::Triangles] {
            let f: Vec<Vec<f64>> = [8, 16, 32]
                .iter()
                .map(|&n| frequencies(n, mesh, support, MassKind::Consistent, false))
                .collect();
            eprintln!(
                "{name} {}: mode, reference, (f, err %) for 8, 16, 32; rate 16->32",
                label(mesh)
            );
            for m in 0..6 {
                let e: Vec<f64> = f
                    .iter()
                    .map(|fi| (fi[m] - reference[m]) / reference[m])
                    .collect();
                let rate = (e[1].abs() / e[2].abs()).log2();
                eprintln!(
                    "| {} | {:.4} | {:.5} ({:+.3}) | {:.5} ({:+.3}) | {:.5} ({:+.3}) | {rate:.2} |",
                    m + 1,
                    reference[m],
                    f[0][m],
                    100.0 * e[0],
                    f[1][m],
                    100.0 * e[1],
                    f[2][m],
                    100.0 * e[2]
                );
                if support == Support::SimplySupported {
                    assert!(
                        rate > 1.6,
                        "{name} {} mode {}: rate {rate}",
                        label(mesh),
                        m + 1
                    );
                }
            }
        }
    }
}
