//! Sounds for the audio panel: the library listing, the dry clip, and the binaural waveform at a
//! pose through the same [`Hearing`] pipeline the env uses (without noise), so what the user
//! hears is what the agent's spectrogram is computed from.

use crate::sounds::Sounds;
use sasavan_sim::acoustics::AcousticRenderer;
use sasavan_sim::audio::hearing::Hearing;
use sasavan_sim::audio::library::{SoundLibrary, SoundOrigin, REAL_PREFIX};
use sasavan_sim::audio::noise::AudioNoise;
use sasavan_sim::audio::spectrogram::PadMode;
use sasavan_sim::rng::Pcg32;
use sasavan_sim::Pose;
use serde_json::json;

/// Every sound the page can offer: the library's entries (`loaded: true`), then the real
/// pack's categories not loaded yet (`loaded: false`). `origin` is `embedded`, `real` or
/// `user`; `split` the category's split in its own bank or pack. Whether a sound is heard or
/// unheard depends on the model (its card's training sounds), so the page decides that.
pub fn sounds_json(library: &SoundLibrary, unloaded: &[crate::pack::PackCategory]) -> String {
    let mut list: Vec<_> = library
        .entries()
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let (origin, source, licence) = match &e.origin {
                SoundOrigin::Embedded { .. } => ("embedded", "sasavan embedded bank (procedural)", "MIT OR Apache-2.0"),
                SoundOrigin::Recorded { source, licence, .. } => ("real", source.as_str(), licence.as_str()),
                SoundOrigin::Clips { .. } => ("user", "loaded by the user", ""),
            };
            json!({
                "name": e.name,
                "family": e.family,
                "split": e.split.name(),
                "origin": origin,
                "source": source,
                "licence": licence,
                "variants": library.variant_count(i as u32),
                "loaded": true,
            })
        })
        .collect();
    for c in unloaded {
        list.push(json!({
            "name": format!("{REAL_PREFIX}{}", c.name),
            "family": c.group,
            "split": c.split,
            "origin": "real",
            "source": c.source,
            "licence": c.licence,
            "variants": c.variants,
            "loaded": false,
        }));
    }
    serde_json::Value::Array(list).to_string()
}

fn find(sounds: &Sounds, library: &SoundLibrary, name: &str) -> Result<u32, String> {
    match library.find(name) {
        Some(id) => Ok(id),
        None => sounds.check(name).and(Err(format!("unknown sound \"{name}\""))),
    }
}

fn check_rate(sample_rate_hz: u32) -> Result<(), String> {
    if sample_rate_hz == 16_000 || sample_rate_hz == 44_100 {
        Ok(())
    } else {
        Err(format!("sample rate {sample_rate_hz} Hz is not supported (16000 or 44100)"))
    }
}

/// The dry clip of `name` from the library of `sounds`.
pub fn dry(sounds: &Sounds, name: &str, variant: u32, sample_rate_hz: u32) -> Result<Vec<f32>, String> {
    check_rate(sample_rate_hz)?;
    let library = sounds.library();
    let id = find(sounds, &library, name)?;
    library.clip(id, variant, sample_rate_hz).map(|c| c.to_vec()).ok_or_else(|| format!("sound \"{name}\" has no clip"))
}

/// `[left…, right…]` heard at `pose` from a source at `source`.
pub fn binaural(
    sounds: &Sounds,
    renderer: &AcousticRenderer,
    source: glam::Vec3,
    pose: Pose,
    name: &str,
    variant: u32,
    sample_rate_hz: u32,
) -> Result<Vec<f32>, String> {
    let clip = dry(sounds, name, variant, sample_rate_hz)?;
    let rir = renderer.render(source, pose.node, pose.rotation);
    let mut hearing = Hearing::new(PadMode::default());
    let mut rng = Pcg32::new(0, 0);
    let [mut left, right] = hearing.waveform(&clip, &rir, AudioNoise::None, &mut rng);
    left.extend_from_slice(&right);
    Ok(left)
}
