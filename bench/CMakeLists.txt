# Benchmarks: Google Benchmark targets and side-by-side comparisons. Not run by the test suite.
find_package(benchmark REQUIRED)

add_library(dot3_bench_support STATIC ${PROJECT_SOURCE_DIR}/tests/support/meshes.cpp
                                      ${PROJECT_SOURCE_DIR}/tests/support/oracle.cpp)
target_include_directories(dot3_bench_support PUBLIC ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dot3_bench_support PRIVATE DOT3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(dot3_bench_support PUBLIC dot3_options)

add_executable(basis_bench basis_bench.cpp)
target_link_libraries(basis_bench PRIVATE dot3 dot3_bench_support benchmark::benchmark)

add_executable(basis_reference_ratio basis_reference_ratio.cpp)
target_link_libraries(basis_reference_ratio PRIVATE dot3 dot3_bench_support)

add_executable(render_bench render_bench.cpp)
target_include_directories(render_bench PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
target_link_libraries(render_bench PRIVATE dot3 dot3_bench_support benchmark::benchmark)

add_executable(http_load http_load.cpp ${PROJECT_SOURCE_DIR}/tests/support/gltf_builder.cpp)
target_link_libraries(http_load PRIVATE dot3 dot3_bench_support Boost::headers nlohmann_json::nlohmann_json Threads::Threads)

add_executable(animation_bench animation_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/gltf_builder.cpp)
target_include_directories(animation_bench PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
target_link_libraries(animation_bench PRIVATE dot3 dot3_bench_support benchmark::benchmark nlohmann_json::nlohmann_json)

# A warm re-render by stored asset id over HTTP against the in-process prepared render.
add_executable(asset_render_bench asset_render_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/gltf_builder.cpp)
target_link_libraries(asset_render_bench PRIVATE dot3 dot3_bench_support Boost::headers nlohmann_json::nlohmann_json Threads::Threads)

add_executable(environment_bench environment_bench.cpp)
target_include_directories(environment_bench PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
target_link_libraries(environment_bench PRIVATE dot3 dot3_bench_support benchmark::benchmark)

# `dot3 tangents` as a whole process (wall time, peak RSS) against the npm reference's kernel.
add_executable(tangents_process_bench tangents_process_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/gltf_builder.cpp)
target_link_libraries(tangents_process_bench PRIVATE dot3 dot3_bench_support nlohmann_json::nlohmann_json)
