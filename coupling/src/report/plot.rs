//! Report-quality SVG plots without dependencies: line and scatter figures with linear or
//! logarithmic axes and an optional right-hand axis, multi-panel grids, filled contour plots
//! with iso-lines and a colour bar, and Pareto scatter plots.
//!
//! Every function is pure and returns the SVG document as a `String`; text is emitted as
//! SVG `<text>` (font family `DejaVu Sans, Arial, sans-serif`) and laid out by the viewer, so
//! no font file is needed. Output is SVG 1.1 (`xmlns`, `viewBox`, `width`, `height`).
//!
//! ```
//! use coupling::report::plot::{Axis, Figure, Series, Annotation};
//! let f: Vec<f64> = (1..=200).map(|i| 0.01 * 1.04f64.powi(i)).collect();
//! let amp: Vec<f64> = f.iter().map(|&f| 1.0 / ((1.0 - (f / 2.4f64).powi(2)).powi(2)
//!     + (0.1 * f / 2.4f64).powi(2)).sqrt()).collect();
//! let svg = Figure::new("Tub displacement Y")
//!     .x_axis(Axis::log("Frequency (Hz)").range(0.01, 20.0))
//!     .y_axis(Axis::linear("Amplitude (mm)"))
//!     .series(Series::line("k = 7.5 N/mm", f, amp))
//!     .annotate(Annotation::vline(2.4, "peak 2.40 Hz"))
//!     .to_svg()
//!     .unwrap();
//! assert!(svg.starts_with("<?xml"));
//! ```
//!
//! # Conventions
//! - Axis ticks: linear axes use steps of 1, 2 or 5 × 10ᵏ (the step whose tick count is
//!   nearest the number that fits the axis length); log axes put major ticks on decades and
//!   minor ticks at 2…9 × 10ᵏ. Labels are formatted from the step, so no rounding noise
//!   (`0.30000000000000004`) reaches the page; values of magnitude below 10⁻³ or from 10⁵ up
//!   are written in scientific notation (`1e-5`, `2.5e6`).
//! - Non-finite points (and non-positive values on a log axis) break a line into separate
//!   sub-paths; segments leaving a fixed range are cut at the edge (Liang–Barsky clipping)
//!   and the plot area is also a `clipPath`.
//! - Long polylines are reduced per pixel column to the first, minimum, maximum and last
//!   vertex of the column ([`min_max_decimate`]), which keeps every peak visible.
//! - Colours: the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal Design"), which is
//!   distinguishable with the common colour-vision deficiencies; contour fills use viridis
//!   (van der Walt & Smith 2015), perceptually uniform and colour-blind safe.

use std::fmt::Write as _;

/// The font family written on every SVG document.
pub const FONT_FAMILY: &str = "DejaVu Sans, Arial, sans-serif";
const TICK_FONT: f64 = 12.0;
const LABEL_FONT: f64 = 14.0;
const TITLE_FONT: f64 = 16.0;
const LEGEND_FONT: f64 = 12.0;
/// Mean advance of a character as a fraction of the font size (DejaVu Sans digits: 0.636 em).
const CHAR_W: f64 = 0.62;

/// Errors of plot construction: inconsistent data handed to the plot writer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// A series has different numbers of x and y values.
    #[error("series `{series}`: {x} x values but {y} y values")]
    LengthMismatch {
        /// Series name.
        series: String,
        /// Number of x values.
        x: usize,
        /// Number of y values.
        y: usize,
    },
    /// A fixed axis range is empty, not finite, or not positive on a log axis.
    #[error("axis `{axis}`: invalid range {min} .. {max}")]
    InvalidRange {
        /// Axis label.
        axis: String,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A series asks for the right-hand axis, but the figure has none.
    #[error("series `{series}` is on the right-hand axis, but the figure has no y2 axis")]
    NoY2Axis {
        /// Series name.
        series: String,
    },
    /// Contour data: the z array does not have `nx * ny` values, or a grid has fewer than 2.
    #[error("contour grid {nx} x {ny} needs {} z values (at least 2 x 2), got {z}", nx * ny)]
    ContourShape {
        /// Number of x grid values.
        nx: usize,
        /// Number of y grid values.
        ny: usize,
        /// Number of z values given.
        z: usize,
    },
    /// Contour grid values are not finite and strictly increasing.
    #[error("contour {axis} grid is not finite and strictly increasing")]
    ContourGrid {
        /// `"x"` or `"y"`.
        axis: &'static str,
    },
    /// Contour data have no finite z value.
    #[error("contour data have no finite z value")]
    ContourNoData,
}

// ---------------------------------------------------------------------------------------------
// Colours
// ---------------------------------------------------------------------------------------------

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// The colour as `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Okabe–Ito palette in the order series take it (blue, vermillion, bluish green, orange,
/// reddish purple, sky blue, black, yellow): the first colours contrast best on white.
pub const PALETTE: [Color; 8] = [
    Color(0x00, 0x72, 0xB2),
    Color(0xD5, 0x5E, 0x00),
    Color(0x00, 0x9E, 0x73),
    Color(0xE6, 0x9F, 0x00),
    Color(0xCC, 0x79, 0xA7),
    Color(0x56, 0xB4, 0xE9),
    Color(0x00, 0x00, 0x00),
    Color(0xF0, 0xE4, 0x42),
];

/// Viridis colour map at `t` in \[0, 1\] (clamped), interpolated linearly between nine
/// samples of the published map.
pub fn viridis(t: f64) -> Color {
    const S: [(u8, u8, u8); 9] = [
        (0x44, 0x01, 0x54),
        (0x47, 0x2d, 0x7b),
        (0x3b, 0x52, 0x8b),
        (0x2c, 0x72, 0x8e),
        (0x21, 0x91, 0x8c),
        (0x28, 0xae, 0x80),
        (0x5e, 0xc9, 0x62),
        (0xad, 0xdc, 0x30),
        (0xfd, 0xe7, 0x25),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * 8.0;
    let i = (s.floor() as usize).min(7);
    let f = s - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (S[i], S[i + 1]);
    Color(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

// ---------------------------------------------------------------------------------------------
// Axes and ticks
// ---------------------------------------------------------------------------------------------

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic.
    Log,
}

/// An axis: a label that carries the unit (`"Frequency (Hz)"`), a scale and an optional
/// fixed range. Without a fixed range the axis covers the data, widened to nice tick values
/// (linear) or whole decades (log).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    label: String,
    scale: Scale,
    range: Option<(f64, f64)>,
}

/// A labelled tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Position in data units.
    pub value: f64,
    /// Label text.
    pub label: String,
}

/// An axis resolved against data: its range and ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedAxis {
    /// Scale.
    pub scale: Scale,
    /// Lower end of the axis (data units).
    pub min: f64,
    /// Upper end of the axis (data units).
    pub max: f64,
    /// Labelled ticks, increasing.
    pub major: Vec<Tick>,
    /// Unlabelled minor ticks (log axes).
    pub minor: Vec<f64>,
}

impl ResolvedAxis {
    /// Fraction of the axis length at which `v` lies (0 at `min`, 1 at `max`); `None` for a
    /// non-finite value or a non-positive value on a log axis.
    pub fn fraction(&self, v: f64) -> Option<f64> {
        match self.scale {
            Scale::Linear if v.is_finite() => Some((v - self.min) / (self.max - self.min)),
            Scale::Log if v.is_finite() && v > 0.0 => {
                Some((v / self.min).log10() / (self.max / self.min).log10())
            }
            _ => None,
        }
    }
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }
    /// A base-10 logarithmic axis.
    pub fn log(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Log,
            range: None,
        }
    }
    /// Fixes the range; data outside it are clipped.
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }
    /// The label.
    pub fn label(&self) -> &str {
        &self.label
    }
    /// The scale.
    pub fn scale(&self) -> Scale {
        self.scale
    }

    /// Resolves the axis over the data extent `data` (`None`: no usable data) with about
    /// `target` intervals between linear ticks.
    ///
    /// # Errors
    /// [`PlotError::InvalidRange`] for a fixed range that is empty, not finite, or not
    /// positive on a log axis.
    pub fn resolve(
        &self,
        data: Option<(f64, f64)>,
        target: usize,
    ) -> Result<ResolvedAxis, PlotError> {
        let (min, max, fixed) = match self.range {
            Some((a, b)) => {
                let bad = !(a.is_finite() && b.is_finite() && a < b)
                    || (self.scale == Scale::Log && a <= 0.0);
                if bad {
                    return Err(PlotError::InvalidRange {
                        axis: self.label.clone(),
                        min: a,
                        max: b,
                    });
                }
                (a, b, true)
            }
            None => match self.scale {
                Scale::Linear => {
                    let (a, b) = data.unwrap_or((0.0, 1.0));
                    // constant data, or data constant up to rounding noise (a finite-difference
                    // sensitivity of a linear response): a range of ±10 % about the value
                    let (a, b) = if b - a <= 1e-9 * a.abs().max(b.abs()) {
                        let d = if a == 0.0 && b == 0.0 {
                            1.0
                        } else {
                            a.abs().max(b.abs()) * 0.1
                        };
                        (a - d, b + d)
                    } else {
                        (a, b)
                    };
                    (a, b, false)
                }
                Scale::Log => {
                    let (a, b) = data.unwrap_or((1.0, 10.0));
                    let lo = 10f64.powi(a.log10().floor() as i32);
                    let mut hi = 10f64.powi(b.log10().ceil() as i32);
                    if hi <= lo {
                        hi = lo * 10.0;
                    }
                    (lo, hi, true)
                }
            },
        };
        match self.scale {
            Scale::Linear => {
                let (step, k) = choose_step(min, max, target.max(1), !fixed);
                let (min, max) = if fixed {
                    (min, max)
                } else {
                    (
                        step_value((min / step + 1e-9).floor() as i64, step, k),
                        step_value((max / step - 1e-9).ceil() as i64, step, k),
                    )
                };
                let major = linear_ticks_with(min, max, step, k);
                Ok(ResolvedAxis {
                    scale: Scale::Linear,
                    min,
                    max,
                    major,
                    minor: Vec::new(),
                })
            }
            Scale::Log => {
                let (major, minor) = log_ticks(min, max);
                Ok(ResolvedAxis {
                    scale: Scale::Log,
                    min,
                    max,
                    major,
                    minor,
                })
            }
        }
    }
}

/// The 1-2-5 step whose number of intervals over `span` is nearest `target`, as
/// `(step, k)` with step = m·10ᵏ, m ∈ {1, 2, 5}.
pub fn nice_step(span: f64, target: usize) -> (f64, i32) {
    let span = if span.is_finite() && span > 0.0 {
        span
    } else {
        1.0
    };
    let raw = span / target as f64;
    let k0 = raw.log10().floor() as i32;
    let mut best = (f64::INFINITY, 1.0, k0);
    for k in [k0 - 1, k0, k0 + 1] {
        for m in [1u32, 2, 5] {
            let step = step_value(m as i64, 0.0, k);
            let n = span / step;
            let score = (n - target as f64).abs();
            if score < best.0 - 1e-9 {
                best = (score, step, k);
            }
        }
    }
    (best.1, best.2)
}

/// `i · step` computed exactly for step = m·10ᵏ: `(i·m)/10⁻ᵏ` for negative `k`, so
/// `3 · 0.2` is the double nearest 0.6. If `step` is zero, `i` is taken as the mantissa.
fn step_value(i: i64, step: f64, k: i32) -> f64 {
    let m = if step == 0.0 {
        1.0
    } else {
        (step / 10f64.powi(k)).round()
    };
    let im = i as f64 * m;
    if k < 0 {
        im / 10f64.powi(-k)
    } else {
        im * 10f64.powi(k)
    }
}

/// The 1-2-5 step for the range `[min, max]` whose number of tick intervals is nearest
/// `target`: over the range widened to multiples of the step when `snap`, else over the
/// ticks inside the range, of which there are at least two.
fn choose_step(min: f64, max: f64, target: usize, snap: bool) -> (f64, i32) {
    let span = max - min;
    let span = if span.is_finite() && span > 0.0 {
        span
    } else {
        1.0
    };
    let k0 = (span / target as f64).log10().floor() as i32;
    let mut best = (f64::INFINITY, 0.0, 0);
    for k in (k0 - 2)..=(k0 + 1) {
        for m in [1i64, 2, 5] {
            let step = step_value(m, 0.0, k);
            let tol = 1e-9;
            let n = if snap {
                (max / step - tol).ceil() - (min / step + tol).floor()
            } else {
                (max / step + tol).floor() - (min / step - tol).ceil()
            };
            if n < 1.0 {
                continue;
            }
            let score = (n - target as f64).abs();
            if score < best.0 - 1e-9 {
                best = (score, step, k);
            }
        }
    }
    if best.1 == 0.0 {
        return nice_step(span, target);
    }
    (best.1, best.2)
}

/// Linear ticks over `[min, max]` with about `target` intervals (1-2-5 steps); at least two
/// ticks lie in the range.
pub fn linear_ticks(min: f64, max: f64, target: usize) -> Vec<Tick> {
    let (step, k) = choose_step(min, max, target.max(1), false);
    linear_ticks_with(min, max, step, k)
}

fn linear_ticks_with(min: f64, max: f64, step: f64, k: i32) -> Vec<Tick> {
    let tol = step * 1e-9;
    let i0 = ((min - tol) / step).ceil() as i64;
    let i1 = ((max + tol) / step).floor() as i64;
    let sci = min.abs().max(max.abs()) >= 1e5 || min.abs().max(max.abs()) < 1e-3;
    (i0..=i1)
        .map(|i| {
            let value = step_value(i, step, k);
            let label = format_with_step(value, k, sci);
            Tick { value, label }
        })
        .collect()
}

/// Log ticks over `[min, max]` (min > 0): labelled decades and minor ticks at 2…9 × 10ᵏ.
/// When the range holds fewer than two decades, 2 × 10ᵏ and 5 × 10ᵏ are labelled too; when
/// it holds more than eight, every second (or third, …) decade is labelled. Labels are plain
/// decimals (`0.01`, `10`) when every labelled value lies in 10⁻³…10⁴, otherwise all are in
/// scientific notation (`1e-7`, `2e-5`), so one axis never mixes the two.
pub fn log_ticks(min: f64, max: f64) -> (Vec<Tick>, Vec<f64>) {
    let inside = |v: f64| v >= min * (1.0 - 1e-9) && v <= max * (1.0 + 1e-9);
    let k0 = min.log10().floor() as i32;
    let k1 = max.log10().ceil() as i32;
    let decades: Vec<i32> = (k0..=k1).filter(|&k| inside(decade(k))).collect();
    let every = decades.len().div_ceil(8).max(1) as i32;
    let dense = decades.len() < 2;
    let mut major = Vec::new();
    let mut minor = Vec::new();
    for k in k0..=k1 {
        let v = decade(k);
        if inside(v) {
            if k.rem_euclid(every) == 0 {
                major.push((1, k));
            } else {
                minor.push(v);
            }
        }
        for m in 2..=9 {
            let v = mantissa_decade(m, k);
            if !inside(v) {
                continue;
            }
            if dense && (m == 2 || m == 5) {
                major.push((m, k));
            } else if every == 1 {
                minor.push(v);
            }
        }
    }
    // one notation for the whole axis: plain decimals only if every label is short
    let plain = major.iter().all(|&(_, k)| (-3..=4).contains(&k));
    let major = major
        .into_iter()
        .map(|(m, k)| Tick {
            value: mantissa_decade(m, k),
            label: format_log(m, k, plain),
        })
        .collect();
    (major, minor)
}

fn decade(k: i32) -> f64 {
    mantissa_decade(1, k)
}

fn mantissa_decade(m: i64, k: i32) -> f64 {
    if k < 0 {
        m as f64 / 10f64.powi(-k)
    } else {
        m as f64 * 10f64.powi(k)
    }
}

fn format_log(m: i64, k: i32, plain: bool) -> String {
    if plain {
        let v = mantissa_decade(m, k);
        format!("{:.*}", (-k).max(0) as usize, v)
    } else {
        format!("{m}e{k}")
    }
}

/// Formats a tick value whose step is m·10ᵏ: `k` fixes the decimals, so no noise.
fn format_with_step(v: f64, k: i32, sci: bool) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !sci {
        return format!("{:.*}", (-k).max(0) as usize, v);
    }
    let mut e = v.abs().log10().floor() as i32;
    let mut s = format!("{:.*}", (e - k).max(0) as usize, v / 10f64.powi(e));
    if s.trim_start_matches('-').starts_with("10") {
        // the mantissa rounded up to 10 (log10 just below a power of ten)
        e += 1;
        s = format!("{:.*}", (e - k).max(0) as usize, v / 10f64.powi(e));
    }
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    format!("{s}e{e}")
}

/// Formats a number for a label without rounding noise: `sig` significant digits, trailing
/// zeros trimmed, scientific notation below 10⁻³ and from 10⁵ up (`"2.43"`, `"1.2e-5"`).
pub fn format_number(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    let sig = sig.max(1) as i32;
    if (-3..5).contains(&e) {
        let decimals = (sig - 1 - e).max(0) as usize;
        let s = format!("{:.*}", decimals, v);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{:.*e}", (sig - 1) as usize, v);
        let (m, ex) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{ex}")
    }
}

// ---------------------------------------------------------------------------------------------
// Series, annotations, legend
// ---------------------------------------------------------------------------------------------

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Circle.
    Circle,
    /// Square.
    Square,
    /// Triangle pointing up.
    Triangle,
    /// Diamond.
    Diamond,
}

/// A data series: a polyline, markers, or both.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    name: String,
    x: Vec<f64>,
    y: Vec<f64>,
    line: bool,
    marker: Option<Marker>,
    dashed: bool,
    color: Option<Color>,
    y2: bool,
    width: f64,
}

impl Series {
    /// A polyline through `(x[i], y[i])`.
    pub fn line(name: impl Into<String>, x: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Series {
            name: name.into(),
            x: x.into(),
            y: y.into(),
            line: true,
            marker: None,
            dashed: false,
            color: None,
            y2: false,
            width: 1.8,
        }
    }
    /// Markers only (a scatter plot).
    pub fn scatter(
        name: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        Series {
            line: false,
            marker: Some(Marker::Circle),
            ..Series::line(name, x, y)
        }
    }
    /// Adds circle markers at the data points.
    pub fn markers(self) -> Self {
        self.marker(Marker::Circle)
    }
    /// Adds markers of the given shape.
    pub fn marker(mut self, shape: Marker) -> Self {
        self.marker = Some(shape);
        self
    }
    /// Dashed line.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    /// Fixed colour instead of the next palette colour.
    pub fn color(mut self, c: Color) -> Self {
        self.color = Some(c);
        self
    }
    /// Line width in px (default 1.8).
    pub fn width(mut self, w: f64) -> Self {
        self.width = w;
        self
    }
    /// Plots against the right-hand axis.
    pub fn on_y2(mut self) -> Self {
        self.y2 = true;
        self
    }
    /// The name shown in the legend (empty: not in the legend).
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// Annotations drawn over the data.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Annotation {
    /// A dashed vertical line at `x` with a label near the top.
    VLine {
        /// Position (x data units).
        x: f64,
        /// Label.
        label: String,
    },
    /// A dashed horizontal line at `y` (left axis) with a label at the left.
    HLine {
        /// Position (y data units).
        y: f64,
        /// Label.
        label: String,
    },
    /// Text whose lower-left corner is just up-right of `(x, y)` (left axis).
    Text {
        /// x (data units).
        x: f64,
        /// y (data units).
        y: f64,
        /// Text.
        text: String,
    },
    /// A ringed point at `(x, y)` (left axis) with a label, e.g. "A: 14.5 mm at 10.4 s".
    Point {
        /// x (data units).
        x: f64,
        /// y (data units).
        y: f64,
        /// Label.
        label: String,
    },
}

impl Annotation {
    /// A vertical marker line with a label.
    pub fn vline(x: f64, label: impl Into<String>) -> Self {
        Annotation::VLine {
            x,
            label: label.into(),
        }
    }
    /// A horizontal marker line with a label.
    pub fn hline(y: f64, label: impl Into<String>) -> Self {
        Annotation::HLine {
            y,
            label: label.into(),
        }
    }
    /// Text at a point.
    pub fn text(x: f64, y: f64, text: impl Into<String>) -> Self {
        Annotation::Text {
            x,
            y,
            text: text.into(),
        }
    }
    /// A highlighted point with a label.
    pub fn point(x: f64, y: f64, label: impl Into<String>) -> Self {
        Annotation::Point {
            x,
            y,
            label: label.into(),
        }
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPosition {
    /// Inside the plot area where the box covers the fewest data points, markers and
    /// labels: a corner (top right, top left, bottom right, bottom left, in this order on a
    /// tie), else the middle of an edge. The default.
    Auto,
    /// Top right.
    TopRight,
    /// Top left.
    TopLeft,
    /// Bottom right.
    BottomRight,
    /// Bottom left.
    BottomLeft,
    /// Below the plot, under the x axis label, entries side by side (wrapped into rows).
    /// [`LegendPosition::Auto`] moves the legend here when every place inside the plot area
    /// would hide data and the plot area keeps at least 60 % of its height.
    Below,
    /// No legend.
    Hidden,
}

// ---------------------------------------------------------------------------------------------
// Figure
// ---------------------------------------------------------------------------------------------

/// A figure: one plot area with x, y and optional right-hand y2 axes, series, annotations
/// and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    title: String,
    x: Axis,
    y: Axis,
    y2: Option<Axis>,
    series: Vec<Series>,
    annotations: Vec<Annotation>,
    legend: LegendPosition,
    width: f64,
    height: f64,
}

/// The pixel frame of a laid-out figure: the plot area and the resolved axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Left edge of the plot area (px from the figure's left edge).
    pub left: f64,
    /// Top edge of the plot area (px).
    pub top: f64,
    /// Width of the plot area (px).
    pub width: f64,
    /// Height of the plot area (px).
    pub height: f64,
    /// The x axis.
    pub x: ResolvedAxis,
    /// The left y axis.
    pub y: ResolvedAxis,
    /// The right y axis.
    pub y2: Option<ResolvedAxis>,
}

impl Frame {
    /// Pixel position of a data point on the left axis (`None` if not mappable).
    pub fn to_px(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        self.map(x, y, &self.y)
    }
    /// Pixel position of a data point on the right axis.
    pub fn to_px_y2(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        self.map(x, y, self.y2.as_ref()?)
    }
    fn map(&self, x: f64, y: f64, ya: &ResolvedAxis) -> Option<(f64, f64)> {
        let fx = self.x.fraction(x)?;
        let fy = ya.fraction(y)?;
        Some((
            self.left + fx * self.width,
            self.top + (1.0 - fy) * self.height,
        ))
    }
}

fn extent(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in values {
        if !v.is_finite() || (log && v <= 0.0) {
            continue;
        }
        r = Some(match r {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    r
}

fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    }
}

fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * CHAR_W * size
}

/// The font size (at most `base`, at least 9 px) at which `s` fits in `avail` px.
fn fit_font(s: &str, base: f64, avail: f64) -> f64 {
    let w = text_width(s, base);
    if w <= avail || w == 0.0 {
        base
    } else {
        (base * avail / w).max(9.0)
    }
}

/// A bold title centred on `cx` if it fits there, shrunk and shifted to stay inside `w`.
fn title_text(out: &mut String, cx: f64, y: f64, w: f64, base: f64, s: &str) {
    let size = fit_font(s, base, w - 20.0);
    let tw = text_width(s, size);
    let cx = if tw + 20.0 >= w {
        w / 2.0
    } else {
        cx.clamp(10.0 + tw / 2.0, w - 10.0 - tw / 2.0)
    };
    text(out, cx, y, size, "middle", s, r#" font-weight="bold""#);
}

/// An axis label rotated to read upwards, centred on `(x, y)`, shrunk to fit `avail` px.
fn rotated_label(out: &mut String, x: f64, y: f64, avail: f64, s: &str) {
    let _ = writeln!(
        out,
        r#"<text x="0" y="0" font-size="{}" text-anchor="middle" transform="translate({} {}) rotate(-90)">{}</text>"#,
        n(fit_font(s, LABEL_FONT, avail)),
        n(x),
        n(y),
        escape(s)
    );
}

impl Figure {
    /// An empty figure of 800 × 500 px.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            x: Axis::linear("x"),
            y: Axis::linear("y"),
            y2: None,
            series: Vec::new(),
            annotations: Vec::new(),
            legend: LegendPosition::Auto,
            width: 800.0,
            height: 500.0,
        }
    }
    /// Sets the x axis.
    pub fn x_axis(mut self, a: Axis) -> Self {
        self.x = a;
        self
    }
    /// Sets the left y axis.
    pub fn y_axis(mut self, a: Axis) -> Self {
        self.y = a;
        self
    }
    /// Adds a right-hand y axis for series marked [`Series::on_y2`].
    pub fn y2_axis(mut self, a: Axis) -> Self {
        self.y2 = Some(a);
        self
    }
    /// Adds a series.
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// Adds an annotation.
    pub fn annotate(mut self, a: Annotation) -> Self {
        self.annotations.push(a);
        self
    }
    /// Sets the legend position.
    pub fn legend(mut self, p: LegendPosition) -> Self {
        self.legend = p;
        self
    }
    /// Sets the size in px (default 800 × 500).
    pub fn size(mut self, width: f64, height: f64) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    fn validate(&self) -> Result<(), PlotError> {
        for s in &self.series {
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch {
                    series: s.name.clone(),
                    x: s.x.len(),
                    y: s.y.len(),
                });
            }
            if s.y2 && self.y2.is_none() {
                return Err(PlotError::NoY2Axis {
                    series: s.name.clone(),
                });
            }
        }
        Ok(())
    }

    fn x_extent(&self) -> Option<(f64, f64)> {
        let log = self.x.scale == Scale::Log;
        let mut r = None;
        for s in &self.series {
            r = union(r, extent(s.x.iter().copied(), log));
        }
        for a in &self.annotations {
            let v = match a {
                Annotation::VLine { x, .. }
                | Annotation::Text { x, .. }
                | Annotation::Point { x, .. } => *x,
                Annotation::HLine { .. } => continue,
            };
            r = union(r, extent(std::iter::once(v), log));
        }
        r
    }

    fn y_extent(&self, right: bool) -> Option<(f64, f64)> {
        let axis = if right {
            self.y2.as_ref()
        } else {
            Some(&self.y)
        };
        let log = axis.is_some_and(|a| a.scale == Scale::Log);
        let xlog = self.x.scale == Scale::Log;
        let xr = self.x.range;
        let mut r = None;
        for s in self.series.iter().filter(|s| s.y2 == right) {
            // with a fixed x range, only the visible part sets the y range
            let ys = s.x.iter().zip(&s.y).filter_map(|(&x, &y)| match xr {
                Some((a, b)) if !(x >= a && x <= b) => None,
                _ if xlog && x <= 0.0 => None,
                _ => Some(y),
            });
            r = union(r, extent(ys, log));
        }
        if !right {
            for a in &self.annotations {
                let v = match a {
                    Annotation::HLine { y, .. }
                    | Annotation::Text { y, .. }
                    | Annotation::Point { y, .. } => *y,
                    Annotation::VLine { .. } => continue,
                };
                r = union(r, extent(std::iter::once(v), log));
            }
        }
        r
    }

    /// Lays the figure out at its own size: the plot area and the resolved axes.
    ///
    /// # Errors
    /// As [`Figure::to_svg`].
    pub fn frame(&self) -> Result<Frame, PlotError> {
        self.layout(
            self.width,
            self.height,
            None,
            self.legend == LegendPosition::Below,
        )
    }

    /// Names shown in the legend.
    fn legend_names(&self) -> Vec<&str> {
        if self.legend == LegendPosition::Hidden {
            return Vec::new();
        }
        self.series
            .iter()
            .filter(|s| !s.name.is_empty())
            .map(|s| s.name.as_str())
            .collect()
    }

    /// Lays out at `w × h`; `margins` forces the left and right margins (a grid aligns the
    /// plot areas of a column with them).
    fn layout(
        &self,
        w: f64,
        h: f64,
        margins: Option<(f64, f64)>,
        below: bool,
    ) -> Result<Frame, PlotError> {
        self.validate()?;
        let top = if self.title.is_empty() {
            14.0
        } else {
            14.0 + TITLE_FONT + 12.0
        };
        let mut bottom = 8.0 + TICK_FONT + 10.0 + LABEL_FONT + 10.0;
        if below {
            bottom += below_rows(&self.legend_names(), w).len() as f64 * LEGEND_ROW + 10.0 + 4.0;
        }
        let ph_est = (h - top - bottom).max(40.0);
        let ytarget = ((ph_est / 60.0).round() as usize).clamp(2, 10);
        let y = self.y.resolve(self.y_extent(false), ytarget)?;
        let y2 = match &self.y2 {
            Some(a) => Some(a.resolve(self.y_extent(true), ytarget)?),
            None => None,
        };
        let tick_w = |a: &ResolvedAxis| {
            a.major
                .iter()
                .map(|t| text_width(&t.label, TICK_FONT))
                .fold(0.0, f64::max)
        };
        let left = 12.0 + LABEL_FONT + 10.0 + tick_w(&y) + 8.0;
        let x_probe = self.x.resolve(self.x_extent(), 8)?;
        let label_w = tick_w(&x_probe).max(20.0);
        let right = match &y2 {
            Some(a) => 8.0 + tick_w(a) + 10.0 + LABEL_FONT + 12.0,
            // room for half of the last x tick label
            None => (label_w / 2.0 + 8.0).max(24.0),
        };
        let (left, right) = margins.unwrap_or((left, right));
        let pw = (w - left - right).max(40.0);
        let xtarget = ((pw / (label_w + 40.0)).floor() as usize).clamp(2, 10);
        let x = self.x.resolve(self.x_extent(), xtarget)?;
        Ok(Frame {
            left,
            top,
            width: pw,
            height: ph_est,
            x,
            y,
            y2,
        })
    }

    /// The figure as a stand-alone SVG document.
    ///
    /// # Errors
    /// [`PlotError::LengthMismatch`], [`PlotError::NoY2Axis`], [`PlotError::InvalidRange`].
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let mut out = String::new();
        svg_open(&mut out, self.width, self.height);
        self.render_auto(&mut out, self.width, self.height, "f0", None)?;
        out.push_str("</svg>\n");
        Ok(out)
    }

    /// Renders into `out` at the origin of the current user space with size `w × h`; ids
    /// (clip paths) are prefixed by `id`.
    fn render_auto(
        &self,
        out: &mut String,
        w: f64,
        h: f64,
        id: &str,
        margins: Option<(f64, f64)>,
    ) -> Result<(), PlotError> {
        let below = self.legend == LegendPosition::Below;
        let mut first = String::new();
        let hides = self.render(&mut first, w, h, id, margins, below)?;
        if hides && self.legend == LegendPosition::Auto {
            let h0 = self.layout(w, h, margins, false)?.height;
            let h1 = self.layout(w, h, margins, true)?.height;
            if h1 >= 0.6 * h0 {
                self.render(out, w, h, id, margins, true)?;
                return Ok(());
            }
        }
        out.push_str(&first);
        Ok(())
    }

    /// Renders; returns whether a legend placed inside the plot area hides data.
    fn render(
        &self,
        out: &mut String,
        w: f64,
        h: f64,
        id: &str,
        margins: Option<(f64, f64)>,
        below: bool,
    ) -> Result<bool, PlotError> {
        let fr = self.layout(w, h, margins, below)?;
        let mut hides = false;
        let (l, t, pw, ph) = (fr.left, fr.top, fr.width, fr.height);
        // title
        if !self.title.is_empty() {
            title_text(
                out,
                l + pw / 2.0,
                14.0 + TITLE_FONT * 0.8,
                w,
                TITLE_FONT,
                &self.title,
            );
        }
        // plot background, grid
        let _ = writeln!(
            out,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="white"/>"#,
            n(l),
            n(t),
            n(pw),
            n(ph)
        );
        out.push_str(r#"<g stroke-width="1" fill="none">"#);
        out.push('\n');
        for &v in &fr.x.minor {
            if let Some(f) = fr.x.fraction(v) {
                vline_px(out, l + f * pw, t, t + ph, "#efefef");
            }
        }
        for &v in &fr.y.minor {
            if let Some(f) = fr.y.fraction(v) {
                hline_px(out, l, l + pw, t + (1.0 - f) * ph, "#efefef");
            }
        }
        for tk in &fr.x.major {
            if let Some(f) = fr.x.fraction(tk.value) {
                vline_px(out, l + f * pw, t, t + ph, "#d4d4d4");
            }
        }
        for tk in &fr.y.major {
            if let Some(f) = fr.y.fraction(tk.value) {
                hline_px(out, l, l + pw, t + (1.0 - f) * ph, "#d4d4d4");
            }
        }
        out.push_str("</g>\n");

        // series, clipped
        let clip = format!("{id}-clip");
        let _ = writeln!(
            out,
            r#"<clipPath id="{clip}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
            n(l),
            n(t),
            n(pw),
            n(ph)
        );
        let _ = writeln!(out, r#"<g clip-path="url(#{clip})">"#);
        let mut occupied: Vec<(f64, f64)> = Vec::new();
        let mut entries = Vec::new();
        let mut auto = 0;
        let view = Rect {
            x0: l - 4.0,
            y0: t - 4.0,
            x1: l + pw + 4.0,
            y1: t + ph + 4.0,
        };
        for s in &self.series {
            let color = s.color.unwrap_or_else(|| {
                let c = PALETTE[auto % PALETTE.len()];
                auto += 1;
                c
            });
            let ya = if s.y2 {
                fr.y2.as_ref().expect("validated")
            } else {
                &fr.y
            };
            // pixel sub-paths, broken at unmappable points
            let mut parts: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (&x, &y) in s.x.iter().zip(&s.y) {
                match fr.map(x, y, ya) {
                    Some(p) if p.0.is_finite() && p.1.is_finite() => {
                        parts.last_mut().expect("non-empty").push(p)
                    }
                    _ => {
                        if !parts.last().expect("non-empty").is_empty() {
                            parts.push(Vec::new());
                        }
                    }
                }
            }
            parts.retain(|p| !p.is_empty());
            if s.line {
                let mut d = String::new();
                for p in &parts {
                    let p = if p.len() > 4 * pw as usize {
                        min_max_decimate(p, 1.0)
                    } else {
                        p.clone()
                    };
                    sample_occupancy(&p, &view, &mut occupied);
                    path_clipped(&mut d, &p, &view);
                }
                if !d.is_empty() {
                    let dash = if s.dashed {
                        r#" stroke-dasharray="7 4""#
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        out,
                        r#"<path d="{}" fill="none" stroke="{}" stroke-width="{}" stroke-linejoin="round" stroke-linecap="round"{dash}/>"#,
                        d.trim_end(),
                        color.hex(),
                        n(s.width)
                    );
                }
            }
            if let Some(shape) = s.marker {
                let mut g = String::new();
                for p in parts.iter().flatten() {
                    if view.contains(*p) {
                        marker(&mut g, shape, p.0, p.1, if s.line { 3.8 } else { 4.5 });
                        // a hidden marker is worse than a hidden stretch of line
                        for _ in 0..5 {
                            occupied.push(*p);
                        }
                    }
                }
                if !g.is_empty() {
                    let _ = writeln!(
                        out,
                        r#"<g fill="{}" stroke="white" stroke-width="0.8">{g}</g>"#,
                        color.hex()
                    );
                }
            }
            if !s.name.is_empty() {
                entries.push((s.name.clone(), color, s.line, s.dashed, s.marker));
            }
        }
        out.push_str("</g>\n");

        // annotations
        for a in &self.annotations {
            match a {
                Annotation::VLine { x, label } => {
                    let Some(f) = fr.x.fraction(*x) else { continue };
                    if !(0.0..=1.0).contains(&f) {
                        continue;
                    }
                    let px = l + f * pw;
                    let _ = writeln!(
                        out,
                        r##"<line x1="{0}" y1="{1}" x2="{0}" y2="{2}" stroke="#444444" stroke-width="1.2" stroke-dasharray="4 3"/>"##,
                        n(px),
                        n(t),
                        n(t + ph)
                    );
                    let tw = text_width(label, TICK_FONT);
                    let (tx, anchor, x0) = if px + 5.0 + tw > l + pw - 4.0 {
                        (px - 5.0, "end", px - 5.0 - tw)
                    } else {
                        (px + 5.0, "start", px + 5.0)
                    };
                    halo_text(out, tx, t + 16.0, TICK_FONT, anchor, label);
                    block(&mut occupied, x0, t + 4.0, x0 + tw, t + 20.0);
                }
                Annotation::HLine { y, label } => {
                    let Some(f) = fr.y.fraction(*y) else { continue };
                    if !(0.0..=1.0).contains(&f) {
                        continue;
                    }
                    let py = t + (1.0 - f) * ph;
                    let _ = writeln!(
                        out,
                        r##"<line x1="{0}" y1="{1}" x2="{2}" y2="{1}" stroke="#444444" stroke-width="1.2" stroke-dasharray="4 3"/>"##,
                        n(l),
                        n(py),
                        n(l + pw)
                    );
                    let tw = text_width(label, TICK_FONT);
                    halo_text(out, l + 6.0, py - 5.0, TICK_FONT, "start", label);
                    block(&mut occupied, l + 6.0, py - 18.0, l + 6.0 + tw, py - 2.0);
                }
                Annotation::Text { x, y, text: s } | Annotation::Point { x, y, label: s } => {
                    let Some((px, py)) = fr.to_px(*x, *y) else {
                        continue;
                    };
                    if !view.contains((px, py)) {
                        continue;
                    }
                    if matches!(a, Annotation::Point { .. }) {
                        let _ = writeln!(
                            out,
                            r#"<circle cx="{}" cy="{}" r="5" fill="none" stroke="black" stroke-width="1.5"/>"#,
                            n(px),
                            n(py)
                        );
                    }
                    let tw = text_width(s, TICK_FONT);
                    let right_side = px + 8.0 + tw <= l + pw;
                    let (tx, anchor, x0) = if right_side {
                        (px + 8.0, "start", px + 8.0)
                    } else {
                        (px - 8.0, "end", px - 8.0 - tw)
                    };
                    let ty = (py - 8.0).max(t + TICK_FONT + 2.0);
                    halo_text(out, tx, ty, TICK_FONT, anchor, s);
                    block(&mut occupied, x0, ty - TICK_FONT, x0 + tw, ty + 3.0);
                }
            }
        }

        draw_axes(
            out,
            &fr,
            &self.x.label,
            &self.y.label,
            self.y2.as_ref().map(|a| a.label.as_str()),
        );

        // legend
        let draw_entry = |out: &mut String,
                          x0: f64,
                          cy: f64,
                          (name, color, line, dashed, mk): &(
            String,
            Color,
            bool,
            bool,
            Option<Marker>,
        )| {
            if *line {
                let dash = if *dashed {
                    r#" stroke-dasharray="7 4""#
                } else {
                    ""
                };
                let _ = writeln!(
                    out,
                    r#"<line x1="{0}" y1="{2}" x2="{1}" y2="{2}" stroke="{3}" stroke-width="2"{dash}/>"#,
                    n(x0 + 10.0),
                    n(x0 + 40.0),
                    n(cy),
                    color.hex()
                );
            }
            if let Some(shape) = mk {
                let mut g = String::new();
                marker(&mut g, *shape, x0 + 25.0, cy, 3.8);
                let _ = writeln!(
                    out,
                    r#"<g fill="{}" stroke="white" stroke-width="0.8">{g}</g>"#,
                    color.hex()
                );
            }
            text(
                out,
                x0 + 48.0,
                cy + LEGEND_FONT * 0.35,
                LEGEND_FONT,
                "start",
                name,
                "",
            );
        };
        if below && !entries.is_empty() {
            let names: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
            let rows = below_rows(&names, w);
            let row_w =
                |r: &Vec<usize>| r.iter().map(|&i| below_entry_width(names[i])).sum::<f64>();
            let bw = rows.iter().map(row_w).fold(0.0, f64::max) + 4.0;
            let bh = rows.len() as f64 * LEGEND_ROW + 10.0;
            let x0 = (l + (pw - bw) / 2.0).clamp(4.0, (w - bw - 4.0).max(4.0));
            let y0 = t + ph + 8.0 + TICK_FONT + 10.0 + LABEL_FONT + 10.0;
            let _ = writeln!(
                out,
                r##"<rect x="{}" y="{}" width="{}" height="{}" fill="white" stroke="#8c8c8c" stroke-width="0.8" rx="3"/>"##,
                n(x0),
                n(y0),
                n(bw),
                n(bh)
            );
            for (r, row) in rows.iter().enumerate() {
                let cy = y0 + 5.0 + LEGEND_ROW * (r as f64 + 0.5);
                let mut x = x0 + 2.0 + (bw - 4.0 - row_w(row)) / 2.0;
                for &i in row {
                    draw_entry(out, x, cy, &entries[i]);
                    x += below_entry_width(names[i]);
                }
            }
        } else if self.legend != LegendPosition::Hidden && !entries.is_empty() {
            let row = LEGEND_ROW;
            let bw = 10.0
                + 30.0
                + 8.0
                + entries
                    .iter()
                    .map(|e| text_width(&e.0, LEGEND_FONT))
                    .fold(0.0, f64::max)
                + 10.0;
            let bh = entries.len() as f64 * row + 10.0;
            let inset = 8.0;
            let (xr, xc, xl) = (l + pw - inset - bw, l + (pw - bw) / 2.0, l + inset);
            let (yt, ym, yb) = (t + inset, t + (ph - bh) / 2.0, t + ph - inset - bh);
            // the four corners first (in this order of preference), then the edge middles
            let corners = [
                (xr, yt),
                (xl, yt),
                (xr, yb),
                (xl, yb),
                (xc, yt),
                (xc, yb),
                (xr, ym),
                (xl, ym),
            ];
            let idx = match self.legend {
                LegendPosition::TopRight => 0,
                LegendPosition::TopLeft => 1,
                LegendPosition::BottomRight => 2,
                LegendPosition::BottomLeft => 3,
                _ => {
                    let count = |&(x0, y0): &(f64, f64)| {
                        occupied
                            .iter()
                            .filter(|p| {
                                p.0 >= x0 - 4.0
                                    && p.0 <= x0 + bw + 4.0
                                    && p.1 >= y0 - 4.0
                                    && p.1 <= y0 + bh + 4.0
                            })
                            .count()
                    };
                    let mut best = 0;
                    let mut best_n = usize::MAX;
                    for (i, c) in corners.iter().enumerate() {
                        let k = count(c);
                        if k < best_n {
                            best = i;
                            best_n = k;
                        }
                    }
                    hides = best_n > 0;
                    best
                }
            };
            let (x0, y0) = corners[idx];
            let _ = writeln!(
                out,
                r##"<rect x="{}" y="{}" width="{}" height="{}" fill="white" fill-opacity="0.92" stroke="#8c8c8c" stroke-width="0.8" rx="3"/>"##,
                n(x0),
                n(y0),
                n(bw),
                n(bh)
            );
            for (i, e) in entries.iter().enumerate() {
                draw_entry(out, x0, y0 + 5.0 + row * (i as f64 + 0.5), e);
            }
        }
        Ok(hides)
    }
}

const LEGEND_ROW: f64 = LEGEND_FONT + 7.0;

/// Width of one legend entry in a legend below the plot.
fn below_entry_width(name: &str) -> f64 {
    48.0 + text_width(name, LEGEND_FONT) + 16.0
}

/// Legend entries below a plot of width `w`, greedily wrapped into rows.
fn below_rows(names: &[&str], w: f64) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut width = f64::INFINITY;
    for (i, name) in names.iter().enumerate() {
        let ew = below_entry_width(name);
        if width + ew > w - 20.0 {
            rows.push(Vec::new());
            width = 0.0;
        }
        rows.last_mut().expect("a row").push(i);
        width += ew;
    }
    rows
}

fn block(occupied: &mut Vec<(f64, f64)>, x0: f64, y0: f64, x1: f64, y1: f64) {
    // a label counts as many points: the legend must not hide it
    let mut y = y0;
    while y <= y1 {
        let mut x = x0;
        while x <= x1 {
            for _ in 0..4 {
                occupied.push((x, y));
            }
            x += 4.0;
        }
        y += 4.0;
    }
}

/// Points along a polyline every few px, for the legend's occupancy count.
fn sample_occupancy(p: &[(f64, f64)], view: &Rect, occ: &mut Vec<(f64, f64)>) {
    for w in p.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if !len.is_finite() {
            continue;
        }
        let k = ((len / 4.0).ceil() as usize).clamp(1, 2000);
        for j in 0..k {
            let s = j as f64 / k as f64;
            let q = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
            if view.contains(q) {
                occ.push(q);
            }
        }
    }
    if let Some(&q) = p.last()
        && view.contains(q)
    {
        occ.push(q);
    }
}

#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Rect {
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang–Barsky: the part of segment a→b inside `r`, as parameters (t0, t1).
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let s = q / p;
            if p < 0.0 {
                t0 = t0.max(s);
            } else {
                t1 = t1.min(s);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Appends the sub-paths of polyline `p` that lie inside `view` to the path data `d`.
fn path_clipped(d: &mut String, p: &[(f64, f64)], view: &Rect) {
    if p.len() == 1 {
        if view.contains(p[0]) {
            let _ = write!(d, "M{} {}h0 ", n(p[0].0), n(p[0].1));
        }
        return;
    }
    let mut pen_down = false;
    for w in p.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, view) {
            Some((t0, t1)) => {
                let at = |s: f64| (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
                let s = at(t0);
                if !pen_down || t0 > 0.0 {
                    let _ = write!(d, "M{} {}", n(s.0), n(s.1));
                }
                let e = at(t1);
                let _ = write!(d, "L{} {}", n(e.0), n(e.1));
                pen_down = t1 >= 1.0;
            }
            None => pen_down = false,
        }
    }
    d.push(' ');
}

/// Reduces a polyline to at most four vertices per column of width `column` (in the units
/// of the x coordinate): the first, the minimum-y, the maximum-y and the last vertex of each
/// run of consecutive points in one column, in their original order. The global minimum and
/// maximum, and every local peak wider than a column, survive.
pub fn min_max_decimate(points: &[(f64, f64)], column: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < points.len() {
        let col = (points[i].0 / column).floor();
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < points.len() && (points[j].0 / column).floor() == col {
            if points[j].1 < points[lo].1 {
                lo = j;
            }
            if points[j].1 > points[hi].1 {
                hi = j;
            }
            j += 1;
        }
        if j == i {
            // NaN x: keep as is
            out.push(points[i]);
            i += 1;
            continue;
        }
        let mut idx = [i, lo, hi, j - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for k in idx {
            if k != last {
                out.push(points[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

fn marker(out: &mut String, shape: Marker, x: f64, y: f64, r: f64) {
    let _ = match shape {
        Marker::Circle => write!(out, r#"<circle cx="{}" cy="{}" r="{}"/>"#, n(x), n(y), n(r)),
        Marker::Square => write!(
            out,
            r#"<rect x="{}" y="{}" width="{2}" height="{2}"/>"#,
            n(x - r * 0.9),
            n(y - r * 0.9),
            n(1.8 * r)
        ),
        Marker::Triangle => write!(
            out,
            r#"<path d="M{} {}L{} {}L{} {}Z"/>"#,
            n(x),
            n(y - 1.2 * r),
            n(x + 1.1 * r),
            n(y + 0.8 * r),
            n(x - 1.1 * r),
            n(y + 0.8 * r)
        ),
        Marker::Diamond => write!(
            out,
            r#"<path d="M{} {}L{} {}L{} {}L{} {}Z"/>"#,
            n(x),
            n(y - 1.3 * r),
            n(x + 1.1 * r),
            n(y),
            n(x),
            n(y + 1.3 * r),
            n(x - 1.1 * r),
            n(y)
        ),
    };
}

// ---------------------------------------------------------------------------------------------
// SVG helpers
// ---------------------------------------------------------------------------------------------

/// Escapes `&`, `<`, `>`, `"` and `'` for XML text and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' && c != '\r' => {}
            c => o.push(c),
        }
    }
    o
}

/// A coordinate with at most two decimals, no trailing zeros, no `-0`.
fn n(v: f64) -> String {
    let s = format!("{:.2}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

fn svg_open(out: &mut String, w: f64, h: f64) {
    let _ = writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{0}" height="{1}" viewBox="0 0 {0} {1}" font-family="{FONT_FAMILY}">"#,
        n(w),
        n(h)
    );
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{}" height="{}" fill="white"/>"#,
        n(w),
        n(h)
    );
}

fn text(out: &mut String, x: f64, y: f64, size: f64, anchor: &str, s: &str, extra: &str) {
    let _ = writeln!(
        out,
        r#"<text x="{}" y="{}" font-size="{}" text-anchor="{anchor}"{extra}>{}</text>"#,
        n(x),
        n(y),
        n(size),
        escape(s)
    );
}

/// Text with a white outline under it, readable over curves.
fn halo_text(out: &mut String, x: f64, y: f64, size: f64, anchor: &str, s: &str) {
    text(
        out,
        x,
        y,
        size,
        anchor,
        s,
        r#" fill="white" stroke="white" stroke-width="3" stroke-linejoin="round""#,
    );
    text(out, x, y, size, anchor, s, "");
}

fn vline_px(out: &mut String, x: f64, y0: f64, y1: f64, c: &str) {
    let _ = writeln!(
        out,
        r#"<line x1="{0}" y1="{1}" x2="{0}" y2="{2}" stroke="{c}"/>"#,
        n(x),
        n(y0),
        n(y1)
    );
}

fn hline_px(out: &mut String, x0: f64, x1: f64, y: f64, c: &str) {
    let _ = writeln!(
        out,
        r#"<line x1="{0}" y1="{2}" x2="{1}" y2="{2}" stroke="{c}"/>"#,
        n(x0),
        n(x1),
        n(y)
    );
}

// ---------------------------------------------------------------------------------------------
// Grid of panels
// ---------------------------------------------------------------------------------------------

/// Several figures in one SVG, filled row by row into `cols` columns, each panel with its
/// own axes (Fig. 8 style: Y and Z displacement histories stacked over a shared time axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    cols: usize,
    panels: Vec<Figure>,
    panel_width: f64,
    panel_height: f64,
    title: String,
    share_x: bool,
}

impl Grid {
    /// An empty grid of `cols` columns (at least 1); panels 800 × 300 px.
    pub fn new(cols: usize) -> Self {
        Grid {
            cols: cols.max(1),
            panels: Vec::new(),
            panel_width: 800.0,
            panel_height: 300.0,
            title: String::new(),
            share_x: false,
        }
    }
    /// Adds a panel (its own size is ignored; see [`Grid::panel_size`]).
    pub fn panel(mut self, f: Figure) -> Self {
        self.panels.push(f);
        self
    }
    /// Size of every panel in px.
    pub fn panel_size(mut self, w: f64, h: f64) -> Self {
        self.panel_width = w;
        self.panel_height = h;
        self
    }
    /// A title over the whole grid.
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = t.into();
        self
    }
    /// Gives every panel without a fixed x range the same x range: that of all panels' data.
    pub fn share_x(mut self) -> Self {
        self.share_x = true;
        self
    }

    /// The grid as one SVG document.
    ///
    /// # Errors
    /// The first error of a panel ([`Figure::to_svg`]).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let rows = self.panels.len().div_ceil(self.cols).max(1);
        let th = if self.title.is_empty() {
            0.0
        } else {
            TITLE_FONT + 20.0
        };
        let w = self.cols as f64 * self.panel_width;
        let h = th + rows as f64 * self.panel_height;
        let mut panels = self.panels.clone();
        if self.share_x {
            let ext = panels.iter().fold(None, |r, p| union(r, p.x_extent()));
            for p in panels.iter_mut().filter(|p| p.x.range.is_none()) {
                let target = 8;
                let a = p.x.resolve(ext, target)?;
                p.x.range = Some((a.min, a.max));
            }
        }
        // one left and one right margin per column, so the plot areas line up
        let mut margins = vec![(0.0f64, 0.0f64); self.cols];
        for (i, p) in panels.iter().enumerate() {
            let fr = p.layout(
                self.panel_width,
                self.panel_height,
                None,
                p.legend == LegendPosition::Below,
            )?;
            let m = &mut margins[i % self.cols];
            m.0 = m.0.max(fr.left);
            m.1 = m.1.max(self.panel_width - fr.left - fr.width);
        }
        let mut out = String::new();
        svg_open(&mut out, w, h);
        if !self.title.is_empty() {
            title_text(
                &mut out,
                w / 2.0,
                8.0 + TITLE_FONT,
                w,
                TITLE_FONT + 1.0,
                &self.title,
            );
        }
        for (i, p) in panels.iter().enumerate() {
            let (r, c) = (i / self.cols, i % self.cols);
            let _ = writeln!(
                out,
                r#"<g transform="translate({} {})">"#,
                n(c as f64 * self.panel_width),
                n(th + r as f64 * self.panel_height)
            );
            p.render_auto(
                &mut out,
                self.panel_width,
                self.panel_height,
                &format!("p{i}"),
                Some(margins[c]),
            )?;
            out.push_str("</g>\n");
        }
        out.push_str("</svg>\n");
        Ok(out)
    }
}

// ---------------------------------------------------------------------------------------------
// Contour plot
// ---------------------------------------------------------------------------------------------

/// A filled contour plot of z(x, y) on a rectangular grid, with iso-lines at the band
/// boundaries, a colour bar and labelled points (e.g. DOE trials) overlaid.
///
/// Each grid cell is split into four triangles about its centre (centre value: the mean of
/// the corners); z is linear on each triangle, so the band polygons (the triangle clipped
/// by `lo ≤ z ≤ hi`) and the iso-line segments (marching triangles) are exact for that
/// interpolant and agree with each other. Runs of cells wholly inside one band are merged
/// along rows, and the fills carry a 1 px stroke of their own colour so that anti-aliasing
/// renderers (Chromium) show no seams between neighbouring polygons.
#[derive(Debug, Clone, PartialEq)]
pub struct ContourPlot {
    title: String,
    x_axis: Axis,
    y_axis: Axis,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    z_label: String,
    levels: Option<Vec<f64>>,
    points: Vec<(f64, f64, String)>,
    width: f64,
    height: f64,
}

impl ContourPlot {
    /// Contour of `z[j * x.len() + i] = z(x[i], y[j])` (row `j` holds one y value).
    pub fn new(
        title: impl Into<String>,
        x_axis: Axis,
        y_axis: Axis,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        z: impl Into<Vec<f64>>,
    ) -> Self {
        ContourPlot {
            title: title.into(),
            x_axis,
            y_axis,
            x: x.into(),
            y: y.into(),
            z: z.into(),
            z_label: String::new(),
            levels: None,
            points: Vec::new(),
            width: 800.0,
            height: 560.0,
        }
    }
    /// The colour bar's label, with its unit (`"OB1 max Y (mm)"`).
    pub fn colorbar_label(mut self, l: impl Into<String>) -> Self {
        self.z_label = l.into();
        self
    }
    /// Explicit band boundaries (increasing); default: nice values over the data.
    pub fn levels(mut self, levels: Vec<f64>) -> Self {
        self.levels = Some(levels);
        self
    }
    /// A labelled point overlaid as a marker.
    pub fn point(mut self, x: f64, y: f64, label: impl Into<String>) -> Self {
        self.points.push((x, y, label.into()));
        self
    }
    /// Size in px (default 800 × 560).
    pub fn size(mut self, w: f64, h: f64) -> Self {
        self.width = w;
        self.height = h;
        self
    }

    /// The band boundaries used: the given levels or nice values covering the data.
    ///
    /// # Errors
    /// As [`ContourPlot::to_svg`].
    pub fn band_levels(&self) -> Result<Vec<f64>, PlotError> {
        self.validate()?;
        if let Some(l) = &self.levels {
            let ok = l.len() >= 2
                && l.iter().all(|v| v.is_finite())
                && l.windows(2).all(|w| w[0] < w[1]);
            if !ok {
                return Err(PlotError::InvalidRange {
                    axis: self.z_label.clone(),
                    min: l.first().copied().unwrap_or(f64::NAN),
                    max: l.last().copied().unwrap_or(f64::NAN),
                });
            }
            return Ok(l.clone());
        }
        let (lo, hi) = extent(self.z.iter().copied(), false).ok_or(PlotError::ContourNoData)?;
        let a = Axis::linear("").resolve(Some((lo, hi)), 8)?;
        Ok(a.major.iter().map(|t| t.value).collect())
    }

    fn validate(&self) -> Result<(), PlotError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx < 2 || ny < 2 || self.z.len() != nx * ny {
            return Err(PlotError::ContourShape {
                nx,
                ny,
                z: self.z.len(),
            });
        }
        for (g, axis) in [(&self.x, "x"), (&self.y, "y")] {
            if !(g.iter().all(|v| v.is_finite()) && g.windows(2).all(|w| w[0] < w[1])) {
                return Err(PlotError::ContourGrid { axis });
            }
        }
        Ok(())
    }

    /// The contour plot as an SVG document.
    ///
    /// # Errors
    /// [`PlotError::ContourShape`], [`PlotError::ContourGrid`], [`PlotError::ContourNoData`],
    /// [`PlotError::InvalidRange`] (axis ranges, or explicit levels not increasing).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let levels = self.band_levels()?;
        let (nx, ny) = (self.x.len(), self.y.len());
        let (w, h) = (self.width, self.height);
        let top = if self.title.is_empty() {
            14.0
        } else {
            14.0 + TITLE_FONT + 12.0
        };
        let bottom = 8.0 + TICK_FONT + 10.0 + LABEL_FONT + 10.0;
        let ph = (h - top - bottom).max(40.0);
        let xa = self.x_axis.clone().range(self.x[0], self.x[nx - 1]);
        let ya = self.y_axis.clone().range(self.y[0], self.y[ny - 1]);
        let zticks: Vec<String> = levels.iter().map(|&v| format_number(v, 4)).collect();
        let zw = zticks
            .iter()
            .map(|s| text_width(s, TICK_FONT))
            .fold(0.0, f64::max);
        let right = 18.0 + 18.0 + 8.0 + zw + 12.0 + LABEL_FONT + 12.0;
        let fig = Figure::new(self.title.clone())
            .x_axis(xa)
            .y_axis(ya)
            .legend(LegendPosition::Hidden)
            .size(w, h);
        let yres = fig
            .y
            .resolve(None, ((ph / 60.0).round() as usize).clamp(2, 10))?;
        let ytw = yres
            .major
            .iter()
            .map(|t| text_width(&t.label, TICK_FONT))
            .fold(0.0, f64::max);
        let left = 12.0 + LABEL_FONT + 10.0 + ytw + 8.0;
        let pw = (w - left - right).max(40.0);
        let xres = fig
            .x
            .resolve(None, ((pw / 90.0).floor() as usize).clamp(2, 10))?;
        let fr = Frame {
            left,
            top,
            width: pw,
            height: ph,
            x: xres,
            y: yres,
            y2: None,
        };
        let px = |i: usize, j: usize| -> (f64, f64) {
            fr.to_px(self.x[i], self.y[j])
                .unwrap_or((f64::NAN, f64::NAN))
        };

        let mut out = String::new();
        svg_open(&mut out, w, h);
        if !self.title.is_empty() {
            title_text(
                &mut out,
                left + pw / 2.0,
                14.0 + TITLE_FONT * 0.8,
                w,
                TITLE_FONT,
                &self.title,
            );
        }
        let nb = levels.len() - 1;
        let band_color = |b: usize| viridis((b as f64 + 0.5) / nb as f64);
        let mut bands = vec![String::new(); nb];
        let mut iso = String::new();
        // a run of whole cells of one band along a row, drawn as one quad: (band, first i)
        let mut run: Option<(usize, usize)> = None;
        let flush =
            |run: &mut Option<(usize, usize)>, bands: &mut Vec<String>, j: usize, i1: usize| {
                if let Some((b, i0)) = run.take() {
                    polygon(
                        &mut bands[b],
                        &[px(i0, j), px(i1, j), px(i1, j + 1), px(i0, j + 1)],
                    );
                }
            };
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                let zc: Vec<f64> = c.iter().map(|&(a, b)| self.z[b * nx + a]).collect();
                if zc.iter().any(|v| !v.is_finite()) {
                    flush(&mut run, &mut bands, j, i);
                    continue;
                }
                let pc: Vec<(f64, f64)> = c.iter().map(|&(a, b)| px(a, b)).collect();
                let zmin = zc.iter().copied().fold(f64::INFINITY, f64::min);
                let zmax = zc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                // whole cell in one band: extend the run
                let b0 = band_of(&levels, zmin);
                if let Some(b) = b0
                    && band_of(&levels, zmax) == Some(b)
                {
                    match run {
                        Some((rb, _)) if rb == b => {}
                        _ => {
                            flush(&mut run, &mut bands, j, i);
                            run = Some((b, i));
                        }
                    }
                    continue;
                }
                flush(&mut run, &mut bands, j, i);
                let centre = (
                    pc.iter().map(|p| p.0).sum::<f64>() / 4.0,
                    pc.iter().map(|p| p.1).sum::<f64>() / 4.0,
                );
                let zm = zc.iter().sum::<f64>() / 4.0;
                for k in 0..4 {
                    let tri = [
                        (pc[k], zc[k]),
                        (pc[(k + 1) % 4], zc[(k + 1) % 4]),
                        (centre, zm),
                    ];
                    for (b, s) in bands.iter_mut().enumerate() {
                        let (lo, hi) = (levels[b], levels[b + 1]);
                        let lo = if b == 0 { lo.min(zmin) } else { lo };
                        let hi = if b == nb - 1 { hi.max(zmax) } else { hi };
                        let poly = clip_scalar(&tri, lo, true);
                        let poly = clip_scalar(&poly, hi, false);
                        if poly.len() >= 3 {
                            let pts: Vec<(f64, f64)> = poly.iter().map(|q| q.0).collect();
                            polygon(s, &pts);
                        }
                    }
                    for &c in &levels[1..nb] {
                        if let Some((a, b)) = iso_segment(&tri, c) {
                            let _ = write!(iso, "M{} {}L{} {}", n(a.0), n(a.1), n(b.0), n(b.1));
                        }
                    }
                }
            }
            flush(&mut run, &mut bands, j, nx - 1);
        }
        let clip = "c0-clip";
        let _ = writeln!(
            out,
            r#"<clipPath id="{clip}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
            n(left),
            n(top),
            n(pw),
            n(ph)
        );
        let _ = writeln!(out, r#"<g clip-path="url(#{clip})">"#);
        for (b, d) in bands.iter().enumerate() {
            if d.is_empty() {
                continue;
            }
            let c = band_color(b).hex();
            let _ = writeln!(
                out,
                r#"<path d="{d}" fill="{c}" stroke="{c}" stroke-width="1" stroke-linejoin="round"/>"#
            );
        }
        if !iso.is_empty() {
            let _ = writeln!(
                out,
                r##"<path d="{iso}" fill="none" stroke="#1a1a1a" stroke-width="0.9" stroke-opacity="0.75" stroke-linecap="round"/>"##
            );
        }
        out.push_str("</g>\n");
        // axes: reuse the figure renderer's frame drawing by a figure without series
        draw_axes(&mut out, &fr, &fig.x.label, &fig.y.label, None);
        // points
        for (x, y, label) in &self.points {
            let Some((qx, qy)) = fr.to_px(*x, *y) else {
                continue;
            };
            if !(qx >= left - 1.0
                && qx <= left + pw + 1.0
                && qy >= top - 1.0
                && qy <= top + ph + 1.0)
            {
                continue;
            }
            let _ = writeln!(
                out,
                r#"<circle cx="{}" cy="{}" r="4.5" fill="white" stroke="black" stroke-width="1.5"/>"#,
                n(qx),
                n(qy)
            );
            if !label.is_empty() {
                let tw = text_width(label, TICK_FONT);
                let (tx, anchor) = if qx + 8.0 + tw > left + pw {
                    (qx - 8.0, "end")
                } else {
                    (qx + 8.0, "start")
                };
                let ty = if qy - 8.0 < top + TICK_FONT {
                    qy + 8.0 + TICK_FONT
                } else {
                    qy - 8.0
                };
                halo_text(&mut out, tx, ty, TICK_FONT, anchor, label);
            }
        }
        // colour bar
        let bx = left + pw + 18.0;
        let bwid = 18.0;
        let frac = |v: f64| (v - levels[0]) / (levels[nb] - levels[0]);
        for b in 0..nb {
            let y0 = top + (1.0 - frac(levels[b + 1])) * ph;
            let y1 = top + (1.0 - frac(levels[b])) * ph;
            let _ = writeln!(
                out,
                r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}"/>"#,
                n(bx),
                n(y0),
                n(bwid),
                n(y1 - y0 + 0.3),
                band_color(b).hex()
            );
        }
        let _ = writeln!(
            out,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black" stroke-width="1"/>"#,
            n(bx),
            n(top),
            n(bwid),
            n(ph)
        );
        let mut d = String::new();
        let mut last_y = f64::INFINITY;
        for (v, s) in levels.iter().zip(&zticks) {
            let y = top + (1.0 - frac(*v)) * ph;
            let _ = write!(d, "M{} {}h5", n(bx + bwid), n(y));
            if last_y - y >= TICK_FONT + 2.0 {
                text(
                    &mut out,
                    bx + bwid + 8.0,
                    y + TICK_FONT * 0.35,
                    TICK_FONT,
                    "start",
                    s,
                    "",
                );
                last_y = y;
            }
        }
        let _ = writeln!(out, r#"<path d="{d}" stroke="black" fill="none"/>"#);
        let zlab_x = bx + bwid + 8.0 + zw + 12.0 + LABEL_FONT * 0.8;
        rotated_label(&mut out, zlab_x, top + ph / 2.0, ph, &self.z_label);
        out.push_str("</svg>\n");
        Ok(out)
    }
}

/// Frame, ticks, tick labels and axis labels of a laid-out plot area.
fn draw_axes(out: &mut String, fr: &Frame, xlabel: &str, ylabel: &str, y2label: Option<&str>) {
    let (l, t, pw, ph) = (fr.left, fr.top, fr.width, fr.height);
    let _ = writeln!(
        out,
        r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black" stroke-width="1"/>"#,
        n(l),
        n(t),
        n(pw),
        n(ph)
    );
    let mut ticks = String::new();
    let mut last_right = f64::NEG_INFINITY;
    for tk in &fr.x.major {
        let Some(f) = fr.x.fraction(tk.value) else {
            continue;
        };
        let px = l + f * pw;
        let _ = write!(ticks, "M{} {}v5", n(px), n(t + ph));
        let tw = text_width(&tk.label, TICK_FONT);
        if px - tw / 2.0 > last_right + 4.0 {
            text(
                out,
                px,
                t + ph + 8.0 + TICK_FONT,
                TICK_FONT,
                "middle",
                &tk.label,
                "",
            );
            last_right = px + tw / 2.0;
        }
    }
    for &v in &fr.x.minor {
        if let Some(f) = fr.x.fraction(v) {
            let _ = write!(ticks, "M{} {}v3", n(l + f * pw), n(t + ph));
        }
    }
    let yticks = |out: &mut String, ticks: &mut String, a: &ResolvedAxis, right: bool| {
        let x0 = if right { l + pw } else { l };
        let sgn = if right { 1.0 } else { -1.0 };
        for tk in &a.major {
            let Some(f) = a.fraction(tk.value) else {
                continue;
            };
            let py = t + (1.0 - f) * ph;
            let _ = write!(ticks, "M{} {}h{}", n(x0), n(py), n(5.0 * sgn));
            text(
                out,
                x0 + sgn * 8.0,
                py + TICK_FONT * 0.35,
                TICK_FONT,
                if right { "start" } else { "end" },
                &tk.label,
                "",
            );
        }
        for &v in &a.minor {
            if let Some(f) = a.fraction(v) {
                let _ = write!(
                    ticks,
                    "M{} {}h{}",
                    n(x0),
                    n(t + (1.0 - f) * ph),
                    n(3.0 * sgn)
                );
            }
        }
    };
    yticks(out, &mut ticks, &fr.y, false);
    if let Some(a) = &fr.y2 {
        yticks(out, &mut ticks, a, true);
    }
    let _ = writeln!(
        out,
        r#"<path d="{ticks}" stroke="black" stroke-width="1" fill="none"/>"#
    );
    text(
        out,
        l + pw / 2.0,
        t + ph + 8.0 + TICK_FONT + 10.0 + LABEL_FONT,
        fit_font(xlabel, LABEL_FONT, pw),
        "middle",
        xlabel,
        "",
    );
    let tick_w = |a: &ResolvedAxis| {
        a.major
            .iter()
            .map(|t| text_width(&t.label, TICK_FONT))
            .fold(0.0, f64::max)
    };
    // rotated labels sit a fixed gap beyond their tick labels, whatever the margins
    let ylab_x = l - 8.0 - tick_w(&fr.y) - 10.0 - LABEL_FONT * 0.2;
    rotated_label(out, ylab_x, t + ph / 2.0, ph, ylabel);
    if let Some(label) = y2label {
        let x = l + pw + 8.0 + fr.y2.as_ref().map_or(0.0, tick_w) + 10.0 + LABEL_FONT * 0.8;
        rotated_label(out, x, t + ph / 2.0, ph, label);
    }
}

/// Index of the band `[levels[b], levels[b+1])` holding `z` (the last band is closed).
fn band_of(levels: &[f64], z: f64) -> Option<usize> {
    let nb = levels.len() - 1;
    (0..nb).find(|&b| z >= levels[b] && (z < levels[b + 1] || (b == nb - 1 && z <= levels[nb])))
}

/// Sutherland–Hodgman clip of a polygon with a linear scalar field by `z ≥ c` (`keep_above`)
/// or `z ≤ c`.
fn clip_scalar(poly: &[((f64, f64), f64)], c: f64, keep_above: bool) -> Vec<((f64, f64), f64)> {
    let inside = |z: f64| if keep_above { z >= c } else { z <= c };
    let mut out = Vec::with_capacity(poly.len() + 2);
    for k in 0..poly.len() {
        let a = poly[k];
        let b = poly[(k + 1) % poly.len()];
        let (ia, ib) = (inside(a.1), inside(b.1));
        if ia {
            out.push(a);
        }
        if ia != ib {
            let s = (c - a.1) / (b.1 - a.1);
            out.push((
                (a.0.0 + s * (b.0.0 - a.0.0), a.0.1 + s * (b.0.1 - a.0.1)),
                c,
            ));
        }
    }
    out
}

/// The iso-line segment of level `c` across a triangle with linear z (marching triangles).
fn iso_segment(tri: &[((f64, f64), f64); 3], c: f64) -> Option<((f64, f64), (f64, f64))> {
    let mut pts = Vec::with_capacity(2);
    for k in 0..3 {
        let a = tri[k];
        let b = tri[(k + 1) % 3];
        if (a.1 >= c) != (b.1 >= c) {
            let s = (c - a.1) / (b.1 - a.1);
            pts.push((a.0.0 + s * (b.0.0 - a.0.0), a.0.1 + s * (b.0.1 - a.0.1)));
        }
    }
    (pts.len() == 2).then(|| (pts[0], pts[1]))
}

fn polygon(d: &mut String, pts: &[(f64, f64)]) {
    for (k, p) in pts.iter().enumerate() {
        let _ = write!(d, "{}{} {}", if k == 0 { "M" } else { "L" }, n(p.0), n(p.1));
    }
    d.push('Z');
}

// ---------------------------------------------------------------------------------------------
// Pareto front
// ---------------------------------------------------------------------------------------------

/// Which points are non-dominated when every objective is minimised: point `i` is dominated
/// if some `j` is no worse in every objective and better in at least one. Points with a
/// non-finite objective are reported dominated. O(n² m).
pub fn non_dominated(objectives: &[Vec<f64>]) -> Vec<bool> {
    let finite = |p: &Vec<f64>| p.iter().all(|v| v.is_finite());
    objectives
        .iter()
        .map(|p| {
            finite(p)
                && !objectives.iter().any(|q| {
                    finite(q)
                        && q.len() == p.len()
                        && q.iter().zip(p).all(|(a, b)| a <= b)
                        && q.iter().zip(p).any(|(a, b)| a < b)
                })
        })
        .collect()
}

/// A Pareto scatter plot: dominated designs as grey circles, the non-dominated ones
/// (`front[i]`) as vermillion diamonds; if the highlighted points are also non-dominated
/// in these two objectives, they are joined by the attainment staircase (both minimised).
/// Add labels with [`Figure::annotate`].
///
/// # Errors
/// [`PlotError::LengthMismatch`] when `x`, `y` and `front` differ in length.
pub fn pareto_figure(
    title: impl Into<String>,
    x_axis: Axis,
    y_axis: Axis,
    x: &[f64],
    y: &[f64],
    front: &[bool],
) -> Result<Figure, PlotError> {
    if x.len() != y.len() || x.len() != front.len() {
        return Err(PlotError::LengthMismatch {
            series: "pareto".into(),
            x: x.len(),
            y: y.len().min(front.len()),
        });
    }
    let (mut dx, mut dy, mut fx, mut fy) = (vec![], vec![], vec![], vec![]);
    for i in 0..x.len() {
        if front[i] {
            fx.push(x[i]);
            fy.push(y[i]);
        } else {
            dx.push(x[i]);
            dy.push(y[i]);
        }
    }
    let mut fig = Figure::new(title).x_axis(x_axis).y_axis(y_axis);
    if !dx.is_empty() {
        fig =
            fig.series(Series::scatter("dominated designs", dx, dy).color(Color(0x99, 0x99, 0x99)));
    }
    let pts: Vec<Vec<f64>> = fx.iter().zip(&fy).map(|(&a, &b)| vec![a, b]).collect();
    if pts.len() >= 2 && non_dominated(&pts).iter().all(|&b| b) {
        let mut order: Vec<usize> = (0..fx.len()).collect();
        order.sort_by(|&a, &b| fx[a].total_cmp(&fx[b]));
        let (mut sx, mut sy) = (vec![], vec![]);
        for (k, &i) in order.iter().enumerate() {
            if k > 0 {
                sx.push(fx[i]);
                sy.push(*sy.last().expect("k > 0"));
            }
            sx.push(fx[i]);
            sy.push(fy[i]);
        }
        fig = fig.series(
            Series::line("", sx, sy)
                .color(PALETTE[1])
                .dashed()
                .width(1.2),
        );
    }
    if !fx.is_empty() {
        fig = fig.series(
            Series::scatter("non-dominated (Pareto set)", fx, fy)
                .marker(Marker::Diamond)
                .color(PALETTE[1]),
        );
    }
    Ok(fig)
}
