// Launching Debian's Chromium through playwright-core (never a downloaded browser), with the
// flags this machine kind needs: no sandbox as root, no background networking (the network is
// closed), SwiftShader for WebGL2/WebGPU, autoplay allowed for the realtime AudioContext.
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
export const FLAGS = [
  '--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage',
  '--enable-unsafe-webgpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--autoplay-policy=no-user-gesture-required',
];

/** A fresh browser profile started with `flags`; `close()` removes it. */
export async function launch(flags = FLAGS) {
  const udd = fs.mkdtempSync(path.join(os.tmpdir(), 'sasavan-pw-'));
  const ctx = await chromium.launchPersistentContext(udd, {
    executablePath: CHROMIUM, headless: true, args: flags, viewport: { width: 1400, height: 1000 },
  });
  const page = ctx.pages()[0] || await ctx.newPage();
  const logs = [];
  page.on('console', (m) => logs.push(`[console.${m.type()}] ${m.text()}`));
  page.on('pageerror', (e) => logs.push(`[pageerror] ${e.message}`));
  return {
    page, logs,
    async close() { await ctx.close(); fs.rmSync(udd, { recursive: true, force: true }); },
  };
}

/** The command line of an e2e script (`node NAME URL`), the screenshot folder
 * ($E2E_ARTIFACTS, default target/e2e-artifacts, created) and a `check` that prints one
 * ok/FAIL line and counts failures (`checks.failures`). */
export function e2eSetup(name) {
  const base = process.argv[2];
  if (!base) { console.error(`usage: node ${name} http://127.0.0.1:PORT/`); process.exit(2); }
  const artifacts = process.env.E2E_ARTIFACTS || 'target/e2e-artifacts';
  fs.mkdirSync(artifacts, { recursive: true });
  const checks = { failures: 0 };
  checks.check = (ok, what, detail = '') => {
    console.log(`${ok ? 'ok  ' : 'FAIL'} - ${what}${detail ? ` (${detail})` : ''}`);
    if (!ok) checks.failures++;
  };
  return { base, artifacts, checks };
}

/** Pixels of `canvasSelector` (index `nth`) whose colour lies on agent slot `slot`'s
 * dark → light gradient (within a small RGB distance). */
export async function pathPixels(page, slot, canvasSelector = '#map', nth = 0) {
  return page.evaluate(async ({ slot, canvasSelector, nth }) => {
    const { palette } = await import('./js/map.js');
    const [d, l] = palette(slot);
    const c = document.querySelectorAll(canvasSelector)[nth];
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    const seg = l.map((v, i) => v - d[i]);
    const len2 = seg.reduce((s, v) => s + v * v, 0);
    for (let i = 0; i < px.length; i += 4) {
      const v = [px[i] - d[0], px[i + 1] - d[1], px[i + 2] - d[2]];
      const t = Math.max(0, Math.min(1, (v[0] * seg[0] + v[1] * seg[1] + v[2] * seg[2]) / len2));
      const e = Math.hypot(v[0] - t * seg[0], v[1] - t * seg[1], v[2] - t * seg[2]);
      if (e < 10) n++;
    }
    return n;
  }, { slot, canvasSelector, nth });
}

/** Runs every checked agent to the end with seeds 1, 11, … until `want` agents have walked (left
 * their start node; at most `attempts` tries); returns a Map label → {slot, steps, nodes, success,
 * pixelsBefore, pixelsAfter, seed} of the try where each first walked, the pixels being its
 * trajectory colour on the map before and after that run. */
export async function runUntilWalked(page, want, { attempts = 6, timeout = 240000 } = {}) {
  const walked = new Map();
  for (let attempt = 0; attempt < attempts && walked.size < want; attempt++) {
    await page.fill('#seed', String(1 + 10 * attempt));
    await page.dispatchEvent('#seed', 'change');
    await page.waitForFunction(() => window.sasavan.runs.length > 0);
    const slots = await page.evaluate(() => window.sasavan.runs.map((r) => r.slot));
    const before = {};
    for (const k of slots) before[k] = await pathPixels(page, k);
    await page.click('#run');
    await page.waitForFunction((n) => window.sasavan.runs.length === n && window.sasavan.runs.every((r) => r.frame.done), slots.length, { timeout });
    const runs = await page.evaluate(() => window.sasavan.runs.map((r) => {
      const pts = new Set();
      for (let i = 0; i < r.trajectory.length; i += 2) pts.add(`${r.trajectory[i]},${r.trajectory[i + 1]}`);
      return { label: r.agent.label, slot: r.slot, steps: r.frame.step, nodes: pts.size, success: r.frame.metrics.success };
    }));
    for (const r of runs) {
      if (walked.has(r.label) || r.nodes < 2) continue;
      walked.set(r.label, { ...r, pixelsBefore: before[r.slot], pixelsAfter: await pathPixels(page, r.slot), seed: 1 + 10 * attempt });
    }
  }
  return walked;
}

/** What of the page sticks out sideways at the current viewport: the document's overflow past
 * the window and each `selectors` element's overflow past the right edge of its tab box (CSS
 * px, 0 = fits; an element's own sideways scrolling counts too). A viewer that makes people scroll sideways to read its metrics is broken. */
export async function sidewaysOverflow(page, selectors) {
  return page.evaluate((selectors) => {
    const out = { page: Math.max(0, document.documentElement.scrollWidth - window.innerWidth) };
    for (const sel of selectors) {
      const el = document.querySelector(sel);
      const box = el?.closest('.tab') ?? document.body;
      // Past the box, plus what the element hides behind its own sideways scroll bar.
      out[sel] = el ? Math.max(0, Math.round(el.getBoundingClientRect().right - box.getBoundingClientRect().right)) + Math.max(0, el.scrollWidth - el.clientWidth) : null;
    }
    return out;
  }, selectors);
}

/** Opens the viewer at `url` and waits until it has started (or shown an error); returns the
 * error text or '' . */
export async function openViewer(page, url, timeout = 60000) {
  // A fresh load even when only the hash differs from the page's URL.
  await page.goto('about:blank');
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout });
  return page.evaluate(() => (!document.getElementById('error').hidden && document.getElementById('error-text').textContent) || '');
}

/** Clicks the single-task map on navigation node `node` of the scene on screen. */
export async function clickMapNode(page, node) {
  const at = await page.evaluate(async (node) => {
    const { makeTransform } = await import('./js/map.js');
    const s = window.sasavan;
    const c = document.getElementById('map');
    const [cx, cy] = makeTransform(s.map, c.width, c.height).toCanvas(s.map.nodes[node]);
    const r = c.getBoundingClientRect();
    return { x: cx * r.width / c.width, y: cy * r.height / c.height };
  }, node);
  // Relative to the canvas, so Playwright scrolls it into view first.
  await page.locator('#map').click({ position: at });
}

/** The runs on screen: key → {step, done, trajectory (array), metrics}. */
export async function runsOnScreen(page) {
  return page.evaluate(() => Object.fromEntries(window.sasavan.runs.map((r) => [r.agent.key,
    { step: r.frame.step, done: r.frame.done, trajectory: Array.from(r.trajectory), metrics: r.frame.metrics }])));
}
