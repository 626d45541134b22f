//! The validated machine: every value resolved to SI, every name checked against the file
//! itself (mesh groups are checked later, when the mesh is read, with [`Machine::locate`]
//! giving the line of the offending field).

use std::path::PathBuf;

use fem::constraint::Fix;
use fem::element::{Material, PointMass};
use fem::reduce::{Damping, InterfaceLocation, ModeSelection};
use multibody::Interpolation;
use nalgebra::{Matrix3, Vector3};

use super::location::{Location, Spans};

/// A machine, as `machine.toml` describes it, resolved to SI.
#[derive(Debug, Clone)]
pub struct Machine {
    /// The machine file (relative paths inside it are resolved against its folder).
    pub path: PathBuf,
    /// `name`: a label for reports (default: the file stem).
    pub name: String,
    /// `gravity`: acceleration of gravity along −Y (m/s², e.g. `"9.81 m/s^2"`, default
    /// 9.80665).
    pub gravity: f64,
    /// `[cabinet]`.
    pub cabinet: Cabinet,
    /// `[tub]`.
    pub tub: Tub,
    /// `[drum]`.
    pub drum: DrumSpec,
    /// `[[spring]]`.
    pub springs: Vec<SpringSpec>,
    /// `[[damper]]`.
    pub dampers: Vec<DamperSpec>,
    /// `[[bushing]]` (e.g. the door gasket); may be empty.
    pub bushings: Vec<BushingSpec>,
    /// `[analyses]`.
    pub analyses: Analyses,
    /// Where every key and value of the file is, for messages after parsing.
    pub spans: Spans,
}

impl Machine {
    /// Line and column of a dotted field path (`"cabinet.sections.front"`,
    /// `"spring[1].stiffness"`), or of its nearest existing parent.
    pub fn locate(&self, field: &str) -> Option<Location> {
        self.spans.locate(field)
    }
}

/// The cabinet: where its flexible body comes from and its interface points.
#[derive(Debug, Clone)]
pub struct Cabinet {
    /// Mesh to reduce, or a reduced body file.
    pub source: CabinetSource,
    /// `[[cabinet.interface]]`: the points where springs, dampers and bushings attach.
    /// For a [`CabinetSource::Reduced`] body these name interface points of the file
    /// (location `None` is allowed there: the body's own).
    pub interface: Vec<InterfaceSpec>,
    /// `cabinet.rigid = true`: treat the cabinet as rigid and fixed to the floor (the
    /// interface points become ground points at their undeformed positions).
    pub rigid: bool,
}

/// Where the cabinet's reduced body comes from.
#[derive(Debug, Clone)]
pub enum CabinetSource {
    /// `cabinet.mesh = "..."`: reduce a Gmsh mesh (cached by content hash).
    Mesh(MeshCabinet),
    /// `cabinet.reduced_body = "..."`: a file written by `fem reduce`.
    Reduced {
        /// Resolved path.
        path: PathBuf,
    },
}

/// A cabinet given as a mesh, with everything its reduction needs.
#[derive(Debug, Clone)]
pub struct MeshCabinet {
    /// Resolved mesh path.
    pub mesh: PathBuf,
    /// `[cabinet.material]` (default: the reference study's steel).
    pub material: Material,
    /// `cabinet.sections.default` (m; default 0.7 mm, as `fem modal` without a sidecar).
    pub default_thickness: f64,
    /// `[cabinet.sections]`: thickness (m) per physical group, in file order.
    pub sections: Vec<(String, f64)>,
    /// `[[cabinet.point_mass]]`: Mass21 points on every node of a group (`group`, `mass` > 0,
    /// optional `inertia`: one value for each axis, `[Ixx, Iyy, Izz]` or six components).
    pub point_masses: Vec<(String, PointMass)>,
    /// `cabinet.ground`: supports during the reduction (default `["feet"]`).
    pub ground: Vec<Fix>,
    /// `cabinet.modes` (count) or `cabinet.cutoff` (frequency): fixed-interface modes.
    pub modes: ModeSelection,
    /// `cabinet.damping`: `"adams"` (default) or one ratio for every mode.
    pub damping: Damping,
    /// `cabinet.lumped_mass` (default false).
    pub lumped_mass: bool,
    /// `cabinet.stress_modes` (default true).
    pub stress_modes: bool,
}

/// An interface point of the cabinet.
#[derive(Debug, Clone)]
pub struct InterfaceSpec {
    /// `name` (unique among interface points).
    pub name: String,
    /// `group = "..."` (a point group of one node) or `position = [x, y, z]` with an
    /// optional `radius` (a rigid spider; default 30 mm). `None` only for a reduced body.
    pub location: Option<InterfaceLocation>,
    /// `mass` (kg, > 0) / `inertia` (kg·m², as for point masses): an optional Mass21 point
    /// mass; `inertia` alone is refused.
    pub mass: Option<PointMass>,
}

/// The tub: one rigid body carrying the drum, with named markers.
#[derive(Debug, Clone)]
pub struct Tub {
    /// `mass` (kg), > 0: tub, counterweights, motor; not the drum.
    pub mass: f64,
    /// `centre_of_mass` (m, global, as assembled).
    pub centre_of_mass: Vector3<f64>,
    /// `inertia` about the centre of mass in global axes (kg·m²): `[Ixx, Iyy, Izz]` or
    /// `[Ixx, Iyy, Izz, Ixy, Iyz, Izx]`; symmetric positive definite.
    pub inertia: Matrix3<f64>,
    /// `[tub.markers]`: name → position (m, global, as assembled).
    pub markers: Vec<NamedPoint>,
}

/// A named point.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPoint {
    /// Name.
    pub name: String,
    /// Position (m, global).
    pub position: Vector3<f64>,
}

/// The drum and its speed profile.
#[derive(Debug, Clone)]
pub struct DrumSpec {
    /// `centre` (m, global): a point on the axis, where the drum's mass sits.
    pub centre: Vector3<f64>,
    /// `axis` (unit vector, global; default X).
    pub axis: Vector3<f64>,
    /// `mass` (kg) of the drum (it turns; the unbalance comes on top).
    pub mass: f64,
    /// `axial_inertia` (kg·m²) about the axis.
    pub axial_inertia: f64,
    /// `transverse_inertia` (kg·m²) about a transverse axis through `centre`.
    pub transverse_inertia: f64,
    /// `speed_profile`: (time s, speed rad/s) points, time strictly increasing, from `[[t,
    /// "rpm"], ...]` pairs or `{ time = [...], speed = [...] }`.
    pub profile: Vec<(f64, f64)>,
    /// `interpolation`: `"linear"` or `"cubic"` (monotone cubic, default).
    pub interpolation: Interpolation,
    /// `[[drum.unbalance]]`. Absent: the reference study's 0.3 kg at 235 mm (axial 0, phase
    /// 0); `unbalance = []` in `[drum]` for none.
    pub unbalance: Vec<UnbalanceSpec>,
}

/// A point unbalance mass on the drum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnbalanceSpec {
    /// `mass` (kg), > 0.
    pub mass: f64,
    /// `radius` (m) from the axis, > 0.
    pub radius: f64,
    /// `axial` position along the axis from the drum centre (m, default 0).
    pub axial: f64,
    /// `phase` (rad, default 0).
    pub phase: f64,
}

/// One end of a force element.
#[derive(Debug, Clone, PartialEq)]
pub enum Endpoint {
    /// `"tub.NAME"`: a tub marker.
    Tub(String),
    /// `"cabinet.NAME"`: a cabinet interface point.
    Cabinet(String),
    /// `"ground"` with the element's position `at`, or `[x, y, z]`.
    Ground(Vector3<f64>),
}

/// How a spring's unloaded length is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpringLengthSpec {
    /// `free_length` (m).
    FreeLength(f64),
    /// `preload` (N) at the assembled length (tension positive).
    Preload(f64),
}

/// A suspension spring (`[[spring]]`).
#[derive(Debug, Clone)]
pub struct SpringSpec {
    /// `name` (default `spring_1`, ... in file order).
    pub name: String,
    /// `from`, `to`.
    pub from: Endpoint,
    /// Other end.
    pub to: Endpoint,
    /// `stiffness` (N/m), > 0.
    pub stiffness: f64,
    /// `free_length` or `preload` (exactly one; default preload 0).
    pub length: SpringLengthSpec,
}

/// A damper's law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DamperLaw {
    /// `type = "viscous"`, `damping` (N·s/m), > 0.
    Viscous {
        /// Coefficient (N·s/m).
        damping: f64,
    },
    /// `type = "friction"`: smoothed Coulomb `friction` (N, > 0) with `velocity_scale` (m/s,
    /// default 2 mm/s) plus an optional viscous part `damping` (N·s/m, default 0).
    Friction {
        /// Coulomb force (N).
        friction: f64,
        /// Smoothing velocity (m/s).
        velocity_scale: f64,
        /// Viscous part (N·s/m).
        damping: f64,
    },
}

/// A damper (`[[damper]]`).
#[derive(Debug, Clone)]
pub struct DamperSpec {
    /// `name` (default `damper_1`, ...).
    pub name: String,
    /// `from`.
    pub from: Endpoint,
    /// `to`.
    pub to: Endpoint,
    /// Law.
    pub law: DamperLaw,
}

/// A 6-DOF bushing (`[[bushing]]`), e.g. the door gasket.
#[derive(Debug, Clone)]
pub struct BushingSpec {
    /// `name` (default `bushing_1`, ...).
    pub name: String,
    /// `from`.
    pub from: Endpoint,
    /// `to`.
    pub to: Endpoint,
    /// `stiffness` (each >= 0, not all zero): translational (N/m) x, y, z then rotational (N·m/rad) x, y, z, global axes.
    pub stiffness: [f64; 6],
    /// `damping` (each >= 0, default all 0): translational (N·s/m) then rotational
    /// (N·m·s/rad).
    pub damping: [f64; 6],
}

/// What to run (`[analyses]`); an absent table means its default, `enabled = false` skips it.
#[derive(Debug, Clone)]
pub struct Analyses {
    /// `[analyses.modes]`: coupled system modes.
    pub modes: Option<ModesAnalysis>,
    /// `[analyses.frf]`: frequency response with sweeps.
    pub frf: Option<FrfAnalysis>,
    /// `[analyses.transient]`: the spin-up.
    pub transient: Option<TransientAnalysis>,
    /// `analyses.rigid_comparison` (default true): FRF and transient again with the
    /// cabinet rigid.
    pub rigid_comparison: bool,
    /// `analyses.shapes = true|false`: VTK of the cabinet's retained shapes (default true).
    pub shapes_vtk: bool,
    /// `[analyses.hot_spots]`: durability hot spots over the spin-up (default on when the
    /// body has stress modes and the transient runs).
    pub hot_spots: Option<HotSpotsAnalysis>,
    /// `[[analyses.design_variable]]`: the design variables of the studies (default DV1 =
    /// spring stiffness, DV2 = damper damping, each ±50 % of nominal).
    pub design_variables: Vec<DesignVariableSpec>,
    /// `[analyses.design_study]`: one-at-a-time study with sensitivities (default off; run
    /// it with the table or `--only design_study`).
    pub design_study: Option<DesignStudyAnalysis>,
    /// `[analyses.doe]`: design of experiments with response surfaces (default off).
    pub doe: Option<DoeAnalysis>,
    /// `[analyses.optimisation]`: optimisation on the true model (default off).
    pub optimisation: Option<OptimisationAnalysis>,
}

/// Hot-spot search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HotSpotsAnalysis {
    /// `count` (default 15).
    pub count: usize,
    /// `separation` (m, default 50 mm): minimum distance between hot spots.
    pub separation: f64,
    /// `verify` (default true): check the top hot spot against a full finite-element static
    /// solve for the interface loads at its peak instant.
    pub verify: bool,
}

/// What a design variable changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignParameter {
    /// `"spring.stiffness"`: every spring (N/m).
    SpringStiffness,
    /// `"damper.damping"`: every damper's viscous coefficient (N·s/m).
    DamperDamping,
    /// `"unbalance.mass"`: every unbalance mass (kg).
    UnbalanceMass,
    /// `"tub.mass"`: the tub's mass (kg; inertia scaled with it).
    TubMass,
}

/// A design variable (`[[analyses.design_variable]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignVariableSpec {
    /// `name` (default `DV1`, `DV2`, ...).
    pub name: String,
    /// `parameter`.
    pub parameter: DesignParameter,
    /// The machine's own value (SI): the first spring's stiffness, etc.
    pub nominal: f64,
    /// `lower` (default 50 % of nominal; a value with a unit or a percentage of nominal).
    pub lower: f64,
    /// `upper` (default 150 % of nominal).
    pub upper: f64,
}

/// One-at-a-time design study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignStudyAnalysis {
    /// `levels` (default 5, odd so that the nominal is one of them when the range is
    /// symmetric).
    pub levels: usize,
    /// `half_step_check` (default true): central differences at half the step with their
    /// Richardson error.
    pub half_step_check: bool,
}

/// A DOE plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DoePlan {
    /// `design = "full_factorial"`, `levels` per variable (default 3).
    FullFactorial {
        /// Levels per variable.
        levels: usize,
    },
    /// `design = "latin_hypercube"`, `trials`, `seed` (default 1).
    LatinHypercube {
        /// Trials.
        trials: usize,
        /// Seed.
        seed: u64,
    },
    /// `design = "central_composite"` (face-centred).
    CentralComposite,
}

/// Design of experiments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoeAnalysis {
    /// The plan (default full factorial 3 levels).
    pub plan: DoePlan,
}

/// What the optimiser minimises.
#[derive(Debug, Clone, PartialEq)]
pub enum OptimisationGoal {
    /// `goal = "weighted_sum"`, `weights = [w1, w2, w3, w4]` (default all 1) on OB1–OB4
    /// each divided by its nominal value.
    WeightedSum {
        /// Weights of OB1–OB4.
        weights: [f64; 4],
    },
    /// `goal = "constrained"`, `objective = "ob3"`, `limits = { ob1 = "8 mm", ... }`:
    /// minimise one objective with upper limits on others (SI values).
    Constrained {
        /// Index 0–3 of the objective minimised.
        objective: usize,
        /// Upper limits of OB1–OB4 (`None`: free).
        limits: [Option<f64>; 4],
    },
}

/// Optimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimisationAnalysis {
    /// `goal` (default weighted sum, all weights 1).
    pub goal: OptimisationGoal,
    /// `max_evaluations` (default 60).
    pub max_evaluations: usize,
}

/// System modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModesAnalysis {
    /// `max_frequency` (Hz): report modes up to here (default 200 Hz).
    pub max_frequency_hz: f64,
}

/// Frequency response.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfAnalysis {
    /// `band = [f_min, f_max]` (Hz, default [0.01, 20]).
    pub band_hz: (f64, f64),
    /// `points` (default 2000, at least 1000 recommended), log-spaced.
    pub points: usize,
    /// `spin_gyroscopics` (default true): the drum's spin gyroscopic terms at each frequency.
    pub spin_gyroscopics: bool,
    /// `[[analyses.frf.sweep]]` (default: spring stiffness 5, 7.5, 10 N/mm and damper
    /// damping 0.05, 0.15, 0.25 N/(mm/s); `sweep = []` in `[analyses.frf]` for none).
    pub sweeps: Vec<Sweep>,
}

/// A parameter sweep: every spring (or damper) gets each value in turn.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// `parameter = "spring.stiffness"` or `"damper.damping"`.
    pub parameter: SweepParameter,
    /// `values` (SI).
    pub values: Vec<f64>,
}

/// What a sweep changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepParameter {
    /// The stiffness of every spring (N/m).
    SpringStiffness,
    /// The viscous coefficient of every damper (N·s/m).
    DamperDamping,
}

/// The spin-up transient.
#[derive(Debug, Clone, PartialEq)]
pub struct TransientAnalysis {
    /// `duration` (s; default: the end of the speed profile).
    pub duration: Option<f64>,
    /// `output_step` (s, default 0.01).
    pub output_step: f64,
    /// `points_per_period` of the highest retained frequency of interest (default 25).
    pub points_per_period: f64,
    /// `max_frequency` (Hz): step chosen to resolve up to here (default 20 Hz: the top of
    /// the band of interest and the excitation at 1200 rpm).
    pub max_frequency_hz: f64,
}
