//! The cross-sound consistency measure of the "across sounds" view: how much the trajectories
//! of one task differ when only the sound changes. A semantic-agnostic agent (SA²) should walk
//! nearly the same path whatever the source plays; one that keys on what the sound is will not.
//!
//! **Path divergence** of two trajectories A and B (floor points, metres) is the symmetric mean
//! closest-point distance: `½ (mean_{a∈A} min_{b∈B} |a−b| + mean_{b∈B} min_{a∈A} |a−b|)`. It is 0
//! for identical paths, does not depend on how long the agent dithers on one node (unlike DTW)
//! and, being a mean, is not dominated by one detour (unlike the Hausdorff maximum). The
//! **cross-sound divergence** of a task is the mean over all pairs of sounds; lower is more
//! consistent.

pub type Path = Vec<[f32; 2]>;

fn mean_closest(a: &[[f32; 2]], b: &[[f32; 2]]) -> f64 {
    let sum: f64 = a
        .iter()
        .map(|p| b.iter().map(|q| f64::from((p[0] - q[0]).hypot(p[1] - q[1]))).fold(f64::INFINITY, f64::min))
        .sum();
    sum / a.len() as f64
}

/// The path divergence of two trajectories in metres; `NaN` when either is empty.
pub fn path_divergence(a: &[[f32; 2]], b: &[[f32; 2]]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    0.5 * (mean_closest(a, b) + mean_closest(b, a))
}

/// The mean path divergence over all pairs; `NaN` with fewer than two paths.
pub fn mean_pairwise_divergence(paths: &[Path]) -> f64 {
    let mut sum = 0.0;
    let mut pairs = 0u32;
    for (i, a) in paths.iter().enumerate() {
        for b in &paths[i + 1..] {
            sum += path_divergence(a, b);
            pairs += 1;
        }
    }
    if pairs == 0 {
        f64::NAN
    } else {
        sum / f64::from(pairs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_paths_have_zero_divergence() {
        let a: Path = vec![[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]];
        assert_eq!(path_divergence(&a, &a), 0.0);
        assert_eq!(mean_pairwise_divergence(&[a.clone(), a.clone(), a]), 0.0);
    }

    #[test]
    fn divergence_is_symmetric_and_in_metres() {
        let a: Path = vec![[0.0, 0.0], [1.0, 0.0]];
        let b: Path = vec![[0.0, 1.0], [1.0, 1.0]];
        assert!((path_divergence(&a, &b) - 1.0).abs() < 1e-9);
        let c: Path = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]];
        assert_eq!(path_divergence(&a, &c), path_divergence(&c, &a));
        // c shares a's points and adds one 2 m off: (0 + (0+0+2)/3) / 2.
        assert!((path_divergence(&a, &c) - 1.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn dwelling_on_a_node_does_not_change_divergence() {
        let a: Path = vec![[0.0, 0.0], [1.0, 0.0]];
        let dwell: Path = vec![[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0]];
        assert_eq!(path_divergence(&a, &dwell), 0.0);
    }

    #[test]
    fn fewer_than_two_paths_or_empty_paths_give_nan() {
        assert!(mean_pairwise_divergence(&[vec![[0.0, 0.0]]]).is_nan());
        assert!(path_divergence(&[], &[[0.0, 0.0]]).is_nan());
    }
}
