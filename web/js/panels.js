// The per-step panels: depth image, left/right spectrograms, source direction (predicted vs
// true), action probabilities and value; for AV-WaN agents the waypoint probabilities over the
// 9 × 9 lattice and the geometric and acoustic maps of the decision.

const ACTIONS = ['STOP', 'FORWARD', 'LEFT', 'RIGHT'];

function viridis(t) {
  // A compact viridis approximation (5 stops), t in [0, 1].
  const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  t = Math.min(1, Math.max(0, t)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(t)), f = t - i;
  return stops[i].map((v, k) => v + (stops[i + 1][k] - v) * f);
}

/** Draws an H×W image of values (scaled to [lo, hi]) into `canvas`, row 0 at the top unless
 * `flipY`. `get(row, col)` returns a value. */
function drawImage(canvas, h, w, get, lo, hi, colour, flipY = false) {
  const off = document.createElement('canvas');
  off.width = w; off.height = h;
  const octx = off.getContext('2d');
  const img = octx.createImageData(w, h);
  const span = hi - lo || 1;
  for (let r = 0; r < h; r++) {
    for (let c = 0; c < w; c++) {
      const v = (get(r, c) - lo) / span;
      const [R, G, B] = colour(v);
      const o = ((flipY ? h - 1 - r : r) * w + c) * 4;
      img.data[o] = R; img.data[o + 1] = G; img.data[o + 2] = B; img.data[o + 3] = 255;
    }
  }
  octx.putImageData(img, 0, 0);
  const ctx = canvas.getContext('2d');
  ctx.imageSmoothingEnabled = false;
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.drawImage(off, 0, 0, canvas.width, canvas.height);
}

export function drawDepth(canvas, data, shape) {
  const [h, w] = shape;
  const grey = (v) => { const g = 255 * Math.min(1, Math.max(0, v)); return [g, g, g]; };
  // Contrast-stretched to this image's range (near = dark, far = light).
  let lo = Infinity, hi = 0;
  for (const v of data) { hi = Math.max(hi, v); lo = Math.min(lo, v); }
  drawImage(canvas, h, w, (r, c) => data[r * w + c], Math.min(lo, hi - 1e-3), hi, grey);
}

export function drawSpectrograms(left, right, data, shape) {
  const [f, t, ch] = shape;
  let hi = 0;
  for (const v of data) hi = Math.max(hi, v);
  for (const [canvas, k] of [[left, 0], [right, 1]]) {
    drawImage(canvas, f, t, (r, c) => data[(r * t + c) * ch + k], 0, hi || 1, viridis, true);
  }
}

function arrow(ctx, cx, cy, dx, dy, len, colour, dashed) {
  ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = 3;
  ctx.setLineDash(dashed ? [5, 4] : []);
  const ex = cx + dx * len, ey = cy + dy * len;
  ctx.beginPath(); ctx.moveTo(cx, cy); ctx.lineTo(ex, ey); ctx.stroke();
  ctx.setLineDash([]);
  const a = Math.atan2(dy, dx);
  ctx.beginPath();
  ctx.moveTo(ex, ey);
  ctx.lineTo(ex - 10 * Math.cos(a - 0.4), ey - 10 * Math.sin(a - 0.4));
  ctx.lineTo(ex - 10 * Math.cos(a + 0.4), ey - 10 * Math.sin(a + 0.4));
  ctx.closePath(); ctx.fill();
}

/** Egocentric compass: the agent faces up. `[sin yaw, cos yaw, sin pitch]` with yaw measured
 * from straight ahead towards the left. */
export function drawCompass(canvas, target, predicted) {
  const ctx = canvas.getContext('2d');
  const { width: w, height: h } = canvas;
  ctx.clearRect(0, 0, w, h);
  const cx = w / 2, cy = h / 2, R = Math.min(w, h) / 2 - 14;
  ctx.strokeStyle = '#ccd'; ctx.lineWidth = 1;
  ctx.beginPath(); ctx.arc(cx, cy, R, 0, 2 * Math.PI); ctx.stroke();
  ctx.fillStyle = '#888'; ctx.font = '10px sans-serif'; ctx.textAlign = 'center';
  ctx.fillText('ahead', cx, 10); ctx.fillText('L', 6, cy + 3); ctx.fillText('R', w - 6, cy + 3);
  const dir = (v) => {
    const n = Math.hypot(v[0], v[1]);
    return n > 1e-6 ? [-v[0] / n, -v[1] / n, n] : null;
  };
  const t = target && dir(target);
  if (t) arrow(ctx, cx, cy, t[0], t[1], R, '#c0392b', false);
  const p = predicted && dir(predicted);
  if (p) arrow(ctx, cx, cy, p[0], p[1], R * Math.min(1, p[2]), '#1f5fa8', true);
  ctx.fillStyle = '#333'; ctx.textAlign = 'left';
  if (target) ctx.fillText(`pitch ${(Math.asin(Math.max(-1, Math.min(1, target[2]))) * 180 / Math.PI).toFixed(0)}°`, 4, h - 4);
  if (!predicted) { ctx.textAlign = 'right'; ctx.fillText('no predictor', w - 4, h - 4); }
}

export function drawProbs(canvas, probs, value, chosen) {
  const ctx = canvas.getContext('2d');
  const { width: w, height: h } = canvas;
  ctx.clearRect(0, 0, w, h);
  ctx.font = '11px sans-serif';
  if (!probs) {
    ctx.fillStyle = '#888';
    ctx.fillText(chosen ? `built-in agent: next ${chosen}` : '—', 8, 20);
    return;
  }
  const bw = (w - 20) / 4;
  probs.forEach((p, i) => {
    const bh = (h - 50) * p;
    ctx.fillStyle = ACTIONS[i] === (chosen || '').replace('MOVE_', '').replace('TURN_', '') ? '#1f5fa8' : '#9ecae1';
    ctx.fillRect(10 + i * bw + 4, h - 30 - bh, bw - 8, bh);
    ctx.fillStyle = '#333';
    ctx.textAlign = 'center';
    ctx.fillText(ACTIONS[i], 10 + i * bw + bw / 2, h - 16);
    ctx.fillText(p.toFixed(2), 10 + i * bw + bw / 2, h - 34 - bh);
  });
  ctx.textAlign = 'left';
  ctx.fillText(`value ${value == null ? '—' : value.toFixed(3)}`, 8, h - 2);
}

/** AV-WaN's decision: the probability of each of the 81 waypoints on the 9 × 9 lattice around the
 * agent (row 0 ahead, the centre STOP), the chosen one outlined. */
export function drawWaypointProbs(canvas, probs, chosen, value) {
  const ctx = canvas.getContext('2d');
  const { width: w, height: h } = canvas;
  ctx.clearRect(0, 0, w, h);
  ctx.font = '11px sans-serif';
  const side = 9, cell = Math.floor(Math.min(w - 70, h - 16) / side);
  const x0 = 4, y0 = 4;
  const hi = Math.max(...probs, 1e-9);
  for (let i = 0; i < side * side; i++) {
    const r = Math.floor(i / side), c = i % side;
    const [R, G, B] = viridis(probs[i] / hi);
    ctx.fillStyle = `rgb(${R}, ${G}, ${B})`;
    ctx.fillRect(x0 + c * cell, y0 + r * cell, cell - 1, cell - 1);
  }
  const centre = (side * side - 1) / 2;
  ctx.strokeStyle = '#fff'; ctx.lineWidth = 1;
  ctx.strokeRect(x0 + 4 * cell + 2, y0 + 4 * cell + 2, cell - 5, cell - 5);
  if (chosen != null) {
    ctx.strokeStyle = '#e3262b'; ctx.lineWidth = 2;
    ctx.strokeRect(x0 + (chosen % side) * cell, y0 + Math.floor(chosen / side) * cell, cell - 1, cell - 1);
  }
  ctx.fillStyle = '#333'; ctx.textAlign = 'left';
  const tx = x0 + side * cell + 6;
  ctx.fillText('ahead ↑', tx, 14);
  ctx.fillText(`STOP ${probs[centre].toFixed(2)}`, tx, 32);
  if (chosen != null) ctx.fillText(`pick ${probs[chosen].toFixed(2)}`, tx, 48);
  ctx.fillStyle = '#888';
  ctx.fillText('max', tx, 70);
  ctx.fillText(hi.toFixed(2), tx, 84);
  ctx.fillText(`value ${value == null ? '—' : value.toFixed(3)}`, tx, h - 4);
}

/** AV-WaN's maps at the decision, both egocentric with the agent at the centre facing up: the
 * geometric map (`g × g × 2`: obstacle dark, explored light, unseen grey) and the acoustic map
 * (`a × a` intensities, viridis over its own range). */
export function drawMaps(geoCanvas, acousticCanvas, gm, am, g, a) {
  drawImage(geoCanvas, g, g, (r, c) => {
    const o = (r * g + c) * 2;
    return gm[o] > 0.5 ? 0 : gm[o + 1] > 0.5 ? 1 : 0.6;
  }, 0, 1, (v) => { const k = 40 + 200 * v; return [k, k, k + (v > 0.9 ? 10 : 0)]; });
  let hi = 0;
  for (const v of am) hi = Math.max(hi, v);
  drawImage(acousticCanvas, a, a, (r, c) => am[r * a + c], 0, hi || 1, viridis);
  for (const canvas of [geoCanvas, acousticCanvas]) {
    const ctx = canvas.getContext('2d');
    const cx = canvas.width / 2, cy = canvas.height / 2;
    ctx.fillStyle = '#e3262b';
    ctx.beginPath(); ctx.moveTo(cx, cy - 6); ctx.lineTo(cx + 4, cy + 4); ctx.lineTo(cx - 4, cy + 4); ctx.closePath(); ctx.fill();
  }
}

/** Lines of text in a panel (an agent with no probabilities to draw). */
export function drawNote(canvas, lines) {
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.font = '11px sans-serif'; ctx.fillStyle = '#555'; ctx.textAlign = 'left';
  lines.forEach((l, i) => ctx.fillText(l, 8, 20 + 16 * i));
}
