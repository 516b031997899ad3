//! Floor-plan drawing with tiny-skia, shared by every command that draws a map (scenes,
//! trajectories, episodes).
//!
//! The plan is a top view: world +X points right and world +Z points down the image, so an
//! agent at yaw 0 (facing −Z) faces the top of the image. [`PlanCanvas::px_from_world`] is the
//! one world → pixel transform; everything drawn goes through it.

pub use crate::pixel_font::{draw_text_on, text_width_px, Rgba, TEXT_COLOUR};
use crate::FigureError;
use sasavan_sim::scene::{RoomKind, SolidSource};
use sasavan_sim::Scene;
use tiny_skia::{Color, FillRule, PathBuilder, Pixmap, Rect, Stroke, Transform};

pub const WALL_COLOUR: Rgba = Rgba::rgb(34, 34, 40);
pub const LINTEL_COLOUR: Rgba = Rgba::rgb(150, 150, 162);
pub const NAV_NODE_COLOUR: Rgba = Rgba::rgb(30, 90, 200);
pub const NAV_EDGE_COLOUR: Rgba = Rgba(80, 110, 190, 110);
const BACKGROUND: Rgba = Rgba::rgb(255, 255, 255);
const LABEL_BACKING: Rgba = Rgba(255, 255, 255, 190);
const FURNITURE_LOW: Rgba = Rgba::rgb(222, 198, 160);
const FURNITURE_HIGH: Rgba = Rgba::rgb(92, 62, 38);

/// The floor tint of a room kind.
pub fn room_colour(kind: RoomKind) -> Rgba {
    match kind {
        RoomKind::LivingRoom => Rgba::rgb(250, 230, 200),
        RoomKind::Kitchen => Rgba::rgb(255, 244, 180),
        RoomKind::DiningRoom => Rgba::rgb(250, 212, 186),
        RoomKind::Bedroom => Rgba::rgb(206, 222, 250),
        RoomKind::Bathroom => Rgba::rgb(192, 236, 236),
        RoomKind::Office => Rgba::rgb(214, 240, 204),
        RoomKind::Corridor => Rgba::rgb(226, 226, 226),
        RoomKind::Hall => Rgba::rgb(236, 224, 242),
        RoomKind::Laundry => Rgba::rgb(206, 228, 246),
        RoomKind::Storage => Rgba::rgb(222, 212, 196),
        RoomKind::Other => Rgba::rgb(240, 240, 240),
    }
}

/// What [`PlanCanvas::draw_scene`] draws besides floors, walls and furniture.
#[derive(Clone, Copy, Debug)]
pub struct PlanStyle {
    pub nav_nodes: bool,
    pub nav_edges: bool,
    pub room_labels: bool,
    pub scale_bar: bool,
}

impl Default for PlanStyle {
    fn default() -> Self {
        PlanStyle { nav_nodes: true, nav_edges: true, room_labels: true, scale_bar: true }
    }
}

/// A pixmap showing a region of the floor, with its world → pixel transform.
pub struct PlanCanvas {
    pub pixmap: Pixmap,
    pub px_per_m: f32,
    /// World point `[x, z]` drawn at pixel `(margin_px, margin_px)`.
    origin_in_world: [f32; 2],
    margin_px: f32,
}

/// Margin around the scene, pixels; the bottom margin also holds the scale bar.
const MARGIN_PX: f32 = 24.0;
const BOTTOM_EXTRA_PX: f32 = 24.0;
/// Largest image side accepted, pixels (tiny-skia allocates width × height × 4 bytes).
const MAX_SIDE_PX: f32 = 16_384.0;

impl PlanCanvas {
    /// A white canvas framing `scene`'s bounds (plus its outer walls) at `px_per_m`.
    pub fn for_scene(scene: &Scene, px_per_m: f32) -> Result<PlanCanvas, FigureError> {
        let (lo, hi) = scene.bounds();
        let pad_m = 0.2;
        PlanCanvas::new([lo.x - pad_m, lo.y - pad_m], [hi.x + pad_m, hi.y + pad_m], px_per_m)
    }

    /// A white canvas framing the world rectangle `min`–`max` (`[x, z]`, metres).
    pub fn new(min_in_world: [f32; 2], max_in_world: [f32; 2], px_per_m: f32) -> Result<PlanCanvas, FigureError> {
        if !(px_per_m.is_finite() && px_per_m > 0.0) {
            return Err(FigureError::Canvas(format!("pixels per metre must be positive, got {px_per_m}")));
        }
        let w = (max_in_world[0] - min_in_world[0]) * px_per_m + 2.0 * MARGIN_PX;
        let h = (max_in_world[1] - min_in_world[1]) * px_per_m + 2.0 * MARGIN_PX + BOTTOM_EXTRA_PX;
        if !(w.is_finite() && h.is_finite() && w >= 1.0 && h >= 1.0 && w <= MAX_SIDE_PX && h <= MAX_SIDE_PX) {
            return Err(FigureError::Canvas(format!(
                "a {w:.0} × {h:.0} px image is out of range (at most {MAX_SIDE_PX} px a side); lower --px-per-m"
            )));
        }
        let mut pixmap =
            Pixmap::new(w.ceil() as u32, h.ceil() as u32).ok_or(FigureError::Image("allocating the image"))?;
        pixmap.fill(Color::from_rgba8(BACKGROUND.0, BACKGROUND.1, BACKGROUND.2, BACKGROUND.3));
        Ok(PlanCanvas { pixmap, px_per_m, origin_in_world: min_in_world, margin_px: MARGIN_PX })
    }

    /// Pixel coordinates `(column, row)` of a world floor point `[x, z]` (a glam `Vec2` works too).
    pub fn px_from_world(&self, point_in_world: impl Into<[f32; 2]>) -> (f32, f32) {
        let p = point_in_world.into();
        (
            (p[0] - self.origin_in_world[0]) * self.px_per_m + self.margin_px,
            (p[1] - self.origin_in_world[1]) * self.px_per_m + self.margin_px,
        )
    }

    /// Fills a closed polygon given in world coordinates.
    pub fn fill_polygon(&mut self, corners_in_world: &[[f32; 2]], colour: Rgba) {
        if let Some(path) = self.polygon_path(corners_in_world) {
            self.pixmap.fill_path(&path, &colour.paint(), FillRule::Winding, Transform::identity(), None);
        }
    }

    /// Outlines a closed polygon given in world coordinates.
    pub fn stroke_polygon(&mut self, corners_in_world: &[[f32; 2]], colour: Rgba, width_px: f32) {
        if let Some(path) = self.polygon_path(corners_in_world) {
            let stroke = Stroke { width: width_px, ..Stroke::default() };
            self.pixmap.stroke_path(&path, &colour.paint(), &stroke, Transform::identity(), None);
        }
    }

    fn polygon_path(&self, corners_in_world: &[[f32; 2]]) -> Option<tiny_skia::Path> {
        let mut pb = PathBuilder::new();
        for (i, &c) in corners_in_world.iter().enumerate() {
            let (x, y) = self.px_from_world(c);
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        pb.close();
        pb.finish()
    }

    /// Draws a polyline through world points, e.g. an agent's trajectory.
    pub fn draw_path(&mut self, points_in_world: &[[f32; 2]], colour: Rgba, width_px: f32) {
        if points_in_world.len() < 2 {
            return;
        }
        let mut pb = PathBuilder::new();
        for (i, &p) in points_in_world.iter().enumerate() {
            let (x, y) = self.px_from_world(p);
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width: width_px,
                line_cap: tiny_skia::LineCap::Round,
                line_join: tiny_skia::LineJoin::Round,
                ..Stroke::default()
            };
            self.pixmap.stroke_path(&path, &colour.paint(), &stroke, Transform::identity(), None);
        }
    }

    /// A filled disc at a world point, `radius_px` pixels, with a thin dark outline.
    pub fn draw_marker(&mut self, point_in_world: [f32; 2], colour: Rgba, radius_px: f32) {
        let (x, y) = self.px_from_world(point_in_world);
        if let Some(path) = PathBuilder::from_circle(x, y, radius_px) {
            self.pixmap.fill_path(&path, &colour.paint(), FillRule::Winding, Transform::identity(), None);
            let stroke = Stroke { width: 1.0, ..Stroke::default() };
            self.pixmap.stroke_path(&path, &WALL_COLOUR.paint(), &stroke, Transform::identity(), None);
        }
    }

    fn dot(&mut self, x: f32, y: f32, radius_px: f32, colour: Rgba) {
        if let Some(path) = PathBuilder::from_circle(x, y, radius_px) {
            self.pixmap.fill_path(&path, &colour.paint(), FillRule::Winding, Transform::identity(), None);
        }
    }

    fn rect_px(&mut self, x: f32, y: f32, w: f32, h: f32, colour: Rgba) {
        if let Some(rect) = Rect::from_xywh(x, y, w, h) {
            let mut paint = colour.paint();
            paint.anti_alias = false;
            self.pixmap.fill_rect(rect, &paint, Transform::identity(), None);
        }
    }

    /// Draws the whole plan: room floors tinted by kind, furniture shaded by height (darker is
    /// taller), the navigation graph, walls (dark) with lintels over door openings (light grey,
    /// so a door reads as a gap in the dark wall), room labels and a scale bar.
    pub fn draw_scene(&mut self, scene: &Scene, style: &PlanStyle) {
        for room in &scene.rooms {
            let (a, b) = (room.min, room.max);
            self.fill_polygon(&[[a.x, a.y], [b.x, a.y], [b.x, b.y], [a.x, b.y]], room_colour(room.kind));
        }
        for piece in &scene.file.furniture {
            let (a, b) = (piece.min, piece.max);
            let corners = [[a[0], a[1]], [b[0], a[1]], [b[0], b[1]], [a[0], b[1]]];
            let shade = FURNITURE_LOW.lerp(FURNITURE_HIGH, piece.height_m / 2.0);
            self.fill_polygon(&corners, shade);
            self.stroke_polygon(&corners, FURNITURE_HIGH, 1.0);
        }
        if style.nav_edges {
            let nav = &scene.nav;
            let mut pb = PathBuilder::new();
            for (k, node) in nav.nodes().iter().enumerate() {
                for m in nav.neighbours(sasavan_sim::NodeId(k as u32)) {
                    if m.index() > k {
                        let (x0, y0) = self.px_from_world(node.position);
                        let (x1, y1) = self.px_from_world(nav.position(m));
                        pb.move_to(x0, y0);
                        pb.line_to(x1, y1);
                    }
                }
            }
            if let Some(path) = pb.finish() {
                let stroke = Stroke { width: 1.0, ..Stroke::default() };
                self.pixmap.stroke_path(&path, &NAV_EDGE_COLOUR.paint(), &stroke, Transform::identity(), None);
            }
        }
        for solid in &scene.solids {
            let colour = match solid.source {
                SolidSource::Wall { .. } => WALL_COLOUR,
                SolidSource::Lintel { .. } => LINTEL_COLOUR,
                SolidSource::Furniture { .. } => continue,
            };
            let corners = solid.footprint.corners().map(|c| c.to_array());
            self.fill_polygon(&corners, colour);
        }
        if style.nav_nodes {
            let radius = (0.05 * self.px_per_m).clamp(1.2, 3.5);
            let positions: Vec<(f32, f32)> = scene.nav.nodes().iter().map(|n| self.px_from_world(n.position)).collect();
            for (x, y) in positions {
                self.dot(x, y, radius, NAV_NODE_COLOUR);
            }
        }
        if style.room_labels {
            for room in &scene.rooms {
                let label = room.kind.name().replace('_', " ").to_uppercase();
                let (x0, y0) = self.px_from_world(room.min);
                let (x1, y1) = self.px_from_world(room.max);
                let mut scale = 2.0;
                if text_width_px(&label, scale) > (x1 - x0) - 8.0 {
                    scale = 1.0;
                }
                if text_width_px(&label, scale) <= (x1 - x0) - 4.0 && 5.0 * scale <= (y1 - y0) - 4.0 {
                    let w = text_width_px(&label, scale);
                    let (x, y) = ((x0 + x1 - w) * 0.5, y0 + 6.0 + 0.1 * self.px_per_m);
                    // A light backing keeps the label readable over dark furniture.
                    self.rect_px(x - scale, y - scale, w + 2.0 * scale, 7.0 * scale, LABEL_BACKING);
                    self.draw_text(x, y, &label, scale, TEXT_COLOUR);
                }
            }
        }
        if style.scale_bar {
            self.draw_scale_bar();
        }
    }

    /// A bar of a round length (1, 2, 5, 10, … m) at the bottom left, labelled in metres.
    pub fn draw_scale_bar(&mut self) {
        let target_px = 120.0;
        let mut length_m = 1.0;
        for candidate in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0] {
            if candidate * self.px_per_m <= target_px {
                length_m = candidate;
            }
        }
        let length_px = length_m * self.px_per_m;
        let x = self.margin_px;
        let y = self.pixmap.height() as f32 - 16.0;
        self.rect_px(x, y, length_px, 4.0, WALL_COLOUR);
        self.rect_px(x, y - 4.0, 1.5, 12.0, WALL_COLOUR);
        self.rect_px(x + length_px - 1.5, y - 4.0, 1.5, 12.0, WALL_COLOUR);
        let label = format!("{length_m} M");
        self.draw_text(x + length_px + 8.0, y - 3.0, &label, 2.0, TEXT_COLOUR);
    }

    /// Writes text in the built-in 3 × 5 pixel font (upper case, digits, `. - _ : / ( ) % + =`),
    /// each font pixel `scale` pixels wide, with its top-left corner at `(x_px, y_px)`.
    pub fn draw_text(&mut self, x_px: f32, y_px: f32, text: &str, scale: f32, colour: Rgba) {
        draw_text_on(&mut self.pixmap, x_px, y_px, text, scale, colour);
    }

    /// The image as PNG bytes (the caller writes them; this crate reads and writes no files).
    pub fn png_bytes(&self) -> Result<Vec<u8>, FigureError> {
        self.pixmap
            .encode_png()
            .map_err(|e| FigureError::Encode { name: "the floor plan".into(), reason: e.to_string() })
    }
}
