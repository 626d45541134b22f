//! Isotropic linear-elastic material and the shell section (thickness + material).
//!
//! Plane-stress constitutive matrix (Kirchhoff–Love shells, e.g. Zienkiewicz & Taylor,
//! *The Finite Element Method*, vol. 2, eq. 4.4):
//!
//! ```text
//!            E     | 1  ν    0     |
//! D_ps = ------- · | ν  1    0     |,   N = t·D_ps·ε_m,   M = (t³/12)·D_ps·κ
//!        1 − ν²    | 0  0  (1−ν)/2 |
//! ```

use nalgebra::Matrix3;

use super::ElementError;

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν (dimensionless), −1 < ν < 0.5.
    pub poisson_ratio: f64,
    /// Mass density ρ (kg/m³).
    pub density: f64,
}

impl Material {
    /// The reference study's cabinet steel: E = 2.06e11 Pa, ν = 0.3, ρ = 7800 kg/m³.
    pub fn steel_reference() -> Self {
        Self {
            youngs_modulus: 2.06e11,
            poisson_ratio: 0.3,
            density: 7800.0,
        }
    }

    /// Shear modulus G = E / (2 (1 + ν)) (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Plane-stress constitutive matrix D_ps (Pa), Voigt order (xx, yy, xy) with
    /// engineering shear strain γxy.
    pub fn plane_stress(&self) -> Matrix3<f64> {
        let e = self.youngs_modulus;
        let nu = self.poisson_ratio;
        let c = e / (1.0 - nu * nu);
        Matrix3::new(
            c,
            c * nu,
            0.0,
            c * nu,
            c,
            0.0,
            0.0,
            0.0,
            c * (1.0 - nu) / 2.0,
        )
    }

    /// Checks E > 0, −1 < ν < 0.5, ρ ≥ 0, all finite.
    ///
    /// # Errors
    /// [`ElementError::InvalidMaterial`] naming the offending value.
    pub fn validate(&self) -> Result<(), ElementError> {
        let bad = |what: &str, value: f64| {
            Err(ElementError::InvalidMaterial {
                what: what.to_string(),
                value,
            })
        };
        if !(self.youngs_modulus.is_finite() && self.youngs_modulus > 0.0) {
            return bad(
                "Young's modulus must be finite and > 0 Pa",
                self.youngs_modulus,
            );
        }
        if !(self.poisson_ratio.is_finite()
            && self.poisson_ratio > -1.0
            && self.poisson_ratio < 0.5)
        {
            return bad("Poisson's ratio must lie in (-1, 0.5)", self.poisson_ratio);
        }
        if !(self.density.is_finite() && self.density >= 0.0) {
            return bad("density must be finite and >= 0 kg/m^3", self.density);
        }
        Ok(())
    }
}

impl Default for Material {
    /// [`Material::steel_reference`].
    fn default() -> Self {
        Self::steel_reference()
    }
}

/// Shell section: uniform thickness and one material.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShellSection {
    /// Thickness t (m), > 0.
    pub thickness: f64,
    /// The material of the whole thickness.
    pub material: Material,
}

impl ShellSection {
    /// A section of thickness `thickness` (m) of `material`.
    pub fn new(thickness: f64, material: Material) -> Self {
        Self {
            thickness,
            material,
        }
    }

    /// Checks the thickness (finite, > 0) and the material.
    ///
    /// # Errors
    /// [`ElementError::NonPositiveThickness`] or [`ElementError::InvalidMaterial`].
    pub fn validate(&self) -> Result<(), ElementError> {
        if !(self.thickness.is_finite() && self.thickness > 0.0) {
            return Err(ElementError::NonPositiveThickness {
                thickness: self.thickness,
            });
        }
        self.material.validate()
    }

    /// Membrane rigidity t·D_ps (N/m).
    pub fn membrane_rigidity(&self) -> Matrix3<f64> {
        self.material.plane_stress() * self.thickness
    }

    /// Bending rigidity (t³/12)·D_ps (N·m); its (0,0) entry is D = E t³ / (12 (1 − ν²)).
    pub fn bending_rigidity(&self) -> Matrix3<f64> {
        self.material.plane_stress() * (self.thickness.powi(3) / 12.0)
    }
}
