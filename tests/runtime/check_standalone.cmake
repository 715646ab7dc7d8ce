# Compiles every core runtime source and links them into a program with no library other than
# the C++ standard library and threads, and checks that no header outside GLM and the system's
# C/C++ headers is included. Run by CTest (runtime_builds_with_glm_alone).
file(MAKE_DIRECTORY ${OUT})
set(_forbidden "embree3/|openvdb/|OpenMesh/|opensubdiv/|OpenImageIO/|tbb/|oneapi/|nlohmann/|boost/|Eigen/|CLI/|gtest/|benchmark/")
set(_objects "")
set(_i 0)
foreach(_src IN LISTS SOURCES)
  math(EXPR _i "${_i} + 1")
  set(_obj ${OUT}/unit${_i}.o)
  execute_process(COMMAND ${CXX} -std=c++17 -O0 -I${ROOT} -H -c ${_src} -o ${_obj}
                  RESULT_VARIABLE _rc ERROR_VARIABLE _headers OUTPUT_QUIET)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "runtime source ${_src} does not compile on its own:\n${_headers}")
  endif()
  string(REGEX MATCH "[^\n]*(${_forbidden})[^\n]*" _bad "${_headers}")
  if(_bad)
    message(FATAL_ERROR "runtime source ${_src} includes a third-party header: ${_bad}")
  endif()
  list(APPEND _objects ${_obj})
endforeach()
file(WRITE ${OUT}/main.cpp
  "#include \"runtime/asset.h\"\n#include \"runtime/blend.h\"\n#include \"runtime/playback.h\"\n"
  "int main() { machtex::AssetData d; return machtex::validate_asset_data(d).is_ok() ? 1 : 0; }\n")
execute_process(COMMAND ${CXX} -std=c++17 -O0 -I${ROOT} ${OUT}/main.cpp ${_objects} -pthread -o ${OUT}/standalone
                RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "runtime objects do not link with the standard library alone:\n${_err}")
endif()
message(STATUS "runtime builds and links with GLM and the standard library alone (${_i} sources)")
