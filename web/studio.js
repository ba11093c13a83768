// facetoon studio: the page's logic. Talks only to this server's JSON API
// (doc/api.md); no external resources.
'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  const SVGNS = 'http://www.w3.org/2000/svg';
  const EXPR = ['happiness', 'sadness', 'fear', 'anger', 'disgust', 'surprise'];
  // name, min, max, step, default (the CLI's ranges)
  const SLIDERS = {
    'expr-sliders': EXPR.map((n) => [n, 0, 2, 0.05, 0]),
    'face-sliders': [['eyes', 0, 2, 0.05, 1], ['mouth', -0.5, 0.8, 0.02, 0], ['brows', -1, 1, 0.05, 0]],
    'style-sliders': [['exaggerate', 0, 3, 0.05, 1], ['amount', 0, 1, 0.05, 0.3, 'trapezoid amount']],
  };
  // face: the session as uploaded (id, width, height, box, landmarks); its
  // landmarks are the page's, edited here and sent to the server.
  // detBox, zoomView: the detector's box and the zoomed view around it, set
  // once per upload (the server's box follows the edited points, the view
  // must not: a dragged point would jump away from the pointer).
  // sel: the selected landmark's index, -1 for none (each new face starts
  // with none: an index of the previous face means nothing on it).
  const state = { face: null, detBox: null, zoomView: null, sel: -1, playing: false, t0: 0,
                  previewUrl: null, photoUrl: null, frames: 0, lastMs: 0 };
  // The preview's frame loop: one request at a time (busy), another wanted
  // (dirty), the pending animation frame (raf), the last request's number
  // (seq) and the number of the frame shown (shown).
  const pv = { busy: false, dirty: false, raf: 0, seq: 0, shown: 0 };

  function makeSliders() {
    for (const [box, list] of Object.entries(SLIDERS)) {
      for (const [name, min, max, step, def, label] of list) {
        const div = document.createElement('div');
        div.className = 'slider';
        const id = 's-' + name;
        div.innerHTML = `<label for="${id}">${label || name}</label>` +
          `<input type="range" id="${id}" name="${name}" min="${min}" max="${max}" step="${step}" value="${def}" data-default="${def}">` +
          `<output for="${id}" id="${id}-out">${Number(def).toFixed(2)}</output>`;
        $(box).appendChild(div);
        const input = div.querySelector('input');
        input.addEventListener('input', () => {
          $(id + '-out').textContent = Number(input.value).toFixed(2);
          requestPreview();
        });
      }
    }
    // The trapezoid amount means nothing without a trapezoid.
    const amountUsed = () => { $('s-amount').disabled = $('trapezoid').value === 'none'; };
    amountUsed();
    $('style').addEventListener('change', requestPreview);
    $('trapezoid').addEventListener('change', () => { amountUsed(); requestPreview(); });
    $('reset').addEventListener('click', () => {
      document.querySelectorAll('input[type=range]').forEach((i) => {
        i.value = i.dataset.default;
        $(i.id + '-out').textContent = Number(i.value).toFixed(2);
      });
      for (const id of ['trapezoid', 'style']) {
        const sel = $(id);
        sel.value = ([...sel.options].find((o) => o.defaultSelected) || sel.options[0]).value;
      }
      amountUsed();
      requestPreview();
    });
  }

  function val(name) { return $('s-' + name).value; }

  // The look parameters every frame and export request carries.
  function lookParams() {
    const p = new URLSearchParams();
    for (const n of EXPR) p.set(n, val(n));
    p.set('eyes', val('eyes'));
    p.set('mouth', val('mouth'));
    p.set('brows', val('brows'));
    p.set('exaggerate', val('exaggerate'));
    const tz = $('trapezoid').value;
    p.set('trapezoid', tz === 'none' ? 'none' : tz + ':' + val('amount'));
    p.set('style', $('style').value);
    return p;
  }

  // The status line by the Export button; err: an error (shown as one).
  function say(msg, err) {
    $('status').textContent = msg;
    $('status').classList.toggle('error', !!err);
  }
  // The alert under the photo. kind tells what it is about ('frame',
  // 'points', 'upload', 'session'), so a later success clears only its own.
  // alertN counts the alerts raised: a success clears only one raised
  // before it was asked for (a frame requested before a failed upload does
  // not hide that upload's message).
  let alertKind = '', alertN = 0;
  function alertMsg(msg, kind) {
    const a = $('alert');
    a.textContent = msg || '';
    a.hidden = !msg;
    alertKind = msg ? kind || '' : '';
    if (msg) alertN++;
  }
  function clearAlert(kind, asked) {
    if (alertKind === kind && (asked === undefined || asked >= alertN)) alertMsg('');
  }
  const UNREACHABLE = 'The server cannot be reached (is facetoon serve still running?)';

  // The face is gone on the server (a restart, an eviction, a DELETE):
  // back to the empty page.
  function sessionEnded() {
    state.face = null;
    halt();
    clearTimeout(putTimer);
    putTimer = null;
    showEmpty();
    $('point-info').textContent = '';
    $('timing').textContent = '';
    say('');
    alertMsg('This session has ended (the server was restarted or let the face go); drop the photo again.', 'session');
  }

  async function apiError(res) {
    try { return (await res.json()).error || res.statusText; } catch (e) { return res.statusText; }
  }

  // ---- upload ---------------------------------------------------------
  // Uploads are numbered: only the latest one's answer is used, and a face
  // made for an earlier one is deleted. The face shown stays until a new one
  // is found: a photo that fails keeps the previous session and its edits.
  // Playing is left alone: the face shown plays on meanwhile, and the new
  // face, once found, plays on from there (the loop asks for state.face's
  // frames).
  let uploadSeq = 0;
  function dropFace(id) { fetch('/api/faces/' + id, { method: 'DELETE' }).catch(() => {}); }

  function uploadError(status, msg) {
    if (status === 422)
      return 'No face found in this photo. Try a photo with one face seen from the front, well lit and not too small.';
    if (status === 413) {
      let m = /over the (\d+) byte limit/.exec(msg);
      if (m) {
        const mb = Number(m[1]) / 1048576;
        return `This photo is over the server's upload limit of ${Number.isInteger(mb) ? mb : mb.toFixed(1)} MB.`;
      }
      m = /more than (\d+) pixels/.exec(msg);
      if (m) return `This photo has more than ${Math.round(Number(m[1]) / 1e6)} megapixels, the most the server takes.`;
    }
    return 'This file cannot be used: ' + msg.replace(/[^.!?]$/, '$&.');
  }

  function showEmpty() {
    $('editor').hidden = true;
    $('preview').hidden = true;
    $('preview-empty').hidden = false;
    $('preview-box').classList.remove('zoomed');
    $('preview-box').style.aspectRatio = '';
    enable(false);
  }

  async function upload(file) {
    if (!file) return;
    const seq = ++uploadSeq;
    alertMsg('');
    say('Finding the face in ' + file.name + ' ...');
    let res, face = null, msg = '';
    try {
      res = await fetch('/api/faces', { method: 'POST', body: file,
                                        headers: { 'Content-Type': 'application/octet-stream' } });
      if (res.ok) face = await res.json(); else msg = await apiError(res);
    } catch (e) {
      if (seq !== uploadSeq) return;
      say('');
      alertMsg(UNREACHABLE + ': ' + file.name + ' was not sent.' +
               (state.face ? ' The previous photo is still loaded.' : ''), 'upload');
      return;
    }
    if (seq !== uploadSeq) {   // a later upload is on its way: this face is not wanted
      if (face) dropFace(face.id);
      return;
    }
    if (!face) {
      say('');
      alertMsg(uploadError(res.status, msg) + (state.face ? ' The previous photo is still loaded.' : ''), 'upload');
      if (!state.face) showEmpty();
      return;
    }
    // The new face is there: only now the previous one goes.
    if (state.face) dropFace(state.face.id);
    clearTimeout(putTimer);
    putTimer = null;
    put.dirty = false;   // edits of the previous face are not to be sent
    state.face = face;
    state.sel = -1;
    face.saved = face.landmarks.map((p) => p.slice());
    state.detBox = face.box.slice();
    state.zoomView = zoomView(face);
    $('editor').hidden = true;
    $('preview').hidden = true;
    $('preview-empty').hidden = false;
    layoutPreview();
    say('Face found: ' + face.width + ' x ' + face.height + ' px, 68 landmarks. Drag a point to correct it.');
    enable(true);
    if (!await loadPhoto(face)) return;
    drawPoints();
    requestPreview();
  }

  function enable(on) {
    $('play').disabled = !on;
    $('export').disabled = !on;
  }

  async function loadPhoto(face) {
    // The backdrop is the server's neutral frame in the "photo" style: the
    // working-size photo, so the landmarks' coordinates match it exactly.
    let res, blob;
    try {
      res = await fetch('/api/faces/' + face.id + '/frame.jpg?style=photo');
      if (res.ok) blob = await res.blob();
    } catch (e) {
      if (face === state.face) alertMsg(UNREACHABLE + ': the photo did not load.', 'frame');
      return false;
    }
    if (face !== state.face) return false;
    if (res.status === 404) { sessionEnded(); return false; }
    if (!res.ok) {
      alertMsg('The photo did not load: ' + (await apiError(res)), 'frame');
      return false;
    }
    if (state.photoUrl) URL.revokeObjectURL(state.photoUrl);
    state.photoUrl = URL.createObjectURL(blob);
    $('editor').hidden = false;
    return true;
  }

  // ---- landmarks ------------------------------------------------------
  function drawPoints() {
    const svg = $('points'), f = state.face;
    const v = view();
    svg.setAttribute('viewBox', `${v[0]} ${v[1]} ${v[2]} ${v[3]}`);
    svg.innerHTML = '';
    const photo = document.createElementNS(SVGNS, 'image');
    photo.setAttribute('href', state.photoUrl);
    photo.setAttribute('width', f.width); photo.setAttribute('height', f.height);
    svg.appendChild(photo);
    const box = document.createElementNS(SVGNS, 'rect');
    box.setAttribute('class', 'box');
    const b = state.detBox;
    box.setAttribute('x', b[0]); box.setAttribute('y', b[1]);
    box.setAttribute('width', b[2]); box.setAttribute('height', b[3]);
    svg.appendChild(box);
    const r = pointRadius();
    f.landmarks.forEach((p, i) => {
      const c = document.createElementNS(SVGNS, 'circle');
      c.setAttribute('class', 'pt' + (i === state.sel ? ' sel' : ''));
      c.setAttribute('cx', p[0]); c.setAttribute('cy', p[1]); c.setAttribute('r', r);
      c.dataset.index = i;
      const t = document.createElementNS(SVGNS, 'title');
      t.textContent = 'landmark ' + i;
      c.appendChild(t);
      svg.appendChild(c);
    });
    pointInfo();
  }

  // Points are drawn 3.5 CSS px in radius, whatever the zoom and the
  // editor's width (the radius is in photo pixels: redone on a resize).
  const POINT_CSS_PX = 3.5;
  function pointRadius() {
    const w = $('points').getBoundingClientRect().width;
    return POINT_CSS_PX * view()[2] / (w || 400);
  }
  function sizePoints() {
    if (!state.face || $('editor').hidden) return;
    const r = pointRadius();
    $('points').querySelectorAll('circle').forEach((c) => c.setAttribute('r', r));
  }

  // The zoomed view: the detector's face box grown 2.2 times (square,
  // clipped to the photo). Computed once per upload.
  function zoomView(f) {
    const cx = f.box[0] + f.box[2] / 2, cy = f.box[1] + f.box[3] / 2;
    const s = Math.min(Math.max(f.box[2], f.box[3]) * 2.2, f.width, f.height);
    const x = Math.min(Math.max(cx - s / 2, 0), f.width - s);
    const y = Math.min(Math.max(cy - s / 2, 0), f.height - s);
    return [x, y, s, s];
  }

  // The part of the photo both panels show: the zoomed view or the whole photo.
  function view() {
    const f = state.face;
    return $('zoom').checked ? state.zoomView : [0, 0, f.width, f.height];
  }

  function layoutPreview() {
    const box = $('preview-box'), img = $('preview'), f = state.face;
    if (!f) return;
    const v = view(), zoomed = $('zoom').checked;
    box.classList.toggle('zoomed', zoomed);
    if (!zoomed) { img.style.transform = ''; img.style.width = ''; box.style.aspectRatio = ''; return; }
    box.style.aspectRatio = '1 / 1';
    const k = f.width / v[2];
    img.style.width = (100 * k) + '%';
    img.style.transform = `translate(${-100 * v[0] / f.width}%, ${-100 * v[1] / f.height}%)`;
  }

  function pointInfo() {
    if (state.sel < 0) {
      $('point-info').textContent = 'No landmark selected: drag a point, or press N / P to pick one.';
      return;
    }
    const p = state.face.landmarks[state.sel];
    $('point-info').textContent = `Selected landmark ${state.sel}: (${p[0].toFixed(1)}, ${p[1].toFixed(1)})`;
  }

  // The pointer in photo pixels, plus an offset (where the point was grabbed).
  function svgPoint(ev, off) {
    const svg = $('points'), pt = svg.createSVGPoint();
    pt.x = ev.clientX; pt.y = ev.clientY;
    const q = pt.matrixTransform(svg.getScreenCTM().inverse());
    return [q.x + (off ? off[0] : 0), q.y + (off ? off[1] : 0)];
  }
  function clampToPhoto(xy) {
    const f = state.face;
    return [Math.min(Math.max(xy[0], 0), f.width - 1), Math.min(Math.max(xy[1], 0), f.height - 1)];
  }

  // The landmark nearest the pointer, if within reach (12 CSS px for a
  // mouse, 22 for a finger): points a few px wide stay grabbable on a phone,
  // and of two points that overlap (the mouth corners) the nearer is taken.
  function pickPoint(ev) {
    const q = svgPoint(ev), k = $('points').getScreenCTM().a;
    const reach = (ev.pointerType === 'mouse' ? 12 : 22) / k;
    let best = -1, bd = Infinity;
    state.face.landmarks.forEach((p, i) => {
      const d = Math.hypot(p[0] - q[0], p[1] - q[1]);
      if (d < bd) { bd = d; best = i; }
    });
    return bd <= reach ? best : -1;
  }

  function movePoint(i, xy) {
    state.face.landmarks[i] = xy;
    const c = $('points').querySelector(`circle[data-index="${i}"]`);
    if (c) { c.setAttribute('cx', xy[0]); c.setAttribute('cy', xy[1]); }
    pointInfo();
  }

  function select(i) {
    state.sel = (i + 68) % 68;
    $('points').querySelectorAll('circle').forEach((c) =>
      c.classList.toggle('sel', Number(c.dataset.index) === state.sel));
    pointInfo();
  }

  // Saving the landmarks. The page's points are the truth: a reply never
  // overwrites them (points moved after a PUT was sent stay where they
  // are). One PUT at a time; edits made while one is out send another when
  // it returns, so the server ends with the latest points. face.saved: the
  // last points the server accepted (a rejected set goes back to them).
  const put = { busy: false, dirty: false };
  let putTimer = null;
  function putLandmarks() {
    clearTimeout(putTimer);
    putTimer = null;
    if (!state.face) return;
    put.dirty = true;
    if (!put.busy) sendLandmarks();
  }
  function putSoon() { clearTimeout(putTimer); putTimer = setTimeout(putLandmarks, 150); }

  async function sendLandmarks() {
    const face = state.face;
    put.busy = true;
    put.dirty = false;
    const sent = face.landmarks.map((p) => p.slice());
    try {
      const res = await fetch('/api/faces/' + face.id + '/landmarks', {
        method: 'PUT', headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify({ landmarks: sent }) });
      if (face !== state.face) {
        // a new photo meanwhile
      } else if (res.ok) {
        const reply = await res.json();
        face.saved = sent;
        face.unsaved = false;
        if (!put.dirty) face.box = reply.box;   // the server's box for these points
        clearAlert('points');
        if (!put.dirty) say('Landmarks updated: the rig follows.');
        requestPreview();
      } else if (res.status === 404) {
        sessionEnded();
      } else {
        const msg = await apiError(res);
        if (face === state.face) {
          let back = '';
          if (!put.dirty) {
            face.landmarks = face.saved.map((p) => p.slice());
            drawPoints();
            back = '; the points went back to the last ones accepted';
          }
          alertMsg('The landmarks were not accepted: ' + msg + back + '.', 'points');
        }
      }
    } catch (e) {
      if (face === state.face) {
        face.unsaved = true;   // sent again once a frame comes through
        alertMsg(UNREACHABLE + ': the landmarks were not saved.', 'points');
      }
    }
    put.busy = false;
    if (put.dirty && state.face) sendLandmarks();
  }

  function setupPoints() {
    const svg = $('points');
    // drag: the point being dragged (-1: none) of the face dragFace; a new
    // face arriving during a drag ends it (its point is not the new face's)
    let drag = -1, grab = null, dragFace = null;
    svg.addEventListener('pointerdown', (ev) => {
      if (!state.face || ev.button > 0) return;
      const i = pickPoint(ev);
      if (i < 0) return;
      drag = i;
      dragFace = state.face;
      // Keep the point where it is relative to the pointer (no jump on grab).
      const p = state.face.landmarks[i], q = svgPoint(ev);
      grab = [p[0] - q[0], p[1] - q[1]];
      select(drag);
      svg.focus({ preventScroll: true, focusVisible: false });   // N / P and the arrows work next; no ring for a pointer
      svg.setPointerCapture(ev.pointerId);
      ev.preventDefault();
    });
    const dragging = () => {
      if (drag >= 0 && dragFace !== state.face) drag = -1;
      return drag >= 0;
    };
    svg.addEventListener('pointermove', (ev) => {
      if (dragging()) movePoint(drag, clampToPhoto(svgPoint(ev, grab)));
    });
    const end = (ev) => {
      if (!dragging()) return;
      movePoint(drag, clampToPhoto(svgPoint(ev, grab)));
      drag = -1;
      putLandmarks();
    };
    svg.addEventListener('pointerup', end);
    svg.addEventListener('pointercancel', end);
    svg.addEventListener('keydown', (ev) => {
      if (!state.face) return;
      const f = state.face, none = state.sel < 0;
      const step = ev.shiftKey ? 10 : 1, p = none ? null : f.landmarks[state.sel].slice();
      // with none selected, N picks the first point and P the last; the
      // arrows move nothing
      if (none && ev.key.startsWith('Arrow')) return;
      switch (ev.key) {
        case 'n': case 'N': select(state.sel + 1); break;
        case 'p': case 'P': select(none ? -1 : state.sel - 1); break;
        case 'ArrowLeft': p[0] = Math.max(0, p[0] - step); movePoint(state.sel, p); putSoon(); break;
        case 'ArrowRight': p[0] = Math.min(f.width - 1, p[0] + step); movePoint(state.sel, p); putSoon(); break;
        case 'ArrowUp': p[1] = Math.max(0, p[1] - step); movePoint(state.sel, p); putSoon(); break;
        case 'ArrowDown': p[1] = Math.min(f.height - 1, p[1] + step); movePoint(state.sel, p); putSoon(); break;
        default: return;
      }
      ev.preventDefault();
    });
  }

  // ---- preview --------------------------------------------------------
  // One loop: one frame request in flight at a time; a change meanwhile
  // marks it dirty and the loop asks again when the answer is shown, so the
  // preview follows a moving slider without a queue. Playing, the loop asks
  // for the next t frame on the next animation frame.
  function requestPreview() {
    if (!state.face) return;
    pv.dirty = true;
    $('timing').dataset.busy = '1';
    pump();
  }

  function pump() {
    if (pv.busy || pv.raf) return;
    if (state.face && state.playing) {
      pv.raf = requestAnimationFrame(() => {
        pv.raf = 0;
        if (state.face && (state.playing || pv.dirty)) fetchFrame(); else pump();
      });
    } else if (state.face && pv.dirty) {
      fetchFrame();
    } else {
      delete $('timing').dataset.busy;
    }
  }

  function playDuration() {
    const d = Number($('duration').value);
    return d >= 0.5 && d <= 20 ? d : 3;
  }

  async function fetchFrame() {
    const face = state.face;
    const change = pv.dirty;   // asked for by a change, not only the next t of playing
    pv.busy = true;
    pv.dirty = false;
    const seq = ++pv.seq, asked = alertN;
    $('timing').dataset.busy = '1';
    const p = lookParams();
    if (state.playing) {
      const dur = playDuration();
      p.set('t', (((performance.now() - state.t0) / 1000) % dur).toFixed(3));
      p.set('duration', dur);
    }
    const t = performance.now();
    try {
      const res = await fetch('/api/faces/' + face.id + '/frame.jpg?' + p.toString());
      if (face !== state.face) {
        // a new photo meanwhile: this frame is not its
      } else if (res.ok) {
        const url = URL.createObjectURL(await res.blob());
        // Decoded on an image of its own, then shown, unless a newer frame
        // already is (never an older answer over a newer one).
        const dec = new Image();
        dec.src = url;
        let ok = true;
        await dec.decode().catch(() => { ok = false; });
        if (!ok || face !== state.face || seq < pv.shown) {
          URL.revokeObjectURL(url);
          if (!ok && face === state.face) alertMsg('The preview frame could not be decoded.', 'frame');
        } else {
          pv.shown = seq;
          const img = $('preview');
          img.src = url;
          await img.decode().catch(() => {});
          if (state.previewUrl) URL.revokeObjectURL(state.previewUrl);
          state.previewUrl = url;
          img.hidden = false;
          $('preview-empty').hidden = true;
          clearAlert('frame', asked);
          // e.g. "No face found" for a photo tried before: it goes once the
          // user works on with the face kept, not with the next frame played
          if (change) clearAlert('upload', asked);
          if (face.unsaved && !put.busy) putLandmarks();
          state.frames++;
          state.lastMs = performance.now() - t;
          $('timing').textContent = `frame ${state.frames}: ${state.lastMs.toFixed(0)} ms`;
          img.dataset.params = p.toString() + '&';
          img.dataset.frames = String(state.frames);
        }
      } else if (res.status === 404) {
        sessionEnded();
      } else {
        const msg = await apiError(res);
        if (face === state.face) {
          if (state.playing) halt();
          alertMsg('The preview failed: ' + msg, 'frame');
        }
      }
    } catch (e) {
      // The server is gone: stop playing (no request storm), say so.
      if (face === state.face) {
        if (state.playing) halt();
        alertMsg(UNREACHABLE + '; the preview stopped.', 'frame');
      }
    }
    pv.busy = false;
    pump();
  }

  function play() {
    if (!state.face) return;
    state.playing = true;
    state.t0 = performance.now();
    $('play').textContent = 'Pause';
    $('play').setAttribute('aria-pressed', 'true');
    $('timing').dataset.busy = '1';
    pump();
  }
  // Playing ends without a frame asked for: a failed frame, an ended
  // session (a request then would only fail again, or race an upload's
  // message).
  function halt() {
    state.playing = false;
    $('play').textContent = 'Play';
    $('play').setAttribute('aria-pressed', 'false');
  }
  // The user pauses: the still of the sliders as they are (the last frame
  // shown was one of the animation's, or one in flight may be).
  function stop() {
    halt();
    if (state.face) {
      pv.dirty = true;
      $('timing').dataset.busy = '1';
    }
    pump();
  }

  // ---- export ---------------------------------------------------------
  // The length box, checked before anything is sent: NaN when out of range.
  function exportDuration() {
    const box = $('duration'), d = Number(box.value);
    return box.value.trim() !== '' && d >= Number(box.min) && d <= Number(box.max) ? d : NaN;
  }

  async function exportAnim() {
    const face = state.face;
    if (!face) return;
    const fmt = $('format').value, box = $('duration');
    const dur = exportDuration();
    if (Number.isNaN(dur)) {
      say(`The length must be ${box.min} to ${box.max} s.`, true);
      box.focus();
      return;
    }
    const p = lookParams();
    p.set('duration', String(dur));
    p.set('fps', '25');
    p.set('loop', '1');
    $('export').disabled = true;
    say('Exporting ' + fmt.toUpperCase() + ' ...');
    try {
      const res = await fetch('/api/faces/' + face.id + '/export.' + fmt + '?' + p.toString());
      if (face !== state.face) {
        // a new photo meanwhile (the old face, deleted, stopped its export)
        say('');
      } else if (res.status === 404) {
        sessionEnded();
      } else if (!res.ok) {
        say('Export failed: ' + (await apiError(res)), true);
      } else {
        const blob = await res.blob();
        const a = document.createElement('a');
        a.href = URL.createObjectURL(blob);
        a.download = 'facetoon.' + fmt;
        document.body.appendChild(a);
        a.click();
        a.remove();
        setTimeout(() => URL.revokeObjectURL(a.href), 10000);
        say(`Exported facetoon.${fmt} (${(blob.size / 1024).toFixed(0)} KB).`);
      }
    } catch (e) {
      if (face === state.face) say('Export failed: the server cannot be reached (is facetoon serve still running?).', true);
    } finally {
      $('export').disabled = !state.face;
    }
  }

  // ---- wiring ---------------------------------------------------------
  function setupDrop() {
    const drop = $('drop');
    // A photo dropped anywhere else on the page must not make the browser
    // leave the page to show it.
    document.addEventListener('dragover', (ev) => {
      ev.preventDefault();
      if (!drop.contains(ev.target)) ev.dataTransfer.dropEffect = 'none';
    });
    document.addEventListener('drop', (ev) => ev.preventDefault());
    drop.addEventListener('dragover', (ev) => { ev.preventDefault(); drop.classList.add('over'); });
    drop.addEventListener('dragleave', () => drop.classList.remove('over'));
    drop.addEventListener('drop', (ev) => {
      ev.preventDefault();
      drop.classList.remove('over');
      upload(ev.dataTransfer.files[0]);
    });
    drop.addEventListener('keydown', (ev) => {
      if (ev.key === 'Enter' || ev.key === ' ') { ev.preventDefault(); $('file').click(); }
    });
    // Anywhere in the box opens the file chooser; the label and the input
    // already do by themselves.
    drop.addEventListener('click', (ev) => { if (!ev.target.closest('label, input')) $('file').click(); });
    $('file').addEventListener('change', () => {
      const file = $('file').files[0];
      $('file').value = '';   // picking the same file again is a change too
      upload(file);
    });
  }

  // For scripts and the browser test: the current face (id, size, box as
  // the server last described it, landmarks as on the page), and whether
  // landmark edits are still on their way to the server.
  window.ftStudio = { face: () => state.face,
                      saving: () => put.busy || put.dirty || putTimer !== null };

  makeSliders();
  setupDrop();
  setupPoints();
  $('zoom').addEventListener('change', () => { if (state.face) { drawPoints(); layoutPreview(); } });
  new ResizeObserver(sizePoints).observe($('points'));
  $('play').addEventListener('click', () => (state.playing ? stop() : play()));
  $('export').addEventListener('click', exportAnim);
  // Leaving the page frees the face on the server.
  window.addEventListener('pagehide', () => {
    if (state.face) fetch('/api/faces/' + state.face.id, { method: 'DELETE', keepalive: true }).catch(() => {});
  });
})();
