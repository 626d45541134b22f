//! Reports of the durability and design analyses: hot-spot tables, histories and VTK, the
//! design study in the layout of the reference study's Tables 3 and 4 (and side by side with
//! them), the DOE in Table 5's layout with its response surfaces, the optimum and the Pareto
//! set; their figures (Figs. 9–11 style, contours, Pareto scatter).

use serde_json::{Value, json};

use super::plot::{
    Axis, ContourPlot, Figure, Grid, PlotError, Series, format_number, non_dominated, pareto_figure,
};
use super::{Cell, OutputDir, Table};
use crate::analysis::hotspots::{HotSpots, StressCheck};
use crate::analysis::studies::{parameter_label, parameter_unit};
use crate::error::Result;
use crate::machine::{DesignParameter, DesignVariableSpec};
use crate::run::{OBJECTIVES, Results};
use crate::study::{DesignStudy, DoeResult, Evaluation, OptimumReport, QuadraticSurface};

/// Display of OB1–OB4: (short name, unit, factor from SI).
const OB_DISPLAY: [(&str, &str, f64); 4] = [
    ("OB1 max Y", "mm", 1e3),
    ("OB2 max Z", "mm", 1e3),
    ("OB3 spring force", "N", 1.0),
    ("OB4 damper force", "N", 1.0),
];

/// The reference study's Tables 3 and 4 (DV level, OB1 mm, OB2 mm, OB3 N, OB4 N), as
/// `shared/verification/reference_study.toml` transcribes them.
pub const REFERENCE_TABLE_3: [[f64; 5]; 5] = [
    [3.750, 8.934, 12.461, 24.022, 62.059],
    [5.625, 7.292, 13.466, 40.562, 62.508],
    [7.500, 6.240, 14.303, 60.455, 62.881],
    [9.375, 6.572, 15.345, 83.000, 63.297],
    [11.25, 6.817, 15.348, 107.93, 63.724],
];
/// Table 4 (DV2 in N/(mm/s)).
pub const REFERENCE_TABLE_4: [[f64; 5]; 5] = [
    [0.0750, 6.350, 18.503, 92.938, 31.314],
    [0.1125, 6.296, 16.013, 78.760, 47.064],
    [0.1500, 6.240, 14.030, 60.455, 62.881],
    [0.1875, 6.3187, 13.087, 50.912, 78.734],
    [0.2250, 6.709, 12.190, 43.813, 94.602],
];

fn trend(v: &[f64]) -> &'static str {
    let n = v.len();
    if n < 2 {
        return "-";
    }
    let rising = v.windows(2).all(|w| w[1] >= w[0]);
    let falling = v.windows(2).all(|w| w[1] <= w[0]);
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if (hi - lo) <= 0.02 * hi.abs().max(1e-300) {
        "flat"
    } else if rising {
        "rises"
    } else if falling {
        "falls"
    } else {
        let imin = v
            .iter()
            .enumerate()
            .fold(0, |b, (i, &x)| if x < v[b] { i } else { b });
        let imax = v
            .iter()
            .enumerate()
            .fold(0, |b, (i, &x)| if x > v[b] { i } else { b });
        if imin > 0 && imin < n - 1 {
            "minimum inside"
        } else if imax > 0 && imax < n - 1 {
            "maximum inside"
        } else {
            "mixed"
        }
    }
}

/// Hot spots: CSV, histories, VTK with the peak field and the spots marked, figure, summary.
///
/// # Errors
/// Writes that fail.
pub fn write_hot_spots(
    out: &mut OutputDir,
    mesh: Option<&fem::mesh::Mesh>,
    hs: &HotSpots,
    check: Option<&StressCheck>,
    summary: &mut serde_json::Map<String, Value>,
) -> Result<()> {
    let mut t = Table::new([
        "rank",
        "element",
        "x_m",
        "y_m",
        "z_m",
        "panel",
        "surface",
        "von_mises_pa",
        "time_s",
        "speed_rpm",
        "at_interface",
    ]);
    for s in &hs.spots {
        let (r, e) = (s.rank.to_string(), s.element.to_string());
        t.row([
            Cell::Text(&r),
            Cell::Text(&e),
            Cell::Num(s.position[0]),
            Cell::Num(s.position[1]),
            Cell::Num(s.position[2]),
            Cell::Text(&s.panel),
            Cell::Text(s.surface),
            Cell::Num(s.von_mises_pa),
            Cell::Num(s.time_s),
            Cell::Num(s.speed_rpm),
            Cell::Text(s.at_interface.as_deref().unwrap_or("")),
        ]);
    }
    out.write("hot_spots.csv", &t.to_csv())?;
    let mut head = vec!["time_s".to_string(), "drum_speed_rpm".to_string()];
    head.extend(
        hs.spots
            .iter()
            .map(|s| format!("spot{}_element{}_von_mises_pa", s.rank, s.element)),
    );
    let mut t = Table::new(head);
    for i in 0..hs.times.len() {
        let mut row = vec![hs.times[i], hs.speed_rpm[i]];
        row.extend(hs.histories.iter().map(|h| h[i]));
        t.nums(row);
    }
    out.write("hot_spot_histories.csv", &t.to_csv())?;
    if let Some(mesh) = mesh {
        // cell fields on the shell elements in mesh order
        let index: std::collections::HashMap<u64, usize> = hs
            .element_tags
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, i))
            .collect();
        let shells: Vec<u64> = mesh.shell_elements().map(|(_, e)| e.tag).collect();
        let peak: Vec<f64> = shells
            .iter()
            .map(|t| index.get(t).map_or(0.0, |&i| hs.peak_pa[i]))
            .collect();
        let time: Vec<f64> = shells
            .iter()
            .map(|t| index.get(t).map_or(0.0, |&i| hs.peak_time_s[i]))
            .collect();
        let rank: Vec<i64> = shells
            .iter()
            .map(|t| {
                hs.spots
                    .iter()
                    .find(|s| s.element == *t)
                    .map_or(0, |s| s.rank as i64)
            })
            .collect();
        let fields = [
            fem::io::vtk::Field::CellScalar("peak_von_mises_pa", &peak),
            fem::io::vtk::Field::CellScalar("time_of_peak_s", &time),
            fem::io::vtk::Field::CellInt("hot_spot_rank", &rank),
        ];
        let mut buf = Vec::new();
        fem::io::vtk::write_vtu(mesh, &fields, &mut buf).map_err(|source| {
            crate::error::Error::Io {
                path: out.path().join("hot_spots.vtu"),
                action: "cannot write",
                source,
            }
        })?;
        out.write("hot_spots.vtu", &buf)?;
    }
    if let Ok(svg) = hot_spot_figure(hs) {
        out.write("hot_spots.svg", svg.as_bytes())?;
    }
    summary.insert(
        "hot_spots".into(),
        serde_json::to_value(&hs.spots).expect("hot spots serialise"),
    );
    if let Some(c) = check {
        summary.insert(
            "hot_spot_check".into(),
            serde_json::to_value(c).expect("check serialises"),
        );
    }
    Ok(())
}

fn hot_spot_figure(hs: &HotSpots) -> Result<String, PlotError> {
    let mut fig = Figure::new("Von Mises stress at the five highest hot spots over the spin-up")
        .x_axis(Axis::linear("Time (s)"))
        .y_axis(Axis::linear("Von Mises stress (MPa)"))
        .y2_axis(Axis::linear("Drum speed (rpm)"))
        .size(900.0, 480.0);
    for (s, h) in hs.spots.iter().zip(&hs.histories).take(5) {
        fig = fig.series(Series::line(
            format!(
                "#{} element {} ({}, {})",
                s.rank, s.element, s.panel, s.surface
            ),
            hs.times.clone(),
            h.iter().map(|v| v * 1e-6).collect::<Vec<_>>(),
        ));
    }
    fig = fig.series(
        Series::line("drum speed", hs.times.clone(), hs.speed_rpm.clone())
            .on_y2()
            .dashed(),
    );
    fig.to_svg()
}

fn dv_display(spec: &DesignVariableSpec, v: f64) -> f64 {
    v * parameter_unit(spec.parameter).1
}

/// Design study: a table per variable (Tables 3 and 4), the comparison with the reference
/// study where the variable is one of its two, figures, summary.
///
/// # Errors
/// Writes that fail.
pub fn write_design_study(
    out: &mut OutputDir,
    dvs: &[DesignVariableSpec],
    s: &DesignStudy,
    summary: &mut serde_json::Map<String, Value>,
) -> Result<()> {
    let mut comparisons = vec![];
    let mut grid = Grid::new(2).panel_size(560.0, 340.0);
    for (v, spec) in s.variables.iter().zip(dvs) {
        let (unit, scale) = parameter_unit(spec.parameter);
        let mut head = vec!["trial".to_string(), format!("{} ({unit})", spec.name)];
        for (n, u, _) in OB_DISPLAY {
            head.push(format!("{n} ({u})"));
        }
        for (k, _, _) in OBJECTIVES {
            head.push(format!("d{k}/d{} eq33 (SI)", spec.name));
        }
        for (k, _, _) in OBJECTIVES {
            head.push(format!("d{k}/d{} central (SI)", spec.name));
        }
        for (k, _, _) in OBJECTIVES {
            head.push(format!("d{k}/d{} central half step (SI)", spec.name));
        }
        for (k, _, _) in OBJECTIVES {
            head.push(format!("d{k}/d{} fd error estimate (SI)", spec.name));
        }
        let mut t = Table::new(head);
        for r in &v.rows {
            let mut row = vec![r.trial as f64, r.value * scale];
            row.extend(
                r.objectives
                    .iter()
                    .zip(OB_DISPLAY)
                    .map(|(o, (_, _, f))| o * f),
            );
            row.extend(r.sensitivity.iter().copied());
            row.extend(r.central.iter().copied());
            match &r.half_step {
                Some(h) => {
                    row.extend(h.derivative.iter().copied());
                    row.extend(h.central_error.iter().copied());
                }
                None => row.extend([f64::NAN; 8]),
            }
            t.nums(row);
        }
        let file = format!(
            "design_study_{}.csv",
            spec.name.to_lowercase().replace(' ', "_")
        );
        out.write(&file, &t.to_csv())?;
        // figure: objectives against the variable, sensitivity on the right axis
        let xs: Vec<f64> = v.rows.iter().map(|r| r.value * scale).collect();
        for (k, (n, u, f)) in OB_DISPLAY.iter().enumerate() {
            let ys: Vec<f64> = v.rows.iter().map(|r| r.objectives[k] * f).collect();
            let sens: Vec<f64> = v.rows.iter().map(|r| r.central[k] * f / scale).collect();
            grid = grid.panel(
                Figure::new(format!("{n} against {}", spec.name))
                    .x_axis(Axis::linear(format!(
                        "{} {} ({unit})",
                        spec.name,
                        parameter_label(spec.parameter)
                    )))
                    .y_axis(Axis::linear(format!("{n} ({u})")))
                    .y2_axis(Axis::linear(format!(
                        "d{}/d{} ({u} per {unit})",
                        &n[..3],
                        spec.name
                    )))
                    .series(Series::line(n.to_string(), xs.clone(), ys).markers())
                    .series(
                        Series::line("sensitivity (central)", xs.clone(), sens)
                            .markers()
                            .dashed()
                            .on_y2(),
                    ),
            );
        }
        // side by side with the reference study
        let reference = match spec.parameter {
            DesignParameter::SpringStiffness => Some(("Table 3", &REFERENCE_TABLE_3)),
            DesignParameter::DamperDamping => Some(("Table 4", &REFERENCE_TABLE_4)),
            _ => None,
        };
        if let Some((table, rt)) = reference {
            let mut t = Table::new([
                "level",
                "dv_ours",
                "dv_reference",
                "ob1_mm_ours",
                "ob1_mm_reference",
                "ob2_mm_ours",
                "ob2_mm_reference",
                "ob3_n_ours",
                "ob3_n_reference",
                "ob4_n_ours",
                "ob4_n_reference",
            ]);
            for (i, r) in v.rows.iter().enumerate().take(5) {
                let mut row = vec![(i + 1) as f64, r.value * scale, rt[i][0]];
                for k in 0..4 {
                    row.push(r.objectives[k] * OB_DISPLAY[k].2);
                    row.push(rt[i][k + 1]);
                }
                t.nums(row);
            }
            out.write(
                &format!("design_study_{}_vs_reference.csv", spec.name.to_lowercase()),
                &t.to_csv(),
            )?;
            let trends: Vec<Value> = (0..4)
                .map(|k| {
                    let ours: Vec<f64> = v.rows.iter().map(|r| r.objectives[k]).collect();
                    let theirs: Vec<f64> = rt.iter().map(|r| r[k + 1]).collect();
                    json!({
                        "objective": OBJECTIVES[k].0,
                        "ours": trend(&ours),
                        "reference": trend(&theirs),
                        "agree": trend(&ours) == trend(&theirs),
                    })
                })
                .collect();
            comparisons.push(json!({
                "variable": spec.name,
                "reference": table,
                "levels_match_reference": v.rows.len() == 5
                    && v.rows.iter().zip(rt).all(|(r, t)| (r.value * scale / t[0] - 1.0).abs() < 1e-3),
                "trends": trends,
            }));
        }
    }
    if let Ok(svg) = grid
        .title("Design study: objectives and sensitivities (reference study Figs. 10 and 11)")
        .to_svg()
    {
        out.write("design_study.svg", svg.as_bytes())?;
    }
    let mut v = serde_json::to_value(s).expect("design study serialises");
    if let Value::Object(m) = &mut v {
        m.insert("variables_spec".into(), dv_json(dvs));
        m.insert("reference_comparison".into(), Value::Array(comparisons));
    }
    summary.insert("design_study".into(), v);
    Ok(())
}

fn dv_json(dvs: &[DesignVariableSpec]) -> Value {
    Value::Array(
        dvs.iter()
            .map(|d| {
                json!({
                    "name": d.name,
                    "parameter": parameter_label(d.parameter),
                    "nominal": d.nominal,
                    "lower": d.lower,
                    "upper": d.upper,
                })
            })
            .collect(),
    )
}

/// DOE: Table 5's layout, response surfaces, contour plots, summary.
///
/// # Errors
/// Writes that fail.
pub fn write_doe(
    out: &mut OutputDir,
    dvs: &[DesignVariableSpec],
    d: &DoeResult,
    surfaces: Option<&[QuadraticSurface]>,
    summary: &mut serde_json::Map<String, Value>,
) -> Result<()> {
    let mut head = vec!["trial".to_string()];
    for s in dvs {
        head.push(format!("{} ({})", s.name, parameter_unit(s.parameter).0));
    }
    for (n, u, _) in OB_DISPLAY {
        head.push(format!("{n} ({u})"));
    }
    let mut t = Table::new(head);
    for tr in &d.trials {
        let mut row = vec![tr.trial as f64];
        row.extend(tr.values.iter().zip(dvs).map(|(v, s)| dv_display(s, *v)));
        row.extend(
            tr.objectives
                .iter()
                .zip(OB_DISPLAY)
                .map(|(o, (_, _, f))| o * f),
        );
        t.nums(row);
    }
    out.write("doe.csv", &t.to_csv())?;
    let mut sj = vec![];
    if let Some(ss) = surfaces {
        let mut t = Table::new([
            "objective",
            "term",
            "coefficient_coded",
            "coefficient_natural",
        ]);
        let mut fit = Table::new([
            "objective",
            "r_squared",
            "adjusted_r_squared",
            "rmse_si",
            "max_abs_residual_si",
        ]);
        for (k, s) in ss.iter().enumerate() {
            for ((term, c), cn) in s
                .terms
                .iter()
                .zip(&s.coefficients)
                .zip(&s.natural_coefficients)
            {
                let name = format!("{term:?}");
                t.row([
                    Cell::Text(OBJECTIVES[k].0),
                    Cell::Text(&name),
                    Cell::Num(*c),
                    Cell::Num(*cn),
                ]);
            }
            fit.row([
                Cell::Text(OBJECTIVES[k].0),
                Cell::Num(s.r_squared),
                Cell::Num(s.adjusted_r_squared.unwrap_or(f64::NAN)),
                Cell::Num(s.rmse),
                Cell::Num(s.max_abs_residual),
            ]);
            sj.push(json!({
                "objective": OBJECTIVES[k].0,
                "r_squared": s.r_squared,
                "adjusted_r_squared": s.adjusted_r_squared,
                "rmse": s.rmse,
                "terms": s.terms.iter().map(|t| format!("{t:?}")).collect::<Vec<_>>(),
                "coefficients_coded": s.coefficients,
                "coefficients_natural": s.natural_coefficients,
            }));
            if dvs.len() == 2
                && let Ok(svg) = contour(dvs, d, s, k)
            {
                out.write(
                    &format!("doe_surface_{}.svg", OBJECTIVES[k].0),
                    svg.as_bytes(),
                )?;
            }
        }
        out.write("response_surfaces.csv", &t.to_csv())?;
        out.write("response_surface_fit.csv", &fit.to_csv())?;
    }
    let mut v = serde_json::to_value(d).expect("doe serialises");
    if let Value::Object(m) = &mut v {
        m.insert("surfaces".into(), Value::Array(sj));
        m.insert("variables_spec".into(), dv_json(dvs));
    }
    summary.insert("doe".into(), v);
    Ok(())
}

fn contour(
    dvs: &[DesignVariableSpec],
    d: &DoeResult,
    s: &QuadraticSurface,
    k: usize,
) -> Result<String, PlotError> {
    let n = 41;
    let axis = |i: usize| -> Vec<f64> {
        (0..n)
            .map(|j| dvs[i].lower + (dvs[i].upper - dvs[i].lower) * j as f64 / (n - 1) as f64)
            .collect()
    };
    let (xa, ya) = (axis(0), axis(1));
    let (u0, f0) = parameter_unit(dvs[0].parameter);
    let (u1, f1) = parameter_unit(dvs[1].parameter);
    let (name, unit, f) = OB_DISPLAY[k];
    let mut z = Vec::with_capacity(n * n);
    for y in &ya {
        for x in &xa {
            z.push(s.predict(&[*x, *y]) * f);
        }
    }
    let mut c = ContourPlot::new(
        format!(
            "{name}: quadratic response surface (R² = {})",
            format_number(s.r_squared, 4)
        ),
        Axis::linear(format!(
            "{} {} ({u0})",
            dvs[0].name,
            parameter_label(dvs[0].parameter)
        )),
        Axis::linear(format!(
            "{} {} ({u1})",
            dvs[1].name,
            parameter_label(dvs[1].parameter)
        )),
        xa.iter().map(|v| v * f0).collect::<Vec<_>>(),
        ya.iter().map(|v| v * f1).collect::<Vec<_>>(),
        z,
    )
    .colorbar_label(format!("{name} ({unit})"));
    for t in &d.trials {
        c = c.point(t.values[0] * f0, t.values[1] * f1, format!("T{}", t.trial));
    }
    c.to_svg()
}

/// Optimum, its evaluations, the Pareto set and its figure, summary.
///
/// # Errors
/// Writes that fail.
pub fn write_optimum(
    out: &mut OutputDir,
    dvs: &[DesignVariableSpec],
    results: &Results,
    summary: &mut serde_json::Map<String, Value>,
) -> Result<()> {
    if let Some(o) = &results.optimum {
        let mut head = vec!["evaluation".to_string()];
        for s in dvs {
            head.push(format!("{} ({})", s.name, parameter_unit(s.parameter).0));
        }
        for (n, u, _) in OB_DISPLAY {
            head.push(format!("{n} ({u})"));
        }
        head.push("merit".into());
        head.push("violation".into());
        let mut t = Table::new(head);
        for (i, e) in o.evaluations.iter().enumerate() {
            let mut row = vec![(i + 1) as f64];
            row.extend(
                e.evaluation
                    .x
                    .iter()
                    .zip(dvs)
                    .map(|(v, s)| dv_display(s, *v)),
            );
            row.extend(
                e.evaluation
                    .objectives
                    .iter()
                    .zip(OB_DISPLAY)
                    .map(|(v, (_, _, f))| v * f),
            );
            row.push(e.merit);
            row.push(e.violation);
            t.nums(row);
        }
        out.write("optimisation_evaluations.csv", &t.to_csv())?;
        summary.insert("optimum".into(), optimum_json(dvs, o, results));
    }
    if let Some((all, front)) = &results.pareto {
        let mut head = vec![];
        for s in dvs {
            head.push(format!("{} ({})", s.name, parameter_unit(s.parameter).0));
        }
        for (n, u, _) in OB_DISPLAY {
            head.push(format!("{n} ({u})"));
        }
        let mut t = Table::new(head);
        for e in front {
            let mut row: Vec<f64> =
                e.x.iter()
                    .zip(dvs)
                    .map(|(v, s)| dv_display(s, *v))
                    .collect();
            row.extend(
                e.objectives
                    .iter()
                    .zip(OB_DISPLAY)
                    .map(|(v, (_, _, f))| v * f),
            );
            t.nums(row);
        }
        out.write("pareto.csv", &t.to_csv())?;
        if let Ok(svg) = pareto_plot(all) {
            out.write("pareto.svg", svg.as_bytes())?;
        }
        summary.insert(
            "pareto".into(),
            json!({
                "evaluated_designs": all.len(),
                "non_dominated": front,
            }),
        );
    }
    Ok(())
}

fn optimum_json(dvs: &[DesignVariableSpec], o: &OptimumReport, results: &Results) -> Value {
    let best_doe = results.doe.as_ref().map(|(d, _)| {
        let trial = d
            .trials
            .iter()
            .find(|t| t.values == o.start.evaluation.x)
            .map(|t| t.trial);
        json!({"trial": trial, "merit": o.start.merit, "x": o.start.evaluation.x})
    });
    json!({
        "variables": dvs.iter().zip(&o.x).map(|(d, x)| json!({"name": d.name, "value": x, "lower": d.lower, "upper": d.upper})).collect::<Vec<_>>(),
        "objectives": {
            "ob1_y_m": o.objectives[0],
            "ob2_z_m": o.objectives[1],
            "ob3_top_force_n": o.objectives[2],
            "ob4_bottom_force_n": o.objectives[3],
        },
        "merit": o.merit,
        "violation": o.violation,
        "evaluations": o.evaluations.len(),
        "iterations": o.iterations,
        "restarts": o.restarts,
        "reason": o.reason,
        "start_from_best_doe_trial": best_doe,
        "no_worse_than_start": o.merit <= o.start.merit,
        "within_bounds": dvs.iter().zip(&o.x).all(|(d, x)| *x >= d.lower && *x <= d.upper),
    })
}

fn pareto_plot(all: &[Evaluation]) -> Result<String, PlotError> {
    let objs: Vec<Vec<f64>> = all.iter().map(|e| e.objectives.clone()).collect();
    let front4 = non_dominated(&objs);
    let mut grid = Grid::new(2)
        .title("Evaluated designs: non-dominated in all four objectives highlighted")
        .panel_size(560.0, 380.0);
    for (a, b) in [(0usize, 2usize), (1, 3)] {
        let x: Vec<f64> = all
            .iter()
            .map(|e| e.objectives[a] * OB_DISPLAY[a].2)
            .collect();
        let y: Vec<f64> = all
            .iter()
            .map(|e| e.objectives[b] * OB_DISPLAY[b].2)
            .collect();
        let fig = pareto_figure(
            format!("{} against {}", OB_DISPLAY[b].0, OB_DISPLAY[a].0),
            Axis::linear(format!("{} ({})", OB_DISPLAY[a].0, OB_DISPLAY[a].1)),
            Axis::linear(format!("{} ({})", OB_DISPLAY[b].0, OB_DISPLAY[b].1)),
            &x,
            &y,
            &front4,
        )?;
        grid = grid.panel(fig);
    }
    grid.to_svg()
}
