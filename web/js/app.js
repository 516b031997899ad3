// The sasavan viewer: scene, task and sound pickers, agents from models/index.json, animated
// runs with per-step panels, the across-sounds grid, batch evaluation and speed figures.
// Everything simulated runs in the wasm module (crate/web); this file only drives and draws.

import init, * as wasm from '../pkg/sasavan_web.js';
import { drawTask, makeTransform, palette } from './map.js';
import { drawDepth, drawSpectrograms, drawCompass, drawProbs } from './panels.js';
import { setupView3d } from './view3d.js';
import { loadPack, ensureSounds, heardClass, heardText, heardTags, PACK_BASE } from './sounds.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const MODELS_INDEX = params.get('models') || 'models/index.json';
const t0 = performance.now();

// ---------------------------------------------------------------- state
const state = {
  sounds: [],            // [{name, family, split, origin, source, licence, variants, loaded}]
  pack: null,            // {available, count, note}: the real sound pack (sounds.js)
  agents: [],            // [{key, label, kind: 'policy'|'builtin', policy?, info?, checked, slot}]
  world: null,           // wasm World of the current scene
  map: null,             // its map JSON
  episodes: [],          // episodes of the current world
  task: null,            // {index, start, goal, shortestPath, ...}
  runs: [],              // [{agent, run, frame, trajectory, slot}]
  playing: false,
  timer: null,
  worlds: new Map(),     // scene id -> World (batch evaluation)
  datasets: new Map(),   // path -> Uint8Array
  placing: null,         // null | 'start' | {startNode}
  timings: { policy: [], env: [], firstFrameMs: null, wasmInitMs: null, modelLoadMs: [] },
  batchStop: false,
};
window.sasavan = state; // for the e2e tests and the console

// ---------------------------------------------------------------- errors
function showError(message) {
  $('error-text').textContent = String(message);
  $('error').hidden = false;
  console.error(message);
}
window.sasavanPanic = (message) => showError(`Internal error (please report): ${message}`);
window.addEventListener('unhandledrejection', (e) => showError(e.reason?.message ?? e.reason));
$('error-close').onclick = () => { $('error').hidden = true; };
function status(text) { $('status').textContent = text; }
/** Runs an async UI action; errors go to the banner and the page stays usable. */
function guarded(fn) {
  return async (...args) => {
    try { await fn(...args); } catch (e) { showError(e?.message ?? e); }
  };
}

// ---------------------------------------------------------------- fetching
/** The bytes of `path`, fetched once (the promise is cached, so parallel callers share it). */
function fetchBytes(path) {
  if (!state.datasets.has(path)) {
    const p = fetch(path).then(async (res) => {
      if (!res.ok) throw new Error(`${path}: HTTP ${res.status}`);
      return new Uint8Array(await res.arrayBuffer());
    });
    p.catch(() => state.datasets.delete(path));
    state.datasets.set(path, p);
  }
  return state.datasets.get(path);
}
const datasetPath = (family, split) => `scenes/episodes/${family}/${split}.json.gz`;
const scenePath = (family, split, scene) => `scenes/${family}/${split.split('_')[0]}/${scene}.json`;

// ---------------------------------------------------------------- sounds
const esc = (t) => String(t).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' }[c]));
function soundLabel(s) { return `${s.name} (${heardText(state.agents, s)})`; }
const GROUPS = [
  ['heard', 'heard by every model'], ['unheard', 'unheard by every model'],
  ['mixed', 'heard by some models'], ['unknown', 'no model card to say'],
];

/** The sample rate the policies' envs render audio at (their cards), for pack clips. */
function envRateHz() {
  for (const a of state.agents) {
    const r = a.info?.sample_rate_hz;
    if (r) return r;
  }
  return 16000;
}
/** Loads the real-pack sounds among `names` (if any) and refreshes the lists. */
async function prepareSounds(names) {
  if (await ensureSounds(wasm, state.sounds, names, envRateHz())) {
    state.sounds = JSON.parse(wasm.sounds_json());
    fillSounds();
  }
}
const episodeSound = (e) => e?.sound ?? null;

function fillSounds() {
  const sel = $('sound');
  const prev = sel.value;
  sel.innerHTML = '';
  const keep = document.createElement('option');
  keep.value = ''; keep.textContent = "episode's own sound";
  sel.append(keep);
  // Heard / unheard per model (model cards), embedded bank first, then the real pack.
  for (const [cls, title] of GROUPS) {
    for (const origin of ['embedded', 'real', 'user']) {
      const list = state.sounds.filter((s) => s.origin === origin && heardClass(state.agents, s) === cls);
      if (!list.length) continue;
      const og = document.createElement('optgroup');
      og.label = `${title} · ${origin === 'embedded' ? 'embedded bank' : origin === 'real' ? 'real recorded pack' : 'your sounds'}`;
      for (const s of list) {
        const o = document.createElement('option');
        o.value = s.name; o.textContent = soundLabel(s);
        og.append(o);
      }
      sel.append(og);
    }
  }
  if ([...sel.options].some((o) => o.value === prev)) sel.value = prev;
  const list = $('sound-list');
  const checked = new Set(pickedSounds());
  list.innerHTML = '';
  for (const s of state.sounds) {
    const l = document.createElement('label');
    l.dataset.name = s.name;
    l.dataset.heard = heardClass(state.agents, s);
    l.title = `${s.name}: ${s.split} split of the ${s.origin === 'real' ? 'real pack' : s.origin === 'embedded' ? 'embedded bank' : 'user sounds'}; source ${s.source}${s.licence ? `; licence ${s.licence}` : ''}`;
    l.innerHTML = `<input type="checkbox" value="${esc(s.name)}"${checked.has(s.name) ? ' checked' : ''}> ${esc(s.name)}${heardTags(state.agents, s)} <span class="small">${esc(s.family)}</span>`;
    list.append(l);
  }
  list.onchange = updateSoundCount;
  updateSoundCount();
  showSoundInfo();
}
function showSoundInfo() {
  const name = $('sound').value || episodeSound(state.task);
  const s = state.sounds.find((x) => x.name === name);
  if (!s) { $('sound-info').textContent = ''; return; }
  const credits = s.origin === 'real' ? ` · <a href="${PACK_BASE}CREDITS.md" target="_blank">credits</a>` : '';
  $('sound-info').innerHTML = `${esc(s.name)}: ${heardTags(state.agents, s)} · ${esc(s.origin === 'real' ? 'recorded' : s.origin)}, ${esc(s.split)} split · source ${esc(s.source)}${s.licence ? ` · licence ${esc(s.licence)}` : ''}${credits}`;
}
function pickedSounds() { return [...$('sound-list').querySelectorAll('input:checked')].map((i) => i.value); }
function updateSoundCount() { $('sound-count').textContent = pickedSounds().length; }
$('sound-filter').oninput = () => {
  const q = $('sound-filter').value.toLowerCase();
  for (const l of $('sound-list').children) l.hidden = q && !l.dataset.name.includes(q);
};
$('pick-none').onclick = () => { for (const i of $('sound-list').querySelectorAll('input')) i.checked = false; updateSoundCount(); };
$('pick-mixed').onclick = () => {
  $('pick-none').onclick();
  const by = (cls) => state.sounds.filter((s) => heardClass(state.agents, s) === cls);
  let heard = by('heard'), unheard = by('unheard');
  if (!heard.length && !unheard.length) { heard = state.sounds.filter((s) => s.split === 'train'); unheard = state.sounds.filter((s) => s.split !== 'train'); }
  for (const s of [...heard.slice(0, 2), ...unheard.slice(0, 2)]) $('sound-list').querySelector(`input[value="${CSS.escape(s.name)}"]`).checked = true;
  updateSoundCount();
};

// ---------------------------------------------------------------- agents
function agentSlotColour(slot) { const [d, l] = palette(slot); return `linear-gradient(90deg, rgb(${d}), rgb(${l}))`; }

function renderAgents() {
  const box = $('agents');
  box.innerHTML = '';
  state.agents.forEach((a, i) => {
    a.slot = i;
    const l = document.createElement('label');
    const card = a.info?.card;
    const title = card ? `${card.model}: ${card.env_steps} env steps, ${card.updates} updates, seed ${card.seed}, ${card.parameters} parameters` : a.kind;
    l.title = title;
    l.innerHTML = `<input type="checkbox" ${a.checked ? 'checked' : ''}> <span class="swatch" style="background:${agentSlotColour(i)}"></span>${a.label}`;
    l.querySelector('input').onchange = guarded(async (e) => {
      const box = e.target;
      if (box.checked && a.kind === 'policy' && !a.policy) {
        box.disabled = true;
        status(`loading ${a.label}…`);
        try { await ensurePolicy(a); } catch (err) { box.checked = false; throw err; } finally { box.disabled = false; }
        status(`loaded ${a.label}`);
      }
      a.checked = box.checked;
      renderSelectedAgent();
      fillSounds(); // heard / unheard marks follow the checked agents
    });
    box.append(l);
    if (card) {
      const d = document.createElement('details');
      d.className = 'small';
      d.innerHTML = `<summary>model card</summary><pre style="max-height:160px;overflow:auto">${JSON.stringify(card, null, 1).replace(/</g, '&lt;')}</pre>`;
      box.append(d);
    }
  });
  renderSelectedAgent();
  fillSounds(); // heard / unheard marks follow the agents' model cards
}

function renderSelectedAgent() {
  const sel = $('selected-agent');
  const prev = sel.value;
  sel.innerHTML = '';
  state.agents.forEach((a, i) => {
    if (!a.checked) return;
    const o = document.createElement('option'); o.value = i; o.textContent = a.label; sel.append(o);
  });
  if ([...sel.options].some((o) => o.value === prev)) sel.value = prev;
}
$('selected-agent').onchange = () => drawAll();

async function loadPolicy(bytes, file, label, cardText) {
  const t = performance.now();
  const policy = new wasm.WebPolicy(bytes, file);
  if (cardText) policy.set_card_json(cardText, file.replace(/\.onnx$/, '.model_card.json'));
  const info = JSON.parse(policy.info_json());
  state.timings.modelLoadMs.push(performance.now() - t);
  return { key: file, label: label || info.model || file, kind: 'policy', policy, info, checked: true };
}

/**
 * Agents for every entry of the models index. Each model's card (small) is fetched at once, so
 * the agent list and its heard / unheard marks are complete; its ONNX file only when the agent is
 * first checked: the models of the scene family on screen start checked, those of other families
 * are fetched if the user checks them (e.g. to run an apartment policy in a house).
 */
async function loadModelsIndex(family) {
  // The index is read by crate/web (sasavan-policy's ModelIndex): paths come back resolved
  // against the index's folder, and a bad entry comes back as an error naming its field.
  let index;
  try {
    const res = await fetch(MODELS_INDEX);
    if (!res.ok) throw new Error(`HTTP ${res.status}`);
    index = JSON.parse(wasm.models_index_json(await res.text(), MODELS_INDEX));
  } catch (e) {
    status(`no models index at ${MODELS_INDEX} (${e.message}); built-in agents only`);
    return [];
  }
  for (const message of index.errors) showError(message);
  const agents = index.models.map((m) => ({
    key: m.onnx, label: m.name || m.onnx, kind: 'policy', fromIndex: true, family: m.family, policy: null, checked: false,
    cardFile: m.card, cardText: null, info: null, loading: null,
  }));
  // Cards side by side; a missing card only loses the heard / unheard marks.
  await Promise.all(agents.map(async (a) => {
    if (!a.cardFile) return;
    const res = await fetch(a.cardFile).catch(() => null);
    if (!res?.ok) return;
    a.cardText = await res.text();
    try {
      a.info = JSON.parse(wasm.model_card_info_json(a.cardText, a.cardFile));
    } catch (e) {
      showError(e.message ?? e);
    }
  }));
  const mine = agents.filter((a) => familyMatches(a, family));
  await Promise.all(mine.map((a) => ensurePolicy(a).then(() => { a.checked = true; }, (e) => showError(e.message ?? e))));
  return agents;
}

function familyMatches(agent, family) { return agent.family === null || agent.family === family; }

/** Fetches and builds an index agent's policy once; later calls share the first. */
function ensurePolicy(agent) {
  if (agent.policy || agent.kind !== 'policy') return Promise.resolve(agent);
  if (!agent.loading) {
    agent.loading = fetchBytes(agent.key).then(async (bytes) => {
      const loaded = await loadPolicy(bytes, agent.key, agent.label, agent.cardText);
      state.datasets.delete(agent.key); // the policy keeps what it needs
      Object.assign(agent, { policy: loaded.policy, info: loaded.info });
      return agent;
    });
    agent.loading.catch(() => { agent.loading = null; });
  }
  return agent.loading;
}

/** Checks the index models of `family` (loading them) and unchecks the other families' ones. */
async function selectFamilyAgents(family) {
  const fromIndex = state.agents.filter((a) => a.fromIndex);
  if (!fromIndex.length) return;
  const mine = fromIndex.filter((a) => familyMatches(a, family));
  if (mine.some((a) => !a.policy)) status(`loading the ${family} policies…`);
  await Promise.all(mine.map((a) => ensurePolicy(a).then(() => { a.checked = true; }, (e) => showError(e.message ?? e))));
  for (const a of fromIndex) if (!familyMatches(a, family)) a.checked = false;
  if (!state.agents.some((a) => a.checked)) state.agents.find((a) => a.key === 'shortest-path').checked = true;
  renderAgents();
}

$('model-file').onchange = guarded(async (e) => {
  const f = e.target.files[0];
  if (!f) return;
  e.target.value = '';
  const a = await loadPolicy(new Uint8Array(await f.arrayBuffer()), f.name, `${f.name} (loaded)`);
  state.agents.splice(state.agents.length - 2, 0, a);
  renderAgents();
  status(`loaded policy ${f.name}`);
});

// ---------------------------------------------------------------- scenes and tasks
async function loadDataset() {
  const family = $('family').value, split = $('split').value;
  const bytes = await fetchBytes(datasetPath(family, split));
  const scenes = JSON.parse(wasm.dataset_scenes_json(bytes, datasetPath(family, split)));
  const sel = $('scene');
  sel.innerHTML = '';
  for (const s of scenes) {
    const o = document.createElement('option'); o.value = s.scene_id; o.textContent = `${s.scene_id} (${s.episodes} episodes)`; sel.append(o);
  }
  await loadScene();
}

async function loadScene() {
  const family = $('family').value, split = $('split').value, scene = $('scene').value;
  const path = scenePath(family, split, scene);
  const world = new wasm.World(await fetchBytes(path), path);
  world.load_episodes(await fetchBytes(datasetPath(family, split)), datasetPath(family, split));
  await setWorld(world);
}

async function setWorld(world) {
  state.world = world;
  state.map = JSON.parse(world.map_json());
  await refreshEpisodes(0);
}

async function refreshEpisodes(select) {
  state.episodes = JSON.parse(state.world.episodes_json());
  const sel = $('episode');
  sel.innerHTML = '';
  for (const e of state.episodes) {
    const o = document.createElement('option');
    o.value = e.index;
    o.textContent = `${e.id}: ${e.geodesic_m.toFixed(1)} m${e.sound ? ', ' + e.sound : ''}`;
    sel.append(o);
  }
  if (state.episodes.length) { sel.value = select; await selectEpisode(); } else { state.task = null; clearRuns(); drawAll(); }
}

async function selectEpisode() {
  const e = state.episodes[Number($('episode').value)];
  if (!e) return;
  state.task = { ...e, shortestPath: state.world.shortest_path(e.index) };
  await prepareSounds([e.sound, $('sound').value]);
  const s = state.sounds.find((x) => x.name === e.sound);
  $('task-info').textContent = `${state.map.name}: ${state.map.floor_area_m2.toFixed(0)} m², geodesic ${e.geodesic_m.toFixed(2)} m, ${e.num_action} actions at best; sound ${e.sound ?? '(none)'}${s ? ` (${heardText(state.agents, s)})` : ''}`;
  showSoundInfo();
  // Fresh runs at the start pose, so the panels show what each agent sees before its first step.
  startRuns();
}

$('family').onchange = guarded(async () => { await selectFamilyAgents($('family').value); await loadDataset(); });
$('split').onchange = guarded(loadDataset);
$('scene').onchange = guarded(loadScene);
$('episode').onchange = guarded(selectEpisode);

$('scene-file').onchange = guarded(async (e) => {
  const f = e.target.files[0];
  if (!f) return;
  e.target.value = '';
  // Errors (malformed JSON, a bad field) are thrown here and shown; the current scene stays.
  const world = new wasm.World(new Uint8Array(await f.arrayBuffer()), f.name);
  await setWorld(world);
  status(`loaded scene ${f.name}: place start and goal on the map`);
  state.placing = 'start';
});

$('place').onclick = () => { state.placing = 'start'; status('click the map to place the start'); };
$('map').onclick = guarded(async (ev) => {
  if (!state.placing || !state.map) return;
  const canvas = $('map');
  const rect = canvas.getBoundingClientRect();
  const tf = makeTransform(state.map, canvas.width, canvas.height);
  const [x, z] = tf.toWorld((ev.clientX - rect.left) * canvas.width / rect.width, (ev.clientY - rect.top) * canvas.height / rect.height);
  const node = state.world.nearest_node(x, z);
  if (node === undefined) { status('no navigable point there; click inside a room'); return; }
  if (state.placing === 'start') {
    state.placing = { startNode: node };
    status('now click the goal (where the sound source is)');
    return;
  }
  const index = state.world.place_episode(state.placing.startNode, 0, node, 1.2);
  state.placing = null;
  await refreshEpisodes(index);
  status(`placed episode ${index}`);
});

// ---------------------------------------------------------------- runs
function clearRuns() {
  pause();
  for (const r of state.runs) r.run.free();
  state.runs = [];
  renderRunTable();
}

function makeRun(agent, world, episode, sound) {
  const greedy = $('greedy').checked;
  // Each agent samples from its own stream, so two policies never share their random draws.
  const seed = BigInt(Math.max(0, Math.floor(Number($('seed').value) || 0)) + agent.slot);
  return agent.kind === 'policy'
    ? wasm.Run.with_policy(world, episode, sound || undefined, agent.policy, greedy, seed)
    : wasm.Run.with_agent(world, episode, sound || undefined, agent.key, seed);
}

function startRuns() {
  clearRuns();
  if (!state.task) throw new Error('pick or place an episode first');
  const sound = $('sound').value;
  for (const agent of state.agents.filter((a) => a.checked)) {
    const run = makeRun(agent, state.world, state.task.index, sound);
    const frame = JSON.parse(run.frame_json());
    state.runs.push({ agent, run, frame, trajectory: run.trajectory(), slot: agent.slot });
  }
  drawAll();
  if (state.timings.firstFrameMs === null) state.timings.firstFrameMs = performance.now();
}

function stepRuns() {
  let active = false;
  for (const r of state.runs) {
    if (r.frame.done) continue;
    r.frame = JSON.parse(r.run.step());
    r.trajectory = r.run.trajectory();
    if (r.agent.kind === 'policy') state.timings.policy.push(r.frame.policy_ms);
    state.timings.env.push(r.frame.env_ms);
    active ||= !r.frame.done;
  }
  drawAll();
  return active;
}

function play() {
  if (!state.runs.length) startRuns();
  pause();
  state.playing = true;
  const tick = () => {
    if (!state.playing) return;
    const t = performance.now();
    const more = stepRuns();
    if (!more) { pause(); status('all agents finished'); return; }
    const wait = Math.max(0, 1000 / Number($('speed').value) - (performance.now() - t));
    state.timer = setTimeout(tick, wait);
  };
  tick();
}
function pause() { state.playing = false; clearTimeout(state.timer); }

$('run').onclick = guarded(async () => { startRuns(); play(); });
$('play').onclick = guarded(async () => play());
$('pause').onclick = () => pause();
$('step').onclick = guarded(async () => { pause(); if (!state.runs.length) startRuns(); else stepRuns(); });
$('speed').oninput = () => { $('speed-label').textContent = $('speed').value; };

// ---------------------------------------------------------------- drawing
function selectedRun() {
  const i = Number($('selected-agent').value);
  return state.runs.find((r) => r.slot === i) || state.runs[0];
}

function drawAll() {
  if (!state.map) return;
  drawTask($('map'), state.map, state.task, state.runs);
  $('legend').innerHTML = '<span class="swatch" style="background:#ffd60a"></span>start <span class="swatch" style="background:#e3262b"></span>goal <span class="swatch" style="background:#2ca02c"></span>shortest path ' +
    state.runs.map((r) => `<span class="swatch" style="background:${agentSlotColour(r.slot)}"></span>${r.agent.label} (dark → light = early → late)`).join(' ');
  const r = selectedRun();
  for (const id of ['depth', 'spec-left', 'spec-right', 'compass', 'probs']) if (!r) $(id).getContext('2d').clearRect(0, 0, 1e4, 1e4);
  if (!r) $('frame-info').textContent = 'no agent checked';
  if (r) {
    drawDepth($('depth'), r.run.depth(), r.run.depth_shape());
    drawSpectrograms($('spec-left'), $('spec-right'), r.run.spectrogram(), r.run.spectrogram_shape());
    const pred = r.frame.location_predicted;
    const hasPred = pred && pred.some((v) => v !== 0);
    drawCompass($('compass'), r.frame.location_target, hasPred ? pred : null);
    drawProbs($('probs'), r.frame.probs, r.frame.value, r.frame.next_action);
    $('frame-info').textContent = `step ${r.frame.step}, ${r.frame.distance_to_goal_m.toFixed(1)} m to goal${r.frame.collision ? ', collided' : ''}${r.frame.done ? ' — done' : `, next ${r.frame.next_action}`}`;
  }
  renderRunTable();
}

const fmt = (v, d = 2) => (v == null || Number.isNaN(v) ? '—' : Number(v).toFixed(d));

function renderRunTable() {
  const t = $('run-table');
  if (!state.runs.length) { t.innerHTML = ''; return; }
  t.innerHTML = '<tr><th>agent</th><th>step</th><th>done</th><th>success</th><th>SPL</th><th>SoftSPL</th><th>SNA</th><th>DTG (m)</th><th>policy ms</th><th>env ms</th></tr>' +
    state.runs.map((r) => {
      const m = r.frame.metrics;
      return `<tr><td><span class="swatch" style="background:${agentSlotColour(r.slot)}"></span>${r.agent.label}</td><td>${r.frame.step}</td><td>${r.frame.done ? 'yes' : ''}</td>` +
        `<td>${m ? fmt(m.success, 0) : ''}</td><td>${m ? fmt(m.spl) : ''}</td><td>${m ? fmt(m.softspl) : ''}</td><td>${m ? fmt(m.sna) : ''}</td>` +
        `<td>${fmt(r.frame.distance_to_goal_m)}</td><td>${fmt(r.frame.mean_policy_ms)}</td><td>${fmt(r.frame.mean_env_ms)}</td></tr>`;
    }).join('');
}

// ---------------------------------------------------------------- audio
let audioCtx = null;
let audioSource = null;
function playBuffer(channels, rate) {
  audioCtx ??= new AudioContext();
  stopAudio();
  const buf = audioCtx.createBuffer(channels.length, channels[0].length, rate);
  channels.forEach((c, i) => buf.copyToChannel(c, i));
  audioSource = audioCtx.createBufferSource();
  audioSource.buffer = buf;
  audioSource.connect(audioCtx.destination);
  audioSource.start();
  return buf;
}
function stopAudio() { try { audioSource?.stop(); } catch { /* already stopped */ } audioSource = null; }
function currentSound() {
  return $('sound').value || state.task?.sound || null;
}
const RATE = 44100;
/** What was played last, for the e2e test: {name, kind, rate, samples, rms}. */
function notePlayed(name, kind, channels, rate) {
  const all = channels.flatMap((c) => Array.from(c));
  const rms = Math.sqrt(all.reduce((a, v) => a + v * v, 0) / Math.max(1, all.length));
  state.lastPlayed = { name, kind, rate, samples: channels[0].length, channels: channels.length, rms };
}
$('play-dry').onclick = guarded(async () => {
  const name = currentSound();
  if (!name) throw new Error('this episode has no sound; pick one');
  await prepareSounds([name]);
  const dry = new Float32Array(state.world.dry_sound(name, 0, RATE));
  notePlayed(name, 'dry', [dry], RATE);
  playBuffer([dry], RATE);
  status(`playing ${name} (dry)`);
});
$('play-binaural').onclick = guarded(async () => {
  const name = currentSound();
  if (!name || !state.task) throw new Error('pick an episode and a sound first');
  await prepareSounds([name]);
  const r = selectedRun();
  const node = r ? r.frame.node : state.task.start_node;
  const qt = r ? r.frame.quarter_turns : state.task.start_deg / 90;
  const both = state.world.binaural(state.task.index, name, 0, node, qt, RATE);
  const n = both.length / 2;
  notePlayed(name, 'binaural', [both.slice(0, n), both.slice(n)], RATE);
  playBuffer([both.slice(0, n), both.slice(n)], RATE);
  status(`playing ${name} as heard at node ${node}, heading ${qt * 90}°`);
});
$('stop-audio').onclick = stopAudio;
$('sound').onchange = guarded(async () => {
  await prepareSounds([$('sound').value]);
  showSoundInfo();
  if (state.task) startRuns();
});
$('greedy').onchange = guarded(async () => { if (state.task) startRuns(); });
$('seed').onchange = guarded(async () => { if (state.task) startRuns(); });

// ---------------------------------------------------------------- tabs
for (const b of document.querySelectorAll('.tabs button')) {
  b.onclick = () => {
    for (const o of document.querySelectorAll('.tabs button')) o.classList.toggle('active', o === b);
    for (const t of document.querySelectorAll('.tab')) t.hidden = t.id !== `tab-${b.dataset.tab}`;
    if (b.dataset.tab === 'speed') renderSpeed();
    showView3d(b.dataset.tab === 'view3d').catch((e) => showError(e?.message ?? e));
  };
}
const showView3d = setupView3d(state, params.get('gfx') || 'auto');
const yieldToPage = () => new Promise((r) => setTimeout(r, 0));

/** Runs one agent on one episode to the end, yielding to the page every few steps. */
async function runToEnd(agent, world, episode, sound) {
  const run = makeRun(agent, world, episode, sound);
  try {
    let frame = JSON.parse(run.frame_json());
    while (!frame.done) {
      frame = JSON.parse(run.run_to_end(25));
      await yieldToPage();
    }
    return { frame, trajectory: run.trajectory() };
  } finally {
    run.free();
  }
}

// ---------------------------------------------------------------- across sounds
$('across-run').onclick = guarded(async () => {
  if (!state.task) throw new Error('pick or place an episode first');
  let sounds = pickedSounds();
  if (sounds.length < 2) { $('pick-mixed').onclick(); sounds = pickedSounds(); }
  await prepareSounds(sounds);
  const agents = state.agents.filter((a) => a.checked);
  const grid = $('across-grid');
  grid.innerHTML = '';
  // Cells shrink with the window (the maps scale with them), so the grid fits 1100 px and up.
  grid.style.gridTemplateColumns = `minmax(64px, 120px) repeat(${sounds.length}, minmax(0, 1fr)) minmax(72px, 96px)`;
  grid.append(Object.assign(document.createElement('div'), { className: 'rowhead', textContent: '' }));
  for (const s of sounds) {
    const info = state.sounds.find((x) => x.name === s);
    const h = document.createElement('div');
    h.className = 'rowhead';
    h.innerHTML = `${esc(s)}${info ? heardTags(state.agents, info) : ''}`;
    grid.append(h);
  }
  grid.append(Object.assign(document.createElement('div'), { className: 'rowhead', textContent: 'cross-sound divergence' }));
  const total = agents.length * sounds.length;
  let done = 0;
  state.across = [];
  for (const agent of agents) {
    grid.append(Object.assign(document.createElement('div'), { className: 'rowhead', textContent: agent.label }));
    const paths = [];
    for (const s of sounds) {
      const res = await runToEnd(agent, state.world, state.task.index, s);
      paths.push(res.trajectory);
      const cell = document.createElement('div');
      cell.className = 'cell';
      const c = document.createElement('canvas');
      c.width = 220; c.height = 180;
      c.className = 'across-map';
      cell.append(c);
      drawTask(c, state.map, state.task, [{ trajectory: res.trajectory, slot: agent.slot }], { margin: 6, noPose: true, width: 2.5 });
      const m = res.frame.metrics;
      const d = document.createElement('div');
      d.textContent = `success ${fmt(m.success, 0)} · SPL ${fmt(m.spl)} · SNA ${fmt(m.sna)} · ${res.frame.step} steps`;
      cell.append(d);
      grid.append(cell);
      state.across.push({ agent: agent.label, sound: s, metrics: m, steps: res.frame.step });
      $('across-bar').style.width = `${(100 * ++done) / total}%`;
    }
    const flat = new Float32Array(paths.reduce((n, p) => n + p.length, 0));
    let at = 0;
    for (const p of paths) { flat.set(p, at); at += p.length; }
    const div = wasm.cross_sound_divergence(flat, new Uint32Array(paths.map((p) => p.length / 2)));
    grid.append(Object.assign(document.createElement('div'), { className: 'cell', textContent: `${fmt(div)} m` }));
    state.across.push({ agent: agent.label, divergence_m: div });
  }
  status('across sounds: done');
});

// ---------------------------------------------------------------- batch evaluation
async function worldFor(family, split, sceneId) {
  const key = `${family}/${split}/${sceneId}`;
  if (!state.worlds.has(key)) {
    const path = scenePath(family, split, sceneId);
    const w = new wasm.World(await fetchBytes(path), path);
    w.load_episodes(await fetchBytes(datasetPath(family, split)), datasetPath(family, split));
    state.worlds.set(key, w);
  }
  return state.worlds.get(key);
}

$('batch-stop').onclick = () => { state.batchStop = true; };
$('batch-run').onclick = guarded(async () => {
  state.batchStop = false;
  const family = $('family').value;
  const n = Math.max(1, Number($('batch-n').value) || 1);
  const agents = state.agents.filter((a) => a.checked);
  const splits = ['test_heard', 'test_unheard'];
  // The first n episodes of each split file, grouped per scene.
  const jobs = [];
  for (const split of splits) {
    const bytes = await fetchBytes(datasetPath(family, split));
    const scenes = JSON.parse(wasm.dataset_scenes_json(bytes, datasetPath(family, split)));
    let left = n;
    for (const s of scenes) {
      if (left <= 0) break;
      const w = await worldFor(family, split, s.scene_id);
      const take = Math.min(left, s.episodes);
      const eps = JSON.parse(w.episodes_json());
      await prepareSounds(eps.slice(0, take).map(episodeSound));
      for (let i = 0; i < take; i++) jobs.push({ split, world: w, episode: i, sound: episodeSound(eps[i]) });
      left -= take;
    }
  }
  const results = {};
  const total = jobs.length * agents.length;
  let done = 0;
  const t = performance.now();
  for (const agent of agents) {
    for (const job of jobs) {
      if (state.batchStop) { status('batch evaluation stopped'); renderBatch(results, agents, splits); return; }
      const res = await runToEnd(agent, job.world, job.episode, '');
      const key = `${agent.label}|${job.split}`;
      const heard = agent.info?.train_sounds ? agent.info.train_sounds.includes(job.sound) : null;
      (results[key] ??= []).push({ ...res.frame.metrics, heard_by_model: heard });
      done++;
      $('batch-bar').style.width = `${(100 * done) / total}%`;
      const eta = ((performance.now() - t) / done) * (total - done) / 1000;
      $('batch-status').textContent = `${done} / ${total} episodes · ${agent.label} · ${job.split} · about ${eta.toFixed(0)} s left`;
    }
    renderBatch(results, agents, splits);
  }
  $('batch-status').textContent = `${total} episodes in ${((performance.now() - t) / 1000).toFixed(1)} s`;
  state.batchResults = results;
  renderBatch(results, agents, splits);
});

function renderBatch(results, agents, splits) {
  const mean = (list, k) => list.reduce((s, m) => s + m[k], 0) / list.length;
  // "heard" / "unheard" are the dataset's splits; the last column of each says how many of
  // those episodes' sounds are in that model's own training sounds (its card).
  let html = '<tr><th rowspan="2">method</th>' + splits.map((s) => `<th colspan="4">${s.replace('test_', '')}</th>`).join('') + '</tr><tr>' +
    splits.map(() => '<th>SR</th><th>SPL</th><th>SNA</th><th title="episodes whose sound is among the model card\'s training sounds">heard by model</th>').join('') + '</tr>';
  for (const a of agents) {
    html += `<tr><td>${a.label}</td>`;
    for (const s of splits) {
      const list = results[`${a.label}|${s}`];
      const known = list?.filter((m) => m.heard_by_model !== null) ?? [];
      const byModel = known.length ? `${known.filter((m) => m.heard_by_model).length}/${known.length}` : '—';
      html += list?.length ? `<td>${fmt(mean(list, 'success'), 3)}</td><td>${fmt(mean(list, 'spl'), 3)}</td><td>${fmt(mean(list, 'sna'), 3)}</td><td>${byModel}</td>` : '<td></td><td></td><td></td><td></td>';
    }
    html += '</tr>';
  }
  $('batch-table').innerHTML = html;
}

// ---------------------------------------------------------------- speed
function median(xs) {
  if (!xs.length) return null;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}
function mean(xs) { return xs.length ? xs.reduce((a, b) => a + b, 0) / xs.length : null; }
export function speedFigures() {
  const entries = [...performance.getEntriesByType('navigation'), ...performance.getEntriesByType('resource')];
  const transfer = entries.reduce((n, e) => n + (e.transferSize || e.encodedBodySize || 0), 0);
  return {
    policy_step_ms_median: median(state.timings.policy),
    policy_step_ms_mean: mean(state.timings.policy),
    env_step_ms_median: median(state.timings.env),
    env_step_ms_mean: mean(state.timings.env),
    wasm_init_ms: state.timings.wasmInitMs,
    cold_start_to_first_frame_ms: state.timings.firstFrameMs,
    policies_loaded_ms: state.timings.policiesLoadedMs ?? null,
    agents_ready_ms: state.timings.agentsReadyMs ?? null,
    model_load_ms: state.timings.modelLoadMs,
    total_transfer_bytes: transfer,
    steps_timed: state.timings.env.length,
  };
}
window.sasavanSpeed = speedFigures;
function renderSpeed() {
  const f = speedFigures();
  const rows = [
    ['policy step (median / mean)', f.policy_step_ms_median == null ? '—' : `${fmt(f.policy_step_ms_median)} / ${fmt(f.policy_step_ms_mean)} ms`, '≤ 3 ms for the cpu preset'],
    ['env step (median / mean)', f.env_step_ms_median == null ? '—' : `${fmt(f.env_step_ms_median)} / ${fmt(f.env_step_ms_mean)} ms`, 'turns hit the observation cache; the browser clock has 0.1 ms steps'],
    ['wasm instantiate', `${fmt(f.wasm_init_ms, 0)} ms`, ''],
    ['cold start → first frame (map and task)', f.cold_start_to_first_frame_ms == null ? '—' : `${fmt(f.cold_start_to_first_frame_ms / 1000)} s`, '≤ 1.5 s from localhost'],
    ['cold start → every agent at its start', f.agents_ready_ms == null ? '—' : `${fmt(f.agents_ready_ms / 1000)} s`, ''],
    ['total transfer', `${fmt(f.total_transfer_bytes / 1e6)} MB`, '≤ 8 MB'],
    ['steps timed', f.steps_timed, ''],
  ];
  $('speed-table').innerHTML = '<tr><th>figure</th><th>measured here</th><th>goal</th></tr>' + rows.map((r) => `<tr><td>${r[0]}</td><td>${r[1]}</td><td>${r[2]}</td></tr>`).join('');
}

// ---------------------------------------------------------------- start
async function main() {
  status('loading the simulator (wasm)…');
  await init();
  state.timings.wasmInitMs = performance.now() - t0;
  $('version').textContent = wasm.version();
  state.sounds = JSON.parse(wasm.sounds_json());
  fillSounds();
  // The real pack's index (small); its clips come when a sound is first used.
  const packLoading = loadPack(wasm).catch((e) => ({ available: false, note: `the real sound pack is unusable: ${e?.message ?? e}`, error: true }));
  // Policies and the default task load side by side: the map (scene, start, goal, shortest
  // path) is the first frame; the agents join it when their files have arrived.
  status('loading scenes and policies…');
  const policiesLoading = loadModelsIndex($('family').value);
  const builtins = [
    { key: 'shortest-path', label: 'Oracle (shortest path)', kind: 'builtin', checked: false },
    { key: 'random', label: 'Random', kind: 'builtin', checked: false },
  ];
  state.agents = [...builtins];
  renderAgents();
  // The pack's index first (one small file): episodes may name its sounds.
  state.pack = await packLoading;
  if (state.pack.error) showError(state.pack.note);
  $('pack-note').textContent = state.pack.note;
  if (state.pack.available) { state.sounds = JSON.parse(wasm.sounds_json()); fillSounds(); }
  await loadDataset(); // draws the first frame
  const policies = await policiesLoading;
  state.timings.policiesLoadedMs = performance.now();
  builtins[0].checked = !policies.some((a) => a.checked);
  state.agents = [...policies, ...builtins];
  renderAgents();
  startRuns();
  state.timings.agentsReadyMs = performance.now();
  const loaded = policies.filter((a) => a.policy).length;
  status(`ready: ${loaded} of ${policies.length} polic${policies.length === 1 ? 'y' : 'ies'} from ${MODELS_INDEX} loaded (the ${$('family').value} ones), ${state.sounds.length} sounds${state.pack.available ? ` (${state.pack.count} from the real pack)` : ''}`);
  document.body.dataset.ready = '1';
}
main().catch((e) => { showError(e?.message ?? e); status('failed to start'); });
