//! `sasavan bench`: benchmarks that print a human-readable table and end with exactly one JSON
//! line of the figures, so scripts can `tail -n 1` the output.
//!
//! Every benchmark runs on one thread and reports the median of several repeats (the machines
//! are shared and noisy). Build with `--release`. A new benchmark is a variant of [`BenchWhat`],
//! its own `…Args` struct and a `bench_…` function; the helpers below time, summarise and print.

use crate::data;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use sasavan_sim::agent::Action;
use sasavan_sim::depth::{DepthConfig, DepthSensor};
use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use sasavan_sim::episode::generate_episodes;
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::{NodeId, Pose, Rotation, Scene};
use serde_json::json;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Depth rendering (uncached, 64² and 128²) and warm environment steps, per core.
    Sim(SimBenchArgs),
    /// Cold binaural RIRs (one source → one receiver, 4 headings), spectrograms, convolution and
    /// env steps with audio (warm and cold), per core.
    Audio(AudioBenchArgs),
    /// Env steps with audio as training meets them: random episodes of a committed episode
    /// file, the trainer's depth size, caches cold at each new episode; CPU time per cold step
    /// (a spectrogram miss), the audio caches' hit rates and a digest of the spectrograms.
    ColdStep(ColdStepBenchArgs),
}

pub fn run(args: BenchArgs) -> Result<()> {
    match args.what {
        BenchWhat::Sim(args) => bench_sim(args),
        BenchWhat::Audio(args) => bench_audio(args),
        BenchWhat::ColdStep(args) => bench_cold_step(args),
    }
}

#[derive(Args)]
struct SimBenchArgs {
    /// Random poses (over all benchmark scenes) rendered per repeat.
    #[arg(long, default_value_t = 2000)]
    poses: u32,
    /// Environment steps per repeat.
    #[arg(long, default_value_t = 100_000)]
    steps: u32,
    /// Timed repeats of each measurement; the median is reported (at least 5).
    #[arg(long, default_value_t = 5)]
    repeats: u32,
    /// Use at most this many committed scenes, spread over families and splits.
    #[arg(long, default_value_t = 12)]
    max_scenes: u32,
    /// Scene files to use instead of the committed ones.
    #[arg(long, num_args = 1..)]
    scene: Vec<PathBuf>,
    /// Seed of poses and actions.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Figures the goals are stated in (per core).
const GOAL_DEPTH128_FPS: f64 = 2_000.0;
const GOAL_ENV_STEPS_PER_S: f64 = 20_000.0;

fn bench_sim(args: SimBenchArgs) -> Result<()> {
    if args.repeats < 5 {
        bail!("--repeats must be at least 5 (got {}): the figures are medians of noisy runs", args.repeats);
    }
    if args.poses == 0 || args.steps == 0 {
        bail!("--poses and --steps must be positive");
    }
    let (scenes, source) = bench_scenes(&args)?;
    let nodes: usize = scenes.iter().map(|s| s.nav.len()).sum();
    let solids: usize = scenes.iter().map(|s| s.solids.len()).sum();
    say!(
        "sasavan bench sim — single thread, median of {} repeats\nscenes: {} {source} ({nodes} nodes, {solids} solids)",
        args.repeats,
        scenes.len()
    );

    let mut rng = Pcg32::new(args.seed, 0xbe4c);
    let poses: Vec<(u32, Pose)> = (0..args.poses)
        .map(|_| {
            let scene = rng.below(scenes.len() as u32);
            let node = NodeId(rng.below(scenes[scene as usize].nav.len() as u32));
            (scene, Pose { node, rotation: Rotation::from_quarter_turns(rng.below(4)) })
        })
        .collect();

    let mut table = Table::default();
    let mut depth_fps = Vec::new();
    for size in [64u32, 128] {
        let config = DepthConfig { width: size, height: size, ..DepthConfig::default() };
        let runs = time_repeats(args.repeats, || render_poses(&scenes, &poses, &config));
        let fps = Summary::of(runs.iter().map(|secs| f64::from(args.poses) / secs));
        table.row(format!("depth {size}×{size} uncached"), "frames/s", &fps);
        depth_fps.push(fps);
    }
    let observe = Summary::of(
        time_repeats(args.repeats, || cached_observe_walk(&scenes, args.steps, args.seed))
            .iter()
            .map(|secs| f64::from(args.steps) / secs),
    );
    table.row("cached depth observe + nav step (128²)".into(), "steps/s", &observe);
    let env = warm_env_steps(&scenes, &args)?;
    table.row("warm env steps (128² depth)".into(), "steps/s", &env);
    table.print();

    let depth128 = depth_fps[1].median;
    say!(
        "goals: depth 128² {:.0}/s = {:.2}× of {GOAL_DEPTH128_FPS:.0}; env {:.0}/s = {:.2}× of {GOAL_ENV_STEPS_PER_S:.0}",
        depth128,
        depth128 / GOAL_DEPTH128_FPS,
        env.median,
        env.median / GOAL_ENV_STEPS_PER_S
    );
    let figures = json!({
        "bench": "sim",
        "threads": 1,
        "repeats": args.repeats,
        "scenes": scenes.len(),
        "poses": args.poses,
        "steps": args.steps,
        "depth64_fps": round1(depth_fps[0].median),
        "depth128_fps": round1(depth128),
        "depth64_fps_min": round1(depth_fps[0].min),
        "depth128_fps_min": round1(depth_fps[1].min),
        "cached_observe_steps_per_s": round1(observe.median),
        "env_steps_per_s": round1(env.median),
        "env_steps_per_s_min": round1(env.min),
        "goal_depth128_fps": GOAL_DEPTH128_FPS,
        "goal_env_steps_per_s": GOAL_ENV_STEPS_PER_S,
    });
    say!("{figures}");
    Ok(())
}

/// The scenes to benchmark and a word on where they came from: `--scene` files, else the
/// committed `scenes/{family}/{split}/*.json` (at most `--max-scenes`, spread evenly), else a
/// few generated in memory.
fn bench_scenes(args: &SimBenchArgs) -> Result<(Vec<Arc<Scene>>, &'static str)> {
    if !args.scene.is_empty() {
        let scenes = args.scene.iter().map(|p| data::load_scene(p).map(Arc::new)).collect::<Result<_>>()?;
        return Ok((scenes, "from --scene"));
    }
    let mut paths = Vec::new();
    for family in data::FAMILIES {
        for split in data::SPLITS {
            if let Ok(found) = data::scene_paths(family, split) {
                paths.extend(found);
            }
        }
    }
    if !paths.is_empty() {
        let keep = (args.max_scenes.max(1) as usize).min(paths.len());
        let chosen: Vec<PathBuf> = (0..keep).map(|k| paths[k * paths.len() / keep].clone()).collect();
        let scenes = chosen.iter().map(|p| data::load_scene(p).map(Arc::new)).collect::<Result<_>>()?;
        return Ok((scenes, "committed"));
    }
    let mut scenes = Vec::new();
    for (family, count) in [(Family::Apartment, 3), (Family::House, 2)] {
        for index in 0..count {
            let file = generate_scene(family, Split::Train, index);
            let name = file.name.clone();
            scenes.push(Arc::new(Scene::from_file(file, &name).with_context(|| format!("generated scene {name}"))?));
        }
    }
    Ok((scenes, "generated in memory (none committed)"))
}

/// Renders every pose once, uncached; returns the elapsed seconds.
fn render_poses(scenes: &[Arc<Scene>], poses: &[(u32, Pose)], config: &DepthConfig) -> f64 {
    let mut sensor = DepthSensor::new(config.clone()).expect("the benchmark's depth config is valid");
    let mut image = vec![0.0; config.pixel_count()];
    let start = Instant::now();
    for &(scene, pose) in poses {
        let scene = &scenes[scene as usize];
        let eye = sensor.eye_position(scene, pose.node);
        sensor.render_uncached_into(scene, eye, pose.rotation, &mut image);
        black_box(&image);
    }
    start.elapsed().as_secs_f64()
}

/// A seeded random walk's next action: mostly forward, turning now and then.
fn walk_action(rng: &mut Pcg32) -> Action {
    match rng.below(10) {
        0..=5 => Action::MoveForward,
        6 | 7 => Action::TurnLeft,
        _ => Action::TurnRight,
    }
}

/// `steps` random-walk steps on the nav graph with a cached depth observation each, after a
/// warm-up that fills the cache of every pose of the first scene; returns the timed seconds.
fn cached_observe_walk(scenes: &[Arc<Scene>], steps: u32, seed: u64) -> f64 {
    let scene = &scenes[0];
    let mut sensor = DepthSensor::new(DepthConfig::soundspaces()).expect("the SoundSpaces depth config is valid");
    for node in 0..scene.nav.len() as u32 {
        for rotation in Rotation::ALL {
            sensor.observe(scene, Pose { node: NodeId(node), rotation });
        }
    }
    let mut rng = Pcg32::new(seed, 0x0b5e);
    let mut pose = Pose { node: NodeId(0), rotation: Rotation::ALL[0] };
    let start = Instant::now();
    for _ in 0..steps {
        match walk_action(&mut rng) {
            Action::MoveForward => {
                if let Some(next) = scene.nav.forward(pose.node, pose.rotation) {
                    pose.node = next;
                }
            }
            Action::TurnLeft => pose.rotation = pose.rotation.left(),
            _ => pose.rotation = pose.rotation.right(),
        }
        black_box(sensor.observe(scene, pose));
    }
    start.elapsed().as_secs_f64()
}

/// Warm `AudioGoalEnv` steps per second: the same seeded episode sequence and actions are
/// replayed, so after the first (untimed) pass every observation comes from the caches.
fn warm_env_steps(scenes: &[Arc<Scene>], args: &SimBenchArgs) -> Result<Summary> {
    let mut episodes = Vec::new();
    for (k, scene) in scenes.iter().enumerate() {
        episodes.extend(generate_episodes(scene, 20, args.seed ^ k as u64, episodes.len() as u32));
    }
    if episodes.is_empty() {
        bail!("the benchmark scenes are too small to generate episodes");
    }
    let config = EnvConfig { depth: DepthConfig::soundspaces(), ..EnvConfig::default() };
    let mut env = AudioGoalEnv::new(scenes.to_vec(), &episodes, config, "bench episodes")?;
    let replay = |env: &mut AudioGoalEnv| {
        let mut rng = Pcg32::new(args.seed, 0xe4f);
        env.reset(Some(args.seed));
        let start = Instant::now();
        for _ in 0..args.steps {
            // A rare STOP ends episodes, so resets are part of the mix.
            let action = if rng.below(200) == 0 { Action::Stop } else { walk_action(&mut rng) };
            black_box(env.step(action));
        }
        start.elapsed().as_secs_f64()
    };
    replay(&mut env);
    let runs: Vec<f64> = (0..args.repeats).map(|_| replay(&mut env)).collect();
    Ok(Summary::of(runs.iter().map(|secs| f64::from(args.steps) / secs)))
}

/// Runs `measure` `repeats` times; each call returns its own timed seconds.
fn time_repeats(repeats: u32, mut measure: impl FnMut() -> f64) -> Vec<f64> {
    (0..repeats).map(|_| measure()).collect()
}

/// Median and spread of a rate over repeats.
struct Summary {
    median: f64,
    min: f64,
    max: f64,
}

impl Summary {
    fn of(values: impl Iterator<Item = f64>) -> Summary {
        let mut v: Vec<f64> = values.collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
        Summary { median, min: v[0], max: v[n - 1] }
    }
}

#[derive(Default)]
struct Table {
    rows: Vec<[String; 5]>,
}

impl Table {
    fn row(&mut self, what: String, unit: &str, s: &Summary) {
        self.rows.push([
            what,
            format!("{:.0}", s.median),
            format!("{:.0}", s.min),
            format!("{:.0}", s.max),
            unit.into(),
        ]);
    }

    fn print(&self) {
        let header = ["measurement", "median", "min", "max", "unit"].map(String::from);
        let mut widths = [0usize; 5];
        for row in std::iter::once(&header).chain(&self.rows) {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        for row in std::iter::once(&header).chain(&self.rows) {
            let cells: Vec<String> = row
                .iter()
                .zip(widths)
                .enumerate()
                .map(|(k, (cell, w))| if k == 0 || k == 4 { format!("{cell:<w$}") } else { format!("{cell:>w$}") })
                .collect();
            say!("{}", cells.join("  ").trim_end());
        }
    }
}

#[derive(Args)]
struct AudioBenchArgs {
    /// Random (source, receiver) pairs rendered per repeat.
    #[arg(long, default_value_t = 100)]
    pairs: u32,
    /// Sample rate of the RIRs and clips (16000 or 44100).
    #[arg(long, default_value_t = 16_000)]
    sample_rate: u32,
    /// Environment steps per repeat.
    #[arg(long, default_value_t = 50_000)]
    steps: u32,
    /// Timed repeats of each measurement; the median is reported (at least 5).
    #[arg(long, default_value_t = 5)]
    repeats: u32,
    /// Use at most this many committed scenes, spread over families and splits.
    #[arg(long, default_value_t = 6)]
    max_scenes: u32,
    /// Seed of poses and actions.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Head model: `spherical` (the default) or `measured` (MIT KEMAR; needs `sasavan sounds fetch`).
    #[arg(long, default_value = "spherical")]
    hrtf: String,
}

const GOAL_COLD_RIR_MS: f64 = 2.0;
const GOAL_SPECTROGRAM_MS: f64 = 1.0;

fn bench_audio(args: AudioBenchArgs) -> Result<()> {
    use sasavan_sim::acoustics::{AcousticConfig, AcousticRenderer};
    use sasavan_sim::audio::bank::SoundSplit;
    use sasavan_sim::audio::dsp::Convolver;
    use sasavan_sim::audio::library::SoundLibrary;
    use sasavan_sim::audio::spectrogram::{PadMode, SpectrogramPlan};
    use sasavan_sim::env::AudioConfig;
    use sasavan_sim::episode::assign_sounds;

    if args.repeats < 5 {
        bail!("--repeats must be at least 5 (got {}): the figures are medians of noisy runs", args.repeats);
    }
    if args.pairs == 0 || args.steps == 0 {
        bail!("--pairs and --steps must be positive");
    }
    let sim_args = SimBenchArgs {
        poses: 1,
        steps: args.steps,
        repeats: args.repeats,
        max_scenes: args.max_scenes,
        scene: Vec::new(),
        seed: args.seed,
    };
    let (scenes, source) = bench_scenes(&sim_args)?;
    say!(
        "sasavan bench audio — single thread, {} Hz, median of {} repeats\nscenes: {} {source}",
        args.sample_rate,
        args.repeats,
        scenes.len()
    );
    let mut acoustic = AcousticConfig { sample_rate_hz: args.sample_rate, ..AcousticConfig::default() };
    match args.hrtf.as_str() {
        "spherical" => {}
        "measured" => {
            acoustic.hrtf = sasavan_sim::acoustics::Hrtf::Measured(sasavan_sim::acoustics::MeasuredHrtf {
                name: sasavan_sound_pack::MEASURED_HRTF_NAME.into(),
                data: None,
            });
            sasavan_sound_pack::attach_hrtf(&mut acoustic, &sasavan_sound_pack::cache_dir(None))?;
        }
        other => bail!("--hrtf {other}: expected spherical or measured"),
    }
    say!("head model: {}", args.hrtf);
    let base = AcousticRenderer::new(&scenes[0], acoustic.clone())?;
    let renderers: Vec<AcousticRenderer> = scenes.iter().map(|s| base.for_scene(s)).collect();
    let mut rng = Pcg32::new(args.seed, 0xa0d);
    let pairs: Vec<(usize, glam::Vec3, NodeId)> = (0..args.pairs)
        .map(|_| {
            let k = rng.below(scenes.len() as u32) as usize;
            let nav = &scenes[k].nav;
            let s = nav.position(NodeId(rng.below(nav.len() as u32)));
            let source = glam::Vec3::new(s.x, rng.range_f32(0.2, 2.2), s.y);
            (k, source, NodeId(rng.below(nav.len() as u32)))
        })
        .collect();
    let mut table = Table::default();
    let rir_ms = Summary::of(
        time_repeats(args.repeats, || {
            let start = Instant::now();
            for &(k, source, node) in &pairs {
                black_box(renderers[k].render_all_headings(source, node));
            }
            start.elapsed().as_secs_f64()
        })
        .iter()
        .map(|secs| secs * 1e3 / f64::from(args.pairs)),
    );
    table.row("cold RIR, 4 headings".into(), "µs", &scale(&rir_ms, 1e3));

    let library = SoundLibrary::embedded();
    let clip = library.clip(0, 0, args.sample_rate).context("the embedded bank is empty")?;
    let (k, source, node) = pairs[0];
    let rir = renderers[k].render(source, node, Rotation::ALL[0]);
    let mut convolver = Convolver::new();
    let n = clip.len();
    let conv_ms = Summary::of(
        time_repeats(args.repeats, || {
            let start = Instant::now();
            for _ in 0..50 {
                black_box(convolver.convolve_binaural_truncated(&clip, &rir.left, &rir.right, n));
            }
            start.elapsed().as_secs_f64()
        })
        .iter()
        .map(|secs| secs * 1e3 / 50.0),
    );
    table.row(
        format!("binaural convolution, 1 s × {:.2} s RIR", rir.left.len() as f64 / f64::from(args.sample_rate)),
        "µs",
        &scale(&conv_ms, 1e3),
    );
    let [left, right] = convolver.convolve_binaural_truncated(&clip, &rir.left, &rir.right, n);
    let mut plan = SpectrogramPlan::new(PadMode::Constant);
    let mut out = Vec::new();
    let spec_ms = Summary::of(
        time_repeats(args.repeats, || {
            let start = Instant::now();
            for _ in 0..200 {
                let _ = black_box(plan.compute_into(&left, &right, &mut out));
            }
            start.elapsed().as_secs_f64()
        })
        .iter()
        .map(|secs| secs * 1e3 / 200.0),
    );
    table.row("binaural spectrogram".into(), "µs", &scale(&spec_ms, 1e3));

    // Env steps with audio: cold (fresh env each repeat) and warm (replayed, all cached).
    let library = Arc::new(library);
    let mut episodes = Vec::new();
    for (k, scene) in scenes.iter().enumerate() {
        episodes.extend(generate_episodes(scene, 10, args.seed ^ k as u64, episodes.len() as u32));
    }
    assign_sounds(&mut episodes, &library, &library.in_split(SoundSplit::Train), args.seed);
    let config =
        EnvConfig { audio: AudioConfig { acoustics: acoustic, ..AudioConfig::default() }, ..EnvConfig::default() };
    let cold_steps = (args.steps / 20).max(100);
    let replay = |env: &mut AudioGoalEnv, steps: u32| {
        let mut rng = Pcg32::new(args.seed, 0xe4f);
        env.reset(Some(args.seed));
        let start = Instant::now();
        for _ in 0..steps {
            let action = if rng.below(100) == 0 { Action::Stop } else { walk_action(&mut rng) };
            black_box(env.step(action));
        }
        start.elapsed().as_secs_f64()
    };
    let mut cold_runs = Vec::new();
    let mut caches = sasavan_sim::env::AudioCacheStats::default();
    for _ in 0..args.repeats {
        let mut env = AudioGoalEnv::with_library(scenes.to_vec(), library.clone(), &episodes, config.clone(), "bench")?;
        cold_runs.push(replay(&mut env, cold_steps));
        caches = env.audio_cache_stats();
    }
    let cold = Summary::of(cold_runs.iter().map(|secs| f64::from(cold_steps) / secs));
    table.row("cold env steps with audio (fresh caches)".into(), "steps/s", &cold);
    let lookups = (caches.spectrogram_hits + caches.spectrogram_misses).max(1) as f64;
    let spectrogram_hit_rate = caches.spectrogram_hits as f64 / lookups;
    let rir_reuse_rate = caches.rir_reuses as f64 / caches.spectrogram_misses.max(1) as f64;
    let caches_line = format!(
        "caches over {cold_steps} cold steps (random walk, 1 % STOP): spectrogram hits {:.1} %, RIRs reused on {:.1} % \
         of the misses (turns on a node)",
        100.0 * spectrogram_hit_rate,
        100.0 * rir_reuse_rate
    );
    let mut env = AudioGoalEnv::with_library(scenes.to_vec(), library, &episodes, config, "bench")?;
    replay(&mut env, args.steps);
    let warm =
        Summary::of((0..args.repeats).map(|_| replay(&mut env, args.steps)).map(|secs| f64::from(args.steps) / secs));
    table.row("warm env steps with audio".into(), "steps/s", &warm);
    table.print();
    say!("{caches_line}");
    say!(
        "goals: cold RIR {:.3} ms (goal ≤ {GOAL_COLD_RIR_MS}); spectrogram {:.3} ms (goal ≤ {GOAL_SPECTROGRAM_MS}); warm env {:.0}/s = {:.2}× of {GOAL_ENV_STEPS_PER_S:.0}",
        rir_ms.median,
        spec_ms.median,
        warm.median,
        warm.median / GOAL_ENV_STEPS_PER_S
    );
    let figures = json!({
        "bench": "audio",
        "threads": 1,
        "sample_rate_hz": args.sample_rate,
        "repeats": args.repeats,
        "scenes": scenes.len(),
        "cold_rir_4_headings_ms": round3(rir_ms.median),
        "binaural_convolution_ms": round3(conv_ms.median),
        "spectrogram_ms": round3(spec_ms.median),
        "cold_env_steps_per_s": round1(cold.median),
        "cold_spectrogram_cache_hit_rate": round3(spectrogram_hit_rate),
        "cold_rir_reuse_rate": round3(rir_reuse_rate),
        "warm_env_steps_per_s": round1(warm.median),
        "goal_cold_rir_ms": GOAL_COLD_RIR_MS,
        "goal_spectrogram_ms": GOAL_SPECTROGRAM_MS,
        "goal_env_steps_per_s": GOAL_ENV_STEPS_PER_S,
    });
    say!("{figures}");
    Ok(())
}

#[derive(Args)]
struct ColdStepBenchArgs {
    /// Scene family of the committed episodes.
    #[arg(long, default_value = "apartment")]
    family: String,
    /// Dataset of that family (`train`, `val_heard`, …).
    #[arg(long, default_value = "train")]
    dataset: String,
    /// Episodes run per repeat (shuffled from the dataset by the seed, the same in every repeat).
    #[arg(long, default_value_t = 100)]
    episodes: u32,
    /// Actions per episode at most (a random walk: mostly forward, turning now and then).
    #[arg(long, default_value_t = 60)]
    max_steps: u32,
    /// Timed repeats; each builds a fresh env and replays the same episodes and actions; the
    /// median is reported (at least 5).
    #[arg(long, default_value_t = 5)]
    repeats: u32,
    /// Seed of episodes and actions.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// This thread's CPU time in seconds (Linux `schedstat`, nanoseconds; falls back to a wall
/// clock elsewhere): contention from other processes stretches wall time, hardly CPU time.
fn thread_cpu_s(wall: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|ns| ns.parse::<u64>().ok()))
        .map_or_else(|| wall.elapsed().as_secs_f64(), |ns| ns as f64 * 1e-9)
}

fn bench_cold_step(args: ColdStepBenchArgs) -> Result<()> {
    use sasavan_sim::env::AudioCacheStats;

    if args.repeats < 5 {
        bail!("--repeats must be at least 5 (got {}): the figures are medians of noisy runs", args.repeats);
    }
    if args.episodes == 0 || args.max_steps == 0 {
        bail!("--episodes and --max-steps must be positive");
    }
    let split = args.dataset.split('_').next().unwrap_or(&args.dataset).to_string();
    let scenes = data::load_scenes(&args.family, &split)?;
    let path = data::episodes_path(&args.family, &args.dataset);
    let episodes = data::load_episodes(&path)?;
    // The trainer's env: 64² depth, audio on with its defaults.
    let config =
        EnvConfig { depth: DepthConfig { width: 64, height: 64, ..DepthConfig::default() }, ..EnvConfig::default() };
    say!(
        "sasavan bench cold-step — single thread, thread CPU time, median of {} repeats\n{}: {} episodes on {} \
         scenes; {} episodes × ≤ {} random-walk actions per repeat",
        args.repeats,
        path.display(),
        episodes.len(),
        scenes.len(),
        args.episodes,
        args.max_steps
    );
    let mut pick = Pcg32::new(args.seed, 0xc01d);
    let order: Vec<u32> = (0..args.episodes).map(|_| pick.below(episodes.len() as u32)).collect();
    let wall = Instant::now();
    let mut cold_us = Vec::new();
    let mut step_us = Vec::new();
    let mut caches = AudioCacheStats::default();
    let (mut steps, mut reset_hits) = (0u64, 0u64);
    // FNV-1a of every spectrogram seen: equal digests across builds mean equal observations.
    let mut digest = 0u64;
    for _ in 0..args.repeats {
        let mut env = AudioGoalEnv::new(scenes.clone(), &episodes, config.clone(), &path.display().to_string())?;
        let mut rng = Pcg32::new(args.seed, 0xe4f);
        let mut heard = Vec::new();
        (steps, reset_hits) = (0, 0);
        // The CPU clock is read around the whole repeat: the kernel may update a running
        // thread's figure only at scheduler ticks, too coarse for single steps.
        let start = thread_cpu_s(wall);
        for &index in &order {
            let misses = env.audio_cache_stats().spectrogram_misses;
            heard.push(black_box(env.reset_to(index)).0.spectrogram.data);
            reset_hits += u64::from(env.audio_cache_stats().spectrogram_misses == misses);
            for _ in 0..args.max_steps {
                steps += 1;
                let result = black_box(env.step(walk_action(&mut rng)));
                heard.push(result.observation.spectrogram.data);
                if result.truncated {
                    break;
                }
            }
        }
        let cpu_s = thread_cpu_s(wall) - start;
        caches = env.audio_cache_stats();
        cold_us.push(cpu_s * 1e6 / caches.spectrogram_misses.max(1) as f64);
        step_us.push(cpu_s * 1e6 / heard.len() as f64);
        let mut h = sasavan_sim::digest::Fnv1a::default();
        for spectrogram in &heard {
            h.f32s(spectrogram);
        }
        digest = h.finish();
    }
    let mut table = Table::default();
    let cold = Summary::of(cold_us.iter().copied());
    let all = Summary::of(step_us.iter().copied());
    table.row("all steps' CPU time per cold step (spectrogram miss)".into(), "µs CPU", &cold);
    table.row("CPU time per observation (reset or step)".into(), "µs CPU", &all);
    table.print();
    let lookups = (caches.spectrogram_hits + caches.spectrogram_misses).max(1) as f64;
    let hit_rate = caches.spectrogram_hits as f64 / lookups;
    let rir_reuse_rate = caches.rir_reuses as f64 / caches.spectrogram_misses.max(1) as f64;
    say!("spectrogram digest {digest:016x} (FNV-1a of every observation's spectrogram)");
    say!(
        "caches per repeat ({} observations): spectrogram hits {:.1} %, misses {}; resets that hit (heard in an \
         earlier episode) {reset_hits} of {}; node acoustics reused on {:.1} % of the misses (turns), computed {}",
        caches.spectrogram_hits + caches.spectrogram_misses,
        100.0 * hit_rate,
        caches.spectrogram_misses,
        order.len(),
        100.0 * rir_reuse_rate,
        caches.rir_renders
    );
    let figures = json!({
        "bench": "cold_step",
        "threads": 1,
        "repeats": args.repeats,
        "episodes": args.episodes,
        "steps": steps,
        "cold_step_cpu_us": round1(cold.median),
        "cold_step_cpu_us_min": round1(cold.min),
        "step_cpu_us": round1(all.median),
        "reset_hits": reset_hits,
        "spectrogram_hit_rate": round3(hit_rate),
        "spectrogram_misses": caches.spectrogram_misses,
        "rir_reuse_rate": round3(rir_reuse_rate),
        "rir_renders": caches.rir_renders,
        "spectrogram_digest": format!("{digest:016x}"),
    });
    say!("{figures}");
    Ok(())
}

fn scale(s: &Summary, k: f64) -> Summary {
    Summary { median: s.median * k, min: s.min * k, max: s.max * k }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn round1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}
