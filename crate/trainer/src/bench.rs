//! `sasavan-train bench`: env steps per second of full PPO training (rollout + update, the SA²
//! heads on) for the `cpu` and `paper` presets, the GFLOP/s the network's arithmetic reaches, and
//! a 512³ matmul on the same backend in the same run as the ceiling to compare with.

use crate::config::Backbone;
use crate::config::{DataSource, TrainConfig};
use crate::error::{io_err, TrainError};
use crate::logging::Log;
use crate::train::{Learner, Trainer, WaypointTrainer};
use burn::module::Module;
use burn::tensor::{Device, Distribution, Tensor};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// The shipped presets, by name.
pub const PRESETS: [(&str, &str); 3] = [
    ("cpu", include_str!("../../../configs/sa2_av_nav_cpu.toml")),
    ("paper", include_str!("../../../configs/sa2_av_nav_paper.toml")),
    ("av_wan_cpu", include_str!("../../../configs/av_wan_cpu.toml")),
];

#[derive(Clone, Debug, Serialize)]
pub struct PresetBench {
    pub preset: String,
    pub data: BenchData,
    pub num_envs: u32,
    pub num_steps: usize,
    pub ppo_epoch: usize,
    pub depth: [u32; 2],
    pub hidden_size: usize,
    pub parameters: usize,
    pub timed_updates: u32,
    /// Rollout steps per second of whole training: primitive steps for AV-Nav, waypoint decisions
    /// for AV-WaN.
    pub env_steps_per_s: f64,
    /// AV-WaN: the primitive env steps per second those decisions took (to compare with AV-Nav's
    /// `env_steps_per_s`); absent for AV-Nav.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub primitive_steps_per_s: Option<f64>,
    pub rollout_s_per_update: f64,
    pub env_s_per_update: f64,
    pub update_s_per_update: f64,
    /// The update's parts per update: minibatch tensors, forward + losses, backward, Adam.
    pub update_parts_s: [f64; 4],
    /// Forward FLOPs of one sample; an update costs `T·N·(1 + 3·ppo_epoch)` of them.
    pub forward_mflop_per_sample: f64,
    pub gflops: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub bench: &'static str,
    pub threads: usize,
    pub matmul_512_gflops: f64,
    pub presets: Vec<PresetBench>,
}

/// What a benchmark trains on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BenchData {
    /// One generated scene with 100 episodes: self-contained, but its caches stay warmer than a
    /// real run's.
    #[default]
    Generated,
    /// The config's own committed episodes and sounds (`scenes/`, and the sound pack when the
    /// config asks for it): the cache behaviour of a real run, cold RIRs and spectrograms at
    /// every new episode.
    Files,
}

/// The preset's config, made fit for benchmarking: no validation, and (`data` generated) one
/// generated scene.
pub fn bench_config(text: &str, name: &str, data: BenchData) -> Result<TrainConfig, crate::config::ConfigError> {
    let mut c = TrainConfig::from_toml_str(text, &format!("configs preset {name}"))?;
    if data == BenchData::Generated {
        c.data.source = DataSource::Generated;
        c.data.generated_scenes = 1;
        c.data.generated_episodes_per_scene = 100;
    }
    c.run.validation_interval = 0;
    c.run.num_updates = 1_000;
    Ok(c)
}

/// 2·512³ / t of repeated 512×512 matmuls on the flex backend.
pub fn matmul_gflops(repetitions: u32) -> f64 {
    let device = Device::flex();
    let a: Tensor<2> = Tensor::random([512, 512], Distribution::Default, &device);
    let b: Tensor<2> = Tensor::random([512, 512], Distribution::Default, &device);
    let _ = a.clone().matmul(b.clone()).into_data();
    let start = Instant::now();
    for _ in 0..repetitions {
        let _ = a.clone().matmul(b.clone()).into_data();
    }
    2.0 * 512f64.powi(3) * f64::from(repetitions) / start.elapsed().as_secs_f64() / 1e9
}

/// Benchmarks one preset: one warm-up update, then `timed_updates` timed ones.
pub fn bench_preset(
    name: &str,
    config: TrainConfig,
    data: BenchData,
    timed_updates: u32,
) -> Result<PresetBench, TrainError> {
    // The network's size and forward cost, and the run.
    let (mut trainer, parameters, fwd): (Box<dyn Learner>, usize, f64) = match config.model.backbone {
        Backbone::AvNav => {
            let t = Trainer::new(config)?;
            let (p, f) = (t.model.num_params(), t.model.forward_flops_per_sample(&t.config.model));
            (Box::new(t), p, f)
        }
        Backbone::AvWan => {
            let t = WaypointTrainer::new(config)?;
            let (p, f) = (t.model.num_params(), t.model.forward_flops_per_sample());
            (Box::new(t), p, f)
        }
    };
    trainer.train_one_update()?;
    let mut primitive_steps = 0u64;
    let (mut rollout, mut env, mut update) = (0.0, 0.0, 0.0);
    let mut parts = [0.0f64; 4];
    let start = Instant::now();
    for _ in 0..timed_updates {
        let (_, t) = trainer.train_one_update()?;
        primitive_steps += u64::from(trainer.diagnostics().primitive_steps);
        rollout += t.act_s + t.env_s;
        env += t.env_s;
        update += t.update_s;
        for (p, v) in
            parts.iter_mut().zip([t.update.batch_s, t.update.forward_s, t.update.backward_s, t.update.optimizer_s])
        {
            *p += v / f64::from(timed_updates.max(1));
        }
    }
    let total = start.elapsed().as_secs_f64();
    let c = trainer.config();
    let steps = c.steps_per_update() as f64 * f64::from(timed_updates);
    let flops = steps * fwd * (1.0 + 3.0 * c.ppo.ppo_epoch as f64);
    let n = f64::from(timed_updates.max(1));
    Ok(PresetBench {
        preset: name.to_string(),
        data,
        num_envs: c.run.num_envs,
        num_steps: c.ppo.num_steps,
        ppo_epoch: c.ppo.ppo_epoch,
        depth: [c.env.depth.height, c.env.depth.width],
        hidden_size: c.model.hidden_size,
        parameters,
        timed_updates,
        env_steps_per_s: steps / total,
        primitive_steps_per_s: (c.model.backbone == Backbone::AvWan).then(|| primitive_steps as f64 / total),
        rollout_s_per_update: rollout / n,
        env_s_per_update: env / n,
        update_s_per_update: update / n,
        update_parts_s: parts,
        forward_mflop_per_sample: fwd / 1e6,
        gflops: flops / total / 1e9,
    })
}

/// What `sasavan-train bench` runs: these config files, else the presets named (all when none
/// is), each for `updates` timed updates on `data`.
#[derive(Clone, Debug)]
pub struct BenchRequest {
    pub configs: Vec<PathBuf>,
    pub presets: Vec<String>,
    pub updates: u32,
    pub data: BenchData,
}

/// Benchmarks what `request` names, then the 512³ matmul; each result is also a line for `log`.
/// `threads` is what the report says the network ran on (RAYON_NUM_THREADS, else the cores).
pub fn run(request: &BenchRequest, log: &dyn Log) -> Result<BenchReport, TrainError> {
    let threads = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut todo: Vec<(String, String)> = Vec::new();
    for path in &request.configs {
        let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
        todo.push((path.display().to_string(), text));
    }
    if request.configs.is_empty() {
        for (name, text) in PRESETS {
            if request.presets.is_empty() || request.presets.iter().any(|p| p == name) {
                todo.push((name.to_string(), text.to_string()));
            }
        }
    }
    let mut presets = Vec::new();
    for (name, text) in &todo {
        let name = name.as_str();
        let cfg = bench_config(text, name, request.data)?;
        log.line(&format!(
            "benchmarking preset {name}: {} envs × {} steps, {} epochs ...",
            cfg.run.num_envs, cfg.ppo.num_steps, cfg.ppo.ppo_epoch
        ));
        let r = bench_preset(name, cfg, request.data, request.updates)?;
        let [b, f, bw, o] = r.update_parts_s;
        log.line(&format!(
            "  {name}: {:.0} env steps/s (rollout {:.2} s of which env {:.2} s, update {:.2} s per update: batch \
             {b:.2} forward {f:.2} backward {bw:.2} adam {o:.2}), {:.1} GFLOP/s",
            r.env_steps_per_s, r.rollout_s_per_update, r.env_s_per_update, r.update_s_per_update, r.gflops
        ));
        if let Some(p) = r.primitive_steps_per_s {
            log.line(&format!("  {name}: the env steps are waypoint decisions: {p:.0} primitive env steps/s"));
        }
        presets.push(r);
    }
    let matmul = matmul_gflops(20);
    log.line(&format!("  512³ matmul: {matmul:.1} GFLOP/s"));
    Ok(BenchReport { bench: "train", threads, matmul_512_gflops: matmul, presets })
}
