// The shareable link: what is on screen, written into the URL's hash, so that opening the URL
// restores the same task, sound, agents, seed, tab and step, hence the same trajectories (every
// run is deterministic given these). Only the hash is used: `?models=` and `?gfx=` stay query
// options of the page.
//
//   #family=apartment&split=test_heard&scene=apartment-test-02&ep=3&sound=…&agents=k1,k2
//    &seed=1&greedy=0&snr=30&dnoise=1&tab=single&step=12&at=5&you=LFFRS
//
// `step` is how far the runs went; `at`, when the timeline is scrubbed back, the step shown.
// A placed task is `start=<node>.<quarter turns>&goal=<node>&height=<m>` instead of `ep`; `you`
// is your walk, one letter an action (F forward, L / R turn, S stop). `snr` (audio noise in dB) and
// `dnoise=1` (depth noise) are the sensor noise every agent observes; absent means none.

/** The hash for `view`: {family, split, scene, episode | placed: {startNode, quarterTurns,
 * goalNode, heightM}, sound, agents: [key], seed, greedy, snr, depthNoise, tab, step, at, you}. */
export function writeLink(view) {
  const p = new URLSearchParams();
  p.set('family', view.family);
  p.set('split', view.split);
  p.set('scene', view.scene);
  if (view.placed) {
    p.set('start', `${view.placed.startNode}.${view.placed.quarterTurns}`);
    p.set('goal', String(view.placed.goalNode));
    p.set('height', String(view.placed.heightM));
  } else if (view.episode != null) {
    p.set('ep', String(view.episode));
  }
  if (view.sound) p.set('sound', view.sound);
  p.set('agents', view.agents.join(','));
  p.set('seed', String(view.seed));
  p.set('greedy', view.greedy ? '1' : '0');
  if (view.snr != null) p.set('snr', String(view.snr));
  if (view.depthNoise) p.set('dnoise', '1');
  p.set('tab', view.tab);
  p.set('step', String(view.step));
  if (view.at != null) p.set('at', String(view.at));
  if (view.you) p.set('you', view.you);
  return `#${p.toString()}`;
}

/** The view a hash holds (fields missing from it are `undefined`), or null for no link. */
export function readLink(hash) {
  const text = (hash || '').replace(/^#/, '');
  if (!text) return null;
  const p = new URLSearchParams(text);
  if (!p.has('scene')) return null;
  const int = (k) => (p.has(k) && /^\d+$/.test(p.get(k)) ? Number(p.get(k)) : undefined);
  let placed;
  if (p.has('start') && p.has('goal')) {
    const [node, qt] = p.get('start').split('.').map(Number);
    placed = { startNode: node, quarterTurns: qt || 0, goalNode: Number(p.get('goal')), heightM: Number(p.get('height') ?? 1.2) };
    if (![placed.startNode, placed.goalNode, placed.heightM].every(Number.isFinite)) throw new Error(`link: start=${p.get('start')} goal=${p.get('goal')} is not a placed task`);
  }
  return {
    family: p.get('family') ?? undefined,
    split: p.get('split') ?? undefined,
    scene: p.get('scene'),
    episode: placed ? undefined : int('ep'),
    placed,
    sound: p.get('sound') ?? '',
    agents: p.has('agents') ? p.get('agents').split(',').filter(Boolean) : undefined,
    seed: int('seed'),
    greedy: p.get('greedy') === '1',
    snr: int('snr'),
    depthNoise: p.get('dnoise') === '1',
    tab: p.get('tab') ?? undefined,
    step: int('step') ?? 0,
    at: int('at'),
    you: /^[FLRS]*$/.test(p.get('you') ?? '') ? (p.get('you') ?? '') : '',
  };
}
