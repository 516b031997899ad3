//! The training configuration: every constant of a run, read from a TOML file
//! (`configs/*.toml`). Defaults are the paper's values (spec §5, §6); the `cpu` presets in
//! `configs/` override what a 2-core machine cannot afford.

use sasavan_sim::audio::library::SoundSelection;
use sasavan_sim::env::EnvConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    pub run: RunConfig,
    pub data: DataConfig,
    pub env: EnvConfig,
    pub model: ModelConfig,
    pub ppo: PpoConfig,
    pub sa2: Sa2Config,
    /// A diagnostic, not a method: AV-WaN's actor trained on the Direction Follower oracle's
    /// waypoints instead of PPO's surrogate (see [`ImitationConfig`]). Absent in every method's
    /// config.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationConfig>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            run: RunConfig::default(),
            data: DataConfig::default(),
            env: EnvConfig { depth: sasavan_sim::depth::DepthConfig::soundspaces(), ..EnvConfig::default() },
            model: ModelConfig::paper(),
            ppo: PpoConfig::default(),
            sa2: Sa2Config::default(),
            imitation: None,
        }
    }
}

/// "Is the signal there?" for AV-WaN (issue 21's recipe study): the same network, inputs,
/// rollouts, optimiser and validation as its PPO run, but the actor's loss is the cross-entropy
/// of the Direction Follower oracle's waypoint (true direction and distance, K = the family's
/// intermediate goal, STOP within the success distance; SR 1.000 on validation) at every
/// decision, and the critic keeps its value loss. The rollouts follow DAgger: each decision is
/// the oracle's with probability β, else the policy's own sample, with β falling linearly from
/// 1 to `final_expert_share` over `expert_share_updates` updates, so the policy is trained on the
/// states it reaches itself. Its validation (greedy, the policy alone) says whether this network
/// can learn the task from these observations at all: if it can, AV-WaN's failure under PPO is
/// in its training signal; if not, in the inputs. (It can, once `ppo.value_loss_coef` is 0: the
/// critic's loss crowds the trunk both heads share; `docs/recipe-study/README.md`.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImitationConfig {
    /// Updates over which β, the share of decisions the oracle takes, falls from 1.
    pub expert_share_updates: u64,
    /// β from then on.
    pub final_expert_share: f32,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        ImitationConfig { expert_share_updates: 100, final_expert_share: 0.0 }
    }
}

impl ImitationConfig {
    /// β at the 0-based update `update`.
    pub fn expert_share(&self, update: u64) -> f32 {
        let end = self.final_expert_share;
        if self.expert_share_updates == 0 || update >= self.expert_share_updates {
            return end;
        }
        let progress = update as f32 / self.expert_share_updates as f32;
        1.0 - progress * (1.0 - end)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    pub name: String,
    pub seed: u64,
    /// Parallel environments (SoundSpaces NUM_PROCESSES: 5 Replica, 10 MP3D).
    pub num_envs: u32,
    /// Worker threads stepping the environments.
    pub env_threads: u32,
    /// Number of PPO updates (the reference's NUM_UPDATES, 40 000).
    pub num_updates: u64,
    /// Write `checkpoints/ckpt-{update}.ckpt` every this many updates (0: only the last).
    pub checkpoint_interval: u64,
    /// Keep at most this many periodic checkpoints (the best and the latest are always kept).
    pub keep_checkpoints: u32,
    /// Validate every this many updates (0: never).
    pub validation_interval: u64,
    /// Validation episodes per validation (from the val split).
    pub validation_episodes: u32,
    /// Pick the validation episodes evenly spread over the whole val split (every scene of it),
    /// instead of its first `validation_episodes` (which lie in one scene). The same fixed subset
    /// at every validation, so validations are comparable.
    pub validation_spread: bool,
    /// Stop once this many validations in a row have not beaten the best one (0: never): a run
    /// trains until validation stops improving, within `num_updates`.
    pub early_stop_validations: u32,
    /// Evaluation picks actions greedily instead of sampling (the reference samples for AV-Nav).
    pub deterministic_eval: bool,
    /// Episodes whose metrics the progress bar averages.
    pub metrics_window: u32,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            name: "run".into(),
            seed: 0,
            num_envs: 5,
            env_threads: 2,
            num_updates: 40_000,
            checkpoint_interval: 100,
            keep_checkpoints: 5,
            validation_interval: 100,
            validation_episodes: 100,
            validation_spread: false,
            early_stop_validations: 0,
            deterministic_eval: false,
            metrics_window: 50,
        }
    }
}

/// Where the episodes come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DataSource {
    /// `scenes/{family}/{split}/*.json` and `scenes/episodes/{family}/{split}.json.gz` (the
    /// repository's data; `$SASAVAN_SCENES` overrides the folder).
    Files,
    /// Scenes from `sasavan_sim::scene_gen` and episodes generated in memory (tests, smoke runs).
    Generated,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    pub source: DataSource,
    /// `apartment` (Replica-scale) or `house` (MP3D-scale).
    pub family: String,
    /// Episode dataset to train on: `scenes/episodes/{family}/{train_split}.json.gz` on the
    /// scenes of `scenes/{family}/train/` (the part of the name before `_` names the scene split).
    pub train_split: String,
    /// The dataset for validation and checkpoint selection: `val_unheard` (the reference selects
    /// on validation SPL with unheard sounds).
    pub val_split: String,
    /// Generated data: scenes per split (0: the family's full count).
    pub generated_scenes: u32,
    /// Generated data: episodes per scene.
    pub generated_episodes_per_scene: u32,
    /// Generated data: every episode of a scene shares one goal, and starts lie within
    /// between `min_start_distance_m` and `max_start_distance_m` of it. Makes a task a tiny
    /// network can learn from depth alone.
    pub fixed_goal_per_scene: bool,
    pub min_start_distance_m: f32,
    pub max_start_distance_m: f32,
    /// Generated data: give every episode a sound as the committed datasets do (training sounds,
    /// or the split's held-out ones). Off: silent episodes (depth-only learning).
    pub generated_sounds: bool,
    /// The sound library episodes draw from: `"embedded"` (the procedural bank, the default),
    /// `"real"` (the recorded pack that `sasavan sounds fetch` puts in `.cache/sound-pack`, or
    /// `$SASAVAN_SOUND_CACHE`) or `"both"`. With `real` / `both` every episode's sound is drawn
    /// again (seeded) from the selected library's split: training sounds for `train` and
    /// `*_heard`, the split's held-out sounds for `*_unheard`. The SA² classifier then has one
    /// class per training category of that library (embedded 73, real 127, both 200).
    pub sounds: SoundSelection,
    /// Sound families held out of training altogether (e.g. `["voice", "water",
    /// "nature_crowd"]`): their categories, of every split, are never trained on, validated on
    /// or drawn for the unheard splits, and the `*_unheard_family` sets test on them: sounds of a
    /// kind the agent never heard, not only held-out clusters of kinds it did.
    pub held_out_families: Vec<String>,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            source: DataSource::Files,
            family: "apartment".into(),
            train_split: "train".into(),
            val_split: "val_unheard".into(),
            generated_scenes: 0,
            generated_episodes_per_scene: 200,
            fixed_goal_per_scene: false,
            min_start_distance_m: 0.0,
            max_start_distance_m: 3.0,
            generated_sounds: true,
            sounds: SoundSelection::Embedded,
            held_out_families: Vec::new(),
        }
    }
}

pub use crate::geometry::DepthCnn;

/// Which encoder variant (spec §3): upstream AV-Nav, or SA²'s (ReLU after conv3, none after
/// the final Linear).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EncoderStyle {
    AvNav,
    Sa2,
}

/// Which policy a run trains: AV-Nav (spec §3, one decision per primitive step on depth and
/// audio) or AV-WaN (spec §4, one decision per waypoint on the geometric and acoustic maps and
/// audio, stepping [`sasavan_sim::waypoint::WaypointEnv`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backbone {
    #[default]
    AvNav,
    AvWan,
}

impl Backbone {
    /// Serialised configs leave the field out for AV-Nav, so that AV-Nav checkpoints and
    /// `config.toml`s stay readable by builds from before the field existed.
    pub fn is_av_nav(&self) -> bool {
        *self == Backbone::AvNav
    }
}

/// AV-WaN's map CNNs' output channels (spec §4.1: 32, 64, 32).
pub const PAPER_MAP_CHANNELS: [usize; 3] = [32, 64, 32];

fn paper_map_channels() -> [usize; 3] {
    PAPER_MAP_CHANNELS
}

fn is_paper_map_channels(c: &[usize; 3]) -> bool {
    *c == PAPER_MAP_CHANNELS
}

/// The reference feeds the geometric map to its CNN as it is: no pooling.
pub const REFERENCE_GEOMETRIC_MAP_POOL: usize = 1;

fn reference_geometric_map_pool() -> usize {
    REFERENCE_GEOMETRIC_MAP_POOL
}

fn is_reference_geometric_map_pool(k: &usize) -> bool {
    *k == REFERENCE_GEOMETRIC_MAP_POOL
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// `av_nav` (the default) or `av_wan`.
    #[serde(skip_serializing_if = "Backbone::is_av_nav")]
    pub backbone: Backbone,
    /// Output channels of the three depth convolutions (paper: 32, 64, 64).
    pub depth_channels: [usize; 3],
    /// Output channels of the three audio convolutions (paper: 32, 64, 64; AV-WaN's paper
    /// network 32, 64, 32).
    pub audio_channels: [usize; 3],
    /// AV-WaN: output channels of the three convolutions of both map CNNs (geometric and
    /// acoustic map; paper 32, 64, 32). Unused by AV-Nav, and left out of a serialised config
    /// while it has the paper's value.
    #[serde(default = "paper_map_channels", skip_serializing_if = "is_paper_map_channels")]
    pub map_channels: [usize; 3],
    /// AV-WaN: max-pool the geometric map k × k (stride k) before its CNN, whose geometry is
    /// then chosen for the pooled side ([`crate::geometry::geometric_map_convs`]). Max, not
    /// mean, so that one obstacle cell still marks its pooled cell. 1 (the reference, and the
    /// default): no pooling. A deviation meant for CPU training: at 2 the apartment's 200 × 200
    /// map becomes 100 × 100 (CNN 100 → 24 → 11 → 9), as AV-Nav's cpu preset halves its depth
    /// side. The exported graph pools too (an ONNX `MaxPool`), so it still takes the full map.
    /// Unused by AV-Nav, and left out of a serialised config while it is 1.
    #[serde(default = "reference_geometric_map_pool", skip_serializing_if = "is_reference_geometric_map_pool")]
    pub geometric_map_pool: usize,
    /// Width of each encoder's output and the GRU hidden size (paper: 512).
    pub hidden_size: usize,
    pub encoder_style: EncoderStyle,
    /// Depth CNN geometry (a deviation from the reference when `spatial`).
    pub depth_cnn: DepthCnn,
    /// Spectral normalisation of every encoder conv and final Linear (SA²'s
    /// `normalize_config: spectralnorm`, spec §3). SA²'s AV-Nav baseline row uses "none".
    pub encoder_spectral_norm: bool,
    /// Sound categories the classifier head distinguishes: the sound library's training
    /// categories (SA²: 73). Leave it out (0): the trainer fills in the library's count when a
    /// run starts and stores it with the run, so checkpoints keep their shape if the library
    /// grows. A non-zero value must equal that count.
    pub num_classes: usize,
}

impl ModelConfig {
    /// The reference network (spec §3): 4,346,693 parameters for Replica shapes.
    pub fn paper() -> Self {
        ModelConfig {
            backbone: Backbone::AvNav,
            depth_channels: [32, 64, 64],
            audio_channels: [32, 64, 64],
            map_channels: PAPER_MAP_CHANNELS,
            geometric_map_pool: REFERENCE_GEOMETRIC_MAP_POOL,
            hidden_size: 512,
            encoder_style: EncoderStyle::AvNav,
            depth_cnn: DepthCnn::Reference,
            encoder_spectral_norm: false,
            num_classes: 0,
        }
    }

    /// Narrow enough for PPO on 2 CPU cores (with 64×64 depth). The first convolutions have 17
    /// channels, not 16, because burn-flex's conv2d ran convs with ≤ 4 input and ≤ 16 output
    /// channels on a slower direct path. The encoders now run their own im2col + matmul
    /// ([`crate::model::ConvEncoder::forward`]), which has no such cliff; 17 stays so that runs
    /// remain comparable.
    pub fn cpu() -> Self {
        ModelConfig { depth_channels: [17, 32, 32], audio_channels: [17, 32, 32], hidden_size: 128, ..Self::paper() }
    }

    /// The reference AV-WaN network (spec §4.1): audio CNN 32/64/32, map CNNs 32/64/32, GRU 512
    /// over `[audio, gm, am]`; 11,156,210 parameters for Replica shapes.
    pub fn av_wan_paper() -> Self {
        ModelConfig { backbone: Backbone::AvWan, audio_channels: [32, 64, 32], ..Self::paper() }
    }

    /// AV-WaN sized as [`ModelConfig::cpu`]: 17/32/32-channel CNNs and a 128-wide GRU.
    pub fn av_wan_cpu() -> Self {
        ModelConfig { backbone: Backbone::AvWan, map_channels: [17, 32, 32], ..Self::cpu() }
    }
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self::paper()
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Rollout length per env (150).
    pub num_steps: usize,
    pub ppo_epoch: usize,
    pub num_mini_batch: usize,
    /// Clip range of the surrogate and value losses (0.1), linearly decayed when enabled.
    pub clip_param: f32,
    pub use_linear_clip_decay: bool,
    pub value_loss_coef: f32,
    pub use_clipped_value_loss: bool,
    pub entropy_coef: f32,
    pub lr: f64,
    pub eps: f64,
    pub use_linear_lr_decay: bool,
    /// Global gradient-norm clip over all parameters, heads included (0.5).
    pub max_grad_norm: f32,
    pub gamma: f32,
    /// GAE λ ("tau" in the reference).
    pub gae_lambda: f32,
    /// Each minibatch's envs are split into this many shards whose forward and backward passes
    /// run on their own threads; their gradients add up to the minibatch's (the losses are
    /// weighted by each shard's share of samples), so this changes only the order of float sums,
    /// not the algorithm. It is a config field, not the machine's core count, so a run's numbers
    /// do not depend on where it runs. 1: one pass over the whole minibatch.
    pub update_shards: usize,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            num_steps: 150,
            ppo_epoch: 4,
            num_mini_batch: 1,
            clip_param: 0.1,
            use_linear_clip_decay: true,
            value_loss_coef: 0.5,
            use_clipped_value_loss: true,
            entropy_coef: 0.20,
            lr: 2.5e-4,
            eps: 1e-5,
            use_linear_lr_decay: true,
            max_grad_norm: 0.5,
            gamma: 0.99,
            gae_lambda: 0.95,
            update_shards: 1,
        }
    }
}

/// SA² auxiliary heads (spec §6). Both off gives plain AV-Nav; each alone gives an ablation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sa2Config {
    /// Semantic-agnostic audio classifier behind a gradient-reversal layer.
    pub classifier: bool,
    /// Spatial-aware location predictor on the GRU output.
    pub location_predictor: bool,
    /// λ_cls: scales the gradient-reversal coefficient (0.25 Replica, 1.0 MP3D).
    pub lambda_cls: f32,
    /// λ_reg: weight of the location predictor's MSE (1.0 Replica, 10.0 MP3D).
    pub lambda_reg: f32,
    /// Weight of the classifier's cross-entropy in the total loss (1.0 in the reference).
    pub classifier_loss_weight: f32,
    /// b of the GRL schedule λ(p) = 2b/(1+e^(−10p)) − b.
    pub grl_bound: f32,
    /// Spectral normalisation of the classifier's layers, as the reference's SN-Linear (spec
    /// §6.1). Off by default only so that configs written before it existed keep their meaning;
    /// the shipped SA² configs switch it on.
    pub classifier_spectral_norm: bool,
    pub compat: Sa2Compat,
}

impl Default for Sa2Config {
    fn default() -> Self {
        Sa2Config {
            classifier: false,
            location_predictor: false,
            lambda_cls: 0.25,
            lambda_reg: 1.0,
            classifier_loss_weight: 1.0,
            grl_bound: 0.4,
            classifier_spectral_norm: false,
            compat: Sa2Compat::default(),
        }
    }
}

/// Bug-compatibility with the published SA² code (spec §6.2, §6.4). Off = the intended method.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sa2Compat {
    /// Cross-entropy on the classifier's softmax output (a double softmax) instead of its logits.
    pub softmax_before_cross_entropy: bool,
    /// GRL coefficient λ_cls² · λ(p) instead of λ_cls · λ(p).
    pub double_lambda_scaling: bool,
}

/// The largest sizes a training config may ask for. Each is far above what any preset uses
/// (paper: 10 envs, 150 steps, hidden 512, 64 channels, 128×128 depth) and low enough that one
/// field alone cannot ask for more memory than a machine has; together they are checked against
/// an estimate of the memory the run needs ([`crate::memory`]) before anything is allocated.
pub mod limits {
    /// `run.num_envs`.
    pub const MAX_NUM_ENVS: u32 = 1024;
    /// `run.env_threads`.
    pub const MAX_ENV_THREADS: u32 = 1024;
    /// `ppo.num_steps`.
    pub const MAX_NUM_STEPS: usize = 10_000;
    /// `ppo.ppo_epoch`.
    pub const MAX_PPO_EPOCH: usize = 1_000;
    /// `model.hidden_size`.
    pub const MAX_HIDDEN_SIZE: usize = 8_192;
    /// Each of `model.depth_channels` and `model.audio_channels`.
    pub const MAX_CHANNELS: usize = 2_048;
    /// `model.num_classes` (a non-zero value must also equal the sound library's count).
    pub const MAX_NUM_CLASSES: usize = 100_000;
    /// Each side of `env.depth` (`width`, `height`), in pixels; the simulator alone allows
    /// `sasavan_sim::depth::MAX_IMAGE_SIDE_PX`.
    pub const MAX_DEPTH_SIDE_PX: u32 = 1_024;
}

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("reading config {file}: {reason}")]
    Read { file: String, reason: String },
    #[error("config {file}: {reason}")]
    Parse { file: String, reason: String },
    #[error("config {file}: {field}: {reason}")]
    Invalid { file: String, field: &'static str, reason: String },
    #[error(
        "config {file}: {field}: a run of this size needs about {needed} ({breakdown}), more than this machine's \
         {available} of memory; make {field} smaller"
    )]
    Memory { file: String, field: &'static str, needed: String, breakdown: String, available: String },
}

impl TrainConfig {
    pub fn from_toml_str(text: &str, file: &str) -> Result<TrainConfig, ConfigError> {
        let config: TrainConfig =
            toml::from_str(text).map_err(|e| ConfigError::Parse { file: file.to_string(), reason: e.to_string() })?;
        config.validate(file)?;
        Ok(config)
    }

    pub fn from_file(path: &Path) -> Result<TrainConfig, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Read { file: file.clone(), reason: e.to_string() })?;
        Self::from_toml_str(&text, &file)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Rejects values the trainer cannot run with; errors name the file and the field.
    pub fn validate(&self, file: &str) -> Result<(), ConfigError> {
        let bad =
            |field: &'static str, reason: String| Err(ConfigError::Invalid { file: file.to_string(), field, reason });
        let (r, p, m, s) = (&self.run, &self.ppo, &self.model, &self.sa2);
        let within = |field: &'static str, v: u64, lo: u64, hi: u64| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                bad(field, format!("{v} must lie in {lo}..={hi}"))
            }
        };
        within("run.num_envs", r.num_envs.into(), 1, limits::MAX_NUM_ENVS.into())?;
        within("run.env_threads", r.env_threads.into(), 0, limits::MAX_ENV_THREADS.into())?;
        if r.num_updates == 0 {
            return bad("run.num_updates", "must be at least 1".into());
        }
        within("ppo.num_steps", p.num_steps as u64, 1, limits::MAX_NUM_STEPS as u64)?;
        within("ppo.ppo_epoch", p.ppo_epoch as u64, 1, limits::MAX_PPO_EPOCH as u64)?;
        within("model.hidden_size", m.hidden_size as u64, 1, limits::MAX_HIDDEN_SIZE as u64)?;
        for (field, channels) in [
            ("model.depth_channels", m.depth_channels),
            ("model.audio_channels", m.audio_channels),
            ("model.map_channels", m.map_channels),
        ] {
            if let Some(c) = channels.iter().find(|c| !(1..=limits::MAX_CHANNELS).contains(c)) {
                return bad(field, format!("{c} channels: each must lie in 1..={}", limits::MAX_CHANNELS));
            }
        }
        within("model.num_classes", m.num_classes as u64, 0, limits::MAX_NUM_CLASSES as u64)?;
        within("env.depth.width", self.env.depth.width.into(), 1, limits::MAX_DEPTH_SIDE_PX.into())?;
        within("env.depth.height", self.env.depth.height.into(), 1, limits::MAX_DEPTH_SIDE_PX.into())?;
        if p.num_mini_batch == 0 || !(r.num_envs as usize).is_multiple_of(p.num_mini_batch) {
            return bad(
                "ppo.num_mini_batch",
                format!("{} must be ≥ 1 and divide run.num_envs = {}", p.num_mini_batch, r.num_envs),
            );
        }
        let per_batch = r.num_envs as usize / p.num_mini_batch;
        if p.update_shards == 0 || p.update_shards > per_batch {
            return bad(
                "ppo.update_shards",
                format!("{} must be ≥ 1 and at most the envs per minibatch ({per_batch})", p.update_shards),
            );
        }
        let finite_pos = |v: f64| v.is_finite() && v > 0.0;
        if !finite_pos(p.lr) {
            return bad("ppo.lr", format!("{} must be a positive number", p.lr));
        }
        if !finite_pos(p.eps) {
            return bad("ppo.eps", format!("{} must be a positive number", p.eps));
        }
        for (field, v) in [
            ("ppo.clip_param", p.clip_param),
            ("ppo.max_grad_norm", p.max_grad_norm),
            ("sa2.grl_bound", s.grl_bound.max(1e-30)),
        ] {
            if !finite_pos(f64::from(v)) {
                return bad(field, format!("{v} must be a positive number"));
            }
        }
        for (field, v) in [
            ("ppo.value_loss_coef", p.value_loss_coef),
            ("ppo.entropy_coef", p.entropy_coef),
            ("sa2.lambda_cls", s.lambda_cls),
            ("sa2.lambda_reg", s.lambda_reg),
            ("sa2.classifier_loss_weight", s.classifier_loss_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("{v} must be a non-negative number"));
            }
        }
        for (field, v) in [("ppo.gamma", p.gamma), ("ppo.gae_lambda", p.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return bad(field, format!("{v} must lie in [0, 1]"));
            }
        }
        if let Err(e) = self.env.depth.validate() {
            return bad("env.depth", e.to_string());
        }
        // AV-WaN encodes no depth (spec §4.1: depth only feeds the geometric map).
        if m.backbone == Backbone::AvNav
            && crate::geometry::depth_cnn_output(
                self.env.depth.height as usize,
                self.env.depth.width as usize,
                self.model.depth_cnn,
            )
            .is_none()
        {
            return bad(
                "env.depth",
                format!(
                    "{}×{} is too small for the depth CNN (8/4, 4/2, 3/2 convolutions need at least 36×36)",
                    self.env.depth.height, self.env.depth.width
                ),
            );
        }
        if m.geometric_map_pool == 0 {
            return bad("model.geometric_map_pool", "0 must be at least 1 (1: no pooling)".into());
        }
        if m.backbone == Backbone::AvWan {
            // The maps' sizes and lattice are the family's (spec §4.2).
            let family = match self.data.family.parse::<sasavan_sim::scene_gen::Family>() {
                Ok(family) => family,
                Err(e) => return bad("data.family", format!("{e}; AV-WaN's maps are sized per family")),
            };
            let side = sasavan_sim::maps::MapConfig::for_family(family).egocentric_cells as usize;
            let k = m.geometric_map_pool;
            if !side.is_multiple_of(k) {
                return bad(
                    "model.geometric_map_pool",
                    format!("{k} must divide the {} family's geometric-map side, {side}", self.data.family),
                );
            }
            let pooled = side / k;
            if crate::geometry::conv_stack_output(pooled, pooled, &crate::geometry::geometric_map_convs(pooled))
                .is_none()
            {
                return bad(
                    "model.geometric_map_pool",
                    format!(
                        "{k} pools the {side} × {side} geometric map to {pooled} × {pooled}, too small for its \
                         CNN (k8 s4, k4 s2, k3 s1 needs at least 36 × 36)"
                    ),
                );
            }
        }
        if let Some(imitation) = &self.imitation {
            if m.backbone != Backbone::AvWan {
                return bad("imitation", "the oracle's waypoints exist for model.backbone = \"av_wan\" only".into());
            }
            if !(0.0..=1.0).contains(&imitation.final_expert_share) {
                return bad(
                    "imitation.final_expert_share",
                    format!("{} must lie in [0, 1]", imitation.final_expert_share),
                );
            }
        }
        if self.data.source == DataSource::Generated && self.data.generated_episodes_per_scene == 0 {
            return bad("data.generated_episodes_per_scene", "must be at least 1".into());
        }
        if !(self.data.max_start_distance_m.is_finite() && self.data.max_start_distance_m > 0.0) {
            return bad("data.max_start_distance_m", "must be a positive number".into());
        }
        let min = self.data.min_start_distance_m;
        if !(min.is_finite() && min >= 0.0 && min <= self.data.max_start_distance_m) {
            return bad("data.min_start_distance_m", format!("{min} must lie in [0, data.max_start_distance_m]"));
        }
        Ok(())
    }

    /// Env steps one update collects.
    pub fn steps_per_update(&self) -> u64 {
        self.ppo.num_steps as u64 * u64::from(self.run.num_envs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_round_trip_through_toml() {
        let c = TrainConfig::default();
        assert_eq!((c.ppo.num_steps, c.ppo.ppo_epoch, c.ppo.num_mini_batch), (150, 4, 1));
        assert_eq!((c.ppo.clip_param, c.ppo.entropy_coef, c.ppo.lr), (0.1, 0.20, 2.5e-4));
        assert_eq!(c.model.hidden_size, 512);
        let back = TrainConfig::from_toml_str(&c.to_toml(), "x.toml").unwrap();
        assert_eq!(back, c);
    }

    /// Every config in `configs/` loads, and each `<base>_seedN.toml` is its `<base>.toml` with
    /// only `run.seed` and `run.name` changed: the seed rows of the results compare like with like.
    /// `ppo.update_shards` may differ too: it is execution only (the same gradient up to the order
    /// of float sums), and the seed-0 recipe-v2 runs started before the recipe's 2.
    #[test]
    fn committed_configs_load_and_seed_variants_differ_only_in_seed_and_name() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut seed_variants = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let config = TrainConfig::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            let stem = path.file_stem().unwrap().to_string_lossy().to_string();
            if let Some((base, seed)) = stem.rsplit_once("_seed") {
                let mut expected = TrainConfig::from_file(&dir.join(format!("{base}.toml"))).unwrap();
                expected.run.seed = seed.parse().unwrap();
                expected.run.name = stem.clone();
                expected.ppo.update_shards = config.ppo.update_shards;
                assert_eq!(config, expected, "{stem} differs from {base} in more than run.seed and run.name");
                seed_variants += 1;
            }
        }
        assert!(seed_variants >= 6, "found only {seed_variants} seed variants in {}", dir.display());
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let e = TrainConfig::from_toml_str("[ppo]\nnum_stpes = 3\n", "bad.toml").unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("num_stpes"), "{e}");
        let e = TrainConfig::from_toml_str("[ppo]\ngamma = 1.5\n", "bad.toml").unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("ppo.gamma"), "{e}");
        let e = TrainConfig::from_toml_str("[run]\nnum_envs = 5\n[ppo]\nnum_mini_batch = 2\n", "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ppo.num_mini_batch"), "{e}");
    }

    /// `model.geometric_map_pool` must be at least 1, divide the family's map side and leave a
    /// map the CNN still runs on: the apartment's 200 cells pool by 2, 4 or 5 (to 40), not by 3
    /// (no divisor) or 8 (25 cells, under the CNN's 36).
    #[test]
    fn geometric_map_pool_must_divide_the_map_and_leave_a_cnn_output() {
        let wan = |k: usize| {
            format!("[model]\nbackbone = \"av_wan\"\ngeometric_map_pool = {k}\n[data]\nfamily = \"apartment\"\n")
        };
        for k in [1, 2, 4, 5] {
            let config = TrainConfig::from_toml_str(&wan(k), "pool.toml").unwrap_or_else(|e| panic!("{k}: {e}"));
            assert_eq!(config.model.geometric_map_pool, k);
        }
        for (k, why) in [(0, "at least 1"), (3, "must divide"), (8, "too small")] {
            let e = TrainConfig::from_toml_str(&wan(k), "pool.toml").unwrap_err().to_string();
            assert!(e.contains("pool.toml") && e.contains("model.geometric_map_pool") && e.contains(why), "{k}: {e}");
        }
        // The default is the reference's unpooled map, and a config at 1 serialises as before.
        assert_eq!(TrainConfig::default().model.geometric_map_pool, 1);
        assert!(!TrainConfig::default().to_toml().contains("geometric_map_pool"));
    }

    /// Sizes past [`limits`] are refused by the field alone, before any memory estimate: a
    /// config asking for 4 billion envs or a GRU of 10¹² units never reaches an allocation.
    #[test]
    fn absurd_sizes_are_refused_naming_the_file_and_the_field() {
        for (toml, field) in [
            ("[run]\nnum_envs = 4294967295\n", "run.num_envs"),
            ("[run]\nnum_envs = 0\n", "run.num_envs"),
            ("[run]\nenv_threads = 100000\n", "run.env_threads"),
            ("[ppo]\nnum_steps = 100000000\n", "ppo.num_steps"),
            ("[ppo]\nppo_epoch = 100000000\n", "ppo.ppo_epoch"),
            ("[model]\nhidden_size = 1000000000000\n", "model.hidden_size"),
            ("[model]\nhidden_size = 0\n", "model.hidden_size"),
            ("[model]\ndepth_channels = [32, 1000000, 64]\n", "model.depth_channels"),
            ("[model]\naudio_channels = [0, 64, 64]\n", "model.audio_channels"),
            ("[model]\nnum_classes = 1000000000\n", "model.num_classes"),
            ("[env.depth]\nwidth = 4096\n", "env.depth.width"),
            ("[env.depth]\nheight = 2048\n", "env.depth.height"),
        ] {
            let e = TrainConfig::from_toml_str(toml, "absurd.toml").unwrap_err().to_string();
            assert!(e.contains("absurd.toml") && e.contains(field), "{toml}: {e}");
        }
    }
}
