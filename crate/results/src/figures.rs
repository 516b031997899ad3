//! The results doc's figures (PNG, tiny-skia): trajectories on floor plans in the paper's style
//! (start yellow, goal red, shortest path green, the agent's path fading from dark to light
//! blue) drawn with [`crate::floorplan`], and charts drawn with [`crate::chart`]. Deterministic:
//! the same results files and scenes give the same bytes, which `render --check` relies on.

use crate::analysis::{curve_runs, figure_names, first_reaching, ResultsData, FAMILIES};
use crate::chart::{fraction_label, integer_label, steps_label, ticks, with_legend, Chart, Mark, RefLine, Series};
use crate::floorplan::{PlanCanvas, PlanStyle, Rgba, TEXT_COLOUR};
use crate::{style, Family, FigureError, LearningCurves, Method, PathRun, TaskGeometry, TaskRuns};
use sasavan_sim::Scene;
use std::collections::BTreeMap;
use std::sync::Arc;
use tiny_skia::{Color, Pixmap, PixmapPaint, Transform};

// The trajectory style is the one the viewer draws too (crate::style).
const fn rgb(c: style::Rgb) -> Rgba {
    Rgba::rgb(c[0], c[1], c[2])
}
const START: Rgba = rgb(style::START);
const GOAL: Rgba = rgb(style::GOAL);
const SHORTEST: Rgba = rgb(style::SHORTEST_PATH);
const PATH_DARK: Rgba = rgb(style::AGENT_PATHS[0].0);
const PATH_LIGHT: Rgba = rgb(style::AGENT_PATHS[0].1);
const AV_NAV: Rgba = rgb(style::method_colours_const(Method::AvNav).0);
const AV_NAV_LIGHT: Rgba = rgb(style::method_colours_const(Method::AvNav).1);
const SA2: Rgba = rgb(style::method_colours_const(Method::Sa2AvNav).0);
const SA2_LIGHT: Rgba = rgb(style::method_colours_const(Method::Sa2AvNav).1);
const REFERENCE: Rgba = Rgba::rgb(110, 110, 110);
/// The training budget's vertical line on the learning curves.
const BUDGET: Rgba = Rgba::rgb(40, 40, 40);
/// Colours of the sounds in the overlay figure, and their names for the caption.
const SOUND_COLOURS: [Rgba; 6] = crate::chart::CATEGORICAL;
const PX_PER_M: f32 = 30.0;
const GAP_PX: u32 = 8;

/// Loads a scene by family, split and scene id (the caller knows where scenes live: this crate
/// reads no files), or says why it cannot.
pub type SceneLoader<'a> = dyn FnMut(&str, &str, &str) -> Result<Scene, String> + 'a;

/// The scenes the tasks name, each loaded once through a [`SceneLoader`].
pub struct SceneCache<'a> {
    load: Box<SceneLoader<'a>>,
    scenes: BTreeMap<(Family, String), Arc<Scene>>,
}

impl<'a> SceneCache<'a> {
    pub fn new(load: impl FnMut(&str, &str, &str) -> Result<Scene, String> + 'a) -> SceneCache<'a> {
        SceneCache { load: Box::new(load), scenes: BTreeMap::new() }
    }

    fn get(&mut self, task: &TaskGeometry) -> Result<Arc<Scene>> {
        let key = (task.family, task.scene_id.clone());
        if let Some(s) = self.scenes.get(&key) {
            return Ok(s.clone());
        }
        let split = task.dataset.split('_').next().unwrap_or("test");
        let scene = (self.load)(task.family.name(), split, &task.scene_id).map_err(|reason| FigureError::Scene {
            episode_id: task.episode_id.clone(),
            scene_id: task.scene_id.clone(),
            reason,
        })?;
        let scene = Arc::new(scene);
        self.scenes.insert(key, scene.clone());
        Ok(scene)
    }
}

type Result<T, E = FigureError> = std::result::Result<T, E>;

fn method_colours(method: Method) -> (Rgba, Rgba) {
    let (solid, light) = style::method_colours(method);
    (rgb(solid), rgb(light))
}

/// How a path is drawn on a panel.
enum Stroke<'a> {
    /// The agent's path of Fig. 4 / 5: dark to light blue along the episode.
    Fading(&'a [[f32; 2]]),
    /// One colour (the overlay figure, one per sound).
    Solid(&'a [[f32; 2]], Rgba),
}

/// One floor plan with a task's shortest path, the given paths, start and goal, and a title.
fn task_panel(scene: &Scene, task: &TaskGeometry, strokes: &[Stroke], title: &str) -> Result<Pixmap> {
    let mut canvas = PlanCanvas::for_scene(scene, PX_PER_M)?;
    canvas.draw_scene(scene, &PlanStyle { nav_nodes: false, nav_edges: false, room_labels: false, scale_bar: true });
    canvas.draw_path(&task.shortest_path, SHORTEST, 5.0);
    for s in strokes {
        match s {
            Stroke::Fading(points) => {
                let n = points.len();
                for (k, seg) in points.windows(2).enumerate() {
                    let t = k as f32 / (n.saturating_sub(2)).max(1) as f32;
                    canvas.draw_path(seg, PATH_DARK.lerp(PATH_LIGHT, t), 3.0);
                }
            }
            Stroke::Solid(points, colour) => canvas.draw_path(points, *colour, 2.5),
        }
    }
    canvas.draw_marker(task.start, START, 6.0);
    canvas.draw_marker(task.goal, GOAL, 6.0);
    canvas.draw_text(6.0, 6.0, title, 2.0, TEXT_COLOUR);
    Ok(canvas.pixmap)
}

/// Panels in a grid (rows of equal cell size), white gaps between them.
fn grid(rows: Vec<Vec<Pixmap>>) -> Result<Pixmap> {
    let cell_w = rows.iter().flatten().map(Pixmap::width).max().unwrap_or(1);
    let cell_h = rows.iter().flatten().map(Pixmap::height).max().unwrap_or(1);
    let cols = rows.iter().map(Vec::len).max().unwrap_or(1) as u32;
    let w = cols * cell_w + (cols + 1) * GAP_PX;
    let h = rows.len() as u32 * cell_h + (rows.len() as u32 + 1) * GAP_PX;
    let mut out = Pixmap::new(w, h).ok_or(FigureError::Image("allocating the figure"))?;
    out.fill(Color::WHITE);
    for (r, row) in rows.iter().enumerate() {
        for (c, panel) in row.iter().enumerate() {
            let x = GAP_PX + c as u32 * (cell_w + GAP_PX);
            let y = GAP_PX + r as u32 * (cell_h + GAP_PX);
            out.draw_pixmap(x as i32, y as i32, panel.as_ref(), &PixmapPaint::default(), Transform::identity(), None);
        }
    }
    Ok(out)
}

/// The panel title's outcome word (the doc's table gives the SPL).
fn outcome(r: &PathRun) -> &'static str {
    if r.success {
        "OK"
    } else {
        "FAIL"
    }
}

/// A scene name without its family prefix (`apartment-test-00` → `test-00`), to fit a title.
fn short_scene(scene_id: &str) -> &str {
    scene_id.split_once('-').map_or(scene_id, |(_, rest)| rest)
}

fn sound_name(sound: &str) -> &str {
    sound.rsplit('/').next().unwrap_or(sound)
}

fn methods_of(runs: &[&PathRun]) -> Vec<Method> {
    let mut v: Vec<Method> = Vec::new();
    for r in runs {
        if !v.contains(&r.method) {
            v.push(r.method);
        }
    }
    v
}

/// Fig. 4: rows = methods, columns = sounds.
fn same_task_four_sounds(t: &TaskRuns, scenes: &mut SceneCache<'_>) -> Result<Pixmap> {
    let scene = scenes.get(&t.task)?;
    let runs: Vec<&PathRun> = t.runs.iter().collect();
    let mut rows = Vec::new();
    for m in methods_of(&runs) {
        let mut row = Vec::new();
        for r in t.runs.iter().filter(|r| r.method == m) {
            let title = format!("{} {} {}", m.figure_label(), sound_name(&r.sound), outcome(r));
            row.push(task_panel(&scene, &t.task, &[Stroke::Fading(&r.path)], &title)?);
        }
        rows.push(row);
    }
    grid(rows)
}

/// Fig. 5: rows = methods, columns = test scenes.
fn one_per_scene(tasks: &[TaskRuns], scenes: &mut SceneCache<'_>) -> Result<Pixmap> {
    let runs: Vec<&PathRun> = tasks.iter().flat_map(|t| &t.runs).collect();
    let mut rows = Vec::new();
    for m in methods_of(&runs) {
        let mut row = Vec::new();
        for t in tasks {
            let scene = scenes.get(&t.task)?;
            let strokes: Vec<Stroke> =
                t.runs.iter().filter(|r| r.method == m).map(|r| Stroke::Fading(&r.path)).collect();
            let result = t.runs.iter().find(|r| r.method == m).map(outcome).unwrap_or_default();
            let title = format!("{} {} {}", m.figure_label(), short_scene(&t.task.scene_id), result);
            row.push(task_panel(&scene, &t.task, &strokes, &title)?);
        }
        rows.push(row);
    }
    grid(rows)
}

/// The overlay figure: rows = methods, columns = example tasks, one colour per sound.
fn consistency_overlays(examples: &[TaskRuns], scenes: &mut SceneCache<'_>) -> Result<Pixmap> {
    let runs: Vec<&PathRun> = examples.iter().flat_map(|t| &t.runs).collect();
    let mut sounds: Vec<&str> = Vec::new();
    for r in &runs {
        if !sounds.contains(&r.sound.as_str()) {
            sounds.push(&r.sound);
        }
    }
    let colour = |sound: &str| {
        let k = sounds.iter().position(|s| *s == sound).unwrap_or(0);
        SOUND_COLOURS[k % SOUND_COLOURS.len()]
    };
    let mut rows = Vec::new();
    for m in methods_of(&runs) {
        let mut row = Vec::new();
        for t in examples {
            let scene = scenes.get(&t.task)?;
            let strokes: Vec<Stroke> =
                t.runs.iter().filter(|r| r.method == m).map(|r| Stroke::Solid(&r.path, colour(&r.sound))).collect();
            let title = format!("{} {} EP {}", m.figure_label(), short_scene(&t.task.scene_id), t.task.episode_id);
            row.push(task_panel(&scene, &t.task, &strokes, &title)?);
        }
        rows.push(row);
    }
    grid(rows)
}

/// A y range from 0 to a round value above every point (at least 0.1).
fn y_top(values: impl Iterator<Item = f64>) -> f64 {
    let max = values.filter(|v| v.is_finite()).fold(0.0, f64::max).max(0.1) * 1.1;
    let t = ticks(0.0, max, 5);
    let step = if t.len() > 1 { t[1] - t[0] } else { max };
    (max / step).ceil() * step
}

/// The Fig. 3 chart of `family` and whether it shows means over seeds (its legend differs).
fn learning_curves(c: &LearningCurves, family: Family) -> Result<Option<(Pixmap, bool)>> {
    let (av_curve, sa2_curve) = curve_runs(c, family);
    let (av, sa2) = (av_curve.as_ref().map(|m| &m.curve), sa2_curve.as_ref().map(|m| &m.curve));
    if av.is_none() && sa2.is_none() {
        return Ok(None);
    }
    let curves: Vec<_> = [&av_curve, &sa2_curve].into_iter().flatten().collect();
    let seeded = curves.iter().any(|m| m.is_mean());
    let runs: Vec<_> = [av, sa2].into_iter().flatten().collect();
    let every = || curves.iter().flat_map(|m| m.seeds.iter().flat_map(|r| r.test_unheard.iter().chain(&r.validation)));
    let max_x = every().map(|p| p.env_steps).max().unwrap_or(1);
    let top = y_top(every().map(|p| f64::from(p.spl)));
    let pts = |v: &[crate::CurvePoint]| v.iter().map(|p| (p.env_steps as f64, f64::from(p.spl))).collect();
    let mut series = Vec::new();
    for m in &curves {
        let (strong, light) = method_colours(m.curve.method);
        if seeded {
            // Each seed thin and light, then the mean over them thick on top.
            for r in &m.seeds {
                series.push(Series { points: pts(&r.test_unheard), colour: light, mark: Mark::Line });
            }
        } else {
            series.push(Series { points: pts(&m.curve.validation), colour: light, mark: Mark::Line });
        }
        series.push(Series { points: pts(&m.curve.test_unheard), colour: strong, mark: Mark::LineAndDots });
    }
    let mut hlines = Vec::new();
    let mut vlines = Vec::new();
    if let Some(av) = av {
        let best = av.test_unheard.iter().map(|p| f64::from(p.spl)).fold(f64::NAN, f64::max);
        // A best of 0 (no checkpoint succeeds) is no level to reach: no reference lines then.
        if best.is_finite() && best > 0.0 {
            hlines.push(RefLine { at: best, colour: REFERENCE, dashed: true });
            for r in &runs {
                if let Some(at) = first_reaching(r, best) {
                    vlines.push(RefLine { at: at as f64, colour: method_colours(r.method).0, dashed: true });
                }
            }
        }
    }
    if let Some(b) = runs.iter().find_map(|r| r.budget) {
        vlines.push(RefLine { at: b.env_steps as f64, colour: BUDGET, dashed: false });
    }
    let chart = Chart {
        width_px: 900,
        height_px: 420,
        x_range: (0.0, max_x.max(1) as f64),
        y_range: (0.0, top),
        series,
        hlines,
        vlines,
        x_label: steps_label,
        y_label: fraction_label,
    };
    Ok(Some((chart.draw()?, seeded)))
}

fn consistency_per_task(c: &crate::Consistency) -> Result<Pixmap> {
    let n = c.tasks.len();
    let offsets = [-0.12, 0.12];
    let mut series = Vec::new();
    let mut all = Vec::new();
    for (k, m) in c.methods.iter().enumerate() {
        let (strong, _) = method_colours(m.method);
        let dx = offsets[k % 2];
        let pts = |v: &[Option<f64>]| -> Vec<(f64, f64)> {
            v.iter().enumerate().filter_map(|(i, d)| d.map(|d| (i as f64 + 1.0 + dx, d))).collect()
        };
        let sounds = pts(&m.across_sounds_m);
        let seeds = pts(&m.across_seeds_m);
        all.extend(sounds.iter().chain(&seeds).map(|p| p.1));
        series.push(Series { points: seeds, colour: strong, mark: Mark::Rings });
        series.push(Series { points: sounds, colour: strong, mark: Mark::Dots });
    }
    let chart = Chart {
        width_px: 900,
        height_px: 360,
        x_range: (0.5, n as f64 + 0.5),
        y_range: (0.0, y_top(all.into_iter())),
        series,
        hlines: Vec::new(),
        vlines: Vec::new(),
        x_label: integer_label,
        y_label: fraction_label,
    };
    Ok(chart.draw()?)
}

/// Every figure the data supports, as (file name, PNG bytes), in a fixed order.
pub fn draw_all(data: &ResultsData, scenes: &mut SceneCache<'_>) -> Result<Vec<(String, Vec<u8>)>> {
    let mut out = Vec::new();
    let mut push = |name: String, pixmap: Pixmap| -> Result<()> {
        let bytes =
            pixmap.encode_png().map_err(|e| FigureError::Encode { name: name.clone(), reason: e.to_string() })?;
        out.push((name, bytes));
        Ok(())
    };
    if let Some(c) = &data.curves {
        for (family, _) in FAMILIES {
            if let Some((p, seeded)) = learning_curves(c, family)? {
                let (test, each) = if seeded { ("MEAN TEST", "EACH SEED") } else { ("TEST", "VAL") };
                let legend = [
                    (format!("AV-NAV {test}"), AV_NAV),
                    (format!("AV-NAV {each}"), AV_NAV_LIGHT),
                    (format!("SA2 {test}"), SA2),
                    (format!("SA2 {each}"), SA2_LIGHT),
                    ("AV-NAV BEST".into(), REFERENCE),
                    ("BUDGET".into(), BUDGET),
                ];
                let legend: Vec<(&str, Rgba)> = legend.iter().map(|(l, c)| (l.as_str(), *c)).collect();
                push(figure_names::learning_curves(family), with_legend(p, &legend)?)?;
            }
        }
    }
    if let Some(t) = &data.trajectories {
        if let Some(four) = &t.same_task_four_sounds {
            push(figure_names::SAME_TASK_FOUR_SOUNDS.into(), same_task_four_sounds(four, scenes)?)?;
        }
        if !t.one_per_test_scene.is_empty() {
            push(figure_names::ONE_PER_TEST_SCENE.into(), one_per_scene(&t.one_per_test_scene, scenes)?)?;
        }
        if !t.consistency_examples.is_empty() {
            push(figure_names::CONSISTENCY_OVERLAYS.into(), consistency_overlays(&t.consistency_examples, scenes)?)?;
        }
    }
    if let Some(c) = &data.consistency {
        let legend = [("AV-NAV", AV_NAV), ("SA2+AV-NAV", SA2)];
        push(figure_names::CONSISTENCY_PER_TASK.into(), with_legend(consistency_per_task(c)?, &legend)?)?;
    }
    Ok(out)
}
