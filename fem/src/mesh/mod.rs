//! The mesh model: nodes, elements, Gmsh entities and physical groups.
//!
//! Node and element *tags* are the numbers written in the file; they may be sparse and
//! unordered. Everything inside drumvib addresses nodes by their dense *index* (position in
//! [`Mesh::nodes`]) and keeps the tag only to name things back to the user.
//!
//! Group membership follows Gmsh's model: an element belongs to the entity it was written
//! under, an entity carries zero or more physical tags, and a physical group is the set of
//! elements of its entities. The nodes of a group are the nodes of those elements (a node
//! of a surface group may well sit in a curve's node block, so the node blocks are *not*
//! used for membership), except for point groups whose entity has a node but no point
//! element written, where the entity's node block is used.

use std::collections::BTreeMap;

use nalgebra::Point3;

mod quality;
mod summary;

pub use quality::{ElementQuality, QualitySummary, WorstElement, polygon_quality};
pub use summary::{GroupSummary, MeshSummary, TypeCount};

/// The element kinds drumvib reads. Other Gmsh types are counted and skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ElementKind {
    /// A one-node point element (Gmsh type 15).
    Point,
    /// A two-node line (Gmsh type 1).
    Line,
    /// A three-node triangle (Gmsh type 2).
    Triangle,
    /// A four-node quadrangle (Gmsh type 3).
    Quad,
}

impl ElementKind {
    /// The Gmsh element type number.
    pub fn gmsh_type(self) -> i32 {
        match self {
            ElementKind::Point => 15,
            ElementKind::Line => 1,
            ElementKind::Triangle => 2,
            ElementKind::Quad => 3,
        }
    }

    /// The kind for a Gmsh element type number, if drumvib reads it.
    pub fn from_gmsh_type(t: i32) -> Option<Self> {
        match t {
            15 => Some(ElementKind::Point),
            1 => Some(ElementKind::Line),
            2 => Some(ElementKind::Triangle),
            3 => Some(ElementKind::Quad),
            _ => None,
        }
    }

    /// The kind a second-order Gmsh element is read as, on its corner nodes: the 3-node line
    /// (type 8), the 6-node triangle (9), the 9- and 8-node quadrangles (10, 16). Gmsh lists a
    /// high-order element's corner nodes first (Gmsh reference manual, "Node ordering"), so the
    /// first [`Self::node_count`] node tags are the element's vertices; the others (mid-side and
    /// centre nodes) get no DOFs. This is what a 4-node shell (ANSYS Shell63) does with
    /// mid-side nodes: it ignores them.
    pub fn from_gmsh_type_corners(t: i32) -> Option<Self> {
        match t {
            8 => Some(ElementKind::Line),
            9 => Some(ElementKind::Triangle),
            10 | 16 => Some(ElementKind::Quad),
            _ => None,
        }
    }

    /// Number of nodes.
    pub fn node_count(self) -> usize {
        match self {
            ElementKind::Point => 1,
            ElementKind::Line => 2,
            ElementKind::Triangle => 3,
            ElementKind::Quad => 4,
        }
    }

    /// Topological dimension (0 for points, 1 for lines, 2 for triangles and quads).
    pub fn dimension(self) -> u8 {
        match self {
            ElementKind::Point => 0,
            ElementKind::Line => 1,
            ElementKind::Triangle | ElementKind::Quad => 2,
        }
    }

    /// A short lowercase name (`point`, `line`, `triangle`, `quad`).
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Point => "point",
            ElementKind::Line => "line",
            ElementKind::Triangle => "triangle",
            ElementKind::Quad => "quad",
        }
    }
}

/// One element: its file tag, kind, node indices (only the first `kind.node_count()` are
/// used) and the index of its entity in [`Mesh::entities`].
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// The tag written in the file.
    pub tag: u64,
    /// What kind of element it is.
    pub kind: ElementKind,
    /// Node indices into [`Mesh::nodes`]; entries past `kind.node_count()` are zero.
    pub nodes: [u32; 4],
    /// Index into [`Mesh::entities`].
    pub entity: u32,
}

impl Element {
    /// The node indices actually used by this element.
    pub fn node_indices(&self) -> &[u32] {
        &self.nodes[..self.kind.node_count()]
    }
}

/// A Gmsh elementary entity (point, curve, surface or volume) and its physical tags.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entity {
    /// Dimension 0..=3.
    pub dim: u8,
    /// The entity tag (unique per dimension).
    pub tag: i32,
    /// Physical tags of the groups this entity belongs to (several are allowed).
    pub physical_tags: Vec<i32>,
}

/// A physical group resolved to its elements and nodes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Group {
    /// Dimension of the group (0 points, 1 curves, 2 surfaces, 3 volumes).
    pub dim: u8,
    /// Physical tag.
    pub tag: i32,
    /// Name from `$PhysicalNames`, if any.
    pub name: Option<String>,
    /// Indices into [`Mesh::elements`], ascending.
    pub elements: Vec<u32>,
    /// Node indices, ascending and distinct.
    pub nodes: Vec<u32>,
}

impl Group {
    /// `name` if it has one, otherwise `dim/tag`, for messages.
    pub fn label(&self) -> String {
        match &self.name {
            Some(n) => n.clone(),
            None => format!("{}/{}", self.dim, self.tag),
        }
    }
}

/// A mesh read from (or to be written to) a Gmsh file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates in metres, by dense index.
    pub nodes: Vec<Point3<f64>>,
    /// The file tag of each node, by dense index.
    pub node_tags: Vec<u64>,
    /// For each node, the index of the entity whose node block held it (`u32::MAX` if none,
    /// e.g. for MSH 2.2 files).
    pub node_entity: Vec<u32>,
    /// Elements of the kinds drumvib reads, in file order.
    pub elements: Vec<Element>,
    /// Elementary entities.
    pub entities: Vec<Entity>,
    /// Physical names: (dim, tag) -> name.
    pub physical_names: BTreeMap<(u8, i32), String>,
    /// Elements of other Gmsh types that were skipped: type number -> count.
    pub skipped: BTreeMap<i32, usize>,
    /// Second-order elements read on their corner nodes
    /// ([`ElementKind::from_gmsh_type_corners`]): Gmsh type number -> count.
    pub corner_only: BTreeMap<i32, usize>,
    /// Physical groups, sorted by (dim, tag). Built by [`Mesh::resolve_groups`].
    pub groups: Vec<Group>,
}

fn describe_types(types: &BTreeMap<i32, usize>) -> String {
    types
        .iter()
        .map(|(&t, &n)| format!("{n} {} (Gmsh type {t})", crate::io::msh::gmsh_type_name(t)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a group could not be found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GroupError {
    /// No group has that name or number.
    #[error("no physical group named or numbered '{query}' in the mesh; it has: {available}")]
    NotFound {
        /// What was asked for.
        query: String,
        /// The groups the mesh has, for the message.
        available: String,
    },
    /// A number matches groups of several dimensions.
    #[error("physical tag {tag} names groups of several dimensions ({dims}); use the group's name")]
    Ambiguous {
        /// The tag asked for.
        tag: i32,
        /// The dimensions it exists in.
        dims: String,
    },
}

/// Counts used in summaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ElementCounts {
    /// Point elements.
    pub points: usize,
    /// Line elements.
    pub lines: usize,
    /// Triangles.
    pub triangles: usize,
    /// Quads.
    pub quads: usize,
}

impl Mesh {
    /// The skipped element types for messages: `"48 4-node tetrahedra (Gmsh type 4), …"`.
    pub fn skipped_description(&self) -> String {
        describe_types(&self.skipped)
    }

    /// The second-order types read on their corner nodes, as [`Self::skipped_description`].
    pub fn corner_only_description(&self) -> String {
        describe_types(&self.corner_only)
    }

    /// Dense index of a node tag, if present. Linear in the worst case only when tags are
    /// not sorted; builds no table (use [`Mesh::tag_index`] for many look-ups).
    pub fn node_index(&self, tag: u64) -> Option<u32> {
        if let Ok(i) = self.node_tags.binary_search(&tag) {
            return Some(i as u32);
        }
        self.node_tags
            .iter()
            .position(|&t| t == tag)
            .map(|i| i as u32)
    }

    /// A map from node tag to dense index.
    pub fn tag_index(&self) -> std::collections::HashMap<u64, u32> {
        self.node_tags
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, i as u32))
            .collect()
    }

    /// Element counts by kind.
    pub fn counts(&self) -> ElementCounts {
        let mut c = ElementCounts::default();
        for e in &self.elements {
            match e.kind {
                ElementKind::Point => c.points += 1,
                ElementKind::Line => c.lines += 1,
                ElementKind::Triangle => c.triangles += 1,
                ElementKind::Quad => c.quads += 1,
            }
        }
        c
    }

    /// Indices of the shell elements (triangles and quads).
    pub fn shell_elements(&self) -> impl Iterator<Item = (usize, &Element)> {
        self.elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.kind.dimension() == 2)
    }

    /// Axis-aligned bounding box of all nodes, or `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = *self.nodes.first()?;
        Some(self.nodes.iter().fold((first, first), |(lo, hi), p| {
            (
                Point3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z)),
                Point3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z)),
            )
        }))
    }

    /// Area of one element (zero for points and lines). Quads are split along both
    /// diagonals and the two splits averaged, which is exact for flat quads and the mean of
    /// the two triangulations for warped ones.
    pub fn element_area(&self, e: &Element) -> f64 {
        let p = |i: usize| self.nodes[e.nodes[i] as usize];
        match e.kind {
            ElementKind::Triangle => triangle_area(p(0), p(1), p(2)),
            ElementKind::Quad => {
                let a = triangle_area(p(0), p(1), p(2)) + triangle_area(p(0), p(2), p(3));
                let b = triangle_area(p(0), p(1), p(3)) + triangle_area(p(1), p(2), p(3));
                0.5 * (a + b)
            }
            _ => 0.0,
        }
    }

    /// Total area of the shell elements (m²).
    pub fn shell_area(&self) -> f64 {
        self.shell_elements()
            .map(|(_, e)| self.element_area(e))
            .sum()
    }

    /// Centroid of an element (mean of its nodes).
    pub fn element_centroid(&self, e: &Element) -> Point3<f64> {
        let n = e.kind.node_count() as f64;
        let s = e
            .node_indices()
            .iter()
            .fold(nalgebra::Vector3::zeros(), |s, &i| {
                s + self.nodes[i as usize].coords
            });
        Point3::from(s / n)
    }

    /// Find a physical group by name, or by number when the query is an integer.
    ///
    /// # Errors
    /// [`GroupError::NotFound`] listing the groups the mesh has, or
    /// [`GroupError::Ambiguous`] when a number exists in several dimensions.
    pub fn group(&self, query: &str) -> Result<&Group, GroupError> {
        if let Some(g) = self
            .groups
            .iter()
            .find(|g| g.name.as_deref() == Some(query))
        {
            return Ok(g);
        }
        if let Ok(tag) = query.trim().parse::<i32>() {
            let hits: Vec<&Group> = self.groups.iter().filter(|g| g.tag == tag).collect();
            match hits.len() {
                0 => {}
                1 => return Ok(hits[0]),
                _ => {
                    return Err(GroupError::Ambiguous {
                        tag,
                        dims: hits
                            .iter()
                            .map(|g| g.dim.to_string())
                            .collect::<Vec<_>>()
                            .join(", "),
                    });
                }
            }
        }
        let available = if self.groups.is_empty() {
            "no physical groups at all".to_string()
        } else {
            self.groups
                .iter()
                .map(|g| format!("{} (dim {})", g.label(), g.dim))
                .collect::<Vec<_>>()
                .join(", ")
        };
        Err(GroupError::NotFound {
            query: query.to_string(),
            available,
        })
    }

    /// Build [`Mesh::groups`] from the entities' physical tags, the elements and the
    /// physical names. Called by the readers; call it again after editing a mesh by hand.
    pub fn resolve_groups(&mut self) {
        let mut groups: BTreeMap<(u8, i32), (Vec<u32>, Vec<u32>)> = BTreeMap::new();
        for dim_tag in self.physical_names.keys() {
            groups.entry(*dim_tag).or_default();
        }
        for ent in &self.entities {
            for &p in &ent.physical_tags {
                groups.entry((ent.dim, p)).or_default();
            }
        }
        // Elements, through their entity.
        for (ei, e) in self.elements.iter().enumerate() {
            let ent = &self.entities[e.entity as usize];
            for &p in &ent.physical_tags {
                let g = groups.get_mut(&(ent.dim, p)).expect("group created above");
                g.0.push(ei as u32);
                g.1.extend_from_slice(e.node_indices());
            }
        }
        // Point entities without a point element: use the node block of the entity.
        let mut has_point_element = vec![false; self.entities.len()];
        for e in &self.elements {
            if e.kind == ElementKind::Point {
                has_point_element[e.entity as usize] = true;
            }
        }
        for (ni, &ent_i) in self.node_entity.iter().enumerate() {
            if ent_i == u32::MAX {
                continue;
            }
            let ent = &self.entities[ent_i as usize];
            if ent.dim == 0 && !has_point_element[ent_i as usize] {
                for &p in &ent.physical_tags {
                    if let Some(g) = groups.get_mut(&(0, p)) {
                        g.1.push(ni as u32);
                    }
                }
            }
        }
        self.groups = groups
            .into_iter()
            .map(|((dim, tag), (elements, mut nodes))| {
                nodes.sort_unstable();
                nodes.dedup();
                Group {
                    dim,
                    tag,
                    name: self.physical_names.get(&(dim, tag)).cloned(),
                    elements,
                    nodes,
                }
            })
            .collect();
    }

    /// Check internal consistency (node indices in range, array lengths agree). The readers
    /// guarantee it; meshes built by hand can use it.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.nodes.len();
        if self.node_tags.len() != n || self.node_entity.len() != n {
            return Err(format!(
                "{} nodes but {} tags and {} entity entries",
                n,
                self.node_tags.len(),
                self.node_entity.len()
            ));
        }
        for e in &self.elements {
            if e.entity as usize >= self.entities.len() {
                return Err(format!("element {} refers to a missing entity", e.tag));
            }
            if let Some(&bad) = e.node_indices().iter().find(|&&i| i as usize >= n) {
                return Err(format!("element {} refers to node index {bad}", e.tag));
            }
        }
        Ok(())
    }
}

/// Area of a triangle in 3D.
pub fn triangle_area(a: Point3<f64>, b: Point3<f64>, c: Point3<f64>) -> f64 {
    0.5 * (b - a).cross(&(c - a)).norm()
}
