#!/usr/bin/env node
// Browser test of `facetoon serve`: Debian's chromium, headless, driven by
// playwright-core (no browser download). Loads the page, uploads the sample
// photo, moves the happiness slider with the keyboard and checks that the
// preview's pixels change, drags one landmark and checks the server took it,
// exports a GIF and decodes it (header + ImageDecoder frame count).
// Usage: node studio.test.js FACETOON SAMPLE.png [SCREENSHOT.png]
// Exit 0 pass, 1 fail, 77 skip (no playwright-core, chromium or sample).
'use strict';
const { spawn } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');

const T0 = Date.now();
const CHROMIUM = '/usr/bin/chromium';
const SKIP = 77;
const [facetoon, sample, shot] = process.argv.slice(2);

function skip(why) {
  console.log('SKIP: ' + why);
  process.exit(SKIP);
}
let chromiumApi;
try {
  chromiumApi = require('playwright-core').chromium;
} catch (e) {
  skip('playwright-core is not installed (scripts/setup.sh runs npm ci in tests/browser)');
}
if (!fs.existsSync(CHROMIUM)) skip(CHROMIUM + ' is missing (apt-get install chromium)');
if (!facetoon || !sample) {
  console.error('usage: node studio.test.js FACETOON SAMPLE.png [SCREENSHOT.png]');
  process.exit(1);
}
if (!fs.existsSync(sample)) skip('sample photo ' + sample + ' is missing (scripts/setup.sh)');

function check(cond, what) {
  if (!cond) throw new Error('check failed: ' + what);
  console.log('ok: ' + what + ' (' + ((Date.now() - T0) / 1000).toFixed(1) + ' s)');
}

// Start the server on a free loopback port; resolve with its URL.
function startServer() {
  return new Promise((resolve, reject) => {
    const srv = spawn(facetoon, ['serve', '--port', '0', '--host', '127.0.0.1'],
                      { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error('the server printed no URL in 20 s')), 20000);
    srv.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) { clearTimeout(timer); resolve({ srv, url: m[0] }); }
    });
    srv.on('exit', (code) => { clearTimeout(timer); reject(new Error('server exited with ' + code)); });
  });
}

async function main() {
  const { srv, url } = await startServer();
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'facetoon-chromium-'));
  const downloads = fs.mkdtempSync(path.join(os.tmpdir(), 'facetoon-dl-'));
  let ctx;
  const hardStop = setTimeout(() => { console.error('FAIL: the test took over 120 s'); process.exit(1); }, 120000);
  try {
    ctx = await chromiumApi.launchPersistentContext(profile, {
      executablePath: CHROMIUM,
      headless: true,
      acceptDownloads: true,
      downloadsPath: downloads,
      viewport: { width: 1360, height: 860 },
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
             '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    });
    const page = ctx.pages()[0] || await ctx.newPage();
    const external = [];
    page.on('request', (r) => { if (!r.url().startsWith(url) && !r.url().startsWith('blob:') && !r.url().startsWith('data:')) external.push(r.url()); });
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(String(e)));

    await page.goto(url);
    check(await page.title() === 'facetoon studio', 'the page loads');
    check(await page.locator('label[for=s-happiness]').count() === 1, 'the happiness slider is labelled');

    // Upload the sample photo.
    await page.setInputFiles('#file', sample);
    await page.waitForFunction(() => Number(document.getElementById('preview').dataset.frames || 0) >= 1,
                               null, { timeout: 30000 });
    check(await page.locator('#points circle').count() === 68, 'the 68 landmarks are drawn');
    check(await page.locator('#alert').isHidden(), 'no error message');

    // Pixels of the preview image (decoded by the browser), kept in the page.
    const pixels = (slot) => page.evaluate((k) => {
      const img = document.getElementById('preview');
      const c = document.createElement('canvas');
      c.width = img.naturalWidth; c.height = img.naturalHeight;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      window[k] = g.getImageData(0, 0, c.width, c.height).data;
      return window[k].length;
    }, slot);
    const frames = () => page.evaluate(() => Number(document.getElementById('preview').dataset.frames));
    const idle = () => page.waitForFunction(() => !document.querySelector('#timing').dataset.busy, null, { timeout: 10000 });
    const before = await pixels('__before');
    const n0 = await frames();

    // Move the happiness slider with the keyboard: 20 steps of 0.05 = 1.0.
    await page.focus('#s-happiness');
    for (let i = 0; i < 20; i++) await page.keyboard.press('ArrowRight');
    check(await page.inputValue('#s-happiness') === '1', 'the happiness slider moved to 1');
    await page.waitForFunction((n) => Number(document.getElementById('preview').dataset.frames) > n &&
                                      document.getElementById('preview').dataset.params.includes('happiness=1&'),
                               n0, { timeout: 20000 });
    await idle();
    const after = await pixels('__after');
    // A smile moves the mouth and cheeks: count the pixels that changed by
    // more than 24 levels in some channel (JPEG noise stays well below).
    const changed = await page.evaluate(() => {
      const p = window.__before, q = window.__after;
      let n = 0;
      for (let i = 0; i < p.length; i += 4)
        if (Math.max(Math.abs(p[i] - q[i]), Math.abs(p[i + 1] - q[i + 1]), Math.abs(p[i + 2] - q[i + 2])) > 24) n++;
      return n;
    });
    check(before === after && changed > 300,
          `the preview changes with happiness (${changed} pixels changed by > 24 levels)`);

    // Drag landmark 8 (the chin) 12 px left and 6 px down.
    const face0 = await page.evaluate(() => window.ftStudio.face().landmarks[8]);
    const circle = page.locator('#points circle[data-index="8"]');
    const b = await circle.boundingBox();
    const scale = await page.evaluate(() => document.getElementById('points').getScreenCTM().a);
    const put = page.waitForResponse((r) => r.url().endsWith('/landmarks') && r.request().method() === 'PUT');
    await page.mouse.move(b.x + b.width / 2, b.y + b.height / 2);
    await page.mouse.down();
    await page.mouse.move(b.x + b.width / 2 - 6 * scale, b.y + b.height / 2 + 3 * scale, { steps: 3 });
    await page.mouse.move(b.x + b.width / 2 - 12 * scale, b.y + b.height / 2 + 6 * scale, { steps: 3 });
    await page.mouse.up();
    const res = await put;
    check(res.status() === 200, 'PUT landmarks answered 200');
    const moved = (await res.json()).landmarks[8];
    const dx = moved[0] - face0[0], dy = moved[1] - face0[1];
    check(Math.abs(dx + 12) < 2.5 && Math.abs(dy - 6) < 2.5,
          `landmark 8 (chin) moved by (${dx.toFixed(1)}, ${dy.toFixed(1)}) px on the server`);

    // Play: frames of the looping animation (t advancing) until paused.
    const nPlay = await frames();
    await page.click('#play');
    await page.waitForFunction((n) => Number(document.getElementById('preview').dataset.frames) >= n + 5 &&
                                      /(^|&)t=/.test(document.getElementById('preview').dataset.params),
                               nPlay, { timeout: 20000 });
    check(await page.getAttribute('#play', 'aria-pressed') === 'true', 'play runs the animation (t frames)');
    await page.keyboard.press('Space');   /* the focused button pauses it */
    check(await page.getAttribute('#play', 'aria-pressed') === 'false' &&
          await page.textContent('#play') === 'Play', 'the keyboard pauses it');
    await idle();

    if (shot) {
      await idle();
      await page.screenshot({ path: shot, fullPage: true });
      console.log('screenshot: ' + shot);
    }

    // Export a 1 s GIF; the browser downloads it.
    await page.selectOption('#format', 'gif');
    await page.fill('#duration', '1');
    const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }), page.click('#export')]);
    check(dl.suggestedFilename() === 'facetoon.gif', 'the export downloads as facetoon.gif');
    const file = path.join(downloads, 'got.gif');
    await dl.saveAs(file);
    const gif = fs.readFileSync(file);
    check(gif.slice(0, 6).toString('latin1') === 'GIF89a', `the download is a GIF (${gif.length} bytes)`);
    const dec = await page.evaluate(async (b64) => {
      const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      const d = new ImageDecoder({ data: bytes, type: 'image/gif' });
      await d.tracks.ready;
      await d.completed;
      const f = await d.decode({ frameIndex: 0 });
      return { frames: d.tracks.selectedTrack.frameCount, w: f.image.displayWidth, h: f.image.displayHeight };
    }, gif.toString('base64'));
    const face = await page.evaluate(() => window.ftStudio.face());
    check(dec.w === face.width && dec.h === face.height && dec.frames > 1,
          `the GIF decodes: ${dec.w}x${dec.h}, ${dec.frames} frames`);
    // A photo without a face: the page says so clearly.
    const grey = await page.evaluate(() => {
      const c = document.createElement('canvas');
      c.width = 160; c.height = 120;
      const g = c.getContext('2d');
      const grad = g.createLinearGradient(0, 0, 160, 0);
      grad.addColorStop(0, '#444'); grad.addColorStop(1, '#bbb');
      g.fillStyle = grad; g.fillRect(0, 0, 160, 120);
      return c.toDataURL('image/png').split(',')[1];
    });
    // The previous session is deleted only once a new face is found: it
    // stays, with its edits, and the page still shows it.
    const prevId = face.id;
    await page.setInputFiles('#file', { name: 'wall.png', mimeType: 'image/png', buffer: Buffer.from(grey, 'base64') });
    await page.waitForSelector('#alert:not([hidden])', { timeout: 20000 });
    const alertText = await page.textContent('#alert');
    const kept = await page.evaluate(async (id) => ({
      get: (await fetch('/api/faces/' + id)).status,
      shown: window.ftStudio.face() && window.ftStudio.face().id === id,
      editor: !document.getElementById('editor').hidden,
      preview: getComputedStyle(document.getElementById('preview')).display !== 'none',
    }), prevId);
    check(/No face found/.test(alertText) && /previous photo is still loaded/.test(alertText) &&
          kept.get === 200 && kept.shown && kept.editor && kept.preview &&
          await page.locator('#export').isEnabled(),
          'a photo without a face: "' + alertText.slice(0, 40) + '...", the previous session kept (GET ' + kept.get + ')');
    check(external.length === 0, 'no request left the server (' + external.join(', ') + ')');
    check(pageErrors.length === 0, 'no script errors (' + pageErrors.join('; ') + ')');
    console.log('PASS');
  } finally {
    clearTimeout(hardStop);
    if (ctx) await ctx.close().catch(() => {});
    srv.kill('SIGTERM');
    fs.rmSync(profile, { recursive: true, force: true });
    fs.rmSync(downloads, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (e) => { console.error('FAIL: ' + e.message); process.exit(1); });
