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
pub mod site;

pub use folder::load_sound_folder;

use sasavan_sim::acoustics::{AcousticConfig, Hrtf, MeasuredHrtf, MeasuredHrtfData};
use sasavan_sim::audio::decode::decode_clip;
use sasavan_sim::audio::library::{RecordedSound, SoundLibrary, SoundSelection};
pub use sasavan_sim::audio::pack_index::{parse_pack_index, IndexedCategory, PackIndex, PACK_INDEX_FORMAT};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rates the fetch writes clips at (SoundSpaces MP3D and Replica).
pub const CLIP_RATES_HZ: [u32; 2] = [16_000, 44_100];
/// Name of the measured HRTF in configs and in the cache.
pub const MEASURED_HRTF_NAME: &str = "kemar-openal-44100";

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

/// Where a cache keeps its `pack.json`.
pub fn index_path(cache: &Path) -> PathBuf {
    cache.join("pack.json")
}

/// The index of a completed fetch, `None` if there is none.
pub fn read_index(cache: &Path) -> Result<Option<PackIndex>, PackError> {
    let path = index_path(cache);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_error(&path)(e)),
    };
    let file = path.display().to_string();
    parse_pack_index(&bytes, &file).map(Some).map_err(|reason| PackError::Invalid { file, reason })
}

pub fn clip_path(cache: &Path, rate_hz: u32, category: &str, variant: u32) -> PathBuf {
    cache.join("clips").join(rate_hz.to_string()).join(category).join(format!("{variant:02}.wav"))
}

/// The pack's categories with clips at `sample_rate_hz` (read from the nearest stored rate and
/// resampled if needed); `None` when the cache holds no completed fetch.
pub fn load_pack(cache: &Path, sample_rate_hz: u32) -> Result<Option<Vec<RecordedSound>>, PackError> {
    let Some(index) = read_index(cache)? else { return Ok(None) };
    let stored = if index.rates_hz.contains(&sample_rate_hz) {
        sample_rate_hz
    } else {
        *index.rates_hz.iter().max().ok_or_else(|| PackError::Invalid {
            file: index_path(cache).display().to_string(),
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
            split: c.sound_split(),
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
