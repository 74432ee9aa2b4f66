// vl3's viewer: one WebSocket to `vl3 serve` (docs/streaming.md). Frames arrive as pieces (each
// rank's, or a wall's tiles), each a length-prefixed JSON header and an image; input goes back as
// camera and scene messages, at most one camera message per animation frame; every frame is
// acknowledged once its pieces are in.
const token = new URLSearchParams(location.search).get('token') || '';
const {TransferFunctionEditor} = await import('./tf_editor.js?token=' + encodeURIComponent(token));
const {FrameAssembler, drawPieces} = await import('./frames.js?token=' + encodeURIComponent(token));

const view = document.getElementById('view');
const statusLine = document.getElementById('status');
const statsBody = document.querySelector('#stats tbody');
const $ = (id) => document.getElementById(id);

const state = {
  scene: null,       // the server's scene message
  camera: null,      // {eye, target, up} as the viewer turns it
  home: null,        // the camera to reset to
  seq: 0,            // of the messages sent
  sentAt: new Map(), // seq -> time sent, for input-to-frame latency
  cameraDirty: false,
  lastFrameAt: 0,
  fps: 0,
  lastPng: null,     // the latest full-quality still, for "save PNG"
  frames: 0,
  requested: null,   // the view size last asked for
};
window.vl3 = state;  // for the browser tests

const ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
ws.binaryType = 'arraybuffer';
ws.onopen = () => show('connected');
ws.onclose = () => show('disconnected from the server', true);
ws.onmessage = (event) => (typeof event.data === 'string' ? onText(JSON.parse(event.data)) : onFrame(event.data));

function show(text, isError = false) {
  statusLine.textContent = text;
  statusLine.className = isError ? 'error' : '';
}

function send(message) {
  if (ws.readyState !== WebSocket.OPEN) return;
  if (message.type === 'camera' || message.type === 'set') {
    message.seq = ++state.seq;
    state.sentAt.set(message.seq, performance.now());
  }
  ws.send(JSON.stringify(message));
}

// --- frames ---

const assembler = new FrameAssembler();

async function onFrame(buffer) {
  const frame = await assembler.add(buffer);
  if (!frame) return;
  const header = frame.header;
  send({type: 'ack', seq: header.seq});
  if (header.codec === 'png') state.lastPng = await stillPng(frame);
  view.width = header.full_width;
  view.height = header.full_height;
  const g = view.getContext('2d');
  if (frame.pieces.length !== 1) g.clearRect(0, 0, view.width, view.height);  // a wall's bezels stay dark
  drawPieces(g, frame);
  const now = performance.now();
  if (state.lastFrameAt) state.fps = 0.8 * state.fps + 0.2 * (1000 / Math.max(1, now - state.lastFrameAt));
  state.lastFrameAt = now;
  state.frames += 1;
  state.lastHeader = header;
  const sent = state.sentAt.get(header.input_seq);
  const latency = sent === undefined ? null : now - sent;
  for (const seq of state.sentAt.keys()) if (seq <= header.input_seq) state.sentAt.delete(seq);
  showStats(header, latency);
}

// The still as one PNG: the server's file when it sent one piece, else the canvas's.
async function stillPng(frame) {
  if (frame.pieces.length === 1) return frame.pieces[0].blob;
  const h = frame.header;
  const canvas = new OffscreenCanvas(h.full_width, h.full_height);
  drawPieces(canvas.getContext('2d'), frame);
  return canvas.convertToBlob({type: 'image/png'});
}

function showStats(header, latency) {
  const rows = [];
  for (const name of ['render', 'readback', 'network', 'blend', 'encode', 'stream'])
    if (header.stages[name] !== undefined) rows.push([name, `${(header.stages[name] * 1000).toFixed(1)} ms`]);
  // The server knows a frame's send only once it is sent: this is the previous frame's.
  if (header.send_s !== undefined) rows.push(['send', `${(header.send_s * 1000).toFixed(1)} ms`]);
  rows.push(['predicted', `${(header.predicted_s * 1000).toFixed(1)} ms`]);
  rows.push(['fps', state.fps.toFixed(1)]);
  if (latency !== null) rows.push(['input to frame', `${latency.toFixed(0)} ms`]);
  rows.push(['bytes', `${(header.frame_bytes / 1024).toFixed(1)} KiB in ${header.pieces} piece${header.pieces === 1 ? '' : 's'}`]);
  rows.push(['frame', `${header.quality}, ${header.frame_width}x${header.frame_height}, step ${header.step.toFixed(2)}`]);
  statsBody.replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    tr.innerHTML = '<td></td><td></td>';
    tr.children[0].textContent = k;
    tr.children[1].textContent = v;
    return tr;
  }));
}

// --- the scene ---

const editor = new TransferFunctionEditor($('tf'), (tf) => send({type: 'set', scene: {transfer_function: tf}}));

function onText(message) {
  if (message.type === 'error') return show(message.message, true);
  if (message.type === 'stats') return;
  if (message.type !== 'scene') return;
  const first = state.scene === null;
  state.scene = message;
  const scene = message.scene;
  const v = message.volume;
  $('volume-info').textContent = `${v.dims.join(' x ')} ${v.voxel_type}, ${message.backend}` +
      (message.ranks > 1 ? ` on ${message.ranks} ranks` : '');
  if (first) {
    state.camera = {eye: scene.camera.eye, target: scene.camera.target, up: scene.camera.up};
    state.home = structuredClone(state.camera);
    if (!scene.transfer_function) scene.transfer_function = defaultFunction(v.range);
    editor.set(scene.transfer_function, v.range, message.histogram);
    fillControls(scene, v);
    show('ready: drag to turn, wheel to dolly, right or shift drag to pan, r to reset');
    if (!new URLSearchParams(location.search).has('fixed')) sendSize();
  }
}

function defaultFunction([lo, hi]) {
  return {color: [[lo, 1, 1, 1], [hi, 1, 1, 1]], opacity: [[lo, 0], [hi, 1]]};
}

function fillControls(scene, volume) {
  $('step').value = scene.step;
  $('step-value').textContent = Number(scene.step).toFixed(2);
  $('early').value = scene.early_termination;
  $('early-value').textContent = Number(scene.early_termination).toFixed(3);
  const bg = scene.background || [0, 0, 0];
  $('background').value = '#' + bg.map((c) => Math.round(c * 255).toString(16).padStart(2, '0')).join('');
  const effects = scene.effects || {};
  $('shading').checked = Boolean(effects.shading);
  $('mip').checked = effects.mode === 'mip';
  $('iso').checked = effects.mode === 'isosurface';
  const [lo, hi] = volume.range;
  $('iso-value').min = lo;
  $('iso-value').max = hi;
  $('iso-value').step = (hi - lo) / 1000 || 0.001;
  $('iso-value').value = effects.iso_value ?? (lo + hi) / 2;
  $('clip').checked = Boolean(effects.clip_planes && effects.clip_planes.length);
}

function effects() {
  const scene = state.scene.scene;
  const out = {};
  const original = scene.effects || {};
  if ($('shading').checked) out.shading = original.shading || {lights: [{headlight: true}]};
  if ($('mip').checked) out.mode = 'mip';
  else if ($('iso').checked) {
    out.mode = 'isosurface';
    out.iso_value = Number($('iso-value').value);
  }
  if ($('clip').checked) {
    const lo = state.scene.volume.world_min, hi = state.scene.volume.world_max;
    const t = Number($('clip-position').value);
    const point = lo.map((l, i) => (i === 0 ? l + t * (hi[0] - l) : (l + hi[i]) / 2));
    out.clip_planes = [{point, normal: [1, 0, 0]}];
  }
  return out;
}

$('step').addEventListener('input', () => {
  $('step-value').textContent = Number($('step').value).toFixed(2);
  send({type: 'set', scene: {step: Number($('step').value)}});
});
$('early').addEventListener('input', () => {
  $('early-value').textContent = Number($('early').value).toFixed(3);
  send({type: 'set', scene: {early_termination: Number($('early').value)}});
});
$('background').addEventListener('input', () => {
  const hex = $('background').value;
  const rgb = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255);
  send({type: 'set', scene: {background: rgb}});
});
for (const id of ['shading', 'mip', 'iso', 'iso-value', 'clip', 'clip-position'])
  $(id).addEventListener('input', () => {
    if (id === 'mip' && $('mip').checked) $('iso').checked = false;
    if (id === 'iso' && $('iso').checked) $('mip').checked = false;
    send({type: 'set', scene: {effects: effects()}});
  });
$('preset').addEventListener('change', () => {
  if ($('preset').value === 'scene') {
    const tf = state.scene.scene.transfer_function || defaultFunction(state.scene.volume.range);
    editor.set({color: tf.color, opacity: editor.value().opacity}, state.scene.volume.range);
    send({type: 'set', scene: {transfer_function: editor.value()}});
  } else {
    editor.usePreset($('preset').value);
  }
});

// --- saving ---

function download(blob, name) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// The scene as `vl3 render` reads it: the server's latest (it reports every change it applied)
// with this viewer's camera, which moves between the server's reports.
export function currentScene() {
  const scene = structuredClone(state.scene.scene);
  scene.camera = {...scene.camera, ...structuredClone(state.camera)};
  delete scene.camera.azimuth;
  delete scene.camera.elevation;
  return scene;
}
window.vl3.currentScene = currentScene;

$('save-png').addEventListener('click', () => {
  if (state.lastPng) download(state.lastPng, 'vl3.png');
  else show('no full-quality still yet: let go of the view for a moment', true);
});
$('save-scene').addEventListener('click', () => {
  download(new Blob([JSON.stringify(currentScene(), null, 2)], {type: 'application/json'}), 'vl3-scene.json');
});

// --- the camera ---

const sub = (a, b) => a.map((x, i) => x - b[i]);
const add = (a, b) => a.map((x, i) => x + b[i]);
const scale = (a, s) => a.map((x) => x * s);
const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => scale(a, 1 / Math.hypot(...a));

// Rodrigues' rotation of v about the unit axis by angle radians.
function rotate(v, axis, angle) {
  const c = Math.cos(angle), s = Math.sin(angle);
  return add(add(scale(v, c), scale(cross(axis, v), s)), scale(axis, dot(axis, v) * (1 - c)));
}

function orbit(dx, dy) {
  const {eye, target, up} = state.camera;
  const worldUp = norm(up);
  let offset = rotate(sub(eye, target), worldUp, -dx * 0.01);
  const right = norm(cross(norm(scale(offset, -1)), worldUp));
  const tilted = rotate(offset, right, -dy * 0.01);
  // Not over the pole: the view direction keeps away from the up axis.
  if (Math.abs(dot(norm(tilted), worldUp)) < 0.995) offset = tilted;
  state.camera.eye = add(target, offset);
}

function pan(dx, dy) {
  const {eye, target, up} = state.camera;
  const forward = norm(sub(target, eye));
  const right = norm(cross(forward, norm(up)));
  const trueUp = cross(right, forward);
  const perPixel = Math.hypot(...sub(eye, target)) / Math.max(1, view.clientHeight);
  const move = add(scale(right, -dx * perPixel), scale(trueUp, dy * perPixel));
  state.camera.eye = add(eye, move);
  state.camera.target = add(target, move);
}

function dolly(factor) {
  const {eye, target} = state.camera;
  state.camera.eye = add(target, scale(sub(eye, target), factor));
}

function cameraChanged() {
  state.cameraDirty = true;
}

// At most one camera message per animation frame: the newest view.
function flushCamera() {
  if (state.cameraDirty && state.camera) {
    state.cameraDirty = false;
    send({type: 'camera', camera: structuredClone(state.camera)});
  }
  requestAnimationFrame(flushCamera);
}
requestAnimationFrame(flushCamera);

let drag = null;
const pointers = new Map();
view.addEventListener('contextmenu', (e) => e.preventDefault());
view.addEventListener('pointerdown', (e) => {
  view.setPointerCapture(e.pointerId);
  pointers.set(e.pointerId, [e.clientX, e.clientY]);
  drag = {x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey || pointers.size === 2};
});
view.addEventListener('pointermove', (e) => {
  if (!drag || !state.camera) return;
  const previous = pointers.get(e.pointerId);
  if (pointers.size === 2 && previous) {
    // Two fingers: their spread dollies, their motion pans.
    const [other] = [...pointers.entries()].filter(([id]) => id !== e.pointerId).map(([, p]) => p);
    const before = Math.hypot(previous[0] - other[0], previous[1] - other[1]);
    const after = Math.hypot(e.clientX - other[0], e.clientY - other[1]);
    if (before > 0 && after > 0) dolly(before / after);
    pan((e.clientX - previous[0]) / 2, (e.clientY - previous[1]) / 2);
  } else if (drag.pan) {
    pan(e.clientX - drag.x, e.clientY - drag.y);
  } else {
    orbit(e.clientX - drag.x, e.clientY - drag.y);
  }
  pointers.set(e.pointerId, [e.clientX, e.clientY]);
  drag.x = e.clientX;
  drag.y = e.clientY;
  cameraChanged();
});
const release = (e) => {
  pointers.delete(e.pointerId);
  if (pointers.size === 0) drag = null;
};
view.addEventListener('pointerup', release);
view.addEventListener('pointercancel', release);
view.addEventListener('wheel', (e) => {
  e.preventDefault();
  if (!state.camera) return;
  dolly(Math.exp(e.deltaY * 0.001));
  cameraChanged();
}, {passive: false});
view.addEventListener('dblclick', () => {
  if (!state.camera) return;
  // Back to the volume's centre, seen from where the eye is now.
  const move = sub(state.home.target, state.camera.target);
  state.camera.target = state.home.target;
  state.camera.eye = add(state.camera.eye, move);
  cameraChanged();
});
window.addEventListener('keydown', (e) => {
  if (e.key === 'r' && state.home && !(e.target instanceof HTMLInputElement)) {
    state.camera = structuredClone(state.home);
    cameraChanged();
  }
});

// The view's size follows the canvas's size on screen (within the server's limit).
function sendSize() {
  if (!state.scene || state.scene.wall) return;  // a wall's frame has the wall's size
  const width = Math.max(16, Math.round(view.clientWidth * devicePixelRatio));
  const height = Math.max(16, Math.round(view.clientHeight * devicePixelRatio));
  const limits = state.scene.limits;
  const fit = Math.min(1, limits.max_width / width, limits.max_height / height);
  state.requested = {width: Math.floor(width * fit), height: Math.floor(height * fit)};
  send({type: 'resize', ...state.requested});
}
let resizeTimer = 0;
new ResizeObserver(() => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(sendSize, 100);
}).observe(view);
