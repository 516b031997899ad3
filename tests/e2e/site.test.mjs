// The static site (`cargo xtask site`) as a visitor of someone's demo page gets it: `node
// site.test.mjs URL`, where URL is the site folder served under a sub-path by a plain static
// server (xtask serves it at /demo/site/; no gzip copies, no other mounts).
//   - the page loads with no request outside its own folder and no failed request: relative
//     paths, no server logic; the shipped models and the site's share of the sound pack are there;
//   - embed mode: "Copy embed code" gives an iframe whose page hides the controls and plays the
//     one comparison to its end, with the same trajectories as the full viewer on the same link,
//     inside an iframe of another page, fitting its 960-px box.
import { e2eSetup, launch, openViewer, runsOnScreen, sidewaysOverflow } from './browser.mjs';
import path from 'node:path';

const { base, artifacts, checks } = e2eSetup('site.test.mjs');
const { check } = checks;
const shot = (page, name) => page.screenshot({ path: path.join(artifacts, `${name}.png`) });

const b = await launch();
const { page } = b;
const t0 = Date.now();
const requests = [];
page.on('response', (r) => requests.push({ url: r.url(), status: r.status() }));
const outside = () => requests.filter((r) => r.url.startsWith('http') && !r.url.startsWith(base));
const failed = () => requests.filter((r) => r.status >= 400);
try {
  // ------------------------------------------------------------ the full page from the site
  const err = await openViewer(page, base);
  check(!err, 'the site loads without an error', err);
  check(outside().length === 0, 'every request stays inside the site folder (relative paths)', outside().map((r) => r.url).slice(0, 5).join(', '));
  check(failed().length === 0, 'no request fails', failed().map((r) => `${r.status} ${r.url}`).slice(0, 5).join(', '));
  const loaded = await page.evaluate(() => window.sasavan.agents.filter((a) => a.kind === 'policy' && a.policy).length);
  check(loaded >= 1, 'the shipped models load from the site', `${loaded} policies`);
  const pack = await page.evaluate(async () => {
    const res = await fetch('sounds/pack.json').catch(() => null);
    if (!res || !res.ok) return null;
    const index = await res.json();
    return { listed: index.categories.length, licences: index.categories.map((c) => c.licence), shown: window.sasavan.pack.count ?? 0 };
  });
  if (pack) {
    check(pack.listed > 0 && pack.shown === pack.listed, "the page lists the site's share of the real sound pack", `${pack.shown} shown, ${pack.listed} in sounds/pack.json`);
    const allowed = /^(CC0|CC0-1\.0|CC-BY-3\.0|MIT|Expat)$/;
    check(pack.licences.every((l) => l.split(';').map((x) => x.trim()).every((x) => allowed.test(x))), 'the site carries only sounds that CC0, CC-BY-3.0 or MIT let anyone redistribute', [...new Set(pack.licences)].join(' | '));
  } else {
    check(true, 'no sound pack on this site (not fetched): the embedded sounds only');
  }

  // The comparison to embed: the default agents plus the oracle, on the default task.
  await page.check('#agents label:has-text("Oracle") input');
  await page.click('#copy-embed');
  const code = await page.inputValue('#link-text');
  const src = (/<iframe src="([^"]+)"/.exec(code) || [])[1]?.replace(/&amp;/g, '&');
  check(!!src && new URL(src).searchParams.get('embed') === '1' && new URL(src).hash.includes('agents='), '"Copy embed code" gives an iframe of this view with ?embed=1', code.slice(0, 160));
  // The full viewer on the same link, every run to its end.
  const link = src.replace(/[?&]embed=1/, '').replace('?#', '#');
  await openViewer(page, link);
  await page.evaluate(async () => {
    const s = window.sasavan;
    while (s.runs.some((r) => !r.frame.done && r.agent.kind !== 'you')) {
      for (const r of s.runs) if (!r.frame.done) { r.frame = JSON.parse(r.run.step()); r.trajectory = r.run.trajectory(); }
    }
  });
  const full = await runsOnScreen(page);

  // ------------------------------------------------------------ embed mode, alone and in an iframe
  await page.setViewportSize({ width: 960, height: 600 });
  check(!(await openViewer(page, src)), 'the embed page loads without an error');
  const hidden = await page.evaluate(() => ['#controls', '.tabs', '.panel-grid'].map((s) => {
    const el = document.querySelector(s);
    return [s, !el || el.getBoundingClientRect().width === 0];
  }));
  check(hidden.every(([, h]) => h), 'embed mode hides the controls, the tabs and the panels', JSON.stringify(hidden));
  await page.waitForFunction(() => window.sasavan.runs.length && window.sasavan.runs.every((r) => r.frame.done), null, { timeout: 240000 });
  const embedded = await runsOnScreen(page);
  const same = Object.keys(full).length >= 2 && Object.keys(full).every((k) => embedded[k] && embedded[k].trajectory.join(',') === full[k].trajectory.join(','));
  check(same, 'the embed plays the comparison to its end, with the full viewer\'s trajectories', Object.entries(embedded).map(([k, r]) => `${k}: ${r.step} steps, SR ${r.metrics?.success}`).join('; '));
  const open = await page.getAttribute('#embed-open', 'href');
  check(open && !new URL(open).searchParams.has('embed') && new URL(open).hash === new URL(src).hash, '"open in the full viewer" links the same view without the flag', open);
  const o = await sidewaysOverflow(page, ['#map', '#run-table']);
  check(Object.values(o).every((px) => px === 0 || px === null), 'the embed fits a 960-px iframe', JSON.stringify(o));
  await shot(page, 'site-1-embed');

  await page.setContent(`<h2>someone's demo page</h2><iframe id="demo" src="${src.replace(/"/g, '&quot;')}" width="960" height="600" style="border:0"></iframe>`);
  const frame = await (await page.waitForSelector('#demo')).contentFrame();
  await frame.waitForFunction(() => window.sasavan?.runs?.length && window.sasavan.runs.every((r) => r.frame.done), null, { timeout: 240000 });
  const inFrame = await frame.evaluate(() => Object.fromEntries(window.sasavan.runs.map((r) => [r.agent.key, Array.from(r.trajectory).join(',')])));
  check(Object.keys(full).every((k) => inFrame[k] === full[k].trajectory.join(',')), 'inside an iframe of another page it shows the same runs');
  await shot(page, 'site-2-iframe');
} catch (e) {
  check(false, 'site test ran to the end', e?.stack ?? String(e));
  await shot(page, 'site-error').catch(() => {});
} finally {
  if (checks.failures) console.log(b.logs.slice(-30).join('\n'));
  await b.close();
}
console.log(`site e2e: ${checks.failures} failures, ${((Date.now() - t0) / 1000).toFixed(1)} s`);
process.exit(checks.failures ? 1 : 0);
