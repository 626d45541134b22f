//! The coupled machine: the reference study's qualitative findings on the default machine
//! (computed, then asserted), the transient at constant speed against the frequency
//! response, the rigid-cabinet limit, the reduction cache, mesh-group errors with their
//! line, atomic output folders and the VTK of the cabinet shapes read back by vtkio.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use coupling::analysis::frf::{self, FrfResult};
use coupling::analysis::transient;
use coupling::cabinet::{self, CabinetBody, Provenance};
use coupling::machine::*;
use coupling::report::OutputDir;
use coupling::run::{self, Analysis, Quiet, RunOptions};
use coupling::system::{CabinetModel, Design};
use multibody::Interpolation;

const EXAMPLE: &str = include_str!("../../examples/drum-washer/machine.toml");
const RPM: f64 = std::f64::consts::PI / 30.0;

fn example_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drum-washer/machine.toml")
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The default machine and its cabinet, reduced once for the whole test binary.
fn default_machine() -> &'static (Machine, CabinetBody) {
    static M: OnceLock<(Machine, CabinetBody)> = OnceLock::new();
    M.get_or_init(|| {
        let m = Machine::load(&example_path()).unwrap();
        let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reduction-cache");
        let c = cabinet::prepare(&m, Some(&cache)).unwrap();
        (m, c)
    })
}

fn nominal_frf() -> &'static FrfResult {
    static R: OnceLock<FrfResult> = OnceLock::new();
    R.get_or_init(|| {
        let (m, c) = default_machine();
        frf::run(
            m,
            CabinetModel::Flexible(c),
            m.analyses.frf.as_ref().unwrap(),
        )
        .unwrap()
    })
}

fn band_max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// The cases of a sweep, in value order: (value, case index).
fn sweep(r: &FrfResult, p: SweepParameter) -> Vec<(f64, usize)> {
    let mut v: Vec<(f64, usize)> = r
        .cases
        .iter()
        .enumerate()
        .filter(|(_, c)| c.case.parameter == Some(p))
        .map(|(i, c)| (c.case.value.unwrap(), i))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(v.len() >= 3, "the default machine sweeps three values");
    v
}

fn mode_hz(r: &FrfResult, case: usize, dominant: &str) -> f64 {
    r.cases[case]
        .modes
        .iter()
        .find(|m| m.dominant == dominant)
        .unwrap_or_else(|| panic!("no mode dominated by {dominant}"))
        .frequency_hz
}

fn peak_of(r: &FrfResult, case: usize, channel: usize) -> (f64, f64) {
    let (f, a, _) = frf::peak(&r.frequencies_hz, &r.cases[case].amplitude[channel]);
    (f, a)
}

#[test]
fn default_machine_is_a_front_loader() {
    let (m, c) = default_machine();
    // the cabinet's first fixed-interface mode with the feet clamped: 30-60 Hz
    let f1 = c.body.fixed_interface_hz[0];
    assert!((30.0..60.0).contains(&f1), "first cabinet mode {f1} Hz");
    let r = nominal_frf();
    // the six rigid-body suspension modes of the tub in 1-10 Hz
    let susp: Vec<f64> = r.cases[0]
        .modes
        .iter()
        .filter(|md| md.tub_share > 0.5)
        .map(|md| md.frequency_hz)
        .collect();
    assert_eq!(susp.len(), 6, "{susp:?}");
    assert!(susp.iter().all(|f| (1.0..10.0).contains(f)), "{susp:?}");
    assert!(m.springs.len() == 2 && m.dampers.len() == 2);
}

/// Fig. 5: the suspension resonance rises with the spring stiffness, and so do the spring
/// force and the displacement peaks.
#[test]
fn stiffness_raises_the_resonance_and_the_spring_force() {
    let r = nominal_frf();
    let ks = sweep(r, SweepParameter::SpringStiffness);
    for w in ks.windows(2) {
        let (a, b) = (w[0].1, w[1].1);
        for (ch, dominant) in [(0, "tub Y (vertical)"), (1, "tub Z (lateral)")] {
            let (fa, fb) = (mode_hz(r, a, dominant), mode_hz(r, b, dominant));
            assert!(fb > fa * 1.02, "{dominant}: {fa} -> {fb} Hz");
            let (pa, pb) = (peak_of(r, a, ch).0, peak_of(r, b, ch).0);
            assert!(pb > pa, "channel {ch} response peak {pa} -> {pb} Hz");
        }
        let spring = |i: usize| {
            r.springs
                .clone()
                .map(|c| band_max(&r.cases[i].amplitude[c]))
                .fold(0.0, f64::max)
        };
        assert!(
            spring(b) > 1.1 * spring(a),
            "spring force {} -> {}",
            spring(a),
            spring(b)
        );
    }
}

/// Fig. 6: damping does not move the resonance (within 2 %) but lowers its peak; the damper
/// force grows with damping.
#[test]
fn damping_lowers_the_peaks_not_the_resonance() {
    let r = nominal_frf();
    let cs = sweep(r, SweepParameter::DamperDamping);
    let nominal = 0;
    for (ch, dominant) in [(0, "tub Y (vertical)"), (1, "tub Z (lateral)")] {
        let f0 = mode_hz(r, nominal, dominant);
        for &(c, i) in &cs {
            let f = mode_hz(r, i, dominant);
            assert!(
                (f / f0 - 1.0).abs() < 0.02,
                "{dominant} at c = {c}: {f} vs {f0} Hz"
            );
        }
        for w in cs.windows(2) {
            let (a, b) = (peak_of(r, w[0].1, ch).1, peak_of(r, w[1].1, ch).1);
            assert!(
                b < 0.9 * a,
                "channel {ch}: peak {a} -> {b} with more damping"
            );
        }
    }
    // the lateral response peak itself stays put (the dampers stand nearly vertical)
    let fz0 = peak_of(r, nominal, 1).0;
    for &(c, i) in &cs {
        let fz = peak_of(r, i, 1).0;
        assert!(
            (fz / fz0 - 1.0).abs() < 0.02,
            "Z peak at c = {c}: {fz} vs {fz0} Hz"
        );
    }
    let damper = |i: usize| {
        r.dampers
            .clone()
            .map(|c| band_max(&r.cases[i].amplitude[c]))
            .fold(0.0, f64::max)
    };
    for w in cs.windows(2) {
        assert!(damper(w[1].1) > 1.2 * damper(w[0].1));
    }
}

/// A transient at constant drum speed settles to the frequency response at that speed:
/// within 1 % wherever the response is linear (at 150 rpm, next to the suspension
/// resonances, the 0.3 kg unbalance drives the tub 4 mm and geometric nonlinearity shifts
/// the amplitude by up to 3 %, so there the check uses a tenth of the unbalance).
#[test]
fn constant_speed_transient_settles_to_the_frf() {
    let (m, c) = default_machine();
    for (rpm, scale) in [(150.0, 0.1), (300.0, 1.0), (600.0, 1.0), (1200.0, 1.0)] {
        let mut mc = m.clone();
        mc.drum.profile = vec![(0.0, rpm * RPM), (40.0, rpm * RPM)];
        mc.drum.interpolation = Interpolation::Linear;
        for u in &mut mc.drum.unbalance {
            u.mass *= scale;
        }
        let t = transient::run(
            &mc,
            CabinetModel::Flexible(c),
            &TransientAnalysis {
                duration: None,
                output_step: 0.001,
                points_per_period: 50.0,
                max_frequency_hz: 20.0,
            },
            &Design::default(),
            false,
            &|_| {},
        )
        .unwrap();
        let f = rpm / 60.0;
        let a = FrfAnalysis {
            band_hz: (f, 2.0 * f),
            points: 2,
            spin_gyroscopics: true,
            sweeps: vec![],
        };
        let r = frf::run(&mc, CabinetModel::Flexible(c), &a).unwrap();
        // the last two seconds: 5 to 40 periods of the response
        let from = t.times.iter().position(|&x| x >= 38.0).unwrap();
        for (k, (name, _)) in t.channels.iter().enumerate() {
            let w = &t.values[k][from..];
            let hi = w.iter().copied().fold(f64::MIN, f64::max);
            let lo = w.iter().copied().fold(f64::MAX, f64::min);
            let amp = 0.5 * (hi - lo);
            let want = r.cases[0].amplitude[k][0];
            let rel = amp / want - 1.0;
            assert!(
                rel.abs() < 0.01,
                "{rpm} rpm {name}: transient {amp:.4e}, FRF {want:.4e} ({rel:+.2e})"
            );
        }
    }
}

/// As the cabinet's Young's modulus grows the flexible model tends to the rigid one.
#[test]
fn stiff_cabinet_tends_to_the_rigid_cabinet() {
    let (m0, _) = default_machine();
    let mut m = m0.clone();
    let CabinetSource::Mesh(mc) = &mut m.cabinet.source else {
        panic!("the example reduces a mesh")
    };
    mc.mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    mc.modes = fem::reduce::ModeSelection::Count(10);
    mc.stress_modes = false;
    let a = FrfAnalysis {
        band_hz: (0.5, 20.0),
        points: 400,
        spin_gyroscopics: false,
        sweeps: vec![],
    };
    let mut diffs = vec![];
    for scale in [1.0, 1e3] {
        let CabinetSource::Mesh(mc) = &mut m.cabinet.source else {
            unreachable!()
        };
        mc.material.youngs_modulus = 2.06e11 * scale;
        let c = cabinet::prepare(&m, None).unwrap();
        let flex = frf::run(&m, CabinetModel::Flexible(&c), &a).unwrap();
        let pos: Vec<_> = (0..c.interface_index.len())
            .map(|i| c.position(i))
            .collect();
        let rigid = frf::run(&m, CabinetModel::Rigid(&pos), &a).unwrap();
        let mut worst = 0.0f64;
        for k in 0..flex.channels.len() {
            let (pf, pr) = (
                band_max(&flex.cases[0].amplitude[k]),
                band_max(&rigid.cases[0].amplitude[k]),
            );
            worst = worst.max((pf / pr - 1.0).abs());
        }
        diffs.push(worst);
    }
    eprintln!(
        "flexible vs rigid, worst peak difference: E x1 {:.2e}, E x1000 {:.2e}",
        diffs[0], diffs[1]
    );
    assert!(diffs[1] < 1e-3, "{diffs:?}");
    assert!(diffs[1] < 0.1 * diffs[0], "{diffs:?}");
}

#[test]
fn reduction_is_cached_by_content() {
    let (m0, _) = default_machine();
    let mut m = m0.clone();
    let CabinetSource::Mesh(mc) = &mut m.cabinet.source else {
        panic!()
    };
    mc.mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    mc.modes = fem::reduce::ModeSelection::Count(4);
    let dir = scratch("cache");
    let a = cabinet::prepare(&m, Some(&dir)).unwrap();
    assert!(matches!(
        a.provenance,
        Provenance::Reduced {
            cached_to: Some(_),
            ..
        }
    ));
    let b = cabinet::prepare(&m, Some(&dir)).unwrap();
    assert!(
        matches!(b.provenance, Provenance::Cache { .. }),
        "{:?}",
        b.provenance
    );
    assert_eq!(a.body.to_bytes(), b.body.to_bytes());
    // a different section is a different reduction
    let CabinetSource::Mesh(mc) = &mut m.cabinet.source else {
        panic!()
    };
    mc.default_thickness *= 1.1;
    let c = cabinet::prepare(&m, Some(&dir)).unwrap();
    assert!(matches!(c.provenance, Provenance::Reduced { .. }));
    assert!(c.body.fixed_interface_hz[0] != a.body.fixed_interface_hz[0]);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
}

#[test]
fn missing_mesh_group_names_field_and_line() {
    let line = EXAMPLE
        .lines()
        .position(|l| l.starts_with("front = \"0.8 mm\""))
        .unwrap()
        + 1;
    let text = EXAMPLE.replace("front = \"0.8 mm\"", "frnt = \"0.8 mm\"");
    let m = Machine::from_toml(&text, &example_path()).unwrap();
    let e = cabinet::prepare(&m, None).unwrap_err().to_string();
    assert!(e.contains(&format!(":{line}:")), "{e}");
    assert!(
        e.contains("cabinet.sections.frnt") && e.contains("no group 'frnt'"),
        "{e}"
    );
    assert!(e.contains("front"), "lists the groups it has: {e}");
    // an interface group too
    let text = EXAMPLE.replacen(
        "position = [0.0, 0.0, -0.2]\nradius = \"25 mm\"",
        "group = \"damper_bottom\"",
        1,
    );
    assert_ne!(text, EXAMPLE);
    let line = text
        .lines()
        .position(|l| l.starts_with("group = \"damper_bottom\""))
        .unwrap()
        + 1;
    let m = Machine::from_toml(&text, &example_path()).unwrap();
    let e = cabinet::prepare(&m, None).unwrap_err().to_string();
    assert!(
        e.contains(&format!(":{line}:")) && e.contains("cabinet.interface[2].group"),
        "{e}"
    );
}

#[test]
fn output_folder_is_replaced_only_when_complete() {
    let root = scratch("atomic");
    let out = root.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "old").unwrap();
    {
        let mut d = OutputDir::create(&out).unwrap();
        d.write("summary.json", b"half").unwrap();
        // dropped without commit: a failed run
    }
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        "old"
    );
    assert_eq!(
        std::fs::read_dir(&root).unwrap().count(),
        1,
        "no staging folder left"
    );
    let mut d = OutputDir::create(&out).unwrap();
    d.write("a.csv", b"x\n").unwrap();
    d.commit().unwrap();
    assert!(out.join("a.csv").exists() && !out.join("summary.json").exists());
    assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
}

/// `--only modes,shapes` on the default machine: the summary has the modes, the VTK of the
/// retained shapes reads back in vtkio with the body's values.
#[test]
fn shapes_vtk_reads_back() {
    let (m, c) = default_machine();
    let out = scratch("shapes").join("out");
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reduction-cache");
    let rep = run::run(
        m,
        &RunOptions {
            out: out.clone(),
            only: Some(vec![Analysis::Modes, Analysis::Shapes]),
            cache: Some(cache),
        },
        &Quiet,
    )
    .unwrap();
    assert!(rep.summary["system_modes"].as_array().unwrap().len() >= 6);
    assert!(rep.summary.get("objectives").is_none());
    let vtk = vtkio::Vtk::import(out.join("cabinet_modes.vtu")).unwrap();
    let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("an unstructured grid")
    };
    let piece = match &pieces[0] {
        vtkio::model::Piece::Inline(p) => p.as_ref().clone(),
        other => panic!("inline piece expected, got {other:?}"),
    };
    let nn = c.body.node_tags.len();
    assert_eq!(piece.num_points(), nn);
    assert_eq!(piece.data.point.len(), c.body.n_modes());
    let vtkio::model::Attribute::DataArray(arr) = &piece.data.point[0] else {
        panic!("data array")
    };
    let v: Vec<f64> = arr.data.clone().cast_into().unwrap();
    assert_eq!(v.len(), 3 * nn);
    for (a, b) in v.iter().zip(&c.body.shapes[..3 * nn]) {
        assert!((a - f64::from(*b)).abs() <= 1e-12 * a.abs().max(1e-30));
    }
}

/// The highest hot spot is a real stress peak, not the edge of a rigid spider: with the
/// spring and damper spiders at 20 mm and at 30 mm radius it is the same element, away from
/// every spider, with nearly the same stress (spots on a spider's edge move with it).
#[test]
fn top_hot_spot_does_not_move_with_the_spider_radius() {
    use coupling::analysis::hotspots::{HotSpotOptions, hot_spots};
    let (m0, _) = default_machine();
    let mut tops = vec![];
    for r in [0.020, 0.030] {
        let mut m = m0.clone();
        for i in &mut m.cabinet.interface {
            if let Some(fem::reduce::InterfaceLocation::Spider { radius, .. }) = &mut i.location
                && i.name != "gasket"
            {
                *radius = r;
            }
        }
        let c = cabinet::prepare(&m, None).unwrap();
        let t = transient::run(
            &m,
            CabinetModel::Flexible(&c),
            m.analyses.transient.as_ref().unwrap(),
            &Design::default(),
            true,
            &|_| {},
        )
        .unwrap();
        let (_, mesh) = run::cabinet_mesh(&m, &c).unwrap();
        let hs = hot_spots(
            &c.body,
            &mesh,
            t.modal.as_ref().unwrap(),
            5,
            &HotSpotOptions::default(),
        );
        let top = hs.spots[0].clone();
        assert!(top.at_interface.is_none(), "radius {r}: {top:?}");
        tops.push(top);
    }
    assert_eq!(tops[0].element, tops[1].element, "{tops:?}");
    let rel = tops[1].von_mises_pa / tops[0].von_mises_pa - 1.0;
    assert!(rel.abs() < 0.1, "{rel}: {tops:?}");
}

/// The reference study's trends (Tables 3 and 4) that our default machine shares, from a
/// one-at-a-time design study over the full spin-up: OB3 rises with the spring stiffness;
/// with damping OB2 and OB3 fall and OB4 rises. (Where our machine differs, the README and
/// `summary.json` say why.)
#[test]
fn design_study_trends_shared_with_the_reference() {
    use coupling::analysis::studies;
    let (m, c) = default_machine();
    let dvs = m.analyses.design_variables.clone();
    let vars = studies::variables(&dvs);
    let t = m.analyses.transient.clone().unwrap();
    let f = |x: &[f64]| studies::objectives(m, CabinetModel::Flexible(c), &t, &dvs, x);
    let s = studies::design_study(&f, &vars, 5, false, &|_, _| {}).unwrap();
    let col = |v: usize, k: usize| -> Vec<f64> {
        s.variables[v]
            .rows
            .iter()
            .map(|r| r.objectives[k])
            .collect()
    };
    let rising = |x: &[f64]| x.windows(2).all(|w| w[1] > w[0]);
    let falling = |x: &[f64]| x.windows(2).all(|w| w[1] < w[0]);
    assert_eq!(dvs[0].parameter, DesignParameter::SpringStiffness);
    assert_eq!(dvs[1].parameter, DesignParameter::DamperDamping);
    assert!(rising(&col(0, 2)), "OB3 with stiffness {:?}", col(0, 2));
    assert!(falling(&col(1, 1)), "OB2 with damping {:?}", col(1, 1));
    assert!(falling(&col(1, 2)), "OB3 with damping {:?}", col(1, 2));
    assert!(rising(&col(1, 3)), "OB4 with damping {:?}", col(1, 3));
    // the levels are the reference study's: 3.75 ... 11.25 N/mm, 0.075 ... 0.225 N/(mm/s)
    let k: Vec<f64> = s.variables[0].rows.iter().map(|r| r.value).collect();
    assert!((k[0] - 3750.0).abs() < 1e-9 && (k[4] - 11250.0).abs() < 1e-9);
}
