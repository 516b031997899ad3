// The viewer's speed benchmark in headless Debian Chromium: `node bench.mjs URL [--models
// INDEX] [--steps N]` (run by `cargo xtask bench`). A fresh profile (nothing cached) loads the
// page: cold start to first frame and total transfer come from that load; then each policy of
// the index steps N times on the default task (restarting episodes as they end), and the
// medians of its policy step and env step are reported; last the 3D tab is opened, and the
// transfer with its module (fetched only then) is reported too. Ends with one JSON line.
import { launch } from './browser.mjs';

const args = process.argv.slice(2);
const base = args[0];
const opt = (name, def) => { const i = args.indexOf(name); return i > 0 ? args[i + 1] : def; };
const models = opt('--models', 'models/index.json');
const steps = Number(opt('--steps', '200'));
if (!base) { console.error('usage: node bench.mjs URL [--models INDEX] [--steps N]'); process.exit(2); }

const b = await launch();
const { page } = b;
try {
  await page.goto(new URL(`?models=${encodeURIComponent(models)}`, base).href);
  await page.waitForFunction(() => document.body.dataset.ready === '1' || !document.getElementById('error').hidden, null, { timeout: 120000 });
  const err = await page.evaluate(() => !document.getElementById('error').hidden && document.getElementById('error-text').textContent);
  if (err) throw new Error(`the page reported: ${err}`);
  const load = await page.evaluate(() => window.sasavanSpeed());
  const perPolicy = await page.evaluate(async (steps) => {
    const wasm = await import('./pkg/sasavan_web.js');
    const s = window.sasavan;
    const median = (xs) => { const v = [...xs].sort((a, b) => a - b); return v[Math.floor(v.length / 2)]; };
    const out = [];
    for (const a of s.agents.filter((x) => x.kind === 'policy' && x.policy)) {
      const policy = [], env = [];
      let run = wasm.Run.with_policy(s.world, s.task.index, undefined, a.policy, true, 1n);
      policy.push(JSON.parse(run.frame_json()).policy_ms);
      while (env.length < steps) {
        const f = JSON.parse(run.step());
        env.push(f.env_ms);
        if (f.done) { run.free(); run = wasm.Run.with_policy(s.world, s.task.index, undefined, a.policy, true, 1n); }
        policy.push(JSON.parse(run.frame_json()).policy_ms);
      }
      run.free();
      out.push({ policy: a.label, model: a.info.model, depth: a.info.depth, hidden_size: a.info.dims.hidden_size,
        policy_step_ms_median: median(policy), env_step_ms_median: median(env), steps, load_ms: a.info.load_ms });
    }
    // The env alone, where it works hardest: the oracle walks, so every step is a new pose.
    const env = [];
    for (let e = 0; env.length < steps && e < s.episodes.length; e++) {
      const run = wasm.Run.with_agent(s.world, e, undefined, 'shortest-path', 1n);
      let f = JSON.parse(run.frame_json());
      while (!f.done && env.length < steps) { f = JSON.parse(run.step()); env.push(f.env_ms); }
      run.free();
    }
    return { policies: out, env_walking_ms_median: median(env), env_walking_ms_mean: env.reduce((a, b) => a + b, 0) / env.length, env_walking_steps: env.length };
  }, steps);
  // The 3D module is fetched only when its tab opens: what that adds to the transfer.
  await page.click('.tabs button[data-tab=view3d]');
  await page.waitForFunction(() => window.sasavanView3d?.backend || !document.getElementById('view3d-message').hidden, null, { timeout: 120000 });
  const with3d = await page.evaluate(() => ({ bytes: window.sasavanSpeed().total_transfer_bytes, backend: window.sasavanView3d.backend }));
  const ua = await page.evaluate(() => navigator.userAgent);
  console.log(`browser: ${ua}`);
  console.log(`cold start to first frame (map and task): ${(load.cold_start_to_first_frame_ms / 1000).toFixed(2)} s (goal ≤ 1.5 s); every agent at its start: ${(load.agents_ready_ms / 1000).toFixed(2)} s; wasm instantiate ${load.wasm_init_ms.toFixed(0)} ms`);
  let prev = 0;
  console.log(`cold start phases (ms since navigation, +time of the phase): ${load.cold_start_phases_ms.map(([phase, at]) => { const s = `${phase} ${at} (+${at - prev})`; prev = at; return s; }).join(', ')}`);
  console.log(`total transfer: ${(load.total_transfer_bytes / 1e6).toFixed(2)} MB (goal ≤ 8 MB); after opening the 3D tab (${with3d.backend ?? 'unavailable'}): ${(with3d.bytes / 1e6).toFixed(2)} MB`);
  console.log(`env step, oracle walking (new pose every step): ${perPolicy.env_walking_ms_median.toFixed(2)} ms median, ${perPolicy.env_walking_ms_mean.toFixed(2)} ms mean over ${perPolicy.env_walking_steps} steps`);
  for (const p of perPolicy.policies) {
    console.log(`${p.policy} (${p.model}, depth ${p.depth.join('×')}, GRU ${p.hidden_size}): policy step ${p.policy_step_ms_median.toFixed(2)} ms median (goal ≤ 3 ms for the cpu preset), env step on its own path ${p.env_step_ms_median.toFixed(2)} ms median, over ${p.steps} steps; model load ${p.load_ms.toFixed(0)} ms`);
  }
  console.log(JSON.stringify({
    bench: 'viewer', models,
    cold_start_to_first_frame_ms: load.cold_start_to_first_frame_ms,
    cold_start_to_agents_ready_ms: load.agents_ready_ms,
    cold_start_phases_ms: load.cold_start_phases_ms,
    wasm_init_ms: load.wasm_init_ms,
    total_transfer_bytes: load.total_transfer_bytes,
    total_transfer_with_3d_tab_bytes: with3d.bytes,
    env_step_walking_ms_median: perPolicy.env_walking_ms_median,
    env_step_walking_ms_mean: perPolicy.env_walking_ms_mean,
    policies: perPolicy.policies,
  }));
} catch (e) {
  console.error(`bench failed: ${e.message}`);
  console.error(b.logs.join('\n'));
  process.exitCode = 1;
} finally {
  await b.close();
}
