//! Issue 7's checks on a machine (the example with the 2k cabinet and a 14 s profile to
//! 600 rpm, so that a study takes seconds): the hot-spot stress against the full shell
//! model, refined peaks against their histories, sensitivities against central differences
//! at half the step, response surfaces against their own trials, and the optimiser against
//! the best DOE trial and the bounds.

use std::path::Path;

use coupling::analysis::hotspots::{self, HotSpotOptions};
use coupling::analysis::{studies, transient};
use coupling::cabinet;
use coupling::machine::*;
use coupling::study::Goal;
use coupling::system::{CabinetModel, Design};

fn small() -> Machine {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drum-washer/machine.toml");
    let mut m = Machine::load(&path).unwrap();
    let CabinetSource::Mesh(mc) = &mut m.cabinet.source else {
        panic!("the example reduces a mesh")
    };
    mc.mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("../meshes/cabinet_2k.msh");
    mc.modes = fem::reduce::ModeSelection::Count(10);
    let rpm = std::f64::consts::PI / 30.0;
    m.drum.profile = vec![
        (0.0, 0.0),
        (2.0, 50.0 * rpm),
        (4.0, 93.0 * rpm),
        (12.0, 600.0 * rpm),
        (14.0, 600.0 * rpm),
    ];
    m
}

fn tr() -> TransientAnalysis {
    TransientAnalysis {
        duration: None,
        output_step: 0.01,
        points_per_period: 25.0,
        max_frequency_hz: 20.0,
    }
}

#[test]
fn hot_spot_stress_equals_the_full_model() {
    let m = small();
    let c = cabinet::prepare(&m, None).unwrap();
    let t = transient::run(
        &m,
        CabinetModel::Flexible(&c),
        &tr(),
        &Design::default(),
        true,
        &|_| {},
    )
    .unwrap();
    let history = t.modal.as_ref().unwrap();
    let CabinetSource::Mesh(mc) = &m.cabinet.source else {
        unreachable!()
    };
    let bytes = std::fs::read(&mc.mesh).unwrap();
    let (mesh, _) = fem::io::msh::parse_msh(&bytes, "cabinet_2k.msh").unwrap();
    let hs = hotspots::hot_spots(&c.body, &mesh, history, 5, &HotSpotOptions::default());
    assert_eq!(hs.spots.len(), 15);
    // ranks descend, separation holds
    for w in hs.spots.windows(2) {
        assert!(w[0].von_mises_pa >= w[1].von_mises_pa);
    }
    for (i, a) in hs.spots.iter().enumerate() {
        for b in &hs.spots[..i] {
            let d: f64 = (0..3)
                .map(|k| (a.position[k] - b.position[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d >= 0.05 - 1e-12);
        }
    }
    // the refined peak is at least the history's (output-step) maximum, and within the
    // sampling bound of it
    for (s, h) in hs.spots.iter().zip(&hs.histories) {
        let hmax = h.iter().copied().fold(0.0, f64::max);
        assert!(
            s.von_mises_pa >= hmax * (1.0 - 1e-12),
            "{} < {hmax}",
            s.von_mises_pa
        );
        assert!(s.von_mises_pa <= hmax / 0.8, "{} vs {hmax}", s.von_mises_pa);
    }
    // every element's peak is below the top spot's (the pruning bound kept the maximum)
    let top = hs.spots[0].von_mises_pa;
    assert!(hs.peak_pa.iter().all(|&p| p <= top * (1.0 + 1e-12)));
    // the top spot against the full shell model for the same interface loads
    let check = hotspots::verify(&m, &c, mc, &bytes, &hs.spots[0], &tr()).unwrap();
    eprintln!("{check:?}");
    assert!(check.static_relative_error < 1e-5, "{check:?}");
    // the cabinet's first mode is far above 10 Hz: the dynamic part is small
    assert!(check.dynamic_over_static.abs() < 0.05, "{check:?}");
    // and the modal stress at that instant is the hot spot's
    assert!((check.modal_dynamic_pa / hs.spots[0].von_mises_pa - 1.0).abs() < 1e-3);
}

#[test]
fn studies_on_the_machine() {
    let m = small();
    let c = cabinet::prepare(&m, None).unwrap();
    let dvs = m.analyses.design_variables.clone();
    assert_eq!(dvs.len(), 2);
    let vars = studies::variables(&dvs);
    let tro = tr();
    let f = |x: &[f64]| studies::objectives(&m, CabinetModel::Flexible(&c), &tro, &dvs, x);
    // design study with the half-step check
    let s = studies::design_study(&f, &vars, 5, true, &|_, _| {}).unwrap();
    for v in &s.variables {
        for r in &v.rows {
            let h = r.half_step.as_ref().unwrap();
            for k in 0..4 {
                let (d, dh) = (r.central[k], h.derivative[k]);
                let scale = r.objectives[k] / (vars[v.index].upper - vars[v.index].lower);
                // agreement to the stated error, and the stated error is the difference's
                // Richardson estimate
                assert!(
                    (d - dh).abs() <= 3.0 * h.central_error[k].abs() + 0.02 * scale.abs(),
                    "{} level {} OB{}: {d} vs {dh} (error {})",
                    v.name,
                    r.trial,
                    k + 1,
                    h.central_error[k]
                );
            }
        }
    }
    // DOE and surfaces
    let (d, surf) =
        studies::doe(&f, &vars, DoePlan::FullFactorial { levels: 3 }, &|_, _| {}).unwrap();
    assert_eq!(d.trials.len(), 9);
    let surf = surf.unwrap();
    for (k, sf) in surf.iter().enumerate() {
        let y: Vec<f64> = d.trials.iter().map(|t| t.objectives[k]).collect();
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let sst: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
        let sse: f64 = d
            .trials
            .iter()
            .map(|t| (t.objectives[k] - sf.predict(&t.values)).powi(2))
            .sum();
        let r2 = 1.0 - sse / sst;
        assert!(
            (r2 - sf.r_squared).abs() < 1e-9,
            "OB{}: {r2} vs {}",
            k + 1,
            sf.r_squared
        );
    }
    // optimiser from the best trial: no worse, inside the bounds
    let nominal = s.nominal.objectives.clone();
    let goal = Goal::weighted_sum(vec![1.0; 4], &nominal);
    let best = coupling::study::best_trial::<coupling::Error>(&goal, &d.objectives()).unwrap();
    let start = d.trials[best].values.clone();
    let o = studies::optimise(&f, &vars, &goal, &start, 15, &|_, _| {}).unwrap();
    let (best_merit, _) = coupling::study::merit(&goal, &d.trials[best].objectives);
    assert!(o.merit <= best_merit + 1e-12, "{} > {best_merit}", o.merit);
    for (x, v) in o.x.iter().zip(&vars) {
        assert!(*x >= v.lower && *x <= v.upper);
    }
}
