//! Shell63-style flat shell elements and the Mass21-style point mass.
//!
//! Element kernels ("local" assembly in fenris' sense): each element is built from its
//! global node coordinates and a [`ShellSection`], validates its geometry once, and
//! returns small fixed-size matrices in the **global** frame; the global assembler
//! scatters them. Kernels are pure: no I/O, no printing.
//!
//! | piece | formulation | module |
//! | --- | --- | --- |
//! | local frame, warping | diagonals normal, rigid links to the mean plane | `frame` |
//! | membrane, quad | Allman-type drilling field + Hughes–Brezzi + QM6 incompatible modes (Ibrahimbegovic, Taylor & Wilson 1990), 2 × 2 Gauss with a Flanagan–Belytschko drilling-hourglass stabilisation | `membrane` |
//! | membrane, triangle | Allman (1984) + Hughes–Brezzi | `membrane` |
//! | bending | DKQ (Batoz & Ben Tahar 1982), DKT (Batoz, Bathe & Ho 1980), quad as the mean of its two DKT splits (default) | `plate` |
//! | mass | consistent (ACM / reduced cubic w, rotary ρt³/12) or lumped | `mass` |
//! | stresses | N, M, top/bottom σ, von Mises | `stress` |
//! | point mass | Mass21 | `point_mass` |
//!
//! Element DOF order: node by node, `ux, uy, uz, rx, ry, rz` (global). The local
//! frame (see [`LocalFrame`]) has its normal from the diagonals and its x-axis along
//! side 1→2, as ANSYS Shell63.
//!
//! ```
//! use fem::element::{Material, MassKind, ShellQuad, ShellSection};
//! use nalgebra::Point3;
//! let section = ShellSection::new(0.7e-3, Material::steel_reference());
//! let quad = ShellQuad::new(
//!     [
//!         Point3::new(0.0, 0.0, 0.0),
//!         Point3::new(0.1, 0.0, 0.0),
//!         Point3::new(0.1, 0.1, 0.0),
//!         Point3::new(0.0, 0.1, 0.0),
//!     ],
//!     section,
//! )?;
//! let k = quad.stiffness();
//! let m = quad.mass(MassKind::Consistent);
//! assert!((k - k.transpose()).norm() <= 1e-9 * k.norm());
//! assert!(m[(0, 0)] > 0.0);
//! # Ok::<(), fem::element::ElementError>(())
//! ```
#![deny(missing_docs)]
// Index loops mirror the nodal sums of the formulas (Σᵢ over nodes, edges k → k+1).
#![allow(clippy::needless_range_loop)]

mod frame;
mod mass;
mod material;
mod membrane;
mod plate;
mod point_mass;
mod quadrature;
mod stress;

use nalgebra::{Point3, SMatrix, SVector};

pub use frame::{LocalFrame, Warping};
pub use material::{Material, ShellSection};
pub use point_mass::PointMass;
pub use stress::{ShellStress, SurfaceStress};

use frame::{
    QuadGeometry, TriGeometry, quad_geometry, rotation_matrix, to_global, tri_geometry,
    warping_links,
};

/// 24 × 24 matrix of a quadrilateral (4 nodes × 6 DOFs).
pub type Matrix24 = SMatrix<f64, 24, 24>;
/// 18 × 18 matrix of a triangle (3 nodes × 6 DOFs).
pub type Matrix18 = SMatrix<f64, 18, 18>;
/// Element displacement vector of a quadrilateral (global frame).
pub type Vector24 = SVector<f64, 24>;
/// Element displacement vector of a triangle (global frame).
pub type Vector18 = SVector<f64, 18>;

/// Errors of element construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ElementError {
    /// The shell thickness is zero, negative or not finite.
    #[error("shell thickness must be finite and > 0 m, got {thickness}")]
    NonPositiveThickness {
        /// The rejected thickness (m).
        thickness: f64,
    },
    /// A material constant is out of range.
    #[error("invalid material: {what} (got {value})")]
    InvalidMaterial {
        /// What is wrong.
        what: String,
        /// The rejected value.
        value: f64,
    },
    /// Coincident or collinear nodes, non-finite coordinates.
    #[error("degenerate element geometry: {reason}")]
    DegenerateGeometry {
        /// What is degenerate.
        reason: String,
    },
    /// A quadrilateral that is not strictly convex in its mean plane (checked by the
    /// sign of the bilinear Jacobian at each corner).
    #[error("quadrilateral is not convex at corner {corner} (1-based): {detail}")]
    NonConvexQuad {
        /// Corner number, 1-based in the element's node order.
        corner: usize,
        /// What the corner looks like.
        detail: String,
    },
    /// A point mass with a negative mass or an invalid inertia tensor.
    #[error("invalid point mass: {reason}")]
    InvalidPointMass {
        /// What is wrong.
        reason: String,
    },
    /// An option is out of range.
    #[error("invalid element option: {reason}")]
    InvalidOption {
        /// What is wrong.
        reason: String,
    },
}

/// Which mass matrix to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MassKind {
    /// Consistent mass with rotary inertia ρt³/12 (the default).
    #[default]
    Consistent,
    /// Diagonal nodal-area lumping (see the `mass` module docs).
    Lumped,
}

/// Bending formulation of the quadrilateral.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QuadBending {
    /// DKQ, Batoz & Ben Tahar (1982).
    Dkq,
    /// Mean of the two diagonal splits into DKT triangles (Batoz, Bathe & Ho 1980):
    /// passes the same patch tests and is more accurate than DKQ on coarse meshes (the
    /// default; see `plate` module docs and the plate benchmarks).
    #[default]
    DktPairAverage,
}

/// Element formulation options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellOptions {
    /// Hughes–Brezzi drilling penalty γ as a multiple of the shear modulus G
    /// (dimensionless, > 0; default 1.0, i.e. γ = G as in Hughes & Brezzi 1989 and
    /// Ibrahimbegovic et al. 1990).
    pub drilling_penalty: f64,
    /// Apply the rigid-link warping correction to warped quadrilaterals (default
    /// `true`). Without it the flat element at the projected nodes is used directly.
    pub warping_correction: bool,
    /// Bending formulation of quadrilaterals (default [`QuadBending::DktPairAverage`]).
    pub quad_bending: QuadBending,
}

impl Default for ShellOptions {
    fn default() -> Self {
        Self {
            drilling_penalty: 1.0,
            warping_correction: true,
            quad_bending: QuadBending::default(),
        }
    }
}

impl ShellOptions {
    fn validate(&self) -> Result<(), ElementError> {
        if !(self.drilling_penalty.is_finite() && self.drilling_penalty > 0.0) {
            return Err(ElementError::InvalidOption {
                reason: format!(
                    "drilling_penalty must be finite and > 0, got {}",
                    self.drilling_penalty
                ),
            });
        }
        Ok(())
    }
}

const MEMBRANE: [usize; 3] = [0, 1, 5];
const BENDING: [usize; 3] = [2, 3, 4];

/// Places the membrane (u, v, θz) and bending (w, θx, θy) blocks into the 6-DOF layout.
fn combine<const N: usize, const D: usize, const H: usize>(
    km: &SMatrix<f64, H, H>,
    kb: &SMatrix<f64, H, H>,
) -> SMatrix<f64, D, D> {
    let mut k = SMatrix::<f64, D, D>::zeros();
    for a in 0..N {
        for b in 0..N {
            for c in 0..3 {
                for d in 0..3 {
                    k[(6 * a + MEMBRANE[c], 6 * b + MEMBRANE[d])] = km[(3 * a + c, 3 * b + d)];
                    k[(6 * a + BENDING[c], 6 * b + BENDING[d])] = kb[(3 * a + c, 3 * b + d)];
                }
            }
        }
    }
    k
}

fn split<const N: usize, const D: usize, const H: usize>(
    d: &SVector<f64, D>,
) -> (SVector<f64, H>, SVector<f64, H>) {
    let mut m = SVector::<f64, H>::zeros();
    let mut b = SVector::<f64, H>::zeros();
    for a in 0..N {
        for c in 0..3 {
            m[3 * a + c] = d[6 * a + MEMBRANE[c]];
            b[3 * a + c] = d[6 * a + BENDING[c]];
        }
    }
    (m, b)
}

/// The six centroid surface stresses (top σx, σy, τxy, then bottom) as a linear map of the
/// global element DOFs, from the local membrane-force operator `n_op` (`N = n_op · d_m`,
/// N/m) and moment operator `m_op` (`M = m_op · d_b`, N·m/m) over the split local DOFs:
/// `σ_top,bottom = N/t ± 6 M/t²` ([`ShellStress::from_resultants`]), placed into the 6-DOF
/// layout, then times `T = W R_blk` (links `W` from `heights`, if any, then the block
/// rotation), applied block-wise as in [`frame::to_global`].
fn surface_stress_operator<const N: usize, const D: usize, const H: usize>(
    n_op: &SMatrix<f64, 3, H>,
    m_op: &SMatrix<f64, 3, H>,
    t: f64,
    rot: &nalgebra::Matrix3<f64>,
    heights: Option<&[f64]>,
) -> SMatrix<f64, 6, D> {
    let mut s = SMatrix::<f64, 6, D>::zeros();
    for a in 0..N {
        for c in 0..3 {
            for r in 0..3 {
                let nm = n_op[(r, 3 * a + c)] / t;
                let mb = 6.0 * m_op[(r, 3 * a + c)] / (t * t);
                s[(r, 6 * a + MEMBRANE[c])] = nm;
                s[(3 + r, 6 * a + MEMBRANE[c])] = nm;
                s[(r, 6 * a + BENDING[c])] = mb;
                s[(3 + r, 6 * a + BENDING[c])] = -mb;
            }
        }
    }
    // S W: col(6i+4) −= hᵢ col(6i), col(6i+3) += hᵢ col(6i+1)
    if let Some(h) = heights {
        for (i, &hi) in h.iter().enumerate() {
            let o = 6 * i;
            for r in 0..6 {
                s[(r, o + 4)] -= hi * s[(r, o)];
                s[(r, o + 3)] += hi * s[(r, o + 1)];
            }
        }
    }
    // (S W) R_blk, one 3-column block at a time
    let mut out = SMatrix::<f64, 6, D>::zeros();
    for b in 0..D / 3 {
        let blk = s.fixed_view::<6, 3>(0, 3 * b) * rot;
        out.fixed_view_mut::<6, 3>(0, 3 * b).copy_from(&blk);
    }
    out
}

/// Four-node flat shell (Shell63-style): membrane with drilling and incompatible
/// modes, Kirchhoff bending (DKT pair average by default, or DKQ), warping correction.
#[derive(Debug, Clone)]
pub struct ShellQuad {
    nodes: [Point3<f64>; 4],
    section: ShellSection,
    options: ShellOptions,
    geom: QuadGeometry,
}

impl ShellQuad {
    /// Builds the element from its global node coordinates (m), in cyclic order.
    ///
    /// # Errors
    /// [`ElementError`] for an invalid section, degenerate or non-convex geometry.
    pub fn new(nodes: [Point3<f64>; 4], section: ShellSection) -> Result<Self, ElementError> {
        Self::with_options(nodes, section, ShellOptions::default())
    }

    /// As [`ShellQuad::new`] with explicit options.
    ///
    /// # Errors
    /// As [`ShellQuad::new`], and [`ElementError::InvalidOption`].
    pub fn with_options(
        nodes: [Point3<f64>; 4],
        section: ShellSection,
        options: ShellOptions,
    ) -> Result<Self, ElementError> {
        section.validate()?;
        options.validate()?;
        let geom = quad_geometry(&nodes)?;
        Ok(Self {
            nodes,
            section,
            options,
            geom,
        })
    }

    /// Node coordinates as given (m).
    pub fn nodes(&self) -> &[Point3<f64>; 4] {
        &self.nodes
    }

    /// The section.
    pub fn section(&self) -> &ShellSection {
        &self.section
    }

    /// The element local frame.
    pub fn frame(&self) -> &LocalFrame {
        &self.geom.frame
    }

    /// Area of the element projected onto its mean plane (m²).
    pub fn area(&self) -> f64 {
        self.geom.area
    }

    /// Warping of the quadrilateral (ANSYS warping factor and height).
    pub fn warping(&self) -> Warping {
        let h = self.geom.heights[0].abs();
        Warping {
            height: h,
            area_factor: 2.0 * h / self.geom.area.sqrt(),
            thickness_factor: 2.0 * h / self.section.thickness,
        }
    }

    /// Projected local (x, y) coordinates of the nodes (m).
    pub fn local_coordinates(&self) -> [[f64; 2]; 4] {
        self.geom.xy
    }

    /// `T` with `d_local = T d_global`: rotation to the local frame, then the
    /// rigid links to the projected nodes (if enabled).
    pub fn transformation(&self) -> Matrix24 {
        let r = rotation_matrix::<24>(&self.geom.frame.rotation);
        if self.options.warping_correction {
            warping_links(&self.geom.heights) * r
        } else {
            r
        }
    }

    fn membrane(&self) -> (SMatrix<f64, 12, 12>, SMatrix<f64, 4, 12>) {
        let mat = &self.section.material;
        let gamma_t = self.options.drilling_penalty * mat.shear_modulus() * self.section.thickness;
        membrane::quad_stiffness(&self.geom.xy, &self.section.membrane_rigidity(), gamma_t)
    }

    /// Stiffness of the flat element in the local frame at the projected nodes.
    pub fn local_stiffness(&self) -> Matrix24 {
        let (km, _) = self.membrane();
        let db = self.section.bending_rigidity();
        let kb = match self.options.quad_bending {
            QuadBending::Dkq => plate::dkq_stiffness(&self.geom.xy, &db),
            QuadBending::DktPairAverage => plate::dkt_pair_average_stiffness(&self.geom.xy, &db),
        };
        combine::<4, 24, 12>(&km, &kb)
    }

    /// Global stiffness matrix (N/m, N, N·m per DOF pair).
    pub fn stiffness(&self) -> Matrix24 {
        to_global(
            &self.local_stiffness(),
            &self.geom.frame.rotation,
            self.links(),
        )
    }

    fn links(&self) -> Option<&[f64]> {
        self.options
            .warping_correction
            .then_some(&self.geom.heights[..])
    }

    /// Global mass matrix (kg, kg·m, kg·m²).
    pub fn mass(&self, kind: MassKind) -> Matrix24 {
        let rho = self.section.material.density;
        let t = self.section.thickness;
        match kind {
            MassKind::Consistent => to_global(
                &mass::quad_consistent(&self.geom.xy, rho, t),
                &self.geom.frame.rotation,
                self.links(),
            ),
            MassKind::Lumped => {
                // isotropic per node, so invariant under the rotation; lumped at the
                // true nodes (no links).
                mass::lumped::<4, 24>(&mass::quad_nodal_areas(&self.geom.xy), rho, t)
            }
        }
    }

    /// Stress state at parametric point (ξ, η) ∈ [−1, 1]² for global element
    /// displacements `u` (m, rad).
    pub fn stress_at(&self, u: &Vector24, xi: f64, eta: f64) -> ShellStress {
        let d = self.transformation() * u;
        let (dm, db) = split::<4, 24, 12>(&d);
        let (_, recovery) = self.membrane();
        let eps = membrane::quad_strain(&self.geom.xy, &recovery, &dm, xi, eta);
        let n = self.section.membrane_rigidity() * eps;
        let kappa = match self.options.quad_bending {
            QuadBending::Dkq => {
                let edges = plate::kirchhoff_edges(&self.geom.xy);
                let (_, b, _) = plate::dkq_point(&self.geom.xy, &edges, xi, eta);
                b * db
            }
            QuadBending::DktPairAverage => {
                let (n, _, _) = quadrature::bilinear(xi, eta);
                let xy = &self.geom.xy;
                let p = [
                    (0..4).map(|i| n[i] * xy[i][0]).sum(),
                    (0..4).map(|i| n[i] * xy[i][1]).sum(),
                ];
                plate::dkt_pair_average_curvature(xy, &db, p)
            }
        };
        let m = self.section.bending_rigidity() * kappa;
        ShellStress::from_resultants(
            [n[0], n[1], n[2]],
            [m[0], m[1], m[2]],
            self.section.thickness,
        )
    }

    /// Stress state at the element centre (ξ = η = 0).
    pub fn stress_at_centroid(&self, u: &Vector24) -> ShellStress {
        self.stress_at(u, 0.0, 0.0)
    }

    /// The centroid surface stresses as a linear map of the global element displacements:
    /// `S` (6 × 24) with `S u` = (top σx, σy, τxy, bottom σx, σy, τxy) of
    /// [`ShellQuad::stress_at_centroid`]`(u)` (Pa), built once (one membrane condensation,
    /// one transformation) so that many displacement fields cost one small product each.
    pub fn centroid_stress_operator(&self) -> SMatrix<f64, 6, 24> {
        let xy = &self.geom.xy;
        let (_, recovery) = self.membrane();
        let p = membrane::quad_point(xy, &membrane::centre_jacobian(xy), 0.0, 0.0);
        let n_op = self.section.membrane_rigidity() * (p.b + p.g * recovery);
        let db = self.section.bending_rigidity();
        let kappa = match self.options.quad_bending {
            QuadBending::Dkq => {
                let edges = plate::kirchhoff_edges(xy);
                plate::dkq_point(xy, &edges, 0.0, 0.0).1
            }
            QuadBending::DktPairAverage => {
                let (n, _, _) = quadrature::bilinear(0.0, 0.0);
                let c = [
                    (0..4).map(|i| n[i] * xy[i][0]).sum(),
                    (0..4).map(|i| n[i] * xy[i][1]).sum(),
                ];
                plate::dkt_pair_average_curvature_operator(xy, c)
            }
        };
        surface_stress_operator::<4, 24, 12>(
            &n_op,
            &(db * kappa),
            self.section.thickness,
            &self.geom.frame.rotation,
            self.links(),
        )
    }

    /// Stress state evaluated at the four nodes (direct evaluation of the element
    /// fields at the corners, not averaged between elements).
    pub fn stress_at_nodes(&self, u: &Vector24) -> [ShellStress; 4] {
        let p = quadrature::QUAD_NODES;
        std::array::from_fn(|i| self.stress_at(u, p[i][0], p[i][1]))
    }
}

/// Three-node flat shell: Allman membrane with Hughes–Brezzi drilling, DKT bending.
#[derive(Debug, Clone)]
pub struct ShellTriangle {
    nodes: [Point3<f64>; 3],
    section: ShellSection,
    options: ShellOptions,
    geom: TriGeometry,
}

impl ShellTriangle {
    /// Builds the element from its global node coordinates (m).
    ///
    /// # Errors
    /// [`ElementError`] for an invalid section or collinear nodes.
    pub fn new(nodes: [Point3<f64>; 3], section: ShellSection) -> Result<Self, ElementError> {
        Self::with_options(nodes, section, ShellOptions::default())
    }

    /// As [`ShellTriangle::new`] with explicit options (`warping_correction` is
    /// irrelevant for a triangle).
    ///
    /// # Errors
    /// As [`ShellTriangle::new`], and [`ElementError::InvalidOption`].
    pub fn with_options(
        nodes: [Point3<f64>; 3],
        section: ShellSection,
        options: ShellOptions,
    ) -> Result<Self, ElementError> {
        section.validate()?;
        options.validate()?;
        let geom = tri_geometry(&nodes)?;
        Ok(Self {
            nodes,
            section,
            options,
            geom,
        })
    }

    /// Node coordinates as given (m).
    pub fn nodes(&self) -> &[Point3<f64>; 3] {
        &self.nodes
    }

    /// The section.
    pub fn section(&self) -> &ShellSection {
        &self.section
    }

    /// The element local frame.
    pub fn frame(&self) -> &LocalFrame {
        &self.geom.frame
    }

    /// Area (m²).
    pub fn area(&self) -> f64 {
        self.geom.area
    }

    /// Local (x, y) coordinates of the nodes (m).
    pub fn local_coordinates(&self) -> [[f64; 2]; 3] {
        self.geom.xy
    }

    /// `T` with `d_local = T d_global`.
    pub fn transformation(&self) -> Matrix18 {
        rotation_matrix::<18>(&self.geom.frame.rotation)
    }

    /// Stiffness in the local frame.
    pub fn local_stiffness(&self) -> Matrix18 {
        let mat = &self.section.material;
        let gamma_t = self.options.drilling_penalty * mat.shear_modulus() * self.section.thickness;
        let km = membrane::tri_stiffness(&self.geom.xy, &self.section.membrane_rigidity(), gamma_t);
        let kb = plate::dkt_stiffness(&self.geom.xy, &self.section.bending_rigidity());
        combine::<3, 18, 9>(&km, &kb)
    }

    /// Global stiffness matrix.
    pub fn stiffness(&self) -> Matrix18 {
        to_global(&self.local_stiffness(), &self.geom.frame.rotation, None)
    }

    /// Global mass matrix.
    pub fn mass(&self, kind: MassKind) -> Matrix18 {
        let rho = self.section.material.density;
        let t = self.section.thickness;
        match kind {
            MassKind::Consistent => to_global(
                &mass::tri_consistent(&self.geom.xy, rho, t),
                &self.geom.frame.rotation,
                None,
            ),
            MassKind::Lumped => {
                let a = self.geom.area / 3.0;
                mass::lumped::<3, 18>(&[a, a, a], rho, t)
            }
        }
    }

    /// Stress state at area coordinates `l` (summing to 1).
    pub fn stress_at(&self, u: &Vector18, l: [f64; 3]) -> ShellStress {
        let d = self.transformation() * u;
        let (dm, db) = split::<3, 18, 9>(&d);
        let (bm, _) = membrane::tri_point(&self.geom.xy, &l);
        let n = self.section.membrane_rigidity() * (bm * dm);
        let edges = plate::kirchhoff_edges(&self.geom.xy);
        let (_, b) = plate::dkt_point(&self.geom.xy, &edges, &l);
        let m = self.section.bending_rigidity() * (b * db);
        ShellStress::from_resultants(
            [n[0], n[1], n[2]],
            [m[0], m[1], m[2]],
            self.section.thickness,
        )
    }

    /// Stress state at the centroid.
    pub fn stress_at_centroid(&self, u: &Vector18) -> ShellStress {
        self.stress_at(u, [1.0 / 3.0; 3])
    }

    /// The centroid surface stresses as a linear map of the global element displacements:
    /// `S` (6 × 18) with `S u` = (top σx, σy, τxy, bottom σx, σy, τxy) of
    /// [`ShellTriangle::stress_at_centroid`]`(u)` (Pa).
    pub fn centroid_stress_operator(&self) -> SMatrix<f64, 6, 18> {
        let l = [1.0 / 3.0; 3];
        let (bm, _) = membrane::tri_point(&self.geom.xy, &l);
        let n_op = self.section.membrane_rigidity() * bm;
        let edges = plate::kirchhoff_edges(&self.geom.xy);
        let (_, b) = plate::dkt_point(&self.geom.xy, &edges, &l);
        surface_stress_operator::<3, 18, 9>(
            &n_op,
            &(self.section.bending_rigidity() * b),
            self.section.thickness,
            &self.geom.frame.rotation,
            None,
        )
    }

    /// Stress state evaluated at the three nodes.
    pub fn stress_at_nodes(&self, u: &Vector18) -> [ShellStress; 3] {
        std::array::from_fn(|i| {
            let mut l = [0.0; 3];
            l[i] = 1.0;
            self.stress_at(u, l)
        })
    }
}

#[cfg(test)]
mod tests;
