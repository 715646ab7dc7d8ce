# One GoogleTest executable per module, sources found by name (tests/<module>/*_test.cpp),
# registered with CTest and labelled by module. Benchmarks live in tests/bench/ and never run
# under CTest.

set(MACHTEX_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Shared read-only test data (meshes, real photographs)")
set(MACHTEX_DEMO_DIR "${PROJECT_BINARY_DIR}/test-scratch/demo")
set(MACHTEX_DEMO_FULL_DIR "${PROJECT_BINARY_DIR}/test-scratch/demo-full-quick")

# machtex_add_test_suite(NAME DIR [LABEL label] [TOOLS exe...] [FIXTURES fixture] LIBS lib...):
# one GoogleTest executable test_NAME from DIR/*_test.cpp, labelled LABEL (default NAME). Only
# suites that run the command-line tools name them under TOOLS, so the others do not wait for the
# executables to link; FIXTURES names a CTest fixture every test of the suite requires.
function(machtex_add_test_suite name dir)
  cmake_parse_arguments(PARSE_ARGV 2 _suite "" "LABEL;FIXTURES" "TOOLS;LIBS")
  if(NOT _suite_LABEL)
    set(_suite_LABEL ${name})
  endif()
  file(GLOB _sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp")
  if(NOT _sources)
    message(FATAL_ERROR "test suite ${name}: no *_test.cpp in tests/${dir}")
  endif()
  set(_target test_${name})
  add_executable(${_target} ${_sources} ${CMAKE_CURRENT_SOURCE_DIR}/common/test_util.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/common/mesh_generators.cpp ${CMAKE_CURRENT_SOURCE_DIR}/common/facade_capture.cpp)
  target_link_libraries(${_target} PRIVATE ${_suite_LIBS} machtex::geometry GTest::gtest GTest::gtest_main)
  target_include_directories(${_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${_target} PRIVATE
    MACHTEX_SHARED_DATA="${MACHTEX_SHARED_DATA}"
    MACHTEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MACHTEX_BINARY_DIR="${PROJECT_BINARY_DIR}"
    MACHTEX_DEMO_DIR="${MACHTEX_DEMO_DIR}"
    MACHTEX_DEMO_FULL_DIR="${MACHTEX_DEMO_FULL_DIR}")
  foreach(_tool IN LISTS _suite_TOOLS)
    if(_tool STREQUAL "machtex")
      target_compile_definitions(${_target} PRIVATE MACHTEX_TOOL="$<TARGET_FILE:machtex>")
    elseif(_tool STREQUAL "machtex-play")
      target_compile_definitions(${_target} PRIVATE MACHTEX_PLAYER="$<TARGET_FILE:machtex-play>")
    else()
      message(FATAL_ERROR "test suite ${name}: unknown tool ${_tool}")
    endif()
    add_dependencies(${_target} ${_tool})
  endforeach()
  set(_props LABELS ${_suite_LABEL})
  if(MACHTEX_SANITIZE)
    list(APPEND _props ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
  if(_suite_FIXTURES)
    list(APPEND _props FIXTURES_REQUIRED ${_suite_FIXTURES})
  endif()
  gtest_discover_tests(${_target}
    PROPERTIES ${_props}
    DISCOVERY_TIMEOUT 60)
endfunction()

machtex_add_test_suite(runtime runtime LIBS machtex::runtime)
machtex_add_test_suite(runtime_io runtime/io TOOLS machtex-play LIBS machtex::runtime_io)
machtex_add_test_suite(geometry geometry LIBS machtex::geometry TBB::tbb OpenVDB::openvdb)  # volume tests write grids directly
machtex_add_test_suite(atlas atlas LIBS machtex::atlas TBB::tbb)
machtex_add_test_suite(bake bake LIBS machtex::bake machtex::eval)  # the split is checked with the Mach band metric
machtex_add_test_suite(cameras bake/cameras LIBS machtex::cameras)
machtex_add_test_suite(synth bake/synth LIBS machtex::synth TBB::tbb nlohmann_json::nlohmann_json)
machtex_add_test_suite(eval bake/eval LIBS machtex::eval)
machtex_add_test_suite(cli bake/cli TOOLS machtex machtex-play
  LIBS machtex::eval machtex::cameras nlohmann_json::nlohmann_json)

# `machtex cluster slurm` through a real Slurm: the fixture "slurm" starts munged, slurmctld and
# slurmd for this machine alone (scripts/slurm_test_cluster.sh, its slurm.conf generated in
# MACHTEX_SLURM_DIR) before the suite and stops them after it. A cluster that does not come up
# fails the start with the daemon's own log line, and with it every test of the suite.
set(MACHTEX_SLURM_DIR "${PROJECT_BINARY_DIR}/test-scratch/slurm-cluster")
add_test(NAME slurm_cluster_start
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_test_cluster.sh start ${MACHTEX_SLURM_DIR})
add_test(NAME slurm_cluster_stop
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_test_cluster.sh stop ${MACHTEX_SLURM_DIR})
set_tests_properties(slurm_cluster_start PROPERTIES FIXTURES_SETUP slurm LABELS cluster TIMEOUT 120)
set_tests_properties(slurm_cluster_stop PROPERTIES FIXTURES_CLEANUP slurm LABELS cluster TIMEOUT 60)
machtex_add_test_suite(cluster cluster TOOLS machtex FIXTURES slurm LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cluster PRIVATE MACHTEX_SLURM_DIR="${MACHTEX_SLURM_DIR}")

# The demo, run once as the CTest fixture "demo" before the tests that read its reports: the
# short demo with the seam strategies added (the project's claims are asserted on it), and the
# full study at the quick size (every report key, the relief rows among them; the full-size relief
# bake and its three extra path runs would add about three minutes, so the short demo skips them).
add_test(NAME demo_run
  COMMAND machtex demo --modes nearest,linear,fdi,fdi+smooth,fdi+cut --out ${MACHTEX_DEMO_DIR})
add_test(NAME demo_full_quick_run COMMAND machtex demo --full --quick --out ${MACHTEX_DEMO_FULL_DIR})
set_tests_properties(demo_run demo_full_quick_run PROPERTIES FIXTURES_SETUP demo LABELS cli TIMEOUT 1200)
machtex_add_test_suite(demo bake/cli/demo LABEL cli TOOLS machtex machtex-play FIXTURES demo
  LIBS machtex::runtime machtex::runtime_io nlohmann_json::nlohmann_json)

# The browser player (runtime/web/), in Debian's headless Chromium on SwiftShader, driven by
# puppeteer-core (docs/browser.md "Play in a browser"). Fixtures: web_npm_ci installs the pinned npm
# packages (runtime/web/tests/package-lock.json) into build/web-node; per case, an asset is exported by
# `machtex export` (the demo's façade, after the fixture demo; a small synthetic plane with
# gutters, holes and 12 cameras in srgb8 and in half, and the same plane as a volume asset,
# tests/web/write_web_asset.cpp) and the
# player renders one camera of it and dumps its blends and frames (runtime/web/tests/dump.mjs);
# test_web compares them with blend_view and `machtex render`; the relief cases (the plane with
# heights, the quick full demo's façade baked with relief) with march_relief + blend_view and
# `machtex render --relief on`. Skipped (with a message) where
# node, npm or chromium is missing.
find_program(MACHTEX_NODE_EXECUTABLE node)
find_program(MACHTEX_NPM_EXECUTABLE npm)
find_program(MACHTEX_CHROMIUM_EXECUTABLE chromium)
if(MACHTEX_NODE_EXECUTABLE AND MACHTEX_NPM_EXECUTABLE AND MACHTEX_CHROMIUM_EXECUTABLE)
  set(_web_src ${PROJECT_SOURCE_DIR}/runtime/web)
  set(_web_node ${PROJECT_BINARY_DIR}/web-node)
  set(_web_scratch ${PROJECT_BINARY_DIR}/test-scratch/web)
  set(_web_env "MACHTEX_WEB_NODE=${_web_node}" "CHROMIUM=${MACHTEX_CHROMIUM_EXECUTABLE}")
  # Blends the player is checked on (NAME:MODE:WEIGHTS:K:WIDTH): the issue's three modes at the
  # defaults (the shader's k = 2 path) and the general path with other k and weights.
  set(_web_variants "nearest:nearest:ulr:2:0.3,linear:linear:ulr:2:0.3,fdi:fdi:ulr:2:0.3,fdi-paper_k2:fdi-paper:ulr:2:0.3,fdi_w0:fdi:ulr:2:0,fdi_k4_angular:fdi:angular:4:0.2,linear_k3:linear:ulr:3:0.3,fdi-paper_k4:fdi-paper:ulr:4:0.3,nearest_k1:nearest:ulr:1:0.3,fdi_k8:fdi:ulr:8:0.5")
  configure_file(${_web_src}/tests/package.json ${_web_node}/package.json COPYONLY)
  configure_file(${_web_src}/tests/package-lock.json ${_web_node}/package-lock.json COPYONLY)
  add_test(NAME web_npm_ci
    COMMAND ${MACHTEX_NPM_EXECUTABLE} ci --no-audit --no-fund --prefer-offline --loglevel=error
    WORKING_DIRECTORY ${_web_node})
  set_tests_properties(web_npm_ci PROPERTIES FIXTURES_SETUP web LABELS web TIMEOUT 600)

  add_executable(write_web_asset web/write_web_asset.cpp)
  target_link_libraries(write_web_asset PRIVATE machtex::runtime_io)
  target_include_directories(write_web_asset PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(_case plane8 plane16 volume)
    set(_flag "")
    if(_case STREQUAL "plane16")
      set(_flag "--half")
    elseif(_case STREQUAL "volume")
      set(_flag "--volume")
    endif()
    add_test(NAME web_${_case}_asset COMMAND write_web_asset ${_web_scratch}/${_case} ${_flag})
    set_tests_properties(web_${_case}_asset PROPERTIES FIXTURES_SETUP web_${_case}_asset LABELS web)
  endforeach()

  # case|asset|data folder|camera file (relative to it)|camera|dump folder, for test_web.
  set(_web_cases "")
  foreach(_case facade plane8 plane16 volume)
    if(_case STREQUAL "facade")
      set(_asset ${MACHTEX_DEMO_DIR}/facade.mtex)
      set(_data ${MACHTEX_DEMO_DIR})
      set(_cams capture/path/cameras.json)
      set(_camera path_024)
      set(_needs demo)
    else()
      set(_asset ${_web_scratch}/${_case}/plane.mtex)
      set(_data ${_web_scratch}/${_case})
      set(_cams cameras.json)
      set(_camera view)
      set(_needs web_${_case}_asset)
    endif()
    # The half-encoded plane is exported in pages of 8 rows (16 k samples): the player's sample
    # texture arrays get several layers.
    set(_export_flags "")
    if(_case STREQUAL "plane16")
      set(_export_flags --rows-per-page 8)
    endif()
    set(_export ${_web_scratch}/${_case}/export)
    set(_dump ${_web_scratch}/${_case}/player)
    add_test(NAME web_${_case}_export COMMAND machtex export ${_asset} --out ${_export} --force ${_export_flags})
    set_tests_properties(web_${_case}_export PROPERTIES FIXTURES_REQUIRED ${_needs}
      FIXTURES_SETUP web_${_case} LABELS web TIMEOUT 600)
    add_test(NAME web_${_case}_dump
      COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/dump.mjs --export ${_export} --data ${_data}
        --cameras ${_cams} --camera ${_camera} --variants ${_web_variants} --out ${_dump})
    set_tests_properties(web_${_case}_dump PROPERTIES FIXTURES_REQUIRED "${_needs};web;web_${_case}"
      FIXTURES_SETUP web_dump LABELS web TIMEOUT 900 ENVIRONMENT "${_web_env}")
    add_test(NAME web_${_case}_gltf_validator
      COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/gltf_validator.mjs --export ${_export}
        --out ${_web_scratch}/${_case}/gltf_validator)
    set_tests_properties(web_${_case}_gltf_validator PROPERTIES FIXTURES_REQUIRED "web;web_${_case}" LABELS web
      TIMEOUT 600 ENVIRONMENT "${_web_env}")
    if(_web_cases)
      string(APPEND _web_cases ",")
    endif()
    string(APPEND _web_cases "${_case}|${_asset}|${_data}|${_cams}|${_camera}|${_dump}")
  endforeach()
  # The relief case: the plane with heights (write_web_asset --relief) exported with its relief
  # field; the player dumps the modes with relief on (NAME:MODE:WEIGHTS:K:WIDTH:RELIEF) and the
  # same with relief off, which test_web compares with march_relief + blend_view, with the plain
  # blend_view and with `machtex render --relief on`.
  # A synthetic relief case NAME: write_web_asset FLAG writes the asset, exported and dumped in
  # the player per variant (fixtures web_NAME_asset, web_NAME).
  function(machtex_add_web_relief_case name flag variants)
    set(_dir ${_web_scratch}/${name})
    add_test(NAME web_${name}_asset COMMAND write_web_asset ${_dir} ${flag})
    set_tests_properties(web_${name}_asset PROPERTIES FIXTURES_SETUP web_${name}_asset LABELS web)
    add_test(NAME web_${name}_export COMMAND machtex export ${_dir}/plane.mtex --out ${_dir}/export --force)
    set_tests_properties(web_${name}_export PROPERTIES FIXTURES_REQUIRED web_${name}_asset
      FIXTURES_SETUP web_${name} LABELS web TIMEOUT 600)
    add_test(NAME web_${name}_dump
      COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/dump.mjs --export ${_dir}/export --data ${_dir}
        --cameras cameras.json --camera view --variants ${variants} --out ${_dir}/player)
    set_tests_properties(web_${name}_dump PROPERTIES FIXTURES_REQUIRED "web_${name}_asset;web;web_${name}"
      FIXTURES_SETUP web_dump LABELS web TIMEOUT 900 ENVIRONMENT "${_web_env}")
  endfunction()
  set(_relief ${_web_scratch}/relief)
  set(_web_relief_variants "nearest:nearest:ulr:2:0.3:on,linear:linear:ulr:2:0.3:on,fdi:fdi:ulr:2:0.3:on,fdi_k4_angular:fdi:angular:4:0.2:on,off_nearest:nearest:ulr:2:0.3:off,off_linear:linear:ulr:2:0.3:off,off_fdi:fdi:ulr:2:0.3:off")
  machtex_add_web_relief_case(relief --relief "${_web_relief_variants}")
  add_test(NAME web_relief_gltf_validator
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/gltf_validator.mjs --export ${_relief}/export
      --out ${_relief}/gltf_validator)
  set_tests_properties(web_relief_gltf_validator PROPERTIES FIXTURES_REQUIRED "web;web_relief" LABELS web
    TIMEOUT 600 ENVIRONMENT "${_web_env}")
  # The relief plane split into two charts with a seam map (write_web_asset --relief-seams): the
  # march crosses the split through the seam map, in the player as in the C++ runtime.
  set(_rseams ${_web_scratch}/relief_seams)
  machtex_add_web_relief_case(relief_seams --relief-seams "nearest:nearest:ulr:2:0.3:on,fdi:fdi:ulr:2:0.3:on")
  set(_web_relief_seams_case "relief_seams|${_rseams}/plane.mtex|${_rseams}|cameras.json|view|${_rseams}/player")
  # And the quick full demo's façade baked with --relief (a real height field, one chart).
  set(_frelief ${_web_scratch}/facade_relief)
  add_test(NAME web_facade_relief_export
    COMMAND machtex export ${MACHTEX_DEMO_FULL_DIR}/facade-relief.mtex --out ${_frelief}/export --force)
  set_tests_properties(web_facade_relief_export PROPERTIES FIXTURES_REQUIRED demo
    FIXTURES_SETUP web_facade_relief LABELS web TIMEOUT 600)
  add_test(NAME web_facade_relief_dump
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/dump.mjs --export ${_frelief}/export --data ${MACHTEX_DEMO_FULL_DIR}
      --cameras capture/path/cameras.json --camera path_006 --variants ${_web_relief_variants} --out ${_frelief}/player)
  set_tests_properties(web_facade_relief_dump PROPERTIES FIXTURES_REQUIRED "demo;web;web_facade_relief"
    FIXTURES_SETUP web_dump LABELS web TIMEOUT 900 ENVIRONMENT "${_web_env}")
  # The same from an orbit frame beyond the photos' directions (orbit_000: most tiles beyond 10
  # degrees of every camera), where the march turns toward the cameras.
  add_test(NAME web_facade_relief_orbit_dump
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/dump.mjs --export ${_frelief}/export --data ${MACHTEX_DEMO_FULL_DIR}
      --cameras capture/orbit/cameras.json --camera orbit_000 --variants ${_web_relief_variants} --out ${_frelief}/player_orbit)
  set_tests_properties(web_facade_relief_orbit_dump PROPERTIES FIXTURES_REQUIRED "demo;web;web_facade_relief"
    FIXTURES_SETUP web_dump LABELS web TIMEOUT 900 ENVIRONMENT "${_web_env}")
  set(_web_relief_cases "relief|${_relief}/plane.mtex|${_relief}|cameras.json|view|${_relief}/player,facade_relief|${MACHTEX_DEMO_FULL_DIR}/facade-relief.mtex|${MACHTEX_DEMO_FULL_DIR}|capture/path/cameras.json|path_006|${_frelief}/player,facade_relief_orbit|${MACHTEX_DEMO_FULL_DIR}/facade-relief.mtex|${MACHTEX_DEMO_FULL_DIR}|capture/orbit/cameras.json|orbit_000|${_frelief}/player_orbit")
  foreach(_check three_loader player_errors)
    set(_extra "")
    set(_fixtures "web;web_facade")
    if(_check STREQUAL "player_errors")
      set(_extra --relief-export ${_relief}/export --seams-export ${_rseams}/export)
      set(_fixtures "web;web_facade;web_relief;web_relief_seams")
    endif()
    add_test(NAME web_${_check}
      COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/${_check}.mjs --export ${_web_scratch}/facade/export
        --data ${MACHTEX_DEMO_DIR} --out ${_web_scratch}/${_check} ${_extra})
    set_tests_properties(web_${_check} PROPERTIES FIXTURES_REQUIRED "${_fixtures}" LABELS web TIMEOUT 600
      ENVIRONMENT "${_web_env}")
  endforeach()
  # The player's GL lifetime: a lost and restored context draws the same frame, dispose() frees
  # every GL object it made.
  add_test(NAME web_player_context
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/player_context.mjs --export ${_web_scratch}/facade/export
      --data ${MACHTEX_DEMO_DIR} --cameras capture/cameras.json --camera photo_03)
  set_tests_properties(web_player_context PROPERTIES FIXTURES_REQUIRED "web;web_facade" LABELS web TIMEOUT 600
    ENVIRONMENT "${_web_env}")
  # The player's loading order: the fallback texture on the proxy first (data-frame `fallback`, its
  # pixels against the GLB's fallback PNG drawn on the mesh in Node), then the view-dependent frame
  # (the one readFrame() gives); the UI says it is loading meanwhile; a corrupt data image after
  # the fallback frame still ends in one line on the page. Times printed, not asserted.
  add_test(NAME web_player_first_frame
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/player_first_frame.mjs --export ${_web_scratch}/facade/export
      --data ${MACHTEX_DEMO_DIR} --cameras capture/path/cameras.json --camera path_024
      --out ${_web_scratch}/player_first_frame)
  set_tests_properties(web_player_first_frame PROPERTIES FIXTURES_REQUIRED "web;web_facade" LABELS web TIMEOUT 600
    ENVIRONMENT "${_web_env}")
  # The same for the volume plane: its first frame is the mesh in its vertex colours.
  add_test(NAME web_player_first_frame_volume
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/player_first_frame.mjs --export ${_web_scratch}/volume/export
      --data ${_web_scratch}/volume --cameras cameras.json --camera view --out ${_web_scratch}/player_first_frame_volume)
  set_tests_properties(web_player_first_frame_volume PROPERTIES FIXTURES_REQUIRED "web;web_volume_asset;web_volume"
    LABELS web TIMEOUT 600 ENVIRONMENT "${_web_env}")
  add_test(NAME web_png_decoder COMMAND ${MACHTEX_NODE_EXECUTABLE} --test ${_web_src}/tests/png_test.mjs)
  set_tests_properties(web_png_decoder PROPERTIES LABELS web TIMEOUT 120)
  # The GLB loader (mtex_gltf.js) against broken files: minimal cases of what its fuzz harness
  # found (gltf_test.mjs), then the harness over its corpus, as the C++ targets' fuzz_corpus.NAME
  # (every seed loads, every past finding is refused with an error of the loader's own), and 500
  # mutations with seed 1, a few seconds (tests/fuzz/README.md; scripts/fuzz.sh runs it for longer).
  add_test(NAME web_gltf_loader COMMAND ${MACHTEX_NODE_EXECUTABLE} --test ${_web_src}/tests/gltf_test.mjs)
  set_tests_properties(web_gltf_loader PROPERTIES LABELS web TIMEOUT 120)
  add_test(NAME fuzz_corpus.glb
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/fuzz/js/glb_fuzz.mjs --runs 500 --seed 1 --timeout 10
      --artifacts ${_web_scratch}/glb_fuzz/artifacts ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/glb)
  set_tests_properties(fuzz_corpus.glb PROPERTIES LABELS "web;fuzz" TIMEOUT 120)
  # ESLint (pinned in the tests' lockfile) over the project's JavaScript with eslint.config.js:
  # the recommended rules and a few more that catch bugs, browser globals for the player, Node's
  # for the tests. Any finding, an error or a warning, fails.
  add_test(NAME web_lint
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_node}/node_modules/eslint/bin/eslint.js
      --config ${PROJECT_SOURCE_DIR}/eslint.config.js --max-warnings 0
      runtime/web examples/three tests/fuzz/js eslint.config.js
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(web_lint PROPERTIES FIXTURES_REQUIRED web LABELS web TIMEOUT 120
    ENVIRONMENT "MACHTEX_WEB_NODE=${_web_node}")

  # The three.js plugin (runtime/web/three/, docs/browser.md "Play in a three.js app"): the façade, the relief façade
  # and the volume plane rendered through it in a three.js scene (three_plugin.mjs --dump: the view texture and the
  # frame, which test_web compares with blend_view and `machtex render`), then its behaviour in an
  # app (--checks: two assets, a second camera in a second viewport, dispose() counted on the
  # context, a lost and restored context, bad files, resizing, lights and tone mapping).
  set(_web_three ${_web_scratch}/three)
  set(_web_three_cases "three_facade|${MACHTEX_DEMO_DIR}/facade.mtex|${MACHTEX_DEMO_DIR}|capture/cameras.json|photo_03|${_web_three}/facade_photo_03,three_facade_second|${MACHTEX_DEMO_DIR}/facade.mtex|${MACHTEX_DEMO_DIR}|capture/cameras.json|photo_06|${_web_three}/facade_photo_06,three_facade_relief|${MACHTEX_DEMO_FULL_DIR}/facade-relief.mtex|${MACHTEX_DEMO_FULL_DIR}|capture/path/cameras.json|path_006|${_web_three}/facade_relief_path_006,three_volume|${_web_scratch}/volume/plane.mtex|${_web_scratch}/volume|cameras.json|view|${_web_three}/volume_view")
  set(_web_three_exports "${MACHTEX_DEMO_DIR}/facade.mtex=${_web_scratch}/facade/export,${MACHTEX_DEMO_FULL_DIR}/facade-relief.mtex=${_frelief}/export,${_web_scratch}/volume/plane.mtex=${_web_scratch}/volume/export")
  add_test(NAME web_three_dump
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/three_plugin.mjs --dump --cases ${_web_three_cases}
      --exports ${_web_three_exports})
  set_tests_properties(web_three_dump PROPERTIES FIXTURES_REQUIRED "demo;web;web_facade;web_facade_relief;web_volume_asset;web_volume"
    FIXTURES_SETUP web_dump LABELS web TIMEOUT 900 ENVIRONMENT "${_web_env}")
  add_test(NAME web_three_plugin
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/three_plugin.mjs --checks --facade-export ${_web_scratch}/facade/export
      --plane-export ${_web_scratch}/plane8/export --volume-export ${_web_scratch}/volume/export --out ${_web_three}/checks)
  set_tests_properties(web_three_plugin PROPERTIES FIXTURES_REQUIRED "web;web_facade;web_plane8;web_volume" LABELS web TIMEOUT 900
    ENVIRONMENT "${_web_env}")
  # The npm package: its version is the project's, its files the player's (runtime/web/FILES) and
  # the plugin; `npm pack`, then the example app (examples/three) installed from the tarball into a
  # folder of its own and run headless.
  add_test(NAME web_package
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/package_check.mjs --version ${PROJECT_VERSION})
  set_tests_properties(web_package PROPERTIES LABELS web TIMEOUT 60)
  add_test(NAME web_npm_pack_example
    COMMAND ${MACHTEX_NODE_EXECUTABLE} ${_web_src}/tests/pack_example.mjs --example ${PROJECT_SOURCE_DIR}/examples/three
      --export ${_web_scratch}/facade/export --out ${_web_scratch}/pack)
  set_tests_properties(web_npm_pack_example PROPERTIES FIXTURES_REQUIRED "web;web_facade" LABELS web TIMEOUT 900
    ENVIRONMENT "${_web_env};MACHTEX_NPM=${MACHTEX_NPM_EXECUTABLE}")
  machtex_add_test_suite(web web TOOLS machtex FIXTURES web_dump
    LIBS machtex::eval machtex::runtime_io)
  target_compile_definitions(test_web PRIVATE
    MACHTEX_WEB_CASES="${_web_cases}"
    MACHTEX_WEB_VARIANTS="${_web_variants}"
    MACHTEX_WEB_RELIEF_CASES="${_web_relief_cases}"
    MACHTEX_WEB_RELIEF_SEAMS_CASE="${_web_relief_seams_case}"
    MACHTEX_WEB_RELIEF_VARIANTS="${_web_relief_variants}"
    MACHTEX_WEB_THREE_CASES="${_web_three_cases}")
else()
  message(STATUS "browser tests (label web) skipped: node, npm or chromium not found (scripts/install-deps.sh installs them)")
endif()

# The runtime's dependency wall, proven by building its sources with nothing but GLM headers,
# the standard library and threads.
add_test(NAME runtime_builds_with_glm_alone
  COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER}
    -DROOT=${PROJECT_SOURCE_DIR}
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/runtime_standalone
    "-DSOURCES=${MACHTEX_RUNTIME_SOURCE_PATHS}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/runtime/check_standalone.cmake)
set_tests_properties(runtime_builds_with_glm_alone PROPERTIES LABELS runtime TIMEOUT 600)

# The embedding example (runtime/examples/embed) built as a project of its own, both ways an
# embedder gets machtex::runtime: find_package after `cmake --install` of this build tree (which
# needs the tools built), and add_subdirectory(runtime) with nothing but GLM. It plays the plane
# asset written by write_plane_asset. The example gets this build's compile and link options
# (MACHTEX_SANITIZE's among them: the installed runtime needs them).
add_executable(write_plane_asset runtime/embed/write_plane_asset.cpp)
target_link_libraries(write_plane_asset PRIVATE machtex::runtime)
target_include_directories(write_plane_asset PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
get_directory_property(_embed_compile_options COMPILE_OPTIONS)
get_directory_property(_embed_link_options LINK_OPTIONS)
string(REPLACE ";" " " _embed_compile_options "${_embed_compile_options}")
string(REPLACE ";" " " _embed_link_options "${_embed_link_options}")
set(_embed_env "")
if(MACHTEX_SANITIZE)
  set(_embed_env ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()
foreach(_way find_package add_subdirectory)
  add_test(NAME runtime_embed_${_way}
    COMMAND ${CMAKE_COMMAND}
      -DWAY=${_way}
      -DROOT=${PROJECT_SOURCE_DIR}
      -DBUILD=${PROJECT_BINARY_DIR}
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/embed_${_way}
      -DWRITE_ASSET=$<TARGET_FILE:write_plane_asset>
      -DGENERATOR=${CMAKE_GENERATOR}
      -DCXX=${CMAKE_CXX_COMPILER}
      -DBINDIR=${CMAKE_INSTALL_BINDIR}
      -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
      -DINCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR}
      -DDOCDIR=${CMAKE_INSTALL_DOCDIR}
      -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
      "-DCXX_FLAGS=${_embed_compile_options}"
      "-DLINK_FLAGS=${_embed_link_options}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/runtime/embed/check_embed_example.cmake)
  set_tests_properties(runtime_embed_${_way} PROPERTIES LABELS runtime TIMEOUT 600 ${_embed_env})
endforeach()

# The Python module's pytest suite (python/tests; label python), when the module is built
# and its interpreter has pytest. It runs the machtex tool for the quick demo it measures against.
if(TARGET machtex_python)
  execute_process(COMMAND ${MACHTEX_PYTHON_EXECUTABLE} -c "import pytest" RESULT_VARIABLE _no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest EQUAL 0)
    file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-scratch)  # pytest creates its --basetemp, not parents
    add_test(NAME python_pytest
      COMMAND ${MACHTEX_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
        --basetemp=${PROJECT_BINARY_DIR}/test-scratch/pytest ${PROJECT_SOURCE_DIR}/python/tests)
    set(_python_env "PYTHONPATH=${MACHTEX_PYTHON_MODULE_DIR}" "MACHTEX_TOOL=$<TARGET_FILE:machtex>")
    if(MACHTEX_PYTHON_PRELOAD)  # MACHTEX_SANITIZE: the interpreter itself is not instrumented
      list(APPEND _python_env "LD_PRELOAD=${MACHTEX_PYTHON_PRELOAD}" "ASAN_OPTIONS=detect_leaks=0")
    endif()
    set_tests_properties(python_pytest PROPERTIES LABELS python TIMEOUT 1800 ENVIRONMENT "${_python_env}")
    # The pip package into a fresh venv, then pytest from the root without environment variables
    # (python/tests/pip_install_test.sh). Not under the sanitizers: the module is not instrumented
    # for a plain interpreter there.
    if(NOT MACHTEX_SANITIZE)
      add_test(NAME python_pip_install
        COMMAND bash ${PROJECT_SOURCE_DIR}/python/tests/pip_install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
          ${MACHTEX_PYTHON_EXECUTABLE} ${MACHTEX_DEMO_DIR}/facade.mtex ${PROJECT_BINARY_DIR}/test-scratch/pip)
      set_tests_properties(python_pip_install PROPERTIES LABELS python TIMEOUT 1800 FIXTURES_REQUIRED demo)
    endif()
  else()
    message(STATUS "machtex Python tests: skipped (${MACHTEX_PYTHON_EXECUTABLE} has no pytest; install python3-pytest)")
  endif()
endif()

# The fuzz targets (tests/fuzz/README.md); here, their corpora replayed under CTest.
add_subdirectory(fuzz)

if(MACHTEX_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The docs: every relative link in the repository's Markdown resolves inside it
# (tests/docs/check_links.py), and the demo's report matches its documented schema.
find_program(MACHTEX_DOCS_PYTHON NAMES python3 python)
if(MACHTEX_DOCS_PYTHON)
  add_test(NAME docs_links COMMAND ${MACHTEX_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs_links PROPERTIES LABELS docs)
  # The demo's report.json, from both demo fixtures, against its schema (the tables of
  # docs/demo-report.md, tests/docs/check_report_schema.py): an undocumented key, a missing required
  # one or a wrong type fails; --self-test checks that each of those is caught.
  add_test(NAME docs_report_schema
    COMMAND ${MACHTEX_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_report_schema.py
            --schema ${PROJECT_SOURCE_DIR}/docs/demo-report.md --self-test
            ${MACHTEX_DEMO_DIR}/report.json ${MACHTEX_DEMO_FULL_DIR}/report.json)
  set_tests_properties(docs_report_schema PROPERTIES LABELS docs FIXTURES_REQUIRED demo)
endif()
