// A policy trained and exported by PyTorch runs in the viewer, loaded the way a user loads one:
// `node torch_policy.test.mjs URL` (xtask starts the server; `cargo xtask test --only e2e`).
//
// The file is `crate/web/tests/fixtures/torch_ppo_tiny.onnx`, written by the PyTorch example
// (`crate/py/examples/torch_ppo.py`, issue 24) through `sasavan.onnx_contract`; its card is
// embedded in the ONNX file. Regenerate it with (torch installed in the venv):
//   python crate/py/examples/torch_ppo.py train --out /tmp/torch_tiny --updates 3 --num-envs 2 \
//     --num-steps 16 --hidden-size 32 --channels 8,16,16 --env-threads 1
//   python crate/py/examples/torch_ppo.py export --checkpoint /tmp/torch_tiny/latest.pt \
//     --out crate/web/tests/fixtures/torch_ppo_tiny.onnx --name "PyTorch PPO (tiny fixture)"
// It is 3 updates old: it walks (sampled actions) but does not solve the task, and this test asks
// only that the page loads it through "Load a policy", reads its card, runs it beside the
// oracle and draws its trajectory and its action probabilities.
import { e2eSetup, launch, pathPixels, runUntilWalked } from './browser.mjs';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const { base, artifacts, checks } = e2eSetup('torch_policy.test.mjs');
const { check } = checks;
const here = path.dirname(fileURLToPath(import.meta.url));
const file = path.join(here, '../../crate/web/tests/fixtures/torch_ppo_tiny.onnx');
const errorShown = (page) => page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);

const b = await launch();
const { page } = b;
const t0 = Date.now();
try {
  await page.goto(new URL('?models=fixtures/index.json', base).href);
  await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 60000 });
  check(!(await errorShown(page)), 'page loads without an error', await errorShown(page) || '');

  await page.setInputFiles('#model-file', { name: 'torch_ppo_tiny.onnx', mimeType: 'application/octet-stream', buffer: fs.readFileSync(file) });
  await page.waitForFunction(() => window.sasavan.agents.some((a) => a.key === 'torch_ppo_tiny.onnx') || !document.getElementById('error').hidden, null, { timeout: 60000 });
  check(!(await errorShown(page)), 'the PyTorch export loads through "Load a policy" without an error', await errorShown(page) || '');
  const info = await page.evaluate(() => {
    const a = window.sasavan.agents.find((x) => x.key === 'torch_ppo_tiny.onnx');
    return a && { label: a.label, kind: a.kind, checked: a.checked, model: a.info.card?.model, parameters: a.info.card?.parameters, notes: a.info.card?.notes ?? '' };
  });
  check(info?.kind === 'policy' && info.checked && info.model === 'av_nav', 'it is listed as a checked policy and its embedded model card is read', JSON.stringify(info));
  // Its card lists the 73 training sounds of the embedded bank (read from the envs it trained on),
  // so every embedded sound gets a heard / unheard mark for it, following the bank's split.
  const marks = await page.evaluate(() => {
    const a = window.sasavan.agents.find((x) => x.key === 'torch_ppo_tiny.onnx');
    const train = new Set(a.info.train_sounds ?? []);
    const out = { train: train.size, heard: 0, unheard: 0, wrong: [] };
    for (const s of window.sasavan.sounds.filter((x) => x.origin === 'embedded')) {
      const tag = document.querySelector(`#sound-list label[data-name="${CSS.escape(s.name)}"] .tag[data-model="${CSS.escape(a.label)}"]`);
      const mark = tag && ['heard', 'unheard', 'unknown'].find((c) => tag.classList.contains(c));
      const want = s.split === 'train' ? 'heard' : 'unheard';
      if (mark === want && train.has(s.name) === (want === 'heard')) out[want]++; else out.wrong.push(`${s.name}:${s.split}:${mark}`);
    }
    return out;
  });
  check(marks.train === 73 && marks.wrong.length === 0 && marks.heard === 73 && marks.unheard > 0, 'its card\'s training sounds mark every embedded sound heard or unheard for it', `${marks.train} training sounds; ${marks.heard} heard, ${marks.unheard} unheard${marks.wrong.length ? `; wrong: ${marks.wrong.slice(0, 5).join(', ')}` : ''}`);

  // Only the PyTorch policy and the oracle: the fixture policies are unchecked.
  for (const label of ['AV-Nav (tiny fixture)', 'SA² + AV-Nav (tiny fixture)']) {
    const box = page.locator('#agents label', { hasText: label }).first().locator('input');
    if (await box.isChecked()) await box.uncheck();
  }
  await page.check('#agents label:has-text("Oracle") input');
  await page.evaluate(() => { document.getElementById('speed').value = 60; });
  const torchSlot = await page.evaluate(() => window.sasavan.agents.find((a) => a.key === 'torch_ppo_tiny.onnx').slot);
  const running = await page.evaluate(() => window.sasavan.agents.filter((a) => a.checked).map((a) => a.label));
  check(running.length === 2, 'two agents checked: the PyTorch policy and the oracle', running.join(', '));
  const walked = await runUntilWalked(page, 2, { attempts: 8, timeout: 120000 });
  const torch = walked.get(info.label);
  check(Boolean(torch) && torch.pixelsAfter > torch.pixelsBefore + 40, 'the PyTorch policy walked and its trajectory is drawn on the map', torch ? `seed ${torch.seed}: ${torch.steps} steps over ${torch.nodes} nodes, ${torch.pixelsBefore} → ${torch.pixelsAfter} path-coloured pixels` : `walked: ${[...walked.keys()].join(', ')}`);
  check(torchSlot === torch?.slot && (await pathPixels(page, torchSlot)) > 40, 'in its own colour');
  // Its action probabilities, from its own outputs: pick it in the panels and read them back.
  await page.selectOption('#selected-agent', { label: info.label });
  const probs = await page.evaluate((key) => {
    const r = window.sasavan.runs.find((x) => x.agent.key === key);
    const p = r?.frame?.probs ?? r?.frame?.action_probs;
    const c = document.getElementById('probs');
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 3; i < px.length; i += 4) if (px[i] > 0) n++;
    return { p: p ? Array.from(p) : null, pixels: n };
  }, 'torch_ppo_tiny.onnx');
  const sum = probs.p ? probs.p.reduce((s, v) => s + v, 0) : NaN;
  check(probs.pixels > 100 && (probs.p === null || Math.abs(sum - 1) < 1e-4), 'its action probabilities are drawn (and sum to 1)', `${probs.pixels} pixels; ${probs.p ? probs.p.map((v) => v.toFixed(5)).join(' ') : 'not exposed'}`);
  await page.screenshot({ path: path.join(artifacts, 'torch-policy.png'), fullPage: true });
} catch (e) {
  checks.failures++;
  console.log(`FAIL - ${e.message}`);
  await page.screenshot({ path: path.join(artifacts, 'torch-policy-failure.png'), fullPage: true }).catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.join('\n'));
  await b.close();
}
console.log(`${checks.failures ? 'FAILED' : 'passed'}: PyTorch policy e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshot in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
