//! Integrity checks shared by whoever writes or reads a trained policy: the SHA-256 digests
//! that exported graphs (in their [`crate::ModelCard`]) and the trainer's checkpoints carry.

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
