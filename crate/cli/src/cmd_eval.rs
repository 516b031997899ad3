//! `sasavan eval`: run agents on a split and report the paper's metrics.

use crate::data;
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sasavan_sim::agents::{evaluate_builtin, mean_metrics, EpisodeRecord, BUILTIN_AGENTS};
use sasavan_sim::audio::library::{SoundSelection, REAL_PREFIX};
use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_sim::Scene;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Args)]
pub struct EvalArgs {
    /// Scene family: apartment (Replica-scale) or house (MP3D-scale).
    #[arg(long, default_value = "apartment")]
    family: String,
    /// Split whose scenes and episodes to use: train, val or test.
    #[arg(long, default_value = "test")]
    split: String,
    /// Sounds of the val/test episodes: heard (training categories) or unheard (held out).
    #[arg(long, default_value = "heard")]
    sounds: String,
    /// Agent: random, random-oracle-stop, shortest-path, or all.
    #[arg(long, default_value = "all")]
    agent: String,
    /// Evaluate only the first N episodes (default: all of the split); only those are read
    /// from the file.
    #[arg(long)]
    limit: Option<u32>,
    /// An episode file (.json or .json.gz) instead of the committed split.
    #[arg(long)]
    episodes: Option<PathBuf>,
    /// Scene files for --episodes (default: the family's scenes of every split).
    #[arg(long, num_args = 1..)]
    scene: Vec<PathBuf>,
    /// Seed of the random agents.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Success distance in metres (0.2 = stop on the goal node, as the SA² code; 1.0 = SoundSpaces upstream).
    #[arg(long, default_value_t = 0.2)]
    success_distance: f32,
    /// Render the audio observation although the built-in agents ignore observations
    /// (slower; useful to time the full pipeline).
    #[arg(long)]
    render_audio: bool,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    threads: u32,
    /// Write the per-agent summaries and every episode's trajectory to this JSON file.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Sound library: embedded, real (the fetched pack, `real/<name>`) or both. Default: both
    /// if an episode names a `real/` sound, else embedded.
    #[arg(long)]
    library: Option<SoundSelection>,
}

#[derive(Serialize)]
struct AgentReport {
    agent: String,
    episodes: u32,
    mean: EpisodeMetrics,
    records: Vec<EpisodeRecord>,
}

pub fn run(args: EvalArgs) -> Result<()> {
    let agents: Vec<String> = if args.agent == "all" {
        BUILTIN_AGENTS.iter().map(|s| s.to_string()).collect()
    } else if BUILTIN_AGENTS.contains(&args.agent.as_str()) {
        vec![args.agent.clone()]
    } else {
        bail!("unknown agent \"{}\" (built-in: {}, or all)", args.agent, BUILTIN_AGENTS.join(", "));
    };
    let (scenes, episodes, source) = match &args.episodes {
        Some(path) => {
            let scenes: Vec<Arc<Scene>> = if args.scene.is_empty() {
                let mut all = Vec::new();
                for split in data::SPLITS {
                    all.extend(data::load_scenes(&args.family, split)?);
                }
                all
            } else {
                args.scene.iter().map(|p| data::load_scene(p).map(Arc::new)).collect::<Result<_>>()?
            };
            (scenes, data::load_first_episodes(path, args.limit)?, path.display().to_string())
        }
        None => {
            let dataset = match (args.split.as_str(), args.sounds.as_str()) {
                ("train", _) => "train".to_string(),
                (split, "heard" | "unheard") => format!("{split}_{}", args.sounds),
                (_, other) => bail!("--sounds must be heard or unheard, got \"{other}\""),
            };
            data::check_family_split(&args.family, &args.split)?;
            let path = data::episodes_path(&args.family, &dataset);
            let scenes = data::load_scenes(&args.family, &args.split)?;
            (
                scenes,
                data::load_first_episodes(&path, args.limit).context("run `sasavan episodes generate`?")?,
                path.display().to_string(),
            )
        }
    };
    let mut config = EnvConfig { success_distance_m: args.success_distance, ..EnvConfig::default() };
    // The built-in agents act on privileged info only, so hearing would be wasted work.
    config.audio.enabled = args.render_audio;
    let count = args.limit.map_or(episodes.len() as u32, |l| l.min(episodes.len() as u32));
    let uses_real = episodes.iter().any(|e| e.info.sound.as_deref().is_some_and(|s| s.starts_with(REAL_PREFIX)));
    let selection = args.library.unwrap_or(if uses_real { SoundSelection::Both } else { SoundSelection::Embedded });
    let cache = sasavan_sound_pack::cache_dir(None);
    let library = Arc::new(sasavan_sound_pack::library(selection, &cache, config.audio.acoustics.sample_rate_hz)?);
    sasavan_sound_pack::attach_hrtf(&mut config.audio.acoustics, &cache)?;
    // Validate once up front so errors name the file before any work starts.
    AudioGoalEnv::with_library(scenes.clone(), library.clone(), &episodes, config.clone(), &source)?;

    say!(
        "Evaluating on {source}: {count} episodes, {} scenes, success distance {} m",
        scenes.len(),
        args.success_distance
    );
    let mut reports = Vec::new();
    for agent_name in &agents {
        let bar = ProgressBar::new(u64::from(count));
        bar.set_style(
            ProgressStyle::with_template("{prefix:>20} [{bar:30}] {pos}/{len} episodes {per_sec} ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(agent_name.clone());
        let threads = args.threads.clamp(1, count.max(1));
        let mut records: Vec<EpisodeRecord> = Vec::with_capacity(count as usize);
        std::thread::scope(|s| -> Result<()> {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    let (scenes, episodes, config, bar) = (scenes.clone(), &episodes, config.clone(), bar.clone());
                    let library = library.clone();
                    let (name, seed, source) = (agent_name.clone(), args.seed, source.clone());
                    s.spawn(move || -> Result<Vec<(u32, EpisodeRecord)>> {
                        let mut env = AudioGoalEnv::with_library(scenes, library, episodes, config, &source)?;
                        // One agent per episode, seeded by its index: results don't depend on threads.
                        let indices = (t..count).step_by(threads as usize);
                        Ok(evaluate_builtin(&mut env, &name, seed, indices, |_| bar.inc(1))?)
                    })
                })
                .collect();
            let mut all = Vec::new();
            for h in handles {
                all.extend(h.join().map_err(|_| anyhow::anyhow!("an evaluation thread panicked"))??);
            }
            all.sort_by_key(|(i, _)| *i);
            records.extend(all.into_iter().map(|(_, r)| r));
            Ok(())
        })?;
        bar.finish_and_clear();
        let (episodes, mean) = mean_metrics(&records);
        reports.push(AgentReport { agent: agent_name.clone(), episodes, mean, records });
    }

    say!();
    say!(
        "{:<20} {:>8} {:>7} {:>7} {:>7} {:>8} {:>7} {:>8}",
        "agent",
        "episodes",
        "SR",
        "SPL",
        "SNA",
        "SoftSPL",
        "DTG",
        "NDTG"
    );
    for r in &reports {
        let m = &r.mean;
        say!(
            "{:<20} {:>8} {:>7.3} {:>7.3} {:>7.3} {:>8.3} {:>7.2} {:>8.3}",
            r.agent,
            r.episodes,
            m.success,
            m.spl,
            m.sna,
            m.softspl,
            m.distance_to_goal,
            m.normalized_distance_to_goal
        );
    }
    say!("(SR success, SPL success weighted by path length, SNA success weighted by number of actions, DTG distance to goal in m)");
    if let Some(out) = &args.out {
        let json = serde_json::to_vec_pretty(&reports)?;
        crate::output::write_atomic(out, &json)?;
        say!("wrote per-episode results and trajectories to {}", out.display());
    }
    Ok(())
}
