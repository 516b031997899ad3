//! Adam with a global gradient-norm clip, over a burn module's parameters addressed by path.
//!
//! Written out rather than burn's `ModuleOptimizer` for three reasons: the reference clips the
//! norm of *all* gradients together (`clip_grad_norm_`; burn clips per parameter), the state
//! must round-trip through our checkpoints bit for bit (plain `Vec<f32>` keyed by parameter path,
//! independent of burn's run-time parameter ids), and the update is then trivially
//! deterministic. The arithmetic is PyTorch's `torch.optim.Adam`.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::{Gradients, Tensor, TensorData};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A parameter's values with its path (`gru.input.weight`) and shape.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedTensor {
    pub path: String,
    pub shape: Vec<usize>,
    pub data: Vec<f32>,
}

#[derive(Default)]
struct PathTracker {
    path: Vec<String>,
}

impl PathTracker {
    fn enter(&mut self, name: &str) {
        self.path.push(name.to_string());
    }
    fn exit(&mut self) {
        self.path.pop();
    }
    fn current(&self) -> String {
        self.path.join(".")
    }
}

fn tensor_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_into_vec::<f32>().unwrap_or_default()
}

struct Collect<'a> {
    tracker: PathTracker,
    grads: Option<&'a Gradients>,
    out: Vec<NamedTensor>,
}

impl ModuleVisitor for Collect<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.tracker.enter(name);
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.tracker.exit();
    }
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let value = param.val();
        let shape = value.dims().to_vec();
        let tensor = match self.grads {
            Some(g) => match value.grad(g) {
                Some(grad) => grad,
                None => return,
            },
            None => value,
        };
        self.out.push(NamedTensor { path: self.tracker.current(), shape, data: tensor_vec(tensor) });
    }
}

/// Every float parameter of `module` with its path, in visiting order.
pub fn named_parameters<M: Module>(module: &M) -> Vec<NamedTensor> {
    let mut v = Collect { tracker: PathTracker::default(), grads: None, out: Vec::new() };
    module.visit(&mut v);
    v.out
}

/// The gradient of every parameter that has one.
pub fn named_gradients<M: Module>(module: &M, grads: &Gradients) -> Vec<NamedTensor> {
    let mut v = Collect { tracker: PathTracker::default(), grads: Some(grads), out: Vec::new() };
    module.visit(&mut v);
    v.out
}

/// `a + b` per parameter, in `a`'s order (both from [`named_gradients`] of the same module).
/// A parameter only one of them has a gradient for keeps that one.
pub fn add_gradients(a: Vec<NamedTensor>, b: Vec<NamedTensor>) -> Vec<NamedTensor> {
    let mut others: BTreeMap<String, NamedTensor> = b.into_iter().map(|g| (g.path.clone(), g)).collect();
    let mut sum: Vec<NamedTensor> = a
        .into_iter()
        .map(|mut g| {
            if let Some(other) = others.remove(&g.path) {
                for (x, y) in g.data.iter_mut().zip(&other.data) {
                    *x += y;
                }
            }
            g
        })
        .collect();
    // Paths only `b` has (a head one shard had no sample for) follow, in path order.
    sum.extend(others.into_values());
    sum
}

struct Replace<'a, F: FnMut(&str, &[usize], Vec<f32>) -> Option<Vec<f32>>> {
    tracker: PathTracker,
    update: &'a mut F,
}

impl<F: FnMut(&str, &[usize], Vec<f32>) -> Option<Vec<f32>>> ModuleMapper for Replace<'_, F> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.tracker.enter(name);
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.tracker.exit();
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let shape = tensor.dims();
        let path = self.tracker.current();
        let device = tensor.device();
        let autodiff = tensor.is_autodiff();
        let values = tensor_vec(tensor.clone());
        match (self.update)(&path, &shape, values) {
            Some(new) => {
                let mut t = Tensor::<D>::from_data(TensorData::new(new, shape), &device);
                if autodiff {
                    t = t.require_grad();
                }
                Param::from_mapped_value(id, t, mapper)
            }
            None => Param::from_mapped_value(id, tensor, mapper),
        }
    }
}

/// Rebuilds every float parameter through `update(path, shape, values)`; `None` keeps it.
pub fn map_parameters<M: Module, F: FnMut(&str, &[usize], Vec<f32>) -> Option<Vec<f32>>>(
    module: M,
    mut update: F,
) -> M {
    let mut m = Replace { tracker: PathTracker::default(), update: &mut update };
    module.map(&mut m)
}

/// Adam's moments for one parameter.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    pub first: Vec<f32>,
    pub second: Vec<f32>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// Number of steps taken (PyTorch keeps one per parameter; all ours step together).
    pub steps: u64,
    pub moments: BTreeMap<String, Moments>,
}

/// What one optimiser step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepStats {
    /// Global L2 norm of the gradients before clipping.
    pub grad_norm: f64,
}

impl Adam {
    pub fn new(eps: f64) -> Adam {
        Adam { beta1: 0.9, beta2: 0.999, eps, steps: 0, moments: BTreeMap::new() }
    }

    /// Clips all gradients to a global norm of `max_grad_norm` (as `clip_grad_norm_`), then
    /// takes an Adam step with learning rate `lr`.
    pub fn step<M: Module>(&mut self, module: M, grads: &Gradients, lr: f64, max_grad_norm: f64) -> (M, StepStats) {
        let gradients = named_gradients(&module, grads);
        self.step_named(module, gradients, lr, max_grad_norm)
    }

    /// [`Adam::step`] with the gradients already read out (e.g. summed over shards).
    pub fn step_named<M: Module>(
        &mut self,
        module: M,
        gradients: Vec<NamedTensor>,
        lr: f64,
        max_grad_norm: f64,
    ) -> (M, StepStats) {
        let sum_sq: f64 = gradients.iter().flat_map(|g| g.data.iter()).map(|&x| f64::from(x) * f64::from(x)).sum();
        let grad_norm = sum_sq.sqrt();
        let clip = (max_grad_norm / (grad_norm + 1e-6)).min(1.0);
        let mut by_path: BTreeMap<String, Vec<f32>> = gradients.into_iter().map(|g| (g.path, g.data)).collect();
        self.steps += 1;
        let t = self.steps as i32;
        let (b1, b2, eps) = (self.beta1, self.beta2, self.eps);
        let bias1 = 1.0 - b1.powi(t);
        let bias2_sqrt = (1.0 - b2.powi(t)).sqrt();
        let step_size = lr / bias1;
        let moments = &mut self.moments;
        let module = map_parameters(module, |path, _shape, mut values| {
            let grad = by_path.remove(path)?;
            let m = moments
                .entry(path.to_string())
                .or_insert_with(|| Moments { first: vec![0.0; values.len()], second: vec![0.0; values.len()] });
            for (((p, &g), m1), m2) in values.iter_mut().zip(&grad).zip(m.first.iter_mut()).zip(m.second.iter_mut()) {
                let g = f64::from(g) * clip;
                let first = b1 * f64::from(*m1) + (1.0 - b1) * g;
                let second = b2 * f64::from(*m2) + (1.0 - b2) * g * g;
                *m1 = first as f32;
                *m2 = second as f32;
                let denom = f64::from(*m2).sqrt() / bias2_sqrt + eps;
                *p = (f64::from(*p) - step_size * f64::from(*m1) / denom) as f32;
            }
            Some(values)
        });
        (module, StepStats { grad_norm })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{new_linear, tensor2, to_vec, LinearInit};
    use burn::tensor::Device;
    use sasavan_sim::rng::Pcg32;

    #[test]
    fn first_step_moves_each_weight_by_lr_against_its_gradient_sign() {
        let device = Device::flex().autodiff();
        let layer = new_linear(&mut Pcg32::new(0, 0), 2, 1, LinearInit::PytorchDefault, &device);
        let before = to_vec(layer.weight.val());
        let x = tensor2(vec![1.0, -1.0], [1, 2], &device);
        let grads = layer.forward(x).sum().backward();
        let mut adam = Adam::new(1e-8);
        let (layer, stats) = adam.step(layer, &grads, 0.01, 100.0);
        // d/dw of w·x is x = (1, −1); Adam's first step is lr · sign(g).
        let after = to_vec(layer.weight.val());
        assert!((after[0] - (before[0] - 0.01)).abs() < 1e-6 && (after[1] - (before[1] + 0.01)).abs() < 1e-6);
        assert!((stats.grad_norm - 3f64.sqrt()).abs() < 1e-6, "{}", stats.grad_norm); // w grads (1,−1), bias 1
        assert_eq!(named_parameters(&layer).iter().map(|p| p.path.as_str()).collect::<Vec<_>>(), ["weight", "bias"]);
    }
}
