//! The cabinet as the multibody model sees it: a Craig–Bampton reduced body (reduced here
//! from the machine's mesh, or read from a `fem reduce` file), cached by content hash, and
//! its [`multibody::FlexibleBody`] view (interface rows, diagonal modal matrices).

use std::path::{Path, PathBuf};
use std::time::Instant;

use fem::element::{MassKind, ShellSection};
use fem::model::ShellModelBuilder;
use fem::reduce::{InterfaceLocation, InterfacePoint, MeshSource, ReduceOptions, ReducedBody};
use multibody::FlexibleBody;
use multibody::nalgebra::{DMatrix, Vector3};

use crate::error::{Error, Result};
use crate::machine::{CabinetSource, Machine, MachineError, MeshCabinet};

/// The reduced cabinet with the interface points of the machine, in the machine's order.
#[derive(Debug, Clone)]
pub struct CabinetBody {
    /// The reduced body.
    pub body: ReducedBody,
    /// For each `[[cabinet.interface]]` of the machine, its index in `body.interface`.
    pub interface_index: Vec<usize>,
    /// Where the body came from.
    pub provenance: Provenance,
}

/// How the reduced body was obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum Provenance {
    /// Reduced in this run (seconds), and stored in the cache file if there is one.
    Reduced {
        /// Wall time of the reduction (s).
        seconds: f64,
        /// Cache file written.
        cached_to: Option<PathBuf>,
    },
    /// Read from the cache.
    Cache {
        /// The cache file.
        path: PathBuf,
    },
    /// Read from a `reduced_body` file.
    File {
        /// The file.
        path: PathBuf,
    },
}

fn machine_error(m: &Machine, field: &str, message: String) -> Error {
    Error::Machine(MachineError {
        file: m.path.clone(),
        location: m.locate(field),
        field: Some(field.to_string()),
        message,
    })
}

/// The cache key of a reduction: FNV-1a over the mesh bytes and every input of the
/// reduction (material, sections, point masses, supports, interface points, modes, damping,
/// mass kind, stress modes), the body file format version and this crate's version.
pub fn cache_key(m: &MeshCabinet, machine: &Machine, mesh_bytes: &[u8]) -> u64 {
    let inputs = format!(
        "{}|{}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{}|{}|{:?}",
        env!("CARGO_PKG_VERSION"),
        fem::reduce::FORMAT_VERSION,
        m.material,
        m.default_thickness,
        m.sections,
        m.point_masses,
        m.ground,
        m.modes,
        m.damping,
        m.lumped_mass,
        m.stress_modes,
        machine
            .cabinet
            .interface
            .iter()
            .map(|i| (&i.name, &i.location, &i.mass))
            .collect::<Vec<_>>(),
    );
    let mut bytes = fem::reduce::fnv1a64(mesh_bytes).to_le_bytes().to_vec();
    bytes.extend_from_slice(inputs.as_bytes());
    fem::reduce::fnv1a64(&bytes)
}

/// Check that every group the machine names exists in the mesh, naming the field and
/// line otherwise.
fn check_groups(machine: &Machine, m: &MeshCabinet, mesh: &fem::mesh::Mesh) -> Result<()> {
    let known = || {
        let mut names: Vec<String> = mesh.groups.iter().map(|g| g.label()).collect();
        names.sort_unstable();
        names.join(", ")
    };
    let missing = |field: String, group: &str| {
        machine_error(
            machine,
            &field,
            format!(
                "the mesh {} has no group '{group}' (its groups: {})",
                m.mesh.display(),
                known()
            ),
        )
    };
    for (g, _) in &m.sections {
        if mesh.group(g).is_err() {
            return Err(missing(format!("cabinet.sections.{g}"), g));
        }
    }
    for (k, (g, _)) in m.point_masses.iter().enumerate() {
        if mesh.group(g).is_err() {
            return Err(missing(format!("cabinet.point_mass[{k}].group"), g));
        }
    }
    for (k, f) in m.ground.iter().enumerate() {
        if mesh.group(&f.group).is_err() {
            return Err(missing(format!("cabinet.ground[{k}]"), &f.group));
        }
    }
    for (k, i) in machine.cabinet.interface.iter().enumerate() {
        if let Some(InterfaceLocation::Node { group }) = &i.location {
            match mesh.group(group) {
                Err(_) => return Err(missing(format!("cabinet.interface[{k}].group"), group)),
                Ok(g) if g.nodes.len() != 1 => {
                    return Err(machine_error(
                        machine,
                        &format!("cabinet.interface[{k}].group"),
                        format!(
                            "group '{group}' has {} nodes; an interface point needs a point \
                             group of exactly one node (or give `position` and `radius` for a \
                             rigid spider)",
                            g.nodes.len()
                        ),
                    ));
                }
                Ok(_) => {}
            }
        }
    }
    Ok(())
}

/// The shell model of a mesh cabinet and its interface points, groups checked.
///
/// # Errors
/// Mesh errors, missing groups (naming field and line), model errors.
pub fn shell_model(
    machine: &Machine,
    m: &MeshCabinet,
    mesh_bytes: &[u8],
) -> Result<(fem::model::ShellModel, Vec<InterfacePoint>)> {
    let file = m.mesh.display().to_string();
    let (mesh, _) = fem::io::msh::parse_msh(mesh_bytes, &file)?;
    check_groups(machine, m, &mesh)?;
    let mut b = ShellModelBuilder::new(mesh, ShellSection::new(m.default_thickness, m.material));
    for (g, t) in &m.sections {
        b = b.section(g, ShellSection::new(*t, m.material));
    }
    for (g, pm) in &m.point_masses {
        b = b.point_mass(g, *pm);
    }
    let model = b.build()?;
    let interface = machine
        .cabinet
        .interface
        .iter()
        .enumerate()
        .map(|(k, i)| {
            let location = i.location.clone().ok_or_else(|| {
                machine_error(
                    machine,
                    &format!("cabinet.interface[{k}]"),
                    "an interface point of a mesh cabinet needs `group` or `position`".into(),
                )
            })?;
            Ok(InterfacePoint {
                name: i.name.clone(),
                location,
                mass: i.mass,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((model, interface))
}

/// Reduce the mesh cabinet (no cache).
fn reduce_mesh(machine: &Machine, m: &MeshCabinet, mesh_bytes: &[u8]) -> Result<ReducedBody> {
    let file = m.mesh.display().to_string();
    let (model, interface) = shell_model(machine, m, mesh_bytes)?;
    let opts = ReduceOptions {
        interface,
        ground: m.ground.clone(),
        modes: m.modes,
        damping: m.damping.clone(),
        mass: if m.lumped_mass {
            MassKind::Lumped
        } else {
            MassKind::Consistent
        },
        stress_modes: m.stress_modes,
        ..Default::default()
    };
    let (body, _info) =
        fem::reduce::reduce(&model, &opts, MeshSource::from_bytes(&file, mesh_bytes))?;
    Ok(body)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: "cannot read",
        source,
    })
}

/// Write `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |action, source| Error::Io {
        path: path.to_path_buf(),
        action,
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| io("cannot create the folder of", e))?;
    }
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| io("cannot write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io("cannot rename into place", e)
    })
}

/// The machine's reduced cabinet: from its `reduced_body` file, from the cache (`cache`
/// folder, file `<key>.dvb`), or reduced now (and then cached).
///
/// # Errors
/// Missing groups or interface points (naming the field and line), mesh, model, reduction
/// and body-file errors.
pub fn prepare(machine: &Machine, cache: Option<&Path>) -> Result<CabinetBody> {
    let (body, provenance) = match &machine.cabinet.source {
        CabinetSource::Reduced { path } => {
            let bytes = read(path)?;
            let body = ReducedBody::from_bytes(&bytes).map_err(|source| Error::Body {
                path: path.clone(),
                source,
            })?;
            (body, Provenance::File { path: path.clone() })
        }
        CabinetSource::Mesh(m) => {
            let mesh_bytes = read(&m.mesh)?;
            let key = cache_key(m, machine, &mesh_bytes);
            let file = cache.map(|c| c.join(format!("{key:016x}.dvb")));
            let cached = file.as_ref().and_then(|f| {
                let bytes = std::fs::read(f).ok()?;
                ReducedBody::from_bytes_with_mesh(&bytes, &mesh_bytes).ok()
            });
            match (cached, file) {
                (Some(body), Some(path)) => (body, Provenance::Cache { path }),
                (_, file) => {
                    let t = Instant::now();
                    let body = reduce_mesh(machine, m, &mesh_bytes)?;
                    let seconds = t.elapsed().as_secs_f64();
                    // a cache that cannot be written costs time next run, not this result
                    let cached_to = file.filter(|f| write_atomic(f, &body.to_bytes()).is_ok());
                    (body, Provenance::Reduced { seconds, cached_to })
                }
            }
        }
    };
    let interface_index = machine
        .cabinet
        .interface
        .iter()
        .enumerate()
        .map(|(k, i)| {
            body.interface
                .iter()
                .position(|b| b.name == i.name)
                .ok_or_else(|| {
                    let names: Vec<&str> = body.interface.iter().map(|b| b.name.as_str()).collect();
                    machine_error(
                        machine,
                        &format!("cabinet.interface[{k}].name"),
                        format!(
                            "the reduced body has no interface point '{}' (it has: {})",
                            i.name,
                            names.join(", ")
                        ),
                    )
                })
        })
        .collect::<Result<Vec<_>>>()?;
    let rigid = body.modes.iter().filter(|m| m.rigid_body).count();
    if rigid > 0 && !machine.cabinet.rigid {
        return Err(machine_error(
            machine,
            "cabinet.ground",
            format!(
                "the reduced cabinet has {rigid} rigid-body modes: it must stand on the floor \
                 (give `ground = [\"feet\"]` or the group of its supports)"
            ),
        ));
    }
    Ok(CabinetBody {
        body,
        interface_index,
        provenance,
    })
}

impl CabinetBody {
    /// Undeformed position of the machine's interface point `i` (m).
    pub fn position(&self, i: usize) -> Vector3<f64> {
        let p = self.body.interface[self.interface_index[i]].position;
        Vector3::new(p[0], p[1], p[2])
    }

    /// Natural frequencies of the retained shapes (Hz).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.body.modes.iter().map(|m| m.frequency_hz).collect()
    }
}

/// The flexible-body view: unit modal mass, `K = diag(ω²)`, `C = diag(2 ζ ω)` (the body is
/// orthonormalised, so its modal matrices are diagonal to round-off; the exact diagonal keeps
/// the multibody solver on its O(n) path).
impl FlexibleBody for CabinetBody {
    fn n_modes(&self) -> usize {
        self.body.n_modes()
    }
    fn modal_mass(&self) -> DMatrix<f64> {
        let n = self.n_modes();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                self.body.modal_mass[i * n + i]
            } else {
                0.0
            }
        })
    }
    fn modal_stiffness(&self) -> DMatrix<f64> {
        let n = self.n_modes();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                self.body.modes[i].eigenvalue.max(0.0)
            } else {
                0.0
            }
        })
    }
    fn modal_damping(&self) -> DMatrix<f64> {
        let n = self.n_modes();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                let m = &self.body.modes[i];
                2.0 * m.damping_ratio
                    * m.eigenvalue.max(0.0).sqrt()
                    * self.body.modal_mass[i * n + i]
            } else {
                0.0
            }
        })
    }
    fn n_interfaces(&self) -> usize {
        self.interface_index.len()
    }
    fn interface_position(&self, i: usize) -> Vector3<f64> {
        self.position(i)
    }
    fn interface_modes(&self, i: usize) -> DMatrix<f64> {
        let p = self.interface_index[i];
        let n = self.n_modes();
        DMatrix::from_fn(6, n, |r, c| self.body.interface_row(p, r)[c])
    }
}
