#!/usr/bin/env node
// Browser test of `facetoon serve`: Debian's chromium, headless, driven by
// playwright-core (no browser download). Loads the page, uploads the sample
// photo, moves the happiness slider with the keyboard and checks that the
// preview's pixels change, drags one landmark and checks the server took it
// (and that the view did not move under the pointer), nudges a point with
// the keys against a slow PUT (no edit lost), plays while a slider moves
// (one frame request at a time, frames in order), uploads new photos while
// playing (a faceless one: the face kept plays on; another face: it plays
// on at once; the landmark selected stays through the faceless one and
// none is selected on the new face), exports a GIF and decodes it, then
// the failures: a faceless photo (the previous session kept), a session
// gone on the server (back to the empty page), the server stopped (upload,
// export, landmarks and play each say so; no script error).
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
    // [hidden] beats `.preview-box img { display: block }`: no broken-image
    // icon before the first frame.
    const empty = await page.evaluate(() => ({
      preview: getComputedStyle(document.getElementById('preview')).display,
      fileTab: document.getElementById('file').tabIndex,
      amount: document.getElementById('s-amount').disabled,
    }));
    check(empty.preview === 'none' && empty.fileTab === -1 && empty.amount,
          'empty page: the hidden preview is not displayed, the file input is no tab stop, the trapezoid amount is off');
    // A photo dropped beside the box must not make the browser leave the page.
    check(await page.evaluate(() => {
      const dt = new DataTransfer();
      dt.items.add(new File(['x'], 'x.png', { type: 'image/png' }));
      const ev = new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true });
      document.querySelector('header').dispatchEvent(ev);
      return ev.defaultPrevented;
    }), 'a drop outside the drop box is caught by the page');

    // Upload the sample photo.
    await page.setInputFiles('#file', sample);
    await page.waitForFunction(() => Number(document.getElementById('preview').dataset.frames || 0) >= 1,
                               null, { timeout: 30000 });
    check(await page.locator('#points circle').count() === 68, 'the 68 landmarks are drawn');
    check(await page.locator('#alert').isHidden(), 'no error message');
    check(await page.inputValue('#file') === '', 'the file input is emptied (the same file can be picked again)');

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
    const layout = () => page.evaluate(() => ({ view: document.getElementById('points').getAttribute('viewBox'),
                                                 preview: document.getElementById('preview').style.cssText }));
    const layout0 = await layout();
    const put = page.waitForResponse((r) => r.url().endsWith('/landmarks') && r.request().method() === 'PUT');
    const x0 = b.x + b.width / 2, y0 = b.y + b.height / 2;
    const x1 = x0 - 12 * scale, y1 = y0 + 6 * scale;
    await page.mouse.move(x0, y0);
    await page.mouse.down();
    await page.mouse.move(x0 - 6 * scale, y0 + 3 * scale, { steps: 3 });
    await page.mouse.move(x1, y1, { steps: 3 });
    await page.mouse.up();
    const res = await put;
    check(res.status() === 200, 'PUT landmarks answered 200');
    const moved = (await res.json()).landmarks[8];
    const dx = moved[0] - face0[0], dy = moved[1] - face0[1];
    check(Math.abs(dx + 12) < 2.5 && Math.abs(dy - 6) < 2.5,
          `landmark 8 (chin) moved by (${dx.toFixed(1)}, ${dy.toFixed(1)}) px on the server`);
    // The server's box now follows the points; the view must not (it used
    // to re-zoom, leaving the point ~63 px from the pointer).
    await idle();
    const layout1 = await layout(), b1 = await circle.boundingBox();
    const off = Math.hypot(b1.x + b1.width / 2 - x1, b1.y + b1.height / 2 - y1);
    check(layout1.view === layout0.view && layout1.preview === layout0.preview && off < 1.5,
          `after the PUT the editor and preview crops are unchanged and the point is under the pointer (${off.toFixed(1)} px)`);

    // Nudge the selected point (8) with Shift+Right three times, each a PUT
    // of its own, while every PUT takes 300 ms: a reply must not put back
    // points moved after it was sent (it used to: +10 px instead of +30).
    await page.route('**/landmarks', async (route) => {
      await new Promise((ok) => setTimeout(ok, 300));
      await route.continue();
    });
    const k0 = await page.evaluate(() => window.ftStudio.face().landmarks[8][0]);
    await page.focus('#points');
    for (let i = 0; i < 3; i++) {
      await page.keyboard.press('Shift+ArrowRight');
      await page.waitForTimeout(200);
    }
    await page.waitForFunction(() => !window.ftStudio.saving(), null, { timeout: 10000 });
    await page.unroute('**/landmarks');
    const nudged = await page.evaluate(async () => {
      const f = window.ftStudio.face();
      const srv = await (await fetch('/api/faces/' + f.id)).json();
      return { local: f.landmarks[8][0], server: srv.landmarks[8][0] };
    });
    check(Math.abs(nudged.local - k0 - 30) < 0.01 && Math.abs(nudged.server - k0 - 30) < 0.02,
          `3 x Shift+Right against a slow PUT: +${(nudged.local - k0).toFixed(1)} px on the page, ` +
          `+${(nudged.server - k0).toFixed(1)} on the server (30 expected)`);
    await idle();

    // Play: frames of the looping animation (t advancing) until paused.
    const nPlay = await frames();
    await page.click('#play');
    await page.waitForFunction((n) => Number(document.getElementById('preview').dataset.frames) >= n + 5 &&
                                      /(^|&)t=/.test(document.getElementById('preview').dataset.params),
                               nPlay, { timeout: 20000 });
    check(await page.getAttribute('#play', 'aria-pressed') === 'true', 'play runs the animation (t frames)');
    // Playing while a slider moves, frames answered after 10-80 ms at
    // random: one frame request at a time (a change used to start a second
    // loop), and the frames shown go forward in t.
    await page.route('**/frame.jpg?*', async (route) => {
      const r = await route.fetch();
      await new Promise((ok) => setTimeout(ok, 10 + Math.random() * 70));
      await route.fulfill({ response: r });
    });
    const storm = await page.evaluate(async () => {
      const realFetch = window.fetch;
      let cur = 0, max = 0;
      window.fetch = function (u) {
        if (!String(u).includes('/frame.jpg')) return realFetch.apply(this, arguments);
        max = Math.max(max, ++cur);
        return realFetch.apply(this, arguments).finally(() => { cur--; });
      };
      const el = document.getElementById('s-happiness'), img = document.getElementById('preview');
      const ts = [];
      let last = '';
      const t0 = performance.now();
      while (performance.now() - t0 < 900) {
        el.value = (Math.round(Math.random() * 40) * 0.05).toFixed(2);
        el.dispatchEvent(new Event('input'));
        if (img.dataset.params !== last) {
          last = img.dataset.params;
          const m = /(?:^|&)t=([\d.]+)/.exec(last);
          if (m) ts.push(Number(m[1]));
        }
        await new Promise((ok) => setTimeout(ok, 8));
      }
      el.value = '0.5';
      el.dispatchEvent(new Event('input'));
      window.fetch = realFetch;
      let back = 0;
      for (let i = 1; i < ts.length; i++) if (ts[i] < ts[i - 1] && ts[i - 1] - ts[i] < 1.5) back++;
      return { max, shown: ts.length, back };
    });
    check(storm.max === 1 && storm.shown >= 3 && storm.back === 0,
          `playing while a slider moves: at most ${storm.max} frame request at a time, ` +
          `${storm.shown} frames shown, ${storm.back} going back in t`);
    await page.keyboard.press('Space');   /* the focused button pauses it */
    check(await page.getAttribute('#play', 'aria-pressed') === 'false' &&
          await page.textContent('#play') === 'Play', 'the keyboard pauses it');
    await idle();   /* no delayed frame left in the route's hands */
    await page.unroute('**/frame.jpg?*');
    /* waited for, not read once: on a loaded machine the page may be idle
     * for a moment between the pause and the still's request */
    const stillShown = await page.waitForFunction(() => {
      const p = document.getElementById('preview').dataset.params || '';
      return p.includes('happiness=0.5&') && !/(^|&)t=/.test(p);
    }, null, { timeout: 10000 }).then(() => true, () => false);
    await idle();
    check(stillShown, 'after the pause the still for the last slider value is shown');

    // New photos while playing: an upload leaves playing alone (it used to
    // stop it, leaving the animation's last frame up: for good when the
    // photo failed). Two photos: one without a face (a grey ramp) and the
    // sample mirrored (another face, its frames unlike the first's).
    const grey = await page.evaluate(() => {
      const c = document.createElement('canvas');
      c.width = 160; c.height = 120;
      const g = c.getContext('2d');
      const grad = g.createLinearGradient(0, 0, 160, 0);
      grad.addColorStop(0, '#444'); grad.addColorStop(1, '#bbb');
      g.fillStyle = grad; g.fillRect(0, 0, 160, 120);
      return c.toDataURL('image/png').split(',')[1];
    });
    const mirrored = await page.evaluate(async (b64) => {
      const img = new Image();
      img.src = URL.createObjectURL(new Blob([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], { type: 'image/png' }));
      await img.decode();
      URL.revokeObjectURL(img.src);
      const c = document.createElement('canvas');
      c.width = img.naturalWidth; c.height = img.naturalHeight;
      const g = c.getContext('2d');
      g.scale(-1, 1);
      g.drawImage(img, -c.width, 0);
      return c.toDataURL('image/png').split(',')[1];
    }, fs.readFileSync(sample).toString('base64'));
    // Resolves true once `more` frames of the animation (t frames) were
    // shown after the n-th; false after 15 s.
    const playsOn = (n, more) => page.waitForFunction(([k, m]) => {
      const img = document.getElementById('preview');
      return Number(img.dataset.frames) >= k + m && /(^|&)t=/.test(img.dataset.params);
    }, [n, more], { timeout: 15000 }).then(() => true, () => false);
    const playState = () => page.evaluate(() => ({
      id: window.ftStudio.face() && window.ftStudio.face().id,
      pressed: document.getElementById('play').getAttribute('aria-pressed'),
      label: document.getElementById('play').textContent,
      alert: document.getElementById('alert').hidden ? '' : document.getElementById('alert').textContent,
    }));
    // The landmarks drawn as selected and the line that names the selection.
    const selection = () => page.evaluate(() => ({
      sel: [...document.querySelectorAll('#points circle.sel')].map((c) => Number(c.dataset.index)),
      info: document.getElementById('point-info').textContent,
    }));
    const id0 = (await playState()).id;
    await page.click('#play');
    check(await playsOn(await frames(), 3), 'play again, for the uploads');
    // The photo without a face: the face shown plays on, and the message
    // stays up (a frame of the animation is no change of the user's).
    await page.setInputFiles('#file', { name: 'wall.png', mimeType: 'image/png', buffer: Buffer.from(grey, 'base64') });
    await page.waitForSelector('#alert:not([hidden])', { timeout: 20000 });
    const onFail = await playsOn(await frames(), 5);
    const failed = await playState();
    check(onFail && failed.id === id0 && failed.pressed === 'true' && failed.label === 'Pause' &&
          /No face found/.test(failed.alert) && /previous photo is still loaded/.test(failed.alert),
          'a photo without a face uploaded while playing: the face kept plays on, Pause pressed, ' +
          'the message up ("' + failed.alert.slice(0, 30) + '...")');
    // ... and the landmark selected on it (8, dragged above) stays selected.
    const selKept = await selection();
    check(selKept.sel.length === 1 && selKept.sel[0] === 8 && /^Selected landmark 8:/.test(selKept.info),
          `a photo without a face keeps the selection: landmark ${selKept.sel.join(', ')} ("${selKept.info}")`);
    // The mirrored sample: once found, its animation plays on at once.
    await page.setInputFiles('#file', { name: 'mirrored.png', mimeType: 'image/png', buffer: Buffer.from(mirrored, 'base64') });
    await page.waitForFunction((id) => window.ftStudio.face() && window.ftStudio.face().id !== id &&
                                       !document.getElementById('editor').hidden, id0, { timeout: 30000 });
    const onNew = await playsOn(await frames(), 5);
    const found = await playState();
    // The frame shown is the new face's at its t: caught as it is shown
    // (when its number is set, the image and its parameters agree; none in
    // 10 s: null) and compared with the same frame asked for again.
    const same = onNew && await page.evaluate(async (id) => {
      const img = document.getElementById('preview');
      const grab = (im) => {
        const c = document.createElement('canvas');
        c.width = im.naturalWidth; c.height = im.naturalHeight;
        const g = c.getContext('2d');
        g.drawImage(im, 0, 0);
        return g.getImageData(0, 0, c.width, c.height).data;
      };
      const shown = await new Promise((ok) => {
        const mo = new MutationObserver(() => { mo.disconnect(); ok({ px: grab(img), params: img.dataset.params }); });
        mo.observe(img, { attributes: true, attributeFilter: ['data-frames'] });
        setTimeout(() => { mo.disconnect(); ok(null); }, 10000);
      });
      if (!shown || !/(^|&)t=/.test(shown.params)) return null;
      const q = new Image();
      q.src = URL.createObjectURL(await (await fetch('/api/faces/' + id + '/frame.jpg?' + shown.params.slice(0, -1))).blob());
      await q.decode();
      URL.revokeObjectURL(q.src);
      const px = grab(q);
      let n = 0;
      for (let i = 0; i < px.length; i += 4)
        if (Math.max(Math.abs(px[i] - shown.px[i]), Math.abs(px[i + 1] - shown.px[i + 1]), Math.abs(px[i + 2] - shown.px[i + 2])) > 24) n++;
      return { t: /(?:^|&)t=([\d.]+)/.exec(shown.params)[1], off: px.length === shown.px.length ? n : -1 };
    }, found.id);
    check(onNew && found.pressed === 'true' && found.label === 'Pause' && !found.alert && same && same.off === 0,
          'a photo with a face uploaded while playing: the new face plays on at once, Pause pressed' +
          (same ? ` (the frame shown at t=${same.t} is the new face's, ${same.off} pixels off)` : ''));
    await page.click('#play');
    await page.waitForFunction(() => !/(^|&)t=/.test(document.getElementById('preview').dataset.params || 't='),
                               null, { timeout: 10000 });
    await idle();
    check(await page.getAttribute('#play', 'aria-pressed') === 'false' && await page.textContent('#play') === 'Play',
          'paused again: the new face\'s still, Play');
    // The new face starts with no landmark selected (landmark 8 of the
    // previous face used to stay selected, and the arrow keys moved the new
    // face's point 8): none drawn as selected, the keys move nothing and
    // send nothing until N picks one.
    const selNew = await selection();
    check(selNew.sel.length === 0 && /^No landmark selected/.test(selNew.info),
          `the new face has no landmark selected ([${selNew.sel.join(', ')}], "${selNew.info}")`);
    let puts = 0;
    const countPuts = (r) => { if (r.url().endsWith('/landmarks') && r.method() === 'PUT') puts++; };
    page.on('request', countPuts);
    const pts0 = await page.evaluate(() => JSON.stringify(window.ftStudio.face().landmarks));
    await page.focus('#points');
    await page.keyboard.press('ArrowRight');
    await page.keyboard.press('Shift+ArrowUp');
    await page.waitForTimeout(400);   /* past the 150 ms before a key's PUT */
    const pts1 = await page.evaluate(() => JSON.stringify(window.ftStudio.face().landmarks));
    page.off('request', countPuts);
    check(pts1 === pts0 && puts === 0 && !(await page.evaluate(() => window.ftStudio.saving())),
          `with no landmark selected the arrow keys move no point (${puts} PUT sent)`);

    if (shot) {
      await idle();
      await page.screenshot({ path: shot, fullPage: true });
      console.log('screenshot: ' + shot);
    }
    await page.keyboard.press('n');
    const selN = await selection();
    check(selN.sel.length === 1 && selN.sel[0] === 0 && /^Selected landmark 0:/.test(selN.info),
          `N then selects landmark 0 ("${selN.info}")`);

    // A length out of range is refused by the page, by the Export button.
    let exports = 0;
    const countExports = (r) => { if (r.url().includes('/export.')) exports++; };
    page.on('request', countExports);
    await page.fill('#duration', '0');
    await page.click('#export');
    const bad = await page.evaluate(() => ({ text: document.getElementById('status').textContent,
                                             err: document.getElementById('status').classList.contains('error') }));
    check(/length must be 0\.5 to 20 s/.test(bad.text) && bad.err && exports === 0,
          'export length 0: "' + bad.text + '" by the button, nothing sent');
    page.off('request', countExports);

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
    check(!(await page.getAttribute('#status', 'class')).includes('error'), 'the export cleared the length error');
    // A photo without a face: the page says so clearly.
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

    // The session ends on the server (an eviction, a restart): the next
    // frame's 404 takes the page back to its empty state.
    await page.evaluate(async (id) => { await fetch('/api/faces/' + id, { method: 'DELETE' }); }, prevId);
    await page.fill('#s-happiness', '1');
    await page.waitForFunction(() => /session has ended/.test(document.getElementById('alert').textContent),
                               null, { timeout: 10000 });
    const gone = await page.evaluate(() => ({
      face: window.ftStudio.face(),
      editor: document.getElementById('editor').hidden,
      preview: getComputedStyle(document.getElementById('preview')).display,
      play: document.getElementById('play').disabled, exp: document.getElementById('export').disabled,
    }));
    check(gone.face === null && gone.editor && gone.preview === 'none' && gone.play && gone.exp,
          'a session gone on the server: "This session has ended", the empty page, Play and Export off');

    // The server stops. Each action says so, none throws.
    // (the preview's frame count is left from the ended session: wait for a
    // frame of the new face, and for its editor, before the server stops)
    const shownBefore = await frames();
    await page.setInputFiles('#file', sample);
    await page.waitForFunction((n) => window.ftStudio.face() && !document.getElementById('editor').hidden &&
                                      Number(document.getElementById('preview').dataset.frames) > n,
                               shownBefore, { timeout: 30000 });
    await idle();
    // A drag under way when a new face arrives ends there: its point is not
    // the new face's (it used to move and save the new face's point 8).
    {
      const c8 = await page.locator('#points circle[data-index="8"]').boundingBox();
      const gx = c8.x + c8.width / 2, gy = c8.y + c8.height / 2;
      const idA = await page.evaluate(() => window.ftStudio.face().id);
      await page.mouse.move(gx, gy);
      await page.mouse.down();
      await page.mouse.move(gx - 4, gy + 2, { steps: 2 });
      await page.setInputFiles('#file', sample);
      await page.waitForFunction((id) => window.ftStudio.face() && window.ftStudio.face().id !== id &&
                                         !document.getElementById('editor').hidden, idA, { timeout: 30000 });
      await idle();
      let dragPuts = 0;
      const countDragPuts = (r) => { if (r.url().endsWith('/landmarks') && r.method() === 'PUT') dragPuts++; };
      page.on('request', countDragPuts);
      const ptsB = await page.evaluate(() => JSON.stringify(window.ftStudio.face().landmarks));
      await page.mouse.move(gx - 30, gy + 20, { steps: 3 });
      await page.mouse.up();
      await page.waitForTimeout(400);
      page.off('request', countDragPuts);
      const ptsB1 = await page.evaluate(() => JSON.stringify(window.ftStudio.face().landmarks));
      check(ptsB1 === ptsB && dragPuts === 0,
            `a drag begun on the previous face moves no point of the new one (${dragPuts} PUT sent)`);
    }
    const exited = new Promise((ok) => srv.once('exit', ok));
    srv.kill('SIGTERM');
    await exited;
    await page.setInputFiles('#file', sample);
    await page.waitForFunction(() => /cannot be reached/.test(document.getElementById('alert').textContent),
                               null, { timeout: 10000 });
    const down = await page.evaluate(() => ({
      face: !!window.ftStudio.face(), editor: !document.getElementById('editor').hidden,
      exp: !document.getElementById('export').disabled, alert: document.getElementById('alert').textContent,
    }));
    check(down.face && down.editor && down.exp && /previous photo is still loaded/.test(down.alert),
          'upload with the server down: "' + down.alert.slice(0, 40) + '...", the previous session still shown');
    await page.click('#export');
    await page.waitForFunction(() => /Export failed: the server cannot be reached/.test(document.getElementById('status').textContent) &&
                                     !document.getElementById('export').disabled, null, { timeout: 10000 });
    check(true, 'export with the server down: "Export failed: the server cannot be reached" by the button');
    await page.focus('#points');
    await page.keyboard.press('n');   /* the face uploaded again has none selected */
    await page.keyboard.press('ArrowLeft');
    await page.waitForFunction(() => /landmarks were not saved/.test(document.getElementById('alert').textContent),
                               null, { timeout: 10000 });
    check(true, 'a landmark moved with the server down: "the landmarks were not saved"');
    let frameReqs = 0;
    page.on('request', (r) => { if (r.url().includes('/frame.jpg')) frameReqs++; });
    await page.click('#play');
    await page.waitForFunction(() => document.getElementById('play').getAttribute('aria-pressed') === 'false' &&
                                     /preview stopped/.test(document.getElementById('alert').textContent),
                               null, { timeout: 10000 });
    await page.waitForTimeout(300);
    check(frameReqs <= 2, `play with the server down stops after ${frameReqs} frame request(s)`);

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
