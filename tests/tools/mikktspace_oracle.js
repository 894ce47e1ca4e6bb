// The MikkTSpace oracle: runs the npm `mikktspace` package (a WASM build of a faithful port of the
// reference implementation) on an unindexed triangle soup.
//   node mikktspace_oracle.js IN.bin OUT.bin
// IN: uint32 corner count N, then N*3 float32 positions, N*3 normals, N*2 texcoords (s, t).
// OUT: N*4 float32 tangents (xyz, w) exactly as the reference returns them.
'use strict';
const fs = require('fs');
const path = require('path');
const { generateTangents } = require(path.join(__dirname, 'node_modules', 'mikktspace'));

const input = fs.readFileSync(process.argv[2]);
const n = input.readUInt32LE(0);
const floats = new Float32Array(input.buffer.slice(input.byteOffset + 4, input.byteOffset + 4 + n * 8 * 4));
const positions = floats.slice(0, n * 3);
const normals = floats.slice(n * 3, n * 6);
const uvs = floats.slice(n * 6, n * 8);
const t0 = process.hrtime.bigint();
const tangents = generateTangents(positions, normals, uvs);
const t1 = process.hrtime.bigint();
fs.writeFileSync(process.argv[3], Buffer.from(tangents.buffer, tangents.byteOffset, tangents.byteLength));
process.stderr.write(`mikktspace: ${n / 3} triangles in ${Number(t1 - t0) / 1e6} ms\n`);
