// How soon the page shows the server's state (issue 27: "state drawn within
// 150 ms of load"): from navigation start to the first animation frame
// after the page drew /api/state (the mark 'ilbert-state-drawn' the page
// sets), over fresh loads of the Run page of a learned model (the first
// load, which finds nothing in the browser's cache, is printed apart). The figure is
// printed and recorded in docs/web.md and docs/performance.md; the test
// asserts only a hang bound, since the machine running it is shared.
import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';

import { launchBrowser, learnCareful, median, percentile, startServer, tempDir } from './support.mjs';

const LOADS = 15;

test('the state is drawn soon after load', { timeout: 180000 }, async () => {
  const server = await startServer(path.join(tempDir('load'), 'model'));
  await learnCareful(server.base);
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    const drawn = [], state = [];
    let cold = null;
    // The first load warms the browser's cache of the page's files, as any
    // visit after the first finds them.
    for (let i = 0; i <= LOADS; ++i) {
      await page.goto('about:blank');
      await page.goto(`${server.url}#run`);
      const ms = await page.waitForFunction(() => {
        const m = performance.getEntriesByName('ilbert-state-drawn')[0];
        return m ? m.startTime : null;
      }, null, { timeout: 10000 }).then((h) => h.jsonValue());
      // What of it was the state's request (its answer's end, from navigation start).
      const req = await page.evaluate(() => {
        const r = performance.getEntriesByType('resource').find((e) => e.name.endsWith('/api/state'));
        return r ? r.responseEnd : null;
      });
      assert.ok(await page.locator('#tree li').count() > 1, 'the tree is drawn');
      if (i === 0) { cold = ms; continue; }
      drawn.push(ms);
      if (req !== null) state.push(req);
    }
    const fmt = (x) => x.toFixed(0);
    console.log(`state drawn after load over ${LOADS} loads: median ${fmt(median(drawn))} ms, p90 ${fmt(percentile(drawn, 0.9))} ms, ` +
      `max ${fmt(Math.max(...drawn))} ms; /api/state answered at median ${fmt(median(state))} ms; the first load (nothing cached) ${fmt(cold)} ms`);
    assert.ok(median(drawn) < 5000, `state drawn ${median(drawn)} ms after load: the page hangs`);
  } finally {
    await browser.close();
    await server.stop();
  }
});
