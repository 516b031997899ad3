// The sasavan viewer: scene, task and sound pickers, agents from models/index.json, animated
// runs with per-step panels, the across-sounds grid, batch evaluation and speed figures.
// Everything simulated runs in the wasm module (crate/web); this file only drives and draws.

import init, * as wasm from '../pkg/sasavan_web.js';
import { drawTask, makeTransform, palette, taskColours, useStyle, YOU_SLOT } from './map.js';
import { LiveSound } from './live.js';
import { readLink, writeLink } from './link.js';
import { drawDepth, drawSpectrograms, drawCompass, drawProbs, drawWaypointProbs, drawMaps, drawNote } from './panels.js';
import { setupView3d } from './view3d.js';
import { loadPack, ensureSounds, heardClass, heardText, heardTags, useMarks, PACK_BASE } from './sounds.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const MODELS_INDEX = params.get('models') || 'models/index.json';
// Embed mode (`?embed=1`, for an iframe in a demo page): no controls, the one comparison a
// shared link holds, played to its end, and a link to the full viewer.
const EMBED = params.get('embed') === '1';
if (EMBED) document.body.classList.add('embed');
const t0 = performance.now();

// ---------------------------------------------------------------- state
const state = {
  sounds: [],            // [{name, family, split, origin, source, licence, variants, loaded}]
  bank: null,            // wasm Sounds: the library those come from (crate/web/src/sounds.rs)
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
  episodeFiles: new Map(), // episode dataset path -> Promise<wasm.EpisodeFile> (parsed once)
  placing: null,         // null | 'start' | {startNode}
  timings: { policy: [], env: [], firstFrameMs: null, wasmInitMs: null, modelLoadMs: [], marks: [] },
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
/** The episode dataset at `path`, fetched and parsed once (wasm.EpisodeFile): its scene list
 * and every scene's episodes come from the one parse. */
function episodeFile(path) {
  if (!state.episodeFiles.has(path)) {
    const p = fetchBytes(path).then((bytes) => {
      const parsed = new wasm.EpisodeFile(bytes, path);
      state.datasets.delete(path); // the parsed file keeps what it needs
      return parsed;
    });
    p.catch(() => state.episodeFiles.delete(path));
    state.episodeFiles.set(path, p);
  }
  return state.episodeFiles.get(path);
}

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
// The repository's layout is the simulator's (sasavan_sim::layout), the one the native tools use.
const datasetPath = (family, split) => wasm.dataset_path(family, split);
const scenePath = (family, split, scene) => wasm.scene_path(family, split, scene);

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
  if (await ensureSounds(state.bank, state.sounds, names, envRateHz())) {
    state.sounds = JSON.parse(state.bank.sounds_json());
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
  if (youRun()) { const o = document.createElement('option'); o.value = 'you'; o.textContent = YOU.label; sel.append(o); }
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
    key: m.onnx, label: m.name || m.onnx, kind: 'policy', fromIndex: true, family: m.family, onDemand: m.on_demand, policy: null, checked: false,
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
  // On-demand entries (e.g. the Direction Follower) wait until someone checks them.
  const mine = agents.filter((a) => familyMatches(a, family) && !a.onDemand);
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
  const mine = fromIndex.filter((a) => familyMatches(a, family) && !a.onDemand);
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
/** Lists the scenes of the family and split picked; loads `scene` when it is one, else the first. */
async function loadDataset(scene) {
  const family = $('family').value, split = $('split').value;
  const scenes = JSON.parse((await episodeFile(datasetPath(family, split))).scenes_json());
  mark('episode dataset');
  const sel = $('scene');
  sel.innerHTML = '';
  for (const s of scenes) {
    const o = document.createElement('option'); o.value = s.scene_id; o.textContent = `${s.scene_id} (${s.episodes} episodes)`; sel.append(o);
  }
  if (scene && scenes.some((s) => s.scene_id === scene)) sel.value = scene;
  else if (scene) showError(`link: no scene "${scene}" in ${datasetPath(family, split)}`);
  await loadScene();
}

async function loadScene() {
  const family = $('family').value, split = $('split').value, scene = $('scene').value;
  const path = scenePath(family, split, scene);
  const world = new wasm.World(await fetchBytes(path), path, state.bank);
  world.load_episode_file(await episodeFile(datasetPath(family, split)));
  mark('scene and its episodes');
  await setWorld(world);
}

async function setWorld(world) {
  endWalk();
  state.sceneFromFile = null;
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
  endWalk();
  state.task = { ...e, shortestPath: state.world.shortest_path(e.index) };
  await prepareSounds([e.sound, $('sound').value]);
  mark('task sounds');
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
  const world = new wasm.World(new Uint8Array(await f.arrayBuffer()), f.name, state.bank);
  await setWorld(world);
  state.sceneFromFile = f.name;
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
/** Frees the agents' runs; the visitor's walk (if any) stays on screen beside the next ones. */
function clearRuns() {
  pause();
  for (const r of state.runs) if (r.agent.kind !== 'you') r.run.free();
  state.runs = state.runs.filter((r) => r.agent.kind === 'you');
  state.shown = null;
  renderRunTable();
}

/** The noise controls: {snr: dB or undefined, depth: bool}. */
function noiseSetting() {
  const v = $('snr').value;
  return { snr: v === '' ? undefined : Number(v), depth: $('depth-noise').checked };
}
/** Puts the noise controls into `world`, so the next run made from it observes them. */
function applyNoise(world) {
  const n = noiseSetting();
  world.set_noise(n.snr, n.depth);
}

function makeRun(agent, world, episode, sound) {
  applyNoise(world);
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
    run.keep_history(); // for the timeline
    const frame = JSON.parse(run.frame_json());
    state.runs.push({ agent, run, frame, trajectory: run.trajectory(), marks: run.waypoint_marks(), slot: agent.slot });
  }
  state.stepCount = 0;
  state.viewStep = null;
  drawAll();
  if (state.timings.firstFrameMs === null) {
    mark('first frame');
    state.timings.firstFrameMs = performance.now();
  }
}

/** One step of every agent still running; returns whether any is still running after it. */
function stepRuns({ draw = true } = {}) {
  state.viewStep = null; // stepping shows the live end again
  let active = false;
  let stepped = false;
  for (const r of state.runs) {
    if (r.frame.done || r.agent.kind === 'you') continue;
    stepped = true;
    r.frame = JSON.parse(r.run.step());
    r.trajectory = r.run.trajectory();
    r.marks = r.run.waypoint_marks();
    if (r.agent.kind === 'policy') state.timings.policy.push(r.frame.policy_ms);
    state.timings.env.push(r.frame.env_ms);
    active ||= !r.frame.done;
  }
  if (stepped) state.stepCount++;
  if (draw) drawAll();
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

// ---------------------------------------------------------------- walk it yourself
// A by-hand run (crate/web Run.by_hand) on the task on screen: the keys choose its actions,
// the simulator steps and scores it like any agent (its SR / SPL / SNA come with the STOP's
// frame), the panels show what it sees and hears, and its binaural sound loops at its pose.
const YOU = { key: 'you', label: 'You (keyboard)', kind: 'you', slot: YOU_SLOT };
const KEYS = {
  ArrowUp: 'MOVE_FORWARD', w: 'MOVE_FORWARD', W: 'MOVE_FORWARD',
  ArrowLeft: 'TURN_LEFT', a: 'TURN_LEFT', A: 'TURN_LEFT',
  ArrowRight: 'TURN_RIGHT', d: 'TURN_RIGHT', D: 'TURN_RIGHT',
  ' ': 'STOP',
};
const live = new LiveSound();
/** Your actions in the link, one letter each. */
const ACTION_LETTERS = { MOVE_FORWARD: 'F', TURN_LEFT: 'L', TURN_RIGHT: 'R', STOP: 'S' };
function youRun() { return state.runs.find((r) => r.agent.kind === 'you') || null; }
/** The sound you hear: the picked one, the episode's, or (a placed task plays none) the first. */
function walkSound() { return currentSound() || state.sounds.find((s) => s.loaded)?.name || null; }

function startWalk() {
  if (!state.task) throw new Error('pick or place an episode first');
  endWalk();
  const sound = walkSound();
  applyNoise(state.world);
  const run = wasm.Run.by_hand(state.world, state.task.index, sound || undefined);
  run.keep_history();
  const r = { agent: YOU, run, frame: JSON.parse(run.frame_json()), trajectory: run.trajectory(), slot: YOU_SLOT, sound, actions: '' };
  state.runs.push(r);
  state.walkRenders = 0;
  state.youSound = null;
  renderSelectedAgent();
  $('selected-agent').value = 'you';
  $('walk').textContent = '■ End walk';
  $('walk-result').textContent = 'walking: ↑/W forward, ←/A and →/D turn, space STOP';
  drawAll();
  renderYouSound();
}

function endWalk() {
  const r = youRun();
  live.stop();
  if (!r) return;
  r.run.free();
  state.runs = state.runs.filter((x) => x !== r);
  state.shown = null;
  $('walk').textContent = '🚶 Walk it yourself';
  $('walk-result').textContent = '';
  renderSelectedAgent();
}

function youAct(action) {
  const r = youRun();
  if (!r || r.frame.done) return;
  state.viewStep = null;
  r.frame = JSON.parse(r.run.act(action));
  r.actions += ACTION_LETTERS[action];
  r.trajectory = r.run.trajectory();
  drawAll();
  if (r.frame.done) {
    const m = r.frame.metrics;
    $('walk-result').textContent = `You: success ${fmt(m.success, 0)} · SPL ${fmt(m.spl)} · SNA ${fmt(m.sna)} · ${r.frame.step} actions (the simulator's metrics, as the agents are scored)`;
    live.stop();
    status('your walk ended; press ⟲ Run to see the agents on the same task beside your path');
  } else {
    renderYouSound();
  }
}

/** Renders the binaural sound at your pose (only the latest pose when keys come faster). */
function renderYouSound() {
  if (state.walkSoundPending) { state.walkSoundPending = 'again'; return; }
  state.walkSoundPending = true;
  setTimeout(guarded(async () => {
    try {
      const r = youRun();
      if (!r || r.frame.done || !r.sound || !$('walk-sound').checked) return;
      await prepareSounds([r.sound]);
      const both = state.world.binaural(state.task.index, r.sound, 0, r.frame.node, r.frame.quarter_turns, RATE);
      const n = both.length / 2;
      const channels = [both.slice(0, n), both.slice(n)];
      live.play(channels, RATE);
      const rms = channels.map((c) => Math.sqrt(c.reduce((a, v) => a + v * v, 0) / Math.max(1, c.length)));
      state.walkRenders = (state.walkRenders || 0) + 1;
      state.youSound = { name: r.sound, node: r.frame.node, quarter_turns: r.frame.quarter_turns, samples: n, rms, renders: state.walkRenders, context: live.ctx.state };
    } finally {
      const again = state.walkSoundPending === 'again';
      state.walkSoundPending = false;
      if (again) renderYouSound();
    }
  }), 0);
}

$('walk').onclick = guarded(async () => {
  // Off the button, so that space is STOP and not another click on it.
  $('walk').blur();
  if (youRun()) endWalk(); else startWalk();
});
$('walk-sound').onchange = () => { if ($('walk-sound').checked) renderYouSound(); else live.stop(); };
document.addEventListener('keydown', (e) => {
  const action = KEYS[e.key];
  if (!action || !youRun() || e.ctrlKey || e.metaKey || e.altKey) return;
  if (e.target.closest?.('input, select, textarea')) return;
  e.preventDefault();
  try { youAct(action); } catch (err) { showError(err?.message ?? err); }
});

// ---------------------------------------------------------------- shareable link (link.js)
/** What the link holds, read from the page. */
function currentView() {
  const t = state.task;
  const noise = noiseSetting();
  const placed = t && t.source === '(placed on the map)'
    ? { startNode: t.start_node, quarterTurns: Math.round(t.start_deg / 90) % 4, goalNode: t.goal_node, heightM: t.source_height_m }
    : null;
  return {
    family: $('family').value, split: $('split').value, scene: state.map?.name ?? $('scene').value,
    episode: t && !placed ? t.index : null, placed,
    sound: $('sound').value,
    agents: state.agents.filter((a) => a.checked).map((a) => a.key),
    seed: Math.max(0, Math.floor(Number($('seed').value) || 0)), greedy: $('greedy').checked,
    snr: noise.snr, depthNoise: noise.depth,
    tab: state.tab || 'single', step: state.stepCount || 0, at: state.viewStep,
    you: youRun()?.actions || '',
  };
}
function linkHash() { return writeLink(currentView()); }
/** Keeps the URL's hash on what is shown (at most every 300 ms: browsers throttle history calls). */
function updateLink() {
  if (document.body.dataset.ready !== '1' || state.linkTimer) return;
  state.linkTimer = setTimeout(() => {
    state.linkTimer = null;
    history.replaceState(null, '', state.sceneFromFile ? location.pathname + location.search : linkHash());
    state.lastHash = location.hash;
  }, 300);
}
// A link pasted into this tab's address bar (only the hash changes): show that view.
window.addEventListener('hashchange', () => { if (location.hash !== state.lastHash) location.reload(); });
/** The page's URL without the embed flag, with `hash`. */
function pageUrl(hash, { embed = false } = {}) {
  const u = new URL(location.href);
  u.hash = '';
  if (embed) u.searchParams.set('embed', '1'); else u.searchParams.delete('embed');
  return u.href.replace(/#$/, '') + hash;
}
$('copy-embed').onclick = guarded(async () => {
  if (state.sceneFromFile) throw new Error(`a scene loaded from a file (${state.sceneFromFile}) cannot be embedded: the link names scenes the page serves`);
  const src = pageUrl(linkHash(), { embed: true });
  const title = `sasavan: ${state.agents.filter((a) => a.checked).map((a) => a.label).join(' vs ')} on ${state.map?.name ?? 'a task'}`;
  const code = `<iframe src="${src.replace(/&/g, '&amp;').replace(/"/g, '&quot;')}" width="960" height="600" style="border:0" title="${title.replace(/&/g, '&amp;').replace(/"/g, '&quot;')}" allow="autoplay"></iframe>`;
  $('link-text').value = code;
  $('link-text').hidden = false;
  $('link-text').select();
  try { await navigator.clipboard.writeText(code); status('embed code copied'); } catch { status('embed code selected: copy it with Ctrl+C'); }
});
$('copy-link').onclick = guarded(async () => {
  if (state.sceneFromFile) throw new Error(`a scene loaded from a file (${state.sceneFromFile}) cannot be put in a link: the link names scenes the page serves`);
  const url = location.href.split('#')[0] + linkHash();
  $('link-text').value = url;
  $('link-text').hidden = false;
  $('link-text').select();
  try { await navigator.clipboard.writeText(url); status('link copied'); } catch { status('link selected: copy it with Ctrl+C'); }
});

// ---------------------------------------------------------------- export
/** Offers `blob` as a download named `name` (and keeps it for the tests). */
function download(blob, name) {
  state.lastExport = { name, blob };
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
const exportStem = () => `sasavan-${$('family').value}-${state.map?.name ?? 'scene'}-${state.task?.index ?? 'placed'}`;

$('export-json').onclick = guarded(async () => {
  const done = state.runs.filter((r) => r.frame.done);
  if (!done.length) throw new Error('no finished run to export: run the agents to their end first');
  const split = $('split').value;
  const sounds = split.endsWith('_unheard') ? 'unheard' : 'heard';
  const source = state.task?.source === '(placed on the map)' ? 'placed on the map' : datasetPath($('family').value, split);
  // One report per agent, each in the schema of `sasavan-train eval --out` (crate/web Run.report_json).
  const reports = done.map((r) => JSON.parse(r.run.report_json(r.agent.label, source, sounds, $('greedy').checked)));
  download(new Blob([JSON.stringify(reports, null, 2)], { type: 'application/json' }), `${exportStem()}-runs.json`);
  status(`exported ${reports.length} runs`);
});

$('export-png').onclick = guarded(async () => {
  const blob = await new Promise((res) => $('map').toBlob(res, 'image/png'));
  if (!blob) throw new Error('the map could not be encoded as PNG');
  download(blob, `${exportStem()}-map.png`);
});

/** The map and the four panels side by side on one canvas, redrawn every frame while recording. */
function compositeFrame(out) {
  const map = $('map');
  const panels = ['depth', 'spec-left', 'spec-right', 'compass', 'probs', 'geo-map', 'acoustic-map'].map((id) => $(id))
    .filter((c) => c && !c.closest('[hidden]'));
  const ctx = out.getContext('2d');
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.drawImage(map, 0, 0, map.width, map.height, 0, 0, out.height, out.height);
  const w = (out.width - out.height) / 2, h = out.height / Math.ceil(panels.length / 2);
  panels.forEach((c, i) => ctx.drawImage(c, out.height + (i % 2) * w, Math.floor(i / 2) * h, w, h));
}

$('record').onclick = guarded(async () => {
  if (state.recorder) { state.recorder.stop(); return; }
  if (typeof MediaRecorder === 'undefined') throw new Error('this browser has no MediaRecorder: recording is not possible here');
  const type = ['video/webm;codecs=vp9', 'video/webm;codecs=vp8', 'video/webm'].find((t) => MediaRecorder.isTypeSupported(t));
  if (!type) throw new Error('this browser cannot record WebM');
  const out = document.createElement('canvas');
  out.width = 1200; out.height = 600;
  compositeFrame(out);
  const stream = out.captureStream(30);
  const recorder = new MediaRecorder(stream, { mimeType: type });
  const chunks = [];
  recorder.ondataavailable = (e) => { if (e.data.size) chunks.push(e.data); };
  let frame = 0;
  const tick = () => { if (state.recorder === recorder) { compositeFrame(out); frame = requestAnimationFrame(tick); } };
  recorder.onstop = () => {
    cancelAnimationFrame(frame);
    state.recorder = null;
    $('record').textContent = '⏺ Record';
    download(new Blob(chunks, { type: 'video/webm' }), `${exportStem()}.webm`);
    status('recording saved');
  };
  state.recorder = recorder;
  recorder.start(250);
  tick();
  $('record').textContent = '⏹ Stop recording';
  status('recording: play the agents, then press ⏹ to save');
});

/** Restores the view a link holds (after the default start): agents, sound, task, runs, step, tab. */
async function applyLink(link) {
  if (link.agents) {
    for (const a of state.agents) a.checked = false;
    for (const key of link.agents) {
      const a = state.agents.find((x) => x.key === key);
      if (!a) { showError(`link: no agent "${key}" here (models from ${MODELS_INDEX})`); continue; }
      await ensurePolicy(a);
      a.checked = true;
    }
  }
  renderAgents();
  if (link.sound) {
    if (![...$('sound').options].some((o) => o.value === link.sound)) showError(`link: no sound "${link.sound}" here`);
    else { $('sound').value = link.sound; await prepareSounds([link.sound]); showSoundInfo(); }
  }
  if (link.placed) {
    const p = link.placed;
    await refreshEpisodes(state.world.place_episode(p.startNode, p.quarterTurns, p.goalNode, p.heightM));
  } else if (link.episode != null) {
    if (!state.episodes[link.episode]) throw new Error(`link: ${state.map.name} has no episode ${link.episode}`);
    $('episode').value = link.episode;
    await selectEpisode();
  } else {
    startRuns();
  }
  while (state.stepCount < link.step && stepRuns({ draw: false }));
  if (link.you) {
    startWalk();
    for (const c of link.you) {
      const action = Object.keys(ACTION_LETTERS).find((k) => ACTION_LETTERS[k] === c);
      if (action) youAct(action);
    }
  }
  if (link.at != null) state.viewStep = Math.min(link.at, lastStep());
  drawAll();
  if (link.tab) document.querySelector(`.tabs button[data-tab="${CSS.escape(link.tab)}"]`)?.click();
}

// ---------------------------------------------------------------- drawing
function selectedRun() {
  const v = $('selected-agent').value;
  if (v === 'you') return youRun() || state.runs[0];
  return state.runs.find((r) => r.slot === Number(v) && r.agent.kind !== 'you') || state.runs[0];
}

// ---------------------------------------------------------------- timeline
// state.viewStep: the step the timeline shows (null: the live end). Every run on screen keeps
// its history in wasm (Run.keep_history), so map, panels, table and 3D view show that step.
function lastStep() { return state.runs.reduce((m, r) => Math.max(m, r.frame.step), 0); }
/** The runs as the timeline shows them: {agent, slot, run, frame, trajectory, live}. */
function shownRuns() {
  const k = state.viewStep;
  return state.runs.map((r) => {
    if (k == null || k >= r.frame.step) return { ...r, live: true };
    return { ...r, frame: JSON.parse(r.run.frame_at(k)), trajectory: r.trajectory.slice(0, 2 * (k + 1)), marks: r.run.waypoint_marks(k), live: false };
  });
}
function showStep(k) {
  pause();
  const last = lastStep();
  state.viewStep = k >= last ? null : Math.max(0, k);
  drawAll();
}
$('timeline').oninput = () => showStep(Number($('timeline').value));
document.addEventListener('keydown', (e) => {
  if (e.key !== 'ArrowLeft' && e.key !== 'ArrowRight') return;
  if ((youRun() && !youRun().frame.done) || state.playing || !state.runs.length) return;
  if (e.target.closest?.('input, select, textarea') || e.ctrlKey || e.metaKey || e.altKey) return;
  e.preventDefault();
  const at = state.viewStep ?? lastStep();
  if (e.key === 'ArrowLeft') showStep(at - 1);
  else if (state.viewStep != null) showStep(at + 1);
  else { try { stepRuns(); } catch (err) { showError(err?.message ?? err); } }
});

function drawAll() {
  if (!state.map) return;
  updateLink();
  const runs = shownRuns();
  state.shown = runs;
  const last = lastStep();
  $('timeline').max = last;
  $('timeline').value = state.viewStep ?? last;
  $('timeline-label').textContent = state.viewStep == null ? `step ${last} (live)` : `step ${state.viewStep} of ${last}`;
  drawTask($('map'), state.map, state.task, runs);
  const c = taskColours();
  $('legend').innerHTML = `<span class="swatch" style="background:${c.start}"></span>start <span class="swatch" style="background:${c.goal}"></span>goal <span class="swatch" style="background:${c.shortestPath}"></span>shortest path ` +
    runs.map((r) => `<span class="swatch" style="background:${agentSlotColour(r.slot)}"></span>${r.agent.label} (dark → light = early → late)`).join(' ');
  const sel = selectedRun();
  const r = sel && runs.find((x) => x.run === sel.run);
  for (const id of ['depth', 'spec-left', 'spec-right', 'compass', 'probs']) if (!r) $(id).getContext('2d').clearRect(0, 0, 1e4, 1e4);
  const maps = Boolean(r?.run.has_maps());
  for (const el of document.querySelectorAll('.waypoint-panel')) el.hidden = !maps;
  $('probs-caption').textContent = !maps ? 'action probabilities · value' : r.frame.waypoint?.probs ? 'waypoint probabilities (9 × 9, ahead up) · value' : 'waypoint decision';
  if (!r) $('frame-info').textContent = 'no agent checked';
  if (r) {
    const k = r.frame.step;
    drawDepth($('depth'), r.live ? r.run.depth() : r.run.depth_at(k), r.run.depth_shape());
    drawSpectrograms($('spec-left'), $('spec-right'), r.live ? r.run.spectrogram() : r.run.spectrogram_at(k), r.run.spectrogram_shape());
    const pred = r.frame.location_predicted;
    const hasPred = pred && pred.some((v) => v !== 0);
    drawCompass($('compass'), r.frame.location_target, hasPred ? pred : null);
    if (maps) {
      // AV-WaN: the decision's waypoint distribution and the maps it was taken on.
      if (r.frame.waypoint?.probs) drawWaypointProbs($('probs'), r.frame.waypoint.probs, r.frame.waypoint.index, r.frame.value);
      else drawNote($('probs'), [`${r.frame.backbone === 'direction_follower' ? 'Direction Follower: the DoA' : 'the'} estimate`, '(blue in the compass) sets', `the waypoint: next ${r.frame.next_action ?? '—'}`]);
      const [g, a] = r.run.map_sides();
      const at = r.live ? undefined : k;
      drawMaps($('geo-map'), $('acoustic-map'), r.run.geometric_map(at), r.run.acoustic_map(at), g, a);
    } else {
      drawProbs($('probs'), r.frame.probs, r.frame.value, r.frame.next_action);
    }
    const decisions = r.frame.waypoint ? `, ${r.frame.waypoint.decisions} waypoint decisions` : '';
    $('frame-info').textContent = `step ${r.frame.step}${decisions}, ${r.frame.distance_to_goal_m.toFixed(1)} m to goal${r.frame.collision ? ', collided' : ''}${r.frame.done ? ' — done' : `, next ${r.frame.next_action}`}`;
  }
  renderRunTable(runs);
}

const fmt = (v, d = 2) => (v == null || Number.isNaN(v) ? '—' : Number(v).toFixed(d));

function renderRunTable(runs = state.shown ?? state.runs) {
  const t = $('run-table');
  if (!runs.length) { t.innerHTML = ''; return; }
  t.innerHTML = '<tr><th>agent</th><th>step</th><th>done</th><th>success</th><th>SPL</th><th>SoftSPL</th><th>SNA</th><th>DTG (m)</th><th>policy ms</th><th>env ms</th></tr>' +
    runs.map((r) => {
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
$('snr').onchange = guarded(async () => { if (state.task) startRuns(); updateLink(); });
$('depth-noise').onchange = guarded(async () => { if (state.task) startRuns(); updateLink(); });

// ---------------------------------------------------------------- tabs
for (const b of document.querySelectorAll('.tabs button')) {
  b.onclick = () => {
    for (const o of document.querySelectorAll('.tabs button')) o.classList.toggle('active', o === b);
    for (const t of document.querySelectorAll('.tab')) t.hidden = t.id !== `tab-${b.dataset.tab}`;
    state.tab = b.dataset.tab;
    updateLink();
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
    const w = new wasm.World(await fetchBytes(path), path, state.bank);
    w.load_episode_file(await episodeFile(datasetPath(family, split)));
    state.worlds.set(key, w);
  }
  return state.worlds.get(key);
}

$('batch-stop').onclick = () => { state.batchStop = true; };
$('heat-stop').onclick = () => { state.batchStop = true; };
$('batch-run').onclick = guarded(async () => {
  state.batchStop = false;
  const family = $('family').value;
  const n = Math.max(1, Number($('batch-n').value) || 1);
  const agents = state.agents.filter((a) => a.checked);
  const splits = ['test_heard', 'test_unheard'];
  // The first n episodes of each split file, grouped per scene.
  const jobs = [];
  for (const split of splits) {
    const scenes = JSON.parse((await episodeFile(datasetPath(family, split))).scenes_json());
    let left = n;
    for (const s of scenes) {
      if (left <= 0) break;
      const w = await worldFor(family, split, s.scene_id);
      const take = Math.min(left, s.episodes);
      const eps = JSON.parse(w.episodes_json());
      await prepareSounds(eps.slice(0, take).map(episodeSound));
      for (let i = 0; i < take; i++) jobs.push({ world: w, episode: i, sound: '', group: split });
      left -= take;
    }
  }
  // Running and averaging happen in crate/web (Evaluation); the page only shows progress.
  const t = performance.now();
  const evaluation = await evaluate(agents, jobs, (done, total, agent, job) => {
    $('batch-bar').style.width = `${(100 * done) / total}%`;
    const eta = ((performance.now() - t) / done) * (total - done) / 1000;
    $('batch-status').textContent = `${done} / ${total} episodes · ${agent.label} · ${job.group} · about ${eta.toFixed(0)} s left`;
  }, (ev) => renderBatch(ev, agents, splits));
  if (!evaluation) { status('batch evaluation stopped'); return; }
  $('batch-status').textContent = `${evaluation.episodes()} episodes in ${((performance.now() - t) / 1000).toFixed(1)} s`;
  renderBatch(evaluation, agents, splits);
  state.batchResults = JSON.parse(evaluation.summary_json());
  evaluation.free();
});

/**
 * Runs every agent on every job ({world, episode, sound, group}) through a wasm Evaluation and
 * returns it (the caller frees it), or null when stopped. The runs step in wasm, 25 steps a call
 * between yields to the page; `progress(done, total, agent, job)` after each episode and
 * `perAgent(evaluation)` after each agent.
 */
async function evaluate(agents, jobs, progress, perAgent = () => {}) {
  const evaluation = new wasm.Evaluation();
  const total = jobs.length * agents.length;
  let done = 0;
  for (const agent of agents) {
    for (const job of jobs) {
      if (state.batchStop) { perAgent(evaluation); evaluation.free(); return null; }
      const run = makeRun(agent, job.world, job.episode, job.sound);
      try {
        while (!run.done()) { run.run_to_end(25); await yieldToPage(); }
        const sound = wasm.run_sound(run);
        const heard = agent.policy && sound ? agent.policy.hears(sound) : undefined;
        evaluation.finish(run, agent.label, job.group, heard, 0);
      } finally {
        run.free();
      }
      progress(++done, total, agent, job);
    }
    perAgent(evaluation);
  }
  return evaluation;
}

/** The evaluation's summary as a map `agent|group` → cell. */
function summaryCells(evaluation) {
  return new Map(JSON.parse(evaluation.summary_json()).map((c) => [`${c.agent}|${c.group}`, c]));
}

function renderBatch(evaluation, agents, splits) {
  const cells = summaryCells(evaluation);
  // "heard" / "unheard" are the dataset's splits; the last column of each says how many of
  // those episodes' sounds are in that model's own training sounds (its card).
  let html = '<tr><th rowspan="2">method</th>' + splits.map((s) => `<th colspan="4">${s.replace('test_', '')}</th>`).join('') + '</tr><tr>' +
    splits.map(() => '<th>SR</th><th>SPL</th><th>SNA</th><th title="episodes whose sound is among the model card\'s training sounds">heard by model</th>').join('') + '</tr>';
  for (const a of agents) {
    html += `<tr><td>${a.label}</td>`;
    for (const s of splits) {
      const c = cells.get(`${a.label}|${s}`);
      const byModel = c?.heard_known ? `${c.heard}/${c.heard_known}` : '—';
      html += c ? `<td>${fmt(c.mean.success, 3)}</td><td>${fmt(c.mean.spl, 3)}</td><td>${fmt(c.mean.sna, 3)}</td><td>${byModel}</td>` : '<td></td><td></td><td></td><td></td>';
    }
    html += '</tr>';
  }
  $('batch-table').innerHTML = html;
}

// ---------------------------------------------------------------- across sounds: heat map
/** Heat-map colour of a score in [0, 1]: pale (0) to the accent blue (1). */
function heat(v) {
  const t = Math.max(0, Math.min(1, v));
  const lo = [247, 249, 252], hi = [31, 95, 168];
  return `rgb(${lo.map((c, i) => Math.round(c + (hi[i] - c) * t)).join(',')})`;
}
$('heat-run').onclick = guarded(async () => {
  if (!state.task) throw new Error('pick or place an episode first');
  state.batchStop = false;
  let sounds = pickedSounds();
  if (sounds.length < 2) { $('pick-mixed').onclick(); sounds = pickedSounds(); }
  await prepareSounds(sounds);
  const n = Math.max(1, Math.min(state.episodes.length, Number($('heat-n').value) || 1));
  const agents = state.agents.filter((a) => a.checked);
  // The first n episodes of the scene on screen, each with every picked sound.
  const jobs = sounds.flatMap((sound) => state.episodes.slice(0, n).map((e) => ({ world: state.world, episode: e.index, sound, group: sound })));
  const evaluation = await evaluate(agents, jobs, (done, total) => { $('heat-bar').style.width = `${(100 * done) / total}%`; });
  if (!evaluation) { status('aggregate stopped'); return; }
  renderHeat(evaluation, agents, sounds, n);
  state.heat = JSON.parse(evaluation.summary_json());
  evaluation.free();
  status(`aggregate: ${agents.length} agents × ${sounds.length} sounds × ${n} episodes`);
});

function renderHeat(evaluation, agents, sounds, n) {
  const cells = summaryCells(evaluation);
  const mark = (c) => (!c?.heard_known ? ['unknown', '?', 'no model card says'] : c.heard === c.heard_known ? ['heard', '✓', 'heard in training'] : c.heard === 0 ? ['unheard', '✗', 'not heard in training'] : ['mixed', '±', 'heard in some episodes']);
  let html = `<caption class="small">SR and SPL over ${n} episode${n === 1 ? '' : 's'} of ${esc(state.map.name)} per agent and sound; ✓ heard / ✗ unheard in that model's training (its card), ? no card. Darker = higher.</caption>`;
  html += '<tr><th>agent</th>' + sounds.map((s) => `<th>${esc(s)}</th>`).join('') + '</tr>';
  for (const a of agents) {
    html += `<tr><td><span class="swatch" style="background:${agentSlotColour(a.slot)}"></span>${esc(a.label)}</td>`;
    for (const s of sounds) {
      const c = cells.get(`${a.label}|${s}`);
      const [cls, sym, word] = mark(c);
      const sr = c?.mean.success ?? 0, spl = c?.mean.spl ?? 0;
      html += `<td class="heat" data-agent="${esc(a.label)}" data-sound="${esc(s)}" data-heard="${cls}" data-sr="${sr}" data-spl="${spl}" title="${esc(a.label)} · ${esc(s)}: ${word}, ${c?.episodes ?? 0} episodes">` +
        `<span class="tag ${cls}">${sym}</span><div class="heat-pair"><span style="background:${heat(sr)};color:${sr > 0.55 ? '#fff' : 'inherit'}">SR ${fmt(sr)}</span>` +
        `<span style="background:${heat(spl)};color:${spl > 0.55 ? '#fff' : 'inherit'}">SPL ${fmt(spl)}</span></div></td>`;
    }
    html += '</tr>';
  }
  $('heat-table').innerHTML = html;
}

// ---------------------------------------------------------------- speed
/** Until the first frame: when each phase of the cold start ended (ms since navigation). */
function mark(phase) {
  if (state.timings.firstFrameMs === null) state.timings.marks.push([phase, Math.round(performance.now())]);
}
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
    cold_start_phases_ms: state.timings.marks,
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
  mark('page script started');
  status('loading the simulator (wasm)…');
  await init();
  state.timings.wasmInitMs = performance.now() - t0;
  mark('wasm instantiated');
  $('version').textContent = wasm.version();
  useStyle(JSON.parse(wasm.style_json())); // the figures' trajectory colours
  useMarks(wasm, () => state.sounds);
  state.bank = new wasm.Sounds(); // the page's sound library and real pack, handed to every World
  state.sounds = JSON.parse(state.bank.sounds_json());
  fillSounds();
  mark('sound library');
  // The real pack's index (small); its clips come when a sound is first used.
  const packLoading = loadPack(state.bank).catch((e) => ({ available: false, note: `the real sound pack is unusable: ${e?.message ?? e}`, error: true }));
  // Policies and the default task load side by side: the map (scene, start, goal, shortest
  // path) is the first frame; the agents join it when their files have arrived.
  status('loading scenes and policies…');
  // A shared link (link.js) picks the family, split, scene and sampling before anything loads.
  let link = null;
  try { link = readLink(location.hash); } catch (e) { showError(e?.message ?? e); }
  if (link?.family && [...$('family').options].some((o) => o.value === link.family)) $('family').value = link.family;
  if (link?.split && [...$('split').options].some((o) => o.value === link.split)) $('split').value = link.split;
  if (link?.seed != null) $('seed').value = link.seed;
  if (link) $('greedy').checked = link.greedy;
  if (link?.snr != null) {
    if ([...$('snr').options].some((o) => o.value === String(link.snr))) $('snr').value = String(link.snr);
    else showError(`link: snr=${link.snr} is not one of the page's audio noise levels (50, 40, 30, 20 dB)`);
  }
  if (link) $('depth-noise').checked = link.depthNoise;
  const policiesLoading = loadModelsIndex($('family').value);
  const builtins = [
    { key: 'shortest-path', label: 'Oracle (shortest path)', kind: 'builtin', checked: false },
    { key: 'random', label: 'Random', kind: 'builtin', checked: false },
  ];
  state.agents = [...builtins];
  renderAgents();
  // The pack's index first (one small file): episodes may name its sounds.
  state.pack = await packLoading;
  mark('pack index');
  if (state.pack.error) showError(state.pack.note);
  $('pack-note').textContent = state.pack.note;
  if (state.pack.available) { state.sounds = JSON.parse(state.bank.sounds_json()); fillSounds(); }
  await loadDataset(link?.scene); // draws the first frame
  const policies = await policiesLoading;
  state.timings.policiesLoadedMs = performance.now();
  builtins[0].checked = !policies.some((a) => a.checked);
  state.agents = [...policies, ...builtins];
  if (link) {
    await applyLink(link);
  } else {
    renderAgents();
    startRuns();
  }
  state.timings.agentsReadyMs = performance.now();
  const loaded = policies.filter((a) => a.policy).length;
  status(`ready: ${loaded} of ${policies.length} polic${policies.length === 1 ? 'y' : 'ies'} from ${MODELS_INDEX} loaded (the ${$('family').value} ones), ${state.sounds.length} sounds${state.pack.available ? ` (${state.pack.count} from the real pack)` : ''}`);
  document.body.dataset.ready = '1';
  updateLink();
  if (EMBED) startEmbed(link);
}

/** Embed mode: the link's comparison, played to its end (or its across-sounds grid run). */
function startEmbed(link) {
  $('embed-open').href = pageUrl(location.hash);
  $('speed').value = 24; // a visitor of a demo page watches the whole run, not 60 s of it
  if (!link) status('embed mode shows a shared link: open the full viewer, set up a comparison and use "Copy embed code"');
  if (state.tab === 'across') { $('across-run').click(); return; }
  if (link?.step || link?.at != null) return; // the link shows a chosen step
  play();
}
main().catch((e) => { showError(e?.message ?? e); status('failed to start'); });
