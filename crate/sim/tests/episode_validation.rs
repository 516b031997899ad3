//! Pins the checks an episode passes when it is loaded against its scenes: every value a metric
//! reads agrees with the navigation graph, and every committed dataset passes them.

use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use sasavan_sim::episode::{
    generate_episodes, resolve_episode, resolve_episode_cached, Episode, EpisodeDataset, ResolveCache,
};
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::Scene;
use std::path::Path;
use std::sync::Arc;

fn scene() -> Arc<Scene> {
    Arc::new(Scene::from_file(generate_scene(Family::Apartment, Split::Train, 0), "gen").expect("scene"))
}

/// The error of loading `episodes` with the second one changed by `tamper`.
fn error_with(tamper: impl Fn(&mut Episode)) -> String {
    let scene = scene();
    let mut episodes = generate_episodes(&scene, 3, 7, 0);
    tamper(&mut episodes[1]);
    let mut config = EnvConfig::default();
    config.audio.enabled = false;
    match AudioGoalEnv::new(vec![scene], &episodes, config, "tampered.json") {
        Ok(_) => panic!("the tampered episode was accepted: {:?}", episodes[1]),
        Err(e) => e.to_string(),
    }
}

#[test]
fn episode_values_that_feed_metrics_are_checked_against_the_graph() {
    let named = |e: &str, field: &str| {
        assert!(e.starts_with("tampered.json: ") && e.contains(field) && e.contains("episode_id \"1\""), "{e}");
    };
    // A num_action above the truth would let a perfect agent score SNA below 1, one below it above 1.
    for delta in [1i64, -1, 1000] {
        let e = error_with(|ep| ep.info.num_action = (i64::from(ep.info.num_action) + delta).max(0) as u32);
        named(&e, "episodes[1].info.num_action");
        assert!(e.contains("the scene's graph needs"), "{e}");
    }
    let e = error_with(|ep| {
        ep.goals[0].position = ep.start_position;
        ep.info.geodesic_distance = 0.0;
        ep.info.num_action = 1;
    });
    named(&e, "episodes[1].goals[0].position");
    assert!(e.contains("start's node"), "{e}");
    // Scaled quaternions encode the same yaw, but the file is not what Habitat writes.
    for scale in [0.5f32, 2.0, 0.0] {
        let e = error_with(|ep| ep.start_rotation = ep.start_rotation.map(|v| v * scale));
        named(&e, "episodes[1].start_rotation");
        assert!(e.contains("unit quaternion"), "{e}");
    }
    let e = error_with(|ep| ep.start_rotation = [f32::NAN, 0.0, 0.0, 1.0]);
    named(&e, "episodes[1].start_rotation");
    let e = error_with(|ep| ep.info.geodesic_distance += 0.5);
    named(&e, "episodes[1].info.geodesic_distance");
}

/// Resolving a dataset through one `ResolveCache` (what every env does, so that a 20,000-episode
/// split costs a graph search per start and goal rather than two per episode) gives exactly what
/// resolving each episode alone gives, errors included: episodes share the searches, never each
/// other's answers.
#[test]
fn a_cached_resolution_equals_resolving_each_episode_alone() {
    let scene = scene();
    let mut episodes = generate_episodes(&scene, 120, 3, 0);
    // Tampered episodes among good ones with the same goal, after the cache has that goal.
    let (goal, start) = (episodes[0].goals[0].position, episodes[1].start_position);
    episodes[40].goals[0].position = goal;
    episodes[41].goals[0].position = goal;
    episodes[41].start_position = start;
    episodes[41].info.num_action += 1;
    let mut cache = ResolveCache::default();
    let mut errors = 0;
    for (i, e) in episodes.iter().enumerate() {
        let field = format!("episodes[{i}]");
        let alone = resolve_episode(&scene, 0, e, "f.json", &field);
        assert_eq!(resolve_episode_cached(&scene, 0, e, "f.json", &field, &mut cache), alone, "{field}");
        errors += usize::from(alone.is_err());
    }
    assert!(errors >= 1, "the tampered episodes were accepted");
}

#[test]
fn every_committed_episode_passes_the_checks_against_its_split_scenes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for family in ["apartment", "house"] {
        for (split, datasets) in [
            ("train", &["train"][..]),
            ("val", &["val_heard", "val_unheard"]),
            ("test", &["test_heard", "test_unheard"]),
        ] {
            let mut paths: Vec<_> = std::fs::read_dir(root.join(family).join(split))
                .expect("scene folder")
                .map(|e| e.expect("entry").path())
                .collect();
            paths.sort();
            let scenes: Vec<Arc<Scene>> = paths
                .iter()
                .map(|p| {
                    let bytes = std::fs::read(p).expect("scene");
                    Arc::new(Scene::from_json(&bytes, &p.display().to_string()).unwrap_or_else(|e| panic!("{e}")))
                })
                .collect();
            for name in datasets {
                let path = root.join("episodes").join(family).join(format!("{name}.json.gz"));
                let file = path.display().to_string();
                let bytes = std::fs::read(&path).expect("episodes");
                let ds = EpisodeDataset::from_bytes(&bytes, &file).unwrap_or_else(|e| panic!("{e}"));
                let mut config = EnvConfig::default();
                config.audio.enabled = false;
                if let Err(e) = AudioGoalEnv::new(scenes.clone(), &ds.episodes, config, &file) {
                    panic!("{e}");
                }
            }
        }
    }
}

fn gzip(text: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(text).expect("in memory");
    enc.finish().expect("in memory")
}

#[test]
fn a_gzip_bomb_is_refused_at_the_decompressed_size_limit() {
    use sasavan_sim::episode::{EpisodeError, MAX_EPISODE_FILE_BYTES};
    let mut text = b"{\"episodes\": [".to_vec();
    text.resize(MAX_EPISODE_FILE_BYTES as usize + 1024, b' ');
    text.extend(b"]}");
    let bomb = gzip(&text);
    assert!(bomb.len() < 1 << 20, "{} bytes", bomb.len());
    let err = EpisodeDataset::from_bytes(&bomb, "bomb.json.gz").expect_err("too large");
    assert_eq!(err, EpisodeError::TooLarge { file: "bomb.json.gz".into() });
    assert!(err.to_string().starts_with("bomb.json.gz: more than"), "{err}");
    // The same text uncompressed is refused by its length.
    let err = EpisodeDataset::from_bytes(&text, "big.json").expect_err("too large");
    assert_eq!(err, EpisodeError::TooLarge { file: "big.json".into() });
}

#[test]
fn a_file_with_more_episodes_than_the_limit_is_refused() {
    use sasavan_sim::episode::MAX_EPISODES;
    let one = serde_json::to_string(&generate_episodes(&scene(), 1, 7, 0)[0]).expect("json");
    let mut text = String::from("{\"episodes\": [");
    text.push_str(&one);
    for _ in 0..MAX_EPISODES {
        text.push(',');
        text.push_str(&one);
    }
    text.push_str("]}");
    let err = EpisodeDataset::from_bytes(text.as_bytes(), "many.json").expect_err("too many");
    let err = err.to_string();
    assert!(err.starts_with(&format!("many.json: episodes: more than {MAX_EPISODES} episodes")), "{err}");
}

#[test]
fn first_episodes_stop_the_parse_before_the_rest_of_the_file() {
    // More than the 8 KiB a buffered reader reads ahead.
    let episodes = generate_episodes(&scene(), 100, 7, 0);
    assert_eq!(episodes.len(), 100);
    let json = EpisodeDataset { episodes: episodes.clone() }.to_json();
    // Cut inside the last episode: the whole file is an error, its first two are not.
    let cut = &json[..json.rfind("\"scene_id\"").expect("a last episode")];
    for (bytes, file) in [(cut.as_bytes().to_vec(), "cut.json"), (gzip(cut.as_bytes()), "cut.json.gz")] {
        assert!(EpisodeDataset::from_bytes(&bytes, file).is_err(), "{file}");
        let first = EpisodeDataset::first_from_bytes(&bytes, file, 2).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(first.episodes, episodes[..2]);
    }
    // A gzip stream corrupted after the first episodes: decompression never reaches the damage.
    let mut gz = gzip(json.as_bytes());
    let n = gz.len();
    gz[n - 8..].fill(0);
    assert!(EpisodeDataset::from_bytes(&gz, "crc.json.gz").is_err());
    assert_eq!(EpisodeDataset::first_from_bytes(&gz, "crc.json.gz", 1).map(|d| d.episodes.len()), Ok(1));
    let full = EpisodeDataset::first_from_bytes(json.as_bytes(), "all.json", 1000).expect("fewer than the limit");
    assert_eq!(full.episodes, episodes);
}
