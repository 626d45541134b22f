//! The figures of a run, as SVG: frequency-response overlays of the sweeps (the reference
//! study's Figs. 5 and 6), the spin-up time histories with the drum speed (its Fig. 8), and
//! the rigid-versus-flexible comparisons.

use super::plot::{Annotation, Axis, Figure, Grid, PlotError, Series, format_number};
use crate::analysis::frf::FrfResult;
use crate::analysis::transient::TransientResult;
use crate::machine::Machine;
use crate::run::Results;

/// A channel of the standard set, with how to plot it.
struct ChannelPlot {
    index: usize,
    title: String,
    label: &'static str,
    scale: f64,
}

fn frf_channels(r: &FrfResult) -> Vec<ChannelPlot> {
    let mut v = vec![
        ChannelPlot {
            index: 0,
            title: "Tub barycentre displacement Y".into(),
            label: "Amplitude (mm)",
            scale: 1e3,
        },
        ChannelPlot {
            index: 1,
            title: "Tub barycentre displacement Z".into(),
            label: "Amplitude (mm)",
            scale: 1e3,
        },
    ];
    if !r.springs.is_empty() {
        v.push(ChannelPlot {
            index: r.springs.start,
            title: format!("Spring force ({})", r.channels[r.springs.start].0),
            label: "Amplitude (N)",
            scale: 1.0,
        });
    }
    if !r.dampers.is_empty() {
        v.push(ChannelPlot {
            index: r.dampers.start,
            title: format!("Damper force ({})", r.channels[r.dampers.start].0),
            label: "Amplitude (N)",
            scale: 1.0,
        });
    }
    v
}

fn frf_axis(r: &FrfResult) -> Axis {
    let (a, b) = (
        r.frequencies_hz.first().copied().unwrap_or(0.01),
        r.frequencies_hz.last().copied().unwrap_or(20.0),
    );
    Axis::log("Excitation frequency = drum speed (Hz)").range(a, b)
}

/// Overlay of the cases whose parameter is `group` (plus nominal when the group does not
/// contain it), one panel per channel.
fn sweep_figure(r: &FrfResult, group: &str, title: &str) -> Result<String, PlotError> {
    let cases: Vec<_> = r
        .cases
        .iter()
        .filter(|c| c.case.parameter_name() == group)
        .collect();
    let mut grid = Grid::new(2).title(title).panel_size(560.0, 360.0);
    for ch in frf_channels(r) {
        let mut fig = Figure::new(ch.title.clone())
            .x_axis(frf_axis(r))
            .y_axis(Axis::linear(ch.label));
        for (k, c) in cases.iter().enumerate() {
            let y: Vec<f64> = c.amplitude[ch.index].iter().map(|v| v * ch.scale).collect();
            let mut s = Series::line(c.case.label(), r.frequencies_hz.clone(), y);
            if k == 1 {
                s = s.dashed();
            }
            fig = fig.series(s);
        }
        grid = grid.panel(fig);
    }
    grid.to_svg()
}

fn rigid_frf_figure(flex: &FrfResult, rigid: &FrfResult) -> Result<String, PlotError> {
    let mut grid = Grid::new(2)
        .title("Frequency response, nominal design: flexible versus rigid cabinet")
        .panel_size(560.0, 360.0);
    for ch in frf_channels(flex) {
        let f: Vec<f64> = flex.cases[0].amplitude[ch.index]
            .iter()
            .map(|v| v * ch.scale)
            .collect();
        let g: Vec<f64> = rigid.cases[0].amplitude[ch.index]
            .iter()
            .map(|v| v * ch.scale)
            .collect();
        grid = grid.panel(
            Figure::new(ch.title.clone())
                .x_axis(frf_axis(flex))
                .y_axis(Axis::linear(ch.label))
                .series(Series::line(
                    "flexible cabinet",
                    flex.frequencies_hz.clone(),
                    f,
                ))
                .series(Series::line("rigid cabinet", rigid.frequencies_hz.clone(), g).dashed()),
        );
    }
    grid.to_svg()
}

/// Fig. 8: the displacement histories with the drum speed on the right axis, then the
/// dynamic spring and damper forces; the objectives marked where they occur.
fn transient_figure(t: &TransientResult, title: &str) -> Result<String, PlotError> {
    let time = Axis::linear("Time (s)");
    let speed = || Axis::linear("Drum speed (rpm)");
    let o = &t.objectives;
    let mm = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<_>>();
    let disp = |c: usize, name: &str, k: usize, label: &str| {
        let v = mm(&t.values[c]);
        let peak = [o.ob1_y_m, o.ob2_z_m][k] * 1e3;
        Figure::new(format!(
            "Tub barycentre displacement {name} from its static position"
        ))
        .x_axis(time.clone())
        .y_axis(Axis::linear("Displacement (mm)"))
        .y2_axis(speed())
        .series(Series::line(
            format!("{name} displacement"),
            t.times.clone(),
            v,
        ))
        .series(
            Series::line("drum speed", t.times.clone(), t.speed_rpm.clone())
                .on_y2()
                .dashed(),
        )
        .annotate(Annotation::point(
            o.time_s[k],
            peak * sign_at(&t.times, &t.values[c], o.time_s[k]),
            format!(
                "{label} {} mm at {} s, {} rpm",
                format_number(peak, 3),
                format_number(o.time_s[k], 3),
                format_number(o.speed_rpm[k], 3)
            ),
        ))
    };
    let mut grid = Grid::new(1)
        .title(title)
        .panel_size(900.0, 300.0)
        .share_x()
        .panel(disp(0, "Y", 0, "OB1"))
        .panel(disp(1, "Z", 1, "OB2"));
    let springs: Vec<usize> = t.springs.clone().collect();
    let dampers: Vec<usize> = t.dampers.clone().collect();
    for (idx, name, label, value, k) in [
        (
            &springs,
            "Dynamic spring forces (top points)",
            "OB3",
            o.ob3_top_force_n,
            2,
        ),
        (
            &dampers,
            "Damper forces (bottom points)",
            "OB4",
            o.ob4_bottom_force_n,
            3,
        ),
    ] {
        if idx.is_empty() {
            continue;
        }
        let mut fig = Figure::new(name)
            .x_axis(time.clone())
            .y_axis(Axis::linear("Force (N)"));
        for &c in idx {
            fig = fig.series(Series::line(
                t.channels[c].0.clone(),
                t.times.clone(),
                t.values[c].clone(),
            ));
        }
        fig = fig.annotate(Annotation::vline(
            o.time_s[k],
            format!("{label} {} N", format_number(value, 3)),
        ));
        grid = grid.panel(fig);
    }
    grid.to_svg()
}

fn sign_at(times: &[f64], v: &[f64], at: f64) -> f64 {
    let i = times
        .iter()
        .position(|&x| x >= at)
        .unwrap_or(times.len().saturating_sub(1));
    if v.get(i).copied().unwrap_or(1.0) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

fn rigid_transient_figure(
    flex: &TransientResult,
    rigid: &TransientResult,
) -> Result<String, PlotError> {
    let mut grid = Grid::new(1)
        .title("Spin-up, nominal design: flexible versus rigid cabinet")
        .panel_size(900.0, 300.0)
        .share_x();
    for (c, name) in [(0usize, "Y"), (1, "Z")] {
        let f: Vec<f64> = flex.values[c].iter().map(|x| x * 1e3).collect();
        let g: Vec<f64> = rigid.values[c].iter().map(|x| x * 1e3).collect();
        grid = grid.panel(
            Figure::new(format!("Tub barycentre displacement {name}"))
                .x_axis(Axis::linear("Time (s)"))
                .y_axis(Axis::linear("Displacement (mm)"))
                .series(Series::line("flexible cabinet", flex.times.clone(), f))
                .series(Series::line("rigid cabinet", rigid.times.clone(), g).dashed()),
        );
    }
    grid.to_svg()
}

/// Every figure of `results`: (file name, SVG text). A figure that cannot be drawn (no
/// data) is left out rather than failing the run.
pub fn all(machine: &Machine, results: &Results) -> Vec<(String, String)> {
    let mut out = vec![];
    let mut push = |name: &str, svg: Result<String, PlotError>| {
        if let Ok(s) = svg {
            out.push((name.to_string(), s));
        }
    };
    if let Some(f) = &results.frf {
        for (group, file, what) in [
            (
                "spring.stiffness",
                "frf_spring_stiffness.svg",
                "spring stiffness",
            ),
            ("damper.damping", "frf_damper_damping.svg", "damper damping"),
        ] {
            if f.cases.iter().any(|c| c.case.parameter_name() == group) {
                push(
                    file,
                    sweep_figure(
                        f,
                        group,
                        &format!(
                            "{}: frequency response to the unbalance, {what} sweep",
                            machine.name
                        ),
                    ),
                );
            }
        }
        if let Some((Some(rf), _)) = &results.rigid {
            push("frf_rigid_vs_flexible.svg", rigid_frf_figure(f, rf));
        }
    }
    if let Some(t) = &results.transient {
        push(
            "transient.svg",
            transient_figure(
                t,
                &format!("{}: spin-up along the speed profile", machine.name),
            ),
        );
        if let Some((_, Some(rt))) = &results.rigid {
            push(
                "transient_rigid_vs_flexible.svg",
                rigid_transient_figure(t, rt),
            );
        }
    }
    out
}
