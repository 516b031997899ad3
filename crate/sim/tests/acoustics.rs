//! Validation of the acoustic renderer against physics that can be computed independently:
//! exact propagation delays, image-source arrival times, the decay of a high-order image-source
//! energy response, spherical-head ITD/ILD, inverse-square spreading, occlusion and door paths,
//! plus determinism (same bits twice, and a committed digest that wasm32 must reproduce).
//!
//! Run: `cargo test -p sasavan-sim --test acoustics --release -- --nocapture` (prints the numbers);
//! in wasm32 under Node: `cargo test -p sasavan-sim --test acoustics --release --target
//! wasm32-unknown-unknown` (the same golden digest proves native and wasm32 RIRs bit-identical).

use glam::Vec3;
use sasavan_sim::acoustics::{
    analysis, golden_digest, golden_scene, AcousticConfig, AcousticRenderer, ArrivalKind, BinauralRir, Hrtf, RirCache,
};
use sasavan_sim::agent::Rotation;
use sasavan_sim::digest::Fnv1a;
use sasavan_sim::Scene;

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

const C: f32 = 343.0;
const WALL_THICKNESS_M: f32 = 0.1;

/// One rectangular room `width × depth` (wall centre lines), walls `WALL_THICKNESS_M` thick, every
/// surface of a material with flat absorption `alpha`.
fn shoebox(width: f32, depth: f32, height: f32, alpha: f32) -> Scene {
    let a = format!("[{alpha}, {alpha}, {alpha}, {alpha}, {alpha}, {alpha}]");
    let wall = |from: [f32; 2], to: [f32; 2]| {
        format!(
            r#"{{"from": [{}, {}], "to": [{}, {}], "thickness_m": {WALL_THICKNESS_M}, "height_m": {height}, "material": "uniform"}}"#,
            from[0], from[1], to[0], to[1]
        )
    };
    let json = format!(
        r#"{{"format": "sasavan-scene/1", "name": "shoebox", "family": "test", "grid_m": 0.5,
  "ceiling_height_m": {height},
  "materials": {{"uniform": {{"absorption": {a}}}}},
  "rooms": [{{"name": "box", "kind": "other", "min": [0, 0], "max": [{width}, {depth}],
             "floor_material": "uniform", "ceiling_material": "uniform"}}],
  "walls": [{}, {}, {}, {}]}}"#,
        wall([0.0, 0.0], [width, 0.0]),
        wall([width, 0.0], [width, depth]),
        wall([width, depth], [0.0, depth]),
        wall([0.0, depth], [0.0, 0.0]),
    );
    Scene::from_json(json.as_bytes(), "shoebox").expect("valid shoebox scene")
}

/// The shoebox's reflecting surfaces: wall centre lines inset by half the wall thickness.
fn shoebox_surfaces(width: f32, depth: f32, height: f32) -> ([f32; 3], [f32; 3]) {
    let h = WALL_THICKNESS_M / 2.0;
    ([h, 0.0, h], [width - h, height, depth - h])
}

fn renderer(scene: &Scene, config: AcousticConfig) -> AcousticRenderer {
    AcousticRenderer::new(scene, config).expect("valid config")
}

fn omni(config: AcousticConfig) -> AcousticConfig {
    AcousticConfig { hrtf: Hrtf::Omni, ..config }
}

fn samples(delay_s: f32, fs: u32) -> i64 {
    libm::roundf(delay_s * fs as f32) as i64
}

#[test]
fn direct_path_peaks_at_the_exact_sample() {
    let scene = shoebox(6.0, 5.0, 3.0, 0.3);
    for fs in [16_000, 44_100] {
        let r = renderer(&scene, AcousticConfig { sample_rate_hz: fs, ..AcousticConfig::default() });
        for (source, receiver) in [
            (Vec3::new(3.0, 1.5, 1.0), Vec3::new(3.0, 1.5, 3.7)),
            (Vec3::new(2.1, 0.9, 1.3), Vec3::new(2.1, 1.5, 4.2)),
            (Vec3::new(4.0, 2.2, 0.6), Vec3::new(4.0, 1.5, 2.0)),
        ] {
            let distance = (source - receiver).length();
            let expected = samples(distance / C, fs);
            let direct = r.arrivals(source, receiver).into_iter().find(|a| a.kind == ArrivalKind::Direct).unwrap();
            assert_eq!(samples(direct.delay_s, fs), expected);
            assert!((direct.band_gains[0] - 1.0 / distance).abs() < 1e-3 / distance);
            // Facing the source (rotation 0 faces −Z; the sources are at smaller z), both ears are
            // equidistant: the direct peak is exactly at round(r/c·fs) in both channels.
            // (Searched up to the first reflection: a lateral reflection can peak higher than the
            // frontal direct sound, as the head-shadow model boosts the ear facing it.)
            let rir = r.render_at(source, receiver, Rotation::from_quarter_turns(0));
            let first_reflection = r
                .arrivals(source, receiver)
                .iter()
                .filter(|a| a.kind != ArrivalKind::Direct)
                .map(|a| samples(a.delay_s, fs))
                .min()
                .unwrap();
            let end = (expected + (first_reflection - expected) / 2) as usize;
            for channel in [&rir.left, &rir.right] {
                assert_eq!(analysis::peak_index(&channel[..end]).unwrap() as i64, expected, "fs {fs}, r {distance}");
            }
        }
    }
}

#[test]
fn first_order_reflections_arrive_within_one_sample() {
    let (w, d, h) = (6.0, 5.0, 3.0);
    let scene = shoebox(w, d, h, 0.1);
    let fs = 16_000;
    let config = omni(AcousticConfig {
        max_reflection_order: 1,
        late_reverb: false,
        air_absorption: false,
        ..Default::default()
    });
    let r = renderer(&scene, config);
    let source = Vec3::new(1.7, 1.1, 1.4);
    let receiver = Vec3::new(4.1, 1.5, 3.3);
    let (lo, hi) = shoebox_surfaces(w, d, h);
    let mut expected = Vec::new();
    for axis in 0..3 {
        for plane in [lo[axis], hi[axis]] {
            let mut image = source;
            image[axis] = 2.0 * plane - source[axis];
            expected.push((image - receiver).length() / C);
        }
    }
    expected.sort_by(f32::total_cmp);
    let mut got: Vec<f32> = r
        .arrivals(source, receiver)
        .iter()
        .filter(|a| matches!(a.kind, ArrivalKind::Reflection { order: 1 }))
        .map(|a| a.delay_s)
        .collect();
    got.sort_by(f32::total_cmp);
    assert_eq!(got.len(), 6);
    let rir = r.render_at(source, receiver, Rotation::from_quarter_turns(0));
    for (e, g) in expected.iter().zip(&got) {
        assert!((samples(*e, fs) - samples(*g, fs)).abs() <= 1, "expected {e}, got {g}");
        // The rendered RIR has a local peak there.
        let i = samples(*e, fs) as usize;
        let window = &rir.left[i - 1..=i + 1];
        let local = window.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let around = rir.left[i - 6..i - 2].iter().chain(&rir.left[i + 3..i + 7]).fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(local > 2.0 * around, "no peak at sample {i}: {local} vs {around}");
    }
    eprintln!("first-order reflection samples: {:?}", expected.iter().map(|e| samples(*e, fs)).collect::<Vec<_>>());
}

/// Reference: a high-order image-source energy response of the same shoebox (energy
/// `(1−α)^order / d²` per image, binned per sample), computed here independently of the renderer.
fn image_source_energy_reference(
    size: [f32; 3],
    s: [f32; 3],
    r: [f32; 3],
    alpha: f32,
    fs: u32,
    seconds: f32,
) -> Vec<f32> {
    let len = (seconds * fs as f32) as usize;
    let mut energy = vec![0.0f64; len];
    let max_distance = seconds * C;
    let reach: [i32; 3] = std::array::from_fn(|a| (max_distance / size[a]) as i32 + 1);
    let reflect = 1.0 - f64::from(alpha);
    for i in -reach[0]..=reach[0] {
        for j in -reach[1]..=reach[1] {
            for k in -reach[2]..=reach[2] {
                let cell = [i, j, k];
                let mut d2 = 0.0f64;
                for a in 0..3 {
                    let c = cell[a];
                    let coordinate = c as f64 * f64::from(size[a])
                        + if c.rem_euclid(2) == 0 { f64::from(s[a]) } else { f64::from(size[a] - s[a]) };
                    let delta = coordinate - f64::from(r[a]);
                    d2 += delta * delta;
                }
                let d = d2.sqrt();
                let n = (d / f64::from(C) * f64::from(fs)).round() as usize;
                if n < len {
                    let order = i.unsigned_abs() + j.unsigned_abs() + k.unsigned_abs();
                    energy[n] += reflect.powi(order as i32) / d2;
                }
            }
        }
    }
    energy.iter().map(|&e| e.sqrt() as f32).collect()
}

#[test]
fn t30_matches_a_high_order_image_source_reference() {
    let (w, d, h) = (6.1, 4.1, 3.0);
    let alpha = 0.2;
    let scene = shoebox(w, d, h, alpha);
    let fs = 16_000;
    let source = Vec3::new(1.6, 1.3, 1.2);
    let receiver = Vec3::new(4.3, 1.5, 2.9);
    let (lo, hi) = shoebox_surfaces(w, d, h);
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let local = |p: Vec3| [p.x - lo[0], p.y - lo[1], p.z - lo[2]];
    // The reference reproduces pyroomacoustics / rir-generator on their test room (sound-pool.md
    // §6: EDC −5/−15/−25/−35 dB at 54/136/225/310 ms resp. 52/133/222/306 ms).
    let pra = image_source_energy_reference([5.0, 3.0, 4.0], [1.0, 1.5, 1.0], [3.5, 1.5, 2.5], 0.206, fs, 1.0);
    let edc = analysis::schroeder_decay_db(&pra);
    let at_ms: Vec<f32> = [-5.0, -15.0, -25.0, -35.0]
        .iter()
        .map(|&db| edc.iter().position(|&d| d <= db).unwrap() as f32 / fs as f32 * 1000.0)
        .collect();
    eprintln!(
        "reference on the pyroomacoustics room: EDC −5/−15/−25/−35 dB at {at_ms:?} ms, T30 {:?}",
        analysis::t30_s(&pra, fs)
    );
    let reference = image_source_energy_reference(size, local(source), local(receiver), alpha, fs, 1.0);
    let t30_reference = analysis::t30_s(&reference, fs).unwrap();
    let volume = size[0] * size[1] * size[2];
    let surface = 2.0 * (size[0] * size[1] + size[0] * size[2] + size[1] * size[2]);
    let sabine = 0.161 * volume / (surface * alpha);
    let eyring = 0.161 * volume / (-surface * libm::logf(1.0 - alpha));
    for formula in [sasavan_sim::acoustics::ReverbFormula::Eyring, sasavan_sim::acoustics::ReverbFormula::Sabine] {
        let config = omni(AcousticConfig { air_absorption: false, reverb_formula: formula, ..Default::default() });
        let rir = renderer(&scene, config).render_at(source, receiver, Rotation::from_quarter_turns(1));
        let t30 = analysis::t30_s(&rir.left, fs).unwrap();
        eprintln!(
            "T30 {formula:?}: rendered {t30:.3} s, image-source reference {t30_reference:.3} s (Sabine {sabine:.3}, Eyring {eyring:.3})"
        );
        if formula == sasavan_sim::acoustics::ReverbFormula::Sabine {
            assert!((t30 / t30_reference - 1.0).abs() < 0.15, "T30 {t30} vs reference {t30_reference}");
            assert!((t30_reference - T30_REFERENCE_GOLDEN_S).abs() < 0.005, "reference moved: {t30_reference}");
        }
    }
}

/// The image-source reference's T30 for the room above (committed so a change in it is noticed).
const T30_REFERENCE_GOLDEN_S: f32 = 0.609;

/// Source `distance` from the head at `azimuth_deg` (clockwise from straight ahead, seen from
/// above; 90 = right) for a listener at rotation 0 (facing −Z).
fn around_head(centre: Vec3, azimuth_deg: f32, distance: f32) -> Vec3 {
    let a = azimuth_deg.to_radians();
    centre + Vec3::new(libm::sinf(a), 0.0, -libm::cosf(a)) * distance
}

#[test]
fn itd_and_ild_follow_the_source_azimuth() {
    let scene = shoebox(30.0, 30.0, 4.0, 0.9);
    let fs = 44_100;
    let r = renderer(&scene, AcousticConfig::free_field(fs));
    let head = Vec3::new(15.0, 1.5, 15.0);
    let rot = Rotation::from_quarter_turns(0);
    let itd_ms = |rir: &BinauralRir| {
        let l = analysis::peak_position(&rir.left).unwrap();
        let rr = analysis::peak_position(&rir.right).unwrap();
        (l - rr) / fs as f32 * 1000.0 // > 0: the right ear hears it first
    };
    let ild_db =
        |rir: &BinauralRir| 10.0 * libm::log10(analysis::energy(&rir.right) / analysis::energy(&rir.left)) as f32;
    let mut previous_itd = -1.0;
    for az in [0.0, 30.0, 60.0, 90.0] {
        let right = r.render_at(around_head(head, az, 2.0), head, rot);
        let left = r.render_at(around_head(head, -az, 2.0), head, rot);
        let (itd_r, itd_l) = (itd_ms(&right), itd_ms(&left));
        let (ild_r, ild_l) = (ild_db(&right), ild_db(&left));
        eprintln!("azimuth ±{az}: ITD {itd_r:.3} / {itd_l:.3} ms, ILD {ild_r:.2} / {ild_l:.2} dB");
        if az == 0.0 {
            assert!(itd_r.abs() < 0.01 && ild_r.abs() < 0.01);
        } else {
            assert!(itd_r > 0.0 && itd_l < 0.0 && ild_r > 0.0 && ild_l < 0.0);
            assert!((itd_r + itd_l).abs() < 0.02 && (ild_r + ild_l).abs() < 0.05, "left/right symmetry");
            assert!(itd_r > previous_itd, "ITD grows with azimuth");
        }
        if az == 90.0 {
            assert!((0.55..=0.8).contains(&itd_r), "ITD at 90°: {itd_r} ms");
            assert!(ild_r > 3.0, "ILD at 90°: {ild_r} dB");
        }
        previous_itd = itd_r;
    }
    // Front and back differ (the rear pinna shadow), although ITD is the same.
    let front = r.render_at(around_head(head, 30.0, 2.0), head, rot);
    let back = r.render_at(around_head(head, 150.0, 2.0), head, rot);
    let (ef, eb) = (
        analysis::energy(&front.right) + analysis::energy(&front.left),
        analysis::energy(&back.right) + analysis::energy(&back.left),
    );
    eprintln!("front/back (30° vs 150°) energy ratio {:.2} dB", 10.0 * libm::log10(ef / eb));
    assert!((itd_ms(&front) - itd_ms(&back)).abs() < 0.03);
    assert!(ef > eb * 1.1, "front {ef} vs back {eb}");
}

#[test]
fn free_field_energy_falls_as_inverse_square() {
    let scene = shoebox(40.0, 40.0, 4.0, 0.9);
    let r = renderer(&scene, omni(AcousticConfig::free_field(16_000)));
    let head = Vec3::new(20.0, 1.5, 20.0);
    let energy_at = |d: f32| {
        analysis::energy(&r.render_at(head + Vec3::new(0.3, 0.0, -d), head, Rotation::from_quarter_turns(0)).left)
    };
    for (a, b) in [(1.0, 2.0), (2.0, 4.0), (3.0, 9.0)] {
        let ratio = energy_at(a) / energy_at(b);
        let da = libm::sqrtf(a * a + 0.09);
        let db = libm::sqrtf(b * b + 0.09);
        let expected = f64::from(db * db / (da * da));
        eprintln!("energy ratio {a} m / {b} m: {ratio:.4} (1/r²: {expected:.4})");
        assert!((ratio / expected - 1.0).abs() < 0.02);
    }
    // A huge, absorbent room behaves the same with all effects on.
    let r = renderer(&scene, omni(AcousticConfig { air_absorption: false, ..Default::default() }));
    let e1 =
        analysis::energy(&r.render_at(head + Vec3::new(0.0, 0.0, -1.0), head, Rotation::from_quarter_turns(0)).left);
    let e2 =
        analysis::energy(&r.render_at(head + Vec3::new(0.0, 0.0, -2.0), head, Rotation::from_quarter_turns(0)).left);
    eprintln!("absorbent 40 m room, energy ratio 1 m / 2 m: {:.3}", e1 / e2);
    assert!((e1 / e2 - 4.0).abs() < 0.4);
}

#[test]
fn occlusion_and_door_paths() {
    let scene = golden_scene();
    let fs = 16_000;
    let config = omni(AcousticConfig { late_reverb: false, ..Default::default() });
    let r = renderer(&scene, config.clone());
    // Living room 0..5 × 0..4, bedroom 5..8 × 0..4, door in x = 5 at z ∈ [2.35, 3.25], 2.05 m high.
    let receiver = Vec3::new(6.5, 1.5, 1.0);
    let occluded = Vec3::new(4.2, 1.5, 1.0);
    let distance = (occluded - receiver).length();
    let visible = Vec3::new(6.5, 1.5, 1.0 + distance);
    let rot = Rotation::from_quarter_turns(0);
    let e_occluded = analysis::energy(&r.render_at(occluded, receiver, rot).left);
    let e_visible = analysis::energy(&r.render_at(visible, receiver, rot).left);
    eprintln!("occluded / visible energy at {distance:.2} m: {:.1} dB", 10.0 * libm::log10(e_occluded / e_visible));
    assert!(e_occluded < 0.3 * e_visible);

    // The door path: around the jamb at z = 2.35 (the opening's near edge), found here by a
    // brute-force search over the jamb line.
    let jamb = |y: f32| Vec3::new(5.0, y, 2.35);
    let door_length = (0..=2050)
        .map(|i| {
            let p = jamb(i as f32 * 0.001);
            (p - occluded).length() + (receiver - p).length()
        })
        .fold(f32::INFINITY, f32::min);
    let arrivals = r.arrivals(occluded, receiver);
    let door =
        arrivals.iter().find(|a| matches!(a.kind, ArrivalKind::DoorDiffraction { doors: 1 })).expect("door path");
    let wall = arrivals.iter().find(|a| matches!(a.kind, ArrivalKind::Transmission { .. })).expect("through-wall path");
    eprintln!(
        "door path {:.3} m (expected {door_length:.3}), through-wall {:.3} m; gains at 1 kHz door {:.2e}, wall {:.2e}",
        door.length_m, wall.length_m, door.band_gains[3], wall.band_gains[3]
    );
    assert!((samples(door.delay_s, fs) - samples(door_length / C, fs)).abs() <= 1);
    assert!(wall.delay_s < door.delay_s);
    let ratio_db: Vec<f32> = (0..6).map(|b| 20.0 * libm::log10f(wall.band_gains[b] / door.band_gains[b])).collect();
    eprintln!("through-wall vs door path per band (dB): {ratio_db:.1?}");
    for (b, &db) in ratio_db.iter().enumerate().skip(2) {
        assert!(db < -10.0, "band {b}: {db} dB");
    }
    assert!(ratio_db[5] < ratio_db[1], "the wall is low-pass relative to the door");
    // In the rendered RIR (no reverberation here), the sound around the through-wall arrival
    // time is much weaker than around the door arrival.
    let rir = r.render_at(occluded, receiver, rot);
    let window_energy = |delay_s: f32| {
        let i = samples(delay_s, fs) as usize;
        analysis::energy(&rir.left[i - 8..i + 8])
    };
    let (e_wall, e_door) = (window_energy(wall.delay_s), window_energy(door.delay_s));
    let db = 10.0 * libm::log10(e_wall / e_door);
    eprintln!("rendered energy around the through-wall arrival vs the door arrival: {db:.1} dB");
    assert!(db < -8.0);
}

#[test]
fn rirs_are_finite_bounded_and_deterministic() {
    let scene = golden_scene();
    let r = renderer(&scene, AcousticConfig::default());
    let source = Vec3::new(1.3, 1.2, 1.1);
    let mut nodes = 0;
    for (i, node) in scene.nav.nodes().iter().enumerate().step_by(7) {
        let id = sasavan_sim::NodeId(i as u32);
        let rirs = r.render_all_headings(source, id);
        let point = r.listening_point(source, id);
        for (h, rir) in rirs.iter().enumerate() {
            assert!(rir.left.iter().chain(&rir.right).all(|v| v.is_finite()));
            assert!(rir.len() > 1000 && rir.len() <= 16_000 && rir.left.len() == rir.right.len());
            let e = analysis::energy(&rir.left) + analysis::energy(&rir.right);
            assert!(e > 1e-6 && e < 200.0, "node {i} at {:?}: energy {e}", node.position);
            let single = r.render(source, id, Rotation::from_quarter_turns(h as u32));
            assert_eq!(&single, rir, "all-headings and single-heading renders agree bit for bit");
            let from_point = r.render_heading(&point, Rotation::from_quarter_turns(h as u32));
            assert_eq!(&from_point, rir, "a heading rendered from the node's listening point agrees bit for bit");
        }
        let again = r.render_all_headings(source, id);
        assert_eq!(rirs, again);
        nodes += 1;
    }
    assert!(nodes > 3);
    // The source on the listener's node stays finite.
    let head = r.receiver_position(sasavan_sim::NodeId(0)).unwrap();
    let rir = r.render_at(head, head, Rotation::from_quarter_turns(0));
    assert!(rir.left.iter().all(|v| v.is_finite()));
}

#[test]
fn golden_digest_is_stable() {
    let digest = golden_digest();
    eprintln!("golden digest {digest:#018x}");
    assert_eq!(digest, GOLDEN_DIGEST);
}

/// `golden_digest()` natively; wasm32 must produce the same value.
const GOLDEN_DIGEST: u64 = 0x78fb_bb29_2869_f20e;

#[test]
fn cache_renders_each_node_once() {
    let scene = golden_scene();
    let r = renderer(&scene, AcousticConfig::default());
    let mut cache = RirCache::new(8);
    let source = Vec3::new(2.0, 1.5, 2.0);
    let node = sasavan_sim::NodeId(3);
    let a = cache.get(&r, source, node, Rotation::from_quarter_turns(2)).clone();
    let _ = cache.get(&r, source, node, Rotation::from_quarter_turns(1));
    assert_eq!(cache.stats(), (1, 1));
    assert_eq!(a, r.render(source, node, Rotation::from_quarter_turns(2)));
    for i in 0..10 {
        let _ = cache.get(&r, source, sasavan_sim::NodeId(i), Rotation::from_quarter_turns(0));
    }
    assert_eq!(cache.len(), 8);
    let mut h = Fnv1a::default();
    a.digest_into(&mut h);
    assert_ne!(h.finish(), 0);
}

/// A 3 × 2 grid of 4 × 4 m rooms joined by doors, with some furniture (a small house).
#[allow(dead_code)]
fn grid_house() -> Scene {
    let mut walls = Vec::new();
    let (nx, nz, size) = (3, 2, 4.0f32);
    let wall = |from: [f32; 2], to: [f32; 2], material: &str, doors: &str| {
        format!(
            r#"{{"from": [{}, {}], "to": [{}, {}], "thickness_m": 0.12, "height_m": 2.7, "material": "{material}", "doors": [{doors}]}}"#,
            from[0], from[1], to[0], to[1]
        )
    };
    let door = r#"{"center_m": 2.0, "width_m": 0.9, "height_m": 2.05}"#;
    let (w, d) = (nx as f32 * size, nz as f32 * size);
    walls.push(wall([0.0, 0.0], [w, 0.0], "brick", ""));
    walls.push(wall([w, 0.0], [w, d], "brick", ""));
    walls.push(wall([w, d], [0.0, d], "brick", ""));
    walls.push(wall([0.0, d], [0.0, 0.0], "glass", ""));
    for i in 1..nx {
        for j in 0..nz {
            let x = i as f32 * size;
            walls.push(wall([x, j as f32 * size], [x, (j + 1) as f32 * size], "plaster", door));
        }
    }
    for i in 0..nx {
        let z = size;
        walls.push(wall([i as f32 * size, z], [(i + 1) as f32 * size, z], "plaster", if i == 1 { door } else { "" }));
    }
    let mut rooms = Vec::new();
    let floors = ["wood_floor", "carpet", "tile"];
    for i in 0..nx {
        for j in 0..nz {
            rooms.push(format!(
                r#"{{"name": "r{i}{j}", "kind": "other", "min": [{}, {}], "max": [{}, {}], "floor_material": "{}", "ceiling_material": "plaster"}}"#,
                i as f32 * size, j as f32 * size, (i + 1) as f32 * size, (j + 1) as f32 * size, floors[(i + j) % 3]
            ));
        }
    }
    let furniture = r#"[{"kind": "sofa", "min": [0.5, 0.5], "max": [2.5, 1.4], "height_m": 0.8, "material": "fabric"},
        {"kind": "table", "min": [5.0, 5.0], "max": [6.5, 6.0], "height_m": 0.75, "material": "wood"},
        {"kind": "bed", "min": [9.0, 1.0], "max": [11.0, 3.0], "height_m": 0.6, "material": "fabric"}]"#;
    let json = format!(
        r#"{{"format": "sasavan-scene/1", "name": "grid-house", "family": "test", "grid_m": 0.5, "ceiling_height_m": 2.7,
  "rooms": [{}], "walls": [{}], "furniture": {furniture}}}"#,
        rooms.join(","),
        walls.join(",")
    );
    Scene::from_json(json.as_bytes(), "grid-house").expect("valid grid house")
}

/// Timing of cold RIRs (one source → one node, four headings). Not a CI test (and native only):
/// run with
/// `cargo test -p sasavan-sim --test acoustics --release -- --ignored --nocapture bench`.
#[cfg(not(target_arch = "wasm32"))]
#[test]
#[ignore]
fn bench_cold_rir() {
    let only_fast = std::env::var("BENCH_FAST").is_ok();
    for (name, scene) in [("golden (2 rooms)", golden_scene()), ("grid house (6 rooms)", grid_house())] {
        for fs in [16_000, 44_100] {
            for order in [2, 3] {
                if only_fast && (fs != 16_000 || order != 2) {
                    continue;
                }
                let config = AcousticConfig { sample_rate_hz: fs, max_reflection_order: order, ..Default::default() };
                let t0 = std::time::Instant::now();
                let r = renderer(&scene, config);
                let build = t0.elapsed();
                let source = Vec3::new(1.3, 1.2, 1.1);
                let nodes: Vec<u32> = (0..scene.nav.len() as u32).step_by(3).collect();
                let t0 = std::time::Instant::now();
                let cpu0 = thread_cpu_ns();
                let mut samples = 0u64;
                let repeats = if only_fast { 20 } else { 3 };
                for &n in nodes.iter().cycle().take(nodes.len() * repeats) {
                    let rirs = r.render_all_headings(source, sasavan_sim::NodeId(n));
                    samples += u64::from(rirs[0].len());
                }
                let per = t0.elapsed().as_secs_f64() / (nodes.len() * repeats) as f64;
                let cpu_per = (thread_cpu_ns() - cpu0) as f64 * 1e-9 / (nodes.len() * repeats) as f64;
                eprintln!(
                    "{name}, {fs} Hz, order {order}: new {:.1} ms; cold RIR (4 headings) {:.3} ms on-CPU ({:.3} ms wall) over {} nodes, mean length {:.0} samples",
                    build.as_secs_f64() * 1e3,
                    cpu_per * 1e3,
                    per * 1e3,
                    nodes.len(),
                    samples as f64 / (nodes.len() * repeats) as f64
                );
            }
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
/// Time this thread has spent on a CPU (Linux schedstat), so timings survive a loaded machine.
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

#[cfg(target_arch = "wasm32")]
mod wasm_timing {
    use super::*;
    use wasm_bindgen::prelude::wasm_bindgen;

    #[wasm_bindgen]
    extern "C" {
        #[wasm_bindgen(js_namespace = Date)]
        fn now() -> f64;
    }

    /// Cold-RIR timing in wasm32 (Node): `… --target wasm32-unknown-unknown -- --include-ignored`.
    #[wasm_bindgen_test::wasm_bindgen_test]
    #[ignore]
    fn bench_cold_rir_wasm() {
        let scene = grid_house();
        let r = renderer(&scene, AcousticConfig::default());
        let source = Vec3::new(1.3, 1.2, 1.1);
        let nodes: Vec<u32> = (0..scene.nav.len() as u32).step_by(3).collect();
        let t0 = now();
        for _ in 0..5 {
            for &n in &nodes {
                let _ = r.render_all_headings(source, sasavan_sim::NodeId(n));
            }
        }
        let per_ms = (now() - t0) / (5 * nodes.len()) as f64;
        wasm_bindgen_test::console_log!("wasm32 grid house 16 kHz order 2: cold RIR (4 headings) {per_ms:.3} ms");
    }
}
