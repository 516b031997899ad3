//! Publishing a trained policy into `models/`: the ONNX file, its model card (JSON, also embedded
//! in the ONNX metadata) and its entry in `models/index.json`, the list the browser viewer reads
//! (schema: [`sasavan_policy::ModelIndex`], shared with the viewer and the results collector);
//! and choosing which checkpoint of a run to publish ([`select_checkpoint`]).

use crate::av_wan::build_av_wan;
use crate::checkpoint::{apply_parameters, write_atomic, Checkpoint};
use crate::config::Backbone;
use crate::data;
use crate::error::TrainError;
use crate::model::build_model;
use crate::runlog::{read_metrics, read_run_metrics, UpdateRecord, METRICS_FILE};
use burn::module::Module;
use burn::tensor::Device;
use sasavan_policy::{IndexEntry, ModelCard, ModelIndex, SoundSplit};
use sasavan_results::Method;
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_vec_env::layout;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Checkpoint selection (spec §5): the higher validation SPL on unheard sounds wins, as in the
/// reference; while every SPL is equal (early in training all are 0, no episode succeeds yet) the
/// higher SoftSPL breaks the tie. `best` is the (SPL, SoftSPL) to beat.
pub fn better_validation(candidate: &EpisodeMetrics, best: Option<(f32, f32)>) -> bool {
    match best {
        None => true,
        Some((spl, softspl)) => candidate.spl > spl || (candidate.spl == spl && candidate.softspl > softspl),
    }
}

/// The checkpoint [`select_checkpoint`] chose.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    pub file: PathBuf,
    pub update: u64,
    /// The validation metrics that chose it.
    pub val: EpisodeMetrics,
}

/// The best retained checkpoint of a run folder by [`better_validation`] over the validations in
/// its `metrics.jsonl` (`records`, from [`read_run_metrics`]), considering only updates ≤
/// `max_update` when given (a training budget: a run trained further is still compared at the
/// budget): `checkpoints/ckpt-NNNNNN.ckpt`, or `best.ckpt` / `latest.ckpt` when their update
/// matches.
pub fn select_checkpoint(
    run_dir: &Path,
    records: &[UpdateRecord],
    max_update: Option<u64>,
) -> Result<Selection, TrainError> {
    let update_of = |p: &Path| Checkpoint::load(p).ok().map(|c| c.header.progress.updates);
    // best.ckpt / latest.ckpt are whole checkpoints: read (once) only when a validated update has
    // no periodic file, not on every selection.
    let mut named: Option<Vec<(PathBuf, Option<u64>)>> = None;
    let mut chosen: Option<Selection> = None;
    for r in records.iter().filter(|r| max_update.is_none_or(|m| r.update <= m)) {
        let Some(v) = &r.val else { continue };
        let periodic = run_dir.join("checkpoints").join(format!("ckpt-{:06}.ckpt", r.update));
        let file = if periodic.exists() {
            Some(periodic)
        } else {
            named
                .get_or_insert_with(|| {
                    ["best.ckpt", "latest.ckpt"]
                        .iter()
                        .map(|n| run_dir.join(n))
                        .map(|p| (p.clone(), update_of(&p)))
                        .collect()
                })
                .iter()
                .find(|(_, u)| *u == Some(r.update))
                .map(|(p, _)| p.clone())
        };
        let Some(file) = file else { continue };
        if better_validation(v, chosen.as_ref().map(|c| (c.val.spl, c.val.softspl))) {
            chosen = Some(Selection { file, update: r.update, val: *v });
        }
    }
    chosen.ok_or_else(|| TrainError::Io {
        file: run_dir.join(METRICS_FILE).display().to_string(),
        reason: match max_update {
            Some(m) => format!("no validated update ≤ {m} (the budget) with a retained checkpoint"),
            None => "no validated update with a retained checkpoint".into(),
        },
    })
}

/// The method a config trains: its backbone (AV-Nav or AV-WaN) and which SA² heads it has.
pub fn method_of(config: &crate::TrainConfig) -> Method {
    let heads = (config.sa2.classifier, config.sa2.location_predictor);
    match (config.model.backbone, heads) {
        (Backbone::AvNav, (false, false)) => Method::AvNav,
        (Backbone::AvNav, (true, true)) => Method::Sa2AvNav,
        (Backbone::AvNav, (true, false)) => Method::AvNavClassifierOnly,
        (Backbone::AvNav, (false, true)) => Method::AvNavLocationOnly,
        (Backbone::AvWan, (false, false)) => Method::AvWan,
        (Backbone::AvWan, (true, true)) => Method::Sa2AvWan,
        (Backbone::AvWan, (true, false)) => Method::AvWanClassifierOnly,
        (Backbone::AvWan, (false, true)) => Method::AvWanLocationOnly,
    }
}

/// The training sound categories of a config's data, in classifier-id order: what a card lists
/// so that the viewer can mark every sound heard or unheard for its model.
pub fn train_sound_names(data_config: &crate::config::DataConfig) -> Result<Vec<String>, TrainError> {
    let library = data::sound_library_for(data_config)?;
    Ok((0..library.entries().len() as u32)
        .filter(|&i| library.train_class_id(i).is_some())
        .filter_map(|i| library.entry(i).map(|e| e.name.clone()))
        .collect())
}

/// The model card of a checkpoint. `run_dir` (the folder with `metrics.jsonl`) supplies the
/// validation metrics recorded at the checkpoint's update and the training window's metrics.
pub fn card_for_checkpoint(ckpt: &Checkpoint, run_dir: Option<&Path>, notes: &str) -> Result<ModelCard, TrainError> {
    let cfg = &ckpt.header.config;
    // The classifier's categories in id order. Without the run's sound library (e.g. the real
    // pack not fetched here) this is an error: a card without them would make the viewer call
    // every sound "no model card" and the heard / unheard split unknowable.
    let train_sounds = train_sound_names(&cfg.data)?;
    let val = data::load_split(&cfg.data, &cfg.data.val_split, cfg.run.seed.wrapping_add(1)).ok();
    let train_source = match cfg.data.source {
        crate::config::DataSource::Files => layout::repo_episodes_file(&cfg.data.family, &cfg.data.train_split),
        crate::config::DataSource::Generated => format!("generated {}/{}", cfg.data.family, cfg.data.train_split),
    };
    let mut card = ModelCard {
        model: method_of(cfg).name().into(),
        config: serde_json::to_value(cfg).unwrap_or_default(),
        seed: cfg.run.seed,
        env_steps: ckpt.header.progress.env_steps,
        updates: ckpt.header.progress.updates,
        wall_clock_s: ckpt.header.progress.wall_clock_s,
        git_commit: ckpt.header.git_commit.clone(),
        sound_split: SoundSplit {
            train: train_sounds,
            val: val.as_ref().map(|d| d.sound_categories()).unwrap_or_default(),
            episode_sources: std::iter::once(train_source)
                .chain(
                    val.as_ref()
                        .map(|d| d.source.replace(&data::scenes_root().display().to_string(), layout::SCENES_DIR)),
                )
                .collect(),
        },
        parameters: 0,
        metrics: BTreeMap::new(),
        notes: notes.to_string(),
        graph_sha256: None,
    };
    let as_map = |m: &EpisodeMetrics| -> BTreeMap<String, f64> {
        serde_json::to_value(m)
            .ok()
            .and_then(|v| v.as_object().cloned())
            .map(|o| o.into_iter().filter_map(|(k, v)| v.as_f64().map(|x| (k, x))).collect())
            .unwrap_or_default()
    };
    if let Some(dir) = run_dir {
        // The selection already read this file when it came from `--run`; a card without the
        // run's metrics is still a valid card.
        let records = read_metrics(&dir.join(METRICS_FILE)).unwrap_or_default();
        if let Some(r) = records.iter().find(|r| r.update == ckpt.header.progress.updates) {
            if let Some(v) = &r.val {
                let mut m = as_map(v);
                m.insert("episodes".into(), f64::from(cfg.run.validation_episodes));
                card.metrics.insert(cfg.data.val_split.clone(), m);
            }
            let mut t = as_map(&r.train);
            t.insert("episodes".into(), f64::from(r.train_window));
            card.metrics.insert("train_window".into(), t);
        }
    }
    Ok(card)
}

/// Exports `checkpoint` to `out` (ONNX with the card embedded) and `out` with the extension
/// `model_card.json`. Returns the card and the ONNX size in bytes.
pub fn export_checkpoint(checkpoint: &Path, out: &Path, notes: &str) -> Result<(ModelCard, u64), TrainError> {
    let file = checkpoint.display().to_string();
    let ckpt = Checkpoint::load(checkpoint)?;
    let cfg = &ckpt.header.config;
    // best.ckpt / latest.ckpt sit in the run folder, periodic ones in <run>/checkpoints/.
    let parent = checkpoint.parent().unwrap_or(Path::new("."));
    let run_dir = if parent.file_name().is_some_and(|n| n == "checkpoints") { parent.parent() } else { Some(parent) };
    let mut card = card_for_checkpoint(&ckpt, run_dir, notes)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| TrainError::Io { file: dir.display().to_string(), reason: e.to_string() })?;
    }
    let proto = match cfg.model.backbone {
        Backbone::AvNav => {
            let model = apply_parameters(build_model(cfg, &Device::flex())?, &ckpt.parameters, &file)?;
            card.parameters = model.num_params() as u64;
            crate::onnx_export::export_policy(&model, cfg.model.num_classes, Some(&card))
        }
        Backbone::AvWan => {
            let model = apply_parameters(build_av_wan(cfg, &Device::flex())?, &ckpt.parameters, &file)?;
            card.parameters = model.num_params() as u64;
            crate::onnx_export::export_waypoint_policy(&model, cfg.model.num_classes, Some(&card))
        }
    };
    // The card next to the file names the graph it describes, as the embedded one does.
    card.graph_sha256 = proto.graph.as_ref().map(sasavan_policy::integrity::graph_sha256);
    let bytes = prost::Message::encode_to_vec(&proto);
    write_atomic(out, &bytes)?;
    write_atomic(&card_path(out), card.to_json().as_bytes())?;
    Ok((card, bytes.len() as u64))
}

/// `x/av_nav.onnx` → `x/av_nav.model_card.json`.
pub fn card_path(onnx: &Path) -> PathBuf {
    onnx.with_extension("model_card.json")
}

/// Adds (or replaces, by id) the model at `onnx` in the index at `index_path`; the entry's paths
/// are relative to the index's folder.
pub fn add_to_index(index_path: &Path, onnx: &Path, card: &ModelCard, bytes: u64) -> Result<ModelIndex, TrainError> {
    let io =
        |e: &dyn std::fmt::Display| TrainError::Io { file: index_path.display().to_string(), reason: e.to_string() };
    let mut index = match std::fs::read_to_string(index_path) {
        Ok(text) => ModelIndex::from_json(&text, &index_path.display().to_string())
            .map_err(|e| TrainError::Io { file: e.file.clone(), reason: format!("{}: {}", e.field, e.reason) })?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => ModelIndex::default(),
        Err(e) => return Err(io(&e)),
    };
    let base = index_path.parent().unwrap_or(Path::new("."));
    let rel = |p: &Path| -> String {
        let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        let (b, p) = (abs(base), abs(p));
        p.strip_prefix(&b).unwrap_or(&p).to_string_lossy().replace('\\', "/")
    };
    let onnx_rel = rel(onnx);
    let id = onnx_rel.trim_end_matches(".onnx").to_string();
    let family = card.family().unwrap_or_default().to_string();
    let val_split = card.val_split().unwrap_or("val_unheard");
    index.upsert(IndexEntry {
        name: format!("{} ({family})", Method::from_name(&card.model).map_or(card.model.as_str(), |m| m.label())),
        family,
        method: card.model.clone(),
        onnx: onnx_rel,
        card: rel(&card_path(onnx)),
        bytes,
        env_steps: card.env_steps,
        notes: card.notes.clone(),
        val_unheard: card.metrics.get(val_split).cloned().unwrap_or_default(),
        on_demand: false,
        id,
    });
    write_atomic(index_path, index.to_json().as_bytes())?;
    Ok(index)
}

/// Which checkpoint `sasavan-train export` publishes.
#[derive(Clone, Debug)]
pub enum ToPublish {
    /// This checkpoint file.
    Checkpoint(PathBuf),
    /// The run folder's best retained checkpoint ([`select_checkpoint`]), among updates ≤ the
    /// budget when given.
    BestOfRun { run: PathBuf, budget_updates: Option<u64> },
}

/// What [`publish`] wrote.
#[derive(Clone, Debug)]
pub struct Published {
    /// The checkpoint exported, and the selection that chose it (for [`ToPublish::BestOfRun`]).
    pub checkpoint: PathBuf,
    pub selection: Option<Selection>,
    pub card: ModelCard,
    /// The ONNX file's size.
    pub bytes: u64,
    /// The index after the model was added, when one was given.
    pub index: Option<ModelIndex>,
}

/// Exports the checkpoint `what` names to `out` (ONNX + model card, [`export_checkpoint`]) and,
/// with `index`, adds it to that models index ([`add_to_index`]).
pub fn publish(what: ToPublish, out: &Path, notes: &str, index: Option<&Path>) -> Result<Published, TrainError> {
    let (checkpoint, selection) = match what {
        ToPublish::Checkpoint(file) => (file, None),
        ToPublish::BestOfRun { run, budget_updates } => {
            let records = read_run_metrics(&run)?;
            let chosen = select_checkpoint(&run, &records, budget_updates)?;
            (chosen.file.clone(), Some(chosen))
        }
    };
    let (card, bytes) = export_checkpoint(&checkpoint, out, notes)?;
    let index = index.map(|i| add_to_index(i, out, &card, bytes)).transpose()?;
    Ok(Published { checkpoint, selection, card, bytes, index })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(spl: f32, softspl: f32) -> EpisodeMetrics {
        EpisodeMetrics { spl, softspl, ..EpisodeMetrics::default() }
    }

    #[test]
    fn selection_prefers_spl_and_breaks_ties_by_softspl() {
        assert!(better_validation(&metrics(0.0, 0.0), None));
        assert!(better_validation(&metrics(0.1, 0.0), Some((0.0, 0.9))), "SPL first");
        assert!(!better_validation(&metrics(0.0, 0.9), Some((0.1, 0.0))));
        assert!(better_validation(&metrics(0.0, 0.2), Some((0.0, 0.1))), "SoftSPL breaks an SPL tie");
        assert!(!better_validation(&metrics(0.0, 0.1), Some((0.0, 0.1))), "a full tie keeps the earlier one");
    }

    /// A run folder with validations at `vals` (update, SPL, SoftSPL) and a periodic
    /// checkpoint file (contents irrelevant to the selection) at each of them.
    fn fake_run(name: &str, vals: &[(u64, f32, f32)]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sasavan-select-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
        let mut text = String::new();
        for &(update, spl, softspl) in vals {
            let record = UpdateRecord {
                update,
                env_steps: update * 1200,
                episodes: 1,
                wall_clock_s: update as f64,
                steps_per_s: 1.0,
                train: EpisodeMetrics::default(),
                train_window: 1,
                losses: Default::default(),
                times: Default::default(),
                val: Some(metrics(spl, softspl)),
                diagnostics: Default::default(),
            };
            text.push_str(&serde_json::to_string(&record).unwrap());
            text.push('\n');
            std::fs::write(dir.join("checkpoints").join(format!("ckpt-{update:06}.ckpt")), b"x").unwrap();
        }
        std::fs::write(dir.join("metrics.jsonl"), text).unwrap();
        dir
    }

    #[test]
    fn a_checkpoint_past_the_budget_is_never_selected() {
        let dir = fake_run("budget", &[(25, 0.0, 0.1), (50, 0.2, 0.3), (75, 0.9, 0.9), (100, 0.0, 0.2)]);
        let records = read_run_metrics(&dir).unwrap();
        assert_eq!(records.len(), 4);
        let all = select_checkpoint(&dir, &records, None).unwrap();
        assert_eq!(all.update, 75, "without a budget the best SPL wins");
        let within = select_checkpoint(&dir, &records, Some(50)).unwrap();
        assert_eq!((within.update, within.val.spl), (50, 0.2), "75 is past the budget of 50");
        assert!(within.file.ends_with("checkpoints/ckpt-000050.ckpt"), "{}", within.file.display());
        for budget in 25..=74 {
            assert!(select_checkpoint(&dir, &records, Some(budget)).unwrap().update <= budget);
        }
        let err = select_checkpoint(&dir, &records, Some(10)).unwrap_err().to_string();
        assert!(err.contains("metrics.jsonl") && err.contains("≤ 10"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_run_metrics_are_errors_naming_the_file_line_and_field() {
        let dir = fake_run("bad", &[(25, 0.0, 0.1), (50, 0.2, 0.3)]);
        let path = dir.join("metrics.jsonl");
        let text = std::fs::read_to_string(&path).unwrap();
        // An unterminated last line is a run writing it: skipped, not an error.
        std::fs::write(&path, format!("{text}{{\"update\":7")).unwrap();
        assert_eq!(read_run_metrics(&dir).unwrap().len(), 2);
        std::fs::write(&path, text.replacen("\"env_steps\":60000", "\"env_steps\":\"many\"", 1)).unwrap();
        let err = read_run_metrics(&dir).unwrap_err().to_string();
        assert!(
            err.contains(&path.display().to_string()) && err.contains("line 2") && err.contains("env_steps"),
            "{err}"
        );
        std::fs::remove_file(&path).unwrap();
        let err = read_run_metrics(&dir).unwrap_err().to_string();
        assert!(err.contains(&path.display().to_string()), "a run folder without metrics.jsonl: {err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_index_lists_each_model_once_with_paths_relative_to_it() {
        let dir = std::env::temp_dir().join(format!("sasavan-index-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("apartment")).unwrap();
        let index = dir.join("index.json");
        let onnx = dir.join("apartment/av_nav.onnx");
        std::fs::write(&onnx, b"x").unwrap();
        let mut card = ModelCard { model: "av_nav".into(), env_steps: 10, ..ModelCard::default() };
        add_to_index(&index, &onnx, &card, 1).unwrap();
        card.env_steps = 20;
        let idx = add_to_index(&index, &onnx, &card, 2).unwrap();
        assert_eq!(idx.models.len(), 1, "re-exporting replaces the entry");
        let m = &idx.models[0];
        assert_eq!(
            (m.id.as_str(), m.onnx.as_str(), m.card.as_str()),
            ("apartment/av_nav", "apartment/av_nav.onnx", "apartment/av_nav.model_card.json")
        );
        assert_eq!((m.env_steps, m.bytes, m.method.as_str()), (20, 2, "av_nav"));
        let back: ModelIndex = serde_json::from_str(&std::fs::read_to_string(&index).unwrap()).unwrap();
        assert_eq!(back, idx);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
