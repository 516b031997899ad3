//! `docs/RESULTS.md` as a pure function of the results files (`sasavan_results`): tables in
//! the paper's format (three decimals), captions, and an analysis whose every number and
//! verdict is computed here from the files. Nothing in the doc is typed by hand except the
//! paper's own figures, quoted for reference from `shared/reference/soundspaces-spec.md` §7.

use crate::analysis::{
    best_point, curve_runs, figure_names, first_reaching, ResultsData, ABLATIONS, ABLATION_METHODS, FAMILIES,
    MAIN_METHODS, WANTED_SEEDS,
};
use crate::chart::CATEGORICAL_NAMES;
use crate::paper::{paper, reference_env_steps};
use crate::{
    stratified_bootstrap_ci, Bank, BaselineResults, Evaluations, Family, Hearing, Method, RunResults, Spread, TaskRuns,
};
use sasavan_sim::metrics::EpisodeMetrics;
use std::fmt::Write;

/// How the doc writes a seed spread, for captions.
const SPREAD_TEXT: &str = "mean ± sample standard deviation over seeds (n − 1 in the denominator), the range over \
seeds (min–max) in brackets; with n = 1 no spread is known";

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

/// Every evaluated run of a family.
fn runs_of_family(e: &Evaluations, family: Family) -> impl Iterator<Item = &RunResults> {
    e.runs.iter().filter(move |r| r.family == family)
}

/// The evaluated runs of (family, method), by seed.
fn runs_of(e: &Evaluations, family: Family, method: Method) -> Vec<&RunResults> {
    let mut v: Vec<&RunResults> = e.runs.iter().filter(|r| r.family == family && r.method == method).collect();
    v.sort_by_key(|r| r.seed);
    v
}

/// One group's SR / SPL / SNA over seeds for (bank, hearing), with the episodes per seed.
pub struct Cell {
    pub spread: [Spread; 3],
    pub episodes: u32,
}

impl Cell {
    fn mean(&self, k: usize) -> f64 {
        self.spread[k].mean
    }
    fn seeds(&self) -> usize {
        self.spread[0].n
    }
}

/// The seed aggregate of `runs` for (bank, hearing); `None` when none has that cell.
pub fn cell(runs: &[&RunResults], bank: Bank, hearing: Hearing) -> Option<Cell> {
    let rows: Vec<(&EpisodeMetrics, u32)> = runs
        .iter()
        .filter_map(|m| m.results.iter().find(|r| r.bank == bank && r.hearing == hearing))
        .map(|r| (&r.mean, r.episodes))
        .collect();
    let per_metric = |k: usize| Spread::of(&rows.iter().map(|(m, _)| triple(m)[k]).collect::<Vec<_>>());
    let spread = [per_metric(0)?, per_metric(1)?, per_metric(2)?];
    Some(Cell { spread, episodes: rows.iter().map(|r| r.1).min().unwrap_or(0) })
}

/// `0.123 ± 0.010 [0.110–0.135]` over several seeds, `0.123` for one.
pub fn spread_text(s: &Spread) -> String {
    if s.n > 1 {
        format!("{} ± {} [{}–{}]", f3(s.mean), f3(s.sd), f3(s.min), f3(s.max))
    } else {
        f3(s.mean)
    }
}

fn cell_text(c: &Option<Cell>) -> [String; 3] {
    match c {
        None => ["not run".into(), "—".into(), "—".into()],
        Some(c) => [0, 1, 2].map(|k| spread_text(&c.spread[k])),
    }
}

fn baseline<'a>(e: &'a Evaluations, family: Family, agent: &str, hearing: Hearing) -> Option<&'a BaselineResults> {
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

fn seeds_label(n: usize) -> String {
    match n {
        1 => "n = 1 seed".into(),
        n => format!("n = {n} seeds"),
    }
}

/// Whether a run trained on the recorded pack (so the pack's heard categories are heard).
fn trained_on_real(m: &RunResults) -> bool {
    m.trained_sounds == "real" || m.trained_sounds == "both"
}

fn bank_text(bank: Bank) -> &'static str {
    match bank {
        Bank::Embedded => "embedded bank (the committed episodes' own sounds)",
        Bank::Real => "recorded pack (`real/…`, each episode's sound re-drawn with one seed for every run)",
    }
}

/// "250 updates", "to convergence (…)" or "no budget".
fn budget_text(e: &Evaluations) -> String {
    match e.settings.budget_updates {
        Some(b) => format!("{b} updates"),
        None if e.settings.to_convergence => {
            "to convergence (each run until its validation SPL stopped improving, or to its last update)".into()
        }
        None => "no budget (all validated updates)".into(),
    }
}

/// Where a run's cost is read: at the shared budget, or where the run ended.
fn cost_point(e: &Evaluations) -> &'static str {
    if e.settings.to_convergence {
        "at its end"
    } else {
        "at the budget"
    }
}

/// Table I analogue for one family.
fn table_one(out: &mut String, e: &Evaluations, family: Family, dataset: &str) {
    let any = MAIN_METHODS.iter().any(|m| !runs_of(e, family, *m).is_empty());
    let _ = writeln!(out, "### {family} family ({dataset} analogue)\n");
    if !any {
        let _ = writeln!(
            out,
            "**Not run**: no AV-Nav or SA²+AV-Nav run of the {family} family was evaluated{}. The paper's {dataset} \
             figures for reference (unheard SR / SPL / SNA): AV-Nav {}, SA²+AV-Nav {}.\n",
            pending_note(e, family),
            paper(Method::AvNav, dataset, Hearing::Unheard).map_or("—".into(), |p| p.map(f3).join(" / ")),
            paper(Method::Sa2AvNav, dataset, Hearing::Unheard).map_or("—".into(), |p| p.map(f3).join(" / ")),
        );
    }
    for bank in Bank::ALL {
        let _ = writeln!(out, "Sounds from the {}:\n", bank_text(bank));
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
        direction_follower_rows(out, e, family, bank, dataset);
        for method in MAIN_METHODS {
            let runs = runs_of(e, family, method);
            let cells: Vec<String> = Hearing::ALL.iter().flat_map(|h| cell_text(&cell(&runs, bank, *h))).collect();
            let mark = if bank == Bank::Real && !runs.is_empty() && !runs.iter().all(|m| trained_on_real(m)) {
                footnote = true;
                " †"
            } else {
                ""
            };
            let seeds = if runs.is_empty() { String::new() } else { format!(", {}", seeds_label(runs.len())) };
            row(out, &format!("{} (ours{seeds}){mark}", method.label()), &cells);
        }
        let (av, sa2) = (runs_of(e, family, Method::AvNav), runs_of(e, family, Method::Sa2AvNav));
        if !av.is_empty() && !sa2.is_empty() {
            let cells: Vec<String> = Hearing::ALL
                .iter()
                .flat_map(|h| match (cell(&av, bank, *h), cell(&sa2, bank, *h)) {
                    (Some(a), Some(s)) => [0, 1, 2].map(|k| signed(s.mean(k) - a.mean(k))),
                    _ => ["—".into(), "—".into(), "—".into()],
                })
                .collect();
            row(out, "SA² − AV-Nav (ours, difference of the means)", &cells);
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
            row(out, &format!("*{}, paper ({dataset})*", method.label()), &cells);
        }
        let _ = writeln!(out);
        if footnote {
            let _ = writeln!(
                out,
                "† Trained on the embedded bank only (`data.sounds = \"embedded\"`): every recorded-pack category is \
                 new to it, so its \"heard\" columns here are the pack's training categories, which only runs \
                 trained with `data.sounds = \"both\"` or `\"real\"` have heard.\n"
            );
        }
    }
    family_table(out, e, family);
    interval_table(out, e, family);
    per_seed_table(out, e, family);
}

/// Table I's DF rows of `family` in `bank`: each Direction Follower collected (one row each, its
/// seed and STOP threshold named), or a row saying none was, then the paper's figures.
fn direction_follower_rows(out: &mut String, e: &Evaluations, family: Family, bank: Bank, dataset: &str) {
    let dfs: Vec<_> = e.direction_followers.iter().filter(|d| d.family == family).collect();
    if dfs.is_empty() {
        let cells: Vec<String> = Hearing::ALL.iter().flat_map(|_| ["—".to_string(), "—".into(), "—".into()]).collect();
        row(out, "Direction Follower (not in this collection: `results collect --df <folder>` adds it)", &cells);
    }
    for df in dfs {
        let cells: Vec<String> = Hearing::ALL
            .iter()
            .flat_map(|h| match df.results.iter().find(|c| c.bank == bank && c.hearing == *h) {
                Some(c) => triple(&c.mean).map(f3),
                None => ["not run".into(), "—".into(), "—".into()],
            })
            .collect();
        row(
            out,
            &format!("Direction Follower (ours, `{}`, seed {}, STOP above {:.2})", df.run, df.seed, df.stop_threshold),
            &cells,
        );
    }
    let cells: Vec<String> = Hearing::ALL
        .iter()
        .flat_map(|h| {
            crate::paper::paper_direction_follower(dataset, *h)
                .map_or(["—".into(), "—".into(), "—".into()], |p| p.map(f3))
        })
        .collect();
    row(out, &format!("*Direction Follower, paper ({dataset})*"), &cells);
}

/// Resamples of the seeds behind each interval estimate.
const BOOTSTRAP_RESAMPLES: u32 = 2000;

/// Interval estimates as the field recommends for few seeds (rliable's stratified bootstrap):
/// for every method of `family` with several seeds, SR and SPL as the mean over the sound banks
/// of each bank's seed mean, with a 95 % confidence interval from resampling the seeds within
/// each bank. Nothing when no method has two seeds.
fn interval_table(out: &mut String, e: &Evaluations, family: Family) {
    let methods: Vec<(Method, Vec<&RunResults>)> =
        ABLATION_METHODS.iter().map(|m| (*m, runs_of(e, family, *m))).filter(|(_, runs)| runs.len() >= 2).collect();
    if methods.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "Interval estimates over seeds, as the rliable library recommends for few runs: each figure is the mean \
         over both sound banks of the bank's mean over seeds, with its 95 % stratified-bootstrap confidence \
         interval ({} resamples of the seeds within each bank, seeded). With three seeds an interval is wide; two \
         methods whose intervals overlap are not told apart by these runs.\n",
        thousands(u64::from(BOOTSTRAP_RESAMPLES))
    );
    let _ = writeln!(out, "| Method | Seeds | Heard SR | Heard SPL | Unheard SR | Unheard SPL |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for (method, runs) in methods {
        let mut cells = Vec::new();
        for hearing in Hearing::ALL {
            for k in [0usize, 1] {
                let strata: Vec<Vec<f64>> = Bank::ALL
                    .iter()
                    .map(|bank| {
                        runs.iter()
                            .filter_map(|r| r.results.iter().find(|c| c.bank == *bank && c.hearing == hearing))
                            .map(|c| triple(&c.mean)[k])
                            .collect()
                    })
                    .collect();
                let mean = strata.iter().map(|s| s.iter().sum::<f64>() / s.len().max(1) as f64).sum::<f64>()
                    / strata.len() as f64;
                cells.push(match stratified_bootstrap_ci(&strata, BOOTSTRAP_RESAMPLES, 0) {
                    Some((lo, hi)) => format!("{} [{}, {}]", f3(mean), f3(lo), f3(hi)),
                    None => "—".into(),
                });
            }
        }
        let mut row_cells = vec![runs.len().to_string()];
        row_cells.extend(cells);
        row(out, method.label(), &row_cells);
    }
    let _ = writeln!(out);
}

/// The harder unheard test, for the runs of `family` that hold whole sound families out of
/// training: their unheard SR / SPL next to the same tasks with sounds of the held-out
/// families. Nothing when no run has that cell.
fn family_table(out: &mut String, e: &Evaluations, family: Family) {
    let has = |r: &&RunResults| r.results.iter().any(|c| c.hearing == Hearing::UnheardFamily);
    let runs: Vec<&RunResults> = runs_of_family(e, family).filter(has).collect();
    if runs.is_empty() {
        return;
    }
    let mut families: Vec<&str> = runs.iter().flat_map(|r| r.held_out_families.iter().map(String::as_str)).collect();
    families.sort_unstable();
    families.dedup();
    let _ = writeln!(
        out,
        "Sounds of whole families never trained on (`test_unheard_family`: the unheard tasks with sounds of the \
         families {} that these runs hold out of training, `data.held_out_families`), next to the unheard split, \
         whose held-out clusters come from families the agent did hear:\n",
        families.iter().map(|f| format!("`{f}`")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        out,
        "| Method | Bank | Unheard SR | Unheard SPL | Unheard-family SR | Unheard-family SPL | Family − unheard SR |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    let mut methods: Vec<Method> = runs.iter().map(|r| r.method).collect();
    methods.dedup();
    for method in ABLATION_METHODS.iter().filter(|m| methods.contains(m)) {
        let of: Vec<&RunResults> = runs.iter().copied().filter(|r| r.method == *method).collect();
        for bank in Bank::ALL {
            let (unheard, fam) = (cell(&of, bank, Hearing::Unheard), cell(&of, bank, Hearing::UnheardFamily));
            let (Some(u), Some(f)) = (&unheard, &fam) else { continue };
            let gap = signed(f.mean(0) - u.mean(0));
            let ([u_sr, u_spl, _], [f_sr, f_spl, _]) = (cell_text(&unheard), cell_text(&fam));
            let label = format!("{} (ours, {})", method.label(), seeds_label(of.len()));
            row(out, &label, &[bank.name().to_string(), u_sr, u_spl, f_sr, f_spl, gap]);
        }
    }
    let _ = writeln!(out);
}

/// Every evaluated run of `family`, one row per run and bank: the seeds behind Table I's spread
/// and the ablations of Table II.
fn per_seed_table(out: &mut String, e: &Evaluations, family: Family) {
    let runs: Vec<&RunResults> = ABLATION_METHODS.iter().flat_map(|m| runs_of(e, family, *m)).collect();
    if runs.is_empty() {
        return;
    }
    let _ = writeln!(out, "Per run ({family}; every evaluated run of the family, including the ablations):\n");
    let _ = writeln!(
        out,
        "| Run | Method | Seed | Bank | Heard SR | Heard SPL | Heard SNA | Unheard SR | Unheard SPL | Unheard SNA |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        for bank in Bank::ALL {
            let mut cells = vec![r.method.label().to_string(), r.seed.to_string(), bank.name().to_string()];
            for hearing in Hearing::ALL {
                match r.results.iter().find(|x| x.bank == bank && x.hearing == hearing) {
                    Some(x) => cells.extend(triple(&x.mean).map(f3)),
                    None => cells.extend(["—".to_string(), "—".into(), "—".into()]),
                }
            }
            row(out, &format!("`{}`", r.run), &cells);
        }
    }
    let _ = writeln!(out);
}

/// ", and `x` (update 120 of 250) is still training" for the family's pending runs.
fn pending_note(e: &Evaluations, family: Family) -> String {
    let p: Vec<String> = e
        .pending
        .iter()
        .filter(|p| p.family == family)
        .map(|p| {
            format!(
                "`{}` (update {} of {})",
                p.run,
                p.updates,
                e.settings.budget_updates.map_or("—".into(), |b| b.to_string())
            )
        })
        .collect();
    if p.is_empty() {
        String::new()
    } else {
        format!(" ({} still training when collected)", p.join(", "))
    }
}

/// The runs of `method` in `family` with `seed`.
fn seed_runs(e: &Evaluations, family: Family, method: Method, seed: u64) -> Vec<&RunResults> {
    runs_of(e, family, method).into_iter().filter(|r| r.seed == seed).collect()
}

/// The seeds the ablations of `family` ran with, ascending, or the main runs' lowest when no
/// ablation ran (so the table can say "not run" next to it); empty when nothing of the family ran.
fn ablation_seeds(e: &Evaluations, family: Family) -> Vec<u64> {
    let ablations = seeds_of(e, family, &ABLATIONS);
    if ablations.is_empty() {
        seeds_of(e, family, &MAIN_METHODS).into_iter().take(1).collect()
    } else {
        ablations
    }
}

/// The seeds any of `methods` ran with in `family`, ascending, each once.
fn seeds_of(e: &Evaluations, family: Family, methods: &[Method]) -> Vec<u64> {
    let mut seeds: Vec<u64> = methods.iter().flat_map(|m| runs_of(e, family, *m)).map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds
}

/// Table II analogue: for each seed the ablations ran with, the ablations next to AV-Nav and full
/// SA² of that seed and budget, then the seed spread of every method with several seeds for scale;
/// unheard sounds, per family and bank.
fn table_two(out: &mut String, e: &Evaluations) {
    for (family, dataset) in FAMILIES {
        let _ = writeln!(out, "### {family} family ({dataset} analogue), unheard sounds\n");
        let seeds = ablation_seeds(e, family);
        if seeds.is_empty() {
            let _ =
                writeln!(out, "**Not run**: no run of the {family} family was evaluated{}.\n", pending_note(e, family));
            continue;
        }
        let _ = writeln!(
            out,
            "| Method | Seed | embedded SR | embedded SPL | embedded SNA | recorded SR | recorded SPL | recorded SNA | \
             paper ({dataset}) SR / SPL / SNA |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
        for &seed in &seeds {
            for method in ABLATION_METHODS {
                let runs = seed_runs(e, family, method, seed);
                let mut cells = vec![seed.to_string()];
                cells.extend(Bank::ALL.iter().flat_map(|b| cell_text(&cell(&runs, *b, Hearing::Unheard))));
                cells.push(paper(method, dataset, Hearing::Unheard).map_or("—".into(), |p| p.map(f3).join(" / ")));
                row(out, method.label(), &cells);
            }
        }
        for method in ABLATION_METHODS {
            let runs = runs_of(e, family, method);
            if runs.len() < 2 {
                continue;
            }
            let mut cells = vec![format!("{} seeds", runs.len())];
            cells.extend(Bank::ALL.iter().flat_map(|b| cell_text(&cell(&runs, *b, Hearing::Unheard))));
            cells.push("—".into());
            row(out, &format!("{}, all seeds (for scale)", method.label()), &cells);
        }
        let _ = writeln!(out);
    }
}

/// Every run: what it is, which checkpoint was selected and what training it took.
fn runs_table(out: &mut String, e: &Evaluations) {
    let at = cost_point(e);
    let _ = writeln!(
        out,
        "| Run | Family | Method | Seed | Trained on | Selected update (env steps) | Its validation SPL / SoftSPL | Env \
         steps {at} | Wall-clock {at} | Commit |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    for r in &e.runs {
        let commit = r.git_commit.as_deref().map_or("—".to_string(), |c| format!("`{}`", &c[..c.len().min(10)]));
        let name = match &r.model_card {
            Some(file) => format!("`{}` (model card of `{file}`) †", r.run),
            None => format!("`{}`", r.run),
        };
        row(
            out,
            &name,
            &[
                r.family.to_string(),
                r.method.label().to_string(),
                r.seed.to_string(),
                format!("{} bank{}", r.trained_sounds, if r.trained_sounds == "both" { "s" } else { "" }),
                format!("{} ({})", r.selected.update, thousands(r.selected.env_steps)),
                format!(
                    "{} / {} ({} episodes)",
                    f3(f64::from(r.selected_val.spl)),
                    f3(f64::from(r.selected_val.softspl)),
                    r.validation_episodes
                ),
                thousands(r.at_budget.env_steps),
                hours(r.at_budget.wall_clock_s),
                commit,
            ],
        );
    }
    for p in &e.pending {
        row(
            out,
            &format!("`{}`", p.run),
            &[
                p.family.to_string(),
                p.method.label().to_string(),
                p.seed.to_string(),
                "—".into(),
                format!("not evaluated: at update {} when collected", p.updates),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
            ],
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "*Wall-clock is the run's own training time {}, summed over resumes, on a shared 2-core CPU \
         machine with other jobs running (two trainings side by side at most times), so it says what a run cost here, \
         not how fast the code is. Commit is what the run's trainer recorded: trainers built before 8bdf3be recorded \
         the working directory's HEAD when the run started, later ones the commit they were built on. Every run \
         computes the same network and PPO update; trainers from 272961e on compute the convolutions as im2col + \
         matmul (the same sums in another order, about 1.8× faster).*\n",
        if e.settings.to_convergence { "up to where it ended" } else { "up to the budget" }
    );
    if e.runs.iter().any(|r| r.model_card.is_some()) {
        let _ = writeln!(
            out,
            "*† Its run folder is gone: the row is the exported policy, run by tract as the viewer runs it (the \
             trainer's parity test holds it within 1e-4 of the burn network), with what its model card records: \
             config, seed, the selected update and the validation that selected it. Its cost columns are the \
             selected checkpoint's, not where the run ended, and it has no learning curve.*\n"
        );
    }
    if !e.shipped.is_empty() {
        let _ = writeln!(
            out,
            "The models `models/` held when this set was collected (the browser viewer's; `models/README.md` says what \
             it holds now):\n"
        );
        for m in &e.shipped {
            let same = e.runs.iter().find(|r| {
                r.family == m.family && r.method == m.method && r.seed == m.seed && r.selected.update == m.updates
            });
            let what = match same {
                Some(r) => format!("the selected checkpoint of `{}` (the seed-{} row above)", r.run, r.seed),
                None => "not the selected checkpoint of any run evaluated here".to_string(),
            };
            let _ = writeln!(
                out,
                "- `{}`: {}, seed {}, update {} ({} env steps): {what}.",
                m.id,
                m.method.label(),
                m.seed,
                m.updates,
                thousands(m.env_steps)
            );
        }
        let _ = writeln!(out);
    }
}

fn curves_section(out: &mut String, data: &ResultsData, figures: &[String]) {
    let _ = writeln!(out, "## Learning curves (Fig. 3 analogue)\n");
    let Some(c) = &data.curves else {
        let _ = writeln!(
            out,
            "**Not collected**: no `{}/learning_curves.json` (run `sasavan results collect --only curves \
             --run runs/<av_nav run> --run runs/<sa2 run>`).\n",
            data.folder
        );
        return;
    };
    for (family, _) in FAMILIES {
        let (av_curve, sa2_curve) = curve_runs(c, family);
        let (av, sa2) = (av_curve.as_ref().map(|m| &m.curve), sa2_curve.as_ref().map(|m| &m.curve));
        let seeded = [&av_curve, &sa2_curve].into_iter().flatten().any(|m| m.is_mean());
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
        let mut caption = if seeded {
            format!(
                "*Test-unheard SPL ({} episodes per checkpoint and seed, sampled actions) against env steps, x from 0 \
                 to {}, y from 0 to the chart's top tick. Blue: AV-Nav; orange: SA²+AV-Nav. Thick lines with dots: \
                 the mean over seeds ({}) of the retained checkpoints on `test_unheard`; thin light lines: each \
                 seed's own test curve. Each seed's best validation SPL, which selected its checkpoint, is in the \
                 table below.",
                c.episodes_per_checkpoint,
                thousands(max_steps),
                [&av_curve, &sa2_curve]
                    .into_iter()
                    .flatten()
                    .map(|m| format!(
                        "{}: {}",
                        m.curve.method.label(),
                        m.seeds.iter().map(|r| r.seed.to_string()).collect::<Vec<_>>().join(", ")
                    ))
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        } else {
            format!(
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
            )
        };
        let av_name = if av_curve.as_ref().is_some_and(|m| m.is_mean()) { " (mean of its seeds)" } else { "" };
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
                " Dashed grey line: AV-Nav's best test-unheard SPL{av_name}, {} (first at {} steps).",
                f3(best),
                thousands(at)
            );
            let sa2_reach = sa2.and_then(|r| first_reaching(r, best));
            let _ = write!(
                caption,
                " Vertical lines: where each method first reaches it — AV-Nav at {} steps, SA²+AV-Nav {}.",
                thousands(at),
                match (sa2, sa2_reach) {
                    (None, _) => "has no curve in this set".to_string(),
                    (Some(_), None) => "never within the checkpoints".to_string(),
                    (Some(_), Some(s)) => format!("at {} steps", thousands(s)),
                }
            );
        }
        if let Some(b) = [av, sa2].iter().flatten().find_map(|r| r.budget) {
            let _ = write!(
                caption,
                " Solid dark grey vertical line: the budget, {} updates ({} env steps); the tables select among the \
                 checkpoints up to it, the curves go on past it where the run did.",
                b.update,
                thousands(b.env_steps)
            );
        }
        let _ = writeln!(out, "{caption}*\n");
        let _ = writeln!(
            out,
            "| Run | Method | Checkpoints | Best test-unheard SPL | at env steps | Best validation SPL |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|");
        // Each run by its folder name, then the seed means in italics.
        let runs = c.runs.iter().filter(|r| r.family == family).map(|r| (r, format!("`{}`", r.run)));
        let means = [&av_curve, &sa2_curve]
            .into_iter()
            .flatten()
            .filter(|m| m.is_mean())
            .map(|m| (&m.curve, format!("*{}*", m.curve.run)));
        for (r, label) in runs.chain(means) {
            let best_val = r.validation.iter().map(|p| f64::from(p.spl)).fold(f64::NAN, f64::max);
            let (best, at) = best_point(r).map_or(("—".into(), "—".into()), |(b, a)| (f3(b), thousands(a)));
            row(
                out,
                &label,
                &[
                    r.method.label().to_string(),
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

fn run_cell(r: &crate::PathRun) -> String {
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
        let _ = writeln!(out, "**Not collected**: no `{}/trajectories.json`.\n", data.folder);
        return;
    };
    if let (Some(four), true) =
        (&t.same_task_four_sounds, figures.iter().any(|f| f == figure_names::SAME_TASK_FOUR_SOUNDS))
    {
        let sounds: Vec<String> = distinct(four.runs.iter().map(|r| r.sound.clone()));
        let methods: Vec<Method> = distinct(four.runs.iter().map(|r| r.method));
        let _ = writeln!(out, "![one task, four sounds](figures/{})\n", figure_names::SAME_TASK_FOUR_SOUNDS);
        let _ = writeln!(
            out,
            "*One task ({}), four unheard sounds (columns: {}), rows: {}. {STYLE}. Actions are sampled with the \
             same seed in every panel, so only the sound differs within a row.*\n",
            task_text(four),
            sounds.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", "),
            methods.iter().map(|m| m.label()).collect::<Vec<_>>().join(", then ")
        );
        let _ =
            writeln!(out, "| Method | {} |", sounds.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(" | "));
        let _ = writeln!(out, "|---|{}", "---|".repeat(sounds.len()));
        for m in &methods {
            let cells: Vec<String> = sounds
                .iter()
                .map(|s| four.runs.iter().find(|r| &r.method == m && &r.sound == s).map_or("—".into(), run_cell))
                .collect();
            row(out, m.label(), &cells);
        }
        let _ = writeln!(out);
    }
    if !t.one_per_test_scene.is_empty() && figures.iter().any(|f| f == figure_names::ONE_PER_TEST_SCENE) {
        let methods: Vec<Method> = distinct(t.one_per_test_scene.iter().flat_map(|x| x.runs.iter().map(|r| r.method)));
        let _ = writeln!(out, "![one task per test scene](figures/{})\n", figure_names::ONE_PER_TEST_SCENE);
        let _ = writeln!(
            out,
            "*The first `test_unheard` task of every test scene (columns), each with its own sound; rows: {}. {STYLE}.*\n",
            methods.iter().map(|m| m.label()).collect::<Vec<_>>().join(", then ")
        );
        let _ =
            writeln!(out, "| Task | Sound | {} |", methods.iter().map(|m| m.label()).collect::<Vec<_>>().join(" | "));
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

fn distinct<T: PartialEq>(items: impl Iterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = Vec::new();
    for i in items {
        if !v.contains(&i) {
            v.push(i);
        }
    }
    v
}

/// Mean, sd and count of the defined values (NaN, 0, 0 for none).
fn defined_mean_sd(values: &[Option<f64>]) -> (f64, f64, usize) {
    let v: Vec<f64> = values.iter().flatten().copied().collect();
    Spread::of(&v).map_or((f64::NAN, 0.0, 0), |s| (s.mean, s.sd, s.n))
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
        let _ = writeln!(out, "**Not collected**: no `{}/consistency.json`.\n", data.folder);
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
            m.method.label(),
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
            sounds.iter().zip(CATEGORICAL_NAMES).map(|(s, c)| format!("`{s}` {c}")).collect::<Vec<_>>().join(", ")
        );
    }
}

/// How many ways `a + b` seeds split into `a` and `b`: with no real difference, the chance that
/// every one of `b` seeds lands above every one of `a` is 1 over this (ties aside).
fn splits(a: usize, b: usize) -> f64 {
    (1..=b).map(|k| (a + k) as f64 / k as f64).product()
}

/// Separate seed ranges count as beyond the seed noise only when chance alone would give them
/// at most this often (3 seeds against 3: 0.05; 2 against 2: 0.17, not enough).
const SEED_CHANCE: f64 = 0.05;

/// `[0.010–0.030]`.
fn range_text(s: &Spread) -> String {
    format!("[{}–{}]", f3(s.min), f3(s.max))
}

/// One side of a seed verdict: the name its sentences use ("SA²"), the name a list of methods
/// uses ("SA²+AV-Nav"), and its unheard cell.
struct Side<'a> {
    short: &'a str,
    full: &'a str,
    cell: &'a Cell,
}

impl<'a> Side<'a> {
    fn of(method: Method, cell: &'a Cell) -> Self {
        Side { short: method.short_label(), full: method.label(), cell }
    }
}

/// The verdict on SA² vs AV-Nav for one cell.
fn main_verdict(a: &Cell, s: &Cell, se: f64) -> String {
    seed_verdict(Side::of(Method::AvNav, a), Side::of(Method::Sa2AvNav, s), se)
}

/// Whether `other` beats `base` in one cell: beyond two standard errors of the episode noise,
/// and — with several seeds per method — only when the seeds' SR ranges do not overlap and
/// chance alone would part them at most `SEED_CHANCE` of the time. One rule for the main rows
/// and the ablations.
fn seed_verdict(base: Side, other: Side, se: f64) -> String {
    let (a, s) = (base.cell, other.cell);
    let (bn, on) = (base.short, other.short);
    let (d_sr, d_spl) = (s.mean(0) - a.mean(0), s.mean(1) - a.mean(1));
    let (sa, ss) = (&a.spread[0], &s.spread[0]);
    if a.seeds() >= 2 && s.seeds() >= 2 {
        let chance = 1.0 / splits(a.seeds(), s.seeds());
        if ss.min > sa.max && d_sr > 2.0 * se && d_spl > 0.0 && chance > SEED_CHANCE {
            format!(
                "**{on} is ahead on every seed** (SR {} vs {}) and beyond the episode noise, but {} seeds of {bn} and \
                 {} of {on} are too few to call it beyond the seed noise: two methods that do not differ would be \
                 this far apart with probability {:.2}",
                range_text(ss),
                range_text(sa),
                a.seeds(),
                s.seeds(),
                chance
            )
        } else if ss.min > sa.max && d_sr > 2.0 * se && d_spl > 0.0 {
            format!(
                "**{on} beats {bn}** on unheard sounds here: ahead on every seed (SR {} vs {}) and beyond the episode \
                 noise; with {} and {} seeds, ranges this far apart come about by chance with probability {:.2} when \
                 the two methods do not differ",
                range_text(ss),
                range_text(sa),
                a.seeds(),
                s.seeds(),
                chance
            )
        } else if ss.max < sa.min && d_sr < -2.0 * se && chance > SEED_CHANCE {
            format!(
                "**{on} is behind on every seed** (SR {} vs {}) and beyond the episode noise, but {} seeds of {bn} and \
                 {} of {on} are too few to call it beyond the seed noise (probability {:.2} with no real difference)",
                range_text(ss),
                range_text(sa),
                a.seeds(),
                s.seeds(),
                chance
            )
        } else if ss.max < sa.min && d_sr < -2.0 * se {
            format!(
                "**{on} does worse than {bn}** on unheard sounds here: behind on every seed (SR {} vs {}) and beyond \
                 the episode noise (chance {:.2} with no real difference)",
                range_text(ss),
                range_text(sa),
                chance
            )
        } else {
            format!(
                "**Within the seed spread**: the seeds' SR ranges overlap ({bn} {}, {on} {}), so the difference is \
                 not distinguishable from how much one method varies from seed to seed{}",
                range_text(sa),
                range_text(ss),
                if d_sr.abs() > 2.0 * se { ", although it exceeds the episode noise" } else { "" }
            )
        }
    } else {
        let verdict = if d_sr > 2.0 * se && d_spl > 0.0 {
            format!("**{on} beats {bn}** on unheard sounds here, beyond the episode noise")
        } else if d_sr < -2.0 * se {
            format!("**{on} does worse than {bn}** on unheard sounds here, beyond the episode noise")
        } else if d_spl > 0.0 || d_sr > 0.0 {
            format!("**{on} does not clearly beat {bn}** here: it is ahead, but within two standard errors")
        } else {
            format!("**{on} does not beat {bn}** here")
        };
        let single: Vec<&str> =
            [(base.full, a), (other.full, s)].iter().filter(|(_, c)| c.seeds() < 2).map(|(n, _)| *n).collect();
        format!(
            "{verdict} — but {} {} one seed only, so the seed-to-seed spread is unknown and this verdict covers the \
             episode noise alone",
            single.join(" and "),
            if single.len() > 1 { "have" } else { "has" }
        )
    }
}

/// The episode noise of a difference of two cells' means: the episodes of all their seeds
/// together.
fn pooled_difference_se(a: &Cell, b: &Cell) -> f64 {
    let na = a.episodes * a.seeds() as u32;
    let nb = b.episodes * b.seeds() as u32;
    difference_se(a.mean(0), na, b.mean(0), nb)
}

/// Where one value lies against a group of seeds: "above every AV-Nav seed [a–b]".
fn against_seeds(v: f64, name: &str, c: &Cell, k: usize) -> String {
    let s = &c.spread[k];
    if s.n < 2 {
        format!("{name} (one seed) {}", f3(s.mean))
    } else if v > s.max {
        format!("above every {name} seed {}", range_text(s))
    } else if v < s.min {
        format!("below every {name} seed {}", range_text(s))
    } else {
        format!("within {name}'s seed range {}", range_text(s))
    }
}

/// The analysis: every number and verdict computed from the files.
fn analysis(out: &mut String, data: &ResultsData) {
    let e = &data.evaluations;
    let _ = writeln!(out, "## Analysis\n");
    let _ = writeln!(
        out,
        "*This section is generated from the numbers above: its verdicts are rules applied to them, not hand-written \
         conclusions. A difference counts as real only beyond two standard errors of the success rates (the episode \
         noise) and, where a method has several seeds, only when the seeds' ranges do not overlap and chance alone \
         would keep them apart at most 1 time in 20 — 3 seeds against 3 at least (the seed noise; with 2–3 seeds a \
         standard deviation is too uncertain to test against).*\n"
    );
    if !e.runs.is_empty() {
        let steps: Vec<u64> = e.runs.iter().map(|m| m.at_budget.env_steps).collect();
        let (lo, hi) = (steps.iter().min().copied().unwrap_or(0), steps.iter().max().copied().unwrap_or(0));
        let wall = e.runs.iter().map(|m| m.at_budget.wall_clock_s).fold(0.0, f64::max);
        let range = if lo == hi { thousands(lo) } else { format!("{} to {}", thousands(lo), thousands(hi)) };
        // Per family trained: the reference's budget, and the share of it the longest run had.
        let budgets: Vec<(String, String)> = FAMILIES
            .iter()
            .filter_map(|(family, dataset)| {
                let most = runs_of_family(e, *family).map(|r| r.at_budget.env_steps).max()?;
                let reference = reference_env_steps(*family);
                Some((
                    format!("{:.0} M env steps on {dataset}", reference / 1e6),
                    format!("{:.1} % ({family})", 100.0 * most as f64 / reference),
                ))
            })
            .collect();
        let _ = writeln!(
            out,
            "- **Scale.** These are {}: {range} env steps per run (at most {} of \
             wall-clock each on a shared 2-core machine). The reference trains AV-Nav and SA² for {}, so these runs \
             have {} of that. Every test number comes from the first {} episodes of each split; a success rate p \
             from n episodes has a standard error of √(p(1−p)/n), up to {} here.",
            if e.settings.to_convergence {
                format!("CPU runs trained {}", budget_text(e))
            } else {
                format!("short CPU runs with one budget, {}", budget_text(e))
            },
            hours(wall),
            and_list(&budgets.iter().map(|(reference, _)| reference.as_str()).collect::<Vec<_>>()),
            and_list(&budgets.iter().map(|(_, share)| share.as_str()).collect::<Vec<_>>()),
            thousands(u64::from(e.settings.episodes)),
            f3(rate_se(0.5, e.settings.episodes))
        );
    }
    // The (family, bank) verdicts given, and those where both policies are still early in training.
    let (mut verdicts, mut early_training) = (0, Vec::new());
    for (family, dataset) in FAMILIES {
        let (av, sa2) = (runs_of(e, family, Method::AvNav), runs_of(e, family, Method::Sa2AvNav));
        if av.is_empty() || sa2.is_empty() {
            continue;
        }
        for bank in Bank::ALL {
            let (Some(a), Some(s)) = (cell(&av, bank, Hearing::Unheard), cell(&sa2, bank, Hearing::Unheard)) else {
                continue;
            };
            let d_sr = s.mean(0) - a.mean(0);
            let d_spl = s.mean(1) - a.mean(1);
            let se = pooled_difference_se(&a, &s);
            let verdict = main_verdict(&a, &s, se);
            let p = match (
                paper(Method::AvNav, dataset, Hearing::Unheard),
                paper(Method::Sa2AvNav, dataset, Hearing::Unheard),
            ) {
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
                "- **{family}, {} bank, unheard.** AV-Nav SR {} / SPL {} ({}), SA²+AV-Nav SR {} / SPL {} ({}): ΔSR {} \
                 (± {} standard error of the difference from the episodes), ΔSPL {}. {verdict}.{p}",
                bank.name(),
                f3(a.mean(0)),
                f3(a.mean(1)),
                seeds_label(a.seeds()),
                f3(s.mean(0)),
                f3(s.mean(1)),
                seeds_label(s.seeds()),
                signed(d_sr),
                f3(se),
                signed(d_spl)
            );
            if let (Some(ah), Some(sh)) = (cell(&av, bank, Hearing::Heard), cell(&sa2, bank, Hearing::Heard)) {
                let gap_a = ah.mean(1) - a.mean(1);
                let gap_s = sh.mean(1) - s.mean(1);
                // SPL lies in [0, 1], so its variance is at most μ(1 − μ): a bound on the noise.
                let gap_se = [&ah, &a, &sh, &s]
                    .iter()
                    .map(|c| rate_se(c.mean(1), c.episodes * c.seeds() as u32).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let gap_verdict = if (gap_a - gap_s).abs() <= 2.0 * gap_se {
                    format!(
                        "here the two gaps do not differ beyond the episode noise (at most ± {} standard error)",
                        f3(gap_se)
                    )
                } else if gap_s < gap_a {
                    "here its gap is smaller, beyond the episode noise".to_string()
                } else {
                    "here it does not: its gap is larger, beyond the episode noise".to_string()
                };
                let _ = writeln!(
                    out,
                    "  Heard → unheard SPL (means over seeds): AV-Nav {} → {} (gap {}), SA²+AV-Nav {} → {} (gap {}). \
                     The paper's claim is that SA² shrinks this gap; {}.",
                    f3(ah.mean(1)),
                    f3(a.mean(1)),
                    signed(gap_a),
                    f3(sh.mean(1)),
                    f3(s.mean(1)),
                    signed(gap_s),
                    gap_verdict
                );
            }
            if let Some(r) = baseline(e, family, "random-oracle-stop", Hearing::Unheard) {
                let best = a.mean(0).max(s.mean(0));
                let _ = writeln!(
                    out,
                    "  For scale: the random walk with an oracle stop reaches SR {} (SPL {}), the shortest path 1.000; \
                     the better learned method {} it on SR.",
                    f3(f64::from(r.mean.success)),
                    f3(f64::from(r.mean.spl)),
                    if best > f64::from(r.mean.success) { "beats" } else { "does not beat" }
                );
            }
            let heard_low = [&av, &sa2].iter().all(|m| cell(m, bank, Hearing::Heard).is_some_and(|h| h.mean(0) < 0.2));
            verdicts += 1;
            if heard_low && a.mean(0) < 0.2 && s.mean(0) < 0.2 {
                early_training.push(format!("{family} ({} bank)", bank.name()));
            }
        }
    }
    ablation_analysis(out, e);
    if !early_training.is_empty() {
        let which = if early_training.len() == verdicts {
            "every verdict above".to_string()
        } else {
            format!("the verdicts for {}", early_training.join(" and "))
        };
        let _ = writeln!(
            out,
            "- **Caveat on {which}.** Both policies are early in training: below SR 0.2 even on heard \
             sounds, where the random walk with an oracle stop and the shortest path set the scale. A difference \
             here says how the two have started to learn, not whether SA² generalises better in the paper's sense. \
             A hypothesis, not a measurement: SA²'s gain in the paper comes from removing the sound-category \
             shortcuts a trained AV-Nav agent overfits to; an agent that has not yet learned much from the audio has \
             little to overfit, and the auxiliary losses mostly change what its early features look like."
        );
    }
    stopping_analysis(out, e);
    if let Some(c) = &data.consistency {
        let find = |m: Method| c.methods.iter().find(|x| x.method == m);
        if let (Some(a), Some(s)) = (find(Method::AvNav), find(Method::Sa2AvNav)) {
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
                consistency_verdict(da, ds, a.success, s.success),
                f3(fa),
                f3(fs),
                ratio_words(da, fa),
                ratio_words(ds, fs),
            );
        }
    }
    if let Some(c) = &data.curves {
        for (family, _) in FAMILIES {
            if let (Some(av_curve), Some(sa2_curve)) = curve_runs(c, family) {
                let (av, sa2) = (&av_curve.curve, &sa2_curve.curve);
                let of = if av_curve.is_mean() || sa2_curve.is_mean() {
                    format!(
                        " (mean curves over the seeds: {} of AV-Nav, {} of SA²+AV-Nav)",
                        av_curve.seeds.len(),
                        sa2_curve.seeds.len()
                    )
                } else {
                    String::new()
                };
                let sa2_best =
                    best_point(sa2).map_or("—".into(), |(b, a)| format!("{} at {} steps", f3(b), thousands(a)));
                match best_point(av) {
                    Some((best, _)) if best <= 0.0 => {
                        let _ = writeln!(
                            out,
                            "- **Learning curves ({family}){of}.** No AV-Nav checkpoint succeeds on the {} test-unheard \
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
                        "- **Learning curves ({family}){of}.** AV-Nav's best test-unheard SPL over its {} checkpoints is \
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
    for (family, dataset) in FAMILIES {
        for method in ABLATION_METHODS {
            let wanted = wanted_seeds(family, method);
            let n = runs_of(e, family, method).len();
            if n < wanted {
                let asked = format!("{wanted} seed{} asked for", if wanted == 1 { "" } else { "s" });
                missing.push(if n == 0 {
                    format!("{} on {family} ({dataset} analogue): not run ({asked})", method.label())
                } else {
                    format!("{} on {family} ({dataset} analogue): n = {n} of the {asked}", method.label())
                });
            }
        }
    }
    if !e.pending.is_empty() {
        missing.push(format!(
            "still training when collected, so not evaluated: {}",
            e.pending
                .iter()
                .map(|p| format!(
                    "`{}` (update {} of {})",
                    p.run,
                    p.updates,
                    e.settings.budget_updates.map_or("—".into(), |b| b.to_string())
                ))
                .collect::<Vec<_>>()
                .join(", ")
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

/// Seeds the issue asks for: three for every method on the apartment family ("three seeds for
/// the two main rows", "same budget and seeds for all"), one for the house family's main
/// methods, none for the house ablations.
fn wanted_seeds(family: Family, method: Method) -> usize {
    match (family, MAIN_METHODS.contains(&method)) {
        (Family::Apartment, _) => WANTED_SEEDS,
        (_, true) => 1,
        _ => 0,
    }
}

/// Table II in words: each ablation against AV-Nav and SA² of its seed, and against the main
/// rows' seed ranges.
fn ablation_analysis(out: &mut String, e: &Evaluations) {
    for (family, dataset) in FAMILIES {
        for seed in ablation_seeds(e, family) {
            let of_seed = |m: Method| seed_runs(e, family, m, seed);
            for ablation in ABLATIONS {
                let ab = of_seed(ablation);
                if ab.is_empty() {
                    continue;
                }
                let mut parts = Vec::new();
                for bank in Bank::ALL {
                    let Some(x) = cell(&ab, bank, Hearing::Unheard) else { continue };
                    let mut text = format!("{} bank SR {} / SPL {}", bank.name(), f3(x.mean(0)), f3(x.mean(1)));
                    let same = |m: Method| cell(&of_seed(m), bank, Hearing::Unheard);
                    if let (Some(a), Some(s)) = (same(Method::AvNav), same(Method::Sa2AvNav)) {
                        let se = difference_se(x.mean(0), x.episodes, a.mean(0), a.episodes);
                        let _ = write!(
                            text,
                            " against seed-{seed} AV-Nav {} and SA²+AV-Nav {} (± {} episode noise on a difference)",
                            f3(a.mean(0)),
                            f3(s.mean(0)),
                            f3(se)
                        );
                    }
                    let all = |m: Method| cell(&runs_of(e, family, m), bank, Hearing::Unheard);
                    let ranges: Vec<String> = [("AV-Nav", all(Method::AvNav)), ("SA²+AV-Nav", all(Method::Sa2AvNav))]
                        .iter()
                        .filter_map(|(n, c)| {
                            c.as_ref().filter(|c| c.seeds() >= 2).map(|c| against_seeds(x.mean(0), n, c, 0))
                        })
                        .collect();
                    if !ranges.is_empty() {
                        let _ = write!(text, "; its SR is {}", ranges.join(" and "));
                    }
                    parts.push(text);
                }
                if parts.is_empty() {
                    continue;
                }
                let claim = match (
                    paper(ablation, dataset, Hearing::Unheard),
                    paper(Method::AvNav, dataset, Hearing::Unheard),
                    paper(Method::Sa2AvNav, dataset, Hearing::Unheard),
                ) {
                    (Some(x), Some(a), Some(s)) => {
                        format!(
                            " The paper has it between the two ({} SR, vs {} and {}).",
                            f3(x[0]),
                            f3(a[0]),
                            f3(s[0])
                        )
                    }
                    _ => String::new(),
                };
                let _ = writeln!(
                out,
                "- **{family}, {} (seed {seed}), unheard.** {}. One seed: a difference from the seed-{seed} main runs \
                 counts only beyond the episode noise, and only where it also leaves the main rows' seed ranges.{claim}",
                ablation.label(),
                parts.join("; "),
            );
            }
        }
        for ablation in ABLATIONS {
            ablation_seed_verdicts(out, e, family, ablation);
        }
    }
}

/// "A", "A and B", "A, B and C".
fn and_list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_string(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// How long a method's unheard episodes last and how close they end: the mean over its seeds
/// and both banks of (actions taken, final distance / start distance).
fn episode_ending(runs: &[&RunResults]) -> Option<(f64, f64)> {
    let cells: Vec<&EpisodeMetrics> =
        runs.iter().flat_map(|r| r.results.iter().filter(|c| c.hearing == Hearing::Unheard).map(|c| &c.mean)).collect();
    if cells.is_empty() {
        return None;
    }
    let n = cells.len() as f64;
    let actions = cells.iter().map(|m| f64::from(m.na)).sum::<f64>() / n;
    let left = cells.iter().map(|m| f64::from(m.normalized_distance_to_goal)).sum::<f64>() / n;
    Some((actions, left))
}

/// Why a family's runs fail, measured: do they stop before even the shortest path could have
/// arrived? A run whose episodes are shorter on average than the shortest path's cannot reach
/// most goals whatever its heading.
fn stopping_analysis(out: &mut String, e: &Evaluations) {
    for (family, _) in FAMILIES {
        let Some(shortest) = baseline(e, family, "shortest-path", Hearing::Unheard) else { continue };
        let needed = f64::from(shortest.mean.na);
        let mut rows = Vec::new();
        let (mut early, mut short) = (Vec::new(), Vec::new());
        for method in MAIN_METHODS.into_iter().chain(ABLATIONS) {
            let runs = runs_of(e, family, method);
            let Some((actions, left)) = episode_ending(&runs) else { continue };
            let ratio = actions / needed;
            rows.push(format!(
                "{} {actions:.1} actions ({ratio:.2}× the shortest path's), ending at {} of the start distance",
                method.label(),
                f3(left)
            ));
            if ratio < 1.0 {
                early.push(method.label());
            } else if ratio < 2.0 {
                short.push((method.label(), actions));
            }
        }
        if rows.is_empty() {
            continue;
        }
        let oracle = baseline(e, family, "random-oracle-stop", Hearing::Unheard)
            .map(|b| {
                format!(" (the random walk with an oracle stop: {})", f3(f64::from(b.mean.normalized_distance_to_goal)))
            })
            .unwrap_or_default();
        let mut reading = Vec::new();
        if !early.is_empty() {
            let reward = sasavan_sim::env::RewardConfig::AV_NAV;
            reading.push(format!(
                "**Stopping too early:** {} {} fewer actions on average than the shortest path needs: on average \
                 an episode ends with a STOP before even a perfect agent could have reached the goal. A reading of \
                 the reward, not a measurement: until an agent has been paid the success reward (+{}) a few times, \
                 each step costs the slack ({}) and wandering earns about nothing from the distance term, so ending \
                 the episode early is a local optimum PPO can settle in first.",
                and_list(&early),
                if early.len() > 1 { "take" } else { "takes" },
                reward.success,
                reward.slack
            ));
        }
        if !short.is_empty() {
            let longest = short.iter().map(|(_, a)| *a).fold(0.0, f64::max);
            let cap = f64::from(sasavan_sim::agent::MAX_EPISODE_STEPS);
            reading.push(format!(
                "{} {} within twice the shortest path's length, and at most {} % of {} episodes can have run \
                 to the cap (a mean of {longest:.1} actions allows no more): the failures are STOPs in the wrong \
                 place, not running out of steps.",
                and_list(&short.iter().map(|(m, _)| *m).collect::<Vec<_>>()),
                if short.len() > 1 { "stop" } else { "stops" },
                (100.0 * longest / cap).ceil(),
                if short.len() > 1 { "their" } else { "its" }
            ));
        }
        let reading = reading.join(" ");
        let _ = writeln!(
            out,
            "- **How the {family} runs end (unheard, mean over seeds and both banks).** A shortest-path agent needs \
             {needed:.1} actions on average, and the cap is {} steps. Actions taken: {}{oracle}. {reading}",
            sasavan_sim::agent::MAX_EPISODE_STEPS,
            rows.join("; "),
        );
    }
}

/// An ablation over all its seeds against each main method over all theirs, by the same seed
/// rule as SA² vs AV-Nav: does it beat AV-Nav, and does SA² beat it? Written only once the
/// ablation has several seeds; the per-seed bullets cover one.
fn ablation_seed_verdicts(out: &mut String, e: &Evaluations, family: Family, ablation: Method) {
    let ab = runs_of(e, family, ablation);
    let (av, sa2) = (runs_of(e, family, Method::AvNav), runs_of(e, family, Method::Sa2AvNav));
    let mut parts = Vec::new();
    for bank in Bank::ALL {
        let Some(x) = cell(&ab, bank, Hearing::Unheard).filter(|x| x.seeds() >= 2) else { continue };
        let mut text = format!("{} bank, SR {}: ", bank.name(), spread_text(&x.spread[0]));
        let mut against = Vec::new();
        if let Some(a) = cell(&av, bank, Hearing::Unheard) {
            let verdict =
                seed_verdict(Side::of(Method::AvNav, &a), Side::of(ablation, &x), pooled_difference_se(&a, &x));
            against.push(format!("against AV-Nav, {verdict}"));
        }
        if let Some(s) = cell(&sa2, bank, Hearing::Unheard) {
            let verdict =
                seed_verdict(Side::of(ablation, &x), Side::of(Method::Sa2AvNav, &s), pooled_difference_se(&x, &s));
            against.push(format!("against SA²+AV-Nav, {verdict}"));
        }
        if against.is_empty() {
            continue;
        }
        text.push_str(&against.join("; "));
        parts.push(text);
    }
    if parts.is_empty() {
        return;
    }
    let seeds: Vec<String> = seeds_of(e, family, &[ablation]).iter().map(u64::to_string).collect();
    let _ = writeln!(
        out,
        "- **{family}, {} over seeds {}, unheard.** {}.",
        ablation.label(),
        seeds.join(", "),
        parts.join(". ")
    );
}

/// Below this SR in the consistency runs a policy counts as not reaching goals at all, and a
/// lower divergence says only that it moves less.
const CONSISTENCY_MIN_SR: f32 = 0.05;

/// Which method is the more consistent across sounds — unless neither reaches goals in these
/// runs, where staying put would win.
fn consistency_verdict(av_nav_m: f64, sa2_m: f64, av_nav_sr: f32, sa2_sr: f32) -> String {
    if av_nav_sr.max(sa2_sr) < CONSISTENCY_MIN_SR {
        format!(
            "no verdict, since neither policy reaches goals in these runs (SR AV-Nav {}, SA²+AV-Nav {}), so the \
             smaller divergence only says which agent moves less",
            f3(f64::from(av_nav_sr)),
            f3(f64::from(sa2_sr))
        )
    } else if sa2_m < av_nav_m {
        "SA² is the more consistent here".into()
    } else {
        "SA² is not the more consistent here".into()
    }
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
    let folder = &data.folder;
    let _ = writeln!(
        out,
        "<!-- Generated by `sasavan results render` from {folder}/*.json; do not edit. `sasavan results render \
         --check` (run by the tests) fails when this file or its figures (results-*.png) differ from what the JSON \
         renders. -->\n"
    );
    if let Some(preface) = &data.preface {
        let _ = writeln!(out, "{}\n", preface.trim_end());
    }
    let _ = writeln!(
        out,
        "Issue 6 asks whether SA² makes the AV-Nav agent generalise to unheard sounds on our benchmark, as the \
         paper (RA-L 2023) reports on Replica and MP3D. Everything below is rendered by `sasavan results render` \
         from the JSON that `sasavan results collect` wrote (`{folder}/`); re-run both to refresh it.\n"
    );
    let _ = writeln!(out, "## Setup\n");
    let runs_bullet = if e.settings.to_convergence {
        format!(
            "- **Runs**: every configuration trains with the same recipe (recipe v2, `docs/recipe-study/`), {}; the \
             sound set is the union of the training categories of the embedded bank and the recorded pack \
             (`data.sounds = \"both\"`), less the families a config holds out (`data.held_out_families`). Each \
             run's checkpoint is the one with the best validation-unheard SPL (SoftSPL breaking ties) among all its \
             checkpoints, chosen on validation only; test numbers never select, tune or stop anything.",
            budget_text(e)
        )
    } else {
        format!(
            "- **Runs**: every configuration trains with the same settings and budget ({}: the schedules of lr \
             and PPO clip decay as for a 5,000-update run, so every run's first updates are comparable); the sound \
             set is the union of the training categories of the embedded bank and the recorded pack (`data.sounds = \
             \"both\"`). Each run's checkpoint is the one with the best validation-unheard SPL (SoftSPL breaking \
             ties, while no episode succeeds yet) among its checkpoints up to the budget, chosen on validation only; \
             test numbers never select, tune or stop anything.",
            budget_text(e)
        )
    };
    let _ = writeln!(
        out,
        "{runs_bullet}\n\
         - **Episodes**: the first {} episodes of the committed `test_heard` and `test_unheard` splits \
         (`scenes/episodes/<family>/`) per run, sound bank and split; actions sampled from the policy (seed {}) as \
         the reference evaluates, each episode with its own random stream, so every run meets the same episodes.\n\
         - **Banks**: *embedded* uses the episodes' own sounds (the procedural bank); *recorded* re-draws every \
         episode's sound from the recorded pack's heard or unheard categories (`sasavan-train eval --bank real`), \
         with one seed for all runs.\n\
         - **Policies**: the selected checkpoints run by the burn network (the exported ONNX files in `models/` \
         compute the same, as the trainer's ONNX parity test checks); SR / SPL / SNA as defined in \
         `sasavan_sim::metrics` (success distance 0.2 m, 500-step limit). Random, random with an oracle stop and the \
         shortest-path oracle run on the same episodes of each family.\n\
         - **Seeds**: where a method has several seeds, a cell reads {SPREAD_TEXT}.\n",
        thousands(u64::from(e.settings.episodes)),
        e.settings.seed
    );
    if e.runs.is_empty() && e.pending.is_empty() {
        let _ =
            writeln!(out, "No training run was given to `sasavan results collect`: nothing trained was evaluated.\n");
    } else {
        runs_table(&mut out, e);
    }
    let _ = writeln!(out, "## Table I analogue: SR / SPL / SNA\n");
    let _ = writeln!(
        out,
        "Ours on top (sampled actions, {} episodes per cell and seed), the paper's figures in italics below for \
         reference (its Replica / MP3D numbers; our families are procedural stand-ins, so only the direction of a \
         difference is comparable, not the values). With several seeds a cell is {SPREAD_TEXT}.\n",
        thousands(u64::from(e.settings.episodes))
    );
    for (family, dataset) in FAMILIES {
        table_one(&mut out, e, family, dataset);
    }
    let _ = writeln!(out, "## Table II analogue: ablations\n");
    let _ = writeln!(
        out,
        "AV-Nav without the audio classifier (AC, behind the gradient reversal) keeps only the location predictor \
         (LP), and the other way round. Each ablation sits next to AV-Nav and SA²+AV-Nav of the same seed and budget, \
         one block per seed; the spread over all seeds of every method with several follows for scale (how much one \
         configuration moves from seed to seed). Rows without an evaluated run say \"not run\".\n"
    );
    table_two(&mut out, e);
    curves_section(&mut out, data, figures);
    trajectories_section(&mut out, data, figures);
    consistency_section(&mut out, data, figures);
    analysis(&mut out, data);
    let _ = writeln!(out, "## Reproducing\n");
    let mut collect = format!("results collect --episodes {} --seed {}", e.settings.episodes, e.settings.seed);
    if !data.render_args.is_empty() {
        // A second results set: its own folder, and no shipped models (they belong to the main doc).
        let _ = write!(collect, " --out {}", data.folder);
        if e.shipped.is_empty() {
            collect.push_str(" --models none");
        }
    }
    if let Some(b) = e.settings.budget_updates {
        let _ = write!(collect, " --budget-updates {b}");
    }
    if e.settings.to_convergence {
        collect.push_str(" --to-convergence");
    }
    for r in &e.runs {
        match &r.model_card {
            Some(file) => {
                let _ = write!(collect, " --model-run {file}");
            }
            None => {
                let _ = write!(collect, " --run runs/{}", r.run);
            }
        }
    }
    for p in &e.pending {
        let _ = write!(collect, " --run runs/{}", p.run);
    }
    for df in &e.direction_followers {
        let _ = write!(collect, " --df runs/{}", df.run);
    }
    if let Some(c) = &data.curves {
        let _ = write!(collect, " --curve-episodes {}", c.episodes_per_checkpoint);
    }
    if let Some(c) = &data.consistency {
        let _ = write!(collect, " --consistency-tasks {} --consistency-sounds {}", c.tasks.len(), c.sounds.len());
    }
    let _ = writeln!(
        out,
        "```sh\n\
         cargo run --release -p sasavan-cli -- sounds fetch   # the recorded pack, once\n\
         cargo run --release -p sasavan-cli -- {collect}\n\
         cargo run --release -p sasavan-cli -- results render{render}\n\
         ```\n\n\
         `collect` needs the run folders (git-ignored `runs/`) and reuses the evaluations cached in \
         `{folder}/cache/` when a run's selected checkpoint, the episodes, the seeds and the budget are \
         unchanged; `render` needs only `{folder}/` and the committed scenes.",
        folder = data.folder,
        render = data.render_args
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CollectSettings, SplitResult, TrainingPoint};

    /// A run with only an embedded-bank unheard cell of success rate `sr` (SPL = SR / 2).
    fn run(method: Method, seed: u64, sr: f32) -> RunResults {
        let point = TrainingPoint { update: 250, env_steps: 300_000, wall_clock_s: 1.0 };
        RunResults {
            run: format!("{method}_seed{seed}"),
            family: Family::Apartment,
            method,
            seed,
            trained_sounds: "both".into(),
            held_out_families: Vec::new(),
            git_commit: None,
            checkpoint: String::new(),
            selected: point,
            selected_val: EpisodeMetrics::default(),
            validation_episodes: 50,
            at_budget: point,
            results: vec![SplitResult {
                bank: Bank::Embedded,
                hearing: Hearing::Unheard,
                episodes: 1000,
                mean: EpisodeMetrics { success: sr, spl: sr / 2.0, ..EpisodeMetrics::default() },
            }],
            model_card: None,
        }
    }

    fn group(method: Method, srs: &[f32]) -> Vec<RunResults> {
        srs.iter().enumerate().map(|(k, &sr)| run(method, k as u64, sr)).collect()
    }

    #[test]
    fn a_cell_aggregates_the_seeds_with_mean_sample_sd_and_range() {
        let runs = group(Method::AvNav, &[0.25, 0.5, 0.75]);
        let refs: Vec<&RunResults> = runs.iter().collect();
        let c = cell(&refs, Bank::Embedded, Hearing::Unheard).unwrap();
        assert_eq!((c.seeds(), c.episodes), (3, 1000));
        let sr = c.spread[0];
        assert_eq!((sr.mean, sr.min, sr.max), (0.5, 0.25, 0.75));
        assert!((sr.sd - 0.25).abs() < 1e-12, "sample sd of 0.25, 0.5, 0.75 is 0.25: {sr:?}");
        assert_eq!(spread_text(&sr), "0.500 ± 0.250 [0.250–0.750]");
        assert_eq!(spread_text(&c.spread[1]), "0.250 ± 0.125 [0.125–0.375]", "SPL over the same seeds");
        assert!(cell(&refs, Bank::Real, Hearing::Unheard).is_none(), "no such cell: not run, not zero");
        let one = cell(&refs[..1], Bank::Embedded, Hearing::Unheard).unwrap();
        assert_eq!(spread_text(&one.spread[0]), "0.250", "one seed: no spread printed");
    }

    fn evaluations(runs: Vec<RunResults>) -> Evaluations {
        Evaluations {
            format: 1,
            settings: CollectSettings {
                episodes: 1000,
                seed: 0,
                deterministic: false,
                budget_updates: Some(250),
                to_convergence: false,
            },
            runs,
            pending: Vec::new(),
            shipped: Vec::new(),
            baselines: Vec::new(),
            direction_followers: Vec::new(),
        }
    }

    /// Table I has a Direction Follower row per family: the collected DF's cells of that bank
    /// (heard and unheard), a row saying none was collected where there is none, and the
    /// paper's heard figures.
    #[test]
    fn table_one_has_the_direction_followers_row_and_says_when_none_was_collected() {
        let mut e = evaluations(group(Method::AvNav, &[0.4]));
        let mut out = String::new();
        table_one(&mut out, &e, Family::Apartment, "Replica");
        let none = "| Direction Follower (not in this collection: `results collect --df <folder>` adds it) | — | — | — | — | — | — |";
        assert!(out.contains(none), "{out}");
        assert!(out.contains("| *Direction Follower, paper (Replica)* | 0.720 | 0.547 | 0.411 | — | — | — |"), "{out}");
        let metrics =
            |sr: f32| EpisodeMetrics { success: sr, spl: sr / 2.0, sna: sr / 4.0, ..EpisodeMetrics::default() };
        e.direction_followers.push(crate::DirectionFollowerResults {
            run: "df_apartment_v2".into(),
            family: Family::Apartment,
            seed: 0,
            stop_threshold: 0.7,
            trained_sounds: "both".into(),
            held_out_families: Vec::new(),
            results: vec![
                SplitResult { bank: Bank::Embedded, hearing: Hearing::Heard, episodes: 1000, mean: metrics(0.284) },
                SplitResult { bank: Bank::Embedded, hearing: Hearing::Unheard, episodes: 1000, mean: metrics(0.208) },
            ],
        });
        let mut out = String::new();
        table_one(&mut out, &e, Family::Apartment, "Replica");
        let label = "| Direction Follower (ours, `df_apartment_v2`, seed 0, STOP above 0.70) |";
        assert!(out.contains(&format!("{label} 0.284 | 0.142 | 0.071 | 0.208 | 0.104 | 0.052 |")), "{out}");
        // The recorded bank's table has the row too, its cells not run (none collected).
        assert!(out.contains(&format!("{label} not run | — | — | not run | — | — |")), "{out}");
        let mut house = String::new();
        table_one(&mut house, &e, Family::House, "MP3D");
        assert!(house.contains(none), "the apartment DF is not the house's: {house}");
    }

    /// Runs compared to convergence are described so: no budget, each run's cost where it ended.
    #[test]
    fn runs_to_convergence_say_so_instead_of_a_budget() {
        let mut e = evaluations(group(Method::AvNav, &[0.4]));
        e.settings.budget_updates = None;
        e.settings.to_convergence = true;
        assert!(budget_text(&e).starts_with("to convergence ("), "{}", budget_text(&e));
        let mut out = String::new();
        runs_table(&mut out, &e);
        assert!(out.contains("Env steps at its end | Wall-clock at its end"), "{out}");
        assert!(out.contains("training time up to where it ended"), "{out}");
        e.settings.to_convergence = false;
        let mut out = String::new();
        runs_table(&mut out, &e);
        assert!(out.contains("Env steps at the budget") && out.contains("time up to the budget"), "{out}");
    }

    /// A row read from a shipped model's card (its run folder gone) is marked, and the note says
    /// that its cost is the selected checkpoint's and that it has no learning curve.
    #[test]
    fn a_row_from_a_model_card_is_marked_and_explained() {
        let mut runs = group(Method::AvNav, &[0.4, 0.5]);
        runs[0].model_card = Some("models/apartment/av_nav.onnx".into());
        let mut out = String::new();
        runs_table(&mut out, &evaluations(runs.clone()));
        assert!(out.contains("(model card of `models/apartment/av_nav.onnx`) †"), "{out}");
        assert!(out.contains("† Its run folder is gone") && out.contains("no learning curve"), "{out}");
        runs[0].model_card = None;
        let mut out = String::new();
        runs_table(&mut out, &evaluations(runs));
        assert!(!out.contains('†'), "{out}");
    }

    /// A method with several seeds gets an interval estimate: the mean over banks with a 95 %
    /// stratified-bootstrap interval inside the seeds' range; one seed gets none.
    #[test]
    fn several_seeds_get_stratified_bootstrap_intervals() {
        let mut runs = group(Method::AvNav, &[0.2, 0.4, 0.6]);
        for r in &mut runs {
            let mut real = r.results[0].clone();
            real.bank = Bank::Real;
            r.results.push(real);
        }
        let mut out = String::new();
        interval_table(&mut out, &evaluations(runs), Family::Apartment);
        let line = out.lines().find(|l| l.starts_with("| AV-Nav | 3 |")).unwrap_or_else(|| panic!("{out}"));
        let cells: Vec<&str> = line.split(" | ").collect();
        assert_eq!(cells[2], "—", "no heard cells: {line}");
        let unheard_sr = cells[4];
        assert!(unheard_sr.starts_with("0.400 [") && unheard_sr.ends_with(']'), "{line}");
        let (lo, hi) = unheard_sr[7..unheard_sr.len() - 1].split_once(", ").unwrap();
        let (lo, hi): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
        assert!((0.2..0.4).contains(&lo) && hi > 0.4 && hi <= 0.6, "{line}");
        let mut out = String::new();
        interval_table(&mut out, &evaluations(group(Method::AvNav, &[0.2])), Family::Apartment);
        assert!(out.is_empty(), "{out}");
    }

    /// Runs that hold sound families out get the held-out-family table next to their unheard
    /// cells; a doc without such runs has no such table.
    #[test]
    fn the_held_out_family_table_shows_only_for_runs_with_that_cell() {
        let mut out = String::new();
        table_one(&mut out, &evaluations(group(Method::AvNav, &[0.4])), Family::Apartment, "Replica");
        assert!(!out.contains("test_unheard_family"), "{out}");
        let mut runs = group(Method::AvNav, &[0.4, 0.5]);
        for r in &mut runs {
            r.held_out_families = vec!["voice".into(), "water".into()];
            r.results.push(SplitResult {
                bank: Bank::Embedded,
                hearing: Hearing::UnheardFamily,
                episodes: 1000,
                mean: EpisodeMetrics { success: 0.25, spl: 0.125, ..EpisodeMetrics::default() },
            });
        }
        let mut out = String::new();
        table_one(&mut out, &evaluations(runs), Family::Apartment, "Replica");
        assert!(out.contains("families `voice`, `water`"), "{out}");
        let row =
            "| AV-Nav (ours, n = 2 seeds) | embedded | 0.450 ± 0.071 [0.400–0.500] | 0.225 ± 0.035 [0.200–0.250] | \
                   0.250 ± 0.000 [0.250–0.250] | 0.125 ± 0.000 [0.125–0.125] | −0.200 |";
        assert!(out.contains(row), "{out}");
    }

    /// Every seed an ablation ran with gets its block of the four methods, and a method with
    /// several seeds gets a spread row.
    #[test]
    fn table_two_has_a_block_per_ablation_seed_and_spreads_over_seeds() {
        let mut runs = group(Method::AvNav, &[0.1, 0.2]);
        runs.extend(group(Method::AvNavLocationOnly, &[0.3, 0.4]));
        let mut out = String::new();
        table_two(&mut out, &evaluations(runs));
        for seed in ["0", "1"] {
            assert!(out.contains(&format!("| AV-Nav w/o AC (location predictor only) | {seed} | 0.")), "{out}");
            assert!(out.contains(&format!("| AV-Nav w/o LP (classifier only) | {seed} | not run")), "{out}");
        }
        assert!(out.contains("| AV-Nav w/o AC (location predictor only), all seeds (for scale) | 2 seeds |"), "{out}");
        assert!(out.contains("| AV-Nav, all seeds (for scale) | 2 seeds |"), "{out}");
        assert!(!out.contains("classifier only), all seeds"), "{out}");
    }

    /// An ablation with several seeds gets the main rows' seed rule against each main method;
    /// one with a single seed gets none.
    #[test]
    fn an_ablation_over_its_seeds_meets_the_main_rows_by_the_same_seed_rule() {
        let mut runs = group(Method::AvNav, &[0.1, 0.2, 0.3]);
        runs.extend(group(Method::Sa2AvNav, &[0.4, 0.5, 0.6]));
        runs.extend(group(Method::AvNavLocationOnly, &[0.4, 0.45, 0.5]));
        runs.extend(group(Method::AvNavClassifierOnly, &[0.05]));
        let mut out = String::new();
        ablation_analysis(&mut out, &evaluations(runs));
        let over: Vec<&str> = out.lines().filter(|l| l.contains("over seeds")).collect();
        assert_eq!(over.len(), 1, "only the ablation with several seeds: {out}");
        let line = over[0];
        assert!(
            line.starts_with("- **apartment, AV-Nav w/o AC (location predictor only) over seeds 0, 1, 2"),
            "{line}"
        );
        assert!(line.contains("SR 0.450 ± 0.050 [0.400–0.500]"), "{line}");
        assert!(
            line.contains("against AV-Nav, **w/o AC beats AV-Nav**") && line.contains("probability 0.05"),
            "{line}"
        );
        assert!(
            line.contains("against SA²+AV-Nav, **Within the seed spread**: the seeds' SR ranges overlap (w/o AC"),
            "{line}"
        );
        let mut runs = group(Method::AvNav, &[0.1, 0.2, 0.3]);
        runs.extend(group(Method::Sa2AvNav, &[0.7, 0.8, 0.9]));
        runs.extend(group(Method::AvNavLocationOnly, &[0.4, 0.45, 0.5]));
        let mut out = String::new();
        ablation_analysis(&mut out, &evaluations(runs));
        assert!(out.contains("against SA²+AV-Nav, **SA² beats w/o AC**"), "{out}");
    }

    /// A run whose episodes are shorter than the shortest path's is called out as stopping too
    /// early; one within twice its length as failing by wrong stops, with the cap bound.
    #[test]
    fn the_stopping_analysis_compares_episode_lengths_with_the_shortest_path() {
        let with_actions = |method: Method, na: f32| {
            let mut r = run(method, 0, 0.1);
            r.results[0].mean.na = na;
            r
        };
        let mut e = evaluations(vec![
            with_actions(Method::AvNav, 10.0),
            with_actions(Method::Sa2AvNav, 30.0),
            with_actions(Method::AvNavLocationOnly, 100.0),
        ]);
        e.baselines.push(BaselineResults {
            agent: "shortest-path".into(),
            family: Family::Apartment,
            hearing: Hearing::Unheard,
            episodes: 1000,
            mean: EpisodeMetrics { success: 1.0, na: 20.0, ..EpisodeMetrics::default() },
        });
        let mut out = String::new();
        stopping_analysis(&mut out, &e);
        assert!(out.contains("A shortest-path agent needs 20.0 actions"), "{out}");
        assert!(out.contains("AV-Nav 10.0 actions (0.50× the shortest path's)"), "{out}");
        assert!(out.contains("**Stopping too early:** AV-Nav takes fewer actions on average"), "{out}");
        assert!(out.contains("SA²+AV-Nav stops within twice") && out.contains("at most 6 % of its episodes"), "{out}");
        assert!(!out.contains("location predictor only) stop"), "3.8× is neither: {out}");
        assert!(!out.contains("house"), "no house baseline, no house bullet: {out}");
        assert_eq!(and_list(&["a", "b", "c"]), "a, b and c");
    }

    /// Two policies that reach no goals get no consistency verdict: the one that moves less
    /// would win it.
    #[test]
    fn the_consistency_verdict_needs_a_policy_that_reaches_goals() {
        assert_eq!(consistency_verdict(0.5, 0.2, 0.3, 0.4), "SA² is the more consistent here");
        assert_eq!(consistency_verdict(0.2, 0.5, 0.3, 0.4), "SA² is not the more consistent here");
        let v = consistency_verdict(0.064, 0.0, 0.0, 0.0);
        assert!(v.starts_with("no verdict") && v.contains("SR AV-Nav 0.000, SA²+AV-Nav 0.000"), "{v}");
    }

    /// The early-training caveat covers every verdict only when every (family, bank) pair is
    /// early; otherwise it names the pairs it covers.
    #[test]
    fn the_early_training_caveat_names_the_verdicts_it_covers() {
        let analysed = |apartment_sr: f32, house_sr: f32| {
            let mut runs = Vec::new();
            for (family, sr) in [(Family::Apartment, apartment_sr), (Family::House, house_sr)] {
                for method in [Method::AvNav, Method::Sa2AvNav] {
                    let mut r = run(method, 0, sr);
                    r.family = family;
                    let mut heard = r.results[0].clone();
                    heard.hearing = Hearing::Heard;
                    r.results.push(heard);
                    runs.push(r);
                }
            }
            let evaluations = evaluations(runs);
            let data = ResultsData {
                folder: "docs/results".into(),
                render_args: String::new(),
                preface: None,
                evaluations,
                curves: None,
                trajectories: None,
                consistency: None,
            };
            let mut out = String::new();
            analysis(&mut out, &data);
            out
        };
        let only_house = analysed(0.5, 0.01);
        assert!(only_house.contains("**Caveat on the verdicts for house (embedded bank).**"), "{only_house}");
        assert!(!only_house.contains("every verdict"), "{only_house}");
        assert!(analysed(0.1, 0.01).contains("**Caveat on every verdict above.**"));
        assert!(!analysed(0.5, 0.4).contains("Caveat"));
    }

    #[test]
    fn the_verdict_needs_separate_seed_ranges_and_says_when_there_is_one_seed() {
        let verdict = |a: &[f32], s: &[f32]| {
            let (a, s) = (group(Method::AvNav, a), group(Method::Sa2AvNav, s));
            let (a, s): (Vec<&RunResults>, Vec<&RunResults>) = (a.iter().collect(), s.iter().collect());
            let (a, s) = (
                cell(&a, Bank::Embedded, Hearing::Unheard).unwrap(),
                cell(&s, Bank::Embedded, Hearing::Unheard).unwrap(),
            );
            main_verdict(&a, &s, 0.01)
        };
        let v = verdict(&[0.1, 0.2, 0.3], &[0.4, 0.5, 0.6]);
        assert!(v.starts_with("**SA² beats AV-Nav**") && v.contains("probability 0.05"), "{v}");
        let v = verdict(&[0.1, 0.2, 0.5], &[0.4, 0.5, 0.6]);
        assert!(v.starts_with("**Within the seed spread**") && v.contains("exceeds the episode noise"), "{v}");
        let v = verdict(&[0.6, 0.5, 0.4], &[0.1, 0.2, 0.3]);
        assert!(v.starts_with("**SA² does worse than AV-Nav**"), "{v}");
        let v = verdict(&[0.1, 0.2], &[0.4, 0.5]);
        assert!(v.starts_with("**SA² is ahead on every seed**") && v.contains("too few"), "2 vs 2 seeds: {v}");
        let v = verdict(&[0.1], &[0.4, 0.5, 0.6]);
        assert!(v.contains("AV-Nav has one seed only") && v.contains("episode noise alone"), "{v}");
        assert_eq!(splits(3, 3), 20.0);
    }
}
