//! Design studies (ADAMS/Insight's job): one-at-a-time design study with finite-difference
//! sensitivities, designs of experiments, quadratic response surfaces, bounded optimisation
//! on the true model and the Pareto set of the objectives.
//!
//! Everything here is pure numerics around a *model closure*
//! `Fn(&[f64]) -> Result<O, E> + Sync` that maps design-variable values (SI, in the order of
//! the [`DesignVariable`] slice) to the objectives (`O: Into<Vec<f64>>`, e.g. `[f64; 4]` for
//! OB1..OB4 of the reference study's Eqs. 31–32). Independent evaluations run in parallel on
//! rayon's global pool ([`evaluate_all`]); nothing here prints, reads files or spawns a pool.
//!
//! | step | function | reference study |
//! | --- | --- | --- |
//! | one at a time, 5 levels ±50 %, sensitivities | [`design_study`] | Eq. 33, Tables 3, 4, Figs. 10, 11 |
//! | full factorial / Latin hypercube / central composite | [`run_doe`], [`DoeDesign`] | Table 5 |
//! | quadratic response surface | [`QuadraticSurface::fit`] | (ADAMS/Insight's response surface) |
//! | optimisation in the bounds | [`optimize`], [`Goal`] | Eq. 30 |
//! | Pareto set | [`pareto_front`] | — |
//!
//! ```
//! use coupling::study::{DesignVariable, DesignStudyOptions, design_study, silent};
//! let vars = [DesignVariable::around("k", 7500.0, 0.5)];
//! let model = |x: &[f64]| -> Result<[f64; 1], std::convert::Infallible> { Ok([x[0] * x[0]]) };
//! let study = design_study(&vars, &model, &DesignStudyOptions::default(), &silent).unwrap();
//! let row = &study.variables[0].rows[2]; // the nominal level
//! assert!((row.central[0] - 2.0 * 7500.0).abs() < 1e-6 * 15000.0);
//! ```

mod doe;
mod eval;
mod oat;
mod optimize;
mod pareto;
mod rng;
mod surface;

pub use doe::{
    CcdKind, DoeDesign, DoeResult, DoeTrial, central_composite, coded, full_factorial,
    latin_hypercube, natural, run_doe,
};
pub use eval::{Evaluation, evaluate_all, silent};
pub use oat::{
    DesignStudy, DesignStudyOptions, Difference, HalfStepCheck, StudyRow, VariableStudy,
    design_study,
};
pub use optimize::{
    Convergence, Goal, NelderMeadOptions, OptimumReport, ScoredEvaluation, best_trial, merit,
    optimize,
};
pub use pareto::{dominates, pareto_front, pareto_set};
pub use rng::SplitMix64;
pub use surface::{QuadraticSurface, SurfaceError, Term, fit_surfaces, quadratic_terms};

/// A design variable: its name, nominal value and bounds (SI units).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesignVariable {
    /// Name shown in tables (e.g. `"DV1 spring stiffness"`).
    pub name: String,
    /// Nominal value (SI).
    pub nominal: f64,
    /// Lower bound (SI), `lower < upper`.
    pub lower: f64,
    /// Upper bound (SI).
    pub upper: f64,
}

impl DesignVariable {
    /// A variable with explicit bounds.
    pub fn new(name: impl Into<String>, nominal: f64, lower: f64, upper: f64) -> Self {
        Self {
            name: name.into(),
            nominal,
            lower,
            upper,
        }
    }

    /// A variable over `nominal · (1 ± fraction)` (the reference study uses `fraction = 0.5`,
    /// "the optimization value range is 50 %"). For a negative nominal the bounds are ordered.
    pub fn around(name: impl Into<String>, nominal: f64, fraction: f64) -> Self {
        let a = nominal * (1.0 - fraction);
        let b = nominal * (1.0 + fraction);
        Self::new(name, nominal, a.min(b), a.max(b))
    }

    /// Centre of the bounds, `(lower + upper) / 2`: coded value 0.
    pub fn centre(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }

    /// Half the range, `(upper − lower) / 2`: one coded unit.
    pub fn half_range(&self) -> f64 {
        0.5 * (self.upper - self.lower)
    }

    /// Check that the values are finite, `lower < upper` and `lower ≤ nominal ≤ upper`.
    ///
    /// # Errors
    /// [`StudyError::InvalidVariable`] naming the variable.
    pub fn validate<E>(&self) -> Result<(), StudyError<E>> {
        let bad = |reason: &str| {
            Err(StudyError::InvalidVariable {
                name: self.name.clone(),
                reason: reason.to_string(),
            })
        };
        if !(self.nominal.is_finite() && self.lower.is_finite() && self.upper.is_finite()) {
            return bad("nominal and bounds must be finite");
        }
        if self.lower >= self.upper {
            return bad("lower bound must be below the upper bound");
        }
        if self.nominal < self.lower || self.nominal > self.upper {
            return bad("nominal value must lie within the bounds");
        }
        Ok(())
    }
}

/// Validate a set of variables (non-empty, each valid).
pub(crate) fn validate_all<E>(vars: &[DesignVariable]) -> Result<(), StudyError<E>> {
    if vars.is_empty() {
        return Err(StudyError::NoVariables);
    }
    vars.iter().try_for_each(DesignVariable::validate)
}

/// The nominal point of a set of variables.
pub fn nominal_point(vars: &[DesignVariable]) -> Vec<f64> {
    vars.iter().map(|v| v.nominal).collect()
}

/// Errors of the design-study kernels; `E` is the model closure's error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError<E> {
    /// No design variables were given.
    #[error("no design variables")]
    NoVariables,
    /// A design variable is unusable.
    #[error("design variable {name:?}: {reason}")]
    InvalidVariable {
        /// The variable.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// An option is out of range (levels, trials, weights, limits...).
    #[error("invalid option {option}: {reason}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A point has the wrong number of coordinates.
    #[error("point {index} has {got} coordinates, expected {expected}")]
    Dimension {
        /// Index of the point.
        index: usize,
        /// Number of design variables.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// The model failed at a point.
    #[error("model evaluation {index} at {point:?} failed: {source}")]
    Model {
        /// Index of the evaluation in its batch.
        index: usize,
        /// The design point (SI).
        point: Vec<f64>,
        /// The model's error.
        source: E,
    },
    /// The model returned a different number of objectives than the first evaluation.
    #[error("model evaluation {index} returned {got} objectives, expected {expected}")]
    ObjectiveCount {
        /// Index of the evaluation in its batch.
        index: usize,
        /// Count of the first evaluation (or the goal's).
        expected: usize,
        /// Its count.
        got: usize,
    },
    /// The model returned a NaN or infinite objective.
    #[error("model evaluation {index} at {point:?}: objective {objective} is not finite")]
    NonFinite {
        /// Index of the evaluation in its batch.
        index: usize,
        /// The design point (SI).
        point: Vec<f64>,
        /// Index of the objective.
        objective: usize,
    },
    /// A response surface could not be fitted.
    #[error(transparent)]
    Surface(#[from] SurfaceError),
}
