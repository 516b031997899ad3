//! `sasavan rir` (plot a binaural RIR) and `sasavan listen` (what the agent hears, as a WAV).

use anyhow::{bail, Context, Result};
use sasavan_results::pixel_font::{draw_text_on, text_width_px, Rgba};
use sasavan_sim::acoustics::{
    analysis, golden_scene, AcousticConfig, AcousticRenderer, ArrivalKind, BinauralRir, Vec3,
};
use sasavan_sim::agent::{Rotation, EAR_HEIGHT_M};
use sasavan_sim::audio::decode::decode_clip;
use sasavan_sim::audio::dsp::Convolver;
use sasavan_sim::audio::library::SoundLibrary;
use sasavan_sim::audio::wav::{self, WavSamples};
use sasavan_sim::{NodeId, Scene};
use std::path::{Path, PathBuf};
use tiny_skia::{Paint, Pixmap, Rect, Transform};

/// Where the sound is and who listens.
#[derive(clap::Args, Clone, Debug)]
pub struct PoseArgs {
    /// Scene JSON file, or a scene name looked up under scenes/*/*/NAME.json; by default the
    /// built-in two-room test scene.
    #[arg(long)]
    scene: Option<String>,
    /// Source position X,Y,Z in metres (Y up).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    source: Vec3,
    /// Listener on this navigation node.
    #[arg(long, conflicts_with = "at", required_unless_present = "at")]
    node: Option<u32>,
    /// Listener at this floor point X,Z (ears at 1.5 m).
    #[arg(long, value_name = "X,Z", value_parser = parse_vec2, allow_negative_numbers = true)]
    at: Option<[f32; 2]>,
    /// Heading in quarter turns counter-clockwise from facing −Z (0..3).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..4))]
    rotation: u32,
    /// Sampling rate (16000 as SoundSpaces MP3D, 44100 as Replica).
    #[arg(long, default_value_t = 16_000)]
    sample_rate: u32,
    /// Highest image-source order (default: the renderer's default).
    #[arg(long)]
    order: Option<u32>,
    /// Acoustic configuration JSON (AcousticConfig); --sample-rate, --order and --hrtf override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Head model: `spherical` (Brown–Duda, the default), `omni`, or `measured` (MIT KEMAR from
    /// the sound-pack cache; run `sasavan sounds fetch` first).
    #[arg(long)]
    hrtf: Option<String>,
}

#[derive(clap::Args)]
pub struct RirArgs {
    #[command(flatten)]
    pose: PoseArgs,
    /// Output PNG: both waveforms, the energy envelope with the Schroeder decay and T30, and a
    /// spectrogram.
    #[arg(short, long, default_value = "rir.png")]
    output: PathBuf,
    /// Also write the RIR as a 2-channel float32 WAV (like SoundSpaces' RIR files).
    #[arg(long)]
    wav: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct ListenArgs {
    #[command(flatten)]
    pose: PoseArgs,
    /// A sound-bank category name (e.g. `siren_wail`), a real-pack category (`real/cow`, after
    /// `sasavan sounds fetch`) or an audio file (WAV/OGG/FLAC); a file's most energetic second
    /// is used, resampled to the RIR rate.
    #[arg(long)]
    sound: String,
    /// Which variant of a bank category.
    #[arg(long, default_value_t = 0)]
    variant: u32,
    /// Output WAV, 2 channels.
    #[arg(short, long, default_value = "heard.wav")]
    output: PathBuf,
    /// Write the whole convolution (source + reverberation tail) instead of SoundSpaces' first
    /// second.
    #[arg(long)]
    full: bool,
    /// 16-bit PCM instead of float32 (scaled down if it would clip).
    #[arg(long)]
    pcm16: bool,
}

/// A rendered pose: the scene, the renderer and the RIR.
struct Rendered {
    renderer: AcousticRenderer,
    receiver: Vec3,
    rir: BinauralRir,
}

fn render(pose: &PoseArgs) -> Result<Rendered> {
    let scene = load_scene(pose.scene.as_deref())?;
    let mut config = match &pose.config {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str::<AcousticConfig>(&text).with_context(|| format!("parsing {}", path.display()))?
        }
        None => AcousticConfig::default(),
    };
    config.sample_rate_hz = pose.sample_rate;
    if let Some(order) = pose.order {
        config.max_reflection_order = order;
    }
    match pose.hrtf.as_deref() {
        None => {}
        Some("spherical") => config.hrtf = sasavan_sim::acoustics::Hrtf::default(),
        Some("omni") => config.hrtf = sasavan_sim::acoustics::Hrtf::Omni,
        Some("measured") => {
            config.hrtf = sasavan_sim::acoustics::Hrtf::Measured(sasavan_sim::acoustics::MeasuredHrtf {
                name: sasavan_sound_pack::MEASURED_HRTF_NAME.into(),
                data: None,
            })
        }
        Some(other) => bail!("--hrtf {other}: expected spherical, omni or measured"),
    }
    sasavan_sound_pack::attach_hrtf(&mut config, &sasavan_sound_pack::cache_dir(None))?;
    let renderer = AcousticRenderer::new(&scene, config)?;
    let receiver = match (pose.node, pose.at) {
        (Some(n), _) => renderer.receiver_position(NodeId(n)).with_context(|| {
            format!("node {n} is not in the navigation graph of {} ({} nodes)", scene.name(), scene.nav.len())
        })?,
        (None, Some([x, z])) => Vec3::new(x, EAR_HEIGHT_M, z),
        (None, None) => bail!("give --node or --at"),
    };
    let rotation = Rotation::from_quarter_turns(pose.rotation);
    let rir = renderer.render_at(pose.source, receiver, rotation);
    Ok(Rendered { renderer, receiver, rir })
}

fn load_scene(name: Option<&str>) -> Result<Scene> {
    let Some(name) = name else { return Ok(golden_scene()) };
    let path = Path::new(name);
    if path.is_file() {
        return crate::data::load_scene(path);
    }
    let root = crate::data::scenes_root();
    for family in crate::data::FAMILIES {
        for split in crate::data::SPLITS {
            let candidate = root.join(family).join(split).join(format!("{name}.json"));
            if candidate.is_file() {
                return crate::data::load_scene(&candidate);
            }
        }
    }
    bail!("no scene file {name} (and no scene of that name under {})", root.display())
}

fn parse_floats<const N: usize>(s: &str) -> Result<[f32; N], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated numbers, got \"{s}\""));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p.parse::<f32>().map_err(|e| format!("\"{p}\": {e}"))?;
        if !o.is_finite() {
            return Err(format!("\"{p}\" is not a finite number"));
        }
    }
    Ok(out)
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    parse_floats::<3>(s).map(Vec3::from)
}

fn parse_vec2(s: &str) -> Result<[f32; 2], String> {
    parse_floats::<2>(s)
}

pub fn rir(args: RirArgs) -> Result<()> {
    let Rendered { renderer, receiver, rir } = render(&args.pose)?;
    let fs = rir.sample_rate_hz;
    let arrivals = renderer.arrivals(args.pose.source, receiver);
    let count = |f: fn(&ArrivalKind) -> bool| arrivals.iter().filter(|a| f(&a.kind)).count();
    say!(
        "source {:?} → listener {:?} facing {}°: {} samples ({:.3} s) at {fs} Hz",
        args.pose.source.to_array(),
        receiver.to_array(),
        args.pose.rotation * 90,
        rir.len(),
        rir.duration_s()
    );
    say!(
        "paths: {} direct, {} reflections, {} door-diffracted, {} door-reflected, {} through walls",
        count(|k| *k == ArrivalKind::Direct),
        count(|k| matches!(k, ArrivalKind::Reflection { .. })),
        count(|k| matches!(k, ArrivalKind::DoorDiffraction { .. })),
        count(|k| matches!(k, ArrivalKind::DoorReflection { .. })),
        count(|k| matches!(k, ArrivalKind::Transmission { .. })),
    );
    if let Some(first) = arrivals
        .iter()
        .filter(|a| !matches!(a.kind, ArrivalKind::Transmission { .. }))
        .min_by(|a, b| a.delay_s.total_cmp(&b.delay_s))
    {
        say!(
            "first arrival: {:?}, {:.3} m, {:.2} ms (sample {})",
            first.kind,
            first.length_m,
            first.delay_s * 1000.0,
            (first.delay_s * fs as f32).round()
        );
    }
    let energy_curve: Vec<f32> = rir.left.iter().zip(&rir.right).map(|(l, r)| (l * l + r * r).sqrt()).collect();
    let edc = analysis::schroeder_decay_db(&energy_curve);
    let t30 = analysis::decay_time_from_edc(&edc, fs, -5.0, -35.0);
    match t30 {
        Some(t) => say!("T30 (Schroeder, both ears): {t:.3} s"),
        None => say!("T30: the response does not decay by 35 dB"),
    }
    let rooms = renderer.room_acoustics();
    for (name, point) in [("source", args.pose.source), ("listener", receiver)] {
        if let Some(r) = rooms.get(renderer.room_of(point) as usize) {
            say!("{name} room \"{}\": {:.1} m³, RT60 125 Hz…4 kHz {:.2?} s", r.name, r.volume_m3, r.rt60_s);
        }
    }
    draw_rir_png(&rir, &edc, t30, &args.output)?;
    say!("wrote {}", args.output.display());
    if let Some(path) = &args.wav {
        write_wav(path, &[&rir.left, &rir.right], fs, WavFormat::Float32)?;
        say!("wrote {}", path.display());
    }
    Ok(())
}

pub fn listen(args: ListenArgs) -> Result<()> {
    let Rendered { rir, .. } = render(&args.pose)?;
    let fs = rir.sample_rate_hz;
    let clip = load_sound(&args.sound, args.variant, fs)?;
    let out_len = if args.full { clip.len() + rir.len() as usize - 1 } else { clip.len() };
    let [left, right] = Convolver::new().convolve_binaural_truncated(&clip, &rir.left, &rir.right, out_len);
    let format = if args.pcm16 { WavFormat::Pcm16 } else { WavFormat::Float32 };
    write_wav(&args.output, &[&left, &right], fs, format)?;
    let peak = left.iter().chain(&right).fold(0.0f32, |m, v| m.max(v.abs()));
    say!(
        "{} convolved with a {:.3} s binaural RIR: {} samples at {fs} Hz, peak {peak:.3}; wrote {}",
        args.sound,
        rir.duration_s(),
        out_len,
        args.output.display()
    );
    Ok(())
}

/// One second of `sound` at `fs`: a bank category, else a file.
fn load_sound(sound: &str, variant: u32, fs: u32) -> Result<Vec<f32>> {
    let library = if sound.starts_with(sasavan_sim::audio::library::REAL_PREFIX) {
        let cache = sasavan_sound_pack::cache_dir(None);
        sasavan_sound_pack::library(sasavan_sim::audio::library::SoundSelection::Both, &cache, fs)?
    } else {
        SoundLibrary::embedded()
    };
    if let Some(id) = library.find(sound) {
        let clip = library.clip(id, variant, fs).with_context(|| format!("rendering sound {sound}"))?;
        return Ok(clip.to_vec());
    }
    let path = Path::new(sound);
    if path.is_file() {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        return Ok(decode_clip(&bytes, &name, fs)?);
    }
    let some: Vec<&str> = library.entries().iter().take(12).map(|e| e.name.as_str()).collect();
    bail!("\"{sound}\" is neither a sound-bank category nor a file (categories include: {}, …)", some.join(", "))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum WavFormat {
    Float32,
    Pcm16,
}

/// Writes an interleaved WAV through the simulator's one encoder: IEEE float, or 16-bit PCM
/// scaled down to a 0.99 peak if it would clip.
fn write_wav(path: &Path, channels: &[&[f32]], sample_rate_hz: u32, format: WavFormat) -> Result<()> {
    let samples = match format {
        WavFormat::Float32 => WavSamples::Float32,
        WavFormat::Pcm16 => WavSamples::Pcm16Normalized,
    };
    let bytes = wav::encode(channels, sample_rate_hz, samples).with_context(|| format!("{}", path.display()))?;
    crate::output::write_atomic(path, &bytes)
}

// ---------------------------------------------------------------------------------------------
// The RIR plot.

const WIDTH: u32 = 1200;
const PANEL_HEIGHT: u32 = 190;
const MARGIN_LEFT: f32 = 70.0;
const MARGIN_RIGHT: f32 = 20.0;
const TOP: f32 = 16.0;
const GAP: f32 = 34.0;
const FLOOR_DB: f32 = -80.0;

const INK: Rgba = Rgba::rgb(25, 25, 30);
const GRID: Rgba = Rgba::rgb(225, 225, 230);
const LEFT_COLOUR: Rgba = Rgba::rgb(30, 90, 200);
const RIGHT_COLOUR: Rgba = Rgba::rgb(200, 50, 40);
const EDC_COLOUR: Rgba = Rgba::rgb(20, 20, 20);
const FIT_COLOUR: Rgba = Rgba::rgb(20, 160, 60);

struct Canvas {
    pixmap: Pixmap,
}

impl Canvas {
    fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, c: Rgba) {
        if let Some(r) = Rect::from_xywh(x, y, w.max(0.5), h.max(0.5)) {
            let mut paint = Paint::default();
            paint.set_color_rgba8(c.0, c.1, c.2, c.3);
            self.pixmap.fill_rect(r, &paint, Transform::identity(), None);
        }
    }

    /// A polyline through `points` (pixels).
    fn line(&mut self, points: &[(f32, f32)], c: Rgba, width: f32) {
        let mut pb = tiny_skia::PathBuilder::new();
        for (i, &(x, y)) in points.iter().enumerate() {
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        if let Some(path) = pb.finish() {
            let mut paint = Paint::default();
            paint.set_color_rgba8(c.0, c.1, c.2, c.3);
            paint.anti_alias = true;
            let stroke = tiny_skia::Stroke { width, ..Default::default() };
            self.pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
    }

    /// Text in the results' pixel font ([`draw_text_on`]), each font pixel `scale` pixels,
    /// top-left at (x, y).
    fn text(&mut self, x: f32, y: f32, text: &str, scale: f32, c: Rgba) {
        draw_text_on(&mut self.pixmap, x, y, text, scale, c);
    }
}

/// A plot area in pixels.
#[derive(Clone, Copy)]
struct Panel {
    x: f32,
    y: f32,
    w: f32,
    h: f32,
}

impl Panel {
    fn nth(i: u32) -> Panel {
        Panel {
            x: MARGIN_LEFT,
            y: TOP + i as f32 * (PANEL_HEIGHT as f32 + GAP),
            w: WIDTH as f32 - MARGIN_LEFT - MARGIN_RIGHT,
            h: PANEL_HEIGHT as f32,
        }
    }
}

fn draw_rir_png(rir: &BinauralRir, edc_db: &[f32], t30_s: Option<f32>, path: &Path) -> Result<()> {
    let height = (TOP + 5.0 * (PANEL_HEIGHT as f32 + GAP)) as u32;
    let mut canvas = Canvas { pixmap: Pixmap::new(WIDTH, height).context("allocating the image")? };
    canvas.pixmap.fill(tiny_skia::Color::WHITE);
    let fs = rir.sample_rate_hz as f32;
    let n = rir.len() as usize;
    let duration_ms = n as f32 / fs * 1000.0;
    let peak = rir.left.iter().chain(&rir.right).fold(1e-12f32, |m, v| m.max(v.abs()));

    for (i, (samples, colour, name)) in
        [(&rir.left, LEFT_COLOUR, "LEFT"), (&rir.right, RIGHT_COLOUR, "RIGHT")].into_iter().enumerate()
    {
        let p = Panel::nth(i as u32);
        frame(&mut canvas, p, duration_ms);
        canvas.rect(p.x, p.y + p.h / 2.0, p.w, 1.0, GRID);
        // Min/max per pixel column.
        let columns = p.w as usize;
        for col in 0..columns {
            let a = col * n / columns;
            let b = ((col + 1) * n / columns).max(a + 1).min(n);
            if a >= n {
                break;
            }
            let (lo, hi) = samples[a..b].iter().fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
            let y_hi = p.y + p.h / 2.0 - hi / peak * (p.h / 2.0 - 2.0);
            let y_lo = p.y + p.h / 2.0 - lo / peak * (p.h / 2.0 - 2.0);
            canvas.rect(p.x + col as f32, y_hi, 1.0, (y_lo - y_hi).max(1.0), colour);
        }
        canvas.text(p.x + 8.0, p.y + 8.0, &format!("{name}  PEAK {peak:.3}"), 3.0, colour);
    }

    // The first 80 ms, both ears as lines.
    let p = Panel::nth(2);
    let zoom = n.min((0.08 * fs) as usize).max(2);
    let zoom_ms = zoom as f32 / fs * 1000.0;
    frame(&mut canvas, p, zoom_ms);
    canvas.rect(p.x, p.y + p.h / 2.0, p.w, 1.0, GRID);
    let zoom_peak = rir.left[..zoom].iter().chain(&rir.right[..zoom]).fold(1e-12f32, |m, v| m.max(v.abs()));
    for (samples, colour) in [(&rir.right, RIGHT_COLOUR), (&rir.left, LEFT_COLOUR)] {
        let points: Vec<(f32, f32)> = samples[..zoom]
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                (p.x + i as f32 / (zoom - 1) as f32 * p.w, p.y + p.h / 2.0 - v / zoom_peak * (p.h / 2.0 - 2.0))
            })
            .collect();
        canvas.line(&points, colour, 1.0);
    }
    canvas.text(p.x + 8.0, p.y + 8.0, "FIRST 80 MS:", 3.0, INK);
    canvas.text(p.x + 170.0, p.y + 8.0, "LEFT", 3.0, LEFT_COLOUR);
    canvas.text(p.x + 230.0, p.y + 8.0, "RIGHT", 3.0, RIGHT_COLOUR);

    // Energy envelope (1 ms windows, both ears) and the Schroeder decay with the T30 fit.
    let p = Panel::nth(3);
    frame(&mut canvas, p, duration_ms);
    for db in [-20.0, -40.0, -60.0] {
        let y = p.y + db / FLOOR_DB * p.h;
        canvas.rect(p.x, y, p.w, 1.0, GRID);
        let label = format!("{db:.0}");
        canvas.text(p.x - 6.0 - text_width_px(&label, 2.0), y - 5.0, &label, 2.0, INK);
    }
    canvas.text(p.x - 6.0 - text_width_px("0 DB", 2.0), p.y, "0 DB", 2.0, INK);
    let x_of = |i: usize| p.x + i as f32 / n.max(1) as f32 * p.w;
    let y_of = |db: f32| p.y + (db.clamp(FLOOR_DB, 0.0) / FLOOR_DB) * p.h;
    let window = ((fs / 1000.0) as usize).max(1);
    let energy: Vec<f32> = rir
        .left
        .chunks(window)
        .zip(rir.right.chunks(window))
        .map(|(l, r)| l.iter().chain(r).map(|v| v * v).sum::<f32>())
        .collect();
    let max_energy = energy.iter().fold(1e-30f32, |m, &e| m.max(e));
    let envelope: Vec<(f32, f32)> = energy
        .iter()
        .enumerate()
        .map(|(k, &e)| (x_of(k * window), y_of(10.0 * (e / max_energy).max(1e-12).log10())))
        .collect();
    canvas.line(&envelope, Rgba::rgb(150, 150, 200), 1.0);
    let step = (n / 2000).max(1);
    let decay: Vec<(f32, f32)> = (0..n).step_by(step).map(|i| (x_of(i), y_of(edc_db[i]))).collect();
    canvas.line(&decay, EDC_COLOUR, 2.0);
    let label = match t30_s {
        Some(t) => {
            // The fitted line: −60 dB per T30, through the −5 dB point.
            if let Some(start) = edc_db.iter().position(|&d| d <= -5.0) {
                let t0 = start as f32 / fs;
                let t_end = t0 + t * (FLOOR_DB + 5.0) / -60.0;
                let x0 = p.x + t0 * 1000.0 / duration_ms * p.w;
                let x1 = (p.x + t_end * 1000.0 / duration_ms * p.w).min(p.x + p.w);
                let db1 = -5.0 - 60.0 * ((x1 - p.x) / p.w * duration_ms / 1000.0 - t0) / t;
                canvas.line(&[(x0, y_of(-5.0)), (x1, y_of(db1))], FIT_COLOUR, 1.5);
            }
            format!("ENERGY (1 MS) AND SCHROEDER DECAY  T30 {t:.3} S")
        }
        None => "ENERGY (1 MS) AND SCHROEDER DECAY".to_string(),
    };
    canvas.text(p.x + 8.0, p.y + p.h - 22.0, &label, 3.0, INK);

    // Spectrogram of the left ear.
    let p = Panel::nth(4);
    draw_spectrogram(&mut canvas, p, &rir.left, fs);
    frame(&mut canvas, p, duration_ms);
    let nyquist = format!("{:.0} HZ", fs / 2.0);
    canvas.text(p.x - 6.0 - text_width_px(&nyquist, 2.0), p.y, &nyquist, 2.0, INK);
    canvas.text(p.x - 6.0 - text_width_px("0 HZ", 2.0), p.y + p.h - 10.0, "0 HZ", 2.0, INK);
    canvas.text(p.x + 8.0, p.y + 8.0, "SPECTROGRAM (LEFT)", 3.0, Rgba::rgb(255, 255, 255));

    let bytes = canvas.pixmap.encode_png().context("encoding the PNG")?;
    crate::output::write_atomic(path, &bytes)
}

/// Panel border and time ticks every 50/100/200 ms.
fn frame(canvas: &mut Canvas, p: Panel, duration_ms: f32) {
    let tick_ms = if duration_ms > 600.0 {
        100.0
    } else if duration_ms > 200.0 {
        50.0
    } else {
        20.0
    };
    let mut t = 0.0;
    while t <= duration_ms {
        let x = p.x + t / duration_ms * p.w;
        canvas.rect(x, p.y + p.h, 1.0, 5.0, INK);
        let label = format!("{t:.0}");
        canvas.text(x - text_width_px(&label, 2.0) / 2.0, p.y + p.h + 8.0, &label, 2.0, INK);
        t += tick_ms;
    }
    canvas.text(p.x + p.w - text_width_px("MS", 2.0), p.y + p.h + 20.0, "MS", 2.0, INK);
    canvas.rect(p.x, p.y, p.w, 1.0, INK);
    canvas.rect(p.x, p.y + p.h, p.w, 1.0, INK);
    canvas.rect(p.x, p.y, 1.0, p.h, INK);
    canvas.rect(p.x + p.w, p.y, 1.0, p.h + 1.0, INK);
}

/// |STFT| in dB (Hann window of ~16 ms, hop 1/8 window), 80 dB range, drawn into `p`.
fn draw_spectrogram(canvas: &mut Canvas, p: Panel, samples: &[f32], fs: f32) {
    let window = ((0.016 * fs) as usize).next_power_of_two().max(64);
    let hop = window / 8;
    let fft = sasavan_sim::fft::Fft::new(window as u32);
    let hann: Vec<f32> =
        (0..window).map(|i| 0.5 - 0.5 * (2.0 * std::f32::consts::PI * i as f32 / window as f32).cos()).collect();
    let frames = samples.len().div_ceil(hop).max(1);
    let bins = window / 2 + 1;
    let mut db = vec![FLOOR_DB * 2.0; frames * bins];
    let (mut re, mut im) = (vec![0.0f32; window], vec![0.0f32; window]);
    for f in 0..frames {
        let centre = f * hop;
        for i in 0..window {
            let idx = (centre + i).checked_sub(window / 2);
            re[i] = idx.and_then(|k| samples.get(k)).copied().unwrap_or(0.0) * hann[i];
            im[i] = 0.0;
        }
        fft.forward(&mut re, &mut im);
        for k in 0..bins {
            let power = re[k] * re[k] + im[k] * im[k];
            db[f * bins + k] = 10.0 * power.max(1e-30).log10();
        }
    }
    let max = db.iter().fold(f32::MIN, |m, &v| m.max(v));
    let (w, h) = (p.w as usize, p.h as usize);
    for col in 0..w {
        let f = (col * frames / w).min(frames - 1);
        for row in 0..h {
            let k = ((h - 1 - row) * (bins - 1) / (h - 1).max(1)).min(bins - 1);
            let level = ((db[f * bins + k] - max) / -FLOOR_DB + 1.0).clamp(0.0, 1.0);
            canvas.rect(p.x + col as f32, p.y + row as f32, 1.0, 1.0, colour_map(level));
        }
    }
    let _ = fs;
}

/// Dark blue → purple → orange → yellow.
fn colour_map(level: f32) -> Rgba {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [0.0, 0.0, 4.0]),
        (0.3, [60.0, 15.0, 110.0]),
        (0.55, [180.0, 55.0, 120.0]),
        (0.8, [250.0, 140.0, 40.0]),
        (1.0, [252.0, 253.0, 190.0]),
    ];
    for pair in STOPS.windows(2) {
        let ((a, ca), (b, cb)) = (pair[0], pair[1]);
        if level <= b {
            let t = ((level - a) / (b - a)).clamp(0.0, 1.0);
            let mix = |i: usize| (ca[i] + (cb[i] - ca[i]) * t) as u8;
            return Rgba::rgb(mix(0), mix(1), mix(2));
        }
    }
    Rgba::rgb(252, 253, 190)
}
