//! Tests of `coupling::study`: design study and sensitivities, DOE, response surfaces,
//! bounded optimisation and the Pareto set, on closed-form models.

use std::convert::Infallible;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use coupling::study::*;

type R<const N: usize> = Result<[f64; N], Infallible>;

/// Relative closeness with an absolute floor.
fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

fn dv1() -> DesignVariable {
    DesignVariable::around("DV1 spring stiffness", 7500.0, 0.5)
}

fn dv2() -> DesignVariable {
    DesignVariable::around("DV2 damping", 150.0, 0.5)
}

// ---------------------------------------------------------------- evaluate_all

#[test]
fn evaluate_all_keeps_order_and_reports_progress() {
    let points: Vec<Vec<f64>> = (0..37).map(|i| vec![i as f64, 2.0 * i as f64]).collect();
    let calls = AtomicUsize::new(0);
    let seen = Mutex::new(Vec::new());
    let progress = |done: usize, total: usize| seen.lock().unwrap().push((done, total));
    let f = |x: &[f64]| -> R<2> {
        calls.fetch_add(1, Ordering::Relaxed);
        Ok([x[0] + x[1], x[0] * x[1]])
    };
    let out = evaluate_all(&points, &f, &progress).unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), 37);
    for (p, o) in points.iter().zip(&out) {
        assert_eq!(o, &vec![p[0] + p[1], p[0] * p[1]]);
    }
    let mut seen = seen.into_inner().unwrap();
    seen.sort();
    assert_eq!(seen, (1..=37).map(|d| (d, 37)).collect::<Vec<_>>());
}

#[derive(Debug, PartialEq)]
struct Boom(usize);
impl std::fmt::Display for Boom {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "boom {}", self.0)
    }
}
impl std::error::Error for Boom {}

#[test]
fn evaluate_all_returns_the_lowest_index_error() {
    let points: Vec<Vec<f64>> = (0..20).map(|i| vec![i as f64]).collect();
    let f = |x: &[f64]| -> Result<Vec<f64>, Boom> {
        let i = x[0] as usize;
        if i % 7 == 5 {
            Err(Boom(i))
        } else {
            Ok(vec![x[0]])
        }
    };
    match evaluate_all(&points, &f, &silent) {
        Err(StudyError::Model {
            index,
            point,
            source,
        }) => {
            assert_eq!((index, point, source), (5, vec![5.0], Boom(5)));
        }
        other => panic!("expected a model error, got {other:?}"),
    }
    let g = |x: &[f64]| -> Result<Vec<f64>, Boom> {
        Ok(if x[0] == 3.0 {
            vec![1.0, 2.0]
        } else {
            vec![1.0]
        })
    };
    assert!(matches!(
        evaluate_all(&points, &g, &silent),
        Err(StudyError::ObjectiveCount {
            index: 3,
            expected: 1,
            got: 2
        })
    ));
    let h = |x: &[f64]| -> Result<Vec<f64>, Boom> { Ok(vec![1.0, 1.0 / (x[0] - 4.0)]) };
    assert!(matches!(
        evaluate_all(&points, &h, &silent),
        Err(StudyError::NonFinite {
            index: 4,
            objective: 1,
            ..
        })
    ));
}

// ---------------------------------------------------------------- design study

/// Objectives with known derivatives: OB1 = k³ (cubic in DV1), OB2 = k² c (power laws),
/// OB3 = c (linear), OB4 = exp(k / k₀) + c².
fn analytic(x: &[f64]) -> R<4> {
    let (k, c) = (x[0], x[1]);
    Ok([k.powi(3), k * k * c, c, (k / 7500.0).exp() + c * c])
}

#[test]
fn design_study_levels_match_table_3_and_4_layout() {
    let vars = [dv1(), dv2()];
    let s = design_study(&vars, &analytic, &DesignStudyOptions::default(), &silent).unwrap();
    // Table 3: 3.750, 5.625, 7.500, 9.375, 11.25 N/mm; Table 4: 0.075 ... 0.225 N/(mm/s)
    for (v, nominal) in s.variables.iter().zip([7500.0, 150.0]) {
        assert_eq!(v.rows.len(), 5);
        for (j, row) in v.rows.iter().enumerate() {
            assert_eq!(row.trial, j + 1);
            assert!(close(
                row.value,
                nominal * (0.5 + 0.25 * j as f64),
                1e-14,
                0.0
            ));
            assert_eq!(row.objectives.len(), 4);
        }
        assert!(close(v.step, 0.25 * nominal, 1e-14, 0.0));
        assert_eq!(v.rows[2].value, nominal, "nominal level exactly nominal");
    }
    // others nominal: DV2's rows see k = 7500
    for row in &s.variables[1].rows {
        assert!(close(row.objectives[2], row.value, 1e-15, 0.0));
        assert!(close(row.objectives[0], 7500f64.powi(3), 1e-15, 0.0));
    }
    // 2 × 5 levels sharing the nominal point, plus 2 × 4 half-step mid-points
    assert_eq!(s.evaluations.len(), 9 + 8);
    assert_eq!(s.nominal.x, vec![7500.0, 150.0]);
    let json = serde_json::to_string(&s).unwrap();
    assert!(json.contains("\"sensitivity_scheme\":\"forward\""));

    let off = DesignStudyOptions {
        levels: 5,
        half_step_check: false,
    };
    let s2 = design_study(&vars, &analytic, &off, &silent).unwrap();
    assert_eq!(s2.evaluations.len(), 9);
    assert!(s2.variables[0].rows.iter().all(|r| r.half_step.is_none()));
}

#[test]
fn eq33_forward_and_central_differences_are_the_closed_forms() {
    let vars = [dv1(), dv2()];
    let s = design_study(&vars, &analytic, &DesignStudyOptions::default(), &silent).unwrap();
    let k = &s.variables[0];
    let h = k.step;
    for (j, row) in k.rows.iter().enumerate() {
        let b = row.value;
        // Eq. 33 on OB1 = k³: ((b+h)³ − b³)/h = 3b² + 3bh + h² (backward at the last level)
        let (fwd, scheme) = if j == 4 {
            (3.0 * b * b - 3.0 * b * h + h * h, Difference::Backward)
        } else {
            (3.0 * b * b + 3.0 * b * h + h * h, Difference::Forward)
        };
        assert_eq!(row.sensitivity_scheme, scheme);
        assert!(close(row.sensitivity[0], fwd, 1e-10, 0.0), "{j}");
        // OB3 = c does not depend on k
        assert_eq!(row.sensitivity[2], 0.0);
        if (1..4).contains(&j) {
            assert_eq!(row.central_scheme, Difference::Central);
            // central on a cubic: 3b² + h² exactly
            assert!(close(row.central[0], 3.0 * b * b + h * h, 1e-10, 0.0));
            // on k² c: exact for a quadratic; normalised sensitivity of a power law = its power
            assert!(close(row.central[1], 2.0 * b * 150.0, 1e-10, 0.0));
            assert!(close(row.normalised[1].unwrap(), 2.0, 1e-10, 0.0));
            assert!(close(
                row.normalised[0].unwrap(),
                3.0 + (h / b).powi(2),
                1e-10,
                0.0
            ));
        } else {
            assert_eq!(row.central_scheme, scheme);
            assert_eq!(row.central, row.sensitivity);
        }
    }
    // DV2: OB2 = k² c is linear in c, so every difference is exact
    for row in &s.variables[1].rows {
        assert!(close(row.sensitivity[1], 7500.0 * 7500.0, 1e-10, 0.0));
        assert!(close(row.central[1], 7500.0 * 7500.0, 1e-10, 0.0));
        assert!(close(row.normalised[1].unwrap(), 1.0, 1e-10, 0.0));
        assert!(close(row.central[2], 1.0, 1e-10, 0.0));
        assert_eq!(row.central[0], 0.0);
    }
}

#[test]
fn half_step_richardson_recovers_the_cubic_derivative_and_its_error() {
    let vars = [dv1(), dv2()];
    let s = design_study(&vars, &analytic, &DesignStudyOptions::default(), &silent).unwrap();
    let k = &s.variables[0];
    let h = k.step;
    for (j, row) in k.rows.iter().enumerate() {
        let b = row.value;
        let hs = row.half_step.as_ref().unwrap();
        assert_eq!(hs.step, 0.5 * h);
        assert_eq!(hs.scheme, row.central_scheme);
        let exact = 3.0 * b * b;
        if (1..4).contains(&j) {
            // central at h/2 on a cubic: 3b² + h²/4; Richardson (p = 2) is exact
            assert!(close(hs.derivative[0], exact + h * h / 4.0, 1e-10, 0.0));
            assert!(close(hs.richardson[0], exact, 1e-10, 0.0));
            // the stated errors are the true errors (h², h²/4; Eq. 33: 3bh + h²)
            assert!(close(hs.central_error[0], h * h, 1e-7, 0.0));
            assert!(close(hs.half_error[0], h * h / 4.0, 1e-7, 0.0));
            assert!(close(
                hs.sensitivity_error[0],
                3.0 * b * h + h * h,
                1e-8,
                0.0
            ));
        } else {
            // one-sided (p = 1): the estimate is first-order accurate; within 25 % here
            let true_err = row.central[0] - exact;
            assert!(close(hs.central_error[0], true_err, 0.25, 0.0), "{j}");
            assert!(hs.half_error[0].abs() < hs.central_error[0].abs());
        }
        // quadratic in k (OB2): every central pair agrees exactly
        if (1..4).contains(&j) {
            assert!(close(hs.derivative[1], row.central[1], 1e-9, 0.0));
            assert!(hs.central_error[1].abs() <= 1e-9 * row.central[1].abs());
        }
    }
}

/// The check: sensitivities agree with central differences at half the step, with
/// the finite-difference error shown. Model: the 1-DOF rotating-unbalance amplitude
/// (reference study Eq. 28) `X = m e ω² / √((k − M ω²)² + (c ω)²)` at 5 Hz, M = 40 kg,
/// above resonance for every level (`M ω² ≈ 39.5 kN/m > 11.25 kN/m`).
#[test]
fn sensitivities_agree_with_half_step_central_differences_on_eq28() {
    let (m, e, mass, w) = (0.3, 0.235, 40.0, 2.0 * std::f64::consts::PI * 5.0);
    let amp =
        |k: f64, c: f64| m * e * w * w / ((k - mass * w * w).powi(2) + (c * w).powi(2)).sqrt();
    let f = |x: &[f64]| -> R<1> { Ok([amp(x[0], x[1])]) };
    let vars = [dv1(), dv2()];
    let s = design_study(&vars, &f, &DesignStudyOptions::default(), &silent).unwrap();
    for v in &s.variables {
        for row in &v.rows[1..4] {
            let mut x = s.nominal.x.clone();
            let dx = 1e-4 * x[v.index];
            x[v.index] = row.value + dx;
            let fp = f(&x).unwrap()[0];
            x[v.index] = row.value - dx;
            let exact = (fp - f(&x).unwrap()[0]) / (2.0 * dx);
            let hs = row.half_step.as_ref().unwrap();
            let err = row.central[0] - exact;
            // the half step is closer; the error estimate predicts the true error to 20 %,
            // and the extrapolation is better than both
            assert!(
                (hs.derivative[0] - exact).abs() <= 0.35 * err.abs() + 1e-12,
                "{}",
                v.name
            );
            assert!(
                close(hs.central_error[0], err, 0.2, 1e-12 * exact.abs()),
                "{}: {} vs {err}",
                v.name,
                hs.central_error[0]
            );
            assert!((hs.richardson[0] - exact).abs() <= (hs.derivative[0] - exact).abs() + 1e-12);
        }
    }
}

#[test]
fn design_study_rejects_bad_input() {
    let f = |x: &[f64]| -> R<1> { Ok([x[0]]) };
    let one = DesignStudyOptions {
        levels: 1,
        half_step_check: true,
    };
    assert!(matches!(
        design_study(&[dv1()], &f, &one, &silent),
        Err(StudyError::InvalidOption {
            option: "levels",
            ..
        })
    ));
    assert!(matches!(
        design_study(&[], &f, &DesignStudyOptions::default(), &silent),
        Err(StudyError::NoVariables)
    ));
    let bad = DesignVariable::new("x", 5.0, 1.0, 4.0);
    assert!(matches!(
        design_study(&[bad], &f, &DesignStudyOptions::default(), &silent),
        Err(StudyError::InvalidVariable { .. })
    ));
}

// ---------------------------------------------------------------- DOE

#[test]
fn full_factorial_has_table_5_layout() {
    // Table 5's ranges: DV1 5.625–9.375 N/mm, DV2 0.1125–0.15 N/(mm/s)
    let vars = [
        DesignVariable::new("DV1", 7500.0, 5625.0, 9375.0),
        DesignVariable::new("DV2", 150.0, 112.5, 150.0),
    ];
    let pts = full_factorial::<Infallible>(&vars, 3).unwrap();
    let l1 = [5625.0, 7500.0, 9375.0];
    let l2 = [112.5, 131.25, 150.0];
    assert_eq!(pts.len(), 9);
    for (t, p) in pts.iter().enumerate() {
        assert!(close(p[0], l1[t / 3], 1e-14, 0.0));
        assert!(close(p[1], l2[t % 3], 1e-14, 0.0));
    }
    let r = run_doe(&vars, &DoeDesign::default(), &analytic, &silent).unwrap();
    assert_eq!(r.trials.len(), 9);
    assert_eq!(r.trials[8].trial, 9);
    assert_eq!(r.trials[4].coded, vec![0.0, 0.0]);
    assert_eq!(r.trials[0].coded, vec![-1.0, -1.0]);
    assert_eq!(
        r.trials[5].objectives,
        analytic(&r.trials[5].values).unwrap().to_vec()
    );
    assert_eq!(
        full_factorial::<Infallible>(&[dv1(), dv2(), dv1()], 4)
            .unwrap()
            .len(),
        64
    );
    assert!(full_factorial::<Infallible>(&vars, 1).is_err());
}

#[test]
fn latin_hypercube_is_stratified_seeded_and_maximin() {
    let vars = [dv1(), dv2(), DesignVariable::new("angle", 0.1, -0.2, 0.3)];
    let n = 12;
    let a = latin_hypercube::<Infallible>(&vars, n, 7, 20).unwrap();
    assert_eq!(a, latin_hypercube::<Infallible>(&vars, n, 7, 20).unwrap());
    assert_ne!(a, latin_hypercube::<Infallible>(&vars, n, 8, 20).unwrap());
    for (i, v) in vars.iter().enumerate() {
        let mut strata: Vec<usize> = a
            .iter()
            .map(|p| {
                assert!(p[i] >= v.lower && p[i] <= v.upper);
                (((p[i] - v.lower) / (v.upper - v.lower)) * n as f64).floor() as usize
            })
            .collect();
        strata.sort();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "one point per stratum");
    }
    let mind = |pts: &[Vec<f64>]| {
        let c: Vec<Vec<f64>> = pts.iter().map(|p| coded(&vars, p)).collect();
        let mut d = f64::INFINITY;
        for i in 0..c.len() {
            for j in i + 1..c.len() {
                d = d.min(
                    c[i].iter()
                        .zip(&c[j])
                        .map(|(x, y)| (x - y).powi(2))
                        .sum::<f64>(),
                );
            }
        }
        d
    };
    // the first candidate of 20 is the single-candidate design of the same seed
    let single = latin_hypercube::<Infallible>(&vars, n, 7, 1).unwrap();
    assert!(mind(&a) >= mind(&single));
    assert!(latin_hypercube::<Infallible>(&vars, 1, 7, 1).is_err());
}

#[test]
fn central_composite_designs() {
    let vars = [dv1(), dv2()];
    let fc = central_composite::<Infallible>(&vars, CcdKind::FaceCentred).unwrap();
    assert_eq!(fc.len(), 4 + 4 + 1);
    let c: Vec<Vec<f64>> = fc.iter().map(|p| coded(&vars, p)).collect();
    assert_eq!(c[0], vec![-1.0, -1.0]);
    assert_eq!(c[3], vec![1.0, 1.0]);
    assert_eq!(c[8], vec![0.0, 0.0]);
    let ins = central_composite::<Infallible>(&vars, CcdKind::Inscribed).unwrap();
    let ci: Vec<Vec<f64>> = ins.iter().map(|p| coded(&vars, p)).collect();
    assert!(close(ci[3][0], 1.0 / 2f64.sqrt(), 1e-12, 0.0)); // α = (2²)^¼ = √2
    assert!(close(ci[5][0], 1.0, 1e-12, 0.0));
    assert!(central_composite::<Infallible>(&vars[..1], CcdKind::FaceCentred).is_err());
}

// ---------------------------------------------------------------- response surfaces

/// A quadratic in natural units with its natural coefficients (intercept, linear, squares,
/// interaction order of `quadratic_terms(2)`).
const Q: [f64; 6] = [3.0, -2e-3, 0.05, 4e-7, -1e-4, 3e-6];
fn quad(x: &[f64]) -> f64 {
    Q[0] + Q[1] * x[0] + Q[2] * x[1] + Q[3] * x[0] * x[0] + Q[4] * x[1] * x[1] + Q[5] * x[0] * x[1]
}

#[test]
fn surface_reproduces_an_exact_quadratic() {
    let vars = [dv1(), dv2()];
    for pts in [
        full_factorial::<Infallible>(&vars, 3).unwrap(),
        central_composite::<Infallible>(&vars, CcdKind::FaceCentred).unwrap(),
        latin_hypercube::<Infallible>(&vars, 15, 3, 5).unwrap(),
    ] {
        let y: Vec<f64> = pts.iter().map(|p| quad(p)).collect();
        let s = QuadraticSurface::fit(&vars, &pts, &y).unwrap();
        assert!((s.r_squared - 1.0).abs() < 1e-12, "R² = {}", s.r_squared);
        assert!(s.rmse < 1e-10);
        assert_eq!(s.terms, quadratic_terms(2));
        for (a, b) in s.natural_coefficients.iter().zip(Q) {
            assert!(close(*a, b, 1e-8, 1e-12), "{a} vs {b}");
        }
        // predictions off the trials, and the gradient
        let mut rng = SplitMix64::new(11);
        for _ in 0..20 {
            let x = [
                3750.0 + 7500.0 * rng.next_f64(),
                75.0 + 150.0 * rng.next_f64(),
            ];
            assert!(close(s.predict(&x), quad(&x), 1e-10, 1e-12));
            let g = s.gradient(&x);
            let gx = Q[1] + 2.0 * Q[3] * x[0] + Q[5] * x[1];
            let gy = Q[2] + 2.0 * Q[4] * x[1] + Q[5] * x[0];
            assert!(close(g[0], gx, 1e-8, 1e-12) && close(g[1], gy, 1e-8, 1e-12));
        }
    }
}

/// Three variables exercise the interaction ordering (x₀x₁, x₀x₂, x₁x₂) and the expansion
/// to natural units with non-symmetric bounds.
#[test]
fn surface_in_three_variables_recovers_natural_coefficients() {
    let vars = [
        dv1(),
        DesignVariable::new("c", 150.0, 112.5, 150.0),
        DesignVariable::new("angle", 0.1, -0.2, 0.3),
    ];
    // terms: 1, v0, v1, v2, v0², v1², v2², v0v1, v0v2, v1v2
    let a = [1.0, 2e-4, -0.03, 0.7, 1e-8, 2e-4, -1.5, 3e-6, -4e-4, 0.02];
    let terms = quadratic_terms(3);
    assert_eq!(
        terms[7..],
        [
            Term::Interaction(0, 1),
            Term::Interaction(0, 2),
            Term::Interaction(1, 2)
        ]
    );
    let g = |v: &[f64]| -> f64 { terms.iter().zip(&a).map(|(t, a)| a * t.eval(v)).sum() };
    let pts = full_factorial::<Infallible>(&vars, 3).unwrap();
    assert_eq!(pts.len(), 27);
    let y: Vec<f64> = pts.iter().map(|p| g(p)).collect();
    let s = QuadraticSurface::fit(&vars, &pts, &y).unwrap();
    assert!((s.r_squared - 1.0).abs() < 1e-12);
    for (fit, exact) in s.natural_coefficients.iter().zip(a) {
        assert!(close(*fit, exact, 1e-7, 1e-13), "{fit} vs {exact}");
    }
    let mid = [6000.0, 120.0, 0.05];
    assert!(close(s.predict(&mid), g(&mid), 1e-11, 1e-12));
}

#[test]
fn surface_with_noise_states_its_own_r_squared() {
    let vars = [dv1(), dv2()];
    let pts = latin_hypercube::<Infallible>(&vars, 30, 5, 4).unwrap();
    let mut rng = SplitMix64::new(2026);
    let y: Vec<f64> = pts
        .iter()
        .map(|p| quad(p) + 0.05 * (rng.next_f64() - 0.5))
        .collect();
    let s = QuadraticSurface::fit(&vars, &pts, &y).unwrap();
    assert!(
        s.r_squared < 1.0 && s.r_squared > 0.9,
        "R² = {}",
        s.r_squared
    );
    // recompute the statistics from the surface's own predictions at its trials
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let sse: f64 = pts
        .iter()
        .zip(&y)
        .map(|(p, y)| (s.predict(p) - y).powi(2))
        .sum();
    let sst: f64 = y.iter().map(|y| (y - mean).powi(2)).sum();
    assert!(close(s.r_squared, 1.0 - sse / sst, 0.0, 1e-12));
    assert!(close(s.rmse, (sse / 30.0).sqrt(), 1e-10, 0.0));
    let adj = 1.0 - (1.0 - s.r_squared) * 29.0 / 24.0;
    assert!(close(s.adjusted_r_squared.unwrap(), adj, 1e-12, 0.0));
    assert!(s.adjusted_r_squared.unwrap() < s.r_squared);
    assert!(close(
        s.residual_std_error.unwrap(),
        (sse / 24.0).sqrt(),
        1e-10,
        0.0
    ));
    // noise of ±0.025 uniform: residuals are of that order, not larger
    assert!(s.max_abs_residual < 0.05);
}

#[test]
fn surface_refuses_too_few_trials_and_rank_deficient_designs() {
    let vars = [dv1(), dv2()];
    let pts = full_factorial::<Infallible>(&vars, 2).unwrap();
    let y: Vec<f64> = pts.iter().map(|p| quad(p)).collect();
    assert_eq!(
        QuadraticSurface::fit(&vars, &pts, &y),
        Err(SurfaceError::TooFewTrials {
            trials: 4,
            coefficients: 6
        })
    );
    // 7 points on the diagonal cannot separate x², y², xy
    let diag: Vec<Vec<f64>> = (0..7)
        .map(|i| {
            let t = i as f64 / 6.0;
            vec![3750.0 + 7500.0 * t, 75.0 + 150.0 * t]
        })
        .collect();
    let y: Vec<f64> = diag.iter().map(|p| quad(p)).collect();
    assert!(matches!(
        QuadraticSurface::fit(&vars, &diag, &y),
        Err(SurfaceError::RankDeficient {
            coefficients: 6,
            ..
        })
    ));
    // the DOE wrapper: one surface per objective
    let r = run_doe(&vars, &DoeDesign::default(), &analytic, &silent).unwrap();
    let surf = r.fit_surfaces(&vars).unwrap();
    assert_eq!(surf.len(), 4);
    // OB2 = k² c is not quadratic (cubic term k²c): R² < 1 but it reproduces its trials
    // with the stated R²
    for (m, s) in surf.iter().enumerate() {
        let y: Vec<f64> = r.trials.iter().map(|t| t.objectives[m]).collect();
        let mean = y.iter().sum::<f64>() / 9.0;
        let sse: f64 = r
            .trials
            .iter()
            .zip(&y)
            .map(|(t, y)| (s.predict(&t.values) - y).powi(2))
            .sum();
        let sst: f64 = y.iter().map(|y| (y - mean).powi(2)).sum();
        assert!(
            close(s.r_squared, 1.0 - sse / sst, 0.0, 1e-12),
            "objective {m}"
        );
    }
    assert!((surf[2].r_squared - 1.0).abs() < 1e-12, "OB3 = c is linear");
}

// ---------------------------------------------------------------- optimisation

fn within(vars: &[DesignVariable], x: &[f64]) -> bool {
    vars.iter()
        .zip(x)
        .all(|(v, x)| *x >= v.lower && *x <= v.upper)
}

fn short_budget() -> NelderMeadOptions {
    NelderMeadOptions {
        max_evaluations: 6,
        ..NelderMeadOptions::default()
    }
}

fn tight() -> NelderMeadOptions {
    NelderMeadOptions {
        max_evaluations: 3000,
        x_tol: 1e-7,
        f_tol: 1e-14,
        ..NelderMeadOptions::default()
    }
}

#[test]
fn rosenbrock_in_a_box() {
    let vars = [
        DesignVariable::new("x", 0.0, -2.0, 2.0),
        DesignVariable::new("y", 0.0, -1.0, 3.0),
    ];
    let calls = AtomicUsize::new(0);
    let f = |x: &[f64]| -> R<1> {
        calls.fetch_add(1, Ordering::Relaxed);
        Ok([100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)])
    };
    let goal = Goal::weighted_sum(vec![1.0], &[1.0]);
    let r = optimize(&vars, &f, &goal, &[-1.2, 1.0], &tight(), &silent).unwrap();
    assert!(
        (r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] - 1.0).abs() < 1e-4,
        "{:?}",
        r.x
    );
    assert!(r.merit < 1e-8);
    assert_eq!(r.reason, Convergence::Converged);
    assert!(r.restarts >= 1);
    assert!(r.evaluations.iter().all(|e| within(&vars, &e.evaluation.x)));
    assert_eq!(
        calls.load(Ordering::Relaxed),
        r.evaluations.len(),
        "no point evaluated twice"
    );
    assert_eq!(r.start.evaluation.x, vec![-1.2, 1.0]);
    assert!(
        r.best_history.windows(2).all(|w| w[1] <= w[0]),
        "best merit never rises"
    );
}

#[test]
fn optimum_on_a_bound() {
    // unconstrained minimum at (3, −0.5), outside x ≤ 2: the answer is (2, −0.5), f = 1
    let vars = [
        DesignVariable::new("x", 0.0, -1.0, 2.0),
        DesignVariable::new("y", 0.0, -1.0, 1.0),
    ];
    let f = |x: &[f64]| -> R<1> { Ok([(x[0] - 3.0).powi(2) + (x[1] + 0.5).powi(2)]) };
    let goal = Goal::weighted_sum(vec![1.0], &[1.0]);
    let r = optimize(&vars, &f, &goal, &[0.0, 0.0], &tight(), &silent).unwrap();
    assert_eq!(r.x[0], 2.0);
    assert!((r.x[1] + 0.5).abs() < 1e-5, "{:?}", r.x);
    assert!((r.merit - 1.0).abs() < 1e-9);
    assert!(r.evaluations.iter().all(|e| within(&vars, &e.evaluation.x)));
}

#[test]
fn constrained_quadratic_with_known_answer() {
    // min (x−2)² + (y−1)² + 1  s.t.  x + y ≤ 2  →  (1.5, 0.5), OB1 = 1.5 (KKT, λ = 1)
    let vars = [
        DesignVariable::new("x", 0.5, 0.0, 3.0),
        DesignVariable::new("y", 0.5, 0.0, 3.0),
    ];
    let f = |x: &[f64]| -> R<2> {
        Ok([
            (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2) + 1.0,
            x[0] + x[1],
        ])
    };
    let nominal = f(&[0.5, 0.5]).unwrap();
    let goal = Goal::constrained(0, vec![None, Some(2.0)], &nominal);
    let r = optimize(&vars, &f, &goal, &[0.5, 0.5], &tight(), &silent).unwrap();
    assert!(
        (r.x[0] - 1.5).abs() < 1e-4 && (r.x[1] - 0.5).abs() < 1e-4,
        "{:?}",
        r.x
    );
    assert!(r.violation < 1e-6);
    assert!((r.objectives[0] - 1.5).abs() < 1e-4);
    let (m, v) = merit(&goal, &[1.0, 3.0]);
    assert!(close(m, 1.0 / nominal[0] + 1e3 * 0.5, 1e-12, 0.0) && v == 0.5);
}

#[test]
fn optimum_from_the_best_doe_trial_is_no_worse_and_within_bounds() {
    // a smooth 4-objective stand-in for the machine (trends of Tables 3 and 4: OB2 falls with
    // damping, OB3 grows with stiffness, OB4 with damping). With weights (1, 1, 0.1, 1) and
    // normalisation by the nominal objectives (6.03, 14, 60, 62) the weighted sum is
    // (6 + 3(k − 1.1)²)/6.03 + 1/√c + 0.1 k + c in k = DV1/7500, c = DV2/150, minimal at
    // k* = 1.1 − 0.1 · 6.03/6, c* = 0.5^(2/3): inside the box.
    let vars = [dv1(), dv2()];
    let f = |x: &[f64]| -> R<4> {
        let (k, c) = (x[0] / 7500.0, x[1] / 150.0);
        Ok([
            6.0 + 3.0 * (k - 1.1).powi(2),
            14.0 / c.sqrt(),
            60.0 * k,
            62.0 * c,
        ])
    };
    let doe = run_doe(&vars, &DoeDesign::default(), &f, &silent).unwrap();
    let nominal = f(&nominal_point(&vars)).unwrap();
    let goal = Goal::weighted_sum(vec![1.0, 1.0, 0.1, 1.0], &nominal);
    let best = best_trial::<Infallible>(&goal, &doe.objectives()).unwrap();
    let best_merit = merit(&goal, &doe.trials[best].objectives).0;
    for t in &doe.trials {
        assert!(merit(&goal, &t.objectives).0 >= best_merit);
    }
    let seen = AtomicUsize::new(0);
    let progress = |d: usize, total: usize| {
        assert!(d <= total);
        seen.store(d, Ordering::Relaxed);
    };
    let r = optimize(
        &vars,
        &f,
        &goal,
        &doe.trials[best].values,
        &NelderMeadOptions::default(),
        &progress,
    )
    .unwrap();
    assert!(r.merit <= best_merit);
    assert!(within(&vars, &r.x));
    let (ks, cs) = (1.1 - 0.1 * 6.03 / 6.0, 0.5f64.powf(2.0 / 3.0));
    assert!(
        (r.x[0] / 7500.0 - ks).abs() < 2e-3 && (r.x[1] / 150.0 - cs).abs() < 2e-3,
        "{:?}",
        r.x
    );
    assert!(
        r.merit < best_merit - 1e-3,
        "the optimum improves on the DOE"
    );
    assert_eq!(r.start.merit, best_merit);
    assert_eq!(
        r.start.evaluation.x, doe.trials[best].values,
        "start evaluated exactly"
    );
    let odd = [5625.1, 112.3];
    let ro = optimize(&vars, &f, &goal, &odd, &short_budget(), &silent).unwrap();
    assert_eq!(ro.start.evaluation.x, odd.to_vec());
    assert!(seen.load(Ordering::Relaxed) > 0);
    // a tiny budget stops early and is still no worse than the start
    let short = NelderMeadOptions {
        max_evaluations: 6,
        ..NelderMeadOptions::default()
    };
    let r6 = optimize(&vars, &f, &goal, &doe.trials[best].values, &short, &silent).unwrap();
    assert_eq!(r6.reason, Convergence::MaxEvaluations);
    assert!(r6.merit <= best_merit && r6.evaluations.len() <= 6 + 2);
    // the goal must match the model's objective count
    let g2 = Goal::weighted_sum(vec![1.0], &[1.0]);
    assert!(matches!(
        optimize(&vars, &f, &g2, &nominal_point(&vars), &short, &silent),
        Err(StudyError::ObjectiveCount {
            expected: 1,
            got: 4,
            ..
        })
    ));
}

// ---------------------------------------------------------------- Pareto

#[test]
fn pareto_front_of_a_hand_built_set() {
    let pts: Vec<Vec<f64>> = [
        [1.0, 5.0], // 0 front
        [2.0, 2.0], // 1 front
        [5.0, 1.0], // 2 front
        [3.0, 3.0], // 3 dominated by 1
        [2.0, 2.0], // 4 duplicate of 1: kept
        [6.0, 6.0], // 5 dominated
        [1.0, 6.0], // 6 dominated by 0 (equal first, worse second)
    ]
    .iter()
    .map(|p| p.to_vec())
    .collect();
    assert_eq!(pareto_front(&pts), vec![0, 1, 2, 4]);
    assert!(dominates(&pts[1], &pts[3]) && !dominates(&pts[1], &pts[4]));
    // four objectives: each point best in one objective is on the front
    let four: Vec<Vec<f64>> = vec![
        vec![1.0, 9.0, 9.0, 9.0],
        vec![9.0, 1.0, 9.0, 9.0],
        vec![9.0, 9.0, 1.0, 9.0],
        vec![9.0, 9.0, 9.0, 1.0],
        vec![9.0, 9.0, 9.0, 9.0],
        vec![5.0, 5.0, 5.0, 5.0],
        vec![5.0, 5.0, 5.0, 6.0],
    ];
    assert_eq!(pareto_front(&four), vec![0, 1, 2, 3, 5]);
    assert!(pareto_front(&[]).is_empty());
}

#[test]
fn pareto_set_merges_repeated_points() {
    let e = |x: f64, o: [f64; 2]| Evaluation {
        x: vec![x],
        objectives: o.to_vec(),
    };
    let all = [
        e(0.0, [1.0, 3.0]),
        e(1.0, [2.0, 2.0]),
        e(0.0, [1.0, 3.0]),
        e(2.0, [2.5, 2.5]),
        e(3.0, [3.0, 1.0]),
    ];
    let set = pareto_set(&all);
    assert_eq!(
        set.iter().map(|e| e.x[0]).collect::<Vec<_>>(),
        vec![0.0, 1.0, 3.0]
    );
}
