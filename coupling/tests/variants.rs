//! Machines other than the bundled one run end to end: a reduced body read from a file, a
//! rigid cabinet, friction dampers, no bushing, and a minimal file with only the required
//! keys; each writes its summary with the analyses it asked for.

use std::path::{Path, PathBuf};

use coupling::cabinet;
use coupling::machine::*;
use coupling::run::{self, Quiet, RunOptions};

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mesh_2k() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh")
}

/// The example on the 2k cabinet, 6 modes, 200 FRF points, an 8 s profile to 400 rpm.
fn small() -> Machine {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drum-washer/machine.toml");
    let mut m = Machine::load(&path).unwrap();
    let CabinetSource::Mesh(mc) = &mut m.cabinet.source else {
        panic!()
    };
    mc.mesh = mesh_2k();
    mc.modes = fem::reduce::ModeSelection::Count(6);
    let rpm = std::f64::consts::PI / 30.0;
    m.drum.profile = vec![
        (0.0, 0.0),
        (2.0, 60.0 * rpm),
        (7.0, 400.0 * rpm),
        (8.0, 400.0 * rpm),
    ];
    if let Some(f) = &mut m.analyses.frf {
        f.points = 200;
    }
    m
}

fn run_ok(m: &Machine, name: &str) -> serde_json::Value {
    let out = scratch(name).join("out");
    let r = run::run(
        m,
        &RunOptions {
            out: out.clone(),
            only: None,
            cache: None,
        },
        &Quiet,
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(out.join("summary.json").exists());
    for k in ["system_modes", "frf_peaks", "objectives"] {
        assert!(r.summary.get(k).is_some(), "{name}: no {k}");
    }
    for k in ["ob1_y_m", "ob2_z_m", "ob3_top_force_n"] {
        let v = r.summary["objectives"][k].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{name}: {k} = {v}");
    }
    r.summary
}

#[test]
fn reduced_body_from_a_file() {
    let m0 = small();
    let c = cabinet::prepare(&m0, None).unwrap();
    let dir = scratch("variant_body");
    let body = dir.join("cabinet.dvb");
    c.body.save(&body).unwrap();
    let mut m = m0.clone();
    m.cabinet.source = CabinetSource::Reduced { path: body };
    for i in &mut m.cabinet.interface {
        i.location = None;
    }
    let s = run_ok(&m, "variant_body_run");
    assert!(s["cabinet"]["body"].as_str().unwrap().starts_with("file"));
    // the body names its mesh, so the shapes and the hot spots are written too
    assert!(
        s["hot_spots"].as_array().is_some_and(|h| !h.is_empty()),
        "{}",
        s["notes"]
    );
    assert!(
        s["files"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f == "cabinet_modes.vtu")
    );
    // an interface name the body does not have is refused with its field
    let mut bad = m.clone();
    bad.cabinet.interface[0].name = "spring_top_middle".into();
    let e = cabinet::prepare(&bad, None).unwrap_err().to_string();
    assert!(
        e.contains("cabinet.interface[0].name") && e.contains("spring_top_left"),
        "{e}"
    );
}

#[test]
fn rigid_cabinet() {
    let mut m = small();
    m.cabinet.rigid = true;
    let s = run_ok(&m, "variant_rigid");
    assert!(s.get("rigid_cabinet").is_none());
    assert!(s.get("hot_spots").is_none());
    assert!(s["notes"].to_string().contains("hot spots: skipped"));
}

#[test]
fn friction_dampers_and_no_bushing() {
    let mut m = small();
    for d in &mut m.dampers {
        d.law = DamperLaw::Friction {
            friction: 30.0,
            velocity_scale: 0.005,
            damping: 50.0,
        };
    }
    run_ok(&m, "variant_friction");
    let mut m = small();
    m.bushings.clear();
    let s = run_ok(&m, "variant_no_bushing");
    // without the gasket the axial mode rests on the springs' pendulum stiffness alone
    let f1 = s["system_modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!(f1 > 0.3 && f1 < 1.6, "{f1}");
}

#[test]
fn minimal_file_runs_with_defaults() {
    let dir = scratch("variant_minimal");
    let text = format!(
        r#"[cabinet]
mesh = {mesh:?}
modes = 6

[[cabinet.interface]]
name = "top_left"
group = "spring_top_left"

[[cabinet.interface]]
name = "top_right"
group = "spring_top_right"

[[cabinet.interface]]
name = "bottom_left"
group = "damper_bottom_left"

[[cabinet.interface]]
name = "bottom_right"
group = "damper_bottom_right"

[tub]
mass = "30 kg"
centre_of_mass = [0, 0.45, 0]
inertia = [0.9, 0.8, 0.8]
markers = {{ hl = [0, 0.68, -0.2], hr = [0, 0.68, 0.2], dl = [0, 0.25, -0.1], dr = [0, 0.25, 0.1], f = [0.25, 0.45, 0] }}

[drum]
centre = [0, 0.45, 0]
mass = "5 kg"
axial_inertia = 0.3
transverse_inertia = 0.2
speed_profile = [[0, 0], [6, "300 rpm"], [7, "300 rpm"]]

[[spring]]
from = "tub.hl"
to = "cabinet.top_left"
stiffness = "7.5 N/mm"
preload = "200 N"

[[spring]]
from = "tub.hr"
to = "cabinet.top_right"
stiffness = "7.5 N/mm"
preload = "200 N"

[[damper]]
from = "tub.dl"
to = "cabinet.bottom_left"
damping = "0.15 N/(mm/s)"

[[damper]]
from = "tub.dr"
to = "cabinet.bottom_right"
damping = "0.15 N/(mm/s)"

[[bushing]]
from = "tub.f"
to = "ground"
at = [0.25, 0.45, 0]
stiffness = [3000, 1500, 1500, 20, 20, 20]

[analyses.frf]
points = 100
"#,
        mesh = mesh_2k().display().to_string()
    );
    let p = dir.join("machine.toml");
    std::fs::write(&p, text).unwrap();
    let m = Machine::load(&p).unwrap();
    // defaults: the reference study's unbalance, ground at the feet, 2 sweeps
    assert_eq!(m.drum.unbalance.len(), 1);
    assert!((m.drum.unbalance[0].mass - 0.3).abs() < 1e-12);
    let s = run_ok(&m, "variant_minimal_run");
    assert_eq!(s["frf_peaks"].as_array().unwrap().len(), 6 * 7);
}
