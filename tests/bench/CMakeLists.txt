# Google Benchmark programs: built by default, never run by CTest. Each speed claim measures its
# baseline in the same run (raw Embree rays for the bake, memcpy bandwidth for the runtime).
file(GLOB _bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp")
foreach(_src IN LISTS _bench_sources)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE machtex::eval machtex::synth machtex::bake benchmark::benchmark)
  target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # bench/bench_util.h, common/
endforeach()

# The atlas and volume benchmarks run on the procedural test meshes (tests/common/mesh_generators.h).
foreach(_bench atlas_bench volume_bench)
  if(TARGET ${_bench})
    target_sources(${_bench} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common/mesh_generators.cpp)
  endif()
endforeach()

# The atlas benchmark also runs on the shared meshes (tests/CMakeLists.txt: MACHTEX_SHARED_DATA).
if(TARGET atlas_bench)
  target_compile_definitions(atlas_bench PRIVATE MACHTEX_SHARED_DATA="${MACHTEX_SHARED_DATA}")
endif()

# The large-photo-set benchmark runs `machtex bake` in child processes and writes JPEG photos.
if(TARGET scale_bench)
  target_link_libraries(scale_bench PRIVATE PkgConfig::OIIO)
  target_compile_definitions(scale_bench PRIVATE MACHTEX_TOOL="$<TARGET_FILE:machtex>"
                                                 MACHTEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(scale_bench machtex)
endif()
