// Runs the Khronos glTF-Validator (npm gltf-validator) on each .gltf/.glb named on the command
// line and prints one JSON line per file: {"file", "numErrors", "errors": ["CODE POINTER", ...]}.
// External resources (buffers, images) are read from the file's own folder only, as dot3 lint
// does; a URI leaving that folder is reported as not loaded. Exit 0 either way; the caller judges.
// Usage: node validate_corpus.js FILE...
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require(path.join(__dirname, 'node_modules', 'gltf-validator'));

async function validate(file) {
  const dir = path.dirname(path.resolve(file));
  const data = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(data, {
    maxIssues: 0,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
      const target = path.resolve(dir, decodeURIComponent(uri));
      if (path.dirname(target) !== dir && !target.startsWith(dir + path.sep)) {
        reject(new Error('outside the asset folder'));
        return;
      }
      fs.readFile(target, (err, bytes) => (err ? reject(err) : resolve(new Uint8Array(bytes))));
    }),
  });
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  return {
    file,
    numErrors: report.issues.numErrors,
    errors: errors.map((m) => `${m.code} ${m.pointer || ''}`),
    messages: errors.slice(0, 5).map((m) => m.message),
  };
}

(async () => {
  for (const file of process.argv.slice(2)) {
    let line;
    try {
      line = await validate(file);
    } catch (e) {
      line = { file, numErrors: -1, errors: [], messages: [String(e)] };
    }
    process.stdout.write(JSON.stringify(line) + '\n');
  }
})();
