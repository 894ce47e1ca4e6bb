find_package(GTest REQUIRED)
include(GoogleTest)

add_library(dot3_test_support STATIC support/http_client.cpp support/meshes.cpp support/oracle.cpp
                                     support/gltf_builder.cpp support/shared_context.cpp)
target_include_directories(dot3_test_support PUBLIC support)
target_link_libraries(dot3_test_support PUBLIC dot3 dot3_options Boost::headers Threads::Threads nlohmann_json::nlohmann_json)
target_compile_definitions(dot3_test_support PRIVATE DOT3D_BIN="$<TARGET_FILE:dot3d>"
                                                    DOT3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# One executable per module; each test case becomes its own CTest test.
function(dot3_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE dot3 dot3_test_support GTest::gtest_main nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
  target_compile_definitions(${name} PRIVATE DOT3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             DOT3_BIN="$<TARGET_FILE:dot3_cli>"
                                             DOT3D_BIN="$<TARGET_FILE:dot3d>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

# First and cheap: this machine's node runs the npm test tools (tests/tools/node_version_guard.js:
# installed at their pins, each one's engines.node, playwright-core's own version check). Says what
# to install when not; the preview test waits for it (fixture npm_tools), COST puts it first.
add_test(NAME NpmTools.NodeVersionGuard
         COMMAND sh -c "command -v node >/dev/null || { echo 'node is not on PATH: Node.js >= 18 required; \
install Debian 12 nodejs and npm (or Node.js 20+), then run scripts/tools/npm-tools' >&2; exit 1; }; \
exec node \"$0\""
                 ${CMAKE_CURRENT_SOURCE_DIR}/tools/node_version_guard.js)
set_tests_properties(NpmTools.NodeVersionGuard PROPERTIES TIMEOUT 120 COST 1000 FIXTURES_SETUP npm_tools)

dot3_test(render_context_test renderer/render_context_test.cpp)
dot3_test(health_test server/health_test.cpp)
add_dependencies(health_test dot3d)
dot3_test(basis_test renderer/basis_test.cpp)
dot3_test(mikktspace_oracle_test renderer/mikktspace_oracle_test.cpp)
dot3_test(scene_input_test renderer/scene_input_test.cpp)
dot3_test(render_test renderer/render_test.cpp)
dot3_test(api_test server/api_test.cpp)
add_dependencies(api_test dot3d dot3_cli)
dot3_test(http_server_test server/http_server_test.cpp)
add_dependencies(http_server_test dot3d)
dot3_test(config_test server/config_test.cpp)
add_dependencies(config_test dot3d)
dot3_test(tangents_test renderer/tangents_test.cpp)
dot3_test(cli_test client/cli_test.cpp)
add_dependencies(cli_test dot3d dot3_cli)
dot3_test(real_assets_test renderer/real_assets_test.cpp)
dot3_test(animation_test renderer/animation_test.cpp)

# The example asset repository's CI recipe, end to end with the real CLI.
add_test(NAME AssetCi.ExampleRepositoryEndToEnd
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/client/asset_ci_test.sh $<TARGET_FILE:dot3_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(AssetCi.ExampleRepositoryEndToEnd PROPERTIES TIMEOUT 300)

# The README's curl examples, run against a real dot3d.
add_test(NAME Readme.CurlExamplesAnswer2xx
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server/readme_examples_test.sh $<TARGET_FILE:dot3d>
                 $<TARGET_FILE:dot3_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(Readme.CurlExamplesAnswer2xx PROPERTIES TIMEOUT 300)

# The preview page in headless Chromium (playwright-core); screenshots in test-artifacts/preview.
add_test(NAME PreviewPage.EndToEndInChromium
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/preview_test.sh $<TARGET_FILE:dot3d> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/test-artifacts/preview)
set_tests_properties(PreviewPage.EndToEndInChromium PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED npm_tools)

# Scale-out: redis-server, three dot3d replicas and nginx on loopback; a replica killed mid-job,
# restarted; Redis restarted.
add_test(NAME ScaleOut.ReplicasBehindNginxWithJobsInRedis
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/scale_test.py $<TARGET_FILE:dot3d>)
set_tests_properties(ScaleOut.ReplicasBehindNginxWithJobsInRedis PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
add_test(NAME ScaleOut.DeploymentFilesAgreeWithDot3d
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/manifests_test.py ${PROJECT_SOURCE_DIR})
dot3_test(lint_test renderer/lint_test.cpp)

# The request budget and deadline over HTTP: amplifying inputs refused before the memory is spent
# (peak memory read from the spawned dot3d), shared data decoded once, deadlines stopping work.
dot3_test(budget_test server/budget_test.cpp)
add_dependencies(budget_test dot3d)

# Async jobs: random ids, request fingerprints, the in-process store, and both stores over HTTP
# (the Redis one against a real redis-server).
add_library(dot3_jobs_test_support STATIC support/mt19937_check.cpp support/redis_server.cpp)
target_link_libraries(dot3_jobs_test_support PUBLIC dot3_test_support)
dot3_test(random_id_test server/random_id_test.cpp)
target_link_libraries(random_id_test PRIVATE dot3d_lib dot3_jobs_test_support)
dot3_test(sha256_test server/sha256_test.cpp)
target_link_libraries(sha256_test PRIVATE dot3d_lib)
dot3_test(job_store_test server/job_store_test.cpp)
target_link_libraries(job_store_test PRIVATE dot3d_lib)
dot3_test(jobs_test server/jobs_test.cpp)
target_link_libraries(jobs_test PRIVATE dot3_jobs_test_support)
add_dependencies(jobs_test dot3d)

# The request vocabulary: the query parser, apply_overrides, the document keys, OpenAPI and the
# CLI's flags and --help take exactly the parameters of dot3/parameters.hpp.
dot3_test(parameters_test renderer/parameters_test.cpp)
target_link_libraries(parameters_test PRIVATE dot3d_lib)
add_dependencies(parameters_test dot3_cli)
