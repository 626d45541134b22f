//! Element local frame, projection of warped quadrilaterals onto their mean plane and
//! the rigid-link warping correction.
//!
//! **Frame.** For a quadrilateral I-J-K-L the normal is the cross product of the
//! diagonals, `e3 = (x_K − x_I) × (x_L − x_J) / |…|` (the "average normal" of the
//! ANSYS shape checks, ANSYS Meshing User's Guide, *Warping Factor*); `e1` is the side
//! I→J projected onto the plane normal to `e3` (the ANSYS Shell63 element x-axis),
//! `e2 = e3 × e1`. The origin is the node centroid `x0`. For a triangle, `e3` is the
//! normal of its plane and `e1` the side I→J.
//!
//! **Mean plane.** The plane through `x0` normal to `e3` contains directions parallel
//! to both diagonals, so the four node heights `h_i = (x_i − x0)·e3` are
//! `(h, −h, h, −h)`; `2h` is the height difference between the ends of an edge.
//!
//! **Warping correction.** The flat element is formulated at the projected nodes
//! `x_i' = x_i − h_i e3`, joined to the true nodes by rigid links (the rigid-offset
//! treatment of warped flat quadrilaterals discussed by MacNeal, *Finite Elements:
//! Their Design and Performance*, 1994, chapter on warped elements). With a
//! link `x_i' − x_i = −h_i e3` the small-rotation rigid-link kinematics give, in the
//! local frame,
//!
//! ```text
//! u_i' = u_i + θ_i × (−h_i e3):   u'_x = u_x − h_i θ_y,   u'_y = u_y + h_i θ_x,
//!                                  u'_z = u_z,             θ' = θ
//! ```
//!
//! so `K = Wᵀ K_flat W` with the 24×24 link matrix `W`. Rigid-body motions of the true
//! nodes map to rigid-body motions of the projected ones, so no strain is created.
//!
//! **Warping factor** (ANSYS definition): the larger of the area factor `2h / √A_proj`
//! and the thickness factor `2h / t`.

use nalgebra::{Matrix3, Point3, SMatrix, Vector3};

use super::ElementError;

/// Orthonormal element frame: `rotation` has the rows `e1, e2, e3` (global components),
/// so `v_local = rotation · v_global`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Origin (global coordinates, m): centroid of the nodes.
    pub origin: Point3<f64>,
    /// Rows e1, e2, e3: global → local rotation.
    pub rotation: Matrix3<f64>,
}

impl LocalFrame {
    /// Local axis `i` (0 = x, 1 = y, 2 = normal) in global components.
    pub fn axis(&self, i: usize) -> Vector3<f64> {
        self.rotation.row(i).transpose()
    }

    /// Global coordinates → local coordinates (m).
    pub fn to_local(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.rotation * (p - self.origin)
    }
}

/// How far a quadrilateral is from flat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warping {
    /// `h`: distance of every node from the mean plane (m).
    pub height: f64,
    /// Area warping factor `2h / √A_proj` (dimensionless).
    pub area_factor: f64,
    /// Thickness warping factor `2h / t` (dimensionless).
    pub thickness_factor: f64,
}

impl Warping {
    /// The ANSYS warping factor: `max(area_factor, thickness_factor)`.
    pub fn factor(&self) -> f64 {
        self.area_factor.max(self.thickness_factor)
    }
}

/// Projected quadrilateral geometry.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QuadGeometry {
    pub frame: LocalFrame,
    /// Projected local (x, y) of the nodes (m).
    pub xy: [[f64; 2]; 4],
    /// Signed heights above the mean plane (m).
    pub heights: [f64; 4],
    /// Projected area (m²).
    pub area: f64,
}

/// Flat triangle geometry.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TriGeometry {
    pub frame: LocalFrame,
    pub xy: [[f64; 2]; 3],
    pub area: f64,
}

fn check_finite(nodes: &[Point3<f64>]) -> Result<(), ElementError> {
    for (i, p) in nodes.iter().enumerate() {
        if !p.coords.iter().all(|c| c.is_finite()) {
            return Err(ElementError::DegenerateGeometry {
                reason: format!("node {} has a non-finite coordinate", i + 1),
            });
        }
    }
    Ok(())
}

/// Relative tolerance for degenerate geometry (areas and Jacobians against the square
/// of the longest edge or diagonal).
const DEGENERACY_TOL: f64 = 1e-10;

fn frame_from(e3: Vector3<f64>, side: Vector3<f64>, origin: Point3<f64>) -> Option<LocalFrame> {
    let e1 = side - e3 * side.dot(&e3);
    let n1 = e1.norm();
    if n1 == 0.0 || !n1.is_finite() {
        return None;
    }
    let e1 = e1 / n1;
    let e2 = e3.cross(&e1);
    let rotation = Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]);
    Some(LocalFrame { origin, rotation })
}

pub(crate) fn quad_geometry(nodes: &[Point3<f64>; 4]) -> Result<QuadGeometry, ElementError> {
    check_finite(nodes)?;
    let d1 = nodes[2] - nodes[0];
    let d2 = nodes[3] - nodes[1];
    let n = d1.cross(&d2);
    let scale = d1.norm_squared().max(d2.norm_squared());
    if scale == 0.0 || n.norm() <= DEGENERACY_TOL * scale {
        return Err(ElementError::DegenerateGeometry {
            reason: "the diagonals of the quadrilateral are parallel or of zero length".into(),
        });
    }
    let e3 = n.normalize();
    let origin =
        Point3::from((nodes[0].coords + nodes[1].coords + nodes[2].coords + nodes[3].coords) / 4.0);
    let frame = frame_from(e3, nodes[1] - nodes[0], origin).ok_or_else(|| {
        ElementError::DegenerateGeometry {
            reason: "side 1-2 has zero length or is parallel to the element normal".into(),
        }
    })?;
    let mut xy = [[0.0; 2]; 4];
    let mut heights = [0.0; 4];
    for i in 0..4 {
        let l = frame.to_local(&nodes[i]);
        xy[i] = [l.x, l.y];
        heights[i] = l.z;
    }
    // Corner Jacobians of the bilinear map: J_i = ((x_{i+1}−x_i) × (x_{i−1}−x_i))/4 > 0.
    for i in 0..4 {
        let a = xy[(i + 1) % 4];
        let b = xy[(i + 3) % 4];
        let c = xy[i];
        let cross = (a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0]);
        if cross <= DEGENERACY_TOL * scale {
            return Err(ElementError::NonConvexQuad {
                corner: i + 1,
                detail: if cross.abs() <= DEGENERACY_TOL * scale {
                    "the corner angle is 0 or 180 degrees (collapsed side or collinear nodes)"
                        .into()
                } else {
                    "the corner angle exceeds 180 degrees (re-entrant or twisted quadrilateral)"
                        .into()
                },
            });
        }
    }
    let area = 0.5
        * ((xy[2][0] - xy[0][0]) * (xy[3][1] - xy[1][1])
            - (xy[2][1] - xy[0][1]) * (xy[3][0] - xy[1][0]));
    Ok(QuadGeometry {
        frame,
        xy,
        heights,
        area,
    })
}

pub(crate) fn tri_geometry(nodes: &[Point3<f64>; 3]) -> Result<TriGeometry, ElementError> {
    check_finite(nodes)?;
    let a = nodes[1] - nodes[0];
    let b = nodes[2] - nodes[0];
    let n = a.cross(&b);
    let scale = a
        .norm_squared()
        .max(b.norm_squared())
        .max((nodes[2] - nodes[1]).norm_squared());
    if scale == 0.0 || n.norm() <= DEGENERACY_TOL * scale {
        return Err(ElementError::DegenerateGeometry {
            reason: "the triangle's nodes are collinear or coincident".into(),
        });
    }
    let e3 = n.normalize();
    let origin = Point3::from((nodes[0].coords + nodes[1].coords + nodes[2].coords) / 3.0);
    let frame = frame_from(e3, a, origin).ok_or_else(|| ElementError::DegenerateGeometry {
        reason: "side 1-2 has zero length".into(),
    })?;
    let mut xy = [[0.0; 2]; 3];
    for i in 0..3 {
        let l = frame.to_local(&nodes[i]);
        xy[i] = [l.x, l.y];
    }
    Ok(TriGeometry {
        frame,
        xy,
        area: 0.5 * n.norm(),
    })
}

/// Block-diagonal global → local rotation of an element with `N` nodes (`D = 6N`).
pub(crate) fn rotation_matrix<const D: usize>(rot: &Matrix3<f64>) -> SMatrix<f64, D, D> {
    let mut t = SMatrix::<f64, D, D>::zeros();
    for b in 0..D / 3 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(rot);
    }
    t
}

/// Rigid-link matrix `W` (local frame) from true nodes to projected nodes.
pub(crate) fn warping_links(heights: &[f64; 4]) -> SMatrix<f64, 24, 24> {
    let mut w = SMatrix::<f64, 24, 24>::identity();
    for (i, &h) in heights.iter().enumerate() {
        let o = 6 * i;
        w[(o, o + 4)] = -h; // u'_x = u_x − h θ_y
        w[(o + 1, o + 3)] = h; // u'_y = u_y + h θ_x
    }
    w
}

/// `Tᵀ A T` for `T = W R_blk` (links `W` from `heights`, if any, then the block
/// rotation), computed block-wise instead of with dense D × D products:
/// `A' = Wᵀ A W` by column and row operations, then `R_blkᵀ A' R_blk` per 3 × 3 block.
pub(crate) fn to_global<const D: usize>(
    a: &SMatrix<f64, D, D>,
    rot: &Matrix3<f64>,
    heights: Option<&[f64]>,
) -> SMatrix<f64, D, D> {
    let mut a = *a;
    if let Some(h) = heights {
        // A W: col(6i+4) −= hᵢ col(6i), col(6i+3) += hᵢ col(6i+1)
        for (i, &hi) in h.iter().enumerate() {
            if hi == 0.0 {
                continue;
            }
            let o = 6 * i;
            for r in 0..D {
                a[(r, o + 4)] -= hi * a[(r, o)];
                a[(r, o + 3)] += hi * a[(r, o + 1)];
            }
        }
        // Wᵀ (A W): row(6i+4) −= hᵢ row(6i), row(6i+3) += hᵢ row(6i+1)
        for (i, &hi) in h.iter().enumerate() {
            if hi == 0.0 {
                continue;
            }
            let o = 6 * i;
            for c in 0..D {
                a[(o + 4, c)] -= hi * a[(o, c)];
                a[(o + 3, c)] += hi * a[(o + 1, c)];
            }
        }
    }
    let rt = rot.transpose();
    let mut out = SMatrix::<f64, D, D>::zeros();
    for bi in 0..D / 3 {
        for bj in 0..D / 3 {
            let blk = a.fixed_view::<3, 3>(3 * bi, 3 * bj);
            let g = rt * blk * rot;
            out.fixed_view_mut::<3, 3>(3 * bi, 3 * bj).copy_from(&g);
        }
    }
    // exact symmetry
    for i in 0..D {
        for j in 0..i {
            let m = 0.5 * (out[(i, j)] + out[(j, i)]);
            out[(i, j)] = m;
            out[(j, i)] = m;
        }
    }
    out
}
