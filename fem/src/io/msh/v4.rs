//! MSH 4.1 sections. ASCII and binary share one parser through [`Fields`]: in binary files
//! `int` is 4 bytes, `size_t` 8 bytes and `double` 8 bytes, in the file's byte order.

use nalgebra::Point3;

use super::cursor::{Ascii, Binary, Cursor, Fields};
use super::{Builder, MshError, capacity, check_dim, gmsh_type_node_count};
use crate::mesh::{Element, ElementKind};

fn with_fields<'a, T>(
    c: &mut Cursor<'a>,
    f: impl FnOnce(&mut dyn Fields<'a>) -> Result<T, MshError>,
) -> Result<T, MshError> {
    if c.binary {
        c.line_end()?;
        f(&mut Binary(c))
    } else {
        f(&mut Ascii(c))
    }
}

fn int_i32(f: &mut dyn Fields<'_>, what: &str) -> Result<i32, MshError> {
    let loc = f.cursor().here();
    let v = f.int(what)?;
    i32::try_from(v).map_err(|_| {
        f.cursor()
            .invalid(loc, format!("{what} {v} is out of the range of an int"))
    })
}

/// `$Entities`: points, curves, surfaces, volumes with their physical tags.
pub(crate) fn entities(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    with_fields(c, |f| {
        let mut counts = [0u64; 4];
        for (dim, n) in counts.iter_mut().enumerate() {
            *n = f.size(
                [
                    "number of points",
                    "number of curves",
                    "number of surfaces",
                    "number of volumes",
                ][dim],
            )?;
        }
        for (dim, &n) in counts.iter().enumerate() {
            for _ in 0..n {
                let loc = f.cursor().here();
                let tag = int_i32(f, "entity tag")?;
                let nbox = if dim == 0 { 3 } else { 6 };
                for _ in 0..nbox {
                    f.float(if dim == 0 {
                        "point coordinate"
                    } else {
                        "bounding box coordinate"
                    })?;
                }
                let nphys = f.size("number of physical tags")?;
                let mut phys = Vec::with_capacity(capacity(f.cursor(), nphys, 2));
                for _ in 0..nphys {
                    phys.push(int_i32(f, "physical tag")?);
                }
                if dim > 0 {
                    let nbound = f.size("number of bounding entities")?;
                    for _ in 0..nbound {
                        f.int("bounding entity tag")?;
                    }
                }
                if b.entity_index.contains_key(&(dim as u8, tag)) {
                    return Err(f.cursor().invalid(
                        loc,
                        format!("entity {tag} of dimension {dim} is listed twice in $Entities"),
                    ));
                }
                let i = b.entity(dim as u8, tag);
                // Physical tags may be negative (orientation); the group is |tag|.
                b.mesh.entities[i as usize].physical_tags =
                    phys.into_iter().map(|p| p.saturating_abs()).collect();
            }
        }
        Ok(())
    })?;
    c.expect_word("$EndEntities")
}

/// `$PartitionedEntities` (meshes partitioned by Gmsh): the partition entities that the
/// node and element blocks then refer to, each with its own physical tags.
pub(crate) fn partitioned_entities(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    with_fields(c, |f| {
        f.size("number of partitions")?;
        let nghost = f.size("number of ghost entities")?;
        for _ in 0..nghost {
            f.int("ghost entity tag")?;
            f.int("ghost entity partition")?;
        }
        let mut counts = [0u64; 4];
        for n in counts.iter_mut() {
            *n = f.size("number of partitioned entities")?;
        }
        for (dim, &n) in counts.iter().enumerate() {
            for _ in 0..n {
                let tag = int_i32(f, "partitioned entity tag")?;
                f.int("parent entity dimension")?;
                f.int("parent entity tag")?;
                let nparts = f.size("number of partitions of the entity")?;
                for _ in 0..nparts {
                    f.int("partition tag")?;
                }
                for _ in 0..if dim == 0 { 3 } else { 6 } {
                    f.float("partitioned entity coordinate")?;
                }
                let nphys = f.size("number of physical tags")?;
                let mut phys = Vec::with_capacity(capacity(f.cursor(), nphys, 2));
                for _ in 0..nphys {
                    phys.push(int_i32(f, "physical tag")?.saturating_abs());
                }
                if dim > 0 {
                    let nbound = f.size("number of bounding entities")?;
                    for _ in 0..nbound {
                        f.int("bounding entity tag")?;
                    }
                }
                let i = b.entity(dim as u8, tag) as usize;
                let e = &mut b.mesh.entities[i];
                for p in phys {
                    if !e.physical_tags.contains(&p) {
                        e.physical_tags.push(p);
                    }
                }
            }
        }
        Ok(())
    })?;
    c.expect_word("$EndPartitionedEntities")
}

/// `$Nodes`: entity blocks of tags then coordinates (plus parametric coordinates).
pub(crate) fn nodes(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    with_fields(c, |f| {
        let nblocks = f.size("number of node entity blocks")?;
        let hloc = f.cursor().here();
        let total = f.size("number of nodes")?;
        f.size("minimum node tag")?;
        f.size("maximum node tag")?;
        let cap = capacity(f.cursor(), total, 2);
        b.mesh.nodes.reserve(cap);
        b.mesh.node_tags.reserve(cap);
        b.mesh.node_entity.reserve(cap);
        b.tag_to_index.reserve(cap);
        let mut read = 0u64;
        let mut tags: Vec<(u64, super::Location)> = Vec::new();
        for _ in 0..nblocks {
            let dloc = f.cursor().here();
            let dim = f.int("entity dimension of a node block")?;
            let dim = check_dim(f.cursor(), dim, dloc)?;
            let etag = int_i32(f, "entity tag of a node block")?;
            let ploc = f.cursor().here();
            let parametric = f.int("parametric flag (0 or 1)")?;
            if parametric != 0 && parametric != 1 {
                return Err(f.cursor().syntax_at(
                    ploc,
                    "parametric flag 0 or 1",
                    parametric.to_string(),
                ));
            }
            let n = f.size("number of nodes in the block")?;
            let entity = b.entity(dim, etag);
            tags.clear();
            tags.reserve(capacity(f.cursor(), n, 2));
            for _ in 0..n {
                let loc = f.cursor().here();
                tags.push((f.size("node tag")?, loc));
            }
            let nparam = if parametric == 1 { dim as usize } else { 0 };
            for &(tag, loc) in &tags {
                let x = f.float("node x coordinate")?;
                let y = f.float("node y coordinate")?;
                let z = f.float("node z coordinate")?;
                for _ in 0..nparam {
                    f.float("parametric node coordinate")?;
                }
                b.add_node(f.cursor(), loc, tag, Point3::new(x, y, z), entity)?;
            }
            read = read.saturating_add(n);
        }
        if read != total {
            return Err(f.cursor().invalid(
                hloc,
                format!("the $Nodes header announces {total} nodes but its blocks hold {read}"),
            ));
        }
        Ok(())
    })?;
    b.nodes_seen = true;
    c.expect_word("$EndNodes")
}

/// `$Elements`: entity blocks of one element type each.
pub(crate) fn elements(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    with_fields(c, |f| {
        let nblocks = f.size("number of element entity blocks")?;
        let hloc = f.cursor().here();
        let total = f.size("number of elements")?;
        f.size("minimum element tag")?;
        f.size("maximum element tag")?;
        b.mesh.elements.reserve(capacity(f.cursor(), total, 4));
        let mut read = 0u64;
        for _ in 0..nblocks {
            let dloc = f.cursor().here();
            let dim = f.int("entity dimension of an element block")?;
            let dim = check_dim(f.cursor(), dim, dloc)?;
            let etag = int_i32(f, "entity tag of an element block")?;
            let tloc = f.cursor().here();
            let etype = int_i32(f, "element type")?;
            let n = f.size("number of elements in the block")?;
            read = read.saturating_add(n);
            let corners = ElementKind::from_gmsh_type_corners(etype);
            let kind = ElementKind::from_gmsh_type(etype).or(corners);
            if let Some(k) = kind
                && k.dimension() != dim
            {
                return Err(f.cursor().invalid(
                    tloc,
                    format!(
                        "a block of {}s (dimension {}) is attached to an entity of dimension {dim}",
                        k.name(),
                        k.dimension()
                    ),
                ));
            }
            let nn = match gmsh_type_node_count(etype) {
                Some(nn) => nn,
                None if f.is_ascii() => {
                    // One element per line: skip the block's lines.
                    let c = f.cursor();
                    c.skip_line();
                    for _ in 0..n {
                        c.skip_line();
                    }
                    *b.mesh.skipped.entry(etype).or_default() +=
                        usize::try_from(n).unwrap_or(usize::MAX);
                    continue;
                }
                None => {
                    return Err(super::MshError::Unsupported {
                        file: f.cursor().file().to_string(),
                        location: tloc,
                        message: format!(
                            "element type {etype} is unknown to drumvib, so its node count (needed to skip it in a binary file) is unknown; \
                             save the mesh in ASCII or without these elements"
                        ),
                    });
                }
            };
            let entity = kind.map(|_| b.entity(dim, etag));
            for _ in 0..n {
                let eloc = f.cursor().here();
                let tag = f.size("element tag")?;
                let mut nodes = [0u32; 4];
                for k in 0..nn {
                    let nloc = f.cursor().here();
                    let t = f.size("element node tag")?;
                    if kind.is_some() {
                        // every node tag must exist; a second-order element keeps its corners
                        let node = b.node_of(f.cursor(), nloc, t, tag)?;
                        if let Some(slot) = nodes.get_mut(k) {
                            *slot = node;
                        }
                    }
                }
                match (kind, entity) {
                    (Some(kind), Some(entity)) => {
                        check_distinct(f.cursor(), eloc, tag, &nodes[..kind.node_count()])?;
                        if corners.is_some() {
                            *b.mesh.corner_only.entry(etype).or_default() += 1;
                        }
                        b.mesh.elements.push(Element {
                            tag,
                            kind,
                            nodes,
                            entity,
                        });
                    }
                    _ => *b.mesh.skipped.entry(etype).or_default() += 1,
                }
            }
        }
        if read != total {
            return Err(f.cursor().invalid(
                hloc,
                format!(
                    "the $Elements header announces {total} elements but its blocks hold {read}"
                ),
            ));
        }
        Ok(())
    })?;
    c.expect_word("$EndElements")
}

/// An element may not use one node twice (it would have zero area and a singular
/// stiffness).
pub(crate) fn check_distinct(
    c: &Cursor<'_>,
    loc: super::Location,
    tag: u64,
    nodes: &[u32],
) -> Result<(), MshError> {
    for i in 0..nodes.len() {
        for j in i + 1..nodes.len() {
            if nodes[i] == nodes[j] {
                return Err(c.invalid(
                    loc,
                    format!("element {tag} uses the same node twice (a collapsed element); remove or fix it in the mesh"),
                ));
            }
        }
    }
    Ok(())
}
