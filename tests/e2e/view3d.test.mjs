// End-to-end test of the 3D tab (wgpu) in Debian's Chromium: `node view3d.test.mjs URL`
// (`cargo xtask test --only e2e` runs it after viewer.test.mjs). Three launches:
//   1. the GPU flags of browser.mjs, `gfx` unset       → must pick WebGPU;
//   2. the same flags, `?gfx=webgl2`                    → must use WebGL2;
//   3. no `--enable-unsafe-webgpu` (no WebGPU adapter)  → must fall back to WebGL2 by itself.
// Each one walks the shortest-path oracle on a task, opens the 3D tab and reads the view's
// pixels back (an offscreen render of the same frame): the scene's walls, the oracle's
// trajectory (its palette gradient) and its pose (a post in its dark colour) must be on screen,
// dragging must turn the camera, the cut-away must lower the walls and the timeline scrubbed
// back must shorten the path. The 3D module is a
// separate wasm file: it must not be fetched before the tab opens.
// Screenshots go to $E2E_ARTIFACTS (default target/e2e-artifacts) as 6-view3d-*.png.
import { FLAGS, e2eSetup, launch } from './browser.mjs';
import path from 'node:path';

const { base, artifacts, checks } = e2eSetup('view3d.test.mjs');
const { check } = checks;

/** Background / wall / oracle-path pixel counts of the 3D view, and a digest of the image. */
async function census(page, slot) {
  return page.evaluate(async (slot) => {
    const { palette } = await import('./js/map.js');
    const shot = await window.sasavanView3d.readPixels();
    if (!shot) return null;
    const px = shot.pixels;
    const bg = [18, 20, 28]; // BACKGROUND_RGB in crate/web-3d/src/view3d.rs × 255
    const [d, l] = palette(slot);
    const seg = l.map((v, i) => v - d[i]);
    const len2 = seg.reduce((s, v) => s + v * v, 0);
    let background = 0, wall = 0, trajectory = 0, agent = 0, digest = 0;
    for (let i = 0; i < px.length; i += 4) {
      const r = px[i], g = px[i + 1], b = px[i + 2];
      digest = (digest * 31 + r * 7 + g * 3 + b) % 1000000007;
      if (Math.abs(r - bg[0]) <= 3 && Math.abs(g - bg[1]) <= 3 && Math.abs(b - bg[2]) <= 3) { background++; continue; }
      const v = [r - d[0], g - d[1], b - d[2]];
      const t = Math.max(0, Math.min(1, (v[0] * seg[0] + v[1] * seg[1] + v[2] * seg[2]) / len2));
      if (Math.hypot(v[0] - t * seg[0], v[1] - t * seg[1], v[2] - t * seg[2]) < 6) {
        // The pose post is the dark end, shaded by its faces' lighting: count it apart.
        if (t < 0.02) agent++; else trajectory++;
        continue;
      }
      if (r > b + 25 && r > 60 && g / r > 0.75 && g / r < 0.98 && b > 0.55 * r) wall++;
    }
    return { width: shot.width, height: shot.height, total: px.length / 4, background, wall, trajectory, agent, digest };
  }, slot);
}

async function scenario(name, flags, query, expectBackend) {
  const b = await launch(flags);
  const { page, logs } = b;
  const before = checks.failures;
  try {
    await page.goto(new URL(`?models=fixtures/index.json${query}`, base).href);
    await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 60000 });
    // Only the oracle: it always walks to the goal, so there is a trajectory to see.
    for (const box of await page.$$('#agents input[type=checkbox]')) await box.uncheck();
    await page.check('#agents label:has-text("Oracle") input');
    const slot = await page.evaluate(() => window.sasavan.agents.find((a) => a.key === 'shortest-path').slot);
    await page.evaluate(() => { document.getElementById('speed').value = 60; });
    await page.click('#run');
    await page.waitForFunction(() => window.sasavan.runs.length === 1 && window.sasavan.runs[0].frame.done, null, { timeout: 120000 });

    const fetched3d = () => page.evaluate(() => performance.getEntriesByType('resource').filter((e) => e.name.includes('sasavan_web_3d')).map((e) => e.name.replace(/^.*\//, '')));
    const early = await fetched3d();
    check(early.length === 0, `${name}: the 3D module is not fetched before the 3D tab opens`, early.join(', ') || 'nothing fetched');
    await page.click('.tabs button[data-tab=view3d]');
    await page.waitForFunction(() => window.sasavanView3d.backend || !document.getElementById('view3d-message').hidden, null, { timeout: 60000 });
    const label = await page.textContent('#view3d-backend');
    const message = await page.evaluate(() => { const m = document.getElementById('view3d-message'); return m.hidden ? '' : m.textContent; });
    check(label === `3D view: ${expectBackend}` && !message, `${name}: the 3D tab uses ${expectBackend} and says so`, `${label}${message ? `; ${message}` : ''}`);

    const first = await census(page, slot);
    check(first && first.background < first.total * 0.9 && first.wall > first.total / 100,
      `${name}: the scene is drawn (walls on screen, not all background)`, JSON.stringify(first));
    check(first && first.trajectory > 40, `${name}: the oracle's trajectory is drawn in its colours`, `${first?.trajectory} pixels`);
    const late = await fetched3d();
    check(late.some((f) => f.endsWith('_bg.wasm')), `${name}: the 3D module was fetched when the tab opened`, late.join(', '));
    // The agent's current pose: an unlit post in the oracle's dark colour. Hide the poses
    // (trajectory kept) and those pixels must go.
    await page.evaluate(() => window.sasavanView3d.showPoses(false));
    const without = await census(page, slot);
    await page.evaluate(() => window.sasavanView3d.showPoses(true));
    check(first && without && first.agent - without.agent > 30,
      `${name}: the agent's current pose is drawn (a post in its colour)`, `${first?.agent} dark-colour pixels with the pose, ${without?.agent} without`);
    // Wall cut-away at a low camera pitch: fewer wall pixels.
    await page.evaluate(() => window.sasavanView3d.setCamera(0.6, 0.35));
    const low = await census(page, slot);
    await page.check('#view3d-cutaway');
    const cut = await census(page, slot);
    check(low && cut && cut.wall * 2 < low.wall, `${name}: the wall cut-away lowers the walls`, `wall pixels ${low?.wall} → ${cut?.wall}`);
    await page.screenshot({ path: path.join(artifacts, `6-view3d-${name}-cutaway.png`), fullPage: true });
    await page.uncheck('#view3d-cutaway');
    await page.evaluate(() => window.sasavanView3d.resetCamera());
    await page.waitForTimeout(300); // let a few frames reach the canvas
    await page.screenshot({ path: path.join(artifacts, `6-view3d-${name}.png`), fullPage: true });

    // Drag to orbit: the image must change.
    const box = await page.locator('#view3d').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 150, box.y + box.height / 2 + 40, { steps: 5 });
    await page.mouse.up();
    await page.mouse.wheel(0, -300);
    const turned = await census(page, slot);
    check(turned && turned.digest !== first.digest && turned.wall > 0, `${name}: drag and wheel move the camera`, `digest ${first?.digest} → ${turned?.digest}`);
    await page.screenshot({ path: path.join(artifacts, `6-view3d-${name}-orbit.png`), fullPage: true });
    // The timeline (app.js): scrubbed back to half the run the view shows part of the path,
    // and back at the live end the whole path again.
    const scrub = (to) => page.evaluate((to) => { const t = document.getElementById('timeline'); t.value = to === 'end' ? t.max : Math.floor(t.max / 2); t.dispatchEvent(new Event('input')); }, to);
    await page.evaluate(() => window.sasavanView3d.resetCamera());
    await page.waitForTimeout(300);
    const whole = await census(page, slot);
    await scrub('half');
    await page.waitForTimeout(300);
    const part = await census(page, slot);
    await scrub('end');
    await page.waitForTimeout(300);
    const again = await census(page, slot);
    check(whole && part && again && part.trajectory > 0 && part.trajectory < whole.trajectory * 0.9 && again.trajectory === whole.trajectory,
      `${name}: the 3D view follows the timeline (part of the path at half the run, then all of it again)`, `trajectory pixels ${whole?.trajectory} → ${part?.trajectory} → ${again?.trajectory}`);
    const frame = await page.evaluate(() => { const f = [...window.sasavanView3d.frameMs].sort((a, b) => a - b); return { frames: f.length, median_ms: f[f.length >> 1] }; });
    console.log(`${name}: render() ${JSON.stringify(frame)}`);
    const err = await page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);
    check(!err, `${name}: no error banner`, err || '');
  } catch (e) {
    checks.failures++;
    console.log(`FAIL - ${name}: ${e.message}`);
    await page.screenshot({ path: path.join(artifacts, `6-view3d-${name}-failure.png`) }).catch(() => {});
  } finally {
    if (checks.failures > before) console.log(logs.join('\n'));
    await b.close();
  }
}

const t0 = Date.now();
await scenario('webgpu', FLAGS, '', 'WebGPU');
await scenario('webgl2', FLAGS, '&gfx=webgl2', 'WebGL2');
await scenario('webgl2-fallback', FLAGS.filter((f) => f !== '--enable-unsafe-webgpu'), '', 'WebGL2');
console.log(`${checks.failures ? 'FAILED' : 'passed'}: 3D view e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshots in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
