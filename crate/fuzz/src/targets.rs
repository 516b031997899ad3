//! One function per loader, `fn(&[u8])`: each calls the real public loader the tools use on
//! untrusted bytes, and then what its callers do next with a value it accepted. An `Err` is a
//! good outcome; only a panic (or an input that takes too long) is a finding.

use sasavan_policy::{ModelCard, ModelIndex, PolicyRunner};
use sasavan_sim::audio::decode::decode_clip;
use sasavan_sim::audio::pack_index::parse_pack_index;
use sasavan_sim::episode::{resolve_episode, EpisodeDataset};
use sasavan_sim::Scene;
use std::sync::OnceLock;

/// A fuzz target: its name (also its corpus folder), whether the token-aware text mutations
/// apply, and the function.
pub struct Target {
    pub name: &'static str,
    pub text: bool,
    pub run: fn(&[u8]),
}

pub const TARGETS: &[Target] = &[
    Target { name: "scene_json", text: true, run: scene_json },
    Target { name: "episodes_json", text: true, run: episodes },
    Target { name: "episodes_gz", text: false, run: episodes_gz },
    Target { name: "sound_wav", text: false, run: sound_wav },
    Target { name: "sound_ogg", text: false, run: sound_ogg },
    Target { name: "sound_flac", text: false, run: sound_flac },
    Target { name: "pack_json", text: true, run: pack_json },
    Target { name: "model_card", text: true, run: model_card },
    Target { name: "models_index", text: true, run: models_index },
    Target { name: "onnx_model", text: false, run: onnx_model },
    #[cfg(feature = "trainer")]
    Target { name: "checkpoint", text: false, run: trainer::checkpoint },
    #[cfg(feature = "trainer")]
    Target { name: "train_config", text: true, run: trainer::train_config },
];

pub fn find(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

fn scene_json(bytes: &[u8]) {
    if let Ok(scene) = Scene::from_json(bytes, "fuzz/scene.json") {
        // What the tools do with a loaded scene: write it back and read the result again.
        let again = Scene::from_json(scene.to_json().as_bytes(), "fuzz/scene-again.json");
        assert!(again.is_ok(), "a scene written by to_json does not load again: {:?}", again.err());
    }
}

/// The scene the episode seeds were generated for (`apartment-test-00`); episodes that name
/// it are resolved against it, as the env does on reset.
fn episode_scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        let bytes = include_bytes!("../../../scenes/apartment/test/apartment-test-00.json");
        Scene::from_json(bytes, "scenes/apartment/test/apartment-test-00.json").expect("the committed scene loads")
    })
}

fn episodes(bytes: &[u8]) {
    let file = "fuzz/episodes.json";
    let Ok(dataset) = EpisodeDataset::from_bytes(bytes, file) else { return };
    let scene = episode_scene();
    for (i, e) in dataset.episodes.iter().enumerate() {
        if e.scene_id == scene.name() {
            let _ = resolve_episode(scene, 0, e, file, &format!("episodes[{i}]"));
        }
    }
    // The first-N reader must agree with the whole-file reader on what it returns.
    let first = EpisodeDataset::first_from_bytes(bytes, file, 1).expect("the whole file loaded, so its head does");
    assert_eq!(first.episodes.first(), dataset.episodes.first());
}

/// Raw `.json.gz` bytes go to the loader as they are; anything else is gzipped first, so that
/// mutations of the JSON inside also reach the gzip path.
fn episodes_gz(bytes: &[u8]) {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        episodes(bytes);
    } else {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        let _ = enc.write_all(bytes);
        episodes(&enc.finish().unwrap_or_default());
    }
}

fn sound(bytes: &[u8], name: &str) {
    for rate in [16_000, 44_100] {
        if let Ok(clip) = decode_clip(bytes, name, rate) {
            assert_eq!(clip.len(), rate as usize, "{name}: decode_clip gave {} samples at {rate} Hz", clip.len());
            assert!(clip.iter().all(|x| x.is_finite()), "{name}: a decoded sample is not finite");
        }
    }
    // The extension is only a hint: the content is probed.
    let _ = decode_clip(bytes, "fuzz/no_extension", 16_000);
}

fn sound_wav(bytes: &[u8]) {
    sound(bytes, "fuzz/clip.wav")
}

fn sound_ogg(bytes: &[u8]) {
    sound(bytes, "fuzz/clip.ogg")
}

fn sound_flac(bytes: &[u8]) {
    sound(bytes, "fuzz/clip.flac")
}

fn pack_json(bytes: &[u8]) {
    if let Ok(index) = parse_pack_index(bytes, "fuzz/pack.json") {
        for c in &index.categories {
            let _ = c.sound_split();
        }
    }
}

fn model_card(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else { return };
    if let Ok(card) = ModelCard::from_json(text, "fuzz/model_card.json") {
        let _ = (card.env_config(), card.sample_rate_hz(), card.family(), card.val_split(), card.train_sounds());
        let again = ModelCard::from_json(&card.to_json(), "fuzz/model_card-again.json");
        assert!(again.is_ok(), "a card written by to_json does not load again: {:?}", again.err());
    }
}

fn models_index(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else { return };
    let _ = ModelIndex::read_entries(text, "fuzz/index.json");
    if let Ok(index) = ModelIndex::from_json(text, "fuzz/index.json") {
        let again = ModelIndex::from_json(&index.to_json(), "fuzz/index-again.json");
        assert!(again.is_ok(), "an index written by to_json does not load again: {:?}", again.err());
    }
}

/// Values per step above which a loaded model is not stepped (each execution stays short; the
/// shipped models' depth input is 64×64).
const MAX_STEP_VALUES: usize = 1 << 16;

fn onnx_model(bytes: &[u8]) {
    let Ok(mut runner) = PolicyRunner::from_bytes(bytes, "fuzz/model.onnx") else { return };
    let d = *runner.dims();
    let depth_len = d.depth_height.saturating_mul(d.depth_width);
    let spec_len = d.spectrogram_freq_bins.saturating_mul(d.spectrogram_frames).saturating_mul(2);
    if depth_len.max(spec_len).max(d.hidden_size).max(d.num_classes) > MAX_STEP_VALUES {
        return;
    }
    let state = runner.initial_state(1);
    // An error is fine (a graph that computes the wrong shapes); a panic is not.
    let _ = runner.step(&vec![0.5; depth_len], &vec![0.25; spec_len], &state);
}

#[cfg(feature = "trainer")]
mod trainer {
    use sasavan_trainer::checkpoint::Checkpoint;
    use sasavan_trainer::config::TrainConfig;

    pub fn checkpoint(bytes: &[u8]) {
        if let Ok(ckpt) = Checkpoint::from_bytes(bytes, "fuzz/latest.ckpt") {
            let again = Checkpoint::from_bytes(&ckpt.to_bytes(), "fuzz/latest-again.ckpt");
            assert!(again.is_ok(), "a checkpoint written by to_bytes does not load again: {:?}", again.err());
        }
    }

    pub fn train_config(bytes: &[u8]) {
        let Ok(text) = std::str::from_utf8(bytes) else { return };
        if let Ok(config) = TrainConfig::from_toml_str(text, "fuzz/config.toml") {
            let _ = config.steps_per_update();
            let again = TrainConfig::from_toml_str(&config.to_toml(), "fuzz/config-again.toml");
            assert!(again.is_ok(), "a config written by to_toml does not load again: {:?}", again.err());
        }
    }
}
