# libdot3: the renderer library. Public API in include/dot3; everything in src/ is private, and
# GL/EGL code lives in src/gl alone.
add_library(dot3 STATIC
  src/result.cpp
  src/process.cpp
  src/image.cpp
  src/basis.cpp
  src/basis_mikktspace.cpp
  src/json_shape.cpp
  src/uri.cpp
  src/budget.cpp
  src/gltf_model.cpp
  src/gltf_scene.cpp
  src/scene_document.cpp
  src/prepare.cpp
  src/animation.cpp
  src/lint.cpp
  src/tangents.cpp
  src/mipmap.cpp
  src/gl/scene_renderer.cpp
  src/gl/gl.cpp
  src/gl/egl.cpp
  src/gl/render_context.cpp
)
target_include_directories(dot3 PUBLIC include PRIVATE src)
target_link_libraries(dot3
  PUBLIC dot3_options
  PRIVATE OpenGL::OpenGL OpenGL::EGL PkgConfig::OIIO TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
          Threads::Threads)
