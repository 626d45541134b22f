//! A serialisable summary of a mesh, for `fem mesh-info` and reports.

use serde::Serialize;

use super::{ElementKind, Mesh, QualitySummary};

/// Count of elements of one Gmsh type.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TypeCount {
    /// Gmsh element type number.
    pub gmsh_type: i32,
    /// Name for the types drumvib reads, `null` for skipped ones.
    pub name: Option<&'static str>,
    /// Number of elements.
    pub count: usize,
    /// Whether drumvib read them (true) or skipped them (false).
    pub read: bool,
    /// Second-order elements read on their corner nodes only (their other nodes get no DOFs).
    pub corner_nodes_only: bool,
}

/// One physical group in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSummary {
    /// Dimension.
    pub dim: u8,
    /// Physical tag.
    pub tag: i32,
    /// Name, if any.
    pub name: Option<String>,
    /// Number of elements.
    pub elements: usize,
    /// Number of distinct nodes.
    pub nodes: usize,
}

/// What `fem mesh-info` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshSummary {
    /// Number of nodes.
    pub nodes: usize,
    /// Number of elements read (points, lines, triangles, quads).
    pub elements: usize,
    /// Element counts by Gmsh type, read and skipped.
    pub element_types: Vec<TypeCount>,
    /// Physical groups.
    pub groups: Vec<GroupSummary>,
    /// Bounding box `[[xmin, ymin, zmin], [xmax, ymax, zmax]]` in metres.
    pub bounding_box: Option<[[f64; 3]; 2]>,
    /// Total area of the triangles and quads (m²).
    pub shell_area_m2: f64,
    /// Quality of the shell elements.
    pub quality: Option<QualitySummary>,
}

impl MeshSummary {
    /// Summarise a mesh.
    pub fn of(mesh: &Mesh) -> Self {
        let c = mesh.counts();
        let mut element_types: Vec<TypeCount> = [
            (ElementKind::Point, c.points),
            (ElementKind::Line, c.lines),
            (ElementKind::Triangle, c.triangles),
            (ElementKind::Quad, c.quads),
        ]
        .into_iter()
        .map(|(k, n)| {
            // the second-order elements read as this kind are listed under their own type
            let second: usize = mesh
                .corner_only
                .iter()
                .filter(|&(&t, _)| ElementKind::from_gmsh_type_corners(t) == Some(k))
                .map(|(_, &c)| c)
                .sum();
            (k, n.saturating_sub(second))
        })
        .filter(|&(_, n)| n > 0)
        .map(|(k, n)| TypeCount {
            gmsh_type: k.gmsh_type(),
            name: Some(k.name()),
            count: n,
            read: true,
            corner_nodes_only: false,
        })
        .collect();
        element_types.extend(mesh.corner_only.iter().filter_map(|(&t, &n)| {
            let k = ElementKind::from_gmsh_type_corners(t)?;
            Some(TypeCount {
                gmsh_type: t,
                name: Some(k.name()),
                count: n,
                read: true,
                corner_nodes_only: true,
            })
        }));
        element_types.extend(mesh.skipped.iter().map(|(&t, &n)| TypeCount {
            gmsh_type: t,
            name: None,
            count: n,
            read: false,
            corner_nodes_only: false,
        }));
        element_types.sort_by_key(|t| t.gmsh_type);
        MeshSummary {
            nodes: mesh.nodes.len(),
            elements: mesh.elements.len(),
            element_types,
            groups: mesh
                .groups
                .iter()
                .map(|g| GroupSummary {
                    dim: g.dim,
                    tag: g.tag,
                    name: g.name.clone(),
                    elements: g.elements.len(),
                    nodes: g.nodes.len(),
                })
                .collect(),
            bounding_box: mesh
                .bounding_box()
                .map(|(lo, hi)| [[lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z]]),
            shell_area_m2: mesh.shell_area(),
            quality: mesh.quality_summary(),
        }
    }
}
