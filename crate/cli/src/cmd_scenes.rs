//! `sasavan scenes`: generate the procedural scene families, validate scene files, print
//! statistics and draw floor plans.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use sasavan_results::floorplan::{PlanCanvas, PlanStyle, Rgba};
use sasavan_sim::nav::UNREACHABLE;
use sasavan_sim::scene::scene_file_to_json;
use sasavan_sim::scene_gen::{generate_family, Family, Split};
use sasavan_sim::{NodeId, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct ScenesArgs {
    #[command(subcommand)]
    command: ScenesCommand,
}

#[derive(Subcommand)]
enum ScenesCommand {
    /// Generate the procedural scenes into DIR/{family}/{split}/{name}.json.
    ///
    /// The output is a pure function of the generator's code: running it again reproduces the
    /// committed files byte for byte. Use --check in CI to verify that.
    Generate(GenerateArgs),
    /// Validate scene files: print OK with a summary, or the error naming the field.
    Validate(ValidateArgs),
    /// Per family and split: count, floor area, rooms, navigation nodes and furniture.
    Stats(StatsArgs),
    /// Draw a scene's floor plan to a PNG.
    ///
    /// Room floors are tinted by room type, walls are dark and the lintels over door openings
    /// light grey, furniture is shaded by height (darker is taller), navigation nodes are dots
    /// joined by thin edges, and a scale bar sits at the bottom left. +X is right, +Z is down.
    Show(ShowArgs),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum FamilyChoice {
    Apartment,
    House,
    All,
}

impl FamilyChoice {
    fn families(self) -> Vec<Family> {
        match self {
            FamilyChoice::Apartment => vec![Family::Apartment],
            FamilyChoice::House => vec![Family::House],
            FamilyChoice::All => Family::ALL.to_vec(),
        }
    }
}

#[derive(Args)]
struct GenerateArgs {
    /// Root folder of the scene files.
    #[arg(long, default_value = "scenes")]
    out: PathBuf,
    /// Which family to generate.
    #[arg(long, value_enum, default_value_t = FamilyChoice::All)]
    family: FamilyChoice,
    /// Compare with the files on disk instead of writing; fail listing every file that differs,
    /// is missing, or is not produced by the generator.
    #[arg(long)]
    check: bool,
}

#[derive(Args)]
struct ValidateArgs {
    /// Scene JSON files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
}

#[derive(Args)]
struct StatsArgs {
    /// Root folder of the scene files.
    #[arg(long, default_value = "scenes")]
    dir: PathBuf,
    /// Which family to summarise.
    #[arg(long, value_enum, default_value_t = FamilyChoice::All)]
    family: FamilyChoice,
}

#[derive(Args)]
struct ShowArgs {
    /// A scene name (looked up as SCENES_DIR/*/*/NAME.json and SCENES_DIR/*/NAME.json) or a path.
    scene: String,
    /// Output PNG.
    #[arg(short, long, default_value = "map.png")]
    output: PathBuf,
    /// Resolution; by default chosen so the longer side is about 1200 px.
    #[arg(long)]
    px_per_m: Option<f32>,
    /// Root folder searched for scene names.
    #[arg(long, default_value = "scenes")]
    scenes_dir: PathBuf,
    /// Leave out the navigation graph's nodes and edges.
    #[arg(long)]
    no_nav: bool,
    /// Leave out the room labels.
    #[arg(long)]
    no_labels: bool,
    /// Also draw the shortest path between the nodes nearest to two floor points, given as
    /// X1,Z1,X2,Z2 in metres.
    #[arg(long, value_name = "X1,Z1,X2,Z2", value_delimiter = ',', allow_negative_numbers = true)]
    route: Option<Vec<f32>>,
}

pub fn run(args: ScenesArgs) -> Result<()> {
    match args.command {
        ScenesCommand::Generate(a) => generate(a),
        ScenesCommand::Validate(a) => validate(a),
        ScenesCommand::Stats(a) => stats(a),
        ScenesCommand::Show(a) => show(a),
    }
}

fn scene_path(root: &Path, family: Family, split: Split, name: &str) -> PathBuf {
    root.join(family.name()).join(split.name()).join(format!("{name}.json"))
}

/// The `*.json` files directly in `dir`, sorted; empty if `dir` does not exist.
fn json_files(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))? {
        let path = entry.with_context(|| format!("listing {}", dir.display()))?.path();
        if path.extension().is_some_and(|e| e == "json") {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

fn generate(args: GenerateArgs) -> Result<()> {
    let mut differing: Vec<String> = Vec::new();
    let (mut written, mut unchanged, mut bytes_total) = (0usize, 0usize, 0usize);
    for family in args.family.families() {
        let started = Instant::now();
        let scenes = generate_family(family);
        let elapsed = started.elapsed();
        let mut family_bytes = 0usize;
        for (split, file) in &scenes {
            let path = scene_path(&args.out, family, *split, &file.name);
            let json = scene_file_to_json(file);
            family_bytes += json.len();
            let on_disk = std::fs::read(&path).ok();
            let same = on_disk.as_deref() == Some(json.as_bytes());
            if args.check {
                if !same {
                    let why = if on_disk.is_some() { "differs" } else { "missing" };
                    differing.push(format!("{} ({why})", path.display()));
                }
            } else if same {
                unchanged += 1;
            } else {
                crate::output::write_atomic(&path, json.as_bytes())?;
                written += 1;
            }
        }
        // Files the generator does not produce would silently drift; report them.
        for split in Split::ALL {
            let dir = args.out.join(family.name()).join(split.name());
            for path in json_files(&dir)? {
                let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                if !scenes.iter().any(|(s, f)| *s == split && f.name == stem) {
                    if args.check {
                        differing.push(format!("{} (not produced by the generator)", path.display()));
                    } else {
                        warn!("warning: {} is not produced by the generator; remove it", path.display());
                    }
                }
            }
        }
        bytes_total += family_bytes;
        say!(
            "{family}: {} scenes generated in {:.2} s, {:.1} KiB of JSON",
            scenes.len(),
            elapsed.as_secs_f64(),
            family_bytes as f64 / 1024.0
        );
    }
    if args.check {
        if !differing.is_empty() {
            bail!(
                "{} scene file(s) do not match the generator (run `sasavan scenes generate --out {}`):\n  {}",
                differing.len(),
                args.out.display(),
                differing.join("\n  ")
            );
        }
        say!("all scene files under {} match the generator", args.out.display());
    } else {
        say!(
            "{written} written, {unchanged} unchanged under {} ({:.1} KiB in all)",
            args.out.display(),
            bytes_total as f64 / 1024.0
        );
    }
    Ok(())
}

fn validate(args: ValidateArgs) -> Result<()> {
    let mut failed = 0;
    for path in &args.files {
        match crate::data::load_scene(path) {
            Ok(scene) => say!(
                "OK {}: {} rooms, {:.1} m², {} walls, {} furniture, {} nav nodes",
                path.display(),
                scene.rooms.len(),
                scene.floor_area_m2(),
                scene.file.walls.len(),
                scene.file.furniture.len(),
                scene.nav.len()
            ),
            Err(e) => {
                failed += 1;
                say!("ERROR {e:#}");
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} scene file(s) failed validation", args.files.len());
    }
    Ok(())
}

/// Mean, min and max of a list.
fn summary(values: &[f64]) -> (f64, f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, min, max)
}

#[derive(Default)]
struct Figures {
    area_m2: Vec<f64>,
    rooms: Vec<f64>,
    nodes: Vec<f64>,
    furniture: Vec<f64>,
}

impl Figures {
    fn add(&mut self, scene: &Scene) {
        self.area_m2.push(f64::from(scene.floor_area_m2()));
        self.rooms.push(scene.rooms.len() as f64);
        self.nodes.push(scene.nav.len() as f64);
        self.furniture.push(scene.file.furniture.len() as f64);
    }

    fn row(&self, family: &str, split: &str) -> String {
        let cell = |v: &[f64], precision: usize| {
            let (mean, min, max) = summary(v);
            format!("{mean:.p$} [{min:.p$}, {max:.p$}]", p = precision)
        };
        format!(
            "{family:<10} {split:<6} {:>6}  {:<22} {:<16} {:<16} {:<16}",
            self.area_m2.len(),
            cell(&self.area_m2, 1),
            cell(&self.rooms, 1),
            cell(&self.nodes, 0),
            cell(&self.furniture, 1)
        )
    }
}

fn stats(args: StatsArgs) -> Result<()> {
    say!("each column: mean [min, max] over the scenes");
    say!(
        "{:<10} {:<6} {:>6}  {:<22} {:<16} {:<16} {:<16}",
        "family",
        "split",
        "scenes",
        "floor area (m²)",
        "rooms",
        "nav nodes",
        "furniture"
    );
    for family in args.family.families() {
        let mut all = Figures::default();
        for split in Split::ALL {
            let mut figures = Figures::default();
            for path in json_files(&args.dir.join(family.name()).join(split.name()))? {
                let scene = crate::data::load_scene(&path)?;
                figures.add(&scene);
                all.add(&scene);
            }
            if !figures.area_m2.is_empty() {
                say!("{}", figures.row(family.name(), split.name()));
            }
        }
        if all.area_m2.is_empty() {
            say!("{family}: no scenes under {}", args.dir.join(family.name()).display());
            continue;
        }
        say!("{}", all.row(family.name(), "all"));
        let (mean, _, _) = summary(&all.area_m2);
        let target = f64::from(family.target_mean_area_m2());
        say!(
            "{family}: mean floor area {mean:.1} m² vs target {target:.0} m² ({:+.1}%); expected {} scenes",
            (mean / target - 1.0) * 100.0,
            family.scene_counts().iter().map(|&(_, n)| n).sum::<u32>()
        );
    }
    Ok(())
}

/// A path to an existing file, or the scene of that name under `scenes_dir`.
fn find_scene(name_or_path: &str, scenes_dir: &Path) -> Result<PathBuf> {
    let direct = PathBuf::from(name_or_path);
    if direct.is_file() {
        return Ok(direct);
    }
    let file_name = format!("{name_or_path}.json");
    let mut found = Vec::new();
    let top = std::fs::read_dir(scenes_dir)
        .with_context(|| format!("\"{name_or_path}\" is not a file, and listing {} failed", scenes_dir.display()))?;
    for entry in top.flatten() {
        let dir = entry.path();
        if !dir.is_dir() {
            continue;
        }
        let candidate = dir.join(&file_name);
        if candidate.is_file() {
            found.push(candidate);
        }
        for sub in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let candidate = sub.path().join(&file_name);
            if candidate.is_file() {
                found.push(candidate);
            }
        }
    }
    found.sort();
    match found.len() {
        0 => bail!("no scene named \"{name_or_path}\" under {} (and no such file)", scenes_dir.display()),
        1 => Ok(found.remove(0)),
        _ => bail!(
            "scene name \"{name_or_path}\" is ambiguous: {}",
            found.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// Nodes along a shortest path from `from` to `to` (inclusive), or `None` if disconnected.
fn shortest_path(scene: &Scene, from: NodeId, to: NodeId) -> Option<Vec<NodeId>> {
    let hops = scene.nav.hops_from(from);
    if hops[to.index()] == UNREACHABLE {
        return None;
    }
    let mut path = vec![to];
    let mut here = to;
    while here != from {
        here = scene.nav.neighbours(here).find(|m| hops[m.index()] + 1 == hops[here.index()])?;
        path.push(here);
    }
    path.reverse();
    Some(path)
}

fn nearest_node(scene: &Scene, x: f32, z: f32) -> Option<NodeId> {
    let nodes = scene.nav.nodes();
    let dist = |k: usize| {
        let p = nodes[k].position;
        (p.x - x) * (p.x - x) + (p.y - z) * (p.y - z)
    };
    (0..nodes.len()).min_by(|&a, &b| dist(a).total_cmp(&dist(b))).map(|k| NodeId(k as u32))
}

fn show(args: ShowArgs) -> Result<()> {
    let path = find_scene(&args.scene, &args.scenes_dir)?;
    let scene = crate::data::load_scene(&path)?;
    let (lo, hi) = scene.bounds();
    let px_per_m = args.px_per_m.unwrap_or_else(|| (1200.0 / (hi - lo).max_element().max(1.0)).clamp(8.0, 120.0));
    let mut canvas = PlanCanvas::for_scene(&scene, px_per_m).with_context(|| format!("drawing {}", path.display()))?;
    let style =
        PlanStyle { nav_nodes: !args.no_nav, nav_edges: !args.no_nav, room_labels: !args.no_labels, scale_bar: true };
    canvas.draw_scene(&scene, &style);
    if let Some(route) = &args.route {
        let [x1, z1, x2, z2] = route[..] else { bail!("--route needs four numbers X1,Z1,X2,Z2") };
        let a = nearest_node(&scene, x1, z1).context("the scene has no navigation nodes")?;
        let b = nearest_node(&scene, x2, z2).context("the scene has no navigation nodes")?;
        let nodes = shortest_path(&scene, a, b).context("the two route points are not connected")?;
        let points: Vec<[f32; 2]> = nodes.iter().map(|&n| scene.nav.position(n).to_array()).collect();
        canvas.draw_path(&points, Rgba(220, 40, 40, 230), 3.0);
        canvas.draw_marker(points[0], Rgba::rgb(40, 170, 60), 5.0);
        canvas.draw_marker(points[points.len() - 1], Rgba::rgb(220, 40, 40), 5.0);
        say!("route: {} hops, geodesic {:.1} m", nodes.len() - 1, (nodes.len() - 1) as f32 * scene.grid_m());
    }
    crate::output::write_atomic(&args.output, &canvas.png_bytes()?)?;
    say!(
        "{} → {} ({} × {} px, {px_per_m:.1} px/m)",
        path.display(),
        args.output.display(),
        canvas.pixmap.width(),
        canvas.pixmap.height()
    );
    Ok(())
}
