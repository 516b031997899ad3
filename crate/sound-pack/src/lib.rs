//! The real recorded sound pack and the measured HRTF: fetched from pinned Debian packages into
//! a git-ignored cache ([`fetch`]), read back into the simulator's sound library ([`load_pack`],
//! [`library`]) and acoustic config ([`attach_hrtf`]).
//!
//! The simulator stays file-free: this crate reads the cache and hands it clips and bytes.
//! Nothing fetched is committed; the committed [`manifest`] says what to fetch and checks it.
//!
//! **Cache** ([`cache_dir`]): `--cache DIR`, else `$SASAVAN_SOUND_CACHE`, else `.cache/sound-pack`
//! in the workspace (git-ignored). Layout:
//!
//! ```text
//! pack.json                     index: manifest hash, categories (split, cluster, variants,
//!                               sources, licences), what was skipped and why
//! CREDITS.md                    every member's package, author and licence
//! clips/{16000,44100}/<category>/<variant>.wav   one-second mono clips, 16-bit PCM
//! hrtf/kemar-openal-44100.sashrtf                the measured HRTF (sasavan-hrtf/1)
//! debs/                         the downloaded packages (deleted after a successful fetch)
//! ```

pub mod containers;
pub mod fetch;
mod folder;
pub mod manifest;
pub mod mhr;

pub use folder::load_sound_folder;

use sasavan_sim::acoustics::{AcousticConfig, Hrtf, MeasuredHrtf, MeasuredHrtfData};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::decode::decode_clip;
use sasavan_sim::audio::library::{RecordedSound, SoundLibrary, SoundSelection};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rates the fetch writes clips at (SoundSpaces MP3D and Replica).
pub const CLIP_RATES_HZ: [u32; 2] = [16_000, 44_100];
/// Name of the measured HRTF in configs and in the cache.
pub const MEASURED_HRTF_NAME: &str = "kemar-openal-44100";
/// Format tag of `pack.json`.
pub const INDEX_FORMAT: &str = "sasavan-sound-pack-cache/1";

/// Errors of reading or fetching the pack.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{file}: {reason}")]
    Invalid { file: String, reason: String },
    #[error(transparent)]
    Manifest(#[from] manifest::ManifestError),
    #[error("the real sound pack is not in {cache} (run `sasavan sounds fetch`, or pick the embedded bank)")]
    NotFetched { cache: String },
    #[error("{0}")]
    Tool(String),
}

pub(crate) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> PackError + '_ {
    move |source| PackError::Io { path: path.display().to_string(), source }
}

/// The cache folder: `explicit`, else `$SASAVAN_SOUND_CACHE`, else `.cache/sound-pack` at the
/// workspace root this crate was built in.
pub fn cache_dir(explicit: Option<&Path>) -> PathBuf {
    if let Some(p) = explicit {
        return p.to_path_buf();
    }
    if let Some(p) = std::env::var_os("SASAVAN_SOUND_CACHE").filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    crate_dir.parent().and_then(Path::parent).unwrap_or(crate_dir).join(".cache").join("sound-pack")
}

/// `pack.json`: what a completed fetch left in the cache.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PackIndex {
    pub format: String,
    /// sha256 of the processing version and the manifest the pack was built from (a change of
    /// either means a rebuild).
    pub manifest_sha256: String,
    pub rates_hz: Vec<u32>,
    pub categories: Vec<IndexedCategory>,
    /// The HRTF file, relative to the cache; `None` if its package was unavailable.
    pub hrtf: Option<String>,
    /// Members, variants or categories left out, with the reason.
    pub skipped: Vec<String>,
    /// A package could not be downloaded or extracted: the next fetch tries again.
    #[serde(default)]
    pub incomplete: bool,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IndexedCategory {
    pub name: String,
    pub group: String,
    pub cluster: String,
    pub split: String,
    pub variants: u32,
    /// Packages, `, `-separated.
    pub source: String,
    /// Licences, `; `-separated.
    pub licence: String,
}

impl PackIndex {
    pub fn path(cache: &Path) -> PathBuf {
        cache.join("pack.json")
    }

    /// The index of a completed fetch, `None` if there is none.
    pub fn read(cache: &Path) -> Result<Option<PackIndex>, PackError> {
        let path = PackIndex::path(cache);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io_error(&path)(e)),
        };
        let index: PackIndex = serde_json::from_slice(&bytes)
            .map_err(|e| PackError::Invalid { file: path.display().to_string(), reason: e.to_string() })?;
        if index.format != INDEX_FORMAT {
            return Err(PackError::Invalid {
                file: path.display().to_string(),
                reason: format!("format {:?}, expected {INDEX_FORMAT:?} (re-run `sasavan sounds fetch`)", index.format),
            });
        }
        Ok(Some(index))
    }
}

pub fn clip_path(cache: &Path, rate_hz: u32, category: &str, variant: u32) -> PathBuf {
    cache.join("clips").join(rate_hz.to_string()).join(category).join(format!("{variant:02}.wav"))
}

fn split_of(s: &str) -> SoundSplit {
    match s {
        "train" => SoundSplit::Train,
        "val" => SoundSplit::Val,
        _ => SoundSplit::Test,
    }
}

/// The pack's categories with clips at `sample_rate_hz` (read from the nearest stored rate and
/// resampled if needed); `None` when the cache holds no completed fetch.
pub fn load_pack(cache: &Path, sample_rate_hz: u32) -> Result<Option<Vec<RecordedSound>>, PackError> {
    let Some(index) = PackIndex::read(cache)? else { return Ok(None) };
    let stored = if index.rates_hz.contains(&sample_rate_hz) {
        sample_rate_hz
    } else {
        *index.rates_hz.iter().max().ok_or_else(|| PackError::Invalid {
            file: PackIndex::path(cache).display().to_string(),
            reason: "no clip rates".into(),
        })?
    };
    let mut out = Vec::with_capacity(index.categories.len());
    for c in &index.categories {
        let mut variants = Vec::with_capacity(c.variants as usize);
        for v in 0..c.variants {
            let path = clip_path(cache, stored, &c.name, v);
            let bytes = std::fs::read(&path).map_err(io_error(&path))?;
            let clip = decode_clip(&bytes, &path.display().to_string(), sample_rate_hz)
                .map_err(|e| PackError::Invalid { file: path.display().to_string(), reason: e.reason.to_string() })?;
            variants.push(Arc::from(clip));
        }
        out.push(RecordedSound {
            name: c.name.clone(),
            family: c.group.clone(),
            split: split_of(&c.split),
            sample_rate_hz,
            variants,
            source: c.source.clone(),
            licence: c.licence.clone(),
        });
    }
    Ok(Some(out))
}

/// The sound library of `selection`. The embedded bank needs nothing; the real pack must have
/// been fetched into `cache` ([`PackError::NotFetched`] otherwise).
pub fn library(selection: SoundSelection, cache: &Path, sample_rate_hz: u32) -> Result<SoundLibrary, PackError> {
    if !selection.includes_real() {
        return Ok(SoundLibrary::embedded());
    }
    let pack = load_pack(cache, sample_rate_hz)?
        .ok_or_else(|| PackError::NotFetched { cache: cache.display().to_string() })?;
    Ok(SoundLibrary::select(selection, pack))
}

/// The measured HRTF from the cache, `None` if it was not fetched.
pub fn load_hrtf(cache: &Path) -> Result<Option<Arc<MeasuredHrtfData>>, PackError> {
    let path = cache.join("hrtf").join(format!("{MEASURED_HRTF_NAME}.sashrtf"));
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_error(&path)(e)),
    };
    let data = MeasuredHrtfData::from_bytes(&bytes, &path.display().to_string())
        .map_err(|e| PackError::Invalid { file: path.display().to_string(), reason: e.reason })?;
    Ok(Some(Arc::new(data)))
}

/// Attaches the data of a measured HRTF that `config` names (config files hold only its name).
/// Leaves other head models alone.
pub fn attach_hrtf(config: &mut AcousticConfig, cache: &Path) -> Result<(), PackError> {
    if let Hrtf::Measured(m) = &config.hrtf {
        if m.data.is_some() {
            return Ok(());
        }
        if m.name != MEASURED_HRTF_NAME {
            return Err(PackError::Invalid {
                file: "acoustic config".into(),
                reason: format!("hrtf.name: unknown measured HRTF {:?} (known: {MEASURED_HRTF_NAME})", m.name),
            });
        }
        let data = load_hrtf(cache)?.ok_or_else(|| PackError::NotFetched { cache: cache.display().to_string() })?;
        config.hrtf = Hrtf::Measured(MeasuredHrtf::new(MEASURED_HRTF_NAME, data));
    }
    Ok(())
}
