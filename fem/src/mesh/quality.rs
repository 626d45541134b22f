//! Element quality measures for shell meshes.
//!
//! - *Aspect ratio*: longest edge over shortest edge (1 for a square or an equilateral
//!   triangle).
//! - *Warping* (quads only): the warp angle in degrees, the largest angle between the
//!   normals of the two triangles a diagonal splits the quad into, over both diagonals
//!   (the definition used by Nastran/HyperMesh "warpage"; 0 for a flat quad).
//! - *Corner angles* in degrees, between the two edges meeting at each corner.

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use super::Mesh;

/// Quality of one shell element.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ElementQuality {
    /// Longest over shortest edge.
    pub aspect_ratio: f64,
    /// Warp angle in degrees (0 for triangles).
    pub warping_deg: f64,
    /// Smallest corner angle in degrees.
    pub min_angle_deg: f64,
    /// Largest corner angle in degrees.
    pub max_angle_deg: f64,
}

/// The element that sets an extreme of a measure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstElement {
    /// The element's tag in the file.
    pub element_tag: u64,
    /// The value of the measure there.
    pub value: f64,
}

/// Summary of the quality of all shell elements, with the worst element of each measure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QualitySummary {
    /// Number of shell elements measured.
    pub elements: usize,
    /// Mean aspect ratio.
    pub mean_aspect_ratio: f64,
    /// Largest aspect ratio.
    pub max_aspect_ratio: WorstElement,
    /// Largest warp angle (degrees).
    pub max_warping_deg: WorstElement,
    /// Smallest corner angle anywhere (degrees).
    pub min_angle_deg: WorstElement,
    /// Largest corner angle anywhere (degrees).
    pub max_angle_deg: WorstElement,
}

fn angle_deg(a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let c = a.dot(&b) / (a.norm() * b.norm());
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Quality of a polygon given by its corner points (3 or 4).
pub fn polygon_quality(p: &[Point3<f64>]) -> ElementQuality {
    let n = p.len();
    let mut lmin = f64::INFINITY;
    let mut lmax = 0.0_f64;
    let mut amin = 180.0_f64;
    let mut amax = 0.0_f64;
    for i in 0..n {
        let prev = p[(i + n - 1) % n];
        let next = p[(i + 1) % n];
        let l = (next - p[i]).norm();
        lmin = lmin.min(l);
        lmax = lmax.max(l);
        let a = angle_deg(prev - p[i], next - p[i]);
        amin = amin.min(a);
        amax = amax.max(a);
    }
    let warping_deg = if n == 4 {
        let w = |a: usize, b: usize, c: usize, d: usize| {
            // diagonal a-c splits into (a,b,c) and (a,c,d)
            let n1 = (p[b] - p[a]).cross(&(p[c] - p[a]));
            let n2 = (p[c] - p[a]).cross(&(p[d] - p[a]));
            if n1.norm() == 0.0 || n2.norm() == 0.0 {
                90.0
            } else {
                angle_deg(n1, n2)
            }
        };
        w(0, 1, 2, 3).max(w(1, 2, 3, 0))
    } else {
        0.0
    };
    ElementQuality {
        aspect_ratio: if lmin > 0.0 {
            lmax / lmin
        } else {
            f64::INFINITY
        },
        warping_deg,
        min_angle_deg: amin,
        max_angle_deg: amax,
    }
}

impl Mesh {
    /// Quality of every shell element, in the order of [`Mesh::shell_elements`].
    pub fn shell_quality(&self) -> Vec<(u64, ElementQuality)> {
        self.shell_elements()
            .map(|(_, e)| {
                let pts: Vec<Point3<f64>> = e
                    .node_indices()
                    .iter()
                    .map(|&i| self.nodes[i as usize])
                    .collect();
                (e.tag, polygon_quality(&pts))
            })
            .collect()
    }

    /// Summary of shell quality, or `None` if the mesh has no triangles or quads.
    pub fn quality_summary(&self) -> Option<QualitySummary> {
        let q = self.shell_quality();
        if q.is_empty() {
            return None;
        }
        let pick = |f: &dyn Fn(&ElementQuality) -> f64, max: bool| {
            let (tag, v) = q
                .iter()
                .map(|(t, e)| (*t, f(e)))
                .reduce(|a, b| {
                    if (max && b.1 > a.1) || (!max && b.1 < a.1) {
                        b
                    } else {
                        a
                    }
                })
                .expect("non-empty");
            WorstElement {
                element_tag: tag,
                value: v,
            }
        };
        Some(QualitySummary {
            elements: q.len(),
            mean_aspect_ratio: q.iter().map(|(_, e)| e.aspect_ratio).sum::<f64>() / q.len() as f64,
            max_aspect_ratio: pick(&|e| e.aspect_ratio, true),
            max_warping_deg: pick(&|e| e.warping_deg, true),
            min_angle_deg: pick(&|e| e.min_angle_deg, false),
            max_angle_deg: pick(&|e| e.max_angle_deg, true),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_is_perfect() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let q = polygon_quality(&p);
        assert!((q.aspect_ratio - 1.0).abs() < 1e-14);
        assert!(q.warping_deg.abs() < 1e-12);
        assert!((q.min_angle_deg - 90.0).abs() < 1e-12);
        assert!((q.max_angle_deg - 90.0).abs() < 1e-12);
    }

    #[test]
    fn lifted_corner_warps() {
        // Lift one corner of the unit square by h. Diagonal 0-2 gives normals (0,0,1) and
        // (h,-h,1): angle atan(h*sqrt 2). Diagonal 1-3 gives (h,0,1) and (0,-h,1): angle
        // acos(1/(1+h^2)). The warp angle is the larger.
        let h = 0.1_f64;
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, h),
        ];
        let q = polygon_quality(&p);
        let expected = (h * 2f64.sqrt())
            .atan()
            .to_degrees()
            .max((1.0 / (1.0 + h * h)).acos().to_degrees());
        assert!(
            (q.warping_deg - expected).abs() < 1e-9,
            "{} vs {expected}",
            q.warping_deg
        );
    }
}
