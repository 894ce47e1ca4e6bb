// Fidelity against <model-viewer>: renders each asset in @google/model-viewer (Debian's Chromium,
// SwiftShader WebGL, driven by playwright-core) and with `dot3 render --shading pbr` from the same
// exact camera at the same size, and scores each pair with the RMS-YIQ metric (below). Writes
// OUT/fidelity.tsv (run, asset, dB) and OUT/<run>/<asset>.png (model-viewer | dot3 | difference),
// prints the table. Run from tests/tools (node_modules):
//   node fidelity.mjs DOT3 OUT [--size N] [--only NAME,NAME] [--dot3-args 'FLAGS']
//                     [--max-worst DB] [--max-median DB]
//
// The metric. For each pixel, pixelmatch's YIQ colour delta of the two renders, each composited
// over white by its alpha: d = 0.5053 dY^2 + 0.299 dI^2 + 0.1957 dQ^2 with the NTSC YIQ weights
// (Kotsarenko and Ramos 2010), 0..35215 for 8-bit RGB. The score is 10 log10(sqrt(mean d^2) /
// 35215) over the pixels either render covers (alpha > 0), in dB: lower is closer. This is the
// number the Khronos glTF Render Fidelity project reports (it takes the candidate's coverage;
// this takes the union of both, so geometry one renderer misses counts against it).
//
// Where glTF leaves an asset's look undefined (BoxBadNormals' zero-length NORMALs) model-viewer
// renders a copy with dot3's definition written in (glbWithDefinedNormals), dot3 the asset.
//
// Runs: `defaults` gives model-viewer no lighting attributes (its "neutral" room, Khronos PBR
// Neutral tone mapping) and dot3 only --shading pbr; `hdr` gives both one generated
// equirectangular .hdr (model-viewer's environment-image, dot3's --environment FILE), recorded
// as pending while this dot3 does not take a file.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import path from 'node:path';
import zlib from 'node:zlib';

const require = createRequire(path.join(process.cwd(), 'package.json'));
const { chromium } = require('playwright-core');

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 ? args.splice(i, 2)[1] : fallback;
};
const size = Number(option('--size', '256'));
const only = option('--only', '');
// Extra dot3 flags for every render (diagnosis: e.g. --exposure 0.38), and the regression bounds
// the suite asserts on the defaults run (exit 1 past them).
const extra = option('--dot3-args', '').split(' ').filter(Boolean);
const maxWorst = Number(option('--max-worst', 'Infinity'));
const maxMedian = Number(option('--max-median', 'Infinity'));
const [dot3, out] = args;
if (!dot3 || !out) {
  console.error('usage: node fidelity.mjs DOT3 OUT [--size N] [--only NAME,NAME]');
  process.exit(2);
}
fs.mkdirSync(out, { recursive: true });
const work = fs.mkdtempSync(path.join(out, 'work-'));

// ---------------------------------------------------------------------------------------------
// PNG: 8-bit RGB/RGBA, non-interlaced (what Chromium and dot3 write), in and out.
const crcTable = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k += 1) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
const crc32 = (buf) => {
  let c = 0xffffffff;
  for (const b of buf) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
};

function decodePng(bytes) {
  let pos = 8;
  let width = 0, height = 0, type = 0;
  const idat = [];
  while (pos < bytes.length) {
    const len = bytes.readUInt32BE(pos);
    const tag = bytes.toString('latin1', pos + 4, pos + 8);
    const body = bytes.subarray(pos + 8, pos + 8 + len);
    if (tag === 'IHDR') {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      type = body[9];
      if (body[8] !== 8 || (type !== 2 && type !== 6) || body[12] !== 0) throw new Error('PNG: want 8-bit RGB(A), not interlaced');
    } else if (tag === 'IDAT') idat.push(body);
    pos += 12 + len;
  }
  const channels = type === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const px = new Uint8Array(width * height * 4);
  let prev = new Uint8Array(stride);
  for (let y = 0; y < height; y += 1) {
    const filter = raw[y * (stride + 1)];
    const line = Uint8Array.from(raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1)));
    for (let x = 0; x < stride; x += 1) {
      const a = x >= channels ? line[x - channels] : 0;
      const b = prev[x];
      const c = x >= channels ? prev[x - channels] : 0;
      let add = 0;
      if (filter === 1) add = a;
      else if (filter === 2) add = b;
      else if (filter === 3) add = (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        add = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      line[x] = (line[x] + add) & 0xff;
    }
    for (let x = 0; x < width; x += 1) {
      for (let k = 0; k < 3; k += 1) px[(y * width + x) * 4 + k] = line[x * channels + k];
      px[(y * width + x) * 4 + 3] = channels === 4 ? line[x * 4 + 3] : 255;
    }
    prev = line;
  }
  return { width, height, px };
}

function encodePng({ width, height, px }) {
  const chunk = (tag, body) => {
    const t = Buffer.concat([Buffer.from(tag, 'latin1'), body]);
    const len = Buffer.alloc(4);
    len.writeUInt32BE(body.length);
    const crc = Buffer.alloc(4);
    crc.writeUInt32BE(crc32(t));
    return Buffer.concat([len, t, crc]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8;
  ihdr[9] = 6;
  const raw = Buffer.alloc(height * (width * 4 + 1));
  for (let y = 0; y < height; y += 1) Buffer.from(px.buffer, px.byteOffset + y * width * 4, width * 4).copy(raw, y * (width * 4 + 1) + 1);
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
                        chunk('IDAT', zlib.deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}

// ---------------------------------------------------------------------------------------------
// The metric (see the top of this file).
const kMaxDelta = 35215;
const overWhite = (v, a) => 255 + (v - 255) * (a / 255);
function yiqDelta(p, q, i) {
  const r1 = overWhite(p[i], p[i + 3]), g1 = overWhite(p[i + 1], p[i + 3]), b1 = overWhite(p[i + 2], p[i + 3]);
  const r2 = overWhite(q[i], q[i + 3]), g2 = overWhite(q[i + 1], q[i + 3]), b2 = overWhite(q[i + 2], q[i + 3]);
  const dr = r1 - r2, dg = g1 - g2, db = b1 - b2;
  const dy = 0.29889531 * dr + 0.58662247 * dg + 0.11448223 * db;
  const di = 0.59597799 * dr - 0.2741761 * dg - 0.32180189 * db;
  const dq = 0.21147017 * dr - 0.52261711 * dg + 0.31114694 * db;
  return 0.5053 * dy * dy + 0.299 * di * di + 0.1957 * dq * dq;
}

export function score(a, b) {
  let sum = 0, covered = 0;
  const delta = new Float64Array(a.width * a.height);
  for (let k = 0; k < a.width * a.height; k += 1) {
    if (a.px[k * 4 + 3] === 0 && b.px[k * 4 + 3] === 0) continue;
    delta[k] = yiqDelta(a.px, b.px, k * 4);
    sum += delta[k] * delta[k];
    covered += 1;
  }
  const db = covered ? 10 * Math.log10(Math.max(Math.sqrt(sum / covered) / kMaxDelta, 1e-10)) : NaN;
  return { db, covered, delta };
}

// model-viewer | dot3 | difference (sqrt(d / 35215) as red on white), each over white.
function sideBySide(a, b, delta) {
  const gap = 4, w = a.width, h = a.height;
  const img = { width: 3 * w + 2 * gap, height: h, px: new Uint8Array((3 * w + 2 * gap) * h * 4).fill(255) };
  for (let y = 0; y < h; y += 1) {
    for (let x = 0; x < w; x += 1) {
      const s = (y * w + x) * 4;
      for (const [panel, src] of [[0, a], [1, b]]) {
        const d = (y * img.width + panel * (w + gap) + x) * 4;
        for (let k = 0; k < 3; k += 1) img.px[d + k] = Math.round(overWhite(src.px[s + k], src.px[s + 3]));
      }
      const d = (y * img.width + 2 * (w + gap) + x) * 4;
      const v = Math.round(255 * (1 - Math.sqrt(delta[y * w + x] / kMaxDelta)));
      img.px[d + 1] = v;
      img.px[d + 2] = v;
    }
  }
  return img;
}

// ---------------------------------------------------------------------------------------------
// Generated assets: UV spheres with one material, written as GLB.
function sphereGlb(file, material) {
  const rings = 48, segs = 96, P = [], N = [], I = [];
  for (let r = 0; r <= rings; r += 1) {
    const phi = (Math.PI * r) / rings;
    for (let s = 0; s <= segs; s += 1) {
      const th = (2 * Math.PI * s) / segs;
      const n = [Math.sin(phi) * Math.sin(th), Math.cos(phi), Math.sin(phi) * Math.cos(th)];
      P.push(...n);
      N.push(...n);
    }
  }
  for (let r = 0; r < rings; r += 1) {
    for (let s = 0; s < segs; s += 1) {
      const a = r * (segs + 1) + s, b = a + segs + 1;
      I.push(a, b, a + 1, a + 1, b, b + 1);
    }
  }
  const nv = P.length / 3;
  const bin = Buffer.concat([Buffer.from(new Float32Array(P).buffer), Buffer.from(new Float32Array(N).buffer),
                             Buffer.from(new Uint32Array(I).buffer)]);
  const gltf = {
    asset: { version: '2.0' }, scene: 0, scenes: [{ nodes: [0] }], nodes: [{ mesh: 0 }],
    meshes: [{ primitives: [{ attributes: { POSITION: 0, NORMAL: 1 }, indices: 2, material: 0 }] }],
    materials: [{ pbrMetallicRoughness: material }],
    buffers: [{ byteLength: bin.length }],
    bufferViews: [{ buffer: 0, byteOffset: 0, byteLength: 12 * nv }, { buffer: 0, byteOffset: 12 * nv, byteLength: 12 * nv },
                  { buffer: 0, byteOffset: 24 * nv, byteLength: 4 * I.length }],
    accessors: [{ bufferView: 0, componentType: 5126, count: nv, type: 'VEC3', min: [-1, -1, -1], max: [1, 1, 1] },
                { bufferView: 1, componentType: 5126, count: nv, type: 'VEC3' },
                { bufferView: 2, componentType: 5125, count: I.length, type: 'SCALAR' }],
  };
  let json = Buffer.from(JSON.stringify(gltf));
  json = Buffer.concat([json, Buffer.alloc((4 - (json.length % 4)) % 4, 0x20)]);
  const head = Buffer.alloc(20);
  head.writeUInt32LE(0x46546c67, 0);
  head.writeUInt32LE(2, 4);
  head.writeUInt32LE(12 + 8 + json.length + 8 + bin.length, 8);
  head.writeUInt32LE(json.length, 12);
  head.writeUInt32LE(0x4e4f534a, 16);
  const binHead = Buffer.alloc(8);
  binHead.writeUInt32LE(bin.length, 0);
  binHead.writeUInt32LE(0x004e4942, 4);
  fs.writeFileSync(file, Buffer.concat([head, json, binHead, bin]));
}

// A small studio as a Radiance .hdr (flat RGBE scanlines), three.js's equirectangular layout
// (top row +Y, centre column +X): a warm overhead softbox, a cool strip on the left, a dim floor.
function writeHdr(file, w = 128, h = 64) {
  const rows = [];
  for (let y = 0; y < h; y += 1) {
    const theta = (Math.PI * (y + 0.5)) / h; // from +Y
    const row = Buffer.alloc(w * 4);
    for (let x = 0; x < w; x += 1) {
      const phi = (2 * Math.PI * (x + 0.5)) / w;
      const d = [-Math.cos(phi) * Math.sin(theta), Math.cos(theta), Math.sin(phi) * Math.sin(theta)];
      let c = d[1] > 0 ? [0.5 + 0.3 * d[1], 0.5 + 0.3 * d[1], 0.55 + 0.35 * d[1]] : [0.25, 0.22, 0.2];
      if (d[1] > 0.8) c = [6, 5.5, 4.5];
      if (Math.abs(d[1]) < 0.5 && d[0] > 0.9) c = [2, 2.5, 3.5];
      const m = Math.max(...c);
      const e = Math.ceil(Math.log2(m) + 1e-9);
      const scale = 256 / 2 ** e;
      row.set([Math.min(255, Math.floor(c[0] * scale)), Math.min(255, Math.floor(c[1] * scale)),
               Math.min(255, Math.floor(c[2] * scale)), e + 128], x * 4);
    }
    rows.push(row);
  }
  fs.writeFileSync(file, Buffer.concat([Buffer.from(`#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y ${h} +X ${w}\n`, 'latin1'), ...rows]));
}

// A GLB's NORMALs of zero length or not finite, which glTF leaves undefined (model-viewer's
// SwiftShader draws them dark red, llvmpipe black), replaced as dot3 defines them: the
// area-weighted normal of the triangles that use the vertex, the sum of their unnormalized
// cross(p1 - p0, p2 - p0). Written to `file` for model-viewer, so that it is scored against what
// the asset is and not against either renderer's undefined behaviour. Handles what the assets
// here hold: FLOAT VEC3 NORMAL and POSITION, no sparse, indices of any unsigned type or none.
function glbWithDefinedNormals(source, file) {
  const glb = fs.readFileSync(source);
  const jsonLength = glb.readUInt32LE(12);
  const gltf = JSON.parse(glb.toString('utf8', 20, 20 + jsonLength));
  const bin = Buffer.from(glb.subarray(20 + jsonLength + 8));
  const view = (index, components, bytes) => {
    const a = gltf.accessors[index], v = gltf.bufferViews[a.bufferView];
    const stride = v.byteStride || components * bytes;
    const at = (i, c) => (v.byteOffset || 0) + (a.byteOffset || 0) + i * stride + c * bytes;
    return { count: a.count, at, type: a.componentType };
  };
  let replaced = 0;
  for (const mesh of gltf.meshes) {
    for (const prim of mesh.primitives) {
      if (prim.attributes.NORMAL === undefined || (prim.mode ?? 4) !== 4) continue;
      const pos = view(prim.attributes.POSITION, 3, 4), nor = view(prim.attributes.NORMAL, 3, 4);
      const p = (i) => [0, 1, 2].map((c) => bin.readFloatLE(pos.at(i, c)));
      const bad = [];
      for (let i = 0; i < nor.count; i += 1) {
        const n = [0, 1, 2].map((c) => bin.readFloatLE(nor.at(i, c)));
        if (!n.every(Number.isFinite) || n.every((x) => x === 0)) bad.push(i);
      }
      if (!bad.length) continue;
      let indices = Array.from({ length: pos.count }, (_, i) => i);
      if (prim.indices !== undefined) {
        const t = gltf.accessors[prim.indices].componentType, bytes = t === 5125 ? 4 : t === 5123 ? 2 : 1;
        const iv = view(prim.indices, 1, bytes);
        const read = bytes === 4 ? 'readUInt32LE' : bytes === 2 ? 'readUInt16LE' : 'readUInt8';
        indices = Array.from({ length: iv.count }, (_, i) => bin[read](iv.at(i, 0)));
      }
      const sum = new Map(bad.map((i) => [i, [0, 0, 0]]));
      for (let t = 0; t + 2 < indices.length; t += 3) {
        const [a, b, c] = [indices[t], indices[t + 1], indices[t + 2]];
        if (!sum.has(a) && !sum.has(b) && !sum.has(c)) continue;
        const p0 = p(a), e1 = p(b).map((x, k) => x - p0[k]), e2 = p(c).map((x, k) => x - p0[k]);
        const f = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        for (const v of [a, b, c]) if (sum.has(v)) sum.get(v).forEach((_, k, s) => { s[k] += f[k]; });
      }
      for (const [i, n] of sum) {
        const l = Math.hypot(...n);
        const u = l > 0 ? n.map((x) => x / l) : [0, 0, 1];
        u.forEach((x, c) => bin.writeFloatLE(x, nor.at(i, c)));
        replaced += 1;
      }
    }
  }
  fs.writeFileSync(file, Buffer.concat([glb.subarray(0, 20 + jsonLength + 8), bin]));
  return replaced;
}

// ---------------------------------------------------------------------------------------------
const assimp = '/usr/share/assimp/models/glTF2';
const src = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
const assets = [
  ['box_textured', `${assimp}/BoxTextured-glTF-Binary/BoxTextured.glb`],
  ['box_texcoords', `${assimp}/BoxTexcoords-glTF/boxTexcoords.gltf`],
  ['two_cylinder_engine', `${assimp}/2CylinderEngine-glTF-Binary/2CylinderEngine.glb`],
  ['texture_transform', `${assimp}/textureTransform/TextureTransformTest.gltf`],
  ['clearcoat', `${assimp}/ClearCoat-glTF/ClearCoatTest.gltf`],
  ['cameras', `${assimp}/cameras/Cameras.gltf`],
  ['morph_cube', `${assimp}/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf`],
  ['simple_skin', `${assimp}/simple_skin/simple_skin.gltf`],
  ['box_bad_normals', `${assimp}/BoxBadNormals-glTF-Binary/BoxBadNormals.glb`],
  ['orb', `${src}/examples/asset-repo/assets/orb.glb`],
  ['mirrored_panel', `${src}/examples/asset-repo/assets/mirrored_panel.glb`],
  ['bending_cylinder', `${src}/examples/animated/bending_cylinder.glb`],
];
const generated = {
  gen_metal_sphere: { baseColorFactor: [0.95, 0.95, 0.95, 1], metallicFactor: 1, roughnessFactor: 0.2 },
  gen_gold_rough: { baseColorFactor: [1, 0.77, 0.34, 1], metallicFactor: 1, roughnessFactor: 0.55 },
  gen_rough_dielectric: { baseColorFactor: [0.8, 0.15, 0.1, 1], metallicFactor: 0, roughnessFactor: 0.8 },
  gen_white_matte: { baseColorFactor: [1, 1, 1, 1], metallicFactor: 0, roughnessFactor: 1 },
};
for (const [name, material] of Object.entries(generated)) {
  const file = path.join(work, `${name}.glb`);
  sphereGlb(file, material);
  assets.push([name, file]);
}
const missing = assets.filter(([, f]) => !fs.existsSync(f));
if (missing.length) {
  console.error(`missing assets (scripts/test installs assimp-testmodels): ${missing.map(([, f]) => f).join(', ')}`);
  process.exit(1);
}
// What model-viewer is given: the asset itself, except where glTF leaves its look undefined.
// BoxBadNormals' top face has four NORMALs of zero length: model-viewer gets a copy with them
// replaced by dot3's defined normal (glbWithDefinedNormals), dot3 the asset as it is.
const referenceFile = new Map();
{
  const [, bad] = assets.find(([n]) => n === 'box_bad_normals');
  const fixed = path.join(work, 'reference', 'BoxBadNormals.glb');
  fs.mkdirSync(path.dirname(fixed), { recursive: true });
  if (glbWithDefinedNormals(bad, fixed) !== 4) {
    console.error('BoxBadNormals: expected 4 zero-length NORMALs to replace');
    process.exit(1);
  }
  referenceFile.set('box_bad_normals', fixed);
}
const mvFile = (name, file) => referenceFile.get(name) ?? file;
const chosen = only ? assets.filter(([n]) => only.split(',').includes(n)) : assets;
const hdr = path.join(work, 'studio.hdr');
writeHdr(hdr);

// Loopback server: the page, model-viewer's self-contained module, each asset's directory.
const moduleFile = path.join(process.cwd(), 'node_modules/@google/model-viewer/dist/model-viewer.min.js');
const page = `<!doctype html><html><head><style>html,body{margin:0;background:transparent}
model-viewer{width:${size}px;height:${size}px;display:block;--poster-color:transparent;--progress-bar-height:0}</style>
<script type="module" src="/model-viewer.min.js"></script></head><body></body></html>`;
const server = http.createServer((req, res) => {
  const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
  let file = null;
  if (url === '/') {
    res.writeHead(200, { 'Content-Type': 'text/html' });
    res.end(page);
    return;
  }
  if (url === '/model-viewer.min.js') file = moduleFile;
  else if (url === '/studio.hdr') file = hdr;
  else {
    const m = /^\/asset\/(\d+)\/(.+)$/.exec(url);
    if (m && assets[Number(m[1])]) {
      const dir = path.dirname(mvFile(...assets[Number(m[1])]));
      const f = path.resolve(dir, m[2]);
      if (f.startsWith(dir + path.sep)) file = f;
    }
  }
  if (!file || !fs.existsSync(file)) {
    res.writeHead(404);
    res.end();
    return;
  }
  const type = file.endsWith('.js') ? 'text/javascript' : file.endsWith('.glb') ? 'model/gltf-binary'
    : file.endsWith('.gltf') ? 'model/gltf+json' : 'application/octet-stream';
  res.writeHead(200, { 'Content-Type': type });
  fs.createReadStream(file).pipe(res);
});
await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
const origin = `http://127.0.0.1:${server.address().port}`;

const browser = await chromium.launch({
  executablePath: process.env.DOT3_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--headless', '--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist',
         '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
});
const started = Date.now();
const rows = [];
let failures = 0;
try {
  const tab = await browser.newPage({ viewport: { width: size + 16, height: size + 16 }, deviceScaleFactor: 1 });
  const errors = [];
  tab.on('pageerror', (e) => errors.push(String(e)));
  await tab.goto(origin + '/');
  await tab.evaluate(async () => {
    await customElements.whenDefined('model-viewer');
    // Full resolution always: model-viewer lowers its render scale when frames are slow.
    customElements.get('model-viewer').minimumRenderScale = 1;
  });
  const probeDot3 = spawnSync(dot3, ['render', assets[0][1], '--size', '8', '--shading', 'pbr', '--environment', hdr,
                                     '-o', path.join(work, 'probe.png')], { encoding: 'utf8' });
  const dot3TakesHdr = probeDot3.status === 0;
  const runs = [['defaults', { mv: {}, dot3: [] }],
                ['hdr', { mv: { 'environment-image': '/studio.hdr' }, dot3: ['--environment', hdr] }]];
  for (const [run, setup] of runs) {
    fs.mkdirSync(path.join(out, run), { recursive: true });
    if (run === 'hdr' && !dot3TakesHdr) {
      const why = (probeDot3.stderr || '').trim().split('\n')[0];
      rows.push({ run, name: '*', dB: NaN, note: `pending: this dot3 does not take --environment FILE (${why})` });
      console.log(`${run}\t*\t-\tpending: this dot3 does not take --environment FILE (${why})`);
      continue;
    }
    for (const [name, file] of chosen) {
      const index = assets.findIndex(([n]) => n === name);
      const t0 = Date.now();
      // 1. model-viewer frames the asset its default way; its camera is then read back and set
      //    as exact attributes (orbit in metres, target, fov) and jumped to, then rendered.
      const cam = await tab.evaluate(async ({ url, attrs, size: s }) => {
        document.querySelectorAll('model-viewer').forEach((e) => e.remove());
        const mv = document.createElement('model-viewer');
        for (const [k, v] of Object.entries(attrs)) mv.setAttribute(k, v);
        mv.setAttribute('interaction-prompt', 'none');
        mv.setAttribute('min-field-of-view', '1deg');
        mv.setAttribute('max-field-of-view', '179deg');
        const loaded = new Promise((resolve, reject) => {
          mv.addEventListener('load', resolve, { once: true });
          mv.addEventListener('error', (e) => reject(new Error('model-viewer error: ' + JSON.stringify(e.detail))), { once: true });
        });
        mv.src = url;
        document.body.appendChild(mv);
        await loaded;
        const frames = (n) => new Promise((resolve) => {
          const step = () => (n-- <= 0 ? resolve() : requestAnimationFrame(step));
          requestAnimationFrame(step);
        });
        await frames(3);
        const o = mv.getCameraOrbit(), t = mv.getCameraTarget(), fov = mv.getFieldOfView();
        mv.cameraOrbit = `${o.theta}rad ${o.phi}rad ${o.radius}m`;
        mv.cameraTarget = `${t.x}m ${t.y}m ${t.z}m`;
        mv.fieldOfView = `${fov}deg`;
        await mv.updateComplete;
        mv.jumpCameraToGoal();
        for (let i = 0; i < 600 && !mv.modelIsVisible; i += 1) await frames(1);
        if (!mv.modelIsVisible) throw new Error('model-viewer never showed the model');
        await frames(5);
        if (mv.getBoundingClientRect().width !== s) throw new Error('model-viewer is not ' + s + ' px wide');
        // The canvas as model-viewer draws it, alpha kept (the page shows it over nothing).
        const png = mv.toDataURL('image/png');
        return { theta: o.theta, phi: o.phi, radius: o.radius, target: [t.x, t.y, t.z], fov, png };
      }, { url: `/asset/${index}/${path.basename(mvFile(name, file))}`, attrs: setup.mv, size });
      const mvPng = Buffer.from(cam.png.split(',')[1], 'base64');
      fs.writeFileSync(path.join(work, `${run}-${name}-mv.png`), mvPng);
      // 2. dot3 from the same eye, target and vertical fov (three.js's spherical coordinates).
      const s = Math.sin(cam.phi);
      const eye = [cam.target[0] + cam.radius * s * Math.sin(cam.theta), cam.target[1] + cam.radius * Math.cos(cam.phi),
                   cam.target[2] + cam.radius * s * Math.cos(cam.theta)];
      const dot3Png = path.join(work, `${run}-${name}-dot3.png`);
      let dB = NaN, note = '';
      {
        const r = spawnSync(dot3, ['render', file, '--size', String(size), '--shading', 'pbr', '--camera',
                                   [...eye, ...cam.target].map((v) => v.toFixed(6)).join(','), '--fov', cam.fov.toFixed(4),
                                   ...setup.dot3, ...extra, '-o', dot3Png], { encoding: 'utf8' });
        if (r.status !== 0) {
          note = `dot3 failed: ${(r.stderr || '').trim()}`;
          failures += 1;
        } else {
          const a = decodePng(mvPng), b = decodePng(fs.readFileSync(dot3Png));
          if (a.width !== b.width || a.height !== b.height) throw new Error(`${name}: sizes differ`);
          const m = score(a, b);
          dB = m.db;
          note = `covered ${m.covered} px`;
          fs.writeFileSync(path.join(out, run, `${name}.png`), encodePng(sideBySide(a, b, m.delta)));
        }
      }
      const camText = `orbit ${(cam.theta * 180 / Math.PI).toFixed(2)}deg ${(cam.phi * 180 / Math.PI).toFixed(2)}deg ` +
                      `${cam.radius.toPrecision(5)}m target ${cam.target.map((v) => v.toPrecision(5)).join(' ')} fov ${cam.fov.toFixed(2)}`;
      rows.push({ run, name, dB, note, camText, seconds: (Date.now() - t0) / 1000 });
      console.log(`${run}\t${name}\t${Number.isNaN(dB) ? '-' : dB.toFixed(2)}\t${note}\t${camText}`);
    }
  }
  if (errors.length) console.log('page errors: ' + errors.join('; '));
} finally {
  await browser.close();
  server.close();
}

const median = (v) => {
  const s = [...v].sort((x, y) => x - y);
  return s.length ? (s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : NaN;
};
let table = 'run\tasset\tdB\tnote\n';
for (const r of rows) table += `${r.run}\t${r.name}\t${Number.isNaN(r.dB) ? '-' : r.dB.toFixed(2)}\t${r.note}\n`;
const summary = [];
for (const run of new Set(rows.map((r) => r.run))) {
  const v = rows.filter((r) => r.run === run && !Number.isNaN(r.dB)).map((r) => r.dB);
  if (v.length) summary.push(`${run}: ${v.length} assets, worst ${Math.max(...v).toFixed(2)} dB, median ${median(v).toFixed(2)} dB`);
  else summary.push(`${run}: pending`);
}
fs.writeFileSync(path.join(out, 'fidelity.tsv'), table);
fs.writeFileSync(path.join(out, 'fidelity.json'), JSON.stringify({ size, seconds: (Date.now() - started) / 1000, rows }, null, 1));
if (!process.env.DOT3_FIDELITY_KEEP) fs.rmSync(work, { recursive: true, force: true });
console.log(summary.join('\n'));
console.log(`${rows.filter((r) => r.name !== '*').length} render pairs in ${((Date.now() - started) / 1000).toFixed(1)} s`);
const scored = rows.filter((r) => r.run === 'defaults');
const values = scored.map((r) => r.dB);
if (scored.length !== chosen.length || values.some((v) => !Number.isFinite(v))) {
  console.log('FAIL not every asset was scored in the defaults run');
  failures += 1;
} else {
  const worst = Math.max(...values), mid = median(values);
  const ok = worst <= maxWorst && mid <= maxMedian;
  console.log(`${ok ? 'ok  ' : 'FAIL'} defaults: worst ${worst.toFixed(2)} dB (bound ${maxWorst}), median ${mid.toFixed(2)} dB (bound ${maxMedian})`);
  if (!ok) failures += 1;
}
process.exit(failures ? 1 : 0);
