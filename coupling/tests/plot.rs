//! Tests of the SVG plot writer (`coupling::report::plot`): well-formed XML, ticks of known
//! ranges, pixel mapping, line breaking at non-finite values, clipping, down-sampling,
//! escaping, contour iso-lines and the Pareto filter.

use coupling::report::plot::{
    Annotation, Axis, ContourPlot, Figure, Grid, LegendPosition, PlotError, Series, linear_ticks,
    log_ticks, min_max_decimate, non_dominated, pareto_figure,
};
use std::collections::HashSet;

// ------------------------------------------------------------------------------------------
// A tiny XML well-formedness checker (elements, attributes, entities, one root).
// ------------------------------------------------------------------------------------------

/// An element as the checker saw it: name and attributes (entity-decoded values).
#[derive(Debug, Clone)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    text: String,
}

impl Element {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(a, _)| a == k)
            .map(|(_, v)| v.as_str())
    }
}

fn decode(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let j = rest[i..]
            .find(';')
            .ok_or_else(|| format!("unterminated entity in {s:?}"))?;
        let ent = &rest[i + 1..i + j];
        out.push(match ent {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            e if e.starts_with("#x") => {
                char::from_u32(u32::from_str_radix(&e[2..], 16).map_err(|e| e.to_string())?)
                    .ok_or("bad char ref")?
            }
            e if e.starts_with('#') => {
                char::from_u32(e[1..].parse::<u32>().map_err(|e| e.to_string())?)
                    .ok_or("bad char ref")?
            }
            e => return Err(format!("unknown entity &{e};")),
        });
        rest = &rest[i + j + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Checks well-formedness; returns every element in document order.
fn check_xml(doc: &str) -> Result<Vec<Element>, String> {
    let mut s = doc;
    if let Some(r) = s.strip_prefix("<?xml") {
        let e = r.find("?>").ok_or("unterminated prolog")?;
        s = &r[e + 2..];
    }
    let mut stack: Vec<usize> = Vec::new();
    let mut all: Vec<Element> = Vec::new();
    let mut roots = 0;
    loop {
        let Some(i) = s.find('<') else {
            if !s.trim().is_empty() && stack.is_empty() {
                return Err("text after the root".into());
            }
            break;
        };
        let txt = &s[..i];
        if txt.contains('>') {
            return Err(format!("raw '>' in text {txt:?}"));
        }
        let t = decode(txt)?;
        if let Some(&top) = stack.last() {
            all[top].text.push_str(&t);
        } else if !t.trim().is_empty() {
            return Err(format!("text outside the root: {t:?}"));
        }
        s = &s[i..];
        if let Some(r) = s.strip_prefix("<!--") {
            let e = r.find("-->").ok_or("unterminated comment")?;
            s = &r[e + 3..];
            continue;
        }
        if let Some(r) = s.strip_prefix("</") {
            let e = r.find('>').ok_or("unterminated end tag")?;
            let name = r[..e].trim();
            let top = stack.pop().ok_or(format!("</{name}> without start"))?;
            if all[top].name != name {
                return Err(format!("</{name}> closes <{}>", all[top].name));
            }
            s = &r[e + 1..];
            continue;
        }
        // start tag
        let r = &s[1..];
        let name_end = r
            .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
            .ok_or("unterminated tag")?;
        let name = r[..name_end].to_string();
        if name.is_empty() || !name.chars().next().unwrap().is_alphabetic() {
            return Err(format!("bad element name {name:?}"));
        }
        let mut r = &r[name_end..];
        let mut attrs: Vec<(String, String)> = Vec::new();
        let self_closing;
        loop {
            r = r.trim_start();
            if let Some(q) = r.strip_prefix("/>") {
                self_closing = true;
                r = q;
                break;
            }
            if let Some(q) = r.strip_prefix('>') {
                self_closing = false;
                r = q;
                break;
            }
            let eq = r
                .find('=')
                .ok_or(format!("attribute without value in <{name}>"))?;
            let an = r[..eq].trim().to_string();
            if an.is_empty() || an.contains(|c: char| c.is_whitespace() || c == '<') {
                return Err(format!("bad attribute name {an:?} in <{name}>"));
            }
            let q = r[eq + 1..].trim_start();
            let quote = q.chars().next().ok_or("eof in attribute")?;
            if quote != '"' && quote != '\'' {
                return Err(format!("unquoted attribute {an} in <{name}>"));
            }
            let end = q[1..].find(quote).ok_or("unterminated attribute")?;
            let raw = &q[1..1 + end];
            if raw.contains('<') {
                return Err(format!("'<' in attribute {an}"));
            }
            if attrs.iter().any(|(a, _)| *a == an) {
                return Err(format!("duplicate attribute {an} in <{name}>"));
            }
            attrs.push((an, decode(raw)?));
            r = &q[end + 2..];
        }
        if stack.is_empty() {
            roots += 1;
        }
        all.push(Element {
            name,
            attrs,
            text: String::new(),
        });
        if !self_closing {
            stack.push(all.len() - 1);
        }
        s = r;
    }
    if let Some(&top) = stack.last() {
        return Err(format!("<{}> not closed", all[top].name));
    }
    if roots != 1 {
        return Err(format!("{roots} root elements"));
    }
    Ok(all)
}

fn svg_ok(doc: &str) -> Vec<Element> {
    let els = check_xml(doc).unwrap_or_else(|e| panic!("not well-formed: {e}"));
    let root = &els[0];
    assert_eq!(root.name, "svg");
    assert_eq!(root.attr("xmlns"), Some("http://www.w3.org/2000/svg"));
    assert!(root.attr("viewBox").is_some() && root.attr("width").is_some());
    assert_eq!(
        root.attr("font-family"),
        Some("DejaVu Sans, Arial, sans-serif")
    );
    // ids unique
    let mut ids = HashSet::new();
    for e in &els {
        if let Some(id) = e.attr("id") {
            assert!(ids.insert(id.to_string()), "duplicate id {id}");
        }
    }
    els
}

/// The numbers of a path's `d` attribute, grouped per sub-path (`M` starts one).
fn subpaths(d: &str) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cmd = ' ';
    let mut nums: Vec<f64> = Vec::new();
    let mut tok = String::new();
    let flush = |tok: &mut String, nums: &mut Vec<f64>| {
        if !tok.is_empty() {
            nums.push(tok.parse().unwrap());
            tok.clear();
        }
    };
    let emit = |cmd: char, nums: &mut Vec<f64>, out: &mut Vec<Vec<(f64, f64)>>| {
        match cmd {
            'M' => {
                out.push(vec![(nums[0], nums[1])]);
            }
            'L' => out.last_mut().unwrap().push((nums[0], nums[1])),
            _ => {}
        }
        nums.clear();
    };
    for c in d.chars() {
        if c.is_ascii_alphabetic() {
            flush(&mut tok, &mut nums);
            if cmd != ' ' {
                emit(cmd, &mut nums, &mut out);
            }
            cmd = c;
        } else if c == ' ' || c == ',' {
            flush(&mut tok, &mut nums);
        } else if c == '-' && !tok.is_empty() {
            flush(&mut tok, &mut nums);
            tok.push(c);
        } else {
            tok.push(c);
        }
    }
    flush(&mut tok, &mut nums);
    if cmd != ' ' {
        emit(cmd, &mut nums, &mut out);
    }
    out
}

/// The data paths of a figure: `<path>` elements with a series stroke (not the tick path).
fn data_paths(els: &[Element]) -> Vec<&Element> {
    els.iter()
        .filter(|e| {
            e.name == "path"
                && e.attr("stroke-linejoin") == Some("round")
                && e.attr("fill") == Some("none")
        })
        .collect()
}

fn labels(t: &[coupling::report::plot::Tick]) -> Vec<&str> {
    t.iter().map(|t| t.label.as_str()).collect()
}

// ------------------------------------------------------------------------------------------
// Ticks
// ------------------------------------------------------------------------------------------

#[test]
fn linear_ticks_of_unit_range() {
    let t = linear_ticks(0.0, 1.0, 5);
    assert_eq!(labels(&t), ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    for (k, tk) in t.iter().enumerate() {
        assert_eq!(
            tk.value,
            k as f64 / 5.0,
            "tick value is the double nearest k/5"
        );
    }
    // an auto axis over data 0.03..0.97 snaps to the same ticks
    let a = Axis::linear("x").resolve(Some((0.03, 0.97)), 5).unwrap();
    assert_eq!((a.min, a.max), (0.0, 1.0));
    assert_eq!(labels(&a.major), ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
}

#[test]
fn linear_tick_labels_have_no_rounding_noise() {
    let t = linear_ticks(0.0, 0.3, 3);
    assert_eq!(labels(&t), ["0", "0.1", "0.2", "0.3"]);
    let t = linear_ticks(-0.7, 0.7, 7);
    assert!(
        labels(&t).contains(&"-0.6") && labels(&t).contains(&"0.6"),
        "{t:?}"
    );
    let t = linear_ticks(0.0, 2e-5, 4);
    assert_eq!(labels(&t), ["0", "5e-6", "1e-5", "1.5e-5", "2e-5"]);
    let t = linear_ticks(0.0, 3e6, 3);
    assert_eq!(labels(&t), ["0", "1e6", "2e6", "3e6"]);
    let t = linear_ticks(0.0, 1200.0, 6);
    assert_eq!(
        labels(&t),
        ["0", "200", "400", "600", "800", "1000", "1200"]
    );
}

/// Over many seeded random ranges: ticks lie in the range, are evenly spaced by a 1-2-5
/// step, labels are short, distinct and parse back to the tick value.
#[test]
fn linear_ticks_random_ranges() {
    let mut seed: u64 = 7;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..2000 {
        let e = (rnd() * 16.0 - 8.0).round() as i32;
        let lo = (rnd() - 0.5) * 10f64.powi(e);
        let hi = lo + (0.05 + rnd()) * 10f64.powi(e);
        let target = 2 + (rnd() * 8.0) as usize;
        let t = linear_ticks(lo, hi, target);
        assert!(t.len() >= 2, "{lo} {hi} {target}: {t:?}");
        let step = t[1].value - t[0].value;
        let m = step / 10f64.powf(step.log10().floor());
        assert!(
            [1.0, 2.0, 5.0, 10.0].iter().any(|&c| (m - c).abs() < 1e-6),
            "step {step} is not 1-2-5"
        );
        let mut seen = HashSet::new();
        for tk in &t {
            assert!(tk.value >= lo - 1e-9 * step && tk.value <= hi + 1e-9 * step);
            assert!(tk.label.len() <= 9, "label {} too long", tk.label);
            assert!(
                seen.insert(tk.label.clone()),
                "duplicate label {}",
                tk.label
            );
            let back: f64 = tk.label.parse().unwrap();
            assert!(
                (back - tk.value).abs() <= 1e-9 * step.abs().max(tk.value.abs()),
                "{} vs {}",
                tk.label,
                tk.value
            );
        }
    }
}

#[test]
fn log_ticks_of_frequency_band() {
    let (major, minor) = log_ticks(0.01, 20.0);
    assert_eq!(labels(&major), ["0.01", "0.1", "1", "10"]);
    // minor ticks 2..9 in each full decade, and 20 at the end
    assert_eq!(minor.len(), 8 * 3 + 1);
    assert!(minor.contains(&0.02) && minor.contains(&9.0) && minor.contains(&20.0));
    // an auto log axis widens to decades
    let a = Axis::log("f").resolve(Some((0.013, 17.0)), 5).unwrap();
    assert_eq!((a.min, a.max), (0.01, 100.0));
    // small values: one notation for the axis
    let (major, _) = log_ticks(1e-7, 1e-2);
    assert_eq!(
        labels(&major),
        ["1e-7", "1e-6", "1e-5", "1e-4", "1e-3", "1e-2"]
    );
    // less than two decades: 2 and 5 labelled too
    let (major, _) = log_ticks(2.0, 30.0);
    assert_eq!(labels(&major), ["2", "5", "10", "20"]);
    // many decades: every second labelled
    let (major, _) = log_ticks(1e-10, 1e6);
    assert!(major.len() <= 9, "{major:?}");
}

#[test]
fn invalid_ranges_are_refused() {
    let e = Axis::log("Frequency (Hz)")
        .range(0.0, 20.0)
        .resolve(None, 5);
    assert!(matches!(e, Err(PlotError::InvalidRange { .. })));
    let e = Axis::linear("x").range(1.0, 1.0).resolve(None, 5);
    assert!(matches!(e, Err(PlotError::InvalidRange { .. })));
    let f = Figure::new("t").series(Series::line("a", vec![1.0, 2.0], vec![1.0]));
    assert!(matches!(
        f.to_svg(),
        Err(PlotError::LengthMismatch { x: 2, y: 1, .. })
    ));
    let f = Figure::new("t").series(Series::line("a", vec![1.0], vec![1.0]).on_y2());
    assert!(matches!(f.to_svg(), Err(PlotError::NoY2Axis { .. })));
}

// ------------------------------------------------------------------------------------------
// Mapping, lines, clipping, decimation
// ------------------------------------------------------------------------------------------

#[test]
fn point_maps_to_hand_computed_pixel() {
    let f = Figure::new("map")
        .x_axis(Axis::linear("x").range(0.0, 2.0))
        .y_axis(Axis::linear("y").range(-1.0, 1.0))
        .series(Series::scatter("p", vec![0.5], vec![0.5]));
    let fr = f.frame().unwrap();
    // by hand: x = left + (0.5 - 0)/(2 - 0)·w, y = top + (1 - (0.5 + 1)/2)·h
    let (px, py) = (fr.left + 0.25 * fr.width, fr.top + 0.25 * fr.height);
    let (qx, qy) = fr.to_px(0.5, 0.5).unwrap();
    assert!((qx - px).abs() < 1e-9 && (qy - py).abs() < 1e-9);
    let els = svg_ok(&f.to_svg().unwrap());
    let c = els.iter().find(|e| e.name == "circle").expect("a marker");
    let cx: f64 = c.attr("cx").unwrap().parse().unwrap();
    let cy: f64 = c.attr("cy").unwrap().parse().unwrap();
    assert!(
        (cx - px).abs() <= 0.005 && (cy - py).abs() <= 0.005,
        "{cx} {cy} vs {px} {py}"
    );
    // the plot area fits inside the figure with room for the labels
    assert!(fr.left > 30.0 && fr.left + fr.width < 800.0 && fr.top + fr.height < 470.0);

    // log axis: x = 1 on 0.01..100 is the middle; y = 10 on 1..1000 a third from the bottom
    let f = Figure::new("")
        .x_axis(Axis::log("f").range(0.01, 100.0))
        .y_axis(Axis::log("a").range(1.0, 1000.0));
    let fr = f.frame().unwrap();
    let (qx, qy) = fr.to_px(1.0, 10.0).unwrap();
    assert!((qx - (fr.left + 0.5 * fr.width)).abs() < 1e-9);
    assert!((qy - (fr.top + 2.0 / 3.0 * fr.height)).abs() < 1e-9);
    assert!(fr.to_px(0.0, 10.0).is_none() && fr.to_px(-1.0, 10.0).is_none());
}

#[test]
fn non_finite_points_break_the_line() {
    let x = vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let y = vec![0.0, 1.0, f64::NAN, 3.0, 4.0, f64::INFINITY, 6.0];
    let f = Figure::new("gaps").series(Series::line("y", x, y));
    let els = svg_ok(&f.to_svg().unwrap());
    let p = data_paths(&els);
    assert_eq!(p.len(), 1);
    let d = p[0].attr("d").unwrap();
    assert!(!d.contains("NaN") && !d.contains("inf"), "{d}");
    let sp = subpaths(d);
    assert_eq!(sp.len(), 3, "{d}");
    assert_eq!(sp.iter().map(Vec::len).collect::<Vec<_>>(), [2, 2, 1]);

    // non-positive values on a log axis break it the same way
    let f = Figure::new("").y_axis(Axis::log("a")).series(Series::line(
        "y",
        vec![1.0, 2.0, 3.0, 4.0],
        vec![1.0, 0.0, 3.0, 4.0],
    ));
    let els = svg_ok(&f.to_svg().unwrap());
    assert_eq!(subpaths(data_paths(&els)[0].attr("d").unwrap()).len(), 2);
}

#[test]
fn values_outside_a_fixed_range_are_clipped() {
    let x: Vec<f64> = (0..50).map(|i| i as f64 / 49.0).collect();
    let y: Vec<f64> = x.iter().map(|&x| if x > 0.5 { 1e300 } else { x }).collect();
    let f = Figure::new("clip")
        .x_axis(Axis::linear("x").range(0.0, 1.0))
        .y_axis(Axis::linear("y").range(0.0, 1.0))
        .series(Series::line("y", x, y));
    let fr = f.frame().unwrap();
    let svg = f.to_svg().unwrap();
    let els = svg_ok(&svg);
    assert!(els.iter().any(|e| e.name == "clipPath"));
    let d = data_paths(&els)[0].attr("d").unwrap().to_string();
    for sp in subpaths(&d) {
        for (px, py) in sp {
            assert!(
                px >= fr.left - 4.01 && px <= fr.left + fr.width + 4.01,
                "{px}"
            );
            assert!(
                py >= fr.top - 4.01 && py <= fr.top + fr.height + 4.01,
                "{py}"
            );
        }
    }
    // the segment from (24/49, 24/49) up to 1e300 leaves the area vertically above its start
    let last = subpaths(&d).last().unwrap().last().copied().unwrap();
    let (sx, _) = fr.to_px(24.0 / 49.0, 0.0).unwrap();
    assert!((last.0 - sx).abs() < 0.02, "{} vs {sx}", last.0);
    assert!((last.1 - (fr.top - 4.0)).abs() < 0.02);
}

#[test]
fn decimation_keeps_extremes() {
    let n = 100_000;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let x = i as f64 * 700.0 / n as f64;
            let mut y = (x * 0.37).sin() * (1.0 + 0.001 * x);
            if i == 31_415 {
                y = 9.0;
            }
            if i == 77_777 {
                y = -5.0;
            }
            (x, y)
        })
        .collect();
    let d = min_max_decimate(&pts, 1.0);
    assert!(d.len() <= 4 * 701, "{}", d.len());
    let max = d.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let min = d.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    assert_eq!((max, min), (9.0, -5.0));
    // order is preserved and the end points kept
    assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    assert_eq!(d[0], pts[0]);
    assert_eq!(*d.last().unwrap(), pts[n - 1]);
    // every column's extremes are kept
    for col in [0usize, 123, 699] {
        let in_col = |p: &&(f64, f64)| p.0.floor() as usize == col;
        let full = pts
            .iter()
            .filter(in_col)
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let dec = d
            .iter()
            .filter(in_col)
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(full, dec);
    }

    // a 100k-point figure stays small and keeps the spike
    let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
    let f = Figure::new("long").series(Series::line("y", x, y));
    let fr = f.frame().unwrap();
    let svg = f.to_svg().unwrap();
    assert!(svg.len() < 120_000, "{} bytes", svg.len());
    let els = svg_ok(&svg);
    let sp = subpaths(data_paths(&els)[0].attr("d").unwrap());
    let top = sp
        .iter()
        .flatten()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    let (_, spike_py) = fr.to_px(0.0, 9.0).unwrap();
    assert!((top - spike_py).abs() < 0.01, "{top} vs {spike_py}");
}

// ------------------------------------------------------------------------------------------
// Text, legend, annotations, grid
// ------------------------------------------------------------------------------------------

#[test]
fn labels_are_escaped() {
    let f = Figure::new("a < b & c > \"d\"")
        .x_axis(Axis::linear("x <m> & 'y'"))
        .y_axis(Axis::linear("F & G (N)"))
        .series(Series::line(
            "k < 5 & c > 0",
            vec![0.0, 1.0],
            vec![0.0, 1.0],
        ))
        .annotate(Annotation::vline(0.5, "peak <0.5> & more"))
        .annotate(Annotation::point(0.2, 0.2, "A & B"));
    let svg = f.to_svg().unwrap();
    assert!(svg.contains("a &lt; b &amp; c &gt; &quot;d&quot;"));
    let els = svg_ok(&svg);
    let texts: Vec<&str> = els
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    for want in [
        "a < b & c > \"d\"",
        "x <m> & 'y'",
        "F & G (N)",
        "k < 5 & c > 0",
        "peak <0.5> & more",
        "A & B",
    ] {
        assert!(texts.contains(&want), "missing {want:?} in {texts:?}");
    }
}

fn legend_rect(els: &[Element]) -> (f64, f64) {
    let r = els
        .iter()
        .find(|e| e.name == "rect" && e.attr("stroke") == Some("#8c8c8c"))
        .expect("legend box");
    (
        r.attr("x").unwrap().parse().unwrap(),
        r.attr("y").unwrap().parse().unwrap(),
    )
}

#[test]
fn legend_avoids_the_data() {
    // data fill the top right: the legend must move
    let x: Vec<f64> = (0..200).map(|i| i as f64 / 199.0).collect();
    let y: Vec<f64> = x.iter().map(|&x| x * x).collect();
    let f = Figure::new("")
        .x_axis(Axis::linear("x").range(0.0, 1.0))
        .y_axis(Axis::linear("y").range(0.0, 1.0))
        .series(Series::line("rising", x.clone(), y.clone()));
    let fr = f.frame().unwrap();
    let (lx, ly) = legend_rect(&svg_ok(&f.to_svg().unwrap()));
    assert!(
        lx < fr.left + 0.5 * fr.width && ly < fr.top + 0.5 * fr.height,
        "top left expected, got {lx} {ly}"
    );
    // falling data: top right is free, and it is the default on a tie
    let yf: Vec<f64> = x.iter().map(|&x| (1.0 - x) * (1.0 - x)).collect();
    let f = Figure::new("")
        .x_axis(Axis::linear("x").range(0.0, 1.0))
        .y_axis(Axis::linear("y").range(0.0, 1.0))
        .series(Series::line("falling", x.clone(), yf));
    let (lx, ly) = legend_rect(&svg_ok(&f.to_svg().unwrap()));
    assert!(lx > fr.left + 0.5 * fr.width && ly < fr.top + 0.5 * fr.height);
    // a fixed position is obeyed
    let f = f.legend(LegendPosition::BottomLeft);
    let (lx, ly) = legend_rect(&svg_ok(&f.to_svg().unwrap()));
    assert!(lx < fr.left + 0.5 * fr.width && ly > fr.top + 0.5 * fr.height);
    let f = f.legend(LegendPosition::Hidden);
    assert!(!f.to_svg().unwrap().contains("#8c8c8c"));
}

#[test]
fn right_axis_maps_its_own_range() {
    let f = Figure::new("speed")
        .x_axis(Axis::linear("Time (s)").range(0.0, 10.0))
        .y_axis(Axis::linear("Displacement (mm)").range(-5.0, 5.0))
        .y2_axis(Axis::linear("Drum speed (rpm)").range(0.0, 1200.0))
        .series(Series::line("y", vec![0.0, 10.0], vec![0.0, 0.0]))
        .series(Series::line("rpm", vec![0.0, 10.0], vec![0.0, 1200.0]).on_y2());
    let fr = f.frame().unwrap();
    let els = svg_ok(&f.to_svg().unwrap());
    let p = data_paths(&els);
    let sp = subpaths(p[1].attr("d").unwrap());
    let end = sp[0][1];
    assert!((end.0 - (fr.left + fr.width)).abs() < 0.01 && (end.1 - fr.top).abs() < 0.01);
    let texts: Vec<&str> = els
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert!(texts.contains(&"Drum speed (rpm)") && texts.contains(&"1200"));
}

#[test]
fn grid_aligns_panels_and_keeps_ids_unique() {
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
    let y: Vec<f64> = t.iter().map(|&t| t.sin()).collect();
    let z: Vec<f64> = t.iter().map(|&t| 1000.0 * t.cos()).collect();
    let g = Grid::new(1)
        .title("Spin-up")
        .share_x()
        .panel(
            Figure::new("Y")
                .x_axis(Axis::linear("Time (s)"))
                .y_axis(Axis::linear("Y (mm)"))
                .series(Series::line("y", t.clone(), y)),
        )
        .panel(
            Figure::new("Z")
                .x_axis(Axis::linear("Time (s)"))
                .y_axis(Axis::linear("Z (mm)"))
                .series(Series::line("z", t[..50].to_vec(), z[..50].to_vec())),
        );
    let els = svg_ok(&g.to_svg().unwrap());
    let clips: Vec<&Element> = els
        .iter()
        .filter(|e| e.name == "rect" && e.attr("fill").is_none() && e.attr("stroke").is_none())
        .collect();
    assert_eq!(clips.len(), 2, "one clip rectangle per panel");
    // same left edge and width (aligned, shared x range)
    assert_eq!(clips[0].attr("x"), clips[1].attr("x"));
    assert_eq!(clips[0].attr("width"), clips[1].attr("width"));
    // shared x: both panels label the same last tick
    let texts: Vec<&str> = els
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert_eq!(texts.iter().filter(|&&s| s == "10").count(), 2, "{texts:?}");
}

// ------------------------------------------------------------------------------------------
// Contour, Pareto
// ------------------------------------------------------------------------------------------

#[test]
fn contour_iso_lines_of_a_linear_field_are_straight() {
    // z = x: the iso-line of level c is the vertical line x = c
    let x: Vec<f64> = (0..11).map(|i| i as f64).collect();
    let y: Vec<f64> = (0..7).map(|j| j as f64 * 0.5).collect();
    let z: Vec<f64> = y.iter().flat_map(|_| x.iter().copied()).collect();
    let cp = ContourPlot::new(
        "z = x",
        Axis::linear("x (m)"),
        Axis::linear("y (m)"),
        x,
        y,
        z,
    )
    .colorbar_label("z (m)")
    .point(5.0, 1.5, "T5 & <centre>");
    let levels = cp.band_levels().unwrap();
    assert_eq!(levels.first(), Some(&0.0));
    assert_eq!(levels.last(), Some(&10.0));
    let svg = cp.to_svg().unwrap();
    let els = svg_ok(&svg);
    let iso = els
        .iter()
        .find(|e| e.name == "path" && e.attr("stroke") == Some("#1a1a1a"))
        .expect("iso-lines");
    let segs = subpaths(iso.attr("d").unwrap());
    // the plot area from the clip rectangle
    let clip = els.iter().find(|e| e.name == "clipPath").unwrap();
    let rect = &els[els.iter().position(|e| std::ptr::eq(e, clip)).unwrap() + 1];
    let left: f64 = rect.attr("x").unwrap().parse().unwrap();
    let width: f64 = rect.attr("width").unwrap().parse().unwrap();
    let inner: Vec<f64> = levels[1..levels.len() - 1].to_vec();
    for s in &segs {
        assert_eq!(s.len(), 2);
        // both ends at the same x, which is an inner level
        assert!((s[0].0 - s[1].0).abs() < 0.02, "{s:?}");
        let xv = (s[0].0 - left) / width * 10.0;
        assert!(inner.iter().any(|&c| (c - xv).abs() < 0.01), "x = {xv}");
    }
    // every inner level appears
    for c in &inner {
        assert!(
            segs.iter()
                .any(|s| ((s[0].0 - left) / width * 10.0 - c).abs() < 0.01)
        );
    }
    // band fills: one colour per band, colour bar label, trial label escaped
    let fills: HashSet<&str> = els
        .iter()
        .filter(|e| {
            e.name == "path"
                && e.attr("stroke-width") == Some("1")
                && e.attr("fill") != Some("none")
        })
        .map(|e| e.attr("fill").unwrap())
        .collect();
    assert_eq!(fills.len(), levels.len() - 1);
    assert!(svg.contains("T5 &amp; &lt;centre&gt;"));
    assert!(els.iter().any(|e| e.name == "text" && e.text == "z (m)"));
}

#[test]
fn contour_shape_errors() {
    let e = ContourPlot::new(
        "",
        Axis::linear("x"),
        Axis::linear("y"),
        vec![0.0, 1.0],
        vec![0.0, 1.0],
        vec![0.0; 3],
    );
    assert!(matches!(
        e.to_svg(),
        Err(PlotError::ContourShape { nx: 2, ny: 2, z: 3 })
    ));
    let e = ContourPlot::new(
        "",
        Axis::linear("x"),
        Axis::linear("y"),
        vec![1.0, 0.0],
        vec![0.0, 1.0],
        vec![0.0; 4],
    );
    assert!(matches!(
        e.to_svg(),
        Err(PlotError::ContourGrid { axis: "x" })
    ));
    let e = ContourPlot::new(
        "",
        Axis::linear("x"),
        Axis::linear("y"),
        vec![0.0, 1.0],
        vec![0.0, 1.0],
        vec![f64::NAN; 4],
    );
    assert!(matches!(e.to_svg(), Err(PlotError::ContourNoData)));
}

#[test]
fn pareto_filter_and_figure() {
    let pts = vec![
        vec![1.0, 5.0],
        vec![2.0, 3.0],
        vec![3.0, 3.0], // dominated by (2, 3)
        vec![4.0, 1.0],
        vec![4.0, 4.0], // dominated
        vec![f64::NAN, 0.0],
        vec![2.0, 3.0], // a duplicate is not dominated
    ];
    assert_eq!(
        non_dominated(&pts),
        [true, true, false, true, false, false, true]
    );
    // four objectives: a point best in one objective is never dominated
    let p4 = vec![
        vec![1.0, 9.0, 9.0, 9.0],
        vec![2.0, 2.0, 2.0, 2.0],
        vec![3.0, 3.0, 3.0, 3.0],
    ];
    assert_eq!(non_dominated(&p4), [true, true, false]);

    let x = [1.0, 2.0, 3.0, 4.0, 4.0];
    let y = [5.0, 3.0, 3.0, 1.0, 4.0];
    let front = non_dominated(
        &x.iter()
            .zip(&y)
            .map(|(&a, &b)| vec![a, b])
            .collect::<Vec<_>>(),
    );
    let f = pareto_figure(
        "P",
        Axis::linear("OB1 (mm)"),
        Axis::linear("OB3 (N)"),
        &x,
        &y,
        &front,
    )
    .unwrap()
    .annotate(Annotation::text(2.0, 3.0, "D2"));
    let els = svg_ok(&f.to_svg().unwrap());
    // 3 front diamonds + 2 grey circles (+ legend samples)
    let diamonds = els
        .iter()
        .filter(|e| {
            e.name == "path"
                && e.attr("d")
                    .is_some_and(|d| d.matches('L').count() == 3 && d.ends_with('Z'))
        })
        .count();
    assert_eq!(diamonds, 3 + 1);
    let circles = els.iter().filter(|e| e.name == "circle").count();
    assert_eq!(circles, 2 + 1);
    assert!(
        pareto_figure(
            "P",
            Axis::linear("a"),
            Axis::linear("b"),
            &x,
            &y,
            &front[..2]
        )
        .is_err()
    );
}

#[test]
fn degenerate_data_still_give_valid_figures() {
    let cases = vec![
        Figure::new("empty"),
        Figure::new("all missing").series(Series::line(
            "n",
            vec![f64::NAN; 3],
            vec![1.0, f64::NAN, 2.0],
        )),
        Figure::new("one point").series(Series::line("p", vec![1.0], vec![2.0])),
        Figure::new("constant")
            .series(Series::line("c", vec![0.0, 1.0, 2.0], vec![3.0, 3.0, 3.0]).markers()),
        Figure::new("log, non-positive only")
            .x_axis(Axis::log("f (Hz)"))
            .series(Series::line("z", vec![-1.0, 0.0], vec![1.0, 2.0])),
        Figure::new("").series(Series::line("", vec![0.0, 1.0], vec![0.0, 1.0])),
    ];
    for f in cases {
        let svg = f.to_svg().unwrap();
        let els = svg_ok(&svg);
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
        // every tick label parses as a number
        for e in els
            .iter()
            .filter(|e| e.name == "text" && e.attr("font-size") == Some("12"))
        {
            if e.text
                .chars()
                .all(|c| c.is_ascii_digit() || "-.e".contains(c))
            {
                assert!(e.text.parse::<f64>().is_ok(), "{}", e.text);
            }
        }
    }
    // a constant series gets a non-empty range around its value
    let a = Axis::linear("y").resolve(Some((3.0, 3.0)), 5).unwrap();
    assert!(a.min < 3.0 && a.max > 3.0);
}

#[test]
fn legend_moves_below_when_every_inside_place_hides_data() {
    // a zig-zag filling the whole plot area
    let x: Vec<f64> = (0..400).map(|i| i as f64 / 399.0).collect();
    let y: Vec<f64> = (0..400)
        .map(|i| if i % 2 == 0 { 0.0 } else { 1.0 })
        .collect();
    let f = Figure::new("")
        .x_axis(Axis::linear("x").range(0.0, 1.0))
        .y_axis(Axis::linear("y").range(0.0, 1.0))
        .series(Series::line("zig-zag", x, y));
    let svg = f.to_svg().unwrap();
    let els = svg_ok(&svg);
    let (_, ly) = legend_rect(&els);
    // the plot area of the final layout, from its clip rectangle
    let clip = els.iter().position(|e| e.name == "clipPath").unwrap();
    let top: f64 = els[clip + 1].attr("y").unwrap().parse().unwrap();
    let height: f64 = els[clip + 1].attr("height").unwrap().parse().unwrap();
    assert!(
        ly > top + height + 20.0,
        "legend at {ly}, plot bottom {}",
        top + height
    );
    assert!(ly < 500.0);
    // and it stays inside the figure, with the x label above it
    let xl = els
        .iter()
        .find(|e| e.name == "text" && e.text == "x")
        .unwrap();
    let xl_y: f64 = xl.attr("y").unwrap().parse().unwrap();
    assert!(xl_y < ly);
    // explicitly below works for a free plot too
    let f = Figure::new("")
        .series(Series::line("a", vec![0.0, 1.0], vec![0.0, 0.0]))
        .legend(LegendPosition::Below);
    let fr = f.frame().unwrap();
    let (_, ly) = legend_rect(&svg_ok(&f.to_svg().unwrap()));
    assert!(ly > fr.top + fr.height);
}

#[test]
fn numbers_for_labels_are_short() {
    use coupling::report::plot::format_number;
    assert_eq!(format_number(0.1 + 0.2, 3), "0.3");
    assert_eq!(format_number(2.4321, 3), "2.43");
    assert_eq!(format_number(14.5e-3, 3), "0.0145");
    assert_eq!(format_number(1.23e-5, 3), "1.23e-5");
    assert_eq!(format_number(1200.0, 4), "1200");
    assert_eq!(format_number(2.5e6, 3), "2.5e6");
    assert_eq!(format_number(-0.5, 2), "-0.5");
    assert_eq!(format_number(0.0, 3), "0");
}

#[test]
fn series_take_the_okabe_ito_palette_in_order() {
    use coupling::report::plot::{Color, PALETTE};
    let mut f = Figure::new("");
    for k in 0..10 {
        f = f.series(Series::line(
            format!("s{k}"),
            vec![0.0, 1.0],
            vec![k as f64, k as f64],
        ));
    }
    f = f.series(Series::line("fixed", vec![0.0, 1.0], vec![0.5, 0.5]).color(Color(1, 2, 3)));
    let els = svg_ok(&f.to_svg().unwrap());
    let strokes: Vec<&str> = data_paths(&els)
        .iter()
        .map(|e| e.attr("stroke").unwrap())
        .collect();
    assert_eq!(strokes.len(), 11);
    for (k, s) in strokes[..10].iter().enumerate() {
        assert_eq!(*s, PALETTE[k % 8].hex());
    }
    assert_eq!(strokes[10], "#010203");
    assert_eq!(PALETTE[0].hex(), "#0072b2");
}
