#!/usr/bin/env bash
# Runs the README's curl examples against a real dot3d on a free loopback port, with the files
# they name made first. Every example must answer 2xx. Usage: readme_examples_test.sh DOT3D DOT3 SOURCE_DIR
set -uo pipefail
dot3d=$(realpath "$1")
src=$(realpath "$3")
work=$(mktemp -d)
trap 'kill $server 2>/dev/null; kill $secure 2>/dev/null; rm -rf "$work"' EXIT
cd "$work"
mkdir -p examples/animated && cp "$src/examples/animated/bending_cylinder.glb" examples/animated/
cp "$src/examples/sky.hdr" "$src/examples/sky.exr" examples/
python3 - "$src" <<'PY'
import base64, json, math, struct, sys, zlib
def png(w, h, rgba):
    raw = b''.join(b'\x00' + bytes(rgba) * w for _ in range(h))
    def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    return b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0)) + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b'')
normal = png(4, 4, [128, 140, 240, 255])
P = [0,0,0, 1,0,0, 1,1,0, 0,1,0]; N = [0,0,1]*4; U = [0,1, 1,1, 1,0, 0,0]; I = [0,1,2, 0,2,3]
binary = struct.pack('<12f', *P) + struct.pack('<12f', *N) + struct.pack('<8f', *U) + struct.pack('<6H', *I) + b'\0\0\0\0'
gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{"normalTexture": {"index": 0}}], "textures": [{"source": 0}], "images": [{"uri": "normal.png"}],
        "buffers": [{"uri": "model.bin", "byteLength": len(binary)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 96, "byteLength": 32}, {"buffer": 0, "byteOffset": 128, "byteLength": 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                      {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
                      {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}]}
open('model.gltf', 'w').write(json.dumps(gltf)); open('model.bin', 'wb').write(binary); open('normal.png', 'wb').write(normal)
# The GLB: the same with the image in a buffer view.
img_off = len(binary)
glb_bin = binary + normal + b'\0' * ((4 - len(normal) % 4) % 4)
g = json.loads(json.dumps(gltf))
g["buffers"] = [{"byteLength": len(glb_bin)}]
g["bufferViews"].append({"buffer": 0, "byteOffset": img_off, "byteLength": len(normal)})
g["images"] = [{"bufferView": 4, "mimeType": "image/png"}]
# A camera node, for the README's camera=asset example.
g["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]
g["nodes"].append({"camera": 0, "translation": [0.5, 0.5, 2]}); g["scenes"][0]["nodes"] = [0, 1]
j = json.dumps(g).encode(); j += b' ' * ((4 - len(j) % 4) % 4)
open('model.glb', 'wb').write(struct.pack('<III', 0x46546C67, 2, 12 + 8 + len(j) + 8 + len(glb_bin)) + struct.pack('<II', len(j), 0x4E4F534A) + j + struct.pack('<II', len(glb_bin), 0x004E4942) + glb_bin)
# sofa.glb: the same GLB with a second material chosen by the variant "leather brown".
g["materials"].append({"normalTexture": {"index": 0}, "pbrMetallicRoughness": {"baseColorFactor": [0.4, 0.25, 0.1, 1]}})
g["extensionsUsed"] = ["KHR_materials_variants"]
g["extensions"] = {"KHR_materials_variants": {"variants": [{"name": "leather brown"}]}}
g["meshes"][0]["primitives"][0]["extensions"] = {"KHR_materials_variants": {"mappings": [{"material": 1, "variants": [0]}]}}
j = json.dumps(g).encode(); j += b' ' * ((4 - len(j) % 4) % 4)
open('sofa.glb', 'wb').write(struct.pack('<III', 0x46546C67, 2, 12 + 8 + len(j) + 8 + len(glb_bin)) + struct.pack('<II', len(j), 0x4E4F534A) + j + struct.pack('<II', len(glb_bin), 0x004E4942) + glb_bin)
open('scene.json', 'w').write(json.dumps({"mesh": {"positions": P, "normals": N, "uvs": U, "indices": I},
    "textures": {"normal": "data:image/png;base64," + base64.b64encode(normal).decode()}, "output": {"width": 64, "height": 64}}))
open('options.json', 'w').write(json.dumps({"output": {"width": 64, "height": 64}, "lights": [{"direction": [0, 0, -1]}]}))
# The examples: curl lines of the README's sh blocks (with their continuations).
lines, block, cur = [], False, ''
for line in open(sys.argv[1] + '/README.md'):
    s = line.rstrip('\n')
    if s.startswith('```'):
        block = s.strip() == '```sh'
        continue
    if not block:
        continue
    s = s.split('  #')[0].rstrip() if not cur else s
    if cur or s.lstrip().startswith('curl') or s.startswith('DOT3_TOKEN='):
        cur += s.rstrip('\\').strip() + ' '
        if not s.endswith('\\'):
            lines.append(cur.strip()); cur = ''
open('examples.txt', 'w').write('\n'.join(lines) + '\n')
PY
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"$dot3d" --listen 127.0.0.1:$port 2>server.log & server=$!
for i in $(seq 100); do curl -sf localhost:$port/readyz >/dev/null && break; sleep 0.1; done
spot=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
DOT3_TOKEN=s3cret "$dot3d" --listen 127.0.0.1:$spot 2>secure.log & secure=$!
for i in $(seq 100); do curl -sf localhost:$spot/readyz >/dev/null && break; sleep 0.1; done
passed=0 failed=0 job="" asset=""
while IFS= read -r example; do
  [ -z "$example" ] && continue
  case "$example" in DOT3_TOKEN=*) continue ;; esac # starts a server: the secure one stands in
  cmd=${example//localhost:8080/localhost:$port}
  if [[ "$example" == *"Bearer s3cret"* ]]; then cmd=${example//localhost:8080/localhost:$spot}; fi
  if [[ "$cmd" == *"5f0c..."* ]]; then
    [ -n "$job" ] || { echo "FAIL no job id for: $example"; failed=$((failed + 1)); continue; }
    for i in $(seq 100); do curl -s localhost:$port/v1/jobs/$job | grep -q '"done"' && break; sleep 0.1; done
    cmd=${cmd//5f0c.../$job}
  fi
  if [[ "$cmd" == *"<id>"* ]]; then
    # The id the last upload to /v1/assets answered.
    [ -n "$asset" ] || { echo "FAIL no asset id for: $example"; failed=$((failed + 1)); continue; }
    cmd=${cmd//<id>/$asset}
  fi
  code=$(bash -c "${cmd/curl /curl -s -o body.out -w '%{http_code}' }" 2>&1 | tail -c 3)
  if [[ "$cmd" == *"/v1/assets" ]] && [[ "$code" == 2?? ]]; then
    asset=$(python3 -c 'import json,sys; print(json.load(open("body.out"))["id"])' 2>/dev/null)
  fi
  if [[ "$cmd" == *"/v1/jobs "* ]] || [[ "$cmd" == *"/v1/jobs" ]]; then
    job=$(bash -c "${cmd/curl /curl -s }" | python3 -c 'import json,sys; print(json.loads(sys.stdin.read().split("\r\n\r\n")[-1])["id"])' 2>/dev/null)
  fi
  if [[ "$code" == 2?? ]]; then
    # The runner's -o body.out came first; give the example's own -o file what it asked for, so
    # later examples can use it.
    if [[ "$cmd" =~ \ -o\ ([^ ]+) ]]; then cp body.out "${BASH_REMATCH[1]}"; fi
    passed=$((passed + 1)); echo "ok   $code $example"
  else
    failed=$((failed + 1)); echo "FAIL $code $example"; head -c 300 body.out 2>/dev/null; echo
  fi
done < examples.txt
echo "$passed passed, $failed failed"
[ "$failed" = 0 ] && [ "$passed" -ge 10 ]
