//! The scene loader on broken input: every mutated or truncated file gives a `SceneError` that
//! names the offending field, and no input makes it panic.

use sasavan_sim::rng::Pcg32;
use sasavan_sim::{Scene, SceneError};
use serde_json::{json, Value};

const EXAMPLE: &str = include_str!("../../../scenes/examples/two-rooms.json");
const FILE: &str = "two-rooms.json";

/// The top-level keys of the example, in file order.
const TOP_LEVEL_KEYS: [&str; 9] =
    ["format", "name", "family", "grid_m", "ceiling_height_m", "materials", "rooms", "walls", "furniture"];

fn example_value() -> Value {
    serde_json::from_str(EXAMPLE).expect("the example is valid JSON")
}

/// Loads the example after `edit` has changed its JSON tree.
fn load_edited(edit: impl FnOnce(&mut Value)) -> Result<Scene, SceneError> {
    let mut value = example_value();
    edit(&mut value);
    let text = serde_json::to_string_pretty(&value).expect("a JSON tree serialises");
    Scene::from_json(text.as_bytes(), FILE)
}

/// Asserts the load failed on `field` (exactly) with a reason containing `reason`.
#[track_caller]
fn assert_rejected(result: Result<Scene, SceneError>, field: &str, reason: &str) {
    match result {
        Ok(_) => panic!("expected an error on {field} ({reason}), but the scene loaded"),
        Err(e) => {
            assert_eq!(e.file, FILE);
            assert_eq!(e.field, field, "wrong field in: {e}");
            assert!(e.reason.contains(reason), "reason of \"{e}\" does not mention \"{reason}\"");
            assert!(e.to_string().starts_with(&format!("{FILE}: {field}: ")), "unclear message: {e}");
        }
    }
}

#[test]
fn the_example_loads() {
    let scene = Scene::from_json(EXAMPLE.as_bytes(), FILE).unwrap();
    assert_eq!(scene.rooms.len(), 2);
    assert!(scene.material_id("cork").is_some(), "the file's own material is in the library");
    assert!(scene.nav.len() >= 10);
}

#[test]
fn the_readme_shows_the_example_verbatim() {
    let readme = include_str!("../../../scenes/README.md");
    assert!(readme.contains(EXAMPLE.trim_end()), "scenes/README.md must embed scenes/examples/two-rooms.json as is");
}

#[test]
fn truncated_files_name_the_field_being_read() {
    let trimmed = EXAMPLE.trim_end().len();
    for cut in (0..trimmed).step_by(7) {
        let e = match Scene::from_json(&EXAMPLE.as_bytes()[..cut], FILE) {
            Ok(_) => panic!("a file cut at byte {cut} of {trimmed} loaded"),
            Err(e) => e,
        };
        assert!(e.reason.contains("EOF"), "cut at {cut}: {e}");
        // The path starts at the top-level field whose value was being read when the text ended
        // (or says the document or a key was being read).
        let head = e.field.split(['.', '[']).next().unwrap_or_default();
        let last_key_before_cut = TOP_LEVEL_KEYS
            .iter()
            .rev()
            .find(|k| EXAMPLE.find(&format!("\n  \"{k}\":")).is_some_and(|at| at + k.len() + 6 <= cut));
        match last_key_before_cut {
            Some(key) if head != "?" && head != "(document)" => assert_eq!(head, *key, "cut at {cut}: {e}"),
            _ => assert!(["?", "(document)"].contains(&head) || TOP_LEVEL_KEYS.contains(&head), "cut at {cut}: {e}"),
        }
    }
}

#[test]
fn every_byte_truncation_is_an_error_not_a_panic() {
    let bytes = EXAMPLE.as_bytes();
    let trimmed = EXAMPLE.trim_end().len();
    for cut in 0..=bytes.len() {
        let result = Scene::from_json(&bytes[..cut], FILE);
        if cut < trimmed {
            let e = result.err().unwrap_or_else(|| panic!("a file cut at byte {cut} loaded"));
            assert!(!e.field.is_empty() && !e.reason.is_empty());
        } else {
            assert!(result.is_ok(), "only trailing whitespace was cut at {cut}");
        }
    }
}

#[test]
fn random_byte_mutations_never_panic() {
    let mut rng = Pcg32::new(2024, 7);
    let original = EXAMPLE.as_bytes();
    let alphabet = b"0123456789.-+eE,:[]{}\" abcxyz\n\\";
    let mut loaded = 0;
    for _ in 0..400 {
        let mut bytes = original.to_vec();
        for _ in 0..rng.range_u32(1, 3) {
            let at = rng.below(bytes.len() as u32) as usize;
            let byte = if rng.chance(0.8) {
                alphabet[rng.below(alphabet.len() as u32) as usize]
            } else {
                rng.next_u32() as u8 // any byte, invalid UTF-8 included
            };
            match rng.below(3) {
                0 => bytes[at] = byte,
                1 => bytes.insert(at, byte),
                _ => {
                    bytes.remove(at);
                }
            }
        }
        match Scene::from_json(&bytes, FILE) {
            Ok(scene) => {
                loaded += 1;
                assert!(scene.nav.len() >= sasavan_sim::scene::MIN_NAV_NODES);
            }
            Err(e) => assert!(!e.field.is_empty() && !e.reason.is_empty(), "empty error: {e:?}"),
        }
    }
    // Some mutations are harmless (inside a name, whitespace); most must be caught.
    assert!(loaded < 300, "{loaded} of 400 mutated files loaded");
}

#[test]
fn non_finite_numbers_are_rejected() {
    let nan = EXAMPLE.replace("\"grid_m\": 0.5", "\"grid_m\": NaN");
    assert!(Scene::from_json(nan.as_bytes(), FILE).is_err_and(|e| e.field == "grid_m"));
    let inf = EXAMPLE.replace("\"ceiling_height_m\": 2.6", "\"ceiling_height_m\": 1e39");
    assert_rejected(Scene::from_json(inf.as_bytes(), FILE), "ceiling_height_m", "finite");
    assert_rejected(load_edited(|v| v["rooms"][1]["max"][0] = json!(-1e39)), "rooms[1].max[0]", "finite");
    assert_rejected(load_edited(|v| v["furniture"][0]["height_m"] = json!(1e40)), "furniture[0].height_m", "finite");
}

#[test]
fn absurd_numbers_are_rejected() {
    assert_rejected(load_edited(|v| v["rooms"][0]["min"][0] = json!(1e7)), "rooms[0].min[0]", "outside");
    assert_rejected(load_edited(|v| v["ceiling_height_m"] = json!(100.0)), "ceiling_height_m", "outside");
    assert_rejected(load_edited(|v| v["grid_m"] = json!(0.0)), "grid_m", "outside");
    assert_rejected(load_edited(|v| v["walls"][0]["height_m"] = json!(9.0)), "walls[0].height_m", "outside");
    assert_rejected(
        load_edited(|v| v["materials"]["cork"]["absorption"][2] = json!(1.5)),
        "materials.cork.absorption[2]",
        "outside",
    );
    // Rooms far apart on a fine grid would make the graph visit billions of points.
    assert_rejected(
        load_edited(|v| {
            v["grid_m"] = json!(0.1);
            v["rooms"][1]["min"] = json!([1500.0, 1500.0]);
            v["rooms"][1]["max"] = json!([1503.0, 1503.0]);
            v["furniture"] = json!([]);
        }),
        "grid_m",
        "grid points",
    );
}

/// Found while writing the fuzzer's scene_json target (crate/fuzz; a hand-made input, not a random
/// mutation): one 199 m room at a 0.1 m grid is a
/// 370-byte file whose graph has 4 million points and took 17 s to build; with furniture on a
/// large grid every point is also tested against every piece.
#[test]
fn a_small_scene_file_cannot_make_validation_take_seconds() {
    let big_room = |v: &mut Value| {
        v["grid_m"] = json!(0.1);
        v["rooms"] = json!([v["rooms"][0].clone()]);
        v["rooms"][0]["min"] = json!([0.0, 0.0]);
        v["rooms"][0]["max"] = json!([199.0, 199.0]);
        v["walls"] = json!([v["walls"][0].clone()]);
        v["furniture"] = json!([]);
    };
    let start = std::time::Instant::now();
    assert_rejected(load_edited(big_room), "grid_m", "grid points");
    // Under the point limit, but each point tested against hundreds of pieces.
    let many_pieces = |v: &mut Value| {
        big_room(v);
        v["grid_m"] = json!(0.7);
        let piece = |i: usize| {
            let x = 1.0 + (i % 50) as f64 * 3.0;
            let z = 1.0 + (i / 50) as f64 * 3.0;
            json!({"kind": "sofa", "min": [x, z], "max": [x + 0.5, z + 0.5], "height_m": 0.8, "material": "fabric"})
        };
        v["furniture"] = Value::Array((0..400).map(piece).collect());
    };
    assert_rejected(load_edited(many_pieces), "grid_m", "tests");
    assert!(start.elapsed().as_secs_f64() < 1.0, "rejecting took {:?}", start.elapsed());
}

#[test]
fn scene_size_limits_are_errors_naming_the_field() {
    use sasavan_sim::scene::{MAX_FURNITURE, MAX_ROOMS, MAX_SCENE_FILE_BYTES, MAX_WALLS};
    for (field, max) in [("rooms", MAX_ROOMS), ("walls", MAX_WALLS), ("furniture", MAX_FURNITURE)] {
        let result = load_edited(|v| {
            let first = v[field][0].clone();
            v[field] = Value::Array(vec![first; max + 1]);
        });
        assert_rejected(result, field, "at most");
    }
    let mut huge = EXAMPLE.as_bytes().to_vec();
    huge.resize(MAX_SCENE_FILE_BYTES + 1, b' ');
    assert_rejected(Scene::from_json(&huge, FILE), "(document)", "at most");
}

#[test]
fn wall_thickness_must_be_positive() {
    assert_rejected(load_edited(|v| v["walls"][2]["thickness_m"] = json!(-0.1)), "walls[2].thickness_m", "outside");
    assert_rejected(load_edited(|v| v["walls"][2]["thickness_m"] = json!(0.0)), "walls[2].thickness_m", "outside");
}

#[test]
fn zero_length_wall_is_rejected() {
    assert_rejected(load_edited(|v| v["walls"][3]["to"] = v["walls"][3]["from"].clone()), "walls[3]", "degenerate");
}

#[test]
fn door_wider_than_its_wall_is_rejected() {
    assert_rejected(
        load_edited(|v| v["walls"][4]["doors"][0]["width_m"] = json!(3.5)),
        "walls[4].doors[0].width_m",
        "outside",
    );
    // A door whose opening sticks out past the wall's end.
    assert_rejected(
        load_edited(|v| v["walls"][4]["doors"][0]["center_m"] = json!(2.8)),
        "walls[4].doors[0].center_m",
        "outside",
    );
    // A door taller than its wall.
    assert_rejected(
        load_edited(|v| v["walls"][4]["doors"][0]["height_m"] = json!(2.7)),
        "walls[4].doors[0].height_m",
        "outside",
    );
}

#[test]
fn overlapping_doors_are_rejected() {
    assert_rejected(
        load_edited(|v| {
            let doors = v["walls"][4]["doors"].as_array_mut().unwrap();
            doors.push(json!({ "center_m": 2.0, "width_m": 0.9, "height_m": 2.0 }));
        }),
        "walls[4].doors[1]",
        "overlaps doors[0]",
    );
}

#[test]
fn overlapping_rooms_are_rejected() {
    assert_rejected(load_edited(|v| v["rooms"][1]["min"][0] = json!(3.0)), "rooms[1]", "overlaps rooms[0]");
}

#[test]
fn degenerate_room_is_rejected() {
    assert_rejected(load_edited(|v| v["rooms"][1]["max"] = json!([4.0, 3.0])), "rooms[1]", "degenerate");
}

#[test]
fn furniture_overlapping_a_wall_is_rejected() {
    // The sofa pushed into the south wall (centre line z = 3, 0.2 m thick).
    assert_rejected(
        load_edited(|v| {
            v["furniture"][0]["min"][1] = json!(2.3);
            v["furniture"][0]["max"][1] = json!(3.0);
        }),
        "furniture[0]",
        "overlaps walls[1]",
    );
}

#[test]
fn furniture_overlapping_furniture_is_rejected() {
    assert_rejected(
        load_edited(|v| {
            let pieces = v["furniture"].as_array_mut().unwrap();
            pieces.push(json!({ "kind": "nightstand", "min": [6.3, 0.12], "max": [6.8, 0.6], "height_m": 0.5, "material": "wood" }));
        }),
        "furniture[2]",
        "overlaps furniture[1]",
    );
}

#[test]
fn furniture_outside_every_room_is_rejected() {
    assert_rejected(
        load_edited(|v| {
            v["furniture"][1]["min"] = json!([9.0, 1.0]);
            v["furniture"][1]["max"] = json!([10.0, 2.0]);
        }),
        "furniture[1]",
        "outside every room",
    );
}

#[test]
fn unknown_material_is_rejected() {
    assert_rejected(
        load_edited(|v| v["walls"][0]["material"] = json!("marble")),
        "walls[0].material",
        "unknown material \"marble\"",
    );
    assert_rejected(
        load_edited(|v| v["rooms"][1]["floor_material"] = json!("lava")),
        "rooms[1].floor_material",
        "unknown material",
    );
    assert_rejected(
        load_edited(|v| v["furniture"][0]["material"] = json!("")),
        "furniture[0].material",
        "unknown material",
    );
}

#[test]
fn wrong_format_tag_is_rejected() {
    assert_rejected(load_edited(|v| v["format"] = json!("sasavan-scene/2")), "format", "expected \"sasavan-scene/1\"");
}

#[test]
fn unknown_fields_are_rejected() {
    assert_rejected(
        load_edited(|v| v["rooms"][0]["colour"] = json!("red")),
        "rooms[0].colour",
        "unknown field `colour`",
    );
    assert_rejected(load_edited(|v| v["lights"] = json!([])), "lights", "unknown field `lights`");
    assert_rejected(
        load_edited(|v| v["walls"][4]["doors"][0]["hinge"] = json!("left")),
        "walls[4].doors[0].hinge",
        "unknown field",
    );
}

#[test]
fn missing_and_mistyped_fields_are_rejected() {
    let err = load_edited(|v| {
        v.as_object_mut().unwrap().remove("grid_m");
    })
    .unwrap_err();
    assert!(err.reason.contains("missing field `grid_m`"), "{err}");
    assert_rejected(load_edited(|v| v["rooms"][0]["kind"] = json!("ballroom")), "rooms[0].kind", "unknown variant");
    assert_rejected(load_edited(|v| v["walls"][1]["from"] = json!([1.0])), "walls[1].from", "invalid length");
    assert_rejected(load_edited(|v| v["rooms"] = json!({})), "rooms", "invalid type");
}

#[test]
fn room_without_a_door_is_unreachable() {
    assert_rejected(
        load_edited(|v| {
            v["walls"][4].as_object_mut().unwrap().remove("doors");
        }),
        "rooms[1]",
        "unreachable",
    );
}

#[test]
fn room_filled_with_furniture_is_unreachable() {
    // A bed across the whole bedroom leaves it no navigable floor.
    assert_rejected(
        load_edited(|v| {
            v["furniture"][1]["min"] = json!([4.5, 0.12]);
            v["furniture"][1]["max"] = json!([6.88, 2.88]);
        }),
        "rooms[1]",
        "unreachable",
    );
}
