//! Pins the embedded procedural sound bank (categories, splits, clip shape, determinism, that the
//! categories are distinguishable) and the decoding of user sound files.

use std::collections::{BTreeMap, BTreeSet};

use sasavan_sim::audio::bank::{bank_digest, SoundBank, SoundFamily, SoundSplit, CLIP_PEAK};
use sasavan_sim::audio::decode::{category_from_path, decode_clip, resample, DecodeError, DecodeFailure};
use sasavan_sim::rng::Pcg32;

const SR: u32 = 16_000;

fn rms(x: &[f32]) -> f32 {
    (x.iter().map(|v| v * v).sum::<f32>() / x.len() as f32).sqrt()
}

// ---------------------------------------------------------------------------------------------
// Metadata and splits
// ---------------------------------------------------------------------------------------------

#[test]
fn bank_has_at_least_100_uniquely_named_categories_with_3_variants() {
    let bank = SoundBank::embedded();
    assert!(bank.len() >= 100, "{} categories", bank.len());
    assert!(bank.variants_per_category() >= 3);
    let names: BTreeSet<&str> = bank.categories().iter().map(|c| c.name).collect();
    assert_eq!(names.len(), bank.len() as usize, "duplicate names");
    for c in bank.categories() {
        assert!(
            c.name.chars().all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_'),
            "{} is not snake_case",
            c.name
        );
        assert_eq!(bank.find(c.name).map(|i| bank.categories()[i as usize].name), Some(c.name));
    }
    assert_eq!(bank.find("no_such_sound"), None);
}

#[test]
fn splits_follow_the_soundspaces_ratio_and_hold_out_whole_clusters() {
    let bank = SoundBank::embedded();
    let n = bank.len() as f32;
    let count = |s| bank.in_split(s).len() as f32;
    let (train, val, test) = (count(SoundSplit::Train), count(SoundSplit::Val), count(SoundSplit::Test));
    assert_eq!(train + val + test, n);
    if bank.len() == 102 {
        assert_eq!((train, val, test), (73.0, 11.0, 18.0));
    }
    // 73 / 11 / 18 of 102, within one category.
    assert!((train - n * 73.0 / 102.0).abs() <= 1.0);
    assert!((val - n * 11.0 / 102.0).abs() <= 1.0);
    assert!((test - n * 18.0 / 102.0).abs() <= 1.0);

    let mut cluster_split = BTreeMap::new();
    for c in bank.categories() {
        let prev = cluster_split.insert(c.cluster, c.split);
        assert!(prev.is_none() || prev == Some(c.split), "cluster {} straddles splits", c.cluster);
    }
    for family in SoundFamily::ALL {
        assert!(
            bank.categories().iter().any(|c| c.family == family && c.split == SoundSplit::Train),
            "family {} has no training category",
            family.as_str()
        );
    }
}

#[test]
fn train_class_ids_are_dense_over_the_training_split() {
    let bank = SoundBank::embedded();
    let train = bank.in_split(SoundSplit::Train);
    assert_eq!(bank.train_class_count() as usize, train.len());
    for (dense, &i) in train.iter().enumerate() {
        assert_eq!(bank.train_class_id(i), Some(dense as u32));
    }
    for i in bank.in_split(SoundSplit::Val).into_iter().chain(bank.in_split(SoundSplit::Test)) {
        assert_eq!(bank.train_class_id(i), None);
    }
    assert_eq!(bank.train_class_id(bank.len()), None);
}

#[test]
fn split_serialises_snake_case() {
    assert_eq!(serde_json::to_string(&SoundSplit::Val).unwrap(), "\"val\"");
    let s: SoundSplit = serde_json::from_str("\"test\"").unwrap();
    assert_eq!(s, SoundSplit::Test);
    let c = SoundBank::embedded().categories()[0];
    let json = serde_json::to_value(c).unwrap();
    assert_eq!(json["split"], "train");
    assert_eq!(json["family"], "instrument");
}

// ---------------------------------------------------------------------------------------------
// Clips
// ---------------------------------------------------------------------------------------------

#[test]
fn every_clip_is_one_second_finite_audible_and_within_peak() {
    let bank = SoundBank::embedded();
    for i in 0..bank.len() {
        let name = bank.categories()[i as usize].name;
        for v in 0..bank.variants_per_category() {
            let clip = bank.clip(i, v, SR);
            assert_eq!(clip.len(), SR as usize, "{name}/{v}");
            assert!(clip.iter().all(|x| x.is_finite()), "{name}/{v} not finite");
            let peak = clip.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            assert!(peak <= 1.0 && (peak - CLIP_PEAK).abs() < 1e-3, "{name}/{v} peak {peak}");
            assert!(rms(&clip) > 0.02, "{name}/{v} rms {}", rms(&clip));
            // Fades: the edges start and end near silence.
            assert!(clip[0].abs() < 1e-3 && clip[clip.len() - 1].abs() < 1e-3, "{name}/{v} edges");
        }
    }
}

#[test]
fn clips_at_44k1_have_44100_samples_and_the_same_spectral_balance() {
    let bank = SoundBank::embedded();
    let mut off = Vec::new();
    for i in 0..bank.len() {
        let name = bank.categories()[i as usize].name;
        let hi = bank.clip(i, 0, 44_100);
        assert_eq!(hi.len(), 44_100);
        assert!(hi.iter().all(|x| x.is_finite()) && rms(&hi) > 0.02, "{name}");
        let lo = bank.clip(i, 0, SR);
        let (c_hi, c_lo) = (features(&hi, 44_100).centroid_hz, features(&lo, SR).centroid_hz);
        println!("centroid {name}: {c_lo:.0} Hz at 16 kHz, {c_hi:.0} Hz at 44.1 kHz");
        if (c_hi / c_lo - 1.0).abs() > 0.25 {
            off.push(format!("{name}: {c_lo:.0} Hz at 16 kHz, {c_hi:.0} Hz at 44.1 kHz"));
        }
    }
    assert!(off.is_empty(), "spectral centroid depends on the rate: {off:#?}");
}

#[test]
fn clips_are_deterministic_and_variants_differ() {
    let bank = SoundBank::embedded();
    for i in 0..bank.len() {
        let name = bank.categories()[i as usize].name;
        let clips: Vec<Vec<f32>> = (0..bank.variants_per_category()).map(|v| bank.clip(i, v, SR)).collect();
        let again = bank.clip(i, 1, SR);
        assert!(clips[1].iter().zip(&again).all(|(a, b)| a.to_bits() == b.to_bits()), "{name} not deterministic");
        // Variant ids wrap around.
        let wrapped = bank.clip(i, 1 + bank.variants_per_category(), SR);
        assert!(clips[1].iter().zip(&wrapped).all(|(a, b)| a.to_bits() == b.to_bits()));
        for a in 0..clips.len() {
            for b in a + 1..clips.len() {
                let diff: Vec<f32> = clips[a].iter().zip(&clips[b]).map(|(x, y)| x - y).collect();
                assert!(rms(&diff) > 0.01 * rms(&clips[a]), "{name}: variants {a} and {b} are the same");
            }
        }
    }
}

/// Committed digests of [`bank_digest`]; the lead checks the same values under wasm32.
const GOLDEN_DIGEST_16K: u64 = 0xa770385afad820e0;
const GOLDEN_DIGEST_44K1: u64 = 0x4c6736e3769301c8;

#[test]
fn bank_digest_matches_golden() {
    let d16 = bank_digest(16_000);
    let d44 = bank_digest(44_100);
    assert_eq!(d16, bank_digest(16_000));
    assert_eq!((d16, d44), (GOLDEN_DIGEST_16K, GOLDEN_DIGEST_44K1), "got {d16:#018x}, {d44:#018x}");
}

#[cfg(not(target_arch = "wasm32"))]
#[test]
fn synthesis_is_fast_enough_for_the_browser() {
    let bank = SoundBank::embedded();
    for sr in [SR, 44_100] {
        // Best of three per category: the machine is shared, so single timings are noisy.
        let ms: Vec<f64> = (0..bank.len())
            .map(|i| {
                (0..3)
                    .map(|v| {
                        let t = std::time::Instant::now();
                        std::hint::black_box(bank.clip(i, v, sr));
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let mean = ms.iter().sum::<f64>() / ms.len() as f64;
        let (worst, idx) = ms.iter().zip(0..).fold((0.0, 0), |m, (&t, i)| if t > m.0 { (t, i) } else { m });
        println!(
            "synthesis at {sr} Hz: mean {mean:.2} ms per clip, slowest {} ({worst:.2} ms)",
            bank.categories()[idx].name
        );
        if sr == SR {
            // Generous bound (debug builds, shared CI cores); the release figure is printed above.
            assert!(mean < 50.0, "mean {mean} ms per clip");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Distinguishable categories
// ---------------------------------------------------------------------------------------------

struct Features {
    centroid_hz: f32,
    values: Vec<f32>,
}

fn fft(re: &mut [f32], im: &mut [f32]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * std::f32::consts::PI / len as f32;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (wr, wi) = ((ang * k as f32).cos(), (ang * k as f32).sin());
                let (a, b) = (start + k, start + k + len / 2);
                let (tr, ti) = (re[b] * wr - im[b] * wi, re[b] * wi + im[b] * wr);
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// A crude timbre/texture descriptor: spectral centroid, bandwidth, flatness and octave-band
/// balance from ~32 ms frames, zero-crossing rate, loudness modulation and its rate.
fn features(x: &[f32], sr: u32) -> Features {
    let n = (sr as usize / 16_000 * 512).next_power_of_two().max(512);
    let hop = n / 2;
    let bin_hz = sr as f32 / n as f32;
    let edges = [0.0, 250.0, 500.0, 1000.0, 2000.0, 4000.0, 8000.0];
    let mut power_sum = vec![0.0f32; n / 2];
    let (mut flat_sum, mut frames) = (0.0f32, 0.0f32);
    let mut start = 0;
    while start + n <= x.len() {
        let mut re: Vec<f32> = (0..n)
            .map(|k| x[start + k] * (0.5 - 0.5 * (2.0 * std::f32::consts::PI * k as f32 / n as f32).cos()))
            .collect();
        let mut im = vec![0.0; n];
        fft(&mut re, &mut im);
        let p: Vec<f32> = (0..n / 2).map(|k| re[k] * re[k] + im[k] * im[k] + 1e-12).collect();
        let total: f32 = p.iter().sum();
        if total > 1e-6 {
            let geo = (p.iter().map(|v| v.ln()).sum::<f32>() / p.len() as f32).exp();
            flat_sum += geo / (total / p.len() as f32);
            frames += 1.0;
        }
        for (s, v) in power_sum.iter_mut().zip(&p) {
            *s += v;
        }
        start += hop;
    }
    let total: f32 = power_sum.iter().sum();
    let centroid = power_sum.iter().enumerate().map(|(k, p)| k as f32 * bin_hz * p).sum::<f32>() / total;
    let spread = (power_sum.iter().enumerate().map(|(k, p)| (k as f32 * bin_hz - centroid).powi(2) * p).sum::<f32>()
        / total)
        .sqrt();
    let mut bands = vec![0.0f32; edges.len() - 1];
    for (k, p) in power_sum.iter().enumerate() {
        let f = k as f32 * bin_hz;
        if let Some(b) = (0..bands.len()).find(|&b| f >= edges[b] && f < edges[b + 1]) {
            bands[b] += p / total;
        }
    }
    let zcr = x.windows(2).filter(|w| (w[0] >= 0.0) != (w[1] >= 0.0)).count() as f32 / x.len() as f32;
    // Loudness envelope in 10 ms frames: its modulation depth and how often it crosses its mean.
    let env: Vec<f32> = x.chunks(sr as usize / 100).map(rms).collect();
    let mean = env.iter().sum::<f32>() / env.len() as f32;
    let depth = (env.iter().map(|e| (e - mean).powi(2)).sum::<f32>() / env.len() as f32).sqrt() / mean;
    let crossings = env.windows(2).filter(|w| (w[0] >= mean) != (w[1] >= mean)).count() as f32;
    let mut values = vec![
        centroid.max(1.0).ln(),
        spread.max(1.0).ln(),
        (flat_sum / frames.max(1.0)).max(1e-6).ln() / 4.0,
        (zcr * sr as f32).max(1.0).ln(),
        depth,
        (crossings + 1.0).ln(),
    ];
    values.extend(bands.iter().map(|b| 2.0 * b.sqrt()));
    Features { centroid_hz: centroid, values }
}

#[test]
fn categories_are_distinguishable_by_simple_features() {
    let bank = SoundBank::embedded();
    let feats: Vec<Vec<f32>> = (0..bank.len())
        .map(|i| {
            let per: Vec<Vec<f32>> = (0..3).map(|v| features(&bank.clip(i, v, SR), SR).values).collect();
            (0..per[0].len()).map(|k| per.iter().map(|f| f[k]).sum::<f32>() / 3.0).collect()
        })
        .collect();
    let mut closest = Vec::new();
    for a in 0..feats.len() {
        for b in a + 1..feats.len() {
            let d = feats[a].iter().zip(&feats[b]).map(|(x, y)| (x - y).powi(2)).sum::<f32>().sqrt();
            closest.push((d, bank.categories()[a].name, bank.categories()[b].name));
        }
    }
    closest.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (d, a, b) in closest.iter().take(10) {
        println!("closest: {d:.3} {a} ~ {b}");
    }
    let (d, a, b) = closest[0];
    assert!(d > MIN_FEATURE_DISTANCE, "{a} and {b} have near-identical features ({d:.3})");
}

const MIN_FEATURE_DISTANCE: f32 = 0.15;

// ---------------------------------------------------------------------------------------------
// Dumping for listening (not a test: `SASAVAN_SOUND_DUMP=/tmp/dir cargo test ... dump -- --ignored`)
// ---------------------------------------------------------------------------------------------

fn wav_bytes(samples: &[f32], sr: u32, channels: u16, bits: u16) -> Vec<u8> {
    let bytes_per = bits as u32 / 8;
    let data_len = samples.len() as u32 * bytes_per;
    let mut out = Vec::new();
    out.extend(b"RIFF");
    out.extend((36 + data_len).to_le_bytes());
    out.extend(b"WAVEfmt ");
    out.extend(16u32.to_le_bytes());
    out.extend(if bits == 32 { 3u16 } else { 1u16 }.to_le_bytes());
    out.extend(channels.to_le_bytes());
    out.extend(sr.to_le_bytes());
    out.extend((sr * channels as u32 * bytes_per).to_le_bytes());
    out.extend((channels * bits / 8).to_le_bytes());
    out.extend(bits.to_le_bytes());
    out.extend(b"data");
    out.extend(data_len.to_le_bytes());
    for &s in samples {
        match bits {
            16 => out.extend(((s.clamp(-1.0, 1.0) * 32767.0) as i16).to_le_bytes()),
            32 => out.extend(s.to_le_bytes()),
            _ => unreachable!(),
        }
    }
    out
}

#[test]
#[ignore]
fn dump() {
    let dir = std::env::var("SASAVAN_SOUND_DUMP").unwrap_or_else(|_| "/tmp/sasavan-sounds".into());
    std::fs::create_dir_all(&dir).unwrap();
    let bank = SoundBank::embedded();
    for i in 0..bank.len() {
        let c = bank.categories()[i as usize];
        for v in 0..2 {
            let clip = bank.clip(i, v, SR);
            std::fs::write(format!("{dir}/{:03}_{}_{v}.wav", i, c.name), wav_bytes(&clip, SR, 1, 16)).unwrap();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Decoding
// ---------------------------------------------------------------------------------------------

fn sine(f: f32, sr: u32, seconds: f32) -> Vec<f32> {
    (0..(sr as f32 * seconds) as usize)
        .map(|k| 0.5 * (2.0 * std::f32::consts::PI * f * k as f32 / sr as f32).sin())
        .collect()
}

#[test]
fn category_comes_from_the_subfolder_or_the_file_stem() {
    assert_eq!(category_from_path("telephone.wav"), "telephone");
    assert_eq!(category_from_path("1s_all/telephone.wav"), "telephone");
    assert_eq!(category_from_path("dog/bark_01.ogg"), "dog");
    assert_eq!(category_from_path("sounds/dog/bark_01.flac"), "dog");
    assert_eq!(category_from_path("sounds\\dog\\bark_01.flac"), "dog");
    assert_eq!(category_from_path("./fan.wav"), "fan");
    assert_eq!(category_from_path("a.b.wav"), "a.b");
}

#[test]
fn one_second_wav_at_the_target_rate_decodes_exactly() {
    let x = sine(440.0, SR, 1.0);
    let got = decode_clip(&wav_bytes(&x, SR, 1, 32), "tone.wav", SR).unwrap();
    assert_eq!(got.len(), SR as usize);
    assert!(got.iter().zip(&x).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn stereo_16_bit_44k1_is_downmixed_and_resampled() {
    let mono = sine(1000.0, 44_100, 1.0);
    let stereo: Vec<f32> = mono.iter().flat_map(|&s| [s, s]).collect();
    let got = decode_clip(&wav_bytes(&stereo, 44_100, 2, 16), "tone.wav", SR).unwrap();
    assert_eq!(got.len(), SR as usize);
    let want = sine(1000.0, SR, 1.0);
    let err: Vec<f32> = got.iter().zip(&want).skip(200).take(15_600).map(|(a, b)| a - b).collect();
    assert!(rms(&err) < 2e-3, "rms error {}", rms(&err));
}

#[test]
fn long_files_give_their_loudest_second_and_short_ones_repeat() {
    // 3 s: quiet, loud 1 kHz in [1.2, 2.2), quiet.
    let mut x = vec![0.0f32; 3 * SR as usize];
    for (k, v) in x.iter_mut().enumerate() {
        let t = k as f32 / SR as f32;
        let a = if (1.2..2.2).contains(&t) { 0.5 } else { 0.01 };
        *v = a * (2.0 * std::f32::consts::PI * 1000.0 * t).sin();
    }
    let got = decode_clip(&wav_bytes(&x, SR, 1, 32), "long.wav", SR).unwrap();
    assert_eq!(got.len(), SR as usize);
    assert!(rms(&got) > 0.3, "did not pick the loud second: rms {}", rms(&got));

    let short = sine(500.0, SR, 0.3);
    let got = decode_clip(&wav_bytes(&short, SR, 1, 32), "short.wav", SR).unwrap();
    assert_eq!(got.len(), SR as usize);
    assert!(rms(&got[(0.7 * SR as f32) as usize..]) > 0.2, "short clip was not repeated");
}

#[test]
fn corrupt_truncated_and_empty_files_are_errors_not_panics() {
    let good = wav_bytes(&sine(440.0, SR, 0.5), SR, 1, 16);
    assert!(matches!(decode_clip(&[], "empty.wav", SR), Err(DecodeError { .. })));
    let err = decode_clip(&good[..30], "cut.wav", SR).unwrap_err();
    assert!(err.to_string().contains("cut.wav"), "{err}");
    assert!(decode_clip(&good[..good.len() / 2], "half.wav", SR).is_err());
    let mut rng = Pcg32::new(5, 5);
    for len in [1usize, 4, 12, 44, 100, 1000, 10_000] {
        for _ in 0..20 {
            let junk: Vec<u8> = (0..len).map(|_| rng.next_u32() as u8).collect();
            assert!(decode_clip(&junk, "junk.ogg", SR).is_err());
            let mut bad = good.clone();
            for _ in 0..len.min(50) {
                let at = rng.below(bad.len() as u32) as usize;
                bad[at] = rng.next_u32() as u8;
            }
            // A corrupted WAV may still decode; it must simply not panic.
            let _ = decode_clip(&bad, "bad.wav", SR);
        }
    }
    for prefix in [b"RIFF".as_slice(), b"OggS", b"fLaC"] {
        for len in [4usize, 20, 60, 200] {
            let mut junk = prefix.to_vec();
            junk.extend((0..len).map(|_| rng.next_u32() as u8));
            assert!(decode_clip(&junk, "junk", SR).is_err());
        }
    }
}

/// A WAV file from its parts: `fmt ` fields, extra chunks before `data`, and sizes that may lie.
struct WavParts {
    tag: u16,
    channels: u16,
    rate: u32,
    block_align: u16,
    bits: u16,
    before_data: Vec<u8>,
    data: Vec<u8>,
    data_size: Option<u32>,
}

impl WavParts {
    fn mono16() -> Self {
        let data = (0..8_000u32).flat_map(|k| ((k % 100) as i16 * 100).to_le_bytes()).collect();
        WavParts {
            tag: 1,
            channels: 1,
            rate: SR,
            block_align: 2,
            bits: 16,
            before_data: Vec::new(),
            data,
            data_size: None,
        }
    }

    fn bytes(&self) -> Vec<u8> {
        let mut body = b"WAVEfmt ".to_vec();
        body.extend(16u32.to_le_bytes());
        body.extend(self.tag.to_le_bytes());
        body.extend(self.channels.to_le_bytes());
        body.extend(self.rate.to_le_bytes());
        body.extend((self.rate.wrapping_mul(u32::from(self.block_align))).to_le_bytes());
        body.extend(self.block_align.to_le_bytes());
        body.extend(self.bits.to_le_bytes());
        body.extend(&self.before_data);
        body.extend(b"data");
        body.extend(self.data_size.unwrap_or(self.data.len() as u32).to_le_bytes());
        body.extend(&self.data);
        let mut out = b"RIFF".to_vec();
        out.extend((body.len() as u32).to_le_bytes());
        out.extend(body);
        out
    }
}

#[test]
fn malformed_wav_headers_are_errors_not_panics() {
    let good = WavParts::mono16();
    assert!(decode_clip(&good.bytes(), "good.wav", SR).is_ok());
    let absurd_chunk = [b"junk".as_slice(), &0xFFFF_FFF0u32.to_le_bytes(), b"xx"].concat();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.wav", good.bytes()[..20].to_vec(), "fmt.size"),
        ("riff-only.wav", good.bytes()[..10].to_vec(), "RIFF"),
        ("zero-channels.wav", WavParts { channels: 0, ..WavParts::mono16() }.bytes(), "fmt.channels"),
        ("many-channels.wav", WavParts { channels: 65_535, ..WavParts::mono16() }.bytes(), "fmt.channels"),
        ("rate-0.wav", WavParts { rate: 0, ..WavParts::mono16() }.bytes(), "fmt.sample_rate"),
        ("rate-huge.wav", WavParts { rate: u32::MAX, ..WavParts::mono16() }.bytes(), "fmt.sample_rate"),
        ("bits-7.wav", WavParts { bits: 7, block_align: 1, ..WavParts::mono16() }.bytes(), "fmt.bits_per_sample"),
        ("bits-0.wav", WavParts { bits: 0, block_align: 0, ..WavParts::mono16() }.bytes(), "fmt.bits_per_sample"),
        ("float-16.wav", WavParts { tag: 3, ..WavParts::mono16() }.bytes(), "fmt.bits_per_sample"),
        ("align-0.wav", WavParts { block_align: 0, ..WavParts::mono16() }.bytes(), "fmt.block_align"),
        ("align-3.wav", WavParts { block_align: 3, ..WavParts::mono16() }.bytes(), "fmt.block_align"),
        ("absurd-chunk.wav", WavParts { before_data: absurd_chunk, ..WavParts::mono16() }.bytes(), "chunk.size"),
        ("data-past-end.wav", WavParts { data_size: Some(10_000_000), ..WavParts::mono16() }.bytes(), "data.size"),
        ("huge-length.wav", WavParts { data_size: Some(u32::MAX), ..WavParts::mono16() }.bytes(), "data.size"),
        // symphonia's probe scans past leading bytes for the marker, so a header behind them must
        // not slip past the checks (a fuzzed file: 4 zero bytes, then a sample rate of 0).
        (
            "leading-zeros.wav",
            [&[0u8; 4][..], &WavParts { rate: 0, ..WavParts::mono16() }.bytes()].concat(),
            "signature",
        ),
        ("leading-text.wav", [&b"hello"[..], &good.bytes()].concat(), "5 bytes come before the RIFF signature"),
        (
            "id3-then-zeros.wav",
            [&b"ID3\x04\x00\x00\x00\x00\x00\x02xx"[..], &[0u8; 3][..], &good.bytes()].concat(),
            "15 bytes",
        ),
        ("id3-too-long.wav", [&b"ID3\x04\x00\x00\x00\x00\x7f\x7f"[..], &good.bytes()].concat(), "ID3v2.size"),
    ];
    for (name, bytes, field) in cases {
        let err = decode_clip(&bytes, name, SR).expect_err(name);
        let text = err.to_string();
        assert!(text.contains(name) && text.contains(field), "{name}: {text}");
        assert!(matches!(err.reason, DecodeFailure::Header { .. }), "{name}: {text}");
    }
    // A declared length past the bound is refused from the header, before any decoding.
    let mut long = WavParts { rate: 1_000, ..WavParts::mono16() };
    long.data = vec![0; 2 * 1_000 * 601];
    let err = decode_clip(&long.bytes(), "long.wav", SR).expect_err("601 s");
    assert_eq!(err.reason, DecodeFailure::TooLong);
}

#[test]
fn malformed_flac_and_ogg_headers_name_the_field() {
    let mut flac = TONE_FLAC.to_vec();
    // STREAMINFO bytes 10..: sample rate (20 bits) = 0.
    flac[8 + 10] = 0;
    flac[8 + 11] = 0;
    flac[8 + 12] &= 0x0f;
    let err = decode_clip(&flac, "rate-0.flac", SR).expect_err("rate 0");
    assert!(err.to_string().contains("STREAMINFO.sample_rate"), "{err}");
    let mut flac = TONE_FLAC.to_vec();
    flac[8] = 0;
    flac[9] = 0;
    let err = decode_clip(&flac, "block-0.flac", SR).expect_err("block 0");
    assert!(err.to_string().contains("STREAMINFO.block_size"), "{err}");

    let body = 27 + usize::from(TONE_OGG[26]);
    assert_eq!(&TONE_OGG[body..body + 7], b"\x01vorbis");
    let mut ogg = TONE_OGG.to_vec();
    ogg[body + 11] = 0;
    let err = decode_clip(&ogg, "mono-0.ogg", SR).expect_err("0 channels");
    assert!(err.to_string().contains("vorbis.audio_channels"), "{err}");
    let mut ogg = TONE_OGG.to_vec();
    ogg[body + 12..body + 16].copy_from_slice(&0u32.to_le_bytes());
    let err = decode_clip(&ogg, "rate-0.ogg", SR).expect_err("rate 0");
    assert!(err.to_string().contains("vorbis.audio_sample_rate"), "{err}");
}

/// Every single-byte and 32-bit-field corruption of the first 64 bytes of a WAV, FLAC and Ogg
/// file, and random multi-byte ones, decodes or is an error; none panics.
#[test]
fn corrupted_sound_headers_never_panic() {
    let wav = WavParts::mono16().bytes();
    let mut rng = Pcg32::new(23, 1);
    for (seed, name) in [(wav.as_slice(), "x.wav"), (TONE_FLAC, "x.flac"), (TONE_OGG, "x.ogg")] {
        let head = seed.len().min(64);
        for at in 0..head {
            for value in [0u8, 1, 2, 7, 0x7f, 0x80, 0xfe, 0xff] {
                let mut bad = seed.to_vec();
                bad[at] = value;
                let _ = decode_clip(&bad, name, SR);
            }
            for value in [0u32, 1, 0x7fff_ffff, 0xffff_ffff] {
                let mut bad = seed.to_vec();
                let end = (at + 4).min(bad.len());
                bad[at..end].copy_from_slice(&value.to_le_bytes()[..end - at]);
                let _ = decode_clip(&bad, name, SR);
            }
        }
        for _ in 0..300 {
            let mut bad = seed.to_vec();
            for _ in 0..1 + rng.below(6) {
                let at = rng.below(head as u32) as usize;
                bad[at] = rng.next_u32() as u8;
            }
            let cut = bad.len() - rng.below(bad.len() as u32 / 2) as usize;
            let _ = decode_clip(&bad[..cut], name, SR);
        }
    }
}

#[test]
fn resampler_keeps_the_passband_and_removes_aliases() {
    for (from, to) in [(44_100, 16_000), (16_000, 44_100), (48_000, 16_000), (22_050, 16_000), (8_000, 16_000)] {
        let x = sine(1000.0, from, 1.0);
        let y = resample(&x, from, to);
        assert_eq!(y.len(), to as usize, "{from} -> {to}");
        let want = sine(1000.0, to, 1.0);
        let err: Vec<f32> = y.iter().zip(&want).skip(300).take(to as usize - 600).map(|(a, b)| a - b).collect();
        assert!(rms(&err) < 3e-3, "{from} -> {to}: rms error {}", rms(&err));
    }
    // 10 kHz is above the 8 kHz Nyquist of 16 kHz: it must vanish, not fold down to 6 kHz.
    let y = resample(&sine(10_000.0, 44_100, 1.0), 44_100, 16_000);
    assert!(rms(&y[300..15_700]) < 1e-3, "alias rms {}", rms(&y[300..15_700]));
    assert_eq!(resample(&[], 44_100, 16_000), Vec::<f32>::new());
    let same = sine(300.0, SR, 0.1);
    assert_eq!(resample(&same, SR, SR), same);
}

/// Dominant frequency from zero crossings.
fn crossing_hz(x: &[f32], sr: u32) -> f32 {
    let n = x.windows(2).filter(|w| w[0] < 0.0 && w[1] >= 0.0).count();
    n as f32 * sr as f32 / x.len() as f32
}

#[test]
fn flac_and_ogg_vorbis_decode() {
    for (bytes, name) in [(TONE_FLAC, "tone.flac"), (TONE_OGG, "tone.ogg")] {
        let clip = decode_clip(bytes, name, SR).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(clip.len(), SR as usize);
        let first = &clip[100..3100];
        assert!((crossing_hz(first, SR) - 440.0).abs() < 10.0, "{name}: {} Hz", crossing_hz(first, SR));
        assert!((rms(first) - 0.5 / 2f32.sqrt()).abs() < 0.03, "{name}: rms {}", rms(first));
        // 0.2 s repeats every 0.25 s.
        assert!(rms(&clip[4100..7100]) > 0.3, "{name} not repeated");
        // The same bytes without a helpful extension still decode (the content is probed).
        assert!(decode_clip(bytes, "no_extension", SR).is_ok());
        // Cut files must not panic; a cut FLAC (length known from its header) is an error.
        for cut in [bytes.len() / 2, bytes.len() - 10, 50, 8] {
            let r = decode_clip(&bytes[..cut], name, SR);
            if name.ends_with("flac") {
                assert!(r.is_err(), "{name} cut at {cut} decoded");
            }
        }
    }
}

#[test]
fn bad_target_rates_are_errors() {
    let good = wav_bytes(&sine(440.0, SR, 1.0), SR, 1, 16);
    assert!(decode_clip(&good, "a.wav", 0).is_err());
    assert!(decode_clip(&good, "a.wav", 10_000_000).is_err());
}

/// `t.flac`: made with `sox -n -r 8000 -c 1 -b 16 t.flac synth 0.2 sine 440 vol 0.5`
const TONE_FLAC: &[u8] = b"\
    \x66\x4c\x61\x43\x00\x00\x00\x22\x10\x00\x10\x00\x00\x02\xac\x00\x02\xac\x01\xf4\x00\xf0\x00\x00\x06\x40\x92\xd9\
    \x06\x75\xa3\xcd\x31\xfd\xa0\x21\x15\x18\x39\x40\x91\xa8\x84\x00\x00\x44\x20\x00\x00\x00\x72\x65\x66\x65\x72\x65\
    \x6e\x63\x65\x20\x6c\x69\x62\x46\x4c\x41\x43\x20\x31\x2e\x34\x2e\x32\x20\x32\x30\x32\x32\x31\x30\x32\x32\x01\x00\
    \x00\x00\x18\x00\x00\x00\x43\x6f\x6d\x6d\x65\x6e\x74\x3d\x50\x72\x6f\x63\x65\x73\x73\x65\x64\x20\x62\x79\x20\x53\
    \x6f\x58\xff\xf8\x74\x08\x00\x06\x3f\x56\x42\x02\x53\x15\x4f\xb5\x3c\x3e\x00\x0a\xc0\x00\x00\x0e\x00\x22\x87\x01\
    \xfc\x62\x14\x44\x03\x79\x88\xa2\x48\x73\x6e\x59\x54\xff\xdb\x3e\x2b\x33\xa1\xc1\x85\x1e\x74\xfa\xd4\x6c\x51\xb1\
    \x36\x94\xda\x93\xe8\x4f\x95\x26\x34\x58\xd1\xe3\x46\x86\x21\x41\x30\xa4\xd7\x69\x92\x49\x0a\x25\x8b\xd1\xad\x31\
    \x64\x45\x09\x44\xeb\x4e\x1a\x24\x85\x0a\x16\xb4\xe9\xa9\x14\x84\x45\xa5\x4c\x8c\xb9\x22\x44\x89\x44\xd0\xee\x65\
    \xa4\x44\x88\x94\x4d\x5e\xb9\x24\x24\x4a\x2a\xef\xe5\x16\x14\x28\x85\x57\x5d\x32\xc4\x88\x91\x16\xae\x9a\x30\xb4\
    \x49\x12\x45\x5f\x73\x49\x21\x12\x29\x0b\xa6\xbd\x31\x28\x48\x92\x5a\xb6\xba\x45\x11\x11\x25\x75\x35\x8a\x60\xb1\
    \x12\x28\x93\x11\xa7\x74\x91\x22\x85\x89\xad\x7d\x48\xa2\x45\x0a\x91\x8a\x7a\xe4\x8a\x11\x42\xe2\x35\xb2\xb2\xc8\
    \x49\x12\x59\x3b\xfc\x5a\x28\x48\x48\x65\x5d\xf2\xd1\x41\x61\x4a\x57\x73\x29\x30\x8b\x0a\x48\xbe\xaf\x45\x88\x52\
    \x22\x2b\x2e\x64\x69\x44\x89\x16\x16\xa9\xd7\x8b\x84\x48\x91\x2b\x5b\x56\x36\x24\x91\x22\x52\xee\xfb\x14\x48\xa2\
    \x11\x95\x32\x35\xa9\x11\x42\x50\xba\x17\xda\x64\x89\x0b\x0b\x2e\xb4\xe5\x64\x88\x51\x25\x91\x88\x35\x72\x28\x88\
    \xa2\x03\xe0\x9d\x90\x92\x10\x28\x4d\x08\xae\x64\x30\x30\x30\xf4\x4b\x40\xc2\x28\x91\x22\x31\x3b\xd7\x0b\x24\x2c\
    \x2c\xaa\xd9\x19\x32\x44\x88\x52\x17\xaf\xb8\x53\x0a\x41\x62\x4b\x13\xa7\x7a\x29\x10\xa1\x69\x57\xd5\x30\x91\x42\
    \x49\x48\xc5\x6e\x96\x49\x0a\x42\xd7\x75\xca\x48\x48\xa2\x89\x93\xd3\xa2\x58\x51\x0a\x14\x5e\xb7\x2b\x44\x90\x8a\
    \x25\x5d\x7a\x58\xa2\x44\x4a\x54\xd7\x65\x22\x02\x12\x13\x0b\x77\x21\x40\x32\x13\x38\xf4\x92\x12\x06\x04\xcd\xd1\
    \x8a\xd1\x42\x88\x59\x53\x4f\x26\x94\x16\x14\x4a\x54\xd7\x4c\x51\x24\x50\xaa\x80\x63\xe0\x61\x24\x24\x88\x57\xb3\
    \x08\x48\x61\x3b\x1d\x84\xc2\x18\x12\x07\xa9\x19\x49\x09\x00\xc2\x4e\xdb\x28\x18\x48\x43\x02\x25\xb7\x81\x88\x91\
    \x44\x4e\x51\xae\x91\x62\x28\xa2\x97\xa7\x4b\x14\x42\x48\xa5\x4e\xac\x65\x91\x21\x48\x95\x7f\xcb\x48\x91\x22\x4b\
    \x53\x27\xa6\x2c\x29\x14\x25\xe8\x5f\x74\x8a\x22\x29\x09\xaf\xb5\xc9\x21\x24\x50\xb9\x91\xa7\x45\x12\x28\x28\x52\
    \x5b\x5e\xad\x22\x22\x44\x5a\x46\x46\xba\x29\x0b\x0a\x2a\x27\x77\x92\xc8\x45\x09\x42\x64\xee\xe5\x12\x42\x89\x4a\
    \x9d\xae\x48\x90\xa1\x29\x6b\xeb\x1a\x48\x90\xa2\x8b\x5c\xf5\x32\x44\x90\x91\x31\x34\xc8\xd4\xc8\x94\x24\x92\xac\
    \x6c\xcb\x92\x24\x48\x8b\xab\xae\x4b\x21\x24\x49\x5a\xda\x79\x45\x11\x14\x21\xd6\x9f\x5a\xd1\x24\x24\x49\x2e\xbd\
    \x6a\x48\x58\x89\x4b\x5f\x76\x29\x08\xa1\x25\x24\xee\xd3\x12\x84\x85\xa2\xcb\x76\xb9\x24\x48\x8a\x2a\xbf\xa1\xb1\
    \x42\x42\x51\x4b\xad\x96\xb2\x24\x84\x94\x4e\x4e\xae\x11\x64\x26\x08\xc4\xc9\xa3\xc2\x83\x02\x0c\x18\x90\xa2\x40\
    \x95\x16\x64\x7a\x54\xeb\x57\xad\x66\xc5\x9b\x15\xea\x4b\x95\x06\x34\x89\xb7\x2f\xee\xf2\x84\xa2\xc4\xe2\xf8\x47\
    \x2b\x18\xce\x87\xd1\x50\x5f\x08\x81\xbc\x04\x80\xd5\x16";

/// `t1.ogg`: made with `sox -n -r 8000 -c 1 -C -1 t.ogg synth 0.2 sine 440 vol 0.5`
const TONE_OGG: &[u8] = b"\
    \x4f\x67\x67\x53\x00\x02\x00\x00\x00\x00\x00\x00\x00\x00\x1a\xcd\x14\x5c\x00\x00\x00\x00\xde\x99\x9f\x10\x01\x1e\
    \x01\x76\x6f\x72\x62\x69\x73\x00\x00\x00\x00\x01\x40\x1f\x00\x00\x00\x00\x00\x00\x40\x1f\x00\x00\x00\x00\x00\x00\
    \x99\x01\x4f\x67\x67\x53\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x1a\xcd\x14\x5c\x01\x00\x00\x00\xb9\x57\xd0\x24\
    \x0a\x60\xff\xff\xff\xff\xff\xff\xff\xff\x90\x03\x76\x6f\x72\x62\x69\x73\x34\x00\x00\x00\x58\x69\x70\x68\x2e\x4f\
    \x72\x67\x20\x6c\x69\x62\x56\x6f\x72\x62\x69\x73\x20\x49\x20\x32\x30\x32\x30\x30\x37\x30\x34\x20\x28\x52\x65\x64\
    \x75\x63\x69\x6e\x67\x20\x45\x6e\x76\x69\x72\x6f\x6e\x6d\x65\x6e\x74\x29\x01\x00\x00\x00\x18\x00\x00\x00\x43\x6f\
    \x6d\x6d\x65\x6e\x74\x3d\x50\x72\x6f\x63\x65\x73\x73\x65\x64\x20\x62\x79\x20\x53\x6f\x58\x01\x05\x76\x6f\x72\x62\
    \x69\x73\x0f\x42\x43\x56\x01\x00\x00\x01\x00\x0c\x52\x14\x21\x25\x19\x53\x4a\x63\x08\x95\x52\x52\x29\x05\x1d\x63\
    \x50\x5b\x47\x1d\x63\xd4\x39\x46\x21\x64\x10\x53\x88\x49\x19\xa5\x7b\x4f\x2a\x95\x58\x4a\xc8\x11\x52\x58\x29\x45\
    \x1d\x53\x4c\x53\x49\x95\x52\x96\x29\x45\x1d\x63\x14\x53\x48\x21\x53\xd6\x31\x65\xa1\x73\x14\x4b\x86\x49\x09\x25\
    \x6c\x4d\xae\x74\x16\x4b\xe8\x99\x63\x96\x31\x46\x1d\x63\xce\x5a\x4a\x9d\x63\xd6\x31\x45\x1d\x63\x52\x52\x49\xa1\
    \x73\x18\x3a\x66\x25\x64\x14\x3a\x46\xc5\xe8\x62\x7c\x30\x3a\x95\xa2\x42\x28\xbe\xc7\xde\x52\xe9\x2d\x85\x8a\x5b\
    \x8a\xbd\xd7\x1a\x53\xeb\x2d\x84\x18\x4b\x69\xc1\x08\x61\x73\xed\xb5\xd5\xdc\x4a\x6a\xc5\x18\x63\x8c\x31\xc6\xc5\
    \xe2\x53\x28\x82\xd0\x90\x55\x00\x00\x01\x00\x00\x40\x04\x01\x42\x43\x56\x01\x00\x0a\x00\x00\xc2\x50\x0c\x45\x51\
    \x80\xd0\x90\x55\x00\x40\x06\x00\x80\x00\x14\x45\x71\x14\xc7\x71\x1c\x47\x92\x24\xcb\x02\x42\x43\x56\x01\x00\x40\
    \x00\x00\x02\x00\x00\x28\x8e\xe1\x28\x92\x23\x49\x92\x64\x59\x96\x65\x59\x96\xa6\x79\x96\xa8\xb9\xaa\x2f\xfb\xae\
    \x2e\xeb\xae\xed\xea\xba\x0e\x84\x86\xac\x04\x00\x80\x00\x00\x18\x46\xa1\x75\x4c\x2a\x83\x10\x43\xca\x43\x84\x14\
    \x63\xd0\x33\xa3\x10\x43\x0c\x4c\xc6\x1c\x63\x4e\x34\xa4\x0c\x32\x88\x33\xc5\x90\x32\x88\x5b\x2c\x2e\xa8\x10\x04\
    \xa1\x21\x2b\x02\x80\x28\x00\x00\xc0\x18\xc4\x18\x62\x0c\x39\xe7\xa4\x64\x52\x22\xe7\x98\x94\x4e\x4a\x03\x9d\xa3\
    \xd4\x51\xca\x28\x95\x14\x4b\x8c\x19\xa5\x12\x5b\x89\x31\x82\xce\x51\xea\x28\x65\x94\x42\x8c\xa5\xc5\x8c\x52\x89\
    \xb1\xc4\x54\x00\x00\x40\x80\x03\x00\x40\x80\x85\x50\x68\xc8\x8a\x00\x20\x0a\x00\x80\x30\x06\x29\x85\x94\x42\x8c\
    \x29\xe6\x14\x73\x88\x31\xe5\x1c\x83\x0c\x31\xc6\x20\x64\xce\x29\xe8\x18\x93\x4e\x4a\xe5\x9c\x93\xce\x49\x89\x18\
    \x63\xce\x31\x07\x95\x73\x4e\x4a\xe7\xa4\x72\xd0\x49\xc9\xa4\x13\x00\x00\x10\xe0\x00\x00\x10\x60\x21\x14\x1a\xb2\
    \x22\x00\x88\x13\x00\x30\x48\x92\xa6\x59\x9a\x26\x8a\x96\xa6\x89\xa2\x67\x8a\xaa\xea\x89\xa2\xaa\x5a\x9e\x67\x9a\
    \x9e\x69\xaa\xaa\x67\x9a\xaa\x6a\xaa\xaa\xeb\x9a\xaa\xea\xca\x96\xe7\x99\xa6\x67\x9a\xaa\xea\x99\xa6\xaa\x8a\xa6\
    \xea\xba\xa6\xaa\xba\xae\xa7\xaa\xb6\x6c\xba\xaa\x2e\x9b\xae\x6a\xdb\xae\xec\xfa\xb6\x6b\xbb\xbe\xee\xa9\xaa\x6c\
    \x9b\xaa\x2b\xeb\xa6\xea\xca\xba\xea\xca\xb6\xee\xba\xb6\xed\x4b\x9e\xa7\xaa\xa2\xaa\xba\xae\x67\xaa\xae\xab\xba\
    \xae\x6e\xab\xae\x6b\xdb\x9a\x6a\xca\xae\xa9\xba\xb2\x6d\xba\xae\x2d\xbb\xb2\x6c\xeb\xae\x2c\xeb\xba\x66\xaa\xae\
    \x6c\xba\xaa\x2d\x9b\xae\x2c\xeb\xae\xec\xda\xb6\x2a\xcb\xba\x2f\xba\xae\x6e\xab\xb2\xac\xfb\xaa\x2c\xfb\xbe\x6c\
    \xeb\xba\xee\xda\xba\xf0\x8b\xae\x6b\xeb\xaa\x2c\xeb\xbe\x2a\xcb\xbe\x31\xdb\xb6\xf0\xcb\xba\x2e\x1c\x93\x27\xaa\
    \xaa\xa7\xaa\xae\xeb\x99\xaa\xeb\xaa\xae\x6b\xdb\xaa\xeb\xda\xba\xa6\x9a\xae\x6c\xba\xae\x2d\x9b\xaa\x2b\xdb\xaa\
    \x2c\xeb\xb6\x2b\xcb\xb6\xae\x99\xaa\x2c\x9b\xae\x2b\xdb\xa6\xeb\xca\xb2\x2a\xcb\xbe\xef\xca\xb2\x6e\x8b\xae\xeb\
    \xeb\xa6\x2c\xeb\xba\x2a\xcb\xc2\xee\xea\xba\x31\xcc\xb6\xad\xfb\xa2\xeb\xea\xba\x2a\xcb\xba\xaf\xca\xb2\xae\xbb\
    \xba\xee\xfb\xb2\x6e\x0b\xbb\xa6\xaa\xba\x6e\xca\xb2\xaf\x9b\xb2\xac\xfb\xb6\xae\x0b\xcb\xac\xdb\xba\x31\xba\xae\
    \xef\xab\xb2\x2d\xfc\xaa\x2c\x0b\xbf\xae\xfb\xc2\x32\xeb\x3e\x63\x74\x5d\x5f\x57\x6d\x59\x18\x56\xd9\xf6\x7d\xdd\
    \xf7\x95\x63\xd6\x75\x61\x59\x6d\x5b\xf9\x5d\x5b\x67\xbc\xbe\x6e\x0c\xbb\x6e\xfc\xca\xad\x0b\xcb\xb2\xda\xb6\xb1\
    \xcc\xba\xad\x2c\xaf\xaf\x1b\xc3\x2e\xec\x7c\x5b\xf8\x95\x9a\xaa\xda\xb6\xe9\xba\xba\x6e\xca\xb2\xaf\xcb\xba\x2e\
    \xb4\x75\xdd\x57\x46\xd7\xf5\x7d\xd5\xb6\x7d\x5f\x95\x65\xdf\xb7\x85\x5f\x69\x1b\xc3\xb0\x8c\xae\xab\xfb\xaa\x2c\
    \xeb\xc2\x6b\xcb\xca\x2f\xeb\xba\xb0\xec\xc2\x2f\x2c\xab\x6d\x2b\xbf\xab\xeb\xca\x30\xdb\xba\xb0\xdc\xbe\xb0\x2c\
    \xbf\xee\x0b\xcb\xaa\xdb\xbe\xef\xea\xba\xd2\xb5\x75\x65\xb9\x7d\x9f\xb1\x2b\xb7\xf1\x0b\x00\x00\x18\x70\x00\x00\
    \x08\x30\xa1\x0c\x14\x1a\xb2\x22\x00\x88\x13\x00\x40\x10\x72\x0e\x29\x06\xa1\x62\x0a\x42\x08\xa1\xa4\x10\x42\x2a\
    \x15\x63\x52\x32\xe6\xa4\x64\xce\x49\x29\xa5\x94\x14\x4a\x49\xad\x62\x4c\x4a\xe6\x9c\x94\xcc\x31\x29\xa1\x94\x96\
    \x4a\x29\xa9\x84\x52\x5a\x2a\xa5\xc4\x14\x4a\x69\x2d\xa5\xd6\x62\x4a\xa9\xc5\x50\x4a\x6b\xa5\xa4\xd6\x4a\x49\xad\
    \xa5\x94\x62\x4c\xad\xc5\x18\x31\x26\x25\x73\x4e\x4a\xe6\x9c\x94\x92\x52\x6b\x25\x95\xd6\x32\xe7\x28\x65\x0e\x4a\
    \xea\x20\xa4\x94\x4a\x2a\xad\xa4\xd4\x62\xe6\x9c\xa4\x0e\x3a\x2b\x1d\x84\xd4\x4a\x2a\x31\x95\x94\x62\x0b\xa9\xc4\
    \x56\x4a\x6a\xad\xa4\x14\x63\x2b\x31\xd5\xd4\x5a\x8e\x21\xa5\x18\x4b\x4a\xb1\x95\x94\x5a\x6d\x31\xd5\xd6\x5a\xab\
    \x35\x62\x4c\x4a\xe6\x9c\x94\xcc\x39\x2a\x25\xa5\xd6\x4a\x2a\xad\x65\xce\x49\xea\x20\xb4\xd4\x39\x28\xa9\xa4\xd4\
    \x62\x2a\x29\xc5\xca\x39\x49\x1d\x84\x94\x32\xc8\xa8\x94\x94\x5a\x2b\xa9\xc4\x12\x52\x89\xad\xb4\x14\x63\x29\xa9\
    \xc5\xd4\x62\xae\x29\xc5\x16\x43\x49\x2d\x96\x94\x5a\x2c\xa9\xc4\xd6\x62\x8c\xb5\xb5\x54\x53\x27\xa5\xc5\x92\x52\
    \x8c\x25\x95\x18\x5b\xac\xb9\xb6\xd6\x6a\x0c\xa5\xc4\x56\x4a\x8b\xb1\xa4\x94\x5b\x6b\x31\xd7\x16\x63\x8e\xa1\xa4\
    \x16\x4b\x2b\xb1\x95\x94\x5a\x6c\xb5\xe5\xd8\x5a\xcb\x35\xb5\x54\x63\x4a\xad\xd6\x16\x63\x8d\x31\xe5\x94\x6b\xad\
    \x3d\xa7\xd6\x62\x4d\x31\xd5\xda\x5a\xac\xb9\xd5\x96\x5b\xcc\xb5\xe7\x4e\x4a\x6b\xa5\x94\x16\x4b\x4a\x31\xb6\xd6\
    \x62\x8d\x31\xe6\x1c\x4a\x69\xad\xa4\x14\x5b\x29\x29\xc6\xd6\x5a\xad\xad\xc5\x5c\x43\x29\xb1\x95\xd2\x5a\x2c\xa9\
    \xc4\xd8\x62\xac\xb5\xc5\x56\x63\x6a\xad\xc6\x16\x5b\xad\xa5\xb5\x5a\x6b\xad\xbd\xc6\x56\x5b\x2e\xad\xd5\xdc\x62\
    \xac\x3d\xb5\x94\x6b\xac\xb5\xe6\x58\x53\x6d\x05\x00\x00\x0c\x38\x00\x00\x04\x98\x50\x06\x0a\x0d\x59\x09\x00\x44\
    \x01\x00\x00\xc6\x30\xc6\x18\x84\x46\x29\xc7\x9c\x93\xd2\x28\xe5\x9c\x73\x52\x2a\xe7\x20\x84\x90\x52\xe6\x1c\x84\
    \x10\x52\xca\x9c\x83\x50\x4a\x4b\x99\x73\x10\x4a\x49\x29\x94\x92\x52\x6a\xad\x85\x52\x52\x6a\xad\xb5\x02\x00\x00\
    \x0a\x1c\x00\x00\x02\x6c\xd0\x94\x58\x1c\xa0\xd0\x90\x95\x00\x40\x2a\x00\x80\xc1\x71\x34\x4d\x14\x55\xd5\x75\x7d\
    \x5f\xb1\x2c\x51\x54\x55\xd7\x95\x6d\xe3\x57\x2c\x4d\x14\x55\x55\x76\x6d\x5b\xf8\x35\x51\x54\x55\xd7\xb5\x6d\xdb\
    \x16\x7e\x4d\x14\x55\x55\x76\x65\xd9\xb6\x85\xa2\xaa\xba\xb2\x6d\xdb\xb2\x6e\x0b\xc3\xa8\xaa\xae\x6b\xdb\xb2\x6d\
    \xeb\xa8\xae\xab\xdb\xba\xad\xdb\xba\x2f\x54\x5d\x59\x96\x6d\x5b\xb7\x75\x1d\xd7\xb6\x75\xdd\xf6\x75\x5d\xf8\x19\
    \xb3\x6d\xeb\xb6\x6e\xeb\xbe\xf0\x23\x0c\x47\xdf\xf8\x21\xe4\xe3\xfb\x74\x42\x08\x00\x00\x4f\x70\x00\x00\x2a\xb0\
    \x61\x75\x84\x93\xa2\xb1\xc0\x42\x43\x56\x02\x00\x19\x00\x00\x80\x31\x4a\x19\x85\x18\x33\x48\x31\xa6\x18\x63\x4c\
    \x31\xc6\x98\x00\x00\x80\x01\x07\x00\x80\x00\x13\xca\x40\xa1\x21\x2b\x02\x80\x28\x00\x00\xc0\x39\xe7\x9c\x73\xce\
    \x39\xe7\x9c\x73\xce\x39\xe7\x9c\x73\xce\x39\xe7\x9c\x73\x8e\x31\xc6\x18\x63\x8c\x31\xc6\x18\x63\x8c\x31\xc6\x18\
    \x63\x8c\x31\xc6\x18\x63\x8c\x31\xc6\x18\x63\x8c\x31\xc6\x18\x63\x4c\x00\xc0\x4e\x84\x03\xc0\x4e\x84\x85\x50\x68\
    \xc8\x4a\x00\x20\x1c\x00\x00\x40\x08\x21\x29\x29\xa5\x94\x52\x4a\x11\x53\xce\x41\x49\x29\xa5\x94\x52\xaa\x14\x83\
    \x8c\x4a\x4a\x29\xa5\x94\x52\xa4\x14\x75\x94\x52\x4a\x29\xa5\x94\x22\xa5\xa0\xa4\x92\x52\x4a\x29\xa5\x94\x49\x49\
    \x29\xa5\x94\x52\x4a\x29\xa5\x8c\x3a\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\
    \x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\
    \xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x94\x52\x4a\x29\xa5\x54\x4a\x29\xa5\x94\x52\x4a\
    \x29\xa5\x94\x52\x4a\x29\xa5\x14\x00\x60\xf2\xe0\x00\x00\x95\x60\xe3\x0c\x2b\x49\x67\x85\xa3\xc1\x85\x86\xac\x04\
    \x00\x72\x03\x00\x00\x85\x18\x83\x10\x42\x69\xad\xa4\x54\x52\x4a\x25\x55\xce\x41\x28\x25\x94\x94\x4a\x4a\x29\x95\
    \x94\x52\xaa\x98\x83\x10\x4a\x2a\xa9\xa5\x92\x52\x4a\x29\xb5\xd2\x41\x28\xa1\x94\x50\x4a\x29\x25\x94\x52\x4a\x28\
    \x25\x84\x10\x4a\x09\xa1\x94\x54\x42\x2b\xa9\x84\x52\x4a\x07\xa1\x84\x12\x42\x29\xa1\x84\x54\x4a\x29\x25\x94\xce\
    \x41\x28\x21\x85\x0e\x42\x49\xa5\x94\xd4\x42\x48\x1d\x74\x54\x52\x29\x21\x95\x52\x4a\x29\x25\xa5\x94\x3a\x08\xa1\
    \x94\x92\x52\x4b\x2d\x95\x52\x5a\x4a\xa9\x74\x12\x52\x29\xa9\x95\xd4\x52\x6a\xa9\xb5\x92\x52\x09\xa1\xa4\x56\x4a\
    \x49\x25\xa5\xd2\x5a\x49\x25\xb5\x12\x4a\x49\x25\xa5\x94\x52\x4b\x29\x85\x54\x52\x49\x25\x84\x92\x52\x2a\x25\xb5\
    \x96\x5a\x4a\xa9\xb5\xd6\x52\x48\xa9\x95\x94\x52\x4a\xa9\xa5\xd4\x52\x4a\x25\xa5\x90\x4a\x4a\xa9\x94\x92\x52\x6a\
    \x25\x95\x94\x52\x6a\x21\x95\x94\x4a\x49\x29\xa4\xd4\x4a\x29\xa5\xa4\x54\x42\x49\xa9\xa5\x52\x5a\x4a\x2d\xb5\x94\
    \x4a\x49\xa9\xb4\x54\x52\x49\xa5\x94\x94\x4a\x49\x29\xa5\x52\x4a\x4b\x29\xa5\x12\x4a\x4a\xa9\xa5\x94\x5a\x49\x29\
    \x85\x92\x52\x4a\x29\x95\x92\x52\x4b\x25\xb5\x54\x4a\x0a\x25\xa5\x94\x52\x49\xa9\xb4\x94\x52\x4b\x29\x95\x92\x52\
    \x01\x00\x40\x07\x0e\x00\x00\x01\x46\x54\x5a\x88\x9d\x66\x5c\x79\x04\x8e\x28\x64\x98\x80\x02\x00\x00\x40\x00\x40\
    \x80\x09\x20\x30\x40\x50\x30\x0a\x41\x80\x30\x02\x01\x00\x00\x00\x00\xc0\x00\x00\x1f\x00\x00\x47\x01\x10\x11\xd1\
    \x9c\xc1\x01\x42\x82\xc2\x02\x43\x83\xc3\x03\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x4f\x67\x67\x53\x00\
    \x04\x40\x06\x00\x00\x00\x00\x00\x00\x1a\xcd\x14\x5c\x02\x00\x00\x00\x1e\xad\x0c\xd2\x08\x12\x0f\x0d\x10\x0f\x0f\
    \x12\x1d\xb2\x9e\x99\x91\x5b\x02\x00\x3d\x4b\x03\x00\x19\x59\x64\x64\xfc\xeb\x01\xba\x9f\x99\x73\xa7\x12\x00\xe8\
    \x96\x02\x00\x00\x4c\x23\x00\xba\x9f\x99\x6d\x55\x02\x00\x4a\x01\x00\x00\xa2\x05\xba\x9f\x99\x73\xa7\x12\x00\xe8\
    \x94\x02\x00\x00\xdc\xae\x7f\x00\xba\x9f\x99\x73\xa7\x12\x00\xac\x1f\xe5\x00\x00\xc0\xeb\x16\xba\x9f\x99\x73\xa7\
    \x12\x00\xac\xbf\x0f\x00\x00\xde\xf7\x02\xb6\x9a\x99\xf7\xaa\x04\x00\xeb\x47\x79\x00\x80\xa3\x2b\xc7\xfb\xde\x12\
    \x9a\xd4\x93\x20\x2f\x5f\x09\x00\xd6\x8b\xcb\x0a\x34\x40\xc8\xb9\x55\x55\x16\x4a\x5a\xa5\x55\x5a\xa5\x95\xab\x9c\
    \x71";

#[test]
fn the_resampler_gives_the_same_bits_with_and_without_its_polyphase_table() {
    // 65,535 Hz → 16 kHz has 3,200 phases: a long input builds the table, a short one (fewer
    // outputs than phases) computes each output's weights instead. Outputs whose kernel lies
    // inside the short input must agree to the bit.
    let x: Vec<f32> = (0..20_000).map(|i| libm::sinf(i as f32 * 0.37) + 0.3 * libm::sinf(i as f32 * 0.051)).collect();
    let long = resample(&x, 65_535, 16_000);
    let short = resample(&x[..1_000], 65_535, 16_000);
    assert!(long.len() > 3_200 && short.len() < 3_200);
    assert_eq!(
        short[..200].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        long[..200].iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}
