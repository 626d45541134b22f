//! One-at-a-time design study with finite-difference sensitivities (the reference study's
//! §5.2: Eq. 33, Tables 3 and 4, Figs. 10 and 11).
//!
//! Each variable in turn takes `levels` evenly spaced values from its lower to its upper
//! bound (5 levels over ±50 % of nominal in the reference study) while the others stay
//! nominal. With level spacing `h` and objective `G`, at a level `b`:
//!
//! * Eq. 33 of the reference study is the forward difference
//!   `S = (G(b + h) − G(b)) / h` (its limit `Δb → 0` taken at the level spacing, as a design
//!   study over fixed levels does); at the last level, where `b + h` is outside the study,
//!   the backward difference `(G(b) − G(b − h)) / h`. Error `O(h)`.
//! * Central difference `(G(b + h) − G(b − h)) / (2h)`, error `−G‴ h² / 6 + O(h⁴)`; one-sided
//!   (as above) at the two end levels.
//! * Normalised sensitivity `∂G/∂b · b / G` (dimensionless, the percentage change of `G` per
//!   percent of `b`), from the central difference; `None` where `G = 0`.
//! * Half-step check: the same difference at `h/2` (the mid-points between levels, `levels − 1`
//!   extra evaluations per variable) and Richardson's extrapolation of the pair,
//!   `D* = D(h/2) + (D(h/2) − D(h)) / (2^p − 1)` with `p = 2` for central and `p = 1` for
//!   one-sided differences (Richardson 1911; e.g. Press et al., *Numerical Recipes*, §5.7).
//!   `D(h) − D*` and `D(h/2) − D*` estimate the finite-difference errors.

use std::collections::HashMap;

use super::eval::{Evaluation, evaluate_all};
use super::{DesignVariable, StudyError, nominal_point, validate_all};

/// Options of [`design_study`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DesignStudyOptions {
    /// Number of levels per variable, evenly from lower to upper bound (default 5, ≥ 2).
    pub levels: usize,
    /// Also evaluate the mid-points between levels for the half-step check (default true).
    pub half_step_check: bool,
}

impl Default for DesignStudyOptions {
    fn default() -> Self {
        Self {
            levels: 5,
            half_step_check: true,
        }
    }
}

/// Which finite difference a derivative is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Difference {
    /// `(G(b + h) − G(b)) / h`.
    Forward,
    /// `(G(b) − G(b − h)) / h`.
    Backward,
    /// `(G(b + h) − G(b − h)) / (2h)`.
    Central,
}

impl Difference {
    /// Order of the truncation error (`1` one-sided, `2` central).
    pub fn order(self) -> i32 {
        match self {
            Difference::Central => 2,
            _ => 1,
        }
    }
}

/// The half-step check of one level.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HalfStepCheck {
    /// The difference used at `h/2` (the same kind as [`StudyRow::central_scheme`]).
    pub scheme: Difference,
    /// The half step `h/2` (SI).
    pub step: f64,
    /// `D(h/2)` per objective.
    pub derivative: Vec<f64>,
    /// Richardson extrapolation `D*` of `D(h)` and `D(h/2)` per objective.
    pub richardson: Vec<f64>,
    /// Estimated error of [`StudyRow::central`], `D(h) − D*`.
    pub central_error: Vec<f64>,
    /// Estimated error of [`HalfStepCheck::derivative`], `D(h/2) − D*`.
    pub half_error: Vec<f64>,
    /// Estimated error of the Eq. 33 sensitivity, [`StudyRow::sensitivity`] `− D*`.
    pub sensitivity_error: Vec<f64>,
}

/// One row of Table 3 / Table 4: a level of one variable.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudyRow {
    /// Trial number within the variable, from 1.
    pub trial: usize,
    /// The variable's value (SI).
    pub value: f64,
    /// Objectives OB1.. at this level.
    pub objectives: Vec<f64>,
    /// Eq. 33 sensitivity `∂OB/∂DV` per objective (forward; backward at the last level).
    pub sensitivity: Vec<f64>,
    /// The difference used for [`StudyRow::sensitivity`].
    pub sensitivity_scheme: Difference,
    /// Central-difference sensitivity per objective (one-sided at the end levels).
    pub central: Vec<f64>,
    /// The difference used for [`StudyRow::central`].
    pub central_scheme: Difference,
    /// Normalised sensitivity `central · DV / OB` per objective (`None` where `OB = 0`).
    pub normalised: Vec<Option<f64>>,
    /// The half-step check, when requested.
    pub half_step: Option<HalfStepCheck>,
}

/// The study of one variable.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VariableStudy {
    /// The variable's name.
    pub name: String,
    /// Index of the variable.
    pub index: usize,
    /// Level spacing `h` (SI).
    pub step: f64,
    /// One row per level.
    pub rows: Vec<StudyRow>,
}

/// Result of [`design_study`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DesignStudy {
    /// The nominal design and its objectives.
    pub nominal: Evaluation,
    /// One study per variable, in the order given.
    pub variables: Vec<VariableStudy>,
    /// Every distinct point evaluated (levels and half-step mid-points), in evaluation order.
    pub evaluations: Vec<Evaluation>,
    /// The options used.
    pub options: DesignStudyOptions,
}

/// The levels of a variable: `lower + j h`, `h = (upper − lower)/(levels − 1)`, with a level
/// within `1e-12` relative of the nominal snapped to it (so the nominal point is shared).
pub(crate) fn levels_of(v: &DesignVariable, levels: usize) -> Vec<f64> {
    let h = (v.upper - v.lower) / (levels - 1) as f64;
    (0..levels)
        .map(|j| {
            let x = if j + 1 == levels {
                v.upper
            } else {
                v.lower + j as f64 * h
            };
            if (x - v.nominal).abs() <= 1e-12 * v.nominal.abs().max(h) {
                v.nominal
            } else {
                x
            }
        })
        .collect()
}

/// A list of distinct points (bitwise), each evaluated once.
#[derive(Default)]
struct PointSet {
    points: Vec<Vec<f64>>,
    index: HashMap<Vec<u64>, usize>,
}

impl PointSet {
    fn insert(&mut self, p: Vec<f64>) -> usize {
        let key: Vec<u64> = p.iter().map(|v| v.to_bits()).collect();
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        self.points.push(p);
        self.index.insert(key, self.points.len() - 1);
        self.points.len() - 1
    }
}

fn diff(a: &[f64], b: &[f64], h: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| (a - b) / h).collect()
}

/// Run the one-at-a-time design study: every level of every variable (others nominal) and,
/// with [`DesignStudyOptions::half_step_check`], the mid-points between levels, evaluated in
/// parallel in one batch ([`evaluate_all`]; `progress(done, total)`); the nominal point is
/// evaluated once.
///
/// # Errors
/// Invalid variables or `levels < 2` ([`StudyError::InvalidVariable`],
/// [`StudyError::InvalidOption`]); any evaluation error (see [`evaluate_all`]).
pub fn design_study<F, O, E>(
    vars: &[DesignVariable],
    f: &F,
    options: &DesignStudyOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<DesignStudy, StudyError<E>>
where
    F: Fn(&[f64]) -> Result<O, E> + Sync,
    O: Into<Vec<f64>>,
    E: Send,
{
    validate_all(vars)?;
    let nl = options.levels;
    if nl < 2 {
        return Err(StudyError::InvalidOption {
            option: "levels",
            reason: format!("{nl} levels; a design study needs at least 2"),
        });
    }
    let x0 = nominal_point(vars);
    let mut set = PointSet::default();
    let nominal_id = set.insert(x0.clone());
    // ids[i] = (level ids, mid-point ids) of variable i
    let mut ids = Vec::with_capacity(vars.len());
    for (i, v) in vars.iter().enumerate() {
        let at = |value: f64| {
            let mut p = x0.clone();
            p[i] = value;
            p
        };
        let lv = levels_of(v, nl);
        let level_ids: Vec<usize> = lv.iter().map(|&b| set.insert(at(b))).collect();
        let mid_ids: Vec<usize> = if options.half_step_check {
            lv.windows(2)
                .map(|w| set.insert(at(0.5 * (w[0] + w[1]))))
                .collect()
        } else {
            Vec::new()
        };
        ids.push((lv, level_ids, mid_ids));
    }
    let values = evaluate_all(&set.points, f, progress)?;

    let mut variables = Vec::with_capacity(vars.len());
    for (i, (v, (lv, level_ids, mid_ids))) in vars.iter().zip(&ids).enumerate() {
        let h = (v.upper - v.lower) / (nl - 1) as f64;
        let g = |j: usize| values[level_ids[j]].as_slice();
        let mut rows = Vec::with_capacity(nl);
        for (j, &b) in lv.iter().enumerate() {
            let last = j + 1 == nl;
            let (sensitivity, sensitivity_scheme) = if last {
                (diff(g(j), g(j - 1), h), Difference::Backward)
            } else {
                (diff(g(j + 1), g(j), h), Difference::Forward)
            };
            let (central, central_scheme) = if j == 0 {
                (diff(g(1), g(0), h), Difference::Forward)
            } else if last {
                (diff(g(j), g(j - 1), h), Difference::Backward)
            } else {
                (diff(g(j + 1), g(j - 1), 2.0 * h), Difference::Central)
            };
            let normalised = central
                .iter()
                .zip(g(j))
                .map(|(d, ob)| (*ob != 0.0).then(|| d * b / ob))
                .collect();
            let half_step = options.half_step_check.then(|| {
                let m = |k: usize| values[mid_ids[k]].as_slice();
                let derivative = match central_scheme {
                    Difference::Forward => diff(m(0), g(0), 0.5 * h),
                    Difference::Backward => diff(g(j), m(j - 1), 0.5 * h),
                    Difference::Central => diff(m(j), m(j - 1), h),
                };
                let denom = f64::from(2i32.pow(central_scheme.order() as u32) - 1);
                let richardson: Vec<f64> = derivative
                    .iter()
                    .zip(&central)
                    .map(|(dh2, dh)| dh2 + (dh2 - dh) / denom)
                    .collect();
                let err = |d: &[f64]| d.iter().zip(&richardson).map(|(d, r)| d - r).collect();
                HalfStepCheck {
                    scheme: central_scheme,
                    step: 0.5 * h,
                    central_error: err(&central),
                    half_error: err(&derivative),
                    sensitivity_error: err(&sensitivity),
                    derivative,
                    richardson,
                }
            });
            rows.push(StudyRow {
                trial: j + 1,
                value: b,
                objectives: g(j).to_vec(),
                sensitivity,
                sensitivity_scheme,
                central,
                central_scheme,
                normalised,
                half_step,
            });
        }
        variables.push(VariableStudy {
            name: v.name.clone(),
            index: i,
            step: h,
            rows,
        });
    }
    let evaluations = set
        .points
        .into_iter()
        .zip(values.iter().cloned())
        .map(|(x, objectives)| Evaluation { x, objectives })
        .collect();
    Ok(DesignStudy {
        nominal: Evaluation {
            x: x0,
            objectives: values[nominal_id].clone(),
        },
        variables,
        evaluations,
        options: options.clone(),
    })
}
