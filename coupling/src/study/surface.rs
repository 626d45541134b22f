//! Quadratic response surfaces by least squares in coded variables.
//!
//! Model (Box & Wilson 1951; Myers, Montgomery & Anderson-Cook, *Response Surface
//! Methodology*, ch. 2), in coded variables `x ∈ [−1, 1]^k` ([`super::coded`]):
//!
//! `ŷ(x) = b₀ + Σᵢ bᵢ xᵢ + Σᵢ bᵢᵢ xᵢ² + Σ_{i<j} bᵢⱼ xᵢ xⱼ`, `p = 1 + 2k + k(k−1)/2` terms.
//!
//! The coefficients minimise `‖X b − y‖₂` (SVD of the `n × p` design matrix `X`, so a
//! rank-deficient design is detected rather than silently fitted). Statistics:
//! `R² = 1 − SSE/SST`, `R²_adj = 1 − (1 − R²)(n − 1)/(n − p)` (for `n > p`),
//! `RMSE = √(SSE/n)` (the root mean square of the residuals at the trials) and the residual
//! standard error `√(SSE/(n − p))` (for `n > p`).

use nalgebra::{DMatrix, DVector};

use super::DesignVariable;

/// Errors of fitting a response surface.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SurfaceError {
    /// Fewer trials than coefficients.
    #[error("{trials} trials cannot fit a quadratic surface of {coefficients} coefficients")]
    TooFewTrials {
        /// Number of trials.
        trials: usize,
        /// Number of coefficients `p`.
        coefficients: usize,
    },
    /// The design cannot separate all the terms (e.g. 2 levels per variable cannot fit the
    /// squares).
    #[error(
        "the design is rank deficient for a quadratic surface: rank {rank} of {coefficients} \
         (condition {condition:e}); add levels or trials"
    )]
    RankDeficient {
        /// Numerical rank of the design matrix.
        rank: usize,
        /// Number of coefficients `p`.
        coefficients: usize,
        /// Ratio of the largest to the smallest singular value.
        condition: f64,
    },
    /// Inconsistent input (lengths, non-finite values, no variables).
    #[error("response surface input: {0}")]
    Input(String),
}

/// A term of the quadratic model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Term {
    /// `1`.
    Intercept,
    /// `xᵢ`.
    Linear(usize),
    /// `xᵢ²`.
    Square(usize),
    /// `xᵢ xⱼ`, `i < j`.
    Interaction(usize, usize),
}

impl Term {
    /// Value of the term at a point (any units).
    pub fn eval(self, x: &[f64]) -> f64 {
        match self {
            Term::Intercept => 1.0,
            Term::Linear(i) => x[i],
            Term::Square(i) => x[i] * x[i],
            Term::Interaction(i, j) => x[i] * x[j],
        }
    }
}

/// The terms of a full quadratic in `k` variables: intercept, linear, squares, interactions.
pub fn quadratic_terms(k: usize) -> Vec<Term> {
    let mut t = vec![Term::Intercept];
    t.extend((0..k).map(Term::Linear));
    t.extend((0..k).map(Term::Square));
    for i in 0..k {
        t.extend((i + 1..k).map(|j| Term::Interaction(i, j)));
    }
    t
}

/// A fitted quadratic response surface of one objective.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct QuadraticSurface {
    /// Centre `c` of each variable's range (coded 0), SI.
    pub centre: Vec<f64>,
    /// Half range `s` of each variable (one coded unit), SI.
    pub half_range: Vec<f64>,
    /// The model's terms, in coefficient order.
    pub terms: Vec<Term>,
    /// Coefficients in coded variables.
    pub coefficients: Vec<f64>,
    /// The same polynomial's coefficients in natural (SI) variables, same term order.
    pub natural_coefficients: Vec<f64>,
    /// Number of trials `n`.
    pub trials: usize,
    /// Coefficient of determination `R²` (1 for a constant response fitted exactly).
    pub r_squared: f64,
    /// Adjusted `R²` (`None` when `n = p`).
    pub adjusted_r_squared: Option<f64>,
    /// `√(SSE/n)`, in the objective's units.
    pub rmse: f64,
    /// `√(SSE/(n − p))` (`None` when `n = p`).
    pub residual_std_error: Option<f64>,
    /// Largest absolute residual at the trials.
    pub max_abs_residual: f64,
}

impl QuadraticSurface {
    /// Fit `values[t] ≈ ŷ(points[t])`; `points` in natural units, coded with `vars`' bounds.
    ///
    /// # Errors
    /// [`SurfaceError::TooFewTrials`] for `n < p`; [`SurfaceError::RankDeficient`] when the
    /// smallest singular value of the coded design matrix is below `1e-10` of the largest;
    /// [`SurfaceError::Input`] for mismatched lengths or non-finite data.
    pub fn fit(
        vars: &[DesignVariable],
        points: &[Vec<f64>],
        values: &[f64],
    ) -> Result<Self, SurfaceError> {
        let k = vars.len();
        if k == 0 {
            return Err(SurfaceError::Input("no variables".into()));
        }
        if points.len() != values.len() {
            return Err(SurfaceError::Input(format!(
                "{} points but {} values",
                points.len(),
                values.len()
            )));
        }
        if let Some(i) = points.iter().position(|p| p.len() != k) {
            return Err(SurfaceError::Input(format!(
                "point {i} has {} coordinates, expected {k}",
                points[i].len()
            )));
        }
        if points
            .iter()
            .flatten()
            .chain(values)
            .any(|v| !v.is_finite())
        {
            return Err(SurfaceError::Input("non-finite point or value".into()));
        }
        if vars
            .iter()
            .any(|v| v.upper.partial_cmp(&v.lower) != Some(std::cmp::Ordering::Greater))
        {
            return Err(SurfaceError::Input("a variable has upper <= lower".into()));
        }
        let terms = quadratic_terms(k);
        let (n, p) = (points.len(), terms.len());
        if n < p {
            return Err(SurfaceError::TooFewTrials {
                trials: n,
                coefficients: p,
            });
        }
        let centre: Vec<f64> = vars.iter().map(DesignVariable::centre).collect();
        let half_range: Vec<f64> = vars.iter().map(DesignVariable::half_range).collect();
        let code = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .zip(&centre)
                .zip(&half_range)
                .map(|((v, c), s)| (v - c) / s)
                .collect()
        };
        let coded_pts: Vec<Vec<f64>> = points.iter().map(|v| code(v)).collect();
        let x = DMatrix::from_fn(n, p, |r, c| terms[c].eval(&coded_pts[r]));
        let y = DVector::from_column_slice(values);
        let svd = x.clone().svd(true, true);
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        let rank = svd.rank(1e-10 * smax);
        if rank < p || smax == 0.0 {
            return Err(SurfaceError::RankDeficient {
                rank,
                coefficients: p,
                condition: smax / smin,
            });
        }
        let b = svd
            .solve(&y, 0.0)
            .map_err(|e| SurfaceError::Input(e.to_string()))?;
        let resid = &x * &b - &y;
        let sse = resid.norm_squared();
        let mean = y.mean();
        let sst: f64 = y.iter().map(|v| (v - mean) * (v - mean)).sum();
        let scale = y.amax();
        let r_squared = if sst <= (1e-14 * scale).powi(2) * n as f64 {
            1.0
        } else {
            1.0 - sse / sst
        };
        let dof = n - p;
        let coefficients: Vec<f64> = b.iter().copied().collect();
        let natural_coefficients = to_natural(&terms, &coefficients, &centre, &half_range);
        Ok(Self {
            centre,
            half_range,
            terms,
            coefficients,
            natural_coefficients,
            trials: n,
            r_squared,
            adjusted_r_squared: (dof > 0)
                .then(|| 1.0 - (1.0 - r_squared) * (n - 1) as f64 / dof as f64),
            rmse: (sse / n as f64).sqrt(),
            residual_std_error: (dof > 0).then(|| (sse / dof as f64).sqrt()),
            max_abs_residual: resid.amax(),
        })
    }

    /// Coded value of a natural point.
    pub fn code(&self, v: &[f64]) -> Vec<f64> {
        v.iter()
            .zip(&self.centre)
            .zip(&self.half_range)
            .map(|((v, c), s)| (v - c) / s)
            .collect()
    }

    /// Prediction at a coded point.
    pub fn predict_coded(&self, x: &[f64]) -> f64 {
        self.terms
            .iter()
            .zip(&self.coefficients)
            .map(|(t, b)| b * t.eval(x))
            .sum()
    }

    /// Prediction at a natural (SI) point.
    pub fn predict(&self, v: &[f64]) -> f64 {
        self.predict_coded(&self.code(v))
    }

    /// Gradient with respect to the natural variables at a natural point.
    pub fn gradient(&self, v: &[f64]) -> Vec<f64> {
        let x = self.code(v);
        let mut g = vec![0.0; x.len()];
        for (t, b) in self.terms.iter().zip(&self.coefficients) {
            match *t {
                Term::Intercept => {}
                Term::Linear(i) => g[i] += b,
                Term::Square(i) => g[i] += 2.0 * b * x[i],
                Term::Interaction(i, j) => {
                    g[i] += b * x[j];
                    g[j] += b * x[i];
                }
            }
        }
        g.iter().zip(&self.half_range).map(|(g, s)| g / s).collect()
    }
}

/// Expand the coded polynomial in natural variables, `xᵢ = (vᵢ − cᵢ)/sᵢ`:
/// `bᵢxᵢ = (bᵢ/sᵢ)vᵢ − bᵢcᵢ/sᵢ`, `bᵢᵢxᵢ² = (bᵢᵢ/sᵢ²)(vᵢ² − 2cᵢvᵢ + cᵢ²)`,
/// `bᵢⱼxᵢxⱼ = (bᵢⱼ/(sᵢsⱼ))(vᵢvⱼ − cⱼvᵢ − cᵢvⱼ + cᵢcⱼ)`.
fn to_natural(terms: &[Term], b: &[f64], c: &[f64], s: &[f64]) -> Vec<f64> {
    let k = c.len();
    let mut a0 = 0.0;
    let mut lin = vec![0.0; k];
    let mut out = vec![0.0; terms.len()];
    for (idx, (t, b)) in terms.iter().zip(b).enumerate() {
        match *t {
            Term::Intercept => a0 += b,
            Term::Linear(i) => {
                lin[i] += b / s[i];
                a0 -= b * c[i] / s[i];
            }
            Term::Square(i) => {
                let q = b / (s[i] * s[i]);
                out[idx] = q;
                lin[i] -= 2.0 * q * c[i];
                a0 += q * c[i] * c[i];
            }
            Term::Interaction(i, j) => {
                let q = b / (s[i] * s[j]);
                out[idx] = q;
                lin[i] -= q * c[j];
                lin[j] -= q * c[i];
                a0 += q * c[i] * c[j];
            }
        }
    }
    for (idx, t) in terms.iter().enumerate() {
        match *t {
            Term::Intercept => out[idx] = a0,
            Term::Linear(i) => out[idx] = lin[i],
            _ => {}
        }
    }
    out
}

/// Fit one surface per objective: `objectives[t][m]` is objective `m` at trial `t`.
///
/// # Errors
/// As [`QuadraticSurface::fit`]; [`SurfaceError::Input`] if the trials disagree on the
/// number of objectives or there are none.
pub fn fit_surfaces(
    vars: &[DesignVariable],
    points: &[Vec<f64>],
    objectives: &[Vec<f64>],
) -> Result<Vec<QuadraticSurface>, SurfaceError> {
    let m = objectives
        .first()
        .map(Vec::len)
        .ok_or_else(|| SurfaceError::Input("no trials".into()))?;
    if objectives.iter().any(|o| o.len() != m) {
        return Err(SurfaceError::Input(
            "trials have different numbers of objectives".into(),
        ));
    }
    (0..m)
        .map(|j| {
            let y: Vec<f64> = objectives.iter().map(|o| o[j]).collect();
            QuadraticSurface::fit(vars, points, &y)
        })
        .collect()
}
