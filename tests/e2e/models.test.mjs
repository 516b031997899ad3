// End-to-end test with the shipped models and the real sound pack, in Debian's Chromium:
// `node models.test.mjs URL [--models INDEX]` (`cargo xtask test --only e2e` runs it after
// viewer.test.mjs, with models/index.json when that lists models). The fixture test
// (viewer.test.mjs) covers the page's controls quickly; this one checks what a visitor does with
// the real files: the apartment family's models run on one task and are drawn (pixels), heard / unheard
// marks follow each model's card, a real-pack sound (`real/…`, when the pack is served) is
// listed, decoded in wasm, played dry and binaurally and used by both agents, a small batch
// evaluation fills the table, and picking the house family runs its models. Two more page loads replace sounds/pack.json (absent, then
// broken) to check the page says so and keeps working with the embedded bank.
import { e2eSetup, launch, runUntilWalked, sidewaysOverflow } from './browser.mjs';
import path from 'node:path';

const { base, artifacts, checks } = e2eSetup('models.test.mjs');
const { check } = checks;
const argIndex = process.argv.indexOf('--models');
const MODELS = argIndex > 0 ? process.argv[argIndex + 1] : 'models/index.json';

const errorShown = (page) => page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);
const shot = (page, name) => page.screenshot({ path: path.join(artifacts, `${name}.png`), fullPage: true });
const ready = (page) => page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 90000 });


const t0 = Date.now();
const b = await launch();
const { page } = b;
try {
  await page.goto(new URL(`?models=${encodeURIComponent(MODELS)}`, base).href);
  await ready(page);
  check(!(await errorShown(page)), `page loads ${MODELS} without an error`, await errorShown(page) || '');
  const listed = await page.evaluate(async (index) => (await (await fetch(index)).json()).models.map((m) => m.name), MODELS);
  const listedAll = await page.evaluate(() => window.sasavan.agents.filter((a) => a.kind === 'policy').map((a) => ({ label: a.label, family: a.family, onDemand: Boolean(a.onDemand), loaded: Boolean(a.policy), model: a.info?.card?.model, classes: a.info?.train_sounds?.length ?? null })));
  // On-demand entries (the Direction Follower) are listed but fetched only when checked (below).
  const onDemand = listedAll.filter((p) => p.onDemand);
  const policies = listedAll.filter((p) => !p.onDemand);
  check(listedAll.length === listed.length && policies.length >= 2 && listed.every((n) => listedAll.some((p) => p.label === n))
    && policies.every((p) => p.model && p.loaded === (p.family === 'apartment')) && onDemand.every((p) => !p.loaded),
    'every model of the index is listed with its card; the apartment ones (the family on screen) are loaded, the on-demand ones not yet', listedAll.map((p) => `${p.label} (${p.model ?? 'no policy card'}, ${p.classes} training sounds, ${p.loaded ? 'loaded' : 'not fetched'})`).join('; '));
  // The agents being run: the models of the family on screen.
  const onScreen = policies.filter((p) => p.loaded);

  // Heard / unheard per model, from the cards (no class count assumed).
  const marks = await page.evaluate(() => {
    const bad = [];
    for (const l of document.querySelectorAll('#sound-list label')) {
      for (const t of l.querySelectorAll('.tag[data-model]')) {
        const a = window.sasavan.agents.find((x) => x.label === t.dataset.model);
        const heard = a.info.train_sounds.includes(l.dataset.name);
        if (t.classList.contains('heard') !== heard) bad.push(`${l.dataset.name}/${a.label}`);
      }
    }
    return { labels: document.querySelectorAll('#sound-list label').length, bad };
  });
  check(marks.labels > 0 && marks.bad.length === 0, 'every sound carries a heard / unheard mark per model matching its card', `${marks.labels} sounds; mismatches: ${marks.bad.slice(0, 5).join(', ') || 'none'}`);

  // Both shipped agents on one task (sampled actions, so they move), drawn on the map.
  const scenes = await page.$$eval('#scene option', (os) => os.map((o) => o.value));
  await page.selectOption('#scene', scenes[1] ?? scenes[0]);
  await page.waitForFunction((s) => window.sasavan.map?.name === s && window.sasavan.task, scenes[1] ?? scenes[0]);
  await page.uncheck('#greedy');
  await page.evaluate(() => { document.getElementById('speed').value = 60; });
  const walked = await runUntilWalked(page, onScreen.length);
  for (const p of onScreen) {
    const w = walked.get(p.label);
    check(w && w.pixelsAfter > w.pixelsBefore + 40, `${p.label}: trajectory drawn on the map (pixels)`, w ? `seed ${w.seed}: ${w.pixelsBefore} → ${w.pixelsAfter} path pixels, ${w.steps} steps over ${w.nodes} nodes` : 'never left its start in 6 tries');
  }
  await shot(page, '7-models-both-agents');
  const overflow = await sidewaysOverflow(page, ['#panels', '#run-table-wrap', '#map']);
  check(Object.values(overflow).every((px) => px === 0), 'the single-task tab fits the window: no sideways scrolling, panels and metrics table inside their box', JSON.stringify(overflow));

  // The real sound pack.
  const packServed = await page.evaluate(async () => (await fetch('sounds/pack.json', { method: 'HEAD' })).ok);
  const note = await page.textContent('#pack-note');
  if (!packServed) {
    check(/not served/.test(note), 'no real pack served: the page says so (embedded bank only)', note);
  } else {
    const real = await page.evaluate(() => {
      const s = window.sasavan.sounds.filter((x) => x.origin === 'real');
      return { count: s.length, loaded: s.filter((x) => x.loaded).length, train: s.find((x) => x.split === 'train')?.name, test: s.find((x) => x.split === 'test')?.name };
    });
    check(real.count > 0 && real.loaded === 0 && real.train && real.test, 'the real pack is listed (real/…, train and test splits), no clip fetched yet', `${real.count} sounds: ${real.train}, ${real.test}; note: ${note}`);
    const options = await page.$$eval('#sound optgroup', (gs) => gs.map((g) => g.label));
    check(options.some((l) => l.includes('real recorded pack')), 'the sound picker has a real-pack group', options.join(' | '));

    await page.selectOption('#sound', real.train);
    await page.waitForFunction((n) => window.sasavan.sounds.find((s) => s.name === n)?.loaded && window.sasavan.runs.length > 0, real.train, { timeout: 60000 });
    const info = await page.textContent('#sound-info');
    check(/licence/.test(info) && /source/.test(info) && (await page.$('#sound-info a[href$="CREDITS.md"]')) !== null, 'the real sound shows its source, licence and a credits link', info);
    await page.click('#play-dry');
    await page.waitForFunction(() => window.sasavan.lastPlayed?.kind === 'dry');
    const dry = await page.evaluate(() => window.sasavan.lastPlayed);
    check(dry.name === real.train && dry.rms > 1e-3 && dry.samples === dry.rate && !(await errorShown(page)), 'the real sound plays dry (decoded WAV, one second)', JSON.stringify(dry));
    await page.click('#play-binaural');
    await page.waitForFunction(() => window.sasavan.lastPlayed?.kind === 'binaural');
    const bin = await page.evaluate(() => window.sasavan.lastPlayed);
    check(bin.name === real.train && bin.channels === 2 && bin.rms > 1e-5 && !(await errorShown(page)), 'the real sound plays binaurally at the agent pose', JSON.stringify(bin));
    const walkedReal = await runUntilWalked(page, onScreen.length);
    const soundsRun = await page.evaluate(() => window.sasavan.runs.map((r) => r.frame.sound ?? null));
    for (const p of onScreen) {
      const w = walkedReal.get(p.label);
      check(w && w.pixelsAfter > w.pixelsBefore + 40, `${p.label}: runs with ${real.train} and is drawn`, w ? `${w.steps} steps, ${w.pixelsBefore} → ${w.pixelsAfter} path pixels` : 'never moved');
    }
    check(!(await errorShown(page)) && soundsRun.every((s) => s === real.train), `every agent ran with ${real.train}, no error`, `${await errorShown(page) || ''} sounds run: ${soundsRun.join(', ')}`);
    const unheardTags = await page.$$eval(`#sound-list label[data-name="${real.test}"] .tag[data-model]`, (ts) => ts.map((t) => t.className));
    check(unheardTags.length === onScreen.length && unheardTags.every((t) => t.includes('unheard')), 'the real test-split sound carries one "unheard" mark per model being run', unheardTags.join(', '));
    await shot(page, '8-models-real-sound');
  }

  // A small batch evaluation with both shipped models.
  await page.click('.tabs button[data-tab=batch]');
  await page.fill('#batch-n', '1');
  await page.click('#batch-run');
  await page.waitForFunction(() => /episodes in/.test(document.getElementById('batch-status').textContent), null, { timeout: 400000 });
  const rows = await page.$$eval('#batch-table tr', (rs) => rs.slice(2).map((r) => [...r.querySelectorAll('td')].map((td) => td.textContent)));
  check(rows.length === onScreen.length && rows.every((r) => r.length === 9 && /^\d\.\d{3}$/.test(r[1]) && /^\d\.\d{3}$/.test(r[5]) && /^\d+\/\d+$/.test(r[4])),
    'batch evaluation: SR / SPL / SNA and heard-by-model for each shipped model, heard and unheard', rows.map((r) => r.join(' ')).join(' | '));
  await shot(page, '9-models-batch');
  const speed = await page.evaluate(() => window.sasavanSpeed());
  console.log(`transfer after running both shipped policies (3D tab not opened): ${(speed.total_transfer_bytes / 1e6).toFixed(2)} MB`);

  // The shipped Direction Follower: fetched when checked, run beside the oracle with its waypoints.
  const df = onDemand.find((p) => p.family === 'apartment');
  if (df) {
    await page.click('.tabs button[data-tab=single]');
    // Only the DF and the oracle: every other agent unchecked (labels compared whole).
    const setChecked = (label, on) => page.evaluate(([l, v]) => {
      const box = [...document.querySelectorAll('#agents label')].find((x) => x.textContent.trim() === l)?.querySelector('input');
      if (box && box.checked !== v) box.click();
      return Boolean(box);
    }, [label, on]);
    for (const a of await page.evaluate(() => window.sasavan.agents.filter((x) => x.checked).map((x) => x.label))) await setChecked(a, false);
    await setChecked(df.label, true);
    await page.waitForFunction((l) => window.sasavan.agents.find((a) => a.label === l)?.policy, df.label, { timeout: 60000 });
    await page.check('#agents label:has-text("Oracle") input');
    await page.click('#run');
    await page.waitForFunction(() => window.sasavan.runs.length === 2 && window.sasavan.runs.every((r) => r.frame.done) || !document.getElementById('error').hidden, null, { timeout: 180000 });
    const ran = await page.evaluate((l) => {
      const r = window.sasavan.runs.find((x) => x.agent.label === l);
      return r && { backbone: r.frame.backbone, steps: r.frame.step, points: r.trajectory.length / 2, decisions: r.frame.waypoint?.decisions, marks: r.run.waypoint_marks().length / 2, success: r.frame.metrics?.success, trainSounds: r.agent.info?.train_sounds?.length ?? 0 };
    }, df.label);
    check(!(await errorShown(page)) && ran?.backbone === 'direction_follower' && ran.decisions > 0 && ran.marks === ran.decisions && ran.points === ran.steps + 1 && ran.trainSounds > 100,
      'the shipped Direction Follower is fetched when checked and runs beside the oracle, its waypoints marked, its training sounds known', JSON.stringify(ran) + ((await errorShown(page)) || ''));
    await shot(page, '9b-models-direction-follower');
    await setChecked(df.label, false);
    await setChecked('Oracle (shortest path)', false);
  }

  // The other family's shipped models: fetched, checked and run when their family is picked.
  const others = policies.filter((p) => !p.loaded);
  if (others.length) {
    await page.click('.tabs button[data-tab=single]');
    await page.selectOption('#family', others[0].family);
    await page.waitForFunction((f) => window.sasavan.map?.name?.startsWith(f) && window.sasavan.task, others[0].family, { timeout: 60000 });
    await page.click('#run');
    await page.waitForFunction(() => window.sasavan.runs.length > 0 && window.sasavan.runs.every((r) => r.frame.step > 0 || r.frame.done), null, { timeout: 60000 });
    const ran = await page.evaluate(() => window.sasavan.runs.map((r) => `${r.agent.label}:${r.frame.step}`));
    const labels = others.filter((p) => p.family === others[0].family).map((p) => p.label);
    check(!(await errorShown(page)) && ran.length === labels.length && labels.every((l) => ran.some((r) => r.startsWith(`${l}:`))),
      `picking the ${others[0].family} family runs its shipped models`, ran.join(', '));
  }
} catch (e) {
  checks.failures++;
  console.log(`FAIL - ${e.message}`);
  await shot(page, 'models-failure').catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.join('\n'));
  await b.close();
}

// The pack absent, then malformed: the page says so and works with the embedded bank.
for (const [name, reply] of [
  ['absent', { status: 404, body: 'not found' }],
  ['broken', { status: 200, contentType: 'application/json', body: '{"format": "sasavan-sound-pack-cache/1", "rates_hz": [16000], "categories": [{"name": "../etc", "group": "x", "split": "train", "variants": 1, "source": "", "licence": ""}]}' }],
]) {
  const c = await launch();
  try {
    await c.page.route('**/sounds/pack.json', (r) => r.fulfill(reply));
    await c.page.goto(new URL('?models=fixtures/index.json', base).href);
    // Not `ready`: a broken index shows its error early, and the page must still finish starting.
    await c.page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 90000 }).catch(() => {});
    const err = await errorShown(c.page);
    const state = await c.page.evaluate(() => ({ ready: document.body.dataset.ready, real: window.sasavan.sounds.filter((s) => s.origin === 'real').length, note: document.getElementById('pack-note').textContent }));
    if (name === 'absent') {
      check(!err && state.ready === '1' && state.real === 0 && /not served/.test(state.note), 'pack absent: the page says so and works with the embedded bank', state.note);
    } else {
      check(/sounds\/pack\.json/.test(err || '') && /categories\[0\]\.name/.test(err || '') && state.ready === '1' && state.real === 0,
        'pack index broken: an error naming the file and field, the page still works', err || 'no error shown');
    }
  } catch (e) {
    checks.failures++;
    console.log(`FAIL - pack ${name}: ${e.message}`);
  } finally {
    await c.close();
  }
}
// A corrupt clip of a real sound (when the pack is served): the error names the WAV file.
{
  const c = await launch();
  try {
    await c.page.route('**/sounds/clips/**', (r) => r.fulfill({ status: 200, contentType: 'audio/wav', body: 'RIFF\x10\x00\x00\x00WAVEnot really' }));
    await c.page.goto(new URL('?models=fixtures/index.json', base).href);
    await ready(c.page);
    const name = await c.page.evaluate(() => window.sasavan.sounds.find((s) => s.origin === 'real')?.name);
    if (name) {
      await c.page.selectOption('#sound', name);
      await c.page.waitForFunction(() => !document.getElementById('error').hidden, null, { timeout: 30000 });
      const err = await errorShown(c.page);
      const still = await c.page.evaluate(() => document.body.dataset.ready === '1' && window.sasavan.runs.length > 0);
      check(/\/00\.wav/.test(err || '') && /decode/.test(err || '') && still, 'a corrupt real-pack clip: an error naming the WAV file, the page keeps working', err || 'no error shown');
    }
  } catch (e) {
    checks.failures++;
    console.log(`FAIL - corrupt clip: ${e.message}`);
  } finally {
    await c.close();
  }
}
console.log(`${checks.failures ? 'FAILED' : 'passed'}: shipped-models e2e in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshots in ${artifacts}`);
process.exit(checks.failures ? 1 : 0);
