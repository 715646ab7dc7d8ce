# Fuzz targets of the readers (README.md here), one <name>_fuzz.cpp each, with a seed corpus in
# corpus/<name>/ and a dictionary in dict/<name>.dict.
# - MACHTEX_FUZZ=ON (clang): libFuzzer executables, instrumented with ASan and UBSan (top-level
#   CMakeLists.txt). scripts/fuzz.sh builds the target fuzz_targets and runs them.
# - Otherwise (the test build): the same sources with replay_main.cpp, a driver that runs every
#   file of the corpus once. CTest runs those under the module's label, so that every seed and
#   every crash reproducer stays a regression test, also in the MACHTEX_SANITIZE build.

add_custom_target(fuzz_targets)

if(MACHTEX_FUZZ)
  # Only the readers' sources, each room's as its own small library: the whole libraries would
  # add the volumes, the visual hull and the blending code, most of the instrumented build's time
  # and nothing a target reaches. A reader that starts to use another source of its room fails
  # to link here; add that source to the list.
  set(_src ${PROJECT_SOURCE_DIR})
  add_library(machtex_fuzz_runtime STATIC
    ${_src}/runtime/asset.cpp ${_src}/runtime/camera.cpp ${_src}/runtime/file_util.cpp
    ${_src}/runtime/image.cpp ${_src}/runtime/log.cpp ${_src}/runtime/voxel_index.cpp)
  target_include_directories(machtex_fuzz_runtime PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(machtex_fuzz_runtime PUBLIC glm::glm Threads::Threads)
  add_library(machtex_fuzz_runtime_io STATIC ${_src}/runtime/io/camera_json.cpp ${_src}/runtime/io/image_io.cpp
    ${_src}/runtime/io/image_oiio.cpp ${_src}/runtime/io/png_data.cpp)
  target_compile_definitions(machtex_fuzz_runtime_io PRIVATE MACHTEX_IMAGE_OIIO_LINKED)  # no plugin to load
  target_link_libraries(machtex_fuzz_runtime_io
    PUBLIC machtex_fuzz_runtime ZLIB::ZLIB PRIVATE nlohmann_json::nlohmann_json PkgConfig::OIIO TBB::tbb)
  add_library(machtex_fuzz_bake STATIC ${_src}/bake/part_file.cpp)
  target_link_libraries(machtex_fuzz_bake PUBLIC machtex_fuzz_runtime PRIVATE nlohmann_json::nlohmann_json)
  add_library(machtex_fuzz_cameras STATIC ${_src}/bake/cameras/formats.cpp ${_src}/bake/cameras/import.cpp)
  target_link_libraries(machtex_fuzz_cameras PUBLIC machtex_fuzz_runtime_io PRIVATE nlohmann_json::nlohmann_json)
  add_library(machtex_fuzz_geometry STATIC
    ${_src}/geometry/mesh.cpp ${_src}/geometry/mesh_io.cpp ${_src}/geometry/obj_io.cpp
    ${_src}/geometry/subdiv.cpp ${_src}/runtime/io/obj_parse.cpp)
  target_link_libraries(machtex_fuzz_geometry
    PUBLIC machtex_fuzz_runtime PRIVATE OpenMeshCore machtex::opensubdiv)
endif()

# machtex_add_fuzz_target(NAME ROOM): <NAME>_fuzz from <NAME>_fuzz.cpp, linking the room's
# library (runtime, runtime_io, cameras, geometry or bake), and the CTest test fuzz_corpus.<NAME>
# (labels: ROOM and fuzz) that replays corpus/<NAME>/.
function(machtex_add_fuzz_target name room)
  set(_target ${name}_fuzz)
  set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(NOT EXISTS ${_corpus})
    message(FATAL_ERROR "fuzz target ${name}: no seed corpus in tests/fuzz/corpus/${name}")
  endif()
  if(MACHTEX_FUZZ)
    add_executable(${_target} ${name}_fuzz.cpp)
    target_link_options(${_target} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${_target} PRIVATE machtex_fuzz_${room})
    set(_replay ${_target} -runs=0 ${_corpus})
  else()
    add_executable(${_target} ${name}_fuzz.cpp replay_main.cpp)
    target_link_libraries(${_target} PRIVATE machtex::${room})
    set(_replay ${_target} ${_corpus})
  endif()
  add_dependencies(fuzz_targets ${_target})
  add_test(NAME fuzz_corpus.${name} COMMAND ${_replay})
  set(_env "")
  if(MACHTEX_SANITIZE OR MACHTEX_FUZZ)
    set(_env ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
  endif()
  set_tests_properties(fuzz_corpus.${name} PROPERTIES LABELS "${room};fuzz" TIMEOUT 300 ${_env})
endfunction()

machtex_add_fuzz_target(asset runtime)
machtex_add_fuzz_target(camera_json runtime_io)
machtex_add_fuzz_target(png runtime_io)
machtex_add_fuzz_target(part bake)
machtex_add_fuzz_target(colmap_text cameras)
machtex_add_fuzz_target(colmap_binary cameras)
machtex_add_fuzz_target(nerf cameras)
machtex_add_fuzz_target(bundler cameras)
machtex_add_fuzz_target(middlebury cameras)
machtex_add_fuzz_target(obj geometry)
machtex_add_fuzz_target(ply geometry)
machtex_add_fuzz_target(off geometry)
machtex_add_fuzz_target(stl geometry)
machtex_add_fuzz_target(om geometry)
machtex_add_fuzz_target(cage geometry)

# The generator of the seed corpora (README.md here), built on request only:
#   cmake --build build --target fuzz_make_corpus && build/tests/fuzz/fuzz_make_corpus tests/fuzz/corpus
if(NOT MACHTEX_FUZZ)
  add_executable(fuzz_make_corpus EXCLUDE_FROM_ALL make_corpus.cpp)
  target_link_libraries(fuzz_make_corpus PRIVATE machtex::cameras machtex::geometry machtex::bake machtex::runtime_io
                                                 OpenMeshCore)
  # OpenMesh's property arrays push default-constructed (uninitialised by design) vectors, which
  # GCC 12 reports through the inlined allocator when this file adds vertices.
  target_compile_options(fuzz_make_corpus PRIVATE -Wno-maybe-uninitialized)
endif()
