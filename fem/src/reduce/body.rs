//! The reduced flexible body and its file format.
//!
//! File layout (all integers little-endian):
//!
//! ```text
//! offset  size  content
//! 0       8     MAGIC = b"DRUMVRB\0"
//! 8       4     format version (u32), FORMAT_VERSION
//! 12      8     payload length L (u64)
//! 20      L     payload: the ReducedBody, serde + postcard
//! 20+L    8     FNV-1a 64 of the payload (u64)
//! ```
//!
//! The mesh the body came from is recorded by file name and the FNV-1a 64-bit hash of its
//! bytes ([`fnv1a64`]: offset basis 0xcbf29ce484222325, prime 0x100000001b3, per byte
//! `h = (h ^ b) · prime`; Fowler, Noll & Vo). Units are SI (m, kg, s, rad, N, Pa) and stored
//! in the file.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::damping::Damping;
use super::stress_modes::StressModes;
use super::{InterfaceLocation, ModeSelection};

/// Magic bytes at the start of a reduced body file.
pub const MAGIC: [u8; 8] = *b"DRUMVRB\0";
/// Format version written and the only one read.
pub const FORMAT_VERSION: u32 = 1;

/// FNV-1a 64-bit hash of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Errors of reading or writing a reduced body.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BodyError {
    /// The file does not start with [`MAGIC`].
    #[error("not a drumvib reduced body file (magic bytes {found:02x?}, expected {MAGIC:02x?})")]
    BadMagic {
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// The format version is not supported.
    #[error(
        "reduced body format version {found} is not supported (this build reads version {supported}); \
         rebuild the body with `fem reduce`"
    )]
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The file is shorter than its header says.
    #[error("the reduced body file is truncated: {len} bytes, {needed} needed")]
    Truncated {
        /// Bytes present.
        len: usize,
        /// Bytes needed.
        needed: usize,
    },
    /// The payload checksum does not match: the file is corrupted.
    #[error(
        "the reduced body file is corrupted (payload checksum {found:016x}, stored {stored:016x})"
    )]
    Corrupted {
        /// Stored checksum.
        stored: u64,
        /// Checksum of the payload read.
        found: u64,
    },
    /// The payload does not decode.
    #[error("the reduced body payload does not decode: {0}")]
    Decode(String),
    /// The mesh changed since the body was made.
    #[error(
        "mesh '{file}' has changed since the body was reduced (hash {found:016x}, body made from \
         {expected:016x}); reduce the body again"
    )]
    MeshHashMismatch {
        /// Mesh file name recorded in the body.
        file: String,
        /// Hash recorded.
        expected: u64,
        /// Hash of the mesh given.
        found: u64,
    },
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Units of every stored quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// Length unit.
    pub length: String,
    /// Mass unit.
    pub mass: String,
    /// Time unit.
    pub time: String,
    /// Angle unit.
    pub angle: String,
    /// Stress unit.
    pub stress: String,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            length: "m".into(),
            mass: "kg".into(),
            time: "s".into(),
            angle: "rad".into(),
            stress: "Pa".into(),
        }
    }
}

/// The mesh a body came from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshSource {
    /// File name as given.
    pub file: String,
    /// FNV-1a 64 of the file's bytes ([`fnv1a64`]).
    pub hash: u64,
}

impl MeshSource {
    /// From a file name and its bytes.
    pub fn from_bytes(file: &str, bytes: &[u8]) -> Self {
        MeshSource {
            file: file.to_string(),
            hash: fnv1a64(bytes),
        }
    }
}

/// An interface point of the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyInterface {
    /// Name.
    pub name: String,
    /// Position (m).
    pub position: [f64; 3],
    /// How it was defined.
    pub location: InterfaceLocation,
    /// Mesh node tag of a node point.
    pub node_tag: Option<u64>,
    /// Number of shell nodes joined by the spider (0 for a node point).
    pub n_spider_nodes: usize,
    /// Point mass (kg) and its 3×3 inertia (kg·m², row-major), if any.
    pub mass: Option<(f64, [f64; 9])>,
}

/// One retained (orthonormal) mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RetainedMode {
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Modal stiffness ω² (rad²/s²) for unit modal mass.
    pub eigenvalue: f64,
    /// Damping ratio (fraction of critical).
    pub damping_ratio: f64,
    /// Whether it is a rigid-body mode (|ω²| tiny against the spectrum).
    pub rigid_body: bool,
}

/// Mass properties of the full model (shells, model point masses, interface masses).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MassProperties {
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub centre_of_mass: [f64; 3],
    /// Inertia tensor about the centre of mass (kg·m², row-major), rotary inertia included.
    pub inertia: [f64; 9],
}

/// The options the body was made with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyOptions {
    /// Ground supports, as `GROUP` or `GROUP:dofs`.
    pub ground: Vec<String>,
    /// Fixed-interface mode selection.
    pub modes: ModeSelection,
    /// Damping specification.
    pub damping: Damping,
    /// Lumped (true) or consistent mass.
    pub lumped_mass: bool,
}

/// A Craig–Bampton reduced flexible body, orthonormalised as an MNF.
///
/// With `N = 6·n_interface + n_fixed_interface_modes` retained shapes `ψ_j`, the body's motion
/// is `u = Σ_j q_j ψ_j` with modal mass `I` and modal stiffness `diag(ω²)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReducedBody {
    /// Units.
    pub units: Units,
    /// The mesh it came from.
    pub mesh: MeshSource,
    /// Options used.
    pub options: BodyOptions,
    /// Interface points.
    pub interface: Vec<BodyInterface>,
    /// Retained modes, ascending.
    pub modes: Vec<RetainedMode>,
    /// Frequencies (Hz) of the fixed-interface modes used.
    pub fixed_interface_hz: Vec<f64>,
    /// `interface_rows[(6·p + k) · N + j]`: DOF k (ux..rz) of interface point p in shape j.
    pub interface_rows: Vec<f64>,
    /// Modal mass `ψᵀMψ` (N×N, row-major; identity up to round-off).
    pub modal_mass: Vec<f64>,
    /// Modal stiffness `ψᵀKψ` (N×N, row-major; diagonal ω² up to round-off).
    pub modal_stiffness: Vec<f64>,
    /// Craig–Bampton mass `M̂ = TᵀMT` in the coordinates (interface DOFs, fixed-interface
    /// modal coordinates), N×N row-major.
    pub cb_mass: Vec<f64>,
    /// Craig–Bampton stiffness `K̂ = TᵀKT`, N×N row-major.
    pub cb_stiffness: Vec<f64>,
    /// The orthonormalising transformation `Q` (N×N row-major): shape j = `T Q[:, j]`.
    pub cb_to_modal: Vec<f64>,
    /// Mass properties of the full model.
    pub mass_properties: MassProperties,
    /// Mesh node tags, in the order of `shapes`.
    pub node_tags: Vec<u64>,
    /// Translations at every mesh node of each shape: `shapes[(j · nodes + n) · 3 + c]` (m).
    pub shapes: Vec<f32>,
    /// Stress modes, if computed.
    pub stress_modes: Option<StressModes>,
}

impl ReducedBody {
    /// Number of retained shapes N.
    pub fn n_modes(&self) -> usize {
        self.modes.len()
    }

    /// Row `6·p + k` of the interface rows (DOF k of interface point p in every shape).
    pub fn interface_row(&self, p: usize, k: usize) -> &[f64] {
        let n = self.n_modes();
        let r = 6 * p + k;
        &self.interface_rows[r * n..(r + 1) * n]
    }

    /// Serialise to the file format.
    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = postcard::to_allocvec(self).expect("a reduced body always serialises");
        let mut out = Vec::with_capacity(payload.len() + 28);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&fnv1a64(&payload).to_le_bytes());
        out
    }

    /// Read from the file format, checking magic, version, length and checksum.
    ///
    /// # Errors
    /// [`BodyError::BadMagic`], [`BodyError::UnsupportedVersion`], [`BodyError::Truncated`],
    /// [`BodyError::Corrupted`], [`BodyError::Decode`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BodyError> {
        if bytes.len() < 8 || bytes[..8] != MAGIC {
            return Err(BodyError::BadMagic {
                found: bytes[..bytes.len().min(8)].to_vec(),
            });
        }
        if bytes.len() < 20 {
            return Err(BodyError::Truncated {
                len: bytes.len(),
                needed: 20,
            });
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(BodyError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        let needed = usize::try_from(len)
            .ok()
            .and_then(|l| l.checked_add(28))
            .unwrap_or(usize::MAX);
        if bytes.len() < needed {
            return Err(BodyError::Truncated {
                len: bytes.len(),
                needed,
            });
        }
        let payload = &bytes[20..needed - 8];
        let stored = u64::from_le_bytes(bytes[needed - 8..needed].try_into().expect("8 bytes"));
        let found = fnv1a64(payload);
        if stored != found {
            return Err(BodyError::Corrupted { stored, found });
        }
        postcard::from_bytes(payload).map_err(|e| BodyError::Decode(e.to_string()))
    }

    /// Check that `mesh_bytes` are the bytes of the mesh the body was made from.
    ///
    /// # Errors
    /// [`BodyError::MeshHashMismatch`].
    pub fn verify_mesh(&self, mesh_bytes: &[u8]) -> Result<(), BodyError> {
        let found = fnv1a64(mesh_bytes);
        if found != self.mesh.hash {
            return Err(BodyError::MeshHashMismatch {
                file: self.mesh.file.clone(),
                expected: self.mesh.hash,
                found,
            });
        }
        Ok(())
    }

    /// [`Self::from_bytes`] then [`Self::verify_mesh`].
    ///
    /// # Errors
    /// As both.
    pub fn from_bytes_with_mesh(bytes: &[u8], mesh_bytes: &[u8]) -> Result<Self, BodyError> {
        let b = Self::from_bytes(bytes)?;
        b.verify_mesh(mesh_bytes)?;
        Ok(b)
    }

    /// Write to `path` (atomically: a temporary file beside it, then renamed).
    ///
    /// # Errors
    /// [`BodyError::Io`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), BodyError> {
        let path = path.as_ref();
        let io = |source| BodyError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        std::fs::write(&tmp, self.to_bytes()).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Read from `path` ([`Self::from_bytes`]).
    ///
    /// # Errors
    /// [`BodyError::Io`] and those of [`Self::from_bytes`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, BodyError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| BodyError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes)
    }
}
