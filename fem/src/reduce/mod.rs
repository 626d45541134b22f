//! Craig–Bampton reduction of a shell model to a flexible body, as ANSYS writes a modal
//! neutral file (MNF) for ADAMS.
//!
//! Pipeline ([`reduce`]):
//! 1. [`spider`]: interface points (a mesh node, or a point joined by a rigid spider to the
//!    shell nodes within a radius, eliminated exactly by transformation), each with an optional
//!    Mass21 point mass; ground supports (the cabinet's `feet`) removed.
//! 2. [`craig_bampton`]: constraint modes `Ψ = −K_ii⁻¹ K_ib` (one factorisation, many
//!    right-hand sides), fixed-interface modes `Φ` (Lanczos, count or cutoff), the reduced
//!    `K̂ = TᵀKT`, `M̂ = TᵀMT` with `T = [I 0; Ψ Φ]` (Craig & Bampton, *AIAA J.* 6 (1968)
//!    1313–1319), then orthonormalisation by the small eigenproblem `K̂ q = ω² M̂ q`.
//! 3. [`damping`]: a modal damping ratio per retained mode.
//! 4. [`stress_modes`]: element surface stresses of every retained shape.
//! 5. [`body`]: the serialisable [`ReducedBody`] and its versioned file format.

pub mod body;
pub mod craig_bampton;
pub mod damping;
pub mod spider;
pub mod statics;
pub mod stress_modes;

use serde::{Deserialize, Serialize};

pub use body::{BodyError, FORMAT_VERSION, MAGIC, MeshSource, ReducedBody, fnv1a64};
pub use craig_bampton::{CraigBampton, ReduceInfo, craig_bampton, reduce};
pub use damping::{Damping, adams_default_ratio, damping_ratios};
pub use spider::{InterfaceSystem, ResolvedPoint};
pub use statics::interface_static_response;
pub use stress_modes::{StressOperators, stress_modes};

use crate::constraint::Fix;
use crate::eigen::{EigenError, EigenParams};
use crate::element::{MassKind, PointMass};
use crate::error::FemError;

/// Where an interface point is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum InterfaceLocation {
    /// At the single node of a point group (name or number).
    Node {
        /// The point group.
        group: String,
    },
    /// At a point joined by a rigid spider to every shell node within `radius`.
    Spider {
        /// Position of the point (m).
        position: [f64; 3],
        /// Radius (m) within which shell nodes are joined.
        radius: f64,
    },
}

/// A named interface point, where springs and dampers attach.
#[derive(Debug, Clone, PartialEq)]
pub struct InterfacePoint {
    /// Name (unique).
    pub name: String,
    /// Where it is.
    pub location: InterfaceLocation,
    /// An optional Mass21 point mass at the point (the reference study uses 1e-6 kg and
    /// 1e-6 kg·m²).
    pub mass: Option<PointMass>,
}

impl InterfacePoint {
    /// A point at the single node of point group `group`, named after it.
    pub fn node(group: &str) -> Self {
        InterfacePoint {
            name: group.to_string(),
            location: InterfaceLocation::Node {
                group: group.to_string(),
            },
            mass: None,
        }
    }

    /// A spider point at `position` (m) joining the shell nodes within `radius` (m).
    pub fn spider(name: &str, position: [f64; 3], radius: f64) -> Self {
        InterfacePoint {
            name: name.to_string(),
            location: InterfaceLocation::Spider { position, radius },
            mass: None,
        }
    }

    /// With a point mass.
    pub fn with_mass(mut self, mass: PointMass) -> Self {
        self.mass = Some(mass);
        self
    }
}

/// Which fixed-interface normal modes to keep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ModeSelection {
    /// The lowest `n`.
    Count(usize),
    /// All below a cutoff frequency (Hz), counted by a Sturm sequence check.
    Cutoff(f64),
}

/// Options of the reduction.
#[derive(Debug, Clone)]
pub struct ReduceOptions {
    /// Interface points.
    pub interface: Vec<InterfacePoint>,
    /// Ground supports held during the reduction (e.g. the cabinet's `feet`).
    pub ground: Vec<Fix>,
    /// Fixed-interface modes (default 20).
    pub modes: ModeSelection,
    /// Modal damping (default [`Damping::Adams`]).
    pub damping: Damping,
    /// Mass matrix kind (default consistent).
    pub mass: MassKind,
    /// Compute stress modes (default true).
    pub stress_modes: bool,
    /// Eigen-solver parameters (its `n_modes` is overwritten).
    pub eigen: EigenParams,
}

impl Default for ReduceOptions {
    fn default() -> Self {
        ReduceOptions {
            interface: Vec::new(),
            ground: Vec::new(),
            modes: ModeSelection::Count(20),
            damping: Damping::Adams,
            mass: MassKind::Consistent,
            stress_modes: true,
            eigen: EigenParams::default(),
        }
    }
}

/// Errors of the reduction.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReduceError {
    /// A spider found no shell node within its radius.
    #[error(
        "interface point '{name}' at ({:.6}, {:.6}, {:.6}) m has no shell node within {radius} m; \
         make the radius larger or move the point onto the shell",
        position[0], position[1], position[2]
    )]
    NoNodeInRadius {
        /// Point name.
        name: String,
        /// Point position (m).
        position: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// An interface point is not usable.
    #[error("{0}")]
    Interface(String),
    /// The interior stiffness (interface held) is singular.
    #[error(
        "the stiffness with the interface points held is singular at node {node} {dof}: part of \
         the structure is not connected to an interface point or to the ground"
    )]
    SingularInterior {
        /// Node tag.
        node: u64,
        /// DOF name.
        dof: &'static str,
    },
    /// A damping specification does not fit the modes.
    #[error("{0}")]
    Damping(String),
    /// Invalid options.
    #[error("{0}")]
    Options(String),
    /// Model building or assembly failed.
    #[error(transparent)]
    Fem(#[from] FemError),
    /// The eigen-solver failed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
}
