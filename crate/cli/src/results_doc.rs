//! `docs/RESULTS.md` as a pure function of the results files (`sasavan_results`): tables in
//! the paper's format (three decimals), captions, and an analysis whose every number and
//! verdict is computed here from the files. Nothing in the doc is typed by hand except the
//! paper's own figures, quoted for reference from `shared/reference/soundspaces-spec.md` §7.

use sasavan_results::{
    method_label, Bank, BaselineResults, Consistency, Evaluations, Hearing, LearningCurves, ModelResults, RunCurve,
    TaskRuns, Trajectories,
};
use sasavan_sim::metrics::EpisodeMetrics;
use std::fmt::Write;

/// Everything `render` reads; only the evaluations are required.
pub struct ResultsData {
    pub evaluations: Evaluations,
    pub curves: Option<LearningCurves>,
    pub trajectories: Option<Trajectories>,
    pub consistency: Option<Consistency>,
}

/// The methods, in the paper's order, with the paper's name of the analogous benchmark.
pub const MAIN_METHODS: [&str; 2] = ["av_nav", "sa2_av_nav"];
pub const ABLATION_METHODS: [&str; 4] = ["av_nav", "av_nav_location_only", "av_nav_classifier_only", "sa2_av_nav"];
/// Our scene families and the paper's dataset each stands in for.
pub const FAMILIES: [(&str, &str); 2] = [("apartment", "Replica"), ("house", "MP3D")];
/// Seeds the issue asks for per main method.
const WANTED_SEEDS: usize = 3;
/// The reference's training budget (SoundSpaces / SA² train AV-Nav for 30 M+ env steps).
const REFERENCE_ENV_STEPS: f64 = 30e6;

/// SR / SPL / SNA the paper reports (Table I, II), from `soundspaces-spec.md` §7. `None` where
/// the spec does not quote it.
fn paper(method: &str, dataset: &str, hearing: Hearing) -> Option<[f64; 3]> {
    match (method, dataset, hearing) {
        ("av_nav", "Replica", Hearing::Unheard) => Some([0.576, 0.394, 0.180]),
        ("av_nav", "MP3D", Hearing::Unheard) => Some([0.359, 0.105, 0.109]),
        ("sa2_av_nav", "Replica", Hearing::Unheard) => Some([0.823, 0.606, 0.330]),
        ("sa2_av_nav", "MP3D", Hearing::Unheard) => Some([0.602, 0.198, 0.171]),
        ("sa2_av_nav", "Replica", Hearing::Heard) => Some([0.898, 0.689, 0.400]),
        ("av_nav_location_only", "Replica", Hearing::Unheard) => Some([0.749, 0.584, 0.292]),
        ("av_nav_classifier_only", "Replica", Hearing::Unheard) => Some([0.766, 0.588, 0.266]),
        _ => None,
    }
}

/// A metric as the paper prints it: `0.576`.
pub fn f3(v: f64) -> String {
    format!("{v:.3}")
}

/// A signed difference: `+0.040`, `−0.012`.
fn signed(v: f64) -> String {
    if v.abs() < 0.0005 {
        "0.000".into()
    } else if v < 0.0 {
        format!("−{:.3}", -v)
    } else {
        format!("+{v:.3}")
    }
}

/// The three reported metrics of a mean.
fn triple(m: &EpisodeMetrics) -> [f64; 3] {
    [f64::from(m.success), f64::from(m.spl), f64::from(m.sna)]
}

/// The models of (family, method), one per seed.
fn models_of<'a>(e: &'a Evaluations, family: &str, method: &str) -> Vec<&'a ModelResults> {
    e.models.iter().filter(|m| m.family == family && m.method == method).collect()
}

/// Mean, sample standard deviation (0 for one value) and count.
fn mean_sd(values: &[f64]) -> (f64, f64, usize) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, 0.0, 0);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 { (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
    (mean, sd, n)
}

/// One group's SR / SPL / SNA over seeds for (bank, hearing), with the episodes per seed.
struct Cell {
    mean: [f64; 3],
    sd: [f64; 3],
    seeds: usize,
    episodes: u32,
}

fn cell(models: &[&ModelResults], bank: Bank, hearing: Hearing) -> Option<Cell> {
    let rows: Vec<(&EpisodeMetrics, u32)> = models
        .iter()
        .filter_map(|m| m.results.iter().find(|r| r.bank == bank && r.hearing == hearing))
        .map(|r| (&r.mean, r.episodes))
        .collect();
    if rows.is_empty() {
        return None;
    }
    let mut mean = [0.0; 3];
    let mut sd = [0.0; 3];
    for k in 0..3 {
        let v: Vec<f64> = rows.iter().map(|(m, _)| triple(m)[k]).collect();
        (mean[k], sd[k], _) = mean_sd(&v);
    }
    Some(Cell { mean, sd, seeds: rows.len(), episodes: rows.iter().map(|r| r.1).min().unwrap_or(0) })
}

fn cell_text(c: &Option<Cell>) -> [String; 3] {
    match c {
        None => ["not run".into(), "—".into(), "—".into()],
        Some(c) if c.seeds > 1 => [0, 1, 2].map(|k| format!("{} ± {}", f3(c.mean[k]), f3(c.sd[k]))),
        Some(c) => c.mean.map(f3),
    }
}

fn baseline<'a>(e: &'a Evaluations, family: &str, agent: &str, hearing: Hearing) -> Option<&'a BaselineResults> {
    e.baselines.iter().find(|b| b.family == family && b.agent == agent && b.hearing == hearing)
}

fn row(out: &mut String, name: &str, cells: &[String]) {
    let _ = writeln!(out, "| {name} | {} |", cells.join(" | "));
}

/// Standard error of the difference of two success rates (pooled, so that a rate of 0 from
/// finitely many episodes is not taken as exact).
fn difference_se(p1: f64, n1: u32, p2: f64, n2: u32) -> f64 {
    if n1 == 0 || n2 == 0 {
        return f64::NAN;
    }
    let (n1, n2) = (f64::from(n1), f64::from(n2));
    let pooled = (p1 * n1 + p2 * n2) / (n1 + n2);
    (pooled * (1.0 - pooled) * (1.0 / n1 + 1.0 / n2)).sqrt()
}

/// Standard error of a success rate from `n` episodes.
fn rate_se(p: f64, n: u32) -> f64 {
    if n == 0 {
        return f64::NAN;
    }
    (p * (1.0 - p) / f64::from(n)).sqrt()
}

fn hours(seconds: f64) -> String {
    format!("{:.1} h", seconds / 3600.0)
}

fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, ch) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

fn seeds_label(models: &[&ModelResults]) -> String {
    match models.len() {
        1 => "1 seed".into(),
        n => format!("{n} seeds, mean ± sd"),
    }
}

/// Whether a model trained on the recorded pack (so the pack's heard categories are heard).
fn trained_on_real(m: &ModelResults) -> bool {
    m.trained_sounds == "real" || m.trained_sounds == "both"
}

/// Table I analogue for one family.
fn table_one(out: &mut String, e: &Evaluations, family: &str, dataset: &str) {
    let any = MAIN_METHODS.iter().any(|m| !models_of(e, family, m).is_empty());
    let _ = writeln!(out, "### {family} family ({dataset} analogue)\n");
    if !any {
        let _ = writeln!(
            out,
            "**Not run**: `models/index.json` lists no {family} model. The paper's {dataset} figures for reference \
             (unheard SR / SPL / SNA): AV-Nav {}, SA²+AV-Nav {}.\n",
            paper("av_nav", dataset, Hearing::Unheard).map_or("—".into(), |p| p.map(f3).join(" / ")),
            paper("sa2_av_nav", dataset, Hearing::Unheard).map_or("—".into(), |p| p.map(f3).join(" / ")),
        );
        return;
    }
    for bank in Bank::ALL {
        let bank_text = match bank {
            Bank::Embedded => "embedded bank (the committed episodes' own sounds)",
            Bank::Real => "recorded pack (`real/…`, each episode's sound re-drawn with one seed for every model)",
        };
        let _ = writeln!(out, "Sounds from the {bank_text}:\n");
        let _ = writeln!(out, "| Method | Heard SR | Heard SPL | Heard SNA | Unheard SR | Unheard SPL | Unheard SNA |");
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        let mut footnote = false;
        for (agent, label) in [("random", "Random"), ("random-oracle-stop", "Random (oracle stop)")] {
            let cells: Vec<String> = Hearing::ALL
                .iter()
                .flat_map(|h| match baseline(e, family, agent, *h) {
                    Some(b) => triple(&b.mean).map(f3),
                    None => ["not run".into(), "—".into(), "—".into()],
                })
                .collect();
            row(out, label, &cells);
        }
        for method in MAIN_METHODS {
            let models = models_of(e, family, method);
            let cells: Vec<String> = Hearing::ALL.iter().flat_map(|h| cell_text(&cell(&models, bank, *h))).collect();
            let mark = if bank == Bank::Real && !models.is_empty() && !models.iter().all(|m| trained_on_real(m)) {
                footnote = true;
                " †"
            } else {
                ""
            };
            let seeds = if models.is_empty() { String::new() } else { format!(", {}", seeds_label(&models)) };
            row(out, &format!("{} (ours{seeds}){mark}", method_label(method)), &cells);
        }
        let (av, sa2) = (models_of(e, family, "av_nav"), models_of(e, family, "sa2_av_nav"));
        if !av.is_empty() && !sa2.is_empty() {
            let cells: Vec<String> = Hearing::ALL
                .iter()
                .flat_map(|h| match (cell(&av, bank, *h), cell(&sa2, bank, *h)) {
                    (Some(a), Some(s)) => [0, 1, 2].map(|k| signed(s.mean[k] - a.mean[k])),
                    _ => ["—".into(), "—".into(), "—".into()],
                })
                .collect();
            row(out, "SA² − AV-Nav (ours)", &cells);
        }
        let cells: Vec<String> = Hearing::ALL
            .iter()
            .flat_map(|h| match baseline(e, family, "shortest-path", *h) {
                Some(b) => triple(&b.mean).map(f3),
                None => ["not run".into(), "—".into(), "—".into()],
            })
            .collect();
        row(out, "Oracle (shortest path)", &cells);
        for method in MAIN_METHODS {
            let cells: Vec<String> = Hearing::ALL
                .iter()
                .flat_map(|h| {
                    paper(method, dataset, *h).map_or(["—".into(), "—".into(), "—".into()], |p| p.map(f3))
                })
                .collect();
            row(out, &format!("*{}, paper ({dataset})*", method_label(method)), &cells);
        }
        let _ = writeln!(out);
        if footnote {
            let _ = writeln!(
                out,
                "† Trained on the embedded bank only (`data.sounds = \"embedded\"`): every recorded-pack category is \
                 new to it, so its \"heard\" columns here are the pack's training categories, which only models \
                 trained with `data.sounds = \"both\"` or `\"real\"` have heard.\n"
            );
        }
    }
}

/// Table II analogue: the ablations, unheard sounds, per family and bank.
fn table_two(out: &mut String, e: &Evaluations) {
    for (family, dataset) in FAMILIES {
        let _ = writeln!(out, "### {family} family ({dataset} analogue), unheard sounds\n");
        let _ = writeln!(
            out,
            "| Method | embedded SR | embedded SPL | embedded SNA | recorded SR | recorded SPL | recorded SNA | paper \
             ({dataset}) SR / SPL / SNA |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
        for method in ABLATION_METHODS {
            let models = models_of(e, family, method);
            let mut cells: Vec<String> =
                Bank::ALL.iter().flat_map(|b| cell_text(&cell(&models, *b, Hearing::Unheard))).collect();
            cells.push(paper(method, dataset, Hearing::Unheard).map_or("—".into(), |p| p.map(f3).join(" / ")));
            row(out, method_label(method), &cells);
        }
        let _ = writeln!(out);
    }
}

fn models_table(out: &mut String, e: &Evaluations) {
    let _ = writeln!(out, "| Model | Method | Trained on | Seed | Env steps | Updates | Wall-clock | Commit | Notes |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    for m in &e.models {
        let commit = m.git_commit.as_deref().map_or("—".to_string(), |c| format!("`{}`", &c[..c.len().min(10)]));
        let notes = m.notes.split(['(', '.']).next().unwrap_or_default().trim().to_string();
        row(
            out,
            &format!("`{}`", m.id),
            &[
                method_label(&m.method).to_string(),
                format!("{} bank{}", m.trained_sounds, if m.trained_sounds == "both" { "s" } else { "" }),
                m.seed.to_string(),
                thousands(m.env_steps),
                m.updates.to_string(),
                hours(m.wall_clock_s),
                commit,
                notes,
            ],
        );
    }
    let _ = writeln!(out);
}

/// The first run of each main method of `family`, AV-Nav first.
fn curve_runs<'a>(c: &'a LearningCurves, family: &str) -> (Option<&'a RunCurve>, Option<&'a RunCurve>) {
    let find = |m: &str| c.runs.iter().find(|r| r.family == family && r.method == m);
    (find("av_nav"), find("sa2_av_nav"))
}

/// The best test-unheard SPL of a run and the env steps where it is first reached.
fn best_point(r: &RunCurve) -> Option<(f64, u64)> {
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
    pub fn learning_curves(family: &str) -> String {
        format!("results-{family}-learning-curves.png")
    }
    pub const SAME_TASK_FOUR_SOUNDS: &str = "results-fig4-one-task-four-sounds.png";
    pub const ONE_PER_TEST_SCENE: &str = "results-fig5-one-task-per-test-scene.png";
    pub const CONSISTENCY_OVERLAYS: &str = "results-consistency-overlays.png";
    pub const CONSISTENCY_PER_TASK: &str = "results-consistency-per-task.png";
}

fn curves_section(out: &mut String, data: &ResultsData, figures: &[String]) {
    let _ = writeln!(out, "## Learning curves (Fig. 3 analogue)\n");
    let Some(c) = &data.curves else {
        let _ = writeln!(
            out,
            "**Not collected**: no `docs/results/learning_curves.json` (run `sasavan results collect --only curves \
             --run runs/<av_nav run> --run runs/<sa2 run>`).\n"
        );
        return;
    };
    for (family, _) in FAMILIES {
        let (av, sa2) = curve_runs(c, family);
        let name = figure_names::learning_curves(family);
        if !figures.contains(&name) {
            continue;
        }
        let _ = writeln!(out, "![test-unheard SPL vs env steps, {family}](figures/{name})\n");
        let max_steps = [av, sa2]
            .iter()
            .flatten()
            .flat_map(|r| r.test_unheard.iter().chain(&r.validation).map(|p| p.env_steps))
            .max()
            .unwrap_or(0);
        let mut caption = format!(
            "*Test-unheard SPL ({} episodes per checkpoint, sampled actions) against env steps, x from 0 to {}, y \
             from 0 to the chart's top tick. Blue: AV-Nav; orange: SA²+AV-Nav. Thick lines with dots: retained \
             checkpoints on `test_unheard`; thin lines: the run's own validation SPL ({}) that selected the \
             checkpoint.",
            c.episodes_per_checkpoint,
            thousands(max_steps),
            [av, sa2]
                .iter()
                .flatten()
                .map(|r| format!(
                    "`{}`: {} validations of {} episodes",
                    r.run,
                    r.validation.len(),
                    r.validation.first().map_or(0, |p| p.episodes)
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let Some((best, _)) = av.and_then(best_point).filter(|(best, _)| *best <= 0.0) {
            let _ = write!(
                caption,
                " AV-Nav's best test-unheard SPL is {}: none of its checkpoints succeeds on these episodes, so there \
                 is no baseline level to reach and no reference lines are drawn.",
                f3(best)
            );
        } else if let Some((best, at)) = av.and_then(best_point) {
            let _ = write!(
                caption,
                " Dashed grey line: AV-Nav's best test-unheard SPL, {} (first at {} steps).",
                f3(best),
                thousands(at)
            );
            let sa2_reach = sa2.and_then(|r| first_reaching(r, best));
            let _ = write!(
                caption,
                " Vertical lines: where each method first reaches it — AV-Nav at {} steps, SA²+AV-Nav {}.",
                thousands(at),
                sa2_reach.map_or("never within the checkpoints".to_string(), |s| format!("at {} steps", thousands(s)))
            );
        }
        let _ = writeln!(out, "{caption}*\n");
        let _ = writeln!(
            out,
            "| Run | Method | Checkpoints | Best test-unheard SPL | at env steps | Best validation SPL |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|");
        for r in c.runs.iter().filter(|r| r.family == family) {
            let best_val = r.validation.iter().map(|p| f64::from(p.spl)).fold(f64::NAN, f64::max);
            let (best, at) = best_point(r).map_or(("—".into(), "—".into()), |(b, a)| (f3(b), thousands(a)));
            row(
                out,
                &format!("`{}`", r.run),
                &[
                    method_label(&r.method).to_string(),
                    r.test_unheard.len().to_string(),
                    best,
                    at,
                    if best_val.is_nan() { "—".into() } else { f3(best_val) },
                ],
            );
        }
        let _ = writeln!(out);
    }
}

fn run_cell(r: &sasavan_results::PathRun) -> String {
    format!("{} (SPL {})", if r.success { "success" } else { "failure" }, f3(f64::from(r.spl)))
}

fn task_text(t: &TaskRuns) -> String {
    format!("`{}` episode {} of `{}`", t.task.scene_id, t.task.episode_id, t.task.dataset)
}

const STYLE: &str = "Start yellow, goal (the sound source) red, shortest path green, the agent's path fading from \
dark to light blue as the episode goes on";

fn trajectories_section(out: &mut String, data: &ResultsData, figures: &[String]) {
    let _ = writeln!(out, "## Trajectories (Fig. 4 and Fig. 5 analogues)\n");
    let Some(t) = &data.trajectories else {
        let _ = writeln!(out, "**Not collected**: no `docs/results/trajectories.json`.\n");
        return;
    };
    if let (Some(four), true) =
        (&t.same_task_four_sounds, figures.iter().any(|f| f == figure_names::SAME_TASK_FOUR_SOUNDS))
    {
        let sounds: Vec<String> = distinct(four.runs.iter().map(|r| r.sound.clone()));
        let methods: Vec<String> = distinct(four.runs.iter().map(|r| r.method.clone()));
        let _ = writeln!(out, "![one task, four sounds](figures/{})\n", figure_names::SAME_TASK_FOUR_SOUNDS);
        let _ = writeln!(
            out,
            "*One task ({}), four unheard sounds (columns: {}), rows: {}. {STYLE}. Actions are sampled with the \
             same seed in every panel, so only the sound differs within a row.*\n",
            task_text(four),
            sounds.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", "),
            methods.iter().map(|m| method_label(m)).collect::<Vec<_>>().join(", then ")
        );
        let _ =
            writeln!(out, "| Method | {} |", sounds.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(" | "));
        let _ = writeln!(out, "|---|{}", "---|".repeat(sounds.len()));
        for m in &methods {
            let cells: Vec<String> = sounds
                .iter()
                .map(|s| four.runs.iter().find(|r| &r.method == m && &r.sound == s).map_or("—".into(), run_cell))
                .collect();
            row(out, method_label(m), &cells);
        }
        let _ = writeln!(out);
    }
    if !t.one_per_test_scene.is_empty() && figures.iter().any(|f| f == figure_names::ONE_PER_TEST_SCENE) {
        let methods: Vec<String> =
            distinct(t.one_per_test_scene.iter().flat_map(|x| x.runs.iter().map(|r| r.method.clone())));
        let _ = writeln!(out, "![one task per test scene](figures/{})\n", figure_names::ONE_PER_TEST_SCENE);
        let _ = writeln!(
            out,
            "*The first `test_unheard` task of every test scene (columns), each with its own sound; rows: {}. {STYLE}.*\n",
            methods.iter().map(|m| method_label(m)).collect::<Vec<_>>().join(", then ")
        );
        let _ = writeln!(
            out,
            "| Task | Sound | {} |",
            methods.iter().map(|m| method_label(m)).collect::<Vec<_>>().join(" | ")
        );
        let _ = writeln!(out, "|---|---|{}", "---|".repeat(methods.len()));
        for task in &t.one_per_test_scene {
            let mut cells = vec![task.runs.first().map_or("—".into(), |r| format!("`{}`", r.sound))];
            cells
                .extend(methods.iter().map(|m| task.runs.iter().find(|r| &r.method == m).map_or("—".into(), run_cell)));
            row(out, &task_text(task), &cells);
        }
        let _ = writeln!(out);
    }
}

fn distinct(items: impl Iterator<Item = String>) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for i in items {
        if !v.contains(&i) {
            v.push(i);
        }
    }
    v
}

/// Mean and sd of the defined values.
fn defined_mean_sd(values: &[Option<f64>]) -> (f64, f64, usize) {
    let v: Vec<f64> = values.iter().flatten().copied().collect();
    mean_sd(&v)
}

fn consistency_section(out: &mut String, data: &ResultsData, figures: &[String]) {
    let _ = writeln!(out, "## Cross-sound consistency\n");
    let _ = writeln!(
        out,
        "The paper shows only qualitatively (its Fig. 4) that SA²'s paths change less with the sound. Here it is \
         measured, with the one definition the viewer also uses, `sasavan_sim::consistency` \
         ([crate/sim/src/consistency.rs](../crate/sim/src/consistency.rs)):\n\n\
         - **path divergence** of two trajectories A and B (floor points, metres): \
         ½ (mean over a∈A of the distance to the closest b∈B + mean over b∈B of the distance to the closest a∈A). \
         0 for identical paths; turning in place or dwelling on one node does not change it;\n\
         - **cross-sound divergence** of a task: the mean path divergence over all pairs of runs of that task that \
         differ only in the sound category (same start, goal and action-sampling seed); lower is more consistent;\n\
         - **noise floor**: the same measure over runs with one sound and different action seeds — how much the \
         paths differ from sampling alone. A policy that ignores what the sound is would sit at or below it.\n"
    );
    let Some(c) = &data.consistency else {
        let _ = writeln!(out, "**Not collected**: no `docs/results/consistency.json`.\n");
        return;
    };
    let _ = writeln!(
        out,
        "{} `test_unheard` tasks of the {} family (round-robin over the test scenes) × {} unheard sounds ({}); noise \
         floor: {} action seeds with `{}`.\n",
        c.tasks.len(),
        c.family,
        c.sounds.len(),
        c.sounds.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", "),
        c.seeds.len(),
        c.sounds.first().map_or("", String::as_str),
    );
    let _ = writeln!(
        out,
        "| Method | Cross-sound divergence (m), mean ± sd over tasks | Noise floor (m) | Ratio | SR of these runs |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for m in &c.methods {
        let (s, s_sd, n) = defined_mean_sd(&m.across_sounds_m);
        let (f, f_sd, _) = defined_mean_sd(&m.across_seeds_m);
        row(
            out,
            method_label(&m.method),
            &[
                format!("{} ± {} ({n} tasks)", f3(s), f3(s_sd)),
                format!("{} ± {}", f3(f), f3(f_sd)),
                if f > 0.0 { format!("{:.2}", s / f) } else { "—".into() },
                f3(f64::from(m.success)),
            ],
        );
    }
    let _ = writeln!(out);
    if figures.iter().any(|f| f == figure_names::CONSISTENCY_PER_TASK) {
        let _ = writeln!(out, "![cross-sound divergence per task](figures/{})\n", figure_names::CONSISTENCY_PER_TASK);
        let _ = writeln!(
            out,
            "*Per task (x: task 1 to {}, in the order above), y: divergence in metres from 0 to the top tick. Filled \
             dots: cross-sound divergence; rings: noise floor. Blue: AV-Nav; orange: SA²+AV-Nav.*\n",
            c.tasks.len()
        );
    }
    if let (Some(t), true) = (&data.trajectories, figures.iter().any(|f| f == figure_names::CONSISTENCY_OVERLAYS)) {
        let sounds = distinct(t.consistency_examples.iter().flat_map(|x| x.runs.iter().map(|r| r.sound.clone())));
        let _ = writeln!(out, "![paths of one task across sounds](figures/{})\n", figure_names::CONSISTENCY_OVERLAYS);
        let _ = writeln!(
            out,
            "*The first {} tasks (columns: {}), every sound's path overlaid; rows: AV-Nav, then SA²+AV-Nav. Path \
             colours by sound: {}. Start yellow, goal red, shortest path green.*\n",
            t.consistency_examples.len(),
            t.consistency_examples.iter().map(task_text).collect::<Vec<_>>().join("; "),
            sounds
                .iter()
                .zip(crate::results_figures::SOUND_COLOUR_NAMES)
                .map(|(s, c)| format!("`{s}` {c}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

/// The analysis: every number and verdict computed from the files.
fn analysis(out: &mut String, data: &ResultsData) {
    let e = &data.evaluations;
    let _ = writeln!(out, "## Analysis\n");
    let _ = writeln!(
        out,
        "*This section is generated from the numbers above: its verdicts are rules applied to them (a difference \
         counts as real only beyond two standard errors of the success rates), not hand-written conclusions.*\n"
    );
    // Scale of the runs.
    if !e.models.is_empty() {
        let steps: Vec<u64> = e.models.iter().map(|m| m.env_steps).collect();
        let (lo, hi) = (steps.iter().min().copied().unwrap_or(0), steps.iter().max().copied().unwrap_or(0));
        let wall = e.models.iter().map(|m| m.wall_clock_s).fold(0.0, f64::max);
        let range = if lo == hi { thousands(lo) } else { format!("{} to {}", thousands(lo), thousands(hi)) };
        let _ = writeln!(
            out,
            "- **Scale.** These are short CPU runs: {range} env steps per model (at most {} of wall-clock on a shared \
             2-core machine), {:.1} % of the 30 M+ env steps the reference trains AV-Nav and SA² for. Every test \
             number comes from the first {} episodes of each split; a success rate p from n episodes has a \
             standard error of √(p(1−p)/n), up to {} here.",
            hours(wall),
            100.0 * hi as f64 / REFERENCE_ENV_STEPS,
            thousands(u64::from(e.settings.episodes)),
            f3(rate_se(0.5, e.settings.episodes))
        );
    }
    let mut early_training = false;
    for (family, dataset) in FAMILIES {
        let (av, sa2) = (models_of(e, family, "av_nav"), models_of(e, family, "sa2_av_nav"));
        if av.is_empty() || sa2.is_empty() {
            continue;
        }
        for bank in Bank::ALL {
            let (Some(a), Some(s)) = (cell(&av, bank, Hearing::Unheard), cell(&sa2, bank, Hearing::Unheard)) else {
                continue;
            };
            let d_sr = s.mean[0] - a.mean[0];
            let d_spl = s.mean[1] - a.mean[1];
            let se = difference_se(a.mean[0], a.episodes, s.mean[0], s.episodes);
            let verdict = if d_sr > 2.0 * se && d_spl > 0.0 {
                "**SA² beats AV-Nav** on unheard sounds here, beyond the noise"
            } else if d_sr < -2.0 * se {
                "**SA² does worse than AV-Nav** on unheard sounds here, beyond the noise"
            } else if d_spl > 0.0 || d_sr > 0.0 {
                "**SA² does not clearly beat AV-Nav** here: it is ahead, but within two standard errors"
            } else {
                "**SA² does not beat AV-Nav** here"
            };
            let p = match (paper("av_nav", dataset, Hearing::Unheard), paper("sa2_av_nav", dataset, Hearing::Unheard)) {
                (Some(pa), Some(ps)) => format!(
                    " The paper reports {} → {} SR and {} → {} SPL on {dataset} ({} / {}).",
                    f3(pa[0]),
                    f3(ps[0]),
                    f3(pa[1]),
                    f3(ps[1]),
                    signed(ps[0] - pa[0]),
                    signed(ps[1] - pa[1])
                ),
                _ => String::new(),
            };
            let _ = writeln!(
                out,
                "- **{family}, {} bank, unheard.** AV-Nav SR {} / SPL {}, SA²+AV-Nav SR {} / SPL {}: ΔSR {} (± {} \
                 standard error of the difference), ΔSPL {}. {verdict}.{p}",
                bank.name(),
                f3(a.mean[0]),
                f3(a.mean[1]),
                f3(s.mean[0]),
                f3(s.mean[1]),
                signed(d_sr),
                f3(se),
                signed(d_spl)
            );
            if let (Some(ah), Some(sh)) = (cell(&av, bank, Hearing::Heard), cell(&sa2, bank, Hearing::Heard)) {
                let gap_a = ah.mean[1] - a.mean[1];
                let gap_s = sh.mean[1] - s.mean[1];
                // SPL lies in [0, 1], so its variance is at most μ(1 − μ): a bound on the noise.
                let gap_se = [(&ah, 1), (&a, 1), (&sh, 1), (&s, 1)]
                    .iter()
                    .map(|(c, k)| rate_se(c.mean[*k], c.episodes).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let gap_verdict = if (gap_a - gap_s).abs() < 2.0 * gap_se {
                    format!(
                        "here the two gaps do not differ beyond the noise (at most ± {} standard error)",
                        f3(gap_se)
                    )
                } else if gap_s < gap_a {
                    "here its gap is smaller".to_string()
                } else {
                    "here it does not".to_string()
                };
                let _ = writeln!(
                    out,
                    "  Heard → unheard SPL: AV-Nav {} → {} (gap {}), SA²+AV-Nav {} → {} (gap {}). The paper's claim is \
                     that SA² shrinks this gap; {}.",
                    f3(ah.mean[1]),
                    f3(a.mean[1]),
                    signed(gap_a),
                    f3(sh.mean[1]),
                    f3(s.mean[1]),
                    signed(gap_s),
                    gap_verdict
                );
            }
            if let Some(r) = baseline(e, family, "random-oracle-stop", Hearing::Unheard) {
                let best = a.mean[0].max(s.mean[0]);
                let _ = writeln!(
                    out,
                    "  For scale: the random walk with an oracle stop reaches SR {} (SPL {}), the shortest path 1.000; \
                     the better learned policy {} it on SR.",
                    f3(f64::from(r.mean.success)),
                    f3(f64::from(r.mean.spl)),
                    if best > f64::from(r.mean.success) { "beats" } else { "does not beat" }
                );
            }
            let heard_low = [&av, &sa2].iter().all(|m| cell(m, bank, Hearing::Heard).is_some_and(|h| h.mean[0] < 0.2));
            early_training |= heard_low && a.mean[0] < 0.2 && s.mean[0] < 0.2;
        }
    }
    if early_training {
        let _ = writeln!(
            out,
            "- **Caveat on every verdict above.** Both policies are early in training: below SR 0.2 even on heard \
             sounds, where the random walk with an oracle stop and the shortest path set the scale. A difference \
             here says how the two have started to learn, not whether SA² generalises better in the paper's sense. \
             A hypothesis, not a measurement: SA²'s gain in the paper comes from removing the sound-category \
             shortcuts a trained AV-Nav agent overfits to; an agent that has not yet learned much from the audio has \
             little to overfit, and the auxiliary losses mostly change what its early features look like."
        );
    }
    if let Some(c) = &data.consistency {
        let find = |m: &str| c.methods.iter().find(|x| x.method == m);
        if let (Some(a), Some(s)) = (find("av_nav"), find("sa2_av_nav")) {
            let (da, _, _) = defined_mean_sd(&a.across_sounds_m);
            let (ds, _, _) = defined_mean_sd(&s.across_sounds_m);
            let (fa, _, _) = defined_mean_sd(&a.across_seeds_m);
            let (fs, _, _) = defined_mean_sd(&s.across_seeds_m);
            let _ = writeln!(
                out,
                "- **Cross-sound consistency.** Mean cross-sound divergence AV-Nav {} m, SA²+AV-Nav {} m: {} (the \
                 paper's qualitative claim is that SA² is more consistent). Against the sampling noise floor ({} m and \
                 {} m), AV-Nav's paths vary with the sound {} as much as with the action seed, SA²'s {} (below 1: \
                 the sound changes the path less than sampling does). A policy that has not learned to use the audio \
                 is trivially consistent across sounds, so this measure only means something alongside a working \
                 policy (the SR column of its table).",
                f3(da),
                f3(ds),
                if ds < da { "SA² is the more consistent here" } else { "SA² is not the more consistent here" },
                f3(fa),
                f3(fs),
                ratio_words(da, fa),
                ratio_words(ds, fs),
            );
        }
    }
    if let Some(c) = &data.curves {
        for (family, _) in FAMILIES {
            if let (Some(av), Some(sa2)) = curve_runs(c, family) {
                let sa2_best =
                    best_point(sa2).map_or("—".into(), |(b, a)| format!("{} at {} steps", f3(b), thousands(a)));
                match best_point(av) {
                    Some((best, _)) if best <= 0.0 => {
                        let _ = writeln!(
                            out,
                            "- **Learning curves ({family}).** No AV-Nav checkpoint succeeds on the {} test-unheard \
                             episodes (best SPL {}), so the paper's Fig. 3 comparison — how soon SA² reaches the \
                             baseline's best — has no level to reach; SA²+AV-Nav's best is {sa2_best}, over {} \
                             checkpoints.",
                            c.episodes_per_checkpoint,
                            f3(best),
                            sa2.test_unheard.len()
                        );
                    }
                    Some((best, at)) => {
                        let reach = first_reaching(sa2, best);
                        let _ = writeln!(
                        out,
                        "- **Learning curves ({family}).** AV-Nav's best test-unheard SPL over its {} checkpoints is \
                         {} (first at {} steps); SA²+AV-Nav {}. The paper's Fig. 3 has SA² reach the baseline's best \
                         far earlier; with {} episodes per checkpoint and {} checkpoints, this comparison is coarse.",
                        av.test_unheard.len(),
                        f3(best),
                        thousands(at),
                        match reach {
                            Some(s) if s < at => format!("reaches it earlier, at {} steps", thousands(s)),
                            Some(s) if s == at => format!("reaches it at the same checkpoint ({} steps)", thousands(s)),
                            Some(s) => format!("reaches it later, at {} steps", thousands(s)),
                            None => "never reaches it within its checkpoints".into(),
                        },
                        c.episodes_per_checkpoint,
                        sa2.test_unheard.len()
                    );
                    }
                    None => {}
                }
            }
        }
    }
    // What was not run.
    let mut missing = Vec::new();
    let mut models_missing = Vec::new();
    let mut seeds_missing = Vec::new();
    for (family, dataset) in FAMILIES {
        for method in ABLATION_METHODS {
            let n = models_of(e, family, method).len();
            if n == 0 {
                models_missing.push(format!("{} on {family} ({dataset} analogue)", method_label(method)));
            } else if MAIN_METHODS.contains(&method) && n < WANTED_SEEDS {
                seeds_missing.push(format!("{} on {family} has {n}", method_label(method)));
            }
        }
    }
    if !models_missing.is_empty() {
        missing.push(format!("no model for {}", models_missing.join(", ")));
    }
    if !seeds_missing.is_empty() {
        missing.push(format!(
            "seeds: the issue asks for {WANTED_SEEDS} per main method, {} (so no spread is reported there)",
            seeds_missing.join(", ")
        ));
    }
    if data.curves.is_none() {
        missing.push("learning curves (no learning_curves.json)".into());
    }
    if data.consistency.is_none() {
        missing.push("cross-sound consistency (no consistency.json)".into());
    }
    if e.settings.episodes < 1000 {
        missing.push(format!(
            "the full 1,000 test episodes per split: this collection used {} (`sasavan results collect --episodes`)",
            thousands(u64::from(e.settings.episodes))
        ));
    }
    if !missing.is_empty() {
        let _ = writeln!(out, "- **Not run.** {}.", missing.join("; "));
    }
    let _ = writeln!(out);
}

fn ratio_words(sounds: f64, seeds: f64) -> String {
    if seeds <= 0.0 || !seeds.is_finite() || !sounds.is_finite() {
        return "— (no noise floor)".into();
    }
    let r = sounds / seeds;
    format!("{:.2}×", r)
}

/// The whole doc. `figures` are the figure files that were drawn (names under `figures/`).
pub fn markdown(data: &ResultsData, figures: &[String]) -> String {
    let e = &data.evaluations;
    let mut out = String::new();
    let _ = writeln!(out, "# Results: AV-Nav vs SA²+AV-Nav on the sasavan benchmark\n");
    let _ = writeln!(
        out,
        "<!-- Generated by `sasavan results render` from docs/results/*.json; do not edit. `sasavan results render \
         --check` (run by the tests) fails when this file or docs/figures/results-*.png differ from what the JSON \
         renders. -->\n"
    );
    let _ = writeln!(
        out,
        "Issue 6 asks whether SA² makes the AV-Nav agent generalise to unheard sounds on our benchmark, as the \
         paper (RA-L 2023) reports on Replica and MP3D. Everything below is rendered by `sasavan results render` \
         from the JSON that `sasavan results collect` wrote (`docs/results/`); re-run both to refresh it.\n"
    );
    let _ = writeln!(out, "## Setup\n");
    let _ = writeln!(
        out,
        "- **Episodes**: the first {} episodes of the committed `test_heard` and `test_unheard` splits \
         (`scenes/episodes/<family>/`) per model, sound bank and split; actions sampled from the policy (seed {}) as \
         the reference evaluates, each episode with its own random stream, so every model meets the same episodes.\n\
         - **Banks**: *embedded* uses the episodes' own sounds (the procedural bank); *recorded* re-draws every \
         episode's sound from the recorded pack's heard or unheard categories (`sasavan-train eval --bank real`), \
         with one seed for all models.\n\
         - **Policies**: the ONNX files in `models/` run by tract, as in the browser viewer; SR / SPL / SNA as \
         defined in `sasavan_sim::metrics` (success distance 0.2 m, 500-step limit). Random, random with an oracle \
         stop and the shortest-path oracle run on the same episodes.\n",
        thousands(u64::from(e.settings.episodes)),
        e.settings.seed
    );
    if e.models.is_empty() {
        let _ = writeln!(out, "No models in `models/index.json`: nothing trained was evaluated.\n");
    } else {
        models_table(&mut out, e);
    }
    let _ = writeln!(out, "## Table I analogue: SR / SPL / SNA\n");
    let _ = writeln!(
        out,
        "Ours on top (sampled actions, {} episodes per cell), the paper's figures in italics below for reference \
         (its Replica / MP3D numbers; our families are procedural stand-ins, so only the direction of a difference \
         is comparable, not the values).\n",
        thousands(u64::from(e.settings.episodes))
    );
    for (family, dataset) in FAMILIES {
        table_one(&mut out, e, family, dataset);
    }
    let _ = writeln!(out, "## Table II analogue: ablations\n");
    let _ = writeln!(
        out,
        "AV-Nav without the audio classifier (AC, behind the gradient reversal) keeps only the location predictor \
         (LP), and the other way round. Rows without a model in `models/index.json` say \"not run\".\n"
    );
    table_two(&mut out, e);
    curves_section(&mut out, data, figures);
    trajectories_section(&mut out, data, figures);
    consistency_section(&mut out, data, figures);
    analysis(&mut out, data);
    let _ = writeln!(out, "## Reproducing\n");
    let mut collect = format!("results collect --episodes {} --seed {}", e.settings.episodes, e.settings.seed);
    if let Some(c) = &data.curves {
        let _ = write!(collect, " --curve-episodes {}", c.episodes_per_checkpoint);
        for r in &c.runs {
            let _ = write!(collect, " --run runs/{}", r.run);
        }
    }
    if let Some(c) = &data.consistency {
        let _ = write!(collect, " --consistency-tasks {} --consistency-sounds {}", c.tasks.len(), c.sounds.len());
    }
    let _ = writeln!(
        out,
        "```sh\n\
         cargo run --release -p sasavan-cli -- sounds fetch   # the recorded pack, once\n\
         cargo run --release -p sasavan-cli -- {collect}\n\
         cargo run --release -p sasavan-cli -- results render\n\
         ```\n\n\
         `collect` needs the run folders (git-ignored `runs/`) for the learning curves; `render` needs only \
         `docs/results/` and the committed scenes."
    );
    out
}
