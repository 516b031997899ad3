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
    const { PALETTES } = await import('./js/map.js');
    const [d, l] = PALETTES[slot];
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

