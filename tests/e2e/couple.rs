//! `couple check` and `couple run`: the bundled example validates; bad files are refused
//! with field and line and nothing written; a small machine (the 2k cabinet, a short
//! profile) runs end to end and writes every report, the second time from the cache.

use std::path::Path;
use std::process::{Command, Output};

use crate::{root, scratch};

const EXAMPLE: &str = include_str!("../../examples/drum-washer/machine.toml");

fn couple(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_couple"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the couple binary runs")
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

/// The example with an absolute mesh path (so the file can live anywhere), the 2k
/// cabinet, 6 fixed-interface modes, 300 FRF points and a 12 s profile to 600 rpm.
fn small_machine() -> String {
    let mesh = root().join("meshes/cabinet_2k.msh");
    let mut s = EXAMPLE.replace(
        "mesh = \"../../meshes/cabinet_10k.msh\"",
        &format!("mesh = {:?}", mesh.display().to_string()),
    );
    s = s.replace("modes = 20", "modes = 6");
    s = s.replace("points = 2000 ", "points = 300 ");
    let a = s.find("speed_profile = [").unwrap();
    let b = a + s[a..].find("\n]\n").unwrap() + 3;
    s.replace_range(
        a..b,
        "speed_profile = [[0, 0], [2, \"50 rpm\"], [4, \"50 rpm\"], [10, \"600 rpm\"], [12, \"600 rpm\"]]\n",
    );
    s
}

fn line_of(s: &str, prefix: &str) -> usize {
    s.lines()
        .position(|l| l.trim_start().starts_with(prefix))
        .unwrap()
        + 1
}

#[test]
fn check_accepts_the_example() {
    let o = couple(&["check", "examples/drum-washer/machine.toml"]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(out.contains(": ok") && out.contains("41.300 kg"), "{out}");
}

#[test]
fn bad_files_are_refused_with_field_and_line() {
    let dir = scratch("couple_bad");
    for (from, to, field, words) in [
        (
            "stiffness = \"7.5 N/mm\"",
            "stifness = \"7.5 N/mm\"",
            "spring[0].stifness",
            "did you mean",
        ),
        (
            "stiffness = \"7.5 N/mm\"",
            "stiffness = \"-7.5 N/mm\"",
            "spring[0].stiffness",
            "positive",
        ),
        (
            "to = \"cabinet.spring_top_left\"",
            "to = \"cabinet.spring_top_middle\"",
            "spring[0].to",
            "spring_top_middle",
        ),
        (
            "    [15, \"50 rpm\"],",
            "    [2, \"50 rpm\"],",
            "drum.speed_profile",
            "time",
        ),
    ] {
        let bad = EXAMPLE.replacen(from, to, 1);
        assert_ne!(bad, EXAMPLE, "{from}");
        let line = line_of(&bad, to.trim_start());
        let p = dir.join("machine.toml");
        std::fs::write(&p, &bad).unwrap();
        let o = couple(&["check", p.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{to}: {err}");
        assert!(
            err.contains(&format!("machine.toml:{line}:")),
            "{to}: line {line}: {err}"
        );
        assert!(err.contains(field), "{to}: {err}");
        assert!(
            err.to_lowercase().contains(&words.to_lowercase()),
            "{to}: {err}"
        );
    }
}

#[test]
fn missing_group_fails_the_run_and_writes_nothing() {
    let dir = scratch("couple_group");
    let bad = small_machine().replace("front = \"0.8 mm\"", "frontpanel = \"0.8 mm\"");
    let line = line_of(&bad, "frontpanel");
    let p = dir.join("machine.toml");
    std::fs::write(&p, &bad).unwrap();
    let out = dir.join("out");
    let o = couple(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-cache",
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(":{line}:")) && err.contains("cabinet.sections.frontpanel"),
        "{err}"
    );
    assert!(!out.exists(), "a failed run writes no output folder");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no staging folder left"
    );
    let o = couple(&["run", p.to_str().unwrap(), "--only", "bogus"]);
    assert!(text(&o.stderr).contains("modes, frf, transient, rigid, shapes"));
}

#[test]
fn small_machine_runs_end_to_end() {
    let dir = scratch("couple_run");
    let p = dir.join("machine.toml");
    std::fs::write(&p, small_machine()).unwrap();
    let out = dir.join("out");
    let cache = dir.join("cache");
    let args = [
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    let o = couple(&args);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    assert!(
        stdout.contains("OB1") && stdout.contains("OB4") && stdout.contains("rigid"),
        "{stdout}"
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "system_modes",
        "frf_peaks",
        "objectives",
        "timing_s",
        "rigid_cabinet",
        "files",
    ] {
        assert!(s.get(k).is_some(), "summary.json lacks {k}");
    }
    let m = &s["system_modes"][0];
    assert!(
        m["frequency_hz"].as_f64().unwrap() > 0.5 && m["damping_ratio"].as_f64().unwrap() > 0.0
    );
    for k in [
        "ob1_y_m",
        "ob2_z_m",
        "ob3_top_force_n",
        "ob4_bottom_force_n",
    ] {
        let v = s["objectives"][k].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{k} = {v}");
    }
    // one peak per channel and sweep case, the nominal design marked
    let peaks = s["frf_peaks"].as_array().unwrap();
    assert_eq!(peaks.len(), 6 * 7);
    assert_eq!(
        peaks.iter().filter(|p| p["parameter"] == "nominal").count(),
        6
    );
    for f in s["files"].as_array().unwrap() {
        let f = f.as_str().unwrap();
        let meta = std::fs::metadata(out.join(f)).unwrap();
        assert!(meta.len() > 0, "{f} is empty");
    }
    for f in [
        "transient.csv",
        "frf_nominal.csv",
        "frf_sweep_spring_stiffness.csv",
        "transient.svg",
        "frf_spring_stiffness.svg",
        "cabinet_modes.vtu",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let svg = std::fs::read_to_string(out.join("frf_damper_damping.svg")).unwrap();
    assert!(svg.starts_with("<?xml") || svg.starts_with("<svg"));
    assert!(
        svg.contains("c = 0.25 N/(mm/s)") && svg.contains("Frequency") || svg.contains("frequency")
    );
    // both VTK files read back in vtkio, with their fields
    for (f, fields) in [
        ("cabinet_modes.vtu", None),
        (
            "hot_spots.vtu",
            Some(["peak_von_mises_pa", "time_of_peak_s", "hot_spot_rank"]),
        ),
    ] {
        let vtk = vtkio::Vtk::import(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("{f}: an unstructured grid")
        };
        let vtkio::model::Piece::Inline(p) = &pieces[0] else {
            panic!("{f}: inline piece")
        };
        assert!(p.num_points() > 1000 && p.cells.num_cells() > 1000, "{f}");
        if let Some(names) = fields {
            let have: Vec<String> = p
                .data
                .cell
                .iter()
                .map(|a| match a {
                    vtkio::model::Attribute::DataArray(d) => d.name.clone(),
                    vtkio::model::Attribute::Field { name, .. } => name.clone(),
                })
                .collect();
            for n in names {
                assert!(have.iter().any(|h| h == n), "{f}: {n} not in {have:?}");
            }
        } else {
            assert!(!p.data.point.is_empty(), "{f}");
        }
    }
    // the second run reads the reduction from the cache
    let o = couple(&args);
    assert!(o.status.success());
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        s["cabinet"]["body"].as_str().unwrap().starts_with("cache"),
        "{}",
        s["cabinet"]
    );
    assert!(Path::new(&cache).read_dir().unwrap().count() == 1);
}
