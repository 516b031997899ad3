//! Decoding of user sound files (WAV, OGG Vorbis, FLAC) into one-second mono clips.
//!
//! Works on bytes, never on the filesystem, so the browser can hand over files a user dropped and
//! the CLI can hand over files it read. The result follows SoundSpaces' one-second semantics:
//!
//! * channels are averaged to mono and resampled to the target rate with the windowed-sinc
//!   [`resample`] (Kaiser window, deterministic, `libm` only);
//! * a file of exactly one second is kept as is (SoundSpaces' `1s_all` clips);
//! * a longer file gives its **most energetic one-second window** (the earliest one on ties), so a
//!   recording with a silent lead-in still gives an audible source;
//! * a shorter file is **repeated**: copies start every `max(length, 0.25 s)` with 2 ms fades at
//!   their edges, so a footstep becomes a steady series of footsteps (the agent hears the source on
//!   every step) and a 10 ms click becomes a 4 Hz click train rather than a buzz.
//!
//! The amplitude is not normalised: like SoundSpaces, a quiet file stays quiet.

use std::io::Cursor;

use symphonia::core::audio::SampleBuffer;
use symphonia::core::codecs::{DecoderOptions, CODEC_TYPE_NULL};
use symphonia::core::errors::Error as SymphoniaError;
use symphonia::core::formats::FormatOptions;
use symphonia::core::io::MediaSourceStream;
use symphonia::core::meta::MetadataOptions;
use symphonia::core::probe::Hint;

/// Files longer than this are refused (a compressed file can expand enormously).
pub const MAX_FILE_SECONDS: u32 = 600;
/// Most decoded frames a file may give, whatever its rate: 600 s at 48 kHz, so that a 384 kHz
/// file cannot take 0.9 GB of samples (128 MiB of `f32` at most).
pub const MAX_DECODED_FRAMES: u64 = 600 * 48_000;
/// Largest sound file accepted, bytes (10 minutes of 48 kHz stereo 32-bit float is 230 MB).
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// Most channels a file may have (the container formats' own limit is 32 or fewer).
pub const MAX_CHANNELS: u16 = 32;
/// Sample rates accepted for files and targets.
pub const SAMPLE_RATE_RANGE_HZ: core::ops::RangeInclusive<u32> = 1_000..=384_000;
/// Copies of a short file start at least this far apart.
const MIN_REPEAT_PERIOD_S: f64 = 0.25;
/// Fade at the edges of each copy of a repeated short file.
const REPEAT_FADE_S: f64 = 0.002;

/// A sound file that could not be turned into a clip.
#[derive(Debug, thiserror::Error)]
#[error("cannot decode sound file {file}: {reason}")]
pub struct DecodeError {
    pub file: String,
    pub reason: DecodeFailure,
}

/// Why a sound file could not be decoded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeFailure {
    #[error("the file is empty")]
    Empty,
    #[error("not a supported audio file (WAV, OGG Vorbis, FLAC): {0}")]
    Format(String),
    #[error("the file is {0} bytes; at most {MAX_FILE_BYTES} are accepted")]
    FileTooLarge(u64),
    #[error("malformed header: {field}: {reason}")]
    Header { field: &'static str, reason: String },
    #[error("it has no audio track")]
    NoTrack,
    #[error("unsupported codec: {0}")]
    Codec(String),
    #[error("unsupported sample rate {0:?} Hz")]
    SampleRate(Option<u32>),
    #[error("corrupt audio data: {0}")]
    Corrupt(String),
    #[error("truncated: {expected} frames announced, {got} decoded")]
    Truncated { expected: u64, got: u64 },
    #[error("it holds no audio samples")]
    NoSamples,
    #[error("longer than {MAX_FILE_SECONDS} s (or {MAX_DECODED_FRAMES} frames)")]
    TooLong,
    #[error("unsupported target sample rate {0} Hz")]
    TargetRate(u32),
}

/// The category of a file in a user's sound folder, from its path relative to that folder: the
/// name of the folder holding it (`dog/bark_01.ogg` → `dog`), or its file stem when it lies at the
/// top (`telephone.wav` → `telephone`) or in a SoundSpaces-style flat pool folder such as `1s_all`
/// (`1s_all/telephone.wav` → `telephone`), where every file is its own category. Accepts `/` and
/// `\` separators.
pub fn category_from_path(relative_path: &str) -> String {
    let parts: Vec<&str> = relative_path.split(['/', '\\']).filter(|p| !p.is_empty() && *p != ".").collect();
    let Some((file, folders)) = parts.split_last() else {
        return String::new();
    };
    match folders.last() {
        Some(folder) if !is_flat_pool(folder) => (*folder).to_string(),
        _ => file_stem(file).to_string(),
    }
}

/// `1s_all`, `2s_all`, …: SoundSpaces' folders of one file per sound.
fn is_flat_pool(folder: &str) -> bool {
    folder.strip_suffix("s_all").is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

fn file_stem(file: &str) -> &str {
    match file.rfind('.') {
        Some(0) | None => file,
        Some(i) => &file[..i],
    }
}

/// Decodes `bytes` (the content of `file_name`, whose extension is a format hint) into exactly
/// `target_hz` mono samples, one second, following the rules in the module docs.
pub fn decode_clip(bytes: &[u8], file_name: &str, target_hz: u32) -> Result<Vec<f32>, DecodeError> {
    let fail = |reason| DecodeError { file: file_name.to_string(), reason };
    if !SAMPLE_RATE_RANGE_HZ.contains(&target_hz) {
        return Err(fail(DecodeFailure::TargetRate(target_hz)));
    }
    let (mono, from_hz) = decode_mono(bytes, file_name).map_err(fail)?;
    Ok(one_second(&mono, from_hz, target_hz))
}

/// Decodes to mono (channels averaged) at the file's own rate, returned with it. Used by the
/// real pack's fetch step, which joins short files before cutting.
pub fn decode_mono(bytes: &[u8], file_name: &str) -> Result<(Vec<f32>, u32), DecodeFailure> {
    if bytes.is_empty() {
        return Err(DecodeFailure::Empty);
    }
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(DecodeFailure::FileTooLarge(bytes.len() as u64));
    }
    header::check(bytes)?;
    let source = MediaSourceStream::new(Box::new(Cursor::new(bytes.to_vec())), Default::default());
    let mut hint = Hint::new();
    if let Some((_, ext)) = file_name.rsplit_once('.') {
        hint.with_extension(&ext.to_ascii_lowercase());
    }
    let probed = symphonia::default::get_probe()
        .format(&hint, source, &FormatOptions::default(), &MetadataOptions::default())
        .map_err(|e| DecodeFailure::Format(e.to_string()))?;
    let mut format = probed.format;
    let track =
        format.tracks().iter().find(|t| t.codec_params.codec != CODEC_TYPE_NULL).ok_or(DecodeFailure::NoTrack)?;
    let track_id = track.id;
    let params = track.codec_params.clone();
    let rate = params
        .sample_rate
        .filter(|r| SAMPLE_RATE_RANGE_HZ.contains(r))
        .ok_or(DecodeFailure::SampleRate(params.sample_rate))?;
    let max_frames = (u64::from(MAX_FILE_SECONDS) * u64::from(rate)).min(MAX_DECODED_FRAMES);
    let mut decoder = symphonia::default::get_codecs()
        .make(&params, &DecoderOptions::default())
        .map_err(|e| DecodeFailure::Codec(e.to_string()))?;
    let mut mono: Vec<f32> = Vec::new();
    let mut interleaved: Option<SampleBuffer<f32>> = None;
    loop {
        let packet = match format.next_packet() {
            Ok(p) => p,
            Err(SymphoniaError::IoError(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => break,
            Err(e) => return Err(DecodeFailure::Corrupt(e.to_string())),
        };
        if packet.track_id() != track_id {
            continue;
        }
        let decoded = decoder.decode(&packet).map_err(|e| DecodeFailure::Corrupt(e.to_string()))?;
        let spec = *decoded.spec();
        let channels = spec.channels.count();
        if channels == 0 {
            return Err(DecodeFailure::Corrupt("no channels".into()));
        }
        let capacity = decoded.capacity() as u64;
        let buf = match &mut interleaved {
            Some(b) if b.capacity() as u64 >= capacity * channels as u64 => b,
            slot => slot.insert(SampleBuffer::new(capacity, spec)),
        };
        buf.copy_interleaved_ref(decoded);
        let scale = 1.0 / channels as f32;
        mono.extend(buf.samples().chunks_exact(channels).map(|frame| frame.iter().sum::<f32>() * scale));
        if mono.len() as u64 > max_frames {
            return Err(DecodeFailure::TooLong);
        }
    }
    if let Some(expected) = params.n_frames {
        if (mono.len() as u64) < expected {
            return Err(DecodeFailure::Truncated { expected, got: mono.len() as u64 });
        }
    }
    if mono.is_empty() {
        return Err(DecodeFailure::NoSamples);
    }
    if mono.iter().any(|s| !s.is_finite()) {
        return Err(DecodeFailure::Corrupt("non-finite samples".into()));
    }
    Ok((mono, rate))
}

/// Header checks run before symphonia sees the bytes: it panics on some malformed headers (a WAV
/// sample rate of 0 divides by zero in its time base), and a panic in wasm aborts the page. Each
/// failure names the header field.
mod header {
    use super::{DecodeFailure, MAX_CHANNELS, MAX_DECODED_FRAMES, MAX_FILE_SECONDS, SAMPLE_RATE_RANGE_HZ};

    fn bad(field: &'static str, reason: impl Into<String>) -> DecodeFailure {
        DecodeFailure::Header { field, reason: reason.into() }
    }

    fn u16_le(b: &[u8], at: usize) -> u16 {
        u16::from_le_bytes([b[at], b[at + 1]])
    }

    fn u32_le(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    }

    fn rate(field: &'static str, hz: u32) -> Result<(), DecodeFailure> {
        if SAMPLE_RATE_RANGE_HZ.contains(&hz) {
            Ok(())
        } else {
            Err(bad(field, format!("{hz} Hz is outside {SAMPLE_RATE_RANGE_HZ:?}")))
        }
    }

    fn length(frames: u64, hz: u32) -> Result<(), DecodeFailure> {
        if frames > MAX_DECODED_FRAMES || frames > u64::from(MAX_FILE_SECONDS) * u64::from(hz) {
            return Err(DecodeFailure::TooLong);
        }
        Ok(())
    }

    /// The start-of-stream markers symphonia's probe looks for with our features (WAV, FLAC,
    /// Ogg, and ID3v2 tags, which it reads past), with the names the errors use.
    const SIGNATURES: [(&[u8], &str); 4] = [(b"RIFF", "RIFF"), (b"fLaC", "fLaC"), (b"OggS", "OggS"), (b"ID3", "ID3v2")];

    /// At most this many ID3v2 tags are skipped before the container (the probe chains them).
    const MAX_ID3_TAGS: usize = 8;

    /// Checks the header of a WAV, FLAC or Ogg Vorbis file; bytes with no known marker at all are
    /// left to the probe, which reports them unsupported.
    ///
    /// The probe does not need the container to start the file: it scans up to 1 MiB for the first
    /// marker. So a file that starts with anything else but holds a marker later is refused here,
    /// or its header would reach symphonia unchecked (a fuzzed WAV with 4 zero bytes before
    /// `RIFF` and a sample rate of 0 panicked in its time base).
    pub(super) fn check(file: &[u8]) -> Result<(), DecodeFailure> {
        let mut b = file;
        for _ in 0..MAX_ID3_TAGS {
            if !b.starts_with(b"ID3") {
                break;
            }
            b = &b[id3v2_len(b)?..];
        }
        if b.starts_with(b"RIFF") {
            wav(b)
        } else if b.starts_with(b"fLaC") {
            flac(b)
        } else if b.starts_with(b"OggS") {
            ogg(b)
        } else if let Some((at, name)) = first_signature(b) {
            let at = at + (file.len() - b.len());
            Err(bad("signature", format!("{at} bytes come before the {name} signature; a sound file starts with it")))
        } else {
            Ok(())
        }
    }

    /// The earliest offset at which a probe marker starts, with its name.
    fn first_signature(b: &[u8]) -> Option<(usize, &'static str)> {
        (0..b.len())
            .find_map(|at| SIGNATURES.iter().find(|(sig, _)| b[at..].starts_with(sig)).map(|&(_, name)| (at, name)))
    }

    /// The length of the ID3v2 tag that starts `b`: a 10-byte header, its synchsafe size and, when
    /// flagged, a 10-byte footer.
    fn id3v2_len(b: &[u8]) -> Result<usize, DecodeFailure> {
        if b.len() < 10 {
            return Err(bad("ID3v2", "the file ends inside an ID3v2 tag header"));
        }
        let size = &b[6..10];
        if size.iter().any(|byte| byte & 0x80 != 0) {
            return Err(bad("ID3v2.size", "not a synchsafe integer"));
        }
        let body = size.iter().fold(0usize, |acc, &byte| (acc << 7) | usize::from(byte));
        let footer = if b[5] & 0x10 != 0 { 10 } else { 0 };
        let len = 10 + body + footer;
        if len > b.len() {
            return Err(bad("ID3v2.size", format!("{len} bytes declared, {} follow", b.len())));
        }
        Ok(len)
    }

    /// RIFF/WAVE: every chunk inside the file, one valid `fmt ` before `data`.
    fn wav(b: &[u8]) -> Result<(), DecodeFailure> {
        if b.len() < 12 {
            return Err(bad("RIFF", format!("the file is {} bytes, shorter than a RIFF header (12)", b.len())));
        }
        if &b[8..12] != b"WAVE" {
            return Err(bad("RIFF.form", "not WAVE"));
        }
        let mut at = 12usize;
        let mut block_align = None;
        let mut rate_hz = 0;
        while at < b.len() {
            if b.len() - at < 8 {
                return Err(bad(
                    "chunk",
                    format!("{} stray bytes at offset {at}, too few for a chunk header", b.len() - at),
                ));
            }
            let id = &b[at..at + 4];
            let size = u64::from(u32_le(b, at + 4));
            let body = at + 8;
            let left = (b.len() - body) as u64;
            match id {
                b"fmt " => {
                    if size > left {
                        return Err(bad("fmt.size", format!("{size} bytes declared, {left} follow")));
                    }
                    let (align, hz) = wav_fmt(&b[body..body + size as usize])?;
                    block_align = Some(align);
                    rate_hz = hz;
                }
                b"data" => {
                    let Some(align) = block_align else {
                        return Err(bad("data", "comes before the fmt chunk"));
                    };
                    if size > left {
                        return Err(bad("data.size", format!("{size} bytes declared, {left} follow")));
                    }
                    return length(size / u64::from(align), rate_hz);
                }
                _ if size > left => {
                    let name = String::from_utf8_lossy(id).into_owned();
                    return Err(bad("chunk.size", format!("chunk \"{name}\" declares {size} bytes, {left} follow")));
                }
                _ => {}
            }
            // Chunks are padded to an even length.
            at = body.saturating_add(size as usize + (size as usize & 1));
        }
        Err(bad("data", "no data chunk"))
    }

    /// The `fmt ` chunk: returns the block alignment and the sample rate.
    fn wav_fmt(f: &[u8]) -> Result<(u16, u32), DecodeFailure> {
        if f.len() < 16 {
            return Err(bad("fmt.size", format!("{} bytes, at least 16 needed", f.len())));
        }
        let mut tag = u16_le(f, 0);
        let channels = u16_le(f, 2);
        let hz = u32_le(f, 4);
        let align = u16_le(f, 12);
        let bits = u16_le(f, 14);
        if channels == 0 || channels > MAX_CHANNELS {
            return Err(bad("fmt.channels", format!("{channels}, expected 1 to {MAX_CHANNELS}")));
        }
        rate("fmt.sample_rate", hz)?;
        if tag == 0xFFFE {
            // WAVE_FORMAT_EXTENSIBLE: the coded bits here, the valid bits and real tag after.
            if f.len() < 40 {
                return Err(bad("fmt.size", format!("{} bytes, an extensible fmt chunk needs 40", f.len())));
            }
            let valid = u16_le(f, 18);
            if valid == 0 || valid > bits {
                return Err(bad("fmt.valid_bits_per_sample", format!("{valid} with {bits} bits per sample")));
            }
            tag = u16_le(f, 24);
        }
        let ok = match tag {
            1 => matches!(bits, 8 | 16 | 24 | 32),
            3 => matches!(bits, 32 | 64),
            6 | 7 => bits == 8,
            _ => return Err(DecodeFailure::Codec(format!("WAV format tag {tag:#06x}"))),
        };
        if !ok {
            return Err(bad("fmt.bits_per_sample", format!("{bits} is not valid for format tag {tag}")));
        }
        let want = u32::from(channels) * u32::from(bits / 8);
        if u32::from(align) != want {
            return Err(bad("fmt.block_align", format!("{align}, but {channels} channels of {bits} bits need {want}")));
        }
        Ok((align, hz))
    }

    /// FLAC: the STREAMINFO block that must come first.
    fn flac(b: &[u8]) -> Result<(), DecodeFailure> {
        if b.len() < 8 + 34 {
            return Err(bad("STREAMINFO", "the file ends before its stream info"));
        }
        if b[4] & 0x7f != 0 || u32::from_be_bytes([0, b[5], b[6], b[7]]) != 34 {
            return Err(bad("STREAMINFO", "the first metadata block is not a 34-byte stream info"));
        }
        let s = &b[8..42];
        let (min_block, max_block) = (u16::from_be_bytes([s[0], s[1]]), u16::from_be_bytes([s[2], s[3]]));
        if min_block < 16 || max_block < min_block {
            return Err(bad(
                "STREAMINFO.block_size",
                format!("{min_block}..{max_block} samples, expected 16 ≤ min ≤ max"),
            ));
        }
        let packed = u64::from_be_bytes([s[10], s[11], s[12], s[13], s[14], s[15], s[16], s[17]]);
        let hz = (packed >> 44) as u32;
        let bits = ((packed >> 36) & 0x1f) as u32 + 1;
        let frames = packed & 0xf_ffff_ffff;
        rate("STREAMINFO.sample_rate", hz)?;
        if bits < 4 {
            return Err(bad("STREAMINFO.bits_per_sample", format!("{bits}, expected 4 to 32")));
        }
        length(frames, hz)
    }

    /// Ogg: the first page must carry a whole Vorbis identification header.
    fn ogg(b: &[u8]) -> Result<(), DecodeFailure> {
        if b.len() < 27 {
            return Err(bad("page", "the file ends inside the first page header"));
        }
        let segments = usize::from(b[26]);
        let body = 27 + segments;
        if b.len() < body {
            return Err(bad("page.segments", "the file ends inside the first segment table"));
        }
        let packet = &b[body..];
        if !packet.starts_with(b"\x01vorbis") {
            // Not Vorbis: the probe reports what it is.
            return Ok(());
        }
        if packet.len() < 30 {
            return Err(bad("vorbis.identification", "the file ends inside the identification header"));
        }
        let channels = packet[11];
        let hz = u32_le(packet, 12);
        if channels == 0 || u16::from(channels) > MAX_CHANNELS {
            return Err(bad("vorbis.audio_channels", format!("{channels}, expected 1 to {MAX_CHANNELS}")));
        }
        rate("vorbis.audio_sample_rate", hz)
    }
}

/// Exactly one second at `to_hz` from `mono` at `from_hz` (rates already validated), by the
/// rules in the module docs.
pub fn one_second(mono: &[f32], from_hz: u32, to_hz: u32) -> Vec<f32> {
    let window = from_hz as usize;
    let out_len = to_hz as usize;
    if mono.len() >= window {
        // The earliest window of maximal energy (running sum in f64, exact enough and portable).
        let energy = |x: f32| f64::from(x) * f64::from(x);
        let mut sum: f64 = mono[..window].iter().map(|&x| energy(x)).sum();
        let (mut best, mut best_start) = (sum, 0usize);
        for start in 1..=mono.len() - window {
            sum += energy(mono[start + window - 1]) - energy(mono[start - 1]);
            if sum > best * (1.0 + 1e-9) {
                best = sum;
                best_start = start;
            }
        }
        if from_hz == to_hz {
            return mono[best_start..best_start + window].to_vec();
        }
        let r = Ratio::new(from_hz, to_hz);
        let first_out = (best_start as u64 * r.to / r.from) as usize;
        return Resampler::new(from_hz, to_hz, out_len).run(mono, first_out, out_len);
    }
    let piece = resample(mono, from_hz, to_hz);
    let mut out = vec![0.0f32; out_len];
    let period = piece.len().max((MIN_REPEAT_PERIOD_S * f64::from(to_hz)) as usize).max(1);
    let fade = ((REPEAT_FADE_S * f64::from(to_hz)) as usize).clamp(1, piece.len() / 2 + 1);
    let mut start = 0;
    while start < out_len {
        for (k, (y, &x)) in out[start..].iter_mut().zip(&piece).enumerate() {
            let edge = k.min(piece.len() - 1 - k);
            let g = if edge < fade { (edge as f32 + 0.5) / fade as f32 } else { 1.0 };
            *y = g * x;
        }
        start += period;
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Resampling
// ---------------------------------------------------------------------------------------------

/// Zero crossings of the sinc on each side, at the lower of the two rates.
const ZERO_CROSSINGS: f64 = 32.0;
/// Kaiser β for about 80 dB of stopband attenuation.
const KAISER_BETA: f64 = 7.857;
/// Cut-off as a fraction of the lower Nyquist frequency: the transition band ends near Nyquist, so
/// aliases are suppressed and content up to ~84 % of Nyquist passes flat.
const CUTOFF: f64 = 0.92;
/// Largest exact polyphase table (phases × taps); rarer ratios compute the kernel per tap.
const MAX_TABLE: usize = 1 << 20;

/// Resamples `samples` from `from_hz` to `to_hz` with a Kaiser-windowed sinc (band-limited to
/// 92 % of the lower Nyquist frequency, ~80 dB stopband). The output has
/// `ceil(len · to / from)` samples; input outside the signal counts as silence. Deterministic and
/// target independent. Zero rates give an empty result.
pub fn resample(samples: &[f32], from_hz: u32, to_hz: u32) -> Vec<f32> {
    if from_hz == 0 || to_hz == 0 || samples.is_empty() {
        return Vec::new();
    }
    if from_hz == to_hz {
        return samples.to_vec();
    }
    let r = Ratio::new(from_hz, to_hz);
    let out_len = (samples.len() as u64 * r.to).div_ceil(r.from) as usize;
    Resampler::new(from_hz, to_hz, out_len).run(samples, 0, out_len)
}

#[derive(Clone, Copy)]
struct Ratio {
    from: u64,
    to: u64,
}

impl Ratio {
    fn new(from_hz: u32, to_hz: u32) -> Self {
        let (mut a, mut b) = (u64::from(from_hz), u64::from(to_hz));
        while b != 0 {
            (a, b) = (b, a % b);
        }
        Ratio { from: u64::from(from_hz) / a, to: u64::from(to_hz) / a }
    }
}

struct Resampler {
    ratio: Ratio,
    /// Kernel cut-off in cycles per input sample × 2 (1 = input Nyquist).
    fc: f64,
    /// Half-width of the kernel in input samples.
    half: f64,
    /// Taps per output sample.
    taps: usize,
    /// `taps` normalised weights per phase, when the table is small enough.
    table: Option<Vec<f32>>,
}

fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term, mut k) = (1.0, 1.0, 1.0);
    let q = x * x / 4.0;
    while term > 1e-12 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

impl Resampler {
    /// A resampler for `outputs` output samples. The polyphase table is built only when it
    /// pays: it fits [`MAX_TABLE`] and there are at least as many outputs as phases. A short
    /// file with an odd rate (a fuzzed 1.6 KB WAV at 65,535 Hz: 3,200 phases × 140 taps for a few
    /// hundred outputs) otherwise spent 0.2 s building a table it barely read. The weights are
    /// the same either way, so the output is too.
    fn new(from_hz: u32, to_hz: u32, outputs: usize) -> Self {
        let ratio = Ratio::new(from_hz, to_hz);
        let fc = CUTOFF * (f64::from(to_hz) / f64::from(from_hz)).min(1.0);
        let half = ZERO_CROSSINGS / fc;
        let taps = 2 * libm::ceil(half) as usize;
        let phases = ratio.to as usize;
        let mut r = Resampler { ratio, fc, half, taps, table: None };
        if phases.saturating_mul(taps) <= MAX_TABLE && phases <= outputs {
            let mut table = vec![0.0f32; phases * taps];
            let mut row = vec![0.0f64; taps];
            for (p, out) in table.chunks_exact_mut(taps).enumerate() {
                r.weights(p as u64, &mut row);
                for (o, &w) in out.iter_mut().zip(&row) {
                    *o = w as f32;
                }
            }
            r.table = Some(table);
        }
        r
    }

    /// Kernel value at `x` input samples from the output instant.
    fn kernel(&self, x: f64) -> f64 {
        let t = x / self.half;
        if t.abs() >= 1.0 {
            return 0.0;
        }
        let arg = core::f64::consts::PI * self.fc * x;
        let sinc = if arg.abs() < 1e-12 { 1.0 } else { libm::sin(arg) / arg };
        self.fc * sinc * bessel_i0(KAISER_BETA * libm::sqrt(1.0 - t * t)) / bessel_i0(KAISER_BETA)
    }

    /// The normalised weights of phase `p` (output instant `p / to` of an input sample past the
    /// tap base); they sum to one so DC passes exactly.
    fn weights(&self, p: u64, row: &mut [f64]) {
        let frac = p as f64 / self.ratio.to as f64;
        let k_half = (self.taps / 2) as f64;
        for (j, w) in row.iter_mut().enumerate() {
            *w = self.kernel(frac + k_half - 1.0 - j as f64);
        }
        let sum: f64 = row.iter().sum();
        if sum.abs() > 1e-12 {
            row.iter_mut().for_each(|w| *w /= sum);
        }
    }

    /// Output samples `first_out .. first_out + len` of `input` resampled.
    fn run(&self, input: &[f32], first_out: usize, len: usize) -> Vec<f32> {
        let mut out = Vec::with_capacity(len);
        let mut row = vec![0.0f64; self.taps];
        let k_half = (self.taps / 2) as i64;
        for n in first_out as u64..(first_out + len) as u64 {
            let pos = n * self.ratio.from;
            let (i, p) = ((pos / self.ratio.to) as i64, pos % self.ratio.to);
            let base = i - k_half + 1;
            let weights: &[f32];
            let owned: Vec<f32>;
            match &self.table {
                Some(t) => weights = &t[p as usize * self.taps..(p as usize + 1) * self.taps],
                None => {
                    self.weights(p, &mut row);
                    owned = row.iter().map(|&w| w as f32).collect();
                    weights = &owned;
                }
            }
            let lo = (-base).max(0) as usize;
            let hi = ((input.len() as i64 - base).max(0) as usize).min(self.taps);
            let acc: f64 = if lo < hi {
                let start = (base + lo as i64) as usize;
                weights[lo..hi]
                    .iter()
                    .zip(&input[start..start + (hi - lo)])
                    .map(|(&w, &x)| f64::from(w) * f64::from(x))
                    .sum()
            } else {
                0.0
            };
            out.push(acc as f32);
        }
        out
    }
}
