// The browser tests' harness: `vl3 serve` as a child on 127.0.0.1 (its URL read from its first
// line, bounded), Debian's Chromium through playwright-core (never a downloaded browser), and a
// bounded wait on a page.
import {spawn} from 'node:child_process';
import {mkdtempSync, mkdirSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';
import {chromium} from 'playwright-core';

export const vl3 = process.env.VL3_BINARY;
export const screenshots = process.env.VL3_SCREENSHOTS || mkdtempSync(join(tmpdir(), 'vl3-shots-'));
mkdirSync(screenshots, {recursive: true});

// Starts `vl3 serve ARGS --listen 127.0.0.1:0`; resolves with {server, url} (bounded: 60 s).
export function startServer(args) {
  return new Promise((resolve, reject) => {
    const server = spawn(vl3, ['serve', ...args, '--listen', '127.0.0.1:0'], {stdio: ['ignore', 'pipe', 'pipe']});
    let output = '', errors = '';
    const timer = setTimeout(() => reject(new Error('vl3 serve printed no URL: ' + errors)), 60000);
    server.stderr.on('data', (d) => { errors += d; });
    server.stdout.on('data', (d) => {
      output += d;
      const match = output.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[A-Za-z0-9_.~-]+/);
      if (match) {
        clearTimeout(timer);
        resolve({server, url: match[0]});
      }
    });
    server.on('exit', (code) => reject(new Error(`vl3 serve exited ${code}: ${errors}`)));
  });
}

export function launchBrowser() {
  return chromium.launch({
    executablePath: '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

// Waits (bounded) until `predicate` holds in `page`.
export async function until(page, predicate, arg, timeout = 20000) {
  await page.waitForFunction(predicate, arg, {timeout, polling: 20});
}
