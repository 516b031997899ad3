//! Training checkpoints: everything a run needs to continue *exactly* — weights, Adam moments,
//! the trainer's RNG, the recurrent state and masks, each env's position in its episode stream,
//! the metric window and the schedules' progress.
//!
//! Format: `SASAVAN-CKPT\0\0\0\0` (16 bytes), a little-endian u64 header length, the header as
//! JSON ([`CheckpointHeader`]), then the tensors as little-endian f32 at the offsets the header
//! lists, then a 40-byte checksum trailer: [`CHECKSUM_TAG`] and the SHA-256 of every byte before
//! it. Files are written to a temporary name and renamed, so a killed run never leaves a
//! half-written checkpoint behind.
//!
//! The trailer came later (issue 23) and is why the format is still version 1: files written
//! before it end right after the tensors and load as before, unchecked; readers from before it
//! ignore the trailer (it is whole f32 values past the last tensor), so either build resumes
//! from either's files. A file with the trailer whose digest does not match, or with bytes
//! after the tensors that are not a trailer, is an error naming the file.

use crate::config::TrainConfig;
use crate::optim::{Adam, Moments, NamedTensor};
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_sim::rng::Pcg32;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

const MAGIC: &[u8; 16] = b"SASAVAN-CKPT\0\0\0\0";
pub const FORMAT_VERSION: u32 = 1;
/// Starts the checksum trailer; the 32-byte SHA-256 follows.
pub const CHECKSUM_TAG: &[u8; 8] = b"CKSHA256";
/// Tag + digest: a whole number of f32 values, so that readers without the trailer skip it.
const TRAILER_LEN: usize = CHECKSUM_TAG.len() + 32;

/// How to bring an env back to where it was: replay its resets and the current episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnvReplay {
    /// `reset` calls so far, the seeded first one included.
    pub resets: u64,
    /// Action ids taken since the last reset.
    pub actions: Vec<u8>,
}

/// Where training stands.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainProgress {
    /// Updates completed.
    pub updates: u64,
    pub env_steps: u64,
    pub episodes: u64,
    pub wall_clock_s: f64,
    pub best_val_spl: Option<f32>,
    /// SoftSPL of the best validation (the tie-breaker while every SPL is 0).
    #[serde(default)]
    pub best_val_softspl: Option<f32>,
    pub best_update: Option<u64>,
    /// AV-WaN: primitive env steps so far (`env_steps` counts its waypoint decisions). Absent for
    /// AV-Nav, whose checkpoints stay as they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub primitive_steps: Option<u64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TensorEntry {
    pub name: String,
    pub shape: Vec<usize>,
    /// Offset into the blob, in f32 values.
    pub offset: usize,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointHeader {
    pub format: u32,
    pub config: TrainConfig,
    pub progress: TrainProgress,
    pub rng: Pcg32,
    pub envs: Vec<EnvReplay>,
    /// Mask for each env's next step.
    pub masks: Vec<f32>,
    /// The progress bar's metric window, oldest first.
    pub window: Vec<EpisodeMetrics>,
    pub adam_steps: u64,
    pub git_commit: Option<String>,
    pub tensors: Vec<TensorEntry>,
}

/// A checkpoint in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub header: CheckpointHeader,
    pub parameters: Vec<NamedTensor>,
    pub adam: Adam,
    /// Recurrent state `[N, H]` for each env's next step (before masking).
    pub gru_state: Vec<f32>,
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{file}: {reason}")]
    Io { file: String, reason: String },
    #[error("{file}: not a sasavan checkpoint: {reason}")]
    Format { file: String, reason: String },
    #[error(
        "{file}: the checkpoint is damaged: its SHA-256 is {computed}, its trailer says {stored} (flipped or \
         missing bytes); resume from an earlier checkpoint"
    )]
    Checksum { file: String, stored: String, computed: String },
}

impl Checkpoint {
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut header = self.header.clone();
        header.adam_steps = self.adam.steps;
        header.tensors.clear();
        let mut blob: Vec<f32> = Vec::new();
        let mut push = |name: String, shape: Vec<usize>, data: &[f32], tensors: &mut Vec<TensorEntry>| {
            tensors.push(TensorEntry { name, shape, offset: blob.len() });
            blob.extend_from_slice(data);
        };
        let mut tensors = Vec::new();
        for p in &self.parameters {
            push(format!("model/{}", p.path), p.shape.clone(), &p.data, &mut tensors);
        }
        for (path, m) in &self.adam.moments {
            push(format!("adam.first/{path}"), vec![m.first.len()], &m.first, &mut tensors);
            push(format!("adam.second/{path}"), vec![m.second.len()], &m.second, &mut tensors);
        }
        push("gru_state".into(), vec![self.gru_state.len()], &self.gru_state, &mut tensors);
        header.tensors = tensors;
        let json = serde_json::to_vec(&header).unwrap_or_default();
        let mut out = Vec::with_capacity(24 + json.len() + blob.len() * 4);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        for v in blob {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let digest = sasavan_policy::integrity::sha256(&out);
        out.extend_from_slice(CHECKSUM_TAG);
        out.extend_from_slice(&digest);
        out
    }

    /// The file without its checksum trailer, once the trailer's digest is checked; a file
    /// without one (written before the trailer existed) as it is.
    fn verified_body<'a>(bytes: &'a [u8], file: &str) -> Result<&'a [u8], CheckpointError> {
        let Some(split) = bytes.len().checked_sub(TRAILER_LEN) else { return Ok(bytes) };
        let (body, trailer) = bytes.split_at(split);
        let (tag, stored) = trailer.split_at(CHECKSUM_TAG.len());
        if tag != CHECKSUM_TAG {
            return Ok(bytes);
        }
        let computed = sasavan_policy::integrity::sha256(body);
        if computed != stored {
            let hex = sasavan_policy::integrity::hex;
            return Err(CheckpointError::Checksum {
                file: file.to_string(),
                stored: hex(stored),
                computed: hex(&computed),
            });
        }
        Ok(body)
    }

    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Checkpoint, CheckpointError> {
        let bad = |reason: String| CheckpointError::Format { file: file.to_string(), reason };
        let bytes = Self::verified_body(bytes, file)?;
        if bytes.len() < 24 || &bytes[..16] != MAGIC {
            return Err(bad("missing the SASAVAN-CKPT magic".into()));
        }
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&bytes[16..24]);
        let json_len = u64::from_le_bytes(len_bytes) as usize;
        let json_end = 24usize
            .checked_add(json_len)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| bad("truncated header".into()))?;
        let header: CheckpointHeader =
            serde_json::from_slice(&bytes[24..json_end]).map_err(|e| bad(format!("header: {e}")))?;
        if header.format != FORMAT_VERSION {
            return Err(bad(format!("format version {} (this build reads {FORMAT_VERSION})", header.format)));
        }
        let blob = &bytes[json_end..];
        if !blob.len().is_multiple_of(4) {
            return Err(bad("tensor data is not a whole number of f32 values".into()));
        }
        let values = blob.len() / 4;
        // Exactly the tensors: anything after them would be a damaged checksum trailer.
        let listed = header.tensors.iter().try_fold(0usize, |end, e| {
            e.shape
                .iter()
                .try_fold(1usize, |n, &d| n.checked_mul(d))
                .and_then(|n| n.checked_add(e.offset))
                .map(|x| end.max(x))
        });
        match listed {
            Some(listed) if listed < values => {
                return Err(bad(format!(
                    "{} bytes follow the last tensor that are not a checksum trailer (a damaged trailer?)",
                    (values - listed) * 4
                )))
            }
            None => return Err(bad("a tensor's shape or offset overflows".into())),
            _ => {}
        }
        let read = |e: &TensorEntry| -> Result<Vec<f32>, CheckpointError> {
            let len: usize = e.shape.iter().product();
            let end = e.offset.checked_add(len).filter(|&x| x <= values).ok_or_else(|| {
                bad(format!("tensor \"{}\" ({:?} at {}) runs past the end of the file", e.name, e.shape, e.offset))
            })?;
            Ok(blob[e.offset * 4..end * 4]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect())
        };
        let mut parameters = Vec::new();
        let mut first: BTreeMap<String, Vec<f32>> = BTreeMap::new();
        let mut second: BTreeMap<String, Vec<f32>> = BTreeMap::new();
        let mut gru_state = None;
        for e in &header.tensors {
            let data = read(e)?;
            // Training stops before it saves non-finite weights, so these mean a damaged file.
            if let Some((i, v)) = sasavan_policy::integrity::first_non_finite(&data) {
                return Err(bad(format!("tensor \"{}\" holds {v} at index {i}: NaN or infinite values", e.name)));
            }
            if let Some(path) = e.name.strip_prefix("model/") {
                parameters.push(NamedTensor { path: path.to_string(), shape: e.shape.clone(), data });
            } else if let Some(path) = e.name.strip_prefix("adam.first/") {
                first.insert(path.to_string(), data);
            } else if let Some(path) = e.name.strip_prefix("adam.second/") {
                second.insert(path.to_string(), data);
            } else if e.name == "gru_state" {
                gru_state = Some(data);
            } else {
                return Err(bad(format!("unknown tensor \"{}\"", e.name)));
            }
        }
        let mut moments = BTreeMap::new();
        for (path, f) in first {
            let s =
                second.remove(&path).ok_or_else(|| bad(format!("Adam state of \"{path}\" lacks its second moment")))?;
            if s.len() != f.len() {
                return Err(bad(format!("Adam moments of \"{path}\" differ in length")));
            }
            moments.insert(path, Moments { first: f, second: s });
        }
        let eps = header.config.ppo.eps;
        let adam = Adam { steps: header.adam_steps, moments, ..Adam::new(eps) };
        let gru_state = gru_state.ok_or_else(|| bad("no gru_state tensor".into()))?;
        Ok(Checkpoint { header, parameters, adam, gru_state })
    }

    pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let file = path.display().to_string();
        let bytes =
            std::fs::read(path).map_err(|e| CheckpointError::Io { file: file.clone(), reason: e.to_string() })?;
        Checkpoint::from_bytes(&bytes, &file)
    }

    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        write_atomic(path, &self.to_bytes())
    }
}

/// Puts saved parameters into `model`, checking that every parameter is present with its shape.
pub fn apply_parameters<M: burn::module::Module>(
    model: M,
    saved: &[NamedTensor],
    file: &str,
) -> Result<M, CheckpointError> {
    let by_path: BTreeMap<&str, &NamedTensor> = saved.iter().map(|p| (p.path.as_str(), p)).collect();
    let mut problem: Option<String> = None;
    let mut used = 0usize;
    let model = crate::optim::map_parameters(model, |path, shape, _values| match by_path.get(path) {
        Some(p) if p.shape == shape => {
            used += 1;
            Some(p.data.clone())
        }
        Some(p) => {
            problem.get_or_insert(format!(
                "parameter \"{path}\" has shape {:?} in the file but {shape:?} in the network",
                p.shape
            ));
            None
        }
        None => {
            problem.get_or_insert(format!("parameter \"{path}\" is missing (different model config?)"));
            None
        }
    });
    if problem.is_none() && used != saved.len() {
        problem = Some(format!("the file has {} parameters, the network {used}", saved.len()));
    }
    match problem {
        Some(reason) => Err(CheckpointError::Format { file: file.to_string(), reason }),
        None => Ok(model),
    }
}

/// Writes `bytes` to a temporary file next to `path` and renames it into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let io = |p: &Path, e: std::io::Error| CheckpointError::Io { file: p.display().to_string(), reason: e.to_string() };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp-write");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        let mut adam = Adam::new(1e-5);
        adam.steps = 3;
        adam.moments.insert("a.weight".into(), Moments { first: vec![0.5, -1.0], second: vec![0.25, 1e-30] });
        Checkpoint {
            header: CheckpointHeader {
                format: FORMAT_VERSION,
                config: TrainConfig::default(),
                progress: TrainProgress { updates: 2, env_steps: 100, best_val_spl: Some(0.1), ..Default::default() },
                rng: Pcg32::new(1, 2),
                envs: vec![EnvReplay { resets: 3, actions: vec![1, 2, 3] }],
                masks: vec![0.0, 1.0],
                window: vec![EpisodeMetrics { spl: 0.3, ..Default::default() }],
                adam_steps: 3,
                git_commit: None,
                tensors: Vec::new(),
            },
            parameters: vec![NamedTensor {
                path: "a.weight".into(),
                shape: vec![1, 2],
                data: vec![f32::MIN_POSITIVE, 7.0],
            }],
            adam,
            gru_state: vec![0.125, -3.5],
        }
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let c = sample();
        let bytes = c.to_bytes();
        let back = Checkpoint::from_bytes(&bytes, "c.ckpt").unwrap();
        assert_eq!(back.parameters, c.parameters);
        assert_eq!(back.adam, c.adam);
        assert_eq!(back.gru_state, c.gru_state);
        assert_eq!(back.header.rng, c.header.rng);
        assert_eq!(back.header.envs, c.header.envs);
        assert_eq!(back.to_bytes(), bytes);
    }

    /// A checkpoint as every build before the checksum trailer wrote it (and the long v2 runs'
    /// files are): magic, header length, JSON header, the tensors in header order, nothing after.
    fn legacy_bytes(c: &Checkpoint) -> Vec<u8> {
        let mut header = c.header.clone();
        header.adam_steps = c.adam.steps;
        let mut blob: Vec<f32> = Vec::new();
        let mut entry = |name: String, shape: Vec<usize>, data: &[f32]| {
            let e = TensorEntry { name, shape, offset: blob.len() };
            blob.extend_from_slice(data);
            e
        };
        let mut tensors: Vec<TensorEntry> =
            c.parameters.iter().map(|p| entry(format!("model/{}", p.path), p.shape.clone(), &p.data)).collect();
        for (path, m) in &c.adam.moments {
            tensors.push(entry(format!("adam.first/{path}"), vec![m.first.len()], &m.first));
            tensors.push(entry(format!("adam.second/{path}"), vec![m.second.len()], &m.second));
        }
        tensors.push(entry("gru_state".into(), vec![c.gru_state.len()], &c.gru_state));
        header.tensors = tensors;
        let json = serde_json::to_vec(&header).unwrap();
        let mut out = b"SASAVAN-CKPT\0\0\0\0".to_vec();
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        out.extend(blob.iter().flat_map(|v| v.to_le_bytes()));
        out
    }

    #[test]
    fn a_legacy_checkpoint_without_a_checksum_still_loads_exactly() {
        let c = sample();
        let legacy = legacy_bytes(&c);
        let mut back = Checkpoint::from_bytes(&legacy, "old.ckpt").unwrap();
        assert_eq!(back.header.tensors.len(), 4);
        back.header.tensors.clear();
        assert_eq!(back, c);
        // Today's file is the legacy layout with the 40-byte trailer appended: readers from before
        // the trailer, which ignore whole f32 values past the last tensor, read it unchanged.
        let current = c.to_bytes();
        assert_eq!(&current[..legacy.len()], &legacy[..]);
        assert_eq!(current.len(), legacy.len() + TRAILER_LEN);
        assert_eq!(&current[legacy.len()..legacy.len() + 8], CHECKSUM_TAG);
    }

    #[test]
    fn a_flipped_byte_anywhere_is_an_error_naming_the_file() {
        let bytes = sample().to_bytes();
        // Every byte of the file, header, tensors and trailer alike.
        for i in 0..bytes.len() {
            let mut damaged = bytes.clone();
            damaged[i] ^= 0x10;
            let e = Checkpoint::from_bytes(&damaged, "flipped.ckpt").map(|_| ()).unwrap_err().to_string();
            assert!(e.contains("flipped.ckpt"), "byte {i}: {e}");
        }
        let mut damaged = bytes.clone();
        let tensor_byte = bytes.len() - TRAILER_LEN - 5;
        damaged[tensor_byte] ^= 0x01;
        let e = Checkpoint::from_bytes(&damaged, "flipped.ckpt").unwrap_err();
        assert!(matches!(e, CheckpointError::Checksum { .. }), "{e}");
        assert!(e.to_string().contains("damaged"), "{e}");
    }

    /// NaN weights with a matching checksum (or in a legacy file) are still refused: training never
    /// saves them, so they mean a damaged file.
    #[test]
    fn nan_or_infinite_tensors_are_an_error_naming_the_file_and_tensor() {
        let mut c = sample();
        c.parameters[0].data[1] = f32::NAN;
        let e = Checkpoint::from_bytes(&c.to_bytes(), "nan.ckpt").unwrap_err().to_string();
        assert!(e.contains("nan.ckpt") && e.contains("model/a.weight") && e.contains("NaN"), "{e}");
        let mut c = sample();
        c.gru_state[0] = f32::NEG_INFINITY;
        let e = Checkpoint::from_bytes(&legacy_bytes(&c), "inf.ckpt").unwrap_err().to_string();
        assert!(e.contains("inf.ckpt") && e.contains("gru_state"), "{e}");
    }

    #[test]
    fn bytes_after_a_legacy_checkpoints_tensors_are_an_error() {
        let mut legacy = legacy_bytes(&sample());
        legacy.extend_from_slice(&[0; 8]);
        let e = Checkpoint::from_bytes(&legacy, "padded.ckpt").unwrap_err().to_string();
        assert!(e.contains("padded.ckpt") && e.contains("8 bytes follow"), "{e}");
    }

    #[test]
    fn damaged_files_are_errors_naming_the_file() {
        let bytes = sample().to_bytes();
        for cut in [0, 10, 30, bytes.len() - 3] {
            let e = Checkpoint::from_bytes(&bytes[..cut], "broken.ckpt").unwrap_err().to_string();
            assert!(e.contains("broken.ckpt"), "{e}");
        }
    }
}
