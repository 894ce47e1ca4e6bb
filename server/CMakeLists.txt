# dot3d: the HTTP service. dot3d_lib holds everything but main() so tests can link it.
add_library(dot3d_lib STATIC
  body.cpp
  config.cpp
  errors.cpp
  job_store.cpp
  metrics.cpp
  openapi.cpp
  http_server.cpp
  render_pool.cpp
  scene_cache.cpp
  service.cpp
)
target_include_directories(dot3d_lib PUBLIC .)
target_link_libraries(dot3d_lib PUBLIC dot3 Boost::headers nlohmann_json::nlohmann_json Threads::Threads)

add_executable(dot3d main.cpp)
target_link_libraries(dot3d PRIVATE dot3d_lib)
