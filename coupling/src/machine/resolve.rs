//! The resolve layer: raw values → SI spec types, with every range, unit and name checked.
//! Each check names the dotted field path; [`Cx::err`] finds its line in the spans.

use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use fem::constraint::Fix;
use fem::element::{Material, PointMass};
use fem::reduce::{Damping, InterfaceLocation, ModeSelection};
use multibody::Interpolation;
use nalgebra::{Matrix3, Vector3};

use super::location::{MachineError, Spans};
use super::parse::closest;
use super::raw::*;
use super::spec::*;
use crate::units::{self, Kind, UnitError};

type R<T> = Result<T, MachineError>;

/// Default spider radius of an interface point given by position (m).
pub(crate) const DEFAULT_SPIDER_RADIUS: f64 = 0.03;
/// Default shell thickness where no section names the group (m), as `fem modal`.
pub(crate) const DEFAULT_THICKNESS: f64 = 0.7e-3;
/// Standard gravity (m/s²).
pub(crate) const STANDARD_GRAVITY: f64 = 9.80665;
/// Default velocity scale of a friction damper (m/s).
pub(crate) const DEFAULT_VELOCITY_SCALE: f64 = 2e-3;

/// The resolve context: the file (for messages), where its keys are, and the
/// `[analyses.X]` tables to resolve as if `enabled = true` ([`Machine::from_toml_enabling`]).
pub(crate) struct Cx<'a> {
    pub file: &'a Path,
    pub spans: &'a Spans,
    pub force_enabled: &'a [&'a str],
}

/// A unit kind the units module does not have, written as a base kind times a unit:
/// the text is parsed with `extra` appended (e.g. a rotational stiffness `N m/rad` is a
/// stiffness `N/m` once multiplied by `rad/m^2`).
struct Derived {
    base: Kind,
    extra: &'static [&'static str],
    what: &'static str,
    examples: &'static str,
}

const ACCELERATION: Derived = Derived {
    base: Kind::Length,
    extra: &["s^2"],
    what: "acceleration",
    examples: "m/s^2, mm/s^2",
};
const SPEED: Derived = Derived {
    base: Kind::Length,
    extra: &["s"],
    what: "speed",
    examples: "m/s, mm/s",
};
const ROT_STIFFNESS: Derived = Derived {
    base: Kind::Stiffness,
    extra: &["rad/m^2", "/m^2"],
    what: "rotational stiffness",
    examples: "N m/rad, N mm/deg",
};
const ROT_DAMPING: Derived = Derived {
    base: Kind::Damping,
    extra: &["rad/m^2", "/m^2"],
    what: "rotational damping",
    examples: "N m s/rad, N mm s/deg",
};

fn at_index(field: &str, i: usize) -> String {
    format!("{field}[{i}]")
}

impl Cx<'_> {
    /// An error at `field` (located at the field or its nearest parent).
    pub(crate) fn err(&self, field: &str, message: impl Into<String>) -> MachineError {
        MachineError {
            file: self.file.to_path_buf(),
            location: self.spans.locate(field),
            field: Some(field.to_string()),
            message: message.into(),
        }
    }

    fn finite(&self, x: f64, field: &str) -> R<f64> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be a finite number, got {x}")))
        }
    }

    /// A quantity of `kind`, in SI.
    fn q(&self, v: &Quantity, kind: Kind, field: &str) -> R<f64> {
        let x = match v {
            Quantity::Number(x) => *x,
            Quantity::Text(s) => {
                units::parse(s, kind).map_err(|e| self.err(field, e.to_string()))?
            }
        };
        self.finite(x, field)
    }

    /// A quantity of a kind the units module lacks (see [`Derived`]).
    fn derived(&self, v: &Quantity, d: &Derived, field: &str) -> R<f64> {
        let x = match v {
            Quantity::Number(x) => *x,
            Quantity::Text(s) => {
                if let Ok(x) = s.trim().parse::<f64>() {
                    x
                } else {
                    let mut last = None;
                    let mut found = None;
                    for extra in d.extra {
                        match units::parse(&format!("{s} {extra}"), d.base) {
                            Ok(x) => {
                                found = Some(x);
                                break;
                            }
                            Err(e) => last = Some(e),
                        }
                    }
                    match (found, last) {
                        (Some(x), _) => x,
                        (None, Some(UnitError::UnknownUnit { unit, .. })) => {
                            return Err(self.err(
                                field,
                                format!(
                                    "unknown unit '{unit}' in '{s}'; for {} {} use one of: {}",
                                    article(d.what),
                                    d.what,
                                    d.examples
                                ),
                            ));
                        }
                        (None, Some(UnitError::NotANumber { .. })) => {
                            return Err(self.err(
                                field,
                                format!(
                                    "'{s}' is not a number with an optional unit (e.g. \"1.5 {}\")",
                                    d.examples.split(',').next().unwrap_or("")
                                ),
                            ));
                        }
                        _ => {
                            return Err(self.err(
                                field,
                                format!(
                                    "'{s}' is not {} {}; use units such as {}",
                                    article(d.what),
                                    d.what,
                                    d.examples
                                ),
                            ));
                        }
                    }
                }
            }
        };
        self.finite(x, field)
    }

    /// A quantity that must be > 0.
    fn positive(&self, v: &Quantity, kind: Kind, field: &str) -> R<f64> {
        let x = self.q(v, kind, field)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                field,
                format!(
                    "must be > 0, got {}; give a positive value (units such as {})",
                    shown(v, x, kind.si_unit()),
                    kind.examples()
                ),
            ))
        }
    }

    /// A quantity that must be ≥ 0.
    fn non_negative(&self, v: &Quantity, kind: Kind, field: &str) -> R<f64> {
        let x = self.q(v, kind, field)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                field,
                format!(
                    "must be >= 0, got {}; give zero or a positive value",
                    shown(v, x, kind.si_unit())
                ),
            ))
        }
    }

    /// A point or vector `[x, y, z]`, each entry a quantity of `kind`.
    fn vec3(&self, v: &[Quantity], kind: Kind, field: &str) -> R<Vector3<f64>> {
        if v.len() != 3 {
            return Err(self.err(
                field,
                format!(
                    "needs 3 components [x, y, z], got {}; write e.g. [0.0, \"480 mm\", 0.0]",
                    v.len()
                ),
            ));
        }
        let mut out = Vector3::zeros();
        for (i, q) in v.iter().enumerate() {
            out[i] = self.q(q, kind, &at_index(field, i))?;
        }
        Ok(out)
    }

    /// An inertia tensor from one value (isotropic), `[Ixx, Iyy, Izz]` or
    /// `[Ixx, Iyy, Izz, Ixy, Iyz, Izx]` (kg·m², global axes).
    fn inertia(&self, v: &[Quantity], field: &str) -> R<Matrix3<f64>> {
        let mut x = Vec::with_capacity(v.len());
        for (i, q) in v.iter().enumerate() {
            let f = if v.len() == 1 {
                field.to_string()
            } else {
                at_index(field, i)
            };
            x.push(self.q(q, Kind::Inertia, &f)?);
        }
        Ok(match x.len() {
            1 => Matrix3::from_diagonal_element(x[0]),
            3 => Matrix3::from_diagonal(&Vector3::new(x[0], x[1], x[2])),
            6 => Matrix3::new(x[0], x[3], x[5], x[3], x[1], x[4], x[5], x[4], x[2]),
            n => {
                return Err(self.err(
                    field,
                    format!(
                        "needs [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Iyz, Izx] (kg m^2), got {n} values"
                    ),
                ));
            }
        })
    }

    fn point_mass(&self, mass: f64, inertia: Option<&OneOrList>, field: &str) -> R<PointMass> {
        let f = join(field, "inertia");
        let i = match inertia {
            None => Matrix3::zeros(),
            Some(OneOrList::One(q)) => self.inertia(std::slice::from_ref(q), &f)?,
            Some(OneOrList::List(l)) => self.inertia(l, &f)?,
        };
        PointMass::new(mass, i).map_err(|e| self.err(&f, e.to_string()))
    }

    /// A name that must be new in `seen`.
    fn unique(&self, name: &str, seen: &mut BTreeSet<String>, what: &str, field: &str) -> R<()> {
        if name.trim().is_empty() {
            return Err(self.err(field, format!("the {what} name is empty; give it a name")));
        }
        if !seen.insert(name.to_string()) {
            return Err(self.err(
                field,
                format!("duplicate {what} name '{name}'; every {what} needs its own name"),
            ));
        }
        Ok(())
    }

    /// Of two conflicting fields, the one written later in the file (the one to point at).
    fn later(&self, a: &str, b: &str) -> String {
        let at = |f: &str| self.spans.locate(f).map(|l| (l.line, l.column));
        if at(a) > at(b) {
            a.to_string()
        } else {
            b.to_string()
        }
    }

    /// Order `names` by where their keys are in the file.
    fn file_order<T>(
        &self,
        prefix: &str,
        items: impl IntoIterator<Item = (String, T)>,
    ) -> Vec<(String, T)> {
        let mut v: Vec<_> = items.into_iter().collect();
        v.sort_by_key(|(n, _)| {
            self.spans
                .locate(&join(prefix, n))
                .map(|l| (l.line, l.column))
        });
        v
    }

    // ------------------------------------------------------------------ the machine

    pub(crate) fn machine(
        &self,
        raw: RawMachine,
        folder: &Path,
        stem: &str,
        spans: Spans,
    ) -> R<Machine> {
        let name = match raw.name {
            Some(n) if n.trim().is_empty() => {
                return Err(self.err(
                    "name",
                    "the name is empty; remove it (the file stem is used) or give a label",
                ));
            }
            Some(n) => n,
            None => stem.to_string(),
        };
        let gravity = match &raw.gravity {
            None => STANDARD_GRAVITY,
            Some(g) => {
                let g = self.derived(g, &ACCELERATION, "gravity")?;
                if g < 0.0 {
                    return Err(self.err(
                        "gravity",
                        format!("must be >= 0 m/s^2 (it acts along -Y), got {g}"),
                    ));
                }
                g
            }
        };
        let cabinet = self.cabinet(&raw.cabinet, folder)?;
        let tub = self.tub(&raw.tub)?;
        let drum = self.drum(&raw.drum)?;
        let mut names = BTreeSet::new();
        let springs = raw
            .spring
            .iter()
            .enumerate()
            .map(|(i, s)| self.spring(s, i, &tub, &cabinet, &mut names))
            .collect::<R<Vec<_>>>()?;
        let dampers = raw
            .damper
            .iter()
            .enumerate()
            .map(|(i, d)| self.damper(d, i, &tub, &cabinet, &mut names))
            .collect::<R<Vec<_>>>()?;
        let bushings = raw
            .bushing
            .iter()
            .enumerate()
            .map(|(i, b)| self.bushing(b, i, &tub, &cabinet, &mut names))
            .collect::<R<Vec<_>>>()?;
        let analyses = self.analyses(raw.analyses.as_ref(), &springs, &dampers, &tub, &drum)?;
        Ok(Machine {
            path: self.file.to_path_buf(),
            name,
            gravity,
            cabinet,
            tub,
            drum,
            springs,
            dampers,
            bushings,
            analyses,
            spans,
        })
    }

    // ------------------------------------------------------------------ cabinet

    fn cabinet(&self, c: &RawCabinet, folder: &Path) -> R<Cabinet> {
        let resolve = |p: &str| -> PathBuf {
            let p = Path::new(p);
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                folder.join(p)
            }
        };
        let source = match (&c.mesh, &c.reduced_body) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    &self.later("cabinet.mesh", "cabinet.reduced_body"),
                    "give either cabinet.mesh (a Gmsh mesh to reduce) or cabinet.reduced_body (a file written by `fem reduce`), not both",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    "cabinet",
                    "the cabinet needs mesh = \"cabinet.msh\" (a Gmsh mesh to reduce) or reduced_body = \"cabinet.dvb\" (a file written by `fem reduce`)",
                ));
            }
            (Some(mesh), None) => {
                if mesh.trim().is_empty() {
                    return Err(self.err("cabinet.mesh", "the mesh path is empty"));
                }
                CabinetSource::Mesh(self.mesh_cabinet(c, resolve(mesh))?)
            }
            (None, Some(body)) => {
                if body.trim().is_empty() {
                    return Err(self.err("cabinet.reduced_body", "the reduced body path is empty"));
                }
                let mesh_only = [
                    ("material", c.material.is_some()),
                    ("sections", c.sections.is_some()),
                    ("point_mass", c.point_mass.is_some()),
                    ("ground", c.ground.is_some()),
                    ("modes", c.modes.is_some()),
                    ("cutoff", c.cutoff.is_some()),
                    ("damping", c.damping.is_some()),
                    ("lumped_mass", c.lumped_mass.is_some()),
                    ("stress_modes", c.stress_modes.is_some()),
                ];
                // the first one in the file
                if let Some((k, _)) =
                    mesh_only
                        .iter()
                        .filter(|(_, given)| *given)
                        .min_by_key(|(k, _)| {
                            self.spans
                                .locate(&format!("cabinet.{k}"))
                                .map(|l| (l.line, l.column))
                        })
                {
                    return Err(self.err(
                        &format!("cabinet.{k}"),
                        format!("cabinet.{k} is only used with cabinet.mesh; a reduced body already holds its reduction: remove it"),
                    ));
                }
                CabinetSource::Reduced {
                    path: resolve(body),
                }
            }
        };
        let reduced = matches!(source, CabinetSource::Reduced { .. });
        let mut seen = BTreeSet::new();
        let mut interface = Vec::with_capacity(c.interface.len());
        for (i, p) in c.interface.iter().enumerate() {
            let f = at_index("cabinet.interface", i);
            self.unique(&p.name, &mut seen, "interface point", &join(&f, "name"))?;
            let location = match (&p.group, &p.position) {
                (Some(_), Some(_)) => {
                    return Err(self.err(
                        &self.later(&join(&f, "group"), &join(&f, "position")),
                        format!("interface point '{}' has both group and position; give group = \"NAME\" (a point group of one node) or position = [x, y, z] (a rigid spider), not both", p.name),
                    ));
                }
                (None, None) if !reduced => {
                    return Err(self.err(
                        &f,
                        format!("interface point '{}' needs group = \"NAME\" (a point group of one node) or position = [x, y, z] with an optional radius (a rigid spider)", p.name),
                    ));
                }
                (None, None) => None,
                (Some(g), None) => {
                    if p.radius.is_some() {
                        return Err(self.err(
                            &join(&f, "radius"),
                            "radius is only used with position (a rigid spider); remove it or give position instead of group",
                        ));
                    }
                    if g.trim().is_empty() {
                        return Err(self.err(&join(&f, "group"), "the group name is empty"));
                    }
                    Some(InterfaceLocation::Node { group: g.clone() })
                }
                (None, Some(pos)) => {
                    let position = self.vec3(pos, Kind::Length, &join(&f, "position"))?;
                    let radius = match &p.radius {
                        Some(r) => self.positive(r, Kind::Length, &join(&f, "radius"))?,
                        None => DEFAULT_SPIDER_RADIUS,
                    };
                    Some(InterfaceLocation::Spider {
                        position: position.into(),
                        radius,
                    })
                }
            };
            let mass = match (&p.mass, &p.inertia) {
                (None, None) => None,
                (None, Some(_)) => {
                    return Err(self.err(
                        &join(&f, "inertia"),
                        "inertia needs a mass too: add mass = \"1e-6 kg\" (the reference study's Mass21)",
                    ));
                }
                (Some(m), i) => {
                    let m = self.positive(m, Kind::Mass, &join(&f, "mass"))?;
                    Some(self.point_mass(m, i.as_ref(), &f)?)
                }
            };
            interface.push(InterfaceSpec {
                name: p.name.clone(),
                location,
                mass,
            });
        }
        Ok(Cabinet {
            source,
            interface,
            rigid: c.rigid,
        })
    }

    fn mesh_cabinet(&self, c: &RawCabinet, mesh: PathBuf) -> R<MeshCabinet> {
        let mut material = Material::steel_reference();
        if let Some(m) = &c.material {
            if let Some(e) = &m.youngs_modulus {
                material.youngs_modulus =
                    self.positive(e, Kind::Pressure, "cabinet.material.youngs_modulus")?;
            }
            if let Some(d) = &m.density {
                material.density = self.positive(d, Kind::Density, "cabinet.material.density")?;
            }
            if let Some(nu) = &m.poisson_ratio {
                let f = "cabinet.material.poisson_ratio";
                let v = self.q(nu, Kind::Ratio, f)?;
                if !(v > -1.0 && v < 0.5) {
                    return Err(
                        self.err(f, format!("must lie in (-1, 0.5), got {v}; steel is 0.3"))
                    );
                }
                material.poisson_ratio = v;
            }
        }
        let mut default_thickness = DEFAULT_THICKNESS;
        let mut sections = Vec::new();
        if let Some(s) = &c.sections {
            let ordered =
                self.file_order("cabinet.sections", s.iter().map(|(k, v)| (k.clone(), v)));
            for (g, q) in ordered {
                let t = self.positive(q, Kind::Length, &format!("cabinet.sections.{g}"))?;
                if g == "default" {
                    default_thickness = t;
                } else {
                    sections.push((g, t));
                }
            }
        }
        let mut point_masses = Vec::new();
        for (i, p) in c.point_mass.iter().flatten().enumerate() {
            let f = at_index("cabinet.point_mass", i);
            if p.group.trim().is_empty() {
                return Err(self.err(&join(&f, "group"), "the group name is empty"));
            }
            let m = self.positive(&p.mass, Kind::Mass, &join(&f, "mass"))?;
            point_masses.push((p.group.clone(), self.point_mass(m, p.inertia.as_ref(), &f)?));
        }
        let ground = match &c.ground {
            None => vec![Fix::parse("feet").expect("a plain group name parses")],
            Some(g) if g.is_empty() => {
                return Err(self.err(
                    "cabinet.ground",
                    "the cabinet stands on the floor: name at least one support group, e.g. ground = [\"feet\"]",
                ));
            }
            Some(g) => g
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let f = at_index("cabinet.ground", i);
                    if s.trim().is_empty() || s.starts_with(':') {
                        return Err(self.err(&f, "write a group name, optionally with DOFs: \"feet\" or \"feet:ux,uy,uz\""));
                    }
                    Fix::parse(s).map_err(|e| self.err(&f, e.to_string()))
                })
                .collect::<R<Vec<_>>>()?,
        };
        let modes = match (c.modes, &c.cutoff) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    &self.later("cabinet.modes", "cabinet.cutoff"),
                    "give either modes (how many fixed-interface modes) or cutoff (all below a frequency), not both",
                ));
            }
            (Some(0), None) => {
                return Err(self.err(
                    "cabinet.modes",
                    "needs at least 1 fixed-interface mode (20 is the default)",
                ));
            }
            (Some(n), None) => ModeSelection::Count(n),
            (None, Some(f)) => {
                ModeSelection::Cutoff(self.positive(f, Kind::Frequency, "cabinet.cutoff")?)
            }
            (None, None) => ModeSelection::Count(20),
        };
        let damping = match &c.damping {
            None => Damping::Adams,
            Some(d) => self.modal_damping(d)?,
        };
        Ok(MeshCabinet {
            mesh,
            material,
            default_thickness,
            sections,
            point_masses,
            ground,
            modes,
            damping,
            lumped_mass: c.lumped_mass.unwrap_or(false),
            stress_modes: c.stress_modes.unwrap_or(true),
        })
    }

    fn modal_damping(&self, d: &RawDamping) -> R<Damping> {
        let f = "cabinet.damping";
        let ratio = |q: &Quantity, field: &str| -> R<f64> {
            let z = self.q(q, Kind::Ratio, field).map_err(|e| {
                self.err(
                    field,
                    format!(
                        "{}; use \"adams\", a ratio such as 0.01 or \"1 %\", or one ratio per mode",
                        e.message
                    ),
                )
            })?;
            if z < 0.0 {
                return Err(self.err(field, format!("a damping ratio must be >= 0, got {z}")));
            }
            Ok(z)
        };
        Ok(match d {
            RawDamping::Text(s) if s.trim().eq_ignore_ascii_case("adams") => Damping::Adams,
            RawDamping::Text(s) => Damping::Ratio(ratio(&Quantity::Text(s.clone()), f)?),
            RawDamping::Number(x) => Damping::Ratio(ratio(&Quantity::Number(*x), f)?),
            RawDamping::PerMode(v) => {
                if v.is_empty() {
                    return Err(self.err(
                        f,
                        "the list of per-mode damping ratios is empty; use \"adams\" or one ratio",
                    ));
                }
                Damping::PerMode(
                    v.iter()
                        .enumerate()
                        .map(|(i, q)| ratio(q, &at_index(f, i)))
                        .collect::<R<Vec<_>>>()?,
                )
            }
        })
    }

    // ------------------------------------------------------------------ tub and drum

    fn tub(&self, t: &RawTub) -> R<Tub> {
        let mass = self.positive(&t.mass, Kind::Mass, "tub.mass")?;
        let centre_of_mass = self.vec3(&t.centre_of_mass, Kind::Length, "tub.centre_of_mass")?;
        if t.inertia.len() == 1 {
            return Err(self.err("tub.inertia", "give [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Iyz, Izx] (kg m^2, about the centre of mass, global axes)"));
        }
        let inertia = self.inertia(&t.inertia, "tub.inertia")?;
        let moments = inertia.symmetric_eigenvalues();
        if moments.iter().any(|&m| m <= 0.0) {
            return Err(self.err(
                "tub.inertia",
                format!(
                    "the inertia tensor is not positive definite (principal moments {:.4e}, {:.4e}, {:.4e} kg m^2); every principal moment must be > 0",
                    moments[0], moments[1], moments[2]
                ),
            ));
        }
        let ordered = self.file_order("tub.markers", t.markers.iter().map(|(k, v)| (k.clone(), v)));
        let markers = ordered
            .into_iter()
            .map(|(name, v)| {
                Ok(NamedPoint {
                    position: self.vec3(v, Kind::Length, &format!("tub.markers.{name}"))?,
                    name,
                })
            })
            .collect::<R<Vec<_>>>()?;
        Ok(Tub {
            mass,
            centre_of_mass,
            inertia,
            markers,
        })
    }

    fn drum(&self, d: &RawDrum) -> R<DrumSpec> {
        let centre = self.vec3(&d.centre, Kind::Length, "drum.centre")?;
        let axis = match &d.axis {
            None => Vector3::x(),
            Some(a) => {
                let v = self.vec3(a, Kind::Ratio, "drum.axis")?;
                let n = v.norm();
                if n == 0.0 {
                    return Err(self.err(
                        "drum.axis",
                        "the axis is the zero vector; give a direction such as [1, 0, 0]",
                    ));
                }
                v / n
            }
        };
        let mass = self.positive(&d.mass, Kind::Mass, "drum.mass")?;
        let axial_inertia = self.positive(&d.axial_inertia, Kind::Inertia, "drum.axial_inertia")?;
        let transverse_inertia = self.positive(
            &d.transverse_inertia,
            Kind::Inertia,
            "drum.transverse_inertia",
        )?;
        let profile = self.profile(&d.speed_profile)?;
        let interpolation = match d.interpolation.as_deref().map(str::trim) {
            None | Some("cubic") | Some("monotone_cubic") => Interpolation::MonotoneCubic,
            Some("linear") => Interpolation::Linear,
            Some(other) => {
                let hint = closest(other, &["cubic", "linear"])
                    .map(|c| format!(" Did you mean \"{c}\"?"))
                    .unwrap_or_default();
                return Err(self.err(
                    "drum.interpolation",
                    format!("unknown interpolation \"{other}\"; use \"cubic\" (monotone cubic, the default) or \"linear\".{hint}"),
                ));
            }
        };
        let unbalance = match &d.unbalance {
            None => vec![UnbalanceSpec {
                mass: 0.3,
                radius: 0.235,
                axial: 0.0,
                phase: 0.0,
            }],
            Some(list) => list
                .iter()
                .enumerate()
                .map(|(i, u)| {
                    let f = at_index("drum.unbalance", i);
                    Ok(UnbalanceSpec {
                        mass: self.positive(&u.mass, Kind::Mass, &join(&f, "mass"))?,
                        radius: self.positive(&u.radius, Kind::Length, &join(&f, "radius"))?,
                        axial: match &u.axial {
                            Some(a) => self.q(a, Kind::Length, &join(&f, "axial"))?,
                            None => 0.0,
                        },
                        phase: match &u.phase {
                            Some(p) => self.q(p, Kind::Angle, &join(&f, "phase"))?,
                            None => 0.0,
                        },
                    })
                })
                .collect::<R<Vec<_>>>()?,
        };
        Ok(DrumSpec {
            centre,
            axis,
            mass,
            axial_inertia,
            transverse_inertia,
            profile,
            interpolation,
            unbalance,
        })
    }

    fn profile(&self, p: &RawProfile) -> R<Vec<(f64, f64)>> {
        const F: &str = "drum.speed_profile";
        // (time, speed) with the field of each (time field, speed field, point field)
        let mut pts: Vec<(f64, f64, String)> = Vec::new();
        match p {
            RawProfile::Pairs(pairs) => {
                for (i, pair) in pairs.iter().enumerate() {
                    let f = at_index(F, i);
                    if pair.len() != 2 {
                        return Err(self.err(
                            &f,
                            format!("each point is [time, speed], e.g. [15, \"50 rpm\"]; this one has {} values", pair.len()),
                        ));
                    }
                    let t = self.q(&pair[0], Kind::Time, &at_index(&f, 0))?;
                    let w = self.q(&pair[1], Kind::AngularSpeed, &at_index(&f, 1))?;
                    pts.push((t, w, f));
                }
            }
            RawProfile::Columns { time, speed } => {
                if time.len() != speed.len() {
                    return Err(self.err(
                        &format!("{F}.speed"),
                        format!(
                            "time has {} values but speed has {}; give one speed per time",
                            time.len(),
                            speed.len()
                        ),
                    ));
                }
                for (i, (t, w)) in time.iter().zip(speed).enumerate() {
                    let ft = at_index(&format!("{F}.time"), i);
                    let t = self.q(t, Kind::Time, &ft)?;
                    let w = self.q(w, Kind::AngularSpeed, &at_index(&format!("{F}.speed"), i))?;
                    pts.push((t, w, ft));
                }
            }
        }
        if pts.len() < 2 {
            return Err(self.err(
                F,
                format!(
                    "the speed profile needs at least 2 points [time, speed], got {}",
                    pts.len()
                ),
            ));
        }
        for (i, (t, w, f)) in pts.iter().enumerate() {
            if *w < 0.0 {
                return Err(self.err(
                    f,
                    format!(
                        "negative drum speed {:.4} rpm at t = {t} s; speeds are magnitudes >= 0 (the drum turns one way)",
                        w * 30.0 / PI
                    ),
                ));
            }
            if i > 0 && *t <= pts[i - 1].0 {
                return Err(self.err(
                    f,
                    format!(
                        "the speed profile goes back in time: point {i} is at t = {t} s, not after t = {} s of point {}; times must strictly increase",
                        pts[i - 1].0,
                        i - 1
                    ),
                ));
            }
        }
        Ok(pts.into_iter().map(|(t, w, _)| (t, w)).collect())
    }

    // ------------------------------------------------------------------ force elements

    fn endpoint(
        &self,
        raw: &RawEndpoint,
        at: Option<Vector3<f64>>,
        field: &str,
        tub: &Tub,
        cabinet: &Cabinet,
    ) -> R<Endpoint> {
        match raw {
            RawEndpoint::Point(v) => Ok(Endpoint::Ground(self.vec3(v, Kind::Length, field)?)),
            RawEndpoint::Name(s) => {
                let s = s.trim();
                if s == "ground" {
                    return at.map(Endpoint::Ground).ok_or_else(|| {
                        self.err(
                            field,
                            "\"ground\" needs a position: add at = [x, y, z] to this element, or write the point itself, e.g. to = [0.0, 0.0, 0.2]",
                        )
                    });
                }
                let (body, name) = s.split_once('.').unwrap_or((s, ""));
                match body {
                    "tub" => {
                        if tub.markers.iter().any(|m| m.name == name) {
                            return Ok(Endpoint::Tub(name.to_string()));
                        }
                        let names: Vec<&str> = tub.markers.iter().map(|m| m.name.as_str()).collect();
                        Err(self.err(field, missing_name(s, name, "tub marker", "[tub.markers]", &names)))
                    }
                    "cabinet" => {
                        if cabinet.interface.iter().any(|p| p.name == name) {
                            return Ok(Endpoint::Cabinet(name.to_string()));
                        }
                        let names: Vec<&str> = cabinet.interface.iter().map(|p| p.name.as_str()).collect();
                        Err(self.err(
                            field,
                            missing_name(s, name, "cabinet interface point", "[[cabinet.interface]]", &names),
                        ))
                    }
                    _ => Err(self.err(
                        field,
                        format!("cannot read the endpoint \"{s}\"; use \"tub.MARKER\", \"cabinet.INTERFACE\", \"ground\" (with at = [x, y, z]) or a ground point [x, y, z]"),
                    )),
                }
            }
        }
    }

    /// `from`, `to` and `at` of a force element, with the checks they share.
    #[allow(clippy::too_many_arguments)]
    fn ends(
        &self,
        f: &str,
        from: &RawEndpoint,
        to: &RawEndpoint,
        at: Option<&Vec<Quantity>>,
        tub: &Tub,
        cabinet: &Cabinet,
    ) -> R<(Endpoint, Endpoint)> {
        let at_v = at
            .map(|a| self.vec3(a, Kind::Length, &join(f, "at")))
            .transpose()?;
        let is_ground = |e: &RawEndpoint| matches!(e, RawEndpoint::Name(s) if s.trim() == "ground");
        if at_v.is_some() && !is_ground(from) && !is_ground(to) {
            return Err(self.err(
                &join(f, "at"),
                "at is the position of a \"ground\" end, but neither from nor to is \"ground\"; remove it",
            ));
        }
        let a = self.endpoint(from, at_v, &join(f, "from"), tub, cabinet)?;
        let b = self.endpoint(to, at_v, &join(f, "to"), tub, cabinet)?;
        if matches!((&a, &b), (Endpoint::Ground(_), Endpoint::Ground(_))) {
            return Err(self.err(
                &join(f, "to"),
                "both ends are on the ground; one end must be on the tub or the cabinet",
            ));
        }
        if a == b {
            return Err(self.err(
                &join(f, "to"),
                "both ends are the same point; join two different points",
            ));
        }
        Ok((a, b))
    }

    fn element_name(
        &self,
        name: &Option<String>,
        default: String,
        f: &str,
        names: &mut BTreeSet<String>,
    ) -> R<String> {
        let n = name.clone().unwrap_or(default);
        let field = if name.is_some() {
            join(f, "name")
        } else {
            f.to_string()
        };
        self.unique(&n, names, "force element", &field)?;
        Ok(n)
    }

    fn spring(
        &self,
        s: &RawSpring,
        i: usize,
        tub: &Tub,
        cabinet: &Cabinet,
        names: &mut BTreeSet<String>,
    ) -> R<SpringSpec> {
        let f = at_index("spring", i);
        let name = self.element_name(&s.name, format!("spring_{}", i + 1), &f, names)?;
        let (from, to) = self.ends(&f, &s.from, &s.to, s.at.as_ref(), tub, cabinet)?;
        let stiffness = self.positive(&s.stiffness, Kind::Stiffness, &join(&f, "stiffness"))?;
        let length = match (&s.free_length, &s.preload) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    &self.later(&join(&f, "free_length"), &join(&f, "preload")),
                    "give either free_length (the unloaded length) or preload (the force at the assembled length), not both",
                ));
            }
            (Some(l), None) => SpringLengthSpec::FreeLength(self.positive(
                l,
                Kind::Length,
                &join(&f, "free_length"),
            )?),
            (None, Some(p)) => {
                SpringLengthSpec::Preload(self.q(p, Kind::Force, &join(&f, "preload"))?)
            }
            (None, None) => SpringLengthSpec::Preload(0.0),
        };
        Ok(SpringSpec {
            name,
            from,
            to,
            stiffness,
            length,
        })
    }

    fn damper(
        &self,
        d: &RawDamper,
        i: usize,
        tub: &Tub,
        cabinet: &Cabinet,
        names: &mut BTreeSet<String>,
    ) -> R<DamperSpec> {
        let f = at_index("damper", i);
        let name = self.element_name(&d.name, format!("damper_{}", i + 1), &f, names)?;
        let (from, to) = self.ends(&f, &d.from, &d.to, d.at.as_ref(), tub, cabinet)?;
        let damping_field = join(&f, "damping");
        let law = match d.kind.as_deref().map(str::trim) {
            None | Some("viscous") => {
                for (k, given) in [
                    ("friction", d.friction.is_some()),
                    ("velocity_scale", d.velocity_scale.is_some()),
                ] {
                    if given {
                        return Err(self.err(&join(&f, k), format!("{k} is only used with type = \"friction\"; remove it or set the type")));
                    }
                }
                let Some(c) = &d.damping else {
                    return Err(self.err(&f, format!("damper '{name}' needs damping = \"0.15 N/(mm/s)\" (a viscous coefficient)")));
                };
                DamperLaw::Viscous {
                    damping: self.positive(c, Kind::Damping, &damping_field)?,
                }
            }
            Some("friction") => {
                let Some(fc) = &d.friction else {
                    return Err(self.err(
                        &f,
                        format!(
                            "friction damper '{name}' needs friction = \"40 N\" (the Coulomb force)"
                        ),
                    ));
                };
                DamperLaw::Friction {
                    friction: self.positive(fc, Kind::Force, &join(&f, "friction"))?,
                    velocity_scale: match &d.velocity_scale {
                        Some(v) => {
                            let vf = join(&f, "velocity_scale");
                            let x = self.derived(v, &SPEED, &vf)?;
                            if x <= 0.0 {
                                return Err(
                                    self.err(&vf, format!("must be > 0, got {v}; e.g. \"2 mm/s\""))
                                );
                            }
                            x
                        }
                        None => DEFAULT_VELOCITY_SCALE,
                    },
                    damping: match &d.damping {
                        Some(c) => self.non_negative(c, Kind::Damping, &damping_field)?,
                        None => 0.0,
                    },
                }
            }
            Some(other) => {
                return Err(self.err(
                    &join(&f, "type"),
                    format!("unknown damper type \"{other}\"; use \"viscous\" (the default) or \"friction\""),
                ));
            }
        };
        Ok(DamperSpec {
            name,
            from,
            to,
            law,
        })
    }

    fn bushing(
        &self,
        b: &RawBushing,
        i: usize,
        tub: &Tub,
        cabinet: &Cabinet,
        names: &mut BTreeSet<String>,
    ) -> R<BushingSpec> {
        let f = at_index("bushing", i);
        let name = self.element_name(&b.name, format!("bushing_{}", i + 1), &f, names)?;
        let (from, to) = self.ends(&f, &b.from, &b.to, b.at.as_ref(), tub, cabinet)?;
        let six = |v: &[Quantity], field: &str, lin: Kind, rot: &Derived| -> R<[f64; 6]> {
            if v.len() != 6 {
                return Err(self.err(
                    field,
                    format!("needs 6 values [x, y, z, rx, ry, rz] (translational then rotational), got {}", v.len()),
                ));
            }
            let mut out = [0.0; 6];
            for (k, q) in v.iter().enumerate() {
                let fk = at_index(field, k);
                let x = if k < 3 {
                    self.q(q, lin, &fk)?
                } else {
                    self.derived(q, rot, &fk)?
                };
                if x < 0.0 {
                    return Err(self.err(&fk, format!("must be >= 0, got {q} = {x} (SI)")));
                }
                out[k] = x;
            }
            Ok(out)
        };
        let sf = join(&f, "stiffness");
        let stiffness = six(&b.stiffness, &sf, Kind::Stiffness, &ROT_STIFFNESS)?;
        if stiffness.iter().all(|&k| k == 0.0) {
            return Err(self.err(
                &sf,
                "every stiffness is zero; a bushing needs at least one stiffness > 0",
            ));
        }
        let damping = match &b.damping {
            Some(d) => six(d, &join(&f, "damping"), Kind::Damping, &ROT_DAMPING)?,
            None => [0.0; 6],
        };
        Ok(BushingSpec {
            name,
            from,
            to,
            stiffness,
            damping,
        })
    }

    // ------------------------------------------------------------------ analyses

    /// Whether the table `analyses.{table}`, given in the file, is switched on: its
    /// `enabled` (default true), unless the caller forces it on.
    fn enabled(&self, table: &str, e: Option<bool>) -> bool {
        self.force_enabled.contains(&table) || e.unwrap_or(true)
    }

    fn analyses(
        &self,
        a: Option<&RawAnalyses>,
        springs: &[SpringSpec],
        dampers: &[DamperSpec],
        tub: &Tub,
        drum: &DrumSpec,
    ) -> R<Analyses> {
        let modes = match a.and_then(|a| a.modes.as_ref()) {
            Some(m) if !self.enabled("modes", m.enabled) => None,
            m => Some(ModesAnalysis {
                max_frequency_hz: match m.and_then(|m| m.max_frequency.as_ref()) {
                    Some(f) => self.positive(f, Kind::Frequency, "analyses.modes.max_frequency")?,
                    None => 200.0,
                },
            }),
        };
        let frf = match a.and_then(|a| a.frf.as_ref()) {
            Some(f) if !self.enabled("frf", f.enabled) => None,
            f => Some(self.frf(f, springs, dampers)?),
        };
        let transient = match a.and_then(|a| a.transient.as_ref()) {
            Some(t) if !self.enabled("transient", t.enabled) => None,
            t => Some(self.transient(t)?),
        };
        // the issue-7 tables are checked even when disabled (`couple run --only` runs them)
        let hot_spots = match a.and_then(|a| a.hot_spots.as_ref()) {
            None => Some(DEFAULT_HOT_SPOTS),
            Some(h) => {
                let spec = self.hot_spots(h)?;
                self.enabled("hot_spots", h.enabled).then_some(spec)
            }
        };
        let design_variables = self.design_variables(
            a.and_then(|a| a.design_variable.as_ref()),
            springs,
            dampers,
            tub,
            drum,
        )?;
        let design_study = match a.and_then(|a| a.design_study.as_ref()) {
            None => None,
            Some(s) => {
                let spec = self.design_study(s)?;
                self.enabled("design_study", s.enabled).then_some(spec)
            }
        };
        let doe = match a.and_then(|a| a.doe.as_ref()) {
            None => None,
            Some(d) => {
                let spec = self.doe(d)?;
                self.enabled("doe", d.enabled).then_some(spec)
            }
        };
        let optimisation = match a.and_then(|a| a.optimisation.as_ref()) {
            None => None,
            Some(o) => {
                let spec = self.optimisation(o)?;
                self.enabled("optimisation", o.enabled).then_some(spec)
            }
        };
        if design_variables.is_empty() {
            for (table, on) in [
                ("design_study", design_study.is_some()),
                ("doe", doe.is_some()),
                ("optimisation", optimisation.is_some()),
            ] {
                if on {
                    return Err(self.err(
                        &format!("analyses.{table}"),
                        format!("analyses.{table} needs at least one design variable, and the machine has none (no spring, no viscous damper, no [[analyses.design_variable]]); add one or set enabled = false"),
                    ));
                }
            }
        }
        Ok(Analyses {
            modes,
            frf,
            transient,
            rigid_comparison: a.and_then(|a| a.rigid_comparison).unwrap_or(true),
            shapes_vtk: a.and_then(|a| a.shapes).unwrap_or(true),
            hot_spots,
            design_variables,
            design_study,
            doe,
            optimisation,
        })
    }

    /// `[analyses.hot_spots]`. A disabled table is still checked (a typo surfaces now, not
    /// when the table is switched on).
    fn hot_spots(&self, h: &RawHotSpots) -> R<HotSpotsAnalysis> {
        let f = "analyses.hot_spots";
        let count = h.count.unwrap_or(DEFAULT_HOT_SPOTS.count);
        if count == 0 {
            return Err(self.err(
                &join(f, "count"),
                "needs at least 1 hot spot (15 is the default); set enabled = false to skip the search",
            ));
        }
        Ok(HotSpotsAnalysis {
            count,
            separation: match &h.separation {
                Some(q) => self.non_negative(q, Kind::Length, &join(f, "separation"))?,
                None => DEFAULT_HOT_SPOTS.separation,
            },
            verify: h.verify.unwrap_or(DEFAULT_HOT_SPOTS.verify),
        })
    }

    /// `[[analyses.design_variable]]`; absent: [`default_design_variables`].
    fn design_variables(
        &self,
        list: Option<&Vec<RawDesignVariable>>,
        springs: &[SpringSpec],
        dampers: &[DamperSpec],
        tub: &Tub,
        drum: &DrumSpec,
    ) -> R<Vec<DesignVariableSpec>> {
        let Some(list) = list else {
            return Ok(default_design_variables(springs, dampers));
        };
        let mut names = BTreeSet::new();
        let mut out: Vec<DesignVariableSpec> = Vec::with_capacity(list.len());
        for (i, d) in list.iter().enumerate() {
            let f = at_index("analyses.design_variable", i);
            let pf = join(&f, "parameter");
            let written = d.parameter.trim();
            let missing = |what: &str| {
                self.err(
                    &pf,
                    format!("the design variable changes \"{written}\" but the machine has {what}; remove this design variable or choose another parameter"),
                )
            };
            let (parameter, kind, nominal, source) = match written {
                "spring.stiffness" => {
                    let s = springs.first().ok_or_else(|| missing("no [[spring]]"))?;
                    (
                        DesignParameter::SpringStiffness,
                        Kind::Stiffness,
                        s.stiffness,
                        format!("the stiffness of spring '{}'", s.name),
                    )
                }
                "damper.damping" => {
                    let (name, c) = first_viscous(dampers).ok_or_else(|| {
                        missing("no damper with a viscous coefficient (a friction damper needs damping > 0 to have one)")
                    })?;
                    (
                        DesignParameter::DamperDamping,
                        Kind::Damping,
                        c,
                        format!("the damping of damper '{name}'"),
                    )
                }
                "unbalance.mass" => {
                    let u = drum
                        .unbalance
                        .first()
                        .ok_or_else(|| missing("no unbalance (unbalance = [] in [drum])"))?;
                    (
                        DesignParameter::UnbalanceMass,
                        Kind::Mass,
                        u.mass,
                        "the mass of the first [[drum.unbalance]]".to_string(),
                    )
                }
                "tub.mass" => (
                    DesignParameter::TubMass,
                    Kind::Mass,
                    tub.mass,
                    "tub.mass".to_string(),
                ),
                other => {
                    let hint = closest(other, DESIGN_PARAMETERS)
                        .map(|c| format!(" Did you mean \"{c}\"?"))
                        .unwrap_or_default();
                    return Err(self.err(
                        &pf,
                        format!(
                            "unknown design parameter \"{other}\"; use one of: {}.{hint}",
                            DESIGN_PARAMETERS
                                .iter()
                                .map(|p| format!("\"{p}\""))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            };
            if let Some(prev) = out.iter().find(|v| v.parameter == parameter) {
                return Err(self.err(
                    &pf,
                    format!(
                        "\"{written}\" is already design variable {}; each parameter may be a design variable once",
                        prev.name
                    ),
                ));
            }
            let name = d.name.clone().unwrap_or_else(|| format!("DV{}", i + 1));
            let nf = if d.name.is_some() {
                join(&f, "name")
            } else {
                f.clone()
            };
            self.unique(&name, &mut names, "design variable", &nf)?;
            let unit = kind.si_unit();
            let lf = join(&f, "lower");
            let uf = join(&f, "upper");
            let lower = self.bound(d.lower.as_ref(), 0.5, nominal, kind, &lf)?;
            let upper = self.bound(d.upper.as_ref(), 1.5, nominal, kind, &uf)?;
            let range = format!(
                "design variable {name} needs 0 < lower < nominal < upper; the nominal is {nominal} {unit} ({source})"
            );
            if lower <= 0.0 {
                return Err(self.err(&lf, format!("{range}, got lower = {lower} {unit}")));
            }
            if lower >= nominal {
                return Err(self.err(
                    &lf,
                    format!("{range}, got lower = {lower} {unit}, not below the nominal"),
                ));
            }
            if upper <= nominal {
                return Err(self.err(
                    &uf,
                    format!("{range}, got upper = {upper} {unit}, not above the nominal"),
                ));
            }
            out.push(DesignVariableSpec {
                name,
                parameter,
                nominal,
                lower,
                upper,
            });
        }
        Ok(out)
    }

    /// A design-variable bound: a quantity of `kind`, or a percentage of `nominal`
    /// (`"50 %"`); absent, `default` times nominal.
    fn bound(
        &self,
        q: Option<&Quantity>,
        default: f64,
        nominal: f64,
        kind: Kind,
        field: &str,
    ) -> R<f64> {
        match q {
            None => Ok(default * nominal),
            Some(Quantity::Text(s)) if s.trim_end().ends_with('%') => {
                let r = units::parse(s, Kind::Ratio).map_err(|e| {
                    self.err(
                        field,
                        format!("{e}; write a percentage of the nominal value such as \"50 %\""),
                    )
                })?;
                Ok(self.finite(r, field)? * nominal)
            }
            Some(q) => self.q(q, kind, field).map_err(|e| MachineError {
                message: format!(
                    "{}; or give a percentage of the nominal value, e.g. \"50 %\"",
                    e.message
                ),
                ..e
            }),
        }
    }

    /// `[analyses.design_study]`.
    fn design_study(&self, s: &RawDesignStudy) -> R<DesignStudyAnalysis> {
        let levels = s.levels.unwrap_or(5);
        if levels < 3 {
            return Err(self.err(
                "analyses.design_study.levels",
                format!("needs at least 3 levels (lower, nominal, upper), got {levels}; 5 is the default and the reference study's"),
            ));
        }
        Ok(DesignStudyAnalysis {
            levels,
            half_step_check: s.half_step_check.unwrap_or(true),
        })
    }

    /// `[analyses.doe]`.
    fn doe(&self, d: &RawDoe) -> R<DoeAnalysis> {
        let f = "analyses.doe";
        let design = d
            .design
            .as_deref()
            .map(str::trim)
            .unwrap_or("full_factorial");
        // keys that belong to another design, with the design they belong to
        let foreign = |keys: &[(&str, bool, &str)]| -> R<()> {
            let first = keys
                .iter()
                .filter(|(_, given, _)| *given)
                .min_by_key(|(k, _, _)| self.spans.locate(&join(f, k)).map(|l| (l.line, l.column)));
            match first {
                Some((k, _, owner)) => Err(self.err(
                    &join(f, k),
                    format!("{k} is only used with design = \"{owner}\", not with \"{design}\"; remove it or change the design"),
                )),
                None => Ok(()),
            }
        };
        let levels = ("levels", d.levels.is_some(), "full_factorial");
        let trials = ("trials", d.trials.is_some(), "latin_hypercube");
        let seed = ("seed", d.seed.is_some(), "latin_hypercube");
        let plan = match design {
            "full_factorial" => {
                foreign(&[trials, seed])?;
                let levels = d.levels.unwrap_or(3);
                if levels < 2 {
                    return Err(self.err(
                        &join(f, "levels"),
                        format!("a full factorial needs at least 2 levels per variable, got {levels}; 3 (the default) fits a quadratic surface"),
                    ));
                }
                DoePlan::FullFactorial { levels }
            }
            "latin_hypercube" => {
                foreign(&[levels])?;
                let Some(trials) = d.trials else {
                    return Err(self.err(
                        f,
                        "design = \"latin_hypercube\" needs trials = N (N >= 2, e.g. 20); add it",
                    ));
                };
                if trials < 2 {
                    return Err(self.err(
                        &join(f, "trials"),
                        format!("a Latin hypercube needs at least 2 trials, got {trials}"),
                    ));
                }
                DoePlan::LatinHypercube {
                    trials,
                    seed: d.seed.unwrap_or(1),
                }
            }
            "central_composite" => {
                foreign(&[levels, trials, seed])?;
                DoePlan::CentralComposite
            }
            other => {
                let hint = closest(other, DOE_DESIGNS)
                    .map(|c| format!(" Did you mean \"{c}\"?"))
                    .unwrap_or_default();
                return Err(self.err(
                    &join(f, "design"),
                    format!("unknown design \"{other}\"; use \"full_factorial\" (the default), \"latin_hypercube\" or \"central_composite\".{hint}"),
                ));
            }
        };
        Ok(DoeAnalysis { plan })
    }

    /// `[analyses.optimisation]`.
    fn optimisation(&self, o: &RawOptimisation) -> R<OptimisationAnalysis> {
        let f = "analyses.optimisation";
        let goal_name = o.goal.as_deref().map(str::trim).unwrap_or("weighted_sum");
        let only = |key: &str, given: bool, owner: &str| -> R<()> {
            if given {
                Err(self.err(
                    &join(f, key),
                    format!("{key} is only used with goal = \"{owner}\", not with \"{goal_name}\"; remove it or change the goal"),
                ))
            } else {
                Ok(())
            }
        };
        let goal = match goal_name {
            "weighted_sum" => {
                only("objective", o.objective.is_some(), "constrained")?;
                only("limits", o.limits.is_some(), "constrained")?;
                let weights = match &o.weights {
                    None => [1.0; 4],
                    Some(w) => {
                        let wf = join(f, "weights");
                        if w.len() != 4 {
                            return Err(self.err(
                                &wf,
                                format!("needs 4 weights [w1, w2, w3, w4], one for each of OB1-OB4, got {}", w.len()),
                            ));
                        }
                        let mut out = [0.0; 4];
                        for (k, q) in w.iter().enumerate() {
                            out[k] = self.non_negative(q, Kind::Ratio, &at_index(&wf, k))?;
                        }
                        if out.iter().all(|&x| x == 0.0) {
                            return Err(self.err(
                                &wf,
                                "every weight is zero; give at least one weight > 0 (default [1, 1, 1, 1])",
                            ));
                        }
                        out
                    }
                };
                OptimisationGoal::WeightedSum { weights }
            }
            "constrained" => {
                only("weights", o.weights.is_some(), "weighted_sum")?;
                let Some(obj) = &o.objective else {
                    return Err(self.err(
                        f,
                        "goal = \"constrained\" needs objective = \"ob1\" | \"ob2\" | \"ob3\" | \"ob4\" (the objective minimised); add it",
                    ));
                };
                let of = join(f, "objective");
                let objective = match OBJECTIVES
                    .iter()
                    .position(|k| obj.trim().eq_ignore_ascii_case(k))
                {
                    Some(k) => k,
                    None => {
                        let hint = closest(obj.trim(), &OBJECTIVES)
                            .map(|c| format!(" Did you mean \"{c}\"?"))
                            .unwrap_or_default();
                        return Err(self.err(
                            &of,
                            format!("unknown objective \"{}\"; use \"ob1\" (max Y of the tub barycentre), \"ob2\" (max Z), \"ob3\" (spring force) or \"ob4\" (damper force).{hint}", obj.trim()),
                        ));
                    }
                };
                let Some(l) = &o.limits else {
                    return Err(self.err(
                        f,
                        "goal = \"constrained\" needs limits on the other objectives, e.g. limits = { ob1 = \"8 mm\", ob4 = \"60 N\" }; add it",
                    ));
                };
                let lf = join(f, "limits");
                let mut limits = [None; 4];
                for (k, (q, kind)) in [
                    (&l.ob1, Kind::Length),
                    (&l.ob2, Kind::Length),
                    (&l.ob3, Kind::Force),
                    (&l.ob4, Kind::Force),
                ]
                .into_iter()
                .enumerate()
                {
                    if let Some(q) = q {
                        limits[k] = Some(self.positive(q, kind, &join(&lf, OBJECTIVES[k]))?);
                    }
                }
                if limits.iter().all(Option::is_none) {
                    return Err(self.err(
                        &lf,
                        "no limit given; limit at least one objective other than the minimised one, e.g. { ob1 = \"8 mm\" } (ob1, ob2 lengths; ob3, ob4 forces)",
                    ));
                }
                if limits[objective].is_some() {
                    let name = OBJECTIVES[objective];
                    return Err(self.err(
                        &join(&lf, name),
                        format!("{name} is the objective minimised (objective = \"{name}\"); a limit on it means nothing: remove it and limit the others"),
                    ));
                }
                OptimisationGoal::Constrained { objective, limits }
            }
            other => {
                let hint = closest(other, &["weighted_sum", "constrained"])
                    .map(|c| format!(" Did you mean \"{c}\"?"))
                    .unwrap_or_default();
                return Err(self.err(
                    &join(f, "goal"),
                    format!("unknown goal \"{other}\"; use \"weighted_sum\" (the default) or \"constrained\".{hint}"),
                ));
            }
        };
        let max_evaluations = o.max_evaluations.unwrap_or(60);
        if max_evaluations < 5 {
            return Err(self.err(
                &join(f, "max_evaluations"),
                format!("needs at least 5 evaluations, got {max_evaluations}; 60 is the default"),
            ));
        }
        Ok(OptimisationAnalysis {
            goal,
            max_evaluations,
        })
    }

    fn frf(
        &self,
        f: Option<&RawFrf>,
        springs: &[SpringSpec],
        dampers: &[DamperSpec],
    ) -> R<FrfAnalysis> {
        let band_hz = match f.and_then(|f| f.band.as_ref()) {
            None => (0.01, 20.0),
            Some(b) => {
                let bf = "analyses.frf.band";
                if b.len() != 2 {
                    return Err(
                        self.err(bf, format!("needs [f_min, f_max], got {} values", b.len()))
                    );
                }
                let lo = self.q(&b[0], Kind::Frequency, &at_index(bf, 0))?;
                let hi = self.q(&b[1], Kind::Frequency, &at_index(bf, 1))?;
                if !(lo > 0.0 && lo < hi) {
                    return Err(self.err(
                        bf,
                        format!("needs 0 < f_min < f_max (log-spaced), got [{lo}, {hi}] Hz; the reference band is [0.01, 20] Hz"),
                    ));
                }
                (lo, hi)
            }
        };
        let points = f.and_then(|f| f.points).unwrap_or(2000);
        if points < 2 {
            return Err(self.err(
                "analyses.frf.points",
                format!(
                    "needs at least 2 frequencies, got {points} (1000 or more give smooth curves)"
                ),
            ));
        }
        let sweeps = match f.and_then(|f| f.sweep.as_ref()) {
            None => vec![
                Sweep {
                    parameter: SweepParameter::SpringStiffness,
                    values: vec![5e3, 7.5e3, 10e3],
                },
                Sweep {
                    parameter: SweepParameter::DamperDamping,
                    values: vec![50.0, 150.0, 250.0],
                },
            ],
            Some(list) => list
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let sf = at_index("analyses.frf.sweep", i);
                    let (parameter, kind) = match s.parameter.trim() {
                        "spring.stiffness" => (SweepParameter::SpringStiffness, Kind::Stiffness),
                        "damper.damping" => (SweepParameter::DamperDamping, Kind::Damping),
                        other => {
                            let hint = closest(other, &["spring.stiffness", "damper.damping"])
                                .map(|c| format!(" Did you mean \"{c}\"?"))
                                .unwrap_or_default();
                            return Err(self.err(
                                &join(&sf, "parameter"),
                                format!("unknown sweep parameter \"{other}\"; use \"spring.stiffness\" or \"damper.damping\".{hint}"),
                            ));
                        }
                    };
                    let has = match parameter {
                        SweepParameter::SpringStiffness => !springs.is_empty(),
                        SweepParameter::DamperDamping => !dampers.is_empty(),
                    };
                    if !has {
                        return Err(self.err(
                            &join(&sf, "parameter"),
                            format!("the sweep changes \"{}\" but the machine has no such element", s.parameter.trim()),
                        ));
                    }
                    let vf = join(&sf, "values");
                    if s.values.is_empty() {
                        return Err(self.err(&vf, "the sweep has no values; give at least one, e.g. [\"5 N/mm\", \"7.5 N/mm\", \"10 N/mm\"]"));
                    }
                    let values = s
                        .values
                        .iter()
                        .enumerate()
                        .map(|(k, q)| self.positive(q, kind, &at_index(&vf, k)))
                        .collect::<R<Vec<_>>>()?;
                    Ok(Sweep { parameter, values })
                })
                .collect::<R<Vec<_>>>()?,
        };
        Ok(FrfAnalysis {
            band_hz,
            points,
            spin_gyroscopics: f.and_then(|f| f.spin_gyroscopics).unwrap_or(true),
            sweeps,
        })
    }

    fn transient(&self, t: Option<&RawTransient>) -> R<TransientAnalysis> {
        let get = |q: Option<&Quantity>, kind: Kind, key: &str, default: f64| -> R<f64> {
            match q {
                Some(q) => self.positive(q, kind, &format!("analyses.transient.{key}")),
                None => Ok(default),
            }
        };
        let duration = match t.and_then(|t| t.duration.as_ref()) {
            Some(d) => Some(self.positive(d, Kind::Time, "analyses.transient.duration")?),
            None => None,
        };
        let output_step = get(
            t.and_then(|t| t.output_step.as_ref()),
            Kind::Time,
            "output_step",
            0.01,
        )?;
        if let Some(d) = duration
            && output_step > d
        {
            return Err(self.err(
                "analyses.transient.output_step",
                format!("the output step {output_step} s is longer than the duration {d} s"),
            ));
        }
        Ok(TransientAnalysis {
            duration,
            output_step,
            points_per_period: get(
                t.and_then(|t| t.points_per_period.as_ref()),
                Kind::Ratio,
                "points_per_period",
                25.0,
            )?,
            max_frequency_hz: get(
                t.and_then(|t| t.max_frequency.as_ref()),
                Kind::Frequency,
                "max_frequency",
                20.0,
            )?,
        })
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// A value as written and in SI: `-7500 N/m`, `"-7.5 N/mm" = -7500 N/m`.
fn shown(v: &Quantity, si: f64, unit: &str) -> String {
    match v {
        Quantity::Number(_) => format!("{si} {unit}"),
        Quantity::Text(_) => format!("{v} = {si} {unit}"),
    }
}

/// "a" or "an" before `word`.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// The message for a marker or interface point that does not exist.
fn missing_name(written: &str, name: &str, what: &str, table: &str, names: &[&str]) -> String {
    let list = if names.is_empty() {
        format!("{table} defines none")
    } else {
        format!("the names in {table} are: {}", names.join(", "))
    };
    let hint = closest(name, names)
        .map(|c| {
            format!(
                ". Did you mean \"{}.{c}\"?",
                written.split('.').next().unwrap_or("")
            )
        })
        .unwrap_or_else(|| format!("; add it to {table} or use one of those"));
    format!("\"{written}\": there is no {what} named '{name}'; {list}{hint}")
}

/// The hot-spot search when `[analyses.hot_spots]` is left out: 15 hot spots at least
/// 50 mm apart, the top one verified against a full static solve.
pub(crate) const DEFAULT_HOT_SPOTS: HotSpotsAnalysis = HotSpotsAnalysis {
    count: 15,
    separation: 0.05,
    verify: true,
};

/// The values `analyses.design_variable[].parameter` accepts.
const DESIGN_PARAMETERS: &[&str] = &[
    "spring.stiffness",
    "damper.damping",
    "unbalance.mass",
    "tub.mass",
];

/// The values `analyses.doe.design` accepts.
const DOE_DESIGNS: &[&str] = &["full_factorial", "latin_hypercube", "central_composite"];

/// The objectives, as `analyses.optimisation.objective` and the keys of `limits` name them.
const OBJECTIVES: [&str; 4] = ["ob1", "ob2", "ob3", "ob4"];

/// The first damper with a viscous coefficient > 0 (a viscous damper, or a friction damper
/// with a viscous part): its name and coefficient (N·s/m).
fn first_viscous(dampers: &[DamperSpec]) -> Option<(&str, f64)> {
    dampers.iter().find_map(|d| match d.law {
        DamperLaw::Viscous { damping } => Some((d.name.as_str(), damping)),
        DamperLaw::Friction { damping, .. } if damping > 0.0 => Some((d.name.as_str(), damping)),
        _ => None,
    })
}

/// DV1 = spring stiffness, DV2 = damper damping (the reference study's), each ±50 % of the
/// first element's value; only those the machine has.
pub(crate) fn default_design_variables(
    springs: &[SpringSpec],
    dampers: &[DamperSpec],
) -> Vec<DesignVariableSpec> {
    let mut v = vec![];
    if let Some(s) = springs.first() {
        v.push(DesignVariableSpec {
            name: "DV1".into(),
            parameter: DesignParameter::SpringStiffness,
            nominal: s.stiffness,
            lower: 0.5 * s.stiffness,
            upper: 1.5 * s.stiffness,
        });
    }
    if let Some((_, c)) = first_viscous(dampers) {
        v.push(DesignVariableSpec {
            name: format!("DV{}", v.len() + 1),
            parameter: DesignParameter::DamperDamping,
            nominal: c,
            lower: 0.5 * c,
            upper: 1.5 * c,
        });
    }
    v
}
