//! `fem reduce MESH ...` writes a Craig–Bampton reduced flexible body; `fem inspect FILE`
//! summarises one.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use coupling::units::{Kind, parse};
use fem::element::{MassKind, PointMass};
use fem::reduce::{
    Damping, InterfacePoint, MeshSource, ModeSelection, ReduceOptions, ReducedBody, reduce,
};

use super::modal::{ModelArgs, setup};
use crate::output::{print_stdout, write_atomic};

/// Options of `fem reduce`.
#[derive(Debug, Args)]
pub struct ReduceArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// An interface point at the single node of a point group (repeatable).
    #[arg(long = "interface", value_name = "GROUP")]
    pub interface: Vec<String>,
    /// An interface point joined by a rigid spider to every shell node within RADIUS:
    /// NAME=X,Y,Z[@RADIUS] (coordinates and radius may carry units; default radius 30 mm).
    #[arg(long = "interface-point", value_name = "NAME=X,Y,Z[@RADIUS]")]
    pub interface_point: Vec<String>,
    /// Mass21 point mass on every interface point: M[,I] (the reference study: 1e-6,1e-6).
    #[arg(long, value_name = "M[,I]")]
    pub interface_mass: Option<String>,
    /// Fixed-interface normal modes to keep.
    #[arg(long, default_value_t = 20, conflicts_with = "cutoff")]
    pub modes: usize,
    /// Keep all fixed-interface modes below this frequency instead (e.g. 500Hz).
    #[arg(long, value_name = "HZ")]
    pub cutoff: Option<String>,
    /// One modal damping ratio for every mode (default: the ADAMS rule 1 % < 100 Hz, 10 % < 1 kHz, 100 % above).
    #[arg(long, value_name = "RATIO")]
    pub damping: Option<String>,
    /// Skip the stress modes (smaller file, no hot spots later).
    #[arg(long)]
    pub no_stress_modes: bool,
    /// The reduced body file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the retained shapes for ParaView (.vtu).
    #[arg(long, value_name = "PATH")]
    pub vtu: Option<PathBuf>,
}

fn parse_point(s: &str) -> anyhow::Result<InterfacePoint> {
    let Some((name, rest)) = s.split_once('=') else {
        bail!("--interface-point {s}: expected NAME=X,Y,Z[@RADIUS], e.g. hook=0,0.81,-0.29@25mm");
    };
    let (xyz, radius) = match rest.split_once('@') {
        Some((a, r)) => (
            a,
            parse(r, Kind::Length).with_context(|| format!("--interface-point {s}: radius"))?,
        ),
        None => (rest, 0.03),
    };
    let c: Vec<&str> = xyz.split(',').collect();
    if c.len() != 3 {
        bail!("--interface-point {s}: expected three coordinates X,Y,Z");
    }
    let mut p = [0.0; 3];
    for (k, v) in c.iter().enumerate() {
        p[k] = parse(v, Kind::Length)
            .with_context(|| format!("--interface-point {s}: coordinate {}", k + 1))?;
    }
    Ok(InterfacePoint::spider(name, p, radius))
}

pub fn run(a: &ReduceArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let s = setup(&a.model)?;
    let mesh_bytes = std::fs::read(&a.model.mesh)
        .with_context(|| format!("cannot read {}", a.model.mesh.display()))?;
    let mut interface: Vec<InterfacePoint> = a
        .interface
        .iter()
        .map(|g| InterfacePoint::node(g))
        .collect();
    for p in &a.interface_point {
        interface.push(parse_point(p)?);
    }
    if interface.is_empty() {
        bail!(
            "no interface point: name point groups with --interface GROUP or points with --interface-point NAME=X,Y,Z"
        );
    }
    if let Some(mi) = &a.interface_mass {
        let (m, i) = match mi.split_once(',') {
            Some((m, i)) => (m, Some(i)),
            None => (mi.as_str(), None),
        };
        let m = parse(m, Kind::Mass).context("--interface-mass")?;
        let i = i
            .map(|i| parse(i, Kind::Inertia))
            .transpose()
            .context("--interface-mass")?
            .unwrap_or(0.0);
        let pm = PointMass::diagonal(m, [i; 3]).context("--interface-mass")?;
        interface = interface.into_iter().map(|p| p.with_mass(pm)).collect();
    }
    let modes = match &a.cutoff {
        Some(c) => ModeSelection::Cutoff(parse(c, Kind::Frequency).context("--cutoff")?),
        None => ModeSelection::Count(a.modes),
    };
    let damping = match &a.damping {
        Some(d) => Damping::Ratio(parse(d, Kind::Ratio).context("--damping")?),
        None => Damping::Adams,
    };
    if s.fixes.is_empty() {
        print_stdout("note: no --fix: the body is reduced free (its rigid-body modes are kept)\n");
    }
    let opts = ReduceOptions {
        interface,
        ground: s.fixes.clone(),
        modes,
        damping,
        mass: if a.model.lumped {
            MassKind::Lumped
        } else {
            MassKind::Consistent
        },
        stress_modes: !a.no_stress_modes,
        ..Default::default()
    };
    let source = MeshSource::from_bytes(&a.model.mesh.display().to_string(), &mesh_bytes);
    let (body, info) = reduce(&s.model, &opts, source)?;
    body.save(&a.out)
        .with_context(|| format!("cannot write {}", a.out.display()))?;
    let mut o = String::new();
    for n in &s.notes {
        let _ = writeln!(o, "note: {n}");
    }
    let _ = writeln!(
        o,
        "reduced {} ({} DOFs: {} interior, {} boundary) to {} modes ({} fixed-interface) in {:.2} s \
         (system {:.2} s, Craig-Bampton {:.2} s of which Lanczos {:.2} s, recovery {:.2} s)",
        a.model.mesh.display(),
        info.n_dofs,
        info.n_interior,
        info.n_boundary,
        body.n_modes(),
        info.n_fixed_modes,
        t0.elapsed().as_secs_f64(),
        info.system_s,
        info.craig_bampton_s,
        info.eigen_s,
        info.recovery_s
    );
    o.push_str(&summary(&body, &a.out));
    print_stdout(&o);
    if let Some(v) = &a.vtu {
        write_shapes_vtu(&s.model, &body, v)?;
        print_stdout(&format!("wrote {}\n", v.display()));
    }
    Ok(())
}

fn write_shapes_vtu(
    model: &fem::model::ShellModel,
    body: &ReducedBody,
    path: &Path,
) -> anyhow::Result<()> {
    use fem::io::vtk::{Field, write_vtu};
    let nn = model.mesh.nodes.len();
    let nm = body.n_modes();
    if body.node_tags.len() != nn || body.shapes.len() != 3 * nn * nm {
        bail!("the body's shapes do not match the mesh ({} nodes)", nn);
    }
    let names: Vec<String> = body
        .modes
        .iter()
        .enumerate()
        .map(|(j, m)| format!("mode_{} ({:.3} Hz)", j + 1, m.frequency_hz))
        .collect();
    let data: Vec<Vec<[f64; 3]>> = (0..nm)
        .map(|j| {
            (0..nn)
                .map(|n| [0, 1, 2].map(|c| f64::from(body.shapes[(j * nn + n) * 3 + c])))
                .collect()
        })
        .collect();
    let fields: Vec<Field<'_>> = names
        .iter()
        .zip(&data)
        .map(|(n, v)| Field::PointVector(n, v))
        .collect();
    let mut buf = Vec::new();
    write_vtu(&model.mesh, &fields, &mut buf)?;
    write_atomic(path, &buf)
}

/// The summary printed by `fem inspect` and after `fem reduce`.
fn summary(b: &ReducedBody, path: &Path) -> String {
    let mut o = String::new();
    let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let _ = writeln!(
        o,
        "{}: reduced flexible body, {:.1} MB, from mesh {} (hash {:016x})",
        path.display(),
        size as f64 / 1e6,
        b.mesh.file,
        b.mesh.hash
    );
    let mp = &b.mass_properties;
    let _ = writeln!(
        o,
        "mass {:.4} kg, centre of mass ({:.4}, {:.4}, {:.4}) m, ground: {}",
        mp.mass,
        mp.centre_of_mass[0],
        mp.centre_of_mass[1],
        mp.centre_of_mass[2],
        if b.options.ground.is_empty() {
            "none".to_string()
        } else {
            b.options.ground.join(", ")
        }
    );
    let _ = writeln!(o, "interface points:");
    for p in &b.interface {
        let _ = writeln!(
            o,
            "  {:<22} ({:.4}, {:.4}, {:.4}) m  {}",
            p.name,
            p.position[0],
            p.position[1],
            p.position[2],
            match p.node_tag {
                Some(t) => format!("node {t}"),
                None => format!("spider to {} nodes", p.n_spider_nodes),
            }
        );
    }
    let _ = writeln!(o, "{:>5} {:>14} {:>9}", "mode", "frequency Hz", "damping");
    for (j, m) in b.modes.iter().enumerate() {
        let _ = writeln!(
            o,
            "{:>5} {:>14.4} {:>8.2}%{}",
            j + 1,
            m.frequency_hz,
            100.0 * m.damping_ratio,
            if m.rigid_body { "  rigid" } else { "" }
        );
    }
    let _ = writeln!(
        o,
        "stress modes: {}",
        if b.stress_modes.is_some() {
            "yes"
        } else {
            "no"
        }
    );
    o
}

/// `fem inspect FILE [--json PATH]`.
pub fn inspect(file: &Path, json: Option<&Path>) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let b = ReducedBody::load(file)?;
    let load_s = t0.elapsed().as_secs_f64();
    print_stdout(&format!("{}loaded in {load_s:.3} s\n", summary(&b, file)));
    if let Some(j) = json {
        let v = serde_json::json!({
            "file": file.display().to_string(),
            "mesh": b.mesh,
            "mass_properties": b.mass_properties,
            "interface": b.interface,
            "modes": b.modes,
            "fixed_interface_hz": b.fixed_interface_hz,
            "stress_modes": b.stress_modes.is_some(),
            "options": b.options,
            "load_s": load_s,
        });
        write_atomic(j, serde_json::to_string_pretty(&v)?.as_bytes())?;
        print_stdout(&format!("wrote {}\n", j.display()));
    }
    Ok(())
}
