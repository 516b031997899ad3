// The viewer's exports, checked as a user gets them: `node export.test.mjs URL` (xtask starts the
// server; `cargo xtask test --only e2e`). Runs the fixture AV-Nav and the oracle to their end,
// then exports the runs as JSON (the schema of `sasavan-train eval --out`, one report per agent),
// the map as PNG and a WebM recording of the map and panels while the agents play, and parses
// each file.
import { e2eSetup, launch } from './browser.mjs';
import path from 'node:path';
import fs from 'node:fs';

const { base, artifacts, checks } = e2eSetup('export.test.mjs');
const { check } = checks;
const errorShown = (page) => page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);

const b = await launch();
const { page } = b;
const t0 = Date.now();
/** The last export's name and bytes (as numbers), after `click`. */
async function exported(click, ext) {
  await page.evaluate(() => { window.sasavan.lastExport = null; });
  await click();
  await page.waitForFunction((ext) => window.sasavan.lastExport?.name.endsWith(ext) || !document.getElementById('error').hidden, ext, { timeout: 60000 });
  return page.evaluate(async () => {
    const e = window.sasavan.lastExport;
    return e && { name: e.name, type: e.blob.type, bytes: Array.from(new Uint8Array(await e.blob.arrayBuffer())) };
  });
}
try {
  await page.goto(new URL('?models=fixtures/index.json', base).href);
  await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 60000 });
  check(!(await errorShown(page)), 'page loads without an error', await errorShown(page) || '');
  const box = page.locator('#agents label', { hasText: 'SA² + AV-Nav (tiny fixture)' }).first().locator('input');
  if (await box.isChecked()) await box.uncheck();
  await page.check('#agents label:has-text("Oracle") input');
  await page.evaluate(() => { document.getElementById('speed').value = 60; });

  const none = await exported(() => page.click('#export-json'), '.json');
  check(none === null && /no finished run/.test(await errorShown(page) || ''), 'exporting before any run has ended is an error that says why', await errorShown(page) || 'no error');
  await page.click('#error-close');

  await page.click('#run');
  await page.waitForFunction(() => window.sasavan.runs.length === 2 && window.sasavan.runs.every((r) => r.frame.done), null, { timeout: 180000 });
  const frames = await page.evaluate(() => window.sasavan.runs.map((r) => ({ label: r.agent.label, steps: r.frame.step, metrics: r.frame.metrics, trajectory: Array.from(r.trajectory) })));

  const json = await exported(() => page.click('#export-json'), '.json');
  const reports = JSON.parse(Buffer.from(json.bytes).toString('utf8'));
  fs.writeFileSync(path.join(artifacts, json.name), Buffer.from(json.bytes));
  const keys = ['policy', 'source', 'sounds', 'deterministic', 'episodes', 'mean', 'by_sound', 'baselines', 'records'];
  const matches = reports.map((r) => {
    const f = frames.find((x) => x.label === r.policy);
    const rec = r.records?.[0];
    return Boolean(f && rec && keys.every((k) => k in r) && r.episodes === 1 && rec.steps.length === f.steps
      && Object.keys(f.metrics).length > 0 && Object.entries(f.metrics).every(([k, v]) => rec.metrics[k] === v) && r.mean.success === f.metrics.success && rec.final_position.every((v, i) => v === f.trajectory[f.trajectory.length - 2 + i])
      && rec.steps.every((s, k) => s.position[0] === f.trajectory[2 * k] && s.position[1] === f.trajectory[2 * k + 1]));
  });
  if (!matches.every(Boolean)) console.log(JSON.stringify({ frames: frames.map((f) => ({ ...f, trajectory: f.trajectory.slice(0, 6) })), first: reports.map((r) => ({ metrics: r.records[0].metrics, steps: r.records[0].steps.slice(0, 2), final: r.records[0].final_position })) }));
  check(reports.length === 2 && matches.every(Boolean), 'runs export as JSON in the eval --out schema: one report per agent, its steps, path and the simulator\'s metrics', `${json.name}: ${reports.map((r) => `${r.policy} ${r.records[0].steps.length} steps SR ${r.mean.success}`).join('; ')}`);

  const png = await exported(() => page.click('#export-png'), '.png');
  const pngOk = png && png.type === 'image/png' && [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a].every((v, i) => png.bytes[i] === v);
  if (png) fs.writeFileSync(path.join(artifacts, png.name), Buffer.from(png.bytes));
  check(pngOk && png.bytes.length > 1000, 'the map exports as a PNG file', png ? `${png.name}, ${png.bytes.length} bytes` : 'nothing');

  // Record while the agents play again, then stop.
  await page.evaluate(() => { document.getElementById('speed').value = 8; });
  await page.click('#record');
  await page.click('#run');
  await page.click('#play');
  await page.waitForTimeout(3000);
  const webm = await exported(() => page.click('#record'), '.webm');
  const ebml = webm && [0x1a, 0x45, 0xdf, 0xa3].every((v, i) => webm.bytes[i] === v);
  if (webm) fs.writeFileSync(path.join(artifacts, webm.name), Buffer.from(webm.bytes));
  check(Boolean(ebml) && webm.bytes.length > 2000, 'a recording of the map and panels is a non-empty WebM file (EBML header)', webm ? `${webm.name}, ${webm.bytes.length} bytes` : (await errorShown(page)) || 'nothing');
} catch (e) {
  checks.failures++;
  console.log(`FAIL - ${e.message}`);
  await page.screenshot({ path: path.join(artifacts, 'export-failure.png'), fullPage: true }).catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.join('\n'));
  await b.close();
}
console.log(`${checks.failures ? 'FAILED' : 'passed'}: export e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; files in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
