cmake_minimum_required(VERSION 3.25)
project(dot3 VERSION 0.3.0 LANGUAGES CXX)

option(DOT3_WERROR "Treat compiler warnings as errors" OFF)
set(DOT3_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(DOT3_BUILD_TESTS "Build the test suite" ON)
option(DOT3_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ccache, when installed, makes rebuilds cheap (a fresh worktree, a switched branch, a clean
# build). A launcher the user chose, even an empty one (-DCMAKE_CXX_COMPILER_LAUNCHER=), wins.
if(NOT DEFINED CMAKE_CXX_COMPILER_LAUNCHER AND NOT DEFINED ENV{CMAKE_CXX_COMPILER_LAUNCHER})
  find_program(DOT3_CCACHE ccache)
  if(DOT3_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${DOT3_CCACHE})
  endif()
endif()

# Warnings and sanitizers, applied to dot3's own targets through this interface library.
add_library(dot3_options INTERFACE)
target_compile_options(dot3_options INTERFACE -Wall -Wextra -Wshadow)
if(DOT3_WERROR)
  target_compile_options(dot3_options INTERFACE -Werror)
endif()
if(DOT3_SANITIZE)
  # GCC's -Wmaybe-uninitialized reports false positives in instrumented code (seen in
  # Boost.Beast's parser under ASan at -O2); the plain build keeps the warning.
  target_compile_options(dot3_options INTERFACE -fsanitize=${DOT3_SANITIZE} -fno-omit-frame-pointer
                                                -fno-sanitize-recover=all -Wno-maybe-uninitialized)
  target_link_options(dot3_options INTERFACE -fsanitize=${DOT3_SANITIZE})
endif()

find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
# Images are decoded and encoded with libpng and libjpeg-turbo directly: linking OpenImageIO costs
# every process ~0.35 s at start (its dependencies' initializers), README "Speed".
find_package(PNG 1.6 REQUIRED)
find_package(JPEG REQUIRED)
find_package(PkgConfig REQUIRED)
# WebP output (renderer/src/output/webp.cpp) and textures (input/webp_decoder.cpp): libwebp-dev.
# Compressed glTF: Draco meshes, meshopt buffer views (README "glTF extensions").
pkg_check_modules(DRACO REQUIRED IMPORTED_TARGET draco)
find_package(meshoptimizer REQUIRED)
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)
# Animated WebP output (renderer/src/output/animation.cpp: WebPAnimEncoder) and the tests'
# decoder of it (WebPAnimDecoder): libwebp-dev's libwebpmux and libwebpdemux.
pkg_check_modules(WEBPMUX REQUIRED IMPORTED_TARGET libwebpmux)
pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)

add_subdirectory(renderer)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(packaging)

if(DOT3_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DOT3_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
