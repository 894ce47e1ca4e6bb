// dot3's preview page: uploads the model once as it came (a GLB, a glTF with its files as
// multipart, a scene document) to dot3d's asset store, then renders it by id with the controls as
// query parameters (GET /v1/assets/{id}/render?...), so a slider move sends only parameters; the
// curl and CLI commands it shows reproduce exactly what is on screen. An uploaded environment
// (.hdr) is stored with the model as one more asset (the model and the environment as multipart
// parts), so under it too a slider move sends only parameters. No dependencies, no build step.
'use strict';

const $ = (id) => document.getElementById(id);
const controls = ['light-color', 'intensity', 'view-preset', 'yaw', 'pitch', 'size', 'background', 'transparent', 'format', 'quality',
  'bit-depth', 'sheet', 'basis', 'normal-y', 'view', 'time', 'frames', 'animate', 'shading', 'environment', 'environment-intensity',
  'environment-rotation', 'tone-mapping', 'exposure'];
// The range controls that show their value beside their label.
const shown = ['intensity', 'yaw', 'pitch', 'environment-intensity', 'environment-rotation', 'exposure'];
// view_preset's yaw and pitch (dot3/render.hpp, kViewPresetAngles), for the light's direction.
const presets = { front: [0, 0], back: [180, 0], left: [-90, 0], right: [90, 0], top: [0, 90], bottom: [0, -90], iso: [45, 35.26439] };
const extensions = { png: 'png', jpeg: 'jpg', webp: 'webp' };

const state = {
  model: null,      // { kind: 'glb' | 'gltf' | 'scene', name, main: Blob, files: File[], sample, stored: Map }
  light: [-0.35, 0.45], // where the light comes from, on the screen's hemisphere (x right, y up)
  renders: 0,
  controller: null,
  timer: 0,
  lastUrl: null,
  environment: null, // the uploaded .hdr (a File), used while environment is "file"
};

// The uploaded environment when it applies: pbr shading with "your .hdr" chosen and a file given.
function userEnvironment() {
  return $('shading').value === 'pbr' && $('environment').value === 'file' ? state.environment : null;
}

function token() { return $('token').value.trim(); }

function headers(extra) {
  const h = Object.assign({}, extra || {});
  if (token()) h.Authorization = 'Bearer ' + token();
  return h;
}

function setStatus(text, error) {
  const s = $('status');
  s.textContent = text;
  s.classList.toggle('error', !!error);
}

// The light's travel direction in world space: the screen-space "from" point turned by the
// camera's yaw and pitch, so the light stays where it was put on screen as the camera orbits.
function lightDirection() {
  const [x, y] = state.light;
  const z = Math.sqrt(Math.max(0, 1 - x * x - y * y));
  const [yawDegrees, pitchDegrees] = presets[$('view-preset').value] || [+$('yaw').value, +$('pitch').value];
  const yaw = yawDegrees * Math.PI / 180, pitch = pitchDegrees * Math.PI / 180;
  const back = [Math.cos(pitch) * Math.sin(yaw), Math.sin(pitch), Math.cos(pitch) * Math.cos(yaw)]; // toward the camera
  const right = [Math.cos(yaw), 0, -Math.sin(yaw)];
  const up = [back[1] * right[2] - back[2] * right[1], back[2] * right[0] - back[0] * right[2], back[0] * right[1] - back[1] * right[0]];
  const from = [0, 1, 2].map((i) => x * right[i] + y * up[i] + z * back[i]);
  return from.map((c) => -c);
}

function fmt(v) { return (Math.round(v * 1000) / 1000).toString(); }

function params() {
  const p = new URLSearchParams();
  p.set('size', $('size').value);
  const sheet = $('sheet').value;
  if (sheet === 'views') {
    p.set('views', 'front,right,top,iso'); // a cell a view: in place of yaw, pitch and a named view
  } else if ($('view-preset').value) {
    p.set('view_preset', $('view-preset').value); // in place of yaw and pitch
  } else {
    p.set('yaw', $('yaw').value);
    p.set('pitch', $('pitch').value);
  }
  p.set('light', lightDirection().map(fmt).join(','));
  p.set('light_color', $('light-color').value.slice(1));
  p.set('intensity', $('intensity').value);
  p.set('basis', $('basis').value);
  p.set('normal_y', $('normal-y').value);
  p.set('view', $('view').value);
  if (!$('transparent').checked) p.set('background', $('background').value.slice(1));
  // A turntable from the view's yaw: a sheet of 8 frames, 4 a row, or one animated image.
  if (sheet.startsWith('turntable')) {
    p.set('turntable', '8');
    if (sheet === 'turntable-animated') p.set('animated', '1');
    else p.set('columns', '4');
  }
  // Animation: a time, or a sheet of frames (4 a row, not with another sheet), when asked for.
  if ($('frames').value && !sheet) {
    p.set('frames', $('frames').value);
    p.set('columns', '4');
  } else if ($('time').value !== '' && Number.isFinite(+$('time').value)) {
    p.set('time', $('time').value);
  }
  if ($('animate').value !== 'skin') p.set('animate', $('animate').value);
  // Shading: pbr's environment controls only under pbr; tone mapping and exposure under either.
  if ($('shading').value === 'pbr') {
    p.set('shading', 'pbr');
    if ($('environment').value === 'none') p.set('environment', 'none');
    if (+$('environment-intensity').value !== 1) p.set('environment_intensity', $('environment-intensity').value);
    if (+$('environment-rotation').value !== 0) p.set('environment_rotation', $('environment-rotation').value);
  }
  if ($('tone-mapping').value) p.set('tone_mapping', $('tone-mapping').value);
  if (+$('exposure').value !== 0) p.set('exposure', $('exposure').value);
  // The encoding: PNG (8 or 16 bits) unless asked; quality only for JPEG and WebP, when set.
  if ($('format').value !== 'png') {
    p.set('format', $('format').value);
    if (+$('quality').value > 0) p.set('quality', $('quality').value);
  } else if ($('bit-depth').value === '16' && sheet !== 'turntable-animated') {
    p.set('bit_depth', '16');
  }
  return p;
}

// The query string with commas left readable (light=x,y,z), as a person would type it.
function query(p) { return p.toString().replace(/%2C/g, ','); }

function body() {
  const m = state.model;
  if (m.kind === 'gltf') {
    const form = new FormData();
    form.append('model', m.main, m.name);
    for (const f of m.files) form.append('file', f, f.name);
    return { body: form, type: null };
  }
  return { body: m.main, type: m.kind === 'glb' ? 'model/gltf-binary' : 'application/json' };
}

// The model with `environment` as multipart (a scene document goes as the scene part, alone).
function bodyWithEnvironment(environment) {
  const m = state.model;
  const form = new FormData();
  if (m.kind === 'scene') {
    form.append('scene', m.main, m.name);
  } else {
    form.append('model', new Blob([m.main], { type: m.kind === 'glb' ? 'model/gltf-binary' : 'model/gltf+json' }), m.name);
    for (const f of m.files) form.append('file', f, f.name);
  }
  form.append('environment', environment, environment.name);
  return form;
}

// The model's id in dot3d's asset store, with `environment` (an .hdr File) stored beside it or
// null: uploaded once (POST /v1/assets), the same promise for every render and lint of this model
// under that environment. `again` re-uploads under the known id (PUT, which a load balancer routes
// by id) when dot3d answered asset_unknown: the replica lost it.
function storedId(again, environment) {
  const m = state.model;
  const held = m.stored.get(environment);
  if (held && !again) return held;
  const { body: b, type } = environment ? { body: bodyWithEnvironment(environment), type: null } : body();
  const upload = async () => {
    const known = again && held ? await held : null;
    const response = await fetch(known ? '/v1/assets/' + known : '/v1/assets', {
      method: known ? 'PUT' : 'POST', body: b, headers: headers(type ? { 'Content-Type': type } : {}),
    });
    if (!response.ok) throw new Error((response.status === 401 ? 'This dot3d needs a bearer token. ' : '') + await errorText(response));
    return (await response.json()).id;
  };
  const promise = upload();
  m.stored.set(environment, promise);
  promise.catch(() => { if (m.stored.get(environment) === promise) m.stored.delete(environment); });
  return promise;
}

// A request naming the stored model: `request(id)` is retried once after a re-upload when dot3d
// answers 404 asset_unknown.
async function byStoredId(request, environment) {
  let response = await request(await storedId(false, environment || null));
  if (response.status === 404) {
    const code = await response.clone().json().then((j) => j.error && j.error.code, () => null);
    if (code === 'asset_unknown') response = await request(await storedId(true, environment || null));
  }
  return response;
}

async function errorText(response) {
  try {
    const j = await response.json();
    return j.error ? j.error.code + ': ' + j.error.message : response.statusText;
  } catch (e) {
    return response.status + ' ' + response.statusText;
  }
}

function render() {
  clearTimeout(state.timer);
  state.timer = setTimeout(renderNow, 120);
}

async function renderNow() {
  if (!state.model) return;
  if (state.controller) state.controller.abort();
  const controller = new AbortController();
  state.controller = controller;
  const p = params();
  setStatus('Rendering…');
  updateCommands(p);
  try {
    const environment = userEnvironment();
    const response = await byStoredId((id) => fetch('/v1/assets/' + id + '/render?' + query(p), {
      headers: headers(), signal: controller.signal,
    }), environment);
    if (!response.ok) {
      setStatus((response.status === 401 ? 'This dot3d needs a bearer token. ' : '') + await errorText(response), true);
      return;
    }
    const blob = await response.blob();
    const url = URL.createObjectURL(blob);
    const img = $('render');
    img.dataset.type = blob.type;
    img.dataset.bytes = String(blob.size);
    // A PNG's bits a channel, from its IHDR (byte 24): 16 for bit_depth=16.
    let encoding = blob.type;
    if (blob.type === 'image/png') {
      img.dataset.bitDepth = String(new Uint8Array(await blob.slice(24, 25).arrayBuffer())[0]);
      encoding += ', ' + img.dataset.bitDepth + ' bits a channel';
    } else {
      delete img.dataset.bitDepth;
    }
    await new Promise((resolve) => { img.onload = resolve; img.onerror = resolve; img.src = url; });
    if (state.lastUrl && state.lastUrl !== $('pinned-image').src) URL.revokeObjectURL(state.lastUrl);
    state.lastUrl = url;
    state.renders += 1;
    img.dataset.renders = String(state.renders);
    img.dataset.environment = environment ? environment.name : '';
    img.alt = 'render of ' + state.model.name + ': ' + $('view').value + ' view, ' + img.naturalWidth + 'x' + img.naturalHeight;
    $('render-caption').textContent = describe();
    setStatus('Rendered ' + img.naturalWidth + '×' + img.naturalHeight + ' (' + state.model.name + ', ' + $('view').value + ', ' +
      encoding + ', ' + blob.size + ' bytes).');
  } catch (e) {
    if (e.name !== 'AbortError') setStatus('Request failed: ' + e.message, true);
  }
}

function describe() {
  const camera = $('sheet').value === 'views' ? 'views front, right, top, iso'
    : $('view-preset').value ? 'view ' + $('view-preset').value : 'yaw ' + $('yaw').value + '°, pitch ' + $('pitch').value + '°';
  const sheets = { views: 'contact sheet', turntable: 'turntable sheet', 'turntable-animated': 'animated turntable' };
  return $('view').value + ', basis ' + $('basis').value + ', ' + camera + ', ' + $('format').value +
    ($('sheet').value ? ', ' + sheets[$('sheet').value] : '');
}

// The controls that mean nothing in the current state are disabled: yaw and pitch under a named
// view, all three under a contact sheet, frames under any sheet, quality for PNG, 16 bits for
// JPEG and WebP, and JPEG (no animation) for an animated turntable.
function syncControls() {
  const sheet = $('sheet').value, animated = sheet === 'turntable-animated';
  if (animated && $('format').value === 'jpeg') $('format').value = 'webp';
  [...$('format').options].find((o) => o.text === 'jpeg').disabled = animated;
  const preset = !!$('view-preset').value || sheet === 'views', png = $('format').value === 'png';
  $('view-preset').disabled = sheet === 'views';
  $('frames').disabled = !!sheet;
  $('bit-depth').disabled = !png || animated;
  $('yaw').disabled = preset;
  $('pitch').disabled = preset;
  $('quality').disabled = png;
  const pbr = $('shading').value === 'pbr', file = $('environment').value === 'file';
  for (const id of ['environment', 'environment-intensity', 'environment-rotation']) $(id).disabled = !pbr;
  $('environment-file').hidden = !file;
  $('environment-file').disabled = !pbr;
  $('quality-value').textContent = +$('quality').value > 0 ? $('quality').value : 'default';
}

async function lint() {
  if (!state.model) return;
  const list = $('lint-list');
  list.textContent = '';
  $('lint-summary').textContent = 'Linting…';
  let response;
  try {
    response = await byStoredId((id) => fetch('/v1/lint?asset=' + id, { method: 'POST', headers: headers() }));
  } catch (e) {
    $('lint-summary').textContent = e.message;
    return;
  }
  if (!response.ok) {
    $('lint-summary').textContent = await errorText(response);
    return;
  }
  const report = await response.json();
  const s = report.summary;
  $('lint-summary').textContent = (report.ok ? 'OK' : 'Problems found') + ': ' + s.errors + ' errors, ' + s.warnings + ' warnings, ' + s.infos + ' infos.';
  for (const issue of report.issues) {
    const li = document.createElement('li');
    const button = document.createElement('button');
    button.type = 'button';
    button.className = 'sev-' + issue.severity;
    button.dataset.code = issue.code;
    button.textContent = issue.severity + ' ' + issue.code + ' (mesh ' + issue.mesh + ', primitive ' + issue.primitive + ', ' + issue.count + '): ' + issue.message;
    button.title = 'show the lint view';
    button.addEventListener('click', () => { $('view').value = 'lint'; render(); });
    li.appendChild(button);
    list.appendChild(li);
  }
}

function shellQuote(s) { return "'" + s.replace(/'/g, "'\\''") + "'"; }

function updateCommands(p) {
  const m = state.model;
  const origin = location.origin;
  const auth = token() ? ' -H "Authorization: Bearer $DOT3_TOKEN"' : '';
  let curl;
  if (m.kind === 'gltf') {
    curl = 'curl' + auth + ' -F ' + shellQuote('model=@' + m.name) + m.files.map((f) => ' -F ' + shellQuote('file=@' + f.name + ';filename=' + f.name)).join('');
  } else {
    curl = 'curl' + auth + ' --data-binary ' + shellQuote('@' + m.name) + " -H 'Content-Type: " + (m.kind === 'glb' ? 'model/gltf-binary' : 'application/json') + "'";
  }
  const environment = userEnvironment();
  if (environment) {
    // The environment part makes the body multipart: a GLB or scene document becomes a part too.
    if (m.kind === 'glb') curl = 'curl' + auth + ' -F ' + shellQuote('model=@' + m.name + ';type=model/gltf-binary');
    if (m.kind === 'scene') curl = 'curl' + auth + ' -F ' + shellQuote('scene=@' + m.name + ';type=application/json');
    curl += ' -F ' + shellQuote('environment=@' + environment.name);
  }
  const out = 'render.' + extensions[$('format').value];
  curl += ' \\\n  ' + shellQuote(origin + '/v1/render?' + query(p)) + ' -o ' + out;
  if (m.sample) curl = 'curl' + auth + ' -s ' + origin + '/v1/samples/' + m.sample + ' -o ' + m.name + '\n' + curl;
  const flags = [];
  for (const [k, v] of p) flags.push('--' + k.replace(/_/g, '-') + ' ' + v);
  if (environment) flags.push('--environment ' + environment.name);
  let cli = 'dot3 render ' + m.name + ' -o ' + out + ' \\\n  ' + flags.join(' ');
  cli += '\n# or through this server: add --server ' + origin + (token() ? ' (and DOT3_TOKEN)' : '');
  $('curl').value = curl;
  $('cli').value = cli;
}

function useModel(model) {
  model.stored = new Map(); // environment (File or null) -> the promise of its asset id
  state.model = model;
  $('model-name').textContent = 'Model: ' + model.name + (model.files.length ? ' with ' + model.files.map((f) => f.name).join(', ') : '');
  lint();
  renderNow();
}

async function loadFiles(fileList) {
  const files = Array.from(fileList);
  const main = files.find((f) => /\.glb$/i.test(f.name)) || files.find((f) => /\.gltf$/i.test(f.name)) || files.find((f) => /\.json$/i.test(f.name));
  if (!main) {
    setStatus('Drop a .glb, a .gltf (with its files) or a scene .json.', true);
    return;
  }
  $('sample').value = '';
  const kind = /\.glb$/i.test(main.name) ? 'glb' : /\.gltf$/i.test(main.name) ? 'gltf' : 'scene';
  useModel({ kind, name: main.name, main, files: kind === 'gltf' ? files.filter((f) => f !== main) : [] });
}

async function loadSample(name) {
  if (!name) return;
  const response = await fetch('/v1/samples/' + encodeURIComponent(name), { headers: headers() });
  if (!response.ok) {
    setStatus(await errorText(response), true);
    return;
  }
  const blob = new Blob([await response.arrayBuffer()], { type: 'application/json' });
  useModel({ kind: 'scene', name: name + '.json', main: blob, files: [], sample: name });
}

async function loadSampleList() {
  const select = $('sample');
  const response = await fetch('/v1/samples', { headers: headers() });
  select.textContent = '';
  const none = document.createElement('option');
  none.value = '';
  none.textContent = response.ok ? '(choose a sample)' : '(samples need the bearer token)';
  select.appendChild(none);
  if (!response.ok) return;
  for (const s of (await response.json()).samples) {
    const o = document.createElement('option');
    o.value = s.name;
    o.textContent = s.title;
    o.title = s.description;
    select.appendChild(o);
  }
}

function moveLight(event) {
  const r = $('render').getBoundingClientRect();
  let x = ((event.clientX - r.left) / r.width) * 2 - 1, y = 1 - ((event.clientY - r.top) / r.height) * 2;
  const l = Math.hypot(x, y);
  if (l > 0.98) { x *= 0.98 / l; y *= 0.98 / l; }
  state.light = [x, y];
  $('light-value').textContent = lightDirection().map(fmt).join(', ');
  render();
}

function init() {
  const drop = $('drop');
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => { e.preventDefault(); drop.classList.remove('over'); loadFiles(e.dataTransfer.files); });
  $('file').addEventListener('change', (e) => loadFiles(e.target.files));
  $('sample').addEventListener('change', (e) => loadSample(e.target.value));
  $('environment-file').addEventListener('change', (e) => {
    state.environment = e.target.files[0] || null;
    $('environment-name').hidden = !state.environment;
    $('environment-name').textContent = state.environment ? 'Environment: ' + state.environment.name : '';
    render();
  });
  for (const id of controls) {
    $(id).addEventListener('input', () => {
      for (const o of shown) $(o + '-value').textContent = $(o).value;
      syncControls();
      $('light-value').textContent = lightDirection().map(fmt).join(', ');
      render();
    });
  }
  $('token').value = sessionStorage.getItem('dot3-token') || '';
  $('token').addEventListener('change', () => { sessionStorage.setItem('dot3-token', token()); loadSampleList(); if (state.model) { lint(); render(); } });
  const img = $('render');
  let dragging = false;
  img.addEventListener('pointerdown', (e) => { dragging = true; img.setPointerCapture(e.pointerId); moveLight(e); });
  img.addEventListener('pointermove', (e) => { if (dragging) moveLight(e); });
  img.addEventListener('pointerup', () => { dragging = false; });
  img.addEventListener('keydown', (e) => {
    const step = 0.1, keys = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] };
    if (!keys[e.key]) return;
    e.preventDefault();
    let [x, y] = [state.light[0] + keys[e.key][0], state.light[1] + keys[e.key][1]];
    const l = Math.hypot(x, y);
    if (l > 0.98) { x *= 0.98 / l; y *= 0.98 / l; }
    state.light = [x, y];
    $('light-value').textContent = lightDirection().map(fmt).join(', ');
    render();
  });
  $('pin').addEventListener('click', () => {
    if (!img.src) return;
    $('pinned-image').src = img.src;
    $('pinned-caption').textContent = 'A: ' + describe();
    $('compare').disabled = false;
    $('compare').setAttribute('aria-pressed', 'true');
    $('pinned').hidden = false;
  });
  $('compare').addEventListener('click', () => {
    const on = $('compare').getAttribute('aria-pressed') !== 'true';
    $('compare').setAttribute('aria-pressed', String(on));
    $('pinned').hidden = !on;
  });
  for (const b of document.querySelectorAll('button.copy')) {
    b.addEventListener('click', async () => {
      const text = $(b.dataset.for).value;
      try { await navigator.clipboard.writeText(text); } catch (e) { $(b.dataset.for).select(); document.execCommand('copy'); }
      setStatus('Copied the ' + b.dataset.for + ' command.');
    });
  }
  $('light-value').textContent = lightDirection().map(fmt).join(', ');
  syncControls();
  loadSampleList();
}

document.addEventListener('DOMContentLoaded', init);
