//! `fem modal`.

use crate::{fem, fem_ok, scratch};

#[test]
fn clamped_cabinet_modes_with_json_vtu_and_matrix_market() {
    let dir = scratch("modal_cabinet");
    let json = dir.join("modes.json");
    let vtu = dir.join("modes.vtu");
    let mtx = dir.join("mtx");
    let stdout = fem_ok(&[
        "modal",
        "meshes/cabinet_2k.msh",
        "--modes",
        "4",
        "--fix",
        "feet",
        "--thickness",
        "0.7mm",
        "--section",
        "base_frame=1.5 mm",
        "--json",
        json.to_str().unwrap(),
        "--vtu",
        vtu.to_str().unwrap(),
        "--mtx",
        mtx.to_str().unwrap(),
    ]);
    for needle in [
        "frequency Hz",
        "rel.resid",
        "meff X",
        "Sturm count",
        "factorisation",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?}:\n{stdout}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let f: Vec<f64> = v["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(f.len(), 4);
    assert!(f.windows(2).all(|w| w[0] <= w[1]) && f[0] > 0.0, "{f:?}");
    assert_eq!(v["rigid_body_modes"], 0);
    for m in v["modes"].as_array().unwrap() {
        assert!(m["relative_residual"].as_f64().unwrap() < 1e-8);
        assert_eq!(m["effective_mass_fraction"].as_array().unwrap().len(), 3);
    }
    assert!(v["model"]["dofs"].as_u64().unwrap() > 10_000);
    assert!(v["timing_s"]["factorization"].as_f64().is_some());
    let text = std::fs::read_to_string(&vtu).unwrap();
    assert!(text.contains("mode_1 (") && text.contains("UnstructuredGrid"));
    let k = std::fs::read_to_string(mtx.join("K.mtx")).unwrap();
    assert!(k.starts_with("%%MatrixMarket matrix coordinate real symmetric"));
    let dofs = std::fs::read_to_string(mtx.join("dofs.csv")).unwrap();
    assert_eq!(
        dofs.lines().count() as u64,
        v["model"]["dofs"].as_u64().unwrap() + 1
    );
}

#[test]
fn free_free_reports_rigid_modes_apart() {
    let stdout = fem_ok(&[
        "modal",
        "meshes/cabinet_2k.msh",
        "--modes",
        "2",
        "--thickness",
        "1mm",
    ]);
    assert!(stdout.contains("rigid-body modes: 6"), "{stdout}");
    assert!(stdout.contains("free-free"), "{stdout}");
}

/// `--cutoff`: the modes below it, the same as those of a run asking for more, and the
/// cutoff in the JSON.
#[test]
fn a_cutoff_gives_the_modes_below_it() {
    let dir = scratch("modal_cutoff");
    let read_json = |json: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
    };
    let many = dir.join("many.json");
    fem_ok(&[
        "modal",
        "meshes/cabinet_2k.msh",
        "--modes",
        "10",
        "--json",
        many.to_str().unwrap(),
    ]);
    let below = dir.join("below.json");
    let stdout = fem_ok(&[
        "modal",
        "meshes/cabinet_2k.msh",
        "--cutoff",
        "58Hz",
        "--json",
        below.to_str().unwrap(),
    ]);
    let f = |v: &serde_json::Value| -> Vec<f64> {
        v["frequencies_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (all, cut) = (read_json(&many), read_json(&below));
    let expected: Vec<f64> = f(&all).into_iter().filter(|&x| x < 58.0).collect();
    assert!(!expected.is_empty() && expected.len() < 10, "{expected:?}");
    let got = f(&cut);
    assert_eq!(got.len(), expected.len(), "{got:?} vs {expected:?}");
    for (g, e) in got.iter().zip(&expected) {
        assert!((g - e).abs() < 1e-9 * e, "{g} vs {e}");
    }
    assert_eq!(cut["cutoff_hz"], 58.0);
    assert_eq!(all["cutoff_hz"], serde_json::Value::Null);
    assert!(
        stdout.contains(&format!("{} modes below 58 Hz", expected.len())),
        "{stdout}"
    );
}

#[test]
fn bad_input_is_refused_with_what_to_fix() {
    let cases: &[(&[&str], &str)] = &[
        (&["modal", "meshes/cabinet_2k.msh", "--fix", "legs"], "legs"),
        (
            &["modal", "meshes/cabinet_2k.msh", "--thickness", "0mm"],
            "thickness",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--thickness", "7 N/mm"],
            "length",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--fix", "feet:uw"],
            "uw",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--section", "lid=1mm"],
            "lid",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--fix", "feet:uz"],
            "node",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--cutoff=-3Hz"],
            "positive",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--cutoff", "5kHz"],
            "more than one run computes",
        ),
        (
            &["modal", "meshes/cabinet_2k.msh", "--cutoff", "3 mm"],
            "--cutoff",
        ),
        (
            &[
                "modal",
                "meshes/cabinet_2k.msh",
                "--cutoff",
                "50Hz",
                "--modes",
                "3",
            ],
            "cannot be used with",
        ),
    ];
    for (args, needle) in cases {
        let out = fem(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn a_sidecar_beside_the_mesh_supplies_sections_and_supports() {
    let dir = scratch("modal_sidecar");
    std::fs::copy(
        crate::root().join("meshes/cabinet_2k.msh"),
        dir.join("box.msh"),
    )
    .unwrap();
    std::fs::write(
        dir.join("box.toml"),
        "fix = [\"feet\"]\n[material]\nyoungs_modulus = \"206 GPa\"\n[sections]\ndefault = \"0.7 mm\"\nbase_frame = \"1.5 mm\"\n",
    )
    .unwrap();
    let mesh = dir.join("box.msh");
    let stdout = fem_ok(&["modal", mesh.to_str().unwrap(), "--modes", "2"]);
    assert!(
        stdout.contains("box.toml") && stdout.contains("supports: feet"),
        "{stdout}"
    );

    // A malformed sidecar names its line and column.
    std::fs::write(
        dir.join("box.toml"),
        "[sections]\ndefault = \"0.7 mm\"\nfix = [\"feet\"]\n",
    )
    .unwrap();
    let out = fem(&["modal", mesh.to_str().unwrap(), "--modes", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("box.toml: line 3, column 7"), "{stderr}");
}
