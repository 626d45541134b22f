//! `fem mesh-info`.

use crate::{fem, fem_ok, root, scratch};

#[test]
fn summarises_the_bundled_cabinet_and_writes_json() {
    let dir = scratch("mesh_info_json");
    let json = dir.join("cabinet.json");
    let stdout = fem_ok(&[
        "mesh-info",
        "meshes/cabinet_2k.msh",
        "--json",
        json.to_str().unwrap(),
    ]);
    let expected: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("meshes/cabinet_2k.expected.json")).unwrap(),
    )
    .unwrap();
    let nodes = expected["num_nodes"].as_u64().unwrap();
    let node_line = format!("nodes     {nodes}");
    for needle in [
        node_line.as_str(),
        "quad",
        "feet",
        "spring_top_left",
        "shell area",
        "corner angle",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["nodes"].as_u64(), Some(nodes));
    assert_eq!(v["format"]["version"], "4.1");
    let area = v["shell_area_m2"].as_f64().unwrap();
    let want = expected["total_area"].as_f64().unwrap();
    assert!((area - want).abs() < 1e-9 * want, "{area} vs {want}");
    let groups = v["groups"].as_array().unwrap();
    let feet = groups.iter().find(|g| g["name"] == "feet").unwrap();
    assert_eq!(feet["nodes"], 4);
    assert!(v["quality"]["min_angle_deg"]["value"].as_f64().unwrap() > 30.0);
}

#[test]
fn reads_every_encoding_and_reports_skipped_types() {
    for f in [
        "plate_v22_ascii",
        "plate_v22_bin",
        "plate_v41_ascii",
        "plate_v41_bin",
        "box_tet_v41_ascii",
    ] {
        let path = format!("fem/tests/data/msh/{f}.msh");
        let out = fem(&["mesh-info", &path]);
        assert!(
            out.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = fem(&["mesh-info", "fem/tests/data/msh/box_tet_v41_ascii.msh"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("type   4") && stdout.contains("skipped"),
        "{stdout}"
    );
}

#[test]
fn malformed_files_fail_with_the_line_and_a_nonzero_exit() {
    let out = fem(&[
        "mesh-info",
        "fem/tests/data/msh/bad_number_nodes_v41_ascii.msh",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad_number_nodes_v41_ascii.msh: line 50"),
        "{stderr}"
    );
    assert!(stderr.contains("0.2.5e"), "{stderr}");
    assert!(out.stdout.is_empty());

    let out = fem(&[
        "mesh-info",
        "fem/tests/data/msh/bad_truncated_nodes_v41_bin.msh",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("byte offset"), "{stderr}");

    let out = fem(&["mesh-info", "no/such/file.msh"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/file.msh"));
}

#[test]
fn a_failed_run_leaves_no_json() {
    let dir = scratch("mesh_info_fail");
    let json = dir.join("out.json");
    let out = fem(&[
        "mesh-info",
        "fem/tests/data/msh/bad_count_elements_v41_ascii.msh",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(!json.exists());
}
