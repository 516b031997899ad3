//! `sasavan-train study`: compares the runs of a recipe study from what each run folder already
//! holds (`config.toml`, `metrics.jsonl`), without evaluating anything: a Markdown table of each
//! run's deviations from the reference recipe, its best validation point and its STOP
//! diagnostics, and one figure of validation SPL, validation SR and the STOP probability against
//! env steps. Everything it reads is training or validation data: test splits never enter a
//! recipe choice.

use crate::config::{DepthCnn, TrainConfig};
use crate::error::TrainError;
use crate::runlog::{read_run_metrics, UpdateRecord};
use sasavan_results::chart::{fraction_label, steps_label, with_legend, Chart, Mark, Series};
use sasavan_results::pixel_font::{draw_text_on, Rgba, TEXT_COLOUR};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tiny_skia::{Color, Pixmap, PixmapPaint, Transform};

/// One run of a study, as read from its folder.
pub struct StudyRun {
    pub dir: PathBuf,
    pub config: TrainConfig,
    pub records: Vec<UpdateRecord>,
}

impl StudyRun {
    pub fn load(dir: &Path) -> Result<StudyRun, TrainError> {
        let config_path = dir.join("config.toml");
        let config = TrainConfig::from_file(&config_path)?;
        let records = read_run_metrics(dir)?;
        Ok(StudyRun { dir: dir.to_path_buf(), config, records })
    }

    fn name(&self) -> &str {
        &self.config.run.name
    }

    fn method(&self) -> &'static str {
        crate::publish::method_of(&self.config).label()
    }

    /// The best validation record by SPL, SoftSPL breaking ties (the trainer's own rule).
    fn best_validation(&self) -> Option<&UpdateRecord> {
        let mut best: Option<&UpdateRecord> = None;
        for r in self.records.iter().filter(|r| r.val.is_some()) {
            let (Some(v), to_beat) = (r.val, best.and_then(|b| b.val)) else { continue };
            if crate::publish::better_validation(&v, to_beat.map(|b| (b.spl, b.softspl))) {
                best = Some(r);
            }
        }
        best
    }
}

/// The recipe knobs a run sets, in words, with the reference's values where they differ.
pub fn deviations(c: &TrainConfig) -> String {
    let reference = TrainConfig::default();
    let (p, q) = (&c.ppo, &reference.ppo);
    // AV-WaN's reference differs from AV-Nav's in its entropy coefficient and reward (spec §4, §5).
    let av_wan = c.model.backbone == crate::config::Backbone::AvWan;
    let (reference_entropy, reference_reward) = if av_wan {
        (0.02, sasavan_sim::env::RewardConfig::AV_WAN)
    } else {
        (q.entropy_coef, sasavan_sim::env::RewardConfig::AV_NAV)
    };
    let mut out = Vec::new();
    if let Some(imitation) = &c.imitation {
        out.push(format!(
            "imitates the oracle DF (cross-entropy; DAgger β 1 → {} over {} updates)",
            imitation.final_expert_share, imitation.expert_share_updates
        ));
    }
    out.push(format!("{} envs × {} steps", c.run.num_envs, p.num_steps));
    if p.num_mini_batch != q.num_mini_batch || p.ppo_epoch != q.ppo_epoch {
        out.push(format!("{} epochs × {} minibatches", p.ppo_epoch, p.num_mini_batch));
    }
    if p.entropy_coef != reference_entropy {
        out.push(format!("entropy {}", p.entropy_coef));
    }
    if c.env.reward.distance_scale != reference_reward.distance_scale {
        out.push(format!("reward distance scale {}", c.env.reward.distance_scale));
    }
    if p.value_loss_coef != q.value_loss_coef {
        out.push(format!("value loss coefficient {}", p.value_loss_coef));
    }
    if p.lr != q.lr {
        out.push(format!("lr {:e}", p.lr));
    }
    if p.clip_param != q.clip_param {
        out.push(format!("clip {}", p.clip_param));
    }
    if !p.use_clipped_value_loss {
        out.push("value loss unclipped".into());
    }
    if c.model.depth_cnn == DepthCnn::Spatial {
        out.push("spatial depth CNN".into());
    }
    out.push(format!("schedules over {} updates", c.run.num_updates));
    out.join(", ")
}

fn mean<I: Iterator<Item = f32>>(values: I) -> Option<f32> {
    let (sum, n) = values.fold((0.0f64, 0u32), |(s, n), v| (s + f64::from(v), n + 1));
    (n > 0).then(|| (sum / f64::from(n)) as f32)
}

/// The study table in Markdown: one row per run.
pub fn table(runs: &[StudyRun]) -> String {
    let mut s = String::new();
    s.push_str(
        "| run | method | recipe (deviations from the reference) | updates | env steps | wall-clock | best val SPL \
         (update) | val SR there | val SoftSPL there | last val SR / SPL | train SR, last window | P(STOP) per step, \
         last 10 updates | P(STOP) on the goal | goal steps without STOP |\n",
    );
    s.push_str("| --- | --- | --- | ---: | ---: | ---: | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |\n");
    for run in runs {
        let last = run.records.last();
        let best = run.best_validation();
        let last_val = run.records.iter().rev().find_map(|r| r.val);
        let tail = &run.records[run.records.len().saturating_sub(10)..];
        let stop = mean(tail.iter().map(|r| r.diagnostics.stop_prob));
        let goal_steps: u32 = tail.iter().map(|r| r.diagnostics.goal_steps).sum();
        let stop_on_goal = (goal_steps > 0).then(|| {
            tail.iter()
                .map(|r| f64::from(r.diagnostics.stop_prob_on_goal) * f64::from(r.diagnostics.goal_steps))
                .sum::<f64>()
                / f64::from(goal_steps)
        });
        let passed: u32 = tail.iter().map(|r| r.diagnostics.goal_steps_without_stop).sum();
        let f3 = |v: Option<f32>| v.map_or("—".to_string(), |v| format!("{v:.3}"));
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            run.name(),
            run.method(),
            deviations(&run.config),
            last.map_or(0, |r| r.update),
            last.map_or(0, |r| r.env_steps),
            last.map_or("—".into(), |r| format!("{:.2} h", r.wall_clock_s / 3600.0)),
            best.and_then(|b| b.val.map(|v| format!("{:.3} ({})", v.spl, b.update))).unwrap_or_else(|| "—".into()),
            f3(best.and_then(|b| b.val).map(|v| v.success)),
            f3(best.and_then(|b| b.val).map(|v| v.softspl)),
            last_val.map_or("—".into(), |v| format!("{:.3} / {:.3}", v.success, v.spl)),
            f3(last.map(|r| r.train.success)),
            f3(stop),
            stop_on_goal.map_or("—".into(), |v| format!("{v:.3}")),
            if goal_steps > 0 { format!("{passed} of {goal_steps}") } else { "—".into() },
        );
    }
    s
}

/// One colour per run, in order (repeating past the list).
const PALETTE: [Rgba; 6] = sasavan_results::chart::CATEGORICAL;

fn panel(
    title: &str,
    runs: &[StudyRun],
    max_x: f64,
    y_max: f64,
    points: impl Fn(&StudyRun) -> Vec<(f64, f64)>,
    mark: Mark,
) -> Result<Pixmap, String> {
    let chart = Chart {
        width_px: 900,
        height_px: 300,
        x_range: (0.0, max_x),
        y_range: (0.0, y_max),
        series: runs
            .iter()
            .enumerate()
            .map(|(i, r)| Series { points: points(r), colour: PALETTE[i % PALETTE.len()], mark })
            .collect(),
        hlines: Vec::new(),
        vlines: Vec::new(),
        x_label: steps_label,
        y_label: fraction_label,
    };
    let mut pixmap = chart.draw().map_err(|e| e.to_string())?;
    draw_text_on(&mut pixmap, 76.0, 22.0, title, 2.0, TEXT_COLOUR);
    Ok(pixmap)
}

/// The study figure as PNG bytes: validation SPL, SR and SoftSPL and the mean P(STOP) per
/// rollout step against env steps, one colour per run, stacked top to bottom.
pub fn figure_png(runs: &[StudyRun]) -> Result<Vec<u8>, String> {
    let max_x = runs.iter().flat_map(|r| r.records.last()).map(|r| r.env_steps).max().unwrap_or(1).max(1) as f64;
    let val = |f: fn(&sasavan_sim::metrics::EpisodeMetrics) -> f32| {
        move |r: &StudyRun| -> Vec<(f64, f64)> {
            r.records.iter().filter_map(|u| u.val.map(|v| (u.env_steps as f64, f64::from(f(&v))))).collect()
        }
    };
    let stop = |r: &StudyRun| -> Vec<(f64, f64)> {
        r.records.iter().map(|u| (u.env_steps as f64, f64::from(u.diagnostics.stop_prob))).collect()
    };
    let mut panels = vec![
        panel("VALIDATION SPL", runs, max_x, 1.0, val(|v| v.spl), Mark::LineAndDots)?,
        panel("VALIDATION SR", runs, max_x, 1.0, val(|v| v.success), Mark::LineAndDots)?,
        panel("VALIDATION SOFTSPL", runs, max_x, 1.0, val(|v| v.softspl), Mark::LineAndDots)?,
        panel("P(STOP) PER ROLLOUT STEP", runs, max_x, 0.3, stop, Mark::Line)?,
    ];
    // An imitation run's progress is its probability of the oracle's waypoint.
    let label_prob = |r: &StudyRun| -> Vec<(f64, f64)> {
        r.records
            .iter()
            .filter_map(|u| u.diagnostics.imitation.map(|i| (u.env_steps as f64, f64::from(i.label_prob))))
            .collect()
    };
    if runs.iter().any(|r| !label_prob(r).is_empty()) {
        panels.push(panel("IMITATION: P(THE ORACLE WAYPOINT) PER DECISION", runs, max_x, 0.3, label_prob, Mark::Line)?);
    }
    let height: u32 = panels.iter().map(Pixmap::height).sum();
    let mut stacked = Pixmap::new(900, height).ok_or("cannot allocate the study figure")?;
    stacked.fill(Color::WHITE);
    let mut y = 0;
    for p in &panels {
        stacked.draw_pixmap(0, y as i32, p.as_ref(), &PixmapPaint::default(), Transform::identity(), None);
        y += p.height();
    }
    let labels: Vec<(String, Rgba)> =
        runs.iter().enumerate().map(|(i, r)| (r.name().to_uppercase(), PALETTE[i % PALETTE.len()])).collect();
    let items: Vec<(&str, Rgba)> = labels.iter().map(|(l, c)| (l.as_str(), *c)).collect();
    let out = with_legend(stacked, &items).map_err(|e| e.to_string())?;
    out.encode_png().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviations_name_what_differs_from_the_reference() {
        let mut c = TrainConfig::default();
        assert_eq!(deviations(&c), "5 envs × 150 steps, schedules over 40000 updates");
        c.ppo.entropy_coef = 0.05;
        c.ppo.num_mini_batch = 5;
        c.ppo.use_clipped_value_loss = false;
        c.model.depth_cnn = DepthCnn::Spatial;
        let d = deviations(&c);
        for part in ["4 epochs × 5 minibatches", "entropy 0.05", "value loss unclipped", "spatial depth CNN"] {
            assert!(d.contains(part), "{d}");
        }
    }

    /// AV-WaN is compared with AV-WaN's reference (entropy 0.02, distance scale 0.25), and the
    /// value coefficient and the imitation diagnostic are named.
    #[test]
    fn av_wan_rows_name_their_deviations_from_av_wans_reference() {
        let mut c = TrainConfig::default();
        c.model.backbone = crate::config::Backbone::AvWan;
        c.ppo.entropy_coef = 0.02;
        c.env.reward = sasavan_sim::env::RewardConfig::AV_WAN;
        assert_eq!(deviations(&c), "5 envs × 150 steps, schedules over 40000 updates");
        c.env.reward.distance_scale = 1.0;
        c.ppo.value_loss_coef = 0.05;
        c.imitation = Some(crate::config::ImitationConfig::default());
        let d = deviations(&c);
        for part in ["reward distance scale 1", "value loss coefficient 0.05", "imitates the oracle DF"] {
            assert!(d.contains(part), "{d}");
        }
    }
}
