# libdot3: the renderer library. Public API in include/dot3; everything in src/ is private, one
# folder a pipeline stage: input (glTF behind dot3's checks, the scene document, images), bases
# (texture-space bases), prepare (vertex layout, deformation, frames, camera, lights, mips), gl
# (EGL and OpenGL, alone in including them) and output (encoders, image metrics).
#
# dot3_core is everything but gl/: GL-free, what the fuzzers and CPU-only tests link. dot3 adds
# the GL renderer on top of it.
add_library(dot3_core STATIC
  src/result.cpp
  src/process.cpp
  src/budget.cpp
  src/input/uri.cpp
  src/input/json_shape.cpp
  src/input/image.cpp
  src/input/png_decoder.cpp
  src/input/jpeg_decoder.cpp
  src/input/webp_decoder.cpp
  src/input/environment_decoder.cpp
  src/input/hdr_decoder.cpp
  src/input/exr_decoder.cpp
  src/input/gltf_decompress.cpp
  src/input/gltf_model.cpp
  src/input/gltf_scene.cpp
  src/input/normal_fallback.cpp
  src/input/gltf_validate.cpp
  src/input/json_values.cpp
  src/input/parameters.cpp
  src/input/scene_document.cpp
  src/bases/basis.cpp
  src/bases/basis_mikktspace.cpp
  src/prepare/prepare.cpp
  src/prepare/animation.cpp
  src/prepare/mipmap.cpp
  src/prepare/environment.cpp
  src/prepare/environment_cache.cpp
  src/prepare/sheet_layout.cpp
  src/output/png.cpp
  src/output/jpeg.cpp
  src/output/webp.cpp
  src/output/encode.cpp
  src/output/animation.cpp
  src/output/compare.cpp
  src/lint.cpp
  src/lint_seams.cpp
  src/tangents.cpp
  src/tangents_document.cpp
)
target_include_directories(dot3_core PUBLIC include PRIVATE src)
target_link_libraries(dot3_core
  PUBLIC dot3_options
  PRIVATE PNG::PNG JPEG::JPEG PkgConfig::WEBP PkgConfig::WEBPMUX ZLIB::ZLIB TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json Threads::Threads)
target_link_libraries(dot3_core PRIVATE PkgConfig::DRACO meshoptimizer::meshoptimizer)
# OpenEXR environments (src/input/exr_decoder.cpp), linked directly: it adds ~3 ms to a process
# start (bench/startup_bench.py), where OpenImageIO behind a dlopen cost ~0.4 s on the first EXR.
find_package(OpenEXR 3.1 REQUIRED CONFIG)
target_link_libraries(dot3_core PRIVATE OpenEXR::OpenEXR)

add_library(dot3 STATIC
  src/sheet.cpp
  src/gl/scene_renderer.cpp
  src/gl/gl.cpp
  src/gl/egl.cpp
  src/gl/render_context.cpp
)
target_include_directories(dot3 PUBLIC include PRIVATE src)
target_link_libraries(dot3
  PUBLIC dot3_core dot3_options
  PRIVATE OpenGL::OpenGL OpenGL::EGL Threads::Threads)
