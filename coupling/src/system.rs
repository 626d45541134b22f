//! The rigid–flexible washing machine as a [`multibody::Model`]: the tub (a rigid body
//! carrying the driven drum and its unbalance), the springs, dampers and bushings between
//! tub markers, cabinet interface points and the ground, and the cabinet either flexible
//! (its reduced body, standing on the floor) or rigid (its interface points fixed).

use multibody::nalgebra::Vector3;
use multibody::{
    Bushing, Channel, Damper, Dof, DrumBuilder, ElementHandle, FlexHandle, FrictionDamper, Marker,
    MarkerHandle, Model, RigidBodyBuilder, SpeedProfile, Spring, Unbalance, diag6,
};

use crate::cabinet::CabinetBody;
use crate::error::{Error, Result, mb};
use crate::machine::{DamperLaw, Endpoint, Machine, MachineError, SpringLengthSpec};

/// Values that override the machine file's for one evaluation (sweeps, design studies).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Design {
    /// Stiffness of every spring (N/m).
    pub spring_stiffness: Option<f64>,
    /// Viscous coefficient of every damper (N·s/m).
    pub damper_damping: Option<f64>,
    /// Mass of every unbalance (kg).
    pub unbalance_mass: Option<f64>,
    /// Mass of the tub (kg); its inertia is scaled by the same factor.
    pub tub_mass: Option<f64>,
}

impl Design {
    /// The design with `parameter` set to `value`.
    pub fn with(mut self, parameter: crate::machine::DesignParameter, value: f64) -> Self {
        use crate::machine::DesignParameter as P;
        match parameter {
            P::SpringStiffness => self.spring_stiffness = Some(value),
            P::DamperDamping => self.damper_damping = Some(value),
            P::UnbalanceMass => self.unbalance_mass = Some(value),
            P::TubMass => self.tub_mass = Some(value),
        }
        self
    }
}

/// How the cabinet enters the model.
#[derive(Debug, Clone, Copy)]
pub enum CabinetModel<'a> {
    /// Flexible: the reduced body's modal coordinates join the state.
    Flexible(&'a CabinetBody),
    /// Rigid and fixed: interface points at these positions (m), in the machine's order.
    Rigid(&'a [Vector3<f64>]),
}

/// A named force element of the system.
#[derive(Debug, Clone)]
pub struct NamedElement {
    /// Name from the machine file.
    pub name: String,
    /// Handle in the model.
    pub handle: ElementHandle,
}

/// The assembled system and the handles the analyses need.
#[derive(Debug)]
pub struct MachineSystem {
    /// The multibody model.
    pub model: Model,
    /// Marker at the tub's centre of mass (the "barycentre" of the reference study).
    pub barycentre: MarkerHandle,
    /// Springs in file order.
    pub springs: Vec<NamedElement>,
    /// Dampers in file order.
    pub dampers: Vec<NamedElement>,
    /// Bushings in file order.
    pub bushings: Vec<NamedElement>,
    /// The flexible cabinet, if flexible.
    pub cabinet: Option<FlexHandle>,
    /// DOFs of the tub (6) and of the cabinet (modal).
    pub n_dofs: usize,
}

/// The output channels every analysis reports: the tub barycentre Y and Z displacement,
/// then the force of each spring and each damper.
#[derive(Debug, Clone)]
pub struct Channels {
    /// Names (`tub_y`, `tub_z`, `<spring>`, `<damper>`).
    pub names: Vec<String>,
    /// Units (`m`, `N`).
    pub units: Vec<&'static str>,
    /// The channels.
    pub channels: Vec<Channel>,
    /// Index range of the spring forces.
    pub springs: std::ops::Range<usize>,
    /// Index range of the damper forces.
    pub dampers: std::ops::Range<usize>,
}

impl MachineSystem {
    /// The standard channels.
    pub fn channels(&self) -> Channels {
        let mut names = vec!["tub_y".to_string(), "tub_z".to_string()];
        let mut units = vec!["m", "m"];
        let mut channels = vec![
            Channel::marker(self.barycentre, Dof::Uy),
            Channel::marker(self.barycentre, Dof::Uz),
        ];
        let s0 = names.len();
        for e in &self.springs {
            names.push(e.name.clone());
            units.push("N");
            channels.push(Channel::force(e.handle));
        }
        let d0 = names.len();
        for e in &self.dampers {
            names.push(e.name.clone());
            units.push("N");
            channels.push(Channel::force(e.handle));
        }
        Channels {
            springs: s0..d0,
            dampers: d0..names.len(),
            names,
            units,
            channels,
        }
    }
}

/// The speed profile of the drum.
///
/// # Errors
/// A profile the multibody crate refuses, reported at `drum.speed_profile`.
pub fn speed_profile(machine: &Machine) -> Result<SpeedProfile> {
    let rpm: Vec<(f64, f64)> = machine
        .drum
        .profile
        .iter()
        .map(|&(t, w)| (t, w / multibody::RPM))
        .collect();
    SpeedProfile::from_rpm(&rpm, machine.drum.interpolation).map_err(|e| {
        Error::Machine(MachineError {
            file: machine.path.clone(),
            location: machine.locate("drum.speed_profile"),
            field: Some("drum.speed_profile".into()),
            message: e.to_string(),
        })
    })
}

/// Build the system of `machine` with the cabinet `cabinet`, the drum following `profile`,
/// and the overrides of `design`.
///
/// # Errors
/// Multibody refusals (a non-positive inertia, unknown handles), reported with their
/// context.
pub fn build(
    machine: &Machine,
    cabinet: CabinetModel<'_>,
    profile: SpeedProfile,
    design: &Design,
) -> Result<MachineSystem> {
    let mut model = Model::new();
    model.gravity = Vector3::new(0.0, -machine.gravity, 0.0);
    let t = &machine.tub;
    let com = t.centre_of_mass;
    let mass = design.tub_mass.unwrap_or(t.mass);
    let tub = model
        .insert_body(
            RigidBodyBuilder::new(mass)
                .inertia(t.inertia * (mass / t.mass))
                .position(com)
                .build(),
        )
        .map_err(mb("tub"))?;
    let d = &machine.drum;
    let mut drum = DrumBuilder::new(tub, profile)
        .center(d.centre - com)
        .axis(d.axis)
        .mass(d.mass)
        .inertia(d.axial_inertia, d.transverse_inertia);
    for u in &d.unbalance {
        drum = drum.unbalance(
            Unbalance::new(design.unbalance_mass.unwrap_or(u.mass), u.radius)
                .axial(u.axial)
                .phase(u.phase),
        );
    }
    model.insert_drum(drum.build()).map_err(mb("drum"))?;
    let flex = match cabinet {
        CabinetModel::Flexible(c) => Some(model.insert_flexible(c).map_err(mb("cabinet"))?),
        CabinetModel::Rigid(_) => None,
    };
    let marker = |model: &mut Model, e: &Endpoint| -> Result<MarkerHandle> {
        let m = match e {
            Endpoint::Tub(name) => {
                let p = t
                    .markers
                    .iter()
                    .find(|m| &m.name == name)
                    .expect("tub markers are checked when the file is read");
                Marker::body(tub, p.position - com)
            }
            Endpoint::Cabinet(name) => {
                let i = machine
                    .cabinet
                    .interface
                    .iter()
                    .position(|c| &c.name == name)
                    .expect("cabinet interface names are checked when the file is read");
                match (cabinet, flex) {
                    (CabinetModel::Flexible(_), Some(f)) => Marker::flexible(f, i),
                    (CabinetModel::Rigid(p), _) => Marker::ground(p[i]),
                    (CabinetModel::Flexible(_), None) => unreachable!("flexible body inserted"),
                }
            }
            Endpoint::Ground(p) => Marker::ground(*p),
        };
        model.insert_marker(m).map_err(mb("marker"))
    };
    let mut springs = vec![];
    for s in &machine.springs {
        let (i, j) = (marker(&mut model, &s.from)?, marker(&mut model, &s.to)?);
        let k = design.spring_stiffness.unwrap_or(s.stiffness);
        let spring = match s.length {
            SpringLengthSpec::FreeLength(l) => Spring::new(i, j, k).free_length(l),
            SpringLengthSpec::Preload(p) => Spring::new(i, j, k).preload(p),
        };
        let handle = model.insert_element(spring).map_err(mb("spring"))?;
        springs.push(NamedElement {
            name: s.name.clone(),
            handle,
        });
    }
    let mut dampers = vec![];
    for s in &machine.dampers {
        let (i, j) = (marker(&mut model, &s.from)?, marker(&mut model, &s.to)?);
        let handle = match s.law {
            DamperLaw::Viscous { damping } => {
                model.insert_element(Damper::new(i, j, design.damper_damping.unwrap_or(damping)))
            }
            DamperLaw::Friction {
                friction,
                velocity_scale,
                damping,
            } => model.insert_element(
                FrictionDamper::new(i, j, friction, velocity_scale)
                    .viscous(design.damper_damping.unwrap_or(damping)),
            ),
        }
        .map_err(mb("damper"))?;
        dampers.push(NamedElement {
            name: s.name.clone(),
            handle,
        });
    }
    let mut bushings = vec![];
    for s in &machine.bushings {
        let (i, j) = (marker(&mut model, &s.from)?, marker(&mut model, &s.to)?);
        let handle = model
            .insert_element(
                Bushing::new(i, j)
                    .stiffness(diag6(s.stiffness))
                    .damping(diag6(s.damping)),
            )
            .map_err(mb("bushing"))?;
        bushings.push(NamedElement {
            name: s.name.clone(),
            handle,
        });
    }
    let barycentre = model
        .insert_marker(Marker::body(tub, Vector3::zeros()))
        .map_err(mb("marker"))?;
    let n_dofs = model.n_dofs();
    Ok(MachineSystem {
        model,
        barycentre,
        springs,
        dampers,
        bushings,
        cabinet: flex,
        n_dofs,
    })
}
