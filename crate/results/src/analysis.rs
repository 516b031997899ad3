//! What the results doc and its figures both compute from the results files: the data `render`
//! reads, the methods and families in the paper's order, each method's learning curve (the mean
//! over seeds), and the figures' file names. Pure functions; the doc ([`crate::doc`]) and the
//! figures ([`crate::figures`]) depend on this module, never on each other.

use crate::{Consistency, CurvePoint, Evaluations, Family, LearningCurves, Method, RunCurve, Trajectories};

/// Everything `render` reads; only the evaluations are required.
pub struct ResultsData {
    /// The results folder as the doc names it (`docs/results` for the main doc), so a second
    /// results set (e.g. a longer budget for some runs) renders with its own paths.
    pub folder: String,
    /// Arguments `render` needs beyond its defaults to write this doc (empty for the main doc).
    pub render_args: String,
    /// Markdown from the folder's `PREFACE.md`, put after the title: what sets this results set
    /// apart, in the words of whoever collected it (none for the main doc).
    pub preface: Option<String>,
    pub evaluations: Evaluations,
    pub curves: Option<LearningCurves>,
    pub trajectories: Option<Trajectories>,
    pub consistency: Option<Consistency>,
}

/// The methods, in the paper's order, with the paper's name of the analogous benchmark.
pub const MAIN_METHODS: [Method; 2] = [Method::AvNav, Method::Sa2AvNav];
pub const ABLATION_METHODS: [Method; 4] =
    [Method::AvNav, Method::AvNavLocationOnly, Method::AvNavClassifierOnly, Method::Sa2AvNav];
/// The two ablations of Table II (one SA² head each).
pub const ABLATIONS: [Method; 2] = [Method::AvNavLocationOnly, Method::AvNavClassifierOnly];
/// Our scene families and the paper's dataset each stands in for.
pub const FAMILIES: [(Family, &str); 2] = [(Family::Apartment, "Replica"), (Family::House, "MP3D")];
/// Seeds the issue asks for per apartment method (one for the house family's main methods).
pub const WANTED_SEEDS: usize = 3;
/// A main method's learning curve in one family: with one seed the run's own; with several, the
/// mean over the seeds at the checkpoints (and validations) that every seed has. The figure's
/// thick line, its reference lines, the caption and the analysis all use this one curve.
pub struct MethodCurve<'a> {
    pub curve: RunCurve,
    /// The runs it stands for, lowest seed first.
    pub seeds: Vec<&'a RunCurve>,
}

impl MethodCurve<'_> {
    pub fn is_mean(&self) -> bool {
        self.seeds.len() > 1
    }
}

pub fn method_curve<'a>(c: &'a LearningCurves, family: Family, method: Method) -> Option<MethodCurve<'a>> {
    let mut seeds: Vec<&RunCurve> = c.runs.iter().filter(|r| r.family == family && r.method == method).collect();
    seeds.sort_by_key(|r| r.seed);
    let first = *seeds.first()?;
    if seeds.len() == 1 {
        return Some(MethodCurve { curve: first.clone(), seeds });
    }
    let n = seeds.len() as f32;
    let mean = |points: fn(&RunCurve) -> &[CurvePoint]| -> Vec<CurvePoint> {
        points(first)
            .iter()
            .filter_map(|p| {
                let same: Vec<&CurvePoint> =
                    seeds.iter().filter_map(|r| points(r).iter().find(|q| q.update == p.update)).collect();
                (same.len() == seeds.len()).then(|| CurvePoint {
                    update: p.update,
                    env_steps: p.env_steps,
                    episodes: same.iter().map(|q| q.episodes).sum(),
                    success: same.iter().map(|q| q.success).sum::<f32>() / n,
                    spl: same.iter().map(|q| q.spl).sum::<f32>() / n,
                })
            })
            .collect()
    };
    let curve = RunCurve {
        run: format!("mean of {} seeds", seeds.len()),
        method,
        family,
        seed: first.seed,
        test_unheard: mean(|r| &r.test_unheard),
        validation: mean(|r| &r.validation),
        budget: first.budget,
    };
    Some(MethodCurve { curve, seeds })
}

/// Each main method's curve in `family` ([`method_curve`]), AV-Nav first.
pub fn curve_runs<'a>(c: &'a LearningCurves, family: Family) -> (Option<MethodCurve<'a>>, Option<MethodCurve<'a>>) {
    (method_curve(c, family, Method::AvNav), method_curve(c, family, Method::Sa2AvNav))
}

/// The best test-unheard SPL of a run and the env steps where it is first reached.
pub fn best_point(r: &RunCurve) -> Option<(f64, u64)> {
    r.test_unheard.iter().fold(None, |best: Option<(f64, u64)>, p| match best {
        Some((s, _)) if s >= f64::from(p.spl) => best,
        _ => Some((f64::from(p.spl), p.env_steps)),
    })
}

/// The first env steps where `r`'s test-unheard SPL reaches `level`.
pub fn first_reaching(r: &RunCurve, level: f64) -> Option<u64> {
    r.test_unheard.iter().find(|p| f64::from(p.spl) >= level).map(|p| p.env_steps)
}

/// The figures' file names (under `docs/figures/`), shared with the drawing code.
pub mod figure_names {
    pub fn learning_curves(family: crate::Family) -> String {
        format!("results-{family}-learning-curves.png")
    }
    pub const SAME_TASK_FOUR_SOUNDS: &str = "results-fig4-one-task-four-sounds.png";
    pub const ONE_PER_TEST_SCENE: &str = "results-fig5-one-task-per-test-scene.png";
    pub const CONSISTENCY_OVERLAYS: &str = "results-consistency-overlays.png";
    pub const CONSISTENCY_PER_TASK: &str = "results-consistency-per-task.png";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_method_curve_is_the_run_itself_or_the_mean_over_seeds_at_shared_checkpoints() {
        let point =
            |update: u64, spl: f32| CurvePoint { update, env_steps: update * 1200, episodes: 100, success: spl, spl };
        let run = |seed: u64, method: Method, test: Vec<CurvePoint>| RunCurve {
            run: format!("{method}_seed{seed}"),
            method,
            family: Family::Apartment,
            seed,
            test_unheard: test,
            validation: Vec::new(),
            budget: None,
        };
        let curves = LearningCurves {
            format: 2,
            episodes_per_checkpoint: 100,
            seed: 0,
            runs: vec![
                // Listed out of seed order; seed 1 lacks update 50, so the mean skips it.
                run(1, Method::AvNav, vec![point(25, 0.3), point(75, 0.6)]),
                run(0, Method::AvNav, vec![point(25, 0.1), point(50, 0.2), point(75, 0.4)]),
                run(0, Method::Sa2AvNav, vec![point(25, 0.5)]),
            ],
        };
        let (av, sa2) = curve_runs(&curves, Family::Apartment);
        let (av, sa2) = (av.unwrap(), sa2.unwrap());
        assert!(av.is_mean() && !sa2.is_mean());
        assert_eq!(av.seeds.iter().map(|r| r.seed).collect::<Vec<_>>(), [0, 1]);
        let mean: Vec<(u64, f32, u32)> = av.curve.test_unheard.iter().map(|p| (p.update, p.spl, p.episodes)).collect();
        assert_eq!(mean, [(25, (0.1 + 0.3) / 2.0, 200), (75, (0.4 + 0.6) / 2.0, 200)]);
        assert_eq!(sa2.curve, curves.runs[2]);
        assert!(method_curve(&curves, Family::House, Method::AvNav).is_none());
    }
}
