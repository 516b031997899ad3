//! wasm32 tests of the 3D module in headless Chromium, one per backend: the scene, a
//! trajectory and an agent are drawn with wgpu and read back through an offscreen texture.
//! Each test pins the backend it got, that wall pixels and trajectory pixels are on screen (the
//! trajectory's colour appears only once a trajectory is set), that the agent's pose shows, and
//! that the wall cut-away uncovers floor. WebGPU needs Chromium's SwiftShader Vulkan flags
//! (crate/web/webdriver.json, shared with the main module's tests); WebGL2 works without them.

#![cfg(all(target_arch = "wasm32", feature = "view"))]

use sasavan_sim::{NodeId, Scene};
use sasavan_web_3d::geometry::SceneGeometry;
use sasavan_web_3d::View3d;
use wasm_bindgen::JsCast;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const WIDTH: u32 = 200;
const HEIGHT: u32 = 150;
/// A saturated blue trajectory, dark → light: no scene surface is this blue.
const PATH_DARK_LIGHT: [f32; 6] = [0.05, 0.15, 0.6, 0.5, 0.65, 1.0];

fn canvas() -> web_sys::HtmlCanvasElement {
    let document = web_sys::window().and_then(|w| w.document()).expect("a document");
    let canvas: web_sys::HtmlCanvasElement =
        document.create_element("canvas").expect("canvas element").dyn_into().expect("an HtmlCanvasElement");
    canvas.set_width(WIDTH);
    canvas.set_height(HEIGHT);
    canvas
}

/// A saturated magenta agent: no scene surface is this colour either.
const AGENT_RGB: [f32; 3] = [0.9, 0.1, 0.9];

fn test_scene() -> Scene {
    use sasavan_sim::scene_gen::{generate_scene, Family, Split};
    let json = sasavan_sim::scene::scene_file_to_json(&generate_scene(Family::Apartment, Split::Test, 1));
    Scene::from_json(json.as_bytes(), "generated apartment-test-01").unwrap_or_else(|_| panic!("scene loads"))
}

/// Node positions (x, z) along a shortest path from node 0 to the last node.
fn shortest_path(scene: &Scene) -> Vec<f32> {
    let nav = &scene.nav;
    let goal = NodeId(nav.len() as u32 - 1);
    let hops = nav.hops_from(goal);
    let mut node = NodeId(0);
    let mut out = Vec::new();
    loop {
        let p = nav.position(node);
        out.extend([p.x, p.y]);
        let h = hops[node.index()];
        match nav.neighbours(node).find(|m| hops[m.index()] + 1 == h) {
            Some(next) if h > 0 => node = next,
            _ => break,
        }
    }
    out
}

#[derive(Debug, Default)]
struct Census {
    background: usize,
    wall: usize,
    path: usize,
    agent: usize,
}

fn census(pixels: &[u8]) -> Census {
    let bg = sasavan_web_3d::view3d::BACKGROUND_RGB.map(|c| (c * 255.0).round() as i32);
    let mut c = Census::default();
    for p in pixels.chunks_exact(4) {
        let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
        if (r - bg[0]).abs() <= 3 && (g - bg[1]).abs() <= 3 && (b - bg[2]).abs() <= 3 {
            c.background += 1;
        } else if b > r + 60 && b > g + 30 {
            c.path += 1;
        } else if r > g + 100 && b > g + 100 {
            c.agent += 1;
        } else if r > b + 25 && r > 60 && (0.75..0.98).contains(&(g as f32 / r as f32)) && b as f32 > 0.55 * r as f32 {
            // Wall sides and tops (beige, shaded); excludes furniture brown and the markers.
            c.wall += 1;
        }
    }
    c
}

async fn pixels(view: &mut View3d, yaw: f32, pitch: f32) -> Vec<u8> {
    let dist = view.default_distance();
    let value = wasm_bindgen_futures::JsFuture::from(view.read_pixels(yaw, pitch, dist)).await.expect("readback");
    js_sys::Uint8Array::new(&value).to_vec()
}

/// Sets up the scene, checks walls show and the trajectory colour is absent, then adds a
/// trajectory and checks it shows; also draws to the canvas itself.
async fn draws_walls_and_trajectory(prefer: &str, expect_backend: &str) {
    let scene = test_scene();
    let path = shortest_path(&scene);
    assert!(path.len() >= 8, "a path of a few steps: {path:?}");

    let mut view = View3d::create(canvas(), prefer)
        .await
        .unwrap_or_else(|e| panic!("View3d::create({prefer}) failed: {:?}", wasm_bindgen::JsValue::from(e)));
    assert_eq!(view.backend(), expect_backend);
    view.set_scene_json(&SceneGeometry::from_scene(&scene).to_json())
        .unwrap_or_else(|_| panic!("{expect_backend}: geometry accepted"));
    let (s, g) = ((path[0], path[1]), (path[path.len() - 2], path[path.len() - 1]));
    view.set_markers(s.0, s.1, g.0, g.1);

    let total = (WIDTH * HEIGHT) as usize;
    let oblique = pixels(&mut view, 0.6, 0.7).await;
    assert_eq!(oblique.len(), total * 4);
    let before = census(&oblique);
    assert!(before.wall > total / 50, "{expect_backend}: wall pixels drawn: {before:?}");
    assert!(before.background < total * 9 / 10, "{expect_backend}: the scene covers the view: {before:?}");
    assert_eq!(before.path, 0, "{expect_backend}: no trajectory yet: {before:?}");

    view.set_trajectories(&path, &[(path.len() / 2) as u32], &PATH_DARK_LIGHT, &[]);
    let top = census(&pixels(&mut view, 0.0, 1.55).await);
    assert!(top.path > 30, "{expect_backend}: trajectory pixels drawn (top-down): {top:?}");
    assert!(top.wall > total / 100, "{expect_backend}: wall tops drawn (top-down): {top:?}");
    assert_eq!(top.agent, 0, "{expect_backend}: no agent yet: {top:?}");

    let (ax, az) = (path[path.len() / 2 - 1], path[path.len() / 2]);
    view.set_agents(&[ax, az, 90.0], &AGENT_RGB);
    let with_agent = census(&pixels(&mut view, 0.0, 1.55).await);
    assert!(with_agent.agent > 20, "{expect_backend}: the agent's pose drawn: {with_agent:?}");

    // The cut-away lowers the walls: at a low pitch less wall side, more floor behind it.
    let low = census(&pixels(&mut view, 0.6, 0.35).await);
    view.set_cutaway(true);
    let cut = census(&pixels(&mut view, 0.6, 0.35).await);
    assert!(cut.wall * 2 < low.wall, "{expect_backend}: cut-away walls cover less: {low:?} -> {cut:?}");
    view.set_cutaway(false);

    view.render(0.6, 0.7, view.default_distance()).unwrap_or_else(|_| panic!("{expect_backend}: render to canvas"));
}

#[wasm_bindgen_test]
async fn webgl2_view_draws_walls_and_trajectory() {
    draws_walls_and_trajectory("webgl2", "WebGL2").await;
}

#[wasm_bindgen_test]
async fn webgpu_view_draws_walls_and_trajectory() {
    draws_walls_and_trajectory("webgpu", "WebGPU").await;
}
