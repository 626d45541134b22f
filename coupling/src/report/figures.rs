//! The figures of a run, as SVG.

use crate::machine::Machine;
use crate::run::Results;

/// Every figure of `results`: (file name, SVG text).
pub fn all(_machine: &Machine, _results: &Results) -> Vec<(String, String)> {
    Vec::new()
}
