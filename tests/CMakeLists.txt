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
    ${CMAKE_CURRENT_SOURCE_DIR}/common/mesh_generators.cpp)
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

# The demo, run once as the CTest fixture "demo" before the tests that read its reports: the
# short demo with the seam strategies added (the project's claims are asserted on it), and the
# full study at the quick size (every report key).
add_test(NAME demo_run
  COMMAND machtex demo --modes nearest,linear,fdi,fdi+smooth,fdi+cut --out ${MACHTEX_DEMO_DIR})
add_test(NAME demo_full_quick_run COMMAND machtex demo --full --quick --out ${MACHTEX_DEMO_FULL_DIR})
set_tests_properties(demo_run demo_full_quick_run PROPERTIES FIXTURES_SETUP demo LABELS cli TIMEOUT 1200)
machtex_add_test_suite(demo bake/cli/demo LABEL cli TOOLS machtex machtex-play FIXTURES demo
  LIBS machtex::runtime nlohmann_json::nlohmann_json)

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

# The Python module's pytest suite (runtime/python/tests; label python), when the module is built
# and its interpreter has pytest. It runs the machtex tool for the quick demo it measures against.
if(TARGET machtex_python)
  execute_process(COMMAND ${MACHTEX_PYTHON_EXECUTABLE} -c "import pytest" RESULT_VARIABLE _no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest EQUAL 0)
    file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-scratch)  # pytest creates its --basetemp, not parents
    add_test(NAME python_pytest
      COMMAND ${MACHTEX_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
        --basetemp=${PROJECT_BINARY_DIR}/test-scratch/pytest ${PROJECT_SOURCE_DIR}/runtime/python/tests)
    set_tests_properties(python_pytest PROPERTIES LABELS python TIMEOUT 900
      ENVIRONMENT "PYTHONPATH=${MACHTEX_PYTHON_MODULE_DIR};MACHTEX_TOOL=$<TARGET_FILE:machtex>")
  else()
    message(STATUS "machtex Python tests: skipped (${MACHTEX_PYTHON_EXECUTABLE} has no pytest; install python3-pytest)")
  endif()
endif()

if(MACHTEX_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
