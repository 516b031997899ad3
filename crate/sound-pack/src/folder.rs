//! A user's folder of recordings (`--sounds DIR` / `--dir DIR`) read into library sounds: the
//! one folder walk the CLI and the trainer share.

use crate::{io_error, PackError};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::decode::{category_from_path, decode_clip, MAX_FILE_BYTES};
use sasavan_sim::audio::library::UserSound;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Decodes every WAV/OGG/FLAC file under `dir` (one level of subfolders) into one-second clips
/// at `sample_rate_hz`, grouped by category (subfolder name, else file stem). User sounds count
/// as unheard (`test` split). Returns the sounds and one message per file that was skipped
/// (unreadable, larger than [`MAX_FILE_BYTES`], or not decodable), naming the file and why.
pub fn load_sound_folder(dir: &Path, sample_rate_hz: u32) -> Result<(Vec<UserSound>, Vec<String>), PackError> {
    let list = |d: &Path| -> Result<Vec<PathBuf>, PackError> {
        let mut paths = Vec::new();
        for entry in std::fs::read_dir(d).map_err(io_error(d))? {
            paths.push(entry.map_err(io_error(d))?.path());
        }
        Ok(paths)
    };
    let mut files = Vec::new();
    for path in list(dir)? {
        if path.is_dir() {
            files.extend(list(&path)?);
        } else {
            files.push(path);
        }
    }
    files.sort();
    let mut by_category: BTreeMap<String, Vec<Arc<[f32]>>> = BTreeMap::new();
    let mut problems = Vec::new();
    for path in files {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("wav" | "ogg" | "oga" | "flac")) {
            continue;
        }
        let relative = path.strip_prefix(dir).unwrap_or(&path).to_string_lossy().replace('\\', "/");
        match read_bounded(&path) {
            Ok(bytes) => match decode_clip(&bytes, &path.display().to_string(), sample_rate_hz) {
                Ok(clip) => by_category.entry(category_from_path(&relative)).or_default().push(clip.into()),
                Err(e) => problems.push(e.to_string()),
            },
            Err(e) => problems.push(format!("{}: {e}", path.display())),
        }
    }
    let sounds = by_category
        .into_iter()
        .map(|(name, variants)| UserSound { name, split: SoundSplit::Test, sample_rate_hz, variants })
        .collect();
    Ok((sounds, problems))
}

/// Reads at most [`MAX_FILE_BYTES`] + 1 bytes (through `Read::take`, so a file that grows while
/// read cannot exceed it); a larger file is an error.
fn read_bounded(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {MAX_FILE_BYTES} bytes, the most a sound file may have"),
        ));
    }
    Ok(bytes)
}
