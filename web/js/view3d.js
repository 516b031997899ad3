// The 3D tab: the current scene, start/goal, shortest path, every agent's trajectory and its
// current pose, drawn by the 3D module's View3d (wgpu: WebGPU first, WebGL2 when WebGPU is
// unavailable; `?gfx=webgl2` forces WebGL2, `?gfx=webgpu` refuses the fallback). The 3D module
// (pkg/sasavan_web_3d.js, crate/web-3d) is a separate wasm file fetched the first time the tab
// opens, so the rest of the page never waits for wgpu. Orbit camera: drag to rotate, wheel to
// zoom, double-click to reset; the cut-away box lowers the walls. Redraws only on change.

import { palette } from './map.js';

const DEFAULT_YAW = 0.6, DEFAULT_PITCH = 1.0;

/** Wires the 3D tab to `state` (app.js's state). Returns `show(visible)` for the tab switcher. */
export function setupView3d(state, prefer) {
  const $ = (id) => document.getElementById(id);
  const canvas = $('view3d');
  const label = $('view3d-backend');
  const message = $('view3d-message');
  const cam = { yaw: DEFAULT_YAW, pitch: DEFAULT_PITCH, dist: null };
  let view = null, starting = null, visible = false, frame = 0;
  let shown = { world: null, task: null, paths: '', poses: '' };
  let dirty = true;
  const frameMs = [];
  let posesOn = true;

  const fail = (text) => {
    message.textContent = text;
    message.hidden = false;
    label.textContent = '3D view: unavailable';
    canvas.hidden = true;
  };

  async function start() {
    let module;
    try {
      label.textContent = '3D view: loading the 3D module…';
      module = await import('../pkg/sasavan_web_3d.js');
      await module.default();
    } catch (e) {
      fail(`The 3D module (pkg/sasavan_web_3d.js) could not be loaded: this bundle may have been built without it (xtask web::VIEW3D). ${e?.message ?? e}`);
      return;
    }
    fitCanvas();
    try {
      view = await module.View3d.create(canvas, prefer);
    } catch (e) {
      fail(`The 3D view needs WebGPU or WebGL2, and neither works in this browser: ${e?.message ?? e}`);
      return;
    }
    label.textContent = `3D view: ${view.backend()}`;
    window.sasavanView3d.backend = view.backend();
    view.set_cutaway($('view3d-cutaway').checked);
  }
  $('view3d-cutaway').onchange = () => { if (view) { view.set_cutaway($('view3d-cutaway').checked); dirty = true; } };

  function fitCanvas() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; dirty = true; }
  }

  /** Pushes the scene, task and trajectories into the view when they changed. */
  function sync() {
    if (!view || !state.world) return;
    if (shown.world !== state.world) {
      view.set_scene_json(state.world.geometry_json());
      shown = { world: state.world, task: null, paths: '', poses: '' };
      cam.dist = view.default_distance();
      dirty = true;
    }
    const task = state.task;
    // The runs as the timeline shows them (app.js: state.shown), else as they are.
    const runs = state.shown ?? state.runs;
    if (task && shown.task !== task) {
      view.set_markers(task.start[0], task.start[1], task.goal[0], task.goal[1]);
      shown.task = task;
      shown.paths = '';
      shown.poses = '';
    }
    const key = runs.map((r) => `${r.slot}:${r.trajectory.length}`).join(',') + `|${task?.index}`;
    if (key !== shown.paths) {
      const lengths = new Uint32Array(runs.map((r) => r.trajectory.length / 2));
      const flat = new Float32Array(lengths.reduce((a, n) => a + 2 * n, 0));
      const colours = new Float32Array(6 * runs.length);
      let at = 0;
      runs.forEach((r, k) => {
        flat.set(r.trajectory, at);
        at += r.trajectory.length;
        const [d, l] = palette(r.slot);
        colours.set([...d, ...l].map((v) => v / 255), 6 * k);
      });
      view.set_trajectories(flat, lengths, colours, task?.shortestPath ?? new Float32Array());
      shown.paths = key;
      dirty = true;
    }
    // Each agent where it stands now (the frame's pose), in its palette's dark colour.
    const poses = posesOn ? runs.map((r) => [r.frame.position?.[0], r.frame.position?.[1], r.frame.heading_deg]) : [];
    const poseKey = JSON.stringify(poses);
    if (poseKey !== shown.poses && poses.every((p) => p.every(Number.isFinite))) {
      const rgb = (posesOn ? runs : []).flatMap((r) => palette(r.slot)[0].map((v) => v / 255));
      view.set_agents(new Float32Array(poses.flat()), new Float32Array(rgb));
      shown.poses = poseKey;
      dirty = true;
    }
  }

  function loop() {
    frame = 0;
    if (!visible || !view) return;
    fitCanvas();
    sync();
    if (dirty) {
      const t = performance.now();
      try {
        view.render(cam.yaw, cam.pitch, cam.dist ?? view.default_distance());
      } catch (e) {
        fail(`3D rendering failed (${view.backend()}): ${e?.message ?? e}`);
        return;
      }
      frameMs.push(performance.now() - t);
      if (frameMs.length > 200) frameMs.shift();
      const sorted = [...frameMs].sort((a, b) => a - b);
      $('view3d-frame').textContent = `frame ${sorted[sorted.length >> 1].toFixed(2)} ms (median CPU time)`;
      dirty = false;
    }
    frame = requestAnimationFrame(loop);
  }

  // Orbit camera.
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener('pointerup', () => { drag = null; });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    cam.yaw -= (e.clientX - drag.x) * 0.01;
    cam.pitch = Math.min(1.55, Math.max(0.05, cam.pitch + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
    dirty = true;
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    if (cam.dist === null) return;
    cam.dist = Math.min(200, Math.max(1, cam.dist * Math.exp(e.deltaY * 0.001)));
    dirty = true;
  }, { passive: false });
  canvas.addEventListener('dblclick', () => {
    cam.yaw = DEFAULT_YAW; cam.pitch = DEFAULT_PITCH; cam.dist = view?.default_distance() ?? null; dirty = true;
  });
  window.addEventListener('resize', () => { dirty = true; });

  // For the e2e test and the console: the backend, frame times, and a pixel readback of the
  // current view through an offscreen texture (the same draw as the canvas).
  window.sasavanView3d = {
    backend: null,
    frameMs,
    ready: () => starting,
    setCamera(yaw, pitch) { cam.yaw = yaw; cam.pitch = pitch; dirty = true; },
    showPoses(on) { posesOn = on; shown.poses = ''; dirty = true; },
    resetCamera() { cam.yaw = DEFAULT_YAW; cam.pitch = DEFAULT_PITCH; cam.dist = view?.default_distance() ?? null; dirty = true; },
    async readPixels() {
      await starting;
      if (!view) return null;
      sync();
      const px = await view.read_pixels(cam.yaw, cam.pitch, cam.dist ?? view.default_distance());
      return { width: canvas.width, height: canvas.height, pixels: px };
    },
  };

  return async function show(on) {
    visible = on;
    if (!on) { if (frame) cancelAnimationFrame(frame); frame = 0; return; }
    if (!starting) starting = start();
    await starting;
    dirty = true;
    if (!frame) loop();
  };
}
