//! The building blocks the AV-Nav network ([`crate::model`]) and the SA² heads ([`crate::sa2`])
//! are both made of: flat data to tensors and back, and deterministically initialised `Linear`
//! layers ([`crate::init`]). Apart from both so that the heads do not depend on the network that
//! holds them.

use crate::init;
use burn::module::Param;
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use sasavan_sim::rng::Pcg32;

pub(crate) fn param1(data: Vec<f32>, device: &Device) -> Param<Tensor<1>> {
    let n = data.len();
    Param::from_data(TensorData::new(data, [n]), device)
}

pub(crate) fn param2(data: Vec<f32>, shape: [usize; 2], device: &Device) -> Param<Tensor<2>> {
    Param::from_data(TensorData::new(data, shape), device)
}

/// A burn `Linear` from a PyTorch-layout `[out, in]` weight and a bias.
pub fn linear_from_torch(weight_out_in: &[f32], bias: Vec<f32>, d_in: usize, d_out: usize, device: &Device) -> Linear {
    Linear {
        weight: param2(init::transpose(weight_out_in, d_out, d_in), [d_in, d_out], device),
        bias: Some(param1(bias, device)),
    }
}

/// How a Linear is initialised.
#[derive(Clone, Copy, Debug)]
pub enum LinearInit {
    /// Orthogonal with a gain, zero bias (GRU, actor, critic).
    Orthogonal(f64),
    /// The reference encoders' Kaiming normal, zero bias.
    KaimingReference,
    /// PyTorch's default (the SA² heads).
    PytorchDefault,
}

pub fn new_linear(rng: &mut Pcg32, d_in: usize, d_out: usize, how: LinearInit, device: &Device) -> Linear {
    let (w, b) = match how {
        LinearInit::Orthogonal(gain) => (init::orthogonal(rng, d_out, d_in, gain), vec![0.0; d_out]),
        LinearInit::KaimingReference => (init::kaiming_normal_reference(rng, d_out * d_in, d_in), vec![0.0; d_out]),
        LinearInit::PytorchDefault => {
            let w = init::pytorch_default_uniform(rng, d_out * d_in, d_in);
            (w, init::pytorch_default_uniform(rng, d_out, d_in))
        }
    };
    linear_from_torch(&w, b, d_in, d_out, device)
}

/// Builds a `[B, H, W, C]` tensor from flat data.
pub fn tensor4(data: Vec<f32>, shape: [usize; 4], device: &Device) -> Tensor<4> {
    Tensor::from_data(TensorData::new(data, shape), device)
}

pub fn tensor2(data: Vec<f32>, shape: [usize; 2], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data, shape), device)
}

/// Reads a float tensor back as a flat vector.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_into_vec::<f32>().unwrap_or_default()
}
