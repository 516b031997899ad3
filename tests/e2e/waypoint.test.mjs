// An AV-WaN policy runs in the viewer beside the others: `node waypoint.test.mjs URL` (xtask
// starts the server; `cargo xtask test --only e2e`).
//
// The file is `crate/web/tests/fixtures/tiny_av_wan.onnx` (4 updates of configs/smoke_av_wan.toml,
// not trained to be good), loaded as a user loads one ("Load a policy"). The test asks that the
// page tells it is AV-WaN from its inputs, plays its waypoint decisions out one primitive step at
// a time on the oracle's time axis, draws its chosen waypoints on the map, shows the 9 × 9
// waypoint distribution and the geometric and acoustic maps of each decision (also at an earlier
// step of the timeline), and exports its decisions with its steps. Then the Direction Follower's
// file (`crate/web/tests/fixtures/tiny_df.onnx`: `df train` on configs/smoke.toml for one epoch,
// then `df export`) loads and runs the same way.
import { e2eSetup, launch, openViewer } from './browser.mjs';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const { base, artifacts, checks } = e2eSetup('waypoint.test.mjs');
const { check } = checks;
const here = path.dirname(fileURLToPath(import.meta.url));
const file = path.join(here, '../../crate/web/tests/fixtures/tiny_av_wan.onnx');
const errorShown = (page) => page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);
const KEY = 'tiny_av_wan.onnx';

const b = await launch();
const { page } = b;
const t0 = Date.now();
try {
  const loadError = await openViewer(page, new URL('?models=fixtures/index.json', base).href);
  check(!loadError, 'page loads without an error', loadError);

  await page.setInputFiles('#model-file', { name: KEY, mimeType: 'application/octet-stream', buffer: fs.readFileSync(file) });
  await page.waitForFunction((key) => window.sasavan.agents.some((a) => a.key === key) || !document.getElementById('error').hidden, KEY, { timeout: 60000 });
  check(!(await errorShown(page)), 'an AV-WaN export loads through "Load a policy" without an error', await errorShown(page) || '');
  const info = await page.evaluate((key) => {
    const a = window.sasavan.agents.find((x) => x.key === key);
    return a && { label: a.label, backbone: a.info.backbone, model: a.info.card?.model, dims: a.info.dims };
  }, KEY);
  check(info?.backbone === 'av_wan' && info.dims?.geometric_map_side === 200, 'the page tells an AV-WaN policy from its inputs (maps) and reads its contract', JSON.stringify(info));

  for (const label of ['AV-Nav (tiny fixture)', 'SA² + AV-Nav (tiny fixture)']) {
    const box = page.locator('#agents label', { hasText: label }).first().locator('input');
    if (await box.isChecked()) await box.uncheck();
  }
  await page.check('#agents label:has-text("Oracle") input');
  await page.evaluate(() => { document.getElementById('speed').value = 60; });
  await page.click('#run');
  await page.waitForFunction(() => window.sasavan.runs.length === 2 && window.sasavan.runs.every((r) => r.frame.done) || !document.getElementById('error').hidden, null, { timeout: 180000 });
  check(!(await errorShown(page)), 'AV-WaN and the oracle run to their end', await errorShown(page) || '');
  const run = await page.evaluate((key) => {
    const r = window.sasavan.runs.find((x) => x.agent.key === key);
    const report = JSON.parse(r.run.report_json('AV-WaN', 'test', 'heard', false));
    return {
      slot: r.slot, steps: r.frame.step, points: r.trajectory.length / 2, decisions: r.frame.waypoint.decisions,
      marks: Array.from(r.run.waypoint_marks()), backbone: r.frame.backbone,
      recordSteps: report.records[0].steps.length, waypoints: report.records[0].waypoints.map((w) => w.primitive_steps),
    };
  }, KEY);
  check(run.backbone === 'av_wan' && run.points === run.steps + 1 && run.recordSteps === run.steps,
    'its path has one point a primitive step, as every agent\'s does (one time axis)', `${run.steps} steps, ${run.points} points, ${run.recordSteps} records`);
  check(run.decisions > 0 && run.waypoints.length === run.decisions && run.waypoints.reduce((s, n) => s + n, 0) === run.steps && run.marks.length === 2 * run.decisions,
    'its report lists each decision with the primitive steps the planner took for it, and each has a mark', `${run.decisions} decisions: ${run.waypoints.join(' ')}`);

  // The marks on the map: each chosen waypoint is a diamond in the agent's dark colour.
  const onMap = await page.evaluate(async (key) => {
    const { makeTransform, palette } = await import('./js/map.js');
    const r = window.sasavan.runs.find((x) => x.agent.key === key);
    const c = document.getElementById('map');
    const tf = makeTransform(window.sasavan.map, c.width, c.height, 12);
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const [dark] = palette(r.slot);
    const marks = Array.from(r.run.waypoint_marks());
    let hits = 0;
    for (let i = 0; i < marks.length; i += 2) {
      const [x, y] = tf.toCanvas([marks[i], marks[i + 1]]).map(Math.round);
      const o = (y * c.width + x) * 4;
      if (Math.abs(px[o] - dark[0]) + Math.abs(px[o + 1] - dark[1]) + Math.abs(px[o + 2] - dark[2]) < 30) hits++;
    }
    return { hits, marks: marks.length / 2 };
  }, KEY);
  check(onMap.hits >= Math.ceil(onMap.marks / 2), 'its chosen waypoints are drawn on the map in its colour', `${onMap.hits} of ${onMap.marks} marks found at their places`);

  // The panels for AV-WaN: the waypoint distribution and both maps.
  await page.selectOption('#selected-agent', { label: info.label });
  const panels = await page.evaluate(() => {
    const inked = (id) => {
      const c = document.getElementById(id);
      const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const colours = new Set();
      for (let i = 0; i < px.length; i += 4 * 7) if (px[i + 3] > 0) colours.add(`${px[i]},${px[i + 1]},${px[i + 2]}`);
      return colours.size;
    };
    const shown = [...document.querySelectorAll('.waypoint-panel')].every((f) => !f.hidden && f.offsetParent !== null);
    return { shown, caption: document.getElementById('probs-caption').textContent, probs: inked('probs'), geo: inked('geo-map'), acoustic: inked('acoustic-map') };
  });
  check(panels.shown && /waypoint probabilities/.test(panels.caption) && panels.probs > 5, 'the panels show its 9 × 9 waypoint probabilities', JSON.stringify(panels));
  check(panels.geo >= 3 && panels.acoustic >= 2, 'and the geometric and acoustic maps it decided on', `${panels.geo} / ${panels.acoustic} colours`);

  // The timeline: at step 1 its maps are the start's (less explored) and only the first mark shows.
  const early = await page.evaluate((key) => {
    const r = window.sasavan.runs.find((x) => x.agent.key === key);
    const explored = (gm) => { let n = 0; for (let i = 1; i < gm.length; i += 2) n += gm[i]; return n; };
    return { start: explored(r.run.geometric_map(1)), end: explored(r.run.geometric_map(undefined)), marks: r.run.waypoint_marks(1).length / 2 };
  }, KEY);
  check(early.start < early.end && early.marks === 1, 'the timeline shows each step\'s maps and the waypoints chosen by then', JSON.stringify(early));
  await page.evaluate(() => { document.getElementById('timeline').value = 1; document.getElementById('timeline').dispatchEvent(new Event('input')); });
  const drawnEarly = await page.evaluate(() => document.getElementById('frame-info').textContent);
  check(/^step 1, 1 waypoint decisions/.test(drawnEarly), 'the panels follow the timeline to step 1', drawnEarly);

  await page.screenshot({ path: path.join(artifacts, 'waypoint.png'), fullPage: true });

  // The Direction Follower's one file (`sasavan-train df export`: DoA network + card) loads and
  // runs the same way.
  const DF = 'tiny_df.onnx';
  await page.setInputFiles('#model-file', { name: DF, mimeType: 'application/octet-stream', buffer: fs.readFileSync(path.join(here, '../../crate/web/tests/fixtures', DF)) });
  await page.waitForFunction((key) => window.sasavan.agents.some((a) => a.key === key) || !document.getElementById('error').hidden, DF, { timeout: 60000 });
  const dfInfo = await page.evaluate((key) => window.sasavan.agents.find((x) => x.key === key)?.info?.backbone, DF);
  check(!(await errorShown(page)) && dfInfo === 'direction_follower', 'a Direction Follower file loads through "Load a policy" and is told apart', `${dfInfo} ${(await errorShown(page)) || ''}`);
  await page.evaluate((key) => {
    for (const l of document.querySelectorAll('#agents label')) {
      const box = l.querySelector('input');
      const keep = l.textContent.includes(key) || l.textContent.includes('Oracle');
      if (box.checked !== keep) box.click();
    }
  }, DF);
  await page.click('#run');
  await page.waitForFunction(() => window.sasavan.runs.length === 2 && window.sasavan.runs.every((r) => r.frame.done) || !document.getElementById('error').hidden, null, { timeout: 180000 });
  const dfRun = await page.evaluate((key) => {
    const r = window.sasavan.runs.find((x) => x.agent.key === key);
    return r && { backbone: r.frame.backbone, steps: r.frame.step, decisions: r.frame.waypoint.decisions, marks: r.run.waypoint_marks().length / 2, compass: r.frame.location_predicted };
  }, DF);
  check(dfRun?.backbone === 'direction_follower' && dfRun.decisions > 0 && dfRun.marks === dfRun.decisions && dfRun.compass?.some((v) => v !== 0),
    'it runs to its end beside the oracle, a waypoint a decision from its DoA estimate (shown in the compass)', JSON.stringify(dfRun));
} catch (e) {
  checks.failures++;
  console.log(`FAIL - ${e.message}`);
  await page.screenshot({ path: path.join(artifacts, 'waypoint-failure.png'), fullPage: true }).catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.join('\n'));
  await b.close();
}
console.log(`${checks.failures ? 'FAILED' : 'passed'}: waypoint e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; files in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
