// The server's rules (issues 14 and 26): two browsers answering the same
// question (the second gets 409, the answer is applied once), a page of
// another origin that cannot change anything (403 / blocked by the
// browser), nor a sandboxed frame (Origin: null), a DNS-rebound name that
// reads nothing (403), a token when exposed beyond loopback (a wrong one
// gets 401), no file outside the asset folder (404), strict JSON (400) and a
// request size limit (413).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { test } from 'node:test';

import { spawnSync } from 'node:child_process';

import { CLI, PIPELINE, SOURCE, launchBrowser, post, rawRequest, screenshot, startServer, tempDir } from './support.mjs';

async function learnedServer(name, extra = []) {
  const modelDir = path.join(tempDir(name), 'model');
  const server = await startServer(modelDir, extra);
  server.modelDir = modelDir;
  const auth = server.token ? { Authorization: `Bearer ${server.token}` } : {};
  for (let i = 0; i < 3; ++i) {
    assert.equal((await post(server.base, '/api/demos/start', { profile: 'careful' }, auth)).status, 200);
    assert.equal((await post(server.base, '/api/demos/stop', {}, auth)).status, 200);
  }
  assert.equal((await post(server.base, '/api/learn', {}, auth)).status, 200);
  return server;
}

test('two browsers answer the same question: one is applied, the other gets 409', { timeout: 180000 }, async () => {
  const server = await learnedServer('two');
  const a = await launchBrowser();
  const b = await launchBrowser();
  try {
    await Promise.all([a.page.goto(server.url), b.page.goto(server.url)]);
    for (const p of [a.page, b.page]) {
      await p.waitForFunction(() => document.getElementById('connection').textContent === 'live');
      await p.waitForFunction(() => /trash_disposal/.test(document.getElementById('task').textContent));
    }
    assert.equal((await post(server.base, '/api/run', { scenario: 'lid_on_can', seed: 1, speed: 10 })).status, 200);
    await Promise.all([a.page.waitForSelector('#question:not([hidden])'), b.page.waitForSelector('#question:not([hidden])')]);
    const q = await a.page.evaluate(() => fetch('/api/state').then((r) => r.json()).then((s) => s.question));
    assert.equal(q.kind, 'confirm');
    // Both press No at the same moment: each page holds its No button and
    // clicks it at the same wall-clock instant (the pages share the clock).
    const at = Date.now() + 400;
    const clicked = await Promise.all([a, b].map(({ page }) => page.evaluate((when) => {
      const button = document.querySelector('[data-answer="no"]');
      if (!button) return Promise.resolve('no button');
      return new Promise((resolve) => setTimeout(() => { button.click(); resolve('clicked'); }, when - Date.now()));
    }, at)));
    assert.deepEqual(clicked, ['clicked', 'clicked']);
    // Each page's outcome as it said it: the next question, which may come
    // at once, clears the line on the page.
    const texts = await Promise.all([a, b].map(async ({ page }) => {
      await page.waitForFunction((id) => window.ilbertMetrics.answers.some((r) => r.id === id), q.id);
      return page.evaluate((id) => window.ilbertMetrics.answers.find((r) => r.id === id).text, q.id);
    }));
    assert.equal(texts.filter((t) => /^Answered/.test(t)).length, 1, texts.join(' | '));
    assert.equal(texts.filter((t) => /Another page answered/.test(t)).length, 1, texts.join(' | '));
    await screenshot(b.page, 'dialogue-409');
    // Applied once: the engine moved on to exactly the next question, which is still open.
    await a.page.waitForFunction((id) => fetch('/api/state').then((r) => r.json()).then((s) => s.question && s.question.id > id), q.id);
    const next = await a.page.evaluate(() => fetch('/api/state').then((r) => r.json()).then((s) => s.question));
    assert.equal(next.id, q.id + 1);
    assert.equal(next.kind, 'choose');
    // The same through the API: two answers at once, one 200 and one 409.
    const both = await Promise.all([1, 2].map(() => post(server.base, '/api/answer', { id: next.id, action: '' })));
    assert.deepEqual(both.map((r) => r.status).sort(), [200, 409]);
    assert.equal((await post(server.base, '/api/stop', {})).status, 200);
  } finally {
    await a.close();
    await b.close();
    await server.stop();
  }
});

test('exposed beyond loopback: every request needs the printed token', { timeout: 60000 }, async () => {
  const server = await startServer(path.join(tempDir('token'), 'model'), ['--host', '0.0.0.0']);
  const browser = await launchBrowser();
  try {
    assert.match(server.token, /^[0-9a-f]{32}$/);
    assert.equal((await fetch(`${server.base}/api/state`)).status, 401, 'no token');
    assert.equal((await fetch(`${server.base}/api/state?token=0000`)).status, 401, 'a wrong token');
    assert.equal((await fetch(`${server.base}/api/state`, { headers: { Authorization: 'Bearer wrong' } })).status, 401);
    assert.equal((await fetch(`${server.base}/index.html?token=${'f'.repeat(32)}`)).status, 401, 'pages too');
    assert.equal((await post(server.base, '/api/learn', {}, { 'X-Ilbert-Token': null })).status, 401);
    assert.equal((await fetch(`${server.base}/api/state`, { headers: { Authorization: `Bearer ${server.token}` } })).status, 200);
    const wrong = await browser.page.goto(`${server.base}/?token=nope`);
    assert.equal(wrong.status(), 401);
    // The printed address works in a browser: the cookie carries the token to
    // the page's scripts, API calls and event stream.
    const ok = await browser.page.goto(`${server.base}/?token=${server.token}`);
    assert.equal(ok.status(), 200);
    await browser.page.waitForFunction(() => document.getElementById('connection').textContent === 'live');
    await browser.page.waitForFunction(() => /trash_disposal/.test(document.getElementById('task').textContent));
  } finally {
    await browser.close();
    await server.stop();
  }
});

test('only the asset folder is served; requests are checked strictly', { timeout: 60000 }, async () => {
  const server = await startServer(path.join(tempDir('strict'), 'model'));
  try {
    // By default: loopback only, no token in the address (the page gets it).
    assert.match(server.url, /^http:\/\/127\.0\.0\.1:\d+\/$/);
    assert.match(server.token, /^[0-9a-f]{32}$/);
    for (const p of ['/../../../../etc/passwd', '/%2e%2e/%2e%2e/%2e%2e/etc/passwd', '/..%2f..%2f..%2fetc%2fpasswd',
      '/app.js/../../CMakeLists.txt', '/.%2e/.%2e/CMakeLists.txt', '//etc/passwd', '/%2fetc%2fpasswd', '/.hidden', '/nothing.html']) {
      const r = await rawRequest(server.port, 'GET', p);
      assert.equal(r.status, 404, `${p} -> ${r.status}`);
      assert.doesNotMatch(r.body, /root:/);
    }
    assert.equal((await rawRequest(server.port, 'GET', '/app.js')).status, 200);
    const index = await rawRequest(server.port, 'GET', '/');
    assert.equal(index.status, 200);
    assert.match(index.headers['content-security-policy'], /default-src 'self'/);
    assert.doesNotMatch(index.body, /https?:\/\//, 'no external fonts, scripts or CDNs');

    const bad = async (body, want, route = '/api/run') => {
      const r = await rawRequest(server.port, 'POST', route, { headers: { 'Content-Type': 'application/json', 'X-Ilbert-Token': server.token }, body });
      assert.equal(r.status, want, `${route} ${body.slice(0, 40)} -> ${r.status} ${r.body}`);
      return JSON.parse(r.body).error;
    };
    assert.match(await bad('{"scenario": ', 400), /not valid JSON/);
    assert.match(await bad('[1, 2]', 400), /JSON object/);
    assert.match(await bad('{"scenari": "x"}', 400), /unknown key 'scenari'/);
    assert.match(await bad('{"seed": "one"}', 400), /'seed' must be an integer/);
    assert.match(await bad('{"speed": 1e9}', 400), /'speed' is out of range/);
    assert.match(await bad('{"id": 1, "yes": "yes"}', 400, '/api/answer'), /'yes' must be true or false/);
    assert.match(await bad('{}', 400, '/api/answer'), /'id' is required/);
    assert.match(await bad('{"id": 5, "yes": true}', 409, '/api/answer'), /not open/);
    assert.match(await bad('{}', 409), /learn a model first/);
    const big = await rawRequest(server.port, 'POST', '/api/run', {
      headers: { 'Content-Type': 'application/json', 'X-Ilbert-Token': server.token }, body: JSON.stringify({ scenario: 'x'.repeat(100000) }),
    });
    assert.equal(big.status, 413, 'a body over the limit');

    // A port in use: one line naming it, exit code 3 (the environment).
    const second = spawnSync(CLI, ['serve', PIPELINE, '--model', tempDir('second'), '--port', String(server.port)], { encoding: 'utf8', timeout: 20000 });
    assert.equal(second.status, 3, second.stderr);
    assert.match(second.stderr, new RegExp(`cannot listen on 127\\.0\\.0\\.1:${server.port}: the port is in use`));
  } finally {
    await server.stop();
  }
});

test('with recordings on disk: pick one from the pipeline\'s folder', { timeout: 60000 }, async () => {
  const pipeline = path.join(SOURCE, 'tests', 'conformance', 'pipelines', 'minimal.yaml');
  const server = await startServer(path.join(tempDir('pick'), 'model'), [], pipeline);
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    await page.goto(server.url);
    await page.waitForSelector('#pick:not([hidden])');
    const offered = await page.locator('#recording option').allTextContents();
    assert.deepEqual(offered, ['recordings/p01_d1', 'recordings/p01_d2']);
    // Start/Stop cannot make a new one from recordings on disk.
    await page.click('#demo-start');
    await page.click('#demo-stop');
    await page.waitForFunction(() => /pick a recording/.test(document.getElementById('message').textContent));
    await page.selectOption('#recording', 'recordings/p01_d2');
    await page.click('#recording-add');
    await page.waitForSelector('#demo-list li[data-demo] .timeline span');
    assert.match(await page.locator('#demo-list li[data-demo]').textContent(), /recordings\/p01_d2/);
    // Only what the listing offered: nothing the request makes up.
    for (const bad of ['../../../etc', 'recordings/../../../..', '/etc', 'recordings/p01_d9'])
      assert.equal((await post(server.base, '/api/demos/add', { recording: bad })).status, 404, bad);
    await page.click('#demo-list li[data-demo] button.remove');
    await page.waitForFunction(() => !document.querySelector('#demo-list li[data-demo]'));
  } finally {
    await browser.close();
    await server.stop();
  }
});

test('run controls: stop and reset', { timeout: 120000 }, async () => {
  const server = await learnedServer('controls');
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    await page.goto(server.url + '#run');
    await page.waitForFunction(() => !document.getElementById('run-start').disabled);
    await page.selectOption('#scenario', 'lid_on_can');
    await page.click('#run-start');
    await page.waitForFunction(() => fetch('/api/state').then((r) => r.json()).then((s) => s.run.tick && s.run.tick.tick > 0));
    // Stop works while the robot moves and while a question is open.
    await page.click('#nav-run');
    await page.click('#run-stop');
    await page.waitForFunction(() => /last run: stopped/.test(document.getElementById('run-status').textContent));
    assert.equal((await post(server.base, '/api/pause', { paused: true })).status, 409, 'no run to pause');
    await page.fill('#seed', '7');
    await page.click('#run-reset');
    await page.waitForFunction(() => fetch('/api/state').then((r) => r.json()).then((s) => s.run.tick.tick === 0 && s.run.seed === 7 && s.run.tick.scene.entities.length > 0));
    assert.equal(await page.locator('#run-start').isDisabled(), false);
    assert.equal(await page.locator('#question').isVisible(), false, 'the stopped run withdrew its question');
  } finally {
    await browser.close();
    await server.stop();
  }
});

// The page another site would serve: it tries every way a browser lets a
// page reach another origin without its consent, and reports what it saw.
const ATTACKER_PAGE = (target) => `<!doctype html><html><body>
<form id="form" method="POST" action="${target}/api/learn" enctype="text/plain" target="sink">
<input name='{"a":"' value='"}'></form><iframe name="sink"></iframe>
<script>
window.results = {};
async function attempt(name, route, init) {
  try {
    const r = await fetch('${target}' + route, { method: 'POST', ...init });
    window.results[name] = 'answered ' + r.status;
  } catch (e) {
    window.results[name] = 'blocked';
  }
}
window.attack = async () => {
  const plain = { headers: { 'Content-Type': 'text/plain' }, body: '{}' };
  await attempt('learn', '/api/learn', plain);
  await attempt('run', '/api/run', { headers: { 'Content-Type': 'text/plain' }, body: '{"scenario":"lid_on_can","seed":1}' });
  await attempt('undo', '/api/undo', plain);
  await attempt('remove', '/api/demos/remove', { headers: { 'Content-Type': 'text/plain' }, body: '{"id":"demo_1"}' });
  await attempt('learn-no-cors', '/api/learn', { mode: 'no-cors', ...plain });
  await attempt('remove-no-cors', '/api/demos/remove', { mode: 'no-cors', headers: { 'Content-Type': 'text/plain' }, body: '{"id":"demo_2"}' });
  // A guessed token in the header: the browser asks first (preflight), and
  // the server never allows it.
  await attempt('guessed-token', '/api/learn', { headers: { 'Content-Type': 'application/json', 'X-Ilbert-Token': '0'.repeat(32) }, body: '{}' });
  await attempt('json', '/api/learn', { headers: { 'Content-Type': 'application/json' }, body: '{}' });
  document.getElementById('form').submit();
  return window.results;
};
</script></body></html>`;

test('a page of another origin cannot change anything; the real page still can', { timeout: 180000 }, async () => {
  const server = await learnedServer('cross');
  const modelFile = path.join(server.modelDir, 'conditions.yaml');
  const before = fs.statSync(modelFile).ino;
  // The other site: another port on the same loopback address.
  const other = http.createServer((req, res) => {
    res.writeHead(200, { 'Content-Type': 'text/html' });
    res.end(ATTACKER_PAGE(server.base));
  });
  await new Promise((r) => other.listen(0, '127.0.0.1', r));
  const browser = await launchBrowser();
  try {
    const page = browser.page;
    await page.goto(`http://127.0.0.1:${other.address().port}/`);
    const results = await page.evaluate(() => window.attack());
    // Every one is either refused by the server or never sent.
    for (const name of ['learn', 'run', 'undo', 'remove', 'guessed-token', 'json'])
      assert.equal(results[name], 'blocked', `${name}: ${results[name]}`);
    await page.waitForTimeout(1000);  // the form post lands in the frame
    const state = await (await fetch(`${server.base}/api/state`)).json();
    assert.equal(state.run.running, false, 'no run was started');
    assert.equal(state.run.last, null);
    assert.deepEqual(state.demos.map((d) => d.id), ['demo_1', 'demo_2', 'demo_3'], 'no demonstration removed');
    assert.equal(fs.statSync(modelFile).ino, before, 'the model was not learned anew');
    assert.equal(state.model.revision, 0);

    // The server's page in the same browser works: Start and Stop add a demonstration.
    await page.goto(server.url);
    await page.waitForFunction(() => document.getElementById('connection').textContent === 'live');
    await page.click('#demo-start');
    await page.waitForFunction(() => !document.getElementById('demo-stop').disabled);
    await page.click('#demo-stop');
    await page.waitForFunction(() => document.querySelectorAll('#demo-list li[data-demo]').length === 4);
    await page.click('#learn');
    const until = Date.now() + 60000;
    while (fs.statSync(modelFile).ino === before && Date.now() < until) await page.waitForTimeout(200);
    assert.notEqual(fs.statSync(modelFile).ino, before, 'learned from the page');
  } finally {
    await browser.close();
    await new Promise((r) => other.close(r));
    await server.stop();
  }
});

// A sandboxed frame of another site: its requests carry `Origin: null` (it
// first posts to its own site's /probe, which records the Origin it got).
const NULL_ORIGIN_PAGE = (target, probe) => `<!doctype html><html><body>
<iframe id="frame" sandbox="allow-scripts" srcdoc="<script>
(async () => {
  const results = {};
  const attempt = async (name, route, body) => {
    try {
      const r = await fetch('${target}' + route, { method: 'POST', headers: { 'Content-Type': 'text/plain' }, body });
      results[name] = 'answered ' + r.status;
    } catch (e) { results[name] = 'blocked'; }
  };
  try { await fetch('${probe}/probe', { method: 'POST', headers: { 'Content-Type': 'text/plain' }, body: '{}' }); } catch (e) {}
  await attempt('run', '/api/run', '{&quot;scenario&quot;:&quot;lid_on_can&quot;,&quot;seed&quot;:1}');
  await attempt('undo', '/api/undo', '{}');
  await attempt('remove', '/api/demos/remove', '{&quot;id&quot;:&quot;demo_1&quot;}');
  await attempt('learn', '/api/learn', '{}');
  parent.postMessage(results, '*');
})();
</script>"></iframe>
<script>
window.attack = () => new Promise((resolve) => window.addEventListener('message', (e) => resolve(e.data)));
</script></body></html>`;

test('Origin null and a DNS-rebound name: no change, no read', { timeout: 180000 }, async () => {
  const server = await learnedServer('null-origin');
  const modelFile = path.join(server.modelDir, 'conditions.yaml');
  const before = fs.statSync(modelFile).ino;
  const origins = [];
  const other = http.createServer((req, res) => {
    if (req.url === '/probe') {
      origins.push(req.headers.origin);
      res.writeHead(200, { 'Access-Control-Allow-Origin': '*' });
      return res.end();
    }
    res.writeHead(200, { 'Content-Type': 'text/html' });
    res.end(NULL_ORIGIN_PAGE(server.base, `http://127.0.0.1:${other.address().port}`));
  });
  await new Promise((r) => other.listen(0, '127.0.0.1', r));
  // rebind.test resolves to this machine, as a rebound attacker's name does.
  const browser = await launchBrowser(['--host-resolver-rules=MAP rebind.test 127.0.0.1']);
  try {
    const page = browser.page;
    // The frame's requests carry `Origin: null`, which the server refuses
    // (403, test_web_server.cpp); the frame cannot read the answer.
    await page.goto(`http://127.0.0.1:${other.address().port}/`);
    const results = await page.evaluate(() => window.attack());
    for (const name of ['run', 'undo', 'remove', 'learn'])
      assert.equal(results[name], 'blocked', `${name}: ${results[name]}`);
    assert.deepEqual(origins, ['null'], 'the frame sends Origin: null');
    await page.waitForTimeout(500);
    const state = await (await fetch(`${server.base}/api/state`)).json();
    assert.equal(state.run.running, false, 'no run was started');
    assert.equal(state.run.last, null);
    assert.deepEqual(state.demos.map((d) => d.id), ['demo_1', 'demo_2', 'demo_3'], 'no demonstration removed');
    assert.equal(fs.statSync(modelFile).ino, before, 'the model was not learned anew');

    // Under the rebound name the browser reaches the server, which answers
    // nothing but 403: not the state, the history, the pages or the stream.
    const rebound = `http://rebind.test:${server.port}`;
    for (const route of ['/api/state', '/api/history', '/api/events', '/']) {
      const r = await page.goto(rebound + route);
      assert.equal(r.status(), 403, `${route} under rebind.test`);
      assert.match(await r.text(), /refused: Host 'rebind\.test:\d+' is not this server/);
    }
    // The same browser under the server's own name reads it.
    const own = await page.goto(`${server.base}/api/state`);
    assert.equal(own.status(), 200);
  } finally {
    await browser.close();
    await new Promise((r) => other.close(r));
    await server.stop();
  }
});
