//! Pins the user sound folder loader: malformed files are reported by name and skipped, the
//! good files around them still load.

use sasavan_sound_pack::load_sound_folder;

fn wav(channels: u16, rate: u32, bits: u16, samples: usize) -> Vec<u8> {
    let align = channels * bits / 8;
    let data_len = (samples * usize::from(align)) as u32;
    let mut out = b"RIFF".to_vec();
    out.extend((36 + data_len).to_le_bytes());
    out.extend(b"WAVEfmt ");
    out.extend(16u32.to_le_bytes());
    out.extend(1u16.to_le_bytes());
    out.extend(channels.to_le_bytes());
    out.extend(rate.to_le_bytes());
    out.extend(rate.wrapping_mul(u32::from(align)).to_le_bytes());
    out.extend(align.to_le_bytes());
    out.extend(bits.to_le_bytes());
    out.extend(b"data");
    out.extend(data_len.to_le_bytes());
    out.extend((0..samples * usize::from(align)).map(|k| (k % 251) as u8));
    out
}

#[test]
fn malformed_files_in_a_sound_folder_are_reported_and_skipped() {
    let dir = std::env::temp_dir().join(format!("sasavan-sound-folder-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("dog")).expect("temp dir");
    let good = wav(1, 16_000, 16, 8_000);
    let files: [(&str, Vec<u8>); 7] = [
        ("dog/bark.wav", good.clone()),
        ("dog/rate-0.wav", wav(1, 0, 16, 8_000)),
        ("fan.wav", good.clone()),
        ("no-channels.wav", wav(0, 16_000, 16, 8_000)),
        ("truncated.wav", good[..30].to_vec()),
        ("bits-7.wav", wav(1, 16_000, 7, 8_000)),
        // A fuzzed file: 4 zero bytes before RIFF hid a sample rate of 0 from the header check, and
        // symphonia, which scans past them, panicked and took the whole folder down.
        ("zeros-first.wav", [&[0u8; 4][..], &wav(1, 0, 16, 8_000)].concat()),
    ];
    for (name, bytes) in &files {
        std::fs::write(dir.join(name), bytes).expect("write");
    }
    let (sounds, problems) = load_sound_folder(&dir, 16_000).expect("the folder loads");
    let _ = std::fs::remove_dir_all(&dir);
    let names: Vec<&str> = sounds.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["dog", "fan"]);
    assert_eq!(sounds[0].variants.len(), 1);
    assert_eq!(problems.len(), 5, "{problems:#?}");
    for (file, field) in [
        ("rate-0.wav", "fmt.sample_rate"),
        ("no-channels.wav", "fmt.channels"),
        ("truncated.wav", "fmt.size"),
        ("bits-7.wav", "fmt.bits_per_sample"),
        ("zeros-first.wav", "signature"),
    ] {
        assert!(problems.iter().any(|p| p.contains(file) && p.contains(field)), "{file}: {problems:#?}");
    }
}
