//! Writes example SVG plots (FRF overlays, a two-panel spin-up history with the drum speed
//! on a right-hand axis, a response-surface contour and a Pareto scatter) to the folder given
//! on the command line, for looking at the plot writer's output.
//!
//! `cargo run -p coupling --release --example plot_gallery -- /tmp/plots`
//!
//! The data are closed-form stand-ins (a one-degree-of-freedom unbalance response and a
//! quadratic surface), not results of the machine model.

use coupling::report::plot::{
    Annotation, Axis, ContourPlot, Figure, Grid, Series, format_number, non_dominated,
    pareto_figure,
};
use std::f64::consts::PI;
use std::path::PathBuf;

/// Tub mass (kg), unbalance m·e (kg·m).
const M: f64 = 40.0;
const ME: f64 = 0.3 * 0.235;

/// Steady amplitude (m) of a one-DOF tub under a rotating unbalance at `f` Hz.
fn amplitude(f: f64, k: f64, c: f64) -> f64 {
    let w = 2.0 * PI * f;
    ME * w * w / ((k - M * w * w).powi(2) + (c * w).powi(2)).sqrt()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: plot_gallery OUT_DIR")?,
    );
    std::fs::create_dir_all(&dir)?;

    // 1. FRF overlay on a log frequency axis, 0.01-20 Hz.
    let nf = 2000;
    let f: Vec<f64> = (0..nf)
        .map(|i| 0.01 * (2000f64).powf(i as f64 / (nf - 1) as f64))
        .collect();
    let mut fig = Figure::new("Tub barycentre displacement Y, spring stiffness sweep")
        .x_axis(Axis::log("Frequency (Hz)").range(0.01, 20.0))
        .y_axis(Axis::linear("Displacement amplitude (mm)"));
    for (k, dashed) in [(7.5, false), (10.0, true), (5.0, false)] {
        let kk = 2.0 * k * 1e3;
        let y: Vec<f64> = f
            .iter()
            .map(|&f| 1e3 * amplitude(f, kk, 2.0 * 150.0))
            .collect();
        let mut s = Series::line(format!("k = {k} N/mm"), f.clone(), y);
        if dashed {
            s = s.dashed();
        }
        fig = fig.series(s);
    }
    let fpk = (2.0 * 7.5e3 / M).sqrt() / (2.0 * PI);
    fig = fig.annotate(Annotation::vline(
        fpk,
        format!("peak {} Hz", format_number(fpk, 3)),
    ));
    std::fs::write(dir.join("frf.svg"), fig.to_svg()?)?;

    // 1b. The same in SI on log-log axes, damping sweep, with a fixed y range that clips.
    let mut fig = Figure::new("Tub barycentre displacement Y, damping sweep (log-log)")
        .x_axis(Axis::log("Frequency (Hz)").range(0.01, 20.0))
        .y_axis(Axis::log("Displacement amplitude (m)").range(1e-7, 1e-2));
    for c in [0.15, 0.25, 0.05] {
        let y: Vec<f64> = f
            .iter()
            .map(|&f| amplitude(f, 2.0 * 7.5e3, 2.0 * c * 1e3))
            .collect();
        fig = fig.series(Series::line(format!("c = {c} N/(mm/s)"), f.clone(), y));
    }
    std::fs::write(dir.join("frf_loglog.svg"), fig.to_svg()?)?;

    // 2. Spin-up history: Y and Z panels sharing the time axis, speed on the right axis.
    let n = 100_000;
    let t_end = 60.0;
    let rpm = |t: f64| -> f64 {
        if t < 10.0 {
            6.0 * t
        } else if t < 30.0 {
            60.0 + 5.0 * (t - 10.0)
        } else {
            (160.0 + 52.0 * (t - 30.0)).min(1200.0)
        }
    };
    let (mut ts, mut ys, mut zs, mut sp) = (vec![], vec![], vec![], vec![]);
    let mut phase = 0.0;
    let dt = t_end / (n - 1) as f64;
    let (ky, kz) = (2.0 * 7.5e3, 4.0 * 7.5e3);
    for i in 0..n {
        let t = i as f64 * dt;
        let fr = rpm(t) / 60.0;
        phase += 2.0 * PI * fr * dt;
        ts.push(t);
        sp.push(rpm(t));
        ys.push(1e3 * amplitude(fr, ky, 300.0) * phase.sin());
        zs.push(1e3 * amplitude(fr, kz, 300.0) * phase.cos());
    }
    let peak =
        |v: &[f64]| {
            let (i, m) = v.iter().enumerate().fold((0, 0.0f64), |a, (i, &x)| {
                if x.abs() > a.1 { (i, x.abs()) } else { a }
            });
            (ts[i], v[i], m)
        };
    let (ta, ya, ma) = peak(&ys);
    let (tb, zb, mb) = peak(&zs);
    let panel = |title: &str, label: &str, v: Vec<f64>| {
        Figure::new(title)
            .x_axis(Axis::linear("Time (s)"))
            .y_axis(Axis::linear(label))
            .y2_axis(Axis::linear("Drum speed (rpm)"))
            .series(Series::line("displacement", ts.clone(), v).width(1.0))
            .series(
                Series::line("drum speed", ts.clone(), sp.clone())
                    .on_y2()
                    .dashed(),
            )
    };
    let grid = Grid::new(1)
        .title("Spin-up: tub barycentre displacement")
        .panel_size(900.0, 320.0)
        .share_x()
        .panel(
            panel("Y (vertical)", "Displacement Y (mm)", ys.clone()).annotate(Annotation::point(
                ta,
                ya,
                format!(
                    "A: {} mm at {} s",
                    format_number(ma, 3),
                    format_number(ta, 3)
                ),
            )),
        )
        .panel(
            panel("Z (lateral)", "Displacement Z (mm)", zs.clone()).annotate(Annotation::point(
                tb,
                zb,
                format!(
                    "B: {} mm at {} s",
                    format_number(mb, 3),
                    format_number(tb, 3)
                ),
            )),
        );
    std::fs::write(dir.join("spin_up.svg"), grid.to_svg()?)?;

    // 3. Contour of a quadratic response surface over DV1 x DV2 with the 3 x 3 DOE trials.
    let surface = |k: f64, c: f64| {
        14.5 - 1.2 * (k - 7.5) + 0.18 * (k - 7.5).powi(2) - 30.0 * (c - 0.15)
            + 400.0 * (c - 0.15).powi(2)
            + 2.0 * (k - 7.5) * (c - 0.15)
    };
    let nx = 41;
    let xs: Vec<f64> = (0..nx)
        .map(|i| 3.75 + 7.5 * i as f64 / (nx - 1) as f64)
        .collect();
    let yg: Vec<f64> = (0..nx)
        .map(|j| 0.075 + 0.15 * j as f64 / (nx - 1) as f64)
        .collect();
    let mut z = Vec::new();
    for &c in &yg {
        for &k in &xs {
            z.push(surface(k, c));
        }
    }
    let mut cp = ContourPlot::new(
        "Response surface of OB1 (max displacement Y)",
        Axis::linear("DV1 spring stiffness (N/mm)"),
        Axis::linear("DV2 damping (N/(mm/s))"),
        xs,
        yg,
        z,
    )
    .colorbar_label("OB1 max displacement Y (mm)");
    let mut trial = 1;
    for c in [0.075, 0.15, 0.225] {
        for k in [3.75, 7.5, 11.25] {
            cp = cp.point(k, c, format!("T{trial}"));
            trial += 1;
        }
    }
    std::fs::write(dir.join("contour.svg"), cp.to_svg()?)?;

    // 4. Pareto scatter: 40 designs (seeded linear congruential generator) of OB1 vs OB3.
    let mut seed: u64 = 12345;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut ob1, mut ob3) = (vec![], vec![]);
    for _ in 0..40 {
        let k = 3.75 + 7.5 * rnd();
        let c = 0.075 + 0.15 * rnd();
        ob1.push(surface(k, c));
        ob3.push(2.0 * k * 6.0 + 40.0 * c + 3.0 * rnd());
    }
    let objs: Vec<Vec<f64>> = ob1.iter().zip(&ob3).map(|(&a, &b)| vec![a, b]).collect();
    let front = non_dominated(&objs);
    let fig = pareto_figure(
        "Designs: OB1 against OB3",
        Axis::linear("OB1 max displacement Y (mm)"),
        Axis::linear("OB3 top suspension force (N)"),
        &ob1,
        &ob3,
        &front,
    )?;
    std::fs::write(dir.join("pareto.svg"), fig.to_svg()?)?;
    // 5. Design study (Fig. 10 style): objective and sensitivity at 5 levels, 2 x 2 panels.
    let levels = [3.75, 5.625, 7.5, 9.375, 11.25];
    let obj = |i: usize, k: f64| match i {
        0 => surface(k, 0.15),
        1 => 5.8 + 4.0 / k,
        2 => 2.0 * k * 6.0,
        _ => 30.0 + 0.5 * k,
    };
    let names = [
        ("OB1 max displacement Y", "mm"),
        ("OB2 max displacement Z", "mm"),
        ("OB3 top suspension force", "N"),
        ("OB4 bottom suspension force", "N"),
    ];
    let mut grid = Grid::new(2)
        .title("Design study: spring stiffness DV1")
        .panel_size(560.0, 340.0);
    for (i, (name, unit)) in names.iter().enumerate() {
        let v: Vec<f64> = levels.iter().map(|&k| obj(i, k)).collect();
        let h = 1e-3;
        let s: Vec<f64> = levels
            .iter()
            .map(|&k| (obj(i, k + h) - obj(i, k - h)) / (2.0 * h))
            .collect();
        grid = grid.panel(
            Figure::new(*name)
                .x_axis(Axis::linear("DV1 spring stiffness (N/mm)"))
                .y_axis(Axis::linear(format!("{name} ({unit})")))
                .y2_axis(Axis::linear(format!("Sensitivity ({unit}/(N/mm))")))
                .series(Series::line("objective", levels.to_vec(), v).markers())
                .series(
                    Series::line("sensitivity", levels.to_vec(), s)
                        .marker(coupling::report::plot::Marker::Square)
                        .dashed()
                        .on_y2(),
                ),
        );
    }
    std::fs::write(dir.join("design_study.svg"), grid.to_svg()?)?;

    // 6. A small figure with long labels: the layout must shrink text, not cut it.
    let fig =
        Figure::new("Spring force at the top suspension points over the whole frequency band")
            .x_axis(
                Axis::log("Excitation frequency of the rotating unbalance (Hz)").range(0.01, 20.0),
            )
            .y_axis(Axis::log("Dynamic spring force amplitude (N)"))
            .series(Series::line(
                "k = 7.5 N/mm, c = 0.15 N/(mm/s)",
                f.clone(),
                f.iter()
                    .map(|&f| 2.0 * 7.5e3 * amplitude(f, 2.0 * 7.5e3, 300.0))
                    .collect::<Vec<_>>(),
            ))
            .size(420.0, 280.0);
    std::fs::write(dir.join("compact.svg"), fig.to_svg()?)?;

    println!(
        "wrote frf, frf_loglog, spin_up, contour, pareto, design_study, compact (.svg) to {}",
        dir.display()
    );
    Ok(())
}
