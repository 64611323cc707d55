// Live capture on the Demonstrate page (issue 27): a camera pipeline whose
// camera plays frames rendered by synthetic_rgbd (an image sequence played
// at its frame rate, as a camera sends them). The person presses Start,
// sees the camera's frames in the preview, presses Stop once the task is
// shown, and the take is listed with its segmentation like a synthesised
// demonstration. The HTTP side, errors and `learn` on the folder:
// tests/unit/test_web_capture.cpp.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import { CLI, SOURCE, launchBrowser, screenshot, startServer, tempDir } from './support.mjs';

/// pipelines/trash_disposal_rgbd.yaml, as text, with its demo source
/// rendering at half size (`render`) or replaced by `camera` (camera_rgbd's
/// params block, YAML indented for its place). The markers move to the
/// extractor, which shared them with the renderer through an anchor.
function rgbdPipeline({ camera } = {}) {
  let text = fs.readFileSync(path.join(SOURCE, 'pipelines', 'trash_disposal_rgbd.yaml'), 'utf8')
    .replace('world: worlds/tabletop_trash.yaml', `world: ${path.join(SOURCE, 'pipelines', 'worlds', 'tabletop_trash.yaml')}`)
    .replace('  per_participant: 3', '  per_participant: 1');
  if (!camera) return text.replace('      dictionary: &dictionary', '      camera: {scale: 0.5}\n      dictionary: &dictionary');
  const markers = /      markers: &markers\n((?: {8}.*\n)+)/.exec(text)[1];
  return text.replace(/  demos:\n    plugin: synthetic_rgbd[\s\S]*?(?=  extractor:)/, `  demos:\n    plugin: camera_rgbd\n    params:\n${camera}`)
    .replace('dictionary: *dictionary', 'dictionary: DICT_4X4_50')
    .replace('markers: *markers\n', `markers:\n${markers}`);
}

function findRecording(dir) {
  for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
    const p = path.join(dir, e.name);
    if (e.isDirectory() && fs.existsSync(path.join(p, 'meta.yaml'))) return p;
    if (e.isDirectory()) { const r = findRecording(p); if (r) return r; }
  }
  return null;
}

test('Start and Stop record from the camera with a live preview', { timeout: 300000 }, async () => {
  const dir = tempDir('capture');
  fs.writeFileSync(path.join(dir, 'render.yaml'), rgbdPipeline());
  execFileSync(CLI, ['demos', path.join(dir, 'render.yaml'), '--out', path.join(dir, 'rendered'), '--participants', '1', '--seed', '3'], { stdio: 'ignore' });
  const rec = findRecording(path.join(dir, 'rendered'));
  const meta = fs.readFileSync(path.join(rec, 'meta.yaml'), 'utf8');
  const frames = Number(/^frames: (\d+)$/m.exec(meta)[1]);
  const camera = /^camera:\n((?: {2}.*\n?)+)/m.exec(meta)[1].trimEnd().split('\n').map((l) => '      ' + l.trim()).join('\n');
  // The take is the first two actions of the demonstration (a short test;
  // the whole task, learned from, is tests/unit/test_web_capture.cpp's):
  // its annotation is theirs, and the person presses Stop after them.
  const rows = fs.readFileSync(path.join(rec, 'labels.csv'), 'utf8').trim().split('\n');
  fs.writeFileSync(path.join(dir, 'take_labels.csv'), rows.slice(0, 3).join('\n') + '\n');
  const shown = rows.slice(1, 3).map((l) => l.split(','));
  const needed = Number(shown[1][1]) + 1;
  assert.ok(needed < frames);
  fs.writeFileSync(path.join(dir, 'camera.yaml'), rgbdPipeline({
    camera: `      color: ${path.join(rec, 'color', '%06d.png')}\n      depth: ${path.join(rec, 'depth', '%06d.png')}\n` +
      `      labels: ${path.join(dir, 'take_labels.csv')}\n      fps: 30\n      camera:\n${camera.replace(/^ {6}/gm, '        ')}\n`,
  }));

  const server = await startServer(path.join(dir, 'model'), [], path.join(dir, 'camera.yaml'));
  const browser = await launchBrowser();
  const { page } = browser;
  try {
    await page.goto(server.url);
    await page.waitForFunction(() => document.getElementById('connection').textContent === 'live');
    assert.ok(await page.locator('#demo-live').isHidden(), 'no preview before Start');
    const t0 = Date.now();
    await page.click('#demo-start');
    // The camera's frames in the preview, one after another.
    await page.waitForFunction(() => {
      const img = document.getElementById('demo-preview');
      return !document.getElementById('demo-live').hidden && img.complete && img.naturalWidth > 0;
    }, null, { timeout: 10000 });
    assert.equal(await page.evaluate(() => document.getElementById('demo-preview').naturalWidth), 480);
    const first = await page.evaluate(() => document.getElementById('demo-preview').src);
    await page.waitForFunction((f) => document.getElementById('demo-preview').src !== f, first, { timeout: 10000 });
    assert.match(await page.locator('#demo-status').textContent(), /^Recording from the camera: [0-9.]+ s \([0-9]+ frames\)/);
    assert.ok(await page.locator('#demo-stop').isEnabled());
    assert.equal(await page.locator('#demo-list li[data-demo]').count(), 0, 'nothing listed before Stop');
    await page.waitForFunction((n) => window.ilbertMetrics.takeFrames >= n / 2, needed, { timeout: 60000 });
    await screenshot(page, 'demonstrate-camera');
    // The actions are shown: Stop.
    await page.waitForFunction((n) => window.ilbertMetrics.takeFrames >= n, needed, { timeout: 60000 });
    await page.click('#demo-stop');
    await page.waitForSelector('#demo-list li[data-demo] .timeline span', { timeout: 120000 });
    const taken = Number(/, ([0-9]+) frames/.exec(await page.locator('#demo-list li[data-demo] .name').textContent())[1]);
    console.log(`camera take of ${taken} frames: Start to listed ${((Date.now() - t0) / 1000).toFixed(1)} s`);
    assert.ok(taken >= needed && taken < frames, 'ended by Stop');
    assert.ok(await page.locator('#demo-live').isHidden(), 'the preview goes with the take');
    const titles = await page.locator('#demo-list li[data-demo] .timeline span').evaluateAll((s) => s.map((x) => x.title));
    assert.equal(titles.length, 2, 'one segment per action shown');
    assert.match(titles[0], /^Move to the trash: frames 0–/);
    assert.match(titles[1], /^Grasp the trash: frames /);
    assert.match(await page.locator('#demo-list li[data-demo] .name').textContent(), /from the camera, [0-9.]+ s/);
    assert.ok(await page.locator('#learn').isEnabled());
  } finally {
    await browser.close();
    await server.stop();
  }
});
