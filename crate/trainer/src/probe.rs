//! `sasavan-train probe`: is the signal a policy needs in a single observation? A supervised
//! probe, trained on the training split and scored on another split, predicts from one
//! binaural spectrogram (no memory, no depth) what an AudioGoal agent must know:
//!
//! - **on the goal**: is the agent on the goal node, where STOP succeeds, rather than one hop
//!   away? (The stop decision; scored on goal and one-hop poses only, balanced.)
//! - **direction**: the source's horizontal direction in the agent's frame (sin, cos of yaw).
//! - **distance**: the geodesic distance to the goal, as `ln(1 + d)`.
//!
//! The observations come from walks that follow the shortest path with random detours and
//! linger on the goal, so goal and near-goal poses are well represented. The probe's network is
//! the config's own audio CNN, freshly initialised, with one linear head. A probe that cannot
//! tell the goal from its neighbours says the stop decision needs memory (the level rising and
//! falling as the agent walks past) or finer cues, not just a better RL recipe.

use crate::config::TrainConfig;
use crate::data::Dataset;
use crate::error::TrainError;
use crate::layers::{new_linear, tensor2, tensor4, to_vec, LinearInit};
use crate::logging::Log;
use crate::model::input_shapes;
use crate::model::{AvNavNet, ConvEncoder};
use crate::optim::Adam;
use burn::module::Module;
use burn::nn::Linear;
use burn::tensor::activation::softplus;
use burn::tensor::{Device, Tensor};
use sasavan_sim::agent::Action;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder};
use sasavan_sim::rng::Pcg32;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One observation and what the probe should read from it.
#[derive(Clone, Debug)]
pub struct ProbeSample {
    pub spectrogram: Vec<f32>,
    pub on_goal: bool,
    pub hops: u32,
    /// `[sin yaw, cos yaw]` of the source in the agent's frame.
    pub yaw: [f32; 2],
}

/// Walks `episodes` episodes of `data` (from the first, in order) and keeps every pose's
/// observation: the shortest-path action with probability 0.7, else a random move or turn,
/// never STOP; on the goal the walk turns on the spot a few times before it goes on. Each walk
/// lasts twice the shortest path plus 8 steps.
pub fn collect_samples(
    data: &Dataset,
    env_config: &EnvConfig,
    episodes: u32,
    seed: u64,
) -> Result<Vec<ProbeSample>, String> {
    let config = EnvConfig { episode_order: EpisodeOrder::Sequential, ..env_config.clone() };
    let mut env =
        AudioGoalEnv::with_library(data.scenes.clone(), data.library.clone(), &data.episodes, config, &data.source)
            .map_err(|e| e.to_string())?;
    let grid = |env: &AudioGoalEnv| env.current_scene().grid_m();
    let mut rng = Pcg32::new(seed, 0x9b0e);
    let mut out = Vec::new();
    let count = episodes.min(data.episodes.len() as u32);
    for index in 0..count {
        let (mut obs, mut info) = env.reset_to(index);
        let length = 2 * env.current_episode().map_or(20, |e| e.episode.info.num_action) + 8;
        let mut turns_on_goal = 0;
        for _ in 0..length {
            let on_goal = info.distance_to_goal_m < env_config.success_distance_m;
            let hops = (info.distance_to_goal_m / grid(&env)).round().max(0.0) as u32;
            out.push(ProbeSample {
                spectrogram: obs.spectrogram.data.to_vec(),
                on_goal,
                hops,
                yaw: [info.location_target[0], info.location_target[1]],
            });
            let action = if on_goal && turns_on_goal < 3 {
                turns_on_goal += 1;
                Action::TurnLeft
            } else if rng.below(10) < 7 && info.shortest_path_action != Action::Stop {
                info.shortest_path_action
            } else {
                [Action::MoveForward, Action::TurnLeft, Action::TurnRight][rng.below(3) as usize]
            };
            if !on_goal {
                turns_on_goal = 0;
            }
            let r = env.step(action);
            if r.terminated || r.truncated {
                break;
            }
            (obs, info) = (r.observation, r.info);
        }
    }
    Ok(out)
}

/// The probe: the audio CNN and a linear head of 4 outputs (on-goal logit, sin yaw, cos yaw,
/// ln(1 + distance in hops)).
#[derive(Module, Debug)]
pub struct ProbeNet {
    pub audio: ConvEncoder,
    pub head: Linear,
}

impl ProbeNet {
    pub fn new(config: &TrainConfig, seed: u64, device: &Device) -> Result<ProbeNet, String> {
        let net = AvNavNet::new(&config.model, input_shapes(config), false, false, seed, device)
            .map_err(|e| e.to_string())?;
        let h = config.model.hidden_size;
        let head = new_linear(&mut Pcg32::new(seed, 0x9b0f), h, 4, LinearInit::PytorchDefault, device);
        Ok(ProbeNet { audio: net.audio_encoder, head })
    }

    fn forward(&self, spectrograms: Tensor<4>) -> Tensor<2> {
        self.head.forward(self.audio.forward(spectrograms))
    }
}

/// How well the probe reads each quantity on held-out observations, with the chance level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeReport {
    pub train_samples: usize,
    pub eval_samples: usize,
    /// Balanced accuracy of "on the goal" over goal and one-hop poses (chance 0.5).
    pub on_goal_balanced_accuracy: f32,
    /// Area under the ROC curve of the on-goal logit over the same poses (chance 0.5).
    pub on_goal_auc: f32,
    pub goal_poses: usize,
    pub one_hop_poses: usize,
    /// Mean absolute error of the predicted yaw, degrees, off the goal (chance 90°).
    pub direction_error_deg: f32,
    /// Pearson correlation of predicted and true ln(1 + hops) (chance 0).
    pub distance_correlation: f32,
    pub epochs: u32,
}

fn batch_tensor(samples: &[&ProbeSample], shape: [usize; 3], device: &Device) -> Tensor<4> {
    let data: Vec<f32> = samples.iter().flat_map(|s| s.spectrogram.iter().copied()).collect();
    tensor4(data, [samples.len(), shape[0], shape[1], shape[2]], device)
}

/// The probe's input shape `[freq bins, frames, 2]` for `config`.
pub fn spectrogram_shape(config: &TrainConfig) -> [usize; 3] {
    let shapes = input_shapes(config);
    [shapes.spectrogram_freq_bins, shapes.spectrogram_frames, 2]
}

/// Trains the probe on `train` for `epochs` epochs (minibatches of 128, Adam 1e-3) and returns
/// its inference copy; `on_batch(done, total)` is called after each minibatch (progress bars).
pub fn train_probe(
    config: &TrainConfig,
    train: &[ProbeSample],
    epochs: u32,
    seed: u64,
    mut on_batch: impl FnMut(usize, usize),
) -> Result<ProbeNet, String> {
    let device = Device::flex().autodiff();
    let shape = spectrogram_shape(config);
    let mut net = ProbeNet::new(config, seed, &device)?;
    let mut adam = Adam::new(1e-8);
    let mut rng = Pcg32::new(seed, 0x9b10);
    // Goal poses are rare: weight the on-goal loss so both classes count equally.
    let positives = train.iter().filter(|s| s.on_goal).count().max(1) as f32;
    let pos_weight = (train.len() as f32 - positives) / positives;
    let batch = 128;
    let total = train.len().div_ceil(batch) * epochs as usize;
    let mut done = 0;
    for _ in 0..epochs {
        let order = crate::ppo::permutation(train.len(), &mut rng);
        for chunk in order.chunks(batch) {
            let samples: Vec<&ProbeSample> = chunk.iter().map(|&i| &train[i]).collect();
            let b = samples.len();
            let out = net.forward(batch_tensor(&samples, shape, &device));
            let label: Vec<f32> = samples.iter().map(|s| f32::from(u8::from(s.on_goal))).collect();
            let weight: Vec<f32> = samples.iter().map(|s| if s.on_goal { pos_weight } else { 1.0 }).collect();
            let yaw: Vec<f32> = samples.iter().flat_map(|s| s.yaw).collect();
            let dist: Vec<f32> = samples.iter().map(|s| (1.0 + s.hops as f32).ln()).collect();
            let off_goal: Vec<f32> = samples.iter().map(|s| f32::from(u8::from(!s.on_goal))).collect();
            let logit = out.clone().narrow(1, 0, 1);
            let y = tensor2(label, [b, 1], &device);
            // BCE with logits: softplus(z) − y·z.
            let bce = (softplus(logit.clone(), 1.0) - y * logit) * tensor2(weight, [b, 1], &device);
            let yaw_err = (out.clone().narrow(1, 1, 2) - tensor2(yaw, [b, 2], &device)).square().sum_dim(1)
                * tensor2(off_goal, [b, 1], &device);
            let dist_err = (out.narrow(1, 3, 1) - tensor2(dist, [b, 1], &device)).square();
            let loss = bce.mean() + yaw_err.mean() + dist_err.mean();
            let grads = loss.backward();
            (net, _) = adam.step(net, &grads, 1e-3, 1.0);
            done += 1;
            on_batch(done, total);
        }
    }
    Ok(net.valid())
}

/// The probe's 4 outputs for each sample (on-goal logit, sin yaw, cos yaw, ln(1 + hops)), in
/// batches of 256 on the inference device.
pub fn predict(net: &ProbeNet, config: &TrainConfig, samples: &[ProbeSample]) -> Vec<[f32; 4]> {
    let shape = spectrogram_shape(config);
    let eval_device = Device::flex();
    let mut outputs: Vec<[f32; 4]> = Vec::with_capacity(samples.len());
    for chunk in samples.chunks(256) {
        let samples: Vec<&ProbeSample> = chunk.iter().collect();
        outputs.extend(predict_batch(net, &batch_tensor(&samples, shape, &eval_device)));
    }
    outputs
}

/// The probe's 4 outputs for a batch `[B, freq, frames, 2]` of spectrograms.
pub fn predict_batch(net: &ProbeNet, spectrograms: &Tensor<4>) -> Vec<[f32; 4]> {
    let out = to_vec(net.forward(spectrograms.clone()));
    out.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
}

/// Trains the probe on `train` for `epochs` epochs (minibatches of 128, Adam 1e-3) and scores
/// it on `eval`.
pub fn train_and_score(
    config: &TrainConfig,
    train: &[ProbeSample],
    eval: &[ProbeSample],
    epochs: u32,
    seed: u64,
) -> Result<ProbeReport, String> {
    let net = train_probe(config, train, epochs, seed, |_, _| {})?;
    let outputs = predict(&net, config, eval);
    Ok(score(eval, &outputs, train.len(), epochs))
}

/// Scores the probe's `outputs` (one per `eval` sample, as [`predict`] returns them).
pub fn score(eval: &[ProbeSample], outputs: &[[f32; 4]], train_samples: usize, epochs: u32) -> ProbeReport {
    let near: Vec<(bool, f32)> =
        eval.iter().zip(outputs).filter(|(s, _)| s.hops <= 1).map(|(s, o)| (s.on_goal, o[0])).collect();
    let goal_poses = near.iter().filter(|(g, _)| *g).count();
    let one_hop_poses = near.len() - goal_poses;
    let rate = |want: bool, hit: fn(f32) -> bool| {
        let of: Vec<f32> = near.iter().filter(|(g, _)| *g == want).map(|(_, z)| *z).collect();
        of.iter().filter(|&&z| hit(z)).count() as f32 / of.len().max(1) as f32
    };
    let balanced = 0.5 * (rate(true, |z| z > 0.0) + rate(false, |z| z <= 0.0));
    let auc = auc(&near);
    let errors: Vec<f32> = eval
        .iter()
        .zip(outputs)
        .filter(|(s, _)| !s.on_goal)
        .map(|(s, o)| {
            let d = o[1].atan2(o[2]) - s.yaw[0].atan2(s.yaw[1]);
            let d = d.sin().atan2(d.cos());
            d.abs().to_degrees()
        })
        .collect();
    let direction_error_deg = errors.iter().sum::<f32>() / errors.len().max(1) as f32;
    let pairs: Vec<(f64, f64)> =
        eval.iter().zip(outputs).map(|(s, o)| (f64::from(o[3]), f64::from((1.0 + s.hops as f32).ln()))).collect();
    ProbeReport {
        train_samples,
        eval_samples: eval.len(),
        on_goal_balanced_accuracy: balanced,
        on_goal_auc: auc,
        goal_poses,
        one_hop_poses,
        direction_error_deg,
        distance_correlation: pearson(&pairs) as f32,
        epochs,
    }
}

/// ROC AUC of scores for positives vs negatives (ties count half); 0.5 with a class missing.
pub fn auc(scored: &[(bool, f32)]) -> f32 {
    let pos: Vec<f32> = scored.iter().filter(|(p, _)| *p).map(|(_, s)| *s).collect();
    let neg: Vec<f32> = scored.iter().filter(|(p, _)| !*p).map(|(_, s)| *s).collect();
    if pos.is_empty() || neg.is_empty() {
        return 0.5;
    }
    let mut wins = 0.0f64;
    for &p in &pos {
        for &n in &neg {
            wins += if p > n {
                1.0
            } else if p == n {
                0.5
            } else {
                0.0
            };
        }
    }
    (wins / (pos.len() * neg.len()) as f64) as f32
}

fn pearson(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len().max(1) as f64;
    let (mx, my) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in pairs {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

/// What `sasavan-train probe` measures: the config, how many episodes of each split to walk,
/// the split scored (default: the config's `data.val_split`; test splits never choose anything),
/// epochs and seed.
#[derive(Clone, Debug)]
pub struct ProbeRequest {
    pub config: PathBuf,
    pub train_episodes: u32,
    pub eval_episodes: u32,
    pub eval_split: Option<String>,
    pub epochs: u32,
    pub seed: u64,
}

/// Walks both splits, trains the probe and scores it; progress goes to `log`.
pub fn run(request: &ProbeRequest, log: &dyn Log) -> Result<ProbeReport, TrainError> {
    let mut cfg = TrainConfig::from_file(&request.config)?;
    crate::train::resolve_num_classes(&mut cfg, &request.config.display().to_string())?;
    // A measured HRTF (`[env.audio.acoustics.hrtf] model = "measured"`) names its data, which
    // `sasavan sounds fetch` put into the sound cache.
    sasavan_sound_pack::attach_hrtf(&mut cfg.env.audio.acoustics, &sasavan_sound_pack::cache_dir(None))
        .map_err(|e| TrainError::Probe(format!("{}: env.audio.acoustics.hrtf: {e}", request.config.display())))?;
    let eval_split = request.eval_split.clone().unwrap_or_else(|| cfg.data.val_split.clone());
    let started = std::time::Instant::now();
    let train = crate::data::load_split(&cfg.data, &cfg.data.train_split, cfg.run.seed)?;
    let eval = crate::data::load_split(&cfg.data, &eval_split, cfg.run.seed.wrapping_add(1))?;
    let seed = request.seed;
    let train_samples = collect_samples(&train, &cfg.env, request.train_episodes, seed).map_err(TrainError::Probe)?;
    let eval_samples = collect_samples(&eval, &cfg.env, request.eval_episodes, seed ^ 1).map_err(TrainError::Probe)?;
    log.line(&format!(
        "probe: {} training and {} {eval_split} observations walked in {:.0} s; training {} epochs ...",
        train_samples.len(),
        eval_samples.len(),
        started.elapsed().as_secs_f64(),
        request.epochs
    ));
    let report =
        train_and_score(&cfg, &train_samples, &eval_samples, request.epochs, seed).map_err(TrainError::Probe)?;
    log.line(&format!(
        "  on the goal vs one hop away: balanced accuracy {:.3}, AUC {:.3} ({} goal, {} one-hop poses); direction \
         error {:.1}°; distance correlation {:.3} ({:.0} s in all)",
        report.on_goal_balanced_accuracy,
        report.on_goal_auc,
        report.goal_poses,
        report.one_hop_poses,
        report.direction_error_deg,
        report.distance_correlation,
        started.elapsed().as_secs_f64()
    ));
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auc_is_one_for_a_perfect_ranking_and_a_half_for_a_constant() {
        assert_eq!(auc(&[(true, 2.0), (false, 1.0), (true, 3.0), (false, 0.0)]), 1.0);
        assert_eq!(auc(&[(true, 1.0), (false, 1.0)]), 0.5);
        assert_eq!(auc(&[(false, 1.0), (true, 0.0)]), 0.0);
    }

    /// On a generated scene the walks visit the goal and its neighbours, and every sample has
    /// a spectrogram of the network's shape and a unit yaw vector off the goal.
    #[test]
    fn probe_walks_visit_the_goal_and_its_neighbours() {
        let text = include_str!("../../../configs/smoke.toml");
        let config = TrainConfig::from_toml_str(text, "configs/smoke.toml").unwrap();
        let data = crate::data::load_split(&config.data, &config.data.train_split, 0).unwrap();
        let samples = collect_samples(&data, &config.env, 6, 1).unwrap();
        assert!(samples.iter().any(|s| s.on_goal), "no goal pose");
        assert!(samples.iter().any(|s| s.hops == 1), "no one-hop pose");
        let shape = input_shapes(&config);
        for s in &samples {
            assert_eq!(s.spectrogram.len(), shape.spectrogram_len());
            if !s.on_goal {
                let n = s.yaw[0] * s.yaw[0] + s.yaw[1] * s.yaw[1];
                assert!((n - 1.0).abs() < 1e-4, "{:?}", s.yaw);
            }
        }
    }
}
