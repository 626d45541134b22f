//! Mass21-style point mass: a translational mass and a rotary inertia tensor at one
//! node (ANSYS MASS21 with KEYOPT(3) = 0: `M = diag(m, m, m) ⊕ I`).
//!
//! The nodal mass matrix in the global frame, DOF order `ux, uy, uz, rx, ry, rz`:
//!
//! ```text
//! M = | m·I₃   0  |        I_global = R I_local Rᵀ  for inertia given in a frame
//!     |  0     I  |        whose axes are the columns of R (local → global).
//! ```

use nalgebra::{Matrix3, Rotation3, SMatrix};

use super::ElementError;

/// A concentrated mass with rotary inertia, in the global frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass {
    /// Translational mass m (kg), ≥ 0.
    pub mass: f64,
    /// Rotary inertia tensor about the node, global frame (kg·m²), symmetric PSD.
    pub inertia: Matrix3<f64>,
}

impl PointMass {
    /// Mass `mass` (kg) and full inertia tensor `inertia` (kg·m², global frame).
    ///
    /// # Errors
    /// [`ElementError::InvalidPointMass`] if the mass is negative or not finite, or the
    /// tensor is not symmetric (relative 1e-12) or not positive semi-definite.
    pub fn new(mass: f64, inertia: Matrix3<f64>) -> Result<Self, ElementError> {
        let bad = |reason: String| Err(ElementError::InvalidPointMass { reason });
        if !(mass.is_finite() && mass >= 0.0) {
            return bad(format!("mass must be finite and >= 0 kg, got {mass}"));
        }
        if !inertia.iter().all(|v| v.is_finite()) {
            return bad("the inertia tensor has a non-finite entry".into());
        }
        let scale = inertia.abs().max();
        let asym = (inertia - inertia.transpose()).abs().max();
        if asym > 1e-12 * scale {
            return bad(format!(
                "the inertia tensor must be symmetric (max |I - I^T| = {asym:e} kg m^2)"
            ));
        }
        let sym = (inertia + inertia.transpose()) * 0.5;
        let min_eig = sym.symmetric_eigenvalues().min();
        if min_eig < -1e-12 * scale {
            return bad(format!(
                "the inertia tensor must be positive semi-definite (smallest principal moment {min_eig:e} kg m^2)"
            ));
        }
        Ok(Self { mass, inertia: sym })
    }

    /// Mass and principal moments `(Ixx, Iyy, Izz)` about the global axes.
    ///
    /// # Errors
    /// As [`PointMass::new`] (negative moments are rejected).
    pub fn diagonal(mass: f64, moments: [f64; 3]) -> Result<Self, ElementError> {
        Self::new(mass, Matrix3::from_diagonal(&moments.into()))
    }

    /// Mass and an inertia tensor given in a rotated frame: `rotation` maps that frame's
    /// components to global ones (its columns are the frame's axes in global
    /// components); `I_global = R I_local Rᵀ`.
    ///
    /// # Errors
    /// As [`PointMass::new`].
    pub fn in_frame(
        mass: f64,
        inertia_local: Matrix3<f64>,
        rotation: &Rotation3<f64>,
    ) -> Result<Self, ElementError> {
        // validate the local tensor first so that the message refers to the input
        Self::new(mass, inertia_local)?;
        let r = rotation.matrix();
        let ig = r * inertia_local * r.transpose();
        Self::new(mass, (ig + ig.transpose()) * 0.5)
    }

    /// The 6 × 6 nodal mass matrix (global frame, `ux, uy, uz, rx, ry, rz`).
    pub fn mass_matrix(&self) -> SMatrix<f64, 6, 6> {
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..3 {
            m[(i, i)] = self.mass;
        }
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia);
        m
    }
}
