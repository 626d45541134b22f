//! Errors of building and running a machine.

use std::path::PathBuf;

use crate::machine::MachineError;

/// Everything that can stop a `couple run`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The machine file is wrong (names file, line, field).
    #[error("{0}")]
    Machine(#[from] MachineError),
    /// The cabinet mesh cannot be read.
    #[error(transparent)]
    Mesh(#[from] fem::io::msh::MshError),
    /// The cabinet cannot be modelled (sections, groups, elements).
    #[error("cabinet model: {0}")]
    Fem(#[from] fem::error::FemError),
    /// The Craig–Bampton reduction failed.
    #[error("cabinet reduction: {0}")]
    Reduce(#[from] fem::reduce::ReduceError),
    /// A reduced body file is unusable.
    #[error("reduced body {path}: {source}")]
    Body {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: fem::reduce::BodyError,
    },
    /// The multibody model or one of its analyses failed.
    #[error("{context}: {source}")]
    Multibody {
        /// Which analysis.
        context: String,
        /// The cause.
        source: multibody::Error,
    },
    /// Reading or writing a file failed.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The cause.
        source: std::io::Error,
    },
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Attach an analysis name to a multibody error.
pub(crate) fn mb(context: impl Into<String>) -> impl FnOnce(multibody::Error) -> Error {
    let context = context.into();
    move |source| Error::Multibody { context, source }
}
