//! MSH 2.2 sections. Element lines carry their tags (physical, elementary, partitions);
//! the physical tag is per element, and an element that belongs to several physical groups
//! is written once per group, so copies are merged here.

use nalgebra::Point3;

use super::cursor::Cursor;
use super::v4::check_distinct;
use super::{Builder, Location, MshError, capacity, gmsh_type_node_count};
use crate::mesh::{Element, ElementKind};

/// `$Nodes`: a count, then `tag x y z` (ASCII) or `int tag, double x, y, z` (binary).
pub(crate) fn nodes(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    let n = c.ascii_count("the number of nodes")?;
    let cap = capacity(c, n, 4);
    b.mesh.nodes.reserve(cap);
    b.mesh.node_tags.reserve(cap);
    b.mesh.node_entity.reserve(cap);
    b.tag_to_index.reserve(cap);
    if c.binary {
        c.line_end()?;
    }
    for _ in 0..n {
        let loc = c.here();
        let (tag, x, y, z) = if c.binary {
            let tag = c.bin_i32("node tag")?;
            (
                i64::from(tag),
                c.bin_f64("node x coordinate")?,
                c.bin_f64("node y coordinate")?,
                c.bin_f64("node z coordinate")?,
            )
        } else {
            (
                c.ascii_int("node tag")?,
                c.ascii_float("node x coordinate")?,
                c.ascii_float("node y coordinate")?,
                c.ascii_float("node z coordinate")?,
            )
        };
        let tag = u64::try_from(tag)
            .map_err(|_| c.invalid(loc, format!("node tag {tag} is negative")))?;
        b.add_node(c, loc, tag, Point3::new(x, y, z), u32::MAX)?;
    }
    b.nodes_seen = true;
    c.expect_word("$EndNodes")
}

struct RawElement {
    loc: Location,
    tag: u64,
    etype: i32,
    tags: Vec<i64>,
    nodes: Vec<u64>,
}

/// `$Elements`: ASCII lines `tag type ntags tags... nodes...`, or binary groups of
/// `type, count, ntags` headers followed by `count` records of `tag, tags..., nodes...`.
pub(crate) fn elements(c: &mut Cursor<'_>, b: &mut Builder) -> Result<(), MshError> {
    let total = c.ascii_count("the number of elements")?;
    b.v2_elements.reserve(capacity(c, total, 8));
    let mut read = 0u64;
    if c.binary {
        c.line_end()?;
        while read < total {
            let hloc = c.here();
            let etype = c.bin_i32("element type of a binary element header")?;
            let count = c.bin_i32("number of elements following the header")?;
            let ntags = c.bin_i32("number of tags per element")?;
            if count < 0 || ntags < 0 {
                return Err(c.invalid(
                    hloc,
                    format!("element header with negative count {count} or tag count {ntags}"),
                ));
            }
            let nn = gmsh_type_node_count(etype).ok_or_else(|| MshError::Unsupported {
                file: c.file().to_string(),
                location: hloc,
                message: format!(
                    "element type {etype} is unknown to drumvib, so its node count (needed to skip it in a binary file) is unknown"
                ),
            })?;
            for _ in 0..count {
                let loc = c.here();
                let tag = c.bin_i32("element tag")?;
                let mut tags = Vec::with_capacity(capacity(c, ntags as u64, 4));
                for _ in 0..ntags {
                    tags.push(i64::from(c.bin_i32("element tag list entry")?));
                }
                let mut nodes = Vec::with_capacity(nn);
                for _ in 0..nn {
                    let t = c.bin_i32("element node tag")?;
                    nodes.push(
                        u64::try_from(t)
                            .map_err(|_| c.invalid(loc, format!("node tag {t} is negative")))?,
                    );
                }
                let tag = u64::try_from(tag)
                    .map_err(|_| c.invalid(loc, format!("element tag {tag} is negative")))?;
                add(
                    c,
                    b,
                    RawElement {
                        loc,
                        tag,
                        etype,
                        tags,
                        nodes,
                    },
                )?;
            }
            read = read.saturating_add(count as u64);
        }
        if read != total {
            return Err(c.invalid(
                c.location(),
                format!("the $Elements header announces {total} elements but the binary groups hold {read}"),
            ));
        }
    } else {
        for _ in 0..total {
            let loc = c.here();
            let tag = c.ascii_count("element tag")?;
            let tloc = c.here();
            let etype = c.ascii_int("element type")?;
            let etype = i32::try_from(etype)
                .map_err(|_| c.invalid(tloc, format!("element type {etype} is out of range")))?;
            let ntags = c.ascii_count("number of element tags")?;
            let mut tags = Vec::with_capacity(capacity(c, ntags, 2));
            for _ in 0..ntags {
                tags.push(c.ascii_int("element tag list entry")?);
            }
            let nodes = match gmsh_type_node_count(etype) {
                Some(nn) => {
                    let mut nodes = Vec::with_capacity(nn);
                    for _ in 0..nn {
                        nodes.push(c.ascii_count("element node tag")?);
                    }
                    nodes
                }
                None => {
                    c.skip_line();
                    Vec::new()
                }
            };
            add(
                c,
                b,
                RawElement {
                    loc,
                    tag,
                    etype,
                    tags,
                    nodes,
                },
            )?;
        }
    }
    c.expect_word("$EndElements")
}

fn add(c: &Cursor<'_>, b: &mut Builder, r: RawElement) -> Result<(), MshError> {
    let corners = ElementKind::from_gmsh_type_corners(r.etype);
    let Some(kind) = ElementKind::from_gmsh_type(r.etype).or(corners) else {
        *b.mesh.skipped.entry(r.etype).or_default() += 1;
        return Ok(());
    };
    let mut nodes = [0u32; 4];
    for (j, &t) in r.nodes.iter().enumerate() {
        // every node tag must exist; a second-order element keeps its corners
        let node = b.node_of(c, r.loc, t, r.tag)?;
        if let Some(slot) = nodes.get_mut(j) {
            *slot = node;
        }
    }
    check_distinct(c, r.loc, r.tag, &nodes[..kind.node_count()])?;
    let physical = r.tags.first().copied().unwrap_or(0);
    let elementary = r.tags.get(1).copied().unwrap_or(0);
    let to_i32 = |v: i64, what: &str| {
        i32::try_from(v).map_err(|_| c.invalid(r.loc, format!("{what} {v} is out of range")))
    };
    let physical = to_i32(physical, "physical tag")?;
    let elementary = to_i32(elementary, "elementary tag")?;
    let key = (kind, nodes, elementary);
    if let Some(&i) = b.v2_seen.get(&key) {
        // The same element again, for another physical group.
        if physical != 0 {
            b.v2_elements[i].3.push(physical);
        }
        return Ok(());
    }
    b.v2_seen.insert(key, b.v2_elements.len());
    if corners.is_some() {
        *b.mesh.corner_only.entry(r.etype).or_default() += 1;
    }
    let phys = if physical != 0 {
        vec![physical]
    } else {
        Vec::new()
    };
    b.v2_elements.push((
        Element {
            tag: r.tag,
            kind,
            nodes,
            entity: 0,
        },
        kind.dimension(),
        elementary,
        phys,
    ));
    Ok(())
}
