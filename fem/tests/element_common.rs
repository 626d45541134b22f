//! Helpers shared by the element tests.

use fem::element::{Material, ShellSection};
use nalgebra::{DMatrix, Point3, Rotation3, Vector3};

/// Steel section of thickness `t`.
pub fn steel(t: f64) -> ShellSection {
    ShellSection::new(t, Material::steel_reference())
}

/// Rigid-body displacement vectors (6 per element) for the given nodes: three
/// translations and three rotations about the global axes through `c`.
pub fn rigid_modes(nodes: &[Point3<f64>], c: &Point3<f64>) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for k in 0..3 {
        let mut v = vec![0.0; 6 * nodes.len()];
        for i in 0..nodes.len() {
            v[6 * i + k] = 1.0;
        }
        out.push(v);
    }
    for k in 0..3 {
        let mut axis = Vector3::zeros();
        axis[k] = 1.0;
        let mut v = vec![0.0; 6 * nodes.len()];
        for (i, p) in nodes.iter().enumerate() {
            let u = axis.cross(&(p - c));
            for a in 0..3 {
                v[6 * i + a] = u[a];
                v[6 * i + 3 + a] = axis[a];
            }
        }
        out.push(v);
    }
    out
}

/// Eigenvalues (ascending) of the Jacobi-scaled matrix `S K S`, `S = diag(K)^-1/2`; the
/// scaling is a congruence, so the number of zero eigenvalues is that of `K`.
pub fn scaled_eigenvalues(k: &DMatrix<f64>) -> Vec<f64> {
    let n = k.nrows();
    let s: Vec<f64> = (0..n).map(|i| 1.0 / k[(i, i)].sqrt()).collect();
    let ks = DMatrix::from_fn(n, n, |i, j| k[(i, j)] * s[i] * s[j]);
    let mut ev: Vec<f64> = ks.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| a.partial_cmp(b).unwrap());
    ev
}

/// Number of eigenvalues below `rel_tol · λ_max` in magnitude, and the gap ratio
/// (first eigenvalue above the tolerance over λ_max).
pub fn zero_count(ev: &[f64], rel_tol: f64) -> (usize, f64) {
    let max = ev.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let n = ev.iter().filter(|v| v.abs() < rel_tol * max).count();
    let gap = ev
        .iter()
        .find(|v| v.abs() >= rel_tol * max)
        .copied()
        .unwrap_or(0.0)
        / max;
    (n, gap)
}

/// A fixed, arbitrary rotation used to tilt test geometry.
pub fn tilt() -> Rotation3<f64> {
    Rotation3::from_euler_angles(0.4, -0.7, 1.1)
}

/// Maps plane coordinates (x, y, h) to a tilted, shifted 3D frame.
pub fn place(r: &Rotation3<f64>, x: f64, y: f64, h: f64) -> Point3<f64> {
    Point3::new(0.3, -0.2, 0.5) + r * Vector3::new(x, y, h)
}
