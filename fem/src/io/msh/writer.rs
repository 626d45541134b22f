//! MSH 4.1 ASCII writer.
//!
//! Nodes are written in the block of their entity (the one the reader saw them in); nodes
//! without one (from MSH 2.2 files or built by hand) go to the lowest-dimension entity of
//! an element that uses them, and unused nodes to an extra surface entity without groups.
//! Entity tags are made unique per dimension if needed. Bounding boxes are computed from
//! the entity's nodes; bounding-entity lists are written empty (a mesh-only file).

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::Path;

use crate::mesh::Mesh;

use super::MshError;

/// Write `mesh` as MSH 4.1 ASCII. Writes the whole text to `out`.
///
/// # Errors
/// Only the errors of `out`.
pub fn write_msh41<W: Write>(mesh: &Mesh, mut out: W) -> std::io::Result<()> {
    let ne = mesh.entities.len();
    // Unique (dim, tag) for every entity.
    let mut seen: HashMap<(u8, i32), ()> = HashMap::new();
    let mut tags: Vec<i32> = Vec::with_capacity(ne);
    let mut next_free: BTreeMap<u8, i32> = BTreeMap::new();
    for e in &mesh.entities {
        *next_free.entry(e.dim).or_insert(1) = next_free
            .get(&e.dim)
            .copied()
            .unwrap_or(1)
            .max(e.tag.saturating_add(1));
    }
    for e in &mesh.entities {
        let mut t = e.tag;
        if seen.contains_key(&(e.dim, t)) {
            let nf = next_free.get_mut(&e.dim).expect("filled above");
            t = *nf;
            *nf += 1;
        }
        seen.insert((e.dim, t), ());
        tags.push(t);
    }

    // Entity of each node.
    let mut node_entity: Vec<u32> = mesh.node_entity.clone();
    node_entity.resize(mesh.nodes.len(), u32::MAX);
    let mut ent = mesh.entities.clone();
    for e in &mesh.elements {
        let d = mesh.entities[e.entity as usize].dim;
        for &n in e.node_indices() {
            let cur = node_entity[n as usize];
            if cur == u32::MAX
                || (mesh.node_entity.get(n as usize) == Some(&u32::MAX)
                    && ent[cur as usize].dim > d)
            {
                node_entity[n as usize] = e.entity;
            }
        }
    }
    if node_entity.contains(&u32::MAX) {
        // Nodes no element uses go to a surface entity of their own without physical
        // tags, so that they join no group when read back.
        let tag = ent
            .iter()
            .filter(|e| e.dim == 2)
            .map(|e| e.tag)
            .max()
            .unwrap_or(0)
            .saturating_add(1);
        ent.push(crate::mesh::Entity {
            dim: 2,
            tag,
            physical_tags: Vec::new(),
        });
        tags.push(tag);
        let fallback = (ent.len() - 1) as u32;
        for v in node_entity.iter_mut().filter(|v| **v == u32::MAX) {
            *v = fallback;
        }
    }
    let ne = ent.len();

    let mut nodes_of: Vec<Vec<u32>> = vec![Vec::new(); ne];
    for (i, &e) in node_entity.iter().enumerate() {
        nodes_of[e as usize].push(i as u32);
    }
    let bbox = |ei: usize| -> [f64; 6] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut any = false;
        let mut grow = |p: &nalgebra::Point3<f64>| {
            any = true;
            for k in 0..3 {
                b[k] = b[k].min(p[k]);
                b[k + 3] = b[k + 3].max(p[k]);
            }
        };
        for &n in &nodes_of[ei] {
            grow(&mesh.nodes[n as usize]);
        }
        for e in mesh.elements.iter().filter(|e| e.entity as usize == ei) {
            for &n in e.node_indices() {
                grow(&mesh.nodes[n as usize]);
            }
        }
        if any { b } else { [0.0; 6] }
    };

    writeln!(out, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
    if !mesh.physical_names.is_empty() {
        writeln!(out, "$PhysicalNames\n{}", mesh.physical_names.len())?;
        for ((d, t), name) in &mesh.physical_names {
            writeln!(out, "{d} {t} \"{}\"", name.replace('"', "'"))?;
        }
        writeln!(out, "$EndPhysicalNames")?;
    }
    let dims: Vec<Vec<usize>> = (0..=3u8)
        .map(|d| (0..ne).filter(|&i| ent[i].dim == d).collect())
        .collect();
    writeln!(out, "$Entities")?;
    writeln!(
        out,
        "{} {} {} {}",
        dims[0].len(),
        dims[1].len(),
        dims[2].len(),
        dims[3].len()
    )?;
    for d in 0..=3u8 {
        for &i in &dims[d as usize] {
            let b = bbox(i);
            let e = &ent[i];
            let phys = e
                .physical_tags
                .iter()
                .map(|p| format!(" {p}"))
                .collect::<String>();
            if d == 0 {
                writeln!(
                    out,
                    "{} {} {} {} {}{}",
                    tags[i],
                    g(b[0]),
                    g(b[1]),
                    g(b[2]),
                    e.physical_tags.len(),
                    phys
                )?;
            } else {
                writeln!(
                    out,
                    "{} {} {} {} {} {} {} {}{} 0",
                    tags[i],
                    g(b[0]),
                    g(b[1]),
                    g(b[2]),
                    g(b[3]),
                    g(b[4]),
                    g(b[5]),
                    e.physical_tags.len(),
                    phys
                )?;
            }
        }
    }
    writeln!(out, "$EndEntities")?;

    let blocks: Vec<usize> = (0..ne).filter(|&i| !nodes_of[i].is_empty()).collect();
    let (tmin, tmax) = mesh
        .node_tags
        .iter()
        .fold((u64::MAX, 0), |(a, b), &t| (a.min(t), b.max(t)));
    let (tmin, tmax) = if mesh.nodes.is_empty() {
        (0, 0)
    } else {
        (tmin, tmax)
    };
    writeln!(
        out,
        "$Nodes\n{} {} {} {}",
        blocks.len(),
        mesh.nodes.len(),
        tmin,
        tmax
    )?;
    for &i in &blocks {
        writeln!(out, "{} {} 0 {}", ent[i].dim, tags[i], nodes_of[i].len())?;
        for &n in &nodes_of[i] {
            writeln!(out, "{}", mesh.node_tags[n as usize])?;
        }
        for &n in &nodes_of[i] {
            let p = mesh.nodes[n as usize];
            writeln!(out, "{} {} {}", g(p.x), g(p.y), g(p.z))?;
        }
    }
    writeln!(out, "$EndNodes")?;

    // Element blocks: consecutive runs of (entity, kind) in file order keep the order.
    let mut runs: Vec<(u32, crate::mesh::ElementKind, Vec<usize>)> = Vec::new();
    for (k, e) in mesh.elements.iter().enumerate() {
        match runs.last_mut() {
            Some((en, kd, v)) if *en == e.entity && *kd == e.kind => v.push(k),
            _ => runs.push((e.entity, e.kind, vec![k])),
        }
    }
    let (emin, emax) = mesh
        .elements
        .iter()
        .fold((u64::MAX, 0), |(a, b), e| (a.min(e.tag), b.max(e.tag)));
    let (emin, emax) = if mesh.elements.is_empty() {
        (0, 0)
    } else {
        (emin, emax)
    };
    writeln!(
        out,
        "$Elements\n{} {} {} {}",
        runs.len(),
        mesh.elements.len(),
        emin,
        emax
    )?;
    for (en, kind, ks) in &runs {
        let e = &ent[*en as usize];
        writeln!(
            out,
            "{} {} {} {}",
            e.dim,
            tags[*en as usize],
            kind.gmsh_type(),
            ks.len()
        )?;
        for &k in ks {
            let el = &mesh.elements[k];
            write!(out, "{}", el.tag)?;
            for &n in el.node_indices() {
                write!(out, " {}", mesh.node_tags[n as usize])?;
            }
            writeln!(out)?;
        }
    }
    writeln!(out, "$EndElements")?;
    Ok(())
}

/// Shortest text that reads back as the same `f64` (Rust's `Display` for floats
/// round-trips exactly).
fn g(v: f64) -> String {
    format!("{v}")
}

/// Write `mesh` as MSH 4.1 ASCII to `path`, atomically: the text goes to a temporary file
/// beside it that is renamed into place only when complete.
///
/// # Errors
/// [`MshError::Io`] naming the file.
pub fn write_msh41_file(mesh: &Mesh, path: impl AsRef<Path>) -> Result<(), MshError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let io = |action: &'static str| {
        let name = name.clone();
        move |source| MshError::Io {
            file: name,
            action,
            source,
        }
    };
    let tmp = path.with_extension("msh.partial");
    {
        let f = std::fs::File::create(&tmp).map_err(io("cannot create the output file"))?;
        let mut w = std::io::BufWriter::new(f);
        write_msh41(mesh, &mut w).map_err(io("cannot write the mesh"))?;
        w.flush().map_err(io("cannot write the mesh"))?;
    }
    std::fs::rename(&tmp, path).map_err(io("cannot move the finished file into place"))
}
