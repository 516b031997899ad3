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
    #[error("longer than {MAX_FILE_SECONDS} s")]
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
    let max_frames = u64::from(MAX_FILE_SECONDS) * u64::from(rate);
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
        return Resampler::new(from_hz, to_hz).run(mono, first_out, out_len);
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
    Resampler::new(from_hz, to_hz).run(samples, 0, out_len)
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
    fn new(from_hz: u32, to_hz: u32) -> Self {
        let ratio = Ratio::new(from_hz, to_hz);
        let fc = CUTOFF * (f64::from(to_hz) / f64::from(from_hz)).min(1.0);
        let half = ZERO_CROSSINGS / fc;
        let taps = 2 * libm::ceil(half) as usize;
        let phases = ratio.to as usize;
        let mut r = Resampler { ratio, fc, half, taps, table: None };
        if phases.saturating_mul(taps) <= MAX_TABLE {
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
