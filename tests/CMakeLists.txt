# One GoogleTest executable per module, sources found by name (tests/<module>/*_test.cpp),
# registered with CTest and labelled by module. Benchmarks live in tests/bench/ and never run
# under CTest.

set(MACHTEX_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Shared read-only test data (meshes, real photographs)")

function(machtex_add_test_suite module)
  file(GLOB _sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp")
  if(NOT _sources)
    return()
  endif()
  set(_target test_${module})
  add_executable(${_target} ${_sources} ${CMAKE_CURRENT_SOURCE_DIR}/common/test_util.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/common/mesh_generators.cpp)
  target_link_libraries(${_target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${_target} PRIVATE
    MACHTEX_SHARED_DATA="${MACHTEX_SHARED_DATA}"
    MACHTEX_BINARY_DIR="${PROJECT_BINARY_DIR}"
    MACHTEX_TOOL="$<TARGET_FILE:machtex>"
    MACHTEX_PLAYER="$<TARGET_FILE:machtex-play>")
  add_dependencies(${_target} machtex machtex-play)
  set(_env "")
  if(MACHTEX_SANITIZE)
    set(_env ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
  gtest_discover_tests(${_target}
    PROPERTIES LABELS ${module} ${_env}
    DISCOVERY_TIMEOUT 60)
endfunction()

machtex_add_test_suite(runtime machtex::runtime machtex::runtime_io machtex::image_io)  # the player test reads PNGs back
machtex_add_test_suite(geometry machtex::geometry TBB::tbb OpenVDB::openvdb)  # volume tests write grids directly
machtex_add_test_suite(atlas machtex::atlas TBB::tbb)
machtex_add_test_suite(bake machtex::bake)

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

if(MACHTEX_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
