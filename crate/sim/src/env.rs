//! The AudioGoal environment with Gymnasium semantics.
//!
//! `reset(seed) -> (obs, info)` starts the next episode; `step(action)` returns
//! [`StepResult`] `{obs, reward, terminated, truncated, info}` where `terminated` means the task
//! ended (the agent called STOP) and `truncated` means the 500-step limit cut it.
//!
//! Reward (SoundSpaces): `slack` per step + `distance_scale` × (previous − current geodesic
//! distance) + `success` on success; the previous distance at reset is the dataset's
//! `info.geodesic_distance`. Success: STOP with the geodesic distance to the goal below
//! `success_distance_m` (default 0.2 m, i.e. on the goal node, as in the SA² code).

use crate::acoustics::{AcousticConfig, AcousticRenderer, ListeningPoint};
use crate::agent::{Action, Pose, MAX_EPISODE_STEPS};
use crate::audio::hearing::Hearing;
use crate::audio::intensity::onset_intensity;
use crate::audio::library::SoundLibrary;
use crate::audio::noise::AudioNoise;
use crate::audio::spectrogram::PadMode;
use crate::audio::spectrogram::SpectrogramShape;
use crate::depth::{DepthConfig, DepthSensor};
use crate::digest::Fnv1a;
use crate::episode::{resolve_episode_cached, Episode, EpisodeError, ResolveCache, ResolvedEpisode};
use crate::location_target::{location_target, LocationTargetMode};
use crate::metrics::{EpisodeMetrics, EpisodeOutcome};
use crate::nav::{NodeId, UNREACHABLE};
use crate::rng::Pcg32;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Reward shaping constants (spec §1.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    pub slack: f32,
    pub distance_scale: f32,
    pub success: f32,
}

impl RewardConfig {
    /// AV-Nav: −0.01 per step, distance scale 1.0, +10 on success.
    pub const AV_NAV: RewardConfig = RewardConfig { slack: -0.01, distance_scale: 1.0, success: 10.0 };
    /// AV-WaN: distance scale 0.25.
    pub const AV_WAN: RewardConfig = RewardConfig { slack: -0.01, distance_scale: 0.25, success: 10.0 };
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig::AV_NAV
    }
}

/// In which order `reset` walks through the episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeOrder {
    /// Episodes in dataset order, wrapping around (evaluation).
    #[default]
    Sequential,
    /// A uniformly random episode at every reset, from the env's seeded RNG (training).
    Shuffled,
}

/// How the env renders what the agent hears.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AudioConfig {
    /// Off: every spectrogram is silent (depth-only runs and benchmarks).
    pub enabled: bool,
    /// Room acoustics, including the sample rate (16 kHz default, 44.1 kHz supported).
    pub acoustics: AcousticConfig,
    /// Noise added to the waveform before the spectrogram.
    pub noise: AudioNoise,
    /// Seed of that noise; each (source, receiver, heading) draws its own frozen noise, as the
    /// SoundSpaces cache does.
    pub noise_seed: u64,
    pub pad_mode: PadMode,
    /// Definition of the SA² location target.
    pub location_target: LocationTargetMode,
    /// Most spectrograms kept in the env's cache before it is cleared.
    pub cache_limit: u32,
}

impl Default for AudioConfig {
    fn default() -> Self {
        AudioConfig {
            enabled: true,
            acoustics: AcousticConfig::default(),
            noise: AudioNoise::None,
            noise_seed: 0,
            pad_mode: PadMode::default(),
            location_target: LocationTargetMode::default(),
            cache_limit: 20_000,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    pub depth: DepthConfig,
    pub audio: AudioConfig,
    pub reward: RewardConfig,
    pub success_distance_m: f32,
    pub max_episode_steps: u32,
    pub episode_order: EpisodeOrder,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            depth: DepthConfig::default(),
            audio: AudioConfig::default(),
            reward: RewardConfig::default(),
            success_distance_m: 0.2,
            max_episode_steps: MAX_EPISODE_STEPS,
            episode_order: EpisodeOrder::Sequential,
        }
    }
}

/// A sensor-noise condition of the paper's Table III: white noise on the received audio at an
/// SNR, Redwood depth noise, or both. The trainer's `eval --snr-db/--depth-noise`, the noise
/// table and the viewer's noise controls all apply a condition through [`SensorNoise::apply`],
/// so "30 dB + depth noise" means the same observations everywhere.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoise {
    /// Audio SNR in dB; `None` keeps the config's own audio noise (none, by default).
    pub snr_db: Option<f32>,
    /// Redwood depth noise (habitat-sim's model, noise multiplier 1.0, as SA² uses it).
    pub depth_noise: bool,
}

impl SensorNoise {
    /// No added noise: `apply` changes nothing.
    pub const CLEAN: SensorNoise = SensorNoise { snr_db: None, depth_noise: false };

    /// A condition; an SNR that is not a finite number of dB is an error.
    pub fn new(snr_db: Option<f32>, depth_noise: bool) -> Result<SensorNoise, crate::audio::noise::NoiseError> {
        if let Some(snr_db) = snr_db {
            AudioNoise::Snr { snr_db }.validate()?;
        }
        Ok(SensorNoise { snr_db, depth_noise })
    }

    /// Puts this condition into `config`: the audio noise at `snr_db` (frozen per pose, from
    /// the config's `noise_seed`) and the default Redwood depth noise.
    pub fn apply(&self, config: &mut EnvConfig) {
        if let Some(snr_db) = self.snr_db {
            config.audio.noise = AudioNoise::Snr { snr_db };
        }
        if self.depth_noise {
            config.depth.noise = Some(crate::depth::DepthNoise::default());
        }
    }

    /// The condition `config` is in: its SNR when its audio noise is [`AudioNoise::Snr`], and
    /// whether it has depth noise (what a report records of the env it was evaluated in).
    pub fn of_config(config: &EnvConfig) -> SensorNoise {
        let snr_db = match config.audio.noise {
            AudioNoise::Snr { snr_db } => Some(snr_db),
            _ => None,
        };
        SensorNoise { snr_db, depth_noise: config.depth.noise.is_some() }
    }

    /// How the condition reads in tables and on the page: `clean`, `30 dB`,
    /// `clean + depth noise`, `30 dB + depth noise`.
    pub fn label(&self) -> String {
        let audio = match self.snr_db {
            Some(db) => format!("{db} dB"),
            None => "clean".to_string(),
        };
        if self.depth_noise {
            format!("{audio} + depth noise")
        } else {
            audio
        }
    }
}

/// A dense f32 tensor, shared without copying (observations come from caches).
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    /// Height × width × channels, SoundSpaces layout.
    pub shape: [u32; 3],
    pub data: Arc<[f32]>,
}

/// One observation: named tensors.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// `depth`: H×W×1 in [0, 1] (or metres when not normalised).
    pub depth: Tensor,
    /// `spectrogram`: 65×26×2 at 16 kHz (65×69×2 at 44.1 kHz), log1p-magnitude, channels
    /// left/right last.
    pub spectrogram: Tensor,
}

impl Observation {
    /// The tensors by their SoundSpaces sensor names.
    pub fn named(&self) -> Vec<(&'static str, &Tensor)> {
        vec![("depth", &self.depth), ("spectrogram", &self.spectrogram)]
    }
}

/// What `reset` and `step` tell besides the observation. Privileged fields (pose, goal,
/// shortest-path action) are for oracles, metrics and viewers — never policy inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct StepInfo {
    /// Index of the current episode in the env's list.
    pub episode_index: u32,
    /// Actions taken so far in this episode.
    pub step: u32,
    pub pose: Pose,
    pub goal: NodeId,
    pub distance_to_goal_m: f32,
    /// The last MOVE_FORWARD was blocked.
    pub collision: bool,
    /// The action a shortest-path oracle would take now.
    pub shortest_path_action: Action,
    /// Set on the step that ends the episode.
    pub episode_metrics: Option<EpisodeMetrics>,
    /// SA² classifier target: the episode sound's id among the training categories
    /// (`None` for sounds outside the training set, e.g. unheard ones).
    pub sound_class_id: Option<u32>,
    /// SA² location-predictor target for the current pose: `[sin yaw, cos yaw, sin pitch]` of
    /// the source in the agent's frame (see [`crate::location_target`]).
    pub location_target: [f32; 3],
    /// SoundSpaces' `intensity` sensor at the current pose (spec §4.2; see
    /// [`crate::audio::intensity`]): what AV-WaN's acoustic map records. Kept out of
    /// [`Observation`] so the primitive env's policy inputs stay `depth` and `spectrogram`;
    /// 0 when audio is off or the episode has no sound.
    pub intensity: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    pub observation: Observation,
    pub reward: f32,
    /// The agent called STOP.
    pub terminated: bool,
    /// The step limit was reached.
    pub truncated: bool,
    pub info: StepInfo,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    #[error("the environment has no episodes")]
    NoEpisodes,
    #[error("episode {episode_id}: scene \"{scene_id}\" is not among the loaded scenes")]
    UnknownScene { episode_id: String, scene_id: String },
    #[error(transparent)]
    Episode(#[from] EpisodeError),
    #[error("invalid env config: {0}")]
    Config(String),
    #[error("{file}: episodes[{index}].info.sound: unknown sound \"{sound}\" (not in the sound library)")]
    UnknownSound { file: String, index: u32, sound: String },
}

struct Running {
    episode_index: u32,
    pose: Pose,
    steps: u32,
    previous_distance_m: f32,
    path_length_m: f32,
    collision: bool,
    done: bool,
    /// Intensity of the latest observation.
    intensity: f32,
}

/// Per-goal tables, reused across episodes with the same goal.
struct GoalTables {
    hops: Vec<u32>,
    oracle_costs: Vec<u64>,
}

/// The AudioGoal environment over one or more scenes.
pub struct AudioGoalEnv {
    config: EnvConfig,
    scenes: Vec<Arc<Scene>>,
    depth: Vec<DepthSensor>,
    episodes: Vec<ResolvedEpisode>,
    rng: Pcg32,
    cursor: u32,
    running: Option<Running>,
    goal_tables: BTreeMap<(u32, u32), Arc<GoalTables>>,
    current_tables: Option<Arc<GoalTables>>,
    silent_spectrogram: Tensor,
    library: Arc<SoundLibrary>,
    /// Library id and variant of each episode's sound.
    episode_sounds: Vec<Option<(u32, u32)>>,
    renderers: Vec<Option<AcousticRenderer>>,
    hearing: Hearing,
    /// Rendered spectrograms by source and pose slot (`node · 4 + heading`). Keyed per slot:
    /// a per-source table of every node's slots was mostly empty (episodes last a few steps
    /// early in training) and cost a zeroed allocation per episode.
    spectrograms: BTreeMap<PoseKey, HeardPose>,
    /// What the headings at the last rendered node share (paths, late tail): kept while the
    /// agent turns on that node, so each heading costs only its own early part.
    last_point: Option<(SourceKey, NodeId, ListeningPoint)>,
    /// What the audio caches saved so far (counts only; they never change an observation).
    cache_stats: AudioCacheStats,
    /// The waveform of the last pose heard without its spectrogram ([`Sensing::MapOnly`]), so
    /// that asking for that pose's spectrogram next costs only the STFT.
    unheard_waveform: Option<(PoseKey, [Vec<f32>; 2])>,
}

/// How much of the observation a step computes. AV-WaN's planner takes up to 10 primitive steps
/// between two decisions, and the map update of those steps reads only the depth and the
/// `intensity` sensor; the policy sees the spectrogram only at the decision. Skipping the STFT
/// there changes no observation the policy or the maps receive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensing {
    /// Depth, spectrogram and intensity.
    Full,
    /// Depth and intensity; the observation's spectrogram is left empty (shape `[0, 0, 0]`).
    /// [`AudioGoalEnv::spectrogram_here`] gives the current pose's spectrogram afterwards.
    MapOnly,
}

/// How often an env's audio caches answered, since it was built: the spectrogram cache per
/// (source, pose), and the node's shared acoustics kept while the agent turns on a node. A cold
/// step pays for a spectrogram (a convolution and an STFT) and the RIR of the heading it faces,
/// and on a new node for the node's paths and late tail.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AudioCacheStats {
    pub spectrogram_hits: u64,
    pub spectrogram_misses: u64,
    /// Misses whose node's paths and late tail were already computed (the agent turned on the
    /// spot).
    pub rir_reuses: u64,
    /// Misses that computed a node's paths and late tail.
    pub rir_renders: u64,
    /// Poses heard for their intensity only ([`Sensing::MapOnly`]): a waveform without the STFT.
    pub spectrograms_skipped: u64,
}

/// What is heard at one pose: the `spectrogram` observation and the `intensity` sensor, both
/// from the same (frozen-noise) waveform. The spectrogram is `None` while the pose was heard
/// for its intensity only ([`Sensing::MapOnly`]).
#[derive(Clone, Debug)]
struct HeardPose {
    spectrogram: Option<Arc<[f32]>>,
    intensity: f32,
}

/// One sound source of one episode setup: scene, sound, variant, position bits.
type SourceKey = (u32, u32, u32, [u32; 3]);
/// A source heard at one pose slot (`node · 4 + heading`).
type PoseKey = (SourceKey, u32);

impl AudioGoalEnv {
    /// Builds the env; every episode is validated against its scene. `file` names the episode
    /// source in errors.
    pub fn new(
        scenes: Vec<Arc<Scene>>,
        episodes: &[Episode],
        config: EnvConfig,
        file: &str,
    ) -> Result<AudioGoalEnv, EnvError> {
        AudioGoalEnv::with_library(scenes, Arc::new(SoundLibrary::embedded()), episodes, config, file)
    }

    /// Like [`AudioGoalEnv::new`] with an explicit (shared) sound library.
    pub fn with_library(
        scenes: Vec<Arc<Scene>>,
        library: Arc<SoundLibrary>,
        episodes: &[Episode],
        config: EnvConfig,
        file: &str,
    ) -> Result<AudioGoalEnv, EnvError> {
        if episodes.is_empty() {
            return Err(EnvError::NoEpisodes);
        }
        if !(config.success_distance_m.is_finite() && config.success_distance_m >= 0.0) {
            return Err(EnvError::Config(format!("success_distance_m = {}", config.success_distance_m)));
        }
        if config.max_episode_steps == 0 {
            return Err(EnvError::Config("max_episode_steps must be > 0".into()));
        }
        let by_name: BTreeMap<&str, u32> = scenes.iter().enumerate().map(|(i, s)| (s.name(), i as u32)).collect();
        let mut resolved = Vec::with_capacity(episodes.len());
        let mut cache = ResolveCache::default();
        for (i, e) in episodes.iter().enumerate() {
            let &si = by_name.get(e.scene_id.as_str()).ok_or_else(|| EnvError::UnknownScene {
                episode_id: e.episode_id.clone(),
                scene_id: e.scene_id.clone(),
            })?;
            resolved.push(resolve_episode_cached(
                &scenes[si as usize],
                si,
                e,
                file,
                &format!("episodes[{i}]"),
                &mut cache,
            )?);
        }
        let mut episode_sounds = Vec::with_capacity(episodes.len());
        for (i, e) in episodes.iter().enumerate() {
            episode_sounds.push(match &e.info.sound {
                None => None,
                Some(name) => {
                    let id = library.find(name).ok_or_else(|| EnvError::UnknownSound {
                        file: file.to_string(),
                        index: i as u32,
                        sound: name.clone(),
                    })?;
                    Some((id, e.info.sound_variant.unwrap_or(0)))
                }
            });
        }
        config.audio.noise.validate().map_err(|e| EnvError::Config(e.to_string()))?;
        // Fail early on a bad acoustic config; renderers themselves are built per scene on use.
        let first_renderer = if config.audio.enabled {
            Some(
                AcousticRenderer::new(&scenes[resolved[0].scene_index as usize], config.audio.acoustics.clone())
                    .map_err(|e| EnvError::Config(e.to_string()))?,
            )
        } else {
            None
        };
        let mut renderers: Vec<Option<AcousticRenderer>> = scenes.iter().map(|_| None).collect();
        if let Some(r) = first_renderer {
            renderers[resolved[0].scene_index as usize] = Some(r);
        }
        let depth = scenes
            .iter()
            .map(|_| DepthSensor::new(config.depth.clone()).map_err(|e| EnvError::Config(e.to_string())))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(AudioGoalEnv {
            config: config.clone(),
            scenes,
            depth,
            episodes: resolved,
            rng: Pcg32::new(0, 0),
            cursor: 0,
            running: None,
            goal_tables: BTreeMap::new(),
            current_tables: None,
            library,
            episode_sounds,
            renderers,
            hearing: Hearing::new(config.audio.pad_mode),
            spectrograms: BTreeMap::new(),
            last_point: None,
            cache_stats: AudioCacheStats::default(),
            unheard_waveform: None,
            silent_spectrogram: {
                let shape = SpectrogramShape::binaural_one_second(config.audio.acoustics.sample_rate_hz);
                Tensor {
                    shape: [shape.freq_bins as u32, shape.frames as u32, shape.channels as u32],
                    data: vec![0.0; shape.len()].into(),
                }
            },
        })
    }

    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    pub fn episodes(&self) -> &[ResolvedEpisode] {
        &self.episodes
    }

    pub fn scenes(&self) -> &[Arc<Scene>] {
        &self.scenes
    }

    /// The scene of the current (or, before the first reset, the first) episode.
    pub fn current_scene(&self) -> &Arc<Scene> {
        let i = self.running.as_ref().map_or(0, |r| r.episode_index);
        &self.scenes[self.episodes[i as usize].scene_index as usize]
    }

    pub fn current_episode(&self) -> Option<&ResolvedEpisode> {
        self.running.as_ref().map(|r| &self.episodes[r.episode_index as usize])
    }

    /// Starts the next episode (by [`EpisodeOrder`]). A seed re-seeds the env's RNG and
    /// rewinds the sequential cursor, as Gymnasium's `reset(seed=…)` does.
    pub fn reset(&mut self, seed: Option<u64>) -> (Observation, StepInfo) {
        if let Some(seed) = seed {
            self.rng = Pcg32::new(seed, 0xe5e7);
            self.cursor = 0;
        }
        let n = self.episodes.len() as u32;
        let index = match self.config.episode_order {
            EpisodeOrder::Sequential => {
                let i = self.cursor % n;
                self.cursor = (i + 1) % n;
                i
            }
            EpisodeOrder::Shuffled => self.rng.below(n),
        };
        self.reset_to(index)
    }

    /// Starts episode `index` (taken modulo the number of episodes).
    pub fn reset_to(&mut self, index: u32) -> (Observation, StepInfo) {
        let index = index % self.episodes.len() as u32;
        let ep = &self.episodes[index as usize];
        let key = (ep.scene_index, ep.goal.0);
        let tables = match self.goal_tables.get(&key) {
            Some(t) => t.clone(),
            None => {
                let nav = &self.scenes[ep.scene_index as usize].nav;
                let t = Arc::new(GoalTables {
                    hops: nav.hops_from(ep.goal),
                    oracle_costs: nav.oracle_costs_to_goal(ep.goal),
                });
                // Bounded: goals of a dataset are few compared with its episodes.
                if self.goal_tables.len() > 4096 {
                    self.goal_tables.clear();
                }
                self.goal_tables.insert(key, t.clone());
                t
            }
        };
        self.current_tables = Some(tables);
        self.running = Some(Running {
            episode_index: index,
            pose: ep.start,
            steps: 0,
            previous_distance_m: ep.episode.info.geodesic_distance,
            path_length_m: 0.0,
            collision: false,
            done: false,
            intensity: 0.0,
        });
        (self.observe(Sensing::Full), self.info(None))
    }

    /// The geodesic distance from `node` to the current episode's goal, metres (∞ where
    /// unreachable): what a step's `distance_to_goal_m` reports there.
    pub fn distance_to_goal_m(&self, node: NodeId) -> f32 {
        self.distance_m(node)
    }

    fn distance_m(&self, node: NodeId) -> f32 {
        let hops = self.current_tables.as_ref().map_or(UNREACHABLE, |t| t.hops[node.index()]);
        if hops == UNREACHABLE {
            f32::INFINITY
        } else {
            hops as f32 * self.current_scene().grid_m()
        }
    }

    fn observe(&mut self, sensing: Sensing) -> Observation {
        let Some(r) = &self.running else { unreachable!("observe before reset") };
        let scene_index = self.episodes[r.episode_index as usize].scene_index as usize;
        let pose = r.pose;
        let scene = &self.scenes[scene_index];
        let data = self.depth[scene_index].observe(scene, pose);
        let depth_shape = [self.config.depth.height, self.config.depth.width, 1];
        let (spectrogram, intensity) = self.hear_at(scene_index as u32, pose, sensing);
        if let Some(r) = self.running.as_mut() {
            r.intensity = intensity;
        }
        Observation { depth: Tensor { shape: depth_shape, data }, spectrogram }
    }

    /// The spectrogram at the current pose, as a [`Sensing::Full`] step there observes it: what
    /// a [`Sensing::MapOnly`] step left out (silent before the first reset).
    pub fn spectrogram_here(&mut self) -> Tensor {
        let Some(r) = &self.running else { return self.silent_spectrogram.clone() };
        let scene_index = self.episodes[r.episode_index as usize].scene_index;
        let pose = r.pose;
        self.hear_at(scene_index, pose, Sensing::Full).0
    }

    /// What the audio caches have saved since the env was built.
    pub fn audio_cache_stats(&self) -> AudioCacheStats {
        self.cache_stats
    }

    /// The library this env draws its sounds from.
    pub fn library(&self) -> &Arc<SoundLibrary> {
        &self.library
    }

    /// The current episode's sound as (library id, variant), if it has one.
    pub fn current_sound(&self) -> Option<(u32, u32)> {
        self.running.as_ref().and_then(|r| self.episode_sounds[r.episode_index as usize])
    }

    fn renderer(&mut self, scene_index: u32) -> &AcousticRenderer {
        let si = scene_index as usize;
        if self.renderers[si].is_none() {
            let scene = &self.scenes[si];
            let built = match self.renderers.iter().flatten().next() {
                Some(existing) => existing.for_scene(scene),
                // The config was validated in `with_library`, so this cannot fail.
                None => match AcousticRenderer::new(scene, self.config.audio.acoustics.clone()) {
                    Ok(r) => r,
                    Err(e) => unreachable!("acoustic config validated at construction: {e}"),
                },
            };
            self.renderers[si] = Some(built);
        }
        match &self.renderers[si] {
            Some(r) => r,
            None => unreachable!(),
        }
    }

    /// The spectrogram and intensity at `pose` for the current episode's sound, from the cache
    /// or rendered; with [`Sensing::MapOnly`] the spectrogram is left empty (and not computed).
    fn hear_at(&mut self, scene_index: u32, pose: Pose, sensing: Sensing) -> (Tensor, f32) {
        let Some(r) = &self.running else { unreachable!("observe before reset") };
        let ep_index = r.episode_index as usize;
        let (Some((sound, variant)), true) = (self.episode_sounds[ep_index], self.config.audio.enabled) else {
            return (self.silent_spectrogram.clone(), 0.0);
        };
        let source = self.episodes[ep_index].source_position;
        let key: SourceKey =
            (scene_index, sound, variant, [source.x.to_bits(), source.y.to_bits(), source.z.to_bits()]);
        let slot = pose.node.0 * 4 + pose.rotation.quarter_turns();
        let shape = self.silent_spectrogram.shape;
        let pose_key = (key, slot);
        let not_observed = || Tensor { shape: [0, 0, 0], data: Arc::from([]) };
        if let Some(heard) = self.spectrograms.get(&pose_key) {
            let intensity = heard.intensity;
            match (&heard.spectrogram, sensing) {
                (Some(spectrogram), Sensing::Full) => {
                    self.cache_stats.spectrogram_hits += 1;
                    return (Tensor { shape, data: spectrogram.clone() }, intensity);
                }
                (_, Sensing::MapOnly) => {
                    self.cache_stats.spectrogram_hits += 1;
                    return (not_observed(), intensity);
                }
                (None, Sensing::Full) => {
                    // Usually the pose a map-only step just heard: its waveform is kept.
                    if let Some((kept_key, [left, right])) = self.unheard_waveform.take() {
                        if kept_key == pose_key {
                            self.cache_stats.spectrogram_hits += 1;
                            let data: Arc<[f32]> = self.hearing.spectrogram(&left, &right).into();
                            self.spectrograms
                                .insert(pose_key, HeardPose { spectrogram: Some(data.clone()), intensity });
                            return (Tensor { shape, data }, intensity);
                        }
                    }
                    // Otherwise render it again below (same seed, same bits).
                }
            }
        }
        match sensing {
            Sensing::Full => self.cache_stats.spectrogram_misses += 1,
            Sensing::MapOnly => self.cache_stats.spectrograms_skipped += 1,
        }
        let sample_rate_hz = self.config.audio.acoustics.sample_rate_hz;
        let Some(clip) = self.library.clip(sound, variant, sample_rate_hz) else {
            return (self.silent_spectrogram.clone(), 0.0);
        };
        let noise = self.config.audio.noise;
        let noise_seed = self.config.audio.noise_seed;
        // The four headings of a node share their acoustic paths and late tail: compute those once
        // and keep them while the agent turns on that node; render only the heading it faces
        // (the same bits as rendering all four, without the headings never faced).
        let point_fresh = matches!(&self.last_point, Some((k, n, _)) if *k == key && *n == pose.node);
        if point_fresh {
            self.cache_stats.rir_reuses += 1;
        } else {
            self.cache_stats.rir_renders += 1;
            let point = self.renderer(scene_index).listening_point(source, pose.node);
            self.last_point = Some((key, pose.node, point));
        }
        let Some((_, _, point)) = &self.last_point else { unreachable!("just filled") };
        let renderer = match &self.renderers[scene_index as usize] {
            Some(r) => r,
            None => unreachable!("built by the listening point above or on an earlier miss"),
        };
        let rir = renderer.render_heading(point, pose.rotation);
        let mut h = Fnv1a::default();
        for v in [key.0, key.1, key.2, key.3[0], key.3[1], key.3[2], pose.node.0, pose.rotation.quarter_turns()] {
            h.u32(v);
        }
        let mut rng = Pcg32::new(noise_seed ^ h.finish(), 0xa0d1);
        let [left, right] = self.hearing.waveform(&clip, &rir, noise, &mut rng);
        let intensity = onset_intensity(&left, &right);
        if self.spectrograms.len() >= self.config.audio.cache_limit as usize {
            self.spectrograms.clear();
        }
        match sensing {
            Sensing::Full => {
                let data: Arc<[f32]> = self.hearing.spectrogram(&left, &right).into();
                self.spectrograms.insert(pose_key, HeardPose { spectrogram: Some(data.clone()), intensity });
                (Tensor { shape, data }, intensity)
            }
            Sensing::MapOnly => {
                self.spectrograms.insert(pose_key, HeardPose { spectrogram: None, intensity });
                self.unheard_waveform = Some((pose_key, [left, right]));
                (not_observed(), intensity)
            }
        }
    }

    fn info(&self, episode_metrics: Option<EpisodeMetrics>) -> StepInfo {
        let Some(r) = &self.running else { unreachable!("info before reset") };
        let ep = &self.episodes[r.episode_index as usize];
        let scene = &self.scenes[ep.scene_index as usize];
        let shortest_path_action = match &self.current_tables {
            Some(t) => scene.nav.oracle_action(r.pose, ep.goal, &t.oracle_costs),
            None => Action::Stop,
        };
        StepInfo {
            episode_index: r.episode_index,
            step: r.steps,
            pose: r.pose,
            goal: ep.goal,
            distance_to_goal_m: self.distance_m(r.pose.node),
            collision: r.collision,
            shortest_path_action,
            episode_metrics,
            sound_class_id: self.episode_sounds[r.episode_index as usize]
                .and_then(|(id, _)| self.library.train_class_id(id)),
            location_target: location_target(
                self.config.audio.location_target,
                scene.nav.position(r.pose.node),
                r.pose.rotation,
                ep.source_position,
            ),
            intensity: r.intensity,
        }
    }

    /// Applies `action`. Stepping a finished episode (or before any reset) resets first.
    pub fn step(&mut self, action: Action) -> StepResult {
        self.step_sensing(action, Sensing::Full)
    }

    /// [`AudioGoalEnv::step`], observing only what `sensing` asks for.
    pub fn step_sensing(&mut self, action: Action, sensing: Sensing) -> StepResult {
        if self.running.as_ref().is_none_or(|r| r.done) {
            self.reset(None);
        }
        let scene = self.current_scene().clone();
        let cfg = self.config.clone();
        let Some(r) = self.running.as_mut() else { unreachable!() };
        r.steps += 1;
        r.collision = false;
        let mut terminated = false;
        match action {
            Action::Stop => terminated = true,
            Action::MoveForward => match scene.nav.forward(r.pose.node, r.pose.rotation) {
                Some(next) => {
                    r.path_length_m += (scene.nav.position(next) - scene.nav.position(r.pose.node)).length();
                    r.pose.node = next;
                }
                None => r.collision = true,
            },
            Action::TurnLeft => r.pose.rotation = r.pose.rotation.left(),
            Action::TurnRight => r.pose.rotation = r.pose.rotation.right(),
        }
        let node = r.pose.node;
        let distance = self.distance_m(node);
        let Some(r) = self.running.as_mut() else { unreachable!() };
        let success = terminated && distance < cfg.success_distance_m;
        let mut reward = cfg.reward.slack + cfg.reward.distance_scale * (r.previous_distance_m - distance);
        if success {
            reward += cfg.reward.success;
        }
        r.previous_distance_m = distance;
        let truncated = !terminated && r.steps >= cfg.max_episode_steps;
        let mut metrics = None;
        if terminated || truncated {
            r.done = true;
            let ep = &self.episodes[r.episode_index as usize];
            let start_distance_m =
                self.current_tables.as_ref().map_or(0.0, |t| t.hops[ep.start.node.index()] as f32 * scene.grid_m());
            metrics = Some(EpisodeMetrics::from_outcome(&EpisodeOutcome {
                success,
                start_distance_m,
                final_distance_m: distance,
                dataset_geodesic_m: ep.episode.info.geodesic_distance,
                path_length_m: r.path_length_m,
                min_actions: ep.episode.info.num_action,
                actions_taken: r.steps,
            }));
        }
        let observation = self.observe(sensing);
        StepResult { observation, reward, terminated, truncated, info: self.info(metrics) }
    }
}
