# dot3's Debian 12 packages: the one list that scripts/build, scripts/test, scripts/run and
# docker/Dockerfile install from. Sourced, not run.
#
# DOT3_BUILD_PACKAGES: what compiling and linking needs.
# DOT3_RUNTIME_PACKAGES: what dot3d and dot3 need at run time (the Docker image's last stage).
# DOT3_TEST_PACKAGES: what the test suite needs beyond the build.

DOT3_BUILD_PACKAGES=(
  g++ cmake make pkg-config
  ccache              # compiler cache: CMakeLists.txt uses it when it is installed
  libboost-dev nlohmann-json3-dev libtinygltf-dev
  libpng-dev libjpeg62-turbo-dev  # image decoding and PNG encoding
  libwebp-dev         # WebP output (format=webp) and WebP textures (EXT_texture_webp)
  libopenexr-dev      # OpenEXR user environments (--environment FILE.exr, the environment part)
  libopenimageio-dev  # the tests only: the oracle that image_test checks the codecs against
  libegl-dev libgl-dev libglvnd-dev
  libgtest-dev libbenchmark-dev
  libhiredis-dev      # dot3d's Redis job store (--jobs-redis)
  libdraco-dev libmeshoptimizer-dev  # compressed glTF: Draco, meshopt
)
DOT3_RUNTIME_PACKAGES=(
  libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri libtinygltf2d libpng16-16 libjpeg62-turbo libhiredis0.14 curl
  libdraco7 libmeshoptimizer2d libwebp7  # compressed glTF (Draco, meshopt), WebP textures and output
  libopenexr-3-1-30   # OpenEXR user environments (it brings libimath-3-1-29)
  libwebpmux3         # animated WebP output (WebPAnimEncoder); libwebp-dev brings it and libwebpdemux
)
DOT3_TEST_PACKAGES=(
  curl python3 clang libclang-rt-14-dev clang-format clang-tidy
  assimp-testmodels   # real-world glTF files (Khronos samples and broken cases) for the loader tests
  chromium fonts-dejavu-core  # the preview page's end-to-end test (headless, driven by playwright-core)
  redis-server nginx-light python3-yaml  # the scale-out tests: replicas behind nginx, jobs in Redis
  debootstrap dpkg-dev file  # the package test: cpack's dpkg-shlibdeps, a fresh Debian 12 root
)

# Node.js and npm run the test suite's reference tools. Many machines have them from elsewhere
# (NodeSource's nodejs bundles npm and conflicts with Debian's npm package): install Debian's only
# when the commands are missing.
dot3_install_node() {
  if command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1; then
    return 0
  fi
  dot3_install nodejs npm
}

# dot3_install PACKAGE...: installs the packages that are not installed yet. Runs apt-get update
# only when something must be installed; as root directly, otherwise through sudo.
dot3_install() {
  local missing=() p
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed'; then
      missing+=("$p")
    fi
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=()
  [ "$(id -u)" -ne 0 ] && sudo=(sudo)
  echo "dot3: installing missing packages: ${missing[*]}"
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
}
