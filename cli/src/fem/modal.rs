//! `fem modal MESH`: natural frequencies and mode shapes of a shell mesh.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::fem::sidecar::Si;
use anyhow::{Context, bail};
use clap::Args;
use coupling::units::{Kind, parse};
use fem::constraint::Fix;
use fem::element::{MassKind, Material, PointMass, ShellSection};
use fem::io::msh::read_msh;
use fem::modal::{
    ModalOptions, ModalResult, System, assemble_system_analysed_once, modal_with_system,
};
use fem::model::{ShellModel, ShellModelBuilder, WARPING_LIMIT};

use super::sidecar;
use crate::output::{print_stdout, write_atomic};

/// The model options shared by `fem modal` and `fem reduce`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// The mesh file (MSH 2.2 or 4.1, ASCII or binary, optionally .gz).
    pub mesh: PathBuf,
    /// Support: GROUP (clamp all six DOFs) or GROUP:ux,uy,uz,rx,ry,rz. Repeatable; none = free-free.
    #[arg(long = "fix", value_name = "GROUP[:DOFS]")]
    pub fix: Vec<String>,
    /// Thickness of every element not covered by --section (e.g. 0.7mm).
    #[arg(long, value_name = "T")]
    pub thickness: Option<String>,
    /// Thickness of a group: GROUP=T (repeatable).
    #[arg(long = "section", value_name = "GROUP=T")]
    pub section: Vec<String>,
    /// Young's modulus (e.g. 206GPa).
    #[arg(long, value_name = "E")]
    pub youngs_modulus: Option<String>,
    /// Poisson's ratio.
    #[arg(long, value_name = "NU")]
    pub poisson_ratio: Option<String>,
    /// Density (e.g. 7800kg/m^3).
    #[arg(long, value_name = "RHO")]
    pub density: Option<String>,
    /// Point mass on every node of a group: GROUP=M[,I] (mass, and rotary inertia about each axis).
    #[arg(long = "point-mass", value_name = "GROUP=M[,I]")]
    pub point_mass: Vec<String>,
    /// Lumped instead of consistent mass.
    #[arg(long)]
    pub lumped: bool,
}

/// Options of `fem modal`.
#[derive(Debug, Args)]
pub struct ModalArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Number of elastic modes.
    #[arg(long, default_value_t = 6, conflicts_with = "cutoff")]
    pub modes: usize,
    /// All elastic modes below this frequency instead (e.g. 200Hz); their count is the inertia
    /// at the cutoff, which is also their Sturm check.
    #[arg(long, value_name = "HZ")]
    pub cutoff: Option<String>,
    /// Write the results as JSON.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write the mode shapes for ParaView (.vtu).
    #[arg(long, value_name = "PATH")]
    pub vtu: Option<PathBuf>,
    /// Write K and M as Matrix Market files (with a DOF map) into this folder.
    #[arg(long, value_name = "DIR")]
    pub mtx: Option<PathBuf>,
}

/// What the model was built from, for the report.
pub struct Setup {
    pub model: ShellModel,
    pub fixes: Vec<Fix>,
    pub notes: Vec<String>,
}

/// Read the mesh and build the model from the command line and the sidecar.
pub fn setup(a: &ModelArgs) -> anyhow::Result<Setup> {
    let (mesh, _format) = read_msh(&a.mesh)?;
    let mut notes = Vec::new();
    if !mesh.corner_only.is_empty() {
        notes.push(format!(
            "{} read on their corner nodes: the shell is the flat 3- and 4-node element \
             (Shell63-style), so mid-side and centre nodes get no DOFs",
            mesh.corner_only_description()
        ));
    }
    if !mesh.skipped.is_empty() {
        notes.push(format!(
            "{} skipped: drumvib models shells, lines and points only",
            mesh.skipped_description()
        ));
    }
    let cli_sections = a.thickness.is_some() || !a.section.is_empty();
    let side_path = sidecar::path_for(&a.mesh);
    let side = if !cli_sections && side_path.exists() {
        notes.push(format!(
            "sections, material and supports from {}",
            side_path.display()
        ));
        Some(sidecar::read(&side_path)?)
    } else {
        None
    };

    let mut mat = Material::steel_reference();
    if let Some(m) = side.as_ref().and_then(|s| s.material.as_ref()) {
        if let Some(q) = &m.youngs_modulus {
            mat.youngs_modulus = q.si_in(Kind::Pressure, "material.youngs_modulus")?;
        }
        if let Some(q) = &m.poisson_ratio {
            mat.poisson_ratio = q.si_in(Kind::Ratio, "material.poisson_ratio")?;
        }
        if let Some(q) = &m.density {
            mat.density = q.si_in(Kind::Density, "material.density")?;
        }
    }
    if let Some(e) = &a.youngs_modulus {
        mat.youngs_modulus = parse(e, Kind::Pressure).context("--youngs-modulus")?;
    }
    if let Some(v) = &a.poisson_ratio {
        mat.poisson_ratio = parse(v, Kind::Ratio).context("--poisson-ratio")?;
    }
    if let Some(r) = &a.density {
        mat.density = parse(r, Kind::Density).context("--density")?;
    }

    let mut default_t = 0.7e-3;
    let mut group_t: Vec<(String, f64)> = Vec::new();
    if let Some(s) = &side {
        for (g, q) in &s.sections {
            let t = q.si_in(Kind::Length, &format!("sections.{g}"))?;
            if g == "default" {
                default_t = t;
            } else {
                group_t.push((g.clone(), t));
            }
        }
    }
    if let Some(t) = &a.thickness {
        default_t = parse(t, Kind::Length).context("--thickness")?;
    }
    for s in &a.section {
        let Some((g, t)) = s.split_once('=') else {
            bail!("--section {s}: expected GROUP=THICKNESS, e.g. front=0.8mm");
        };
        group_t.push((
            g.to_string(),
            parse(t, Kind::Length).with_context(|| format!("--section {s}"))?,
        ));
    }
    if side.is_none() && !cli_sections {
        notes.push(format!(
            "no sections given and no {} found: reference steel (E = {} Pa, nu = {}, rho = {} kg/m^3) and {} mm everywhere",
            side_path.display(),
            mat.youngs_modulus,
            mat.poisson_ratio,
            mat.density,
            default_t * 1e3
        ));
    }
    let mut b = ShellModelBuilder::new(mesh, ShellSection::new(default_t, mat));
    for (g, t) in &group_t {
        b = b.section(g, ShellSection::new(*t, mat));
    }
    let mut pms: Vec<(String, f64, f64)> = Vec::new();
    if let Some(s) = &side {
        for p in &s.point_mass {
            let m = p.mass.si_in(Kind::Mass, "point_mass.mass")?;
            let i = match &p.inertia {
                Some(q) => q.si_in(Kind::Inertia, "point_mass.inertia")?,
                None => 0.0,
            };
            pms.push((p.group.clone(), m, i));
        }
    }
    for s in &a.point_mass {
        let Some((g, v)) = s.split_once('=') else {
            bail!(
                "--point-mass {s}: expected GROUP=MASS[,INERTIA], e.g. spring_top_left=1e-6kg,1e-6kg*m^2"
            );
        };
        let (m, i) = match v.split_once(',') {
            Some((m, i)) => (m, Some(i)),
            None => (v, None),
        };
        let m = parse(m, Kind::Mass).with_context(|| format!("--point-mass {s}"))?;
        let i = match i {
            Some(i) => parse(i, Kind::Inertia).with_context(|| format!("--point-mass {s}"))?,
            None => 0.0,
        };
        pms.push((g.to_string(), m, i));
    }
    for (g, m, i) in pms {
        b = b.point_mass(
            &g,
            PointMass::diagonal(m, [i; 3]).with_context(|| format!("point mass on {g}"))?,
        );
    }
    let model = b.build()?;
    let mut fix_specs: Vec<String> = side.as_ref().map(|s| s.fix.clone()).unwrap_or_default();
    if !a.fix.is_empty() {
        fix_specs = a.fix.clone();
    }
    let fixes = fix_specs
        .iter()
        .map(|s| Fix::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    if model.warped.0 > 0 {
        let (tag, w) = model.warped.1.unwrap_or((0, 0.0));
        notes.push(format!(
            "warning: {} quads have a warping factor above {WARPING_LIMIT} (worst: element {tag}, {w:.3}); \
             the rigid-link correction is applied, but refine or flatten them",
            model.warped.0
        ));
    }
    Ok(Setup {
        model,
        fixes,
        notes,
    })
}

pub fn run(a: &ModalArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let s = setup(&a.model)?;
    let read_s = t0.elapsed().as_secs_f64();
    if a.modes == 0 {
        bail!("--modes must be at least 1");
    }
    // (a non-positive cutoff is refused by the analysis)
    let cutoff_hz = match &a.cutoff {
        Some(c) => Some(parse(c, Kind::Frequency).context("--cutoff")?),
        None => None,
    };
    let opts = ModalOptions {
        n_modes: a.modes,
        cutoff_hz,
        mass: if a.model.lumped {
            MassKind::Lumped
        } else {
            MassKind::Consistent
        },
        fixes: s.fixes.clone(),
        ..Default::default()
    };
    // the ordering and symbolic analysis run beside the assembly (they read only the pattern)
    let sys =
        assemble_system_analysed_once(&s.model, &opts.fixes, opts.mass, &opts.eigen.ordering)?;
    if let Some(dir) = &a.mtx {
        export_mtx(&s.model, &sys, dir)?;
    }
    let r = modal_with_system(&s.model, &sys, &opts)?;
    print_stdout(&render(a, &s, &r, opts.cutoff_hz, read_s));
    if let Some(j) = &a.json {
        write_atomic(j, json(&s, &r, opts.cutoff_hz, read_s).as_bytes())?;
        print_stdout(&format!("wrote {}\n", j.display()));
    }
    if let Some(v) = &a.vtu {
        write_vtu(&s.model, &r, v)?;
        print_stdout(&format!("wrote {}\n", v.display()));
    }
    Ok(())
}

fn render(
    a: &ModalArgs,
    s: &Setup,
    r: &ModalResult,
    cutoff_hz: Option<f64>,
    read_s: f64,
) -> String {
    let mut o = String::new();
    let _ = (|| -> std::fmt::Result {
        for n in &s.notes {
            writeln!(o, "note: {n}")?;
        }
        let supports = if s.fixes.is_empty() {
            "free-free".to_string()
        } else {
            s.fixes
                .iter()
                .map(|f| f.group.clone())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let elastic = r.modes.len() - r.n_rigid;
        let wanted = match cutoff_hz {
            Some(f) => format!(
                "{elastic} mode{} below {f} Hz",
                if elastic == 1 { "" } else { "s" }
            ),
            None => format!("{} modes", a.modes),
        };
        writeln!(
            o,
            "{}: {wanted}, supports: {supports}, {} mass",
            a.model.mesh.display(),
            if a.model.lumped {
                "lumped"
            } else {
                "consistent"
            }
        )?;
        if r.n_rigid > 0 {
            writeln!(
                o,
                "rigid-body modes: {} (|f| below {:.2e} Hz)",
                r.n_rigid,
                r.modes[..r.n_rigid]
                    .iter()
                    .map(|m| m.frequency_hz.abs())
                    .fold(0.0, f64::max)
            )?;
        }
        writeln!(
            o,
            "{:>5} {:>14} {:>12} {:>8} {:>8} {:>8}",
            "mode", "frequency Hz", "rel.resid", "meff X", "meff Y", "meff Z"
        )?;
        for (i, m) in r.modes.iter().filter(|m| !m.rigid_body).enumerate() {
            let f = m.effective_mass_fraction;
            writeln!(
                o,
                "{:>5} {:>14.4} {:>12.2e} {:>8.4} {:>8.4} {:>8.4}",
                i + 1,
                m.frequency_hz,
                m.relative_residual,
                f[0],
                f[1],
                f[2]
            )?;
        }
        let info = &r.solution_info;
        if let Some(f) = info.residual_floors.iter().copied().reduce(f64::max) {
            writeln!(
                o,
                "note: some residuals exceed 1e-8 but lie below this model's rounding floor (up to {f:.2e}: √p·ε·‖|K||φ|+|λ||M||φ|‖/‖Kφ‖); they are as accurate as double precision allows"
            )?;
        }
        writeln!(
            o,
            "model: {} nodes, {} shell elements, {} free DOFs, nnz(K) {} (lower), total mass {:.4} kg",
            s.model.mesh.nodes.len(),
            s.model.elements.len(),
            r.n_free,
            r.nnz_k,
            r.total_mass
        )?;
        writeln!(
            o,
            "solver: block Lanczos, {} factorisations, {} solves, nnz(L) {}, {:.2e} flop per factorisation ({:.1} GFLOP/s), Sturm count {} below {:.4e} rad^2/s^2 (checked)",
            info.factorizations,
            info.solves,
            info.nnz_l,
            info.factor_flops,
            factor_rate_gflops(r),
            info.sturm_count,
            info.sturm_shift
        )?;
        let t = &r.timing;
        writeln!(
            o,
            "time: read+build {:.3} s, pattern {:.3} s then assembly {:.3} s, ordering {:.3} s beside them ({:.3} s wall), factorisation {:.3} s, Lanczos {:.3} s, total {:.3} s",
            read_s,
            t.pattern_s,
            t.assembly_s,
            t.symbolic_s,
            t.pattern_s + t.assembly_wall_s,
            t.factorization_s,
            t.lanczos_s,
            read_s + t.total_s
        )
    })();
    o
}

/// Flop rate of the numeric factorisations: flops per factorisation × their number over their
/// total time, in GFLOP/s (compare with the dense matrix-multiply rate that
/// `cargo run --release -p fem --example gemm_rate` prints for this machine).
fn factor_rate_gflops(r: &ModalResult) -> f64 {
    let info = &r.solution_info;
    if r.timing.factorization_s > 0.0 {
        info.factorizations as f64 * info.factor_flops / r.timing.factorization_s * 1e-9
    } else {
        0.0
    }
}

fn json(s: &Setup, r: &ModalResult, cutoff_hz: Option<f64>, read_s: f64) -> String {
    let elastic: Vec<&fem::modal::Mode> = r.modes.iter().filter(|m| !m.rigid_body).collect();
    let info = &r.solution_info;
    let v = serde_json::json!({
        "frequencies_hz": elastic.iter().map(|m| m.frequency_hz).collect::<Vec<_>>(),
        "rigid_body_modes": r.n_rigid,
        "cutoff_hz": cutoff_hz,
        "modes": elastic,
        "rigid_modes": r.modes.iter().filter(|m| m.rigid_body).collect::<Vec<_>>(),
        "model": {
            "nodes": s.model.mesh.nodes.len(),
            "elements": s.model.elements.len(),
            "dofs": r.n_free,
            "nnz_k": r.nnz_k,
            "total_mass_kg": r.total_mass,
            "supports": s.fixes.iter().map(|f| f.group.clone()).collect::<Vec<_>>(),
        },
        "solver": {
            "factorizations": info.factorizations,
            "solves": info.solves,
            "matvecs": info.matvecs,
            "restarts": info.restarts,
            "nnz_l": info.nnz_l,
            "factor_flops": info.factor_flops,
            "factor_gflop_per_s": factor_rate_gflops(r),
            "sturm_count": info.sturm_count,
            "sturm_shift": info.sturm_shift,
            "residual_floors": info.residual_floors,
            "shifts": info.shifts,
        },
        "timing_s": {
            "read_and_build": read_s,
            "pattern": r.timing.pattern_s,
            "assembly": r.timing.assembly_s,
            "ordering": r.timing.symbolic_s,
            "assembly_and_ordering_wall": r.timing.assembly_wall_s,
            "factorization": r.timing.factorization_s,
            "lanczos": r.timing.lanczos_s,
            "total": read_s + r.timing.total_s,
        },
        "notes": s.notes,
    });
    serde_json::to_string_pretty(&v).expect("serialisable")
}

fn write_vtu(model: &ShellModel, r: &ModalResult, path: &Path) -> anyhow::Result<()> {
    use fem::io::vtk::{Field, write_vtu};
    let nn = model.mesh.nodes.len();
    let mut names = Vec::new();
    let mut data = Vec::new();
    let mut k = 0;
    for (j, m) in r.modes.iter().enumerate() {
        let name = if m.rigid_body {
            format!("rigid_{}", j + 1)
        } else {
            k += 1;
            format!("mode_{k} ({:.3} Hz)", m.frequency_hz)
        };
        let v: Vec<[f64; 3]> = (0..nn)
            .map(|n| [0, 1, 2].map(|c| r.shapes[(6 * n + c, j)]))
            .collect();
        names.push(name);
        data.push(v);
    }
    let thickness: Vec<f64> = model
        .elements
        .iter()
        .map(|e| e.section().thickness)
        .collect();
    let mut fields: Vec<Field<'_>> = names
        .iter()
        .zip(&data)
        .map(|(n, v)| Field::PointVector(n, v))
        .collect();
    fields.push(Field::CellScalar("thickness_m", &thickness));
    let mut buf = Vec::new();
    write_vtu(&model.mesh, &fields, &mut buf).context("cannot write the VTU data")?;
    write_atomic(path, &buf)
}

fn export_mtx(model: &ShellModel, sys: &System, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (name, a) in [("K.mtx", sys.k()), ("M.mtx", sys.m())] {
        let mut buf = Vec::new();
        fem::io::mtx::write_symmetric_lower(
            a,
            &format!(
                "drumvib {name}: lower triangle of the free DOFs; see dofs.csv for the DOF of each row"
            ),
            &mut buf,
        )?;
        write_atomic(&dir.join(name), &buf)?;
    }
    let mut csv = String::from("row,node_tag,dof\n");
    for i in 0..sys.assembler.n() {
        let (tag, d) = sys.assembler.describe(model, i);
        let _ = writeln!(csv, "{},{tag},{d}", i + 1);
    }
    write_atomic(&dir.join("dofs.csv"), csv.as_bytes())?;
    print_stdout(&format!(
        "wrote {0}/K.mtx, {0}/M.mtx, {0}/dofs.csv\n",
        dir.display()
    ));
    Ok(())
}
