//! `couple run`: every analysis the machine file asks for, then the reports, written into
//! the output folder as a whole.

use std::path::{Path, PathBuf};
use std::time::Instant;

use multibody::nalgebra::Vector3;
use serde_json::{Value, json};

use crate::analysis::equilibrium;
use crate::analysis::frf::{self, FrfResult, Peak};
use crate::analysis::hotspots::{self, HotSpotOptions, HotSpots, StressCheck};
use crate::analysis::modes::{SystemMode, system_modes};
use crate::analysis::studies;
use crate::analysis::transient::{self, Objectives, TransientResult};
use crate::cabinet::{self, CabinetBody, Provenance};
use crate::error::{Error, Result};
use crate::machine::{
    CabinetSource, DesignStudyAnalysis, DesignVariableSpec, DoeAnalysis, DoePlan, HotSpotsAnalysis,
    OptimisationAnalysis, OptimisationGoal,
};
use crate::machine::{
    FrfAnalysis, Machine, MachineError, Sweep, SweepParameter, TransientAnalysis,
};
use crate::report::{Cell, OutputDir, Table, figures};
use crate::study::{DesignStudy, DoeResult, Evaluation, OptimumReport, QuadraticSurface};
use crate::system::{CabinetModel, Design, build};
use fem::reduce::InterfaceLocation;

/// An analysis that `--only` can select.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Analysis {
    /// Coupled system modes.
    Modes,
    /// Frequency response with sweeps.
    Frf,
    /// Spin-up transient.
    Transient,
    /// Frequency response and transient again with the cabinet rigid.
    Rigid,
    /// VTK of the cabinet's retained shapes.
    Shapes,
    /// Durability hot spots over the spin-up.
    HotSpots,
    /// One-at-a-time design study with sensitivities.
    DesignStudy,
    /// Design of experiments with response surfaces.
    Doe,
    /// Optimisation on the true model, with the Pareto set.
    Optimisation,
}

impl Analysis {
    /// All analyses, in run order.
    pub const ALL: [Analysis; 9] = [
        Analysis::Modes,
        Analysis::Frf,
        Analysis::Transient,
        Analysis::Rigid,
        Analysis::Shapes,
        Analysis::HotSpots,
        Analysis::DesignStudy,
        Analysis::Doe,
        Analysis::Optimisation,
    ];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Analysis::Modes => "modes",
            Analysis::Frf => "frf",
            Analysis::Transient => "transient",
            Analysis::Rigid => "rigid",
            Analysis::Shapes => "shapes",
            Analysis::HotSpots => "hot_spots",
            Analysis::DesignStudy => "design_study",
            Analysis::Doe => "doe",
            Analysis::Optimisation => "optimisation",
        }
    }

    /// Parse a name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == s)
    }
}

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Run only these analyses (the file's own selection otherwise).
    pub only: Option<Vec<Analysis>>,
    /// Folder of cached reductions (`None`: always reduce).
    pub cache: Option<PathBuf>,
}

/// Progress of a run, shown by the command line.
pub trait Progress: Sync {
    /// A stage starts; `determinate` if [`Progress::set`] will report fractions.
    fn begin(&self, stage: &str, determinate: bool);
    /// Fraction done of the current stage (0–1).
    fn set(&self, fraction: f64);
    /// The stage ended after `seconds`.
    fn end(&self, stage: &str, seconds: f64);
}

/// A progress sink that shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Progress for Quiet {
    fn begin(&self, _: &str, _: bool) {}
    fn set(&self, _: f64) {}
    fn end(&self, _: &str, _: f64) {}
}

/// Everything a run computed.
#[derive(Debug)]
pub struct Results {
    /// The cabinet (absent for a rigid-only machine without a body).
    pub cabinet: Option<CabinetBody>,
    /// The cabinet's mesh (bytes and parsed), when it is found and matches the body.
    pub mesh: Option<(Vec<u8>, fem::mesh::Mesh)>,
    /// Interface positions (m), machine order.
    pub interface_positions: Vec<Vector3<f64>>,
    /// Coupled system modes.
    pub modes: Option<Vec<SystemMode>>,
    /// Frequency responses.
    pub frf: Option<FrfResult>,
    /// Spin-up.
    pub transient: Option<TransientResult>,
    /// Rigid-cabinet frequency response (nominal) and spin-up.
    pub rigid: Option<(Option<FrfResult>, Option<TransientResult>)>,
    /// Hot spots, and the check of the highest against the full model.
    pub hot_spots: Option<(HotSpots, Option<StressCheck>)>,
    /// Design variables of the studies.
    pub design_variables: Vec<DesignVariableSpec>,
    /// One-at-a-time design study.
    pub design_study: Option<DesignStudy>,
    /// DOE and its response surfaces.
    pub doe: Option<(DoeResult, Option<Vec<QuadraticSurface>>)>,
    /// Optimisation, and the Pareto set over every evaluated design.
    pub optimum: Option<OptimumReport>,
    /// Non-dominated designs over every evaluated point (design study, DOE, optimiser).
    pub pareto: Option<(Vec<Evaluation>, Vec<Evaluation>)>,
    /// Wall times per stage (s).
    pub timing: Vec<(String, f64)>,
    /// Notes for the report (linearisation used, skipped outputs).
    pub notes: Vec<String>,
}

/// What a run wrote.
#[derive(Debug)]
pub struct RunReport {
    /// The results.
    pub results: Results,
    /// The output folder.
    pub out: PathBuf,
    /// Files written (names inside `out`).
    pub files: Vec<String>,
    /// The summary written to `summary.json`.
    pub summary: Value,
}

fn wanted(machine: &Machine, opts: &RunOptions, a: Analysis) -> bool {
    let on = match a {
        Analysis::Modes => machine.analyses.modes.is_some(),
        Analysis::Frf => machine.analyses.frf.is_some(),
        Analysis::Transient => machine.analyses.transient.is_some(),
        Analysis::Rigid => machine.analyses.rigid_comparison && !machine.cabinet.rigid,
        Analysis::Shapes => machine.analyses.shapes_vtk,
        Analysis::HotSpots => {
            machine.analyses.hot_spots.is_some() && machine.analyses.transient.is_some()
        }
        Analysis::DesignStudy => machine.analyses.design_study.is_some(),
        Analysis::Doe => machine.analyses.doe.is_some(),
        Analysis::Optimisation => machine.analyses.optimisation.is_some(),
    };
    match &opts.only {
        Some(list) => list.contains(&a),
        None => on,
    }
}

fn stage<T>(
    p: &dyn Progress,
    timing: &mut Vec<(String, f64)>,
    name: &str,
    determinate: bool,
    f: impl FnOnce() -> Result<T>,
) -> Result<T> {
    p.begin(name, determinate);
    let t = Instant::now();
    let r = f();
    let s = t.elapsed().as_secs_f64();
    p.end(name, s);
    timing.push((name.to_string(), s));
    r
}

fn node_positions(machine: &Machine) -> Result<Vec<Vector3<f64>>> {
    // a rigid cabinet without a body: spider positions, or the node of a point group
    let mut mesh = None;
    machine
        .cabinet
        .interface
        .iter()
        .enumerate()
        .map(|(k, i)| match &i.location {
            Some(InterfaceLocation::Spider { position, .. }) => {
                Ok(Vector3::new(position[0], position[1], position[2]))
            }
            Some(InterfaceLocation::Node { group }) => {
                let crate::machine::CabinetSource::Mesh(m) = &machine.cabinet.source else {
                    unreachable!("node interface points belong to a mesh cabinet")
                };
                if mesh.is_none() {
                    mesh = Some(fem::io::msh::read_msh(&m.mesh)?.0);
                }
                let mesh = mesh.as_ref().expect("just read");
                let g = mesh.group(group).map_err(|e| {
                    Error::Machine(MachineError {
                        file: machine.path.clone(),
                        location: machine.locate(&format!("cabinet.interface[{k}].group")),
                        field: Some(format!("cabinet.interface[{k}].group")),
                        message: e.to_string(),
                    })
                })?;
                let p = mesh.nodes[g.nodes[0] as usize];
                Ok(Vector3::new(p.x, p.y, p.z))
            }
            None => Err(Error::Machine(MachineError {
                file: machine.path.clone(),
                location: machine.locate(&format!("cabinet.interface[{k}]")),
                field: Some(format!("cabinet.interface[{k}]")),
                message: "a rigid cabinet needs the interface point's `group` or `position`".into(),
            })),
        })
        .collect()
}

/// The frequency response `--only frf` runs when the file has none: the reference study's
/// band and sweeps.
pub fn default_frf() -> FrfAnalysis {
    FrfAnalysis {
        band_hz: (0.01, 20.0),
        points: 2000,
        spin_gyroscopics: true,
        sweeps: vec![
            Sweep {
                parameter: SweepParameter::SpringStiffness,
                values: vec![5e3, 7.5e3, 10e3],
            },
            Sweep {
                parameter: SweepParameter::DamperDamping,
                values: vec![50.0, 150.0, 250.0],
            },
        ],
    }
}

/// The transient `--only transient` runs when the file has none.
pub fn default_transient() -> TransientAnalysis {
    TransientAnalysis {
        duration: None,
        output_step: 0.01,
        points_per_period: 25.0,
        max_frequency_hz: 20.0,
    }
}

/// Run the analyses of `machine` (no files written).
///
/// # Errors
/// Any failing stage.
pub fn compute(machine: &Machine, opts: &RunOptions, p: &dyn Progress) -> Result<Results> {
    let mut timing = vec![];
    let mut notes = vec![];
    let need_body = !machine.cabinet.rigid
        || matches!(
            machine.cabinet.source,
            crate::machine::CabinetSource::Reduced { .. }
        );
    let cab = if need_body {
        Some(stage(p, &mut timing, "cabinet", false, || {
            cabinet::prepare(machine, opts.cache.as_deref())
        })?)
    } else {
        None
    };
    let mesh = cab.as_ref().and_then(|c| cabinet_mesh(machine, c));
    if cab.is_some() && mesh.is_none() {
        notes.push(
            "the cabinet's mesh is not found, or is not the one the body was reduced from: no \
             shapes VTK and no hot spots"
                .into(),
        );
    }
    let positions = match &cab {
        Some(c) => (0..c.interface_index.len())
            .map(|i| c.position(i))
            .collect(),
        None => node_positions(machine)?,
    };
    let model = match (&cab, machine.cabinet.rigid) {
        (Some(c), false) => CabinetModel::Flexible(c),
        _ => CabinetModel::Rigid(&positions),
    };
    let modes = if wanted(machine, opts, Analysis::Modes) {
        let max_f = machine.analyses.modes.map_or(200.0, |m| m.max_frequency_hz);
        Some(stage(p, &mut timing, "modes", false, || {
            let sys = build(
                machine,
                model,
                multibody::SpeedProfile::constant_rpm(0.0),
                &Design::default(),
            )?;
            let eq = equilibrium(&sys)?;
            system_modes(&sys, &eq, max_f)
        })?)
    } else {
        None
    };
    let frf_opts = machine.analyses.frf.clone().unwrap_or_else(default_frf);
    let frf = if wanted(machine, opts, Analysis::Frf) {
        Some(stage(p, &mut timing, "frequency response", false, || {
            frf::run(machine, model, &frf_opts)
        })?)
    } else {
        None
    };
    if frf.is_some() {
        notes.push(format!(
            "frequency response: linearised about the static equilibrium with the unbalance \
             averaged round its circle; {}",
            if frf_opts.spin_gyroscopics {
                "the drum's gyroscopic matrix ω·G at each excitation frequency (direct solves)"
            } else {
                "no spin gyroscopics (zero-speed linearisation, modal superposition)"
            }
        ));
    }
    let tr_opts = machine
        .analyses
        .transient
        .clone()
        .unwrap_or_else(default_transient);
    let hot = wanted(machine, opts, Analysis::HotSpots)
        && cab
            .as_ref()
            .is_some_and(|c| c.body.stress_modes.is_some() && !machine.cabinet.rigid);
    if wanted(machine, opts, Analysis::HotSpots) && !hot {
        notes.push(
            "hot spots: skipped (they need a flexible cabinet reduced with stress modes)".into(),
        );
    }
    let transient = if wanted(machine, opts, Analysis::Transient) || hot {
        Some(stage(p, &mut timing, "spin-up transient", true, || {
            transient::run(machine, model, &tr_opts, &Design::default(), hot, &|f| {
                p.set(f)
            })
        })?)
    } else {
        None
    };
    let hot_spots = match (&cab, &transient) {
        (Some(c), Some(t)) if hot => {
            let ha = machine.analyses.hot_spots.unwrap_or(HotSpotsAnalysis {
                count: 15,
                separation: 0.05,
                verify: true,
            });
            match &mesh {
                Some((bytes, mesh)) => {
                    let history = t.modal.as_ref().expect("recorded");
                    let dt = history.times[1] - history.times[0];
                    let every = t
                        .times
                        .get(1)
                        .map_or(1, |&d| ((d / dt).round() as usize).max(1));
                    let hs = stage(p, &mut timing, "hot spots", false, || {
                        Ok(hotspots::hot_spots(
                            &c.body,
                            mesh,
                            history,
                            every,
                            &HotSpotOptions {
                                count: ha.count,
                                separation: ha.separation,
                            },
                        ))
                    })?;
                    let check = match (&machine.cabinet.source, hs.spots.first(), ha.verify) {
                        (CabinetSource::Mesh(mc), Some(spot), true) => Some(stage(
                            p,
                            &mut timing,
                            "hot spots: full-model check",
                            false,
                            || hotspots::verify(machine, c, mc, bytes, spot, &tr_opts),
                        )?),
                        _ => None,
                    };
                    Some((hs, check))
                }
                None => None,
            }
        }
        _ => None,
    };
    let rigid = if wanted(machine, opts, Analysis::Rigid) && !machine.cabinet.rigid {
        let rm = CabinetModel::Rigid(&positions);
        let nominal = FrfAnalysis {
            sweeps: vec![],
            ..frf_opts.clone()
        };
        let f = stage(
            p,
            &mut timing,
            "rigid cabinet: frequency response",
            false,
            || frf::run(machine, rm, &nominal),
        )?;
        let t = if transient.is_some() {
            Some(stage(
                p,
                &mut timing,
                "rigid cabinet: spin-up",
                true,
                || {
                    transient::run(machine, rm, &tr_opts, &Design::default(), false, &|f| {
                        p.set(f)
                    })
                },
            )?)
        } else {
            None
        };
        Some((Some(f), t))
    } else {
        None
    };
    let dvs = machine.analyses.design_variables.clone();
    let vars = studies::variables(&dvs);
    let f = |x: &[f64]| studies::objectives(machine, model, &tr_opts, &dvs, x);
    let study_err = |e: Box<crate::study::StudyError<Error>>| match *e {
        crate::study::StudyError::Model { source, .. } => source,
        e => Error::Machine(MachineError {
            file: machine.path.clone(),
            location: machine.locate("analyses"),
            field: Some("analyses".into()),
            message: e.to_string(),
        }),
    };
    let progress = |d: usize, n: usize| p.set(d as f64 / n.max(1) as f64);
    let design_study = if wanted(machine, opts, Analysis::DesignStudy) && !vars.is_empty() {
        let a = machine
            .analyses
            .design_study
            .unwrap_or(DesignStudyAnalysis {
                levels: 5,
                half_step_check: true,
            });
        Some(stage(p, &mut timing, "design study", true, || {
            studies::design_study(&f, &vars, a.levels, a.half_step_check, &progress)
                .map_err(study_err)
        })?)
    } else {
        None
    };
    let run_opt = wanted(machine, opts, Analysis::Optimisation);
    let doe = if (wanted(machine, opts, Analysis::Doe) || run_opt) && !vars.is_empty() {
        let a = machine.analyses.doe.unwrap_or(DoeAnalysis {
            plan: DoePlan::FullFactorial { levels: 3 },
        });
        Some(stage(
            p,
            &mut timing,
            "design of experiments",
            true,
            || studies::doe(&f, &vars, a.plan, &progress).map_err(study_err),
        )?)
    } else {
        None
    };
    let optimum = if run_opt && !vars.is_empty() {
        let a = machine
            .analyses
            .optimisation
            .clone()
            .unwrap_or(OptimisationAnalysis {
                goal: OptimisationGoal::WeightedSum { weights: [1.0; 4] },
                max_evaluations: 60,
            });
        let (d, _) = doe.as_ref().expect("the DOE runs before the optimiser");
        let nominal: Vec<f64> = match &design_study {
            Some(s) => s.nominal.objectives.clone(),
            None => f(&crate::study::nominal_point(&vars))?.to_vec(),
        };
        let goal = studies::goal(&a.goal, &nominal);
        let best = crate::study::best_trial::<Error>(&goal, &d.objectives())
            .map_err(|e| study_err(Box::new(e)))?;
        let start = d.trials[best].values.clone();
        Some(stage(p, &mut timing, "optimisation", true, || {
            studies::optimise(&f, &vars, &goal, &start, a.max_evaluations, &progress)
                .map_err(study_err)
        })?)
    } else {
        None
    };
    let pareto = (design_study.is_some() || doe.is_some() || optimum.is_some()).then(|| {
        let mut all: Vec<Evaluation> = vec![];
        if let Some(s) = &design_study {
            all.extend(s.evaluations.iter().cloned());
        }
        if let Some((d, _)) = &doe {
            all.extend(d.trials.iter().map(|t| Evaluation {
                x: t.values.clone(),
                objectives: t.objectives.clone(),
            }));
        }
        if let Some(o) = &optimum {
            all.extend(o.evaluations.iter().map(|e| e.evaluation.clone()));
        }
        let front = studies::pareto(&all);
        (all, front)
    });
    Ok(Results {
        cabinet: cab,
        mesh,
        interface_positions: positions,
        modes,
        frf,
        transient,
        rigid,
        hot_spots,
        design_variables: dvs,
        design_study,
        doe,
        optimum,
        pareto,
        timing,
        notes,
    })
}

fn objectives_json(o: &Objectives) -> Value {
    json!({
        "ob1_y_m": o.ob1_y_m,
        "ob2_z_m": o.ob2_z_m,
        "ob3_top_force_n": o.ob3_top_force_n,
        "ob4_bottom_force_n": o.ob4_bottom_force_n,
        "time_s": o.time_s,
        "speed_rpm": o.speed_rpm,
    })
}

fn objective_values(o: &Objectives) -> [f64; 4] {
    [
        o.ob1_y_m,
        o.ob2_z_m,
        o.ob3_top_force_n,
        o.ob4_bottom_force_n,
    ]
}

/// Names of OB1–OB4 in tables.
pub const OBJECTIVES: [(&str, &str, &str); 4] = [
    (
        "ob1_y_m",
        "OB1 max Y displacement of the tub barycentre",
        "m",
    ),
    (
        "ob2_z_m",
        "OB2 max Z displacement of the tub barycentre",
        "m",
    ),
    (
        "ob3_top_force_n",
        "OB3 max dynamic spring force (top points)",
        "N",
    ),
    (
        "ob4_bottom_force_n",
        "OB4 max dynamic damper force (bottom points)",
        "N",
    ),
];

fn frf_tables(out: &mut OutputDir, r: &FrfResult, prefix: &str) -> Result<()> {
    // one table per case group: nominal with phases, each sweep with amplitudes
    let nominal = &r.cases[0];
    let mut head = vec!["frequency_hz".to_string()];
    for (n, u) in &r.channels {
        head.push(format!("{n}_{}", u.to_lowercase()));
        head.push(format!("{n}_phase_deg"));
    }
    let mut t = Table::new(head);
    for (i, f) in r.frequencies_hz.iter().enumerate() {
        let mut row = vec![*f];
        for c in 0..r.channels.len() {
            row.push(nominal.amplitude[c][i]);
            row.push(nominal.phase[c][i].to_degrees());
        }
        t.nums(row);
    }
    out.write(&format!("{prefix}frf_nominal.csv"), &t.to_csv())?;
    let mut groups: Vec<&str> = vec![];
    for c in &r.cases[1..] {
        let n = c.case.parameter_name();
        if !groups.contains(&n) {
            groups.push(n);
        }
    }
    for g in groups {
        let cases: Vec<_> = r
            .cases
            .iter()
            .filter(|c| c.case.parameter_name() == g)
            .collect();
        let mut head = vec!["frequency_hz".to_string()];
        for (n, u) in &r.channels {
            for c in &cases {
                head.push(format!("{n}_{} ({})", u.to_lowercase(), c.case.label()));
            }
        }
        let mut t = Table::new(head);
        for (i, f) in r.frequencies_hz.iter().enumerate() {
            let mut row = vec![*f];
            for k in 0..r.channels.len() {
                for c in &cases {
                    row.push(c.amplitude[k][i]);
                }
            }
            t.nums(row);
        }
        out.write(
            &format!("{prefix}frf_sweep_{}.csv", g.replace('.', "_")),
            &t.to_csv(),
        )?;
    }
    let mut t = Table::new([
        "channel",
        "parameter",
        "value",
        "peak_frequency_hz",
        "peak_amplitude",
        "at_band_edge",
        "resonance_hz",
    ]);
    for pk in r.peaks() {
        t.row([
            Cell::Text(&pk.channel),
            Cell::Text(&pk.parameter),
            Cell::Num(pk.value.unwrap_or(f64::NAN)),
            Cell::Num(pk.peak_frequency_hz),
            Cell::Num(pk.peak_amplitude),
            Cell::Text(if pk.at_band_edge { "true" } else { "false" }),
            Cell::Num(pk.resonance_hz.unwrap_or(f64::NAN)),
        ]);
    }
    out.write(&format!("{prefix}frf_peaks.csv"), &t.to_csv())?;
    Ok(())
}

fn transient_table(r: &TransientResult) -> Table {
    let mut head = vec!["time_s".to_string(), "drum_speed_rpm".to_string()];
    for (n, u) in &r.channels {
        head.push(format!("{n}_{}", u.to_lowercase()));
    }
    let mut t = Table::new(head);
    for i in 0..r.times.len() {
        let mut row = vec![r.times[i], r.speed_rpm[i]];
        row.extend(r.values.iter().map(|v| v[i]));
        t.nums(row);
    }
    t
}

fn peaks_json(p: &[Peak]) -> Value {
    serde_json::to_value(p).expect("peaks serialise")
}

/// The cabinet's mesh (bytes, parsed), when it can be found and is the one the body was
/// reduced from.
pub fn cabinet_mesh(machine: &Machine, c: &CabinetBody) -> Option<(Vec<u8>, fem::mesh::Mesh)> {
    let path = match &machine.cabinet.source {
        CabinetSource::Mesh(m) => m.mesh.clone(),
        CabinetSource::Reduced { path } => {
            let f = PathBuf::from(&c.body.mesh.file);
            if f.is_absolute() || f.exists() {
                f
            } else {
                path.parent().unwrap_or(Path::new(".")).join(f)
            }
        }
    };
    let bytes = std::fs::read(&path).ok()?;
    c.body.verify_mesh(&bytes).ok()?;
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, &path.display().to_string()).ok()?;
    Some((bytes, mesh))
}

fn write_shapes(out: &mut OutputDir, c: &CabinetBody, mesh: &fem::mesh::Mesh) -> Result<()> {
    let nn = mesh.nodes.len();
    let nm = c.body.n_modes();
    let names: Vec<String> = c
        .body
        .modes
        .iter()
        .enumerate()
        .map(|(j, m)| format!("mode_{:02}_{:.2}Hz", j + 1, m.frequency_hz))
        .collect();
    let data: Vec<Vec<[f64; 3]>> = (0..nm)
        .map(|j| {
            (0..nn)
                .map(|n| [0, 1, 2].map(|k| f64::from(c.body.shapes[(j * nn + n) * 3 + k])))
                .collect()
        })
        .collect();
    let fields: Vec<fem::io::vtk::Field<'_>> = names
        .iter()
        .zip(&data)
        .map(|(n, v)| fem::io::vtk::Field::PointVector(n, v))
        .collect();
    let mut buf = Vec::new();
    fem::io::vtk::write_vtu(mesh, &fields, &mut buf).map_err(|source| Error::Io {
        path: out.path().join("cabinet_modes.vtu"),
        action: "cannot write",
        source,
    })?;
    out.write("cabinet_modes.vtu", &buf)?;
    let mut t = Table::new(["mode", "frequency_hz", "damping_ratio"]);
    for (j, m) in c.body.modes.iter().enumerate() {
        t.nums([(j + 1) as f64, m.frequency_hz, m.damping_ratio]);
    }
    out.write("cabinet_modes.csv", &t.to_csv())?;
    Ok(())
}

/// Run and write the reports of `machine` into `opts.out`.
///
/// # Errors
/// Any failing stage or write; the output folder is then left as it was.
pub fn run(machine: &Machine, opts: &RunOptions, p: &dyn Progress) -> Result<RunReport> {
    let t0 = Instant::now();
    let mut results = compute(machine, opts, p)?;
    let t_rep = Instant::now();
    let mut out = OutputDir::create(&opts.out)?;
    let mut summary = serde_json::Map::new();
    summary.insert("machine".into(), json!(machine.name));
    summary.insert("file".into(), json!(machine.path.display().to_string()));
    summary.insert("drumvib_version".into(), json!(env!("CARGO_PKG_VERSION")));
    summary.insert("units".into(), json!("SI: m, kg, s, N, Hz, rad"));
    if let Some(c) = &results.cabinet {
        let (source, seconds) = match &c.provenance {
            Provenance::Reduced { seconds, .. } => {
                ("reduced in this run".to_string(), Some(*seconds))
            }
            Provenance::Cache { path } => (format!("cache {}", path.display()), None),
            Provenance::File { path } => (format!("file {}", path.display()), None),
        };
        summary.insert(
            "cabinet".into(),
            json!({
                "body": source,
                "reduction_s": seconds,
                "mesh": c.body.mesh.file,
                "mass_kg": c.body.mass_properties.mass,
                "retained_shapes": c.body.n_modes(),
                "fixed_interface_hz": c.body.fixed_interface_hz,
                "interface": c.body.interface.iter().map(|i| json!({"name": i.name, "position_m": i.position})).collect::<Vec<_>>(),
                "rigid": machine.cabinet.rigid,
            }),
        );
    }
    if let Some(m) = &results.modes {
        summary.insert(
            "system_modes".into(),
            serde_json::to_value(m).expect("modes"),
        );
        let mut t = Table::new([
            "mode",
            "frequency_hz",
            "damped_frequency_hz",
            "damping_ratio",
            "dominant",
            "tub_energy_share",
        ]);
        for (k, md) in m.iter().enumerate() {
            let idx = (k + 1).to_string();
            t.row([
                Cell::Text(&idx),
                Cell::Num(md.frequency_hz),
                Cell::Num(md.damped_frequency_hz),
                Cell::Num(md.damping_ratio),
                Cell::Text(&md.dominant),
                Cell::Num(md.tub_share),
            ]);
        }
        out.write("system_modes.csv", &t.to_csv())?;
    }
    if let Some(f) = &results.frf {
        summary.insert("frf_peaks".into(), peaks_json(&f.peaks()));
        frf_tables(&mut out, f, "")?;
    }
    if let Some(t) = &results.transient {
        summary.insert("objectives".into(), objectives_json(&t.objectives));
        summary.insert(
            "transient".into(),
            json!({
                "duration_s": t.times.last(),
                "output_step_s": t.times.get(1).map(|x| x - t.times[0]),
                "time_step_s": t.step_s,
                "steps": t.stats.steps,
                "newton_iterations": t.stats.newton_iterations,
                "jacobian_updates": t.stats.jacobian_updates,
                "static_values": t.channels.iter().zip(&t.static_values).map(|((n, _), v)| (n.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
            }),
        );
        out.write("transient.csv", &transient_table(t).to_csv())?;
    }
    if let Some((rf, rt)) = &results.rigid {
        let mut r = serde_json::Map::new();
        if let Some(f) = rf {
            r.insert("frf_peaks".into(), peaks_json(&f.peaks()));
            frf_tables(&mut out, f, "rigid_")?;
        }
        if let Some(t) = rt {
            r.insert("objectives".into(), objectives_json(&t.objectives));
            out.write("rigid_transient.csv", &transient_table(t).to_csv())?;
            if let Some(fl) = &results.transient {
                let mut tab = Table::new([
                    "objective",
                    "description",
                    "unit",
                    "flexible",
                    "rigid",
                    "flexible_minus_rigid_percent",
                ]);
                let (a, b) = (
                    objective_values(&fl.objectives),
                    objective_values(&t.objectives),
                );
                let mut diff = serde_json::Map::new();
                for k in 0..4 {
                    let d = 100.0 * (a[k] - b[k]) / b[k];
                    diff.insert(OBJECTIVES[k].0.into(), json!(d));
                    tab.row([
                        Cell::Text(OBJECTIVES[k].0),
                        Cell::Text(OBJECTIVES[k].1),
                        Cell::Text(OBJECTIVES[k].2),
                        Cell::Num(a[k]),
                        Cell::Num(b[k]),
                        Cell::Num(d),
                    ]);
                }
                r.insert("flexible_minus_rigid_percent".into(), Value::Object(diff));
                out.write("rigid_vs_flexible.csv", &tab.to_csv())?;
            }
        }
        summary.insert("rigid_cabinet".into(), Value::Object(r));
    }
    if let Some(t) = &results.transient {
        let mut tab = Table::new([
            "objective",
            "description",
            "unit",
            "value",
            "time_s",
            "speed_rpm",
        ]);
        for (k, (key, description, unit)) in OBJECTIVES.iter().enumerate() {
            tab.row([
                Cell::Text(key),
                Cell::Text(description),
                Cell::Text(unit),
                Cell::Num(objective_values(&t.objectives)[k]),
                Cell::Num(t.objectives.time_s[k]),
                Cell::Num(t.objectives.speed_rpm[k]),
            ]);
        }
        out.write("objectives.csv", &tab.to_csv())?;
    }
    if wanted(machine, opts, Analysis::Shapes)
        && let (Some(c), Some((_, mesh))) = (&results.cabinet, &results.mesh)
    {
        write_shapes(&mut out, c, mesh)?;
    }
    if let Some((hs, check)) = &results.hot_spots {
        crate::report::studies::write_hot_spots(
            &mut out,
            results.mesh.as_ref().map(|m| &m.1),
            hs,
            check.as_ref(),
            &mut summary,
        )?;
    }
    if let Some(s) = &results.design_study {
        crate::report::studies::write_design_study(
            &mut out,
            &results.design_variables,
            s,
            &mut summary,
        )?;
    }
    if let Some((d, surfaces)) = &results.doe {
        crate::report::studies::write_doe(
            &mut out,
            &results.design_variables,
            d,
            surfaces.as_deref(),
            &mut summary,
        )?;
    }
    crate::report::studies::write_optimum(
        &mut out,
        &results.design_variables,
        &results,
        &mut summary,
    )?;
    for (name, svg) in figures::all(machine, &results) {
        out.write(&name, svg.as_bytes())?;
    }
    results
        .timing
        .push(("reports".into(), t_rep.elapsed().as_secs_f64()));
    let mut timing: serde_json::Map<String, Value> = results
        .timing
        .iter()
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    timing.insert("total".into(), json!(t0.elapsed().as_secs_f64()));
    summary.insert("timing_s".into(), Value::Object(timing));
    summary.insert("notes".into(), json!(results.notes));
    let mut files = out.files().to_vec();
    files.push("summary.json".into());
    summary.insert("files".into(), json!(files));
    let summary = Value::Object(summary);
    let text = serde_json::to_string_pretty(&summary).expect("summary serialises");
    out.write("summary.json", text.as_bytes())?;
    let files = out.files().to_vec();
    let path = out.commit()?;
    Ok(RunReport {
        results,
        out: path,
        files,
        summary,
    })
}
