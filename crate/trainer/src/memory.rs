//! What a training run needs in memory, estimated from its config alone, so that a config too
//! big for the machine is refused before anything is allocated (instead of growing until the
//! kernel kills the process).
//!
//! A rough upper estimate, in bytes (4 per f32). With N = `run.num_envs`, T = `ppo.num_steps`,
//! H = `model.hidden_size`, D = depth pixels, S = spectrogram values (65 × 26 × 2), P = the
//! network's parameter count (encoders, GRU, actor, critic and the SA² heads it has), A = the
//! values one sample's forward pass produces (input, each convolution's im2col patches and its
//! output before and after the ReLU, the encoders' outputs, the GRU's ≈ 16 H per step, the heads),
//! M = `ppo.num_mini_batch` and K = `ppo.update_shards`:
//!
//! - rollout storage: `4 · ((T + 1) · N · (D + S) + 10 · T · N + 2 · N · H)` (the buffer, the
//!   current observations, the per-step scalars and location targets, the recurrent states);
//! - parameters: `4 · P · (8 + K)` (weights, the acting copy, gradients and their sum, Adam's two
//!   moments, a checkpoint's two serialized copies, one copy per further shard);
//! - activations: `4 · 3 · A · T · N / M` (what autodiff keeps of one minibatch's forward pass,
//!   its gradients and one temporary of the same size);
//! - environments: [`BASE_ALLOWANCE_BYTES`] + N · [`ENV_ALLOWANCE_BYTES`].
//!
//! For the v2 runs (16 envs, 75 steps, 64 × 64 depth, hidden 128, 4 minibatches) this gives
//! about 2.9 GB against a measured peak RSS of about 2.4 GB; for the paper preset about 4 GB.
//!
//! AV-WaN (`model.backbone = "av_wan"`) stores no depth in its rollout but the maps: D is then
//! the geometric map (as stored: pooled by k = `model.geometric_map_pool`), the acoustic map and
//! the action map ((S/k)·(S/k)·2 + 20·20 + 81 values), and its
//! encoders are the audio CNN and the two map CNNs (the geometric map's on the map pooled by
//! `model.geometric_map_pool`), with a GRU over 3 H inputs.

use crate::config::{Backbone, ConfigError, TrainConfig};
use crate::geometry::{audio_convs, depth_convs, geometric_map_convs, ConvGeometry, ACOUSTIC_MAP_CONVS};
use crate::sa2::{classifier_widths, location_widths};

const F32_BYTES: f64 = 4.0;
/// Per env: its copy of the scenes' navigation graphs, the depth frame cache and the audio
/// caches (impulse responses, spectrograms). An allowance taken from the v2 runs' peak RSS, not a
/// measurement of each cache.
pub const ENV_ALLOWANCE_BYTES: u64 = 128 << 20;
/// The process's fixed part: scene files, episode datasets, the sound library, the validation set.
pub const BASE_ALLOWANCE_BYTES: u64 = 512 << 20;
/// Classes assumed for the classifier head while `model.num_classes` is still 0 (resolved from the
/// sound library when the run starts): the largest library, `both` (embedded 73 + real 127).
const UNRESOLVED_NUM_CLASSES: usize = 200;

/// The parts of a run's memory, in bytes (see the module docs for the formulas).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    pub rollout_bytes: u64,
    pub parameter_bytes: u64,
    pub activation_bytes: u64,
    pub env_bytes: u64,
}

impl MemoryEstimate {
    pub fn total_bytes(&self) -> u64 {
        self.rollout_bytes
            .saturating_add(self.parameter_bytes)
            .saturating_add(self.activation_bytes)
            .saturating_add(self.env_bytes)
    }

    /// The config fields that drive the largest part.
    pub fn dominant_fields(&self) -> &'static str {
        let parts = [
            (self.rollout_bytes, "run.num_envs × ppo.num_steps × env.depth"),
            (self.parameter_bytes, "model.hidden_size and model.*_channels"),
            (self.activation_bytes, "ppo.num_steps × run.num_envs / ppo.num_mini_batch"),
            (self.env_bytes, "run.num_envs"),
        ];
        parts.iter().max_by_key(|(bytes, _)| *bytes).map_or("run.num_envs", |(_, field)| field)
    }

    pub fn breakdown(&self) -> String {
        format!(
            "rollout {}, parameters and optimiser {}, activations {}, environments {}",
            format_bytes(self.rollout_bytes),
            format_bytes(self.parameter_bytes),
            format_bytes(self.activation_bytes),
            format_bytes(self.env_bytes)
        )
    }
}

/// `1.5 GiB`, `320 MiB`.
pub fn format_bytes(bytes: u64) -> String {
    let gib = bytes as f64 / f64::from(1u32 << 30);
    if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else {
        format!("{:.0} MiB", bytes as f64 / f64::from(1u32 << 20))
    }
}

/// Parameters and per-sample activations of one part of the network, as f64 (the sizes of an
/// absurd config overflow nothing this way).
#[derive(Default)]
struct Part {
    parameters: f64,
    activations: f64,
}

/// A conv encoder: three unpadded convolutions (im2col + matmul) and a Linear to `out`.
fn encoder(c_in: usize, (h, w): (usize, usize), channels: [usize; 3], geometry: [ConvGeometry; 3], out: usize) -> Part {
    let (mut h, mut w, mut c) = (h as f64, w as f64, c_in as f64);
    let mut part = Part::default();
    for (&c_out, g) in channels.iter().zip(geometry) {
        let (k, stride, c_out) = (g.kernel as f64, g.stride as f64, c_out as f64);
        h = ((h - k) / stride).floor().max(0.0) + 1.0;
        w = ((w - k) / stride).floor().max(0.0) + 1.0;
        part.parameters += c_out * c * k * k + c_out;
        part.activations += h * w * c * k * k + 2.0 * h * w * c_out;
        c = c_out;
    }
    let (flat, out) = (c * h * w, out as f64);
    part.parameters += flat * out + out;
    part.activations += 2.0 * out;
    part
}

/// Linear layers of the given widths, with their outputs before and after the activation.
fn mlp(widths: &[usize]) -> Part {
    let mut part = Part::default();
    for pair in widths.windows(2) {
        let (d_in, d_out) = (pair[0] as f64, pair[1] as f64);
        part.parameters += d_in * d_out + d_out;
        part.activations += 2.0 * d_out;
    }
    part
}

/// The estimate for `config` (see the module docs).
pub fn estimate(config: &TrainConfig) -> MemoryEstimate {
    let shapes = crate::model::input_shapes(config);
    let (n, t, h) = (f64::from(config.run.num_envs), config.ppo.num_steps as f64, config.model.hidden_size);
    let s = shapes.spectrogram_len() as f64;
    let m = &config.model;
    let (f, frames) = (shapes.spectrogram_freq_bins, shapes.spectrogram_frames);
    let audio = encoder(2, (f, frames), m.audio_channels, audio_convs(f, frames), h);
    let hf = h as f64;
    // The image inputs (depth, or AV-WaN's maps), their encoders and the GRU's input width.
    let (d, image, gru_inputs, actions) = match (m.backbone, crate::av_wan::waypoint_shapes(config)) {
        (Backbone::AvWan, Ok(w)) => {
            let (g, a) = (w.geometric_map_side, w.acoustic_map_side);
            // The rollout stores the full map; the CNN sees it pooled (`model.geometric_map_pool`).
            let p = g / m.geometric_map_pool.max(1);
            let gm = encoder(2, (p, p), m.map_channels, geometric_map_convs(p), h);
            let am = encoder(1, (a, a), m.map_channels, ACOUSTIC_MAP_CONVS, h);
            let maps = (w.geometric_map_len() / (m.geometric_map_pool.max(1).pow(2))
                + w.acoustic_map_len()
                + w.action_map_len()) as f64;
            let image =
                Part { parameters: gm.parameters + am.parameters, activations: gm.activations + am.activations };
            (maps, image, 3.0, crate::av_wan::NUM_WAYPOINTS)
        }
        _ => {
            let depth =
                encoder(1, (shapes.depth_height, shapes.depth_width), m.depth_channels, depth_convs(m.depth_cnn), h);
            (shapes.depth_len() as f64, depth, 2.0, 4)
        }
    };
    let gru = Part { parameters: 3.0 * hf * (gru_inputs * hf + hf) + 6.0 * hf, activations: 16.0 * hf };
    let heads = mlp(&[h, actions]);
    let critic = mlp(&[h, 1]);
    let classes = if m.num_classes == 0 { UNRESOLVED_NUM_CLASSES } else { m.num_classes };
    let classifier = if config.sa2.classifier { mlp(&classifier_widths(h, classes)) } else { Part::default() };
    let location = if config.sa2.location_predictor { mlp(&location_widths(h)) } else { Part::default() };
    let parts = [image, audio, gru, heads, critic, classifier, location];
    let parameters: f64 = parts.iter().map(|p| p.parameters).sum();
    let per_sample: f64 = d + s + parts.iter().map(|p| p.activations).sum::<f64>();
    let minibatch = t * n / config.ppo.num_mini_batch.max(1) as f64;
    let shards = config.ppo.update_shards as f64;
    let to_bytes = |values: f64| (values * F32_BYTES) as u64;
    MemoryEstimate {
        rollout_bytes: to_bytes((t + 1.0) * n * (d + s) + 10.0 * t * n + 2.0 * n * hf),
        parameter_bytes: to_bytes(parameters * (8.0 + shards)),
        activation_bytes: to_bytes(3.0 * per_sample * minibatch),
        env_bytes: BASE_ALLOWANCE_BYTES.saturating_add((n as u64).saturating_mul(ENV_ALLOWANCE_BYTES)),
    }
}

/// The machine's physical memory (`MemTotal` of `/proc/meminfo`), where it can be read. Not the
/// memory free right now: a run that fits the machine is not refused because other runs use
/// part of it, so that `--resume` does not depend on what else runs.
pub fn physical_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.trim_start_matches("MemTotal:").trim().trim_end_matches("kB").trim().parse().ok()?;
    kib.checked_mul(1024)
}

/// Refuses `config` (read from `file`) when its estimate exceeds `available_bytes`; `None`
/// (the machine's memory is unknown) accepts it. Call it before building the network or envs.
pub fn check_fits(
    config: &TrainConfig,
    file: &str,
    available_bytes: Option<u64>,
) -> Result<MemoryEstimate, ConfigError> {
    let estimate = estimate(config);
    match available_bytes {
        Some(available) if estimate.total_bytes() > available => Err(ConfigError::Memory {
            file: file.to_string(),
            field: estimate.dominant_fields(),
            needed: format_bytes(estimate.total_bytes()),
            breakdown: estimate.breakdown(),
            available: format_bytes(available),
        }),
        _ => Ok(estimate),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const GIB: u64 = 1 << 30;

    fn committed(name: &str) -> TrainConfig {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs").join(name);
        TrainConfig::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Every committed config fits an 8 GiB machine, with the v2 runs' estimate above their
    /// measured peak RSS (about 2.4 GB) but not far above.
    #[test]
    fn committed_configs_fit_an_8_gib_machine_and_the_v2_estimate_is_an_upper_bound() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let c = TrainConfig::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
                check_fits(&c, &path.display().to_string(), Some(8 * GIB)).unwrap_or_else(|e| panic!("{e}"));
                checked += 1;
            }
        }
        assert!(checked >= 10, "only {checked} configs in {}", dir.display());
        let v2 = estimate(&committed("sa2_av_nav_v2.toml")).total_bytes();
        assert!((2_400_000_000..4 * GIB).contains(&v2), "{}", format_bytes(v2));
    }

    #[test]
    fn a_config_too_big_for_the_machine_is_refused_naming_the_file_and_field() {
        let mut c = committed("av_nav_v2.toml");
        c.run.num_envs = 1024;
        c.ppo.num_mini_batch = 1;
        c.ppo.update_shards = 1;
        let e = check_fits(&c, "configs/huge.toml", Some(16 * GIB)).unwrap_err().to_string();
        assert!(e.contains("configs/huge.toml") && e.contains("run.num_envs") && e.contains("16.0 GiB"), "{e}");
        let mut c = committed("av_nav_v2.toml");
        c.model.hidden_size = 8192;
        let e = check_fits(&c, "wide.toml", Some(16 * GIB)).unwrap_err().to_string();
        assert!(e.contains("wide.toml") && e.contains("model.hidden_size"), "{e}");
        assert!(check_fits(&c, "wide.toml", None).is_ok(), "an unknown machine size accepts");
    }

    #[test]
    fn the_largest_config_the_limits_allow_is_estimated_without_overflow() {
        use crate::config::limits;
        let mut c = committed("av_nav_v2.toml");
        c.run.num_envs = limits::MAX_NUM_ENVS;
        c.ppo.num_steps = limits::MAX_NUM_STEPS;
        c.ppo.num_mini_batch = 1;
        c.model.hidden_size = limits::MAX_HIDDEN_SIZE;
        c.model.depth_channels = [limits::MAX_CHANNELS; 3];
        c.env.depth.width = limits::MAX_DEPTH_SIDE_PX;
        c.env.depth.height = limits::MAX_DEPTH_SIDE_PX;
        c.validate("max.toml").unwrap();
        let e = estimate(&c);
        assert!((1 << 50..u64::MAX).contains(&e.total_bytes()), "{}", e.breakdown());
        let message = check_fits(&c, "max.toml", Some(64 * GIB)).unwrap_err().to_string();
        assert!(message.contains("max.toml"), "{message}");
    }
}
