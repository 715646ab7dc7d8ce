# Builds and runs the embedding example (runtime/examples/embed) as a project of its own, the
# two ways an embedder gets machtex::runtime (docs/embedding.md "Embedding the runtime"):
#   WAY=find_package     `cmake --install` the machtex build tree BUILD into a fresh prefix, check
#                        what landed there, and build the example against it with find_package;
#   WAY=add_subdirectory build the example with the runtime's sources added as a subdirectory.
# Either way every machtex dependency but GLM (and threads) is disabled for find_package, the
# example must load no shared library but machtex's runtime and the C and C++ runtimes, and its
# frame of the plane asset written
# by WRITE_ASSET (tests/runtime/embed/write_plane_asset.cpp) is checked: size, coverage, the first
# camera's colour, the PPM. Run by CTest (runtime_embed_find_package, runtime_embed_add_subdirectory).
# Inputs: WAY, ROOT (machtex sources), BUILD (its build tree), OUT (scratch folder, emptied),
# WRITE_ASSET, GENERATOR, CXX, the build's install folders BINDIR, LIBDIR, INCLUDEDIR, DOCDIR
# (relative, GNUInstallDirs), and optional: LAUNCHER (compiler launcher), CXX_FLAGS and
# LINK_FLAGS (the machtex build's compile and link options, e.g. its sanitizers).

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${_rc}):\n${ARGN}\n${_out}\n${_err}")
  endif()
  set(run_output "${_out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})

run("writing the plane asset" ${WRITE_ASSET} ${OUT}/plane.mtex)
# Both programs print colours as three %.4f.
set(_decimal "([0-9]+\\.[0-9][0-9][0-9][0-9])")
set(_rgb "${_decimal} ${_decimal} ${_decimal}")
if(NOT run_output MATCHES "first camera ([^ ]+) ([0-9]+)x([0-9]+), colour \\(linear RGB\\) ${_rgb}")
  message(FATAL_ERROR "unexpected output of ${WRITE_ASSET}: ${run_output}")
endif()
set(_camera ${CMAKE_MATCH_1})
set(_width ${CMAKE_MATCH_2})
set(_height ${CMAKE_MATCH_3})
set(_colour ${CMAKE_MATCH_4} ${CMAKE_MATCH_5} ${CMAKE_MATCH_6})

# Every dependency of the rest of machtex: the example must configure without any of them.
set(_not_runtime embree TBB CLI11 nlohmann_json Eigen3 OpenMesh Boost OpenVDB PkgConfig GTest benchmark)
set(_configure ${CMAKE_COMMAND} -S ${ROOT}/runtime/examples/embed -B ${OUT}/build -G ${GENERATOR}
    -DCMAKE_CXX_COMPILER=${CXX} "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}"
    "-DCMAKE_EXE_LINKER_FLAGS=${LINK_FLAGS}" "-DCMAKE_SHARED_LINKER_FLAGS=${LINK_FLAGS}")
if(LAUNCHER)
  list(APPEND _configure -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
foreach(_pkg IN LISTS _not_runtime)
  list(APPEND _configure -DCMAKE_DISABLE_FIND_PACKAGE_${_pkg}=ON)
endforeach()

if(WAY STREQUAL "find_package")
  set(_prefix ${OUT}/prefix)
  run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD} --prefix ${_prefix})
  # The headers: every public header of runtime/, and every "runtime/..." that one includes.
  file(GLOB _source_headers RELATIVE ${ROOT}/runtime ${ROOT}/runtime/*.h)
  file(GLOB _installed_headers RELATIVE ${_prefix}/${INCLUDEDIR}/machtex/runtime
       ${_prefix}/${INCLUDEDIR}/machtex/runtime/*.h)
  list(SORT _source_headers)
  list(SORT _installed_headers)
  if(NOT _source_headers STREQUAL _installed_headers)
    message(FATAL_ERROR "installed runtime headers (${_installed_headers}) are not runtime/*.h "
                        "(${_source_headers}): update MACHTEX_RUNTIME_PUBLIC_HEADERS")
  endif()
  foreach(_header IN LISTS _installed_headers)
    file(STRINGS ${_prefix}/${INCLUDEDIR}/machtex/runtime/${_header} _includes REGEX "^#include \"runtime/")
    foreach(_line IN LISTS _includes)
      string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" _included "${_line}")
      if(NOT EXISTS ${_prefix}/${INCLUDEDIR}/machtex/${_included})
        message(FATAL_ERROR "installed runtime/${_header} includes ${_included}, which is not installed")
      endif()
    endforeach()
  endforeach()
  foreach(_file ${BINDIR}/machtex ${BINDIR}/machtex-play ${DOCDIR}/ASSET_FORMAT.md
          ${LIBDIR}/cmake/machtex/machtexConfig.cmake ${LIBDIR}/cmake/machtex/machtexConfigVersion.cmake)
    if(NOT EXISTS ${_prefix}/${_file})
      message(FATAL_ERROR "cmake --install did not install ${_file}")
    endif()
  endforeach()
  # The installed tools run (their shared libraries are found from bin/).
  foreach(_tool machtex machtex-play)
    run("the installed ${_tool}" ${_prefix}/${BINDIR}/${_tool} --help)
  endforeach()
  run("configuring the example against the installed package" ${_configure}
      -DCMAKE_PREFIX_PATH=${_prefix})
  file(STRINGS ${OUT}/build/CMakeCache.txt _machtex_dir REGEX "^machtex_DIR:")
  if(NOT _machtex_dir STREQUAL "machtex_DIR:PATH=${_prefix}/${LIBDIR}/cmake/machtex")
    message(FATAL_ERROR "find_package(machtex) found ${_machtex_dir}, not the fresh install in ${_prefix}")
  endif()
elseif(WAY STREQUAL "add_subdirectory")
  run("configuring the example with add_subdirectory(runtime)" ${_configure}
      -DMACHTEX_SOURCE_DIR=${ROOT})
  if(EXISTS ${OUT}/build/machtex-runtime/io)
    message(FATAL_ERROR "add_subdirectory(runtime) added runtime/io without MACHTEX_RUNTIME_IO")
  endif()
else()
  message(FATAL_ERROR "WAY must be find_package or add_subdirectory, not '${WAY}'")
endif()
run("building the example" ${CMAKE_COMMAND} --build ${OUT}/build --parallel 2)
set(_example ${OUT}/build/machtex-embed)

# Linked to machtex::runtime alone: no shared library beyond it (when machtex built it shared)
# and the C and C++ runtimes.
find_program(_readelf readelf)
if(_readelf)
  run("readelf" ${_readelf} -d ${_example})
  string(REGEX MATCHALL "Shared library: \\[[^]]+\\]" _needed "${run_output}")
  foreach(_lib IN LISTS _needed)
    if(NOT _lib MATCHES "\\[(libmachtex_runtime|libstdc\\+\\+|libm|libgcc_s|libc|libpthread|ld-linux[^]]*)\\.so[^]]*\\]")
      message(FATAL_ERROR "the example links more than the runtime: ${_lib}")
    endif()
  endforeach()
endif()

run("running the example" ${_example} ${OUT}/plane.mtex ${OUT}/frame.ppm)
message(STATUS "${run_output}")
if(NOT run_output MATCHES "^([^:]+): ([0-9]+)x([0-9]+), ([0-9]+) covered pixels, mean colour \\(linear RGB\\) ${_rgb}\n$")
  message(FATAL_ERROR "unexpected output of the example: ${run_output}")
endif()
if(NOT CMAKE_MATCH_1 STREQUAL _camera OR NOT CMAKE_MATCH_2 EQUAL _width OR NOT CMAKE_MATCH_3 EQUAL _height)
  message(FATAL_ERROR "the example rendered ${CMAKE_MATCH_1} at ${CMAKE_MATCH_2}x${CMAKE_MATCH_3}, "
                      "not the first camera ${_camera} at ${_width}x${_height}")
endif()
set(_covered ${CMAKE_MATCH_4})
set(_mean ${CMAKE_MATCH_5} ${CMAKE_MATCH_6} ${CMAKE_MATCH_7})
math(EXPR _pixels "${_width} * ${_height}")
# The plane fills part of the first camera's view (arc_cameras: 2 m square, 4 m away, 60 degrees).
math(EXPR _min_covered "${_pixels} / 10")
if(_covered LESS _min_covered OR NOT _covered LESS _pixels)
  message(FATAL_ERROR "${_covered} of ${_pixels} pixels covered: expected the plane in part of the view")
endif()
# Covered pixels show camera 0's photo (epipole consistency), up to the 8-bit storage and the few
# 1e-3 of weight ULR leaves to the second camera.
# math() has no floats: both are printed with 4 decimals, compared in ten-thousandths.
function(ten_thousandths value out)
  string(REPLACE "." "" _digits "${value}")
  string(REGEX REPLACE "^0+([0-9])" "\\1" _digits "${_digits}")
  set(${out} ${_digits} PARENT_SCOPE)
endfunction()
foreach(_k 0 1 2)
  list(GET _mean ${_k} _m)
  list(GET _colour ${_k} _c)
  ten_thousandths(${_m} _m4)
  ten_thousandths(${_c} _c4)
  math(EXPR _diff "${_m4} - ${_c4}")
  if(_diff GREATER 50 OR _diff LESS -50)
    message(FATAL_ERROR "mean colour ${_mean} is not camera 0's colour ${_colour} (within 0.005)")
  endif()
endforeach()

# The PPM: binary P6 header, the frame's size, 3 bytes a pixel, not all black.
set(_header "P6\n${_width} ${_height}\n255\n")
string(LENGTH "${_header}" _header_bytes)
file(READ ${OUT}/frame.ppm _head LIMIT ${_header_bytes})
if(NOT _head STREQUAL _header)
  message(FATAL_ERROR "frame.ppm starts with '${_head}', not '${_header}'")
endif()
file(SIZE ${OUT}/frame.ppm _bytes)
math(EXPR _expected_bytes "${_header_bytes} + 3 * ${_pixels}")
if(NOT _bytes EQUAL _expected_bytes)
  message(FATAL_ERROR "frame.ppm has ${_bytes} bytes, expected ${_expected_bytes}")
endif()
file(READ ${OUT}/frame.ppm _pixels_hex OFFSET ${_header_bytes} HEX)
if(NOT _pixels_hex MATCHES "[1-9a-f]")
  message(FATAL_ERROR "frame.ppm is black")
endif()
message(STATUS "embedding example built with ${WAY} and checked: ${_covered} of ${_pixels} pixels covered")
