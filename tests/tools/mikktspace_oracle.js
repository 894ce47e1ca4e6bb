// The MikkTSpace oracle: runs the npm `mikktspace` package (a WASM build of a faithful port of the
// reference implementation) on an unindexed triangle soup.
//   node mikktspace_oracle.js IN.bin OUT.bin
//   node mikktspace_oracle.js --serve     (records on stdin, answers on stdout, until stdin closes)
// IN: uint32 corner count N, then N*3 float32 positions, N*3 normals, N*2 texcoords (s, t).
// OUT: N*4 float32 tangents (xyz, w) exactly as the reference returns them.
// --serve reads any number of IN records back to back and answers each with its OUT record, so a
// test that asks thousands of questions (the differential harness) starts node once.
'use strict';
const fs = require('fs');
const path = require('path');
const { generateTangents } = require(path.join(__dirname, 'node_modules', 'mikktspace'));

// The tangents of one record starting at `offset` in `input` (which must hold all of it).
const solve = (input, offset, n) => {
  const start = input.byteOffset + offset + 4;
  const floats = new Float32Array(input.buffer.slice(start, start + n * 8 * 4));
  return generateTangents(floats.slice(0, n * 3), floats.slice(n * 3, n * 6), floats.slice(n * 6, n * 8));
};

const bytes = (tangents) => Buffer.from(tangents.buffer, tangents.byteOffset, tangents.byteLength);

if (process.argv[2] === '--serve') {
  let pending = Buffer.alloc(0);
  process.stdin.on('data', (chunk) => {
    pending = pending.length ? Buffer.concat([pending, chunk]) : chunk;
    let offset = 0;
    while (pending.length - offset >= 4) {
      const n = pending.readUInt32LE(offset);
      if (pending.length - offset < 4 + n * 32) break;
      process.stdout.write(bytes(n ? solve(pending, offset, n) : new Float32Array(0)));
      offset += 4 + n * 32;
    }
    pending = pending.subarray(offset);
  });
} else {
  const input = fs.readFileSync(process.argv[2]);
  const n = input.readUInt32LE(0);
  const t0 = process.hrtime.bigint();
  const tangents = solve(input, 0, n);
  const t1 = process.hrtime.bigint();
  fs.writeFileSync(process.argv[3], bytes(tangents));
  process.stderr.write(`mikktspace: ${n / 3} triangles in ${Number(t1 - t0) / 1e6} ms\n`);
}
