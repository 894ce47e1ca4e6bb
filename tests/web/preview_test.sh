#!/usr/bin/env bash
# Runs preview_test.mjs against a dot3d started here with a bearer token, on a free loopback
# port. Usage: preview_test.sh DOT3D SOURCE_DIR ARTIFACTS. Exit 77 (skipped) only when Chromium is
# not installed (scripts/test installs it).
set -uo pipefail
dot3d=$(realpath "$1")
src=$(realpath "$2")
artifacts=$3
chromium=${DOT3_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium" ]; then
  echo "SKIPPED: $chromium is not installed (scripts/test installs Debian's chromium package)"
  exit 77
fi
if [ ! -d "$src/tests/tools/node_modules/playwright-core" ]; then
  echo "playwright-core is missing: run scripts/tools/npm-tools" >&2
  exit 1
fi
work=$(mktemp -d)
trap 'kill $server 2>/dev/null; rm -rf "$work"' EXIT
# A GLB whose left half mirrors its UVs (uv_mirrored), with a normal map.
python3 - "$work/mirrored.glb" <<'PY'
import json, struct, sys, zlib
def png(w, h, rgba):
    raw = b''.join(b'\x00' + bytes(rgba) * w for _ in range(h))
    def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    return b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0)) + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b'')
normal = png(4, 4, [170, 150, 230, 255])
P, N, U, I = [], [], [], []
n = 4
for r in range(n + 1):
    for c in range(n + 1):
        x, y = -1 + 2 * c / n, 1 - 2 * r / n
        P += [x, y, 0]; N += [0, 0, 1]; U += [abs(x), r / n]
for r in range(n):
    for c in range(n):
        a, b = r * (n + 1) + c, (r + 1) * (n + 1) + c
        I += [a, b, b + 1, a, b + 1, a + 1]
nv = len(P) // 3
binary = struct.pack('<%df' % len(P), *P) + struct.pack('<%df' % len(N), *N) + struct.pack('<%df' % len(U), *U) + struct.pack('<%dH' % len(I), *I)
binary += b'\0' * ((4 - len(binary) % 4) % 4)
img = len(binary)
binary += normal + b'\0' * ((4 - len(normal) % 4) % 4)
o = [0, 12 * nv, 24 * nv, 32 * nv]
g = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
     "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
     "materials": [{"normalTexture": {"index": 0}}], "textures": [{"source": 0}], "images": [{"bufferView": 4, "mimeType": "image/png"}],
     "buffers": [{"byteLength": len(binary)}],
     "bufferViews": [{"buffer": 0, "byteOffset": o[0], "byteLength": 12 * nv}, {"buffer": 0, "byteOffset": o[1], "byteLength": 12 * nv},
                     {"buffer": 0, "byteOffset": o[2], "byteLength": 8 * nv}, {"buffer": 0, "byteOffset": o[3], "byteLength": 2 * len(I)},
                     {"buffer": 0, "byteOffset": img, "byteLength": len(normal)}],
     "accessors": [{"bufferView": 0, "componentType": 5126, "count": nv, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
                   {"bufferView": 1, "componentType": 5126, "count": nv, "type": "VEC3"},
                   {"bufferView": 2, "componentType": 5126, "count": nv, "type": "VEC2"},
                   {"bufferView": 3, "componentType": 5123, "count": len(I), "type": "SCALAR"}]}
j = json.dumps(g).encode(); j += b' ' * ((4 - len(j) % 4) % 4)
open(sys.argv[1], 'wb').write(struct.pack('<III', 0x46546C67, 2, 12 + 8 + len(j) + 8 + len(binary)) + struct.pack('<II', len(j), 0x4E4F534A) + j + struct.pack('<II', len(binary), 0x004E4942) + binary)
PY
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
token=preview-test-token
DOT3_TOKEN=$token "$dot3d" --listen 127.0.0.1:$port 2>"$work/server.log" & server=$!
for i in $(seq 100); do curl -sf localhost:$port/readyz >/dev/null && break; sleep 0.1; done
cd "$src/tests/tools"
timeout 240 node "$src/tests/web/preview_test.mjs" "http://127.0.0.1:$port/" "$token" "$work/mirrored.glb" "$artifacts" \
  "$src/examples/animated/bending_cylinder.glb" "$src/examples/sky.hdr"
rc=$?
[ $rc -ne 0 ] && tail -20 "$work/server.log"
exit $rc
