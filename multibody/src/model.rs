//! The model: ground, rigid bodies, markers, drums, force elements and flexible bodies,
//! kept in sets addressed by handles and made with builders (rapier style).

use nalgebra::{DMatrix, Matrix3, Matrix6, Unit, UnitQuaternion, Vector3};

use crate::element::ForceElement;
use crate::error::{Error, Result, invalid};
use crate::flex::{FlexEntry, FlexibleBody};
use crate::profile::SpeedProfile;

/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Handle of a rigid body of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyHandle(pub(crate) usize);
/// Handle of a marker of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MarkerHandle(pub(crate) usize);
/// Handle of a force element of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ElementHandle(pub(crate) usize);
/// Handle of a flexible body of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FlexHandle(pub(crate) usize);
/// Handle of a drum of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DrumHandle(pub(crate) usize);

macro_rules! index_fn {
    ($($t:ty),*) => {$(
        impl $t {
            /// Position of the object in its set.
            pub fn index(self) -> usize { self.0 }
        }
    )*};
}
index_fn!(
    BodyHandle,
    MarkerHandle,
    ElementHandle,
    FlexHandle,
    DrumHandle
);

/// A rigid body: mass, inertia about its centre of mass, pose. Its reference point is
/// its centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// Mass (kg).
    pub mass: f64,
    /// Inertia tensor about the centre of mass in body axes (kg·m²).
    pub inertia: Matrix3<f64>,
    /// Initial position of the centre of mass (m, global axes).
    pub position: Vector3<f64>,
    /// Initial orientation: rotation from body to global axes.
    pub orientation: UnitQuaternion<f64>,
    /// Initial velocity of the centre of mass (m/s, global axes).
    pub velocity: Vector3<f64>,
    /// Initial angular velocity (rad/s, body axes).
    pub angular_velocity: Vector3<f64>,
}

/// Builder of a [`RigidBody`].
#[derive(Debug, Clone)]
pub struct RigidBodyBuilder {
    body: RigidBody,
}

impl RigidBodyBuilder {
    /// A body of `mass` (kg) at the origin, unrotated, with a zero inertia tensor.
    pub fn new(mass: f64) -> Self {
        Self {
            body: RigidBody {
                mass,
                inertia: Matrix3::zeros(),
                position: Vector3::zeros(),
                orientation: UnitQuaternion::identity(),
                velocity: Vector3::zeros(),
                angular_velocity: Vector3::zeros(),
            },
        }
    }
    /// Full inertia tensor about the centre of mass, body axes (kg·m²).
    pub fn inertia(mut self, j: Matrix3<f64>) -> Self {
        self.body.inertia = j;
        self
    }
    /// Principal moments of inertia about the body axes (kg·m²).
    pub fn principal_inertia(mut self, j: Vector3<f64>) -> Self {
        self.body.inertia = Matrix3::from_diagonal(&j);
        self
    }
    /// Initial position of the centre of mass (m).
    pub fn position(mut self, p: Vector3<f64>) -> Self {
        self.body.position = p;
        self
    }
    /// Initial orientation (body → global).
    pub fn orientation(mut self, q: UnitQuaternion<f64>) -> Self {
        self.body.orientation = q;
        self
    }
    /// Initial velocity of the centre of mass (m/s, global axes).
    pub fn velocity(mut self, v: Vector3<f64>) -> Self {
        self.body.velocity = v;
        self
    }
    /// Initial angular velocity (rad/s, body axes).
    pub fn angular_velocity(mut self, w: Vector3<f64>) -> Self {
        self.body.angular_velocity = w;
        self
    }
    /// The body.
    pub fn build(self) -> RigidBody {
        self.body
    }
}

/// What a marker is attached to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Parent {
    /// The ground (global frame).
    Ground,
    /// A rigid body; the marker position is in body axes relative to the centre of mass.
    Body(BodyHandle),
    /// Interface point `interface` of a flexible body; the position is that of the point.
    Flexible {
        /// The flexible body.
        body: FlexHandle,
        /// Interface point index.
        interface: usize,
    },
}

/// A marker: a point with a frame, on ground, a rigid body or a flexible interface point.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// What it is attached to.
    pub parent: Parent,
    /// Position in the parent's axes (m): global for ground, body axes from the centre of
    /// mass for a body, ignored for a flexible interface point.
    pub position: Vector3<f64>,
    /// Orientation of the marker frame in the parent's axes.
    pub orientation: UnitQuaternion<f64>,
}

impl Marker {
    /// A marker fixed to ground at `position` (m, global).
    pub fn ground(position: Vector3<f64>) -> Self {
        Self {
            parent: Parent::Ground,
            position,
            orientation: UnitQuaternion::identity(),
        }
    }
    /// A marker on body `body` at `local` (m, body axes from the centre of mass).
    pub fn body(body: BodyHandle, local: Vector3<f64>) -> Self {
        Self {
            parent: Parent::Body(body),
            position: local,
            orientation: UnitQuaternion::identity(),
        }
    }
    /// A marker at interface point `interface` of flexible body `body`.
    pub fn flexible(body: FlexHandle, interface: usize) -> Self {
        Self {
            parent: Parent::Flexible { body, interface },
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        }
    }
    /// The same marker with its frame rotated by `q` relative to the parent.
    pub fn with_orientation(mut self, q: UnitQuaternion<f64>) -> Self {
        self.orientation = q;
        self
    }
}

/// A point unbalance mass on a drum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unbalance {
    /// Mass (kg).
    pub mass: f64,
    /// Radius from the drum axis (m).
    pub radius: f64,
    /// Axial position from the drum centre along the drum axis (m).
    pub axial: f64,
    /// Phase at zero drum angle (rad), measured from the drum's first transverse axis
    /// towards the second (right-handed about the drum axis).
    pub phase: f64,
}

impl Unbalance {
    /// `mass` (kg) at `radius` (m), in the drum centre plane, phase 0.
    pub fn new(mass: f64, radius: f64) -> Self {
        Self {
            mass,
            radius,
            axial: 0.0,
            phase: 0.0,
        }
    }
    /// Axial position from the drum centre (m).
    pub fn axial(mut self, a: f64) -> Self {
        self.axial = a;
        self
    }
    /// Phase at zero drum angle (rad).
    pub fn phase(mut self, p: f64) -> Self {
        self.phase = p;
        self
    }
}

/// A drum carried by a rigid body (the tub) through a driven revolute joint.
///
/// It adds no degrees of freedom: its angle follows `profile`. Its mass, inertia and
/// unbalance masses act on the carrier with all inertial terms (see
/// [`crate::Model::residual`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Drum {
    /// Carrier body.
    pub carrier: BodyHandle,
    /// Drum centre in carrier body axes, from the carrier's centre of mass (m).
    pub center: Vector3<f64>,
    /// Drum axis (unit, carrier body axes).
    pub axis: Unit<Vector3<f64>>,
    /// Drum mass, at its centre (kg).
    pub mass: f64,
    /// Moment of inertia about the drum axis (kg·m²).
    pub axial_inertia: f64,
    /// Moment of inertia about any transverse axis through the drum centre (kg·m²).
    pub transverse_inertia: f64,
    /// Speed profile.
    pub profile: SpeedProfile,
    /// Point unbalance masses.
    pub unbalances: Vec<Unbalance>,
}

impl Drum {
    /// Transverse unit vectors (u1, u2) in carrier axes with (axis, u1, u2) right-handed;
    /// u1 is the carrier's Y axis projected off the drum axis (its Z axis if the drum axis
    /// is along Y). Unbalance phases are measured from u1 towards u2.
    pub fn transverse_axes(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.axis.into_inner();
        let y = Vector3::y();
        let base = if n.cross(&y).norm() > 1e-6 {
            y
        } else {
            Vector3::z()
        };
        let u1 = (base - n * n.dot(&base)).normalize();
        (u1, n.cross(&u1))
    }
    /// Inertia tensor of the drum about its centre in carrier axes (kg·m²).
    pub(crate) fn inertia_tensor(&self, extra_axial: f64, extra_transverse: f64) -> Matrix3<f64> {
        let n = self.axis.into_inner();
        let nn = n * n.transpose();
        nn * (self.axial_inertia + extra_axial)
            + (Matrix3::identity() - nn) * (self.transverse_inertia + extra_transverse)
    }
}

/// Builder of a [`Drum`].
#[derive(Debug, Clone)]
pub struct DrumBuilder {
    drum: Drum,
}

impl DrumBuilder {
    /// A massless drum on `carrier`, centred at its centre of mass, axis along body X.
    pub fn new(carrier: BodyHandle, profile: SpeedProfile) -> Self {
        Self {
            drum: Drum {
                carrier,
                center: Vector3::zeros(),
                axis: Vector3::x_axis(),
                mass: 0.0,
                axial_inertia: 0.0,
                transverse_inertia: 0.0,
                profile,
                unbalances: vec![],
            },
        }
    }
    /// Drum centre in carrier axes (m).
    pub fn center(mut self, c: Vector3<f64>) -> Self {
        self.drum.center = c;
        self
    }
    /// Drum axis in carrier axes (normalised here).
    pub fn axis(mut self, a: Vector3<f64>) -> Self {
        self.drum.axis = Unit::new_normalize(a);
        self
    }
    /// Drum mass (kg).
    pub fn mass(mut self, m: f64) -> Self {
        self.drum.mass = m;
        self
    }
    /// Moments of inertia about the axis and across it, about the drum centre (kg·m²).
    pub fn inertia(mut self, axial: f64, transverse: f64) -> Self {
        self.drum.axial_inertia = axial;
        self.drum.transverse_inertia = transverse;
        self
    }
    /// Adds a point unbalance mass.
    pub fn unbalance(mut self, u: Unbalance) -> Self {
        self.drum.unbalances.push(u);
        self
    }
    /// The drum.
    pub fn build(self) -> Drum {
        self.drum
    }
}

/// Kinematics of a marker: position, frame, velocity, angular velocity (global axes).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kin {
    pub r: Vector3<f64>,
    pub rot: Matrix3<f64>,
    pub v: Vector3<f64>,
    pub w: Vector3<f64>,
}

/// Positions of a model: body poses and flexible coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Centre-of-mass positions (m).
    pub x: Vec<Vector3<f64>>,
    /// Orientations (body → global).
    pub rot: Vec<UnitQuaternion<f64>>,
    /// Modal coordinates of all flexible bodies, concatenated.
    pub q: Vec<f64>,
}

impl Config {
    /// `self ∘ exp(d)`: translations add, rotations compose on the right with the body-axes
    /// rotation vector, modal coordinates add.
    pub fn retract_into(&self, d: &[f64], out: &mut Config) {
        let nb = self.x.len();
        for b in 0..nb {
            out.x[b] = self.x[b] + Vector3::new(d[6 * b], d[6 * b + 1], d[6 * b + 2]);
            let th = Vector3::new(d[6 * b + 3], d[6 * b + 4], d[6 * b + 5]);
            out.rot[b] = self.rot[b] * UnitQuaternion::from_scaled_axis(th);
        }
        for (k, qk) in out.q.iter_mut().enumerate() {
            *qk = self.q[k] + d[6 * nb + k];
        }
    }
    /// `self ∘ exp(d)` as a new configuration.
    pub fn retract(&self, d: &[f64]) -> Config {
        let mut out = self.clone();
        self.retract_into(d, &mut out);
        out
    }
}

/// A multibody model.
#[derive(Debug, Clone)]
pub struct Model {
    /// Gravity acceleration (m/s², global); default (0, −9.80665, 0).
    pub gravity: Vector3<f64>,
    pub(crate) bodies: Vec<RigidBody>,
    pub(crate) markers: Vec<Marker>,
    pub(crate) marker_ref: Vec<(Vector3<f64>, Matrix3<f64>)>,
    pub(crate) elements: Vec<ForceElement>,
    pub(crate) drums: Vec<Drum>,
    pub(crate) flex: Vec<FlexEntry>,
    pub(crate) n_flex: usize,
}

impl Default for Model {
    fn default() -> Self {
        Self::new()
    }
}

impl Model {
    /// An empty model with standard gravity along −Y.
    pub fn new() -> Self {
        Self {
            gravity: Vector3::new(0.0, -STANDARD_GRAVITY, 0.0),
            bodies: vec![],
            markers: vec![],
            marker_ref: vec![],
            elements: vec![],
            drums: vec![],
            flex: vec![],
            n_flex: 0,
        }
    }

    /// Number of rigid bodies.
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }
    /// Number of degrees of freedom: 6 per rigid body, then the modal coordinates.
    pub fn n_dofs(&self) -> usize {
        6 * self.bodies.len() + self.n_flex
    }
    /// First DOF of a body (ux, uy, uz in global axes, then rx, ry, rz in body axes).
    pub fn body_dof(&self, b: BodyHandle) -> usize {
        6 * b.0
    }
    /// First DOF of a flexible body's modal coordinates.
    pub fn flex_dof(&self, f: FlexHandle) -> usize {
        6 * self.bodies.len() + self.flex[f.0].offset
    }
    /// The body behind a handle.
    pub fn body(&self, b: BodyHandle) -> &RigidBody {
        &self.bodies[b.0]
    }
    /// The force element behind a handle.
    pub fn element(&self, e: ElementHandle) -> &ForceElement {
        &self.elements[e.0]
    }
    /// The rigid bodies, in handle order.
    pub fn bodies(&self) -> &[RigidBody] {
        &self.bodies
    }
    /// The drums.
    pub fn drums(&self) -> &[Drum] {
        &self.drums
    }

    /// Adds a rigid body.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive mass or an inertia tensor that is not
    /// symmetric positive definite. Bodies must be inserted before flexible bodies.
    pub fn insert_body(&mut self, body: RigidBody) -> Result<BodyHandle> {
        if !(body.mass > 0.0 && body.mass.is_finite()) {
            return Err(invalid(
                "mass",
                format!("must be positive, got {}", body.mass),
            ));
        }
        let j = body.inertia;
        if (j - j.transpose()).norm() > 1e-12 * j.norm() || j.cholesky().is_none() {
            return Err(invalid("inertia", "must be symmetric positive definite"));
        }
        if !self.flex.is_empty() {
            return Err(invalid(
                "body",
                "insert rigid bodies before flexible bodies",
            ));
        }
        self.bodies.push(body);
        Ok(BodyHandle(self.bodies.len() - 1))
    }

    /// Adds a flexible body whose frame is fixed to ground.
    ///
    /// # Errors
    /// [`Error::FlexibleBody`] when the matrix sizes do not agree or the modal mass is not
    /// positive definite.
    pub fn insert_flexible(&mut self, fb: &dyn FlexibleBody) -> Result<FlexHandle> {
        let n = fb.n_modes();
        let (m, k, c) = (fb.modal_mass(), fb.modal_stiffness(), fb.modal_damping());
        for (name, a) in [("mass", &m), ("stiffness", &k), ("damping", &c)] {
            if a.nrows() != n || a.ncols() != n {
                return Err(Error::FlexibleBody {
                    reason: format!(
                        "modal {name} is {}×{}, expected {n}×{n}",
                        a.nrows(),
                        a.ncols()
                    ),
                });
            }
        }
        if m.clone().cholesky().is_none() {
            return Err(Error::FlexibleBody {
                reason: "modal mass is not positive definite".into(),
            });
        }
        let mut positions = vec![];
        let mut rows = vec![];
        for i in 0..fb.n_interfaces() {
            let r = fb.interface_modes(i);
            if r.nrows() != 6 || r.ncols() != n {
                return Err(Error::FlexibleBody {
                    reason: format!(
                        "interface {i} rows are {}×{}, expected 6×{n}",
                        r.nrows(),
                        r.ncols()
                    ),
                });
            }
            positions.push(fb.interface_position(i));
            rows.push(r);
        }
        let offdiag = |a: &DMatrix<f64>| (0..n).any(|r| (0..n).any(|c| r != c && a[(r, c)] != 0.0));
        let diagonal = !(offdiag(&m) || offdiag(&k) || offdiag(&c));
        self.flex.push(FlexEntry {
            diagonal,
            m,
            k,
            c,
            positions,
            rows,
            offset: self.n_flex,
        });
        self.n_flex += n;
        Ok(FlexHandle(self.flex.len() - 1))
    }

    /// Adds a marker.
    ///
    /// # Errors
    /// [`Error::UnknownHandle`] when the parent does not exist.
    pub fn insert_marker(&mut self, marker: Marker) -> Result<MarkerHandle> {
        match marker.parent {
            Parent::Ground => {}
            Parent::Body(b) => {
                if b.0 >= self.bodies.len() {
                    return Err(Error::UnknownHandle {
                        kind: "body",
                        index: b.0,
                    });
                }
            }
            Parent::Flexible { body, interface } => {
                let f = self.flex.get(body.0).ok_or(Error::UnknownHandle {
                    kind: "flexible body",
                    index: body.0,
                })?;
                if interface >= f.positions.len() {
                    return Err(Error::UnknownHandle {
                        kind: "interface",
                        index: interface,
                    });
                }
            }
        }
        self.markers.push(marker);
        let h = MarkerHandle(self.markers.len() - 1);
        let cfg = self.initial_config();
        let zero = vec![0.0; self.n_dofs()];
        let k = self.marker_kin(&cfg, &zero, h);
        self.marker_ref.push((k.r, k.rot));
        Ok(h)
    }

    /// Adds a drum on a carrier body.
    ///
    /// # Errors
    /// [`Error::UnknownHandle`] for an unknown carrier, [`Error::InvalidParameter`] for
    /// negative mass, inertia or unbalance data.
    pub fn insert_drum(&mut self, drum: Drum) -> Result<DrumHandle> {
        if drum.carrier.0 >= self.bodies.len() {
            return Err(Error::UnknownHandle {
                kind: "body",
                index: drum.carrier.0,
            });
        }
        if drum.mass < 0.0 || drum.axial_inertia < 0.0 || drum.transverse_inertia < 0.0 {
            return Err(invalid("drum", "mass and inertia must be non-negative"));
        }
        if drum
            .unbalances
            .iter()
            .any(|u| u.mass < 0.0 || u.radius < 0.0)
        {
            return Err(invalid("unbalance", "mass and radius must be non-negative"));
        }
        self.drums.push(drum);
        Ok(DrumHandle(self.drums.len() - 1))
    }

    /// Adds a force element; a spring preload and a bushing's unloaded offset are resolved
    /// against the initial configuration here.
    ///
    /// # Errors
    /// [`Error::UnknownHandle`] for unknown markers, [`Error::InvalidParameter`] for bad
    /// parameters.
    pub fn insert_element(&mut self, element: impl Into<ForceElement>) -> Result<ElementHandle> {
        let mut e = element.into();
        let (i, j) = e.markers();
        for m in [i, j] {
            if m.0 >= self.markers.len() {
                return Err(Error::UnknownHandle {
                    kind: "marker",
                    index: m.0,
                });
            }
        }
        let cfg = self.initial_config();
        let zero = vec![0.0; self.n_dofs()];
        let (ki, kj) = (
            self.marker_kin(&cfg, &zero, i),
            self.marker_kin(&cfg, &zero, j),
        );
        e.resolve(&ki, &kj)?;
        self.elements.push(e);
        Ok(ElementHandle(self.elements.len() - 1))
    }

    /// Configuration given by the bodies' initial poses, modal coordinates zero.
    pub fn initial_config(&self) -> Config {
        Config {
            x: self.bodies.iter().map(|b| b.position).collect(),
            rot: self.bodies.iter().map(|b| b.orientation).collect(),
            q: vec![0.0; self.n_flex],
        }
    }

    /// Initial velocities from the bodies' initial velocities, modal velocities zero.
    pub fn initial_velocity(&self) -> Vec<f64> {
        let mut u = vec![0.0; self.n_dofs()];
        for (b, body) in self.bodies.iter().enumerate() {
            u[6 * b..6 * b + 3].copy_from_slice(body.velocity.as_slice());
            u[6 * b + 3..6 * b + 6].copy_from_slice(body.angular_velocity.as_slice());
        }
        u
    }

    pub(crate) fn marker_kin(&self, cfg: &Config, u: &[f64], m: MarkerHandle) -> Kin {
        let mk = &self.markers[m.0];
        let local = mk.orientation.to_rotation_matrix().into_inner();
        match mk.parent {
            Parent::Ground => Kin {
                r: mk.position,
                rot: local,
                v: Vector3::zeros(),
                w: Vector3::zeros(),
            },
            Parent::Body(b) => {
                let b = b.0;
                let rr = cfg.rot[b].to_rotation_matrix().into_inner();
                let v = Vector3::new(u[6 * b], u[6 * b + 1], u[6 * b + 2]);
                let w = Vector3::new(u[6 * b + 3], u[6 * b + 4], u[6 * b + 5]);
                Kin {
                    r: cfg.x[b] + rr * mk.position,
                    rot: rr * local,
                    v: v + rr * w.cross(&mk.position),
                    w: rr * w,
                }
            }
            Parent::Flexible { body, interface } => {
                let f = &self.flex[body.0];
                let rows = &f.rows[interface];
                let off = f.offset;
                let n = rows.ncols();
                let base = 6 * self.bodies.len() + off;
                let mut d = [0.0; 6];
                let mut dv = [0.0; 6];
                for c in 0..n {
                    let (qc, uc) = (cfg.q[off + c], u[base + c]);
                    for r in 0..6 {
                        d[r] += rows[(r, c)] * qc;
                        dv[r] += rows[(r, c)] * uc;
                    }
                }
                let th = Vector3::new(d[3], d[4], d[5]);
                let rr = UnitQuaternion::from_scaled_axis(th)
                    .to_rotation_matrix()
                    .into_inner();
                Kin {
                    r: f.positions[interface] + Vector3::new(d[0], d[1], d[2]),
                    rot: rr * local,
                    v: Vector3::new(dv[0], dv[1], dv[2]),
                    w: Vector3::new(dv[3], dv[4], dv[5]),
                }
            }
        }
    }

    /// Adds a world force `f` and world moment `t` acting at marker `m` to the generalised
    /// force vector `g`.
    pub(crate) fn apply_at(
        &self,
        cfg: &Config,
        m: MarkerHandle,
        f: Vector3<f64>,
        t: Vector3<f64>,
        g: &mut [f64],
    ) {
        let mk = &self.markers[m.0];
        match mk.parent {
            Parent::Ground => {}
            Parent::Body(b) => {
                let b = b.0;
                let rt = cfg.rot[b].inverse();
                let mb = mk.position.cross(&(rt * f)) + rt * t;
                for k in 0..3 {
                    g[6 * b + k] += f[k];
                    g[6 * b + 3 + k] += mb[k];
                }
            }
            Parent::Flexible { body, interface } => {
                let fe = &self.flex[body.0];
                let rows = &fe.rows[interface];
                let base = 6 * self.bodies.len() + fe.offset;
                let ft = [f[0], f[1], f[2], t[0], t[1], t[2]];
                for c in 0..rows.ncols() {
                    let mut s = 0.0;
                    for r in 0..6 {
                        s += rows[(r, c)] * ft[r];
                    }
                    g[base + c] += s;
                }
            }
        }
    }

    /// Modal matrices of the flexible bodies, assembled block-diagonally (n_flex × n_flex):
    /// (mass, damping, stiffness).
    pub fn flexible_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.n_flex;
        let (mut m, mut c, mut k) = (
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
        );
        for f in &self.flex {
            let (o, s) = (f.offset, f.m.nrows());
            m.view_mut((o, o), (s, s)).copy_from(&f.m);
            c.view_mut((o, o), (s, s)).copy_from(&f.c);
            k.view_mut((o, o), (s, s)).copy_from(&f.k);
        }
        (m, c, k)
    }
}

/// Rotation vector (log map) of a rotation matrix, accurate for small angles: through the
/// quaternion (Shepperd's method) and `θ = 2 atan2(|v|, w)`, no `acos`.
pub(crate) fn rot_log(m: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*m));
    quat_log(&q)
}

/// Rotation vector of a unit quaternion, accurate for small angles.
pub(crate) fn quat_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < 1e-300 {
        return 2.0 * v;
    }
    v * (2.0 * s.atan2(w) / s)
}

/// 6 × 6 diagonal matrix helper for bushings: `diag(kx, ky, kz, krx, kry, krz)`.
pub fn diag6(d: [f64; 6]) -> Matrix6<f64> {
    Matrix6::from_diagonal(&nalgebra::Vector6::from_row_slice(&d))
}
