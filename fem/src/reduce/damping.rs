//! Modal damping ratios of the retained modes.
//!
//! The default is the convention ADAMS/Flex applies to a flexible body without explicit
//! damping (MSC ADAMS/Flex, "Specifying modal damping"): ζ = 1 % for modes below 100 Hz,
//! 10 % from 100 Hz to below 1 kHz, 100 % (critical) at 1 kHz and above.

use serde::{Deserialize, Serialize};

use super::ReduceError;

/// How the damping ratio of each retained mode is chosen.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum Damping {
    /// The ADAMS default by frequency ([`adams_default_ratio`]).
    #[default]
    Adams,
    /// One ratio ζ (fraction of critical) for every mode.
    Ratio(f64),
    /// One ratio per retained mode, in mode order.
    PerMode(Vec<f64>),
}

/// The ADAMS default ratio for a mode of frequency `f_hz` (Hz): 0.01 below 100 Hz, 0.1 below
/// 1000 Hz, 1.0 above.
pub fn adams_default_ratio(f_hz: f64) -> f64 {
    if f_hz < 100.0 {
        0.01
    } else if f_hz < 1000.0 {
        0.1
    } else {
        1.0
    }
}

/// The damping ratio of each mode with frequencies `freqs_hz` (Hz).
///
/// # Errors
/// [`ReduceError::Damping`] for a negative or non-finite ratio, or a per-mode list whose length
/// differs from the number of modes.
pub fn damping_ratios(spec: &Damping, freqs_hz: &[f64]) -> Result<Vec<f64>, ReduceError> {
    let check = |z: f64| {
        if z.is_finite() && z >= 0.0 {
            Ok(z)
        } else {
            Err(ReduceError::Damping(format!(
                "damping ratio {z} is not a finite non-negative fraction of critical"
            )))
        }
    };
    match spec {
        Damping::Adams => Ok(freqs_hz.iter().map(|&f| adams_default_ratio(f)).collect()),
        Damping::Ratio(z) => {
            let z = check(*z)?;
            Ok(vec![z; freqs_hz.len()])
        }
        Damping::PerMode(v) => {
            if v.len() != freqs_hz.len() {
                return Err(ReduceError::Damping(format!(
                    "{} damping ratios given for {} retained modes (6 per interface point plus \
                     the fixed-interface modes)",
                    v.len(),
                    freqs_hz.len()
                )));
            }
            v.iter().map(|&z| check(z)).collect()
        }
    }
}
