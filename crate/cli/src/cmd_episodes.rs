//! `sasavan episodes`: generate and inspect episode datasets.

use crate::data::{self, FAMILIES, SPLITS};
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::{SoundLibrary, SoundSelection};
use sasavan_sim::digest::Fnv1a;
use sasavan_sim::episode::{assign_sounds, generate_episodes, EpisodeDataset};
use std::path::PathBuf;

#[derive(Args)]
pub struct EpisodesArgs {
    #[command(subcommand)]
    command: EpisodesCommand,
}

#[derive(Subcommand)]
enum EpisodesCommand {
    /// Generate episodes with the SoundSpaces rules (geodesic > 4 m, geodesic/Euclidean > 1.1,
    /// start heading a multiple of 90°, a source height per episode).
    ///
    /// Without --scene, regenerates the committed datasets byte for byte:
    /// `scenes/episodes/{family}/train.json.gz` (20,000 episodes, training sounds) and
    /// `{val,test}_{heard,unheard}.json.gz` (500 / 1,000 episodes; the same tasks with training
    /// sounds and with the split's held-out sounds). With --scene, generates for any valid scene file, hand-written ones
    /// included.
    Generate {
        /// Family to regenerate: apartment, house or all.
        #[arg(long, default_value = "all")]
        family: String,
        /// A single scene file to generate episodes for (needs --out).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Number of episodes for --scene.
        #[arg(long, default_value_t = 100)]
        count: u32,
        /// Seed for --scene.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output file for --scene (`.json` or `.json.gz`), or the output folder otherwise.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Compare with the committed files instead of writing; fail if they differ.
        #[arg(long)]
        check: bool,
        /// With --scene: give the episodes sounds from this library (embedded, real or both;
        /// real needs `sasavan sounds fetch`). Without it, --scene episodes have no sound.
        #[arg(long)]
        sounds: Option<SoundSelection>,
        /// With --sounds: which split's categories to draw from (train, val or test).
        #[arg(long, default_value = "train")]
        sound_split: String,
    },
    /// Print statistics of a dataset (episode count, geodesic and num_action ranges).
    Stats {
        /// Dataset files (default: all committed ones).
        files: Vec<PathBuf>,
    },
}

/// Episodes per split and family (SoundSpaces-sized evaluation sets).
pub fn split_episode_count(split: &str) -> u32 {
    match split {
        "train" => 20_000,
        "val" => 500,
        _ => 1_000,
    }
}

fn name_seed(name: &str) -> u64 {
    let mut h = Fnv1a::default();
    h.bytes(name.as_bytes());
    h.finish()
}

/// The committed datasets of a family's split, generated deterministically: `train` (training
/// sounds), and for val/test the same tasks twice, `{split}_heard` (training sounds, SoundSpaces'
/// `test_multiple`) and `{split}_unheard` (the split's held-out sounds, `test_multiple_unheard`).
pub fn generate_split_datasets(family: &str, split: &str) -> Result<Vec<(String, EpisodeDataset)>> {
    let tasks = generate_split(family, split)?;
    let library = SoundLibrary::embedded();
    let seed = name_seed(&format!("{family}/{split}/sounds"));
    let train = library.in_split(SoundSplit::Train);
    if split == "train" {
        let mut ds = tasks;
        assign_sounds(&mut ds.episodes, &library, &train, seed);
        return Ok(vec![("train".into(), ds)]);
    }
    let unheard = library.in_split(if split == "val" { SoundSplit::Val } else { SoundSplit::Test });
    let mut heard = tasks.clone();
    assign_sounds(&mut heard.episodes, &library, &train, seed);
    let mut held_out = tasks;
    assign_sounds(&mut held_out.episodes, &library, &unheard, seed);
    Ok(vec![(format!("{split}_heard"), heard), (format!("{split}_unheard"), held_out)])
}

/// The dataset names of a split (see [`generate_split_datasets`]).
pub fn dataset_names(split: &str) -> Vec<String> {
    if split == "train" {
        vec!["train".into()]
    } else {
        vec![format!("{split}_heard"), format!("{split}_unheard")]
    }
}

/// The tasks (no sounds yet) of a family's split, generated deterministically.
pub fn generate_split(family: &str, split: &str) -> Result<EpisodeDataset> {
    let scenes = data::load_scenes(family, split)?;
    let total = split_episode_count(split);
    let n = scenes.len() as u32;
    let mut episodes = Vec::with_capacity(total as usize);
    for (i, scene) in scenes.iter().enumerate() {
        let want = total / n + u32::from((i as u32) < total % n);
        let got = generate_episodes(scene, want, name_seed(scene.name()), episodes.len() as u32);
        if (got.len() as u32) < want {
            bail!("scene {} yields only {} of {want} episodes under the SoundSpaces filters", scene.name(), got.len());
        }
        episodes.extend(got);
    }
    Ok(EpisodeDataset { episodes })
}

pub fn run(args: EpisodesArgs) -> Result<()> {
    match args.command {
        EpisodesCommand::Generate {
            family,
            scene: Some(scene_path),
            count,
            seed,
            out,
            check: _,
            sounds,
            sound_split,
        } => {
            let out = out.context("--scene needs --out FILE (.json or .json.gz)")?;
            let scene = data::load_scene(&scene_path)?;
            let episodes = generate_episodes(&scene, count, seed, 0);
            if episodes.is_empty() {
                bail!(
                    "{}: no start/goal pair satisfies geodesic > 4 m and geodesic/Euclidean > 1.1",
                    scene_path.display()
                );
            }
            let _ = family;
            let mut ds = EpisodeDataset { episodes };
            if let Some(selection) = sounds {
                let Some(split) = SoundSplit::from_name(&sound_split) else {
                    bail!("--sound-split {sound_split}: expected train, val or test")
                };
                let library = sasavan_sound_pack::library(selection, &sasavan_sound_pack::cache_dir(None), 16_000)?;
                let ids = library.in_split(split);
                if ids.is_empty() {
                    bail!("the {selection:?} library has no {sound_split} sounds");
                }
                assign_sounds(&mut ds.episodes, &library, &ids, seed);
            }
            let bytes =
                if out.to_string_lossy().ends_with(".gz") { ds.to_json_gz() } else { ds.to_json().into_bytes() };
            crate::output::write_atomic(&out, &bytes)?;
            say!("wrote {} episodes for {} to {}", ds.episodes.len(), scene.name(), out.display());
            Ok(())
        }
        EpisodesCommand::Generate { family, scene: None, out, check, .. } => {
            let families: Vec<&str> = if family == "all" { FAMILIES.to_vec() } else { vec![family.as_str()] };
            let root = out.unwrap_or_else(|| sasavan_vec_env::layout::episodes_root(&data::scenes_root()));
            let mut differing = Vec::new();
            for fam in families {
                for (split, ds) in SPLITS
                    .iter()
                    .map(|s| generate_split_datasets(fam, s))
                    .collect::<Result<Vec<_>>>()?
                    .into_iter()
                    .flatten()
                {
                    let bytes = ds.to_json_gz();
                    let path = root.join(fam).join(format!("{split}.json.gz"));
                    if check {
                        let old = std::fs::read(&path).unwrap_or_default();
                        let same = old == bytes;
                        say!(
                            "{:>9} {:<5} {:>6} episodes  {}",
                            fam,
                            split,
                            ds.episodes.len(),
                            if same { "same" } else { "DIFFERS" }
                        );
                        if !same {
                            differing.push(path.display().to_string());
                        }
                    } else {
                        crate::output::write_atomic(&path, &bytes)?;
                        say!(
                            "{:>9} {:<5} {:>6} episodes → {} ({} KiB)",
                            fam,
                            split,
                            ds.episodes.len(),
                            path.display(),
                            bytes.len() / 1024
                        );
                    }
                }
            }
            if !differing.is_empty() {
                bail!("generated episodes differ from the committed files: {}", differing.join(", "));
            }
            Ok(())
        }
        EpisodesCommand::Stats { files } => {
            let files = if files.is_empty() {
                FAMILIES
                    .iter()
                    .flat_map(|f| {
                        SPLITS
                            .iter()
                            .flat_map(move |s| dataset_names(s).into_iter().map(move |d| data::episodes_path(f, &d)))
                    })
                    .collect()
            } else {
                files
            };
            say!("{:<48} {:>7} {:>8} {:>8} {:>8} {:>8}", "file", "count", "geo min", "geo mean", "geo max", "na mean");
            for f in files {
                let eps = data::load_episodes(&f)?;
                let geo: Vec<f32> = eps.iter().map(|e| e.info.geodesic_distance).collect();
                let n = geo.len().max(1) as f32;
                let na_mean = eps.iter().map(|e| e.info.num_action as f32).sum::<f32>() / n;
                say!(
                    "{:<48} {:>7} {:>8.2} {:>8.2} {:>8.2} {:>8.1}",
                    f.display(),
                    eps.len(),
                    geo.iter().cloned().fold(f32::INFINITY, f32::min),
                    geo.iter().sum::<f32>() / n,
                    geo.iter().cloned().fold(0.0, f32::max),
                    na_mean
                );
            }
            Ok(())
        }
    }
}
