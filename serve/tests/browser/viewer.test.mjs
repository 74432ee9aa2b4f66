// The viewer end to end in Debian's Chromium (playwright-core, executablePath /usr/bin/chromium;
// no downloaded browser) against `vl3 serve` on 127.0.0.1: the page shows the volume, a mouse or
// touch drag turns it and a still follows, a transfer-function edit changes it, and Save scene
// reproduces the view with `vl3 render`. Screenshots go to $VL3_SCREENSHOTS. Run by ctest (label browser).
import {test, before, after} from 'node:test';
import assert from 'node:assert/strict';
import {execFileSync} from 'node:child_process';
import {mkdtempSync, readFileSync, writeFileSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';
import {vl3, screenshots, startServer, launchBrowser, until as untilIn} from './harness.mjs';

const work = mkdtempSync(join(tmpdir(), 'vl3-browser-'));
const scene = ['--input', 'synthetic:marschner-lobb:64', '--size', '480x360', '--step', '1', '--backend', 'tbb'];

let server, url, browser, page;

const until = (predicate, arg, timeout) => untilIn(page, predicate, arg, timeout);

// The canvas's pixels that are not the background (black): the volume shows.
async function coveredPixels() {
  return page.evaluate(() => {
    const view = document.getElementById('view');
    const data = view.getContext('2d').getImageData(0, 0, view.width, view.height).data;
    let covered = 0;
    for (let i = 0; i < data.length; i += 4) if (data[i] + data[i + 1] + data[i + 2] > 30) ++covered;
    return covered;
  });
}

async function canvasHash() {
  return page.evaluate(() => {
    const view = document.getElementById('view');
    const data = view.getContext('2d').getImageData(0, 0, view.width, view.height).data;
    let hash = 0;
    for (let i = 0; i < data.length; i += 7) hash = (hash * 31 + data[i]) >>> 0;
    return hash;
  });
}

// Frames counted so far, and the newest still's seq.
const frames = () => page.evaluate(() => window.vl3.frames);

before(async () => {
  ({server, url} = await startServer(scene));
  browser = await launchBrowser();
  page = await browser.newPage({viewport: {width: 1100, height: 700}, acceptDownloads: true});
  page.on('pageerror', (e) => console.error('page error:', e.message));
  await page.goto(url);
  // The still at the size the page asked for (its first resize settled).
  await until(() => {
    const s = window.vl3;
    return s && s.lastHeader && s.requested && s.lastHeader.quality === 'still' && s.lastHeader.codec === 'png' &&
           s.lastHeader.full_width === s.requested.width && s.lastHeader.full_height === s.requested.height;
  }, undefined, 30000);
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
});

test('the page loads and the canvas shows the volume', async () => {
  await page.screenshot({path: join(screenshots, 'viewer-loaded.png')});
  const view = await page.evaluate(() => [document.getElementById('view').width, document.getElementById('view').height]);
  const covered = await coveredPixels();
  assert.ok(covered > view[0] * view[1] * 0.05, `only ${covered} of ${view[0] * view[1]} pixels show the volume`);
  await until(() => window.vl3.lastHeader.quality === 'still');
  const stats = await page.locator('#stats').innerText();
  for (const word of ['render', 'encode', 'send', 'fps', 'bytes', 'still']) assert.ok(stats.includes(word), `stats lack ${word}: ${stats}`);
});

test('a drag turns the view and a still arrives within 500 ms of mouse-up', async () => {
  const before = await canvasHash();
  const box = await page.locator('#view').boundingBox();
  const x = box.x + box.width / 2, y = box.y + box.height / 2;
  await page.mouse.move(x, y);
  await page.mouse.down();
  for (let i = 1; i <= 15; ++i) {
    await page.mouse.move(x + 12 * i, y + 3 * i);
    await page.waitForTimeout(16);
  }
  const sentBefore = await page.evaluate(() => window.vl3.seq);
  await page.mouse.up();
  const released = Date.now();
  // The still that reflects the last camera message.
  await until((seq) => window.vl3.lastHeader.quality === 'still' && window.vl3.lastHeader.input_seq >= seq,
              sentBefore, 5000);
  const waited = Date.now() - released;
  await page.screenshot({path: join(screenshots, 'viewer-turned.png')});
  assert.notEqual(await canvasHash(), before, 'the drag did not change the image');
  assert.ok(waited <= 500, `the still came ${waited} ms after mouse-up`);
});

test('a one-finger touch drag turns the view too', async () => {
  const before = await canvasHash();
  const box = await page.locator('#view').boundingBox();
  const x = box.x + box.width / 2, y = box.y + box.height / 2;
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Emulation.setTouchEmulationEnabled', {enabled: true, maxTouchPoints: 2});
  await cdp.send('Input.dispatchTouchEvent', {type: 'touchStart', touchPoints: [{x, y}]});
  for (let i = 1; i <= 10; ++i) {
    await cdp.send('Input.dispatchTouchEvent', {type: 'touchMove', touchPoints: [{x: x - 10 * i, y: y + 4 * i}]});
    await page.waitForTimeout(16);
  }
  const sentBefore = await page.evaluate(() => window.vl3.seq);
  await cdp.send('Input.dispatchTouchEvent', {type: 'touchEnd', touchPoints: []});
  await until((seq) => window.vl3.lastHeader.quality === 'still' && window.vl3.lastHeader.input_seq >= seq,
              sentBefore, 5000);
  assert.ok(sentBefore > 0);
  assert.notEqual(await canvasHash(), before, 'the touch drag did not change the image');
  await cdp.send('Emulation.setTouchEmulationEnabled', {enabled: false});
});

test('double click re-centres on the volume and r resets the camera', async () => {
  const home = await page.evaluate(() => window.vl3.home);
  const box = await page.locator('#view').boundingBox();
  // Pan away (shift drag), then double click: the target is the volume's centre again.
  await page.keyboard.down('Shift');
  await page.mouse.move(box.x + 200, box.y + 200);
  await page.mouse.down();
  await page.mouse.move(box.x + 260, box.y + 230, {steps: 5});
  await page.mouse.up();
  await page.keyboard.up('Shift');
  const panned = await page.evaluate(() => window.vl3.camera.target);
  assert.notDeepEqual(panned, home.target, 'the shift drag did not pan');
  await page.mouse.dblclick(box.x + 200, box.y + 200);
  assert.deepEqual(await page.evaluate(() => window.vl3.camera.target), home.target);
  await page.keyboard.press('r');
  assert.deepEqual(await page.evaluate(() => window.vl3.camera), home);
  // The server shows the reset view: a still reflecting the last message.
  await until(() => window.vl3.lastHeader.quality === 'still' && window.vl3.lastHeader.input_seq === window.vl3.seq,
              undefined, 5000);
});

test('a transfer-function edit changes the image', async () => {
  const before = await canvasHash();
  const seen = await frames();
  const box = await page.locator('#tf').boundingBox();
  // A new opaque point in the middle of the range.
  await page.mouse.click(box.x + box.width * 0.55, box.y + box.height * 0.1);
  await until((n) => window.vl3.frames > n && window.vl3.lastHeader.quality === 'still', seen, 10000);
  await page.screenshot({path: join(screenshots, 'viewer-tf-edited.png')});
  assert.notEqual(await canvasHash(), before, 'the edit did not change the image');
});

test('save scene reproduces the view with vl3 render', async () => {
  // The still after everything above (the last message reflected, at the view's latest size:
  // a resize from the touch emulation may still be on its way), then the scene the button saves.
  await page.waitForTimeout(500);
  await until(() => {
    const {lastHeader: h, scene, seq} = window.vl3;
    return window.vl3.lastPng !== null && h.codec === 'png' && h.input_seq === seq &&
           `${h.full_width}x${h.full_height}` === scene.scene.size;
  });
  const download = page.waitForEvent('download');
  await page.click('#save-scene');
  const saved = join(work, 'saved-scene.json');
  await (await download).saveAs(saved);
  const still = Buffer.from(await page.evaluate(async () => {
    const bytes = new Uint8Array(await window.vl3.lastPng.arrayBuffer());
    let text = '';
    for (const b of bytes) text += String.fromCharCode(b);
    return btoa(text);
  }), 'base64');
  const rendered = join(work, 'rendered.png');
  execFileSync(vl3, ['render', saved, '--out', rendered, '--quiet'], {timeout: 60000});
  const scene = JSON.parse(readFileSync(saved, 'utf8'));
  assert.ok(scene.camera.eye && scene.transfer_function, 'the saved scene has its camera and transfer function');
  writeFileSync(join(screenshots, 'viewer-still.png'), still);
  assert.ok(readFileSync(rendered).equals(still), 'vl3 render of the saved scene differs from the still');
});
