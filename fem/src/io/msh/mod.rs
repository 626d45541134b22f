//! Gmsh MSH files: a reader for MSH 2.2 and 4.1, ASCII and binary (either byte order, as
//! declared by the file's check integer), and a writer for MSH 4.1 ASCII.
//!
//! The reader is our own code, written from the format description in the Gmsh reference
//! manual ("MSH file format", sections 10.1 and 10.2.2 of the Gmsh 4 manual). It reads
//! `$MeshFormat`, `$PhysicalNames`, `$Entities`, `$PartitionedEntities`, `$Nodes` and
//! `$Elements`, skips every other
//! section, and keeps element types 1 (line), 2 (triangle), 3 (quad) and 15 (point). The
//! second-order lines, triangles and quadrangles (types 8, 9, 10, 16) are read on their corner
//! nodes as types 1, 2 and 3 and counted in [`Mesh::corner_only`](crate::mesh::Mesh::corner_only);
//! their other nodes get no DOFs. Other types are counted in
//! [`Mesh::skipped`](crate::mesh::Mesh::skipped) and never mis-read.
//! Files compressed with gzip (`.msh.gz`) are decompressed transparently.
//!
//! Every malformed input gives an [`MshError`] naming the file, the line (ASCII files) or
//! byte offset (binary files), what was expected and what was found. The reader does not
//! panic on any byte sequence (a fuzz target in `fuzz/` checks this).
//!
//! ```
//! let text = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
//! $Entities\n0 0 1 0\n1 0 0 0 1 1 0 1 7 0\n$EndEntities\n\
//! $PhysicalNames\n1\n2 7 \"plate\"\n$EndPhysicalNames\n\
//! $Nodes\n1 4 1 4\n2 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n$EndNodes\n\
//! $Elements\n1 1 1 1\n2 1 3 1\n1 1 2 3 4\n$EndElements\n";
//! let (mesh, format) = fem::io::msh::parse_msh(text.as_bytes(), "plate.msh").unwrap();
//! assert_eq!(format.version, "4.1");
//! assert_eq!(mesh.group("plate").unwrap().nodes.len(), 4);
//! assert!((mesh.shell_area() - 1.0).abs() < 1e-15);
//! ```

use std::collections::HashMap;
use std::fmt;
use std::io::Read;
use std::path::Path;

use nalgebra::Point3;

use crate::mesh::{Element, ElementKind, Entity, Mesh};

mod cursor;
mod v2;
mod v4;
mod writer;

use cursor::{Cursor, show};
pub use writer::{write_msh41, write_msh41_file};

/// Where in a file an error is: a line of an ASCII file or a byte offset of a binary one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number (ASCII files).
    Line(usize),
    /// 0-based byte offset (binary files).
    Offset(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Offset(o) => write!(f, "byte offset {o}"),
        }
    }
}

/// Errors of the MSH reader and writer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MshError {
    /// The file could not be opened, read, decompressed or written.
    #[error("{file}: {action}: {source}")]
    Io {
        /// The file.
        file: String,
        /// What was being done.
        action: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A token or value is not what the format requires at that place.
    #[error("{file}: {location}: expected {expected}, found {found}")]
    Syntax {
        /// The file.
        file: String,
        /// Line or byte offset.
        location: Location,
        /// What the format requires there.
        expected: String,
        /// What the file has there.
        found: String,
    },
    /// The values are well formed but inconsistent (an unknown node tag, a count that does
    /// not match, a duplicate tag).
    #[error("{file}: {location}: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// Line or byte offset.
        location: Location,
        /// What is wrong and what to do.
        message: String,
    },
    /// A valid Gmsh feature drumvib does not read (MSH 4.0, 4-byte `size_t`, ...).
    #[error("{file}: {location}: {message}")]
    Unsupported {
        /// The file.
        file: String,
        /// Line or byte offset.
        location: Location,
        /// What is not supported and what to do instead.
        message: String,
    },
}

impl MshError {
    /// The location in the file, when the error has one.
    pub fn location(&self) -> Option<Location> {
        match self {
            MshError::Io { .. } => None,
            MshError::Syntax { location, .. }
            | MshError::Invalid { location, .. }
            | MshError::Unsupported { location, .. } => Some(*location),
        }
    }
}

/// How a file was encoded.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct MshFormat {
    /// The version string of `$MeshFormat` (`"2.2"`, `"4.1"`).
    pub version: String,
    /// Binary (true) or ASCII (false).
    pub binary: bool,
    /// Byte order of a binary file.
    pub big_endian: bool,
    /// Whether the file was gzip-compressed.
    pub gzip: bool,
}

impl fmt::Display for MshFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "MSH {} ", self.version)?;
        if self.binary {
            write!(
                f,
                "binary ({}-endian)",
                if self.big_endian { "big" } else { "little" }
            )?;
        } else {
            write!(f, "ASCII")?;
        }
        if self.gzip {
            write!(f, ", gzip")?;
        }
        Ok(())
    }
}

/// Number of nodes of every Gmsh element type, as reported by
/// `gmsh.model.mesh.getElementProperties` (Gmsh 4.15) for types 1..=137, completed with the
/// prisms that call rejects (90, 91, 106..=110, from Gmsh's `GmshDefines.h`). Needed to skip
/// unknown types in binary files.
pub fn gmsh_type_node_count(t: i32) -> Option<usize> {
    const TABLE: &[(i32, usize)] = &[
        (1, 2),
        (2, 3),
        (3, 4),
        (4, 4),
        (5, 8),
        (6, 6),
        (7, 5),
        (8, 3),
        (9, 6),
        (10, 9),
        (11, 10),
        (12, 27),
        (13, 18),
        (14, 14),
        (15, 1),
        (16, 8),
        (17, 20),
        (18, 15),
        (19, 13),
        (20, 9),
        (21, 10),
        (22, 12),
        (23, 15),
        (24, 15),
        (25, 21),
        (26, 4),
        (27, 5),
        (28, 6),
        (29, 20),
        (30, 35),
        (31, 56),
        (32, 22),
        (33, 28),
        (36, 16),
        (37, 25),
        (38, 36),
        (39, 12),
        (40, 16),
        (41, 20),
        (42, 28),
        (43, 36),
        (44, 45),
        (45, 55),
        (46, 66),
        (47, 49),
        (48, 64),
        (49, 81),
        (50, 100),
        (51, 121),
        (52, 18),
        (53, 21),
        (54, 24),
        (55, 27),
        (56, 30),
        (57, 24),
        (58, 28),
        (59, 32),
        (60, 36),
        (61, 40),
        (62, 7),
        (63, 8),
        (64, 9),
        (65, 10),
        (66, 11),
        (71, 84),
        (72, 120),
        (73, 165),
        (74, 220),
        (75, 286),
        (79, 34),
        (80, 40),
        (81, 46),
        (82, 52),
        (83, 58),
        (84, 1),
        (85, 1),
        (86, 1),
        (87, 1),
        (88, 1),
        (89, 1),
        (90, 40),
        (91, 75),
        (92, 64),
        (93, 125),
        (94, 216),
        (95, 343),
        (96, 512),
        (97, 729),
        (98, 1000),
        (99, 32),
        (100, 44),
        (101, 56),
        (102, 68),
        (103, 80),
        (104, 92),
        (105, 104),
        (106, 126),
        (107, 196),
        (108, 288),
        (109, 405),
        (110, 550),
        (118, 30),
        (119, 55),
        (120, 91),
        (121, 140),
        (122, 204),
        (123, 285),
        (124, 385),
        (125, 21),
        (126, 29),
        (127, 37),
        (128, 45),
        (129, 53),
        (130, 61),
        (131, 69),
        (132, 1),
        (137, 16),
    ];
    TABLE
        .binary_search_by_key(&t, |&(k, _)| k)
        .ok()
        .map(|i| TABLE[i].1)
}

/// A plural name for elements of Gmsh type `t`, for messages: `"9-node quadrangles"`, or
/// `"elements"` for a type without a name here (the type number goes beside it).
pub fn gmsh_type_name(t: i32) -> &'static str {
    match t {
        1 => "2-node lines",
        2 => "3-node triangles",
        3 => "4-node quadrangles",
        4 => "4-node tetrahedra",
        5 => "8-node hexahedra",
        6 => "6-node prisms",
        7 => "5-node pyramids",
        8 => "3-node lines",
        9 => "6-node triangles",
        10 => "9-node quadrangles",
        11 => "10-node tetrahedra",
        12 => "27-node hexahedra",
        13 => "18-node prisms",
        14 => "14-node pyramids",
        15 => "points",
        16 => "8-node quadrangles",
        17 => "20-node hexahedra",
        18 => "15-node prisms",
        19 => "13-node pyramids",
        20 => "9-node triangles",
        21 => "10-node triangles",
        22 => "12-node triangles",
        23 => "15-node triangles",
        26 => "4-node lines",
        27 => "5-node lines",
        36 => "16-node quadrangles",
        37 => "25-node quadrangles",
        _ => "elements",
    }
}

/// Read a Gmsh file (MSH 2.2 or 4.1, ASCII or binary, optionally gzip-compressed).
///
/// # Errors
/// [`MshError::Io`] if the file cannot be read, otherwise as [`parse_msh`].
pub fn read_msh(path: impl AsRef<Path>) -> Result<(Mesh, MshFormat), MshError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| MshError::Io {
        file: name.clone(),
        action: "cannot read the mesh file",
        source,
    })?;
    parse_msh(&bytes, &name)
}

/// Parse the bytes of a Gmsh file; `file` names it in error messages.
///
/// # Errors
/// [`MshError::Syntax`], [`MshError::Invalid`] or [`MshError::Unsupported`] with the line
/// or byte offset of the problem.
pub fn parse_msh(bytes: &[u8], file: &str) -> Result<(Mesh, MshFormat), MshError> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(bytes)
            .read_to_end(&mut out)
            .map_err(|source| MshError::Io {
                file: file.to_string(),
                action: "cannot decompress the gzip data",
                source,
            })?;
        let (mesh, mut format) = parse_plain(&out, file)?;
        format.gzip = true;
        return Ok((mesh, format));
    }
    parse_plain(bytes, file)
}

fn parse_plain(bytes: &[u8], file: &str) -> Result<(Mesh, MshFormat), MshError> {
    let mut c = Cursor::new(bytes, file);
    match c.token() {
        Some((t, _)) if t == b"$MeshFormat" => {}
        Some((t, loc)) => {
            return Err(c.syntax_at(
                loc,
                "$MeshFormat (the first line of a Gmsh MSH file)",
                show(t),
            ));
        }
        None => {
            return Err(c.syntax_at(
                Location::Line(1),
                "$MeshFormat (the first line of a Gmsh MSH file)",
                "an empty file".into(),
            ));
        }
    }
    let (vtok, vloc) = c.expect_token("the format version")?;
    let version = String::from_utf8_lossy(vtok).into_owned();
    let major = match version
        .split('.')
        .next()
        .and_then(|m| m.parse::<u32>().ok())
    {
        Some(m) => m,
        None => return Err(c.syntax_at(vloc, "a version number such as 4.1 or 2.2", show(vtok))),
    };
    let file_type_loc = c.here();
    let file_type = c.ascii_int("the file type (0 = ASCII, 1 = binary)")?;
    let data_size = c.ascii_int("the data size")?;
    let binary = match file_type {
        0 => false,
        1 => true,
        other => {
            return Err(c.syntax_at(
                file_type_loc,
                "file type 0 (ASCII) or 1 (binary)",
                other.to_string(),
            ));
        }
    };
    match (major, version.as_str()) {
        (2, _) | (4, "4.1") => {}
        (4, _) => {
            return Err(MshError::Unsupported {
                file: file.to_string(),
                location: vloc,
                message: format!(
                    "MSH version {version} is not read by drumvib; save the mesh as MSH 4.1 or 2.2 \
                     (gmsh -save -format msh41, or Mesh.MshFileVersion = 4.1)"
                ),
            });
        }
        _ => {
            return Err(MshError::Unsupported {
                file: file.to_string(),
                location: vloc,
                message: format!(
                    "MSH version {version} is not read by drumvib; it reads 2.2 and 4.1"
                ),
            });
        }
    }
    if binary && data_size != 8 {
        return Err(MshError::Unsupported {
            file: file.to_string(),
            location: file_type_loc,
            message: format!(
                "binary data size {data_size} is not supported (drumvib reads 8-byte size_t and double); \
                 re-save the mesh on a 64-bit Gmsh"
            ),
        });
    }
    let mut big_endian = false;
    if binary {
        c.line_end()?;
        c.binary = true;
        let loc = c.here();
        let raw = c.raw4("the binary check integer 1")?;
        if i32::from_le_bytes(raw) == 1 {
            big_endian = false;
        } else if i32::from_be_bytes(raw) == 1 {
            big_endian = true;
        } else {
            return Err(c.syntax_at(
                loc,
                "the binary check integer 1 (in either byte order)",
                format!("bytes {raw:02x?}"),
            ));
        }
        c.big_endian = big_endian;
    }
    c.expect_word("$EndMeshFormat")?;

    let mut b = Builder::default();
    let v4 = major == 4;
    while let Some((tok, loc)) = c.token() {
        match tok {
            b"$PhysicalNames" => parse_physical_names(&mut c, &mut b)?,
            b"$Entities" if v4 => v4::entities(&mut c, &mut b)?,
            b"$PartitionedEntities" if v4 => v4::partitioned_entities(&mut c, &mut b)?,
            b"$Nodes" if v4 => v4::nodes(&mut c, &mut b)?,
            b"$Elements" if v4 => v4::elements(&mut c, &mut b)?,
            b"$Nodes" => v2::nodes(&mut c, &mut b)?,
            b"$Elements" => v2::elements(&mut c, &mut b)?,
            t if t.starts_with(b"$") && !t.starts_with(b"$End") => {
                let mut end = b"$End".to_vec();
                end.extend_from_slice(&t[1..]);
                if !c.skip_past_marker(&end) {
                    return Err(c.syntax_at(
                        loc,
                        &format!(
                            "a closing {} for this section",
                            String::from_utf8_lossy(&end)
                        ),
                        "end of file".into(),
                    ));
                }
            }
            t => {
                return Err(c.syntax_at(loc, "a section marker such as $Nodes", show(t)));
            }
        }
    }
    let mesh = b.finish(&c)?;
    Ok((
        mesh,
        MshFormat {
            version,
            binary,
            big_endian,
            gzip: false,
        },
    ))
}

fn parse_physical_names(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    let n = c.ascii_count("the number of physical names")?;
    for _ in 0..n {
        let loc = c.here();
        let dim = c.ascii_int("the dimension of a physical name")?;
        let dim = check_dim(c, dim, loc)?;
        let tag = c.ascii_int("the physical tag")?;
        let tag = i32::try_from(tag)
            .map_err(|_| c.invalid(loc, format!("physical tag {tag} is out of range")))?;
        let name = c.quoted("the physical name")?;
        b.mesh.physical_names.insert((dim, tag), name);
    }
    c.expect_word("$EndPhysicalNames")
}

pub(crate) fn check_dim(c: &Cursor<'_>, dim: i64, loc: Location) -> Result<u8, MshError> {
    if (0..=3).contains(&dim) {
        Ok(dim as u8)
    } else {
        Err(c.syntax_at(loc, "an entity dimension 0, 1, 2 or 3", dim.to_string()))
    }
}

/// Accumulates what the sections read, then resolves groups.
#[derive(Default)]
pub(crate) struct Builder {
    pub(crate) mesh: Mesh,
    pub(crate) tag_to_index: HashMap<u64, u32>,
    pub(crate) entity_index: HashMap<(u8, i32), u32>,
    /// MSH 2.2: elements with their (dim, elementary tag, physical tags), turned into
    /// entities at the end; keyed by (type, nodes) to merge the copies 2.2 writes for
    /// elements in several physical groups.
    pub(crate) v2_elements: Vec<(Element, u8, i32, Vec<i32>)>,
    pub(crate) v2_seen: HashMap<(ElementKind, [u32; 4], i32), usize>,
    pub(crate) nodes_seen: bool,
}

impl Builder {
    /// Index of an entity, creating it (without physical tags) if the file did not list it.
    pub(crate) fn entity(&mut self, dim: u8, tag: i32) -> u32 {
        if let Some(&i) = self.entity_index.get(&(dim, tag)) {
            return i;
        }
        let i = self.mesh.entities.len() as u32;
        self.mesh.entities.push(Entity {
            dim,
            tag,
            physical_tags: Vec::new(),
        });
        self.entity_index.insert((dim, tag), i);
        i
    }

    pub(crate) fn add_node(
        &mut self,
        c: &Cursor<'_>,
        loc: Location,
        tag: u64,
        p: Point3<f64>,
        entity: u32,
    ) -> Result<(), MshError> {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(c.invalid(
                loc,
                format!("node {tag} has a coordinate that is not a finite number ({p:?})"),
            ));
        }
        let index = u32::try_from(self.mesh.nodes.len())
            .map_err(|_| c.invalid(loc, "more than 4 billion nodes".into()))?;
        if self.tag_to_index.insert(tag, index).is_some() {
            return Err(c.invalid(
                loc,
                format!("node tag {tag} appears twice; node tags must be unique"),
            ));
        }
        self.mesh.nodes.push(p);
        self.mesh.node_tags.push(tag);
        self.mesh.node_entity.push(entity);
        Ok(())
    }

    /// Node index of a tag used by element `elem_tag`.
    pub(crate) fn node_of(
        &self,
        c: &Cursor<'_>,
        loc: Location,
        tag: u64,
        elem_tag: u64,
    ) -> Result<u32, MshError> {
        self.tag_to_index.get(&tag).copied().ok_or_else(|| {
            c.invalid(
                loc,
                if self.nodes_seen {
                    format!("element {elem_tag} uses node {tag}, which is not in $Nodes")
                } else {
                    format!(
                        "element {elem_tag} uses node {tag} but no $Nodes section came before $Elements"
                    )
                },
            )
        })
    }

    fn finish(mut self, c: &Cursor<'_>) -> Result<Mesh, MshError> {
        // MSH 2.2: one entity per (dim, elementary tag, physical tags).
        if !self.v2_elements.is_empty() {
            let mut by_key: HashMap<(u8, i32, Vec<i32>), u32> = HashMap::new();
            let mut used_tags: HashMap<u8, std::collections::HashSet<i32>> = HashMap::new();
            for (mut e, dim, elementary, mut phys) in std::mem::take(&mut self.v2_elements) {
                phys.sort_unstable();
                phys.dedup();
                let key = (dim, elementary, phys.clone());
                let idx = match by_key.get(&key) {
                    Some(&i) => i,
                    None => {
                        // Keep the elementary tag unless another physical set took it.
                        let used = used_tags.entry(dim).or_default();
                        let mut tag = elementary;
                        while used.contains(&tag) {
                            tag = tag.checked_add(1_000_000).unwrap_or(i32::MIN + 1);
                        }
                        used.insert(tag);
                        let i = self.mesh.entities.len() as u32;
                        self.mesh.entities.push(Entity {
                            dim,
                            tag,
                            physical_tags: phys,
                        });
                        by_key.insert(key, i);
                        i
                    }
                };
                e.entity = idx;
                self.mesh.elements.push(e);
            }
        }
        if let Err(msg) = self.mesh.validate() {
            return Err(c.invalid(c.location(), msg));
        }
        self.mesh.resolve_groups();
        Ok(self.mesh)
    }
}

/// A capacity for `count` items of at least `min_bytes` each that the remaining input can
/// hold, so a corrupt count cannot make us allocate without bound.
pub(crate) fn capacity(c: &Cursor<'_>, count: u64, min_bytes: usize) -> usize {
    let fit = c.remaining() / min_bytes.max(1);
    usize::try_from(count).unwrap_or(usize::MAX).min(fit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_table_is_sorted_and_has_the_basic_types() {
        assert_eq!(gmsh_type_node_count(1), Some(2));
        assert_eq!(gmsh_type_node_count(3), Some(4));
        assert_eq!(gmsh_type_node_count(15), Some(1));
        assert_eq!(gmsh_type_node_count(11), Some(10));
        assert_eq!(gmsh_type_node_count(0), None);
        assert_eq!(gmsh_type_node_count(34), None);
    }
}
