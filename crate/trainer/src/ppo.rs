//! Recurrent PPO as in the reference (spec §5): a T × N rollout buffer, GAE, advantage
//! normalisation, the clipped surrogate and clipped value losses, entropy bonus, and the SA²
//! auxiliary losses — all from one forward pass over whole env sequences, minimised by one Adam
//! step per minibatch with a global gradient clip. A minibatch's envs may be split into shards
//! (`ppo.update_shards`) whose passes run in parallel and whose weighted gradients add up to the
//! minibatch's.

use crate::av_wan::{AvWanNet, WaypointPatches, WaypointShapes};
use crate::config::TrainConfig;
use crate::layers::{tensor2, tensor4, to_vec};
use crate::model::{AvNavNet, FusedGru, InputShapes, ObservationPatches, PolicyForward};
use crate::optim::Adam;
use crate::sa2::{self, AudioClassifier, LocationPredictor};
use burn::module::Module;
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Int, Tensor, TensorData};
use rayon::prelude::*;
use sasavan_sim::rng::Pcg32;
use serde::{Deserialize, Serialize};

/// One rollout, step-major (`index = t · N + n`).
pub struct RolloutStorage {
    pub steps: usize,
    pub envs: usize,
    pub shapes: InputShapes,
    pub hidden_size: usize,
    pub depth: Vec<f32>,
    pub spectrogram: Vec<f32>,
    /// Multiplies the recurrent state before step t (0 at an episode's first step).
    pub masks: Vec<f32>,
    /// The mask for the step after the rollout (from the last step's done flags).
    pub next_masks: Vec<f32>,
    pub actions: Vec<u32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub rewards: Vec<f32>,
    /// Classifier target of step t's observation; −1 when the sound is not a training class.
    pub class_ids: Vec<i32>,
    /// Location-predictor target of step t's observation, `[T·N, 3]`.
    pub location_targets: Vec<f32>,
    /// Recurrent state before step 0 (unmasked), `[N, H]`.
    pub h0: Vec<f32>,
    pub returns: Vec<f32>,
    /// AV-WaN's observations (empty for AV-Nav, whose `depth` is then the one image input).
    pub maps: Option<MapRollout>,
}

/// AV-WaN's map observations of a rollout, step-major as the rest of [`RolloutStorage`].
pub struct MapRollout {
    /// The observations' sizes (the full geometric map's side included).
    pub shapes: WaypointShapes,
    /// `model.geometric_map_pool` (k): [`Self::geometric_maps`] holds the maps pooled.
    pub geometric_map_pool: usize,
    /// `[T·N, S/k, S/k, 2]`: the maps as the geometric-map CNN takes them
    /// ([`crate::av_wan::max_pool_maps`]), pooled once when stored, so that the update's
    /// minibatches (rebuilt every epoch) gather and keep a k²-th of the full maps.
    pub geometric_maps: Vec<f32>,
    /// `[T·N, 20, 20, 1]`.
    pub acoustic_maps: Vec<f32>,
    /// `[T·N, 81]`: the waypoints the step could choose.
    pub action_maps: Vec<f32>,
}

impl MapRollout {
    fn pooled_len(shapes: &WaypointShapes, pool: usize) -> usize {
        shapes.geometric_map_len() / (pool * pool)
    }

    /// Values of one stored (pooled) geometric map.
    pub fn stored_geometric_map_len(&self) -> usize {
        Self::pooled_len(&self.shapes, self.geometric_map_pool)
    }

    /// Stores sample `i`'s full geometric map `[S, S, 2]`, pooled.
    pub fn store_geometric_map(&mut self, i: usize, full: &[f32]) {
        let len = self.stored_geometric_map_len();
        let slot = &mut self.geometric_maps[i * len..(i + 1) * len];
        if self.geometric_map_pool <= 1 {
            slot.copy_from_slice(full);
        } else {
            let pooled = crate::av_wan::max_pool_maps(
                full,
                self.shapes.geometric_map_side,
                crate::av_wan::GEOMETRIC_MAP_CHANNELS,
                self.geometric_map_pool,
            );
            slot.copy_from_slice(&pooled);
        }
    }
}

impl RolloutStorage {
    pub fn new(steps: usize, envs: usize, shapes: InputShapes, hidden_size: usize) -> Self {
        let n = steps * envs;
        RolloutStorage {
            steps,
            envs,
            shapes,
            hidden_size,
            depth: vec![0.0; n * shapes.depth_len()],
            spectrogram: vec![0.0; n * shapes.spectrogram_len()],
            masks: vec![0.0; n],
            next_masks: vec![0.0; envs],
            actions: vec![0; n],
            log_probs: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            class_ids: vec![-1; n],
            location_targets: vec![0.0; n * 3],
            h0: vec![0.0; envs * hidden_size],
            returns: vec![0.0; n],
            maps: None,
        }
    }

    /// AV-WaN's rollout: the spectrograms here, no depth, and the maps in [`Self::maps`], the
    /// geometric ones pooled by `geometric_map_pool` (≥ 1, dividing the map's side).
    pub fn with_maps(
        steps: usize,
        envs: usize,
        shapes: WaypointShapes,
        geometric_map_pool: usize,
        hidden_size: usize,
    ) -> Self {
        let n = steps * envs;
        let primitive = InputShapes {
            depth_height: 0,
            depth_width: 0,
            spectrogram_freq_bins: shapes.spectrogram_freq_bins,
            spectrogram_frames: shapes.spectrogram_frames,
        };
        RolloutStorage {
            maps: Some(MapRollout {
                shapes,
                geometric_map_pool,
                geometric_maps: vec![0.0; n * MapRollout::pooled_len(&shapes, geometric_map_pool)],
                acoustic_maps: vec![0.0; n * shapes.acoustic_map_len()],
                action_maps: vec![0.0; n * shapes.action_map_len()],
            }),
            ..Self::new(steps, envs, primitive, hidden_size)
        }
    }

    /// GAE(γ, λ) returns with the not-done masks; `next_value` bootstraps the last step.
    pub fn compute_returns(&mut self, next_value: &[f32], gamma: f32, gae_lambda: f32) {
        let (t_len, n) = (self.steps, self.envs);
        for (e, &bootstrap) in next_value.iter().enumerate().take(n) {
            let mut gae = 0.0f32;
            for t in (0..t_len).rev() {
                let i = t * n + e;
                let (v_next, m_next) = if t + 1 == t_len {
                    (bootstrap, self.next_masks[e])
                } else {
                    (self.values[i + n], self.masks[i + n])
                };
                let delta = self.rewards[i] + gamma * v_next * m_next - self.values[i];
                gae = delta + gamma * gae_lambda * m_next * gae;
                self.returns[i] = gae + self.values[i];
            }
        }
    }

    /// Advantages `returns − values`, normalised to zero mean and unit (unbiased) std + 1e-5.
    pub fn normalized_advantages(&self) -> Vec<f32> {
        let adv: Vec<f64> = self.returns.iter().zip(&self.values).map(|(r, v)| f64::from(r - v)).collect();
        let n = adv.len() as f64;
        let mean = adv.iter().sum::<f64>() / n;
        let var = adv.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / (n - 1.0).max(1.0);
        let std = var.sqrt();
        adv.iter().map(|a| ((a - mean) / (std + 1e-5)) as f32).collect()
    }
}

/// Log-softmax of one logits row, and a sample from it (f64 CDF over `u ∈ [0, 1)`).
pub fn sample_categorical(logits: &[f32], rng: &mut Pcg32) -> (u32, f32) {
    let log_p = log_softmax_row(logits);
    let u = f64::from(rng.next_u32()) / 4_294_967_296.0;
    let mut cdf = 0.0f64;
    let mut action = log_p.len() - 1;
    for (a, lp) in log_p.iter().enumerate() {
        cdf += f64::from(*lp).exp();
        if u < cdf {
            action = a;
            break;
        }
    }
    (action as u32, log_p[action])
}

pub fn log_softmax_row(logits: &[f32]) -> Vec<f32> {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f64 = logits.iter().map(|&l| f64::from(l - max).exp()).sum();
    let log_sum = sum.ln() as f32 + max;
    logits.iter().map(|&l| l - log_sum).collect()
}

/// Losses and schedule values of one update (means over its minibatch steps).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    pub value_loss: f32,
    pub action_loss: f32,
    pub entropy: f32,
    pub classifier_loss: f32,
    pub location_loss: f32,
    pub grad_norm: f32,
    pub lr: f64,
    pub clip_param: f32,
    pub grl_lambda: f32,
    /// The share of samples whose probability ratio left [1 − clip, 1 + clip] (PPO only): how
    /// hard the clip binds. Absent (0) in metrics written before it was logged.
    #[serde(default)]
    pub clip_fraction: f32,
    /// The approximate KL divergence of the updated policy from the rollout's,
    /// mean((r − 1) − ln r) over the sampled actions (PPO only): how far an update moves it.
    #[serde(default)]
    pub approx_kl: f32,
}

/// Where an update's time went (seconds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateTimes {
    pub batch_s: f64,
    pub forward_s: f64,
    pub backward_s: f64,
    pub optimizer_s: f64,
}

/// The learning rate and clip range of update `u` (0-based) of `num_updates` (spec §5: the
/// LambdaLR is stepped before the update, the clip decay after).
pub fn schedules(config: &TrainConfig, update: u64) -> (f64, f32) {
    let n = config.run.num_updates as f64;
    let p = &config.ppo;
    let lr = if p.use_linear_lr_decay { p.lr * (1.0 - (update as f64 + 1.0) / n) } else { p.lr };
    let clip = if p.use_linear_clip_decay { p.clip_param * (1.0 - update as f32 / n as f32) } else { p.clip_param };
    (lr.max(0.0), clip)
}

fn gather_envs(data: &[f32], per_sample: usize, steps: usize, envs: usize, pick: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(steps * pick.len() * per_sample);
    for t in 0..steps {
        for &e in pick {
            let i = (t * envs + e) * per_sample;
            out.extend_from_slice(&data[i..i + per_sample]);
        }
    }
    out
}

/// What PPO needs of a recurrent actor-critic: its observations' patches from a rollout, a
/// forward pass over whole env sequences, and its SA² heads. AV-Nav and AV-WaN share every loss,
/// the sharding and the optimiser step through it.
pub trait PpoPolicy: Module + Sync {
    /// The observations of a minibatch as the encoders' first-convolution patches.
    type Patches: Clone + Send + Sync;
    /// The patches of envs `pick` of `storage`, step-major (`t · |pick| + k`).
    fn rollout_patches(&self, storage: &RolloutStorage, pick: &[usize], device: &Device) -> Self::Patches;
    /// The encoders and the GRU's input projection of a segment: everything before the GRU.
    fn encode_sequence(&self, patches: Self::Patches) -> EncodedSequence;
    /// The GRU whose recurrent part the update runs written out ([`crate::gru`]).
    fn gru(&self) -> &FusedGru;
    /// The parameter path of [`PpoPolicy::gru`] (`gru`), for its gradients.
    fn gru_path(&self) -> &'static str {
        "gru"
    }
    /// Actor and critic on the GRU's states `features` `[T·N, H]`.
    fn heads_of(&self, features: Tensor<2>, encoded: &EncodedSequence) -> PolicyForward;
    fn classifier(&self) -> Option<&AudioClassifier>;
    fn location_predictor(&self) -> Option<&LocationPredictor>;
}

/// What [`PpoPolicy::encode_sequence`] gives: `[T·N, …]`, step-major.
pub struct EncodedSequence {
    /// The audio encoder's output (the SA² classifier's input).
    pub audio_embedding: Tensor<2>,
    /// The GRU's input projection `[T·N, 3H]`, bias included.
    pub x_proj: Tensor<2>,
    /// AV-WaN's waypoint mask `[T·N, 81]`; `None` for AV-Nav.
    pub action_map: Option<Tensor<2>>,
}

impl PpoPolicy for AvNavNet {
    type Patches = ObservationPatches;
    fn rollout_patches(&self, s: &RolloutStorage, pick: &[usize], device: &Device) -> ObservationPatches {
        let (t, n) = (s.steps, s.envs);
        let b = t * pick.len();
        let sh = s.shapes;
        let g = |data: &[f32], per: usize| gather_envs(data, per, t, n, pick);
        self.observation_patches(
            tensor4(g(&s.depth, sh.depth_len()), [b, sh.depth_height, sh.depth_width, 1], device),
            tensor4(
                g(&s.spectrogram, sh.spectrogram_len()),
                [b, sh.spectrogram_freq_bins, sh.spectrogram_frames, 2],
                device,
            ),
        )
    }
    fn encode_sequence(&self, patches: ObservationPatches) -> EncodedSequence {
        let (audio_embedding, x_proj) = self.encode(patches);
        EncodedSequence { audio_embedding, x_proj, action_map: None }
    }
    fn gru(&self) -> &FusedGru {
        &self.gru
    }
    fn heads_of(&self, features: Tensor<2>, encoded: &EncodedSequence) -> PolicyForward {
        self.heads(features, encoded.audio_embedding.clone())
    }
    fn classifier(&self) -> Option<&AudioClassifier> {
        self.classifier.as_ref()
    }
    fn location_predictor(&self) -> Option<&LocationPredictor> {
        self.location_predictor.as_ref()
    }
}

impl PpoPolicy for AvWanNet {
    type Patches = WaypointPatches;
    /// Panics if `s` holds no maps (a rollout not made by [`RolloutStorage::with_maps`]) or
    /// maps pooled otherwise than this network pools them: a bug.
    fn rollout_patches(&self, s: &RolloutStorage, pick: &[usize], device: &Device) -> WaypointPatches {
        let (t, n) = (s.steps, s.envs);
        let b = t * pick.len();
        let maps = s.maps.as_ref().expect("an AV-WaN rollout holds maps");
        assert_eq!(maps.geometric_map_pool, self.geometric_map_pool, "the rollout's maps are pooled as the network's");
        let sh = maps.shapes;
        let g = |data: &[f32], per: usize| gather_envs(data, per, t, n, pick);
        let (gs, a) = (self.geometric_map_encoder_side(), sh.acoustic_map_side);
        self.pooled_observation_patches(
            tensor4(
                g(&s.spectrogram, sh.spectrogram_len()),
                [b, sh.spectrogram_freq_bins, sh.spectrogram_frames, 2],
                device,
            ),
            tensor4(g(&maps.geometric_maps, maps.stored_geometric_map_len()), [b, gs, gs, 2], device),
            tensor4(g(&maps.acoustic_maps, sh.acoustic_map_len()), [b, a, a, 1], device),
            tensor2(g(&maps.action_maps, sh.action_map_len()), [b, sh.action_map_len()], device),
        )
    }
    fn encode_sequence(&self, patches: WaypointPatches) -> EncodedSequence {
        let action_map = patches.action_map.clone();
        let (audio_embedding, x_proj) = self.encode(patches);
        EncodedSequence { audio_embedding, x_proj, action_map: Some(action_map) }
    }
    fn gru(&self) -> &FusedGru {
        &self.gru
    }
    fn heads_of(&self, features: Tensor<2>, encoded: &EncodedSequence) -> PolicyForward {
        let action_map = encoded.action_map.clone().expect("an AV-WaN segment has its action maps");
        self.heads(features, encoded.audio_embedding.clone(), action_map)
    }
    fn classifier(&self) -> Option<&AudioClassifier> {
        self.classifier.as_ref()
    }
    fn location_predictor(&self) -> Option<&LocationPredictor> {
        self.location_predictor.as_ref()
    }
}

/// Tensors of one minibatch (a subset of the envs, whole sequences).
struct MiniBatch<P> {
    envs: usize,
    /// The observations as the encoders' first-convolution patches (weight-independent, so one
    /// minibatch's serve every epoch).
    patches: P,
    /// `[N, H]` and `[T·N]`, as plain values: the GRU's written-out forward ([`crate::gru`])
    /// reads them.
    h0: Vec<f32>,
    masks: Vec<f32>,
    actions: Tensor<2, Int>,
    old_log_probs: Tensor<2>,
    old_values: Tensor<2>,
    returns: Tensor<2>,
    advantages: Tensor<2>,
    class_one_hot: Option<(Tensor<2>, usize)>,
    location_targets: Tensor<2>,
}

fn minibatch<M: PpoPolicy>(
    model: &M,
    s: &RolloutStorage,
    advantages: &[f32],
    pick: &[usize],
    num_classes: usize,
    device: &Device,
) -> MiniBatch<M::Patches> {
    let (t, n) = (s.steps, s.envs);
    let b = t * pick.len();
    let g = |data: &[f32], per: usize| gather_envs(data, per, t, n, pick);
    let mut h0 = Vec::with_capacity(pick.len() * s.hidden_size);
    for &e in pick {
        h0.extend_from_slice(&s.h0[e * s.hidden_size..(e + 1) * s.hidden_size]);
    }
    let actions: Vec<i64> = {
        let a: Vec<f32> = g(&s.actions.iter().map(|&a| a as f32).collect::<Vec<_>>(), 1);
        a.iter().map(|&x| x as i64).collect()
    };
    let class_ids: Vec<f32> = g(&s.class_ids.iter().map(|&c| c as f32).collect::<Vec<_>>(), 1);
    let valid = class_ids.iter().filter(|&&c| c >= 0.0 && (c as usize) < num_classes).count();
    let class_one_hot = (valid > 0).then(|| {
        let mut one_hot = vec![0.0f32; b * num_classes];
        for (i, &c) in class_ids.iter().enumerate() {
            if c >= 0.0 && (c as usize) < num_classes {
                one_hot[i * num_classes + c as usize] = 1.0;
            }
        }
        (tensor2(one_hot, [b, num_classes], device), valid)
    });
    MiniBatch {
        envs: pick.len(),
        patches: model.rollout_patches(s, pick, device),
        h0,
        masks: g(&s.masks, 1),
        actions: Tensor::from_data(TensorData::new(actions, [b, 1]), device),
        old_log_probs: tensor2(g(&s.log_probs, 1), [b, 1], device),
        old_values: tensor2(g(&s.values, 1), [b, 1], device),
        returns: tensor2(g(&s.returns, 1), [b, 1], device),
        advantages: tensor2(g(advantages, 1), [b, 1], device),
        class_one_hot,
        location_targets: tensor2(g(&s.location_targets, 3), [b, 3], device),
    }
}

fn scalar(t: &Tensor<1>) -> f32 {
    t.clone().inner().into_scalar::<f32>()
}

/// What an update's actor minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// PPO's clipped surrogate minus the entropy bonus, on the sampled actions.
    Ppo,
    /// The cross-entropy of the actions in `storage.actions`, an expert's labels rather than
    /// the actions taken ([`crate::config::ImitationConfig`], a diagnostic). The critic's
    /// loss and the SA² heads' are PPO's.
    Imitation,
}

/// One PPO update (`ppo_epoch` × `num_mini_batch` Adam steps) on a filled rollout whose returns
/// are computed. `update` is the 0-based update index (for the schedules). `rng` permutes the
/// envs into minibatches when there is more than one. `objective` picks the actor's loss: PPO's,
/// or an imitation diagnostic's.
#[allow(clippy::too_many_arguments)]
pub fn ppo_update<M: PpoPolicy>(
    mut model: M,
    adam: &mut Adam,
    storage: &RolloutStorage,
    config: &TrainConfig,
    update: u64,
    rng: &mut Pcg32,
    device: &Device,
    objective: Objective,
) -> (M, UpdateStats, UpdateTimes) {
    let mut times = UpdateTimes::default();
    let clock = std::time::Instant::now();
    let (lr, clip) = schedules(config, update);
    let progress = update as f64 / config.run.num_updates as f64;
    let grl = sa2::grl_lambda(&config.sa2, progress) as f32;
    let p = &config.ppo;
    let advantages = storage.normalized_advantages();
    let num_classes = config.model.num_classes;
    let m = p.num_mini_batch;
    let per_batch = storage.envs / m;
    let mut stats = UpdateStats { lr, clip_param: clip, grl_lambda: grl, ..UpdateStats::default() };
    let shards_of = |model: &M, envs: &[usize]| -> Vec<MiniBatch<M::Patches>> {
        shard_envs(envs, p.update_shards)
            .into_iter()
            .map(|pick| minibatch(model, storage, &advantages, pick, num_classes, device))
            .collect()
    };
    // With one minibatch of all envs the batch never changes: build its tensors once.
    let single = (m == 1).then(|| shards_of(&model, &(0..storage.envs).collect::<Vec<_>>()));
    times.batch_s += clock.elapsed().as_secs_f64();
    let mut count = 0.0f32;
    for _ in 0..p.ppo_epoch {
        let order: Vec<usize> = if m == 1 { (0..storage.envs).collect() } else { permutation(storage.envs, rng) };
        for k in 0..m {
            let owned;
            let clock = std::time::Instant::now();
            let shards = match &single {
                Some(shards) => shards,
                None => {
                    owned = shards_of(&model, &order[k * per_batch..(k + 1) * per_batch]);
                    &owned
                }
            };
            times.batch_s += clock.elapsed().as_secs_f64();
            let batch = Batch {
                envs: shards.iter().map(|mb| mb.envs).sum(),
                valid_classes: shards.iter().filter_map(|mb| mb.class_one_hot.as_ref().map(|(_, v)| *v)).sum(),
                steps: storage.steps,
                clip,
                grl,
                objective,
            };
            let clock = std::time::Instant::now();
            // Each further shard differentiates its own copy of the parameters, so the shards'
            // autodiff graphs share no node and their backward passes run in parallel. They run
            // as jobs of the one rayon pool that also runs the matmuls.
            let passes: Vec<ShardPass> = shards
                .par_iter()
                .enumerate()
                .map(|(i, mb)| {
                    let copy;
                    let own = if i == 0 {
                        &model
                    } else {
                        copy = crate::optim::map_parameters(model.clone(), |_, _, values| Some(values));
                        &copy
                    };
                    shard_pass(own, mb, &batch, config, GruBackward::WrittenOut)
                })
                .collect();
            let wall = clock.elapsed().as_secs_f64();
            let forward = passes.iter().map(|s| s.forward_s).fold(0.0, f64::max);
            times.forward_s += forward;
            times.backward_s += wall - forward;
            let mut gradients: Option<Vec<crate::optim::NamedTensor>> = None;
            for pass in passes {
                stats.value_loss += pass.value_loss;
                stats.action_loss += pass.action_loss;
                stats.entropy += pass.entropy;
                stats.classifier_loss += pass.classifier_loss;
                stats.location_loss += pass.location_loss;
                stats.clip_fraction += pass.clip_fraction;
                stats.approx_kl += pass.approx_kl;
                gradients = Some(match gradients {
                    None => pass.gradients,
                    Some(sum) => crate::optim::add_gradients(sum, pass.gradients),
                });
            }
            let clock = std::time::Instant::now();
            let (next, step) = adam.step_named(model, gradients.unwrap_or_default(), lr, f64::from(p.max_grad_norm));
            times.optimizer_s += clock.elapsed().as_secs_f64();
            model = next;
            stats.grad_norm += step.grad_norm as f32;
            count += 1.0;
        }
    }
    for v in [
        &mut stats.value_loss,
        &mut stats.action_loss,
        &mut stats.entropy,
        &mut stats.classifier_loss,
        &mut stats.location_loss,
        &mut stats.grad_norm,
        &mut stats.clip_fraction,
        &mut stats.approx_kl,
    ] {
        *v /= count;
    }
    (model, stats, times)
}

/// `envs` in `shards` contiguous runs whose sizes differ by at most one (earlier ones larger).
fn shard_envs(envs: &[usize], shards: usize) -> Vec<&[usize]> {
    let shards = shards.clamp(1, envs.len().max(1));
    let (base, extra) = (envs.len() / shards, envs.len() % shards);
    let mut out = Vec::with_capacity(shards);
    let mut start = 0;
    for i in 0..shards {
        let len = base + usize::from(i < extra);
        out.push(&envs[start..start + len]);
        start += len;
    }
    out
}

/// What every shard of one minibatch shares.
struct Batch {
    envs: usize,
    /// Samples with a training class, over all shards (the classifier loss's denominator).
    valid_classes: usize,
    steps: usize,
    clip: f32,
    grl: f32,
    objective: Objective,
}

/// One shard's gradients and its (weighted) loss values.
struct ShardPass {
    gradients: Vec<crate::optim::NamedTensor>,
    value_loss: f32,
    action_loss: f32,
    entropy: f32,
    classifier_loss: f32,
    location_loss: f32,
    clip_fraction: f32,
    approx_kl: f32,
    forward_s: f64,
}

/// How a shard's update differentiates through the GRU: the same gradients either way, up to
/// float rounding (pinned by `both_gru_backward_routes_give_the_same_gradients`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum GruBackward {
    /// The recurrence written out ([`crate::gru`]), in two backward passes: what training runs.
    WrittenOut,
    /// burn's autodiff through [`FusedGru::sequence`]'s step loop, in one pass: the reference.
    #[cfg_attr(not(test), allow(dead_code))]
    Autodiff,
}

/// The losses of one shard on the GRU's states `features`.
struct ShardLosses {
    /// Every loss that reaches the encoders through the GRU states (PPO's, the location
    /// predictor's).
    heads: Tensor<1>,
    /// The SA² classifier's, which reaches the audio encoder directly.
    encoder: Option<Tensor<1>>,
    value_loss: f32,
    action_loss: f32,
    entropy: f32,
    classifier_loss: f32,
    location_loss: f32,
    /// PPO's ratio diagnostics, weighted by the shard's share like the losses (0 for imitation).
    clip_fraction: f32,
    approx_kl: f32,
}

fn shard_losses<M: PpoPolicy>(
    model: &M,
    mb: &MiniBatch<M::Patches>,
    batch: &Batch,
    config: &TrainConfig,
    features: Tensor<2>,
    encoded: &EncodedSequence,
) -> ShardLosses {
    let p = &config.ppo;
    let clip = batch.clip;
    let share = mb.envs as f32 / batch.envs as f32;
    let fwd = model.heads_of(features.clone(), encoded);
    let log_p = log_softmax(fwd.logits, 1);
    let action_log_p = log_p.clone().gather(1, mb.actions.clone());
    let entropy = (log_p.clone().exp() * log_p).sum_dim(1).mean().neg().mul_scalar(share);
    let (mut clip_fraction, mut approx_kl) = (0.0, 0.0);
    let action_loss = match batch.objective {
        Objective::Ppo => {
            let log_ratio = action_log_p - mb.old_log_probs.clone();
            let ratio = log_ratio.clone().exp();
            // Diagnostics only (no gradient): computed on plain values.
            let (r, lr) = (to_vec(ratio.clone()), to_vec(log_ratio));
            let n = r.len().max(1) as f32;
            clip_fraction = share * r.iter().filter(|&&x| (x - 1.0).abs() > clip).count() as f32 / n;
            approx_kl = share * r.iter().zip(&lr).map(|(&x, &l)| (x - 1.0) - l).sum::<f32>() / n;
            let surr1 = ratio.clone() * mb.advantages.clone();
            let surr2 = ratio.clamp(1.0 - clip, 1.0 + clip) * mb.advantages.clone();
            surr1.min_pair(surr2).mean().neg().mul_scalar(share)
        }
        Objective::Imitation => action_log_p.mean().neg().mul_scalar(share),
    };
    // Imitation keeps no entropy bonus: the labels, not exploration, shape the actor.
    let entropy_coef = if batch.objective == Objective::Ppo { p.entropy_coef } else { 0.0 };
    let value = fwd.value;
    let value_loss = if p.use_clipped_value_loss {
        let clipped = mb.old_values.clone() + (value.clone() - mb.old_values.clone()).clamp(-clip, clip);
        let a = (value - mb.returns.clone()).square();
        let b = (clipped - mb.returns.clone()).square();
        a.max_pair(b).mean().mul_scalar(0.5)
    } else {
        (mb.returns.clone() - value).square().mean().mul_scalar(0.5)
    }
    .mul_scalar(share);
    let mut heads = value_loss.clone().mul_scalar(p.value_loss_coef) + action_loss.clone()
        - entropy.clone().mul_scalar(entropy_coef);
    let (mut classifier_loss, mut location_loss, mut encoder) = (0.0, 0.0, None);
    if let (Some(classifier), true) = (model.classifier(), config.sa2.classifier) {
        if let Some((one_hot, valid)) = &mb.class_one_hot {
            let logits = classifier.forward(sa2::gradient_reversal(encoded.audio_embedding.clone(), batch.grl));
            let loss =
                sa2::classifier_loss(logits, one_hot.clone(), *valid, config.sa2.compat.softmax_before_cross_entropy)
                    .mul_scalar(*valid as f32 / batch.valid_classes.max(1) as f32);
            classifier_loss = scalar(&loss);
            encoder = Some(loss.mul_scalar(config.sa2.classifier_loss_weight));
        }
    }
    if let (Some(predictor), true) = (model.location_predictor(), config.sa2.location_predictor) {
        let loss = sa2::location_loss(predictor.forward(features), mb.location_targets.clone()).mul_scalar(share);
        location_loss = scalar(&loss);
        heads = heads + loss.mul_scalar(config.sa2.lambda_reg);
    }
    ShardLosses {
        heads,
        encoder,
        value_loss: scalar(&value_loss),
        action_loss: scalar(&action_loss),
        entropy: scalar(&entropy),
        classifier_loss,
        location_loss,
        clip_fraction,
        approx_kl,
    }
}

/// Forward, losses and backward of one shard. Every loss is the shard's mean weighted by its
/// share of the minibatch's samples (the classifier's by its share of samples with a class), so
/// the shards' losses — and gradients — add up to the whole minibatch's. One shard has weight 1.
fn shard_pass<M: PpoPolicy>(
    model: &M,
    mb: &MiniBatch<M::Patches>,
    batch: &Batch,
    config: &TrainConfig,
    route: GruBackward,
) -> ShardPass {
    let clock = std::time::Instant::now();
    let (steps, envs) = (batch.steps, mb.envs);
    let encoded = model.encode_sequence(mb.patches.clone());
    let gru = model.gru();
    let hidden = gru.hidden_size;
    let device = encoded.x_proj.device();
    if route == GruBackward::Autodiff {
        let h0 = tensor2(mb.h0.clone(), [envs, hidden], &device);
        let masks = tensor2(mb.masks.clone(), [steps * envs, 1], &device);
        let features = gru.sequence(encoded.x_proj.clone(), h0, masks, steps, envs);
        let losses = shard_losses(model, mb, batch, config, features, &encoded);
        let forward_s = clock.elapsed().as_secs_f64();
        let total = match losses.encoder.clone() {
            Some(loss) => losses.heads.clone() + loss,
            None => losses.heads.clone(),
        };
        let grads = total.backward();
        return ShardPass::new(crate::optim::named_gradients(model, &grads), &losses, forward_s);
    }
    // Two backward passes around the recurrence, which runs written out (crate::gru): the
    // heads' losses on the GRU's states as a leaf, then the encoders' on ∂L/∂x_proj.
    let weight = to_vec(gru.hidden.weight.val());
    let bias = gru.hidden.bias.as_ref().map_or_else(|| vec![0.0; 3 * hidden], |b| to_vec(b.val()));
    let recurrent = crate::gru::Recurrent { weight: &weight, bias: &bias, hidden };
    let (states, tape) =
        crate::gru::forward(recurrent, &to_vec(encoded.x_proj.clone()), &mb.h0, &mb.masks, steps, envs);
    let features = tensor2(states, [steps * envs, hidden], &device).require_grad();
    let losses = shard_losses(model, mb, batch, config, features.clone(), &encoded);
    let forward_s = clock.elapsed().as_secs_f64();
    let head_grads = losses.heads.clone().backward();
    let d_states = features.grad(&head_grads).map_or_else(|| vec![0.0; steps * envs * hidden], to_vec);
    let recurrent_grads = crate::gru::backward(recurrent, &tape, &d_states);
    let carried = (encoded.x_proj * tensor2(recurrent_grads.x_proj, [steps * envs, 3 * hidden], &device)).sum();
    let encoder_total = match losses.encoder.clone() {
        Some(loss) => carried + loss,
        None => carried,
    };
    let encoder_grads = encoder_total.backward();
    let path = model.gru_path();
    let recurrent_named = vec![
        crate::optim::NamedTensor {
            path: format!("{path}.hidden.weight"),
            shape: vec![hidden, 3 * hidden],
            data: recurrent_grads.weight,
        },
        crate::optim::NamedTensor {
            path: format!("{path}.hidden.bias"),
            shape: vec![3 * hidden],
            data: recurrent_grads.bias,
        },
    ];
    let gradients = crate::optim::add_gradients(
        crate::optim::add_gradients(
            crate::optim::named_gradients(model, &encoder_grads),
            crate::optim::named_gradients(model, &head_grads),
        ),
        recurrent_named,
    );
    ShardPass::new(gradients, &losses, forward_s)
}

impl ShardPass {
    fn new(gradients: Vec<crate::optim::NamedTensor>, l: &ShardLosses, forward_s: f64) -> ShardPass {
        ShardPass {
            gradients,
            value_loss: l.value_loss,
            action_loss: l.action_loss,
            entropy: l.entropy,
            classifier_loss: l.classifier_loss,
            location_loss: l.location_loss,
            clip_fraction: l.clip_fraction,
            approx_kl: l.approx_kl,
            forward_s,
        }
    }
}

/// The gradients of one minibatch of every env of `storage` (returns computed), one shard,
/// by `route`: what `both_gru_backward_routes_give_the_same_gradients` compares.
#[cfg(test)]
pub(crate) fn whole_rollout_gradients<M: PpoPolicy>(
    model: &M,
    storage: &RolloutStorage,
    config: &TrainConfig,
    route: GruBackward,
    device: &Device,
) -> Vec<crate::optim::NamedTensor> {
    let advantages = storage.normalized_advantages();
    let all: Vec<usize> = (0..storage.envs).collect();
    let mb = minibatch(model, storage, &advantages, &all, config.model.num_classes, device);
    let batch = Batch {
        envs: mb.envs,
        valid_classes: mb.class_one_hot.as_ref().map_or(0, |(_, v)| *v),
        steps: storage.steps,
        clip: config.ppo.clip_param,
        grl: 0.5,
        objective: Objective::Ppo,
    };
    shard_pass(model, &mb, &batch, config, route).gradients
}

/// Fails naming the first parameter whose gradients by the two routes differ by more than
/// `1e-4` of that parameter's largest gradient.
#[cfg(test)]
pub(crate) fn assert_same_gradients(written_out: &[crate::optim::NamedTensor], autodiff: &[crate::optim::NamedTensor]) {
    let by_path: std::collections::BTreeMap<&str, &crate::optim::NamedTensor> =
        autodiff.iter().map(|g| (g.path.as_str(), g)).collect();
    assert_eq!(written_out.len(), autodiff.len(), "the routes give gradients of different parameters");
    for g in written_out {
        let reference = by_path.get(g.path.as_str()).unwrap_or_else(|| panic!("{}: no autodiff gradient", g.path));
        let scale = reference.data.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let diff = g.data.iter().zip(&reference.data).fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
        assert!(scale > 0.0, "{}: a zero gradient tests nothing", g.path);
        assert!(diff <= 1e-4 * scale, "{}: gradients differ by {diff} (largest {scale})", g.path);
    }
}

/// A uniformly random permutation of `0..n` (Fisher–Yates).
pub fn permutation(n: usize, rng: &mut Pcg32) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i as u32 + 1) as usize;
        v.swap(i, j);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn storage(steps: usize, envs: usize) -> RolloutStorage {
        let shapes = InputShapes { depth_height: 1, depth_width: 1, spectrogram_freq_bins: 1, spectrogram_frames: 1 };
        RolloutStorage::new(steps, envs, shapes, 1)
    }

    /// A pooled AV-WaN rollout stores its geometric maps pooled once, and a minibatch's patches
    /// from it are exactly the patches of the full maps the network pools itself (what acting
    /// and validation see).
    #[test]
    fn a_pooled_rollout_gives_the_patches_of_the_full_maps() {
        let device = Device::flex();
        let config = crate::config::ModelConfig { geometric_map_pool: 2, ..crate::config::ModelConfig::av_wan_cpu() };
        let shapes = WaypointShapes {
            geometric_map_side: 200,
            acoustic_map_side: 20,
            spectrogram_freq_bins: 65,
            spectrogram_frames: 26,
        };
        let net = AvWanNet::new(&config, shapes, false, false, 1, &device).unwrap();
        let (steps, envs) = (2, 3);
        let mut s = RolloutStorage::with_maps(steps, envs, shapes, 2, 128);
        let maps = s.maps.as_mut().unwrap();
        assert_eq!(maps.geometric_maps.len(), steps * envs * 100 * 100 * 2);
        let mut rng = sasavan_sim::rng::Pcg32::new(4, 4);
        let full: Vec<Vec<f32>> = (0..steps * envs)
            .map(|_| (0..shapes.geometric_map_len()).map(|_| f32::from(rng.next_f32() > 0.95)).collect())
            .collect();
        for (i, map) in full.iter().enumerate() {
            maps.store_geometric_map(i, map);
        }
        let pick = [2, 0];
        let from_rollout = net.rollout_patches(&s, &pick, &device);
        let picked: Vec<f32> = (0..steps).flat_map(|t| pick.map(|e| full[t * envs + e].clone()).concat()).collect();
        let b = steps * pick.len();
        let direct = net.observation_patches(
            tensor4(vec![0.0; b * shapes.spectrogram_len()], [b, 65, 26, 2], &device),
            tensor4(picked, [b, 200, 200, 2], &device),
            tensor4(vec![0.0; b * shapes.acoustic_map_len()], [b, 20, 20, 1], &device),
            tensor2(vec![0.0; b * 81], [b, 81], &device),
        );
        assert_eq!(from_rollout.geometric_map.out_hw, (24, 24));
        let values = |p: &crate::model::Patches| crate::layers::to_vec(p.cols.clone());
        assert_eq!(values(&from_rollout.geometric_map), values(&direct.geometric_map));
    }

    #[test]
    fn gae_matches_a_hand_computation_and_stops_at_episode_ends() {
        let mut s = storage(3, 1);
        s.rewards = vec![1.0, 2.0, 3.0];
        s.values = vec![0.5, 0.25, 0.125];
        // An episode ends after step 1: step 2 starts a new one (mask 0 before it).
        s.masks = vec![1.0, 1.0, 0.0];
        s.next_masks = vec![1.0];
        let (g, l) = (0.9f32, 0.8f32);
        s.compute_returns(&[2.0], g, l);
        let d2 = 3.0 + g * 2.0 - 0.125;
        let d1 = 2.0 - 0.25; // no bootstrap across the boundary
        let d0 = 1.0 + g * 0.25 - 0.5;
        let a2 = d2;
        let a1 = d1;
        let a0 = d0 + g * l * a1;
        let want = [a0 + 0.5, a1 + 0.25, a2 + 0.125];
        for (got, want) in s.returns.iter().zip(want) {
            assert!((got - want).abs() < 1e-6, "{:?} vs {want}", s.returns);
        }
    }

    #[test]
    fn sampling_follows_the_softmax() {
        let mut rng = Pcg32::new(5, 6);
        let logits = [0.0, (3.0f32).ln(), f32::NEG_INFINITY, 0.0];
        let mut counts = [0u32; 4];
        for _ in 0..20_000 {
            let (a, lp) = sample_categorical(&logits, &mut rng);
            counts[a as usize] += 1;
            assert!((lp - log_softmax_row(&logits)[a as usize]).abs() < 1e-6);
        }
        assert_eq!(counts[2], 0);
        let share = f64::from(counts[1]) / 20_000.0;
        assert!((share - 0.6).abs() < 0.02, "{counts:?}");
    }

    #[test]
    fn schedules_decay_linearly_as_the_reference() {
        let mut c = TrainConfig::default();
        c.run.num_updates = 10;
        let (lr0, clip0) = schedules(&c, 0);
        assert!((lr0 - 2.5e-4 * 0.9).abs() < 1e-12);
        assert_eq!(clip0, 0.1);
        let (lr_last, clip_last) = schedules(&c, 9);
        assert!(lr_last.abs() < 1e-12);
        assert!((clip_last - 0.01).abs() < 1e-7);
    }
}
