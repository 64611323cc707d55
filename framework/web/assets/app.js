// The pages of `ilbert serve` (docs/web.md): plain JavaScript, no libraries.
// State comes from /api/state once and then from the event stream; ticks
// are drawn at most once per animation frame (older ones are dropped).
'use strict';

const S = {
  pipeline: null, model: null, demos: [], run: null, question: null,
  tick: null, tickDirty: false, history: [], recording: null, take: null,
  extraSequence: [], page: 'demonstrate', answering: false, questionSeq: 0,
  online: false, synced: false, everLost: false,
};
// Figures the browser test reads (docs/web.md).
window.ilbertMetrics = { questionLatencyMs: [], ticksReceived: 0, framesDrawn: 0, tickLagMs: [], answers: [] };

const $ = (id) => document.getElementById(id);
function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === 'class') e.className = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}
const fmt = (v) => (v === null || v === undefined ? '—' : Math.abs(v) >= 100 ? v.toFixed(0) : v.toFixed(3));
const rangeText = (r) => (r ? `[${fmt(+r[0])}, ${fmt(+r[1])}]` : '');

// Words for people (framework/web/words.cpp makes them; docs/web.md): an
// action's label and a feature's description, values in the unit a person
// reads with at most three significant digits.
function actionLabel(name) {
  const a = S.pipeline && S.pipeline.actions.find((x) => x.name === name);
  return a && a.label ? a.label : name;
}
function featureWords(name) {
  return (S.pipeline && (S.pipeline.features || []).find((f) => f.name === name)) || { says: name, unit: '', scale: 1 };
}
function shortNumber(v) {
  if (typeof v !== 'number' || !isFinite(v)) return '?';
  const a = Math.abs(v);
  let t = a >= 1000 ? String(Math.round(v / 10 ** (Math.floor(Math.log10(a)) - 2)) * 10 ** (Math.floor(Math.log10(a)) - 2))
    : a >= 99.95 ? v.toFixed(0) : v.toFixed(1);
  if (t.endsWith('.0')) t = t.slice(0, -2);
  return t === '-0' ? '0' : t;
}
function valueWords(name, v) {
  const f = featureWords(name);
  if (typeof v !== 'number' || !isFinite(v)) return 'unknown';
  if (f.truth) return v >= 0.5 ? 'yes' : 'no';
  return shortNumber(v * f.scale) + (f.unit ? ' ' + f.unit : '');
}
/// A "details" button: what it shows (identifiers, raw ranges) is one
/// click away and out of the words a person reads first.
function detailsToggle(content, label = 'details') {
  const box = el('div', { class: 'details-box small', hidden: true }, content);
  const b = el('button', { type: 'button', class: 'details', 'aria-expanded': 'false',
    onclick: () => { box.hidden = !box.hidden; b.setAttribute('aria-expanded', String(!box.hidden)); } }, label);
  return [b, box];
}
/// The learned range as a small picture: the range (blue), the value now (black).
function rangePicture(f) {
  const nums = [f.v, f.lo, f.hi].filter((x) => typeof x === 'number' && isFinite(x));
  if (!nums.length) return null;
  let lo = Math.min(...nums), hi = Math.max(...nums);
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const pad = (hi - lo) * 0.1; lo -= pad; hi += pad;
  const P = (x) => `${(100 * (x - lo)) / (hi - lo)}%`;
  const bar = el('div', { class: 'range-picture', role: 'img', 'aria-label': `now ${f.value}, in your demonstrations ${f.range}` });
  if (typeof f.lo === 'number' && typeof f.hi === 'number') {
    const r = el('div', { class: 'r' });
    r.style.left = P(f.lo); r.style.width = `${(100 * (f.hi - f.lo)) / (hi - lo)}%`;
    bar.append(r);
  }
  if (typeof f.v === 'number') { const m = el('div', { class: 'v' }); m.style.left = P(f.v); bar.append(m); }
  return el('div', { class: 'failing-row' }, el('span', {}, `${f.says}: now ${f.value}`), bar,
    el('span', { class: 'muted' }, `in your demonstrations ${f.range}`));
}

function showMessage(text) {
  const m = $('message');
  m.textContent = text || '';
  m.hidden = !text;
}

// The server's token, in the page it served: every change carries it in a
// header, which a page of another site cannot send (docs/web.md, Security).
let TOKEN = (document.querySelector('meta[name="ilbert-token"]') || {}).content || '';

// A restarted server made a new token: the page it serves now carries it.
async function refreshToken() {
  const res = await fetch('/', { cache: 'no-store' });
  const m = /<meta name="ilbert-token" content="([^"]*)"/.exec(await res.text());
  if (m) TOKEN = m[1];
}

async function api(path, body) {
  const opts = body === undefined ? {} : {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', 'X-Ilbert-Token': TOKEN },
    body: JSON.stringify(body),
  };
  let res;
  try {
    res = await fetch(path, opts);
  } catch (e) {
    throw new Error('The robot’s server cannot be reached; try again when the page says “live”.');
  }
  let data = null;
  try { data = await res.json(); } catch (e) { data = null; }
  if (!res.ok) {
    const err = new Error((data && data.error) || `${res.status}`);
    err.status = res.status;
    throw err;
  }
  return data;
}

async function act(fn) {
  try {
    showMessage('');
    return await fn();
  } catch (e) {
    showMessage(e.message);
    return null;
  }
}

// ---------------------------------------------------------------- pages

function showPage(name) {
  S.page = name;
  for (const p of ['demonstrate', 'run', 'dialogue', 'history']) {
    $('page-' + p).hidden = p !== name;
    const b = $('nav-' + p);
    if (p === name) b.setAttribute('aria-current', 'page'); else b.removeAttribute('aria-current');
  }
  if (location.hash !== '#' + name) history.replaceState(null, '', '#' + name);
  if (name === 'history') loadHistory();
  if (name === 'run') S.tickDirty = true;
}

const PALETTE = ['#4e79a7', '#f28e2b', '#59a14f', '#e15759', '#76b7b2', '#edc948', '#b07aa1', '#ff9da7', '#9c755f', '#bab0ac'];
function actionColor(name) {
  const i = S.pipeline ? S.pipeline.actions.findIndex((a) => a.name === name) : -1;
  return i < 0 ? '#999' : PALETTE[i % PALETTE.length];
}

// ---------------------------------------------------------------- Demonstrate

function renderDemos() {
  const list = $('demo-list');
  list.replaceChildren();
  for (const d of S.demos) {
    const tl = el('div', { class: 'timeline', role: 'img', 'aria-label': `segmentation of ${d.id}` });
    for (const s of d.segments || []) {
      const w = (100 * (s.last - s.first + 1)) / Math.max(1, d.frames);
      const span = el('span', { title: `${actionLabel(s.action)}: frames ${s.first}–${s.last}` });
      span.style.width = w + '%';
      span.style.background = actionColor(s.action);
      tl.append(span);
    }
    const src = !d.source ? '' : d.source.recording ? d.source.recording
      : d.source.camera ? `from the camera, ${(+d.source.seconds).toFixed(1)} s` : `${d.source.profile || 'default'} #${d.source.seed}`;
    list.append(el('li', { 'data-demo': d.id }, el('div', { class: 'demo-row' },
      el('span', { class: 'name' }, `${d.id} `, el('span', { class: 'muted small' }, d.error ? d.error : `${src}${d.frames ? `, ${d.frames} frames` : ''}`)),
      tl,
      el('button', { type: 'button', class: 'remove', onclick: () => act(() => api('/api/demos/remove', { id: d.id })) }, 'Remove'))));
  }
  if (!S.demos.length) list.append(el('li', { class: 'muted' }, 'None yet: press Start, then Stop.'));
  const legend = $('legend');
  legend.replaceChildren();
  for (const a of S.pipeline.actions) {
    const i = el('i');
    i.style.background = actionColor(a.name);
    legend.append(el('span', {}, i, actionLabel(a.name)));
  }
}

function extraQuestion() {
  return S.question && S.question.kind === 'demonstrate' ? S.question : null;
}

function renderDemonstrateControls() {
  const q = extraQuestion();
  const running = S.run && S.run.running;
  $('extra-request').hidden = !q;
  $('extra-decline').hidden = !q;
  if (q) {
    $('extra-text').textContent = q.words ? `${q.words.text} ${q.words.ask}` : q.text;
    const chips = $('extra-actions');
    if (chips.dataset.q !== String(q.id)) {
      chips.dataset.q = String(q.id);
      // The action the person chose and the robot has not learned starts it.
      S.extraSequence = q.words && q.words.start ? [q.words.start] : [];
      chips.replaceChildren(...q.options.map((o) => el('button', {
        type: 'button', title: o.info, 'data-action': o.name,
        onclick: () => { S.extraSequence.push(o.name); renderDemonstrateControls(); },
      }, actionLabel(o.name))));
      const keep = $('extra-keep');
      keep.replaceChildren(el('legend', {}, 'Leave these where they are between demonstrations'),
        ...S.pipeline.entities.map((e) => el('label', {}, el('input', { type: 'checkbox', value: e, 'data-entity': e }), ' ' + e.replace(/[_.]/g, ' '))));
    }
    $('extra-sequence').textContent = S.extraSequence.length ? S.extraSequence.map(actionLabel).join(' → ') : '(none)';
  }
  const recording = S.recording !== null && S.recording !== undefined;
  $('demo-start').disabled = recording || (running && !q);
  $('demo-stop').disabled = !recording || (q && !S.extraSequence.length);
  if (!S.take) $('demo-status').textContent = recording ? 'Recording… press Stop when done.' : '';
  $('learn').disabled = !!running || !S.demos.length;
  renderReachable();
}

async function demoStart() {
  const profile = $('profile').value.trim();
  if (extraQuestion()) {  // the run is waiting: recorded when Stop answers it
    S.recording = profile;
    renderDemonstrateControls();
    return;
  }
  const r = await act(() => api('/api/demos/start', { profile }));
  if (r) { S.recording = r.recording; followTake(r.take); renderDemonstrateControls(); }
}

async function demoStop() {
  const q = extraQuestion();
  if (q) {
    const keep = [...document.querySelectorAll('#extra-keep input:checked')].map((i) => i.value);
    $('demo-status').textContent = 'Recording the demonstrations…';
    await sendAnswer(q, { show: S.extraSequence, keep, profile: S.recording || '' });
    S.recording = null;
    renderDemonstrateControls();
    return;
  }
  const live = !!S.take;
  followTake(null);
  $('demo-status').textContent = live ? 'Saving the take and finding the actions in it…' : 'Recording…';
  const r = await act(() => api('/api/demos/stop', {}));
  S.recording = null;
  $('demo-status').textContent = '';
  renderDemonstrateControls();
  if (r) await loadDemos();
}

// A take from the camera (a demo source that films): between Start and Stop
// the page asks for the take's state and its latest frame a few times a
// second. `take` is the server's (null: none).
const TAKE_POLL_MS = 250;
let takeTimer = null;
function followTake(take) {
  S.take = take || null;
  clearTimeout(takeTimer);
  takeTimer = null;
  $('demo-live').hidden = !S.take;
  if (!S.take) { $('demo-preview').removeAttribute('src'); return; }
  renderTake();
  takeTimer = setTimeout(pollTake, TAKE_POLL_MS);
}

async function pollTake() {
  takeTimer = null;
  let t;
  try { t = await api('/api/demos/take'); } catch (e) { t = S.take; }  // offline: the page says so
  if (!S.take) return;  // Stop was pressed meanwhile
  if (!t) { followTake(null); S.recording = null; renderDemonstrateControls(); return; }
  S.take = t;
  renderTake();
  takeTimer = setTimeout(pollTake, TAKE_POLL_MS);
}

function renderTake() {
  const t = S.take;
  const img = $('demo-preview');
  // A new frame only: the same address would be fetched again for nothing.
  if (t.frames > 0 && img.dataset.frames !== String(t.frames)) {
    img.dataset.frames = String(t.frames);
    img.src = `/api/demos/preview?frame=${t.frames}`;
  }
  const time = `${t.seconds.toFixed(1)} s (${t.frames} frames)`;
  $('demo-status').textContent = t.error ? `The camera failed: ${t.error}. Press Stop and record again.`
    : t.ended ? `The camera’s video ended after ${time}: press Stop to keep the take.`
      : t.frames ? `Recording from the camera: ${time}. Press Stop when done.` : 'Waiting for the camera’s first frame…';
  window.ilbertMetrics.takeFrames = t.frames;
}

async function loadRecordings() {
  const list = await act(() => api('/api/recordings'));
  if (!list) return;
  $('pick').hidden = !list.length;
  $('recording').replaceChildren(...list.map((r) => el('option', { value: r }, r)));
}

async function loadDemos() {
  const d = await act(() => api('/api/demos'));
  if (d) { S.demos = d; renderDemos(); renderDemonstrateControls(); }
}

// ---------------------------------------------------------------- Run

let treeNodes = new Map();  // node id -> li
let drawnRunning = -1, drawnFailed = -1;

function nodeLabel(n) {
  if (n.kind === 'Action') return `▶ ${n.action}`;
  if (n.kind === 'RangeCondition') return `${n.role === 'pre' ? 'pre' : n.role === 'post' ? 'post' : n.role} ${n.feature} ∈ ${rangeText(n.range)}`;
  const sym = { Sequence: '→', ReactiveSequence: '⇉', Fallback: '?', ReactiveFallback: '⁇', Inverter: '¬', RequestFeatures: '◎' }[n.kind] || '';
  return `${sym} ${n.kind}${n.name ? ' ' + n.name : ''}`;
}

function renderTree() {
  const ul = $('tree');
  ul.replaceChildren();
  treeNodes = new Map();
  drawnRunning = drawnFailed = -1;
  if (!S.model) { ul.append(el('li', { class: 'muted' }, 'No model yet: record demonstrations and press Learn.')); renderRunStatus(); return; }
  $('revision').textContent = `revision ${S.model.revision}`;
  const byId = new Map(S.model.tree.nodes.map((n) => [n.id, n]));
  const build = (id) => {
    const n = byId.get(id);
    const kind = n.kind === 'Action' ? 'k-action' : n.kind === 'RangeCondition' ? 'k-cond' : 'k-control';
    const li = el('li', { class: kind, 'data-node': id }, el('span', {}, nodeLabel(n)));
    treeNodes.set(id, li);
    if (n.children.length) li.append(el('ul', {}, ...n.children.map(build)));
    return li;
  };
  ul.append(build(S.model.tree.root));
  S.tickDirty = true;
  renderRunStatus();
}

function mark(id, cls, prev) {
  if (prev === id) return id;
  if (prev >= 0 && treeNodes.has(prev)) treeNodes.get(prev).classList.remove(cls);
  if (id >= 0 && treeNodes.has(id)) treeNodes.get(id).classList.add(cls);
  return id;
}

/// The tree follows the robot: the panel scrolls so that the failing (or
/// else the running) node's box lies inside its visible area, a third of
/// the way down, when it is not there already.
function follow(id) {
  const li = treeNodes.get(id);
  if (!li) return;
  const box = li.firstChild, panel = $('tree').closest('.tree-panel');
  const r = box.getBoundingClientRect(), p = panel.getBoundingClientRect();
  if (r.top < p.top || r.bottom > p.bottom) panel.scrollTop += r.top - p.top - p.height / 3;
  if (r.left < p.left || r.right > p.right) panel.scrollLeft += r.left - p.left - 16;
}

// ---------------------------------------------------------------- scene picture

// The simulator's state as a camera sees it (GET /api/scene.png: rendered by
// the server, entities labelled), on the Run page and beside the question.
// One request at a time per picture, the next only once the last has loaded
// and the state has moved on, at most five a second: the server renders each
// state once, and a page that is behind skips states rather than queue them.
const scenePictures = {};
let sceneRequests = 0;
function refreshScenePicture() {
  if (!S.synced) return;  // the state first: a picture never delays it
  const ids = S.page === 'run' ? ['scene-picture', 'scene-side'] : S.page === 'dialogue' && S.question ? ['question-picture', 'question-side'] : [];
  for (const id of ids) refreshPicture(id, id.endsWith('-side') ? 'side' : 'overview');
}
function refreshPicture(id, view) {
  const p = scenePictures[id] || (scenePictures[id] = { loading: false, shown: null, next: 0 });
  const t = S.tick;
  const want = t ? `${t.ms}:${t.tick}` : 'start';  // a reset's tick 0 is another state
  const now = performance.now();
  if (p.loading || p.shown === want || now < p.next) return;
  p.loading = true;
  p.next = now + 200;
  const img = $(id);
  img.onload = () => { p.loading = false; p.shown = want; img.dataset.tick = t ? t.tick : 0; };
  img.onerror = () => { p.loading = false; p.next = performance.now() + 2000; };  // offline: try again later
  img.src = `/api/scene.png?view=${view}&tick=${t ? t.tick : 0}&n=${++sceneRequests}`;
}

/// "What the robot sees", in words; the simulator's facts one click away.
function renderFacts(box, scene) {
  if (!box) return;
  const sees = scene && (scene.sees || []);
  if (!sees || !sees.length) { box.replaceChildren(); return; }
  box.replaceChildren(el('span', { class: 'sees' }, 'What the robot sees: ' + sees.join('; ') + '.'), ' ',
    ...detailsToggle(el('code', {}, (scene.facts || []).join(', '))));
}

function currentActionName(t) {
  if (!S.model || !t) return null;
  const byId = new Map(S.model.tree.nodes.map((n) => [n.id, n]));
  const failed = byId.get(t.failed);
  if (t.status === 'FAILURE' && failed && failed.of) return failed.of;
  const running = byId.get(t.running);
  return running ? running.action : failed && failed.of ? failed.of : null;
}

function drawFeatures(t) {
  const box = $('features');
  const name = currentActionName(t);
  $('features-action').textContent = name ? actionLabel(name) : '—';
  box.replaceChildren();
  if (!S.model || !t || !t.values || !t.values.length) return;
  const action = S.model.actions.find((a) => a.name === name);
  S.model.features.forEach((f, i) => {
    const v = t.values[i];
    const pre = action && action.pre[f], post = action && action.post[f];
    const nums = [v, pre && +pre[0], pre && +pre[1], post && +post[0], post && +post[1]].filter((x) => typeof x === 'number' && isFinite(x));
    let lo = Math.min(...nums), hi = Math.max(...nums);
    if (!(hi > lo)) { lo -= 0.05; hi += 0.05; }
    const pad = (hi - lo) * 0.08; lo -= pad; hi += pad;
    const P = (x) => `${(100 * (x - lo)) / (hi - lo)}%`;
    const bar = el('div', { class: 'bar' });
    for (const [r, cls] of [[pre, 'pre'], [post, 'post']]) {
      if (!r) continue;
      const d = el('div', { class: 'r ' + cls });
      d.style.left = P(+r[0]);
      d.style.width = `${(100 * (+r[1] - +r[0])) / (hi - lo)}%`;
      bar.append(d);
    }
    if (typeof v === 'number') { const m = el('div', { class: 'v' }); m.style.left = P(v); bar.append(m); }
    const out = pre && typeof v === 'number' && (v < +pre[0] || v > +pre[1]);
    box.append(el('span', { class: out ? 'out' : '', title: f }, featureWords(f).says), bar, el('span', { class: out ? 'out' : '' }, valueWords(f, v)));
  });
}

function drawTick() {
  requestAnimationFrame(drawTick);
  refreshScenePicture();
  if (!S.tickDirty || S.page !== 'run') return;
  S.tickDirty = false;
  const t = S.tick;
  if (!t) return;
  drawnRunning = mark(t.running, 'running', drawnRunning);
  drawnFailed = mark(t.status === 'FAILURE' ? t.failed : -1, 'failed', drawnFailed);
  follow(drawnFailed >= 0 ? drawnFailed : drawnRunning);
  renderFacts($('facts'), t.scene);
  drawFeatures(t);
  renderRunStatus();
  // Frames drawn because a tick came (not for a page switch), and how far
  // behind the robot the drawn state then is.
  const M = window.ilbertMetrics;
  if (S.tickNew) {
    M.framesDrawn++;
    if (t.ms) M.tickLagMs.push(Date.now() - t.ms);
    if (M.tickLagMs.length > 5000) M.tickLagMs.splice(0, 1000);
  }
  S.tickNew = false;
}

function renderRunStatus() {
  const r = S.run || {};
  const t = S.tick;
  let text = !r.running ? 'Idle' : S.question ? 'The robot waits for your answer (Dialogue page)' : r.paused ? 'Paused' : 'Running';
  if (r.scenario) text += ` — ${r.scenario.replace(/_/g, ' ')}, seed ${r.seed}`;
  // Step k of n: the running action among the tree's actions, in order.
  if (r.running && t && S.model) {
    const actions = S.model.tree.nodes.filter((n) => n.kind === 'Action');
    const k = actions.findIndex((n) => n.id === t.running);
    const name = currentActionName(t);
    if (k >= 0) text += ` — step ${k + 1} of ${actions.length}`;
    if (name) text += `: ${actionLabel(name)}`;
  }
  if (!r.running && r.last) {
    const l = r.last;
    text += ` — last run: ${l.outcome === 'success' ? 'task done' : l.outcome}`;
    if (l.seconds !== undefined) text += ` after ${shortNumber(l.seconds)} s, ${l.questions} questions, ${l.changes} changes`;
    if (l.failure) text += ` (${l.failure})`;
  }
  $('run-status').textContent = text;
  $('run-start').disabled = !!r.running || !S.model;
  $('run-pause').disabled = !r.running;
  $('run-pause').textContent = r.paused ? 'Resume' : 'Pause';
  $('run-stop').disabled = !r.running;
}

function runRequest() {
  return { scenario: $('scenario').value, seed: Math.max(0, parseInt($('seed').value, 10) || 0), speed: parseFloat($('speed').value) };
}

// ---------------------------------------------------------------- Dialogue

function renderQuestion() {
  const q = S.question;
  $('question-badge').hidden = !q;
  $('no-question').hidden = !!q;
  $('question').hidden = !q;
  renderDemonstrateControls();
  if (!q) return;
  window.ilbertShownQuestion = q.id;  // for the browser tests
  const w = q.words || { text: '', ask: q.text, failing: [], options: [] };
  $('question-context').textContent = w.text;
  $('question-text').textContent = w.ask;
  // Focus on the question, not on an answer: Tab reaches the buttons, and an
  // Enter pressed for something else answers nothing.
  if (S.page === 'dialogue') $('question-text').focus({ preventScroll: true });
  const failing = $('failing');
  failing.replaceChildren(...(w.failing || []).map(rangePicture).filter((x) => x));
  renderFacts($('question-sees'), S.tick && S.tick.scene);
  // The scene beside the question (refreshScenePicture): no page switch to look at it.
  const box = $('answers');
  box.replaceChildren();
  // Yes and No look alike: the page does not nudge towards either.
  if (q.kind === 'confirm' || q.kind === 'succeeded' || q.kind === 'contradiction') {
    box.append(el('div', { class: 'row yesno' },
      el('button', { type: 'button', class: 'answer', 'data-answer': 'yes', onclick: () => sendAnswer(q, { yes: true }) }, 'Yes'),
      el('button', { type: 'button', class: 'answer', 'data-answer': 'no', onclick: () => sendAnswer(q, { yes: false }) }, 'No')));
  } else if (q.kind === 'choose') {
    // Every action of the task; one the robot has not learned is shown to it next.
    const options = w.options && w.options.length ? w.options : q.options.map((o) => ({ name: o.name, label: o.name, info: o.info, learned: true }));
    for (const o of options) {
      const guess = o.name === q.suggestion;
      const info = el('span', { class: 'info-text', id: `info-${q.id}-${o.name}`, hidden: true },
        (o.info || 'No description.') + (o.learned ? '' : ' The robot has not learned this yet: you will show it.'));
      const ib = el('button', { type: 'button', class: 'info', 'aria-label': `What “${o.label}” does`, 'aria-expanded': 'false', 'aria-controls': info.id,
        onclick: () => { info.hidden = !info.hidden; ib.setAttribute('aria-expanded', String(!info.hidden)); } }, 'i');
      box.append(el('div', { class: 'row' },
        el('button', { type: 'button', class: 'answer', 'data-answer': o.name, onclick: () => sendAnswer(q, { action: o.name }) }, o.label),
        ib, guess ? el('span', { class: 'guess' }, 'the robot’s guess') : null,
        o.learned ? null : el('span', { class: 'muted small' }, 'not learned yet'), info));
    }
    box.append(el('div', { class: 'row' },
      el('button', { type: 'button', class: 'answer', 'data-answer': 'none', onclick: () => sendAnswer(q, { action: '' }) }, 'None of these: I will demonstrate'),
      el('button', { type: 'button', class: 'answer', 'data-answer': 'done', onclick: () => sendAnswer(q, { action: 'done' }) }, 'The task is already done')));
  } else if (q.kind === 'demonstrate') {
    box.append(el('div', { class: 'row' },
      el('button', { type: 'button', class: 'answer', 'data-answer': 'demonstrate', onclick: () => showPage('demonstrate') }, 'Record on the Demonstrate page'),
      el('button', { type: 'button', class: 'answer', 'data-answer': 'decline', onclick: () => sendAnswer(q, { show: [] }) }, 'I cannot show it')));
  }
  // The engine's own sentence, identifiers and raw values: one click away.
  const raw = el('div', {}, el('p', {}, q.text));
  if (q.failed_feature) {
    const v = q.values ? q.values[q.failed_feature] : undefined;
    raw.append(el('p', {}, `Failing condition: ${q.failed_feature} = ${fmt(v)}` + (q.failed_range ? ` (learned ${rangeText(q.failed_range)})` : '')));
  }
  raw.append(el('table', { class: 'values' }, ...Object.entries(q.values || {}).map(([k, v]) => el('tr', {}, el('td', {}, k), el('td', {}, fmt(v))))));
  $('question-details').replaceChildren(...detailsToggle(raw));
  renderReachable();
  // Visible from the next frame on: the latency the test reports.
  requestAnimationFrame(() => {
    if (q.ms) window.ilbertMetrics.questionLatencyMs.push(Date.now() - q.ms);
  });
}

/// While the server cannot be reached (or the page has not yet read its
/// state again) no answer can be given, and the page says so.
function renderReachable() {
  const ok = S.online && S.synced;
  for (const b of document.querySelectorAll('#answers button.answer, #extra-request button, #demo-stop'))
    if (!ok) b.disabled = true; else if (b.id !== 'demo-stop') b.disabled = false;
  // Said once the stream broke, not while the page first connects.
  $('offline').hidden = ok || !S.everLost;
}

// The answer's outcome, on the page until the next question clears it, and
// in the page's metrics, where a test reads it however soon that question
// comes.
function answerOutcome(q, text) {
  $('answer-status').textContent = text;
  window.ilbertMetrics.answers.push({ id: q.id, text });
}

async function sendAnswer(q, reply) {
  if (S.answering || !S.online || !S.synced) return false;
  // Only the question the server holds now can be answered.
  if (!S.question || S.question.id !== q.id) {
    answerOutcome(q, 'Another page answered this question first.');
    return false;
  }
  S.answering = true;
  $('answer-status').textContent = 'Sending…';
  try {
    await api('/api/answer', Object.assign({ id: q.id }, reply));
    answerOutcome(q, 'Answered; the robot continues.');
    if (S.question && S.question.id === q.id) { S.question = null; renderQuestion(); }
    if (!S.question) showPage('run');  // watch the robot go on
    return true;
  } catch (e) {
    answerOutcome(q, e.status === 409 ? 'Another page answered this question first.' : e.message);
    return false;
  } finally {
    S.answering = false;
  }
}

// ---------------------------------------------------------------- History

async function loadHistory() {
  const h = await act(() => api('/api/history'));
  if (!h) return;
  S.history = h;
  const undone = new Set(h.filter((r) => r.undoes !== undefined).map((r) => r.undoes));
  const ol = $('history');
  ol.replaceChildren();
  for (const r of [...h].reverse()) {
    const w = r.words || { title: r.failure, lines: [] };
    const li = el('li', { class: undone.has(r.revision) ? 'undone' : '', 'data-revision': r.revision, value: r.revision },
      el('strong', {}, `Change ${r.revision}: ${w.title}`),
      undone.has(r.revision) ? el('span', { class: 'muted small' }, ' — undone') : null);
    if (w.lines.length) li.append(el('ul', { class: 'changes' }, ...w.lines.map((t) => el('li', {}, t))));
    // What the engine recorded, identifiers and raw ranges: one click away.
    const raw = el('div', {});
    if (r.scenario) raw.append(el('p', {}, `scenario ${r.scenario}, seed ${r.seed}, tick ${r.tick}; ${r.failure} of ${r.action || 'the goal'} → ${r.resolution}`));
    if (r.dialogue && r.dialogue.length)
      raw.append(el('ul', { class: 'dialogue' }, ...r.dialogue.map((d) => el('li', {}, `${d.question} — ${d.answer}`))));
    if (r.changes && r.changes.length)
      raw.append(el('ul', { class: 'raw-changes' }, ...r.changes.map((c) =>
        el('li', {}, `${c.action || 'goal'}.${c.side}.${c.feature}: ${rangeText(c.old)} → ${rangeText(c.new)}`))));
    if (r.added_actions && r.added_actions.length)
      raw.append(el('p', {}, 'Added actions: ' + r.added_actions.map((a) => a.name).join(', ')));
    li.append(el('div', {}, ...detailsToggle(raw)));
    ol.append(li);
  }
  if (!h.length) ol.append(el('li', { class: 'muted' }, 'No change yet.'));
  $('undo').disabled = !h.length || !!(S.run && S.run.running);
}

// ---------------------------------------------------------------- events

let wasOffline = false;
function setOnline(on) {
  S.online = on;
  $('connection').textContent = on ? (S.synced ? 'live' : 'reading the state…') : 'the server cannot be reached; reconnecting…';
  renderReachable();
}

// What each event of the server does to the page.
const ON = {
  tick: (data) => {
    S.tick = JSON.parse(data);
    S.tickDirty = true;
    S.tickNew = true;
    window.ilbertMetrics.ticksReceived++;
  },
  question: (data) => {
    S.questionSeq++;
    S.question = JSON.parse(data);
    showPage('dialogue');
    $('answer-status').textContent = '';  // the last answer's line is not this question's
    renderQuestion();
    renderRunStatus();
  },
  answered: (data) => {
    const id = JSON.parse(data).id;
    S.questionSeq++;
    if (S.question && S.question.id === id) { S.question = null; renderQuestion(); }
    renderRunStatus();
  },
  model: (data) => { S.model = JSON.parse(data); renderTree(); },
  history: () => { if (S.page === 'history') loadHistory(); },
  demos: () => loadDemos(),
  run: (data) => {
    S.run = JSON.parse(data);
    renderRunStatus();
    renderDemonstrateControls();
    if (S.page === 'history') loadHistory();
  },
  resync: () => loadState(),
};

// The stream opened (`up`) or broke. Every opening after a break reads the
// whole state again (and the token, which a restarted server made anew): a
// question the server no longer holds is dropped, and until the state is
// read no answer can be given.
async function streamState(up) {
  if (!up) {
    wasOffline = true;
    S.everLost = true;
    S.synced = false;
    setOnline(false);
    return;
  }
  S.synced = false;
  setOnline(true);
  if (wasOffline) {
    wasOffline = false;
    try { await refreshToken(); } catch (e) { /* the stream's next break says so */ }
    await loadState();
  } else if (S.pipeline) {
    S.synced = true;
    // The state was read before the stream opened (the page preloads it):
    // what happened in between is read again, behind the first drawing.
    if (!S.streamSeen) loadState();
  }
  S.streamSeen = true;
  setOnline(S.online);
}

// One event stream for all the tabs of this server in a browser: a browser
// opens at most six HTTP/1.1 connections per host, so a stream per tab
// would starve the seventh tab. The tab holding the Web Lock (the leader)
// opens the stream and passes every event on over a BroadcastChannel; when
// it closes, the lock goes to another tab, which opens the stream anew.
// Without those APIs (a page over plain http beyond loopback is no secure
// context) each tab opens its own.
const CHANNEL = 'ilbert-events ' + location.host;
let channel = null;
let leading = false, streamUp = false;
const NONCE = Math.random().toString(36).slice(2);
function connect() {
  if (typeof BroadcastChannel === 'function' && navigator.locks) {
    channel = new BroadcastChannel(CHANNEL);
    channel.onmessage = (m) => {
      const { type, data, to } = m.data || {};
      // A tab opened after the stream came up asks whether it is.
      if (type === '_hello') { if (leading && streamUp) channel.postMessage({ type: '_up', to: data }); return; }
      if (to && to !== NONCE) return;
      if (type === '_up' || type === '_down') {
        // A follower learns of a new leader as of a broken stream: the
        // events in between were not passed on.
        if (type === '_up' && S.online) wasOffline = true;
        streamState(type === '_up');
      } else if (ON[type]) ON[type](data);
    };
    // A follower that has not heard from a leader yet reads the state
    // (loadState at start) and waits: the leader tells it when its stream is up.
    navigator.locks.request(CHANNEL, () => new Promise(() => {
      leading = true;
      if (S.online) wasOffline = true;  // the old leader's last events may be lost
      openStream(true);
    }));
    channel.postMessage({ type: '_hello', data: NONCE });
    return;
  }
  openStream(false);
}

// The page's own retry half a second after a break (the browser's waits
// seconds, and gives up on a refused connection).
function openStream(lead) {
  const es = new EventSource('/api/events');
  const pass = (type, data) => { if (lead && channel) channel.postMessage({ type, data }); };
  es.onopen = () => { streamUp = true; pass('_up'); streamState(true); };
  es.onerror = () => {
    es.close();
    streamUp = false;
    pass('_down');
    streamState(false);
    setTimeout(() => openStream(lead), 500);
  };
  for (const type of Object.keys(ON))
    es.addEventListener(type, (e) => { pass(type, e.data); ON[type](e.data); });
}

async function loadState() {
  // A question event that came while the state was on its way is newer
  // than the state's question.
  const seq = S.questionSeq;
  const s = await act(() => api('/api/state'));
  if (!s) return;
  S.synced = true;
  S.pipeline = s.pipeline;
  S.model = s.model;
  S.demos = s.demos;
  S.run = s.run;
  S.recording = s.run.recording;
  followTake(s.run.take);
  if (seq === S.questionSeq) S.question = s.question || null;
  if (s.run.tick) { S.tick = s.run.tick; S.tickDirty = true; }
  if (!S.question && S.page === 'dialogue') $('answer-status').textContent = '';
  $('task').textContent = `ilbert — ${s.pipeline.task}`;
  document.title = `ilbert — ${s.pipeline.task}`;
  if (!$('profile').value) $('profile').value = s.pipeline.default_profile || '';
  const sel = $('scenario');
  if (sel.options.length <= 1)
    for (const sc of s.pipeline.scenarios) sel.append(el('option', { value: sc.name, title: sc.description }, sc.name));
  // A reload during a run shows that run's controls.
  if (s.run.running) {
    sel.value = s.run.scenario || '';
    $('seed').value = String(s.run.seed);
    if ([...$('speed').options].some((o) => o.value === String(s.run.speed))) $('speed').value = String(s.run.speed);
  }
  renderDemos();
  renderTree();
  renderQuestion();
  renderRunStatus();
  setOnline(S.online);
  if (S.page === 'history') loadHistory();
  loadRecordings();
  markStateDrawn();
}

// The first frame with the server's state on screen: a mark the browser
// test reads (from navigation start; docs/web.md, "state drawn").
function markStateDrawn() {
  if (window.ilbertMetrics.stateDrawnMs !== undefined) return;
  window.ilbertMetrics.stateDrawnMs = null;
  requestAnimationFrame(() => {
    performance.mark('ilbert-state-drawn');
    window.ilbertMetrics.stateDrawnMs = performance.now();
  });
}

function init() {
  for (const b of document.querySelectorAll('nav button')) b.addEventListener('click', () => showPage(b.dataset.page));
  $('demo-start').addEventListener('click', demoStart);
  $('demo-stop').addEventListener('click', demoStop);
  $('recording-add').addEventListener('click', () => act(() => api('/api/demos/add', { recording: $('recording').value })));
  $('extra-clear').addEventListener('click', () => { S.extraSequence = []; renderDemonstrateControls(); });
  $('extra-decline').addEventListener('click', () => { const q = extraQuestion(); if (q) sendAnswer(q, { show: [] }); });
  $('learn').addEventListener('click', async () => {
    $('learn-status').textContent = 'Learning…';
    const m = await act(() => api('/api/learn', {}));
    $('learn-status').textContent = m ? `Learned ${m.actions.length} actions, a tree of ${m.tree.nodes.length} nodes.` : '';
    if (m) { S.model = m; renderTree(); }
  });
  $('run-start').addEventListener('click', () => act(async () => { S.run = await api('/api/run', runRequest()); renderRunStatus(); }));
  $('run-pause').addEventListener('click', () => act(async () => { S.run = await api('/api/pause', { paused: !(S.run && S.run.paused) }); renderRunStatus(); }));
  $('run-stop').addEventListener('click', () => act(async () => { S.run = await api('/api/stop', {}); renderRunStatus(); }));
  $('run-reset').addEventListener('click', () => act(async () => { S.run = await api('/api/reset', runRequest()); renderRunStatus(); }));
  $('undo').addEventListener('click', async () => {
    const m = await act(() => api('/api/undo', {}));
    $('undo-status').textContent = m ? `Undone; the model is at revision ${m.revision}.` : '';
    if (m) { S.model = m; renderTree(); loadHistory(); }
  });
  connect();
  loadState().then(() => {
    const page = location.hash.slice(1);
    showPage(['demonstrate', 'run', 'dialogue', 'history'].includes(page) ? page : 'demonstrate');
  });
  requestAnimationFrame(drawTick);
}

document.addEventListener('DOMContentLoaded', init);
