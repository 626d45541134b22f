//! Pareto set (non-dominated filter) of objective vectors, all objectives minimised.
//!
//! `a` dominates `b` when `aⱼ ≤ bⱼ` for every objective and `aⱼ < bⱼ` for at least one
//! (Deb, *Multi-Objective Optimization using Evolutionary Algorithms*, 2001, Def. 2.5).

/// Whether `a` dominates `b` (minimisation). Vectors of different lengths never dominate.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(a, b)| a <= b)
        && a.iter().zip(b).any(|(a, b)| a < b)
}

/// Indices (ascending) of the non-dominated vectors among `objectives`. Equal vectors do not
/// dominate each other, so duplicates of a Pareto point are all kept. A vector with a NaN
/// is neither dominated through its NaN components nor dominating. `O(n² m)`.
pub fn pareto_front(objectives: &[Vec<f64>]) -> Vec<usize> {
    (0..objectives.len())
        .filter(|&i| {
            !objectives
                .iter()
                .enumerate()
                .any(|(j, o)| j != i && dominates(o, &objectives[i]))
        })
        .collect()
}

/// The non-dominated evaluations among `evaluations` (e.g. everything a design study, a DOE
/// and an optimisation evaluated), in first-seen order, each design point once (points equal
/// bit for bit are merged, keeping the first).
pub fn pareto_set(evaluations: &[super::Evaluation]) -> Vec<super::Evaluation> {
    let mut seen = std::collections::HashSet::new();
    let unique: Vec<&super::Evaluation> = evaluations
        .iter()
        .filter(|e| seen.insert(e.x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>()))
        .collect();
    let objectives: Vec<Vec<f64>> = unique.iter().map(|e| e.objectives.clone()).collect();
    pareto_front(&objectives)
        .into_iter()
        .map(|i| unique[i].clone())
        .collect()
}
