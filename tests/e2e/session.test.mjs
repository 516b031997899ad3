// End-to-end test of the viewer's session features in Debian's Chromium: `node
// session.test.mjs URL` (run by `cargo xtask test --only e2e` after viewer.test.mjs), with the
// fixture policies.
//   - aggregate heat map: SR and SPL per agent × picked sound over N episodes (averaged in
//     wasm), heard / unheard marks as the model cards say, fitting 1100 and 1400 px;
//   - walk it yourself: the keyboard moves the "you" agent, the binaural buffer follows the
//     pose, STOP shows the simulator's SR / SPL / SNA (the oracle's actions by hand score 1),
//     your path stays beside the agents'; also in a scene loaded from a file;
//   - shareable link: the URL reopened in a new tab gives exactly the same trajectories;
//   - sensor noise (the paper's Table III): the SNR control and the depth-noise switch change
//     every agent's observations, the link holds them, switching them off restores the clean ones;
//   - timeline: scrubbing back shows what map, panels and table showed live at that step; ← →.
import { clickMapNode, e2eSetup, launch, openViewer, pathPixels, runsOnScreen, sidewaysOverflow } from './browser.mjs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const { base, artifacts, checks } = e2eSetup('session.test.mjs');
const { check } = checks;
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const shot = (page, name) => page.screenshot({ path: path.join(artifacts, `${name}.png`), fullPage: true });
const errorShown = (page) => page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);
const YOU_SLOT = 100; // web/js/map.js

const b = await launch();
const { page } = b;
const t0 = Date.now();
try {
  const url = new URL('?models=fixtures/index.json', base).href;
  const err = await openViewer(page, url);
  check(!err, 'page loads without an error', err);
  await page.check('#agents label:has-text("Oracle") input');

  // ------------------------------------------------------------ aggregate heat map
  const sounds = await page.evaluate(() => {
    const s = window.sasavan.sounds.filter((x) => x.origin === 'embedded');
    return [s.find((x) => x.split === 'train').name, s.find((x) => x.split !== 'train').name];
  });
  await page.click('#controls details summary');
  for (const s of sounds) await page.check(`#sound-list input[value="${s}"]`);
  await page.click('.tabs button[data-tab=across]');
  await page.fill('#heat-n', '2');
  await page.click('#heat-run');
  await page.waitForFunction(() => window.sasavan.heat, null, { timeout: 240000 });
  const heat = await page.evaluate(() => [...document.querySelectorAll('#heat-table td.heat')].map((td) => ({ ...td.dataset })));
  const expect = await page.evaluate((sounds) => window.sasavan.agents.filter((a) => a.checked).flatMap((a) => sounds.map((s) => {
    const h = a.policy ? a.policy.hears(s) : undefined;
    return `${a.label}|${s}|${h === undefined ? 'unknown' : h ? 'heard' : 'unheard'}`;
  })), sounds);
  check(heat.length === 6 && heat.map((c) => `${c.agent}|${c.sound}|${c.heard}`).join(',') === expect.join(','), 'heat map: a cell per agent × sound, marked heard / unheard as each model card says', heat.map((c) => `${c.agent}|${c.sound}: SR ${Number(c.sr).toFixed(2)} SPL ${Number(c.spl).toFixed(2)} ${c.heard}`).join('; '));
  const summary = await page.evaluate(() => window.sasavan.heat);
  const oracle = heat.filter((c) => c.agent.startsWith('Oracle'));
  check(oracle.length === 2 && oracle.every((c) => c.sr === '1' && Number(c.spl) > 0.999) && summary.every((c) => c.episodes === 2), 'heat map: the oracle scores SR 1 and SPL 1 on each sound, 2 episodes per cell (averaged in wasm)', JSON.stringify(summary.map((c) => [c.agent, c.group, c.episodes])));
  await shot(page, 'session-1-heat');
  const wide = page.viewportSize();
  for (const width of [1400, 1100]) {
    await page.setViewportSize({ width, height: wide.height });
    const o = await sidewaysOverflow(page, ['#heat-table', '#across-grid']);
    check(Object.values(o).every((px) => px === 0), `at ${width} px the heat map fits`, JSON.stringify(o));
  }
  await page.setViewportSize(wide);

  // ------------------------------------------------------------ walk it yourself
  await page.click('.tabs button[data-tab=single]');
  await page.selectOption('#sound', sounds[0]);
  await page.waitForFunction(() => window.sasavan.runs.length > 0);
  // The oracle's actions on this task, from a shortest-path run made by the same wasm module.
  const oracleWalk = await page.evaluate(async (sound) => {
    const wasm = await import('./pkg/sasavan_web.js');
    const s = window.sasavan;
    const run = wasm.Run.with_agent(s.world, s.task.index, sound, 'shortest-path', 1n);
    const actions = [];
    while (!run.done()) { actions.push(JSON.parse(run.frame_json()).next_action); run.step(); }
    const out = { actions, trajectory: Array.from(run.trajectory()) };
    run.free();
    return out;
  }, sounds[0]);
  await page.click('#walk');
  await page.waitForFunction(() => window.sasavan.youSound?.renders >= 1, null, { timeout: 30000 });
  const you = () => page.evaluate(() => { const r = window.sasavan.runs.find((x) => x.agent.kind === 'you'); return { ...r.frame, trajectory: Array.from(r.trajectory), sound: window.sasavan.youSound }; });
  const first = await you();
  check(first.sound.context === 'running' && first.sound.samples > 1000, 'walking: the binaural sound at your pose plays (a looping Web Audio source)', JSON.stringify(first.sound));
  const KEY = { MOVE_FORWARD: 'ArrowUp', TURN_LEFT: 'a', TURN_RIGHT: 'ArrowRight', STOP: ' ' };
  let seen = first;
  let soundChanged = 0, turns = 0;
  const keys = [];
  for (const action of oracleWalk.actions) {
    const renders = seen.sound.renders;
    await page.keyboard.press(KEY[action]);
    keys.push(KEY[action]);
    if (action === 'STOP') break;
    await page.waitForFunction((n) => window.sasavan.youSound.renders > n, renders, { timeout: 30000 });
    const now = await you();
    if (action !== 'MOVE_FORWARD') {
      turns++;
      const moved = now.quarter_turns !== seen.quarter_turns;
      const d = Math.abs(now.sound.rms[0] - seen.sound.rms[0]) + Math.abs(now.sound.rms[1] - seen.sound.rms[1]);
      if (moved && now.sound.quarter_turns === now.quarter_turns && d > 1e-6) soundChanged++;
    }
    seen = now;
  }
  const end = await you();
  check(turns === 0 || soundChanged === turns, 'every turn re-renders the binaural buffer at the new heading, and the ears change', `${soundChanged} of ${turns} turns`);
  check(end.trajectory.length > 2 && JSON.stringify(end.trajectory) === JSON.stringify(oracleWalk.trajectory), 'a keyboard walk moves the agent along the graph: the oracle\'s actions typed give its path', `${keys.length} keys (${[...new Set(keys)].join(' ')}), ${end.trajectory.length / 2} points`);
  const result = await page.textContent('#walk-result');
  check(end.done && end.metrics.success === 1 && end.metrics.spl > 0.999 && end.metrics.sna > 0.999 && /success 1 · SPL 1\.00 · SNA 1\.00/.test(result), 'at STOP the page shows your SR / SPL / SNA from the simulator (1 / 1 / 1 on the shortest path)', result);
  const youPixels = await pathPixels(page, YOU_SLOT);
  await page.click('#run');
  await page.waitForFunction(() => window.sasavan.runs.filter((r) => r.agent.kind !== 'you').every((r) => r.frame.done), null, { timeout: 120000 });
  const after = await page.evaluate(() => window.sasavan.runs.map((r) => r.agent.kind));
  check(youPixels > 40 && after.includes('you') && after.length >= 3 && (await pathPixels(page, YOU_SLOT)) > 0, 'your path is drawn, and stays beside the agents\' after ⟲ Run on the same task', `${youPixels} pixels of your colour; runs ${after.join(', ')}`);
  await shot(page, 'session-2-walk');
  // Your colour is yours: no agent slot shares it (the shipped index lists 6 agents, more later).
  const shared = await page.evaluate(async (you) => {
    const { palette } = await import('./js/map.js');
    return [...Array(8).keys()].filter((k) => JSON.stringify(palette(k)) === JSON.stringify(palette(you)));
  }, YOU_SLOT);
  check(shared.length === 0, 'your path\'s colours are no agent\'s (slots 0-7)', shared.join(', ') || 'none shared');

  // A scene file from disk: place start and goal on the map, then walk it.
  await page.setInputFiles('#scene-file', path.join(root, 'scenes/apartment/test/apartment-test-00.json'));
  await page.waitForFunction(() => window.sasavan.placing === 'start');
  const nodes = await page.evaluate(() => window.sasavan.map.nodes.length);
  await clickMapNode(page, 0);
  await clickMapNode(page, nodes - 1);
  await page.waitForFunction(() => window.sasavan.task?.source === '(placed on the map)', null, { timeout: 30000 });
  await page.click('#walk');
  await page.waitForFunction(() => window.sasavan.youSound?.renders >= 1, null, { timeout: 30000 });
  const d0 = await you();
  let moved = false;
  for (let i = 0; i < 8 && !moved; i++) {
    const n = (await you()).sound.renders;
    await page.keyboard.press(i % 2 ? 'ArrowLeft' : 'w');
    await page.waitForFunction((n) => window.sasavan.youSound.renders > n, n, { timeout: 30000 });
    moved = (await you()).node !== d0.node;
  }
  const d1 = await you();
  check(moved && d1.sound.node === d1.node && JSON.stringify(d1.sound.rms) !== JSON.stringify(d0.sound.rms), 'walking works in a scene loaded from a file too (moves, the sound follows)', `node ${d0.node} → ${d1.node}; rms ${d0.sound.rms.map((v) => v.toFixed(4))} → ${d1.sound.rms.map((v) => v.toFixed(4))}`);
  await page.keyboard.press(' ');
  await page.waitForFunction(() => /You: success/.test(document.getElementById('walk-result').textContent));
  check(!(await errorShown(page)), 'no error while walking', await errorShown(page) || '');

  // ------------------------------------------------------------ shareable link
  const scenes = await page.$$eval('#scene option', (os) => os.map((o) => o.value));
  await page.selectOption('#scene', scenes[1]);
  await page.waitForFunction((s) => window.sasavan.map?.name === s && window.sasavan.task, scenes[1]);
  await page.selectOption('#episode', '2');
  await page.fill('#seed', '7');
  await page.dispatchEvent('#seed', 'change');
  await page.selectOption('#sound', sounds[1]);
  for (let i = 0; i < 15; i++) await page.click('#step');
  // Your walk is part of the view too.
  await page.click('#walk');
  for (const k of ['ArrowLeft', 'ArrowUp', 'ArrowUp', 'ArrowRight', 'ArrowUp']) await page.keyboard.press(k);
  await page.click('.tabs button[data-tab=across]');
  await page.click('.tabs button[data-tab=single]');
  await page.waitForTimeout(500);
  await page.click('#copy-link');
  const link = await page.inputValue('#link-text');
  const here = await runsOnScreen(page);
  check(link === page.url() && /#family=apartment&split=test_heard&scene=/.test(link), 'copy link gives the URL on screen, which holds the view', link);
  const other = await b.page.context().newPage();
  const err2 = await openViewer(other, link);
  const there = await runsOnScreen(other);
  const view = (p) => p.evaluate(() => [document.getElementById('scene').value, document.getElementById('episode').value, document.getElementById('sound').value, document.getElementById('seed').value, window.sasavan.stepCount, window.sasavan.tab].join(' '));
  const [v1, v2] = [await view(page), await view(other)];
  const keysHere = Object.keys(here).sort().join(','), keysThere = Object.keys(there).sort().join(',');
  check(!err2 && v1 === v2, 'opening the link restores scene, episode, sound, seed, step and tab', `${v1} | ${v2} ${err2}`);
  const same = keysHere === keysThere && Object.keys(here).every((k) => JSON.stringify(here[k]) === JSON.stringify(there[k]));
  check(same && Object.keys(here).length >= 4 && here.you?.trajectory.length > 2 && Object.values(here).some((r) => r.step === 15), 'opening the link reproduces its trajectories exactly (every agent, and your walk)', Object.entries(here).map(([k, r]) => `${k}: ${r.step} steps, ${r.trajectory.length / 2} points, there ${there[k]?.trajectory.length / 2}`).join('; '));
  await shot(other, 'session-3-link');
  // The seed is part of what the link restores: another seed gives other policy paths.
  await openViewer(other, link.replace('seed=7', 'seed=8'));
  const reseeded = await runsOnScreen(other);
  const differs = ['fixtures/tiny_av_nav.onnx', 'fixtures/tiny_sa2.onnx'].filter((k) => JSON.stringify(reseeded[k]?.trajectory) !== JSON.stringify(here[k].trajectory));
  check(differs.length > 0, 'the same link with seed 8 gives other policy trajectories (the check above can fail)', `differ: ${differs.join(', ')}`);
  // A task placed on the map is in the link as its start and goal nodes.
  await page.click('#walk'); // ends the walk
  await page.click('#place');
  await clickMapNode(page, 3);
  const n = await page.evaluate(() => window.sasavan.map.nodes.length);
  await clickMapNode(page, n - 4);
  await page.waitForFunction(() => window.sasavan.task?.source === '(placed on the map)', null, { timeout: 30000 });
  for (let i = 0; i < 6; i++) await page.click('#step');
  await page.waitForTimeout(500);
  const placedHere = await runsOnScreen(page);
  const placedLink = page.url();
  await openViewer(other, placedLink);
  const placedThere = await runsOnScreen(other);
  const placedSame = Object.keys(placedHere).length >= 3 && Object.keys(placedHere).every((k) => JSON.stringify(placedHere[k]) === JSON.stringify(placedThere[k]));
  check(/&start=\d+\.\d&goal=\d+/.test(placedLink) && placedSame, 'a link to a task placed on the map reproduces its trajectories too', `${placedLink.split('#')[1]}; ${Object.entries(placedHere).map(([k, r]) => `${k}: ${r.step} steps`).join(', ')}`);
  await other.close();

  // ------------------------------------------------------------ sensor noise (Table III)
  const observed = (p) => p.evaluate(() => Object.fromEntries(window.sasavan.runs.map((r) => [r.agent.key,
    { step: r.frame.step, spectrogram: Array.from(r.run.spectrogram()), depth: Array.from(r.run.depth()), noise: r.frame.noise }])));
  // A change of either control restarts the runs, so compare everything at the start pose.
  await page.dispatchEvent('#snr', 'change'); // still "none": restarts the runs, clean
  await page.waitForFunction(() => window.sasavan.runs.length > 0 && window.sasavan.runs.every((r) => r.frame.step === 0 && r.frame.noise === 'clean'), null, { timeout: 30000 });
  const clean = await observed(page);
  await page.selectOption('#snr', '20');
  await page.check('#depth-noise');
  await page.waitForFunction(() => window.sasavan.runs.length > 0 && window.sasavan.runs.every((r) => r.frame.noise === '20 dB + depth noise'), null, { timeout: 30000 });
  const noisy = await observed(page);
  const agentsOn = Object.keys(clean);
  const changed = agentsOn.filter((k) => noisy[k]?.step === 0 && JSON.stringify(noisy[k].spectrogram) !== JSON.stringify(clean[k].spectrogram) && JSON.stringify(noisy[k].depth) !== JSON.stringify(clean[k].depth));
  check(agentsOn.length >= 3 && changed.length === agentsOn.length, 'audio noise (20 dB) and depth noise reach every agent on screen: each one\'s spectrogram and depth change', `${changed.length} of ${agentsOn.length} changed: ${agentsOn.join(', ')}`);
  await page.waitForTimeout(500); // the link follows within 300 ms
  const noisyLink = page.url();
  const third = await b.page.context().newPage();
  await openViewer(third, noisyLink);
  const noisyThere = await observed(third);
  const controls = await third.evaluate(() => [document.getElementById('snr').value, document.getElementById('depth-noise').checked].join(' '));
  check(/&snr=20&dnoise=1/.test(noisyLink) && controls === '20 true' && agentsOn.every((k) => JSON.stringify(noisyThere[k]) === JSON.stringify(noisy[k])), 'the link holds the noise: reopened, it shows the same noisy observations', `${noisyLink.split('#')[1]}; controls there: ${controls}`);
  await third.close();
  await page.selectOption('#snr', '');
  await page.uncheck('#depth-noise');
  await page.waitForFunction(() => window.sasavan.runs.every((r) => r.frame.noise === 'clean'), null, { timeout: 30000 });
  const cleanAgain = await observed(page);
  check(agentsOn.every((k) => JSON.stringify(cleanAgain[k]) === JSON.stringify(clean[k])), 'noise off: every agent observes exactly what it did before', agentsOn.join(', '));

  // ------------------------------------------------------------ timeline
  await page.selectOption('#scene', scenes[0]);
  await page.waitForFunction((s) => window.sasavan.map?.name === s && window.sasavan.task, scenes[0]);
  await page.selectOption('#episode', '1');
  await page.selectOption('#selected-agent', { label: 'AV-Nav (tiny fixture)' });
  // What the panels, the table and the map showed live at each step.
  const grab = () => page.evaluate(() => {
    const px = (id) => { const c = document.getElementById(id); return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data); };
    const s = window.sasavan;
    (window.liveRecord ??= []).push({
      step: s.stepCount, info: document.getElementById('frame-info').textContent,
      table: document.getElementById('run-table').textContent,
      depth: px('depth'), spec: px('spec-left'), probs: px('probs'),
      points: s.runs.map((r) => r.trajectory.length / 2),
    });
  });
  await page.evaluate(() => { window.liveRecord = []; });
  await grab();
  for (let i = 0; i < 12; i++) { await page.click('#step'); await grab(); }
  const compare = (k) => page.evaluate((k) => {
    const rec = window.liveRecord.find((r) => r.step === k);
    const px = (id) => { const c = document.getElementById(id); return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data); };
    // Depth and spectrograms come back from the history to 1/255 of their range: a grey or
    // colour level or two.
    const diff = (a, b) => a.reduce((m, v, i) => Math.max(m, Math.abs(v - b[i])), 0);
    const s = window.sasavan;
    return {
      k, viewStep: s.viewStep, slider: document.getElementById('timeline').value,
      info: document.getElementById('frame-info').textContent === rec.info,
      table: document.getElementById('run-table').textContent === rec.table,
      depth: diff(px('depth'), rec.depth), spec: diff(px('spec-left'), rec.spec), probs: diff(px('probs'), rec.probs),
      points: JSON.stringify(s.shown.map((r) => r.trajectory.length / 2)) === JSON.stringify(rec.points),
    };
  }, k);
  const ok = (c) => c.info && c.table && c.points && c.depth <= 8 && c.spec <= 8 && c.probs === 0;
  await page.fill('#timeline', '5');
  await page.dispatchEvent('#timeline', 'input');
  const at5 = await compare(5);
  check(ok(at5) && at5.viewStep === 5, 'timeline: scrubbed to step 5, the map, panels and table show what they showed live at step 5', JSON.stringify(at5));
  await shot(page, 'session-4-timeline');
  await page.locator('#map').click({ position: { x: 2, y: 2 } }); // focus off the slider
  await page.keyboard.press('ArrowLeft');
  await page.keyboard.press('ArrowLeft');
  const at3 = await compare(3);
  await page.keyboard.press('ArrowRight');
  const at4 = await compare(4);
  check(ok(at3) && ok(at4) && at3.viewStep === 3 && at4.viewStep === 4, '← and → step the timeline while paused (5 → 3 → 4)', `${JSON.stringify(at3)} ${JSON.stringify(at4)}`);
  const viewLink = (await page.waitForFunction(() => /&at=4/.test(location.hash) && location.href)).jsonValue();
  const linkAt = await viewLink;
  const other2 = await b.page.context().newPage();
  await openViewer(other2, linkAt);
  const seenThere = await other2.evaluate(() => [window.sasavan.viewStep, document.getElementById('frame-info').textContent, [...document.querySelectorAll('#run-table tr')].map((tr) => [...tr.children].slice(0, -2).map((c) => c.textContent).join('|')).join('\n')]);
  const seenHere = await page.evaluate(() => [window.sasavan.viewStep, document.getElementById('frame-info').textContent, [...document.querySelectorAll('#run-table tr')].map((tr) => [...tr.children].slice(0, -2).map((c) => c.textContent).join('|')).join('\n')]);
  // (the table's policy / env ms columns are timings, different in every tab: left out)
  check(JSON.stringify(seenThere) === JSON.stringify(seenHere), 'the link holds the timeline step too (at=4): the new tab shows step 4 of the same runs', `${seenThere[0]}: ${seenThere[1]}`);
  await other2.close();
  for (let i = 0; i < 9; i++) await page.keyboard.press('ArrowRight');
  const live = await page.evaluate(() => [window.sasavan.viewStep, window.sasavan.stepCount]);
  check(live[0] === null && live[1] === 13, '→ at the live end steps the runs on', JSON.stringify(live));
} catch (e) {
  checks.failures++;
  console.log(`FAIL - ${e.message}`);
  await shot(page, 'session-failure').catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.join('\n'));
  await b.close();
}
console.log(`${checks.failures ? 'FAILED' : 'passed'}: session e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshots in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
