// The picture of the scene (issue 27): the simulator's state rendered by the
// server as a camera image, on the Run page and beside the question on the
// Dialogue page, changing as the robot moves (two pictures of two ticks of a
// run differ by pixels, decoded in the page through a canvas).
import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';

import { launchBrowser, screenshot, startServer, tempDir } from './support.mjs';

/// The picture `id` shows now, decoded in the page (kept there by index), or
/// null while none has loaded.
function grab(page, id) {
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
function differing(page, a, b) {
  return page.evaluate(([i, j]) => {
    const x = window.grabbed[i], y = window.grabbed[j];
    let n = 0;
    for (let k = 0; k < x.length; k += 4) if (x[k] !== y[k] || x[k + 1] !== y[k + 1] || x[k + 2] !== y[k + 2]) n++;
    return n;
  }, [a.index, b.index]);
}

async function waitGrab(page, id, accept, what) {
  const end = Date.now() + 60000;
  for (;;) {
    const g = await grab(page, id);
    if (g && accept(g)) return g;
    if (Date.now() > end) throw new Error('timed out waiting for ' + what);
    await new Promise((r) => setTimeout(r, 50));
  }
}

test('the scene picture is on the Run and Dialogue pages and follows the robot', { timeout: 300000 }, async () => {
  const modelDir = path.join(tempDir('scene'), 'model');
  const server = await startServer(modelDir);
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    await page.goto(server.url);
    await page.waitForFunction(() => document.getElementById('connection').textContent === 'live');
    for (let n = 1; n <= 3; ++n) {
      await page.click('#demo-start');
      await page.click('#demo-stop');
      await page.waitForFunction((k) => document.querySelectorAll('#demo-list li[data-demo]').length === k, n);
    }
    await page.click('#learn');
    await page.waitForFunction(() => /Learned/.test(document.getElementById('learn-status').textContent));

    // The Run page shows the table before any run.
    await page.click('#nav-run');
    const idle = await waitGrab(page, 'scene-picture', () => true, 'the picture on the Run page');
    assert.equal(idle.width, 480);
    assert.equal(idle.height, 360);
    assert.ok(idle.shown, 'the picture is on screen');

    // A run: two pictures of two ticks half a second apart differ.
    await page.selectOption('#scenario', '');
    await page.fill('#seed', '1');
    await page.selectOption('#speed', '1');
    await page.click('#run-start');
    const a = await waitGrab(page, 'scene-picture', (g) => g.tick >= 10, 'a picture of tick 10');
    const b = await waitGrab(page, 'scene-picture', (g) => g.tick >= a.tick + 15, 'a picture 15 ticks later');
    const moved = await differing(page, a, b);
    console.log(`scene picture: ticks ${a.tick} and ${b.tick} differ in ${moved} of ${a.width * a.height} pixels`);
    assert.ok(moved > 50, `the picture follows the robot (${moved} pixels changed)`);
    const requests = await page.evaluate(() => performance.getEntriesByType('resource').filter((e) => e.name.includes('/api/scene.png')).length);
    console.log(`scene picture: ${requests} pictures loaded so far`);
    await page.click('#run-stop');
    await page.waitForFunction(() => document.getElementById('run-stop').disabled);

    // A question: the picture beside it on the Dialogue page.
    await page.selectOption('#scenario', 'lid_on_can');
    await page.click('#run-start');
    await page.waitForSelector('#question:not([hidden])', { timeout: 120000 });
    assert.equal(await page.evaluate(() => location.hash), '#dialogue');
    const q = await waitGrab(page, 'question-picture', () => true, 'the picture beside the question');
    assert.ok(q.shown, 'the picture is on screen beside the question');
    assert.ok(q.tick > 0, `it shows the run's state (tick ${q.tick})`);
    assert.ok(await differing(page, idle, q) > 50, 'the picture beside the question is the state the robot is stuck in');
    await screenshot(page, 'dialogue-scene');
    await page.click('#nav-run');
    await page.click('#run-stop');
  } finally {
    await browser.close();
    await server.stop();
  }
});
