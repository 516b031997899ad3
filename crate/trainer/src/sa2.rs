//! SA² ("semantic-agnostic and spatial-aware", RA-L 2023; spec §6): two auxiliary heads trained
//! with PPO in every update by the same optimiser.
//!
//! - [`AudioClassifier`]: a 4-layer MLP on the audio embedding, **behind a gradient-reversal
//!   layer** ([`gradient_reversal`]). The classifier learns to name the sound; the reversed
//!   gradient pushes the audio encoder to forget *what* the sound is, so the policy generalises
//!   to unheard categories.
//! - [`LocationPredictor`]: a 4-layer MLP → tanh → `[sin yaw, cos yaw, sin pitch]` of the source
//!   on the GRU output, trained by MSE against `StepInfo::location_target`; its gradient flows
//!   into the GRU and both encoders, making the state spatially aware.
//!
//! Intended method vs the published code (spec §6.2/§6.4), switchable in
//! [`crate::config::Sa2Compat`]: cross-entropy on logits (the code applies it to softmax
//! outputs) and a GRL coefficient λ_cls·λ(p) (the code scales by λ_cls twice).
//!
//! Spectral normalisation (the reference's `SN-Linear` classifier layers, spec §6.1), switched by
//! `sa2.classifier_spectral_norm`: each layer uses W/σ(W), σ the largest singular value. PyTorch
//! keeps a power-iteration vector between steps and does one iteration per training forward; here
//! σ's singular vectors are found afresh by power iteration to convergence on every forward (in
//! plain f64 Rust, deterministic and stateless, so checkpoints need no extra state), and the
//! gradient flows through σ = uᵀWv with u, v held constant, as in PyTorch.

use crate::config::Sa2Config;
use crate::layers::{new_linear, LinearInit};
use burn::module::Module;
use burn::nn::Linear;
use burn::tensor::activation::{leaky_relu, log_softmax, relu, softmax, tanh};
use burn::tensor::{Device, Tensor};
use sasavan_sim::rng::Pcg32;

/// Gradient reversal: the identity forward, gradient × (−λ) backward.
pub fn gradient_reversal(x: Tensor<2>, lambda: f32) -> Tensor<2> {
    x.clone().mul_scalar(-lambda) + x.mul_scalar(1.0 + lambda).detach()
}

/// The GRL schedule s(p) = 2b/(1 + e^(−10p)) − b, with p = update / num_updates ∈ [0, 1].
pub fn grl_schedule(progress: f64, bound: f64) -> f64 {
    2.0 * bound / (1.0 + (-10.0 * progress).exp()) - bound
}

/// The coefficient the GRL applies at `progress` (see the module docs for the compat switch).
pub fn grl_lambda(config: &Sa2Config, progress: f64) -> f64 {
    let s = grl_schedule(progress, f64::from(config.grl_bound));
    let l = f64::from(config.lambda_cls);
    if config.compat.double_lambda_scaling {
        l * l * s
    } else {
        l * s
    }
}

/// Widths of the classifier's linear layers, by the reference's rule: k = ⌈log2(in/C)⌉ halving
/// layers, padded with in→in layers up to four (512 → 512 → 256 → 128 → 73 for SA²).
pub fn classifier_widths(d_in: usize, num_classes: usize) -> Vec<usize> {
    let ratio = d_in as f64 / num_classes.max(1) as f64;
    let halvings = if ratio > 1.0 { ratio.log2().ceil() as usize } else { 1 }.clamp(1, 4);
    let mut widths = vec![d_in; 4 - halvings + 1];
    let mut w = d_in;
    for _ in 1..halvings {
        w = (w / 2).max(1);
        widths.push(w);
    }
    widths.push(num_classes);
    widths
}

/// The top singular vectors `(u, v)` of the row-major `rows × cols` matrix `w` (`u` of length
/// `rows`, `v` of `cols`) and its largest singular value, by power iteration from a fixed start.
pub fn top_singular_vectors(w: &[f32], rows: usize, cols: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let mut rng = Pcg32::new(0x5bec, 0x7241);
    let mut v: Vec<f64> = (0..cols).map(|_| f64::from(rng.next_f32()) + 0.5).collect();
    let normalize = |x: &mut Vec<f64>| {
        let n = x.iter().map(|a| a * a).sum::<f64>().sqrt().max(1e-12);
        x.iter_mut().for_each(|a| *a /= n);
        n
    };
    normalize(&mut v);
    let mut u = vec![0.0f64; rows];
    let mut sigma = 0.0f64;
    for _ in 0..200 {
        row_dots(w, cols, &v, &mut u);
        normalize(&mut u);
        v.iter_mut().for_each(|x| *x = 0.0);
        for (r, ur) in u.iter().enumerate() {
            for (vc, &a) in v.iter_mut().zip(&w[r * cols..(r + 1) * cols]) {
                *vc += f64::from(a) * ur;
            }
        }
        let next = normalize(&mut v);
        let converged = (next - sigma).abs() <= 1e-9 * next.max(1e-12);
        sigma = next;
        if converged {
            break;
        }
    }
    (u, v, sigma)
}

/// `out[r] = Σ_c w[r, c] · v[c]` for the row-major `w` with `cols` columns, each sum taken
/// left to right from −0.0 exactly as `iter().sum()` does. Eight rows go side by side so that the
/// eight dependent add chains overlap instead of each waiting on its own last add; the bits are
/// those of the row-by-row loop (Rust never fuses the multiply and the add).
fn row_dots(w: &[f32], cols: usize, v: &[f64], out: &mut [f64]) {
    const LANES: usize = 8;
    let done = out.len() / LANES * LANES;
    let mut blocks = out.chunks_exact_mut(LANES);
    for (b, block) in blocks.by_ref().enumerate() {
        let rows = &w[b * LANES * cols..(b + 1) * LANES * cols];
        let mut acc = [-0.0f64; LANES];
        for (c, &vc) in v.iter().enumerate() {
            for (j, a) in acc.iter_mut().enumerate() {
                *a += f64::from(rows[j * cols + c]) * vc;
            }
        }
        block.copy_from_slice(&acc);
    }
    for (r, o) in out.iter_mut().enumerate().skip(done) {
        *o = w[r * cols..(r + 1) * cols].iter().zip(v).map(|(&a, b)| f64::from(a) * b).sum();
    }
}

/// `weight` `[in, out]` (burn's layout) divided by its spectral norm; the gradient flows
/// through σ = uᵀWv with the singular vectors held constant.
pub fn spectral_normalized(weight: Tensor<2>) -> Tensor<2> {
    let [d_in, d_out] = weight.dims();
    let device = weight.device();
    let data = crate::layers::to_vec(weight.clone().detach());
    let (u, v, _) = top_singular_vectors(&data, d_in, d_out);
    let u = crate::layers::tensor2(u.iter().map(|&x| x as f32).collect(), [1, d_in], &device);
    let v = crate::layers::tensor2(v.iter().map(|&x| x as f32).collect(), [d_out, 1], &device);
    let sigma = u.matmul(weight.clone()).matmul(v);
    weight / sigma
}

#[derive(Module, Debug)]
pub struct AudioClassifier {
    pub layers: Vec<Linear>,
    /// Use each layer's weight divided by its spectral norm (see the module docs).
    #[module(skip)]
    pub spectral_norm: bool,
}

impl AudioClassifier {
    pub fn new(rng: &mut Pcg32, d_in: usize, num_classes: usize, device: &Device) -> Self {
        let widths = classifier_widths(d_in, num_classes);
        let layers =
            widths.windows(2).map(|w| new_linear(rng, w[0], w[1], LinearInit::PytorchDefault, device)).collect();
        AudioClassifier { layers, spectral_norm: false }
    }

    /// The layers as the forward pass applies them (spectrally normalised weights when on), for
    /// export.
    pub fn effective_layers(&self) -> Vec<Linear> {
        self.layers
            .iter()
            .map(|l| {
                if self.spectral_norm {
                    Linear {
                        weight: burn::module::Param::from_tensor(spectral_normalized(l.weight.val())),
                        bias: l.bias.clone(),
                    }
                } else {
                    l.clone()
                }
            })
            .collect()
    }

    pub fn num_classes(&self) -> usize {
        self.layers.last().map_or(0, |l| l.weight.dims()[1])
    }

    /// Logits `[B, C]`; LeakyReLU(0.2) between layers.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        let mut x = x;
        for (i, layer) in self.layers.iter().enumerate() {
            x = if self.spectral_norm {
                let y = x.matmul(spectral_normalized(layer.weight.val()));
                match &layer.bias {
                    Some(b) => y + b.val().unsqueeze::<2>(),
                    None => y,
                }
            } else {
                layer.forward(x)
            };
            if i < last {
                x = leaky_relu(x, 0.2);
            }
        }
        x
    }
}

/// The location predictor's widths for GRU size H: H → 2H → 2H → H → 3 (SA²: 512 → 1024 →
/// 1024 → 512 → 3).
pub fn location_widths(d_in: usize) -> [usize; 5] {
    [d_in, 2 * d_in, 2 * d_in, d_in, 3]
}

#[derive(Module, Debug)]
pub struct LocationPredictor {
    pub layers: Vec<Linear>,
}

impl LocationPredictor {
    pub fn new(rng: &mut Pcg32, d_in: usize, device: &Device) -> Self {
        let widths = location_widths(d_in);
        let layers =
            widths.windows(2).map(|w| new_linear(rng, w[0], w[1], LinearInit::PytorchDefault, device)).collect();
        LocationPredictor { layers }
    }

    /// `[B, 3]` in (−1, 1); ReLU between layers, tanh at the end.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        let mut x = x;
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            x = if i < last { relu(x) } else { tanh(x) };
        }
        x
    }
}

/// Cross-entropy of `logits` `[B, C]` against `one_hot` `[B, C]` rows (all-zero rows — samples
/// without a training sound — contribute nothing), averaged over the `valid` labelled samples.
pub fn classifier_loss(logits: Tensor<2>, one_hot: Tensor<2>, valid: usize, softmax_first: bool) -> Tensor<1> {
    let scores = if softmax_first { softmax(logits, 1) } else { logits };
    let log_p = log_softmax(scores, 1);
    (log_p * one_hot).sum().mul_scalar(-1.0 / valid.max(1) as f32)
}

/// MSE over all samples and the 3 outputs.
pub fn location_loss(predicted: Tensor<2>, target: Tensor<2>) -> Tensor<1> {
    let d = predicted - target;
    (d.clone() * d).mean()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{tensor2, to_vec};
    use burn::tensor::Device;

    #[test]
    fn schedule_matches_the_spec_values() {
        assert_eq!(grl_schedule(0.0, 0.4), 0.0);
        assert!((grl_schedule(0.1, 0.4) - 0.185).abs() < 1e-3);
        assert!((grl_schedule(0.5, 0.4) - 0.395).abs() < 1e-3);
        assert!((grl_schedule(1.0, 0.4) - 0.4).abs() < 1e-4);
        let mut c = Sa2Config { lambda_cls: 0.25, ..Sa2Config::default() };
        let s = grl_schedule(1.0, f64::from(c.grl_bound));
        assert!((grl_lambda(&c, 1.0) - 0.25 * s).abs() < 1e-12);
        c.compat.double_lambda_scaling = true;
        assert!((grl_lambda(&c, 1.0) - 0.0625 * s).abs() < 1e-12);
    }

    #[test]
    fn classifier_layers_follow_the_reference_rule() {
        assert_eq!(classifier_widths(512, 73), vec![512, 512, 256, 128, 73]);
        assert_eq!(classifier_widths(128, 73), vec![128, 128, 128, 128, 73]);
        assert_eq!(classifier_widths(512, 2), vec![512, 256, 128, 64, 2]);
    }

    #[test]
    fn gradient_reversal_is_identity_forward_and_negated_backward() {
        let device = Device::flex().autodiff();
        let x = tensor2(vec![1.0, -2.0, 3.0], [1, 3], &device).require_grad();
        let y = gradient_reversal(x.clone(), 0.3);
        // Identity up to rounding (−λx + (1+λ)x).
        for (got, want) in to_vec(y.clone()).iter().zip([1.0, -2.0, 3.0]) {
            assert!((got - want).abs() < 1e-6);
        }
        let grads = (y * tensor2(vec![1.0, 2.0, 3.0], [1, 3], &device)).sum().backward();
        let g = to_vec(x.grad(&grads).unwrap());
        for (got, want) in g.iter().zip([-0.3, -0.6, -0.9]) {
            assert!((got - want).abs() < 1e-6, "{g:?}");
        }
    }

    #[test]
    fn spectral_normalisation_gives_unit_largest_singular_value() {
        let device = Device::flex();
        let mut rng = Pcg32::new(1, 2);
        let w: Vec<f32> = (0..12 * 7).map(|_| rng.next_f32() - 0.5).collect();
        let (_, _, sigma) = top_singular_vectors(&w, 12, 7);
        // σ² is the largest eigenvalue of WᵀW: check ‖WᵀW v‖ = σ² for the found v.
        let (_, v, _) = top_singular_vectors(&w, 12, 7);
        let wv: Vec<f64> = (0..12).map(|r| (0..7).map(|c| f64::from(w[r * 7 + c]) * v[c]).sum()).collect();
        let wtwv: Vec<f64> = (0..7).map(|c| (0..12).map(|r| f64::from(w[r * 7 + c]) * wv[r]).sum()).collect();
        let norm = wtwv.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - sigma * sigma).abs() < 1e-6 * norm, "{norm} vs {}", sigma * sigma);
        let normalized = to_vec(spectral_normalized(tensor2(w, [12, 7], &device)));
        let (_, _, s1) = top_singular_vectors(&normalized, 12, 7);
        assert!((s1 - 1.0).abs() < 1e-5, "{s1}");
    }

    #[test]
    fn interleaved_row_dots_give_the_bits_of_row_by_row_sums() {
        let mut rng = Pcg32::new(3, 4);
        for (rows, cols) in [(1, 1), (7, 5), (8, 3), (19, 13), (128, 73)] {
            let mut w: Vec<f32> = (0..rows * cols).map(|_| rng.next_f32() - 0.5).collect();
            let v: Vec<f64> = (0..cols).map(|_| f64::from(rng.next_f32())).collect();
            // Signed zeros: a row of −0.0 products must sum to −0.0 as `sum()` does.
            w[..cols].iter_mut().for_each(|x| *x = -0.0);
            let want: Vec<u64> = (0..rows)
                .map(|r| w[r * cols..(r + 1) * cols].iter().zip(&v).map(|(&a, b)| f64::from(a) * b).sum::<f64>())
                .map(f64::to_bits)
                .collect();
            let mut got = vec![0.0; rows];
            row_dots(&w, cols, &v, &mut got);
            assert_eq!(got.into_iter().map(f64::to_bits).collect::<Vec<_>>(), want, "{rows}×{cols}");
        }
    }

    #[test]
    fn cross_entropy_ignores_unlabelled_rows() {
        let device = Device::flex();
        let logits = tensor2(vec![0.0, 0.0, 5.0, 1.0], [2, 2], &device);
        let one_hot = tensor2(vec![1.0, 0.0, 0.0, 0.0], [2, 2], &device);
        let l = to_vec(classifier_loss(logits, one_hot, 1, false))[0];
        assert!((l - std::f32::consts::LN_2).abs() < 1e-6, "{l}");
    }
}
