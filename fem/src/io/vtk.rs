//! VTK XML unstructured-grid files (`.vtu`) that ParaView opens: the shell elements of a
//! mesh with point fields (mode shapes as displacement vectors, to be drawn with "Warp By
//! Vector") and cell fields (thickness, stresses, group tags).
//!
//! Data arrays are written inline as base64 of raw little-endian values preceded by a
//! 64-bit byte count (`format="binary"`, `header_type="UInt64"`), the layout VTK's own
//! writers use without compression (VTK file formats, "XML File Formats", Kitware).

use std::io::Write;

use crate::mesh::{ElementKind, Mesh};

/// A field to write: a name and values per point or per cell.
#[derive(Debug, Clone, Copy)]
pub enum Field<'a> {
    /// One 3-vector per mesh node (by dense node index).
    PointVector(&'a str, &'a [[f64; 3]]),
    /// One scalar per mesh node.
    PointScalar(&'a str, &'a [f64]),
    /// One scalar per written cell (the shell elements, in mesh order).
    CellScalar(&'a str, &'a [f64]),
    /// One integer per written cell.
    CellInt(&'a str, &'a [i64]),
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding.
pub fn base64(data: &[u8]) -> String {
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(B64[(n >> 18) as usize & 63] as char);
        out.push(B64[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 {
            B64[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if chunk.len() > 2 {
            B64[n as usize & 63] as char
        } else {
            '='
        });
    }
    out
}

fn array<W: Write>(
    out: &mut W,
    ty: &str,
    name: &str,
    ncomp: usize,
    bytes: &[u8],
) -> std::io::Result<()> {
    let mut payload = (bytes.len() as u64).to_le_bytes().to_vec();
    payload.extend_from_slice(bytes);
    writeln!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{ncomp}\" format=\"binary\">",
        xml_escape(name)
    )?;
    writeln!(out, "          {}", base64(&payload))?;
    writeln!(out, "        </DataArray>")
}

fn f64_bytes(v: impl IntoIterator<Item = f64>) -> Vec<u8> {
    v.into_iter().flat_map(f64::to_le_bytes).collect()
}

fn i64_bytes(v: impl IntoIterator<Item = i64>) -> Vec<u8> {
    v.into_iter().flat_map(i64::to_le_bytes).collect()
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Number of cells [`write_vtu`] writes for `mesh` (its triangles and quads).
pub fn cell_count(mesh: &Mesh) -> usize {
    mesh.shell_elements().count()
}

/// Write the shell elements of `mesh` with `fields` as a `.vtu` document.
///
/// # Errors
/// The errors of `out`, or `InvalidInput` if a field has the wrong length.
pub fn write_vtu<W: Write>(mesh: &Mesh, fields: &[Field<'_>], mut out: W) -> std::io::Result<()> {
    let cells: Vec<_> = mesh.shell_elements().map(|(_, e)| e).collect();
    let np = mesh.nodes.len();
    let nc = cells.len();
    for f in fields {
        let (name, len, want) = match f {
            Field::PointVector(n, v) => (n, v.len(), np),
            Field::PointScalar(n, v) => (n, v.len(), np),
            Field::CellScalar(n, v) => (n, v.len(), nc),
            Field::CellInt(n, v) => (n, v.len(), nc),
        };
        if len != want {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("field '{name}' has {len} values, {want} expected"),
            ));
        }
    }
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(out, "  <UnstructuredGrid>")?;
    writeln!(
        out,
        "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">"
    )?;
    writeln!(out, "      <Points>")?;
    array(
        &mut out,
        "Float64",
        "Points",
        3,
        &f64_bytes(mesh.nodes.iter().flat_map(|p| [p.x, p.y, p.z])),
    )?;
    writeln!(out, "      </Points>")?;
    writeln!(out, "      <Cells>")?;
    let conn = i64_bytes(
        cells
            .iter()
            .flat_map(|e| e.node_indices().iter().map(|&i| i64::from(i))),
    );
    array(&mut out, "Int64", "connectivity", 1, &conn)?;
    let mut off = 0i64;
    let offsets = i64_bytes(cells.iter().map(|e| {
        off += e.kind.node_count() as i64;
        off
    }));
    array(&mut out, "Int64", "offsets", 1, &offsets)?;
    let types: Vec<u8> = cells
        .iter()
        .map(|e| match e.kind {
            ElementKind::Triangle => 5u8,
            _ => 9u8,
        })
        .collect();
    array(&mut out, "UInt8", "types", 1, &types)?;
    writeln!(out, "      </Cells>")?;
    writeln!(out, "      <PointData>")?;
    for f in fields {
        match f {
            Field::PointVector(n, v) => array(
                &mut out,
                "Float64",
                n,
                3,
                &f64_bytes(v.iter().flatten().copied()),
            )?,
            Field::PointScalar(n, v) => {
                array(&mut out, "Float64", n, 1, &f64_bytes(v.iter().copied()))?
            }
            _ => {}
        }
    }
    writeln!(out, "      </PointData>")?;
    writeln!(out, "      <CellData>")?;
    let tags: Vec<i64> = cells.iter().map(|e| e.tag as i64).collect();
    array(&mut out, "Int64", "element_tag", 1, &i64_bytes(tags))?;
    for f in fields {
        match f {
            Field::CellScalar(n, v) => {
                array(&mut out, "Float64", n, 1, &f64_bytes(v.iter().copied()))?
            }
            Field::CellInt(n, v) => array(&mut out, "Int64", n, 1, &i64_bytes(v.iter().copied()))?,
            _ => {}
        }
    }
    writeln!(out, "      </CellData>")?;
    writeln!(out, "    </Piece>")?;
    writeln!(out, "  </UnstructuredGrid>")?;
    writeln!(out, "</VTKFile>")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
