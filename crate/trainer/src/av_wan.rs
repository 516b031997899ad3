//! The AV-WaN actor-critic (spec §4.1): an audio CNN on the spectrogram, a CNN on the
//! egocentric geometric map `gm` (max-pooled first when `model.geometric_map_pool` > 1, a CPU
//! deviation) and one on the acoustic map `am`, concatenated
//! `[audio, gm, am]` into the single-layer GRU ([`FusedGru`]), whose output feeds a masked actor
//! over the 81 waypoints and a critic, plus the optional SA² heads ([`crate::sa2`]: the
//! classifier behind the GRL on the audio embedding, the location predictor on the GRU output,
//! as on AV-Nav, spec §6.1). Depth is not encoded: it only feeds the maps (in the simulator).
//!
//! The actor is CategoricalNetWithMask: `softmax(logits) ⊙ action_map`, renormalised. That is a
//! softmax over the free waypoints alone, so the network returns its logits with
//! [`MASKED_LOGIT_OFFSET`] added where the action map is 0 ([`masked_logits`]): sampling, the
//! log-probabilities and the entropy then see exactly the renormalised distribution, and the
//! exported graph computes the same three operations.

use crate::config::{Backbone, ConfigError, EncoderStyle, ModelConfig, TrainConfig};
use crate::geometry::{audio_convs, geometric_map_convs, ConvGeometry, ACOUSTIC_MAP_CONVS};
use crate::layers::{new_linear, tensor4, to_vec, LinearInit};
use crate::model::{ConvEncoder, FusedGru, Patches, PolicyForward, ShapeError};
use crate::sa2::{AudioClassifier, LocationPredictor};
use burn::module::Module;
use burn::nn::Linear;
use burn::tensor::{Device, Tensor};
use sasavan_sim::audio::spectrogram::SpectrogramShape;
use sasavan_sim::maps::MapConfig;
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::{WAYPOINT_COUNT, WAYPOINT_SIDE};

/// The actor's outputs: one per waypoint of the 9 × 9 lattice.
pub const NUM_WAYPOINTS: usize = WAYPOINT_COUNT as usize;
/// Added to the logit of a waypoint the action map rules out: its probability is then exactly 0
/// in f32 (and its `p · log p` term of the entropy 0, not NaN as with −∞).
pub const MASKED_LOGIT_OFFSET: f32 = -1e9;
/// Geometric-map channels (obstacle, explored).
pub const GEOMETRIC_MAP_CHANNELS: usize = 2;

/// Input sizes of the AV-WaN network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WaypointShapes {
    /// Side of the egocentric geometric map `gm` (S × S × 2).
    pub geometric_map_side: usize,
    /// Side of the egocentric acoustic map `am` (20 × 20 × 1).
    pub acoustic_map_side: usize,
    pub spectrogram_freq_bins: usize,
    pub spectrogram_frames: usize,
}

impl WaypointShapes {
    pub fn geometric_map_len(&self) -> usize {
        self.geometric_map_side * self.geometric_map_side * GEOMETRIC_MAP_CHANNELS
    }
    pub fn acoustic_map_len(&self) -> usize {
        self.acoustic_map_side * self.acoustic_map_side
    }
    pub fn spectrogram_len(&self) -> usize {
        self.spectrogram_freq_bins * self.spectrogram_frames * 2
    }
    /// The action map `[9, 9, 1]`.
    pub fn action_map_len(&self) -> usize {
        NUM_WAYPOINTS
    }
}

/// A config's `data.family`: AV-WaN's maps, lattice and the Direction Follower's K are per family.
pub fn family(config: &TrainConfig) -> Result<Family, ConfigError> {
    config.data.family.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| ConfigError::Invalid {
        file: "(config)".into(),
        field: "data.family",
        reason: e.to_string(),
    })
}

/// The maps of a config's family (spec §4.2: apartment 200 × 200 gm, house 400 × 400).
pub fn map_config(config: &TrainConfig) -> Result<MapConfig, ConfigError> {
    Ok(MapConfig::for_family(family(config)?))
}

/// The network's input sizes for a config: its family's maps and the 16 kHz spectrogram.
pub fn waypoint_shapes(config: &TrainConfig) -> Result<WaypointShapes, ConfigError> {
    let maps = map_config(config)?;
    let s = SpectrogramShape::binaural_one_second(16_000);
    Ok(WaypointShapes {
        geometric_map_side: maps.egocentric_cells as usize,
        acoustic_map_side: maps.acoustic_egocentric_cells as usize,
        spectrogram_freq_bins: s.freq_bins,
        spectrogram_frames: s.frames,
    })
}

/// A fresh AV-WaN network for `config` (whose `model.backbone` is `av_wan`), on `device`: the
/// AV-WaN counterpart of [`crate::model::build_model`].
pub fn build_av_wan(config: &TrainConfig, device: &Device) -> Result<AvWanNet, ConfigError> {
    let invalid = |field: &'static str, reason: String| ConfigError::Invalid { file: "(config)".into(), field, reason };
    if config.model.backbone != Backbone::AvWan {
        return Err(invalid("model.backbone", "an AV-WaN network needs backbone = \"av_wan\"".into()));
    }
    let mut model = AvWanNet::new(
        &config.model,
        waypoint_shapes(config)?,
        config.sa2.classifier,
        config.sa2.location_predictor,
        config.run.seed,
        device,
    )
    .map_err(|e| {
        let field = match e {
            ShapeError::NoClasses => "model.num_classes",
            ShapeError::InputTooSmall { .. } => "data.family",
        };
        invalid(field, e.to_string())
    })?;
    if let Some(c) = model.classifier.as_mut() {
        c.spectral_norm = config.sa2.classifier_spectral_norm;
    }
    // SA²'s map CNN is the upstream one (spec §4.1): spectral norm on the audio encoder only.
    model.audio_encoder.spectral_norm = config.model.encoder_spectral_norm;
    Ok(model)
}

/// `logits` `[B, 81]` with [`MASKED_LOGIT_OFFSET`] added where `action_map` `[B, 81]` is 0.
pub fn masked_logits(logits: Tensor<2>, action_map: Tensor<2>) -> Tensor<2> {
    logits + action_map.sub_scalar(1.0).mul_scalar(-MASKED_LOGIT_OFFSET)
}

/// The first-convolution patches of a batch of observations, for the three encoders, and the
/// action maps `[B, 81]`.
#[derive(Clone, Debug)]
pub struct WaypointPatches {
    pub spectrogram: Patches,
    pub geometric_map: Patches,
    pub acoustic_map: Patches,
    pub action_map: Tensor<2>,
}

/// The AV-WaN network with optional SA² heads.
#[derive(Module, Debug)]
pub struct AvWanNet {
    pub audio_encoder: ConvEncoder,
    pub geometric_map_encoder: ConvEncoder,
    pub acoustic_map_encoder: ConvEncoder,
    pub gru: FusedGru,
    /// `[H, 81]`, before the mask.
    pub actor: Linear,
    pub critic: Linear,
    pub classifier: Option<AudioClassifier>,
    pub location_predictor: Option<LocationPredictor>,
    #[module(skip)]
    pub shapes: WaypointShapes,
    /// `model.geometric_map_pool`: the geometric map is max-pooled k × k before its CNN, which
    /// was built for the pooled side ([`Self::geometric_map_encoder_side`]).
    #[module(skip)]
    pub geometric_map_pool: usize,
}

/// Max-pools channels-last maps `[B, S, S, C]` (flat, row-major) over k × k windows with
/// stride k: `[B, S/k, S/k, C]`. Max, so that a single obstacle cell marks its pooled cell.
/// `side` must be a multiple of `k` (the config checks `model.geometric_map_pool`).
///
/// Each output row first takes the elementwise maximum of its k input rows (contiguous, so
/// it vectorises), then the maximum over each window's k cells of that row.
pub fn max_pool_maps(data: &[f32], side: usize, channels: usize, k: usize) -> Vec<f32> {
    let pooled = side / k;
    let row_len = side * channels;
    let row_out = pooled * channels;
    let image_len = side * row_len;
    let batch = data.len().checked_div(image_len).unwrap_or(0);
    let mut out = vec![0.0f32; batch * pooled * row_out];
    let mut rows_max = vec![0.0f32; row_len];
    for (image, out_image) in data.chunks_exact(image_len).zip(out.chunks_exact_mut(pooled * row_out)) {
        for (rows, out_row) in image.chunks_exact(k * row_len).zip(out_image.chunks_exact_mut(row_out)) {
            rows_max.copy_from_slice(&rows[..row_len]);
            for row in rows[row_len..].chunks_exact(row_len) {
                for (m, &v) in rows_max.iter_mut().zip(row) {
                    *m = m.max(v);
                }
            }
            for (out_cell, window) in out_row.chunks_exact_mut(channels).zip(rows_max.chunks_exact(k * channels)) {
                out_cell.copy_from_slice(&window[..channels]);
                for cell in window[channels..].chunks_exact(channels) {
                    for (o, &v) in out_cell.iter_mut().zip(cell) {
                        *o = o.max(v);
                    }
                }
            }
        }
    }
    out
}

impl AvWanNet {
    /// A freshly initialised network, fully determined by `seed`. The audio encoder has
    /// `config.encoder_style` (SA²'s audio CNN on SA² runs); the map encoders are always the
    /// upstream ones (ReLU after the Linear, none after conv3).
    pub fn new(
        config: &ModelConfig,
        shapes: WaypointShapes,
        with_classifier: bool,
        with_location_predictor: bool,
        seed: u64,
        device: &Device,
    ) -> Result<AvWanNet, ShapeError> {
        if with_classifier && config.num_classes == 0 {
            return Err(ShapeError::NoClasses);
        }
        let mut rng = Pcg32::new(seed, 0x1420);
        let h = config.hidden_size;
        let (sf, st) = (shapes.spectrogram_freq_bins, shapes.spectrogram_frames);
        let audio_encoder = ConvEncoder::new(
            &mut rng,
            2,
            (sf, st),
            config.audio_channels,
            audio_convs(sf, st),
            h,
            config.encoder_style,
            device,
        )
        .ok_or(ShapeError::InputTooSmall { what: "spectrogram", h: sf, w: st })?;
        let pool = config.geometric_map_pool.max(1);
        let g = shapes.geometric_map_side / pool;
        let geometric_map_encoder = ConvEncoder::new(
            &mut rng,
            GEOMETRIC_MAP_CHANNELS,
            (g, g),
            config.map_channels,
            geometric_map_convs(g),
            h,
            EncoderStyle::AvNav,
            device,
        )
        .ok_or(ShapeError::InputTooSmall { what: "geometric map", h: g, w: g })?;
        let a = shapes.acoustic_map_side;
        let acoustic_map_encoder = ConvEncoder::new(
            &mut rng,
            1,
            (a, a),
            config.map_channels,
            ACOUSTIC_MAP_CONVS,
            h,
            EncoderStyle::AvNav,
            device,
        )
        .ok_or(ShapeError::InputTooSmall { what: "acoustic map", h: a, w: a })?;
        let gru = FusedGru::new(&mut rng, 3 * h, h, device);
        let actor = new_linear(&mut rng, h, NUM_WAYPOINTS, LinearInit::Orthogonal(0.01), device);
        let critic = new_linear(&mut rng, h, 1, LinearInit::Orthogonal(1.0), device);
        // The heads' streams are AV-Nav's: one place decides how a head is drawn from a seed.
        let classifier =
            with_classifier.then(|| AudioClassifier::new(&mut Pcg32::new(seed, 0x1418), h, config.num_classes, device));
        let location_predictor =
            with_location_predictor.then(|| LocationPredictor::new(&mut Pcg32::new(seed, 0x1419), h, device));
        Ok(AvWanNet {
            audio_encoder,
            geometric_map_encoder,
            acoustic_map_encoder,
            gru,
            actor,
            critic,
            classifier,
            location_predictor,
            shapes,
            geometric_map_pool: pool,
        })
    }

    /// The side of the map the geometric-map CNN sees: the input's, over the pooling factor.
    pub fn geometric_map_encoder_side(&self) -> usize {
        self.shapes.geometric_map_side / self.geometric_map_pool
    }

    /// `gm` `[B, S, S, 2]` as the geometric-map CNN takes it: max-pooled k × k when
    /// `model.geometric_map_pool` is k > 1 (on the host, before the im2col patches, so that
    /// those shrink k²-fold), unchanged at 1.
    pub fn pooled_geometric_map(&self, geometric_map: Tensor<4>) -> Tensor<4> {
        let k = self.geometric_map_pool;
        if k <= 1 {
            return geometric_map;
        }
        let [b, s, _, c] = geometric_map.dims();
        let device = geometric_map.device();
        tensor4(max_pool_maps(&to_vec(geometric_map), s, c, k), [b, s / k, s / k, c], &device)
    }

    pub fn hidden_size(&self) -> usize {
        self.gru.hidden_size
    }

    /// Parameters of the AV-WaN part alone (what spec §4.1's derived counts count).
    pub fn av_wan_param_count(&self) -> usize {
        self.audio_encoder.num_params()
            + self.geometric_map_encoder.num_params()
            + self.acoustic_map_encoder.num_params()
            + self.gru.num_params()
            + self.actor.num_params()
            + self.critic.num_params()
    }

    /// The encoders' first-convolution patches: `spectrogram` `[B, F, T, 2]`, `gm` `[B, S, S, 2]`
    /// (the full map: it is pooled here, [`Self::pooled_geometric_map`]), `am` `[B, 20, 20, 1]`
    /// (the observations' own layouts), and the action maps `[B, 81]`.
    pub fn observation_patches(
        &self,
        spectrogram: Tensor<4>,
        geometric_map: Tensor<4>,
        acoustic_map: Tensor<4>,
        action_map: Tensor<2>,
    ) -> WaypointPatches {
        self.pooled_observation_patches(spectrogram, self.pooled_geometric_map(geometric_map), acoustic_map, action_map)
    }

    /// [`Self::observation_patches`] of a geometric map already pooled (`[B, S/k, S/k, 2]`, as
    /// a rollout stores it).
    pub fn pooled_observation_patches(
        &self,
        spectrogram: Tensor<4>,
        pooled_geometric_map: Tensor<4>,
        acoustic_map: Tensor<4>,
        action_map: Tensor<2>,
    ) -> WaypointPatches {
        WaypointPatches {
            spectrogram: self.audio_encoder.input_patches(spectrogram),
            geometric_map: self.geometric_map_encoder.input_patches(pooled_geometric_map),
            acoustic_map: self.acoustic_map_encoder.input_patches(acoustic_map),
            action_map,
        }
    }

    /// The GRU input projection of the three encodings, concatenated `[audio, gm, am]` (the
    /// reference's order, which the export follows).
    fn gru_input(&self, audio: Tensor<2>, gm: Tensor<2>, am: Tensor<2>) -> Tensor<2> {
        self.gru.input.forward(Tensor::cat(vec![audio, gm, am], 1))
    }

    pub(crate) fn heads(
        &self,
        features: Tensor<2>,
        audio_embedding: Tensor<2>,
        action_map: Tensor<2>,
    ) -> PolicyForward {
        PolicyForward {
            logits: masked_logits(self.actor.forward(features.clone()), action_map),
            value: self.critic.forward(features.clone()),
            features,
            audio_embedding,
        }
    }

    /// One decision for N envs: `h` `[N, H]` is multiplied by `mask` `[N, 1]` first. Returns the
    /// masked logits `[N, 81]`.
    pub fn step(
        &self,
        spectrogram: Tensor<4>,
        geometric_map: Tensor<4>,
        acoustic_map: Tensor<4>,
        action_map: Tensor<2>,
        h: Tensor<2>,
        mask: Tensor<2>,
    ) -> PolicyForward {
        let pooled = self.pooled_geometric_map(geometric_map);
        self.step_pooled(spectrogram, pooled, acoustic_map, action_map, h, mask)
    }

    /// [`Self::step`] on a geometric map already pooled (`[N, S/k, S/k, 2]`, as a rollout
    /// stores it).
    pub fn step_pooled(
        &self,
        spectrogram: Tensor<4>,
        pooled_geometric_map: Tensor<4>,
        acoustic_map: Tensor<4>,
        action_map: Tensor<2>,
        h: Tensor<2>,
        mask: Tensor<2>,
    ) -> PolicyForward {
        let (audio, (gm, am)) = rayon::join(
            || self.audio_encoder.forward(spectrogram),
            || {
                rayon::join(
                    || self.geometric_map_encoder.forward(pooled_geometric_map),
                    || self.acoustic_map_encoder.forward(acoustic_map),
                )
            },
        );
        let x_proj = self.gru_input(audio.clone(), gm, am);
        let h = self.gru.step(x_proj, h * mask);
        self.heads(h, audio, action_map)
    }

    /// The encoders and the GRU input projection of a segment's patches: (audio embedding,
    /// `x_proj`).
    pub(crate) fn encode(&self, patches: WaypointPatches) -> (Tensor<2>, Tensor<2>) {
        let audio = self.audio_encoder.forward_patches(patches.spectrogram);
        let gm = self.geometric_map_encoder.forward_patches(patches.geometric_map);
        let am = self.acoustic_map_encoder.forward_patches(patches.acoustic_map);
        let x_proj = self.gru_input(audio.clone(), gm, am);
        (audio, x_proj)
    }

    /// A whole rollout segment, step-major (`index = t · N + n`), as
    /// [`crate::model::AvNavNet::evaluate_sequence`].
    pub fn evaluate_sequence(
        &self,
        patches: WaypointPatches,
        h0: Tensor<2>,
        masks: Tensor<2>,
        steps: usize,
        envs: usize,
    ) -> PolicyForward {
        let action_map = patches.action_map.clone();
        let (audio, x_proj) = self.encode(patches);
        self.heads(self.gru.sequence(x_proj, h0, masks, steps, envs), audio, action_map)
    }

    /// Forward FLOPs of one decision (multiply-adds × 2), for the benchmark's GFLOP/s.
    pub fn forward_flops_per_sample(&self) -> f64 {
        let conv_macs = |enc: &ConvEncoder, c_in: usize, (h, w): (usize, usize)| {
            let mut macs = 0.0;
            let (mut h, mut w, mut c) = (h, w, c_in);
            for conv in &enc.convs {
                let g = ConvGeometry { kernel: conv.kernel_size[0], stride: conv.stride[0] };
                let co = conv.weight.dims()[0];
                h = (h - g.kernel) / g.stride + 1;
                w = (w - g.kernel) / g.stride + 1;
                macs += (h * w * co * c * g.kernel * g.kernel) as f64;
                c = co;
            }
            macs + enc.linear.num_params() as f64
        };
        let s = &self.shapes;
        let hs = self.hidden_size() as f64;
        let mut macs = conv_macs(&self.audio_encoder, 2, (s.spectrogram_freq_bins, s.spectrogram_frames))
            + conv_macs(
                &self.geometric_map_encoder,
                GEOMETRIC_MAP_CHANNELS,
                (self.geometric_map_encoder_side(), self.geometric_map_encoder_side()),
            )
            + conv_macs(&self.acoustic_map_encoder, 1, (s.acoustic_map_side, s.acoustic_map_side))
            + 3.0 * hs * (3.0 * hs + hs)
            + (NUM_WAYPOINTS + 1) as f64 * hs;
        if let Some(c) = &self.classifier {
            macs += c.num_params() as f64;
        }
        if let Some(l) = &self.location_predictor {
            macs += l.num_params() as f64;
        }
        2.0 * macs
    }
}

const _: () = assert!(WAYPOINT_SIDE as usize * WAYPOINT_SIDE as usize == NUM_WAYPOINTS);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::tensor2;

    fn shapes(gm: usize, frames: usize) -> WaypointShapes {
        WaypointShapes {
            geometric_map_side: gm,
            acoustic_map_side: 20,
            spectrogram_freq_bins: 65,
            spectrogram_frames: frames,
        }
    }

    /// Spec §4.1's derived counts: Replica (200 × 200 gm, 65 × 69 spectrogram) 11,156,210; MP3D
    /// (400 × 400, 65 × 26) 5,552,434. With the SA² heads, the heads' own counts (spec §6.1).
    #[test]
    fn paper_network_has_the_reference_parameter_counts() {
        let device = Device::flex();
        let paper = ModelConfig { num_classes: 73, ..ModelConfig::av_wan_paper() };
        let replica = AvWanNet::new(&paper, shapes(200, 69), true, true, 0, &device).unwrap();
        assert_eq!(replica.av_wan_param_count(), 11_156_210);
        assert_eq!(replica.num_params(), 11_156_210 + 436_297 + 2_101_251);
        let mp3d = AvWanNet::new(&paper, shapes(400, 26), false, false, 0, &device).unwrap();
        assert_eq!(mp3d.av_wan_param_count(), 5_552_434);
        assert_eq!(mp3d.num_params(), 5_552_434);
    }

    /// `model.backbone` picks the network: each builder refuses the other's config (so an AV-WaN
    /// checkpoint never loads into an AV-Nav network); the SA² switches add or drop each head as
    /// on AV-Nav (the ablations); an AV-WaN config needs a family whose maps are known.
    #[test]
    fn each_backbone_builds_only_its_own_network_and_the_heads_follow_the_sa2_switches() {
        let text = include_str!("../../../configs/smoke_av_wan.toml");
        let mut config = TrainConfig::from_toml_str(text, "configs/smoke_av_wan.toml").unwrap();
        config.model.num_classes = 73;
        let device = Device::flex();
        let e = crate::model::build_model(&config, &device).unwrap_err().to_string();
        assert!(e.contains("model.backbone"), "{e}");
        for (classifier, location) in [(true, true), (true, false), (false, true), (false, false)] {
            config.sa2.classifier = classifier;
            config.sa2.location_predictor = location;
            let net = build_av_wan(&config, &device).unwrap();
            assert_eq!((net.classifier.is_some(), net.location_predictor.is_some()), (classifier, location));
        }
        config.model.backbone = Backbone::AvNav;
        assert!(build_av_wan(&config, &device).is_err());
        let e = TrainConfig::from_toml_str("[model]\nbackbone = \"av_wan\"\n[data]\nfamily = \"castle\"\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("f.toml") && e.contains("data.family"), "{e}");
    }

    /// Max-pooling keeps an isolated obstacle cell: one occupied cell of a 200 × 200 map marks
    /// exactly its 2 × 2 block's cell of the 100 × 100 map, at full value (a mean would give a
    /// quarter), in its own channel only; every window's maximum is taken, the last row and
    /// column included.
    #[test]
    fn max_pooling_keeps_an_isolated_obstacle_cell() {
        let (side, k) = (200, 2);
        let mut map = vec![0.0f32; 2 * side * side * 2];
        let cell = |image: usize, y: usize, x: usize, c: usize| ((image * side + y) * side + x) * 2 + c;
        map[cell(0, 37, 151, 0)] = 1.0;
        map[cell(1, 199, 199, 1)] = 1.0;
        let pooled = max_pool_maps(&map, side, 2, k);
        let p = side / k;
        assert_eq!(pooled.len(), 2 * p * p * 2);
        let pooled_cell = |image: usize, y: usize, x: usize, c: usize| ((image * p + y) * p + x) * 2 + c;
        assert_eq!(pooled[pooled_cell(0, 18, 75, 0)], 1.0);
        assert_eq!(pooled[pooled_cell(1, 99, 99, 1)], 1.0);
        assert_eq!(pooled.iter().sum::<f32>(), 2.0, "one pooled cell per obstacle, nothing else");
        assert_eq!(pooled[pooled_cell(0, 18, 75, 1)], 0.0);
    }

    /// On arbitrary values every pooled cell is its window's maximum, channel by channel, for
    /// each factor the apartment's map allows.
    #[test]
    fn max_pooling_takes_each_windows_maximum_per_channel() {
        let mut rng = Pcg32::new(9, 9);
        let (side, channels, batch) = (20, 2, 3);
        let data: Vec<f32> = (0..batch * side * side * channels).map(|_| rng.next_f32() - 0.5).collect();
        for k in [1, 2, 4, 5] {
            let p = side / k;
            let pooled = max_pool_maps(&data, side, channels, k);
            assert_eq!(pooled.len(), batch * p * p * channels);
            for (i, &got) in pooled.iter().enumerate() {
                let (b, y, x, c) = (i / (p * p * channels), i / (p * channels) % p, i / channels % p, i % channels);
                let want = (0..k * k)
                    .map(|w| data[((b * side + y * k + w / k) * side + x * k + w % k) * channels + c])
                    .fold(f32::NEG_INFINITY, f32::max);
                assert_eq!(got, want, "k {k}, image {b}, cell ({y}, {x}), channel {c}");
            }
        }
    }

    /// With `geometric_map_pool = 2` the network's geometric-map CNN is built for the pooled
    /// 100 × 100 map (100 → 24 → 11 → 9) and fed the full map pooled, in a step and in the
    /// patches alike: moving an obstacle within its 2 × 2 block changes nothing, moving it to the
    /// next block changes the outputs.
    #[test]
    fn a_pooled_network_sees_the_map_through_its_max_pool() {
        let device = Device::flex();
        let config = ModelConfig { geometric_map_pool: 2, ..ModelConfig::av_wan_cpu() };
        let s = shapes(200, 26);
        let net = AvWanNet::new(&config, s, false, false, 3, &device).unwrap();
        assert_eq!(net.geometric_map_encoder_side(), 100);
        assert_eq!(net.geometric_map_encoder.flat_len, 32 * 9 * 9);
        let unpooled = AvWanNet::new(&ModelConfig::av_wan_cpu(), s, false, false, 3, &device).unwrap();
        assert_eq!(unpooled.geometric_map_encoder.flat_len, 32 * 21 * 21);
        let t4 = |v: Vec<f32>, shape: [usize; 4]| tensor4(v, shape, &device);
        let value_with_obstacle_at = |y: usize, x: usize| {
            let mut gm = vec![0.0; s.geometric_map_len()];
            gm[(y * 200 + x) * 2] = 1.0;
            let out = net.step(
                t4(vec![0.5; s.spectrogram_len()], [1, 65, 26, 2]),
                t4(gm.clone(), [1, 200, 200, 2]),
                t4(vec![0.0; s.acoustic_map_len()], [1, 20, 20, 1]),
                tensor2(vec![1.0; NUM_WAYPOINTS], [1, NUM_WAYPOINTS], &device),
                tensor2(vec![0.0; 128], [1, 128], &device),
                tensor2(vec![1.0], [1, 1], &device),
            );
            let patches = net.observation_patches(
                t4(vec![0.5; s.spectrogram_len()], [1, 65, 26, 2]),
                t4(gm, [1, 200, 200, 2]),
                t4(vec![0.0; s.acoustic_map_len()], [1, 20, 20, 1]),
                tensor2(vec![1.0; NUM_WAYPOINTS], [1, NUM_WAYPOINTS], &device),
            );
            assert_eq!(patches.geometric_map.out_hw, (24, 24));
            let seq = net.evaluate_sequence(
                patches,
                tensor2(vec![0.0; 128], [1, 128], &device),
                tensor2(vec![1.0], [1, 1], &device),
                1,
                1,
            );
            let (step, seq) = (to_vec(out.features), to_vec(seq.features));
            assert!(step.iter().zip(&seq).all(|(a, b)| (a - b).abs() <= 1e-5), "step and patches disagree");
            step
        };
        let base = value_with_obstacle_at(100, 100);
        assert_eq!(value_with_obstacle_at(101, 101), base, "the same 2 × 2 block");
        assert_ne!(value_with_obstacle_at(102, 100), base, "the next block");
    }

    /// A step gives 81 logits, a value and the next state per env; the waypoints the action map
    /// rules out get probability 0; a sequence's first step equals a single step from the same
    /// state.
    #[test]
    fn outputs_have_the_contract_shapes_and_the_mask_rules_waypoints_out() {
        let device = Device::flex();
        let config = ModelConfig { num_classes: 5, ..ModelConfig::av_wan_cpu() };
        let s = shapes(200, 26);
        let net = AvWanNet::new(&config, s, true, true, 3, &device).unwrap();
        let n = 2;
        let mut rng = Pcg32::new(1, 1);
        let mut random = |len: usize| (0..len).map(|_| rng.next_f32()).collect::<Vec<f32>>();
        let spec = random(n * s.spectrogram_len());
        let gm: Vec<f32> = random(n * s.geometric_map_len()).iter().map(|x| x.round()).collect();
        let am = random(n * s.acoustic_map_len());
        let mut action_map = vec![1.0; n * NUM_WAYPOINTS];
        for i in [0, 7, 80, 81 + 3] {
            action_map[i] = 0.0;
        }
        let h = vec![0.0; n * 128];
        let t4 = |v: &[f32], shape: [usize; 4]| tensor4(v.to_vec(), shape, &device);
        let out = net.step(
            t4(&spec, [n, 65, 26, 2]),
            t4(&gm, [n, 200, 200, 2]),
            t4(&am, [n, 20, 20, 1]),
            tensor2(action_map.clone(), [n, NUM_WAYPOINTS], &device),
            tensor2(h.clone(), [n, 128], &device),
            tensor2(vec![1.0; n], [n, 1], &device),
        );
        assert_eq!(out.logits.dims(), [n, NUM_WAYPOINTS]);
        assert_eq!(out.value.dims(), [n, 1]);
        assert_eq!(out.features.dims(), [n, 128]);
        let logits = to_vec(out.logits.clone());
        for e in 0..n {
            let row = &logits[e * 81..(e + 1) * 81];
            let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            for (a, l) in row.iter().enumerate() {
                let free = action_map[e * 81 + a] == 1.0;
                assert_eq!((l - max).exp() > 0.0, free, "env {e} waypoint {a}: logit {l}");
            }
        }
        let patches = net.observation_patches(
            t4(&spec, [n, 65, 26, 2]),
            t4(&gm, [n, 200, 200, 2]),
            t4(&am, [n, 20, 20, 1]),
            tensor2(action_map, [n, NUM_WAYPOINTS], &device),
        );
        let seq =
            net.evaluate_sequence(patches, tensor2(h, [n, 128], &device), tensor2(vec![0.0; n], [n, 1], &device), 1, n);
        let close = |a: Vec<f32>, b: Vec<f32>| a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-5 * x.abs().max(1.0));
        assert!(close(to_vec(seq.value), to_vec(out.value)));
        assert!(close(to_vec(seq.features), to_vec(out.features)));
    }
}
