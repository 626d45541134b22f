//! Optimisation within the bounds on the true model (the reference study's Eq. 30):
//! a bounded Nelder–Mead simplex search on a scalar merit of the objectives.
//!
//! **Merit** ([`Goal`], [`merit`]):
//! * weighted sum of normalised objectives, `Σⱼ wⱼ OBⱼ / OBⱼ⁰` (`OBⱼ⁰` the nominal design's
//!   objectives, so the terms are comparable and dimensionless);
//! * or one objective under upper limits on others, with an exact L1 penalty
//!   `OBₖ/OBₖ⁰ + μ Σⱼ max(0, (OBⱼ − Lⱼ)/|Lⱼ|)`: for `μ` above the (normalised) Lagrange
//!   multipliers the constrained minimiser is a minimiser of the merit (Nocedal & Wright,
//!   *Numerical Optimization*, 2nd ed., Thm. 17.3).
//!
//! **Search:** Nelder & Mead (1965) with the ordering and tie rules of Lagarias, Reeds,
//! Wright & Wright, "Convergence properties of the Nelder–Mead simplex method in low
//! dimensions", SIAM J. Optim. 9 (1998) 112–147, and the dimension-adaptive coefficients of
//! Gao & Han, Comput. Optim. Appl. 51 (2012) 259–277 (reflection 1, expansion `1 + 2/n`,
//! contraction `3/4 − 1/(2n)`, shrink `1 − 1/n`; for `n = 2` the classic 1, 2, ½, ½).
//! It works in coded variables `u ∈ [−1, 1]ⁿ`; bounds are kept by projecting every trial
//! point onto the box (the box is convex and the centroid inside, so contractions stay
//! inside). Projection can flatten the simplex against a bound, so on convergence the search
//! restarts from the best point with a fresh simplex until a restart no longer improves the
//! merit (Kelley, *Iterative Methods for Optimization*, SIAM 1999, §8.1.3). Repeated points
//! are not re-evaluated. The merit of the returned point is never above the start's: the
//! best point is only ever replaced by a better one.

use std::collections::HashMap;

use super::doe::{coded, natural};
use super::eval::{Evaluation, evaluate_all};
use super::{DesignVariable, StudyError, validate_all};

/// What to minimise.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// `Σⱼ wⱼ OBⱼ / |scaleⱼ|`.
    WeightedSum {
        /// Weights `wⱼ` (finite; zero drops an objective).
        weights: Vec<f64>,
        /// Normalising values `OBⱼ⁰` (nonzero), usually the nominal design's objectives.
        scale: Vec<f64>,
    },
    /// `OBₖ / |scaleₖ| + penalty · Σⱼ max(0, (OBⱼ − Lⱼ)/|Lⱼ|)` over the limited objectives.
    Constrained {
        /// Index `k` of the minimised objective.
        objective: usize,
        /// Normalising value of that objective (nonzero).
        scale: f64,
        /// Upper limit per objective (`None`: unlimited); a zero limit is not normalised.
        limits: Vec<Option<f64>>,
        /// Penalty weight `μ` (default 1e3 in [`Goal::constrained`]).
        penalty: f64,
    },
}

impl Goal {
    /// Weighted sum normalised by the nominal objectives.
    pub fn weighted_sum(weights: Vec<f64>, nominal_objectives: &[f64]) -> Self {
        Goal::WeightedSum {
            weights,
            scale: nominal_objectives.to_vec(),
        }
    }

    /// Minimise objective `objective` under `limits`, normalised by its nominal value, with
    /// the L1 penalty `μ = 1e3`.
    pub fn constrained(
        objective: usize,
        limits: Vec<Option<f64>>,
        nominal_objectives: &[f64],
    ) -> Self {
        Goal::Constrained {
            objective,
            scale: nominal_objectives
                .get(objective)
                .copied()
                .unwrap_or(f64::NAN),
            limits,
            penalty: 1e3,
        }
    }

    /// Number of objectives the goal expects.
    pub fn objective_count(&self) -> usize {
        match self {
            Goal::WeightedSum { weights, .. } => weights.len(),
            Goal::Constrained { limits, .. } => limits.len(),
        }
    }

    fn validate<E>(&self) -> Result<(), StudyError<E>> {
        let bad = |reason: String| {
            Err(StudyError::InvalidOption {
                option: "goal",
                reason,
            })
        };
        match self {
            Goal::WeightedSum { weights, scale } => {
                if weights.is_empty() || weights.len() != scale.len() {
                    return bad(format!(
                        "{} weights and {} scales",
                        weights.len(),
                        scale.len()
                    ));
                }
                if weights.iter().any(|w| !w.is_finite()) {
                    return bad("weights must be finite".into());
                }
                if scale.iter().any(|s| !s.is_finite() || *s == 0.0) {
                    return bad("scales (nominal objectives) must be finite and nonzero".into());
                }
            }
            Goal::Constrained {
                objective,
                scale,
                limits,
                penalty,
            } => {
                if *objective >= limits.len() {
                    return bad(format!("objective {objective} but {} limits", limits.len()));
                }
                if !scale.is_finite() || *scale == 0.0 {
                    return bad("scale must be finite and nonzero".into());
                }
                if !(penalty.is_finite() && *penalty > 0.0) {
                    return bad("penalty must be positive".into());
                }
                if limits.iter().flatten().any(|l| !l.is_finite()) {
                    return bad("limits must be finite".into());
                }
            }
        }
        Ok(())
    }
}

/// Merit of an objective vector and its largest normalised constraint violation
/// (`0` when feasible; always `0` for a weighted sum). `objectives.len()` must equal
/// [`Goal::objective_count`] (checked by [`optimize`] and [`best_trial`]).
pub fn merit(goal: &Goal, objectives: &[f64]) -> (f64, f64) {
    match goal {
        Goal::WeightedSum { weights, scale } => (
            weights
                .iter()
                .zip(scale)
                .zip(objectives)
                .map(|((w, s), o)| w * o / s.abs())
                .sum(),
            0.0,
        ),
        Goal::Constrained {
            objective,
            scale,
            limits,
            penalty,
        } => {
            let mut sum = 0.0;
            let mut worst = 0.0_f64;
            for (o, l) in objectives.iter().zip(limits) {
                if let Some(l) = l {
                    let v = if *l == 0.0 { o - l } else { (o - l) / l.abs() };
                    if v > 0.0 {
                        sum += v;
                        worst = worst.max(v);
                    }
                }
            }
            (objectives[*objective] / scale.abs() + penalty * sum, worst)
        }
    }
}

fn check_count<E>(goal: &Goal, index: usize, objectives: &[f64]) -> Result<(), StudyError<E>> {
    if objectives.len() != goal.objective_count() {
        return Err(StudyError::ObjectiveCount {
            index,
            expected: goal.objective_count(),
            got: objectives.len(),
        });
    }
    Ok(())
}

/// Index of the trial with the lowest merit (the first of equals), e.g. the best DOE trial
/// to start [`optimize`] from.
///
/// # Errors
/// Invalid goal, no trials, or a trial with the wrong number of objectives.
pub fn best_trial<E>(goal: &Goal, objectives: &[Vec<f64>]) -> Result<usize, StudyError<E>> {
    goal.validate()?;
    let mut best: Option<(usize, f64)> = None;
    for (i, o) in objectives.iter().enumerate() {
        check_count(goal, i, o)?;
        let m = merit(goal, o).0;
        if best.is_none_or(|(_, b)| m < b) {
            best = Some((i, m));
        }
    }
    best.map(|(i, _)| i).ok_or(StudyError::InvalidOption {
        option: "trials",
        reason: "no trials to choose from".into(),
    })
}

/// Options of the Nelder–Mead search.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NelderMeadOptions {
    /// Budget of model evaluations (default 100); a shrink step may exceed it by at most
    /// `n` evaluations.
    pub max_evaluations: usize,
    /// Convergence when every vertex is within this distance (max norm, coded units) of the
    /// best one (default 1e-3, i.e. 0.05 % of a variable's half range) ...
    pub x_tol: f64,
    /// ... and the merits of the simplex span at most this much (default 1e-6; the merit is
    /// normalised, so this is relative to the nominal design).
    pub f_tol: f64,
    /// Edge of the initial simplex in coded units (default 0.25).
    pub initial_step: f64,
    /// Most restarts after convergence (default 3).
    pub max_restarts: usize,
}

impl Default for NelderMeadOptions {
    fn default() -> Self {
        Self {
            max_evaluations: 100,
            x_tol: 1e-3,
            f_tol: 1e-6,
            initial_step: 0.25,
            max_restarts: 3,
        }
    }
}

/// Why the search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Convergence {
    /// Simplex size and merit spread below `x_tol` and `f_tol`, and the last restart did not
    /// improve the merit by more than `f_tol`.
    Converged,
    /// Converged, but the restart budget ran out while restarts still improved the merit.
    RestartsExhausted,
    /// The evaluation budget ran out first.
    MaxEvaluations,
}

/// One evaluation of the optimisation run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScoredEvaluation {
    /// Design point (SI) and objectives.
    #[serde(flatten)]
    pub evaluation: Evaluation,
    /// Its merit.
    pub merit: f64,
    /// Largest normalised constraint violation (0 when feasible).
    pub violation: f64,
}

/// Result of [`optimize`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OptimumReport {
    /// The best point found (SI), inside the bounds.
    pub x: Vec<f64>,
    /// Its objectives.
    pub objectives: Vec<f64>,
    /// Its merit.
    pub merit: f64,
    /// Its largest normalised constraint violation (0 when feasible).
    pub violation: f64,
    /// The start point and its merit.
    pub start: ScoredEvaluation,
    /// Every distinct model evaluation, in order.
    pub evaluations: Vec<ScoredEvaluation>,
    /// Best merit after each iteration.
    pub best_history: Vec<f64>,
    /// Nelder–Mead iterations.
    pub iterations: usize,
    /// Restarts made.
    pub restarts: usize,
    /// Why the search stopped.
    pub reason: Convergence,
}

struct Evaluator<'a, F> {
    vars: &'a [DesignVariable],
    f: &'a F,
    goal: &'a Goal,
    cache: HashMap<Vec<u64>, usize>,
    history: Vec<ScoredEvaluation>,
    budget: usize,
    progress: &'a (dyn Fn(usize, usize) + Sync),
    /// The start's coded point and its exact natural value (so the start is evaluated at
    /// the caller's point, not at a rounded round trip through coded units).
    pin: (Vec<f64>, Vec<f64>),
}

impl<F> Evaluator<'_, F> {
    /// Merits at coded points, evaluating the new ones in parallel.
    fn eval<O, E>(&mut self, us: &[Vec<f64>]) -> Result<Vec<f64>, StudyError<E>>
    where
        F: Fn(&[f64]) -> Result<O, E> + Sync,
        O: Into<Vec<f64>>,
        E: Send,
    {
        let xs: Vec<Vec<f64>> = us
            .iter()
            .map(|u| {
                if *u == self.pin.0 {
                    self.pin.1.clone()
                } else {
                    natural(self.vars, u)
                }
            })
            .collect();
        let key = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        let mut new: Vec<Vec<f64>> = Vec::new();
        for x in &xs {
            if !self.cache.contains_key(&key(x)) && !new.contains(x) {
                new.push(x.clone());
            }
        }
        if !new.is_empty() {
            let base = self.history.len();
            let objs = evaluate_all(&new, self.f, &|_, _| {})?;
            for (i, (x, o)) in new.into_iter().zip(objs).enumerate() {
                check_count(self.goal, base + i, &o)?;
                let (merit, violation) = merit(self.goal, &o);
                self.cache.insert(key(&x), self.history.len());
                self.history.push(ScoredEvaluation {
                    evaluation: Evaluation { x, objectives: o },
                    merit,
                    violation,
                });
            }
            (self.progress)(self.history.len().min(self.budget), self.budget);
        }
        Ok(xs
            .iter()
            .map(|x| self.history[self.cache[&key(x)]].merit)
            .collect())
    }

    fn exhausted(&self) -> bool {
        self.history.len() >= self.budget
    }
}

fn project(u: Vec<f64>) -> Vec<f64> {
    u.into_iter().map(|v| v.clamp(-1.0, 1.0)).collect()
}

/// `a + t (b − a)`, projected onto the box.
fn along(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    project(a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect())
}

/// Minimise `goal`'s merit of the model `f` within the variables' bounds by the bounded
/// Nelder–Mead search (module docs), from `start` (SI; e.g. the best DOE trial, see
/// [`best_trial`]; clamped to the bounds, and evaluated at exactly that point). `progress(evaluations, max_evaluations)`.
///
/// # Errors
/// Invalid variables, goal or options; `start` of the wrong length; any model error.
pub fn optimize<F, O, E>(
    vars: &[DesignVariable],
    f: &F,
    goal: &Goal,
    start: &[f64],
    options: &NelderMeadOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<OptimumReport, StudyError<E>>
where
    F: Fn(&[f64]) -> Result<O, E> + Sync,
    O: Into<Vec<f64>>,
    E: Send,
{
    validate_all(vars)?;
    goal.validate()?;
    let n = vars.len();
    if start.len() != n {
        return Err(StudyError::Dimension {
            index: 0,
            expected: n,
            got: start.len(),
        });
    }
    if start.iter().any(|x| !x.is_finite()) {
        return Err(StudyError::InvalidOption {
            option: "start",
            reason: format!("start point {start:?} is not finite"),
        });
    }
    let o = options;
    if o.max_evaluations < n + 2
        || !(o.x_tol > 0.0 && o.f_tol >= 0.0 && o.initial_step > 0.0 && o.initial_step <= 1.0)
    {
        return Err(StudyError::InvalidOption {
            option: "nelder_mead",
            reason: format!(
                "need max_evaluations >= n + 2, x_tol > 0, f_tol >= 0, 0 < initial_step <= 1; got {o:?}"
            ),
        });
    }
    let nf = n as f64;
    let (rho, chi) = (1.0, 1.0 + 2.0 / nf);
    let gamma = (0.75 - 0.5 / nf).max(0.5);
    let sigma = (1.0 - 1.0 / nf).max(0.5);

    let x0: Vec<f64> = vars
        .iter()
        .zip(start)
        .map(|(v, x)| x.clamp(v.lower, v.upper))
        .collect();
    let u0 = project(coded(vars, &x0));
    let mut ev = Evaluator {
        vars,
        f,
        goal,
        cache: HashMap::new(),
        history: Vec::new(),
        budget: o.max_evaluations,
        progress,
        pin: (u0.clone(), x0),
    };
    ev.eval(std::slice::from_ref(&u0))?;
    let start_eval = ev.history[0].clone();

    let fresh = |centre: &[f64]| -> Vec<Vec<f64>> {
        let mut s = vec![centre.to_vec()];
        for i in 0..n {
            let mut u = centre.to_vec();
            u[i] = if centre[i] + o.initial_step <= 1.0 {
                centre[i] + o.initial_step
            } else {
                centre[i] - o.initial_step
            };
            s.push(u);
        }
        s
    };
    let mut simplex = fresh(&u0);
    let mut fs = ev.eval(&simplex)?;
    let mut iterations = 0;
    let mut restarts = 0;
    let mut best_history = Vec::new();
    let mut last_converged: Option<f64> = None;
    let reason = loop {
        // order: stable sort keeps the older vertex first among equals (Lagarias et al.)
        let mut idx: Vec<usize> = (0..=n).collect();
        idx.sort_by(|&a, &b| fs[a].total_cmp(&fs[b]));
        simplex = idx.iter().map(|&i| simplex[i].clone()).collect();
        fs = idx.iter().map(|&i| fs[i]).collect();
        best_history.push(fs[0]);

        let size = simplex[1..]
            .iter()
            .map(|u| {
                u.iter()
                    .zip(&simplex[0])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if size <= o.x_tol && fs[n] - fs[0] <= o.f_tol {
            let improved = last_converged.is_none_or(|prev| prev - fs[0] > o.f_tol);
            if !improved {
                break Convergence::Converged;
            }
            if restarts == o.max_restarts {
                break if last_converged.is_none() {
                    Convergence::Converged
                } else {
                    Convergence::RestartsExhausted
                };
            }
            last_converged = Some(fs[0]);
            restarts += 1;
            simplex = fresh(&simplex[0]);
            fs = ev.eval(&simplex)?;
            continue;
        }
        if ev.exhausted() {
            break Convergence::MaxEvaluations;
        }
        iterations += 1;

        let mut c = vec![0.0; n];
        for u in &simplex[..n] {
            for (c, v) in c.iter_mut().zip(u) {
                *c += v / nf;
            }
        }
        let worst = simplex[n].clone();
        let xr = along(&c, &worst, -rho);
        let fr = ev.eval(std::slice::from_ref(&xr))?[0];
        let mut accept = None;
        if fs[0] <= fr && fr < fs[n - 1] {
            accept = Some((xr, fr));
        } else if fr < fs[0] {
            let xe = along(&c, &worst, -rho * chi);
            let fe = ev.eval(std::slice::from_ref(&xe))?[0];
            accept = Some(if fe < fr { (xe, fe) } else { (xr, fr) });
        } else if fr < fs[n] {
            let xoc = along(&c, &xr, gamma);
            let foc = ev.eval(std::slice::from_ref(&xoc))?[0];
            if foc <= fr {
                accept = Some((xoc, foc));
            }
        } else {
            let xic = along(&c, &worst, gamma);
            let fic = ev.eval(std::slice::from_ref(&xic))?[0];
            if fic < fs[n] {
                accept = Some((xic, fic));
            }
        }
        match accept {
            Some((x, fx)) => {
                simplex[n] = x;
                fs[n] = fx;
            }
            None => {
                let best = simplex[0].clone();
                for u in simplex.iter_mut().skip(1) {
                    *u = along(&best, u, sigma);
                }
                let rest = ev.eval(&simplex[1..])?;
                fs[1..].copy_from_slice(&rest);
            }
        }
    };
    let best = ev
        .history
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.merit.total_cmp(&b.1.merit).then(a.0.cmp(&b.0)))
        .map(|(_, e)| e.clone())
        .expect("at least the start was evaluated");
    Ok(OptimumReport {
        x: best.evaluation.x,
        objectives: best.evaluation.objectives,
        merit: best.merit,
        violation: best.violation,
        start: start_eval,
        evaluations: ev.history,
        best_history,
        iterations,
        restarts,
        reason,
    })
}
