//! `fem mesh-info MESH [--json PATH]`.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use fem::io::msh::{MshFormat, read_msh};
use fem::mesh::MeshSummary;

use crate::output::{print_stdout, write_atomic};

pub fn run(path: &Path, json: Option<&Path>) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let (mesh, format) = read_msh(path)?;
    let read_s = t0.elapsed().as_secs_f64();
    let s = MeshSummary::of(&mesh);
    print_stdout(&render(path, &format, read_s, &s));
    if let Some(j) = json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            file: String,
            format: &'a MshFormat,
            #[serde(flatten)]
            summary: &'a MeshSummary,
        }
        let text = serde_json::to_string_pretty(&Out {
            file: path.display().to_string(),
            format: &format,
            summary: &s,
        })
        .context("cannot serialise the summary")?;
        write_atomic(j, text.as_bytes())?;
        print_stdout(&format!("wrote {}\n", j.display()));
    }
    Ok(())
}

fn render(path: &Path, format: &MshFormat, read_s: f64, s: &MeshSummary) -> String {
    let mut o = String::new();
    // Writing to a String cannot fail.
    let _ = render_into(&mut o, path, format, read_s, s);
    o
}

fn render_into(
    o: &mut String,
    path: &Path,
    format: &MshFormat,
    read_s: f64,
    s: &MeshSummary,
) -> std::fmt::Result {
    writeln!(o, "{}: {format}, read in {read_s:.3} s", path.display())?;
    writeln!(o, "nodes     {}", s.nodes)?;
    writeln!(o, "elements  {} read", s.elements)?;
    for t in &s.element_types {
        match t.name {
            Some(n) if t.corner_nodes_only => writeln!(
                o,
                "  type {:>3} {:<9} {:>9}  (second order: read on its corner nodes, the others get no DOFs)",
                t.gmsh_type, n, t.count
            )?,
            Some(n) => writeln!(o, "  type {:>3} {:<9} {:>9}", t.gmsh_type, n, t.count)?,
            None => writeln!(
                o,
                "  type {:>3} {:<9} {:>9}  (skipped: not a shell, line or point element)",
                t.gmsh_type, "other", t.count
            )?,
        }
    }
    if s.groups.is_empty() {
        writeln!(o, "groups    none (the mesh has no physical groups)")?;
    } else {
        writeln!(o, "groups    {}", s.groups.len())?;
        writeln!(
            o,
            "  {:<24} {:>3} {:>5} {:>9} {:>9}",
            "name", "dim", "tag", "elements", "nodes"
        )?;
        for g in &s.groups {
            writeln!(
                o,
                "  {:<24} {:>3} {:>5} {:>9} {:>9}",
                g.name.as_deref().unwrap_or("(unnamed)"),
                g.dim,
                g.tag,
                g.elements,
                g.nodes
            )?;
        }
    }
    if let Some([lo, hi]) = s.bounding_box {
        writeln!(
            o,
            "bounding box  x [{:.4}, {:.4}]  y [{:.4}, {:.4}]  z [{:.4}, {:.4}] m",
            lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
        )?;
        writeln!(
            o,
            "size          {:.4} x {:.4} x {:.4} m",
            hi[0] - lo[0],
            hi[1] - lo[1],
            hi[2] - lo[2]
        )?;
    }
    writeln!(o, "shell area    {:.6} m^2", s.shell_area_m2)?;
    if let Some(q) = &s.quality {
        writeln!(
            o,
            "quality of {} shell elements (worst element tag in brackets)",
            q.elements
        )?;
        writeln!(
            o,
            "  aspect ratio   mean {:.3}  max {:.3} [{}]",
            q.mean_aspect_ratio, q.max_aspect_ratio.value, q.max_aspect_ratio.element_tag
        )?;
        writeln!(
            o,
            "  warping        max {:.3} deg [{}]",
            q.max_warping_deg.value, q.max_warping_deg.element_tag
        )?;
        writeln!(
            o,
            "  corner angle   min {:.2} deg [{}]  max {:.2} deg [{}]",
            q.min_angle_deg.value,
            q.min_angle_deg.element_tag,
            q.max_angle_deg.value,
            q.max_angle_deg.element_tag
        )?;
    }
    Ok(())
}
