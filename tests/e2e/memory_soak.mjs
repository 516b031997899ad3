// The viewer's memory under a long batch evaluation: `node memory_soak.mjs URL [--episodes N]
// [--models INDEX]`. Runs the same batch of N episodes (N/2 per test split, default 1,000) twice,
// with the index's first policy and the oracle, and samples the wasm module's linear memory and
// the JS heap while they run. The first batch fills the caches that are meant to fill (the sound
// library renders each category's clips once and keeps them); a leak per episode shows as wasm
// memory that still grows in the second (wasm memory never shrinks, so it can only plateau or
// grow). Prints one JSON line at the end; exits 1 when wasm memory grew by more than
// --max-growth-mb (default 1) during the second batch.
import { FLAGS, launch } from './browser.mjs';

const args = process.argv.slice(2);
const base = args[0];
const opt = (name, fallback) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : fallback; };
if (!base) { console.error('usage: node memory_soak.mjs URL [--episodes N] [--models INDEX] [--max-growth-mb MB]'); process.exit(2); }
const episodes = Number(opt('--episodes', '1000'));
const models = opt('--models', 'fixtures/index.json');
const maxGrowthMb = Number(opt('--max-growth-mb', '1'));

const b = await launch([...FLAGS, '--enable-precise-memory-info']);
const { page } = b;
const t0 = Date.now();
let failed = false;
try {
  await page.goto(new URL(`?models=${models}`, base).href);
  await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 60000 });
  // One policy (the index's first) and the oracle.
  const agents = await page.evaluate(() => window.sasavan.agents.map((a) => ({ label: a.label, kind: a.kind, checked: a.checked })));
  const policy = agents.find((a) => a.kind === 'policy');
  for (const a of agents) {
    const box = page.locator('#agents label', { hasText: a.label }).first().locator('input');
    const want = a.label === policy.label || a.label.startsWith('Oracle');
    if ((await box.isChecked()) !== want) await box.setChecked(want);
  }
  await page.click('.tabs button[data-tab=batch]');
  await page.fill('#batch-n', String(Math.ceil(episodes / 2)));
  const sample = () => page.evaluate(async () => {
    const m = await import('./pkg/sasavan_web.js');
    const exports = await m.default();
    const text = document.getElementById('batch-status').textContent;
    const done = Number((text.match(/^(\d+) \//) ?? [])[1] ?? (/episodes in/.test(text) ? Infinity : 0));
    return { done, wasm: exports.memory.buffer.byteLength, heap: performance.memory?.usedJSHeapSize ?? null, finished: /episodes in/.test(text), text };
  });
  const mb = (x) => +(x / 2 ** 20).toFixed(2);
  const total = 2 * episodes; // two agents
  const batches = [];
  for (let pass = 0; pass < 2; pass++) {
    const start = await sample();
    await page.click('#batch-run');
    const samples = [];
    for (;;) {
      await new Promise((r) => setTimeout(r, 2000));
      const s = await sample();
      samples.push({ t: (Date.now() - t0) / 1000, ...s });
      if (s.finished && samples.length > 1 && s.text !== start.text) break;
      if (Date.now() - t0 > 3 * 3600 * 1000) throw new Error('the batch did not finish in 3 h');
    }
    const last = samples[samples.length - 1];
    batches.push({
      wasm_mb_before: mb(start.wasm), wasm_mb_after: mb(last.wasm), wasm_growth_mb: mb(last.wasm - start.wasm),
      js_heap_mb_before: start.heap && mb(start.heap), js_heap_mb_after: last.heap && mb(last.heap), status: last.text,
      curve: samples.filter((_, i) => i % Math.max(1, Math.floor(samples.length / 12)) === 0).map((s) => [Number.isFinite(s.done) ? s.done : total, mb(s.wasm)]),
    });
  }
  const report = { episodes_per_agent: episodes, agents: [policy.label, 'Oracle'], seconds: +((Date.now() - t0) / 1000).toFixed(1), batches };
  failed = batches[1].wasm_growth_mb > maxGrowthMb;
  console.log(`${failed ? 'FAIL' : 'ok  '} - wasm memory over a second batch of ${total} episode runs: ${batches[1].wasm_mb_before} → ${batches[1].wasm_mb_after} MB (the first filled the caches: ${batches[0].wasm_mb_before} → ${batches[0].wasm_mb_after} MB)`);
  console.log(JSON.stringify(report));
} catch (e) {
  failed = true;
  console.log(`FAIL - ${e.message}`);
  console.log(b.logs.join('\n'));
} finally {
  await b.close();
}
process.exit(failed ? 1 : 0);
