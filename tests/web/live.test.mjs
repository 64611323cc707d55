// A page that never lies (issue 27): the server killed and started again
// while a question is open. While it cannot be reached the page says so and
// no answer can be given; within 2 s of the new server listening the page
// shows its true state (no question, no run) without a reload, with the new
// server's token, and the old question cannot be answered.
import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';

import { launchBrowser, learnCareful, post, screenshot, startServer, tempDir } from './support.mjs';

test('after a server restart the page shows the true state within 2 s, without reload', { timeout: 180000 }, async () => {
  const modelDir = path.join(tempDir('restart'), 'model');
  let server = await startServer(modelDir);
  await learnCareful(server.base);
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    await page.goto(server.url);
    await page.waitForFunction(() => document.getElementById('connection').textContent === 'live');
    assert.equal((await post(server.base, '/api/run', { scenario: 'lid_on_can', seed: 1, speed: 10 })).status, 200);
    await page.waitForSelector('#question:not([hidden])');
    await page.waitForFunction(() => !document.querySelector('#answers button.answer').disabled);
    const old = await page.evaluate(() => fetch('/api/state').then((r) => r.json()).then((s) => s.question));
    assert.ok(old && old.id > 0);
    const loads = await page.evaluate(() => performance.getEntriesByType('navigation').length);

    // Down: the page says so, every answer button is disabled.
    await server.kill9();
    await page.waitForSelector('#offline:not([hidden])', { timeout: 2000 });
    assert.match(await page.locator('#connection').textContent(), /cannot be reached/);
    const enabled = await page.locator('#answers button.answer:not([disabled])').count();
    assert.equal(enabled, 0, 'no answer while the server is unreachable');
    await screenshot(page, 'offline');
    // Clicking anyway sends nothing.
    await page.locator('#answers button.answer').first().click({ force: true });
    assert.equal(await page.locator('#answer-status').textContent(), '');

    // Up again on the same port: the true state within 2 s.
    server = await startServer(modelDir, [], undefined, server.port);
    const up = Date.now();
    await page.waitForFunction(() => document.getElementById('connection').textContent === 'live' &&
      document.getElementById('question').hidden && !document.getElementById('no-question').hidden &&
      document.getElementById('run-stop').disabled && /^Idle/.test(document.getElementById('run-status').textContent) &&
      document.getElementById('offline').hidden, null, { timeout: 2000 });
    console.log(`true state shown ${Date.now() - up} ms after the restarted server listened`);
    assert.equal(await page.evaluate(() => performance.getEntriesByType('navigation').length), loads, 'no reload');
    // The old question cannot be answered (the new server holds none); the
    // page's token is the new server's: its own change goes through.
    assert.equal((await post(server.base, '/api/answer', { id: old.id, yes: true })).status, 409);
    const reset = await page.evaluate(() => api('/api/reset', { scenario: '', seed: 1, speed: 1 }).then(() => 'ok', (e) => e.message));
    assert.equal(reset, 'ok', 'a change from the page is accepted after the restart');
  } finally {
    await browser.close();
    await server.stop();
  }
});

test('eight tabs of one browser all load and all get the question', { timeout: 180000 }, async () => {
  const modelDir = path.join(tempDir('tabs'), 'model');
  const server = await startServer(modelDir);
  await learnCareful(server.base);
  const browser = await launchBrowser();
  try {
    const pages = [browser.page];
    for (let i = 1; i < 8; ++i) pages.push(await browser.context.newPage());
    // A browser opens six connections per host: a stream per tab would
    // leave the seventh tab without its state.
    await Promise.all(pages.map((p) => p.goto(server.url)));
    for (const [i, p] of pages.entries()) {
      await p.waitForFunction(() => document.getElementById('connection').textContent === 'live', null, { timeout: 10000 });
      assert.match(await p.locator('#task').textContent(), /trash_disposal/, `tab ${i + 1} loaded`);
    }
    assert.equal((await post(server.base, '/api/run', { scenario: 'lid_on_can', seed: 1, speed: 10 })).status, 200);
    for (const [i, p] of pages.entries()) {
      await p.waitForSelector('#question:not([hidden])', { timeout: 20000 });
      assert.ok((await p.locator('#question-text').textContent()).length > 0, `tab ${i + 1} shows the question`);
    }
    // The tab holding the stream closes: another takes it over and the
    // next question reaches the rest.
    const q = await pages[1].evaluate(() => fetch('/api/state').then((r) => r.json()).then((s) => s.question));
    await pages[0].close();
    const rest = pages.slice(1);
    await rest[0].waitForFunction(() => !document.querySelector('#answers button.answer').disabled, null, { timeout: 5000 });
    await rest[0].click('#answers [data-answer="no"]');
    for (const [i, p] of rest.entries())
      await p.waitForFunction((id) => window.ilbertShownQuestion !== undefined && window.ilbertShownQuestion !== id &&
        !document.getElementById('question').hidden, q.id, { timeout: 20000 })
        .catch((e) => { throw new Error(`tab ${i + 2} after the leader closed: ${e.message}`); });
    // The visible question is the server's, in every tab.
    const id = (await rest[0].evaluate(() => fetch('/api/state').then((r) => r.json()))).question.id;
    for (const p of rest)
      await p.waitForFunction((want) => window.ilbertShownQuestion === want, id, { timeout: 5000 });
  } finally {
    await browser.close();
    await server.stop();
  }
});
