// End-to-end test of the viewer in Debian's Chromium: `node viewer.test.mjs URL` (xtask starts
// the server and passes the URL; `cargo xtask test --only e2e`). Loads the page with the
// fixture policies, picks a scene and two sounds, runs both agents and checks that their
// trajectories are on the map canvas by reading its pixels, runs the across-sounds grid and a
// small batch evaluation, loads a broken scene and a broken model and sees the errors while the
// page stays usable. Screenshots go to $E2E_ARTIFACTS (default target/e2e-artifacts).
import { e2eSetup, launch, pathPixels, runUntilWalked, sidewaysOverflow } from './browser.mjs';
import path from 'node:path';

const { base, artifacts, checks } = e2eSetup('viewer.test.mjs');
const { check } = checks;

const errorShown = (page) => page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);
const shot = (page, name) => page.screenshot({ path: path.join(artifacts, `${name}.png`), fullPage: true });

const b = await launch();
const { page } = b;
const t0 = Date.now();
try {
  await page.goto(new URL('?models=fixtures/index.json', base).href);
  await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 60000 });
  check(!(await errorShown(page)), 'page loads without an error', await errorShown(page) || '');
  const agents = await page.evaluate(() => window.sasavan.agents.map((a) => `${a.label}:${a.kind}:${a.checked}`));
  check(agents.filter((a) => a.endsWith(':policy:true')).length === 2, 'both fixture policies are listed and checked', agents.join(', '));

  // A scene other than the first, and two sounds: one heard, one unheard.
  const scenes = await page.$$eval('#scene option', (os) => os.map((o) => o.value));
  await page.selectOption('#scene', scenes[1]);
  await page.waitForFunction((s) => window.sasavan.map?.name === s && window.sasavan.task, scenes[1]);
  check(true, `picked scene ${scenes[1]}`);
  // Heard / unheard per model: the marks must follow each policy's model card (the fixture
  // cards list no training sounds: "unknown", and the bank's split picks the two sounds).
  const sounds = await page.evaluate(() => {
    const pick = (cls, split) => (window.sasavan.sounds.find((s) => document.querySelector(`#sound-list label[data-name="${CSS.escape(s.name)}"]`)?.dataset.heard === cls)
      ?? window.sasavan.sounds.find((s) => s.origin === 'embedded' && split(s.split)))?.name;
    return [pick('heard', (x) => x === 'train'), pick('unheard', (x) => x !== 'train')];
  });
  const marks = await page.evaluate((names) => names.map((n) => {
    const l = document.querySelector(`#sound-list label[data-name="${CSS.escape(n)}"]`);
    const cls = (t) => ['heard', 'unheard', 'unknown'].find((c) => t.classList.contains(c));
    const tags = [...l.querySelectorAll('.tag[data-model]')].map((t) => `${t.dataset.model}=${cls(t)}`);
    const cards = window.sasavan.agents.filter((a) => a.kind === 'policy' && a.checked).map((a) => {
      const train = a.info.train_sounds ?? [];
      return `${a.label}=${train.length ? (train.includes(n) ? 'heard' : 'unheard') : 'unknown'}`;
    });
    return { n, tags: tags.join(','), cards: cards.join(',') };
  }), sounds);
  check(sounds.every(Boolean) && marks.every((m) => m.tags === m.cards && m.tags.split(',').length === 2), 'heard / unheard marks per model follow the model cards', marks.map((m) => `${m.n}: ${m.tags}`).join('; '));
  await page.click('#controls details summary');
  for (const s of sounds) await page.check(`#sound-list input[value="${s}"]`);
  await page.selectOption('#sound', sounds[0]);
  check((await page.textContent('#sound-count')) === '2', 'two sounds picked', sounds.join(' + '));

  // Both policies, sampled (the fixtures are barely trained; greedy they mostly turn on the
  // spot), plus the shortest-path oracle, which always walks. A policy that stops before its
  // first step forward gets another seed (at most 8 runs); every agent that walked must be on
  // the map in its own colour.
  check(!(await page.isChecked('#greedy')), 'actions are sampled by default, as the evaluation protocol does (greedy is an option)', 'greedy box unchecked at load');
  await page.check('#agents label:has-text("Oracle") input');
  await page.evaluate(() => { document.getElementById('speed').value = 60; });
  const walked = await runUntilWalked(page, 3, { attempts: 8, timeout: 120000 });
  for (const [label, r] of walked) {
    check(r.pixelsAfter > r.pixelsBefore + 40, `${label}: trajectory drawn on the map (pixels)`, `seed ${r.seed}: ${r.pixelsBefore} → ${r.pixelsAfter} path-coloured pixels; ${r.steps} steps over ${r.nodes} nodes`);
    if (label.startsWith('Oracle')) check(r.success === 1, 'the oracle reaches the goal');
  }
  await shot(page, '1-both-agents');
  const overflow = await sidewaysOverflow(page, ['#panels', '#run-table-wrap', '#map']);
  check(Object.values(overflow).every((px) => px === 0), 'the single-task tab fits the window: no sideways scrolling, panels and metrics table inside their box', JSON.stringify(overflow));
  // Narrower windows: side by side with a smaller map at 1280 px, the panels under the map at 1100.
  const wide = page.viewportSize();
  for (const width of [1280, 1100]) {
    await page.setViewportSize({ width, height: wide.height });
    const o = await sidewaysOverflow(page, ['#panels', '#run-table-wrap', '#map']);
    const sideBySide = await page.evaluate(() => document.getElementById('panels').getBoundingClientRect().top < document.getElementById('map').getBoundingClientRect().bottom);
    check(Object.values(o).every((px) => px === 0) && sideBySide === (width >= 1280), `at ${width} px the single-task tab still fits, panels ${width >= 1280 ? 'beside' : 'below'} the map`, `${JSON.stringify(o)}; panels beside the map: ${sideBySide}`);
  }
  await page.setViewportSize(wide);
  check(walked.size === 3, 'both policies and the oracle walked and were drawn', [...walked.keys()].join(', '));
  // The shortest path's colour is the figures' (sasavan_results::style, through wasm).
  const green = await page.evaluate(async () => {
    const { taskColours } = await import('./js/map.js');
    const [r, g, b] = taskColours().shortestPath.match(/\d+/g).map(Number);
    const c = document.getElementById('map');
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - r) < 8 && Math.abs(px[i + 1] - g) < 8 && Math.abs(px[i + 2] - b) < 8) n++;
    return { n, rgb: [r, g, b] };
  });
  check(green.n > 20 && green.rgb.join() === '34,160,70', 'shortest path drawn in the figures\' green', `${green.n} pixels of rgb(${green.rgb})`);
  const panels = await page.evaluate(() => ['depth', 'spec-left', 'compass', 'probs'].map((id) => {
    const c = document.getElementById(id);
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 3; i < px.length; i += 4) if (px[i] > 0) n++;
    return n;
  }));
  check(panels.every((n) => n > 100), 'depth, spectrogram, direction and probability panels drawn', panels.join(', '));

  // Audio through a realtime AudioContext (autoplay allowed by the launch flags).
  await page.click('#play-binaural');
  const audio = await page.evaluate(() => document.getElementById('status').textContent);
  check(audio.startsWith('playing') && !(await errorShown(page)), 'binaural sound plays at the agent pose', audio);

  // Across sounds: 2 agents × 2 sounds.
  await page.click('.tabs button[data-tab=across]');
  await page.click('#across-run');
  await page.waitForFunction(() => document.getElementById('across-bar').style.width === '100%' && (window.sasavan.across || []).filter((a) => 'divergence_m' in a).length === 3, null, { timeout: 180000 });
  const cells = await page.$$eval('canvas.across-map', (cs) => cs.length);
  const oracleSlot = await page.evaluate(() => window.sasavan.agents.find((a) => a.key === 'shortest-path').slot);
  const oraclePixels = [await pathPixels(page, oracleSlot, 'canvas.across-map', 4), await pathPixels(page, oracleSlot, 'canvas.across-map', 5)];
  const divergence = await page.evaluate(() => window.sasavan.across.filter((a) => 'divergence_m' in a));
  await shot(page, '2-across-sounds');
  check(cells === 6 && oraclePixels.every((n) => n > 40), 'across-sounds grid: 3 agents × 2 sounds, trajectories drawn', `${cells} maps, oracle cells ${oraclePixels.join(', ')} pixels`);
  // The grid, its divergence column included, fits windows from 1100 to 1400 px.
  for (const width of [1400, 1100]) {
    await page.setViewportSize({ width, height: wide.height });
    const o = await sidewaysOverflow(page, ['#across-grid']);
    const lastRight = await page.evaluate(() => Math.max(...[...document.querySelectorAll('#across-grid > *')].map((c) => c.getBoundingClientRect().right)));
    check(Object.values(o).every((px) => px === 0) && lastRight <= width, `at ${width} px the across-sounds grid fits, divergence column included`, `${JSON.stringify(o)}; rightmost cell ends at ${Math.round(lastRight)} px`);
  }
  await page.setViewportSize(wide);
  const oracleDivergence = divergence.find((d) => d.agent.startsWith('Oracle'))?.divergence_m;
  check(oracleDivergence === 0 && divergence.every((d) => Number.isFinite(d.divergence_m)), 'cross-sound divergence: finite for every agent, 0 for the oracle (same path whatever the sound)', divergence.map((d) => `${d.agent}: ${d.divergence_m.toFixed(3)} m`).join('; '));

  // A small batch evaluation.
  await page.click('.tabs button[data-tab=batch]');
  await page.fill('#batch-n', '2');
  await page.click('#batch-run');
  await page.waitForFunction(() => /episodes in/.test(document.getElementById('batch-status').textContent), null, { timeout: 300000 });
  const table = await page.$$eval('#batch-table tr', (rows) => rows.map((r) => r.textContent));
  const oracleCells = await page.$$eval('#batch-table tr', (rows) => [...([...rows].find((r) => r.textContent.startsWith('Oracle'))?.querySelectorAll('td') ?? [])].map((td) => td.textContent));
  check(oracleCells[1] === '1.000' && oracleCells[5] === '1.000' && oracleCells[2] === '1.000' && oracleCells[6] === '1.000', 'batch: the oracle scores SR 1 and SPL 1 on heard and unheard', oracleCells.join(' '));
  await shot(page, '3-batch');
  check(table.length === 2 + 3 && table.slice(2).every((r) => /\d\.\d{3}/.test(r)), 'batch table: SR/SPL/SNA heard and unheard per method', table.slice(2).join(' | '));

  // Models per scene family: the house fixture was listed but not fetched while the apartment was
  // on screen; picking the house family fetches and checks it and unchecks the apartment ones.
  const fetchedHouse = () => page.evaluate(() => performance.getEntriesByType('resource').some((r) => r.name.includes('family=house')));
  const houseAgent = () => page.evaluate(() => window.sasavan.agents.filter((a) => a.kind === 'policy').map((a) => `${a.label}:${a.checked}:${a.policy ? 'loaded' : 'not loaded'}`));
  const before = await houseAgent();
  check(!(await fetchedHouse()) && before.includes('AV-Nav (tiny fixture, house):false:not loaded'), 'another family\'s model is listed but not fetched', before.join(', '));
  await page.click('.tabs button[data-tab=single]');
  await page.selectOption('#family', 'house');
  await page.waitForFunction(() => window.sasavan.map?.name?.startsWith('house') && window.sasavan.task, null, { timeout: 60000 });
  const after = await houseAgent();
  await page.click('#run');
  await page.waitForFunction(() => window.sasavan.runs.some((r) => r.frame.step > 0), null, { timeout: 60000 });
  const running = await page.evaluate(() => window.sasavan.runs.map((r) => r.agent.label));
  check(await fetchedHouse() && after.join(',') === 'AV-Nav (tiny fixture):false:loaded,SA² + AV-Nav (tiny fixture):false:loaded,AV-Nav (tiny fixture, house):true:loaded' && running.includes('AV-Nav (tiny fixture, house)'),
    'picking the house family fetches, checks and runs its model; the apartment ones are unchecked', `${after.join(', ')}; running ${running.join(', ')}`);
  await page.click('#pause');
  await page.selectOption('#family', 'apartment');
  await page.waitForFunction(() => window.sasavan.map?.name?.startsWith('apartment') && window.sasavan.agents.filter((a) => a.checked && a.kind === 'policy').length === 2, null, { timeout: 60000 });

  // A broken scene file: an error naming the file; the page stays usable.
  await page.click('.tabs button[data-tab=single]');
  await page.setInputFiles('#scene-file', { name: 'broken-scene.json', mimeType: 'application/json', buffer: Buffer.from('{"format": "sasavan-scene/1", "name": 5, "rooms": [') });
  await page.waitForFunction(() => !document.getElementById('error').hidden);
  const err = await errorShown(page);
  await shot(page, '4-broken-scene');
  check(/broken-scene\.json/.test(err), 'a broken scene file shows an error naming it', err);
  await page.click('#error-close');
  await page.click('#step');
  check(!(await errorShown(page)) && (await page.evaluate(() => window.sasavan.map.name === document.querySelector('#scene').value)), 'the page stays usable after the error (old scene kept)');

  await page.setInputFiles('#model-file', { name: 'broken-policy.onnx', mimeType: 'application/octet-stream', buffer: Buffer.from('not an onnx model') });
  await page.waitForFunction(() => !document.getElementById('error').hidden);
  const merr = await errorShown(page);
  check(/broken-policy\.onnx/.test(merr), 'a broken model file shows an error naming it', merr);
  await page.click('#error-close');

  // The panic hook reports into the page instead of dying silently.
  await page.evaluate(async () => { const m = await import('./pkg/sasavan_web.js'); try { m.trigger_test_panic(); } catch { /* a panic surfaces as a RuntimeError */ } });
  const perr = await errorShown(page);
  check(/test panic requested/.test(perr || ''), 'a Rust panic is reported in the page', perr || 'nothing shown');

  await page.click('.tabs button[data-tab=speed]');
  await shot(page, '5-speed');
  const speed = await page.evaluate(() => window.sasavanSpeed());
  console.log('speed figures:', JSON.stringify(speed));
} catch (e) {
  checks.failures++;
  console.log(`FAIL - ${e.message}`);
  await shot(page, 'failure').catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.join('\n'));
  await b.close();
}
console.log(`${checks.failures ? 'FAILED' : 'passed'}: viewer e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshots in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
