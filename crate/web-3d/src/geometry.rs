//! [`SceneGeometry`]: what the 3D view draws of a scene, as plain data. The main module
//! (sasavan-web's `World::geometry_json`) writes it from a validated [`Scene`]; the 3D module
//! ([`crate::view3d::View3d::set_scene_json`]) reads it. The two are separate wasm modules that
//! share no memory, so the scene crosses between them as this JSON.

use sasavan_sim::scene::SolidSource;
use sasavan_sim::Scene;
use serde::{Deserialize, Serialize};

/// What a solid is, for its colour (and for the wall cut-away, which lowers walls only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolidKind {
    Wall,
    /// The wall piece above a door.
    Lintel,
    Furniture,
}

/// A vertical prism: a convex footprint (four corners, scene x and z) from `y0` to `y1` (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Solid {
    pub kind: SolidKind,
    pub corners: [[f32; 2]; 4],
    pub y0: f32,
    pub y1: f32,
}

/// A room's floor rectangle, scene x and z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Floor {
    pub min: [f32; 2],
    pub max: [f32; 2],
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneGeometry {
    /// The scene's bounds on the floor plane (x, z).
    pub min: [f32; 2],
    pub max: [f32; 2],
    pub ceiling_height_m: f32,
    pub floors: Vec<Floor>,
    pub solids: Vec<Solid>,
}

impl SceneGeometry {
    pub fn from_scene(scene: &Scene) -> SceneGeometry {
        let (min, max) = scene.bounds();
        let floors = scene.rooms.iter().map(|r| Floor { min: [r.min.x, r.min.y], max: [r.max.x, r.max.y] }).collect();
        let solids = scene
            .solids
            .iter()
            .map(|s| {
                let c = s.footprint.corners();
                Solid {
                    kind: match s.source {
                        SolidSource::Wall { .. } => SolidKind::Wall,
                        SolidSource::Lintel { .. } => SolidKind::Lintel,
                        SolidSource::Furniture { .. } => SolidKind::Furniture,
                    },
                    corners: [[c[0].x, c[0].y], [c[1].x, c[1].y], [c[2].x, c[2].y], [c[3].x, c[3].y]],
                    y0: s.y0,
                    y1: s.y1,
                }
            })
            .collect();
        SceneGeometry {
            min: [min.x, min.y],
            max: [max.x, max.y],
            ceiling_height_m: scene.ceiling_height_m(),
            floors,
            solids,
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Parses the JSON the main module wrote; the error names the field.
    pub fn from_json(text: &str) -> Result<SceneGeometry, String> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de)
            .map_err(|e| format!("scene geometry for the 3D view: {}: {}", e.path(), e.inner()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sasavan_sim::scene_gen::{generate_scene, Family, Split};

    #[test]
    fn geometry_round_trips_and_keeps_every_solid() {
        let file = generate_scene(Family::Apartment, Split::Test, 1);
        let json = sasavan_sim::scene::scene_file_to_json(&file);
        let scene = Scene::from_json(json.as_bytes(), "generated").expect("generated scenes validate");
        let g = SceneGeometry::from_scene(&scene);
        assert_eq!(g.solids.len(), scene.solids.len());
        assert_eq!(g.floors.len(), scene.rooms.len());
        assert!(g.solids.iter().any(|s| s.kind == SolidKind::Lintel), "doors have lintels");
        assert_eq!(SceneGeometry::from_json(&g.to_json()).expect("parses"), g);
        assert!(SceneGeometry::from_json("{\"min\": 1}").unwrap_err().contains("min"));
    }
}
