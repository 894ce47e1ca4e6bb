// The npm test tools' own version guard, run by CTest (NpmTools.NodeVersionGuard) before the tests
// that need them: every tool pinned in package.json must be installed at its pin, this node must
// satisfy each one's `engines.node`, and each must load under it (loading playwright-core runs
// playwright's own Node.js version check). Exit 1 with what to install or run when not.
//   node node_version_guard.js
'use strict';
const { spawnSync } = require('child_process');
const fs = require('fs');
const path = require('path');

const running = process.versions.node;
const [major, minor, patch] = running.split('.').map(Number);
const problems = [];
let minimum = 0;
let tooOld = false; // a version problem, not just a stale install

// Only the `>=X[.Y[.Z]]` form (what the pinned tools use); anything else is reported, not guessed.
const satisfies = (range) => {
  const m = /^>=\s*(\d+)(?:\.(\d+))?(?:\.(\d+))?$/.exec(range.trim());
  if (!m) return null;
  const want = [Number(m[1]), Number(m[2] || 0), Number(m[3] || 0)];
  minimum = Math.max(minimum, want[0]);
  const have = [major, minor, patch];
  for (let i = 0; i < 3; i += 1) if (have[i] !== want[i]) return have[i] > want[i];
  return true;
};

// Modules that only run in a browser page (the fidelity test serves them to Chromium).
const kBrowserModules = new Set(['@google/model-viewer']);

const pins = JSON.parse(fs.readFileSync(path.join(__dirname, 'package.json'), 'utf8')).dependencies;
for (const [name, pin] of Object.entries(pins)) {
  const manifest = path.join(__dirname, 'node_modules', name, 'package.json');
  if (!fs.existsSync(manifest)) {
    problems.push(`${name} ${pin} is not installed: run scripts/tools/npm-tools`);
    continue;
  }
  const pkg = JSON.parse(fs.readFileSync(manifest, 'utf8'));
  if (pkg.version !== pin) {
    problems.push(`${name} ${pkg.version} is installed but package.json pins ${pin}: run scripts/tools/npm-tools`);
    continue;
  }
  const range = pkg.engines && pkg.engines.node;
  if (range) {
    const ok = satisfies(range);
    if (ok === null) problems.push(`${name} ${pin} asks for node "${range}", which this guard cannot read`);
    else if (!ok) {
      problems.push(`${name} ${pin} needs node ${range}`);
      tooOld = true;
    }
  }
  // Load it in a child under this node: a tool's own guard (playwright-core's) exits there. An
  // ES module command-line tool (@gltf-transform/cli) is run with --version instead; a module
  // that only runs in a browser (@google/model-viewer: it needs the DOM) only has to have its
  // main file there, which the page loads.
  const bin = pkg.type === 'module' && pkg.bin && Object.values(pkg.bin)[0];
  const browserOnly = kBrowserModules.has(name);
  const load = bin
    ? spawnSync(process.execPath, [path.join(__dirname, 'node_modules', name, bin), '--version'],
                { encoding: 'utf8', timeout: 60000 })
    : browserOnly
    ? (fs.existsSync(path.join(__dirname, 'node_modules', name, pkg.main))
        ? { status: 0 } : { status: 1, stderr: `${pkg.main} is missing` })
    : spawnSync(process.execPath, ['-e', `require(${JSON.stringify(path.join(__dirname, 'node_modules', name))})`],
                { encoding: 'utf8', timeout: 60000 });
  if (load.status !== 0) {
    const guard = /requires Node\.js (\d+)/i.exec(String(load.stderr));
    if (guard) {
      tooOld = true;
      minimum = Math.max(minimum, Number(guard[1]));
    }
    problems.push(`${name} ${pin} does not load under Node.js ${running}: ` +
                  (String(load.stderr || '').trim() || String(load.error || `exit ${load.status}`)));
  }
}

if (problems.length > 0) {
  console.error(`dot3: the npm test tools (tests/tools) do not run under Node.js ${running} (${process.execPath}):`);
  for (const p of problems) console.error('  - ' + p);
  if (!tooOld) process.exit(1);
  const need = Math.max(minimum, 18);
  const how = need <= 18 ? "install Debian 12's nodejs and npm (apt-get install nodejs npm: Node.js 18) or Node.js 20 or newer"
                         : `install Node.js ${need} or newer (Debian 12's own nodejs is 18)`;
  console.error(`Node.js >= ${need} required; ${how}, then run scripts/tools/npm-tools.`);
  process.exit(1);
}
console.log(`ok: Node.js ${running} runs the npm test tools (${Object.entries(pins).map(([n, v]) => n + ' ' + v).join(', ')}); ` +
            `they need Node.js >= ${minimum || 'any'}`);
