//! `sasavan sounds`: fetch the real recorded pack, list the sound library (embedded bank, real
//! pack, user folders).

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use sasavan_sim::audio::library::{SoundLibrary, SoundOrigin, SoundSelection};
use sasavan_sound_pack::fetch::{FetchOptions, FetchOutcome};
use sasavan_sound_pack::manifest::{Manifest, BUILTIN_MANIFEST};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct SoundsArgs {
    #[command(subcommand)]
    command: SoundsCommand,
}

#[derive(Subcommand)]
enum SoundsCommand {
    /// Download the real recorded sound pack and the measured HRTF into the cache.
    ///
    /// Runs `apt-get download` for the pinned Debian packages of
    /// `crate/sound-pack/manifest.toml` (no root; nothing is installed), extracts only the
    /// listed members (including entries of GCompris `.rcc` and OpenTTD `opensfx.cat`
    /// containers), checks each against its sha256 (a mismatch is reported and skipped),
    /// decodes, downmixes and cuts one-second clips at 16 kHz and 44.1 kHz (short recordings are
    /// joined), converts openal-soft's MIT KEMAR HRTF, and writes `CREDITS.md`. The result is
    /// used as `real/<category>` by `--sounds real|both` and by `{"model": "measured", "name":
    /// "kemar-openal-44100"}` as an HRTF.
    ///
    /// Idempotent: a cache built from the same manifest is left alone. On a machine without apt
    /// it prints why and exits successfully; the embedded bank keeps working.
    ///
    /// Cache: --cache, else $SASAVAN_SOUND_CACHE, else `.cache/sound-pack` in the workspace.
    Fetch {
        /// Cache folder.
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Rebuild even if the cache is up to date.
        #[arg(long)]
        force: bool,
        /// Keep the downloaded .deb files (about 290 MB) in the cache.
        #[arg(long)]
        keep_debs: bool,
        /// Use this manifest instead of the built-in one.
        #[arg(long)]
        manifest: Option<PathBuf>,
        /// Print every member's signal figures (duration, RMS, peak, clipping).
        #[arg(long)]
        quality_report: bool,
    },
    /// List categories with split (train = heard, val/test = unheard), clip count, source and
    /// licence.
    ///
    /// --sounds picks the embedded procedural bank, the real recorded pack (`real/<category>`,
    /// needs `sasavan sounds fetch`) or both. With --dir, WAV/OGG/FLAC files of a folder are
    /// decoded (mono, resampled, one second) and added as `user/<category>`; the category is the
    /// subfolder name, or the file stem for files directly in the folder (SoundSpaces' `1s_all`
    /// works as is). Files that cannot be decoded are reported by name and skipped.
    List {
        /// embedded, real or both.
        #[arg(long, default_value = "embedded")]
        sounds: SoundSelection,
        /// Sound-pack cache folder (for --sounds real|both).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// A folder of sound files.
        #[arg(long)]
        dir: Option<PathBuf>,
        /// Sample rate to decode to.
        #[arg(long, default_value_t = 16_000)]
        sample_rate: u32,
    },
    /// Copy the redistributable part of the fetched pack into a folder, for a public site.
    ///
    /// Writes `pack.json`, `CREDITS.md` and `clips/<rate>/<category>/` (the cache's layout,
    /// which the viewer reads) for the categories whose every recording is CC0, CC-BY-3.0 or
    /// MIT/Expat; share-alike and copyleft ones (CC-BY-SA, GPL, Free Art) and the HRTF stay
    /// out, and `pack.json` lists them as left out. `cargo xtask site` runs this.
    Site {
        /// The folder to write (created; files in it are replaced).
        #[arg(long)]
        to: PathBuf,
        /// Cache folder of the fetched pack.
        #[arg(long)]
        cache: Option<PathBuf>,
    },
}

pub fn run(args: SoundsArgs) -> Result<()> {
    match args.command {
        SoundsCommand::Fetch { cache, force, keep_debs, manifest, quality_report } => {
            let text = match &manifest {
                Some(p) => std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
                None => BUILTIN_MANIFEST.to_string(),
            };
            let name = manifest
                .as_ref()
                .map_or("crate/sound-pack/manifest.toml (built in)".into(), |p| p.display().to_string());
            let parsed = Manifest::parse(&text, &name)?;
            let cache = sasavan_sound_pack::cache_dir(cache.as_deref());
            let options =
                FetchOptions { cache: cache.clone(), force, keep_debs, progress: std::io::stderr().is_terminal() };
            let start = Instant::now();
            match sasavan_sound_pack::fetch::fetch(&parsed, &text, &options)? {
                FetchOutcome::UpToDate(index) => {
                    say!(
                        "sound pack up to date in {} ({} categories); --force rebuilds",
                        cache.display(),
                        index.categories.len()
                    );
                }
                FetchOutcome::Unavailable(why) => say!("sound pack not fetched: {why}"),
                FetchOutcome::Fetched { index, quality } => {
                    if quality_report {
                        say!(
                            "{:<18} {:>6} {:>7} {:>8} {:>6} {:>7} {:>7} {:>6}  member",
                            "category",
                            "Hz",
                            "dur s",
                            "RMS dB",
                            "peak",
                            "clip %",
                            "DC",
                            "tonal"
                        );
                        for q in &quality {
                            say!(
                                "{:<18} {:>6} {:>7.2} {:>8.1} {:>6.3} {:>7.3} {:>7.4} {:>6.2}  {}",
                                q.category,
                                q.sample_rate_hz,
                                q.duration_s,
                                q.rms_dbfs,
                                q.peak,
                                100.0 * q.clipped_fraction,
                                q.dc_offset,
                                q.tonality,
                                q.member
                            );
                        }
                    }
                    for s in &index.skipped {
                        warn!("skipped: {s}");
                    }
                    let count = |s: &str| index.categories.iter().filter(|c| c.split == s).count();
                    let clips: u32 = index.categories.iter().map(|c| c.variants).sum();
                    say!(
                        "sound pack: {} categories (train {}, val {}, test {}), {clips} clips at 16 and 44.1 kHz, \
                         measured HRTF {}, in {} ({:.1} s); credits in CREDITS.md",
                        index.categories.len(),
                        count("train"),
                        count("val"),
                        count("test"),
                        if index.hrtf.is_some() { "converted" } else { "missing" },
                        cache.display(),
                        start.elapsed().as_secs_f32()
                    );
                }
            }
            Ok(())
        }
        SoundsCommand::Site { to, cache } => {
            let cache = sasavan_sound_pack::cache_dir(cache.as_deref());
            let manifest = Manifest::builtin()?;
            let export = sasavan_sound_pack::site::export_for_site(&cache, &manifest, &to)?;
            say!(
                "site sounds: {} of {} categories ({} clips, {:.1} MB) into {}; {} left out for their licences \
                 (share-alike or copyleft), listed in its pack.json",
                export.included.len(),
                export.included.len() + export.excluded.len(),
                export.clips,
                export.bytes as f64 / 1e6,
                to.display(),
                export.excluded.len()
            );
            Ok(())
        }
        SoundsCommand::List { sounds, cache, dir, sample_rate } => {
            let cache = sasavan_sound_pack::cache_dir(cache.as_deref());
            let mut library = sasavan_sound_pack::library(sounds, &cache, sample_rate)?;
            if let Some(dir) = &dir {
                let (user, problems) = sasavan_sound_pack::load_sound_folder(dir, sample_rate)?;
                for p in &problems {
                    warn!("skipped: {p}");
                }
                library = library.with_user_sounds(user);
            }
            print_library(&library);
            Ok(())
        }
    }
}

fn print_library(library: &SoundLibrary) {
    say!("{:<28} {:<17} {:<6} {:>6} {:>6}  {:<44} licence", "category", "family", "split", "clips", "class", "source");
    for (i, e) in library.entries().iter().enumerate() {
        let i = i as u32;
        let (source, licence) = match &e.origin {
            SoundOrigin::Embedded { .. } => ("embedded (procedural)".to_string(), "CC0-1.0".to_string()),
            SoundOrigin::Clips { .. } => ("user folder".to_string(), "-".to_string()),
            SoundOrigin::Recorded { source, licence, .. } => (format!("debian: {source}"), licence.clone()),
        };
        let class = library.train_class_id(i).map_or("-".to_string(), |c| c.to_string());
        let split = format!("{:?}", e.split).to_lowercase();
        say!(
            "{:<28} {:<17} {:<6} {:>6} {:>6}  {:<44} {licence}",
            e.name,
            e.family,
            split,
            library.variant_count(i),
            class,
            source
        );
    }
    let count = |s| library.in_split(s).len();
    use sasavan_sim::audio::bank::SoundSplit;
    say!(
        "{} categories (train {}, val {}, test {}), {} training classes",
        library.entries().len(),
        count(SoundSplit::Train),
        count(SoundSplit::Val),
        count(SoundSplit::Test),
        library.train_class_count()
    );
}
