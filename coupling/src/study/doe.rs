//! Designs of experiments over the bounds of the design variables (the reference study's
//! Table 5: a 3 × 3 full factorial over DV1 and DV2).
//!
//! Coded variables map a variable's bounds to `[−1, 1]`:
//! `x = (v − c) / s`, `c = (lower + upper)/2`, `s = (upper − lower)/2` ([`coded`], [`natural`]).
//! Every design returns points in natural (SI) units, inside the bounds.

use super::eval::evaluate_all;
use super::rng::SplitMix64;
use super::{DesignVariable, StudyError, validate_all};

/// Coded value of a natural point, `x_i = (v_i − c_i) / s_i`.
pub fn coded(vars: &[DesignVariable], v: &[f64]) -> Vec<f64> {
    vars.iter()
        .zip(v)
        .map(|(d, v)| (v - d.centre()) / d.half_range())
        .collect()
}

/// Natural (SI) value of a coded point, `v_i = c_i + s_i x_i`.
pub fn natural(vars: &[DesignVariable], x: &[f64]) -> Vec<f64> {
    vars.iter()
        .zip(x)
        .map(|(d, x)| (d.centre() + d.half_range() * x).clamp(d.lower, d.upper))
        .collect()
}

/// Kind of central composite design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CcdKind {
    /// Face-centred (`α = 1`): corners and axial points on the bounds.
    FaceCentred,
    /// Inscribed rotatable: axial points on the bounds (`±1`), corners at `±1/α`,
    /// `α = (2^k)^{1/4}` (Box & Wilson 1951; Montgomery, *Design and Analysis of
    /// Experiments*, §11.4).
    Inscribed,
}

/// Which design of experiments to run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DoeDesign {
    /// Every combination of `levels` evenly spaced values per variable (`levels^k` trials;
    /// 3 levels = lower, centre, upper, so 3 × 3 = 9 trials for 2 variables).
    FullFactorial {
        /// Levels per variable (≥ 2).
        levels: usize,
    },
    /// Latin hypercube: `trials` points, each variable's range cut into `trials` equal
    /// strata with one point per stratum (McKay, Beckman & Conover 1979), uniform within
    /// its stratum; of `candidates` such designs the one with the largest minimum pairwise
    /// distance in coded units (maximin, Johnson, Moore & Ylvisaker 1990).
    LatinHypercube {
        /// Number of trials (≥ 2).
        trials: usize,
        /// Seed of the generator (deterministic).
        seed: u64,
        /// Candidate designs for the maximin choice (≥ 1).
        candidates: usize,
    },
    /// Central composite design: `2^k` corners, `2k` axial points, one centre (the model is
    /// deterministic, so one centre point suffices). Needs `k ≥ 2`.
    CentralComposite {
        /// Face-centred or inscribed.
        kind: CcdKind,
    },
}

impl Default for DoeDesign {
    /// The reference study's 3-level full factorial.
    fn default() -> Self {
        DoeDesign::FullFactorial { levels: 3 }
    }
}

impl DoeDesign {
    /// The design's points in natural units.
    ///
    /// # Errors
    /// See [`full_factorial`], [`latin_hypercube`], [`central_composite`].
    pub fn points<E>(&self, vars: &[DesignVariable]) -> Result<Vec<Vec<f64>>, StudyError<E>> {
        match *self {
            DoeDesign::FullFactorial { levels } => full_factorial(vars, levels),
            DoeDesign::LatinHypercube {
                trials,
                seed,
                candidates,
            } => latin_hypercube(vars, trials, seed, candidates),
            DoeDesign::CentralComposite { kind } => central_composite(vars, kind),
        }
    }
}

/// Full factorial: `levels` evenly spaced values from lower to upper bound per variable, all
/// combinations; the first variable varies slowest (Table 5's order: DV1 outer, DV2 inner).
///
/// # Errors
/// Invalid variables; `levels < 2` or more than `10^7` trials ([`StudyError::InvalidOption`]).
pub fn full_factorial<E>(
    vars: &[DesignVariable],
    levels: usize,
) -> Result<Vec<Vec<f64>>, StudyError<E>> {
    validate_all(vars)?;
    let total = u32::try_from(vars.len())
        .ok()
        .and_then(|k| levels.checked_pow(k))
        .filter(|&n| n <= 10_000_000);
    let Some(total) = total.filter(|_| levels >= 2) else {
        return Err(StudyError::InvalidOption {
            option: "levels",
            reason: format!(
                "{levels} levels for {} variables: need at least 2 levels and at most 1e7 trials",
                vars.len()
            ),
        });
    };
    let lv: Vec<Vec<f64>> = vars
        .iter()
        .map(|v| super::oat::levels_of(v, levels))
        .collect();
    let k = vars.len();
    Ok((0..total)
        .map(|mut t| {
            let mut p = vec![0.0; k];
            for i in (0..k).rev() {
                p[i] = lv[i][t % levels];
                t /= levels;
            }
            p
        })
        .collect())
}

/// Minimum pairwise Euclidean distance of coded points.
fn min_distance(pts: &[Vec<f64>]) -> f64 {
    let mut best = f64::INFINITY;
    for (a, p) in pts.iter().enumerate() {
        for q in &pts[a + 1..] {
            let d: f64 = p.iter().zip(q).map(|(x, y)| (x - y) * (x - y)).sum();
            best = best.min(d);
        }
    }
    best.sqrt()
}

/// Latin hypercube of `trials` points (see [`DoeDesign::LatinHypercube`]), deterministic for
/// a `seed`; with `candidates > 1` the maximin candidate.
///
/// # Errors
/// Invalid variables; `trials < 2` or `candidates == 0` ([`StudyError::InvalidOption`]).
pub fn latin_hypercube<E>(
    vars: &[DesignVariable],
    trials: usize,
    seed: u64,
    candidates: usize,
) -> Result<Vec<Vec<f64>>, StudyError<E>> {
    validate_all(vars)?;
    if trials < 2 {
        return Err(StudyError::InvalidOption {
            option: "trials",
            reason: format!("{trials} trials; a Latin hypercube needs at least 2"),
        });
    }
    if candidates == 0 {
        return Err(StudyError::InvalidOption {
            option: "candidates",
            reason: "at least one candidate design".into(),
        });
    }
    let mut rng = SplitMix64::new(seed);
    let n = trials as f64;
    let mut best: Option<(f64, Vec<Vec<f64>>)> = None;
    for _ in 0..candidates {
        let mut pts = vec![vec![0.0; vars.len()]; trials];
        for i in 0..vars.len() {
            let mut perm: Vec<usize> = (0..trials).collect();
            rng.shuffle(&mut perm);
            for (p, &stratum) in pts.iter_mut().zip(&perm) {
                // coded in [−1, 1]: stratum of width 2/n
                p[i] = -1.0 + 2.0 * (stratum as f64 + rng.next_f64()) / n;
            }
        }
        let d = min_distance(&pts);
        if best.as_ref().is_none_or(|(bd, _)| d > *bd) {
            best = Some((d, pts));
        }
    }
    let (_, pts) = best.expect("candidates >= 1");
    Ok(pts.iter().map(|x| natural(vars, x)).collect())
}

/// Central composite design (see [`DoeDesign::CentralComposite`]): corners in the full
/// factorial order, then axial points `−α, +α` per variable, then the centre.
///
/// # Errors
/// Invalid variables; fewer than 2 or more than 20 variables ([`StudyError::InvalidOption`]).
pub fn central_composite<E>(
    vars: &[DesignVariable],
    kind: CcdKind,
) -> Result<Vec<Vec<f64>>, StudyError<E>> {
    validate_all(vars)?;
    let k = vars.len();
    if !(2..=20).contains(&k) {
        return Err(StudyError::InvalidOption {
            option: "central_composite",
            reason: format!("{k} variables; a central composite design needs 2 to 20"),
        });
    }
    let alpha = ((1usize << k) as f64).powf(0.25);
    let corner = match kind {
        CcdKind::FaceCentred => 1.0,
        CcdKind::Inscribed => 1.0 / alpha,
    };
    let mut pts = Vec::with_capacity((1 << k) + 2 * k + 1);
    for t in 0..(1usize << k) {
        pts.push(
            (0..k)
                .map(|i| {
                    if (t >> (k - 1 - i)) & 1 == 1 {
                        corner
                    } else {
                        -corner
                    }
                })
                .collect::<Vec<f64>>(),
        );
    }
    for i in 0..k {
        for s in [-1.0, 1.0] {
            let mut p = vec![0.0; k];
            p[i] = s;
            pts.push(p);
        }
    }
    pts.push(vec![0.0; k]);
    Ok(pts.iter().map(|x| natural(vars, x)).collect())
}

/// One trial of a DOE (a row of Table 5).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DoeTrial {
    /// Trial number, from 1.
    pub trial: usize,
    /// Design-variable values (SI).
    pub values: Vec<f64>,
    /// The same in coded units (`[−1, 1]`).
    pub coded: Vec<f64>,
    /// Objectives OB1...
    pub objectives: Vec<f64>,
}

/// Result of [`run_doe`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DoeResult {
    /// The design that was run.
    pub design: DoeDesign,
    /// Names of the variables, in column order.
    pub variables: Vec<String>,
    /// The trials in design order.
    pub trials: Vec<DoeTrial>,
}

impl DoeResult {
    /// Design points (SI), in trial order.
    pub fn points(&self) -> Vec<Vec<f64>> {
        self.trials.iter().map(|t| t.values.clone()).collect()
    }

    /// Objective vectors, in trial order.
    pub fn objectives(&self) -> Vec<Vec<f64>> {
        self.trials.iter().map(|t| t.objectives.clone()).collect()
    }

    /// Fit a quadratic response surface per objective ([`super::fit_surfaces`]).
    ///
    /// # Errors
    /// [`super::SurfaceError`] (too few trials, rank-deficient design).
    pub fn fit_surfaces(
        &self,
        vars: &[DesignVariable],
    ) -> Result<Vec<super::QuadraticSurface>, super::SurfaceError> {
        super::fit_surfaces(vars, &self.points(), &self.objectives())
    }
}

/// Build the design's points and evaluate them in parallel ([`evaluate_all`]).
///
/// # Errors
/// Invalid variables or design options; any evaluation error.
pub fn run_doe<F, O, E>(
    vars: &[DesignVariable],
    design: &DoeDesign,
    f: &F,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<DoeResult, StudyError<E>>
where
    F: Fn(&[f64]) -> Result<O, E> + Sync,
    O: Into<Vec<f64>>,
    E: Send,
{
    let points = design.points(vars)?;
    let values = evaluate_all(&points, f, progress)?;
    Ok(DoeResult {
        design: design.clone(),
        variables: vars.iter().map(|v| v.name.clone()).collect(),
        trials: points
            .into_iter()
            .zip(values)
            .enumerate()
            .map(|(t, (values, objectives))| DoeTrial {
                trial: t + 1,
                coded: coded(vars, &values),
                values,
                objectives,
            })
            .collect(),
    })
}
