//! The Gmsh reader against real Gmsh output (fixtures made with the gmsh Python API, their
//! expected values taken from the API, not from the files), hand-written files for each
//! pitfall, malformed files, and write/read round trips.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use fem::io::msh::{Location, MshError, parse_msh, read_msh, write_msh41};
use fem::mesh::{Element, ElementKind, Entity, Mesh};
use nalgebra::Point3;
use proptest::prelude::*;
use serde_json::Value;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/msh")
}

fn meshes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes")
}

/// Every `<name>.expected.json` of a folder that describes a readable file.
fn good_fixtures(dir: &Path) -> Vec<(PathBuf, Value)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !name.ends_with(".expected.json") || name.starts_with("bad_") {
            continue;
        }
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let file = dir.join(v["file"].as_str().unwrap());
        out.push((file, v));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(!out.is_empty(), "no fixtures in {}", dir.display());
    out
}

/// Check one mesh against the values gmsh's API gave for it.
fn check_against_expected(file: &Path, mesh: &Mesh, v: &Value) {
    let ctx = file.display().to_string();
    assert_eq!(
        mesh.nodes.len() as u64,
        v["num_nodes"].as_u64().unwrap(),
        "{ctx}: nodes"
    );
    let is_v22 = v["msh_version"].as_str() == Some("2.2");
    // Element records by type: read types are counted once per distinct element (2.2
    // repeats an element once per physical group), skipped ones as records.
    let counts = mesh.counts();
    let mut read_by_type: BTreeMap<i32, usize> = BTreeMap::new();
    // second-order elements are read as their first-order kind (on their corner nodes) and
    // counted by their own type in `corner_only`
    let second = |k: ElementKind| -> usize {
        mesh.corner_only
            .iter()
            .filter(|&(&t, _)| ElementKind::from_gmsh_type_corners(t) == Some(k))
            .map(|(_, &n)| n)
            .sum()
    };
    for (k, n) in [
        (ElementKind::Point, counts.points),
        (ElementKind::Line, counts.lines),
        (ElementKind::Triangle, counts.triangles),
        (ElementKind::Quad, counts.quads),
    ] {
        let n = n - second(k);
        if n > 0 {
            read_by_type.insert(k.gmsh_type(), n);
        }
    }
    read_by_type.extend(mesh.corner_only.iter().map(|(&t, &n)| (t, n)));
    for (t, n) in v["elements_by_type"].as_object().unwrap() {
        let t: i32 = t.parse().unwrap();
        let n = n.as_u64().unwrap() as usize;
        let read_as = ElementKind::from_gmsh_type(t).or(ElementKind::from_gmsh_type_corners(t));
        match read_as {
            Some(_) if is_v22 => {
                let got = read_by_type.get(&t).copied().unwrap_or(0);
                assert!(
                    got <= n && got > 0,
                    "{ctx}: type {t}: {got} distinct of {n} records"
                );
            }
            Some(_) => assert_eq!(read_by_type.get(&t).copied(), Some(n), "{ctx}: type {t}"),
            None => assert_eq!(
                mesh.skipped.get(&t).copied(),
                Some(n),
                "{ctx}: skipped type {t}"
            ),
        }
    }
    for t in read_by_type.keys() {
        assert!(
            v["elements_by_type"].get(t.to_string()).is_some(),
            "{ctx}: type {t} not expected"
        );
    }
    // Groups: count, elements and distinct nodes.
    let groups = v["physical_groups"].as_array().unwrap();
    assert_eq!(mesh.groups.len(), groups.len(), "{ctx}: number of groups");
    for g in groups {
        let dim = g["dim"].as_u64().unwrap() as u8;
        let tag = g["tag"].as_i64().unwrap() as i32;
        let ours = mesh
            .groups
            .iter()
            .find(|x| x.dim == dim && x.tag == tag)
            .unwrap_or_else(|| panic!("{ctx}: group {dim}/{tag} missing"));
        assert_eq!(
            ours.name.as_deref(),
            g["name"].as_str(),
            "{ctx}: name of {dim}/{tag}"
        );
        // Elements of other types (tets, third-order) are skipped, so compare elements
        // only where every element of the group is of a read type; second-order elements
        // keep only their corner nodes, so their groups have fewer nodes than Gmsh counts.
        let read = |t: i32| {
            ElementKind::from_gmsh_type(t).is_some()
                || ElementKind::from_gmsh_type_corners(t).is_some()
        };
        let types = v["elements_by_type"].as_object().unwrap();
        let skipped_any = types.keys().any(|t| !read(t.parse().unwrap()));
        if !skipped_any {
            assert_eq!(
                ours.elements.len() as u64,
                g["num_elements"].as_u64().unwrap(),
                "{ctx}: elements of group {:?}",
                ours.name
            );
            let theirs = g["num_nodes"].as_u64().unwrap();
            if mesh.corner_only.is_empty() {
                assert_eq!(
                    ours.nodes.len() as u64,
                    theirs,
                    "{ctx}: nodes of group {:?}",
                    ours.name
                );
            } else {
                assert!(
                    (ours.nodes.len() as u64) < theirs || g["dim"].as_u64() == Some(0),
                    "{ctx}: corner nodes of group {:?}: {} of {theirs}",
                    ours.name,
                    ours.nodes.len()
                );
            }
        }
    }
    // Point groups: the node tag and its coordinates.
    if let Some(pg) = v["point_group_nodes"].as_object() {
        for (name, list) in pg {
            let g = mesh.group(name).unwrap();
            let want: BTreeSet<u64> = list
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n["node_tag"].as_u64().unwrap())
                .collect();
            let got: BTreeSet<u64> = g
                .nodes
                .iter()
                .map(|&i| mesh.node_tags[i as usize])
                .collect();
            assert_eq!(got, want, "{ctx}: nodes of point group {name}");
            for n in list.as_array().unwrap() {
                let i = mesh.node_index(n["node_tag"].as_u64().unwrap()).unwrap() as usize;
                for k in 0..3 {
                    let x = n["xyz"][k].as_f64().unwrap();
                    assert!(
                        (mesh.nodes[i][k] - x).abs() <= 1e-12 * (1.0 + x.abs()),
                        "{ctx}: {name} coord {k}"
                    );
                }
            }
        }
    }
    // Bounding box and area.
    let (lo, hi) = mesh.bounding_box().unwrap();
    for k in 0..3 {
        let wlo = v["bounding_box"]["min"][k].as_f64().unwrap();
        let whi = v["bounding_box"]["max"][k].as_f64().unwrap();
        assert!(
            (lo[k] - wlo).abs() < 1e-12 && (hi[k] - whi).abs() < 1e-12,
            "{ctx}: bounding box"
        );
    }
    let area = v["total_area"].as_f64().unwrap();
    let skipped_2d = v["elements_by_type"]
        .as_object()
        .unwrap()
        .keys()
        .any(|t| matches!(t.parse::<i32>().unwrap(), 20..=25));
    if !skipped_2d {
        let ours = mesh.shell_area();
        assert!(
            (ours - area).abs() <= 1e-10 * area.max(1e-30),
            "{ctx}: area {ours} vs {area}"
        );
    }
}

#[test]
fn gmsh_fixtures_match_the_gmsh_api() {
    for (file, v) in good_fixtures(&data_dir()) {
        let (mesh, format) = read_msh(&file).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(format.version, v["msh_version"].as_str().unwrap());
        assert_eq!(format.binary, v["binary"].as_bool().unwrap());
        check_against_expected(&file, &mesh, &v);
    }
}

#[test]
fn bundled_cabinet_meshes_match_the_gmsh_api() {
    for (file, v) in good_fixtures(&meshes_dir()) {
        if !file.exists() {
            panic!(
                "{} is listed by its .expected.json but missing",
                file.display()
            );
        }
        let (mesh, _) = read_msh(&file).unwrap_or_else(|e| panic!("{e}"));
        check_against_expected(&file, &mesh, &v);
        for g in [
            "front",
            "back",
            "left",
            "right",
            "top",
            "feet",
            "spring_top_left",
            "spring_top_right",
            "damper_bottom_left",
            "damper_bottom_right",
        ] {
            let grp = mesh
                .group(g)
                .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            match g {
                "feet" => assert_eq!(grp.nodes.len(), 4),
                g if g.starts_with("spring") || g.starts_with("damper") => {
                    assert_eq!(grp.nodes.len(), 1)
                }
                _ => assert!(!grp.elements.is_empty()),
            }
        }
    }
}

/// A canonical, order-free view of a mesh: nodes by tag, elements by tag, groups by
/// (dim, tag) with node and element tags.
/// A group's name, element tags and node tags.
type CanonGroup = (Option<String>, BTreeSet<u64>, BTreeSet<u64>);

#[derive(Debug, PartialEq)]
struct Canon {
    nodes: BTreeMap<u64, [f64; 3]>,
    elements: BTreeMap<u64, (ElementKind, Vec<u64>)>,
    groups: BTreeMap<(u8, i32), CanonGroup>,
    skipped: BTreeMap<i32, usize>,
}

/// Compare two canonical meshes, coordinates to `tol` (ASCII files print 16 significant
/// digits, so they differ from binary ones in the last bit), and report the first
/// difference only.
fn assert_same(a: &Canon, b: &Canon, tol: f64, what: &str) {
    assert_eq!(a.nodes.len(), b.nodes.len(), "{what}: node count");
    for ((ta, pa), (tb, pb)) in a.nodes.iter().zip(&b.nodes) {
        assert_eq!(ta, tb, "{what}: node tags");
        for k in 0..3 {
            assert!(
                (pa[k] - pb[k]).abs() <= tol * (1.0 + pa[k].abs()),
                "{what}: node {ta}: {pa:?} vs {pb:?}"
            );
        }
    }
    assert_eq!(a.elements.len(), b.elements.len(), "{what}: element count");
    for (ea, eb) in a.elements.iter().zip(&b.elements) {
        assert_eq!(ea, eb, "{what}: elements");
    }
    assert_eq!(
        a.groups.keys().collect::<Vec<_>>(),
        b.groups.keys().collect::<Vec<_>>(),
        "{what}: groups"
    );
    for (k, ga) in &a.groups {
        assert!(ga == &b.groups[k], "{what}: group {k:?} differs");
    }
    assert_eq!(a.skipped, b.skipped, "{what}: skipped");
}

fn canon(m: &Mesh, with_skipped: bool) -> Canon {
    Canon {
        nodes: m
            .node_tags
            .iter()
            .zip(&m.nodes)
            .map(|(&t, p)| (t, [p.x, p.y, p.z]))
            .collect(),
        elements: m
            .elements
            .iter()
            .map(|e| {
                (
                    e.tag,
                    (
                        e.kind,
                        e.node_indices()
                            .iter()
                            .map(|&i| m.node_tags[i as usize])
                            .collect(),
                    ),
                )
            })
            .collect(),
        groups: m
            .groups
            .iter()
            .map(|g| {
                (
                    (g.dim, g.tag),
                    (
                        g.name.clone(),
                        g.elements
                            .iter()
                            .map(|&e| m.elements[e as usize].tag)
                            .collect(),
                        g.nodes.iter().map(|&n| m.node_tags[n as usize]).collect(),
                    ),
                )
            })
            .collect(),
        skipped: if with_skipped {
            m.skipped.clone()
        } else {
            BTreeMap::new()
        },
    }
}

#[test]
fn the_four_encodings_of_one_model_read_the_same() {
    let dir = data_dir();
    let read = |n: &str| read_msh(dir.join(n)).unwrap().0;
    let a41 = canon(&read("plate_v41_ascii.msh"), true);
    assert_same(
        &a41,
        &canon(&read("plate_v41_bin.msh"), true),
        1e-15,
        "4.1 binary",
    );
    let a22 = canon(&read("plate_v22_ascii.msh"), true);
    assert_same(
        &a22,
        &canon(&read("plate_v22_bin.msh"), true),
        1e-15,
        "2.2 binary",
    );
    // 2.2 and 4.1 agree on nodes and groups (by node tags).
    assert_eq!(a41.nodes, a22.nodes);
    let node_sets = |c: &Canon| {
        c.groups
            .iter()
            .map(|(k, v)| (*k, v.0.clone(), v.2.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(node_sets(&a41), node_sets(&a22));
}

#[test]
fn several_physical_tags_per_entity_agree_between_2_2_and_4_1() {
    let dir = data_dir();
    let m41 = read_msh(dir.join("multiphys_v41_ascii.msh")).unwrap().0;
    let m22 = read_msh(dir.join("multiphys_v22_ascii.msh")).unwrap().0;
    // 2.2 wrote each element once per group (470 records); we keep one of each.
    assert_eq!(m41.elements.len(), m22.elements.len());
    for name in [
        "plate_quad",
        "shell_all",
        "thick_panel",
        "plate_tri",
        "hole",
        "edges",
    ] {
        let a = m41.group(name).unwrap();
        let b = m22.group(name).unwrap();
        assert_eq!(a.elements.len(), b.elements.len(), "{name}");
        let ta: BTreeSet<u64> = a.nodes.iter().map(|&i| m41.node_tags[i as usize]).collect();
        let tb: BTreeSet<u64> = b.nodes.iter().map(|&i| m22.node_tags[i as usize]).collect();
        assert_eq!(ta, tb, "{name}");
    }
    let all = m41.group("shell_all").unwrap().elements.len();
    assert_eq!(
        all,
        m41.group("plate_quad").unwrap().elements.len()
            + m41.group("plate_tri").unwrap().elements.len()
    );
}

#[test]
fn malformed_fixtures_give_the_documented_line_or_offset() {
    let dir = data_dir();
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !(name.starts_with("bad_") && name.ends_with(".expected.json")) {
            continue;
        }
        n += 1;
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let file = dir.join(v["file"].as_str().unwrap());
        let err = read_msh(&file).expect_err(&name);
        let msg = err.to_string();
        assert!(msg.contains(v["file"].as_str().unwrap()), "{msg}");
        match (
            err.location(),
            v.get("accept_lines"),
            v.get("accept_byte_offsets"),
        ) {
            (Some(Location::Line(l)), Some(r), _) => {
                let (a, b) = (
                    r[0].as_u64().unwrap() as usize,
                    r[1].as_u64().unwrap() as usize,
                );
                assert!(
                    (a..=b).contains(&l),
                    "{name}: line {l} not in {a}..={b}: {msg}"
                );
            }
            (Some(Location::Offset(o)), _, Some(r)) => {
                let (a, b) = (
                    r[0].as_u64().unwrap() as usize,
                    r[1].as_u64().unwrap() as usize,
                );
                assert!(
                    (a..=b).contains(&o),
                    "{name}: offset {o} not in {a}..={b}: {msg}"
                );
            }
            other => panic!("{name}: unexpected location {other:?}: {msg}"),
        }
        if let Some(found) = v["found"].as_str()
            && v["kind"] == "bad_number"
        {
            assert!(msg.contains(found), "{msg}");
        }
    }
    assert!(n >= 4);
}

// ---------------------------------------------------------------- hand-written pitfalls

const PLATE41: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
$PhysicalNames\n3\n2 7 \"plate\"\n0 9 \"corner\"\n1 4 \"edge\"\n$EndPhysicalNames\n\
$Entities\n1 1 1 0\n\
5 0 0 0 1 9\n\
3 0 0 0 1 0 0 1 4 2 5 -6\n\
1 0 0 0 1 1 0 2 7 8 0\n\
$EndEntities\n\
$Nodes\n3 6 10 60\n\
0 5 0 1\n50\n0 0 0\n\
1 3 0 2\n60\n20\n1 0 0\n0.5 0 0\n\
2 1 0 3\n30\n40\n10\n1 1 0\n0 1 0\n0.5 1 0\n\
$EndNodes\n\
$Elements\n3 4 1 4\n\
0 5 15 1\n4 50\n\
1 3 1 1\n3 50 20\n\
2 1 3 2\n1 50 20 10 40\n2 20 60 30 10\n\
$EndElements\n";

#[test]
fn sparse_unordered_tags_and_lowest_dimension_node_blocks() {
    let (m, _) = parse_msh(PLATE41.as_bytes(), "plate.msh").unwrap();
    assert_eq!(m.nodes.len(), 6);
    // The surface group has all 6 nodes although 3 of them sit in point/curve blocks.
    let plate = m.group("plate").unwrap();
    assert_eq!(plate.nodes.len(), 6);
    assert_eq!(plate.elements.len(), 2);
    // Entity 1 has two physical tags (7 and 8): group 8 has no name but exists.
    let g8 = m.group("8").unwrap();
    assert_eq!(g8.elements.len(), 2);
    assert_eq!(g8.name, None);
    // Node tags are mapped through a table: element 1 is 50, 20, 10, 40.
    let e = &m.elements.iter().find(|e| e.tag == 1).unwrap();
    let tags: Vec<u64> = e
        .node_indices()
        .iter()
        .map(|&i| m.node_tags[i as usize])
        .collect();
    assert_eq!(tags, [50, 20, 10, 40]);
    assert_eq!(
        m.nodes[m.node_index(10).unwrap() as usize],
        Point3::new(0.5, 1.0, 0.0)
    );
    assert_eq!(m.group("corner").unwrap().nodes.len(), 1);
    assert_eq!(m.group("edge").unwrap().nodes.len(), 2);
    assert!((m.shell_area() - 1.0).abs() < 1e-15);
}

#[test]
fn groups_by_name_or_number_and_helpful_misses() {
    let (m, _) = parse_msh(PLATE41.as_bytes(), "plate.msh").unwrap();
    assert_eq!(m.group("7").unwrap().name.as_deref(), Some("plate"));
    let err = m.group("lid").unwrap_err().to_string();
    assert!(
        err.contains("lid") && err.contains("plate") && err.contains("corner"),
        "{err}"
    );
}

#[test]
fn point_group_without_a_point_element_uses_the_entity_node_block() {
    let text = PLATE41.replace(
        "$Elements\n3 4 1 4\n0 5 15 1\n4 50\n",
        "$Elements\n2 3 1 3\n",
    );
    let (m, _) = parse_msh(text.as_bytes(), "p.msh").unwrap();
    let corner = m.group("corner").unwrap();
    assert_eq!(corner.elements.len(), 0);
    assert_eq!(corner.nodes.len(), 1);
    assert_eq!(m.node_tags[corner.nodes[0] as usize], 50);
}

#[test]
fn unknown_sections_and_element_types_are_skipped_and_counted() {
    let text = PLATE41
        .replace(
            "$Nodes\n",
            "$Comments\nthis mentions $Nodes and 1 2 3\n$EndComments\n$Nodes\n",
        )
        .replace(
            "$Elements\n3 4 1 4\n",
            "$Elements\n4 5 1 9\n2 1 21 1\n9 50 20 10 40 60 30 50 20 10 40\n",
        )
        + "$NodeData\n1\n\"u\"\n$EndNodeData\n";
    let (m, _) = parse_msh(text.as_bytes(), "p.msh").unwrap();
    assert_eq!(m.skipped.get(&21), Some(&1));
    assert_eq!(m.elements.len(), 4);
    assert!(m.corner_only.is_empty());
    assert_eq!(
        m.skipped_description(),
        "1 10-node triangles (Gmsh type 21)"
    );
}

#[test]
fn second_order_elements_are_read_on_their_corner_nodes() {
    // a 6-node triangle (type 9) and an 8-node quadrangle (type 16): Gmsh lists the corner
    // nodes first, the mid-side nodes after them
    let text = PLATE41.replace(
        "$Elements\n3 4 1 4\n",
        "$Elements\n5 6 1 11\n2 1 9 1\n9 50 20 10 40 60 30\n2 1 16 1\n11 50 20 10 40 60 30 50 20\n",
    );
    let (m, _) = parse_msh(text.as_bytes(), "p.msh").unwrap();
    assert_eq!(m.elements.len(), 6);
    assert_eq!(m.corner_only.get(&9), Some(&1));
    assert_eq!(m.corner_only.get(&16), Some(&1));
    assert!(m.skipped.is_empty());
    let tri = m.elements.iter().find(|e| e.tag == 9).unwrap();
    let quad = m.elements.iter().find(|e| e.tag == 11).unwrap();
    assert_eq!(tri.kind, ElementKind::Triangle);
    assert_eq!(quad.kind, ElementKind::Quad);
    let tags = |e: &fem::mesh::Element| -> Vec<u64> {
        e.node_indices()
            .iter()
            .map(|&i| m.node_tags[i as usize])
            .collect()
    };
    assert_eq!(tags(tri), [50, 20, 10]);
    assert_eq!(tags(quad), [50, 20, 10, 40]);
    let s = fem::mesh::MeshSummary::of(&m);
    let of = |t: i32| s.element_types.iter().find(|c| c.gmsh_type == t).unwrap();
    assert!(of(9).read && of(9).corner_nodes_only && of(9).count == 1);
    assert!(!of(3).corner_nodes_only && of(3).count == 2);
    // a mid-side node tag must still exist
    let bad = PLATE41.replace(
        "$Elements\n3 4 1 4\n",
        "$Elements\n4 5 1 9\n2 1 9 1\n9 50 20 10 40 60 99\n",
    );
    let e = parse_msh(bad.as_bytes(), "p.msh").unwrap_err().to_string();
    assert!(e.contains("99"), "{e}");
}

/// Byte builder for hand-made binary files in either byte order.
struct Bin {
    out: Vec<u8>,
    be: bool,
}
impl Bin {
    fn text(&mut self, s: &str) -> &mut Self {
        self.out.extend_from_slice(s.as_bytes());
        self
    }
    fn i(&mut self, v: i32) -> &mut Self {
        self.out.extend_from_slice(&if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        });
        self
    }
    fn s(&mut self, v: u64) -> &mut Self {
        self.out.extend_from_slice(&if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        });
        self
    }
    fn d(&mut self, v: f64) -> &mut Self {
        self.out.extend_from_slice(&if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        });
        self
    }
}

fn quad41_binary(be: bool) -> Vec<u8> {
    let mut b = Bin {
        out: Vec::new(),
        be,
    };
    b.text("$MeshFormat\n4.1 1 8\n")
        .i(1)
        .text("\n$EndMeshFormat\n");
    b.text("$PhysicalNames\n1\n2 3 \"sq\"\n$EndPhysicalNames\n");
    b.text("$Entities\n").s(0).s(0).s(1).s(0);
    b.i(1)
        .d(0.0)
        .d(0.0)
        .d(0.0)
        .d(2.0)
        .d(1.0)
        .d(0.0)
        .s(1)
        .i(3)
        .s(0);
    b.text("\n$EndEntities\n$Nodes\n").s(1).s(4).s(7).s(10);
    b.i(2).i(1).i(0).s(4).s(10).s(7).s(8).s(9);
    for (x, y) in [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)] {
        b.d(x).d(y).d(0.0);
    }
    b.text("\n$EndNodes\n$Elements\n").s(1).s(1).s(5).s(5);
    b.i(2).i(1).i(3).s(1).s(5).s(10).s(7).s(8).s(9);
    b.text("\n$EndElements\n");
    b.out
}

fn quad22_binary(be: bool) -> Vec<u8> {
    let mut b = Bin {
        out: Vec::new(),
        be,
    };
    b.text("$MeshFormat\n2.2 1 8\n")
        .i(1)
        .text("\n$EndMeshFormat\n$Nodes\n4\n");
    for (t, x, y) in [(10, 0.0, 0.0), (7, 2.0, 0.0), (8, 2.0, 1.0), (9, 0.0, 1.0)] {
        b.i(t).d(x).d(y).d(0.0);
    }
    b.text("\n$EndNodes\n$Elements\n1\n")
        .i(3)
        .i(1)
        .i(2)
        .i(5)
        .i(3)
        .i(1)
        .i(10)
        .i(7)
        .i(8)
        .i(9);
    b.text("\n$EndElements\n");
    b.out
}

#[test]
fn binary_files_in_both_byte_orders() {
    for be in [false, true] {
        for bytes in [quad41_binary(be), quad22_binary(be)] {
            let (m, f) = parse_msh(&bytes, "sq.msh").unwrap_or_else(|e| panic!("be={be}: {e}"));
            assert!(f.binary);
            assert_eq!(f.big_endian, be);
            assert_eq!(m.nodes.len(), 4);
            assert_eq!(m.counts().quads, 1);
            assert!((m.shell_area() - 2.0).abs() < 1e-15);
            assert_eq!(m.group("3").unwrap().nodes.len(), 4);
        }
    }
}

#[test]
fn binary_truncation_reports_a_byte_offset_anywhere() {
    let full = quad41_binary(false);
    for cut in 0..full.len() - 1 {
        match parse_msh(&full[..cut], "cut.msh") {
            Err(e) => {
                if let Some(Location::Offset(o)) = e.location() {
                    assert!(o <= cut, "offset {o} past the cut {cut}");
                }
            }
            // A cut between two sections leaves a shorter valid file.
            Ok(_) => assert!(
                full[..cut].trim_ascii_end().ends_with(b"$EndMeshFormat")
                    || full[..cut].trim_ascii_end().ends_with(b"$EndPhysicalNames")
                    || full[..cut].trim_ascii_end().ends_with(b"$EndEntities")
                    || full[..cut].trim_ascii_end().ends_with(b"$EndNodes"),
                "a file cut at byte {cut} inside a section was accepted"
            ),
        }
    }
}

#[test]
fn ascii_errors_name_the_line_and_what_was_expected() {
    let cases: &[(&str, &str, usize, &str)] = &[
        (
            "$MeshFormat\n4.0 0 8\n$EndMeshFormat\n",
            "4.0",
            2,
            "4.1 or 2.2",
        ),
        ("hello\n", "hello", 1, "$MeshFormat"),
        (
            "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n2 1 0 1\n1\n0 nan 0\n$EndNodes\n",
            "node 1",
            7,
            "not a finite number",
        ),
        ("", "", 1, "empty"),
        (
            "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n2 1 0 1\n1\n0 0 x\n$EndNodes\n",
            "x",
            8,
            "node z coordinate",
        ),
        (
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n$EndNodes\n$Elements\n1\n1 3 2 0 1 1 2 3 4\n$EndElements\n",
            "node 2",
            10,
            "not in $Nodes",
        ),
        (
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n2\n1 0 0 0\n1 1 0 0\n$EndNodes\n",
            "twice",
            7,
            "unique",
        ),
        (
            "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1 2\n2 1 0 1\n1\n0 0 0\n$EndNodes\n",
            "2 nodes",
            5,
            "blocks hold 1",
        ),
        (
            "$MeshFormat\n4.1 2 8\n$EndMeshFormat\n",
            "2",
            2,
            "file type",
        ),
        ("$MeshFormat\n4.1 1 4\n", "4", 2, "data size"),
        (
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Foo\n1 2 3\n",
            "$EndFoo",
            4,
            "closing",
        ),
        (
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 plate\n$EndPhysicalNames\n",
            "plate",
            6,
            "double quotes",
        ),
        (
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 1 1 0\n$EndNodes\n$Elements\n1\n1 2 2 0 1 1 2 2\n$EndElements\n",
            "same node",
            12,
            "collapsed",
        ),
    ];
    for (text, needle, line, what) in cases {
        let err = parse_msh(text.as_bytes(), "case.msh").expect_err(text);
        let msg = err.to_string();
        assert_eq!(err.location(), Some(Location::Line(*line)), "{msg}");
        assert!(msg.starts_with("case.msh: "), "{msg}");
        assert!(
            msg.contains(needle) && msg.contains(what),
            "{msg} (wanted {needle:?} and {what:?})"
        );
    }
}

#[test]
fn gzip_is_read_transparently() {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(PLATE41.as_bytes()).unwrap();
    let (m, f) = parse_msh(&gz.finish().unwrap(), "p.msh.gz").unwrap();
    assert!(f.gzip);
    assert_eq!(m.nodes.len(), 6);
}

// ---------------------------------------------------------------- round trips

fn round_trip(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_msh41(m, &mut buf).unwrap();
    parse_msh(&buf, "round-trip.msh")
        .unwrap_or_else(|e| panic!("{e}\n{}", String::from_utf8_lossy(&buf)))
        .0
}

#[test]
fn every_fixture_survives_write_and_read() {
    for (file, _) in good_fixtures(&data_dir()) {
        let (m, _) = read_msh(&file).unwrap();
        assert_same(
            &canon(&m, false),
            &canon(&round_trip(&m), false),
            0.0,
            &file.display().to_string(),
        );
    }
}

fn arb_mesh() -> impl Strategy<Value = Mesh> {
    (1usize..40, 0usize..30, 1usize..5, any::<u64>()).prop_map(|(nn, ne, ngroups, seed)| {
        // A small deterministic generator from the seed keeps shrinking simple.
        let mut s = seed | 1;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut t = 0u64;
        let mut tags: Vec<u64> = (0..nn)
            .map(|_| {
                t += 1 + next() % 5;
                t
            })
            .collect();
        // Shuffle the tags so they are unordered.
        for i in (1..tags.len()).rev() {
            tags.swap(i, (next() % (i as u64 + 1)) as usize);
        }
        let nodes: Vec<Point3<f64>> = (0..nn)
            .map(|_| {
                let f = |v: u64| (v % 2_000_001) as f64 * 1e-3 - 1000.0 + (v % 7) as f64 / 3.0;
                Point3::new(f(next()), f(next()), f(next()))
            })
            .collect();
        let mut entities = Vec::new();
        for g in 0..ngroups {
            let dim = (next() % 3) as u8;
            let phys = if next() % 3 == 0 {
                vec![]
            } else {
                vec![10 + g as i32, 100 + (next() % 3) as i32]
            };
            entities.push(Entity {
                dim,
                tag: g as i32 + 1,
                physical_tags: phys,
            });
        }
        let mut elements = Vec::new();
        for k in 0..ne {
            let ent = (next() % ngroups as u64) as u32;
            let kind = match entities[ent as usize].dim {
                0 => ElementKind::Point,
                1 => ElementKind::Line,
                _ if next() % 2 == 0 => ElementKind::Triangle,
                _ => ElementKind::Quad,
            };
            if kind.node_count() > nn {
                continue;
            }
            // Distinct nodes.
            let mut picked: Vec<u32> = Vec::new();
            while picked.len() < kind.node_count() {
                let c = (next() % nn as u64) as u32;
                if !picked.contains(&c) {
                    picked.push(c);
                }
            }
            let mut ns = [0u32; 4];
            ns[..picked.len()].copy_from_slice(&picked);
            elements.push(Element {
                tag: 1000 + 3 * k as u64,
                kind,
                nodes: ns,
                entity: ent,
            });
        }
        let mut m = Mesh {
            node_entity: vec![u32::MAX; nn],
            nodes,
            node_tags: tags,
            elements,
            entities,
            ..Default::default()
        };
        for e in &m.entities {
            for &p in &e.physical_tags {
                if p < 100 {
                    m.physical_names.insert((e.dim, p), format!("group {p}"));
                }
            }
        }
        m.resolve_groups();
        m
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_meshes_round_trip(m in arb_mesh()) {
        let back = round_trip(&m);
        assert_same(&canon(&m, false), &canon(&back, false), 0.0, "random mesh");
    }

    /// Random corruption of real files never panics: it is read or refused with an error.
    #[test]
    fn corrupted_files_never_panic(
        which in 0usize..4,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        cut in any::<usize>(),
    ) {
        let name = ["plate_v41_ascii.msh", "plate_v41_bin.msh", "plate_v22_ascii.msh", "plate_v22_bin.msh"][which];
        let mut bytes = std::fs::read(data_dir().join(name)).unwrap();
        for (pos, b) in edits {
            let n = bytes.len();
            bytes[pos % n] = b;
        }
        let n = bytes.len();
        bytes.truncate(n - cut % (n / 4));
        let _ = parse_msh(&bytes, name);
    }
}

#[test]
fn errors_display_without_location_for_io() {
    let err = read_msh("/nonexistent/dir/cabinet.msh").unwrap_err();
    assert!(matches!(err, MshError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/dir/cabinet.msh"));
}

#[test]
fn partitioned_and_parametric_files_read_like_plain_ones() {
    // Gmsh may renumber nodes between these writes, so groups are compared by the
    // coordinates of their nodes (rounded to 1e-9 m).
    let dir = data_dir();
    let groups = |n: &str| {
        let m = read_msh(dir.join(n)).unwrap().0;
        m.groups
            .iter()
            .map(|g| {
                let pts: BTreeSet<[i64; 3]> = g
                    .nodes
                    .iter()
                    .map(|&i| {
                        let p = m.nodes[i as usize];
                        [p.x, p.y, p.z].map(|v| (v * 1e9).round() as i64)
                    })
                    .collect();
                ((g.dim, g.tag), (g.elements.len(), pts))
            })
            .collect::<BTreeMap<_, _>>()
    };
    let reference = groups("partitioned_v22_ascii.msh");
    assert_eq!(reference.len(), 3);
    for f in [
        "partitioned_v41_ascii.msh",
        "partitioned_v41_bin.msh",
        "parametric_v41_ascii.msh",
        "parametric_v41_bin.msh",
    ] {
        let g = groups(f);
        for (k, (ne, pts)) in &reference {
            assert!(!pts.is_empty(), "group {k:?} is empty in the 2.2 file");
            assert_eq!(&g[k].0, ne, "{f}: elements of group {k:?}");
            assert_eq!(&g[k].1, pts, "{f}: nodes of group {k:?}");
        }
    }
}

#[test]
fn vtu_of_the_cabinet_has_every_shell_element_and_field() {
    use fem::io::vtk::{Field, cell_count, write_vtu};
    let (m, _) = read_msh(meshes_dir().join("cabinet_2k.msh")).unwrap();
    let disp: Vec<[f64; 3]> = m.nodes.iter().map(|p| [p.y, 0.0, -p.x]).collect();
    let nc = cell_count(&m);
    let area: Vec<f64> = m.shell_elements().map(|(_, e)| m.element_area(e)).collect();
    let mut buf = Vec::new();
    write_vtu(
        &m,
        &[
            Field::PointVector("mode_1", &disp),
            Field::CellScalar("area", &area),
        ],
        &mut buf,
    )
    .unwrap();
    let text = String::from_utf8(buf.clone()).unwrap();
    assert!(text.contains(&format!(
        "NumberOfPoints=\"{}\" NumberOfCells=\"{nc}\"",
        m.nodes.len()
    )));
    assert!(text.contains("Name=\"mode_1\" NumberOfComponents=\"3\""));
    if let Ok(dir) = std::env::var("DRUMVIB_KEEP_VTU") {
        std::fs::write(Path::new(&dir).join("cabinet_2k.vtu"), &buf).unwrap();
    }
    // A field of the wrong length is refused.
    let err = write_vtu(&m, &[Field::CellScalar("bad", &area[1..])], Vec::new()).unwrap_err();
    assert!(err.to_string().contains("bad"));
}
