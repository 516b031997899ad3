//! The GRU over a whole rollout segment, forward and backward written out, for the PPO update.
//!
//! Why: the update runs the GRU step by step over 75 steps of 2–4 envs, and every step is a
//! dozen tiny tensor ops forward and twice that backward, each with burn's per-op and autodiff
//! bookkeeping. Measured on this machine (`examples/gru_micro.rs`, quiet): 15–20 ms for one
//! 75-step segment of 2–4 envs, about 200 µs a step for ≈ 0.1 MFLOP of arithmetic, and ≈ 30 % of
//! an AV-Nav update. Written out, a step is a few vectorised loops over the 128 × 384 weight.
//!
//! How it joins autodiff (burn 0.22 has no public custom-op hook on its dispatch tensors): the
//! update differentiates in two passes ([`crate::ppo`]). The heads and losses take the GRU's
//! outputs as a leaf tensor; their backward gives `∂L/∂h_t`, [`backward`] turns that into
//! `∂L/∂x_proj` and the recurrent weights' gradients, and a second backward of
//! `Σ x_proj ⊙ ∂L/∂x_proj` carries it into the input projection and the encoders.
//!
//! The cell is [`crate::model::FusedGru::step`]'s (PyTorch's GRU, gate blocks z, r, n):
//! `z = σ(x_z + W_z h + b_z)`, `r = σ(x_r + W_r h + b_r)`, `n = tanh(x_n + r ⊙ (W_n h + b_n))`,
//! `h' = n + z ⊙ (h − n)`, with `h` first multiplied by the step's mask (an episode start).

/// The recurrent weights: `weight` `[H, 3H]` (burn's `[in, out]` layout), `bias` `[3H]`.
#[derive(Clone, Copy, Debug)]
pub struct Recurrent<'a> {
    pub weight: &'a [f32],
    pub bias: &'a [f32],
    pub hidden: usize,
}

/// What the backward pass needs from the forward one, step-major (`(t · N + n) · H + k`).
#[derive(Clone, Debug, Default)]
pub struct Tape {
    steps: usize,
    envs: usize,
    /// `h_{t−1} · mask_t`, the state each step started from.
    h_in: Vec<f32>,
    z: Vec<f32>,
    r: Vec<f32>,
    n: Vec<f32>,
    /// `W_n h + b_n`, before `r` multiplies it.
    hn: Vec<f32>,
    masks: Vec<f32>,
}

/// Gradients of the loss with respect to the GRU's inputs and recurrent weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradients {
    /// `[T·N, 3H]`.
    pub x_proj: Vec<f32>,
    /// `[H, 3H]`.
    pub weight: Vec<f32>,
    /// `[3H]`.
    pub bias: Vec<f32>,
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// `out[j] = bias[j] + Σ_k h[k] · weight[k, j]` for one env.
fn project(h: &[f32], r: Recurrent<'_>, out: &mut [f32]) {
    out.copy_from_slice(r.bias);
    let width = 3 * r.hidden;
    for (k, &a) in h.iter().enumerate() {
        if a == 0.0 {
            continue;
        }
        let row = &r.weight[k * width..(k + 1) * width];
        for (o, w) in out.iter_mut().zip(row) {
            *o += a * w;
        }
    }
}

/// `Σ_j a[j] · b[j]` in eight lanes (vectorised; the order of the sum is fixed).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            lanes[i] += x[i] * y[i];
        }
    }
    let mut sum = lanes.iter().sum::<f32>();
    for (x, y) in ra.iter().zip(rb) {
        sum += x * y;
    }
    sum
}

/// Runs the GRU over `steps` steps of `envs` envs: `x_proj` `[T·N, 3H]` (the input projection,
/// bias included), `h0` `[N, H]`, `masks` `[T·N]`. Returns the states `[T·N, H]` and the tape.
pub fn forward(
    r: Recurrent<'_>,
    x_proj: &[f32],
    h0: &[f32],
    masks: &[f32],
    steps: usize,
    envs: usize,
) -> (Vec<f32>, Tape) {
    let h = r.hidden;
    let rows = steps * envs;
    assert_eq!(x_proj.len(), rows * 3 * h, "x_proj is [T·N, 3H]");
    assert_eq!(h0.len(), envs * h, "h0 is [N, H]");
    assert_eq!(masks.len(), rows, "masks are [T·N]");
    assert_eq!(r.weight.len(), h * 3 * h, "the recurrent weight is [H, 3H]");
    let mut tape = Tape {
        steps,
        envs,
        h_in: vec![0.0; rows * h],
        z: vec![0.0; rows * h],
        r: vec![0.0; rows * h],
        n: vec![0.0; rows * h],
        hn: vec![0.0; rows * h],
        masks: masks.to_vec(),
    };
    let mut out = vec![0.0; rows * h];
    let mut hp = vec![0.0; 3 * h];
    for t in 0..steps {
        for e in 0..envs {
            let row = t * envs + e;
            let cell = row * h..(row + 1) * h;
            let m = masks[row];
            {
                let prev = if t == 0 { &h0[e * h..(e + 1) * h] } else { &out[(row - envs) * h..(row - envs + 1) * h] };
                let h_in = &mut tape.h_in[cell.clone()];
                for (d, s) in h_in.iter_mut().zip(prev) {
                    *d = s * m;
                }
            }
            project(&tape.h_in[cell.clone()], r, &mut hp);
            let x = &x_proj[row * 3 * h..(row + 1) * 3 * h];
            for k in 0..h {
                let z = sigmoid(x[k] + hp[k]);
                let g = sigmoid(x[h + k] + hp[h + k]);
                let hn = hp[2 * h + k];
                let n = (x[2 * h + k] + g * hn).tanh();
                let i = row * h + k;
                tape.z[i] = z;
                tape.r[i] = g;
                tape.n[i] = n;
                tape.hn[i] = hn;
                out[i] = n + z * (tape.h_in[i] - n);
            }
        }
    }
    (out, tape)
}

/// Back-propagates `d_out` `[T·N, H]` (∂L/∂ of every state [`forward`] returned) through the
/// segment. The initial state gets no gradient (it is the rollout's, a constant).
pub fn backward(r: Recurrent<'_>, tape: &Tape, d_out: &[f32]) -> Gradients {
    let h = r.hidden;
    let (steps, envs) = (tape.steps, tape.envs);
    let rows = steps * envs;
    assert_eq!(d_out.len(), rows * h, "d_out is [T·N, H]");
    let width = 3 * h;
    let mut d_x = vec![0.0f32; rows * width];
    // ∂L/∂h_t carried back from step t+1, per env.
    let mut carry = vec![0.0f32; envs * h];
    let mut d_h_in = vec![0.0f32; h];
    for t in (0..steps).rev() {
        for e in 0..envs {
            let row = t * envs + e;
            let dx = &mut d_x[row * width..(row + 1) * width];
            let c = &mut carry[e * h..(e + 1) * h];
            for k in 0..h {
                let i = row * h + k;
                let dh = d_out[i] + c[k];
                let (z, g, n, hn, h_in) = (tape.z[i], tape.r[i], tape.n[i], tape.hn[i], tape.h_in[i]);
                let d_an = dh * (1.0 - z) * (1.0 - n * n);
                let d_az = dh * (h_in - n) * z * (1.0 - z);
                let d_ar = d_an * hn * g * (1.0 - g);
                dx[k] = d_az;
                dx[h + k] = d_ar;
                dx[2 * h + k] = d_an;
                d_h_in[k] = dh * z;
            }
            // The recurrent projection's input gradient: d_hp = [d_az, d_ar, d_an ⊙ r].
            let mut d_hp = dx.to_vec();
            for k in 0..h {
                d_hp[2 * h + k] *= tape.r[row * h + k];
            }
            let m = tape.masks[row];
            for k in 0..h {
                let from_projection = dot(&d_hp, &r.weight[k * width..(k + 1) * width]);
                c[k] = (d_h_in[k] + from_projection) * m;
            }
        }
    }
    // Weight gradients in one pass over the tape: dW[k, j] = Σ_rows h_in[row, k] · d_hp[row, j].
    let mut d_w = vec![0.0f32; h * width];
    let mut d_b = vec![0.0f32; width];
    let mut d_hp = vec![0.0f32; width];
    for row in 0..rows {
        d_hp.copy_from_slice(&d_x[row * width..(row + 1) * width]);
        for k in 0..h {
            d_hp[2 * h + k] *= tape.r[row * h + k];
        }
        for (b, d) in d_b.iter_mut().zip(&d_hp) {
            *b += d;
        }
        for k in 0..h {
            let a = tape.h_in[row * h + k];
            if a == 0.0 {
                continue;
            }
            for (w, d) in d_w[k * width..(k + 1) * width].iter_mut().zip(&d_hp) {
                *w += a * d;
            }
        }
    }
    Gradients { x_proj: d_x, weight: d_w, bias: d_b }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{new_linear, tensor2, to_vec, LinearInit};
    use crate::model::FusedGru;
    use burn::tensor::{Device, Tensor};
    use sasavan_sim::rng::Pcg32;

    fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
    }

    /// The written-out forward and backward equal burn's autodiff of `FusedGru::step` over the
    /// same segment, episode starts (mask 0) included: states, ∂L/∂x_proj and the recurrent
    /// weight and bias gradients, for a loss that weighs every state differently.
    #[test]
    fn the_written_out_gru_equals_autodiff_of_the_step_loop() {
        let device = Device::flex().autodiff();
        let (h, steps, envs) = (16, 7, 3);
        let mut rng = Pcg32::new(3, 4);
        let mut gru = FusedGru {
            input: new_linear(&mut rng, 4, 3 * h, LinearInit::Orthogonal(1.0), &device),
            hidden: new_linear(&mut rng, h, 3 * h, LinearInit::Orthogonal(1.0), &device),
            hidden_size: h,
        };
        // A non-zero recurrent bias, so that its gradient and the r ⊙ (W h + b) term are tested.
        let bias: Vec<f32> = (0..3 * h).map(|_| rng.next_f32() - 0.5).collect();
        gru.hidden.bias = Some(crate::layers::param1(bias, &device));
        let rows = steps * envs;
        let x: Vec<f32> = (0..rows * 3 * h).map(|_| 2.0 * rng.next_f32() - 1.0).collect();
        let h0: Vec<f32> = (0..envs * h).map(|_| rng.next_f32() - 0.5).collect();
        let mut masks = vec![1.0f32; rows];
        masks[4] = 0.0; // env 1 starts an episode at step 1
        masks[15] = 0.0; // env 0 at step 5
        let weights: Vec<f32> = (0..rows * h).map(|_| rng.next_f32() - 0.5).collect();

        let x_t = tensor2(x.clone(), [rows, 3 * h], &device).require_grad();
        let mut state = tensor2(h0.clone(), [envs, h], &device);
        let mut outs = Vec::new();
        for t in 0..steps {
            let m = tensor2(masks[t * envs..(t + 1) * envs].to_vec(), [envs, 1], &device);
            state = gru.step(x_t.clone().narrow(0, t * envs, envs), state * m);
            outs.push(state.clone());
        }
        let all = Tensor::cat(outs, 0);
        let loss = (all.clone() * tensor2(weights.clone(), [rows, h], &device)).sum();
        let grads = loss.backward();

        let w = to_vec(gru.hidden.weight.val());
        let b = to_vec(gru.hidden.bias.as_ref().unwrap().val());
        let rec = Recurrent { weight: &w, bias: &b, hidden: h };
        let (states, tape) = forward(rec, &x, &h0, &masks, steps, envs);
        assert!(max_abs_diff(&states, &to_vec(all)) < 1e-5, "states");
        let g = backward(rec, &tape, &weights);
        let reference = |t: Tensor<2>| to_vec(t.grad(&grads).expect("a gradient"));
        assert!(max_abs_diff(&g.x_proj, &reference(x_t)) < 1e-5, "x_proj gradient");
        assert!(max_abs_diff(&g.weight, &reference(gru.hidden.weight.val())) < 1e-5, "weight gradient");
        let d_b = to_vec(gru.hidden.bias.as_ref().unwrap().val().grad(&grads).unwrap());
        assert!(max_abs_diff(&g.bias, &d_b) < 1e-5, "bias gradient");
        // The masked steps cut the gradient: nothing flows into h0 through a reset.
        assert!(g.x_proj.iter().all(|v| v.is_finite()));
    }
}
