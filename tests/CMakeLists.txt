find_package(GTest REQUIRED)
include(GoogleTest)
# OpenImageIO, which dot3 decoded and encoded images with before libpng and libjpeg-turbo, stays
# the tests' oracle: image_test checks the decoders and the encoder against it. Its CMake
# config on Debian 12 demands its tool binaries and OpenCV headers: use pkg-config instead.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

# What every test may use without GL: generated meshes, the glTF builder, the npm oracles.
add_library(dot3_test_core STATIC support/meshes.cpp support/oracle.cpp support/gltf_builder.cpp
                                  support/seam_scene.cpp
                                  support/hdr_writer.cpp support/exr_writer.cpp)
target_include_directories(dot3_test_core PUBLIC support)
# OpenEXR's writer makes the EXR environments the decoder is tested on (support/exr_writer.cpp).
find_package(OpenEXR 3.1 REQUIRED CONFIG)
target_link_libraries(dot3_test_core PRIVATE OpenEXR::OpenEXR)
target_link_libraries(dot3_test_core PUBLIC dot3_core dot3_options Threads::Threads nlohmann_json::nlohmann_json)
target_compile_definitions(dot3_test_core PRIVATE DOT3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Plus the EGL context tests share, the HTTP client and spawned servers.
add_library(dot3_test_support STATIC support/http_client.cpp support/shared_context.cpp)
target_include_directories(dot3_test_support PUBLIC support)
target_link_libraries(dot3_test_support PUBLIC dot3_test_core dot3 dot3_options Boost::headers Threads::Threads
                                               nlohmann_json::nlohmann_json)
target_compile_definitions(dot3_test_support PRIVATE DOT3D_BIN="$<TARGET_FILE:dot3d>")

# Every test carries one CTest label saying what it needs, so a loop can pick (scripts/test --quick
# runs unit and render; ctest -L LABEL):
#   unit     pure CPU: no GL context, no server (node or python reference tools allowed)
#   render   the EGL renderer in-process (Mesa llvmpipe)
#   service  spawns dot3d or the dot3 CLI, talks HTTP over loopback
#   e2e      whole systems: Chromium, nginx + Redis replicas, the README's curl examples, the asset
#            CI example, the npm tools' version guard
# tests/tools/labels_test.py fails when a test has none of these or more than one.
set(DOT3_TEST_LABELS unit render service e2e)
# One build target per label, building what `ctest -L LABEL` runs: dot3_tests_unit, ...
foreach(label IN LISTS DOT3_TEST_LABELS)
  add_custom_target(dot3_tests_${label})
endforeach()
add_dependencies(dot3_tests_service dot3d dot3_cli)
add_dependencies(dot3_tests_e2e dot3d dot3_cli)

# One executable per module. unit and render modules run as one CTest test each, all their cases
# in one process (a process start, with its libraries' initializers and for render tests an EGL
# context, cost more than most of their cases); a failure prints gtest's output naming the case,
# and `build/bin/NAME --gtest_filter=...` runs one. service modules, whose cases each spawn servers
# and take seconds, keep one CTest test per case so that ctest -j spreads them.
# dot3_test(NAME LABEL unit|render|service|e2e SOURCES...)
function(dot3_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "LABEL" "")
  if(NOT arg_LABEL IN_LIST DOT3_TEST_LABELS)
    message(FATAL_ERROR "dot3_test(${name}): give it LABEL with one of: ${DOT3_TEST_LABELS}")
  endif()
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  add_dependencies(dot3_tests_${arg_LABEL} ${name})
  # unit tests link the GL-free core only: a unit test that reaches for GL fails to link.
  if(arg_LABEL STREQUAL "unit")
    target_link_libraries(${name} PRIVATE dot3_core dot3_test_core GTest::gtest_main nlohmann_json::nlohmann_json)
  else()
    target_link_libraries(${name} PRIVATE dot3 dot3_test_support GTest::gtest_main nlohmann_json::nlohmann_json)
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
  target_compile_definitions(${name} PRIVATE DOT3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             DOT3_BIN="$<TARGET_FILE:dot3_cli>"
                                             DOT3D_BIN="$<TARGET_FILE:dot3d>"
                                             DOT3_TEST_ARTIFACTS="${CMAKE_BINARY_DIR}/test-artifacts")
  if(arg_LABEL STREQUAL "unit" OR arg_LABEL STREQUAL "render")
    add_test(NAME ${name} COMMAND ${name} --gtest_brief=1)
    set_tests_properties(${name} PROPERTIES TIMEOUT 600 LABELS ${arg_LABEL})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS ${arg_LABEL})
  endif()
endfunction()

# First and cheap: this machine's node runs the npm test tools (tests/tools/node_version_guard.js:
# installed at their pins, each one's engines.node, playwright-core's own version check). Says what
# to install when not; the preview test waits for it (fixture npm_tools), COST puts it first.
add_test(NAME NpmTools.NodeVersionGuard
         COMMAND sh -c "command -v node >/dev/null || { echo 'node is not on PATH: Node.js >= 18 required; \
install Debian 12 nodejs and npm (or Node.js 20+), then run scripts/tools/npm-tools' >&2; exit 1; }; \
exec node \"$0\""
                 ${CMAKE_CURRENT_SOURCE_DIR}/tools/node_version_guard.js)
set_tests_properties(NpmTools.NodeVersionGuard PROPERTIES TIMEOUT 120 COST 1000 FIXTURES_SETUP npm_tools LABELS e2e)

dot3_test(render_context_test LABEL render renderer/render_context_test.cpp)
dot3_test(health_test LABEL service server/health_test.cpp)
add_dependencies(health_test dot3d)
dot3_test(basis_test LABEL unit renderer/basis_test.cpp)
dot3_test(mikktspace_oracle_test LABEL unit renderer/mikktspace_oracle_test.cpp)
# The differential harness against the same reference (DOT3_MIKK_DIFF_SECONDS: README) and the
# cases it found.
dot3_test(mikktspace_diff_test LABEL unit renderer/mikktspace_diff_test.cpp
          support/mikktspace_diff.cpp)
dot3_test(mikktspace_regression_test LABEL unit renderer/mikktspace_regression_test.cpp
          support/mikktspace_diff.cpp)
dot3_test(scene_input_test LABEL unit renderer/scene_input_test.cpp)
target_link_libraries(scene_input_test PRIVATE PkgConfig::OIIO)
dot3_test(image_test LABEL unit renderer/image_test.cpp)
target_link_libraries(image_test PRIVATE PkgConfig::OIIO PNG::PNG JPEG::JPEG)
dot3_test(encode_test LABEL unit renderer/encode_test.cpp)
target_link_libraries(encode_test PRIVATE PkgConfig::OIIO PkgConfig::WEBP)
dot3_test(compare_test LABEL unit renderer/compare_test.cpp)
dot3_test(render_test LABEL render renderer/render_test.cpp)
# 16-bit PNGs are decoded by a reader that is not dot3's (which rounds to 8 bits)
target_link_libraries(render_test PRIVATE PNG::PNG)
dot3_test(pbr_test LABEL render renderer/pbr_test.cpp)
dot3_test(texture_filtering_test LABEL render renderer/texture_filtering_test.cpp)
dot3_test(environment_test LABEL unit renderer/environment_test.cpp)
dot3_test(hdr_decoder_test LABEL unit renderer/hdr_decoder_test.cpp)
dot3_test(exr_decoder_test LABEL unit renderer/exr_decoder_test.cpp)
target_link_libraries(exr_decoder_test PRIVATE OpenEXR::OpenEXR) # half, for the expected values
dot3_test(api_test LABEL service server/api_test.cpp)
add_dependencies(api_test dot3d dot3_cli)
dot3_test(formats_test LABEL service server/formats_test.cpp)
target_link_libraries(formats_test PRIVATE PkgConfig::WEBP PkgConfig::WEBPDEMUX PkgConfig::OIIO)
add_dependencies(formats_test dot3d)
dot3_test(http_server_test LABEL service server/http_server_test.cpp)
add_dependencies(http_server_test dot3d)
dot3_test(config_test LABEL service server/config_test.cpp)
add_dependencies(config_test dot3d)
dot3_test(tangents_test LABEL unit renderer/tangents_test.cpp renderer/tangents_document_test.cpp)
dot3_test(cli_test LABEL service client/cli_test.cpp)
add_dependencies(cli_test dot3d dot3_cli)
dot3_test(cli_formats_test LABEL service client/cli_formats_test.cpp)
add_dependencies(cli_formats_test dot3d dot3_cli)
dot3_test(real_assets_test LABEL render renderer/real_assets_test.cpp)
dot3_test(animation_test LABEL render renderer/animation_test.cpp)
dot3_test(sheet_test LABEL render renderer/sheet_test.cpp)
target_link_libraries(sheet_test PRIVATE PkgConfig::WEBPDEMUX)
dot3_test(compressed_test LABEL render renderer/compressed_test.cpp)
# WebP textures and meshopt filters are encoded in the test
target_link_libraries(compressed_test PRIVATE PkgConfig::WEBP meshoptimizer::meshoptimizer)
set_tests_properties(compressed_test PROPERTIES FIXTURES_REQUIRED npm_tools)

# The example asset repository's CI recipe, end to end with the real CLI.
add_test(NAME AssetCi.ExampleRepositoryEndToEnd
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/client/asset_ci_test.sh $<TARGET_FILE:dot3_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(AssetCi.ExampleRepositoryEndToEnd PROPERTIES TIMEOUT 300 LABELS e2e)

# The README's curl examples, run against a real dot3d.
add_test(NAME Readme.CurlExamplesAnswer2xx
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server/readme_examples_test.sh $<TARGET_FILE:dot3d>
                 $<TARGET_FILE:dot3_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(Readme.CurlExamplesAnswer2xx PROPERTIES TIMEOUT 300 LABELS e2e)

# The Debian package (cpack -G DEB) installed with apt into a fresh Debian 12 root (debootstrap)
# and run there. Once, on the release build: the sanitizer build's binaries are not what ships.
if(NOT DOT3_SANITIZE)
  add_test(NAME Package.DebInstallsIntoFreshDebianRoot
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/deb_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(Package.DebInstallsIntoFreshDebianRoot PROPERTIES TIMEOUT 1500 SKIP_RETURN_CODE 77
                       COST 900 LABELS e2e)
endif()

# The preview page in headless Chromium (playwright-core); screenshots in test-artifacts/preview.
add_test(NAME PreviewPage.EndToEndInChromium
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/preview_test.sh $<TARGET_FILE:dot3d> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/test-artifacts/preview)
set_tests_properties(PreviewPage.EndToEndInChromium PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED npm_tools LABELS e2e)

# Fidelity against <model-viewer>: 16 assets rendered by @google/model-viewer in Chromium
# and by dot3 --shading pbr from the same exact camera, scored with RMS-YIQ in dB (lower is
# closer); side-by-side images and fidelity.tsv in test-artifacts/fidelity. Asserts that every asset
# was scored, the issue's target for every asset (<= -17 dB; measured worst -17.3, ClearCoatTest)
# and a regression bound on the median from the measured figures (-29.3 dB, the issue's target is
# -22; README, "Fidelity against model-viewer").
add_test(NAME Fidelity.AgainstModelViewer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/fidelity_test.sh $<TARGET_FILE:dot3_cli> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/test-artifacts/fidelity --max-worst -17 --max-median -28)
set_tests_properties(Fidelity.AgainstModelViewer PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED npm_tools LABELS e2e)

# Scale-out: redis-server, three dot3d replicas and nginx on loopback; a replica killed mid-job,
# restarted; Redis restarted.
add_test(NAME ScaleOut.ReplicasBehindNginxWithJobsInRedis
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/scale_test.py $<TARGET_FILE:dot3d>)
set_tests_properties(ScaleOut.ReplicasBehindNginxWithJobsInRedis PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE LABELS e2e)
# The CLI's stored-asset protocol across replicas: nginx sends HEAD to the replica holding the
# asset and the render to one that lost it; the CLI uploads again and renders by id.
add_test(NAME ScaleOut.CliUploadsAgainWhenTheReplicaLostTheAsset
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/cli_reupload_test.py $<TARGET_FILE:dot3d>
                 $<TARGET_FILE:dot3_cli>)
set_tests_properties(ScaleOut.CliUploadsAgainWhenTheReplicaLostTheAsset PROPERTIES TIMEOUT 200
                     SKIP_RETURN_CODE 77 LABELS e2e)
add_test(NAME ScaleOut.DeploymentFilesAgreeWithDot3d
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scale/manifests_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(ScaleOut.DeploymentFilesAgreeWithDot3d PROPERTIES LABELS unit)
dot3_test(lint_test LABEL unit renderer/lint_test.cpp)
dot3_test(gltf_validate_test LABEL unit renderer/gltf_validate_test.cpp)
# dot3 lint's gltf_invalid against the Khronos glTF-Validator on a corpus (assimp-testmodels'
# glTF 2.0 files, the repository's models, mutations of a valid one): lists every file where one
# reports an error and the other does not.
add_test(NAME GltfValidator.LintAgreesWithKhronosValidator
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/gltf_validation_compare.py
                 $<TARGET_FILE:dot3_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test-artifacts/gltf-validation)
set_tests_properties(GltfValidator.LintAgreesWithKhronosValidator PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED npm_tools LABELS service)

# The request budget and deadline over HTTP: amplifying inputs refused before the memory is spent
# (peak memory read from the spawned dot3d), shared data decoded once, deadlines stopping work.
dot3_test(budget_test LABEL service server/budget_test.cpp)
add_dependencies(budget_test dot3d)

# Async jobs: random ids, request fingerprints, the in-process store, and both stores over HTTP
# (the Redis one against a real redis-server).
add_library(dot3_jobs_test_support STATIC support/mt19937_check.cpp support/redis_server.cpp)
target_link_libraries(dot3_jobs_test_support PUBLIC dot3_test_support)
dot3_test(random_id_test LABEL unit server/random_id_test.cpp)
target_link_libraries(random_id_test PRIVATE dot3d_lib dot3_jobs_test_support)
dot3_test(sha256_test LABEL unit server/sha256_test.cpp)
target_link_libraries(sha256_test PRIVATE dot3d_lib)
dot3_test(job_store_test LABEL unit server/job_store_test.cpp)
target_link_libraries(job_store_test PRIVATE dot3d_lib)
dot3_test(render_pool_test LABEL render server/render_pool_test.cpp)
target_link_libraries(render_pool_test PRIVATE dot3d_lib)
dot3_test(jobs_test LABEL service server/jobs_test.cpp)
target_link_libraries(jobs_test PRIVATE dot3_jobs_test_support)
add_dependencies(jobs_test dot3d)

# The asset store (/v1/assets) over HTTP: uploads and ids, asset= on every work route, the
# cacheable render, LRU bounds, scoping, the disk store across a restart, the CLI's protocol.
dot3_test(asset_store_test LABEL service server/asset_store_test.cpp)
target_link_libraries(asset_store_test PRIVATE dot3_asset_id)
add_dependencies(asset_store_test dot3d dot3_cli)

# The request vocabulary: the query parser, apply_overrides, the document keys, OpenAPI and the
# CLI's flags and --help take exactly the parameters of dot3/parameters.hpp.
dot3_test(parameters_test LABEL service renderer/parameters_test.cpp)
target_link_libraries(parameters_test PRIVATE dot3d_lib)
add_dependencies(parameters_test dot3_cli)

# Every test above has exactly one of DOT3_TEST_LABELS (read back from ctest's own listing).
add_test(NAME Labels.EveryTestHasOne
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/labels_test.py ${CMAKE_CTEST_COMMAND} ${CMAKE_BINARY_DIR}
                 ${DOT3_TEST_LABELS})
set_tests_properties(Labels.EveryTestHasOne PROPERTIES TIMEOUT 60 LABELS unit)
