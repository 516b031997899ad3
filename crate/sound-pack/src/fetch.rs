//! `sasavan sounds fetch`: pinned `.deb`s → checked members → one-second clips, HRTF, credits.
//!
//! 1. `apt-get download <package>=<version>` for every manifest package not already in
//!    `debs/` (no root, nothing installed; apt checks each file against the signed index).
//! 2. `dpkg-deb --fsys-tarfile` streams each package's data archive; only the manifest's members
//!    are kept (in memory), and container entries are read out of `.rcc` / `opensfx.cat`.
//! 3. Each member's sha256 is checked against the manifest: a mismatch is reported and the
//!    member skipped (a later package version may have changed it).
//! 4. Members are decoded (symphonia, via the simulator's decoder), downmixed, stripped of their
//!    DC offset (its mean), and per category
//!    turned into one variant per member at 16 kHz and 44.1 kHz: a member of at least one second
//!    gives its most energetic one-second window; shorter members are **joined**: variant `i`
//!    plays member `i`, then `i+1`, … (each copy at least 0.25 s apart, 2 ms edge fades), so a
//!    category of three footsteps gives three different step sequences.
//! 5. Quality gate on every variant (see [`QUALITY`]): near-silent or clipped ones are dropped
//!    and reported.
//! 6. The HRTF is converted ([`crate::mhr`]), `CREDITS.md` and `pack.json` are written last, so
//!    an interrupted fetch leaves no index and is simply redone. A cache whose index was built
//!    from the same manifest is left alone (idempotent; `force` rebuilds).

use crate::manifest::{Manifest, Member};
use crate::{
    clip_path, index_path, io_error, read_index, IndexedCategory, PackError, PackIndex, CLIP_RATES_HZ,
    MEASURED_HRTF_NAME, PACK_INDEX_FORMAT,
};
use sasavan_sim::audio::decode::{decode_mono, one_second, resample};
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The quality gate: thresholds applied to every one-second variant and its source member.
pub const QUALITY: &str = "a variant is dropped when its one-second RMS is below -50 dBFS (near silent) or when \
                           more than 0.5 % of its source member's samples sit at full scale (clipped)";
const MIN_RMS_DBFS: f32 = -50.0;
/// Bumped whenever the processing changes what the cache holds, so older caches are rebuilt.
const PIPELINE_VERSION: &str = "sasavan-sound-pack pipeline 2 (DC removal, joined short members, quality gate)";
const MAX_CLIPPED_FRACTION: f32 = 0.005;
/// Copies of short members start at least this far apart (the simulator's repeat rule).
const MIN_PERIOD_S: f32 = 0.25;
const FADE_S: f32 = 0.002;

pub struct FetchOptions {
    pub cache: PathBuf,
    /// Rebuild even if the cache is up to date.
    pub force: bool,
    /// Keep the downloaded `.deb`s (≈ 290 MB) in `debs/`.
    pub keep_debs: bool,
    /// Draw progress bars (on a terminal).
    pub progress: bool,
}

/// What a fetch did.
pub enum FetchOutcome {
    /// The cache already holds a pack built from this manifest.
    UpToDate(PackIndex),
    Fetched {
        index: PackIndex,
        quality: Vec<MemberQuality>,
    },
    /// Nothing could be fetched (no apt, no dpkg-deb); the message says why.
    Unavailable(String),
}

/// Signal figures of one decoded member (for the listening-quality pass).
#[derive(Clone, Debug)]
pub struct MemberQuality {
    pub category: String,
    pub member: String,
    pub sample_rate_hz: u32,
    pub duration_s: f32,
    pub rms_dbfs: f32,
    pub peak: f32,
    pub clipped_fraction: f32,
    /// The member's mean (DC offset) before it was removed.
    pub dc_offset: f32,
    /// Share of the average power spectrum (16 kHz, 1024-point Hann frames) in its 8 strongest
    /// bins: near 1 for a pure synthetic tone, low for noise-like or richly textured recordings.
    pub tonality: f32,
}

fn tool_available(tool: &str) -> bool {
    Command::new(tool).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success())
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

fn bar(progress: bool, len: u64, what: &str) -> indicatif::ProgressBar {
    if !progress {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {msg}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(what.to_string());
    pb
}

/// Runs the fetch described in the module docs.
pub fn fetch(manifest: &Manifest, manifest_text: &str, options: &FetchOptions) -> Result<FetchOutcome, PackError> {
    let cache = &options.cache;
    let manifest_sha256 = sha256_hex(format!("{PIPELINE_VERSION}\n{manifest_text}").as_bytes());
    if !options.force {
        if let Some(index) = up_to_date(cache, &manifest_sha256) {
            return Ok(FetchOutcome::UpToDate(index));
        }
    }
    for tool in ["apt-get", "dpkg-deb"] {
        if !tool_available(tool) {
            return Ok(FetchOutcome::Unavailable(format!(
                "`{tool}` is not available here: the real sound pack is fetched from Debian packages, so it needs a \
                 Debian or Ubuntu machine with apt. The embedded procedural bank keeps working."
            )));
        }
    }
    let mut skipped = Vec::new();
    let debs_dir = cache.join("debs");
    std::fs::create_dir_all(&debs_dir).map_err(io_error(&debs_dir))?;
    let debs = download(manifest, &debs_dir, &mut skipped)?;
    let mut incomplete = debs.len() < manifest.packages.len();

    // Which files each package must give up.
    let mut wanted: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for s in &manifest.sounds {
        for m in &s.members {
            wanted.entry(&m.package).or_default().insert(&m.path);
        }
    }
    wanted.entry(&manifest.hrtf.package).or_default().insert(&manifest.hrtf.path);
    let pb = bar(options.progress, debs.len() as u64, "extracting");
    let extracted: BTreeMap<String, BTreeMap<String, Vec<u8>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = debs
            .iter()
            .map(|(package, deb)| {
                let files = wanted.get(package.as_str()).cloned().unwrap_or_default();
                let pb = pb.clone();
                scope.spawn(move || {
                    let r = extract(deb, &files);
                    pb.inc(1);
                    pb.set_message(package.clone());
                    (package.clone(), r)
                })
            })
            .collect();
        let mut out = BTreeMap::new();
        for h in handles {
            match h.join() {
                Ok((package, Ok(files))) => {
                    out.insert(package, files);
                }
                Ok((package, Err(e))) => {
                    incomplete = true;
                    skipped.push(format!("package {package}: cannot extract: {e}"));
                }
                Err(_) => {
                    incomplete = true;
                    skipped.push("an extraction thread panicked".into());
                }
            }
        }
        out
    });
    pb.finish_and_clear();

    let mut containers = ContainerCache::default();
    let mut member_bytes = |m: &Member, skipped: &mut Vec<String>| -> Option<Vec<u8>> {
        let Some(file) = extracted.get(&m.package).and_then(|files| files.get(&m.path)) else {
            if extracted.contains_key(&m.package) {
                skipped.push(format!("{}: not in the package", m.label()));
            }
            return None;
        };
        let bytes = match &m.entry {
            None => file.clone(),
            Some(entry) => match containers.entry(&m.package, &m.path, file, entry) {
                Ok(b) => b,
                Err(e) => {
                    skipped.push(format!("{}: {e}", m.label()));
                    return None;
                }
            },
        };
        let got = sha256_hex(&bytes);
        if got != m.sha256 {
            skipped.push(format!("{}: sha256 mismatch (manifest {}, extracted {got}); skipped", m.label(), m.sha256));
            return None;
        }
        Some(bytes)
    };

    let clips_dir = cache.join("clips");
    if clips_dir.exists() {
        std::fs::remove_dir_all(&clips_dir).map_err(io_error(&clips_dir))?;
    }
    let pb = bar(options.progress, manifest.sounds.len() as u64, "cutting");
    let mut categories = Vec::new();
    let mut quality = Vec::new();
    let mut credits = Vec::new();
    for sound in &manifest.sounds {
        pb.set_message(sound.category.clone());
        pb.inc(1);
        let mut decoded = Vec::new();
        for m in &sound.members {
            let Some(bytes) = member_bytes(m, &mut skipped) else { continue };
            match decode_mono(&bytes, &m.path) {
                Ok((mut mono, rate)) => {
                    // Some recordings carry a large DC offset (GCompris' rain: 0.24 of full
                    // scale), which would dominate the loudest-second search and the lowest
                    // spectrogram bin; the offset is measured, reported and removed.
                    let dc = (mono.iter().map(|&x| f64::from(x)).sum::<f64>() / mono.len().max(1) as f64) as f32;
                    // Peak and clipping are measured on the file as it is, the rest without the offset.
                    let mut q = measure(&sound.category, m, &mono, rate);
                    for x in &mut mono {
                        *x -= dc;
                    }
                    q.dc_offset = dc;
                    q.rms_dbfs = rms_dbfs(&mono);
                    q.tonality = tonality(&resample(&mono, rate, 16_000));
                    if q.clipped_fraction > MAX_CLIPPED_FRACTION {
                        skipped.push(format!(
                            "{}: clipped ({:.2} % of samples at full scale); dropped",
                            m.label(),
                            100.0 * q.clipped_fraction
                        ));
                    } else {
                        decoded.push((m, mono, rate));
                    }
                    quality.push(q);
                }
                Err(e) => skipped.push(format!("{}: cannot decode: {e}", m.label())),
            }
        }
        let mut kept: Vec<(&Member, Vec<Vec<f32>>)> = Vec::new();
        let per_rate: Vec<Vec<Vec<f32>>> = CLIP_RATES_HZ.iter().map(|&r| variants(&decoded, r)).collect();
        for (i, (m, _, _)) in decoded.iter().enumerate() {
            let clips: Vec<Vec<f32>> = per_rate.iter().map(|v| v[i].clone()).collect();
            let rms = rms_dbfs(&clips[0]);
            if rms < MIN_RMS_DBFS {
                skipped.push(format!("{}: near silent ({rms:.1} dBFS over its loudest second); dropped", m.label()));
                continue;
            }
            kept.push((m, clips));
        }
        if kept.is_empty() {
            skipped.push(format!("category {}: no usable member; left out", sound.category));
            continue;
        }
        for (v, (_, clips)) in kept.iter().enumerate() {
            for (&rate, clip) in CLIP_RATES_HZ.iter().zip(clips) {
                let path = clip_path(cache, rate, &sound.category, v as u32);
                write_wav_pcm16(&path, clip, rate)?;
            }
        }
        let source: BTreeSet<&str> = kept.iter().map(|(m, _)| m.package.as_str()).collect();
        let licence: BTreeSet<&str> = kept.iter().map(|(m, _)| m.licence.as_str()).collect();
        for (m, _) in &kept {
            credits.push((sound.category.clone(), (*m).clone()));
        }
        categories.push(IndexedCategory {
            name: sound.category.clone(),
            group: sound.group.clone(),
            cluster: sound.cluster.clone(),
            split: sound.split.clone(),
            variants: kept.len() as u32,
            source: source.into_iter().collect::<Vec<_>>().join(", "),
            licence: licence.into_iter().collect::<Vec<_>>().join("; "),
        });
    }
    pb.finish_and_clear();

    if categories.is_empty() {
        return Ok(FetchOutcome::Unavailable(format!(
            "no category could be built, so no pack was written: {}. The embedded procedural bank keeps working.",
            skipped.join("; ")
        )));
    }
    let hrtf = convert_hrtf(manifest, &extracted, cache, &mut skipped)?;
    write_credits(cache, manifest, &credits, hrtf.is_some())?;
    let index = PackIndex {
        format: PACK_INDEX_FORMAT.into(),
        manifest_sha256,
        rates_hz: CLIP_RATES_HZ.to_vec(),
        categories,
        hrtf,
        skipped,
        incomplete,
    };
    let json = serde_json::to_vec_pretty(&index)
        .map_err(|e| PackError::Invalid { file: "pack.json".into(), reason: e.to_string() })?;
    let path = index_path(cache);
    write_atomic(&path, &json)?;
    if !options.keep_debs {
        std::fs::remove_dir_all(&debs_dir).map_err(io_error(&debs_dir))?;
    }
    Ok(FetchOutcome::Fetched { index, quality })
}

/// The cache's index if it was built completely from the manifest with this hash and every clip
/// it lists is there.
fn up_to_date(cache: &Path, manifest_sha256: &str) -> Option<PackIndex> {
    let index = read_index(cache).ok()??;
    let complete = index
        .categories
        .iter()
        .all(|c| CLIP_RATES_HZ.iter().all(|&r| (0..c.variants).all(|v| clip_path(cache, r, &c.name, v).is_file())));
    (index.manifest_sha256 == manifest_sha256 && complete && !index.incomplete).then_some(index)
}

/// Downloads the packages that are not in `dir` yet; returns `(package, .deb path)` for those
/// available. A package apt cannot get is reported in `skipped`.
fn download(manifest: &Manifest, dir: &Path, skipped: &mut Vec<String>) -> Result<Vec<(String, PathBuf)>, PackError> {
    let find = |name: &str| -> Option<PathBuf> {
        let prefix = format!("{name}_");
        std::fs::read_dir(dir).ok()?.filter_map(|e| e.ok().map(|e| e.path())).find(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".deb"))
        })
    };
    let missing: Vec<String> = manifest
        .packages
        .iter()
        .filter(|p| find(&p.name).is_none())
        .map(|p| format!("{}={}", p.name, p.version))
        .collect();
    if !missing.is_empty() {
        let all = Command::new("apt-get").arg("download").args(&missing).current_dir(dir).output();
        if !all.as_ref().is_ok_and(|o| o.status.success()) {
            // One by one, to name the ones that failed; a pinned version that is gone (a Debian
            // point release replaced it) falls back to the candidate version, whose members
            // must still match the manifest's hashes.
            for spec in &missing {
                let Some(why) = apt_download(spec, dir)? else { continue };
                let name = spec.split('=').next().unwrap_or(spec);
                match apt_download(name, dir)? {
                    None => skipped.push(format!(
                        "package {spec}: pinned version unavailable ({why}); used apt's candidate version instead, \
                         checked member by member against the manifest's sha256"
                    )),
                    Some(_) => skipped.push(format!(
                        "package {spec}: apt-get download failed ({why}); its categories are left out \
                         (is the bookworm `main` index present? try `apt-get update`)"
                    )),
                }
            }
        }
    }
    Ok(manifest.packages.iter().filter_map(|p| find(&p.name).map(|d| (p.name.clone(), d))).collect())
}

/// `apt-get download spec` in `dir`: `None` on success, else apt's error line.
fn apt_download(spec: &str, dir: &Path) -> Result<Option<String>, PackError> {
    let out = Command::new("apt-get")
        .arg("download")
        .arg(spec)
        .current_dir(dir)
        .output()
        .map_err(|e| PackError::Tool(format!("running apt-get download {spec}: {e}")))?;
    if out.status.success() {
        return Ok(None);
    }
    let err = String::from_utf8_lossy(&out.stderr);
    Ok(Some(err.lines().find(|l| l.starts_with("E:")).unwrap_or(err.trim()).to_string()))
}

/// The wanted files of one package, by path without the leading `./`.
fn extract(deb: &Path, wanted: &BTreeSet<&str>) -> Result<BTreeMap<String, Vec<u8>>, String> {
    let mut child = Command::new("dpkg-deb")
        .arg("--fsys-tarfile")
        .arg(deb)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("running dpkg-deb: {e}"))?;
    let stdout = child.stdout.take().ok_or("dpkg-deb gave no output")?;
    let mut out = BTreeMap::new();
    let mut archive = tar::Archive::new(stdout);
    let result: Result<(), String> = (|| {
        for entry in archive.entries().map_err(|e| e.to_string())? {
            let mut entry = entry.map_err(|e| e.to_string())?;
            let path = entry.path().map_err(|e| e.to_string())?.to_string_lossy().to_string();
            let path = path.trim_start_matches("./").to_string();
            if wanted.contains(path.as_str()) {
                let mut bytes = Vec::with_capacity(entry.size() as usize);
                entry.read_to_end(&mut bytes).map_err(|e| format!("{path}: {e}"))?;
                out.insert(path, bytes);
                if out.len() == wanted.len() {
                    break;
                }
            }
        }
        Ok(())
    })();
    // Stopping early closes the pipe; dpkg-deb then exits with an error that does not matter.
    drop(archive);
    let status = child.wait().map_err(|e| e.to_string())?;
    result.map_err(|e| format!("{}: {e}", deb.display()))?;
    if out.len() < wanted.len() && !status.success() {
        let mut err = String::new();
        if let Some(mut s) = child.stderr.take() {
            let _ = s.read_to_string(&mut err);
        }
        return Err(format!("{}: dpkg-deb failed: {}", deb.display(), err.trim()));
    }
    Ok(out)
}

#[derive(Default)]
struct ContainerCache {
    rcc: BTreeMap<(String, String), BTreeMap<String, Vec<u8>>>,
    cat: BTreeMap<(String, String), Vec<crate::containers::CatalogueEntry>>,
}

impl ContainerCache {
    fn entry(&mut self, package: &str, path: &str, file: &[u8], entry: &str) -> Result<Vec<u8>, String> {
        let key = (package.to_string(), path.to_string());
        if path.ends_with(".rcc") {
            if !self.rcc.contains_key(&key) {
                let all = crate::containers::rcc_entries(file, path, &|_| true).map_err(|e| e.to_string())?;
                self.rcc.insert(key.clone(), all);
            }
            return self.rcc[&key].get(entry).cloned().ok_or_else(|| format!("no entry {entry:?} in {path}"));
        }
        if path.ends_with(".cat") {
            if !self.cat.contains_key(&key) {
                let all = crate::containers::catalogue_entries(file, path).map_err(|e| e.to_string())?;
                self.cat.insert(key.clone(), all);
            }
            return self.cat[&key]
                .iter()
                .find(|e| e.name == entry)
                .map(|e| e.wav.clone())
                .ok_or_else(|| format!("no sample {entry:?} in {path}"));
        }
        Err(format!("{path}: unknown container type (expected .rcc or .cat)"))
    }
}

fn measure(category: &str, m: &Member, mono: &[f32], rate: u32) -> MemberQuality {
    let peak = mono.iter().fold(0.0f32, |a, &x| a.max(x.abs()));
    let clipped = mono.iter().filter(|x| x.abs() >= 0.999).count();
    MemberQuality {
        category: category.to_string(),
        member: m.label(),
        sample_rate_hz: rate,
        duration_s: mono.len() as f32 / rate as f32,
        rms_dbfs: rms_dbfs(mono),
        peak,
        clipped_fraction: clipped as f32 / mono.len().max(1) as f32,
        dc_offset: 0.0,
        tonality: tonality(&resample(mono, rate, 16_000)),
    }
}

fn tonality(x: &[f32]) -> f32 {
    const N: usize = 1024;
    let Ok(mut plan) = sasavan_sim::fft::RealFftPlan::new(N) else { return 0.0 };
    let window: Vec<f32> =
        (0..N).map(|n| 0.5 - 0.5 * (2.0 * std::f32::consts::PI * n as f32 / N as f32).cos()).collect();
    let mut power = vec![0.0f64; N / 2 + 1];
    let mut frame = vec![0.0f32; N];
    let mut spectrum = vec![sasavan_sim::fft::Complex32::new(0.0, 0.0); N / 2 + 1];
    let mut start = 0;
    while start + N <= x.len().max(N) {
        for (i, f) in frame.iter_mut().enumerate() {
            *f = x.get(start + i).copied().unwrap_or(0.0) * window[i];
        }
        plan.forward(&frame, &mut spectrum);
        for (p, z) in power.iter_mut().zip(&spectrum) {
            *p += f64::from(z.re) * f64::from(z.re) + f64::from(z.im) * f64::from(z.im);
        }
        start += N / 2;
    }
    power[0] = 0.0;
    let total: f64 = power.iter().sum();
    if total <= 0.0 {
        return 0.0;
    }
    power.sort_by(|a, b| b.total_cmp(a));
    (power[..8].iter().sum::<f64>() / total) as f32
}

pub fn rms_dbfs(x: &[f32]) -> f32 {
    let e: f64 = x.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>() / x.len().max(1) as f64;
    (10.0 * e.max(1e-20).log10()) as f32
}

/// One one-second variant per decoded member at `rate` (module docs, step 4).
fn variants(decoded: &[(&Member, Vec<f32>, u32)], rate: u32) -> Vec<Vec<f32>> {
    let short: Vec<usize> = (0..decoded.len()).filter(|&i| decoded[i].1.len() < decoded[i].2 as usize).collect();
    let pieces: BTreeMap<usize, Vec<f32>> =
        short.iter().map(|&i| (i, resample(&decoded[i].1, decoded[i].2, rate))).collect();
    (0..decoded.len())
        .map(|i| {
            let (_, mono, from) = &decoded[i];
            if mono.len() >= *from as usize || short.len() < 2 {
                return one_second(mono, *from, rate);
            }
            let first = short.iter().position(|&s| s == i).unwrap_or(0);
            let order: Vec<&[f32]> =
                (0..short.len()).map(|k| pieces[&short[(first + k) % short.len()]].as_slice()).collect();
            join(&order, rate)
        })
        .collect()
}

/// Plays `pieces` in turn (cyclically) until one second at `rate` is filled; each copy starts
/// at least [`MIN_PERIOD_S`] after the previous one and is faded in and out over [`FADE_S`].
fn join(pieces: &[&[f32]], rate: u32) -> Vec<f32> {
    let len = rate as usize;
    let mut out = vec![0.0f32; len];
    let min_period = (MIN_PERIOD_S * rate as f32) as usize;
    let mut start = 0;
    let mut k = 0;
    while start < len && !pieces.is_empty() {
        let piece = pieces[k % pieces.len()];
        let fade = ((FADE_S * rate as f32) as usize).clamp(1, piece.len() / 2 + 1);
        for (n, (y, &x)) in out[start..].iter_mut().zip(piece).enumerate() {
            let edge = n.min(piece.len() - 1 - n);
            let g = if edge < fade { (edge as f32 + 0.5) / fade as f32 } else { 1.0 };
            *y += g * x;
        }
        start += piece.len().max(min_period).max(1);
        k += 1;
    }
    out
}

/// Mono 16-bit PCM WAV, each sample clamped to ±1 (the simulator's one WAV encoder).
pub fn write_wav_pcm16(path: &Path, samples: &[f32], rate: u32) -> Result<(), PackError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    }
    let bytes = sasavan_sim::audio::wav::encode(&[samples], rate, sasavan_sim::audio::wav::WavSamples::Pcm16Clamped)
        .map_err(|e| PackError::Invalid { file: path.display().to_string(), reason: e.to_string() })?;
    write_atomic(path, &bytes)
}

fn convert_hrtf(
    manifest: &Manifest,
    extracted: &BTreeMap<String, BTreeMap<String, Vec<u8>>>,
    cache: &Path,
    skipped: &mut Vec<String>,
) -> Result<Option<String>, PackError> {
    let h = &manifest.hrtf;
    let Some(bytes) = extracted.get(&h.package).and_then(|f| f.get(&h.path)) else {
        skipped.push(format!("HRTF {}:{}: not available; the measured HRTF is missing", h.package, h.path));
        return Ok(None);
    };
    let got = sha256_hex(bytes);
    if got != h.sha256 {
        skipped.push(format!(
            "HRTF {}:{}: sha256 mismatch (manifest {}, got {got}); skipped",
            h.package, h.path, h.sha256
        ));
        return Ok(None);
    }
    let converted = match crate::mhr::mhr_to_sasavan(bytes, &h.path) {
        Ok(c) => c,
        Err(e) => {
            skipped.push(format!("HRTF: {e}"));
            return Ok(None);
        }
    };
    let rel = format!("hrtf/{MEASURED_HRTF_NAME}.sashrtf");
    let path = cache.join(&rel);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    }
    write_atomic(&path, &converted)?;
    Ok(Some(rel))
}

fn write_credits(cache: &Path, manifest: &Manifest, credits: &[(String, Member)], hrtf: bool) -> Result<(), PackError> {
    let mut s = String::from(
        "# Credits of the sasavan real sound pack\n\n\
         Generated by `sasavan sounds fetch` from `crate/sound-pack/manifest.toml`. The clips in this folder are \
         one-second excerpts (downmixed, resampled, joined or looped) of the recordings below, taken from Debian \
         packages. Keep this file with any audio derived from them: CC-BY and CC-BY-SA require attribution, \
         CC-BY-SA and GPL require sharing derived audio under the same terms.\n\n## Packages\n\n",
    );
    for p in &manifest.packages {
        s.push_str(&format!("- {} {} (Debian bookworm `main`)\n", p.name, p.version));
    }
    s.push_str(
        "\n## Recordings\n\n| category | package | file | licence | author |\n| --- | --- | --- | --- | --- |\n",
    );
    for (category, m) in credits {
        let file = m.entry.clone().unwrap_or_else(|| m.path.clone()).replace('|', "\\|");
        s.push_str(&format!(
            "| {category} | {} | {file} | {} | {} |\n",
            m.package,
            m.licence,
            m.author.replace('|', "\\|")
        ));
    }
    if hrtf {
        let h = &manifest.hrtf;
        s.push_str(&format!(
            "\n## HRTF\n\n`hrtf/{MEASURED_HRTF_NAME}.sashrtf` is converted from {} `{}`.\nLicence: {}.\nAuthors: {}.\n\
             Cite: W. G. Gardner and K. D. Martin, \"HRTF measurements of a KEMAR\", J. Acoust. Soc. Am. 97(6), 1995.\n",
            h.package, h.path, h.licence, h.author
        ));
    }
    let path = cache.join("CREDITS.md");
    write_atomic(&path, s.as_bytes())
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so an
/// interrupted fetch leaves each file whole or absent, never torn (`pack.json`, written last,
/// is what makes a fetch count as done).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PackError> {
    let mut tmp_name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    tmp_name.push(format!(".part-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    std::fs::write(&tmp, bytes).map_err(io_error(&tmp))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path)(e)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn files_are_replaced_whole_with_no_part_file_left() {
        let dir = std::env::temp_dir().join(format!("sound-pack-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("pack.json");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new and longer").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new and longer");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, [std::ffi::OsString::from("pack.json")], "no temporary file stays");
        // A folder that does not exist is an error naming the file, not a panic.
        let err = write_atomic(&dir.join("missing/x.wav"), b"x").unwrap_err();
        assert!(err.to_string().contains("x.wav.part-"), "{err}");
        let _ = std::fs::remove_dir_all(dir);
    }

    use super::*;

    #[test]
    fn short_members_are_joined_in_rotating_order() {
        let a = vec![0.5f32; 100];
        let b = vec![-0.5f32; 100];
        let out = join(&[&a, &b], 1000);
        assert_eq!(out.len(), 1000);
        // Copies every 250 samples: a, b, a, b.
        assert!(out[50] > 0.4 && out[300] < -0.4 && out[550] > 0.4 && out[800] < -0.4);
        assert_eq!(out[200], 0.0, "silence between copies");
    }

    #[test]
    fn wav_writer_round_trips_through_the_simulator_decoder() {
        let dir = std::env::temp_dir().join(format!("sasavan-pack-wav-{}", std::process::id()));
        let path = dir.join("x.wav");
        let clip: Vec<f32> = (0..16_000).map(|i| 0.5 * (i as f32 * 0.05).sin()).collect();
        write_wav_pcm16(&path, &clip, 16_000).unwrap();
        let back = sasavan_sim::audio::decode::decode_clip(&std::fs::read(&path).unwrap(), "x.wav", 16_000).unwrap();
        assert_eq!(back.len(), 16_000);
        assert!(back.iter().zip(&clip).all(|(a, b)| (a - b).abs() < 1e-4));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_cache_built_from_the_same_manifest_is_left_alone() {
        let text = crate::manifest::BUILTIN_MANIFEST;
        let manifest = Manifest::parse(text, "m").unwrap();
        let cache = std::env::temp_dir().join(format!("sasavan-pack-idem-{}", std::process::id()));
        let category = IndexedCategory {
            name: "cow".into(),
            group: "animals".into(),
            cluster: "bovines".into(),
            split: "train".into(),
            variants: 1,
            source: "x".into(),
            licence: "CC0-1.0".into(),
        };
        let mut index = PackIndex {
            format: PACK_INDEX_FORMAT.into(),
            manifest_sha256: sha256_hex(format!("{PIPELINE_VERSION}\n{text}").as_bytes()),
            rates_hz: CLIP_RATES_HZ.to_vec(),
            categories: vec![category],
            hrtf: None,
            skipped: Vec::new(),
            incomplete: false,
        };
        for rate in CLIP_RATES_HZ {
            write_wav_pcm16(&clip_path(&cache, rate, "cow", 0), &vec![0.1; rate as usize], rate).unwrap();
        }
        let write = |index: &PackIndex| std::fs::write(index_path(&cache), serde_json::to_vec(index).unwrap());
        write(&index).unwrap();
        let options = FetchOptions { cache: cache.clone(), force: false, keep_debs: false, progress: false };
        assert!(matches!(fetch(&manifest, text, &options), Ok(FetchOutcome::UpToDate(_))));
        // The loader reads what the index lists.
        let pack = crate::load_pack(&cache, 16_000).unwrap().unwrap();
        assert_eq!(pack[0].variants[0].len(), 16_000);
        let hash = sha256_hex(format!("{PIPELINE_VERSION}\n{text}").as_bytes());
        assert!(up_to_date(&cache, &hash).is_some());
        assert!(up_to_date(&cache, "another manifest").is_none());
        index.incomplete = true;
        write(&index).unwrap();
        assert!(up_to_date(&cache, &hash).is_none(), "a fetch that missed a package is retried");
        index.incomplete = false;
        write(&index).unwrap();
        std::fs::remove_file(clip_path(&cache, 44_100, "cow", 0)).unwrap();
        assert!(up_to_date(&cache, &hash).is_none(), "a missing clip means a rebuild");
        let _ = std::fs::remove_dir_all(&cache);
    }
}
