//! Stress resultants and surface stresses of a shell section, in the element local
//! frame.
//!
//! With membrane strain ε_m and curvature κ (plate theory, Kirchhoff–Love):
//!
//! ```text
//! N = t D ε_m          (Nx, Ny, Nxy; N/m)
//! M = (t³/12) D κ      (Mx, My, Mxy; N·m/m)
//! σ(z) = N/t + 12 z M / t³   ⇒   σ_top = N/t + 6 M/t²  (z = +t/2, the +e3 side),
//!                                 σ_bottom = N/t − 6 M/t²
//! σ_vM = √(σx² − σx σy + σy² + 3 τxy²)   (plane stress)
//! ```

/// In-plane stresses at one surface (Pa), local frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceStress {
    /// σx (Pa).
    pub sx: f64,
    /// σy (Pa).
    pub sy: f64,
    /// τxy (Pa).
    pub txy: f64,
    /// Von Mises equivalent stress (Pa).
    pub von_mises: f64,
}

impl SurfaceStress {
    /// From the three components; computes von Mises.
    pub fn new(sx: f64, sy: f64, txy: f64) -> Self {
        let von_mises = (sx * sx - sx * sy + sy * sy + 3.0 * txy * txy)
            .max(0.0)
            .sqrt();
        Self {
            sx,
            sy,
            txy,
            von_mises,
        }
    }
}

/// Stress state of the shell at one point, in the element local frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShellStress {
    /// Membrane forces (Nx, Ny, Nxy) in N/m.
    pub membrane_forces: [f64; 3],
    /// Moments (Mx, My, Mxy) in N·m/m; `Mx = −D (w,xx + ν w,yy)`.
    pub moments: [f64; 3],
    /// Stresses at the top surface z = +t/2 (the +e3 side).
    pub top: SurfaceStress,
    /// Stresses at the bottom surface z = −t/2.
    pub bottom: SurfaceStress,
}

impl ShellStress {
    /// From the resultants and the thickness `t` (m).
    pub fn from_resultants(n: [f64; 3], m: [f64; 3], t: f64) -> Self {
        let s = |sign: f64, c: usize| n[c] / t + sign * 6.0 * m[c] / (t * t);
        Self {
            membrane_forces: n,
            moments: m,
            top: SurfaceStress::new(s(1.0, 0), s(1.0, 1), s(1.0, 2)),
            bottom: SurfaceStress::new(s(-1.0, 0), s(-1.0, 1), s(-1.0, 2)),
        }
    }
}
