//! Parallel evaluation of the model closure at many design points.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::StudyError;

/// One evaluation of the model: the design point and its objectives.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Evaluation {
    /// Design-variable values (SI).
    pub x: Vec<f64>,
    /// Objectives (OB1, OB2, ...), in the model's units.
    pub objectives: Vec<f64>,
}

/// A progress callback that does nothing (pass `&silent`).
pub fn silent(_done: usize, _total: usize) {}

/// Evaluate `f` at every point in parallel (rayon's global pool), keeping the order of
/// `points`. `progress(done, total)` is called after each finished evaluation, from the
/// worker threads, with `done` counting up to `total` (in completion order).
///
/// Every evaluation must return the same number of objectives, all finite.
///
/// # Errors
/// The error of the lowest-index failing point ([`StudyError::Model`],
/// [`StudyError::NonFinite`], [`StudyError::ObjectiveCount`]), so the result does not
/// depend on thread scheduling. All points are evaluated before an error is returned.
pub fn evaluate_all<F, O, E>(
    points: &[Vec<f64>],
    f: &F,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Vec<f64>>, StudyError<E>>
where
    F: Fn(&[f64]) -> Result<O, E> + Sync,
    O: Into<Vec<f64>>,
    E: Send,
{
    let total = points.len();
    let done = AtomicUsize::new(0);
    let results: Vec<Result<Vec<f64>, E>> = points
        .par_iter()
        .map(|x| {
            let r = f(x).map(Into::into);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(d, total);
            r
        })
        .collect();
    let mut out = Vec::with_capacity(total);
    let mut expected = None;
    for (index, r) in results.into_iter().enumerate() {
        let obj = r.map_err(|source| StudyError::Model {
            index,
            point: points[index].clone(),
            source,
        })?;
        let n = *expected.get_or_insert(obj.len());
        if obj.len() != n {
            return Err(StudyError::ObjectiveCount {
                index,
                expected: n,
                got: obj.len(),
            });
        }
        if let Some(objective) = obj.iter().position(|v| !v.is_finite()) {
            return Err(StudyError::NonFinite {
                index,
                point: points[index].clone(),
                objective,
            });
        }
        out.push(obj);
    }
    Ok(out)
}
