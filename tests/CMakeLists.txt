# One GoogleTest executable per module, sources found by name (tests/<module>/*_test.cpp),
# registered with CTest and labelled by module. Benchmarks live in tests/bench/ and never run
# under CTest.

set(MACHTEX_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Shared read-only test data (meshes, real photographs)")

# machtex_add_test_suite(NAME DIR [TOOLS exe...] LIBS lib...): one GoogleTest executable
# test_NAME from DIR/*_test.cpp, labelled NAME. Only suites that run the command-line tools name
# them under TOOLS, so the others do not wait for the executables to link.
function(machtex_add_test_suite name dir)
  cmake_parse_arguments(PARSE_ARGV 2 _suite "" "" "TOOLS;LIBS")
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
    MACHTEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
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
  set(_env "")
  if(MACHTEX_SANITIZE)
    set(_env ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
  gtest_discover_tests(${_target}
    PROPERTIES LABELS ${name} ${_env}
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

# The fuzz targets (tests/fuzz/README.md); here, their corpora replayed under CTest.
add_subdirectory(fuzz)

if(MACHTEX_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
