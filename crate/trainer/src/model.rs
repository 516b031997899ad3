//! The AV-Nav actor-critic (spec §3): a depth CNN and an audio CNN, concatenated
//! `[audio, visual]` into a single-layer GRU whose output feeds a 4-way actor and a critic,
//! plus the optional SA² heads ([`crate::sa2`]).
//!
//! The GRU is written out here (not `burn::nn::gru::Gru`): one fused input projection
//! `[in, 3H]` and one hidden projection `[H, 3H]` with gate blocks in ONNX order z, r, n and
//! PyTorch's `reset_after` form (ONNX `linear_before_reset = 1`). That lets training project
//! all T×N inputs in one matmul and loop over time only for the hidden part, applies episode
//! masks per step (`h = gru(x_t, h · mask_t)`), and maps 1:1 onto a single ONNX GRU node.

use crate::config::{ConfigError, EncoderStyle, ModelConfig, TrainConfig};
use crate::geometry::{audio_convs, conv_stack_output, depth_convs, ConvGeometry};
use crate::init;
use crate::layers::{new_linear, param1, LinearInit};
use crate::sa2::{spectral_normalized, AudioClassifier, LocationPredictor};
use burn::module::{Module, Param};
use burn::nn::conv::Conv2d;
use burn::nn::{Linear, PaddingConfig2d};
use burn::tensor::activation::{relu, sigmoid, tanh};
use burn::tensor::{Device, Int, Tensor, TensorData};
use sasavan_sim::audio::spectrogram::SpectrogramShape;
use sasavan_sim::rng::Pcg32;

/// Input sizes of the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InputShapes {
    pub depth_height: usize,
    pub depth_width: usize,
    pub spectrogram_freq_bins: usize,
    pub spectrogram_frames: usize,
}

impl InputShapes {
    pub fn depth_len(&self) -> usize {
        self.depth_height * self.depth_width
    }
    pub fn spectrogram_len(&self) -> usize {
        self.spectrogram_freq_bins * self.spectrogram_frames * 2
    }
}

/// The network's input sizes for a config (depth from the env config; the 16 kHz binaural
/// spectrogram, 65 × 26).
pub fn input_shapes(config: &TrainConfig) -> InputShapes {
    let s = SpectrogramShape::binaural_one_second(16_000);
    InputShapes {
        depth_height: config.env.depth.height as usize,
        depth_width: config.env.depth.width as usize,
        spectrogram_freq_bins: s.freq_bins,
        spectrogram_frames: s.frames,
    }
}

/// A fresh network for `config`, on `device`: the one place a training config becomes a
/// network (training, resume, export, evaluation of checkpoints). `model.num_classes` must be
/// resolved (`train::resolve_num_classes`) when the classifier is on.
pub fn build_model(config: &TrainConfig, device: &Device) -> Result<AvNavNet, ConfigError> {
    if config.model.backbone != crate::config::Backbone::AvNav {
        return Err(ConfigError::Invalid {
            file: "(config)".into(),
            field: "model.backbone",
            reason: "this is an AV-WaN config: its network is built by av_wan::build_av_wan, and this command \
                     supports AV-Nav only"
                .into(),
        });
    }
    let mut model = AvNavNet::new(
        &config.model,
        input_shapes(config),
        config.sa2.classifier,
        config.sa2.location_predictor,
        config.run.seed,
        device,
    )
    .map_err(|e| {
        let field = match e {
            ShapeError::NoClasses => "model.num_classes",
            ShapeError::InputTooSmall { .. } => "env.depth",
        };
        ConfigError::Invalid { file: "(config)".into(), field, reason: e.to_string() }
    })?;
    if let Some(c) = model.classifier.as_mut() {
        c.spectral_norm = config.sa2.classifier_spectral_norm;
    }
    model.audio_encoder.spectral_norm = config.model.encoder_spectral_norm;
    model.depth_encoder.spectral_norm = config.model.encoder_spectral_norm;
    Ok(model)
}

fn new_conv(rng: &mut Pcg32, c_in: usize, c_out: usize, g: ConvGeometry, device: &Device) -> Conv2d {
    let fan_in = c_in * g.kernel * g.kernel;
    let w = init::kaiming_normal_reference(rng, c_out * fan_in, fan_in);
    Conv2d {
        weight: Param::from_data(TensorData::new(w, [c_out, c_in, g.kernel, g.kernel]), device),
        bias: Some(param1(vec![0.0; c_out], device)),
        stride: [g.stride, g.stride],
        kernel_size: [g.kernel, g.kernel],
        dilation: [1, 1],
        groups: 1,
        padding: PaddingConfig2d::Valid,
    }
}

/// Three unpadded convolutions, flatten (C, H, W order, as PyTorch), Linear.
#[derive(Module, Debug)]
pub struct ConvEncoder {
    pub convs: Vec<Conv2d>,
    pub linear: Linear,
    #[module(skip)]
    pub relu_after_last_conv: bool,
    #[module(skip)]
    pub relu_after_linear: bool,
    #[module(skip)]
    pub flat_len: usize,
    /// SA²'s `normalize_config: spectralnorm`: every conv and the final Linear use W/σ(W)
    /// ([`crate::sa2::spectral_normalized`]).
    #[module(skip)]
    pub spectral_norm: bool,
}

impl ConvEncoder {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        rng: &mut Pcg32,
        in_channels: usize,
        (h, w): (usize, usize),
        channels: [usize; 3],
        geometry: [ConvGeometry; 3],
        out: usize,
        style: EncoderStyle,
        device: &Device,
    ) -> Option<ConvEncoder> {
        let (h3, w3) = conv_stack_output(h, w, &geometry)?;
        let mut convs = Vec::new();
        let mut c_in = in_channels;
        for (c, g) in channels.iter().zip(geometry) {
            convs.push(new_conv(rng, c_in, *c, g, device));
            c_in = *c;
        }
        let flat_len = channels[2] * h3 * w3;
        let linear = new_linear(rng, flat_len, out, LinearInit::KaimingReference, device);
        Some(ConvEncoder {
            convs,
            linear,
            relu_after_last_conv: style == EncoderStyle::Sa2,
            relu_after_linear: style == EncoderStyle::AvNav,
            flat_len,
            spectral_norm: false,
        })
    }

    /// A copy whose weights are what the forward pass applies (spectrally normalised when on),
    /// with the normalisation switched off: for export.
    pub fn effective(&self) -> ConvEncoder {
        let mut e = self.clone();
        if self.spectral_norm {
            for conv in &mut e.convs {
                conv.weight = Param::from_tensor(normalized_conv_weight(conv.weight.val()));
            }
            e.linear.weight = Param::from_tensor(spectral_normalized(self.linear.weight.val()));
            e.spectral_norm = false;
        }
        e
    }

    /// `x`: channels-last `[B, H, W, C]` (the observations' own layout) → `[B, out]`.
    ///
    /// Each convolution runs as an explicit im2col (the whole batch's patches in one copy) and a
    /// single `[B·P, K] × [K, C_out]` matmul, activations staying channels-last. burn-flex's own
    /// conv2d runs one small gemm per sample (and its weight gradient a second conv over a
    /// `[C_in, B, H, W]` swap), which reached ~10 GFLOP/s here against ~70–90 for a large matmul;
    /// the arithmetic is the same up to summation order.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        self.forward_patches(self.input_patches(x))
    }

    fn geometry(conv: &Conv2d) -> ConvGeometry {
        ConvGeometry { kernel: conv.kernel_size[0], stride: conv.stride[0] }
    }

    /// The first convolution's im2col patches of `x` `[B, H, W, C]`. They do not depend on the
    /// weights, so a batch seen several times (the PPO epochs) needs them once.
    pub fn input_patches(&self, x: Tensor<4>) -> Patches {
        let [batch, _, _, _] = x.dims();
        let (cols, out_hw) = im2col(x, Self::geometry(&self.convs[0]));
        Patches { cols, batch, out_hw }
    }

    /// [`Self::forward`] from the first convolution's [`Self::input_patches`].
    pub fn forward_patches(&self, patches: Patches) -> Tensor<2> {
        let last = self.convs.len() - 1;
        let Patches { mut cols, batch: b, out_hw: (mut oh, mut ow) } = patches;
        let mut i = 0;
        let x = loop {
            let conv = &self.convs[i];
            let weight = if self.spectral_norm { normalized_conv_weight(conv.weight.val()) } else { conv.weight.val() };
            let y = conv_patches(cols, weight, conv.bias.as_ref().map(|b| b.val()));
            let y = if i < last || self.relu_after_last_conv { relu(y) } else { y };
            let c = y.dims()[1];
            let x = y.reshape([b, oh, ow, c]);
            if i == last {
                break x;
            }
            i += 1;
            (cols, (oh, ow)) = im2col(x, Self::geometry(&self.convs[i]));
        };
        let [_, h, w, c] = x.dims();
        // PyTorch flattens (C, H, W): channels-last (H, W, C) needs one small transpose.
        let x = x.reshape([b, h * w, c]).swap_dims(1, 2).reshape([b, self.flat_len]);
        let y = if self.spectral_norm {
            let y = x.matmul(spectral_normalized(self.linear.weight.val()));
            match &self.linear.bias {
                Some(bias) => y + bias.val().unsqueeze::<2>(),
                None => y,
            }
        } else {
            self.linear.forward(x)
        };
        if self.relu_after_linear {
            relu(y)
        } else {
            y
        }
    }
}

/// Input channels from which [`im2col`] gathers patches pixel by pixel (rows of `c` floats);
/// below it a pixel is too short a copy and the patches come from an unfold view.
const ROW_GATHER_MIN_CHANNELS: usize = 8;

/// For an unpadded convolution over a channels-last batch `[b, h, w, c]` seen as `[b·h·w, c]`
/// pixel rows, the pixel row each im2col row reads: row-major `[b, oh, ow, kernel, kernel]`, so
/// the patches are `x.select(0, indices)` reshaped to `[b·oh·ow, kernel²·c]`.
pub fn im2col_pixel_indices(b: usize, h: usize, w: usize, g: ConvGeometry) -> Vec<i64> {
    let (oh, ow) = ((h - g.kernel) / g.stride + 1, (w - g.kernel) / g.stride + 1);
    let mut indices = Vec::with_capacity(b * oh * ow * g.kernel * g.kernel);
    for image in 0..b {
        for y in 0..oh {
            for x in 0..ow {
                for ky in 0..g.kernel {
                    let row = image * h * w + (y * g.stride + ky) * w + x * g.stride;
                    indices.extend((row..row + g.kernel).map(|i| i as i64));
                }
            }
        }
    }
    indices
}

/// The im2col patches of a batch for an encoder's first convolution, `[B·oh·ow, kernel²·C]`.
#[derive(Clone, Debug)]
pub struct Patches {
    pub cols: Tensor<2>,
    pub batch: usize,
    /// The convolution's output height and width.
    pub out_hw: (usize, usize),
}

/// The im2col patches of an unpadded convolution over channels-last `x` `[B, h, w, c]`:
/// `[B·oh·ow, kernel²·c]`, columns in `(ky, kx, c)` order, and `(oh, ow)`.
///
/// With many channels the patches are one `select` of pixel rows (its backward is a single
/// row-wise scatter-add); with few (the observations: 1 depth, 2 spectrogram channels) they come
/// from burn's zero-copy `unfold` view, copied out in runs of `kernel·c`. Both are exact copies,
/// and both differentiate.
pub fn im2col(x: Tensor<4>, g: ConvGeometry) -> (Tensor<2>, (usize, usize)) {
    let [b, h, w, c] = x.dims();
    let (oh, ow) = ((h - g.kernel) / g.stride + 1, (w - g.kernel) / g.stride + 1);
    let patch = g.kernel * g.kernel * c;
    let cols = if c >= ROW_GATHER_MIN_CHANNELS {
        let indices = im2col_pixel_indices(b, h, w, g);
        let n = indices.len();
        let indices = Tensor::<1, Int>::from_data(TensorData::new(indices, [n]), &x.device());
        x.reshape([b * h * w, c]).select(0, indices).reshape([b * oh * ow, patch])
    } else {
        // [B, oh, w, c, kh] → [B, oh, ow, c, kh, kw] → [B, oh, ow, kh, kw, c].
        x.unfold::<5, _>(1, g.kernel, g.stride)
            .unfold::<6, _>(2, g.kernel, g.stride)
            .permute([0, 1, 2, 4, 5, 3])
            .reshape([b * oh * ow, patch])
    };
    (cols, (oh, ow))
}

/// A convolution applied to its im2col patches `[B·P, kernel²·c]`: `weight` is PyTorch's
/// `[C_out, c, k, k]`; returns `[B·P, C_out]` (channels-last rows).
pub fn conv_patches(cols: Tensor<2>, weight: Tensor<4>, bias: Option<Tensor<1>>) -> Tensor<2> {
    let [c_out, c_in, kh, kw] = weight.dims();
    // [C_out, c, k, k] → [k, k, c, C_out]: the im2col column order.
    let weight = weight.permute([2, 3, 1, 0]).reshape([kh * kw * c_in, c_out]);
    let y = cols.matmul(weight);
    match bias {
        Some(bias) => y + bias.unsqueeze::<2>(),
        None => y,
    }
}

/// One unpadded convolution as im2col + matmul. `x`: channels-last `[B, h, w, c]`; `weight`:
/// PyTorch's `[C_out, c, k, k]`. Returns `[B·oh·ow, C_out]` (channels-last rows) and `(oh, ow)`.
pub fn conv2d_channels_last(
    x: Tensor<4>,
    weight: Tensor<4>,
    bias: Option<Tensor<1>>,
    g: ConvGeometry,
) -> (Tensor<2>, (usize, usize)) {
    let (cols, out_hw) = im2col(x, g);
    (conv_patches(cols, weight, bias), out_hw)
}

/// A conv weight `[out, in, kh, kw]` divided by the spectral norm of its `[out, in·kh·kw]`
/// matrix (PyTorch's `spectral_norm` on a conv).
fn normalized_conv_weight(w: Tensor<4>) -> Tensor<4> {
    let [o, i, kh, kw] = w.dims();
    spectral_normalized(w.reshape([o, i * kh * kw])).reshape([o, i, kh, kw])
}

/// A single-layer GRU cell, gate blocks z, r, n (see the module docs).
#[derive(Module, Debug)]
pub struct FusedGru {
    /// `[in, 3H]`.
    pub input: Linear,
    /// `[H, 3H]`.
    pub hidden: Linear,
    #[module(skip)]
    pub hidden_size: usize,
}

impl FusedGru {
    pub(crate) fn new(rng: &mut Pcg32, d_in: usize, h: usize, device: &Device) -> FusedGru {
        // As the reference: orthogonal weight_ih [3H, in] and weight_hh [3H, H], zero biases.
        FusedGru {
            input: new_linear(rng, d_in, 3 * h, LinearInit::Orthogonal(1.0), device),
            hidden: new_linear(rng, h, 3 * h, LinearInit::Orthogonal(1.0), device),
            hidden_size: h,
        }
    }

    /// One step from a precomputed input projection `x_proj` `[N, 3H]` and state `h` `[N, H]`.
    pub fn step(&self, x_proj: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let hs = self.hidden_size;
        let h_proj = self.hidden.forward(h.clone());
        let gates = sigmoid(x_proj.clone().narrow(1, 0, 2 * hs) + h_proj.clone().narrow(1, 0, 2 * hs));
        let z = gates.clone().narrow(1, 0, hs);
        let r = gates.narrow(1, hs, hs);
        let n = tanh(x_proj.narrow(1, 2 * hs, hs) + r * h_proj.narrow(1, 2 * hs, hs));
        // (1 − z) ⊙ n + z ⊙ h
        n.clone() + z * (h - n)
    }

    /// The states `[T·N, H]` of a step-major segment: `x_proj` `[T·N, 3H]`, `h0` `[N, H]`,
    /// `masks` `[T·N, 1]` (each step's state is multiplied by its mask first), as burn tensor
    /// ops (differentiable). The PPO update runs the same recurrence written out
    /// ([`crate::gru`]).
    pub fn sequence(&self, x_proj: Tensor<2>, h0: Tensor<2>, masks: Tensor<2>, steps: usize, envs: usize) -> Tensor<2> {
        let mut h = h0;
        let mut outputs = Vec::with_capacity(steps);
        for (x_t, m_t) in split_steps(x_proj, steps, envs).into_iter().zip(split_steps(masks, steps, envs)) {
            h = self.step(x_t, h * m_t);
            outputs.push(h.clone());
        }
        Tensor::cat(outputs, 0)
    }
}

/// The first-convolution patches of a batch of observations, for both encoders.
#[derive(Clone, Debug)]
pub struct ObservationPatches {
    pub depth: Patches,
    pub spectrogram: Patches,
}

/// Everything the network computes for a batch of steps.
pub struct PolicyForward {
    /// `[B, 4]`.
    pub logits: Tensor<2>,
    /// `[B, 1]`.
    pub value: Tensor<2>,
    /// GRU outputs `[B, H]` (the next state for a single step).
    pub features: Tensor<2>,
    /// Audio embedding `[B, H]` (the classifier's input).
    pub audio_embedding: Tensor<2>,
}

/// The AV-Nav network with optional SA² heads.
#[derive(Module, Debug)]
pub struct AvNavNet {
    pub audio_encoder: ConvEncoder,
    pub depth_encoder: ConvEncoder,
    pub gru: FusedGru,
    pub actor: Linear,
    pub critic: Linear,
    pub classifier: Option<AudioClassifier>,
    pub location_predictor: Option<LocationPredictor>,
    #[module(skip)]
    pub shapes: InputShapes,
}

/// Cannot build a network for these inputs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShapeError {
    #[error("the {what} input {h}×{w} is too small for its CNN")]
    InputTooSmall { what: &'static str, h: usize, w: usize },
    #[error("model.num_classes is 0: the classifier needs the number of training sound categories")]
    NoClasses,
}

impl AvNavNet {
    /// A freshly initialised network, fully determined by `seed`.
    pub fn new(
        config: &ModelConfig,
        shapes: InputShapes,
        with_classifier: bool,
        with_location_predictor: bool,
        seed: u64,
        device: &Device,
    ) -> Result<AvNavNet, ShapeError> {
        if with_classifier && config.num_classes == 0 {
            return Err(ShapeError::NoClasses);
        }
        let mut rng = Pcg32::new(seed, 0x1417);
        let h = config.hidden_size;
        let (dh, dw) = (shapes.depth_height, shapes.depth_width);
        let (sf, st) = (shapes.spectrogram_freq_bins, shapes.spectrogram_frames);
        let depth_encoder = ConvEncoder::new(
            &mut rng,
            1,
            (dh, dw),
            config.depth_channels,
            depth_convs(config.depth_cnn),
            h,
            config.encoder_style,
            device,
        )
        .ok_or(ShapeError::InputTooSmall { what: "depth", h: dh, w: dw })?;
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
        let gru = FusedGru::new(&mut rng, 2 * h, h, device);
        let actor = new_linear(&mut rng, h, 4, LinearInit::Orthogonal(0.01), device);
        let critic = new_linear(&mut rng, h, 1, LinearInit::Orthogonal(1.0), device);
        // Heads get their own streams so switching one off leaves the others' weights unchanged.
        let classifier =
            with_classifier.then(|| AudioClassifier::new(&mut Pcg32::new(seed, 0x1418), h, config.num_classes, device));
        let location_predictor =
            with_location_predictor.then(|| LocationPredictor::new(&mut Pcg32::new(seed, 0x1419), h, device));
        Ok(AvNavNet { audio_encoder, depth_encoder, gru, actor, critic, classifier, location_predictor, shapes })
    }

    pub fn hidden_size(&self) -> usize {
        self.gru.hidden_size
    }

    /// Parameters of the AV-Nav part alone (what spec §3's checksum counts).
    pub fn av_nav_param_count(&self) -> usize {
        self.audio_encoder.num_params()
            + self.depth_encoder.num_params()
            + self.gru.num_params()
            + self.actor.num_params()
            + self.critic.num_params()
    }

    /// The encoders' first-convolution patches of a batch of observations: `depth`
    /// `[B, H, W, 1]`, `spectrogram` `[B, F, T, 2]` (SoundSpaces layouts).
    pub fn observation_patches(&self, depth: Tensor<4>, spectrogram: Tensor<4>) -> ObservationPatches {
        ObservationPatches {
            depth: self.depth_encoder.input_patches(depth),
            spectrogram: self.audio_encoder.input_patches(spectrogram),
        }
    }

    /// Encoders and the GRU input projection for a batch of observations' patches. Returns
    /// (audio embedding, `x_proj`).
    pub(crate) fn encode(&self, patches: ObservationPatches) -> (Tensor<2>, Tensor<2>) {
        let audio = self.audio_encoder.forward_patches(patches.spectrogram);
        let visual = self.depth_encoder.forward_patches(patches.depth);
        let x_proj = self.gru_input(audio.clone(), visual);
        (audio, x_proj)
    }

    /// The GRU input projection of the two encodings, concatenated audio first (the reference's
    /// order, which the ONNX export follows).
    fn gru_input(&self, audio: Tensor<2>, visual: Tensor<2>) -> Tensor<2> {
        self.gru.input.forward(Tensor::cat(vec![audio, visual], 1))
    }

    pub(crate) fn heads(&self, features: Tensor<2>, audio_embedding: Tensor<2>) -> PolicyForward {
        PolicyForward {
            logits: self.actor.forward(features.clone()),
            value: self.critic.forward(features.clone()),
            features,
            audio_embedding,
        }
    }

    /// One acting step for N envs: `h` `[N, H]` is multiplied by `mask` `[N, 1]` first.
    ///
    /// The two encoders run side by side (`rayon::join`): one step's batch is too small for the
    /// matmuls to spread over the cores themselves, so acting would otherwise leave one idle.
    /// Each encoder computes exactly what it computes alone, so the bits do not change.
    pub fn step(&self, depth: Tensor<4>, spectrogram: Tensor<4>, h: Tensor<2>, mask: Tensor<2>) -> PolicyForward {
        let (audio, visual) =
            rayon::join(|| self.audio_encoder.forward(spectrogram), || self.depth_encoder.forward(depth));
        let x_proj = self.gru_input(audio.clone(), visual);
        let h = self.gru.step(x_proj, h * mask);
        self.heads(h, audio)
    }

    /// A whole rollout segment, step-major (`index = t · N + n`): the observations' patches
    /// ([`Self::observation_patches`] of `[T·N, …]` observations), `masks` `[T·N, 1]`, `h0`
    /// `[N, H]`. The GRU runs step by step, resetting by the masks.
    pub fn evaluate_sequence(
        &self,
        patches: ObservationPatches,
        h0: Tensor<2>,
        masks: Tensor<2>,
        steps: usize,
        envs: usize,
    ) -> PolicyForward {
        let (audio, x_proj) = self.encode(patches);
        self.heads(self.gru.sequence(x_proj, h0, masks, steps, envs), audio)
    }

    /// Forward FLOPs of one sample (multiply-adds × 2), for the benchmark's GFLOP/s.
    pub fn forward_flops_per_sample(&self, config: &ModelConfig) -> f64 {
        let s = &self.shapes;
        let conv_macs = |c_in: usize, (h, w): (usize, usize), channels: [usize; 3], geom: [ConvGeometry; 3]| {
            let mut macs = 0.0;
            let (mut h, mut w, mut c) = (h, w, c_in);
            for (co, g) in channels.iter().zip(geom) {
                h = (h - g.kernel) / g.stride + 1;
                w = (w - g.kernel) / g.stride + 1;
                macs += (h * w * co * c * g.kernel * g.kernel) as f64;
                c = *co;
            }
            macs
        };
        let hs = config.hidden_size as f64;
        let mut macs =
            conv_macs(1, (s.depth_height, s.depth_width), config.depth_channels, depth_convs(config.depth_cnn))
                + conv_macs(
                    2,
                    (s.spectrogram_freq_bins, s.spectrogram_frames),
                    config.audio_channels,
                    audio_convs(s.spectrogram_freq_bins, s.spectrogram_frames),
                )
                + (self.depth_encoder.flat_len + self.audio_encoder.flat_len) as f64 * hs
                + 3.0 * hs * (2.0 * hs + hs)
                + 5.0 * hs;
        if let Some(c) = &self.classifier {
            macs += c.num_params() as f64;
        }
        if let Some(l) = &self.location_predictor {
            macs += l.num_params() as f64;
        }
        2.0 * macs
    }
}

/// The `steps` step-major slices `[envs, F]` of `x` `[steps·envs, F]`, cut in blocks of about
/// √steps steps: the backward of a slice writes a zero tensor the size of what it was cut from,
/// so cutting every step straight from `x` costs `steps` full-size passes, blocks about 2√steps.
pub(crate) fn split_steps(x: Tensor<2>, steps: usize, envs: usize) -> Vec<Tensor<2>> {
    let block = (steps as f64).sqrt().ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(steps);
    for start in (0..steps).step_by(block) {
        let len = block.min(steps - start);
        let chunk = x.clone().narrow(0, start * envs, len * envs);
        out.extend((0..len).map(|t| chunk.clone().narrow(0, t * envs, envs)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{AUDIO_CONVS_SMALL, DEPTH_CONVS, DEPTH_CONVS_SPATIAL};
    use crate::layers::{tensor2, tensor4, to_vec};

    fn shapes(depth: usize, freq: usize, frames: usize) -> InputShapes {
        InputShapes { depth_height: depth, depth_width: depth, spectrogram_freq_bins: freq, spectrogram_frames: frames }
    }

    #[test]
    fn paper_preset_has_the_reference_parameter_counts() {
        let device = Device::flex();
        let paper = ModelConfig { num_classes: 73, ..ModelConfig::paper() };
        let replica = AvNavNet::new(&paper, shapes(128, 65, 69), true, true, 0, &device).unwrap();
        assert_eq!(replica.av_nav_param_count(), 4_346_693);
        // SA² heads (spec §6.1): AC 436,297 and LP 2,101,251; total 6,884,241.
        assert_eq!(replica.classifier.as_ref().map(|c| c.num_params()), Some(436_297));
        assert_eq!(replica.location_predictor.as_ref().map(|l| l.num_params()), Some(2_101_251));
        assert_eq!(replica.num_params(), 6_884_241);
        let mp3d = AvNavNet::new(&ModelConfig::paper(), shapes(128, 65, 26), false, false, 0, &device).unwrap();
        assert_eq!(mp3d.av_nav_param_count(), 4_952_453);
        assert_eq!(mp3d.num_params(), 4_952_453);
    }

    /// The im2col + matmul convolution equals burn's conv2d (NCHW), values and gradients, for
    /// every geometry the network uses.
    #[test]
    fn channels_last_conv_matches_burns_conv2d() {
        let device = Device::flex().autodiff();
        let mut rng = Pcg32::new(9, 9);
        let mut random = |n: usize| (0..n).map(|_| rng.next_u32() as f32 / u32::MAX as f32 - 0.5).collect::<Vec<f32>>();
        // Channel counts on both sides of ROW_GATHER_MIN_CHANNELS: both im2col paths.
        for (g, (h, w), c_in, c_out) in [
            (DEPTH_CONVS[0], (20, 20), 1, 5),
            (DEPTH_CONVS[1], (9, 11), 3, 4),
            (DEPTH_CONVS[1], (9, 11), 9, 4),
            (DEPTH_CONVS[2], (7, 6), 8, 3),
            (DEPTH_CONVS_SPATIAL[2], (6, 6), 8, 3),
            (AUDIO_CONVS_SMALL[0], (13, 12), 2, 5),
            (AUDIO_CONVS_SMALL[2], (5, 4), 10, 2),
        ] {
            let b = 3;
            let x = tensor4(random(b * h * w * c_in), [b, h, w, c_in], &device).require_grad();
            let weight =
                tensor4(random(c_out * c_in * g.kernel * g.kernel), [c_out, c_in, g.kernel, g.kernel], &device)
                    .require_grad();
            let bias = Tensor::<1>::from_data(TensorData::new(random(c_out), [c_out]), &device).require_grad();
            let options = burn::tensor::ops::ConvOptions::new([g.stride; 2], [0, 0], [1, 1], 1);
            let want = burn::tensor::module::conv2d(
                x.clone().permute([0, 3, 1, 2]),
                weight.clone(),
                Some(bias.clone()),
                options,
            );
            let [_, _, oh, ow] = want.dims();
            let want = want.permute([0, 2, 3, 1]).reshape([b * oh * ow, c_out]);
            let (got, shape) = conv2d_channels_last(x.clone(), weight.clone(), Some(bias.clone()), g);
            assert_eq!(shape, (oh, ow));
            let close = |a: Vec<f32>, b: Vec<f32>, what: &str| {
                assert_eq!(a.len(), b.len(), "{what}");
                for (x, y) in a.iter().zip(&b) {
                    assert!((x - y).abs() < 1e-5, "{what} {g:?}: {x} vs {y}");
                }
            };
            close(to_vec(got.clone()), to_vec(want.clone()), "output");
            // Weighting each output differently makes every gradient element distinct.
            let probe = tensor2(random(b * oh * ow * c_out), [b * oh * ow, c_out], &device);
            let grads_want = (want * probe.clone()).sum().backward();
            let grads_got = (got * probe).sum().backward();
            let grad = |g: &burn::tensor::Gradients, t: &Tensor<4>| to_vec(t.grad(g).expect("gradient"));
            close(grad(&grads_got, &x), grad(&grads_want, &x), "x gradient");
            close(grad(&grads_got, &weight), grad(&grads_want, &weight), "weight gradient");
            close(
                to_vec(bias.grad(&grads_got).expect("gradient")),
                to_vec(bias.grad(&grads_want).expect("gradient")),
                "bias gradient",
            );
        }
    }

    #[test]
    fn initialisation_is_deterministic_in_the_seed() {
        let device = Device::flex();
        let cpu = ModelConfig { num_classes: 73, ..ModelConfig::cpu() };
        let net = |seed| AvNavNet::new(&cpu, shapes(64, 65, 26), true, true, seed, &device).unwrap();
        let w = |n: &AvNavNet| to_vec(n.gru.input.weight.val());
        assert_eq!(w(&net(3)), w(&net(3)));
        assert_ne!(w(&net(3)), w(&net(4)));
    }
}
