// A 2x2 display wall in Debian's Chromium: four /wall pages (one a tile) and one viewer page that
// drives the camera, against `vl3 serve --wall` on 127.0.0.1. After a drag every tile shows the
// same frame; the tiles are the still's pixels with the bezels left out; a tile that closes holds
// the others up for at most the wall's timeout. Screenshots go to $VL3_SCREENSHOTS.
import {test, before, after} from 'node:test';
import assert from 'node:assert/strict';
import {join} from 'node:path';
import {screenshots, startServer, launchBrowser, until} from './harness.mjs';

const tile = {width: 200, height: 150}, bezel = {x: 24, y: 16};
const timeoutSeconds = 1;
const scene = ['--input', 'synthetic:marschner-lobb:64', '--step', '1', '--backend', 'tbb', '--still', 'png',
               '--wall', '2x2', '--tile', `${tile.width}x${tile.height}`, '--bezel', `${bezel.x},${bezel.y}`,
               '--wall-timeout', String(timeoutSeconds)];
const addresses = ['0,0', '1,0', '0,1', '1,1'];

let server, url, browser, controller;
const tiles = [];

const wallState = (page) => page.evaluate(() => window.vl3wall);

before(async () => {
  ({server, url} = await startServer(scene));
  browser = await launchBrowser();
  const token = new URL(url).searchParams.get('token');
  for (const address of addresses) {
    const page = await browser.newPage({viewport: tile});
    page.on('pageerror', (e) => console.error(`tile ${address} page error:`, e.message));
    await page.goto(new URL(`/wall?token=${token}&tile=${address}`, url).href);
    tiles.push(page);
  }
  controller = await browser.newPage({viewport: {width: 1100, height: 700}});
  controller.on('pageerror', (e) => console.error('viewer page error:', e.message));
  await controller.goto(url);
  for (const page of tiles) await until(page, () => window.vl3wall && window.vl3wall.shown >= 0, undefined, 30000);
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
});

// A drag on the viewer's canvas; resolves with the seq of its last camera message.
async function drag(dx, dy) {
  const box = await controller.locator('#view').boundingBox();
  const x = box.x + box.width / 2, y = box.y + box.height / 2;
  await controller.mouse.move(x, y);
  await controller.mouse.down();
  for (let i = 1; i <= 10; ++i) {
    await controller.mouse.move(x + dx * i, y + dy * i);
    await controller.waitForTimeout(16);
  }
  await controller.mouse.up();
  return controller.evaluate(() => window.vl3.seq);
}

// The still that reflects the viewer's input `seq` (its frame's seq), then every open tile showing
// that very frame.
async function stillOnEveryTile(pages, seq, timeout = 15000) {
  await until(controller, (s) => {
    const h = window.vl3.lastHeader;
    return h && h.quality === 'still' && h.input_seq >= s;
  }, seq, timeout);
  const still = await controller.evaluate(() => window.vl3.lastHeader.seq);
  for (const page of pages) await until(page, (k) => window.vl3wall.shown >= k, still, timeout);
  return {still, shown: await Promise.all(pages.map(async (page) => (await wallState(page)).shown))};
}

test('after a drag all four tiles show the same frame', async () => {
  const seq = await drag(14, 4);
  const {still, shown} = await stillOnEveryTile(tiles, seq);
  assert.ok(shown.every((s) => s === still), `the tiles show frames ${shown.join(', ')}, the still is ${still}`);
  for (let i = 0; i < tiles.length; ++i)
    await tiles[i].screenshot({path: join(screenshots, `wall-tile-${addresses[i].replace(',', '-')}.png`)});
  await controller.screenshot({path: join(screenshots, 'wall-controller.png')});
});

test('the tiles are the still with the bezels left out', async () => {
  // The still of the same view, whole, read in the controller's page; each tile's canvas must
  // equal its crop, at the tile's place past the bezels (exact: both are PNG).
  const token = new URL(url).searchParams.get('token');
  const crops = await controller.evaluate(async ({token, tile, bezel}) => {
    const blob = await (await fetch(`/snapshot.png?token=${token}`)).blob();
    const bitmap = await createImageBitmap(blob);
    const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
    const g = canvas.getContext('2d');
    g.drawImage(bitmap, 0, 0);
    const out = {size: [bitmap.width, bitmap.height], tiles: []};
    for (const [c, r] of [[0, 0], [1, 0], [0, 1], [1, 1]])
      out.tiles.push(Array.from(g.getImageData(c * (tile.width + bezel.x), r * (tile.height + bezel.y),
                                                tile.width, tile.height).data));
    return out;
  }, {token, tile, bezel});
  assert.deepEqual(crops.size, [2 * tile.width + bezel.x, 2 * tile.height + bezel.y]);
  for (let i = 0; i < tiles.length; ++i) {
    const pixels = await tiles[i].evaluate(() => {
      const c = document.getElementById('tile');
      return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);
    });
    assert.equal(pixels.length, crops.tiles[i].length, `tile ${addresses[i]} has the wrong size`);
    let differing = 0;
    for (let k = 0; k < pixels.length; ++k) if (pixels[k] !== crops.tiles[i][k]) ++differing;
    assert.equal(differing, 0, `tile ${addresses[i]}: ${differing} channel values differ from the still's crop`);
  }
});

test('a tile that closes holds the others up for at most the timeout', async () => {
  await tiles[3].close();
  const started = Date.now();
  const seq = await drag(-12, 3);
  const open = tiles.slice(0, 3);
  const {still, shown} = await stillOnEveryTile(open, seq);
  const waited = (Date.now() - started) / 1000;
  assert.ok(shown.every((s) => s === still), `the open tiles show frames ${shown.join(', ')}, the still is ${still}`);
  // The drag itself takes about 0.3 s and the still follows 0.15 s after it; a closed tile is
  // dropped at once, and even one that hung would cost at most the timeout.
  assert.ok(waited < 0.3 + 0.15 + timeoutSeconds + 2, `the open tiles took ${waited} s`);
  const stats = await wallState(open[0]);
  assert.ok(stats.swaps >= 2);
});
