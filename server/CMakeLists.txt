# dot3d: the HTTP service. dot3d_lib holds everything but main() so tests can link it.

# The preview page's files, embedded.
set(DOT3_WEB_FILES ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js
                   ${CMAKE_CURRENT_SOURCE_DIR}/web/app.css)
string(REPLACE ";" "|" DOT3_WEB_FILES_ARG "${DOT3_WEB_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp -DFILES=${DOT3_WEB_FILES_ARG}
          -DNAMES=index.html|app.js|app.css -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${DOT3_WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the preview page"
  VERBATIM)
# Stored assets' ids (SHA-256 of the canonical upload): dot3d's asset store and the CLI, which
# asks dot3d for an asset by id before sending it, name assets with the same code.
add_library(dot3_asset_id STATIC asset_id.cpp sha256.cpp)
target_include_directories(dot3_asset_id PUBLIC .)
target_link_libraries(dot3_asset_id PUBLIC dot3)

add_library(dot3d_lib STATIC
  asset_store.cpp
  body.cpp
  config.cpp
  errors.cpp
  async_jobs.cpp
  job_store.cpp
  random_id.cpp
  metrics.cpp
  notes.cpp
  openapi.cpp
  request_checks.cpp
  http_server.cpp
  render_pool.cpp
  scene_cache.cpp
  service.cpp
  samples.cpp
  redis.cpp
  redis_jobs.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
)
target_include_directories(dot3d_lib PUBLIC .)
# Stored assets' render ETags name dot3's version: an upgrade may render other pixels.
target_compile_definitions(dot3d_lib PRIVATE DOT3_VERSION="${PROJECT_VERSION}")
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)
target_link_libraries(dot3d_lib PUBLIC dot3 dot3_asset_id Boost::headers nlohmann_json::nlohmann_json Threads::Threads
                      PkgConfig::HIREDIS)

add_executable(dot3d main.cpp)
target_link_libraries(dot3d PRIVATE dot3d_lib)
