// Runs the Khronos glTF-Validator (npm gltf-validator) on a GLB and prints its report summary
// as JSON: {"numErrors", "numWarnings", "messages": [first errors]}. Exit 0 either way; the
// caller judges. Usage: node validate_gltf.js FILE.glb
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require(path.join(__dirname, 'node_modules', 'gltf-validator'));

const data = new Uint8Array(fs.readFileSync(process.argv[2]));
validator.validateBytes(data, { maxIssues: 100 }).then((report) => {
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  process.stdout.write(JSON.stringify({
    numErrors: report.issues.numErrors,
    numWarnings: report.issues.numWarnings,
    messages: errors.slice(0, 10).map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`),
  }) + '\n');
}).catch((e) => {
  process.stdout.write(JSON.stringify({ numErrors: -1, messages: [String(e)] }) + '\n');
});
