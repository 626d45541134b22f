//! Analytic cross-checks from the reference study (`shared/reference/000_53d36e1f3463c4e1.txt`):
//! its planar three-degree-of-freedom Lagrange model (Eqs. 8–26) and the
//! one-degree-of-freedom rotating-unbalance amplitude (Eqs. 28–29).

use nalgebra::{Matrix3, Vector3};

/// Parameters of the planar model (the study's Fig. 1; SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarParams {
    /// Tub (cylinder) mass `M` (kg).
    pub tub_mass: f64,
    /// Eccentric mass `m` (kg).
    pub eccentric_mass: f64,
    /// Tub moment of inertia `I_M` (kg·m²).
    pub tub_inertia: f64,
    /// Eccentric-mass moment of inertia `I_m` (kg·m²).
    pub eccentric_inertia: f64,
    /// Spring stiffness `k` (N/m), each of the two springs.
    pub k: f64,
    /// Damper coefficient `c` (N·s/m), each of the two dampers.
    pub c: f64,
    /// Eccentricity `e` (m).
    pub e: f64,
    /// Spring length `L` (m).
    pub l: f64,
    /// Spring inclination `α` (rad).
    pub alpha: f64,
    /// Damper inclination `α₁` (rad).
    pub alpha1: f64,
    /// Height `h` (m).
    pub h: f64,
    /// Height `h₁` (m).
    pub h1: f64,
    /// Half-width `b` (m).
    pub b: f64,
    /// Gravity (m/s²).
    pub g: f64,
}

/// The planar model's matrices for the coordinates `(θ₁, θ₆, δ₁)` (Eq. 8) and its forcing
/// `P(t) = me ω² (p_sin sin ωt + p_cos cos ωt)` (Eq. 26).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarModel {
    /// Mass matrix (Eqs. 9–13).
    pub m: Matrix3<f64>,
    /// Damping matrix (Eqs. 20–25, typos resolved).
    pub c: Matrix3<f64>,
    /// Stiffness matrix (Eqs. 14–19).
    pub k: Matrix3<f64>,
    /// Coefficients of `me ω² sin ωt` (Eq. 26).
    pub p_sin: Vector3<f64>,
    /// Coefficients of `me ω² cos ωt` (Eq. 26).
    pub p_cos: Vector3<f64>,
}

/// The study's planar 3-DOF Lagrange model, Eqs. 8–26, as printed except for these
/// evident typos:
///
/// - **c22 (Eq. 21)**: printed `c (h + h₁) sin²α₁ + c [(h + h₁) sin α₁ − 2b cos α₁]²`. The
///   first term has units N·s (the second N·s·m), so it is dimensionally inconsistent;
///   from the dissipation function (Eq. 4) with `∂δ₃/∂θ₆ = (h + h₁) sin α₁` (Eq. 6) it is
///   `c (h + h₁)² sin²α₁`. Used here.
/// - **c23 (Eq. 25)** is printed twice, once with `cos(ωt + α₁)`: a time-varying term
///   has no place in a constant-coefficient linear model, and `∂δ₃/∂δ₁ = −cos(α + α₁)`;
///   the version with `cos(α + α₁)` is used.
/// - **c13 (Eq. 24)**: printed `−cL sin α₁ cos(α + α₁) − …`; the dissipation function
///   gives `−cL sin(α + α₁) cos(α + α₁)` for the first term (compare c11 and c12, which
///   use `sin(α + α₁)`), used here.
/// - c22 and c33 carry duplicated equation numbers (20)/(21); no change in content.
///
/// The stiffness (Eqs. 14–19) and mass (Eqs. 9–13) are as printed.
pub fn planar_lagrange_model(p: &PlanarParams) -> PlanarModel {
    let mt = p.tub_mass + p.eccentric_mass;
    let (l, a, a1, h, h1, b) = (p.l, p.alpha, p.alpha1, p.h, p.h1, p.b);
    let (k, c, g) = (p.k, p.c, p.g);
    let hh = h + h1;
    let mut m = Matrix3::zeros();
    m[(0, 0)] = mt * l * l;
    m[(0, 1)] = mt * (h * l * a.cos() + b * l * a.sin());
    m[(1, 0)] = m[(0, 1)];
    m[(1, 1)] = mt * ((p.eccentric_inertia + p.tub_inertia) / mt + h * h + b * b);
    m[(2, 2)] = mt;
    let mut kk = Matrix3::zeros();
    kk[(0, 0)] = k * l * l * (2.0 * a).sin().powi(2) + mt * g * l * a.cos()
        - l * (2.0 * a).cos() * mt * g / (2.0 * a.cos());
    kk[(1, 1)] = 4.0 * b * b * k * a.cos().powi(2) + mt * g * h;
    kk[(2, 2)] = k + k * (2.0 * a).cos().powi(2);
    kk[(0, 1)] = 2.0 * b * k * l * a.cos() * (2.0 * a).sin();
    kk[(0, 2)] = -k * l * (2.0 * a).cos() * (2.0 * a).sin();
    kk[(1, 2)] = -2.0 * b * k * l * a.cos() * (2.0 * a).cos();
    kk[(1, 0)] = kk[(0, 1)];
    kk[(2, 0)] = kk[(0, 2)];
    kk[(2, 1)] = kk[(1, 2)];
    let (sp, sm) = ((a + a1).sin(), (a - a1).sin());
    let (cp, cm) = ((a + a1).cos(), (a - a1).cos());
    let q = hh * a1.sin() - 2.0 * b * a1.cos();
    let mut cc = Matrix3::zeros();
    cc[(0, 0)] = c * l * l * (sp * sp + sm * sm);
    cc[(1, 1)] = c * hh * hh * a1.sin().powi(2) + c * q * q;
    cc[(2, 2)] = c * cp * cp + c * cm * cm;
    cc[(0, 1)] = c * l * hh * a1.sin() * sp - c * l * sm * q;
    cc[(0, 2)] = -c * l * sp * cp - c * l * sm * cm;
    cc[(1, 2)] = -c * hh * a1.sin() * cp + c * q * cm;
    cc[(1, 0)] = cc[(0, 1)];
    cc[(2, 0)] = cc[(0, 2)];
    cc[(2, 1)] = cc[(1, 2)];
    PlanarModel {
        m,
        c: cc,
        k: kk,
        p_sin: Vector3::new(l * a.sin(), b, -a.cos()),
        p_cos: Vector3::new(l * a.cos(), h, a.sin()),
    }
}

/// Damper elongations `(δ₃, δ₄)` of Eqs. 6–7 at `(θ₁, θ₆, δ₁)` (with `b₁` the damper
/// half-spacing), for checking the damping matrix against the dissipation function.
pub fn planar_damper_elongations(p: &PlanarParams, b1: f64, q: Vector3<f64>) -> (f64, f64) {
    let (l, a, a1, hh, b) = (p.l, p.alpha, p.alpha1, p.h + p.h1, p.b);
    let (t1, t6, d1) = (q[0], q[1], q[2]);
    let d3 = (b1 - b) * a1.sin() - d1 * (a + a1).cos()
        + l * ((a + a1).cos() - (a + a1 + t1).cos())
        + hh * (a1.cos() - (a1 + t6).cos());
    let d4 = (b1 + b) * a1.sin() - d1 * (a - a1).cos()
        + l * ((a - a1).cos() - (a - a1 + t1).cos())
        + hh * (a1.cos() - (t6 - a1).cos())
        + 2.0 * b * (t6 - a1).sin();
    (d3, d4)
}

/// Steady rotating-unbalance amplitude of a one-degree-of-freedom suspended mass
/// (reference study Eq. 28): `B = (m e / M) λ² / √((1 − λ²)² + (2ζλ)²)` with
/// `λ = ω/ω_n`, `ω_n = √(k/M)`, `ζ = c / (2 M ω_n)` (Eq. 29); `M` is the total suspended
/// mass including `m`. Units: kg, N/m, N·s/m, kg, m, rad/s → m.
pub fn unbalance_sdof_amplitude(
    total_mass: f64,
    k: f64,
    c: f64,
    m: f64,
    e: f64,
    omega: f64,
) -> f64 {
    let wn = (k / total_mass).sqrt();
    let zeta = c / (2.0 * total_mass * wn);
    let l = omega / wn;
    m * e / total_mass * l * l / ((1.0 - l * l).powi(2) + (2.0 * zeta * l).powi(2)).sqrt()
}

/// Peak of Eq. 28: `(ω_peak rad/s, B_peak m)` with `ω_peak = ω_n / √(1 − 2ζ²)` and
/// `B_peak = (m e / M) / (2ζ √(1 − ζ²))`, for `ζ < 1/√2`; `None` otherwise.
pub fn unbalance_sdof_peak(total_mass: f64, k: f64, c: f64, m: f64, e: f64) -> Option<(f64, f64)> {
    let wn = (k / total_mass).sqrt();
    let zeta = c / (2.0 * total_mass * wn);
    if zeta * zeta >= 0.5 {
        return None;
    }
    Some((
        wn / (1.0 - 2.0 * zeta * zeta).sqrt(),
        m * e / total_mass / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()),
    ))
}
