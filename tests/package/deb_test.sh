#!/usr/bin/env bash
# tests/package/deb_test.sh BUILD_DIR SOURCE_DIR: builds the Debian package with CPack, checks what
# it holds, installs it with apt into a fresh Debian 12 root (debootstrap, minbase) and runs it
# there: `dot3 render` of an asset to a PNG, the man pages, and dot3d started from the unit's
# ExecStart answering /healthz and a render over loopback. What a CI job that installs the release
# .deb gets, on a system that has nothing else of dot3's.
#
# Needs root (or passwordless sudo) for debootstrap and chroot, and Debian's archive
# (deb.debian.org, or DOT3_DEB_MIRROR). Skips (exit 77) without root. The fresh root is made in
# a temporary directory and removed at the end; DOT3_DEB_ROOT_CACHE=FILE.tar keeps a tarball of
# the bare debootstrap result to start from next time (the suite leaves it unset: always fresh).
set -euo pipefail
build=$(cd "$1" && pwd)
source_dir=$(cd "$2" && pwd)
mirror=${DOT3_DEB_MIRROR:-http://deb.debian.org/debian}

sudo=()
if [ "$(id -u)" -ne 0 ]; then
    if ! sudo -n true 2>/dev/null; then
        echo "SKIP: installing into a fresh root needs root or passwordless sudo"
        exit 77
    fi
    sudo=(sudo -n)
fi
fail() {
    echo "FAIL: $*" >&2
    exit 1
}

# 1. The package.
rm -f "$build"/dot3_*_amd64.deb
(cd "$build" && cpack -G DEB >cpack.log 2>&1) || { cat "$build/cpack.log"; fail "cpack -G DEB failed"; }
debs=("$build"/dot3_*_amd64.deb)
[ -f "${debs[0]}" ] || fail "cpack made no dot3_<version>_amd64.deb in $build"
deb=${debs[0]}
echo "package: $(basename "$deb") ($(stat -c %s "$deb") bytes)"
contents=$(dpkg-deb -c "$deb")
for path in ./usr/bin/dot3 ./usr/bin/dot3d ./usr/lib/systemd/system/dot3d.service \
    ./usr/share/man/man1/dot3.1.gz ./usr/share/man/man1/dot3d.1.gz ./etc/default/dot3d; do
    grep -q " $path\$" <<<"$contents" || fail "the package lacks $path"
done
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
# dpkg-shlibdeps found the linked libraries; Mesa's drivers are named by hand.
for dep in libegl1 libpng16-16 libjpeg62-turbo libegl-mesa0 libgl1-mesa-dri; do
    grep -q "\b$dep\b" <<<"$depends" || fail "Depends does not name $dep"
done
[ "$(dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles)" = /etc/default/dot3d ] ||
    fail "/etc/default/dot3d is not a conffile"

# 2. A fresh Debian 12 root.
root=$(mktemp -d /var/tmp/dot3-deb-root.XXXXXX)
dot3d_pid=
cleanup() {
    [ -n "$dot3d_pid" ] && "${sudo[@]}" kill "$dot3d_pid" 2>/dev/null || true
    "${sudo[@]}" umount "$root/proc" 2>/dev/null || true
    "${sudo[@]}" rm -rf --one-file-system "$root"
}
trap cleanup EXIT
start=$SECONDS
if [ -n "${DOT3_DEB_ROOT_CACHE:-}" ] && [ -f "$DOT3_DEB_ROOT_CACHE" ]; then
    "${sudo[@]}" tar -xf "$DOT3_DEB_ROOT_CACHE" -C "$root"
else
    "${sudo[@]}" timeout 900 debootstrap --variant=minbase bookworm "$root" "$mirror" \
        >"$build/debootstrap.log" 2>&1 || { tail -20 "$build/debootstrap.log"; fail "debootstrap failed"; }
    if [ -n "${DOT3_DEB_ROOT_CACHE:-}" ]; then
        "${sudo[@]}" tar -cf "$DOT3_DEB_ROOT_CACHE" -C "$root" .
    fi
fi
echo "fresh root: $((SECONDS - start)) s"
in_root() { "${sudo[@]}" chroot "$root" "$@"; }
"${sudo[@]}" cp /etc/resolv.conf "$root/etc/resolv.conf"
"${sudo[@]}" mount -t proc proc "$root/proc"
"${sudo[@]}" cp "$deb" "$root/tmp/dot3.deb"
"${sudo[@]}" cp "$source_dir/examples/asset-repo/assets/orb.glb" "$root/tmp/orb.glb"
in_root dpkg -s dot3 >/dev/null 2>&1 && fail "the fresh root already has dot3"
in_root sh -c "command -v curl" >/dev/null 2>&1 && fail "the fresh root already has curl (the test uses the host's)"

# 3. Install with apt, which fetches the dependencies the package declares. systemd comes too,
#    as on any Debian host that would run the service: the unit is checked with its tools.
start=$SECONDS
in_root env DEBIAN_FRONTEND=noninteractive apt-get update -q >"$build/deb-apt.log" 2>&1 ||
    { tail -20 "$build/deb-apt.log"; fail "apt-get update in the fresh root failed"; }
in_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends /tmp/dot3.deb systemd \
    >>"$build/deb-apt.log" 2>&1 || { tail -30 "$build/deb-apt.log"; fail "apt-get install of the package failed"; }
echo "apt-get install with dependencies: $((SECONDS - start)) s"

# 4. The CLI renders, and says it is the packaged one.
in_root /usr/bin/dot3 --help | head -1 | grep -q '^dot3:' || fail "dot3 --help"
in_root env DOT3_EGL_PLATFORM=surfaceless /usr/bin/dot3 render /tmp/orb.glb --size 64 -o /tmp/orb.png ||
    fail "dot3 render in the fresh root"
magic=$(in_root od -An -tx1 -N8 /tmp/orb.png | tr -d ' \n')
[ "$magic" = 89504e470d0a1a0a ] || fail "dot3 render wrote no PNG (first bytes $magic)"
in_root test -s /usr/share/man/man1/dot3.1.gz || fail "no dot3(1)"
gzip -dc "$root/usr/share/man/man1/dot3.1.gz" | grep -q '^\.SH dot3 RENDER' || fail "dot3(1) lacks the render section"
echo "dot3 render: ok"

# 5. dot3d as the unit starts it (its ExecStart, its settings file), answering over loopback.
exec_start=$(sed -n 's/^ExecStart=//p' "$root/usr/lib/systemd/system/dot3d.service")
[ "$exec_start" = /usr/bin/dot3d ] || fail "unexpected ExecStart: $exec_start"
# The unit as that root's systemd reads it (its directives, its ExecStart present).
in_root systemd-analyze verify --man=no /usr/lib/systemd/system/dot3d.service ||
    fail "systemd-analyze verify rejects dot3d.service"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"${sudo[@]}" chroot "$root" sh -c "set -a; . /etc/default/dot3d; DOT3_LISTEN=127.0.0.1:$port; \
DOT3_EGL_PLATFORM=surfaceless; exec $exec_start" >"$build/deb-dot3d.log" 2>&1 &
dot3d_pid=$!
for _ in $(seq 300); do
    curl -sf "http://127.0.0.1:$port/readyz" >/dev/null 2>&1 && break
    kill -0 "$dot3d_pid" 2>/dev/null || { cat "$build/deb-dot3d.log"; fail "dot3d exited at start"; }
    sleep 0.1
done
curl -sf "http://127.0.0.1:$port/healthz" >/dev/null || fail "dot3d did not answer /healthz"
curl -sf "http://127.0.0.1:$port/readyz" >/dev/null || fail "dot3d did not get ready (/readyz)"
status=$(curl -s -o "$build/deb-render.png" -w '%{http_code}' -H 'Expect:' \
    -H 'Content-Type: model/gltf-binary' --data-binary @"$source_dir/examples/asset-repo/assets/orb.glb" \
    "http://127.0.0.1:$port/v1/render?size=64")
[ "$status" = 200 ] || fail "POST /v1/render answered $status"
[ "$(od -An -tx1 -N8 "$build/deb-render.png" | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "render is not a PNG"
"${sudo[@]}" kill -TERM "$dot3d_pid"
wait "$dot3d_pid" || fail "dot3d did not exit 0 on SIGTERM"
dot3d_pid=
echo "dot3d: ok"
echo "PASS: $(basename "$deb") installs into a fresh Debian 12 root and runs"
