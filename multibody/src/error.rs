//! Typed errors of the multibody crate.

/// Errors returned by model building, equilibrium, integration and linearisation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is out of its admissible range (e.g. a negative mass).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A handle does not refer to an object of this model.
    #[error("unknown {kind} handle {index}")]
    UnknownHandle {
        /// Kind of object (body, marker, element, flexible body, interface).
        kind: &'static str,
        /// Index carried by the handle.
        index: usize,
    },
    /// The static equilibrium iteration did not converge.
    #[error(
        "static equilibrium did not converge in {iterations} iterations (residual {residual:e})"
    )]
    EquilibriumNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Final residual norm (N, N·m).
        residual: f64,
    },
    /// A matrix that must be invertible is singular.
    #[error("singular matrix: {context}")]
    Singular {
        /// Which matrix.
        context: &'static str,
    },
    /// Newton iterations of an implicit step failed to converge.
    #[error("Newton iterations did not converge at t = {time} s with step {step} s")]
    NewtonFailed {
        /// Time at the start of the failed step (s).
        time: f64,
        /// Step size (s).
        step: f64,
    },
    /// The error-controlled step size fell below its minimum.
    #[error("step size fell below the minimum {min} s at t = {time} s")]
    StepTooSmall {
        /// Time reached (s).
        time: f64,
        /// Minimum step (s).
        min: f64,
    },
    /// The dense eigen-decomposition failed.
    #[error("eigen decomposition failed")]
    Eigen,
    /// A flexible body's data are inconsistent.
    #[error("flexible body: {reason}")]
    FlexibleBody {
        /// What is inconsistent.
        reason: String,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidParameter {
        name,
        reason: reason.into(),
    }
}

/// `x ≥ 0` (false for NaN).
pub(crate) fn nonneg(x: f64) -> bool {
    x >= 0.0
}

/// `x > 0` (false for NaN).
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0
}
