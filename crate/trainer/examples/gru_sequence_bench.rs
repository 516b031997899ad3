//! The GRU over one PPO minibatch segment (75 steps of 2 or 4 envs, hidden 128), forward and
//! backward: burn autodiff through `FusedGru::sequence` against the written-out
//! `sasavan_trainer::gru` the update runs. Medians of 9; run it with the trainings paused:
//!
//!     cargo run --release -p sasavan-trainer --example gru_sequence_bench
use burn::tensor::{Device, Distribution, Tensor};
use sasavan_sim::rng::Pcg32;
use sasavan_trainer::layers::{new_linear, to_vec, LinearInit};
use sasavan_trainer::model::FusedGru;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let device = Device::flex().autodiff();
    let h = 128;
    let mut rng = Pcg32::new(1, 2);
    let gru = FusedGru {
        input: new_linear(&mut rng, 2 * h, 3 * h, LinearInit::Orthogonal(1.0), &device),
        hidden: new_linear(&mut rng, h, 3 * h, LinearInit::Orthogonal(1.0), &device),
        hidden_size: h,
    };
    let w = to_vec(gru.hidden.weight.val());
    let b = to_vec(gru.hidden.bias.as_ref().unwrap().val());
    for &(steps, envs) in &[(75usize, 2usize), (75, 4)] {
        let (mut burn_t, mut ours_t) = (Vec::new(), Vec::new());
        for _ in 0..9 {
            let x: Tensor<2> =
                Tensor::random([steps * envs, 3 * h], Distribution::Normal(0.0, 1.0), &device).require_grad();
            let masks = Tensor::<2>::ones([steps * envs, 1], &device);
            let t = Instant::now();
            let out = gru.sequence(x.clone(), Tensor::zeros([envs, h], &device), masks, steps, envs);
            let _g = out.sum().backward();
            burn_t.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            let xv = to_vec(x.clone());
            let rec = sasavan_trainer::gru::Recurrent { weight: &w, bias: &b, hidden: h };
            let (_s, tape) =
                sasavan_trainer::gru::forward(rec, &xv, &vec![0.0; envs * h], &vec![1.0; steps * envs], steps, envs);
            let g = sasavan_trainer::gru::backward(rec, &tape, &vec![1.0; steps * envs * h]);
            std::hint::black_box(g);
            ours_t.push(t.elapsed().as_secs_f64());
        }
        println!(
            "steps {steps} envs {envs}: burn sequence fwd+bwd {:.2} ms, written out {:.2} ms",
            median(burn_t) * 1e3,
            median(ours_t) * 1e3
        );
    }
}
