// Sounds for the page: the embedded bank and the real recorded pack, with heard / unheard marks
// per model. The pack (served by `cargo xtask demo` at sounds/ once `sasavan sounds fetch` has
// run) is listed from sounds/pack.json at start; a pack sound's WAV clips are fetched only when
// it is first played or run, decoded in wasm (the simulator's decoder) and added to the
// library (crate/web/src/pack.rs). A sound is "heard" by a model when its card's training
// sounds (`sound_split.train`, the classifier's classes) name it; nothing here assumes how
// many classes a model has or which bank they come from.

export const PACK_BASE = 'sounds/';

/** Reads sounds/pack.json into `bank` (the page's wasm Sounds). Returns {available, count,
 * note, incomplete}. */
export async function loadPack(bank) {
  let res;
  try {
    res = await fetch(`${PACK_BASE}pack.json`);
  } catch (e) {
    return { available: false, note: `the real sound pack could not be fetched (${e.message}); the embedded bank is used` };
  }
  if (res.status === 404) {
    return {
      available: false,
      note: 'The real sound pack is not served here (fetch it with `cargo run --release -p sasavan-cli -- sounds fetch`, then restart `cargo xtask demo`); the embedded bank is used.',
    };
  }
  if (!res.ok) return { available: false, note: `sounds/pack.json: HTTP ${res.status}; the embedded bank is used` };
  // A malformed index throws here with the file and field; the caller shows it.
  const index = JSON.parse(bank.load_pack_index(new Uint8Array(await res.arrayBuffer()), `${PACK_BASE}pack.json`));
  return {
    available: true,
    count: index.categories.length,
    incomplete: index.incomplete,
    note: `Real sound pack: ${index.categories.length} recorded categories (real/…)${index.incomplete ? ', incomplete fetch' : ''}.`,
  };
}

const loading = new Map(); // name -> promise

/** Makes sure every `real/…` name in `names` is in `bank`'s library, fetching its clips at
 * the stored rate closest to `envRateHz`. Resolves to true when something new was loaded. */
export async function ensureSounds(bank, sounds, names, envRateHz) {
  const wanted = [...new Set(names.filter(Boolean))]
    .map((n) => sounds.find((s) => s.name === n))
    .filter((s) => s && s.origin === 'real' && !s.loaded);
  if (!wanted.length) return false;
  await Promise.all(wanted.map((s) => {
    if (!loading.has(s.name)) {
      const p = loadOne(bank, s, envRateHz);
      p.catch(() => loading.delete(s.name));
      loading.set(s.name, p);
    }
    return loading.get(s.name);
  }));
  return true;
}

async function loadOne(bank, sound, envRateHz) {
  const bare = sound.name.replace(/^real\//, '');
  const rate = bank.pack_clip_rate(envRateHz);
  const folder = `${PACK_BASE}clips/${rate}/${encodeURIComponent(bare)}`;
  const files = await Promise.all(Array.from({ length: sound.variants }, async (_, v) => {
    const url = `${folder}/${String(v).padStart(2, '0')}.wav`;
    const res = await fetch(url);
    if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
    return new Uint8Array(await res.arrayBuffer());
  }));
  const all = new Uint8Array(files.reduce((n, f) => n + f.length, 0));
  let at = 0;
  for (const f of files) { all.set(f, at); at += f.length; }
  bank.add_pack_sound(sound.name, all, new Uint32Array(files.map((f) => f.length)), rate, folder);
}

// The verdicts and classes come from crate/web (SoundMarks: the same rule as
// WebPolicy.hears), computed once for every sound whenever the checked policies change.
let marksWasm = null;
let soundList = () => [];
const marksCache = { key: null, list: null, agents: [], bySound: new Map() };

/** Gives the marks the wasm module and the page's sound list (a function returning it; the
 * page replaces the array whenever the sounds change). */
export function useMarks(wasm, sounds) {
  marksWasm = wasm;
  soundList = sounds;
  marksCache.key = null;
}

function marksFor(agents) {
  const models = agents.filter((a) => a.kind === 'policy' && a.checked);
  const list = soundList();
  const key = models.map((a) => `${a.key}:${a.info?.train_sounds?.length ?? 0}`).join('|');
  if ((key !== marksCache.key || list !== marksCache.list) && marksWasm) {
    const marks = new marksWasm.SoundMarks();
    for (const a of models) marks.add_model(a.label, a.info?.train_sounds ?? []);
    marksCache.bySound = new Map(Object.entries(JSON.parse(marks.marks_json(list.map((s) => s.name)))));
    marks.free();
    Object.assign(marksCache, { key, list, agents: models });
  }
  return marksCache;
}

/** The checked policy agents' verdicts on sound `name`: [{agent, heard}] (heard null: the card lists
 * no training sounds). */
export function heardBy(agents, name) {
  const m = marksFor(agents);
  const verdicts = m.bySound.get(name)?.heard;
  return m.agents.map((agent, i) => ({ agent, heard: verdicts?.[i] ?? null }));
}

/** 'heard' | 'unheard' | 'mixed' | 'unknown' over the policy agents (unknown: no model cards). */
export function heardClass(agents, sound) {
  return marksFor(agents).bySound.get(sound.name)?.class ?? 'unknown';
}

/** Short text for a sound's marks, e.g. "heard" or "AV-Nav: heard · SA²: unheard". */
export function heardText(agents, sound) {
  const v = heardBy(agents, sound.name);
  const known = v.filter((x) => x.heard !== null);
  if (!known.length) return `${sound.split} split, no model card`;
  const c = heardClass(agents, sound);
  if (c !== 'mixed') return c === 'heard' ? 'heard by every model' : 'unheard by every model';
  return known.map((x) => `${x.agent.label}: ${x.heard ? 'heard' : 'unheard'}`).join(' · ');
}

/** HTML tags, one per policy agent: "✓ label" (heard) or "✗ label" (unheard). */
export function heardTags(agents, sound) {
  const esc = (t) => String(t).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' }[c]));
  return heardBy(agents, sound.name).map(({ agent, heard }) => {
    const cls = heard === null ? 'unknown' : heard ? 'heard' : 'unheard';
    const word = heard === null ? 'no model card' : heard ? 'heard in training' : 'not heard in training';
    return `<span class="tag ${cls}" data-model="${esc(agent.label)}" title="${esc(agent.label)}: ${word}">${heard === null ? '?' : heard ? '✓' : '✗'} ${esc(shortLabel(agent.label))}</span>`;
  }).join('');
}

function shortLabel(label) { return label.replace(/\s*\(.*\)\s*$/, ''); }
