//! Integrity checks shared by whoever writes or reads a trained policy: the SHA-256 digests
//! that exported graphs (in their [`crate::ModelCard`]) and the trainer's checkpoints carry, and
//! the search for NaN or infinite values in weights and outputs.

use crate::pb;
use sha2::{Digest, Sha256};

/// SHA-256 of `bytes`.
pub fn sha256(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// Lower-case hex, as `sha256sum` prints it.
pub fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The digest an exported model's card carries: SHA-256 (hex) of its `GraphProto` as protobuf,
/// i.e. of every node, input, output and weight, but not of the `metadata_props` that hold the
/// card itself. A decoded graph encodes back to the same bytes, so a reader recomputes it from
/// what it decoded.
pub fn graph_sha256(graph: &pb::GraphProto) -> String {
    hex(&sha256(&prost::Message::encode_to_vec(graph)))
}

/// The first value of `values` that is NaN or infinite, with its index.
pub fn first_non_finite(values: &[f32]) -> Option<(usize, f32)> {
    values.iter().copied().enumerate().find(|(_, v)| !v.is_finite())
}

/// The first NaN or infinite value of a float tensor (`FLOAT` or `DOUBLE`, in `float_data`,
/// `double_data` or `raw_data`), with its index; other element types hold none.
pub fn first_non_finite_in_tensor(t: &pb::TensorProto) -> Option<(usize, f64)> {
    use pb::tensor_proto::DataType;
    let bad = |v: f64| !v.is_finite();
    if t.data_type == DataType::Float as i32 {
        let from_raw = t.raw_data.chunks_exact(4).map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])));
        t.float_data.iter().map(|&v| f64::from(v)).chain(from_raw).enumerate().find(|&(_, v)| bad(v))
    } else if t.data_type == DataType::Double as i32 {
        let from_raw = t.raw_data.chunks_exact(8).map(|c| {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            f64::from_le_bytes(b)
        });
        t.double_data.iter().copied().chain(from_raw).enumerate().find(|&(_, v)| bad(v))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_values_are_found_in_every_float_encoding() {
        assert_eq!(first_non_finite(&[0.0, 1.0, f32::NAN]).map(|(i, _)| i), Some(2));
        assert_eq!(first_non_finite(&[0.0, f32::MAX]), None);
        let float = pb::TensorProto {
            data_type: pb::tensor_proto::DataType::Float as i32,
            float_data: vec![1.0, f32::INFINITY],
            ..Default::default()
        };
        assert_eq!(first_non_finite_in_tensor(&float), Some((1, f64::INFINITY)));
        let raw = pb::TensorProto {
            data_type: pb::tensor_proto::DataType::Float as i32,
            raw_data: [0.5f32, f32::NAN].iter().flat_map(|v| v.to_le_bytes()).collect(),
            ..Default::default()
        };
        assert_eq!(first_non_finite_in_tensor(&raw).map(|(i, _)| i), Some(1));
        let double = pb::TensorProto {
            data_type: pb::tensor_proto::DataType::Double as i32,
            raw_data: f64::NEG_INFINITY.to_le_bytes().to_vec(),
            ..Default::default()
        };
        assert_eq!(first_non_finite_in_tensor(&double), Some((0, f64::NEG_INFINITY)));
        let ints = pb::TensorProto {
            data_type: pb::tensor_proto::DataType::Int64 as i32,
            int64_data: vec![1, 2],
            ..Default::default()
        };
        assert_eq!(first_non_finite_in_tensor(&ints), None);
    }
}
