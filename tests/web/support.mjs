// Shared pieces of the browser tests: an `ilbert serve` process on a free
// loopback port, and Debian's Chromium driven by Playwright (never a
// downloaded browser).
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import readline from 'node:readline';
import { chromium } from 'playwright-core';

export const CLI = process.env.ILBERT_CLI;
export const SOURCE = process.env.ILBERT_SOURCE_DIR;
export const PIPELINE = path.join(SOURCE || '.', 'pipelines', 'trash_disposal.yaml');
export const SHOTS = process.env.ILBERT_WEB_SHOTS || fs.mkdtempSync(path.join(os.tmpdir(), 'ilbert-shots-'));
export const CHROMIUM = '/usr/bin/chromium';

if (!CLI || !SOURCE) throw new Error('set ILBERT_CLI and ILBERT_SOURCE_DIR (ctest does)');

// The token each server printed, by its base address: post() sends it as
// the page does (X-Ilbert-Token).
const TOKENS = new Map();

export function tempDir(name) {
  return fs.mkdtempSync(path.join(os.tmpdir(), `ilbert-web-${name}-`));
}

/// Starts `ilbert serve` and resolves once it prints where it listens.
export function startServer(modelDir, extra = [], pipeline = PIPELINE, port = 0) {
  const proc = spawn(CLI, ['serve', pipeline, '--model', modelDir, '--port', String(port), '--json', ...extra], {
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  let stderr = '';
  proc.stderr.on('data', (d) => { stderr += d; });
  return new Promise((resolve, reject) => {
    const lines = readline.createInterface({ input: proc.stdout });
    const timer = setTimeout(() => reject(new Error('serve did not start: ' + stderr)), 20000);
    lines.once('line', (line) => {
      clearTimeout(timer);
      const info = JSON.parse(line);
      const url = new URL(info.url);
      TOKENS.set(`http://127.0.0.1:${url.port}`, info.token);
      resolve({
        proc, token: info.token, url: info.url,
        base: `http://127.0.0.1:${url.port}`, port: Number(url.port),
        stderr: () => stderr,
        kill9: () => new Promise((r) => { proc.once('exit', r); proc.kill('SIGKILL'); }),
        stop: () => new Promise((r) => {
          if (proc.exitCode !== null) return r(proc.exitCode);
          proc.once('exit', (code) => r(code));
          proc.kill('SIGTERM');
        }),
      });
    });
    proc.once('exit', (code) => { clearTimeout(timer); reject(new Error(`serve exited ${code}: ${stderr}`)); });
  });
}

/// One browser with its own fresh profile folder, at the tablet size;
/// `extraArgs` are more Chromium switches (a host resolver rule).
export async function launchBrowser(extraArgs = []) {
  const profile = tempDir('chromium');
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1024, height: 768 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', ...extraArgs],
  });
  const page = context.pages()[0] || (await context.newPage());
  page.on('pageerror', (e) => { throw e; });
  return { context, page, close: async () => { await context.close(); fs.rmSync(profile, { recursive: true, force: true }); } };
}

/// A request sent exactly as written (fetch would normalise the path).
export function rawRequest(port, method, rawPath, { headers = {}, body } = {}) {
  if (body !== undefined) headers = { 'Content-Length': Buffer.byteLength(body), ...headers };
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port, method, path: rawPath, headers }, (res) => {
      let data = '';
      res.on('data', (d) => { data += d; });
      res.on('end', () => resolve({ status: res.statusCode, body: data, headers: res.headers }));
    });
    req.on('error', reject);
    if (body !== undefined) req.write(body);
    req.end();
  });
}

/// A change as the page sends it: JSON with the server's token (a header
/// given as null is left out).
export async function post(base, route, body, headers = {}) {
  const all = { 'Content-Type': 'application/json', 'X-Ilbert-Token': TOKENS.get(base), ...headers };
  for (const [k, v] of Object.entries(all)) if (v === null || v === undefined) delete all[k];
  const res = await fetch(base + route, { method: 'POST', headers: all, body: JSON.stringify(body) });
  return { status: res.status, json: await res.json().catch(() => null) };
}

// Three careful demonstrations through the Demonstrate page's API, then
// Learn: a server with a learned model to test the other pages on.
export async function learnCareful(base) {
  for (let i = 0; i < 3; ++i) {
    assert.equal((await post(base, '/api/demos/start', { profile: 'careful' })).status, 200);
    assert.equal((await post(base, '/api/demos/stop', {})).status, 200);
  }
  assert.equal((await post(base, '/api/learn', {})).status, 200);
}

export function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.floor((s.length - 1) / 2)] : NaN;
}
export function percentile(xs, p) {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.min(s.length - 1, Math.floor(p * s.length))] : NaN;
}

export async function screenshot(page, name) {
  fs.mkdirSync(SHOTS, { recursive: true });
  await page.screenshot({ path: path.join(SHOTS, `${name}.png`) });
}

// The person at the page: for the trash task they know the right next
// action from what they see in the scene (here the simulator's facts shown
// under the top view), the same rules as the pipeline's simulated teacher.
const EXPERT = [
  ['done', ['in:trash:trashcan', '!held:trash']],
  ['release_lid', ['held:lid', 'over:lid:drop_off']],
  ['move_to_drop_off', ['held:lid']],
  ['grasp_lid', ['on:lid:trashcan', 'near:hand:lid']],
  ['grasp_lid', ['on:lid:trashcan', 'above:hand:lid']],
  ['move_to_lid', ['on:lid:trashcan']],
  ['release_trash', ['held:trash', 'clear_over:trash:trashcan']],
  ['move_to_trashcan', ['held:trash']],
  ['grasp_trash', ['near:hand:trash']],
  ['grasp_trash', ['above:hand:trash']],
  ['move_to_trash', []],
];
const SEQUENCES = [
  ['move_to_lid', 'grasp_lid', 'move_to_drop_off', 'release_lid', 'move_to_trash', 'grasp_trash', 'move_to_trashcan', 'release_trash'],
  ['move_to_trash', 'grasp_trash', 'move_to_trashcan', 'release_trash'],
];

export function expertRule(facts) {
  const have = new Set(facts);
  return EXPERT.find(([, when]) => when.every((f) => (f[0] === '!' ? !have.has(f.slice(1)) : have.has(f))));
}

/// What the person clicks for question `q` in a scene with `facts`.
export function decide(q, facts) {
  const rule = expertRule(facts);
  const next = rule ? rule[0] : 'done';
  switch (q.kind) {
    case 'confirm': return { button: next === (q.action || 'done') ? 'yes' : 'no' };
    case 'succeeded': {
      // Not if it must run again, nor if the task went back to an earlier step.
      const back = SEQUENCES.some((seq) => seq.includes(next) && seq.includes(q.action) &&
        seq.indexOf(next) < seq.indexOf(q.action));
      return { button: next !== q.action && !back ? 'yes' : 'no' };
    }
    case 'contradiction': return { button: 'yes' };  // looking again: the new answer stands
    case 'choose': {
      if (next === 'done') return { button: 'done' };
      // The page offers every action of the task (words.options).
      const offered = q.words && q.words.options.length ? q.words.options : q.options;
      return { button: offered.some((o) => o.name === next) ? next : 'none' };
    }
    case 'demonstrate': {
      for (const seq of SEQUENCES) {
        const from = seq.indexOf(next);
        const to = q.action ? seq.indexOf(q.action, from) : seq.length - 1;
        if (from >= 0 && to >= from) {
          const keep = new Set();
          for (const f of rule[1]) if (f[0] !== '!') for (const part of f.split(':').slice(1)) keep.add(part);
          return { show: seq.slice(from, to + 1), keep: [...keep] };
        }
      }
      return { show: [] };
    }
    default: throw new Error('unknown question kind ' + q.kind);
  }
}

/// What a person reads must not contain the pipeline's identifiers (its
/// feature and action names) nor a number of more than three significant
/// digits (docs/web.md, Words for people). Returns the offending pieces.
export function notPlain(text, pipeline) {
  const bad = [];
  for (const id of [...pipeline.features.map((f) => f.name), ...pipeline.actions.map((a) => a.name)])
    if (text.includes(id)) bad.push(id);
  for (const m of text.matchAll(/[0-9]+(\.[0-9]+)?/g)) {
    const digits = m[0].replace('.', '').replace(/^0+/, '');
    if (digits.length > 3) bad.push(m[0]);
  }
  return bad;
}

/// The computed styles of two elements that differ (size-independent
/// properties a person sees: colours, border, font).
export async function styleDifference(page, a, b) {
  return page.evaluate(([x, y]) => {
    const props = ['background-color', 'color', 'border-top-color', 'border-top-width', 'border-top-style',
      'font-weight', 'font-size', 'font-style', 'min-width', 'padding-top', 'padding-left', 'border-radius', 'box-shadow', 'opacity'];
    const sx = getComputedStyle(document.querySelector(x)), sy = getComputedStyle(document.querySelector(y));
    return props.filter((p) => sx.getPropertyValue(p) !== sy.getPropertyValue(p)).map((p) => `${p}: ${sx.getPropertyValue(p)} vs ${sy.getPropertyValue(p)}`);
  }, [a, b]);
}

// The picture of the scene (docs/web.md): decoded in the page through a canvas.

/// The picture `id` shows now, decoded in the page (kept there by index), or
/// null while none has loaded.
export function grabPicture(page, id) {
  return page.evaluate((id) => {
    const img = document.getElementById(id);
    if (!img || !img.complete || !img.naturalWidth || img.dataset.tick === undefined) return null;
    const c = document.createElement('canvas');
    c.width = img.naturalWidth;
    c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const data = g.getImageData(0, 0, c.width, c.height).data;
    window.grabbed = window.grabbed || [];
    window.grabbed.push(data);
    const r = img.getBoundingClientRect();
    return { index: window.grabbed.length - 1, tick: Number(img.dataset.tick), width: c.width, height: c.height, shown: r.width > 100 && r.height > 75 };
  }, id);
}

/// Pixels that differ between two grabbed pictures.
export function pictureDifference(page, a, b) {
  return page.evaluate(([i, j]) => {
    const x = window.grabbed[i], y = window.grabbed[j];
    let n = 0;
    for (let k = 0; k < x.length; k += 4) if (x[k] !== y[k] || x[k + 1] !== y[k + 1] || x[k + 2] !== y[k + 2]) n++;
    return n;
  }, [a.index, b.index]);
}

/// Waits until the picture `id` shows what `accept` takes.
export async function waitForPicture(page, id, accept, what) {
  const end = Date.now() + 60000;
  for (;;) {
    const g = await grabPicture(page, id);
    if (g && accept(g)) return g;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what} (the last picture shows tick ${g && g.tick})`);
    await new Promise((r) => setTimeout(r, 50));
  }
}
