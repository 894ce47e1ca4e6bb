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
set_tests_properties(PreviewPage.EndToEndInChromium PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# Scale-out: redis-server, three dot3d replicas and nginx on loopback; a replica killed mid-job,
# restarted; Redis restarted.
add_test(NAME ScaleOut.ReplicasBehindNginxWithJobsInRedis
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/scale_test.py $<TARGET_FILE:dot3d>)
set_tests_properties(ScaleOut.ReplicasBehindNginxWithJobsInRedis PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
add_test(NAME ScaleOut.DeploymentFilesAgreeWithDot3d
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/manifests_test.py ${PROJECT_SOURCE_DIR})
dot3_test(lint_test renderer/lint_test.cpp)
