//! The error type of the model-level operations (building, constraining, assembling,
//! solving). Kernel errors are wrapped with what they apply to.

use crate::eigen::EigenError;
use crate::element::ElementError;
use crate::mesh::GroupError;

/// Errors of model building and analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FemError {
    /// A group named in the input is not in the mesh.
    #[error(transparent)]
    Group(#[from] GroupError),
    /// A section is invalid.
    #[error("section of group '{group}': {source}")]
    Section {
        /// The group (or `(default)`).
        group: String,
        /// What is wrong.
        source: ElementError,
    },
    /// An element cannot be built.
    #[error("element {tag}: {source}")]
    Element {
        /// The element tag in the mesh file.
        tag: u64,
        /// What is wrong.
        source: ElementError,
    },
    /// The mesh has no shell elements.
    #[error(
        "the mesh has no triangles or quadrilaterals, so there is no shell to analyse{skipped}"
    )]
    NoShellElements {
        /// What the mesh holds instead (the skipped element types), or empty.
        skipped: String,
    },
    /// The model is singular at a DOF: a mechanism, or a rigid-body motion of a model that
    /// was meant to be supported.
    #[error("the stiffness is singular at node {node} {dof}: {hint}")]
    Singular {
        /// Node tag.
        node: u64,
        /// DOF name (ux..rz).
        dof: &'static str,
        /// What to do.
        hint: String,
    },
    /// Invalid input that is not one of the above.
    #[error("{0}")]
    Input(String),
    /// The eigen-solver failed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
}
