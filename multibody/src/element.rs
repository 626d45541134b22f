//! Force elements between two markers `i` and `j`.
//!
//! Line elements (spring, damper, friction damper) act along the unit vector
//! `n = (r_j − r_i)/L`, `L = |r_j − r_i|`, with elongation `δ = L − L₀` and elongation
//! rate `δ̇ = n·(v_j − v_i)`. Their output force is the **tension** `T` (positive when the
//! element pulls the markers together); the force on `j` is `−T n`, on `i` `+T n`.
//!
//! The bushing acts on the relative pose of `j` in the frame of `i`, measured from the
//! relative pose at insertion (so it is unloaded in the initial configuration):
//! `[F; M] = −K [Δr; Δθ] − C [Δṙ; Δω]` in marker-`i` axes, `Δθ` the rotation vector of
//! the relative rotation, rates projected on marker-`i` axes. The force and moment act on
//! `j`; `i` takes the reaction (with the moment of the force about `i`).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::error::{Result, invalid, nonneg, positive};
use crate::model::{Kin, MarkerHandle, rot_log};

/// Force–elongation law of a spring.
#[derive(Debug, Clone, PartialEq)]
pub enum LineLaw {
    /// `T = k δ` with stiffness `k` (N/m).
    Linear {
        /// Stiffness (N/m).
        k: f64,
    },
    /// Piecewise-linear table of (elongation m, tension N), sorted by elongation, linearly
    /// extrapolated beyond its ends.
    Table(Vec<(f64, f64)>),
}

impl LineLaw {
    /// Tension (N) at elongation `d` (m).
    pub fn tension(&self, d: f64) -> f64 {
        match self {
            LineLaw::Linear { k } => k * d,
            LineLaw::Table(t) => {
                if t.len() == 1 {
                    return t[0].1;
                }
                let k = match t.iter().position(|p| p.0 > d) {
                    Some(0) => 0,
                    Some(i) => i - 1,
                    None => t.len() - 2,
                };
                let (a, b) = (t[k], t[k + 1]);
                a.1 + (b.1 - a.1) * (d - a.0) / (b.0 - a.0)
            }
        }
    }
}

/// How the unstretched length of a spring is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpringLength {
    /// Free (unstretched) length (m).
    Free(f64),
    /// Tension (N) in the model's initial configuration; the free length follows.
    Preload(f64),
}

/// A spring between two markers.
#[derive(Debug, Clone, PartialEq)]
pub struct Spring {
    /// First marker.
    pub i: MarkerHandle,
    /// Second marker.
    pub j: MarkerHandle,
    /// Force–elongation law.
    pub law: LineLaw,
    /// How the free length is given.
    pub length: SpringLength,
    pub(crate) free_length: f64,
}

impl Spring {
    /// A linear spring of stiffness `k` (N/m), unloaded in the initial configuration.
    pub fn new(i: MarkerHandle, j: MarkerHandle, k: f64) -> Self {
        Self {
            i,
            j,
            law: LineLaw::Linear { k },
            length: SpringLength::Preload(0.0),
            free_length: 0.0,
        }
    }
    /// Free length (m).
    pub fn free_length(mut self, l0: f64) -> Self {
        self.length = SpringLength::Free(l0);
        self
    }
    /// Tension in the initial configuration (N).
    pub fn preload(mut self, t0: f64) -> Self {
        self.length = SpringLength::Preload(t0);
        self
    }
    /// Replaces the linear law by a table of (elongation m, tension N).
    pub fn table(mut self, points: Vec<(f64, f64)>) -> Self {
        self.law = LineLaw::Table(points);
        self
    }
    /// The resolved free length (m).
    pub fn resolved_free_length(&self) -> f64 {
        self.free_length
    }
}

/// A viscous damper between two markers: `T = c δ̇`.
#[derive(Debug, Clone, PartialEq)]
pub struct Damper {
    /// First marker.
    pub i: MarkerHandle,
    /// Second marker.
    pub j: MarkerHandle,
    /// Damping coefficient (N·s/m).
    pub c: f64,
}

impl Damper {
    /// Damper of coefficient `c` (N·s/m).
    pub fn new(i: MarkerHandle, j: MarkerHandle, c: f64) -> Self {
        Self { i, j, c }
    }
}

/// A friction damper (smoothed Coulomb) with optional viscous part:
/// `T = F_c tanh(δ̇ / v_s) + c δ̇`.
///
/// `v_s` (m/s) is the velocity scale over which the friction force builds up: at
/// `|δ̇| = 2 v_s` it reaches 96 % of `F_c`. Typical washing-machine friction dampers have
/// `F_c` of 20–80 N; `v_s` of 1–5 mm/s keeps the force smooth for the integrator.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionDamper {
    /// First marker.
    pub i: MarkerHandle,
    /// Second marker.
    pub j: MarkerHandle,
    /// Friction force level (N).
    pub friction: f64,
    /// Velocity scale of the tanh smoothing (m/s).
    pub velocity_scale: f64,
    /// Viscous coefficient in parallel (N·s/m).
    pub c: f64,
}

impl FrictionDamper {
    /// Friction damper of level `friction` (N) with velocity scale `velocity_scale` (m/s).
    pub fn new(i: MarkerHandle, j: MarkerHandle, friction: f64, velocity_scale: f64) -> Self {
        Self {
            i,
            j,
            friction,
            velocity_scale,
            c: 0.0,
        }
    }
    /// Viscous coefficient in parallel (N·s/m).
    pub fn viscous(mut self, c: f64) -> Self {
        self.c = c;
        self
    }
}

/// A 6-DOF bushing: stiffness and damping matrices on the relative pose of `j` in `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bushing {
    /// First marker (the bushing's axes are its axes).
    pub i: MarkerHandle,
    /// Second marker.
    pub j: MarkerHandle,
    /// Stiffness (N/m, N/rad, N·m/m, N·m/rad blocks), marker-`i` axes.
    pub stiffness: Matrix6<f64>,
    /// Damping (same units per second).
    pub damping: Matrix6<f64>,
    pub(crate) offset: Vector3<f64>,
    pub(crate) rot0: Matrix3<f64>,
}

impl Bushing {
    /// An unloaded bushing with zero matrices.
    pub fn new(i: MarkerHandle, j: MarkerHandle) -> Self {
        Self {
            i,
            j,
            stiffness: Matrix6::zeros(),
            damping: Matrix6::zeros(),
            offset: Vector3::zeros(),
            rot0: Matrix3::identity(),
        }
    }
    /// Stiffness matrix.
    pub fn stiffness(mut self, k: Matrix6<f64>) -> Self {
        self.stiffness = k;
        self
    }
    /// Damping matrix.
    pub fn damping(mut self, c: Matrix6<f64>) -> Self {
        self.damping = c;
        self
    }
}

/// A force element of a model.
// The bushing's two 6 × 6 matrices make it the largest variant; elements are stored once
// per model, so boxing would only add an indirection in the residual loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ForceElement {
    /// Spring.
    Spring(Spring),
    /// Viscous damper.
    Damper(Damper),
    /// Smoothed-Coulomb friction damper.
    Friction(FrictionDamper),
    /// 6-DOF bushing.
    Bushing(Bushing),
}

impl From<Spring> for ForceElement {
    fn from(s: Spring) -> Self {
        ForceElement::Spring(s)
    }
}
impl From<Damper> for ForceElement {
    fn from(s: Damper) -> Self {
        ForceElement::Damper(s)
    }
}
impl From<FrictionDamper> for ForceElement {
    fn from(s: FrictionDamper) -> Self {
        ForceElement::Friction(s)
    }
}
impl From<Bushing> for ForceElement {
    fn from(s: Bushing) -> Self {
        ForceElement::Bushing(s)
    }
}

/// Outputs of an element: force, elongation and velocity. Line elements fill component
/// 0 (tension N, elongation m, rate m/s); bushings fill 6 components in marker-`i` axes
/// (force on `j` N and N·m; relative displacement m, rad; relative velocity).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElementOutput {
    /// Force components.
    pub force: [f64; 6],
    /// Elongation / relative displacement components.
    pub elongation: [f64; 6],
    /// Velocity components.
    pub velocity: [f64; 6],
}

pub(crate) struct Eval {
    pub out: ElementOutput,
    /// Force and moment on j (global axes); i gets the reaction.
    pub f: Vector3<f64>,
    pub t: Vector3<f64>,
}

impl ForceElement {
    /// The two markers (i, j).
    pub fn markers(&self) -> (MarkerHandle, MarkerHandle) {
        match self {
            ForceElement::Spring(s) => (s.i, s.j),
            ForceElement::Damper(s) => (s.i, s.j),
            ForceElement::Friction(s) => (s.i, s.j),
            ForceElement::Bushing(s) => (s.i, s.j),
        }
    }

    pub(crate) fn resolve(&mut self, ki: &Kin, kj: &Kin) -> Result<()> {
        match self {
            ForceElement::Spring(s) => {
                let l = (kj.r - ki.r).norm();
                match &s.law {
                    LineLaw::Linear { k } => {
                        if !nonneg(*k) {
                            return Err(invalid("spring stiffness", "must be non-negative"));
                        }
                    }
                    LineLaw::Table(t) => {
                        if t.is_empty() || t.windows(2).any(|w| w[1].0 <= w[0].0) {
                            return Err(invalid(
                                "spring table",
                                "elongations must increase strictly",
                            ));
                        }
                    }
                }
                s.free_length = match s.length {
                    SpringLength::Free(l0) => l0,
                    SpringLength::Preload(t0) => match &s.law {
                        LineLaw::Linear { k } if *k > 0.0 => l - t0 / k,
                        LineLaw::Linear { .. } => l,
                        LineLaw::Table(_) => l - invert(&s.law, t0)?,
                    },
                };
            }
            ForceElement::Damper(d) => {
                if !nonneg(d.c) {
                    return Err(invalid("damping", "must be non-negative"));
                }
            }
            ForceElement::Friction(d) => {
                if !positive(d.velocity_scale) || !nonneg(d.friction) || !nonneg(d.c) {
                    return Err(invalid(
                        "friction damper",
                        "friction, viscous coefficient must be non-negative, velocity scale positive",
                    ));
                }
            }
            ForceElement::Bushing(b) => {
                b.offset = ki.rot.transpose() * (kj.r - ki.r);
                b.rot0 = ki.rot.transpose() * kj.rot;
            }
        }
        Ok(())
    }

    pub(crate) fn eval(&self, ki: &Kin, kj: &Kin) -> Eval {
        let line = |tension: &dyn Fn(f64, f64) -> f64, l0: f64| {
            let d = kj.r - ki.r;
            let l = d.norm();
            let n = if l > 1e-14 { d / l } else { Vector3::x() };
            let rate = n.dot(&(kj.v - ki.v));
            let t = tension(l - l0, rate);
            let mut out = ElementOutput::default();
            out.force[0] = t;
            out.elongation[0] = l - l0;
            out.velocity[0] = rate;
            Eval {
                out,
                f: -t * n,
                t: Vector3::zeros(),
            }
        };
        match self {
            ForceElement::Spring(s) => line(&|d, _| s.law.tension(d), s.free_length),
            ForceElement::Damper(c) => line(&|_, r| c.c * r, 0.0),
            ForceElement::Friction(c) => line(
                &|_, r| c.friction * (r / c.velocity_scale).tanh() + c.c * r,
                0.0,
            ),
            ForceElement::Bushing(b) => {
                let rit = ki.rot.transpose();
                let dr = rit * (kj.r - ki.r) - b.offset;
                let dth = rot_log(&(rit * kj.rot * b.rot0.transpose()));
                let dv = rit * (kj.v - ki.v);
                let dw = rit * (kj.w - ki.w);
                let x = Vector6::new(dr[0], dr[1], dr[2], dth[0], dth[1], dth[2]);
                let xd = Vector6::new(dv[0], dv[1], dv[2], dw[0], dw[1], dw[2]);
                let fl = -(b.stiffness * x + b.damping * xd);
                let out = ElementOutput {
                    force: fl.into(),
                    elongation: x.into(),
                    velocity: xd.into(),
                };
                Eval {
                    out,
                    f: ki.rot * Vector3::new(fl[0], fl[1], fl[2]),
                    t: ki.rot * Vector3::new(fl[3], fl[4], fl[5]),
                }
            }
        }
    }
}

/// Elongation at which a monotone table law gives tension `t0`.
fn invert(law: &LineLaw, t0: f64) -> Result<f64> {
    let LineLaw::Table(t) = law else {
        unreachable!()
    };
    if t.len() < 2 || t.windows(2).any(|w| w[1].1 <= w[0].1) {
        return Err(invalid(
            "spring table",
            "a preload needs a strictly increasing table",
        ));
    }
    let (mut lo, mut hi) = (t[0].0 - 1.0, t[t.len() - 1].0 + 1.0);
    while law.tension(lo) > t0 {
        lo -= 2.0 * (hi - lo);
    }
    while law.tension(hi) < t0 {
        hi += 2.0 * (hi - lo);
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if law.tension(mid) < t0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}
