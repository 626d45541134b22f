//! Equations of motion: Newton–Euler for rigid bodies with body-axes angular velocity,
//! drums with prescribed spin acting on their carrier, modal equations of flexible
//! bodies, force elements, gravity; output channels.

use nalgebra::{Matrix3, Vector3};

use crate::element::ElementOutput;
use crate::model::{Config, ElementHandle, FlexHandle, MarkerHandle, Model, rot_log};

/// How the drums (and their unbalance masses) enter the equations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DrumMode {
    /// Angle, speed and spin acceleration from each drum's speed profile at the residual
    /// time (time integration).
    #[default]
    Profile,
    /// Drum at rest at the given angle (rad) (static equilibrium before a spin-up).
    Parked {
        /// Drum angle (rad).
        angle: f64,
    },
    /// Unbalance masses averaged around their circle, drum spinning at a constant speed
    /// (rad/s): each unbalance is a ring of mass `m` and radius `e` at its axial
    /// position (translational mass `m`; `m e²` about the axis, `m e²/2` across it),
    /// so the equations are time invariant (linearisation).
    Averaged {
        /// Constant spin (rad/s).
        speed: f64,
    },
}

/// A complete state: time, configuration, velocities and accelerations.
///
/// Velocities per rigid body are (v_x, v_y, v_z) of the centre of mass in global axes and
/// (ω_x, ω_y, ω_z) in body axes; then the modal velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time (s).
    pub time: f64,
    /// Positions.
    pub config: Config,
    /// Velocities (n DOFs).
    pub velocity: Vec<f64>,
    /// Accelerations (n DOFs).
    pub acceleration: Vec<f64>,
}

impl State {
    /// A state at rest in `config` at time `time`.
    pub fn at_rest(config: Config, time: f64, n_dofs: usize) -> Self {
        Self {
            time,
            config,
            velocity: vec![0.0; n_dofs],
            acceleration: vec![0.0; n_dofs],
        }
    }
}

/// A generalised displacement component of a marker (global axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Translation along X (m).
    Ux,
    /// Translation along Y (m).
    Uy,
    /// Translation along Z (m).
    Uz,
    /// Rotation about X (rad).
    Rx,
    /// Rotation about Y (rad).
    Ry,
    /// Rotation about Z (rad).
    Rz,
}

/// Which output of a force element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Force (tension for line elements).
    Force,
    /// Elongation (relative displacement for bushings).
    Elongation,
    /// Elongation rate (relative velocity for bushings).
    Velocity,
}

/// An output channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Displacement of a marker from its pose at insertion (global axes, m; rotations as
    /// the rotation vector of `R R_refᵀ`, rad).
    Marker {
        /// The marker.
        marker: MarkerHandle,
        /// The component.
        dof: Dof,
    },
    /// Modal coordinate `mode` of flexible body `body` (unit of the body's shapes; with the
    /// mass-normalised shapes of a reduced body, kg^½·m). Its history drives the modal
    /// superposition of stresses (hot spots).
    Modal {
        /// The flexible body.
        body: FlexHandle,
        /// The mode (0-based).
        mode: usize,
    },
    /// An element output component (0 for line elements, 0..6 for bushings).
    Element {
        /// The element.
        element: ElementHandle,
        /// The quantity.
        quantity: Quantity,
        /// The component.
        component: usize,
    },
}

impl Channel {
    /// Marker displacement channel.
    pub fn marker(marker: MarkerHandle, dof: Dof) -> Self {
        Channel::Marker { marker, dof }
    }
    /// Line-element force (tension) channel.
    pub fn force(element: ElementHandle) -> Self {
        Channel::Element {
            element,
            quantity: Quantity::Force,
            component: 0,
        }
    }
    /// Line-element elongation channel.
    pub fn elongation(element: ElementHandle) -> Self {
        Channel::Element {
            element,
            quantity: Quantity::Elongation,
            component: 0,
        }
    }
    /// Line-element velocity channel.
    pub fn velocity(element: ElementHandle) -> Self {
        Channel::Element {
            element,
            quantity: Quantity::Velocity,
            component: 0,
        }
    }
}

#[inline]
fn v3(s: &[f64], o: usize) -> Vector3<f64> {
    Vector3::new(s[o], s[o + 1], s[o + 2])
}

impl Model {
    /// Residual of the equations of motion, `out = inertia(q, u, u̇, t) − applied(q, u, t)`.
    ///
    /// Per rigid body (Newton–Euler, body-axes angular velocity ω, angular acceleration α):
    /// `m (v̇ − g)` and `J α + ω × J ω`. A point mass `m` at body position `p(t)`
    /// (drum mass, unbalance) adds `f = m (v̇ + R a_rel − g)` and `p × Rᵀ f`, with
    /// `a_rel = α×p + ω×(ω×p) + 2 ω×ṗ + p̈`: centrifugal, tangential (from spin
    /// acceleration, inside `p̈`), Coriolis and transport terms exactly. A drum of
    /// inertia `I_d` (carrier axes, about its centre) spinning at `Ω` about `n` adds
    /// `I_d (α + Ω̇ n) + ω × I_d (ω + Ω n)`, the rate of its angular momentum, whose
    /// `Ω ω × I_d n` part is the gyroscopic moment. Flexible bodies add
    /// `M_q q̈ + C_q q̇ + K_q q`. Force elements apply their forces at their markers.
    pub fn residual(
        &self,
        cfg: &Config,
        u: &[f64],
        ud: &[f64],
        t: f64,
        mode: DrumMode,
        out: &mut [f64],
    ) {
        out.iter_mut().for_each(|x| *x = 0.0);
        let g = self.gravity;
        for (b, body) in self.bodies.iter().enumerate() {
            let o = 6 * b;
            let vd = v3(ud, o);
            let al = v3(ud, o + 3);
            let w = v3(u, o + 3);
            let f = body.mass * (vd - g);
            let jw = body.inertia * w;
            let m = body.inertia * al + w.cross(&jw);
            for k in 0..3 {
                out[o + k] += f[k];
                out[o + 3 + k] += m[k];
            }
        }
        for drum in &self.drums {
            let b = drum.carrier.0;
            let o = 6 * b;
            let rr: Matrix3<f64> = self.cfg_rot(cfg, b);
            let (vd, al, w) = (v3(ud, o), v3(ud, o + 3), v3(u, o + 3));
            let point =
                |m: f64, p: Vector3<f64>, pd: Vector3<f64>, pdd: Vector3<f64>, out: &mut [f64]| {
                    if m == 0.0 {
                        return;
                    }
                    let arel = al.cross(&p) + w.cross(&w.cross(&p)) + 2.0 * w.cross(&pd) + pdd;
                    let f = m * (vd + rr * arel - g);
                    let mb = p.cross(&(rr.transpose() * f));
                    for k in 0..3 {
                        out[o + k] += f[k];
                        out[o + 3 + k] += mb[k];
                    }
                };
            point(
                drum.mass,
                drum.center,
                Vector3::zeros(),
                Vector3::zeros(),
                out,
            );
            let n = drum.axis.into_inner();
            let (u1, u2) = drum.transverse_axes();
            let (phi, spin, spin_d) = match mode {
                DrumMode::Profile => drum.profile.evaluate(t),
                DrumMode::Parked { angle } => (angle, 0.0, 0.0),
                DrumMode::Averaged { speed } => (0.0, speed, 0.0),
            };
            let (mut ea, mut et) = (0.0, 0.0);
            for ub in &drum.unbalances {
                let c = drum.center + n * ub.axial;
                if let DrumMode::Averaged { .. } = mode {
                    point(ub.mass, c, Vector3::zeros(), Vector3::zeros(), out);
                    ea += ub.mass * ub.radius * ub.radius;
                    et += 0.5 * ub.mass * ub.radius * ub.radius;
                } else {
                    let th = phi + ub.phase;
                    let (s, co) = th.sin_cos();
                    let e = ub.radius;
                    let radial = u1 * co + u2 * s;
                    let tang = u2 * co - u1 * s;
                    let p = c + e * radial;
                    let pd = e * spin * tang;
                    let pdd = e * spin_d * tang - e * spin * spin * radial;
                    point(ub.mass, p, pd, pdd, out);
                }
            }
            let id = drum.inertia_tensor(ea, et);
            let hm = id * (al + spin_d * n) + w.cross(&(id * (w + spin * n)));
            for k in 0..3 {
                out[o + 3 + k] += hm[k];
            }
        }
        let nb6 = 6 * self.bodies.len();
        for f in &self.flex {
            let s = f.m.nrows();
            let base = nb6 + f.offset;
            let (qd, qv, q) = (
                &ud[base..base + s],
                &u[base..base + s],
                &cfg.q[f.offset..f.offset + s],
            );
            let o = &mut out[base..base + s];
            if f.diagonal {
                for r in 0..s {
                    o[r] += f.m[(r, r)] * qd[r] + f.c[(r, r)] * qv[r] + f.k[(r, r)] * q[r];
                }
            } else {
                // column-major traversal of the three matrices
                let (ms, cs, ks) = (f.m.as_slice(), f.c.as_slice(), f.k.as_slice());
                for c in 0..s {
                    let (a, b, d) = (qd[c], qv[c], q[c]);
                    let col = c * s;
                    for r in 0..s {
                        o[r] += ms[col + r] * a + cs[col + r] * b + ks[col + r] * d;
                    }
                }
            }
        }
        for e in &self.elements {
            let (i, j) = e.markers();
            let (ki, kj) = (self.marker_kin(cfg, u, i), self.marker_kin(cfg, u, j));
            let ev = e.eval(&ki, &kj);
            self.apply_at(cfg, j, -ev.f, -ev.t, out);
            let ti = ev.t + (kj.r - ki.r).cross(&ev.f);
            self.apply_at(cfg, i, ev.f, ti, out);
        }
    }

    fn cfg_rot(&self, cfg: &Config, b: usize) -> Matrix3<f64> {
        cfg.rot[b].to_rotation_matrix().into_inner()
    }

    /// Outputs of element `e` in configuration `cfg` with velocities `u`.
    pub fn element_output(&self, cfg: &Config, u: &[f64], e: ElementHandle) -> ElementOutput {
        let el = &self.elements[e.0];
        let (i, j) = el.markers();
        el.eval(&self.marker_kin(cfg, u, i), &self.marker_kin(cfg, u, j))
            .out
    }

    /// Value of an output channel.
    pub fn channel_value(&self, cfg: &Config, u: &[f64], ch: &Channel) -> f64 {
        match *ch {
            Channel::Marker { marker, dof } => {
                let k = self.marker_kin(cfg, u, marker);
                let (r0, rot0) = self.marker_ref[marker.0];
                match dof {
                    Dof::Ux => k.r[0] - r0[0],
                    Dof::Uy => k.r[1] - r0[1],
                    Dof::Uz => k.r[2] - r0[2],
                    _ => {
                        let th = rot_log(&(k.rot * rot0.transpose()));
                        th[dof as usize - 3]
                    }
                }
            }
            Channel::Modal { body, mode } => {
                let f = &self.flex[body.0];
                if mode < f.m.nrows() {
                    cfg.q[f.offset + mode]
                } else {
                    f64::NAN
                }
            }
            Channel::Element {
                element,
                quantity,
                component,
            } => {
                let o = self.element_output(cfg, u, element);
                let a = match quantity {
                    Quantity::Force => o.force,
                    Quantity::Elongation => o.elongation,
                    Quantity::Velocity => o.velocity,
                };
                a[component.min(5)]
            }
        }
    }

    /// Kinetic energy of rigid bodies and flexible bodies (J); drums are not included.
    pub fn kinetic_energy(&self, state: &State) -> f64 {
        let u = &state.velocity;
        let mut e = 0.0;
        for (b, body) in self.bodies.iter().enumerate() {
            let (v, w) = (v3(u, 6 * b), v3(u, 6 * b + 3));
            e += 0.5 * body.mass * v.norm_squared() + 0.5 * w.dot(&(body.inertia * w));
        }
        let nb6 = 6 * self.bodies.len();
        for f in &self.flex {
            let s = f.m.nrows();
            for r in 0..s {
                for c in 0..s {
                    e += 0.5 * u[nb6 + f.offset + r] * f.m[(r, c)] * u[nb6 + f.offset + c];
                }
            }
        }
        e
    }

    /// Total angular momentum of the rigid bodies about the global origin (kg·m²/s,
    /// global axes); drums are not included.
    pub fn angular_momentum(&self, state: &State) -> Vector3<f64> {
        let u = &state.velocity;
        let mut h = Vector3::zeros();
        for (b, body) in self.bodies.iter().enumerate() {
            let (v, w) = (v3(u, 6 * b), v3(u, 6 * b + 3));
            let rr = self.cfg_rot(&state.config, b);
            h += body.mass * state.config.x[b].cross(&v) + rr * (body.inertia * w);
        }
        h
    }
}
