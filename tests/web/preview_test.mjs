// The preview page end to end in headless Chromium (Debian's, driven by playwright-core): load
// the page from a real dot3d with auth on, give it the token, upload a GLB, change the light,
// switch to the handedness view, follow a lint finding, change the size, pick a sample, a named
// view, WebP at two qualities and a 16-bit PNG; each step must produce a new image of the right
// size, and after the upload a control's change sends only
// parameters (the model is stored once, /v1/assets). Screenshots go to the artifacts folder.
// Then pbr shading, and an uploaded .hdr environment (the pixels change, bluer under the sky).
//   node preview_test.mjs URL TOKEN GLB ARTIFACTS ANIMATED_GLB SKY_HDR
import crypto from 'node:crypto';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

// playwright-core is installed in tests/tools (the working directory), pinned in its package.json.
const { chromium } = createRequire(path.join(process.cwd(), 'package.json'))('playwright-core');

const [url, token, glb, artifacts, animated, sky] = process.argv.slice(2);
fs.mkdirSync(artifacts, { recursive: true });
let failures = 0;
const check = (ok, what) => {
  console.log((ok ? 'ok   ' : 'FAIL ') + what);
  if (!ok) failures += 1;
};

const browser = await chromium.launch({
  executablePath: process.env.DOT3_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
         '--disable-sync', '--no-first-run'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const origin = new URL(url).origin;
  const foreign = [];
  page.on('request', (r) => { if (!r.url().startsWith(origin) && !r.url().startsWith('blob:') && !r.url().startsWith('data:')) foreign.push(r.url()); });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  // Every request to dot3d's /v1/ routes: method, path and how many body bytes it carried.
  const sent = [];
  page.on('request', (r) => {
    const u = new URL(r.url());
    if (u.origin === origin && u.pathname.startsWith('/v1/')) {
      const data = r.postDataBuffer();
      sent.push({ method: r.method(), path: u.pathname, query: u.search, bytes: data ? data.length : 0 });
    }
  });

  const renders = async () => Number(await page.getAttribute('#render', 'data-renders'));
  const nextImage = async (before, step) => {
    await page.waitForFunction((n) => Number(document.getElementById('render').dataset.renders) > n, before, { timeout: 60000 });
    const size = await page.evaluate(() => [document.getElementById('render').naturalWidth, document.getElementById('render').naturalHeight]);
    await page.screenshot({ path: path.join(artifacts, step + '.png') });
    return size;
  };
  const colours = () => page.evaluate(() => {
    const img = document.getElementById('render');
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const seen = new Set();
    for (let i = 0; i < d.length; i += 4) if (d[i + 3] === 255) seen.add(d[i] + ',' + d[i + 1] + ',' + d[i + 2]);
    return Array.from(seen);
  });

  await page.goto(url);
  check((await page.title()) === 'dot3 preview', 'the page loads');
  check((await page.textContent('#sample')).includes('token'), 'without the token the samples say they need it');
  await page.fill('#token', token);
  await page.dispatchEvent('#token', 'change');
  await page.waitForFunction(() => document.querySelectorAll('#sample option').length > 1, null, { timeout: 20000 });
  check(true, 'with the token the sample list loads');

  // Upload a GLB.
  let n = await renders();
  await page.setInputFiles('#file', glb);
  let size = await nextImage(n, '1-uploaded');
  check(size[0] === 256 && size[1] === 256, 'the uploaded GLB renders at 256x256 (got ' + size + ')');
  await page.waitForFunction(() => document.querySelectorAll('#lint-list button').length > 0, null, { timeout: 20000 });
  const findings = await page.$$eval('#lint-list button', (bs) => bs.map((b) => b.dataset.code));
  check(findings.includes('uv_mirrored'), 'the lint list shows the asset\'s uv_mirrored finding (' + findings + ')');
  check((await page.textContent('#lint-summary')).includes('warnings'), 'the lint summary counts');

  // Playwright does not show a File body's bytes: the id the page renders by must be the GLB's SHA-256.
  const id = crypto.createHash('sha256').update(fs.readFileSync(glb)).digest('hex');
  const uploads = sent.filter((r) => r.path === '/v1/assets' || r.path === '/v1/render');
  check(uploads.length === 1 && uploads[0].method === 'POST' && uploads[0].path === '/v1/assets' &&
        sent.some((r) => r.path === '/v1/assets/' + id + '/render'),
        'the GLB was uploaded once, to /v1/assets, and rendered by its id (' + JSON.stringify(uploads) + ')');
  const since = sent.length;

  // Change the light by dragging on the image.
  const before = await page.getAttribute('#render', 'src');
  n = await renders();
  const box = await page.locator('#render').boundingBox();
  await page.mouse.move(box.x + box.width * 0.8, box.y + box.height * 0.2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width * 0.85, box.y + box.height * 0.3, { steps: 3 });
  await page.mouse.up();
  size = await nextImage(n, '2-light-moved');
  check(size[0] === 256 && size[1] === 256, 'the relit image is 256x256');
  check((await page.getAttribute('#render', 'src')) !== before, 'a new image came back for the new light');
  check((await page.inputValue('#curl')).includes('light='), 'the curl command carries the light');

  // The light colour and the keyboard.
  n = await renders();
  await page.fill('#light-color', '#ff8040');
  size = await nextImage(n, '3-light-colour');
  check(size[0] === 256, 'a new image for the light colour');
  n = await renders();
  await page.focus('#render');
  await page.keyboard.press('ArrowLeft');
  size = await nextImage(n, '4-keyboard-light');
  check(size[0] === 256, 'the arrow keys move the light too');
  const moves = sent.slice(since).filter((r) => r.path.endsWith('/render'));
  const uploadsSince = sent.slice(since).filter((r) => r.path === '/v1/assets' || r.path === '/v1/render' || r.bytes > 0);
  check(moves.length >= 3 && uploadsSince.length === 0 &&
        moves.every((r) => r.method === 'GET' && r.path === '/v1/assets/' + id + '/render' && r.bytes === 0 && r.query.includes('light=')),
        'the light moves sent only parameters: ' + moves.length + ' GET /v1/assets/{id}/render, no model (' +
        JSON.stringify(uploadsSince.slice(0, 3)) + ')');

  // The handedness view: both of its colours (the asset is half mirrored).
  n = await renders();
  await page.selectOption('#view', 'handedness');
  size = await nextImage(n, '5-handedness');
  check(size[0] === 256 && size[1] === 256, 'the handedness view is 256x256');
  const seen = await colours();
  check(seen.includes('64,160,255') && seen.includes('255,96,32'), 'the handedness view shows w = +1 blue and w = -1 orange');
  check((await page.inputValue('#curl')).includes('view=handedness') && (await page.inputValue('#cli')).includes('--view handedness'),
        'curl and CLI commands follow the view');

  // A lint finding switches to the lint view.
  n = await renders();
  await page.click('#lint-list button[data-code="uv_mirrored"]');
  size = await nextImage(n, '6-lint-view');
  check((await page.inputValue('#view')) === 'lint' && size[0] === 256, 'clicking a finding shows the lint view');
  check((await colours()).includes('255,96,32'), 'the lint view colours the mirrored triangles');

  // Compare: pin A, change the size.
  await page.click('#pin');
  check(await page.isVisible('#pinned-image'), 'the pinned image A shows beside the current one');
  n = await renders();
  await page.selectOption('#size', '128');
  size = await nextImage(n, '7-compare-size-128');
  check(size[0] === 128 && size[1] === 128, 'the size control gives 128x128 (got ' + size + ')');

  // A built-in sample.
  n = await renders();
  await page.selectOption('#view', 'shaded');
  await page.selectOption('#sample', 'bumpy-sphere');
  size = await nextImage(n, '8-sample');
  check(size[0] === 128, 'the bumpy-sphere sample renders');
  check((await page.inputValue('#curl')).includes('/v1/samples/bumpy-sphere'), 'the curl command fetches the sample first');

  // A named view in place of yaw and pitch: the request asks for view_preset=top and no yaw, and
  // the pixels change.
  const lastRender = () => sent.filter((r) => r.path.endsWith('/render')).at(-1).query;
  const digest = () => page.evaluate(() => {
    const img = document.getElementById('render');
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    let h = 0;
    for (const v of g.getImageData(0, 0, c.width, c.height).data) h = (h * 31 + v) >>> 0;
    return h;
  });
  const orbit = await digest();
  n = await renders();
  await page.selectOption('#view-preset', 'top');
  size = await nextImage(n, '9-view-preset-top');
  check(lastRender().includes('view_preset=top') && !lastRender().includes('yaw='),
        'the view control asks for view_preset=top in place of yaw and pitch (' + lastRender() + ')');
  check(size[0] === 128 && (await digest()) !== orbit, 'the top view is a new image (other pixels)');
  check(await page.isDisabled('#yaw'), 'yaw is disabled under a named view');
  check((await page.inputValue('#cli')).includes('--view-preset top'), 'the CLI command carries --view-preset top');

  // The format and quality: WebP at 95 then 10 is WebP, and smaller at 10.
  const setRange = (selector, value) => page.$eval(selector, (e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }, value);
  n = await renders();
  await page.selectOption('#format', 'webp');
  await nextImage(n, '10-webp');
  check((await page.getAttribute('#render', 'data-type')) === 'image/webp' && lastRender().includes('format=webp'),
        'the format control gives image/webp (' + (await page.getAttribute('#render', 'data-type')) + ')');
  check(!(await page.isDisabled('#quality')) && (await page.isDisabled('#bit-depth')), 'quality on and 16 bits off for WebP');
  n = await renders();
  await setRange('#quality', '95');
  await nextImage(n, '11-webp-quality-95');
  const fine = Number(await page.getAttribute('#render', 'data-bytes'));
  n = await renders();
  await setRange('#quality', '10');
  await nextImage(n, '12-webp-quality-10');
  const coarse = Number(await page.getAttribute('#render', 'data-bytes'));
  check(lastRender().includes('quality=10') && coarse < fine, 'quality 10 is smaller than 95 (' + coarse + ' < ' + fine + ' bytes)');
  check((await page.inputValue('#cli')).includes('--format webp --quality 10') && (await page.inputValue('#cli')).includes('-o render.webp') &&
        (await page.inputValue('#curl')).includes('-o render.webp'), 'the commands carry the format and write .webp');

  // 16 bits a channel: the normal view as a 16-bit PNG (IHDR's bit depth, byte 24).
  n = await renders();
  await page.selectOption('#format', 'png');
  await page.selectOption('#view', 'normal');
  await nextImage(n, '13-normal-8-bit');
  check((await page.getAttribute('#render', 'data-bit-depth')) === '8', 'the normal view comes as an 8-bit PNG by default');
  n = await renders();
  await page.selectOption('#bit-depth', '16');
  await nextImage(n, '14-normal-16-bit');
  check((await page.getAttribute('#render', 'data-bit-depth')) === '16' && (await page.getAttribute('#render', 'data-type')) === 'image/png' &&
        lastRender().includes('bit_depth=16') && !lastRender().includes('quality='),
        'the bit depth control gets a 16-bit PNG of the normal view (IHDR bit depth ' +
        (await page.getAttribute('#render', 'data-bit-depth')) + ', ' + lastRender() + ')');
  check((await page.textContent('#status')).includes('16 bits a channel'), 'the status line says 16 bits a channel');
  n = await renders();
  await page.selectOption('#bit-depth', '8');
  await page.selectOption('#view', 'shaded');
  await page.selectOption('#view-preset', '');
  await nextImage(n, '15-reset');

  // Sheets: four views in a 2x2 grid of 128 cells (a 4-pixel gap, an 11-pixel caption under
  // each), then an 8-frame turntable as one animated image, APNG then WebP.
  n = await renders();
  await page.selectOption('#sheet', 'views');
  size = await nextImage(n, '15a-contact-sheet');
  const asked = () => decodeURIComponent(lastRender());
  check(asked().includes('views=front,right,top,iso') && !asked().includes('yaw=') && !asked().includes('view_preset='),
        'the sheet control asks for views=front,right,top,iso in place of yaw and pitch (' + asked() + ')');
  check(size[0] === 260 && size[1] === 282, 'the contact sheet is 260x282 (got ' + size + ')');
  check(await page.isDisabled('#yaw') && await page.isDisabled('#view-preset'), 'yaw and the named view are disabled under a contact sheet');
  check((await page.inputValue('#cli')).includes('--views front,right,top,iso'), 'the CLI command carries --views');
  n = await renders();
  await page.selectOption('#sheet', 'turntable-animated');
  size = await nextImage(n, '15b-turntable-apng');
  check(asked().includes('turntable=8') && asked().includes('animated=1') && size[0] === 128 &&
        (await page.getAttribute('#render', 'data-type')) === 'image/png',
        'the animated turntable is a 128-pixel APNG (' + asked() + ', ' + size + ')');
  check(await page.isDisabled('#format option:has-text("jpeg")'), 'JPEG cannot be chosen for an animation');
  n = await renders();
  await page.selectOption('#format', 'webp');
  await nextImage(n, '15c-turntable-webp');
  check((await page.getAttribute('#render', 'data-type')) === 'image/webp' && asked().includes('format=webp'),
        'and an animated WebP with format webp');
  n = await renders();
  await page.selectOption('#format', 'png');
  await page.selectOption('#sheet', '');
  await nextImage(n, '15d-reset');

  // Shading: pbr in the built-in studio, then an uploaded .hdr (blue sky above, grey ground),
  // stored with the model as multipart (POST /v1/assets) and rendered by the new id; each a new
  // image, decoded and compared.
  const blueness = () => page.evaluate(() => {
    const img = document.getElementById('render');
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let sum = 0, count = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i + 3] === 255) { sum += d[i + 2] - d[i]; count += 1; }
    return count ? sum / count : 0;
  });
  const dot3Digest = await digest();
  n = await renders();
  await page.selectOption('#shading', 'pbr');
  await nextImage(n, '19-pbr-neutral');
  const pbrDigest = await digest(), pbrBlue = await blueness();
  check(lastRender().includes('shading=pbr') && pbrDigest !== dot3Digest,
        'the shading control renders pbr, a new image (' + lastRender() + ')');
  check(!(await page.isDisabled('#environment-intensity')), 'the environment controls are enabled under pbr');
  const posts = sent.filter((r) => r.method === 'POST' && r.path === '/v1/assets').length;
  await page.selectOption('#environment', 'file');
  await page.setInputFiles('#environment-file', sky);
  await page.waitForFunction(() => document.getElementById('render').dataset.environment === 'sky.hdr', null, { timeout: 60000 });
  await page.screenshot({ path: path.join(artifacts, '20-pbr-sky.png') });
  const skyPosts = sent.filter((r) => r.method === 'POST' && r.path === '/v1/assets');
  const skyRender = sent.filter((r) => r.method === 'GET' && r.path.endsWith('/render')).at(-1);
  // (Chromium does not hand playwright a multipart body with files, so its size is not checked.)
  check(skyPosts.length === posts + 1 && skyRender.query.includes('shading=pbr'),
        'the uploaded environment is stored with the model once (POST /v1/assets) and rendered by id (' +
        skyPosts.length + ' uploads, last render ' + skyRender.path + ')');
  const skyBlue = await blueness();
  check((await digest()) !== pbrDigest && skyBlue > pbrBlue + 2,
        'the sky environment gives a new, bluer image (blue - red ' + pbrBlue.toFixed(1) + ' -> ' + skyBlue.toFixed(1) + ')');
  check((await page.inputValue('#curl')).includes("environment=@sky.hdr") && (await page.inputValue('#cli')).includes('--environment sky.hdr'),
        'the curl and CLI commands carry the environment');
  const sentBeforeTurn = sent.length;
  n = await renders();
  await setRange('#environment-rotation', '90');
  await nextImage(n, '20b-pbr-sky-turned');
  const turn = sent.slice(sentBeforeTurn);
  check(turn.length > 0 && turn.every((r) => r.method === 'GET' && r.bytes === 0 && r.query.includes('environment_rotation=90')),
        'under the uploaded sky a slider move sends only parameters (' + JSON.stringify(turn.map((r) => r.method + ' ' + r.path)) + ')');
  n = await renders();
  await page.selectOption('#shading', 'dot3');
  await nextImage(n, '21-dot3-again');
  check((await page.isDisabled('#environment')) && !lastRender().includes('shading='), 'back to dot3: the environment controls are disabled');

  // An animated GLB: a time, then a 4-frame sheet (4 columns of 128).
  n = await renders();
  await page.setInputFiles('#file', animated);
  await nextImage(n, '16-animated');
  const rest = await page.getAttribute('#render', 'src');
  n = await renders();
  await page.fill('#time', '0.8');
  size = await nextImage(n, '17-animated-time');
  check(size[0] === 128 && (await page.inputValue('#curl')).includes('time=0.8'), 'the time control renders the pose at 0.8 s');
  check((await page.getAttribute('#render', 'src')) !== rest, 'a new image for the new time');
  n = await renders();
  await page.selectOption('#frames', '4');
  size = await nextImage(n, '18-frame-sheet');
  check(size[0] === 512 && size[1] === 128, 'a 4-frame sheet is 512x128 (got ' + size + ')');
  check((await page.inputValue('#cli')).includes('--frames 4'), 'the CLI command carries the sheet');

  check(foreign.length === 0, 'no request left dot3d (works offline): ' + foreign.join(' '));
  check(errors.length === 0, 'no script errors: ' + errors.join(' '));
} finally {
  await browser.close();
}
process.exit(failures ? 1 : 0);
