// The scenario a person goes through (issue 14): record three
// demonstrations, learn, run lid_on_can, answer the dialogue by clicking
// until the trash is in the can; the model on disk holds the changes and
// survives a kill -9; undo from the History page. Prints the
// question-to-visible latency and how the live view kept up with 30 Hz.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import { decide, launchBrowser, median, notPlain, percentile, pictureDifference, screenshot, startServer, styleDifference, tempDir, waitForPicture } from './support.mjs';

async function waitFor(fn, what, timeoutMs = 60000) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error('timed out waiting for ' + what);
    await new Promise((r) => setTimeout(r, 50));
  }
}

const state = (page) => page.evaluate(() => fetch('/api/state').then((r) => r.json()));

/// Yes/No from the keyboard alone: Tab to the button, Enter.
async function pressWithKeyboard(page, answer) {
  for (let i = 0; i < 40; ++i) {
    await page.keyboard.press('Tab');
    const at = await page.evaluate(() => document.activeElement && document.activeElement.dataset.answer);
    if (at === answer) return page.keyboard.press('Enter');
  }
  throw new Error(`Tab never reached the ${answer} button`);
}

/// Answers every question by clicking (Yes/No by keyboard), as the person would, until the run
/// ends. The first question is also looked at on the Run page (the failing
/// condition marked in the tree) and photographed when `shots`.
async function answerUntilEnd(page, shots) {
  const seen = [];
  let sawFailedMark = false;
  for (;;) {
    const which = await waitFor(async () => {
      if (await page.locator('#question').isVisible()) return 'question';
      const s = await state(page);
      return s.run.running ? null : 'ended';
    }, 'a question or the end of the run', 120000);
    if (which === 'ended') break;
    const s = await state(page);
    if (!s.question) continue;  // answered in between
    const q = s.question;
    const failing = await page.locator('#failing').innerText();
    seen.push({ kind: q.kind, text: q.text, failing });
    // Words for people: what is visible of the question (its details
    // closed) and the facts line hold no identifier and no long number.
    await page.waitForFunction((id) => !!document.querySelector('#question-text') &&
      document.getElementById('question-text').textContent.length > 0, q.id);
    const visible = await page.locator('#question').innerText();
    assert.deepEqual(notPlain(visible, s.pipeline), [], `the question speaks plainly: ${visible}`);
    const sees = await page.locator('#facts').innerText();
    assert.deepEqual(notPlain(sees, s.pipeline), [], `the facts line speaks plainly: ${sees}`);
    if (q.kind === 'confirm' || q.kind === 'succeeded' || q.kind === 'contradiction') {
      const diff = await styleDifference(page, '[data-answer="yes"]', '[data-answer="no"]');
      assert.deepEqual(diff, [], 'Yes and No look alike');
    }
    if (q.kind === 'choose') {
      // Every action of the task is offered; the robot's guess is marked as one.
      for (const a of s.pipeline.actions) assert.ok(await page.locator(`#answers [data-answer="${a.name}"]`).count(), `${a.name} offered`);
      if (q.suggestion) {
        const row = page.locator('#answers .row').filter({ has: page.locator(`[data-answer="${q.suggestion}"]`) });
        assert.match(await row.innerText(), /the robot’s guess/);
        const other = s.pipeline.actions.find((a) => a.name !== q.suggestion).name;
        assert.deepEqual(await styleDifference(page, `[data-answer="${q.suggestion}"]`, `[data-answer="${other}"]`), [], 'the guess is not the default');
      }
    }
    // The picture of the scene beside the question: the state the robot is stuck in.
    const picture = await waitForPicture(page, 'question-picture', (g) => g.tick === s.run.tick.tick, 'the picture beside the question');
    assert.ok(picture.shown, 'the picture of the scene is beside the question');
    const side = await waitForPicture(page, 'question-side', (g) => g.tick === s.run.tick.tick, 'the side view beside the question');
    assert.ok(side.shown && side.width === 480 && side.height === 200, 'the side view is beside the question');
    // The identifiers are one click away.
    await page.click('#question-details button.details');
    assert.ok((await page.locator('#question-details').innerText()).includes(q.text), 'details show the engine\'s sentence');
    await page.click('#question-details button.details');
    if (!sawFailedMark) {
      // The Run page marks the failing condition in the tree.
      await page.click('#nav-run');
      await page.waitForSelector('#tree li.failed');
      const onRun = await waitForPicture(page, 'scene-picture', (g) => g.tick === s.run.tick.tick, 'the picture on the Run page');
      assert.ok(onRun.shown, 'the picture of the scene is on the Run page');
      sawFailedMark = true;
      if (shots) await screenshot(page, 'run-failing');
      await page.click('#nav-dialogue');
      if (shots) await screenshot(page, 'dialogue');
    }
    const d = decide(q, s.run.tick.scene.facts);
    if (q.kind === 'demonstrate') {
      await page.click('[data-answer="demonstrate"]');
      await page.waitForSelector('#extra-request:not([hidden])');
      // The action chosen before (not learned yet) starts the sequence.
      let show = d.show;
      if (q.words && q.words.start) {
        assert.equal(q.words.start, d.show[0], 'the demonstration starts with the action chosen');
        show = d.show.slice(1);
      }
      for (const a of show) await page.click(`#extra-actions button[data-action="${a}"]`);
      for (const e of d.keep.filter((x) => s.pipeline.entities.includes(x)))
        await page.check(`#extra-keep input[data-entity="${e}"]`);
      if (shots) await screenshot(page, 'demonstrate-extra');
      await page.click('#demo-start');
      await page.click('#demo-stop');
    } else {
      if (q.kind === 'choose' && !['none', 'done'].includes(d.button)) {
        // The info button explains the action before it is chosen.
        const row = page.locator('#answers .row').filter({ has: page.locator(`[data-answer="${d.button}"]`) });
        await row.locator('button.info').click();
        assert.ok(await row.locator('.info-text:not([hidden])').isVisible(), 'the info line is shown');
      }
      if (q.kind === 'choose') await page.click(`#answers [data-answer="${d.button}"]`);
      else await pressWithKeyboard(page, d.button);
    }
    await waitFor(async () => {
      const now = await state(page);
      return !now.question || now.question.id !== q.id;
    }, 'the answer to be taken', 120000);
    assert.ok(seen.length < 40, 'the dialogue ends');
  }
  return { seen, sawFailedMark };
}

test('demonstrate, learn, run lid_on_can and answer by clicking', { timeout: 420000 }, async () => {
  const modelDir = path.join(tempDir('scenario'), 'model');
  let server = await startServer(modelDir);
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    await page.goto(server.url);
    await page.waitForSelector('#demo-list');
    await page.waitForFunction(() => document.getElementById('connection').textContent === 'live');

    // Demonstrate: Start / Stop three times, each one demonstration.
    for (let n = 1; n <= 3; ++n) {
      await page.click('#demo-start');
      await page.click('#demo-stop');
      await page.waitForFunction((k) => document.querySelectorAll('#demo-list li[data-demo]').length === k, n);
    }
    const segments = await page.locator('#demo-list .timeline span').count();
    assert.ok(segments >= 12, `the timelines show the segmentation (${segments} segments)`);
    await screenshot(page, 'demonstrate');

    await page.click('#learn');
    await page.waitForFunction(() => /Learned/.test(document.getElementById('learn-status').textContent));
    assert.ok(fs.existsSync(path.join(modelDir, 'bt.xml')), 'Learn wrote the model folder');

    // Run lid_on_can in real time (30 Hz) and answer every question.
    await page.click('#nav-run');
    await page.selectOption('#scenario', 'lid_on_can');
    await page.fill('#seed', '1');
    await page.selectOption('#speed', '1');
    await page.click('#run-start');
    await page.waitForFunction(() => !document.getElementById('run-stop').disabled);
    const { seen, sawFailedMark } = await answerUntilEnd(page, true);

    const end = await state(page);
    assert.equal(end.run.last.outcome, 'success', `the trash is in the can: ${JSON.stringify(end.run.last)}`);
    assert.ok(seen.length >= 3, `questions were asked (${seen.length})`);
    assert.ok(seen.some((q) => /: now [\s\S]+in your demonstrations/.test(q.failing)), 'the page showed the failing condition against its learned range');
    assert.ok(sawFailedMark, 'the tree marked the failing condition');
    await page.click('#nav-run');
    await page.waitForFunction(() => /task done/.test(document.getElementById('run-status').textContent));
    await screenshot(page, 'run');

    // The model on disk holds the changes: history.jsonl, conditions.yaml, bt.xml.
    const history = fs.readFileSync(path.join(modelDir, 'history.jsonl'), 'utf8').trim().split('\n').map((l) => JSON.parse(l));
    assert.equal(history.length, end.run.last.changes, 'every change is in history.jsonl');
    assert.ok(history.some((r) => r.resolution === 'grow'), 'the tree grew from the extra demonstrations');
    const conditions = fs.readFileSync(path.join(modelDir, 'conditions.yaml'), 'utf8');
    assert.match(conditions, /move_to_lid/, 'the new actions are in conditions.yaml');
    const revision = history[history.length - 1].revision;
    assert.match(fs.readFileSync(path.join(modelDir, 'bt.xml'), 'utf8'), new RegExp(`revision ${revision}\\b`));

    // Question -> visible, over the scenario's questions.
    const lat = (await page.evaluate(() => window.ilbertMetrics)).questionLatencyMs;
    console.log(`question-to-visible latency: median ${median(lat).toFixed(1)} ms, max ${Math.max(...lat).toFixed(1)} ms over ${lat.length} questions`);
    assert.ok(lat.length >= seen.length - 1, 'every question was timed');
    assert.ok(median(lat) < 100, `median question-to-visible latency under 100 ms (${median(lat)})`);

    // The live view at 30 Hz, and at 120 Hz (more ticks than the screen has
    // frames): the refined model runs again from another start, watched on
    // the Run page. Keeping up: each drawn frame shows a tick at most a frame
    // or two old; at 120 Hz ticks are dropped, not queued behind each other.
    for (const speed of ['1', '10']) {
      await page.click('#nav-run');
      await page.evaluate(() => Object.assign(window.ilbertMetrics, { ticksReceived: 0, framesDrawn: 0, tickLagMs: [] }));
      await page.selectOption('#speed', speed);
      await page.fill('#seed', speed === '1' ? '2' : '3');
      await page.click('#run-start');
      await page.waitForFunction(() => !document.getElementById('run-stop').disabled);
      if (speed === '1') {
        // Pause and Resume while the refined tree runs (from this seed it
        // needs no question).
        await page.waitForFunction(() => fetch('/api/state').then((r) => r.json()).then((s) => s.run.tick && s.run.tick.tick > 15));
        assert.equal((await state(page)).question, undefined);
        await page.click('#run-pause');
        await page.waitForFunction(() => document.getElementById('run-pause').textContent === 'Resume');
        const at = (await state(page)).run.tick.tick;
        await new Promise((r) => setTimeout(r, 500));
        assert.equal((await state(page)).run.tick.tick, at, 'no tick while paused');
        await page.click('#run-pause');
        await page.waitForFunction((t) => fetch('/api/state').then((r) => r.json()).then((s) => s.run.tick.tick > t + 3), at);
        // The picture follows the robot: two of its ticks half a second apart differ.
        const a = await waitForPicture(page, 'scene-picture', (g) => g.tick > at + 3, 'a picture of the rerun');
        const b = await waitForPicture(page, 'scene-picture', (g) => g.tick >= a.tick + 15, 'a picture 15 ticks later');
        const moved = await pictureDifference(page, a, b);
        console.log(`scene picture: ticks ${a.tick} and ${b.tick} differ in ${moved} of ${a.width * a.height} pixels`);
        assert.ok(moved > 50, `the picture of the scene follows the robot (${moved} pixels changed)`);
      }
      // The tree follows the robot: sampled every 100 ms, the running (or
      // failing) node's box inside the tree panel's visible area.
      await page.evaluate(() => {
        window.treeSamples = { inside: 0, total: 0, overflow: false, step: 0 };
        window.treeSampler = setInterval(() => {
          const box = document.querySelector('#tree li.failed > span') || document.querySelector('#tree li.running > span');
          if (!box || document.getElementById('page-run').hidden) return;
          const panel = document.querySelector('.tree-panel');
          const r = box.getBoundingClientRect(), p = panel.getBoundingClientRect();
          const T = window.treeSamples;
          T.total++;
          if (r.top >= p.top && r.bottom <= p.bottom && r.left >= p.left && r.right <= p.right) T.inside++;
          if (panel.scrollHeight > panel.clientHeight) T.overflow = true;
          // The status line: step k of n and the current action by its label.
          if (/step \d+ of \d+: [A-Z][a-z]/.test(document.getElementById('run-status').textContent)) T.step++;
        }, 100);
      });
      await answerUntilEnd(page, false);
      const samples = await page.evaluate(() => { clearInterval(window.treeSampler); return window.treeSamples; });
      console.log(`tree follows the robot at ${speed}x: ${samples.inside} of ${samples.total} samples inside the panel (tree taller than the panel: ${samples.overflow})`);
      assert.ok(samples.total >= 5, 'the run was sampled');
      assert.ok(samples.inside >= 0.95 * samples.total, `the running node stays on screen at ${speed}x`);
      assert.ok(samples.step > 0, 'the status line says step k of n and the current action');
      const again = await state(page);
      const m = await page.evaluate(() => window.ilbertMetrics);
      const hz = 30 * Number(speed);
      console.log(`live view at ${hz} Hz: ${again.run.last.ticks} ticks run (${again.run.last.outcome}), ${m.ticksReceived} tick events received, ` +
        `${m.framesDrawn} frames drawn; tick-to-frame lag median ${median(m.tickLagMs).toFixed(1)} ms, ` +
        `p95 ${percentile(m.tickLagMs, 0.95).toFixed(1)} ms, max ${Math.max(...m.tickLagMs).toFixed(1)} ms`);
      if (hz <= 30) assert.ok(m.framesDrawn > 0.8 * again.run.last.ticks, 'at 30 Hz almost every tick is drawn');
      assert.ok(percentile(m.tickLagMs, 0.95) < 100, `the live view keeps up at ${hz} Hz`);
      assert.ok(m.framesDrawn <= m.ticksReceived, 'never more than one frame per tick');
      if (hz > 60) assert.ok(m.framesDrawn < 0.8 * again.run.last.ticks, 'ticks beyond the frame rate are dropped');
    }

    // kill -9: the changes survive; the History page shows them after a restart.
    const readHistory = () => fs.readFileSync(path.join(modelDir, 'history.jsonl'), 'utf8').trim().split('\n').map((l) => JSON.parse(l));
    const before = readHistory();
    const last = before[before.length - 1].revision;
    await server.kill9();
    server = await startServer(modelDir);
    await page.goto(server.url + '#history');
    await page.waitForSelector('#history li[data-revision]');
    const shown = await page.locator('#history li[data-revision]').count();
    assert.equal(shown, before.length, 'the history survived kill -9');
    assert.equal((await state(page)).model.revision, last, 'the restarted server resumes at the last revision');
    const changeLines = await page.locator('#history .changes li').allInnerTexts();
    assert.ok(changeLines.some((t) => /may now be -?[\d.]+ to -?[\d.]+ cm \(was (-?[\d.]+ to -?[\d.]+|about -?[\d.]+) cm\)$/.test(t)),
      `old and new ranges in centimetres: ${changeLines.join(' | ')}`);
    const pipe = (await state(page)).pipeline;
    const historyText = await page.locator('#history').innerText();
    assert.deepEqual(notPlain(historyText, pipe), [], `History speaks plainly: ${historyText}`);
    await page.locator('#history button.details').first().click();
    assert.match(await page.locator('#history .raw-changes li').first().innerText(), /: \[.+\] → \[.+\]$/, 'the raw ranges one click away');
    await page.locator('#history button.details').first().click();
    await screenshot(page, 'history');

    // Undo the last change from the History page.
    await page.click('#undo');
    await page.waitForFunction(() => /Undone/.test(document.getElementById('undo-status').textContent));
    const after = readHistory();
    assert.equal(after.length, before.length + 1);
    assert.equal(after[after.length - 1].resolution, 'undo');
    assert.equal(after[after.length - 1].undoes, last);
    await page.waitForSelector(`#history li.undone[data-revision="${last}"]`);
    await screenshot(page, 'history-undone');
  } finally {
    await browser.close();
    await server.stop();
  }
});
