//! Supports: DOFs of the nodes of a group held at zero ("clamp a group", or chosen DOFs
//! `GROUP:ux,uy,uz,rx,ry,rz`). Fixed DOFs are eliminated from the system (not penalised).

use crate::error::FemError;
use crate::mesh::Mesh;

/// Names of the six nodal DOFs, in order.
pub const DOF_NAMES: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

/// Which of the six DOFs of a node a support holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofMask(pub [bool; 6]);

impl DofMask {
    /// All six DOFs (a clamp).
    pub const ALL: DofMask = DofMask([true; 6]);

    /// Parse `ux,uy,rz` (any subset, any order; `all` for the six).
    ///
    /// # Errors
    /// [`FemError::Input`] naming the unknown DOF.
    pub fn parse(s: &str) -> Result<Self, FemError> {
        let mut m = [false; 6];
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            if part == "all" {
                return Ok(DofMask::ALL);
            }
            let k = DOF_NAMES.iter().position(|&n| n == part).ok_or_else(|| {
                FemError::Input(format!(
                    "unknown DOF '{part}' in '{s}'; use any of ux, uy, uz, rx, ry, rz separated by commas, or all"
                ))
            })?;
            m[k] = true;
        }
        if !m.iter().any(|&b| b) {
            return Err(FemError::Input(format!("no DOF named in '{s}'")));
        }
        Ok(DofMask(m))
    }
}

/// A support on a group.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fix {
    /// Group name or number.
    pub group: String,
    /// DOFs held.
    pub dofs: DofMask,
}

impl Fix {
    /// Parse `GROUP` (clamp) or `GROUP:ux,uy,...`.
    ///
    /// # Errors
    /// [`FemError::Input`] for an unknown DOF name.
    pub fn parse(s: &str) -> Result<Self, FemError> {
        match s.split_once(':') {
            Some((g, d)) => Ok(Fix {
                group: g.to_string(),
                dofs: DofMask::parse(d)?,
            }),
            None => Ok(Fix {
                group: s.to_string(),
                dofs: DofMask::ALL,
            }),
        }
    }
}

/// Fixed flags for every node DOF (`6 · node + k`), from supports on groups.
///
/// # Errors
/// [`FemError::Group`] for a missing group, [`FemError::Input`] for a group without nodes.
pub fn fixed_dofs(mesh: &Mesh, fixes: &[Fix]) -> Result<Vec<bool>, FemError> {
    let mut fixed = vec![false; 6 * mesh.nodes.len()];
    for f in fixes {
        let g = mesh.group(&f.group)?;
        if g.nodes.is_empty() {
            return Err(FemError::Input(format!(
                "group '{}' has no nodes to fix",
                f.group
            )));
        }
        for &n in &g.nodes {
            for k in 0..6 {
                if f.dofs.0[k] {
                    fixed[6 * n as usize + k] = true;
                }
            }
        }
    }
    Ok(fixed)
}
