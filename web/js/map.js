// Top-down map in the SA² paper's trajectory style: start yellow, goal red, shortest path
// green, each agent's path fading from dark to light along time.

// The colours come from Rust (sasavan_results::style through crate/web's style_json), the same
// ones the results' figures draw with; `useStyle` installs them once the wasm module is up. The
// values below are only what a page without it would show.
/** Path colours per agent slot: [dark, light] RGB. Slot 0 is the paper's blue. */
export let PALETTES = [[[8, 48, 107], [150, 205, 250]]];
let COLOURS = { start: [250, 204, 21], goal: [220, 38, 38], shortestPath: [34, 160, 70] };

/** The slot of the "you" run (walk it yourself): its own colours, whatever the agent count. */
export const YOU_SLOT = 100;
let YOU_PALETTE = [[122, 1, 119], [247, 104, 161]]; // magenta

/** Installs the shared trajectory style (`JSON.parse(wasm.style_json())`). */
export function useStyle(style) {
  PALETTES = style.agent_paths;
  YOU_PALETTE = style.you_path;
  COLOURS = { start: style.start, goal: style.goal, shortestPath: style.shortest_path };
}

export function palette(slot) {
  return slot === YOU_SLOT ? YOU_PALETTE : PALETTES[slot % PALETTES.length];
}

const css = (c) => `rgb(${c.join(',')})`;

/** The task's colours as CSS: {start, goal, shortestPath} (for legends). */
export function taskColours() {
  return { start: css(COLOURS.start), goal: css(COLOURS.goal), shortestPath: css(COLOURS.shortestPath) };
}

function mix(a, b, t) {
  return `rgb(${a.map((v, i) => Math.round(v + (b[i] - v) * t)).join(',')})`;
}

/** World (x, z) ↔ canvas transform that fits the scene with a margin, keeping the aspect. */
export function makeTransform(map, width, height, margin = 12) {
  const [x0, z0] = map.min, [x1, z1] = map.max;
  const scale = Math.min((width - 2 * margin) / (x1 - x0), (height - 2 * margin) / (z1 - z0));
  const ox = margin + ((width - 2 * margin) - (x1 - x0) * scale) / 2;
  const oy = margin + ((height - 2 * margin) - (z1 - z0) * scale) / 2;
  return {
    scale,
    toCanvas: ([x, z]) => [ox + (x - x0) * scale, oy + (z - z0) * scale],
    toWorld: (cx, cy) => [x0 + (cx - ox) / scale, z0 + (cy - oy) / scale],
  };
}

function poly(ctx, tf, corners) {
  ctx.beginPath();
  corners.forEach((c, i) => {
    const [x, y] = tf.toCanvas(c);
    if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  });
  ctx.closePath();
}

export function drawScene(ctx, tf, map, { nodes = false } = {}) {
  const { width, height } = ctx.canvas;
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, width, height);
  for (const r of map.rooms) {
    const [ax, ay] = tf.toCanvas(r.min), [bx, by] = tf.toCanvas(r.max);
    ctx.fillStyle = '#eeeae2';
    ctx.fillRect(ax, ay, bx - ax, by - ay);
  }
  ctx.fillStyle = '#b9b2a6';
  for (const f of map.furniture) { poly(ctx, tf, f.corners); ctx.fill(); }
  ctx.fillStyle = '#e2ddd3';
  for (const l of map.lintels) { poly(ctx, tf, l); ctx.fill(); }
  ctx.fillStyle = '#2b2b2b';
  for (const w of map.walls) { poly(ctx, tf, w); ctx.fill(); }
  if (nodes) {
    ctx.fillStyle = 'rgba(0,0,0,0.18)';
    for (const n of map.nodes) {
      const [x, y] = tf.toCanvas(n);
      ctx.fillRect(x - 1, y - 1, 2, 2);
    }
  }
}

export function drawShortestPath(ctx, tf, flat) {
  if (!flat || flat.length < 4) return;
  ctx.strokeStyle = css(COLOURS.shortestPath);
  ctx.lineWidth = Math.max(2, tf.scale * 0.08);
  ctx.lineJoin = 'round';
  ctx.beginPath();
  for (let i = 0; i < flat.length; i += 2) {
    const [x, y] = tf.toCanvas([flat[i], flat[i + 1]]);
    if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  }
  ctx.stroke();
}

/** An agent's path, segment by segment from dark (early) to light (late), offset a little per
 * slot so overlapping agents stay visible. */
export function drawAgentPath(ctx, tf, flat, slot, { width } = {}) {
  if (!flat || flat.length < 2) return;
  const [dark, light] = palette(slot);
  const off = (slot % 3 - 1) * Math.min(3, tf.scale * 0.05);
  const pts = [];
  for (let i = 0; i < flat.length; i += 2) {
    const p = tf.toCanvas([flat[i], flat[i + 1]]);
    const last = pts[pts.length - 1];
    if (!last || last[0] !== p[0] + off || last[1] !== p[1] + off) pts.push([p[0] + off, p[1] + off]);
  }
  ctx.lineWidth = width ?? Math.max(2.5, tf.scale * 0.1);
  ctx.lineCap = 'round';
  for (let i = 1; i < pts.length; i++) {
    ctx.strokeStyle = mix(dark, light, pts.length > 2 ? (i - 1) / (pts.length - 2) : 0);
    ctx.beginPath();
    ctx.moveTo(...pts[i - 1]);
    ctx.lineTo(...pts[i]);
    ctx.stroke();
  }
}

export function drawAgentPose(ctx, tf, position, quarterTurns, slot) {
  const [x, y] = tf.toCanvas(position);
  // Heading: quarter turns counter-clockwise about +Y from facing -Z; on the map (x right,
  // z down) forward is (-sin, -cos).
  const a = quarterTurns * Math.PI / 2;
  const fx = -Math.sin(a), fy = -Math.cos(a);
  const r = Math.max(6, tf.scale * 0.25);
  ctx.fillStyle = mix(...palette(slot), 0);
  ctx.strokeStyle = '#fff';
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  ctx.moveTo(x + fx * r, y + fy * r);
  ctx.lineTo(x - fx * r * 0.6 - fy * r * 0.6, y - fy * r * 0.6 + fx * r * 0.6);
  ctx.lineTo(x - fx * r * 0.6 + fy * r * 0.6, y - fy * r * 0.6 - fx * r * 0.6);
  ctx.closePath();
  ctx.fill();
  ctx.stroke();
}

export function drawMarker(ctx, tf, position, fill, r) {
  const [x, y] = tf.toCanvas(position);
  ctx.fillStyle = fill;
  ctx.strokeStyle = '#000';
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  ctx.arc(x, y, r ?? Math.max(5, tf.scale * 0.22), 0, 2 * Math.PI);
  ctx.fill();
  ctx.stroke();
}

/** An AV-WaN agent's chosen waypoints (flat x, z pairs), as small diamonds in its slot's colour;
 * `current` (x, z), the one its planner is walking to, ringed. */
export function drawWaypointMarks(ctx, tf, flat, slot, current) {
  if (!flat || flat.length < 2) return;
  const [dark] = palette(slot);
  const r = Math.max(4, tf.scale * 0.14);
  ctx.lineWidth = 1.2;
  for (let i = 0; i < flat.length; i += 2) {
    const [x, y] = tf.toCanvas([flat[i], flat[i + 1]]);
    ctx.fillStyle = mix(dark, dark, 0);
    ctx.strokeStyle = '#fff';
    ctx.beginPath();
    ctx.moveTo(x, y - r); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r); ctx.lineTo(x - r, y);
    ctx.closePath();
    ctx.fill(); ctx.stroke();
  }
  if (current) {
    const [x, y] = tf.toCanvas(current);
    ctx.strokeStyle = mix(dark, dark, 0);
    ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(x, y, r * 1.9, 0, 2 * Math.PI); ctx.stroke();
  }
}

/** The whole task picture: scene, shortest path, agent paths (with an AV-WaN agent's waypoint
 * marks, `r.marks`), start and goal on top. */
export function drawTask(canvas, map, task, runs, opts = {}) {
  const ctx = canvas.getContext('2d');
  const tf = makeTransform(map, canvas.width, canvas.height, opts.margin ?? 12);
  drawScene(ctx, tf, map, opts);
  if (task) drawShortestPath(ctx, tf, task.shortestPath);
  for (const r of runs) drawAgentPath(ctx, tf, r.trajectory, r.slot, opts);
  for (const r of runs) if (r.marks?.length) drawWaypointMarks(ctx, tf, r.marks, r.slot, r.frame?.waypoint?.target);
  if (task) {
    drawMarker(ctx, tf, task.start, css(COLOURS.start));
    drawMarker(ctx, tf, task.goal, css(COLOURS.goal));
  }
  if (!opts.noPose) for (const r of runs) if (r.frame) drawAgentPose(ctx, tf, r.frame.position, r.frame.quarter_turns, r.slot);
  return tf;
}
