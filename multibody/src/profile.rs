//! Prescribed drum speed profiles: a table of (time, rpm), interpolated piecewise
//! linearly or by a monotone cubic, with the angle integrated exactly.

use crate::error::{Result, invalid};

/// How a [`SpeedProfile`] interpolates between its table points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Piecewise-linear speed (constant spin acceleration on each segment).
    #[default]
    Linear,
    /// Monotone piecewise-cubic Hermite speed (Fritsch & Carlson 1980, SIAM J. Numer.
    /// Anal. 17: interior slopes by the weighted harmonic mean of Fritsch & Butland, zero
    /// at a local extremum). The end slopes are zero, so the speed is C¹ also where the
    /// table ends and the speed is held constant.
    MonotoneCubic,
}

/// Drum speed as a function of time, from a table of (time s, speed rpm).
///
/// Outside the table the speed is held at its first / last value. The angle is the
/// exact integral of the interpolant (a quadratic per segment for [`Interpolation::Linear`],
/// a quartic for [`Interpolation::MonotoneCubic`]), with angle 0 at the first table time.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    t: Vec<f64>,
    /// Speed at the knots (rad/s).
    w: Vec<f64>,
    /// Slope at the left and right end of each segment (rad/s²).
    d: Vec<(f64, f64)>,
    /// Angle at the knots (rad).
    phi: Vec<f64>,
    interp: Interpolation,
}

/// rpm → rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;

impl SpeedProfile {
    /// Profile from (time s, speed rpm) points with strictly increasing times.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] when the table is empty, a value is not finite
    /// or times do not increase.
    pub fn from_rpm(points: &[(f64, f64)], interp: Interpolation) -> Result<Self> {
        if points.is_empty() {
            return Err(invalid("speed profile", "empty table"));
        }
        if points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
            return Err(invalid("speed profile", "non-finite entry"));
        }
        if points.windows(2).any(|w| w[1].0 <= w[0].0) {
            return Err(invalid("speed profile", "times must increase strictly"));
        }
        let t: Vec<f64> = points.iter().map(|p| p.0).collect();
        let w: Vec<f64> = points.iter().map(|p| p.1 * RPM).collect();
        let n = t.len();
        let delta: Vec<f64> = (0..n.saturating_sub(1))
            .map(|k| (w[k + 1] - w[k]) / (t[k + 1] - t[k]))
            .collect();
        let d: Vec<(f64, f64)> = match interp {
            Interpolation::Linear => delta.iter().map(|&s| (s, s)).collect(),
            Interpolation::MonotoneCubic => {
                let mut m = vec![0.0; n];
                for k in 1..n.saturating_sub(1) {
                    let (d0, d1) = (delta[k - 1], delta[k]);
                    if d0 * d1 > 0.0 {
                        let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
                        let (a, b) = (2.0 * h1 + h0, h1 + 2.0 * h0);
                        m[k] = (a + b) / (a / d0 + b / d1);
                    }
                }
                (0..n.saturating_sub(1)).map(|k| (m[k], m[k + 1])).collect()
            }
        };
        let mut phi = vec![0.0; n];
        for k in 0..n.saturating_sub(1) {
            phi[k + 1] = phi[k] + seg_angle(t[k + 1] - t[k], w[k], w[k + 1], d[k], 1.0);
        }
        Ok(Self {
            t,
            w,
            d,
            phi,
            interp,
        })
    }

    /// Constant speed (rpm) for all times.
    pub fn constant_rpm(rpm: f64) -> Self {
        Self {
            t: vec![0.0],
            w: vec![rpm * RPM],
            d: vec![],
            phi: vec![0.0],
            interp: Interpolation::Linear,
        }
    }

    /// The interpolation used.
    pub fn interpolation(&self) -> Interpolation {
        self.interp
    }

    /// Angle (rad), speed (rad/s) and spin acceleration (rad/s²) at time `t` (s).
    pub fn evaluate(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        if t <= self.t[0] {
            return (self.w[0] * (t - self.t[0]), self.w[0], 0.0);
        }
        if t >= self.t[n - 1] {
            return (
                self.phi[n - 1] + self.w[n - 1] * (t - self.t[n - 1]),
                self.w[n - 1],
                0.0,
            );
        }
        let k = match self.t.binary_search_by(|x| x.partial_cmp(&t).unwrap()) {
            Ok(i) => i.min(n - 2),
            Err(i) => i - 1,
        };
        let h = self.t[k + 1] - self.t[k];
        let s = (t - self.t[k]) / h;
        let (w0, w1, (d0, d1)) = (self.w[k], self.w[k + 1], self.d[k]);
        let (s2, s3) = (s * s, s * s * s);
        let w = (2.0 * s3 - 3.0 * s2 + 1.0) * w0
            + (s3 - 2.0 * s2 + s) * h * d0
            + (-2.0 * s3 + 3.0 * s2) * w1
            + (s3 - s2) * h * d1;
        let a = ((6.0 * s2 - 6.0 * s) * w0
            + (3.0 * s2 - 4.0 * s + 1.0) * h * d0
            + (-6.0 * s2 + 6.0 * s) * w1
            + (3.0 * s2 - 2.0 * s) * h * d1)
            / h;
        (self.phi[k] + seg_angle(h, w0, w1, (d0, d1), s), w, a)
    }

    /// Speed (rad/s) at time `t` (s).
    pub fn speed(&self, t: f64) -> f64 {
        self.evaluate(t).1
    }

    /// Angle (rad) at time `t` (s), zero at the first table time.
    pub fn angle(&self, t: f64) -> f64 {
        self.evaluate(t).0
    }

    /// Highest speed of the table (rad/s).
    pub fn max_speed(&self) -> f64 {
        self.w.iter().fold(0.0f64, |a, &b| a.max(b.abs()))
    }
}

/// ∫₀^{s h} of the cubic Hermite speed on one segment (exact).
fn seg_angle(h: f64, w0: f64, w1: f64, (d0, d1): (f64, f64), s: f64) -> f64 {
    let (s2, s3, s4) = (s * s, s * s * s, s * s * s * s);
    h * ((s4 / 2.0 - s3 + s) * w0
        + (s4 / 4.0 - 2.0 * s3 / 3.0 + s2 / 2.0) * h * d0
        + (-s4 / 2.0 + s3) * w1
        + (s4 / 4.0 - s3 / 3.0) * h * d1)
}
